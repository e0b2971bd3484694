"""The equations of the integral model as one function of ``(x, u, w, p)`` (seed 3.3-3.4, 4.2).

:func:`equations` forms the CasADi expressions of the model from the constants of a build
(:class:`~.build_data.BuildData`) and the state, input, disturbance and parameter vectors,
addressed through their named layouts (:mod:`.layouts`). The model integration options of 4.2
arrive as the precomputed flags of :class:`~.build_data.Strategy`:

* nodal loads ``P_g = G_Ag^T P_A^NL + q (A0 (eta - eta0) + A1 etadot + A2 etaddot + A0G w + A1G wdot + D x_A)``
  (EQUATIONS.md 4.2) with the quasi-steady loads ``P_A^NL`` of the rigid state and controls,
  rigid (4.2.1) or quasi-flexible (4.2.2, 4.2.3, :func:`quasi_steady_nodal_loads`);
* ``eta0 = K_EE^-1 (Q_ER + Q_EC)`` with the residual model (4.2.2), else 0; ``Q_ER + Q_EC`` acts on
  the elastic DoF except in 4.2.3;
* the modal equation solved for ``etaddot`` with the aerodynamic mass ``M_EE - q Phi^T A2``, or the
  instantaneous static equilibrium of a quasi-flexible structure (:func:`quasi_static`, the one
  quasi-static solve of the package);
* the reduced-time lag system ``x_A' = s (R x_A + E1 etadot) + E2 etaddot + E1G wdot`` with
  ``s = V/V0`` of the state (:mod:`.flight_point`);
* rigid-body equations (3.3.3-3.3.6) with ``{F_B; M_B} = Phi_gR^T P_g`` plus thrust and the drag
  polar; outputs: totals, load factor, modal coordinates, monitor-station loads by force
  summation (3.4.3) and accelerometer load factors.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..aero.flow import BODY_TO_GEOMETRY
from ..casadi_tools import constant_matrix
from ..flight.atmosphere import G0
from ..flight.loads import station_load_names
from . import flight_point as fp
from .build_data import BuildData
from .database_loads import DatabaseQuasiSteady
from .layouts import SIX_DOF, node_rows

#: outputs of the core graph (``L_g``: nodal loads of the force summation)
CORE_OUTPUTS = ("xdot", "y", "F_aero", "M_aero", "F_total", "M_total", "rho", "etadd", "L_g")

_T, _R = SIX_DOF["translation"], SIX_DOF["rotation"]


def quasi_static(data: BuildData, q: Any, Q: Any, n: int) -> Any:
    """Static elastic equilibrium in the first ``n`` modes: ``eta = (K_EE - q Phi^T A0)^-1 Q``
    (the free-free modes of mean axes take no load from the rigid-body accelerations; the
    UVLM's steady aerodynamic stiffness ``A0`` does not depend on the speed)."""
    K = np.diag(data.omega[:n] ** 2)
    A0E = data.Phi_E.T[:n] @ data.rfa.A0[:, :n]
    return ca.solve(ca.DM(K) - q * ca.DM(A0E), Q)


def quasi_steady_nodal_loads(data: BuildData, V_geom: Any, om_geom: Any, controls: Any, rho: Any, q: Any) -> Any:
    """Nodal loads ``G_Ag^T P_A^NL`` of the quasi-steady data, rigid or quasi-flexible (4.2).

    A tabulated database supplies its own quasi-flexible tables. With the VLM's unit
    solutions the quasi-flexible loads are formed here, exactly as a database generator
    would: the static elastic equilibrium of the free aircraft in the modes of the model,
    ``(K_EE - q Phi^T A0) eta_qs = Phi^T P^NL(rigid)``, and ``P^NL(qflex) = P^NL(rigid) + q A0 eta_qs``
    with the UVLM's steady aerodynamic stiffness ``A0`` (mean axes: the free-free modes take
    no load from the rigid-body accelerations). Hence, with these data, 4.2.1, 4.2.2 and
    4.2.3 have the same static equilibria (the static aeroelastic effect counted once).
    """
    quasi_flexible = data.strategy.quasi_flexible_loads
    if isinstance(data.qs, DatabaseQuasiSteady):
        Gt = constant_matrix(data.G.T)
        if quasi_flexible:
            return ca.mtimes(Gt, data.qs.panel_loads(V_geom, om_geom, controls, rho, flexible=True))
        P_r = ca.mtimes(Gt, data.qs.panel_loads(V_geom, om_geom, controls, rho))
    else:  # G_Ag^T folded into the unit-solution constants (no 6NP panel vector in the graph)
        P_r = data.qs.nodal_loads(V_geom, om_geom, controls, rho, data.G.T)
    if not quasi_flexible or not data.n_modes:
        return P_r
    eta_qs = quasi_static(data, q, ca.mtimes(constant_matrix(data.Phi_E.T), P_r), data.n_modes)
    return P_r + q * ca.mtimes(constant_matrix(data.rfa.A0[:, :data.n_modes]), eta_qs)


def point_load_factor(data: BuildData, a_R: Any, om_B: Any, r_b: np.ndarray, node: int, etadd: Any) -> Any:
    """Load factors ``(n_x, n_y, n_z)`` at a point (body axes; ``n_z`` positive up, 1 in level flight).

    Specific force of the rigid motion ``a + omegadot x r + omega x (omega x r)`` (``a_R`` of
    3.4.3, the gravity already subtracted) plus the elastic acceleration of the nearest node
    ``Phi_E eta_ddot``; ``n = (f_x, f_y, -f_z) / g0``.
    """
    r = ca.DM(r_b)
    f = a_R[_T] + ca.cross(a_R[_R], r) + ca.cross(om_B, ca.cross(om_B, r))
    if etadd is not None:
        trans = BODY_TO_GEOMETRY @ data.Phi_E[node_rows(node), :data.n_elastic]
        f = f + ca.mtimes(ca.DM(trans), etadd)
    return ca.vertcat(f[0], f[1], -f[2]) / G0


def equations(data: BuildData, x: Any, u: Any, w: Any, p: Any, lag_loads: Any = None) -> dict:
    """Expressions of the model: :data:`CORE_OUTPUTS`, ``y_names``, ``y_other`` and ``q``.

    Parameters
    ----------
    data
        Constants of the build.
    x, u, w, p
        State, input, disturbance and parameter vectors (CasADi columns of the layouts of
        ``data.layouts``).
    lag_loads
        Optional ``(6NG,)`` nodal loads per q at the state's speed replacing the lag and gust
        loads ``(D x_A + A0G w) / s + A1G wdot / s^2`` (partitioned integrators that advance the
        linear lag system themselves and pass ``w = 0``); ``xdot`` then holds the rows of the
        structural state ``x_s`` only (the lag states of ``x`` are not read).

    Returns
    -------
    dict
        ``xdot``, ``y`` (names ``y_names``), ``y_other`` (the outputs without the station block,
        whose rows are ``S_mon L_g``), ``F_aero``, ``M_aero`` (body axes, about the CG),
        ``F_total``, ``M_total`` (with thrust), ``rho``, ``etadd``, ``L_g``, ``q``.
    """
    st = data.strategy
    lay = data.layouts
    nE = data.n_elastic
    lag = lag_loads is None and data.n_lag > 0
    s = lay.state.split(x)
    ui = lay.inputs.split(u)
    wi = lay.disturbance.split(w)
    pv = lay.parameters.split(p)
    x_s = x[lay.structural_slice]
    V_B, om_B = s["V_B"], s["omega_B"]
    h = -x[lay.state.index("r_D")]
    rho = fp.density(h, pv["dT_isa"])
    D = ca.DM(BODY_TO_GEOMETRY)
    V_geom = -ca.mtimes(D, V_B)          # air relative to the aircraft (still air)
    om_geom = ca.mtimes(D, om_B)
    V = ca.norm_2(V_B)
    q = 0.5 * rho * V**2
    # reduced-time lag system: the RFA matrices of the build speed V0 scaled exactly by
    # s = V/V0 of the state (module flight_point; SPEED_POWER)
    s_V = fp.speed_ratio(V, data.speed)

    def sc(name):
        return fp.scale(name, s_V)

    PhiE = data.Phi_E
    # quasi-steady nodal loads of the database: rigid (4.2.1) or quasi-flexible (4.2.2, 4.2.3)
    P_qs = quasi_steady_nodal_loads(data, V_geom, om_geom, ui["controls"], rho, q)
    rf = data.rfa
    gust, gustd = wi["w_gust"], wi["w_gust_dot"]
    if lag_loads is not None:  # lag and gust loads per q at the state's speed (partitioned.py)
        y_uv = lag_loads
    else:
        y_uv = sc("A0G") * ca.mtimes(ca.DM(rf.A0G), gust) + sc("A1G") * ca.mtimes(ca.DM(rf.A1G), gustd)
        if lag:
            y_uv = y_uv + sc("D") * ca.mtimes(ca.DM(rf.D), s["x_A"])
    PhiEt = constant_matrix(PhiE.T[:nE]) if nE else None
    # generalised elastic forces of the database (Q_ER + Q_EC; zero in 4.2.3) and of the
    # engines (Q_Eadd: thrust on the pylons bends the wing)
    Q_db = ca.mtimes(PhiEt, P_qs) if nE and st.database_on_elastic else ca.DM.zeros(nE)
    Q_add = (ca.mtimes(constant_matrix(PhiE.T[:nE] @ data.thrust_nodal), ui["thrust"])
             if nE and data.engines else ca.DM.zeros(nE))
    K = np.diag(data.omega[:nE] ** 2)
    A0E = PhiE.T[:nE] @ rf.A0[:, :nE]
    if st.residual_deflection:
        # 4.2.2: the UVLM's steady stiffness acts on the deflection beyond the quasi-static
        # one of the database loads, eta_E0 = K_EE^-1 (Q_ER + Q_EC) (thrust is not in the
        # database's corrections, so Q_Eadd is left out of eta_E0)
        eta0 = ca.mtimes(ca.DM(np.diag(1.0 / data.omega[:nE] ** 2)), Q_db)
    else:
        eta0 = ca.DM.zeros(nE)
    if st.dynamic:
        eta, etad = s["eta"], s["eta_dot"]
        y_uv = (y_uv + ca.mtimes(constant_matrix(rf.A0[:, :nE]), eta - eta0)
                + sc("A1") * ca.mtimes(constant_matrix(rf.A1[:, :nE]), etad))
        B = np.diag(2 * data.damping[:nE] * data.omega[:nE])
        Qn = Q_db + Q_add + q * ca.mtimes(PhiEt, y_uv)
        A2E = PhiE.T[:nE] @ rf.A2[:, :nE]  # (nE, nE)
        Meff = ca.DM.eye(nE) - q * sc("A2") * ca.DM(A2E)
        etadd = ca.solve(Meff, Qn - ca.mtimes(constant_matrix(B), etad) - ca.mtimes(constant_matrix(K), eta))
        y_uv = y_uv + sc("A2") * ca.mtimes(constant_matrix(rf.A2[:, :nE]), etadd)
    elif st.quasi_static:
        # static elastic equilibrium at every instant:
        # K eta = Q_db + Q_add + q Phi^T (A0 (eta - eta0) + y_rest)
        eta = quasi_static(data, q, Q_db + Q_add + q * ca.mtimes(PhiEt, y_uv) - q * ca.mtimes(ca.DM(A0E), eta0), nE)
        y_uv = y_uv + ca.mtimes(constant_matrix(rf.A0[:, :nE]), eta - eta0)
        etadd = ca.DM.zeros(nE)
    else:
        etadd = ca.DM.zeros(0)
    P_g = P_qs + q * y_uv
    # drag polar (induced + viscous, along the relative wind), distributed over all panels in
    # proportion to their area (forces at the panel centres) so that it enters the nodal loads
    F_lift = ca.mtimes(D, ca.mtimes(constant_matrix(data.Phi_R.T[_T]), P_g))  # geometry-axis resultant
    Fd = data.qs.drag_force(V_geom, F_lift, rho, cd0=pv["cd0"])
    P_g = P_g + ca.mtimes(constant_matrix(data.drag_nodal), Fd)
    QR = ca.mtimes(constant_matrix(data.Phi_R.T), P_g)  # body-axis force and moment about the CG
    F_B = QR[_T]
    M_B = QR[_R]
    thrust = ui["thrust"]
    mp = ca.DM(data.mass.vector())
    Q_E = (Q_db + Q_add + q * ca.mtimes(PhiEt, y_uv)) if st.dynamic else ca.MX(0, 1)
    xdot_rb = data.eom.rhs(x_s, thrust, F_B, M_B, Q_E, mp)
    parts = [xdot_rb]
    if lag:
        rdot = sc("R") * ca.mtimes(constant_matrix(rf.R), s["x_A"]) + ca.mtimes(ca.DM(rf.E1G), gustd)
        if st.dynamic:
            rdot = rdot + sc("E1") * ca.mtimes(ca.DM(rf.E1), etad) + ca.mtimes(ca.DM(rf.E2), etadd)
        parts.append(rdot)
    xdot = ca.vertcat(*parts)
    # outputs
    a_R = data.eom.load_acceleration(x_s, xdot_rb, mp)
    P_ext = P_g + (ca.mtimes(constant_matrix(data.thrust_nodal), thrust) if data.engines else 0)
    L_g = P_ext - ca.mtimes(constant_matrix(data.M_gg @ data.Phi_R), a_R)
    if st.dynamic:
        L_g = L_g - ca.mtimes(constant_matrix(data.M_gg @ PhiE[:, :nE]), etadd)
    mon = ca.mtimes(constant_matrix(data.S_mon), L_g) if data.stations else ca.DM.zeros(0)
    S = data.reference.S
    alpha = ca.atan2(V_B[2], V_B[0])
    beta = ca.asin(V_B[1] / V)
    Fa_geom = ca.mtimes(D, F_B)
    e_l = ca.vertcat(-ca.sin(alpha), 0, ca.cos(alpha))
    CL = ca.dot(Fa_geom, e_l) / (q * S)
    F_T, M_T = data.eom.thrust_loads(thrust)
    n_z = -(F_B[2] + F_T[2]) / (data.total_mass * G0)  # body-axis load factor
    names = ["V", "alpha", "beta", "CL", "n_z", "Fx", "Fy", "Fz", "Mx", "My", "Mz"]
    outs = [V, alpha, beta, CL, n_z, F_B, M_B]
    if st.dynamic or st.quasi_static:
        names += [f"eta_{i + 1}" for i in range(nE)]
        outs.append(eta)
    names += station_load_names(data.stations)
    outs.append(mon)
    for name, r_b, node in data.accelerometers:
        names += [f"n_x_{name}", f"n_y_{name}", f"n_z_{name}"]
        outs.append(point_load_factor(data, a_R, om_B, r_b, node, etadd if st.dynamic else None))
    # ``y_other``: the outputs without the station block (whose rows are S_mon L_g), for callers
    # that form the station loads of many samples as one matrix product
    k_mon = next(i for i, o in enumerate(outs) if o is mon)
    return {"xdot": xdot, "y": ca.vertcat(*outs), "y_names": names, "F_aero": F_B, "M_aero": M_B, "L_g": L_g,
            "y_other": ca.vertcat(*(o for i, o in enumerate(outs) if i != k_mon)),
            "F_total": F_B + F_T, "M_total": M_B + M_T, "rho": rho, "etadd": etadd, "q": q}


__all__ = ["CORE_OUTPUTS", "equations", "quasi_static", "quasi_steady_nodal_loads", "point_load_factor"]
