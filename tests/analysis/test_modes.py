"""Modes (spiralctl.analysis.modes): naming from eigenvectors, continuity over bank,
decoupling at wings level, mirror symmetry, Cs and Cl_alpha, time scales."""

import json
import math

import control
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from spiralctl.analysis.linear import about_turn
from spiralctl.analysis.modes import (FAST_MODES, SLOW_MODES, mode_table, modes,
                                      participation_factors, phases, separation_ratio)
from spiralctl.analysis.simulate import simulate
from spiralctl.cli import main
from spiralctl.errors import InputError
from spiralctl.model import numeric as model
from spiralctl.model.trim import longitudinal_quasi_equilibrium, trim

LONG = [0, 3, 6]     # alpha, q, theta
LAT = [1, 2, 4, 5]   # beta, p, r, phi


def A_of(t):
    return model.jacobians(t.x, t.u, t.V, t.aircraft.param_vector())[0]


def labels(A):
    """Mode name of each eigenvalue of A (both of a pair get the pair's name)."""
    w, _P, _V = participation_factors(A)
    out = []
    ms = modes(A)
    for lam in w:
        m = min(ms, key=lambda m: min(abs(lam - m.eigenvalue), abs(lam - np.conj(m.eigenvalue))))
        out.append(m.name)
    return w, out


def test_fig4_modes_and_dominant_states(fig4):
    mt = mode_table(fig4)
    assert set(mt.names) == {"short period", "roll subsidence", "Dutch roll", "spiral-path"}
    assert set(mt["short period"].dominant) == {"alpha", "q"}
    assert mt["roll subsidence"].dominant == ("p",)
    assert set(mt["Dutch roll"].dominant) == {"beta", "r"}
    assert set(mt["spiral-path"].dominant) == {"phi", "theta"}
    for m in mt.modes:
        assert sum(m.participation.values()) == pytest.approx(1.0)
        # Mode eigen-pair: A v = lambda v.
        np.testing.assert_allclose(A_of(fig4) @ m.eigenvector, m.eigenvalue * m.eigenvector,
                                   atol=1e-9 * abs(m.eigenvalue) + 1e-12)
    # The seven eigenvalues are all accounted for, once.
    got = sorted([m.eigenvalue for m in mt.modes] +
                 [m.eigenvalue.conjugate() for m in mt.modes if m.oscillatory],
                 key=lambda z: (z.real, z.imag))
    ref = sorted(np.linalg.eigvals(A_of(fig4)), key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(got, ref, rtol=1e-9)


def test_damping_defined_for_pairs_only_and_checked_against_control_damp(fig4):
    """control.damp reports damping 1 for a real pole; ours leaves it undefined."""
    mt = mode_table(fig4)
    wn_c, z_c, poles = control.damp(about_turn(fig4).sys, doprint=False)
    for m in mt.modes:
        k = int(np.argmin(np.abs(poles - m.eigenvalue)))
        if m.oscillatory:
            assert m.wn == pytest.approx(wn_c[k], rel=1e-9)
            assert m.zeta == pytest.approx(z_c[k], rel=1e-9)
            assert m.period == pytest.approx(2 * math.pi / m.eigenvalue.imag)
        else:
            assert z_c[k] == pytest.approx(1.0) and m.zeta is None and m.wn is None
        lam = m.eigenvalue.real
        assert (m.t_half if lam < 0 else m.t_double) == pytest.approx(math.log(2) / abs(lam))


def test_wings_level_decouples_exactly(ac):
    """At phi = 0 the longitudinal and lateral blocks of A and B are exactly zero
    off the diagonal, and the modes split between them."""
    for V, gamma in ((35.0, -11.5), (50.0, -5.0), (30.0, 0.0)):
        t = trim(ac, V, 0.0, math.radians(gamma))
        A, B = model.jacobians(t.x, t.u, V, ac.param_vector())
        assert np.all(A[np.ix_(LONG, LAT)] == 0) and np.all(A[np.ix_(LAT, LONG)] == 0)
        assert np.all(B[np.ix_(LONG, [1, 2])] == 0) and np.all(B[np.ix_(LAT, [0])] == 0)
        mt = mode_table(t)
        for m in mt.modes:
            part = np.array([m.participation[s] for s in model.STATE_NAMES])
            on_long = part[LONG].sum()
            assert on_long > 1 - 1e-9 or on_long < 1e-9  # purely one block
        assert mt["spiral"].dominant[0] == "phi" and mt["path"].dominant[0] == "theta"
        assert not mt["spiral"].oscillatory and not mt["path"].oscillatory
        assert mt.Cl_alpha == 0.0
        # The path mode's eigenvalue is an eigenvalue of the longitudinal block.
        lam_long = np.linalg.eigvals(A[np.ix_(LONG, LONG)])
        assert np.min(np.abs(lam_long - mt["path"].eigenvalue)) < 1e-10
        lam_lat = np.linalg.eigvals(A[np.ix_(LAT, LAT)])
        assert np.min(np.abs(lam_lat - mt["spiral"].eigenvalue)) < 1e-10


def test_mirror_symmetry_of_eigenvalues_and_names(ac):
    rng = np.random.default_rng(7)
    n = 0
    for _ in range(20):
        V, phi, gamma = rng.uniform(35, 55), rng.uniform(1, 60), rng.uniform(-10, 0)
        t1 = trim(ac, V, math.radians(phi), math.radians(gamma))
        t2 = trim(ac, V, -math.radians(phi), math.radians(gamma))
        a, b = mode_table(t1), mode_table(t2)
        assert a.names == b.names
        for m1, m2 in zip(a.modes, b.modes):
            assert m2.eigenvalue == pytest.approx(m1.eigenvalue, rel=1e-8, abs=1e-12)
        assert b.Cs == pytest.approx(a.Cs) and b.Cl_alpha == pytest.approx(-a.Cl_alpha)
        n += 1
    assert n == 20


@pytest.mark.parametrize("V, gamma, phi_max", [(50.0, -5.0, 70.0), (45.0, -5.0, 68.0),
                                                (35.0, -11.5, 53.0)])
def test_naming_is_continuous_over_bank(ac, V, gamma, phi_max):
    """Follow every eigenvalue from phi = 0 to phi_max in 0.5-deg steps (matched
    to the nearest at the last step): a fast mode keeps its name throughout; the
    two slow real modes (spiral, path) become the spiral-path pair once, at the
    step where they turn complex, and stay so."""
    phis = np.arange(0.0, phi_max + 1e-9, 0.5)
    w_prev, n_prev = labels(A_of(trim(ac, V, 0.0, math.radians(gamma))))
    assert sorted(set(n_prev)) == sorted(FAST_MODES + ("spiral", "path"))
    merged_at = None
    for ph in phis[1:]:
        w, names = labels(A_of(trim(ac, V, math.radians(ph), math.radians(gamma))))
        r, c = linear_sum_assignment(np.abs(w_prev[:, None] - w[None, :]))
        for i, j in zip(r, c):
            old, new = n_prev[i], names[j]
            if old == new:
                continue
            assert old in ("spiral", "path") and new == "spiral-path", (ph, old, new)
            assert abs(w[j].imag) > 0 and abs(w_prev[i].imag) == 0
            merged_at = merged_at or ph
        for f in FAST_MODES:
            assert names.count(f) == (1 if f == "roll subsidence" else 2)
        assert sum(n in SLOW_MODES for n in names) == 2
        w_prev, n_prev = w, names
    assert merged_at is not None and n_prev.count("spiral-path") == 2


def test_cs_and_cl_alpha(ac, fig4):
    """Eq. (17) and Eq. (13) by hand from the Appendix A derivatives."""
    a = fig4.alpha
    d = lambda n: ac.deriv(n, a)  # noqa: E731
    mt = mode_table(fig4)
    assert mt.Cs == pytest.approx(d("Clb") * d("Cnr") - d("Cnb") * (0.1 + 1.2 * a))
    assert mt.Cl_alpha == pytest.approx(1.2 * fig4.r * ac.b / (2 * fig4.V))
    assert mt.Cs < 0 and mt.Cl_alpha > 0
    # Paper Sec. IV: Cs is more negative at lower speed (higher alpha).
    slow = mode_table(trim(ac, 30.0, math.radians(30), math.radians(-5)))
    fast = mode_table(trim(ac, 35.0, math.radians(30), math.radians(-5)))
    assert slow.Cs < fast.Cs < 0


def test_separation_ratio(fig4):
    mt = mode_table(fig4)
    w = np.abs([m.eigenvalue for m in mt.modes])
    fast = [abs(m.eigenvalue) for m in mt.modes if m.name in FAST_MODES]
    slow = [abs(m.eigenvalue) for m in mt.modes if m.name in SLOW_MODES]
    assert mt.separation == pytest.approx(min(fast) / max(slow))
    assert mt.separation == separation_ratio(mt.modes)
    assert mt.separation > 5  # measured 8.2 at the Fig. 4 case
    assert min(fast) > max(slow) and len(fast) + len(slow) == len(w)


def test_three_phases_in_the_fig4_response(fig4):
    """Phase A ends about when the short period has settled (ln 20 / |Re|), at
    the new longitudinal quasi-equilibrium alpha1 (Sec. III A); gamma peaks
    later, when the lateral divergence turns the flight path down."""
    r = simulate(fig4, math.radians(-5), 20.0)
    ph = phases(r)
    sp = mode_table(fig4)["short period"]
    t_settle = math.log(20) / abs(sp.eigenvalue.real)
    assert 0.5 * t_settle < ph.t_A < 2 * t_settle
    x1 = longitudinal_quasi_equilibrium(fig4.aircraft, fig4.x,
                                        fig4.u + [math.radians(-5), 0, 0], fig4.V)
    assert abs(ph.alpha_A - x1[0]) < math.radians(0.2)
    assert abs(ph.alpha_A - fig4.alpha) > math.radians(2)
    assert ph.t_B > ph.t_A and ph.ratio > 2
    assert np.all(r.gamma[r.t > ph.t_B][:100] < ph.gamma_B)
    with pytest.raises(InputError):
        phases(r, settle=1.5)


def test_bad_matrix():
    with pytest.raises(InputError):
        modes(np.eye(3))
    with pytest.raises(InputError):
        modes(np.full((7, 7), np.nan))


def test_cli_eig(capsys):
    assert main(["eig", "--phi", "40"]) == 0
    out = capsys.readouterr().out
    for word in ("short period", "Dutch roll", "roll subsidence", "spiral-path", "Cs",
                 "Cl_alpha", "separation ratio"):
        assert word in out
    assert main(["eig", "--phi", "0", "--V", "50", "--gamma", "-5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {m["name"] for m in d["modes"]} == {"short period", "roll subsidence", "Dutch roll",
                                               "spiral", "path"}
    assert d["Cl_alpha"] == 0 and d["V_m_s"] == 50


def test_cli_eig_help_states_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["eig", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "default 35" in out and "default -11.5" in out


@pytest.mark.parametrize("argv, word", [
    (["eig", "--phi", "95"], "bank"),
    (["eig", "--phi", "nan"], "finite"),
    (["eig", "--V", "-3"], "speed"),
    (["eig", "--phi", "abc"], "not a number"),
    (["eig", "--phi", "60"], "alpha_stall"),
    (["eig", "--aircraft", "/nonexistent.toml"], "nonexistent.toml"),
])
def test_cli_eig_bad_input_one_line_exit_2(argv, word):
    from forked import run_forked

    code, out, err = run_forked(argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("spiralctl: error:")
    assert word in err
