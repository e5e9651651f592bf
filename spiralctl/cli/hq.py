"""``spiralctl hq``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import argparse
import math
import re

from .common import (aircraft_arg, aircraft_from, check_writable, DEFAULT_V, finite_float,
                     path_arg, print_json, range_arg, UsageError, write_csv)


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


def _hq_value(v, unit):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    if math.isinf(v):
        return "stable"
    return f"{v:.4g}" + ("" if unit == "-" else f" {unit}")


def run(args):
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
            check_writable(path, flag)
    ac = aircraft_from(args)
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
        write_csv(args.out, {k: np.array([r[k] for r in rows]) for k in rows[0]})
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
