"""One recovery case (spiralctl.law.case): what `recover` renders, computed once."""

import json
import math
import subprocess
import sys

import pytest

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.errors import InputError
from spiralctl.law.case import recovery_case
from spiralctl.model.trim import trim


@pytest.fixture(scope="module")
def fig4():
    ac = default_aircraft()
    return trim(ac, 35.0, math.radians(40.0), math.radians(-11.5))


@pytest.fixture(scope="module")
def case(fig4):
    """The Fig. 4 case with a -5 deg pull, over 20 s."""
    return recovery_case(fig4, math.radians(-5.0), 20.0)


# (a process of its own; tests/cli/test_cli_thin.py checks the same rendering in this one)
@pytest.mark.slow
def test_the_command_line_renders_the_case(case):
    """``recover --json`` is the case's to_dict (the inputs echoed as given)."""
    r = subprocess.run([sys.executable, "-m", "spiralctl", "recover", "--V", "35", "--phi", "40",
                        "--gamma", "-11.5", "--de", "-5", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    want = json.loads(json.dumps(case.to_dict()))
    want["elevator_only"]["d_delta_e_deg"] = -5.0
    for key in ("elevator_only", "law", "design_point", "K_lateral", "K_elevator",
                "eigenvalues_1_s", "eigenvalues_wings_level_1_s"):
        assert got[key] == want[key], key
    assert "delay" not in got and "delay" not in want


def test_the_pull_alone_dives_and_the_law_recovers(case):
    """The Fig. 4 case: the elevator step does not recover by Eq. (21), the law does,
    with its closed loop stable at the design turn and wings level."""
    d = case.to_dict()
    assert not d["elevator_only"]["recovered"] and d["law"]["recovered"]
    for eig in (case.eigenvalues["full"], case.eigenvalues_wings_level["full"]):
        assert max(z.real for z in eig) < 0
    assert case.note is None and case.delayed is None


def test_a_reaction_time_longer_than_the_horizon_is_refused(fig4):
    with pytest.raises(InputError, match="shorter than the horizon"):
        recovery_case(fig4, math.radians(-5.0), 5.0, tau=6.0)
