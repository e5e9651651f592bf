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
  :mod:`.import_jsbsim`, :mod:`.crosscheck`, :mod:`.fleet`; a command's run
  parses, calls one public function and renders the result object it returns
  (``to_dict()`` for ``--json``, ``to_text()`` for the text)

The same on every command: ``--no-progress`` (alias ``--quiet``) where progress
is shown, ``--limit NAME=N`` for every size limit, an empty path refused, a
hint for a misspelt option ("did you mean --V?"), and with ``--json`` an error
as one JSON object on stdout.
"""

from .common import print_json, progress_disabled
from .dispatch import COMMANDS, build_parser, main

__all__ = ["main", "build_parser", "COMMANDS", "print_json", "progress_disabled"]
