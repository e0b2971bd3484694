"""Per-wake-column balanced truncation of the integral model's UVLM lag states (seed 2.4.2).

The lag system ``x_A' = R x_A + [E1 E2 E1G] {etadot; etaddot; wdot}``, ``y = D x_A`` of the RFA
form (2.2.55) is reduced column by column; the incremental form's steady part (``A0``...) is
untouched, so the static loads stay exact. The error is measured on the generalised loads
``[Phi_R Phi_E]^T D`` over ``0 < k <= 2``.

A projection ``(W, V)`` of another mass case of the same aircraft is applied instead of a new
one: the inputs ``E1 = W_A D1 Phi``, ``E2 = W_A D2 Phi`` of any mode set lie in the span of the
gust inputs ``E1G = -W_A`` (a panel's normalwash), which the projection was balanced for, and
the outputs ``D`` (all nodal loads) do not depend on the modes.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..aero.linear_uvlm import RFAModel
from ..flight.layout import SignalLayout, indexed
from .wake_resolvent import resolvent_rows


def reduce_wake(rfa: RFAModel, wake_column: np.ndarray, Phi: np.ndarray, n_elastic: int, speed: float, c_ref: float,
                tol: float, say: Callable[[str], None],
                projection: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[RFAModel, tuple[np.ndarray, np.ndarray], dict]:
    """``(reduced RFA, projection (W, V), record)`` of the lag system of ``rfa`` (module docstring).

    Parameters
    ----------
    rfa
        Full-order RFA form at the reference speed ``speed``.
    wake_column
        Wake column of every lag state (the truncation is balanced per column).
    Phi
        ``[Phi_R Phi_E]`` (6NG, 6 + nQ): the generalised loads the error is measured on.
    n_elastic
        Elastic modes ``nE`` whose inputs ``E1``, ``E2`` enter the state (the others' columns are zero).
    c_ref
        Reference chord (reduced frequency ``k = omega c / (2 V)``).
    tol
        Truncation tolerance (:func:`~symaero.analysis.column_balanced.column_projection`).
    projection
        ``(W, V)`` of another mass case of the same aircraft, applied instead of a new one.

    Returns
    -------
    record
        ``full_order``, ``reduced_order``, ``max_rel_error`` (generalised loads, ``k <= 2``),
        ``tol``, ``seconds``.
    """
    from ..analysis.balanced import project
    from ..analysis.column_balanced import column_projection
    from ..analysis.systems import SparseStateSpace as LTI

    rf = rfa
    nE = n_elastic
    nG = rf.E1G.shape[1]
    # input columns of the lag system: the modal rates and accelerations of the state, the gust rates
    cols = SignalLayout.from_blocks([("E1", indexed("etadot", nE)), ("E2", indexed("etaddot", nE)),
                                     ("E1G", indexed("wdot", nG))])
    Bl = np.hstack([rf.E1[:, :nE], rf.E2[:, :nE], rf.E1G])
    columns = [np.flatnonzero(wake_column == c) for c in np.unique(wake_column)]
    sysf = LTI(sp.csr_matrix(rf.R), Bl, rf.D, np.zeros((rf.D.shape[0], Bl.shape[1])))
    t0 = time.perf_counter()
    if projection is None:
        W, V, orders, _ = column_projection(sysf, columns, tol=tol)
    else:
        W, V = projection
    Ar, Br, Cr = project(sysf.A, sysf.B, sysf.C, W, V)
    # error on the generalised loads over the band k <= 2 (semichord reduced frequency)
    YD = Phi.T @ rf.D  # generalised loads per lag state
    YC = Phi.T @ Cr
    k = np.linspace(0.05, 2.0, 10)
    omega = 2 * k * speed / c_ref
    Rs = sp.csc_matrix(rf.R)
    err = 0.0
    for om in omega:
        # few outputs, many inputs: the transposed system for the output rows, the wake's
        # dense rows by Woodbury (a direct sparse LU fills in: wake_resolvent)
        Z = resolvent_rows(Rs, YD, om)
        Gf = Z.T @ Bl
        Gr = YC @ np.linalg.solve(1j * om * np.eye(Ar.shape[0]) - Ar, Br)
        err = max(err, float(np.abs(Gf - Gr).max() / np.abs(Gf).max()))
    nr = Ar.shape[0]
    reduced = dataclasses.replace(rf, R=Ar, E1=np.hstack([Br[:, cols["E1"]], np.zeros((nr, rf.E1.shape[1] - nE))]),
                                  E2=np.hstack([Br[:, cols["E2"]], np.zeros((nr, rf.E2.shape[1] - nE))]),
                                  E1G=Br[:, cols["E1G"]], E2G=np.zeros((nr, nG)), D=Cr)
    record = {"full_order": int(Rs.shape[0]), "reduced_order": int(nr),
              "max_rel_error": err, "tol": tol, "seconds": time.perf_counter() - t0}
    say(f"wake lag states reduced {Rs.shape[0]} -> {nr} (column-balanced, tol {tol:g}; "
        f"max relative error of the generalised loads {err:.2e} for k <= 2)")
    return reduced, (W, V), record


__all__ = ["reduce_wake"]
