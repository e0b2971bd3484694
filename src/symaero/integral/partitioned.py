"""The integral model split into its nonlinear rigid/elastic part and its linear lag system.

The UVLM lag states of the integral model (:mod:`.model`, incremental RFA form 2.2.55) obey a
linear system with constant matrices,

``x_A' = R x_A + E1 etadot + E2 etaddot + E1G wdot``,

and feed back into the nodal loads (per unit dynamic pressure) as ``D x_A``. The equations of
motion (3.3.7, 3.3.12) see those loads only through the generalised forces of the rigid and
elastic modes, ``z = Phi^T D x_A`` with ``Phi = [Phi_gR Phi_gE]`` (6 + nE numbers); the loads
at the monitor stations need the full ``D x_A`` but only where outputs are written. So

* the rigid/elastic part is a small CasADi Function ``f_s(x_s, z, u) -> (x_s', u_A)`` of the
  model's own expressions (``IntegralModel.lag_equations`` with ``L = Phi (Phi^T Phi)^-1 z``,
  which has ``Phi^T L = z`` exactly), ``u_A = {etadot; etaddot}`` the lag-system inputs;
* the lag system is advanced with numpy/scipy: ``R`` is a convection chain (two nonzeros per
  row: the ring and its upstream neighbour, ``R = (Phi_W - I) / dt`` of the Euler conversion)
  plus one dense row per wake column (the first wake row, fed by the bound circulation of
  the whole aircraft). ``R x_A`` is the sparse chain plus one dense product
  ``H x_A``, ``H = [Phi^T D; R_F]`` (``R_F`` the dense rows), which also gives ``z``;
* the gust enters the graph only in the nodal loads ``A0G w + A1G wdot``, additive with the
  lag loads, so it is passed in ``z`` (``Phi^T (A0G w + A1G wdot)``) and ``E1G wdot`` is added to
  ``x_A'``; both are batched matrix products over all stage times of an output interval
  (the input histories are known in advance);
* the speed scaling of the reduced-time lag system (:mod:`.flight_point`) is applied here in
  numpy with the same powers as in the graph: with ``s = |V_B| / V0`` of the stage state,
  ``z = (Phi^T D x_A + Phi^T A0G w) / s + Phi^T A1G wdot / s^2`` and
  ``x_A' = s (R x_A + E1 etadot) + E2 etaddot + E1G wdot`` (the matrices stay those of ``V0``).

:class:`WSolver` solves ``W v = b`` with ``W = I - gamma h J`` and ``J`` the *complete* jacobian of
the model at a reference state (rigid, elastic, lag and all couplings) without forming it:
``J = blockdiag(0, R_T) + U K V^T`` where ``R_T`` is the chain (triangular after ordering, so
its sparse LU has no fill), ``V^T x = {x_s; Phi^T D x_A; R_F x_A}`` and ``K`` holds the small
jacobian of ``f_s`` and an identity for the dense rows. The Woodbury identity leaves one
triangular solve with ``I - gamma h R_T``, one product with ``H``, one with a precomputed
``(nA, 2 nE + nF)`` matrix and a dense solve of the ``(nS + 6 + nE + nF)`` capacitance matrix.
The W matrix is therefore the same as a dense LU of the full ``I - gamma h J`` (no coupling
dropped, the linear stability of the one-piece method is kept) at the cost of a block-diagonal
one. With a reduced wake (dense ``R`` of a few hundred states) ``I - gamma h R`` is factorised
densely and there are no dense rows.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..flight.layout import SignalLayout
from .graphs import LAG_OUTPUTS
from .model import IntegralModel

#: a row of ``R`` with more nonzeros than this (and than 8 times the median) is a dense row
DENSE_ROW = 32


@dataclass
class LagForcing:
    """Known input histories at a set of times, in the form the partitioned right-hand side uses.

    ``u`` (nt, nu) controls and thrust; ``z_gust`` (nt, 2 nz) generalised gust loads per unit q
    at the reference speed, ``{Phi^T A0G w, Phi^T A1G wdot}`` (scaled by ``1/s`` and ``1/s^2`` in
    :meth:`PartitionedModel.rhs`); ``b_gust`` (nt, nA) or ``None`` (no gust rate in the
    interval): ``E1G wdot``.
    """

    u: np.ndarray
    z_gust: np.ndarray
    b_gust: np.ndarray | None


class PartitionedModel:
    """Rigid/elastic CasADi part and numpy lag system of an :class:`IntegralModel` (module docstring).

    Parameters
    ----------
    model
        The integral model. Its state is ``{x_s; x_A}`` with the lag states last.
    """

    _cache: "weakref.WeakKeyDictionary[IntegralModel, PartitionedModel]" = weakref.WeakKeyDictionary()

    @classmethod
    def of(cls, model: IntegralModel) -> "PartitionedModel":
        """The partitioned form of a model, built once per model object (its graphs take ~0.1 s)."""
        pm = cls._cache.get(model)
        if pm is None:
            pm = cls._cache[model] = cls(model)
        return pm

    def __init__(self, model: IntegralModel) -> None:
        self.model = m = model
        nA = m.nA
        self.nA = nA
        self.layouts = lay = m.layouts
        self.nS = nS = lay.structural.size
        rf = m.rfa
        Phi = np.hstack([m.Phi_R, m.Phi_E])
        self.nz = nz = Phi.shape[1]
        Qz = Phi @ np.linalg.inv(Phi.T @ Phi)  # Phi^T Qz = I: nodal loads with generalised forces z
        self.flexible = m.data.strategy.dynamic  # elastic modes with their dynamics in the state
        nE = m.nE if self.flexible else 0
        xs = lay.structural.symbol("x_s")
        z = ca.MX.sym("z", nz)
        u = lay.inputs.symbol("u")
        L = ca.MX.sym("L", Phi.shape[0])
        # one graph of the rigid/elastic part with the lag (and gust) loads as an input; ``nA = 0``
        # leaves the lag rows (products with R, E1, E2, E1G) out of it
        # the partitioned graph inlined (not called): f_s then holds only what x_s' and u_A need
        # (the outputs y are f_y's), 25 % less work at every stage; the same operations
        ex = dict(zip(LAG_OUTPUTS, m.core_lag.call([xs, u, L, ca.DM(m.parameter_defaults)], True)))
        sl = lay.structural.split(xs)
        uA = ca.vertcat(sl["eta_dot"], ex["etadd"]) if nE else ca.MX(0, 1)
        self.nuA = 2 * nE
        xs_dot = ex["xdot"]
        f_L = ca.Function("f_L", [xs, u, L], [xs_dot, uA])
        self.f_y = ca.Function("f_y", [xs, u, L], [ex["y"]], ["x_s", "u", "L"], ["y"])
        xs_dot_z, uA_z = f_L(xs, u, ca.mtimes(ca.DM(Qz), z))
        self.f_s = ca.Function("f_s", [xs, z, u], [xs_dot_z, uA_z], ["x_s", "z", "u"], ["xs_dot", "u_A"])
        # zero-copy evaluation (a Python call with numpy arguments costs ~50 us, the buffer ~1 us)
        self._io = [np.zeros(nS), np.zeros(nz), np.zeros(m.inputs.size), np.zeros(nS), np.zeros(2 * nE)]
        self._buf, self._eval = self.f_s.buffer()
        for k in range(3):
            self._buf.set_arg(k, memoryview(self._io[k]))
        for k in range(2):
            self._buf.set_res(k, memoryview(self._io[3 + k]))
        # d(x_s', u_A)/d(x_s, z) from the model's saved jacobian graph (d/dz = d/dL Qz)
        Jxs, JL = m.jacobians["lag"](xs, u, ca.mtimes(ca.DM(Qz), z), ca.DM(m.parameter_defaults))
        self.jac_s = ca.Function("jac_s", [xs, z, u], [ca.horzcat(Jxs, ca.mtimes(JL, ca.DM(Qz)))])
        self.Phi = Phi
        # gust: generalised (dynamics) and nodal (outputs) loads per unit q
        nw = m.n_surface
        self.nw = nw
        self._w, self._wd = lay.disturbance["w_gust"], lay.disturbance["w_gust_dot"]
        # generalised loads per unit q: z = Phi^T L (rigid-body rows, then the modes); the gust's
        # {Phi^T A0G w; Phi^T A1G wdot} (z_gust) and the rows of the jacobian of f_s (x_s', u_A)
        z_names = [f"z_{i}" for i in range(nz)]
        self.gust_load_layout = SignalLayout.from_blocks([("w", z_names), ("w_dot", [f"{n}_dot" for n in z_names])])
        self._zw, self._zwd = self.gust_load_layout["w"], self.gust_load_layout["w_dot"]
        self.small_rows = SignalLayout.from_blocks([("xs_dot", lay.structural.names), ("u_A", [f"u_A_{i}" for i in range(2 * nE)])])
        self.A0G, self.A1G = np.asarray(rf.A0G), np.asarray(rf.A1G)
        # (2 nz, 2 nw): {w; wdot} -> {Phi^T A0G w; Phi^T A1G wdot} (they scale differently with V)
        self.Cg = np.block([[Phi.T @ self.A0G, np.zeros((nz, nw))], [np.zeros((nz, nw)), Phi.T @ self.A1G]])
        self.V0 = float(m.speed)
        self._vb = lay.structural["V_B"]
        # columns of E = [E1 E2]: E1 scales with s, E2 not (flight_point.SPEED_POWER)
        self._e1 = np.concatenate([np.ones(nE), np.zeros(nE)]).astype(bool)
        if not nA:
            self.H = np.zeros((nz, 0))
            self.dense_rows = np.zeros(0, int)
            self._hz, self._hF = slice(0, nz), slice(nz, nz)
            return
        D = np.asarray(rf.D)
        self.D = D
        self.E1G = np.asarray(rf.E1G)
        self.E = np.hstack([np.asarray(rf.E1)[:, :nE], np.asarray(rf.E2)[:, :nE]]) if nE else np.zeros((nA, 0))
        R = rf.R
        if sp.issparse(R) and R.nnz < 0.2 * nA * nA:
            R = sp.csr_matrix(R)
            cnt = np.diff(R.indptr)
            dense = np.flatnonzero(cnt > max(DENSE_ROW, 8 * np.median(cnt)))
            keep = np.ones(nA)
            keep[dense] = 0.0
            self.R_T = sp.csr_matrix(sp.diags(keep) @ R)  # chain part (dense rows removed)
            self.R_T.eliminate_zeros()
            self.R_F = R[dense].toarray()
            self.R_dense = None
        else:
            dense = np.zeros(0, int)
            self.R_T = None
            self.R_F = np.zeros((0, nA))
            self.R_dense = np.asarray(R.toarray() if sp.issparse(R) else R, float)
        self.dense_rows = dense
        self.H = np.vstack([Phi.T @ D, self.R_F])  # (nz + nF, nA): z and the dense rows of R x_A
        self._hz, self._hF = slice(0, nz), slice(nz, nz + dense.size)  # (rows of H x_A)

    def speed_ratio(self, xs: np.ndarray) -> float:
        """``s = |V_B| / V0`` of a state (:func:`.flight_point.speed_ratio`)."""
        return float(np.linalg.norm(xs[self._vb])) / self.V0

    def scaled_E(self, s: float) -> np.ndarray:
        """``[s E1, E2]`` (the lag-system input matrix at the speed ratio ``s``)."""
        return self.E * np.where(self._e1, s, 1.0)[None, :] if self.nuA else self.E

    # -- atmospheric fields ----------------------------------------------------------------------
    def field_forcing(self, field) -> ca.Function:
        """``g(x_s, t) -> (z_gust, wdot)`` of an atmospheric field that depends on the aircraft's
        position and attitude (:meth:`IntegralModel.field_disturbance`): the generalised gust
        loads per unit q at the reference speed ``{Phi^T A0G w, Phi^T A1G wdot}`` and the panel
        rates ``wdot`` (for ``E1G wdot``).
        The W matrix keeps the still-air jacobian (a W-method's order holds for any ``W``)."""
        m = self.model
        xs = self.layouts.structural.symbol("x_s")
        t = ca.MX.sym("t")
        w = m.field_disturbance(field, ca.vertcat(xs, ca.DM.zeros(self.nA)), t)
        zg = ca.mtimes(ca.DM(self.Cg), w)
        return ca.Function("field_forcing", [xs, t], [zg, w[self._wd], w], ["x_s", "t"], ["z_gust", "wdot", "w"])

    # -- inputs --------------------------------------------------------------------------------
    def forcing(self, u: np.ndarray, w: np.ndarray, rates: bool = True) -> LagForcing:
        """:class:`LagForcing` of input histories ``u`` (nt, nu) and ``w`` (nt, 2 nw) = {w, wdot}
        (``rates = False``: leave ``E1G wdot`` to the caller, e.g. :class:`~.simulate.GustRate`)."""
        u = np.atleast_2d(u)
        w = np.atleast_2d(w)
        zg = w @ self.Cg.T
        wd = w[:, self._wd]
        bg = None
        if rates and self.nA and np.any(wd):
            cols = np.flatnonzero(np.any(wd != 0.0, axis=0))  # panels the gust has reached
            bg = wd[:, cols] @ self.E1G[:, cols].T
        return LagForcing(u, zg, bg)

    # -- right-hand side -----------------------------------------------------------------------
    def rhs(self, xs: np.ndarray, xA: np.ndarray, u: np.ndarray, z_gust: np.ndarray, b_gust,
            hx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(x_s', x_A')``: the model's ``xdot`` split at the lag states (exact, no approximation).

        ``hx``: ``H x_A`` if known (an integrator can carry it along, :meth:`WSolver.solve`)."""
        s = self.speed_ratio(xs)
        if self.nA:
            if hx is None:
                hx = self.H @ xA
            z = (hx[self._hz] + z_gust[self._zw]) / s + z_gust[self._zwd] / (s * s)
        else:
            z = z_gust[self._zw] / s + z_gust[self._zwd] / (s * s)
        io = self._io
        io[0][:], io[1][:], io[2][:] = xs, z, u
        self._eval()
        xsd, uA = io[3].copy(), io[4]
        if not self.nA:
            return xsd, xA
        if self.R_dense is not None:
            xAd = self.R_dense @ xA
        else:
            xAd = self.R_T @ xA
            xAd[self.dense_rows] += hx[self._hF]
        if self.nuA:
            xAd += self.E[:, self._e1] @ uA[self._e1]
        xAd *= s
        if self.nuA:
            xAd += self.E[:, ~self._e1] @ uA[~self._e1]
        if b_gust is not None:
            xAd += b_gust
        return xsd, xAd

    def w_solver(self, gh: float, xs: np.ndarray, u: np.ndarray) -> "WSolver":
        """:class:`WSolver` for ``gamma h = gh`` with the jacobian at ``(xs, u)`` (``z = 0``: a trim
        point), kept for the next simulation from the same point with the same step."""
        key = (round(float(gh), 15), np.asarray(xs, float).tobytes(), np.asarray(u, float).tobytes())
        cache = self.__dict__.setdefault("_w_cache", {})
        if key not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[key] = WSolver(self, gh, *self.jacobian_blocks(xs, u), s_ref=self.speed_ratio(xs))
        return cache[key]

    def jacobian_blocks(self, xs: np.ndarray, u: np.ndarray, z: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``d(x_s', u_A) / d(x_s, z)`` of the small part at a state (``z`` default zero)."""
        z = np.zeros(self.nz) if z is None else z
        J = np.asarray(self.jac_s(xs, z, u))
        return J[self.small_rows["xs_dot"]], J[self.small_rows["u_A"]]

    def outputs(self, XS: np.ndarray, XA: np.ndarray, U: np.ndarray, Wg: np.ndarray) -> np.ndarray:
        """Outputs ``y`` (nt, ny) of states ``XS`` (nt, nS), ``XA`` (nt, nA), inputs ``U``, gusts ``Wg``
        (one batched product for the lag and gust loads, one mapped evaluation of the graph)."""
        L = self.lag_gust_loads(XS, XA, Wg)
        nt = XS.shape[0]
        Y = self.f_y.map(nt)(XS.T, U.T, L.T)
        return np.asarray(Y).T

    def lag_gust_loads(self, XS: np.ndarray, XA: np.ndarray, Wg: np.ndarray) -> np.ndarray:
        """Nodal loads per unit q of the lag states and gusts, ``(nt, 6 n_g)``, with the exact speed
        scaling ``s = |V_B|/V0`` of the state (:mod:`.flight_point`): ``(A0G w + D x_A)/s + A1G wdot/s^2``."""
        s = (np.linalg.norm(XS[:, self._vb], axis=1) / self.V0)[:, None]
        L = Wg[:, self._w] @ self.A0G.T
        if self.nA:
            L = L + XA @ self.D.T
        return L / s + (Wg[:, self._wd] @ self.A1G.T) / (s * s)


class WSolver:
    """``(I - gamma h J) v = b`` for the complete jacobian ``J`` of the model at a reference state
    (module docstring: chain LU + Woodbury on the low-rank rest).

    Parameters
    ----------
    pm
        The partitioned model.
    gh
        ``gamma h``.
    Js, Ju
        :meth:`PartitionedModel.jacobian_blocks` at the reference state.
    s_ref
        Speed ratio ``|V_B| / V0`` of the reference state: the lag rows of ``J`` are those of the
        reduced-time system there (``s R``, ``[s E1, E2]``, ``z = H x_A / s``).
    """

    def __init__(self, pm: PartitionedModel, gh: float, Js: np.ndarray, Ju: np.ndarray, s_ref: float = 1.0) -> None:
        self.pm = pm
        self.gh = gh = float(gh)
        nS, nz, nA, nuA = pm.nS, pm.nz, pm.nA, pm.nuA
        if not nA:
            self.lu_s = sla.lu_factor(np.eye(nS) - gh * Js[:, :nS])
            self._getrs = sla.lapack.dgetrs  # direct LAPACK (scipy's lu_solve checks cost ~40 us a call)
            return
        nF = pm.dense_rows.size
        sr = float(s_ref)
        Js, Ju = Js.copy(), Ju.copy()
        Js[:, nS:] /= sr  # z = H x_A / s
        Ju[:, nS:] /= sr
        if pm.R_dense is not None:
            lu = sla.lu_factor(np.eye(nA) - gh * sr * pm.R_dense)
            getrs = sla.lapack.dgetrs  # (what lu_solve calls, without its checks: ~0.1 ms a stage)
            self._base = lambda b: getrs(lu[0], lu[1], b)[0]
        else:
            M = sp.csr_matrix(sp.identity(nA) - gh * sr * pm.R_T)
            C = M.tocoo()
            off = C.row != C.col
            if np.all(C.col[off] == C.row[off] - 1):
                # the chain in its natural order: lower bidiagonal, a banded triangular solve
                ab = np.zeros((2, nA))
                ab[0] = M.diagonal()
                ab[1, :-1] = M.diagonal(-1)
                tbtrs = sla.lapack.dtbtrs
                self._base = lambda b: tbtrs(ab, b, uplo="L")[0]
            else:
                self._base = spla.splu(sp.csc_matrix(M)).solve
        U = np.zeros((nA, nuA + nF))
        U[:, :nuA] = pm.scaled_E(sr)
        U[pm.dense_rows, nuA + np.arange(nF)] = 1.0
        self.Z = self._base(U) if U.shape[1] else np.zeros((nA, 0))  # M_T^-1 [E, I_F]
        # M_T^-1 I_F is one wake column's chain per dense row (exact zeros elsewhere): sparse
        self.Z_E = np.ascontiguousarray(self.Z[:, :nuA])
        self.Z_F = sp.csr_matrix(self.Z[:, nuA:])
        # K: rows {x_s'; u_A; dense rows}, columns {x_s; z; R_F x_A}
        K = np.zeros((nS + nuA + nF, nS + nz + nF))
        K[:nS, :nS + nz] = Js
        K[nS:nS + nuA, :nS + nz] = Ju
        K[nS + nuA:, nS + nz:] = sr * np.eye(nF)
        self.K = K
        VMU = np.zeros((nS + nz + nF, nS + nuA + nF))
        VMU[:nS, :nS] = np.eye(nS)
        self.HZ = pm.H @ self.Z
        VMU[nS:, nS:] = self.HZ
        self.cap = sla.lu_factor(np.eye(nS + nz + nF) - gh * VMU @ K)
        self._getrs = sla.lapack.dgetrs

    def solve(self, bs: np.ndarray, bA: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(v_s, v_A, H v_A)`` of ``W v = b`` (``H v_A`` comes free: the integrator carries
        ``H x_A`` along instead of forming it at every stage)."""
        pm = self.pm
        if not pm.nA:
            return self._getrs(self.lu_s[0], self.lu_s[1], bs)[0], bA, pm.H @ bA
        nS = pm.nS
        vA = self._base(bA)
        hv = pm.H @ vA
        y = self._getrs(self.cap[0], self.cap[1], np.concatenate([bs, hv]))[0]
        k = self.K @ y
        xs = bs + self.gh * k[:nS]
        if not self.Z.shape[1]:
            return xs, vA, hv
        kk = k[nS:]
        nuA = self.pm.nuA
        zk = self.Z_F @ kk[nuA:]
        if nuA:
            zk += self.Z_E @ kk[:nuA]
        return xs, vA + self.gh * zk, hv + self.gh * (self.HZ @ kk)
