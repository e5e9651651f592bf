"""``spiralctl recover``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import argparse
import math

from .common import (aircraft_arg, check_horizon_arg, check_writable, condition_args, finite_float,
                     fmt_eig, json_arg, model_args, path_arg, print_json, print_written, step_args,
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


_DELAY_LABELS = {"law": "recovery law", "elevator": "alpha-command pull",
                 "pilot": "sequenced pilot"}


def _print_delay(args, res):
    def f(v, spec="{:.1f}"):
        return "never" if v is None else spec.format(v)

    print(f"Reaction time: the controls as flown (elevator {args.de:+g} deg step at t = 0, "
          f"aileron and rudder at trim) until t = {args.delay:g} s, then the recovery; "
          "heights from t = 0 to t* (Eq. 21), or to the end if never")
    print(f"  {'':<20} {'height lost [m]':>16} {'':>10} {'t* [s]':>8} {'':>8} {'extra':>8}"
          f"  {'sustained':>9} {'':>5}")
    print(f"  {'':<20} {'no delay':>16} {f'{args.delay:g} s':>10} {'no delay':>8} "
          f"{f'{args.delay:g} s':>8} {'[m]':>8}  {'no delay':>9} {f'{args.delay:g} s':>5}")
    for rec, (a, b) in res.items():
        extra = (b["height_lost_m"] - a["height_lost_m"]) if a["recovered"] and b["recovered"] \
            else None
        ha = f(a["height_lost_m"]) + ("" if a["recovered"] else "*")
        hb = f(b["height_lost_m"]) + ("" if b["recovered"] else "*")
        print(f"  {_DELAY_LABELS[rec]:<20} {ha:>16} {hb:>10} {f(a['t_recovery'], '{:.2f}'):>8} "
              f"{f(b['t_recovery'], '{:.2f}'):>8} {'-' if extra is None else f(extra):>8}"
              f"  {'yes' if a['sustained'] else 'no':>9} {'yes' if b['sustained'] else 'no':>5}")
    if any(not (a["recovered"] and b["recovered"]) for a, b in res.values()):
        print("  * not recovered within T: height lost to the end of the flight")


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
        out["aircraft"] = case.turn.aircraft.name
        print_json("recover", out, {"plot": args.plot})
        return 0

    _print_recovery(args, out, case)
    if case.delayed is not None:
        _print_delay(args, case.delayed)
    print_written(written)
    return 0


def _print_recovery(args, out, case):
    """The text of ``spiralctl recover``: the two recoveries side by side, the
    notes, the closed-loop eigenvalues."""
    from ..law import law as lawmod

    elev, flown, ac, start, law = (case.elevator_only, case.flown, case.turn.aircraft,
                                   case.start, case.law)
    eig, eig_end, note = case.eigenvalues, case.eigenvalues_wings_level, case.note
    mkw = case.model != "constant-speed"

    def fmt(v, spec="{:.2f}"):
        return "never" if v is None else (spec.format(v) if isinstance(v, float) else str(v))

    e, w = out["elevator_only"], out["law"]
    print(f"Recovery from V = {args.V:g} m/s, phi0 = {args.phi:g} deg, gamma0 = {args.gamma:g} "
          f"deg, T = {args.T:g} s (alpha_stall = {out['alpha_stall_deg']:g} deg)")
    rows = [("", f"elevator {args.de:+g} deg", "law", ""),
            ("status", e["status"], w["status"], ""),
            ("recovered (Eq. 21)", "yes" if e["recovered"] else "NO",
             "yes" if w["recovered"] else "NO", ""),
            ("sustained", "yes" if e["sustained"] else "NO",
             "yes" if w["sustained"] else "NO", "(gamma >= gamma0 after t*, ends level/climbing)"),
            ("time to wings level", fmt(e["t_wings_level_s"]), fmt(w["t_wings_level_s"]),
             "s (|phi| < 5 deg)"),
            ("time to gamma > 0", fmt(e["t_recovery_s"]), fmt(w["t_recovery_s"]),
             "s (and rising)"),
            ("height lost to t*", fmt(e["height_lost_m"], "{:.1f}"),
             fmt(w["height_lost_m"], "{:.1f}"), "m (to the end if no t*)"),
            ("height lost, whole run", fmt(e["height_lost_total_m"], "{:.1f}"),
             fmt(w["height_lost_total_m"], "{:.1f}"), "m"),
            ("peak load factor", fmt(e["load_factor_max"]), fmt(w["load_factor_max"]), "-"),
            ("peak alpha", fmt(e["alpha_max_deg"]), fmt(w["alpha_max_deg"]), "deg")]
    if mkw:
        rows += [("V min / max", f"{e['V_min_m_s']:.1f} / {e['V_max_m_s']:.1f}",
                  f"{w['V_min_m_s']:.1f} / {w['V_max_m_s']:.1f}", f"m/s (speed-free; thrust "
                  f"{start.thrust_law.kind} elevator only, {lawmod.LAW_THRUST} with the law)"),
                 ("overspeed / overstress", f"{'YES' if e['overspeed'] else 'no'} / "
                  f"{'YES' if e['overstress'] else 'no'}",
                  f"{'YES' if w['overspeed'] else 'no'} / {'YES' if w['overstress'] else 'no'}",
                  f"(V_NE {ac.V_NE:.4g} m/s, n_limit {ac.n_limit:g})")]
    wd = max(len(r[0]) for r in rows)
    for name, a, b, unit in rows:
        print(f"  {name:<{wd}}  {a:>16}  {b:>10}  {unit}")
    for label, r in (("elevator only", elev), ("law", flown)):
        if r.status != "completed":
            print(f"  note ({label}): {r.message}")
    if note:
        print(f"  note: {note}")
    dp = out["design_point"]
    print(f"Closed-loop eigenvalues [1/s] (law designed at V = {dp['V_m_s']:g} m/s, phi = "
          f"{dp['phi_deg']:g} deg, gamma = {dp['gamma_deg']:g} deg):")
    for key, what in (("lateral", "lateral design model, A - B K"),
                      ("short_period", "elevator design model (alpha, q, integral)"),
                      ("full", "full linear airframe + servos + integrator, at the design turn")):
        print(f"  {what}:")
        print("    " + ", ".join(fmt_eig(z) for z in eig[key]))
    print(f"  full loop wings level at gamma = {math.degrees(law.params.gamma_ref):g} deg "
          "(where the recovery ends):")
    print("    " + ", ".join(fmt_eig(z) for z in eig_end["full"]))
