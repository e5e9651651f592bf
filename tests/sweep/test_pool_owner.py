"""A sweep's process pool does not outlive the sweep, however the sweep ends."""

import os
import signal
import subprocess
import sys
import time

import pytest


def _session(sid):
    """The live processes of session `sid` (the sweep and everything it started)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                if os.getsid(int(d)) == sid:
                    out.append(int(d))
            except OSError:
                pass
    return out


@pytest.mark.slow  # (a pool of two workers started and killed, about 10 s)
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_a_sweep_ends_its_workers_and_fork_server(tmp_path):
    """``kill -9`` of ``sweep --workers 2``: its workers, their fork server and the
    resource tracker end within seconds (each worker watches the sweep's process)."""
    p = subprocess.Popen([sys.executable, "-m", "spiralctl", "sweep", "--monte-carlo", "40",
                          "--phi", "0:70:2", "--gamma", "-25:0:1", "--workers", "2", "--out",
                          str(tmp_path / "s"), "--no-progress"], start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sid = os.getsid(p.pid)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 120 and len(_session(sid)) < 5:  # sweep, tracker,
            time.sleep(0.2)  # fork server, two workers
        assert len(_session(sid)) >= 5, "the pool did not start"
        time.sleep(1.0)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        t1 = time.monotonic()
        while time.monotonic() - t1 < 10 and _session(sid):
            time.sleep(0.2)
        assert _session(sid) == []
    finally:
        for pid in _session(sid):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
