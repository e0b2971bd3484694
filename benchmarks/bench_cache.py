"""Wall time of the integral-model commands on the generic transport: cache miss and cache hit.

Each command runs as a separate process (what a user waits for, imports included): ``symaero
trim``, ``symaero linearise`` and a 5 s ``symaero simulate --input wake-vortex``, and the setup of
the envelope sweep (``SweepModel``: build or load, trim, partitioned form, field graph; what each
worker of ``symaero envelope`` pays once). Every command gets its own fresh ``SYMAERO_CACHE``: the
first run is a miss (build and save), the repeats are hits. The machine is shared, so the 1-minute
load average (``os.getloadavg``) is printed next to every figure. At the end: the files of one
entry and their sizes (after a trim and a linearise, the entry holds everything they add).

    python benchmarks/bench_cache.py [--repeats N] [--only trim,linearise,...]

Measured (issue 14, 2 cores shared with three other sessions: the load average is given; wall s).
Before: the branch point 5f9a01d (whole graph loaded eagerly, linearisation by AD of the whole
graph, ``Function.save`` files); after: this module's branch.

================  ====================  ====================  ==================================
command           before miss / hit     after miss / hit      (load average)
================  ====================  ====================  ==================================
trim              16.9 / 4.3-4.7        10.8 / 1.8-1.9        before 3.3-3.5, after 2.0-2.1
linearise         34.1 / 22.5-25.3      11.9 / 3.5-3.6        before 3.7-3.9, after 2.0-2.1
simulate 5 s      18.6 / 9.3-9.5        9.5 / 3.5-3.9         before 4.0-4.1, after 2.0
envelope setup    10.3 / 9.4 (no cache) 6.5 / 1.8-2.0         before 4.1-4.2, after 2.0
================  ====================  ====================  ==================================

After merging main's integral-model split (final run, load 2.3-2.8): trim miss 11.1 s, hits
1.8-2.2 s; linearise 11.2 / 3.0-3.6 s; simulate 5 s 12.4 / 4.5-4.9 s; envelope setup 9.6 /
2.2-2.8 s. ``symaero envelope generic_transport --psi-v 70 --gamma-v 0 --dz-v 0 --autopilot both``
twice (load 2.2): setup (sweep time less the two cases) 6.7 s on the miss, 2.3 s on the hit; the
rest of its 45-60 s is the report's figures.

Hits interleaved (``base``/``new`` alternately, the same moment, load 3.9-4.7): trim 3.5/3.9 ->
2.1/2.6, linearise 21.7/21.0 -> 4.3/3.3, simulate 9.1/9.3 -> 4.8/6.0. A run at load 3.2-3.4 gave
trim 1.3-1.8, linearise 2.4-2.9 s. Of a simulate hit (in process, load 4.5): imports 0.8 s,
loading the entry 0.7 s (0.4 s of it rebuilding the structure), trim 0.5 s, partitioned form
0.1 s, the 5 s of flight itself 2.5 s (2000 stages of ROS34PW2, ~1 ms each), outputs 0.2 s.

Final main of session 4 (numba imported lazily, all branches merged; quiet machine, load 1.0,
``--repeats 3``): trim miss 6.71 s, hits 1.28-1.51 s; linearise 7.07 / 1.76-2.11 s; simulate 5 s
8.92 / 2.95-3.66 s; envelope setup 5.35 / 1.26-1.45 s.

Entry of the generic transport after a trim and a linearise: before 160 MB (core.casadi 48,
jac_linearisation.casadi 89 - 131 MB when a hit built it through the loaded graph -,
constants.npz 14.4, jac_lag 4.8, core_lag 4.2); after 23.5 MB (core.casadi.gz 12.4,
constants.npz 9.2, core_lag 0.95, jac_lag 0.91; linearise adds nothing). DC3 (``models/dc3``,
all 2150 lag states) after a trim: before 405 MB (core 289, constants 97), after 53.5 MB
(core 32.2, constants 17.4); DC3 trim hit 23.3 s -> 3.6 s (load 4).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMANDS = {
    "trim": ["trim", "generic_transport", "--json"],
    "linearise": ["linearise", "generic_transport", "--out", "{tmp}/lin.npz", "--json"],
    "simulate 5 s": ["simulate", "generic_transport", "--input", "wake-vortex", "--duration", "5", "--json"],
}
ENVELOPE_SETUP = ("import time; t = time.perf_counter(); from symaero.loads.sweep import SweepConfig, SweepModel; "
                  "SweepModel(SweepConfig('generic_transport'))")


def run(cmd: list[str], env: dict) -> tuple[float, float]:
    """``(wall seconds, load average at the start)`` of one process."""
    load = os.getloadavg()[0]
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t, load


def entry_sizes(cache: Path) -> list[tuple[str, int]]:
    entries = [p for p in cache.iterdir() if p.is_dir()]
    if not entries:
        return []
    e = max(entries, key=lambda p: sum(f.stat().st_size for f in p.iterdir()))
    return sorted(((f.name, f.stat().st_size) for f in e.iterdir()), key=lambda r: -r[1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2, help="hits per command (default 2)")
    ap.add_argument("--only", default=None, help="comma-separated subset of: trim, linearise, simulate, envelope")
    a = ap.parse_args()
    py = [sys.executable]
    todo = {**{k: py + ["-m", "symaero.cli", *v] for k, v in COMMANDS.items()},
            "envelope setup": py + ["-c", ENVELOPE_SETUP]}
    if a.only:
        keep = [s.strip() for s in a.only.split(",")]
        todo = {k: v for k, v in todo.items() if k.split()[0] in keep}
    print(f"{'command':16s} {'miss':>18s} {'hits':>s}")
    sizes = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, cmd in todo.items():
            cache = Path(tmp) / f"cache-{name.split()[0]}"
            env = dict(os.environ, SYMAERO_CACHE=str(cache), OPENBLAS_NUM_THREADS="1")
            args = [c.format(tmp=tmp) for c in cmd]
            miss = run(args, env)
            hits = [run(args, env) for _ in range(a.repeats)]
            print(f"{name:16s} {miss[0]:7.2f} s (load {miss[1]:4.1f})  "
                  + "  ".join(f"{w:5.2f} s (load {l:4.1f})" for w, l in hits), flush=True)
            if name == "linearise":
                sizes = entry_sizes(cache)
    if sizes:
        print(f"\nentry after trim + linearise ({sum(s for _, s in sizes) / 1e6:.1f} MB):")
        for n, s in sizes:
            print(f"  {n:28s} {s / 1e6:8.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
