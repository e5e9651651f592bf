"""Aircraft whose flight control system is in the loop are refused, in import and crosscheck.

The f16's fly-by-wire moves the elevator with alpha and the rates while the
command stays put; the model flies surface positions, so an import would
fit derivatives of the wrong thing and a cross-check would fly two
different manoeuvres (JSBSim's elevator moved -0.385 deg where -5 was asked).
"""

import math
import subprocess
import sys

import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.jsbsim import crosscheck as cc  # noqa: E402
from spiralctl.jsbsim.importer import FDM, JSBSimError  # noqa: E402


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "spiralctl", *args], capture_output=True,
                          text=True, timeout=300)


def test_f16_fcs_in_the_loop_is_named():
    with pytest.raises(JSBSimError, match=r"f16: the flight control system moves the elevator "
                                          r"with the state .* an FCS in the loop"):
        FDM("f16", altitude=3000.0).check_open_loop(120.0)


def test_open_loop_aircraft_pass():
    for name in ("c172p", "pa28", "Camel"):
        FDM(name).check_open_loop(35.0)


@pytest.mark.parametrize("args", [["import-jsbsim", "f16", "--V", "120", "--out", "OUT"],
                                  ["crosscheck", "--jsbsim", "f16", "--V", "120"],
                                  ["crosscheck", "--jsbsim", "f16", "--V", "120",
                                   "--aircraft", "OUT"]])
def test_cli_refuses_f16_in_one_line(tmp_path, args):
    out = tmp_path / "x.toml"
    if "--aircraft" in args:
        p = _cli("import-jsbsim", "c172p", "--out", str(out))
        assert p.returncode == 0, p.stderr
    p = _cli(*[str(out) if a == "OUT" else a for a in args])
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    (err,) = [x for x in p.stderr.splitlines() if x.startswith("spiralctl: error:")]
    assert "FCS in the loop" in err
    if args[0] == "import-jsbsim":
        assert not out.exists()


def test_a_step_the_surface_does_not_follow_is_refused(monkeypatch):
    """The backstop: a step that JSBSim's elevator does not fly stops the comparison."""
    import warnings

    from spiralctl.aircraft.aircraft_file import parse_aircraft
    from spiralctl.jsbsim.importer import import_jsbsim

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ac = parse_aircraft(import_jsbsim("c172p", None).text, "c172p.toml")
    real = cc.JSBSimModel.cmd_for

    def half(self, j, position):  # an FCS that halves the elevator step
        c = real(self, j, position)
        return c if j else 0.5 * c + 0.5 * real(self, j, 0.0)

    monkeypatch.setattr(cc.JSBSimModel, "cmd_for", half)
    with pytest.raises(JSBSimError, match=r"JSBSim flew an elevator step of .* where -5 deg "
                                          r"was asked"):
        cc.crosscheck(ac, "c172p", 35.0, math.radians(30), None, math.radians(-5), 2.0)
