"""The cross-check on the speed-free model, against a real JSBSim (skipped without it).

References that cannot be tuned: the speed-free linearisation holds the
constant-speed one as its first seven rows and columns (the same JSBSim
accelerations), and the speed-free run must fly like JSBSim with the speed
free, not like JSBSim with the speed held.
"""

import dataclasses
import math
import warnings

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.aircraft.aircraft_file import parse_aircraft  # noqa: E402
from spiralctl.cli import main  # noqa: E402
from spiralctl.errors import InputError  # noqa: E402
from spiralctl.jsbsim import crosscheck as cc  # noqa: E402
from spiralctl.jsbsim.importer import import_jsbsim, loader_knows_new_terms  # noqa: E402

PHI = math.radians(40)


@pytest.fixture(scope="module")
def c172p():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim("c172p", None, V=35.0, new_terms=loader_knows_new_terms(),
                          match_turn=(PHI, None))
    return parse_aircraft(r.text, "c172p.toml")


@pytest.fixture(scope="module")
def free(c172p):
    return cc.crosscheck(c172p, "c172p", 35.0, PHI, None, math.radians(-5), 20.0,
                         model="speed-free")


def test_speed_free_linearisation_extends_the_constant_speed_one():
    m = cc.JSBSimModel("c172p", 1000.0)
    jt = cc.jsbsim_trim(m, 35.0, PHI)
    A7 = cc.jsbsim_linearize(m, jt)
    A8 = cc.jsbsim_linearize(m, jt, speed_free=True)
    assert A8.shape == (8, 8)
    # (JSBSim keeps some state from call to call: equal to its finite-difference noise)
    np.testing.assert_allclose(A8[:7, :7], A7, rtol=1e-7, atol=1e-8)
    assert A8[7, 7] < 0  # drag grows with speed: V' falls as V rises
    g = 9.80665
    # V' against theta at the trim: the weight's along-path component, -g cos(gamma) in
    # a wings-level glide; here within the cosines of the bank (a loose bound, not tuned).
    assert -g <= A8[7, 6] < 0


def test_speed_free_modes_and_flight_match_jsbsim_speed_free(free):
    names = [m.name for m in free.modes_jsbsim]
    assert "phugoid" in names and "phugoid" in [m.name for m in free.modes_spiralctl]
    for a, b in cc.match_modes(free.modes_jsbsim, free.modes_spiralctl):
        assert b is not None and a.name == b.name
        la, lb = a.eigenvalue, b.eigenvalue
        assert abs(lb.real - la.real) <= 0.1 * abs(la.real), a.name
        assert abs(abs(lb.imag) - abs(la.imag)) <= 0.1 * abs(la.imag) + 1e-12, a.name
    assert abs(free.thrust) < 5.0  # the file's drag is JSBSim's at the glide [N]
    rms_free = free.rms["JSBSim, speed free"]["phi"]
    rms_held = free.rms["JSBSim, speed held"]["phi"]
    assert rms_free < 0.5 * rms_held
    s = free.summaries
    sp, jf = s["spiralctl (speed free)"], s["JSBSim, speed free"]
    assert sp["V_min"] < 34.0 and abs(sp["V_min"] - jf["V_min"]) < 1.0
    assert free.as_dict()["model"] == "speed-free"


def test_speed_free_needs_a_drag_model(c172p):
    bare = dataclasses.replace(c172p, drag=None)
    with pytest.raises(InputError, match="drag"):
        cc.crosscheck(bare, "c172p", 35.0, PHI, None, math.radians(-5), 20.0,
                      model="speed-free")
    with pytest.raises(InputError, match="model"):
        cc.crosscheck(c172p, "c172p", 35.0, PHI, None, math.radians(-5), 20.0,
                      model="fast")


def test_cli_model_speed_free(capsys):
    rc = main(["crosscheck", "--jsbsim", "c172p", "--V", "35", "--phi", "40",
               "--model", "speed-free"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "phugoid" in out.out and "spiralctl (speed free)" in out.out
    assert "trim thrust at JSBSim's glide" in out.out
