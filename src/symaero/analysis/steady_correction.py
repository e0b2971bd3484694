"""Steady correction of the UVLM by external data (seed §2.3, after Brink-Spalink & Bruns).

Given the steady AIC ``Q`` (forces from downwash, ``Q = -Cbar Abar^-1 Bbar + Dbar1``,
2.2.52), target quantities ``P^c = [p_1c ... p_nc]`` (e.g. strip lift and moment from CFD
or a finer model) for the downwash cases ``D^c = [d_1c ... d_nc]`` and the summation
matrix ``S^c`` (panel forces -> targets), find the correction ``DQ`` with

    S^c (Q + DQ) D^c = P^c,     sum_ij (DQ_ij / W_ij)^2 -> min,    W = |Q|^(1/2)

(EQUATIONS.md's reading: the square root makes the correction proportional to ``|Q|``).
The Lagrange conditions give ``DQ = (W o W) o (S^cT Lambda D^cT)`` (``o`` elementwise) with
``Lambda`` (n_targets x n_cases) solving

    (D^cT (x) S^c) diag(vec(W o W)) (D^c (x) S^cT) vec(Lambda) = vec(P^c - S^c Q D^c).

That matrix is formed here without Kronecker products, entry by entry as
``M[(t,c),(t',c')] = sum_ij S_ti S_t'i (W o W)_ij D_jc D_jc'`` = ``K_S (W o W) K_D^T`` with
the row-pair products ``K_S`` (n_t^2 x m) and ``K_D`` (n_c^2 x n), so only the small
``(n_t n_c)^2`` system is solved (least squares, minimum norm, if targets are redundant).

The corrected model replaces ``d`` by ``F_c d`` with ``F_c = Q^-1 (Q + DQ)``. For symaero's
``Q`` (6NP x NP, tall) the inverse is the pseudo-inverse (the reading of EQUATIONS.md) and
``Q F_c`` reproduces ``Q + DQ`` only on ``range(Q)``; :func:`downwash_correction` reports
that residual. :func:`downwash_space_correction` is the exact alternative: the same
weighted least-squares problem posed directly for ``F_c - I`` (``S^c Q (I + DF) D^c = P^c``),
so the corrected state space reproduces the targets by construction.

Corrected state space (Euler conversion, seed sign set): ``dot(Gamma_W) = Abar Gamma_W +
B~ d``, ``f_A/q = Cbar Gamma_W + D~1 d + D~2 dot(d)`` with ``B~ = -(1/dt) T_P A^-1 F_c``,
``D~1 = -S1 P A^-1 F_c + (1/dt) S2 A^-1 B T_P A^-1 F_c``, ``D~2 = -S2 A^-1 F_c``, i.e.
``(Bbar1 F_c, Dbar1 F_c, Dbar2 F_c)``: the steady AIC becomes ``Q F_c`` and the unsteady
term ``D~2`` changes too (the seed's "rotated loop").

Helpers for applying the correction to a real lattice (§2.3.2): :func:`strip_target_outputs`
(strip loads of another discretisation on this model's strips, the "external data" rows),
:func:`planar_force_map` / :func:`square_aic` (the seed's square NP x NP AIC of normal panel
forces, for which ``F_c = Q^-1 (Q + DQ)`` is exact), :func:`initial_downwash` (the seed's
intercept problem for ``d0``) and :func:`loop_transform` (how a frequency-response loop
moves: complex scale, rotation and offset).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..aero.steady import strip_geometry
from ..geometry.lattice import Lattice


def _dense(M) -> np.ndarray:
    return M.toarray() if sp.issparse(M) else np.asarray(M, dtype=float)


@dataclass
class SteadyCorrection:
    """Result of a weighted least-squares correction.

    Attributes
    ----------
    delta : ndarray
        The correction (``DQ``, or ``F_c - I`` for the downwash-space form).
    multipliers : ndarray (n_targets, n_cases)
        ``Lambda``.
    target_residual : float
        ``max |S^c (X0 + delta) D^c - P^c| / max |P^c|`` (round-off when the targets are
        consistent).
    """

    delta: np.ndarray
    multipliers: np.ndarray
    target_residual: float


def weighted_correction(S, X0, Dc, Pc, W2) -> SteadyCorrection:
    """Minimise ``sum delta_ij^2 / W2_ij`` subject to ``S (X0 + delta) Dc = Pc``.

    ``W2 = W o W`` (entries with ``W2 = 0`` stay uncorrected). ``S`` (n_t x m), ``X0``
    (m x n), ``Dc`` (n x n_c), ``Pc`` (n_t x n_c). Solution
    ``delta = W2 o (S^T Lambda Dc^T)``.
    """
    S, X0, Dc, Pc, W2 = (_dense(M) for M in (S, X0, Dc, Pc, W2))
    Dc = Dc.reshape(Dc.shape[0], -1)
    Pc = Pc.reshape(S.shape[0], -1)
    nt, nc = S.shape[0], Dc.shape[1]
    if X0.shape != W2.shape or S.shape[1] != X0.shape[0] or Dc.shape[0] != X0.shape[1] or Pc.shape[1] != nc:
        raise ValueError(f"inconsistent shapes: S {S.shape}, Q {X0.shape}, W {W2.shape}, D^c {Dc.shape}, P^c {Pc.shape}")
    if np.any(W2 < 0):
        raise ValueError("weights W o W must be non-negative")
    R = Pc - S @ X0 @ Dc
    KS = (S[:, None, :] * S[None, :, :]).reshape(nt * nt, -1)        # (t,t') x i
    KD = (Dc.T[:, None, :] * Dc.T[None, :, :]).reshape(nc * nc, -1)  # (c,c') x j
    M4 = ((KS @ W2) @ KD.T).reshape(nt, nt, nc, nc)                   # [t, t', c, c']
    M = M4.transpose(0, 2, 1, 3).reshape(nt * nc, nt * nc)            # [(t,c), (t',c')]
    lam = np.linalg.lstsq(M, R.reshape(-1), rcond=None)[0].reshape(nt, nc)
    delta = W2 * (S.T @ lam @ Dc.T)
    achieved = S @ (X0 + delta) @ Dc
    scale = max(np.abs(Pc).max(), np.finfo(float).tiny)
    return SteadyCorrection(delta, lam, float(np.abs(achieved - Pc).max() / scale))


def aic_correction(Q, S, Dc, Pc, W=None) -> SteadyCorrection:
    """The seed's correction ``DQ`` of the steady AIC (§2.3.1), ``W = |Q|^(1/2)`` by default."""
    Q = _dense(Q)
    W2 = np.abs(Q) if W is None else _dense(W) ** 2
    return weighted_correction(S, Q, Dc, Pc, W2)


def downwash_correction(Q, DQ) -> tuple[np.ndarray, float]:
    """``F_c = Q^+ (Q + DQ)`` and the relative residual ``||Q F_c - (Q + DQ)|| / ||Q + DQ||``.

    Exact (residual at round-off) for square invertible ``Q`` or when ``DQ`` lies in
    ``range(Q)``; otherwise the part of ``DQ`` outside ``range(Q)`` is lost.
    """
    Q, DQ = _dense(Q), _dense(DQ)
    F = np.linalg.lstsq(Q, Q + DQ, rcond=None)[0]
    res = np.linalg.norm(Q @ F - (Q + DQ)) / max(np.linalg.norm(Q + DQ), np.finfo(float).tiny)
    return F, float(res)


def downwash_space_correction(Q, S, Dc, Pc, W=None) -> tuple[np.ndarray, SteadyCorrection]:
    """``F_c = I + DF`` with ``S^c Q F_c D^c = P^c`` and ``||DF ./ W||`` minimal.

    The weighted least-squares problem of §2.3.1 posed for the downwash correction itself
    (``S -> S^c Q``, ``X0 -> I``), so the corrected AIC ``Q F_c`` meets the targets exactly
    also when ``Q`` is tall. ``W`` (n x n) defaults to all ones (plain Frobenius norm).
    """
    Q = _dense(Q)
    n = Q.shape[1]
    W2 = np.ones((n, n)) if W is None else _dense(W) ** 2
    res = weighted_correction(_dense(S) @ Q, np.eye(n), Dc, Pc, W2)
    return np.eye(n) + res.delta, res


def corrected_input_matrices(F_c, T_P, solve_A: Callable[[np.ndarray], np.ndarray], B, S1, S2, P, dt: float,
                             sign: str = "seed") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(B~, D~1, D~2)`` of the corrected Euler state space (§2.3.1).

    Parameters
    ----------
    F_c : ndarray (NP, NP)
        Downwash correction.
    T_P : (NW, NP) matrix
        Wake shedding matrix (2.2.43).
    solve_A : callable
        ``X -> A^-1 X`` (a factorisation of the bound-ring AIC).
    B : (NP, NW) matrix
        Wake-ring normalwash influence.
    S1, S2 : (m, NP) matrices
        Load matrices (2.2.37), possibly already projected on outputs (``Y S1``, ``Y S2``).
    P : (NP, NP) matrix
        Difference matrix (``Gamma_eff = P Gamma``).
    dt : float
        Time step.
    sign : {"seed", "physical"}
        ``"seed"``: the matrices in the seed's sign set (``A Gamma_P = -d``),
        ``B~ = -(1/dt) T_P A^-1 F_c``, ``D~1 = -S1 P A^-1 F_c + (1/dt) S2 A^-1 B T_P A^-1 F_c``,
        ``D~2 = -S2 A^-1 F_c``. ``"physical"``: symaero's linear UVLM (physical ``Gamma``,
        ``A Gamma = d``, ``S1, S2`` = minus the seed's, see ``aero/linear_uvlm.py``), where
        every term flips: ``B~ = (1/dt) T_P A^-1 F_c`` etc. Both equal
        ``(Bbar1 F_c, Dbar1 F_c, Dbar2 F_c)`` of their own sign set.
    """
    if sign not in ("seed", "physical"):
        raise ValueError(f"sign must be 'seed' or 'physical', got '{sign}'")
    g = -1.0 if sign == "seed" else 1.0
    X = solve_A(_dense(F_c))                 # A^-1 F_c
    TX = _dense(T_P @ X)                     # T_P A^-1 F_c
    Bt = (g / dt) * TX
    D1 = g * _dense(S1 @ (P @ X)) - (g / dt) * _dense(S2 @ solve_A(_dense(B @ TX)))
    D2 = g * _dense(S2 @ X)
    return Bt, D1, D2


# ----------------------------------------------------------------------------------------------
# helpers for a lattice (§2.3.2)
# ----------------------------------------------------------------------------------------------
def strip_target_outputs(source: Lattice, strips_of: Lattice):
    """Rows that sum the panel loads of ``source`` into the strips of ``strips_of``.

    The "external data" summation matrix ``S^c`` of §2.3.1 for a finer (or differently
    discretised) lattice of the same planform: for every strip of ``strips_of`` the
    ``source`` panels whose centres lie in the strip's span range ``[y_min, y_max]`` (of the
    same surface) are summed into ``cl`` (force along ``e_x x e_span`` over ``q`` area) and
    ``cm`` (moment about the strip's quarter-chord point along ``e_span``, over ``q`` area
    chord), with the strip geometry of ``strips_of`` (:func:`symaero.aero.steady.strip_geometry`).
    Names and definitions equal those of ``total_outputs(..., strips=True)``, so with
    ``source is strips_of`` the rows are that function's strip rows. Exact (no
    interpolation) when the source strips nest in the target strips.

    Returns
    -------
    OutputSet
        ``Y`` (2 n_strips x 6 NP_source), names ``cl_<surface>_<i>``, ``cm_<surface>_<i>``.
    """
    from ..aero.linear_uvlm import OutputSet

    rows, cols, vals, names = [], [], [], []
    count: dict[str, int] = {}
    ysrc = source.centre[:, 1]
    for st, (qc, chord, area, e) in zip(strips_of.strips, strip_geometry(strips_of)):
        i = count.get(st.component, 0)
        count[st.component] = i + 1
        y = strips_of.corners[st.panels][:, :, 1]
        comp = source.names.index(st.component) if st.component in source.names else -1
        k = np.flatnonzero((source.component == comp) & ~source.is_body & (ysrc > y.min()) & (ysrc < y.max()))
        if k.size == 0:
            raise ValueError(f"no panel of the source lattice lies in strip {i} of surface '{st.component}'")
        el = np.cross([1.0, 0.0, 0.0], e)
        el /= np.linalg.norm(el)
        exr = np.cross(e[None, :], source.centre[k] - qc)
        r = len(names)
        for c in range(3):
            rows += [np.full(k.size, r), np.full(k.size, r + 1), np.full(k.size, r + 1)]
            cols += [6 * k + c, 6 * k + c, 6 * k + 3 + c]
            vals += [np.full(k.size, el[c] / area), exr[:, c] / (area * chord), np.full(k.size, e[c] / (area * chord))]
        names += [f"cl_{st.component}_{i}", f"cm_{st.component}_{i}"]
    Y = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(len(names), 6 * source.n_panels))
    Y.sum_duplicates()
    return OutputSet(Y, names)


def planar_force_map(lattice: Lattice) -> sp.csr_matrix:
    """``G`` (6NP x NP): a normal force ``f_k = n_k`` acting at the lifting-vortex midpoint.

    Panel ``k``'s column is ``{n_k; n_k x dc25_k}`` (force at the centre plus the moment of
    moving it from the vortex midpoint, the form of the ``S1`` rows of B.2). On a planar
    lifting surface the steady Kutta-Joukowski force ``rho Gamma_eff V x r0`` is normal to the
    panel, so the steady AIC (2.2.52) factors as ``Q = G Q_n`` with the square ``Q_n``
    (normal force per panel over ``q``) of the seed's §2.3.1 (see :func:`square_aic`).
    """
    npn = lattice.n_panels
    n = lattice.normal
    m = np.cross(n, lattice.dc25)
    k = np.arange(npn)
    c = np.arange(6)[None, :]
    data = np.hstack([n, m])
    return sp.csr_matrix((data.ravel(), ((6 * k[:, None] + c).ravel(), np.repeat(k, 6))), shape=(6 * npn, npn))


def square_aic(Q, lattice: Lattice) -> tuple[np.ndarray, sp.csr_matrix, float]:
    """The seed's square AIC ``Q_n`` (NP x NP) from symaero's ``Q`` (6NP x NP, 2.2.52).

    ``Q_n = (n . f)`` rows of ``Q`` and ``G`` of :func:`planar_force_map`, with the relative
    residual ``||G Q_n - Q|| / ||Q||`` (round-off on planar lifting surfaces, where then
    ``S^c Q = (S^c G) Q_n`` and the seed's ``F_c = Q_n^-1 (Q_n + DQ)`` is exact; large on
    cambered or dihedral surfaces, where :func:`downwash_space_correction` is the exact route).
    """
    Q = _dense(Q)
    npn = lattice.n_panels
    if Q.shape != (6 * npn, npn):
        raise ValueError(f"Q must be 6NP x NP = {6 * npn} x {npn}, got {Q.shape}")
    Qn = np.einsum("kc,kcj->kj", lattice.normal, Q.reshape(npn, 6, npn)[:, :3, :])
    G = planar_force_map(lattice)
    res = np.linalg.norm(G @ Qn - Q) / max(np.linalg.norm(Q), np.finfo(float).tiny)
    return Qn, G, float(res)


def initial_downwash(SQc, p0, d_prior=None) -> np.ndarray:
    """The intercept problem of §2.3.2: ``d0`` closest to ``d_prior`` with ``S^c Q_c d0 = p0``.

    After the AIC correction the seed solves "an initial downwash problem ... to correct the
    downwash due to twist and camber ``d0`` according to the target intercept value at
    ``alpha = 0``". Posed here as the minimum-norm change ``d0 - d_prior`` (least squares if
    the targets are not reachable). ``SQc`` = ``S^c Q F_c`` (n_t x NP), ``p0`` (n_t,).
    """
    SQc = _dense(SQc)
    d_prior = np.zeros(SQc.shape[1]) if d_prior is None else np.asarray(d_prior, dtype=float)
    r = np.asarray(p0, dtype=float) - SQc @ d_prior
    return d_prior + np.linalg.lstsq(SQc, r, rcond=None)[0]


@dataclass
class LoopTransform:
    """``H1(k) ~ s H0(k) + o`` over a band: how a frequency-response loop moved.

    Attributes
    ----------
    scale : complex
        Best-fit ``s`` (least squares over the band). ``|s|`` is the scaling of the loop,
        ``arg s`` its rotation in the complex plane.
    offset : complex
        Best-fit ``o``.
    residual : float
        ``||H1 - s H0 - o|| / ||H1||`` (0 when the loop moved rigidly).
    ratio : ndarray of complex
        ``H1 / H0`` per frequency (its phase is the local rotation).
    """

    scale: complex
    offset: complex
    residual: float
    ratio: np.ndarray

    @property
    def rotation_deg(self) -> float:
        return float(np.degrees(np.angle(self.scale)))


def loop_transform(H0, H1, offset: bool = True) -> LoopTransform:
    """Fit ``H1 = s H0 + o`` (complex ``s``, ``o``; ``o = 0`` with ``offset=False``).

    Quantifies the seed's statement that the correction shifts, scales and slightly rotates
    the load loop (§2.3.2, Fig. 2.31): for a steady correction alone ``s`` is real (the ratio
    of the steady gains); the rotation ``arg s`` comes from the unsteady term ``D~2``.
    """
    H0 = np.asarray(H0, dtype=complex).ravel()
    H1 = np.asarray(H1, dtype=complex).ravel()
    M = np.column_stack([H0, np.ones_like(H0)]) if offset else H0[:, None]
    x = np.linalg.lstsq(M, H1, rcond=None)[0]
    s, o = complex(x[0]), complex(x[1]) if offset else 0j
    res = np.linalg.norm(H1 - M @ x) / max(np.linalg.norm(H1), np.finfo(float).tiny)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = H1 / H0
    return LoopTransform(s, o, float(res), ratio)
