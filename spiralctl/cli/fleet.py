"""``spiralctl fleet``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.jsbsim.fleet.fleet` and renders its
:class:`spiralctl.jsbsim.fleet.FleetResult` (``--json`` is its ``to_dict``, the text its
``to_text``, ``--csv`` its ``columns``).
"""

from __future__ import annotations

import sys

from .common import (check_writable, finite_float, path_arg, print_json, positive_float,
                     progress_arg, quiet_dask, scheduler_timeout_of, UsageError, write_csv)


def _names_arg(text: str):
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        import argparse

        raise argparse.ArgumentTypeError(f"expected NAME,NAME,..., got {text!r}")
    return names


def add_parser(sub):
    p = sub.add_parser("fleet", help="the JSBSim aircraft ranked by the spiral dive",
                       description="For each JSBSim aircraft (default: every installed one), "
                                   "find its 1-g stall speed, import it at 1.3 and 1.6 times "
                                   "that speed and report: the handling-qualities levels of "
                                   "its lateral modes at a 30 deg gliding turn (gamma0 = -5 "
                                   "deg), the bank of non-recovery by elevator only at gamma0 "
                                   "= -5, -10, -20 deg (a map over phi0 = 0..70 deg by 2 deg), "
                                   "whether the recovery law recovers every trimmable cell of "
                                   "that map and its worst height lost, the height lost with a "
                                   "2 s reaction delay from that worst cell, and the "
                                   "cross-check's largest mode gap against JSBSim; on the "
                                   "constant-speed model and, where the file has a drag model, "
                                   "the speed-free model. A refused aircraft gets its one-line "
                                   "reason. Rows are ranked by the boundary bank at gamma0 = "
                                   "-10 deg (constant speed), smallest first. Runs in process, "
                                   "or with --scheduler one task per aircraft on a Dask "
                                   "cluster.")
    p.add_argument("--jsbsim", type=_names_arg, default=None, metavar="NAME,NAME",
                   help="the aircraft (default: every aircraft of the installed JSBSim)")
    p.add_argument("--altitude", type=finite_float, default=1000.0, metavar="M",
                   help="probe and cross-check altitude [m] (default 1000)")
    p.add_argument("--no-crosscheck", action="store_true",
                   help="leave out the cross-check against JSBSim")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--csv", type=path_arg, metavar="FILE", help="write one line per row as CSV")
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="dot chart of the boundary bank per aircraft and speed")
    p.add_argument("--out", type=path_arg, metavar="DIR",
                   help="write one JSON file per aircraft there (DIR/NAME.json), as each is done")
    p.add_argument("--resume", action="store_true",
                   help="with --out: reuse the aircraft files already there that parse, hold "
                        "the expected keys and were computed with the same settings")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run each aircraft as one task on the Dask cluster of this scheduler "
                        "(needs spiralctl[distributed]; its workers need JSBSim)")
    p.add_argument("--scheduler-timeout", type=positive_float, default=None, metavar="S",
                   help="with --scheduler: seconds to wait for it (default 10)")
    progress_arg(p, "progress line per aircraft")
    return p


def run(args):
    from ..errors import InputError
    from ..jsbsim.fleet import fleet

    if args.resume and not args.out:
        raise UsageError("fleet --resume needs --out DIR")
    for flag, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path:
            check_writable(path, flag, figure=flag == "--plot")
    if args.jsbsim is not None:  # (the names checked before any work, as the flag's)
        from ..jsbsim.importer import bundled_aircraft

        known = bundled_aircraft()
        bad = [n for n in args.jsbsim if n not in known]
        if bad:
            raise UsageError(f"fleet --jsbsim: unknown aircraft {', '.join(bad)} (installed: "
                             f"{', '.join(known)})")

    timeout = scheduler_timeout_of(args, "fleet")
    if args.scheduler is not None:
        quiet_dask()

    def progress(name, rows, reused):
        if args.no_progress:
            return
        what = "reused" if reused else (
            "refused" if rows and rows[0]["refused"] is not None else f"{len(rows)} row(s)")
        print(f"spiralctl: fleet: {name}: {what}", file=sys.stderr, flush=True)

    try:
        res = fleet(args.jsbsim, crosscheck=not args.no_crosscheck, altitude=args.altitude,
                    out_dir=args.out, resume=args.resume, progress=progress,
                    scheduler=args.scheduler, connect_timeout=timeout)
    except InputError as e:
        raise UsageError(f"fleet: {e}") from None
    files = {}
    if args.csv:
        files["csv"] = write_csv(args.csv, res.columns(), "--csv")
    if args.plot:
        from ..plotting.plotting import plot_fleet

        files["plot"] = plot_fleet(res, args.plot)
    if args.out:
        files["out"] = args.out
    if args.json:
        print_json("fleet", res.to_dict(), files)
        return 0
    print(res.to_text())
    for k in ("csv", "plot"):
        if k in files:
            print(f"wrote {files[k]}")
    return 0
