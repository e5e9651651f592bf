"""``spiralctl compare-linear``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.analysis.reports.linear_report` and renders its
:class:`spiralctl.analysis.reports.LinearReport` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import math

from .common import (aircraft_arg, check_horizon_arg, check_writable, condition_args, json_arg,
                     model_args, path_arg, print_json, print_written, step_args, trim_from)


def add_parser(sub):
    p = sub.add_parser("compare-linear",
                       help="nonlinear response vs the two linear models (paper Figs. 8-9)",
                       description="From the gliding turn, step the elevator and integrate the "
                                   "nonlinear model, the linear model about the gliding turn "
                                   "(Fig. 8) and the linear model about the longitudinal "
                                   "quasi-equilibrium (Fig. 9, with its constant forcing); "
                                   "print the RMS errors of phi, gamma and p over the first "
                                   "10 s and the time at which each linear model first leaves "
                                   "the tolerance (2 deg in phi and gamma, 2 deg/s in p).")
    condition_args(p)
    step_args(p)
    aircraft_arg(p)
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="plot nonlinear vs linear about the turn (Fig. 8) and about the "
                        "quasi-equilibrium (Fig. 9), side by side")
    json_arg(p)
    model_args(p)
    return p


def run(args):
    from ..analysis.reports import linear_report

    check_horizon_arg(args)
    if args.plot:
        check_writable(args.plot, "--plot", figure=True)
    rep = linear_report(trim_from(args), math.radians(args.de), args.T, model=args.model)
    written = []
    if args.plot:
        from ..plotting.plotting import plot_linear_comparison

        written.append(plot_linear_comparison(rep.comparison, args.plot))
    if args.json:
        print_json("compare-linear", rep.to_dict(), {"plot": args.plot})
        return 0
    print(rep.to_text())
    print_written(written)
    return 0
