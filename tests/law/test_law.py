"""The recovery law: design identities, limits, symmetry, and the nonlinear verdicts."""

import math
import sys

import numpy as np
import pytest
import scipy.linalg

from spiralctl.analysis.simulate import simulate
from spiralctl.errors import InputError, SpiralctlError
from spiralctl.law.law import (WINGS_LEVEL, LawParameters, closed_loop_eigenvalues, design, fly,
                           flight_path_angle)
from spiralctl.model import numeric as model
from spiralctl.model.trim import trim

DE = math.radians(-5)
#: Coarse grid of the acceptance: V = 30, 35 m/s, phi 0..70 step 10 deg, gamma -25..0 step 5 deg.
COARSE = [(V, ph, g) for V in (30.0, 35.0) for ph in range(0, 61, 15) for g in (-25, -15, -5, 0)]


@pytest.fixture(scope="module")
def law(ac):
    return design(ac)


def test_lqr_gains_solve_the_riccati_equation(law):
    """K = R^-1 B^T S with S the stabilising solution of the CARE (scipy, independent)."""
    for plant, Q, R, K in ((law.plant, law.Q, law.R, law.K),
                           (law.plant_lon, law.Q_lon, law.R_lon, law.K_lon)):
        A, B = np.asarray(plant.A), np.asarray(plant.B)
        S = scipy.linalg.solve_continuous_are(A, B, Q, R)
        np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ S), rtol=1e-8, atol=1e-10)


def test_design_model_is_the_exact_jacobian(law, fig4):
    A, B = model.jacobians(fig4.x, fig4.u, fig4.V, fig4.aircraft)
    i = [1, 2, 4, 5]
    np.testing.assert_array_equal(np.asarray(law.plant.A), A[np.ix_(i, i)])
    np.testing.assert_array_equal(np.asarray(law.plant.B), B[np.ix_(i, [1, 2])])
    assert law.plant.state_labels == ["beta", "p", "r", "phi"]


def test_closed_loop_is_stable_and_the_open_spiral_is_not(law, ac, fig4):
    e = closed_loop_eigenvalues(law)
    assert e["open_lateral"].real.max() > 0  # the spiral divergence the law must cure
    for key in ("lateral", "short_period", "full"):
        assert e[key].real.max() < 0, key
    assert len(e["full"]) == 11
    # the lateral closed loop equals A - B K computed by hand
    lat = law.plant
    np.testing.assert_allclose(np.sort_complex(e["lateral"]),
                               np.sort_complex(np.linalg.eigvals(lat.A - lat.B @ law.K)))
    end = trim(ac, fig4.V, 0.0, law.params.gamma_ref, climb=True)  # where the recovery ends
    assert closed_loop_eigenvalues(law, end)["full"].real.max() < 0


def test_flight_path_angle_is_eq8(fig4):
    r = simulate(fig4, DE, 3.0)
    g = [flight_path_angle(r.x[:, i]) for i in range(0, r.t.size, 10)]
    np.testing.assert_allclose(g, r.gamma[::10], atol=1e-13)


def test_controller_path_reproduces_the_plain_step(fig4):
    """A controller whose output is the stepped elevator gives the plain response."""
    u = fig4.u + np.array([DE, 0.0, 0.0])

    class Hold:
        n_states = 1
        x0 = np.array([0.0])

        def derivative(self, t, x, xc):
            return np.array([1.0])  # a clock: xc = t

        def output(self, t, x, xc):
            return u

    a = simulate(fig4, DE, 10.0)
    b = simulate(fig4, 0.0, 10.0, controller=Hold())
    # equal to the integrator's tolerance (rtol 1e-8): the controller's state joins
    # the error norm, so the two runs take different steps
    np.testing.assert_allclose(b.x, a.x, atol=2e-7)
    np.testing.assert_allclose(b.u, a.u, atol=0)
    np.testing.assert_allclose(b.xc[0], b.t, atol=1e-9)
    assert a.xc is None and b.recovered == a.recovered
    with pytest.raises(InputError, match="controller flies the elevator"):
        simulate(fig4, DE, 1.0, controller=Hold())


def test_fig4_recovers_with_the_law_within_limits(law, fig4):
    ac = fig4.aircraft
    r = fly(law, fig4)
    assert r.recovered and r.status == "completed" and r.t_recovery < 5.0
    assert np.all(r.alpha < ac.alpha_stall)
    e = simulate(fig4, DE)
    assert not e.recovered and r.height_lost < e.height_lost / 5
    # travel and rate limits of every surface (the travel to 1e-6 rad: the servo
    # position is sampled from DOP853's dense output, whose polynomial across the kink
    # where the aileron reaches its limit and leaves it overshoots the limit by an
    # amount that depends on where the steps fall, measured from 5e-13 to 1.1e-7 rad)
    lo = np.array([ac.delta_e_min, -ac.delta_a_max, -ac.delta_r_max])
    hi = np.array([ac.delta_e_max, ac.delta_a_max, ac.delta_r_max])
    assert np.all(r.u >= lo[:, None] - 1e-6) and np.all(r.u <= hi[:, None] + 1e-6)
    rate = np.abs(np.diff(r.u, axis=1)) / np.diff(r.t)
    assert rate.max() <= ac.surface_rate_max * (1 + 1e-6)
    assert rate.max() > 0.9 * ac.surface_rate_max  # the limit is met, so it is what binds
    assert abs(math.degrees(r.phi[-1])) < 1.0  # wings level at the end


def test_rate_limit_parameter_binds(ac, fig4):
    slow = design(ac, params=LawParameters(rate_max=math.radians(20)))
    r = fly(slow, fig4, 6.0)
    rate = np.abs(np.diff(r.u, axis=1)) / np.diff(r.t)
    assert rate.max() <= math.radians(20) * (1 + 1e-6)


def test_mirror_symmetry_of_the_law(law, ac, fig4):
    """Bank the other way: beta, p, r, phi, delta_a, delta_r change sign; the rest does not."""
    m = trim(ac, fig4.V, -fig4.phi, fig4.gamma)
    a, b = fly(law, fig4, 8.0), fly(law, m, 8.0)
    sx = np.array([1, -1, -1, 1, -1, -1, 1])[:, None]
    su = np.array([1, -1, -1])[:, None]
    np.testing.assert_allclose(b.x, sx * a.x, atol=1e-6)
    np.testing.assert_allclose(b.u, su * a.u, atol=1e-6)
    assert b.height_lost == pytest.approx(a.height_lost, abs=1e-4)


def test_bad_law_parameters():
    for kw in ({"tau": 0.0}, {"phi_max": -1.0}, {"rate_max": math.nan},
               {"phi_pull_full": 0.5, "phi_pull_none": 0.4}, {"gamma_ref": 1.0}):
        with pytest.raises(InputError):
            LawParameters(**kw)


@pytest.fixture(scope="module")
def coarse(ac, law):
    """Law and -5 deg elevator-only on every trimmable cell of the coarse grid."""
    rows = []
    for V, ph, g in COARSE:
        try:
            t = trim(ac, V, math.radians(ph), math.radians(g))
        except SpiralctlError:
            continue
        rows.append(((V, ph, g), t, fly(law, t), simulate(t, DE)))
    return rows


@pytest.mark.slow
def test_law_recovers_every_trimmable_coarse_cell(coarse, ac):
    assert len(coarse) > 20  # the grid really has trimmable cells at both speeds
    assert {c[0] for c, *_ in coarse} == {30.0, 35.0}
    worst = max(coarse, key=lambda row: row[2].height_lost)
    for c, t, r, _e in coarse:
        assert r.recovered, (c, r.status, r.message)
        assert np.all(r.alpha < ac.alpha_stall), c
        assert np.any(np.abs(r.phi) < WINGS_LEVEL), c  # wings level reached
    print(f"worst height lost with the law: {worst[2].height_lost:.1f} m at {worst[0]}",
          file=sys.stderr)


@pytest.mark.slow
def test_law_beats_elevator_only_or_the_cell_is_explained(coarse, law):
    """Where both recover the law loses less height, except in two explained kinds of cell.

    (a) gamma0 >= -1 deg: both recover within ~1 s and lose centimetres; the
    elevator-only step is ideal (instantaneous) while the law's elevator is
    rate-limited, which costs the law < 5 cm.
    (b) the -5 deg step flies closer to the stall than the law's alpha cap
    (alpha_stall - alpha_margin) allows the law.
    """
    both = [row for row in coarse if row[2].recovered and row[3].recovered]
    assert len(both) >= 6
    for c, t, r, e in both:
        if r.height_lost < e.height_lost:
            continue
        ideal_step = c[2] >= -1.0 and r.height_lost - e.height_lost < 0.05
        closer_to_stall = e.alpha.max() > law.alpha_pull
        assert ideal_step or closer_to_stall, (c, r.height_lost, e.height_lost)
    # and the law wins clearly where elevator only recovers with real height loss
    # (wings-level pulls that loop the aircraft recover too, since the attitude is a
    # quaternion: where such a step flies above the law's alpha cap, the step may win)
    real = [(r, e) for c, t, r, e in both if e.height_lost > 5.0]
    wins = sum(r.height_lost < e.height_lost for r, e in real)
    assert wins >= len(real) - sum(e.alpha.max() > law.alpha_pull for r, e in real)
    assert wins >= 0.8 * len(real)


@pytest.mark.slow
def test_robustness_small_sample(law):
    """Law designed once; 8 random aircraft (+-20 % on every derivative, Cnb in 0.04..0.09)."""
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[2] / "benchmarks"))
    from law_robustness import FIG4, perturbed, run_case

    from spiralctl.aircraft.aircraft_file import default_aircraft

    verdicts = []
    for k in range(8):
        ac = perturbed(default_aircraft(), np.random.default_rng([1, k]))
        verdicts.append(run_case(ac, law, FIG4)[0])
    assert verdicts.count("recovered") == len(verdicts), verdicts


def test_cli_recover_table_json_plot_and_errors(tmp_path, capsys):
    import json

    from spiralctl.cli import main

    png = tmp_path / "rec.png"
    assert main(["recover", "--V", "35", "--phi", "40", "--gamma", "-11.5",
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    for word in ("time to wings level", "time to gamma > 0", "height lost",
                 "peak load factor", "peak alpha", "Closed-loop eigenvalues"):
        assert word in out
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20000
    assert main(["recover", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["law"]["recovered"] is True and d["elevator_only"]["recovered"] is False
    assert d["law"]["alpha_max_deg"] < d["alpha_stall_deg"]
    assert d["law"]["t_wings_level_s"] is not None
    assert d["elevator_only"]["t_wings_level_s"] is None
    assert all(z[0] < 0 for z in d["eigenvalues_1_s"]["full"])
    for args, pat in ((["recover", "--de", "-60"], "beyond its travel"),
                      (["recover", "--plot", "/no/such/dir/x.png"], "does not exist"),
                      (["recover", "--V", "30", "--phi", "60"], "stall")):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.startswith("spiralctl: error:") and pat in err and err.count("\n") == 1


# -- the law's maps (the compiled kernel flying spiralctl.law.rates.law_rates) -------

#: Sample cells for batch == fly: (V [m/s], phi0 [deg], gamma0 [deg]); Fig. 4, its mirror,
#: both speeds, shallow to steep glides, wings level.
SAMPLE = [(35.0, 40.0, -11.5), (35.0, -40.0, -11.5), (35.0, 50.0, -20.0), (35.0, 10.0, -0.5),
          (30.0, 30.0, -20.0), (30.0, 5.0, -25.0), (30.0, 20.0, -3.0), (35.0, 0.0, -15.0)]


def _batch_vs_fly(law, ac, cells):
    from spiralctl.law.law import law_cells

    V, ph, g = (np.array(c, float) for c in zip(*cells))
    m = law_cells(law, ac, V, np.radians(ph), np.radians(g))
    flights = [fly(law, trim(ac, v, math.radians(p), math.radians(q))) for v, p, q in cells]
    return m, flights


def _documented_law(law, turn, x, xc):
    """The law as the module's text states it, in numpy: the reference of the tests."""
    p, eng = law.params, law.engage(turn)
    alpha, beta, pr, q, r, phi, theta = x
    sg = (np.sin(theta) * np.cos(beta) * np.cos(alpha) - np.sin(phi) * np.cos(theta)
          * np.sin(beta) - np.cos(phi) * np.cos(theta) * np.cos(beta) * np.sin(alpha))
    a_up = min(eng.alpha_level + p.k_gamma * (p.gamma_ref - np.arcsin(sg)), law.alpha_pull)
    s = np.clip((abs(phi) - p.phi_pull_full) / (p.phi_pull_none - p.phi_pull_full), 0, 1)
    a_ref = min(eng.alpha0 + 0.5 * (1 + np.cos(np.pi * s)) * (a_up - eng.alpha0),
                law.alpha_pull)
    k = law.K_lon[0]
    raw = np.concatenate([[eng.delta_e0 + law.k_ff * (a_ref - eng.alpha0)
                           - k @ [alpha - a_ref, q - eng.q0, xc[3]]],
                          -law.K @ np.array([beta, pr, r, phi])])
    lo, hi = law.limits()
    cmd = np.clip(raw, lo, hi)
    servo = np.clip((cmd - xc[:3]) / p.tau, -law.rate_max, law.rate_max)
    # (back-calculation anti-windup, time constant 0.1 s)
    return np.append(servo, alpha - a_ref + (cmd[0] - raw[0]) / (-k[2] * 0.1))


def test_the_law_is_the_documented_law(law, ac):
    """LawController's rates (spiralctl.law.rates.law_rates, the function the kernel
    compiles) are the law of the module's text computed in numpy, in every regime
    (random states and servo positions that saturate the commands); the law vectors
    the kernel flies carry the numbers the controller uses, trim by trim."""
    from spiralctl.law import rates
    from spiralctl.law.law import LawController, law_vectors

    turns = [trim(ac, v, math.radians(p), math.radians(q)) for v, p, q in SAMPLE]
    rng = np.random.default_rng(5)
    saturated = 0
    for t in turns:
        sc = LawController(law, t)
        x = t.x + rng.normal(0, 0.2, 7)
        xc = sc.x0 + rng.normal(0, 0.3, 4)
        got = sc.derivative(0.0, x, xc)
        np.testing.assert_allclose(got, _documented_law(law, t, x, xc), rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_array_equal(sc.output(0.0, x, xc), xc[:3])
        saturated += np.any(np.abs(got[:3]) == law.rate_max)
    assert saturated >= 2  # the rate limit was exercised
    C = law_vectors(law, np.stack([t.x for t in turns], 1),
                    np.stack([t.u for t in turns], 1), [t.V for t in turns])
    for j, t in enumerate(turns):
        numbers = LawController(law, t).numbers
        assert [numbers[nm] for nm in rates.LAW_NUMBERS] == list(C[:rates.N_NUMBERS, j])
        assert C[rates.PHI0, j] == t.phi and C[rates.CLOCK, j] == 0.0


@pytest.mark.slow  # (a per-case reference: solve_ivp flights of sample cells)
def test_batch_law_matches_fly_on_sample_cells(law, ac):
    """Same verdict; t* within 1e-3 s, height lost within 1e-2 m; wings-level time within
    fly's 0.02 s output sampling; peak alpha and load factor close."""
    m, flights = _batch_vs_fly(law, ac, SAMPLE)
    for i, (c, r) in enumerate(zip(SAMPLE, flights)):
        assert (m.cells.classification[i] == "recovered") == r.recovered, c
        assert r.recovered, c  # the law recovers all of these
        assert abs(m.cells.t_recovery[i] - r.t_recovery) < 1e-3, c
        assert abs(m.cells.height_lost[i] - r.height_lost) < 1e-2, c
        lvl = np.flatnonzero(np.abs(r.phi) < WINGS_LEVEL)
        d = r.t[lvl[0]] - m.t_wings_level[i]
        assert -1e-6 <= d <= 0.02 + 1e-6, (c, d)
        assert abs(m.alpha_max[i] - r.alpha.max()) < math.radians(0.01), c
        assert abs(m.load_factor_max[i] - r.load_factor.max()) < 0.01, c
    # mirror symmetry through the batch engine
    assert m.cells.height_lost[1] == pytest.approx(m.cells.height_lost[0], abs=1e-4)


def test_batch_law_matches_fly_when_the_law_fails(ac):
    """A law with 2 deg of aileron stalls from V = 35, phi0 = 50, gamma0 = -20: both say so."""
    weak = design(ac, params=LawParameters(delta_a_max=math.radians(2.0)))
    cells = [(35.0, 50.0, -20.0), (35.0, 40.0, -11.5)]
    m, flights = _batch_vs_fly(weak, ac, cells)
    assert [r.status for r in flights] == ["stalled", "completed"]
    assert list(m.cells.classification) == ["not_recovered", "recovered"]
    assert "alpha reached alpha_stall" in m.cells.reason[0]


@pytest.mark.slow  # (the tests' numpy integrator itself)
def test_integrate_batch_with_a_hold_controller_is_the_fixed_control_run(fig4, ac):
    """A controller that outputs the fixed controls (and carries a clock) reproduces the
    controller-free batch run; without a controller nothing new is reported."""
    from batch_integrator import integrate_batch

    u = (fig4.u + np.array([DE, 0.0, 0.0]))[:, None]

    class Hold:
        n_states = 1
        x0 = np.zeros((1, 1))

        def derivative(self, x, xc, idx):
            return np.ones((1, idx.size))

        def output(self, x, xc, idx):
            return np.repeat(u, idx.size, axis=1)

    a = integrate_batch(fig4.x[:, None], u, 35.0, ac.param_vector(), 10.0, rtol=1e-9,
                        atol=1e-11)
    b = integrate_batch(fig4.x[:, None], None, 35.0, ac.param_vector(), 10.0, rtol=1e-9,
                        atol=1e-11, controller=Hold(), phi_level=math.radians(30))
    assert a.xc_end is None and a.t_level is None
    np.testing.assert_allclose(b.xc_end[0], b.t_end, rtol=1e-12)  # the clock reads t
    for f in ("t_end", "gamma_min", "height_lost"):
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), rtol=1e-6, err_msg=f)
    # peaks sampled at (and inside) the steps, whose placement the clock changes a little
    np.testing.assert_allclose(b.alpha_max, a.alpha_max, atol=1e-5)
    np.testing.assert_allclose(b.load_factor_max, a.load_factor_max, atol=1e-4)
    assert np.all(np.isnan(b.t_level))  # the Fig. 4 dive banks further: never |phi| < 30 deg
    c = integrate_batch(fig4.x[:, None], u, 35.0, ac.param_vector(), 1.0,
                        phi_level=math.radians(60))
    assert c.t_level[0] == 0.0  # |phi0| = 40 deg < 60 deg from the start
    assert list(a.status_names()) == list(b.status_names()) == ["completed"]


@pytest.mark.slow
def test_coarse_acceptance_through_the_batch_law_map(coarse, law, ac):
    """Every trimmable cell of the coarse grid recovers with the law without stalling,
    through law_map; and its verdict and numbers agree with the per-case fly() of every cell."""
    from spiralctl.law.law import law_map

    m = law_map(law, ac, [30.0, 35.0], np.radians(np.arange(0, 61, 15)),
                np.radians(np.array([-25.0, -15.0, -5.0, 0.0])))
    c = m.cells
    assert len(m) == len(COARSE)
    flyable = c.classification != "trim_infeasible"
    assert set(c.classification[flyable]) == {"recovered"}
    assert np.all(m.alpha_max[flyable] < ac.alpha_stall)
    assert np.all(np.isfinite(m.t_wings_level[flyable]))
    assert m.counts()["recovered"] == len(coarse) > 20  # the same trimmable cells as trim()
    key = {(V, ph, g): i for i, (V, ph, g) in enumerate(COARSE)}
    for cell, _t, r, _e in coarse:
        i = key[cell]
        assert c.classification[i] == ("recovered" if r.recovered else "not_recovered")
        if cell[2] == 0:
            # gamma0 = 0: gamma and gamma_dot are both ~1e-7 in the first 0.02 s; Eq. (21)
            # can hold for a few ms there, which the batch's step ends see and fly()'s
            # 0.02 s samples (and its upward-crossing event, gamma(0) = 0) can miss.
            # The batch's t* is never the later one.
            assert c.t_recovery[i] <= r.t_recovery + 1e-3, cell
            continue
        assert abs(c.t_recovery[i] - r.t_recovery) < 1e-3, cell
        assert abs(c.height_lost[i] - r.height_lost) < 1e-2, cell
    w = int(np.nanargmax(c.height_lost))
    print(f"batch law map, worst height lost {c.height_lost[w]:.1f} m at V = {c.V[w]:g}, "
          f"phi0 = {math.degrees(c.phi[w]):g}, gamma0 = {math.degrees(c.gamma[w]):g}",
          file=sys.stderr)


def test_cli_map_law_writes_both_maps_and_the_plot(tmp_path, capsys):
    import csv

    from spiralctl.cli import main

    out, png = tmp_path / "m.csv", tmp_path / "m.png"
    assert main(["map", "--V", "35", "--phi", "30:50:10", "--gamma", "-12:0:12", "--law",
                 "--out", str(out), "--plot", str(png), "--no-progress"]) == 0
    text = capsys.readouterr().out
    law_csv = tmp_path / "m_law.csv"
    assert f"wrote {out}" in text and f"wrote {law_csv}" in text and f"wrote {png}" in text
    elev = list(csv.DictReader(out.open()))
    lawr = list(csv.DictReader(law_csv.open()))
    assert len(elev) == len(lawr) == 6
    assert [(r["phi0_deg"], r["gamma0_deg"]) for r in elev] == \
        [(r["phi0_deg"], r["gamma0_deg"]) for r in lawr]
    n_rec = sum(r["class"] == "recovered" for r in lawr)
    assert f"with the recovery law: recovered {n_rec}," in text
    assert n_rec == 6 and any(r["class"] != "recovered" for r in elev)  # Fig. 4-like cells
    for r in lawr:
        assert float(r["alpha_max_deg"]) < 15.0 and float(r["t_wings_level_s"]) >= 0
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20000
    # without --law: no law file, the elevator-only CSV is the same
    out2 = tmp_path / "e.csv"
    assert main(["map", "--V", "35", "--phi", "30:50:10", "--gamma", "-12:0:12",
                 "--out", str(out2), "--no-progress"]) == 0
    assert "recovery law" not in capsys.readouterr().out
    assert out2.read_text() == out.read_text() and not (tmp_path / "e_law.csv").exists()
