"""The ``spiralctl`` command line. Thin: parse, convert degrees, call, print.

Degrees at the command line, radians inside. Every error a user can cause
prints one line ``spiralctl: error: ...`` on stderr and exits with code 2;
heavy modules are imported only by the subcommand that needs them, so that
a command starts fast.

Each subcommand is a pair ``_add_NAME(subparsers)`` / ``_run_NAME(args)``
listed in :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import warnings

from ..errors import SpiralctlError

__all__ = ["main", "build_parser", "COMMANDS", "print_json", "progress_disabled"]

#: The paper's Fig. 4 case: the defaults of every single-condition command.
DEFAULT_V, DEFAULT_PHI_DEG, DEFAULT_GAMMA_DEG, DEFAULT_DE_DEG = 35.0, 40.0, -11.5, -5.0


class UsageError(SpiralctlError):
    """A command-line argument that cannot be parsed."""


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line with exit code 2."""

    def error(self, message):
        # main() prints "spiralctl: error: ..."; name the subcommand, not the
        # program a second time ("spiralctl: error: trim: argument --V: ...").
        from ..io.output import escape

        where = self.prog.partition(" ")[2]
        message = escape(message)  # an argument may hold a newline or a terminal escape
        raise UsageError(f"{where}: {message}" if where else message)


def finite_float(text: str) -> float:
    """argparse type: a finite float (no nan, no inf)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return v


def positive_float(text: str) -> float:
    """argparse type: a finite float > 0."""
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


#: The output interval of the responses the CLI asks for [s] (simulate's dt).
RESPONSE_DT = 0.02


def horizon_float(text: str) -> float:
    """argparse type: a response's horizon, at least one output interval."""
    v = finite_float(text)
    if not v >= RESPONSE_DT:
        raise argparse.ArgumentTypeError(f"must be at least {RESPONSE_DT:g} s (the output "
                                         f"interval of the response), got {text!r}")
    return v


def _aircraft_arg(p):
    p.add_argument("--aircraft", metavar="FILE", default=None,
                   help="aircraft data file (TOML, see the docs); default: the shipped "
                        "Appendix A aircraft of the paper")


def _condition_args(p, gamma_default=DEFAULT_GAMMA_DEG):
    g = p.add_argument_group("gliding turn (defaults: the paper's Fig. 4 case)")
    g.add_argument("--V", type=finite_float, default=DEFAULT_V, metavar="M_S",
                   help=f"speed [m/s] (default {DEFAULT_V:g})")
    g.add_argument("--phi", type=finite_float, default=DEFAULT_PHI_DEG, metavar="DEG",
                   help=f"bank angle [deg], |phi| < 90 (default {DEFAULT_PHI_DEG:g})")
    g.add_argument("--gamma", type=finite_float, default=gamma_default, metavar="DEG",
                   help=f"flight-path angle [deg], negative descending "
                        f"(default {gamma_default:g})")


def _step_args(p, what="elevator step"):
    """--de (the elevator step) and --T (the horizon) of the response commands."""
    p.add_argument("--de", type=finite_float, default=DEFAULT_DE_DEG, metavar="DEG",
                   help=f"{what} [deg], negative = nose-up pull (default {DEFAULT_DE_DEG:g})")
    p.add_argument("--T", type=horizon_float, default=20.0, metavar="S",
                   help=f"horizon [s], at least {RESPONSE_DT:g} (default 20)")


class _NoBar:
    """What a disabled progress bar does (nothing), without importing tqdm."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def update(self, n=1):
        pass


def _bar(no_progress: bool, **kw):
    """A tqdm progress bar on stderr, or one that draws nothing when it is disabled
    (see :func:`progress_disabled`; tqdm is then not imported)."""
    if progress_disabled(no_progress):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(file=sys.stderr, **kw)


def progress_disabled(no_progress: bool) -> bool:
    """True when no progress bar should be drawn: ``--no-progress``, or stderr is
    not a terminal (a log file or CI, where tqdm's ``\\r`` updates would pile up
    into one long line)."""
    if no_progress:
        return True
    try:
        return not sys.stderr.isatty()
    except (AttributeError, ValueError):  # closed or replaced stream
        return True


def _load(args):
    from ..aircraft.aircraft_file import load_aircraft

    return load_aircraft(args.aircraft)


#: Names of --model (spiralctl.model.flight.MODEL_NAMES, without importing numpy here).
MODEL_CHOICES = ("constant-speed", "speed-free")
#: Names of --thrust (spiralctl.aircraft.aircraft_file.THRUST_MODELS).
THRUST_CHOICES = ("trim", "idle", "max")


def _model_args(p, power_off=False):
    """--model (and --thrust, optionally --power-off) of the commands that integrate or
    linearise."""
    g = p.add_argument_group("flight model")
    g.add_argument("--model", choices=MODEL_CHOICES, default="constant-speed",
                   help="constant-speed (the paper's Eqs. 1-8, default) or speed-free (speed a "
                        "state: along-path force with drag and thrust)")
    g.add_argument("--thrust", choices=THRUST_CHOICES, default=None,
                   help="speed-free: thrust held at its trim value (trim), idle, or full power "
                        "with its speed law (max); default the aircraft file's [propulsion]")
    if power_off:
        g.add_argument("--power-off", action="store_true",
                       help="speed-free: the power-off gliding turn (idle thrust); gamma is "
                            "solved for and --gamma is ignored")


def _trim_from(args):
    from ..model.trim import trim

    ac = _load(args)
    model = getattr(args, "model", None) or "constant-speed"
    power_off = getattr(args, "power_off", False)
    thrust = getattr(args, "thrust", None)
    if model != "speed-free":
        if power_off:
            raise UsageError("--power-off needs --model speed-free")
        if thrust is not None:
            raise UsageError("--thrust needs --model speed-free")
        return trim(ac, args.V, math.radians(args.phi), math.radians(args.gamma))
    from ..model.trim import speed_free_turn, trim_power_off, trim_speed_free

    if power_off:
        t = trim_power_off(ac, args.V, math.radians(args.phi))
        if thrust not in (None, "idle"):
            t = speed_free_turn(t.turn, thrust, power_off=True)
        args.gamma = math.degrees(t.gamma)
        return t
    return trim_speed_free(ac, args.V, math.radians(args.phi), math.radians(args.gamma),
                           thrust=thrust)


def _bank(phi):
    """A bank angle [rad] in [-pi, pi] (unchanged when it is already)."""
    return phi if abs(phi) <= math.pi else math.remainder(phi, 2 * math.pi)


def _thrust_law_text(law, digits):
    """'T0 + T1 V N' of a thrust law, the sign of T1 written once ('2200 - 14.1 V N')."""
    sign = "-" if law.T_1 < 0 else "+"
    return f"{law.T_0:.{digits}g} {sign} {abs(law.T_1):.{digits}g} V N"


def _free_rows(t):
    """Table rows of a speed-free trim: thrust, drag and the drag-device flag."""
    rows = [("model", "speed-free", ""),
            ("thrust", t.thrust, "N (trim unknown: V' = 0)"), ("drag", t.drag, "N"),
            ("thrust law", t.thrust_law.kind,
             f"T = {_thrust_law_text(t.thrust_law, 6)}")]
    if t.power_off:
        rows.append(("power-off glide", "yes", "gamma solved for with the idle thrust"))
    if t.needs_drag_device:
        rows.append(("NEEDS A DRAG DEVICE", f"{t.thrust:.0f}", "N of thrust < 0: steeper than "
                     "the natural glide at this speed and bank"))
    return rows


#: Help text of every command's --json flag (the shape is the same for all).
JSON_HELP = ("print one JSON object on stdout instead of the text: 'command', "
             "'version', the command's results (angles in degrees, keys ending in "
             "_deg; SI otherwise; null for a missing or non-finite number) and "
             "'files' (what was written)")


def _json_arg(p):
    p.add_argument("--json", action="store_true", help=JSON_HELP)


def _jsonable(v):
    """Plain JSON types; NaN and infinities become None (strict JSON has no NaN)."""
    import numpy as np

    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    if v is None or isinstance(v, str):
        return v
    return str(v)


def print_json(command: str, result: dict, files=None) -> None:
    """THE machine-readable output of every command (``--json``).

    One JSON object on stdout: ``{"command": ..., "version": ..., <result>,
    "files": {...}}``. ``result`` keys are the command's own (angles in
    degrees with a ``_deg`` suffix, SI otherwise); ``files`` maps what was
    written (``csv``, ``plot``, ``out``, ...) to its path, ``{}`` if nothing.
    """
    out = {"command": command, "version": _version()}
    out.update(result)
    out["files"] = {k: str(v) for k, v in (files or {}).items() if v}
    print(json.dumps(_jsonable(out), indent=2, allow_nan=False))


def _esc(text):
    from ..io.output import escape

    return escape(text)


def _print_table(rows, title=None):
    if title:
        print(title)
    w = max(len(r[0]) for r in rows)
    for name, value, unit in rows:
        if isinstance(value, float):
            value = f"{value:12.6g}" if math.isfinite(value) else f"{value!s:>12}"
        print(f"  {name:<{w}}  {value!s:>12}  {unit}")


# -- trim --------------------------------------------------------------------

def _add_trim(sub):
    p = sub.add_parser("trim", help="trim the equilibrium gliding turn",
                       description="Trim the equilibrium gliding turn of Eqs. (9)-(10) for a "
                                   "speed, bank and flight-path angle; print states, controls, "
                                   "turn rate, load factor, turn radius, Cs (Eq. 17), "
                                   "Cl_alpha (Eq. 13) and the residual.")
    _condition_args(p)
    _aircraft_arg(p)
    p.add_argument("--de", type=finite_float, default=None, metavar="DEG",
                   help="also find the steady turn with the elevator stepped by DEG and "
                        "aileron, rudder held (the post-pull equilibrium of Sec. III.C), "
                        "with its eigenvalues and stability")
    _json_arg(p)
    _model_args(p, power_off=True)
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
            ("eigenvalues", ", ".join(_fmt_eig(z) for z in sorted(
                ss.eigenvalues, key=lambda z: (z.real, z.imag))), "1/s")]


def _steady_from(t, de_deg):
    from ..errors import TrimError
    from ..model.trim import steady_state

    try:
        return steady_state(t, math.radians(de_deg)), None
    except TrimError as e:
        return None, str(e)


_TRIM_ROWS = (
    ("alpha", "deg"), ("beta", "deg"), ("theta", "deg"), ("psi_dot", "deg/s"),
    ("p", "deg/s"), ("q", "deg/s"), ("r", "deg/s"), ("delta_e", "deg"), ("delta_a", "deg"),
    ("delta_r", "deg"), ("load_factor", "-"), ("turn_radius", "m"), ("Cs", "- (Eq. 17)"),
    ("Cl_alpha", "1/rad (Eq. 13)"), ("residual", "-"), ("iterations", "-"),
)


def _run_trim(args):
    if args.model == "speed-free" and args.de is not None:
        raise UsageError("trim --de (the post-pull equilibrium) is not yet supported with "
                         "--model speed-free")
    t = _trim_from(args)
    d = t.as_dict(degrees=True)
    ss, why = _steady_from(t, args.de) if args.de is not None else (None, None)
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
    _print_table(rows, f"Equilibrium gliding turn of {_esc(t.aircraft.name)}: V = {t.V:g} m/s, "
                       f"phi0 = {d['phi_deg']:g} deg, gamma0 = {d['gamma_deg']:g} deg")
    if args.de is not None:
        if ss is None:
            print(f"Post-pull equilibrium (elevator {args.de:+g} deg, aileron and rudder "
                  f"held): none found: {why}")
        else:
            _print_table(_steady_rows(ss), f"Post-pull equilibrium (Sec. III.C): elevator "
                                           f"{args.de:+g} deg, aileron and rudder held at trim")
    return 0


# -- simulate ----------------------------------------------------------------

def _add_simulate(sub):
    p = sub.add_parser("simulate", help="nonlinear response to an elevator step",
                       description="Integrate the nonlinear model (Eqs. 1-8) from the gliding "
                                   "turn after an elevator step (aileron and rudder held at "
                                   "trim); print min/max gamma, final phi and whether it "
                                   "recovered by the criterion of Eq. (21).")
    _condition_args(p)
    _step_args(p)
    _aircraft_arg(p)
    p.add_argument("--csv", metavar="FILE", help="write the time histories (deg, deg/s) as CSV")
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot alpha, q, beta, p, r, phi, theta, gamma (as paper Figs. 4-5)")
    _json_arg(p)
    _model_args(p, power_off=True)
    return p


def _check_writable(path, flag, figure=False):
    """The path a write will really produce (``FILE`` -> ``FILE.png`` for a figure),
    checked before any work (:func:`spiralctl.io.output.target`)."""
    from ..io.output import target

    return target(path, flag, figure=figure)


def _run_simulate(args):
    import numpy as np

    from ..analysis.simulate import simulate

    _check_horizon(args)
    for flag, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path:
            _check_writable(path, flag, figure=flag == "--plot")
    t = _trim_from(args)
    cmp = None
    if args.model == "speed-free":
        from ..analysis.compare_models import compare_models

        cmp = compare_models(t, math.radians(args.de), args.T)
        r = cmp.free
        ss = None
    else:
        r = simulate(t, math.radians(args.de), args.T)
        ss, why = _steady_from(t, args.de) if args.de != 0 else (None, "no step")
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
        written.append(_write_csv(args.csv, r.columns(degrees=True), "--csv"))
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
    _print_table(rows, f"Elevator step {args.de:+g} deg from V = {args.V:g} m/s, phi0 = "
                       f"{args.phi:g} deg, gamma0 = {args.gamma:g} deg, T = {args.T:g} s"
                       + (" (speed-free model)" if cmp is not None else ""))
    if r.status != "completed":
        print(f"  note: {r.message}")
    print(_verdict_line(r))
    if cmp is not None:
        print("constant-speed model from the same trim: " + _verdict_line(cmp.constant))
    _print_written(written)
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
            ("thrust", f"{t.thrust_law.kind}", f"T = {_thrust_law_text(t.thrust_law, 6)} "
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


def _print_written(paths):
    from ..io.output import escape

    for p in paths:
        print(f"wrote {escape(p)}")


def _check_horizon(args):
    """The horizon --T of a response command, checked (limit ``horizon``) before the trim."""
    from ..validate import check_horizon

    check_horizon(args.T, 0.02)


def _write_csv(path, cols, flag="--out"):
    """Write named columns (numbers, or strings such as a map's class) as CSV; the path."""
    from ..io.csvfile import write_columns

    return write_columns(path, cols, flag)


# -- eig ---------------------------------------------------------------------

def _add_eig(sub):
    p = sub.add_parser("eig", help="eigenvalues and named modes about a gliding turn",
                       description="Linearize Eqs. (1)-(7) exactly about the equilibrium gliding "
                                   "turn and print its modes (short period, roll subsidence, "
                                   "Dutch roll, spiral, path, or the merged spiral-path pair), "
                                   "named from their eigenvectors, with natural frequency, "
                                   "damping, period, time to halve/double and dominant states; "
                                   "Cs (Eq. 17), Cl_alpha (Eq. 13) and the time-scale "
                                   "separation ratio (slowest fast mode over fastest slow mode, "
                                   "by |lambda|).")
    _condition_args(p)
    _aircraft_arg(p)
    _json_arg(p)
    _model_args(p, power_off=True)
    return p


#: Why Cs < 0 (Eq. 17) and a stable spiral-path pair can both be true.
CS_NOTE = ("Cs (Eq. 17) is the wings-level static criterion of the spiral mode; in a banked "
           "turn the spiral and path modes merge into one lightly damped spiral-path pair, "
           "whose stability Cs does not decide")


def _fmt(v, spec="9.4g", none="-"):
    if v is None:
        return f"{none:>{spec.split('.')[0]}}"
    return format(v, spec)


def _run_eig(args):
    from ..analysis.modes import mode_table

    t = _trim_from(args)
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
    print(f"Modes of the linear model about the gliding turn of {_esc(t.aircraft.name)}: "
          f"V = {args.V:g} m/s, phi0 = {args.phi:g} deg, gamma0 = {args.gamma:g} deg "
          f"(alpha = {math.degrees(t.alpha):.2f} deg)"
          + (f", speed-free model (8 states, thrust {t.thrust_law.kind}: "
             f"{_thrust_law_text(t.thrust_law, 4)})"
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
    _print_table([("Cs", mt.Cs, "- (Eq. 17; < 0: spiral divergence wings level)"),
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


# -- compare-linear ----------------------------------------------------------

def _add_compare_linear(sub):
    p = sub.add_parser("compare-linear",
                       help="nonlinear response vs the two linear models (paper Figs. 8-9)",
                       description="From the gliding turn, step the elevator and integrate the "
                                   "nonlinear model, the linear model about the gliding turn "
                                   "(Fig. 8) and the linear model about the longitudinal "
                                   "quasi-equilibrium (Fig. 9, with its constant forcing); "
                                   "print the RMS errors of phi, gamma and p over the first "
                                   "10 s and the time at which each linear model first leaves "
                                   "the tolerance (2 deg in phi and gamma, 2 deg/s in p).")
    _condition_args(p)
    _step_args(p)
    _aircraft_arg(p)
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot nonlinear vs linear about the turn (Fig. 8) and about the "
                        "quasi-equilibrium (Fig. 9), side by side")
    _json_arg(p)
    _model_args(p)
    return p


def _run_compare_linear(args):
    from ..analysis.linear import compare_linear

    _check_horizon(args)
    if args.plot:
        _check_writable(args.plot, "--plot", figure=True)
    t = _trim_from(args)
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
    _print_written(written)
    return 0


# -- map ---------------------------------------------------------------------

#: Largest grid (cells) run without --force: the default of the limit ``cells`` of
#: :mod:`spiralctl.validate` (``--limit cells=N`` raises it).
MAP_MAX_CELLS = 20000


def range_arg(text: str):
    """argparse type: ``start:stop:step`` in degrees, or a single number."""
    parts = text.split(":")
    if len(parts) == 1:
        v = finite_float(parts[0])
        return (v, v, 1.0)
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"range must be start:stop:step, got {text!r}")
    return tuple(finite_float(p) for p in parts)


def _grid_args(g, parser=None):
    """The grid options of ``map`` and ``sweep`` (one definition for both)."""
    # Let '--gamma -25:0:0.5' read the range as a value, not as an option.
    (parser or g)._negative_number_matcher = re.compile(
        r"^-\d+$|^-\d*\.\d+$|^-[0-9.eE+\-]*:[0-9.eE+\-:]*$")
    g.add_argument("--V", type=positive_float, action="append", metavar="M_S",
                   help="speed [m/s]; repeat for several (default 35)")
    g.add_argument("--phi", type=range_arg, default=(0.0, 70.0, 1.0), metavar="START:STOP:STEP",
                   help="bank angles [deg] (default 0:70:1)")
    g.add_argument("--gamma", type=range_arg, default=(-25.0, 0.0, 0.5),
                   metavar="START:STOP:STEP", help="flight-path angles [deg] (default -25:0:0.5)")
    g.add_argument("--T", type=positive_float, default=20.0, metavar="S",
                   help="horizon [s] (default 20)")
    g.add_argument("--alpha-stall", type=positive_float, default=None, metavar="DEG",
                   help="stall angle of attack [deg] (default: the aircraft file's)")
    g.add_argument("--criterion", choices=("eq21", "sustained"), default="eq21",
                   help="verdict of the 'class' column and the plot: the paper's Eq. (21) "
                        "(default) or 'sustained' (gamma stays above gamma0 after t*, ends "
                        "climbing or wings level); with 'sustained' a map searches, prints "
                        "and writes both verdicts (class_eq21, class_sustained)")
    g.add_argument("--model", choices=MODEL_CHOICES, default="constant-speed",
                   help="flight model of every cell: constant-speed (the paper's, default) or "
                        "speed-free")


def _speeds(args, command):
    """The speeds of --V [m/s] (35 by default), each once: a speed given twice
    would classify every cell of its grid twice."""
    Vs = args.V or [35.0]
    seen = set()
    for v in Vs:
        if v in seen:
            raise UsageError(f"{command}: --V {v:g} is given twice")
        seen.add(v)
    return Vs


def _grid_cells(Vs, args):
    """The cells of the speeds `Vs` (:func:`_speeds`) and the grid options' ranges, from
    the range arithmetic alone (checked before any grid is built; an InputError for a
    range that is not one)."""
    from ..validate import range_count

    return len(Vs) * range_count(*args.phi) * range_count(*args.gamma)


def _add_map(sub):
    p = sub.add_parser("map", help="non-recovery map over bank and glide angle (Figs. 6-7)",
                       description="Classify a grid of gliding turns by the recovery-by-"
                                   "elevator-only criterion of Eq. (21) (or --criterion "
                                   "sustained): recovered, not_recovered, stall_limited, "
                                   "trim_infeasible, numerical_fault, and with --model "
                                   "speed-free overspeed or overstress (see "
                                   "spiralctl.maps.recovery). Ranges are "
                                   "start:stop:step in degrees, stop included when on the "
                                   "grid.")
    _grid_args(p)
    _aircraft_arg(p)
    p.add_argument("--out", metavar="FILE.csv", help="write one row per cell as CSV")
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot the classified map with its boundary (as paper Figs. 6-7)")
    p.add_argument("--metric", choices=("height_lost", "height_lost_total", "t_recovery",
                                        "load_factor_max", "alpha_max", "V_max"), default=None,
                   help="with --plot: draw this number of each cell's recovering step "
                        "instead of the classes (height lost to t* or over the run [m], "
                        "time to recover [s], peak load factor, peak alpha [deg], peak speed "
                        "[m/s], with --model speed-free); the CSV always has them all")
    p.add_argument("--force", action="store_true",
                   help=f"allow a grid of more than {MAP_MAX_CELLS} cells")
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=_int_at_least_1("--workers"), default=None, metavar="N",
                    help="threads of the compiled map kernel, at most the machine's cores "
                         "(default: every core)")
    _scheduler_args(ex, p)
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (none either when stderr is not a terminal)")
    _json_arg(p)
    p.add_argument("--law", action="store_true",
                   help="also fly the designed recovery law (spiralctl.law.law, designed once at "
                        "the Fig. 4 case) from every cell: --out then writes the law's map to "
                        "FILE_law.csv next to FILE.csv, --plot draws the two maps side by side "
                        "(the law's flights run on this machine, also with --scheduler)")
    return p


def _batch_model_kw(args, command, law=False):
    """``{"model": ...}`` for the batch engine, or a usage error while it cannot run it."""
    import inspect

    if args.model == "constant-speed":
        return {}
    from ..maps import recovery

    funcs = [recovery.classify_cells]
    if law:
        from ..law import law as lawmod

        funcs.append(lawmod.law_cells)
    for f in funcs:
        if "model" not in inspect.signature(f).parameters:
            raise UsageError(f"{command} --model {args.model}: not yet supported (the batch "
                             f"engine, {f.__module__}.{f.__name__}, runs the constant-speed "
                             "model only)")
    return {"model": args.model}


def _law_path(path):
    """FILE.csv -> FILE_law.csv (where ``map --law`` writes the law's map)."""
    import os

    stem, ext = os.path.splitext(path)
    return f"{stem}_law{ext or '.csv'}"


def _run_map(args):
    import numpy as np

    from ..errors import InputError
    from ..maps.recovery import grid, recovery_map
    from ..validate import limit

    Vs = _speeds(args, "map")
    try:
        # Sizes from the range arithmetic, checked before any grid is built.
        n = _grid_cells(Vs, args)
        max_cells = limit("cells")
        if n > max_cells and not args.force:
            raise InputError(f"{n} cells is more than the maximum of {max_cells:g} without "
                             "--force (or --limit cells=N)")
        phi = grid(*args.phi)
        gam = grid(*args.gamma)
    except InputError as e:
        raise UsageError(f"map: {e}") from None
    if args.metric and not args.plot:
        raise UsageError("map --metric chooses what the plot draws: give --plot FILE.png too "
                         "(the CSV of --out has every metric)")
    if args.metric and args.law:
        raise UsageError("map --metric is not drawn with --law (its plot shows the classes "
                         "of both maps); leave out one of them")
    law_out = _law_path(args.out) if args.law and args.out else None
    for flag, path in (("--out", args.out), ("--plot", args.plot), ("--out", law_out)):
        if path:
            _check_writable(path, flag, figure=flag == "--plot")
    mkw = _batch_model_kw(args, "map", law=args.law)
    ac = _load(args)
    if args.workers is not None:
        from ..maps import kernel

        kernel.set_threads(args.workers)
    kw = {"T": args.T, "criterion": args.criterion, **mkw}
    if args.alpha_stall is not None:
        kw["alpha_stall"] = math.radians(args.alpha_stall)
    timeout = _scheduler_timeout(args, "map")
    if args.scheduler is not None:
        _quiet_dask()
        kw.update(scheduler=args.scheduler, connect_timeout=timeout)
    if args.scheduler is None:  # the kernel loads while the cells are trimmed
        from ..maps import kernel

        kernel.prefetch()
    with _bar(args.no_progress, total=n, unit="cell", desc="map") as bar:
        tab = recovery_map(ac, np.array(Vs), np.radians(phi), np.radians(gam),
                           chunk_size=256 if args.scheduler is not None else 8192,
                           progress=bar.update, **kw)
    lm = None
    if args.law:
        import dataclasses

        from ..law import law as lawmod
        from ..errors import TrimError

        ac_law = ac if args.alpha_stall is None else dataclasses.replace(
            ac, alpha_stall=kw["alpha_stall"])
        try:
            law = lawmod.design(ac_law)
        except TrimError as e:
            raise UsageError(f"map --law: the law's design point (the Fig. 4 case) does not "
                             f"trim for this aircraft: {e}") from None
        with _bar(args.no_progress, total=n, unit="cell", desc="law map") as bar:
            lm = lawmod.law_map(law, ac_law, np.array(Vs), np.radians(phi), np.radians(gam),
                                T=args.T, chunk_size=2048, progress=bar.update,
                                criterion=args.criterion, **mkw)
    written = []
    if args.out:
        written.append(_write_csv(args.out, tab.columns(degrees=True)))
    if law_out:
        written.append(_write_csv(law_out, lm.columns(degrees=True)))
    if args.plot and lm is not None:
        from ..plotting.plotting import plot_law_map

        written.append(plot_law_map(tab, lm, args.plot))
    elif args.plot and args.metric:
        from ..plotting.plotting import metric_map_figure, save

        written.append(save(metric_map_figure(tab, args.metric), args.plot))
    elif args.plot:
        from ..plotting.plotting import plot_map

        written.append(plot_map(tab, args.plot))
    both = args.criterion == "sustained"
    if args.json:
        res = {"aircraft": ac.name, "V": Vs, "T": args.T, "criterion": args.criterion,
               "phi0_deg": {"start": args.phi[0], "stop": args.phi[1], "step": args.phi[2],
                            "n": int(phi.size)},
               "gamma0_deg": {"start": args.gamma[0], "stop": args.gamma[1],
                              "step": args.gamma[2], "n": int(gam.size)},
               "cells": n, "counts": tab.counts(),
               "counts_by_criterion": {c: tab.counts(c) for c in
                                       (("eq21", "sustained") if both else ("eq21",))},
               "law_counts": lm.counts() if lm is not None else None,
               "boundary": _map_boundary(tab, Vs, gam)}
        print_json("map", res, {"csv": args.out, "law_csv": law_out,
                                "plot": written[-1] if args.plot else None})
        return 0
    where = f"V = {', '.join(f'{v:g}' for v in Vs)} m/s, T = {args.T:g} s"
    if args.model == "speed-free":
        where += ", speed-free model"
    for c in ("eq21", "sustained") if both else ("eq21",):
        counts = tab.counts(c)
        mark = " (the 'class' column)" if both and c == args.criterion else ""
        print(f"{n} cells ({where}), criterion {c}{mark}: " +
              ", ".join(f"{k} {v}" for k, v in counts.items()))
    if both:
        differ = int(np.sum(tab.class_eq21 != tab.class_sustained))
        only = int(np.sum((tab.class_eq21 == "recovered") & (tab.class_sustained != "recovered")))
        print(f"  the criteria differ at {differ} cells (recovered by Eq. (21) but not "
              f"sustained: {only})")
    if lm is not None:
        print("with the recovery law: " + ", ".join(f"{k} {v}" for k, v in lm.counts().items()))
    _print_written(written)
    return 0


def _map_boundary(tab, Vs, gam_deg):
    """Per speed: for each gamma0, the smallest |phi0| not recovered (as the maps draw it)."""
    import numpy as np

    from ..maps.recovery import NON_RECOVERY

    nonrec = np.isin(tab.classification, NON_RECOVERY)
    out = []
    g_tab = np.round(np.degrees(tab.gamma), 9)
    for V in Vs:
        phib = []
        for g in np.round(gam_deg, 9):
            m = nonrec & (tab.V == V) & (g_tab == g)
            phib.append(float(np.degrees(np.min(np.abs(tab.phi[m])))) if m.any() else None)
        out.append({"V": V, "gamma0_deg": [float(g) for g in gam_deg], "phi_b_deg": phib})
    return out


# -- sweep -------------------------------------------------------------------

def vary_arg(text: str):
    """argparse type: ``NAME=START:STOP:STEP`` (or ``NAME=VALUE``) for --vary."""
    name, eq, rng = text.partition("=")
    if not eq or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=START:STOP:STEP, got {text!r}")
    return name.strip(), range_arg(rng)


def _int_at_least_1(flag):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
        return v
    parse.__name__ = flag
    return parse


def _scheduler_args(exclusive, group):
    """--scheduler (in the group exclusive with --workers) and --scheduler-timeout:
    the same for map and sweep."""
    exclusive.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                           help="run the chunks on the Dask cluster of this scheduler, one "
                                "kernel thread per Dask thread (needs spiralctl[distributed])")
    group.add_argument("--scheduler-timeout", type=positive_float, default=None, metavar="S",
                       help="with --scheduler: seconds to wait for it (default 10)")


def _scheduler_timeout(args, command):
    """--scheduler-timeout [s] (10 by default), a usage error without --scheduler."""
    if args.scheduler_timeout is not None and args.scheduler is None:
        raise UsageError(f"{command}: --scheduler-timeout needs --scheduler")
    return 10.0 if args.scheduler_timeout is None else args.scheduler_timeout


def _add_sweep(sub):
    p = sub.add_parser("sweep", help="sensitivity of the non-recovery map to the derivatives",
                       description="Classify a grid of gliding turns (as 'spiralctl map') for "
                                   "many aircraft variants: a family in one derivative "
                                   "(--vary Cnb=0.04:0.09:0.005; repeat for one-at-a-time "
                                   "families in several) or Monte Carlo draws with every "
                                   "derivative scaled by 1 + U(-p, p) (--monte-carlo N "
                                   "--perturb p --seed S). Chunks run in-process, on a local "
                                   "process pool (--workers) or on a Dask cluster "
                                   "(--scheduler); each finished chunk is written at once "
                                   "as a CSV part in --out, and --resume continues an "
                                   "interrupted sweep. Prints the boundary of non-recovery "
                                   "at a few gamma0 per variant and the fraction recovered.")
    _grid_args(p.add_argument_group("grid (as 'spiralctl map')"), p)
    _aircraft_arg(p)
    v = p.add_argument_group("variants (default: the aircraft alone)")
    vx = v.add_mutually_exclusive_group()
    vx.add_argument("--vary", type=vary_arg, action="append", metavar="NAME=START:STOP:STEP",
                    help="a family: the constant term of derivative NAME [1/rad] at each "
                         "value of the range; repeat for several derivatives (one at a time)")
    vx.add_argument("--monte-carlo", type=int, metavar="N",
                    help="N random aircraft, each derivative scaled by 1 + U(-p, p)")
    v.add_argument("--perturb", type=finite_float, default=None, metavar="P",
                   help="relative half-width p of the Monte Carlo perturbation, in [0, 1) "
                        "(default 0.2)")
    v.add_argument("--seed", type=int, default=None, metavar="S",
                   help="seed of the Monte Carlo draws (default 0)")
    r = p.add_argument_group("execution and output")
    r.add_argument("--out", metavar="DIR", required=True,
                   help="output directory: manifest.json and parts/part-NNNNNN.csv (one per "
                        "finished chunk; readable while the sweep runs)")
    r.add_argument("--resume", action="store_true",
                   help="continue the interrupted sweep in --out (same options)")
    ex = r.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=_int_at_least_1("--workers"), default=0, metavar="N",
                    help="run the chunks on a local pool of N processes (default: in-process)")
    _scheduler_args(ex, r)
    r.add_argument("--chunk-size", type=_int_at_least_1("--chunk-size"), default=1024,
                   metavar="CELLS", help="cells per chunk (default 1024); part of the sweep's "
                                         "definition")
    r.add_argument("--plot", metavar="FILE.png",
                   help="--vary: the boundary family; otherwise: the fraction of the variants "
                        "recovered over (phi0, gamma0) with boundary percentiles")
    r.add_argument("--no-progress", action="store_true",
                   help="no progress bar (none either when stderr is not a terminal)")
    _json_arg(r)
    return p


def _sweep_spec(args):
    import numpy as np

    from ..errors import InputError
    from ..maps.recovery import grid
    from ..sweep.sweep import SweepSpec, Variant, variants_monte_carlo, variants_vary

    from ..validate import check_size, range_count

    mc = args.monte_carlo is not None
    if not mc and (args.perturb is not None or args.seed is not None):
        raise UsageError("sweep: --perturb and --seed need --monte-carlo")
    Vs = _speeds(args, "sweep")
    try:
        # Sizes from the arithmetic alone, checked before anything is built.
        n_grid = _grid_cells(Vs, args)
        n_var = (1 + sum(range_count(*rg) for _name, rg in args.vary) if args.vary else
                 args.monte_carlo if mc and args.monte_carlo >= 1 else 1)
        check_size(n_var, "variants", "sweep variants")
        check_size(n_var * n_grid, "sweep_cells", f"sweep of {n_var} variant(s) x {n_grid} "
                                                  "cells")
        check_size(math.ceil(n_var * n_grid / args.chunk_size), "chunks",
                   f"sweep in chunks of {args.chunk_size} cells: chunks")
        phi = grid(*args.phi)
        gam = grid(*args.gamma)
        vary = [(name, grid(*rg)) for name, rg in (args.vary or [])]
    except InputError as e:
        raise UsageError(f"sweep: {e}") from None
    ac = _load(args)
    if vary:
        variants = [Variant("nominal")]
        seen = set()
        for name, values in vary:
            if name in seen:
                raise UsageError(f"sweep: --vary {name} given twice")
            seen.add(name)
            variants += variants_vary(ac, name, values)
    elif mc:
        variants = variants_monte_carlo(ac, args.monte_carlo,
                                        0.2 if args.perturb is None else args.perturb,
                                        0 if args.seed is None else args.seed)
    else:
        variants = [Variant("nominal")]
    crit = {"T": args.T, **_batch_model_kw(args, "sweep")}
    if args.criterion != "eq21":  # (eq21 left implicit: the same definition as before)
        crit["criterion"] = args.criterion
    if args.alpha_stall is not None:
        crit["alpha_stall"] = math.radians(args.alpha_stall)
    return SweepSpec(ac, np.array(Vs), np.radians(phi), np.radians(gam),
                     variants=variants, criterion=crit, chunk_size=args.chunk_size)


def _run_sweep(args):
    import time

    from tqdm import tqdm

    from ..sweep.sweep import load, run_sweep

    spec = _sweep_spec(args)
    if args.plot:
        _check_writable(args.plot, "--plot", figure=True)
    bar = []  # made at the first progress call: no bar before an error of the setup

    def progress(n):
        if not bar:
            bar.append(tqdm(total=spec.n_cells, unit="cell", file=sys.stderr,
                            disable=progress_disabled(args.no_progress), desc="sweep",
                            smoothing=0.1))
        bar[0].update(n)

    timeout = _scheduler_timeout(args, "sweep")
    if args.scheduler is not None:
        _quiet_dask()
    t0 = time.perf_counter()
    try:
        info = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                         resume=args.resume, progress=progress,
                         connect_timeout=timeout)
    finally:
        if bar:
            bar[0].close()
    wall = time.perf_counter() - t0
    res = load(args.out)
    where = (f"Dask cluster {args.scheduler}" if args.scheduler is not None else
             f"{args.workers} local worker processes" if args.workers else "this process")
    summary = _sweep_summary(res, spec, args)
    if args.plot:
        from ..plotting.plotting import plot_sweep

        plotted = plot_sweep(res, args.plot, kind="family" if args.vary else "spread")
    if args.json:
        out = {"aircraft": spec.aircraft.name, "variants": len(spec.variants),
               "cells_per_variant": spec.n_grid, "cells": spec.n_cells,
               "chunks": spec.n_chunks, "chunk_size": spec.chunk_size,
               "chunks_run": info["chunks_run"], "chunks_skipped": info["chunks_skipped"],
               "executor": where, "seconds": wall, "counts": res.counts()}
        out.update(summary)
        print_json("sweep", out, {"out": args.out, "plot": plotted if args.plot else None})
        return 0
    print(f"sweep: {len(spec.variants)} variant(s) x {spec.n_grid} cells = {spec.n_cells} "
          f"cells in {spec.n_chunks} chunks of <= {spec.chunk_size} ({info['chunks_run']} run on "
          f"{where} in {wall:.1f} s, {info['chunks_skipped']} already done) -> {_esc(args.out)}")
    print("  classes: " + ", ".join(f"{k} {v}" for k, v in res.counts().items()))
    _print_sweep_summary(summary, spec)
    if args.plot:
        _print_written([plotted])
    return 0


def _quiet_dask():
    """Dask's own log lines (tracebacks of a lost connection) off: errors are one line."""
    import logging

    for name in ("distributed", "tornado", "asyncio"):
        lg = logging.getLogger(name)
        lg.setLevel(logging.CRITICAL + 1)
        lg.propagate = False
    try:  # distributed configures its handlers at import; silence them as well
        import distributed  # noqa: F401

        for name in list(logging.root.manager.loggerDict):
            if name.startswith("distributed"):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    except ImportError:
        pass


#: Most columns of the sweep's boundary table per block of text (wrapped beyond,
#: into blocks of equal size).
SWEEP_COLUMNS_PER_BLOCK = 13
#: At most this many gamma0 columns are printed; with more, an evenly spaced
#: subset (both ends included) is printed and the header says which.
SWEEP_MAX_COLUMNS = 26


def _cols9(values, spec=".4g"):
    return "".join(f"{v:>9{spec}}" if v is not None and math.isfinite(v) else f"{'-':>9}"
                   for v in values)


def _sweep_summary(res, spec, args) -> dict:
    """Boundary per variant at every gamma0 of the grid, slopes, fractions (degrees)."""
    import warnings

    import numpy as np

    from ..sweep.sweep import NON_RECOVERY, boundary

    deg = 180 / math.pi
    nv = len(spec.variants)
    verdict = np.isin(res.classification, ("recovered",) + NON_RECOVERY)
    rec = res.classification == "recovered"
    per_speed = []
    for V in spec.V:
        bnd = np.array([boundary(res, i, V)[1] for i in range(nv)]) * deg
        d = {"V": float(V), "gamma0_deg": [float(g * deg) for g in spec.gamma],
             "phi_b_deg": {spec.variants[i].label: bnd[i] for i in range(nv)}}
        if args.vary:
            d["slope_deg_per_unit"] = {}
            for name, _rg in args.vary:
                idx = [i for i, v in enumerate(spec.variants)
                       if len(v.overrides) == 1 and v.overrides[0][0] == name]
                x = np.array([spec.variants[i].overrides[0][1][0] for i in idx])
                slopes = []
                for c in range(spec.gamma.size):
                    # Only where every member has a boundary in the grid: where one
                    # has none ('-'), the boundary leaves the grid there, and a fit
                    # over the others (often all at the grid's edge) would read 0.
                    y = bnd[idx, c]
                    slopes.append(float(np.polyfit(x, y, 1)[0]) if len(idx) >= 2
                                  and np.all(np.isfinite(y)) and np.ptp(x) > 0 else math.nan)
                d["slope_deg_per_unit"][name] = slopes
        elif nv > 1:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                d["percentiles"] = {str(q): np.nanpercentile(bnd, q, axis=0)
                                    for q in (0, 10, 50, 90, 100)}
        sel = res.V == V
        per_var = np.array([rec[sel & (res.variant == i)].sum() /
                            max(1, verdict[sel & (res.variant == i)].sum()) for i in range(nv)])
        d["fraction_recovered"] = {
            "all": rec[sel].sum() / max(1, verdict[sel].sum()),
            "min": per_var.min(), "median": float(np.median(per_var)), "max": per_var.max()}
        per_speed.append(d)
    return {"boundary": per_speed}


def _every_kth(m: int, most: int) -> list[int]:
    """Indices 0, k, 2k, ... and m - 1 with at most about `most` of them; k divides
    m - 1 when a divisor is near, so that the columns stay evenly spaced."""
    k0 = -(-(m - 1) // (most - 1))
    k = next((k for k in range(k0, 2 * k0 + 1) if (m - 1) % k == 0), k0)
    return sorted(set(range(0, m, k)) | {m - 1})


def _print_sweep_summary(summary, spec):
    nv = len(spec.variants)
    for d in summary["boundary"]:
        V, g = d["V"], d["gamma0_deg"]
        m = len(g)
        if m <= SWEEP_MAX_COLUMNS:
            pick = list(range(m))
            which = f"all {m} gamma0 of the grid"
        else:
            pick = _every_kth(m, SWEEP_MAX_COLUMNS)
            k = pick[1] - pick[0]
            which = (f"{len(pick)} of the {m} gamma0 of the grid (one in {k}"
                     f"{'' if (m - 1) % k == 0 else ', and the last'}); --json gives all")
        labels = list(d["phi_b_deg"])
        rows = [(lab, [d["phi_b_deg"][lab][j] for j in pick], ".4g") for lab in
                (labels if nv <= 25 else [])]
        tail = ""
        for name, sl in d.get("slope_deg_per_unit", {}).items():
            rows.append((f"d phi_b/d {name}", [round(sl[j], 1) + 0.0 if math.isfinite(sl[j])
                                               else math.nan for j in pick], ".1f"))
            tail = ("; slopes in deg per 1/rad, least squares over the family, '-' if a "
                    "member has none")
        for q, v in d.get("percentiles", {}).items():
            rows.append((f"percentile {q}", [v[j] for j in pick], ".4g"))
        w = max([len(r[0]) for r in rows] + [len("gamma0 [deg]")])
        print(f"  boundary of non-recovery phi_b [deg] at V = {V:g} m/s (smallest bank not "
              f"recovered; '-': none in the grid)")
        print(f"    ({which}{tail})")
        nblk = -(-len(pick) // SWEEP_COLUMNS_PER_BLOCK)
        step = -(-len(pick) // nblk)
        for b in range(0, len(pick), step):
            cols = slice(b, b + step)
            print(f"    {'gamma0 [deg]':<{w}}" + _cols9([g[j] for j in pick[cols]]))
            for label, vals, fmt in rows:
                print(f"    {label:<{w}}" + _cols9(vals[cols], fmt))
        f = d["fraction_recovered"]
        print(f"  fraction recovered at V = {V:g} m/s (of the cells with a trim and a verdict): "
              f"{f['all']:.4f} over all variants; per variant min {f['min']:.4f}, median "
              f"{f['median']:.4f}, max {f['max']:.4f}")


# -- reproduce ---------------------------------------------------------------

def _add_reproduce(sub):
    p = sub.add_parser("reproduce", help="write every figure and table of the paper into a folder",
                       description="From the aircraft (default: the shipped Appendix A "
                                   "aircraft), write every figure and table of the paper's "
                                   "analysis that the installed modules can make into DIR, "
                                   "with an index.html that shows them (a figure whose module "
                                   "cannot be imported is listed there as skipped).")
    p.add_argument("--out", metavar="DIR", default="spiralctl-reproduce",
                   help="output folder, created if missing (default: spiralctl-reproduce)")
    _aircraft_arg(p)
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (none either when stderr is not a terminal)")
    _json_arg(p)
    return p


def _run_reproduce(args):
    from ..reproduce.reproduce import ReproduceError, reproduce

    rep = reproduce(args.out, aircraft=_load(args) if args.aircraft else None,
                    progress=not progress_disabled(args.quiet))
    done = [o for o in rep.outcomes if o.files]
    skipped = [o for o in rep.outcomes if o.skipped]
    if args.json:
        print_json("reproduce", {
            "seconds": rep.seconds, "outdir": str(rep.outdir),
            "producers": [{"name": o.producer.name, "title": o.producer.title,
                           "files": [str(f) for f in o.files], "skipped": o.skipped,
                           "error": o.error, "seconds": o.seconds} for o in rep.outcomes]},
            {"index": rep.index})
    else:
        print(f"wrote {len(rep.files)} files for {len(done)} figures/tables in "
              f"{rep.seconds:.1f} s; {len(skipped)} skipped (see the index)")
        print(f"wrote {rep.index}")
    if rep.failed:
        raise ReproduceError("; ".join(f"{o.producer.name} failed: {o.error}"
                                       for o in rep.failed))
    return 0


# -- recover -----------------------------------------------------------------

def _add_recover(sub):
    p = sub.add_parser("recover", help="elevator-only against the designed recovery law",
                       description="From the gliding turn, compare an elevator step (aileron "
                                   "and rudder at trim) with the designed roll-levelling law "
                                   "(LQR on aileron and rudder, alpha-tracking pull-up on the "
                                   "elevator, rate-limited servos; spiralctl.law.law), both on the "
                                   "nonlinear model: time to wings level (|phi| < 5 deg), time "
                                   "to gamma > 0 and rising (Eq. 21), height lost, peak load "
                                   "factor, peak alpha; and the law's closed-loop eigenvalues.")
    _condition_args(p)
    _step_args(p, "elevator-only step")
    _aircraft_arg(p)
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot both time histories and the 3-D flight paths (as paper Fig. 2)")
    _json_arg(p)
    p.add_argument("--delay", type=_nonneg_float, default=None, metavar="S",
                   help="reaction time [s]: the controls as flown (the --de elevator step, "
                        "aileron and rudder at trim) until t = S, then the recovery starts; "
                        "prints the height lost with and without the delay for the law, an "
                        "elevator-only pull and the sequenced pilot (level the wings, then "
                        "pull, with human limits)")
    _model_args(p)
    return p


def _nonneg_float(text: str) -> float:
    """argparse type: a finite float >= 0 (at most 60)."""
    v = finite_float(text)
    if not 0 <= v <= 60:
        raise argparse.ArgumentTypeError(f"must be within [0, 60] s, got {text!r}")
    return v


_DELAY_LABELS = {"law": "recovery law", "elevator": "elevator-only pull",
                 "pilot": "sequenced pilot"}


def _recover_delay(args, law, turn):
    """The --delay comparison: {recoverer: (summary without, summary with the delay)}."""
    from ..law import law as lawmod

    de = math.radians(args.de)
    out = {}
    for rec in lawmod.DELAY_RECOVERERS:
        r0 = lawmod.fly_delayed(law, turn, 0.0, de, args.T, recoverer=rec)
        r1 = lawmod.fly_delayed(law, turn, args.delay, de, args.T, recoverer=rec)
        out[rec] = (lawmod.summary(r0), lawmod.summary(r1))
    return out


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


def _run_recover(args):
    from ..law import law as lawmod
    from ..errors import TrimError
    from ..analysis.simulate import simulate
    from ..model.trim import trim

    _check_horizon(args)
    if args.plot:
        _check_writable(args.plot, "--plot", figure=True)
    if args.delay is not None and args.delay >= args.T:
        raise UsageError(f"recover: --delay {args.delay:g} s must be shorter than the horizon "
                         f"--T {args.T:g} s")
    if args.delay is not None and args.model != "constant-speed":
        raise UsageError("recover --delay is not yet supported with --model speed-free")
    start = _trim_from(args)  # a SpeedFreeTurn with --model speed-free
    turn = getattr(start, "turn", start)
    ac = turn.aircraft
    note = None
    try:
        law = lawmod.design(ac)
    except TrimError:
        law = lawmod.design(ac, turn)
        note = ("the law's design point (the Fig. 4 case) does not trim for this aircraft; "
                "designed at the requested turn instead")
    mkw = {"model": args.model, "thrust": start.thrust_law.kind} \
        if args.model != "constant-speed" else {}
    elev = simulate(turn, math.radians(args.de), args.T, **mkw)
    # the law sees the GlidingTurn; speed free, it flies the law's thrust (LAW_THRUST)
    flown = lawmod.fly(law, turn, args.T, **(dict(mkw, thrust=lawmod.LAW_THRUST) if mkw
                                             else {}))
    eig = lawmod.closed_loop_eigenvalues(law)
    end = trim(ac, turn.V, 0.0, law.params.gamma_ref, climb=True)
    eig_end = lawmod.closed_loop_eigenvalues(law, end)
    wl = lawmod.WINGS_LEVEL
    out = {"V": args.V, "phi0_deg": args.phi, "gamma0_deg": args.gamma, "T": args.T,
           "alpha_stall_deg": math.degrees(ac.alpha_stall),
           "elevator_only": dict(lawmod.summary(elev, wl), d_delta_e_deg=args.de),
           "law": lawmod.summary(flown, wl),
           "design_point": {"V": law.design_turn.V,
                            "phi_deg": math.degrees(law.design_turn.phi),
                            "gamma_deg": math.degrees(law.design_turn.gamma)},
           "K_lateral": law.K.tolist(), "K_elevator": law.K_lon.tolist(),
           "eigenvalues": {k: [[float(z.real), float(z.imag)] for z in v]
                           for k, v in eig.items()},
           "eigenvalues_wings_level": {k: [[float(z.real), float(z.imag)] for z in v]
                                       for k, v in eig_end.items()}}
    if note:
        out["note"] = note
    if mkw:
        out["model"] = args.model
        for key, r in (("elevator_only", elev), ("law", flown)):
            out[key].update(V_min=float(r.V.min()), V_max=float(r.V.max()),
                            overspeed=r.overspeed, overstress=r.overstress)
        out["trim_thrust_N"] = start.thrust
        out["law"]["thrust"] = lawmod.LAW_THRUST
    delay = None
    if args.delay is not None:
        delay = _recover_delay(args, law, turn)
        out["delay"] = {"tau_s": args.delay, "d_delta_e_deg": args.de,
                        **{rec: {"no_delay": a, "delayed": b} for rec, (a, b) in delay.items()}}
    written = []
    if args.plot:
        from ..plotting.plotting import plot_recovery

        written.append(plot_recovery(
            [elev, flown], [f"elevator only ({args.de:+g} deg step)", "recovery law"],
            args.plot, alpha_stall=ac.alpha_stall,
            title=f"Spiral-dive recovery: V = {args.V:g} m/s, phi0 = {args.phi:g} deg, "
                  f"gamma0 = {args.gamma:g} deg"))
    if args.json:
        out["aircraft"] = ac.name
        print_json("recover", out, {"plot": args.plot})
        return 0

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
            ("time to wings level", fmt(e["t_wings_level"]), fmt(w["t_wings_level"]),
             "s (|phi| < 5 deg)"),
            ("time to gamma > 0", fmt(e["t_recovery"]), fmt(w["t_recovery"]),
             "s (and rising)"),
            ("height lost to t*", fmt(e["height_lost_m"], "{:.1f}"),
             fmt(w["height_lost_m"], "{:.1f}"), "m (to the end if no t*)"),
            ("height lost, whole run", fmt(e["height_lost_total_m"], "{:.1f}"),
             fmt(w["height_lost_total_m"], "{:.1f}"), "m"),
            ("peak load factor", fmt(e["load_factor_max"]), fmt(w["load_factor_max"]), "-"),
            ("peak alpha", fmt(e["alpha_max_deg"]), fmt(w["alpha_max_deg"]), "deg")]
    if mkw:
        rows += [("V min / max", f"{e['V_min']:.1f} / {e['V_max']:.1f}",
                  f"{w['V_min']:.1f} / {w['V_max']:.1f}", f"m/s (speed-free; thrust "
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
    print(f"Closed-loop eigenvalues [1/s] (law designed at V = {dp['V']:g} m/s, phi = "
          f"{dp['phi_deg']:g} deg, gamma = {dp['gamma_deg']:g} deg):")
    for key, what in (("lateral", "lateral design model, A - B K"),
                      ("short_period", "elevator design model (alpha, q, integral)"),
                      ("full", "full linear airframe + servos + integrator, at the design turn")):
        print(f"  {what}:")
        print("    " + ", ".join(_fmt_eig(z) for z in eig[key]))
    print(f"  full loop wings level at gamma = {math.degrees(law.params.gamma_ref):g} deg "
          "(where the recovery ends):")
    print("    " + ", ".join(_fmt_eig(z) for z in eig_end["full"]))
    if delay is not None:
        _print_delay(args, delay)
    _print_written(written)
    return 0


def _fmt_eig(z):
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


# -- hq ----------------------------------------------------------------------

def _hq_class(text: str) -> str:
    from ..errors import InputError
    from ..analysis.hq import normalise_class

    try:
        return normalise_class(text)
    except InputError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _add_hq(sub):
    p = sub.add_parser("hq", help="handling-qualities levels of the modes (MIL-F-8785C)",
                       description="Judge the modes of the linear model about the gliding turn "
                                   "against MIL-F-8785C: roll-mode time constant (3.3.1.2, "
                                   "Table VII), spiral time to double (3.3.1.3, Table VIII), "
                                   "Dutch-roll damping, frequency and zeta*wn (3.3.1.1, Table "
                                   "VI), for an aircraft class and flight-phase category; at "
                                   "one condition, or over a V x phi grid (give a "
                                   "start:stop:step range) with --plot. The spiral requirement "
                                   "is stated wings level: in a bank it is applied to the "
                                   "slow lateral mode as an extension, and flagged so.")
    p._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[0-9.eE+\-]*:[0-9.eE+\-:]*$")
    p.add_argument("--V", type=range_arg, default=(DEFAULT_V, DEFAULT_V, 1.0),
                   metavar="M_S|START:STOP:STEP", help=f"speed(s) [m/s] (default {DEFAULT_V:g})")
    p.add_argument("--phi", type=range_arg, default=(0.0, 0.0, 1.0),
                   metavar="DEG|START:STOP:STEP", help="bank angle(s) [deg] (default 0)")
    p.add_argument("--gamma", type=finite_float, default=0.0, metavar="DEG",
                   help="flight-path angle [deg] (default 0: level flight, where the "
                        "requirements are normally shown; the spiral depends on it strongly)")
    p.add_argument("--class", dest="cls", type=_hq_class, default="I", metavar="CLASS",
                   help="aircraft class I, II (= II-L), II-L, II-C, III or IV "
                        "(MIL-F-8785C 1.3; default I, small light airplanes)")
    p.add_argument("--category", type=str.upper, choices=("A", "B", "C"), default="B",
                   help="flight-phase category (MIL-F-8785C 1.5; default B: climb, cruise, "
                        "descent)")
    _aircraft_arg(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot the levels over the V x phi grid, one panel per requirement")
    p.add_argument("--out", metavar="FILE.csv", help="write one row per grid cell as CSV")
    return p


def _hq_value(v, unit):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    if math.isinf(v):
        return "stable"
    return f"{v:.4g}" + ("" if unit == "-" else f" {unit}")


def _run_hq(args):
    import numpy as np

    from ..analysis import hq
    from ..errors import InputError
    from ..maps.recovery import grid
    from ..validate import check_size, range_count

    try:
        # Sizes from the range arithmetic, checked before any grid is built.
        n = check_size(range_count(*args.V) * range_count(*args.phi), "hq_cells",
                       "hq grid (V x phi0) has too many cells")
        Vs, phis = grid(*args.V), grid(*args.phi)
    except InputError as e:
        raise UsageError(f"hq: {e}") from None
    for flag, path in (("--plot", args.plot), ("--out", args.out)):
        if path:
            _check_writable(path, flag)
    ac = _load(args)
    if n == 1 and not (args.plot or args.out):
        from ..model.trim import trim

        turn = trim(ac, float(Vs[0]), math.radians(phis[0]), math.radians(args.gamma))
        a = hq.assess(turn, args.cls, args.category)
        if args.json:
            d = a.as_dict(degrees=True)
            d["aircraft"] = ac.name
            print_json("hq", d)
            return 0
        print(f"Handling qualities (MIL-F-8785C) of {ac.name}, Class {a.cls}, flight-phase "
              f"category {a.category}: V = {Vs[0]:g} m/s, phi0 = {phis[0]:g} deg, "
              f"gamma0 = {args.gamma:g} deg (alpha = {math.degrees(a.alpha):.2f} deg)")
        print(f"  {'quantity':<32} {'mode':<16} {'value':>12}  {'level':<19} "
              f"{'limit met':<14} {'limits L1 / L2 / L3':<28} requirement")
        for j in a.judgements:
            lim = j.limit
            op = ">=" if lim.bound == "min" else "<="
            ls = " / ".join("-" if v is None else f"{v:g}" for v in lim.values)
            u = "" if lim.unit == "-" else f" {lim.unit}"
            print(f"  {hq.QUANTITIES[j.quantity][1]:<32} {j.mode or '-':<16} "
                  f"{_hq_value(j.value, lim.unit):>12}  {hq.LEVEL_NAMES[j.level]:<19} "
                  f"{j.met:<14} {op + ' ' + ls + u:<28} {lim.source}")
        print(f"  Dutch roll overall: {hq.LEVEL_NAMES[a.dutch_roll_level]}; worst of all: "
              f"{hq.LEVEL_NAMES[a.level]}")
        for j in a.judgements:
            if j.note:
                print(f"  note ({hq.QUANTITIES[j.quantity][1]}): {j.note}")
        return 0
    g = hq.assess_grid(ac, Vs, np.radians(phis), math.radians(args.gamma), args.cls,
                       args.category)
    if args.out:
        rows = list(g.rows(degrees=True))
        _write_csv(args.out, {k: np.array([r[k] for r in rows]) for k in rows[0]})
    if args.plot:
        from ..plotting.plotting import plot_hq

        plot_hq(g, args.plot)
    if args.json:
        print_json("hq", {"aircraft": ac.name, "class": g.cls, "category": g.category,
                          "gamma_deg": args.gamma,
                          "limits": {q: {"bound": lim.bound, "values": list(lim.values),
                                         "unit": lim.unit, "requirement": lim.source}
                                     for q, lim in g.limits.items()},
                          "cells": [{k: (None if isinstance(v, float) and math.isnan(v) else
                                         ("inf" if isinstance(v, float) and math.isinf(v)
                                          else v)) for k, v in r.items()}
                                    for r in g.rows(degrees=True)]},
                   {"csv": args.out, "plot": args.plot})
    else:
        print(f"Handling-qualities levels (MIL-F-8785C) of {ac.name}, Class {g.cls}, "
              f"category {g.category}, gamma0 = {args.gamma:g} deg, {n} cells "
              "(level per cell; 0: the turn does not trim; 4: worse than Level 3)")
        for q, (mode, label, unit) in hq.QUANTITIES.items():
            lim = g.limits.get(q)
            print(f"  {label} ({lim.source if lim else ''}):")
            print("    phi [deg] \\ V [m/s] " + " ".join(f"{v:>5g}" for v in Vs))
            for j, p in enumerate(phis):
                print(f"    {p:>20g} " + " ".join(f"{g.levels[q][i, j]:>5d}"
                                                 for i in range(Vs.size)))
    for flag, path in (("csv", args.out), ("plot", args.plot)):
        if path and not args.json:
            print(f"wrote {path}")


# -- import-jsbsim -------------------------------------------------------------

def _alpha_range_arg(text: str):
    """argparse type: ``LOW:HIGH`` alpha range [deg]."""
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"alpha range must be LOW:HIGH in deg, got {text!r}")
    lo, hi = (finite_float(x) for x in parts)
    if not lo < hi:
        raise argparse.ArgumentTypeError(f"alpha range needs LOW < HIGH, got {text!r}")
    return lo, hi


def _load_arg(text: str):
    """argparse type: ``NAME=KG`` (a JSBSim point mass by name or index, weight in kg)."""
    name, eq, kg = text.partition("=")
    if not eq or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=KG, got {text!r}")
    return name.strip(), finite_float(kg)


def _jsbsim_common(p):
    p.add_argument("--altitude", type=finite_float, default=1000.0, metavar="M",
                   help="altitude [m] (default 1000; above 1.1 spans: no ground effect)")
    p.add_argument("--flaps", type=finite_float, default=0.0, metavar="DEG",
                   help="flap setting [deg] (default 0; one file per setting)")
    p.add_argument("--load", type=_load_arg, action="append", metavar="NAME=KG",
                   help="weight of a JSBSim point mass (by name or index) [kg]; repeat")


def _add_import_jsbsim(sub):
    p = sub.add_parser("import-jsbsim", help="an aircraft file from a JSBSim model",
                       description="Probe a JSBSim aircraft (pip install 'spiralctl[jsbsim]') at "
                                   "one speed and altitude, engine off, and write a spiralctl "
                                   "aircraft file: mass, inertias (Ixz too), geometry, limits "
                                   "and every derivative fitted as a polynomial in alpha over "
                                   "the flown alpha range, each key with its provenance note; "
                                   "the file carries that range (a trim outside it warns that "
                                   "the derivatives are extrapolated). "
                                   "Warns, naming the key, on a fit residual above 5 %, a "
                                   "table kink in the range, Ixz/Ixx above 2 %, an "
                                   "asymmetric aircraft (with the equivalent aileron) and a "
                                   "lift still rising at the top of the probe (alpha_stall "
                                   "is then only the probe's edge).")
    p.add_argument("aircraft", metavar="AIRCRAFT", help="JSBSim aircraft name (e.g. c172p)")
    p.add_argument("--out", metavar="FILE.toml", required=True, help="aircraft file to write")
    p.add_argument("--V", type=positive_float, default=35.0, metavar="M_S",
                   help="probe speed [m/s] (default 35)")
    p.add_argument("--alpha", type=_alpha_range_arg, default=None, metavar="LOW:HIGH",
                   help="alpha range of the fit [deg] (default: from the 1-g alpha at V to "
                        "the stall)")
    _jsbsim_common(p)
    p.add_argument("--no-new-terms", action="store_true",
                   help="leave out Ixz, Cy0, Cl0, Cn0 (for a spiralctl that does not know them)")
    _json_arg(p)
    return p


def _loading(args):
    return {n: kg for n, kg in (args.load or [])} or None


def _run_import_jsbsim(args):
    from ..jsbsim.importer import import_jsbsim

    _check_writable(args.out, "--out")
    r = import_jsbsim(args.aircraft, args.out, V=args.V, altitude=args.altitude,
                      flaps_deg=args.flaps, alpha_range_deg=args.alpha, loading=_loading(args),
                      new_terms=not args.no_new_terms)
    lo, hi = (math.degrees(a) for a in r.alpha_range)
    if args.json:
        print_json("import-jsbsim", {
            "aircraft": args.aircraft, "evaluations": r.probe.evaluations,
            "seconds": r.seconds, "alpha_range_deg": [lo, hi],
            "alpha_stall_deg": math.degrees(r.alpha_stall),
            "warnings": [str(w) for w in r.warnings]}, {"out": args.out})
        return 0
    print(f"JSBSim {args.aircraft}: {r.probe.evaluations} evaluations in {r.seconds:.2f} s; "
          f"derivatives fitted over alpha {lo:.1f}..{hi:.1f} deg, alpha_stall "
          f"{math.degrees(r.alpha_stall):.2f} deg, {len(r.warnings)} warning(s)")
    print(f"wrote {args.out}")
    return 0


# -- crosscheck ----------------------------------------------------------------

def _add_crosscheck(sub):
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
    p.add_argument("--aircraft", metavar="FILE", default=None,
                   help="spiralctl aircraft file (default: imported from --jsbsim now, at --V "
                        "and --altitude)")
    p.add_argument("--V", type=positive_float, default=DEFAULT_V, metavar="M_S",
                   help=f"speed [m/s] (default {DEFAULT_V:g})")
    p.add_argument("--phi", type=finite_float, default=DEFAULT_PHI_DEG, metavar="DEG",
                   help=f"bank [deg] (default {DEFAULT_PHI_DEG:g})")
    p.add_argument("--gamma", type=finite_float, default=None, metavar="DEG",
                   help="flight-path angle [deg] (default: JSBSim's free glide at V and bank; "
                        "given, JSBSim is trimmed with the speed-holding force)")
    _step_args(p)
    _jsbsim_common(p)
    p.add_argument("--plot", metavar="FILE.png", help="overlay the three time histories")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    return p


def _run_crosscheck(args):
    from ..jsbsim.crosscheck import crosscheck, match_modes

    from ..model.trim import check_condition

    if args.plot:
        _check_writable(args.plot, "--plot")
    check_condition(args.V, math.radians(args.phi),
                    0.0 if args.gamma is None else math.radians(args.gamma))
    if args.aircraft:
        ac = _load(args)
    else:
        from ..aircraft.aircraft_file import parse_aircraft
        from ..jsbsim.importer import import_jsbsim, loader_knows_new_terms

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = import_jsbsim(args.jsbsim, None, V=args.V, altitude=args.altitude,
                              flaps_deg=args.flaps, loading=_loading(args),
                              new_terms=loader_knows_new_terms())
            ac = parse_aircraft(r.text, f"<{args.jsbsim} imported>")
    cc = crosscheck(ac, args.jsbsim, args.V, math.radians(args.phi),
                    None if args.gamma is None else math.radians(args.gamma),
                    math.radians(args.de), args.T, altitude=args.altitude,
                    loading=_loading(args), flaps_deg=args.flaps)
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
    print("  RMS gap to spiralctl [deg, deg/s]: " + "; ".join(
        f"{lab}: " + ", ".join(f"{n} {d(v):.3g}" for n, v in r.items())
        for lab, r in cc.rms.items()))
    if args.plot:
        print(f"wrote {args.plot}")
    return 0


# -- registry ----------------------------------------------------------------

#: name -> (add parser, run). Order is the order of ``spiralctl --help``.
COMMANDS = {
    "trim": (_add_trim, _run_trim),
    "simulate": (_add_simulate, _run_simulate),
    "eig": (_add_eig, _run_eig),
    "compare-linear": (_add_compare_linear, _run_compare_linear),
    "map": (_add_map, _run_map),
    "sweep": (_add_sweep, _run_sweep),
    "reproduce": (_add_reproduce, _run_reproduce),
    "recover": (_add_recover, _run_recover),
    "hq": (_add_hq, _run_hq),
    "import-jsbsim": (_add_import_jsbsim, _run_import_jsbsim),
    "crosscheck": (_add_crosscheck, _run_crosscheck),
}


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (also used to document the CLI)."""
    p = _Parser(prog="spiralctl",
                description="Flight dynamics and control analysis of the spiral dive of "
                            "light aircraft: trim, nonlinear responses, linear models, "
                            "recovery maps. Degrees at the command line, SI inside.",
                epilog="Run 'spiralctl COMMAND --help' for each command's options. Errors "
                       "exit with code 2.")
    p.add_argument("--version", action=_VersionAction)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser,
                           help="one of the commands below")
    from ..validate import LIMITS  # (numbers only: cheap to import)

    names = ", ".join(k + (" [s]" if k in ("horizon", "scheduler_timeout") else "")
                      for k in LIMITS)
    for name, (add, _run) in COMMANDS.items():
        sp = add(sub)
        sp.add_argument("--limit", type=limit_arg, action="append", metavar="NAME=N",
                        default=None,
                        help=f"raise (or lower) a size limit checked before any work: {names} "
                             "(see spiralctl.validate.LIMITS); repeat for several")
    return p


def limit_arg(text: str):
    """argparse type: ``NAME=VALUE`` for --limit (a limit of :data:`spiralctl.validate.LIMITS`)."""
    from ..validate import LIMITS

    name, eq, val = text.partition("=")
    name = name.strip()
    if not eq:
        raise argparse.ArgumentTypeError(f"expected NAME=N, got {text!r}")
    if name not in LIMITS:
        raise argparse.ArgumentTypeError(f"unknown limit {name!r} (one of "
                                         f"{', '.join(LIMITS)})")
    v = positive_float(val)
    return name, (int(v) if v == int(v) and name not in ("horizon", "scheduler_timeout")
                  and v < 2**62 else v)


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked (reading
    the package's metadata costs about 30 ms of every command's start)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the program's version and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog} {_version()}")
        parser.exit()


def _version():
    try:
        from importlib.metadata import version

        return version("spiralctl")
    except Exception:
        return "unknown"


def main(argv=None) -> int:
    """Entry point of the ``spiralctl`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _WarnOnce()
            code = _run_with_limits(args)
        if sys.stdout is None:  # started with stdout closed: the output went nowhere
            return _error("standard output is closed: the output was lost")
        sys.stdout.flush()  # a full stdout fails here, not at exit
        return code
    except SpiralctlError as e:
        return _error(str(e))
    except KeyboardInterrupt:
        print("spiralctl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. head, which closed early
        _silence_stdout()
        return 0
    except MemoryError:
        return _error("out of memory: the request is too large for this machine (lower a "
                      "size; the limits are in spiralctl.validate.LIMITS)")
    except OSError as e:  # stdout on a full device, or any write not caught nearer
        if e.filename is None:
            _silence_stdout()
        where = f" {e.filename}" if e.filename else " standard output"
        return _error(f"cannot write{where} ({e.strerror or type(e).__name__})")


def _run_with_limits(args):
    from contextlib import nullcontext

    lims = dict(getattr(args, "limit", None) or [])
    if lims:
        from ..validate import raised

        ctx = raised(**lims)
    else:
        ctx = nullcontext()
    with ctx:
        return COMMANDS[args.command][1](args) or 0


class _WarnOnce:
    """warnings.showwarning of a command: one line per distinct message, however
    often it is raised (numpy's or a library's filter changes reset the
    warnings module's own once-per-place record)."""

    def __init__(self):
        self.seen = set()

    def __call__(self, message, category, filename, lineno, file=None, line=None):
        from ..io.output import escape

        text = escape(str(message))
        if text in self.seen:
            return
        self.seen.add(text)
        out = sys.stderr if file is None else file
        if out is not None:
            try:
                out.write(f"spiralctl: warning: {text}\n")
            except OSError:
                pass


def _error(message: str) -> int:
    """Print the one error line (control characters escaped: no forged lines); code 2."""
    from ..io.output import escape

    try:
        if sys.stderr is not None:
            print(f"spiralctl: error: {escape(message)}", file=sys.stderr)
            sys.stderr.flush()
    except (OSError, ValueError):  # stderr full or closed: nowhere to say it
        pass
    return 2


def _silence_stdout():
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _entry():
    sys.exit(main())


if __name__ == "__main__":
    _entry()
