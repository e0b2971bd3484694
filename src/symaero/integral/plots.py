"""Figures of a time simulation (``symaero simulate ... --plot FOLDER``).

Two PNG files, each titled with the case (model, flight point, input with its parameters,
structural and aerodynamic model) so that a figure read on its own says what it shows:

* ``rigid_body.png``: angle of attack and sideslip (deg), the normal load factor at the CG and
  at the model's ``[[accelerometer]]`` points (g), the body rates p, q, r (deg/s) and, for a
  doublet, the control deflections (deg);
* ``monitor_loads.png``: incremental section loads from the trimmed state (shear force Fz in kN,
  bending moment My and torsion moment Mx in kN m, local station axes of seed Fig. 5.6) at the
  monitor stations with the largest peaks of each quantity, named as a loads engineer would
  (``wing root bending My, y = 2.79 m``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..outputs import savefig_atomic

if TYPE_CHECKING:  # pragma: no cover
    from .simulate import Simulation

#: monitor-station output names: ``<beam>_<coordinate><value>_<component>`` (value: '.' -> 'p', '-' -> 'm')
STATION_NAME = re.compile(r"^(?P<beam>.+)_(?P<coord>[xyz])(?P<value>m?\d+(?:p\d+)?)_(?P<comp>[FM][xyz])$")
#: the three quantities of the loads figure: (component, word, unit, scale to the unit)
LOAD_QUANTITIES = (("Fz", "shear", "kN", 1e-3), ("My", "bending", "kN m", 1e-3), ("Mx", "torsion", "kN m", 1e-3))
#: stations shown per quantity
STATIONS_SHOWN = 4


@dataclass(frozen=True)
class Station:
    """A monitor station parsed from its output name."""

    beam: str
    coordinate: str
    value: float

    @property
    def key(self) -> str:
        return f"{self.beam}_{self.coordinate}{self.value:g}".replace(".", "p").replace("-", "m")


def parse_station(name: str) -> tuple[Station, str] | None:
    """``"wing_y2p79_My"`` -> ``(Station("wing", "y", 2.79), "My")``; None for other outputs."""
    m = STATION_NAME.match(name)
    if not m:
        return None
    v = float(m["value"].replace("p", ".").replace("m", "-"))
    return Station(m["beam"], m["coord"], v), m["comp"]


def station_label(st: Station, comp: str, word: str, root: bool) -> str:
    """Readable legend name: ``wing root bending My, y = 2.79 m``."""
    return f"{st.beam}{' root' if root else ''} {word} {comp}, {st.coordinate} = {st.value:g} m"


def case_title(sim: "Simulation", context: dict[str, Any] | None) -> str:
    """Title line of the case: model, flight point, input, structural/aerodynamic model."""
    c = dict(context or {})
    parts = [str(c.get("model", "model"))]
    if "speed" in c:
        parts.append(f"V = {c['speed']:.1f} m/s, h = {c.get('altitude', 0.0):.0f} m")
    inp = c.get("input", sim.case)
    if inp == "gust-1cos":
        inp += f" (U = {c.get('amplitude', 0):g} m/s, H = {c.get('gradient', 0):g} m)"
    elif str(inp).endswith("-doublet"):
        inp += f" ({c.get('amplitude', 0):g} deg, period {c.get('period', 0):g} s)"
    elif inp == "wake-vortex" and c.get("encounter"):
        inp += f" ({c['encounter']})"
    elif inp == "control-history" and c.get("history"):
        inp += f" ({Path(c['history']).name})"
    parts.append(str(inp))
    first = ", ".join(parts)
    model_kind = ", ".join(f"{c[k]} {w}" for k, w in (("structure", "structure"), ("aerodynamics", "aerodynamics"),
                                                       ("integration", "integration")) if c.get(k))
    return first + (f"\n{model_kind}" if model_kind else "")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_rigid_body(sim: "Simulation", path: str | Path, context: dict[str, Any] | None = None) -> Path:
    """``rigid_body.png``: alpha/beta, load factors, body rates (and control deflections of a doublet)."""
    plt = _pyplot()
    controls = [j for j, n in enumerate(sim.input_names) if not n.startswith("engine")
                and np.ptp(sim.u[:, j]) > 1e-9]
    accel = [n for n in sim.output_names if n.startswith("n_z_") and n != "n_z_cg"]
    # accelerometers on the lifting surfaces and engines swing with the elastic modes (tens of g
    # near a vortex core): a panel of their own, so the fuselage's load factors stay readable
    outboard = [n for n in accel if any(k in n for k in ("wing", "engine", "htp", "fin"))]
    fuselage = [n for n in accel if n not in outboard]
    rows = 3 + bool(outboard) + bool(controls)
    fig, axs = plt.subplots(rows, 1, figsize=(8, 2.4 * rows + 1.0), sharex=True)
    for n, label in (("alpha", "angle of attack alpha"), ("beta", "sideslip beta")):
        axs[0].plot(sim.t, np.rad2deg(sim.output(n)), label=label)
    axs[0].set_ylabel("angle [deg]")
    axs[1].plot(sim.t, sim.output("n_z"), label="n_z at the CG", lw=2)
    for n in fuselage:
        axs[1].plot(sim.t, sim.output(n), label=f"n_z at the {n.removeprefix('n_z_').replace('_', ' ')}")
    axs[1].set_ylabel("normal load factor [g]")
    k = 2
    if outboard:
        for n in outboard:
            axs[k].plot(sim.t, sim.output(n), label=f"n_z at the {n.removeprefix('n_z_').replace('_', ' ')}")
        axs[k].set_ylabel("normal load factor [g]")
        k += 1
    rate_ax = axs[k]
    for n, label in (("p", "roll rate p"), ("q", "pitch rate q"), ("r", "yaw rate r")):
        rate_ax.plot(sim.t, np.rad2deg(sim.x[:, sim.state_names.index(n)]), label=label)
    rate_ax.set_ylabel("body rate [deg/s]")
    if controls:
        for j in controls:
            axs[k + 1].plot(sim.t, np.rad2deg(sim.u[:, j]), label=f"{sim.input_names[j]} deflection")
        axs[k + 1].set_ylabel("control [deg]")
    for a in axs:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="best", ncol=2 if len(a.get_lines()) > 4 else 1)
    axs[-1].set_xlabel("time t [s]")
    fig.suptitle(case_title(sim, context) + "\nrigid-body response", fontsize=10)
    fig.tight_layout()
    out = savefig_atomic(fig, path, dpi=110)
    plt.close(fig)
    return out


def peak_stations(sim: "Simulation", comp: str, n: int = STATIONS_SHOWN) -> list[tuple[int, Station]]:
    """Output indices and stations of the ``n`` largest peak incremental ``comp`` loads."""
    inc = sim.y - sim.y[0]
    found = []
    for i, name in enumerate(sim.output_names):
        p = parse_station(name)
        if p and p[1] == comp:
            found.append((float(np.max(np.abs(inc[:, i]))), i, p[0]))
    found.sort(key=lambda r: -r[0])
    return [(i, st) for _, i, st in found[:n]]


def plot_monitor_loads(sim: "Simulation", path: str | Path, context: dict[str, Any] | None = None) -> Path | None:
    """``monitor_loads.png``: shear, bending and torsion at the stations with the largest peaks
    (None when the model has no monitor stations)."""
    stations = [p for p in map(parse_station, sim.output_names) if p]
    if not stations:
        return None
    first: dict[str, float] = {}
    for st, _ in stations:   # the root station of a beam: its smallest |coordinate|
        first[st.beam] = min(first.get(st.beam, np.inf), abs(st.value))
    plt = _pyplot()
    inc = sim.y - sim.y[0]
    fig, axs = plt.subplots(len(LOAD_QUANTITIES), 1, figsize=(8, 9), sharex=True)
    for ax, (comp, word, unit, scale) in zip(axs, LOAD_QUANTITIES):
        for i, st in peak_stations(sim, comp):
            root = abs(st.value) == first[st.beam]
            ax.plot(sim.t, scale * inc[:, i], label=station_label(st, comp, word, root))
        ax.set_ylabel(f"incremental {word} {comp} [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best", title=f"largest {word} peaks", title_fontsize=8)
    axs[-1].set_xlabel("time t [s]")
    fig.suptitle(case_title(sim, context) + "\nsection loads, increments from the trimmed state (local station "
                 "axes, seed Fig. 5.6)", fontsize=10)
    fig.tight_layout()
    out = savefig_atomic(fig, path, dpi=110)
    plt.close(fig)
    return out


def plot_simulation(sim: "Simulation", folder: str | Path, context: dict[str, Any] | None = None) -> list[str]:
    """Write ``rigid_body.png`` and (with monitor stations) ``monitor_loads.png`` to ``folder``.

    ``context`` describes the case for the titles: ``model``, ``speed``, ``altitude``, ``input``,
    ``amplitude``, ``gradient``/``period``, ``encounter``, ``structure``, ``aerodynamics``,
    ``integration`` (any may be missing).
    """
    folder = Path(folder)
    paths = [str(plot_rigid_body(sim, folder / "rigid_body.png", context))]
    loads = plot_monitor_loads(sim, folder / "monitor_loads.png", context)
    if loads is not None:
        paths.append(str(loads))
    return paths
