"""Frozen atmospheric disturbance fields in earth axes: discrete gust, line vortices, the wake vortex pair
(seed chapter 5: 5.1.1-5.1.3, 5.5), and the panel kinematics that sample them from the aircraft.

Every field is a space-fixed (frozen) air-velocity field ``v_E(r_E, t)`` in the earth frame of DESIGN.md
(flat earth, x north, y east, z down; m/s). ``t`` enters only through the ageing of a vortex core. Each
field is written once, against a small backend (:class:`_NumpyOps` / :class:`_CasadiOps`), so the same
code evaluates

* with numpy: ``points`` a ``(N, 3)`` array (or one point ``(3,)``), ``t`` a float -> ``(N, 3)`` array;
* with CasADi: ``points`` an ``MX``/``SX`` ``(N, 3)`` matrix or a tuple of three ``(N, 1)`` columns, ``t``
  a float or a symbol -> ``(N, 3)`` ``MX``/``SX``. The field parameters themselves (circulation, angles,
  offsets) may be CasADi symbols too, e.g. encounter parameters as decision variables of a worst-case
  search; the backend is CasADi as soon as any input or parameter is symbolic.

Fields
------
:class:`OneMinusCosineGust`
    discrete gust of CS-25.341 shape ``U/2 (1 - cos(pi s/H))``, ``0 <= s <= 2H``; written as the exact
    piecewise function by clipping ``s`` to ``[0, 2H]`` with ``fmax``/``fmin`` (no smoothing: the shape
    is C1, so the clipped form has the exact first derivative everywhere).
:class:`LineVortex` (alias ``LambOseenVortex``)
    straight vortex with a pluggable core profile (:class:`LambOseen` (5.1.1)/(5.1.2), default, or
    :class:`BurnhamHallock`) and a fixed or ageing core radius (:class:`KloidtCore` (5.1.2),
    :class:`LaminarCore` (5.1.1)).
:class:`VortexPair`
    the generator's wake: two counter-rotating line vortices, ``Gamma0`` from (5.1.3), placed by the
    encounter parameters of seed 5.5 (:meth:`VortexPair.encounter`, :meth:`VortexPair.from_generator`).

Fields add (``field_a + field_b`` is a :class:`FieldSum`).

Rates
-----
:meth:`DisturbanceField.velocity_rate` is the rate of the air velocity seen by a moving point,
``d/dt v(r(t), t) = (grad v) r_dot + dv/dt`` (3-vectors per point), exact by automatic
differentiation: CasADi ``jtimes`` on fresh symbols substituted back for symbolic input; a cached SX
function of one point (mapped over the columns) for numeric input.

Panel kinematics (for the integral model)
----------------------------------------
:func:`body_points` (geometry -> body axes about the CG, ``v_body = diag(-1, 1, -1) v_geom``),
:func:`panel_points_earth` (``r_E = r_G + T_BG^T p_B``, (3.3.1), (3.3.6)), :func:`panel_point_rates`
(``r_E_dot = T_BG^T (V_B + omega_B x p_B)``) and :func:`panel_normalwash`: the normal component
``w_n = n_B . T_BG v_E`` of the disturbance at each panel and its exact rate along the flight path
``w_n_dot = n_B . T_BG v_E_dot + (omega_B x n_B) . (T_BG v_E)``, where the rate depends only on the
state (velocities and attitude), not on accelerations, so it adds no algebraic loop to
``xdot = f(x, u, w)``.

Readings of the seed (chapter 5)
--------------------------------
* (5.1.1) Lamb-Oseen ``V_theta = Gamma/(2 pi r) (1 - exp(-(r/r_c)^2))`` with the diffusion radius
  ``r_c = sqrt(4 nu t)``; ``V_theta`` peaks at ``r_p = 1.12091 r_c`` (``x0 = (r_p/r_c)^2 = 1.25643``
  solves ``exp(x) = 1 + 2x``) with ``V_max = (2 x0/(1 + 2 x0)) Gamma/(2 pi r_p) = 0.71533 Gamma/(2 pi r_p)``
  ``= 0.63817 Gamma/(2 pi r_c)``. (The value "0.7153 Gamma/(2 pi r_c)" that is sometimes quoted refers to
  the radius of the peak, not to ``r_c`` of (5.1.1).) In this module a core radius is always the radius
  of peak tangential velocity ``r_p``; :meth:`LineVortex.lamb_oseen` takes the (5.1.1) ``r_c``.
* (5.1.2) Kloidt's model, read as ``V_theta = Gamma0/(2 pi r) (1 - exp(-1.2564 r^2 cos^2(phi25)/(1310 nu t)))``:
  the Lamb-Oseen profile with peak radius ``r_p(t) = sqrt(1310 nu t)/cos(phi25)`` (1.2564 is the ``x0``
  above). Agreed with EQUATIONS.md, checked independently: the exponent must be ``r^2/(nu t)`` times a
  number to be dimensionless; with ``nu = 1.46e-5 m^2/s`` (ISA sea level), ``phi25 = 34 deg`` the peak
  radius is 0.33 m at 4 s and 1.83 m at 120 s, and the peak single-vortex velocity for
  ``Gamma0 = 664 m^2/s`` is 230 m/s at 4 s, which fits the +-250 m/s scale of the seed's Fig. 5.5 for
  its youngest profile (``t = 4 s``); ``cos^2`` in the denominator would give ``r_p = 0.23 m`` and
  330 m/s, off that scale. ``1310 nu`` is an effective (turbulent) diffusivity: ``1310/(4 x0) = 261``
  times the laminar ``nu`` of (5.1.1).
* (5.1.3) ``Gamma0 = n_z W/(rho V s b)``, ``s = pi/4`` for elliptic loading; ``s b`` is also the spacing
  of the two vortices (downwash between them).
* 5.5: the pair is placed relative to the follower's initial flight path (start point ``r_0`` of its CG,
  heading ``psi_0``, level), see :meth:`VortexPair.encounter`. Sign choices (the seed's Fig. 5.7 does not
  fix them): ``Psi_V`` is the generator's heading relative to the follower's, ``gamma_V`` its flight-path
  angle (positive climbing), ``Dz_V`` the offset of the wake reference point along earth z (positive =
  wake **below** the follower's path, NED), ``d_V`` the horizontal distance of the follower's start point
  from the ground track of the wake axis (250 m in the seed).
* Limitations as in the seed: the wake is space-fixed and not deformed by the follower, straight, with
  the same age along its length (the age may grow with ``t`` during the encounter: ``KloidtCore(grow=True)``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Sequence

import casadi as ca
import numpy as np

from .atmosphere import kinematic_viscosity
from .rigid_body import T_BG

#: ``x0 = (r_p/r_c)^2`` of the Lamb-Oseen vortex, the root of ``exp(x) = 1 + 2 x`` (peak of (5.1.1))
LAMB_OSEEN_X0 = 1.2564312086261697
#: ratio of the Lamb-Oseen peak radius to the diffusion radius of (5.1.1), ``sqrt(x0)``
LAMB_OSEEN_PEAK_RATIO = math.sqrt(LAMB_OSEEN_X0)
#: Kloidt's effective diffusivity factor of (5.1.2): ``r_p^2 = 1310 nu t / cos^2(phi25)``
KLOIDT_DIFFUSIVITY = 1310.0
#: kinematic viscosity of ISA sea-level air, m^2/s (Sutherland: 1.7894e-5 Pa s / 1.225 kg/m^3 = 1.4607e-5)
NU_SEA_LEVEL = float(kinematic_viscosity(0.0))
#: geometry -> body axes (DESIGN.md): ``v_body = GEOMETRY_TO_BODY @ v_geom`` (its own inverse)
GEOMETRY_TO_BODY = np.diag([-1.0, 1.0, -1.0])

_SERIES_LIMIT = 1e-4  # below this (1 - exp(-x))/x is its 4-term series (error x^4/120 < 1e-18)


# --------------------------------------------------------------------------- backends
class _NumpyOps:
    """Elementwise operations on numpy arrays (floats)."""

    symbolic = False
    exp, expm1, sqrt, cos, sin = np.exp, np.expm1, np.sqrt, np.cos, np.sin
    fmax, fmin = np.fmax, np.fmin

    @staticmethod
    def where(c: Any, a: Any, b: Any) -> Any:
        return np.where(c, a, b)


class _CasadiOps:
    """The same operations on CasADi ``MX``/``SX``/``DM`` (elementwise on columns)."""

    symbolic = True
    exp, expm1, sqrt, cos, sin = ca.exp, ca.expm1, ca.sqrt, ca.cos, ca.sin
    fmax, fmin = ca.fmax, ca.fmin

    @staticmethod
    def where(c: Any, a: Any, b: Any) -> Any:
        return ca.if_else(c, a, b)


def _is_casadi_symbolic(x: Any) -> bool:
    return isinstance(x, (ca.MX, ca.SX))


def _contains_symbol(x: Any) -> bool:
    if _is_casadi_symbolic(x):
        return True
    if isinstance(x, (list, tuple)):
        return any(_contains_symbol(v) for v in x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return any(_contains_symbol(getattr(x, f.name)) for f in dataclasses.fields(x))
    return False


def _symbolic_type(*objs: Any) -> type | None:
    """``ca.MX`` if any object holds MX, else ``ca.SX`` if any holds SX, else ``None``."""
    kinds: set[type] = set()

    def scan(x: Any) -> None:
        if isinstance(x, ca.MX):
            kinds.add(ca.MX)
        elif isinstance(x, ca.SX):
            kinds.add(ca.SX)
        elif isinstance(x, (list, tuple)):
            for v in x:
                scan(v)
        elif dataclasses.is_dataclass(x) and not isinstance(x, type):
            for f in dataclasses.fields(x):
                scan(getattr(x, f.name))

    for o in objs:
        scan(o)
    if len(kinds) > 1:
        raise TypeError("disturbance field: MX and SX symbols mixed in one evaluation")
    return kinds.pop() if kinds else None


def _series_one_minus_exp_over_x(x: Any, ops: Any) -> Any:
    """``(1 - exp(-x))/x`` for ``x >= 0``, smooth and finite at 0 (series below ``_SERIES_LIMIT``)."""
    xs = ops.fmax(x, _SERIES_LIMIT)
    exact = -ops.expm1(-xs) / xs
    series = 1.0 - x / 2.0 + x * x / 6.0 - x * x * x / 24.0
    return ops.where(x < _SERIES_LIMIT, series, exact)


def _unit(v: Sequence[float], what: str) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).reshape(-1)
    n = float(np.linalg.norm(a)) if a.size == 3 else 0.0
    if a.size != 3 or not np.isfinite(n) or n == 0.0:
        raise ValueError(f"{what} must be a nonzero 3-vector, got {v!r}")
    return tuple(float(c) for c in a / n)


# --------------------------------------------------------------------------- point handling
def _columns(points: Any, symtype: type | None) -> tuple[tuple[Any, Any, Any], int]:
    """The three coordinate columns of ``points`` in the evaluation backend, and the number of points."""
    if isinstance(points, (list, tuple)) and len(points) == 3 and any(_is_casadi_symbolic(p) for p in points):
        cols = tuple(p if _is_casadi_symbolic(p) else symtype(np.reshape(np.asarray(p, float), (-1, 1)))
                     for p in points)
        n = max(c.shape[0] for c in cols)
        return cols, n
    if _is_casadi_symbolic(points):
        if points.shape == (3, 1):
            points = points.T
        if points.shape[1] != 3:
            raise ValueError(f"points must be (N, 3), got {points.shape}")
        return (points[:, 0], points[:, 1], points[:, 2]), points.shape[0]
    if isinstance(points, ca.DM):
        points = points.full()
    p = np.asarray(points, dtype=float)
    if p.ndim == 1 and p.size == 3:
        p = p.reshape(1, 3)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got shape {p.shape}")
    if symtype is None:
        return (p[:, 0], p[:, 1], p[:, 2]), p.shape[0]
    return tuple(symtype(p[:, [i]]) for i in range(3)), p.shape[0]


def _assemble(comps: Sequence[Any], n: int, symbolic: bool) -> Any:
    if not symbolic:
        return np.column_stack(np.broadcast_arrays(*[np.asarray(c, float) for c in comps], np.zeros(n)))[:, :3]
    cols = [c if c.shape[0] == n else ca.repmat(c, n, 1) for c in comps]
    return ca.horzcat(*cols)


def _as_backend_scalar(t: Any, symtype: type | None) -> Any:
    if symtype is None:
        return float(t)
    if _is_casadi_symbolic(t):
        return t
    return symtype(float(t))


# --------------------------------------------------------------------------- base
class DisturbanceField:
    """A frozen air-velocity field in earth axes (m/s). Subclasses implement :meth:`components`."""

    def components(self, x: Any, y: Any, z: Any, t: Any, ops: Any) -> tuple[Any, Any, Any]:
        """Earth-axis velocity components ``(u_N, v_E, w_D)`` at the coordinate columns ``x, y, z``."""
        raise NotImplementedError

    # -- evaluation ---------------------------------------------------------------------------
    def velocity(self, points: Any, t: Any = 0.0) -> Any:
        """Air velocity ``v_E`` (m/s, earth axes) at ``points`` (``(N, 3)`` earth coordinates, m) and time ``t`` (s).

        Returns a ``(N, 3)`` numpy array for numeric input and parameters, else a ``(N, 3)`` CasADi
        matrix of the symbols' type (MX or SX).
        """
        st = _symbolic_type(points, t, self)
        (x, y, z), n = _columns(points, st)
        ops = _CasadiOps if st is not None else _NumpyOps
        return _assemble(self.components(x, y, z, _as_backend_scalar(t, st), ops), n, st is not None)

    def velocity_rate(self, points: Any, t: Any, points_dot: Any, time_rate: float = 1.0) -> Any:
        """Rate of the air velocity seen by points moving with ``points_dot`` (m/s, earth axes):
        ``dv/dt = (grad v) r_dot + (dv/dt) time_rate`` (m/s^2, ``(N, 3)``), exact (automatic differentiation).

        Numeric input evaluates a cached SX function of one point mapped over the points; symbolic input
        is differentiated on fresh symbols by ``jtimes`` and substituted back.
        """
        st = _symbolic_type(points, t, points_dot, time_rate, self)
        if st is None:
            (x, y, z), n = _columns(points, None)
            (xd, yd, zd), nd = _columns(points_dot, None)
            P = np.broadcast_to(np.vstack([x, y, z]), (3, n))
            Pd = np.broadcast_to(np.vstack([xd, yd, zd]), (3, n))
            out = self._point_rate_function(ca.DM(np.ascontiguousarray(P)), float(t), ca.DM(np.ascontiguousarray(Pd)),
                                            float(time_rate))
            return np.asarray(out.full()).T.reshape(n, 3)
        (x, y, z), n = _columns(points, st)
        (xd, yd, zd), _ = _columns(points_dot, st)
        X, Y, Z = (st.sym(f"_p{i}", n, 1) for i in range(3))
        T = st.sym("_t")
        u, v, w = self.components(X, Y, Z, T, _CasadiOps)
        vec = ca.vertcat(*[c if c.shape[0] == n else ca.repmat(c, n, 1) for c in (u, v, w)])
        seed = ca.vertcat(*[c if c.shape[0] == n else ca.repmat(c, n, 1) for c in (xd, yd, zd)],
                          _as_backend_scalar(time_rate, st))
        rate = ca.jtimes(vec, ca.vertcat(X, Y, Z, T), seed)
        rate = ca.substitute([rate], [X, Y, Z, T], [x, y, z, _as_backend_scalar(t, st)])[0]
        return ca.reshape(rate, n, 3)

    @cached_property
    def _point_rate_function(self) -> ca.Function:
        p = ca.SX.sym("p", 3)
        pd = ca.SX.sym("pdot", 3)
        t = ca.SX.sym("t")
        td = ca.SX.sym("tdot")
        v = ca.vertcat(*self.components(p[0], p[1], p[2], t, _CasadiOps))
        return ca.Function("velocity_rate", [p, t, pd, td], [ca.jtimes(v, ca.vertcat(p, t), ca.vertcat(pd, td))])

    def __add__(self, other: "DisturbanceField") -> "FieldSum":
        if not isinstance(other, DisturbanceField):
            return NotImplemented
        mine = self.fields if isinstance(self, FieldSum) else (self,)
        theirs = other.fields if isinstance(other, FieldSum) else (other,)
        return FieldSum(mine + theirs)


@dataclass(frozen=True)
class FieldSum(DisturbanceField):
    """Superposition of fields (velocities add)."""

    fields: tuple[DisturbanceField, ...]

    def components(self, x, y, z, t, ops):
        parts = [f.components(x, y, z, t, ops) for f in self.fields]
        return tuple(sum(p[i] for p in parts) for i in range(3))


# --------------------------------------------------------------------------- discrete gust
@dataclass(frozen=True)
class OneMinusCosineGust(DisturbanceField):
    """Discrete gust of CS-25.341 shape, frozen in space.

    ``v_E = direction * U/2 (1 - cos(pi s_c/H))`` with ``s = e_p . r_E - start`` the distance past the
    start plane along the propagation direction ``e_p`` and ``s_c = min(max(s, 0), 2H)``: exactly the
    piecewise gust (zero outside ``0 <= s <= 2H``) without branches; the shape is C1, so the clipped
    form also has the exact derivative everywhere (zero outside the gust, continuous at the ends).
    The gust velocity integrated over ``s`` is ``U H``.

    Parameters
    ----------
    amplitude : float or symbol
        Design gust velocity ``U_ds`` (m/s, the peak).
    gradient : float or symbol
        Gust gradient ``H`` (m): half the gust length (CS-25.341: 9 ... 107 m).
    direction : 3-vector
        Direction of the gust velocity in earth axes (normalised); default ``(0, 0, -1)``: upward.
    propagation : 3-vector
        Normal of the gust planes in earth axes (normalised), pointing into the gust; default north.
    start : float or symbol
        Position of the start plane along ``propagation`` from the earth origin (m).
    """

    amplitude: Any
    gradient: Any
    direction: Sequence[float] = (0.0, 0.0, -1.0)
    propagation: Sequence[float] = (1.0, 0.0, 0.0)
    start: Any = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", _unit(self.direction, "gust direction"))
        object.__setattr__(self, "propagation", _unit(self.propagation, "gust propagation"))
        if not _is_casadi_symbolic(self.gradient) and not float(self.gradient) > 0.0:
            raise ValueError(f"gust gradient H must be positive, got {self.gradient!r}")

    def distance(self, x: Any, y: Any, z: Any) -> Any:
        """``s``: distance of the points past the start plane along the propagation direction (m)."""
        e = self.propagation
        return e[0] * x + e[1] * y + e[2] * z - self.start

    def profile(self, s: Any, ops: Any = _NumpyOps) -> Any:
        """Gust speed ``U/2 (1 - cos(pi s_c/H))`` at distances ``s`` (m/s)."""
        H = self.gradient
        sc = ops.fmin(ops.fmax(s, 0.0), 2.0 * H)
        return 0.5 * self.amplitude * (1.0 - ops.cos(np.pi * sc / H))

    def components(self, x, y, z, t, ops):
        w = self.profile(self.distance(x, y, z), ops)
        d = self.direction
        return (d[0] * w, d[1] * w, d[2] * w)


# --------------------------------------------------------------------------- vortex profiles
@dataclass(frozen=True)
class LambOseen:
    """Lamb-Oseen profile (5.1.1) in terms of the peak radius ``r_p``:
    ``V_theta = Gamma/(2 pi r) (1 - exp(-x0 r^2/r_p^2))``, ``x0 = 1.25643``; ``V_max = 0.71533 Gamma/(2 pi r_p)``."""

    peak_value = 2.0 * LAMB_OSEEN_X0 / (1.0 + 2.0 * LAMB_OSEEN_X0)  # V_max 2 pi r_p / Gamma

    def factor(self, x: Any, ops: Any) -> Any:
        """``V_theta 2 pi r_p^2/(Gamma r)`` at ``x = r^2/r_p^2``: ``x0 (1 - exp(-x0 x))/(x0 x)``."""
        return LAMB_OSEEN_X0 * _series_one_minus_exp_over_x(LAMB_OSEEN_X0 * x, ops)


@dataclass(frozen=True)
class BurnhamHallock:
    """Burnham-Hallock profile ``V_theta = Gamma r/(2 pi (r^2 + r_p^2))``; ``V_max = Gamma/(4 pi r_p)`` at ``r_p``."""

    peak_value = 0.5

    def factor(self, x: Any, ops: Any) -> Any:
        return 1.0 / (1.0 + x)


# --------------------------------------------------------------------------- core radius models
@dataclass(frozen=True)
class KloidtCore:
    """Peak radius of Kloidt's aged vortex (5.1.2): ``r_p = sqrt(1310 nu tau)/cos(phi25)``.

    ``tau = age + t`` if ``grow`` (the wake keeps ageing during the encounter), else ``age`` (the seed's
    "t = const"). ``age`` (s): wake age at ``t = 0`` (the generator's lead time); ``sweep`` (rad): the
    generator's quarter-chord sweep; ``nu`` (m^2/s): kinematic viscosity.
    """

    age: Any
    sweep: Any
    nu: float = NU_SEA_LEVEL
    grow: bool = True

    def radius(self, t: Any, ops: Any) -> Any:
        tau = self.age + t if self.grow else self.age
        return ops.sqrt(KLOIDT_DIFFUSIVITY * self.nu * tau) / ops.cos(self.sweep)


@dataclass(frozen=True)
class LaminarCore:
    """Peak radius of the laminar Lamb-Oseen vortex (5.1.1): ``r_p = 1.12091 sqrt(4 nu tau)``."""

    age: Any
    nu: float = NU_SEA_LEVEL
    grow: bool = True

    def radius(self, t: Any, ops: Any) -> Any:
        tau = self.age + t if self.grow else self.age
        return LAMB_OSEEN_PEAK_RATIO * ops.sqrt(4.0 * self.nu * tau)


def _core_radius(core: Any, t: Any, ops: Any) -> Any:
    return core.radius(t, ops) if hasattr(core, "radius") else core


def axis_direction(azimuth: Any, elevation: Any, ops: Any = _NumpyOps) -> tuple[Any, Any, Any]:
    """Unit vector of azimuth ``Psi`` (from north towards east) and elevation ``gamma`` (positive up) in
    NED earth axes: ``(cos g cos P, cos g sin P, -sin g)``."""
    cg = ops.cos(elevation)
    return (cg * ops.cos(azimuth), cg * ops.sin(azimuth), -ops.sin(elevation))


def _ops_for(*objs: Any) -> Any:
    return _CasadiOps if any(_contains_symbol(o) for o in objs) else _NumpyOps


# --------------------------------------------------------------------------- line vortex
@dataclass(frozen=True)
class LineVortex(DisturbanceField):
    """Infinite straight vortex (seed 5.1.1/5.1.2) through ``point`` along ``e = axis_direction(azimuth, elevation)``.

    ``v = Gamma/(2 pi r_p^2) f(r^2/r_p^2) (e x d)``, ``d = r_E - point``, ``r = |e x d|``, where
    ``Gamma/(2 pi r_p^2) f r = V_theta(r)`` of the profile (:class:`LambOseen`, :class:`BurnhamHallock`):
    smooth everywhere (also on the axis), divergence-free, invariant along the axis. ``Gamma > 0`` turns
    counter-clockwise looking against ``e`` (right-hand rule about ``e``).

    Parameters
    ----------
    circulation : float or symbol
        ``Gamma`` (m^2/s).
    core : float, symbol, :class:`KloidtCore` or :class:`LaminarCore`
        Radius of peak tangential velocity ``r_p`` (m), or a model of it over time.
    point : 3-vector
        A point of the axis, earth axes (m).
    azimuth, elevation : float or symbol
        Axis direction (rad), see :func:`axis_direction`.
    profile : :class:`LambOseen` or :class:`BurnhamHallock`
    """

    circulation: Any
    core: Any
    point: Sequence[Any] = (0.0, 0.0, 0.0)
    azimuth: Any = 0.0
    elevation: Any = 0.0
    profile: Any = LambOseen()

    @classmethod
    def lamb_oseen(cls, circulation: Any, diffusion_radius: Any, **kw: Any) -> "LineVortex":
        """Lamb-Oseen vortex of (5.1.1) with its ``r_c`` (the diffusion radius, ``sqrt(4 nu t)``)."""
        return cls(circulation, LAMB_OSEEN_PEAK_RATIO * diffusion_radius, profile=LambOseen(), **kw)

    @classmethod
    def kloidt(cls, circulation: Any, age: Any, sweep: Any, nu: float = NU_SEA_LEVEL, grow: bool = True,
               **kw: Any) -> "LineVortex":
        """Kloidt's aged vortex (5.1.2): Lamb-Oseen with :class:`KloidtCore`."""
        return cls(circulation, KloidtCore(age, sweep, nu, grow), profile=LambOseen(), **kw)

    def peak_radius(self, t: Any = 0.0) -> Any:
        """Radius of peak tangential velocity at time ``t`` (m)."""
        return _core_radius(self.core, t, _ops_for(self.core, t))

    def peak_velocity(self, t: Any = 0.0) -> Any:
        """Peak tangential velocity ``V_max`` at time ``t`` (m/s)."""
        return self.profile.peak_value * self.circulation / (2.0 * np.pi * self.peak_radius(t))

    def tangential_velocity(self, r: Any, t: Any = 0.0) -> Any:
        """``V_theta(r)`` (m/s) of the profile, numpy."""
        rp = self.peak_radius(t)
        r = np.asarray(r, float)
        return self.circulation / (2.0 * np.pi * rp ** 2) * self.profile.factor((r / rp) ** 2, _NumpyOps) * r

    def components(self, x, y, z, t, ops):
        e = axis_direction(self.azimuth, self.elevation, ops)
        p = self.point
        dx, dy, dz = x - p[0], y - p[1], z - p[2]
        cx, cy, cz = e[1] * dz - e[2] * dy, e[2] * dx - e[0] * dz, e[0] * dy - e[1] * dx  # e x d
        rp = _core_radius(self.core, t, ops)
        x2 = (cx * cx + cy * cy + cz * cz) / (rp * rp)
        k = self.circulation / (2.0 * np.pi * rp * rp) * self.profile.factor(x2, ops)
        return (k * cx, k * cy, k * cz)


#: the name used by the issue and the seed for the default profile
LambOseenVortex = LineVortex


# --------------------------------------------------------------------------- the wake vortex pair
def generator_circulation(weight: Any, density: Any, speed: Any, span: Any, load_factor: Any = 1.0,
                          spacing_factor: float = np.pi / 4) -> Any:
    """Root circulation of the generator's trailing vortices (5.1.3): ``Gamma0 = n_z W/(rho V s b)`` (m^2/s)."""
    return load_factor * weight / (density * speed * spacing_factor * span)


@dataclass(frozen=True)
class VortexPair(DisturbanceField):
    """The generator's wake (seed 5.1.3, 5.5): two counter-rotating line vortices, spacing ``s b``.

    The axis direction ``e = axis_direction(azimuth, elevation)`` is the generator's flight direction;
    ``l = (-sin Psi, cos Psi, 0)`` points to the generator's starboard side. The port vortex (at
    ``reference - spacing/2 l``) has ``+Gamma0`` about ``e``, the starboard one (``+spacing/2 l``)
    ``-Gamma0``: downwash between the cores, upwash outside.

    Parameters
    ----------
    circulation : ``Gamma0`` (m^2/s), (5.1.3).
    spacing : vortex spacing ``s b`` (m).
    core : peak radius (m) or a core model (:class:`KloidtCore`, :class:`LaminarCore`).
    reference : wake reference point (midway between the cores), earth axes (m).
    azimuth, elevation : generator heading ``psi_0 + Psi_V`` and flight-path angle ``gamma_V`` (rad).
    profile : core profile (:class:`LambOseen` default).

    Examples
    --------
    The seed's A380-class generator on approach (DESIGN.md: 386 t, b = 79 m, 75 m/s, sweep 34 deg), wake
    120 s old, crossed at 90 deg by a follower starting 250 m away (seed 5.5):

    >>> import numpy as np
    >>> pair = VortexPair.from_generator(weight=386e3 * 9.80665, span=79.0, speed=75.0, density=1.225,
    ...                                  age=120.0, sweep=np.deg2rad(34.0), d_V=250.0, Psi_V=np.pi / 2)
    >>> round(float(pair.circulation)), round(float(pair.spacing), 1), round(float(pair.peak_radius()), 2)
    (664, 62.0, 1.83)
    """

    circulation: Any
    spacing: Any
    core: Any
    reference: Sequence[Any] = (0.0, 0.0, 0.0)
    azimuth: Any = 0.0
    elevation: Any = 0.0
    profile: Any = LambOseen()

    @classmethod
    def encounter(cls, circulation: Any, spacing: Any, core: Any, d_V: Any = 250.0, Dz_V: Any = 0.0,
                  Psi_V: Any = np.pi / 2, gamma_V: Any = 0.0, start: Sequence[Any] = (0.0, 0.0, 0.0),
                  heading: Any = 0.0, profile: Any = LambOseen()) -> "VortexPair":
        """Place the pair by the encounter parameters of seed 5.5 relative to the follower's initial path.

        The follower's CG starts at ``start`` (earth axes, m) flying level with heading ``heading``
        (``psi_0``, rad). The wake axis crosses that path at the reference point
        ``start + (d_V/sin Psi_V) t_0 + Dz_V z_E`` (``t_0 = (cos psi_0, sin psi_0, 0)``), so the horizontal
        distance of the start point from the wake's ground track is ``d_V``; the axis heads
        ``psi_0 + Psi_V`` with flight-path angle ``gamma_V``. ``Psi_V = 90 deg`` is the symmetric crossing.
        ``Dz_V > 0`` puts the wake below the follower's path (NED). ``sin Psi_V`` must not vanish.
        """
        ops = _ops_for(d_V, Psi_V, heading, Dz_V, start)
        if not ops.symbolic and abs(math.sin(float(Psi_V))) < 1e-9:
            raise ValueError("Psi_V = 0 or 180 deg: the wake axis never crosses the follower's path")
        ahead = d_V / ops.sin(Psi_V)
        ref = (start[0] + ahead * ops.cos(heading), start[1] + ahead * ops.sin(heading), start[2] + Dz_V)
        if not ops.symbolic:
            ref = tuple(float(c) for c in ref)
        return cls(circulation, spacing, core, ref, heading + Psi_V, gamma_V, profile)

    @classmethod
    def from_generator(cls, weight: Any, span: Any, speed: Any, density: Any, age: Any, sweep: Any,
                       load_factor: Any = 1.0, spacing_factor: float = np.pi / 4, nu: float = NU_SEA_LEVEL,
                       grow: bool = True, **encounter: Any) -> "VortexPair":
        """The wake of a generator of weight ``W`` (N), span ``b`` (m), speed ``V`` (m/s) in air of density
        ``rho``: ``Gamma0`` by (5.1.3), spacing ``s b``, Kloidt core (5.1.2) of age ``age`` (s, the lead
        time) and sweep ``sweep`` (rad); placed by :meth:`encounter` (keywords ``d_V, Dz_V, Psi_V,
        gamma_V, start, heading, profile``)."""
        gamma0 = generator_circulation(weight, density, speed, span, load_factor, spacing_factor)
        return cls.encounter(gamma0, spacing_factor * span, KloidtCore(age, sweep, nu, grow), **encounter)

    @property
    def lateral(self) -> tuple[Any, Any, Any]:
        """``l``: horizontal unit vector to the generator's starboard side."""
        ops = _ops_for(self.azimuth)
        return (-ops.sin(self.azimuth), ops.cos(self.azimuth), 0.0)

    @property
    def vortices(self) -> tuple[LineVortex, LineVortex]:
        """(port, starboard) line vortices."""
        l, h, r = self.lateral, 0.5 * self.spacing, self.reference
        port = tuple(r[i] - h * l[i] for i in range(3))
        stbd = tuple(r[i] + h * l[i] for i in range(3))
        mk = lambda p, g: LineVortex(g, self.core, p, self.azimuth, self.elevation, self.profile)  # noqa: E731
        return mk(port, self.circulation), mk(stbd, -self.circulation)

    def peak_radius(self, t: Any = 0.0) -> Any:
        """Radius of peak tangential velocity of each core at time ``t`` (m)."""
        return self.vortices[0].peak_radius(t)

    def peak_velocity(self, t: Any = 0.0) -> Any:
        """Peak tangential velocity of one vortex alone (m/s)."""
        return self.vortices[0].peak_velocity(t)

    def components(self, x, y, z, t, ops):
        a, b = (v.components(x, y, z, t, ops) for v in self.vortices)
        return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


# --------------------------------------------------------------------------- panel kinematics
def body_points(points_geometry: np.ndarray, cg_geometry: Sequence[float]) -> np.ndarray:
    """Geometry-frame points (x aft, y starboard, z up) as body-axis positions about the CG (x fwd, z down)."""
    p = np.asarray(points_geometry, float) - np.asarray(cg_geometry, float)
    return p @ GEOMETRY_TO_BODY  # (diagonal: same as GEOMETRY_TO_BODY @ p_i per row)


def _rotation_bg(Theta: Any) -> tuple[Any, bool]:
    """``T_BG`` (3.3.1) for ``Theta = (phi, theta, psi)``: numpy for numbers, CasADi for symbols."""
    if _contains_symbol(Theta):
        th = [Theta[i] for i in range(3)]
        return T_BG(*th), True
    th = np.asarray(Theta.full() if isinstance(Theta, ca.DM) else Theta, float).reshape(3)
    return np.asarray(T_BG(*th).full()), False


def _rows(v: Any, symbolic: bool) -> Any:
    """A 3-vector (array, ``(3, 1)``/``(1, 3)`` CasADi, or a sequence of scalars) as a ``(1, 3)`` row."""
    if not symbolic:
        return np.asarray(v.full() if isinstance(v, ca.DM) else v, float).reshape(1, 3)
    if isinstance(v, (ca.MX, ca.SX, ca.DM)):
        return v.T if v.shape == (3, 1) else v
    if _contains_symbol(v):
        return ca.horzcat(*[v[i] for i in range(3)])
    return ca.DM(np.asarray(v, float).reshape(1, 3))


def _matrix_rows(p: Any, symbolic: bool) -> Any:
    if symbolic and not _is_casadi_symbolic(p):
        return ca.DM(np.asarray(p, float).reshape(-1, 3))
    return p if symbolic else np.asarray(p, float).reshape(-1, 3)


def _cross_rows(a: Any, b: Any, symbolic: bool) -> Any:
    """Row-wise ``a x b`` of ``(N, 3)``/``(1, 3)`` rows (numpy or CasADi)."""
    cat = ca.horzcat if symbolic else (lambda *c: np.column_stack(np.broadcast_arrays(*c)))
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    if symbolic:
        n = max(a.shape[0], b.shape[0])
        a0, a1, a2 = (c if c.shape[0] == n else ca.repmat(c, n, 1) for c in (a0, a1, a2))
        b0, b1, b2 = (c if c.shape[0] == n else ca.repmat(c, n, 1) for c in (b0, b1, b2))
    return cat(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def panel_points_earth(r_G: Any, Theta: Any, points_body: Any) -> Any:
    """Earth positions ``r_E = r_G + T_BG^T p_B`` (3.3.1, 3.3.6) of body-axis points ``p_B`` (``(N, 3)``, m).

    ``r_G``: CG position (north, east, down), ``Theta = (phi, theta, psi)`` (rad); numbers give numpy,
    CasADi symbols (``(3, 1)`` or sequences of scalars) give CasADi ``(N, 3)``.
    """
    R, sym = _rotation_bg(Theta)
    sym = sym or _contains_symbol(r_G) or _contains_symbol(points_body)
    if sym and not isinstance(R, (ca.MX, ca.SX, ca.DM)):
        R = ca.DM(R)
    P = _matrix_rows(points_body, sym)
    rG = _rows(r_G, sym)
    if sym:
        return ca.repmat(rG, P.shape[0], 1) + ca.mtimes(P, R)
    return rG + P @ R


def panel_point_rates(V_B: Any, omega_B: Any, Theta: Any, points_body: Any,
                      points_body_rate: Any | None = None) -> Any:
    """Earth-axis velocities ``r_E_dot = T_BG^T (V_B + omega_B x p_B + p_B_dot)`` of body-axis points (m/s)."""
    R, sym = _rotation_bg(Theta)
    sym = sym or any(_contains_symbol(o) for o in (V_B, omega_B, points_body, points_body_rate))
    if sym and not isinstance(R, (ca.MX, ca.SX, ca.DM)):
        R = ca.DM(R)
    P = _matrix_rows(points_body, sym)
    vb = _rows(V_B, sym)
    wb = _rows(omega_B, sym)
    rel = _cross_rows(wb, P, sym)
    if points_body_rate is not None:
        rel = rel + _matrix_rows(points_body_rate, sym)
    if sym:
        return ca.mtimes(ca.repmat(vb, P.shape[0], 1) + rel, R)
    return (vb + rel) @ R


def panel_normalwash(field: DisturbanceField, r_G: Any, Theta: Any, V_B: Any, omega_B: Any,
                     points_body: Any, normals_body: Any, t: Any = 0.0,
                     points_body_rate: Any | None = None) -> tuple[Any, Any]:
    """Normal component of the disturbance at body-fixed panels and its rate along the flight path.

    ``w_n = n_B . v_B`` with ``v_B = T_BG v_E(r_E, t)`` at ``r_E = r_G + T_BG^T p_B`` and
    ``w_n_dot = n_B . T_BG v_E_dot + (omega_B x n_B) . v_B`` (``d/dt T_BG = -[omega_B]x T_BG``), where
    ``v_E_dot = (grad v_E) r_E_dot + dv_E/dt`` with ``r_E_dot`` of :func:`panel_point_rates`. Body-axis
    normals (``GEOMETRY_TO_BODY @ n_geom``: a wing's upward normal is ``(0, 0, -1)``-ish), so ``w_n``
    of an upward gust is positive on a wing. The normals are rigid (their elastic rotation is not
    included); elastic point velocities enter through ``points_body_rate`` (body axes). With
    ``normals_body = (0, 0, -1)`` for every panel, ``w_n`` is the upward disturbance in body axes (the
    integral model's ``w_gust``, geometry z up). In symaero's VLM sign set the disturbance adds to the
    onset air velocity, so its right-hand-side contribution is ``d = -w_n`` (with ``n`` the panel normal).
    Returns ``(w_n, w_n_dot)``: ``(N,)`` arrays or ``(N, 1)`` CasADi columns.
    """
    R, sym = _rotation_bg(Theta)
    sym = sym or any(_contains_symbol(o) for o in (r_G, V_B, omega_B, points_body, normals_body, t, field))
    if sym and not isinstance(R, (ca.MX, ca.SX, ca.DM)):
        R = ca.DM(R)
    P_E = panel_points_earth(r_G, Theta, points_body)
    Pd_E = panel_point_rates(V_B, omega_B, Theta, points_body, points_body_rate)
    N = _matrix_rows(normals_body, sym)
    if sym and not isinstance(P_E, (ca.MX, ca.SX)):
        P_E, Pd_E = ca.DM(P_E), ca.DM(Pd_E)
    v_E = field.velocity(P_E, t)
    vd_E = field.velocity_rate(P_E, t, Pd_E)
    wb = _rows(omega_B, sym)
    if sym:
        v_B = ca.mtimes(v_E, R.T)
        vd_B = ca.mtimes(vd_E, R.T)
        wn = ca.sum2(N * v_B)
        wnd = ca.sum2(N * vd_B) + ca.sum2(_cross_rows(wb, N, True) * v_B)
        return wn, wnd
    v_B = v_E @ R.T
    vd_B = vd_E @ R.T
    return np.sum(N * v_B, axis=1), np.sum(N * vd_B, axis=1) + np.sum(_cross_rows(wb, N, False) * v_B, axis=1)
