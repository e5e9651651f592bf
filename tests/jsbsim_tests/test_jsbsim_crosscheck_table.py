"""The cross-check table says where and why a run ends, and labels a gap over the overlap.

The pc7 at 60 m/s and 40 deg of bank with a 5 deg pull: spiralctl's
constant-speed run stalls near 2.1 s; JSBSim's runs on, passes the stall
alpha and departs (bank beyond 90 deg). An RMS gap over the first 2 s
only must not read as agreement over the run.
"""

import json
import subprocess
import sys

import pytest

jsbsim = pytest.importorskip("jsbsim")

ARGS = ["crosscheck", "--jsbsim", "pc7", "--V", "60", "--T", "10"]


def _cli(*extra):
    p = subprocess.run([sys.executable, "-m", "spiralctl", *ARGS, *extra], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return p.stdout


@pytest.fixture(scope="module")
def as_json():
    return json.loads(_cli("--json"))


def test_json_says_where_each_run_ends(as_json):
    s = as_json["summaries"]
    sp, held = s["spiralctl (constant speed)"], s["JSBSim, speed held"]
    assert sp["status"] == "stalled" and sp["ended_early"]
    assert 1.5 < sp["t_end_s"] < 3.0
    assert sp["end"].startswith(f"ends at {sp['t_end_s']:.2f} s: alpha reached alpha_stall")
    assert not held["ended_early"] and held["t_end_s"] == pytest.approx(10.0, abs=0.01)
    assert held["t_alpha_stall_s"] is not None and held["t_bank_beyond_90_s"] is not None
    assert "departs: bank beyond 90 deg" in held["end"]


def test_json_labels_the_gap_over_the_overlap(as_json):
    sp_end = as_json["summaries"]["spiralctl (constant speed)"]["t_end_s"]
    for lab in ("JSBSim, speed held", "JSBSim, speed free"):
        assert as_json["rms_window_s"][lab] == pytest.approx([0.0, sp_end])
        assert as_json["rms_over_overlap_only"][lab] is True


def test_text_says_where_and_why():
    out = _cli()
    assert "spiralctl (constant speed): ends at " in out
    assert "JSBSim, speed held: runs the 10 s; alpha passes alpha_stall" in out
    assert "departs: bank beyond 90 deg at" in out
    assert "RMS gap of JSBSim, speed held to spiralctl over the overlap 0..2." in out
    assert "s only [deg, deg/s]" in out
    assert "each column's numbers cover its own run" in out
