"""spiralctl: flight dynamics and control analysis of the spiral dive.

The package in subpackages, one per concept (each lists its modules):

- :mod:`spiralctl.aircraft`  the aircraft data, loaded from a TOML file; the published aircraft
- :mod:`spiralctl.model`     the one sympy model, Eqs. (1)-(10), the code generated from it,
  the two flight models (constant speed, the paper's; speed free), the gliding turn
- :mod:`spiralctl.analysis`  responses to an elevator step, the verdicts (Eq. (21),
  ``sustained``), linear models, named modes, handling qualities, both models compared,
  the paper's missing data bounded
- :mod:`spiralctl.maps`      the elevator-only search and the maps of Figs. 6-7, the
  compiled (numba) map kernel
- :mod:`spiralctl.law`       the designed roll-levelling recovery law, reaction time, a
  human pilot's sequenced technique
- :mod:`spiralctl.sweep`     variants, executors, resumable sweep results
- :mod:`spiralctl.jsbsim`    an aircraft file from a JSBSim model; the same pull in both
- :mod:`spiralctl.reproduce` every figure of the paper into one folder
- :mod:`spiralctl.plotting`  figures (the only subpackage importing matplotlib)
- :mod:`spiralctl.io`        every file written, every echoed text escaped; the one CSV writer
- :mod:`spiralctl.cli`       the ``spiralctl`` command, one module per subcommand
- :mod:`spiralctl.errors`    the exception hierarchy
- :mod:`spiralctl.validate`  size limits and checks shared by the CLI and the API
- :mod:`spiralctl.codes`     status codes, class codes and result columns, defined once
- :mod:`spiralctl.cache_dir` the user's private cache folder (the kernel's, the aircraft files')

The model as implemented, with every choice made in reading the paper, is
the documentation's model reference (``docs/model.rst``).

Submodules are imported on first use so that ``import spiralctl`` is cheap.
"""

from importlib import import_module


def _one_blas_thread_under_an_address_space_limit():
    """Under an address-space limit (``ulimit -v``), OpenBLAS's start-up threads,
    each reserving its buffers, can fail to start: OpenBLAS then aborts the
    process ("pthread_create failed") or hangs in its allocator, before any
    Python code can report it. Where such a limit is set and the user has not
    chosen ``OPENBLAS_NUM_THREADS``, one BLAS thread (set before numpy loads
    OpenBLAS; the matrices here are at most 11 x 11, which BLAS threads do not
    speed up). Without a limit nothing is changed."""
    import os
    import sys

    if "OPENBLAS_NUM_THREADS" in os.environ or "numpy" in sys.modules:
        return
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError, AttributeError):
        return
    if soft != resource.RLIM_INFINITY:
        os.environ["OPENBLAS_NUM_THREADS"] = "1"


_one_blas_thread_under_an_address_space_limit()

from .aircraft.aircraft_file import Aircraft, default_aircraft, load_aircraft
from .errors import (AircraftFileError, InputError, NumericalError, SpiralctlError,
                     StallError, TrimError)
from .model.trim import GlidingTurn, trim

__all__ = [
    "Aircraft", "default_aircraft", "load_aircraft",
    "SpiralctlError", "InputError", "AircraftFileError", "TrimError", "StallError",
    "NumericalError",
    "GlidingTurn", "trim", "simulate",
]

_LAZY = {"simulate": ("spiralctl.analysis.simulate", "simulate")}


def __getattr__(name):
    if name in _LAZY:
        mod, attr = _LAZY[name]
        return getattr(import_module(mod), attr)
    raise AttributeError(f"module 'spiralctl' has no attribute {name!r}")
