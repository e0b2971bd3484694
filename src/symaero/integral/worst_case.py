"""Worst-case load searches by gradient-based optimisation through the symbolic model.

A search maximises the peak over time of a load (``sense``: its maximum, minimum or largest magnitude;
total load = trim value + increment) over the parameters of an input case (:mod:`.parameterised`),
with the exact discrete-trajectory gradients of :mod:`.sensitivity`.

The peak ``max_n s(t_n; p)`` is non-smooth in ``p`` where the time of the maximum jumps, so each
local search runs in two phases (SLSQP, bounds and linear constraints):

1. the Kreisselmeier-Steinhauser aggregate ``KS = max s + (1/rho) log sum_n exp(rho (s_n - max s))``
   with ``rho = kappa / scale`` (``scale`` the start's peak increment, :data:`KAPPA`): smooth, and an
   upper bound of the peak with ``max s <= KS <= max s + log(N)/rho``; its optimum lies near the
   peak's optimum (the softmax weights concentrate on the samples within ``scale/kappa`` of the peak);
2. the active time point: ``s(t_n*; p)`` at the sample of the current maximum and its gradient (a
   subgradient of the peak), from the KS optimum; this polishes the true peak.

The value reported is always the true (discrete) peak of the optimum, never the aggregate: the
best true peak met by any run of the search (so never below its best start). The KS optimum
differs from the peak's by ``O(1/rho)`` in the aggregate; the polish phase removes that on the
active sample.

Multi-start: a start design (:func:`screening_design`: the 3-level grid up to three parameters,
the L9 orthogonal array for four, a Latin hypercube beyond) is simulated forward only, optionally
with a coarser step (:meth:`PeakProblem.screen`: ranking only, never reported), and the ``starts``
best points start local searches.

Costs are counted in simulation equivalents, each run's cost fixed when it ends: every forward
simulation at the search's step is 1; a coarse-step screening run and a run with tangents cost their
measured wall time over that of a full-length forward run (the mean forward cost per step measured so
far, times the steps of the full-length run: a tangent run stopped at the last sample that matters
costs less). A ``budget`` is a hard limit (:meth:`PeakProblem.admit`): a run starts only if the cost
spent plus the run's estimated cost stays within it, the estimate being the largest cost per step
measured so far for its kind of run times its steps and :data:`ESTIMATE_MARGIN` (before the first: a
full run for a screening run, ``1 + n_p`` simulations for a run with tangents,
:data:`TANGENT_PRIOR_PER_PARAMETER`); a run with tangents that turns out slower than its estimate is
stopped as soon as its cost projected from its progress (:data:`GUARD_POST_FRACTION`) would exceed what
is left (its time so far is charged, its result dropped). Runs of the
central-difference gradient check (:func:`gradient_check`) are outside the search and counted on their
own.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field as dc_field
from typing import Callable

import numpy as np
import scipy.optimize as so

from .sensitivity import Sensitivity, ks_aggregate

SENSES = ("max", "min", "abs")
#: KS sharpness relative to the start's peak increment (phase 1 of the local searches)
KAPPA = 40.0
#: objective scale of the local searches: the aggregate over the start's peak increment times this.
#: SLSQP's first step (its Hessian starts as the identity) then spans about the box: exploratory, which
#: the multimodal encounter peaks need (0.2, a fifth of the box, stayed in the nearest local optimum
#: on the coarse transport)
OBJECTIVE_SCALE = 1.0
#: SLSQP stopping tolerance on the scaled objective: 1e-4 of the start's peak increment (KS phase; the
#: polish phase takes the last 1e-3 of the peak), 1e-6 (polish)
FTOL = (1e-4, 1e-6)
#: estimated cost of the first run with tangents of a search, simulation equivalents per parameter plus
#: one (before any is measured; budget check only): forward mode carries one direction per parameter,
#: each measured at 0.6-0.9 of a forward evaluation of the stage graph (README, issue 12: 2.94 for 3
#: parameters on Model 1), so ``1 + n_p`` is above the measured cost
TANGENT_PRIOR_PER_PARAMETER = 1.0
#: the budget check's estimate of a run is the largest cost per step measured so far for its kind of run
#: times this: runs of the same kind vary from run to run on a shared machine (a Model-1 run with tangents
#: measured 5.05 and 5.42 s back to back; without the margin a Model-4 search ended at 30.04 of its 30)
ESTIMATE_MARGIN = 1.2
#: share of a run with tangents after its last progress report (the output tangents of all samples):
#: measured 12-15 % on Model 1; the guard projects a run's cost from its progress with this allowance
GUARD_POST_FRACTION = 0.2
#: a restart (:func:`multistart`) needs a design point farther than this (fraction of the box, in the
#: largest coordinate) from every start and every point the local searches visited: a quarter of the box
#: is half the spacing of a 3-level design, so a restart is a design point in another cell than the
#: searched ones
RESTART_DISTANCE = 0.25


@dataclass
class Evaluation:
    """One simulation of a search: parameters, true peak, its time, kind (design/search) and cost."""

    p: np.ndarray
    value: float
    time: float
    kind: str
    cost: float


@dataclass
class SearchResult:
    """Outcome of a search: the worst parameters and value, the start, the log and the costs."""

    names: list[str]
    worst_p: np.ndarray
    worst_value: float
    worst_time: float
    start_p: np.ndarray
    start_value: float
    log: list[Evaluation] = dc_field(default_factory=list)
    simulations: float = 0.0
    wall_seconds: float = 0.0
    extra: dict = dc_field(default_factory=dict)


def signed(y: np.ndarray, dy: np.ndarray | None, sense: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The samples ``s_n`` whose maximum is the worst case (``y`` (nt,), ``dy`` (nt, n_p)): ``y``, ``-y``
    or both (``abs``)."""
    if sense == "max":
        return y, dy
    if sense == "min":
        return -y, None if dy is None else -dy
    if sense == "abs":
        return np.concatenate([y, -y]), None if dy is None else np.vstack([dy, -dy])
    raise ValueError(f"sense '{sense}' is not one of {', '.join(SENSES)}")


class BudgetExhausted(Exception):
    """The search has spent its simulation-equivalent budget (raised before a new run, or inside a run
    with tangents whose projected cost exceeds what is left)."""


#: the L9 orthogonal array (a 3^(4-2) fraction of the 3^4 grid) of levels 0, 1, 2 for up to four factors
#: ``(a, b, 2 (a + b) mod 3, (a + 2 b) mod 3)``: every pair of columns meets all nine level pairs once,
#: and the first three columns hold the diagonal (0,0,0), (1,1,1), (2,2,2) (all low, all mid, all high)
L9 = np.array([[a, b, (2 * (a + b)) % 3, (a + 2 * b) % 3] for a in range(3) for b in range(3)])


def screening_design(lo: np.ndarray, hi: np.ndarray, n_min: int = 0, levels=None) -> np.ndarray:
    """Start design of forward-only runs on equally spaced levels of every parameter (bounds included;
    ``levels`` per parameter, default 3: ``lo, mid, hi``): the full grid of the levels for ``d <= 3``
    (for the encounter the box's corners, edges, faces and centre, where the peaks often sit, e.g. the
    crossing angle's ends or the vortex at the aircraft's height), the 3-level L9 orthogonal array
    (:data:`L9`: every pair of parameters sees all its 9 level pairs) for ``d = 4``, a Latin hypercube
    of ``max(2 d + 1, n_min)`` points beyond. Levels collapse for fixed ranges; seeded Latin-hypercube
    points are added up to ``n_min``."""
    d = lo.size
    nl = np.full(d, 3, int) if levels is None else np.asarray(levels, int)
    if d <= 3:
        axes = [np.linspace(lo[k], hi[k], nl[k]) for k in range(d)]
        pts = np.array(np.meshgrid(*axes, indexing="ij")).reshape(d, -1).T
    elif d == 4:
        lev = np.stack([lo, 0.5 * (lo + hi), hi])  # (3, d)
        pts = lev[L9, np.arange(d)[None, :]]
    else:
        return latin_hypercube(max(2 * d + 1, n_min), lo, hi)
    pts = np.unique(pts, axis=0)  # fixed ranges (lo == hi) collapse levels
    if pts.shape[0] < n_min:
        pts = np.vstack([pts, latin_hypercube(n_min - pts.shape[0], lo, hi)])
    return pts


def latin_hypercube(n: int, lo: np.ndarray, hi: np.ndarray, seed: int = 12) -> np.ndarray:
    """``n`` points of a Latin hypercube in the box ``[lo, hi]`` (cell centres, seeded permutations)."""
    rng = np.random.default_rng(seed)
    d = lo.size
    u = np.column_stack([(rng.permutation(n) + 0.5) / n for _ in range(d)])
    return lo + u * (hi - lo)


class PeakProblem:
    """The peak of one load over a simulation as a function of ``p`` (with exact gradients)."""

    def __init__(self, sens: Sensitivity, t_end: float | Callable[[np.ndarray], float], h: float, sense: str,
                 trim_value: float, progress: Callable[[str], None] | None = None, budget: float | None = None) -> None:
        if sense not in SENSES:
            raise ValueError(f"sense '{sense}' is not one of {', '.join(SENSES)}")
        self.sens, self.t_end, self.h, self.sense = sens, t_end, h, sense
        self.trim_value = trim_value
        self.say = progress or (lambda msg: None)
        self.log: list[Evaluation] = []
        self.forward_times: list[float] = []   # wall seconds per step of the forward runs (search step)
        self.tangent_times: list[float] = []   # wall seconds per step of the tangent runs
        self.tangent_step_costs: list[float] = []  # each tangent run's cost per step over the forward one's then
        self._cache: dict[bytes, tuple] = {}
        self.screen_fractions: list[float] = []  # steps of each screening run over those of a full run
        self.screen_costs: list[float] = []  # each screening run's measured cost, simulation equivalents
        #: simulation equivalents after which no new run starts (:meth:`admit`); None: no limit
        self.budget = budget
        #: simulation equivalents spent: the sum of every run's cost, fixed when the run ends
        self.spent = 0.0
        #: runs with tangents stopped because their projected cost exceeded the budget left (charged)
        self.aborted = 0

    @property
    def step_seconds(self) -> float:
        """Measured cost of one step of a forward simulation with the search's step (mean over those runs)."""
        return float(np.mean(self.forward_times)) if self.forward_times else float("nan")

    @property
    def tangent_ratio(self) -> float:
        """Cost of a run with tangents over a forward run of the same length (measured means)."""
        if not self.tangent_times or not self.forward_times:
            return float("nan")
        return float(np.mean(self.tangent_times)) / self.step_seconds

    def simulations(self) -> float:
        """Simulation equivalents spent (module docstring): forward runs 1 each, screening runs and tangent
        runs their wall time over that of a full-length forward run at the mean forward cost per step
        measured when they ended."""
        return self.spent

    def cost_info(self) -> dict:
        """Counts of the search's runs: ``tangent_cost_ratio`` (None without tangent runs), ``n_forward``
        (at the search's step), ``n_screen`` (coarse-step screening runs) and their cost ``screen_simulations``,
        ``n_tangent``, ``aborted_runs`` (stopped by the budget guard)."""
        ratio = self.tangent_ratio
        return {"tangent_cost_ratio": ratio if np.isfinite(ratio) else None, "n_forward": len(self.forward_times),
                "n_screen": len(self.screen_fractions),
                "screen_simulations": float(sum(self.screen_costs)),
                "n_tangent": len(self.tangent_times), "aborted_runs": self.aborted}

    def tangent_estimate(self, steps: int, nfull: int) -> float:
        """Conservative cost of a run with tangents of ``steps`` steps (full length ``nfull``): the largest
        cost per step measured so far, or :data:`TANGENT_PRIOR_PER_PARAMETER` ``n_p + 1`` before any."""
        per_step = (max(self.tangent_step_costs) if self.tangent_step_costs
                    else 1.0 + TANGENT_PRIOR_PER_PARAMETER * self.sens.n_p)
        return per_step * steps / nfull

    def admit(self, cost: float) -> None:
        """Raise :class:`BudgetExhausted` if a run of (estimated) ``cost`` would take the search beyond its budget."""
        if self.budget is not None and self.spent + cost > self.budget * (1 + 1e-12):
            raise BudgetExhausted

    def duration(self, p: np.ndarray) -> float:
        """Simulated time at ``p``: a whole number of steps."""
        T = self.t_end(p) if callable(self.t_end) else self.t_end
        return self.h * max(1, int(np.ceil(T / self.h - 1e-9)))

    def _tangent_run(self, p: np.ndarray, T: float, nfull: int, t_stop: float | None):
        """A run with tangents within the budget: stopped (and charged) as soon as its cost projected from
        its progress exceeds the budget left (the guard against a run slower than its estimate)."""
        t0 = time.perf_counter()
        guard = None
        if self.budget is not None and self.forward_times:
            allowed = (self.budget - self.spent) * self.step_seconds * nfull  # wall seconds left

            first: list[tuple[float, float]] = []

            def guard(done: float) -> None:  # done: the fraction of this run's steps
                # the cost projected at the rate since the first report: the time before it holds the
                # one-time work of a first run with tangents (the tangent graph's construction, the
                # compiled kernels' loading: 0.05 s on the generic transport, a tenth of a whole run)
                now = time.perf_counter()
                if not first:
                    first.append((now, done))
                    return
                t1, d1 = first[0]
                if done > d1 and ((now - t0) + (now - t1) / (done - d1) * (1.0 - done)) / (1.0 - GUARD_POST_FRACTION) > allowed:
                    raise BudgetExhausted
        try:
            return self.sens.run(p, T, self.h, tangent=True, t_stop=t_stop, monitor=guard)
        except BudgetExhausted:
            wall = time.perf_counter() - t0
            self.spent += wall / (self.step_seconds * nfull)
            self.aborted += 1
            self.say(f"run with tangents stopped after {wall:.2f} s: its projected cost exceeds the budget left")
            raise

    def evaluate(self, p: np.ndarray, tangent: bool, kind: str, level: float | None = None):
        """``(value, time, s, ds, y)`` at ``p``: true peak of ``s_n``, its time, the samples, their tangents
        and the load history.

        ``level`` (with ``tangent``, after a forward run at ``p``): tangents are needed only at samples
        ``s_n >= level``; the tangent run stops at the last of them (later tangents are returned as zero).
        """
        key = np.asarray(p, float).tobytes() + bytes([tangent])
        if key in self._cache:
            return self._cache[key]
        T = self.duration(p)
        nfull = int(round(T / self.h))
        fkey = np.asarray(p, float).tobytes() + bytes([False])
        t_stop = None
        if tangent and level is not None and fkey in self._cache:
            s_f = self._cache[fkey][2]
            idx = np.flatnonzero(s_f >= level) % (nfull + 1)
            t_stop = (int(idx.max()) if idx.size else nfull) * self.h
        steps = nfull if t_stop is None else min(nfull, max(1, int(np.ceil(t_stop / self.h - 1e-9))))
        self.admit(ESTIMATE_MARGIN * self.tangent_estimate(steps, nfull) if tangent else 1.0)
        if tangent:
            r = self._tangent_run(p, T, nfull, t_stop)
        else:
            r = self.sens.run(p, T, self.h, tangent=False)
        if r.t.size < nfull + 1:  # stopped early: pad with the forward run (tangents zero beyond)
            f = self._cache[fkey]
            yf = f[4]
            dy = np.zeros((nfull + 1,) + r.dy.shape[1:])
            dy[:r.t.size] = r.dy
            r = type(r)(np.arange(nfull + 1) * self.h, yf[:, None], dy, r.names, r.wall)
            steps_run = int(round(t_stop / self.h))
        else:
            steps_run = r.t.size - 1
        (self.tangent_times if tangent else self.forward_times).append(r.wall / max(steps_run, 1))
        if tangent:
            cost = r.wall / (nfull * self.step_seconds) if self.forward_times else 1.0 + self.sens.n_p
            self.tangent_step_costs.append(cost * nfull / max(steps_run, 1))
        else:
            cost = 1.0
        self.spent += cost
        y = r.y[:, 0]
        s, ds = signed(y, None if r.dy is None else r.dy[:, 0, :], self.sense)
        k = int(np.argmax(s))
        t = float(r.t[k % r.t.size])
        value = float(y[k % r.t.size])
        self.log.append(Evaluation(np.array(p, float), value, t, kind, cost))
        self.say(f"{kind:7s} p = [{', '.join(f'{v:.4g}' for v in p)}]: peak {value:.6g} at t = {t:.2f} s"
                 f"{' (with tangents)' if tangent else ''}")
        out = (value, t, s, ds, y)
        self._cache[key] = out
        if tangent:
            self._cache[np.asarray(p, float).tobytes() + bytes([False])] = out
        return out

    def screen(self, p: np.ndarray, h: float) -> float:
        """Peak measure at ``p`` of a forward run with the coarser step ``h`` (start screening only: its value
        ranks starts and is never reported). It costs its measured wall time over that of a full forward run
        at the search's step (a coarse-step run's cost per step is not the same: fixed costs per run, fewer
        steps to share them), so the first screening of a search runs ``p`` at the search's step first (a
        logged ``design`` evaluation) to measure that unit; the budget check estimates a screening run by
        the largest cost per step measured so far (a full run before any). Logged with
        ``kind = "screen"``."""
        if not self.forward_times:
            self.evaluate(p, False, "design")
        T = self.duration(p)
        nfull = int(round(T / self.h))
        n = max(1, int(np.ceil(T / h - 1e-9)))
        fraction = n * self.h / T
        # estimate: the largest cost per step measured so far, before any a full run (fewer steps never cost more)
        self.admit(ESTIMATE_MARGIN * fraction * max(c / f for c, f in zip(self.screen_costs, self.screen_fractions))
                   if self.screen_costs else 1.0)
        r = self.sens.run(p, n * h, n * h / n, tangent=False)
        cost = r.wall / (self.step_seconds * nfull)
        self.screen_fractions.append(fraction)
        self.screen_costs.append(cost)
        self.spent += cost
        y = r.y[:, 0]
        s, _ = signed(y, None, self.sense)
        k = int(np.argmax(s))
        value = float(y[k % r.t.size])
        self.log.append(Evaluation(np.array(p, float), value, float(r.t[k % r.t.size]), "screen", cost))
        self.say(f"screen  p = [{', '.join(f'{v:.4g}' for v in p)}]: peak {value:.6g} (step {h:g} s)")
        return self.peak_measure(value)

    def peak_measure(self, value: float) -> float:
        """The maximised quantity of a true peak value (``value`` for max, ``-value`` for min, ``|value|``)."""
        return {"max": value, "min": -value, "abs": abs(value)}[self.sense]


def local_search(prob: PeakProblem, p0: np.ndarray, lo: np.ndarray, hi: np.ndarray, maxiter: int = 8,
                 polish: int = 4, constraints: tuple = (), objective_scale: float = OBJECTIVE_SCALE
                 ) -> tuple[np.ndarray, float]:
    """Two-phase SLSQP (module docstring) from ``p0`` in the box; parameters scaled to ``[0, 1]``.

    ``constraints``: linear inequality constraints ``A p <= b`` as ``(A, b)`` pairs (unscaled ``p``).
    Returns the best parameters met and their true peak measure.
    """
    span = np.where(hi > lo, hi - lo, 1.0)
    to_p = lambda z: lo + z * span  # noqa: E731
    v0, _, _, _, y0 = prob.evaluate(p0, False, "search")
    scale = max(float(np.max(np.abs(y0 - prob.trim_value))), 1e-9 * max(abs(prob.trim_value), 1.0))
    rho = KAPPA / scale
    scale = scale / objective_scale
    best = [np.array(p0, float), prob.peak_measure(v0)]

    def note(p, value):
        if prob.peak_measure(value) > best[1]:
            best[0], best[1] = np.array(p, float), prob.peak_measure(value)

    # SLSQP asks for the value at every line-search point and for the gradient at accepted points
    # only: values come from forward runs, gradients from tangent runs (which also refresh the value)
    def ks(z, kind="search"):
        p = to_p(np.clip(z, 0, 1))
        value, _, s, _, _ = prob.evaluate(p, False, kind)
        note(p, value)
        return -ks_aggregate(s, None, rho)[0] / scale

    def ks_grad(z, kind="search"):
        p = to_p(np.clip(z, 0, 1))
        # samples more than 40/rho below the peak carry KS weights below exp(-40) = 4e-18
        _, _, s, _, _ = prob.evaluate(p, False, kind)
        value, _, s, ds, _ = prob.evaluate(p, True, kind, level=float(np.max(s)) - 40.0 / rho)
        return -(ks_aggregate(s, ds, rho)[1] * span) / scale

    def active(z):
        p = to_p(np.clip(z, 0, 1))
        value, _, s, _, _ = prob.evaluate(p, False, "polish")
        note(p, value)
        return -float(np.max(s)) / scale

    def active_grad(z):
        p = to_p(np.clip(z, 0, 1))
        _, _, s, _, _ = prob.evaluate(p, False, "polish")
        _, _, s, ds, _ = prob.evaluate(p, True, "polish", level=float(np.max(s)))
        return -(ds[int(np.argmax(s))] * span) / scale

    cons = [{"type": "ineq", "fun": (lambda z, A=A, b=b: (b - A @ to_p(z)) / np.abs(b).clip(1e-9).max()),
             "jac": (lambda z, A=A, b=b: -(A * span[None, :]) / np.abs(b).clip(1e-9).max())} for A, b in constraints]
    z0 = (np.asarray(p0, float) - lo) / span
    bounds = list(zip(np.zeros(lo.size), np.ones(lo.size)))
    opts = {"maxiter": maxiter, "ftol": FTOL[0]}
    try:
        so.minimize(ks, z0, jac=ks_grad, method="SLSQP", bounds=bounds, constraints=cons, options=opts)
        if polish:
            so.minimize(active, (best[0] - lo) / span, jac=active_grad, method="SLSQP",
                        bounds=bounds, constraints=cons, options={"maxiter": polish, "ftol": FTOL[1]})
    except BudgetExhausted:
        prob.say(f"budget of {prob.budget:g} simulation equivalents reached")
    return best[0], best[1]


def multistart(prob: PeakProblem, names: list[str], lo: np.ndarray, hi: np.ndarray, starts: int,
               design: np.ndarray | None = None, maxiter: int = 8, polish: int = 4, constraints: tuple = (),
               design_step: float | None = None, objective_scale: float = OBJECTIVE_SCALE,
               restarts: bool = True,
               refine: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> SearchResult:
    """Forward runs of a design (default: Latin hypercube of ``3 starts`` points), then local searches
    from the ``starts`` best (the budget left shared equally by the searches still to run); the result
    holds the best true peak met anywhere (at the search's step).

    ``design_step``: the design's runs use this coarser step (:meth:`PeakProblem.screen`; ranking only).
    ``refine(design, values) -> points``: a second stage of the design, chosen from the first's screened
    peak measures (run the same way, ranked together with the first).
    ``restarts`` (with a budget): budget the local searches left unspent (a search that converges within
    fewer iterations than its share allows) starts further local searches, from the next design points in
    rank that lie outside :data:`RESTART_DISTANCE` of every start so far and of every point the searches
    visited, while the budget admits a start and one run with tangents."""
    t0 = time.perf_counter()
    if design is None:
        design = latin_hypercube(max(3 * starts, 2), lo, hi)

    def run_design(points: np.ndarray) -> np.ndarray:
        v = np.full(points.shape[0], -np.inf)
        try:
            for j, p in enumerate(points):
                v[j] = (prob.screen(p, design_step) if design_step is not None and design_step > prob.h
                        else prob.peak_measure(prob.evaluate(p, False, "design")[0]))
        except BudgetExhausted:
            prob.say(f"budget of {prob.budget:g} simulation equivalents reached in the start design")
        return v

    vals = run_design(design)
    if refine is not None and np.all(np.isfinite(vals)):
        more = refine(design, vals)
        if more.size:
            design, vals = np.vstack([design, more]), np.concatenate([vals, run_design(more)])
    order = [int(i) for i in np.argsort(vals)[::-1] if np.isfinite(vals[i])]
    start_p = design[order[0]]
    try:
        start_value = prob.evaluate(start_p, False, "design")[0]
    except BudgetExhausted:  # no budget left beyond the design: its best run at the search's step
        e0 = max((e for e in prob.log if e.kind != "screen"), key=lambda e: prob.peak_measure(e.value))
        start_p, start_value, order = e0.p, e0.value, []
    total = prob.budget
    span = np.where(hi > lo, hi - lo, 1.0)
    used: list[np.ndarray] = []

    def far(p: np.ndarray) -> bool:
        """Outside RESTART_DISTANCE (box-scaled, largest coordinate) of the starts and the searched points."""
        z = (p - lo) / span
        seen = used + [(e.p - lo) / span for e in prob.log if e.kind in ("search", "polish")]
        return all(np.max(np.abs(z - w)) > RESTART_DISTANCE for w in seen)

    n_started = 0
    for i in order:
        extra = n_started >= starts
        if extra and (not restarts or total is None):
            break
        if extra and not far(design[i]):
            continue
        if total is not None:
            spent = prob.simulations()
            nfull = int(round(prob.duration(design[i]) / prob.h))
            need = 1.0 + (prob.tangent_estimate(nfull, nfull) if extra else 0.0)
            if spent + need > total:
                break
            # the remaining budget shared equally by the remaining (first ``starts``) local searches
            prob.budget = spent + (total - spent) / max(starts - n_started, 1)
        used.append((design[i] - lo) / span)
        n_started += 1
        try:
            local_search(prob, design[i], lo, hi, maxiter, polish, constraints, objective_scale)
        finally:
            prob.budget = total
    best = max((e for e in prob.log if e.kind != "screen"), key=lambda e: prob.peak_measure(e.value))
    return SearchResult(names, best.p, best.value, best.time, start_p, start_value, prob.log, prob.simulations(),
                        time.perf_counter() - t0, extra=dict(prob.cost_info(), starts=n_started))


def gradient_check(prob: PeakProblem, p: np.ndarray, steps: np.ndarray, indices=None) -> dict:
    """Largest relative error of the tangents of the load history against finite differences of the same
    discrete simulation at ``p`` (per parameter: ``max_n |fd - exact| / max_n |exact|``; ``steps`` per
    parameter, ``indices`` a subset of the parameters, default all).

    The difference is the five-point central stencil ``(8 (y(p + h) - y(p - h)) - (y(p + 2h) - y(p - 2h)))
    / (12 h)`` (the Richardson extrapolation of the central differences of steps ``h`` and ``2h``):
    truncation ``h^4 y^(5) / 30`` instead of the two-point stencil's ``h^2 y''' / 6``, round-off
    ``1.5 eps |y| / h``. Where the history has a kink in ``p`` (the 1-cos gust's trailing-edge corner
    exactly on a stage time, e.g. at ``H = 2 H_min``, where ``2 H / V`` is a whole number of steps) the
    derivative is one-sided and the tangent is one of the two one-sided derivatives: the same runs give the
    second-order one-sided differences ``(-+3 y(p) +- 4 y(p +- h) -+ y(p +- 2h)) / (2 h)``, and each
    parameter's error is the smallest of the three stencils' (``stencils`` names it). Returns
    ``{"max_rel_error", "per_parameter", "stencils", "simulations", "steps", "method"}``; ``simulations``
    counts the check's own runs (4 forward runs per parameter and one run with tangents at its measured
    cost), which are not part of the search's."""
    sens = prob.sens
    T = prob.duration(p)
    nfull = int(round(T / prob.h))
    r = sens.run(p, T, prob.h, tangent=True)
    unit = prob.step_seconds * nfull if prob.forward_times else r.wall / (1.0 + sens.n_p)
    runs = r.wall / unit
    y0 = r.y[:, 0]
    err, which = {}, {}
    for i in (range(p.size) if indices is None else indices):
        h = float(steps[i])
        y = {}
        for k in (-2, -1, 1, 2):
            e = np.zeros(p.size)
            e[i] = k * h
            y[k] = sens.run(p + e, T, prob.h, tangent=False).y[:, 0]
            runs += 1.0
        fd = {"central": (8.0 * (y[1] - y[-1]) - (y[2] - y[-2])) / (12.0 * h),
              "right": (-3.0 * y0 + 4.0 * y[1] - y[2]) / (2.0 * h),
              "left": (3.0 * y0 - 4.0 * y[-1] + y[-2]) / (2.0 * h)}
        ex = r.dy[:, 0, i]
        scale = np.abs(ex).max()
        e_k = {k: float(np.abs(v - ex).max() / scale) if scale > 0 else 0.0 for k, v in fd.items()}
        which[int(i)] = min(e_k, key=e_k.get)
        err[int(i)] = e_k[which[int(i)]]
    return {"max_rel_error": max(err.values(), default=0.0), "per_parameter": err, "stencils": which,
            "simulations": runs, "steps": [float(steps[i]) for i in err],
            "method": "five-point central difference (fourth order), one-sided second order at a kink"}


__all__ = ["KAPPA", "L9", "SENSES", "ESTIMATE_MARGIN", "GUARD_POST_FRACTION", "RESTART_DISTANCE", "TANGENT_PRIOR_PER_PARAMETER", "BudgetExhausted", "Evaluation", "PeakProblem", "screening_design", "SearchResult", "gradient_check", "latin_hypercube",
           "local_search", "multistart", "signed"]
