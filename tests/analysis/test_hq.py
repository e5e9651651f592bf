"""Handling-qualities levels (spiralctl.analysis.hq): MIL-F-8785C tables, boundaries, symmetry, CLI."""

import json
import math

import numpy as np
import pytest

from spiralctl.analysis import hq
from spiralctl.analysis.modes import Mode, ModeTable
from spiralctl.model import numeric as model
from spiralctl.model.trim import trim

LN2 = math.log(2.0)


def run(*args):
    """(exit code, stdout, stderr) of the command line, in a forked child (tests/forked.py)."""
    from forked import run_forked

    return run_forked(list(args))


# -- table look-ups ------------------------------------------------------------

@pytest.mark.parametrize("cls", hq.CLASSES)
def test_spiral_table_viii(cls):
    assert hq.spiral_limit(cls, "A").values == (12.0, 8.0, 4.0)
    assert hq.spiral_limit(cls, "B").values == (20.0, 8.0, 4.0)
    assert hq.spiral_limit(cls, "C").values == (12.0, 8.0, 4.0)
    assert hq.spiral_limit(cls, "B").bound == "min"
    assert "Table VIII" in hq.spiral_limit(cls, "B").source


@pytest.mark.parametrize("cls,cat,vals", [
    ("I", "A", (1.0, 1.4, 10.0)), ("IV", "A", (1.0, 1.4, 10.0)),
    ("II-L", "A", (1.4, 3.0, 10.0)), ("III", "A", (1.4, 3.0, 10.0)),
    ("I", "B", (1.4, 3.0, 10.0)), ("IV", "B", (1.4, 3.0, 10.0)),
    ("I", "C", (1.0, 1.4, 10.0)), ("II-C", "C", (1.0, 1.4, 10.0)),
    ("II-L", "C", (1.4, 3.0, 10.0)), ("III", "C", (1.4, 3.0, 10.0))])
def test_roll_mode_table_vii(cls, cat, vals):
    lim = hq.roll_mode_limit(cls, cat)
    assert lim.values == vals and lim.bound == "max" and "Table VII" in lim.source


@pytest.mark.parametrize("cls,cat,l1", [
    ("I", "A", (0.19, 0.35, 1.0)), ("IV", "A", (0.19, 0.35, 1.0)),
    ("II-L", "A", (0.19, 0.35, 0.4)), ("III", "A", (0.19, 0.35, 0.4)),
    ("I", "B", (0.08, 0.15, 0.4)), ("III", "B", (0.08, 0.15, 0.4)),
    ("I", "C", (0.08, 0.15, 1.0)), ("II-C", "C", (0.08, 0.15, 1.0)),
    ("II-L", "C", (0.08, 0.10, 0.4)), ("III", "C", (0.08, 0.10, 0.4))])
def test_dutch_roll_table_vi(cls, cat, l1):
    d = hq.dutch_roll_limits(cls, cat)
    assert (d["dr_zeta"].values[0], d["dr_zeta_wn"].values[0], d["dr_wn"].values[0]) == l1
    assert d["dr_zeta"].values[1:] == (0.02, 0.0)
    assert d["dr_zeta_wn"].values[1:] == (0.05, None)
    assert d["dr_wn"].values[1:] == (0.4, 0.4)


def test_phi_beta_increment_of_table_vi():
    assert hq.phi_beta_increment(2.0, 1.0) == (0.0, 0.0, 0.0)   # 4 < 20 (rad/s)^2
    assert hq.phi_beta_increment(2.0, 5.0) == (0.0, 0.0, 0.0)   # exactly 20: no increase
    inc = hq.phi_beta_increment(5.0, 1.0)                       # 25 - 20 = 5
    assert inc == pytest.approx((0.07, 0.045, 0.025), abs=1e-15)
    d = hq.dutch_roll_limits("I", "B", 5.0, 1.0)
    assert d["dr_zeta_wn"].values == pytest.approx((0.22, 0.095, 0.025), abs=1e-15)


def test_class_names():
    assert hq.normalise_class("ii") == "II-L" and hq.normalise_class("2") == "II-L"
    assert hq.normalise_class("ii-c") == "II-C" and hq.normalise_class(" iv ") == "IV"
    for bad in ("V", "", "0", "II-X"):
        with pytest.raises(hq.InputError):
            hq.normalise_class(bad)
    with pytest.raises(hq.InputError):
        hq.spiral_limit("I", "D")


# -- levels at the boundaries --------------------------------------------------

def test_levels_at_and_next_to_each_limit():
    up = lambda x: math.nextafter(x, math.inf)      # noqa: E731
    dn = lambda x: math.nextafter(x, -math.inf)     # noqa: E731
    t2 = hq.spiral_limit("I", "B")                  # minima 20, 8, 4 s
    for lim, lvl in zip((20.0, 8.0, 4.0), (1, 2, 3)):
        assert hq.level_of(lim, t2) == lvl
        assert hq.level_of(up(lim), t2) == lvl
        assert hq.level_of(dn(lim), t2) == lvl + 1
    assert hq.level_of(math.inf, t2) == 1 and hq.level_of(math.nan, t2) == 4
    assert hq.level_of(-math.inf, t2) == 4
    tr = hq.roll_mode_limit("I", "A")               # maxima 1.0, 1.4, 10 s
    for lim, lvl in zip((1.0, 1.4, 10.0), (1, 2, 3)):
        assert hq.level_of(lim, tr) == lvl
        assert hq.level_of(dn(lim), tr) == lvl
        assert hq.level_of(up(lim), tr) == lvl + 1
    assert hq.level_of(math.inf, tr) == 4
    zw = hq.dutch_roll_limits("I", "B")["dr_zeta_wn"]  # 0.15, 0.05, none at Level 3
    assert hq.level_of(0.15, zw) == 1 and hq.level_of(dn(0.15), zw) == 2
    assert hq.level_of(dn(0.05), zw) == 3 and hq.level_of(-1.0, zw) == 3
    z = hq.dutch_roll_limits("I", "B")["dr_zeta"]      # 0.08, 0.02, 0
    assert hq.level_of(0.0, z) == 3 and hq.level_of(dn(0.0), z) == 4


def _mode(name, lam, vec=None):
    lam = complex(lam)
    osc = lam.imag != 0
    v = np.zeros(7, complex) if vec is None else np.asarray(vec, complex)
    sig = lam.real
    return Mode(name=name, eigenvalue=lam, oscillatory=osc, stable=sig < 0,
                wn=abs(lam) if osc else None, zeta=-sig / abs(lam) if osc else None,
                period=2 * math.pi / lam.imag if osc else None,
                time_constant=1 / abs(sig) if sig else math.inf,
                t_half=LN2 / -sig if sig < 0 else None, t_double=LN2 / sig if sig > 0 else None,
                participation={}, dominant=(), group="", eigenvector=v)


def _table(spiral_sigma, roll_sigma=-1.0, phi=0.0, dr=complex(-0.6, 2.0)):
    v = np.zeros(7, complex)
    v[model.STATE_NAMES.index("beta")] = 1.0
    v[model.STATE_NAMES.index("phi")] = 0.5
    ms = (_mode("roll subsidence", roll_sigma), _mode("Dutch roll", dr, v),
          _mode("spiral", spiral_sigma))
    return ModeTable(modes=ms, eigenvalues=np.array([m.eigenvalue for m in ms]),
                     separation=math.nan, V=35.0, phi=phi, gamma=0.0, alpha=0.1)


def test_spiral_exactly_at_each_limit_through_the_mode_table():
    # ln2 / (ln2 / 8) is exactly 8 in binary floating point (8 is a power of 2).
    for t2, lvl in ((8.0, 2), (4.0, 3), (16.0, 2)):
        a = hq.assess_modes(_table(LN2 / t2), "I", "B")
        assert a["spiral_t2"].value == t2 and a["spiral_t2"].level == lvl
    a = hq.assess_modes(_table(math.nextafter(LN2 / 8.0, 1.0)), "I", "B")  # faster: < 8 s
    assert a["spiral_t2"].value < 8.0 and a["spiral_t2"].level == 3
    a = hq.assess_modes(_table(LN2 / 8.0), "I", "A")
    assert a["spiral_t2"].level == 2                       # A: 12 s for Level 1
    a = hq.assess_modes(_table(-0.05), "I", "B")           # stable spiral
    assert a["spiral_t2"].value == math.inf and a["spiral_t2"].level == 1
    # roll subsidence exactly at the Class I category A Level 1 limit of 1 s
    a = hq.assess_modes(_table(-0.05, roll_sigma=-1.0), "I", "A")
    assert a["roll_tau"].value == 1.0 and a["roll_tau"].level == 1
    a = hq.assess_modes(_table(-0.05, roll_sigma=math.nextafter(-1.0, 0.0)), "I", "A")
    assert a["roll_tau"].level == 2
    # a mode missing is never a silent pass
    mt = _table(-0.05)
    mt = ModeTable(modes=mt.modes[1:], eigenvalues=mt.eigenvalues[1:], separation=math.nan,
                   V=35.0, phi=0.0, gamma=0.0, alpha=0.1)
    assert hq.assess_modes(mt, "I", "B")["roll_tau"].level == 4


def test_dutch_roll_levels_and_the_worst_of_three():
    # zeta*wn = 0.6 (L1), wn = 2.088 (L1), zeta = 0.287 (L1)
    a = hq.assess_modes(_table(-0.05), "I", "B")
    assert a.dutch_roll_level == 1
    assert a["dr_zeta_wn"].value == pytest.approx(0.6)
    # lightly damped: zeta = 0.03 -> Level 2 by zeta; zeta*wn = 0.06 -> Level 2
    lam = 2.0 * complex(-0.03, math.sqrt(1 - 0.03**2))
    a = hq.assess_modes(_table(-0.05, dr=lam), "I", "B")
    assert a["dr_zeta"].level == 2 and a["dr_zeta_wn"].level == 2 and a["dr_wn"].level == 1
    assert a.dutch_roll_level == 2
    # slow: wn = 0.3 < 0.4 fails every level, however well damped
    lam = 0.3 * complex(-0.5, math.sqrt(0.75))
    a = hq.assess_modes(_table(-0.05, dr=lam), "I", "B")
    assert a["dr_wn"].level == 4 and a.dutch_roll_level == 4 and a.level == 4


# -- the shipped aircraft --------------------------------------------------------

def test_shipped_aircraft_wings_level_spiral(ac):
    t = trim(ac, 35.0, 0.0, 0.0)
    a = hq.assess(t, "I", "B")
    j = a["spiral_t2"]
    # independent of the mode naming: ln 2 over the largest (real, positive) eigenvalue of A
    A, _ = model.jacobians(t.x, t.u, t.V, ac.param_vector())
    w = np.linalg.eigvals(A)
    assert j.value == pytest.approx(LN2 / w.real.max(), rel=1e-9)
    assert 4.0 <= j.value < 8.0 and j.level == 3 and j.wings_level
    assert a["roll_tau"].level == 1 and a.dutch_roll_level == 1


def test_mirror_bank_gives_the_same_levels(ac):
    for V, p in ((35.0, 40.0), (40.0, 20.0), (30.0, 10.0)):
        a = hq.assess(trim(ac, V, math.radians(p), 0.0), "I", "B")
        b = hq.assess(trim(ac, V, math.radians(-p), 0.0), "I", "B")
        for ja, jb in zip(a.judgements, b.judgements):
            assert ja.level == jb.level and ja.mode == jb.mode
            assert ja.value == pytest.approx(jb.value, rel=1e-8)
        assert not a["spiral_t2"].wings_level


def test_grid_matches_single_assessments(ac):
    V = np.array([30.0, 40.0])
    phi = np.radians([-20.0, 0.0, 20.0])
    g = hq.assess_grid(ac, V, phi, 0.0, "I", "B")
    for i, v in enumerate(V):
        for k, p in enumerate(phi):
            a = hq.assess(trim(ac, v, p, 0.0), "I", "B")
            for jd in a.judgements:
                assert g.levels[jd.quantity][i, k] == jd.level
    assert np.array_equal(g.levels["spiral_t2"][:, 0], g.levels["spiral_t2"][:, 2])
    assert len(list(g.rows())) == 6


# -- command line ----------------------------------------------------------------

def test_cli_single_condition_table_and_json():
    rc, out, err = run("hq", "--V", "35", "--phi", "0")
    assert rc == 0, err
    line = next(ln for ln in out.splitlines() if "spiral time to double" in ln)
    t2 = float(line.split()[6])
    assert 4.0 <= t2 < 8.0 and "Level 3" in line and "Table VIII" in line and ">= 4 s" in line
    for q in ("roll-mode time constant", "Dutch-roll damping", "Dutch-roll frequency",
              "zeta_d*wn_d"):
        assert any(q in ln and "Level" in ln and "MIL-F-8785C" in ln for ln in out.splitlines())
    rc, out, err = run("hq", "--V", "35", "--phi", "0", "--json", "--class", "iv",
                       "--category", "a")
    assert rc == 0, err
    d = json.loads(out)
    assert d["class"] == "IV" and d["category"] == "A"
    sp = next(j for j in d["judgements"] if j["quantity"] == "spiral_t2")
    assert sp["value"] == pytest.approx(t2, rel=1e-3) and sp["level"] == 3
    assert sp["limits"] == {"level_1": 12.0, "level_2": 8.0, "level_3": 4.0}


def test_cli_grid_plot_and_csv(tmp_path):
    png, csvf = tmp_path / "hq.png", tmp_path / "hq.csv"
    rc, out, err = run("hq", "--V", "30:35:5", "--phi", "-10:10:10", "--plot", str(png),
                       "--out", str(csvf))
    assert rc == 0, err
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20000
    rows = csvf.read_text().splitlines()
    assert len(rows) == 1 + 6 and "spiral_t2_level" in rows[0]


@pytest.mark.parametrize("args", [("--class", "V"), ("--category", "D"), ("--V", "abc"),
                                  ("--V", "35:30:5"), ("--phi", "95")])
def test_cli_bad_input_is_one_line_exit_2(args):
    rc, out, err = run("hq", *args)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("spiralctl: error:"), err
    assert "Traceback" not in err
