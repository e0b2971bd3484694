"""The search's simulation-equivalent budget is a hard limit, and the gradient check is counted on its own.

A synthetic :class:`~symaero.integral.sensitivity.Sensitivity` stand-in (an analytic load history with
exact tangents; its forward and tangent runs take controlled wall times, the tangent runs reporting
their progress and the fraction done as the real one does) drives :class:`~symaero.integral.worst_case.PeakProblem` and
:func:`~symaero.integral.worst_case.multistart` without building a model.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from symaero.integral.sensitivity import SensitivityResult
from symaero.integral.worst_case import BudgetExhausted, PeakProblem, gradient_check, multistart, screening_design


class FakeSensitivity:
    """``y(t; p) = exp(-(t - 1 - p_0)^2 / 0.1) (1 - (p_1 - 0.3)^2)`` over ``[0, t_end]`` (two parameters):
    smooth, with its peak at ``p_1 = 0.3``; a forward run of 300 steps sleeps ``forward`` seconds (a fifth
    fixed, the rest per step), a run with tangents
    ``tangent`` seconds in ten slices, calling ``progress`` after each like the real integrator."""

    n_p = 2

    def __init__(self, forward: float = 2e-3, tangent: float = 5e-3) -> None:
        self.forward, self.tangent = forward, tangent
        self.runs = {"forward": 0, "tangent": 0}

    def run(self, p, t_end, h, tangent=True, progress=None, t_stop=None, monitor=None):
        t0 = time.perf_counter()
        n = max(1, int(np.ceil(t_end / h - 1e-9)))
        h = t_end / n
        nrun = n if t_stop is None else min(n, max(1, int(np.ceil(t_stop / h - 1e-9))))
        t = np.arange(nrun + 1) * h
        g = np.exp(-((t - 1.0 - p[0]) ** 2) / 0.1)
        a = 1.0 - (p[1] - 0.3) ** 2
        y = (g * a)[:, None]
        dy = None
        if tangent:
            self.runs["tangent"] += 1
            for k in range(10):
                time.sleep(self.tangent / 10)
                if progress:
                    progress(f"t = {(k + 1) * nrun * h / 10:.2f} / {t_end:.2f} s")
                if monitor:
                    monitor((k + 1) / 10)
            dy = np.stack([g * a * 2 * (t - 1.0 - p[0]) / 0.1, g * (-2 * (p[1] - 0.3))], axis=1)[:, None, :]
        else:
            self.runs["forward"] += 1
            time.sleep(self.forward * (0.2 + 0.8 * nrun / 300))  # a fixed part and one per step (300 steps)
        return SensitivityResult(t, y, dy, ["y"], time.perf_counter() - t0)


LO, HI = np.array([-0.5, -1.0]), np.array([0.5, 1.0])


def _search(budget, sens=None, starts=2):
    sens = sens or FakeSensitivity()
    prob = PeakProblem(sens, 3.0, 0.01, "max", 0.0, budget=budget)
    res = multistart(prob, ["a", "b"], LO, HI, starts, screening_design(LO, HI), design_step=0.04)
    return res, prob, sens


@pytest.mark.parametrize("budget", [4.0, 6.0, 9.5, 15.0])
def test_budget_is_never_exceeded(budget):
    res, prob, _ = _search(budget)
    assert res.simulations <= budget
    # the account is the sum of the logged runs' costs (plus any run the guard stopped)
    logged = sum(e.cost for e in prob.log)
    assert res.simulations >= logged - 1e-12
    if prob.aborted == 0:
        assert abs(res.simulations - logged) < 1e-12


def test_unlimited_search_finds_the_peak_and_a_budget_stops_it_before_a_run_would_exceed():
    res, prob, _ = _search(None)
    assert abs(res.worst_value - 1.0) < 1e-4 and abs(res.worst_p[1] - 0.3) < 1e-2
    # a budget below what the unlimited search spent: the search stops inside it
    res2, prob2, _ = _search(0.6 * res.simulations)
    assert res2.simulations <= 0.6 * res.simulations


def test_a_run_that_would_exceed_the_budget_is_not_started():
    sens = FakeSensitivity()
    prob = PeakProblem(sens, 3.0, 0.01, "max", 0.0, budget=2.5)
    prob.evaluate(np.array([0.0, 0.0]), False, "f")
    prob.evaluate(np.array([0.1, 0.0]), False, "f")
    assert prob.simulations() == 2.0
    with pytest.raises(BudgetExhausted):
        prob.evaluate(np.array([0.2, 0.0]), False, "f")  # 2 + 1 > 2.5
    assert sens.runs["forward"] == 2 and prob.simulations() == 2.0
    # a tangent run's estimate before any is measured is 1 + n_p = 3 simulations: not started either
    with pytest.raises(BudgetExhausted):
        prob.evaluate(np.array([0.0, 0.0]), True, "t")
    assert sens.runs["tangent"] == 0


def test_a_tangent_run_slower_than_its_estimate_is_stopped_inside_the_budget():
    # the first tangent run measures the cost; the next one is much slower: the guard stops it once
    # its projected cost exceeds what is left, charges its time and the account stays within the budget
    sens = FakeSensitivity(forward=2e-3, tangent=4e-3)
    prob = PeakProblem(sens, 3.0, 0.01, "max", 0.0, budget=8.0)
    prob.evaluate(np.array([0.0, 0.0]), False, "f")
    prob.evaluate(np.array([0.0, 0.0]), True, "t")
    spent = prob.simulations()
    assert 1.0 < spent < 8.0
    # 2.5 x the budget left (wall seconds of a full forward run: the mean step time x 300 steps); the
    # guard acts at the progress reports (every tenth of the run), so the first tenth must fit
    sens.tangent = 2.5 * (8.0 - spent) * prob.step_seconds * 300
    with pytest.raises(BudgetExhausted):
        prob.evaluate(np.array([0.1, 0.0]), True, "t")
    assert prob.aborted == 1 and spent < prob.simulations() <= 8.0


def test_gradient_check_counts_its_own_runs_and_measures_the_tangents():
    sens = FakeSensitivity()
    prob = PeakProblem(sens, 3.0, 0.01, "max", 0.0, budget=10.0)
    p = np.array([0.1, -0.2])
    prob.evaluate(p, False, "f")
    before = prob.simulations()
    gc = gradient_check(prob, p, np.array([1e-3, 1e-3]))
    # the analytic history is smooth: the fourth-order difference meets the exact tangents to its
    # truncation h^4 y^(5)/30 ~ 1e-12 (y^(5) ~ 1e3 in p_0 for the width 0.1) and round-off ~ eps/h ~ 1e-13
    assert gc["max_rel_error"] < 1e-9 and set(gc["stencils"].values()) == {"central"}
    assert sens.runs["forward"] == 1 + 8  # four per parameter
    assert gc["simulations"] >= 8.0
    assert prob.simulations() == before  # not part of the search's account


def test_gradient_check_takes_the_one_sided_difference_at_a_kink():
    # y = |p_0 - 0.1| g(t) + p_1 g(t) at p_0 = 0.1: the derivative in p_0 is one-sided, the tangent (the
    # right branch here) equals the right-sided difference exactly; central stencils average the branches
    class Kink(FakeSensitivity):
        def run(self, p, t_end, h, tangent=True, progress=None, t_stop=None, monitor=None):
            r = super().run(p, t_end, h, tangent, progress, t_stop, monitor)
            g = np.exp(-((r.t - 1.0) ** 2) / 0.1)
            y = (np.abs(p[0] - 0.1) * g + p[1] * g)[:, None]
            dy = None if r.dy is None else np.stack([g, g], axis=1)[:, None, :]
            return SensitivityResult(r.t, y, dy, r.names, r.wall)

    prob = PeakProblem(Kink(), 3.0, 0.01, "max", 0.0)
    prob.evaluate(np.array([0.1, 0.0]), False, "f")
    gc = gradient_check(prob, np.array([0.1, 0.0]), np.array([1e-3, 1e-3]))
    assert gc["stencils"][0] == "right" and gc["per_parameter"][0] < 1e-9
    assert gc["max_rel_error"] < 1e-9  # p_1 enters linearly: every stencil is exact
