"""The compiled map kernel: the per-cell elevator search of the maps in machine code.

The recovery maps of Figs. 6-7 of [1]_ (:mod:`spiralctl.maps.recovery`)
integrate a few thousand responses per cell grid, each a few hundred steps.
The kernel is their one engine: it compiles, with numba (a dependency of the
package), the search of the per-case reference
:func:`spiralctl.maps.recovery.recovery` scalar by scalar (the code:
:mod:`spiralctl.maps._kernel_jit`; this module is its interface: inputs,
threads, loading):

* the right-hand side and the outputs of the quaternion model, generated
  from the one sympy model (``spiralctl/model/generated_scalar.py`` and
  ``generated_scalar_free.py``, written by :mod:`spiralctl.model.symbolic`);
* a per-trajectory adaptive Dormand-Prince 5(4) integrator with its events
  (error norm, step control, stall check on the cubic interpolant of alpha,
  the Eq. (21) test on the interpolant of sin(gamma), the height quadrature,
  the sustained criterion's summary);
* the whole per-cell search (travel step, stall-limit search, admissible
  steps, beyond-stall what-if), both criteria at once;

so that one call classifies a chunk of cells, the cells spread over the
machine's cores (threads that run the compiled code without the GIL), four
cells at once on each core (the lane search: their responses in lockstep;
for the constant-speed model their right-hand sides computed together by the
vector units; ``docs/kernel.rst``). The tests cross-check it against the
reference :func:`~spiralctl.maps.recovery.recovery` and against a numpy batch
search of their own (``tests/reference_batch.py``).

Each entry is compiled on its first use on a machine and kept in numba's
own cache (``cache=True``), in a folder of the user's that no one else can
write (:func:`spiralctl.cache_dir.numba_cache`); later processes load it
from there.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. IV, Eq. (21), Figs. 6-7 (full reference: the model reference, section The
   paper).
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

__all__ = ["available", "cache_folder", "classify_chunk", "fly_chunk", "set_threads",
           "solve_trims", "N_OUT"]


from ..codes import N_OUT, N_RES  # noqa: E402 - (the columns of the rows returned)
from ._kernel_build import (LANE_WORK, WORK, compile_lock, cores, lane_layout,  # noqa: E402, F401
                            sources_digest, vector_math)

#: Numbers of the law vector per cell (see :func:`fly_chunk`; the slots are
#: named in :mod:`spiralctl.law.rates`).
from ..law.rates import N_LAW  # noqa: E402
#: Cells of one block, a thread's unit of work, and the longest chain of the
#: neighbour seeding of the stall-limit search (see :func:`classify_chunk`).
BLOCK = 32


def available() -> bool:
    """True where numba is installed (the kernel can run), without importing it."""
    import importlib.util

    return (os.environ.get("SPIRALCTL_NO_KERNEL", "") == ""
            and importlib.util.find_spec("numba") is not None)


_THREADS = [cores()]


def set_threads(n: int) -> int:
    """Use `n` threads (at most the machine's cores); returns the number in use."""
    _THREADS[0] = max(1, min(int(n), cores()))
    return _THREADS[0]


_LOAD_LOCK = threading.Lock()
#: The kernel's compiled module, once imported (numba is imported with it).
_LOADED = []


#: The address space the kernel needs [MB]: numba, llvmlite's LLVM and the compiled
#: code. Under a lower limit (``ulimit -v``) LLVM can fail to map the machine code it
#: makes and abort the process ("LLVM ERROR: Unable to allocate section memory",
#: which no Python code can catch): measured on Linux x86-64, the whole of a map
#: runs under limits of 420 and 500 MB, and aborts or fails at 400 and 440 MB.
ADDRESS_SPACE_MB = 450


def _check_address_space():
    """A ResourceError, before numba is loaded, under an address-space limit below
    :data:`ADDRESS_SPACE_MB`."""
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError, AttributeError):
        return
    if soft != resource.RLIM_INFINITY and soft < ADDRESS_SPACE_MB * 2**20:
        from ..errors import ResourceError

        raise ResourceError(f"out of memory: the map kernel (numba and LLVM) needs an address "
                            f"space of at least {ADDRESS_SPACE_MB} MB, under the address-space "
                            f"limit of {soft / 2**20:.0f} MB (ulimit -v); raise the limit")


def _load():
    """Import the kernel's code once per process (numba's cache folder is
    chosen first, :func:`spiralctl.cache_dir.numba_cache`)."""
    with _LOAD_LOCK:
        if not _LOADED:
            _check_address_space()
            from . import _kernel_jit

            _LOADED.append(_kernel_jit)
    return _LOADED[0]


#: The entries a map of the constant-speed model runs (the trims, its lane search).
MAP_ENTRIES = ("_trim_range", "_classify_lanes")
#: The entries a map of the speed-free model runs (the trims, its lane search: each
#: model's lane search is an entry of its own, so that a map compiles one model).
FREE_MAP_ENTRIES = ("_trim_range", "_classify_lanes_free")
#: Every entry: both models' lane searches, the law's flights too.
ALL_ENTRIES = MAP_ENTRIES + ("_classify_lanes_free", "_fly_range")


def map_entries(speed_free=False):
    """The entries a map of the model runs (MAP_ENTRIES or FREE_MAP_ENTRIES)."""
    return FREE_MAP_ENTRIES if speed_free else MAP_ENTRIES


def prepare(entries=MAP_ENTRIES) -> None:
    """Compile (or load from numba's cache) the kernel's `entries` now, with one
    line on standard error if that takes long (a first compilation)."""
    _load().compile_entries(entries)


def prefetch(entries=MAP_ENTRIES) -> None:
    """Start importing the kernel (numba, llvmlite) and loading its `entries`
    from numba's cache in a background thread, so that it loads while the
    caller trims its cells; the first call then finds it loaded, or waits
    for it. A failure here is left for that call to meet (and report)."""
    if not available():
        return

    def run():
        with contextlib.suppress(Exception):
            prepare(entries)

    threading.Thread(target=run, name="spiralctl-kernel-load", daemon=True).start()


def cache_folder():
    """The folder numba caches the kernel in, or None (compiled in each process)."""
    return _load().CACHE_FOLDER


def _run(name, *args):
    """Run entry `name` of the kernel (``_classify_lanes``, ``_classify_lanes_free``,
    ``_fly_range``, ``_trim_range``) on `args`, compiled (or loaded from
    numba's cache) on its first use in the process (:func:`prepare`)."""
    _load().entry(name)(*args)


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
    _load().entry(name)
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
                   v_ne=math.inf, n_limit=math.inf, neighbours=None):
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
        is then its per-cell parameter vectors, shape (P + 7, n)
        (:func:`spiralctl.models.batch_params`), and a step that meets
        Eq. (21) only by exceeding `v_ne` [m/s] or the load factor `n_limit`
        before t* is refused (classes ``overspeed``, ``overstress``).
    neighbours : array_like of bool, shape (n,), optional
        Cell i continues the chain of cell i - 1 (the same aircraft, speed and
        bank, the next flight-path angle): its stall-limit search starts from
        that cell's limit, a few runs instead of a bisection's ten. The limit
        found is the bisection's wherever the stall is monotone in the pull
        (see ``docs/kernel.rst`` for the cells where it is not). The lanes and
        threads share out the chunk's chains, each chain searched in its order
        by one lane, so the result depends on the chains only, not on the
        number of threads.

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
    out[:, 0] = np.nan
    _run_lanes("_classify_lanes_free" if speed_free else "_classify_lanes", args, seed,
               np.abs(x0[5]))
    if np.isnan(out[:, 0]).any():  # (a run of the machine code that failed, run again
        # by numba, finds the chains taken: its cells would be left unsearched)
        raise RuntimeError("the kernel's lane search left cells unsearched")
    return out


def _run_lanes(name, args, seed, bank):
    """The lane search (entry `name`: ``_classify_lanes``, or
    ``_classify_lanes_free`` speed free) over the seeding chains, on the
    machine's cores: every thread's lanes take the next chain from one list
    as each lane finishes its chain, the costliest first by an estimate (its
    cells times 0.1 + its bank angle [rad]: at steep banks the cells do not
    recover, and proving it flies every step), so that the lanes' last
    chains are short and the lanes and threads finish together. The order
    changes no result: a chain is searched by one lane, in its order."""
    _load().entry(name)
    starts = _chain_starts(seed)
    chains = np.stack([starts, np.append(starts[1:], len(seed))], 1).astype(float)
    cost = (chains[:, 1] - chains[:, 0]) * (0.1 + bank[starts])
    chains = np.ascontiguousarray(chains[np.argsort(-cost, kind="stable")])
    threads = min(_THREADS[0], len(chains))
    nxt = np.zeros(1)
    flat = lane_layout()[5]
    _on_threads([partial(_run, name, *args, chains, nxt, np.zeros(flat),
                         np.zeros(LANE_WORK)) for _ in range(threads)])


def fly_chunk(y0, V, P, C, *, T, alpha_stop, rtol, atol, h_max, phi_level=None):
    """Fly a controller (the recovery law, or the sequenced pilot) from n trims
    with the compiled integrator.

    The closed loop of :func:`spiralctl.law.rates.law_rates` (schedule on
    |phi|, alpha command, LQR gains, travel clipping, servo rate limits,
    anti-windup) or of :func:`spiralctl.law.rates.pilot_rates`, one response
    per cell to T or the stall, engaged at t = 0 or, with a clock, at the
    law vector's ``T_ENGAGE`` (the surfaces held until then).

    Parameters
    ----------
    y0 : ndarray, shape (9 or 10 + N_STATES + CLOCK, n)
        Initial states: quaternion form (V last if speed free), then the
        controller's (the surface positions, the law's alpha-error integral),
        then the clock (0) if it has one.
    V : ndarray, shape (n,)
        Speed [m/s] (unused speed free).
    P : ndarray, shape (P,) or (P, n)
        Parameter vector(s) of the model flown.
    C : ndarray, shape (N_LAW, n)
        The law vector of each cell (:mod:`spiralctl.law.rates`;
        :func:`spiralctl.law.law.law_vectors`), one controller for all.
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
    from ..law import rates

    _check_numbers(rtol, T=T, atol=atol, h_max=h_max)
    y0 = np.asarray(y0, float)
    C = np.asarray(C, float)
    P = np.asarray(P, float)
    n = y0.shape[1] if y0.ndim == 2 else 0
    ok = y0.ndim == 2 and C.shape == (N_LAW, n)
    if ok and n:
        kind, ns, clock = C[rates.CONTROLLER], C[rates.N_STATES], C[rates.CLOCK]
        own = rates.PILOT_STATES if kind[0] == rates.PILOT else rates.LAW_STATES
        ok = (kind[0] in (rates.LAW, rates.PILOT) and clock[0] in (0, 1) and ns[0] == own
              and all(np.all(a == a[0]) for a in (kind, ns, clock))
              and y0.shape[0] - ns[0] - clock[0] in (9, 10))
    if not ok:
        raise InputError(f"fly_chunk: states of shape (9 or 10 + the controller's, n) and law "
                         f"vectors of shape ({N_LAW}, n), one controller for all, expected; "
                         f"got {y0.shape} and {C.shape}")
    if n:
        from ..model import generated_scalar as _generated_scalar, generated_scalar_free as _generated_scalar_free

        free = y0.shape[0] - C[rates.N_STATES, 0] - C[rates.CLOCK, 0] == 10
        need = (_generated_scalar_free if free else _generated_scalar).N_PARAMS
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
