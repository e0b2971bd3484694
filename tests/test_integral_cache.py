"""The build cache of the integral model (issue 14): hit = fresh build, key, stale and corrupt entries.

The conftest's session fixture points SYMAERO_CACHE at a temporary folder (never the user's);
the tests here use their own folder so that hits and misses are theirs.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import run_cli
from test_integral_model import coarse_transport

from symaero.integral import cache
from symaero.integral.linearise import linearise_integral, trim_integral
from symaero.integral.model import IntegralOptions
from symaero.integral.projected import vlm_quasi_steady
from symaero.integral.quasi_steady import ENTRY_FIELDS
from symaero.integral.simulate import simulate
from symaero.model import model_from_dict


@pytest.fixture()
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMAERO_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture(scope="module")
def model():
    return model_from_dict(coarse_transport(), "coarse_transport")


def test_hit_equals_the_fresh_build(folder, model):
    a = cache.build_or_load(model, 100.0, 0.0)
    b = cache.build_or_load(model, 100.0, 0.0)
    assert (a.cache_status, b.cache_status) == ("miss", "hit")
    assert len(list(folder.iterdir())) == 1
    ta, tb = trim_integral(a, speed=105.0), trim_integral(b, speed=105.0)
    assert np.array_equal(ta.trim.x, tb.trim.x)  # the same graph: bit for bit
    la, lb = linearise_integral(ta), linearise_integral(tb)
    for M in "ABCD":
        assert np.array_equal(getattr(la.system, M), getattr(lb.system, M))
    assert [m.name for m in la.modes] == [m.name for m in lb.modes]
    sa, sb = simulate(ta, "gust-1cos", 0.4, 0.02), simulate(tb, "gust-1cos", 0.4, 0.02)
    assert np.array_equal(sa.y, sb.y)
    assert b.wake_reduction == a.wake_reduction and b.outputs.names == a.outputs.names
    # the VLM's quasi-steady unit solutions come back from the entry (the projected sensitivities use them)
    qa, qb = vlm_quasi_steady(a), vlm_quasi_steady(b)
    assert b.qs is None and qb is b.stored_quasi_steady
    for name in ENTRY_FIELDS + ("control_names",):
        assert np.array_equal(getattr(qa, name), getattr(qb, name)), name


def test_key_follows_options_flight_point_and_content(folder, model):
    opt = IntegralOptions.from_model(model)
    k0, _ = cache.cache_key(model, 100.0, 0.0, opt, 0.3)
    assert cache.cache_key(model, 100.0, 0.0, opt, 0.3)[0] == k0
    assert cache.cache_key(model, 100.0, 0.0, IntegralOptions.from_model(model, modes=3), 0.3)[0] != k0
    assert cache.cache_key(model, 101.0, 0.0, opt, 0.3)[0] != k0
    assert cache.cache_key(model, 100.0, 0.0, opt, 0.31)[0] != k0
    assert cache.cache_key(model, 100.0, 0.0, opt, 0.3, mass_case="MTOW")[0] != k0
    raw = coarse_transport()
    raw["structure"]["beam"][1]["EIy"][0] *= 1.01
    assert cache.cache_key(model_from_dict(raw, "coarse_transport"), 100.0, 0.0, opt, 0.3)[0] != k0


def test_key_follows_referenced_files(tmp_path, folder, models_dir):
    text = (models_dir / "generic_transport.toml").read_text()
    path = tmp_path / "m.toml"
    path.write_text(text)
    from symaero.model import load_model

    m = load_model(str(path))
    opt = IntegralOptions.from_model(m)
    k0 = cache.cache_key(m, 100.0, 0.0, opt, 0.3)[0]
    path.write_text(text + "\n# a comment changes the file\n")
    assert cache.cache_key(load_model(str(path)), 100.0, 0.0, opt, 0.3)[0] != k0
    db = tmp_path / "db.npz"
    np.savez(db, a=np.zeros(1))
    opt_db = IntegralOptions(aero_database=str(db))
    k1 = cache.cache_key(m, 100.0, 0.0, opt_db, 0.3)[0]
    np.savez(db, a=np.ones(1))
    assert cache.cache_key(m, 100.0, 0.0, opt_db, 0.3)[0] != k1


@pytest.mark.parametrize("damage", ["truncate", "manifest", "delete"])
def test_corrupt_or_stale_entries_are_rebuilt(folder, model, damage):
    a = cache.build_or_load(model, 100.0, 0.0)
    entry = next(folder.iterdir())
    target = entry / f"core{cache.GRAPH}"
    if damage == "truncate":
        target.write_bytes(target.read_bytes()[:1000])
    elif damage == "manifest":
        man = json.loads((entry / "manifest.json").read_text())
        man["key"] = "0" * 64
        (entry / "manifest.json").write_text(json.dumps(man))
    else:
        target.unlink()
    b = cache.build_or_load(model, 100.0, 0.0)
    assert b.cache_status == "miss"
    c = cache.build_or_load(model, 100.0, 0.0)
    assert c.cache_status == "hit"
    x = trim_integral(a).trim.x
    assert np.array_equal(x, trim_integral(c).trim.x)
    assert not [p for p in entry.iterdir() if ".part" in p.name]  # atomic writes leave no temporaries


def test_no_cache_leaves_the_folder_alone(folder, model):
    im = cache.build_or_load(model, 100.0, 0.0, use_cache=False)
    assert im.cache_status == "off" and not folder.exists()


def test_cache_folder_default_is_the_user_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("SYMAERO_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    import sys

    if sys.platform.startswith("linux"):
        assert cache.cache_folder() == tmp_path / "xdg" / "symaero"
    monkeypatch.setenv("SYMAERO_CACHE", str(tmp_path / "mine"))
    assert cache.cache_folder() == tmp_path / "mine"


QUICK = ("generic_transport", "--structure", "rigid", "--aerodynamics", "steady")


def test_cli_cache_hit_and_no_cache(folder):
    """Second run a hit (same numbers), ``--no-cache`` neither reads nor writes the cache."""
    runs = []
    for extra in ((), (), ("--no-cache",)):
        code, out, err = run_cli("trim", *QUICK, "--json", *extra)
        assert code == 0, err
        runs.append(json.loads(out))
    assert [r["build"]["cache"] for r in runs] == ["miss", "hit", "off"]
    assert runs[0]["alpha_deg"] == runs[1]["alpha_deg"] == runs[2]["alpha_deg"]
    assert len(list(folder.iterdir())) == 1
    code, _, err = run_cli("trim", *QUICK, "--param", "bogus=1")
    assert code == 2 and "--param" in err


# -- what a hit loads, and the graph-light forms it uses (issue 14: hits under 3 s) --------------
@pytest.mark.parametrize("overrides", [{}, {"structure": "rigid"}, {"structure": "quasi-flexible"}, {"bodies": True}])
def test_chain_jacobians_equal_the_whole_graphs_AD(model, overrides):
    """:mod:`.chain_jacobians` (partitioned graph's jacobian chained with the RFA matrices and
    the speed scaling) equals AD of the whole graph, off trim: lag states and gusts nonzero, the
    speed 5 % off the build's (the ds/dV_B terms), parameters off their defaults; also with
    respect to the parameters. Tolerance: round-off of the reordered sums."""
    import casadi as ca

    from symaero.integral.chain_jacobians import model_jacobians

    m = cache.build_or_load(model, 100.0, 0.0, IntegralOptions.from_model(model, **overrides))
    tr = trim_integral(m, speed=105.0)
    rng = np.random.default_rng(1)
    x = np.asarray(tr.trim.x, float).copy()
    nS = m.state.size - m.nA
    x[nS:] = 1e-2 * rng.standard_normal(m.nA)
    x[:nS] += 1e-3 * rng.standard_normal(nS) * np.maximum(1.0, np.abs(x[:nS]))
    w = 0.3 * rng.standard_normal(m.disturbance.size)
    p0 = np.asarray(m.parameter_defaults, float) * 1.05 + [2.0, 0.0]  # (dT_isa = 2 K, cd0 + 5 %)
    J = model_jacobians(m, x, tr.trim.u, w, p0)
    xs, us, ws = ca.MX.sym("x", m.state.size), ca.MX.sym("u", m.inputs.size), ca.MX.sym("w", m.disturbance.size)
    ps = ca.MX.sym("p", m.parameters.size)
    xd, y = m.parametric(xs, us, ws, ps)
    ref = ca.Function("J", [xs, us, ws, ps], [ca.jacobian(xd, v) for v in (xs, us, ws, ps)]
                      + [ca.jacobian(y, v) for v in (xs, us, ws, ps)])
    got_all = (J.A, J.B, J.Bw, J.Bp, J.Cx, J.Du, J.Dw, J.Dp)
    for got, want in zip(got_all, ref(x, tr.trim.u, w, p0)):
        want = np.asarray(want)
        assert got.shape == want.shape
        assert np.abs(got - want).max() <= 1e-11 * np.abs(want).max()


def test_still_air_view_equals_the_whole_graph(model):
    """The trim's expressions from the partitioned graph with ``L = 0`` (:mod:`.still_air`) are the
    whole graph's at zero lag states in still air (identity: the terms L stands for vanish)."""
    import casadi as ca

    from symaero.integral.model import EquilibriumView
    from symaero.integral.still_air import StillAirView, still_air_outputs

    m = cache.build_or_load(model, 100.0, 0.0)
    tr = trim_integral(m, speed=95.0)
    rng = np.random.default_rng(2)
    xs = np.asarray(tr.trim.x[: m.state.size - m.nA], float) * (1 + 1e-2 * rng.standard_normal(m.state.size - m.nA))
    keys = ("xdot", "F_total", "M_total", "F_aero", "rho")
    vals = []
    for view in (StillAirView(m), EquilibriumView(m)):
        x, c, T, ex = view.symbolic()
        f = ca.Function("f", [x, c, T], [ex[k] for k in keys])
        nc = len(m.control_names)
        vals.append([np.asarray(v) for v in f(xs, tr.trim.u[:nc], tr.trim.u[nc:])])
    for a, b in zip(*vals):
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-300)
    y_whole = np.asarray(m.function(tr.trim.x, tr.trim.u, m.zero_disturbance())[1]).ravel()
    assert np.abs(still_air_outputs(m, tr.trim.x, tr.trim.u) - y_whole).max() <= 1e-12 * np.abs(y_whole).max()


def test_a_hit_loads_only_what_it_needs(folder, model):
    """trim, linearise and simulate of a hit never load the whole graph; linearise adds nothing
    to the entry (the chain rule needs no stored jacobian), and the next hit gives the same linear
    model bit for bit."""
    cache.build_or_load(model, 100.0, 0.0)
    b = cache.build_or_load(model, 100.0, 0.0)
    assert b.cache_status == "hit"
    tb = trim_integral(b)
    lb = linearise_integral(tb)
    simulate(tb, "gust-1cos", 0.2, 0.02)
    assert isinstance(b.core, cache.LazyFunction) and b.core._f is None
    entry = next(folder.iterdir())
    assert {p.name for p in entry.iterdir()} == {*cache._FILES, "manifest.json"} - set(cache._OPTIONAL)
    c = cache.build_or_load(model, 100.0, 0.0)
    assert c.cache_status == "hit"
    lc = linearise_integral(trim_integral(c))
    for M in ("A", "B", "C", "D", "B_w", "D_w"):
        assert np.array_equal(getattr(lb, M), getattr(lc, M))
    assert np.array_equal(lb.system.A, lc.A)  # the python-control system, made on first access


def test_sweep_model_from_the_cache(folder, tmp_path):
    """The envelope sweep builds through the cache (one build per worker): a second SweepModel of
    the same configuration is a hit and runs a case to the same numbers bit for bit."""
    from toml_writer import dumps

    from symaero.loads import EncounterCase
    from symaero.loads.sweep import SweepConfig, SweepModel

    p = tmp_path / "coarse_transport.toml"
    p.write_text(dumps(coarse_transport(n_chord=(3, 2, 2))))
    cfg = SweepConfig(str(p), duration=1.0)
    a, b = SweepModel(cfg), SweepModel(cfg)
    assert (a.im.cache_status, b.im.cache_status) == ("miss", "hit")
    ra, rb = a.run(EncounterCase(90.0)), b.run(EncounterCase(90.0))
    assert ra.names == rb.names and np.array_equal(ra.Y, rb.Y)
