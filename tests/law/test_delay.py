"""Reaction time: the recovery engaged after a delay (spiralctl.law.law, spiralctl.law.pilot)."""

import math

import numpy as np
import pytest

from spiralctl.law import law as L
from spiralctl.law.pilot import PilotParameters, SequencedPilot
from spiralctl.model.trim import trim

DE = math.radians(-5.0)


@pytest.fixture(scope="module")
def law(ac):
    return L.design(ac)


@pytest.fixture(scope="module")
def pilot(ac):
    return SequencedPilot.design(ac)


def run(*args):
    """(exit code, stdout, stderr) of the command line, in a forked child (tests/forked.py)."""
    from forked import run_forked

    return run_forked(list(args))


def test_tau_zero_is_the_undelayed_law_exactly(law, fig4):
    # per case: no "as flown" interval, the same controller from t = 0: identical flights
    a, b = L.fly(law, fig4, 20.0), L.fly_delayed(law, fig4, 0.0, DE, 20.0)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.x, b.x)
    assert a.height_lost == b.height_lost and a.t_recovery == b.t_recovery
    # the maps: the law vectors of the delayed law are the law's, with the engagement
    from spiralctl.law import rates

    x0, u0 = fig4.x[:, None], np.asarray(fig4.u, float)[:, None]
    c0, c1 = L.law_vectors(law, x0, u0, fig4.V), L.law_vectors(law, x0, u0, fig4.V, tau=0.0)
    assert np.array_equal(c0[:rates.N_NUMBERS], c1[:rates.N_NUMBERS])
    assert (c0[rates.CLOCK, 0], c1[rates.CLOCK, 0], c1[rates.T_ENGAGE, 0]) == (0.0, 1.0, 0.0)
    # batch flights: the clock state only changes the error norm -> agree to tolerance
    m0 = L.law_cells(law, None, 35.0, fig4.phi, fig4.gamma)
    m1 = L.delayed_cells(law, None, 35.0, fig4.phi, fig4.gamma, 0.0, DE)
    assert m1.cells.classification[0] == m0.cells.classification[0] == "recovered"
    assert m1.cells.height_lost[0] == pytest.approx(m0.cells.height_lost[0], abs=1e-3)
    assert m1.cells.t_recovery[0] == pytest.approx(m0.cells.t_recovery[0], abs=1e-4)


def test_before_tau_the_controls_are_held(law, fig4):
    r = L.fly_delayed(law, fig4, 1.5, DE, 3.0)
    before = r.t < 1.5
    u_held = L.held_controls(fig4.aircraft, fig4.u, DE, 1.5)
    assert np.allclose(r.u[:, before], u_held[:, None], atol=0, rtol=0)
    assert u_held[0] == pytest.approx(fig4.delta_e + DE)
    assert not np.allclose(r.u[:, r.t > 2.0], u_held[:, None])  # and then the law moves them


@pytest.mark.parametrize("rec,taus", [
    pytest.param("law", (0.0, 0.5, 1.0, 2.0, 3.0), marks=pytest.mark.slow),
    # The pilot relaxes the pull while rolling out; a short held pull first raises gamma
    # (phase A), so tau = 0.25 s loses less than tau = 0 (measured 15.5 against 16.2 m).
    # From 0.25 s on the height grows with the delay.
    ("pilot", (0.25, 1.0, 2.0, 3.0))])
def test_height_lost_grows_with_the_delay_at_fig4(law, pilot, fig4, rec, taus):
    h = [L.fly_delayed(law, fig4, tau, DE, 10.0, recoverer=rec, pilot=pilot) for tau in taus]
    assert all(r.recovered for r in h)
    hl = [r.height_lost for r in h]
    assert all(b > a for a, b in zip(hl, hl[1:])), hl
    ts = [r.t_recovery for r in h]
    assert all(b > a for a, b in zip(ts, ts[1:])), ts


@pytest.mark.slow
@pytest.mark.parametrize("rec", ["law", "pilot", "elevator"])
def test_batch_equals_per_case_on_sample_cells(ac, law, pilot, rec):
    cells = [(35.0, 10.0, -20.0), (35.0, 30.0, -5.0), (35.0, 40.0, -11.5), (30.0, 20.0, -15.0)]
    tau = 1.5
    V, ph, g = (np.array(c) for c in zip(*cells))
    m = L.delayed_cells(law, ac, V, np.radians(ph), np.radians(g), tau, DE, recoverer=rec,
                        pilot=pilot, T=10.0)
    for i, (v, p, gg) in enumerate(cells):
        r = L.fly_delayed(law, trim(ac, v, math.radians(p), math.radians(gg)), tau, DE, 10.0,
                          recoverer=rec, pilot=pilot)
        ok = r.recovered
        assert (m.cells.classification[i] == "recovered") == ok, (cells[i], m.cells.reason[i])
        if ok:
            assert m.cells.height_lost[i] == pytest.approx(r.height_lost, abs=0.02)
            assert m.cells.t_recovery[i] == pytest.approx(r.t_recovery, abs=2e-3)


@pytest.mark.slow
def test_mirror_bank(ac, law, pilot):
    ph = np.radians([40.0, -40.0, 25.0, -25.0])
    for rec in ("law", "pilot"):
        m = L.delayed_cells(law, ac, 35.0, ph, math.radians(-10.0), 1.0, DE, recoverer=rec,
                            pilot=pilot, T=10.0)
        c = m.cells
        assert list(c.classification[::2]) == list(c.classification[1::2])
        np.testing.assert_allclose(c.height_lost[::2], c.height_lost[1::2], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(c.t_recovery[::2], c.t_recovery[1::2], rtol=1e-9, atol=1e-9)


def test_stall_before_the_recovery_is_named(ac, law):
    # at 35 m/s, 50 deg of bank the -5 deg pull stalls the aircraft within a second
    m0 = L.delayed_cells(law, ac, 35.0, math.radians(50.0), math.radians(-10.0), 0.0, DE)
    m1 = L.delayed_cells(law, ac, 35.0, math.radians(50.0), math.radians(-10.0), 1.0, DE)
    assert m0.cells.classification[0] == "recovered"
    assert m1.cells.classification[0] == "not_recovered"
    assert L.stalled_before_recovery(m1)[0] and not L.stalled_before_recovery(m0)[0]


@pytest.mark.slow
def test_minimum_altitude_is_the_worst_recovered_cell(ac, law):
    phi = np.radians([0.0, 20.0, 40.0])
    gam = np.radians([-20.0, -10.0, 0.0])
    maps = {tau: L.delay_map(law, ac, np.array([35.0]), phi, gam, tau, DE) for tau in (0.0, 2.0)}
    rows = L.minimum_altitude(maps, [20.0, 40.0])
    for row in rows:
        for tau, m in maps.items():
            c = m.cells
            sel = (np.degrees(np.abs(c.phi)) <= row["bank_max_deg"] + 1e-9) & (
                c.classification == "recovered")
            assert row["height_m"][tau] == np.max(c.height_lost[sel])
    assert rows[1]["height_m"][2.0] >= rows[0]["height_m"][2.0]
    assert rows[1]["height_m"][2.0] > rows[1]["height_m"][0.0]


def test_pilot_limits(ac, law, pilot, fig4):
    r = L.fly_delayed(law, fig4, 1.0, DE, 10.0, recoverer="pilot", pilot=pilot)
    after = r.t > 1.0
    assert np.max(np.abs(r.p[after])) <= pilot.params.p_max * 1.1
    assert np.max(r.load_factor) <= pilot.params.n_max
    assert np.max(r.alpha) < ac.alpha_stall
    with pytest.raises(L.InputError):
        PilotParameters(p_max=-1.0)
    with pytest.raises(L.InputError):
        L.fly_delayed(law, fig4, -1.0, DE)
    with pytest.raises(L.InputError):
        L.fly_delayed(law, fig4, 1.0, DE, recoverer="autopilot")


@pytest.mark.slow
def test_cli_recover_delay(capsys):
    from spiralctl.cli import main

    assert main(["recover", "--delay", "2", "--V", "35", "--phi", "40", "--gamma", "-11.5",
                 "--T", "10"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("recovery law"))
    h0, h2 = (float(v) for v in line.split()[2:4])
    assert h2 > h0 > 0
    assert any(ln.strip().startswith("sequenced pilot") for ln in out.splitlines())
    for bad in (["--delay", "-1"], ["--delay", "abc"], ["--delay", "nan"],
                ["--delay", "25", "--T", "20"]):
        rc, out, err = run("recover", *bad)
        lines = err.strip().splitlines()
        assert rc == 2 and len(lines) == 1 and lines[0].startswith("spiralctl: error:"), err


@pytest.mark.slow
def test_one_batch_with_a_delay_per_cell_equals_one_batch_per_delay(ac, law):
    taus = np.array([0.0, 1.0, 2.5])
    ph, g = math.radians(40.0), math.radians(-11.5)
    m = L.delayed_cells(law, ac, 35.0, np.full(3, ph), np.full(3, g), taus, DE, T=10.0)
    for i, tau in enumerate(taus):
        s = L.delayed_cells(law, ac, 35.0, ph, g, float(tau), DE, T=10.0)
        # not bit for bit: the gain products (BLAS) round differently with the batch width,
        # and the adaptive steps follow; equal to the integration tolerance
        assert m.cells.height_lost[i] == pytest.approx(s.cells.height_lost[0], abs=1e-3)
        assert m.cells.t_recovery[i] == pytest.approx(s.cells.t_recovery[0], abs=1e-4)
    assert np.all(np.diff(m.cells.height_lost) > 0)
