"""``spiralctl eig``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.analysis.reports.mode_report` and renders its
:class:`spiralctl.analysis.reports.ModeReport` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

from .common import aircraft_arg, condition_args, json_arg, model_args, print_json, trim_from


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


def run(args):
    from ..analysis.reports import mode_report

    rep = mode_report(trim_from(args), args.model)
    if args.json:
        print_json("eig", rep.to_dict())
        return 0
    print(rep.to_text())
    return 0
