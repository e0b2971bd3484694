"""The three worst-case searches of ``symaero worst-case``: encounter geometry, tuned 1-cos gust, rudder history.

Each builds the parameterised case (:mod:`.parameterised`), the exact-gradient peak problem
(:mod:`.worst_case`) and returns a :class:`~.worst_case.SearchResult` with the case's own figures in
``extra``:

* :func:`search_encounter`: Psi_V, gamma_V, Dz_V (optionally d_V and the wake age) in bounds; every
  simulation runs to the encounter's suggested duration (whole steps of 0.01 s, the default step of
  ``simulate --input wake-vortex``);
* :func:`search_gust`: the gradient H of the 1-cos gust (fixed amplitude or the CS-25.341 design gust
  ``U_ds(H)``), one step for all H (``2 H_min / V / 20``, the default step of the shortest gust), and the
  matched-filter bound (:mod:`.matched_filter`) with the tuned gust's energy;
* :func:`search_rudder`: the rudder history on ``nodes`` piecewise-linear intervals with the travel and
  rate limits, by direct multiple shooting of a reduced model with IPOPT (:mod:`.rudder_ocp`), checked by
  re-simulating its optimum with the full model (and polished there by single shooting if they differ
  by more than :data:`RESIMULATION_TOL`), or by single shooting on the full model with exact
  sensitivities; started from the best of the standard inputs (full-travel doublets and steps at the
  rate limit over a sweep of periods).
"""

from __future__ import annotations

import time

import numpy as np

from ..flight import cs25
from .encounter import WakeEncounter
from .linearise import IntegralTrim
from .matched_filter import gust_linear_model, matched_filter_bound, one_minus_cosine_energy
from .parameterised import (encounter_field, encounter_of, encounter_value, gust_input, rudder_input)
from .sensitivity import Sensitivity
from .simulate import WAKE_VORTEX_STEP
from .worst_case import PeakProblem, SearchResult, gradient_check, latin_hypercube, local_search, multistart

#: central-difference steps of the gradient check, per parameter kind (user units). The outputs are
#: smooth in the encounter and rudder parameters; truncation O(step^2 y''') and round-off eps |y| / step
#: balance near 1e-3 for loads of order 1e6 with derivatives of order 1e4-1e6 per unit (measured errors
#: 1e-8-1e-6). In H the history is piecewise smooth (the gust rate's corner at the trailing edge crosses
#: the samples), so its step is small enough not to straddle a sample: 1e-4 m (errors ~1e-9)
CHECK_STEPS = {"psi_v_deg": 1e-3, "gamma_v_deg": 1e-3, "dz_v_m": 1e-3, "d_v_m": 1e-3, "age_s": 1e-2,
               "gradient_m": 1e-4, "node_deg": 1e-3}


def _trim_value(point: IntegralTrim, load: str) -> float:
    return float(point.outputs()[load])


def search_encounter(point: IntegralTrim, load: str, sense: str, bounds: dict[str, tuple[float, float]],
                     base: WakeEncounter, starts: int = 1, autopilot: np.ndarray | None = None, check: bool = True,
                     progress=None) -> tuple[SearchResult, Sensitivity]:
    """Worst encounter over the parameters in ``bounds`` (user units, :data:`~.parameterised.ENCOUNTER_PARAMETERS`),
    the others as in ``base``."""
    names = list(bounds)
    lo = np.array([bounds[n][0] for n in names], float)
    hi = np.array([bounds[n][1] for n in names], float)
    sens = Sensitivity(point, len(names), [load], field=encounter_field(base, point.trim.altitude, names),
                       feedback=autopilot)
    length = float(np.ptp(point.model.surface_points()[:, 0]))
    dur = lambda p: encounter_of(base, names, p).suggested_duration(point.trim.speed, length)  # noqa: E731
    prob = PeakProblem(sens, dur, WAKE_VORTEX_STEP, sense, _trim_value(point, load), progress)
    design = latin_hypercube(max(3 * starts, 2 * len(names) + 1), lo, hi)
    res = multistart(prob, names, lo, hi, starts, design)
    res.extra.update(trim_value=prob.trim_value, duration=prob.duration(res.worst_p), step=prob.h)
    if check:
        res.extra["gradient_check"] = gradient_check(prob, res.worst_p, np.array([CHECK_STEPS[n] for n in names]))
    res.extra["case"] = encounter_of(base, names, res.worst_p).case_key
    res.extra["fixed"] = {n: encounter_value(base, n) for n in ("psi_v_deg", "gamma_v_deg", "dz_v_m", "d_v_m", "age_s")
                          if n not in names}
    return res, sens


def design_gust_amplitude(altitude: float, F_g: float):
    """``U(H) -> (U_ds, dU_ds/dH)`` of CS-25.341(a) (TAS at ``altitude``; :func:`symaero.flight.cs25.design_gust_velocity`)."""
    def amp(H: float) -> tuple[float, float]:
        U = cs25.design_gust_velocity(H, altitude, F_g)
        return U, U / (6.0 * H)

    return amp


def search_gust(point: IntegralTrim, load: str, sense: str, gradient: tuple[float, float], amplitude: float | None,
                F_g: float | None, starts: int = 2, check: bool = True, progress=None,
                bandwidth: float | None = None) -> tuple[SearchResult, Sensitivity]:
    """Tuned 1-cos gust over ``H`` in ``gradient`` (m): fixed ``amplitude`` (m/s) or, with ``F_g``, the
    CS-25 design gust; plus the matched-filter bound with the tuned gust's energy."""
    V = point.trim.speed
    amp = amplitude if amplitude is not None else design_gust_amplitude(point.trim.altitude, F_g)
    sens = Sensitivity(point, 1, [load], inputs=gust_input(point, amp), gust_tangents=True)
    h = min(0.05, 2.0 * gradient[0] / V / 20.0)
    T = 2.0 * gradient[1] / V + 3.0
    prob = PeakProblem(sens, T, h, sense, _trim_value(point, load), progress)
    lo, hi = np.array([gradient[0]]), np.array([gradient[1]])
    design = np.linspace(gradient[0], gradient[1], max(3 * starts, 3))[:, None]
    res = multistart(prob, ["gradient_m"], lo, hi, starts, design)
    Hw = float(res.worst_p[0])
    Uw = amp if not callable(amp) else amp(Hw)[0]
    res.extra.update(trim_value=prob.trim_value, amplitude=float(Uw), step=h, duration=T)
    if check:
        res.extra["gradient_check"] = gradient_check(prob, res.worst_p, np.array([CHECK_STEPS["gradient_m"]]))
    # matched-filter bound with the tuned gust's energy
    lin = gust_linear_model(point, [load])
    Om = bandwidth if bandwidth is not None else 2 * np.pi * V / cs25.GRADIENT_RANGE[0]
    E = one_minus_cosine_energy(Uw, Hw, V)
    bound = matched_filter_bound(lin, E, Om)
    tuned = abs(res.worst_value - prob.trim_value)
    res.extra.update(bound=bound, tuning_ratio=tuned / bound, bandwidth_rad_s=Om, energy=E,
                     tuned_increment=tuned)
    return res, sens


def rate_limited(target: np.ndarray, rate_dt: float) -> np.ndarray:
    """Node values following ``target`` (from 0) with steps of at most ``rate_dt``: the rate-limited
    actuator path at the nodes (piecewise linear in between, so the rate limit holds everywhere)."""
    out = np.zeros(target.size)
    prev = 0.0
    for k, v in enumerate(target):
        prev = prev + float(np.clip(v - prev, -rate_dt, rate_dt))
        out[k] = prev
    return out


def standard_rudder_inputs(duration: float, travel: float, rate: float, dt: float) -> list[tuple[str, float, np.ndarray]]:
    """Full-travel rudder steps and doublets (``+travel`` for half a period, ``-travel`` for the next, then
    zero), rate-limited at ``rate``, at the nodes ``k dt``, over a sweep of periods (1 ... 8 s; the step
    is held): ``(kind, period, node values)``."""
    tk = np.arange(1, int(round(duration / dt)) + 1) * dt
    out = [("step", 0.0, rate_limited(np.full(tk.size, travel), rate * dt))]
    for half in np.arange(0.5, 4.01, 0.5):
        target = np.where(tk <= half, travel, np.where(tk <= 2 * half, -travel, 0.0))
        out.append(("doublet", float(2 * half), rate_limited(target, rate * dt)))
    return out


def resimulate_rudder(point: IntegralTrim, load: str, inputs, p: np.ndarray, duration: float, step: float) -> dict:
    """The rudder history ``p`` simulated by the production integrator (:func:`.simulate.integrate_partitioned`,
    the same piecewise-linear input, half the step, outputs every ``step``): its load history's extremes."""
    from .partitioned import PartitionedModel
    from .simulate import ROS34PW2, integrate_partitioned

    pm = PartitionedModel.of(point.model)
    grid = np.arange(0.0, duration + 0.5 * step, step)

    def inp(times):
        h = inputs(times, p)
        return h.u, h.w

    XS, XA = integrate_partitioned(pm, ROS34PW2, np.asarray(point.trim.x, float), np.asarray(point.trim.u, float),
                                   grid, 0.5 * step, inp)
    U, Wg = inp(grid)
    y = pm.outputs(XS, XA, U, Wg)[:, point.model.outputs.names.index(load)]
    return {"max": float(y.max()), "min": float(y.min()), "step": 0.5 * step}


#: the NLP's peak and the production re-simulation's must agree to this fraction of the peak increment
#: (issue 12); beyond it the NLP's optimum is polished on the full model by single shooting
RESIMULATION_TOL = 1e-3


def sense_peak(y_max: float, y_min: float, sense: str) -> float:
    """The peak value of a history with extremes ``y_max``, ``y_min`` for ``sense`` (``abs``: the larger magnitude)."""
    return {"max": y_max, "min": y_min, "abs": y_max if abs(y_max) >= abs(y_min) else y_min}[sense]


def search_rudder(point: IntegralTrim, load: str, sense: str, duration: float, travel: float, rate: float,
                  nodes: int, check: bool = True, progress=None, step: float = 0.02, maxiter: int = 25,
                  method: str = "multiple-shooting", nlp_step: float | None = None, nlp_max_iter: int = 150,
                  threads: int = 1) -> tuple[SearchResult, Sensitivity]:
    """Optimal rudder history (deg at ``nodes`` piecewise-linear nodes) with travel ``travel`` (deg) and rate
    ``rate`` (deg/s) limits; started from the best standard input (:func:`standard_rudder_inputs`, each
    projected on the nodes and both signs).

    ``method``: ``"multiple-shooting"`` (default): direct multiple shooting of the reduced model with IPOPT
    (:func:`.rudder_ocp.solve_rudder_ocp`, integration step ``nlp_step``, default ``step``), its optimum
    re-simulated by the full model (and, if the NLP's peak and the re-simulation's differ by more than
    :data:`RESIMULATION_TOL` of the increment, polished on the full model by single shooting with at most
    ``maxiter`` SLSQP iterations); ``"single-shooting"``: SLSQP over the node values on the full model
    with exact sensitivities (``maxiter`` iterations). ``threads``: the NLP's intervals in parallel."""
    if method not in ("multiple-shooting", "single-shooting"):
        raise ValueError(f"rudder method '{method}' is not multiple-shooting or single-shooting")
    t_start = time.perf_counter()
    inputs = rudder_input(point, duration, nodes)
    sens = Sensitivity(point, nodes, [load], inputs=inputs)
    prob = PeakProblem(sens, duration, step, sense, _trim_value(point, load), progress)
    dt = duration / nodes
    # standard inputs on a fine node grid (0.05 s; their own simulations, forward only)
    fine_n = max(nodes, int(round(duration / 0.05)))
    fine = Sensitivity(point, fine_n, [load], inputs=rudder_input(point, duration, fine_n))
    fprob = PeakProblem(fine, duration, step, sense, prob.trim_value)
    std = []
    for kind, period, d in standard_rudder_inputs(duration, travel, rate, duration / fine_n):
        for sgn in (1.0, -1.0):
            v = fprob.evaluate(sgn * d, False, kind)[0]
            std.append({"kind": kind, "period_s": period, "sign": sgn, "value": v})
    best_std = max(std, key=lambda e: fprob.peak_measure(e["value"]))
    # the best standard input projected onto the search's nodes (rate-limited, inside the travel)
    kind = best_std["kind"]
    shapes = {(k, p): d for k, p, d in standard_rudder_inputs(duration, travel, rate, dt)}
    p0 = best_std["sign"] * shapes[(kind, best_std["period_s"])]
    # constraints: |p_k - p_(k-1)| <= rate dt (p_0 = 0), |p_k| <= travel (bounds)
    D = np.eye(nodes) - np.eye(nodes, k=-1)
    b = np.full(nodes, rate * dt)
    lo, hi = np.full(nodes, -travel), np.full(nodes, travel)
    names = [f"node_{k + 1}_deg" for k in range(nodes)]
    nlp = None
    if method == "single-shooting":
        res = multistart(prob, names, lo, hi, 1, p0[None, :], maxiter=maxiter, polish=6, constraints=((D, b), (-D, b)))
    else:
        from .rudder_ocp import solve_rudder_ocp

        v0, t0v = prob.evaluate(p0, False, "start")[:2]
        r0 = sens.run(p0, prob.duration(p0), step, tangent=False)
        ocp = solve_rudder_ocp(point, load, sense, duration, travel, rate, nodes, p0, r0.states[0],
                               step=nlp_step or step, trim_value=prob.trim_value, max_iter=nlp_max_iter,
                               progress=progress, states_step=step, threads=threads,
                               start_load_range=float(np.ptp(r0.y[:, 0])))
        nlp = dict(ocp.info)
        w = rate_limited(np.clip(ocp.p, -travel, travel), rate * dt)
        prob.evaluate(w, False, "nlp")
        rs = resimulate_rudder(point, load, inputs, w, duration, step)
        v_rs = sense_peak(rs["max"], rs["min"], sense)
        inc = max(abs(ocp.nlp_value - prob.trim_value), 1e-300)
        nlp.update(nlp_value=ocp.nlp_value, nlp_time=ocp.nlp_time, value=v_rs,
                   rel_difference=abs(v_rs - ocp.nlp_value) / inc, resimulation_tol=RESIMULATION_TOL,
                   polished=False)
        if nlp["rel_difference"] > RESIMULATION_TOL and maxiter > 0:
            # the reduced model differs from the full one by more than the tolerance: polish on the full
            # model (exact single-shooting gradients, the active time point) from the NLP's optimum
            local_search(prob, w, lo, hi, maxiter=min(maxiter, 2), polish=min(maxiter, 6), constraints=((D, b), (-D, b)))
            nlp["polished"] = True
        best = max(prob.log, key=lambda e: prob.peak_measure(e.value))
        # the NLP's wall time in units of one full-model forward simulation of the same length
        nlp["simulation_equivalents"] = nlp["wall_seconds"] / (prob.step_seconds * round(prob.duration(p0) / step))
        res = SearchResult(names, best.p, best.value, best.time, p0, v0, prob.log,
                           prob.simulations() + nlp["simulation_equivalents"], time.perf_counter() - t_start,
                           extra={"tangent_cost_ratio": prob.tangent_ratio if prob.tangent_times else None,
                                  "n_forward": len(prob.forward_times), "n_tangent": len(prob.tangent_times)})
    res.extra.update(trim_value=prob.trim_value, standard_inputs=std, best_standard=best_std,
                     node_times=inputs.node_times.tolist(), step=step, duration=prob.duration(res.worst_p),
                     standard_simulations=len(fprob.forward_times))
    # SLSQP meets its linear constraints to round-off: project onto them exactly (travel, then the rate
    # from the first node on) and keep the projection's true peak
    w = rate_limited(np.clip(res.worst_p, -travel, travel), rate * dt)
    if np.any(w != res.worst_p):
        v, tw = prob.evaluate(w, False, "project")[:2]
        res.worst_p, res.worst_value, res.worst_time = w, v, tw
        res.simulations = prob.simulations() + (nlp["simulation_equivalents"] if nlp is not None else 0.0)
    res.extra["resimulation"] = resimulate_rudder(point, load, inputs, w, duration, step)
    if nlp is not None:
        nlp["polished_value"] = res.worst_value if nlp["polished"] else None
        nlp["final_resimulated_value"] = sense_peak(res.extra["resimulation"]["max"], res.extra["resimulation"]["min"], sense)
        res.extra["nlp"] = nlp
    res.extra["limits"] = {"travel_deg": travel, "rate_deg_s": rate, "max_abs_deg": float(np.abs(w).max()),
                           "max_rate_deg_s": float(np.abs(np.diff(np.concatenate([[0.0], w]))).max() / dt),
                           "travel_active": bool(np.abs(w).max() >= travel * (1 - 1e-6)),
                           "rate_active": bool(np.abs(np.diff(np.concatenate([[0.0], w]))).max() >= rate * dt * (1 - 1e-6))}
    if check:
        k = np.argsort(-np.abs(w))[:3]  # the check on three nodes (each costs two simulations)
        res.extra["gradient_check"] = gradient_check(prob, w, np.full(nodes, CHECK_STEPS["node_deg"]), indices=k)
    res.wall_seconds = time.perf_counter() - t_start
    return res, sens


__all__ = ["CHECK_STEPS", "RESIMULATION_TOL", "design_gust_amplitude", "search_encounter", "search_gust", "search_rudder",
           "sense_peak", "standard_rudder_inputs"]
