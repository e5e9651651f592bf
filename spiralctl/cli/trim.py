"""``spiralctl trim``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

from .common import (aircraft_arg, condition_args, esc, finite_float, fmt_eig, json_arg,
                     model_args, print_json, print_table, steady_from, thrust_law_text, trim_from,
                     UsageError)


def _free_rows(t):
    """Table rows of a speed-free trim: thrust, drag and the drag-device flag."""
    rows = [("model", "speed-free", ""),
            ("thrust", t.thrust, "N (trim unknown: V' = 0)"), ("drag", t.drag, "N"),
            ("thrust law", t.thrust_law.kind,
             f"T = {thrust_law_text(t.thrust_law, 6)}")]
    if t.power_off:
        rows.append(("power-off glide", "yes", "gamma solved for with the idle thrust"))
    if t.needs_drag_device:
        rows.append(("NEEDS A DRAG DEVICE", f"{t.thrust:.0f}", "N of thrust < 0: steeper than "
                     "the natural glide at this speed and bank"))
    return rows


def add_parser(sub):
    p = sub.add_parser("trim", help="trim the equilibrium gliding turn",
                       description="Trim the equilibrium gliding turn of Eqs. (9)-(10) for a "
                                   "speed, bank and flight-path angle; print states, controls, "
                                   "turn rate, load factor, turn radius, Cs (Eq. 17), "
                                   "Cl_alpha (Eq. 13) and the residual.")
    condition_args(p)
    aircraft_arg(p)
    p.add_argument("--de", type=finite_float, default=None, metavar="DEG",
                   help="also find the steady turn with the elevator stepped by DEG and "
                        "aileron, rudder held (the post-pull equilibrium of Sec. III.C), "
                        "with its eigenvalues and stability")
    json_arg(p)
    model_args(p, power_off=True)
    return p


def _steady_rows(ss):
    d = ss.as_dict(degrees=True)
    zeta, wn = ss.slow_mode()
    return [("alpha", d["alpha_deg"], "deg"), ("beta", d["beta_deg"], "deg"),
            ("phi", d["phi_deg"], "deg"), ("theta", d["theta_deg"], "deg"),
            ("gamma", d["gamma_deg"], "deg"), ("psi_dot", d["psi_dot_deg_s"], "deg/s"),
            ("delta_e", d["delta_e_deg"], "deg"), ("load_factor", d["load_factor"], "-"),
            ("stable", "yes" if ss.stable else "NO", ""),
            ("slowest mode", f"zeta {zeta:.3f}", f"wn {wn:.4g} rad/s"),
            ("eigenvalues", ", ".join(fmt_eig(z) for z in sorted(
                ss.eigenvalues, key=lambda z: (z.real, z.imag))), "1/s")]


_TRIM_ROWS = (
    ("alpha", "deg"), ("beta", "deg"), ("theta", "deg"), ("psi_dot", "deg/s"),
    ("p", "deg/s"), ("q", "deg/s"), ("r", "deg/s"), ("delta_e", "deg"), ("delta_a", "deg"),
    ("delta_r", "deg"), ("load_factor", "-"), ("turn_radius", "m"), ("Cs", "- (Eq. 17)"),
    ("Cl_alpha", "1/rad (Eq. 13)"), ("residual", "-"), ("iterations", "-"),
)


def run(args):
    if args.model == "speed-free" and args.de is not None:
        raise UsageError("trim --de (the post-pull equilibrium) is not yet supported with "
                         "--model speed-free")
    t = trim_from(args)
    d = t.as_dict(degrees=True)
    ss, why = steady_from(t, args.de) if args.de is not None else (None, None)
    if args.json:
        d["aircraft"] = t.aircraft.name
        if args.de is not None:
            d["post_pull"] = dict(ss.as_dict(degrees=True), d_delta_e_deg=args.de) \
                if ss is not None else {"d_delta_e_deg": args.de, "error": why}
        print_json("trim", d)
        return 0
    rows = [(k, d.get(k + "_deg", d.get(k + "_deg_s", d.get(k))), unit)
            for k, unit in _TRIM_ROWS]
    if args.model == "speed-free":
        rows += _free_rows(t)
    print_table(rows, f"Equilibrium gliding turn of {esc(t.aircraft.name)}: V = {t.V:g} m/s, "
                       f"phi0 = {d['phi_deg']:g} deg, gamma0 = {d['gamma_deg']:g} deg")
    if args.de is not None:
        if ss is None:
            print(f"Post-pull equilibrium (elevator {args.de:+g} deg, aileron and rudder "
                  f"held): none found: {why}")
        else:
            print_table(_steady_rows(ss), f"Post-pull equilibrium (Sec. III.C): elevator "
                                           f"{args.de:+g} deg, aileron and rudder held at trim")
    return 0
