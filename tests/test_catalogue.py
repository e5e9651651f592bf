"""Every row of the bad-input catalogue (tests/catalogue.py, shown in the docs)
gives its one-line message and exit code 2 at the command line."""

import subprocess
import sys

import pytest

from catalogue import BIG, ROWS, WARNINGS
from spiralctl.aircraft import default_aircraft_path


def run_row(argv, edit, tmp_path):
    if edit is not None:
        f = tmp_path / "aircraft.toml"
        if edit == BIG:
            f.write_text(default_aircraft_path().read_text() + "#" + "x" * (10 << 20) + "\n")
        else:
            base = default_aircraft_path().read_text()
            assert edit[0] in base, edit
            f.write_text(base.replace(edit[0], edit[1], 1))
        argv = [a.replace("{file}", str(f)) for a in argv]
    p = subprocess.run([sys.executable, "-m", "spiralctl", *argv], capture_output=True,
                       text=True, timeout=120)
    return p


@pytest.mark.parametrize("what,argv,edit,expected", ROWS, ids=[r[0] for r in ROWS])
def test_catalogue_row(what, argv, edit, expected, tmp_path):
    p = run_row(argv, edit, tmp_path)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("spiralctl: error: ")
    assert expected in lines[0]
    assert "Traceback" not in p.stderr


@pytest.mark.parametrize("what,argv,edit,expected", WARNINGS, ids=[r[0] for r in WARNINGS])
def test_catalogue_warning(what, argv, edit, expected, tmp_path):
    p = run_row(argv, edit, tmp_path)
    assert p.returncode == 0
    assert expected in p.stderr and p.stderr.startswith("spiralctl: warning: ")
