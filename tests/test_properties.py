"""Property tests (hypothesis) over random conditions: mirror symmetry in bank,
trim residual, and invariance to the units a value was given in.

Budgets: 200 + 25 + 60 examples (a few seconds).
"""

import math
import re

import numpy as np
import pint
from hypothesis import given, settings
from hypothesis import strategies as st

from spiralctl.aircraft.aircraft_file import default_aircraft_path, parse_aircraft
from spiralctl.analysis.simulate import simulate
from spiralctl.errors import StallError, TrimError
from spiralctl.model.trim import trim

LAT_SIGN = np.array([1, -1, -1, 1, -1, -1, 1])  # alpha beta p q r phi theta
U_SIGN = np.array([1, -1, -1])  # delta_e delta_a delta_r

conditions = st.tuples(st.floats(28, 60), st.floats(0.5, 70), st.floats(-25, 3))


def _trim_or_none(ac, V, phi_deg, gamma_deg):
    try:
        return trim(ac, V, math.radians(phi_deg), math.radians(gamma_deg))
    except (StallError, TrimError):
        return None


@settings(max_examples=200)
@given(conditions)
def test_trim_mirror_symmetry(ac, cond):
    V, phi, gamma = cond
    a = _trim_or_none(ac, V, phi, gamma)
    b = _trim_or_none(ac, V, -phi, gamma)
    assert (a is None) == (b is None)  # the envelope is symmetric too
    if a is None:
        return
    assert a.residual < 1e-10 and b.residual < 1e-10
    np.testing.assert_allclose(b.x, LAT_SIGN * a.x, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(b.u, U_SIGN * a.u, rtol=1e-8, atol=1e-12)
    assert b.psi_dot == -a.psi_dot or abs(b.psi_dot + a.psi_dot) < 1e-12


@settings(max_examples=25)
@given(conditions, st.floats(-6, 2))
def test_response_mirror_symmetry(ac, cond, de_deg):
    V, phi, gamma = cond
    a = _trim_or_none(ac, V, phi, gamma)
    if a is None:
        return
    b = trim(ac, V, -math.radians(phi), math.radians(gamma))
    try:
        ra, rb = simulate(a, math.radians(de_deg), 8.0), simulate(b, math.radians(de_deg), 8.0)
    except Exception as e:  # a step beyond travel is refused for both alike
        assert type(e).__name__ == "InputError"
        return
    assert ra.status == rb.status and ra.recovered == rb.recovered
    n = min(ra.t.size, rb.t.size)
    np.testing.assert_allclose(rb.x[:, :n], LAT_SIGN[:, None] * ra.x[:, :n], atol=1e-6)
    np.testing.assert_allclose(rb.gamma[:n], ra.gamma[:n], atol=1e-6)


UREG = pint.UnitRegistry()
UNITS = {
    "m": ("kg", ["kg", "lb", "g", "slug", "tonne"]),
    "Ix": ("kg*m**2", ["kg*m**2", "slug*ft**2", "lb*ft**2", "kgf*m*s**2", "g*cm**2"]),
    "Iy": ("kg*m**2", ["kg*m**2", "slug*ft**2", "lb*in**2", "kgf*m*s**2"]),
    "Iz": ("kg*m**2", ["kg*m**2", "slug*ft**2", "lb*ft**2", "kgf*m*s**2"]),
    "S": ("m**2", ["m**2", "ft**2", "cm**2", "inch**2"]),
    "b": ("m", ["m", "ft", "inch", "cm", "mm"]),
    "cbar": ("m", ["m", "ft", "inch", "cm"]),
    "rho": ("kg/m**3", ["kg/m**3", "slug/ft**3", "g/cm**3", "lb/ft**3"]),
    "g": ("m/s**2", ["m/s**2", "ft/s**2"]),
    "alpha_stall": ("rad", ["deg", "rad", "arcmin"]),
}
BASE = default_aircraft_path().read_text()


@settings(max_examples=60)
@given(st.fixed_dictionaries({k: st.sampled_from(v[1]) for k, v in UNITS.items()}),
       conditions)
def test_units_invariance(ac, units, cond):
    text = BASE
    for key, unit in units.items():
        si_unit = UNITS[key][0]
        value = UREG.Quantity(getattr(ac, key), si_unit).to(unit).magnitude
        text, n = re.subn(rf'(?m)^{key} = .*$', f'{key} = "{value!r} {unit}"', text, count=1)
        assert n == 1
    other = parse_aircraft(text, "units.toml")
    for key in units:
        assert math.isclose(getattr(other, key), getattr(ac, key), rel_tol=1e-12)
    V, phi, gamma = cond
    a, b = _trim_or_none(ac, V, phi, gamma), _trim_or_none(other, V, phi, gamma)
    assert (a is None) == (b is None)
    if a is not None:
        np.testing.assert_allclose(b.x, a.x, rtol=1e-9, atol=1e-13)
        np.testing.assert_allclose(b.u, a.u, rtol=1e-9, atol=1e-13)
