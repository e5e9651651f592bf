"""``spiralctl fleet``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.jsbsim.fleet.fleet` and renders its
:class:`spiralctl.jsbsim.fleet.FleetResult` (``--json`` is its ``to_dict``).
"""

from __future__ import annotations

import math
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


def _lvl(hq, key):
    if not isinstance(hq, dict) or key not in hq:
        return "-"
    return str(hq[key])


def _deg(f, tag, g):
    """The boundary [deg], or '>R' (none up to the largest bank flown, R), or '-'."""
    b, r = f[f"{tag}_boundary_{g}_deg"], f[f"{tag}_reach_{g}_deg"]
    if b is not None:
        return f"{b:.0f}"
    return "-" if r is None else f">{r:.0f}"


def _flat(r):
    """One row of the table and the CSV (degrees, metres; None where not computed)."""
    out = {"aircraft": r["aircraft"], "refused": r["refused"] or ""}
    cs = (r.get("models") or {}).get("constant-speed", {})
    sf = (r.get("models") or {}).get("speed-free", {})
    hq = r.get("hq") or {}
    out.update({"speed_factor": r.get("speed_factor"), "V_m_s": r.get("V_m_s"),
                "V_stall_m_s": r.get("V_stall_m_s"),
                "hq_roll_level": hq.get("roll_level"), "hq_spiral_level": hq.get("spiral_level"),
                "hq_dutch_roll_level": hq.get("dutch_roll_level"),
                "hq_error": hq.get("error") or ""})
    for tag, m in (("cs", cs), ("sf", sf)):
        bd, rd = m.get("boundary_deg", {}), m.get("reach_deg", {})
        for g in ("-5", "-10", "-20"):
            out[f"{tag}_boundary_{g}_deg"] = bd.get(g)
        for g in ("-5", "-10", "-20"):
            out[f"{tag}_reach_{g}_deg"] = rd.get(g)
        law = m.get("law", {}) if isinstance(m.get("law"), dict) else {}
        out[f"{tag}_law_recovers_all"] = law.get("recovers_all")
        out[f"{tag}_law_worst_height_lost_m"] = law.get("worst_height_lost_m")
        out[f"{tag}_run"] = bool(m) and "not_run" not in m
        out[f"{tag}_note"] = m.get("not_run") or law.get("error") or ""
    dl = cs.get("delay", {})
    out["cs_delay_height_lost_m"] = dl.get("height_lost_m")
    out["cs_delay_class"] = dl.get("class") or dl.get("not_run") or dl.get("error") or ""
    xc = r.get("crosscheck") or {}
    out["crosscheck_worst_gap_pct"] = (None if xc.get("worst_gap") is None
                                       else 100 * xc["worst_gap"])
    out["crosscheck_worst_mode"] = xc.get("worst_mode") or ""
    out["crosscheck_error"] = xc.get("error") or xc.get("not_run") or ""
    return out


def _csv(path, flat):
    import numpy as np

    cols = {}
    for k in flat[0]:
        vals = [f[k] for f in flat]
        if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
               for v in vals):
            cols[k] = np.array([math.nan if v is None else float(v) for v in vals])
        else:
            cols[k] = ["" if v is None else str(v) for v in vals]
    return write_csv(path, cols, "--csv")


def _yn(v):
    return "-" if v is None else ("yes" if v else "NO")


def _m(v, fmt=".0f"):
    return "-" if v is None else format(v, fmt)


def _print_table(res, flat):
    s = res.settings
    print(f"JSBSim aircraft ranked by the spiral dive: boundary bank of non-recovery by "
          f"elevator only at gamma0 = -10 deg, smallest first ({len(flat)} rows, "
          f"{res.seconds:.0f} s" + (f", {len(res.reused)} aircraft reused" if res.reused else "")
          + ")")
    print(f"  maps: phi0 {math.degrees(s['phi_grid'][0]):g}..{math.degrees(s['phi_grid'][-1]):g}"
          f" deg, gamma0 " + ", ".join(f"{math.degrees(g):g}" for g in s["gammas"])
          + f" deg; HQ at phi0 {math.degrees(s['hq_phi']):g} deg, gamma0 "
          f"{math.degrees(s['hq_gamma']):g} deg; delay {s['tau']:g} s")
    head = (f"  {'#':>2} {'aircraft':<10} {'V/Vs':>4} {'V':>5}  {'HQ R/S/D':<8} "
            f"{'bound -5/-10/-20':>16} {'law all':>7} {'law dh':>6} {'delay dh':>8}  "
            f"{'SF -5/-10/-20':>13} {'SF law':>6} {'SF dh':>5}  {'xcheck gap':<22}")
    print(head)
    print("  " + "-" * (len(head) - 2))
    for i, f in enumerate(flat, 1):
        if f["refused"]:
            print(f"  {i:>2} {f['aircraft']:<10} refused: {f['refused']}")
            continue
        hq = f"{_m(f['hq_roll_level'], 'd')}/{_m(f['hq_spiral_level'], 'd')}/" \
             f"{_m(f['hq_dutch_roll_level'], 'd')}"
        b = "/".join(_deg(f, "cs", g) for g in ("-5", "-10", "-20"))
        if not f["sf_run"]:
            sfb, sfl, sfh = "not run", "-", "-"
        else:
            sfb = "/".join(_deg(f, "sf", g) for g in ("-5", "-10", "-20"))
            sfl, sfh = _yn(f["sf_law_recovers_all"]), _m(f["sf_law_worst_height_lost_m"])
        xg = f["crosscheck_worst_gap_pct"]
        xc = (f"{xg:.1f} % ({f['crosscheck_worst_mode']})" if xg is not None
              else "not run" if f["crosscheck_error"] == "crosscheck off" else "failed (note)")
        print(f"  {i:>2} {f['aircraft']:<10} {f['speed_factor']:>4g} {f['V_m_s']:5.1f}  {hq:<8} "
              f"{b:>16} {_yn(f['cs_law_recovers_all']):>7} "
              f"{_m(f['cs_law_worst_height_lost_m']):>6} {_m(f['cs_delay_height_lost_m']):>8}  "
              f"{sfb:>13} {sfl:>6} {sfh:>5}  {xc}")
    print("  HQ R/S/D: MIL-F-8785C levels of the roll mode, spiral and Dutch roll (Class I, "
          "category B); bound: bank [deg] of the first non-recovery cell, '>R': none up to "
          "R, the largest bank that trims and flies; law all: the law recovers every trimmable cell; dh: its worst height "
          "lost [m]; delay dh: height lost [m] with the delay from that cell; SF: speed-free "
          "model; xcheck gap: largest relative mode gap against JSBSim (constant speed)")
    for f in flat:
        if f["refused"]:
            continue
        seen = []
        xc_err = "" if f["crosscheck_error"] == "crosscheck off" else f["crosscheck_error"]
        for what, n in (("HQ", f["hq_error"]), ("law", f["cs_note"]),
                        ("speed-free", f["sf_note"]), ("xcheck", xc_err)):
            if n and n not in seen:
                seen.append(n)
                print(f"  note {f['aircraft']} {f['speed_factor']:g} V_s, {what}: {n}")


def run(args):
    from ..errors import InputError
    from ..jsbsim.fleet import fleet

    if args.resume and not args.out:
        raise UsageError("fleet --resume needs --out DIR")
    for flag, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path:
            check_writable(path, flag, figure=flag == "--plot")
    if args.jsbsim is not None:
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
    d = res.to_dict()
    flat = [_flat(r) for r in d["rows"]]
    files = {}
    if args.csv:
        files["csv"] = _csv(args.csv, flat)
    if args.plot:
        from ..plotting.plotting import plot_fleet

        files["plot"] = plot_fleet(res, args.plot)
    if args.out:
        files["out"] = args.out
    if args.json:
        print_json("fleet", d, files)
        return 0
    _print_table(res, flat)
    for k in ("csv", "plot"):
        if k in files:
            print(f"wrote {files[k]}")
    return 0
