"""Wall time of the integral-model commands on the generic transport: cache miss and cache hit.

Each command runs as a separate process (what a user waits for, imports included): ``symaero
trim``, ``symaero linearise`` and a 5 s ``symaero simulate --input wake-vortex``, and the setup of
the envelope sweep (``SweepModel``: build or load, trim, partitioned form, field graph; what each
worker of ``symaero envelope`` pays once). Every command gets its own fresh ``SYMAERO_CACHE``: the
first run is a miss (build and save), the repeats are hits. The machine is shared, so the 1-minute
load average (``os.getloadavg``) is printed next to every figure. At the end: the files of one
entry and their sizes (after a trim and a linearise, the entry holds everything they add).

    python benchmarks/bench_cache.py [--repeats N] [--only trim,linearise,...]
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
