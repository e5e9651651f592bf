"""The recovery law and the batch engine on the speed-free model."""

import dataclasses
import math

import numpy as np
import pytest

from spiralctl.analysis import simulate as sim
from spiralctl.law import law as lawmod
from spiralctl.model import flight as models
from spiralctl.model.trim import trim

from batch_integrator import integrate_batch

DEG = math.pi / 180


@pytest.fixture(scope="module")
def law(ac):
    return lawmod.design(ac)


@pytest.mark.slow  # (the tests' numpy integrator itself, against scipy)
def test_batch_engine_speed_free_equals_simulate(ac, fig4):
    """Fixed controls: the batch engine's speed-free runs are simulate()'s
    (t*, height lost over the run, peak speed and load factor)."""
    des = np.radians([-2.0, -5.0, -8.0])
    n = des.size
    x0 = np.repeat(np.append(fig4.x[:7], fig4.V)[:, None], n, 1)
    u = np.repeat(fig4.u[:, None], n, 1)
    u[0] += des
    P = np.repeat(models.batch_params(ac, fig4.x[:7, None], fig4.u[:, None],
                                      np.array([fig4.V])), n, 1)
    b = integrate_batch(x0, u, fig4.V, P, 20.0, alpha_stop=ac.alpha_stall,
                            model="speed-free", rtol=1e-9, atol=1e-11)
    stalled = 0
    for i, d in enumerate(des):
        r = sim.simulate(fig4, float(d), 20.0, model="speed-free")
        assert b.status_names()[i] == r.status
        if r.status == "stalled":  # (a stalled batch run ends within a step past the stall)
            stalled += 1
            assert b.t_end[i] == pytest.approx(r.t[-1], abs=0.05)
            continue
        if r.t_recovery is None:
            assert math.isnan(b.t_recovery[i])
        else:
            assert b.t_recovery[i] == pytest.approx(r.t_recovery, abs=2e-3)
        assert b.height_lost_total[i] == pytest.approx(r.height_lost_total, rel=1e-4)
        assert b.V_max[i] == pytest.approx(r.V.max(), rel=1e-5)
        assert b.V_max[i] > fig4.V  # the speed is free: the dive accelerates
        assert b.load_factor_max[i] == pytest.approx(r.load_factor.max(), rel=1e-4)
    assert stalled < des.size


@pytest.mark.slow  # (a per-case reference: solve_ivp flights)
def test_law_batch_equals_the_per_case_flight(ac, law):
    """law_cells on the speed-free model against fly() (scipy) with the idle thrust."""
    cells = [(40.0, -11.5), (50.0, -15.0), (20.0, -2.0)]
    P = np.array([c[0] for c in cells]) * DEG
    G = np.array([c[1] for c in cells]) * DEG
    m = lawmod.law_cells(law, ac, 35.0, P, G, model="speed-free")
    for i, (ph, g) in enumerate(cells):
        r = lawmod.fly(law, trim(ac, 35.0, ph * DEG, g * DEG), 20.0, model="speed-free",
                       thrust=lawmod.LAW_THRUST)
        assert (m.cells.class_eq21[i] == "recovered") == r.recovered, cells[i]
        assert m.cells.t_recovery[i] == pytest.approx(r.t_recovery, abs=5e-3)
        assert m.cells.V_max[i] == pytest.approx(r.V.max(), rel=1e-4)
        assert m.load_factor_max[i] == pytest.approx(r.load_factor.max(), rel=1e-3)
        assert m.cells.height_lost_total[i] == pytest.approx(r.height_lost_total, rel=1e-3,
                                                             abs=0.05)


def test_law_speed_free_limits_refuse_flights(ac, law):
    """A recovered flight above V_NE or the limit load factor anywhere is refused."""
    P = np.array([30.0, 50.0, 45.0]) * DEG
    G = np.array([-10.0, -15.0, -5.0]) * DEG
    base = lawmod.law_cells(law, ac, 35.0, P, G, model="speed-free")
    assert set(base.cells.classification) == {"recovered"}
    vmax, nmax = base.cells.V_max, base.load_factor_max
    assert np.all(vmax >= 35.0) and np.all(vmax < ac.V_NE) and np.all(nmax < ac.n_limit)
    slow = lawmod.law_cells(law, dataclasses.replace(ac, V_NE=float(vmax.min()) - 0.01),
                            35.0, P, G, model="speed-free")
    assert set(slow.cells.classification) == {"overspeed"}
    assert all("V_NE" in r for r in slow.cells.reason)
    weak = lawmod.law_cells(law, dataclasses.replace(ac, n_limit=float(nmax.min()) - 0.01),
                            35.0, P, G, model="speed-free")
    assert set(weak.cells.classification) == {"overstress"}
    # the constant-speed model knows neither limit (the paper's model)
    cs = lawmod.law_cells(law, dataclasses.replace(ac, V_NE=20.0, n_limit=1.01), 35.0, P, G)
    assert set(cs.cells.classification) == {"recovered"}


def test_law_speed_free_mirror_bank(ac, law):
    P = np.array([25.0, 55.0]) * DEG
    G = np.array([-8.0, -18.0]) * DEG
    a = lawmod.law_cells(law, ac, 35.0, P, G, model="speed-free")
    b = lawmod.law_cells(law, ac, 35.0, -P, G, model="speed-free")
    np.testing.assert_array_equal(a.cells.classification, b.cells.classification)
    np.testing.assert_allclose(a.cells.height_lost_total, b.cells.height_lost_total,
                               rtol=1e-6)
    np.testing.assert_allclose(a.cells.V_max, b.cells.V_max, rtol=1e-9)


def test_law_thrusts(ac):
    """idle: the idle thrust; clean: the trim thrust, not below idle (a drag device
    retracted); trim: the trim thrust, negative where the glide needs a drag device."""
    t = trim(ac, 35.0, 40 * DEG, -11.5 * DEG)  # steeper than the natural glide
    shallow = trim(ac, 30.0, 30 * DEG, -2.0 * DEG)  # shallower: needs power
    x = np.stack([t.x[:7], shallow.x[:7]], 1)
    u = np.stack([t.u, shallow.u], 1)
    V = np.array([35.0, 30.0])
    got = {k: lawmod._flight_params(ac, models.SPEED_FREE, x, u, V, k)
           for k in lawmod.LAW_THRUSTS}
    assert np.all(got["idle"][-2] == ac.idle_thrust) and np.all(got["idle"][-1] == 0.0)
    T_trim = got["trim"][-2]
    assert T_trim[0] < ac.idle_thrust < T_trim[1]
    np.testing.assert_array_equal(got["clean"][-2], [ac.idle_thrust, T_trim[1]])
    P = lawmod._flight_params(ac, models.SPEED_FREE, t.x[:7, None], t.u[:, None],
                              np.array([35.0]), "idle")
    assert P[-2, 0] == ac.idle_thrust
    held = lawmod._flight_params(ac, models.SPEED_FREE, t.x[:7, None], t.u[:, None],
                                 np.array([35.0]), "trim")
    assert held[-2, 0] == pytest.approx(models.thrust_law(ac, t, "trim").T_0)
    with pytest.raises(Exception, match="unknown thrust"):
        lawmod._flight_params(ac, models.SPEED_FREE, t.x[:7, None], t.u[:, None],
                              np.array([35.0]), "full")
