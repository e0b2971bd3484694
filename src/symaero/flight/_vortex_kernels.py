"""Numba kernel of the panel normalwash of line vortices and its tangents (:mod:`.vortex_normalwash`
imports this module on first use; the formulas are in that module's docstring).

Two passes: the values panel by panel (with the profile's branch and its exponentials), keeping the
partials of every panel in arrays over the panels; then, per direction and vortex, the tangents as
branch-free loops over the panels on those arrays (structure of arrays: the compiler vectorises them).
``error_model="numpy"``: no division checks in the loops (a division by zero gives inf/nan as in numpy).
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: profile codes of :func:`panel_normalwash_tangent`
LAMB_OSEEN, BURNHAM_HALLOCK = 0, 1
#: beyond this ``y = x0 r^2/r_p^2`` the core's ``exp(-y)`` is below 1e-304 (1 - exp(-y) = 1 exactly)
_FAR = 700.0
#: partials kept per vortex and panel (rows of the work array)
_NS = 17


@nb.njit(inline="always", cache=True, error_model="numpy")
def _profile(kind, x0, lim, x):  # pragma: no cover - compiled
    """``F(x), F'(x), F''(x)`` of the profile factor at ``x = r^2/r_p^2``."""
    if kind == BURNHAM_HALLOCK:
        f = 1.0 / (1.0 + x)
        return f, -f * f, 2.0 * f * f * f
    y = x0 * x
    if y < lim:  # the series of (1 - exp(-y))/y (as :func:`.disturbance_fields._series_one_minus_exp_over_x`)
        g = 1.0 - y / 2.0 + y * y / 6.0 - y * y * y / 24.0
        g1 = -0.5 + y / 3.0 - y * y / 8.0
        g2 = 1.0 / 3.0 - y / 4.0
    else:
        if y > _FAR:  # exp(-y) < 1e-304: zero (its subnormal values would cost ~100 cycles an operation)
            ey = 0.0
            g = 1.0 / y
        else:
            ey = np.exp(-y)
            g = -np.expm1(-y) / y
        g1 = (ey - g) / y  # from y g = 1 - exp(-y)
        g2 = (-ey - 2.0 * g1) / y
    return x0 * g, x0 * x0 * g1, x0 * x0 * x0 * g2


@nb.njit(cache=True, error_model="numpy")
def panel_normalwash_tangent(pB, nB, rG, VB, om, R, dR, drG, dVB, dom, prm, dprm, kind, x0, lim,
                             wn, wnd, K, U, S, dK):  # pragma: no cover - compiled
    """``w_n, w_n_dot`` at the panels (``pB``, ``nB`` (3, nw) body axes, rows x, y, z) of the vortices ``prm``
    (9, nv): ``(Gamma, r_p, dr_p/dt, point (3), axis (3))``, and their tangents in ``nd`` directions
    (``dR`` (3, 3, nd), ``drG, dVB, dom`` (3, nd), ``dprm`` (9, nv, nd)): ``wn, wnd`` (1 + nd, nw), the
    values in row 0, the tangents in the others. ``K`` (12, nw), ``U`` (6, nw), ``S`` (nv, 17, nw), ``dK``
    (12, nw): work arrays (kept by the caller: the same memory at every stage)."""
    nw = pB.shape[1]
    nv = prm.shape[1]
    nd = dR.shape[2]
    # K: E (r_E), D (r_E_dot), N (T^T n), M (T^T (omega x n)); U: v_E, v_E_dot; S: the vortices' partials
    inv2pi = 1.0 / (2.0 * np.pi)
    for i in range(nw):
        px, py, pz = pB[0, i], pB[1, i], pB[2, i]
        nx, ny, nz = nB[0, i], nB[1, i], nB[2, i]
        vx = VB[0] + om[1] * pz - om[2] * py
        vy = VB[1] + om[2] * px - om[0] * pz
        vz = VB[2] + om[0] * py - om[1] * px
        ox = om[1] * nz - om[2] * ny
        oy = om[2] * nx - om[0] * nz
        oz = om[0] * ny - om[1] * nx
        for a in range(3):
            K[a, i] = rG[a] + R[0, a] * px + R[1, a] * py + R[2, a] * pz
            K[3 + a, i] = R[0, a] * vx + R[1, a] * vy + R[2, a] * vz
            K[6 + a, i] = R[0, a] * nx + R[1, a] * ny + R[2, a] * nz
            K[9 + a, i] = R[0, a] * ox + R[1, a] * oy + R[2, a] * oz
        Ex, Ey, Ez, Dx, Dy, Dz = K[0, i], K[1, i], K[2, i], K[3, i], K[4, i], K[5, i]
        ux = uy = uz = 0.0  # v_E
        wx = wy = wz = 0.0  # v_E_dot
        for v in range(nv):
            G, rp, rpd = prm[0, v], prm[1, v], prm[2, v]
            ex, ey, ez = prm[6, v], prm[7, v], prm[8, v]
            dx, dy, dz = Ex - prm[3, v], Ey - prm[4, v], Ez - prm[5, v]
            cx, cy, cz = ey * dz - ez * dy, ez * dx - ex * dz, ex * dy - ey * dx  # e x d
            kx, ky, kz = ey * Dz - ez * Dy, ez * Dx - ex * Dz, ex * Dy - ey * Dx  # e x r_E_dot
            rp2 = rp * rp
            x2 = (cx * cx + cy * cy + cz * cz) / rp2
            F, F1, F2 = _profile(kind[v], x0, lim, x2)
            Gp = G * inv2pi / rp2
            k = Gp * F
            cck = cx * kx + cy * ky + cz * kz
            x2d = 2.0 * cck / rp2 - 2.0 * x2 * rpd / rp
            Gpd = -2.0 * Gp * rpd / rp
            kd = Gpd * F + Gp * F1 * x2d
            ux += k * cx
            uy += k * cy
            uz += k * cz
            wx += kd * cx + k * kx
            wy += kd * cy + k * ky
            wz += kd * cz + k * kz
            s = S[v]
            s[0, i], s[1, i], s[2, i], s[3, i], s[4, i], s[5, i] = dx, dy, dz, cx, cy, cz
            s[6, i], s[7, i], s[8, i], s[9, i], s[10, i], s[11, i] = kx, ky, kz, x2, F, F1
            s[12, i], s[13, i], s[14, i], s[15, i], s[16, i] = F2, k, cck, x2d, kd
        U[0, i], U[1, i], U[2, i], U[3, i], U[4, i], U[5, i] = ux, uy, uz, wx, wy, wz
        Nx, Ny, Nz, Mx, My, Mz = K[6, i], K[7, i], K[8, i], K[9, i], K[10, i], K[11, i]
        wn[0, i] = Nx * ux + Ny * uy + Nz * uz
        wnd[0, i] = Nx * wx + Ny * wy + Nz * wz + Mx * ux + My * uy + Mz * uz
    for j in range(nd):
        q00, q01, q02, q10, q11, q12, q20, q21, q22 = (dR[0, 0, j], dR[0, 1, j], dR[0, 2, j], dR[1, 0, j], dR[1, 1, j],
                                                       dR[1, 2, j], dR[2, 0, j], dR[2, 1, j], dR[2, 2, j])
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = (R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2],
                                                       R[2, 0], R[2, 1], R[2, 2])
        dV0, dV1, dV2 = dVB[0, j], dVB[1, j], dVB[2, j]
        dw0, dw1, dw2 = dom[0, j], dom[1, j], dom[2, j]
        dg0, dg1, dg2 = drG[0, j], drG[1, j], drG[2, j]
        w0, w1, w2 = om[0], om[1], om[2]
        V0, V1, V2 = VB[0], VB[1], VB[2]
        on = wn[1 + j]
        ond = wnd[1 + j]
        # the frame's tangents (dE, dD, dN, dM), then v_E and v_E_dot's, panel-wise
        for i in range(nw):
            px, py, pz = pB[0, i], pB[1, i], pB[2, i]
            nx, ny, nz = nB[0, i], nB[1, i], nB[2, i]
            vx = V0 + w1 * pz - w2 * py
            vy = V1 + w2 * px - w0 * pz
            vz = V2 + w0 * py - w1 * px
            ox = w1 * nz - w2 * ny
            oy = w2 * nx - w0 * nz
            oz = w0 * ny - w1 * nx
            dvx = dV0 + dw1 * pz - dw2 * py
            dvy = dV1 + dw2 * px - dw0 * pz
            dvz = dV2 + dw0 * py - dw1 * px
            dox = dw1 * nz - dw2 * ny
            doy = dw2 * nx - dw0 * nz
            doz = dw0 * ny - dw1 * nx
            dK[0, i] = dg0 + q00 * px + q10 * py + q20 * pz
            dK[1, i] = dg1 + q01 * px + q11 * py + q21 * pz
            dK[2, i] = dg2 + q02 * px + q12 * py + q22 * pz
            dK[3, i] = q00 * vx + q10 * vy + q20 * vz + r00 * dvx + r10 * dvy + r20 * dvz
            dK[4, i] = q01 * vx + q11 * vy + q21 * vz + r01 * dvx + r11 * dvy + r21 * dvz
            dK[5, i] = q02 * vx + q12 * vy + q22 * vz + r02 * dvx + r12 * dvy + r22 * dvz
            dK[6, i] = q00 * nx + q10 * ny + q20 * nz
            dK[7, i] = q01 * nx + q11 * ny + q21 * nz
            dK[8, i] = q02 * nx + q12 * ny + q22 * nz
            dK[9, i] = q00 * ox + q10 * oy + q20 * oz + r00 * dox + r10 * doy + r20 * doz
            dK[10, i] = q01 * ox + q11 * oy + q21 * oz + r01 * dox + r11 * doy + r21 * doz
            dK[11, i] = q02 * ox + q12 * oy + q22 * oz + r02 * dox + r12 * doy + r22 * doz
            # the normals' part of the tangents
            on[i] = dK[6, i] * U[0, i] + dK[7, i] * U[1, i] + dK[8, i] * U[2, i]
            ond[i] = (dK[6, i] * U[3, i] + dK[7, i] * U[4, i] + dK[8, i] * U[5, i]
                      + dK[9, i] * U[0, i] + dK[10, i] * U[1, i] + dK[11, i] * U[2, i])
        for v in range(nv):
            t = dprm[:, v, j]
            G, rp, rpd = prm[0, v], prm[1, v], prm[2, v]
            ex, ey, ez = prm[6, v], prm[7, v], prm[8, v]
            dG, drp, drpd = t[0], t[1], t[2]
            dpx, dpy, dpz = t[3], t[4], t[5]
            dex, dey, dez = t[6], t[7], t[8]
            irp = 1.0 / rp
            irp2 = irp * irp
            Gp = G * inv2pi * irp2
            Gpd = -2.0 * Gp * rpd * irp
            drp2 = 2.0 * rp * drp
            dGp = dG * inv2pi * irp2 - Gp * drp2 * irp2
            dGpd = -2.0 * (dGp * rpd * irp + Gp * drpd * irp - Gp * rpd * drp * irp2)
            s = S[v]
            for i in range(nw):
                dx, dy, dz, cx, cy, cz = s[0, i], s[1, i], s[2, i], s[3, i], s[4, i], s[5, i]
                kx, ky, kz, x2, F, F1 = s[6, i], s[7, i], s[8, i], s[9, i], s[10, i], s[11, i]
                F2, k, cck, x2d, kd = s[12, i], s[13, i], s[14, i], s[15, i], s[16, i]
                Dx, Dy, Dz = K[3, i], K[4, i], K[5, i]
                ddx, ddy, ddz = dK[0, i] - dpx, dK[1, i] - dpy, dK[2, i] - dpz
                dDx, dDy, dDz = dK[3, i], dK[4, i], dK[5, i]
                # dc = de x d + e x dd, d(e x r_E_dot) = de x r_E_dot + e x d(r_E_dot)
                dcx = dey * dz - dez * dy + ey * ddz - ez * ddy
                dcy = dez * dx - dex * dz + ez * ddx - ex * ddz
                dcz = dex * dy - dey * dx + ex * ddy - ey * ddx
                dkx = dey * Dz - dez * Dy + ey * dDz - ez * dDy
                dky = dez * Dx - dex * Dz + ez * dDx - ex * dDz
                dkz = dex * Dy - dey * Dx + ex * dDy - ey * dDx
                dx2 = (2.0 * (cx * dcx + cy * dcy + cz * dcz) - x2 * drp2) * irp2
                dF = F1 * dx2
                dk = dGp * F + Gp * dF
                dcck = dcx * kx + dcy * ky + dcz * kz + cx * dkx + cy * dky + cz * dkz
                dx2d = (2.0 * dcck * irp2 - 2.0 * cck * drp2 * irp2 * irp2
                        - 2.0 * (dx2 * rpd * irp + x2 * drpd * irp - x2 * rpd * drp * irp2))
                dkd = dGpd * F + Gpd * dF + dGp * F1 * x2d + Gp * F2 * dx2 * x2d + Gp * F1 * dx2d
                dux = dk * cx + k * dcx
                duy = dk * cy + k * dcy
                duz = dk * cz + k * dcz
                dwx = dkd * cx + kd * dcx + dk * kx + k * dkx
                dwy = dkd * cy + kd * dcy + dk * ky + k * dky
                dwz = dkd * cz + kd * dcz + dk * kz + k * dkz
                Nx, Ny, Nz, Mx, My, Mz = K[6, i], K[7, i], K[8, i], K[9, i], K[10, i], K[11, i]
                on[i] += Nx * dux + Ny * duy + Nz * duz
                ond[i] += Nx * dwx + Ny * dwy + Nz * dwz + Mx * dux + My * duy + Mz * duz
