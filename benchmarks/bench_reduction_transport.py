"""Cost of the wake reductions on real UVLM wakes, against dense balanced truncation (issue 6, §5).

Run::

    /work/venv/bin/python benchmarks/bench_reduction_transport.py [--model NAME] [--dense]
        [--methods column,column-resid,lowrank,dense] [--tols 1e-2,1e-6] [--repeat N]
        [--tracemalloc] [--steps N] [--json FILE]

``--model`` is ``generic_transport`` (default: lifting surfaces only, ``[wake]`` dx 1.2 m,
81 m: 59 wake columns, 4012 wake states) or ``swept_wing`` (the seed's §2.4.3 wing: 22
columns x 100 rows = 2200 wake states). Both are set up alike: the Euler state space of the
linear UVLM with inputs heave, pitch (and their first and second rates) and a uniform gust
``w/V = 1`` (and its rate), 8 in all; outputs CL and Cm; band ``0.01 <= k <= 2`` (60 reduced
frequencies, ``k = omega c/(2V)``).

Methods, each at the error levels ``--tols`` (the smallest model whose
:func:`~symaero.analysis.freqresp.max_relative_error` over the band meets it; that error is
the spectral norm of the 2 x 8 error matrix over the band's largest gain, which at k = 2 is
the apparent-mass gain of the ``*_ddot`` inputs, so single channels such as the gust can be
off by more):

- ``column``: per-wake-column balanced truncation (seed §2.4.2), and ``column-resid`` its
  statically exact (residualised-projection) variant (slow at 1e-6 on the transport: minutes);
- ``lowrank``: square-root balancing from LR-ADI Gramian factors;
- ``dense`` (opt-in, ``--dense``): dense square-root balanced truncation of the whole model
  (:func:`~symaero.analysis.reduction.balanced_truncation`: real Schur form, blocked
  Bartels-Stewart Gramians, eigen-factors, SVD). Measured on this 2-core machine: 3.5-5 min
  and 1.0 GB per call for the transport's 4012 states (machine shared, load about 3), 9 s
  (idle) to 35 s (shared) and 0.3 GB for the swept wing's 2200; each error level is a
  separate call.

Each time (the fastest of ``--repeat`` calls; dense once) is the whole library call:
balancing, the order search (one full-model frequency response, then one reduced-model
response per candidate order) and the final error. Memory:

- ``peak RSS``: increase of the process resident-set high-water mark during the call
  (``VmHWM - VmRSS`` after resetting the mark through ``/proc/self/clear_refs``; Linux).
  Counts every allocation (numpy, SuperLU, OpenBLAS/LAPACK workspace). The script re-executes
  itself with glibc's ``MALLOC_MMAP_THRESHOLD_``/``MALLOC_TRIM_THRESHOLD_`` fixed at 1 MiB so
  that freed arrays return to the OS and each call's mark counts its own arrays; blocks below
  1 MiB reused from the allocator's free lists are still not counted;
- ``traced`` (with ``--tracemalloc``): peak of Python/numpy allocations (``tracemalloc``);
  misses SuperLU's and BLAS's own C allocations (the low-rank method's LU factors) and slows
  Python-heavy code somewhat, so the times printed with it are not the clean ones.

Simulation speed-up: ``--steps`` (2000) steps of a 1-cos gust (gradient 12.5 c_ref, w/V =
0.01) by the trapezoidal rule (A-stable; sparse LU for the full model, dense step matrices for
the reduced ones), with the deviation of CL and Cm from the full model (relative to each
output's peak); ``vs expl`` is the speed-up against the full model's explicit march
``x+ = x + dt (A x + B u)`` (the discrete UVLM, 2.2.44, the cheapest full simulation; the
reduced models cannot use it: their fast poles make it unstable). And a 60-frequency sweep of
the full (sparse LU per frequency) against the reduced (dense Schur) model. Sweeps and
marches: fastest of 3.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys as _sys
import time
import tracemalloc

import numpy as np
import scipy.sparse as sp

from symaero.aero import motions as mo
from symaero.aero.linear_uvlm import LinearUVLM
from symaero.analysis.column_balanced import column_balanced_truncation
from symaero.analysis.freqresp import frequency_response, sparse_lu
from symaero.analysis.lowrank import lowrank_balanced_truncation
from symaero.analysis.reduction import balanced_truncation
from symaero.model import load_model

def _proc_kib(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise RuntimeError(f"{field} not in /proc/self/status")


def reset_peak_rss() -> bool:
    """Reset the resident-set high-water mark (``echo 5 > /proc/self/clear_refs``); False if refused."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def measure(fn, trace: bool):
    """``(result, seconds, peak RSS increase MiB, traced peak MiB or nan)`` of ``fn()``."""
    exact = reset_peak_rss()
    rss0 = _proc_kib("VmRSS") if exact else _proc_kib("VmHWM")
    if trace:
        tracemalloc.start()
    t0 = time.perf_counter()
    res = fn()
    sec = time.perf_counter() - t0
    traced = np.nan
    if trace:
        traced = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    return res, sec, (_proc_kib("VmHWM") - rss0) / 1024.0, traced


def build(name: str):
    """Euler state space (heave, pitch, uniform gust and rates -> CL, Cm), wake columns, band, lin."""
    m = load_model(name)
    ms = dataclasses.replace(m, bodies=())
    lin = LinearUVLM(ms)
    lat = lin.lattice
    gust = np.zeros((lat.n_panels, 3))
    gust[:, 2] = m.flight.speed  # uniform w/V = 1
    ins = lin.inputs(modes={"heave": mo.heave_mode(lat, m.reference.c),
                            "pitch": mo.pitch_mode(lat, np.asarray(m.reference.point))},
                     gusts={"gust": gust.ravel()})
    sys = lin.statespace(ins, lin.total_outputs(per_surface=False))
    omega = 2 * np.linspace(0.01, 2.0, 60) * lin.V / m.reference.c
    columns = [np.flatnonzero(lin.wake.column == c) for c in np.unique(lin.wake.column)]
    return sys, columns, omega, lin


def gust_input(sys, lin, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Time and inputs (n_steps, n_in) of a 1-cos gust ``w/V = 0.01``, gradient ``H = 12.5 c_ref``."""
    t = np.arange(n_steps) * lin.dt
    c = lin.model.reference.c
    T = 2 * 12.5 * c / lin.V
    on = (t >= 0.1 * T) & (t <= 1.1 * T)
    tt = t - 0.1 * T
    u = np.zeros((n_steps, len(sys.inputs)))
    u[:, sys.inputs.index("gust")] = np.where(on, 0.005 * (1 - np.cos(2 * np.pi * tt / T)), 0.0)
    u[:, sys.inputs.index("gust_dot")] = np.where(on, 0.005 * 2 * np.pi / T * np.sin(2 * np.pi * tt / T), 0.0)
    return t, u


def euler_march(A, B, C, D, u: np.ndarray, dt: float) -> tuple[np.ndarray, float]:
    """Explicit march ``x+ = x + dt (A x + B u)`` (the discrete UVLM for the full Euler model); ``(y, s)``.

    Stable for the full model (its poles are ``(z - 1)/dt`` of the discrete wake), not for
    reduced ones, whose fast poles leave the disc ``|1 + dt lambda| < 1``.
    """
    n = A.shape[0]
    Bu = np.asarray(B @ u.T).T  # (nt, n)
    x = np.zeros(n)
    ys = np.empty((u.shape[0], C.shape[0]))
    t0 = time.perf_counter()
    for i in range(u.shape[0]):
        ys[i] = C @ x
        x = x + dt * (A @ x + Bu[i])
    sec = time.perf_counter() - t0
    return ys + u @ np.asarray(D).T, sec


def trapezoid_march(A, B, C, D, u: np.ndarray, dt: float) -> tuple[np.ndarray, float]:
    """Trapezoidal rule (Tustin, A-stable) ``(I - a A) x+ = (I + a A) x + a B (u + u+)``, ``a = dt/2``.

    Sparse ``A``: one SuperLU factorisation and two triangular solves per step; dense ``A``:
    the step matrices ``(I - aA)^-1 (I + aA)`` and ``(I - aA)^-1 a B`` are formed once. The same
    discretisation of full and reduced models, so their deviation is the reduction error alone.
    Returns ``(y, seconds)`` including the factorisation.
    """
    n = A.shape[0]
    a = 0.5 * dt
    nt = u.shape[0]
    t0 = time.perf_counter()
    Bs = np.asarray(B @ (u[:-1] + u[1:]).T).T * a  # (nt-1, n)
    x = np.zeros(n)
    X = np.empty((nt, n))
    if sp.issparse(A):
        eye = sp.identity(n, format="csc")
        lu = sparse_lu(eye - a * A)
        Ap = sp.csr_matrix(eye + a * A)
        for i in range(nt - 1):
            X[i] = x
            x = lu.solve(Ap @ x + Bs[i])
    else:
        M = np.eye(n) - a * A
        Phi = np.linalg.solve(M, np.eye(n) + a * A)
        G = np.linalg.solve(M, Bs.T).T
        for i in range(nt - 1):
            X[i] = x
            x = Phi @ x + G[i]
    X[nt - 1] = x
    y = X @ np.asarray(C).T + u @ np.asarray(D).T
    return y, time.perf_counter() - t0


def fastest(fn, n: int = 3):
    """``(result, seconds)`` of the fastest of ``n`` calls of ``fn() -> (result, seconds or None)``."""
    best, res = np.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        res, sec = fn()
        best = min(best, time.perf_counter() - t0 if sec is None else sec)
    return res, best


def main() -> None:
    if "MALLOC_MMAP_THRESHOLD_" not in os.environ:
        # glibc: a fixed mmap threshold (no dynamic raise to 32 MB), so freed large arrays go back
        # to the OS and the next call's high-water mark counts its own arrays (read at start-up)
        os.execve(_sys.executable, [_sys.executable, *_sys.argv],
                  {**os.environ, "MALLOC_MMAP_THRESHOLD_": "1048576", "MALLOC_TRIM_THRESHOLD_": "1048576"})
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="generic_transport")
    ap.add_argument("--dense", action="store_true", help="add the dense balanced truncation (minutes, GB)")
    ap.add_argument("--tracemalloc", action="store_true", help="also trace numpy allocations (slower)")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--methods", default="column,lowrank,dense",
                    help="comma list of column, column-resid, lowrank, dense (dense only with --dense)")
    ap.add_argument("--tols", default="1e-2,1e-6", help="error levels (comma list)")
    ap.add_argument("--repeat", type=int, default=1, help="repeat the cheap methods, keep the fastest (not dense)")
    ap.add_argument("--json", help="write the numbers to this file")
    args = ap.parse_args()
    t = time.perf_counter()
    sys, columns, omega, lin = build(args.model)
    A = sp.csr_matrix(sys.A)
    out = {"model": args.model, "wake_states": sys.nstates, "wake_columns": len(columns), "inputs": list(sys.inputs),
           "outputs": list(sys.outputs), "nnz_A": int(A.nnz), "dt": lin.dt, "assembly_s": time.perf_counter() - t,
           "rss_after_assembly_mib": _proc_kib("VmRSS") / 1024.0, "runs": []}
    print(f"{args.model}: {sys.nstates} wake states ({len(columns)} columns, nnz(A) = {A.nnz}), "
          f"{len(sys.inputs)} inputs, {len(sys.outputs)} outputs, assembled in {out['assembly_s']:.2f} s")
    _, t_sweep_full = fastest(lambda: (frequency_response(sys, omega), None))
    out["sweep_full_s"] = t_sweep_full
    tsim, u = gust_input(sys, lin, args.steps)
    Bf, Cf, Df = np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D)
    y_full, t_march_full = fastest(lambda: trapezoid_march(A, Bf, Cf, Df, u, lin.dt))
    y_euler, t_euler_full = fastest(lambda: euler_march(A, Bf, Cf, Df, u, lin.dt))
    out.update(march_full_s=t_march_full, euler_march_full_s=t_euler_full,
               euler_vs_trapezoid=float((np.abs(y_euler - y_full).max(axis=0) / np.abs(y_full).max(axis=0)).max()))
    print(f"full model: {len(omega)}-frequency sweep {t_sweep_full:.2f} s; {args.steps}-step trapezoidal march "
          f"{t_march_full:.3f} s, explicit (discrete UVLM) march {t_euler_full:.3f} s "
          f"(differ by {out['euler_vs_trapezoid']:.1e} of the peak)")
    methods = [("column", lambda tol: column_balanced_truncation(sys, columns, freq_tol=tol, omega=omega)),
               ("column-resid", lambda tol: column_balanced_truncation(sys, columns, freq_tol=tol, omega=omega,
                                                                       residualise=True)),
               ("lowrank", lambda tol: lowrank_balanced_truncation(sys, freq_tol=tol, omega=omega))]
    if args.dense:
        methods.append(("dense", lambda tol: balanced_truncation(sys, freq_tol=tol, omega=omega)))
    wanted = set(args.methods.split(","))
    tols = [float(x) for x in args.tols.split(",")]
    methods = [m for m in methods if m[0] in wanted]
    print(f"{'method':13s} {'tol':>6} {'states':>6} {'fewer':>7} {'max rel err':>11} {'time s':>7} "
          f"{'peak RSS MiB':>12} {'traced MiB':>10} {'sweep x':>8} {'march x':>8} {'vs expl':>8} {'sim dev':>8}")
    scale = np.abs(y_full).max(axis=0)
    for name, fn in methods:
        for tol in tols:
            res, sec, rss, traced = measure(lambda: fn(tol), args.tracemalloc)
            for _ in range(args.repeat - 1 if name != "dense" else 0):  # shared machine: keep the fastest
                _, s2, r2, t2 = measure(lambda: fn(tol), args.tracemalloc)
                sec, rss, traced = min(sec, s2), max(rss, r2), max(traced, t2)
            r = res.system
            Ar, Br, Cr, Dr = (np.asarray(M) for M in (r.A, r.B, r.C, r.D))
            _, t_sweep = fastest(lambda: (frequency_response((Ar, Br, Cr, Dr), omega), None))
            y_r, t_march = fastest(lambda: trapezoid_march(Ar, Br, Cr, Dr, u, lin.dt))
            dev = float((np.abs(y_r - y_full).max(axis=0) / scale).max())
            row = {"method": name, "freq_tol": tol, "order": res.reduced_order,
                   "fewer_percent": 100 * (1 - res.reduced_order / res.full_order),
                   "max_rel_error": res.max_rel_error, "seconds": sec, "reduction_seconds": res.seconds,
                   "peak_rss_mib": rss, "traced_peak_mib": traced, "sweep_s": t_sweep,
                   "sweep_speedup": t_sweep_full / t_sweep, "march_s": t_march,
                   "march_speedup": t_march_full / t_march, "march_speedup_vs_euler": t_euler_full / t_march,
                   "sim_max_rel_deviation": dev}
            out["runs"].append(row)
            print(f"{name:13s} {tol:6.0e} {res.reduced_order:6d} {row['fewer_percent']:6.1f}% "
                  f"{res.max_rel_error:11.2e} {sec:7.2f} {rss:12.0f} {traced:10.0f} {row['sweep_speedup']:7.0f}x "
                  f"{row['march_speedup']:7.1f}x {row['march_speedup_vs_euler']:7.1f}x {dev:8.1e}", flush=True)
    d = {(r["method"], r["freq_tol"]): r for r in out["runs"]}
    if any(m == "dense" for m, _ in d):
        print("dense / other (same tolerance): time and peak RSS")
        for tol in tols:
            for other in ("column", "column-resid", "lowrank"):
                if (other, tol) not in d or ("dense", tol) not in d:
                    continue
                a, b = d[("dense", tol)], d[(other, tol)]
                print(f"  tol {tol:.0e} dense / {other:13s}: time {a['seconds'] / b['seconds']:6.1f}x, "
                      f"RSS {a['peak_rss_mib'] / max(b['peak_rss_mib'], 1e-9):6.1f}x")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
