"""Worst-case searches through the symbolic model (issue 12): exact discrete sensitivities against
central differences, the encounter search against a grid that brackets an interior optimum, the tuned
gust against a scan over H with the matched-filter bound, the bound's closed form, the optimal rudder
history's limits and re-simulation, and the ``symaero worst-case`` contract."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import MODELS, run_cli

from symaero.integral.encounter import WakeEncounter
from symaero.integral.linearise import trim_integral
from symaero.integral.matched_filter import (GustLinearModel, band_norm, gust_linear_model, matched_filter_bound,
                                             one_minus_cosine_energy, one_minus_cosine_linear_peak)
from symaero.integral.model import IntegralModel, IntegralOptions
from symaero.integral.parameterised import encounter_field, gust_input, rudder_input
from symaero.integral.sensitivity import Sensitivity, ks_aggregate
from symaero.integral.worst_case import PeakProblem
from symaero.integral.worst_case_searches import GUST_BUDGET, search_encounter, search_gust, search_rudder
from symaero.model import load_model

COARSE = str(MODELS / "generic_transport_coarse.toml")
SPEED = 102.1
ENC = ["psi_v_deg", "gamma_v_deg", "dz_v_m", "d_v_m", "age_s"]


def _point(number: int):
    m = load_model(COARSE)
    return trim_integral(IntegralModel(m, SPEED, 0.0, IntegralOptions.from_model(m, incremental_model=number)))


@pytest.fixture(scope="module")
def rigid():
    return _point(1)


@pytest.fixture(scope="module")
def flexible_steady():
    return _point(3)


@pytest.fixture(scope="module")
def unsteady():
    return _point(4)


def _fd_errors(sens: Sensitivity, p: np.ndarray, T: float, h: float, steps) -> np.ndarray:
    """Per parameter: max over time and outputs of |central difference - tangent| / max |tangent|."""
    r = sens.run(p, T, h)
    err = []
    for i, st in enumerate(steps):
        e = np.zeros(p.size)
        e[i] = st
        fd = (sens.run(p + e, T, h, tangent=False).y - sens.run(p - e, T, h, tangent=False).y) / (2 * st)
        err.append(float((np.abs(fd - r.dy[:, :, i]).max(axis=0) / np.abs(r.dy[:, :, i]).max(axis=0)).max()))
    return np.array(err)


def test_encounter_tangents_equal_central_differences(rigid):
    # all five encounter parameters; d_V = 100 m reaches the wake within the 1.8 s simulated.
    # Steps: the loads are smooth in the parameters; central-difference truncation O(st^2 y''') with the
    # vortex cores' 1.8 m length scale gives ~(st/1.8 m)^2 ~ 3e-7 at st = 1e-3 m, round-off eps |y|/(st |y'|)
    # ~ 1e-8; the test asks 1e-6 (issue 12)
    base = WakeEncounter(d_V=100.0)
    sens = Sensitivity(rigid, 5, ["wing_y2p79_My", "n_z", "vtp_z1p85_My"], field=encounter_field(base, 0.0, ENC))
    p = np.array([60.0, 2.0, 1.5, 100.0, 120.0])
    err = _fd_errors(sens, p, 1.8, 0.01, [1e-3, 1e-3, 1e-3, 1e-3, 1e-2])
    assert np.all(err < 1e-6), err
    # the forward run is the production integrator's trajectory (simulate, same step)
    from symaero.integral.parameterised import encounter_of
    from symaero.integral.simulate import simulate

    sim = simulate(rigid, "wake-vortex", 1.8, 0.01, encounter=encounter_of(base, ENC, p), step=0.01)
    y = sens.run(p, 1.8, 0.01, tangent=False).y[:, 0]
    assert np.abs(sim.output("wing_y2p79_My") - y).max() < 1e-9 * np.abs(y).max()


def test_encounter_tangents_with_lag_states_and_the_lqr_autopilot(unsteady):
    # field + UVLM lag states (E1G wdot of the field, the lag rows' speed scaling) + the envelope's LQR
    # autopilot as state feedback inside the graph; steps and tolerance as in the rigid test above
    from symaero.integral.parameterised import autopilot_gains

    K, info = autopilot_gains(unsteady)
    assert info["kind"] == "lqr" and info["actuators"] == "ideal"
    names = ENC[:3]
    sens = Sensitivity(unsteady, 3, ["wing_y2p79_My", "vtp_z1p85_My"], field=encounter_field(WakeEncounter(d_V=100.0), 0.0, names),
                       feedback=K)
    err = _fd_errors(sens, np.array([60.0, 2.0, 1.5]), 1.6, 0.01, [1e-3, 1e-3, 1e-3])
    assert np.all(err < 1e-6), err


def test_autopilot_feedback_is_the_envelope_lqr_law(rigid):
    # u = u_trim + K (x_s - x_s,trim) of the sensitivity graph equals symaero envelope's command
    # delta_trim - K_LQR (y - y_trim) at every controlled input, for any state (the law is linear)
    from symaero.integral.parameterised import autopilot_gains
    from symaero.loads.autopilot import design_autopilot

    K, _ = autopilot_gains(rigid)
    d = design_autopilot(rigid)
    rng = np.random.default_rng(5)
    x0 = np.asarray(rigid.trim.x, float)
    nS = K.shape[1]
    for _ in range(3):
        xs = x0[:nS] + 0.1 * rng.normal(size=nS)
        u = np.asarray(rigid.trim.u, float) + K @ (xs - x0[:nS])
        full = x0.copy()
        full[:nS] = xs
        assert np.allclose(u[d.controls], d.command(full), rtol=1e-12, atol=1e-12)
    # inputs the autopilot does not drive keep their trim values
    free = np.setdiff1d(np.arange(K.shape[0]), d.controls)
    assert not np.any(K[free])


def test_screening_design_levels_and_the_orthogonal_array():
    from symaero.integral.worst_case import L9, screening_design

    lo, hi = np.array([30.0, -5.0, -10.0]), np.array([90.0, 5.0, 10.0])
    X = screening_design(lo, hi)
    assert X.shape == (27, 3) and len({tuple(x) for x in X}) == 27  # the full 3-level grid
    assert set(np.unique(X[:, 0])) == {30.0, 60.0, 90.0}
    for i in range(4):  # L9: every pair of columns meets all nine level pairs once
        for j in range(i + 1, 4):
            assert len({(a, b) for a, b in L9[:, [i, j]]}) == 9
    lo4, hi4 = np.append(lo, 100.0), np.append(hi, 300.0)
    assert screening_design(lo4, hi4).shape == (9, 4)
    assert screening_design(lo, hi, 30).shape == (30, 3)
    # five levels of the third parameter: 3 x 3 x 5
    X5 = screening_design(lo, hi, 0, [3, 3, 5])
    assert X5.shape == (45, 3) and set(np.unique(X5[:, 2])) == {-10.0, -5.0, 0.0, 5.0, 10.0}
    # a fixed range collapses its levels
    assert screening_design(np.array([30.0, 0.0]), np.array([90.0, 0.0])).shape == (3, 2)


def test_psi_refinement_adds_the_envelope_levels_at_the_best_pairs():
    # second screening stage: Psi_V every 10 deg (the envelope's levels) in the bracket of the best
    # first-stage level, for the REFINE_COMBOS best (gamma_V, Dz_V) pairs of the first stage (ranked by
    # their best screened value over Psi_V)
    from symaero.integral.worst_case import screening_design
    from symaero.integral.worst_case_searches import REFINE_COMBOS, refinement

    lo, hi = np.array([30.0, -5.0, -10.0]), np.array([90.0, 5.0, 10.0])
    X = screening_design(lo, hi, 0, [3, 3, 5])
    # a value landscape whose best pairs are known, each with its best Psi_V level at 60 deg:
    # v = -|gamma - 5| - |Dz - 5| / 5 - 1e-3 |Psi - 60|
    refine = refinement(["psi_v_deg", "gamma_v_deg", "dz_v_m"], lo, hi)
    v = -np.abs(X[:, 1] - 5.0) - np.abs(X[:, 2] - 5.0) / 5.0 - 1e-3 * np.abs(X[:, 0] - 60.0)
    new = refine(X, v)
    assert new.shape == (4 * REFINE_COMBOS, 3)  # the bracket of 60 deg: 40, 50, 70, 80
    assert set(np.unique(new[:, 0])) == {40.0, 50.0, 70.0, 80.0}
    pairs = {tuple(r) for r in new[:, 1:]}
    # pair values 0 (5, 5), -1 (5, 0) and (5, 10), -2 (5, -5), -3 (5, -10), -5 (0, 5), ...
    assert pairs == {(5.0, 5.0), (5.0, 0.0), (5.0, 10.0), (5.0, -5.0)}
    assert not any(np.all(np.isclose(X, r), axis=1).any() for r in new)  # only levels not screened yet
    # best level at the box's end (90 deg): its bracket 60-90 gets 70 and 80 only
    new = refine(X, v + 1e-1 * X[:, 0])
    assert new.shape == (2 * REFINE_COMBOS, 3) and set(np.unique(new[:, 0])) == {70.0, 80.0}
    # nothing to refine when Psi_V is fixed
    assert refinement(["gamma_v_deg", "dz_v_m"], lo[1:], hi[1:]) is None


def test_gust_and_lag_tangents_equal_central_differences(unsteady):
    # gust gradient and amplitude on the model with UVLM lag states (the tangent's lag algebra and W solve)
    sens = Sensitivity(unsteady, 2, ["wing_y2p79_My", "n_z"], inputs=gust_input(unsteady, None), gust_tangents=True)
    # The history is piecewise smooth in H: the gust rate has a corner at the trailing edge s = 2H, so the
    # derivative jumps where a stage time puts a panel on it; a central difference of step st straddles
    # such a sample with probability ~ (panels x stages per step) 2 st / (V h) (measured: st = 1e-3 m
    # errors 5e-5, st = 1e-4 m 8e-10; H off round numbers, where grid coincidences are exact)
    err = _fd_errors(sens, np.array([37.3, 8.0]), 1.5, 0.02, [1e-4, 1e-3])
    assert np.all(err < 1e-6), err


def test_a_run_stopped_early_is_the_start_of_the_whole_run(unsteady):
    # t_stop: the same steps (and inputs) as the run to t_end, ended at the first step end at or after
    # t_stop; its outputs and tangents are the whole run's up to there (the same operations on inputs
    # formed for fewer steps: equal to round-off, 1e-12 of the largest value, measured 0)
    sens = Sensitivity(unsteady, 2, ["wing_y2p79_My", "n_z"], inputs=gust_input(unsteady, None), gust_tangents=True)
    p = np.array([30.0, 8.0])
    whole = sens.run(p, 1.5, 0.02)
    part = sens.run(p, 1.5, 0.02, t_stop=0.61)
    n = part.t.size
    assert n == 32 and np.array_equal(part.t, whole.t[:n])
    for a, b in ((part.y, whole.y[:n]), (part.dy, whole.dy[:n])):
        assert np.all(np.abs(a - b).max(axis=0) <= 1e-12 * np.abs(b).max(axis=0))


def test_rudder_node_tangents_equal_central_differences(flexible_steady):
    sens = Sensitivity(flexible_steady, 4, ["vtp_z1p85_My", "beta"], inputs=rudder_input(flexible_steady, 2.0, 4))
    err = _fd_errors(sens, np.array([5.0, -3.0, 2.0, 4.0]), 2.0, 0.02, [1e-3] * 4)
    assert np.all(err < 1e-6), err


def test_ks_aggregate_bounds_the_peak_and_its_gradient():
    rng = np.random.default_rng(3)
    v = rng.normal(size=50)
    g = rng.normal(size=(50, 2))
    for rho in (1.0, 10.0, 100.0):
        ks, grad = ks_aggregate(v, g, rho)
        assert v.max() <= ks <= v.max() + np.log(v.size) / rho + 1e-12
        # gradient: directional derivative along the rows of g (d v = g dp), central differences
        dp = np.array([1e-6, -2e-6])
        fd = (ks_aggregate(v + g @ dp, None, rho)[0] - ks_aggregate(v - g @ dp, None, rho)[0]) / 2
        assert abs(fd - grad @ dp) < 1e-9 * max(1.0, abs(fd))


def test_encounter_search_beats_a_grid_that_brackets_the_optimum(rigid):
    # symmetric crossing, offset Dz_V searched: the wing-root bending peaks at an interior offset (a core
    # passing just by the wing root); the grid -10/0/10 m of the envelope brackets it
    base = WakeEncounter(d_V=60.0, Psi_V=np.pi / 2)
    res, sens = search_encounter(rigid, "wing_y2p79_My", "max", {"dz_v_m": (-10.0, 10.0)}, base, 1, check=False)
    grid = [PeakProblem(sens, res.extra["duration"], 0.01, "max", 0.0).evaluate(np.array([dz]), False, "grid")[0]
            for dz in (-10.0, 0.0, 10.0)]
    assert -10.0 < res.worst_p[0] < 10.0
    assert res.worst_value > max(grid) + 0.01 * abs(res.worst_value - res.extra["trim_value"])
    assert res.simulations < 30


def test_encounter_search_over_the_crossing_angle_reaches_the_envelope_grid_within_its_budget(rigid):
    # Psi_V and Dz_V searched (gamma_V 0, d_V 60 m): the envelope's grid in these two is Psi_V 30..90 step
    # 10 x Dz_V -10/0/10 (21 runs); the search, with the refined start design, reaches at least its best
    # with a budget of 15 simulation equivalents (a hard limit)
    base = WakeEncounter(d_V=60.0)
    bounds = {"psi_v_deg": (30.0, 90.0), "dz_v_m": (-10.0, 10.0)}
    res, sens = search_encounter(rigid, "htp_y1p16_My", "abs", bounds, base, 2, check=False, budget=15.0)
    assert res.simulations <= 15.0
    assert res.extra["n_screen"] > 15  # 3 x 5 first stage and the Psi_V refinement
    from symaero.integral.parameterised import encounter_of

    length = float(np.ptp(rigid.model.surface_points()[:, 0]))
    prob = PeakProblem(sens, lambda p: encounter_of(base, list(bounds), p).suggested_duration(rigid.trim.speed, length),
                       0.01, "abs", 0.0)  # the search's own durations and step
    grid = [abs(prob.evaluate(np.array([psi, dz], float), False, "grid")[0])
            for psi in range(30, 91, 10) for dz in (-10.0, 0.0, 10.0)]
    assert abs(res.worst_value) >= max(grid) * (1 - 1e-12)


def test_tuned_gust_equals_a_dense_scan_and_the_bound_exceeds_every_gust(flexible_steady):
    # flexible aircraft (model 3): the wing-root bending has an interior worst gradient at fixed amplitude
    # (gradients 20-80 m here to keep the test quick: one step 2 H_min / V / 20 for all of them)
    pt = flexible_steady
    res, sens = search_gust(pt, "wing_y2p79_My", "min", (20.0, 80.0), 5.0, None, 1, check=False)
    prob = PeakProblem(sens, res.extra["duration"], res.extra["step"], "min", res.extra["trim_value"])
    Hs = np.linspace(20.0, 80.0, 13)
    scan = np.array([prob.evaluate(np.array([H]), False, "scan")[0] for H in Hs])
    k = int(np.argmin(scan))
    fine = np.linspace(Hs[max(k - 1, 0)], Hs[min(k + 1, Hs.size - 1)], 9)  # 1.25 m spacing around the best
    scan_f = np.array([prob.evaluate(np.array([H]), False, "scan")[0] for H in fine])
    trim = res.extra["trim_value"]
    best = trim - scan_f.min()
    assert 20.0 < res.worst_p[0] < 80.0
    assert abs((trim - res.worst_value) - best) <= 5e-3 * best
    assert abs(res.worst_p[0] - fine[np.argmin(scan_f)]) <= 0.005 * (80.0 - 20.0) + 1.25
    assert res.simulations <= GUST_BUDGET
    # matched-filter bound (tuned gust's energy) above every 1-cos gust of the scan
    assert res.extra["bound"] >= np.abs(np.concatenate([scan, scan_f]) - trim).max()
    assert 0.0 < res.extra["tuning_ratio"] <= 1.0


def test_bound_holds_for_the_band_limited_linear_model(rigid):
    # Cauchy-Schwarz: the linear, band-limited response to any 1-cos gust of energy E stays below the bound
    lin = gust_linear_model(rigid, ["wing_y2p79_My"])
    Om = 2 * np.pi * SPEED / 9.0
    t = np.linspace(0.0, 4.0, 81)
    for H in (9.0, 40.0, 107.0):
        E = one_minus_cosine_energy(10.0, H, SPEED)
        y = one_minus_cosine_linear_peak(lin, 10.0, H, SPEED, Om, t)
        assert np.abs(y).max() <= matched_filter_bound(lin, E, Om)


def test_matched_filter_bound_of_a_first_order_system_is_the_closed_form():
    # x' = -a x + b w, y = x: h = b exp(-a t), ||h||_2^2 = b^2 / (2a); band-limited to Omega:
    # (1/pi) int_0^Omega b^2/(omega^2 + a^2) = b^2 atan(Omega/a) / (pi a)
    a, b = 3.0, 2.0
    lin = GustLinearModel(np.array([[-a]]), np.array([[b, 0.0]]), np.array([[1.0]]), np.zeros((1, 2)), np.zeros(1),
                          np.ones(1), ["y"], ["x"])
    E = 0.7
    for Om in (1.0, 30.0, 3000.0):
        exact = np.sqrt(E * b**2 * np.arctan(Om / a) / (np.pi * a))
        assert abs(matched_filter_bound(lin, E, Om) - exact) < 1e-6 * exact
    # Omega -> infinity: sqrt(E) ||h||_2
    assert abs(band_norm(lambda om: b / (1j * om + a), 1e7) - b / np.sqrt(2 * a)) < 1e-4 * b / np.sqrt(2 * a)


def test_rudder_optimum_honours_its_limits_and_beats_the_standard_inputs(rigid):
    travel, rate, nodes, T = 20.0, 30.0, 6, 3.0
    res, _ = search_rudder(rigid, "vtp_z1p85_My", "max", T, travel, rate, nodes, check=False, maxiter=10)
    w = res.worst_p
    dt = T / nodes
    assert np.abs(w).max() <= travel * (1 + 1e-12)
    assert np.abs(np.diff(np.concatenate([[0.0], w]))).max() <= rate * dt * (1 + 1e-12)
    # at least one limit is active at the optimum (a bang-bang-like input), or both are satisfied
    assert res.extra["limits"]["travel_active"] or res.extra["limits"]["rate_active"]
    assert res.worst_value >= res.extra["best_standard"]["value"] - 1e-6 * abs(res.worst_value)
    # re-simulation by the production integrator at half the step: the same peak to 1e-3 of the increment
    inc = res.worst_value - res.extra["trim_value"]
    assert abs(res.extra["resimulation"]["max"] - res.worst_value) < 1e-3 * abs(inc)


def test_cli_encounter_contract(tmp_path):
    out = tmp_path / "wc"
    code, stdout, err = run_cli("worst-case", COARSE, "--incremental-model", "1", "--load", "wing_y2p79_My",
                                "--over", "encounter", "--psi-v", "90", "--gamma-v", "0", "--dz-v=-3:3",
                                "--distance", "60", "--starts", "1", "--autopilot", "on", "--json", "--out", str(out))
    assert code == 0, err
    d = json.loads(stdout)
    for k in ("load", "sense", "over", "worst", "start", "simulations", "gradient_check", "wall_seconds"):
        assert k in d
    assert set(d["worst"]["parameters"]) >= {"psi_v_deg", "gamma_v_deg", "dz_v_m"}
    assert d["worst"]["case"].startswith("A90E00H")
    assert d["gradient_check"]["max_rel_error"] < 1e-6
    # the check's own runs are counted apart from the search's (four forward runs per parameter + one with tangents)
    assert d["gradient_check"]["simulations"] >= 4 * len(d["searched"])
    assert set(d["gradient_check"]["per_parameter"]) == set(d["searched"])
    assert d["worst"]["value"] >= d["start"]["value"]
    # the envelope's LQR autopilot as state feedback, ideal actuators said in the JSON
    assert d["autopilot"]["mode"] == "on" and d["autopilot"]["kind"] == "lqr" and d["autopilot"]["actuators"] == "ideal"
    assert d["simulations"] <= d["cost"]["budget"]
    assert {p.name for p in out.iterdir()} >= {"search_history.json", "worst_case.nc", "search_history.png", "worst_case.png"}


@pytest.mark.parametrize("argv, what", [
    (["--over", "gust", "--gradient", "50:20"], "--gradient"),
    (["--over", "gust", "--fg", "1.5"], "--fg"),
    (["--over", "encounter", "--starts", "0"], "--starts"),
    (["--over", "rudder", "--nodes", "1"], "--nodes"),
    (["--over", "encounter", "--psi-v", "0:90"], "--psi-v"),
])
def test_cli_bad_arguments_exit_2(argv, what):
    code, _, err = run_cli("worst-case", COARSE, "--incremental-model", "1", "--load", "wing_y2p79_My", *argv)
    assert code == 2 and what in err and "Traceback" not in err


def test_cli_bad_out_path_exits_before_work(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = run_cli("worst-case", COARSE, "--load", "n_z", "--over", "gust", "--out", str(f / "sub"))
    assert code == 2 and "Traceback" not in err


def test_linearisation_disturbance_jacobians_equal_central_differences(rigid):
    # B_w, D_w of the linearisation (panel normalwash and its rate) against central differences of the
    # graph along a random gust direction (the graph is smooth in w: step 1e-4 m/s, truncation ~1e-8)
    from symaero.integral.linearise import linearise_integral

    lin = linearise_integral(rigid)
    im = rigid.model
    rng = np.random.default_rng(5)
    dw = rng.normal(size=im.disturbance.size)
    e = 1e-4
    x, u = rigid.trim.x, rigid.trim.u
    fp, yp = (np.asarray(v).ravel() for v in im.function(x, u, e * dw))
    fm, ym = (np.asarray(v).ravel() for v in im.function(x, u, -e * dw))
    assert np.abs((fp - fm) / (2 * e) - lin.B_w @ dw).max() < 1e-6 * np.abs(lin.B_w @ dw).max()
    Dy = lin.D_w[12:] @ dw
    assert np.abs((yp - ym) / (2 * e) - Dy).max() < 1e-6 * np.abs(Dy).max()
    assert lin.D_w.shape[0] == len(lin.system.output_labels) and not np.any(lin.D_w[:12])


def test_simulate_cs25_gust_reports_the_design_amplitude():
    from symaero.flight.cs25 import design_gust_velocity

    code, out, err = run_cli("simulate", COARSE, "--incremental-model", "1", "--input", "gust-1cos", "--gradient", "60",
                             "--cs25", "--fg", "0.8", "--duration", "1", "--json")
    assert code == 0, err
    assert abs(json.loads(out)["amplitude"] - design_gust_velocity(60.0, 0.0, 0.8)) < 1e-12
    code, _, err = run_cli("simulate", COARSE, "--input", "gust-1cos", "--cs25", "--amplitude", "3", "--duration", "1")
    assert code == 2 and "--cs25" in err


def test_search_history_figure_shows_the_running_worst():
    # the "worst so far" line of search_history.png: running max / min / largest magnitude (signed)
    from symaero.commands.worst_case import _running_worst

    v = np.array([-2.0, 5.0, -7.0, 3.0, -1.0, 8.0])
    assert _running_worst(v, "max").tolist() == [-2, 5, 5, 5, 5, 8]
    assert _running_worst(v, "min").tolist() == [-2, -2, -7, -7, -7, -7]
    assert _running_worst(v, "abs").tolist() == [-2, 5, -7, -7, -7, 8]
