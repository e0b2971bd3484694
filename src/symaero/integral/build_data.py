"""The constant data of one integral-model build: what the equations are made of, what the cache saves.

A build (:class:`~symaero.integral.model.IntegralModel`) turns a model file into constants at
one reference point (speed ``V0``, Mach number): the modes, the spline ``G_Ag``, the force
summation's matrices, the quasi-steady data and the RFA form of the linear UVLM (2.2.55), and
the named layouts (:mod:`.layouts`). :class:`BuildData` holds them; the equations
(:func:`symaero.integral.equations.equations`) are a plain function of it and of ``(x, u, w, p)``.
The choices of the model integration options (seed 4.2) are resolved once into a
:class:`Strategy` of flags, so no option string is compared inside the equations.

The build cache (:mod:`.cache`) saves the part that is expensive to rebuild: the RFA matrices
and the modal model (:func:`entry_arrays`, :func:`restore_constants`, the arrays of
``constants.npz``), with the graphs; the rest (lattice, structure, spline, stations) is rebuilt
on load in 0.1 s.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.sparse as sp

from ..aero.linear_uvlm import RFAModel
from ..flight.loads import MonitorStation
from ..flight.rigid_body import Engine, EquationsOfMotion, MassProperties
from ..model.definition import Reference
from ..structure.modes import ModalModel
from .layouts import IntegralLayouts

#: the matrices of the RFA form saved in a cache entry
RFA_FIELDS = ("R", "E1", "E2", "A0", "A1", "A2", "D", "E1G", "E2G", "A0G", "A1G")


@dataclass(frozen=True)
class Strategy:
    """The model integration options (seed 4.2) and the structure option as flags of the equations.

    Attributes
    ----------
    dynamic
        Elastic modes with their dynamics in the state (``structure = "flexible"``, ``nE > 0``).
    quasi_static
        Elastic modes in instantaneous static equilibrium (``structure = "quasi-flexible"``).
    quasi_flexible_loads
        The quasi-steady loads ``P_A^NL`` are the quasi-flexible ones (4.2.2, 4.2.3), not the
        rigid ones (4.2.1).
    database_on_elastic
        The quasi-steady loads act on the elastic DoF, ``Q_ER + Q_EC`` (not in 4.2.3).
    residual_deflection
        The UVLM's steady stiffness acts on the deflection beyond the quasi-static one,
        ``eta_E0 = K_EE^-1 (Q_ER + Q_EC)`` (4.2.2).
    """

    dynamic: bool
    quasi_static: bool
    quasi_flexible_loads: bool
    database_on_elastic: bool
    residual_deflection: bool

    @classmethod
    def of(cls, integration: str, structure: str, n_elastic: int) -> "Strategy":
        """Flags of the options ``integration`` (4.2.1-4.2.3) and ``structure`` with ``n_elastic`` modes."""
        return cls(dynamic=n_elastic > 0 and structure == "flexible",
                   quasi_static=n_elastic > 0 and structure == "quasi-flexible",
                   quasi_flexible_loads=integration != "rigid-database",
                   database_on_elastic=integration != "incremental-gust",
                   residual_deflection=integration == "residual-model" and n_elastic > 0)


def mass_properties(modal: ModalModel) -> MassProperties:
    """Rigid-body mass case of the structure: total mass and the body-axis inertia about the CG
    (``MassProperties``' products of inertia are the negated off-diagonal terms of the tensor)."""
    J = modal.inertia_body
    return MassProperties(modal.total_mass, float(J[0, 0]), float(J[1, 1]), float(J[2, 2]),
                          float(-J[0, 2]), float(-J[0, 1]), float(-J[1, 2]))


@dataclass
class BuildData:
    """The constants of one build (module docstring). Arrays are shared with the build, not copied.

    Attributes
    ----------
    speed, mach
        Reference speed ``V0`` of the lag system (m/s) and the Mach number of the influence matrices.
    reference
        Reference geometry (``S``, ``c``, ``b``).
    strategy
        :class:`Strategy` of the options.
    n_elastic, n_modes
        Elastic DoF in the state (``nE``) and modes of the aero-structure data (``nQ >= nE``).
    qs
        Quasi-steady loads (:class:`~.quasi_steady.QuasiSteadyAero` or
        :class:`~.database_loads.DatabaseQuasiSteady`; ``None`` on a model loaded from the cache).
    G
        Spline ``G_Ag`` (6 NP, 6 NG), sparse.
    rfa
        RFA form of the linear UVLM (reduced wake if asked), matrices at ``V0``.
    omega, damping, total_mass
        Circular frequencies and damping ratios of the modes, total mass.
    Phi_R, Phi_E
        Rigid-body (6NG, 6) and elastic (6NG, nQ) modes.
    M_gg, S_mon
        Mass matrix of the ``g`` set and the monitor-station matrix of the force summation (3.4.3).
    stations, accelerometers, engines
        Monitor stations, accelerometers ``(name, position, node)`` and engines.
    thrust_nodal, drag_nodal
        Nodal loads per unit thrust (6NG, n_engines) and per unit drag force (6NG, 3).
    eom, mass
        Rigid-body/elastic equations of motion and the mass case.
    layouts
        :class:`~.layouts.IntegralLayouts`.
    """

    speed: float
    mach: float
    reference: Reference
    strategy: Strategy
    n_elastic: int
    n_modes: int
    qs: Any
    G: sp.csr_matrix
    rfa: RFAModel
    omega: np.ndarray
    damping: np.ndarray
    total_mass: float
    Phi_R: np.ndarray
    Phi_E: np.ndarray
    M_gg: Any
    S_mon: Any
    stations: Sequence[MonitorStation]
    accelerometers: Sequence[tuple[str, np.ndarray, int]]
    engines: Sequence[Engine]
    thrust_nodal: np.ndarray
    drag_nodal: np.ndarray
    eom: EquationsOfMotion
    mass: MassProperties
    layouts: IntegralLayouts

    @property
    def n_lag(self) -> int:
        """Lag states in the state (0 without unsteady aerodynamics)."""
        return self.layouts.n_lag


def entry_arrays(rfa: RFAModel, modal: ModalModel) -> dict[str, np.ndarray]:
    """The arrays of a cache entry's ``constants.npz``: the RFA matrices (sparse ones as CSR parts)
    and the numeric fields of the modal model."""
    arrays: dict[str, np.ndarray] = {}
    for f in RFA_FIELDS:
        v = getattr(rfa, f)
        if sp.issparse(v):
            v = sp.csr_matrix(v)
            arrays[f"rfa_{f}_data"], arrays[f"rfa_{f}_indices"], arrays[f"rfa_{f}_indptr"] = v.data, v.indices, v.indptr
            arrays[f"rfa_{f}_shape"] = np.array(v.shape)
        else:
            arrays[f"rfa_{f}"] = np.asarray(v)
    for f in dataclasses.fields(modal):
        v = getattr(modal, f.name)
        if isinstance(v, np.ndarray) or np.isscalar(v):
            arrays[f"modal_{f.name}"] = np.asarray(v)
    return arrays


def entry_names(rfa: RFAModel, modal: ModalModel) -> dict[str, Any]:
    """The names that go with :func:`entry_arrays` (``meta.json``)."""
    return {"rfa_names": {"inputs": list(rfa.inputs), "gusts": list(rfa.gusts), "outputs": list(rfa.outputs)},
            "modal_labels": list(modal.labels)}


def restore_constants(arrays: dict[str, np.ndarray], names: dict[str, Any]) -> tuple[RFAModel, ModalModel]:
    """``(rfa, modal)`` of the arrays of :func:`entry_arrays` and the names of :func:`entry_names`."""
    prefix = "modal_"
    mfields = {f.name for f in dataclasses.fields(ModalModel)}
    mkw: dict[str, Any] = {k[len(prefix):]: (float(v) if v.ndim == 0 else v) for k, v in arrays.items()
                           if k.startswith(prefix) and k[len(prefix):] in mfields}
    mkw["labels"] = list(names["modal_labels"])
    rkw: dict[str, Any] = {}
    for f in RFA_FIELDS:
        if f"rfa_{f}" in arrays:
            rkw[f] = arrays[f"rfa_{f}"]
        else:
            rkw[f] = sp.csr_matrix((arrays[f"rfa_{f}_data"], arrays[f"rfa_{f}_indices"], arrays[f"rfa_{f}_indptr"]),
                                   shape=tuple(arrays[f"rfa_{f}_shape"]))
    rn = names["rfa_names"]
    return RFAModel(**rkw, inputs=rn["inputs"], gusts=rn["gusts"], outputs=rn["outputs"]), ModalModel(**mkw)


__all__ = ["RFA_FIELDS", "Strategy", "mass_properties", "BuildData", "entry_arrays", "entry_names", "restore_constants"]
