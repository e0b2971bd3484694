"""Parameterised input cases of the integral model for sensitivities and worst-case searches.

Each case is a function of a parameter vector ``p`` in the units the user sees (deg, m, s):

* :func:`encounter_field`: the wake vortex pair of a :class:`~.encounter.WakeEncounter` with any of
  ``psi_v_deg, gamma_v_deg, dz_v_m, d_v_m, age_s`` as graph symbols (seed 5.5 geometry, 5.1.2 ageing);
* :func:`gust_input`: the frozen 1-cos vertical gust of :func:`.simulate.input_expressions` (each
  lifting panel delayed by its streamwise position) with the gradient ``H`` and the amplitude ``U``
  (fixed, a parameter, or the CS-25.341 design gust ``U_ds(H)``) and its exact ``p``-derivatives;
* :func:`rudder_input`: a rudder history, piecewise linear between ``N`` nodes over the duration
  (starting from the trim deflection), the node values (deg) being the parameters.
"""

from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from ..flight.disturbance_fields import VortexPair
from .encounter import WakeEncounter
from .linearise import IntegralTrim
from .sensitivity import InputHistory
from .simulate import _gust_direction

#: encounter parameters (name, WakeEncounter attribute, factor from the user's unit to the attribute's)
ENCOUNTER_PARAMETERS = {"psi_v_deg": ("Psi_V", np.pi / 180), "gamma_v_deg": ("gamma_V", np.pi / 180),
                        "dz_v_m": ("Dz_V", 1.0), "d_v_m": ("d_V", 1.0), "age_s": ("age", 1.0)}


def encounter_value(enc: WakeEncounter, name: str) -> float:
    """An encounter parameter of ``enc`` in the user's unit (deg, m, s)."""
    attr, f = ENCOUNTER_PARAMETERS[name]
    return float(getattr(enc, attr)) / f


def encounter_of(base: WakeEncounter, names: list[str], values: np.ndarray) -> WakeEncounter:
    """``base`` with the named parameters set (user units)."""
    import dataclasses

    kw = {ENCOUNTER_PARAMETERS[n][0]: float(v) * ENCOUNTER_PARAMETERS[n][1] for n, v in zip(names, values)}
    return dataclasses.replace(base, **kw)


def encounter_field(base: WakeEncounter, altitude: float, names: list[str]) -> Callable[[ca.MX], VortexPair]:
    """``field(p)``: the vortex pair of ``base`` with the parameters ``names`` taken from the symbol
    vector ``p`` (user units), placed as :meth:`WakeEncounter.field` places it."""
    unknown = [n for n in names if n not in ENCOUNTER_PARAMETERS]
    if unknown:
        raise ValueError(f"unknown encounter parameter(s) {', '.join(unknown)}")

    def field(p: ca.MX) -> VortexPair:
        val = {attr: getattr(base, attr) for attr, _ in ENCOUNTER_PARAMETERS.values()}
        for i, n in enumerate(names):
            attr, f = ENCOUNTER_PARAMETERS[n]
            val[attr] = p[i] * f
        g = base.generator
        return VortexPair.from_generator(g.weight, g.span, g.speed, g.density, val["age"], g.sweep, g.load_factor,
                                         grow=base.ageing, d_V=val["d_V"], Dz_V=val["Dz_V"], Psi_V=val["Psi_V"], gamma_V=val["gamma_V"],
                                         start=(0.0, 0.0, -float(altitude)))

    return field


def gust_input(point: IntegralTrim, amplitude: float | Callable[[float], tuple[float, float]] | None = None
               ) -> Callable[[np.ndarray, np.ndarray], InputHistory]:
    """1-cos vertical gust ``w_j = n_j U/2 (1 - cos(pi s_j/H))``, ``s_j = V t - (x_j - x_min)``,
    ``0 <= s_j <= 2H`` (:func:`.simulate.input_expressions`), as ``inputs(times, p)``.

    ``p = [H]`` with a fixed ``amplitude`` U (m/s) or a callable ``U(H) -> (U, dU/dH)`` (the design gust);
    ``amplitude = None``: ``p = [H, U]``.
    """
    m = point.model
    x = m.surface_points()[:, 0]
    delay = x - x.min()
    nz = _gust_direction(m)
    V = float(point.trim.speed)  # the flight speed (the build speed V0 may differ: exact scaling)
    u0 = np.asarray(point.trim.u, float)

    def inputs(times: np.ndarray, p: np.ndarray) -> InputHistory:
        H = float(p[0])
        if amplitude is None:
            U, dUdH = float(p[1]), 0.0
        elif callable(amplitude):
            U, dUdH = amplitude(H)
        else:
            U, dUdH = float(amplitude), 0.0
        t = np.asarray(times, float)[:, None]
        s = V * t - delay[None, :]
        inside = (s >= 0) & (s <= 2 * H)
        a = np.pi * s / H
        c, sn = np.cos(a), np.sin(a)
        phi = np.where(inside, 0.5 * (1 - c), 0.0) * nz  # w per unit U
        phid = np.where(inside, 0.5 * (np.pi / H) * V * sn, 0.0) * nz
        # d/dH at fixed U: da/dH = -a/H
        dphi = np.where(inside, 0.5 * sn * (-a / H), 0.0) * nz
        dphid = np.where(inside, 0.5 * np.pi * V * (-sn / H**2 + c * (-a / H) / H), 0.0) * nz
        w = U * np.hstack([phi, phid])
        dwH = U * np.hstack([dphi, dphid]) + dUdH * np.hstack([phi, phid])
        dw = dwH[:, :, None] if amplitude is not None else np.stack([dwH, np.hstack([phi, phid])], axis=2)
        nt = t.shape[0]
        return InputHistory(np.repeat(u0[None, :], nt, 0), w, None, dw)

    return inputs


def rudder_input(point: IntegralTrim, duration: float, nodes: int, control: str = "rudder"
                 ) -> Callable[[np.ndarray, np.ndarray], InputHistory]:
    """Control history ``delta(t) = delta_trim + sum_k p_k phi_k(t)`` (``p`` in deg): hat functions on
    ``nodes`` intervals of ``duration / nodes``, zero increment at ``t = 0``, node ``k`` at
    ``k duration / nodes`` (``k = 1..nodes``), held after the last node."""
    m = point.model
    if control not in m.control_names:
        raise ValueError(f"the model has no control '{control}'")
    k = m.inputs.index(control)
    u0 = np.asarray(point.trim.u, float)
    tk = np.linspace(0.0, duration, nodes + 1)

    def basis(times: np.ndarray) -> np.ndarray:
        t = np.clip(np.asarray(times, float), 0.0, duration)
        B = np.zeros((t.size, nodes + 1))
        i = np.minimum(np.searchsorted(tk, t, side="right") - 1, nodes - 1)
        f = (t - tk[i]) / (tk[i + 1] - tk[i])
        B[np.arange(t.size), i] = 1 - f
        B[np.arange(t.size), i + 1] += f
        return B[:, 1:]

    def inputs(times: np.ndarray, p: np.ndarray) -> InputHistory:
        B = np.deg2rad(basis(times))  # per deg
        nt = B.shape[0]
        u = np.repeat(u0[None, :], nt, 0)
        u[:, k] += B @ np.asarray(p, float)
        du = np.zeros((nt, u0.size, nodes))
        du[:, k, :] = B
        return InputHistory(u, np.zeros((nt, 2 * m.n_surface)), du, None)

    inputs.node_times = tk  # type: ignore[attr-defined]
    return inputs


def autopilot_gains(point: IntegralTrim) -> tuple[np.ndarray, dict]:
    """State feedback ``K`` (nu, nS) of the seed's LQR autopilot (5.4; :func:`symaero.loads.autopilot.design_autopilot`,
    the law of ``symaero envelope --autopilot``) about the trim point, for the sensitivity graph
    (:class:`.sensitivity.Sensitivity` ``feedback``): ``u = u_trim + K (x_s - x_s,trim)`` with
    ``K[controls, measured] = -K_LQR`` (longitudinal: elevator and the collective thrust of all engines;
    lateral: aileron and rudder). The actuators' delay, rate and travel limits of the envelope's
    nonlinear simulation (:mod:`symaero.loads.actuators`) are left out: ideal actuators (the law is
    linear, so the search's graph and its tangents stay exact for that law). Returns ``K`` and a
    description for the JSON (``kind``, ``actuators``, ``loops``, closed-loop poles of the design model)."""
    from ..loads.autopilot import design_autopilot
    from .partitioned import PartitionedModel

    d = design_autopilot(point)
    nS = PartitionedModel.of(point.model).nS
    if np.any(d.measured >= nS):
        raise ValueError("autopilot: a measured state is not a rigid/elastic state")
    K = np.zeros((point.model.inputs.size, nS))
    K[np.ix_(d.controls, d.measured)] = -d.K
    names = point.model.inputs.names
    info = {"kind": "lqr", "actuators": "ideal", "loops": list(d.loops),
            "controls": [names[i] for i in d.controls],
            "measured": [point.model.state.names[i] for i in d.measured],
            "design": "symaero.loads.autopilot.design_autopilot (seed 5.4, Bryson weights, rigid jacobian)",
            "closed_loop_poles": {k: [[float(c.real), float(c.imag)] for c in sorted(np.asarray(v, complex), key=lambda c: (c.real, c.imag))]
                                  for k, v in d.closed_loop_poles.items()}}
    return K, info


__all__ = ["autopilot_gains", "ENCOUNTER_PARAMETERS", "encounter_field", "encounter_of", "encounter_value", "gust_input", "rudder_input"]
