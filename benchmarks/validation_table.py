"""The cross-check table of the validation page, measured: ``docs/validation_crosscheck.csv``.

For each aircraft of :data:`CASES` (JSBSim's installed aircraft) and each of
spiralctl's flight models (constant speed, speed free), import the aircraft
at the case's speed and cross-check it (:func:`spiralctl.jsbsim.crosscheck.crosscheck`,
as ``spiralctl crosscheck --jsbsim NAME --V V --phi PHI --de DE --model MODEL``
does): JSBSim's free glide at V and bank, the elevator step, 20 s. One CSV
row per aircraft and model: each mode's gap to JSBSim's own linearisation
(real part, imaginary part, in % of JSBSim's), the RMS gaps of the responses
to JSBSim with the speed held and with the speed free, and where a run ends
early and why. An aircraft the import or the cross-check refuses gets the
refusal message instead. Nothing is typed in by hand: the page includes the
CSV this script writes, with the JSBSim version it ran on.

Usage (from the repository root)::

    python benchmarks/validation_table.py            # writes docs/validation_crosscheck.{csv,txt}
    python benchmarks/validation_table.py --out FILE.csv --only c172p
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

#: (JSBSim name, V [m/s], bank [deg], elevator step [deg]): the conditions of
#: spiralctl.jsbsim.crosscheck.FLEET, the c172r and c182 again at 45 m/s (at 40 m/s
#: and 40 deg the import matched at the turn is refused), and the sgs126 glider at 25 m/s.
CASES = (
    ("c172p", 35.0, 40.0, -5.0),
    ("c172r", 40.0, 40.0, -5.0),
    ("c182", 40.0, 40.0, -5.0),
    ("c172r", 45.0, 40.0, -5.0),
    ("c182", 45.0, 40.0, -5.0),
    ("pa28", 45.0, 40.0, -5.0),
    ("c310", 60.0, 40.0, -5.0),
    ("J3Cub", 30.0, 30.0, -3.0),
    ("sgs126", 25.0, 30.0, -3.0),
)
MODELS = ("constant-speed", "speed-free")
T = 20.0
ALTITUDE = 1000.0
COLUMNS = ("aircraft", "model", "V [m/s]", "phi0 [deg]", "gamma0 [deg]", "step [deg]",
           "speed free: spiralctl trim thrust [N]",
           "mode gaps to JSBSim [%] (re, im)", "RMS gap to JSBSim speed held [deg, deg/s]",
           "RMS gap to JSBSim speed free [deg, deg/s]", "runs")


def _gaps(cc):
    from spiralctl.jsbsim.crosscheck import mode_gaps

    out = []
    for a, b, gre, gim in mode_gaps(cc.modes_jsbsim, cc.modes_spiralctl):
        if b is None:
            out.append(f"{a.name} (no match)")
            continue
        out.append(f"{a.name} {gre * 100:.1f}" + (f", {gim * 100:.1f}" if gim is not None else ""))
    return "; ".join(out)


def _rms(cc, label):
    r, w = cc.rms[label], cc.rms_window[label]
    txt = ", ".join(f"{n} {math.degrees(v):.3g}" for n, v in r.items())
    return txt + (f" (over 0..{w:.2f} s only)" if w < cc.T - 1e-6 else "")


def _runs(cc):
    notes = []
    for label, sm in cc.summaries.items():
        if sm["ended_early"] or sm["t_alpha_stall"] is not None or sm["t_bank_beyond_90"]:
            notes.append(f"{label}: {sm['end']}")
    return "; ".join(notes) if notes else f"all three run the {cc.T:g} s"


def one(name, V, phi, de, model):
    """One row: the cross-check's numbers, or the refusal message."""
    from spiralctl.aircraft.aircraft_file import parse_aircraft
    from spiralctl.errors import SpiralctlError
    from spiralctl.jsbsim.crosscheck import crosscheck
    from spiralctl.jsbsim.importer import import_jsbsim, loader_knows_new_terms

    row = dict.fromkeys(COLUMNS, "n/a")
    row.update({"aircraft": name, "model": model, "V [m/s]": f"{V:g}", "phi0 [deg]": f"{phi:g}",
                "step [deg]": f"{de:g}"})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = import_jsbsim(name, None, V=V, altitude=ALTITUDE,
                              new_terms=loader_knows_new_terms(),
                              match_turn=(math.radians(phi), None))
            ac = parse_aircraft(r.text, f"<{name} imported>")
        cc = crosscheck(ac, name, V, math.radians(phi), None, math.radians(de), T,
                        altitude=ALTITUDE, model=model)
    except SpiralctlError as e:
        row["mode gaps to JSBSim [%] (re, im)"] = "refused: " + " ".join(str(e).split())
        return row
    held, free = "JSBSim, speed held", "JSBSim, speed free"
    row.update({"gamma0 [deg]": f"{math.degrees(cc.jsbsim_trim.gamma):.2f}",
                "speed free: spiralctl trim thrust [N]": ("n/a" if cc.thrust is None
                                                           else f"{cc.thrust:.1f}"),
                "mode gaps to JSBSim [%] (re, im)": _gaps(cc),
                "RMS gap to JSBSim speed held [deg, deg/s]": _rms(cc, held),
                "RMS gap to JSBSim speed free [deg, deg/s]": _rms(cc, free),
                "runs": _runs(cc)})
    return row


def _write(path, fill):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        fill(f)
    os.replace(tmp, path)


def main(argv=None):
    import jsbsim

    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(here, "docs", "validation_crosscheck.csv"))
    ap.add_argument("--only", default=None, help="NAME,NAME: only these aircraft")
    args = ap.parse_args(argv)
    only = None if args.only is None else set(args.only.split(","))
    rows = []
    t0 = time.monotonic()
    for name, V, phi, de in CASES:
        if only is not None and name not in only:
            continue
        for model in MODELS:
            t1 = time.monotonic()
            rows.append(one(name, V, phi, de, model))
            print(f"{name} {model}: {time.monotonic() - t1:.1f} s: "
                  f"{rows[-1]['mode gaps to JSBSim [%] (re, im)']}", file=sys.stderr)
    def table(f):
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)

    _write(args.out, table)
    stamp = os.path.splitext(args.out)[0] + ".txt"
    _write(stamp, lambda f: f.write(
        f"Measured by ``benchmarks/validation_table.py`` with JSBSim {jsbsim.__version__} on "
        f"{time.strftime('%Y-%m-%d', time.gmtime())} (T = {T:g} s, altitude {ALTITUDE:g} m, "
        f"{len(rows)} rows in {time.monotonic() - t0:.0f} s).\n"))
    print(f"wrote {args.out} ({len(rows)} rows, {time.monotonic() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
