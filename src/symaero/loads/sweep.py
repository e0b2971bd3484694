"""Running a set of wake vortex encounters: one model build per process, results as xarray.

:class:`SweepConfig` says which model, flight point and incremental model (seed table 5.1) a
sweep uses; :func:`sweep_model` builds it once per process (:class:`SweepModel`: the integral
model, its trim, the partitioned form, the autopilot gains and **one** CasADi graph of the wake
field at the panels whose encounter parameters are graph inputs, so no case builds anything).
:meth:`SweepModel.run` simulates one :class:`~.cases.EncounterCase` with the partitioned
Rosenbrock-W integrator (:func:`symaero.integral.simulate.integrate_partitioned`).

Steps and sampling (measured on the coarse transport, Model 1, Psi_V = 30/60/90 deg, against
uniform 0.005 s steps and outputs): the wake's field varies on the scale of the core radius
(1.8 m, 0.018 s at 102 m/s) only near the cores. The integrator takes the fine step
:attr:`SweepConfig.fine_step` (0.02 s; four stages sample the field every 5 ms) while any lifting
panel, flown along the undisturbed path, is within :attr:`SweepConfig.near` (20 m) of a core
axis, and the coarse step ``coarse_step`` (0.04 s) elsewhere: the histories at the output times
then differ by at most 1.6e-3 of their peaks (the same with a 0.01 s fine step or a 40 m or 10 m
window; an 0.08 s coarse step gives 5e-3), and Psi_V = 30 deg takes 309 steps instead of the 936
of uniform 0.01 s steps (``simulate --input wake-vortex``). The integration step is not
what limits an envelope; the output sampling is: the peak of a load lasts a few hundredths of a
second in a symmetric crossing, so with outputs every 0.02 s the peaks of CL and n_z at the CG
come out up to 17 % low and the wing-root shear 8.5 %; every 0.01 s (the default ``dt_out``) 4.4 %
(CL, n_z at the CG) and 2.9 % (wing-root shear), wing-root bending and torque 0.7 %; use
``dt_out = 0.005`` for the sharpest quantities.

Results (:class:`CaseResult`): outputs at the output times as increments over the trim values
(SI), float32: every output of the integral model (loads at the monitor stations ``_Fx ..
_Mz``, load factors ``n_x/n_y/n_z_<accelerometer>``, ``CL``, ...), the moment coefficients
``Cm``, ``Cl``, ``Cn`` (body-axis aerodynamic moments about the CG over ``q S c`` / ``q S b`` at
the trim dynamic pressure) the control deflections ``delta_<control>`` (rad) and the flight path: ``height`` and
``cross_track`` deviations (m) and the Euler angles ``phi``, ``theta``, ``psi`` (rad).
:func:`to_dataset` stacks results into the ``xarray.Dataset`` of ``cases.nc`` (dims ``case``,
``time``; shorter cases padded with NaN).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import __version__
from ..flight.disturbance_fields import body_points
from ..flight.rigid_body import T_BG
from .autopilot import AutopilotController, actuator_limits, design_autopilot
from .cases import N_PARAMETERS, EncounterCase, symbolic_pair


@dataclass(frozen=True)
class SweepConfig:
    """What a sweep runs on (hashable; each worker builds one :class:`SweepModel` per config).

    ``model``: model file path or embedded name; ``incremental_model``: seed table 5.1 (1-4);
    ``speed`` None = ``[flight].speed``; ``dt_out`` output step (s); ``fine_step`` /
    ``coarse_step`` / ``near``: integration steps near the wake and elsewhere (module docstring);
    ``ageing``: the cores keep ageing during the crossing (default fixed age, as in the seed);
    ``duration``: simulated time of every case (None: :meth:`SweepModel.duration` per case);
    ``options``: further :class:`~symaero.integral.model.IntegralOptions` overrides as
    ``(key, value)`` pairs (coarse test variants).
    """

    model: str
    incremental_model: int = 1
    speed: float | None = None
    altitude: float = 0.0
    dt_out: float = 0.01
    fine_step: float = 0.02
    coarse_step: float = 0.04
    near: float = 20.0
    ageing: bool = False
    options: tuple = ()
    duration: float | None = None

    def __post_init__(self) -> None:
        r = self.coarse_step / self.fine_step
        if not (self.fine_step > 0 and abs(r - round(r)) < 1e-9 and round(r) >= 1):
            raise ValueError("coarse_step must be a positive multiple of fine_step")
        q = self.coarse_step / self.dt_out
        if not (self.dt_out > 0 and abs(q - round(q)) < 1e-9 and round(q) >= 1):
            raise ValueError("coarse_step must be a multiple of the output step dt_out")

    def digest(self) -> str:
        """Hash of the configuration and the package version (a ``--resume`` must match it)."""
        d = dataclasses.asdict(self)
        from ..model.loader import resolve_model_path

        try:
            d["model_file"] = hashlib.sha256(resolve_model_path(self.model).read_bytes()).hexdigest()
        except Exception:  # noqa: BLE001 - the model is reported by the build itself
            pass
        d["version"] = __version__
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass
class CaseResult:
    """One simulated encounter: ``t`` (nt,), ``Y`` (nt, ny) increments over trim (float32)."""

    case: EncounterCase
    t: np.ndarray
    Y: np.ndarray
    names: list[str]
    wall: float
    worker: str = ""
    cpu: float = 0.0


class SweepModel:
    """The integral model of a :class:`SweepConfig`, built and trimmed once (module docstring)."""

    def __init__(self, config: SweepConfig, progress=None) -> None:
        from ..integral.cache import build_or_load
        from ..integral.linearise import trim_integral
        from ..integral.model import IntegralOptions
        from ..integral.partitioned import PartitionedModel
        from ..model import load_model

        t0 = time.perf_counter()
        self.config = config
        self.model_def = md = load_model(config.model)
        speed = md.flight.speed if config.speed is None else config.speed
        opts = IntegralOptions.from_model(md, incremental_model=config.incremental_model, **dict(config.options))
        self.im = m = build_or_load(md, speed, config.altitude, opts, progress=progress)  # one build per worker
        self.point = trim_integral(m)
        self.pm = pm = PartitionedModel.of(m)
        self.speed = float(self.point.trim.speed)
        self.altitude = float(self.point.trim.altitude)
        # one graph of the field at the panels for every case: parameters p as graph input
        xs = ca.MX.sym("x_s", pm.nS)
        t = ca.MX.sym("t")
        p = ca.MX.sym("p", N_PARAMETERS)
        w = m.field_disturbance(symbolic_pair(p, self.altitude, config.ageing), ca.vertcat(xs, ca.DM.zeros(pm.nA)), t)
        self.field = ca.Function("wake_field", [xs, t, p], [ca.mtimes(ca.DM(pm.Cg), w), w[m.disturbance["w_gust_dot"]], w],
                                 ["x_s", "t", "p"], ["z_gust", "wdot", "w"])
        # buffers sized by the graph itself (z_gust: {Phi^T A0G w; Phi^T A1G wdot}, 2 nz rows)
        self._fio = [np.zeros(self.field.nnz_in(k)) for k in range(3)] + [np.zeros(self.field.nnz_out(k)) for k in range(3)]
        self._fbuf, self._feval = self.field.buffer()
        for k in range(3):
            self._fbuf.set_arg(k, memoryview(self._fio[k]))
        for k in range(3):
            self._fbuf.set_res(k, memoryview(self._fio[3 + k]))
        # aircraft points for the step schedule and the default durations (body axes about the CG)
        pts = m.surface_points()
        self.points_body = body_points(pts, m.cg)
        self.aft = float(pts[:, 0].max() - m.cg[0])
        self.half_span = float(np.abs(pts[:, 1]).max())
        # trim outputs in still air (the increments' reference)
        x0 = np.asarray(self.point.trim.x, float)
        u0 = np.asarray(self.point.trim.u, float)
        self.y_trim = np.asarray(pm.f_y(m.layouts.split_lag(x0)[0], u0, np.zeros(pm.Phi.shape[0]))).ravel()
        self.output_names = list(m.outputs.names)
        # outputs of many samples: the graph without the station block, then S_mon L_g as one
        # product (the station block is most of the output graph's cost)
        xs_, u_, L_ = ca.MX.sym("x_s", pm.nS), ca.MX.sym("u", m.inputs.size), ca.MX.sym("L", pm.Phi.shape[0])
        ex = m.lag_equations(xs_, u_, L_)
        self._f_out = ca.Function("outputs", [xs_, u_, L_], [ex["y_other"], ex["L_g"]])
        mon = set(station_rows := [i for i, n in enumerate(self.output_names)
                                   if any(n.startswith(st.name + "_") for st in m.stations)])
        self._station_rows = np.array(station_rows, int)
        self._other_rows = np.array([i for i in range(len(self.output_names)) if i not in mon], int)
        self._S_mon = np.asarray(m.S_mon, float)
        self.control_names = list(m.control_names)
        ref = md.reference
        self.q_trim = float(m.dynamic_pressure)
        self._moment_rows = [self.output_names.index(n) for n in ("Mx", "My", "Mz")]
        self._moment_scale = np.array([ref.S * ref.b, ref.S * ref.c, ref.S * ref.b]) * self.q_trim
        sn = list(m.state.names)
        self._path_rows = [sn.index(n) for n in ("r_D", "r_E", "phi", "theta", "psi")]
        self.names = (self.output_names + ["Cl", "Cm", "Cn"] + [f"delta_{c}" for c in self.control_names]
                      + ["height", "cross_track", "phi", "theta", "psi"])
        self.limits = actuator_limits(md, self.control_names)
        self._design = None
        self.build_seconds = time.perf_counter() - t0

    @property
    def autopilot(self):
        """The LQR autopilot of 5.4 (designed on first use, once per model)."""
        if self._design is None:
            self._design = design_autopilot(self.point)
        return self._design

    # -- one case ------------------------------------------------------------------------------
    def _field_forcing(self, p: np.ndarray):
        io = self._fio
        io[2][:] = p

        def ff(xs, t):
            io[0][:] = xs
            io[1][0] = t
            self._feval()
            return io[3].copy(), io[4].copy(), None

        return ff

    def core_distance(self, case: EncounterCase, times: np.ndarray) -> np.ndarray:
        """Smallest distance (m) of any lifting panel from a core axis along the undisturbed path."""
        pair = case.field(self.altitude)
        th = float(self.point.trim.theta)
        R = np.asarray(T_BG(0.0, th, 0.0).full())
        P = self.points_body @ R  # earth offsets of the panels (level path, heading north)
        gam = float(self.point.trim.gamma)
        out = np.full(times.size, np.inf)
        for v in pair.vortices:
            e = np.array([np.cos(v.elevation) * np.cos(v.azimuth), np.cos(v.elevation) * np.sin(v.azimuth),
                          -np.sin(v.elevation)])
            a = np.asarray(v.point, float)
            base = P - a[None, :]
            for i, t in enumerate(times):  # a few hundred instants; the panels are a numpy block
                d = base + np.array([self.speed * t * np.cos(gam), 0.0, -self.altitude - self.speed * t * np.sin(gam)])
                c = np.cross(d, e)
                out[i] = min(out[i], float(np.sqrt((c * c).sum(axis=1)).min()))
        return out

    def steps(self, case: EncounterCase, duration: float) -> np.ndarray:
        """Step lengths: fine near the cores, coarse elsewhere (module docstring); they end on a
        multiple of the coarse step at or after ``duration``."""
        H, hf = self.config.coarse_step, self.config.fine_step
        n = int(np.ceil(duration / H - 1e-9))
        edges = np.arange(n + 1) * H
        d = self.core_distance(case, edges)
        near = (d[:-1] < self.config.near) | (d[1:] < self.config.near)
        k = int(round(H / hf))
        return np.concatenate([np.full(k, hf) if nr else np.array([H]) for nr in near])

    def duration(self, case: EncounterCase) -> float:
        """Default simulated time of a case (:meth:`~.cases.EncounterCase.duration`)."""
        return case.duration(self.speed, self.aft, self.half_span)

    def run(self, case: EncounterCase, duration: float | None = None) -> CaseResult:
        """Simulate one encounter (open loop, or with the autopilot if ``case.autopilot``)."""
        from ..integral.simulate import ROS34PW2, _check, input_expressions, integrate_partitioned

        t0, c0 = time.perf_counter(), time.process_time()
        if case.ageing != self.config.ageing:
            raise ValueError(f"case {case.name}: ageing {case.ageing} but the sweep graph has {self.config.ageing}")
        if duration is None:
            duration = self.config.duration
        T = self.duration(case) if duration is None else float(duration)
        hs = self.steps(case, T)
        T = float(hs.sum())
        grid = np.arange(int(round(T / self.config.dt_out)) + 1) * self.config.dt_out
        pm, m, point = self.pm, self.im, self.point
        ff = self._field_forcing(case.parameters())
        # open loop: the controls stay at trim (no controller in the loop); closed loop: the LQR
        # law through the actuators, sampled at every step
        ctl = AutopilotController(point, self.autopilot, self.limits) if case.autopilot else None

        def inputs(times):
            return input_expressions(point, "wake-vortex", 0.0, 1.0, 1.0, times, ops=np)

        x0 = np.asarray(point.trim.x, float)
        XS, XA = integrate_partitioned(pm, ROS34PW2, x0, np.asarray(point.trim.u, float), grid, hs, inputs,
                                       None, None, lambda xx, tt: _check(xx, self.speed, case.name, tt), field_forcing=ff,
                                       controller=ctl)
        U = ctl.inputs_at(grid) if ctl is not None else np.repeat(np.asarray(point.trim.u, float)[None, :], grid.size, 0)
        Wg = self._mapped("field", self.field, 2, XS, grid[:, None], np.repeat(case.parameters()[None, :], grid.size, 0))
        Y = self.outputs(XS, XA, U, Wg) - self.y_trim[None, :]
        coeff = Y[:, self._moment_rows] / self._moment_scale[None, :]
        ctrl = U[:, :len(self.control_names)] - np.asarray(point.trim.u, float)[None, :len(self.control_names)]
        path = XS[:, self._path_rows] - x0[self._path_rows][None, :]
        path[:, 0] *= -1.0  # height = -r_D
        out = np.hstack([Y, coeff, ctrl, path]).astype(np.float32)
        return CaseResult(case, grid, out, self.names, time.perf_counter() - t0, cpu=time.process_time() - c0)

    def outputs(self, XS: np.ndarray, XA: np.ndarray, U: np.ndarray, Wg: np.ndarray) -> np.ndarray:
        """Outputs ``(nt, ny)`` of the model (as :meth:`PartitionedModel.outputs`), the station loads
        as one product ``L_g S_mon^T`` over all samples."""
        pm = self.pm
        L = pm.lag_gust_loads(XS, XA, Wg)
        Yo, Lg = self._mapped("outputs", self._f_out, None, XS, U, L)
        Y = np.empty((XS.shape[0], len(self.output_names)))
        Y[:, self._other_rows] = Yo
        Y[:, self._station_rows] = Lg @ self._S_mon.T
        return Y

    #: samples per mapped evaluation (one map Function per graph, built once and reused)
    CHUNK = 128

    def _mapped(self, key: str, f: ca.Function, out: int | None, *args: np.ndarray):
        """``f`` over the rows of ``args`` (samples), in chunks of :attr:`CHUNK` through one cached
        ``Function.map`` (building a map per case cost 0.1 s); returns the output ``out`` (or all)
        as ``(n, .)`` arrays."""
        cache = self.__dict__.setdefault("_maps", {})
        if key not in cache:
            cache[key] = f.map(self.CHUNK)
        F = cache[key]
        n = args[0].shape[0]
        res = []
        for i in range(0, n, self.CHUNK):
            blk = [a[i:i + self.CHUNK] for a in args]
            m = blk[0].shape[0]
            if m < self.CHUNK:  # pad the last chunk with its last sample
                blk = [np.vstack([b, np.repeat(b[-1:], self.CHUNK - m, 0)]) for b in blk]
            r = F(*(np.ascontiguousarray(b.T) for b in blk))
            r = r if isinstance(r, (list, tuple)) else [r]
            res.append([v.full().T[:m] for v in r])
        outs = [np.vstack([c[k] for c in res]) for k in range(len(res[0]))]
        return outs[out] if out is not None else outs

    # -- description ---------------------------------------------------------------------------
    def stations(self) -> list[dict]:
        """Station table of ``--json``: one entry per station-load and accelerometer output."""
        m = self.im
        beams = m.structure.node_beam()[m.structure.g_nodes]
        out = []

        def side(y: float) -> str:
            return "starboard" if y > 1e-6 else ("port" if y < -1e-6 else "centre")

        for s in m.stations:
            beam = s.name.split("_")[0]
            for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"):
                out.append({"output": f"{s.name}_{c}", "station": s.name, "beam": beam, "side": side(s.point[1]),
                            "position": [float(v) for v in s.point], "quantity": c})
        for a in self.model_def.extra.get("accelerometer", []):
            pos = np.asarray(a["position"], float)
            k = int(np.argmin(np.linalg.norm(m.structure.g_positions - pos, axis=1)))
            for c in ("n_x", "n_y", "n_z"):
                out.append({"output": f"{c}_{a['name']}", "station": a["name"], "beam": str(beams[k]),
                            "side": side(pos[1]), "position": [float(v) for v in pos], "quantity": c})
        return out

    def attributes(self) -> dict:
        tr = self.point.trim
        return {"model": self.model_def.name, "model_file": str(self.config.model),
                "incremental_model": int(self.config.incremental_model), "speed_mps": self.speed,
                "altitude_m": self.altitude, "mach": float(self.im.mach), "alpha_trim_deg": float(np.rad2deg(tr.alpha)),
                "dt_out_s": self.config.dt_out, "fine_step_s": self.config.fine_step,
                "coarse_step_s": self.config.coarse_step, "wake_ageing": int(self.config.ageing),
                "symaero_version": __version__, "values": "SI increments over the trim values",
                "config_digest": self.config.digest()}


_MODELS: dict[SweepConfig, SweepModel] = {}


def sweep_model(config: SweepConfig, progress=None) -> SweepModel:
    """The process's :class:`SweepModel` of ``config`` (built on the first call only)."""
    sm = _MODELS.get(config)
    if sm is None:
        sm = _MODELS[config] = SweepModel(config, progress)
    return sm


def run_case(config: SweepConfig, case: EncounterCase) -> CaseResult:
    """Run one case in this process (the task a Dask worker executes; one build per worker)."""
    import os
    import socket

    res = sweep_model(config).run(case)
    res.worker = f"{socket.gethostname()}:{os.getpid()}"
    return res


# -- results ---------------------------------------------------------------------------------
def to_dataset(results: list[CaseResult], attrs: dict | None = None):
    """The ``xarray.Dataset`` of a sweep: a variable per output (dims ``case``, ``time``), case
    coordinates (key, name, Psi_V, gamma_V, Dz_V, d_V, age, autopilot) and attributes."""
    import xarray as xr

    if not results:
        raise ValueError("no results")
    nt = max(r.t.size for r in results)
    dt = float(results[0].t[1] - results[0].t[0])
    names = results[0].names
    data = np.full((len(results), nt, len(names)), np.nan, np.float32)
    for i, r in enumerate(results):
        data[i, :r.t.size] = r.Y
    cs = [r.case for r in results]
    coords = {"time": ("time", np.arange(nt) * dt, {"units": "s"}),
              "case": ("case", np.array([c.name for c in cs], dtype=object)),
              "key": ("case", np.array([c.key for c in cs], dtype=object)),
              "psi_v": ("case", np.array([c.psi_v_deg for c in cs]), {"units": "deg"}),
              "gamma_v": ("case", np.array([c.gamma_v_deg for c in cs]), {"units": "deg"}),
              "dz_v": ("case", np.array([c.dz_v_m for c in cs]), {"units": "m"}),
              "d_v": ("case", np.array([c.d_v_m for c in cs]), {"units": "m"}),
              "age": ("case", np.array([c.age_s for c in cs]), {"units": "s"}),
              "autopilot": ("case", np.array([int(c.autopilot) for c in cs], np.int8)),
              "duration": ("case", np.array([r.t[-1] for r in results]), {"units": "s"})}
    ds = xr.Dataset({n: (("case", "time"), data[:, :, j], {"units": _unit(n)}) for j, n in enumerate(names)},
                    coords=coords, attrs=dict(attrs or {}))
    return ds


def _unit(name: str) -> str:
    if name.endswith(("_Fx", "_Fy", "_Fz")) or name in ("Fx", "Fy", "Fz"):
        return "N"
    if name.endswith(("_Mx", "_My", "_Mz")) or name in ("Mx", "My", "Mz"):
        return "N m"
    if name.startswith(("delta_", "alpha", "beta")):
        return "rad"
    return "1"


def write_netcdf(ds, path) -> None:
    """Write ``ds`` as netCDF4 (HDF5, engine h5netcdf) atomically."""
    from ..outputs import write_atomic

    enc = {v: {"dtype": "float32"} for v in ds.data_vars}
    write_atomic(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf", format="NETCDF4", encoding=enc))


__all__ = ["SweepConfig", "SweepModel", "CaseResult", "sweep_model", "run_case", "to_dataset", "write_netcdf"]
