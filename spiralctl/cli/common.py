"""What the commands share: argument types and groups, the aircraft and the trim
of a command, JSON, files written, progress bars' switch.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys

from ..errors import SpiralctlError


#: The paper's Fig. 4 case: the defaults of every single-condition command.
DEFAULT_V, DEFAULT_PHI_DEG, DEFAULT_GAMMA_DEG, DEFAULT_DE_DEG = 35.0, 40.0, -11.5, -5.0


class UsageError(SpiralctlError):
    """A command-line argument that cannot be parsed."""


def finite_float(text: str) -> float:
    """argparse type: a finite float (no nan, no inf)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return v


def positive_float(text: str) -> float:
    """argparse type: a finite float > 0."""
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


#: The output interval of the responses the CLI asks for [s] (simulate's dt).
RESPONSE_DT = 0.02


def horizon_float(text: str) -> float:
    """argparse type: the horizon of a response, a map or a sweep, at least
    :data:`spiralctl.validate.T_MIN` (the one bound of every command and function)."""
    from ..validate import T_MIN

    v = finite_float(text)
    if not v >= T_MIN:
        raise argparse.ArgumentTypeError(f"must be at least {T_MIN:g} s "
                                         f"(spiralctl.validate.T_MIN), got {text!r}")
    return v


def path_arg(text: str) -> str:
    """argparse type of every path option: any name but the empty one (``--plot ""``
    would otherwise write nothing, silently)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"an empty path {text!r}: give a file or folder name")
    return text


def aircraft_arg(p):
    p.add_argument("--aircraft", type=path_arg, metavar="FILE", default=None,
                   help="aircraft data file (TOML, see the docs); default: the shipped "
                        "Appendix A aircraft of the paper")


def condition_args(p, gamma_default=DEFAULT_GAMMA_DEG):
    g = p.add_argument_group("gliding turn (defaults: the paper's Fig. 4 case)")
    g.add_argument("--V", type=finite_float, default=DEFAULT_V, metavar="M_S",
                   help=f"speed [m/s] (default {DEFAULT_V:g})")
    g.add_argument("--phi", type=finite_float, default=DEFAULT_PHI_DEG, metavar="DEG",
                   help=f"bank angle [deg], |phi| < 90 (default {DEFAULT_PHI_DEG:g})")
    g.add_argument("--gamma", type=finite_float, default=gamma_default, metavar="DEG",
                   help=f"flight-path angle [deg], negative descending "
                        f"(default {gamma_default:g})")


def step_args(p, what="elevator step"):
    """--de (the elevator step) and --T (the horizon) of the response commands."""
    p.add_argument("--de", type=finite_float, default=DEFAULT_DE_DEG, metavar="DEG",
                   help=f"{what} [deg], negative = nose-up pull (default {DEFAULT_DE_DEG:g})")
    p.add_argument("--T", type=horizon_float, default=20.0, metavar="S",
                   help="horizon [s], at least 0.1 (default 20)")


#: Help text of the one progress flag (``--no-progress``, alias ``--quiet``).
PROGRESS_HELP = ("no progress on stderr (alias --quiet; none either when stderr is not a "
                 "terminal)")


def progress_arg(p, what="progress bar"):
    """``--no-progress`` (alias ``--quiet``) of every command that shows progress."""
    p.add_argument("--no-progress", "--quiet", dest="no_progress", action="store_true",
                   help=PROGRESS_HELP.replace("progress", what, 1))


def progress_disabled(no_progress: bool) -> bool:
    """True when no progress bar should be drawn: ``--no-progress``, or stderr is
    not a terminal (a log file or CI, where tqdm's ``\\r`` updates would pile up
    into one long line)."""
    if no_progress:
        return True
    try:
        return not sys.stderr.isatty()
    except (AttributeError, ValueError):  # closed or replaced stream
        return True


def aircraft_from(args):
    from ..aircraft.aircraft_file import load_aircraft

    return load_aircraft(args.aircraft)


#: Names of --model (spiralctl.model.flight.MODEL_NAMES, without importing numpy here).
MODEL_CHOICES = ("constant-speed", "speed-free")


#: Names of --thrust (spiralctl.aircraft.aircraft_file.THRUST_MODELS).
THRUST_CHOICES = ("trim", "idle", "max")


def model_args(p, power_off=False):
    """--model (and --thrust, optionally --power-off) of the commands that integrate or
    linearise."""
    g = p.add_argument_group("flight model")
    g.add_argument("--model", choices=MODEL_CHOICES, default="constant-speed",
                   help="constant-speed (the paper's Eqs. 1-8, default) or speed-free (speed a "
                        "state: along-path force with drag and thrust)")
    g.add_argument("--thrust", choices=THRUST_CHOICES, default=None,
                   help="speed-free: thrust held at its trim value (trim), idle, or full power "
                        "with its speed law (max); default the aircraft file's [propulsion]")
    if power_off:
        g.add_argument("--power-off", action="store_true",
                       help="speed-free: the power-off gliding turn (idle thrust); gamma is "
                            "solved for and --gamma is ignored")


def trim_from(args):
    from ..model.trim import trim

    ac = aircraft_from(args)
    model = getattr(args, "model", None) or "constant-speed"
    power_off = getattr(args, "power_off", False)
    thrust = getattr(args, "thrust", None)
    if model != "speed-free":
        if power_off:
            raise UsageError("--power-off needs --model speed-free")
        if thrust is not None:
            raise UsageError("--thrust needs --model speed-free")
        return trim(ac, args.V, math.radians(args.phi), math.radians(args.gamma))
    from ..model.trim import speed_free_turn, trim_power_off, trim_speed_free

    if power_off:
        t = trim_power_off(ac, args.V, math.radians(args.phi))
        if thrust not in (None, "idle"):
            t = speed_free_turn(t.turn, thrust, power_off=True)
        args.gamma = math.degrees(t.gamma)
        return t
    return trim_speed_free(ac, args.V, math.radians(args.phi), math.radians(args.gamma),
                           thrust=thrust)


#: Help text of every command's --json flag (the shape is the same for all).
JSON_HELP = ("print one JSON object on stdout instead of the text: 'command', "
             "'version', the command's results (angles in degrees, keys ending in "
             "_deg; SI otherwise; null for a missing or non-finite number) and "
             "'files' (what was written)")


def json_arg(p):
    p.add_argument("--json", action="store_true", help=JSON_HELP)


#: Option names users reach for, and the option they mean (a hint of an
#: unrecognised option, when the command has that option).
OPTION_ALIASES = {
    "--bank": "--phi", "--roll": "--phi", "--bank-angle": "--phi",
    "--flight-path": "--gamma", "--flight-path-angle": "--gamma", "--fpa": "--gamma",
    "--glide": "--gamma", "--glide-angle": "--gamma", "--path-angle": "--gamma",
    "--speed": "--V", "--airspeed": "--V", "--velocity": "--V", "--tas": "--V",
    "--horizon": "--T", "--time": "--T", "--duration": "--T", "--tmax": "--T",
    "--elevator": "--de", "--delta-e": "--de", "--pull": "--de",
    "--output": "--out", "--outdir": "--out", "-o": "--out",
    "--png": "--plot", "--figure": "--plot", "--fig": "--plot",
    "--threads": "--workers", "--jobs": "--workers", "-j": "--workers",
    "--silent": "--no-progress", "--no-bar": "--no-progress",
    "--alpha-max": "--alpha-stall", "--stall": "--alpha-stall",
    "--force": "--limit",
}


def suggest(word: str, choices, aliases=None) -> str | None:
    """The choice `word` most likely meant, or None: the option of an alias (None if
    the command lacks it), the same letters in another case or order, else the
    closest by :func:`difflib.get_close_matches`."""
    import difflib

    choices = list(choices)
    if word in choices:
        return None
    aliases = aliases or {}
    if word.lower() in aliases:  # a known synonym: its option, or none (not a look-alike)
        hit = aliases[word.lower()]
        return hit if hit in choices else None
    for same in (lambda c: c.lower() == word.lower(),  # another case: cnb for Cnb
                 lambda c: sorted(c.lower()) == sorted(word.lower())):  # Cbn for Cnb
        hits = [c for c in choices if same(c)]
        if hits:
            return hits[0]
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    if not close:  # e.g. cnb for Cnb, clp for Clp: compare without case
        low = {c.lower(): c for c in choices}
        close = [low[c] for c in difflib.get_close_matches(word.lower(), list(low), n=1,
                                                            cutoff=0.6)]
    return close[0] if close else None


def jsonable(v):
    """Plain JSON types; NaN and infinities become None (strict JSON has no NaN)."""
    import numpy as np

    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return [jsonable(x) for x in v.tolist()]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    if v is None or isinstance(v, str):
        return v
    return str(v)


def print_json(command: str, result: dict, files=None) -> None:
    """THE machine-readable output of every command (``--json``).

    One JSON object on stdout: ``{"command": ..., "version": ..., <result>,
    "files": {...}}``. ``result`` keys are the command's own (angles in
    degrees with a ``_deg`` suffix, SI otherwise); ``files`` maps what was
    written (``csv``, ``plot``, ``out``, ...) to its path, ``{}`` if nothing.
    """
    out = {"command": command, "version": package_version()}
    out.update(result)
    out["files"] = {k: str(v) for k, v in (files or {}).items() if v}
    text = json.dumps(jsonable(out), indent=2, allow_nan=False)
    print(text)
    JSON_PRINTED.append(command)  # (an error after it adds no second object)


#: Commands whose one JSON object is on stdout already in this run (reset by main).
JSON_PRINTED: list = []


def check_writable(path, flag, figure=False):
    """The path a write will really produce (``FILE`` -> ``FILE.png`` for a figure),
    checked before any work (:func:`spiralctl.io.output.target`)."""
    from ..io.output import target

    return target(path, flag, figure=figure)


def print_written(paths):
    from ..io.output import escape

    for p in paths:
        print(f"wrote {escape(p)}")


def check_horizon_arg(args):
    """The horizon --T of a response command, checked (limit ``horizon``) before the trim."""
    from ..validate import check_horizon

    check_horizon(args.T, 0.02)


def write_csv(path, cols, flag="--out"):
    """Write named columns (numbers, or strings such as a map's class) as CSV; the path."""
    from ..io.csvfile import write_columns

    return write_columns(path, cols, flag)


def range_arg(text: str):
    """argparse type: ``start:stop:step`` in degrees, or a single number."""
    parts = text.split(":")
    if len(parts) == 1:
        v = finite_float(parts[0])
        return (v, v, 1.0)
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"range must be start:stop:step, got {text!r}")
    return tuple(finite_float(p) for p in parts)


def grid_args(g, parser=None):
    """The grid options of ``map`` and ``sweep`` (one definition for both)."""
    # Let '--gamma -25:0:0.5' read the range as a value, not as an option.
    (parser or g)._negative_number_matcher = re.compile(
        r"^-\d+$|^-\d*\.\d+$|^-[0-9.eE+\-]*:[0-9.eE+\-:]*$")
    g.add_argument("--V", type=positive_float, action="append", metavar="M_S",
                   help="speed [m/s]; repeat for several (default 35)")
    g.add_argument("--phi", type=range_arg, default=(0.0, 70.0, 1.0), metavar="START:STOP:STEP",
                   help="bank angles [deg] (default 0:70:1)")
    g.add_argument("--gamma", type=range_arg, default=(-25.0, 0.0, 0.5),
                   metavar="START:STOP:STEP", help="flight-path angles [deg] (default -25:0:0.5)")
    g.add_argument("--T", type=horizon_float, default=20.0, metavar="S",
                   help="horizon [s], at least 0.1 (default 20)")
    g.add_argument("--alpha-stall", type=positive_float, default=None, metavar="DEG",
                   help="stall angle of attack [deg] (default: the aircraft file's)")
    g.add_argument("--criterion", choices=("eq21", "sustained"), default="eq21",
                   help="verdict of the 'class' column and the plot: the paper's Eq. (21) "
                        "(default) or 'sustained' (gamma stays above gamma0 after t*, ends "
                        "climbing or wings level); with 'sustained' a map searches, prints "
                        "and writes both verdicts (class_eq21, class_sustained)")
    g.add_argument("--model", choices=MODEL_CHOICES, default="constant-speed",
                   help="flight model of every cell: constant-speed (the paper's, default) or "
                        "speed-free")


def speeds_of(args, command):
    """The speeds of --V [m/s] (35 by default), each once: a speed given twice
    would classify every cell of its grid twice."""
    Vs = args.V or [35.0]
    seen = set()
    for v in Vs:
        if v in seen:
            raise UsageError(f"{command}: --V {v:g} is given twice")
        seen.add(v)
    return Vs


def grid_cells(Vs, args):
    """The cells of the speeds `Vs` (:func:`speeds_of`) and the grid options' ranges, from
    the range arithmetic alone (checked before any grid is built; an InputError for a
    range that is not one)."""
    from ..validate import range_count

    return len(Vs) * range_count(*args.phi) * range_count(*args.gamma)


def batch_model_kw(args, command, law=False):
    """``{"model": ...}`` for the batch engine, or a usage error while it cannot run it."""
    import inspect

    if args.model == "constant-speed":
        return {}
    from ..maps import recovery

    funcs = [recovery.classify_cells]
    if law:
        from ..law import law as lawmod

        funcs.append(lawmod.law_cells)
    for f in funcs:
        if "model" not in inspect.signature(f).parameters:
            raise UsageError(f"{command} --model {args.model}: not yet supported (the batch "
                             f"engine, {f.__module__}.{f.__name__}, runs the constant-speed "
                             "model only)")
    return {"model": args.model}


def int_at_least_1(flag):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
        return v
    parse.__name__ = flag
    return parse


def scheduler_args(exclusive, group):
    """--scheduler (in the group exclusive with --workers) and --scheduler-timeout:
    the same for map and sweep."""
    exclusive.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                           help="run the chunks on the Dask cluster of this scheduler, one "
                                "kernel thread per Dask thread (needs spiralctl[distributed])")
    group.add_argument("--scheduler-timeout", type=positive_float, default=None, metavar="S",
                       help="with --scheduler: seconds to wait for it (default 10)")


def scheduler_timeout_of(args, command):
    """--scheduler-timeout [s] (10 by default), a usage error without --scheduler."""
    if args.scheduler_timeout is not None and args.scheduler is None:
        raise UsageError(f"{command}: --scheduler-timeout needs --scheduler")
    return 10.0 if args.scheduler_timeout is None else args.scheduler_timeout


def quiet_dask():
    """Dask's own log lines (tracebacks of a lost connection) off: errors are one line."""
    import logging

    for name in ("distributed", "tornado", "asyncio"):
        lg = logging.getLogger(name)
        lg.setLevel(logging.CRITICAL + 1)
        lg.propagate = False
    try:  # distributed configures its handlers at import; silence them as well
        import distributed  # noqa: F401

        for name in list(logging.root.manager.loggerDict):
            if name.startswith("distributed"):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    except ImportError:
        pass


def load_arg(text: str):
    """argparse type: ``NAME=KG`` (a JSBSim point mass by name or index, weight in kg)."""
    name, eq, kg = text.partition("=")
    if not eq or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=KG, got {text!r}")
    return name.strip(), finite_float(kg)


def did_you_mean(hint) -> str:
    """' (did you mean X?)' or ''."""
    return f" (did you mean {hint}?)" if hint else ""


def jsbsim_args(p):
    p.add_argument("--altitude", type=finite_float, default=1000.0, metavar="M",
                   help="altitude [m] (default 1000; above 1.1 spans: no ground effect)")
    p.add_argument("--flaps", type=finite_float, default=0.0, metavar="DEG",
                   help="flap setting [deg] (default 0; one file per setting)")
    p.add_argument("--load", type=load_arg, action="append", metavar="NAME=KG",
                   help="weight of a JSBSim point mass (by name or index) [kg]; repeat")


def loading(args):
    return {n: kg for n, kg in (args.load or [])} or None


def package_version():
    try:
        from importlib.metadata import version

        return version("spiralctl")
    except Exception:
        return "unknown"
