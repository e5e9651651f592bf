"""Every row of the bad-input catalogue (tests/catalogue.py, shown in the docs)
gives its one-line message and exit code 2 at the command line.

Each row runs the command-line entry point :func:`spiralctl.cli.main` in a
child process forked from this one (``tests/forked.py``: the imports are paid
once, so the ~110 rows take seconds, not minutes), with an address-space
limit and a deadline: a row that hangs or allocates without bound fails fast
instead of stalling CI. ``test_catalogue_rows_as_a_real_subprocess`` runs a few rows through
``python -m spiralctl`` as well.
"""

import subprocess
import sys

import pytest

from catalogue import ROWS, WARNINGS, prepare
from forked import ROW_DEADLINE, limit_memory, run_forked


def _argv(argv, edit, tmp):
    f = prepare(edit, tmp)
    return [a.replace("{file}", str(f)).replace("{tmp}", str(tmp)) for a in argv]


@pytest.mark.parametrize("what,argv,edit,expected", ROWS, ids=[r[0] for r in ROWS])
def test_catalogue_row(what, argv, edit, expected, tmp_path):
    code, out, err = run_forked(_argv(argv, edit, tmp_path))
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("spiralctl: error: ")
    assert expected in lines[0], lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize("what,argv,edit,expected", WARNINGS, ids=[r[0] for r in WARNINGS])
def test_catalogue_warning(what, argv, edit, expected, tmp_path):
    code, out, err = run_forked(_argv(argv, edit, tmp_path))
    assert code == 0
    assert expected in err and err.startswith("spiralctl: warning: ")


SUBPROCESS_ROWS = ["exponent tower in a unit", "aircraft file is a FIFO",
                   "map: range of 7e10 points", "CSV on a full device", "key with a newline"]


@pytest.mark.parametrize("what", SUBPROCESS_ROWS)
def test_catalogue_rows_as_a_real_subprocess(what, tmp_path):
    """The same rows through ``python -m spiralctl`` (interpreter start and exit included)."""
    [(_w, argv, edit, expected)] = [r for r in ROWS if r[0] == what]
    p = subprocess.run([sys.executable, "-m", "spiralctl", *_argv(argv, edit, tmp_path)],
                       capture_output=True, text=True, timeout=ROW_DEADLINE,
                       preexec_fn=limit_memory)
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and expected in p.stderr
