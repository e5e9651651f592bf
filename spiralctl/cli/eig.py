"""``spiralctl eig``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import math

from .common import (aircraft_arg, condition_args, esc, json_arg, model_args, print_json,
                     print_table, thrust_law_text, trim_from)


def add_parser(sub):
    p = sub.add_parser("eig", help="eigenvalues and named modes about a gliding turn",
                       description="Linearize Eqs. (1)-(7) exactly about the equilibrium gliding "
                                   "turn and print its modes (short period, roll subsidence, "
                                   "Dutch roll, spiral, path, or the merged spiral-path pair), "
                                   "named from their eigenvectors, with natural frequency, "
                                   "damping, period, time to halve/double and dominant states; "
                                   "Cs (Eq. 17), Cl_alpha (Eq. 13) and the time-scale "
                                   "separation ratio (slowest fast mode over fastest slow mode, "
                                   "by |lambda|).")
    condition_args(p)
    aircraft_arg(p)
    json_arg(p)
    model_args(p, power_off=True)
    return p


#: Why Cs < 0 (Eq. 17) and a stable spiral-path pair can both be true.
CS_NOTE = ("Cs (Eq. 17) is the wings-level static criterion of the spiral mode; in a banked "
           "turn the spiral and path modes merge into one lightly damped spiral-path pair, "
           "whose stability Cs does not decide")


def _fmt(v, spec="9.4g", none="-"):
    if v is None:
        return f"{none:>{spec.split('.')[0]}}"
    return format(v, spec)


def run(args):
    from ..analysis.modes import mode_table

    t = trim_from(args)
    mt = mode_table(t, args.model)
    if args.json:
        d = mt.as_dict(degrees=True)
        d["aircraft"] = t.aircraft.name
        d["Cs_note"] = CS_NOTE
        if args.model == "speed-free":
            d["trim_thrust_N"] = t.thrust
            d["thrust_model"] = t.thrust_law.kind
        print_json("eig", d)
        return 0
    print(f"Modes of the linear model about the gliding turn of {esc(t.aircraft.name)}: "
          f"V = {args.V:g} m/s, phi0 = {args.phi:g} deg, gamma0 = {args.gamma:g} deg "
          f"(alpha = {math.degrees(t.alpha):.2f} deg)"
          + (f", speed-free model (8 states, thrust {t.thrust_law.kind}: "
             f"{thrust_law_text(t.thrust_law, 4)})"
             if args.model == "speed-free" else ""))
    print(f"  {'mode':<16} {'eigenvalue [1/s]':>24} {'wn [rad/s]':>10} {'zeta [-]':>9} "
          f"{'period [s]':>10} {'t_half [s]':>10} {'t_double[s]':>11}  dominant states")
    for m in mt.modes:
        lam = m.eigenvalue
        ev = f"{lam.real:.5g} {'+-' if m.oscillatory else '  '} {abs(lam.imag):.5g}j" \
            if m.oscillatory else f"{lam.real:.5g}"
        print(f"  {m.name:<16} {ev:>24} {_fmt(m.wn, '10.4g')} {_fmt(m.zeta, '9.4f')} "
              f"{_fmt(m.period, '10.4g')} {_fmt(m.t_half, '10.4g')} {_fmt(m.t_double, '11.4g')}"
              f"  {', '.join(m.dominant)}")
    if "phugoid" in mt and mt["phugoid"].period is not None:
        from ..analysis.modes import phugoid_periods

        T_l, T_c = phugoid_periods(t)
        print(f"  phugoid period {mt['phugoid'].period:.4g} s; Lanchester's 2 pi V / (g sqrt 2) "
              f"= {T_l:.4g} s, with the lift lost to pitch rate {T_c:.4g} s (wings-level "
              "estimates)")
    print_table([("Cs", mt.Cs, "- (Eq. 17; < 0: spiral divergence wings level)"),
                  ("Cl_alpha", mt.Cl_alpha, "1/rad (Eq. 13)"),
                  ("separation ratio", mt.separation,
                   "- (min |lambda| fast / max |lambda| slow)")])
    merged = [m for m in mt.modes if m.name == "spiral-path"]
    if merged and mt.Cs < 0:
        state = "stable" if merged[0].eigenvalue.real < 0 else "unstable"
        print(f"  why both: Cs < 0 is the wings-level static criterion (Eq. 17); in this banked "
              f"turn the spiral and path modes merge into the lightly damped spiral-path "
              f"pair, {state} here")
    return 0
