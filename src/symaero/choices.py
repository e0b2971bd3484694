"""Names of the command-line choices, kept free of heavy imports.

The ``symaero`` parser is built from these tuples at start-up (``symaero --help`` must not
import casadi, numba or scipy); the modules that implement the choices import them from here,
so each list is defined once.
"""

from __future__ import annotations

#: discrete-to-continuous conversions of the linear UVLM (seed B.4)
CONVERSIONS = ("euler", "backward", "bilinear")
#: wake models of the time-stepping UVLM
WAKE_MODELS = ("prescribed", "rigid", "free")
#: input cases of ``symaero simulate``
SIMULATION_INPUTS = ("elevator-doublet", "aileron-doublet", "rudder-doublet", "gust-1cos", "wake-vortex", "control-history")
#: integrators of ``symaero simulate``
SIMULATION_METHODS = ("ros34pw2", "ros2", "rosenbrock", "cvodes")
#: model integration options of seed 4.2
INTEGRATIONS = ("rigid-database", "residual-model", "incremental-gust")
#: incremental aircraft models of seed table 5.1
INCREMENTAL_MODELS: dict[int, dict[str, str]] = {
    1: {"aerodynamics": "steady", "structure": "rigid", "integration": "incremental-gust"},
    2: {"aerodynamics": "steady", "structure": "quasi-flexible", "integration": "incremental-gust"},
    3: {"aerodynamics": "steady", "structure": "flexible", "integration": "incremental-gust"},
    4: {"aerodynamics": "unsteady", "structure": "flexible", "integration": "incremental-gust"},
}
