"""``spiralctl reproduce``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.reproduce.reproduce.reproduce` and renders its
:class:`spiralctl.reproduce.reproduce.Report` (``--json`` is its ``to_dict``); a producer
that failed ends the command with the report's error.
"""

from __future__ import annotations

from .common import (aircraft_arg, aircraft_from, json_arg, path_arg, print_json, progress_arg,
                     progress_disabled)


def add_parser(sub):
    p = sub.add_parser("reproduce", help="write every figure and table of the paper into a folder",
                       description="From the aircraft (default: the shipped Appendix A "
                                   "aircraft), write every figure and table of the paper's "
                                   "analysis that the installed modules can make into DIR, "
                                   "with an index.html that shows them (a figure whose module "
                                   "cannot be imported is listed there as skipped).")
    p.add_argument("--out", type=path_arg, metavar="DIR", default="spiralctl-reproduce",
                   help="output folder, created if missing (default: spiralctl-reproduce)")
    aircraft_arg(p)
    progress_arg(p)
    json_arg(p)
    return p


def run(args):
    from ..reproduce.reproduce import reproduce

    rep = reproduce(args.out, aircraft=aircraft_from(args) if args.aircraft else None,
                    progress=not progress_disabled(args.no_progress))
    if args.json:  # (a failure is in the one JSON object; the error line follows on stderr)
        print_json("reproduce", rep.to_dict(), {"index": rep.index})
    else:
        print(rep.to_text())
    if rep.error is not None:
        raise rep.error
    return 0
