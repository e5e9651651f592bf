"""Horizons, one rule: a response is integrated to exactly T (its last sample at T
even when T is not a multiple of the output step), a t* between two samples (or
after the last multiple of the step) is handled, the height and gamma at t* come
from the integrator's dense output, and every command and function refuses a T
below spiralctl.validate.T_MIN."""

import math

import numpy as np
import pytest

from spiralctl.analysis.simulate import simulate
from spiralctl.cli import main
from spiralctl.errors import InputError
from spiralctl.model.trim import trim
from spiralctl.validate import T_MIN, check_horizon

FIG5 = dict(V=35.0, phi=math.radians(40.0), gamma=math.radians(-0.5))
DE = math.radians(-5.0)


@pytest.fixture(scope="module")
def fig5(ac):
    return trim(ac, FIG5["V"], FIG5["phi"], FIG5["gamma"])


@pytest.mark.parametrize("T", [0.1, 0.119, 0.31, 1.219, 2.0, 3.01])
def test_the_run_ends_at_exactly_T(fig5, T):
    r = simulate(fig5, DE, T)
    assert r.status == "completed" and r.t[-1] == T
    steps = np.diff(r.t)
    assert np.all(steps > 0) and np.allclose(steps[:-1], 0.02)  # only the last is shorter
    assert steps[-1] <= 0.02 + 1e-12


@pytest.mark.parametrize("argv", [["--phi", "20", "--gamma", "-5", "--T", "1.219"],
                                  ["--V", "339.9", "--T", "0.31"]])
def test_a_t_star_after_the_last_multiple_of_the_step(argv, capsys):
    """These t* fall between the last multiple of 0.02 s and T (a traceback on a
    zero-size array before)."""
    import json

    assert main(["simulate", *argv, "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    r = r.get("result", r)
    assert r["recovered"] and r["t_end_s"] == float(argv[-1])
    assert float(argv[-1]) - 0.02 < r["t_recovery_s"] < float(argv[-1])
    assert r["height_lost_m"] > 0 and r["dives_after_recovery"] is False


def test_a_t_star_between_samples_reads_gamma_at_t_star(ac):
    turn = trim(ac, 35.0, math.radians(20.0), math.radians(-5.0))
    r = simulate(turn, DE, 1.219)
    assert r.t_recovery is not None and not np.any(r.t == r.t_recovery)
    k = np.searchsorted(r.t, r.t_recovery)
    assert r.t[k - 1] < r.t_recovery < r.t[k]
    # Eq. (21) is met at t*: gamma there is at the sign tolerance, from the dense output
    assert r.gamma_recovery == pytest.approx(1e-9, abs=1e-10)
    assert r.sustained and not r.dives_after_recovery


def test_the_height_at_t_star_is_the_dense_outputs_not_an_interpolation(fig5):
    """Fig. 5: the height at t* from the integrator's dense output is what linear
    interpolation between samples converges to as the output step shrinks, and
    what an integration that ends at t* exactly gives."""
    r = simulate(fig5, DE, 1.0)
    t_star, h_star = r.t_recovery, r.position_recovery[2]
    assert 0.3 < t_star < 0.45 and not np.any(r.t == t_star)
    errs = []
    for dt in (0.02, 0.002, 0.0002):
        fine = simulate(fig5, DE, 1.0, dt=dt)
        assert fine.t_recovery == pytest.approx(t_star, abs=1e-12)  # events, not samples
        assert fine.position_recovery[2] == pytest.approx(h_star, abs=1e-12)
        errs.append(abs(np.interp(t_star, fine.t, fine.position[2]) - h_star))
    # the interpolation error shrinks about as dt^2 (a factor 100 per factor 10)
    assert errs[0] > 30 * errs[1] > 900 * errs[2] > 0, errs
    assert errs[0] > 1e-5  # the old reading (0.09145 m against 0.091538 m)
    exact = simulate(fig5, DE, t_star, dt=t_star)  # samples at 0 and t*
    assert exact.t[-1] == t_star
    np.testing.assert_allclose(exact.position[:, -1], r.position_recovery, rtol=0, atol=1e-9)
    # gamma crosses 0 upwards at t* here: the lowest point is t* itself
    assert r.height_lost == pytest.approx(-h_star, abs=1e-12)
    assert r.height_lost == pytest.approx(0.091538, abs=1e-6)


def test_the_lowest_point_before_t_star_counts_the_dense_output(ac):
    """height_lost is the lowest point over [0, t*]: never less than at t* or at any
    sample before it."""
    turn = trim(ac, 35.0, math.radians(20.0), math.radians(-5.0))
    r = simulate(turn, DE, 1.219)
    before = r.position[2][r.t <= r.t_recovery]
    assert r.height_lost >= -min(before.min(), r.position_recovery[2]) - 1e-15


# -- one lower bound of T -----------------------------------------------------------

def test_check_horizon_is_the_one_bound():
    check_horizon(T_MIN)
    check_horizon(T_MIN, 0.02)
    for T in (T_MIN * 0.999, 0.039, 1e-9, 0.0, -1.0):
        with pytest.raises(InputError, match="at least 0.1 s"):
            check_horizon(T)


def test_every_function_refuses_a_horizon_below_T_MIN(ac, fig5, tmp_path):
    from spiralctl.law.law import design, law_cells
    from spiralctl.maps.recovery import classify_cells, recovery, recovery_map
    from spiralctl.sweep.executors import run_sweep
    from spiralctl.sweep.variants import SweepSpec

    T = 0.05
    calls = {
        "simulate": lambda: simulate(fig5, DE, T),
        "recovery": lambda: recovery(fig5, T=T),
        "classify_cells": lambda: classify_cells(ac, 35.0, np.radians([20.0]),
                                                 np.radians([-5.0]), T=T),
        "recovery_map": lambda: recovery_map(ac, 35.0, np.radians([20.0]), np.radians([-5.0]),
                                             T=T),
        "law_cells": lambda: law_cells(design(ac), ac, 35.0, np.radians([20.0]), np.radians([-5.0]), T=T),
        "run_sweep": lambda: run_sweep(SweepSpec(aircraft=ac, V=(35.0,), phi=(0.3,),
                                                 gamma=(-0.1,), criterion={"T": T}),
                                       tmp_path / "s"),
    }
    for name, call in calls.items():
        with pytest.raises(InputError, match="at least 0.1 s"):
            call()
        # and the bound itself is accepted by the cheapest of them
    assert simulate(fig5, DE, T_MIN).t[-1] == T_MIN


@pytest.mark.parametrize("argv", [
    ["simulate", "--T", "0.039"],
    ["map", "--T", "1e-9", "--phi", "20:30:10", "--gamma", "-5:0:5"],
    ["recover", "--T", "0.05"],
    ["sweep", "--T", "0.05", "--phi", "20:30:10", "--gamma", "-5:0:5", "--out", "{tmp}/s"],
])
def test_every_command_refuses_a_horizon_below_T_MIN(argv, tmp_path, capsys):
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "--T: must be at least 0.1 s" in err


def test_sustained_reads_gamma_at_T_not_at_t_star(ac):
    """gamma(t*) from the dense output joins the lowest gamma after t*, in time order:
    the verdict's gamma(T) is still the last sample's. This run meets Eq. (21) at
    t* = 8.4 s and ends diving (gamma(T) = -13.5 deg) at 71 deg of bank: not sustained,
    as the samples alone say (it read gamma(t*) as gamma(T) and said sustained)."""
    from spiralctl.analysis import criteria

    turn = trim(ac, 30.0, math.radians(2.0), math.radians(-25.0))
    r = simulate(turn, math.radians(-4.5), 20.0)
    assert r.t_recovery is not None and r.gamma[-1] < -criteria.SIGN_TOL
    assert abs(r.x[5][-1]) > criteria.PHI_LEVEL
    assert r.sustained is False
    assert r.sustained == criteria.sustained(r.t, r.gamma, r.x[5], r.t_recovery, turn.gamma,
                                             r.T)
