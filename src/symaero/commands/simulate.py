"""``symaero simulate``: time simulation of the integral model from a trim point."""

from __future__ import annotations

import argparse
import sys
import time

from ..choices import SIMULATION_INPUTS as INPUTS
from ..choices import SIMULATION_METHODS as METHODS
from .common import (ArgumentError, add_model_argument, finite_float, load, output_file, output_folder,
                     parse_floats, print_json)
from .integral_options import add_flight_point_arguments, build_and_trim_cases, case_path, case_report
from .trim import trim_report


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("simulate", help="time simulation of the integral model (doublets, 1-cos gust, wake vortex encounter) with loads",
                       description="Trim, then integrate the integral model under an input case; monitor-"
                                   "station loads by force summation are among the outputs.")
    add_model_argument(p)
    add_flight_point_arguments(p)
    p.add_argument("--input", choices=INPUTS, required=True, help="input case")
    p.add_argument("--duration", type=finite_float, required=True, metavar="S", help="simulated time, s")
    p.add_argument("--amplitude", type=finite_float, default=None, metavar="A",
                   help="deflection amplitude, deg (doublets; default 2) or gust velocity U, m/s (default 10)")
    p.add_argument("--period", type=finite_float, default=2.0, metavar="S", help="doublet period, s")
    p.add_argument("--gradient", type=finite_float, default=50.0, metavar="H", help="1-cos gust gradient distance H, m")
    p.add_argument("--cs25", action="store_true",
                   help="gust-1cos amplitude = the CS-25.341 design gust U_ds = U_ref F_g (H/107)^(1/6) (true airspeed "
                        "at the altitude; F_g from --fg, else the model's [loads] table)")
    p.add_argument("--fg", type=finite_float, default=None, metavar="F", help="flight-profile alleviation factor F_g for --cs25")
    g = p.add_argument_group("wake vortex encounter (--input wake-vortex; seed 5.1-5.5)")
    g.add_argument("--psi-v", type=finite_float, default=90.0, metavar="DEG",
                   help="azimuth Psi_V of the vortex pair relative to the flight path (90: symmetric crossing)")
    g.add_argument("--gamma-v", type=finite_float, default=0.0, metavar="DEG", help="elevation gamma_V of the vortex pair")
    g.add_argument("--dz-v", type=finite_float, default=0.0, metavar="M",
                   help="vertical offset Dz_V of the wake from the flight path, m (positive: wake below)")
    g.add_argument("--distance", type=finite_float, default=250.0, metavar="M",
                   help="lateral distance d_V of the CG from the wake's ground track at t = 0, m (seed 5.5: 250)")
    g.add_argument("--ageing", action="store_true", help="the cores keep ageing during the crossing (default: fixed age)")
    g.add_argument("--age", type=finite_float, default=120.0, metavar="S", help="wake age (lead time of the generator), s")
    g.add_argument("--generator", default="386,79.8,75", metavar="T,B,V",
                   help="generator mass (t), span (m) and speed (m/s) (default: A380 class on approach)")
    p.add_argument("--history", metavar="FILE.csv", default=None,
                   help="--input control-history: CSV 't,<control>,...' of deflection increments from the trim, deg "
                        "(linear between rows, held after the last; symaero worst-case --over rudder --out DIR "
                        "writes DIR/rudder_history.csv)")
    p.add_argument("--dt", type=finite_float, default=0.02, metavar="S", help="output step, s")
    p.add_argument("--method", choices=METHODS, default="ros34pw2",
                   help="integrator: ros34pw2 (default: Rosenbrock-W of order 3 on the partitioned model - lag "
                        "system in sparse/dense linear algebra - with the complete trim jacobian; step 2H/V/20 "
                        "for a gust, at most 0.05 s, 0.01 s for doublets), ros2 (partitioned, 4 steps per output "
                        "step), rosenbrock (the one-piece ROS2 on the whole graph, slow with the full wake) or "
                        "cvodes (adaptive BDF, the reference; slowest)")
    p.add_argument("--out", metavar="FILE.nc", type=output_file(".nc"),
                   help="write time histories to a netCDF file (written atomically: an interrupt leaves the old "
                        "file or the complete new one)")
    p.add_argument("--plot", metavar="FOLDER", type=output_folder,
                   help="write rigid_body.png and monitor_loads.png to this folder (created if needed)")
    p.add_argument("--json", action="store_true", help="print a JSON summary (peak loads and responses)")
    return p


def encounter_from_args(args: argparse.Namespace, speed: float):
    """The :class:`~symaero.integral.encounter.WakeEncounter` of the command line."""
    import numpy as np

    from ..integral.encounter import G0, Generator, WakeEncounter

    vals = parse_floats(args.generator, "--generator")
    if len(vals) != 3:
        raise ArgumentError(f"--generator {args.generator}: expected three numbers T,B,V (mass t, span m, speed m/s)")
    mass, span, vgen = vals
    if min(mass, span, vgen) <= 0:
        raise ArgumentError(f"--generator {args.generator}: mass, span and speed must be positive")
    try:
        enc = WakeEncounter(Generator(weight=mass * 1e3 * G0, span=span, speed=vgen), age=args.age, d_V=args.distance,
                            ageing=args.ageing,
                            Dz_V=args.dz_v, Psi_V=np.deg2rad(args.psi_v), gamma_V=np.deg2rad(args.gamma_v))
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    need = enc.suggested_duration(speed, 0.0)
    if args.duration < enc.crossing_time(speed):
        raise ArgumentError(f"--duration {args.duration:g} s ends before the aircraft reaches the wake "
                            f"({enc.crossing_time(speed):.1f} s at {speed:g} m/s; about {need:.1f} s pass it)")
    return enc


def cs25_amplitude(model, args: argparse.Namespace) -> dict | None:
    """The CS-25.341 design gust of ``--cs25`` (checked before any heavy work), or None.

    F_g: ``--fg``, else the model's ``[loads]`` table (CS-25.341(a)(6)); neither is an error (the
    JSON says which, ``F_g_source``) - one rule with ``symaero worst-case``
    (:func:`symaero.flight.cs25.alleviation_factor_for`)."""
    from ..flight.cs25 import GRADIENT_RANGE, alleviation_factor_for, design_gust_velocity, reference_gust_velocity_eas

    if not args.cs25:
        if args.fg is not None:
            raise ArgumentError("--fg needs --cs25")
        return None
    if args.input != "gust-1cos":
        raise ArgumentError("--cs25 applies to --input gust-1cos")
    if args.amplitude is not None:
        raise ArgumentError("give either --amplitude or --cs25")
    if not GRADIENT_RANGE[0] <= args.gradient <= GRADIENT_RANGE[1]:
        raise ArgumentError(f"--gradient {args.gradient:g}: CS-25.341 gust gradients run from {GRADIENT_RANGE[0]:g} "
                            f"to {GRADIENT_RANGE[1]:g} m")
    if args.fg is not None and not 0.0 < args.fg <= 1.0:
        raise ArgumentError(f"--fg {args.fg:g}: F_g must lie in (0, 1]")
    try:
        F_g, source = alleviation_factor_for(model.extra.get("loads"), args.altitude, args.fg)
        u = design_gust_velocity(args.gradient, args.altitude, F_g)
    except ValueError as exc:
        raise ArgumentError(f"--cs25: {exc}") from None
    return {"U_ds": u, "U_ref_eas": reference_gust_velocity_eas(args.altitude), "F_g": F_g, "F_g_source": source,
            "gradient": args.gradient}


def _history(args: argparse.Namespace):
    """The ``--history`` table (read and checked before the model is built), or None."""
    if args.input != "control-history":
        if args.history is not None:
            raise ArgumentError("--history applies to --input control-history")
        return None
    if args.history is None:
        raise ArgumentError("--input control-history needs --history FILE.csv")
    from ..data_files import DataFileError
    from ..integral.control_history import ControlHistory

    try:
        return ControlHistory.read_csv(args.history)
    except DataFileError as exc:
        raise ArgumentError(f"--history {exc}") from None


def run(args: argparse.Namespace) -> int:
    if args.cs25 and (args.input != "gust-1cos" or args.amplitude is not None):
        raise ArgumentError("--cs25 sets the amplitude of --input gust-1cos (not with --amplitude)")
    if args.duration <= 0 or args.dt <= 0 or args.duration / args.dt > 200000:
        raise ArgumentError("--duration and --dt must be positive (and give at most 200000 output steps)")
    args.control_history = _history(args)
    model = load(args)
    cs25 = cs25_amplitude(model, args)
    several = args.mass_case == "all"
    summaries = {}
    for name, point in build_and_trim_cases(model, args, quiet=args.json):
        summaries[name] = _simulate_one(model, args, point, name, several, cs25)
    if args.json:
        print_json({"mass_cases": summaries} if several else next(iter(summaries.values())))
    return 0


def _simulate_one(model, args: argparse.Namespace, point, case: str, several: bool, cs25: dict | None) -> dict:
    from ..integral.simulate import plot_simulation, simulate, write_netcdf

    out_file, plot_dir = case_path(args.out, case, several), case_path(args.plot, case, several)
    amp = args.amplitude if args.amplitude is not None else (10.0 if args.input == "gust-1cos" else 2.0)
    if cs25 is not None:
        amp = cs25["U_ds"]
    amp_out = None if args.input == "control-history" else amp  # a history has no amplitude
    say = (lambda msg: None) if args.json else (lambda msg: print(f"[symaero] {msg}", file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    encounter = None
    if args.input == "wake-vortex":
        encounter = encounter_from_args(args, point.trim.speed)
    if args.control_history is not None:
        from ..data_files import DataFileError

        try:
            args.control_history.check_controls(point.model.control_names)
        except DataFileError as exc:
            raise ArgumentError(f"--history {exc}") from None
    try:
        sim = simulate(point, args.input, args.duration, args.dt, amp, args.period, args.gradient, progress=say,
                       method=args.method, encounter=encounter, history=args.control_history)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    wall = time.perf_counter() - t0
    opts = point.model.options
    context = {"model": model.name, "speed": float(point.trim.speed), "altitude": float(point.trim.altitude),
               "input": args.input, "amplitude": amp_out, "structure": opts.structure, "aerodynamics": opts.aerodynamics,
               "integration": opts.integration}
    if case:
        context["mass_case"] = case
    if args.input == "gust-1cos":
        context["gradient"] = args.gradient
    elif args.input.endswith("-doublet"):
        context["period"] = args.period
    elif args.control_history is not None:
        context["history"] = args.history
    elif encounter is not None:
        context["encounter"] = (f"d_V = {args.distance:g} m, Psi_V = {args.psi_v:g} deg, age {args.age:g} s")
    if out_file:
        write_netcdf(sim, out_file, {k: v for k, v in context.items() if k != "encounter" and v is not None})
    plots = plot_simulation(sim, plot_dir, context) if plot_dir else []
    inc = sim.y - sim.y[0]
    peaks = {n: {"min": float(inc[:, i].min()), "max": float(inc[:, i].max())}
             for i, n in enumerate(sim.output_names) if n not in ("V",)}
    summary = {"input": args.input, "amplitude": amp_out, "duration": args.duration, "steps": int(sim.t.size),
               "wall_seconds": wall, "realtime_factor": args.duration / wall, "states": len(sim.state_names),
               "incremental_peaks": peaks}
    if encounter is not None:
        summary["encounter"] = encounter.describe()
    if cs25 is not None:
        summary["cs25"] = cs25
    tr = trim_report(point)
    summary["trim"] = {k: tr[k] for k in ("alpha_deg", "theta_deg", "controls", "thrust_total", "lift", "weight",
                                          "mass", "cg", "converged")}
    summary["trim"]["mach"] = point.model.mach
    summary["trim_loads"] = tr["monitor_loads"]
    summary["trim_outputs"] = dict(zip(sim.output_names, (float(v) for v in sim.y[0])))
    summary.update(case_report(case, point))
    if args.json:
        return summary
    if case:
        print(f"mass case {case}: {point.model.modal.total_mass / 1000:.1f} t")
    print(f"simulated {args.duration:g} s of '{args.input}' in {wall:.1f} s ({args.duration / wall:.1f}x real time), "
          f"{len(sim.state_names)} states")
    for n, scale, unit in (("alpha", 180.0 / 3.141592653589793, " deg"), ("n_z", 1.0, ""), ("CL", 1.0, "")):
        i = sim.output_names.index(n)
        print(f"  {n:8s} increment {scale * inc[:, i].min(): .4g} ... {scale * inc[:, i].max(): .4g}{unit}")
    big = sorted([(max(abs(p["min"]), abs(p["max"])), n) for n, p in peaks.items() if n.endswith("_My")], reverse=True)[:5]
    for v, n in big:
        print(f"  {n:22s} peak incremental {v / 1e3:.1f} kN m")
    if out_file:
        print(f"time histories written to {out_file}")
    for f in plots:
        print(f"plot written to {f}")
    return summary
