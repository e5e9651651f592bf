"""One verdict everywhere: the quaternion attitude, Eq. (21) and the sustained
criterion, the post-pull equilibrium, the horizon, the trimmed stall speed."""

import dataclasses
import json
import math

import numpy as np
import pytest

from spiralctl.analysis import criteria
from spiralctl.analysis.linear import about_quasi_equilibrium, about_turn
from spiralctl.analysis.simulate import simulate

from batch_integrator import integrate_batch
from spiralctl.errors import StallError, TrimError
from spiralctl.maps.recovery import classify_cells, recovery
from spiralctl.model import numeric as model
from spiralctl.model.trim import steady_state, trim

DEG = math.pi / 180


def cli(*argv):
    """(exit code, stdout, stderr) of the command line, in a forked child (tests/forked.py)."""
    from forked import run_forked

    return run_forked(list(argv))


# -- the attitude ------------------------------------------------------------------

def test_wings_level_pull_loops_through_theta_90_and_recovers(ac):
    """The former 'numerical_fault' strip: a wings-level pull loops the
    constant-speed aircraft over the top; the integration goes on through
    theta = 90 deg and Eq. (21) is met early."""
    t = trim(ac, 35.0, 0.0, -11.5 * DEG)
    r = simulate(t, -5 * DEG, 20.0)
    assert r.status == "completed"
    assert r.recovered and r.t_recovery == pytest.approx(2.44, abs=0.01)
    assert np.max(r.gamma) > 89 * DEG  # vertical climb: over the top of a loop
    # the quaternion keeps its norm (the kinematics conserve it)
    np.testing.assert_allclose(np.sum(r.quaternion**2, axis=0), 1.0, atol=1e-7)
    # and the speed is V along the whole 3-D path
    dp = np.gradient(r.position, r.t, axis=1)
    assert np.median(np.linalg.norm(dp, axis=0)) == pytest.approx(35.0, rel=1e-3)


def test_linear_models_are_unchanged(fig4):
    """Eigenvalues at the Fig. 4 trim equal those of the Euler-only model that the
    quaternion form replaced in the integrations (values recorded from it)."""
    before = np.array([-8.40769899e+00 + 0.j, -2.84787514e+00 - 4.38894444j,
                       -2.84787514e+00 + 4.38894444j, -6.45410724e-01 - 1.96311554j,
                       -6.45410724e-01 + 1.96311554j, -2.51718470e-03 - 0.2505672j,
                       -2.51718470e-03 + 0.2505672j])
    ev = np.sort_complex(np.linalg.eigvals(about_turn(fig4).A))
    np.testing.assert_allclose(ev, before, atol=1e-8)  # recorded to 9 digits


def test_fig4_response_is_unchanged(fig4):
    """The Fig. 4 numbers of the README (Euler integration) are reproduced."""
    r = simulate(fig4, -5 * DEG, 20.0)
    assert math.degrees(r.gamma.min()) == pytest.approx(-28.9744, abs=1e-3)
    assert math.degrees(r.gamma.max()) == pytest.approx(-4.33482, abs=1e-3)
    assert r.height_lost == pytest.approx(184.892, abs=0.01)


# -- the two verdicts ----------------------------------------------------------------

def test_fig5_meets_eq21_then_dives(fig5):
    r = simulate(fig5, -5 * DEG, 20.0)
    assert r.recovered and r.t_recovery == pytest.approx(0.374, abs=0.005)
    assert not r.sustained
    assert r.dives_after_recovery
    assert r.verdicts == {"eq21": True, "sustained": False}
    assert r.height_lost < 0.2 < 100 < r.height_lost_total
    from spiralctl.plotting.plotting import verdict_text
    assert "then dives" in verdict_text(r)


def test_sustained_conditions():
    s = criteria.sustained_from_summary
    g0 = -10 * DEG
    assert s(-9 * DEG, 1 * DEG, 40 * DEG, g0)          # stays above gamma0, ends climbing
    assert not s(-11 * DEG, 1 * DEG, 0.0, g0)          # dips below gamma0 after t*
    assert s(-9 * DEG, -2 * DEG, 10 * DEG, g0)         # descending, but wings level
    assert not s(-9 * DEG, -2 * DEG, 30 * DEG, g0)     # descending in a bank
    assert s(-9 * DEG, -2 * DEG, (360 - 10) * DEG, g0)  # the bank is taken modulo 360 deg
    np.testing.assert_array_equal(s(np.array([-9, -11]) * DEG, 0.0, 0.0, g0), [True, False])
    # a history: no t*, a stall, or a run that did not reach T is never sustained
    t = np.linspace(0, 20, 11)
    g = np.full(11, 1 * DEG)
    assert criteria.sustained(t, g, 0 * t, 1.0, g0, 20.0)
    assert not criteria.sustained(t, g, 0 * t, None, g0, 20.0)
    assert not criteria.sustained(t, g, 0 * t, 1.0, g0, 20.0, stalled=True)
    assert not criteria.sustained(t, g, 0 * t, 1.0, g0, 20.0, reached_T=False)


def test_batch_verdicts_equal_the_per_case_ones(ac):
    """simulate() and integrate_batch() give the same verdicts, t* and heights for
    the same trims and steps (both criteria), over a sample of cells and steps."""
    rng = np.random.default_rng(11)
    cells = [(0.0, -11.5), (1.0, -20.0), (2.0, -3.0)] + [
        (rng.uniform(0, 60), rng.uniform(-22, -1)) for _ in range(9)]
    turns, steps = [], []
    for ph, g in cells:
        try:
            turns.append(trim(ac, 35.0, ph * DEG, g * DEG))
        except TrimError:
            continue
        steps.append(rng.uniform(-8, -1) * DEG)
    x0 = np.stack([t.x for t in turns], axis=1)
    u = np.stack([t.u for t in turns], axis=1)
    u[0] += steps
    b = integrate_batch(x0, u, 35.0, ac.param_vector(), 20.0, alpha_stop=ac.alpha_stall,
                        rtol=1e-9, atol=1e-11)
    sus = b.sustained(np.array([t.gamma for t in turns]))
    eq = b.eq21()
    assert 0 < eq.sum() < len(turns) or 0 < sus.sum()
    for i, (t, d) in enumerate(zip(turns, steps)):
        r = simulate(t, d, 20.0)
        assert r.recovered == eq[i], (t.phi, t.gamma, d)
        assert r.sustained == sus[i], (t.phi, t.gamma, d)
        if r.t_recovery is not None:
            assert b.t_recovery[i] == pytest.approx(r.t_recovery, abs=2e-3)
            assert b.height_lost[i] == pytest.approx(r.height_lost, abs=0.02, rel=1e-3)
        assert b.height_lost_total[i] == pytest.approx(r.height_lost_total, rel=1e-3, abs=0.05)


def test_a_level_trim_held_by_no_pull_does_not_recover(ac):
    """A level trim (gamma0 = 0) is solved to a residual of 1e-10, which leaves
    sin(gamma) and its rate of order 1e-11: with no pull the response stays there,
    and neither engine may read Eq. (21) into that round-off (a level turn held
    reported RECOVERED at t* = 0 and 'then dives to -0.0 deg'), nor into an
    integrator's noise (simulate's unbounded steps put 1e-8 to 1e-6 into
    sin(gamma) at 44-50 deg of bank on one machine, and read recoveries there;
    the batch engine is held to the banks up to 45 deg: at its rtol of 1e-6 its
    error per step is above SIGN_TOL, and at 50 deg it reads one too). A pull
    of a hundredth of a degree still recovers, at the same t* in both
    engines."""
    turns = [trim(ac, 35.0, ph * DEG, 0.0) for ph in (0.0, 30.0, 45.0, 44.0, 50.0)]
    # the round-off this is about is there (and below the tolerance)
    sg = [abs(model.outputs_q(model.quaternion_state(t.x), t.u, 35.0, ac.param_vector())[0])
          for t in turns]
    assert max(sg) < criteria.SIGN_TOL
    x0 = np.stack([t.x for t in turns[:3]], axis=1)
    u = np.stack([t.u for t in turns[:3]], axis=1)
    b = integrate_batch(x0, u, 35.0, ac.param_vector(), 20.0, alpha_stop=ac.alpha_stall,
                        gamma0=np.zeros(3))
    assert not b.eq21().any() and np.all(np.isnan(b.t_recovery))
    for t in turns:
        r = simulate(t, 0.0, 20.0)
        assert r.t_recovery is None and not r.recovered and not r.sustained
        assert not r.dives_after_recovery
    lvl = turns[0]
    r = simulate(lvl, -0.01 * DEG, 20.0)
    u1 = u[:, :1].copy()
    u1[0] -= 0.01 * DEG
    b1 = integrate_batch(x0[:, :1], u1, 35.0, ac.param_vector(), 20.0, rtol=1e-9, atol=1e-11)
    assert r.recovered and b1.eq21()[0]
    assert b1.t_recovery[0] == pytest.approx(r.t_recovery, abs=2e-3)


def test_the_kernel_reads_signs_with_the_same_tolerance():
    """The compiled kernel keeps its own copy of SIGN_TOL (so that its caches follow
    a change): the two must be equal. Read from its source, without numba."""
    import ast
    import pathlib

    import spiralctl

    src = (pathlib.Path(spiralctl.__file__).parent / "maps" / "_kernel_jit.py").read_text()
    vals = [n.value.value for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Assign)
            and any(getattr(t, "id", None) == "_SIGN_TOL" for t in n.targets)]
    assert vals == [criteria.SIGN_TOL]


@pytest.mark.slow
def test_map_classes_equal_the_per_case_search(ac):
    """The batch map and the per-case search (scipy, rtol 1e-8) give the same class
    by both criteria, including wings-level cells (phi0 <= 2 deg)."""
    cells = [(1.0, -22.0), (40.0, -11.5), (40.0, -0.5), (50.0, -5.0)]
    P = np.array([c[0] for c in cells]) * DEG
    G = np.array([c[1] for c in cells]) * DEG
    tab = classify_cells(ac, 35.0, P, G, both=True)
    for i, (ph, g) in enumerate(cells):
        ref = recovery(trim(ac, 35.0, ph * DEG, g * DEG))
        assert tab.class_eq21[i] == ref.class_eq21, cells[i]
        assert tab.class_sustained[i] == ref.class_sustained, cells[i]
        if ref.classification == "recovered":
            assert tab.t_recovery[i] == pytest.approx(ref.t_recovery, abs=0.2)
            # the map's step, flown by simulate(), is recovered by Eq. (21)
            assert simulate(trim(ac, 35.0, ph * DEG, g * DEG), float(tab.step[i])).recovered


def test_wings_level_strip_has_no_fault(ac):
    """phi0 = 0 and 1 deg, gamma0 >= -22 deg: every trimmable cell recovers (Eq. 21)."""
    P = np.repeat([0.0, 1.0], 5) * DEG
    G = np.tile([-22.0, -16.0, -10.0, -4.0, -0.5], 2) * DEG
    tab = classify_cells(ac, 35.0, P, G)
    assert set(tab.class_eq21) == {"recovered"}, tab.reason


def test_verdicts_mirror_in_bank(ac):
    P = np.array([20.0, 35.0, 50.0]) * DEG
    G = np.array([-12.0, -6.0, -2.0]) * DEG
    a, b = classify_cells(ac, 35.0, P, G, both=True), classify_cells(ac, 35.0, -P, G, both=True)
    np.testing.assert_array_equal(a.class_eq21, b.class_eq21)
    np.testing.assert_array_equal(a.class_sustained, b.class_sustained)
    np.testing.assert_allclose(a.t_recovery, b.t_recovery, rtol=1e-6, equal_nan=True)


def test_criterion_selects_the_class_column(ac):
    e = classify_cells(ac, 35.0, 40 * DEG, -0.5 * DEG, both=True)
    assert classify_cells(ac, 35.0, 40 * DEG, -0.5 * DEG).class_sustained[0] == ""
    s = classify_cells(ac, 35.0, 40 * DEG, -0.5 * DEG, criterion="sustained")
    assert e.classification[0] == "recovered" and s.classification[0] == s.class_sustained[0]
    assert e.class_sustained[0] == s.class_sustained[0]
    assert s.counts()["recovered"] == int(s.class_sustained[0] == "recovered")
    with pytest.raises(ValueError):
        classify_cells(ac, 35.0, 0.0, 0.0, criterion="eq22")


# -- the post-pull equilibrium ---------------------------------------------------------

def test_post_pull_equilibrium_of_fig4(fig4):
    ss = steady_state(fig4, -5 * DEG)
    x = ss.x
    assert np.max(np.abs(model.rhs(x, ss.u, ss.V, fig4.aircraft))) < 1e-10  # all 7 equations
    assert math.degrees(ss.gamma) == pytest.approx(-18.35, abs=0.01)
    assert math.degrees(ss.phi) == pytest.approx(50.8, abs=0.1)
    assert math.degrees(ss.alpha) == pytest.approx(13.59, abs=0.01)
    assert ss.stable
    zeta, wn = ss.slow_mode()
    assert zeta == pytest.approx(0.063, abs=0.002) and wn == pytest.approx(0.40, abs=0.01)
    # the response spirals into it: its distance decays like exp(-0.025 t)
    r = simulate(fig4, -5 * DEG, 150.0, dt=0.1)
    gap = np.abs(r.gamma - ss.gamma)
    late = gap[r.t > 130].max()
    mid = gap[(r.t > 50) & (r.t < 70)].max()
    assert late < 1 * DEG
    assert late < mid * math.exp(-0.0252 * 60) * 1.5


def test_post_pull_equilibrium_without_a_step_is_the_trim(fig4):
    ss = steady_state(fig4, 0.0)
    np.testing.assert_allclose(ss.x, fig4.x, atol=1e-10)
    ev = np.sort_complex(np.linalg.eigvals(about_turn(fig4).A))
    np.testing.assert_allclose(np.sort_complex(ss.eigenvalues), ev, atol=1e-9)


def test_trim_de_prints_the_post_pull_equilibrium():
    rc, out, err = cli("trim", "--de", "-5", "--json")
    assert rc == 0, err
    d = json.loads(out)["post_pull"]
    assert d["stable"] and d["gamma_deg"] == pytest.approx(-18.35, abs=0.01)
    assert len(d["eigenvalues_1_s"]) == 7


# -- the command line --------------------------------------------------------------------

def test_simulate_cli_both_verdicts():
    rc, out, err = cli("simulate", "--gamma", "-0.5")
    assert rc == 0, err
    assert "RECOVERED at t* = 0.37 s by Eq. (21)" in out and "sustained: NO" in out
    rc, out, err = cli("simulate", "--phi", "0", "--gamma", "-11.5", "--json")
    d = json.loads(out)
    assert d["recovered"] and d["status"] == "completed"
    assert d["t_recovery_s"] == pytest.approx(2.44, abs=0.01)
    assert d["post_pull_equilibrium"] is None or "gamma_deg" in d["post_pull_equilibrium"]


def test_map_cli_prints_both_criteria(tmp_path):
    out = tmp_path / "m.csv"
    rc, so, err = cli("map", "--V", "35", "--phi", "0:40:20", "--gamma", "-10:0:5",
                      "--criterion", "sustained", "--out", str(out), "--no-progress")
    assert rc == 0, err
    assert "criterion eq21" in so and "criterion sustained (the 'class' column)" in so
    import csv
    rows = list(csv.DictReader(out.open()))
    assert all(r["class"] == r["class_sustained"] for r in rows)
    assert {"class_eq21", "height_lost_total_m", "alpha_max_deg", "load_factor_max"} <= set(rows[0])


# -- the stall speed ---------------------------------------------------------------------

def test_stall_speed_is_the_trimmed_one(ac):
    g = -11.5 * DEG
    vs = ac.stall_speed(1.0, g)
    trim(ac, vs * 1.001, 0.0, g)
    with pytest.raises(StallError):
        trim(ac, vs * 0.999, 0.0, g)
    assert ac.stall_speed(trimmed=False) < ac.stall_speed()
    assert ac.stall_speed() == pytest.approx(26.83, abs=0.01)


# -- the Ixz and asymmetry terms -----------------------------------------------------------

def test_asymmetric_aircraft_trims_with_aileron(ac):
    """A constant rolling moment Cl0 is held by aileron: at wings level the trim
    aileron is -Cl0/Clda to first order; Ixz = 0 leaves the model as it was."""
    asym = ac.with_derivatives(Cl0=0.002)
    t0, t1 = trim(ac, 35.0, 0.0, -5 * DEG), trim(asym, 35.0, 0.0, -5 * DEG)
    assert t0.delta_a == pytest.approx(0.0, abs=1e-12)
    assert t1.delta_a == pytest.approx(-0.002 / ac.deriv("Clda", t1.alpha), rel=0.05)
    tz = trim(dataclasses.replace(ac, Ixz=0.0), 35.0, 40 * DEG, -11.5 * DEG)
    ti = trim(dataclasses.replace(ac, Ixz=0.02 * ac.Ix), 35.0, 40 * DEG, -11.5 * DEG)
    assert tz.alpha == trim(ac, 35.0, 40 * DEG, -11.5 * DEG).alpha
    assert ti.delta_a != tz.delta_a  # Ixz couples the roll and yaw equations
    ev = np.linalg.eigvals(about_quasi_equilibrium(ti, -5 * DEG).A)
    assert np.all(np.isfinite(ev))
