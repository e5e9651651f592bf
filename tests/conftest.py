import math
import os
import sys

import pytest
from hypothesis import settings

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


# Property tests draw the same examples on every run (reproducible CI);
# HYPOTHESIS_PROFILE=explore draws new ones.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
