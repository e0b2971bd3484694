"""Quasi-steady rigid-aircraft aerodynamics from the steady VLM, as CasADi expressions.

The steady VLM (seed 2.2.2, 2.2.4) is linear in the normalwash, so the ring circulation of
any rigid flight state is a combination of a few unit solutions: the three components of
the onset velocity, the three body rates and the control deflections,
``Gamma = sum_c V_c Gamma_c + sum_c omega_c Gamma_omega,c + |V| sum_j delta_j Gamma_delta,j``
(a control rotates the normals: exact to first order in the deflection). The integral model
evaluates these sums symbolically and forms the Kutta-Joukowski panel forces
``f = rho Gamma_eff (V_onset(mid) x r0)`` and moments ``f x dc25`` (2.2.26, 2.2.35) exactly, so
the rotation of the force with the incidence is not linearised away. Body panels (whose
pressure is quadratic in the velocity) enter through their central-difference derivatives
in the flight variables about the reference state. Induced and viscous drag are one total
drag force along the relative wind at the CG (``C_D = cd0 + C_L^2/(pi A e)`` with ``e`` from
the Trefftz-plane drag of the same VLM): the linear state-space UVLM, like the seed's,
carries no induced drag.

This is the model integration option "rigid database" of seed 4.2.1 in a form whose data
come straight from the VLM (no tables to interpolate); a tabulated database with stall
breaks can replace it through the same interface (panel loads of a rigid flight state).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..aero.flow import OperatingPoint
from ..casadi_tools import constant_matrix
from ..aero.steady import SteadyVLM
from ..geometry.lattice import Lattice

#: flight variables of the body-panel derivatives
BODY_VARIABLES = ("alpha", "beta", "p_hat", "q_hat", "r_hat")


def flight_variables(V_geom: ca.MX, omega_geom: ca.MX, b: float, c: float):
    """``alpha, beta`` (rad) and ``(p^, q^, r^)`` of the onset velocity (geometry axes) and the
    geometry-axis rates: ``p = -w_x``, ``q = w_y``, ``r = -w_z``; ``p^ = p b/(2V)`` etc."""
    V = ca.norm_2(V_geom)
    alpha = ca.atan2(V_geom[2], V_geom[0])
    beta = ca.asin(-V_geom[1] / V)
    hat = ca.vertcat(-omega_geom[0] * b / (2 * V), omega_geom[1] * c / (2 * V), -omega_geom[2] * b / (2 * V))
    return alpha, beta, hat


#: the numeric fields of :class:`QuasiSteadyAero` a build-cache entry keeps (prefixed ``qs_``)
ENTRY_FIELDS = ("ref_point", "S", "b", "c", "gamma_V", "gamma_omega", "gamma_ctrl", "body_F0", "body_dF", "oswald", "cd0")
ENTRY_PREFIX = "qs_"


@dataclass
class QuasiSteadyAero:
    """Unit solutions and geometry of the quasi-steady loads (module docstring).

    Attributes
    ----------
    gamma_V, gamma_omega
        (NP, 3) circulation per unit onset-velocity component (geometry axes, m/s) and per
        unit body-frame rate component (geometry axes, rad/s).
    gamma_ctrl
        (NP, n_controls) circulation per unit speed and radian of deflection.
    body_F0, body_dF
        (6NP,) body-panel loads per unit q at the reference state and (6NP, 5) their
        derivatives in ``BODY_VARIABLES`` (zero rows on lifting surfaces).
    oswald
        Span efficiency of the drag polar (Trefftz plane).
    """

    lattice: Lattice
    ref_point: np.ndarray
    S: float
    b: float
    c: float
    gamma_V: np.ndarray
    gamma_omega: np.ndarray
    gamma_ctrl: np.ndarray
    control_names: list[str]
    body_F0: np.ndarray
    body_dF: np.ndarray
    oswald: float
    cd0: float

    @classmethod
    def from_vlm(cls, vlm: SteadyVLM, cd0: float = 0.02, step: float = 1e-3) -> "QuasiSteadyAero":
        lat = vlm.lattice
        model = vlm.model
        ref = np.asarray(model.reference.point, float)
        colloc, n = lat.collocation, lat.normal
        gV = np.column_stack([vlm.circulation(-n[:, c]) for c in range(3)])
        r = colloc - ref
        # onset -omega x r: normalwash of unit omega_c is -(e_c x r) . n
        gW = np.column_stack([vlm.circulation(np.einsum("ij,ij->i", np.cross(np.eye(3)[c][None, :], r), n))
                              for c in range(3)])
        gC = []
        for ci, name in enumerate(lat.control_names):
            eff = lat.control_effect[ci]
            dn = np.cross(lat.control_hinge[ci], n) * eff[:, None]  # d n / d delta
            v_dir = np.array([1.0, 0.0, 0.0])  # onset direction at zero incidence
            gC.append(vlm.circulation(-(dn @ v_dir)))
        gC = np.column_stack(gC) if gC else np.zeros((lat.n_panels, 0))
        body_F0 = np.zeros(6 * lat.n_panels)
        body_dF = np.zeros((6 * lat.n_panels, len(BODY_VARIABLES)))
        if lat.n_bodies:
            b = np.repeat(lat.is_body, 6)

            body_F0[b] = _panel6(vlm.solve(OperatingPoint(0.0, 0.0, 1.0, 2.0, vlm.mach)))[b]
            for j, var in enumerate(BODY_VARIABLES):
                fp = _panel6(vlm.solve(_point(vlm, **{var: step})))
                fm = _panel6(vlm.solve(_point(vlm, **{var: -step})))
                body_dF[b, j] = ((fp - fm) / (2 * step))[b]
        pt = OperatingPoint(np.deg2rad(4.0), 0.0, 1.0, 2.0, vlm.mach)
        res = vlm.solve(pt)
        A = model.reference.b**2 / model.reference.S
        e = res.CL**2 / (np.pi * A * res.CDi_trefftz) if res.CDi_trefftz > 0 else 1.0
        return cls(lat, ref, model.reference.S, model.reference.b, model.reference.c, gV, gW, gC,
                   list(lat.control_names), body_F0, body_dF, float(e), float(cd0))

    def entry_arrays(self) -> dict[str, np.ndarray]:
        """The numeric fields as arrays of a build-cache entry (:mod:`.cache`; ``qs_<field>``)."""
        return {f"{ENTRY_PREFIX}{name}": np.asarray(getattr(self, name)) for name in ENTRY_FIELDS}

    @classmethod
    def from_entry(cls, lattice: Lattice, arrays: dict[str, np.ndarray]) -> "QuasiSteadyAero | None":
        """The data of :meth:`entry_arrays` on the (rebuilt) ``lattice`` of the entry's model; None if the
        entry holds none (a tabulated database)."""
        if f"{ENTRY_PREFIX}gamma_V" not in arrays:
            return None
        kw = {name: arrays[f"{ENTRY_PREFIX}{name}"] for name in ENTRY_FIELDS}
        kw.update({name: float(kw[name]) for name in ("S", "b", "c", "oswald", "cd0")})
        return cls(lattice=lattice, control_names=list(lattice.control_names), **kw)

    def panel_loads(self, V_geom: ca.MX, omega_geom: ca.MX, controls: ca.MX, rho: ca.MX) -> ca.MX:
        """Panel loads (6NP, geometry axes, forces at panel centres + moments about them), N.

        Parameters
        ----------
        V_geom
            Air velocity relative to the aircraft (onset), geometry axes (3).
        omega_geom
            Body rates in geometry axes (3).
        controls
            Control deflections, rad, in ``control_names`` order.
        rho
            Air density.
        """
        return self.nodal_loads(V_geom, omega_geom, controls, rho, None)

    def nodal_loads(self, V_geom: ca.MX, omega_geom: ca.MX, controls: ca.MX, rho: ca.MX,
                    GT: sp.spmatrix | None) -> ca.MX:
        """``GT P_A`` for a constant (sparse) matrix ``GT`` on the 6NP panel loads (``None``: ``P_A``).

        The transfer is folded into the constants, so the panel vector is never formed: the
        surface rows of ``GT`` multiply the Kutta-Joukowski loads directly, and the body terms
        become ``(GT_b F0) + (GT_b dF) xi`` (a few columns instead of 6 NP_b rows per variable).
        """
        lat = self.lattice
        ks = np.flatnonzero(~lat.is_body)
        npn = lat.n_panels
        if GT is None:
            GT = sp.identity(6 * npn, format="csr")
        GT = sp.csr_matrix(GT)
        idx = (6 * ks[:, None] + np.arange(6)[None, :]).ravel()
        V = ca.norm_2(V_geom)
        gam = (ca.mtimes(ca.DM(self.gamma_V), V_geom) + ca.mtimes(ca.DM(self.gamma_omega), omega_geom))
        if self.gamma_ctrl.shape[1]:
            gam = gam + V * ca.mtimes(ca.DM(self.gamma_ctrl), controls)
        P = lat.difference_matrix()
        geff = ca.mtimes(constant_matrix(P[ks]), gam)  # (NPs); P is a sparse difference matrix
        mid = 0.5 * (lat.vortex_a + lat.vortex_b)[ks]
        r0 = (lat.vortex_b - lat.vortex_a)[ks]
        rm = mid - self.ref_point
        E = np.eye(3)
        # V_onset(mid) x r0 = sum_c V_c (e_c x r0) - sum_c w_c ((e_c x rm) x r0)
        cols = []
        for comp in range(3):
            K = np.column_stack([np.cross(E[c][None, :], r0)[:, comp] for c in range(3)])
            L = np.column_stack([np.cross(np.cross(E[c][None, :], rm), r0)[:, comp] for c in range(3)])
            cols.append(ca.mtimes(ca.DM(K), V_geom) - ca.mtimes(ca.DM(L), omega_geom))
        f = [rho * geff * cols[c] for c in range(3)]
        d = lat.dc25[ks]
        m = [f[1] * ca.DM(d[:, 2]) - f[2] * ca.DM(d[:, 1]), f[2] * ca.DM(d[:, 0]) - f[0] * ca.DM(d[:, 2]),
             f[0] * ca.DM(d[:, 1]) - f[1] * ca.DM(d[:, 0])]
        Ps = ca.vec(ca.horzcat(*f, *m).T)  # surface panels, 6 rows each
        out = ca.mtimes(constant_matrix(GT[:, idx]), Ps)
        if lat.n_bodies:
            q = 0.5 * rho * V**2
            alpha, beta, rates = flight_variables(V_geom, omega_geom, self.b, self.c)
            xi = ca.vertcat(alpha, beta, rates)
            b6 = np.flatnonzero(np.repeat(lat.is_body, 6))
            GTb = GT[:, b6]
            F0 = np.asarray(GTb @ self.body_F0[b6]).ravel()
            dF = np.asarray(GTb @ self.body_dF[b6])
            out = out + q * (ca.DM(F0) + ca.mtimes(ca.DM(dF), xi))
        return out

    def drag_force(self, V_geom: ca.MX, F_geom: ca.MX, rho: ca.MX, cd0=None) -> ca.MX:
        """Total induced + viscous drag force (geometry axes), along the relative wind (``cd0``:
        a graph parameter, default the data's)."""
        V = ca.norm_2(V_geom)
        q = 0.5 * rho * V**2
        e_d = V_geom / V
        e_l = ca.vertcat(-e_d[2], 0, e_d[0]) / ca.sqrt(e_d[0]**2 + e_d[2]**2)
        CL = ca.dot(F_geom, e_l) / (q * self.S)
        A = self.b**2 / self.S
        CD = (self.cd0 if cd0 is None else cd0) + CL**2 / (np.pi * A * self.oswald)
        return q * self.S * CD * e_d


def _point(vlm: SteadyVLM, **kw) -> OperatingPoint:
    m = vlm.model
    return OperatingPoint(kw.get("alpha", 0.0), kw.get("beta", 0.0), 1.0, 2.0, vlm.mach,
                          (kw.get("p_hat", 0.0) * 2 / m.reference.b, kw.get("q_hat", 0.0) * 2 / m.reference.c,
                           kw.get("r_hat", 0.0) * 2 / m.reference.b))


def _panel6(res) -> np.ndarray:
    return np.hstack([res.force, res.moment]).reshape(-1)


__all__ = ["QuasiSteadyAero", "flight_variables"]
