"""Every aircraft JSBSim ships through ``spiralctl import-jsbsim`` (and optionally ``crosscheck``).

Runs each command as a fresh process per aircraft and prints one line per
aircraft: the exit code, the wall time, and the outcome (the file written,
or the one-line error). A Python traceback is flagged ``TRACEBACK``; the
exit status is 1 when any run ends in one or with a code other than 0 or 2.

    python benchmarks/jsbsim_fleet_import.py [--V 35] [--crosscheck] [NAME ...]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time


def run(argv, timeout=600):
    t = time.perf_counter()
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return time.perf_counter() - t, None, "", "timed out"
    return time.perf_counter() - t, p.returncode, p.stdout, p.stderr


def outcome(rc, out, err):
    if "Traceback" in err:
        last = [x for x in err.strip().splitlines() if x.strip()][-1]
        return "TRACEBACK " + last
    lines = [x for x in err.splitlines() if x.startswith("spiralctl: error:")]
    if lines:
        return lines[0][len("spiralctl: "):]
    n_warn = sum(1 for x in err.splitlines() if x.startswith("spiralctl: warning:"))
    first = out.strip().splitlines()[0] if out.strip() else ""
    return f"ok, {n_warn} warning(s): {first[:110]}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="aircraft (default: every bundled one)")
    ap.add_argument("--V", type=float, default=35.0, help="probe speed [m/s]")
    ap.add_argument("--crosscheck", action="store_true", help="also run crosscheck at --V")
    args = ap.parse_args()
    from spiralctl.jsbsim.importer import bundled_aircraft

    names = args.names or bundled_aircraft()
    tmp = tempfile.mkdtemp(prefix="jsbsim-fleet-")
    exe = [sys.executable, "-m", "spiralctl"]
    bad = 0
    counts = {}
    for name in names:
        out = os.path.join(tmp, f"{name}.toml")
        cmds = [("import", exe + ["import-jsbsim", name, "--V", f"{args.V:g}", "--out", out])]
        if args.crosscheck:
            cmds.append(("crosscheck", exe + ["crosscheck", "--jsbsim", name,
                                              "--V", f"{args.V:g}"]))
        for what, argv in cmds:
            dt, rc, so, se = run(argv)
            text = outcome(rc, so, se)
            if rc not in (0, 2) or text.startswith("TRACEBACK"):
                bad += 1
            counts[(what, rc)] = counts.get((what, rc), 0) + 1
            print(f"{name:<16} {what:<10} rc={rc!s:<4} {dt:6.2f} s  {text}", flush=True)
    print("; ".join(f"{w} rc={rc}: {n}" for (w, rc), n in sorted(counts.items(), key=str)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
