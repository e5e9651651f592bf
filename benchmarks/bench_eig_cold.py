"""Cold end-to-end wall time of ``spiralctl eig --phi 40`` against its 2 s target.

Each run is a fresh interpreter (the console script), so imports count.
Prints the times of N runs and the ratio of the median to the target.

    python benchmarks/bench_eig_cold.py [N]
"""

import shutil
import statistics
import subprocess
import sys
import time

TARGET = 2.0  # s


def main(n=5):
    exe = shutil.which("spiralctl")
    cmd = [exe] if exe else [sys.executable, "-m", "spiralctl"]
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(cmd + ["eig", "--phi", "40"], check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    print("runs [s]: " + " ".join(f"{t:.3f}" for t in times))
    print(f"median {med:.3f} s, max {max(times):.3f} s; median / target ({TARGET:g} s) = "
          f"{med / TARGET:.2f}")
    return 0 if med < TARGET else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5))
