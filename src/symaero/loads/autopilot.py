"""The simplified autopilot of seed 5.4: LQR output-feedback laws on the rigid flight mechanics.

"Starting from the linearized flight mechanical model without structural dynamic degrees of
freedom ..., state space models with output feedback are formulated ``x' = A x + B u``,
``y = C x``, ``u = -K y`` (5.4.1) and a linear-quadratic-regulator (LQR) design process is applied
to determine the feedback gain matrix K." Here:

* ``A``, ``B``: the exact jacobian of the integral model's own graph at the trim point
  (``IntegralModel.function``), restricted to the rigid-body states and the control surfaces:
  the structural and lag states are left out of the design model ("without structural dynamic
  degrees of freedom"); for Model 1 this is the whole model.
* Two loops: longitudinal (states ``u w q theta`` and the height ``h = -r_D``; elevator and the
  collective thrust of the engines, an autothrottle: with the elevator alone height and speed
  cannot both be held, the design model then has a pole at -0.001 1/s) and lateral
  (``v p r phi psi`` and the cross-track position ``r_E``; aileron, rudder). The measured outputs
  ``y`` are these state deviations from the undisturbed flight (air data and inertial reference;
  the along-track position ``r_N`` is not fed back), so the autopilot holds the undisturbed flight
  path (height, track, attitude), as in the seed. With ``C`` the rows of the measured states the
  output-feedback LQR problem has the state-feedback Riccati solution
  (Stevens & Lewis, Aircraft Control and Simulation, 2nd ed., 2003, 5.7: ``K = R^-1 B^T P``).
* Weights by Bryson's rule (``Q_ii = 1/x_i,max^2``, ``R_jj = 1/u_j,max^2``) with the largest
  acceptable deviations of :data:`LONGITUDINAL_SCALES` / :data:`LATERAL_SCALES` ("no particular
  effort was invested in the optimization of the feedback matrices").
* The law is ``delta_cmd = delta_trim - K (y - y_trim)``; the commands go through the actuators
  (:mod:`.actuators`: delay, rate, travel), which act in the nonlinear simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.linalg as sla

from .actuators import ActuatorLimits, Actuators

#: largest acceptable deviations (Bryson's rule) of the longitudinal loop: m/s, m/s, rad/s, rad, m
LONGITUDINAL_SCALES = {"u": 3.0, "w": 3.0, "q": np.deg2rad(5.0), "theta": np.deg2rad(5.0), "r_D": 5.0}
#: of the lateral loop: m/s, rad/s, rad/s, rad, rad, m
LATERAL_SCALES = {"v": 3.0, "p": np.deg2rad(10.0), "r": np.deg2rad(5.0), "phi": np.deg2rad(10.0),
                  "psi": np.deg2rad(5.0), "r_E": 10.0}
#: largest acceptable control deflections (rad) and collective thrust change per engine (N): the
#: longitudinal loop has an autothrottle, without which height and speed cannot both be held
CONTROL_SCALES = {"elevator": np.deg2rad(5.0), "aileron": np.deg2rad(10.0), "rudder": np.deg2rad(5.0),
                  "thrust": 20e3}
LOOPS = {"longitudinal": (LONGITUDINAL_SCALES, ("elevator", "thrust")), "lateral": (LATERAL_SCALES, ("aileron", "rudder"))}


@dataclass
class AutopilotDesign:
    """Gains of the two loops: ``K`` (n_controls, n_measured) on the state indices ``measured``
    for the control indices ``controls`` (of the model's input vector)."""

    K: np.ndarray
    measured: np.ndarray
    controls: np.ndarray
    x_ref: np.ndarray
    u_ref: np.ndarray
    loops: tuple[str, ...]
    closed_loop_poles: dict[str, np.ndarray] = field(default_factory=dict)

    def command(self, xs: np.ndarray) -> np.ndarray:
        """Control commands (rad, absolute) of the law ``delta_trim - K (y - y_trim)``."""
        return self.u_ref[self.controls] - self.K @ (xs[self.measured] - self.x_ref[self.measured])


def rigid_jacobians(point) -> tuple[np.ndarray, np.ndarray, list[str], list[str]]:
    """``A`` (rigid states) and ``B`` (all inputs) of the integral model's graph at the trim point,
    with the state and input names."""
    m = point.model
    x = ca.MX.sym("x", m.state.size)
    u = ca.MX.sym("u", m.inputs.size)
    xdot = m.function(x=x, u=u, w=ca.DM(m.zero_disturbance()))["xdot"]
    rigid = m.layouts.rigid_rows  # the 12 rigid-body states (symaero.integral.layouts)
    J = ca.Function("J", [x, u], [ca.jacobian(xdot, x), ca.jacobian(xdot, u)])
    A, B = (np.asarray(v) for v in J(point.trim.x, point.trim.u))
    return A[np.ix_(rigid, rigid)], B[rigid], [m.state.names[i] for i in rigid], list(m.inputs.names)


def design_autopilot(point, loops: tuple[str, ...] = ("longitudinal", "lateral")) -> AutopilotDesign:
    """LQR gains of the seed's simplified autopilot (module docstring) for ``loops``."""
    m = point.model
    A, B, xnames, unames = rigid_jacobians(point)
    blocks_K, meas, ctrls, poles = [], [], [], {}
    for loop in loops:
        scales, cnames = LOOPS[loop]
        engines = [i for i, n in enumerate(unames) if n in {e.name for e in m.engines}]
        # design inputs: each control surface, and the collective thrust of all engines (one column)
        cn = [c for c in cnames if c in unames or (c == "thrust" and engines)]
        if not [c for c in cn if c != "thrust"]:
            raise ValueError(f"autopilot: the model has none of the {loop} controls {', '.join(cnames)}")
        si = [xnames.index(n) for n in scales]
        groups = [engines if c == "thrust" else [unames.index(c)] for c in cn]
        Al = A[np.ix_(si, si)]
        Bl = np.column_stack([B[np.ix_(si, g)].sum(axis=1) for g in groups])
        Q = np.diag([1.0 / scales[n] ** 2 for n in scales])
        R = np.diag([1.0 / CONTROL_SCALES[c] ** 2 for c in cn])
        P = sla.solve_continuous_are(Al, Bl, Q, R)
        K = np.linalg.solve(R, Bl.T @ P)
        poles[loop] = np.linalg.eigvals(Al - Bl @ K)
        if not np.all(poles[loop].real < 0):
            raise ValueError(f"autopilot: the {loop} loop is not stable on the design model")
        blocks_K.append(np.vstack([K[j] for j, g in enumerate(groups) for _ in g]))  # each engine the same command
        meas += [m.state.names.index(n) for n in scales]
        ctrls += [i for g in groups for i in g]
    K = sla.block_diag(*blocks_K)
    return AutopilotDesign(K, np.array(meas), np.array(ctrls), np.asarray(point.trim.x, float),
                           np.asarray(point.trim.u, float), tuple(loops), poles)


def actuator_limits(model, control_names) -> list[ActuatorLimits]:
    """``travel`` ([lower, upper] deg), ``rate`` (deg/s), ``delay`` (s) of each ``[[surface.control]]``
    in SI units (no limit where the model file gives none)."""
    found = {}
    for s in model.surfaces:
        for c in s.controls:
            tr = getattr(c, "travel", None)
            found[c.name] = ActuatorLimits((-np.inf, np.inf) if not tr else tuple(np.deg2rad(tr)),
                                           np.deg2rad(getattr(c, "rate", 0.0) or np.inf),
                                           float(getattr(c, "delay", 0.0) or 0.0))
    return [found.get(n, ActuatorLimits()) for n in control_names]


class AutopilotController:
    """The sampled control law + actuators as the integrator's ``controller(t, x_s) -> u``.

    ``design`` None: open loop (controls held at trim), the actuators then see a constant command.
    """

    def __init__(self, point, design: AutopilotDesign | None, limits: list[ActuatorLimits]) -> None:
        self.design = design
        self.u0 = np.asarray(point.trim.u, float)
        self.controls = np.arange(len(limits)) if design is None else design.controls
        # control surfaces have their actuators; engine thrust inputs none (no limits)
        self.actuators = Actuators([limits[i] if i < len(limits) else ActuatorLimits() for i in self.controls],
                                   self.u0[self.controls])

    def reset(self) -> None:
        self.actuators.reset()

    def __call__(self, t: float, xs: np.ndarray) -> np.ndarray:
        cmd = self.u0[self.controls] if self.design is None else self.design.command(xs)
        u = self.u0.copy()
        u[self.controls] = self.actuators(t, cmd)
        return u

    def inputs_at(self, t: np.ndarray) -> np.ndarray:
        """The input vectors in force at times ``t`` (for the outputs)."""
        U = np.repeat(self.u0[None, :], np.size(t), axis=0)
        U[:, self.controls] = self.actuators.held(t)
        return U


__all__ = ["AutopilotDesign", "AutopilotController", "design_autopilot", "actuator_limits", "rigid_jacobians"]
