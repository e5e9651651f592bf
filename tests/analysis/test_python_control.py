"""The linear models are python-control systems, the nonlinear model an nlsys.

Each python-control function is given the model as it is, and its answer is
checked against an independent computation (matrix exponential, resolvent,
Riccati equation, eigenvalues) or against the package's own exact Jacobians
and integrator.
"""

import copy
import math
import pickle

import control
import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_are

from spiralctl.analysis.linear import (OUTPUT_NAMES, SIGNAL_UNITS, LinearModel,
                                       about_quasi_equilibrium, about_turn, linearize,
                                       nonlinear_system)
from spiralctl.analysis.simulate import simulate
from spiralctl.model import numeric as model
from spiralctl.model.flight import thrust_law
from spiralctl.model.trim import trim

DE = math.radians(-5.0)


@pytest.fixture(scope="module")
def lm(fig4):
    return about_turn(fig4)


def rel(X, Y):
    """Largest entry of X - Y over the largest entry of Y [-]."""
    return float(np.max(np.abs(np.asarray(X) - Y)) / np.max(np.abs(Y)))


def test_the_model_is_a_statespace_with_named_signals(lm, fig4):
    assert isinstance(lm, control.StateSpace) and isinstance(lm, LinearModel)
    assert lm.sys is lm  # kept for code written when the system was an attribute
    assert lm.state_labels == list(model.STATE_NAMES)
    assert lm.input_labels == ["delta_e", "delta_a", "delta_r"]
    assert lm.output_labels == list(OUTPUT_NAMES)
    assert lm.output_index["gamma"] == 7 and lm.input_index["delta_a"] == 1
    assert lm.units["p"] == "rad/s" and lm.units["phi"] == "rad"
    assert lm.units["delta_e"] == "rad" and lm.units["gamma"] == "rad"
    assert set(lm.units) == set(lm.state_labels) | set(lm.input_labels) | set(lm.output_labels)
    assert lm.turn is fig4 and lm.kind == "gliding turn"
    np.testing.assert_array_equal(lm.x0, fig4.x)
    np.testing.assert_array_equal(lm.u0, fig4.u)
    assert lm.isctime() and lm.dt == 0
    assert "Operating point: gliding turn" in str(lm)


def test_nonlinear_system_signal_names_have_units(ac):
    sys = nonlinear_system(ac, 35.0)
    for name in sys.state_labels + sys.input_labels + sys.output_labels:
        assert name in SIGNAL_UNITS


def test_step_response_as_it_is_matches_the_matrix_exponential(lm):
    """y(t) = C A^-1 (e^{At} - I) B for a unit step from the trim (D = 0)."""
    T = np.linspace(0.0, 8.0, 81)
    resp = control.step_response(lm, T)
    assert resp.outputs.shape == (8, 3, T.size)
    Ainv_B = np.linalg.solve(lm.A, lm.B)
    for k in (10, 40, 80):
        y = lm.C @ (expm(lm.A * T[k]) - np.eye(7)) @ Ainv_B
        np.testing.assert_allclose(resp.outputs[:, :, k], y, rtol=1e-6, atol=1e-9)
    # No time vector given: python-control picks one from the poles.
    auto = control.step_response(lm)
    assert auto.time[-1] > 10.0 and np.all(np.isfinite(auto.outputs))
    assert auto.output_labels == lm.output_labels and auto.input_labels == lm.input_labels


def test_frequency_response_and_bode_plot_as_it_is(lm):
    """G(jw) = C (jw I - A)^-1 B at three frequencies; bode_plot draws it."""
    w = np.array([0.1, 1.0, 10.0])
    fr = control.frequency_response(lm, w)
    for k, wk in enumerate(w):
        G = lm.C @ np.linalg.solve(1j * wk * np.eye(7) - lm.A, lm.B)
        np.testing.assert_allclose(fr.magnitude[:, :, k], np.abs(G), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(fr.phase[:, :, k], np.angle(G), atol=1e-9)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cplt = control.bode_plot(lm[lm.output_index["p"], lm.input_index["delta_a"]], w)
    assert cplt.axes.shape == (2, 1)
    plt.close("all")


def test_poles_damp_and_ss2tf(lm):
    ev = np.sort_complex(np.linalg.eigvals(lm.A))
    np.testing.assert_allclose(np.sort_complex(control.poles(lm)), ev, rtol=1e-12)
    wn, zeta, poles = control.damp(lm, doprint=False)
    np.testing.assert_allclose(np.sort(wn), np.sort(np.abs(ev)), rtol=1e-10)
    g = control.ss2tf(lm[lm.output_index["phi"], lm.input_index["delta_a"]])
    dc = -(lm.C @ np.linalg.solve(lm.A, lm.B))[lm.output_index["phi"], lm.input_index["delta_a"]]
    assert float(np.real(g.dcgain())) == pytest.approx(dc, rel=1e-8)


def test_lqr_as_it_is_solves_the_riccati_equation(lm):
    Q, R = np.diag([1, 4, 1, 1, 1, 10, 1.0]), np.diag([1, 2, 3.0])
    K, S, E = control.lqr(lm, Q, R)
    P = solve_continuous_are(lm.A, lm.B, Q, R)
    np.testing.assert_allclose(S, P, rtol=1e-8)
    np.testing.assert_allclose(K, np.linalg.solve(R, lm.B.T @ P), rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(np.linalg.eigvals(lm.A - lm.B @ K)),
                               rtol=1e-8)
    assert np.all(np.real(E) < 0)


def test_feedback_and_series_give_plain_statespace(lm):
    """The loops built from the model are plain StateSpace (the operating point is the
    model's, not the loop's); their poles are those of A - B K."""
    K, _S, E = control.lqr(lm, np.eye(7), np.eye(3))
    Ky = np.hstack([K, np.zeros((3, 1))])  # the state outputs; not gamma
    cl = control.feedback(lm, Ky, inputs=lm.input_labels, outputs=lm.output_labels,
                          states=lm.state_labels)
    assert type(cl) is control.StateSpace
    assert cl.output_labels == lm.output_labels
    np.testing.assert_allclose(np.sort_complex(cl.poles()), np.sort_complex(E), rtol=1e-8)
    # Unity negative feedback of phi onto delta_a, by the operator and by control.feedback.
    siso = lm[lm.output_index["phi"], lm.input_index["delta_a"]]
    for loop in (control.feedback(siso, 1.0), siso.feedback(1.0)):
        assert type(loop) is control.StateSpace
        Acl = lm.A - np.outer(lm.B[:, 1], lm.C[lm.output_index["phi"]])
        np.testing.assert_allclose(np.sort_complex(loop.poles()),
                                   np.sort_complex(np.linalg.eigvals(Acl)), rtol=1e-8)
    ser = control.series(lm, np.eye(8))
    for other in (ser, lm * 2.0, lm + lm, -lm, siso, lm.sample(0.05)):
        assert type(other) is control.StateSpace
    w = np.array([0.3, 3.0])
    np.testing.assert_allclose(control.frequency_response(2.0 * lm, w).complex,
                               2.0 * control.frequency_response(lm, w).complex, rtol=1e-12)


def test_copy_and_pickle_keep_the_operating_point(lm):
    for other in (lm.copy(), copy.deepcopy(lm), pickle.loads(pickle.dumps(lm))):
        assert type(other) is LinearModel and other.turn.V == lm.turn.V
        np.testing.assert_array_equal(other.x0, lm.x0)
        np.testing.assert_array_equal(other.A, lm.A)
        assert other.state_labels == lm.state_labels and other.kind == lm.kind
        assert other.output_labels == lm.output_labels and other.gamma0 == lm.gamma0
    assert pickle.loads(pickle.dumps(lm)).name == lm.name
    cp = lm.copy()
    cp.x0[0] += 1.0
    assert cp.x0[0] != lm.x0[0]  # a copy, not a view


def test_the_constructor_needs_a_statespace(lm):
    with pytest.raises(TypeError, match="control.StateSpace"):
        LinearModel(lm.A, x0=lm.x0, u0=lm.u0, f0=lm.f0, gamma0=lm.gamma0, V=lm.V, kind="x")


def test_quasi_equilibrium_and_any_point_are_statespace_too(fig4, ac):
    q = about_quasi_equilibrium(fig4, DE)
    assert isinstance(q, control.StateSpace) and q.turn is fig4 and np.any(q.f0)
    o = linearize(ac, fig4.x, fig4.u, fig4.V)
    assert isinstance(o, control.StateSpace) and o.turn is None
    assert control.step_response(q, np.linspace(0, 1, 11)).outputs.shape == (8, 3, 11)


def test_speed_free_model_has_the_speed_state(fig4):
    sf = about_turn(fig4, "speed-free")
    assert sf.nstates == 8 and sf.state_labels[-1] == "V" and sf.units["V"] == "m/s"
    resp = control.step_response(sf, np.linspace(0.0, 2.0, 21))
    assert resp.outputs.shape == (9, 3, 21) and np.all(np.isfinite(resp.outputs))


@pytest.mark.parametrize("point", ["trim", "quasi-equilibrium"])
def test_control_linearize_of_the_nlsys_agrees_with_the_exact_jacobians(fig4, ac, point):
    """control.linearize (forward differences, eps = 1e-6) agrees with the symbolic
    Jacobians to 1e-6 relative (measured about 5e-9); the mean of forward and
    backward differences (eps = -1e-6), a central difference, to 1e-9 (measured
    about 1e-11). At the quasi-equilibrium, not an equilibrium, the nlsys's
    derivative there is the model's forcing f0."""
    lm = about_turn(fig4) if point == "trim" else about_quasi_equilibrium(fig4, DE)
    sys = nonlinear_system(ac, fig4.V)
    fwd = control.linearize(sys, lm.x0, lm.u0, copy_names=True)
    bwd = control.linearize(sys, lm.x0, lm.u0, eps=-1e-6)
    sub = fwd[[fwd.output_index[n] for n in OUTPUT_NAMES], :]  # the linear model's outputs
    assert sub.output_labels == lm.output_labels and fwd.state_labels == lm.state_labels
    assert fwd.input_labels == lm.input_labels
    assert rel(sub.A, lm.A) < 1e-6 and rel(sub.B, lm.B) < 1e-6 and rel(sub.C, lm.C) < 1e-6
    assert np.max(np.abs(sub.D)) < 1e-9
    n = len(OUTPUT_NAMES)
    assert rel((fwd.A + bwd.A) / 2, lm.A) < 1e-9
    assert rel((fwd.B + bwd.B) / 2, lm.B) < 1e-9
    assert rel((fwd.C[:n] + bwd.C[:n]) / 2, lm.C) < 1e-9
    np.testing.assert_allclose(sys.dynamics(0.0, lm.x0, lm.u0), lm.f0, atol=1e-12)


def test_control_linearize_of_the_speed_free_nlsys_agrees(ac):
    t = trim(ac, 40.0, math.radians(30), math.radians(-8))
    lm = about_turn(t, "speed-free")
    sys = nonlinear_system(ac, t.V, model="speed-free", thrust_law=thrust_law(ac, t, "trim"))
    fwd = control.linearize(sys, lm.x0, lm.u0)
    bwd = control.linearize(sys, lm.x0, lm.u0, eps=-1e-6)
    assert rel(fwd.A, lm.A) < 1e-6 and rel((fwd.A + bwd.A) / 2, lm.A) < 1e-9
    assert rel((fwd.B + bwd.B) / 2, lm.B) < 1e-9
    assert np.max(np.abs(sys.dynamics(0.0, lm.x0, lm.u0))) < 1e-9  # V' = 0 too


def test_input_output_response_of_the_nlsys_matches_simulate_for_an_elevator_step(fig4, ac):
    """A 3 s elevator step of -5 deg from the Fig. 4 turn, by python-control's
    integrator and by spiralctl.simulate: the same states and gamma."""
    r = simulate(fig4, DE, 3.0, dt=0.05)
    sys = nonlinear_system(ac, fig4.V)
    U = np.repeat((fig4.u + [DE, 0.0, 0.0])[:, None], r.t.size, axis=1)
    io = control.input_output_response(sys, r.t, U, fig4.x, solve_ivp_method="DOP853",
                                       solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    assert io.output_labels == list(sys.output_labels)
    assert np.max(np.abs(io.states[5] - fig4.phi)) > math.radians(1)  # it does move
    np.testing.assert_allclose(io.states, r.x, atol=1e-6)
    np.testing.assert_allclose(io.outputs[sys.output_index["gamma"]], r.gamma, atol=1e-6)
    # The linear model about the turn, fed the same step, starts on the same path.
    lin = control.forced_response(about_turn(fig4), r.t, U - fig4.u[:, None])
    early = r.t <= 0.5
    np.testing.assert_allclose(lin.states[:, early] + fig4.x[:, None], r.x[:, early], atol=2e-3)


def test_named_modes_take_the_model_as_it_is(lm, fig4):
    from spiralctl.analysis.modes import mode_table, modes

    by_model = {m.name: m.eigenvalue for m in modes(lm)}
    by_table = {m.name: m.eigenvalue for m in mode_table(fig4).modes}
    assert by_model.keys() == by_table.keys()
    for name, ev in by_model.items():
        assert ev == pytest.approx(by_table[name], rel=1e-12)
