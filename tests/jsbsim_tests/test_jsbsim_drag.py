"""Drag and thrust from JSBSim: the imported file flies the speed-free model, gliding as JSBSim.

The drag polar is probed in alpha with the elevator at trim (so the trim
elevator's drag is in it); the engine-off propulsive force is measured in
JSBSim's flight (0 N for its stopped piston engines). The reference is
JSBSim's own free glide (Newton on its accelerations, engine off) at the
same speed, bank and altitude.
"""

import math
import subprocess
import sys
import warnings

import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.jsbsim import crosscheck as cc  # noqa: E402
from spiralctl.model import flight as models  # noqa: E402
from spiralctl.aircraft.aircraft_file import parse_aircraft  # noqa: E402
from spiralctl.jsbsim.importer import import_jsbsim  # noqa: E402
from spiralctl.model.trim import trim_power_off  # noqa: E402


@pytest.fixture(scope="module")
def c172p():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim("c172p", None, V=35.0)
        return r, parse_aircraft(r.text, "c172p.toml")


def test_file_has_a_drag_polar_and_the_idle_thrust(c172p):
    r, ac = c172p
    assert ac.drag is not None and len(ac.drag) >= 2
    assert ac.idle_thrust == 0.0  # JSBSim's stopped engine: the propeller does not windmill
    assert "pitch-trimmed polar" in ac.notes["CD"]
    assert "no windmilling drag" in ac.notes["idle_thrust"]
    models.free_params(ac)  # a drag model: the speed-free model accepts it


def test_file_has_jsbsim_sideslip_drag(c172p):
    """The c172p's drag 0.17 qbar S |beta| (aero/coefficient/CDbeta) is imported as
    aero.CD_beta: 0.1692 measured, the corner of JSBSim's force along the stability
    x-axis (the model's drag axis), 0.45 % below the drag axis's 0.17; within 1 %. A
    JSBSim copy without that function imports 0."""
    r, ac = c172p
    assert ac.drag_beta == pytest.approx(0.17, rel=0.01)
    assert "one-sided slopes" in ac.notes["CD_beta"] and "at beta = 0" in ac.notes["CD_beta"]
    assert not any("sideslip" in w and w.startswith("aero.CD:") for w in r.warnings)
    from spiralctl.jsbsim import flight

    root, keep, n = flight.edited_root("c172p", drop_sideslip_drag=True)
    assert n == 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r0 = import_jsbsim("c172p", None, V=35.0, root=root)
    assert parse_aircraft(r0.text, "c172p.toml").drag_beta == 0.0
    assert "does not rise with sideslip" in r0.text


@pytest.mark.parametrize("V, phi", [(35.0, 0.0), (35.0, 30.0), (40.0, 20.0)])
def test_power_off_glide_within_half_a_degree_of_jsbsim(c172p, V, phi):
    _r, ac = c172p
    m = cc.JSBSimModel("c172p", 1000.0)
    jt = cc.jsbsim_trim(m, V, math.radians(phi), None)
    g_jsb = cc.windmill_glide(m, jt)
    assert g_jsb == pytest.approx(jt.gamma, abs=1e-9)  # no windmilling drag in JSBSim
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (a trim just below the fitted range at 40 m/s)
        t = trim_power_off(ac, V, math.radians(phi))
    assert abs(math.degrees(t.turn.gamma - g_jsb)) < 0.5, (math.degrees(t.turn.gamma),
                                                           math.degrees(g_jsb))


def test_cli_speed_free_power_off_trim(tmp_path):
    out = tmp_path / "c172p.toml"
    p = subprocess.run([sys.executable, "-m", "spiralctl", "import-jsbsim", "c172p", "--out",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    p = subprocess.run([sys.executable, "-m", "spiralctl", "trim", "--aircraft", str(out),
                        "--model", "speed-free", "--power-off", "--V", "35", "--phi", "30",
                        "--json"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr


def test_no_new_terms_writes_no_drag():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim("c172p", None, new_terms=False)
    assert "\nCD = " not in r.text and "[propulsion]" not in r.text
    assert "CD_beta" not in r.text
