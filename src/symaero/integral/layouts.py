"""Named layouts of the integral model's vectors: state, inputs, disturbance, outputs, parameters.

Every vector of the integral model (:mod:`.model`) is a :class:`~symaero.flight.layout.SignalLayout`
of named blocks, so trim, linearisation, simulation and the partitioned integrator address
their parts by name instead of by position:

==============  ==========================================================================
vector          blocks (in order)
==============  ==========================================================================
state ``x``     ``V_B`` (u v w, m/s), ``omega_B`` (p q r, rad/s), ``r_G`` (r_N r_E r_D, m),
                ``Theta`` (phi theta psi, rad): the 12 rigid-body states (3.3.1-3.3.7);
                ``eta_dot``, ``eta``: elastic modal rates and coordinates (dynamic
                flexibility only); ``x_A``: the UVLM lag states (incremental form 2.2.55,
                unsteady aerodynamics only), always last
input ``u``     ``controls`` (rad), ``thrust`` (N, one per engine)
disturbance     ``w_gust`` (normal disturbance velocity at each gust input, m/s),
``w``           ``w_gust_dot`` (its rate, m/s^2)
output ``y``    one block ``y`` of the model's output names (totals, load factor, modal
                coordinates, monitor-station loads, accelerometers)
parameters      :data:`PARAMETERS`: ``dT_isa`` (K), ``cd0`` (1)
``p``
==============  ==========================================================================

The *structural* state ``x_s`` is the state without its lag block (:attr:`IntegralLayouts.structural`):
the unknowns of a trim (the lag states of a steady state are zero) and the nonlinear part of
the partitioned integrator. :data:`SIX_DOF` names the six rows of a rigid-body load or
acceleration (``Phi_gR^T P_g``, ``a_R`` of 3.4.3) and of one structural node in a ``g``-set vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..flight.layout import SignalLayout
from ..flight.rigid_body import ElasticModes, Engine, EquationsOfMotion
from ..flight.trim import RIGID_STATE

#: graph parameters ``p``: ``(name, unit, meaning)`` in vector order; defaults :func:`parameter_defaults`
PARAMETERS: tuple[tuple[str, str, str], ...] = (
    ("dT_isa", "K", "ISA temperature deviation (density at the altitude of the state)"),
    ("cd0", "1", "zero-lift (viscous) drag coefficient"),
)

#: layout of the parameter vector ``p`` (one block per parameter)
PARAMETER_LAYOUT = SignalLayout.from_blocks([(name, [name]) for name, _, _ in PARAMETERS])

#: name of the lag-state block (always the last block of the state)
LAG = "x_A"

#: the six rows of a rigid-body load ``{F; M}`` or acceleration ``{a; omegadot}``, and of one node
#: of a ``g``-set vector (translations, rotations)
SIX_DOF = SignalLayout.from_blocks([("translation", ["x", "y", "z"]), ("rotation", ["rx", "ry", "rz"])])


def parameter_defaults(cd0: float) -> np.ndarray:
    """Default parameter vector ``p``: ISA day (``dT_isa = 0``) and the options' ``cd0``."""
    return PARAMETER_LAYOUT.vector(dT_isa=0.0, cd0=float(cd0))


def parameter_units() -> dict[str, str]:
    """``name -> unit`` of :data:`PARAMETERS`."""
    return {name: unit for name, unit, _ in PARAMETERS}


def node_rows(node: int, block: str = "translation") -> slice:
    """Rows of ``block`` (:data:`SIX_DOF`) of structural node ``node`` in a ``g``-set vector."""
    s = SIX_DOF[block]
    return slice(SIX_DOF.size * node + s.start, SIX_DOF.size * node + s.stop)


@dataclass(frozen=True)
class IntegralLayouts:
    """The named layouts of one integral model build (module docstring).

    Attributes
    ----------
    state, inputs, disturbance, parameters
        Layouts of ``x``, ``u``, ``w`` and ``p``.
    outputs
        Layout of ``y`` (``None`` until the graph has named its outputs).
    """

    state: SignalLayout
    inputs: SignalLayout
    disturbance: SignalLayout
    parameters: SignalLayout = PARAMETER_LAYOUT
    outputs: SignalLayout | None = None

    @property
    def n_lag(self) -> int:
        """Number of lag states ``x_A`` (0 without unsteady aerodynamics)."""
        return self.state.block(LAG).size if LAG in self.state.block_names else 0

    @property
    def structural(self) -> SignalLayout:
        """The state without the lag block: rigid-body and elastic states ``x_s``."""
        return self.state.select([b for b in self.state.block_names if b != LAG])

    @property
    def structural_slice(self) -> slice:
        """Rows of ``x_s`` in ``x`` (the lag states come last)."""
        return slice(0, self.state.size - self.n_lag)

    @property
    def lag_slice(self) -> slice:
        """Rows of ``x_A`` in ``x``."""
        return slice(self.state.size - self.n_lag, self.state.size)

    def split_lag(self, x: Any) -> tuple[Any, Any]:
        """``(x_s, x_A)`` of a state vector (numpy array or CasADi column; ``x_A`` empty without lag)."""
        return x[self.structural_slice], x[self.lag_slice]

    @property
    def rigid_rows(self) -> list[int]:
        """Indices of the 12 rigid-body states in ``x``."""
        return self.state.indices(RIGID_STATE.names)

    def with_outputs(self, names: Sequence[str]) -> "IntegralLayouts":
        """A copy with the output layout of ``names``."""
        return IntegralLayouts(self.state, self.inputs, self.disturbance, self.parameters,
                               SignalLayout.from_blocks([("y", list(names))]))


def build_layouts(engines: Sequence[Engine], omega: np.ndarray, damping: np.ndarray, n_elastic: int, dynamic: bool,
                  n_lag: int, control_names: Sequence[str], n_disturbance: int,
                  output_names: Sequence[str] | None = None) -> tuple[EquationsOfMotion, IntegralLayouts]:
    """Equations of motion and layouts of a build.

    ``n_elastic`` modes (``omega`` circular frequencies, ``damping`` ratios) enter the state as
    ``eta_dot, eta`` when ``dynamic`` (quasi-flexible: they are eliminated by the static
    equilibrium); ``n_lag`` lag states follow; ``n_disturbance`` gust inputs.
    """
    nE = n_elastic
    modes = ElasticModes(np.eye(nE), np.diag(2 * damping[:nE] * omega[:nE]), np.diag(omega[:nE] ** 2),
                         tuple(str(i + 1) for i in range(nE)))
    eom = EquationsOfMotion(engines, modes if nE and dynamic else None)
    blocks = [(b.name, b.elements) for b in eom.state.blocks]
    if n_lag:
        blocks.append((LAG, [f"x_A_{i}" for i in range(n_lag)]))
    state = SignalLayout.from_blocks(blocks)
    inputs = SignalLayout.from_blocks([("controls", list(control_names)), ("thrust", [e.name for e in engines])])
    disturbance = SignalLayout.from_blocks([("w_gust", [f"w_{j}" for j in range(n_disturbance)]),
                                            ("w_gust_dot", [f"wdot_{j}" for j in range(n_disturbance)])])
    lay = IntegralLayouts(state, inputs, disturbance)
    return eom, (lay.with_outputs(output_names) if output_names is not None else lay)


__all__ = ["PARAMETERS", "PARAMETER_LAYOUT", "LAG", "SIX_DOF", "parameter_defaults", "parameter_units", "node_rows",
           "IntegralLayouts", "build_layouts"]
