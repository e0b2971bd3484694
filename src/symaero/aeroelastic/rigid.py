"""Short-period approximation from steady-VLM stability derivatives (check of the free-free roots).

The classical two-DoF short-period model (constant speed, no gravity, body axes at the CG,
``w = V alpha``; Etkin & Reid, *Dynamics of Flight*, ch. 7)::

    (m V - Z_alphadot) alpha' = Z_alpha alpha + (m V + Z_q) q
    I_yy q'                   = M_alpha alpha + M_q q + M_alphadot alpha'

with ``Z`` the body-axis force (down) and ``M`` the nose-up pitching moment about the CG,
``Z_alpha = -q S CL_alpha`` (drag neglected), ``M_alpha = q S c Cm_alpha``, and ``Z_q``, ``M_q``
per rad/s of pitch rate. All four come from the steady VLM
(:class:`~symaero.aero.steady.SteadyVLM`, moment reference and rotation centre moved to the CG)
by central differences in ``alpha`` and ``q``, linear to round-off.

``alpha-dot`` derivatives: the quasi-steady VLM has none. The downwash lag at a tail (the wing's
downwash reaches the tail ``l_t/V`` later) gives the classical estimate (Etkin & Reid 5.5)
``Z_alphadot = (d epsilon/d alpha) Z_q,tail``, ``M_alphadot = (d epsilon/d alpha) M_q,tail``:
the tail sees ``alpha'`` lagged exactly as it sees the pitch rate ``q``. ``Z_q,tail``, ``M_q,tail``
are the tail panels' share of ``Z_q``, ``M_q``, and ``d epsilon/d alpha = 1 - Z_alpha,tail /
Z_alpha,tail-alone`` from the same steady VLM with and without the other surfaces. What stays
out is the wing's own unsteady lift (lift deficiency, apparent mass): ``O(k)`` relative at the
short-period reduced frequency ``k = omega c / (2 V)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..aero.flow import OperatingPoint
from ..aero.steady import SteadyVLM
from ..model.definition import Model


@dataclass
class ShortPeriodEstimate:
    """Dimensional derivatives (N, N m per rad and per rad/s) and the short-period root.

    Attributes
    ----------
    Z_alpha, M_alpha, Z_q, M_q, Z_alphadot, M_alphadot
        Body-axis force (down) and nose-up moment about the CG derivatives.
    downwash_gradient
        ``d epsilon / d alpha`` at the tail (0 without a tail).
    mass, Iyy, speed, density
        Inputs.
    eigenvalue, eigenvalue_quasi_steady
        Short-period root (``Im >= 0``) with and without the ``alpha-dot`` terms, 1/s.
    """

    Z_alpha: float
    M_alpha: float
    Z_q: float
    M_q: float
    Z_alphadot: float
    M_alphadot: float
    downwash_gradient: float
    mass: float
    Iyy: float
    speed: float
    density: float
    eigenvalue: complex
    eigenvalue_quasi_steady: complex

    @property
    def frequency_hz(self) -> float:
        return self.eigenvalue.imag / (2 * np.pi)

    @property
    def damping(self) -> float:
        return -self.eigenvalue.real / abs(self.eigenvalue)

    def reduced_frequency(self, c: float) -> float:
        """``k = omega c / (2 V)`` with the reference chord ``c``."""
        return abs(self.eigenvalue.imag) * c / (2 * self.speed)


def _upper(A: np.ndarray) -> complex:
    w = np.linalg.eigvals(A)
    return complex(w[np.argmax(w.imag)])


def _z_and_m(res, cg: np.ndarray, mask: np.ndarray | None = None) -> tuple[float, float]:
    """Body-axis ``Z`` (down, = -F_z geometry) and nose-up ``M`` (= M_y geometry) about ``cg``."""
    lat = res.lattice
    sel = np.ones(lat.n_panels, bool) if mask is None else mask
    F = res.force[sel].sum(axis=0)
    M = (np.cross(lat.centre[sel] - cg, res.force[sel]) + res.moment[sel]).sum(axis=0)
    return -float(F[2]), float(M[1])


def short_period_estimate(model: Model, cg, mass: float, Iyy: float, speed: float, density: float | None = None,
                          mach: float | None = None, tail: str | None = None, step: float = 1e-3) -> ShortPeriodEstimate:
    """Short-period root from steady-VLM derivatives (module docstring).

    Parameters
    ----------
    model
        Aerodynamic model (lifting surfaces; its reference point is replaced by ``cg``).
    cg, mass, Iyy
        Centre of gravity (geometry axes, m), mass (kg) and pitch inertia about the CG (kg m^2),
        e.g. from the rigid-body block ``M_RR`` of the structure.
    speed, density, mach
        Flight condition (defaults from ``[flight]``).
    tail
        Surface name of the horizontal tail for the downwash-lag ``alpha-dot`` terms (None: none).
    step
        Difference step in ``alpha`` (rad) and ``q`` (rad/s).
    """
    cg = np.asarray(cg, float)
    rho = float(model.flight.density if density is None else density)
    mach = float(model.flight.mach if mach is None else mach)
    mc = dataclasses.replace(model, reference=dataclasses.replace(model.reference, point=tuple(cg)))
    vlm = SteadyVLM(mc, mach)
    lat = vlm.lattice
    names = np.asarray(lat.names)[lat.component]
    pt = lambda **kw: OperatingPoint(speed=speed, density=rho, mach=mach, **kw)  # noqa: E731
    runs = {"a+": pt(alpha=step), "a-": pt(alpha=-step), "q+": pt(rates=(0.0, step, 0.0)),
            "q-": pt(rates=(0.0, -step, 0.0))}
    res = {k: vlm.solve(p) for k, p in runs.items()}

    def deriv(a: str, mask=None) -> np.ndarray:
        return (np.array(_z_and_m(res[a + "+"], cg, mask)) - np.array(_z_and_m(res[a + "-"], cg, mask))) / (2 * step)

    (Za, Ma), (Zq, Mq) = deriv("a"), deriv("q")
    Zad = Mad = deps = 0.0
    if tail is not None:
        if tail not in lat.names:
            raise ValueError(f"tail '{tail}' is not a surface of {model.name} ({', '.join(lat.names)})")
        mask = names == tail
        Zq_t, Mq_t = deriv("q", mask)
        Za_t = deriv("a", mask)[0]
        alone = dataclasses.replace(mc, surfaces=tuple(s for s in mc.surfaces if s.name == tail), bodies=())
        va = SteadyVLM(alone, mach)
        Za_alone = (_z_and_m(va.solve(pt(alpha=step)), cg)[0] - _z_and_m(va.solve(pt(alpha=-step)), cg)[0]) / (2 * step)
        deps = 1.0 - Za_t / Za_alone
        Zad, Mad = deps * Zq_t, deps * Mq_t
    mV = mass * speed
    A_qs = np.array([[Za / mV, 1.0 + Zq / mV], [Ma / Iyy, Mq / Iyy]])
    row = np.array([Za, mV + Zq]) / (mV - Zad)
    A = np.vstack([row, (np.array([Ma, Mq]) + Mad * row) / Iyy])
    return ShortPeriodEstimate(float(Za), float(Ma), float(Zq), float(Mq), float(Zad), float(Mad), float(deps),
                               float(mass), float(Iyy), float(speed), rho, _upper(A), _upper(A_qs))


__all__ = ["ShortPeriodEstimate", "short_period_estimate"]
