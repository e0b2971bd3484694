"""Modal basis of the structure for aeroelastic models: free-free or clamped, by symmetry (seed 3.2).

The aeroelastic equations are written in generalised coordinates ``u_g = Phi eta`` of the
condensed structure (3.1.3, 3.2.1)::

    M eta'' + B eta' + K eta = Phi^T P_g

Boundary conditions

- ``free``: the free-free modes of :func:`symaero.structure.modes.free_free_modes` (mass-
  normalised elastic modes, ``K = diag(omega^2)``, ``B = diag(2 zeta omega)``); the six rigid-
  body modes at the CG (``Phi_gR``, generalised mass ``M_RR``, no stiffness) are added with
  ``rigid=True``. Without them the aircraft is *restrained* (the classical restrained flutter
  analysis: rigid-body freedoms clamped).
- ``clamped``: the six DoF of the first node of every beam chain without ``connect_to`` are
  removed from ``K_gg``, ``M_gg`` (a cantilever such as the Goland wing); the remaining
  problem ``(K_ff - omega^2 M_ff) phi = 0`` is solved with the same shifted form as the
  free-free modes (massless DoF drop out).
- ``auto``: free if the structure is one free body (exactly six zero-frequency modes), else
  clamped.

Symmetry: with ``symmetric`` or ``antisymmetric`` the eigenproblem is solved in the subspace
``P u = +u`` or ``P u = -u`` of the mirror operator about ``y = 0``
(:func:`~symaero.structure.modes.mirror_operator`). This separates the degenerate pairs of two
mirrored cantilevers and gives the half-model (wall/reflection-plane) cases.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError, SolverError
from ..model.definition import Model
from ..structure.modes import _labels, free_free_modes, mirror_operator, shifted_eigenproblem
from ..structure.stick import StructuralModel, build_structure

BOUNDARIES = ("auto", "free", "clamped")
SYMMETRIES = ("all", "symmetric", "antisymmetric")


@dataclass
class ModalBasis:
    """Generalised coordinates ``u_g = Phi eta`` with their structural matrices.

    Attributes
    ----------
    Phi
        (6NG, m) mode shapes on the ``g`` set (zero rows at clamped DoF); rigid modes first.
    M, B, K
        (m, m) generalised mass, damping and stiffness.
    omega, zeta
        (m,) structural circular frequencies (rad/s, 0 for rigid modes) and damping ratios.
    names, labels
        Coordinate names (``eta_1`` ... elastic, ``rigid_x`` ... rigid) and descriptions.
    boundary, symmetry
        What was used (``free``/``clamped``; ``all``/``symmetric``/``antisymmetric``).
    clamped_dofs
        Indices of the removed ``g``-set DoF (empty for free structures).
    n_rigid
        Number of rigid-body coordinates (the first ``n_rigid`` columns).
    cg
        Centre of gravity of a free structure (geometry axes, m; the rigid modes' origin).
    """

    Phi: np.ndarray
    M: np.ndarray
    B: np.ndarray
    K: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    names: list[str]
    labels: list[str]
    boundary: str
    symmetry: str
    clamped_dofs: np.ndarray
    n_rigid: int = 0
    cg: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.Phi.shape[1])

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2.0 * np.pi)

    def select(self, names) -> "ModalBasis":
        """The basis restricted to the coordinates ``names`` (kept in basis order)."""
        idx = [i for i, n in enumerate(self.names) if n in set(names)]
        missing = set(names) - {self.names[i] for i in idx}
        if missing:
            raise ValueError(f"no coordinate(s) {', '.join(sorted(missing))} in the basis ({', '.join(self.names)})")
        ix = np.ix_(idx, idx)
        return ModalBasis(self.Phi[:, idx], self.M[ix], self.B[ix], self.K[ix], self.omega[idx], self.zeta[idx],
                          [self.names[i] for i in idx], [self.labels[i] for i in idx], self.boundary, self.symmetry,
                          self.clamped_dofs, sum(1 for i in idx if i < self.n_rigid), self.cg)


RIGID_NAMES = ("rigid_x", "rigid_y", "rigid_z", "rigid_roll", "rigid_pitch", "rigid_yaw")
#: the motion each rigid coordinate describes (body axes at the CG): the flutter branch names
RIGID_WORDS = ("surge", "sideslip", "plunge", "roll", "pitch", "yaw")


def rigid_index(dofs) -> np.ndarray:
    """Indices 0..5 of rigid-body coordinates given by word (``plunge``) or name (``rigid_z``)."""
    out = []
    for d in dofs:
        key = str(d).strip()
        if key in RIGID_WORDS:
            out.append(RIGID_WORDS.index(key))
        elif key in RIGID_NAMES:
            out.append(RIGID_NAMES.index(key))
        else:
            raise ValueError(f"unknown rigid-body DoF '{key}' (choose from {', '.join(RIGID_WORDS)})")
    return np.array(sorted(set(out)), int)


def _damping(structure: StructuralModel, omega: np.ndarray) -> np.ndarray:
    st = structure.settings
    return np.where(omega / (2 * np.pi) < st.get("damping_switch_hz", 5.0), st.get("damping_low", 0.01),
                    st.get("damping_high", 0.02)).astype(float)


def root_dofs(structure: StructuralModel) -> np.ndarray:
    """``g``-set DoF of the first node of every chain whose beam has no ``connect_to``."""
    beams = {b["name"]: b for b in structure.settings.get("beam", [])}
    col = {int(k): j for j, k in enumerate(structure.g_nodes)}
    out = []
    for ch in structure.chains:
        if beams.get(ch.beam, {}).get("connect_to"):
            continue
        node = int(ch.nodes[0])
        if node in col:
            out.extend(6 * col[node] + np.arange(6))
    return np.array(sorted(set(out)), int)


def symmetry_basis(structure: StructuralModel, free: np.ndarray, symmetry: str, file: str = "model") -> np.ndarray:
    """Orthonormal basis (nf, r) of the free DoF subspace with the given mirror symmetry."""
    nf = free.size
    if symmetry == "all":
        return np.eye(nf)
    P = mirror_operator(structure.g_positions)
    if P is None:
        raise ModelError(file, "structure", "beam",
                         f"--symmetry {symmetry}: the structural nodes are not mirror-symmetric about y = 0")
    Pf = P[np.ix_(free, free)]
    if not np.allclose(Pf @ Pf, np.eye(nf)):
        raise ModelError(file, "structure", "beam", "the clamped DoF set is not mirror-symmetric")
    sgn = 1.0 if symmetry == "symmetric" else -1.0
    return sla.orth(0.5 * (np.eye(nf) + sgn * Pf))


def _clamped_modes(structure: StructuralModel, n_modes: int, symmetry: str, shift: float = 1.0, file: str = "model"):
    fixed = root_dofs(structure)
    if fixed.size == 0:
        raise ModelError(file, "structure", "beam", "clamped boundary: no beam without connect_to to clamp")
    ng = structure.K_gg.shape[0]
    free = np.setdiff1d(np.arange(ng), fixed)
    T = symmetry_basis(structure, free, symmetry, file)
    K = T.T @ structure.K_gg[np.ix_(free, free)] @ T
    M = T.T @ structure.M_gg[np.ix_(free, free)] @ T
    w2, V = shifted_eigenproblem(K, M, shift, "clamped modes: K + s M is not positive definite (a free beam, "
                                 "or a DoF without stiffness: check the boundary and connect_to)")
    w2, V = w2[:n_modes], V[:, :n_modes]
    if np.any(w2 <= 0.0):
        raise SolverError("clamped modes: zero-frequency modes remain (a beam is not clamped or connected)")
    Phi = np.zeros((ng, w2.size))
    Phi[free] = T @ (V * np.sqrt(w2 + shift))  # V^T M V = 1/(w2 + s): mass-normalised
    imax = np.argmax(np.abs(Phi), axis=0)
    Phi *= np.sign(Phi[imax, np.arange(Phi.shape[1])])
    return Phi, np.sqrt(w2), fixed


def is_free_body(structure: StructuralModel) -> bool:
    """True if the structure has exactly six zero-frequency modes (one free body)."""
    try:
        free_free_modes(structure, n_modes=1)
    except SolverError:
        return False
    return True


def modal_basis(model: Model | None = None, n_modes: int = 10, boundary: str = "auto", symmetry: str = "all",
                rigid: bool = False, structure: StructuralModel | None = None,
                rigid_dofs=None) -> ModalBasis:
    """Modal basis for the aeroelastic model (3.2.1-3.2.3), see the module docstring.

    Parameters
    ----------
    model
        Model with a ``[structure]`` table (or give ``structure``).
    n_modes
        Elastic modes kept.
    boundary
        ``auto``, ``free`` or ``clamped``.
    symmetry
        ``all``, ``symmetric`` or ``antisymmetric`` modes.
    rigid
        Add the rigid-body modes of a free structure (of the chosen symmetry), with zero
        stiffness and damping and their rigid-body generalised mass ``M_RR`` (3.2.2).
    rigid_dofs
        With ``rigid``: the rigid-body coordinates kept, by word (``surge``, ``sideslip``,
        ``plunge``, ``roll``, ``pitch``, ``yaw``) or name (``rigid_x`` ...); default all six
        (those of the chosen symmetry). Words of the other symmetry are dropped silently.
    """
    if boundary not in BOUNDARIES:
        raise ValueError(f"unknown boundary '{boundary}' (choose from {', '.join(BOUNDARIES)})")
    if symmetry not in SYMMETRIES:
        raise ValueError(f"unknown symmetry '{symmetry}' (choose from {', '.join(SYMMETRIES)})")
    if n_modes < 1:
        raise ValueError("at least one elastic mode is needed")
    structure = structure if structure is not None else build_structure(model)
    file = str(model.path) if model is not None else "structure"
    if boundary == "auto":
        boundary = "free" if is_free_body(structure) else "clamped"
    if boundary == "clamped":
        if rigid:
            raise ValueError("a clamped structure has no rigid-body modes (rigid=True needs boundary 'free')")
        Phi, omega, fixed = _clamped_modes(structure, n_modes, symmetry, file=file)
        sym = np.full(omega.size, 1.0 if symmetry == "symmetric" else -1.0 if symmetry == "antisymmetric" else np.nan)
        try:
            labels = _labels(structure, Phi, sym)
        except Exception:  # labels are cosmetic
            labels = [f"mode {i + 1}" for i in range(omega.size)]
        zeta = _damping(structure, omega)
        M = np.einsum("ik,ij,jl->kl", Phi, structure.M_gg, Phi)
        M = np.diag(np.diag(M))  # mass-normalised: identity up to round-off
        return ModalBasis(Phi, M, np.diag(2 * zeta * omega), np.diag(omega**2), omega, zeta,
                          [f"eta_{i + 1}" for i in range(omega.size)], labels, "clamped", symmetry, fixed)
    mm = free_free_modes(structure, n_modes=max(3 * n_modes, n_modes + 10))
    sel = np.arange(mm.omega.size)
    if symmetry != "all":
        if np.isnan(mm.symmetry).any():
            raise ModelError(file, "structure", "beam", f"--symmetry {symmetry}: the structure is not mirror-symmetric")
        sel = np.flatnonzero(mm.symmetry > 0.5 if symmetry == "symmetric" else mm.symmetry < -0.5)
    sel = sel[:n_modes]
    PhiE, omega, zeta = mm.Phi_gE[:, sel], mm.omega[sel], mm.damping[sel]
    labels = [mm.labels[i] for i in sel]
    names = [f"eta_{i + 1}" for i in range(sel.size)]
    if not rigid:
        return ModalBasis(PhiE, np.diag(mm.generalized_mass[sel]), np.diag(2 * zeta * omega * mm.generalized_mass[sel]),
                          np.diag(omega**2 * mm.generalized_mass[sel]), omega, zeta, names, labels, "free", symmetry,
                          np.zeros(0, int), 0, np.asarray(mm.cg, float))
    ridx = np.arange(6) if rigid_dofs is None else rigid_index(rigid_dofs)
    if symmetry != "all":
        P = mirror_operator(structure.g_positions)
        s = np.einsum("ik,ik->k", mm.Phi_gR, P @ mm.Phi_gR) / np.einsum("ik,ik->k", mm.Phi_gR, mm.Phi_gR)
        ridx = ridx[(s[ridx] > 0.5) if symmetry == "symmetric" else (s[ridx] < -0.5)]
    if ridx.size == 0:
        raise ValueError(f"no rigid-body DoF left of {', '.join(map(str, rigid_dofs or RIGID_WORDS))} "
                         f"with {symmetry} symmetry")
    PhiR = mm.Phi_gR[:, ridx]
    nr = ridx.size
    n = nr + sel.size
    M = np.zeros((n, n))
    M[:nr, :nr] = mm.M_RR[np.ix_(ridx, ridx)]
    M[nr:, nr:] = np.diag(mm.generalized_mass[sel])
    K = np.zeros((n, n))
    K[nr:, nr:] = np.diag(omega**2 * mm.generalized_mass[sel])
    B = np.zeros((n, n))
    B[nr:, nr:] = np.diag(2 * zeta * omega * mm.generalized_mass[sel])
    return ModalBasis(np.hstack([PhiR, PhiE]), M, B, K, np.concatenate([np.zeros(nr), omega]),
                      np.concatenate([np.zeros(nr), zeta]), [RIGID_NAMES[i] for i in ridx] + names,
                      [f"rigid body {RIGID_WORDS[i]} (body axes, at the CG)" for i in ridx] + labels,
                      "free", symmetry, np.zeros(0, int), nr, np.asarray(mm.cg, float))
