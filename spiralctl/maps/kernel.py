"""The compiled map kernel: the per-cell elevator search of the maps in machine code.

The recovery maps of Figs. 6-7 of [1]_ (:mod:`spiralctl.recovery`) integrate
a few thousand responses per cell grid, each a few hundred steps. The numpy
batch engine (:func:`spiralctl.simulate.integrate_batch`) pays numpy's
per-call overhead on every step; the kernel compiles, with numba, the same
computation scalar by scalar (the code: :mod:`spiralctl._kernel_jit`; this
module is its interface: inputs, threads, loading):

* the right-hand side and the outputs of the quaternion model, generated
  from the one sympy model (``spiralctl/_generated_scalar.py``, written by
  :mod:`spiralctl.symbolic`);
* the per-trajectory adaptive Dormand-Prince 5(4) integrator with its
  events, the same algorithm as :func:`~spiralctl.simulate.integrate_batch`
  (error norm, step control, stall check on the cubic interpolant of alpha,
  the Eq. (21) test on the interpolant of sin(gamma), the height quadrature,
  the sustained criterion's summary);
* the whole per-cell search of :func:`spiralctl.recovery.classify_cells`
  (travel step, stall-limit search, admissible steps, beyond-stall
  what-if), both criteria at once;

so that one call classifies a chunk of cells, the cells spread over the
machine's cores (threads that run the compiled code without the GIL), four
cells at once on each core for the constant-speed model (the lane search:
their responses in lockstep, their right-hand sides computed together by
the vector units; ``docs/kernel.rst``). Both
engines are kept and tested to give the same classes cell for cell
(``tests/test_kernel.py``); the kernel is the default where numba imports,
the numpy engine the fallback and the cross-check.

Compilation happens on the first call on a machine (about 40 s) and is
cached on disk by numba next to this module (or in ``NUMBA_CACHE_DIR``); the
machine code of the kernel's entries is also kept in one verified file
that later processes load without importing numba
(:mod:`spiralctl._kernel_native`), in about 50 ms instead of about a second.

References
----------
.. [1] Seed paper, Sec. IV, Eq. (21), Figs. 6-7.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

__all__ = ["available", "classify_chunk", "fly_chunk", "loader", "set_threads", "solve_trims",
           "N_OUT"]


#: Codes of the integration status (as :data:`spiralctl.simulate.BATCH_STATUS`).
_RUN, _DONE, _STALL, _FAIL, _REC = range(5)
#: Class codes (as :data:`spiralctl.recovery.CLASSES`).
_REC_C, _NOT_C, _STALL_LIM_C, _INFEAS_C, _FAULT_C, _OVERSPEED_C, _OVERSTRESS_C = range(7)
#: Columns of the per-cell result row (see :func:`classify_chunk`).
N_OUT = 21
#: Length of the summary of one response (see ``integrate``).
N_RES = 17
#: Numbers of the recovery law per cell (see :func:`fly_chunk`).
N_LAW = 33
#: Cells of one block, a thread's unit of work, and the longest chain of the
#: neighbour seeding of the stall-limit search (see :func:`classify_chunk`).
BLOCK = 32


def available() -> bool:
    """True where numba is installed (the kernel can run), without importing it."""
    import importlib.util

    return (os.environ.get("SPIRALCTL_NO_KERNEL", "") == ""
            and importlib.util.find_spec("numba") is not None)


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


_THREADS = [cores()]


def set_threads(n: int) -> int:
    """Use `n` threads (at most the machine's cores); returns the number in use."""
    _THREADS[0] = max(1, min(int(n), cores()))
    return _THREADS[0]


@contextlib.contextmanager
def _compile_lock(name: str = "numba"):
    """Hold a lock file while numba compiles or loads its cache (`name`
    ``numba``), or while the kernel's machine-code file is built (``native``).

    Two processes that compile the same function at once race on numba's
    cache files, and one of them can load a half-written entry and crash
    (numba issues 4807 and 10128): the pool workers of a sweep on a fresh
    install, or the workers of a parallel test run. The first process
    compiles; the others wait, then load the cache. Within a process the lock
    is re-entrant. The two locks are apart: the native build compiles without
    numba's cache, so it may run while another process fills that cache."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on POSIX: no lock
        yield
        return
    with _LOCK_HELD[name]:
        if _HELD[name]:  # this process holds the file lock already
            yield
            return
        _HELD[name] = True
        try:
            with _file_lock(fcntl, name):
                yield
        finally:
            _HELD[name] = False


#: Per lock: a lock of this process's threads, and whether the file lock is held.
_LOCK_HELD = {"numba": threading.RLock(), "native": threading.RLock()}
_HELD = {"numba": False, "native": False}
_LOAD_LOCK = threading.Lock()


@contextlib.contextmanager
def _file_lock(fcntl, name):
    path = os.path.join(tempfile.gettempdir(), f"spiralctl-{name}-{os.getuid()}.lock")
    try:
        f = open(path, "a")
    except OSError:  # pragma: no cover - an unwritable temporary directory
        yield
        return
    with f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


#: Shape of a thread's work array (the kernel allocates nothing itself; see
#: spiralctl._kernel_jit.classify_one for its rows).
WORK = (16, 17)
#: Shape of a thread's scalars of the lane search (see
#: spiralctl._kernel_jit._classify_lanes): per lane, rows of 17.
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
    """Offsets in the lanes' flat work array (see spiralctl._kernel_jit): the
    state at the step's start (9 rows), the stages (63), the step (9: each
    lane's repeated per state), the error terms (9), the error norm and its
    power (3); and its length."""
    from ..model import generated_scalar as gs

    L = gs.LANES
    if L != LANE_WORK[0]:  # pragma: no cover - a regenerated model of other lanes
        raise RuntimeError("spiralctl.kernel.LANE_WORK does not match the generated lanes")
    y = gs.LANE_ROWS * L
    if gs.LANE_K * L != y + 9 * L:  # pragma: no cover - (rhs_lanes_k<s> write the stages)
        raise RuntimeError("spiralctl.kernel.lane_layout does not match the generated lanes")
    return y, y + 9 * L, y + 72 * L, y + 81 * L, y + 90 * L, y + 93 * L


#: The loaded kernel: [how it was loaded, the native kernel or None, why not native].
_LOADED = []


def _load():
    """Load the kernel once per process: its machine code without numba
    (:mod:`spiralctl._kernel_native`, built on the first call on a machine),
    or through numba's dispatcher where that cannot be used (another platform)
    or ``SPIRALCTL_KERNEL_LOADER=numba`` asks for it. Both run the same code."""
    with _LOAD_LOCK:
        if not _LOADED:
            _load_now()
    return _LOADED[1]


def _load_now():
    native, why = None, "SPIRALCTL_KERNEL_LOADER=numba"
    if os.environ.get("SPIRALCTL_KERNEL_LOADER", "") != "numba":
        from . import _kernel_native

        try:
            native = _kernel_native.load()
            why = "not supported here" if native is None else ""
        except Exception as e:  # noqa: BLE001 - any failure of the fast path: numba's
            why = f"{type(e).__name__}: {e}"
    if native is None:
        from . import _kernel_jit

        _kernel_jit.compile_kernel()
    _LOADED[:] = ["native" if native else "numba", native, why]


def prefetch() -> None:
    """Start loading the kernel in a background thread, so that it loads while
    the caller trims its cells (llvmlite's library is a large file to map);
    the first call then finds it loaded, or waits for it. A failure here is
    left for that call to meet (and report, or fall back)."""
    if _LOADED or not available():
        return

    def run():
        with contextlib.suppress(Exception):
            _load()

    threading.Thread(target=run, name="spiralctl-kernel-load", daemon=True).start()


def loader() -> str:
    """How this process runs the kernel: ``native`` (machine code loaded
    without numba) or ``numba: <why>``."""
    _load()
    return _LOADED[0] if _LOADED[1] else f"numba: {_LOADED[2]}"


def _run(name, *args):
    """Run entry `name` of the kernel (``_classify_range``, ``_fly_range``,
    ``_trim_range``) on `args`, the last a work array of shape WORK. A
    failure of the machine code (a status word that is not 0: the code
    raised, which it is written not to) is run again by numba, which raises
    the error itself."""
    native = _load()
    if native is not None and native.call(name, *args) == 0:
        return
    from . import _kernel_jit

    _kernel_jit.compile_kernel()
    getattr(_kernel_jit, name)(*args)


def _on_threads(jobs):
    """Run the callables `jobs` on up to the threads in use (set_threads), handed
    out in turn; in this thread if one is used."""
    threads = min(_THREADS[0], len(jobs))
    if threads <= 1:
        for job in jobs:
            job()
        return
    with ThreadPoolExecutor(threads) as pool:
        for f in [pool.submit(job) for job in jobs]:
            f.result()


def _run_blocks(name, args, blocks):
    """Entry `name` over the (lo, hi) blocks, on the machine's cores."""
    _load()
    # Blocks handed out in turn: the cost of a cell varies tenfold (a stall-limit
    # search against an early t*), so the cores stay busy.
    _on_threads([partial(_run, name, *args, lo, hi, np.empty(WORK)) for lo, hi in blocks])


def _per_cell(P, n):
    """A parameter vector (shared, shape (P,)) or vectors (P, n) as n rows, one per cell."""
    return np.broadcast_to(P[:, None] if P.ndim == 1 else P, (P.shape[0], n)).T


def _arg(a):
    """`a` as the kernel takes it: float64, C-contiguous, writeable (a copy if not)."""
    return np.require(a, np.float64, ("C", "W"))


def _check_numbers(rtol, **positive):
    """rtol finite and >= 0, every other number finite and > 0 (a one-line InputError)."""
    from ..errors import InputError

    for nm, v in positive.items():
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{nm} must be a finite number > 0, got {v}")
    if not (math.isfinite(rtol) and rtol >= 0):
        raise InputError(f"rtol must be a finite number >= 0, got {rtol}")


def classify_chunk(x0, u0, V, P, gamma0, *, T, alpha_stall, alpha_none, dT, step_tol,
                   step_spacing, rtol, atol, phi_level, sustained=True, speed_free=False,
                   v_ne=math.inf, n_limit=math.inf, neighbours=None, lanes=None):
    """Classify trimmed cells with the compiled search (both criteria).

    Parameters
    ----------
    x0 : ndarray, shape (7, n)
        Trim states, Euler form [rad, rad/s].
    u0 : ndarray, shape (3, n)
        Trim controls [rad].
    V, gamma0, dT : ndarray, shape (n,)
        Speed [m/s], trim flight-path angle [rad], travel step [rad].
    P : ndarray, shape (P,) or (P, n)
        Parameter vector(s).
    T, alpha_stall, alpha_none, step_tol, step_spacing, rtol, atol, phi_level : float
        As :func:`spiralctl.recovery.classify_cells` (``alpha_none``: the
        stall of the beyond-stall what-if).
    sustained : bool
        Also search for the sustained verdict (else its class is -1, and the
        runs below the stall limit stop at t*).
    speed_free : bool
        Fly the speed-free model (:data:`spiralctl.models.SPEED_FREE`): `P`
        is then its per-cell parameter vectors, shape (P + 6, n)
        (:func:`spiralctl.models.batch_params`), and a step that meets
        Eq. (21) only by exceeding `v_ne` [m/s] or the load factor `n_limit`
        before t* is refused (classes ``overspeed``, ``overstress``).
    neighbours : array_like of bool, shape (n,), optional
        Cell i continues the chain of cell i - 1 (the same aircraft, speed and
        bank, the next flight-path angle): its stall-limit search starts from
        that cell's limit, a few runs instead of a bisection's ten. The limit
        found is the bisection's wherever the stall is monotone in the pull
        (see ``docs/kernel.rst`` for the cells where it is not). The threads
        share the chunk's chains (the cell-by-cell search, in blocks that
        never cut a chain), so the result depends on the chains only, not on
        the number of threads.
    lanes : bool, optional
        Search four cells at once, their runs in lockstep, so that the vector
        units compute their right-hand sides together (the default for the
        constant-speed model; the speed-free model is searched cell by
        cell). The same search: the same classes and steps, t* and the heights
        within round-off (``docs/kernel.rst``).

    Returns
    -------
    ndarray, shape (n, N_OUT)
        Per cell: classes (Eq. 21, sustained) as codes of
        :data:`spiralctl.recovery.CLASSES`, the stall-limit step, a fault
        flag, the right-hand-side calls, then for each criterion the step,
        t*, gamma min, height lost to t*, height lost over the run, peak
        alpha, peak load factor and peak speed (of the run).
    """
    from ..model import numeric as model

    _check_numbers(rtol, T=T, step_tol=step_tol, step_spacing=step_spacing, atol=atol)
    x0 = np.asarray(x0, float).reshape(7, -1)
    n = x0.shape[1]
    X9 = model.quaternion_state(x0)
    if speed_free:
        X9 = np.concatenate([X9, np.broadcast_to(np.asarray(V, float), (n,))[None]])
    P = np.asarray(P, float)
    from ..model import generated_scalar as _generated_scalar, generated_scalar_free as _generated_scalar_free
    from ..errors import InputError

    if lanes is None:
        lanes = not speed_free
    if lanes and speed_free:
        raise InputError("classify_chunk: the lane search flies the constant-speed model only")
    need = (_generated_scalar_free if speed_free else _generated_scalar).N_PARAMS
    if P.ndim not in (1, 2) or P.shape[0] != need or (P.ndim == 2 and P.shape[1] != n):
        raise InputError(f"classify_chunk: {need} parameters per cell for this model, got an "
                         f"array of shape {P.shape}")
    dT = np.broadcast_to(np.asarray(dT, float), (n,))
    if not np.all(np.isfinite(dT)):
        raise InputError("classify_chunk: the travel steps dT must be finite numbers")
    if n and np.max(np.abs(dT)) / step_tol > 2.0**40:
        # (the stall-limit search's grid dT j / N, N a power of two: its indices
        # are kept as float64 by the lane search, exact to 2^53)
        raise InputError(f"classify_chunk: step_tol {step_tol:g} is too fine for travel steps "
                         f"of {np.max(np.abs(dT)):g} rad (at most 2^40 grid steps)")
    P2 = _per_cell(P, n)
    out = np.empty((n, N_OUT))
    if not n:
        return out
    seed = np.zeros(n)
    if neighbours is not None:
        seed[:] = np.asarray(neighbours, bool)
    # Every array C-contiguous and writeable: a read-only view (a broadcast)
    # is another type to numba, and would compile the kernel a second time.
    args = (_arg(X9.T), _arg(np.asarray(u0, float).reshape(3, n).T),
            _arg(np.broadcast_to(np.asarray(V, float), (n,))), _arg(P2), _arg(gamma0),
            float(T), float(alpha_stall), float(alpha_none), _arg(dT), float(step_tol),
            float(step_spacing), float(rtol), float(atol), float(phi_level), bool(sustained),
            float(v_ne), float(n_limit), seed, out)
    if lanes:
        out[:, 0] = np.nan
        _run_lanes(args, seed, np.abs(x0[5]))
        if np.isnan(out[:, 0]).any():  # (a run of the machine code that failed, run again
            # by numba, finds the chains taken: its cells would be left unsearched)
            raise RuntimeError("the kernel's lane search left cells unsearched")
    else:
        _run_blocks("_classify_range", args, _blocks(seed))
    return out


def _run_lanes(args, seed, bank):
    """The lane search (``_classify_lanes``) over the seeding chains, on the
    machine's cores: every thread's lanes take the next chain from one list
    as each lane finishes its chain, the costliest first by an estimate (its
    cells times 0.1 + its bank angle [rad]: at steep banks the cells do not
    recover, and proving it flies every step), so that the lanes' last
    chains are short and the lanes and threads finish together. The order
    changes no result: a chain is searched by one lane, in its order."""
    _load()
    starts = _chain_starts(seed)
    chains = np.stack([starts, np.append(starts[1:], len(seed))], 1).astype(float)
    cost = (chains[:, 1] - chains[:, 0]) * (0.1 + bank[starts])
    chains = np.ascontiguousarray(chains[np.argsort(-cost, kind="stable")])
    threads = min(_THREADS[0], len(chains))
    nxt = np.zeros(1)
    flat = lane_layout()[5]
    _on_threads([partial(_run, "_classify_lanes", *args, chains, nxt, np.zeros(flat),
                         np.zeros(LANE_WORK)) for _ in range(threads)])


def fly_chunk(y0, V, P, C, *, T, alpha_stop, rtol, atol, h_max, phi_level=None):
    """Fly the recovery law from n trims with the compiled integrator.

    The closed loop of :class:`spiralctl.law.LawBatchController` (schedule on
    |phi|, alpha command, LQR gains, travel clipping, servo rate limits,
    anti-windup), one response per cell to T or the stall, as
    :func:`spiralctl.simulate.integrate_batch` with that controller.

    Parameters
    ----------
    y0 : ndarray, shape (9 or 10 + 4 or 5, n)
        Initial states: quaternion form (V last if speed free), then the servo
        positions, the alpha-error integral (and the clock of a law engaged
        late).
    V : ndarray, shape (n,)
        Speed [m/s] (unused speed free).
    P : ndarray, shape (P,) or (P, n)
        Parameter vector(s) of the model flown.
    C : ndarray, shape (N_LAW, n)
        The law's numbers per cell (:func:`spiralctl.law.kernel_constants`).
    T, alpha_stop, rtol, atol, h_max : float
        Horizon [s], stall [rad], tolerances, largest step [s].
    phi_level : float, optional
        Record the first time |phi| < phi_level [rad] (else NaN).

    Returns
    -------
    ndarray, shape (n, N_RES)
        The summary of each response (see ``integrate``).
    """
    from ..errors import InputError

    _check_numbers(rtol, T=T, atol=atol, h_max=h_max)
    y0 = np.asarray(y0, float)
    C = np.asarray(C, float)
    P = np.asarray(P, float)
    n = y0.shape[1] if y0.ndim == 2 else 0
    nc = C[31, 0] if C.shape == (N_LAW, n) and n else 4
    if y0.ndim != 2 or C.shape != (N_LAW, n) or (n and (
            nc not in (4, 5) or np.any(C[31] != nc) or y0.shape[0] - nc not in (9, 10))):
        raise InputError(f"fly_chunk: states of shape (9 or 10 + 4 or 5, n) and law numbers "
                         f"of shape ({N_LAW}, n), one controller for all, expected; got "
                         f"{y0.shape} and {C.shape}")
    if n:
        from ..model import generated_scalar as _generated_scalar, generated_scalar_free as _generated_scalar_free

        need = (_generated_scalar_free if y0.shape[0] - nc == 10
                else _generated_scalar).N_PARAMS
        if P.ndim not in (1, 2) or P.shape[0] != need or (P.ndim == 2 and P.shape[1] != n):
            raise InputError(f"fly_chunk: {need} parameters per cell for this model, got an "
                             f"array of shape {P.shape}")
    P2 = _per_cell(P, n)
    out = np.empty((n, N_RES))
    if not n:
        return out
    args = (_arg(y0.T), _arg(np.broadcast_to(np.asarray(V, float), (n,))),
            _arg(P2), _arg(C.T), float(T), float(alpha_stop), float(rtol),
            float(atol), float(h_max), -1.0 if phi_level is None else float(phi_level), out)
    _run_blocks("_fly_range", args, [(lo, min(n, lo + BLOCK)) for lo in range(0, n, BLOCK)])
    return out


#: Trims of one block of :func:`solve_trims` (a few microseconds each).
TRIM_BLOCK = 512


def solve_trims(z0, phi, gamma, V, P, *, tol, max_iter=40):
    """Solve n gliding-turn trims with the compiled damped Newton method.

    The algorithm of :func:`spiralctl.trim.solve_trim` (the same equations,
    step and line search) cell by cell in machine code, on the machine's
    cores, without holding the interpreter while a map's cells are trimmed.
    The solutions agree with numpy's to round-off wherever the two converge
    to the same root (tests/test_kernel.py compares them); in a cell where
    Newton wanders far before it converges, round-off can send them to
    different roots (see :func:`spiralctl.recovery.trim_cells`).

    Parameters
    ----------
    z0 : ndarray, shape (7, n)
        Starting points (:func:`spiralctl.trim.initial_guess`).
    phi, gamma, V : ndarray, shape (n,)
        Bank [rad], flight-path angle [rad], speed [m/s].
    P : ndarray, shape (P,) or (P, n)
        Parameter vector(s) of the constant-speed model.
    tol : float
        Max abs residual to reach.
    max_iter : int
        Newton iterations at most.

    Returns
    -------
    z : ndarray, shape (7, n)
        alpha, beta, theta, psi_dot, delta_e, delta_a, delta_r.
    residual : ndarray, shape (n,)
        Max abs residual (NaN where it is not a number).
    """
    from ..model import generated_scalar as _generated_scalar
    from ..errors import InputError

    z0 = np.asarray(z0, float)
    P = np.asarray(P, float)
    n = z0.shape[1] if z0.ndim == 2 else -1
    need = _generated_scalar.N_PARAMS
    if (z0.ndim != 2 or z0.shape[0] != 7 or P.ndim not in (1, 2) or P.shape[0] != need
            or (P.ndim == 2 and P.shape[1] != n)):
        raise InputError(f"solve_trims: starting points of shape (7, n) and {need} "
                         f"parameters (per cell or shared) expected; got {z0.shape} and "
                         f"{P.shape}")
    cond = [np.asarray(a, float) for a in (phi, gamma, V)]
    if any(a.ndim > 1 or a.size not in (1, n) for a in cond):
        raise InputError(f"solve_trims: phi, gamma and V of {n} values each (or one) "
                         f"expected; got {', '.join(str(a.size) for a in cond)}")
    if not (isinstance(tol, (int, float, np.integer, np.floating)) and math.isfinite(tol)
            and tol > 0):
        raise InputError(f"tol must be a finite number > 0, got {tol!r}")
    if not (isinstance(max_iter, (int, np.integer)) and 0 <= max_iter <= 10**6):
        raise InputError(f"max_iter must be an integer in [0, 1e6], got {max_iter!r}")
    Z = np.array(z0.T, float, order="C")
    res = np.empty(n)
    if n:
        P2 = _per_cell(P, n)
        args = tuple(_arg(np.broadcast_to(a.ravel(), (n,))) for a in cond)
        _run_blocks("_trim_range", (Z,) + args + (_arg(P2), float(tol), int(max_iter), res),
                    [(lo, min(n, lo + TRIM_BLOCK)) for lo in range(0, n, TRIM_BLOCK)])
    return Z.T.copy(), res


def _chain_starts(seed):
    """The first cell of each seeding chain: 0 and every cell without `seed`."""
    starts = np.flatnonzero(np.asarray(seed) <= 0)
    if not starts.size or starts[0] != 0:
        starts = np.concatenate([[0], starts])
    return starts


def _blocks(seed) -> list:
    """(lo, hi) ranges of about BLOCK cells that begin where a seeding chain
    begins (a cell without `seed`), so that no chain is cut."""
    n = len(seed)
    starts = _chain_starts(seed)
    out, lo = [], 0
    for s in starts[1:]:
        if s - lo >= BLOCK:
            out.append((lo, int(s)))
            lo = int(s)
    out.append((lo, n))
    return out
