"""Hostile waits and horizons: each case runs `python -m spiralctl` in a subprocess
with a 5 s timeout and a 500 MB address-space limit (RLIMIT_AS; one case a lower
one, to make memory run out), and must end with its expected exit code -- 2 with
exactly one line on stderr for an error, 0 with nothing on stderr otherwise.
Prints, per case, the exit code, the seconds, the peak resident memory and
whether stderr was the one error line; exits non-zero if any case fails.

    python benchmarks/bench_hostile_waits.py

Cases: a Dask scheduler address that accepts and never answers, and one that
answers garbage (map and sweep, --scheduler-timeout 0.5); a t* after the last
multiple of the output step; horizons below spiralctl.validate.T_MIN; a map under
a 300 MB limit; a 100 kB value; an implausible idle thrust.
"""

import os
import re
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from hostile_endpoints import Endpoint  # noqa: E402

T_MAX, MB_MAX = 5.0, 500.0
GRID = ["--phi", "20:30:10", "--gamma", "-5:0:5", "--no-progress"]


def run(argv, mb=MB_MAX):
    """(exit code, stderr, seconds, peak RSS [MB]) of ``python -m spiralctl argv``
    under an address-space limit of `mb` MB, killed after T_MAX s (code None)."""
    lim = int(mb * 2**20)

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))

    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "spiralctl", *argv], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, preexec_fn=limit, cwd=ROOT)
    killer = threading.Timer(T_MAX, p.kill)
    killer.start()
    err = p.stderr.read()
    _pid, status, ru = os.wait4(p.pid, 0)
    killer.cancel()
    dt = time.perf_counter() - t0
    code = os.waitstatus_to_exitcode(status)
    return (None if dt > T_MAX else code), err.decode(errors="replace"), dt, ru.ru_maxrss / 1024


def cases(tmp, silent, garbage):
    ac = Path(tmp) / "ac.toml"
    text = (ROOT / "spiralctl" / "data" / "appendix_a.toml").read_text()
    ac.write_text(re.sub(r'^idle_thrust = .*$', 'idle_thrust = "-1e9 N"', text, count=1,
                         flags=re.M))
    sch = ["--scheduler-timeout", "0.5"]
    return [
        ("map, scheduler accepts and never answers", ["map", *GRID, "--scheduler", silent, *sch],
         2, "no answer within"),
        ("sweep, scheduler accepts and never answers",
         ["sweep", *GRID, "--out", f"{tmp}/s1", "--scheduler", silent, *sch], 2,
         "no answer within"),
        ("map, scheduler answers garbage", ["map", *GRID, "--scheduler", garbage, *sch], 2,
         "does not speak Dask's protocol"),
        ("sweep, scheduler answers garbage",
         ["sweep", *GRID, "--out", f"{tmp}/s2", "--scheduler", garbage, *sch], 2,
         "does not speak Dask's protocol"),
        ("simulate, t* after the last 0.02 s sample", ["simulate", "--phi", "20", "--gamma", "-5",
                                                       "--T", "1.219"], 0, None),
        ("simulate --V 339.9 --T 0.31", ["simulate", "--V", "339.9", "--T", "0.31"], 0, None),
        ("simulate --T 0.039 (below T_MIN)", ["simulate", "--T", "0.039"], 2, "at least 0.1 s"),
        ("map --T 1e-9 (below T_MIN)", ["map", *GRID, "--T", "1e-9"], 2, "at least 0.1 s"),
        ("map under a 300 MB address-space limit", ["map", *GRID], 2, "out of memory", 300),
        ("trim --V of 100 kB", ["trim", "--V", "1" * 100_000], 2, "'" + "1" * 60 + "...'"),
        ("aircraft file with idle_thrust = -1e9 N", ["trim", "--aircraft", str(ac)], 2,
         "propulsion.idle_thrust"),
    ]


def main():
    bad = 0
    print(f"{'case':<46} {'code':>4} {'s':>6} {'MB':>6}  stderr")
    with tempfile.TemporaryDirectory() as tmp, Endpoint("silent") as s, \
            Endpoint("garbage") as g:
        for what, argv, want, words, *mb in cases(tmp, s.address, g.address):
            code, err, dt, rss = run(argv, *mb)
            lines = err.strip().count("\n") + 1 if err.strip() else 0
            if want == 2:
                shape = "one line" if lines == 1 else f"{lines} lines"
                ok = code == 2 and lines == 1 and words in err and len(err) < 700
            else:
                shape = "empty" if lines == 0 else f"{lines} lines"
                ok = code == 0 and lines == 0
            ok = ok and dt <= T_MAX and rss <= MB_MAX
            bad += not ok
            print(f"{what[:46]:<46} {str(code):>4} {dt:6.2f} {rss:6.0f}  {shape}"
                  f"{'' if ok else '  FAIL: ' + ' '.join(err.split())[:160]}")
    print(f"{bad} failed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
