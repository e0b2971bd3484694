"""``symaero worst-case``: worst-case load searches by optimisation through the symbolic model.

``--over encounter`` (wake vortex geometry), ``gust`` (tuned 1-cos gust with the matched-filter bound) or
``rudder`` (optimal rudder history); gradient-based with exact discrete sensitivities
(:mod:`symaero.integral.worst_case`, :mod:`symaero.integral.worst_case_searches`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from ..outputs import check_output_folder, savefig_atomic, write_atomic, write_text_atomic
from .common import ArgumentError, add_model_argument, finite_float, load, print_json, to_jsonable
from .integral_options import add_flight_point_arguments, build_and_trim

OVER = ("encounter", "gust", "rudder")
#: default rudder limits when the command line gives none (the trim's control limit; a transport's
#: rudder rate at low speed)
RUDDER_TRAVEL_DEG = 30.0
RUDDER_RATE_DEG_S = 40.0


def _range(text: str | None, what: str, default: tuple[float, float]) -> tuple[float, float]:
    if text is None:
        return default
    lo, sep, hi = text.partition(":")
    try:
        a, b = float(lo), float(hi if sep else lo)
    except ValueError:
        raise ArgumentError(f"{what} {text}: expected LO:HI (numbers)") from None
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise ArgumentError(f"{what} {text}: expected finite LO <= HI")
    return a, b


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("worst-case", help="worst-case load searches by optimisation (encounter, gust, rudder)",
                       description="Gradient-based worst-case searches through the integral model with exact "
                                   "discrete-trajectory sensitivities: wake vortex encounter geometry, tuned 1-cos "
                                   "gust (with the matched-filter bound), optimal rudder history.")
    add_model_argument(p)
    add_flight_point_arguments(p)
    p.add_argument("--load", required=True, metavar="OUTPUT", help="output to maximise, e.g. wing_y2p79_My")
    p.add_argument("--sense", choices=("max", "min", "abs"), default="max",
                   help="maximum, minimum or largest magnitude of the total load (trim + increment)")
    p.add_argument("--over", choices=OVER, required=True, help="what the search varies")
    p.add_argument("--starts", type=int, default=None, metavar="N",
                   help="local searches from the N best points of a forward-only start design (encounter: the "
                        "3 x 3 x 5 grid in Psi_V, gamma_V, Dz_V and Psi_V every 10 deg at its 4 best (gamma_V, Dz_V) "
                        "pairs, an L9 orthogonal array for 4 parameters; more starts while budget is left; gust: a "
                        "scan of max(5, 2N + 1) gradients; default 2)")
    p.add_argument("--out", metavar="DIR", help="folder for the search history, the worst case's time histories "
                                                "(netCDF) and plots")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--no-check", action="store_true", help="skip the central-difference gradient check")
    g = p.add_argument_group("encounter (seed 5.5 geometry; LO:HI ranges are searched, a single value is fixed)")
    g.add_argument("--psi-v", default="30:90", metavar="LO:HI", help="azimuth Psi_V, deg (default 30:90)")
    g.add_argument("--gamma-v", default="-5:5", metavar="LO:HI", help="elevation gamma_V, deg (default -5:5)")
    g.add_argument("--dz-v", default="-10:10", metavar="LO:HI", help="vertical offset Dz_V, m (default -10:10)")
    g.add_argument("--distance", default="250", metavar="M", help="lateral distance d_V at t = 0, m (default 250; LO:HI to search)")
    g.add_argument("--age", default="120", metavar="S", help="wake age, s (default 120; LO:HI to search)")
    g.add_argument("--autopilot", choices=("off", "on"), default="off",
                   help="the LQR autopilot of symaero envelope (seed 5.4) as a state feedback in the search's graph "
                        "(ideal actuators: no delay, rate or travel limit)")
    g = p.add_argument_group("gust (CS-25.341 1-cos)")
    g.add_argument("--gradient", default=None, metavar="LO:HI", help="gust gradient H range, m (default 9:107)")
    a = g.add_mutually_exclusive_group()
    a.add_argument("--amplitude", type=finite_float, default=None, metavar="U", help="fixed gust amplitude U, m/s TAS")
    a.add_argument("--cs25", action="store_true", help="design gust U_ds = U_ref F_g (H/107)^(1/6) (default)")
    g.add_argument("--fg", type=finite_float, default=None, metavar="F",
                   help="flight-profile alleviation factor F_g (default: from [loads] Z_mo, MLW, MTOW, MZFW; one of the two is needed)")
    g = p.add_argument_group("rudder (optimal control)")
    g.add_argument("--duration", type=finite_float, default=6.5, metavar="S", help="input duration, s (default 6.5)")
    g.add_argument("--rudder-travel", type=finite_float, default=None, metavar="DEG",
                   help=f"rudder travel limit, deg (default: the model's [[control]] rudder travel, else {RUDDER_TRAVEL_DEG:g})")
    g.add_argument("--rudder-rate", type=finite_float, default=None, metavar="DEG/S",
                   help=f"rudder rate limit, deg/s (default: the model's [[control]] rudder rate, else {RUDDER_RATE_DEG_S:g})")
    g.add_argument("--nodes", type=int, default=13, metavar="N", help="control intervals (default 13)")
    g.add_argument("--nlp-step", type=finite_float, default=None, metavar="S",
                   help="largest integration step inside the NLP's intervals, s (default 0.02, the search's step; "
                        "coarser is faster, the re-simulation checks it)")
    return p


def flight_profile_factor(model, altitude: float, fg: float | None) -> tuple[float, str]:
    """``F_g`` of ``--fg`` or of the model's ``[loads]`` table (CS-25.341(a)(6)); neither: exit 2."""
    from ..flight.cs25 import alleviation_factor_for

    try:
        return alleviation_factor_for(model.extra.get("loads"), altitude, fg)
    except ValueError as exc:
        where = "--fg" if fg is not None else (model.path or model.name)
        raise ArgumentError(f"{where}: {exc}") from None


def _check_args(args) -> None:
    if args.starts is not None and args.starts < 1:
        raise ArgumentError("--starts must be at least 1")
    if args.over == "rudder":
        if not args.duration > 0:
            raise ArgumentError("--duration must be positive")
        if args.nodes < 2 or args.nodes > 200:
            raise ArgumentError("--nodes must be between 2 and 200")
        if args.nlp_step is not None and not 0 < args.nlp_step <= args.duration / args.nodes:
            raise ArgumentError("--nlp-step must be positive and at most --duration / --nodes")
        for k in ("rudder_travel", "rudder_rate"):
            v = getattr(args, k)
            if v is not None and not v > 0:
                raise ArgumentError(f"--{k.replace('_', '-')} must be positive")
    if args.over == "gust":
        lo, hi = _range(args.gradient, "--gradient", (9.0, 107.0))
        if lo <= 0:
            raise ArgumentError(f"--gradient {args.gradient}: H must be positive")
        if args.amplitude is not None and not args.amplitude > 0:
            raise ArgumentError("--amplitude must be positive")
        if args.fg is not None and not 0.0 < args.fg <= 1.0:
            raise ArgumentError(f"--fg {args.fg}: must lie in (0, 1]")
    if args.over == "encounter":
        _encounter_spec(args)


def _encounter_spec(args) -> dict[str, tuple[float, float]]:
    """Ranges (LO == HI: fixed) of the encounter parameters of the command line, checked."""

    spec = {"psi_v_deg": _range(args.psi_v, "--psi-v", (30, 90)), "gamma_v_deg": _range(args.gamma_v, "--gamma-v", (-5, 5)),
            "dz_v_m": _range(args.dz_v, "--dz-v", (-10, 10)), "d_v_m": _range(args.distance, "--distance", (250, 250)),
            "age_s": _range(args.age, "--age", (120, 120))}
    lo_psi, hi_psi = spec["psi_v_deg"]
    if min(abs(math.sin(math.radians(lo_psi))), abs(math.sin(math.radians(hi_psi)))) < math.sin(math.radians(5.0)) or lo_psi * hi_psi <= 0:
        raise ArgumentError(f"--psi-v {args.psi_v}: the wake must cross the flight path (5 <= |Psi_V| <= 175 deg, one sign)")
    if spec["d_v_m"][0] < 0:
        raise ArgumentError(f"--distance {args.distance}: must be >= 0")
    if spec["age_s"][0] <= 0:
        raise ArgumentError(f"--age {args.age}: must be positive")
    if not any(v[1] > v[0] for v in spec.values()):
        raise ArgumentError("no encounter parameter has a range LO:HI with LO < HI to search")
    return spec


def run(args: argparse.Namespace) -> int:
    import numpy as np

    _check_args(args)
    if args.out:
        check_output_folder(args.out)
    model = load(args)
    point = build_and_trim(model, args, quiet=args.json)
    if args.load not in point.model.outputs.names:
        near = [n for n in point.model.outputs.names if n.split("_")[0] == args.load.split("_")[0]][:6]
        raise ArgumentError(f"--load {args.load}: no such output" + (f" (e.g. {', '.join(near)})" if near else ""))
    say = (lambda msg: None) if args.json else (lambda msg: print(f"[worst-case] {msg}", file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    check = not args.no_check
    out: dict = {"load": args.load, "sense": args.sense, "over": args.over}
    try:
        if args.over == "encounter":
            res, sens, case_name = _encounter(args, point, check, say, out)
        elif args.over == "gust":
            res, sens, case_name = _gust(args, model, point, check, say, out)
        else:
            res, sens, case_name = _rudder(args, point, check, say, out)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    wall = time.perf_counter() - t0
    out["simulations"] = res.simulations
    # the check's own runs are not part of the search's `simulations`: counted on their own
    gc = res.extra.get("gradient_check")
    out["gradient_check"] = ({"max_rel_error": None, "simulations": 0.0} if gc is None else
                             {"max_rel_error": gc["max_rel_error"], "simulations": gc["simulations"],
                              "per_parameter": {res.names[i]: e for i, e in gc["per_parameter"].items()},
                              "stencils": {res.names[i]: k for i, k in gc["stencils"].items()},
                              "steps": gc["steps"], "method": gc["method"]})
    out["wall_seconds"] = wall
    out["cost"] = {"forward_runs": res.extra["n_forward"], "tangent_runs": res.extra["n_tangent"],
                   "tangent_cost_ratio": res.extra["tangent_cost_ratio"], "parameters": len(res.names),
                   "budget": res.extra.get("budget"), "aborted_runs": res.extra.get("aborted_runs", 0),
                   "screen_runs": res.extra.get("n_screen", 0), "screen_simulations": res.extra.get("screen_simulations", 0.0)}
    if args.out:
        _write_dir(Path(args.out), res, sens, case_name, out, model.name)
    if args.json:
        print_json(out)
        return 0
    w = out["worst"]
    print(f"worst {args.sense} of {args.load} over {args.over}: {w['value']:.6g} at t = {w['time']:.2f} s "
          f"(start {out['start']['value']:.6g}); {res.simulations:.1f} simulation equivalents, {wall:.1f} s")
    for k, v in w["parameters"].items():
        print(f"  {k:14s} {v: .5g}" if np.isscalar(v) else f"  {k}: {np.round(v, 3).tolist()}")
    if "bound" in out:
        print(f"  matched-filter bound {out['bound']['matched_filter']:.6g} (increment); gust tuning ratio "
              f"{out['bound']['tuning_ratio']:.3f}")
    return 0


def _params(names, p) -> dict:
    return {n: float(v) for n, v in zip(names, p)}


def _encounter(args, point, check, say, out):
    import numpy as np

    from ..integral.encounter import WakeEncounter
    from ..integral.parameterised import autopilot_gains, encounter_of
    from ..integral.worst_case_searches import ENCOUNTER_STARTS, search_encounter

    spec = _encounter_spec(args)
    bounds = {k: v for k, v in spec.items() if v[1] > v[0]}
    fixed = {k: v[0] for k, v in spec.items() if v[1] == v[0]}
    base = encounter_of(WakeEncounter(), list(fixed) + list(bounds),
                        np.array(list(fixed.values()) + [0.5 * (a + b) for a, b in bounds.values()]))
    K, ap = autopilot_gains(point) if args.autopilot == "on" else (None, {"kind": "none"})
    res, sens = search_encounter(point, args.load, args.sense, bounds, base, args.starts or ENCOUNTER_STARTS, K, check, say)
    allp = dict(res.extra["fixed"])
    allp.update(_params(res.names, res.worst_p))
    start = dict(res.extra["fixed"])
    start.update(_params(res.names, res.start_p))
    out["worst"] = {"value": res.worst_value, "parameters": allp, "case": res.extra["case"], "time": res.worst_time,
                    "increment": res.worst_value - res.extra["trim_value"]}
    out["start"] = {"value": res.start_value, "parameters": start}
    out["trim_value"] = res.extra["trim_value"]
    out["autopilot"] = {"mode": args.autopilot, **ap}
    out["searched"] = list(bounds)
    return res, sens, "wake-vortex"


def _gust(args, model, point, check, say, out):
    from ..integral.worst_case_searches import search_gust

    H = _range(args.gradient, "--gradient", (9.0, 107.0))
    F_g, src = (None, None)
    if args.amplitude is None:
        F_g, src = flight_profile_factor(model, point.trim.altitude, args.fg)
    res, sens = search_gust(point, args.load, args.sense, H, args.amplitude, F_g, args.starts or 2, check, say)
    ex = res.extra
    out["worst"] = {"value": res.worst_value, "parameters": {"gradient_m": float(res.worst_p[0]), "amplitude_mps": ex["amplitude"]},
                    "time": res.worst_time, "increment": res.worst_value - ex["trim_value"]}
    out["start"] = {"value": res.start_value, "parameters": {"gradient_m": float(res.start_p[0])}}
    out["bound"] = {"matched_filter": ex["bound"], "tuning_ratio": ex["tuning_ratio"], "tuned_increment": ex["tuned_increment"],
                    "bandwidth_rad_s": ex["bandwidth_rad_s"], "energy_m2_s": ex["energy"],
                    "meaning": "worst |increment| of the linearised model over gust inputs of the tuned gust's energy "
                               "limited to the 1-cos family's band"}
    out["amplitude"] = {"mode": "fixed" if args.amplitude is not None else "cs25", "F_g": F_g, "F_g_source": src}
    out["trim_value"] = ex["trim_value"]
    return res, sens, "gust-1cos"


def _rudder(args, point, check, say, out):
    from ..integral.worst_case_searches import search_rudder

    ctrl = next((c for s in point.model.model.surfaces for c in s.controls if c.name == "rudder"), None)
    # the model's limits: a symmetric travel inside [[control]] travel, its rate (0 there: unlimited)
    travel = args.rudder_travel if args.rudder_travel is not None else (
        min(-ctrl.travel[0], ctrl.travel[1]) if ctrl is not None and ctrl.travel is not None else RUDDER_TRAVEL_DEG)
    rate = args.rudder_rate if args.rudder_rate is not None else (
        ctrl.rate if ctrl is not None and ctrl.rate > 0 else RUDDER_RATE_DEG_S)
    if not (travel > 0 and rate > 0):
        raise ArgumentError(f"{point.model.model.name}: [[control]] rudder travel {ctrl.travel}: no symmetric travel "
                            "around zero; give --rudder-travel")
    if "rudder" not in point.model.control_names:
        raise ArgumentError("--over rudder: the model has no control named 'rudder'")
    from .common import requested_threads

    res, sens = search_rudder(point, args.load, args.sense, args.duration, travel, rate, args.nodes, check, say,
                              threads=requested_threads(getattr(args, "threads", None)), nlp_step=args.nlp_step)
    ex = res.extra
    out["worst"] = {"value": res.worst_value, "parameters": {"rudder_deg": res.worst_p.tolist(), "node_times_s": ex["node_times"][1:]},
                    "time": res.worst_time, "increment": res.worst_value - ex["trim_value"]}
    out["start"] = {"value": res.start_value, "parameters": {"rudder_deg": res.start_p.tolist()}}
    rs = ex["resimulation"]
    v_rs = {"max": rs["max"], "min": rs["min"], "abs": rs["max"] if abs(rs["max"]) >= abs(rs["min"]) else rs["min"]}[args.sense]
    inc = abs(res.worst_value - ex["trim_value"])
    out["resimulation"] = {"value": v_rs, "step_s": rs["step"], "rel_difference": abs(v_rs - res.worst_value) / max(inc, 1e-300),
                           "method": "production integrator (integrate_partitioned, ROS34PW2) at half the step"}
    out["limits"] = ex["limits"]
    out["best_standard_input"] = ex["best_standard"]
    out["standard_inputs"] = ex["standard_inputs"]
    if "nlp" in ex:
        out["nlp"] = ex["nlp"]
        out["model"] = {"reduction": f"NLP: rigid body and elastic modes as in the model, {ex['nlp']['lag_states']} "
                                     f"balanced lag states of {ex['nlp']['lag_states_full']}; value and re-simulation: the "
                                     "full integral model", "states": int(point.model.state.size),
                        "nlp_states": ex["nlp"]["states"]}
    else:
        out["model"] = {"reduction": "none: the full integral model as built (options above), single shooting "
                                     "with exact discrete sensitivities", "states": int(point.model.state.size)}
    out["trim_value"] = ex["trim_value"]
    return res, sens, "rudder-history"


def _write_dir(folder: Path, res, sens, case_name: str, summary: dict, model_name: str) -> None:
    """Search history (JSON), the worst case's time histories (netCDF, as ``simulate --out``) and plots."""
    import numpy as np

    from ..integral.simulate import write_netcdf

    folder.mkdir(parents=True, exist_ok=True)
    hist = [{"parameters": _params(res.names, e.p), "value": e.value, "time": e.time, "kind": e.kind, "cost": e.cost}
            for e in res.log]
    write_text_atomic(folder / "search_history.json", json.dumps(to_jsonable({"names": res.names, "evaluations": hist,
                                                                               "summary": summary}), indent=1))
    r = sens.run(res.worst_p, res.extra["duration"], res.extra["step"], tangent=False)
    sim = sens.simulation(r, case_name)
    write_atomic(folder / "worst_case.nc", lambda tmp: write_netcdf(sim, tmp, {"model": model_name, "input": case_name}))
    if case_name == "rudder-history":
        # the optimum as a control history for `symaero simulate --input control-history --history FILE`
        from ..integral.control_history import ControlHistory

        hist_tab = ControlHistory(np.asarray(res.extra["node_times"], float), ("rudder",),
                                  np.concatenate([[0.0], res.worst_p])[:, None])
        write_atomic(folder / "rudder_history.csv", hist_tab.write_csv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    v = np.array([e.value for e in res.log])
    spent = np.cumsum([e.cost for e in res.log])  # simulation equivalents after each run
    screen = np.array([e.kind == "screen" for e in res.log])
    ylabel, ys = _load_axis(summary["load"])
    if screen.any():
        ax.plot(spent[screen], ys * v[screen], "x", color="0.6", ms=4, label="screening (coarse step, ranking only)")
    ax.plot(spent[~screen], ys * v[~screen], ".", label="simulations")
    ax.step(spent[~screen], ys * _running_worst(v[~screen], summary["sense"]), "-", where="post", label="worst so far")
    ax.set_xlabel("simulation equivalents spent")
    ax.set_ylabel(ylabel)
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_title(f"worst-case search over {summary['over']}: peak of {summary['load']} ({summary['sense']})")
    ax.legend()
    fig.tight_layout()
    savefig_atomic(fig, folder / "search_history.png", dpi=110)
    plt.close(fig)
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axs[0].plot(sim.t, ys * sim.output(summary["load"]))
    axs[0].set_ylabel(ylabel)
    for n in ("alpha", "beta"):
        axs[1].plot(sim.t, np.rad2deg(sim.output(n)), label=f"{n} [deg]")
    axs[1].legend()
    axs[1].set_ylabel("flow angle [deg]")
    for n in sim.input_names:
        if n in ("rudder", "elevator", "aileron"):
            axs[2].plot(sim.t, np.rad2deg(sim.u[:, sim.input_names.index(n)]), label=f"{n} [deg]")
    axs[2].legend()
    axs[2].set_ylabel("control deflection [deg]")
    axs[2].set_xlabel("t [s]")
    case = f" {res.extra['case']}" if "case" in res.extra else ""
    fig.suptitle(f"worst case over {summary['over']}{case}: {summary['load']} = {ys * res.worst_value:,.1f} "
                 f"{ylabel.rsplit('[', 1)[-1].rstrip(']') if '[' in ylabel else ''} at t = {res.worst_time:.2f} s")
    savefig_atomic(fig, folder / "worst_case.png", dpi=110)
    plt.close(fig)
    if case_name == "rudder-history":
        _rudder_plot(folder, res, sim, summary, plt)


def _running_worst(values, sense: str):
    """The worst value met so far along a search: the running maximum, minimum or largest magnitude (signed)."""
    import numpy as np

    measure = {"max": values, "min": -values, "abs": np.abs(values)}[sense]
    best = np.maximum.accumulate(measure)
    idx = np.maximum.accumulate(np.where(measure >= best, np.arange(values.size), 0))
    return values[idx]


def _load_axis(name: str) -> tuple[str, float]:
    """Axis label with unit and the scale to it of a model output (station loads in kN and kN m,
    :data:`~symaero.integral.plots.LOAD_QUANTITIES`; other outputs in their SI unit)."""
    from ..integral.plots import LOAD_QUANTITIES

    kind = name.rsplit("_", 1)[-1]
    for q, label, unit, scale in LOAD_QUANTITIES:
        if kind == q:
            return f"{name} ({label}) [{unit}]", scale
    return name, 1.0


def _rudder_plot(folder: Path, res, sim, summary: dict, plt) -> None:
    """``rudder_input.png``: the optimal rudder history against the start (the best standard input on the
    nodes), the sideslip and the load."""
    import numpy as np

    tn = np.asarray(res.extra["node_times"])
    j = sim.input_names.index("rudder")
    d0 = np.rad2deg(sim.u[0, j])
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axs[0].plot(sim.t, np.rad2deg(sim.u[:, j]), label="optimum")
    axs[0].plot(tn, d0 + np.concatenate([[0.0], res.start_p]), "--", label="start (best standard input)")
    axs[0].plot(tn[1:], d0 + res.worst_p, "o", ms=3)
    lim = summary.get("limits", {})
    for sgn in (1, -1):
        if "travel_deg" in lim:
            axs[0].axhline(d0 + sgn * lim["travel_deg"], color="0.6", lw=0.8)
    axs[0].set_ylabel("rudder [deg]")
    axs[0].legend(fontsize=8)
    axs[1].plot(sim.t, np.rad2deg(sim.output("beta")))
    axs[1].set_ylabel("sideslip beta [deg]")
    ylabel, ys = _load_axis(summary["load"])
    axs[2].plot(sim.t, ys * sim.output(summary["load"]))
    axs[2].set_ylabel(ylabel)
    axs[2].set_xlabel("t [s]")
    nlp = summary.get("nlp")
    fig.suptitle("optimal rudder input" + (f" (NLP {nlp['states']} states, {nlp['intervals']} intervals, IPOPT "
                                           f"{nlp['iterations']} iterations)" if nlp else ""))
    fig.tight_layout()
    savefig_atomic(fig, folder / "rudder_input.png", dpi=110)
    plt.close(fig)
