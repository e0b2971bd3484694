"""Optimal rudder history by direct multiple shooting with IPOPT (issue 12, :mod:`symaero.integral.rudder_ocp`).

On the coarse transport (flexible, unsteady: 20 rigid/elastic and 128 lag states): the interval tangents
against central differences of the interval function, and one ``symaero worst-case --over rudder`` run
whose optimum honours its travel and rate limits, beats the best standard input, has continuity defects
below IPOPT's tolerance, and whose peak re-simulated by the production integrator equals the NLP's.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import MODELS, run_cli

from symaero.integral.linearise import trim_integral
from symaero.integral.model import IntegralModel, IntegralOptions
from symaero.integral.parameterised import rudder_input
from symaero.integral.rudder_ocp import (CONSTR_VIOL_TOL, interval_function, interval_tangent_function, reduce_lag,
                                         reduced_model)
from symaero.integral.sensitivity import Sensitivity
from symaero.model import load_model

COARSE = str(MODELS / "generic_transport_coarse.toml")
LOAD = "vtp_z1p85_My"
T, NODES, TRAVEL, RATE = 3.0, 6, 20.0, 30.0


@pytest.fixture(scope="module")
def point():
    m = load_model(COARSE)
    return trim_integral(IntegralModel(m, 102.1, 0.0, IntegralOptions.from_model(m)))


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rudder") / "wc"
    code, stdout, err = run_cli("worst-case", COARSE, "--load", LOAD, "--over", "rudder", "--duration", str(T),
                                "--nodes", str(NODES), "--rudder-travel", str(TRAVEL), "--rudder-rate", str(RATE),
                                "--no-check", "--json", "--out", str(out))
    assert code == 0, err
    return json.loads(stdout), out


def test_interval_tangents_equal_central_differences(point):
    """The exact tangents of the discrete ROS34PW2 steps (W fixed) against Richardson-extrapolated central
    differences of the same steps (steps e = 2e-2 and 4e-2 of max(|x_j|, 1), truncation O(e^4)):
    relative error < 1e-6 per column. The interval function carries a round-off noise of ~1e-12 of the
    states (the model's QR solves), so smaller steps are noise-limited (1e-5 at e = 1e-5 of the scale)."""
    nodes = 4
    states = Sensitivity(point, nodes, [LOAD], inputs=rudder_input(point, 1.0, nodes)).run(
        np.array([2.0, 4.0, 4.0, 2.0]), 1.0, 0.02, tangent=False).states[0]
    W, V, hsv, err = reduce_lag(point, LOAD, states, 0.02)
    assert err < 1e-4 and 0 < V.shape[1] < point.model.nA
    rm = reduced_model(point, LOAD, W, V, hsv, err)
    F, Ft = interval_function(rm, 0.06, 3), interval_tangent_function(rm, 0.06, 3)
    x = np.asarray(F(rm.x0, 0.0, 20.0)[0]).ravel()  # a state off the trim
    d, r = 2.0, -15.0
    x1, Tx, y, dy = (np.asarray(v) for v in Ft(x, d, r))
    assert np.allclose(x1.ravel(), np.asarray(F(x, d, r)[0]).ravel(), rtol=0, atol=1e-12 * np.abs(x1).max())
    scale = np.concatenate([np.maximum(np.abs(x), 1.0), [1.0, 1.0]])  # SI units: m/s, rad, m; deg, deg/s

    def central(j, e):
        out = []
        for sgn in (1.0, -1.0):
            a = np.concatenate([x, [d, r]])
            a[j] += sgn * e
            xe, ye = F(a[:-2], a[-2], a[-1])
            out.append(np.concatenate([np.asarray(xe).ravel(), np.asarray(ye).ravel()]))
        return (out[0] - out[1]) / (2 * e)

    exact = np.vstack([Tx, dy])
    for j in range(x.size + 2):
        e = 2e-2 * scale[j]
        fd = (4 * central(j, e) - central(j, 2 * e)) / 3
        col = exact[:, j]
        assert np.abs(fd - col).max() <= 1e-6 * np.abs(col).max(), rm.state_names[j] if j < x.size else j


def test_rudder_optimum_honours_its_limits(cli_run):
    d, _ = cli_run
    p = np.array(d["worst"]["parameters"]["rudder_deg"])
    dt = T / NODES
    assert p.size == NODES
    assert np.abs(p).max() <= TRAVEL * (1 + 1e-12)
    assert np.abs(np.diff(np.concatenate([[0.0], p]))).max() <= RATE * dt * (1 + 1e-12)
    lim = d["limits"]
    assert lim["travel_deg"] == TRAVEL and lim["rate_deg_s"] == RATE
    # a bang-bang-like optimum: at least one limit active
    assert lim["travel_active"] or lim["rate_active"]


def test_rudder_nlp_peak_equals_the_resimulated_peak(cli_run):
    """Issue 12: the optimum's peak re-simulated by the production integrator (ROS34PW2 at half the step,
    as ``symaero simulate`` integrates a rudder input) equals the NLP's to 1e-3 of the peak increment
    (the NLP's model differs by the lag reduction, LAG_TOL = 1e-4 of the lag outputs, and by its step)."""
    d, _ = cli_run
    nlp = d["nlp"]
    inc = abs(nlp["nlp_value"] - d["trim_value"])
    assert abs(nlp["value"] - nlp["nlp_value"]) <= 1e-3 * inc
    assert nlp["rel_difference"] <= 1e-3 and not nlp["polished"]
    # the search's value (the full model at the search step) is the same peak
    assert abs(d["worst"]["value"] - nlp["nlp_value"]) <= 1e-3 * inc
    assert abs(d["resimulation"]["value"] - d["worst"]["value"]) <= 1e-3 * inc


def test_symaero_simulate_of_the_returned_input_gives_the_worst_peak(cli_run):
    """Issue 12: the returned input (DIR/rudder_history.csv) simulated by ``symaero simulate --input
    control-history``: its peak increment equals the search's to 1e-3 (the issue's criterion; both are
    the full model with ROS34PW2, the search at its step 0.02 s and simulate at 0.01 s with outputs
    every 0.02 s, whose difference is the integrator's error, measured ~1e-5 of the increment)."""
    d, out = cli_run
    code, stdout, err = run_cli("simulate", COARSE, "--input", "control-history", "--history",
                                str(out / "rudder_history.csv"), "--duration", str(T), "--json")
    assert code == 0, err
    peaks = json.loads(stdout)["incremental_peaks"][LOAD]
    inc = d["worst"]["value"] - d["trim_value"]
    simulated = peaks["max"] if inc > 0 else peaks["min"]
    assert abs(simulated - inc) <= 1e-3 * abs(inc)


@pytest.mark.parametrize("text,what", [("t,rudder\n0,0\n0,1\n", "increase"), ("t,rudder\n0,nan\n", "finite"),
                                       ("t,spoiler\n0,0\n1,2\n", "no control spoiler"), ("x,rudder\n0,0\n", "header"),
                                       ("t,rudder\n0,abc\n", "not a number")])
def test_simulate_bad_history_exits_2(tmp_path, text, what):
    f = tmp_path / "h.csv"
    f.write_text(text)
    code, _, err = run_cli("simulate", COARSE, "--input", "control-history", "--history", str(f), "--duration", "1")
    assert code == 2 and what in err and "Traceback" not in err


def test_rudder_optimum_beats_the_standard_inputs(cli_run):
    d, _ = cli_run
    best = d["best_standard_input"]["value"]
    assert all(e["value"] <= best for e in d["standard_inputs"])
    assert d["worst"]["value"] > best
    assert d["nlp"]["nlp_value"] > d["nlp"]["start_nlp_value"]


def test_rudder_nlp_is_feasible_and_stated(cli_run):
    """Continuity defects at the solution below IPOPT's constraint tolerance, and the NLP's own single
    shooting of the returned input (the interval function chained from the trim) reaches the same peak."""
    d, out = cli_run
    nlp = d["nlp"]
    assert nlp["status"] == "Solve_Succeeded"
    assert nlp["max_defect"] <= CONSTR_VIOL_TOL and nlp["max_rate_defect_deg"] <= 1e-9 * TRAVEL
    inc = abs(nlp["nlp_value"] - d["trim_value"])
    assert abs(nlp["chained_value"] - nlp["nlp_value"]) <= 1e-6 * inc
    for k in ("method", "intervals", "states", "reduced_from", "solver", "iterations", "wall_seconds"):
        assert k in nlp
    assert nlp["method"] == "multiple shooting" and nlp["solver"] == "ipopt" and nlp["intervals"] == NODES
    assert nlp["states"] < nlp["reduced_from"]
    assert {p.name for p in out.iterdir()} >= {"search_history.json", "worst_case.nc", "worst_case.png", "rudder_input.png"}


@pytest.mark.parametrize("value", ["0", "-0.01", "1.0"])
def test_cli_bad_nlp_step_exits_2(value):
    code, _, err = run_cli("worst-case", COARSE, "--load", LOAD, "--over", "rudder", "--duration", "3", "--nodes", "6",
                           "--nlp-step", value)
    assert code == 2 and "--nlp-step" in err and "Traceback" not in err


@pytest.mark.parametrize("option,value", [("--rudder-travel", "inf"), ("--rudder-rate", "nan"), ("--nlp-step", "nan"),
                                          ("--rudder-travel", "-5")])
def test_cli_non_finite_limits_exit_2(option, value):
    code, _, err = run_cli("worst-case", COARSE, "--load", LOAD, "--over", "rudder", option, value)
    assert code == 2 and option in err and "Traceback" not in err
