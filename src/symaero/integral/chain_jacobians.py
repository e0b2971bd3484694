"""Exact jacobians of the whole integral model from its small partitioned graph (chain rule).

The lag states ``x_A`` and the disturbance inputs ``w = {w_n; w_n_dot}`` enter the integral
model (:mod:`.model`, incremental RFA form 2.2.55 with the exact speed scaling of
:mod:`.flight_point`) only through

* the nodal lag and gust loads per unit dynamic pressure
  ``L = (D x_A + A0G w_n) / s + A1G w_n_dot / s^2`` (``s = |V_B| / V0``), the input ``L`` of the
  partitioned graph :attr:`~.model.IntegralModel.core_lag` ``g(x_s, u, L, p) -> (x_s', y, etaddot)``;
* the lag system itself, ``x_A' = s (R x_A + E1 etadot) + E2 etaddot + E1G w_n_dot``.

So the jacobian of the complete model with respect to ``(x, u, w)`` is the jacobian ``J_g`` of
the partitioned graph with respect to ``(x_s, u, L)`` (a few hundred rows and columns) chained
with these constant matrices:

``d(.)/dx_A = J_gL D / s``, ``d(.)/dw_n = J_gL A0G / s``, ``d(.)/dw_n_dot = J_gL A1G / s^2``,
``d(.)/dV_B += J_gL dL/ds ds/dV_B``, and the lag rows
``d x_A' = s R dx_A + s E1 detadot + E2 d etaddot + E1G dw_n_dot + (R x_A + E1 etadot) ds``.

This is the same derivative as automatic differentiation of the whole graph (tests: equal to
the AD jacobian to round-off, off trim too), at a fraction of the cost. ``J_g`` is formed at run
time by forward sweeps of the partitioned graph inlined (:data:`DIRECTIONS` seeds a sweep; about
30 sweeps on the generic transport, 0.4 s in all, bit for bit the AD jacobian Function's values),
so nothing is stored: a stored jacobian Function is large (MX AD builds one sub-graph per
direction: 66 MB of serialised text for ``J_g``, 89-130 MB for the whole graph's linearisation
jacobian) and takes longer to load than these sweeps take. On the generic transport the whole
graph's AD linearisation cost 1.6 s to evaluate plus 1 s to load, and the disturbance jacobian by
AD another 8 s.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from . import flight_point as fp
from .graphs import LAG_OUTPUTS
from .model import IntegralModel

#: forward directions per sweep of :func:`partitioned_jacobian` (16-64 cost the same to within 10 %)
DIRECTIONS = 32

_SWEEPS: "weakref.WeakKeyDictionary[IntegralModel, tuple]" = weakref.WeakKeyDictionary()


def partitioned_jacobian(model: IntegralModel, xs: np.ndarray, u: np.ndarray, L: np.ndarray,
                         p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(J_xs, J_u, J_L, J_p)``: the jacobians of ``{x_s'; y; etaddot}`` of
    :attr:`~.model.IntegralModel.core_lag` with respect to ``x_s``, ``u``, ``L`` and ``p`` at a point, by
    forward sweeps of the inlined graph with unit seeds (exact; the sweep Function is made once
    per model, 0.1 s)."""
    m = model
    if m not in _SWEEPS:
        nS = m.state.size - m.nA
        xs_, u_ = ca.MX.sym("x_s", nS), ca.MX.sym("u", m.inputs.size)
        L_, p_ = ca.MX.sym("L", m.Phi_R.shape[0]), ca.MX.sym("p", m.parameters.size)
        ex = dict(zip(LAG_OUTPUTS, m.core_lag.call([xs_, u_, L_, p_], True)))  # inlined: y_other, L_g pruned
        g = ca.Function("partitioned_g", [xs_, u_, L_, p_], [ex["xdot"], ex["y"], ex["etadd"]])
        _SWEEPS[m] = (g, g.forward(DIRECTIONS))
    g, F = _SWEEPS[m]
    args = [np.asarray(v, float).ravel() for v in (xs, u, L, p)]
    nominal = g(*args)
    sizes = [a.size for a in args]
    n = sum(sizes)
    cols = []
    for c0 in range(0, n, DIRECTIONS):
        k = min(DIRECTIONS, n - c0)
        S = np.zeros((n, DIRECTIONS))
        S[c0 + np.arange(k), np.arange(k)] = 1.0
        seeds = np.split(S, np.cumsum(sizes)[:-1])
        r = F(*args, *nominal, *seeds)
        cols.append(np.vstack([np.asarray(r[i]) for i in range(3)])[:, :k])
    return tuple(np.split(np.hstack(cols), np.cumsum(sizes)[:-1], axis=1))


@dataclass
class ModelJacobians:
    """``xdot`` and ``y`` of the integral model differentiated at a point: ``A = dxdot/dx``,
    ``B = dxdot/du``, ``Bw = dxdot/dw``, ``Bp = dxdot/dp`` and ``Cx = dy/dx``, ``Du = dy/du``,
    ``Dw = dy/dw``, ``Dp = dy/dp`` (``y``: the model's outputs :attr:`~.model.IntegralModel.outputs`;
    ``p``: the graph parameters, which enter the partitioned graph only)."""

    A: np.ndarray
    B: np.ndarray
    Bw: np.ndarray
    Cx: np.ndarray
    Du: np.ndarray
    Dw: np.ndarray
    Bp: np.ndarray
    Dp: np.ndarray


def model_jacobians(model: IntegralModel, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None,
                    p: np.ndarray | None = None) -> ModelJacobians:
    """The exact jacobians of :attr:`~.model.IntegralModel.parametric` at ``(x, u, w, p)``
    (``w`` default still air, ``p`` the model's parameter values) by the chain rule of the
    module docstring."""
    m = model
    x = np.asarray(x, float).ravel()
    u = np.asarray(u, float).ravel()
    w = m.zero_disturbance() if w is None else np.asarray(w, float).ravel()
    p = np.asarray(m.parameter_defaults if p is None else p, float)
    nA, nx, nu, nw2 = m.nA, m.state.size, m.inputs.size, m.disturbance.size
    nS = nx - nA
    nw = nw2 // 2
    rf = m.rfa
    xs, xA = x[:nS], x[nS:]
    wn, wd = w[:nw], w[nw:]
    ivb = np.arange(nx)[m.state["V_B"]]
    VB = xs[ivb]
    V = float(np.linalg.norm(VB))
    V0 = float(m.speed)
    s = float(fp.speed_ratio(V, V0))
    ds_dVB = VB / (V * V0)  # ds/dV_B

    def sc(name: str) -> float:
        return float(fp.scale(name, s))

    def dsc(name: str) -> float:  # d s^k / ds
        k = fp.SPEED_POWER[name]
        return float(k * s ** (k - 1)) if k else 0.0

    A0G, A1G = np.asarray(rf.A0G), np.asarray(rf.A1G)
    D = np.asarray(rf.D) if nA else np.zeros((A0G.shape[0], 0))
    L = sc("A0G") * (A0G @ wn) + sc("A1G") * (A1G @ wd)
    dL_ds = dsc("A0G") * (A0G @ wn) + dsc("A1G") * (A1G @ wd)
    if nA:
        L = L + sc("D") * (D @ xA)
        dL_ds = dL_ds + dsc("D") * (D @ xA)
    Jxs, Ju, JL, Jp = partitioned_jacobian(m, xs, u, L, p)
    ny = m.outputs.size
    # rows of g: x_s' (nS), y (ny), etaddot (the rest)
    Jx = np.zeros((Jxs.shape[0], nx))
    Jx[:, :nS] = Jxs
    Jx[:, ivb] += np.outer(JL @ dL_ds, ds_dVB)
    if nA:
        Jx[:, nS:] = sc("D") * (JL @ D)
    Jw = np.hstack([sc("A0G") * (JL @ A0G), sc("A1G") * (JL @ A1G)])
    A = np.zeros((nx, nx))
    B = np.zeros((nx, nu))
    Bw = np.zeros((nx, nw2))
    Bp = np.zeros((nx, p.size))
    A[:nS], B[:nS], Bw[:nS], Bp[:nS] = Jx[:nS], Ju[:nS], Jw[:nS], Jp[:nS]
    if nA:
        R = rf.R.toarray() if sp.issparse(rf.R) else np.asarray(rf.R)
        flexible = m.nE > 0 and m.options.structure == "flexible"
        lag = A[nS:]
        lag[:, nS:] += sc("R") * R
        drdot_ds = dsc("R") * (R @ xA)
        Bw[nS:, nw:] += np.asarray(rf.E1G)
        if flexible:
            nE = m.nE
            E1, E2 = np.asarray(rf.E1)[:, :nE], np.asarray(rf.E2)[:, :nE]
            ied = np.arange(nx)[m.state["eta_dot"]]
            ed = x[ied]
            lag[:, ied] += sc("E1") * E1
            drdot_ds = drdot_ds + dsc("E1") * (E1 @ ed)
            r = slice(nS + ny, nS + ny + nE)  # etaddot rows of g
            lag += sc("E2") * (E2 @ Jx[r])  # (E2 is speed free: power 0, no ds term)
            B[nS:] += sc("E2") * (E2 @ Ju[r])
            Bw[nS:] += sc("E2") * (E2 @ Jw[r])
            Bp[nS:] += sc("E2") * (E2 @ Jp[r])
        lag[:, ivb] += np.outer(drdot_ds, ds_dVB)
    ry = slice(nS, nS + ny)
    return ModelJacobians(A, B, Bw, Jx[ry], Ju[ry], Jw[ry], Bp, Jp[ry])


__all__ = ["DIRECTIONS", "ModelJacobians", "model_jacobians", "partitioned_jacobian"]
