"""The Dask cluster of a sweep or a map: connect, scatter, wait, close, and tell
a lost cluster from an error of a task (shared by :mod:`spiralctl.sweep.executors`
and :mod:`spiralctl.maps.recovery`).

One deadline, ``--scheduler-timeout`` (`timeout` of :func:`connect`), bounds
every remote operation: the TCP connection, the handshake of Dask's protocol,
the client's registration, a scatter, each wait for the next finished chunk
(while chunks run, the scheduler must answer a status request within it), the
fetch of a result, the cancellation and the close. A listener that accepts and
never answers, an endpoint that answers something else than Dask's protocol, a
scheduler that stops answering mid-run (stopped, its host gone) or that has no
worker: each is one :class:`~spiralctl.errors.InputError` within the deadline
plus a little, never a wait without end or a traceback (also not from the
client's finaliser at the interpreter's exit).
"""

import functools
import threading
import time

from ..errors import InputError
from ..io.output import escape
from ..validate import limit

__all__ = ["connect", "close", "completed", "result", "scatter", "cancel", "lost_cluster", "lost_error",
           "shorten", "within"]

#: Seconds a client that missed a deadline still gets to close (it is then left).
CLOSE_LOST = 0.5


def within(fn, timeout: float):
    """``fn()`` run in a daemon thread; its result, or TimeoutError after `timeout` s.

    The thread of a call that misses the deadline is left (it never holds the
    interpreter at exit); its exception, if any, is re-raised here.
    """
    from concurrent.futures import Future

    box = Future()

    def run():
        try:
            box.set_result(fn())
        except BaseException as e:  # noqa: BLE001 - handed to the caller
            box.set_exception(e)

    threading.Thread(target=run, name="spiralctl-dask-call", daemon=True).start()
    return box.result(timeout)


@functools.lru_cache(maxsize=None)
def _client_class():
    from distributed import Client

    class DeadlineClient(Client):
        """A Dask client that knows the deadline of its remote operations
        (``deadline`` [s]); one that missed it (``lost``) is closed once, briefly,
        and its finaliser then does nothing (it would wait twice the deadline on a
        scheduler that does not answer, and print a traceback)."""

        deadline = 10.0
        lost = False
        abandoned = False

        def __init__(self, *args, **kw):
            try:
                super().__init__(*args, **kw)
            except BaseException:
                self.abandoned = True
                raise

        def __del__(self):
            if not self.abandoned:
                try:
                    super().__del__()
                except Exception:  # noqa: BLE001 - a finaliser must not raise
                    pass

    return DeadlineClient


def _check_address(scheduler, timeout):
    if not (isinstance(timeout, (int, float)) and not isinstance(timeout, bool)
            and 0 < timeout <= limit("scheduler_timeout")):
        raise InputError(f"--scheduler-timeout must be in (0, {limit('scheduler_timeout'):g}] s, "
                         f"got {timeout}; raise the bound with --limit "
                         "scheduler_timeout=S")
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise InputError(f"--scheduler {escape(repr(scheduler))}: expected an address like "
                         "tcp://HOST:PORT")
    scheme, _sep, rest = scheduler.partition("://")
    if scheme != "tcp" or not rest or any(c.isspace() for c in rest):
        raise InputError(f"--scheduler {escape(scheduler)}: only tcp:// addresses are "
                         "supported (tcp://HOST:PORT)")
    host, _sep, port = rest.rpartition(":")
    if not host or not (port.isdigit() and 1 <= int(port) <= 65535):
        raise InputError(f"--scheduler {escape(scheduler)}: expected tcp://HOST:PORT with a "
                         "port number from 1 to 65535")
    return host.strip("[]"), int(port)


def _why(e: BaseException) -> str:
    msg = " ".join(str(e).split())
    return escape(shorten(f"{type(e).__name__}: {msg}" if msg else type(e).__name__, 200))


def connect(scheduler: str, timeout: float):
    """A Dask client of `scheduler`, every remote operation of which is bounded by
    `timeout` [s] (a one-line InputError if it cannot be had within it)."""
    host, port = _check_address(scheduler, timeout)
    try:
        _client_class()
        from distributed.comm import connect as comm_connect
    except ImportError:
        raise InputError("--scheduler needs dask.distributed: pip install "
                         "'spiralctl[distributed]'") from None
    import asyncio
    import socket

    t0 = time.monotonic()

    def left():
        return max(timeout - (time.monotonic() - t0), min(timeout, 0.2))

    no_answer = (f"--scheduler {escape(scheduler)}: no answer within the "
                 f"--scheduler-timeout of {timeout:g} s")
    try:
        # A port that refuses, or a host name that does not resolve, fails here at
        # once (Dask's client would retry it until the timeout).
        socket.create_connection((host, port), timeout=timeout).close()
    except (OSError, ValueError) as e:
        raise InputError(f"--scheduler {escape(scheduler)}: cannot connect ({_why(e)})") from None

    # The handshake of Dask's protocol, once, under the deadline: Dask's own
    # connect waits for the peer's handshake without a bound, and reads what a
    # foreign endpoint sends as a frame length (gigabytes).
    async def handshake(t):
        comm = await asyncio.wait_for(comm_connect(scheduler, timeout=t), t)
        comm.abort()

    try:
        t = left()
        within(lambda: asyncio.run(handshake(t)), t + 0.5)
    except (TimeoutError, asyncio.TimeoutError):
        raise InputError(f"{no_answer} (it accepts connections but does not answer Dask's "
                         "handshake)") from None
    except (OSError, EOFError) as e:
        raise InputError(f"--scheduler {escape(scheduler)}: cannot connect ({_why(e)})") from None
    except Exception as e:  # noqa: BLE001 - whatever a foreign endpoint's bytes raise
        raise InputError(f"--scheduler {escape(scheduler)}: the endpoint does not speak "
                         f"Dask's protocol ({_why(e)})") from None
    DeadlineClient = _client_class()
    try:
        t = left()
        client = within(lambda: DeadlineClient(scheduler, timeout=f"{t}s",
                                               set_as_default=False), t + 0.5)
    except TimeoutError:
        raise InputError(f"{no_answer} (the client's registration)") from None
    except Exception as e:  # noqa: BLE001 - OSError, a version mismatch, a foreign answer
        raise InputError(f"--scheduler {escape(scheduler)}: cannot connect ({_why(e)})") from None
    client.deadline = float(timeout)
    return client


def _lost(client, what: str) -> InputError:
    client.lost = True
    return InputError(f"--scheduler {escape(client.scheduler.address)}: no answer within the "
                      f"--scheduler-timeout of {client.deadline:g} s ({what})")


def scatter(client, obj):
    """``client.scatter(obj, broadcast=True, hash=False)`` within the deadline (a
    scheduler with no worker, or one that does not answer, is an InputError)."""
    try:
        return within(lambda: client.scatter(obj, broadcast=True, hash=False,
                                             timeout=client.deadline), client.deadline + 0.5)
    except TimeoutError:
        raise _lost(client, "sending the data to the workers: none joined, or the "
                    "scheduler is silent") from None
    except Exception as e:  # noqa: BLE001 - a lost connection raises many kinds
        if lost_cluster(e):
            client.lost = True
            raise InputError(f"--scheduler {escape(client.scheduler.address)}: the cluster "
                             f"was lost ({_why(e)})") from None
        raise


def completed(client, futures):
    """The futures of `futures` as they finish (any order).

    Each wait for the next is bounded: after half the deadline without a finished
    future the scheduler must answer a status request within the other half and
    have a worker; else a TimeoutError naming the cause (:func:`lost_cluster`
    counts it as a lost cluster).
    """
    import queue

    done = queue.Queue()
    for f in futures:
        f.add_done_callback(done.put)
    half = client.deadline / 2
    for _ in range(len(futures)):
        while True:
            try:
                f = done.get(timeout=half)
                break
            except queue.Empty:
                pass
            _alive(client, half)
        yield f


def _alive(client, timeout):
    """Nothing if the scheduler answers a status request within `timeout` and has a
    worker; else a TimeoutError naming which (the client is then lost)."""
    try:
        info = within(lambda: client.scheduler_info(n_workers=-1), timeout)
    except TimeoutError:
        client.lost = True
        raise TimeoutError(f"the scheduler did not answer within the "
                           f"--scheduler-timeout of {client.deadline:g} s") from None
    if not info.get("workers"):
        client.lost = True
        raise TimeoutError("the scheduler has no worker left")


def result(client, future):
    """``future.result()`` of a finished future. Its data may have to be computed
    again (its worker died after finishing it): each half deadline without it, the
    scheduler must answer a status request within the other half and have a worker."""
    half = client.deadline / 2
    while True:
        try:
            return future.result(timeout=half)
        except TimeoutError:
            _alive(client, half)


def cancel(client, futures):
    """Cancel `futures` without waiting past the deadline (or at all once lost)."""
    if client.lost:
        return
    try:
        within(lambda: client.cancel(futures), client.deadline)
    except Exception:  # noqa: BLE001 - the scheduler may be gone
        client.lost = True


def shorten(text: str, width: int = 160) -> str:
    """`text` on one line, cut at a word to at most `width` characters."""
    import textwrap

    return textwrap.shorten(" ".join(str(text).split()), width, placeholder=" ...")


def lost_cluster(e: BaseException) -> bool:
    """Whether `e`, raised while waiting for a Dask result, means the cluster was
    lost (the connection, the scheduler, the task's worker), not an error of
    the task itself."""
    from distributed.client import FutureCancelledError

    return isinstance(e, (FutureCancelledError, OSError, TimeoutError)) or \
        type(e).__module__.startswith(("distributed", "asyncio", "concurrent"))


def lost_error(scheduler: str, during: str, e: BaseException):
    """The InputError of a cluster lost (:func:`lost_cluster`) during `during` (e.g.
    "the map"): one line naming the scheduler and the cause."""
    msg = shorten(str(e)) or type(e).__name__
    return InputError(f"--scheduler {escape(scheduler)}: the cluster was lost during "
                      f"{during} ({type(e).__name__}: {escape(msg)})")


def close(client):
    """Close a Dask client within the deadline (:data:`CLOSE_LOST` once it missed
    one), without raising; a client that could not be closed is left to its
    thread, and its finaliser does nothing."""
    import logging

    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    t = CLOSE_LOST if getattr(client, "lost", False) else getattr(client, "deadline", 2.0)
    try:
        within(lambda: client.close(timeout=t), t + 0.5)
    except Exception:  # noqa: BLE001 - the cluster is gone; nothing to clean up
        client.abandoned = True
