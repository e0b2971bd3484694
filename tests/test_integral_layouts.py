"""The integral model's split (issue 14.3): build data, equations of (x, u, w, p), named layouts.

A coarse generic transport (one fresh build, ~2 s) serves every test."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from test_integral_model import coarse_transport

from symaero.flight import atmosphere as isa
from symaero.flight.trim import RIGID_STATE
from symaero.integral import build_data, layouts
from symaero.integral.equations import CORE_OUTPUTS, equations
from symaero.integral.model import IntegralModel, IntegralOptions
from symaero.model import model_from_dict

#: two graphs of the same expressions evaluated by CasADi's virtual machine: equal up to the
#: round-off of a different operation order, a few ulps times the depth of the longest sums
#: (the force summation over ~1e3 nodal loads): 1e3 * 2.2e-16 ~ 2e-13, with margin
ROUND_OFF = 1e-11


@pytest.fixture(scope="module")
def built():
    md = model_from_dict(coarse_transport(n_chord=(3, 2, 2)), "coarse_transport")
    return IntegralModel(md, 100.0, 1000.0, IntegralOptions.from_model(md))


def _covers_once(lay) -> None:
    """The blocks' slices cover ``0..size-1`` exactly once, in order, and every name is unique."""
    hits = np.zeros(lay.size, int)
    for b in lay.blocks:
        hits[b.slice] += 1
        assert b.slice.stop - b.slice.start == len(b.elements)
    assert np.all(hits == 1)
    assert len(set(lay.names)) == lay.size == len(lay.names)
    assert len(set(lay.block_names)) == len(lay.block_names)
    for k, name in enumerate(lay.names):
        assert lay.index(name) == k


def test_layouts_cover_every_vector_once(built):
    lay = built.layouts
    for v in (lay.state, lay.inputs, lay.disturbance, lay.parameters, lay.outputs):
        _covers_once(v)
    # the rigid state leads, the lag block is last; structural + lag partition the state
    assert lay.state.names[:RIGID_STATE.size] == RIGID_STATE.names
    assert lay.rigid_rows == list(range(RIGID_STATE.size))
    assert lay.state.block_names[-1] == layouts.LAG and lay.n_lag == built.nA > 0
    rows = np.r_[np.arange(lay.state.size)[lay.structural_slice], np.arange(lay.state.size)[lay.lag_slice]]
    assert np.array_equal(rows, np.arange(lay.state.size))
    assert lay.structural.names == lay.state.names[lay.structural_slice]
    x = np.arange(lay.state.size, dtype=float)
    xs, xA = lay.split_lag(x)
    assert np.array_equal(np.concatenate([xs, xA]), x) and xA.size == built.nA
    assert lay.disturbance.block("w_gust").size == built.n_surface
    # the facade's layouts are the build's
    assert built.state is lay.state and built.outputs is lay.outputs and built.data.layouts is lay
    assert built.equilibrium_view().state.names == lay.structural.names


def test_six_dof_rows_of_a_node():
    v = np.arange(6 * 5)
    assert np.array_equal(v[layouts.node_rows(3)], v.reshape(-1, 6)[3, :3])
    assert np.array_equal(v[layouts.node_rows(3, "rotation")], v.reshape(-1, 6)[3, 3:])
    _covers_once(layouts.SIX_DOF)


def test_parameter_defaults_reproduce_the_build_point(built):
    p0 = built.parameter_defaults
    assert layouts.PARAMETER_LAYOUT.names == [name for name, _, _ in layouts.PARAMETERS]
    assert set(layouts.parameter_units()) == set(built.parameters.names)
    assert np.array_equal(p0, layouts.parameter_defaults(built.options.cd0))
    assert p0[built.parameters.index("dT_isa")] == 0.0
    # at the defaults, a state at the build speed and altitude sees the build's density and
    # dynamic pressure (ISA: the same closed form, so equal to round-off, 1e-12)
    x = built.state.vector(u=built.speed, r_D=-built.altitude)
    out = dict(zip(CORE_OUTPUTS, built.core(x, np.zeros(built.inputs.size), built.zero_disturbance(), p0)))
    rho = float(out["rho"])
    assert abs(rho - isa.isa(built.altitude).density) < 1e-12 * rho
    assert abs(0.5 * rho * built.speed**2 - built.dynamic_pressure) < 1e-12 * built.dynamic_pressure


def test_equations_at_the_defaults_equal_the_facade(built):
    d = built.data
    x = d.layouts.state.symbol("x")
    u = d.layouts.inputs.symbol("u")
    w = d.layouts.disturbance.symbol("w")
    ex = equations(d, x, u, w, ca.DM(built.parameter_defaults))
    f = ca.Function("f", [x, u, w], [ex["xdot"], ex["y"]])
    assert ex["y_names"] == built.outputs.names
    rng = np.random.default_rng(7)
    for _ in range(3):
        x0 = 1e-2 * rng.normal(size=built.state.size)
        x0[built.state.index("u")], x0[built.state.index("w")] = 100.0, 4.0
        x0[built.state.index("r_D")] = -1000.0
        u0 = 1e-2 * rng.normal(size=built.inputs.size)
        u0[built.inputs["thrust"]] = 2e4
        w0 = rng.normal(size=built.disturbance.size)
        for a, b in zip(f(x0, u0, w0), built.function(x0, u0, w0)):
            a, b = np.asarray(a), np.asarray(b)
            assert np.abs(a - b).max() <= ROUND_OFF * np.abs(b).max()
    # the partitioned form: lag and gust loads as an input, xdot of the structural rows only
    xs = d.layouts.structural.symbol("x_s")
    L = ca.MX.sym("L", built.Phi_R.shape[0])
    el = equations(d, ca.vertcat(xs, ca.DM.zeros(built.nA)), u, ca.DM(built.zero_disturbance()),
                   ca.DM(built.parameter_defaults), lag_loads=L)
    assert el["xdot"].shape == (d.layouts.structural.size, 1)
    g = ca.Function("g", [xs, u, L], [el["xdot"], el["y"], el["etadd"]])
    xs0, L0 = d.layouts.split_lag(x0)[0], rng.normal(size=built.Phi_R.shape[0])
    for a, b in zip(g(xs0, u0, L0), built.lag_equations(xs0, u0, L0).values()):
        a, b = np.asarray(a), np.asarray(b)
        assert np.abs(a - b).max() <= ROUND_OFF * max(np.abs(b).max(), 1e-300)


def test_strategy_flags_of_the_integration_options():
    s = build_data.Strategy.of("rigid-database", "flexible", 4)
    assert s.dynamic and not s.quasi_static and not s.quasi_flexible_loads and s.database_on_elastic
    s = build_data.Strategy.of("residual-model", "quasi-flexible", 4)
    assert s.quasi_static and not s.dynamic and s.quasi_flexible_loads and s.residual_deflection
    s = build_data.Strategy.of("incremental-gust", "flexible", 4)
    assert not s.database_on_elastic and not s.residual_deflection
    s = build_data.Strategy.of("residual-model", "rigid", 0)
    assert not (s.dynamic or s.quasi_static or s.residual_deflection)


def test_cache_arrays_round_trip(built):
    arrays = build_data.entry_arrays(built.rfa, built.modal)
    rfa, modal = build_data.restore_constants(arrays, build_data.entry_names(built.rfa, built.modal))
    for k in build_data.RFA_FIELDS:
        a, b = getattr(rfa, k), getattr(built.rfa, k)
        a, b = (v.toarray() if hasattr(v, "toarray") else np.asarray(v) for v in (a, b))
        assert np.array_equal(a, b), k
    assert np.array_equal(modal.omega, built.modal.omega) and modal.labels == built.modal.labels
    m = build_data.mass_properties(modal)
    assert m == built.mass and m.mass == built.modal.total_mass
