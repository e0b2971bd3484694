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
best points start local searches. Costs are counted in simulation equivalents: every forward simulation
is 1, every run with tangents its measured wall time over the mean forward time (per step, times
the steps of the full-length run: a tangent run stopped at the last sample that matters costs less).
A ``budget`` of simulation equivalents stops the search before a run that would exceed it.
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
    """The search has spent its simulation-equivalent budget (raised before a new run)."""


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
        self.forward_times: list[float] = []   # wall seconds per step of the forward runs
        self.tangent_times: list[float] = []   # wall seconds per step of the tangent runs
        self.tangent_runs: list[tuple[float, int]] = []  # (wall seconds, steps of the full-length run)
        self._cache: dict[bytes, tuple] = {}
        self.screen_fractions: list[float] = []  # steps of each screening run over those of a full run
        #: simulation equivalents after which no new run starts (:class:`BudgetExhausted`); None: no limit
        self.budget = budget

    @property
    def step_seconds(self) -> float:
        """Measured cost of one step of a forward simulation (mean over the forward runs)."""
        return float(np.mean(self.forward_times)) if self.forward_times else float("nan")

    @property
    def tangent_ratio(self) -> float:
        """Cost of a run with tangents over a forward run of the same length (measured means)."""
        if not self.tangent_times or not self.forward_times:
            return float("nan")
        return float(np.mean(self.tangent_times)) / self.step_seconds

    def simulations(self) -> float:
        """Forward simulations (1 each) plus each tangent run's wall time over that of a forward run of
        the full length at the same parameters (measured cost per step times the steps)."""
        unit = self.step_seconds
        return (len(self.forward_times) - len(self.screen_fractions) + sum(self.screen_fractions)
                + sum(w / (unit * n) for w, n in self.tangent_runs))

    def duration(self, p: np.ndarray) -> float:
        """Simulated time at ``p``: a whole number of steps."""
        T = self.t_end(p) if callable(self.t_end) else self.t_end
        return self.h * max(1, int(np.ceil(T / self.h - 1e-9)))

    def evaluate(self, p: np.ndarray, tangent: bool, kind: str, level: float | None = None):
        """``(value, time, s, ds, y)`` at ``p``: true peak of ``s_n``, its time, the samples, their tangents
        and the load history.

        ``level`` (with ``tangent``, after a forward run at ``p``): tangents are needed only at samples
        ``s_n >= level``; the tangent run stops at the last of them (later tangents are returned as zero).
        """
        key = np.asarray(p, float).tobytes() + bytes([tangent])
        if key in self._cache:
            return self._cache[key]
        if self.budget is not None and self.forward_times:
            ratio = self.tangent_ratio
            if self.simulations() + (1.0 if not tangent else (ratio if np.isfinite(ratio) else 2.5)) > self.budget:
                raise BudgetExhausted
        T = self.duration(p)
        nfull = int(round(T / self.h))
        fkey = np.asarray(p, float).tobytes() + bytes([False])
        t_stop = None
        if tangent and level is not None and fkey in self._cache:
            s_f = self._cache[fkey][2]
            idx = np.flatnonzero(s_f >= level) % (nfull + 1)
            t_stop = (int(idx.max()) if idx.size else nfull) * self.h
        r = self.sens.run(p, T, self.h, tangent=tangent, t_stop=t_stop)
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
            self.tangent_runs.append((r.wall, nfull))
        y = r.y[:, 0]
        s, ds = signed(y, None if r.dy is None else r.dy[:, 0, :], self.sense)
        k = int(np.argmax(s))
        t = float(r.t[k % r.t.size])
        value = float(y[k % r.t.size])
        cost = r.wall / nfull / self.step_seconds if tangent and self.forward_times else 1.0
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
        ranks starts and is never reported; it costs its steps over those of a run with the search's step,
        the cost per step being the same). Logged with ``kind = "screen"``."""
        if self.budget is not None and self.forward_times and self.simulations() + self.h / h > self.budget:
            raise BudgetExhausted
        T = self.duration(p)
        n = max(1, int(np.ceil(T / h - 1e-9)))
        r = self.sens.run(p, n * h, n * h / n, tangent=False)
        self.forward_times.append(r.wall / n)
        self.screen_fractions.append(n * self.h / T)
        y = r.y[:, 0]
        s, _ = signed(y, None, self.sense)
        k = int(np.argmax(s))
        value = float(y[k % r.t.size])
        self.log.append(Evaluation(np.array(p, float), value, float(r.t[k % r.t.size]), "screen", self.screen_fractions[-1]))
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
               design_step: float | None = None, objective_scale: float = OBJECTIVE_SCALE) -> SearchResult:
    """Forward runs of a design (default: Latin hypercube of ``3 starts`` points), then local searches
    from the ``starts`` best; the result holds the best true peak met anywhere (at the search's step).

    ``design_step``: the design's runs use this coarser step (:meth:`PeakProblem.screen`; ranking only)."""
    t0 = time.perf_counter()
    if design is None:
        design = latin_hypercube(max(3 * starts, 2), lo, hi)
    if design_step is not None and design_step > prob.h:
        vals = [prob.screen(p, design_step) for p in design]
    else:
        vals = [prob.peak_measure(prob.evaluate(p, False, "design")[0]) for p in design]
    order = np.argsort(vals)[::-1]
    start_p = design[order[0]]
    start_value = prob.evaluate(start_p, False, "design")[0]
    total = prob.budget
    chosen = order[:starts]
    for k, i in enumerate(chosen):
        if total is not None:
            spent = prob.simulations()
            if spent + 1.0 > total:
                break
            # the remaining budget shared equally by the remaining local searches
            prob.budget = spent + (total - spent) / (len(chosen) - k)
        try:
            local_search(prob, design[i], lo, hi, maxiter, polish, constraints, objective_scale)
        finally:
            prob.budget = total
    best = max((e for e in prob.log if e.kind != "screen"), key=lambda e: prob.peak_measure(e.value))
    return SearchResult(names, best.p, best.value, best.time, start_p, start_value, prob.log, prob.simulations(),
                        time.perf_counter() - t0, extra={"tangent_cost_ratio": prob.tangent_ratio,
                                                         "n_forward": len(prob.forward_times),
                                                         "n_tangent": len(prob.tangent_times)})


def gradient_check(prob: PeakProblem, p: np.ndarray, steps: np.ndarray, indices=None) -> float:
    """Largest relative error of the tangents of the load history against central differences of the same
    discrete simulation at ``p`` (per parameter: ``max_n |fd - exact| / max_n |exact|``; ``steps`` per
    parameter, ``indices`` a subset of the parameters, default all)."""
    sens = prob.sens
    T = prob.duration(p)
    r = sens.run(p, T, prob.h, tangent=True)
    err = 0.0
    for i in (range(p.size) if indices is None else indices):
        e = np.zeros(p.size)
        e[i] = steps[i]
        fd = (sens.run(p + e, T, prob.h, tangent=False).y[:, 0]
              - sens.run(p - e, T, prob.h, tangent=False).y[:, 0]) / (2 * steps[i])
        ex = r.dy[:, 0, i]
        scale = np.abs(ex).max()
        if scale > 0:
            err = max(err, float(np.abs(fd - ex).max() / scale))
    return err


__all__ = ["KAPPA", "L9", "SENSES", "BudgetExhausted", "Evaluation", "PeakProblem", "screening_design", "SearchResult", "gradient_check", "latin_hypercube",
           "local_search", "multistart", "signed"]
