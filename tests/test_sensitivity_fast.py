"""The fast tangent stage of :mod:`symaero.integral.sensitivity` against the model's own graphs (issue 12,
cost of a gradient): the compiled vortex-normalwash kernel against the CasADi graph of
``panel_normalwash`` and its ``jtimes``; the projected small part and outputs against the partitioned
model's graphs; a whole encounter run with tangents against the run on the inlined graphs.

Tolerances: the fast paths are the same functions with the sums reassociated (generalised forces as
quadratic forms, projections folded into constants, closed-form field derivatives), so they agree to
round-off: ``1e-12`` relative for single evaluations (condition numbers of the sums ~1e2 times eps), and
``1e-10`` for whole trajectories (the round-off of ~500 steps carried by a stable system)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from test_worst_case import ENC, rigid, unsteady  # noqa: F401 (the coarse models' fixtures)

from symaero.aero.flow import BODY_TO_GEOMETRY
from symaero.flight.disturbance_fields import BurnhamHallock, LineVortex, OneMinusCosineGust, VortexPair, body_points
from symaero.flight.vortex_normalwash import VortexNormalwash
from symaero.integral import sensitivity as sensitivity_module
from symaero.integral.encounter import WakeEncounter
from symaero.integral.parameterised import encounter_field
from symaero.integral.partitioned import PartitionedModel
from symaero.integral.projected import CUT_GRAPH_SUPPORTED, projected_outputs, projected_small_part
from symaero.integral.sensitivity import Sensitivity

#: the projected stage needs casadi >= 3.7 (older versions use the inlined graphs: projected.CUT_GRAPH_SUPPORTED)
needs_cut = pytest.mark.skipif(not CUT_GRAPH_SUPPORTED, reason=f"casadi {ca.__version__} cannot cut graphs (3.7 can)")


def _states(point, rng, n: int):
    """Perturbed trim states along an encounter (positions up to 200 m ahead)."""
    lay = point.model.layouts.structural
    x0 = np.asarray(point.trim.x, float)[:lay.size]
    for k in range(n):
        x = x0 + 0.02 * rng.standard_normal(x0.size) * np.maximum(np.abs(x0), 1.0)
        x[lay["r_G"]] = [30.0 + 60.0 * k, 2.0 * rng.standard_normal(), rng.standard_normal()]
        yield x


def _pair_offset(p):
    """A field that is not an encounter: a Burnham-Hallock vortex plus a Lamb-Oseen pair, parameters in
    the circulation, the core radius, a point and the axis angles."""
    bh = LineVortex(300.0 + p[0], 1.5 + 0.1 * p[1], (80.0, p[2], -2.0), 1.2 + 0.1 * p[1], 0.05 * p[0],
                    profile=BurnhamHallock())
    return bh + VortexPair(500.0, 40.0, 2.0, (120.0, 5.0 + p[2], 1.0), np.pi / 2 + 0.1 * p[0], 0.02)


@pytest.mark.parametrize("which", ["encounter", "sum"])
def test_vortex_kernel_equals_the_field_graph_and_its_tangents(rigid, which):
    # values and forward derivatives (state and parameter directions) of the kernel against the CasADi
    # graph of model.field_disturbance (panel_normalwash with the field's jtimes rate) and its jtimes
    m = rigid.model
    n_p = 5 if which == "encounter" else 3
    field = encounter_field(WakeEncounter(d_V=100.0), 0.0, ENC) if which == "encounter" else _pair_offset
    p = np.array([60.0, 2.0, 1.5, 100.0, 120.0]) if which == "encounter" else np.array([0.3, -0.4, 1.2])
    vn = VortexNormalwash.of(field, n_p, body_points(m.surface_points(), m.cg), m.surface_normals() @ BODY_TO_GEOMETRY)
    assert vn is not None
    lay = m.layouts.structural
    xs, t, ps, dx = ca.MX.sym("x", lay.size), ca.MX.sym("t"), ca.MX.sym("p", n_p), ca.MX.sym("dx", lay.size, n_p)
    w = m.field_disturbance(field(ps), ca.vertcat(xs, ca.DM.zeros(m.nA)), t)
    ref = ca.Function("ref", [xs, t, ps, dx], [w, ca.jtimes(w, ca.vertcat(xs, ps), ca.vertcat(dx, ca.DM.eye(n_p)))])
    rng = np.random.default_rng(3)
    rig = [lay[k] for k in ("r_G", "Theta", "V_B", "omega_B")]
    pm = PartitionedModel.of(m)
    for k, x in enumerate(_states(rigid, rng, 4)):
        tt = 0.4 * k + 0.1
        d = rng.standard_normal((lay.size, n_p))
        W, DW = (np.asarray(v) for v in ref(x, tt, p, d))
        wn, wnd = vn(*(x[r] for r in rig), tt, p, tuple(d[r] for r in rig))
        mine = np.zeros((W.shape[0], 1 + n_p))
        mine[pm._w], mine[pm._wd] = wn, wnd
        assert np.abs(mine[:, 0] - W[:, 0]).max() < 1e-12 * np.abs(W).max()
        assert np.all(np.abs(mine[:, 1:] - DW).max(axis=0) < 1e-12 * np.abs(DW).max(axis=0))
        w0, w1 = vn(*(x[r] for r in rig), tt, p)  # values only: the same numbers
        assert np.array_equal(w0[:, 0], wn[:, 0]) and np.array_equal(w1[:, 0], wnd[:, 0])


def test_vortex_kernel_declines_other_fields(rigid):
    m = rigid.model
    gust = lambda p: OneMinusCosineGust(5.0, 30.0 + p[0])  # noqa: E731
    assert VortexNormalwash.of(gust, 1, body_points(m.surface_points(), m.cg), m.surface_normals()) is None


@needs_cut
@pytest.mark.parametrize("which", ["rigid", "unsteady"])
def test_projected_small_part_and_outputs_equal_the_model_graphs(rigid, unsteady, which):
    point = rigid if which == "rigid" else unsteady
    m = point.model
    pm = PartitionedModel.of(m)
    f = projected_small_part(m).function
    names = ["wing_y2p79_My", "vtp_z1p85_My", "n_z", "alpha", "Fz"]
    fy, B = projected_outputs(m, names)
    kidx = [m.outputs.names.index(n) for n in names]
    Qz = pm.Phi @ np.linalg.inv(pm.Phi.T @ pm.Phi)
    rng = np.random.default_rng(5)
    u0 = np.asarray(point.trim.u, float)
    for x in _states(point, rng, 3):
        u = u0 + 0.01 * rng.standard_normal(u0.size)
        z = 50.0 * rng.standard_normal(pm.nz)
        a = [np.asarray(v).ravel() for v in pm.f_s(x, z, u)]
        b = [np.asarray(v).ravel() for v in f(x, z, u)]
        assert np.abs(a[0] - b[0]).max() < 1e-12 * np.abs(a[0]).max()
        if pm.nuA:
            assert np.abs(a[1][pm.nuA // 2:] - b[1]).max() < 1e-12 * np.abs(b[1]).max()
        L = Qz @ z + pm.A0G @ rng.standard_normal(pm.nw)  # loads outside the span of Phi too
        y = np.asarray(pm.f_y(x, u, L)).ravel()[kidx]
        yp = np.asarray(fy(x, u, B.T @ L)).ravel()
        assert np.all(np.abs(y - yp) < 1e-12 * np.maximum(np.abs(y), 1e-300) + 1e-13 * np.abs(y).max())


@needs_cut
def test_fast_encounter_run_equals_the_inlined_graphs(rigid, monkeypatch):
    # the whole tangent run (stage, W solves, outputs and their tangents) on the fast path and on the
    # model's inlined graphs: outputs and tangents equal to the trajectory's round-off
    names = ["wing_y2p79_My", "n_z", "vtp_z1p85_My"]
    field = encounter_field(WakeEncounter(d_V=100.0), 0.0, ENC)
    p = np.array([60.0, 2.0, 1.5, 100.0, 120.0])
    fast = Sensitivity(rigid, 5, names, field=field)
    assert fast._vortex is not None and fast._proj is not None
    r = fast.run(p, 1.2, 0.01)
    monkeypatch.setattr(sensitivity_module, "PROJECTED", False)
    slow = Sensitivity(rigid, 5, names, field=field)
    assert slow._vortex is None and slow._proj is None
    q = slow.run(p, 1.2, 0.01)
    assert np.all(np.abs(r.y - q.y).max(axis=0) < 1e-10 * np.abs(q.y).max(axis=0))
    assert np.all(np.abs(r.dy - q.dy).max(axis=(0, 1)) < 1e-10 * np.abs(q.dy).max(axis=(0, 1)))
    assert np.abs(r.states[3] - q.states[3]).max() < 1e-10 * np.abs(q.states[3]).max()  # the panel gusts


def test_other_fields_and_accelerometer_outputs_keep_the_graphs(rigid, monkeypatch):
    # a field the kernel does not know (a 1-cos gust whose gradient is the parameter) stays in the stage
    # graph around the projected small part; an accelerometer output (not a projection of the nodal
    # loads) keeps the model's output graph; both equal the inlined graphs, and the tangents equal
    # central differences (steps: the gust is C1 in H, truncation ~(st/H)^2 ~ 1e-9)
    names = ["wing_y2p79_My", "n_z_cockpit"]
    field = lambda p: OneMinusCosineGust(4.0, 20.0 + p[0], start=-40.0)  # noqa: E731
    p = np.array([5.0])
    fast = Sensitivity(rigid, 1, names, field=field)
    assert fast._vortex is None and (fast._proj is not None) == CUT_GRAPH_SUPPORTED
    assert fast._LA0G.shape[0] == fast.pm.A0G.shape[0]  # (the accelerometer: the model's output graph)
    r = fast.run(p, 0.8, 0.01)
    monkeypatch.setattr(sensitivity_module, "PROJECTED", False)
    q = Sensitivity(rigid, 1, names, field=field).run(p, 0.8, 0.01)
    assert np.all(np.abs(r.y - q.y).max(axis=0) < 1e-10 * np.abs(q.y).max(axis=0))
    assert np.all(np.abs(r.dy - q.dy).max(axis=(0, 1)) < 1e-10 * np.abs(q.dy).max(axis=(0, 1)))
    st = 1e-3
    fd = (fast.run(p + st, 0.8, 0.01, tangent=False).y - fast.run(p - st, 0.8, 0.01, tangent=False).y) / (2 * st)
    assert np.all(np.abs(fd - r.dy[:, :, 0]).max(axis=0) < 1e-6 * np.abs(r.dy[:, :, 0]).max(axis=0))
