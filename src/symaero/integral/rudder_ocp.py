"""Optimal rudder history by direct multiple shooting of a reduced integral model with IPOPT (issue 12).

The problem (the pilot input of the AA587 accident, NTSB/AAR-04/04): the rudder increment ``delta(t)``
over ``[0, T]`` that maximises the peak of one load (``sense``: its maximum, minimum or magnitude),
with the travel ``|delta| <= delta_max`` and the rate ``|d delta/dt| <= rate_max``.

**Model.** The NLP integrates a reduced form of the integral model:

* the rigid-body and elastic rows are the model's own nonlinear expressions
  (:meth:`IntegralModel.lag_equations`: flight mechanics 3.3.7, elastic modes 3.3.12, quasi-steady
  database loads), unchanged;
* the linear lag system of the UVLM increments (incremental RFA form 2.2.55, as in
  :mod:`.partitioned`: ``x_A' = s (R x_A + E1 etadot) + E2 etaddot``, loads ``D x_A / s``) is replaced
  by its balanced truncation ``x_A ~= x_A,trim + V xi``, ``xi' = W^T x_A'`` (square-root method,
  :mod:`symaero.analysis.balanced`, Eqs. 2.4.3-2.4.7) with the inputs ``{etadot, etaddot}`` and the
  outputs ``{Phi^T D x_A}`` (the generalised lag forces the equations of motion see) and the lag part
  of the chosen load, weighted by their RMS over a full-model simulation of the start input; the
  order is the smallest of a ladder whose lag outputs, driven by that simulation's ``etadot,
  etaddot``, stay within :data:`LAG_TOL` of the full lag system's (both by the trapezoidal rule), so
  the reduction is checked on the very motion the optimiser starts from. The speed ratio ``s`` keeps
  its exact powers.

**Discretisation.** ``N`` control intervals of ``dt = T / N`` (the nodes of
:func:`.parameterised.rudder_input`). On each the rudder is linear, ``delta(t) = delta_k + r_k (t -
t_k)``: the node values ``delta_k`` (deg) and the rates ``r_k`` (deg/s) are decisions with the bounds
``|delta_k| <= delta_max`` and ``|r_k| <= rate_max``, tied by ``delta_(k+1) = delta_k + r_k dt``; a
piecewise-linear input that meets its limits at the nodes meets them everywhere, so the limits hold
by bounds. Each interval is integrated inside the graph by ``M`` steps of ROS34PW2 (Rang &
Angermann 2005, the production integrator's method, Hairer & Wanner IV.7 (7.25)) with the constant
``W = I - gamma h J`` of the reduced model's exact jacobian at the trim (``W^-1`` a constant matrix in
the graph); the states at the interval ends are decisions with the continuity constraints
``F(x_k, delta_k, r_k) - x_(k+1) = 0`` (scaled by each state's range over the start trajectory). The
interval function is one CasADi Function (``mapaccum`` over its steps) mapped over the intervals
(``Function.map``), so the graph holds one copy of the model. Its exact jacobian is the tangent of the
discrete steps (W fixed, as in :mod:`.sensitivity`), built in the same graph from the stage
jacobians of the model's inline expressions in ``(x_s, zeta, delta)`` (``zeta = Phi^T D x_A``, the
only way the lag states reach the nonlinear rows), chained with constant matrices and propagated as
dense tangent columns: CasADi's own AD through the chain with dense seeds costs several times more
(measured 9 s against 0.7 s per NLP jacobian on the coarse transport). The NLP's constraint function
and its sparse jacobian reach ``casadi.nlpsol`` (IPOPT, limited-memory Hessian) as a
``casadi.Callback`` with ``get_jacobian``.

**Peak.** The load is sampled at every step end (``t_n = n h``, as :class:`~.worst_case.PeakProblem`
samples it). The peak ``max_n s_n`` is non-smooth, so the NLP is solved twice:

1. maximise the Kreisselmeier-Steinhauser aggregate ``KS = (1/rho) log sum_n exp(rho s_n)``,
   ``rho = KAPPA / scale`` (:data:`~.worst_case.KAPPA`, ``scale`` the start's peak increment), a smooth
   upper bound of the peak: ``max s <= KS <= max s + log(N M) / rho``;
2. the active time point (an epigraph ``max t`` s.t. ``t <= s_(n*)`` with ``n*`` the sample of the
   phase-1 optimum's peak), warm-started, repeated while ``n*`` moves (at most
   :data:`ACTIVE_PASSES` times). Its objective is a *lower* bound of the peak of its own solution
   (``s_(n*) <= max s``), so the returned peak is at least the optimised value; and where the peak of
   the solution is attained at ``n*`` alone, the peak equals ``s_(n*)`` in a neighbourhood (the other
   samples stay below by continuity), so a local maximiser of ``s_(n*)`` is one of the peak itself.
   The best of the solves by true peak is returned.

The value reported is the true peak of the returned input on the NLP's model (``nlp_value``); the
caller (:func:`.worst_case_searches.search_rudder`) re-simulates that input with the full model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..analysis import balanced as bal
from .graphs import LAG_OUTPUTS
from .linearise import IntegralTrim
from .partitioned import PartitionedModel
from .simulate import ROS34PW2
from .worst_case import KAPPA, signed

#: lag outputs of the reduced lag system within this fraction of the full one's range (per output,
#: the start input's motion): 1e-4, a tenth of the 1e-3 the re-simulated peak must meet
LAG_TOL = 1e-4
#: weights and errors of the lag outputs (inputs) are taken against at least this fraction of the largest
#: one's range (RMS): outputs the start input hardly excites do not drive the reduction
LAG_FLOOR = 1e-3
#: candidate orders of the balanced truncation (the smallest that meets LAG_TOL is taken)
LAG_ORDERS = (4, 6, 8, 12, 16, 20, 24, 32, 40, 48, 64, 80, 96, 128)
#: IPOPT's constraint violation tolerance (scaled continuity defects, rate-node defects over the travel)
CONSTR_VIOL_TOL = 1e-9
#: further IPOPT options (``"ipopt.<name>": value``), e.g. for a study of its linear solver
IPOPT_OPTIONS: dict = {}
#: L-BFGS history of IPOPT's limited-memory Hessian (its default is 6)
LBFGS_HISTORY = 6
#: IPOPT's tolerance in phase 1 (KS aggregate; the scaled objective is the aggregate over the start's
#: peak increment, so 1e-5 of it)
KS_TOL = 1e-5
#: largest integration step of the first (KS) phase, s: it only has to bring the active-point phase
#: near the optimum, which then runs on the fine step (``step``) from its solution (warm-started)
COARSE_STEP = 0.05
#: IPOPT warm start of phase 2 from phase 1's primal and dual solution (small barrier parameter and
#: bound pushes: the start is already near the optimum, often with the controls at their bounds)
WARM_START = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6, "ipopt.warm_start_bound_push": 1e-9,
              "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9}
#: at most this many active-time-point solves (phase 2)
ACTIVE_PASSES = 3


@dataclass
class ReducedRudderModel:
    """The NLP's model: ``x = {x_s; xi}`` (rigid/elastic states, balanced lag states).

    ``rhs(x, delta)`` (``delta`` the rudder increment, rad) and ``load(x, delta)`` are CasADi Functions;
    ``rhs_jac`` and ``load_jac`` add their exact jacobians in ``x`` and ``delta`` (AD of the inline graph,
    unit seeds); ``x0`` the trim state; ``J0`` the exact jacobian ``d rhs / dx`` at the trim.
    """

    rhs: ca.Function
    load: ca.Function
    rhs_jac: ca.Function
    load_jac: ca.Function
    x0: np.ndarray
    J0: np.ndarray
    n_full: int
    lag_full: int
    lag_order: int
    lag_error: float
    hsv: np.ndarray
    state_names: list[str]


def _trapezoid(A: np.ndarray, B: np.ndarray, U: np.ndarray, h: float) -> np.ndarray:
    """States of ``x' = A x + B u(t)`` from 0 by the trapezoidal rule, ``u`` sampled every ``h`` (nt, nu)."""
    n = A.shape[0]
    lu = sla.lu_factor(np.eye(n) - 0.5 * h * A)
    Ap = np.eye(n) + 0.5 * h * A
    BU = (U @ B.T) * (0.5 * h)
    X = np.zeros((U.shape[0], n))
    for i in range(U.shape[0] - 1):
        X[i + 1] = sla.lu_solve(lu, Ap @ X[i] + BU[i] + BU[i + 1])
    return X


def reduce_lag(point: IntegralTrim, load: str, XS: np.ndarray, h: float, tol: float = LAG_TOL,
               load_range: float | None = None):
    """Balanced truncation of the lag system (module docstring): ``(W, V, hsv, error)``.

    ``XS`` (nt, nS): rigid/elastic states of a full-model simulation every ``h`` (its ``etadot`` and
    their rates weight the inputs and drive the order check). ``W, V`` (nA, r) with ``W^T V = I``;
    ``error``: the largest lag-output error of the order taken over each output's range (the load's lag
    part against at least :data:`LAG_FLOOR` of ``load_range``, the range of the whole load in that
    simulation: a lag part that small does not matter to the load).
    """
    pm = PartitionedModel.of(point.model)
    m = point.model
    nA, nE = pm.nA, pm.nuA // 2
    if nA == 0 or nE == 0:  # no lag states, or nothing drives them: no lag dynamics to keep
        return np.zeros((nA, 0)), np.zeros((nA, 0)), np.zeros(0), 0.0
    s_ref = pm.speed_ratio(np.asarray(point.model.layouts.split_lag(np.asarray(point.trim.x, float))[0], float))
    A = s_ref * (pm.R_dense if pm.R_dense is not None else
                 (pm.R_T.toarray() + _dense_rows(pm)))
    B = pm.scaled_E(s_ref)
    c = _load_row(point, load)
    C = np.vstack([pm.Phi.T @ pm.D, (c @ pm.D)[None, :]])
    ed = XS[:, m.state["eta_dot"]]
    edd = np.gradient(ed, h, axis=0)
    UA = np.hstack([ed, edd])
    Xf = _trapezoid(A, B, UA, h)
    Yf = Xf @ C.T
    rng = np.ptp(Yf, axis=0)
    w_in = np.sqrt(np.mean(UA**2, axis=0))
    w_in = np.maximum(w_in, LAG_FLOOR * max(w_in.max(), 1e-300))
    # an output the motion hardly excites (a symmetric mode's force under a rudder input) is weighted,
    # and its error measured, against LAG_FLOOR of the largest generalised lag force's range
    nz = pm.nz
    w_out = rng.copy()
    w_out[:nz] = np.maximum(rng[:nz], LAG_FLOOR * max(rng[:nz].max(), 1e-300))
    w_out[nz:] = np.maximum(rng[nz:], LAG_FLOOR * (load_range or 0.0))
    w_out[w_out <= 0] = 1.0
    Bw, Cw = B * w_in[None, :], C / w_out[:, None]
    split = bal.stable_unstable_split(A, Bw, Cw)
    if split.Au.shape[0]:
        raise ValueError("the lag system has unstable poles: no balanced truncation of its lag states")
    LP, LQ = bal.gramian_factors(split.As, split.Bs, split.Cs, split.schur_s)
    proj = bal.square_root_balancing(LP, LQ)
    err = np.inf
    r = 0
    for r in [k for k in LAG_ORDERS if k < proj.order] + [proj.order]:
        W, V = proj.W[:, :r], proj.V[:, :r]
        Xr = _trapezoid(W.T @ A @ V, W.T @ B, UA, h)
        err = float(np.max(np.abs(Xr @ (C @ V).T - Yf).max(axis=0) / w_out))
        if err < tol:
            break
    return proj.W[:, :r], proj.V[:, :r], proj.hsv, err


def _dense_rows(pm: PartitionedModel) -> np.ndarray:
    R = np.zeros((pm.nA, pm.nA))
    R[pm.dense_rows] = pm.R_F
    return R


def _load_row(point: IntegralTrim, load: str) -> np.ndarray:
    """``d y_load / d L`` (nodal loads per q at the state's speed) at the trim: the load's lag weights."""
    m = point.model
    pm = PartitionedModel.of(m)
    k = m.outputs.names.index(load)
    L = ca.MX.sym("L", pm.Phi.shape[0])
    xs = ca.MX.sym("x_s", pm.nS)
    u = ca.MX.sym("u", m.inputs.size)
    y = m.lag_equations(xs, u, L)["y"][k]
    J = ca.Function("dy_dL", [xs, u, L], [ca.jacobian(y, L)])
    return np.asarray(J(point.model.layouts.split_lag(np.asarray(point.trim.x, float))[0], point.trim.u, np.zeros(L.shape[0]))).ravel()


def _lag_graph(m, xs, u, L) -> dict:
    """``xdot, y, etadd`` of :meth:`IntegralModel.lag_equations`, with the model's ``core_lag`` graph inlined
    (its expressions instead of a call node: AD of the inline graph is several times faster, and the
    outputs not asked for are pruned)."""
    out = m.core_lag.call([xs, u, L, ca.DM(m.parameter_defaults)], True, False)
    return dict(zip(LAG_OUTPUTS, out))


def reduced_model(point: IntegralTrim, load: str, W: np.ndarray, V: np.ndarray, hsv: np.ndarray, lag_error: float,
                  control: str = "rudder") -> ReducedRudderModel:
    """The NLP's model: the model's rigid/elastic expressions with the lag states ``x_A = x_A,trim + V xi``
    (module docstring)."""
    m = point.model
    pm = PartitionedModel.of(m)
    nS, nA, nz = pm.nS, pm.nA, pm.nz
    r = V.shape[1]
    x0s, xA0 = m.layouts.split_lag(np.asarray(point.trim.x, float))
    u0 = np.asarray(point.trim.u, float)
    k = m.outputs.names.index(load)
    e = np.zeros(u0.size)
    e[m.inputs.index(control)] = 1.0
    Qz = pm.Phi @ np.linalg.inv(pm.Phi.T @ pm.Phi)  # Phi^T Qz = I (as in PartitionedModel)
    xs = ca.MX.sym("x_s", nS)
    xi = ca.MX.sym("xi", r)
    d = ca.MX.sym("delta")
    x = ca.vertcat(xs, xi)
    s = ca.norm_2(xs[pm._vb]) / pm.V0
    u = ca.DM(u0) + ca.DM(e) * d
    if nA:
        DA0 = pm.D @ xA0
        lagL = ca.DM(DA0) + (ca.mtimes(ca.DM(pm.D @ V), xi) if r else 0)
    else:
        lagL = ca.DM.zeros(pm.Phi.shape[0])
    # the rigid/elastic rows see the lag states only through zeta = Phi^T D x_A (nz numbers): their
    # jacobian is taken in (x_s, zeta, delta) and chained with d zeta / d xi = Phi^T D V (nz + nS + 1
    # directions through the model's graph instead of n + 1)
    zeta = ca.MX.sym("zeta", nz)
    sz = ca.norm_2(xs[pm._vb]) / pm.V0
    ex = _lag_graph(m, xs, u, ca.mtimes(ca.DM(Qz), zeta / sz))
    gout = ca.vertcat(ex["xdot"], ex["etadd"]) if pm.nuA else ex["xdot"]
    xsz = ca.vertcat(xs, zeta, d)
    G = ca.Function("rudder_core", [xs, zeta, d], [gout])
    GJ = ca.Function("rudder_core_jac", [xs, zeta, d], [gout, ca.jacobian(gout, xsz)])
    Cz0 = pm.Phi.T @ (pm.D @ xA0) if nA else np.zeros(nz)
    Cz = pm.Phi.T @ (pm.D @ V) if r else np.zeros((nz, 0))
    zeta_x = ca.DM(Cz0) + (ca.mtimes(ca.DM(Cz), xi) if r else 0)

    def assemble(go, Jg=None):
        xs_dot = go[:nS]
        parts = [xs_dot]
        if Jg is not None:
            Jx, Jz, Jd = Jg[:, :nS], Jg[:, nS:nS + nz], Jg[:, nS + nz]
            Jrows = [ca.horzcat(Jx[:nS, :], *([ca.mtimes(Jz[:nS, :], ca.DM(Cz))] if r else []), Jd[:nS])]
        if r:
            nE = pm.nuA // 2
            etadd = go[nS:]
            sel = np.zeros((nE, nS))
            sel[np.arange(nE), np.arange(nS)[m.state["eta_dot"]]] = 1.0
            ed = ca.mtimes(ca.DM(sel), xs)
            RA0 = (pm.R_dense @ xA0) if pm.R_dense is not None else (pm.R_T @ xA0 + _dense_rows(pm) @ xA0)
            Ar = W.T @ (pm.R_dense @ V if pm.R_dense is not None else pm.R_T @ V + _dense_rows(pm) @ V)
            B1, B2 = W.T @ pm.E[:, :nE], W.T @ pm.E[:, nE:]
            lin = ca.DM(W.T @ RA0) + ca.mtimes(ca.DM(Ar), xi) + ca.mtimes(ca.DM(B1), ed)
            parts.append(s * lin + ca.mtimes(ca.DM(B2), etadd))
            if Jg is not None:
                vb = np.zeros((3, nS))
                vb[np.arange(3), np.arange(nS)[pm._vb]] = 1.0
                ds = ca.mtimes(ca.DM(vb).T, xs[pm._vb]).T / (s * pm.V0 * pm.V0)  # d s / d x_s (1, nS)
                Je = Jx[nS:, :], Jz[nS:, :], Jd[nS:]
                Jrows.append(ca.horzcat(ca.mtimes(lin, ds) + s * ca.DM(B1 @ sel) + ca.mtimes(ca.DM(B2), Je[0]),
                                        s * ca.DM(Ar) + ca.mtimes(ca.DM(B2), ca.mtimes(Je[1], ca.DM(Cz))),
                                        ca.mtimes(ca.DM(B2), Je[2])))
        out = ca.vertcat(*parts)
        return out if Jg is None else (out, ca.vertcat(*Jrows))

    xdot = assemble(G(xs, zeta_x, d))
    xdot_j, Jfull = assemble(*GJ(xs, zeta_x, d))
    y = _lag_graph(m, xs, u, lagL / s)["y"][k]
    f = ca.Function("rudder_rhs", [x, d], [xdot], ["x", "delta"], ["xdot"])
    g = ca.Function("rudder_load", [x, d], [y], ["x", "delta"], ["y"])
    xd = ca.vertcat(x, d)
    fj = ca.Function("rudder_rhs_jac", [x, d], [xdot_j, Jfull], ["x", "delta"], ["xdot", "J"])
    gj = ca.Function("rudder_load_jac", [x, d], [y, ca.jacobian(y, xd)], ["x", "delta"], ["y", "J"])
    xr0 = np.concatenate([x0s, np.zeros(r)])  # xi = 0 is x_A = x_A,trim
    J0 = np.asarray(fj(xr0, 0.0)[1])[:, :-1]
    names = m.layouts.structural.names + [f"xi_{i + 1}" for i in range(r)]
    return ReducedRudderModel(f, g, fj, gj, xr0, J0, m.state.size, nA, r, lag_error, hsv, names)


def interval_function(rm: ReducedRudderModel, dt: float, steps: int) -> ca.Function:
    """``F(x_k, delta_k, r_k) -> (x_(k+1), y (1, steps))``: ``steps`` ROS34PW2 steps of ``h = dt / steps`` with
    the constant ``W^-1`` (``delta`` deg, ``r`` deg/s; the load at every step end)."""
    tab = ROS34PW2
    h = dt / steps
    n = rm.x0.size
    Winv = ca.DM(np.linalg.inv(np.eye(n) - tab.gamma * h * rm.J0))
    x = ca.MX.sym("x", n)
    d = ca.MX.sym("delta")  # deg at the step start
    rate = ca.MX.sym("rate")  # deg/s
    deg = np.pi / 180
    c = tab.c
    U: list = []
    for j in range(tab.stages):
        Y = x + sum(tab.a[j, l] * U[l] for l in range(j) if tab.a[j, l])
        b = h * rm.rhs(Y, deg * (d + rate * c[j] * h)) + sum(tab.g[j, l] * U[l] for l in range(j) if tab.g[j, l])
        U.append(ca.mtimes(Winv, b))
    x1 = x + sum(tab.m[j] * U[j] for j in range(tab.stages))
    y1 = rm.load(x1, deg * (d + rate * h))
    step = ca.Function("ros34pw2_step", [x, d, rate], [x1, y1])
    acc = step.mapaccum("steps", steps)
    xk = ca.MX.sym("x_k", n)
    dk = ca.MX.sym("delta_k")
    rk = ca.MX.sym("r_k")
    drow = dk + rk * h * ca.DM(np.arange(steps)).T
    X, Yk = acc(xk, drow, ca.repmat(rk, 1, steps))
    return ca.Function("interval", [xk, dk, rk], [X[:, -1], Yk], ["x_k", "delta_k", "r_k"], ["x_next", "y"])


def interval_tangent_function(rm: ReducedRudderModel, dt: float, steps: int) -> ca.Function:
    """``Ft(x_k, delta_k, r_k) -> (x_(k+1), T, y, dy)``: :func:`interval_function` with the exact tangents of
    the discrete steps, ``T = d x_(k+1) / d(x_k, delta_k, r_k)`` (n, n + 2) and ``dy`` (steps, n + 2) the
    load samples' rows. The stage equations are differentiated with ``W`` fixed (as in
    :mod:`.sensitivity`): ``dU_i = W^-1 (h (f_x dY_i + f_delta ddelta_i) + sum_j g_ij dU_j)``; the stage
    jacobians come from the inline graph with unit seeds, and the tangent columns are dense matrix
    products (much cheaper than CasADi's directional derivatives of the chain with dense seeds)."""
    tab = ROS34PW2
    h = dt / steps
    n = rm.x0.size
    nw = n + 2
    Winv = ca.DM(np.linalg.inv(np.eye(n) - tab.gamma * h * rm.J0))
    x = ca.MX.sym("x", n)
    T = ca.MX.sym("T", n, nw)
    d = ca.MX.sym("delta")
    rate = ca.MX.sym("rate")
    dd = ca.MX.sym("ddelta", 1, nw)  # d delta(t_n) / d(x_k, delta_k, r_k)
    deg = np.pi / 180
    c = tab.c
    er = ca.DM.zeros(1, nw)
    er[0, n + 1] = 1.0
    U: list = []
    dU: list = []
    for j in range(tab.stages):
        Y = x + sum(tab.a[j, l] * U[l] for l in range(j) if tab.a[j, l])
        dY = T + sum(tab.a[j, l] * dU[l] for l in range(j) if tab.a[j, l])
        fj, Jj = rm.rhs_jac(Y, deg * (d + rate * c[j] * h))
        dfj = ca.mtimes(Jj[:, :n], dY) + deg * ca.mtimes(Jj[:, n], dd + c[j] * h * er)
        U.append(ca.mtimes(Winv, h * fj + sum(tab.g[j, l] * U[l] for l in range(j) if tab.g[j, l])))
        dU.append(ca.mtimes(Winv, h * dfj + sum(tab.g[j, l] * dU[l] for l in range(j) if tab.g[j, l])))
    x1 = x + sum(tab.m[j] * U[j] for j in range(tab.stages))
    T1 = T + sum(tab.m[j] * dU[j] for j in range(tab.stages))
    y1, Jy = rm.load_jac(x1, deg * (d + rate * h))
    dy1 = ca.mtimes(Jy[:, :n], T1) + deg * Jy[:, n] * (dd + h * er)
    step = ca.Function("ros34pw2_step_tangent", [x, T, d, rate, dd], [x1, T1, y1, dy1])
    acc = step.mapaccum("steps_tangent", steps, 2)
    xk = ca.MX.sym("x_k", n)
    dk = ca.MX.sym("delta_k")
    rk = ca.MX.sym("r_k")
    T0 = ca.horzcat(ca.DM.eye(n), ca.DM.zeros(n, 2))
    jr = np.arange(steps) * h
    drow = dk + rk * ca.DM(jr).T
    ddrow = ca.DM.zeros(1, nw * steps)
    for i in range(steps):
        ddrow[0, i * nw + n] = 1.0
        ddrow[0, i * nw + n + 1] = jr[i]
    X, TT, Yk, dYk = acc(xk, T0, drow, ca.repmat(rk, 1, steps), ddrow)
    return ca.Function("interval_tangent", [xk, dk, rk], [X[:, -1], TT[:, -nw:], Yk, ca.reshape(dYk, nw, steps).T],
                       ["x_k", "delta_k", "r_k"], ["x_next", "T", "y", "dy"])


class _ShootingJacobian(ca.Callback):
    """Sparse jacobians ``d g / d w`` and ``d y / d w`` of :class:`_Shooting` (from the interval tangents)."""

    def __init__(self, owner: "_Shooting", name: str, opts: dict) -> None:
        ca.Callback.__init__(self)
        self.o = owner
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 3

    def get_n_out(self) -> int:
        return 2

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense([self.o.nvar, self.o.ng, self.o.ny][i], 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return self.o.jac_sparsity[i]

    def eval(self, arg):
        return list(self.o.jacobians(np.asarray(arg[0]).ravel()))


class _Shooting(ca.Callback):
    """``w -> (g, y)``: the continuity and rate-node constraints and the load samples of the multiple-shooting
    NLP (decisions ``w = {vec xi_X (n, N), delta (N), r (N)}``, node states ``X_k = X_ref,k + S xi_k``), with
    the exact jacobian (:class:`_ShootingJacobian`) for IPOPT."""

    def __init__(self, F: ca.Function, Ft: ca.Function, x0: np.ndarray, Xref: np.ndarray, S: np.ndarray, N: int,
                 M: int, dt: float, travel: float, threads: int = 1) -> None:
        ca.Callback.__init__(self)
        par = ("thread", int(threads)) if threads > 1 else ()
        self.F, self.Ft, self.Fm, self.Ftm = F, Ft, F.map(N, *par), Ft.map(N, *par)
        self.x0, self.Xref, self.S, self.N, self.M, self.dt, self.travel = x0, Xref, S, N, M, dt, travel
        n = self.n = x0.size
        self.nvar = n * N + 2 * N
        self.ng = n * N + N
        self.ny = N * M
        self.jac_evals = self.value_evals = 0
        self.jac_seconds = self.value_seconds = 0.0
        self.jac_sparsity = self._patterns()
        self._vcache: tuple = (None, None)
        self._jcache: tuple = (None, None)
        self.construct("rudder_shooting", {})

    def _split(self, w: np.ndarray):
        n, N = self.n, self.N
        Xi = w[:n * N].reshape(N, n)
        X = self.Xref + Xi * self.S[None, :]
        D = w[n * N:n * N + N]
        R = w[n * N + N:]
        Xs = np.vstack([self.x0[None, :], X[:-1]])
        Ds = np.concatenate([[0.0], D[:-1]])
        return X, D, R, Xs, Ds

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 2

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.nvar, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense([self.ng, self.ny][i], 1)

    def values(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = w.tobytes()
        if self._vcache[0] == key:
            return self._vcache[1]
        t0 = time.perf_counter()
        X, D, R, Xs, Ds = self._split(w)
        Xe, Y = self.Fm(Xs.T, Ds[None, :], R[None, :])
        defect = (np.asarray(Xe).T - X) / self.S[None, :]
        rate_def = (D - Ds - R * self.dt) / self.travel
        out = np.concatenate([defect.ravel(), rate_def]), np.asarray(Y).reshape(self.N, self.M).ravel()
        self._vcache = (key, out)
        self.value_evals += 1
        self.value_seconds += time.perf_counter() - t0
        return out

    def eval(self, arg):
        g, y = self.values(np.asarray(arg[0]).ravel())
        return [g, y]

    def _blocks(self):
        """Row/column index blocks of the jacobians (the same for the pattern and the values)."""
        n, N = self.n, self.N
        xcol = lambda k: n * k + np.arange(n)  # noqa: E731  xi_(k+1)'s columns
        dcol, rcol = n * N, n * N + N
        return xcol, dcol, rcol

    def _patterns(self) -> list:
        n, N, M = self.n, self.N, self.M
        out = []
        for J in self._assemble(np.ones((N, n, n + 2)), np.ones((N, M, n + 2))):
            J = J.tocoo()
            out.append(ca.Sparsity.triplet(J.shape[0], J.shape[1], J.row.tolist(), J.col.tolist()))
        return out

    def _assemble(self, T: np.ndarray, dY: np.ndarray):
        import scipy.sparse as sp

        n, N, M, S = self.n, self.N, self.M, self.S
        xcol, dcol, rcol = self._blocks()
        rg, cg, vg, ry, cy, vy = [], [], [], [], [], []

        def put(rows, cols, vals, R_, C_, V_):
            rr, cc = np.meshgrid(rows, cols, indexing="ij")
            R_.append(rr.ravel())
            C_.append(cc.ravel())
            V_.append(np.asarray(vals).ravel())

        for k in range(N):
            rows = n * k + np.arange(n)
            yrows = M * k + np.arange(M)
            if k:
                put(rows, xcol(k - 1), T[k][:, :n] * S[None, :] / S[:, None], rg, cg, vg)
                put(rows, [dcol + k - 1], T[k][:, n] / S, rg, cg, vg)
                put(yrows, xcol(k - 1), dY[k][:, :n] * S[None, :], ry, cy, vy)
                put(yrows, [dcol + k - 1], dY[k][:, n], ry, cy, vy)
            put(rows, xcol(k), -np.eye(n), rg, cg, vg)
            put(rows, [rcol + k], T[k][:, n + 1] / S, rg, cg, vg)
            put(yrows, [rcol + k], dY[k][:, n + 1], ry, cy, vy)
            # rate rows: (delta_k - delta_(k-1) - r_k dt) / travel
            rr = n * N + k
            put([rr], [dcol + k], 1.0 / self.travel, rg, cg, vg)
            if k:
                put([rr], [dcol + k - 1], -1.0 / self.travel, rg, cg, vg)
            put([rr], [rcol + k], -self.dt / self.travel, rg, cg, vg)
        cat = np.concatenate
        Jg = sp.csc_matrix((cat(vg), (cat(rg), cat(cg))), shape=(self.ng, self.nvar))
        Jy = sp.csc_matrix((cat(vy), (cat(ry), cat(cy))), shape=(self.ny, self.nvar))
        return Jg, Jy

    def jacobians(self, w: np.ndarray) -> tuple[ca.DM, ca.DM]:
        key = w.tobytes()
        if self._jcache[0] == key:  # IPOPT's jac_g and grad_f at the same point
            return self._jcache[1]
        t0 = time.perf_counter()
        X, D, R, Xs, Ds = self._split(w)
        _, TT, _, dYY = self.Ftm(Xs.T, Ds[None, :], R[None, :])  # the intervals side by side
        nw = self.n + 2
        T = np.asarray(TT).reshape(self.n, self.N, nw).transpose(1, 0, 2)
        dY = np.asarray(dYY).reshape(self.M, self.N, nw).transpose(1, 0, 2)
        out = []
        for J, sp_ in zip(self._assemble(T, dY), self.jac_sparsity):
            J.sort_indices()
            if J.nnz != sp_.nnz():
                raise RuntimeError("shooting jacobian: structure changed")
            out.append(ca.DM(sp_, J.data))
        self.jac_evals += 1
        self.jac_seconds += time.perf_counter() - t0
        self._jcache = (key, (out[0], out[1]))
        return out[0], out[1]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _ShootingJacobian(self, name, opts)  # kept alive with the callback
        return self._jac


def chain(F: ca.Function, x0: np.ndarray, p: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Single shooting of node values ``p`` (deg) with the interval function: node states (N + 1, n) and the
    load samples (N M,)."""
    dn = np.concatenate([[0.0], np.asarray(p, float)])
    Xs, Ys = [np.asarray(x0, float)], []
    for k in range(dn.size - 1):
        xn, yk = F(Xs[-1], dn[k], (dn[k + 1] - dn[k]) / dt)
        Xs.append(np.asarray(xn).ravel())
        Ys.append(np.asarray(yk).ravel())
    return np.array(Xs), np.concatenate(Ys)


@dataclass
class OCPResult:
    """The NLP's optimum: node values ``p`` (deg, nodes 1..N), its peak on the NLP's model and the figures."""

    p: np.ndarray
    nlp_value: float
    nlp_time: float
    start_nlp_value: float
    info: dict = field(default_factory=dict)


def solve_rudder_ocp(point: IntegralTrim, load: str, sense: str, duration: float, travel: float, rate: float,
                     nodes: int, p0: np.ndarray, start_states: np.ndarray, step: float = 0.02,
                     trim_value: float | None = None, max_iter: int = 150, tol: float = 1e-7,
                     progress=None, states_step: float | None = None, threads: int = 1,
                     start_load_range: float | None = None, coarse_step: float | None = COARSE_STEP) -> OCPResult:
    """Direct multiple shooting of the reduced model with IPOPT (module docstring).

    ``p0`` (deg at the ``nodes`` nodes): the start input (rate-limited, inside the travel);
    ``start_states`` (nt, nS): the full model's rigid/elastic states under ``p0`` every ``states_step``
    (default ``step``; they weight and check the lag reduction; ``start_load_range``: the range of the load
    in that simulation); ``step``: the largest integration step
    inside an interval; ``threads``: the intervals evaluated in parallel (CasADi's threaded map);
    ``coarse_step``: the step of the first (KS) phase when larger than ``step`` (the node states and
    controls mean the same on both grids, so its solution and multipliers warm-start the active-point
    phase on ``step``; None: one grid).
    """
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    dt = duration / nodes
    M = max(1, int(np.ceil(dt / step - 1e-9)))
    h = dt / M
    W, V, hsv, lag_err = reduce_lag(point, load, start_states, states_step or step, load_range=start_load_range)
    rm = reduced_model(point, load, W, V, hsv, lag_err)
    n = rm.x0.size
    F = interval_function(rm, dt, M)
    t_build = time.perf_counter() - t0
    say(f"NLP model: {n} states ({rm.lag_order} balanced lag states of {rm.lag_full}, lag error "
        f"{lag_err:.1e}), {nodes} intervals x {M} ROS34PW2 steps of {h:.4f} s")
    # start trajectory (single-shooting evaluation of the start input on the NLP's model)
    p0 = np.asarray(p0, float)
    r0 = np.diff(np.concatenate([[0.0], p0])) / dt
    Xs, Y0 = chain(F, rm.x0, p0, dt)
    y_trim = float(rm.load(rm.x0, 0.0)) if trim_value is None else float(trim_value)
    s0, _ = signed(Y0, None, sense)
    scale = max(float(np.max(np.abs(Y0 - y_trim))), 1e-9 * max(abs(y_trim), 1.0))
    rho = KAPPA / scale
    S = np.maximum(np.ptp(Xs, axis=0), 1e-6 * (1.0 + np.abs(rm.x0)))
    # decisions w = {vec xi_X (n, N), delta (N) deg, r (N) deg/s}; node states X_k = X_ref,k + S xi_k
    phases = {"build": t_build}
    tp = time.perf_counter()
    Ft = interval_tangent_function(rm, dt, M)
    shoot = _Shooting(F, Ft, rm.x0, Xs[1:], S, nodes, M, dt, travel, threads)
    w = ca.MX.sym("w", shoot.nvar)
    g, yv = shoot(w)

    def signed_samples(y):
        return {"max": y, "min": -y, "abs": ca.vertcat(y, -y)}[sense]

    sv = signed_samples(yv)
    c0 = float(np.max(s0))
    Mc = max(1, int(np.ceil(dt / coarse_step - 1e-9))) if coarse_step else M
    if Mc < M:  # the KS phase on the coarse grid
        shoot_ks = _Shooting(interval_function(rm, dt, Mc), interval_tangent_function(rm, dt, Mc), rm.x0, Xs[1:], S,
                             nodes, Mc, dt, travel, threads)
        g_ks, yv_ks = shoot_ks(w)
    else:
        Mc, shoot_ks, g_ks, yv_ks = M, shoot, g, yv
    ks = c0 + ca.logsumexp(rho * (signed_samples(yv_ks) - c0)) / rho
    lbw = np.concatenate([np.full(n * nodes, -np.inf), np.full(nodes, -travel), np.full(nodes, -rate)])
    ubw = -lbw
    opts = {"ipopt.hessian_approximation": "limited-memory", "ipopt.limited_memory_max_history": LBFGS_HISTORY,
            "ipopt.max_iter": max_iter, "ipopt.tol": tol,
            "ipopt.constr_viol_tol": CONSTR_VIOL_TOL, "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
            **IPOPT_OPTIONS}
    wstart = np.concatenate([np.zeros(n * nodes), p0, r0])
    iters = 0
    stats = []
    # phase 1 only has to bring the active-point phase near the optimum: a looser tolerance
    sol_ks = ca.nlpsol("rudder_ks", "ipopt", {"x": w, "f": -(ks - c0) / scale, "g": g_ks},
                       dict(opts, **{"ipopt.tol": max(tol, KS_TOL)}))
    say("IPOPT, phase 1 (KS aggregate)")
    phases["setup"] = time.perf_counter() - tp
    tp = time.perf_counter()
    res = sol_ks(x0=wstart, lbx=lbw, ubx=ubw, lbg=0, ubg=0)
    phases["phase1"] = time.perf_counter() - tp
    tp = time.perf_counter()
    st = sol_ks.stats()
    timing = {k[7:]: round(v, 3) for k, v in st.items() if k.startswith("t_wall_") and v}
    iters += st["iter_count"]
    stats.append(("ks", st["return_status"], st["iter_count"]))
    best_w = np.asarray(res["x"]).ravel()
    lam_g, lam_x = res["lam_g"], res["lam_x"]

    def peak(wv):
        s, _ = signed(shoot.values(wv)[1], None, sense)
        return float(np.max(s)), int(np.argmax(s))

    best_peak, j_act = peak(best_w)
    say(f"  {st['return_status']} in {st['iter_count']} iterations ({Mc} steps per interval): peak measure "
        f"{best_peak:.6g} ({shoot_ks.jac_evals} jacobians, {shoot_ks.jac_seconds:.1f} s; IPOPT wall seconds {timing})")
    if shoot_ks is not shoot:
        best_peak = -np.inf  # the fine grid's value of the coarse solution is not a solve of the fine NLP
    seen = set()
    for _ in range(ACTIVE_PASSES):
        if j_act in seen:
            break
        seen.add(j_act)
        sol_a = ca.nlpsol("rudder_active", "ipopt", {"x": w, "f": -(sv[j_act] - c0) / scale, "g": g},
                          dict(opts, **WARM_START))
        res = sol_a(x0=best_w, lam_g0=lam_g, lam_x0=lam_x, lbx=lbw, ubx=ubw, lbg=0, ubg=0)
        st = sol_a.stats()
        iters += st["iter_count"]
        stats.append(("active", st["return_status"], st["iter_count"]))
        wv = np.asarray(res["x"]).ravel()
        pk, j_new = peak(wv)
        say(f"IPOPT, phase 2 (active time point t = {(j_act % (nodes * M) + 1) * h:.2f} s): {st['return_status']} in "
            f"{st['iter_count']} iterations: peak measure {pk:.6g}")
        if pk >= best_peak:
            best_w, best_peak, lam_g, lam_x = wv, pk, res["lam_g"], res["lam_x"]
        j_act = j_new
    phases["phase2"] = time.perf_counter() - tp
    gv, Yb = shoot.values(best_w)
    sb, _ = signed(Yb, None, sense)
    jb = int(np.argmax(sb)) % Yb.size
    p = best_w[n * nodes:n * nodes + nodes].copy()
    info = {"method": "multiple shooting", "intervals": nodes, "steps_per_interval": M, "step_s": h,
            "ks_phase_steps_per_interval": Mc,
            "integrator": "ROS34PW2 with constant W (reduced model's exact jacobian at the trim)", "threads": int(threads),
            "states": n, "reduced_from": rm.n_full, "lag_states": rm.lag_order, "lag_states_full": rm.lag_full,
            "lag_reduction": ("balanced truncation (square root) of the lag system, inputs etadot/etaddot, outputs "
                              "generalised lag forces and the load's lag part, weighted by the start input's motion")
            if rm.lag_full else "none (no lag states)",
            "lag_output_error": rm.lag_error, "solver": "ipopt", "hessian": "limited-memory",
            "peak": "KS aggregate, then the active time point", "rho": rho,
            "iterations": int(iters), "status": stats[-1][1], "solves": [list(s) for s in stats],
            "variables": int(shoot.nvar), "constraints": int(shoot.ng), "tol": tol,
            "jacobian_evaluations": shoot.jac_evals + (shoot_ks.jac_evals if shoot_ks is not shoot else 0),
            "jacobian_seconds": shoot.jac_seconds + (shoot_ks.jac_seconds if shoot_ks is not shoot else 0.0),
            "function_evaluations": shoot.value_evals + (shoot_ks.value_evals if shoot_ks is not shoot else 0),
            "function_seconds": shoot.value_seconds + (shoot_ks.value_seconds if shoot_ks is not shoot else 0.0),
            "ipopt_wall_seconds_phase1": timing, "phase_seconds": phases,
            "max_defect": float(np.abs(gv[:n * nodes]).max()), "max_rate_defect_deg": float(np.abs(gv[n * nodes:]).max() * travel),
            "constr_viol_tol": CONSTR_VIOL_TOL, "build_seconds": t_build,
            "start_nlp_value": float(Y0[int(np.argmax(s0)) % Y0.size])}
    _, Yc = chain(F, rm.x0, p, dt)  # the returned input chained from the trim: consistency of the solution
    sc, _ = signed(Yc, None, sense)
    info["chained_value"] = float(Yc[int(np.argmax(sc)) % Yc.size])
    info["wall_seconds"] = time.perf_counter() - t0
    return OCPResult(p, float(Yb[jb]), float((jb + 1) * h), info["start_nlp_value"], info)


__all__ = ["ACTIVE_PASSES", "CONSTR_VIOL_TOL", "LAG_FLOOR", "chain", "interval_tangent_function", "LAG_ORDERS", "LAG_TOL", "OCPResult", "ReducedRudderModel", "interval_function",
           "reduce_lag", "reduced_model", "solve_rudder_ocp"]
