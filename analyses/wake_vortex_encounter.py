"""Wake vortex encounter of the generic transport (seed chapter 5: Figs. 5.8-5.9, 5.13-5.19, table 5.2).

The follower (``models/generic_transport.toml``, M 0.3 at sea level, 102.1 m/s) flies through the
120 s old wake of an A380-class generator on approach (:mod:`symaero.integral.encounter`), open
loop (no autopilot), with the seed's incremental models 1-4 (table 5.1; integration 4.2.3).

Run::

    python analyses/wake_vortex_encounter.py [OUTDIR] [--models 1,2,3,4] [--envelope] [--method ros34pw2]

Writes into ``OUTDIR`` (default ``analyses/output/wake_vortex_encounter``):

* ``coefficients_<case>.png``: incremental CL, Cm (and Cl, Cn) over time for the symmetric
  (``Psi_V = 90 deg``) and an asymmetric (30 deg) encounter with Model 1 (Figs. 5.8-5.9);
* ``models_<case>.png``: wing-root, HTP-root and VTP-root loads and the load factor with models
  1-4, normalised by the largest positive value of Model 1 (Figs. 5.13-5.19);
* ``envelope.json`` (with ``--envelope``): per monitor-station load the maximum and minimum over
  the 27 encounters ``Psi_V = 30, 60, 90 deg``, ``gamma_V = -5, 0, 5 deg``, ``Dz_V = -5, 0, 5 m``
  (a subset of table 5.2) with the case key ``AxxEyyHzzz`` of appendix D;
* ``summary.json``: encounter data, peak incremental loads per model and case, wall times.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from symaero.integral.encounter import WakeEncounter
from symaero.integral.linearise import trim_integral
from symaero.integral.model import IntegralModel, IntegralOptions
from symaero.integral.simulate import simulate
from symaero.model import load_model

SPEED, ALTITUDE = 102.1, 0.0
LOADS = ("wing_y2p79_Fz", "wing_y2p79_Mx", "wing_y2p79_My", "htp_y1p16_Mx", "vtp_z1p85_Mx", "fuselage_x45p24_My",
         "n_z_cockpit")


def say(msg: str) -> None:
    print(f"[encounter] {msg}", file=sys.stderr, flush=True)


def build(model, number: int):
    t = time.perf_counter()
    im = IntegralModel(model, SPEED, ALTITUDE, IntegralOptions.from_model(model, incremental_model=number))
    point = trim_integral(im)
    say(f"model {number}: {im.state.size} states, built and trimmed in {time.perf_counter() - t:.1f} s "
        f"(alpha {np.rad2deg(point.trim.alpha):.2f} deg)")
    return point


def run_case(point, enc: WakeEncounter, method: str, dt: float = 0.01):
    length = 60.0
    T = enc.suggested_duration(SPEED, length)
    t = time.perf_counter()
    sim = simulate(point, "wake-vortex", T, dt, encounter=enc, method=method)
    wall = time.perf_counter() - t
    return sim, wall


def increments(sim, names):
    return {n: sim.output(n) - sim.output(n)[0] for n in names if n in sim.output_names}


def save(fig, path: Path) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def plot_coefficients(sim, enc, out: Path) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    inc = increments(sim, ("CL", "Mx", "My", "Mz"))
    ref = sim.output("V")[0]
    labels = {"CL": "dCL", "Mx": "dL [MN m]", "My": "dM [MN m]", "Mz": "dN [MN m]"}
    for ax, k in zip(axs, ("CL", "My", "Mx", "Mz")):
        ax.plot(sim.t, inc[k] / (1.0 if k == "CL" else 1e6))
        ax.set_ylabel(labels[k])
        ax.grid(True, alpha=0.3)
    axs[-1].set_xlabel("t [s]")
    fig.suptitle(f"encounter {enc.case_key}, model 1, V = {ref:.1f} m/s")
    return save(fig, out / f"coefficients_{enc.case_key}.png")


def plot_models(sims: dict, enc, out: Path) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in LOADS if n in next(iter(sims.values())).output_names] + ["n_z"]
    # normalised by model 1's largest positive increment; loads the encounter leaves at round-off
    # (the fin in a symmetric crossing) are left out
    ref = {n: float(np.max(increments(sims[min(sims)], [n])[n])) for n in names}
    big = {n: max(float(np.abs(increments(s, [n])[n]).max()) for s in sims.values()) for n in names}
    names = [n for n in names if ref[n] > 1e-6 * max(big[n], 1.0)]
    fig, axs = plt.subplots(len(names), 1, figsize=(8, 2.0 * len(names)), sharex=True, squeeze=False)
    axs = axs[:, 0]
    for number, sim in sorted(sims.items()):
        inc = increments(sim, names)
        for ax, n in zip(axs, names):
            ax.plot(sim.t, 100 * inc[n] / ref[n], label=f"model {number}")
    for ax, n in zip(axs, names):
        ax.set_ylabel(f"{n} [%]", fontsize=7)
        ax.grid(True, alpha=0.3)
    axs[0].legend(fontsize=7, ncol=4)
    axs[-1].set_xlabel("t [s]")
    fig.suptitle(f"encounter {enc.case_key}: increments in % of model {min(sims)}'s maximum")
    return save(fig, out / f"models_{enc.case_key}.png")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="analyses/output/wake_vortex_encounter")
    ap.add_argument("--models", default="1,2,3,4")
    ap.add_argument("--envelope", action="store_true", help="the 27-case loads envelope with model 1")
    ap.add_argument("--method", default="ros34pw2")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = load_model("generic_transport")
    numbers = [int(s) for s in args.models.split(",")]
    cases = [WakeEncounter(), WakeEncounter(Psi_V=np.deg2rad(30.0))]
    summary = {"speed": SPEED, "altitude": ALTITUDE, "encounters": [c.describe() for c in cases], "runs": []}
    sims: dict[str, dict[int, object]] = {c.case_key: {} for c in cases}
    points = {}
    for number in numbers:
        points[number] = build(model, number)
        for enc in cases:
            sim, wall = run_case(points[number], enc, args.method)
            sims[enc.case_key][number] = sim
            inc = increments(sim, LOADS + ("n_z", "CL"))
            summary["runs"].append({"model": number, "case": enc.case_key, "duration": float(sim.t[-1]),
                                    "wall_seconds": wall, "realtime_factor": float(sim.t[-1]) / wall,
                                    "peaks": {k: [float(v.min()), float(v.max())] for k, v in inc.items()}})
            say(f"model {number}, {enc.case_key}: {sim.t[-1]:.1f} s simulated in {wall:.1f} s; "
                f"n_z {inc['n_z'].min():+.2f}/{inc['n_z'].max():+.2f}, wing-root My "
                f"{inc['wing_y2p79_My'].min() / 1e6:+.2f}/{inc['wing_y2p79_My'].max() / 1e6:+.2f} MN m")
    plots = []
    first = min(numbers)
    for enc in cases:
        plots.append(plot_coefficients(sims[enc.case_key][first], enc, out))
        if len(numbers) > 1:
            plots.append(plot_models(sims[enc.case_key], enc, out))
    if args.envelope:
        env: dict[str, dict] = {}
        point = points[first]
        t0 = time.perf_counter()
        for psi in (30.0, 60.0, 90.0):
            for gam in (-5.0, 0.0, 5.0):
                for dz in (-5.0, 0.0, 5.0):
                    enc = WakeEncounter(Psi_V=np.deg2rad(psi), gamma_V=np.deg2rad(gam), Dz_V=dz)
                    sim, _ = run_case(point, enc, args.method)
                    for n, v in increments(sim, [n for n in sim.output_names if n.endswith(("_Fz", "_Mx", "_My", "_Mz"))]).items():
                        e = env.setdefault(n, {"max": -np.inf, "min": np.inf})
                        i, j = int(np.argmax(v)), int(np.argmin(v))
                        if v[i] > e["max"]:
                            e.update(max=float(v[i]), max_case=enc.case_key, max_time=float(sim.t[i]))
                        if v[j] < e["min"]:
                            e.update(min=float(v[j]), min_case=enc.case_key, min_time=float(sim.t[j]))
        say(f"envelope of 27 encounters in {time.perf_counter() - t0:.0f} s")
        (out / "envelope.json").write_text(json.dumps(env, indent=1))
        summary["envelope"] = {n: env[n] for n in LOADS if n in env}
    summary["plots"] = plots
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps({r["case"] + f"/model{r['model']}": {"realtime_factor": round(r["realtime_factor"], 2),
                                                           "n_z": r["peaks"]["n_z"]} for r in summary["runs"]}, indent=1))


if __name__ == "__main__":
    main()
