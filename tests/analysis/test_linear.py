"""Linear models (spiralctl.analysis.linear): exact Jacobians, both linearizations of
Sec. V, the nlsys, and the paper's Figs. 8-9 result, with numbers."""

import json
import math

import control
import numpy as np
import pytest

from spiralctl.analysis.linear import (OUTPUT_NAMES, about_quasi_equilibrium, about_turn,
                              compare_linear, linearize, nonlinear_system)
from spiralctl.analysis.simulate import simulate
from spiralctl.cli import main
from spiralctl.errors import InputError, StallError
from spiralctl.model import numeric as model
from spiralctl.model.trim import trim

DE = math.radians(-5.0)
#: Mirror in bank: the lateral states beta, p, r, phi change sign.
MIRROR_X = np.diag([1, -1, -1, 1, -1, -1, 1.0])
MIRROR_U = np.diag([1, -1, -1.0])


def random_trims(ac, n=100, seed=20240603):
    """n trims at random (V, phi, gamma) draws; draws that stall are redrawn."""
    rng = np.random.default_rng(seed)
    out, stalled = [], 0
    while len(out) < n:
        V, phi, gamma = rng.uniform(30, 55), rng.uniform(-70, 70), rng.uniform(-15, 0)
        try:
            out.append(trim(ac, V, math.radians(phi), math.radians(gamma)))
        except StallError:
            stalled += 1
    return out, stalled


@pytest.fixture(scope="module")
def trims(ac):
    ts, stalled = random_trims(ac)
    assert len(ts) == 100
    assert stalled < 30, f"{stalled} stalled draws for 100 trims"
    return ts


def central_fd(f, z, h=1e-5):
    z = np.asarray(z, float)
    cols = []
    for j in range(z.size):
        e = np.zeros_like(z)
        e[j] = h * max(1.0, abs(z[j]))
        cols.append((f(z + e) - f(z - e)) / (2 * e[j]))
    return np.stack(cols, axis=-1)


def test_jacobians_match_central_differences_at_100_random_trims(ac, trims):
    """Symbolic A, B and the gamma row of C vs central differences of model.rhs:
    rtol 1e-6 (atol 1e-9 for entries that are zero); measured worst about 2e-10."""
    P = ac.param_vector()
    for t in trims:
        lm = about_turn(t)
        A_fd = central_fd(lambda x: model.rhs(x, t.u, t.V, P), t.x)
        B_fd = central_fd(lambda u: model.rhs(t.x, u, t.V, P), t.u)
        g_fd = central_fd(lambda x: np.atleast_1d(model.outputs(x, t.u, t.V, P)[0]), t.x)
        np.testing.assert_allclose(lm.A, A_fd, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(lm.B, B_fd, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(lm.sys.C[7], g_fd[0], rtol=1e-6, atol=1e-9)
        np.testing.assert_array_equal(lm.sys.C[:7], np.eye(7))
        assert not np.any(lm.sys.D)


def test_statespace_names(fig4):
    lm = about_turn(fig4)
    assert lm.sys.state_labels == list(model.STATE_NAMES)
    assert lm.sys.input_labels == ["delta_e", "delta_a", "delta_r"]
    assert lm.sys.output_labels == list(OUTPUT_NAMES) and OUTPUT_NAMES[-1] == "gamma"
    assert lm.kind == "gliding turn" and not np.any(lm.f0)


def test_control_linearize_agrees_within_its_forward_difference_error(ac, trims):
    """control.linearize uses forward differences (eps = 1e-6): its A differs from
    the exact one by at most 1e-6 (measured worst 2.6e-7), and the difference
    shrinks about tenfold with eps = 1e-7, so it is the difference error, not ours."""
    for t in trims[::10]:
        lm = about_turn(t)
        sys = nonlinear_system(ac, t.V)
        lin6 = control.linearize(sys, t.x, t.u)  # eps = 1e-6
        lin7 = control.linearize(sys, t.x, t.u, eps=1e-7)
        e6 = np.max(np.abs(lin6.A - lm.A))
        e7 = np.max(np.abs(lin7.A - lm.A))
        assert e6 < 1e-6
        assert e7 < e6 / 5
        assert np.max(np.abs(lin6.B - lm.B)) < 1e-7
        n = len(OUTPUT_NAMES)  # the nlsys has gamma_dot, load_factor, Cy after these
        assert np.max(np.abs(lin6.C[:n] - lm.sys.C)) < 1e-6
        assert np.max(np.abs(lin6.D[:n])) < 1e-7


def test_nlsys_response_matches_simulate(fig4):
    """control.input_output_response of the nlsys reproduces simulate()."""
    sys = nonlinear_system(fig4.aircraft, fig4.V)
    r = simulate(fig4, DE, 5.0, dt=0.05)
    u = np.repeat(r.u[:, :1], r.t.size, axis=1)
    io = control.input_output_response(sys, r.t, u, fig4.x, solve_ivp_method="DOP853",
                                       solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11})
    np.testing.assert_allclose(io.states, r.x, atol=1e-6)
    np.testing.assert_allclose(io.outputs[7], r.gamma, atol=1e-6)
    # The V parameter overrides the default speed.
    f35 = sys.dynamics(0, fig4.x, fig4.u, {"V": 35.0})
    f40 = sys.dynamics(0, fig4.x, fig4.u, {"V": 40.0})
    assert np.max(np.abs(f35)) < 1e-9 < np.max(np.abs(f40))


def test_about_turn_stays_at_trim_without_a_step(fig4):
    lm = about_turn(fig4)
    lr = lm.response(fig4.x, fig4.u, 10.0)
    assert np.max(np.abs(lr.x - fig4.x[:, None])) == 0.0
    assert np.max(np.abs(lr.gamma - fig4.gamma)) < 1e-12


def test_quasi_equilibrium_model(fig4):
    """Step (a): alpha' = q' = 0 at x1 with the lateral states of the trim; step (b):
    f(x1, u1) kept as the forcing, and the response starts at the trim state with
    slope f(x1, u1) + A1 (x_trim - x1)."""
    m1 = about_quasi_equilibrium(fig4, DE)
    P = fig4.aircraft.param_vector()
    lat = [1, 2, 4, 5, 6]
    np.testing.assert_array_equal(m1.x0[lat], fig4.x[lat])
    np.testing.assert_array_equal(m1.u0, fig4.u + [DE, 0, 0])
    f1 = model.rhs(m1.x0, m1.u0, fig4.V, P)
    np.testing.assert_array_equal(m1.f0, f1)
    assert np.max(np.abs(f1[[0, 3]])) < 1e-12
    assert np.max(np.abs(f1)) > 1e-2  # not an equilibrium
    A1, B1 = model.jacobians(m1.x0, m1.u0, fig4.V, P)
    np.testing.assert_array_equal(m1.A, A1)
    dt = 1e-4
    lr = m1.response(fig4.x, m1.u0, 0.1, dt)  # (T_MIN: the shortest horizon)
    slope = (lr.x[:, 1] - lr.x[:, 0]) / dt
    expect = f1 + A1 @ (fig4.x - m1.x0)
    np.testing.assert_allclose(slope, expect, rtol=1e-3, atol=1e-3 * np.max(np.abs(expect)))
    np.testing.assert_array_equal(lr.x[:, 0], fig4.x)


def test_linearize_mirror_symmetry(fig4, ac):
    """Mirror in bank: A(-phi) = M A(phi) M, B(-phi) = M B(phi) N."""
    mir = trim(ac, fig4.V, -fig4.phi, fig4.gamma)
    a, b = about_turn(fig4), about_turn(mir)
    np.testing.assert_allclose(b.A, MIRROR_X @ a.A @ MIRROR_X, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.B, MIRROR_X @ a.B @ MIRROR_U, rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def cmp4(fig4):
    return compare_linear(fig4, DE, 20.0)


def test_paper_sec_V_linear_about_turn_misses_the_dive(cmp4):
    """Paper Sec. V, Figs. 8-9, Fig. 4 case (V 35, phi 40, gamma -11.5, -5 deg).

    Metric: RMS error of gamma over 0-10 s against the nonlinear response.
    Measured: 7.15 deg about the gliding turn, 1.87 deg about the
    quasi-equilibrium, a factor of 3.8. The linear model about the turn lags
    the dive: at t = 8 s it is more than 8 deg above the nonlinear gamma, the
    quasi-equilibrium model within 5 deg; it also leaves the 2-deg/2-deg/s
    tolerance earlier (3.5 s against 5.8 s).
    """
    c = cmp4
    assert c.nonlinear.status == "completed"
    assert c.rms_ratio("gamma") > 2.0
    assert math.degrees(c.rms["qe"]["gamma"]) < 3.0
    i8 = int(np.searchsorted(c.t, 8.0))
    g_nl = np.interp(c.t[i8], c.nonlinear.t, c.nonlinear.gamma)
    assert g_nl < c.nonlinear.turn.gamma - math.radians(5)  # the nonlinear dive
    assert c.linear_turn.gamma[i8] - g_nl > math.radians(8)
    assert abs(c.linear_qe.gamma[i8] - g_nl) < math.radians(5)
    assert c.t_depart["turn"] < c.t_depart["qe"]


def test_compare_linear_bad_input(fig4):
    with pytest.raises(InputError):
        compare_linear(fig4, DE, tolerances={"alpha": 0.1})
    with pytest.raises(InputError):
        compare_linear(fig4, DE, tolerances={"phi": -1.0})
    with pytest.raises(InputError):
        compare_linear(fig4, math.nan)
    with pytest.raises(InputError):
        about_turn(fig4).response(fig4.x, fig4.u, -1.0)


def test_linearize_any_point(fig4):
    lm = linearize(fig4.aircraft, fig4.x, fig4.u + [DE, 0, 0], fig4.V)
    np.testing.assert_array_equal(lm.f0, model.rhs(lm.x0, lm.u0, fig4.V, fig4.aircraft))


def test_cli_compare_linear(tmp_path, capsys):
    png = tmp_path / "fig89.png"
    assert main(["compare-linear", "--json", "--plot", str(png)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["phi0_deg"] == 40 and d["gamma0_deg"] == -11.5 and d["d_delta_e_deg"] == -5
    assert d["rms_ratio_turn_over_qe"]["gamma"] > 2
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20000
    assert main(["compare-linear", "--T", "12"]) == 0
    out = capsys.readouterr().out
    assert "RMS error" in out and "quasi-equilibrium" in out


@pytest.mark.parametrize("argv, word", [
    (["compare-linear", "--phi", "95"], "bank"),
    (["compare-linear", "--de", "-60"], "travel"),
    (["compare-linear", "--T", "0"], "--T"),
    (["compare-linear", "--phi", "60"], "alpha_stall"),
    (["compare-linear", "--plot", "/nonexistent-dir/x.png"], "does not exist"),
    (["compare-linear", "--aircraft", "/nonexistent.toml"], "nonexistent.toml"),
])
def test_cli_compare_linear_bad_input_one_line_exit_2(argv, word, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spiralctl: error:") and word in err
