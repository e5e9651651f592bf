"""``spiralctl compare-linear``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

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
    from ..analysis.linear import compare_linear

    check_horizon_arg(args)
    if args.plot:
        check_writable(args.plot, "--plot", figure=True)
    t = trim_from(args)
    c = compare_linear(t, math.radians(args.de), args.T, model=args.model)
    d = c.as_dict(degrees=True)
    if args.model == "speed-free":
        d["model"] = "speed-free"
    written = []
    if args.plot:
        from ..plotting.plotting import plot_linear_comparison

        written.append(plot_linear_comparison(c, args.plot))
    if args.json:
        d["aircraft"] = t.aircraft.name
        print_json("compare-linear", d, {"plot": args.plot})
        return 0
    print(f"Elevator step {args.de:+g} deg from V = {args.V:g} m/s, phi0 = {args.phi:g} deg, "
          f"gamma0 = {args.gamma:g} deg: nonlinear vs linear models (paper Figs. 8-9)"
          + (", speed-free model" if args.model == "speed-free" else ""))
    if c.nonlinear.status != "completed":
        print(f"  note: nonlinear response {c.nonlinear.message}; compared up to "
              f"t = {c.t[-1]:.2f} s")
    w = c.rms_window
    print(f"  RMS error over 0-{w:g} s      {'about turn':>12} {'about quasi-eq':>15} "
          f"{'ratio':>7}")
    for s, unit in (("phi", "deg"), ("gamma", "deg"), ("p", "deg/s")):
        a, b = math.degrees(c.rms["turn"][s]), math.degrees(c.rms["qe"][s])
        print(f"    {s:<6} [{unit}] {'':<13} {a:12.4g} {b:15.4g} {c.rms_ratio(s):7.3g}")
    if c.rms_by_window:
        print("  gamma RMS error [deg] by window  " + "  ".join(
            f"{f'0-{wv:g} s':>9}" for wv in c.rms_by_window))
        for key, label in (("turn", "about turn"), ("qe", "about quasi-eq")):
            print(f"    {label:<30}" + "  ".join(
                f"{math.degrees(c.rms_by_window[wv][key]['gamma']):9.3g}"
                for wv in c.rms_by_window))
    print("  gamma min [deg]: " + ", ".join(
        f"{lab} {math.degrees(c.gamma_min[k]):.1f}" for k, lab in
        (("nonlinear", "nonlinear"), ("turn", "about turn"), ("qe", "about quasi-eq"))))
    tol = ", ".join(f"{s} {math.degrees(v):g} {'deg/s' if s == 'p' else 'deg'}"
                    for s, v in c.tolerances.items())
    print(f"  leaves the tolerance ({tol}) at:")
    for key, label in (("turn", "about the gliding turn"), ("qe", "about the quasi-equilibrium")):
        td = c.t_depart[key]
        when = (f"t = {td:.2f} s (first in {c.t_depart_signal[key]})" if td is not None
                else f"never within {c.t[-1]:.2f} s")
        print(f"    linear {label:<28} {when}")
    print_written(written)
    return 0
