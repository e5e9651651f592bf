"""Fuzzing (hypothesis, bounded): no input makes the aircraft-file loader or the
command line fail with anything but the documented errors.

Budgets: the loader fuzz runs 400 examples, the parser fuzz 300, the
trim-command fuzz 150 (about 10 s in all on the CI machine). The fuzzers of
the hardening work (one or more per class of attack, at the end of this
file) add 1600 examples in about 5 s, each under an alarm and an
address-space cap.
"""

import contextlib
import io
import json
import math
import tomllib
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spiralctl.aircraft.aircraft_file import AircraftWarning, default_aircraft_path, parse_aircraft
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


_PARSER = []  # built once (16 ms): parse_args leaves the parser as it was


@settings(max_examples=300)
@given(st.lists(tokens, max_size=8))
def test_fuzz_parser(argv):
    if not _PARSER:
        _PARSER.append(build_parser())
    try:
        _PARSER[0].parse_args(argv)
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


# -- hardening: each class of attack, fuzzed, with a time and memory bound -------------
#
# Budgets: units 300, ranges 300, part damage 150, paths and keys 150 + 100,
# API values 200, bodies 300 (about 10 s in all). Each example runs under an
# alarm (a hang fails in seconds) and the module's address space is capped
# while these run (an unbounded allocation fails instead of swapping).

import os  # noqa: E402
import resource  # noqa: E402
import signal  # noqa: E402

import numpy as np  # noqa: E402

from spiralctl import validate  # noqa: E402
from spiralctl.errors import InputError  # noqa: E402
from spiralctl.io.output import OutputError, escape, target  # noqa: E402

EXAMPLE_SECONDS = 5


@contextlib.contextmanager
def bounded(seconds=EXAMPLE_SECONDS):
    """Raise TimeoutError in the block after `seconds` (SIGALRM)."""
    def alarm(*_a):
        raise TimeoutError(f"example took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="module")
def memory_cap():
    """Cap the address space at what is mapped now + 1 GiB while the fuzzers run."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/status") as fh:
        vm = next(int(ln.split()[1]) * 1024 for ln in fh if ln.startswith("VmSize:"))
    cap = vm + (1 << 30)
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    yield
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


unit_text = st.text(st.sampled_from(list("kgmsftlbfdegradHzN*/^()0123456789 -+.e_")),
                    max_size=90)


@settings(max_examples=300)
@given(number=st.sampled_from(["1", "16.25", "1e3", "-2", "0.5"]), unit=unit_text,
       dim=st.sampled_from(["[mass]", "[mass]*[length]**2", "[length]**2", "angle",
                            "angular rate"]))
def test_fuzz_unit_parser_is_bounded(memory_cap, number, unit, dim):
    """class 1: any unit text is read or refused, quickly, with the documented error."""
    from spiralctl.aircraft.aircraft_file import parse_quantity

    def fail(key, reason):
        raise AircraftFileError(f"{key}: {reason}")

    with bounded():
        try:
            v = parse_quantity(f"{number} {unit}", dim, "k", fail)
        except AircraftFileError as e:
            assert "\n" not in str(e)
            return
    assert math.isfinite(v)


@settings(max_examples=300)
@given(a=st.floats(allow_nan=True, allow_infinity=True),
       b=st.floats(allow_nan=True, allow_infinity=True),
       s=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.floats(1e-300, 1e-6)))
def test_fuzz_ranges_are_sized_before_they_are_built(memory_cap, a, b, s):
    """class 1: a range is refused or has at most the limit of points, as counted."""
    from spiralctl.maps.recovery import grid

    with bounded():
        try:
            n = validate.range_count(a, b, s)
        except InputError:
            with pytest.raises(InputError):
                grid(a, b, s)
            return
        assert 1 <= n <= validate.limit("grid_points")
        assert grid(a, b, s).size == n


_PART_SPEC = None


def _part_store(tmp_root):
    """A small sweep store made once (the stand-in engine of tests/sweep/test_store.py)."""
    global _PART_SPEC
    from sweep_rows import fake_rows

    from spiralctl.aircraft.aircraft_file import default_aircraft
    from spiralctl.sweep import executors, variants

    out = tmp_root / "store"
    if _PART_SPEC is None:
        ac = default_aircraft()
        _PART_SPEC = variants.SweepSpec(ac, [35.0], np.radians([10.0, 30.0]),
                                        np.radians([-10.0, 0.0]), criterion={"T": 3.0},
                                        chunk_size=3)
        orig = executors.chunk_rows
        executors.chunk_rows = fake_rows
        try:
            executors.run_sweep(_PART_SPEC, out)
        finally:
            executors.chunk_rows = orig
    return out


@pytest.fixture(scope="module")
def part_store(tmp_path_factory):
    return _part_store(tmp_path_factory.mktemp("fuzzstore"))


@settings(max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_part_damage_is_always_detected(memory_cap, part_store, data):
    """class 2: any change to a part's bytes is found; the reader never raises."""
    from spiralctl.sweep import store

    man = json.loads((part_store / "manifest.json").read_text())
    lay = store._layout(man)
    entry = man["parts"]["part-000000.csv"]
    good = (part_store / "parts" / "part-000000.csv").read_bytes()
    op = data.draw(st.sampled_from(["flip", "insert", "delete", "replace", "truncate"]))
    i = data.draw(st.integers(0, len(good) - 1))
    b = data.draw(st.binary(min_size=1, max_size=8))
    bad = {"flip": good[:i] + bytes([good[i] ^ 0x01]) + good[i + 1:],
           "insert": good[:i] + b + good[i:], "delete": good[:i] + good[i + len(b):],
           "replace": good[:i] + b + good[i + len(b):], "truncate": good[:i]}[op]
    if bad == good:
        return
    d = part_store / "fuzz"
    (d / "parts").mkdir(parents=True, exist_ok=True)
    (d / "parts" / "part-000000.csv").write_bytes(bad)
    with bounded():
        rows, reason = store._read_part(d, lay, 0, entry)
        assert rows is None and reason == "checksum mismatch" or reason == "empty file"
        rows, reason = store._read_part(d, lay, 0, None)  # the schema alone never raises
        assert (rows is None) == bool(reason)


@settings(max_examples=150)
@given(st.text(max_size=60))
def test_fuzz_output_paths(memory_cap, text):
    """class 3 and 5: any output path is accepted or refused on one escaped line."""
    with bounded():
        for figure in (False, True):
            try:
                p = target(os.path.join("/tmp/spiralctl-fuzz-none", text), "--out",
                           figure=figure)
            except (OutputError, ValueError) as e:  # ValueError: a NUL in the path
                assert "\n" not in str(e) and "\x1b" not in str(e)
            else:
                assert figure is False or p.suffix


@settings(max_examples=100, deadline=None)
@given(key=st.text(min_size=1, max_size=20), table=st.text(min_size=1, max_size=10))
def test_fuzz_echoed_keys_and_tables_are_one_line(memory_cap, key, table):
    """class 5: an unknown key or table of any text is echoed on one printable line."""
    text = default_aircraft_path().read_text()
    def q(s):
        return '"' + s.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    for doc in (text.replace("[aero]\n", f"[aero]\n{q(key)} = 1\n", 1),
                text + f"\n[{q(table)}]\nx = 1\n"):
        with bounded():
            try:
                parse_aircraft(doc, "f.toml")
            except AircraftFileError as e:
                msg = escape(str(e))
                assert msg == str(e) and "\n" not in msg


@settings(max_examples=200, deadline=None)
@given(x=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**40, 10**40)),
       what=st.sampled_from(["tol", "step", "theta_max", "variant", "dt", "horizon"]))
def test_fuzz_api_values(memory_cap, fig4, x, what):
    """class 6: the API takes a value or refuses it with InputError (never hangs or
    fails otherwise)."""
    from spiralctl.analysis.linear import about_quasi_equilibrium
    from spiralctl.model.trim import trim
    from spiralctl.sweep.variants import Variant

    call = {"tol": lambda: trim(fig4.aircraft, 35.0, 0.7, -0.2, tol=x),
            "step": lambda: about_quasi_equilibrium(fig4, x),
            "theta_max": lambda: validate.check_angle(x, "theta_max", 0.0, math.pi / 2),
            "variant": lambda: Variant("v", (("Cnb", (x,)),)),
            "dt": lambda: validate.check_horizon(20.0, x),
            "horizon": lambda: validate.check_horizon(x, 0.02)}[what]
    with bounded():
        try:
            call()
        except SpiralctlError as e:
            assert "\n" not in str(e)


@settings(max_examples=300)
@given(m=st.floats(0.5, 2e6), I=st.tuples(*[st.floats(1e-3, 1e10)] * 3),
       Ixz=st.floats(-1e9, 1e9))
def test_fuzz_bodies(ac, m, I, Ixz):
    """class 4: a body the check accepts has a positive-definite tensor whose principal
    moments obey the triangle inequality (to the documented slack)."""
    import dataclasses
    import types

    from spiralctl.aircraft.aircraft_file import check_physical

    d = {f.name: getattr(ac, f.name) for f in dataclasses.fields(ac)}
    d.update(m=m, Ix=I[0], Iy=I[1], Iz=I[2], Ixz=Ixz,
             max_thrust=ac.max_thrust * m / ac.m)  # (thrust is checked per weight)
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a violation within 1 % is a warning
            check_physical(types.SimpleNamespace(**d))
    except InputError as e:
        assert str(e).startswith("mass.") and "\n" not in str(e)
        return
    T = np.array([[I[0], 0, -Ixz], [0, I[1], 0], [-Ixz, 0, I[2]]])
    ev = np.linalg.eigvalsh(T)
    assert ev.min() > 0
    assert ev.max() <= (ev.sum() - ev.max()) * (1 + 1e-2) * (1 + 1e-9)
    assert 1 <= m <= 1e6
