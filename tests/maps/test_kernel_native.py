"""The kernel's machine code loaded without numba: the same answers, a verified file."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from spiralctl.maps import _kernel_native as kn
from spiralctl.maps import kernel

pytestmark = [
    pytest.mark.skipif(not kernel.available(), reason="numba not installed"),
    pytest.mark.skipif(sys.platform != "linux", reason="the native loader is for Linux"),
]


def _map_script(out):
    """Maps through every path of the two entries: both criteria, Eq. (21) alone
    (runs stop at t*), speed free, the recovery law (the law's flights)."""
    return f"""
import sys, numpy as np
from spiralctl.law import law
from spiralctl.maps import kernel
from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.maps.recovery import classify_cells
ac = default_aircraft()
V, P, G = (a.ravel() for a in np.meshgrid([35.0], np.radians(np.arange(0, 71, 10)),
                                          np.radians(np.arange(-25, 1, 2.5)), indexing="ij"))
cols = {{}}
for name, kw in (("both", dict(both=True)), ("eq21", dict(both=False)),
                 ("free", dict(both=True, model="speed-free"))):
    t = classify_cells(ac, V, P, G, engine="kernel", **kw)
    for k, c in t.columns(degrees=False).items():
        cols[name + "." + k] = np.asarray(c).astype(str) if np.asarray(c).dtype == object else c
lm = law.law_cells(law.design(ac), ac, V, P, G, engine="kernel")
for k, c in lm.columns(degrees=False).items():
    cols["law." + k] = np.asarray(c).astype(str) if np.asarray(c).dtype == object else c
np.savez({str(out)!r}, **cols)
print(kernel.loader(), "numba" in sys.modules)
"""


@pytest.mark.slow  # (numba's dispatcher compiles the kernel in numba's cache)
def test_native_and_numba_give_the_same_numbers(tmp_path):
    """The same maps in a process that loads the machine code (and never imports
    numba) and in one that runs numba's dispatcher: every column bit for bit."""
    outs = {}
    for how in ("native", "numba"):
        env = dict(os.environ, SPIRALCTL_KERNEL_LOADER=how)
        out = tmp_path / f"{how}.npz"
        r = subprocess.run([sys.executable, "-c", _map_script(out)], env=env,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        outs[how] = (dict(np.load(out, allow_pickle=False)), r.stdout.split())
    assert outs["native"][1] == ["native", "False"]
    assert outs["numba"][1][0] == "numba:" and outs["numba"][1][-1] == "True"
    a, b = outs["native"][0], outs["numba"][0]
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    # the comparison covers every class of the maps and the sustained verdict
    cls = set(a["both.class_sustained"]) | set(a["both.class_eq21"]) | set(a["free.class_eq21"])
    assert {"recovered", "not_recovered", "stall_limited"} <= cls
    assert np.isfinite(a["both.t_star_s"]).sum() > 10
    assert np.isfinite(a["law.t_star_s"]).sum() > 10


def _built():
    """The file of this process's key (built if missing), its path and key."""
    assert kernel.loader() == "native"
    ll = kn._llvm()
    key = kn._key(ll)
    return kn._path(key), key


def test_the_file_is_verified_before_it_is_trusted(tmp_path):
    path, key = _built()
    data = open(path, "rb").read()
    assert kn._read(path, key) is not None
    assert kn._read(path, "0" * 32) is None  # another key: built for something else
    n0 = len(kn._MAGIC)
    cases = {"code": bytearray(data), "header": bytearray(data), "digest": bytearray(data),
             "truncated": data[:-100], "empty": b"", "foreign": b"\x7fELF" + data[4:],
             "oversized": data + b"\0" * (kn._MAX_BYTES + 1)}
    cases["code"][-50] ^= 0xFF  # one bit of machine code
    cases["header"][n0 + 32 + 8 + 20] ^= 0x01  # one bit of the header (offsets, kinds)
    cases["digest"][n0 + 3] ^= 0x01
    for name, blob in cases.items():
        p = tmp_path / name
        p.write_bytes(bytes(blob))
        assert kn._read(str(p), key) is None, name
    fifo = tmp_path / "fifo"  # not a file: refused at once, not waited on
    os.mkfifo(fifo)
    assert kn._read(str(fifo), key) is None
    assert kn._read(str(tmp_path / "absent"), key) is None


def test_a_damaged_file_is_built_again(tmp_path, monkeypatch):
    """load() with a damaged file of its key builds it again (here the build copies
    the good file: a real build compiles the whole kernel, tested by the first load
    of every fresh installation), then links and runs it."""
    path, key = _built()
    good = open(path, "rb").read()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # (not part of the key)
    assert kn._key(kn._llvm()) == key
    bad = kn._path(key)
    assert os.path.dirname(bad) == str(tmp_path)
    damaged = bytearray(good)
    damaged[-50] ^= 0xFF
    with open(bad, "wb") as f:
        f.write(bytes(damaged))
    built = []

    def fake_build(p, k):
        built.append((p, k))
        with open(p, "wb") as f:
            f.write(good)

    monkeypatch.setattr(kn, "build", fake_build)
    nk = kn.load()
    assert built == [(bad, key)] and kn._read(bad, key) is not None
    # the reloaded code runs: the law flown from three trims
    from spiralctl.aircraft.aircraft_file import default_aircraft
    from spiralctl.law import law as lawmod

    ac = default_aircraft()
    lm = lawmod.law_cells(lawmod.design(ac), ac, 35.0, np.radians([20.0, 40.0, 50.0]),
                          np.radians([-5.0, -5.0, -5.0]), engine="kernel")
    assert np.isfinite(lm.cells.t_recovery).all()
    assert nk.call("_fly_range", *_fly_args(0)) == 0


def _fly_args(n):
    return [np.zeros((n, 13)), np.zeros(n), np.zeros((n, 1)), np.zeros((n, kernel.N_LAW)),
            1.0, 0.3, 1e-6, 1e-8, 0.5, -1.0, np.empty((n, kernel.N_RES)), 0, 0,
            np.empty(kernel.WORK)]


def test_the_key_follows_numba_settings_that_change_code(monkeypatch, tmp_path):
    ll = kn._llvm()
    k0 = kn._key(ll)
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")  # threads: the same code
    assert kn._key(ll) == k0
    monkeypatch.setenv("NUMBA_OPT", "0")
    assert kn._key(ll) != k0
    monkeypatch.delenv("NUMBA_OPT")
    monkeypatch.chdir(tmp_path)  # numba reads its configuration file from here
    (tmp_path / ".numba_config.yaml").write_text("boundscheck: 1\n")
    assert kn._key(ll) != k0


def test_calls_refuse_arrays_of_another_layout_and_a_wrong_count():
    _built()
    nk = kernel._load()
    args = _fly_args(2)
    args[0] = np.zeros((13, 2)).T  # not C-contiguous
    with pytest.raises(TypeError, match="C-contiguous float64"):
        nk.call("_fly_range", *args)
    with pytest.raises(TypeError, match="14 arguments expected, got 13"):
        nk.call("_fly_range", *_fly_args(2)[:-1])


def test_the_objects_need_only_the_c_library_and_stubbed_wrapper_helpers():
    path, key = _built()
    header, body = kn._read(path, key)
    assert set(header["entries"]) == {"_classify_range", "_classify_lanes", "_fly_range",
                                      "_trim_range"}
    for name, e in header["entries"].items():
        undefined = set(kn._undefined(body[e["offset"]:e["offset"] + e["size"]]))
        # (the trims need no bank or flight-path angle: no atan2, no asin)
        assert ({"sincos"} if name == "_trim_range" else {"sincos", "atan2", "asin"}) <= undefined
        if name == "_classify_lanes" and kernel.vector_math():  # (glibc's libmvec)
            assert {"_ZGVdN4v_sin", "_ZGVdN4v_cos"} <= undefined
        runtime = {s for s in undefined if s.startswith(("NRT_", "numba_"))}
        assert runtime <= set(header["stubs"])
        assert not any(s.startswith("NRT_MemInfo_alloc") for s in undefined)


def test_numba_runtime_use_outside_the_wrappers_is_refused():
    ir = "\n".join([
        "define i32 @_ZN9spiralctl3fooE(ptr %a) {",
        "  call void @numba_gil_ensure(ptr %a)",
        "}",
        'define ptr @"_ZN7cpython9spiralctl3fooE"(ptr %s) {',
        "  call void @numba_gil_ensure(ptr %s)",
        "}"])
    with pytest.raises(RuntimeError, match="numba_gil_ensure"):
        kn._wrapper_only(ir, ["numba_gil_ensure", "sin"])
    # a use that is not a call (a function pointer passed on) counts too
    stored = ir.replace("call void @numba_gil_ensure(ptr %a)", "store ptr @numba_gil_ensure, ptr %a")
    with pytest.raises(RuntimeError, match="numba_gil_ensure"):
        kn._wrapper_only(stored, ["numba_gil_ensure"])
    wrapper_only = "\n".join(ir.splitlines()[3:])
    assert kn._wrapper_only(wrapper_only, ["numba_gil_ensure", "sin"]) == ["numba_gil_ensure"]


def test_threads_share_a_chunk_with_the_native_code(ac):
    """Two threads through ctypes (which releases the GIL) give one thread's table."""
    from spiralctl.maps.recovery import classify_cells

    V, P, G = np.meshgrid([35.0], np.radians([20.0, 45.0, 60.0]),
                          np.radians(np.arange(-20, 1, 1.0)), indexing="ij")
    cols = []
    for n in (1, 2):
        kernel.set_threads(n)
        try:
            t = classify_cells(ac, V.ravel(), P.ravel(), G.ravel(), engine="kernel")
        finally:
            kernel.set_threads(kernel.cores())
        cols.append(np.stack([t.t_recovery, t.step]))
    assert kernel.loader() == "native"
    np.testing.assert_array_equal(cols[0], cols[1])
    assert not math.isnan(np.nanmax(cols[0][0]))


def test_the_cache_directory_falls_back_to_the_users(monkeypatch, tmp_path):
    """NUMBA_CACHE_DIR first; then the package's __pycache__ if writable; else the
    user's cache directory (a read-only installation)."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert kn.cache_dir() == str(tmp_path)
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert kn.cache_dir().endswith(os.path.join("spiralctl", "maps", "__pycache__"))
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert kn.cache_dir() == os.path.join(str(tmp_path), ".cache", "spiralctl")


def test_a_refused_build_is_not_tried_again_by_every_process(tmp_path, monkeypatch):
    """A build that a check refuses (the code would need numba's run time) leaves a
    note for its key: later loads fall back to numba at once instead of compiling
    the kernel again, each one, for nothing."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    calls = []

    def refusing_build(p, k):
        calls.append(p)
        raise kn.BuildRefused("the kernel's code refers to NRT_MemInfo_alloc_aligned")

    monkeypatch.setattr(kn, "build", refusing_build)
    for _ in range(2):
        with pytest.raises(kn.BuildRefused, match="NRT_MemInfo_alloc_aligned"):
            kn.load()
    assert len(calls) == 1
    assert os.path.isfile(calls[0][:-4] + ".refused")


def test_prefetch_loads_the_kernel_in_the_background():
    """kernel.prefetch() (the CLI map calls it before the trims) loads the kernel on a
    thread of its own; the first call then finds it loaded."""
    code = """
import threading, time
from spiralctl.maps import kernel
assert not kernel._LOADED
kernel.prefetch()
t = [th for th in threading.enumerate() if th.name == "spiralctl-kernel-load"]
assert len(t) == 1
t[0].join(300)
print(kernel._LOADED[0], kernel.loader())
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["native", "native"]
