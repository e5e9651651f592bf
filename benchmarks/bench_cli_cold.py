"""Cold start of the command line, end to end.

Times each command as a fresh process (``python -m spiralctl ...``), several
times, next to a bare ``python -c pass`` measured in the same run as the
reference, and prints the median wall and CPU times. Targets (2-core machine):
``trim``, ``eig --phi 40`` and ``map --help`` at most 0.3 s each. Wall time on a
shared machine is noisy: the CPU time of the child (user + system) is printed
beside it. The children run with the package's bytecode compiled, as an
installation has it (``pip install`` compiles it; an environment that sets
``PYTHONDONTWRITEBYTECODE`` would have every run compile the sources again,
about 0.1 s, which no installed command pays): the environment variable is
left out of theirs, and the first, untimed, run of each command writes it.

    python benchmarks/bench_cli_cold.py [--repeat 5]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

COMMANDS = [
    ["trim", "--V", "35", "--phi", "40", "--gamma", "-11.5"],
    ["eig", "--phi", "40"],
    ["map", "--help"],
    ["simulate"],
]
TARGET = 0.3
#: The children's environment: bytecode written and read, as installed.
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall(argv):
    import resource

    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run(argv, capture_output=True, text=True, env=ENV)
    w = time.perf_counter() - t
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return w, cpu, p.returncode


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    ref = statistics.median(wall([sys.executable, "-c", "pass"])[0] for _ in range(args.repeat))
    print(f"reference  python -c pass: {ref:.3f} s (median of {args.repeat})")
    for cmd in COMMANDS:
        wall([sys.executable, "-m", "spiralctl", *cmd])  # warm the OS and aircraft caches, write bytecode
        times, cpus, codes = zip(*(wall([sys.executable, "-m", "spiralctl", *cmd])
                                   for _ in range(args.repeat)))
        if any(codes):
            print(f"spiralctl {' '.join(cmd)}: exit code {max(codes)} (not available?)")
            continue
        med, cpu = statistics.median(times), statistics.median(cpus)
        target = "" if cmd == ["simulate"] else (
            f"  target <= {TARGET} s: {'met' if med <= TARGET else 'MISSED'}")
        print(f"spiralctl {' '.join(cmd):<36} median wall {med:.3f} s, cpu {cpu:.3f} s "
              f"= {med / ref:.1f}x python startup{target}")


if __name__ == "__main__":
    main()
