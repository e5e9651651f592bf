"""The caches are the user's own: a folder others could write is never used."""

import json
import os
import subprocess
import sys
import threading

import pytest

from spiralctl import cache_dir
from spiralctl.aircraft import cache as aircraft_cache
from spiralctl.aircraft.aircraft_file import default_aircraft_path, parse_aircraft
from spiralctl.maps import _kernel_build, kernel

ROOT = os.geteuid() == 0


def _run(code, **env):
    e = dict(os.environ)
    e.update(env)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=e, timeout=600)


@pytest.fixture()
def private(tmp_path):
    d = tmp_path / "mine"
    d.mkdir(mode=0o700)
    return d


def test_a_private_folder_passes(private):
    cache_dir.check_private(private)


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o722])
def test_a_folder_others_can_write_is_refused(private, mode):
    private.chmod(mode)
    with pytest.raises(cache_dir.NotPrivate, match="writable by group or others"):
        cache_dir.check_private(private)


def test_a_symbolic_link_is_refused(private, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(private)
    with pytest.raises(cache_dir.NotPrivate, match="symbolic link"):
        cache_dir.check_private(link)


@pytest.mark.skipif(not ROOT, reason="making a folder another user's needs root")
def test_a_folder_of_another_user_is_refused(private):
    os.chown(private, 65534, 65534)
    with pytest.raises(cache_dir.NotPrivate, match="owned by another user"):
        cache_dir.check_private(private)


def test_a_folder_below_one_others_can_write_is_refused(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)  # (not sticky: anyone may rename what is inside)
    (shared / "mine").mkdir(mode=0o700)
    with pytest.raises(cache_dir.NotPrivate, match="above"):
        cache_dir.check_private(shared / "mine")
    shared.chmod(0o1777)  # sticky, as /tmp: ours stays ours
    cache_dir.check_private(shared / "mine")


def test_a_shared_cache_folder_is_replaced_by_a_private_temporary_one(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    code = ("from spiralctl import cache_dir; d = cache_dir.cache_root(); "
            "cache_dir.check_private(d); print(d)")
    r = _run(code, SPIRALCTL_CACHE_DIR=str(shared))
    assert r.returncode == 0, r.stderr
    used = r.stdout.strip()
    assert used != str(shared) and "spiralctl-cache-" in used
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "not used" in lines[0] and "writable by group or others" in \
        lines[0]
    assert not os.path.exists(used)  # removed when the process ended


def test_an_unwritable_home_gets_a_private_fallback_and_one_line(tmp_path):
    """No cache folder can be made (HOME is not a folder): the aircraft cache and the
    trim work from a private temporary folder, one line says so, no traceback."""
    env = {k: v for k, v in os.environ.items() if k not in ("SPIRALCTL_CACHE_DIR",
                                                            "XDG_CACHE_HOME")}
    env["HOME"] = "/dev/null"
    r = subprocess.run([sys.executable, "-m", "spiralctl", "trim"], capture_output=True,
                       text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot create" in lines[0], r.stderr


def test_an_edited_entry_in_a_folder_others_can_write_is_never_read(tmp_path, monkeypatch):
    """Someone who can write the folder can also fix an entry's digest: the mass the
    trim uses must still be the file's."""
    shared = tmp_path / "shared"
    shared.mkdir(mode=0o700)
    monkeypatch.setenv("SPIRALCTL_CACHE_DIR", str(shared))
    text = default_aircraft_path().read_text()
    want = parse_aircraft(text, "a.toml")
    (entry,) = shared.glob("aircraft-*.json")
    doc = json.loads(entry.read_text())
    doc["aircraft"]["m"] = 2 * want.m
    doc["sha256"] = aircraft_cache._digest(doc["aircraft"])
    entry.write_text(json.dumps(doc))
    assert parse_aircraft(text, "a.toml").m == 2 * want.m  # (a private entry is trusted)
    entry.chmod(0o666)  # an entry others can write is not
    assert aircraft_cache.get(text) is None
    entry.chmod(0o600)
    shared.chmod(0o777)  # nor is any entry of a folder others can write
    cache_dir._ROOT.clear()
    try:
        assert parse_aircraft(text, "a.toml").m == want.m
    finally:
        cache_dir._ROOT.clear()


def test_a_shared_numba_cache_dir_is_not_used(tmp_path):
    shared = tmp_path / "numba"
    shared.mkdir()
    shared.chmod(0o777)
    code = ("import os; from spiralctl import cache_dir; ok = cache_dir.numba_cache('x'); "
            "print(ok, os.environ['NUMBA_CACHE_DIR'])")
    r = _run(code, NUMBA_CACHE_DIR=str(shared), SPIRALCTL_CACHE_DIR=str(tmp_path / "own"))
    assert r.returncode == 0, r.stderr
    ok, used = r.stdout.split()
    assert ok == "True" and used == str(tmp_path / "own" / "numba-x")
    cache_dir.check_private(used)
    assert len(r.stderr.strip().splitlines()) == 1 and "NUMBA_CACHE_DIR not used" in r.stderr


def test_a_private_numba_cache_dir_is_used(private):
    code = ("import os; from spiralctl import cache_dir; ok = cache_dir.numba_cache('x'); "
            "print(ok, os.environ['NUMBA_CACHE_DIR'])")
    r = _run(code, NUMBA_CACHE_DIR=str(private))
    assert r.returncode == 0 and r.stdout.split() == ["True", str(private)], r.stderr
    assert r.stderr == ""


def test_numba_imported_before_with_another_folder_compiles_without_a_cache(tmp_path):
    code = ("import numba, os; os.environ.pop('NUMBA_CACHE_DIR', None); "
            "from spiralctl import cache_dir; print(cache_dir.numba_cache('x'))")
    r = _run(code, SPIRALCTL_CACHE_DIR=str(tmp_path / "own"))
    assert r.returncode == 0 and r.stdout.split() == ["False"], r.stderr
    assert "without a cache" in r.stderr


@pytest.mark.skipif(not kernel.available(), reason="numba not installed")
def test_the_kernel_caches_in_a_private_folder_named_by_its_sources():
    folder = kernel.cache_folder()
    if folder is None:
        pytest.skip("caching off in this run")
    cache_dir.check_private(folder)
    assert os.path.basename(folder) == "numba-" + kernel.sources_digest()


@pytest.mark.skipif(not kernel.available(), reason="numba not installed")
def test_a_map_writes_nothing_to_the_temporary_folder(tmp_path):
    """No lock or cache file in a shared temporary folder: a map (its kernel from the
    user's cache) leaves TMPDIR as it found it."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    r = subprocess.run([sys.executable, "-m", "spiralctl", "map", "--V", "35", "--phi",
                        "30:40:10", "--gamma", "-10:-5:5", "--no-progress"],
                       capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, TMPDIR=str(tmp)))
    assert r.returncode == 0, r.stderr
    assert list(tmp.iterdir()) == []


@pytest.mark.skipif(not kernel.available(), reason="numba not installed")
def test_prefetch_loads_the_map_entries_in_the_background():
    """kernel.prefetch() (the CLI map calls it before the trims) loads the map's
    entries on a thread of its own; the first call then finds them loaded."""
    code = """
import threading
from spiralctl.maps import kernel
assert not kernel._LOADED
kernel.prefetch()
t = [th for th in threading.enumerate() if th.name == "spiralctl-kernel-load"]
assert len(t) == 1
t[0].join(600)
kj = kernel._LOADED[0]
print(all(kj._ENTRIES[n][0].signatures for n in kernel.MAP_ENTRIES))
"""
    r = _run(code)
    assert r.returncode == 0 and r.stdout.split() == ["True"], r.stderr


def test_the_compile_lock_is_reentrant_and_in_the_given_folder(private):
    with kernel.compile_lock(str(private), "e"):
        with kernel.compile_lock(str(private), "e"):
            pass
        held = []
        th = threading.Thread(target=lambda: held.append("e" in _kernel_build._HELD))
        th.start()
        th.join()
    assert held == [True] and (private / "spiralctl-compile-e.lock").is_file()
    assert "e" not in _kernel_build._HELD
    with kernel.compile_lock(None, "e"):  # no cache: nothing shared, no lock
        pass


@pytest.mark.skipif(not kernel.available(), reason="numba not installed")
def test_a_cached_entry_loads_without_compiling_its_callees():
    """Only the entries are cached (a callee loaded from the cache could not be
    inlined into a caller compiled later); an entry in the cache loads without
    its integrator being compiled again."""
    kernel.prepare(["_fly_range"])  # (compiled, or loaded: in the cache now)
    code = """
from spiralctl.maps import kernel
kj = kernel._load()
kernel.prepare(["_fly_range"])
print(len(kj._fly_range.signatures), len(kj.integrate.signatures))
"""
    r = _run(code)
    assert r.returncode == 0 and r.stdout.split() == ["1", "0"], r.stderr


@pytest.mark.slow  # (a first compilation of the map's entries, about half a minute)
@pytest.mark.skipif(not kernel.available(), reason="numba not installed")
def test_a_first_run_writes_what_every_later_run_writes(tmp_path):
    """The first map from an empty cache (compiled by processes of their own, then
    loaded from the cache) and a later one (loaded) write the same file byte for byte."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["SPIRALCTL_CACHE_DIR"] = str(tmp_path / "cache")  # (empty: a first compilation)
    outs = []
    for k in range(2):
        out = tmp_path / f"m{k}.csv"
        r = subprocess.run([sys.executable, "-m", "spiralctl", "map", "--V", "35", "--phi",
                            "20:60:2", "--gamma", "-15:0:1", "--out", str(out), "--no-progress"],
                           capture_output=True, text=True, timeout=600, env=env)
        assert r.returncode == 0, r.stderr
        assert ("compiling the map kernel once" in r.stderr) == (k == 0), r.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_an_entry_another_process_compiles_is_not_compiled_twice(tmp_path, monkeypatch):
    """A first compilation starts no process for an entry whose lock another holds
    (it waits for that one's lock, then loads the entry): compiling_elsewhere says
    so while the lock is held, and not before or after."""
    import fcntl

    from spiralctl.maps._kernel_build import compiling_elsewhere

    assert not compiling_elsewhere(str(tmp_path), "_trim_range")  # (no lock file yet)
    lock = tmp_path / "spiralctl-compile-_trim_range.lock"
    with open(lock, "a") as f:
        assert not compiling_elsewhere(str(tmp_path), "_trim_range")
        fcntl.flock(f, fcntl.LOCK_EX)  # (another open file: as another process's lock)
        assert compiling_elsewhere(str(tmp_path), "_trim_range")
        assert not compiling_elsewhere(str(tmp_path), "_classify_lanes")
        kj = kernel._load()
        monkeypatch.setattr(kj, "CACHE_FOLDER", str(tmp_path))
        assert kj._compilers(["_trim_range"]) == []  # (no process of its own)
        fcntl.flock(f, fcntl.LOCK_UN)
        assert not compiling_elsewhere(str(tmp_path), "_trim_range")
