"""``spiralctl simulate``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import math

from .common import (aircraft_arg, check_horizon_arg, check_writable, condition_args, json_arg,
                     model_args, path_arg, print_json, print_table, print_written, steady_from, step_args,
                     thrust_law_text, trim_from, write_csv)


def _bank(phi):
    """A bank angle [rad] in [-pi, pi] (unchanged when it is already)."""
    return phi if abs(phi) <= math.pi else math.remainder(phi, 2 * math.pi)


def add_parser(sub):
    p = sub.add_parser("simulate", help="nonlinear response to an elevator step",
                       description="Integrate the nonlinear model (Eqs. 1-8) from the gliding "
                                   "turn after an elevator step (aileron and rudder held at "
                                   "trim); print min/max gamma, final phi and whether it "
                                   "recovered by the criterion of Eq. (21).")
    condition_args(p)
    step_args(p)
    aircraft_arg(p)
    p.add_argument("--csv", type=path_arg, metavar="FILE", help="write the time histories (deg, deg/s) as CSV")
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="plot alpha, q, beta, p, r, phi, theta, gamma (as paper Figs. 4-5)")
    json_arg(p)
    model_args(p, power_off=True)
    return p


def run(args):
    import numpy as np

    from ..analysis.simulate import simulate

    check_horizon_arg(args)
    for flag, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path:
            check_writable(path, flag, figure=flag == "--plot")
    t = trim_from(args)
    cmp = None
    if args.model == "speed-free":
        from ..analysis.compare_models import compare_models

        cmp = compare_models(t, math.radians(args.de), args.T)
        r = cmp.free
        ss = None
    else:
        r = simulate(t, math.radians(args.de), args.T)
        ss, why = steady_from(t, args.de) if args.de != 0 else (None, "no step")
    deg = np.degrees
    summary = {
        "V": args.V, "phi0_deg": args.phi, "gamma0_deg": args.gamma, "d_delta_e_deg": args.de,
        "T": args.T, "status": r.status, "message": r.message,
        "t_end": float(r.t[-1]),
        "gamma_min_deg": float(deg(r.gamma.min())), "gamma_max_deg": float(deg(r.gamma.max())),
        # (the history's bank is unwrapped, continuous through a roll; the final bank
        # is given in (-180, 180] deg)
        "phi_final_deg": float(deg(_bank(float(r.phi[-1])))),
        "gamma_final_deg": float(deg(r.gamma[-1])),
        "alpha_max_deg": float(deg(r.alpha.max())),
        "theta_max_deg": float(deg(r.theta.max())),
        "load_factor_max": float(r.load_factor.max()),
        "recovered": bool(r.recovered), "sustained": bool(r.sustained),
        "verdicts": r.verdicts, "t_recovery": r.t_recovery,
        "dives_after_recovery": r.dives_after_recovery,
        "height_lost_m": r.height_lost, "height_lost_total_m": r.height_lost_total,
        "post_pull_equilibrium": ss.as_dict(degrees=True) if ss is not None else None,
    }
    if cmp is not None:
        summary.update(_free_summary(cmp))
    written = []
    if args.csv:
        written.append(write_csv(args.csv, r.columns(degrees=True), "--csv"))
    if args.plot:
        from ..plotting.plotting import plot_response

        written.append(plot_response(r, args.plot, steady=ss))
    if args.json:
        summary["aircraft"] = t.aircraft.name
        print_json("simulate", summary, {"csv": args.csv, "plot": args.plot})
        return 0
    rows = [("status", r.status, ""), ("gamma min", summary["gamma_min_deg"], "deg"),
            ("gamma max", summary["gamma_max_deg"], "deg"),
            ("gamma final", summary["gamma_final_deg"], "deg"),
            ("phi final", summary["phi_final_deg"], "deg"),
            ("alpha max", summary["alpha_max_deg"], "deg"),
            ("theta max", summary["theta_max_deg"], "deg"),
            ("load factor max", summary["load_factor_max"], "-"),
            ("t*", r.t_recovery if r.t_recovery is not None else "never",
             "s (gamma > 0 and rising, Eq. 21)"),
            ("height lost to t*", summary["height_lost_m"], "m (to the end if no t*)"),
            ("height lost, whole run", summary["height_lost_total_m"], "m")]
    if cmp is not None:
        rows += _free_sim_rows(summary, t)
    if ss is not None:
        rows += [("post-pull equilibrium", f"{deg(ss.gamma):.2f}",
                  f"deg gamma, phi {deg(ss.phi):.2f} deg, alpha {deg(ss.alpha):.2f} deg, "
                  + ("stable" if ss.stable else "UNSTABLE")
                  + f" (zeta {ss.slow_mode()[0]:.3f})")]
    print_table(rows, f"Elevator step {args.de:+g} deg from V = {args.V:g} m/s, phi0 = "
                       f"{args.phi:g} deg, gamma0 = {args.gamma:g} deg, T = {args.T:g} s"
                       + (" (speed-free model)" if cmp is not None else ""))
    if r.status != "completed":
        print(f"  note: {r.message}")
    print(_verdict_line(r))
    if cmp is not None:
        print("constant-speed model from the same trim: " + _verdict_line(cmp.constant))
    print_written(written)
    return 0


def _free_summary(cmp):
    """The speed-free additions to the simulate summary (JSON keys)."""
    import numpy as np

    r, t = cmp.free, cmp.turn
    ac = t.aircraft
    c = cmp.as_dict()
    return {"model": "speed-free", "V_min": float(np.min(r.V)), "V_max": float(np.max(r.V)),
            "V_final": float(r.V[-1]), "V_NE": ac.V_NE, "n_limit": ac.n_limit,
            "overspeed": r.overspeed, "overstress": r.overstress,
            "trim_thrust_N": t.thrust, "thrust_model": t.thrust_law.kind,
            "thrust_law": {"T_0_N": t.thrust_law.T_0, "T_1_N_s_m": t.thrust_law.T_1},
            "needs_drag_device": t.needs_drag_device, "power_off": t.power_off,
            "t_depart_constant_speed_s": cmp.t_depart,
            "gamma_tol_deg": math.degrees(cmp.gamma_tol),
            "derivative_mismatch_t0": cmp.derivative_mismatch,
            "constant_speed": c["constant_speed"]}


def _free_sim_rows(s, t):
    vne = f"{s['V_NE']:.4g} m/s" if math.isfinite(s["V_NE"]) else "not given"
    rows = [("V min", s["V_min"], "m/s"), ("V max", s["V_max"], "m/s"),
            ("overspeed", "YES" if s["overspeed"] else "no", f"(V > V_NE = {vne})"),
            ("overstress", "YES" if s["overstress"] else "no",
             f"(load factor > n_limit = {s['n_limit']:g})"),
            ("thrust", f"{t.thrust_law.kind}", f"T = {thrust_law_text(t.thrust_law, 6)} "
             f"(trim thrust {t.thrust:.1f} N)"),
            ("leaves constant speed",
             "never" if s["t_depart_constant_speed_s"] is None else s["t_depart_constant_speed_s"],
             f"s (|gamma - gamma_constant_speed| > {s['gamma_tol_deg']:g} deg)"),
            ("derivatives at t=0", s["derivative_mismatch_t0"],
             "max |f_free - f_constant| (and |V'|) at the trim")]
    if t.needs_drag_device:
        rows.append(("NEEDS A DRAG DEVICE", f"{t.thrust:.0f}",
                     "N of trim thrust < 0 (held negative: an air brake)"))
    return rows


def _verdict_line(r):
    """RECOVERED / NOT RECOVERED by Eq. (21), and the sustained verdict."""
    if r.recovered:
        eq = f"RECOVERED at t* = {r.t_recovery:.2f} s by Eq. (21) (gamma > 0 and rising)"
    elif r.status == "failed":  # no t* before the failure: no verdict either way
        return ("NO VERDICT: the integration failed before T without meeting Eq. (21) "
                "(see the note)")
    else:
        eq = "NOT RECOVERED by the criterion of Eq. (21)"
    if r.sustained:
        su = "sustained: yes (gamma stays above gamma0 after t*, ends climbing or wings level)"
    elif r.recovered and r.dives_after_recovery:
        su = (f"sustained: NO -- meets Eq. (21), then dives (gamma falls to "
              f"{math.degrees(r.gamma[r.t >= r.t_recovery].min()):.1f} deg, below gamma0)")
    else:
        su = "sustained: NO"
    return f"{eq}; {su}"
