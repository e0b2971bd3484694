"""Worst-case searches on the generic transport against the 63-case grid and the derivative-free search.

``python benchmarks/bench_worst_case.py [--model 1] [--loads a,b,...] [--no-grid] [--nelder-mead] [--gust]
[--rudder] [--out FILE.json]`` (sets ``OPENBLAS_NUM_THREADS=1``). Encounter: the gradient search of
``symaero worst-case --over encounter`` (one start) for each load; the grid of ``symaero envelope``'s
encounter set (Psi_V 30...90 step 10, gamma_V -5/0/5, Dz_V -10/0/10, d_V 250 m; one forward run gives
every load's history, so the grid costs 63 simulations for all loads) by a minimal loop; optionally
the previous bounded Nelder-Mead from the best of a 27-point grid (``analyses/worst_case_encounter.py``).
Gust: tuned CS-25 gust and the matched-filter bound. Rudder (:func:`rudder_row`): the multiple-shooting
NLP's optimum against the best doublet/step (``--rudder-single-shooting``: and the single-shooting SLSQP).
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
from symaero.integral.model import IntegralModel, IntegralOptions  # noqa: E402
from symaero.integral.parameterised import encounter_field, encounter_of  # noqa: E402
from symaero.integral.sensitivity import Sensitivity  # noqa: E402
from symaero.integral.simulate import WAKE_VORTEX_STEP  # noqa: E402
from symaero.integral.worst_case import PeakProblem  # noqa: E402
from symaero.integral.worst_case_searches import search_encounter, search_gust, search_rudder  # noqa: E402
from symaero.model import load_model  # noqa: E402

LOADS = "wing_y2p79_My,wing_y2p79_Fz,vtp_z1p85_My,htp_y1p16_My"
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
    ap.add_argument("--nelder-mead", action="store_true")
    ap.add_argument("--gust", action="store_true")
    ap.add_argument("--rudder", action="store_true")
    ap.add_argument("--rudder-single-shooting", action="store_true",
                    help="also the single-shooting SLSQP search of the rudder history (slow on the full model)")
    ap.add_argument("--no-encounter", action="store_true")
    ap.add_argument("--sense", default="abs", choices=("max", "min", "abs"))
    ap.add_argument("--starts", type=int, default=1)
    ap.add_argument("--out", default="benchmarks/bench_worst_case.json")
    args = ap.parse_args()
    loads = args.loads.split(",")
    model = load_model(args.file)
    t0 = time.perf_counter()
    speed = model.flight.speed
    point = trim_integral(IntegralModel(model, speed, 0.0, IntegralOptions.from_model(model, incremental_model=args.model)))
    out: dict = {"model": args.model, "file": args.file, "build_trim_seconds": time.perf_counter() - t0,
                 "states": point.model.state.size, "encounter": {}}
    base = WakeEncounter(d_V=250.0)
    length = float(np.ptp(point.model.surface_points()[:, 0]))
    if not args.no_grid and not args.no_encounter:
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
                                                           "wall_seconds_all_loads": wall}
        say(f"grid: {wall:.0f} s")
        _save(out, args.out)
    if not args.no_encounter:
        for load in loads:
            res, _ = search_encounter(point, load, args.sense, BOUNDS, base, args.starts, None, True, say)
            out["encounter"].setdefault(load, {})["search"] = {"value": res.worst_value, "parameters": dict(zip(NAMES, res.worst_p.tolist())),
                                                 "case": res.extra["case"], "simulations": res.simulations,
                                                 "wall_seconds": res.wall_seconds, "gradient_check": res.extra["gradient_check"],
                                                 "tangent_cost_ratio": res.extra["tangent_cost_ratio"]}
            say(f"{load}: search {res.worst_value:.6g} ({res.extra['case']}), {res.simulations:.1f} sims, {res.wall_seconds:.0f} s")
            _save(out, args.out)
    if args.nelder_mead:
        import scipy.optimize as so

        for load in loads[:1]:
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
            out["encounter"][load]["nelder_mead"] = {"value": best_nm.value, "parameters": np.clip(r.x, lo, hi).tolist(),
                                                     "simulations": len(prob.forward_times),
                                                     "wall_seconds": time.perf_counter() - tn}
            _save(out, args.out)
    if args.gust:
        res, _ = search_gust(point, loads[0], args.sense, (9.0, 107.0), None, 1.0, 2, True, say)
        out["gust"] = {"load": loads[0], "value": res.worst_value, "gradient_m": float(res.worst_p[0]),
                       "amplitude_mps": res.extra["amplitude"], "simulations": res.simulations,
                       "wall_seconds": res.wall_seconds, "bound_increment": res.extra["bound"],
                       "tuned_increment": res.extra["tuned_increment"], "tuning_ratio": res.extra["tuning_ratio"],
                       "gradient_check": res.extra["gradient_check"]}
        # dense scan over H for the check (forward runs)
        _save(out, args.out)
    if args.rudder:
        out["rudder"] = rudder_row(point, args.sense, args.rudder_single_shooting)
        _save(out, args.out)
    print(json.dumps(out, indent=1))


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


def _save(out: dict, path: str) -> None:
    with open(path, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
