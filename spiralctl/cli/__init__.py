"""The ``spiralctl`` command line. Thin: parse, convert degrees, call, print.

Degrees at the command line, radians inside. Every error a user can cause
prints one line ``spiralctl: error: ...`` on stderr and exits with code 2;
heavy modules are imported only by the subcommand that needs them, so that
a command starts fast.

- :mod:`.dispatch` the parser, :data:`COMMANDS` and :func:`main` (the console script)
- :mod:`.common`   what the commands share (argument types, the aircraft, tables, JSON)
- one module per subcommand, each an ``add_parser(subparsers)`` / ``run(args)``
  pair: :mod:`.trim`, :mod:`.simulate`, :mod:`.eig`, :mod:`.compare_linear`,
  :mod:`.map`, :mod:`.sweep`, :mod:`.reproduce`, :mod:`.recover`, :mod:`.hq`,
  :mod:`.import_jsbsim`, :mod:`.crosscheck`
"""

from .common import print_json, progress_disabled
from .dispatch import COMMANDS, build_parser, main

__all__ = ["main", "build_parser", "COMMANDS", "print_json", "progress_disabled"]
