"""``spiralctl import-jsbsim``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.jsbsim.import_run.import_run` and renders its
:class:`spiralctl.jsbsim.import_run.ImportRun` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import argparse
import math

from .common import (check_writable, finite_float, jsbsim_args, json_arg, loading, path_arg,
                     positive_float, print_json)


def _alpha_range_arg(text: str):
    """argparse type: ``LOW:HIGH`` alpha range [deg]."""
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"alpha range must be LOW:HIGH in deg, got {text!r}")
    lo, hi = (finite_float(x) for x in parts)
    if not lo < hi:
        raise argparse.ArgumentTypeError(f"alpha range needs LOW < HIGH, got {text!r}")
    return lo, hi


def add_parser(sub):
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
    p.add_argument("--out", type=path_arg, metavar="FILE.toml", required=True, help="aircraft file to write")
    p.add_argument("--V", type=positive_float, default=35.0, metavar="M_S",
                   help="probe speed [m/s] (default 35)")
    p.add_argument("--alpha", type=_alpha_range_arg, default=None, metavar="LOW:HIGH",
                   help="alpha range of the fit [deg] (default: from the 1-g alpha at V to "
                        "the stall)")
    m = p.add_mutually_exclusive_group()
    m.add_argument("--match-bank", type=finite_float, default=None, metavar="DEG",
                   help="fit through JSBSim's values and alpha-slopes at its free gliding turn "
                        "at --V and this bank (its trim alpha, sideslip, rates and surfaces): "
                        "the model's modes there are JSBSim's")
    m.add_argument("--match-alpha", type=finite_float, default=None, metavar="DEG",
                   help="fit through JSBSim's values and alpha-slopes at this alpha (surfaces "
                        "neutral)")
    jsbsim_args(p)
    p.add_argument("--no-new-terms", action="store_true",
                   help="leave out Ixz, Cy0, Cl0, Cn0 (for a spiralctl that does not know them)")
    json_arg(p)
    return p


def run(args):
    from ..jsbsim.import_run import import_run

    check_writable(args.out, "--out")
    rep = import_run(args.aircraft, args.out, V=args.V, altitude=args.altitude,
                     flaps_deg=args.flaps, alpha_range_deg=args.alpha, loading=loading(args),
                     new_terms=not args.no_new_terms, match_alpha_deg=args.match_alpha,
                     match_turn=None if args.match_bank is None
                     else (math.radians(args.match_bank), None))
    if args.json:
        print_json("import-jsbsim", rep.to_dict(), {"out": args.out})
        return 0
    print(rep.to_text())
    print(f"wrote {args.out}")
    return 0
