"""Hardening against hostile input, by class (the command-line refusals are rows of
tests/catalogue.py; the sweep store's damage is tests/sweep/test_store.py):

1. sizes bounded before work (the limits and --limit);
3. no traceback: unwritable output, full or closed stdout, a lost Dask cluster;
4. no silent wrong number: climbs, spurious trim roots, units read exactly,
   real aircraft accepted and impossible ones refused;
5. echoed text escaped;
6. the Python API refuses what the command line refuses.

Subprocesses run with a deadline and an address-space limit.
"""

import dataclasses
import json
import math
import os
import resource
import signal
import socket
import subprocess
import sys
import time
import types

import numpy as np
import pytest

from spiralctl import validate
from spiralctl.aircraft.aircraft_file import (check_physical, default_aircraft_path, load_aircraft,
                                              parse_aircraft)
from spiralctl.cli import main
from spiralctl.errors import InputError, SpiralctlError, TrimError
from spiralctl.io.output import escape

MEMORY = 1536 << 20
DEADLINE = 60


def _limit():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def run(*args, **kw):
    p = subprocess.run([sys.executable, "-m", "spiralctl", *args], capture_output=True,
                       text=True, timeout=DEADLINE, preexec_fn=_limit, **kw)
    return p.returncode, p.stdout, p.stderr


BASE = default_aircraft_path().read_text()


def edited(old, new):
    assert old in BASE
    return BASE.replace(old, new, 1)


# -- 1. bounds ------------------------------------------------------------------

def test_range_count_is_the_grid_size_and_is_checked_first():
    from spiralctl.maps.recovery import grid

    for a, b, s in [(0, 70, 1), (-25, 0, 0.5), (0, 1, 0.3), (5, 5, 1), (0, 0.3, 0.1)]:
        assert validate.range_count(a, b, s) == grid(a, b, s).size
    with pytest.raises(InputError, match="too many points: 7e\\+10"):
        validate.range_count(0, 70, 1e-9)
    with pytest.raises(InputError, match="too many points"):
        grid(0, 70, 1e-9)  # refused before np.arange is called


def test_limits_can_be_raised_and_lowered_for_one_call(capsys):
    with validate.raised(grid_points=10):
        with pytest.raises(InputError, match="limit of 10"):
            validate.range_count(0, 10, 1)
    assert validate.range_count(0, 10, 1) == 11  # restored
    with pytest.raises(InputError, match="unknown limit"):
        with validate.raised(speed=3):
            pass
    # the flag reaches the check: a lowered horizon refuses a 1 s response
    assert main(["simulate", "--T", "1", "--limit", "horizon=0.5"]) == 2
    assert "horizon T = 1 s is more than the limit of 0.5 s" in capsys.readouterr().err
    # ... and a lowered cell limit refuses a map of 2 x 2 x 2 cells
    assert main(["map", "--phi", "0:10:10", "--gamma", "-5:0:5", "--V", "30", "--V", "35",
                 "--limit", "cells=5", "--no-progress"]) == 2
    assert "8 cells is more than the maximum of 5" in capsys.readouterr().err


def test_map_grid_is_not_built_before_the_cell_check(monkeypatch, capsys):
    import spiralctl.maps.recovery as rec

    def boom(*a):
        raise AssertionError("grid built before the size check")

    monkeypatch.setattr(rec, "grid", boom)
    assert main(["map", "--phi", "0:70:0.01", "--gamma", "-25:0:0.01"]) == 2
    assert "raise it with --limit cells=" in capsys.readouterr().err


# -- 3. no traceback ------------------------------------------------------------

def test_plot_without_suffix_writes_png_and_says_so(tmp_path, capsys):
    code = main(["simulate", "--T", "1", "--plot", str(tmp_path / "noext")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert (tmp_path / "noext.png").read_bytes()[:4] == b"\x89PNG"
    assert not (tmp_path / "noext").exists()
    assert f"wrote {tmp_path / 'noext.png'}" in out


@pytest.mark.parametrize("redirect", ["full", "closed"])
def test_full_or_closed_stdout_is_one_line(redirect):
    if redirect == "full":
        with open("/dev/full", "w") as full:
            p = subprocess.run([sys.executable, "-m", "spiralctl", "trim"], stdout=full,
                               stderr=subprocess.PIPE, text=True, timeout=DEADLINE,
                               preexec_fn=_limit)
    else:
        p = subprocess.run([sys.executable, "-m", "spiralctl", "trim"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=DEADLINE,
                           preexec_fn=lambda: (_limit(), os.close(1)))
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("spiralctl: error: ")
    assert "standard output" in p.stderr


def test_compare_linear_without_a_step_is_not_a_zero_division(capsys):
    assert main(["compare-linear", "--phi", "0", "--de", "0", "--T", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)  # valid JSON: no NaN literal
    assert all(v is None or math.isfinite(v) for v in d["rms_ratio_turn_over_qe"].values())


def _free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _wait_listening(port, proc):
    """Until a process started to listen on `port` (a Dask scheduler) accepts
    connections: a client started earlier is refused, which is another test."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < DEADLINE and proc.poll() is None:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            time.sleep(0.05)
    raise AssertionError(f"nothing listens on port {port} after {DEADLINE} s")


def test_scheduler_that_refuses_fails_at_once_not_after_the_timeout(capsys):
    """A port nobody listens on (or a host name that does not resolve) is refused
    before Dask's client would retry it for the whole --scheduler-timeout."""
    pytest.importorskip("distributed")
    addr = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    code = main(["map", "--phi", "0:10:5", "--gamma", "-5:0:5", "--scheduler", addr,
                 "--scheduler-timeout", "60"])
    took = time.monotonic() - t0
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert f"--scheduler {addr}: cannot connect" in err and "refused" in err
    assert took < 30  # the 60 s of the timeout were not waited out


@pytest.mark.slow
def test_dask_scheduler_dying_mid_run_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    py = [sys.executable, "-m"]
    sch = subprocess.Popen(py + ["distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                 "--port", str(port), "--no-dashboard"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wk = subprocess.Popen(py + ["distributed.cli.dask_worker", addr, "--nthreads", "1",
                                "--no-dashboard", "--no-nanny"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = tmp_path / "s"
    try:
        _wait_listening(port, sch)
        sw = subprocess.Popen(py + ["spiralctl", "sweep", "--scheduler", addr,
                                    "--scheduler-timeout", "30", "--out", str(out),
                                    "--no-progress", "--phi", "0:60:5", "--gamma", "-20:0:5",
                                    "--chunk-size", "4", "--T", "5"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              preexec_fn=_limit)
        t0 = time.monotonic()
        while time.monotonic() - t0 < DEADLINE and sw.poll() is None and not (
                (out / "parts").is_dir() and any((out / "parts").glob("part-*.csv"))):
            time.sleep(0.05)
        assert sw.poll() is None, sw.communicate()
        sch.send_signal(signal.SIGKILL)
        _o, err = sw.communicate(timeout=DEADLINE)
    finally:
        for p in (sch, wk):
            p.kill()
            p.wait()
    assert sw.returncode == 2
    assert err.count("\n") == 1 and "the cluster was lost during the sweep" in err, err
    assert "--resume" in err


# -- 4. no silent wrong number ----------------------------------------------------

def test_climbing_cells_of_a_map_are_trim_infeasible(ac):
    from spiralctl.maps.recovery import recovery_map

    tab = recovery_map(ac, 35.0, np.radians([20.0, 40.0]), np.radians([-5.0, 0.0, 3.0, 8.0]),
                       T=3.0)
    climb = tab.gamma > 0
    assert climb.sum() == 4
    assert set(tab.classification[climb]) == {"trim_infeasible"}
    assert all("needs thrust" in r for r in tab.reason[climb])
    assert "recovered" not in set(tab.classification[climb])


def test_spurious_root_is_refused_not_returned(ac):
    from spiralctl.model.trim import solve_trim, unphysical

    V, phi, g = 20.0, math.radians(-24.72), math.radians(-89.0)
    z, res, _ = solve_trim(ac, V, phi, g)
    assert res[0] < 1e-10  # Newton converges ...
    assert z[3, 0] * phi < 0  # ... to a turn against the bank
    assert "against the bank" in unphysical(z, V, phi, g, ac.param_vector())[0]
    with pytest.raises(TrimError, match="turns against the bank"):
        from spiralctl.model.trim import trim

        trim(ac, V, phi, g)


def test_every_accepted_trim_has_positive_load_factor_and_turns_with_the_bank(ac):
    from spiralctl.model.trim import trim

    rng = np.random.default_rng(3)
    n = 0
    for V, phi, g in zip(rng.uniform(20, 300, 80), rng.uniform(-89, 89, 80),
                         rng.uniform(-89, 0, 80)):
        try:
            t = trim(ac, V, math.radians(phi), math.radians(g))
        except SpiralctlError:
            continue
        n += 1
        assert t.load_factor > 0
        assert t.psi_dot * t.phi >= 0
    assert n > 10


@pytest.mark.parametrize("key,text,si", [
    ("Ix", "876.9 lbf*ft*s**2", 876.9 * 1.3558179483314004),  # = slug ft^2
    ("Ix", "876.9 slug*ft**2", 876.9 * 1.3558179483314004),
    ("Ix", "1190.5 kg*m*m", 1190.5),
    ("Ix", "1.1905e10 g*cm**2", 1190.5),
    ("Ix", "121.4 kgf*s**2*m", 121.4 * 9.80665),
    ("m", "68.52 lbf*s**2/ft", 68.52 * 14.593902937206364),  # a mass in slugs
    ("m", "2204.6 lb", 2204.6 * 0.45359237),
    ("rho", "0.0023769 slug/ft**3", 0.0023769 * 515.3788183931961),
    ("alpha_stall", "0.0416667 turn", 0.0416667 * 2 * math.pi),
    ("alpha_stall", "900 arcmin", math.radians(15)),
    ("surface_rate_max", "10 rpm", 10 * 2 * math.pi / 60),
    ("surface_rate_max", "3600 deg/min", math.radians(60)),
])
def test_odd_but_convertible_units_are_read_exactly(key, text, si):
    table = {"Ix": "mass", "m": "mass", "rho": "environment", "alpha_stall": "limits",
             "surface_rate_max": "limits"}[key]
    import re

    src = re.sub(rf'(?m)^{key} = ".*"$', f'{key} = "{text}"', BASE, count=1)
    assert src != BASE
    ac = parse_aircraft(src, "t.toml")
    assert getattr(ac, key) == pytest.approx(si, rel=1e-12), table


# Published data of real aircraft (SI): none may be refused.
REAL = {
    # Nelson, Flight Stability and Automatic Control, App. B (Navion; Boeing 747, Ixz)
    "Navion": dict(m=1247.4, S=17.09, b=10.18, cbar=1.74, Ix=1420.9, Iy=4067.5, Iz=4786.0),
    "Boeing 747": dict(m=288_773.0, S=511.0, b=59.64, cbar=8.32, Ix=2.4675e7, Iy=4.4877e7,
                       Iz=6.7384e7, Ixz=1.315e6),
    # Roskam, Airplane Flight Dynamics (Cessna 172)
    "Cessna 172": dict(m=1043.0, S=16.2, b=10.92, cbar=1.49, Ix=1285.3, Iy=1824.9, Iz=2666.9),
    # Stevens & Lewis (F-16)
    "F-16": dict(m=9295.4, S=27.87, b=9.144, cbar=3.45, Ix=12_875.0, Iy=75_674.0,
                 Iz=85_552.0, Ixz=1331.0),
    "2 kg drone": dict(m=2.0, S=0.5, b=2.0, cbar=0.25, Ix=0.1, Iy=0.15, Iz=0.22),
}


def _body(ac, **kw):
    """The fields check_physical reads, with an Ixz if given (the model may not have it)."""
    d = {f.name: getattr(ac, f.name) for f in dataclasses.fields(ac)}
    if "m" in kw:  # the thrusts of an aircraft of that mass (they are checked per weight)
        d.update(max_thrust=ac.max_thrust * kw["m"] / ac.m,
                 idle_thrust=ac.idle_thrust * kw["m"] / ac.m)
    d.update(kw)
    return types.SimpleNamespace(**d)


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_aircraft_are_accepted(ac, name):
    check_physical(_body(ac, **REAL[name]))


@pytest.mark.parametrize("kw,words", [
    (dict(Ix=1000.0, Iy=1000.0, Iz=2100.0), "mass.Iz: Ix + Iy = 2000 < Iz = 2100"),
    (dict(Ix=3000.0, Iy=1000.0, Iz=1500.0), "mass.Ix: Iy + Iz = 2500 < Ix = 3000"),
    (dict(Ix=1000.0, Iy=2000.0, Iz=2500.0, Ixz=1600.0), "mass.Ixz: 1600 kg m^2 makes the "
                                                       "inertia tensor not positive definite"),
    # diagonal fine (1190 + 1627 > 2486), principal moments not: Ixz tilts the body
    (dict(Ix=1190.0, Iy=1627.0, Iz=2486.0, Ixz=1000.0), "principal moments"),
    (dict(m=0.001), "mass.m: 0.001 kg is implausible"),
    (dict(g=981.0), "environment.g: 981 m/s^2 is implausible"),
    (dict(Iy=1e-9), "radius of gyration"),
])
def test_impossible_bodies_are_refused_naming_the_key(ac, kw, words):
    with pytest.raises(InputError, match=words.replace("+", r"\+").replace("^", r"\^")):
        check_physical(_body(ac, **kw))


def test_triangle_inequality_holds_in_any_axes_for_a_real_body():
    """The check's premise, from point masses: the principal moments of any body obey
    I1 <= I2 + I3, and so do the diagonal moments in any axes."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        r = rng.normal(size=(20, 3)) * rng.uniform(0.1, 5, 3)
        w = rng.uniform(0.1, 3, 20)
        I = np.einsum("i,ij->ij", w, r).T @ r  # second moments
        I = np.trace(I) * np.eye(3) - I
        ev = np.linalg.eigvalsh(I)
        assert ev.max() <= ev.sum() - ev.max() + 1e-9
        d = np.diag(I)
        assert d.max() <= d.sum() - d.max() + 1e-9


# -- 5. echoed text escaped -------------------------------------------------------

def test_escape_leaves_one_printable_line():
    for s in ["a\nb", "x\x1b[31m", "\r\x00\x7f", "\u2028", "tab\there", "é ok"]:
        e = escape(s)
        assert "\n" not in e and "\x1b" not in e and "\r" not in e and "\u2028" not in e
        assert e.isprintable() or "\t" not in e
    assert escape("é ok") == "é ok"


def test_aircraft_name_with_newline_is_escaped_in_output(tmp_path):
    f = tmp_path / "a.toml"
    f.write_text(edited('name = "Appendix A light aircraft"',
                        'name = "x\\nspiralctl: error: forged\\u001b[2J"'))
    code, out, err = run("trim", "--aircraft", str(f))
    assert code == 0, err
    assert "spiralctl: error" not in "\n".join(ln for ln in out.splitlines()
                                               if ln.startswith("spiralctl"))
    assert "x\\nspiralctl: error: forged\\x1b[2J" in out.splitlines()[0]
    assert "\x1b" not in out


# -- 6. the API refuses what the CLI refuses --------------------------------------

def test_api_refusals(ac, fig4):
    from spiralctl.analysis.linear import about_quasi_equilibrium
    from spiralctl.analysis.simulate import simulate
    from spiralctl.model.trim import trim
    from spiralctl.sweep.variants import SweepSpec, Variant, variants_monte_carlo, variants_vary

    cases = [
        (lambda: about_quasi_equilibrium(fig4, -5), "d_delta_e must be within"),
        (lambda: about_quasi_equilibrium(fig4, math.nan), "finite"),
        (lambda: simulate(fig4, -0.05, 20.0, dt=1e-9), "too many output samples"),
        (lambda: simulate(fig4, -0.05, 1e6), "horizon T = 1e\\+06 s is more than"),
        (lambda: trim(ac, 35.0, 0.5, -0.2, tol=1.0), "tol must be in"),
        (lambda: trim(ac, 35.0, 0.5, -0.2, tol=math.nan), "tol must be a finite"),
        (lambda: trim(ac, 35.0, 0.5, 0.1), "needs thrust"),
        (lambda: Variant("v", (("Cnb", (math.nan,)),)), "not a finite number"),
        (lambda: Variant("v", (("Cnb", (math.inf, 1.0)),)), "not a finite number"),
        (lambda: Variant("v", (("Cxx", (1.0,)),)), "unknown derivative"),
        (lambda: variants_vary(ac, "Cnb", [0.05, math.inf]), "not a finite number"),
        (lambda: variants_monte_carlo(ac, 10**9, 0.2, 0), "more than the limit of 10000"),
        (lambda: ac.with_derivatives(Clr=list(range(10))), "polynomial of 10 coefficients"),
        (lambda: ac.with_derivatives(Clr=[]), "empty list"),
        (lambda: ac.with_derivatives(CLa=1e300), "implausible"),
        (lambda: ac.with_derivatives(CLa=-5.1), "lift slope must be > 0"),
        (lambda: dataclasses.replace(ac, Iz=1e5), "triangle inequality"),
        (lambda: dataclasses.replace(ac, m=math.nan), "finite"),
        (lambda: SweepSpec(ac, [35.0], np.radians(np.arange(0, 70, 0.01)),
                           np.radians(np.arange(-25, 0, 0.01))), "sweep of 1 variant"),
    ]
    for f, words in cases:
        with pytest.raises(SpiralctlError, match=words) as e:  # InputError but for the climb
            f()
        assert isinstance(e.value, TrimError if words == "needs thrust" else InputError)


def test_aircraft_file_read_is_bounded(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text(BASE + "#" + "x" * 2000 + "\n")
    with validate.raised(file_bytes=len(BASE) + 100):
        with pytest.raises(SpiralctlError, match="larger than the"):
            load_aircraft(big)
    assert load_aircraft(big).m == 1000.0
    link = tmp_path / "link.toml"
    link.symlink_to(big)
    assert load_aircraft(link).m == 1000.0  # a link to a regular file is fine


def test_documented_limits_are_the_limits():
    """docs/errors.rst lists every limit with its default."""
    from pathlib import Path

    text = (Path(__file__).parent.parent / "docs" / "errors.rst").read_text()
    shown = {"horizon": "600 s", "file_bytes": "1 MiB", "scheduler_timeout": "600 s"}
    for name, v in validate.LIMITS.items():
        assert f"* - ``{name}``\n     - {shown.get(name, v)}\n" in text, name
    assert validate.LIMITS["file_bytes"] == 1 << 20 and validate.LIMITS["horizon"] == 600


@pytest.mark.parametrize("cmd", ["map", "sweep"])
def test_map_and_sweep_horizon_is_checked_before_any_work(cmd, tmp_path, capsys):
    """The horizon limit holds for the runs of a map or sweep as for a response:
    T = 1e6 s is refused in one line before a store or file is made."""
    out = tmp_path / ("m.csv" if cmd == "map" else "store")
    code = main([cmd, "--phi", "40:50:5", "--gamma", "-12:-10:2", "--T", "1e6",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "horizon T = 1e+06 s is more than the limit of 600 s" in err
    assert err.count("\n") == 1 and not out.exists()
    with pytest.raises(InputError, match="horizon T"):
        from spiralctl.aircraft.aircraft_file import default_aircraft
        from spiralctl.maps.recovery import classify_cells

        classify_cells(default_aircraft(), 35.0, 0.5, -0.1, T=1e6)
