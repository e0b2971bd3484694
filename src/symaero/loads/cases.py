"""Wake vortex encounter cases of the seed's loads study (chapter 5, 5.5, table 5.2, appendix D).

An :class:`EncounterCase` is one encounter: the generator (:class:`GeneratorData`), the wake
age, the geometry of seed 5.5 relative to the follower's initial flight path (start distance
``d_V``, vertical offset ``Dz_V``, azimuth ``Psi_V``, elevation ``gamma_V``) and whether the
autopilot (5.4) flies. A :class:`CaseSet` is an ordered set of cases, usually a Cartesian
product (:meth:`CaseSet.product`, :meth:`CaseSet.default`).

Conventions (seed 5.5, :mod:`symaero.flight.disturbance_fields`): ``Psi_V = 90 deg`` is the
symmetric crossing, ``Dz_V > 0`` puts the wake below the follower's path; at ``t = 0`` the
follower's CG is ``d_V`` (default 250 m, "a value where the wake vortex is not significantly
affecting the encountering aircraft yet") from the wake's ground track. The wake age is fixed
during the crossing by default, as in the seed (Kloidt's model with ``t = const``);
``ageing = True`` lets the cores keep ageing with the simulation time.

Case keys are the appendix D convention ``AxxEyyHzzz``: azimuth deg, elevation deg, offset m
(``A70E-5H000``, ``A30E00H-10``, ``A30E00H010``). Table 5.2 prints ``Dz_V = -5/0/5 m`` while
every key of appendix D has ``-10/0/10``; the default set follows the keys.

Public API (used by ``symaero envelope`` and ``symaero worst-case``): :class:`GeneratorData`,
:data:`GENERATORS`, :class:`EncounterCase` (``key``, ``name``, ``field()``, ``duration()``),
:class:`CaseSet` (``product``, ``default``, iteration, ``names``, ``subset``).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field
from typing import Iterable, Iterator, Sequence

import numpy as np

from ..flight.atmosphere import G0  # noqa: F401  (the one definition of the package)
from ..flight.disturbance_fields import VortexPair

#: table 5.2 azimuths, deg
DEFAULT_PSI_V = (30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0)
#: table 5.2 elevations, deg
DEFAULT_GAMMA_V = (-5.0, 0.0, 5.0)
#: vertical offsets of the appendix D keys (H-10, H000, H010), m; table 5.2 prints +-5
DEFAULT_DZ_V = (-10.0, 0.0, 10.0)
#: start distance of seed 5.5, m
DEFAULT_DISTANCE = 250.0
#: lead time of the generator (wake age) of seed 5.7.2: "120 seconds, roughly 5 nautical miles"
DEFAULT_AGE = 120.0
#: time after the tail has passed the second core, s (the issue's default duration)
SETTLE_TIME = 3.0


@dataclass(frozen=True)
class GeneratorData:
    """The aircraft that sheds the wake: mass (kg), span (m), speed (m/s), air density (kg/m^3),
    quarter-chord sweep (deg) and load factor; ``Gamma0 = n_z W/(rho V s b)`` (5.1.3)."""

    name: str
    mass: float
    span: float
    speed: float
    density: float = 1.225
    sweep_deg: float = 33.5
    load_factor: float = 1.0

    def __post_init__(self) -> None:
        for k in ("mass", "span", "speed", "density", "load_factor"):
            if not getattr(self, k) > 0:
                raise ValueError(f"generator '{self.name}': {k} = {getattr(self, k)} must be positive")
        if not 0.0 <= self.sweep_deg < 80.0:
            raise ValueError(f"generator '{self.name}': sweep {self.sweep_deg} deg must lie in [0, 80)")

    @property
    def weight(self) -> float:
        return self.mass * G0

    def circulation(self) -> float:
        """Root circulation ``Gamma0`` (5.1.3), m^2/s."""
        return self.load_factor * self.weight / (self.density * self.speed * np.pi / 4 * self.span)


#: generator presets. ``a380_approach``: the seed's super-heavy generator on approach (386 t,
#: b = 79.8 m, 75 m/s, sea level; sweep 33.5 deg; EQUATIONS.md 5.1.3); ``b747_approach``: a
#: B747-400 class at its maximum landing mass (public type data: MLW 285.8 t, span 64.4 m,
#: quarter-chord sweep 37.5 deg, approach speed about 150 kt = 77 m/s)
GENERATORS: dict[str, GeneratorData] = {
    "a380_approach": GeneratorData("a380_approach", 386e3, 79.8, 75.0, 1.225, 33.5),
    "b747_approach": GeneratorData("b747_approach", 285.8e3, 64.4, 77.0, 1.225, 37.5),
}


def case_key(psi_v_deg: float, gamma_v_deg: float, dz_v_m: float) -> str:
    """Appendix D key ``AxxEyyHzzz`` (``A70E-5H000``, ``A30E00H-10``)."""
    a, e, h = (int(round(v)) for v in (psi_v_deg, gamma_v_deg, dz_v_m))
    return f"A{a:02d}E{e:02d}H{h:03d}"


@dataclass(frozen=True)
class EncounterCase:
    """One wake vortex encounter (seed 5.5): angles in deg, distances in m, age in s."""

    psi_v_deg: float = 90.0
    gamma_v_deg: float = 0.0
    dz_v_m: float = 0.0
    d_v_m: float = DEFAULT_DISTANCE
    age_s: float = DEFAULT_AGE
    autopilot: bool = False
    ageing: bool = False
    generator: GeneratorData = field(default_factory=lambda: GENERATORS["a380_approach"])

    def __post_init__(self) -> None:
        if abs(np.sin(np.deg2rad(self.psi_v_deg))) < np.sin(np.deg2rad(5.0)):
            raise ValueError(f"Psi_V = {self.psi_v_deg:g} deg: the wake must cross the flight path (|sin Psi_V| >= sin 5 deg)")
        if not abs(self.gamma_v_deg) < 45.0:
            raise ValueError(f"gamma_V = {self.gamma_v_deg:g} deg: must lie within +-45 deg")
        if not self.d_v_m > 0:
            raise ValueError(f"d_V = {self.d_v_m:g} m: must be positive")
        if not self.age_s > 0:
            raise ValueError(f"wake age {self.age_s:g} s: must be positive")
        if not np.isfinite(self.dz_v_m):
            raise ValueError(f"Dz_V = {self.dz_v_m}: must be finite")

    @property
    def key(self) -> str:
        """Appendix D key ``AxxEyyHzzz``."""
        return case_key(self.psi_v_deg, self.gamma_v_deg, self.dz_v_m)

    @property
    def name(self) -> str:
        """Unique name within a sweep: the key, ``_d<d_V>``/``_t<age>`` when they differ from the
        defaults, and ``_ap`` with the autopilot (file names of finished cases)."""
        s = self.key
        if self.d_v_m != DEFAULT_DISTANCE:
            s += f"_d{self.d_v_m:g}"
        if self.age_s != DEFAULT_AGE:
            s += f"_t{self.age_s:g}"
        if self.ageing:
            s += "_ageing"
        return s + ("_ap" if self.autopilot else "")

    @property
    def psi_v(self) -> float:
        return float(np.deg2rad(self.psi_v_deg))

    @property
    def gamma_v(self) -> float:
        return float(np.deg2rad(self.gamma_v_deg))

    def parameters(self) -> np.ndarray:
        """Numeric field parameters ``[Psi_V, gamma_V, Dz_V, d_V, age, Gamma0, spacing]`` (rad, m, s,
        m^2/s, m) in the order of :func:`symbolic_pair` (one graph for every case of a sweep)."""
        g = self.generator
        return np.array([self.psi_v, self.gamma_v, self.dz_v_m, self.d_v_m, self.age_s, g.circulation(),
                         np.pi / 4 * g.span, np.deg2rad(g.sweep_deg)])

    def field(self, altitude: float, heading: float = 0.0) -> VortexPair:
        """The vortex pair in the earth frame of a follower starting at ``(0, 0, -altitude)``."""
        g = self.generator
        return VortexPair.from_generator(g.weight, g.span, g.speed, g.density, self.age_s, np.deg2rad(g.sweep_deg),
                                         g.load_factor, grow=self.ageing, d_V=self.d_v_m, Dz_V=self.dz_v_m,
                                         Psi_V=self.psi_v, gamma_V=self.gamma_v, start=(0.0, 0.0, -float(altitude)),
                                         heading=heading)

    def core_distances(self) -> tuple[float, float]:
        """Distances along the follower's initial path (m) from its CG at ``t = 0`` to the points
        where the path crosses the ground tracks of the two cores (first, second)."""
        s = abs(np.sin(self.psi_v))
        half = 0.5 * np.pi / 4 * self.generator.span / s
        centre = self.d_v_m / s
        return centre - half, centre + half

    def duration(self, speed: float, aft: float, half_span: float) -> float:
        """Default simulated time (s): from the start until the last point of the aircraft (``aft``
        m behind the CG, ``half_span`` m to the side) has passed the second core, plus
        :data:`SETTLE_TIME`. A point at lateral offset ``y`` crosses a core line ``|y| |cot Psi_V|``
        later along the path than a point on the path."""
        cot = abs(np.cos(self.psi_v) / np.sin(self.psi_v))
        return (self.core_distances()[1] + aft + half_span * cot) / speed + SETTLE_TIME

    def with_(self, **changes) -> "EncounterCase":
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return {"key": self.key, "name": self.name, "autopilot": self.autopilot, "psi_v_deg": self.psi_v_deg,
                "gamma_v_deg": self.gamma_v_deg, "dz_v_m": self.dz_v_m, "d_v_m": self.d_v_m, "age_s": self.age_s,
                "ageing": self.ageing, "generator": dataclasses.asdict(self.generator)}


def symbolic_pair(p, altitude: float, ageing: bool = False) -> VortexPair:
    """The vortex pair with its parameters as CasADi symbols ``p`` (order of
    :meth:`EncounterCase.parameters`): one graph for every case of a sweep."""
    from ..flight.disturbance_fields import KloidtCore

    psi, gam, dz, dv, age, gamma0, spacing, sweep = (p[i] for i in range(8))
    return VortexPair.encounter(gamma0, spacing, KloidtCore(age, sweep, grow=ageing), d_V=dv, Dz_V=dz,
                                Psi_V=psi, gamma_V=gam, start=(0.0, 0.0, -float(altitude)))


N_PARAMETERS = 8


class CaseSet:
    """An ordered set of :class:`EncounterCase` with unique names."""

    def __init__(self, cases: Iterable[EncounterCase]) -> None:
        self.cases: list[EncounterCase] = list(cases)
        names = [c.name for c in self.cases]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"case set: duplicate cases {', '.join(dup)}")
        if len({c.ageing for c in self.cases}) > 1:
            raise ValueError("case set: fixed-age and ageing cases mixed (one field graph per sweep)")

    @classmethod
    def product(cls, psi_v: Sequence[float] = DEFAULT_PSI_V, gamma_v: Sequence[float] = DEFAULT_GAMMA_V,
                dz_v: Sequence[float] = DEFAULT_DZ_V, d_v: Sequence[float] = (DEFAULT_DISTANCE,),
                age: Sequence[float] = (DEFAULT_AGE,), autopilot: Sequence[bool] = (False,),
                generator: GeneratorData | str = "a380_approach", ageing: bool = False) -> "CaseSet":
        """Cartesian product (autopilot outermost, then ``d_V``, age, ``Psi_V``, ``gamma_V``, ``Dz_V``)."""
        gen = GENERATORS[generator] if isinstance(generator, str) else generator
        return cls(EncounterCase(p, g, z, d, a, bool(ap), ageing, gen)
                   for ap, d, a, p, g, z in itertools.product(autopilot, d_v, age, psi_v, gamma_v, dz_v))

    @classmethod
    def default(cls, autopilot: Sequence[bool] = (False,)) -> "CaseSet":
        """The 63 encounters of table 5.2 with the appendix D offsets (``Dz_V = -10/0/10 m``)."""
        return cls.product(autopilot=autopilot)

    def __iter__(self) -> Iterator[EncounterCase]:
        return iter(self.cases)

    def __len__(self) -> int:
        return len(self.cases)

    def __getitem__(self, i: int) -> EncounterCase:
        return self.cases[i]

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.cases]

    def subset(self, names: Iterable[str]) -> "CaseSet":
        want = set(names)
        return CaseSet(c for c in self.cases if c.name in want)


__all__ = ["CaseSet", "EncounterCase", "GeneratorData", "GENERATORS", "case_key", "symbolic_pair", "DEFAULT_PSI_V",
           "DEFAULT_GAMMA_V", "DEFAULT_DZ_V", "DEFAULT_DISTANCE", "DEFAULT_AGE", "N_PARAMETERS"]
