"""Command-line options shared by the integral-model commands (trim, linearise, simulate)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..choices import INCREMENTAL_MODELS, INTEGRATIONS
from ..model import Model
from .common import ArgumentError, finite_float, parse_assignments

if TYPE_CHECKING:  # pragma: no cover
    from ..integral.linearise import IntegralTrim

MANEUVERS = ("level", "climb", "pull-up", "turn")


def add_flight_point_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--speed", type=finite_float, default=None, metavar="V", help="true airspeed, m/s (default [flight].speed)")
    p.add_argument("--altitude", type=finite_float, default=0.0, metavar="H", help="altitude, m (ISA)")
    p.add_argument("--mach", type=finite_float, default=None, metavar="M",
                   help="Mach number of the aerodynamics (Prandtl-Glauert; a build constant), separate from the "
                        "speed (default: speed / speed of sound at the altitude)")
    p.add_argument("--gamma", type=finite_float, default=0.0, metavar="DEG", help="flight-path angle, deg (climb > 0)")
    p.add_argument("--load-factor", type=finite_float, default=1.0, metavar="N", help="load factor of a pull-up or turn")
    p.add_argument("--maneuver", choices=MANEUVERS, default=None,
                   help="trim condition (default: level, climb if --gamma, pull-up if --load-factor)")
    p.add_argument("--structure", choices=("rigid", "quasi-flexible", "flexible"), default=None,
                   help="structural model (default [integral].structure)")
    p.add_argument("--aerodynamics", choices=("unsteady", "steady"), default=None,
                   help="UVLM lag states or their quasi-steady limit (default [integral].aerodynamics)")
    p.add_argument("--integration", choices=INTEGRATIONS, default=None,
                   help="model integration option of seed 4.2: rigid-database (4.2.1), residual-model (4.2.2), "
                        "incremental-gust (4.2.3) (default [integral].integration)")
    p.add_argument("--incremental-model", type=int, choices=sorted(INCREMENTAL_MODELS), default=None, metavar="N",
                   help="incremental aircraft model 1-4 of seed table 5.1 (1 rigid, 2 quasi-flexible, 3 flexible with "
                        "steady, 4 flexible with unsteady aerodynamics; integration 4.2.3); fixes --structure, "
                        "--aerodynamics and --integration")
    p.add_argument("--aero-database", default=None, metavar="FILE.npz",
                   help="quasi-steady loads from a tabulated database (symaero.aero.database format, with stall "
                        "and control tables) instead of the model's steady VLM unit solutions; 'none' for the VLM "
                        "(default [integral].aero_database)")
    p.add_argument("--bodies", action=argparse.BooleanOptionalAction, default=None,
                   help="body panels in the UVLM increments: fuselage unsteady and gust loads "
                        "(default [integral].bodies)")
    p.add_argument("--modes", type=int, default=None, metavar="N", help="elastic modes (default [integral].modes)")
    p.add_argument("--mass-case", default=None, metavar="NAME|all",
                   help="mass case of the model's [[mass_case]] tables, or 'all' (each case in turn; aerodynamics "
                        "built once); default: the model's own masses")
    p.add_argument("--param", action="append", default=None, metavar="NAME=VALUE",
                   help="graph parameter p (repeatable): dT_isa (K, ISA temperature deviation, default 0), cd0 "
                        "(zero-lift drag coefficient, default [integral].cd0)")
    p.add_argument("--no-cache", action="store_true",
                   help="build the integral model without reading or writing the build cache (SYMAERO_CACHE, "
                        "default the user cache folder, e.g. ~/.cache/symaero)")


def maneuver_of(args: argparse.Namespace) -> str:
    if args.maneuver:
        return args.maneuver
    if args.load_factor != 1.0:
        return "pull-up"
    return "climb" if args.gamma != 0.0 else "level"


def build_and_trim(model: Model, args: argparse.Namespace, quiet: bool = False) -> "IntegralTrim":
    """Build (or load) the integral model at the flight point of ``args`` and trim it (one mass
    case: ``--mass-case all`` needs :func:`build_and_trim_cases`)."""
    if getattr(args, "mass_case", None) == "all":
        raise ArgumentError("--mass-case all: this command runs one mass case")
    return build_and_trim_cases(model, args, quiet)[0][1]


def build_and_trim_cases(model: Model, args: argparse.Namespace, quiet: bool = False) -> "list[tuple[str, IntegralTrim]]":
    """``(mass case, trim point)`` of every mass case ``--mass-case`` selects (``""``: the model's
    own masses), the models from the build cache unless ``--no-cache``."""
    import numpy as np

    from ..integral.layouts import PARAMETER_LAYOUT
    from ..integral.linearise import trim_integral
    from ..integral.mass_cases import build_mass_cases, select_mass_cases
    from ..integral.model import IntegralOptions, with_parameters

    speed = model.flight.speed if args.speed is None else args.speed
    if not speed > 0:
        raise ArgumentError(f"--speed {speed}: must be positive")
    if not 0.0 <= args.altitude <= 20000.0:
        raise ArgumentError(f"--altitude {args.altitude}: ISA model covers 0 ... 20000 m here")
    mach = getattr(args, "mach", None)
    if mach is not None and not 0.0 <= mach < 0.95:
        raise ArgumentError(f"--mach {mach}: subsonic linear theory only (0 <= Mach < 0.95)")
    if args.modes is not None and args.modes < 1:
        raise ArgumentError("--modes must be at least 1")
    database = args.aero_database
    if database is not None and database.lower() == "none":
        database = ""
    elif database is not None and not Path(database).is_file():
        raise ArgumentError(f"--aero-database {database}: no such file")
    try:
        opts = IntegralOptions.from_model(model, structure=args.structure, aerodynamics=args.aerodynamics,
                                          integration=args.integration, modes=args.modes,
                                          incremental_model=args.incremental_model, aero_database=database,
                                          bodies=getattr(args, "bodies", None))
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    say = (lambda msg: None) if quiet else (lambda msg: print(f"[symaero] {msg}", file=sys.stderr, flush=True))
    params = parse_assignments(getattr(args, "param", None), "--param")
    unknown = set(params) - set(PARAMETER_LAYOUT.names)
    if unknown:
        raise ArgumentError(f"--param {', '.join(sorted(unknown))}: not a graph parameter "
                            f"(they are: {', '.join(PARAMETER_LAYOUT.names)})")
    cases = select_mass_cases(model, getattr(args, "mass_case", None))
    built = build_mass_cases(model, speed, args.altitude, opts, cases, mach=mach,
                             use_cache=not getattr(args, "no_cache", False), progress=say)
    man = maneuver_of(args)
    out = []
    for name, im in built:
        if params:
            im = with_parameters(im, params)
        try:
            out.append((name, trim_integral(im, man, np.deg2rad(args.gamma), args.load_factor)))
        except ValueError as exc:
            raise ArgumentError(f"trim: {exc}") from None
    return out


def case_path(path: str | None, case: str, several: bool) -> str | None:
    """``path`` of one mass case: unchanged for a single case, ``<stem>_<case><suffix>`` (a
    folder: ``<path>/<case>``) when ``--mass-case all`` runs several."""
    if path is None or not several:
        return path
    p = Path(path)
    return str(p.with_name(f"{p.stem}_{case}{p.suffix}")) if p.suffix else str(p / case)


def case_report(name: str, point: "IntegralTrim") -> dict:
    """Keys every integral command adds to its report: mass case, graph parameters, cache use."""
    m = point.model
    return {"mass_case": name or None,
            "parameters": {k: float(v) for k, v in zip(m.parameters.names, m.parameter_defaults)},
            "build": {"cache": getattr(m, "cache_status", "off"), "seconds": float(getattr(m, "build_seconds", 0.0))}}
