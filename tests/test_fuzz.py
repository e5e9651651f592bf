"""Fuzzing (hypothesis, bounded): no input makes the aircraft-file loader or the
command line fail with anything but the documented errors.

Budgets: the loader fuzz runs 400 examples, the parser fuzz 300, the
trim-command fuzz 150 (about 10 s in all on the CI machine).
"""

import contextlib
import io
import math
import tomllib
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spiralctl.aircraft import AircraftWarning, default_aircraft_path, parse_aircraft
from spiralctl.cli import COMMANDS, build_parser, main
from spiralctl.errors import AircraftFileError, SpiralctlError

BASE = tomllib.loads(default_aircraft_path().read_text())

toml_scalars = st.one_of(
    st.integers(-10**30, 10**30), st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.text(max_size=40),
    st.sampled_from(["16.25 m**2", "1 kg", "15 deg", "nan kg", "1e999 m", "3 parsec",
                     "2 kgf*m*s**2", "-1 slug*ft**2", "1 m**99", "1 (m", "1 m/", "kg",
                     "1 degC", "1e-320 m", "0 m", "1 dimensionless", "__import__('os')"]),
)
toml_values = st.one_of(toml_scalars, st.lists(toml_scalars, max_size=6),
                        st.dictionaries(st.text(max_size=5), toml_scalars, max_size=3))


def _dump(doc):
    """A minimal TOML writer for the fuzzed documents (tables of scalars/lists)."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
                else repr(v)
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"').encode(
                "unicode_escape").decode("ascii").replace("\\\\", "\\") + '"'
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f'"{k}" = {val(x)}' for k, x in v.items()) + "}"
        raise TypeError(v)
    lines = []
    for t, body in doc.items():
        lines.append(f"[{t}]")
        for k, v in body.items():
            lines.append(f'"{k}" = {val(v)}')
    return "\n".join(lines) + "\n"


@st.composite
def mutated_files(draw):
    doc = {t: dict(b) for t, b in BASE.items()}
    for _ in range(draw(st.integers(1, 4))):
        t = draw(st.sampled_from(sorted(doc)))
        action = draw(st.sampled_from(["delete", "replace", "add", "drop_table"]))
        if action == "drop_table":
            doc.pop(t)
            if not doc:
                break
            continue
        keys = sorted(doc[t])
        if action == "delete" and keys:
            doc[t].pop(draw(st.sampled_from(keys)))
        elif action == "replace" and keys:
            doc[t][draw(st.sampled_from(keys))] = draw(toml_values)
        else:
            doc[t][draw(st.text(min_size=1, max_size=8))] = draw(toml_values)
    return _dump(doc)


def _expect_documented(text):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AircraftWarning)
        try:
            ac = parse_aircraft(text, "fuzz.toml")
        except AircraftFileError as e:
            msg = str(e)
            assert msg.startswith("fuzz.toml: ") and "\n" not in msg
            return None
    # anything accepted is physical
    assert ac.m > 0 and min(ac.Ix, ac.Iy, ac.Iz) > 0 and 0 < ac.alpha_stall < math.pi / 2
    assert all(math.isfinite(v) for v in ac.param_vector())
    return ac


@settings(max_examples=400, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_files())
def test_fuzz_loader_mutations(text):
    _expect_documented(text)


@settings(max_examples=150)
@given(st.text(max_size=300))
def test_fuzz_loader_arbitrary_text(text):
    _expect_documented(text)


FLAGS = ["--V", "--phi", "--gamma", "--de", "--T", "--json", "--aircraft", "--csv", "--plot",
         "--help", "-h", "--bogus", "--", "-"]
tokens = st.one_of(st.sampled_from(FLAGS), st.sampled_from(list(COMMANDS)),
                   st.sampled_from(["nan", "inf", "-inf", "1e400", "-3", "95", "0", "1e-320",
                                    "35", "40", "abc", "", " ", "0x10", "1_000"]),
                   st.text(max_size=8))


@settings(max_examples=300)
@given(st.lists(tokens, max_size=8))
def test_fuzz_parser(argv):
    parser = build_parser()
    try:
        parser.parse_args(argv)
    except SpiralctlError as e:
        assert "\n" not in str(e)
    except SystemExit as e:  # only --help / --version exit, with status 0
        assert e.code == 0


@settings(max_examples=150, deadline=None)
@given(V=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(20, 80)),
       phi=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-100, 100)),
       gamma=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-100, 100)))
def test_fuzz_trim_command(V, phi, gamma):
    o, e = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        code = main(["trim", "--json", "--V", repr(V), "--phi", repr(phi), "--gamma",
                     repr(gamma)])
    out, err = o.getvalue(), e.getvalue()
    assert code in (0, 2)
    if code == 2:
        assert err.startswith("spiralctl: error: ") and err.count("\n") == 1
    else:
        import json

        d = json.loads(out)
        assert d["residual"] < 1e-10 and d["alpha_deg"] < 15
