"""Property tests of the Python API's argument checks (hypothesis, bounded).

Over the public signatures, arbitrary values (numbers of every kind, NaN,
inf, -0.0, bool, None, str, complex, lists, dicts) either give a result or
raise a :class:`spiralctl.errors.SpiralctlError`, never another exception, and
a bad argument is an :class:`~spiralctl.errors.InputError` that names it. Each
example runs under a deadline; the examples are few (the whole file takes
about 10 s). The cases of ``benchmarks/bench_api_hostile.py`` run too: the
quick ones here, all of them in the slow test.
"""

from __future__ import annotations

import math
import sys
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import spiralctl
from spiralctl import validate
from spiralctl.analysis import hq, modes
from spiralctl.errors import InputError, SpiralctlError

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import bench_api_hostile as bench  # noqa: E402

#: Anything a caller may pass where a number is expected.
anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10**30, 10**30),
    st.booleans(), st.none(), st.text(max_size=4), st.complex_numbers(max_magnitude=1e3),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.sampled_from([-0.0, 0, np.float64("nan"), np.int64(3), np.array(1.5),
                     np.array([1j]), np.array([1.0, "x"], dtype=object), b"1"]),
)
#: Valid-looking numbers (small, finite) mixed with anything.
number = st.one_of(st.floats(-2.0, 2.0), anything)

FAST = settings(deadline=timedelta(seconds=2), max_examples=60,
                suppress_health_check=[HealthCheck.too_slow])


def outcome(fn, *args, **kw):
    """The result of fn, or the SpiralctlError it raised (any other exception fails)."""
    try:
        return fn(*args, **kw)
    except SpiralctlError as e:
        assert str(e).strip() and "\n" not in str(e).strip()
        return e


def test_input_error_is_value_and_type_error():
    assert issubclass(InputError, ValueError) and issubclass(InputError, TypeError)
    with pytest.raises(TypeError):
        validate.real("abc", "x")
    with pytest.raises(ValueError):
        validate.real(math.nan, "x")


@pytest.mark.parametrize("value,shown", [
    (math.nan, "nan"), (math.inf, "inf"), (-0.0, "-0.0"), (True, "True (bool)"),
    (1j, "1j (complex)"), ("abc", "'abc' (str)"), (None, "None (NoneType)"),
])
def test_message_names_argument_and_value(value, shown):
    with pytest.raises(InputError) as ei:
        validate.tolerance(value, "rtol")
    assert str(ei.value) == f"rtol must be a finite number in (0, 1), got {shown}"


@FAST
@given(anything)
def test_real_checker(v):
    """real() returns a float equal to a real, finite input, else refuses it."""
    r = outcome(validate.real, v, "x")
    is_real = (isinstance(v, (int, float, np.integer, np.floating))
               or (isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "fiu")) \
        and not isinstance(v, bool)
    if is_real and math.isfinite(float(v)):
        assert r == float(v) and type(r) is float
    else:
        assert isinstance(r, InputError) and "x must be" in str(r)


@FAST
@given(anything, anything)
def test_positive_tolerance_integer(v, w):
    for fn, ok in ((validate.positive, lambda x: x > 0),
                   (validate.tolerance, lambda x: 0 < x < 1)):
        r = outcome(fn, v, "a")
        if not isinstance(r, InputError):
            assert ok(r) and math.isfinite(r)
    r = outcome(validate.integer, w, "n", lo=1, hi=10)
    if not isinstance(r, InputError):
        assert type(r) is int and 1 <= r <= 10 and not isinstance(w, (bool, float))


@FAST
@given(number, number, number, st.one_of(st.just(1e-10), anything), st.one_of(st.just(False),
                                                                              anything))
def test_trim(ac, V, phi, gamma, tol, climb):
    r = outcome(spiralctl.trim, ac, 20.0 + 20.0 * V if isinstance(V, float) else V,
                phi, gamma, tol=tol, climb=climb)
    if isinstance(r, spiralctl.GlidingTurn):
        assert r.residual < 1e-6 and isinstance(climb, bool)
        assert all(isinstance(x, float) for x in (r.V, r.phi, r.gamma))


@settings(deadline=timedelta(seconds=5), max_examples=25,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(number, st.one_of(st.just(1e-6), anything), st.one_of(st.just(1e-8), anything),
       st.one_of(st.just(0.05), anything), st.one_of(st.just(0.5), anything))
def test_simulate(turn, de, rtol, atol, dt, max_step):
    r = outcome(spiralctl.simulate, turn, de * 0.05 if isinstance(de, float) else de, 1.0,
                dt=_not_tiny(dt), rtol=rtol, atol=atol, max_step=max_step)
    if not isinstance(r, SpiralctlError):
        for name, v in (("rtol", rtol), ("atol", atol)):
            assert isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1, name
        assert np.all(np.isfinite(r.x[:, :len(r.t)]))


@FAST
@given(anything, anything, anything)
def test_hq_functions(a, b, c):
    for fn, args in ((hq.normalise_class, (a,)), (hq.spiral_limit, (a, b)),
                     (hq.roll_mode_limit, ("I", a)), (hq.phi_beta_increment, (a, b)),
                     (hq.dutch_roll_limits, ("I", "B", a, b)),
                     (hq.level_of, (a, hq.spiral_limit("I", "B"))), (hq.level_of, (1.0, c))):
        r = outcome(fn, *args)
        if fn is hq.level_of and not isinstance(r, SpiralctlError):
            assert r in (1, 2, 3, 4)


@FAST
@given(anything, anything, anything)
def test_modes_and_aircraft(ac, turn, a, b, c):
    for fn, args in ((modes.spiral_coefficient, (ac, a)), (modes.cross_coupling, (ac, a, b, c)),
                     (modes.mode_table, (a,)), (modes.phugoid_periods, (a,)),
                     (modes.modes, (a,)), (ac.deriv, ("Cnb", a)), (ac.deriv, (a, 0.1)),
                     (ac.stall_speed, (a, 0.0)), (ac.stall_speed, (1.0, b)),
                     (lambda x: ac.with_derivatives(Cnb=x), (a,)), (spiralctl.load_aircraft, (a,))):
        r = outcome(fn, *args)
        if fn is ac.stall_speed and not isinstance(r, SpiralctlError):
            assert math.isfinite(r) and r > 0


@FAST
@given(anything, anything, anything)
def test_grid(a, b, c):
    from spiralctl.maps.recovery import grid

    r = outcome(grid, a, b, c)
    if not isinstance(r, SpiralctlError):
        assert np.all(np.isfinite(r)) and r.size >= 1


@pytest.fixture(scope="module")
def lm(turn):
    from spiralctl.analysis import linear

    return linear.about_turn(turn)


def _not_tiny(dt):
    """`dt`, or 0.05 for a valid interval so small that the response is long to compute."""
    tiny = isinstance(dt, (int, float)) and not isinstance(dt, bool) and 0 < dt < 0.01
    return 0.05 if tiny else dt


@settings(deadline=timedelta(seconds=3), max_examples=40,
          suppress_health_check=[HealthCheck.too_slow])
@given(anything, anything)
def test_linear(turn, lm, a, b):
    from spiralctl.analysis import linear

    for fn, args, kw in ((linear.about_turn, (a,), {}),
                         (linear.about_quasi_equilibrium, (turn, a), {}),
                         (lm.response, (turn.x, turn.u, 1.0), {"dt": _not_tiny(a)}),
                         (lm.response, (a, turn.u, 1.0), {}),
                         (linear.linearize, (turn.aircraft, turn.x, turn.u, a), {}),
                         (linear.nonlinear_system, (turn.aircraft, b), {})):
        outcome(fn, *args, **kw)


@pytest.fixture(scope="module")
def turn(ac):
    return spiralctl.trim(ac, 35.0, math.radians(40), math.radians(-5))


def _run_cases(fx, labels=None):
    bad, n = [], 0
    cases = bench.cases(fx)
    assert labels is None or labels <= {c.label for c in cases}
    for case in cases:
        if labels is not None and case.label not in labels:
            continue
        for label, _name, hname, kw in case.calls():
            n += 1
            o, dt, e = bench.run_call(case.fn, case.args, kw, 10.0)
            if o in ("raw", "hang") or (o == "ok" and bench.expected_refusal(hname)):
                bad.append(f"{label}: {o} {type(e).__name__ if e else ''} {e or ''}")
    assert n > 10 * (len(labels) if labels else len(cases))  # every argument attacked
    return bad


#: The cases of the script that need neither the law, a sweep, the map kernel nor JSBSim.
QUICK = {"load_aircraft", "trim", "Aircraft.deriv", "Aircraft.spiral_coefficient",
         "Aircraft.stall_speed", "Aircraft.with_derivatives", "steady_state", "stall_bank",
         "speed_free_turn", "about_turn", "about_quasi_equilibrium", "linearize",
         "LinearModel.response", "modes", "mode_table", "phases", "separation_ratio",
         "normalise_class", "dutch_roll_limits", "level_of", "assess_modes", "assess",
         "draw_readings", "grid", "LawParameters", "PilotParameters"}


def test_bench_cases_quick(tmp_path):
    fx = bench.fixtures(tmp_path, heavy=False)
    assert _run_cases(fx, QUICK) == []


@pytest.mark.slow
def test_bench_cases_all(tmp_path):
    fx = bench.fixtures(tmp_path)
    assert _run_cases(fx) == []
