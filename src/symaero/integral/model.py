"""The integral aircraft model as one CasADi graph (seed 3.3-3.4, 4.2).

``f(x, u, w) -> (xdot, y)`` (and ``f(x, u, t, p)`` flying through an atmospheric field whose
parameters are ``p``, :meth:`IntegralModel.field_function`) with

* ``x``: rigid body ``u v w p q r r_N r_E r_D phi theta psi`` (body axes, flat earth), elastic
  modal rates and coordinates ``etadot_i, eta_i`` and the UVLM lag states ``x_A`` (the
  unsteady part of the wake circulation, incremental form 2.2.55);
* ``u``: control deflections (rad) and engine thrusts (N);
* ``w``: disturbance velocity normal to each lifting panel at its collocation point (m/s, along
  the panel normal: upward on a wing) and its time derivative; :meth:`IntegralModel.field_function`
  evaluates them from an atmospheric field (1-cos gust, wake vortex pair) at the panels' earth
  positions, with the field's parameters as the graph input ``p``;
* ``y``: aerodynamic totals, load factor, monitor-station loads by force summation (3.4.3).

Loads, model integration options of 4.2 (EQUATIONS.md 4.2): nodal loads
``P_g = G_Ag^T P_A^NL + q (A0 (eta - eta0) + A1 etadot + A2 etaddot + A0G w + A1G wdot + D x_A)``
with the quasi-steady loads ``P_A^NL`` of the rigid state and controls (VLM unit solutions,
:mod:`.quasi_steady`, or a tabulated database with stall, :mod:`.database_loads`) and the RFA
form of the linear UVLM in modal coordinates (input shapes ``G_Ag Phi_gE``, outputs ``G_Ag^T``);
``Q_E = Phi_gE^T (P_g + thrust)``, ``{F_B; M_B} = Phi_gR^T P_g`` (body axes about the CG; rigid
modes from the structure) plus thrust and the drag polar.

* ``rigid-database`` (4.2.1): ``P_A^NL(rigid)`` on all DoF, ``eta0 = 0``;
* ``residual-model`` (4.2.2): ``P_A^NL(qflex)`` on all DoF and ``eta0 = K_EE^-1 Phi_gE^T P_g^NL``,
  the instantaneous quasi-static deflection under the database loads;
* ``incremental-gust`` (4.2.3): ``P_A^NL(qflex)`` on the rigid DoF only (``Q_ER = Q_EC = 0``),
  ``eta0 = 0``.

The static aeroelastic effect is counted once in each: with the VLM's own data the three have
the same static equilibria and 4.2.2 is the same dynamic model as 4.2.1 (tests). The modal
equation is solved for ``etaddot`` with the aerodynamic mass ``M_EE - q Phi^T A2`` (a small
symbolic solve); the lag states follow. Numerics constant for the build (influence
matrices at its Mach number, spline, modes) enter as constant matrices; what depends on the
state (kinematics, dynamic pressure with the altitude, the Kutta-Joukowski products, the
database look-up, the exact speed scaling of the lag system, :mod:`.flight_point`) is symbolic,
so the jacobians are exact and one build serves every speed and altitude. The graph is
:attr:`IntegralModel.core` ``(x, u, w, p)`` with the parameters ``p`` of :mod:`.layouts`
(``function`` is it at their defaults); :mod:`.cache` saves and loads builds, :mod:`.mass_cases`
builds the mass cases of one aircraft on shared aerodynamic constants. The seed's incremental
models 1-4 (table 5.1) are the ``incremental_model`` option (:data:`INCREMENTAL_MODELS`).

Where the parts live: :class:`IntegralModel` (this module) is the facade that builds a model
file into the constants of :class:`~.build_data.BuildData` (:attr:`IntegralModel.data`: modes,
spline, force summation, quasi-steady data, RFA form, the integration options as
:class:`~.build_data.Strategy` flags); :func:`.equations.equations` is the model as one plain
function of that data and ``(x, u, w, p)``, :mod:`.graphs` its CasADi graphs and jacobians;
:mod:`.layouts` names the blocks of every vector (:attr:`IntegralModel.layouts`: state, inputs,
disturbance, outputs, parameters ``p`` with units and defaults), which trim, linearisation,
simulation and the partitioned integrator address by name. The model file's engines,
accelerometers and monitor stations are placed on the structure by :mod:`.stations`; the wake
reduction is :func:`.wake_reduction.reduce_wake`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..aero.flow import BODY_TO_GEOMETRY
from ..aero.linear_uvlm import LinearUVLM, OutputSet
from ..aero.steady import SteadyVLM
from ..coupling.femspline import Spline, build_spline
from ..errors import ModelError
from ..flight import atmosphere as isa
from ..flight.atmosphere import G0  # noqa: F401  (the one definition, flight.atmosphere; re-exported)
from ..flight.layout import SignalLayout
from ..flight.loads import monitor_station_matrix
from ..geometry.lattice import Lattice, build_lattice
from ..model.definition import Model
from ..structure.modes import ModalModel, free_free_modes
from ..structure.stick import build_structure
from .build_data import BuildData, Strategy, mass_properties
from .database_loads import DatabaseQuasiSteady
from .equations import CORE_OUTPUTS
from .graphs import LAG_OUTPUTS, LazyJacobians, build_graphs, linearisation_from_core, model_functions
from .layouts import PARAMETER_LAYOUT, SIX_DOF, build_layouts, parameter_defaults
from .stations import (accelerometers_of, drag_nodal_matrix, engines_of, monitor_stations,  # noqa: F401  (re-exported)
                       thrust_nodal_matrix)
from .wake_reduction import reduce_wake
from .quasi_steady import QuasiSteadyAero


#: the incremental aircraft models of seed table 5.1 (chapter 5 uses integration 4.2.3): which
#: aerodynamics and structure each number stands for, read from the text of 5.3-5.6 ("Model 2:
#: quasi-static structural flexibility", "Model 3: structural dynamics with quasi-steady
#: aerodynamics", "Model 4: in addition unsteady aerodynamics"; Model 1 is rigid)
from ..choices import INCREMENTAL_MODELS, INTEGRATIONS  # noqa: E402  (one list, also used by the CLI parser)



@dataclass(frozen=True)
class IntegralOptions:
    """Choices of the integral model (``[integral]`` table, overridable on the command line).

    ``integration`` is the model integration option of seed 4.2: ``rigid-database`` (4.2.1),
    ``residual-model`` (4.2.2, quasi-flexible database + UVLM increments about the
    instantaneous quasi-static deflection) or ``incremental-gust`` (4.2.3). ``incremental_model``
    1-4 selects one of the seed's table 5.1 models (:data:`INCREMENTAL_MODELS`) and fixes
    ``aerodynamics``, ``structure`` and ``integration``. ``aero_database`` is a database file
    (:mod:`symaero.aero.database`) for the quasi-steady loads; empty: the VLM's unit solutions.
    ``bodies``: body panels in the UVLM increments and the disturbance input (:mod:`.body_aero`).
    """

    integration: str = "rigid-database"
    aerodynamics: str = "unsteady"
    structure: str = "flexible"
    modes: int = 10
    wake_dx: float = 0.0
    wake_length: float = 0.0
    wake_tol: float = 1e-4
    cd0: float = 0.02
    incremental_model: int = 0
    aero_database: str = ""
    bodies: bool = False

    @classmethod
    def from_model(cls, model: Model, **overrides) -> "IntegralOptions":
        """Options of the model's ``[integral]`` table with ``overrides`` (``None`` = keep).

        Raises ValueError when an explicit ``structure``/``aerodynamics``/``integration``
        contradicts the chosen ``incremental_model``.
        """
        t = dict(model.extra.get("integral") or {})
        explicit = {k: v for k, v in overrides.items() if v is not None}
        t.update(explicit)
        number = int(t.get("incremental_model", 0) or 0)
        if number:
            if number not in INCREMENTAL_MODELS:
                raise ValueError(f"incremental model {number}: seed table 5.1 has models 1-4")
            for k, v in INCREMENTAL_MODELS[number].items():
                if k in explicit and explicit[k] != v:
                    raise ValueError(f"incremental model {number} (seed table 5.1) has {k} '{v}', not '{explicit[k]}'")
                t[k] = v
        if t.get("aero_database") and model.path and "aero_database" not in explicit:
            # a path in the model file is relative to the model file (an option's to the working folder)
            path = Path(t["aero_database"])
            if not path.is_absolute():
                path = Path(model.path).resolve().parent / path
            t["aero_database"] = str(path)
        return cls(**{f.name: t[f.name] for f in dataclasses.fields(cls) if f.name in t})


class IntegralModel:
    """The integral aircraft model of a model file at one flight point (speed, altitude, Mach).

    Parameters
    ----------
    model
        Validated model with ``[structure]`` (unless ``structure = "rigid"``), lifting surfaces
        and optionally bodies, ``[[engine]]`` and ``[[monitor]]`` tables.
    speed, altitude
        Flight point the constant matrices are built for (the UVLM time step and the
        wake are set by the speed; the Mach number by speed and altitude unless ``mach``).
    options
        :class:`IntegralOptions`.
    progress
        Callable receiving progress messages (long builds).
    mach
        Mach number of the influence matrices (Prandtl-Glauert; a build constant, default
        ``speed / a(altitude)``). The lag system is exact at any speed and altitude of the state
        (:mod:`.flight_point`); ``speed`` is its reference speed ``V0``.
    aero
        :class:`AeroConstants` of another mass case of the same aircraft (built once).

    Attributes
    ----------
    data
        :class:`~.build_data.BuildData`: the constants the equations are made of.
    layouts
        :class:`~.layouts.IntegralLayouts` (``state``, ``inputs``, ``disturbance``, ``outputs``
        are its layouts; ``parameters`` that of ``p``, ``parameter_defaults`` its values).
    core, core_lag, jacobians, function, parametric
        The graphs (:mod:`.graphs`).
    """

    def __init__(self, model: Model, speed: float, altitude: float, options: IntegralOptions | None = None,
                 progress=None, mach: float | None = None, aero: "AeroConstants | None" = None) -> None:
        say = progress or (lambda msg: None)
        t0 = time.perf_counter()
        self._build_flight_point(model, speed, altitude, options, mach)
        opt = self.options
        self._build_structural(model, say)
        a = isa.isa(self.altitude)
        self.dynamic_pressure = 0.5 * a.density * self.speed**2
        if aero is not None:  # another mass case of the same aircraft: the aerodynamic constants once
            aero.check(self)
            self.qs = aero.qs
        elif opt.aero_database:
            self.qs = DatabaseQuasiSteady.from_file(opt.aero_database, self.lattice, self.mach, self.dynamic_pressure, opt.cd0)
            if opt.integration != "rigid-database" and not self.qs.has_quasi_flexible:
                raise ModelError(model.path, "integral", "aero_database",
                                 f"integration '{opt.integration}' needs quasi-flexible tables; {opt.aero_database} is rigid only")
            say(f"quasi-steady loads from the database {Path(opt.aero_database).name}")
        else:
            vlm = SteadyVLM(model, self.mach, lattice=self.lattice)
            self.qs = QuasiSteadyAero.from_vlm(vlm, opt.cd0)
            say(f"quasi-steady VLM data ({time.perf_counter() - t0:.1f} s)")
        self._build_uvlm(say, aero)
        say(f"built in {time.perf_counter() - t0:.1f} s")
        self._build_function()

    def _build_flight_point(self, model: Model, speed: float, altitude: float, options: IntegralOptions | None,
                            mach: float | None) -> None:
        """Model, options, reference speed ``V0``, altitude and the (build-constant) Mach number."""
        self.model = model
        self.options = opt = options or IntegralOptions.from_model(model)
        self.speed, self.altitude = float(speed), float(altitude)
        a = isa.isa(self.altitude)
        self.mach = self.speed / a.speed_of_sound if mach is None else float(mach)
        if not 0.0 <= self.mach < 0.95:
            raise ModelError(model.path, "integral", None, f"Mach {self.mach:.2f} at {speed} m/s, {altitude} m: subsonic theory only")
        if "structure" not in model.extra:
            raise ModelError(model.path, "structure", None, "the integral model needs a [structure] table (masses and stiffness)")
        if opt.integration not in INTEGRATIONS:
            raise ModelError(model.path, "integral", "integration", f"'{opt.integration}' is not one of {', '.join(INTEGRATIONS)}")
        self.parameters = PARAMETER_LAYOUT
        self.parameter_defaults = parameter_defaults(opt.cd0)

    def _build_structural(self, model: Model, say, modal: ModalModel | None = None) -> None:
        """Lattice, structure, modes (unless given: a cached build), spline, monitor stations,
        engines, accelerometers and the nodal maps of thrust and drag (the per-mass-case part;
        fast: about 0.1 s on the generic transport)."""
        opt = self.options
        self.lattice: Lattice = build_lattice(model)
        say(f"lattice: {self.lattice.n_panels} panels")
        self.structure = build_structure(model)
        # elastic DoF in the state (nE) and modes of the aero-structure data (nQ): a rigid
        # aircraft with a quasi-flexible database (4.2.2, 4.2.3) still needs the modes for the
        # quasi-static deflection of the VLM-generated data
        nE = 0 if opt.structure == "rigid" else opt.modes
        nQ = nE if (nE or opt.integration == "rigid-database" or opt.aero_database) else opt.modes
        self.nQ = nQ
        self.modal: ModalModel = modal if modal is not None else free_free_modes(self.structure, max(nQ, 1))
        self.cg = self.modal.cg
        say(f"structure: {self.structure.n_g} nodes, mass {self.modal.total_mass / 1000:.1f} t")
        self.spline: Spline = build_spline(self.structure, self.lattice)
        self.Phi_R = self.modal.Phi_gR
        self.Phi_E = self.modal.Phi_gE[:, :nQ]
        self.nE = nE
        self.G = self.spline.G_Ag.tocsr()
        self.stations = monitor_stations(model, self.structure, self.cg)
        self.S_mon = monitor_station_matrix(self.structure.g_positions, self.stations)
        self.engines = engines_of(model, self.cg)
        self.accelerometers = accelerometers_of(model, self.structure.g_positions, self.cg)
        self.thrust_nodal = thrust_nodal_matrix(self.structure.g_positions, self.cg, self.engines)
        self.drag_nodal = drag_nodal_matrix(self.G, self.lattice.area)
        self.n_surface = int(np.count_nonzero(~self.lattice.is_body))

    # -- the UVLM part ----------------------------------------------------------------------
    def wake_step_and_length(self) -> tuple[float, float]:
        """Wake step and length of the model's UVLM, m: ``[integral] wake_dx`` (default c_ref / 6)
        and ``wake_length`` (default 1.35 spans, 2.7 half-spans)."""
        opt, ref = self.options, self.model.reference
        return (opt.wake_dx if opt.wake_dx > 0 else ref.c / 6.0,
                opt.wake_length if opt.wake_length > 0 else 1.35 * ref.b)

    def _build_uvlm(self, say, aero: "AeroConstants | None" = None) -> None:
        opt = self.options
        if opt.bodies and np.any(self.lattice.is_body):  # fuselage unsteady and gust loads (issue 15.3)
            from .body_aero import build_body_uvlm
            return build_body_uvlm(self, say, aero)
        lat = self.lattice
        ks = np.flatnonzero(~lat.is_body)
        dx, length = self.wake_step_and_length()
        if aero is not None:
            uv = aero.uvlm
        else:
            surf_model = dataclasses.replace(self.model, bodies=())
            uv = LinearUVLM(surf_model, speed=self.speed, wake_dx=dx, wake_length=length, mach=self.mach)
        if not np.allclose(uv.lattice.centre, lat.centre[ks]):
            raise RuntimeError("surface lattice of the UVLM differs from the full lattice")
        rows6 = (SIX_DOF.size * ks[:, None] + np.arange(SIX_DOF.size)[None, :]).ravel()
        Gs = self.G[rows6]  # (6NPs, 6NG)
        modes = {f"eta_{i + 1}": np.asarray(Gs @ self.Phi_E[:, i]).ravel() for i in range(self.nQ)}
        # gust input j: the disturbance velocity normal to lifting panel j (its collocation
        # point, along the panel normal, geometry axes), so vertical and lateral fields both act
        gusts = {}
        nrm = lat.normal[ks]
        for j in range(ks.size):
            g = np.zeros(3 * ks.size)
            g[3 * j:3 * j + 3] = nrm[j]
            gusts[f"w_{j}"] = g
        inputs = uv.inputs(modes=modes or {"none": np.zeros(SIX_DOF.size * ks.size)}, gusts=gusts)
        Y = OutputSet(sp.csr_matrix(Gs.T), [f"P_g_{i}" for i in range(Gs.shape[1])])
        say(f"UVLM: {uv.n_panels} panels, {uv.n_wake} wake rings (dx = {dx:.2f} m, {length:.0f} m)")
        rfa = uv.rfa(inputs, Y)
        say("UVLM incremental (RFA) form assembled")
        self._install_rfa(uv, rfa, say, aero)

    def _install_rfa(self, uv, rfa, say, aero: "AeroConstants | None") -> None:
        """Keep the UVLM and its RFA form, full order, then reduce the wake per column when the
        options ask for it (with ``aero``'s projection for another mass case)."""
        self.rfa, self.uvlm = rfa, uv
        n = int(rfa.R.shape[0])
        self.wake_reduction = {"full_order": n, "reduced_order": n, "max_rel_error": 0.0}
        self._projection = None
        opt = self.options
        if opt.wake_tol > 0 and opt.aerodynamics == "unsteady":
            self._reduce_wake(opt.wake_tol, say, aero.projection if aero is not None else None)

    def aero_constants(self) -> "AeroConstants":
        """The mass-case-independent part of this build (VLM data, linear UVLM, wake projection),
        for the other mass cases of the same aircraft (``IntegralModel(..., aero=...)``)."""
        return AeroConstants(self.qs, self.uvlm, self._projection, self.speed, self.mach,
                             dataclasses.replace(self.options), self.lattice.centre.copy())

    def _reduce_wake(self, tol: float, say, projection: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Per-wake-column balanced truncation of the lag states (:func:`.wake_reduction.reduce_wake`),
        in place on the RFA (with ``projection``, that of another mass case)."""
        self.rfa, self._projection, self.wake_reduction = reduce_wake(
            self.rfa, self.uvlm.wake.column, np.hstack([self.Phi_R, self.Phi_E]), self.nE, self.speed,
            self.model.reference.c, tol, say, projection)

    # -- layouts and build data ----------------------------------------------------------------
    def _build_layouts(self, control_names: list[str], output_names: list[str] | None = None) -> None:
        """Equations of motion, named layouts (:mod:`.layouts`), mass properties and the
        :class:`~.build_data.BuildData` of the build (:attr:`data`)."""
        opt = self.options
        # (quasi-flexible: the elastic coordinates are eliminated by the static equilibrium)
        unsteady = opt.aerodynamics == "unsteady" and opt.structure != "quasi-flexible"
        nA = self.rfa.R.shape[0] if unsteady else 0
        strategy = Strategy.of(opt.integration, opt.structure, self.nE)
        self.eom, self.layouts = build_layouts(self.engines, self.modal.omega, self.modal.damping, self.nE,
                                               strategy.dynamic, nA, control_names, self.n_surface, output_names)
        self.nA = nA
        self.mass = mass_properties(self.modal)
        self.control_names = tuple(control_names)
        self.control_limits: dict[str, tuple[float, float]] = {}
        self.data = BuildData(self.speed, self.mach, self.model.reference, strategy, self.nE, self.nQ, self.qs, self.G,
                              self.rfa, self.modal.omega, self.modal.damping, self.modal.total_mass, self.Phi_R, self.Phi_E,
                              self.structure.M_gg, self.S_mon, self.stations, self.accelerometers, self.engines,
                              self.thrust_nodal, self.drag_nodal, self.eom, self.mass, self.layouts)

    @property
    def state(self) -> SignalLayout:
        """Layout of the state ``x`` (:mod:`.layouts`)."""
        return self.layouts.state

    @property
    def inputs(self) -> SignalLayout:
        """Layout of the input ``u``: controls, thrust."""
        return self.layouts.inputs

    @property
    def disturbance(self) -> SignalLayout:
        """Layout of the disturbance ``w``: normalwash at the gust inputs and its rate."""
        return self.layouts.disturbance

    @property
    def outputs(self) -> SignalLayout:
        """Layout of the outputs ``y``."""
        return self.layouts.outputs

    def _build_function(self) -> None:
        """The graphs :attr:`core` ``(x, u, w, p)``, :attr:`core_lag` ``(x_s, u, L, p)`` and their
        jacobians from the build data (:func:`.graphs.build_graphs`)."""
        self._build_layouts(self.qs.control_names)
        core, core_lag, jacobians, y_names = build_graphs(self.data)
        self.layouts = self.data.layouts = self.layouts.with_outputs(y_names)
        self._set_functions(core, core_lag, jacobians)

    def _set_functions(self, core: ca.Function, core_lag: ca.Function, jacobians: dict[str, ca.Function]) -> None:
        """Install the two core graphs and their jacobians (built or loaded from the cache) and the
        derived :attr:`function` ``(x, u, w) -> (xdot, y)`` (parameters at their defaults) and
        :attr:`parametric` ``(x, u, w, p) -> (xdot, y)``."""
        self.core, self.core_lag = core, core_lag
        self.jacobians = jacobians if isinstance(jacobians, LazyJacobians) else LazyJacobians(jacobians)
        self.jacobians.builders.setdefault("linearisation", lambda: linearisation_from_core(self.core, self.layouts))
        self._derived = None  # function and parametric, made on first use (a cached core loads then)

    def _derived_functions(self) -> tuple[ca.Function, ca.Function]:
        if self._derived is None:
            self._derived = model_functions(self.core, self.layouts, self.parameter_defaults)
        return self._derived

    @property
    def parametric(self) -> ca.Function:
        """``(x, u, w, p) -> (xdot, y)`` (a call of :attr:`core`)."""
        return self._derived_functions()[0]

    @property
    def function(self) -> ca.Function:
        """``(x, u, w) -> (xdot, y)``: :attr:`parametric` at :attr:`parameter_defaults`."""
        return self._derived_functions()[1]

    def linearisation_jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, ...]:
        """``A, B, C, D, Lx, Lu`` of :func:`symaero.flight.trim.linearise` at ``(x, u)`` in still
        air (outputs ``{x_rigid; y}``, loads ``{F_total; M_total}``), from the saved jacobian graph."""
        return tuple(np.asarray(M) for M in self.jacobians["linearisation"](x, u, self.parameter_defaults))

    def equations(self, x, u, w, p=None) -> dict:
        """Expressions of the model (:data:`CORE_OUTPUTS` and ``y_names``) as a call of :attr:`core`
        (``p`` default: :attr:`parameter_defaults`)."""
        pv = ca.DM(self.parameter_defaults) if p is None else p
        ex = dict(zip(CORE_OUTPUTS, self.core(x, u, w, pv)))
        ex["y_names"] = self.outputs.names
        return ex

    def lag_equations(self, xs, u, L, p=None) -> dict:
        """``xdot`` (rigid and elastic rows), ``y`` and ``etadd`` of the partitioned form: the lag
        and gust loads per q at the state's speed are the input ``L`` (a call of :attr:`core_lag`); also
        ``y_other`` (``y`` without the station rows) and ``L_g`` (nodal loads, station rows = ``S_mon L_g``)."""
        pv = ca.DM(self.parameter_defaults) if p is None else p
        return dict(zip(LAG_OUTPUTS, self.core_lag(xs, u, L, pv)))

    @property
    def input_names(self) -> list[str]:
        return self.inputs.names

    def save(self, path: str) -> None:
        """Save the graph (``casadi.Function.save``) with its signal names alongside
        (``<path>.names.json``), so that it can be reused without symaero's model building."""
        import json

        from ..outputs import write_atomic, write_text_atomic

        write_atomic(path, self.function.save)
        write_text_atomic(f"{path}.names.json", json.dumps(
            {"states": self.state.names, "inputs": self.inputs.names, "disturbances": self.disturbance.names,
             "outputs": self.outputs.names, "speed": self.speed, "altitude": self.altitude, "mach": self.mach,
             "parameters": dict(zip(self.parameters.names, map(float, self.parameter_defaults))),
             "model": self.model.name}))

    def symbolic(self):
        """``x, controls, thrust`` symbols and the expressions of the trim/linearisation interface
        (:mod:`symaero.flight.trim`), in still air."""
        x = ca.MX.sym("x", self.state.size)
        c = ca.MX.sym("c", len(self.control_names))
        T = ca.MX.sym("thrust", len(self.engines))
        ex = self.equations(x, ca.vertcat(c, T), ca.DM(self.zero_disturbance()))
        return x, c, T, ex

    def participation_scales(self, speed: float) -> np.ndarray:
        """Weights of the states in the eigenvector participation measure of the mode classifier:
        velocities per airspeed, elastic coordinates as their largest nodal translation over the
        half-span (rates also over the mode's circular frequency)."""
        out = np.ones(self.state.size)
        out[self.state["V_B"]] = 1.0 / speed
        half = 0.5 * self.model.reference.b
        for k in range(self.nE):
            trans = self.Phi_E[:, k].reshape(-1, SIX_DOF.size)[:, SIX_DOF["translation"]]
            d = float(np.linalg.norm(trans, axis=1).max()) / half
            if f"eta_{k + 1}" in self.state:
                out[self.state.index(f"eta_{k + 1}")] = d
                out[self.state.index(f"etadot_{k + 1}")] = d / max(self.modal.omega[k], 1e-6)
        return out

    def equilibrium_view(self) -> "EquilibriumView":
        """The model with its lag states held at zero, for trimming (see :class:`EquilibriumView`)."""
        return EquilibriumView(self)

    def full_state(self, x_equilibrium: np.ndarray) -> np.ndarray:
        """A state of :meth:`equilibrium_view` padded with the (zero) lag states."""
        x = self.state.zeros()
        x[self.layouts.structural_slice] = x_equilibrium
        return x

    # -- convenience ---------------------------------------------------------------------------
    def zero_disturbance(self) -> np.ndarray:
        return np.zeros(self.disturbance.size)

    def uniform_gust(self, w: float, wdot: float = 0.0) -> np.ndarray:
        """Disturbance input of a uniform vertical (upward) gust ``w`` and its rate: the normal
        components ``w n_z`` at the lifting panels."""
        nz = self.surface_normals()[:, 2]
        return self.disturbance.stack({"w_gust": w * nz, "w_gust_dot": wdot * nz})

    def surface_points(self) -> np.ndarray:
        """Collocation points of the lifting-surface panels (where the gust is evaluated); with
        ``bodies`` those of the disturbance inputs of :func:`.body_aero.body_gust_inputs`."""
        bi = getattr(self, "body_inputs", None)
        return self.lattice.collocation[bi.panels if bi is not None else ~self.lattice.is_body]

    def surface_normals(self) -> np.ndarray:
        """Unit normals of the lifting-surface panels, geometry axes (the gust input directions); with
        ``bodies`` the directions of :func:`.body_aero.body_gust_inputs` (normals, body tangents)."""
        bi = getattr(self, "body_inputs", None)
        return bi.directions if bi is not None else self.lattice.normal[~self.lattice.is_body]

    def field_disturbance(self, field, x, t):
        """Disturbance input ``w = {w_n; w_n_dot}`` of an atmospheric field for the state ``x``.

        ``field`` is a :class:`symaero.flight.disturbance_fields.DisturbanceField` (earth axes,
        frozen or ageing); it is evaluated at the collocation points of the lifting panels carried
        by the rigid-body position and attitude of ``x`` (elastic displacements left out) and
        projected on the panel normals; its rate follows the moving points exactly
        (:func:`~symaero.flight.disturbance_fields.panel_normalwash`).
        """
        from ..flight.disturbance_fields import body_points, panel_normalwash

        s = self.state.split(x)
        pts = body_points(self.surface_points(), self.cg)
        nb = self.surface_normals() @ BODY_TO_GEOMETRY  # geometry -> body (the matrix is its own inverse)
        wn, wnd = panel_normalwash(field, s["r_G"], s["Theta"], s["V_B"], s["omega_B"], pts, nb, t)
        return self.disturbance.stack({"w_gust": wn, "w_gust_dot": wnd}, symbolic=True)

    def field_function(self, field, parameters: ca.MX | None = None,
                       name: str = "integral_model_in_field") -> ca.Function:
        """``f(x, u, t, p) -> (xdot, y)``: the model flying through ``field``.

        ``parameters`` is one MX symbol vector whose elements are used inside ``field``
        (encounter geometry, vortex strength, ...): it becomes the input ``p``, so derivatives
        with respect to them (sensitivities, worst-case searches) are exact.
        """
        x = ca.MX.sym("x", self.state.size)
        u = ca.MX.sym("u", self.inputs.size)
        t = ca.MX.sym("t")
        p = parameters if parameters is not None else ca.MX.sym("p", 0)
        w = self.field_disturbance(field, x, t)
        xdot, y = self.function(x, u, w)
        return ca.Function(name, [x, u, t, p], [xdot, y], ["x", "u", "t", "p"], ["xdot", "y"])


class EquilibriumView:
    """An integral model with its UVLM lag states set to zero.

    In the incremental form (2.2.55) the lag states of a steady flight state are exactly zero
    (their inputs are rates of the modal and gust inputs), so a trim needs only the rigid and
    elastic states: this view offers the trim interface of :mod:`symaero.flight.trim` on those,
    which keeps the NLP small (tens of unknowns instead of thousands).
    """

    def __init__(self, model: IntegralModel) -> None:
        self.model = model
        self.state = model.layouts.structural
        self.mass = model.mass
        self.control_names = model.control_names
        self.control_limits = model.control_limits
        self.engines = model.engines
        self.input_names = model.input_names

    def symbolic(self):
        m = self.model
        x = ca.MX.sym("x", self.state.size)
        c = ca.MX.sym("c", len(self.control_names))
        T = ca.MX.sym("thrust", len(m.engines))
        ex = m.equations(ca.vertcat(x, ca.DM.zeros(m.nA)), ca.vertcat(c, T), ca.DM(m.zero_disturbance()))
        ex["xdot"] = m.layouts.split_lag(ex["xdot"])[0]
        return x, c, T, ex


@dataclass
class AeroConstants:
    """The aerodynamic constants of a build shared by its mass cases: quasi-steady VLM (or
    database) data, the linear UVLM (influence matrices, wake) and the wake-reduction projection.
    Valid for builds of the same geometry, options, reference speed and Mach number."""

    qs: object
    uvlm: LinearUVLM
    projection: tuple[np.ndarray, np.ndarray] | None
    speed: float
    mach: float
    options: IntegralOptions
    centres: np.ndarray

    def check(self, model: "IntegralModel") -> None:
        """Raise ValueError unless ``model`` is a build these constants serve."""
        if (model.speed, model.mach, model.options) != (self.speed, self.mach, self.options) or \
                model.lattice.centre.shape != self.centres.shape or not np.array_equal(model.lattice.centre, self.centres):
            raise ValueError("aerodynamic constants of another geometry, options or flight point")


def with_parameters(model: IntegralModel, values: dict[str, float]) -> IntegralModel:
    """A shallow copy of ``model`` whose graph parameters ``p`` default to ``values`` (names of
    :data:`symaero.integral.flight_point.PARAMETERS`; the others keep their defaults). The
    constants and core graphs are shared; :attr:`~IntegralModel.function` and the trim,
    linearisation and partitioned forms of the copy use the new values."""
    import copy

    unknown = set(values) - set(model.parameters.names)
    if unknown:
        raise ValueError(f"unknown graph parameter(s) {', '.join(sorted(unknown))} "
                         f"(the model has: {', '.join(model.parameters.names)})")
    out = copy.copy(model)
    p = np.array(model.parameter_defaults, float)
    for k, v in values.items():
        p[model.parameters.index(k)] = float(v)
    out.parameter_defaults = p
    out._set_functions(model.core, model.core_lag, model.jacobians)
    return out
