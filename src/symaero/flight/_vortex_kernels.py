"""Numba kernel of the panel normalwash of line vortices and its tangents (:mod:`.vortex_normalwash`
imports this module on first use; the formulas are in that module's docstring)."""

from __future__ import annotations

import numba as nb
import numpy as np

#: profile codes of :func:`panel_normalwash_tangent`
LAMB_OSEEN, BURNHAM_HALLOCK = 0, 1


@nb.njit(inline="always", cache=True)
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
        ey = np.exp(-y)
        g = -np.expm1(-y) / y
        g1 = (ey - g) / y  # from y g = 1 - exp(-y)
        g2 = (-ey - 2.0 * g1) / y
    return x0 * g, x0 * x0 * g1, x0 * x0 * x0 * g2


@nb.njit(cache=True)
def panel_normalwash_tangent(pB, nB, rG, VB, om, R, dR, drG, dVB, dom, prm, dprm, kind, x0, lim,
                             wn, wnd):  # pragma: no cover - compiled
    """``w_n, w_n_dot`` at the panels (``pB``, ``nB`` (nw, 3) body axes) of the vortices ``prm`` (nv, 9):
    ``(Gamma, r_p, dr_p/dt, point (3), axis (3))``, and their tangents in ``nd`` directions
    (``dR`` (nd, 3, 3), ``drG, dVB, dom`` (nd, 3), ``dprm`` (nd, nv, 9)): ``wn, wnd`` (nw, 1 + nd), the
    values in column 0, the tangents in the others."""
    nw = pB.shape[0]
    nv = prm.shape[0]
    nd = dR.shape[0]
    S = np.empty((nv, 24))
    inv2pi = 1.0 / (2.0 * np.pi)
    for i in range(nw):
        px, py, pz = pB[i, 0], pB[i, 1], pB[i, 2]
        nx, ny, nz = nB[i, 0], nB[i, 1], nB[i, 2]
        # body-axis relative velocity of the point and omega x n
        vx = VB[0] + om[1] * pz - om[2] * py
        vy = VB[1] + om[2] * px - om[0] * pz
        vz = VB[2] + om[0] * py - om[1] * px
        ox = om[1] * nz - om[2] * ny
        oy = om[2] * nx - om[0] * nz
        oz = om[0] * ny - om[1] * nx
        # earth axes: r_E = r_G + R^T p, r_E_dot = R^T v, n_E = R^T n, m_E = R^T (omega x n)
        Ex = rG[0] + R[0, 0] * px + R[1, 0] * py + R[2, 0] * pz
        Ey = rG[1] + R[0, 1] * px + R[1, 1] * py + R[2, 1] * pz
        Ez = rG[2] + R[0, 2] * px + R[1, 2] * py + R[2, 2] * pz
        Dx = R[0, 0] * vx + R[1, 0] * vy + R[2, 0] * vz
        Dy = R[0, 1] * vx + R[1, 1] * vy + R[2, 1] * vz
        Dz = R[0, 2] * vx + R[1, 2] * vy + R[2, 2] * vz
        Nx = R[0, 0] * nx + R[1, 0] * ny + R[2, 0] * nz
        Ny = R[0, 1] * nx + R[1, 1] * ny + R[2, 1] * nz
        Nz = R[0, 2] * nx + R[1, 2] * ny + R[2, 2] * nz
        Mx = R[0, 0] * ox + R[1, 0] * oy + R[2, 0] * oz
        My = R[0, 1] * ox + R[1, 1] * oy + R[2, 1] * oz
        Mz = R[0, 2] * ox + R[1, 2] * oy + R[2, 2] * oz
        ux = uy = uz = 0.0  # v_E
        wx = wy = wz = 0.0  # v_E_dot
        for v in range(nv):
            G, rp, rpd = prm[v, 0], prm[v, 1], prm[v, 2]
            ex, ey, ez = prm[v, 6], prm[v, 7], prm[v, 8]
            dx, dy, dz = Ex - prm[v, 3], Ey - prm[v, 4], Ez - prm[v, 5]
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
            s[0], s[1], s[2], s[3], s[4], s[5] = dx, dy, dz, cx, cy, cz
            s[6], s[7], s[8], s[9], s[10], s[11] = kx, ky, kz, rp2, x2, F
            s[12], s[13], s[14], s[15], s[16], s[17] = F1, F2, Gp, k, cck, x2d
            s[18], s[19] = Gpd, kd
        wn[i, 0] = Nx * ux + Ny * uy + Nz * uz
        wnd[i, 0] = Nx * wx + Ny * wy + Nz * wz + Mx * ux + My * uy + Mz * uz
        for j in range(nd):
            Q = dR[j]
            # d(omega x p) and d(omega x n): the body vectors are fixed
            dvx = dVB[j, 0] + dom[j, 1] * pz - dom[j, 2] * py
            dvy = dVB[j, 1] + dom[j, 2] * px - dom[j, 0] * pz
            dvz = dVB[j, 2] + dom[j, 0] * py - dom[j, 1] * px
            dox = dom[j, 1] * nz - dom[j, 2] * ny
            doy = dom[j, 2] * nx - dom[j, 0] * nz
            doz = dom[j, 0] * ny - dom[j, 1] * nx
            dEx = drG[j, 0] + Q[0, 0] * px + Q[1, 0] * py + Q[2, 0] * pz
            dEy = drG[j, 1] + Q[0, 1] * px + Q[1, 1] * py + Q[2, 1] * pz
            dEz = drG[j, 2] + Q[0, 2] * px + Q[1, 2] * py + Q[2, 2] * pz
            dDx = Q[0, 0] * vx + Q[1, 0] * vy + Q[2, 0] * vz + R[0, 0] * dvx + R[1, 0] * dvy + R[2, 0] * dvz
            dDy = Q[0, 1] * vx + Q[1, 1] * vy + Q[2, 1] * vz + R[0, 1] * dvx + R[1, 1] * dvy + R[2, 1] * dvz
            dDz = Q[0, 2] * vx + Q[1, 2] * vy + Q[2, 2] * vz + R[0, 2] * dvx + R[1, 2] * dvy + R[2, 2] * dvz
            dNx = Q[0, 0] * nx + Q[1, 0] * ny + Q[2, 0] * nz
            dNy = Q[0, 1] * nx + Q[1, 1] * ny + Q[2, 1] * nz
            dNz = Q[0, 2] * nx + Q[1, 2] * ny + Q[2, 2] * nz
            dMx = Q[0, 0] * ox + Q[1, 0] * oy + Q[2, 0] * oz + R[0, 0] * dox + R[1, 0] * doy + R[2, 0] * doz
            dMy = Q[0, 1] * ox + Q[1, 1] * oy + Q[2, 1] * oz + R[0, 1] * dox + R[1, 1] * doy + R[2, 1] * doz
            dMz = Q[0, 2] * ox + Q[1, 2] * oy + Q[2, 2] * oz + R[0, 2] * dox + R[1, 2] * doy + R[2, 2] * doz
            dux = duy = duz = 0.0
            dwx = dwy = dwz = 0.0
            for v in range(nv):
                s = S[v]
                dx, dy, dz, cx, cy, cz = s[0], s[1], s[2], s[3], s[4], s[5]
                kx, ky, kz, rp2, x2, F = s[6], s[7], s[8], s[9], s[10], s[11]
                F1, F2, Gp, k, cck, x2d = s[12], s[13], s[14], s[15], s[16], s[17]
                Gpd, kd = s[18], s[19]
                t = dprm[j, v]
                ex, ey, ez = prm[v, 6], prm[v, 7], prm[v, 8]
                rp, rpd = prm[v, 1], prm[v, 2]
                drp, drpd = t[1], t[2]
                dex, dey, dez = t[6], t[7], t[8]
                ddx, ddy, ddz = dEx - t[3], dEy - t[4], dEz - t[5]
                # dc = de x d + e x dd, dk_ = de x r_E_dot + e x d(r_E_dot)
                dcx = dey * dz - dez * dy + ey * ddz - ez * ddy
                dcy = dez * dx - dex * dz + ez * ddx - ex * ddz
                dcz = dex * dy - dey * dx + ex * ddy - ey * ddx
                dkx = dey * Dz - dez * Dy + ey * dDz - ez * dDy
                dky = dez * Dx - dex * Dz + ez * dDx - ex * dDz
                dkz = dex * Dy - dey * Dx + ex * dDy - ey * dDx
                drp2 = 2.0 * rp * drp
                dx2 = (2.0 * (cx * dcx + cy * dcy + cz * dcz) - x2 * drp2) / rp2
                dGp = t[0] * inv2pi / rp2 - Gp * drp2 / rp2
                dF = F1 * dx2
                dk = dGp * F + Gp * dF
                dcck = dcx * kx + dcy * ky + dcz * kz + cx * dkx + cy * dky + cz * dkz
                dx2d = (2.0 * dcck / rp2 - 2.0 * cck * drp2 / (rp2 * rp2)
                        - 2.0 * (dx2 * rpd / rp + x2 * drpd / rp - x2 * rpd * drp / (rp * rp)))
                dGpd = -2.0 * (dGp * rpd / rp + Gp * drpd / rp - Gp * rpd * drp / (rp * rp))
                dkd = dGpd * F + Gpd * dF + dGp * F1 * x2d + Gp * F2 * dx2 * x2d + Gp * F1 * dx2d
                dux += dk * cx + k * dcx
                duy += dk * cy + k * dcy
                duz += dk * cz + k * dcz
                dwx += dkd * cx + kd * dcx + dk * kx + k * dkx
                dwy += dkd * cy + kd * dcy + dk * ky + k * dky
                dwz += dkd * cz + kd * dcz + dk * kz + k * dkz
            wn[i, 1 + j] = dNx * ux + dNy * uy + dNz * uz + Nx * dux + Ny * duy + Nz * duz
            wnd[i, 1 + j] = (dNx * wx + dNy * wy + dNz * wz + Nx * dwx + Ny * dwy + Nz * dwz
                          + dMx * ux + dMy * uy + dMz * uz + Mx * dux + My * duy + Mz * duz)
