"""--scheduler-timeout bounds every remote operation of a map or a sweep on a Dask
cluster: an endpoint that accepts and never answers, one that answers garbage, a
scheduler without workers and one stopped mid-run each end in one line and exit
code 2 within the timeout plus a little, with no traceback (also none at the
interpreter's exit from the client's finaliser).

All endpoints are on 127.0.0.1.
"""

import os
import resource
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hostile_endpoints import Endpoint  # noqa: E402

from spiralctl.cli import main  # noqa: E402
from spiralctl.errors import InputError  # noqa: E402

pytest.importorskip("distributed")

TIMEOUT = 2.0
#: What "a little" past the timeout may be in-process (the machine may be loaded).
SLACK = 3.0
MAP = ["map", "--phi", "0:10:5", "--gamma", "-5:0:5", "--T", "3", "--no-progress"]


def sweep_args(tmp_path):
    return ["sweep", "--phi", "0:10:5", "--gamma", "-5:0:5", "--T", "3", "--no-progress",
            "--out", str(tmp_path / "s")]


def _limit():
    resource.setrlimit(resource.RLIMIT_AS, (500 * 2**20, 500 * 2**20))


@pytest.mark.parametrize("command", ["map", pytest.param("sweep", marks=pytest.mark.slow)])
def test_a_listener_that_never_answers_is_one_line_within_the_timeout(command, tmp_path,
                                                                      capsys):
    argv = MAP if command == "map" else sweep_args(tmp_path)
    with Endpoint("silent") as ep:
        t0 = time.monotonic()
        code = main(argv + ["--scheduler", ep.address, "--scheduler-timeout", str(TIMEOUT)])
        took = time.monotonic() - t0
        assert ep.accepted >= 1  # the connection was made: the handshake is what waited
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert f"--scheduler {ep.address}: no answer within the --scheduler-timeout of 2 s" in err
    assert "handshake" in err
    assert TIMEOUT * 0.9 < took < TIMEOUT + SLACK, took


@pytest.mark.parametrize("command", ["map", pytest.param("sweep", marks=pytest.mark.slow)])
def test_an_endpoint_that_answers_garbage_is_one_line_at_once(command, tmp_path, capsys):
    argv = MAP if command == "map" else sweep_args(tmp_path)
    with Endpoint("garbage") as ep:
        t0 = time.monotonic()
        code = main(argv + ["--scheduler", ep.address, "--scheduler-timeout", "30"])
        took = time.monotonic() - t0
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "does not speak Dask's protocol" in err
    assert took < SLACK + 2, took  # the answer is wrong at once: no need to wait 30 s


def test_the_library_functions_raise_one_input_error_within_the_timeout(ac, tmp_path):
    import numpy as np

    from spiralctl.maps.recovery import recovery_map
    from spiralctl.sweep.executors import run_sweep
    from spiralctl.sweep.variants import SweepSpec

    with Endpoint("silent") as ep:
        t0 = time.monotonic()
        with pytest.raises(InputError, match="no answer within"):
            recovery_map(ac, 35.0, np.radians([10.0]), np.radians([-5.0]), T=3.0,
                         scheduler=ep.address, connect_timeout=1.0)
        spec = SweepSpec(aircraft=ac, V=(35.0,), phi=(0.2,), gamma=(-0.1,),
                         criterion={"T": 3.0})
        with pytest.raises(InputError, match="no answer within"):
            run_sweep(spec, tmp_path / "s", scheduler=ep.address, connect_timeout=1.0)
        assert time.monotonic() - t0 < 2 * (1.0 + SLACK)


@pytest.mark.parametrize("mode", [pytest.param("silent", marks=pytest.mark.slow), "garbage"])
def test_no_traceback_at_the_interpreters_exit(mode, tmp_path):
    """The command line, a separate interpreter under 500 MB of address space:
    one line on stderr, nothing from a client's finaliser at exit."""
    with Endpoint(mode) as ep:
        t0 = time.monotonic()
        p = subprocess.run([sys.executable, "-m", "spiralctl", *MAP, "--scheduler", ep.address,
                            "--scheduler-timeout", str(TIMEOUT)], capture_output=True,
                           text=True, timeout=60, preexec_fn=_limit)
        took = time.monotonic() - t0
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert p.stderr.startswith("spiralctl: error: map: --scheduler ")
    assert "Traceback" not in p.stderr and "Exception ignored" not in p.stderr
    assert took < 30, took  # the interpreter's start and imports, plus the timeout


def _free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _scheduler(port):
    proc = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                             "127.0.0.1", "--port", str(port), "--no-dashboard"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60 and proc.poll() is None:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return proc
        except OSError:
            time.sleep(0.05)
    proc.kill()
    raise AssertionError(f"no scheduler listens on port {port}")


@pytest.mark.slow
def test_a_scheduler_without_workers_is_one_line_within_the_timeout(capsys):
    port = _free_port()
    sch = _scheduler(port)
    try:
        t0 = time.monotonic()
        code = main(MAP + ["--scheduler", f"tcp://127.0.0.1:{port}", "--scheduler-timeout",
                           str(TIMEOUT)])
        took = time.monotonic() - t0
    finally:
        sch.kill()
        sch.wait()
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "none joined" in err
    assert took < TIMEOUT + SLACK + 1, took


@pytest.mark.slow
def test_a_scheduler_stopped_mid_sweep_is_one_line_within_the_timeout(tmp_path):
    """SIGSTOP: the scheduler's socket stays open and silent (a hung or
    unreachable host), which a closed connection would not show."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    sch = _scheduler(port)
    wk = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr,
                           "--nthreads", "1", "--no-dashboard", "--no-nanny"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = tmp_path / "s"
    try:
        sw = subprocess.Popen([sys.executable, "-m", "spiralctl", "sweep", "--scheduler", addr,
                               "--scheduler-timeout", "3", "--out", str(out), "--no-progress",
                               "--phi", "0:60:5", "--gamma", "-20:0:5", "--chunk-size", "4",
                               "--T", "5"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True, preexec_fn=_limit)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 600 and sw.poll() is None and not (
                (out / "parts").is_dir() and any((out / "parts").glob("part-*.csv"))):
            time.sleep(0.05)
        assert sw.poll() is None, sw.communicate()
        os.kill(sch.pid, signal.SIGSTOP)
        t0 = time.monotonic()
        _o, err = sw.communicate(timeout=60)
        took = time.monotonic() - t0
    finally:
        os.kill(sch.pid, signal.SIGCONT)
        for p in (sch, wk):
            p.kill()
            p.wait()
    assert sw.returncode == 2 and err.count("\n") == 1, err
    assert "the cluster was lost during the sweep" in err and "--resume" in err
    assert took < 3 + 4, took
