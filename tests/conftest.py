import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

sys.path.insert(0, os.path.dirname(__file__))

# The test run keeps Python's bytecode cache (__pycache__, ignored by git) even
# where the environment turns it off (PYTHONDONTWRITEBYTECODE, set in many
# container images): without it each of the run's processes (its workers, and
# the command-line runs the tests start) compiles the package's sources, and
# pytest rewrites every test module, again (about 2.5 s of each worker's
# collection and 0.2 s of each command). This process and those it starts.
sys.dont_write_bytecode = False
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)

from spiralctl.aircraft.aircraft_file import default_aircraft  # noqa: E402


@pytest.fixture(scope="session")
def ac():
    return default_aircraft()


@pytest.fixture(scope="session")
def fig4(ac):
    from spiralctl.model.trim import trim

    return trim(ac, 35.0, math.radians(40), math.radians(-11.5))


@pytest.fixture(scope="session")
def fig5(ac):
    from spiralctl.model.trim import trim

    return trim(ac, 35.0, math.radians(40), math.radians(-0.5))


# Property tests draw the same examples on every run (reproducible CI);
# HYPOTHESIS_PROFILE=explore draws new ones.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


#: The test files whose tests run the map kernel (measured: those that load it).
#: They run after the others, and a parallel run of the whole suite starts the
#: kernel's loading in a process of its own as it begins: on a fresh
#: installation that is the kernel's first compilation, which then
#: overlaps with the tests that do not need it instead of holding the workers
#: up. Only the order of the tests changes, not what they test.
KERNEL_FILES = {
    "test_catalogue.py", "test_cli_json.py", "test_delay.py", "test_figures.py",
    "test_hardening.py", "test_kernel.py", "test_kernel_cache.py", "test_law.py",
    "test_law_speed_free.py", "test_recovery.py", "test_speed_free.py", "test_store.py",
    "test_study.py", "test_sweep.py", "test_trim.py", "test_verdicts.py",
    "test_cli_conventions.py", "test_cli_thin.py", "test_horizon.py", "test_store_files.py",
    "test_cluster_deadline.py", "test_reproduce.py", "test_reproduce_full_disk.py",
    "test_case.py", "test_error_causes.py", "test_fleet.py", "test_fuzz.py",
    "test_pool_owner.py", "test_jsbsim_missing.py",
}


#: The files whose tests take longest [s, warm, one core] (measured): a parallel run
#: hands out whole files, so these start first in their group and the run does
#: not end with one long file on one worker while the others have nothing left.
LONG_FILES = {
    "test_kernel.py": 19, "test_catalogue.py": 10, "test_speed_free.py": 8, "test_law.py": 8,
    "test_kernel_cache.py": 7, "test_fuzz.py": 6, "test_recovery.py": 6,
    "test_cluster_deadline.py": 6, "test_atomic.py": 5, "test_verdicts.py": 5,
    "test_sweep.py": 4, "test_linear.py": 4, "test_jsbsim.py": 4,
}


def pytest_collection_modifyitems(config, items):
    def order(item):
        name = Path(str(item.fspath)).name
        return name in KERNEL_FILES, -LONG_FILES.get(name, 0)

    items.sort(key=order)  # (stable: the tests of a file keep their order)


def pytest_configure(config):
    workers = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not workers:  # a worker, or not a parallel run
        return
    from spiralctl.maps import kernel

    if kernel.available():
        config._kernel_loader = subprocess.Popen(
            [sys.executable, "-c",
             "from spiralctl.maps import kernel; kernel.prepare(kernel.ALL_ENTRIES)"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def pytest_unconfigure(config):
    proc = getattr(config, "_kernel_loader", None)
    if proc is not None and proc.poll() is None:  # not needed after all (a partial run)
        proc.terminate()
        proc.wait()
