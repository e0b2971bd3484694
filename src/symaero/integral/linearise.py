"""Trim and exact linearisation of the integral model, with its modes classified.

Trim (IPOPT, :func:`symaero.flight.trim.trim`) runs on the model with its lag states at zero
(:class:`~symaero.integral.model.EquilibriumView`; exact for the incremental UVLM form). The
linearisation is the exact jacobian of the whole graph at the trim point (route 1 of seed
3.6). Its eigenvalues are named by continuation from the quasi-steady system: the lag
states are residualised (``A11 - A12 A22^-1 A21``), that system's rigid and elastic modes are
classified (:func:`symaero.flight.modes_classify.classify_modes`), and each is matched to the
nearest eigenvalue of the full system; the others are aerodynamic lag modes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..flight.modes_classify import ClassifiedMode, classify_modes
from ..flight.trim import RIGID_STATE, LinearModel, TrimResult, trim
from .model import IntegralModel


@dataclass
class IntegralTrim:
    """A trim point of the integral model (``trim.x`` is the full state, lag states zero)."""

    trim: TrimResult
    model: IntegralModel

    def outputs(self) -> dict[str, float]:
        from .still_air import still_air_outputs

        y = still_air_outputs(self.model, self.trim.x, self.trim.u)
        return dict(zip(self.model.outputs.names, map(float, y)))


def trim_integral(model: IntegralModel, maneuver: str = "level", gamma: float = 0.0, load_factor: float = 1.0,
                  speed: float | None = None, altitude: float | None = None, **kw) -> IntegralTrim:
    """Trim for a maneuver of :mod:`symaero.flight.trim` at ``speed`` and ``altitude`` (default the
    model's build point). One build serves any speed and altitude: the lag system is scaled
    exactly by the state's airspeed and the density follows the state's altitude
    (:mod:`.flight_point`); only the Mach number is the build's."""
    V = model.speed if speed is None else float(speed)
    h = model.altitude if altitude is None else float(altitude)
    from .still_air import StillAirView

    tr = trim(StillAirView(model), V, h, maneuver, gamma, load_factor, **kw)
    tr.x = model.full_state(tr.x)
    return IntegralTrim(tr, model)


def residualised(A: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """``A11 - A12 A22^-1 A21`` for the states ``keep`` (the rest in steady state)."""
    k = np.asarray(keep)
    r = np.setdiff1d(np.arange(A.shape[0]), k)
    if r.size == 0:
        return A[np.ix_(k, k)]
    return A[np.ix_(k, k)] - A[np.ix_(k, r)] @ np.linalg.solve(A[np.ix_(r, r)], A[np.ix_(r, k)])


def classify_by_continuation(A: np.ndarray, model: IntegralModel, speed: float) -> list[ClassifiedMode]:
    """Modes of the full linear system named from its quasi-steady counterpart (module docstring)."""
    st = model.state
    keep = np.arange(st.size)[model.layouts.structural_slice]  # all but the lag states
    names = [st.names[i] for i in keep]
    Aq = residualised(A, keep)
    ref = classify_modes(Aq, names, speed=speed, scales=model.participation_scales(speed)[keep])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag >= -1e-12 * max(1.0, np.abs(lam).max())]
    targets = [m for m in ref if m.group != "kinematic"]
    if not targets:
        return ref
    import scipy.optimize as so  # (here: importing scipy.optimize costs 0.5 s)

    cost = np.abs(np.array([m.eigenvalue for m in targets])[:, None] - lam[None, :])
    rows, cols = so.linear_sum_assignment(cost)
    out, used = [], set()
    for r, c in zip(rows, cols):
        out.append(ClassifiedMode(targets[r].name, complex(lam[c].real, abs(lam[c].imag)), targets[r].group))
        used.add(c)
    out += [m for m in ref if m.group == "kinematic"]
    rest = sorted((complex(lam[c].real, abs(lam[c].imag)) for c in range(lam.size) if c not in used), key=abs)
    rest = [l for l in rest if abs(l) > 1e-9 * max(1.0, np.abs(lam).max())]
    out += [ClassifiedMode(f"lag_{i + 1}", l, "lag") for i, l in enumerate(rest)]
    return out


class IntegralLinearModel(LinearModel):
    """:class:`~symaero.flight.trim.LinearModel` of the integral model whose ``control.StateSpace``
    is made on first access of :attr:`system` (python-control takes about a second to import;
    ``symaero linearise`` writes the matrices without it). ``A B C D``, ``state_names``,
    ``input_names``, ``output_names``: the named system as arrays; ``B_w``, ``D_w``,
    ``disturbance_names``: the disturbance inputs (:func:`disturbance_jacobians`)."""

    def __init__(self, A, B, C, D, state_names, input_names, output_names, name, modes, trim) -> None:
        self.A, self.B, self.C, self.D = A, B, C, D
        self.state_names, self.input_names, self.output_names = list(state_names), list(input_names), list(output_names)
        self.name = name
        self._system = None
        self.modes, self.trim = modes, trim

    @property
    def system(self):
        if self._system is None:
            import control

            self._system = control.ss(self.A, self.B, self.C, self.D, states=self.state_names,
                                      inputs=self.input_names, outputs=self.output_names, name=self.name)
        return self._system

    @system.setter
    def system(self, value) -> None:
        self._system = value


def linearise_integral(point: IntegralTrim, name: str | None = None, route: str = "jacobian") -> IntegralLinearModel:
    """Exact linearisation of the integral model at a trim point (named state space, classified modes).

    States: the model's; inputs: controls then thrusts; outputs: the 12 rigid states, then the
    model's outputs. ``route = "jacobian"`` only: the symbolic routes of 3.5/3.6 are for the rigid
    equations of motion and are checked against this one in :mod:`symaero.flight` (tests). The
    jacobians, with respect to the disturbance inputs too, come from the chain rule of
    :mod:`.chain_jacobians` (exact; the same as AD of the whole graph).
    """
    if route != "jacobian":
        raise ValueError("the integral model is linearised by its exact jacobian (route 'jacobian')")
    from .chain_jacobians import model_jacobians

    m = point.model
    J = model_jacobians(m, point.trim.x, point.trim.u)
    A, B, C, D, B_w, D_w = _with_rigid_outputs(m, J)
    lin = IntegralLinearModel(A, B, C, D, m.state.names, m.input_names,
                              list(RIGID_STATE.names) + list(m.outputs.names), name or m.model.name,
                              classify_by_continuation(A, m, point.trim.speed), point.trim)
    lin.B_w, lin.D_w = B_w, D_w
    lin.disturbance_names = list(m.disturbance.names)
    lin.B_p, lin.D_p = J.Bp, np.vstack([np.zeros((RIGID_STATE.size, m.parameters.size)), J.Dp])  # (parameter_jacobians)
    return lin


def _with_rigid_outputs(m: IntegralModel, J) -> tuple[np.ndarray, ...]:
    """``A B C D B_w D_w`` of the outputs ``{x_rigid; y}`` (the rigid states lead the outputs)."""
    nr = RIGID_STATE.size
    sel = np.zeros((nr, m.state.size))
    sel[np.arange(nr), [m.state.index(k) for k in RIGID_STATE.names]] = 1.0
    C = np.vstack([sel, J.Cx])
    D = np.vstack([np.zeros((nr, m.inputs.size)), J.Du])
    D_w = np.vstack([np.zeros((nr, m.disturbance.size)), J.Dw])
    return J.A, J.B, C, D, J.Bw, D_w


def parameter_jacobians(point: IntegralTrim) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``(B_p, D_p)``: ``d xdot / d p`` (n_x, n_p) and ``d y / d p`` of the linear model's
    outputs (``{x_rigid; y}``, the rigid-state rows zero) at the trim point, still air, for the
    graph parameters ``p`` (:data:`symaero.integral.flight_point.PARAMETERS`) at the model's values."""
    from .chain_jacobians import model_jacobians

    m = point.model
    J = model_jacobians(m, point.trim.x, point.trim.u)
    return J.Bp, np.vstack([np.zeros((RIGID_STATE.size, m.parameters.size)), J.Dp])


def disturbance_jacobians(point: IntegralTrim) -> tuple[np.ndarray, np.ndarray]:
    """``B_w = d xdot / d w`` and ``D_w = d y / d w`` at the trim point for the disturbance inputs
    ``w = {w_n; w_n_dot}`` (normalwash at every lifting panel and its rate), with the rows of
    :func:`linearise_integral`'s outputs (the 12 rigid states, then the model's outputs). A uniform
    vertical gust ``w_g(t)`` enters panel ``j`` as ``n_z,j w_g(t - tau_j)``, ``tau_j = (x_j - x_min)/V``
    (:mod:`.matched_filter`)."""
    from .chain_jacobians import model_jacobians

    m = point.model
    J = model_jacobians(m, point.trim.x, point.trim.u)
    return J.Bw, np.vstack([np.zeros((RIGID_STATE.size, m.disturbance.size)), J.Dw])
