"""Recovery criterion of Eq. (21) and the maps of Figs. 6-7: the paper's trends,
batch engine against the per-case reference, mirror symmetry, CLI errors."""

import csv
import math

import numpy as np
import pytest

from spiralctl.analysis.simulate import simulate

from batch_integrator import integrate_batch
from spiralctl.cli import main
from spiralctl.errors import InputError
from spiralctl.maps.recovery import (CLASSES, CellTable, classify_cells, grid, recovery,
                                recovery_at, recovery_map)

from boundaries import covering_cells, near_boundary

NONREC = ("not_recovered", "stall_limited")
PHI = grid(0, 56, 4)        # deg, coarse
GAM = grid(-25, 0, 5)       # deg, coarse


@pytest.fixture(scope="module")
def maps(ac):
    return {V: recovery_map(ac, V, np.radians(PHI), np.radians(GAM)) for V in (30.0, 35.0)}


def _cls2d(tab):
    return tab.classification.reshape(PHI.size, GAM.size)


def test_fig4_not_recovered_fig5_recovered(fig4, fig5, ac):
    r4, r5 = recovery(fig4), recovery(fig5)
    assert r4.classification in NONREC
    assert r5.classification == "recovered"
    # the reported step recovers in simulate(), and is within the stall limit
    resp = simulate(fig5, r5.step, 20.0)
    assert resp.t_recovery == pytest.approx(r5.t_recovery, abs=1e-6)
    assert r5.stall_step <= r5.step < 0
    assert simulate(fig5, r5.stall_step - math.radians(0.1), 20.0).status == "stalled"
    b = classify_cells(ac, 35.0, math.radians(40), np.radians([-11.5, -0.5]))
    assert list(b.classification) == [r4.classification, r5.classification]


def test_boundary_bank_falls_as_glide_steepens(maps):
    c = _cls2d(maps[35.0])
    first = []
    for j in range(GAM.size):
        hit = np.flatnonzero(np.isin(c[:, j], NONREC))
        first.append(PHI[hit[0]] if hit.size else np.inf)
    first = np.array(first)  # GAM ascending: steepest glide first
    assert np.all(np.diff(first) >= 0), first
    assert first[0] < first[-1]


def test_nonrecovery_region_grows_at_lower_speed(maps):
    c30, c35 = _cls2d(maps[30.0]), _cls2d(maps[35.0])
    nonrec35 = np.isin(c35, NONREC)
    assert nonrec35.sum() >= 5
    # every cell not recoverable at 35 m/s is not recoverable (or not even flyable) at 30
    assert not np.any(nonrec35 & (c30 == "recovered"))
    assert np.isin(c30, NONREC + ("trim_infeasible",)).sum() > np.isin(
        c35, NONREC + ("trim_infeasible",)).sum()


def test_mirror_symmetry(ac):
    phi = np.radians([10, 30, 45])
    gam = np.radians([-20, -10, -2])
    P, G = (a.ravel() for a in np.meshgrid(phi, gam))
    a = classify_cells(ac, 35.0, P, G)
    b = classify_cells(ac, 35.0, -P, G)
    assert list(a.classification) == list(b.classification)
    np.testing.assert_allclose(a.step, b.step, rtol=0, atol=1e-9, equal_nan=True)
    assert set(a.classification) & {"recovered"} and set(a.classification) & set(NONREC)


@pytest.mark.slow
def test_batch_agrees_with_reference(ac):
    phi, gam = grid(12, 52, 8), grid(-24, 0, 8)
    tab = recovery_map(ac, 35.0, np.radians(phi), np.radians(gam))
    c = tab.classification.reshape(phi.size, gam.size)
    nb = near_boundary(c).ravel()
    assert (~nb).sum() >= 6
    # six cells away from the boundary, drawn once (each per-case search takes seconds)
    pick = np.random.default_rng(3).choice(np.flatnonzero(~nb), size=6, replace=False)
    assert len(set(tab.classification[pick])) >= 2
    for i in np.sort(pick):
        ref = recovery_at(ac, 35.0, float(tab.phi[i]), float(tab.gamma[i]))
        assert ref.classification == tab.classification[i], (tab.phi[i], tab.gamma[i])
        if ref.classification == "recovered":
            assert tab.step[i] == pytest.approx(ref.step, abs=math.radians(1.05))


@pytest.mark.slow
def test_kernel_at_every_class_boundary_matches_tight_reference(ac):
    """The map's classes, both criteria, against the per-case search at rtol 1e-10 on
    cells that hold each side of every kind of class boundary of either criterion
    (30 m/s has every class of both next to every other)."""
    phi, gam = grid(0, 70, 2), grid(-25, 0, 1)
    tab = recovery_map(ac, 30.0, np.radians(phi), np.radians(gam), criterion="sustained")
    c = [np.asarray(col).reshape(phi.size, gam.size)
         for col in (tab.class_eq21, tab.class_sustained)]
    cells, sides = covering_cells(*c)
    assert {a for _k, a, _b in sides} >= {"recovered", "not_recovered", "stall_limited"}
    assert len(sides) >= 12
    for i, j in cells:
        ref = recovery_at(ac, 30.0, math.radians(phi[i]), math.radians(gam[j]), rtol=1e-10,
                          atol=1e-12, criterion="sustained")
        assert (ref.class_eq21, ref.class_sustained) == (c[0][i, j], c[1][i, j]), (phi[i],
                                                                                  gam[j])


@pytest.mark.slow  # (the tests' numpy integrator itself, against scipy)
def test_integrate_batch_matches_simulate(fig5, ac):
    des = np.radians([-2.0, -5.0, -8.0])
    x0 = np.repeat(fig5.x[:, None], 3, 1)
    u = np.repeat(fig5.u[:, None], 3, 1)
    u[0] += des
    b = integrate_batch(x0, u, 35.0, ac.param_vector(), 20.0, alpha_stop=ac.alpha_stall)
    for i, d in enumerate(des):
        r = simulate(fig5, d, 20.0)
        assert b.status_names()[i] == r.status
        assert b.t_recovery[i] == pytest.approx(r.t_recovery, abs=2e-3)
        assert b.height_lost[i] == pytest.approx(r.height_lost, rel=0.02, abs=0.01)


def test_trim_infeasible_and_classes(ac):
    t = classify_cells(ac, 35.0, math.radians(65), math.radians(-5))
    assert t.classification[0] == "trim_infeasible"
    assert set(t.counts()) == set(CLASSES)
    both = CellTable.concatenate([t, t])
    assert len(both) == 2 and both.record(1).classification == "trim_infeasible"


def test_grid_inclusive_and_errors():
    np.testing.assert_allclose(grid(0, 70, 1), np.arange(71))
    assert grid(-25, 0, 0.5).size == 51 and grid(0, 1, 0.3)[-1] == pytest.approx(0.9)
    for bad in ((0, 1, 0), (1, 0, 1), (0, 1, -1), (0, math.nan, 1)):
        with pytest.raises(InputError):
            grid(*bad)


def test_cli_map_csv_and_plot(tmp_path, capsys):
    out, png = tmp_path / "m.csv", tmp_path / "m.png"
    assert main(["map", "--V", "35", "--phi", "30:40:10", "--gamma", "-12:0:12",
                 "--no-progress", "--out", str(out), "--plot", str(png)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 4
    assert {"V_m_s", "phi0_deg", "gamma0_deg", "class", "step_deg", "t_star_s",
            "height_lost_m"} <= set(rows[0])
    assert all(r["class"] in CLASSES for r in rows)
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, words", [
    (["--phi", "0:70:0"], "step must be > 0"),
    (["--phi", "70:0:1"], "reversed"),
    (["--gamma", "0:-25:0.5"], "reversed"),
    (["--gamma", "-25:0:0.0001"], "raise it with --limit cells="),
    (["--phi", "0:1"], "start:stop:step"),
    (["--out", "/nonexistent-dir/m.csv"], "does not exist"),
])
def test_cli_map_bad_input(args, words, capsys):
    assert main(["map", "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("spiralctl: error:") and words in err


def test_batch_trims_warn_once_with_the_count_outside_the_data_range(monkeypatch):
    import dataclasses
    import warnings

    from spiralctl.aircraft.aircraft_file import (AircraftWarning, default_aircraft_path,
                                                  parse_aircraft)
    from spiralctl.maps import recovery as rec

    text = default_aircraft_path().read_text().replace(
        'surface_rate_max = "60 deg/s"\n',
        'surface_rate_max = "60 deg/s"\nalpha_data_min = "5 deg"\nalpha_data_max = "15 deg"\n')
    ac = parse_aircraft(text, "ranged.toml")
    # alpha 9.1, 2.8, 1.0, 2.8, 9.1 deg, and a cell below the stall (not trimmed)
    V = np.array([35.0, 50.0, 60.0, 50.0, 35.0, 25.0])
    phi, gam = np.full(V.size, math.radians(30)), np.full(V.size, math.radians(-5))
    want = r"^ranged\.toml: 3 of 5 trimmed cells trim at alpha 0\.97\.\.2\.81 deg, outside the " \
           r"alpha range of its aerodynamic data, 5\.00\.\.15\.00 deg \(limits\.alpha_data_min, " \
           r"alpha_data_max\): the derivatives are extrapolated there$"
    with pytest.warns(AircraftWarning, match=want) as w:
        z, cls, _ = rec.trim_cells(ac, V, phi, gam)
    assert len(w) == 1 and list(cls < 0) == [True] * 5 + [False]
    # the per-cell fallback (continuation in bank) counts too, without a warning per cell
    real = rec.solve_trim

    def not_converged(*a, **k):
        z, res, its = real(*a, **k)
        return z, np.full(res.shape, np.inf), its

    monkeypatch.setattr(rec, "solve_trim", not_converged)
    with pytest.warns(AircraftWarning, match=want) as w:
        z2, cls2, _ = rec.trim_cells(ac, V, phi, gam)
    assert len(w) == 1 and list(cls2) == list(cls)
    np.testing.assert_allclose(z2[:, :5], z[:, :5], atol=1e-9)
    # inside the range, or with no range in the file: silent
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec.trim_cells(ac, V[[0, 4]], phi[:2], gam[:2])
        rec.trim_cells(dataclasses.replace(ac, alpha_data_min=None, alpha_data_max=None),
                       V, phi, gam)
