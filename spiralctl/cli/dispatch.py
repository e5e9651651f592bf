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
from .common import (did_you_mean, JSON_PRINTED, OPTION_ALIASES, package_version, positive_float,
                     suggest, UsageError)


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line with exit code 2, with a hint for a
    misspelt option or choice ("did you mean --V?")."""

    def error(self, message):
        # main() prints "spiralctl: error: ..."; name the subcommand, not the
        # program a second time ("spiralctl: error: trim: argument --V: ...").
        from ..io.output import escape

        where = self.prog.partition(" ")[2]
        message = escape(message + _choice_hint(message))  # (an argument may hold a newline)
        raise UsageError(f"{where}: {message}" if where else message)

    #: The parsers of the commands (set by :func:`build_parser` on the top parser).
    command_parsers: dict = {}

    def parse_args(self, args=None, namespace=None):
        ns, extras = self.parse_known_args(args, namespace)
        if extras:
            sub = self.command_parsers.get(getattr(ns, "command", None)) or self
            sub.error("unrecognized arguments: " + " ".join(extras) + _option_hint(extras, sub))
        return ns


def _option_hint(extras, parser) -> str:
    """' (did you mean --V?)' for the first unrecognised option that resembles one of
    `parser`'s (as its help lists them: each option's line, indented by two) or is a
    synonym of one (:data:`.common.OPTION_ALIASES`), else ''."""
    import re

    opt = r"(?<![\w-])(--?[A-Za-z][\w-]*)"
    opts = set(re.findall(opt, parser.format_usage()))
    for line in parser.format_help().splitlines():
        m = re.match(r"  (-\S.*?)(?:\s{2,}|$)", line)
        if m:
            opts.update(re.findall(opt, m.group(1)))
    opts = sorted(opts)
    for word in extras:
        if word.startswith("-") and len(word) > 1:
            hit = suggest(word.partition("=")[0], opts, OPTION_ALIASES)
            if hit:
                return did_you_mean(hit)
    return ""


def _choice_hint(message) -> str:
    """' (did you mean map?)' of argparse's "invalid choice: 'mpa' (choose from ...)"."""
    import re

    m = re.search(r"invalid choice: '(.*)' \(choose from (.*)\)$", message)
    if not m:
        return ""
    return did_you_mean(suggest(m.group(1), re.findall(r"'([^']*)'", m.group(2))))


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
    p.command_parsers = sub.choices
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
    """Entry point of the ``spiralctl`` console script; returns the exit code.

    An error is one line on stderr and exit code 2; with ``--json`` it is also one
    JSON object on stdout, ``{"command": ..., "version": ..., "error": {"type": ...,
    "message": ...}}`` (:func:`_json_error`).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    JSON_PRINTED.clear()
    try:
        return _dispatch(argv)
    except _Failed as f:
        if _wants_json(argv) and not JSON_PRINTED:  # (one JSON object on stdout, not two)
            _json_error(argv, f.kind, f.message)
        return _error(f.message)


class _Failed(Exception):
    """The error of a command line: its type (the exception's class name) and message."""

    def __init__(self, kind, message):
        super().__init__(message)
        self.kind, self.message = kind, message


def _wants_json(argv) -> bool:
    """--json among the options (before a ``--``)."""
    for a in argv:
        if a == "--":
            return False
        if a == "--json":
            return True
    return False


def _json_error(argv, kind, message):
    """The error as the one JSON object of ``--json`` on stdout."""
    import json

    from ..io.output import escape

    command = next((a for a in argv if a in COMMANDS), None)
    out = {"command": command, "version": package_version(),
           "error": {"type": kind, "message": escape(message)}}
    try:
        if sys.stdout is not None:
            print(json.dumps(out), flush=True)
    except (OSError, ValueError):  # stdout full or closed: the stderr line is the report
        pass


def _dispatch(argv) -> int:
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
            raise _Failed("OSError", "standard output is closed: the output was lost")
        sys.stdout.flush()  # a full stdout fails here, not at exit
        return code
    except SpiralctlError as e:
        raise _Failed(type(e).__name__, str(e)) from None
    except KeyboardInterrupt:
        print("spiralctl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. head, which closed early
        _silence_stdout()
        return 0
    except MemoryError:
        raise _Failed("MemoryError", _OUT_OF_MEMORY.format(_address_space())) from None
    except ImportError as e:  # a library's shared object that could not be mapped
        if not _out_of_memory(e):
            raise
        raise _Failed("MemoryError", f"out of memory: {_cause(e)}{_address_space()}; raise "
                      "the limit or free memory") from None
    except RuntimeError as e:
        if "can't start new thread" not in str(e):
            raise
        raise _Failed("RuntimeError", "cannot start a thread: the process is at its limit of "
                      f"threads or of memory{_address_space()} (see ulimit -u and -v; "
                      "NUMBA_NUM_THREADS=1 runs the kernel on one thread)") from None
    except OSError as e:  # stdout on a full device, or any write not caught nearer
        if _out_of_memory(e):
            raise _Failed("MemoryError", f"out of memory: {_cause(e)}{_address_space()}; "
                          "raise the limit or free memory") from None
        if e.filename is None and e.errno is None:  # raised by a library, not a write
            raise _Failed(type(e).__name__, f"system error: {_cause(e)}") from None
        if e.filename is None:
            _silence_stdout()
        where = f" {e.filename}" if e.filename else " standard output"
        raise _Failed(type(e).__name__,
                      f"cannot write{where} ({e.strerror or type(e).__name__})") from None


_OUT_OF_MEMORY = ("out of memory: the request is too large for this machine{} (lower a size; "
                  "the limits are in spiralctl.validate.LIMITS)")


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
