"""``spiralctl recover``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.law.case.recovery_case` and renders its
:class:`spiralctl.law.case.RecoveryCase` (``--json`` is its ``to_dict``, the inputs echoed
as given; the text its ``to_text``).
"""

from __future__ import annotations

import argparse
import math

from .common import (aircraft_arg, check_horizon_arg, check_writable, condition_args, finite_float,
                     json_arg, model_args, path_arg, print_json, print_written, step_args,
                     trim_from, UsageError)


def add_parser(sub):
    p = sub.add_parser("recover", help="elevator-only against the designed recovery law",
                       description="From the gliding turn, compare an elevator step (aileron "
                                   "and rudder at trim) with the designed roll-levelling law "
                                   "(LQR on aileron and rudder, alpha-tracking pull-up on the "
                                   "elevator, rate-limited servos; spiralctl.law.law), both on the "
                                   "nonlinear model: time to wings level (|phi| < 5 deg), time "
                                   "to gamma > 0 and rising (Eq. 21), height lost, peak load "
                                   "factor, peak alpha; and the law's closed-loop eigenvalues.")
    condition_args(p)
    step_args(p, "elevator-only step")
    aircraft_arg(p)
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="plot both time histories and the 3-D flight paths (as paper Fig. 2)")
    json_arg(p)
    p.add_argument("--delay", type=_nonneg_float, default=None, metavar="S",
                   help="reaction time [s]: the controls as flown (the --de elevator step, "
                        "aileron and rudder at trim) until t = S, then the recovery starts; "
                        "prints the height lost with and without the delay for the law, the "
                        "alpha-command pull (the law's pull to its alpha command, the wings "
                        "not levelled) and the sequenced pilot (level the wings, then pull, "
                        "with human limits)")
    model_args(p)
    return p


def _nonneg_float(text: str) -> float:
    """argparse type: a finite float >= 0 (at most 60)."""
    v = finite_float(text)
    if not 0 <= v <= 60:
        raise argparse.ArgumentTypeError(f"must be within [0, 60] s, got {text!r}")
    return v


def run(args):
    from ..law.case import recovery_case

    check_horizon_arg(args)
    if args.plot:
        check_writable(args.plot, "--plot", figure=True)
    if args.delay is not None and args.delay >= args.T:
        raise UsageError(f"recover: --delay {args.delay:g} s must be shorter than the horizon "
                         f"--T {args.T:g} s")
    if args.delay is not None and args.model != "constant-speed":
        raise UsageError("recover --delay is not yet supported with --model speed-free")
    start = trim_from(args)  # a SpeedFreeTurn with --model speed-free
    case = recovery_case(start, math.radians(args.de), args.T, model=args.model,
                         tau=args.delay)
    out = case.to_dict()
    # (the inputs echoed as given, not as radians turned back into degrees)
    out.update(V_m_s=args.V, phi0_deg=args.phi, gamma0_deg=args.gamma, T_s=args.T)
    out["elevator_only"]["d_delta_e_deg"] = args.de
    if "delay" in out:
        out["delay"].update(tau_s=args.delay, d_delta_e_deg=args.de)
    written = []
    if args.plot:
        from ..plotting.plotting import plot_recovery

        written.append(plot_recovery(
            [case.elevator_only, case.flown],
            [f"elevator only ({args.de:+g} deg step)", "recovery law"],
            args.plot, alpha_stall=case.turn.aircraft.alpha_stall,
            title=f"Spiral-dive recovery: V = {args.V:g} m/s, phi0 = {args.phi:g} deg, "
                  f"gamma0 = {args.gamma:g} deg"))
    if args.json:
        print_json("recover", out, {"plot": args.plot})
        return 0

    print(case.to_text())
    print_written(written)
    return 0
