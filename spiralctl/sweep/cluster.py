"""The Dask cluster of a sweep or a map: connect, close, and tell a lost
cluster from an error of a task (shared by :mod:`spiralctl.sweep.executors` and
:mod:`spiralctl.maps.recovery`)."""

from ..errors import InputError
from ..io.output import escape
from ..validate import limit

__all__ = ["connect", "close", "lost_cluster", "shorten"]


def connect(scheduler: str, timeout: float):
    """A Dask client of `scheduler` (a one-line InputError if it cannot be had)."""
    if not (isinstance(timeout, (int, float)) and 0 < timeout
            <= limit("scheduler_timeout")):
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
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs dask.distributed: pip install "
                         "'spiralctl[distributed]'") from None
    import socket
    import time

    try:
        # A port that refuses, or a host name that does not resolve, fails here at
        # once (Dask's client would retry it until the timeout); the client then
        # has what is left of the timeout.
        t0 = time.monotonic()
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
        left = max(timeout - (time.monotonic() - t0), min(timeout, 1.0))
        return Client(scheduler, timeout=f"{left}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        msg = " ".join(str(e).split()) or type(e).__name__
        raise InputError(f"--scheduler {escape(scheduler)}: cannot connect "
                         f"({escape(shorten(msg, 200))})") from None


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


def close(client):
    """Close a Dask client without hanging or raising (the scheduler may be gone)."""
    import logging

    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    try:
        client.close(timeout=2)
    except Exception:  # noqa: BLE001 - the cluster is gone; nothing to clean up
        pass
