"""The ``spiralctl`` parser and the dispatch: one subcommand per module of
:mod:`spiralctl.cli`, each an ``add_parser(subparsers)`` / ``run(args)`` pair listed in
:data:`COMMANDS`; the one error line and exit code 2 of every failure.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import SpiralctlError
from . import (compare_linear, crosscheck, eig, fleet, hq, import_jsbsim, recover, reproduce,
               simulate, sweep, trim)
from . import map as map_command
from .common import package_version, positive_float, UsageError


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line with exit code 2."""

    def error(self, message):
        # main() prints "spiralctl: error: ..."; name the subcommand, not the
        # program a second time ("spiralctl: error: trim: argument --V: ...").
        from ..io.output import escape

        where = self.prog.partition(" ")[2]
        message = escape(message)  # an argument may hold a newline or a terminal escape
        raise UsageError(f"{where}: {message}" if where else message)


#: name -> (add parser, run). Order is the order of ``spiralctl --help``.
COMMANDS = {
    "trim": (trim.add_parser, trim.run),
    "simulate": (simulate.add_parser, simulate.run),
    "eig": (eig.add_parser, eig.run),
    "compare-linear": (compare_linear.add_parser, compare_linear.run),
    "map": (map_command.add_parser, map_command.run),
    "sweep": (sweep.add_parser, sweep.run),
    "reproduce": (reproduce.add_parser, reproduce.run),
    "recover": (recover.add_parser, recover.run),
    "hq": (hq.add_parser, hq.run),
    "import-jsbsim": (import_jsbsim.add_parser, import_jsbsim.run),
    "crosscheck": (crosscheck.add_parser, crosscheck.run),
    "fleet": (fleet.add_parser, fleet.run),
}


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (also used to document the CLI)."""
    p = _Parser(prog="spiralctl",
                description="Flight dynamics and control analysis of the spiral dive of "
                            "light aircraft: trim, nonlinear responses, linear models, "
                            "recovery maps. Degrees at the command line, SI inside.",
                epilog="Run 'spiralctl COMMAND --help' for each command's options. Errors "
                       "exit with code 2.")
    p.add_argument("--version", action=_VersionAction)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser,
                           help="one of the commands below")
    from ..validate import LIMITS  # (numbers only: cheap to import)

    names = ", ".join(k + (" [s]" if k in ("horizon", "scheduler_timeout") else "")
                      for k in LIMITS)
    for name, (add, _run) in COMMANDS.items():
        sp = add(sub)
        sp.add_argument("--limit", type=limit_arg, action="append", metavar="NAME=N",
                        default=None,
                        help=f"raise (or lower) a size limit checked before any work: {names} "
                             "(see spiralctl.validate.LIMITS); repeat for several")
    return p


def limit_arg(text: str):
    """argparse type: ``NAME=VALUE`` for --limit (a limit of :data:`spiralctl.validate.LIMITS`)."""
    from ..validate import LIMITS

    name, eq, val = text.partition("=")
    name = name.strip()
    if not eq:
        raise argparse.ArgumentTypeError(f"expected NAME=N, got {text!r}")
    if name not in LIMITS:
        raise argparse.ArgumentTypeError(f"unknown limit {name!r} (one of "
                                         f"{', '.join(LIMITS)})")
    v = positive_float(val)
    return name, (int(v) if v == int(v) and name not in ("horizon", "scheduler_timeout")
                  and v < 2**62 else v)


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked (reading
    the package's metadata costs about 30 ms of every command's start)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the program's version and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog} {package_version()}")
        parser.exit()


def main(argv=None) -> int:
    """Entry point of the ``spiralctl`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _WarnOnce()
            code = _run_with_limits(args)
        if sys.stdout is None:  # started with stdout closed: the output went nowhere
            return _error("standard output is closed: the output was lost")
        sys.stdout.flush()  # a full stdout fails here, not at exit
        return code
    except SpiralctlError as e:
        return _error(str(e))
    except KeyboardInterrupt:
        print("spiralctl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. head, which closed early
        _silence_stdout()
        return 0
    except MemoryError:
        return _error("out of memory: the request is too large for this machine"
                      f"{_address_space()} (lower a size; the limits are in "
                      "spiralctl.validate.LIMITS)")
    except ImportError as e:  # a library's shared object that could not be mapped
        if not _out_of_memory(e):
            raise
        return _error(f"out of memory: {_cause(e)}{_address_space()}; raise the limit "
                      "or free memory")
    except RuntimeError as e:
        if "can't start new thread" not in str(e):
            raise
        return _error("cannot start a thread: the process is at its limit of threads or of "
                      f"memory{_address_space()} (see ulimit -u and -v; NUMBA_NUM_THREADS=1 "
                      "runs the kernel on one thread)")
    except OSError as e:  # stdout on a full device, or any write not caught nearer
        if _out_of_memory(e):
            return _error(f"out of memory: {_cause(e)}{_address_space()}; raise the limit "
                          "or free memory")
        if e.filename is None and e.errno is None:  # raised by a library, not a write
            return _error(f"system error: {_cause(e)}")
        if e.filename is None:
            _silence_stdout()
        where = f" {e.filename}" if e.filename else " standard output"
        return _error(f"cannot write{where} ({e.strerror or type(e).__name__})")


def _chain(e: BaseException):
    """`e` and the exceptions it was raised from or while handling."""
    seen = []
    while e is not None and e not in seen:
        seen.append(e)
        e = e.__cause__ or e.__context__
    return seen


def _out_of_memory(e: OSError) -> bool:
    """An OSError (or one it came from) that says memory ran out: ENOMEM, or a shared
    library that could not be mapped (the loader's words under ``ulimit -v``)."""
    import errno

    return any(getattr(x, "errno", None) == errno.ENOMEM or isinstance(x, MemoryError)
               or "failed to map segment" in str(x) or "cannot allocate memory" in str(x).lower()
               for x in _chain(e))


def _cause(e: OSError) -> str:
    """What failed, in a few words: a shared library that could not be loaded is named."""
    import os
    import re

    for x in _chain(e):
        m = re.search(r"([^\s:'\"]+\.so[.\d]*)", str(x))
        if m:
            return f"cannot load the shared library {os.path.basename(m.group(1))}"
    return cut_echoes(" ".join(str(e).split()) or type(e).__name__)


def _address_space() -> str:
    """' under the address-space limit of N MB (ulimit -v)' when the process has one."""
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError, AttributeError):
        return ""
    if soft == resource.RLIM_INFINITY:
        return ""
    return f" under the address-space limit of {soft / 2**20:.0f} MB (ulimit -v)"


def _run_with_limits(args):
    from contextlib import nullcontext

    lims = dict(getattr(args, "limit", None) or [])
    if lims:
        from ..validate import raised

        ctx = raised(**lims)
    else:
        ctx = nullcontext()
    with ctx:
        return COMMANDS[args.command][1](args) or 0


class _WarnOnce:
    """warnings.showwarning of a command: one line per distinct message, however
    often it is raised (numpy's or a library's filter changes reset the
    warnings module's own once-per-place record)."""

    def __init__(self):
        self.seen = set()

    def __call__(self, message, category, filename, lineno, file=None, line=None):
        from ..io.output import escape

        text = escape(str(message))
        if text in self.seen:
            return
        self.seen.add(text)
        out = sys.stderr if file is None else file
        if out is not None:
            try:
                out.write(f"spiralctl: warning: {text}\n")
            except OSError:
                pass


#: The longest value an error line echoes whole [characters], and the longest line.
ECHO_MAX, LINE_MAX = 60, 600


def cut_echoes(message: str, width: int = ECHO_MAX, line: int = LINE_MAX) -> str:
    """`message` with each quoted value longer than `width` characters cut to `width`
    and "..." (a 100 kB --V is echoed as its first 60 characters), the whole cut to
    `line` characters."""
    import re

    def cut(m):
        q, body = m.group(1), m.group(2)
        return f"{q}{body[:width]}...{q}"

    text = re.sub(r"(['\"])([^'\"]{%d,})\1" % (width + 1), cut, str(message))
    return text if len(text) <= line else text[:line] + "..."


def _error(message: str) -> int:
    """Print the one error line (control characters escaped: no forged lines, echoed
    values cut to a readable length); code 2."""
    from ..io.output import escape

    try:
        if sys.stderr is not None:
            print(f"spiralctl: error: {escape(cut_echoes(message))}", file=sys.stderr)
            sys.stderr.flush()
    except (OSError, ValueError):  # stderr full or closed: nowhere to say it
        pass
    return 2


def _silence_stdout():
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass
