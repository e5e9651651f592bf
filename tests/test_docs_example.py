"""The example aircraft file of the docs loads, converts its units, and trims."""

import math
import warnings
from pathlib import Path

import pytest

from spiralctl import load_aircraft, trim

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "example_aircraft.toml"


def test_docs_page_includes_this_file():
    page = (ROOT / "docs" / "own_aircraft.rst").read_text()
    assert ".. literalinclude:: example_aircraft.toml" in page


def test_example_loads_without_warnings_in_si():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ac = load_aircraft(EXAMPLE)
    slug, ft, lb = 14.59390294, 0.3048, 0.45359237
    assert ac.m == pytest.approx(2750 * lb, rel=1e-9)
    assert ac.Ix == pytest.approx(1048 * slug * ft**2, rel=1e-7)
    assert ac.S == pytest.approx(184 * ft**2, rel=1e-12)
    assert ac.alpha_stall == pytest.approx(math.radians(15), rel=1e-12)
    assert ac.aero["Clr"] == (0.0, 0.9)
    assert ac.aero["Cyp"] == (0.0,)  # omitted optional key


def test_example_trims_a_gliding_turn():
    ac = load_aircraft(EXAMPLE)
    t = trim(ac, 50.0, math.radians(30), math.radians(-5))
    assert t.residual < 1e-10
    assert 0 < t.alpha < ac.alpha_stall


def test_the_readmes_python_examples_run_as_shown():
    """Each ```python block of the README runs as it stands, in a fresh namespace."""
    import re

    blocks = re.findall(r"^```python\n(.*?)^```", (ROOT / "README.md").read_text(),
                        re.S | re.M)
    assert len(blocks) >= 2
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
