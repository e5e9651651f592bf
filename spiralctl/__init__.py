"""spiralctl: flight dynamics and control analysis of the spiral dive.

The package walks the paper in order (one module per concept):

- :mod:`spiralctl.aircraft.aircraft_file`  the aircraft data, loaded from a TOML file
- :mod:`spiralctl.aircraft.cache` a verified cache of parsed aircraft files (fast start)
- :mod:`spiralctl.model.symbolic`  the one sympy model, Eqs. (1)-(10)
- :mod:`spiralctl.model.numeric`     the numeric model generated from it
- :mod:`spiralctl.model.flight`    the two flight models: constant speed (the paper's), speed free
- :mod:`spiralctl.model.trim`      the equilibrium gliding turn
- :mod:`spiralctl.analysis.simulate`  nonlinear responses to an elevator step
- :mod:`spiralctl.analysis.compare_models` one case on both models: what constant speed costs
- :mod:`spiralctl.analysis.linear`    state-space models about the turn and the quasi-equilibrium
- :mod:`spiralctl.analysis.modes`     named modes, Cs, time-scale separation, phases
- :mod:`spiralctl.analysis.criteria`  the verdicts, defined once: Eq. (21) and ``sustained``
- :mod:`spiralctl.maps.recovery`  the elevator-only search and the maps of Figs. 6-7
- :mod:`spiralctl.maps.kernel`    the compiled (numba) map kernel, generated from the model
- :mod:`spiralctl.analysis.study`     the paper's missing data bounded by its statements
- :mod:`spiralctl.law.law`       the designed roll-levelling recovery law, reaction time
- :mod:`spiralctl.law.pilot`     a human pilot's sequenced technique (level, then pull)
- :mod:`spiralctl.analysis.hq`        handling-qualities levels of the modes (MIL-F-8785C)
- :mod:`spiralctl.sweep.sweep`     variants, executors, resumable sweep results
- :mod:`spiralctl.jsbsim.importer` an aircraft file from a JSBSim model (probe and fit)
- :mod:`spiralctl.jsbsim.crosscheck` the same pull flown in JSBSim and in spiralctl
- :mod:`spiralctl.reproduce.reproduce` every figure of the paper into one folder
- :mod:`spiralctl.plotting.plotting`  figures (the only module importing matplotlib)
- :mod:`spiralctl.io.csvfile`   the one CSV writer of named columns (one precision)
- :mod:`spiralctl.cli`       the ``spiralctl`` command
- :mod:`spiralctl.errors`    the exception hierarchy
- :mod:`spiralctl.validate`  size limits and checks shared by the CLI and the API
- :mod:`spiralctl.io.output`    every file written, every echoed text escaped

The model as implemented, with every choice made in reading the paper, is
the documentation's model reference (``docs/model.rst``).

Submodules are imported on first use so that ``import spiralctl`` is cheap.
"""

from importlib import import_module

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
