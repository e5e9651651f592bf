"""``spiralctl crosscheck``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.jsbsim.crosscheck_run.crosscheck_run` and renders
its :class:`spiralctl.jsbsim.crosscheck_run.CrossCheckRun` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import json
import math

from .common import (aircraft_from, check_writable, DEFAULT_PHI_DEG, DEFAULT_V, finite_float,
                     jsbsim_args, loading, path_arg, positive_float, print_json, print_written,
                     step_args)


def add_parser(sub):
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
    p.add_argument("--aircraft", type=path_arg, metavar="FILE", default=None,
                   help="spiralctl aircraft file (default: imported from --jsbsim now, at --V "
                        "and --altitude, its fits through JSBSim's values and alpha-slopes at "
                        "the turn compared)")
    p.add_argument("--V", type=positive_float, default=DEFAULT_V, metavar="M_S",
                   help=f"speed [m/s] (default {DEFAULT_V:g})")
    p.add_argument("--phi", type=finite_float, default=DEFAULT_PHI_DEG, metavar="DEG",
                   help=f"bank [deg] (default {DEFAULT_PHI_DEG:g})")
    p.add_argument("--gamma", type=finite_float, default=None, metavar="DEG",
                   help="flight-path angle [deg] (default: JSBSim's free glide at V and bank; "
                        "given, JSBSim is trimmed with the speed-holding force)")
    step_args(p)
    jsbsim_args(p)
    p.add_argument("--model", choices=("constant-speed", "speed-free"), default="constant-speed",
                   help="spiralctl's flight model: constant-speed (default; JSBSim linearised at "
                        "constant speed) or speed-free (spiralctl's speed-free model, its thrust "
                        "held at the trim value at JSBSim's glide; JSBSim linearised with V a "
                        "state; needs a drag model)")
    p.add_argument("--plot", type=path_arg, metavar="FILE.png", help="overlay the three time histories")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    return p


def run(args):
    from ..jsbsim.crosscheck_run import crosscheck_run

    if args.plot:
        check_writable(args.plot, "--plot")
    res = crosscheck_run(args.jsbsim, args.V, math.radians(args.phi),
                         None if args.gamma is None else math.radians(args.gamma),
                         math.radians(args.de), args.T,
                         aircraft=aircraft_from(args) if args.aircraft else None,
                         altitude=args.altitude, loading=loading(args), flaps_deg=args.flaps,
                         model=args.model)
    if args.plot:
        from ..plotting.plotting import plot_crosscheck

        plot_crosscheck(res.check, args.plot)
    if args.json:
        print_json("crosscheck", json.loads(json.dumps(res.to_dict(), default=float)),
                   {"plot": args.plot})
        return 0
    print(res.to_text())
    print_written([args.plot] if args.plot else [])
    return 0
