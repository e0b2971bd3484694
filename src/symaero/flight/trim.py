"""Trim of a rigid aircraft with IPOPT, and exact linearisation about the trim point.

The aircraft is the nonlinear rigid-body equations of :mod:`symaero.flight.rigid_body` plus a
user-supplied CasADi aerodynamic function

    ``aero(x[12], controls[n_c], rho) -> (F_B[3], M_B[3])``

(body-axis aerodynamic force and moment about the CG; ``x`` in the rigid state order ``u v w p q r r_N
r_E r_D phi theta psi``), evaluated at the ISA density of the aircraft's altitude ``h = -r_D`` inside
the graph. The integral aircraft model plugs in here by supplying its own ``aero`` function.

Trim conditions (square NLP, zero objective, solved by ``casadi.nlpsol('ipopt')``); always: rigid-body
accelerations zero (3.3.3-3.3.4), airspeed ``V``, altitude ``h``, ``r_N = r_E = psi = 0``; then

=============  =======================================================================
``level``      ``gamma = 0``: ``phi = p = q = r = 0``, ``dot(h) = 0``
``climb``      flight-path angle ``gamma``: ``phi = p = q = r = 0``, ``dot(h) = V sin(gamma)``
``pull-up``    symmetric pull-up through ``gamma`` with load factor ``n``: ``phi = p = r = 0``,
               ``q = (n - cos(gamma)) g/V`` (instantaneous; ``dot(h) = V sin(gamma)``)
``turn``       level coordinated turn with load factor ``n``: ``v = 0``, ``dot(phi) = dot(theta) = 0``,
               ``dot(psi) = g sqrt(n^2 - 1)/V``, ``dot(h) = 0``
=============  =======================================================================

Unknowns: the 12 states, the controls and one thrust level shared by all engines. The NLP is square
with three controls (elevator, aileron, rudder type); lateral equations of a symmetric aircraft then
resolve to zero aileron, rudder and sideslip.

Any object with the attributes of :class:`RigidAircraft` (``state``, ``mass``, ``control_names``,
``engines``, ``control_limits``, ``input_names``, ``symbolic()``) can be trimmed and linearised: the
integral aircraft model (:mod:`symaero.integral`) has states beyond the rigid 12 (elastic modes, lag
states), which the trim holds in equilibrium as well (all their derivatives zero: static elastic
deformation, zero incremental wake), and it names its own outputs (``ex["y"]``, ``ex["y_names"]``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import casadi as ca
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # imported where used: python-control takes seconds to import (scipy.signal, matplotlib)
    import control
import numpy as np

from ..errors import SolverError
from . import atmosphere as isa
from .modes_classify import ClassifiedMode, classify_modes
from .layout import SignalLayout
from .rigid_body import Engine, EquationsOfMotion, MassProperties, T_BG, state_layout

#: the 12 rigid-body states (3.3.1-3.3.7): what every aircraft model's state begins with
RIGID_STATE = state_layout(0)


def beyond_rigid(layout: SignalLayout) -> list[str]:
    """State names of ``layout`` that are not rigid-body states (elastic, lag: an integral model)."""
    rigid = set(RIGID_STATE.names)
    return [k for k in layout.names if k not in rigid]

MANEUVERS = ("level", "climb", "pull-up", "turn")


@dataclass
class RigidAircraft:
    """A rigid aircraft: mass case, engines, controls and a CasADi aerodynamic function.

    Parameters
    ----------
    mass
        Mass case.
    aero
        ``aero(x, controls, rho) -> (F_B, M_B)`` (module docstring).
    control_names
        Names of the controls, in the order of ``aero``'s second input (e.g. elevator, aileron, rudder).
    engines
        Engines; the trim uses one thrust level for all of them.
    control_limits
        ``name -> (lower, upper)`` in rad (default +-30 deg).
    """

    mass: MassProperties
    aero: ca.Function
    control_names: Sequence[str]
    engines: Sequence[Engine] = ()
    control_limits: dict[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.control_names = tuple(self.control_names)
        nc = len(self.control_names)
        f = self.aero
        if f.n_in() != 3 or f.n_out() != 2:
            raise ValueError("aero must be a casadi.Function (x[12], controls, rho) -> (F_B[3], M_B[3])")
        if f.size_in(0) != (RIGID_STATE.size, 1) or f.size_in(1) != (nc, 1) or f.size_in(2) != (1, 1):
            raise ValueError(f"aero inputs must be x[12], controls[{nc}], rho; got {f.size_in(0)}, {f.size_in(1)}, {f.size_in(2)}")
        if f.size_out(0) != (3, 1) or f.size_out(1) != (3, 1):
            raise ValueError("aero outputs must be F_B[3] and M_B[3]")
        unknown = set(self.control_limits) - set(self.control_names)
        if unknown:
            raise ValueError(f"control_limits names unknown controls: {', '.join(sorted(unknown))}")
        self.eom = EquationsOfMotion(self.engines)
        self.state = self.eom.state

    @property
    def input_names(self) -> list[str]:
        return list(self.control_names) + [e.name for e in self.engines]

    def symbolic(self) -> tuple[ca.MX, ca.MX, ca.MX, dict[str, ca.MX]]:
        """Symbols ``x, c, T`` and expressions ``xdot``, ``F_B``, ``M_B``, ``rho`` (aerodynamic + thrust)."""
        x = self.state.symbol("x")
        c = ca.MX.sym("c", len(self.control_names))
        T = ca.MX.sym("thrust", len(self.engines))
        rho = isa.density(-x[self.state.index("r_D")])
        F, M = self.aero(x, c, rho)
        xdot = self.eom.rhs(x, T, F, M, ca.MX(0, 1), ca.DM(self.mass.vector()))
        F_T, M_T = self.eom.thrust_loads(T)
        return x, c, T, {"xdot": xdot, "F_aero": F, "M_aero": M, "F_total": F + F_T, "M_total": M + M_T, "rho": rho}

    def dynamics(self) -> ca.Function:
        """``Function('aircraft', [x, controls, thrust], [xdot])``."""
        x, c, T, e = self.symbolic()
        return ca.Function("aircraft", [x, c, T], [e["xdot"]], ["x", "controls", "thrust"], ["xdot"])


@dataclass
class TrimResult:
    """A trim point. Angles in rad (``to_dict`` gives degrees)."""

    converged: bool
    residual: float
    iterations: int
    status: str
    maneuver: str
    speed: float
    altitude: float
    gamma: float
    load_factor: float
    alpha: float
    beta: float
    theta: float
    phi: float
    controls: dict[str, float]
    thrust: dict[str, float]
    x: np.ndarray
    u: np.ndarray
    lift: float
    drag: float
    weight: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (issue 5 keys: ``converged``, ``residual``, ``iterations``, ``alpha_deg``,
        ``theta_deg``, ``controls`` (name -> deg), ``thrust``)."""
        return {"converged": self.converged, "residual": self.residual, "iterations": self.iterations,
                "status": self.status, "maneuver": self.maneuver, "speed": self.speed, "altitude": self.altitude,
                "gamma_deg": np.degrees(self.gamma), "load_factor": self.load_factor,
                "alpha_deg": np.degrees(self.alpha), "beta_deg": np.degrees(self.beta),
                "theta_deg": np.degrees(self.theta), "phi_deg": np.degrees(self.phi),
                "controls": {k: float(np.degrees(v)) for k, v in self.controls.items()},
                "thrust": dict(self.thrust), "thrust_total": float(sum(self.thrust.values())),
                "lift": self.lift, "drag": self.drag, "weight": self.weight}


def _wind_axes(V_B: Any) -> tuple[Any, Any, Any]:
    """Airspeed, angle of attack and sideslip of the body-axis velocity ``V_B = (u, v, w)`` (still air)."""
    u, v, w = V_B[0], V_B[1], V_B[2]
    V = ca.sqrt(u * u + v * v + w * w)
    return V, ca.atan2(w, u), ca.asin(v / V)


def trim(aircraft: RigidAircraft, speed: float, altitude: float, maneuver: str = "level", gamma: float = 0.0,
         load_factor: float = 1.0, guess: dict[str, float] | None = None, tol: float = 1e-10,
         max_iter: int = 200) -> TrimResult:
    """Trim ``aircraft`` (module docstring for the conditions).

    Parameters
    ----------
    speed, altitude
        True airspeed (m/s) and geopotential altitude (m).
    maneuver
        One of :data:`MANEUVERS`.
    gamma
        Flight-path angle, rad (``climb`` and ``pull-up``).
    load_factor
        ``n`` for ``pull-up`` (> cos(gamma)) and ``turn`` (>= 1).
    guess
        Initial values by state or control name (e.g. ``{"theta": 0.05, "elevator": -0.02}``).

    Raises
    ------
    SolverError
        IPOPT did not converge; the message names the maneuver, status and residual.
    ValueError
        Inconsistent trim request.
    """
    if maneuver not in MANEUVERS:
        raise ValueError(f"maneuver '{maneuver}' is not one of {', '.join(MANEUVERS)}")
    if speed <= 0.0:
        raise ValueError("trim speed must be > 0")
    if maneuver == "level" and gamma != 0.0:
        raise ValueError("a level trim has gamma = 0; use maneuver='climb'")
    if maneuver == "turn" and gamma != 0.0:
        raise ValueError("turn trim is a level coordinated turn (gamma = 0)")
    if maneuver == "turn" and load_factor < 1.0:
        raise ValueError("turn load factor must be >= 1")
    if maneuver == "pull-up" and load_factor <= np.cos(gamma):
        raise ValueError("pull-up load factor must exceed cos(gamma)")
    nc, ne = len(aircraft.control_names), len(aircraft.engines)
    if nc + (1 if ne else 0) < 4:
        raise ValueError("trim needs three controls (elevator, aileron, rudder type) and at least one engine")
    lay = aircraft.state
    g0, m = aircraft.mass.g0, aircraft.mass.mass
    x, c, T, ex = aircraft.symbolic()
    tau = ca.MX.sym("tau")  # thrust per engine / (m g0 / n_engines)
    thrust_scale = m * g0 / max(ne, 1)
    # unknowns z = {x; controls; tau}; the state leads, so its rows in z are those of ``lay``
    z_lay = SignalLayout.from_blocks([("x", lay.names), ("controls", [f"control:{k}" for k in aircraft.control_names]),
                                      ("tau", ["tau"])])
    z = z_lay.stack({"x": x, "controls": c, "tau": tau})
    T_tau = ca.repmat(tau * thrust_scale, ne, 1)
    xdot, F_total, F_aero, rho_z = ca.substitute([ex["xdot"], ex["F_total"], ex["F_aero"], ex["rho"]], [T], [T_tau])
    i = lay.index
    V, alpha, beta = _wind_axes(x[lay["V_B"]])
    Th = x[lay["Theta"]]
    rdot = ca.mtimes(T_BG(Th[0], Th[1], Th[2]).T, x[lay["V_B"]])
    cons = [xdot[lay["V_B"]], xdot[lay["omega_B"]], V - speed, -x[i("r_D")] - altitude, x[i("r_N")], x[i("r_E")], x[i("psi")]]
    labels = ["udot", "vdot", "wdot", "pdot", "qdot", "rdot", "V", "h", "r_N", "r_E", "psi"]
    if maneuver in ("level", "climb", "pull-up"):
        q_target = (load_factor - np.cos(gamma)) * g0 / speed if maneuver == "pull-up" else 0.0
        cons += [x[i("phi")], x[i("p")], x[i("q")] - q_target, x[i("r")], -rdot[2] - speed * np.sin(gamma)]
        labels += ["phi", "p", "q", "r", "hdot"]
        omega_turn = 0.0
    else:
        omega_turn = g0 * np.sqrt(load_factor ** 2 - 1.0) / speed
        Thdot = xdot[lay["Theta"]]
        cons += [x[i("v")], Thdot[0], Thdot[1], Thdot[2] - omega_turn, -rdot[2]]
        labels += ["v", "phidot", "thetadot", "psidot", "hdot"]
    beyond = beyond_rigid(lay)
    if beyond:  # elastic and aerodynamic lag states of an integral model: in equilibrium too
        cons.append(xdot[[i(k) for k in beyond]])
        labels += [f"d({k})/dt" for k in beyond]
    g = ca.vertcat(*cons)
    g_lay = SignalLayout.from_blocks([("conditions", labels)])
    if g.numel() != z.numel():
        raise ValueError(f"trim NLP is not square: {g.numel()} conditions for {z.numel()} unknowns")

    # scaling: velocities by V, thrust by m g0/n_e (tau), the rest O(1); altitude by its size
    zscale = np.ones(z.numel())
    zscale[lay["V_B"]] = speed
    zscale[lay["r_G"]] = max(1000.0, abs(altitude))
    gscale = np.ones(g.numel())
    gscale[g_lay.index("V")] = speed
    gscale[g_lay.index("h")] = max(1000.0, abs(altitude))
    gscale[[g_lay.index("r_N"), g_lay.index("r_E")]] = 1000.0
    zs = ca.MX.sym("zs", z.numel())
    gs = ca.substitute(g, z, zs * ca.DM(zscale)) / ca.DM(gscale)

    # initial guess and bounds
    a0 = 0.05
    phi0 = float(np.arccos(1.0 / load_factor)) if maneuver == "turn" else 0.0
    x0 = lay.vector(u=speed * np.cos(a0), w=speed * np.sin(a0), r_D=-altitude, theta=gamma + a0, phi=phi0)
    if maneuver == "turn":
        th0 = a0
        x0[i("p")] = -omega_turn * np.sin(th0)
        x0[i("q")] = omega_turn * np.sin(phi0) * np.cos(th0)
        x0[i("r")] = omega_turn * np.cos(phi0) * np.cos(th0)
    if maneuver == "pull-up":
        x0[i("q")] = (load_factor - np.cos(gamma)) * g0 / speed
    c0 = np.zeros(nc)
    tau0 = 0.1
    for k, val in (guess or {}).items():
        if k in lay:
            x0[i(k)] = val
        elif k in aircraft.control_names:
            c0[aircraft.control_names.index(k)] = val
        elif k == "thrust":
            tau0 = val / thrust_scale
        else:
            raise ValueError(f"trim guess names unknown variable '{k}'")
    z0 = z_lay.stack({"x": x0, "controls": c0, "tau": tau0})
    lbz = -np.inf * np.ones(z.numel())
    ubz = np.inf * np.ones(z.numel())
    lbz[i("u")], ubz[i("u")] = 0.05 * speed, 2.0 * speed
    lbz[i("theta")], ubz[i("theta")] = -1.4, 1.4
    lbz[i("phi")], ubz[i("phi")] = -1.4, 1.4
    for name in aircraft.control_names:
        k = z_lay.index(f"control:{name}")
        lbz[k], ubz[k] = aircraft.control_limits.get(name, (-np.radians(30.0), np.radians(30.0)))
    lbz[z_lay["tau"]], ubz[z_lay["tau"]] = 0.0, 2.0
    lbz /= zscale
    ubz /= zscale
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": tol,
            "ipopt.constr_viol_tol": tol, "ipopt.max_iter": max_iter}
    if beyond:
        # square feasibility problem of a large model: the Newton step is set by the constraint
        # jacobian; an exact Hessian of the constraints would only cost graph-building time
        opts["ipopt.hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol("trim", "ipopt", {"x": zs, "f": ca.MX(0.0), "g": gs}, opts)
    sol = solver(x0=z0 / zscale, lbx=lbz, ubx=ubz, lbg=0.0, ubg=0.0)
    stats = solver.stats()
    zopt = np.asarray(sol["x"]).ravel() * zscale
    # (F_aero with the thrust substituted: thrust bends a flexible wing)
    resid_f = ca.Function("resid", [z], [g, F_total, F_aero, rho_z])
    gval, Ft, Fa, rho = (np.asarray(v).ravel() for v in resid_f(zopt))
    residual = float(np.max(np.abs(gval / gscale)))
    status = str(stats.get("return_status", "unknown"))
    iterations = int(stats.get("iter_count", -1))
    converged = bool(stats.get("success", False)) and residual < max(1e3 * tol, 1e-8)
    if not converged:
        worst = labels[int(np.argmax(np.abs(gval / gscale)))]
        raise SolverError(f"trim ({maneuver}, V = {speed:g} m/s, h = {altitude:g} m, gamma = {np.degrees(gamma):g} deg, "
                          f"n = {load_factor:g}) did not converge: IPOPT status '{status}' after {iterations} iterations, "
                          f"max scaled residual {residual:.3g} (in '{worst}')")
    zs_ = z_lay.split(zopt)
    xs_, cs_, tau_ = zs_["x"], zs_["controls"], float(zs_["tau"][0])
    u, v, w = xs_[lay["V_B"]]
    al, be = float(np.arctan2(w, u)), float(np.arcsin(v / np.linalg.norm(xs_[lay["V_B"]])))
    # lift and drag: aerodynamic force in wind axes (lift normal to V in the plane of symmetry, up)
    ca_, sa_ = np.cos(al), np.sin(al)
    drag = float(-(Fa[0] * ca_ + Fa[2] * sa_))
    lift = float(Fa[0] * sa_ - Fa[2] * ca_)
    # normal load factor: the specific force (aerodynamic + thrust) normal to the flight path in the
    # plane of symmetry, over g: what an accelerometer at the CG aligned with the lift reads (1 in level
    # flight, cos(gamma) in a steady climb, n in a pull-up or turn; the body-z component alone would be
    # cos(theta) in level flight, and lift/weight leaves out the thrust's normal component)
    n_normal = float((Ft[0] * sa_ - Ft[2] * ca_) / (m * g0))
    return TrimResult(converged, residual, iterations, status, maneuver, speed, altitude, gamma,
                      n_normal, al, be, float(xs_[i("theta")]),
                      float(xs_[i("phi")]), dict(zip(aircraft.control_names, map(float, cs_))),
                      {e.name: float(tau_ * thrust_scale) for e in aircraft.engines}, xs_, np.concatenate([cs_, np.full(ne, tau_ * thrust_scale)]),
                      lift, drag, m * g0)


@dataclass
class LinearModel:
    """Exact linearisation at a trim point: a named ``control.StateSpace`` and its classified modes."""

    system: control.StateSpace
    modes: list[ClassifiedMode]
    trim: TrimResult


ROUTES = ("jacobian", "symbolic", "modal")


def linearise(aircraft: RigidAircraft, point: TrimResult, name: str = "aircraft", route: str = "jacobian") -> LinearModel:
    """Linear model at ``point`` as a named ``control.StateSpace``, with classified modes.

    Parameters
    ----------
    route
        ``"jacobian"``: exact jacobians of the whole nonlinear model (route 1 of seed 3.6);
        ``"symbolic"``: the symbolically linearised equations of motion (3.5.1-3.5.6, route 2) closed
        with the exact load jacobians ``d{F_B; M_B}/d(x, u)``; ``"modal"``: the transformed modal
        equations plus gravity (3.6.4, route 3) closed the same way. Routes 2 and 3 need a steady
        symmetric reference (``v = p = q = r = phi = psi = 0``): level flight or a climb.

    States: ``u v w p q r r_N r_E r_D phi theta psi``; inputs: controls then engine thrusts; outputs:
    the states plus ``V`` (m/s), ``alpha``, ``beta`` (rad) and ``n_z`` (body-axis load factor
    ``-F_z/(m g0)`` of aerodynamic and thrust forces).
    """
    if route not in ROUTES:
        raise ValueError(f"route '{route}' is not one of {', '.join(ROUTES)}")
    x, c, T, ex = aircraft.symbolic()
    uin = ca.vertcat(c, T)
    V, alpha, beta = _wind_axes(x[aircraft.state["V_B"]])
    rigid = RIGID_STATE.names
    if "y" in ex:  # an integral model names its own outputs; the rigid states lead them
        y = ca.vertcat(x[[aircraft.state.index(k) for k in rigid]], ex["y"])
        out_names = rigid + list(ex["y_names"])
    else:
        y = ca.vertcat(x, V, alpha, beta, -ex["F_total"][2] / (aircraft.mass.mass * aircraft.mass.g0))
        out_names = aircraft.state.names + ["V", "alpha", "beta", "n_z"]
    nc = len(aircraft.control_names)
    if hasattr(aircraft, "linearisation_jacobians"):  # a model with a saved jacobian graph (integral model)
        A, B, C, D, Lx, Lu = aircraft.linearisation_jacobians(point.x, point.u)
    else:
        loads = ca.vertcat(ex["F_total"], ex["M_total"])
        J = ca.Function("lin", [x, c, T], [ca.jacobian(ex["xdot"], x), ca.jacobian(ex["xdot"], uin),
                                           ca.jacobian(y, x), ca.jacobian(y, uin),
                                           ca.jacobian(loads, x), ca.jacobian(loads, uin)])
        A, B, C, D, Lx, Lu = (np.asarray(M) for M in J(point.x, point.u[:nc], point.u[nc:]))
    if route != "jacobian":
        from . import small_disturbance as sd

        lay = aircraft.state
        off = [k for k in ("v", "p", "q", "r", "phi", "psi") if abs(point.x[lay.index(k)]) > 1e-9 * max(1.0, point.speed)]
        if off:
            raise ValueError(f"route '{route}' needs a steady symmetric reference; this trim has nonzero {', '.join(off)}")
        flight = sd.SteadyFlight(point.x[lay.index("u")], point.x[lay.index("w")], point.x[lay.index("theta")])
        A_eom, B_eom = (sd.symbolic_state_space if route == "symbolic" else sd.modal_state_space)(flight, aircraft.mass)
        A = A_eom + B_eom[:, :6] @ Lx
        B = B_eom[:, :6] @ Lu
    states = aircraft.state.names
    import control

    sys = control.ss(A, B, C, D, states=states, inputs=aircraft.input_names, outputs=out_names, name=name)
    scales = aircraft.participation_scales(point.speed) if hasattr(aircraft, "participation_scales") else None
    return LinearModel(sys, classify_modes(A, states, speed=point.speed, scales=scales), point)
