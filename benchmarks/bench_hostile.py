"""Hostile inputs: each must end with exit code 2 and one line on stderr, within 5 s
and 500 MB (the bounds of the hardening work). Prints, per input, the exit code,
the stderr line count, the wall time and the peak resident memory of the
process, and their ratios to the bounds (a ratio > 1 fails).

    python benchmarks/bench_hostile.py           # every case
    python benchmarks/bench_hostile.py files     # the files' cases alone
    python benchmarks/bench_hostile.py waits     # the waits' and horizons' cases alone

The waits' and horizons' cases (a Dask scheduler that never answers or answers
garbage, horizons, memory limits, long values, thrust terms) are those of
``bench_hostile_waits.py``, run here too; the Python API's hostile arguments are
``bench_api_hostile.py``'s.

Uses every row of tests/catalogue.py plus the sweep-store damage of
tests/sweep/test_store.py run through the command line (there a one-line warning and
exit code 0 after recomputing is the expected outcome), then the files' cases
(:data:`FILE_CASES`): files that are not regular files, too large or nested too deep,
a store whose ``parts`` leads outside it, writes that fail midway. Each of these runs
with a 5 s timeout and a 500 MB address-space limit (``RLIMIT_AS``, set in the child
before it starts), a failing write with a file-size limit (``RLIMIT_FSIZE``, SIGXFSZ
ignored: the write gets EFBIG as on a full device it gets ENOSPC), and reproduce once
on a full 64 kB tmpfs (when this user may mount one). Per case: exit code, seconds,
peak memory, whether the error is one line, whether a file was lost (a protected file
changed, or a file appeared in a protected folder).
"""

import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from catalogue import ROWS, prepare  # noqa: E402

T_MAX, MB_MAX = 5.0, 500.0


def run(argv):
    """(exit code, stderr, seconds, peak RSS [MB]) of ``python -m spiralctl argv``."""
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "spiralctl", *argv], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    err = p.stderr.read()
    _pid, status, ru = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, err.decode(errors="replace"), dt, ru.ru_maxrss / 1024


def run_limited(cmd, fsize=None, env=None):
    """(exit code, stderr, seconds, peak RSS [MB]) of `cmd` (a python command line),
    under RLIMIT_AS = 500 MB (and RLIMIT_FSIZE = `fsize`), killed after 5 s (code None)."""
    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (int(MB_MAX) << 20, int(MB_MAX) << 20))
        if fsize is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        p = subprocess.Popen([sys.executable, *cmd], stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL, stderr=err, preexec_fn=limits,
                             env=env, start_new_session=True)
        code = None
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                code = os.waitstatus_to_exitcode(status)
                break
            if time.perf_counter() - t0 > T_MAX:
                os.killpg(p.pid, signal.SIGKILL)
                _pid, _status, ru = os.wait4(p.pid, 0)
                break
            time.sleep(0.01)
        p.returncode = code
        dt = time.perf_counter() - t0
        err.seek(0)
        text = err.read().decode(errors="replace")
    return code, text, dt, ru.ru_maxrss / 1024


#: The store's calls through the API: one line on stderr and code 2 for an error.
_API = """
import sys
from spiralctl.errors import SpiralctlError
try:
    if sys.argv[1] == "fdm":
        from spiralctl.jsbsim.fdm import FDM
        FDM("big", root=sys.argv[2])
    else:
        from spiralctl.sweep import store
        getattr(store, sys.argv[1])(sys.argv[2])
except SpiralctlError as e:
    print(f"spiralctl: error: {e}", file=sys.stderr)
    sys.exit(2)
"""

_SWEEP = ["sweep", "--phi", "20:40:20", "--gamma", "-10:0:10", "--T", "3", "--chunk-size", "2",
          "--no-progress"]


def _replace(path, make):
    if path.is_symlink() or path.exists():
        path.unlink()
    make(path)


def _newlines(path, n):
    with open(path, "wb") as fh:
        for _ in range(n >> 20):
            fh.write(b"\n" * (1 << 20))


def _store_case(what, damage, how="resume"):
    """A case on a copy of the base store: `damage(store, tmp)` -> protected paths."""
    def case(tmp, base):
        s = tmp / "s"
        shutil.copytree(base, s, symlinks=True)
        extra = damage(s, tmp)
        protected = [s / "parts"] + (extra if isinstance(extra, list) else [])
        cmd = (["-m", "spiralctl", *_SWEEP, "--out", str(s), "--resume"] if how == "resume"
               else ["-c", _API, how, str(s)])
        return cmd, protected, None
    return what, case


def _write_case(what, argv, name, fsize, old=True):
    """A write under a file-size limit: `argv` of ``python``, ``{file}`` the target
    (an old file there unless `old` is False); its folder protected."""
    def case(tmp, base):
        target = tmp / "w" / name
        target.parent.mkdir()
        if old:
            target.write_bytes(b"the old file\n")
        return [a.replace("{file}", str(target)) for a in argv], [target.parent], fsize
    return what, case


#: A figure saved by spiralctl's writer (matplotlib's Figure alone: no pyplot to import).
_FIGURE = """
import sys
import numpy as np
from matplotlib.figure import Figure
from spiralctl.errors import SpiralctlError
from spiralctl.io.output import save_figure
fig = Figure(figsize=(8, 6))
fig.add_subplot().plot(np.random.default_rng(0).normal(size=(3000, 6)))
try:
    save_figure(fig, sys.argv[1], "--plot")
except SpiralctlError as e:
    print(f"spiralctl: error: {e}", file=sys.stderr)
    sys.exit(2)
"""


def _xml_case(what, make):
    def case(tmp, base):
        import jsbsim

        root = Path(jsbsim.get_default_root_dir())
        (tmp / "aircraft" / "big").mkdir(parents=True)
        for d in ("engine", "systems"):
            os.symlink(root / d, tmp / d)
        make(tmp / "aircraft" / "big" / "big.xml")
        return ["-c", _API, "fdm", str(tmp)], [tmp / "aircraft"], None
    return what, case


def _victim(s, tmp):
    v = tmp / "victim"
    v.mkdir()
    (v / "part-000001.csv").write_bytes(b"not the store's\n")
    shutil.rmtree(s / "parts")
    os.symlink(v, s / "parts")
    return [v]


def _dev(s, tmp):
    shutil.rmtree(s / "parts")
    os.symlink("/dev", s / "parts")
    return [Path("/dev")]


J, M = "manifest.parts.jsonl", "manifest.json"
FILE_CASES = [
    _store_case("journal -> /dev/zero, sweep --resume",
                lambda s, t: _replace(s / J, lambda p: os.symlink("/dev/zero", p))),
    _store_case("journal a FIFO, sweep --resume", lambda s, t: _replace(s / J, os.mkfifo)),
    _store_case("journal a FIFO, store.load", lambda s, t: _replace(s / J, os.mkfifo), "load"),
    _store_case("journal a FIFO, store.verify", lambda s, t: _replace(s / J, os.mkfifo),
                "verify"),
    _store_case("manifest a FIFO, sweep --resume", lambda s, t: _replace(s / M, os.mkfifo)),
    _store_case("manifest a FIFO, store.load", lambda s, t: _replace(s / M, os.mkfifo), "load"),
    _store_case("manifest a FIFO, store.verify", lambda s, t: _replace(s / M, os.mkfifo),
                "verify"),
    _store_case("journal of 300 MB of newlines, --resume",
                lambda s, t: _newlines(s / J, 300 << 20)),
    _store_case("manifest of 63 MB, sweep --resume",
                lambda s, t: (s / M).write_bytes(b" " * (63 << 20))),
    _store_case("manifest of 100000 '[', sweep --resume",
                lambda s, t: (s / M).write_bytes(b"[" * 100000)),
    _store_case("manifest of 100000 '[', store.load",
                lambda s, t: (s / M).write_bytes(b"[" * 100000), "load"),
    _store_case("parts -> another folder, sweep --resume", _victim),
    _store_case("parts -> /dev, sweep --resume", _dev),
    _store_case("a part -> /dev/zero, store.load", lambda s, t: _replace(
        s / "parts" / "part-000001.csv", lambda p: os.symlink("/dev/zero", p)), "load"),
    _xml_case("JSBSim aircraft file of 100 MB", lambda p: open(p, "wb").truncate(100 << 20)),
    _xml_case("JSBSim aircraft file a FIFO", os.mkfifo),
    _write_case("simulate --csv, file-size limit 4 kB",
                ["-m", "spiralctl", "simulate", "--T", "5", "--csv", "{file}"], "r.csv", 4096),
    *[_write_case(f"figure {ext.upper()}, file-size limit 16 kB", ["-c", _FIGURE, "{file}"],
                  f"fig.{ext}", 16384) for ext in ("png", "svg", "pdf")],
    _write_case("reproduce --out, file-size limit 100 B",
                ["-m", "spiralctl", "reproduce", "--out", "{file}", "--quiet"], "paper", 100,
                old=False),
]


def _snapshot(paths):
    snap = {}
    for top in paths:
        items = [top] + (sorted(top.rglob("*")) if top.is_dir() and not top.is_symlink() and
                         str(top) != "/dev" else [])
        if str(top) == "/dev":
            items = sorted(top.iterdir())
        for p in items:
            try:
                if p.is_symlink():
                    snap[p] = ("link", os.readlink(p))
                elif p.is_file() and str(top) != "/dev":
                    snap[p] = ("file", p.read_bytes())
                else:
                    snap[p] = ("other", None)
            except OSError:
                snap[p] = ("unreadable", None)
    return snap


def _full_tmpfs_case(tmp):
    """reproduce --out on a full 64 kB tmpfs: None when this user cannot mount one."""
    mnt = tmp / "full"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        return None
    try:
        fd = os.open(mnt / "fill", os.O_WRONLY | os.O_CREAT)
        try:
            while os.write(fd, b"\0" * 4096):
                pass
        except OSError:  # full
            pass
        finally:
            os.close(fd)
        before = _snapshot([mnt])
        res = run_limited(["-m", "spiralctl", "reproduce", "--out", str(mnt / "paper"),
                           "--quiet"])
        after = _snapshot([mnt])
        # lost: the file there changed, or a file (empty, partial) was left in the folder
        lost = after.get(mnt / "fill") != before[mnt / "fill"] or any(
            p.parent == mnt / "paper" for p in after)
        return res, lost
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def files_main():
    """The files' cases; the number that failed."""
    bad = 0
    print(f"{'files: case':<48} {'code':>4} {'s':>6} {'MB':>6} {'1 line':>6} {'lost':>5}")
    with tempfile.TemporaryDirectory() as top:
        base = Path(top) / "base"
        code, err, _dt, _mb = run(_SWEEP + ["--out", str(base)])
        if code != 0:
            print(f"cannot make the base store: {err.strip()}")
            return 1
        rows = []
        for what, case in FILE_CASES:
            tmp = Path(tempfile.mkdtemp(dir=top))
            cmd, protected, fsize = case(tmp, base)
            before = _snapshot(protected)
            res = run_limited(cmd, fsize)
            lost = _snapshot(protected) != before
            rows.append((what, res, lost))
        tmp = Path(tempfile.mkdtemp(dir=top))
        full = _full_tmpfs_case(tmp)
        if full is None:
            print("(reproduce on a full tmpfs: skipped, this user cannot mount a tmpfs)")
        else:
            rows.append(("reproduce --out on a full 64 kB tmpfs", *full))
    for what, (code, err, dt, mb), lost in rows:
        one = err.strip() != "" and "\n" not in err.strip()
        ok = code == 2 and one and dt <= T_MAX and mb <= MB_MAX and not lost
        bad += not ok
        shown = "killed" if code is None else code
        print(f"{what[:48]:<48} {shown:>4} {dt:6.2f} {mb:6.0f} {'yes' if one else 'NO':>6} "
              f"{'YES' if lost else 'no':>5}{'' if ok else '  FAIL'}")
        print(f"    {err.strip().splitlines()[-1][:150] if err.strip() else '(no message)'}")
    print(f"{len(rows)} files' cases: {bad} failed")
    return bad


def main():
    worst_t = worst_m = 0.0
    bad = 0
    print(f"{'input':<48} {'code':>4} {'lines':>5} {'s':>6} {'MB':>6} {'t/5s':>5} {'MB/500':>6}")
    for what, argv, edit, _exp in ROWS:
        with tempfile.TemporaryDirectory() as tmp:
            f = prepare(edit, tmp)
            args = [a.replace("{file}", str(f)).replace("{tmp}", tmp) for a in argv]
            code, err, dt, mb = run(args)
        lines = err.strip().count("\n") + 1 if err.strip() else 0
        ok = code == 2 and lines == 1 and dt <= T_MAX and mb <= MB_MAX
        bad += not ok
        worst_t, worst_m = max(worst_t, dt), max(worst_m, mb)
        print(f"{what[:48]:<48} {code:>4} {lines:>5} {dt:6.2f} {mb:6.0f} {dt / T_MAX:5.2f} "
              f"{mb / MB_MAX:6.2f}{'' if ok else '  FAIL'}")
    # The sweep store: damage a part, resume through the command line.
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s"
        base = ["sweep", "--phi", "20:40:20", "--gamma", "-10:0:10", "--T", "3", "--chunk-size",
                "2", "--no-progress", "--out", str(out)]
        run(base)
        ref = {p.name: p.read_bytes() for p in (out / "parts").glob("part-*.csv")}
        for what, damage in (("sweep part truncated, --resume", lambda p: p.write_bytes(
                p.read_bytes()[:100])), ("sweep part deleted, --resume", lambda p: p.unlink())):
            damage(out / "parts" / "part-000001.csv")
            code, err, dt, mb = run(base + ["--resume"])
            same = {p.name: p.read_bytes() for p in (out / "parts").glob("part-*.csv")} == ref
            ok = code == 0 and same and dt <= T_MAX and mb <= MB_MAX
            bad += not ok
            verdict = "recomputed, same bytes" if same else "DIFFERENT"
            print(f"{what:<48} {code:>4} {err.count(chr(10)):>5} {dt:6.2f} {mb:6.0f} "
                  f"{dt / T_MAX:5.2f} {mb / MB_MAX:6.2f}  {verdict}{'' if ok else '  FAIL'}")
        shutil.rmtree(out, ignore_errors=True)
    print(f"{len(ROWS) + 2} inputs: worst time {worst_t:.2f} s ({worst_t / T_MAX:.2f} of 5 s), "
          f"worst peak memory {worst_m:.0f} MB ({worst_m / MB_MAX:.2f} of 500 MB); {bad} failed")
    bad += files_main()
    bad += waits_main()
    return 1 if bad else 0


def waits_main():
    """The cases of bench_hostile_waits.py (its count of failures: 0 or 1)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_hostile_waits

    return bench_hostile_waits.main()


if __name__ == "__main__":
    groups = {"files": files_main, "waits": waits_main}
    sys.exit(1 if groups.get(sys.argv[1] if sys.argv[1:] else "", main)() else 0)
