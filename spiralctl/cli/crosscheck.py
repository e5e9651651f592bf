"""``spiralctl crosscheck``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import json
import math
import warnings

from .common import (aircraft_from, check_writable, DEFAULT_PHI_DEG, DEFAULT_V, finite_float,
                     jsbsim_args, loading, path_arg, positive_float, print_json, step_args)


def add_parser(sub):
    p = sub.add_parser("crosscheck", help="the same pull in JSBSim and in spiralctl",
                       description="Trim JSBSim (Newton on its accelerations, engine off; glide "
                                   "angle free unless --gamma) and spiralctl (on --aircraft) at "
                                   "the same V and bank; print the trims and the modes side by "
                                   "side (JSBSim linearised at constant speed by finite "
                                   "differences), then fly the same elevator step (position) "
                                   "in JSBSim with the speed held by a force along the velocity, "
                                   "in JSBSim with the speed free, and in spiralctl: gamma "
                                   "min/max, bank max/final, alpha max, height lost, the "
                                   "Eq. (21) verdict and the RMS gaps.")
    p.add_argument("--jsbsim", metavar="AIRCRAFT", required=True, help="JSBSim aircraft name")
    p.add_argument("--aircraft", type=path_arg, metavar="FILE", default=None,
                   help="spiralctl aircraft file (default: imported from --jsbsim now, at --V "
                        "and --altitude, its fits through JSBSim's values and alpha-slopes at "
                        "the turn compared)")
    p.add_argument("--V", type=positive_float, default=DEFAULT_V, metavar="M_S",
                   help=f"speed [m/s] (default {DEFAULT_V:g})")
    p.add_argument("--phi", type=finite_float, default=DEFAULT_PHI_DEG, metavar="DEG",
                   help=f"bank [deg] (default {DEFAULT_PHI_DEG:g})")
    p.add_argument("--gamma", type=finite_float, default=None, metavar="DEG",
                   help="flight-path angle [deg] (default: JSBSim's free glide at V and bank; "
                        "given, JSBSim is trimmed with the speed-holding force)")
    step_args(p)
    jsbsim_args(p)
    p.add_argument("--plot", type=path_arg, metavar="FILE.png", help="overlay the three time histories")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    return p


def run(args):
    from ..jsbsim.crosscheck import crosscheck, match_modes

    from ..model.trim import check_condition

    if args.plot:
        check_writable(args.plot, "--plot")
    check_condition(args.V, math.radians(args.phi),
                    0.0 if args.gamma is None else math.radians(args.gamma))
    if args.aircraft:
        ac = aircraft_from(args)
    else:
        from ..aircraft.aircraft_file import parse_aircraft
        from ..jsbsim.importer import import_jsbsim, loader_knows_new_terms

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = import_jsbsim(args.jsbsim, None, V=args.V, altitude=args.altitude,
                              flaps_deg=args.flaps, loading=loading(args),
                              new_terms=loader_knows_new_terms(),
                              match_turn=(math.radians(args.phi), None if args.gamma is None
                                          else math.radians(args.gamma)))
            ac = parse_aircraft(r.text, f"<{args.jsbsim} imported>")
    cc = crosscheck(ac, args.jsbsim, args.V, math.radians(args.phi),
                    None if args.gamma is None else math.radians(args.gamma),
                    math.radians(args.de), args.T, altitude=args.altitude,
                    loading=loading(args), flaps_deg=args.flaps)
    if args.plot:
        from ..plotting.plotting import plot_crosscheck

        plot_crosscheck(cc, args.plot)
    if args.json:
        print_json("crosscheck", json.loads(json.dumps(cc.as_dict(), default=float)),
                   {"plot": args.plot})
        return 0
    d = math.degrees
    jt, st = cc.jsbsim_trim, cc.turn
    print(f"Cross-check of the aircraft file '{ac.name}' against the JSBSim model "
          f"{args.jsbsim}: V = {args.V:g} m/s, phi0 = "
          f"{args.phi:g} deg, gamma0 = {d(jt.gamma):.3f} deg"
          + (" (JSBSim's free glide)" if args.gamma is None else "")
          + f", altitude {args.altitude:g} m")
    print(f"  {'trim':<16} {'JSBSim':>10} {'spiralctl':>10}")
    for n in ("alpha", "beta", "theta", "psi_dot", "delta_e", "delta_a", "delta_r"):
        unit = "deg/s" if n == "psi_dot" else "deg"
        print(f"  {n:<16} {d(getattr(jt, n)):10.3f} {d(getattr(st, n)):10.3f}  {unit}")
    print(f"  JSBSim trim: {jt.evaluations} evaluations, residual {jt.residual:.2g}, force "
          f"along the velocity {jt.hold_force:.1f} N")
    print(f"  {'mode':<16} {'JSBSim (constant V)':>24} {'spiralctl eig':>24}  gap re, im")
    for a, b in match_modes(cc.modes_jsbsim, cc.modes_spiralctl):
        la = a.eigenvalue

        def ev(lam, osc):
            return f"{lam.real:.4g} +- {abs(lam.imag):.4g}j" if osc else f"{lam.real:.4g}"
        if b is None:
            print(f"  {a.name:<16} {ev(la, a.oscillatory):>24} {'-':>24}")
            continue
        lb = b.eigenvalue
        gre = abs(lb.real - la.real) / abs(la.real) * 100 if la.real else math.nan
        gim = (abs(abs(lb.imag) - abs(la.imag)) / abs(la.imag) * 100) if a.oscillatory else None
        gap = f"{gre:.1f} %" + (f", {gim:.1f} %" if gim is not None else "")
        print(f"  {a.name:<16} {ev(la, a.oscillatory):>24} {ev(lb, b.oscillatory):>24}  {gap}")
    labels = list(cc.summaries)
    print(f"Elevator step {args.de:+g} deg (JSBSim's actual step {d(cc.actual_step):+.3f} deg), "
          f"T = {args.T:g} s")
    print(f"  {'':<18}" + "".join(f"{lab:>28}" for lab in labels))
    rows = (("gamma min", "gamma_min_deg", "deg"), ("gamma max", "gamma_max_deg", "deg"),
            ("bank max", "bank_max_deg", "deg"), ("bank final", "bank_final_deg", "deg"),
            ("alpha max", "alpha_max_deg", "deg"), ("height lost", "height_lost_m", "m"),
            ("V min", "V_min", "m/s"))
    for name, key, unit in rows:
        print(f"  {name:<18}" + "".join(f"{cc.summaries[lab][key]:28.3f}" for lab in labels)
              + f"  {unit}")
    def _v(sm):
        return (f"RECOVERED t*={sm['t_recovery']:.2f} s" if sm["recovered"]
                else "NOT RECOVERED")
    print(f"  {'Eq. (21) verdict':<18}" + "".join(f"{_v(cc.summaries[lab]):>28}"
                                                  for lab in labels))
    print(f"  {'sustained':<18}" + "".join(
        f"{'yes' if cc.summaries[lab]['sustained'] else 'no':>28}" for lab in labels))
    for name, key in (("run ends [s]", "t_end"), ("alpha_stall at [s]", "t_alpha_stall"),
                      ("bank > 90 deg at", "t_bank_beyond_90")):
        print(f"  {name:<18}" + "".join(
            f"{'-' if cc.summaries[lab][key] is None else format(cc.summaries[lab][key], '.2f'):>28}"
            for lab in labels))
    for lab in labels:
        sm = cc.summaries[lab]
        if sm["ended_early"] or sm["t_alpha_stall"] is not None or sm["t_bank_beyond_90"]:
            print(f"  {lab}: {sm['end']}")
    if any(sm["ended_early"] for sm in cc.summaries.values()):
        print("  (each column's numbers cover its own run: the runs end at different times)")
    for lab, r in cc.rms.items():
        w = cc.rms_window[lab]
        span = (f"over the overlap 0..{w:.2f} s only" if w < args.T - 1e-6
                else f"over 0..{w:g} s")
        print(f"  RMS gap of {lab} to spiralctl {span} [deg, deg/s]: "
              + ", ".join(f"{n} {d(v):.3g}" for n, v in r.items()))
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
