import math
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

from spiralctl.aircraft import default_aircraft  # noqa: E402


@pytest.fixture(scope="session")
def ac():
    return default_aircraft()


@pytest.fixture(scope="session")
def fig4(ac):
    from spiralctl.trim import trim

    return trim(ac, 35.0, math.radians(40), math.radians(-11.5))


@pytest.fixture(scope="session")
def fig5(ac):
    from spiralctl.trim import trim

    return trim(ac, 35.0, math.radians(40), math.radians(-0.5))
