"""Time simulation of the integral model from a trim point.

Input cases (control deflections are increments on the trim values, gusts act on the
lifting-surface collocation points with the delay of their streamwise position):

* ``elevator-doublet``, ``aileron-doublet``, ``rudder-doublet``: +A for one half period,
  -A for the next, then zero (``amplitude`` deg, ``period`` s; smoothed over 0.05 s so the
  integrator sees a continuous input);
* ``gust-1cos``: vertical 1-cos gust ``w = U/2 (1 - cos(pi s / H))`` for ``0 <= s <= 2H``,
  ``s`` = distance the panel has travelled into the gust, its front at the foremost panel at
  ``t = 0`` (``amplitude`` U in m/s, ``gradient`` H in m; frozen field, trim speed), entering the
  model as its component along the panel normals.

Integrators (``method``):

* ``ros34pw2`` (default): the partitioned model (:mod:`.partitioned`: small CasADi graph of the
  rigid/elastic part, linear lag system in numpy/scipy) with the Rosenbrock-W method ROS34PW2
  (Rang & Angermann 2005; 4 stages, order 3 for any W, L-stable, stiffly accurate) and
  ``W = I - gamma h J``, ``J`` the complete jacobian at the trim point applied through a chain LU
  and the Woodbury identity (:class:`~.partitioned.WSolver`): the one-piece method's W, with no
  coupling dropped, so its linear stability is that of the one-piece method with the exact
  jacobian (the lag system is linear with constant matrices: for it the method *is* a
  Rosenbrock method with the exact jacobian); the rigid-body nonlinearity sees a frozen W,
  which a W-method tolerates without loss of order. Outputs between steps: cubic Hermite
  interpolation of the step ends and their derivatives (free: the first stage). The default
  step resolves the input (:func:`step_size`: ``2H/V / 20`` for a gust, at most
  :data:`MAX_STEP` = 0.05 s; 0.01 s for doublets).
* ``ros2``: the same partitioned model with ROS2 (2 stages, order 2), ``substeps`` per output
  step (default 4): identical results to ``rosenbrock`` (same W, same stages).
* ``rosenbrock``: the previous one-piece ROS2 on the model's whole graph with a dense LU of W.
* ``cvodes``: CasADi's CVODES (BDF, Newton with the exact jacobian, rtol 1e-6; the reference).

Measured (``tests/test_integral_simulation.py``, coarse transport vs CVODES; the generic
transport vs ``ros34pw2`` at h = 2.5 ms; errors of the n_z and wing-root bending increments over
their peak increment): 1-cos gust, coarse transport, H = 40 m: ``ros34pw2`` h = 0.04 s 2.8e-4,
3.7e-3; h = 0.02 s 6.6e-5, 4.7e-4 (previous default ROS2, 4 x 5 ms: 6.5e-4, 9.3e-3); generic
transport, full wake, H = 60 m: h = 0.04 s 2.0e-4, 2.3e-3; h = 0.05 s (the default) 3.3e-4, 3.9e-3;
h = 0.06 s 5.1e-4, 6.0e-3 (reduced wake vs CVODES at h = 0.05 s: the same 3.3e-4, 3.9e-3);
H = 9 m (default h = 8.8 ms) 2.8e-4, 9.0e-4; H = 107 m, h = 0.06 s 6.1e-5, 1.0e-3. Elevator
doublet (coarse, 2 deg, 1 s): h = 0.01 s 5.9e-5, 1.2e-3; 0.02 s 5.6e-4, 9.8e-3; 0.04 s 1.5e-2,
7.2e-2 (the 0.05 s input smoothing must be resolved); previous default 3.7e-3, 8.0e-2.
The default step keeps both within the previous default's bands (0.1 % and 1 %).
Speed (``benchmarks/bench_integral.py``, generic transport, 3 s gust, outputs every 0.02 s, a
shared 2-core machine at load 3): full wake (4044 states) 8.8 simulated s per wall s (6.3 on
the first run of a model, which builds the partitioned graphs), reduced wake 12; the one-piece
ROS2 0.74 (reduced) and 0.0027 (full: its dense 4044 x 4044 jacobian), CVODES 0.04 (reduced)
and below 3e-4 (full). Per stage of the full-wake default: 0.25 ms for the small graph, 0.35 ms
for the lag algebra; per output 0.25 ms for the output graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..errors import SolverError
from ..flight.trim import RIGID_STATE
from ..outputs import atomic_path
from .linearise import IntegralTrim
from .partitioned import PartitionedModel

from ..choices import SIMULATION_INPUTS as INPUTS  # noqa: E402  (one list, also used by the CLI parser)


@dataclass
class Simulation:
    """Time histories: ``t`` (s), states ``x`` (nt, nx), outputs ``y`` (nt, ny), inputs ``u``."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    state_names: list[str]
    output_names: list[str]
    input_names: list[str]
    case: str

    def output(self, name: str) -> np.ndarray:
        return self.y[:, self.output_names.index(name)]


def _smooth_step(t, t0: float, width: float = 0.05, ops=ca):
    return 0.5 * (1 + ops.tanh((t - t0) / (0.25 * width)))


def input_expressions(point: IntegralTrim, case: str, amplitude: float, period: float, gradient: float, t,
                      ops=ca, history=None):
    """``u(t)`` and ``w(t)`` of an input case: symbolic (``ops = casadi``, ``t`` an MX scalar) or, with
    ``ops = numpy`` and ``t`` an array of ``nt`` times, the histories ``(nt, nu)`` and ``(nt, 2 nw)``
    (one definition for both; the partitioned integrators evaluate all stage times at once).
    ``case = "control-history"``: the increments of ``history``
    (:class:`~symaero.integral.control_history.ControlHistory`) on the trim controls."""
    m = point.model
    num = ops is np
    if num:
        t = np.asarray(t, float).reshape(-1, 1)
    u0 = np.asarray(point.trim.u, float)[None, :] if num else ca.DM(point.trim.u)
    u = u0 + 0.0 * t if num else u0
    w = np.zeros((t.shape[0], m.disturbance.size)) if num else ca.DM(m.zero_disturbance())
    if case.endswith("-doublet"):
        name = case.split("-")[0]
        if name not in m.control_names:
            raise ValueError(f"the model has no control '{name}' (it has: {', '.join(m.control_names)})")
        k = m.inputs.index(name)
        a = np.deg2rad(amplitude)
        sig = a * (_smooth_step(t, 0.0, ops=ops) - 2 * _smooth_step(t, 0.5 * period, ops=ops)
                   + _smooth_step(t, period, ops=ops))
        e = np.zeros(m.inputs.size)
        e[k] = 1.0
        u = u0 + (e[None, :] * sig if num else ca.DM(e) * sig)
    elif case == "wake-vortex":
        pass  # the disturbance depends on the state: :func:`simulate` evaluates the field
    elif case == "control-history":
        if history is None:
            raise ValueError("input 'control-history' needs a history (symaero.integral.control_history.ControlHistory)")
        history.check_controls(m.control_names)
        E = np.zeros((len(history.names), m.inputs.size))
        for i, n in enumerate(history.names):
            E[i, m.inputs.index(n)] = 1.0
        d = history.increments(t[:, 0] if num else t, ops=ops)
        u = u0 + (d @ E if num else ca.mtimes(ca.DM(E.T), d))
    elif case == "gust-1cos":
        x = m.surface_points()[:, 0]
        V = point.trim.speed  # the frozen field convects at the trim speed (not the build's V0)
        s = V * t - (x - x.min())
        H = gradient
        inside = (s >= 0) * (s <= 2 * H)
        nz = _gust_direction(m)  # the model's gust input is the normal component at the panels
        wv = nz * inside * 0.5 * amplitude * (1 - ops.cos(np.pi * s / H))
        wd = nz * inside * 0.5 * amplitude * (np.pi / H) * V * ops.sin(np.pi * s / H)
        w = np.hstack([wv, wd]) if num else ca.vertcat(wv, wd)
    else:
        raise ValueError(f"input '{case}' is not one of {', '.join(INPUTS)}")
    return u, w


from ..choices import SIMULATION_METHODS as METHODS  # noqa: E402

#: steps per output step of the ROS2 methods unless given (the previous default)
DEFAULT_SUBSTEPS = {"ros34pw2": 1, "ros2": 4, "rosenbrock": 4, "cvodes": 1}
#: default step of ``ros34pw2`` through a wake vortex pair, s: a panel crosses a 1.8 m core
#: (radius of peak velocity) in 0.036 s at 100 m/s; 0.01 s is within 1.2e-4 (n_z) of 0.0025 s
WAKE_VORTEX_STEP = 0.01
#: largest default step of ``ros34pw2``, s (module docstring)
MAX_STEP = 0.05


@dataclass(frozen=True)
class WTableau:
    """A Rosenbrock-W method in the form without jacobian-vector products
    (Hairer & Wanner, Solving ODE II, IV.7 (7.25), scaled by ``gamma``):

    ``W u_i = h f(t_n + c_i h, x_n + sum_j a_ij u_j) + sum_j g_ij u_j``, ``W = I - gamma h J``,
    ``x_{n+1} = x_n + sum_i m_i u_i``.

    Time enters as a state whose jacobian column is zero (a W-method may use any ``J``), which
    sets the stage times ``c_i``.
    """

    name: str
    gamma: float
    a: np.ndarray
    g: np.ndarray
    m: np.ndarray
    order: int

    @classmethod
    def from_rosenbrock(cls, name: str, alpha: np.ndarray, Gamma: np.ndarray, b: np.ndarray, order: int) -> "WTableau":
        """From the classical coefficients ``alpha_ij``, ``gamma_ij`` (diagonal ``gamma``), ``b_i``."""
        gam = float(Gamma[0, 0])
        Gi = np.linalg.inv(Gamma)
        return cls(name, gam, gam * alpha @ Gi, gam * (np.eye(len(b)) / gam - Gi), gam * b @ Gi, order)

    @property
    def stages(self) -> int:
        return self.m.size

    @property
    def c(self) -> np.ndarray:
        """Stage times in units of ``h`` (the time state's increments ``u_i = h + sum g_ij u_j``)."""
        s = self.stages
        ut = np.zeros(s)
        for i in range(s):
            ut[i] = 1.0 + self.g[i, :i] @ ut[:i]
        return np.array([self.a[i, :i] @ ut[:i] for i in range(s)])


#: ROS2 of Verwer, Spee, Blom & Hundsdorfer (1999): 2 stages, order 2 for any W, L-stable
ROS2 = WTableau("ros2", 1.0 + 1.0 / np.sqrt(2.0), np.array([[0.0, 0.0], [1.0, 0.0]]),
                np.array([[0.0, 0.0], [-2.0, 0.0]]), np.array([1.5, 0.5]), 2)
#: ROS34PW2 of Rang & Angermann (2005, BIT 45): 4 stages, order 3 as a W-method, L-stable,
#: stiffly accurate
ROS34PW2 = WTableau.from_rosenbrock(
    "ros34pw2",
    np.array([[0.0, 0, 0, 0], [0.87173304301691801, 0, 0, 0], [0.84457060015369423, -0.11299064236484185, 0, 0],
              [0.0, 0.0, 1.0, 0]]),
    np.array([[0.435866521508459, 0, 0, 0], [-0.87173304301691801, 0.435866521508459, 0, 0],
              [-0.90338057013044082, 0.054180672388095326, 0.435866521508459, 0],
              [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, 0.435866521508459]]),
    np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.435866521508459]), 3)


def _check(X: np.ndarray, speed: float, case: str, t: float) -> None:
    if not np.all(np.isfinite(X)):
        raise SolverError(f"simulation of '{case}' diverged near t = {t:.2f} s (non-finite states)")
    V = np.linalg.norm(np.atleast_2d(X)[:, RIGID_STATE["V_B"]], axis=1)  # (every state begins with the rigid one)
    if np.any(V < 0.3 * speed) or np.any(V > 3.0 * speed):
        raise SolverError(f"simulation of '{case}' diverged near t = {t:.2f} s (airspeed {V.min():.1f}...{V.max():.1f} m/s)")


def rosenbrock_w(f, J0: np.ndarray, x0: np.ndarray, grid: np.ndarray, substeps: int, progress, check) -> np.ndarray:
    """Two-stage Rosenbrock-W method ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999, SIAM J. Sci.
    Comput. 20) on the whole state with a dense LU of ``W`` (method ``"rosenbrock"``, the
    one-piece baseline of the partitioned methods): second order for any matrix ``J``, here
    the exact jacobian at the trim point, factorised once per step size; L-stable.

    ``x_{n+1} = x_n + 3/2 h k1 + 1/2 h k2``, ``W k1 = f(t_n, x_n)``,
    ``W k2 = f(t_n + h, x_n + h k1) - 2 k1``, ``W = I - gamma h J``, ``gamma = 1 + 1/sqrt(2)``.
    """
    gamma = ROS2.gamma
    n = x0.size
    out = [x0]
    x = x0.copy()
    lu_cache: dict[float, tuple] = {}
    for i in range(grid.size - 1):
        h = (grid[i + 1] - grid[i]) / substeps
        key = round(h, 14)
        if key not in lu_cache:
            lu_cache[key] = sla.lu_factor(np.eye(n) - gamma * h * J0)
        lu = lu_cache[key]
        t = grid[i]
        for _ in range(substeps):
            k1 = sla.lu_solve(lu, f(t, x))
            k2 = sla.lu_solve(lu, f(t + h, x + h * k1) - 2.0 * k1)
            x = x + h * (1.5 * k1 + 0.5 * k2)
            t += h
        check(x, grid[i + 1])
        out.append(x.copy())
        if progress and (i + 1) % max(1, (grid.size - 1) // 10) == 0:
            progress(f"t = {grid[i + 1]:.2f} / {grid[-1]:.2f} s")
    return np.array(out)


class GustRate:
    """``E1G wdot(t)`` of the 1-cos gust without the ``(nA, n_panels)`` product at every stage.

    A frozen 1-cos field reaches panel ``j`` with the delay ``tau_j = (x_j - x_min) / V``; inside
    the gust ``wdot_j = A n_j sin(Omega (t - tau_j))`` with ``A = U Omega / 2``, ``Omega = pi V / H``
    (``n_j`` the vertical component of the panel normal, :func:`input_expressions`), so
    ``E1G wdot = A [sin(Omega t) S_c - cos(Omega t) S_s]`` with ``S_c = sum_j E1G_j n_j cos(Omega tau_j)``
    over the panels inside, which are a contiguous run in the ``tau`` order
    (``t - 2H/V <= tau_j <= t``): two differences of prefix sums per time (exact algebra).
    """

    def __init__(self, pm: PartitionedModel, amplitude: float, gradient: float, speed: float | None = None) -> None:
        m = pm.model
        V = float(m.speed if speed is None else speed)  # trim speed
        x = m.surface_points()[:, 0]
        tau = (x - x.min()) / V
        nrm = _gust_direction(m)
        self.omega = np.pi * V / gradient
        self.A = 0.5 * amplitude * self.omega
        self.window = 2.0 * gradient / V
        o = np.argsort(tau, kind="stable")
        self.tau = tau[o]
        key = "_gust_rate_columns"
        if getattr(pm, key, None) is None:  # (n_panels, nA): E1G columns in the tau order, per unit vertical gust
            setattr(pm, key, np.ascontiguousarray((pm.E1G[:, o] * nrm[o][None, :]).T))
        ET = getattr(pm, key)
        z = np.zeros((1, pm.nA))
        # prefix sums as rows (contiguous): Pc[k] = sum of the first k panels in the tau order
        self.Pc = np.vstack([z, np.cumsum(ET * np.cos(self.omega * self.tau)[:, None], axis=0)])
        self.Ps = np.vstack([z, np.cumsum(ET * np.sin(self.omega * self.tau)[:, None], axis=0)])

    def __call__(self, t: float) -> np.ndarray | None:
        hi = int(np.searchsorted(self.tau, t, side="right"))
        lo = int(np.searchsorted(self.tau, t - self.window, side="left"))
        if hi <= lo:
            return None
        return self.A * (np.sin(self.omega * t) * (self.Pc[hi] - self.Pc[lo])
                         - np.cos(self.omega * t) * (self.Ps[hi] - self.Ps[lo]))


def _gust_direction(m) -> np.ndarray:
    """Vertical component of the lifting-panel normals (the gust input per unit vertical gust)."""
    return np.asarray(m.surface_normals(), float)[:, 2]


def step_size(method: str, case: str, dt_out: float, t_end: float, substeps: int | None, step: float | None,
              speed: float, gradient: float) -> float:
    """Integration step ``h`` (``t_end`` divided into equal steps of at most the requested one).

    ``step`` (s) if given, else ``dt_out / substeps``; default (both None): ``dt_out /``
    :data:`DEFAULT_SUBSTEPS` for ``ros2``, and for ``ros34pw2`` a step that resolves the input -
    5 steps over the 0.05 s smoothing of a doublet's steps, 20 over a gust's duration ``2H/V`` -
    and at most :data:`MAX_STEP` (measured accuracy: module docstring). ``ros34pw2`` outputs
    between steps by Hermite interpolation, so ``h`` need not divide ``dt_out``.
    """
    if step is not None:
        if not step > 0:
            raise ValueError("the integration step must be positive")
        target = float(step)
    elif substeps is not None:
        target = dt_out / max(1, int(substeps))
    elif method == "ros34pw2":
        if case == "wake-vortex":
            target = WAKE_VORTEX_STEP
        else:
            # 5 steps over a doublet's 0.05 s smoothing; a control history's corners as a doublet's
            target = min(MAX_STEP, 0.05 / 5 if case.endswith("-doublet") or case == "control-history"
                         else 2 * gradient / speed / 20)
    else:
        target = dt_out / DEFAULT_SUBSTEPS[method]
    if method != "ros34pw2":  # steps end on the output times
        return dt_out / int(np.ceil(dt_out / target - 1e-9))
    return t_end / int(np.ceil(t_end / target - 1e-9))


def w_step(tab: WTableau, rhs, solve, x: tuple, f0: tuple, h: float) -> tuple:
    """One step of a Rosenbrock-W method on a state in blocks (tuples of arrays).

    ``rhs(j, *y)`` is ``f`` at stage ``j``'s time (``t_n + c_j h``) and state ``y``; ``solve(*b)`` applies
    ``W^-1``; ``f0 = f(t_n, x_n)`` (stage 1, shared with the dense output). ``x`` and ``solve`` may
    have trailing blocks that ``rhs`` has not: fixed linear images of the solution (``H x_A``),
    carried through the same linear combinations.
    """
    s = tab.stages
    U: list[tuple] = []
    for j in range(s):
        if j == 0:
            fj = f0
        else:
            y = tuple(xb + sum(tab.a[j, l] * U[l][b] for l in range(j) if tab.a[j, l]) for b, xb in enumerate(x))
            fj = rhs(j, *y)
        bj = tuple(h * fb + sum(tab.g[j, l] * U[l][b] for l in range(j) if tab.g[j, l]) for b, fb in enumerate(fj))
        U.append(tuple(solve(*bj)))
    return tuple(xb + sum(tab.m[j] * U[j][b] for j in range(s)) for b, xb in enumerate(x))


def _buffered(f: ca.Function):
    """``f(x_s, t)`` evaluated in preallocated buffers (a call with numpy arguments costs ~0.1 ms
    more; the field forcing is evaluated at every stage); returns copies of the outputs."""
    io = [np.zeros(f.nnz_in(k)) for k in range(f.n_in())] + [np.zeros(f.nnz_out(k)) for k in range(f.n_out())]
    buf, ev = f.buffer()
    for k in range(f.n_in() + f.n_out()):
        (buf.set_arg if k < f.n_in() else buf.set_res)(k if k < f.n_in() else k - f.n_in(), memoryview(io[k]))
    n_in = f.n_in()

    def call(xs, t):
        io[0][:] = xs
        io[1][:] = t
        ev()
        _ = buf  # the buffer lives as long as this closure
        return tuple(v.copy() for v in io[n_in:])

    return call


def integrate_partitioned(pm: PartitionedModel, tableau: WTableau, x0: np.ndarray, u_ref: np.ndarray,
                          t_out: np.ndarray, h, inputs, gust_rate=None, progress=None,
                          check=None, field_forcing=None, controller=None) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-step Rosenbrock-W integration of the partitioned model (:mod:`.partitioned`).

    ``W = I - gamma h J`` with ``J`` the complete jacobian at ``x0``, ``u_ref`` (:class:`~.partitioned.WSolver`,
    factorised once). The states at the output times ``t_out`` (uniform, starting at 0) are the
    step end points or, between them, the cubic Hermite interpolant of the end points and their
    derivatives (the first stage of every step evaluates ``f(t_n, x_n)``: free; error ``O(h^4)``).
    ``gust_rate(t)`` gives ``E1G wdot`` (:class:`GustRate`); without it the product is formed.
    ``field_forcing`` (:meth:`~.partitioned.PartitionedModel.field_forcing`): an atmospheric field
    evaluated at every stage from the stage state (wake vortex encounter).
    ``h`` is one step length or the sequence of step lengths (ending at ``t_out[-1]``; one W per
    distinct length). ``controller(t_n, x_s) -> u`` (optional): a sampled-data control law whose
    input vector is held over each step (zero-order hold; it replaces ``inputs``' controls).
    Returns ``(X_s, X_A)`` at ``t_out``.
    """
    nS = pm.nS
    tab = tableau
    if isinstance(field_forcing, ca.Function):
        field_forcing = _buffered(field_forcing)
    if np.ndim(h) == 0:
        nsteps = int(np.ceil(t_out[-1] / h - 1e-9))
        hs = np.full(nsteps, float(h))
        starts = np.arange(nsteps + 1) * float(h)
    else:
        hs = np.asarray(h, float)
        nsteps = hs.size
        starts = np.concatenate([[0.0], np.cumsum(hs)])
    xs0, xA0 = pm.layouts.split_lag(np.asarray(x0, float))
    Ws = {hv: pm.w_solver(tab.gamma * hv, xs0, u_ref) for hv in np.unique(hs)}
    c = tab.c
    times = starts[:, None] + c[None, :] * np.append(hs, hs[-1])[:, None]  # stage times of each step (and one more)
    U, Wg = inputs(times.ravel())
    F = pm.forcing(U, Wg, rates=gust_rate is None)
    s = tab.stages
    zg = F.z_gust.reshape(nsteps + 1, s, -1)
    Uu = F.u.reshape(nsteps + 1, s, -1)
    if controller is not None:
        Uu = Uu.copy()
    bg = None if F.b_gust is None else F.b_gust.reshape(nsteps + 1, s, -1)

    def rhs(xs_, xA_, hA_, n, j):
        b = gust_rate(times[n, j]) if gust_rate is not None else (None if bg is None else bg[n, j])
        z = zg[n, j]
        if field_forcing is not None:
            zf, wdf, _ = field_forcing(xs_, times[n, j])
            z = z + np.asarray(zf).ravel()
            if pm.nA:
                bf = pm.E1G @ np.asarray(wdf).ravel()
                b = bf if b is None else b + bf
        return pm.rhs(xs_, xA_, Uu[n, j], z, b, hA_)

    xs, xA = xs0.copy(), xA0.copy()
    hA = pm.H @ xA  # carried along: the solve returns H v_A with v_A
    XS = np.zeros((t_out.size, nS))
    XA = np.zeros((t_out.size, pm.nA))
    XS[0], XA[0] = xs, xA
    k_out = 1
    if controller is not None:
        Uu[0] = controller(0.0, xs)
    f0 = rhs(xs, xA, hA, 0, 0)
    for n in range(nsteps):
        h = hs[n]
        xs1, xA1, hA1 = w_step(tab, lambda j, ys, yA, yh: rhs(ys, yA, yh, n, j), Ws[h].solve, (xs, xA, hA), f0, h)
        t1 = starts[n + 1]
        if check:
            check(xs1, t1)
        if controller is not None:
            Uu[n + 1] = controller(t1, xs1)
        f1 = rhs(xs1, xA1, hA1, n + 1, 0)
        while k_out < t_out.size and t_out[k_out] <= t1 + 1e-9 * h:
            th = (t_out[k_out] - starts[n]) / h
            h00, h10, h01, h11 = 2 * th**3 - 3 * th**2 + 1, th**3 - 2 * th**2 + th, -2 * th**3 + 3 * th**2, th**3 - th**2
            XS[k_out] = h00 * xs + h10 * h * f0[0] + h01 * xs1 + h11 * h * f1[0]
            XA[k_out] = h00 * xA + h10 * h * f0[1] + h01 * xA1 + h11 * h * f1[1]
            k_out += 1
        xs, xA, hA, f0 = xs1, xA1, hA1, f1
        if progress and (n + 1) % max(1, nsteps // 10) == 0:
            progress(f"t = {t1:.2f} / {t_out[-1]:.2f} s")
    return XS, XA


def simulate(point: IntegralTrim, case: str, duration: float, dt_out: float = 0.02, amplitude: float = 1.0,
             period: float = 2.0, gradient: float = 50.0, progress=None, method: str = "ros34pw2",
             substeps: int | None = None, step: float | None = None, encounter=None, history=None) -> Simulation:
    """Integrate the integral model from the trim point under an input case (module docstring).

    ``method``: ``"ros34pw2"`` (default) or ``"ros2"``: :func:`integrate_partitioned`;
    ``"rosenbrock"``: the one-piece ROS2 :func:`rosenbrock_w` (dense LU of the whole ``W``; the
    previous default, kept as a baseline); ``"cvodes"``: CasADi's CVODES (BDF, Newton with the
    exact jacobian; adaptive, the reference). The step: ``substeps`` per output step, or
    ``step`` (s; rounded to a divisor or a multiple of ``dt_out``), default :func:`step_size`.
    ``case = "wake-vortex"`` flies through the vortex pair of ``encounter``
    (:class:`~symaero.integral.encounter.WakeEncounter`, evaluated at the panels' actual earth
    positions at every stage). ``case = "control-history"`` applies ``history``
    (:class:`~symaero.integral.control_history.ControlHistory`).
    """
    m = point.model
    field = None
    if case == "wake-vortex":
        if encounter is None:
            raise ValueError("input 'wake-vortex' needs an encounter (symaero.integral.encounter.WakeEncounter)")
        field = encounter.field(point.trim.altitude)
    if duration <= 0 or dt_out <= 0:
        raise ValueError("duration and output step must be positive")
    if method not in METHODS:
        raise ValueError(f"method '{method}' is not one of {', '.join(METHODS)}")
    grid = np.arange(0.0, duration + 0.5 * dt_out, dt_out)
    V = point.trim.speed
    h = step_size(method, case, dt_out, float(grid[-1]), substeps, step, V, gradient)
    sub = int(round(dt_out / h))
    say = progress or (lambda msg: None)
    x0 = np.asarray(point.trim.x, float)
    if method in ("ros34pw2", "ros2"):
        pm = PartitionedModel.of(m)
        def inputs(times):
            return input_expressions(point, case, amplitude, period, gradient, times, ops=np, history=history)

        inputs(np.zeros(1))  # bad case names raise here
        rate = GustRate(pm, amplitude, gradient, V) if case == "gust-1cos" and pm.nA else None
        ff = pm.field_forcing(field) if field is not None else None
        XS, XA = integrate_partitioned(pm, ROS34PW2 if method == "ros34pw2" else ROS2, x0,
                                       np.asarray(point.trim.u, float), grid, h, inputs, rate, say,
                                       lambda xx, tt: _check(xx, V, case, tt), field_forcing=ff)
        U, Wg = inputs(grid)
        if ff is not None:
            Wg = np.asarray(ff.map(grid.size)(XS.T, grid[None, :])[2]).T
        Y = pm.outputs(XS, XA, U, Wg)
        return Simulation(grid, np.hstack([XS, XA]), Y, U, m.state.names, m.outputs.names, m.input_names, case)
    t = ca.MX.sym("t")
    x = ca.MX.sym("x", m.state.size)
    u, w = input_expressions(point, case, amplitude, period, gradient, t, history=history)
    if field is not None:
        w = m.field_disturbance(field, x, t)
    xdot, y = _call(m, x, u, w)
    ode = {"x": x, "t": t, "ode": xdot}
    yf = ca.Function("y", [x, t], [y, u])
    if method == "rosenbrock":
        fx = ca.Function("f", [t, x], [xdot])
        J0 = np.asarray(ca.Function("J", [t, x], [ca.jacobian(xdot, x)])(0.0, x0))
        X = rosenbrock_w(lambda tt, xx: np.asarray(fx(tt, xx)).ravel(), J0, x0, grid, sub, say,
                         lambda xx, tt: _check(xx, V, case, tt))
        return _outputs(X, grid, yf, m, case)
    xs = [x0]
    chunk = max(1, int(round(1.0 / dt_out)))  # one simulated second per integrator call
    i = 0
    while i < grid.size - 1:
        j = min(i + chunk, grid.size - 1)
        F = ca.integrator("sim", "cvodes", ode, float(grid[i]), list(grid[i + 1:j + 1]),
                          {"abstol": 1e-8, "reltol": 1e-6, "max_num_steps": 20000})
        try:
            res = F(x0=xs[-1])
        except RuntimeError as exc:
            raise SolverError(f"simulation of '{case}' failed at t = {grid[i]:.2f} s: {str(exc).splitlines()[0]}") from None
        X = np.asarray(res["xf"]).T
        _check(X, V, case, grid[j])
        xs.extend(X)
        say(f"t = {grid[j]:.2f} / {duration:.2f} s")
        i = j
    return _outputs(np.array(xs), grid, yf, m, case)


def _call(m, x, u, w):
    """``(xdot, y)`` of the model's Function, called by keyword (extra inputs keep their defaults)."""
    r = m.function(x=x, u=u, w=w)
    return r["xdot"], r["y"]


def _outputs(X: np.ndarray, grid: np.ndarray, yf, m, case: str) -> Simulation:
    Y, U = yf.map(grid.size)(X.T, grid[None, :])
    return Simulation(grid, X, np.asarray(Y).T, np.asarray(U).T, m.state.names, m.outputs.names, m.input_names, case)


def write_netcdf(sim: Simulation, path: str, attrs: dict | None = None) -> None:
    """Write a simulation to a netCDF (classic) file: dimensions ``time``, ``state``, ``output``,
    ``input``; variables ``x``, ``y``, ``u`` and the name tables as character arrays.

    The file is written atomically (:func:`symaero.outputs.atomic_path`): a temporary beside
    ``path`` is filled and renamed over ``path`` when complete, so an interrupt leaves the old
    file or the complete new one."""
    from scipy.io import netcdf_file

    def chars(names):
        n = max(len(s) for s in names)
        return np.array([list(s.ljust(n)) for s in names], dtype="S1")

    with atomic_path(path) as tmp, netcdf_file(tmp, "w") as f:
        for k, v in (attrs or {}).items():
            setattr(f, k, v)
        f.createDimension("time", sim.t.size)
        for dim, names in (("state", sim.state_names), ("output", sim.output_names), ("input", sim.input_names)):
            f.createDimension(dim, len(names))
            c = chars(names)
            f.createDimension(f"{dim}_strlen", c.shape[1])
            v = f.createVariable(f"{dim}_names", "S1", (dim, f"{dim}_strlen"))
            v[:] = c
        vt = f.createVariable("time", "d", ("time",))
        vt[:] = sim.t
        vt.units = "s"
        for name, dims, data in (("x", ("time", "state"), sim.x), ("y", ("time", "output"), sim.y),
                                 ("u", ("time", "input"), sim.u)):
            v = f.createVariable(name, "d", dims)
            v[:] = data


# the figures live in .plots (one concept per module); re-exported here for existing callers
from .plots import plot_simulation  # noqa: E402,F401
