"""The kernel's machine code loaded without numba: the same answers, a verified file."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from spiralctl import _kernel_native as kn
from spiralctl import kernel

pytestmark = [
    pytest.mark.skipif(not kernel.available(), reason="numba not installed"),
    pytest.mark.skipif(sys.platform != "linux", reason="the native loader is for Linux"),
]


def _map_script(out):
    return f"""
import sys, numpy as np
from spiralctl import kernel
from spiralctl.aircraft import default_aircraft
from spiralctl.recovery import classify_cells
V, P, G = np.meshgrid([35.0], np.radians(np.arange(0, 71, 10)),
                      np.radians(np.arange(-25, 1, 2.5)), indexing="ij")
t = classify_cells(default_aircraft(), V.ravel(), P.ravel(), G.ravel(), engine="kernel",
                   both=True)
np.save({str(out)!r}, np.stack([t.t_recovery, t.height_lost, t.step, t.alpha_max]))
print(kernel.loader(), "numba" in sys.modules)
"""


def test_native_and_numba_give_the_same_numbers(tmp_path):
    """One map, in a process that loads the machine code (and never imports numba)
    and in one that runs numba's dispatcher: every number bit for bit."""
    outs = {}
    for how in ("native", "numba"):
        env = dict(os.environ, SPIRALCTL_KERNEL_LOADER=how)
        out = tmp_path / f"{how}.npy"
        r = subprocess.run([sys.executable, "-c", _map_script(out)], env=env,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        outs[how] = (np.load(out), r.stdout.split())
    assert outs["native"][1] == ["native", "False"]
    assert outs["numba"][1][0] == "numba:" and outs["numba"][1][-1] == "True"
    np.testing.assert_array_equal(outs["native"][0], outs["numba"][0])
    assert np.isfinite(outs["native"][0][0]).sum() > 10  # recovered cells compared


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
    cases = {"flipped": bytearray(data), "truncated": data[:-100], "empty": b"",
             "foreign": b"\x7fELF" + data[4:], "oversized": data + b"\0" * (kn._MAX_BYTES + 1)}
    cases["flipped"][-50] ^= 0xFF  # one bit of machine code: the digest differs
    for name, blob in cases.items():
        p = tmp_path / name
        p.write_bytes(bytes(blob))
        assert kn._read(str(p), key) is None, name
    fifo = tmp_path / "fifo"  # not a file: refused at once, not waited on
    os.mkfifo(fifo)
    assert kn._read(str(fifo), key) is None
    assert kn._read(str(tmp_path / "absent"), key) is None


def test_a_damaged_file_is_built_again(tmp_path, monkeypatch):
    """load() with a damaged file in its cache directory writes a good one and runs."""
    path, key = _built()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    key2 = kn._key(kn._llvm())  # NUMBA_CACHE_DIR is part of the key
    bad = kn._path(key2)
    data = bytearray(open(path, "rb").read())
    data[-50] ^= 0xFF
    with open(bad, "wb") as f:
        f.write(bytes(data))
    nk = kn.load()
    assert nk is not None and kn._read(bad, key2) is not None
    # and the reloaded code runs: one response of the law's integrator, none of work
    out = np.empty((0, kernel.N_RES))
    args = [np.zeros((0, 13)), np.zeros(0), np.zeros((0, 1)), np.zeros((0, kernel.N_LAW)),
            1.0, 0.3, 1e-6, 1e-8, 0.5, -1.0, out, 0, 0, np.empty(kernel.WORK)]
    assert nk.call("_fly_range", *args) == 0


def test_the_key_follows_numba_settings(monkeypatch):
    ll = kn._llvm()
    k0 = kn._key(ll)
    monkeypatch.setenv("NUMBA_OPT", "0")
    assert kn._key(ll) != k0


def test_calls_refuse_arrays_of_another_layout():
    _built()
    nk = kernel._load()
    X = np.zeros((13, 2)).T  # not C-contiguous
    args = [X, np.zeros(2), np.zeros((2, 1)), np.zeros((2, kernel.N_LAW)), 1.0, 0.3, 1e-6,
            1e-8, 0.5, -1.0, np.empty((2, kernel.N_RES)), 0, 0, np.empty(kernel.WORK)]
    with pytest.raises(TypeError, match="C-contiguous float64"):
        nk.call("_fly_range", *args)


def test_the_objects_need_only_the_c_library_and_stubbed_wrapper_helpers():
    path, key = _built()
    header, body = kn._read(path, key)
    for e in header["entries"].values():
        undefined = set(kn._undefined(body[e["offset"]:e["offset"] + e["size"]]))
        assert {"sincos", "atan2", "asin"} <= undefined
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
    wrapper_only = "\n".join(ir.splitlines()[3:])
    assert kn._wrapper_only(wrapper_only, ["numba_gil_ensure", "sin"]) == ["numba_gil_ensure"]


def test_threads_share_a_chunk_with_the_native_code(ac):
    """Two threads through ctypes (which releases the GIL) give one thread's table."""
    from spiralctl.recovery import classify_cells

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
