"""The structural equations of the integral model in generalised coordinates: a small all-scalar stage graph.

The equations of motion (3.3.3-3.3.7, 3.3.12) see the nodal load vectors of the integral model
(quasi-steady, lag and gust, elastic-mode, drag and thrust loads, ``6 NG`` rows) only through their
generalised forces: ``{F_B; M_B} = Phi_gR^T P_g``, ``Phi_gE^T P_g`` of the modal equation, ``Phi_gE^T P^NL``
of the quasi-flexible correction (4.2.2, 4.2.3) and the lift resultant ``Phi_gR^T P_g`` of the drag polar.
Written in the coordinates ``zeta = Phi^T v`` of the nodal space (``Phi = [Phi_gR Phi_gE]``, ``6 + nQ``
columns), :func:`.equations.equations` is *the same function* with every constant folded:

* ``G_Ag -> G_Ag Phi``, ``A0, A1, A2 -> Phi^T A0, Phi^T A1, Phi^T A2`` (RFA), the thrust and drag
  distributions ``-> Phi^T (.)``; ``Phi_gR -> [I_6; 0]``, ``Phi_gE -> [0; I_nQ]`` (selectors);
* the lag and gust loads per ``q`` arrive as their generalised forces ``z = Phi^T L`` (what
  :mod:`.partitioned` passes anyway: ``L = Phi (Phi^T Phi)^-1 z`` has ``Phi^T L = z``);
* the quasi-steady Kutta-Joukowski loads of the lifting surfaces (:class:`.quasi_steady.QuasiSteadyAero`)
  are bilinear in ``a = {V_geom; omega_geom; |V| delta}`` per panel, ``f_c = rho (G_a a)_i (B_c a)_i``
  (``G_a a`` the effective circulation, ``B_c a`` the component ``c`` of ``V_onset x r0``) and their
  moments about the panel quarter chord are linear in ``f``, so each generalised force is a quadratic
  form ``Q_k = rho a^T T_k a``, ``T_k = sum_c G_a^T diag(W_c,k) B_c`` (``W`` the projected transfer with
  the moment arms folded in); the body-panel terms are the same products of few columns.

The result has no nodal or panel vector at all: a few thousand scalar operations. It is built on ``MX``
symbols and cut (:class:`CutGraph`) into ``SX`` pieces (no per-instruction overhead of ``MX``) between
its linear solves and quadratic forms, whose forward derivatives are then formed in closed form
(:meth:`CutGraph.jvp`: the solves' tangents as further right-hand sides of one LU, the quadratic forms'
from ``T_k a``). The outputs at the monitor stations are projections of the nodal loads too
(``S_r L_g``): with the station rows in the basis, ``B = [Phi, S_r^T]``, they come from the same
function (:func:`projected_outputs`). All of it equals the model's inlined graphs to round-off (the sums
are reassociated: ``tests/test_sensitivity_fast.py``).

Only models whose quasi-steady data are the VLM's unit solutions have the quadratic form; a model
loaded from the build cache has them from its entry (``stored_quasi_steady``); an entry without them is
recomputed once per model object (the steady VLM of the lattice: 1.7-1.8 s on the generic transport).
"""

from __future__ import annotations

import dataclasses
import weakref
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..flight.loads import station_load_names
from .equations import equations
from .model import IntegralModel
from .quasi_steady import QuasiSteadyAero

#: functions of the projected equations kept as ``MX`` calls between the ``SX`` pieces (:class:`CutGraph`)
QUADRATIC_FORM = "quasi_steady_quadratic_form"


#: the (symmetric) tensors T_k of the quadratic-form Functions, by their names
_TENSORS: dict[str, np.ndarray] = {}
_QS: "weakref.WeakKeyDictionary[IntegralModel, QuasiSteadyAero]" = weakref.WeakKeyDictionary()


def vlm_quasi_steady(model: IntegralModel) -> QuasiSteadyAero | None:
    """The model's VLM quasi-steady data (recomputed for a cached model, kept per model object);
    None for a tabulated aerodynamic database."""
    qs = model.data.qs
    if isinstance(qs, QuasiSteadyAero):
        return qs
    if qs is not None or model.options.aero_database:
        return None
    stored = getattr(model, "stored_quasi_steady", None)  # (set on a model loaded from the build cache)
    if stored is not None:
        return stored
    if model not in _QS:
        from ..aero.steady import SteadyVLM

        _QS[model] = QuasiSteadyAero.from_vlm(SteadyVLM(model.model, model.mach, lattice=model.lattice), model.options.cd0)
    return _QS[model]


class ProjectedQuasiSteady:
    """The quasi-steady loads of :class:`.quasi_steady.QuasiSteadyAero` as quadratic forms of the
    projected transfer (module docstring); ``drag_force`` is the original's."""

    def __init__(self, qs: QuasiSteadyAero) -> None:
        self.qs = qs
        self._forms: dict[int, tuple[Any, np.ndarray]] = {}
        self._mx: dict[int, ca.Function] = {}

    def _tensor(self, GT: Any) -> tuple[np.ndarray, Any]:
        """``(T, GT_body)``: ``T`` (nz, na, na) of the surface panels and ``GT`` with only the body
        columns (``nodal_loads`` of the original forms their terms)."""
        qs, lat = self.qs, self.qs.lattice
        GT = np.asarray(GT.toarray() if sp.issparse(GT) else GT, float)
        ks = np.flatnonzero(~lat.is_body)
        P = lat.difference_matrix()
        Ga = np.asarray(P[ks] @ np.hstack([qs.gamma_V, qs.gamma_omega, qs.gamma_ctrl]))  # (NPs, na)
        na = Ga.shape[1]
        r0 = (lat.vortex_b - lat.vortex_a)[ks]
        rm = 0.5 * (lat.vortex_a + lat.vortex_b)[ks] - qs.ref_point
        E = np.eye(3)
        B = np.zeros((3, ks.size, na))  # (V_onset(mid) x r0)_c = B_c a
        for comp in range(3):
            for c in range(3):
                B[comp, :, c] = np.cross(E[c][None, :], r0)[:, comp]
                B[comp, :, 3 + c] = -np.cross(np.cross(E[c][None, :], rm), r0)[:, comp]
        C = GT[:, (6 * ks[:, None] + np.arange(6)[None, :]).ravel()].reshape(GT.shape[0], ks.size, 6)
        d = lat.dc25[ks]
        # m = f x d per panel: out_k = sum_i sum_c W_c[k, i] f_c,i
        W = np.stack([C[:, :, 0] - C[:, :, 4] * d[:, 2] + C[:, :, 5] * d[:, 1],
                      C[:, :, 1] + C[:, :, 3] * d[:, 2] - C[:, :, 5] * d[:, 0],
                      C[:, :, 2] - C[:, :, 3] * d[:, 1] + C[:, :, 4] * d[:, 0]], axis=1)  # (nz, 3, NPs)
        T = np.einsum("ia,kci,cib->kab", Ga, W, B, optimize=True)
        GTb = sp.csr_matrix(GT * np.repeat(lat.is_body, 6)[None, :])  # body columns only
        GTb.eliminate_zeros()
        return 0.5 * (T + T.transpose(0, 2, 1)), GTb

    def nodal_loads(self, V_geom: Any, omega_geom: Any, controls: Any, rho: Any, GT: Any) -> Any:
        """``GT P_A`` (the projected transfer ``GT``): ``rho a^T T_k a`` plus the body-panel terms."""
        key = id(GT)
        if key not in self._forms:
            self._forms[key] = (*self._tensor(GT), GT)  # (GT kept: its id stays unique)
        T, GTb, _ = self._forms[key]
        na = T.shape[1]
        a = ca.vertcat(V_geom, omega_geom, ca.norm_2(V_geom) * controls) if self.qs.gamma_ctrl.shape[1] else \
            ca.vertcat(V_geom, omega_geom)
        if not isinstance(a, ca.MX):
            raise TypeError("the projected equations are built on MX symbols (CutGraph cuts them)")
        if key not in self._mx:  # one call node per form: CutGraph keeps it between its SX pieces
            am, rm = ca.MX.sym("a", na), ca.MX.sym("rho")
            Ta = ca.mtimes(ca.DM(T.reshape(-1, na)), am)  # (nz na): T_k a, then a^T T_k a
            name = f"{QUADRATIC_FORM}_{len(_TENSORS)}"
            self._mx[key] = ca.Function(name, [am, rm], [rm * ca.mtimes(ca.reshape(Ta, na, T.shape[0]).T, am)])
            _TENSORS[name] = T
        out = self._mx[key](a, rho)
        if self.qs.lattice.n_bodies:
            out = out + self.qs.nodal_loads(V_geom, omega_geom, controls, rho, GTb)
        return out

    def drag_force(self, V_geom: Any, F_geom: Any, rho: Any, cd0=None) -> Any:
        return self.qs.drag_force(V_geom, F_geom, rho, cd0)


def projected_data(model: IntegralModel, qs: QuasiSteadyAero, rows: np.ndarray | None = None):
    """The model's :class:`~.build_data.BuildData` in the coordinates ``zeta = B^T v`` of the nodal space,
    ``B = [Phi, S_r^T]`` (module docstring): ``rows`` are monitor-station rows ``r`` of ``S_mon`` whose loads
    become outputs (``S_r L_g`` is then a coordinate too), the other stations' outputs are zero and the
    accelerometers are left out (their rows are the last of ``y``)."""
    d = model.data
    Phi = np.hstack([d.Phi_R, d.Phi_E])
    nz = Phi.shape[1]
    rows = np.zeros(0, int) if rows is None else np.asarray(rows, int)
    S = d.S_mon.toarray() if sp.issparse(d.S_mon) else np.asarray(d.S_mon)
    B = np.hstack([Phi, S[rows].T]) if rows.size else Phi
    nb = B.shape[1]
    I = np.eye(nb)
    BT = B.T
    rf = dataclasses.replace(d.rfa, A0=BT @ np.asarray(d.rfa.A0), A1=BT @ np.asarray(d.rfa.A1),
                             A2=BT @ np.asarray(d.rfa.A2))
    M = np.zeros((nb, nb))
    M[:, :nz] = BT @ (d.M_gg @ Phi)  # (M_gg Phi_R, M_gg Phi_E are the only products with M_gg)
    Sp = np.zeros((S.shape[0], nb))
    Sp[rows, nz + np.arange(rows.size)] = 1.0
    return dataclasses.replace(
        d, qs=ProjectedQuasiSteady(qs), G=np.asarray(d.G @ B), rfa=rf, Phi_R=I[:, :6], Phi_E=I[:, 6:nz],
        M_gg=M, S_mon=Sp, accelerometers=(),
        thrust_nodal=BT @ np.asarray(d.thrust_nodal), drag_nodal=BT @ np.asarray(d.drag_nodal)), B


def _projected_equations(model: IntegralModel, rows: np.ndarray | None, sym: type = ca.MX):
    """Symbols ``(x_s, u, zeta)``, the projected equations on them, the data and the basis ``B``."""
    qs = vlm_quasi_steady(model)
    if qs is None:
        return None
    data, B = projected_data(model, qs, rows)
    lay = model.layouts
    xs = sym.sym("x_s", lay.structural.size)
    u = sym.sym("u", lay.inputs.size)
    z = sym.sym("zeta", B.shape[1])
    ex = equations(data, ca.vertcat(xs, ca.DM.zeros(lay.n_lag)), u, ca.DM.zeros(lay.disturbance.size),
                   ca.DM(model.parameter_defaults), lag_loads=z)
    return xs, u, z, ex, data, B


def projected_outputs(model: IntegralModel, names: list[str], reference: tuple | None = None
                      ) -> tuple[ca.Function, np.ndarray] | None:
    """``(y(x_s, u, zeta), B)``: the outputs ``names`` in ``SX`` from the lag and gust loads' coordinates
    ``zeta = B^T L`` (``B = [Phi, S_r^T]`` with the stations' rows of the named station loads); equal to
    the model's output graph of ``L`` (:meth:`CutGraph.values`; ``reference = (x_s, u)``: the point of
    its solves' pivot order). None for a tabulated database or an accelerometer output."""
    ynames = list(model.outputs.names)
    stations = station_load_names(model.data.stations)
    if not all(n in ynames for n in names):
        return None
    rows = sorted({stations.index(n) for n in names if n in stations})
    built = _projected_equations(model, np.array(rows, int), ca.MX)
    if built is None:
        return None
    xs, u, z, ex, _, B = built
    yn = list(ex["y_names"])
    if not all(n in yn and yn.index(n) == ynames.index(n) for n in names):
        return None  # (an accelerometer output: the projection leaves them out)
    y = ca.vertcat(*[ex["y"][yn.index(n)] for n in names])
    cut = CutGraph(ca.Function("y_projected", [xs, u, z], [y], ["x_s", "u", "zeta"], ["y"]))
    if reference is not None:
        cut.set_reference([reference[0], reference[1], np.zeros(B.shape[1])])
    xs, u, z = (ca.SX.sym(k, v.shape[0]) for k, v in (("x_s", xs), ("u", u), ("zeta", z)))
    return ca.Function("y_projected", [xs, u, z], cut.values([xs, u, z]), ["x_s", "u", "zeta"], ["y"]), B


def _lu(A: ca.SX, order: np.ndarray | None):
    """``B -> A^-1 B`` of an ``SX`` matrix by Doolittle LU of its rows in the fixed ``order`` (a pivot order
    of :meth:`CutGraph.set_reference`; natural order if None): ``n^3/3`` operations where ``ca.solve``
    expands a QR factorisation (10 x 10: ~330 + 100 per right-hand side against 2586)."""
    n = A.shape[0]
    order = np.arange(n) if order is None else np.asarray(order)
    M = [[A[int(i), j] for j in range(n)] for i in order]
    L = [[None] * n for _ in range(n)]
    for k in range(n):
        for i in range(k + 1, n):
            L[i][k] = M[i][k] / M[k][k]
            for j in range(k + 1, n):
                M[i][j] = M[i][j] - L[i][k] * M[k][j]

    def solve(B: ca.SX) -> ca.SX:
        y = [B[int(i), :] for i in order]
        for i in range(n):
            for k in range(i):
                y[i] = y[i] - L[i][k] * y[k]
        x = [None] * n
        for i in reversed(range(n)):
            r = y[i]
            for j in range(i + 1, n):
                r = r - M[i][j] * x[j]
            x[i] = r / M[i][i]
        return ca.vertcat(*x)

    return solve


def _version(text: str) -> tuple[int, ...]:
    return tuple(int(part) for part in text.split(".")[:2] if part.isdigit())


#: casadi can cut a graph at its call and solve nodes (``graph_substitute`` of a call node's output):
#: casadi 3.6.1 and 3.6.7 fail an assertion there (``segment()==0``, mx.cpp), 3.7.0 and later work
#: (measured with ``tests/test_sensitivity_fast.py``); older versions use the model's inlined graphs
CUT_GRAPH_SUPPORTED = _version(ca.__version__) >= (3, 7)


class CutGraphUnavailable(RuntimeError):
    """The graph cannot be cut (casadi older than 3.7), or the cut graph's values differ from the
    original's at the reference point: callers fall back to the original graph
    (:class:`~.sensitivity.Sensitivity`)."""


class CutGraph:
    """``f`` (MX) cut into ``SX`` pieces at the nodes whose forward derivatives are cheap in closed form:
    the linear solves (the tangent of ``W x = b`` is a solve with the same matrix, ``W dx = db - dW x``,
    where ``SX`` differentiates the expanded QR factorisation: on the generic transport's 10-mode solve
    2586 operations, 17143 with three directions, 3546 with the tangents as three right-hand sides of the
    same factorisation) and the quadratic forms of the quasi-steady loads (:data:`QUADRATIC_FORM`:
    ``dQ_k = d rho a^T T_k a + 2 rho (T_k a) . da``, where forward AD forms ``T_k da`` for every direction).
    The same operations, so the same values to round-off.

    :attr:`function` is the ``MX`` composition (pieces as calls, the nodes at ``MX`` level);
    :meth:`jvp` gives ``SX`` expressions of the outputs and their forward derivatives.
    """

    def __init__(self, f: ca.Function) -> None:
        ins = [ca.MX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
        outs = f.call(ins, True)
        g = ca.Function("g", ins, outs)
        nodes = [g.instruction_MX(k) for k in range(g.n_instructions())
                 if g.instruction_id(k) == ca.OP_SOLVE
                 or (g.instruction_id(k) == ca.OP_CALL and g.instruction_MX(k).which_function().name() in _TENSORS)]
        self.kinds = ["solve" if S.is_op(ca.OP_SOLVE) else "quadratic" for S in nodes]
        self.tensors = [None if S.is_op(ca.OP_SOLVE) else _TENSORS[S.which_function().name()] for S in nodes]
        keys = [S if S.is_op(ca.OP_SOLVE) else S.get_output(0) for S in nodes]  # (a call node's output)
        X = [ca.MX.sym(f"X{i}", k.sparsity()) for i, k in enumerate(keys)]
        deps = [[S.dep(d) for d in range(S.n_dep())] for S in nodes]
        if not CUT_GRAPH_SUPPORTED:
            raise CutGraphUnavailable(f"casadi {ca.__version__} cannot cut graphs at their call nodes (3.7 can)")
        try:
            parts = ca.graph_substitute(outs + [d for dl in deps for d in dl], keys, X)
        except RuntimeError as exc:
            raise CutGraphUnavailable(f"casadi could not cut the graph ({str(exc).splitlines()[0]})") from None
        pos = len(outs)
        self.pieces = []
        res: list = []
        for i, S in enumerate(nodes):
            args = parts[pos:pos + len(deps[i])]
            pos += len(deps[i])
            piece = ca.Function(f"{f.name()}_input_{i}", ins + X[:i], args).expand()
            self.pieces.append(piece)
            a = piece(*ins, *res)
            a = a if isinstance(a, (list, tuple)) else [a]
            res.append(ca.solve(a[1], a[0]) if S.is_op(ca.OP_SOLVE) else S.which_function()(*a))
        self.final = ca.Function(f"{f.name()}_rest", ins + X, parts[:len(outs)]).expand()
        y = self.final(*ins, *res)
        y = list(y) if isinstance(y, (list, tuple)) else [y]
        self.function = ca.Function(f.name(), ins, y, f.name_in(), f.name_out())
        self.n_in, self.n_out = f.n_in(), f.n_out()
        self.original = f

    def set_reference(self, ins: list) -> None:
        """Fix the pivot order of each solve's ``SX`` LU (:func:`_lu`) from the matrix at the numeric
        inputs ``ins`` (a trim point: the matrices change little along a trajectory); the cut graph is
        checked against the original there."""
        a0, b0 = (np.concatenate([np.asarray(v).ravel() for v in fun.call(ins)]) for fun in (self.original, self.function))
        if not np.allclose(a0, b0, rtol=1e-9, atol=1e-12 * max(np.abs(a0).max(), 1.0)):
            raise CutGraphUnavailable("cutting the graph at its linear solves and quadratic forms changed its values")
        X: list = []
        self.pivots = []
        for piece, kind, T in zip(self.pieces, self.kinds, self.tensors):
            a = piece(*ins, *X)
            a = [np.asarray(v) for v in (a if isinstance(a, (list, tuple)) else [a])]
            if kind == "solve":
                P, _, _ = sla.lu(a[1])  # A = P L U: rows in the order P^T A
                self.pivots.append(np.argmax(P, axis=0))
                X.append(np.linalg.solve(a[1], a[0]))
            else:
                av, rho = a
                Ta = (T @ av.ravel())  # (nz, na)
                X.append(rho.item() * (Ta @ av.ravel())[:, None])

    @staticmethod
    def _forward(fun: ca.Function, args: list, vals: list, seeds: list, n: int) -> list:
        """Forward derivatives of ``fun`` at ``args`` (values ``vals``) in the ``n`` seed columns (SX)."""
        d = fun.forward(n)(*args, *vals, *seeds)
        return list(d) if isinstance(d, (list, tuple)) else [d]

    def values(self, ins: list) -> list:
        """The outputs as ``SX`` of ``SX`` inputs (the solves by :func:`_lu`, the quadratic forms as
        products): a graph whose reverse derivatives are cheap too."""
        X: list = []
        piv = iter(getattr(self, "pivots", []))
        for piece, kind, T in zip(self.pieces, self.kinds, self.tensors):
            a = piece(*ins, *X)
            a = list(a) if isinstance(a, (list, tuple)) else [a]
            if kind == "solve":
                X.append(_lu(a[1], next(piv, None))(a[0]))
            else:
                na = T.shape[1]
                Ta = ca.reshape(ca.mtimes(ca.DM(T.reshape(-1, na)), a[0]), na, T.shape[0]).T
                X.append(a[1] * ca.mtimes(Ta, a[0]))
        y = self.final(*ins, *X)
        return list(y) if isinstance(y, (list, tuple)) else [y]

    def jvp(self, ins: list, seeds: list, n: int) -> tuple[list, list]:
        """``(outputs, tangents)`` as ``SX`` of ``SX`` inputs and their ``n`` seed columns each."""
        X, dX = [], []
        piv = iter(getattr(self, "pivots", []))
        for piece, kind, T in zip(self.pieces, self.kinds, self.tensors):
            a = piece(*ins, *X)
            a = list(a) if isinstance(a, (list, tuple)) else [a]
            da = self._forward(piece, ins + X, a, seeds + dX, n)
            if kind == "solve":
                b, A = a
                db, dA = da
                solve = _lu(A, next(piv, None))
                x = solve(b)
                rhs = ca.horzcat(*[db[:, j] - ca.mtimes(dA[:, j * A.shape[1]:(j + 1) * A.shape[1]], x) for j in range(n)])
                X.append(x)
                dX.append(solve(rhs))  # (the same factors)
            else:
                av, rho = a
                dav, drho = da
                nz, na = T.shape[0], T.shape[1]
                Ta = ca.reshape(ca.mtimes(ca.DM(T.reshape(-1, na)), av), na, nz).T  # (nz, na): rows T_k a
                q = ca.mtimes(Ta, av)
                X.append(rho * q)
                dX.append(ca.mtimes(q, drho) + 2.0 * rho * ca.mtimes(Ta, dav))
        y = self.final(*ins, *X)
        y = list(y) if isinstance(y, (list, tuple)) else [y]
        return y, self._forward(self.final, ins + X, y, seeds + dX, n)


def projected_small_part(model: IntegralModel) -> CutGraph | None:
    """``f(x_s, z, u) -> (x_s', etadd)`` (``z = Phi^T L``, the lag and gust loads per q at the state's speed),
    equal to the inlined ``core_lag`` with ``L = Phi (Phi^T Phi)^-1 z``, as a :class:`CutGraph` (``SX``
    pieces between the linear solves and quadratic forms); None when the model's quasi-steady loads are
    a tabulated database."""
    built = _projected_equations(model, None, ca.MX)
    if built is None:
        return None
    xs, u, z, ex, _, _ = built
    f = ca.Function("small_part_projected", [xs, z, u], [ex["xdot"], ex["etadd"]], ["x_s", "z", "u"], ["xs_dot", "etadd"])
    return CutGraph(f)


__all__ = ["CUT_GRAPH_SUPPORTED", "CutGraph", "CutGraphUnavailable", "ProjectedQuasiSteady", "projected_data", "projected_outputs", "projected_small_part",
           "vlm_quasi_steady"]
