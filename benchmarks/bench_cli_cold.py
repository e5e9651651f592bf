"""Cold start of the command line, end to end.

Times each command as a fresh process (``python -m spiralctl ...``), several
times, next to a bare ``python -c pass`` measured in the same run as the
reference, and prints the median wall times and their ratio. Target (issues
2 and 3): ``trim`` and ``eig`` under 2 s each on the 2-core CI machine.

    python benchmarks/bench_cli_cold.py [--repeat 5]
"""

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = [
    ["trim", "--V", "35", "--phi", "40", "--gamma", "-11.5"],
    ["eig", "--phi", "40"],
    ["simulate"],
]


def wall(argv):
    t = time.perf_counter()
    p = subprocess.run(argv, capture_output=True, text=True)
    return time.perf_counter() - t, p.returncode


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    ref = statistics.median(wall([sys.executable, "-c", "pass"])[0] for _ in range(args.repeat))
    print(f"reference  python -c pass: {ref:.3f} s (median of {args.repeat})")
    for cmd in COMMANDS:
        times, codes = zip(*(wall([sys.executable, "-m", "spiralctl", *cmd])
                             for _ in range(args.repeat)))
        if any(codes):
            print(f"spiralctl {' '.join(cmd)}: exit code {max(codes)} (not available?)")
            continue
        med = statistics.median(times)
        print(f"spiralctl {' '.join(cmd):<40} median {med:.3f} s  max {max(times):.3f} s  "
              f"= {med / ref:.1f}x python startup  target < 2 s: "
              f"{'met' if max(times) < 2 else 'MISSED'}")


if __name__ == "__main__":
    main()
