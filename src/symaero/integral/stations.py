"""The aircraft's tables on the structure: engines, accelerometers, loads monitor stations.

Read from the model file's ``[[engine]]``, ``[[accelerometer]]`` and ``[[monitor]]`` tables (and the
MONPNT1 stations of a Nastran-format model) and placed on the ``g``-set nodes of the structure,
with the nodal load maps of thrust and of the drag polar that let both enter the force
summation (3.4.3) of the integral model (:mod:`.model`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..aero.flow import BODY_TO_GEOMETRY
from ..errors import ModelError
from ..flight.loads import MonitorStation
from ..flight.rigid_body import Engine
from ..model.definition import Model
from ..structure.stick import StructuralModel
from .layouts import SIX_DOF, node_rows


def engines_of(model: Model, cg: np.ndarray) -> list[Engine]:
    """Engines of the ``[[engine]]`` tables, positions relative to the CG in body axes."""
    out = []
    for e in model.extra.get("engine", []):
        pos = np.asarray(e["position"], float)
        d = np.asarray(e["direction"], float)
        items = [(e["name"], pos, d)]
        if e["symmetric"]:
            items.append((e["name"] + "_port", pos * [1, -1, 1], d * [1, -1, 1]))
        for name, p, dd in items:
            out.append(Engine(name, tuple(BODY_TO_GEOMETRY @ (p - cg)), tuple(BODY_TO_GEOMETRY @ dd)))
    return out


def accelerometers_of(model: Model, nodes: np.ndarray, cg: np.ndarray) -> list[tuple[str, np.ndarray, int]]:
    """``(name, position relative to the CG in body axes, nearest g-set node)`` of the
    ``[[accelerometer]]`` tables."""
    out = []
    for a in model.extra.get("accelerometer", []):
        p = np.asarray(a["position"], float)
        k = int(np.argmin(np.linalg.norm(nodes - p, axis=1)))
        out.append((a["name"], BODY_TO_GEOMETRY @ (p - cg), k))
    return out


def monitor_stations(model: Model, structure: StructuralModel, cg: np.ndarray) -> list[MonitorStation]:
    """Loads monitor stations of the ``[[monitor]]`` tables on the ``g``-set nodes.

    Local load axes (Fig. 5.6): x along the beam towards the summed side, z normal to it
    (geometry +z, or +y on a beam running along z), y = z x x.
    """
    nodes = structure.g_positions
    beams = structure.node_beam()[structure.g_nodes]
    out = []
    ax = {"x": 0, "y": 1, "z": 2}
    for ti, m in enumerate(model.extra.get("monitor", [])):
        sel = beams == m["beam"]
        if not np.any(sel):
            raise ModelError(model.path, f"monitor[{ti}]", "beam", f"no structural beam named '{m['beam']}'")
        k = ax[m["coordinate"]]
        halves = [1.0, -1.0] if m["both_sides"] else [1.0]
        for sgn in halves:
            for s in m["stations"]:
                st = sgn * s
                side = m["side"]
                if side == "auto":
                    side = ("forward" if st < cg[0] else "aft") if k == 0 else "outboard"
                c = nodes[:, k]
                if side == "forward":
                    outb = sel & (c < st)
                    e_x = np.array([-1.0, 0, 0])
                elif side == "aft":
                    outb = sel & (c > st)
                    e_x = np.array([1.0, 0, 0])
                else:
                    outb = sel & (sgn * c > s) if k == 1 else sel & (c > st)
                    e_x = np.zeros(3)
                    e_x[k] = sgn
                if not np.any(outb):
                    raise ModelError(model.path, f"monitor[{ti}]", "stations", f"no '{m['beam']}' node beyond station {st} m")
                # station point on the beam axis: interpolate the beam nodes at the station coordinate
                bn = nodes[sel]
                o = np.argsort(bn[:, k])
                half = bn[o]
                if k == 1:
                    half = half[np.sign(half[:, 1]) == sgn] if np.any(np.sign(half[:, 1]) == sgn) else half
                pt = np.array([np.interp(st, half[:, k], half[:, i]) for i in range(3)])
                pt[k] = st
                n_ref = np.array([0.0, 1.0, 0.0]) if k == 2 else np.array([0.0, 0.0, 1.0])
                e_z = n_ref - (n_ref @ e_x) * e_x
                e_z /= np.linalg.norm(e_z)
                # port stations of a mirrored beam: the mirror image of the starboard frame (left-
                # handed; moments resolved as pseudo-vectors, :meth:`MonitorStation.matrix`), so a
                # symmetric load gives equal loads on both sides, up-bending positive on each
                e_y = np.cross(e_z, e_x) if sgn > 0 else np.cross(e_x, e_z)
                name = f"{m['beam']}_{m['coordinate']}{st:g}".replace(".", "p").replace("-", "m")
                out.append(MonitorStation(name, tuple(pt), np.vstack([e_x, e_y, e_z]), tuple(np.flatnonzero(outb))))
    if model.extra.get("nastran") is not None:  # MONPNT1 stations of a Nastran-format model
        from ..nastran.model import nastran_stations
        out += nastran_stations(model, structure)
    return out


def thrust_nodal_matrix(nodes: np.ndarray, cg: np.ndarray, engines: list[Engine]) -> np.ndarray:
    """(6NG, n_engines) nodal loads per unit thrust: force at the nearest structural node plus
    the moment of its offset (geometry frame), so thrust enters the force summation (3.4.3)."""
    out = np.zeros((SIX_DOF.size * nodes.shape[0], len(engines)))
    D = BODY_TO_GEOMETRY
    for j, e in enumerate(engines):
        p = cg + D @ np.asarray(e.position)
        d = D @ e.unit()
        k = int(np.argmin(np.linalg.norm(nodes - p, axis=1)))
        out[node_rows(k, "translation"), j] = d
        out[node_rows(k, "rotation"), j] = np.cross(p - nodes[k], d)
    return out


def drag_nodal_matrix(G: sp.spmatrix, area: np.ndarray) -> np.ndarray:
    """(6NG, 3) nodal loads per unit drag force (geometry axes): the force shared by all panels in
    proportion to their area, at the panel centres, through the spline ``G_Ag^T``."""
    share = np.zeros((area.size, SIX_DOF.size, 3))
    share[:, SIX_DOF["translation"], :] = (area / area.sum())[:, None, None] * np.eye(3)[None]
    return np.asarray(G.T @ share.reshape(-1, 3))


__all__ = ["engines_of", "accelerometers_of", "monitor_stations", "thrust_nodal_matrix", "drag_nodal_matrix"]
