"""Integral aircraft model of the generic transport: build, trim, linearisation, simulation speed.

Run: ``python benchmarks/bench_integral.py [--full-wake] [--blas-threads N] [--baseline-seconds S]``.

Prints the wall time of build, trim and exact linearisation with the reduced wake
(``[integral].wake_tol``) and the simulation speed - simulated seconds per wall second - of a
10 m/s, H = 60 m 1-cos gust (3 s, outputs every 0.02 s) for each integrator in the same process:

* ``ros34pw2`` (the default; partitioned model, Rosenbrock-W of order 3, h = 0.05 s): "cold" is
  the first simulation of a model (it builds the partitioned graphs, ~0.15 s), "warm" a repeat
  (e.g. the next gust length of a sweep);
* ``ros2``: the partitioned model with ROS2, 4 steps per output step (the previous method);
* ``rosenbrock``: the previous one-piece ROS2 (dense LU of the whole W), and ``cvodes``.

With ``--full-wake`` the same for the full wake (``wake_tol = 0``: all 4012 lag states); the
one-piece baselines are slow there and run for ``--baseline-seconds`` of simulated time only.
Accuracy columns: the largest deviation of the n_z and wing-root bending increments from the
reference (CVODES for the reduced wake; ``ros34pw2`` with h = 2.5 ms, converged to 1e-5, for the
full wake), over the reference's peak increment.

BLAS threads: OpenBLAS's threaded matrix-vector products spin on a busy 2-core machine (a
75 x 4012 product took 88 ms instead of 1.5 ms with other jobs running); the benchmark therefore
sets ``OPENBLAS_NUM_THREADS`` (default 1) before numpy loads.
"""

from __future__ import annotations

import argparse
import os
import sys


def _blas_threads() -> str:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--blas-threads", default="1")
    a, _ = ap.parse_known_args()
    return a.blas_threads


if __name__ == "__main__":
    os.environ["OPENBLAS_NUM_THREADS"] = _blas_threads()

import time  # noqa: E402

import numpy as np  # noqa: E402

from symaero.integral.linearise import linearise_integral, trim_integral  # noqa: E402
from symaero.integral.model import IntegralModel, IntegralOptions  # noqa: E402
from symaero.integral.simulate import simulate  # noqa: E402
from symaero.model import load_model  # noqa: E402

GUST = dict(amplitude=10.0, gradient=60.0)
DURATION = 3.0
LOADS = ("n_z", "wing_y2p79_My")


def stage(label: str, f):
    t = time.perf_counter()
    out = f()
    print(f"{label:52s} {time.perf_counter() - t:8.2f} s", flush=True)
    return out


def errors(sim, ref) -> str:
    n = min(sim.t.size, ref.t.size)
    out = []
    for name in LOADS:
        a = sim.output(name)[:n] - sim.output(name)[0]
        b = ref.output(name)[:n] - ref.output(name)[0]
        out.append(f"{name} {np.abs(a - b).max() / np.abs(b).max():.1e}")
    return ", ".join(out)


def run(tp, method: str, duration: float, label: str, ref=None, **kw):
    t = time.perf_counter()
    sim = simulate(tp, "gust-1cos", duration, 0.02, method=method, **GUST, **kw)
    dt = time.perf_counter() - t
    acc = f"  [{errors(sim, ref)}]" if ref is not None else ""
    print(f"  {label:50s} {dt:8.2f} s  {duration / dt:7.2f} sim s / wall s{acc}", flush=True)
    return sim


def simulations(tp, title: str, baseline_seconds: float, reference: str, cvodes: bool = True) -> None:
    print(f"simulation, {title} ({tp.model.state.size} states), 1-cos gust U = 10 m/s, H = 60 m, outputs every 0.02 s")
    # the first partitioned run of a model builds its graphs ("cold"): before any reference run
    cold = run(tp, "ros34pw2", DURATION, f"ros34pw2 (default, h = 0.05 s), cold, {DURATION:g} s")
    run(tp, "ros34pw2", DURATION, f"ros34pw2 (default, h = 0.05 s), warm, {DURATION:g} s")
    if reference == "cvodes":
        ref = run(tp, "cvodes", DURATION, f"cvodes (rtol 1e-6), {DURATION:g} s")
    else:
        ref = run(tp, "ros34pw2", DURATION, f"reference: ros34pw2 h = 2.5 ms, {DURATION:g} s", step=0.0025)
    print(f"  {'accuracy of the default':50s} [{errors(cold, ref)}]")
    run(tp, "ros34pw2", DURATION, f"ros34pw2 h = 0.025 s, {DURATION:g} s", ref, step=0.025)
    run(tp, "ros2", DURATION, f"ros2 partitioned (h = 5 ms), {DURATION:g} s", ref)
    d = DURATION if reference == "cvodes" else baseline_seconds
    if d > 0:
        run(tp, "rosenbrock", d, f"rosenbrock: one-piece ROS2 (h = 5 ms), {d:g} s", ref)
    if reference != "cvodes" and baseline_seconds > 0 and cvodes:
        run(tp, "cvodes", baseline_seconds, f"cvodes (rtol 1e-6), {baseline_seconds:g} s", ref)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full-wake", action="store_true")
    ap.add_argument("--blas-threads", default="1", help="OPENBLAS_NUM_THREADS (set before numpy loads)")
    ap.add_argument("--baseline-seconds", type=float, default=0.2,
                    help="simulated time of the one-piece baselines with the full wake (0: skip them; measured "
                         "0.0027 sim s / wall s for rosenbrock, dominated by the dense 4044 x 4044 jacobian)")
    ap.add_argument("--full-wake-cvodes", action="store_true",
                    help="also run CVODES on the full wake for --baseline-seconds (slow: 0.2 s did not finish in "
                         "12 minutes on the 2-core machine)")
    args = ap.parse_args()
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, load average "
          f"{' '.join(open('/proc/loadavg').read().split()[:3]) if os.path.exists('/proc/loadavg') else '?'}")
    m = load_model("generic_transport")
    im = stage("build (reduced wake)", lambda: IntegralModel(m, 102.1, 0.0))
    print(f"  states {im.state.size}, lag states {im.wake_reduction['full_order']} -> {im.wake_reduction['reduced_order']}, "
          f"error {im.wake_reduction['max_rel_error']:.2e}")
    tp = stage("trim (flexible, level)", lambda: trim_integral(im))
    stage("exact linearisation + mode classification", lambda: linearise_integral(tp))
    simulations(tp, "reduced wake", DURATION, "cvodes")
    if args.full_wake:
        imf = stage("build (full wake)", lambda: IntegralModel(m, 102.1, 0.0, IntegralOptions.from_model(m, wake_tol=0.0)))
        print(f"  states {imf.state.size}")
        tpf = stage("trim (full wake model, lag states at zero)", lambda: trim_integral(imf))
        simulations(tpf, "full wake", args.baseline_seconds, "ros34pw2", cvodes=args.full_wake_cvodes)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
