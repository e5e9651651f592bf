"""The python-control system poses the paper's trim: find_operating_point == trim()."""

import math

import control
import numpy as np
import pytest

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.analysis.linear import NONLINEAR_OUTPUT_NAMES, about_turn, nonlinear_system
from spiralctl.analysis.simulate import simulate
from spiralctl.model import numeric as model
from spiralctl.model.trim import trim

STATES = list(model.STATE_NAMES)


@pytest.fixture(scope="module")
def ac():
    return default_aircraft()


def operating_point(sys, phi0, gamma0, x_guess, u_guess):
    """Eqs. (9)-(10) posed square: phi fixed, every derivative zero, gamma and Cy set."""
    x0 = np.array(x_guess, float)
    x0[STATES.index("phi")] = phi0
    y0 = np.zeros(len(NONLINEAR_OUTPUT_NAMES))
    y0[NONLINEAR_OUTPUT_NAMES.index("gamma")] = gamma0
    return control.find_operating_point(
        sys, x0, u_guess, y0, state_indices=[STATES.index("phi")],
        output_indices=[NONLINEAR_OUTPUT_NAMES.index(n) for n in ("gamma", "Cy")],
        deriv_indices=list(range(len(STATES))), root_method="hybr", root_kwargs={"tol": 1e-12},
        return_result=True)


@pytest.mark.parametrize("V, phi_deg, gamma_deg", [(35.0, 40.0, -11.5), (30.0, -25.0, -5.0)])
def test_find_operating_point_reproduces_trim(ac, V, phi_deg, gamma_deg):
    t = trim(ac, V, math.radians(phi_deg), math.radians(gamma_deg))
    sys = nonlinear_system(ac, V)
    # A guess far from the answer: wings-level-like attitude, zero lateral controls.
    op = operating_point(sys, t.phi, t.gamma, [0.12, 0.0, 0.0, 0.05, 0.05, 0.0, 0.0],
                         [-0.1, 0.0, 0.0])
    assert op.result.success, op.result.message
    assert np.max(np.abs(op.result.fun)) < 1e-12
    np.testing.assert_allclose(op.states, t.x, atol=1e-10, rtol=0)
    np.testing.assert_allclose(op.inputs, t.u, atol=1e-10, rtol=0)
    y = dict(zip(NONLINEAR_OUTPUT_NAMES, op.outputs))
    assert y["gamma"] == pytest.approx(t.gamma, abs=1e-12)
    assert abs(y["Cy"]) < 1e-12 and abs(y["gamma_dot"]) < 1e-12
    assert y["load_factor"] == pytest.approx(t.load_factor, rel=1e-10)


def test_linearize_copy_names_matches_the_exact_model(ac):
    t = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
    lin = control.linearize(nonlinear_system(ac, t.V), t.x, t.u, copy_names=True)
    assert lin.state_labels == STATES and lin.input_labels == list(model.INPUT_NAMES)
    assert lin.output_labels == list(NONLINEAR_OUTPUT_NAMES)
    np.testing.assert_allclose(lin.A, about_turn(t).A, atol=1e-6)  # forward differences


def test_gamma_dot_output_is_the_time_derivative_of_gamma(ac):
    """Central differences of the gamma output along a response == the gamma_dot output."""
    t = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
    r = simulate(t, math.radians(-5), 6.0, dt=0.001)
    sys = nonlinear_system(ac, t.V)
    y = np.array([sys.output(0, r.x[:, i], r.u[:, i]) for i in range(r.t.size)]).T
    g, gd = y[NONLINEAR_OUTPUT_NAMES.index("gamma")], y[NONLINEAR_OUTPUT_NAMES.index("gamma_dot")]
    fd = (g[2:] - g[:-2]) / (r.t[2:] - r.t[:-2])
    np.testing.assert_allclose(fd[10:-10], gd[1:-1][10:-10], atol=2e-5)
