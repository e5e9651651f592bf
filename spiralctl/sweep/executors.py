"""Running a sweep (:func:`run_sweep`): in-process, on a local process pool or on
a Dask cluster, each finished chunk written to the store as it arrives.
"""

from __future__ import annotations

import numbers
import os
from pathlib import Path
from typing import Callable, Iterator

from ..errors import InputError
from ..io.output import escape
from .cluster import cancel, close, completed, connect, lost_cluster, result, scatter, shorten
from .store import manifest_doc, part_path, prepare, read_entries, write_manifest, write_part
from .variants import SweepSpec, chunk_rows

__all__ = [
    "run_sweep",
]


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int = 0,
              scheduler: str | None = None, resume: bool = False,
              progress: Callable[[int], None] | None = None,
              connect_timeout: float = 10.0) -> dict:
    """Run (or resume) a sweep, writing one part file per finished chunk.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory (created; must be new or empty unless `resume`).
    workers : int
        0: in-process; N >= 1: a local pool of N processes.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); overrides `workers`.
    resume : bool
        Continue the sweep already in `out` (same definition).
    progress : callable, optional
        Called with a number of cells: first, once the output is ready, those
        already done (0 unless resuming), then those of each chunk as it
        finishes.
    connect_timeout : float
        Seconds to wait for the Dask scheduler [s].

    Returns
    -------
    dict
        ``chunks_total``, ``chunks_run``, ``chunks_skipped``, ``n_cells``, ``out``.
    """
    from ..validate import instance, positive

    instance(spec, "spec", SweepSpec)
    if not isinstance(out, (str, os.PathLike)):
        raise InputError(f"out must be a folder (a str or a Path), got {type(out).__name__}")
    if "\0" in str(out):
        raise InputError("out must not contain a NUL character")
    if scheduler is not None and not isinstance(scheduler, str):
        raise InputError(f"scheduler must be an address such as 'tcp://host:8786' or None, "
                         f"got {type(scheduler).__name__}")
    if not isinstance(resume, bool):
        raise InputError(f"resume must be True or False, got {resume!r}")
    if progress is not None and not callable(progress):
        raise InputError(f"progress must be a function or None, got {type(progress).__name__}")
    positive(connect_timeout, "connect_timeout", unit="s")
    out = Path(out)
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 0:
        raise InputError(f"--workers must be an integer >= 1, got {workers}")
    from ..validate import check_size

    check_size(workers, "workers", "--workers: processes")
    client = connect(scheduler, connect_timeout) if scheduler is not None else None
    try:
        todo = prepare(spec, out, resume)
        done = spec.n_cells - sum(len(spec.chunk_cells(k)) for k in todo)
        if progress:
            progress(done)  # also 0: the sweep has started
        if client is not None:
            results = _run_dask(client, spec, todo)
        elif workers:
            results = _run_pool(spec, todo, int(workers))
        else:
            results = ((k, chunk_rows(spec, k)) for k in todo)
        for k, rows in results:
            write_part(out, k, rows)
            if progress:
                progress(len(rows))
        if todo:  # fold the journal into the manifest
            man = spec.manifest()
            names = {part_path(out, k).name for k in range(spec.n_chunks)}
            old = manifest_doc(out)
            entries = {n: e for n, e in read_entries(out, old, spec.n_chunks).items()
                       if n in names}
            write_manifest(out, man, entries)
    finally:
        if client is not None:
            close(client)
    return {"chunks_total": spec.n_chunks, "chunks_run": len(todo),
            "chunks_skipped": spec.n_chunks - len(todo), "n_cells": spec.n_cells,
            "out": str(out)}


_WORKER_SPEC = None


def _pool_init(spec, owner=None):
    global _WORKER_SPEC
    _WORKER_SPEC = spec
    from ..maps import kernel

    kernel.set_threads(1)  # one process per core: no threads on top
    if owner is not None:
        _end_with(owner)


def _end_with(pid: int) -> None:
    """End this process when process `pid` (the sweep's) ends, however it ends
    (``kill -9`` included): a daemon thread waits on the process (a pidfd where
    the platform has one, else a poll of its pid every half second) and then
    exits at once. The pool's workers are children of its fork server, not of
    the sweep, so the sweep's end alone would leave them running."""
    import threading

    def wait_pidfd(fd):
        import select

        select.select([fd], [], [])
        os._exit(1)

    def poll():
        import time

        while True:
            time.sleep(0.5)
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:  # (alive, another user's: cannot be ours)
                continue

    try:
        target, args = wait_pidfd, (os.pidfd_open(pid),)
    except (AttributeError, OSError):  # (no pidfd here, or the process already gone)
        target, args = poll, ()
    threading.Thread(target=target, args=args, name="spiralctl-owner-watch",
                     daemon=True).start()


def _pool_chunk(k):
    return k, chunk_rows(_WORKER_SPEC, k)


def _run_pool(spec, todo, workers) -> Iterator:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    import multiprocessing

    # The spec goes to each worker once (initializer), not with every chunk. The
    # workers are started by a fork server: forking a process whose compiled map
    # kernel already runs OpenMP threads is unsafe.
    # Each worker ends when this process ends (_end_with), even killed.
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_pool_init,
                               initargs=(spec, os.getpid()),
                               mp_context=multiprocessing.get_context("forkserver"))
    try:
        futs = [pool.submit(_pool_chunk, k) for k in todo]
        for f in as_completed(futs):
            yield f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_chunk(spec, k):
    from ..maps import kernel

    kernel.set_threads(1)  # the cluster's parallelism is its workers
    return k, chunk_rows(spec, k)


def _run_dask(client, spec, todo) -> Iterator:
    if not todo:
        return
    tag = spec.manifest()["sha256"][:16]
    # One copy of the definition on every worker; the tasks refer to it. A worker
    # that dies takes its running chunk with it and the scheduler runs that
    # chunk again elsewhere (the task is pure); retries also re-run a chunk
    # that raised.
    [spec_f] = scatter(client, [spec])
    futs = [client.submit(_dask_chunk, spec_f, k, key=f"spiralctl-chunk-{tag}-{k}",
                          retries=2) for k in todo]
    try:
        for f in completed(client, futs):
            try:
                yield result(client, f)
            except Exception as e:  # noqa: BLE001 - a lost cluster raises many kinds
                if lost_cluster(e):
                    msg = escape(shorten(str(e))) or type(e).__name__
                    raise InputError(f"--scheduler {escape(client.scheduler.address)}: the "
                                     f"cluster was lost during the sweep ({type(e).__name__}: "
                                     f"{msg}); the finished parts are kept, run again with "
                                     "--resume") from None
                raise
    finally:
        cancel(client, futs)
