"""Files of a sweep folder: ``cases.nc``, ``envelope_1d.csv``, ``envelope_2d/``, ``accelerations.csv``
and the figures of seed 5.7.1/5.7.3 (incremental CL, Cm, Cl, Cn histories, Figs. 5.8-5.9; 1-D
envelopes along each component). Every file is written atomically (:mod:`symaero.outputs`)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..outputs import savefig_atomic, write_text_atomic
from .envelopes import PAIRS, acceleration_envelope, envelope_1d, hull_2d, station_table
from .sweep import write_netcdf


def _csv(rows: list[dict], columns: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(columns)
    for r in rows:
        w.writerow([(" ".join(f"{x:.4g}" for x in r[c]) if isinstance(r[c], list) else
                     (f"{r[c]:.6g}" if isinstance(r[c], float) else r[c])) for c in columns])
    return buf.getvalue()


ENVELOPE_COLUMNS = ["component", "quantity", "extreme", "station", "position", "value", "normalised", "case",
                    "autopilot", "time"]
ACCEL_COLUMNS = ["accelerometer", "component", "axis", "extreme", "position", "value", "normalised", "case",
                 "autopilot", "time"]


def write_report(ds, stations: list[dict], folder: str | Path, figures: bool = True) -> dict:
    """Write every file of the sweep folder; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    folder = Path(folder)
    paths = {}
    write_netcdf(ds, folder / "cases.nc")
    paths["cases"] = str(folder / "cases.nc")
    env = envelope_1d(ds, stations)
    write_text_atomic(folder / "envelope_1d.csv", _csv(env, ENVELOPE_COLUMNS))
    acc = acceleration_envelope(ds, stations)
    write_text_atomic(folder / "accelerations.csv", _csv(acc, ACCEL_COLUMNS))
    paths["envelope_2d"] = write_2d(ds, stations, folder / "envelope_2d", figures)
    if figures:
        paths["figures"] = plot_coefficients(ds, folder) + plot_envelopes_1d(env, folder)
    return paths


def write_2d(ds, stations: list[dict], folder: Path, figures: bool) -> list[str]:
    """Per station and pair (torque-shear, torque-bending): the hull vertices (one CSV for all) and a PNG."""
    import matplotlib.pyplot as plt

    table = station_table(stations)
    names = [s for s in table if all(f"{s}_{q}" in ds for q in ("Fz", "My", "Mx"))]
    rows = []
    out = []
    fig, ax = plt.subplots(figsize=(4.5, 4.0))
    aps = sorted(set(int(v) for v in ds["autopilot"].values))
    for s in names:
        for pair in PAIRS:
            ax.clear()
            for ap in aps:
                h = hull_2d(ds, s, pair, ap)
                P, v = h["points"], h["vertices"]
                for k, vi in enumerate(v):
                    rows.append([s, f"{pair[0]}-{pair[1]}", int(ap), k, f"{P[vi, 0]:.6g}", f"{P[vi, 1]:.6g}", h["case"][k], f"{h['time'][k]:.3f}"])
                if figures:
                    cyc = np.append(v, v[:1])
                    ax.plot(P[cyc, 0] / 1e3, P[cyc, 1] / 1e3, "-o", ms=2.5, lw=1.0,
                            label="closed loop" if ap else "open loop")
                    if len(v) <= 24:
                        for k, vi in enumerate(v):
                            ax.annotate(h["case"][k], (P[vi, 0] / 1e3, P[vi, 1] / 1e3), fontsize=4.5)
            if figures:
                ax.set_xlabel(f"{pair[0]} [kN m]")
                ax.set_ylabel(f"{pair[1]} [{'kN' if pair[1].startswith('F') else 'kN m'}]")
                ax.set_title(s, fontsize=8)
                ax.grid(True, alpha=0.3)
                ax.legend(fontsize=6)
                p = folder / f"{s}_{pair[0]}_{pair[1]}.png"
                savefig_atomic(fig, p, dpi=72)
                out.append(str(p))
    plt.close(fig)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["station", "pair", "autopilot", "vertex", "x", "y", "case", "time"])
    w.writerows(rows)
    write_text_atomic(folder / "hull_vertices.csv", buf.getvalue())
    return [str(folder / "hull_vertices.csv")] + out


def plot_coefficients(ds, folder: Path) -> list[str]:
    """Incremental CL, Cm, Cl, Cn over time (Figs. 5.8-5.9): one figure per autopilot setting with
    every case of ``gamma_V = 0``, ``Dz_V = 0`` (the azimuth study), or all cases if there are none."""
    import matplotlib.pyplot as plt

    out = []
    t = ds["time"].values
    for ap in sorted(set(int(v) for v in ds["autopilot"].values)):
        sel = np.flatnonzero((ds["autopilot"].values == ap) & (ds["gamma_v"].values == 0) & (ds["dz_v"].values == 0))
        if not sel.size:
            sel = np.flatnonzero(ds["autopilot"].values == ap)
        fig, axs = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
        for ax, n in zip(axs, ("CL", "Cm", "Cl", "Cn")):
            for i in sel[:12]:
                ax.plot(t, ds[n].values[i], lw=0.9, label=str(ds["key"].values[i]))
            ax.set_ylabel(f"d{n}")
            ax.grid(True, alpha=0.3)
        out.append(_save_stacked(fig, axs, "t [s]", f"incremental aerodynamic coefficients ({'closed' if ap else 'open'} loop)",
                                 folder / f"coefficients_{'closed' if ap else 'open'}_loop.png", ncol=4))
    return out


def _save_stacked(fig, axes, xlabel: str, title: str, path: Path, ncol: int) -> str:
    """Finish a column of shared-x panels (legend on the first, ``xlabel`` on the last, title) and
    write it atomically; returns the path."""
    import matplotlib.pyplot as plt

    axes[0].legend(fontsize=6, ncol=ncol)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title, fontsize=9)
    savefig_atomic(fig, path, dpi=90)
    plt.close(fig)
    return str(path)


def plot_envelopes_1d(rows: list[dict], folder: Path) -> list[str]:
    """Max/min envelopes along each component (normalised, %), open and closed loop."""
    import matplotlib.pyplot as plt

    out = []
    comps = sorted({r["component"] for r in rows})
    for comp in comps:
        qs = [q for q in ("Fz", "Mx", "My", "Fy", "Mz") if any(r["component"] == comp and r["quantity"] == q for r in rows)]
        fig, axs = plt.subplots(len(qs), 1, figsize=(7, 2.0 * len(qs)), sharex=True, squeeze=False)
        for ax, q in zip(axs[:, 0], qs):
            for ap in (False, True):
                for ext in ("max", "min"):
                    rr = [r for r in rows if r["component"] == comp and r["quantity"] == q and r["autopilot"] == ap
                          and r["extreme"] == ext]
                    if not rr:
                        continue
                    k = int(np.argmax(np.ptp([r["position"] for r in rr], axis=0))) if len(rr) > 1 else 0
                    xs = np.array([r["position"][k] for r in rr])
                    o = np.argsort(xs)
                    ax.plot(xs[o], np.array([r["normalised"] for r in rr])[o], "--" if ap else "-", lw=1.0,
                            label=f"{ext} {'closed' if ap else 'open'} loop")
            ax.set_ylabel(f"{q} [%]")
            ax.grid(True, alpha=0.3)
        out.append(_save_stacked(fig, axs[:, 0], "station coordinate [m]",
                                 f"1-D envelopes: {comp} (normalised by the open-loop maximum)",
                                 folder / f"envelope_1d_{comp}.png", ncol=2))
    return out


__all__ = ["write_report", "write_2d", "plot_coefficients", "plot_envelopes_1d"]
