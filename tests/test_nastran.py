"""Nastran-format models: the bulk-data reader, and the DC3 of DLR's Loads Kernel end to end.

References are independent of the code under test: hand-computed card values and frames,
the CONM2 sums of the lumped-mass files, a generalised eigenvalue solve of the reduced K, M
(``scipy.linalg.eig``, not the shifted problem), mirror symmetry of the aircraft, and the
steady VLM of a hand-written TOML of the same wing planform.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from conftest import MODELS, run_cli
from symaero.nastran.cards import NastranError, parse_real, read_bulk
from symaero.nastran.coords import coordinate_systems

DC3 = MODELS / "dc3"
TOML = DC3 / "dc3.toml"


# ---------------------------------------------------------------------------------------------
# reader


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_reals_with_implicit_exponent():
    assert parse_real("5.9-18") == 5.9e-18
    assert parse_real("7.00+10") == 7.0e10
    assert parse_real("-.80273") == -0.80273
    assert parse_real("1.5D-3") == 1.5e-3
    assert parse_real("3.553E-2") == 3.553e-2


def test_small_large_free_fields_and_continuations(tmp_path):
    text = (
        "$ comment\n"
        "GRID    1               1.0     2.0-5   3.+1\n"
        "GRID*   2                               4.0             5.0             *\n"
        "*       6.0\n"
        "GRID,3,,7.,8.,9.\n"
        "CAERO1   5401001    1001       0       7      12                       1+\n"
        "+        6.88999-3.68000 .150999 4.32000 6.88999 0.00000 .150999 4.32000\n"
        "SET1    10      1       THRU    3       7       9       THRU    11      +\n"
        "+       20\n"
    )
    bulk = read_bulk([_write(tmp_path, "a.bdf", text)])
    g = {c.integer(0, "ID"): [c.real(i, "X", 0.0) for i in (2, 3, 4)] for c in bulk.get("GRID")}
    assert g == {1: [1.0, 2.0e-5, 30.0], 2: [4.0, 5.0, 6.0], 3: [7.0, 8.0, 9.0]}
    ca = bulk.get("CAERO1")[0]
    assert ca.integer(3, "NSPAN") == 7 and ca.integer(4, "NCHORD") == 12 and ca.integer(7, "IGID") == 1
    assert ca.real(8, "X1") == 6.88999 and ca.real(9, "Y1") == -3.68 and ca.real(15, "X43") == 4.32
    assert bulk.get("SET1")[0].id_list(1, "G") == [1, 2, 3, 7, 9, 10, 11, 20]


def test_include_relative_to_the_including_file(tmp_path):
    (tmp_path / "sub").mkdir()
    _write(tmp_path / "sub", "grids.bdf", "GRID    5               1.0     0.0     0.0\n")
    main = _write(tmp_path, "main.bdf", "include 'sub/grids.bdf'\nGRID    6               2.0     0.0     0.0\n")
    bulk = read_bulk([main])
    assert [c.integer(0, "ID") for c in bulk.get("GRID")] == [5, 6]


def test_nested_cord2r_against_hand_computed_frames(tmp_path):
    # system 1: origin (1, 2, 3), rotated 90 deg about z (x1 = basic y, y1 = -basic x);
    # system 2 defined in 1: origin (1, 0, 0)_1, rotated 90 deg about x1 (z2 = -y1, y2 = z1)
    text = ("CORD2R         1       0     1.0     2.0     3.0     1.0     2.0     4.0+\n"
            "+            1.0     3.0     3.0\n"
            "CORD2R         2       1     1.0     0.0     0.0     1.0    -1.0     0.0+\n"
            "+            2.0     0.0     0.0\n"
            "GRID         10       2     0.0     0.0     1.0\n")
    bulk = read_bulk([_write(tmp_path, "c.bdf", text)])
    cs = coordinate_systems(bulk)
    assert np.allclose(cs[1].axes, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    # axes of 2 in basic: x2 = x1 = (0,1,0), z2 = -y1 = (1,0,0), y2 = z2 x x2 = (0,0,1)
    assert np.allclose(cs[2].axes, [[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    assert np.allclose(cs[2].origin, [1.0, 3.0, 3.0])
    # point (0, 0, 1) in 2 = origin + z2
    assert np.allclose(cs[2].to_basic([0.0, 0.0, 1.0]), [2.0, 3.0, 3.0])


def test_errors_name_file_card_and_field(tmp_path):
    bad = _write(tmp_path, "u.bdf", "GRID    1               0.0     0.0     0.0\nFOOBAR  1       2\n")
    with pytest.raises(NastranError, match=r"u\.bdf:2: FOOBAR: unknown card"):
        read_bulk([bad], known={"GRID"})
    cs = _write(tmp_path, "cs.bdf", "CORD2R         5       9     0.0     0.0     0.0     0.0     0.0     1.0+\n"
                                     "+            1.0     0.0     0.0\n")
    with pytest.raises(NastranError, match=r"cs\.bdf:1: CORD2R 5 field 3 \(RID\): reference coordinate system 9 is not defined"):
        coordinate_systems(read_bulk([cs]))
    from symaero.nastran.structure import read_grids
    g = _write(tmp_path, "g.bdf", "GRID    1       7       0.0     0.0     0.0\n")
    with pytest.raises(NastranError, match=r"GRID 1 field 3 \(CP\): coordinate system 7 is not defined"):
        b = read_bulk([g])
        read_grids(b, coordinate_systems(b))
    s = _write(tmp_path, "s.bdf", "SET1    3       1       THRU\n")
    with pytest.raises(NastranError, match=r"SET1 3 field 4 \(G\): THRU needs a first and a last ID"):
        read_bulk([s]).get("SET1")[0].id_list(1, "G")


def test_set1_node_that_does_not_exist(tmp_path, dc3_structure):
    from symaero.model import model_from_dict
    from symaero.integral.model import monitor_stations

    mon = (DC3 / "fem" / "export_monitoring-stations.csv").read_text().replace("64090001THRU    64090031",
                                                                                  "64090001THRU    64099999", 1)
    p = _write(DC3 / "fem", "_test_bad_monitoring.csv", mon)
    try:
        raw = _dc3_dict()
        raw["nastran"]["monitoring"] = ["fem/_test_bad_monitoring.csv"]
        m = model_from_dict(raw, str(TOML))
        s = dc3_structure[0]
        with pytest.raises(NastranError, match=r"_test_bad_monitoring\.csv:\d+: SET1 64090001 field 3 \(G\): GRID 64090032 does not exist"):
            monitor_stations(m, s, np.zeros(3))
    finally:
        p.unlink()


# ---------------------------------------------------------------------------------------------
# the DC3


def _dc3_dict() -> dict:
    import tomllib
    return tomllib.loads(TOML.read_text())


@pytest.fixture(scope="module")
def dc3():
    from symaero.model import load_model
    return load_model(TOML)


@pytest.fixture(scope="module")
def dc3_structure(dc3):
    from symaero.structure.modes import free_free_modes
    from symaero.structure.stick import build_structure
    s = build_structure(dc3)
    return s, free_free_modes(s, 20)


def _conm2_sums():
    """Mass, CG and inertia about the CG (basic axes) summed from the CONM2 cards (CID 0 or -1)."""
    from symaero.nastran.structure import read_grids
    bulk = read_bulk([DC3 / "fem" / "structure_only.bdf"], ignored={"CBAR", "PBAR", "MAT1"})
    grids = read_grids(bulk, coordinate_systems(bulk))
    m, r, J = [], [], np.zeros((3, 3))
    for c in bulk.get("CONM2"):
        cid = c.integer(2, "CID", 0)
        assert cid in (0, -1)
        off = np.array([c.real(4 + i, "X", 0.0) for i in range(3)])
        # CID -1: X1..X3 are the CG in basic coordinates; CID 0: an offset from the grid
        x = off if cid == -1 else grids.xyz[grids.index[c.integer(1, "G")]] + off
        i11, i21, i22, i31, i32, i33 = (c.real(k, "I", 0.0) for k in range(8, 14))
        J += np.array([[i11, -i21, -i31], [-i21, i22, -i32], [-i31, -i32, i33]])
        m.append(c.real(3, "M"))
        r.append(x)
    m, r = np.array(m), np.array(r)
    cg = (m[:, None] * r).sum(0) / m.sum()
    d = r - cg
    J += np.einsum("i,ij,ik->jk", m, d, d) * -1 + np.eye(3) * np.einsum("i,ij,ij->", m, d, d)
    return m.sum(), cg, J


def test_mass_cg_inertia_of_mgg_equal_the_lumped_mass_files():
    from symaero.model import model_from_dict
    from symaero.nastran.model import nastran_gset
    from symaero.structure.modes import rigid_body_properties

    raw = _dc3_dict()
    raw["nastran"]["matrices"]["file"] = "fem/SOL103_structure_only.mtx.h5"
    g, _ = nastran_gset(model_from_dict(raw, str(TOML)))
    m, cg, J = rigid_body_properties(g.grids.xyz, g.M)
    m_ref, cg_ref, J_ref = _conm2_sums()
    # the matrices hold exactly the CONM2 values: agreement to round-off of the sums
    assert m == pytest.approx(m_ref, rel=1e-12)
    assert np.allclose(cg, cg_ref, rtol=0, atol=1e-10)
    assert np.allclose(J, J_ref, rtol=1e-10, atol=1e-8 * np.abs(J_ref).max())


def test_mass_case_m3_is_the_mtow(dc3, dc3_structure):
    _, modes = dc3_structure
    # M3 = structure + payload and fuel; its total is the tutorial's MTOW (0.01 kg: printed digits)
    assert modes.total_mass == pytest.approx(dc3.extra["loads"]["MTOW"], abs=0.01)
    assert abs(modes.cg[1]) < 1e-6  # symmetric aircraft


def test_rigid_body_modes_carry_no_strain_energy(dc3_structure):
    s, modes = dc3_structure
    E = modes.Phi_gR.T @ s.K_gg @ modes.Phi_gR
    scale = np.abs(s.K_gg).max() * np.abs(modes.Phi_gR).max() ** 2
    assert np.abs(E).max() < 1e-12 * scale
    # and the rigid modes satisfy the RBE2 constraints (they lie in the range of T)
    q = np.linalg.lstsq(s.mpc, modes.Phi_gR, rcond=None)[0]
    assert np.allclose(s.mpc @ q, modes.Phi_gR, atol=1e-10)


def test_elastic_frequencies_are_the_eigenvalues_of_the_imported_matrices(dc3_structure):
    s, modes = dc3_structure
    T = s.mpc
    lam = sla.eig(T.T @ s.K_gg @ T, T.T @ s.M_gg @ T, right=False)
    lam = np.sort(lam[np.isfinite(lam)].real)
    elastic = lam[lam > (2 * np.pi * 0.1) ** 2][:20]
    # QZ (scipy eig) on a pencil with a singular M (massless rotations: infinite eigenvalues)
    # resolves the finite ones to about 1e-8 relative (measured 1.7e-8 at most)
    assert np.allclose(modes.omega**2, elastic, rtol=1e-7)
    assert np.allclose(np.diag(modes.Phi_gE.T @ s.M_gg @ modes.Phi_gE), 1.0, atol=1e-10)
    assert np.all(modes.damping == 0.02)


def test_gm_of_the_export_is_the_rbe2_constraint(dc3):
    from symaero.nastran.matrices import read_h5_matrices
    from symaero.nastran.model import nastran_gset
    g, _ = nastran_gset(dc3)
    GM = read_h5_matrices(DC3 / "fem" / "SOL103_M3.mtx.h5", ("GM",))["GM"].toarray()
    m_dof = np.setdiff1d(np.arange(g.T.shape[0]), g.n_dof)
    assert GM.shape == (1170, 498) and m_dof.size == 1170
    assert np.allclose(g.T[m_dof], GM) and np.allclose(g.T[g.n_dof], np.eye(498))


def test_lattice_follows_the_boxes(dc3):
    from symaero.geometry.lattice import build_lattice
    lat = build_lattice(dc3)
    assert lat.n_panels == 1056
    # aileron boxes chordwise behind the outer wing share its strips: one wake per strip
    assert int(lat.trailing_edge.sum()) == len(lat.strips)
    eff = {n: lat.control_effect[i] for i, n in enumerate(lat.control_names)}
    assert np.count_nonzero(eff["elevator"]) == 70 and np.count_nonzero(eff["rudder"]) == 30
    assert np.count_nonzero(eff["aileron"]) == 160 and eff["aileron"].sum() == 0.0
    # box corners: CAERO1 5401001 box (0, 0) from P1 = (6.88999, -3.68, 0.150999), chord 4.32 / 12, span 3.68 / 7
    k = lat.component_panels("left-wing")[0]
    assert np.allclose(lat.corners[k, 0], [6.88999, -3.68, 0.150999])
    assert np.allclose(lat.corners[k, 2], [6.88999 + 4.32 / 12, -3.68 + 3.68 / 7, 0.150999])


def test_spline_moves_rigidly_and_conserves_resultants(dc3, dc3_structure):
    from symaero.coupling.femspline import build_spline, check_rigid_motion
    from symaero.geometry.lattice import build_lattice
    s, _ = dc3_structure
    sp_ = build_spline(s, build_lattice(dc3))
    assert sp_.unconnected.size == 0
    err = check_rigid_motion(sp_)
    assert max(err.values()) < 1e-10


def _wing_only(raw: dict) -> dict:
    raw = dict(raw)
    na = dict(raw["nastran"])
    na["surface"] = [s for s in na["surface"] if "wing" in s["name"]]
    na["aero"] = [f for f in na["aero"] if "wing" in f]
    na["control"] = [c for c in na["control"] if c["name"] == "aileron"]
    na["w2gj"] = ""
    raw["nastran"] = na
    return raw


def test_cl_alpha_of_the_caero1_lattice_equals_the_vlm_of_the_same_planform():
    from symaero.aero.steady import steady_solve
    from symaero.model import model_from_dict

    raw = _dc3_dict()
    nas = model_from_dict(_wing_only(raw), str(TOML))
    # the right wing written by hand: LE points and chords of CAERO1 6401001..6404001 (the
    # aileron's chord added to the outer wing's), mirrored; uniform spacing as the boxes
    sec = [{"le": [6.88999, 0.0, 0.150999], "chord": 4.32, "n_span": 7},
           {"le": [6.88999, 3.68, 0.150999], "chord": 4.32, "n_span": 5},
           {"le": [7.65850, 6.34324, 0.357169], "chord": 2.61390 + 0.937596, "n_span": 20},
           {"le": [9.78999, 13.7299, 0.929000], "chord": 1.04512 + 0.374879}]
    hand = model_from_dict({"reference": raw["reference"], "flight": raw["flight"],
                            "surface": [{"name": "wing", "symmetric": True, "n_chord": 12, "section": sec}]})
    slopes = []
    for m in (nas, hand):
        a, b = (steady_solve(m, x, mach=0.27, speed=70.0) for x in (0.0, 2.0))
        slopes.append((b.CL - a.CL) / np.deg2rad(2.0))
    # same planform, different chordwise division outboard (12 vs 10 + 4 boxes): the slopes
    # agree to the VLM's discretisation error (0.5 %, measured 0.1 %)
    assert slopes[0] == pytest.approx(slopes[1], rel=5e-3)
    assert 4.0 < slopes[0] < 6.0  # finite wing of aspect ratio 8.4 at M 0.27


@pytest.fixture(scope="module")
def dc3_trim(dc3):
    from symaero.integral.linearise import trim_integral
    from symaero.integral.model import IntegralModel, IntegralOptions
    opts = dataclasses.replace(IntegralOptions.from_model(dc3), modes=8, wake_dx=3.0, wake_length=12.0,
                               wake_tol=0.0)
    im = IntegralModel(dc3, 70.0, 0.0, opts, mach=0.27)
    return trim_integral(im)


def test_trim_lift_equals_weight(dc3_trim):
    d = dc3_trim.trim.to_dict()
    a = np.deg2rad(d["alpha_deg"])
    # level flight: lift plus the thrust's lift-direction component balance the weight (IPOPT tolerance)
    assert d["lift"] + d["thrust_total"] * np.sin(a) == pytest.approx(d["weight"], rel=1e-6)
    # body-axis load factor of level flight: cos(theta)
    assert dc3_trim.outputs()["n_z"] == pytest.approx(np.cos(np.deg2rad(d["theta_deg"])), abs=1e-6)


def test_free_free_structure_carries_no_net_load_in_trim(dc3_trim):
    import casadi as ca
    from symaero.integral.equations import equations
    from symaero.structure.modes import rigid_modes
    im = dc3_trim.model
    x, u, w = (ca.MX.sym(n, k) for n, k in (("x", im.state.size), ("u", im.inputs.size), ("w", im.disturbance.size)))
    f = ca.Function("L", [x, u, w], [equations(im.data, x, u, w, ca.DM(im.parameter_defaults))["L_g"]])
    L = np.asarray(f(dc3_trim.trim.x, dc3_trim.trim.u, im.zero_disturbance())).ravel()
    R = rigid_modes(im.structure.g_positions, im.cg, body_axes=False)
    res = R.T @ L
    W = im.modal.total_mass * 9.80665
    assert np.abs(res[:3]).max() < 1e-8 * W and np.abs(res[3:]).max() < 1e-8 * W * 10.0
    # ... while the wing root carries the wing's share of the weight
    assert dc3_trim.outputs()["WR01_Fz"] > 0.1 * W


def _mirror_pairs(im):
    st = {s.name: s for s in im.stations}
    S = np.diag([1.0, -1.0, 1.0])
    return [(st[n], st["WL" + n[2:]]) for n in st if n.startswith("WR") and "WL" + n[2:] in st], S


def test_symmetric_gust_gives_mirror_loads_on_both_wings(dc3_trim):
    from symaero.integral.simulate import simulate
    sim = simulate(dc3_trim, "gust-1cos", 0.6, 0.02, 5.0, 2.0, 23.0)
    im = dc3_trim.model
    y = sim.y - sim.y[0]
    idx = {n: i for i, n in enumerate(sim.output_names)}
    pairs, S = _mirror_pairs(im)
    assert len(im.stations) == 32 and len(pairs) == 16  # WL01, WL03, ... WL31 and WR01 ... WR31
    F0 = np.abs(y[:, [idx[f"WR01_{c}"] for c in ("Fx", "Fy", "Fz")]]).max()
    M0 = np.abs(y[:, [idx[f"WR01_{c}"] for c in ("Mx", "My", "Mz")]]).max()
    worst = 0.0
    for r, l in pairs:
        FR = y[:, [idx[f"{r.name}_{c}"] for c in ("Fx", "Fy", "Fz")]]
        MR = y[:, [idx[f"{r.name}_{c}"] for c in ("Mx", "My", "Mz")]]
        FL = y[:, [idx[f"{l.name}_{c}"] for c in ("Fx", "Fy", "Fz")]]
        ML = y[:, [idx[f"{l.name}_{c}"] for c in ("Mx", "My", "Mz")]]
        # mirror image in y = 0: forces map with S, moments (pseudo-vectors) with -S; then each in its CD axes
        TF = l.axes @ S @ r.axes.T
        worst = max(worst, np.abs(FL - FR @ TF.T).max() / F0, np.abs(ML - MR @ (-TF).T).max() / M0)
    # the DC3's grids are mirror images to the printed digits (1.6 mm over a 13.7 m half span,
    # 1e-4) and its trim is symmetric to IPOPT's tolerance: loads mirror to 1e-4 of the root loads
    assert worst < 1e-4
    # in the basic-axes stations 01-07: Fz and My equal, Mx opposite
    assert y[:, idx["WL01_Fz"]] == pytest.approx(y[:, idx["WR01_Fz"]], rel=1e-3, abs=1.0)
    assert y[:, idx["WL01_Mx"]] == pytest.approx(-y[:, idx["WR01_Mx"]], rel=1e-3, abs=10.0)


def test_cli_cs25_checks_run_before_the_build():
    code, _, err = run_cli("simulate", str(TOML), "--input", "gust-1cos", "--duration", "1", "--cs25", "--fg", "1.5")
    assert code == 2 and "--fg 1.5" in err
    code, _, err = run_cli("simulate", str(MODELS / "wing_tail.toml"), "--input", "gust-1cos", "--duration", "1", "--cs25")
    assert code == 2 and "[loads]" in err
    code, _, err = run_cli("simulate", str(TOML), "--input", "gust-1cos", "--duration", "1", "--mach", "0.97")
    assert code == 2 and "--mach" in err


def test_import_nastran_writes_a_model_file_that_loads(tmp_path):
    from symaero.model import load_model
    out = tmp_path / "dc3_imported.toml"
    code, _, err = run_cli("import-nastran", str(DC3), "--out", str(out))
    assert code == 2 and "--matrices" in err  # two mass cases in the folder
    code, _, err = run_cli("import-nastran", str(DC3), "--out", str(out), "--matrices", str(DC3 / "fem" / "SOL103_M3.mtx.h5"))
    assert code == 0, err
    m = load_model(out)
    hand = {t["name"]: (t["caero"], t["set"]) for t in _dc3_dict()["nastran"]["surface"]}
    assert {t["name"]: (t["caero"], t["set"]) for t in m.extra["nastran"]["surface"]} == hand
    assert m.extra["nastran"]["w2gj"].endswith("w2gj_list.DMI_merge")
    assert sum(len(p.nodes[:-1, :-1].reshape(-1, 3)) for s in m.surfaces for p in s.patches) == 1056
