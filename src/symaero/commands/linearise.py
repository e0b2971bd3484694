"""``symaero linearise``: exact linearisation of the integral model at a trim point."""

from __future__ import annotations

import argparse
import dataclasses

from .common import ArgumentError, add_model_argument, load, output_file, print_json
from .integral_options import add_flight_point_arguments, build_and_trim_cases, case_path


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("linearise", help="exact linearisation at a trim point (named state space, classified modes)",
                       description="Trim, then linearise the integral model by its exact jacobians; writes "
                                   "A B C D and the signal names to an .npz file.")
    add_model_argument(p)
    add_flight_point_arguments(p)
    p.add_argument("--route", choices=("jacobian", "symbolic", "modal"), default="jacobian",
                   help="small-disturbance route of seed 3.6 (symbolic and modal need --structure rigid)")
    p.add_argument("--out", metavar="FILE.npz", required=True, type=output_file(".npz"), help="output file (A B C D state_names input_names output_names)")
    p.add_argument("--parameters", action="store_true",
                   help="also the exact jacobians with respect to the graph parameters p (dT_isa, cd0): Bp = "
                        "d xdot/d p and Dp = d y/d p in the .npz, with parameter_names and parameter_values")
    p.add_argument("--json", action="store_true", help="print the classified eigenvalues as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    model = load(args)
    if args.route != "jacobian" and (args.structure or (model.extra.get("integral") or {}).get("structure", "flexible")) != "rigid":
        raise ArgumentError(f"--route {args.route}: the symbolic small-disturbance forms are those of the rigid "
                            "equations of motion; use --structure rigid (or --route jacobian)")
    several = args.mass_case == "all"
    results = {}
    for name, point in build_and_trim_cases(model, args, quiet=args.json):
        results[name] = _linearise_one(model, args, point, case_path(args.out, name, several), name)
    if args.json:
        print_json({k: v for k, v in results.items()} if several else next(iter(results.values())))
    return 0


def _linearise_one(model, args: argparse.Namespace, point, out: str, case: str) -> list:
    import numpy as np

    from ..flight.trim import linearise
    from ..integral.linearise import linearise_integral, parameter_jacobians
    from ..outputs import savez_atomic

    if args.route == "jacobian":
        lin = linearise_integral(point)
    else:
        # rigid aircraft, quasi-steady aerodynamics: the 12-state system of seed 3.5/3.6
        view = point.model.equilibrium_view()
        tr = point.trim
        small = dataclasses.replace(tr, x=tr.x[: view.state.size])
        lin = linearise(view, small, name=model.name, route=args.route)
    if hasattr(lin, "state_names"):  # the integral model's: arrays, no python-control import
        A, B, C, D, states, inputs, outputs = (lin.A, lin.B, lin.C, lin.D, lin.state_names, lin.input_names,
                                               lin.output_names)
    else:
        sys_ = lin.system
        A, B, C, D, states, inputs, outputs = (sys_.A, sys_.B, sys_.C, sys_.D, sys_.state_labels, sys_.input_labels,
                                               sys_.output_labels)
    arrays = dict(A=np.asarray(A), B=np.asarray(B), C=np.asarray(C), D=np.asarray(D), state_names=np.array(states),
                  input_names=np.array(inputs), output_names=np.array(outputs))
    if hasattr(lin, "B_w"):  # disturbance inputs: panel normalwash and its rate, uniform-gust delays
        xs = point.model.surface_points()[:, 0]
        arrays.update(B_w=lin.B_w, D_w=lin.D_w, disturbance_names=np.array(lin.disturbance_names),
                      gust_delays=(xs - xs.min()) / float(point.trim.speed),
                      gust_directions=np.asarray(point.model.surface_normals(), float)[:, 2])
    if args.parameters:
        Bp, Dp = (lin.B_p, lin.D_p) if hasattr(lin, "B_p") else parameter_jacobians(point)
        m = point.model
        arrays.update(Bp=Bp, Dp=Dp, parameter_names=np.array(m.parameters.names),
                      parameter_values=np.asarray(m.parameter_defaults, float))
    savez_atomic(out, **arrays)
    modes = [m.to_dict() for m in lin.modes if m.group != "lag"]
    lags = [m for m in lin.modes if m.group == "lag"]
    if args.json:
        return [m.to_dict() for m in lin.modes]
    print(f"linear model of {model.name}{f' ({case})' if case else ''} at V = {point.trim.speed:.2f} m/s, "
          f"h = {point.trim.altitude:.0f} m: {len(states)} states, {len(inputs)} inputs, {len(outputs)} outputs -> {out}")
    print(f"{'mode':<22} {'real [1/s]':>12} {'imag [rad/s]':>13} {'f [Hz]':>9} {'damping':>8}")
    for m in modes:
        print(f"{m['name']:<22} {m['real']:12.5f} {m['imag']:13.5f} {m['frequency_hz']:9.4f} {m['damping']:8.4f}")
    if lags:
        worst = max(lags, key=lambda m: m.eigenvalue.real)
        print(f"{len(lags)} aerodynamic lag modes, slowest decay {worst.eigenvalue.real:.3f} 1/s")
    return [m.to_dict() for m in lin.modes]
