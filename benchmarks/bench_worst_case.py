"""Worst-case searches on the generic transport against the 63-case grid and the derivative-free search.

``python benchmarks/bench_worst_case.py [--model 1] [--loads a,b,...] [--no-grid | --grid-from FILE.json]
[--update] [--landscape] [--nelder-mead] [--gust]
[--rudder] [--rudder-single-shooting] [--autopilot] [--tangent-ratio] [--out FILE.json]`` (sets
``OPENBLAS_NUM_THREADS=1``). Encounter: the gradient search of ``symaero worst-case --over encounter`` (two
starts and restarts, budget 30 simulation equivalents, a hard limit; its gradient check's runs apart) for each
load; the grid of ``symaero envelope``'s encounter set
(Psi_V 30...90 step 10, gamma_V -5/0/5, Dz_V -10/0/10, d_V 250 m; one forward run gives every load's
history, so the grid costs 63 simulations for all loads) by a minimal loop; optionally the previous
bounded Nelder-Mead from the best of a 27-point grid (``analyses/worst_case_encounter.py``: scipy's
default initial simplex, 40 evaluations) for every load. Gust: tuned CS-25 gust, the matched-filter bound
and a 13-point scan of H beside it. Rudder (:func:`rudder_row`): the multiple-shooting NLP's optimum
against the best doublet/step (``--rudder-single-shooting``: and the single-shooting SLSQP).
``--landscape``: the peaks over a 105-point lattice at three steps and the start design's screening study
(:func:`landscape`). ``--tangent-ratio``: wall time of a run with tangents over a forward run at a mid-box encounter (three
runs each, medians). Every timing carries ``os.getloadavg()`` (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from symaero.integral.encounter import WakeEncounter  # noqa: E402
from symaero.integral.linearise import trim_integral  # noqa: E402
from symaero.integral.cache import build_or_load  # noqa: E402
from symaero.integral.model import IntegralOptions  # noqa: E402
from symaero.integral.parameterised import encounter_field, encounter_of  # noqa: E402
from symaero.integral.sensitivity import Sensitivity  # noqa: E402
from symaero.integral.simulate import WAKE_VORTEX_STEP  # noqa: E402
from symaero.integral.worst_case import PeakProblem  # noqa: E402
from symaero.integral.worst_case_searches import search_encounter, search_gust, search_rudder  # noqa: E402
from symaero.model import load_model  # noqa: E402
from symaero.outputs import write_text_atomic  # noqa: E402

LOADS = "wing_y2p79_My,wing_ym2p79_My,wing_y2p79_Fz,wing_ym2p79_Fz,vtp_z1p85_My,htp_y1p16_My,htp_ym1p16_My"
NAMES = ["psi_v_deg", "gamma_v_deg", "dz_v_m"]
BOUNDS = {"psi_v_deg": (30.0, 90.0), "gamma_v_deg": (-5.0, 5.0), "dz_v_m": (-10.0, 10.0)}


def say(msg: str) -> None:
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=int, default=1)
    ap.add_argument("--file", default="generic_transport")
    ap.add_argument("--loads", default=LOADS)
    ap.add_argument("--no-grid", action="store_true")
    ap.add_argument("--update", action="store_true",
                    help="start from the --out file's content and replace only what this run measures (keeps the "
                         "grid values with --no-grid, and the gust, rudder and tangent-ratio sections)")
    ap.add_argument("--grid-from", metavar="FILE.json",
                    help="copy the encounter grid's values from an earlier run of this benchmark (same model and "
                         "loads) instead of running the 63 cases")
    ap.add_argument("--nelder-mead", action="store_true")
    ap.add_argument("--gust", action="store_true")
    ap.add_argument("--rudder", action="store_true")
    ap.add_argument("--rudder-single-shooting", action="store_true",
                    help="also the single-shooting SLSQP search of the rudder history (slow on the full model)")
    ap.add_argument("--no-encounter", action="store_true")
    ap.add_argument("--no-search", action="store_true", help="encounter grid (and Nelder-Mead) only")
    ap.add_argument("--sense", default="abs", choices=("max", "min", "abs"))
    ap.add_argument("--starts", type=int, default=2)
    ap.add_argument("--autopilot", action="store_true", help="also search the first load with --autopilot on (LQR)")
    ap.add_argument("--tangent-ratio", action="store_true")
    ap.add_argument("--landscape", action="store_true",
                    help="peaks over the 105-point lattice (Psi_V step 10, gamma_V -5/0/5, Dz_V step 5) at 0.04, 0.08, "
                         "0.01 s and the start design's screening study (:func:`landscape`)")
    ap.add_argument("--out", default="benchmarks/bench_worst_case.json")
    args = ap.parse_args()
    loads = args.loads.split(",")
    model = load_model(args.file)
    t0 = time.perf_counter()
    speed = model.flight.speed
    point = trim_integral(build_or_load(model, speed, 0.0, IntegralOptions.from_model(model, incremental_model=args.model)))
    out: dict = {"model": args.model, "file": args.file, "build_trim_seconds": time.perf_counter() - t0,
                 "states": point.model.state.size, "encounter": {}}
    if args.update and os.path.exists(args.out):
        prev = json.load(open(args.out))
        if prev.get("model") != args.model:
            sys.exit(f"--update {args.out}: model {prev.get('model')}, not {args.model}")
        out = dict(prev, build_trim_seconds=out["build_trim_seconds"], states=out["states"])
        out.setdefault("encounter", {})
    run_note = " ".join(["python"] + sys.argv) + f" (commit {_commit()})"
    base = WakeEncounter(d_V=250.0)
    length = float(np.ptp(point.model.surface_points()[:, 0]))
    if args.grid_from:
        prev = json.load(open(args.grid_from))
        if prev.get("model") != args.model:
            sys.exit(f"--grid-from {args.grid_from}: model {prev.get('model')}, not {args.model}")
        for ld in loads:
            g = prev["encounter"].get(ld, {}).get("grid")
            if g is None:
                sys.exit(f"--grid-from {args.grid_from}: no grid value of {ld}")
            out["encounter"].setdefault(ld, {})["grid"] = dict(g, copied_from=args.grid_from)
    elif not args.no_grid and not args.no_encounter:
        # the 63-case grid by a minimal loop: one forward run per case gives every load
        sens = Sensitivity(point, 3, loads, field=encounter_field(base, 0.0, NAMES))
        tg = time.perf_counter()
        best = {ld: (-np.inf, None, None) for ld in loads}
        measure = {"max": lambda y: y.max(), "min": lambda y: -y.min(), "abs": lambda y: np.abs(y).max()}[args.sense]
        for psi in range(30, 91, 10):
            for gam in (-5.0, 0.0, 5.0):
                for dz in (-10.0, 0.0, 10.0):
                    p = np.array([psi, gam, dz], float)
                    T = encounter_of(base, NAMES, p).suggested_duration(speed, length)
                    r = sens.run(p, WAKE_VORTEX_STEP * np.ceil(T / WAKE_VORTEX_STEP - 1e-9), WAKE_VORTEX_STEP, tangent=False)
                    for i, ld in enumerate(loads):
                        v = float(measure(r.y[:, i]))
                        if v > best[ld][0]:
                            k = int(np.argmax(np.abs(r.y[:, i]))) if args.sense == "abs" else None
                            val = float(r.y[k, i]) if k is not None else (float(r.y[:, i].max()) if args.sense == "max" else float(r.y[:, i].min()))
                            best[ld] = (v, encounter_of(base, NAMES, p).case_key, val)
        wall = time.perf_counter() - tg
        for ld in loads:
            out["encounter"].setdefault(ld, {})["grid"] = {"value": best[ld][2], "case": best[ld][1], "simulations": 63,
                                                           "wall_seconds_all_loads": wall, "loadavg": os.getloadavg()}
        say(f"grid: {wall:.0f} s")
        _save(out, args.out)
    if args.landscape:
        out["landscape"] = dict(landscape(point, loads, args.sense), run=run_note)
        _save(out, args.out)
    if args.tangent_ratio:
        sens = Sensitivity(point, 3, [loads[0]], field=encounter_field(base, 0.0, NAMES))
        p = np.array([60.0, 0.0, 0.0])
        T = WAKE_VORTEX_STEP * np.ceil(encounter_of(base, NAMES, p).suggested_duration(speed, length) / WAKE_VORTEX_STEP - 1e-9)
        fw, tw = [], []
        for _ in range(3):
            fw.append(sens.run(p, T, WAKE_VORTEX_STEP, tangent=False).wall)
            tw.append(sens.run(p, T, WAKE_VORTEX_STEP, tangent=True).wall)
        out["tangent_ratio"] = {"n_p": 3, "forward_seconds": float(np.median(fw)), "tangent_seconds": float(np.median(tw)),
                                "ratio": float(np.median(tw) / np.median(fw)), "goal": 1 + 0.3 * 3, "loadavg": os.getloadavg()}
        say(f"tangent ratio {out['tangent_ratio']['ratio']:.2f} (forward {np.median(fw):.2f} s)")
        _save(out, args.out)
    if not args.no_encounter and not args.no_search:
        for load in loads:
            res, _ = search_encounter(point, load, args.sense, BOUNDS, base, args.starts, None, True, say)
            out["encounter"].setdefault(load, {})["search"] = dict(_search_json(res), run=run_note)
            say(f"{load}: search {res.worst_value:.6g} ({res.extra['case']}), {res.simulations:.1f} sims, {res.wall_seconds:.0f} s")
            _save(out, args.out)
    if args.autopilot:
        from symaero.integral.parameterised import autopilot_gains

        K, info = autopilot_gains(point)
        res, _ = search_encounter(point, loads[0], args.sense, BOUNDS, base, args.starts, K, True, say)
        out["encounter"].setdefault(loads[0], {})["search_autopilot"] = dict(_search_json(res), autopilot=info, run=run_note)
        _save(out, args.out)
    if args.nelder_mead:
        import scipy.optimize as so

        for load in loads:
            prob = PeakProblem(Sensitivity(point, 3, [load], field=encounter_field(base, 0.0, NAMES)),
                               lambda p: encounter_of(base, NAMES, p).suggested_duration(speed, length),
                               WAKE_VORTEX_STEP, args.sense, float(point.outputs()[load]))
            tn = time.perf_counter()
            lo = np.array([b[0] for b in BOUNDS.values()])
            hi = np.array([b[1] for b in BOUNDS.values()])
            f = lambda z: -prob.peak_measure(prob.evaluate(np.clip(z, lo, hi), False, "nm")[0])  # noqa: E731
            grid = [(p, g, d) for p in (30.0, 60.0, 90.0) for g in (-5.0, 0.0, 5.0) for d in (-5.0, 0.0, 5.0)]
            vals = [-f(np.array(z)) for z in grid]
            z0 = np.array(grid[int(np.argmax(vals))])
            r = so.minimize(f, z0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                            options={"maxfev": 40, "xatol": 0.2, "fatol": 1e-4 * abs(max(vals))})
            best_nm = max(prob.log, key=lambda e: prob.peak_measure(e.value))
            out["encounter"].setdefault(load, {})["nelder_mead"] = {
                "value": best_nm.value, "parameters": dict(zip(NAMES, best_nm.p.tolist())),
                "case": encounter_of(base, NAMES, best_nm.p).case_key, "start": z0.tolist(),
                "simulations": len(prob.forward_times), "wall_seconds": time.perf_counter() - tn, "loadavg": os.getloadavg()}
            say(f"{load}: Nelder-Mead {best_nm.value:.6g}, {len(prob.forward_times)} sims")
            _save(out, args.out)
    if args.gust:
        res, _ = search_gust(point, loads[0], args.sense, (9.0, 107.0), None, 1.0, 2, True, say)
        out["gust"] = {"load": loads[0], "value": res.worst_value, "gradient_m": float(res.worst_p[0]),
                       "amplitude_mps": res.extra["amplitude"], "simulations": res.simulations,
                       "wall_seconds": res.wall_seconds, "bound_increment": res.extra["bound"],
                       "tuned_increment": res.extra["tuned_increment"], "tuning_ratio": res.extra["tuning_ratio"],
                       "gradient_check": res.extra["gradient_check"], "n_forward": res.extra["n_forward"],
                       "n_tangent": res.extra["n_tangent"], "tangent_cost_ratio": res.extra["tangent_cost_ratio"],
                       "loadavg": os.getloadavg()}
        _save(out, args.out)
        # a 13-point scan of H beside it (forward runs of the same problem)
        from symaero.integral.parameterised import gust_input
        from symaero.integral.worst_case_searches import design_gust_amplitude

        amp = design_gust_amplitude(point.trim.altitude, 1.0)
        sg = Sensitivity(point, 1, [loads[0]], inputs=gust_input(point, amp), gust_tangents=True)
        pg = PeakProblem(sg, res.extra["duration"], res.extra["step"], args.sense, res.extra["trim_value"])
        Hs = np.linspace(9.0, 107.0, 13)
        vs = [pg.evaluate(np.array([H]), False, "scan")[0] for H in Hs]
        kbest = int(np.argmax([pg.peak_measure(v) for v in vs]))
        out["gust"]["scan"] = {"gradient_m": Hs.tolist(), "value": vs, "best_value": vs[kbest], "best_gradient_m": float(Hs[kbest])}
        _save(out, args.out)
    if args.rudder:
        out["rudder"] = rudder_row(point, args.sense, args.rudder_single_shooting)
        _save(out, args.out)
    print(json.dumps(out, indent=1))


def landscape(point, loads: list[str], sense: str, steps=(0.04, 0.08, 0.01)) -> dict:
    """Peaks of every load over the 105-point lattice Psi_V 30..90 step 10 x gamma_V -5/0/5 x Dz_V -10..10
    step 5 (d_V 250 m) at each step (one forward run per point for all loads), and the screening study:
    for the encounter search's start design (:func:`~symaero.integral.worst_case.screening_design` and
    :func:`~symaero.integral.worst_case_searches.refinement`, all on the lattice) ranked by the peaks at a
    coarse step, the best 0.01 s peak among its 1 and 2 best points over the 63-case grid's best."""
    from symaero.integral.worst_case import screening_design
    from symaero.integral.worst_case_searches import SCREEN_LEVELS, refinement

    base = WakeEncounter(d_V=250.0)
    speed = point.trim.speed
    length = float(np.ptp(point.model.surface_points()[:, 0]))
    sens = Sensitivity(point, 3, loads, field=encounter_field(base, 0.0, NAMES))
    lattice = np.array([[psi, gam, dz] for psi in range(30, 91, 10) for gam in (-5.0, 0.0, 5.0)
                        for dz in (-10.0, -5.0, 0.0, 5.0, 10.0)], float)
    measure = {"max": lambda y: y.max(axis=0), "min": lambda y: -y.min(axis=0), "abs": lambda y: np.abs(y).max(axis=0)}[sense]
    peaks, walls = {}, {}
    for h in steps:
        vals, wall = [], []
        for p in lattice:
            T = encounter_of(base, NAMES, p).suggested_duration(speed, length)
            n = max(1, int(np.ceil(T / h - 1e-9)))
            r = sens.run(p, n * h, h, tangent=False)
            vals.append(measure(r.y))
            wall.append(r.wall)
        peaks[h], walls[h] = np.array(vals), np.array(wall)
        say(f"landscape at {h:g} s: {walls[h].sum():.0f} s")
    fine = peaks[min(steps)]
    grid63 = np.isin(lattice[:, 2], (-10.0, 0.0, 10.0))
    lo, hi = np.array([30.0, -5.0, -10.0]), np.array([90.0, 5.0, 10.0])
    first = screening_design(lo, hi, 6, [SCREEN_LEVELS.get(n, 3) for n in NAMES])
    refine = refinement(NAMES, lo, hi)
    index = lambda X: [int(np.flatnonzero(np.all(np.isclose(lattice, x), axis=1))[0]) for x in X]  # noqa: E731
    study = {}
    for h in steps:
        if h == min(steps):
            continue
        rows = {}
        for j, ld in enumerate(loads):
            i1 = index(first)
            i2 = index(refine(first, peaks[h][i1, j]))
            design = i1 + i2
            order = np.array(design)[np.argsort(peaks[h][design, j])[::-1]]
            best = fine[grid63, j].max()
            rows[ld] = {"top1_over_grid": float(fine[order[0], j] / best),
                        "top2_over_grid": float(fine[order[:2], j].max() / best), "design_points": len(design)}
        study[str(h)] = {"loads": rows, "cost_per_run": float(walls[h].mean() / walls[min(steps)].mean())}
    return {"lattice": lattice.tolist(), "loads": loads, "sense": sense,
            "peaks": {str(h): v.tolist() for h, v in peaks.items()},
            "wall_seconds": {str(h): v.tolist() for h, v in walls.items()}, "screening_study": study,
            "loadavg": os.getloadavg()}


def rudder_row(point, sense: str, single_shooting: bool = False, load: str = "vtp_z1p85_My") -> dict:
    """The rudder NLP (multiple shooting, IPOPT) against the best doublet/step (and, optionally, single
    shooting), with the model's [[control]] rudder limits, 6.5 s, 13 intervals (the CLI defaults)."""
    ctrl = next(c for s in point.model.model.surfaces for c in s.controls if c.name == "rudder")
    travel = min(-ctrl.travel[0], ctrl.travel[1]) if ctrl.travel else 30.0
    rate = ctrl.rate or 40.0
    row = {"load": load, "travel_deg": travel, "rate_deg_s": rate}
    for method in ("multiple-shooting",) + (("single-shooting",) if single_shooting else ()):
        res, _ = search_rudder(point, load, sense, 6.5, travel, rate, 13, True, say, method=method)
        ex = res.extra
        row[method] = {"value": res.worst_value, "increment": res.worst_value - ex["trim_value"],
                       "best_standard": ex["best_standard"], "simulations": res.simulations,
                       "wall_seconds": res.wall_seconds, "rudder_deg": res.worst_p.tolist(), "limits": ex["limits"],
                       "resimulation": ex["resimulation"], "gradient_check": ex["gradient_check"]}
        if "nlp" in ex:
            row[method]["nlp"] = {k: ex["nlp"][k] for k in ("states", "reduced_from", "lag_states", "iterations", "status",
                                                           "wall_seconds", "nlp_value", "value", "rel_difference",
                                                           "max_defect", "polished")}
        say(f"rudder {method}: {res.worst_value:.6g} (best standard {ex['best_standard']['value']:.6g}), "
            f"{res.wall_seconds:.0f} s")
    return row


def _search_json(res) -> dict:
    return {"value": res.worst_value, "parameters": dict(zip(NAMES, res.worst_p.tolist())),
            "case": res.extra["case"], "simulations": res.simulations, "wall_seconds": res.wall_seconds,
            "gradient_check": res.extra["gradient_check"], "tangent_cost_ratio": res.extra["tangent_cost_ratio"],
            "n_forward": res.extra["n_forward"], "n_tangent": res.extra["n_tangent"],
            "aborted_runs": res.extra["aborted_runs"], "starts": res.extra.get("starts"),
            "n_screen": res.extra.get("n_screen"), "screen_simulations": res.extra.get("screen_simulations"),
            "design_points": res.extra["design_points"], "budget": res.extra["budget"],
            "start": {"value": res.start_value, "parameters": dict(zip(NAMES, res.start_p.tolist()))},
            "loadavg": os.getloadavg()}


def _commit() -> str:
    """The checkout's commit (short hash; '+' when the working tree differs), or 'unknown'."""
    import subprocess

    here = os.path.dirname(os.path.abspath(__file__))
    try:
        h = subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                           check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip()
        return h + ("+" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _save(out: dict, path: str) -> None:
    write_text_atomic(path, json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
