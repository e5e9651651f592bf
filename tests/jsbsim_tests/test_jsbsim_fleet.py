"""Every aircraft JSBSim ships: import-jsbsim (and crosscheck) work or refuse in one line.

Each run is the command line in-process (:func:`spiralctl.cli.main`); an
exception escaping it is what the console script shows as a traceback, so
the child prints it and the test counts it.
"""

import json
import subprocess
import sys

import pytest

jsbsim = pytest.importorskip("jsbsim")

CHILD = r"""
import contextlib, io, json, sys, tempfile, traceback, os, warnings
from spiralctl.cli import main
from spiralctl.jsbsim.importer import bundled_aircraft
cmd = sys.argv[1]
names = sys.argv[2:] or bundled_aircraft()
tmp = tempfile.mkdtemp()
rows = []
for name in names:
    out = os.path.join(tmp, name + ".toml")
    argv = (["import-jsbsim", name, "--V", "35", "--out", out] if cmd == "import"
            else ["crosscheck", "--jsbsim", name, "--V", "35", "--T", "4"])
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except BaseException:
            rc = None
            err.write(traceback.format_exc())
    rows.append({"name": name, "rc": rc, "stderr": err.getvalue()})
print(json.dumps(rows))
"""


def _fleet(cmd, names=()):
    p = subprocess.run([sys.executable, "-c", CHILD, cmd, *names], capture_output=True,
                       text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def _check(rows):
    bad = [(r["name"], r["rc"], r["stderr"][-300:]) for r in rows
           if r["rc"] not in (0, 2) or "Traceback" in r["stderr"]]
    assert not bad, bad
    for r in rows:
        if r["rc"] == 2:
            errors = [x for x in r["stderr"].splitlines() if x.startswith("spiralctl: error:")]
            assert len(errors) == 1, (r["name"], r["stderr"])


def test_aircraft_that_read_undefined_properties_import():
    """dr1 and L17 read properties only FlightGear (or a misspelt name) defines."""
    rows = _fleet("import", ["dr1", "L17", "fokker100", "f104"])
    _check(rows)
    dr1 = rows[0]
    assert dr1["rc"] == 0, dr1["stderr"]
    assert "/sim/model/pushback/position-norm" in dr1["stderr"]  # named in the warning


@pytest.mark.slow  # (about 60 aircraft, one probe each)
def test_every_bundled_aircraft_imports_or_refuses_in_one_line():
    rows = _fleet("import")
    assert len(rows) == len(__import__("spiralctl.jsbsim.importer").jsbsim.importer
                            .bundled_aircraft())
    _check(rows)
    assert sum(r["rc"] == 0 for r in rows) >= 10


@pytest.mark.slow  # (about 60 aircraft, trims and flights of those that import)
def test_every_bundled_aircraft_crosschecks_or_refuses_in_one_line():
    _check(_fleet("crosscheck"))
