"""Nonlinear responses: the paper's two cases, symmetry, convergence, stops."""

import math

import numpy as np
import pytest

from spiralctl.analysis.simulate import simulate
from spiralctl.model import numeric as model
from spiralctl.model.trim import trim

from batch_integrator import integrate_batch

DE = math.radians(-5)


def test_fig4_spiral_dive(fig4):
    """Paper Fig. 4: gamma first rises, then falls well below gamma0 while phi grows."""
    r = simulate(fig4, DE, 20.0)
    assert r.status == "completed" and not r.recovered and r.t_recovery is None
    g0 = fig4.gamma
    i_peak = int(np.argmax(r.gamma[r.t < 5]))
    assert r.gamma[i_peak] > g0 + math.radians(3)  # phase A: descent first decreases
    i_min = int(np.argmin(r.gamma))
    assert r.t[i_min] > r.t[i_peak]
    assert r.gamma[i_min] < g0 - math.radians(10)  # then a dive well below gamma0
    assert r.phi[i_min] > fig4.phi + math.radians(5)  # while the bank has grown
    assert np.all(r.alpha < fig4.aircraft.alpha_stall)


def test_fig5_recovery(fig5):
    """Paper Fig. 5: from gamma0 = -0.5 deg the same step recovers (Eq. 21)."""
    r = simulate(fig5, DE, 20.0)
    assert r.recovered and r.status == "completed"
    i = np.searchsorted(r.t, r.t_recovery)
    assert r.gamma[i + 1] > 0 and r.gamma_dot[i + 1] > 0
    assert r.t_recovery < 5.0


def test_zero_step_stays_in_trim(fig4):
    # The trim is an unstable equilibrium (spiral divergence): only integration
    # error moves it, so at tight tolerances it stays put to ~1e-10.
    r = simulate(fig4, 0.0, 5.0, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(r.x, fig4.x[:, None] * np.ones_like(r.x), atol=1e-9)
    np.testing.assert_allclose(r.gamma, fig4.gamma, atol=1e-9)


def test_mirror_symmetry_of_the_response(ac, fig4):
    m = trim(ac, fig4.V, -fig4.phi, fig4.gamma)
    a, b = simulate(fig4, DE, 12.0), simulate(m, DE, 12.0)
    sign = np.array([1, -1, -1, 1, -1, -1, 1])[:, None]
    np.testing.assert_allclose(b.x, sign * a.x, atol=1e-7)
    np.testing.assert_allclose(b.gamma, a.gamma, atol=1e-7)
    np.testing.assert_allclose(b.position[1], -a.position[1], atol=1e-4)  # east mirrored


def test_integrator_converges(fig4):
    """Tightening the tolerances by 1000 changes the response by < 1e-6 rad."""
    a = simulate(fig4, DE, 20.0)
    b = simulate(fig4, DE, 20.0, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(a.x - b.x)) < 1e-6
    c = simulate(fig4, DE, 20.0, method="Radau")  # a different method agrees too
    assert np.max(np.abs(a.x - c.x)) < 1e-5


def test_heading_and_path(fig4):
    """The trim path is a helix: psi = psi_dot t, height = V sin(gamma0) t."""
    r = simulate(fig4, 0.0, 10.0)
    np.testing.assert_allclose(r.psi, fig4.psi_dot * r.t, atol=1e-7)
    np.testing.assert_allclose(r.position[2], fig4.V * math.sin(fig4.gamma) * r.t, atol=1e-5)
    # the horizontal track is a circle of the trim's radius; its centre lies
    # to the right of the initial ground velocity (chi0: track angle, not heading)
    _psid, nd, ed, _hd = model.kinematics(fig4.x, 0.0, fig4.V)
    chi0 = math.atan2(ed, nd)
    cn, ce = -fig4.turn_radius * math.sin(chi0), fig4.turn_radius * math.cos(chi0)
    radius = np.hypot(r.position[0] - cn, r.position[1] - ce)
    np.testing.assert_allclose(radius, fig4.turn_radius, rtol=1e-6)


def test_stall_stops_the_integration(fig4):
    r = simulate(fig4, math.radians(-15), 20.0)
    assert r.status == "stalled" and not r.recovered
    assert r.alpha[-1] == pytest.approx(fig4.aircraft.alpha_stall, abs=1e-9)
    assert r.t[-1] < 2.0


def test_bad_step_and_horizon(fig4):
    from spiralctl.errors import InputError

    for kw in ({"d_delta_e": math.nan}, {"d_delta_e": math.radians(-40)},
               {"d_delta_e": DE, "T": 0.0}, {"d_delta_e": DE, "T": -1.0},
               {"d_delta_e": DE, "T": math.inf}):
        with pytest.raises(InputError):
            simulate(fig4, **kw)


def test_outputs_match_model(fig4):
    r = simulate(fig4, DE, 3.0)
    g, gd, n, _ = model.outputs(r.x, r.u, fig4.V, fig4.aircraft)
    # the Euler-form outputs of the Euler angles of the integrated quaternion
    np.testing.assert_allclose(g, r.gamma, atol=1e-13)
    np.testing.assert_allclose(n, r.load_factor, rtol=1e-13)
    # gamma_dot is the time derivative of gamma (central differences of the history)
    dg = np.gradient(r.gamma, r.t)
    np.testing.assert_allclose(r.gamma_dot[5:-5], dg[5:-5], atol=2e-4)


def test_integration_failure_is_reported_not_hidden(fig4, monkeypatch):
    """An integrator that cannot continue (the model turns to NaN after 1 s)
    gives status 'failed' with the integrator's message."""
    import spiralctl.analysis.simulate as sim

    from scipy.integrate import solve_ivp as real_solve

    real_rhs = model.rhs_q
    clock = {"t": 0.0}

    def rhs(x, u, V, P):
        out = real_rhs(x, u, V, P)
        return out * np.nan if clock["t"] > 1.0 else out

    def solve_ivp(f, span, y0, **kw):
        def timed(t, y):
            clock["t"] = t
            return f(t, y)
        return real_solve(timed, span, y0, **kw)

    monkeypatch.setattr(sim.model, "rhs_q", rhs)
    monkeypatch.setattr(sim, "solve_ivp", solve_ivp)
    r = simulate(fig4, DE, 5.0)
    assert r.status == "failed" and not r.recovered
    assert "integrator failed" in r.message
    assert r.t[-1] < 1.5


def test_the_evaluation_budget_stops_a_response(fig4, monkeypatch):
    """Past the limit 'evaluations', a response stops 'failed' within the next
    step, its history ending at the stop; under it, nothing changes."""
    import spiralctl.analysis.simulate as sim
    from spiralctl import validate

    from scipy.integrate import solve_ivp as real_solve

    n = [0]

    def solve_ivp(f, span, y0, **kw):
        def counted(t, y):
            n[0] += 1
            return f(t, y)
        return real_solve(counted, span, y0, **kw)

    monkeypatch.setattr(sim, "solve_ivp", solve_ivp)
    full = simulate(fig4, DE, 5.0)
    used = n[0]
    assert full.status == "completed" and used < validate.LIMITS["evaluations"]
    n[0] = 0
    with validate.raised(evaluations=used // 2):
        r = simulate(fig4, DE, 5.0)
    assert r.status == "failed" and "after %d right-hand-side evaluations" % (used // 2) in r.message
    assert used // 2 <= n[0] <= used // 2 + 16  # DOP853: 12 evaluations a step, 3 more for output
    assert 0 < r.t[-1] < 5.0 and np.all(np.diff(r.t) > 0)
    # the history up to the stop is the full run's
    m = r.t < r.t[-1]
    np.testing.assert_allclose(r.x[:, m], full.x[:, :m.sum()], rtol=0, atol=1e-12)
    with validate.raised(evaluations=used + 1):
        assert simulate(fig4, DE, 5.0).status == "completed"


def test_a_runaway_response_stops_at_the_evaluation_limit(ac, tmp_path, capsys):
    """An aircraft without roll damping (Clp > 0: a sign error) warns on loading;
    its response runs away (the roll rate grows without bound, the steps
    shrink) and stops at the evaluation limit, 'failed', with no verdict."""
    from spiralctl.aircraft.aircraft_file import default_aircraft_path
    from spiralctl.cli import main

    f = tmp_path / "undamped.toml"
    f.write_text(default_aircraft_path().read_text().replace("Clp = -0.48", "Clp = 0.41"))
    code = main(["simulate", "--aircraft", str(f), "--phi", "30", "--gamma", "-5",
                 "--de", "-5", "--limit", "evaluations=5000"])
    out, err = capsys.readouterr()
    assert code == 0
    assert err.count("spiralctl: warning: ") == 1 and "no roll damping" in err
    assert "status                        failed" in out
    assert "after 5000 right-hand-side evaluations" in out and "runs away" in out
    assert "NO VERDICT" in out and "NOT RECOVERED" not in out and "RECOVERED" not in out


def test_overflow_in_a_response_is_a_failure(fig4):
    """A response driven to overflow (an absurd elevator command after 0.2 s) ends
    'failed': the one-state model, evaluated on Python floats, where those
    raise, gives numpy's inf or NaN instead, as for a batch."""
    u0 = np.array([fig4.delta_e, fig4.delta_a, fig4.delta_r])
    with np.errstate(all="ignore"):
        r = simulate(fig4, 0.0, 1.0,
                     control=lambda t, x: u0 + np.array([1e30 if t > 0.2 else 0.0, 0, 0]))
    assert r.status == "failed" and not r.recovered
    with np.errstate(all="ignore"):
        assert np.all(np.isnan(model.ned_q(np.zeros(9), 35.0)))  # e = 0: no attitude


def test_batch_step_collapse_is_a_failure(fig4, monkeypatch):
    """The batch integrator marks a trajectory whose step collapses as 'failed'."""
    import spiralctl.analysis.simulate as sim

    real = model.rhs_q

    def rhs(x, u, V, P):  # NaN once alpha has grown (the pull's phase A)
        out = real(x, u, V, P)
        return np.where(x[0] > fig4.alpha + 0.02, np.nan, out)

    monkeypatch.setattr(sim.model, "rhs_q", rhs)
    u = fig4.u + np.array([DE, 0, 0])
    res = integrate_batch(np.stack([fig4.x, fig4.x], axis=1), np.stack([u, fig4.u], axis=1),
                              fig4.V, fig4.aircraft.param_vector(), T=5.0)
    assert sim.BATCH_STATUS[res.status[0]] == "failed"
    assert sim.BATCH_STATUS[res.status[1]] == "completed"  # the unstepped one is unaffected
