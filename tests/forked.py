"""Run the command-line entry point in a forked child, with limits.

:func:`run_forked` runs :func:`spiralctl.cli.main` in a child process forked
from the test process: the imports (and the compiled kernel) are paid once,
so a bad-input case costs milliseconds instead of an interpreter start, and
the child has an address-space limit and a deadline, so a case that hangs or
allocates without bound fails fast instead of stalling CI.
"""

import os
import resource
import signal
import sys
import tempfile
import time

import pytest

#: Limits of every row: address space [bytes] and wall-clock deadline [s].
ROW_MEMORY = 1536 << 20
ROW_DEADLINE = 30.0


def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (ROW_MEMORY, ROW_MEMORY))


#: Commands that run the map kernel (loaded before the fork).
KERNEL_COMMANDS = {"map", "sweep", "reproduce"}


def _preimport(kernel_too=False):
    """What the commands import, imported once before the children are forked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import tqdm  # noqa: F401

    import spiralctl.cli  # noqa: F401
    from spiralctl.aircraft import aircraft_file as aircraft
    from spiralctl.analysis import linear, modes, simulate  # noqa: F401
    from spiralctl.law import law  # noqa: F401
    from spiralctl.maps import recovery  # noqa: F401
    from spiralctl.plotting import plotting  # noqa: F401
    from spiralctl.sweep import executors, store, variants  # noqa: F401

    aircraft._ureg()
    aircraft.default_aircraft()
    if kernel_too:
        # The map kernel's entries of a constant-speed map loaded (compiled, on a
        # fresh install) before the child is forked, not by the child against
        # its deadline (the rows fly no speed-free map and no law).
        from spiralctl.maps import kernel

        kernel.prepare(kernel.MAP_ENTRIES)


def run_forked(argv):
    """Run ``spiralctl.cli.main(argv)`` in a forked child: (exit code, stdout, stderr)."""
    _preimport(kernel_too=bool(set(argv) & KERNEL_COMMANDS))

    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        pid = os.fork()
        if pid == 0:  # the child: never returns into pytest
            code = 70
            try:
                limit_memory()
                os.dup2(out.fileno(), 1)
                os.dup2(err.fileno(), 2)
                sys.stdout = open(1, "w", closefd=False)
                sys.stderr = open(2, "w", closefd=False)
                import warnings

                # pytest records warnings (catch_warnings(record=True)); print them again
                warnings.showwarning = warnings._showwarning_orig
                warnings._showwarnmsg_impl = lambda m: sys.stderr.write(
                    warnings._formatwarnmsg(m))
                from spiralctl.cli import main

                code = main(argv)
                sys.stdout.flush()
                sys.stderr.flush()
            except BaseException as e:  # noqa: BLE001 - reported to the parent as code 70
                try:
                    import traceback

                    traceback.print_exc(file=sys.stderr)
                    sys.stderr.write(f"Traceback: {type(e).__name__}\n")
                    sys.stderr.flush()
                except BaseException:  # noqa: BLE001
                    pass
            os._exit(code if isinstance(code, int) else 70)
        deadline = time.monotonic() + ROW_DEADLINE
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                pytest.fail(f"spiralctl {' '.join(argv)} did not finish in {ROW_DEADLINE} s")
            time.sleep(0.01)
        code = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return code, out.read().decode(errors="replace"), err.read().decode(errors="replace")
