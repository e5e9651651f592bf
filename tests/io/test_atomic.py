"""Every file spiralctl writes is whole or as it was (spiralctl.io.output.atomic_file).

A write that fails midway (here a file-size limit, ``RLIMIT_FSIZE`` with SIGXFSZ
ignored, in a child process: the write gets EFBIG as on a full device it gets
ENOSPC) ends with one line naming the file and the reason, the old file intact
and no other file left beside it.
"""

import os
import signal
import stat
import subprocess
import sys
import textwrap

import pytest

from spiralctl.io.output import OutputError, atomic_file, write_atomic, write_text

OLD = b"the old file, intact\n"

# Run in a child: limits the size of any file it writes to LIMIT bytes, then writes.
_CHILD = """
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (@LIMIT@, @LIMIT@))
from spiralctl.errors import SpiralctlError
path = sys.argv[1]
try:
{body}
except SpiralctlError as e:
    print(e, file=sys.stderr)
    sys.exit(2)
"""

WRITERS = {
    "write_text": "    from spiralctl.io.output import write_text\n"
                  "    write_text(path, 'x' * 200000, '--out')",
    "write_atomic": "    from spiralctl.io.output import write_atomic\n"
                    "    write_atomic(path, b'x' * 200000, '--out')",
    "write_columns": "    import numpy as np\n"
                     "    from spiralctl.io.csvfile import write_columns\n"
                     "    write_columns(path, {'a': np.arange(40000.0), 'b': np.ones(40000)})",
    "save_figure": "    import matplotlib; matplotlib.use('Agg')\n"
                       "    from spiralctl.plotting.plotting import save, response_figure\n"
                       "    import matplotlib.pyplot as plt, numpy as np\n"
                       "    fig = plt.figure(figsize=(8, 6)); ax = fig.add_subplot()\n"
                       "    ax.plot(np.random.default_rng(1).normal(size=(2000, 8)))\n"
                       "    save(fig, path)",
}


def _child(body, path, limit):
    code = _CHILD.replace("@LIMIT@", str(limit)).format(body=body)
    return subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                          text=True, timeout=120)


CASES = [("write_text", "out.csv"), ("write_atomic", "out.json"), ("write_columns", "out.csv"),
         ("save_figure", "fig.png"), ("save_figure", "fig.svg"), ("save_figure", "fig.pdf")]


# (the SVG and PDF writers, each a child that imports matplotlib, run with the slow tests)
@pytest.mark.parametrize("writer,name", [
    pytest.param(w, n, id=f"{w}-{n}", marks=[pytest.mark.slow] if n[-3:] in ("svg", "pdf") else [])
    for w, n in CASES])
def test_a_write_that_fails_midway_leaves_the_old_file_intact(writer, name, tmp_path):
    path = tmp_path / name
    path.write_bytes(OLD)
    r = _child(WRITERS[writer], path, 8192)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == f"--{'plot' if writer.startswith('save') else 'out'} {path}: " \
                               "cannot write (File too large, EFBIG)", r.stderr
    assert path.read_bytes() == OLD
    assert sorted(os.listdir(tmp_path)) == [name]  # no partial file beside it
    # and without the limit the same write goes through, whole
    r = _child(WRITERS[writer], path, 1 << 30)
    assert r.returncode == 0, r.stderr
    assert path.stat().st_size > 8192 and sorted(os.listdir(tmp_path)) == [name]


def test_an_error_in_the_writer_leaves_the_old_file_and_nothing_else(tmp_path):
    path = tmp_path / "f.json"
    path.write_bytes(OLD)
    with pytest.raises(ZeroDivisionError):
        with atomic_file(path) as fh:
            fh.write(b"half of it")
            1 / 0
    assert path.read_bytes() == OLD and os.listdir(tmp_path) == ["f.json"]


def test_the_new_file_keeps_the_old_ones_permissions_or_gets_the_umasks(tmp_path):
    old = tmp_path / "old.csv"
    old.write_bytes(OLD)
    os.chmod(old, 0o640)
    write_atomic(old, b"new")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640 and old.read_bytes() == b"new"
    mask = os.umask(0o027)
    try:
        new = write_atomic(tmp_path / "new.csv", b"new")
    finally:
        os.umask(mask)
    assert stat.S_IMODE(new.stat().st_mode) == 0o640  # 0666 less the umask, as open() makes


def test_a_device_named_by_the_user_is_written_in_place():
    assert str(write_text("/dev/null", "x" * 1000, "--csv")) == "/dev/null"
    with pytest.raises(OutputError, match=r"--csv /dev/full: cannot write \(No space left on "
                                          r"device, ENOSPC\)"):
        write_text("/dev/full", "x" * 1000, "--csv")


@pytest.mark.skipif(not hasattr(os, "O_TMPFILE"), reason="no O_TMPFILE on this system")
def test_kill_9_during_a_write_leaves_the_old_file_intact_and_nothing_else(tmp_path):
    """The process dies in the middle of the write: the file keeps its old bytes, and
    the new ones, in a file with no name yet (O_TMPFILE), go with the process."""
    path = tmp_path / "out.csv"
    path.write_bytes(OLD)
    code = textwrap.dedent("""
        import sys, time
        from spiralctl.io.output import atomic_file
        with atomic_file(sys.argv[1]) as fh:
            fh.write(b"y" * 100000); fh.flush()
            print("writing", flush=True)
            time.sleep(60)
    """)
    p = subprocess.Popen([sys.executable, "-c", code, str(path)], stdout=subprocess.PIPE,
                         text=True)
    assert p.stdout.readline().strip() == "writing"
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=30)
    assert path.read_bytes() == OLD
    assert os.listdir(tmp_path) == ["out.csv"]


def test_without_o_tmpfile_a_named_temporary_file_is_used_and_removed(tmp_path,
                                                                       monkeypatch):
    import spiralctl.io.output as output

    monkeypatch.delattr(output.os, "O_TMPFILE", raising=False)
    path = tmp_path / "out.csv"
    path.write_bytes(OLD)
    seen = []
    with pytest.raises(ZeroDivisionError):
        with atomic_file(path) as fh:
            seen = os.listdir(tmp_path)
            1 / 0
    assert len(seen) == 2 and any(n.startswith(".tmp-") for n in seen)
    assert os.listdir(tmp_path) == ["out.csv"] and path.read_bytes() == OLD
    write_atomic(path, b"new")
    assert os.listdir(tmp_path) == ["out.csv"] and path.read_bytes() == b"new"


def test_cli_csv_on_a_file_size_limit_is_one_line_and_keeps_the_old_file(tmp_path):
    path = tmp_path / "r.csv"
    path.write_bytes(OLD)
    body = ("    from spiralctl.cli import main\n"
            "    sys.exit(main(['simulate', '--V', '35', '--phi', '30', '--gamma', '-5', "
            "'--T', '20', '--csv', path]))")
    r = _child(body, path, 4096)
    assert r.returncode == 2
    assert r.stderr == f"spiralctl: error: --csv {path}: cannot write (File too large, " \
                       "EFBIG)\n"
    assert path.read_bytes() == OLD and os.listdir(tmp_path) == ["r.csv"]


def test_a_link_named_by_the_user_is_followed_and_kept(tmp_path):
    real = tmp_path / "real.csv"
    real.write_bytes(OLD)
    os.symlink(real, tmp_path / "link.csv")
    assert write_atomic(tmp_path / "link.csv", b"new") == tmp_path / "link.csv"
    assert (tmp_path / "link.csv").is_symlink() and real.read_bytes() == b"new"
    assert sorted(os.listdir(tmp_path)) == ["link.csv", "real.csv"]


def test_without_follow_a_link_or_fifo_is_replaced_and_what_it_names_untouched(tmp_path):
    victim = tmp_path / "victim"
    victim.write_bytes(OLD)
    os.symlink(victim, tmp_path / "part.csv")
    os.mkfifo(tmp_path / "fifo.csv")
    for name in ("part.csv", "fifo.csv"):
        write_atomic(tmp_path / name, b"new", follow=False)
        assert not (tmp_path / name).is_symlink() and (tmp_path / name).read_bytes() == b"new"
    assert victim.read_bytes() == OLD
