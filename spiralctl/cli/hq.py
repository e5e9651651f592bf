"""``spiralctl hq``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.analysis.reports.hq_report` and renders its
:class:`spiralctl.analysis.reports.HQReport` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import argparse
import re

from .common import (aircraft_arg, aircraft_from, check_writable, DEFAULT_V, finite_float,
                     path_arg, print_json, print_written, range_arg, UsageError, write_csv)


def _hq_class(text: str) -> str:
    from ..analysis.hq import normalise_class
    from ..errors import InputError

    try:
        return normalise_class(text)
    except InputError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_parser(sub):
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
    aircraft_arg(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="plot the levels over the V x phi grid, one panel per requirement")
    p.add_argument("--out", type=path_arg, metavar="FILE.csv", help="write one row per grid cell as CSV")
    return p


def run(args):
    from ..analysis.reports import hq_report
    from ..errors import InputError
    from ..maps.recovery import grid
    from ..validate import check_size, range_count

    try:
        # Sizes from the range arithmetic, checked before any grid is built.
        check_size(range_count(*args.V) * range_count(*args.phi), "hq_cells",
                   "hq grid (V x phi0) has too many cells")
        Vs, phis = grid(*args.V), grid(*args.phi)
    except InputError as e:
        raise UsageError(f"hq: {e}") from None
    for flag, path in (("--plot", args.plot), ("--out", args.out)):
        if path:
            check_writable(path, flag)
    rep = hq_report(aircraft_from(args), Vs, phis, args.gamma, args.cls, args.category,
                    grid=bool(args.plot or args.out))
    if args.out:
        write_csv(args.out, rep.columns())
    if args.plot:
        from ..plotting.plotting import plot_hq

        plot_hq(rep.grid, args.plot)
    if args.json:
        print_json("hq", rep.to_dict(), {"csv": args.out, "plot": args.plot})
        return 0
    print(rep.to_text())
    print_written([p for p in (args.out, args.plot) if p])
    return 0
