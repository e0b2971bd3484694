"""The integral model in still air with its lag states at zero, from the partitioned graph.

A trim point of the incremental UVLM form (2.2.55) has zero lag states and, in still air, zero
gust loads, so the lag and gust loads ``L`` of the partitioned graph
:attr:`~.model.IntegralModel.core_lag` are exactly zero there: the rigid and elastic rows of
``xdot`` and the outputs ``y`` of the whole graph :attr:`~.model.IntegralModel.core` at
``(x_s, x_A = 0, u, w = 0)`` are those of ``core_lag(x_s, u, L = 0)`` (the terms
``D x_A``, ``A0G w``, ``A1G wdot`` that ``L`` stands for vanish). The partitioned graph has no
lag system in it (the generic transport's: 4 MB against the whole graph's 48 MB), so trim and
the trim outputs never load the whole graph of a cached build.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import flight_point as fp
from .model import EquilibriumView, IntegralModel

#: rows of the aerodynamic force and moment (body axes, about the CG) among the model's outputs
FORCE_OUTPUTS = ("Fx", "Fy", "Fz")
MOMENT_OUTPUTS = ("Mx", "My", "Mz")


class StillAirView(EquilibriumView):
    """:class:`~.model.EquilibriumView` (the trim interface of :mod:`symaero.flight.trim` on the
    rigid and elastic states) whose expressions are a call of the partitioned graph with zero
    lag and gust loads (module docstring)."""

    def symbolic(self):
        m = self.model
        x = ca.MX.sym("x", self.state.size)
        c = ca.MX.sym("c", len(self.control_names))
        T = ca.MX.sym("thrust", len(m.engines))
        ex = m.lag_equations(x, ca.vertcat(c, T), ca.DM.zeros(m.Phi_R.shape[0]))
        y = ex["y"]
        names = m.outputs.names
        F = y[[names.index(k) for k in FORCE_OUTPUTS]]
        M = y[[names.index(k) for k in MOMENT_OUTPUTS]]
        F_T, M_T = m.eom.thrust_loads(T)
        pv = m.parameters.split(ca.DM(m.parameter_defaults))
        rho = fp.density(-x[m.state.index("r_D")], pv["dT_isa"])
        return x, c, T, {"xdot": ex["xdot"], "y": y, "y_names": names, "F_aero": F, "M_aero": M,
                         "F_total": F + F_T, "M_total": M + M_T, "rho": rho, "etadd": ex["etadd"]}


def still_air_outputs(model: IntegralModel, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Outputs ``y`` at a state whose lag states are zero, in still air (``core_lag`` with
    ``L = 0``; any other state: the whole graph)."""
    m = model
    x = np.asarray(x, float).ravel()
    nS = m.state.size - m.nA
    if np.any(x[nS:]):
        return np.asarray(m.function(x, u, m.zero_disturbance())[1]).ravel()
    return np.asarray(m.core_lag(x[:nS], u, np.zeros(m.Phi_R.shape[0]), m.parameter_defaults)[1]).ravel()


__all__ = ["StillAirView", "still_air_outputs"]
