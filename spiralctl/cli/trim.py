"""``spiralctl trim``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.analysis.reports.trim_report` and renders its
:class:`spiralctl.analysis.reports.TrimReport` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import math

from .common import (aircraft_arg, condition_args, finite_float, json_arg, model_args,
                     print_json, trim_from, UsageError)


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


def run(args):
    from ..analysis.reports import trim_report

    if args.model == "speed-free" and args.de is not None:
        raise UsageError("trim --de (the post-pull equilibrium) is not yet supported with "
                         "--model speed-free")
    rep = trim_report(trim_from(args), None if args.de is None else math.radians(args.de))
    if args.json:
        out = rep.to_dict()
        if "post_pull" in out:  # (the step echoed as given, not turned back into degrees)
            out["post_pull"]["d_delta_e_deg"] = args.de
        print_json("trim", out)
        return 0
    print(rep.to_text())
    return 0
