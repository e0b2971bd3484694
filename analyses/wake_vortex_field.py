"""The wake vortex pair of a super-heavy generator over the transverse coordinate (the seed's Fig. 5.5).

Usage: ``python analyses/wake_vortex_field.py [OUTDIR] [--model generic_transport] [--ages 4 24 44 64 84 120]``.

The generator is the seed's A380-class aircraft on approach (DESIGN.md: 386 t, b = 79 m, 75 m/s at sea
level, quarter-chord sweep 34 deg); ``Gamma0`` by (5.1.3), spacing ``pi/4 b``, Kloidt's aged core
(5.1.2). In the plane normal to both vortices (symmetric crossing, ``Psi_V = 90 deg``) the vertical
velocity ``w(xi)`` is sampled over ``xi = x/c_ref`` (``c_ref`` of the follower model, default the
A340-class ``generic_transport``). Flown through at speed ``V``, ``xi`` is a non-dimensional time and
``k xi = omega t`` with the seed's reduced frequency ``k = omega c_ref/V`` (symaero's semichord
``k = omega c_ref/(2V)`` of DESIGN.md is half of it; both axes are drawn). The spectrum is the energy
spectral density ``E(k) = |W(k)|^2/pi`` with ``W(k) = int w(xi) exp(-i k xi) d xi`` (FFT), so
``int_0^inf E dk = int w^2 d xi`` (Parseval, checked and printed). It does not depend on ``V``, and not
on the record length as long as the record holds the whole pair (``w ~ 1/x^2`` far away).

Writes ``fig_5_5_wake_vortex.png`` (profiles and spectra), ``wake_vortex_field.json`` (per age: peak
radius, single-vortex peak ``V_theta``, pair peak ``|w|``, the reduced frequency of peak energy, the
bandwidth where ``E`` is 20 dB below its peak, and the deviation from the closed-form spectrum
``|W| = (Gamma/c_ref) |sin(k s/(2 c_ref))| erfc(k r_c/(2 c_ref))``) and prints the same table.
Expected from the closed form: peak energy at ``k = pi c_ref/s = 0.368`` for every age (the spacing
sets it), the band narrowing as ``1/r_c`` with age (``erfc = 0.1`` at ``k r_c/(2 c_ref) = 1.163``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from symaero.flight.atmosphere import G0, density  # noqa: E402
from symaero.flight.disturbance_fields import LAMB_OSEEN_PEAK_RATIO, VortexPair  # noqa: E402
from symaero.model import load_model  # noqa: E402

GENERATOR = dict(weight=386e3 * G0, span=79.0, speed=75.0, sweep=np.deg2rad(34.0))


def profile(pair: VortexPair, xi: np.ndarray, c_ref: float) -> np.ndarray:
    """Vertical velocity, positive **up** (m/s), along the follower's path (north) through the pair."""
    pts = np.column_stack([xi * c_ref, np.zeros_like(xi), np.zeros_like(xi)])
    return -pair.velocity(pts, 0.0)[:, 2]


def energy_spectrum(w: np.ndarray, dxi: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """One-sided ``E(k) = |W(k)|^2/pi`` on the FFT grid, and both sides of Parseval's identity."""
    W = np.fft.rfft(w) * dxi
    k = 2 * np.pi * np.fft.rfftfreq(w.size, dxi)
    E = np.abs(W) ** 2 / np.pi
    dk = k[1] - k[0]
    weights = np.full(k.size, 1.0)  # DC once, the other bins twice (one-sided); E already has 1/pi
    weights[0] = 0.5
    if w.size % 2 == 0:
        weights[-1] = 0.5
    return k, E, float(np.sum(E * weights) * dk), float(np.sum(w ** 2) * dxi)


def closed_form_spectrum(pair: VortexPair, k: np.ndarray, c_ref: float) -> np.ndarray:
    """``E(k)`` of the Lamb-Oseen pair crossed through both axes: ``|W| = (Gamma/c) |sin(k s/(2c))| erfc(k r_c/(2c))``
    (``r_c`` the diffusion radius of (5.1.1); ``-i Gamma/2 sign(k) erfc(k r_c/2)`` is one vortex's transform)."""
    from scipy.special import erfc

    rc = pair.peak_radius() / LAMB_OSEEN_PEAK_RATIO
    W = pair.circulation / c_ref * np.abs(np.sin(k * pair.spacing / (2 * c_ref))) * erfc(k * rc / (2 * c_ref))
    return W ** 2 / np.pi


def band(k: np.ndarray, E: np.ndarray, drop_db: float = 20.0) -> tuple[float, float]:
    """Reduced frequency of peak energy (k > 0) and the highest k at which ``E`` is still within ``drop_db``."""
    i = 1 + int(np.argmax(E[1:]))
    above = np.nonzero(E >= E[i] * 10 ** (-drop_db / 10))[0]
    return float(k[i]), float(k[above.max()])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("outdir", nargs="?", default=str(Path(__file__).parent / "output" / "wake_vortex"))
    ap.add_argument("--model", default="generic_transport", help="follower model (for c_ref)")
    ap.add_argument("--ages", type=float, nargs="+", default=[4.0, 24.0, 44.0, 64.0, 84.0, 120.0])
    ap.add_argument("--half-length", type=float, default=300.0, help="record half-length in c_ref")
    args = ap.parse_args(argv)
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)
    c_ref = load_model(args.model).reference.c
    rho = float(density(0.0))

    # reference point at the origin, axis east (symmetric crossing of a follower flying north)
    pairs = {a: VortexPair.from_generator(density=rho, age=a, d_V=0.0, Psi_V=np.pi / 2, grow=False, **GENERATOR)
             for a in args.ages}
    r_min = min(p.peak_radius() for p in pairs.values())
    dxi = r_min / c_ref / 16.0  # 16 samples per peak radius of the youngest core
    n = int(2 * args.half_length / dxi) // 2 * 2
    xi = (np.arange(n) - n // 2) * dxi

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.0, 9.0))
    rows = []
    print(f"generator: Gamma0 = {next(iter(pairs.values())).circulation:.1f} m^2/s, "
          f"spacing = {next(iter(pairs.values())).spacing:.2f} m; follower c_ref = {c_ref} m; "
          f"record +-{args.half_length:g} c_ref, {n} samples")
    print(f"{'age [s]':>8} {'r_p [m]':>8} {'V_max [m/s]':>12} {'pair |w|max':>12} {'k_peak':>8} "
          f"{'k(-20dB)':>9} {'closed form':>12} {'Parseval':>10}")
    for age, pair in pairs.items():
        w = profile(pair, xi, c_ref)
        k, E, lhs, rhs = energy_spectrum(w, dxi)
        kp, k20 = band(k, E)
        Ec = closed_form_spectrum(pair, k, c_ref)
        sel = (k > 0) & (k <= 20.0)
        # amplitude error relative to the peak amplitude (the record's finite length: Gamma s/(pi L c) at k -> 0)
        err = float(np.max(np.abs(np.sqrt(E[sel]) - np.sqrt(Ec[sel]))) / np.sqrt(Ec[sel].max()))
        row = dict(age=age, peak_radius=float(pair.peak_radius()), peak_velocity=float(pair.peak_velocity()),
                   pair_peak_w=float(np.abs(w).max()), k_peak=kp, k_minus_20dB=k20,
                   closed_form_amplitude_error=err, parseval_relative_error=abs(lhs - rhs) / rhs)
        rows.append(row)
        print(f"{age:8.0f} {row['peak_radius']:8.3f} {row['peak_velocity']:12.2f} {row['pair_peak_w']:12.2f} "
              f"{kp:8.3f} {k20:9.2f} {err:12.1e} {row['parseval_relative_error']:10.1e}")
        view = np.abs(xi) <= 8.0
        ax1.plot(xi[view], w[view], label=f"t = {age:g} s")
        line, = ax2.loglog(k[sel], E[sel], label=f"t = {age:g} s")
        ax2.loglog(k[sel], Ec[sel], ":", color=line.get_color(), lw=0.8)
    ax1.set_xlabel("x / c_ref")
    ax1.set_ylabel("vertical velocity (up) [m/s]")
    ax1.set_title("Lamb-Oseen pair after Kloidt (5.1.2), A380-class generator, symmetric crossing")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    ax2.set_xlabel("k = omega c_ref / V (seed)")
    ax2.set_ylabel("E(k) = |W(k)|^2 / pi  [(m/s)^2]   (dotted: closed form)")
    ax2.set_ylim(bottom=1e-6 * max(r["pair_peak_w"] for r in rows) ** 2)
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    sec = ax2.secondary_xaxis("top", functions=(lambda x: x / 2, lambda x: 2 * x))
    sec.set_xlabel("k = omega c_ref / (2V) (symaero)")
    fig.tight_layout()
    fig.savefig(out / "fig_5_5_wake_vortex.png", dpi=130)
    plt.close(fig)
    first = next(iter(pairs.values()))
    summary = dict(generator=dict(GENERATOR, density=rho), circulation=float(first.circulation),
                   spacing=float(first.spacing), c_ref=c_ref, ages=rows)
    (out / "wake_vortex_field.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {out / 'fig_5_5_wake_vortex.png'} and {out / 'wake_vortex_field.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
