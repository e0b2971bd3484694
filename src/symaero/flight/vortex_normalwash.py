"""Panel normalwash of line-vortex fields and its exact tangents by a compiled kernel (seed 5.1.1-5.1.3, 5.5).

:func:`.disturbance_fields.panel_normalwash` of a field made of line vortices (:class:`.VortexPair`,
:class:`.LineVortex`, their sums) with a Lamb-Oseen or Burnham-Hallock profile, written out in closed
form for one panel and evaluated by a numba kernel over the panels, together with its forward
derivatives in ``n_d`` directions of the rigid-body state and of the field parameters. For one vortex
(``Gamma``, peak radius ``r_p(t)``, axis point ``r_0`` and direction ``e``) at the earth position
``r_E = r_G + T^T p_B`` moving with ``r_E_dot = T^T (V_B + omega_B x p_B)``:

``c = e x (r_E - r_0)``, ``x = |c|^2 / r_p^2``, ``k = Gamma F(x) / (2 pi r_p^2)``, ``v_E = k c``,

``v_E_dot = k_dot c + k (e x r_E_dot)``, ``k_dot = Gamma' F'(x) x_dot + Gamma'_dot F``, ``Gamma' = Gamma/(2 pi r_p^2)``,
``x_dot = 2 c . (e x r_E_dot) / r_p^2 - 2 x r_p_dot / r_p``, ``Gamma'_dot = -2 Gamma' r_p_dot / r_p``

(the rate along the moving point plus the ageing of the core, exactly what the field's
``velocity_rate`` differentiates), ``w_n = (T^T n_B) . v_E`` and
``w_n_dot = (T^T n_B) . v_E_dot + (T^T (omega_B x n_B)) . v_E``. ``F`` is the profile factor of
:class:`.LambOseen` (``x0 g(x0 x)``, ``g(y) = (1 - exp(-y))/y`` with the same 4-term series below
``y = 1e-4``; ``g' = (exp(-y) - g)/y``, ``g'' = (-exp(-y) - 2 g')/y`` from ``y g = 1 - exp(-y)``) or of
:class:`.BurnhamHallock` (``1/(1 + x)``). The tangents are the chain rule of these lines (``F'``,
``F''`` of the same branch), so the kernel returns the field's values and the exact derivatives of the
same function, at a few multiply-adds per panel and direction: the partials are shared by the
directions, where a graph's forward mode repeats every elementwise operation of the 430-panel
vectors once per direction.

The vortex parameters (``Gamma, r_p, dr_p/dt, r_0, e``) of the parameter symbols ``p`` and time, the
attitude matrix ``T_BG(Theta)`` and their tangents come from a small CasADi ``SX`` function per
evaluation; a field the kernel does not know gives ``None`` from :meth:`VortexNormalwash.of` (callers
keep the graph of :func:`.disturbance_fields.panel_normalwash`).
"""

from __future__ import annotations

from typing import Any, Callable

import casadi as ca
import numpy as np

from .disturbance_fields import (LAMB_OSEEN_X0, _SERIES_LIMIT, BurnhamHallock, FieldSum, LambOseen, LineVortex,
                                 VortexPair, _CasadiOps, _core_radius, axis_direction)
from .rigid_body import T_BG


def _kernels():
    """The numba kernel (:mod:`._vortex_kernels`), imported on first use (numba's import costs 0.3-0.6 s)."""
    from . import _vortex_kernels

    return _vortex_kernels


def line_vortices(field: Any) -> list[LineVortex] | None:
    """The line vortices a field is the sum of, or None if it has any other part or profile."""
    if isinstance(field, VortexPair):
        parts = list(field.vortices)
    elif isinstance(field, LineVortex):
        parts = [field]
    elif isinstance(field, FieldSum):
        parts = []
        for f in field.fields:
            sub = line_vortices(f)
            if sub is None:
                return None
            parts += sub
    else:
        return None
    if not all(type(v.profile) in (LambOseen, BurnhamHallock) for v in parts):
        return None
    return parts


class VortexNormalwash:
    """``(w_n, w_n_dot)`` of a line-vortex field at body-fixed panels, with tangents (module docstring).

    Build with :meth:`of`; :meth:`__call__` evaluates it.
    """

    def __init__(self, shared: ca.Function, kinds: np.ndarray, points_body: np.ndarray, normals_body: np.ndarray,
                 n_p: int) -> None:
        self.shared = shared
        self.kinds = kinds
        self.pB = np.ascontiguousarray(np.asarray(points_body, float).T)  # (3, nw): rows x, y, z
        self.nB = np.ascontiguousarray(np.asarray(normals_body, float).T)
        self.n_p = n_p
        self.nw = self.pB.shape[1]
        self.nv = kinds.size
        self._kernel = _kernels().panel_normalwash_tangent
        nw = self.nw
        self._work = (np.empty((12, nw)), np.empty((6, nw)), np.empty((self.nv, _kernels()._NS, nw)), np.empty((12, nw)))
        self._none = (np.zeros((3, 3, 0)), np.zeros((9, self.nv, 0)), np.zeros((3, 0)), np.zeros((3, 0)), np.zeros((3, 0)))
        # zero-copy evaluation of the shared function (a call with numpy arguments costs ~50 us)
        self._in = [np.zeros(shared.size_in(i), order="F") for i in range(shared.n_in())]
        self._out = [np.zeros(shared.size_out(i), order="F") for i in range(shared.n_out())]
        self._buf, self._eval = shared.buffer()
        for i, a in enumerate(self._in):
            self._buf.set_arg(i, memoryview(a.reshape(-1, order="F")))
        for i, a in enumerate(self._out):
            self._buf.set_res(i, memoryview(a.reshape(-1, order="F")))

    @classmethod
    def of(cls, field: Callable[[Any], Any], n_p: int, points_body: np.ndarray,
           normals_body: np.ndarray) -> "VortexNormalwash | None":
        """From ``field(p)`` (a field built from a symbol vector ``p`` of length ``n_p``); None if the
        field is not a sum of line vortices with a known profile."""
        for sym in (ca.SX, ca.MX):
            p = sym.sym("p", n_p)
            try:
                vort = line_vortices(field(p))
            except Exception:  # a factory written for MX symbols only
                continue
            if vort is None:
                return None
            t = sym.sym("t")
            th = sym.sym("Theta", 3)
            dth = sym.sym("dTheta", 3, n_p)
            rows = []
            for v in vort:
                rp = _core_radius(v.core, t, _CasadiOps)
                e = axis_direction(v.azimuth, v.elevation, _CasadiOps)
                vals = [v.circulation, rp, ca.jacobian(sym(rp), t), *v.point, *e]
                rows.append(ca.vertcat(*[sym(c) if not isinstance(c, sym) else c for c in vals]))
            prm = ca.horzcat(*rows)  # (9, nv)
            R = T_BG(th[0], th[1], th[2])
            dR = ca.horzcat(*[ca.jtimes(R, th, dth[:, j]) for j in range(n_p)]) if n_p else sym(3, 0)
            dprm = ca.jacobian(ca.vec(prm), p) if n_p else sym(9 * len(vort), 0)
            shared = ca.Function("vortex_shared", [th, dth, p, t], [ca.densify(o) for o in (R, dR, prm, dprm)])
            kinds = np.array([_kernels().BURNHAM_HALLOCK if isinstance(v.profile, BurnhamHallock)
                              else _kernels().LAMB_OSEEN for v in vort], np.int64)
            return cls(shared, kinds, points_body, normals_body, n_p)
        return None

    def __call__(self, r_G: np.ndarray, Theta: np.ndarray, V_B: np.ndarray, omega_B: np.ndarray, t: float,
                 p: np.ndarray, d_state: tuple[np.ndarray, ...] | None = None) -> tuple[np.ndarray, ...]:
        """``(w_n, w_n_dot)``, each (nw, 1 + n_d): the values in column 0 and, with ``d_state = (dr_G,
        dTheta, dV_B, domega_B)`` (each (3, n_p): the state's tangents; the ``p`` seeds are the identity),
        their tangents in the ``n_d = n_p`` columns after it (``n_d = 0`` without)."""
        n_p = self.n_p
        nd = n_p if d_state is not None else 0
        a = self._in
        a[0][:, 0] = Theta
        if d_state is not None:
            a[1][...] = d_state[1]
        a[2][:, 0] = p
        a[3][...] = t
        self._eval()
        R, dR, prm, dprm = self._out
        nv = self.nv
        if nd:
            dRk = dR.reshape(3, 3, nd, order="F")
            dP = dprm.reshape(9, nv, nd, order="F")
            drG, dV, dom = d_state[0], d_state[2], d_state[3]
        else:
            dRk, dP, drG, dV, dom = self._none
        wn = np.empty((1 + nd, self.nw))
        wnd = np.empty((1 + nd, self.nw))
        c = np.ascontiguousarray  # (one layout of every argument: one compiled specialisation)
        self._kernel(self.pB, self.nB, c(r_G), c(V_B), c(omega_B), c(R), c(dRk), c(drG), c(dV), c(dom), c(prm), c(dP),
                     self.kinds, LAMB_OSEEN_X0, _SERIES_LIMIT, wn, wnd, *self._work)
        return wn.T, wnd.T


__all__ = ["VortexNormalwash", "line_vortices"]
