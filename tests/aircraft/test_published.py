"""Published modes: the Navion (NASA CR-96008) and the NT-33A (NASA CR-2144),
loaded from their files, against the modes their sources print."""

import math

import numpy as np
import pytest

from spiralctl.aircraft.aircraft_file import parse_aircraft, stability_to_body
from spiralctl.aircraft.published import cases, compare
from spiralctl.errors import AircraftFileError

#: The largest relative gap of the real or the imaginary part of a root.
TOL = 0.025


@pytest.fixture(scope="module")
def table():
    return [(c, compare(c)) for c in cases()]


def test_two_aircraft_with_every_mode(table):
    assert len(table) >= 2
    for case, rows in table:
        assert {r["mode"] for r in rows} == {"short period", "phugoid", "roll subsidence",
                                             "spiral", "Dutch roll"}, case.file
        assert case.source and case.aircraft.source


@pytest.mark.parametrize("model", ["speed-free", "constant-speed"])
def test_modes_match_the_published_ones(table, model):
    for case, rows in table:
        for r in rows:
            got = r[model]
            if got is None:
                assert model == "constant-speed" and r["mode"] == "phugoid"
                continue
            assert got["gap_re"] < TOL, (case.file, model, r["mode"], got["eigenvalue"])
            if r["wn"] is not None:
                assert got["gap_im"] < TOL, (case.file, model, r["mode"], got["eigenvalue"])


def test_the_checks_can_fail(table):
    """The NT-33A's Dutch roll damping needs its product of inertia and the turn of
    its stability-axis derivatives into body axes: without either it is 20 % off."""
    from spiralctl.analysis.modes import mode_table
    from spiralctl.model.trim import trim

    case = next(c for c, _rows in table if c.file == "nt33a.toml")
    from importlib import resources

    text = (resources.files("spiralctl.data") / "published" / case.file).read_text()
    published = next(m for m in case.modes if m.name == "Dutch roll")
    for edit in (('Ixz = "480 slug*ft**2"', 'Ixz = "0 slug*ft**2"'),
                 ('axes = "stability"\naxes_alpha = "2.2 deg"', 'axes = "body"')):
        assert edit[0] in text
        ac = parse_aircraft(text.replace(*edit))
        dr = mode_table(trim(ac, case.V, case.phi, case.gamma))["Dutch roll"]
        assert abs(dr.zeta - published.zeta) / published.zeta > 0.15, edit


def test_stability_to_body_is_a_rotation():
    """The moments of stability-axis derivatives at stability-axis rates, turned
    into body axes, equal the body-axis derivatives at the body rates."""
    rng = np.random.default_rng(3)
    keys = ("Cyb", "Cyp", "Cyr", "Cydr", "Clb", "Clp", "Clr", "Clda", "Cldr", "Cnb", "Cnp",
            "Cnr", "Cnda", "Cndr", "Cy0", "Cl0", "Cn0")
    for _ in range(20):
        d = dict(zip(keys, rng.normal(size=len(keys))))
        a = rng.uniform(-0.4, 0.4)
        beta, p, r, da, dr = rng.normal(size=5)
        body = stability_to_body(d, a)
        c, s = math.cos(a), math.sin(a)
        ps, rs = c * p + s * r, c * r - s * p

        def coeffs(g, pp, rr):
            y = g["Cy0"] + g["Cyb"] * beta + g["Cyp"] * pp + g["Cyr"] * rr + g["Cydr"] * dr
            ell = (g["Cl0"] + g["Clb"] * beta + g["Clp"] * pp + g["Clr"] * rr
                   + g["Clda"] * da + g["Cldr"] * dr)
            n = (g["Cn0"] + g["Cnb"] * beta + g["Cnp"] * pp + g["Cnr"] * rr
                 + g["Cnda"] * da + g["Cndr"] * dr)
            return y, ell, n

        ys, ls, ns = coeffs(d, ps, rs)
        yb, lb, nb = coeffs(body, p, r)
        assert yb == pytest.approx(ys, abs=1e-12)
        assert lb == pytest.approx(c * ls - s * ns, abs=1e-12)
        assert nb == pytest.approx(c * ns + s * ls, abs=1e-12)
    assert stability_to_body(d, 0.0) == pytest.approx({k: d[k] for k in keys})


def test_axes_keys_are_checked():
    from spiralctl.aircraft.aircraft_file import default_aircraft_path

    ac_text = default_aircraft_path().read_text()
    base = ac_text.replace("[aero]\n", "[aero]\naxes = \"stability\"\n", 1)
    with pytest.raises(AircraftFileError, match="aero.axes_alpha: missing key"):
        parse_aircraft(base)
    with pytest.raises(AircraftFileError, match="aero.Clr: a polynomial in alpha"):
        parse_aircraft(base.replace("axes = \"stability\"\n",
                                    "axes = \"stability\"\naxes_alpha = \"3 deg\"\n"))
    with pytest.raises(AircraftFileError, match="aero.axes: must be"):
        parse_aircraft(ac_text.replace("[aero]\n", "[aero]\naxes = \"wind\"\n", 1))
    with pytest.raises(AircraftFileError, match="aero.axes_alpha: only with"):
        parse_aircraft(ac_text.replace("[aero]\n", "[aero]\naxes_alpha = \"1 deg\"\n", 1))
