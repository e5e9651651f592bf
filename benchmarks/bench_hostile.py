"""Hostile inputs: each must end with exit code 2 and one line on stderr, within 5 s
and 500 MB (the bounds of the hardening work). Prints, per input, the exit code,
the stderr line count, the wall time and the peak resident memory of the
process, and their ratios to the bounds (a ratio > 1 fails).

    python benchmarks/bench_hostile.py

Uses every row of tests/catalogue.py plus the sweep-store damage of
tests/sweep/test_store.py run through the command line (there a one-line warning and
exit code 0 after recomputing is the expected outcome).
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from catalogue import ROWS, prepare  # noqa: E402

T_MAX, MB_MAX = 5.0, 500.0


def run(argv):
    """(exit code, stderr, seconds, peak RSS [MB]) of ``python -m spiralctl argv``."""
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "spiralctl", *argv], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    err = p.stderr.read()
    _pid, status, ru = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, err.decode(errors="replace"), dt, ru.ru_maxrss / 1024


def main():
    worst_t = worst_m = 0.0
    bad = 0
    print(f"{'input':<48} {'code':>4} {'lines':>5} {'s':>6} {'MB':>6} {'t/5s':>5} {'MB/500':>6}")
    for what, argv, edit, _exp in ROWS:
        with tempfile.TemporaryDirectory() as tmp:
            f = prepare(edit, tmp)
            args = [a.replace("{file}", str(f)).replace("{tmp}", tmp) for a in argv]
            code, err, dt, mb = run(args)
        lines = err.strip().count("\n") + 1 if err.strip() else 0
        ok = code == 2 and lines == 1 and dt <= T_MAX and mb <= MB_MAX
        bad += not ok
        worst_t, worst_m = max(worst_t, dt), max(worst_m, mb)
        print(f"{what[:48]:<48} {code:>4} {lines:>5} {dt:6.2f} {mb:6.0f} {dt / T_MAX:5.2f} "
              f"{mb / MB_MAX:6.2f}{'' if ok else '  FAIL'}")
    # The sweep store: damage a part, resume through the command line.
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s"
        base = ["sweep", "--phi", "20:40:20", "--gamma", "-10:0:10", "--T", "3", "--chunk-size",
                "2", "--no-progress", "--out", str(out)]
        run(base)
        ref = {p.name: p.read_bytes() for p in (out / "parts").glob("part-*.csv")}
        for what, damage in (("sweep part truncated, --resume", lambda p: p.write_bytes(
                p.read_bytes()[:100])), ("sweep part deleted, --resume", lambda p: p.unlink())):
            damage(out / "parts" / "part-000001.csv")
            code, err, dt, mb = run(base + ["--resume"])
            same = {p.name: p.read_bytes() for p in (out / "parts").glob("part-*.csv")} == ref
            ok = code == 0 and same and dt <= T_MAX and mb <= MB_MAX
            bad += not ok
            verdict = "recomputed, same bytes" if same else "DIFFERENT"
            print(f"{what:<48} {code:>4} {err.count(chr(10)):>5} {dt:6.2f} {mb:6.0f} "
                  f"{dt / T_MAX:5.2f} {mb / MB_MAX:6.2f}  {verdict}{'' if ok else '  FAIL'}")
        shutil.rmtree(out, ignore_errors=True)
    print(f"{len(ROWS) + 2} inputs: worst time {worst_t:.2f} s ({worst_t / T_MAX:.2f} of 5 s), "
          f"worst peak memory {worst_m:.0f} MB ({worst_m / MB_MAX:.2f} of 500 MB); {bad} failed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
