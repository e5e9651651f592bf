"""reproduce on a device that fills up: it stops at the first write that fails, with
one line naming the file and the reason, and leaves no empty or partial file.

The device is a file-size limit (``RLIMIT_FSIZE``, SIGXFSZ ignored) in a child
process: a write past it fails with EFBIG as a write on a full device fails with
ENOSPC. The producers are small stand-ins (a figure, then a table); the second
must never run once the first failed; they need no map kernel (not loaded).
"""

import os
import subprocess
import sys
import textwrap

CHILD = textwrap.dedent("""
    import resource, signal, sys
    from pathlib import Path
    import matplotlib; matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from spiralctl.cli.dispatch import _error
    from spiralctl.errors import SpiralctlError
    from spiralctl.reproduce.reproduce import Producer, reproduce
    from spiralctl.plotting.plotting import save

    def figure(outdir, aircraft):
        fig = plt.figure(figsize=(8, 6))
        fig.add_subplot().plot(np.random.default_rng(0).normal(size=(3000, 6)))
        return [save(fig, outdir / "fig3.png")]

    def table(outdir, aircraft):
        Path(sys.argv[2]).write_text("the second producer ran")
        return []

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    limit = int(sys.argv[3])
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    try:
        reproduce(sys.argv[1], producers=[Producer("fig3", "Figure 3", figure),
                                          Producer("table", "Table", table)], progress=False)
    except SpiralctlError as e:
        sys.exit(_error(str(e)))
""")


def _run(out, marker, limit):
    return subprocess.run([sys.executable, "-c", CHILD, str(out), str(marker), str(limit)],
                          capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, SPIRALCTL_NO_KERNEL="1"))


def test_reproduce_stops_at_the_first_failed_write_with_its_cause(tmp_path):
    out, marker = tmp_path / "paper", tmp_path / "marker"
    r = _run(out, marker, 4096)  # the index's first page fits, the figure does not
    assert r.returncode == 2, r.stderr
    assert r.stderr == f"spiralctl: error: --plot {out / 'fig3.png'}: cannot write (File too " \
                       "large, EFBIG)\n"
    assert not marker.exists()  # stopped there
    assert sorted(os.listdir(out)) == ["index.html"]  # no empty, no partial file
    assert b"is writing this folder" in (out / "index.html").read_bytes()


def test_reproduce_into_a_folder_that_takes_no_file_stops_before_any_work(tmp_path):
    out, marker = tmp_path / "paper", tmp_path / "marker"
    r = _run(out, marker, 100)
    assert r.returncode == 2
    assert r.stderr == f"spiralctl: error: --out {out / 'index.html'}: cannot write (File too " \
                       "large, EFBIG)\n"
    assert not marker.exists() and not out.exists()  # the folder it made, removed


def test_without_the_limit_the_same_run_writes_every_file(tmp_path):
    out, marker = tmp_path / "paper", tmp_path / "marker"
    r = _run(out, marker, 1 << 30)
    assert r.returncode == 0, r.stderr
    assert marker.exists() and sorted(os.listdir(out)) == ["fig3.png", "index.html"]
    assert b"fig3.png" in (out / "index.html").read_bytes()
