"""``symaero trim``: trim of the integral aircraft model with IPOPT."""

from __future__ import annotations

import argparse

from .common import add_model_argument, load, output_file, print_json
from .integral_options import add_flight_point_arguments, build_and_trim_cases, case_path, case_report


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("trim", help="trim the integral aircraft model (level, climb, pull-up, turn)",
                       description="Trim with IPOPT: rigid-body accelerations zero, elastic deformation in static "
                                   "equilibrium, UVLM lag states zero; speed, altitude and maneuver fixed.")
    add_model_argument(p)
    add_flight_point_arguments(p)
    p.add_argument("--save", metavar="FILE.casadi", type=output_file(".casadi"),
                   help="also save the integral model's graph (casadi.Function.save; signal names in "
                        "FILE.casadi.names.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    return p


def validity_warnings(point) -> list[str]:
    """Where the trim leaves the range in which the model's quasi-steady data are valid.

    * alpha beyond the first stall break (``alpha_1``, stall onset) of the aero database, or,
      with the VLM unit solutions (no stall), beyond ``[integral].alpha_max``;
    * a control deflection beyond its ``[[surface.control]] travel``.
    """
    import math

    m = point.model
    tr = point.trim
    alpha = math.degrees(tr.alpha)
    out: list[str] = []
    db = getattr(getattr(m, "qs", None), "database", None)
    breaks = [] if db is None else [math.degrees(float(b)) for b in db.alpha_breaks]
    if db is None and getattr(m, "qs", None) is None and getattr(getattr(m, "options", None), "aero_database", ""):
        # a model from the build cache keeps no quasi-steady object: the breaks from the database
        # file itself (its hash is part of the cache key)
        import numpy as np

        with np.load(m.options.aero_database, allow_pickle=False) as z:
            breaks = [math.degrees(float(b)) for b in np.atleast_1d(z["alpha_breaks"])]
        db = True
    if db is not None and breaks:
        if alpha > breaks[0]:
            out.append(f"alpha {alpha:.2f} deg is beyond the aero database's stall onset alpha_1 = {breaks[0]:.2f} deg"
                       + (f" (maximum lift at alpha_s = {breaks[1]:.2f} deg)" if len(breaks) > 1 else ""))
    elif db is None:
        alpha_max = float((m.model.extra.get("integral") or {}).get("alpha_max", 12.0))
        if abs(alpha) > alpha_max:
            out.append(f"alpha {alpha:.2f} deg is beyond [integral].alpha_max = {alpha_max:g} deg: the steady VLM "
                       "unit solutions have no stall (give an aero_database with stall breaks)")
    limits = {c.name: c.travel for s in m.model.surfaces for c in s.controls if c.travel is not None}
    for name, value in tr.controls.items():
        lim = limits.get(name)
        deg = math.degrees(value)
        if lim is not None and not lim[0] <= deg <= lim[1]:
            out.append(f"control {name} {deg:.2f} deg is beyond its travel [{lim[0]:g}, {lim[1]:g}] deg")
    return out


def trim_report(point) -> dict:
    d = point.trim.to_dict()
    d["warnings"] = validity_warnings(point)
    out = point.outputs()
    m = point.model
    d["structure"] = m.options.structure
    d["wake_states"] = m.wake_reduction
    d["mass"] = m.modal.total_mass
    d["cg"] = m.cg.tolist()
    if m.nE and m.options.structure == "flexible":
        d["eta"] = {n: float(v) for n, v in zip(m.state.block("eta").elements, point.trim.x[m.state["eta"]])}
    d["monitor_loads"] = {k: v for k, v in out.items() if any(k.startswith(s.name + "_") for s in m.stations)}
    return d


def run(args: argparse.Namespace) -> int:
    import sys

    model = load(args)
    points = build_and_trim_cases(model, args, quiet=args.json)
    several = args.mass_case == "all"
    reports = {}
    for name, point in points:
        if args.save:
            point.model.save(case_path(args.save, name, several))
        reports[name] = d = trim_report(point)
        d.update(case_report(name, point))
        for w in d["warnings"]:
            print(f"symaero trim: warning: {w}", file=sys.stderr)
        if not args.json:
            _print_trim(model, d)
    if args.json:
        print_json({"mass_cases": reports} if several else reports[points[0][0]])
    return 0


def _print_trim(model, d: dict) -> None:
    if d.get("mass_case"):
        print(f"mass case {d['mass_case']}: {d['mass'] / 1000:.1f} t")
    print(f"trim of {model.name}: {d['maneuver']}, V = {d['speed']:.2f} m/s, h = {d['altitude']:.0f} m, "
          f"structure {d['structure']}")
    print(f"converged {d['converged']} after {d['iterations']} iterations, residual {d['residual']:.2e}")
    print(f"alpha = {d['alpha_deg']:.4f} deg, theta = {d['theta_deg']:.4f} deg, gamma = {d['gamma_deg']:.3f} deg, "
          f"phi = {d['phi_deg']:.3f} deg")
    print("controls: " + ", ".join(f"{k} = {v:.4f} deg" for k, v in d["controls"].items()))
    print(f"thrust: {d['thrust_total'] / 1000:.2f} kN in all (" + ", ".join(f"{k} {v / 1000:.2f}" for k, v in d["thrust"].items()) + ")")
    print(f"lift {d['lift'] / 1000:.1f} kN, drag {d['drag'] / 1000:.1f} kN, weight {d['weight'] / 1000:.1f} kN")
    roots = {k: v for k, v in d["monitor_loads"].items() if k.split("_")[1] in ("y2p79", "y1p16", "z1p85")}
    if roots:
        print("root loads (local axes, N and N m): " + ", ".join(f"{k} {v:.4g}" for k, v in roots.items()
                                                              if k.endswith(("Fz", "My", "Mx", "Fy"))))
