"""The map kernel's build: what its compiled code is made from and with.

The digest of its sources (the name of its numba cache folder), the lock
held while an entry compiles, the C library's vector mathematics it links,
and the layout of its work arrays. :mod:`spiralctl.maps.kernel` (the
interface) and :mod:`spiralctl.maps._kernel_jit` (the code) both use it.
"""

from __future__ import annotations

import contextlib
import os
import threading

#: The files whose code the kernel compiles (the key of its cache folder), from
#: the package's folder.
SOURCES = ("maps/kernel.py", "maps/_kernel_jit.py", "maps/_kernel_build.py", "codes.py",
           "model/generated_scalar.py", "model/generated_scalar_free.py", "law/rates.py")


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def sources_digest() -> str:
    """A digest of the kernel's sources: its numba cache folder's name
    (numba checks only the file of each function it loads, not the
    generated model the integrator inlines)."""
    import hashlib

    from importlib.metadata import version

    h = hashlib.sha256()
    # (numba and llvmlite make the code: another version, another folder)
    h.update(f"{version('numba')} {version('llvmlite')}\0".encode())
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for name in SOURCES:
        with open(os.path.join(here, name), "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]


@contextlib.contextmanager
def compile_lock(cache, name="kernel", on_wait=None, wait_notice=2.0):
    """Hold the lock file of entry `name` in the private cache folder `cache`
    (None: no lock) while numba compiles or loads that entry.

    Two processes that compile the same function at once race on numba's
    cache files (numba issues 4807 and 10128: numba writes an entry's index
    before its data), as the pool workers of a sweep on a fresh install or
    the workers of a parallel test run would: the first process compiles the
    entry; the others wait, then load it from the cache. One lock per entry,
    so that a process that needs the map's entries does not wait for another
    that compiles the law's. The lock lives in the cache folder, which is
    private (:mod:`spiralctl.cache_dir`), so no other user can hold it.
    Within a process the lock is re-entrant. `on_wait` is called if another
    process holds the lock and this one has waited `wait_notice` s for it."""
    with _LOCK_HELD:
        if name in _HELD or cache is None:
            yield
            return
        _HELD.add(name)
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX: no lock
            fcntl = None
        try:
            with open(_lock_path(cache, name), "a") as f:
                if fcntl is not None:
                    try:
                        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        # (said only if the wait is long: a load from the cache
                        # holds the lock for well under a second)
                        timer = threading.Timer(wait_notice, on_wait) if on_wait else None
                        if timer is not None:
                            timer.daemon = True
                            timer.start()
                        try:
                            fcntl.flock(f, fcntl.LOCK_EX)
                        finally:
                            if timer is not None:
                                timer.cancel()
                yield
        finally:
            _HELD.discard(name)


def _lock_path(cache, name):
    """The lock file of entry `name` in the cache folder `cache`."""
    return os.path.join(cache, f"spiralctl-compile-{name}.lock")


def compiling_elsewhere(cache, name) -> bool:
    """Whether another process holds entry `name`'s lock file in `cache` now (it
    compiles or loads the entry; :func:`compile_lock`)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on POSIX: no lock
        return False
    path = _lock_path(cache, name)
    if name in _HELD or not os.path.exists(path):
        return False
    try:
        with open(path, "a") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
            fcntl.flock(f, fcntl.LOCK_UN)
    except OSError:
        return False
    return False


#: A lock of this process's threads, and the entries whose file lock this process holds.
_LOCK_HELD = threading.RLock()
_HELD = set()


#: Shape of a thread's work array of the integrator and the trims (the kernel
#: allocates nothing itself; see spiralctl.maps._kernel_jit.integrate and _trim_one
#: for its rows).
WORK = (16, 17)
#: Shape of a thread's scalars of the lane search (see
#: spiralctl.maps._kernel_jit._classify_lanes): per lane, rows of 17.
LANE_WORK = (4, 16, 17)


_VECTOR_MATH = []


def vector_math() -> str:
    """The C library's vector mathematics (glibc's libmvec) where the lane search
    calls it for its sines and cosines, four lanes a call (loaded into the
    process, its symbols global, on the first call): its name, or "" where it
    is not used (not Linux on x86-64, a processor without AVX2 and FMA, no
    libmvec, or ``SPIRALCTL_NO_LIBMVEC`` set). Its results are within a few
    units in the last place of the scalar functions'."""
    if not _VECTOR_MATH:
        _VECTOR_MATH.append(_find_vector_math())
    return _VECTOR_MATH[0]


def _find_vector_math() -> str:
    import ctypes
    import platform
    import sys

    if (os.environ.get("SPIRALCTL_NO_LIBMVEC", "") or sys.platform != "linux"
            or platform.machine() != "x86_64"):
        return ""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((ln.split(":", 1)[1].split() for ln in f if ln.startswith("flags")),
                         [])
    except OSError:
        return ""
    if not {"avx2", "fma"} <= set(flags):
        return ""
    try:
        lib = ctypes.CDLL("libmvec.so.1", mode=ctypes.RTLD_GLOBAL)
        lib._ZGVdN4v_sin, lib._ZGVdN4v_cos  # noqa: B018 - present, or AttributeError
    except (OSError, AttributeError):
        return ""
    return "libmvec.so.1 (" + (os.confstr("CS_GNU_LIBC_VERSION") or "glibc") + ")"


def lane_layout():
    """Offsets in the lanes' flat work array (see spiralctl.maps._kernel_jit): the
    state at the step's start (9 rows), the stages (63), the step (9: each
    lane's repeated per state), the error terms (9), the error norm and its
    power (3, then the speed-free model's speed: 10); and its length."""
    from ..model import generated_scalar as gs

    L = gs.LANES
    if L != LANE_WORK[0]:  # pragma: no cover - a regenerated model of other lanes
        raise RuntimeError("spiralctl.maps._kernel_build.LANE_WORK does not match the generated lanes")
    y = gs.LANE_ROWS * L
    if gs.LANE_K * L != y + 9 * L:  # pragma: no cover - (the stages' rows)
        raise RuntimeError("spiralctl.maps._kernel_build.lane_layout does not match the generated lanes")
    return y, y + 9 * L, y + 72 * L, y + 81 * L, y + 90 * L, y + 103 * L
