"""The compiled map kernel: the map's one engine, against a numpy batch search of the
tests' own (tests/reference_batch.py) and the per-case reference."""

import math

import numpy as np
import pytest

from spiralctl import codes
from spiralctl.maps import kernel
from spiralctl.maps.recovery import CLASSES, classify_cells

from boundaries import covering_cells
from numpy_flights import numpy_flights
import reference_batch

pytestmark = pytest.mark.skipif(not kernel.available(), reason="numba not installed")


#: Tests of the kernel's inner functions (every entry compiled, or loaded from
#: numba's cache): they run with the slow tests.
_NUMBA_PATH = pytest.mark.slow


def _jit():
    """The kernel's numba functions, compiled (or loaded from numba's cache)."""
    from spiralctl.maps import _kernel_jit

    _kernel_jit.compile_kernel()
    return _kernel_jit


def _grid(speeds=(30.0, 35.0)):
    V, P, G = np.meshgrid(speeds, np.radians(np.arange(0, 71, 7)),
                          np.radians(np.arange(-25, 1, 5)), indexing="ij")
    return V.ravel(), P.ravel(), G.ravel()


# (Eq. 21 alone with the slow tests, at both speeds; the quick one at 30 m/s, which has
# every class by both criteria: the numpy search's time goes by its iterations more
# than by its cells)
@pytest.mark.parametrize("both", [pytest.param(False, marks=pytest.mark.slow), True])
def test_kernel_equals_the_numpy_batch_search(ac, both):
    """The kernel's search (seeded, in lanes, its trims compiled) against the numpy
    batch search (a bisection of the whole travel in every cell, numpy's trims and
    integrator): the same classes cell for cell, the numbers to the tolerance."""
    V, P, G = _grid() if not both else _grid((30.0,))
    k = classify_cells(ac, V, P, G, both=both)
    n = reference_batch.classify_cells(ac, V, P, G, both=both)
    # the sample crosses every class the map has (not a fault: none occur)
    assert {"recovered", "not_recovered", "stall_limited", "trim_infeasible"} <= set(
        k.class_eq21) & set(k.class_sustained if both else k.class_eq21)
    np.testing.assert_array_equal(k.class_eq21, n.class_eq21)
    np.testing.assert_array_equal(k.class_sustained, n.class_sustained)
    for f in ("step", "stall_step", "t_recovery", "gamma_min", "height_lost",
              "height_lost_total", "alpha_max", "load_factor_max"):
        np.testing.assert_allclose(getattr(k, f), getattr(n, f), rtol=1e-8, atol=1e-8,
                                   equal_nan=True, err_msg=f)


def test_kernel_per_cell_parameters(ac):
    """Per-cell aircraft (a sweep's Monte Carlo) through the kernel equal one call each."""
    acs = [ac.with_derivatives(Cnb=c) for c in (0.045, 0.085)]
    P = np.stack([a.param_vector() for a in acs] * 2, axis=1)
    phi = np.radians([30.0, 30.0, 45.0, 45.0])
    gam = np.radians([-10.0, -10.0, -4.0, -4.0])
    t = classify_cells(ac, 35.0, phi, gam, params=P)
    for i, a in enumerate(acs * 2):
        one = classify_cells(a, 35.0, phi[i], gam[i])
        assert one.classification[0] == t.classification[i]
        np.testing.assert_allclose(one.t_recovery, t.t_recovery[i:i + 1], equal_nan=True)


@_NUMBA_PATH
def test_a_division_by_zero_is_a_numerical_fault(ac):
    """The kernel is compiled with numpy's error model: a division by zero (here a
    quaternion of zero norm, gravity divided by |e|^2) gives inf or NaN and the run
    ends as a fault, where Python's model would raise ZeroDivisionError (a stale
    numba cache of the other model fails here too)."""
    kj = _jit()
    P = ac.param_vector()
    y0 = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # e = 0
    u = np.zeros(3)
    f = np.array(kj._rhs(y0, u, 35.0, P))
    assert not np.all(np.isfinite(f))
    res = np.empty(kernel.N_RES)
    W = np.empty(kernel.WORK)
    kj.integrate(y0, u, 35.0, P, 20.0, 0.3, False, 1e-6, 1e-8, 0.01, 0.5, 20000, res,
                 False, 0.0, np.empty(0), -1.0, W)
    assert res[0] == codes.FAILED and res[11] == 0
    y0[5] = 1.0  # a unit quaternion: the same call runs
    kj.integrate(y0, u, 35.0, P, 1.0, 0.3, False, 1e-6, 1e-8, 0.01, 0.5, 20000, res,
                 False, 0.0, np.empty(0), -1.0, W)
    assert res[0] != codes.FAILED and res[11] > 0


def test_search_inputs_that_would_hang_or_overrun_are_refused(ac):
    """A stall-limit grid finer than 2^40 steps (the lane search keeps its
    indices as float64: past 2^53 its bisection would repeat one step forever),
    a travel step that is not finite (-inf: the grid would never be fine
    enough) and a parameter vector of the wrong length (the lanes copy every
    value given into their rows): one-line errors, at once."""
    from spiralctl.errors import InputError

    base = dict(T=20.0, alpha_stall=0.3, alpha_none=1.0, dT=np.array([-0.4]), step_tol=1e-3,
                step_spacing=0.02, rtol=1e-6, atol=1e-8, phi_level=0.1)
    args = (np.zeros((7, 1)), np.zeros((3, 1)), np.array([35.0]))
    for change, match in (({"step_tol": 1e-17}, "too fine"), ({"dT": np.array([-np.inf])},
                                                               "finite"),
                          ({"dT": np.array([np.nan])}, "finite")):
        with pytest.raises(InputError, match=match):
            kernel.classify_chunk(*args, ac.param_vector(), np.zeros(1), **dict(base, **change))
    for P in (np.zeros(300), np.zeros(117), np.zeros((118, 2))):
        with pytest.raises(InputError, match="118 parameters"):
            kernel.classify_chunk(*args, P, np.zeros(1), **base)


def test_tolerances_are_checked(ac):
    """atol = 0 would make the error scale of a zero state 0/0 (a silent fault
    under numpy's error model): refused, as a negative rtol, on both entries."""
    from spiralctl.errors import InputError

    for kw in ({"atol": 0.0}, {"atol": -1e-8}, {"rtol": -1e-6}, {"rtol": math.nan}):
        with pytest.raises(InputError, match="atol|rtol"):
            classify_cells(ac, [35.0], [0.0], [math.radians(-10)], **kw)
        args = dict(T=20.0, alpha_stall=0.3, alpha_none=1.0, dT=np.array([-0.1]),
                    step_tol=1e-3, step_spacing=0.02, rtol=1e-6, atol=1e-8, phi_level=0.1)
        args.update(kw)
        with pytest.raises(InputError, match="atol|rtol"):
            kernel.classify_chunk(np.zeros((7, 1)), np.zeros((3, 1)), np.array([35.0]),
                                  ac.param_vector(), np.zeros(1), **args)


def test_kernel_threads_do_not_change_results(ac):
    V, P, G = _grid()
    kernel.set_threads(1)
    try:
        one = classify_cells(ac, V, P, G)
    finally:
        kernel.set_threads(64)  # clamped to the machine's
    two = classify_cells(ac, V, P, G)
    np.testing.assert_array_equal(one.classification, two.classification)
    np.testing.assert_array_equal(one.t_recovery, two.t_recovery)


def test_seeded_stall_limit_search_equals_bisection(ac):
    """The stall-limit search started from the neighbouring cell's limit ends on the
    bisection's limit, so every number of every cell is the same; with fewer runs;
    and on any number of threads (the seeding stays within fixed blocks)."""
    V, P, G = (a.ravel() for a in np.meshgrid([35.0], np.radians([35.0, 45.0]),
                                              np.radians(np.arange(-25, 0.1, 0.5)),
                                              indexing="ij"))
    seeded = classify_cells(ac, V, P, G)
    bisect = classify_cells(ac, V, P, G, seed=False)
    assert {"recovered", "stall_limited", "not_recovered"} <= set(seeded.classification)
    assert np.isfinite(seeded.stall_step).sum() > 60
    for k, col in seeded.columns(degrees=False).items():
        np.testing.assert_array_equal(col, bisect.columns(degrees=False)[k], err_msg=k)
    kernel.set_threads(1)
    try:
        one = classify_cells(ac, V, P, G)
    finally:
        kernel.set_threads(64)
    np.testing.assert_array_equal(one.stall_step, seeded.stall_step)
    np.testing.assert_array_equal(one.t_recovery, seeded.t_recovery)


def test_seeding_depends_on_the_row_only(ac):
    """Where the stall comes and goes with the pull (speed free, 50 m/s, phi 10 deg:
    safe at -11 deg, stalled at -11.5 to -13, safe again at -14) the seeded search
    may end on another valid limit than the bisection; the map is still the same
    for any chunk size and number of threads (chunks hold whole rows)."""
    from spiralctl.maps.recovery import recovery_map

    phi, gam = np.radians([9.0, 10.0]), np.radians(np.arange(-4, 0.01, 0.25))
    kw = dict(model="speed-free")
    whole = recovery_map(ac, 50.0, phi, gam, **kw)
    bisect = recovery_map(ac, 50.0, phi, gam, seed=False, **kw)
    assert not np.array_equal(whole.stall_step, bisect.stall_step, equal_nan=True)
    kernel.set_threads(1)
    try:
        rows = recovery_map(ac, 50.0, phi, gam, chunk_size=5, **kw)  # one row a chunk
    finally:
        kernel.set_threads(64)
    for k, col in whole.columns(degrees=False).items():
        np.testing.assert_array_equal(col, rows.columns(degrees=False)[k], err_msg=k)


def test_seeding_saves_runs(ac):
    """The right-hand-side calls of the kernel's search, seeded and not."""
    from spiralctl.analysis import criteria
    from spiralctl.maps.recovery import _NO_STALL, _neighbours, _travel_step
    from spiralctl.model.trim import trim

    gam = np.radians(np.arange(-20, -9.9, 0.5))
    tr = [trim(ac, 35.0, math.radians(40.0), g) for g in gam]
    x0 = np.array([[t.alpha, t.beta, t.p, t.q, t.r, t.phi, t.theta] for t in tr]).T
    u0 = np.stack([[t.delta_e, t.delta_a, t.delta_r] for t in tr], axis=1)
    kw = dict(T=20.0, alpha_stall=ac.alpha_stall, alpha_none=_NO_STALL,
              dT=_travel_step(ac, u0[0]), step_tol=math.radians(0.05),
              step_spacing=math.radians(1), rtol=1e-6, atol=1e-8,
              phi_level=criteria.PHI_LEVEL, sustained=False)
    V = np.full(gam.size, 35.0)
    phi = np.full(gam.size, math.radians(40.0))
    plain = kernel.classify_chunk(x0, u0, V, ac.param_vector(), gam, **kw)
    seeded = kernel.classify_chunk(x0, u0, V, ac.param_vector(), gam, **kw,
                                   neighbours=_neighbours(V, phi, gam, ac.param_vector()))
    np.testing.assert_array_equal(plain[:, 2], seeded[:, 2])
    assert seeded[:, 4].sum() < 0.85 * plain[:, 4].sum()  # 20 % fewer measured (42 % on the map)


def test_a_lane_search_that_leaves_cells_unsearched_is_an_error(ac, monkeypatch):
    """The lanes of every thread take their chains from one counter: a search
    that finds the chains taken (a run started twice on one counter) would
    leave their cells unsearched (their rows never written). That is an error,
    not a map of whatever the memory held."""
    plain = kernel._run

    def taken(name, *args):
        if name.startswith("_classify_lanes"):
            args[20][0] = 1e9  # (the counter: every chain already handed out)
        return plain(name, *args)

    monkeypatch.setattr(kernel, "_run", taken)
    V, P, G = _grid()
    with pytest.raises(RuntimeError, match="left cells unsearched"):
        classify_cells(ac, V, P, G)


def test_the_map_has_one_engine(ac, monkeypatch):
    """The elevator-only map always runs the kernel (numba is a dependency):
    SPIRALCTL_NO_KERNEL, which the law's maps read, sends it nowhere else, and
    numpy's batch integrator is not in the product (it is the tests' cross-check)."""
    import pkgutil

    import spiralctl

    for m in pkgutil.walk_packages(spiralctl.__path__, "spiralctl."):
        if not m.name.startswith("spiralctl.maps._kernel"):  # (numba's code: no need)
            assert "def integrate_batch" not in (m.module_finder.find_spec(m.name).loader
                                                 .get_source(m.name) or ""), m.name
    monkeypatch.setenv("SPIRALCTL_NO_KERNEL", "1")
    calls = []
    plain = kernel.classify_chunk
    monkeypatch.setattr(kernel, "classify_chunk", lambda *a, **k: calls.append(1) or plain(*a, **k))
    for model in ("constant-speed", "speed-free"):
        t = classify_cells(ac, 35.0, math.radians(40), math.radians(-0.5), model=model)
        assert t.classification[0] == CLASSES[0]  # Fig. 5 recovers
    assert len(calls) == 2
    with pytest.raises(TypeError):
        classify_cells(ac, 35.0, 0.5, -0.2, engine="numpy")
    from spiralctl.law.law import delayed_cells, design, law_cells

    law = design(ac)
    with pytest.raises(TypeError):
        law_cells(law, None, 35.0, 0.5, -0.2, engine="numpy")
    with pytest.raises(TypeError):
        delayed_cells(law, None, 35.0, 0.5, -0.2, 1.0, -0.1, engine="numpy")


# -- the speed-free model through the kernel ----------------------------------------

@_NUMBA_PATH
def test_speed_free_kernel_run_equals_simulate(ac):
    """One speed-free response in the kernel (V a state, thrust held at trim) against
    simulate(model="speed-free") (scipy DOP853): t*, height lost, peak speed."""
    from spiralctl.analysis.simulate import simulate
    from spiralctl.model import numeric as model, flight as models
    from spiralctl.model.trim import trim

    for ph, g, d in ((40.0, -0.5, -5.0), (20.0, -5.0, -3.0), (40.0, -11.5, -5.0)):
        t = trim(ac, 35.0, math.radians(ph), math.radians(g))
        r = simulate(t, math.radians(d), 20.0, model="speed-free")
        u = t.u.copy()
        u[0] += math.radians(d)
        P = models.batch_params(ac, t.x[:, None], t.u[:, None], np.array([35.0]))[:, 0]
        x10 = np.concatenate([model.quaternion_state(t.x), [35.0]])
        res = np.full(kernel.N_RES + 1, -7.0)  # one guard value past the summary
        _jit().integrate(x10, u, 35.0, P, 20.0, ac.alpha_stall, False, 1e-6, 1e-8, 0.01,
                         0.5, 20000, res, False, 0.0, np.empty(0), -1.0, np.empty(kernel.WORK))
        assert res[-1] == -7.0
        if r.t_recovery is None:
            assert math.isnan(res[2])
            assert res[13] == pytest.approx(r.V.max(), rel=1e-4)  # no t*: the whole run
        else:
            assert res[2] == pytest.approx(r.t_recovery, abs=2e-3)
            assert res[13] == pytest.approx(r.V[r.t <= r.t_recovery].max(), rel=1e-3)
        assert max(0.0, -res[5]) == pytest.approx(r.height_lost_total, rel=1e-3, abs=0.05)


def test_speed_free_limits_refuse_steps(ac):
    """A step that recovers only by exceeding V_NE or the limit load factor before t*
    is refused: with V_NE below the trim speed every recovering cell is overspeed,
    with a limit load factor of 1.01 (any pull exceeds it) overstress."""
    import dataclasses

    V, P, G = 35.0, np.radians([10.0, 30.0, 45.0]), np.radians([-10.0, -5.0, -2.0])
    base = classify_cells(ac, V, P, G, model="speed-free")
    rec = base.classification == "recovered"
    assert rec.any()
    slow = classify_cells(dataclasses.replace(ac, V_NE=20.0), V, P, G, model="speed-free")
    assert set(slow.classification[rec]) == {"overspeed"}
    weak = classify_cells(dataclasses.replace(ac, n_limit=1.01), V, P, G, model="speed-free")
    assert set(weak.classification[rec]) == {"overstress"}
    # the constant-speed model ignores both limits (the paper's model)
    cs = classify_cells(dataclasses.replace(ac, V_NE=20.0, n_limit=1.01), V, P, G)
    np.testing.assert_array_equal(cs.classification,
                                  classify_cells(ac, V, P, G).classification)


def test_verdicts_do_not_depend_on_the_stall_search(ac):
    """The seeded search and the bisection run different steps to find the stall
    limit; only the limit's own run and the grid below it are judged, so every
    column is the same. Speed free with binding limits, where a band of pulls
    recovering within the load limit is narrower than the grid: at phi0 16 deg,
    gamma0 -23.5 deg a bisection run (-10.5 deg) recovers and the grid's do not."""
    import dataclasses

    a2 = dataclasses.replace(ac, V_NE=45.0, n_limit=2.0)
    G = np.radians(np.arange(-25.0, -21.9, 0.5))
    P = np.full(G.size, math.radians(16.0))
    kw = dict(model="speed-free", criterion="sustained")
    a, b = (classify_cells(a2, 40.0, P, G, seed=s, **kw) for s in (True, False))
    for k, col in a.columns(degrees=False).items():
        assert np.array_equal(col, b.columns(degrees=False)[k],
                              equal_nan=col.dtype.kind == "f"), k
    assert "recovered" not in set(a.class_eq21[3:4])  # the cell of the band (overstress)


def test_speed_free_load_limit_is_judged_up_to_t_star(ac):
    """The limit load factor refuses a step only if exceeded before t*: at 40 m/s,
    phi0 36 deg, gamma0 -1 deg, with n_limit 2, the largest admissible pull meets
    Eq. (21) at n = 1.99 and reaches 2.07 0.05 s after t*. No step is refused, so
    the sustained verdict (which no step meets) is not_recovered, not overstress."""
    import dataclasses

    from spiralctl.analysis.simulate import simulate
    from spiralctl.model.trim import trim

    a2 = dataclasses.replace(ac, V_NE=45.0, n_limit=2.0)
    phi, gam = math.radians(36.0), math.radians(-1.0)
    t = classify_cells(a2, 40.0, phi, gam, model="speed-free", criterion="sustained")
    r = simulate(trim(a2, 40.0, phi, gam), float(t.stall_step[0]), 20.0, model="speed-free")
    up = r.t <= r.t_recovery
    assert r.recovered and r.load_factor[up].max() < 2.0 < r.load_factor.max()  # the case
    assert (t.class_eq21[0], t.class_sustained[0]) == ("recovered", "not_recovered")


@pytest.mark.slow
def test_speed_free_kernel_at_every_class_boundary_matches_tight_reference(ac):
    """The speed-free map (40 m/s, V_NE 45 m/s, limit load factor 2: every class of
    Eq. 21) against the per-case search (spiralctl.maps.recovery.recovery, speed free) at
    rtol 1e-10, both verdicts, on cells that hold each side of every kind of class
    boundary of either criterion."""
    import dataclasses

    from spiralctl.maps.recovery import grid, recovery_at, recovery_map

    a2 = dataclasses.replace(ac, V_NE=45.0, n_limit=2.0)
    phi, gam = grid(0, 70, 2), grid(-25, 0, 1)
    tab = recovery_map(a2, 40.0, np.radians(phi), np.radians(gam), model="speed-free",
                       criterion="sustained")
    c = [np.asarray(col).reshape(phi.size, gam.size)
         for col in (tab.class_eq21, tab.class_sustained)]
    assert set(c[0].ravel()) >= {"recovered", "not_recovered", "stall_limited", "overspeed",
                                 "overstress"}
    cells, sides = covering_cells(*c)
    assert len(sides) >= 20
    for i, j in cells:
        ref = recovery_at(a2, 40.0, math.radians(phi[i]), math.radians(gam[j]), rtol=1e-10,
                          atol=1e-12, criterion="sustained", model="speed-free")
        assert (ref.class_eq21, ref.class_sustained) == (c[0][i, j], c[1][i, j]), (phi[i],
                                                                                  gam[j])


def _law_states(ac, law_, n, seed, pilot=None, tau=None):
    """Random airframe and controller states near a trim, and the law vector there
    (the law's, or the pilot's; engaged at `tau` with a clock)."""
    from spiralctl.law import law as lawmod, rates
    from spiralctl.maps.recovery import trim_cells

    V, phi, gam = np.array([35.0]), np.radians([40.0]), np.radians([-10.0])
    z, _cls, _ = trim_cells(ac, V, phi, gam)
    alpha, beta, theta, psid, de0, da0, dr0 = z
    x0 = np.stack([alpha, beta, -psid * np.sin(theta), psid * np.sin(phi) * np.cos(theta),
                   psid * np.cos(phi) * np.cos(theta), phi, theta])
    u0 = np.stack([de0, da0, dr0])
    C = (lawmod.law_vectors(law_, x0, u0, V, tau=tau) if pilot is None
         else pilot.vectors(x0, u0, V, tau=tau))
    own = int(C[rates.N_STATES, 0])
    rng = np.random.default_rng(seed)
    xq = model_quaternion(x0 + rng.normal(size=(7, n)) * 0.05)
    # (the pilot's lag is five times the law's servo's: its surfaces further off to
    # meet the rate limit)
    spread = np.array([[0.05], [0.05], [0.05], [0.02]])[:own] * (1 if pilot is None else 5)
    xc = np.concatenate([u0, np.zeros((own - 3, 1))]) + rng.normal(size=(own, n)) * spread
    # half the servos close to what the controller commands there (rates inside the limits)
    x = _euler(xq)
    for j in range(0, n, 2):
        raw = _python_rates(C[:, 0], x[:, j], xc[:, j])[-3:]
        lo = C[[rates.DELTA_E_MIN, rates.DELTA_A_MIN, rates.DELTA_R_MIN], 0]
        hi = C[[rates.DELTA_E_MAX, rates.DELTA_A_MAX, rates.DELTA_R_MAX], 0]
        if pilot is not None:
            lo = C[[rates.P_DELTA_E_MIN, rates.P_DELTA_A_MIN, rates.P_DELTA_R_MIN], 0]
            hi = C[[rates.P_DELTA_E_MAX, rates.P_DELTA_A_MAX, rates.P_DELTA_R_MAX], 0]
        xc[:3, j] = np.clip(raw, lo, hi) + rng.normal(size=3) * 1e-3
    if tau is not None:  # the clock, before and after the engagement
        xc = np.concatenate([xc, rng.uniform(0.0, 2.0 * tau, (1, n))])
    return C[:, 0].copy(), xq, xc


def _euler(xq):
    from spiralctl.model import numeric as model

    return model.euler_state(xq)[0][:7]


def _python_rates(c, x, xc):
    """The plain-Python law (or pilot) of the law vector `c` at Euler state `x`."""
    from spiralctl.law import rates

    law = c[rates.CONTROLLER] == rates.LAW
    names = rates.LAW_NUMBERS if law else rates.PILOT_NUMBERS
    own = int(c[rates.N_STATES])
    f = rates.law_rates if law else rates.pilot_rates
    return np.array(f(*map(float, x), *map(float, xc[:own]),
                      **dict(zip(names, map(float, c[:len(names)])))))


def model_quaternion(x):
    from spiralctl.model import numeric as model

    return model.quaternion_state(x)


@_NUMBA_PATH
@pytest.mark.parametrize("who, tau", [("law", None), ("law", 1.0), ("pilot", None),
                                      ("pilot", 1.0)])
def test_law_rates_in_the_kernel_equal_the_python_ones(ac, who, tau):
    """The compiled controller (the law's servo rates and anti-windup, or the pilot's
    surface rates) at a quaternion state is the plain-Python function at its Euler
    form, to 1e-12 (the Euler angles of the quaternion, computed twice), at servos
    close to the command (rates inside the limits) and far from it (the rate limits
    active); with a clock, zero before the engagement and the clock's rate 1."""
    from spiralctl.law import law as lawmod, rates
    from spiralctl.law.pilot import SequencedPilot

    kj = _jit()
    law_ = lawmod.design(ac)
    pilot = SequencedPilot.design(ac) if who == "pilot" else None
    C, xq, xc = _law_states(ac, law_, 300, 3, pilot=pilot, tau=tau)
    n, m = xq.shape[1], xc.shape[0]
    own = int(C[rates.N_STATES])
    x = _euler(xq)
    want = np.array([_python_rates(C, x[:, j], xc[:, j])[:own] for j in range(n)]).T
    rate = C[rates.RATE_MAX if pilot is None else rates.P_RATE_MAX]
    for axis in range(3):  # each surface both inside and at its rate limit
        at = np.abs(want[axis]) == rate
        assert at.any() and (~at).any()
    if tau is not None:
        before = xc[-1] < tau
        assert before.any() and (~before).any()
        want = np.concatenate([np.where(before, 0.0, want), np.ones((1, n))])
    got = np.empty((m, n))
    k = np.zeros((1, 9 + m))
    for j in range(n):
        kj._law_rates(k, 0, np.concatenate([xq[:, j], xc[:, j]]), 9, C)
        got[:, j] = k[0, 9:]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_law_vector_slots_are_the_parameters():
    """The law vector's slots name the parameters of law_rates and pilot_rates, in
    order, and nothing else: one layout, read by name by the kernel and the law."""
    import inspect

    from spiralctl.law import rates

    for f, names, prefix, state in ((rates.law_rates, rates.LAW_NUMBERS, "", 11),
                                    (rates.pilot_rates, rates.PILOT_NUMBERS, "P_", 10)):
        assert tuple(inspect.signature(f).parameters)[state:] == names
        assert [getattr(rates, prefix + nm.upper()) for nm in names] == list(range(len(names)))
        assert len(names) <= rates.N_NUMBERS
    tail = (rates.T_ENGAGE, rates.N_STATES, rates.PHI0, rates.CLOCK, rates.CONTROLLER)
    assert sorted(tail) == list(range(rates.N_NUMBERS, rates.N_LAW)) and kernel.N_LAW == rates.N_LAW


@pytest.mark.parametrize("model_, changes, seen", [
    pytest.param(None, {}, {"recovered"}, marks=pytest.mark.slow),
    (None, {"alpha_stall_factor": 0.75}, {"recovered", "not_recovered"}),
    ("speed-free", {"V_NE": 45.0, "n_limit": 2.0}, {"recovered", "overspeed", "overstress"})])
def test_law_map_in_the_kernel_equals_the_numpy_engine(ac, model_, changes, seen):
    """The law's map flown by the kernel and by the numpy batch engine (the tests'
    cross-check, tests/numpy_flights.py): the same
    classes (recovered, stalled, over V_NE or the load limit); the numbers within
    the integrator's tolerance (the servo rate limits make the step sequences of
    the two differ in the last bits, not their answers)."""
    import dataclasses

    from spiralctl.law import law as lawmod

    law_ = lawmod.design(ac)
    changes = dict(changes)
    fac = changes.pop("alpha_stall_factor", 1.0)
    flown = dataclasses.replace(ac, alpha_stall=ac.alpha_stall * fac, **changes)
    V, phi, gam = [30.0, 44.0], np.radians(np.arange(0, 71, 17.5)), np.radians([-20, -10, -2.5])
    k = lawmod.law_map(law_, flown, V, phi, gam, model=model_)
    n = lawmod.law_map(law_, flown, V, phi, gam, model=model_, flights=numpy_flights)
    assert seen <= set(n.cells.classification)  # the sample crosses these classes
    np.testing.assert_array_equal(k.cells.class_eq21, n.cells.class_eq21)
    np.testing.assert_array_equal(k.cells.class_sustained, n.cells.class_sustained)
    # The numbers of the flights that recover (a stall ends a flight at the end of the
    # step where it happens, whose time the two step sequences put 0.01 s apart).
    rec = n.cells.class_eq21 == "recovered"
    for f in ("t_recovery", "gamma_min", "height_lost", "height_lost_total", "alpha_max",
              "load_factor_max", "V_max"):
        np.testing.assert_allclose(getattr(k.cells, f)[rec], getattr(n.cells, f)[rec],
                                   rtol=1e-4, atol=2e-3, err_msg=f)
    np.testing.assert_allclose(k.t_wings_level, n.t_wings_level, atol=2e-3, equal_nan=True)


@pytest.mark.parametrize("recoverer", [pytest.param("law", marks=pytest.mark.slow), "pilot",
                                       pytest.param("elevator", marks=pytest.mark.slow)])
def test_delayed_law_in_the_kernel_equals_the_numpy_engine(ac, recoverer):
    """A recovery engaged after a reaction time (the surfaces held at the pilot's
    pull until then), flown by the kernel and by the numpy engine: the same
    classes, numbers within the integrator's tolerance."""
    from spiralctl.law import law as lawmod

    law_ = lawmod.design(ac)
    # (5 deg of bank: exactly the wings-level threshold, where t_level starts)
    V, phi = [30.0, 35.0], np.radians(np.r_[5.0, np.arange(0, 71, 17.5)])
    gam = np.radians([-20, -10, -2.5])
    kw = dict(recoverer=recoverer)
    k = lawmod.delay_map(law_, ac, V, phi, gam, 1.0, math.radians(-5), **kw)
    n = lawmod.delay_map(law_, ac, V, phi, gam, 1.0, math.radians(-5), flights=numpy_flights,
                         **kw)
    assert {"recovered", "not_recovered"} <= set(n.cells.classification)
    np.testing.assert_array_equal(k.cells.class_eq21, n.cells.class_eq21)
    np.testing.assert_array_equal(k.cells.class_sustained, n.cells.class_sustained)
    rec = n.cells.class_eq21 == "recovered"
    for f in ("t_recovery", "height_lost", "height_lost_total", "alpha_max"):
        np.testing.assert_allclose(getattr(k.cells, f)[rec], getattr(n.cells, f)[rec],
                                   rtol=1e-4, atol=2e-3, err_msg=f)
    np.testing.assert_allclose(k.t_wings_level, n.t_wings_level, atol=2e-3, equal_nan=True)


def test_fly_chunk_checks_its_input(ac):
    """Wrong shapes, a parameter vector of the other model, or two controllers in one
    chunk: a one-line InputError, not a run off the end of an array."""
    from spiralctl.errors import InputError
    from spiralctl.law import law as lawmod

    law_ = lawmod.design(ac)
    c, xq, xc = _law_states(ac, law_, 2, 5)
    y0, P = np.concatenate([xq, xc]), ac.param_vector()
    C = np.repeat(c[:, None], 2, axis=1)  # (the controller of one trim)
    kw = dict(T=1.0, alpha_stop=0.3, rtol=1e-8, atol=1e-10, h_max=0.5)
    assert kernel.fly_chunk(y0, np.full(2, 35.0), P, C, **kw).shape == (2, kernel.N_RES)
    bad = [(y0[:, 0], P, C), (np.concatenate([y0, np.zeros((1, 2))]), P, C),  # 14 rows: free
           (y0, P[:-1], C), (y0, P, C[:, :1])]
    from spiralctl.law import rates

    for slot, v in ((rates.N_STATES, 5), (rates.CLOCK, 1), (rates.CONTROLLER, rates.PILOT)):
        C2 = C.copy()
        C2[slot, 1] = v  # two controllers in one chunk
        bad.append((y0, P, C2))
        C2 = C.copy()
        C2[slot] = v  # a controller whose states are not those of y0
        bad.append((y0, P, C2))
    for y, p, c in bad:
        with pytest.raises(InputError, match="fly_chunk"):
            kernel.fly_chunk(y, np.full(2, 35.0), p, c, **kw)


# -- the trims in the kernel ------------------------------------------------------------

def _trim_grid(speeds):
    V, P, G = np.meshgrid(speeds, np.radians(np.arange(0, 71, 2.5)),
                          np.radians(np.arange(-25, 0.1, 1)), indexing="ij")
    return V.ravel(), P.ravel(), G.ravel()


@pytest.mark.parametrize("speeds", [(25.0, 35.0), (50.0, 55.0)])
def test_compiled_trims_are_the_numpy_trims_to_round_off(ac, speeds):
    """kernel.solve_trims runs solve_trim's method cell by cell: over maps with
    converged trims, trims beyond the stall and (at 50-55 m/s) one that does not
    converge, the same cells converge, to the same solutions within round-off."""
    from spiralctl.model.trim import TRIM_TOL, initial_guess, solve_trim

    V, P, G = _trim_grid(speeds)
    zn, rn, _ = solve_trim(ac, V, P, G)
    zk, rk = kernel.solve_trims(initial_guess(ac, V, P, G), P, G, V, ac.param_vector(),
                                tol=TRIM_TOL)
    cn, ck = rn < TRIM_TOL, rk < TRIM_TOL
    np.testing.assert_array_equal(cn, ck)
    assert cn.sum() > 0.5 * cn.size and (~cn).sum() + np.sum(zn[0] >= ac.alpha_stall) > 0
    np.testing.assert_allclose(zk[:, ck], zn[:, cn], rtol=0, atol=1e-12)


def test_compiled_trims_per_cell_parameters_and_bad_points(ac):
    """Per-cell parameter vectors are each cell's own; a starting point that is not
    a number is left as it is (residual NaN), as numpy's solve leaves it."""
    from spiralctl.model.trim import TRIM_TOL, initial_guess, solve_trim

    acs = [ac.with_derivatives(Cnb=c) for c in (0.02, 0.085, 0.15)]
    V, phi, gam = np.full(3, 35.0), np.radians([40.0] * 3), np.radians([-11.5] * 3)
    Pn = np.stack([a.param_vector() for a in acs], axis=1)
    z0 = initial_guess(ac, V, phi, gam)
    zk, rk = kernel.solve_trims(z0, phi, gam, V, Pn, tol=TRIM_TOL)
    for i, a in enumerate(acs):
        zi, ri, _ = solve_trim(a, V[i], phi[i], gam[i])
        np.testing.assert_allclose(zk[:, i], zi[:, 0], rtol=0, atol=1e-12)
    assert np.ptp(zk[1]) > 1e-3  # (the sideslip of the three differs)
    z0[:, 1] = np.nan
    zb, rb = kernel.solve_trims(z0, phi, gam, V, Pn, tol=TRIM_TOL)
    zn, rn, _ = solve_trim(ac, V, phi, gam, z0=z0, P=Pn)
    assert np.isnan(rb[1]) and np.isnan(rn[1]) and np.all(np.isnan(zb[:, 1]))
    np.testing.assert_allclose(zb[:, [0, 2]], zk[:, [0, 2]], rtol=0, atol=0)


@pytest.mark.parametrize("numpy_by", ["engine", "no kernel"])
def test_map_trims_with_and_without_the_kernel_give_the_same_cells(ac, monkeypatch,
                                                                   numpy_by):
    """trim_cells trims in the kernel where it runs, else (or when asked) with
    numpy: the same classes and reasons cell for cell, the same trims within
    round-off."""
    from spiralctl.maps.recovery import trim_cells

    V, P, G = _trim_grid((30.0, 50.0))
    zk, ck, rk = trim_cells(ac, V, P, G)
    if numpy_by == "engine":
        zn, cn, rn = trim_cells(ac, V, P, G, engine="numpy")
    else:
        monkeypatch.setenv("SPIRALCTL_NO_KERNEL", "1")
        zn, cn, rn = trim_cells(ac, V, P, G)
    np.testing.assert_array_equal(ck, cn)
    np.testing.assert_array_equal(rk, rn)
    assert len(set(ck)) >= 2
    np.testing.assert_allclose(zk[:, ck < 0], zn[:, cn < 0], rtol=0, atol=1e-12)


@pytest.mark.slow  # (the tests' numpy search itself: its cross-checks of the kernel stay quick)
def test_the_numpy_batch_search_trims_with_numpy(ac, monkeypatch):
    """The tests' numpy batch search needs nothing of the kernel: its trims are
    numpy's (so it cross-checks them), the kernel's search and trims are not called."""
    def refuse(*a, **k):
        raise AssertionError("the kernel was called")

    monkeypatch.setattr(kernel, "solve_trims", refuse)
    monkeypatch.setattr(kernel, "classify_chunk", refuse)
    t = reference_batch.classify_cells(ac, 35.0, math.radians(40), math.radians(-0.5))
    assert t.classification[0] == CLASSES[0]
    with pytest.raises(AssertionError, match="kernel was called"):
        classify_cells(ac, 35.0, math.radians(40), math.radians(-0.5))


def test_solve_trims_checks_its_input(ac):
    from spiralctl.errors import InputError

    z0, P = np.zeros((7, 2)), ac.param_vector()
    one = np.ones(2)
    for bad in [(z0[:6], P), (z0[0], P), (z0, P[:-1]), (z0, np.stack([P] * 3, axis=1))]:
        with pytest.raises(InputError, match="solve_trims"):
            kernel.solve_trims(bad[0], one, one, 35 * one, bad[1], tol=1e-10)
    with pytest.raises(InputError, match="phi, gamma and V of 2 values"):
        kernel.solve_trims(z0, one, np.ones(3), 35 * one, P, tol=1e-10)
    for tol in (float("nan"), 0.0, np.ones(2), "1e-10"):
        with pytest.raises(InputError, match="tol"):
            kernel.solve_trims(z0, one, one, 35 * one, P, tol=tol)
    for m in (2.9, -1, 2**63, float("nan")):
        with pytest.raises(InputError, match="max_iter"):
            kernel.solve_trims(z0, one, one, 35 * one, P, tol=1e-10, max_iter=m)


def _search_inputs(ac):
    """The kernel's inputs for a map of every class (35 m/s, phi 0:70:5, gamma
    -25:0:1), as classify_cells makes them, with its seeding chains."""
    from spiralctl.analysis import criteria
    from spiralctl.maps.recovery import _NO_STALL, _neighbours, _travel_step, trim_cells

    V, P, G = (a.ravel() for a in np.meshgrid([35.0], np.radians(np.arange(0, 71, 5)),
                                              np.radians(np.arange(-25, 0.1, 1)),
                                              indexing="ij"))
    z, cls, _ = trim_cells(ac, V, P, G)
    ok = np.flatnonzero(cls < 0)
    al, be, th, psid, de0, da0, dr0 = z[:, ok]
    x0 = np.stack([al, be, -psid * np.sin(th), psid * np.sin(P[ok]) * np.cos(th),
                   psid * np.cos(P[ok]) * np.cos(th), P[ok], th])
    kw = dict(T=20.0, alpha_stall=ac.alpha_stall, alpha_none=_NO_STALL,
              dT=_travel_step(ac, de0), step_tol=math.radians(0.05),
              step_spacing=math.radians(1), rtol=1e-6, atol=1e-8,
              phi_level=criteria.PHI_LEVEL,
              neighbours=_neighbours(V[ok], P[ok], G[ok], ac.param_vector()))
    return x0, np.stack([de0, da0, dr0]), V[ok].copy(), G[ok], kw


def _same_search(a, b):
    """Two results of classify_chunk: the same classes, steps, faults and runs
    (every right-hand-side call), the other numbers to round-off."""
    for c in (0, 1, 2, 3, 4, 5, 13):  # classes, stall step, fault, calls, steps
        np.testing.assert_array_equal(a[:, c], b[:, c], err_msg=f"column {c}")
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9, equal_nan=True)


def _free_inputs(ac, x0, u0, V):
    """classify_chunk's parameters of the speed-free model for trims (x0, u0) at V
    (as classify_cells makes them: thrust held at trim), and its limits."""
    from spiralctl.model import flight as models

    P = models.batch_params(ac, x0, u0, V)
    P[-2] = models.trim_thrust(x0, u0, V, P)
    return P, dict(speed_free=True, v_ne=ac.V_NE, n_limit=ac.n_limit)


def _chain_by_chain(x0, u0, V, P, G, kw):
    """classify_chunk of each seeding chain on its own (a chunk of its own: one
    lane busy, the others idle), the rows joined."""
    nb = kw["neighbours"]
    starts = list(np.flatnonzero(~nb)) + [V.size]
    rows = []
    for lo, hi in zip(starts[:-1], starts[1:]):
        sel = slice(lo, hi)
        k = dict(kw, dT=kw["dT"][sel], neighbours=nb[sel])
        rows.append(kernel.classify_chunk(x0[:, sel], u0[:, sel], V[sel],
                                          P[:, sel] if P.ndim == 2 else P, G[sel], **k))
    return np.concatenate(rows)


# (the speed-free model by the sustained criterion with the slow tests: each model
# and each criterion stay quick)
@pytest.mark.parametrize("sustained,model", [
    (False, "constant-speed"), (True, "constant-speed"), (False, "speed-free"),
    pytest.param(True, "speed-free", marks=pytest.mark.slow)])
def test_a_cell_does_not_depend_on_its_lane_companions(ac, sustained, model):
    """Four cells at once in lockstep: each lane's search is its own. The chunk
    searched at once, on one thread and chain by chain (each chain alone in
    its chunk) gives the same rows bit for bit, of either model; here with
    per-cell aircraft (their own parameters in each lane), cells that cannot
    pull (no run at all) and cells whose every run is a numerical fault (V = 0,
    or a NaN parameter: the run ends at its first call), mixed within the
    seeding chains."""
    x0, u0, V, G, kw = _search_inputs(ac)
    n = V.size
    if model == "speed-free":
        P, lim = _free_inputs(ac, x0, u0, V)
        kw.update(lim)
        P[:, 1::3] = _free_inputs(ac.with_derivatives(Cnb=0.045), x0, u0, V)[0][:, 1::3]
        P[-2, 7::23] = np.nan
    else:
        P = np.repeat(ac.param_vector()[:, None], n, 1)
        P[:, 1::3] = ac.with_derivatives(Cnb=0.045).param_vector()[:, None]
        V[7::23] = 0.0
    kw["dT"][5::17] = 0.01  # no pull: the trim elevator at its nose-up limit
    whole = kernel.classify_chunk(x0, u0, V, P, G, sustained=sustained, **kw)
    codes = {CLASSES[int(c)] for c in whole[:, :2].ravel() if c >= 0}
    assert {"recovered", "not_recovered", "stall_limited", "numerical_fault"} <= codes
    kernel.set_threads(1)  # one thread's lanes take every chain
    try:
        one = kernel.classify_chunk(x0, u0, V, P, G, sustained=sustained, **kw)
    finally:
        kernel.set_threads(64)
    np.testing.assert_array_equal(one, whole)
    alone = _chain_by_chain(x0, u0, V, P, G, dict(kw, sustained=sustained))
    np.testing.assert_array_equal(alone, whole)


def test_lane_search_with_fewer_cells_than_lanes(ac):
    """A chunk of one or two cells leaves lanes idle; they change nothing: each
    cell as in a chunk of its own, and as in the whole chunk (unseeded)."""
    x0, u0, V, G, kw = _search_inputs(ac)
    kw["neighbours"] = np.zeros(V.size, bool)
    full = kernel.classify_chunk(x0, u0, V, ac.param_vector(), G, **kw)
    for sel in ([40], [40, 41], [3, 40, 90]):
        k = dict(kw, dT=kw["dT"][sel], neighbours=kw["neighbours"][sel])
        got = kernel.classify_chunk(x0[:, sel], u0[:, sel], V[sel], ac.param_vector(), G[sel],
                                    **k)
        np.testing.assert_array_equal(got, full[sel])
        for j, i in enumerate(sel):
            k1 = dict(kw, dT=kw["dT"][[i]], neighbours=kw["neighbours"][[i]])
            one = kernel.classify_chunk(x0[:, [i]], u0[:, [i]], V[[i]], ac.param_vector(),
                                        G[[i]], **k1)
            np.testing.assert_array_equal(one[0], got[j])


def test_speed_free_chunk_checks_its_parameters(ac):
    """The speed-free model takes its own parameter vectors (drag and thrust after
    the constant-speed model's): the constant-speed model's are refused."""
    from spiralctl.errors import InputError

    from spiralctl.model import generated_scalar_free as gsf

    with pytest.raises(InputError, match=f"{gsf.N_PARAMS} parameters"):
        kernel.classify_chunk(np.zeros((7, 1)), np.zeros((3, 1)), np.array([35.0]),
                              ac.param_vector(), np.zeros(1), T=1.0, alpha_stall=0.3,
                              alpha_none=1.0, dT=np.array([-0.1]), step_tol=1e-3,
                              step_spacing=0.02, rtol=1e-6, atol=1e-8, phi_level=0.1,
                              speed_free=True)


@_NUMBA_PATH
def test_the_lanes_sines_and_cosines_are_the_c_librarys_to_a_few_ulp():
    """The lane search's sines and cosines (glibc's vector functions where the
    process has them, four lanes a call) against the scalar ones, over the
    angles of flight and beyond: within 4 units in the last place (glibc's
    stated bound for its vector functions)."""
    from spiralctl.model import generated_scalar as gs

    kj = _jit()
    L = gs.LANES
    rng = np.random.default_rng(3)
    worst = 0.0
    Z = np.zeros(gs.LANE_ROWS * L)
    for _ in range(500):
        x = np.concatenate([rng.uniform(-1.6, 1.6, 2 * L - 2), rng.uniform(-40, 40, 2)])
        for k, (src, _) in enumerate(gs.LANE_SIN):
            Z[src * L:(src + 1) * L] = x[k * L:(k + 1) * L]
        kj._trig_lanes(Z)
        for rows, fn in ((gs.LANE_SIN, math.sin), (gs.LANE_COS, math.cos)):
            for src, dst in rows:
                for a, got in zip(Z[src * L:(src + 1) * L], Z[dst * L:(dst + 1) * L]):
                    ref = fn(a)
                    worst = max(worst, abs(got - ref) / math.ulp(ref))
    assert worst <= 4.0


def test_threads_share_a_chunk(ac):
    """Two threads (numba's code releases the GIL) give one thread's table."""
    V, P, G = np.meshgrid([35.0], np.radians([20.0, 45.0, 60.0]),
                          np.radians(np.arange(-20, 1, 1.0)), indexing="ij")
    cols = []
    for n in (1, 2):
        kernel.set_threads(n)
        try:
            t = classify_cells(ac, V.ravel(), P.ravel(), G.ravel())
        finally:
            kernel.set_threads(kernel.cores())
        cols.append(np.stack([t.t_recovery, t.step]))
    np.testing.assert_array_equal(cols[0], cols[1])
    assert not math.isnan(np.nanmax(cols[0][0]))
