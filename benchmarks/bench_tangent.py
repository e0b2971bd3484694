"""Cost of one gradient in units of one simulation: tangent-linear ROS34PW2 runs against forward runs.

``python benchmarks/bench_tangent.py [--models 1,4] [--runs 5] [--no-reference] [--out FILE.json]`` (sets
``OPENBLAS_NUM_THREADS=1``). For each incremental model of the generic transport (cached build), the
wake-encounter Sensitivity of the worst-case search (``n_p = 3``: Psi_V, gamma_V, Dz_V at (60, 0, 0),
d_V 250 m, 0.01 s steps, one output ``wing_y2p79_My``): ``--runs`` alternating forward
(``tangent=False``) and tangent runs, medians of their wall times and per step, their ratio (the issue's
goal is ``1 + 0.3 n_p = 1.9``; also the ratio of the process times, less sensitive to a busy machine),
and the same with the model's inlined graphs (``sensitivity.PROJECTED = False``: the stage before the
projected small part and the vortex kernel) unless ``--no-reference``; the
fast run's outputs and tangents against the reference's (max relative differences). The same for the
gust search's Sensitivity (``n_p = 1``: the 1-cos gradient H = 60 m at U = 10 m/s, the search's step
``2 H_min / V / 20`` with H_min = 9 m, ``2 H_max / V + 1.5 s`` of flight; goal ``1.3``) under ``"gust"``.
Every timing carries ``os.getloadavg()`` (the machine is shared). Default output ``benchmarks/bench_tangent.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from symaero.integral import sensitivity as sensitivity_module  # noqa: E402
from symaero.integral.cache import build_or_load  # noqa: E402
from symaero.integral.encounter import WakeEncounter  # noqa: E402
from symaero.integral.linearise import trim_integral  # noqa: E402
from symaero.integral.model import IntegralOptions  # noqa: E402
from symaero.integral.parameterised import encounter_field, encounter_of, gust_input  # noqa: E402
from symaero.integral.sensitivity import Sensitivity  # noqa: E402
from symaero.integral.simulate import WAKE_VORTEX_STEP  # noqa: E402
from symaero.model import load_model  # noqa: E402
from symaero.outputs import write_text_atomic  # noqa: E402

NAMES = ["psi_v_deg", "gamma_v_deg", "dz_v_m"]
P = np.array([60.0, 0.0, 0.0])
OUTPUT = "wing_y2p79_My"


def say(msg: str) -> None:
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


def encounter_case(point, T: float) -> tuple:
    """``(make, p, T, h)`` of the encounter search's Sensitivity."""
    return (lambda: Sensitivity(point, len(NAMES), [OUTPUT], field=encounter_field(WakeEncounter(d_V=250.0), 0.0, NAMES)),
            P, T, WAKE_VORTEX_STEP)


def gust_case(point) -> tuple:
    """``(make, p, T, h)`` of the gust search's Sensitivity (:data:`GUST`)."""
    V = float(point.trim.speed)
    return (lambda: Sensitivity(point, 1, [OUTPUT], inputs=gust_input(point, GUST["amplitude"]), gust_tangents=True),
            np.array([GUST["H"]]), 2 * GUST["H_max"] / V + 1.5, 2 * GUST["H_min"] / V / 20)


#: the gust case: gradient H (m), fixed amplitude (m/s), the range of H that sets step and duration
GUST = {"H": 60.0, "amplitude": 10.0, "H_min": 9.0, "H_max": 107.0}


def timed(fast: bool, case: tuple, runs: int) -> tuple[dict, object, object]:
    """Medians of ``runs`` alternating forward and tangent runs (after one warm-up of each)."""
    make, p, T, h = case
    sensitivity_module.PROJECTED = fast
    try:
        sens = make()
        rf = sens.run(p, T, h, tangent=False)
        rt = sens.run(p, T, h, tangent=True)
        fw, tw, fc, tc, loads = [], [], [], [], []
        for _ in range(runs):
            c0 = time.process_time()
            fw.append(sens.run(p, T, h, tangent=False).wall)
            c1 = time.process_time()
            tw.append(sens.run(p, T, h, tangent=True).wall)
            c2 = time.process_time()
            fc.append(c1 - c0)
            tc.append(c2 - c1)
            loads.append(os.getloadavg()[0])
    finally:
        sensitivity_module.PROJECTED = True
    steps = rf.t.size - 1
    f, t = float(np.median(fw)), float(np.median(tw))
    return ({"forward_seconds": f, "tangent_seconds": t, "ratio": t / f, "forward_ms_per_step": 1e3 * f / steps,
             "tangent_ms_per_step": 1e3 * t / steps, "forward_runs": fw, "tangent_runs": tw,
             "ratio_process_time": float(np.median(tc) / np.median(fc)), "loadavg": loads}, rf, rt)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default="1,4")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--out", default=str(Path(__file__).with_name("bench_tangent.json")))
    args = ap.parse_args()
    model = load_model("generic_transport")
    speed = model.flight.speed
    out = {"case": {"parameters": NAMES, "p": P.tolist(), "output": OUTPUT, "step": WAKE_VORTEX_STEP, "d_V": 250.0},
           "goal": 1 + 0.3 * len(NAMES), "models": {}}
    for number in (int(v) for v in args.models.split(",")):
        point = trim_integral(build_or_load(model, speed, 0.0, IntegralOptions.from_model(model, incremental_model=number)))
        length = float(np.ptp(point.model.surface_points()[:, 0]))
        T = WAKE_VORTEX_STEP * np.ceil(encounter_of(WakeEncounter(d_V=250.0), NAMES, P).suggested_duration(speed, length)
                                       / WAKE_VORTEX_STEP - 1e-9)
        for kind, case in (("encounter", encounter_case(point, T)), ("gust", gust_case(point))):
            entry = measure(case, args.runs, not args.no_reference, f"Model {number} {kind}")
            entry["fast"].update(nS=point.model.layouts.structural.size, nA=int(point.model.nA))
            if kind == "encounter":
                out["models"][str(number)] = entry
            else:
                out.setdefault("gust", {"case": GUST, "goal": 1.3})[str(number)] = entry
            write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")


def measure(case: tuple, runs: int, reference: bool, label: str) -> dict:
    """The fast path's timings, and the reference's with the largest differences of the two runs."""
    row, rf, rt = timed(True, case, runs)
    row.update(steps=int(rf.t.size - 1))
    say(f"{label}: forward {row['forward_seconds']:.3f} s, tangent {row['tangent_seconds']:.3f} s, ratio {row['ratio']:.2f}")
    entry = {"fast": row}
    if reference:
        ref, qf, qt = timed(False, case, runs)
        entry["reference"] = ref
        entry["max_rel_difference"] = {
            "y_forward": float(np.abs(rf.y - qf.y).max() / np.abs(qf.y).max()),
            "y_tangent_run": float(np.abs(rt.y - qt.y).max() / np.abs(qt.y).max()),
            "dy": float((np.abs(rt.dy - qt.dy).max(axis=(0, 1)) / np.abs(qt.dy).max(axis=(0, 1))).max())}
        say(f"{label} reference: forward {ref['forward_seconds']:.3f} s, tangent {ref['tangent_seconds']:.3f} s, "
            f"ratio {ref['ratio']:.2f}; differences {entry['max_rel_difference']}")
    return entry


if __name__ == "__main__":
    main()
