"""Error lines name the real cause: memory and thread limits (not "cannot write
standard output"), echoed input cut to a readable length; and the thrust terms
of an aircraft file get physical checks like the rest."""

import errno
import resource
import subprocess
import sys

import pytest

from spiralctl.cli import dispatch, main

MAP = ["map", "--phi", "20:30:10", "--gamma", "-5:0:5", "--no-progress"]


def _fail_with(monkeypatch, exc):
    def run(args):
        raise exc
    monkeypatch.setitem(dispatch.COMMANDS, "trim", (dispatch.COMMANDS["trim"][0], run))


def _one_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spiralctl: error: "), err
    return err


def test_a_shared_library_that_cannot_be_mapped_is_out_of_memory(monkeypatch, capsys):
    """llvmlite's words when its library cannot be mapped under ulimit -v: an OSError
    without errno raised while handling the loader's."""
    try:
        try:
            raise OSError("/venv/llvmlite/binding/libllvmlite.so: failed to map segment "
                          "from shared object")
        except OSError:
            raise OSError("Could not find/load shared object file 'libllvmlite.so'")
    except OSError as e:
        exc = e
    _fail_with(monkeypatch, exc)
    assert main(["trim"]) == 2
    err = _one_line(capsys)
    assert "out of memory: cannot load the shared library libllvmlite.so" in err
    assert "cannot write" not in err


@pytest.mark.parametrize("exc", [
    ImportError("/venv/numpy/random/_pcg64.cpython-311-x86_64-linux-gnu.so: failed to map "
                "segment from shared object"),
    OSError(errno.ENOMEM, "Cannot allocate memory"),
])
def test_other_words_of_memory_running_out(exc, monkeypatch, capsys):
    _fail_with(monkeypatch, exc)
    assert main(["trim"]) == 2
    assert "out of memory" in _one_line(capsys)


def test_a_thread_that_cannot_start_is_one_line_naming_the_limits(monkeypatch, capsys):
    _fail_with(monkeypatch, RuntimeError("can't start new thread"))
    assert main(["trim"]) == 2
    err = _one_line(capsys)
    assert "cannot start a thread" in err and "limit of threads or of memory" in err


def test_another_runtime_error_is_not_hidden(monkeypatch):
    _fail_with(monkeypatch, RuntimeError("a bug"))
    with pytest.raises(RuntimeError, match="a bug"):
        main(["trim"])


def test_a_write_error_is_still_a_write_error(monkeypatch, capsys):
    _fail_with(monkeypatch, OSError(errno.ENOSPC, "No space left on device"))
    assert main(["trim"]) == 2
    assert "cannot write standard output (No space left on device)" in _one_line(capsys)


@pytest.mark.parametrize("mb", [300, 380, 400, 440])
def test_map_under_an_address_space_limit_says_so(mb):
    """A real process under ulimit -v: one line naming memory (it said "cannot write
    standard output (OSError)" before; at 400 and 440 MB LLVM aborted the process,
    "Unable to allocate section memory", rc 134): below the kernel's
    ADDRESS_SPACE_MB it is refused before numba loads."""
    lim = mb * 2**20
    p = subprocess.run([sys.executable, "-m", "spiralctl", *MAP], capture_output=True,
                       text=True, timeout=120,
                       preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (lim, lim)))
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "out of memory" in p.stderr and "address-space limit" in p.stderr, p.stderr


@pytest.mark.parametrize("mb", [600, pytest.param(800, marks=pytest.mark.slow)])
def test_a_map_under_an_address_space_limit_that_fits_it_runs(mb):
    """Under ulimit -v of 600 MB OpenBLAS's start-up threads aborted the process
    ("pthread_create failed", rc 134) before any Python code ran; spiralctl then
    asks for one BLAS thread (the user's OPENBLAS_NUM_THREADS, if set, is kept)."""
    import os

    lim = mb * 2**20
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    p = subprocess.run([sys.executable, "-m", "spiralctl", *MAP], capture_output=True,
                       text=True, timeout=120, env=env,
                       preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (lim, lim)))
    assert p.returncode == 0, p.stderr[-500:]
    assert "cells (V = 35 m/s" in p.stdout


def test_a_100_kB_value_is_echoed_cut(capsys):
    big = "1" * 100_000
    assert main(["trim", "--V", big]) == 2
    err = _one_line(capsys)
    assert len(err) < 200 and f"'{'1' * 60}...'" in err


def test_cut_echoes_leaves_short_values_and_words_alone():
    msg = "argument --V: must be a finite number, got 'nan'"
    assert dispatch.cut_echoes(msg) == msg
    assert dispatch.cut_echoes("x" * 1000) == "x" * 600 + "..."
    assert dispatch.cut_echoes(f'got "{"a" * 61}"') == f'got "{"a" * 60}..."'


# -- the thrust terms of an aircraft file ------------------------------------------

def _aircraft_with(tmp_path, **prop):
    from spiralctl.aircraft.aircraft_file import default_aircraft_path

    text = default_aircraft_path().read_text()
    for k, v in prop.items():
        import re

        text, n = re.subn(rf"^{k} = .*$", f'{k} = "{v}"', text, count=1, flags=re.M)
        assert n == 1, k
    f = tmp_path / "ac.toml"
    f.write_text(text)
    return f


@pytest.mark.parametrize("prop, words", [
    ({"idle_thrust": "-1e9 N"}, "propulsion.idle_thrust: -1e+09 N is implausible"),
    ({"idle_thrust": "3000 N"}, "propulsion.idle_thrust: 3000 N is more than the full-power"),
    ({"max_thrust": "1e9 N"}, "propulsion.max_thrust: 1e+09 N is implausible"),
    ({"max_thrust_speed": "1e5 m/s"}, "propulsion.max_thrust_speed: 1e+05 m/s is implausible"),
])
def test_implausible_thrust_terms_are_refused(prop, words, tmp_path, capsys):
    f = _aircraft_with(tmp_path, **prop)
    assert main(["trim", "--aircraft", str(f)]) == 2
    assert words in _one_line(capsys)


def test_a_windmilling_drag_at_idle_is_accepted(tmp_path, capsys):
    """A negative idle thrust of a few per cent of the weight is a real propeller's."""
    from spiralctl.aircraft.aircraft_file import load_aircraft

    ac = load_aircraft(_aircraft_with(tmp_path, idle_thrust="-300 N"))
    assert ac.idle_thrust == -300.0
