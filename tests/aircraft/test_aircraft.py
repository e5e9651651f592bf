"""Aircraft data: the shipped file, units, and every refusal of a bad file."""

import math
import warnings

import pytest

from spiralctl.aircraft.aircraft_file import (AERO_NAMES, AircraftWarning, default_aircraft,
                                default_aircraft_path, load_aircraft, parse_aircraft)
from spiralctl.errors import AircraftFileError

BASE = default_aircraft_path().read_text()


def test_appendix_a_values(ac):
    assert ac.m == 1000.0
    # technical units kgf m s^2 converted with standard gravity 9.80665
    assert ac.Ix == pytest.approx(121.4 * 9.80665)
    assert ac.Iz == pytest.approx(253.5 * 9.80665)
    assert ac.alpha_stall == pytest.approx(math.radians(15))
    assert ac.aero["Clr"] == (0.1, 1.2) and ac.aero["Cnda"] == (0.0, -0.08)
    assert ac.aero["Cnb"] == (0.065,)
    assert ac.aero["CLadot"] == (0.0,)
    # every value carries its provenance
    for k in AERO_NAMES + ("m", "Ix", "Iy", "Iz", "S", "b", "cbar", "rho", "g", "alpha_stall"):
        assert ac.notes.get(k), k
    assert "MISSING" in ac.notes["Cnb"]


def test_spiral_coefficient_eq17(ac):
    a = math.radians(10)
    clr = 0.1 + 1.2 * a
    assert ac.spiral_coefficient(a) == pytest.approx(-0.109 * -0.081 - 0.065 * clr)
    # Cs more negative at higher alpha, i.e. at lower speed (Sec. IV)
    assert ac.spiral_coefficient(math.radians(12)) < ac.spiral_coefficient(math.radians(6)) < 0


def imperial_text():
    """The same aircraft typed in imperial and other units."""
    lb_per_kg = 1 / 0.45359237
    ft = 0.3048
    slugft2 = 0.45359237 * 9.80665 / ft * ft**2  # slug = lbf s^2/ft
    t = BASE
    t = t.replace('m = "1000 kg"', f'm = "{1000 * lb_per_kg!r} lb"')
    for k, v in (("Ix", 121.4), ("Iy", 165.9), ("Iz", 253.5)):
        t = t.replace(f'{k} = "{v} kgf*m*s**2"', f'{k} = "{v * 9.80665 / slugft2!r} slug*ft**2"')
    t = t.replace('S = "16.25 m**2"', f'S = "{16.25 / ft**2!r} ft**2"')
    t = t.replace('b = "11.2 m"', f'b = "{11.2 / ft!r} ft"')
    t = t.replace('cbar = "1.5 m"', f'cbar = "{1.5 * 100!r} cm"')
    t = t.replace('alpha_stall = "15 deg"', f'alpha_stall = {math.radians(15)!r}')
    return t


def test_units_do_not_matter(ac):
    other = parse_aircraft(imperial_text(), "imperial.toml")
    for k in ("m", "Ix", "Iy", "Iz", "S", "b", "cbar", "alpha_stall"):
        assert getattr(other, k) == pytest.approx(getattr(ac, k), rel=1e-12), k


def _mutate(old, new):
    assert old in BASE, old
    return BASE.replace(old, new)


BAD = [
    ("not toml", "this is [not toml", r"not valid TOML"),
    ("missing key", _mutate('cbar = "1.5 m"\n', ""), r"geometry\.cbar: missing key"),
    ("missing table", _mutate("[environment]", "[environmentx]"), r"unknown table"),
    ("unknown key", _mutate("Cnb = 0.065", "Cnb = 0.065\nCnbeta = 0.07"),
     r"aero\.Cnbeta: unknown key \(did you mean 'Cnb'\?\)"),
    ("negative inertia", _mutate('Ix = "121.4 kgf*m*s**2"', 'Ix = "-121.4 kgf*m*s**2"'),
     r"mass\.Ix: must be > 0"),
    ("wrong dimension", _mutate('S = "16.25 m**2"', 'S = "16.25 kg"'),
     r"geometry\.S: unit 'kg' is \[mass\], expected \[length\]\*\*2"),
    ("bad unit", _mutate('b = "11.2 m"', 'b = "11.2 furlongz"'), r"geometry\.b: unknown unit"),
    ("bare angle", _mutate('alpha_stall = "15 deg"', "alpha_stall = 15"),
     r"limits\.alpha_stall: must be in \(0, 90\) deg, got 859\.4\d* deg; a bare number is read"),
    ("wrong type", _mutate("Clb = -0.109", 'Clb = "-0.109"'),
     r"aero\.Clb: must be a number or a list"),
    ("bool", _mutate("Clb = -0.109", "Clb = true"), r"aero\.Clb: must be a number or a list"),
    ("nan", _mutate("Clb = -0.109", "Clb = nan"), r"aero\.Clb: must be finite"),
    ("nan in unit", _mutate('m = "1000 kg"', 'm = "nan kg"'), r"mass\.m: cannot read"),
    ("inf", _mutate('m = "1000 kg"', "m = inf"), r"mass\.m: must be finite"),
    ("empty poly", _mutate("Clr = [0.1, 1.2]", "Clr = []"), r"aero\.Clr: empty list"),
    ("long poly", _mutate("Clr = [0.1, 1.2]", "Clr = [0.1, 1.2, 0, 0, 1]"),
     r"aero\.Clr: polynomial of 5 coefficients; at most 4"),
    ("bad coefficient", _mutate("Clr = [0.1, 1.2]", 'Clr = [0.1, "x"]'),
     r"aero\.Clr: coefficient 'x'"),
    ("stall range", _mutate('alpha_stall = "15 deg"', 'alpha_stall = "95 deg"'),
     r"limits\.alpha_stall: must be in \(0, 90\) deg, got 95 deg"),
    ("text is code", _mutate('m = "1000 kg"', 'm = "__import__(\'os\').system(\'x\')"'),
     r"mass\.m: cannot read"),
    ("huge exponent", _mutate('S = "16.25 m**2"', 'S = "16.25 m**999999"'),
     r"geometry\.S: unit .* exponent too large"),
    ("unknown note", _mutate('[notes]\n', '[notes]\nfoo = "x"\n'), r"notes\.foo: note for an"),
    ("name not text", _mutate('name = "Appendix A light aircraft"', "name = 3"),
     r"aircraft\.name: must be a string"),
]

#: The alpha range of the data, [limits] alpha_data_min / alpha_data_max.
RANGE = 'surface_rate_max = "60 deg/s"\n'


def _with_range(lo, hi):
    keys = "".join(f"alpha_data_{k} = {v}\n" for k, v in (("min", lo), ("max", hi))
                   if v is not None)
    return _mutate(RANGE, RANGE + keys)


BAD += [
    ("range reversed", _with_range('"12 deg"', '"2 deg"'),
     r"limits\.alpha_data_min: must be below limits\.alpha_data_max, got 12 deg >= 2 deg"),
    ("range empty", _with_range('"5 deg"', '"5 deg"'),
     r"limits\.alpha_data_min: must be below limits\.alpha_data_max"),
    ("range min only", _with_range('"2 deg"', None),
     r"limits\.alpha_data_min: needs limits\.alpha_data_max \(the alpha range"),
    ("range max only", _with_range(None, '"12 deg"'),
     r"limits\.alpha_data_max: needs limits\.alpha_data_min"),
    ("range bare number", _with_range("5.5", '"16 deg"'),
     r"limits\.alpha_data_min: must be in \(-90, 90\) deg, got 315\.1\d* deg; a bare number is "
     r"read as radians, write e\.g\. \"5\.5 deg\""),
    ("range no unit in text", _with_range('"2 deg"', '"12"'),
     r"limits\.alpha_data_max: must be in \(-90, 90\) deg, got 687\.5\d* deg; a bare number"),
    ("range nan", _with_range("nan", '"12 deg"'), r"limits\.alpha_data_min: must be finite"),
    ("range nan text", _with_range('"2 deg"', '"nan deg"'),
     r"limits\.alpha_data_max: cannot read"),
    ("range not an angle", _with_range('"2 deg"', '"12 m"'),
     r"limits\.alpha_data_max: unit 'm' not an angle unit"),
    ("range misspelt", _mutate(RANGE, RANGE + 'alpha_data_mn = "2 deg"\n'),
     r"limits\.alpha_data_mn: unknown key \(did you mean 'alpha_data_min'\?\)"),
]


@pytest.mark.parametrize("label,text,pattern", BAD, ids=[b[0] for b in BAD])
def test_bad_file_is_refused_with_key_and_reason(tmp_path, label, text, pattern):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(AircraftFileError, match=pattern) as e:
        load_aircraft(f)
    msg = str(e.value)
    assert msg.startswith(str(f)) and "\n" not in msg


def test_missing_and_huge_files(tmp_path):
    with pytest.raises(AircraftFileError, match="not found"):
        load_aircraft(tmp_path / "nope.toml")
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (10 << 20))
    with pytest.raises(AircraftFileError, match="larger than"):
        load_aircraft(big)
    with pytest.raises(AircraftFileError, match="directory"):
        load_aircraft(tmp_path)


def test_unstable_in_pitch_warns_but_loads(tmp_path):
    f = tmp_path / "unstable.toml"
    f.write_text(_mutate("Cma = -1.97", "Cma = 0.3"))
    with pytest.warns(AircraftWarning, match="statically unstable in pitch"):
        ac = load_aircraft(f)
    assert ac.aero["Cma"] == (0.3,)


@pytest.mark.parametrize("old, new, words", [
    ("Clp = -0.48", "Clp = 0.41", r"Clp = 0\.41 >= 0 at alpha = 0 deg: no roll damping"),
    ("Cmq = -16.3", "Cmq = 0.0", r"Cmq = 0 >= 0 at alpha = 0 deg: no pitch damping"),
    # negative at alpha = 0, zero at 10 deg: found on the way to the stall
    ("Cnr = -0.081", f"Cnr = [-0.081, {0.081 / math.radians(10)!r}]",
     r"Cnr = .* >= 0 at alpha = 1\d(\.\d)? deg: no yaw damping"),
    ("Cmde = -1.72", "Cmde = 1.72", r"Cmde = 1\.72 >= 0: a pull \(negative elevator\) "
     r"pitches the nose down"),
    ("Clda = 0.092", "Clda = -0.092", r"Clda = -0\.092 <= 0: a positive aileron rolls left"),
    ("Cndr = -0.052", "Cndr = 0.052", r"Cndr = 0\.052 >= 0: a positive rudder yaws right"),
])
def test_damping_or_control_of_the_wrong_sign_warns_but_loads(tmp_path, old, new, words):
    f = tmp_path / "undamped.toml"
    f.write_text(_mutate(old, new))
    with pytest.warns(AircraftWarning, match=words):
        load_aircraft(f)


def test_the_shipped_aircraft_loads_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_aircraft(BASE, "appendix_a.toml")


def test_optional_derivatives_default_to_zero(tmp_path):
    text = BASE
    for k in ("CLadot", "Cmadot", "Cyp", "Cyr"):
        text = text.replace(f"{k} = 0.0\n", "")
    f = tmp_path / "min.toml"
    f.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ac = load_aircraft(f)
    assert ac == default_aircraft() or all(ac.aero[k] == (0.0,) for k in ("CLadot", "Cyp"))
    assert ac.param_vector().tolist() == default_aircraft().param_vector().tolist()


def test_aircraft_pickles_for_worker_processes(ac):
    import pickle

    back = pickle.loads(pickle.dumps(ac))
    assert back == ac and back.notes == ac.notes and hash(tuple(back.param_vector())) == \
        hash(tuple(ac.param_vector()))
    with pytest.raises(TypeError):
        back.aero["Cnb"] = (0.1,)  # still read-only


def test_alpha_range_of_the_data_is_read_in_radians_and_carried(tmp_path, monkeypatch):
    import dataclasses
    import pickle

    from spiralctl.aircraft import aircraft_file as aircraft

    monkeypatch.setenv("SPIRALCTL_CACHE_DIR", str(tmp_path / "cache"))
    f = tmp_path / "range.toml"
    f.write_text(_with_range('"5.5 deg"', '"0.28 rad"').replace(
        "[notes]\n", '[notes]\nalpha_data_min = "the fitted range"\n'))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ac = load_aircraft(f)
    assert ac.alpha_data_min == pytest.approx(math.radians(5.5), rel=1e-12)
    assert ac.alpha_data_max == 0.28
    assert ac.notes["alpha_data_min"] == "the fitted range"
    # absent: None, and an aircraft with a range is another aircraft
    assert default_aircraft().alpha_data_min is None is default_aircraft().alpha_data_max
    assert ac != dataclasses.replace(ac, alpha_data_min=None, alpha_data_max=None)
    # variants keep it; a second load (the parse cache) gives the same numbers
    v = ac.with_derivatives(Cnb=0.05)
    assert (v.alpha_data_min, v.alpha_data_max) == (ac.alpha_data_min, ac.alpha_data_max)
    back = pickle.loads(pickle.dumps(ac))
    assert back == ac and back.alpha_data_max == 0.28
    monkeypatch.setattr(aircraft, "_parse_aircraft", None)  # the second load is a cache hit
    again = load_aircraft(f)
    assert again == ac
    assert (again.alpha_data_min, again.alpha_data_max) == (ac.alpha_data_min, ac.alpha_data_max)


@pytest.mark.parametrize("lo, hi", [(0.2, None), (None, 0.2), (0.2, 0.1), (math.nan, 0.2)])
def test_alpha_range_of_an_aircraft_made_in_python_is_checked(ac, lo, hi):
    import dataclasses

    from spiralctl.errors import InputError

    with pytest.raises(InputError, match=r"^limits\.alpha_data_min: the alpha range of the "
                                         r"data needs both ends or neither"):
        dataclasses.replace(ac, alpha_data_min=lo, alpha_data_max=hi)
