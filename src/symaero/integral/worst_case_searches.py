"""The three worst-case searches of ``symaero worst-case``: encounter geometry, tuned 1-cos gust, rudder history.

Each builds the parameterised case (:mod:`.parameterised`), the exact-gradient peak problem
(:mod:`.worst_case`) and returns a :class:`~.worst_case.SearchResult` with the case's own figures in
``extra``:

* :func:`search_encounter`: Psi_V, gamma_V, Dz_V (optionally d_V and the wake age) in bounds; every
  simulation runs to the encounter's suggested duration (whole steps of 0.01 s, the default step of
  ``simulate --input wake-vortex``); a 3 x 3 x 5 start grid and its refinement in Psi_V (the envelope's
  10 deg levels at the four best (gamma_V, Dz_V) pairs) screened at four times the step, two local
  searches (more if budget is left), within :data:`ENCOUNTER_BUDGET` simulation equivalents;
* :func:`search_gust`: the gradient H of the 1-cos gust (fixed amplitude or the CS-25.341 design gust
  ``U_ds(H)``), one step for all H (``2 H_min / V / 20``, the default step of the shortest gust), by
  :func:`tune_1d` (scan, bracket, Newton-secant on the exact derivative) within :data:`GUST_BUDGET`, and
  the matched-filter bound (:mod:`.matched_filter`) with the tuned gust's energy;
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
from .worst_case import PeakProblem, SearchResult, gradient_check, local_search, multistart, screening_design

#: steps of the gradient check's five-point central difference (:func:`~.worst_case.gradient_check`), per
#: parameter kind (user units). The outputs are smooth in the encounter and rudder parameters. Measured at
#: the Model-1 fin-root bending optimum (A30E-5H-09, the worst check before: 7.8e-6) against the exact
#: tangents, steps 4e-2 ... 1e-5: the two-point difference's error is truncation, h^2 y'''/6, falling
#: by 4 per halving (Psi_V: 3.1e-3 at 2e-2, 7.8e-6 at 1e-3, 7.8e-8 at 1e-4) down to the round-off floor
#: eps |y| / (h |y'|) ~ 1e-8 below 1e-4; the five-point stencil at 1e-3 gives 1.7e-10 (Psi_V),
#: 1.7e-10 (gamma_V), 8.8e-11 (Dz_V), its truncation h^4 y^(5)/30 and round-off balanced near 1e-3; at the
#: Model-4 HTP-root bending optimum (A30E-5H001, 5.6e-6 before) the same: two-point 5.6e-6 (Psi_V), five-point
#: 2.2e-10 (Psi_V), 2.1e-10 (gamma_V).
#: The issue's tolerance 1e-6 on a smooth output is thus four orders above the difference's own error at
#: these steps: the check measures the tangents (which agree to ~1e-10), not the difference formula.
#: In H the history is piecewise smooth: the gust rate's corner at a panel's trailing edge
#: (s = 2H) crosses a stage time inside the difference's interval (4 h wide) with probability ~ n_panels
#: x stages x 4 step / (V h) (430 panels, 4 stages, h = 2 H_min/V/20: ~0.8 at 1e-4 m, where Model 1 measured
#: 1.1e-4 once), so its step is 1e-6 m (probability ~8e-3; round-off eps |y| / (step |y'|) ~ 2e-8). Where a
#: corner sits exactly on a stage time (H = 2 H_min: 2 H / V is then 40 steps) the history has a kink in H
#: and :func:`~.worst_case.gradient_check` takes the matching one-sided difference (coarse Model 1, H = 40 m
#: of 20-40 m: central 8.8e-4, one-sided 2.8e-7)
CHECK_STEPS = {"psi_v_deg": 1e-3, "gamma_v_deg": 1e-3, "dz_v_m": 1e-3, "d_v_m": 1e-3, "age_s": 1e-2,
               "gradient_m": 1e-6, "node_deg": 1e-3}


def _trim_value(point: IntegralTrim, load: str) -> float:
    return float(point.outputs()[load])


#: simulation-equivalent budget of an encounter search (issue 12: within the cost of 30 simulations on
#: Model 1) and of a gust tuning (15)
ENCOUNTER_BUDGET = 30.0
GUST_BUDGET = 15.0
#: step of the encounter's start screening: four times the search's 0.01 s (ranking only). Measured on the
#: generic transport over the 105-point lattice Psi_V 30..90 step 10 x gamma_V -5/0/5 x Dz_V -10..10 step 5
#: for seven root loads (``benchmarks/bench_worst_case.py --landscape``): a run costs 0.27 simulations on
#: Model 1, 0.22-0.27 on Model 4 (fixed costs per run: not the step fraction 1/4), peaks within 13 % of the
#: 0.01 s ones. At eight times the step (0.13-0.14 simulations) Model 4's ranking breaks down (HTP-root
#: bending: the best of the two best screened points of the start design at 0.43 of the grid's best)
SCREEN_STEP = 4 * WAKE_VORTEX_STEP
#: screening levels per encounter parameter (default 3): the vertical offset Dz_V at 5 (-10, -5, 0, 5, 10 m
#: in the default box). A vortex core passing at the tailplane's height makes narrow ridges in Dz_V: on
#: Model 1 the HTP-root bending reaches -1001 kN at Dz_V = 5.3 m (the Nelder-Mead baseline, whose start grid
#: has Dz_V = -5/0/5), against -765 kN over the envelope's 63 cases (Dz_V = -10/0/10)
SCREEN_LEVELS = {"dz_v_m": 5}
#: second screening stage in the crossing angle: Psi_V at the envelope's spacing (10 deg) for the
#: :data:`REFINE_COMBOS` best (gamma_V, Dz_V) pairs of the first stage (by their best screened peak over its
#: Psi_V levels; the new levels fill the bracket of the pair's best level, :func:`refinement`). The peak is multimodal in Psi_V (each core passage over a lifting surface is a maximum):
#: the Model-4 screening profiles have up to four local maxima 10-20 deg apart, and its 3-level Psi_V
#: stage alone (30/60/90) started below the grid for the wing-root shear (grid best at Psi_V 40) and the
#: port HTP-root bending (50). Measured over the 14 loads (Models 1, 4; 8-16 new points): with the 4 best
#: pairs refined the best or second-best screened point is at least the 63-case grid's best (or within
#: 0.3 %) for all; with 3 pairs one load (Model-4 port HTP, its pair ranked fourth) starts 9.5 % below it
REFINE_SPACING = {"psi_v_deg": 10.0}
REFINE_COMBOS = 4
#: local searches of an encounter search (from the two best screening points, the budget shared): on Model 1
#: one start stayed in the crossing angle's nearer local maximum for the wing-root shear (Psi_V 58 deg,
#: 763 kN against the grid's 825 kN at 80 deg), the second start (Psi_V 90 deg) reached 859 kN
ENCOUNTER_STARTS = 2
#: objective scale of the encounter's local searches (:data:`~.worst_case.OBJECTIVE_SCALE`): SLSQP's first
#: step about a tenth of the box (6 deg in Psi_V), the refined start design's spacing, instead of about all
#: of it: the starts lie near their optima now, and each line-search point a first step overshoots costs a
#: simulation. Measured (budget 30, the refined design): 0.1 against 0.3 gave Model-1 HTP-root bending
#: +19.6 % / +18.4 % over the grid, fin-root bending +10.6 % / +3.0 %, Model-4 wing-root shear +8.8 % / +8.3 %,
#: port HTP-root bending +0.0 % / +0.9 %
ENCOUNTER_OBJECTIVE_SCALE = 0.1


def search_encounter(point: IntegralTrim, load: str, sense: str, bounds: dict[str, tuple[float, float]],
                     base: WakeEncounter, starts: int = ENCOUNTER_STARTS, autopilot: np.ndarray | None = None, check: bool = True,
                     progress=None, budget: float | None = ENCOUNTER_BUDGET, maxiter: int = 6, polish: int = 3,
                     objective_scale: float = ENCOUNTER_OBJECTIVE_SCALE) -> tuple[SearchResult, Sensitivity]:
    """Worst encounter over the parameters in ``bounds`` (user units, :data:`~.parameterised.ENCOUNTER_PARAMETERS`),
    the others as in ``base``.

    Forward-only screening of :func:`~.worst_case.screening_design` (the grid of :data:`SCREEN_LEVELS` levels
    for up to three parameters: 45 points for the default three, at least ``3 starts`` points) and of its
    refinement in Psi_V (:func:`refinement`: 8-16 points for the default box) with the step
    :data:`SCREEN_STEP` (about a quarter of a simulation each),
    then two-phase SLSQP (:func:`~.worst_case.local_search`) from the ``starts`` best, within ``budget``
    simulation equivalents (None: no limit; shared equally by the local searches). The result is the best
    true peak (search step) met."""
    names = list(bounds)
    lo = np.array([bounds[n][0] for n in names], float)
    hi = np.array([bounds[n][1] for n in names], float)
    sens = Sensitivity(point, len(names), [load], field=encounter_field(base, point.trim.altitude, names),
                       feedback=autopilot)
    length = float(np.ptp(point.model.surface_points()[:, 0]))
    dur = lambda p: encounter_of(base, names, p).suggested_duration(point.trim.speed, length)  # noqa: E731
    prob = PeakProblem(sens, dur, WAKE_VORTEX_STEP, sense, _trim_value(point, load), progress, budget)
    design = screening_design(lo, hi, 3 * starts, [SCREEN_LEVELS.get(n, 3) for n in names])
    refine = refinement(names, lo, hi)
    res = multistart(prob, names, lo, hi, starts, design, maxiter, polish, design_step=SCREEN_STEP,
                     objective_scale=objective_scale, refine=refine)
    res.extra.update(trim_value=prob.trim_value, duration=prob.duration(res.worst_p), step=prob.h, budget=budget,
                     design_points=int(sum(e.kind == "screen" for e in res.log)))
    if check:
        res.extra["gradient_check"] = gradient_check(prob, res.worst_p, np.array([CHECK_STEPS[n] for n in names]))
    res.extra["case"] = encounter_of(base, names, res.worst_p).case_key
    res.extra["fixed"] = {n: encounter_value(base, n) for n in ("psi_v_deg", "gamma_v_deg", "dz_v_m", "d_v_m", "age_s")
                          if n not in names}
    return res, sens


def refinement(names: list[str], lo: np.ndarray, hi: np.ndarray):
    """The second screening stage of an encounter search (:data:`REFINE_SPACING`, :data:`REFINE_COMBOS`):
    ``refine(design, values) -> points`` for :func:`~.worst_case.multistart`, or None if no searched
    parameter is refined. For each of the best pairs the new levels fill the bracket of the pair's best
    first-stage level (between its neighbouring first-stage levels: 40, 50 deg for a best at 30 deg,
    40 ... 80 for 60 deg in the default box), where the pair's peak over the refined parameter lies
    unless it has several maxima there."""
    ks = [k for k, n in enumerate(names) if n in REFINE_SPACING and hi[k] > lo[k]]
    if not ks:
        return None
    k = ks[0]
    levels = np.linspace(lo[k], hi[k], max(3, int(round((hi[k] - lo[k]) / REFINE_SPACING[names[k]])) + 1))

    def refine(design: np.ndarray, values: np.ndarray) -> np.ndarray:
        others = np.delete(design, k, axis=1)
        pairs, inverse = np.unique(others, axis=0, return_inverse=True)
        best = np.full(pairs.shape[0], -np.inf)
        np.maximum.at(best, inverse.ravel(), values)
        new = []
        for j in np.argsort(best)[::-1][:REFINE_COMBOS]:
            rows = inverse.ravel() == j
            have = np.sort(design[rows, k])
            # the bracket of the pair's best first-stage level: between its neighbouring first-stage levels
            b = int(np.searchsorted(have, design[rows, k][int(np.argmax(values[rows]))]))
            a, c = have[max(b - 1, 0)], have[min(b + 1, have.size - 1)]
            for v in levels:
                if a - 1e-9 <= v <= c + 1e-9 and not np.any(np.isclose(have, v)):
                    new.append(np.insert(pairs[j], k, v))
        return np.array(new).reshape(-1, design.shape[1])

    return refine


def design_gust_amplitude(altitude: float, F_g: float):
    """``U(H) -> (U_ds, dU_ds/dH)`` of CS-25.341(a) (TAS at ``altitude``; :func:`symaero.flight.cs25.design_gust_velocity`)."""
    def amp(H: float) -> tuple[float, float]:
        U = cs25.design_gust_velocity(H, altitude, F_g)
        return U, U / (6.0 * H)

    return amp


#: forward runs of the gust gradient's scan (uniform in H, the bounds included)
GUST_SCAN = 5


def tune_1d(prob: PeakProblem, name: str, lo: float, hi: float, n_scan: int = GUST_SCAN, max_newton: int = 5,
            xtol: float = 2e-3) -> SearchResult:
    """Worst value of a one-parameter case: a uniform scan of ``n_scan`` forward runs brackets the best
    sample between its neighbours, then a safeguarded Newton-secant iteration on the exact derivative
    ``g = d peak / d p`` (the active sample's tangent, one tangent run per iterate, which gives the value
    too): the first step uses the curvature of the parabola through the best scan point and its
    neighbours, later ones the secant of ``g``; a step leaving the bracket (or a curvature that is not
    negative) bisects it, the sign of ``g`` shrinks it. Stops when the step is below ``xtol`` of the range,
    ``g`` points out of the box at a bound, ``max_newton`` iterates or the budget. Returns the best true
    peak met."""
    import time as _time

    from .worst_case import BudgetExhausted

    t0 = _time.perf_counter()
    H = np.linspace(lo, hi, n_scan)
    vals = np.array([prob.peak_measure(prob.evaluate(np.array([x]), False, "design")[0]) for x in H])
    k = int(np.argmax(vals))
    a, b = H[max(k - 1, 0)], H[min(k + 1, n_scan - 1)]
    tol = xtol * (hi - lo)

    def grad(x: float) -> tuple[float, float]:
        p = np.array([x])
        _, _, s, _, _ = prob.evaluate(p, False, "search")
        _, _, s, ds, _ = prob.evaluate(p, True, "search", level=float(np.max(s)))
        i = int(np.argmax(s))
        return float(s[i]), float(ds[i, 0])

    # first iterate: the vertex of the parabola through the best scan point and its neighbours
    x, curv = H[k], -1.0
    if 0 < k < n_scan - 1:
        d = H[1] - H[0]
        curv = (vals[k + 1] - 2 * vals[k] + vals[k - 1]) / d**2
        if curv < 0:
            x = float(np.clip(H[k] - (vals[k + 1] - vals[k - 1]) / (2 * d * curv), a, b))
    try:
        xp = gp = None
        for _ in range(max_newton):
            _, g = grad(x)
            if (x <= lo and g <= 0) or (x >= hi and g >= 0):
                break  # the optimum is the bound
            if g > 0:
                a = max(a, x)
            else:
                b = min(b, x)
            if xp is not None and x != xp:
                curv = (g - gp) / (x - xp)
            xn = x - g / curv if curv < 0 else 0.5 * (a + b)
            if not (a < xn < b):
                xn = 0.5 * (a + b)
            xp, gp = x, g
            if abs(xn - x) < tol or b - a < tol:
                break
            x = xn
    except BudgetExhausted:
        prob.say(f"budget of {prob.budget:g} simulation equivalents reached")
    best = max(prob.log, key=lambda e: prob.peak_measure(e.value))
    start = H[k]
    return SearchResult([name], best.p, best.value, best.time, np.array([start]),
                        prob.evaluate(np.array([start]), False, "design")[0], prob.log, prob.simulations(),
                        _time.perf_counter() - t0, extra=prob.cost_info())


def search_gust(point: IntegralTrim, load: str, sense: str, gradient: tuple[float, float], amplitude: float | None,
                F_g: float | None, starts: int = 2, check: bool = True, progress=None,
                bandwidth: float | None = None, budget: float | None = GUST_BUDGET) -> tuple[SearchResult, Sensitivity]:
    """Tuned 1-cos gust over ``H`` in ``gradient`` (m): fixed ``amplitude`` (m/s) or, with ``F_g``, the
    CS-25 design gust (:func:`tune_1d`: scan of ``max(5, 2 starts + 1)`` gradients, then Newton-secant on
    the exact ``d peak / dH``, within ``budget`` simulation equivalents); plus the matched-filter bound with
    the tuned gust's energy."""
    V = point.trim.speed
    amp = amplitude if amplitude is not None else design_gust_amplitude(point.trim.altitude, F_g)
    sens = Sensitivity(point, 1, [load], inputs=gust_input(point, amp), gust_tangents=True)
    h = min(0.05, 2.0 * gradient[0] / V / 20.0)
    T = 2.0 * gradient[1] / V + 3.0
    prob = PeakProblem(sens, T, h, sense, _trim_value(point, load), progress, budget)
    res = tune_1d(prob, "gradient_m", gradient[0], gradient[1], max(GUST_SCAN, 2 * starts + 1))
    Hw = float(res.worst_p[0])
    Uw = amp if not callable(amp) else amp(Hw)[0]
    res.extra.update(trim_value=prob.trim_value, amplitude=float(Uw), step=h, duration=T, budget=budget)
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
                           extra=prob.cost_info())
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


__all__ = ["CHECK_STEPS", "ENCOUNTER_BUDGET", "ENCOUNTER_OBJECTIVE_SCALE", "ENCOUNTER_STARTS", "GUST_BUDGET",
           "REFINE_COMBOS", "REFINE_SPACING", "RESIMULATION_TOL", "SCREEN_LEVELS", "SCREEN_STEP", "design_gust_amplitude", "refinement", "search_encounter",
           "search_gust", "search_rudder", "sense_peak", "standard_rudder_inputs", "tune_1d"]
