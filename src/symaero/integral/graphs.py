"""The CasADi graphs of the integral model, built from its build data (seed 3.3-3.4, 4.2).

* ``core(x, u, w, p)``: the outputs :data:`~.equations.CORE_OUTPUTS` of :func:`.equations.equations`;
* ``core_lag(x_s, u, L, p) -> (xs_dot, y, etadd, y_other, L_g)``: the partitioned form (the lag and gust loads
  per q as the input ``L``, the structural state ``x_s`` only: :mod:`.partitioned`);
* jacobians by AD of the inline expressions (through a call of a saved Function AD is several
  times slower), :class:`LazyJacobians`: ``lag`` (the partitioned integrator's W matrix) now,
  ``linearisation`` (``A, B, C, D, Lx, Lu`` in still air) when first needed;
* :func:`model_functions`: the derived ``parametric(x, u, w, p)`` and ``function(x, u, w)`` (the
  parameters at their defaults) of a core graph, built or loaded from the cache.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from .build_data import BuildData
from .equations import CORE_OUTPUTS, equations
from .layouts import IntegralLayouts

#: outputs of ``core_lag`` (``xdot``: the structural rows; ``y_other``: ``y`` without the station
#: rows, which are ``S_mon L_g``; ``L_g``: the nodal loads of the force summation)
LAG_OUTPUTS = ("xdot", "y", "etadd", "y_other", "L_g")


class LazyJacobians(dict):
    """The model's jacobian graphs by name, each built on first use from its builder.

    The linearisation jacobian of a model with a long unreduced wake costs tens of seconds of AD
    (the DC3's 2150 lag states: 46 s), and trim and simulation never need it; it is built only
    when :meth:`~.model.IntegralModel.linearisation_jacobians` first asks (``linearise_integral``
    uses the chain rule of :mod:`.chain_jacobians` instead). ``on_build(name, f)``
    (the build cache) is told of every graph built here. ``name in jacobians``: already built.
    """

    def __init__(self, built: dict | None = None, builders: dict | None = None) -> None:
        super().__init__(built or {})
        self.builders: dict = dict(builders or {})
        self.on_build = None

    def __missing__(self, name: str):
        if name not in self.builders:
            raise KeyError(name)
        f = self[name] = self.builders[name]()
        if self.on_build is not None:
            self.on_build(name, f)
        return f


def linearisation_function(layouts: IntegralLayouts, x: Any, u: Any, p: Any, xdot: Any, y: Any, F: Any, M: Any) -> ca.Function:
    """``(x, u, p) -> A, B, C, D, Lx, Lu`` of expressions of the model in still air (outputs
    ``{x_rigid; y}``, loads ``{F_total; M_total}``)."""
    y0 = ca.vertcat(x[layouts.rigid_rows], y)
    loads = ca.vertcat(F, M)
    return ca.Function("integral_linearisation", [x, u, p],
                       [ca.jacobian(xdot, x), ca.jacobian(xdot, u), ca.jacobian(y0, x), ca.jacobian(y0, u),
                        ca.jacobian(loads, x), ca.jacobian(loads, u)], ["x", "u", "p"], ["A", "B", "C", "D", "Lx", "Lu"])


def linearisation_from_core(core: ca.Function, layouts: IntegralLayouts) -> ca.Function:
    """The linearisation jacobian by AD through a call of ``core`` (a model loaded from the cache
    whose entry does not hold it yet)."""
    x = layouts.state.symbol("x")
    u = layouts.inputs.symbol("u")
    p = layouts.parameters.symbol("p")
    ex = dict(zip(CORE_OUTPUTS, core(x, u, ca.DM(np.zeros(layouts.disturbance.size)), p)))
    return linearisation_function(layouts, x, u, p, ex["xdot"], ex["y"], ex["F_total"], ex["M_total"])


def build_graphs(data: BuildData) -> tuple[ca.Function, ca.Function, LazyJacobians, list[str]]:
    """``(core, core_lag, jacobians, output names)`` of a build (module docstring)."""
    lay = data.layouts
    x = lay.state.symbol("x")
    u = lay.inputs.symbol("u")
    w = lay.disturbance.symbol("w")
    p = lay.parameters.symbol("p")
    ex = equations(data, x, u, w, p)
    core = ca.Function("integral_core", [x, u, w, p], [ex[k] for k in CORE_OUTPUTS], ["x", "u", "w", "p"],
                       list(CORE_OUTPUTS))
    xs = lay.structural.symbol("x_s")
    L = ca.MX.sym("L", data.Phi_R.shape[0])
    w0 = ca.DM(np.zeros(lay.disturbance.size))
    el = equations(data, ca.vertcat(xs, ca.DM.zeros(lay.n_lag)), u, w0, p, lag_loads=L)
    core_lag = ca.Function("integral_core_lag", [xs, u, L, p], [el[k] for k in LAG_OUTPUTS],
                           ["x_s", "u", "L", "p"], ["xs_dot", *LAG_OUTPUTS[1:]])
    e0 = equations(data, x, u, w0, p)
    sl = lay.structural.split(xs)
    f_lag = ca.vertcat(el["xdot"], sl["eta_dot"], el["etadd"]) if "eta_dot" in sl else el["xdot"]
    jac_lag = ca.Function("integral_jacobian_lag", [xs, u, L, p], [ca.jacobian(f_lag, xs), ca.jacobian(f_lag, L)],
                          ["x_s", "u", "L", "p"], ["J_xs", "J_L"])
    jacobians = LazyJacobians({"lag": jac_lag}, {"linearisation": lambda: linearisation_function(
        lay, x, u, p, e0["xdot"], e0["y"], e0["F_total"], e0["M_total"])})
    return core, core_lag, jacobians, list(ex["y_names"])


def model_functions(core: ca.Function, layouts: IntegralLayouts, parameter_defaults: np.ndarray) -> tuple[ca.Function, ca.Function]:
    """``(parametric, function)``: ``(x, u, w, p) -> (xdot, y)`` and ``(x, u, w) -> (xdot, y)`` at
    ``parameter_defaults``, calls of ``core``."""
    x = layouts.state.symbol("x")
    u = layouts.inputs.symbol("u")
    w = layouts.disturbance.symbol("w")
    p = layouts.parameters.symbol("p")
    out = core(x, u, w, p)
    parametric = ca.Function("integral_model_p", [x, u, w, p], [out[0], out[1]], ["x", "u", "w", "p"], ["xdot", "y"])
    out0 = core(x, u, w, ca.DM(parameter_defaults))
    function = ca.Function("integral_model", [x, u, w], [out0[0], out0[1]], ["x", "u", "w"], ["xdot", "y"])
    return parametric, function


__all__ = ["LAG_OUTPUTS", "LazyJacobians", "build_graphs", "linearisation_function", "linearisation_from_core", "model_functions"]
