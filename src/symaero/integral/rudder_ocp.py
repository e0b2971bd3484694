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
(``Function.map``), so the graph holds one copy of the model; IPOPT gets exact constraint jacobians
from it and a limited-memory Hessian.

**Peak.** The load is sampled at every step end (``t_n = n h``, as :class:`~.worst_case.PeakProblem`
samples it). The peak ``max_n s_n`` is non-smooth, so the NLP is solved twice:

1. maximise the Kreisselmeier-Steinhauser aggregate ``KS = (1/rho) log sum_n exp(rho s_n)``,
   ``rho = KAPPA / scale`` (:data:`~.worst_case.KAPPA`, ``scale`` the start's peak increment), a smooth
   upper bound of the peak: ``max s <= KS <= max s + log(N M) / rho``;
2. the active time point (an epigraph ``max t`` s.t. ``t <= s_(n*)`` with ``n*`` the sample of the
   phase-1 optimum's peak), warm-started, repeated while ``n*`` moves (at most
   :data:`ACTIVE_PASSES` times). Its objective is a *lower* bound of the peak of its own solution
   (``s_(n*) <= max s``), so the returned peak is at least the optimised value.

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
from .linearise import IntegralTrim
from .partitioned import PartitionedModel
from .simulate import ROS34PW2
from .worst_case import KAPPA, signed

#: lag outputs of the reduced lag system within this fraction of the full one's range (per output,
#: the start input's motion): 1e-4, a tenth of the 1e-3 the re-simulated peak must meet
LAG_TOL = 1e-4
#: candidate orders of the balanced truncation (the smallest that meets LAG_TOL is taken)
LAG_ORDERS = (4, 6, 8, 12, 16, 20, 24, 32, 40, 48, 64, 80, 96, 128)
#: at most this many active-time-point solves (phase 2)
ACTIVE_PASSES = 3


@dataclass
class ReducedRudderModel:
    """The NLP's model: ``x = {x_s; xi}`` (rigid/elastic states, balanced lag states).

    ``rhs(x, delta)`` (``delta`` the rudder increment, rad) and ``load(x, delta)`` are CasADi Functions;
    ``x0`` the trim state; ``J0`` the exact jacobian ``d rhs / dx`` at the trim.
    """

    rhs: ca.Function
    load: ca.Function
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


def reduce_lag(point: IntegralTrim, load: str, XS: np.ndarray, h: float, tol: float = LAG_TOL):
    """Balanced truncation of the lag system (module docstring): ``(W, V, hsv, error)``.

    ``XS`` (nt, nS): rigid/elastic states of a full-model simulation every ``h`` (its ``etadot`` and
    their rates weight the inputs and drive the order check). ``W, V`` (nA, r) with ``W^T V = I``;
    ``error``: the largest lag-output error of the order taken over each output's range.
    """
    pm = PartitionedModel.of(point.model)
    m = point.model
    nA, nE = pm.nA, pm.nuA // 2
    if nA == 0 or nE == 0:  # no lag states, or nothing drives them: no lag dynamics to keep
        return np.zeros((nA, 0)), np.zeros((nA, 0)), np.zeros(0), 0.0
    s_ref = pm.speed_ratio(np.asarray(point.trim.x[:pm.nS], float))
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
    w_in = np.where(w_in > 0, w_in, 1.0)
    w_out = np.where(rng > 0, rng, 1.0)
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
    return np.asarray(J(point.trim.x[:pm.nS], point.trim.u, np.zeros(L.shape[0]))).ravel()


def reduced_model(point: IntegralTrim, load: str, W: np.ndarray, V: np.ndarray, hsv: np.ndarray, lag_error: float,
                  control: str = "rudder") -> ReducedRudderModel:
    """The NLP's model: the model's rigid/elastic expressions with the lag states ``x_A = x_A,trim + V xi``
    (module docstring)."""
    m = point.model
    pm = PartitionedModel.of(m)
    nS, nA, nz = pm.nS, pm.nA, pm.nz
    r = V.shape[1]
    x0 = np.asarray(point.trim.x, float)
    xA0 = x0[nS:]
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
    z = ca.mtimes(ca.DM(pm.Phi.T), lagL) / s
    ex = m.lag_equations(xs, u, ca.mtimes(ca.DM(Qz), z))
    xs_dot = ex["xdot"]
    rhs = [xs_dot]
    if r:
        nE = pm.nuA // 2
        ed = xs[m.state["eta_dot"]]
        RA0 = (pm.R_dense @ xA0) if pm.R_dense is not None else (pm.R_T @ xA0 + _dense_rows(pm) @ xA0)
        Ar = W.T @ (pm.R_dense @ V if pm.R_dense is not None else pm.R_T @ V + _dense_rows(pm) @ V)
        B1, B2 = W.T @ pm.E[:, :nE], W.T @ pm.E[:, nE:]
        rhs.append(s * (ca.DM(W.T @ RA0) + ca.mtimes(ca.DM(Ar), xi) + ca.mtimes(ca.DM(B1), ed))
                   + ca.mtimes(ca.DM(B2), ex["etadd"]))
    xdot = ca.vertcat(*rhs)
    y = m.lag_equations(xs, u, lagL / s)["y"][k]
    f = ca.Function("rudder_rhs", [x, d], [xdot], ["x", "delta"], ["xdot"])
    g = ca.Function("rudder_load", [x, d], [y], ["x", "delta"], ["y"])
    xr0 = np.concatenate([x0[:nS], np.zeros(r)])
    if nA and r:
        xr0[nS:] = 0.0  # xi = 0 is x_A = x_A,trim
    J0 = np.asarray(ca.Function("J0", [x, d], [ca.jacobian(xdot, x)])(xr0, 0.0))
    names = m.state.names[:nS] + [f"xi_{i + 1}" for i in range(r)]
    return ReducedRudderModel(f, g, xr0, J0, m.state.size, nA, r, lag_error, hsv, names)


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
                     progress=None) -> OCPResult:
    """Direct multiple shooting of the reduced model with IPOPT (module docstring).

    ``p0`` (deg at the ``nodes`` nodes): the start input (rate-limited, inside the travel);
    ``start_states`` (nt, nS): the full model's rigid/elastic states under ``p0`` every ``step`` (they
    weight and check the lag reduction); ``step``: the largest integration step inside an interval.
    """
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    dt = duration / nodes
    M = max(1, int(np.ceil(dt / step - 1e-9)))
    h = dt / M
    W, V, hsv, lag_err = reduce_lag(point, load, start_states, step)
    rm = reduced_model(point, load, W, V, hsv, lag_err)
    n = rm.x0.size
    F = interval_function(rm, dt, M)
    t_build = time.perf_counter() - t0
    say(f"NLP model: {n} states ({rm.lag_order} balanced lag states of {rm.lag_full}, lag error "
        f"{lag_err:.1e}), {nodes} intervals x {M} ROS34PW2 steps of {h:.4f} s")
    # start trajectory (single-shooting evaluation of the start input on the NLP's model)
    p0 = np.asarray(p0, float)
    dn = np.concatenate([[0.0], p0])
    r0 = np.diff(dn) / dt
    Xs = [rm.x0]
    Ys = []
    for k in range(nodes):
        xn, yk = F(Xs[-1], dn[k], r0[k])
        Xs.append(np.asarray(xn).ravel())
        Ys.append(np.asarray(yk).ravel())
    Xs = np.array(Xs)
    Y0 = np.concatenate(Ys)
    y_trim = float(rm.load(rm.x0, 0.0)) if trim_value is None else float(trim_value)
    s0, _ = signed(Y0, None, sense)
    scale = max(float(np.max(np.abs(Y0 - y_trim))), 1e-9 * max(abs(y_trim), 1.0))
    rho = KAPPA / scale
    S = np.maximum(np.ptp(Xs, axis=0), 1e-6 * (1.0 + np.abs(rm.x0)))
    # decisions: xi_X (n, N) scaled node states 1..N, delta (N,) deg, r (N,) deg/s
    Xi = ca.MX.sym("xi_X", n, nodes)
    D = ca.MX.sym("delta", nodes)
    R = ca.MX.sym("r", nodes)
    Xref = ca.DM(Xs[1:].T)
    Sd = ca.DM(S)
    Xn = Xref + ca.repmat(Sd, 1, nodes) * Xi
    Xstart = ca.horzcat(ca.DM(rm.x0), Xn[:, :-1])
    Dstart = ca.vertcat(0.0, D[:-1])
    Fm = F.map(nodes)
    Xend, Yall = Fm(Xstart, Dstart.T, R.T)
    defect = (Xend - Xn) / ca.repmat(Sd, 1, nodes)
    rate_defect = (D - Dstart - R * dt) / travel
    g = ca.vertcat(ca.vec(defect), rate_defect)
    yv = ca.vec(Yall)  # samples in time order (interval-major)
    sv = {"max": yv, "min": -yv, "abs": ca.vertcat(yv, -yv)}[sense]
    c0 = float(np.max(s0))
    ks = c0 + ca.logsumexp(rho * (sv - c0)) / rho
    w = ca.vertcat(ca.vec(Xi), D, R)
    lbw = np.concatenate([np.full(n * nodes, -np.inf), np.full(nodes, -travel), np.full(nodes, -rate)])
    ubw = -lbw
    opts = {"ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": max_iter, "ipopt.tol": tol,
            "ipopt.constr_viol_tol": 1e-9, "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False}
    wstart = np.concatenate([np.zeros(n * nodes), p0, r0])
    samples = ca.Function("samples", [w], [yv])
    iters = 0
    stats = []
    tb = time.perf_counter()
    sol_ks = ca.nlpsol("rudder_ks", "ipopt", {"x": w, "f": -(ks - c0) / scale, "g": g}, opts)
    say(f"IPOPT, phase 1 (KS aggregate); nlpsol built in {time.perf_counter() - tb:.2f} s")
    res = sol_ks(x0=wstart, lbx=lbw, ubx=ubw, lbg=0, ubg=0)
    st = sol_ks.stats()
    say(str({k: (v, st.get("n_call_" + k[7:])) for k, v in st.items() if k.startswith("t_wall")}))
    iters += st["iter_count"]
    stats.append(("ks", st["return_status"], st["iter_count"]))
    best_w = np.asarray(res["x"]).ravel()
    lam_g, lam_x = res["lam_g"], res["lam_x"]

    def peak(wv):
        s, _ = signed(np.asarray(samples(wv)).ravel(), None, sense)
        return float(np.max(s)), int(np.argmax(s))

    best_peak, j_act = peak(best_w)
    say(f"  {st['return_status']} in {st['iter_count']} iterations: peak measure {best_peak:.6g}")
    seen = set()
    for _ in range(ACTIVE_PASSES):
        if j_act in seen:
            break
        seen.add(j_act)
        sol_a = ca.nlpsol("rudder_active", "ipopt", {"x": w, "f": -(sv[j_act] - c0) / scale, "g": g},
                          dict(opts, **{"ipopt.warm_start_init_point": "yes"}))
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
    gfun = ca.Function("g", [w], [g])
    gv = np.asarray(gfun(best_w)).ravel()
    Yb = np.asarray(samples(best_w)).ravel()
    sb, _ = signed(Yb, None, sense)
    jb = int(np.argmax(sb)) % Yb.size
    p = best_w[n * nodes:n * nodes + nodes].copy()
    info = {"method": "multiple shooting", "intervals": nodes, "steps_per_interval": M, "step_s": h,
            "integrator": "ROS34PW2 with constant W (reduced model's exact jacobian at the trim)",
            "states": n, "reduced_from": rm.n_full, "lag_states": rm.lag_order, "lag_states_full": rm.lag_full,
            "lag_reduction": ("balanced truncation (square root) of the lag system, inputs etadot/etaddot, outputs "
                              "generalised lag forces and the load's lag part, weighted by the start input's motion")
            if rm.lag_full else "none (no lag states)",
            "lag_output_error": rm.lag_error, "solver": "ipopt", "hessian": "limited-memory",
            "peak": "KS aggregate, then the active time point", "rho": rho,
            "iterations": int(iters), "status": stats[-1][1], "solves": [list(s) for s in stats],
            "variables": int(w.shape[0]), "constraints": int(g.shape[0]), "tol": tol,
            "max_defect": float(np.abs(gv[:n * nodes]).max()), "max_rate_defect_deg": float(np.abs(gv[n * nodes:]).max() * travel),
            "constr_viol_tol": 1e-9, "build_seconds": t_build,
            "start_nlp_value": float(Y0[int(np.argmax(s0)) % Y0.size])}
    info["wall_seconds"] = time.perf_counter() - t0
    return OCPResult(p, float(Yb[jb]), float((jb + 1) * h), info["start_nlp_value"], info)


__all__ = ["ACTIVE_PASSES", "LAG_ORDERS", "LAG_TOL", "OCPResult", "ReducedRudderModel", "interval_function",
           "reduce_lag", "reduced_model", "solve_rudder_ocp"]
