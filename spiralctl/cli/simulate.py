"""``spiralctl simulate``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.analysis.reports.elevator_step` and renders
its :class:`spiralctl.analysis.reports.ElevatorStep` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import math

from .common import (aircraft_arg, check_horizon_arg, check_writable, condition_args, json_arg,
                     model_args, path_arg, print_json, print_written, step_args, trim_from,
                     write_csv)


def add_parser(sub):
    p = sub.add_parser("simulate", help="nonlinear response to an elevator step",
                       description="Integrate the nonlinear model (Eqs. 1-8) from the gliding "
                                   "turn after an elevator step (aileron and rudder held at "
                                   "trim); print min/max gamma, final phi and whether it "
                                   "recovered by the criterion of Eq. (21).")
    condition_args(p)
    step_args(p)
    aircraft_arg(p)
    p.add_argument("--csv", type=path_arg, metavar="FILE",
                   help="write the time histories (deg, deg/s) as CSV")
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="plot alpha, q, beta, p, r, phi, theta, gamma (as paper Figs. 4-5)")
    json_arg(p)
    model_args(p, power_off=True)
    return p


def run(args):
    from ..analysis.reports import elevator_step

    check_horizon_arg(args)
    for flag, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path:
            check_writable(path, flag, figure=flag == "--plot")
    step = elevator_step(trim_from(args), math.radians(args.de), args.T, model=args.model)
    written = []
    if args.csv:
        written.append(write_csv(args.csv, step.response.columns(degrees=True), "--csv"))
    if args.plot:
        from ..plotting.plotting import plot_response

        written.append(plot_response(step.response, args.plot, steady=step.steady))
    if args.json:
        out = step.to_dict()
        # (the inputs echoed as given, not as radians turned back into degrees)
        out.update(V_m_s=args.V, phi0_deg=args.phi, gamma0_deg=args.gamma,
                   d_delta_e_deg=args.de, T_s=args.T)
        print_json("simulate", out, {"csv": args.csv, "plot": args.plot})
        return 0
    print(step.to_text())
    print_written(written)
    return 0
