"""The flight point of the integral model: exact speed scaling of the UVLM lag system, graph parameters.

Speed scaling (seed 5.6, EQUATIONS.md 2.2.55). The incremental (RFA) form of the linear UVLM is
assembled once at a reference speed ``V0`` (the build speed) for a fixed *spatial* wake step
``dx``; the discrete wake model ``Gamma_W^(n+1) = Phi Gamma_W^n + K d^n`` then does not depend on
the speed at all: only the time step ``dt = dx/V`` does (the seed integrates with the variable
step ``dt = dx/V``, 5.6). Every matrix of the Euler conversion is homogeneous in ``V``:
``Abar = (Phi - I) V/dx``, ``Bbar1 = K V/dx``, the downwash of a rotation ``D1 ~ V``, the
Kutta-Joukowski and unsteady load terms ``S1 ~ 1/V``, ``S2 ~ 1/V^2``. Hence, with ``s = V/V0``,

==========  ======  ==================================================================
matrix      power   origin
==========  ======  ==================================================================
``R``       ``s``   convection rate ``(Phi - I) V/dx``
``E1``      ``s``   ``W D1 Phi`` (``W = Abar^-1 Bbar1`` is speed free, ``D1 ~ V``)
``E2``      1       ``W D2 Phi``
``E1G``     1       ``W D3``
``A0``      1       steady AIC per ``q`` (``Q D1 Phi``, ``Q ~ 1/V``)
``A1``      ``1/s`` ``Q D2 Phi + Dbar2 D1 Phi``
``A2``      1/s^2   apparent mass ``Dbar2 D2 Phi``
``A0G``     ``1/s`` ``Q D3`` (gust angle ``w/V``)
``A1G``     1/s^2   ``Dbar2 D3``
``D``       ``1/s`` ``Cbar``
==========  ======  ==================================================================

so ``x_A' = s (R0 x_A + E1_0 etadot) + E2_0 etaddot + E1G_0 wdot`` and
``y = A0 eta + A1_0 etadot / s + A2_0 etaddot / s^2 + A0G_0 w / s + A1G_0 wdot / s^2 + D0 x_A / s``
with ``s`` the *instantaneous* airspeed of the state over ``V0``. In reduced time
``tau = int V dt / dx`` this is the speed-free lag system ``dx_A/dtau = (Phi - I) x_A + ...``. At a
constant speed ``V`` it equals a fresh build at ``V`` exactly (same Mach number; tests to 1e-8),
and a column-balanced truncation (2.4.2) computed at ``V0`` is the same projection of the scaled
full system, so it is exact in the same sense and keeps its error in reduced frequency.

The Mach number (Prandtl-Glauert geometry of the influence matrices) is a build constant: one
build per Mach point (:func:`symaero.integral.cache.build_or_load` takes ``mach``); speed and
altitude move freely inside it.

Graph parameters ``p`` (:data:`.layouts.PARAMETERS`, their one definition; re-exported here), inputs of :attr:`IntegralModel.parametric`:

==========  =====  =================================  =============================================
name        unit   default                            meaning
==========  =====  =================================  =============================================
``dT_isa``  K      0                                  ISA temperature deviation: density
                                                      ``rho = p(h) / (R (T(h) + dT))`` (hot/cold day;
                                                      the Mach number stays the build's)
``cd0``     1      ``[integral].cd0`` (0.02)          zero-lift (viscous) drag coefficient
==========  =====  =================================  =============================================
"""

from __future__ import annotations

from typing import Any

from ..flight import atmosphere as isa
from .layouts import PARAMETER_LAYOUT, PARAMETERS, parameter_defaults  # noqa: F401  (their home: .layouts)

#: power of ``s = V/V0`` by which each matrix of the RFA form scales (module docstring)
SPEED_POWER: dict[str, int] = {"R": 1, "E1": 1, "E2": 0, "E1G": 0, "A0": 0, "A1": -1, "A2": -2,
                               "A0G": -1, "A1G": -2, "D": -1}


def density(h: Any, dT: Any) -> Any:
    """Density of the ISA pressure at ``h`` and the temperature ``T_ISA(h) + dT``, kg/m^3."""
    T, p = isa.temperature_pressure(h)
    return p / (isa.R_AIR * (T + dT))


def speed_ratio(V: Any, reference_speed: float) -> Any:
    """``s = V / V0``: the factor of the reduced-time lag system (module docstring)."""
    return V / float(reference_speed)


def scale(name: str, s: Any) -> Any:
    """``s ** SPEED_POWER[name]`` (``1`` exactly for the speed-free matrices)."""
    k = SPEED_POWER[name]
    if k == 0:
        return 1.0
    return s**k if k > 0 else 1.0 / s**(-k)


__all__ = ["SPEED_POWER", "PARAMETERS", "PARAMETER_LAYOUT", "parameter_defaults", "density", "speed_ratio", "scale"]
