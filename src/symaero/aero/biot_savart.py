"""Biot-Savart law for straight vortex filaments with Ramsey's desingularisation (2.2.17).

For a filament from ``A`` to ``B`` with unit circulation and a field point ``P``,
``r0 = B - A``, ``r1 = P - A``, ``r2 = P - B``::

    v = 1/(4 pi) (r1 x r2) / (|r1 x r2|^2 + delta^2 |r0|^2) * r0 . (r1/|r1| - r2/|r2|)

``delta`` is a cut-off length: an infinite line gives ``h / (2 pi (h^2 + delta^2))``.

Two implementations of the one formula:

* numpy-facing assembly (:func:`ring_normalwash`, :func:`ring_velocities`,
  :func:`segment_velocities`): a numba kernel, parallel over targets, that evaluates each
  distinct filament once and accumulates it straight into the (at most two) rings that
  share it, so no (targets x segments) intermediate is stored. Measured on the 2-core
  machine: about 19 M filament evaluations/s for the best vectorised numpy formulation,
  120+ M/s for this kernel (``benchmarks/bench_biot_savart.py``): numba earns its place.
* :func:`casadi_segment_function` - the same law as a ``casadi.Function`` of one target and
  one segment, to be ``map``-ped over targets inside symbolic models.

Compressibility (Prandtl-Glauert) enters through ``beta = sqrt(1 - M^2)``: coordinates are
evaluated with ``x / beta`` and the x-velocity divided by ``beta`` (the linear subsonic
potential equation ``beta^2 phi_xx + phi_yy + phi_zz = 0`` mapped onto Laplace's).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..geometry.vortex_rings import RingSegments

INV_4PI = 1.0 / (4.0 * np.pi)


def _kernels():
    """The numba kernels (:mod:`._biot_savart_kernels`), imported on first use: numba's import
    (0.3-0.6 s) is then paid only by runs that assemble or evaluate a lattice, not by a cached
    model's trim, linearisation or simulation."""
    from . import _biot_savart_kernels

    return _biot_savart_kernels


def induced_velocity(points: np.ndarray, segments: RingSegments, circulation: np.ndarray,
                     delta: float = 0.0, beta: float = 1.0) -> np.ndarray:
    """Velocity (NT, 3) induced at ``points`` by rings of given circulation.

    Evaluates the sum directly (segment circulations ``E Gamma``), without forming the
    influence matrix: O(NT x NS) work, O(NT) memory.
    """
    p = _as_points(points)
    g = np.ascontiguousarray(segments.incidence @ np.asarray(circulation, dtype=float).reshape(-1))
    v = segments.vertices
    out = np.zeros((p.shape[0], 3))
    if p.shape[0] and segments.n_segments:
        _kernels()._segments_velocity_sum(p, np.ascontiguousarray(v[segments.start]), np.ascontiguousarray(v[segments.end]),
                               g, float(delta) ** 2, float(beta), out)
    return out


def _ring_lists(segments: RingSegments) -> tuple[np.ndarray, np.ndarray]:
    """(NS, 2) ring indices (-1 = none) and signs of each segment, from the incidence."""
    inc = segments.incidence.tocsr()
    ns = inc.shape[0]
    counts = np.diff(inc.indptr)
    if counts.size and counts.max() > 2:
        raise ValueError("a segment is shared by more than two rings")
    ring = -np.ones((ns, 2), dtype=np.int64)
    sign = np.zeros((ns, 2))
    rows = np.repeat(np.arange(ns), counts)
    slot = np.arange(inc.indices.size) - inc.indptr[rows]
    ring[rows, slot] = inc.indices
    sign[rows, slot] = inc.data
    return ring, sign


def _as_points(points: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))


def ring_normalwash(points: np.ndarray, normals: np.ndarray, segments: RingSegments,
                    delta: float = 0.0, beta: float = 1.0) -> np.ndarray:
    """Influence matrix of rings on normal velocity: ``W[t, r] = v_r(P_t) . n_t`` (2.2.19).

    Parameters
    ----------
    points, normals
        (NT, 3) field points and unit normals.
    segments
        The rings as distinct segments with incidence (:func:`~symaero.geometry.vortex_rings.ring_segments`).
    delta
        Ramsey's cut-off length, m.
    beta
        Prandtl-Glauert factor ``sqrt(1 - M^2)``.

    Returns
    -------
    numpy.ndarray
        (NT, NR) normal velocity per unit ring circulation.
    """
    p = _as_points(points)
    n = _as_points(normals)
    ring, sign = _ring_lists(segments)
    v = segments.vertices
    out = np.zeros((p.shape[0], segments.n_rings))
    if p.shape[0] and segments.n_segments:
        _kernels()._rings_normalwash(p, n, np.ascontiguousarray(v[segments.start]), np.ascontiguousarray(v[segments.end]),
                          ring, sign, float(delta) ** 2, float(beta), out)
    return out


def ring_velocities(points: np.ndarray, segments: RingSegments, delta: float = 0.0, beta: float = 1.0) -> np.ndarray:
    """Velocity induced at ``points`` per unit ring circulation.

    Returns
    -------
    numpy.ndarray
        (3, NT, NR): component, target, ring.
    """
    p = _as_points(points)
    ring, sign = _ring_lists(segments)
    v = segments.vertices
    out = np.zeros((3, p.shape[0], segments.n_rings))
    if p.shape[0] and segments.n_segments:
        _kernels()._rings_velocity(p, np.ascontiguousarray(v[segments.start]), np.ascontiguousarray(v[segments.end]),
                        ring, sign, float(delta) ** 2, float(beta), out)
    return out


def segment_velocities(points: np.ndarray, vertices: np.ndarray, start: np.ndarray, end: np.ndarray,
                       delta: float = 0.0, beta: float = 1.0) -> np.ndarray:
    """Velocity induced at ``points`` by each unit-circulation segment ``vertices[start] -> vertices[end]``.

    Returns
    -------
    numpy.ndarray
        (3, NT, NS).
    """
    ns = len(start)
    segs = RingSegments(np.asarray(vertices, dtype=float), np.asarray(start), np.asarray(end),
                        sp.identity(ns, format="csr"))
    return ring_velocities(points, segs, delta, beta)


def casadi_segment_function(delta: float = 0.0, beta: float = 1.0) -> ca.Function:
    """The Biot-Savart law of one unit segment as a CasADi function.

    ``biot_savart(p[3], a[3], b[3]) -> v[3]``; map it over targets with ``f.map(n)``
    (columns are targets). Same formula and conventions as the numba kernel; the
    ``1e-300`` guards keep it finite on a filament's end points.
    """
    p = ca.MX.sym("p", 3)
    a = ca.MX.sym("a", 3)
    b = ca.MX.sym("b", 3)
    s = ca.DM([1.0 / beta, 1.0, 1.0])
    ps, as_, bs = p * s, a * s, b * s
    r0 = bs - as_
    r1 = ps - as_
    r2 = ps - bs
    c = ca.cross(r1, r2)
    n1 = ca.sqrt(ca.dot(r1, r1) + 1e-300)
    n2 = ca.sqrt(ca.dot(r2, r2) + 1e-300)
    den = ca.dot(c, c) + delta**2 * ca.dot(r0, r0) + 1e-300
    fac = ca.dot(r0, r1 / n1 - r2 / n2) * INV_4PI / den
    v = c * fac * s
    return ca.Function("biot_savart", [p, a, b], [v], ["p", "a", "b"], ["v"])
