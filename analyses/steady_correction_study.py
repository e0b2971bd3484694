"""Steady correction of a coarse UVLM by external data and its effect on the unsteady loops (seed §2.3).

The seed (§2.3.2, Figs. 2.30-2.31) corrects the UVLM of the AMP wing with steady TAU strip lift
and moment and shows that the heave hysteresis loops (k = 0.6) of the corrected UVLM are
"shifted to match the steady intercept value", that "the size of the minor axis is scaled to
match the steady gradient" and that "the loop is rotated due to the impact on the unsteady
load term. The latter effect is very small." This study repeats the exercise with symaero's
linear UVLM (Euler state space, 2.2.45-2.2.50) on ``models/swept_wing.toml`` (the AMP-type
planform of the reduction study, M = 0.2):

- coarse model (default): 8 chordwise x 4 spanwise panels per half (64 panels, 800 wake
  states: the model's wake, 100 rows of dx = c_ref/16 behind each TE panel);
- external data, two sets, both on the coarse model's 22 strips:

  ``fine``  the same planform with 16 chordwise x 24 spanwise panels per half (768 panels,
            4800 wake states); its panel loads are summed into the coarse strips
            (:func:`~symaero.analysis.steady_correction.strip_target_outputs`, exact as the
            fine strips nest in the coarse ones). It also gives the unsteady reference.
  ``cfd``   "viscous/CFD-like" data made from ``fine``: every strip lift gradient reduced by
            10 % and the centre of pressure moved aft by 2 % of the strip chord
            (``cl = 0.9 cl_fine``, ``cm = 0.9 cm_fine - 0.02 cl``), plus an intercept at
            ``alpha = 0`` (camber: ``cl0 = cl(alpha = 2 deg)``, ``cm0 = -0.05 - 0.02 cl0``,
            our choice). It has no unsteady reference: it shows the shift of the loop.

- target effects ``D^c`` (2.3.1), evaluated at each model's collocation points: ``alpha``
  (``d = -V``, per rad), ``pitch_rate`` (``d = -(x - x_ref) 2V/c_ref``, per unit
  ``q c/(2V)``) and ``twist`` (``d = -V (y/s)^2``), the steady downwash shapes of the heave,
  pitch and bending inputs below; targets are the strip ``cl``, ``cm`` of all three
  (``--cases`` selects a subset, the seed's case is ``alpha`` alone);
- corrections: ``aic``, the seed's route: the square AIC ``Q_n`` of normal panel forces
  (:func:`~symaero.analysis.steady_correction.square_aic`, exact for this planar wing),
  ``DQ`` with ``W = |Q_n|^(1/2)``, ``F_c = Q_n^-1 (Q_n + DQ)``; ``downwash``, the exact
  downwash-space variant (:func:`~symaero.analysis.steady_correction.downwash_space_correction`,
  Frobenius norm). The corrected model is the original with ``d -> F_c d`` (2.3.1:
  ``B~ = Bbar1 F_c``, ``D~1 = Dbar1 F_c``, ``D~2 = Dbar2 F_c``); its frequency response is
  ``H_c(s) = G(s) F_c (D1 + s D2) Phi``;
- inputs: heave (``u_z = c_ref/2`` per unit), pitch about ``[reference].point`` (per rad),
  bending (``u_z = (c_ref/2)(y/s)^2``, ``phi_x = du_z/dy``). Heave and bending loops are shown
  per unit dynamic incidence (``H / (-i k)``: the steady limit is the ``alpha`` / ``twist``
  gain), pitch per rad; ``k = omega c_ref/(2V)`` in ``[1e-4, 2]`` (``1e-4`` stands for the
  steady limit);
- outputs: ``CL``, ``Cm`` and strip ``cl``, ``cm`` at the starboard strips nearest
  ``eta = 0.13, 0.54, 0.78`` (the seed's stations).

Measured (JSON): steady residual of the targets, the loop change
``H_c ~ s H_u + o`` (:func:`~symaero.analysis.steady_correction.loop_transform`: ``|s|``,
``arg s``, ``|o|``, fit residual) and ``H_c/H_u`` at ``k = 0, 0.6, 2``, the distance of the
uncorrected and corrected loops to the fine model's (max over k of ``|H - H_fine|`` over
``max |H_fine|``), and the heave hysteresis loop at k = 0.6 (``alpha_max = 3 deg``) as in
Fig. 2.31: mean (intercept), in-phase and quadrature amplitudes.

Writes into OUTDIR: ``steady_correction.json``, ``nyquist_<dataset>_<input>.png`` (loops of
CL, Cm and the station cl, cm), ``hysteresis_<dataset>.png`` (Fig. 2.31 analogue: cl, cm
versus h/h0 at the three stations for UVLM, UVLM corrected, VLM (quasi-steady), VLM
corrected and, for ``fine``, the fine UVLM and VLM).

``--coarse 2 11 --fine 16 22`` is the chordwise-coarse variant: there the coarse model's error
is mostly in the unsteady (added-mass) terms, which a steady correction cannot reach.

Run: /work/venv/bin/python analyses/steady_correction_study.py [OUTDIR] [--coarse NC NS]
     [--fine NC NS] [--cases alpha,pitch_rate,twist] [--nk N]
(OUTDIR defaults to analyses/output/steady_correction)
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from symaero.aero.linear_uvlm import LinearUVLM, OutputSet
from symaero.aero.motions import heave_mode, pitch_mode
from symaero.analysis.steady_correction import (aic_correction, downwash_correction, downwash_space_correction,
                                                initial_downwash, loop_transform, square_aic, strip_target_outputs)
from symaero.model import load_model

ROOT = Path(__file__).resolve().parents[1]
STATIONS = (0.13, 0.54, 0.78)
INPUTS = ("heave", "pitch", "bending")
CASES = ("alpha", "pitch_rate", "twist")
K_REPORT = (0.0, 0.6, 2.0)


def variant(path: Path, n_chord: int, n_span: int, tmp: Path):
    """``path`` with every surface's ``n_chord`` and the first section's ``n_span`` replaced."""
    import re

    text = path.read_text()
    text = re.sub(r"n_chord = \d+", f"n_chord = {n_chord}", text)
    text = re.sub(r"n_span = \d+", f"n_span = {n_span}", text)
    f = tmp / f"{path.stem}_c{n_chord}_s{n_span}.toml"
    f.write_text(text)
    return load_model(str(f))


def semispan(lin: LinearUVLM) -> float:
    return float(np.max(np.abs(lin.lattice.corners[:, :, 1])))


def bending_mode(lin: LinearUVLM) -> np.ndarray:
    """``u_z = (c_ref/2)(y/s)^2``, ``phi_x = du_z/dy`` at the panel centres (6NP,)."""
    lat, c, s = lin.lattice, lin.model.reference.c, semispan(lin)
    y = lat.centre[:, 1]
    u = np.zeros((lat.n_panels, 6))
    u[:, 2] = 0.5 * c * (y / s) ** 2
    u[:, 3] = 0.5 * c * 2.0 * y / s**2
    return u.reshape(-1)


def modes(lin: LinearUVLM) -> np.ndarray:
    lat, ref = lin.lattice, lin.model.reference
    return np.stack([heave_mode(lat, ref.c), pitch_mode(lat, np.asarray(ref.point)), bending_mode(lin)], axis=1)


def case_downwash(lin: LinearUVLM, cases=CASES) -> np.ndarray:
    """Target effects ``D^c`` (NP x n_c) at the collocation points (see the module docstring)."""
    lat, ref, V = lin.lattice, lin.model.reference, lin.V
    x, y = lat.collocation[:, 0], lat.collocation[:, 1]
    shapes = {"alpha": -V * np.ones(lat.n_panels),
              "pitch_rate": -(x - ref.point[0]) * 2.0 * V / ref.c,
              "twist": -V * (y / semispan(lin)) ** 2}
    return np.column_stack([shapes[c] for c in cases])


def strip_rows(lin: LinearUVLM) -> OutputSet:
    so = lin.total_outputs(per_surface=False, strips=True)
    sel = [i for i, n in enumerate(so.names) if n.startswith(("cl_", "cm_"))]
    return OutputSet(so.Y[sel], [so.names[i] for i in sel])


def with_totals(lin: LinearUVLM, strips: OutputSet) -> OutputSet:
    """``CL``, ``Cm`` of ``lin`` followed by the strip rows."""
    tot = lin.total_outputs(per_surface=False, strips=False)
    return OutputSet(sp.vstack([tot.Y, strips.Y]).tocsr(), list(tot.names) + list(strips.names))


def stations(lin: LinearUVLM) -> dict[float, int]:
    """Strip number (of ``lattice.strips``) of the starboard strip nearest each eta."""
    lat = lin.lattice
    eta = np.array([np.mean(lat.span_eta[st.panels]) for st in lat.strips])
    y = np.array([np.mean(lat.centre[st.panels, 1]) for st in lat.strips])
    cand = np.flatnonzero(y > 0)
    return {e: int(cand[np.argmin(np.abs(eta[cand] - e))]) for e in STATIONS}


@dataclass
class Setup:
    coarse: LinearUVLM
    fine: LinearUVLM
    targets_c: OutputSet      # coarse strip cl, cm (the S^c rows)
    targets_f: OutputSet      # fine panel loads summed into the coarse strips
    out_c: OutputSet          # CL, Cm + coarse strips
    out_f: OutputSet          # CL, Cm (fine) + fine loads on the coarse strips
    Dc: np.ndarray
    Df: np.ndarray
    omega_of_k: float


def build(model_path: Path, coarse=(8, 4), fine=(16, 24), cases=CASES) -> Setup:
    with tempfile.TemporaryDirectory() as tmp:
        lc = LinearUVLM(variant(model_path, *coarse, Path(tmp)))
        lf = LinearUVLM(variant(model_path, *fine, Path(tmp)))
    tc = strip_rows(lc)
    tf = strip_target_outputs(lf.lattice, lc.lattice)
    if tc.names != tf.names:
        raise RuntimeError("fine target rows do not match the coarse strips")
    return Setup(lc, lf, tc, tf, with_totals(lc, tc), with_totals(lf, tf), case_downwash(lc, cases),
                 case_downwash(lf, cases), 2.0 * lc.V / lc.model.reference.c)


def steady(lin: LinearUVLM, d: np.ndarray, outputs: OutputSet) -> np.ndarray:
    """Steady loads ``Y Q d`` (the Euler model at ``z = 1``, 2.2.51-2.2.52)."""
    return lin.frequency_response(np.array([0.0]), d, outputs)[0].real


def external_data(setup: Setup, dataset: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Targets ``P^c`` (n_t x n_c) and intercepts ``p0`` (n_t,) or None."""
    Pf = steady(setup.fine, setup.Df, setup.targets_f)
    if dataset == "fine":
        return Pf, None
    cl, cm = Pf[0::2], Pf[1::2]
    P = np.empty_like(Pf)
    P[0::2] = 0.9 * cl
    P[1::2] = 0.9 * cm - 0.02 * P[0::2]
    # intercept: zero-lift angle -2 deg of the corrected gradient (alpha case = column 0, per rad
    # with d = -V: cl per rad), cm0 = -0.05 plus the aft centre of pressure
    a0 = np.deg2rad(2.0) * (P[0::2, 0])
    p0 = np.empty(P.shape[0])
    p0[0::2] = a0
    p0[1::2] = -0.05 - 0.02 * a0
    return P, p0


def correct(setup: Setup, P: np.ndarray, method: str) -> tuple[np.ndarray, dict]:
    """``F_c`` (NP x NP) and diagnostics for one route of §2.3.1."""
    lc = setup.coarse
    npn = lc.n_panels
    t0 = time.perf_counter()
    if method == "aic":
        Q = lc.steady_aic(OutputSet(sp.identity(6 * npn, format="csr"), [str(i) for i in range(6 * npn)]))
        Qn, G, res_sq = square_aic(Q, lc.lattice)
        Sn = np.asarray((setup.targets_c.Y @ G).todense())
        r = aic_correction(Qn, Sn, setup.Dc, P)
        F, res_f = downwash_correction(Qn, r.delta)
        info = {"square_aic_residual": res_sq, "Fc_residual": res_f, "weighted_norm": float(
            np.sqrt(np.sum(r.delta**2 / np.where(Qn != 0, np.abs(Qn), 1.0)))),
            "dQ_over_Q_max": float(np.max(np.abs(r.delta) / np.maximum(np.abs(Qn), 1e-300)))}
    else:
        SQ = lc.steady_aic(setup.targets_c)
        F, r = downwash_space_correction(SQ, np.eye(SQ.shape[0]), setup.Dc, P)
        info = {}
    SQc = lc.steady_aic(setup.targets_c) @ F
    info.update({"seconds": time.perf_counter() - t0,
                 "target_residual": float(np.abs(SQc @ setup.Dc - P).max() / np.abs(P).max()),
                 "Fc_minus_I_frobenius_rel": float(np.linalg.norm(F - np.eye(npn)) / np.sqrt(npn))})
    return F, info


def modal_downwash(lin: LinearUVLM, Phi: np.ndarray):
    a, b = np.asarray(lin.D1 @ Phi), np.asarray(lin.D2 @ Phi)
    return lambda w: a + 1j * w * b


def responses(lin: LinearUVLM, outputs: OutputSet, omega: np.ndarray, F: np.ndarray | None = None) -> np.ndarray:
    """``(n_k, n_out, 3)`` modal loops; with ``F`` the corrected model ``d -> F d``."""
    d = modal_downwash(lin, modes(lin))
    dd = (lambda w: F @ d(w)) if F is not None else d
    return lin.frequency_response(omega, dd, outputs)


def normalise(H: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Heave and bending per unit dynamic incidence ``-i k`` (pitch per rad)."""
    H = H.copy()
    for j in (0, 2):
        H[:, :, j] /= (-1j * k)[:, None]
    return H


def channels(setup: Setup) -> dict[str, int]:
    lc = setup.coarse
    st = stations(lc)
    names = setup.out_c.names
    out = {"CL": names.index("CL"), "Cm": names.index("Cm")}
    for e, i in st.items():
        comp = lc.lattice.strips[i].component
        # strip i of lattice.strips is strip number (i - first strip of its surface) of that surface
        first = min(j for j, s in enumerate(lc.lattice.strips) if s.component == comp)
        for q in ("cl", "cm"):
            out[f"{q}@{e}"] = names.index(f"{q}_{comp}_{i - first}")
    return out


def hysteresis(H06: complex, y0: float, amp: float) -> dict:
    """Loop ``y = y0 + amp Re(H e^{i w t})`` versus ``h/h0 = cos(w t)``: mean, in-phase and quadrature."""
    return {"mean": float(y0), "in_phase": float(amp * H06.real), "quadrature": float(-amp * H06.imag)}


def run(outdir: Path, model_path: Path, coarse=(8, 4), fine=(16, 24), cases=CASES, nk: int = 81) -> dict:
    outdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    setup = build(model_path, coarse, fine, cases)
    lc, lf = setup.coarse, setup.fine
    k = np.linspace(0.0, 2.0, nk)
    k[0] = 1e-4
    k = np.unique(np.concatenate([k, [0.6]]))
    omega = k * setup.omega_of_k
    i06 = int(np.argmin(np.abs(k - 0.6)))
    ch = channels(setup)
    summary = {"model": str(model_path.relative_to(ROOT) if model_path.is_relative_to(ROOT) else model_path),
               "coarse": {"n_chord": coarse[0], "n_span_half": coarse[1], "panels": lc.n_panels,
                          "wake_states": lc.n_wake},
               "fine": {"n_chord": fine[0], "n_span_half": fine[1], "panels": lf.n_panels, "wake_states": lf.n_wake},
               "cases": list(cases), "k_max": 2.0, "nk": int(k.size), "stations": {str(e): i for e, i in
                                                                                     stations(lc).items()},
               "datasets": {}}
    t1 = time.perf_counter()
    Hu = normalise(responses(lc, setup.out_c, omega), k)
    Hf = normalise(responses(lf, setup.out_f, omega), k)
    summary["seconds_response_uncorrected"] = time.perf_counter() - t1
    # steady (uncorrected) mismatch of the coarse model with the fine one on the targets
    P_fine, _ = external_data(setup, "fine")
    P0 = steady(lc, setup.Dc, setup.targets_c)
    summary["coarse_vs_fine_steady"] = {
        "cl_max_rel": float(np.abs(P0[0::2] - P_fine[0::2]).max() / np.abs(P_fine[0::2]).max()),
        "cm_max_rel": float(np.abs(P0[1::2] - P_fine[1::2]).max() / np.abs(P_fine[1::2]).max())}
    # quasi-steady VLM loads for the hysteresis plots (steady AIC times the instantaneous downwash)
    w06 = omega[i06]
    d06 = {"coarse": modal_downwash(lc, modes(lc))(w06)[:, 0], "fine": modal_downwash(lf, modes(lf))(w06)[:, 0]}
    amp = np.deg2rad(3.0) / 0.6       # heave amplitude (units of c/2) giving alpha_max = 3 deg at k = 0.6
    plots = {}
    for dataset in ("fine", "cfd"):
        P, p0 = external_data(setup, dataset)
        dres: dict = {"methods": {}}
        for method in ("aic", "downwash"):
            F, info = correct(setup, P, method)
            Hc = normalise(responses(lc, setup.out_c, omega, F), k)
            SQc_all = lc.steady_aic(setup.out_c) @ F
            d0 = None
            if p0 is not None:
                d0 = initial_downwash(lc.steady_aic(setup.targets_c) @ F, p0)
                info["intercept_residual"] = float(np.abs(lc.steady_aic(setup.targets_c) @ F @ d0 - p0).max()
                                                   / np.abs(p0).max())
            y0 = SQc_all @ d0 if d0 is not None else np.zeros(len(setup.out_c.names))
            # k -> 0 of the corrected model equals its steady solution Q F_c d (alpha case vs heave/(-ik))
            info["k0_vs_steady_alpha_heave"] = float(np.abs(Hc[0, :, 0] - SQc_all @ setup.Dc[:, 0]).max()
                                                     / np.abs(Hc[0, :, 0]).max()) if cases[0] == "alpha" else None
            per = {}
            for j, inp in enumerate(INPUTS):
                per[inp] = {}
                for name, c in ch.items():
                    lt = loop_transform(Hu[:, c, j], Hc[:, c, j])
                    lt0 = loop_transform(Hu[:, c, j], Hc[:, c, j], offset=False)
                    e = {"scale_abs": abs(lt.scale), "rotation_deg": lt.rotation_deg,
                         "offset_rel": abs(lt.offset) / np.abs(Hu[:, c, j]).max(), "fit_residual": lt.residual,
                         "scale_no_offset_abs": abs(lt0.scale), "rotation_no_offset_deg": lt0.rotation_deg,
                         "fit_no_offset_residual": lt0.residual,
                         "ratio": {str(kk): {"abs": float(abs(lt.ratio[np.argmin(np.abs(k - kk))])),
                                             "deg": float(np.degrees(np.angle(lt.ratio[np.argmin(np.abs(k - kk))])))}
                                   for kk in K_REPORT}}
                    if dataset == "fine":
                        ref = np.abs(Hf[:, c, j]).max()
                        e["err_uncorrected_vs_fine"] = float(np.abs(Hu[:, c, j] - Hf[:, c, j]).max() / ref)
                        e["err_corrected_vs_fine"] = float(np.abs(Hc[:, c, j] - Hf[:, c, j]).max() / ref)
                        e["steady_err_uncorrected"] = float(abs(Hu[0, c, j] - Hf[0, c, j]) / ref)
                        e["steady_err_corrected"] = float(abs(Hc[0, c, j] - Hf[0, c, j]) / ref)
                    per[inp][name] = e
            info["loops"] = per
            # Fig. 2.31: heave at k = 0.6 (H per unit heave = -ik * normalised)
            Hh = lambda H: H[i06, :, 0] * (-1j * 0.6)  # noqa: E731
            hy = {name: {"uvlm": hysteresis(Hh(Hu)[c], 0.0, amp),
                         "uvlm_corrected": hysteresis(Hh(Hc)[c], y0[c], amp)} for name, c in ch.items()}
            if dataset == "fine":
                for name, c in ch.items():
                    hy[name]["uvlm_fine"] = hysteresis(Hh(Hf)[c], 0.0, amp)
            info["hysteresis_k0.6"] = hy
            dres["methods"][method] = info
            plots[(dataset, method)] = (Hc, y0, F)
        summary["datasets"][dataset] = dres
    summary["seconds_total"] = time.perf_counter() - t0
    write_plots(outdir, setup, k, Hu, Hf, plots, ch, d06, amp)
    (outdir / "steady_correction.json").write_text(json.dumps(summary, indent=1, default=float))
    return summary


def write_plots(outdir: Path, setup: Setup, k, Hu, Hf, plots, ch, d06, amp) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lc, lf = setup.coarse, setup.fine
    top = ["CL"] + [f"cl@{e}" for e in STATIONS]
    bottom = ["Cm"] + [f"cm@{e}" for e in STATIONS]
    unit = {"heave": "per unit dyn. incidence", "pitch": "per rad", "bending": "per unit dyn. incidence"}
    for dataset in ("fine", "cfd"):
        for j, inp in enumerate(INPUTS):
            fig, axes = plt.subplots(2, 4, figsize=(16, 8))
            for row, names in enumerate((top, bottom)):
                for ax, name in zip(axes[row], names):
                    c = ch[name]
                    ax.plot(Hu[:, c, j].real, Hu[:, c, j].imag, "k-", label="UVLM coarse")
                    ax.plot(plots[(dataset, "aic")][0][:, c, j].real, plots[(dataset, "aic")][0][:, c, j].imag, "r-",
                            label="corrected (aic, W=|Q|^1/2)")
                    ax.plot(plots[(dataset, "downwash")][0][:, c, j].real,
                            plots[(dataset, "downwash")][0][:, c, j].imag, "m--", label="corrected (downwash)")
                    if dataset == "fine":
                        ax.plot(Hf[:, c, j].real, Hf[:, c, j].imag, "g-", label="UVLM fine (reference)")
                    for H, mk in ((Hu, "ko"), (plots[(dataset, "aic")][0], "ro")):
                        ax.plot(H[0, c, j].real, H[0, c, j].imag, mk, ms=4)
                    ax.set_title(name)
                    ax.set_xlabel("Re")
                    ax.set_ylabel("Im")
                    ax.grid(True)
            axes[0, 0].legend(fontsize=7)
            fig.suptitle(f"{inp} ({unit[inp]}), k = 0..2 (dots: k -> 0), external data '{dataset}'")
            fig.tight_layout()
            fig.savefig(outdir / f"nyquist_{dataset}_{inp}.png", dpi=90)
            plt.close(fig)
        # Fig. 2.31 analogue
        t = np.linspace(0, 2 * np.pi, 181)
        x = np.cos(t)
        i06 = int(np.argmin(np.abs(k - 0.6)))
        fig, axes = plt.subplots(2, 3, figsize=(13, 7))
        Hc, y0, F = plots[(dataset, "aic")]
        Qc = lc.steady_aic(setup.out_c)
        qs_u = Qc @ d06["coarse"]
        qs_c = Qc @ (F @ d06["coarse"])
        qs_f = lf.steady_aic(setup.out_f) @ d06["fine"] if dataset == "fine" else None
        for col, e in enumerate(STATIONS):
            for row, q in enumerate(("cl", "cm")):
                ax = axes[row, col]
                c = ch[f"{q}@{e}"]
                loop = lambda H, m=0.0: m + amp * np.real(H * np.exp(1j * t))  # noqa: E731
                ax.plot(x, loop(Hu[i06, c, 0] * -0.6j), "k-", label="UVLM")
                ax.plot(x, loop(qs_u[c]), "k--", label="VLM (QS)")
                ax.plot(x, loop(Hc[i06, c, 0] * -0.6j, y0[c]), "r-", label="UVLM corrected")
                ax.plot(x, loop(qs_c[c], y0[c]), "r--", label="VLM corrected")
                if qs_f is not None:
                    ax.plot(x, loop(Hf[i06, c, 0] * -0.6j), "g-", label="UVLM fine")
                    ax.plot(x, loop(qs_f[c]), "g--", label="VLM fine")
                ax.set_title(f"{q}, eta = {e}")
                ax.set_xlabel("h/h0")
                ax.grid(True)
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"heave k = 0.6, alpha_max = 3 deg, external data '{dataset}' (cf. seed Fig. 2.31)")
        fig.tight_layout()
        fig.savefig(outdir / f"hysteresis_{dataset}.png", dpi=90)
        plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path, nargs="?", default=ROOT / "analyses" / "output" / "steady_correction")
    ap.add_argument("--model", type=Path, default=ROOT / "models" / "swept_wing.toml")
    ap.add_argument("--coarse", type=int, nargs=2, default=(8, 4), metavar=("NC", "NS"))
    ap.add_argument("--fine", type=int, nargs=2, default=(16, 24), metavar=("NC", "NS"))
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--nk", type=int, default=81)
    a = ap.parse_args(argv)
    cases = tuple(c.strip() for c in a.cases.split(","))
    bad = [c for c in cases if c not in CASES]
    if bad:
        print(f"error: unknown case(s) {', '.join(bad)} (choose from {', '.join(CASES)})", file=sys.stderr)
        return 2
    s = run(a.outdir, a.model.resolve(), tuple(a.coarse), tuple(a.fine), cases, a.nk)
    print(json.dumps({d: {m: {"target_residual": v["target_residual"],
                              "heave_CL": v["loops"]["heave"]["CL"]} for m, v in r["methods"].items()}
                      for d, r in s["datasets"].items()}, indent=1, default=float))
    print(f"total {s['seconds_total']:.1f} s, written to {a.outdir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
