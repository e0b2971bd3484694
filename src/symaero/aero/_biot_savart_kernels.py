"""Numba kernels of the Biot-Savart law (:mod:`.biot_savart` imports this module on first use).

``_segment`` is the velocity of one straight vortex segment with Vatistas/Rankine-type core
``delta2`` (see :mod:`.biot_savart` for the law and the Prandtl-Glauert mapping); the others sum it
over segments for every target, in parallel over targets.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .biot_savart import INV_4PI


@nb.njit(inline="always", cache=True)
def _segment(px, py, pz, ax, ay, az, bx, by, bz, delta2):  # pragma: no cover - compiled
    r1x = px - ax
    r1y = py - ay
    r1z = pz - az
    r2x = px - bx
    r2y = py - by
    r2z = pz - bz
    cx = r1y * r2z - r1z * r2y
    cy = r1z * r2x - r1x * r2z
    cz = r1x * r2y - r1y * r2x
    r0x = bx - ax
    r0y = by - ay
    r0z = bz - az
    n1 = np.sqrt(r1x * r1x + r1y * r1y + r1z * r1z)
    n2 = np.sqrt(r2x * r2x + r2y * r2y + r2z * r2z)
    den = cx * cx + cy * cy + cz * cz + delta2 * (r0x * r0x + r0y * r0y + r0z * r0z)
    if den <= 0.0 or n1 == 0.0 or n2 == 0.0:
        return 0.0, 0.0, 0.0
    f = INV_4PI * ((r0x * r1x + r0y * r1y + r0z * r1z) / n1 - (r0x * r2x + r0y * r2y + r0z * r2z) / n2) / den
    return cx * f, cy * f, cz * f


@nb.njit(parallel=True, cache=True)
def _rings_normalwash(p, n, va, vb, ring, sign, delta2, beta, out):  # pragma: no cover - compiled
    nt = p.shape[0]
    ns = va.shape[0]
    ib = 1.0 / beta
    for t in nb.prange(nt):
        px = p[t, 0] * ib
        py = p[t, 1]
        pz = p[t, 2]
        nx = n[t, 0] * ib
        ny = n[t, 1]
        nz = n[t, 2]
        for s in range(ns):
            ux, uy, uz = _segment(px, py, pz, va[s, 0] * ib, va[s, 1], va[s, 2], vb[s, 0] * ib, vb[s, 1], vb[s, 2], delta2)
            w = ux * nx + uy * ny + uz * nz
            for m in range(2):
                r = ring[s, m]
                if r >= 0:
                    out[t, r] += sign[s, m] * w


@nb.njit(parallel=True, cache=True)
def _rings_velocity(p, va, vb, ring, sign, delta2, beta, out):  # pragma: no cover - compiled
    nt = p.shape[0]
    ns = va.shape[0]
    ib = 1.0 / beta
    for t in nb.prange(nt):
        px = p[t, 0] * ib
        py = p[t, 1]
        pz = p[t, 2]
        for s in range(ns):
            ux, uy, uz = _segment(px, py, pz, va[s, 0] * ib, va[s, 1], va[s, 2], vb[s, 0] * ib, vb[s, 1], vb[s, 2], delta2)
            for m in range(2):
                r = ring[s, m]
                if r >= 0:
                    g = sign[s, m]
                    out[0, t, r] += g * ux * ib
                    out[1, t, r] += g * uy
                    out[2, t, r] += g * uz


@nb.njit(parallel=True, cache=True)
def _segments_velocity_sum(p, va, vb, g, delta2, beta, out):  # pragma: no cover - compiled
    nt = p.shape[0]
    ns = va.shape[0]
    ib = 1.0 / beta
    for t in nb.prange(nt):
        px = p[t, 0] * ib
        py = p[t, 1]
        pz = p[t, 2]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for s in range(ns):
            if g[s] == 0.0:
                continue
            ux, uy, uz = _segment(px, py, pz, va[s, 0] * ib, va[s, 1], va[s, 2], vb[s, 0] * ib, vb[s, 1], vb[s, 2], delta2)
            sx += g[s] * ux
            sy += g[s] * uy
            sz += g[s] * uz
        out[t, 0] = sx * ib
        out[t, 1] = sy
        out[t, 2] = sz
