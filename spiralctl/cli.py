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
import sys
import warnings

from .errors import SpiralctlError

__all__ = ["main", "build_parser", "COMMANDS"]

#: The paper's Fig. 4 case: the defaults of every single-condition command.
DEFAULT_V, DEFAULT_PHI_DEG, DEFAULT_GAMMA_DEG, DEFAULT_DE_DEG = 35.0, 40.0, -11.5, -5.0


class UsageError(SpiralctlError):
    """A command-line argument that cannot be parsed."""


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line with exit code 2."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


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


def _load(args):
    from .aircraft import load_aircraft

    return load_aircraft(args.aircraft)


def _trim_from(args):
    from .trim import trim

    ac = _load(args)
    return trim(ac, args.V, math.radians(args.phi), math.radians(args.gamma))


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
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    return p


_TRIM_ROWS = (
    ("alpha", "deg"), ("beta", "deg"), ("theta", "deg"), ("psi_dot", "deg/s"),
    ("p", "deg/s"), ("q", "deg/s"), ("r", "deg/s"), ("delta_e", "deg"), ("delta_a", "deg"),
    ("delta_r", "deg"), ("load_factor", "-"), ("turn_radius", "m"), ("Cs", "- (Eq. 17)"),
    ("Cl_alpha", "1/rad (Eq. 13)"), ("residual", "-"), ("iterations", "-"),
)


def _run_trim(args):
    t = _trim_from(args)
    d = t.as_dict(degrees=True)
    if args.json:
        d["aircraft"] = t.aircraft.name
        print(json.dumps(d, indent=2))
        return 0
    rows = [(k, d.get(k + "_deg", d.get(k)), unit) for k, unit in _TRIM_ROWS]
    _print_table(rows, f"Equilibrium gliding turn of {t.aircraft.name}: V = {args.V:g} m/s, "
                       f"phi0 = {args.phi:g} deg, gamma0 = {args.gamma:g} deg")
    return 0


# -- simulate ----------------------------------------------------------------

def _add_simulate(sub):
    p = sub.add_parser("simulate", help="nonlinear response to an elevator step",
                       description="Integrate the nonlinear model (Eqs. 1-8) from the gliding "
                                   "turn after an elevator step (aileron and rudder held at "
                                   "trim); print min/max gamma, final phi and whether it "
                                   "recovered by the criterion of Eq. (21).")
    _condition_args(p)
    p.add_argument("--de", type=finite_float, default=DEFAULT_DE_DEG, metavar="DEG",
                   help=f"elevator step [deg], negative = nose-up pull (default "
                        f"{DEFAULT_DE_DEG:g})")
    p.add_argument("--T", type=positive_float, default=20.0, metavar="S",
                   help="horizon [s] (default 20)")
    _aircraft_arg(p)
    p.add_argument("--csv", metavar="FILE", help="write the time histories (deg, deg/s) as CSV")
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot alpha, q, beta, p, r, phi, theta, gamma (as paper Figs. 4-5)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    return p


def _check_writable(path, flag):
    import os

    d = os.path.dirname(os.path.abspath(path)) or "."
    if os.path.isdir(path):
        raise UsageError(f"{flag} {path}: is a directory")
    if not os.path.isdir(d):
        raise UsageError(f"{flag} {path}: directory {d} does not exist")
    if not os.access(d, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise UsageError(f"{flag} {path}: not writable")


def _run_simulate(args):
    import numpy as np

    from .simulate import simulate

    for flag, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path:
            _check_writable(path, flag)
    t = _trim_from(args)
    r = simulate(t, math.radians(args.de), args.T)
    deg = np.degrees
    summary = {
        "V": args.V, "phi0_deg": args.phi, "gamma0_deg": args.gamma, "d_delta_e_deg": args.de,
        "T": args.T, "status": r.status, "message": r.message,
        "t_end": float(r.t[-1]),
        "gamma_min_deg": float(deg(r.gamma.min())), "gamma_max_deg": float(deg(r.gamma.max())),
        "phi_final_deg": float(deg(r.phi[-1])), "alpha_max_deg": float(deg(r.alpha.max())),
        "load_factor_max": float(r.load_factor.max()),
        "recovered": bool(r.recovered), "t_recovery": r.t_recovery,
        "height_lost_m": r.height_lost,
    }
    if args.csv:
        _write_csv(args.csv, r.columns(degrees=True))
    if args.plot:
        from .plotting import plot_response

        plot_response(r, args.plot)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    verdict = (f"RECOVERED at t* = {r.t_recovery:.2f} s (gamma > 0 and rising, Eq. 21)"
               if r.recovered else "NOT RECOVERED by the criterion of Eq. (21)")
    rows = [("status", r.status, ""), ("gamma min", summary["gamma_min_deg"], "deg"),
            ("gamma max", summary["gamma_max_deg"], "deg"),
            ("phi final", summary["phi_final_deg"], "deg"),
            ("alpha max", summary["alpha_max_deg"], "deg"),
            ("load factor max", summary["load_factor_max"], "-"),
            ("height lost", summary["height_lost_m"], "m (to t*, or to the end)")]
    _print_table(rows, f"Elevator step {args.de:+g} deg from V = {args.V:g} m/s, phi0 = "
                       f"{args.phi:g} deg, gamma0 = {args.gamma:g} deg, T = {args.T:g} s")
    if r.status != "completed":
        print(f"  note: {r.message}")
    print(verdict)
    for flag, path in (("csv", args.csv), ("plot", args.plot)):
        if path:
            print(f"wrote {path}")
    return 0


def _write_csv(path, cols):
    import csv

    names = list(cols)
    n = len(cols[names[0]])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for i in range(n):
            w.writerow([f"{float(cols[k][i]):.10g}" for k in names])


# -- recover -----------------------------------------------------------------

def _add_recover(sub):
    p = sub.add_parser("recover", help="elevator-only against the designed recovery law",
                       description="From the gliding turn, compare an elevator step (aileron "
                                   "and rudder at trim) with the designed roll-levelling law "
                                   "(LQR on aileron and rudder, alpha-tracking pull-up on the "
                                   "elevator, rate-limited servos; spiralctl.law), both on the "
                                   "nonlinear model: time to wings level (|phi| < 5 deg), time "
                                   "to gamma > 0 and rising (Eq. 21), height lost, peak load "
                                   "factor, peak alpha; and the law's closed-loop eigenvalues.")
    _condition_args(p)
    p.add_argument("--de", type=finite_float, default=DEFAULT_DE_DEG, metavar="DEG",
                   help=f"elevator-only step [deg], negative = nose-up pull (default "
                        f"{DEFAULT_DE_DEG:g})")
    p.add_argument("--T", type=positive_float, default=20.0, metavar="S",
                   help="horizon [s] (default 20)")
    _aircraft_arg(p)
    p.add_argument("--plot", metavar="FILE.png",
                   help="plot both time histories and the 3-D flight paths (as paper Fig. 2)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    return p


def _recover_summary(r, wings_level):
    import numpy as np

    lvl = np.flatnonzero(np.abs(r.phi) < wings_level)
    return {"status": r.status, "recovered": bool(r.recovered), "t_recovery": r.t_recovery,
            "t_wings_level": float(r.t[lvl[0]]) if lvl.size else None,
            "height_lost_m": r.height_lost, "load_factor_max": float(r.load_factor.max()),
            "alpha_max_deg": math.degrees(float(r.alpha.max())),
            "phi_final_deg": math.degrees(float(r.phi[-1])),
            "gamma_final_deg": math.degrees(float(r.gamma[-1])), "message": r.message}


def _run_recover(args):
    from . import law as lawmod
    from .errors import TrimError
    from .simulate import simulate
    from .trim import trim

    if args.plot:
        _check_writable(args.plot, "--plot")
    turn = _trim_from(args)
    ac = turn.aircraft
    note = None
    try:
        law = lawmod.design(ac)
    except TrimError:
        law = lawmod.design(ac, turn)
        note = ("the law's design point (the Fig. 4 case) does not trim for this aircraft; "
                "designed at the requested turn instead")
    elev = simulate(turn, math.radians(args.de), args.T)
    flown = lawmod.fly(law, turn, args.T)
    eig = lawmod.closed_loop_eigenvalues(law)
    end = trim(ac, turn.V, 0.0, law.params.gamma_ref)
    eig_end = lawmod.closed_loop_eigenvalues(law, end)
    wl = lawmod.WINGS_LEVEL
    out = {"V": args.V, "phi0_deg": args.phi, "gamma0_deg": args.gamma, "T": args.T,
           "alpha_stall_deg": math.degrees(ac.alpha_stall),
           "elevator_only": dict(_recover_summary(elev, wl), d_delta_e_deg=args.de),
           "law": _recover_summary(flown, wl),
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
    if args.plot:
        from .plotting import plot_recovery

        plot_recovery([elev, flown], [f"elevator only ({args.de:+g} deg step)", "recovery law"],
                      args.plot, alpha_stall=ac.alpha_stall,
                      title=f"Spiral-dive recovery: V = {args.V:g} m/s, phi0 = {args.phi:g} deg, "
                            f"gamma0 = {args.gamma:g} deg")
    if args.json:
        print(json.dumps(out, indent=2))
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
            ("time to wings level", fmt(e["t_wings_level"]), fmt(w["t_wings_level"]),
             "s (|phi| < 5 deg)"),
            ("time to gamma > 0", fmt(e["t_recovery"]), fmt(w["t_recovery"]),
             "s (and rising)"),
            ("height lost", fmt(e["height_lost_m"], "{:.1f}"), fmt(w["height_lost_m"], "{:.1f}"),
             "m (to t*, or to the end)"),
            ("peak load factor", fmt(e["load_factor_max"]), fmt(w["load_factor_max"]), "-"),
            ("peak alpha", fmt(e["alpha_max_deg"]), fmt(w["alpha_max_deg"]), "deg")]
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
    if args.plot:
        print(f"wrote {args.plot}")
    return 0


def _fmt_eig(z):
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


# -- registry ----------------------------------------------------------------

#: name -> (add parser, run). Order is the order of ``spiralctl --help``.
COMMANDS = {
    "trim": (_add_trim, _run_trim),
    "simulate": (_add_simulate, _run_simulate),
    "recover": (_add_recover, _run_recover),
}


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (also used to document the CLI)."""
    p = _Parser(prog="spiralctl",
                description="Flight dynamics and control analysis of the spiral dive of "
                            "light aircraft: trim, nonlinear responses, linear models, "
                            "recovery maps. Degrees at the command line, SI inside.",
                epilog="Run 'spiralctl COMMAND --help' for each command's options. Errors "
                       "exit with code 2.")
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser,
                           help="one of the commands below")
    for name, (add, _run) in COMMANDS.items():
        add(sub)
    return p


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
            warnings.formatwarning = lambda msg, cat, *a, **k: f"spiralctl: warning: {msg}\n"
            return COMMANDS[args.command][1](args) or 0
    except SpiralctlError as e:
        print(f"spiralctl: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("spiralctl: interrupted", file=sys.stderr)
        return 130


def _entry():
    sys.exit(main())


if __name__ == "__main__":
    _entry()
