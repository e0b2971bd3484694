"""Exact parameter sensitivities of simulated output histories (tangent-linear ROS34PW2).

The partitioned Rosenbrock-W step of :mod:`.simulate` (``W U_i = h f(t_n + c_i h, x_n + sum_j a_ij U_j)
+ sum_j g_ij U_j``, ``x_{n+1} = x_n + sum_i m_i U_i``, Hairer & Wanner IV.7 (7.25)) is differentiated
with respect to parameters ``p`` of the input histories and of an atmospheric field. ``W = I - gamma h J``
is the still-air trim jacobian, which does not depend on ``p``; the tangent of the discrete scheme is
therefore

``W dU_i = h (f_x(Y_i) dY_i + f_p(Y_i)) + sum_j g_ij dU_j``, ``dY_i = dx_n + sum_j a_ij dU_j``,
``dx_{n+1} = dx_n + sum_i m_i dU_i``,

the stage equations with ``W`` held fixed: exact derivatives of the discrete trajectory (not of the
ODE). The tangent columns ride along the state as extra columns of the same blocks, so every stage
does one small CasADi evaluation (the rigid/elastic graph with its forward derivatives in ``n_p``
directions; the field by a kernel with its tangents, or inside the graph) and one W solve with
``1 + n_p`` right-hand sides (the same chain LU and Woodbury capacitance, BLAS-3). Outputs are written at
the step ends (``t_n = n h``), and their tangents come from the output graph's jacobian rows at each step.

Cost (the generic transport's Model 1 encounter, ``n_p = 3``: Psi_V, gamma_V, Dz_V at (60, 0, 0), 592 steps
of 0.01 s; ``benchmarks/bench_tangent.py``, medians of alternating runs on the shared two-core machine,
load average 1.5-2.0 from another session's searches, ``benchmarks/bench_tangent.json``). The stage has
three parts, each the same function as the model's graphs (round-off apart; ``tests/test_sensitivity_fast.py``):

* the wake field by a compiled kernel (:mod:`symaero.flight.vortex_normalwash`): ``w_n, w_n_dot`` of the
  line vortices at the 430 panels in closed form with their tangents sharing the partials (where forward
  AD of the field's graph repeats each elementwise operation per direction); its generalised loads
  ``Phi^T A0G w, Phi^T A1G wdot`` join ``z_ext`` in numpy;
* the small part in generalised coordinates (:mod:`.projected`): the model's own equations with the
  nodal-space constants projected on ``Phi`` (no 900- or 1326-vectors; the quasi-steady surface loads as
  quadratic forms), cut at its linear solves and quadratic forms, whose tangents are formed in closed form
  (``W dx = db - dW x`` with the same LU; ``dQ = d rho a^T T a + 2 rho (T a) . da``) in one ``SX`` function;
* the outputs the same way, from the loads' coordinates ``B^T L`` (``B = [Phi, S_r^T]`` with the
  monitor-station rows of the outputs).

Model 1 (``benchmarks/bench_tangent.json``, five alternating runs at load 1.4-1.6): forward run
1.24 -> 0.24 s, tangent run 3.37 -> 0.44 s, ratio 2.71 -> 1.84 (1.86 in process time; the goal
``1 + 0.3 n_p`` is 1.9; two earlier runs of the benchmark on the same code but for the last touches gave
1.67 and 2.00 at loads 1.7 and 1.5: the machine's noise is about +-0.15); the references are the same runs
on the inlined graphs (``PROJECTED = False``). Model 4 (441 lag states): 2.12 -> 1.16 s, 4.99 -> 2.05 s,
ratio 2.35 -> 1.76.
Per stage on Model 1 (process time, four stages a step): the kernel 24-31 us forward / 62-71 us with
three tangents, the small part 12-17 / 30-38 us (``SX``: 9824 operations with tangents, of which the
10 x 10 quasi-flexible solve's LU and its four right-hand sides ~1700), the W solve 3-4 / 4-6 us, and
the step's numpy and Python (stage sums, ``z`` and the field's loads, the check) with the outputs at
the end ~50 / ~75 us: 90-97 against 175-188 us. The tangents proper are 0.4-0.5 forward evaluations
per direction in the kernel and the small part; the rest of the gap is numpy work on ``1 + n_p``
columns and the output jacobian at the step ends (10924 operations per step end against 5250). A model
with a tabulated quasi-steady database (no quadratic form) or a field that is not a sum of line
vortices keeps the inlined graphs for that part.

Parameters enter in two ways:

* state-independent input histories ``u(t; p)`` and panel gusts ``w(t; p)`` = ``{w_n, w_n_dot}``
  (doublets, a 1-cos gust by the per-panel delays of :func:`.simulate.input_expressions`, a rudder
  history on nodes), given numerically with their ``p``-derivatives (:class:`InputHistory`);
* an atmospheric field built from the symbol vector ``p`` (wake vortex pair with the encounter
  geometry as symbols), evaluated at the panels' earth positions, so its ``x``- and ``p``-derivatives
  come from the graph.

Checked against central differences of the same discrete simulation (``tests/test_worst_case.py``).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from ..aero.flow import BODY_TO_GEOMETRY
from ..flight.disturbance_fields import body_points
from ..flight.vortex_normalwash import VortexNormalwash
from .graphs import LAG_OUTPUTS
from .linearise import IntegralTrim
from .partitioned import PartitionedModel
from .projected import CutGraphUnavailable, projected_outputs, projected_small_part
from .simulate import ROS34PW2, _check, w_step

#: the fast stage (projected small part and outputs, compiled vortex kernel); False: the inlined graphs
#: of the model (the reference of ``tests/test_sensitivity_fast.py`` and ``benchmarks/bench_tangent.py``)
PROJECTED = True


def _or_inlined(build: Callable[[], object]) -> object:
    """The fast piece ``build()`` if :data:`PROJECTED`, else None (the inlined graphs); None with a warning
    when the graph cannot be cut (casadi < 3.7) or the cut graph does not reproduce the original at the
    reference point."""
    if not PROJECTED:
        return None
    try:
        return build()
    except CutGraphUnavailable as exc:
        warnings.warn(f"{exc}: the sensitivities use the model's inlined graphs", RuntimeWarning, stacklevel=3)
        return None


def _referenced(cut, ins: list):
    """``cut`` with the pivot order of its solves fixed at the numeric inputs ``ins`` (the trim point)."""
    if cut is not None:
        cut.set_reference(ins)
    return cut


@dataclass
class InputHistory:
    """Input histories at an array of times and their parameter derivatives.

    ``u`` (nt, nu) controls and thrust, ``du`` (nt, nu, n_p) or None; ``w`` (nt, 2 nw) panel gusts
    ``{w_n; w_n_dot}``, ``dw`` (nt, 2 nw, n_p) or None.
    """

    u: np.ndarray
    w: np.ndarray
    du: np.ndarray | None = None
    dw: np.ndarray | None = None


@dataclass
class SensitivityResult:
    """Outputs ``y`` (nt, nK) at the step ends ``t`` and, with tangents, ``dy`` (nt, nK, n_p);
    ``wall`` seconds of the run; ``states`` = ``(X_s, X_A, U, W)`` at the step ends (controls with the
    feedback, panel gusts with the field) for :meth:`Sensitivity.simulation`."""

    t: np.ndarray
    y: np.ndarray
    dy: np.ndarray | None
    names: list[str]
    wall: float
    states: tuple | None = None


#: CasADi options of the stage graphs: common-subexpression elimination (the inlined core graph repeats
#: products; measured on Model 1: 1042 -> 614 instructions forward, 4891 -> 2745 with three directions)
CSE = {"cse": True}


class _Buffered:
    """Zero-copy evaluation of a CasADi Function on preallocated numpy arrays (column-major)."""

    def __init__(self, f: ca.Function) -> None:
        self.f = f
        self.args = [np.zeros(f.size_in(i), order="F") for i in range(f.n_in())]
        self.res = [np.zeros(f.size_out(i), order="F") for i in range(f.n_out())]
        self._buf, self._eval = f.buffer()
        self._flat = [a.reshape(-1, order="F") for a in self.args]  # (views)
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a.reshape(-1, order="F")))
        for i, r in enumerate(self.res):
            self._buf.set_res(i, memoryview(r.reshape(-1, order="F")))

    def __call__(self, *args) -> list[np.ndarray]:
        for a, fl, v in zip(self.args, self._flat, args):
            if np.ndim(v) == 2 and v.shape == a.shape:
                a[...] = v
            else:
                fl[:] = np.ravel(v, order="F")
        self._eval()
        return self.res


class Sensitivity:
    """Forward simulation of a trimmed integral model with exact tangents in ``n_p`` parameters.

    Parameters
    ----------
    point
        Trim point (the simulation starts there; the trim does not depend on ``p``).
    n_p
        Number of parameters.
    outputs
        Output names whose histories (and tangents) are returned.
    inputs
        ``inputs(times, p) -> InputHistory`` (numeric, with ``du``/``dw`` for the tangents); default
        the trim controls in still air.
    field
        ``field(p_sym) -> DisturbanceField`` built from an MX symbol vector of length ``n_p`` (the field's
        parameters as graph inputs), or None.
    gust_tangents
        The panel gust history of ``inputs`` depends on ``p`` (``InputHistory.dw`` given).
    feedback
        ``K`` (nu, nS): a state feedback (autopilot) ``u = u(t) + K (x_s - x_s,trim)`` inside the graph
        (:func:`.parameterised.autopilot_gains`); ``W`` keeps the open-loop trim jacobian (a W-method).
    """

    def __init__(self, point: IntegralTrim, n_p: int, outputs: list[str],
                 inputs: Callable[[np.ndarray, np.ndarray], InputHistory] | None = None,
                 field: Callable[[ca.MX], object] | None = None, gust_tangents: bool = False,
                 feedback: np.ndarray | None = None) -> None:
        self.point = point
        self.pm = pm = PartitionedModel.of(point.model)
        m = point.model
        self.n_p = n_p
        self.names = list(outputs)
        missing = [n for n in outputs if n not in m.outputs.names]
        if missing:
            raise ValueError(f"no output named {', '.join(missing)}")
        self.kidx = [m.outputs.names.index(n) for n in outputs]
        self.inputs = inputs or self._still_air
        self.has_field = field is not None
        self.gust_tangents = gust_tangents
        self.K = None if feedback is None else np.asarray(feedback, float)
        self.x0 = np.asarray(point.trim.x, float)
        self.x0_s, self.x0_A = point.model.layouts.split_lag(self.x0)  # structural and lag parts of the trim
        self.u0 = np.asarray(point.trim.u, float)
        self._build(field)

    def _still_air(self, times: np.ndarray, p: np.ndarray) -> InputHistory:
        nt = times.size
        return InputHistory(np.repeat(self.u0[None, :], nt, 0), np.zeros((nt, 2 * self.pm.nw)))

    # -- graphs --------------------------------------------------------------------------------
    def _build(self, field) -> None:
        pm, m = self.pm, self.point.model
        nS, nz, nu, nw, n_p = pm.nS, pm.nz, m.inputs.size, pm.nw, self.n_p
        # the small part in generalised coordinates (all scalars, .projected), else the inlined core graph
        self._proj = _or_inlined(lambda: _referenced(projected_small_part(m), [self.x0_s, np.zeros(nz), self.u0]))
        # a line-vortex field by the compiled kernel (.vortex_normalwash), else inside the graph
        self._vortex = None
        if field is not None and PROJECTED:
            pts = body_points(m.surface_points(), m.cg)
            self._vortex = VortexNormalwash.of(field, n_p, pts, m.surface_normals() @ BODY_TO_GEOMETRY)
        # (SX unless the graph holds the field's MX or the projected part's linear-solve nodes)
        sym = ca.MX
        xs = sym.sym("x_s", nS)
        # {Phi^T (D x_A + A0G w); Phi^T A1G wdot} per unit q at the reference speed V0: the graph
        # scales them by 1/s and 1/s^2 with s = |V_B|/V0 of the stage state (.flight_point), so the
        # tangents carry the speed scaling too
        ze = sym.sym("z_ext", 2 * nz)
        u = sym.sym("u", nu)
        t = sym.sym("t")
        p = sym.sym("p", n_p)
        if field is not None and self._vortex is None:
            fld = field(p)
            w = m.field_disturbance(fld, ca.vertcat(xs, ca.DM.zeros(pm.nA)), t)
            zf = ca.mtimes(ca.DM(pm.Cg), w)
        else:  # (the kernel's field loads arrive in z_ext)
            w = sym(0, 1)
            zf = sym.zeros(2 * nz)
        ueff = u if self.K is None else u + ca.mtimes(ca.DM(self.K), xs - ca.DM(self.x0_s))
        sr = ca.norm_2(xs[pm._vb]) / pm.V0
        zt = ze + zf
        xsd, uA = self._small_part(xs, zt[:nz] / sr + zt[nz:] / (sr * sr), ueff)
        # the speed ratio (it scales the lag rows), then the field's {w, wdot} at the panels
        outs = ca.vertcat(xsd, uA, sr, w)
        self._n_out = (nS, uA.shape[0], w.shape[0])
        args = [xs, ze, u, t, p]
        self._graph = (args, outs)
        self._tangent_fns: dict[tuple[bool, bool], _Buffered] = {}
        self.stage = _Buffered(ca.Function("stage", args, [outs], CSE if sym is ca.MX else {}))
        # outputs y_K(x_s, u, L) of the nodal lag and gust loads L per unit q at the state's speed
        # (formed in numpy, :meth:`.PartitionedModel.lag_gust_loads`: one BLAS product for all step
        # ends); the tangent rows by one reverse sweep per output (cost independent of n_p), the
        # chain through L (and the speed ratio in it) in numpy
        # (projected: the loads' coordinates zeta = B^T L instead of L, .projected.projected_outputs)
        po = _or_inlined(lambda: projected_outputs(m, self.names, (self.x0_s, self.u0)))
        if po is not None:
            fy, B = po
            xo, uo, L = ca.SX.sym("x_s", nS), ca.SX.sym("u", nu), ca.SX.sym("zeta", B.shape[1])
            y = fy(xo, uo, L)
        else:
            B = None
            xo, uo = ca.MX.sym("x_s", nS), ca.MX.sym("u", nu)
            L = ca.MX.sym("L", pm.A0G.shape[0])
            y = self._output_graph(xo, uo, L)
        # the matrices of the loads L = (A0G w + D x_A) / s + A1G wdot / s^2 (in the coordinates B^T L)
        self._LA0G = pm.A0G if B is None else B.T @ pm.A0G
        self._LA1G = pm.A1G if B is None else B.T @ pm.A1G
        self._LD = (pm.D if B is None else B.T @ pm.D) if pm.nA else None
        self.out = ca.Function("y_K", [xo, uo, L], [y])
        self.out_jac = ca.Function("y_K_jac", [xo, uo, L], [y, ca.jacobian(y, ca.vertcat(xo, uo, L))])
        self._w_tangents = self.gust_tangents or field is not None
        self._rigid = None  # the rigid-state slices the vortex kernel reads (set with the kernel)
        if self._vortex is not None:
            lay = m.layouts.structural
            self._rigid = [lay[k] for k in ("r_G", "Theta", "V_B", "omega_B")]
            self._C0 = np.ascontiguousarray(pm.Cg[:nz, :nw])  # Phi^T A0G, Phi^T A1G (the blocks of Cg)
            self._C1 = np.ascontiguousarray(pm.Cg[nz:, nw:])
            self._E1G = pm.E1G if pm.nA else None

    def _stage_tangent(self, seed_z: bool, seed_u: bool) -> _Buffered:
        """The stage graph with its forward derivatives in the ``n_p`` tangent directions (built on first
        use). Seeds only where tangents can be nonzero: ``z_ext`` (lag states or gust tangents) and ``u``
        (input tangents); the ``p`` seeds are the identity. Arguments ``(x_s, z_ext, u, t, p, dx_s[, dz_ext]
        [, du])``."""
        key = (seed_z, seed_u)
        if key not in self._tangent_fns and self._proj is not None and not self._n_out[2]:
            self._tangent_fns[key] = _Buffered(self._projected_tangent(seed_z, seed_u))
        if key not in self._tangent_fns:
            (xs, ze, u, t, p), outs = self._graph
            n_p = self.n_p
            sym = type(xs)
            dxs = sym.sym("dx_s", xs.shape[0], n_p)
            dze = sym.sym("dz_ext", ze.shape[0], n_p)
            du = sym.sym("du", u.shape[0], n_p)
            v, sd, extra = [xs], [dxs], []
            if seed_z:
                v.append(ze), sd.append(dze), extra.append(dze)
            if seed_u:
                v.append(u), sd.append(du), extra.append(du)
            v.append(p), sd.append(ca.DM.eye(n_p))
            dout = ca.jtimes(outs, ca.vertcat(*v), ca.vertcat(*sd))
            # one (n_out, 1 + n_p) result: values and tangents side by side
            self._tangent_fns[key] = _Buffered(ca.Function("stage_tangent", [xs, ze, u, t, p, dxs] + extra,
                                                           [ca.horzcat(outs, dout)], CSE if isinstance(xs, ca.MX) else {}))
        return self._tangent_fns[key]

    def _projected_tangent(self, seed_z: bool, seed_u: bool) -> ca.Function:
        """The stage tangent of :meth:`_stage_tangent` in ``SX`` with the projected small part's cut nodes
        differentiated in closed form (:meth:`.projected.CutGraph.jvp`; the field is outside the graph)."""
        pm, n_p = self.pm, self.n_p
        nS, nz, nu = pm.nS, pm.nz, self.point.model.inputs.size
        xs, ze, u = ca.SX.sym("x_s", nS), ca.SX.sym("z_ext", 2 * nz), ca.SX.sym("u", nu)
        t, p = ca.SX.sym("t"), ca.SX.sym("p", n_p)
        dxs, dze, du = ca.SX.sym("dx_s", nS, n_p), ca.SX.sym("dz_ext", 2 * nz, n_p), ca.SX.sym("du", nu, n_p)
        ueff = u if self.K is None else u + ca.mtimes(ca.DM(self.K), xs - ca.DM(self.x0_s))
        sr = ca.norm_2(xs[pm._vb]) / pm.V0
        zs = ze[:nz] / sr + ze[nz:] / (sr * sr)
        pre = ca.vertcat(zs, ueff, sr)
        dpre = ca.jtimes(pre, ca.vertcat(xs, ze, u), ca.vertcat(dxs, dze if seed_z else ca.DM.zeros(2 * nz, n_p),
                                                                 du if seed_u else ca.DM.zeros(nu, n_p)))
        (xsd, etadd), (dxsd, detadd) = self._proj.jvp([xs, zs, ueff], [dxs, dpre[:nz, :], dpre[nz:nz + nu, :]], n_p)
        outs, dout = [xsd], [dxsd]
        if pm.nuA:
            sl = self.point.model.layouts.structural
            outs += [xs[sl["eta_dot"]], etadd]
            dout += [dxs[sl["eta_dot"], :], detadd]
        outs.append(sr)
        dout.append(dpre[nz + nu:, :])
        extra = ([dze] if seed_z else []) + ([du] if seed_u else [])
        return ca.Function("stage_tangent", [xs, ze, u, t, p, dxs] + extra,
                           [ca.horzcat(ca.vertcat(*outs), ca.vertcat(*dout))], CSE)

    def _core_lag(self, xs: ca.MX, u: ca.MX, L: ca.MX) -> dict:
        """The model's ``core_lag`` graph (:meth:`.IntegralModel.lag_equations`) *inlined*: the stage
        and output graphs then keep only the nodes their outputs need (a call node would evaluate all
        671 outputs with every ``xdot`` and its forward derivatives per direction: measured 0.25 ->
        0.20 ms forward, 0.89 -> 0.56 ms with three tangent directions on Model 1)."""
        m = self.point.model
        f = m.core_lag
        f = f if isinstance(f, ca.Function) else f.function  # the cache's lazily loaded Function
        return dict(zip(LAG_OUTPUTS, f.call([xs, u, L, ca.DM(m.parameter_defaults)], True)))

    def _small_part(self, xs, z, u) -> tuple:
        """``(x_s', u_A)`` of :attr:`.PartitionedModel.f_s`: the projected small part
        (:func:`.projected.projected_small_part`, ``z`` directly) or the inlined core graph (nodal
        loads ``L = Phi (Phi^T Phi)^-1 z``)."""
        pm, m = self.pm, self.point.model
        if self._proj is not None:
            xdot, etadd = self._proj.function(xs, z, u)
        else:
            Qz = pm.Phi @ np.linalg.inv(pm.Phi.T @ pm.Phi)
            ex = self._core_lag(xs, u, ca.mtimes(ca.DM(Qz), z))
            xdot, etadd = ex["xdot"], ex["etadd"]
        if not pm.nuA:
            return xdot, type(xs)(0, 1)
        sl = m.state.split(ca.vertcat(xs, ca.DM.zeros(pm.nA)))
        return xdot, ca.vertcat(sl["eta_dot"], etadd)

    def _output_graph(self, xs: ca.MX, u: ca.MX, L: ca.MX) -> ca.MX:
        ys = self._core_lag(xs, u, L)["y"]
        return ca.vertcat(*[ys[k] for k in self.kidx])

    def simulation(self, r: SensitivityResult, case: str):
        """All outputs of a run as a :class:`~.simulate.Simulation` (as ``symaero simulate`` writes it)."""
        from .simulate import Simulation

        XS, XA, U, Wg = r.states
        m = self.point.model
        Y = self.pm.outputs(XS, XA, U, Wg)
        return Simulation(r.t, np.hstack([XS, XA]), Y, U, m.state.names, m.outputs.names, m.input_names, case)

    # -- integration ---------------------------------------------------------------------------
    def run(self, p: np.ndarray, t_end: float, h: float, tangent: bool = True, progress=None,
            t_stop: float | None = None, monitor: Callable[[float], None] | None = None) -> SensitivityResult:
        """Simulate to ``t_end`` with the step ``h`` (``t_end`` divided into equal steps of at most ``h``)
        and return the outputs at the step ends, with their ``p``-tangents if ``tangent``.

        ``t_stop``: end the run at the first step end at or after ``t_stop`` (same steps as the run to
        ``t_end``; outputs only up to there). ``progress(message)`` and ``monitor(fraction)`` (the share of
        this run's steps done; an exception raised there stops the run) are called every tenth of the run."""
        t0 = time.perf_counter()
        pm, m = self.pm, self.point.model
        p = np.asarray(p, float).ravel()
        n_p = self.n_p if tangent else 0
        tab = ROS34PW2
        nsteps = max(1, int(np.ceil(t_end / h - 1e-9)))
        h = t_end / nsteps
        nS, nA, nz, nw = pm.nS, pm.nA, pm.nz, pm.nw
        W = pm.w_solver(tab.gamma * h, self.x0_s, self.u0)
        s = tab.stages
        nrun = nsteps if t_stop is None else min(nsteps, max(1, int(np.ceil(t_stop / h - 1e-9))))
        # the inputs of the steps run (a run stopped at t_stop needs no later ones)
        times = (np.arange(nrun + 1)[:, None] + tab.c[None, :]) * h
        inp = self.inputs(times.ravel(), p)
        U = inp.u.reshape(nrun + 1, s, -1)
        Wg = inp.w
        zg = (Wg @ pm.Cg.T).reshape(nrun + 1, s, 2 * nz)
        bg = (Wg[:, nw:] @ pm.E1G.T).reshape(nrun + 1, s, nA) if nA and np.any(Wg[:, nw:]) else None
        dU = dzg = dbg = None
        if n_p:
            nt = times.size
            dU = (inp.du if inp.du is not None else np.zeros((nt, m.inputs.size, n_p))).reshape(nrun + 1, s, -1, n_p)
            if inp.dw is not None:
                dzg = np.einsum("zw,twk->tzk", pm.Cg, inp.dw, optimize=True).reshape(nrun + 1, s, 2 * nz, n_p)
                if nA:
                    dbg = np.einsum("aw,twk->tak", pm.E1G, inp.dw[:, nw:], optimize=True).reshape(nrun + 1, s, nA, n_p)
        ncol = 1 + n_p
        vort = self._vortex
        if n_p:
            seed_z = bool(nA) or dzg is not None or vort is not None
            seed_u = inp.du is not None
            stage_tan = self._stage_tangent(seed_z, seed_u)
        nS_, nuA, nwf = self._n_out
        WF = np.zeros((nrun + 1, 2 * nw, ncol)) if nwf or vort is not None else None  # field at the step ends

        last: list = [np.zeros(0), None]
        rig = self._rigid

        def rhs(n: int, j: int, ys, yA, yh):
            z = np.zeros((2 * nz, ncol))
            if nA:
                z[:nz] = yh[:nz]
            z[:, 0] += zg[n, j]
            if dzg is not None:
                z[:, 1:] += dzg[n, j]
            tt = times[n, j]
            if vort is not None:  # the field by the kernel, its generalised loads into z
                y0 = ys[:, 0]
                wn, wnd = vort(y0[rig[0]], y0[rig[1]], y0[rig[2]], y0[rig[3]], tt, p,
                               tuple(ys[r, 1:] for r in rig) if n_p else None)
                z[:nz] += self._C0 @ wn
                z[nz:] += self._C1 @ wnd
                last[1] = (wn, wnd)
            if n_p:
                extra = ([z[:, 1:]] if seed_z else []) + ([dU[n, j]] if seed_u else [])
                F = stage_tan(ys[:, 0], z[:, 0], U[n, j], tt, p, ys[:, 1:], *extra)[0]
            else:
                F = self.stage(ys[:, 0], z[:, 0], U[n, j], tt, p)[0]
            last[0] = F
            fs = F[:nS].copy()
            if not nA:
                return fs, yA
            uA = F[nS:nS + nuA]
            sr = F[nS + nuA]  # speed ratio s and its tangents
            if pm.R_dense is not None:
                v = pm.R_dense @ yA
            else:
                v = pm.R_T @ yA
                v[pm.dense_rows] += yh[nz:]
            if nuA:
                v += pm.E[:, pm._e1] @ uA[pm._e1]
            # x_A' = s (R x_A + E1 etadot) + E2 etaddot + E1G wdot, and its tangent
            fA = sr[0] * v
            fA[:, 1:] += np.outer(v[:, 0], sr[1:])
            if nuA:
                fA += pm.E[:, ~pm._e1] @ uA[~pm._e1]
            if bg is not None:
                fA[:, 0] += bg[n, j]
            if dbg is not None:
                fA[:, 1:] += dbg[n, j]
            if nwf:
                fA += pm.E1G @ F[nS + nuA + 1 + nw:]
            if vort is not None:
                fA += self._E1G @ last[1][1]
            return fs, fA

        xs = np.zeros((nS, ncol))
        xs[:, 0] = self.x0_s
        xA = np.zeros((nA, ncol))
        xA[:, 0] = self.x0_A
        hA = pm.H @ xA
        XS = np.zeros((nrun + 1, nS, ncol))
        XA = np.zeros((nrun + 1, nA, ncol))
        XS[0], XA[0] = xs, xA

        def rhs0(n: int, ys, yA, yh):
            out = rhs(n, 0, ys, yA, yh)
            if vort is not None:
                WF[n, pm._w], WF[n, pm._wd] = last[1]
            elif WF is not None:
                WF[n] = last[0][nS + nuA + 1:].reshape(2 * nw, ncol)
            return out

        for n in range(nrun):
            f0 = rhs0(n, xs, xA, hA)
            xs, xA, hA = w_step(tab, lambda j, a, b, c: rhs(n, j, a, b, c), W.solve, (xs, xA, hA), f0, h)
            _check(xs[:, 0], float(self.point.trim.speed), "sensitivity run", (n + 1) * h)
            XS[n + 1], XA[n + 1] = xs, xA
            if (n + 1) % max(1, nrun // 10) == 0:
                if progress:
                    progress(f"t = {(n + 1) * h:.2f} / {t_end:.2f} s")
                if monitor:
                    monitor((n + 1) / nrun)
        if WF is not None:
            rhs0(nrun, xs, xA, hA)
        nt = nrun + 1
        tout = np.arange(nt) * h
        Uo = U[:nt, 0]
        if self.K is not None:
            Uo = Uo + (XS[:, :, 0] - self.x0_s) @ self.K.T
        Wo = Wg.reshape(nrun + 1, s, -1)[:nt, 0].copy()
        if WF is not None:
            Wo += WF[:, :, 0]
        nK = len(self.kidx)
        states = (XS[:, :, 0], XA[:, :, 0], Uo, Wo)
        vb = XS[:, pm._vb, 0]
        sv = np.linalg.norm(vb, axis=1) / pm.V0
        La = Wo[:, :nw] @ self._LA0G.T
        if nA:
            La = La + XA[:, :, 0] @ self._LD.T
        Lb = Wo[:, nw:] @ self._LA1G.T
        L = La / sv[:, None] + Lb / (sv * sv)[:, None]  # (:meth:`.PartitionedModel.lag_gust_loads`)
        if not n_p:
            Y = np.asarray(self.out.map(nt)(XS[:, :, 0].T, Uo.T, L.T)).T
            return SensitivityResult(tout, Y, None, self.names, time.perf_counter() - t0, states)
        Yv, Jv = self.out_jac.map(nt)(XS[:, :, 0].T, Uo.T, L.T)
        Y = np.asarray(Yv).T
        J = np.asarray(Jv).reshape(nK, nt, -1).transpose(1, 0, 2)  # (nt, nK, nS + nu + nL)
        nu = m.inputs.size
        i0, i1 = nS, nS + nu
        dXS = XS[:, :, 1:]
        dUo = dU[:nt, 0]
        if self.K is not None:
            dUo = dUo + np.einsum("us,tsp->tup", self.K, dXS)
        dY = np.einsum("tkv,tvp->tkp", J[:, :, :i0], dXS) + np.einsum("tkv,tvp->tkp", J[:, :, i0:i1], dUo)
        # L = La / s + Lb / s^2, La = A0G w + D x_A, Lb = A1G wdot, s = |V_B| / V0:
        # dL = (A0G dw + D dx_A) / s + A1G dwdot / s^2 - ds (La / s^2 + 2 Lb / s^3); the rows of
        # dy/dL are contracted with the matrices first (nK small)
        JL = J[:, :, i1:]
        ds = np.einsum("tv,tvp->tp", vb, dXS[:, pm._vb]) / (sv * pm.V0 * pm.V0)[:, None]
        gs = (np.einsum("tkl,tl->tk", JL, La) / sv[:, None] ** 2 + 2 * np.einsum("tkl,tl->tk", JL, Lb) / sv[:, None] ** 3)
        dY -= gs[:, :, None] * ds[:, None, :]
        if nA:
            gD = (JL.reshape(nt * nK, -1) @ self._LD).reshape(nt, nK, nA) / sv[:, None, None]
            dY += np.einsum("tka,tap->tkp", gD, XA[:, :, 1:])
        if self._w_tangents:
            dWs = []  # the panel gusts' tangents: of the inputs, of the field (views, not summed first)
            if inp.dw is not None:
                if not self.gust_tangents:
                    raise ValueError("the inputs give gust tangents: build the Sensitivity with gust_tangents=True")
                dWs.append(inp.dw.reshape(nrun + 1, s, 2 * nw, n_p)[:nt, 0])
            if WF is not None:
                dWs.append(WF[:, :, 1:])
            JLf = JL.reshape(nt * nK, -1)
            g0 = (JLf @ self._LA0G).reshape(nt, nK, nw) / sv[:, None, None]
            g1 = (JLf @ self._LA1G).reshape(nt, nK, nw) / sv[:, None, None] ** 2
            for dW in dWs:
                dY += np.einsum("tkw,twp->tkp", g0, dW[:, :nw]) + np.einsum("tkw,twp->tkp", g1, dW[:, nw:])
        return SensitivityResult(tout, Y, dY, self.names, time.perf_counter() - t0, states)


def ks_aggregate(values: np.ndarray, grad: np.ndarray | None, rho: float) -> tuple[float, np.ndarray | None]:
    """Kreisselmeier-Steinhauser aggregate ``KS = m + (1/rho) log sum_i exp(rho (v_i - m))``, ``m = max v``:
    a smooth upper bound of the peak, ``max v <= KS <= max v + log(N)/rho``; its gradient is the
    softmax-weighted mean of the ``grad`` rows (``values`` (N,), ``grad`` (N, n_p))."""
    v = np.asarray(values, float)
    mx = float(v.max())
    e = np.exp(rho * (v - mx))
    S = float(e.sum())
    ks = mx + np.log(S) / rho
    if grad is None:
        return ks, None
    return ks, (e / S) @ grad


__all__ = ["InputHistory", "Sensitivity", "SensitivityResult", "ks_aggregate"]
