"""Every file spiralctl reads goes through here: a regular file, capped in size.

:func:`read_bytes` (and :func:`read_text`) refuse, with one line naming the file
and the reason, anything that is not a regular file (a FIFO would block the
read, a device such as ``/dev/zero`` would never end, a socket or a directory
cannot be read as data) and any file larger than the cap of its kind, before
reading it:

- the file is checked with ``stat`` first (a FIFO or a device is never opened),
  then opened with ``O_NONBLOCK`` (a FIFO swapped in since does not block the
  open) and, for a file that must be inside its folder (a sweep store's
  manifest, journal and parts, a cache entry), with ``O_NOFOLLOW``; the open
  descriptor is checked again with ``fstat`` (what is read is what was checked);
- at most cap + 1 bytes are read, so a file that grows while it is read, or
  that lies about its size, is refused as well.

:func:`load_json` parses JSON whose nesting is bounded (checked on the bytes,
without recursion, before the parser runs: ``[`` repeated 100000 times is one
line, not a ``RecursionError``).

The caps of the kinds of files (:data:`CAPS`) are far above what spiralctl
writes (the sweep store refuses at its start a sweep whose manifest would be
larger than its cap); the aircraft file's is the limit ``file_bytes``
(``--limit file_bytes=N``).
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat

from ..errors import InputError
from .output import escape

__all__ = ["CAPS", "read_bytes", "read_head", "read_text", "load_json", "json_depth",
           "kind_of"]

#: Largest size [bytes] of each kind of file spiralctl reads (the aircraft file's is the
#: limit ``file_bytes`` of :data:`spiralctl.validate.LIMITS`; a sweep's part has a cap
#: of its own, from its rows).
CAPS = {
    "manifest": 8 << 20,       # a sweep's manifest.json (a sweep at every limit: ~3 MB)
    "journal_per_part": 512,   # a sweep's manifest.parts.jsonl, per part (a line: ~110 B)
    "jsbsim_xml": 4 << 20,     # a JSBSim aircraft or aerodynamics file (largest shipped:
                               # 124 kB)
    "cache": 1 << 20,          # an entry of spiralctl's cache
    "fleet": 64 << 20,         # a fleet ranking's result of one aircraft (rows of its maps)
    "index_table": 1 << 20,    # a table reproduce shows in its index (at most 60 rows)
}

#: Deepest nesting of a JSON document spiralctl reads (its own are at most 6 deep).
JSON_DEPTH = 32

_READ_CHUNK = 1 << 16


def kind_of(mode: int) -> str:
    """What a file of mode `mode` is, for a message (``a FIFO``, ``a device``, ...)."""
    if stat.S_ISREG(mode):
        return "a regular file"
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    return "not a regular file"  # (a door, an event port: no other kind on Linux)


def read_bytes(path, *, limit: int, what: str, follow: bool = True, error=InputError,
               hint: str = "") -> bytes:
    """The bytes of the regular file `path`, at most `limit` of them.

    Parameters
    ----------
    path : str or Path
    limit : int
        Largest size accepted [bytes].
    what : str
        What the file is, for messages, with its article (``"an aircraft file"``,
        ``"a sweep's manifest"``).
    follow : bool
        Follow a symbolic link (a file the user named). False: the file must be
        in its folder itself (a symbolic link is refused, ``O_NOFOLLOW``).
    error : type
        The :class:`~spiralctl.errors.SpiralctlError` raised.
    hint : str
        Added to the message of a file too large (e.g. ``" (--limit file_bytes=N)"``).

    Raises
    ------
    error
        Missing, not a regular file, unreadable or larger than `limit`
        (the exception's attribute ``missing`` is True for a file that does not
        exist).
    """
    where = escape(path)
    noun = what.split(" ", 1)[1] if what.startswith(("a ", "an ")) else what

    def fail(reason, missing=False):
        e = error(f"{where}: {reason}")
        e.missing = missing
        return e

    try:
        st = os.stat(path) if follow else os.lstat(path)
    except FileNotFoundError:
        raise fail(f"{noun} not found", missing=True) from None
    except (OSError, ValueError) as e:
        if getattr(e, "errno", None) == errno.ELOOP:  # ELOOP: a loop of symbolic links
            raise fail(f"cannot read {noun} (symbolic link loop)") from None
        raise fail(f"cannot read {noun} ({getattr(e, 'strerror', None) or type(e).__name__})") \
            from None
    _check_mode(st, fail, what, follow)
    if st.st_size > limit:
        raise fail(f"file is {st.st_size} bytes, larger than the {limit} bytes {what} may "
                   f"have{hint}")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    if not follow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        if e.errno == errno.ELOOP and not follow:  # O_NOFOLLOW: swapped for a link since the check
            raise fail(f"is a symbolic link, not a regular file; {what} must be a regular "
                       "file inside its folder") from None
        raise fail(f"cannot read {noun} ({e.strerror})") from None
    try:
        st = os.fstat(fd)
        _check_mode(st, fail, what, follow)  # on the descriptor: what is read is this
        chunks, n = [], 0
        while n <= limit:
            b = os.read(fd, min(_READ_CHUNK, limit + 1 - n))
            if not b:
                break
            chunks.append(b)
            n += len(b)
    except OSError as e:
        raise fail(f"cannot read {noun} ({e.strerror})") from None
    finally:
        os.close(fd)
    if n > limit:
        raise fail(f"file is larger than the {limit} bytes {what} may have{hint}")
    return b"".join(chunks)


def read_head(path, n: int, *, what: str, error=InputError) -> bytes:
    """The first `n` bytes (or fewer) of the regular file `path` (checked as
    :func:`read_bytes` checks it; the rest is not read, whatever its size)."""
    where = escape(path)

    def fail(reason):
        return error(f"{where}: {reason}")

    try:
        _check_mode(os.stat(path), fail, what, True)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | os.O_CLOEXEC)
    except OSError as e:
        raise fail(f"cannot read ({e.strerror})") from None
    try:
        _check_mode(os.fstat(fd), fail, what, True)
        return os.read(fd, n)
    except OSError as e:
        raise fail(f"cannot read ({e.strerror})") from None
    finally:
        os.close(fd)


def _check_mode(st, fail, what, follow):
    m = st.st_mode
    if stat.S_ISREG(m):
        return
    if stat.S_ISDIR(m):
        raise fail(f"is a directory, not {what}")
    if stat.S_ISLNK(m):
        raise fail(f"is a symbolic link, not a regular file; {what} must be a regular file "
                   "inside its folder")
    raise fail(f"is {kind_of(m)}, not a regular file; {what} must be a regular file")


def read_text(path, *, limit: int, what: str, follow: bool = True, error=InputError,
              hint: str = "", encoding: str = "utf-8") -> str:
    """:func:`read_bytes` decoded (a file that is not `encoding` is refused, one line)."""
    data = read_bytes(path, limit=limit, what=what, follow=follow, error=error, hint=hint)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as e:
        raise error(f"{escape(path)}: not {encoding} text (byte {e.start})") from None


_ESCAPE = re.compile(rb"\\.", re.S)
_STRING = re.compile(rb'"[^"]*"')
_NOT_BRACKET = bytes(c for c in range(256) if c not in b"[]{}")


def json_depth(data: bytes) -> int:
    """Deepest nesting of arrays and objects in the JSON text `data` (no recursion).

    Brackets inside strings do not count; for text that is not JSON the number
    is some bound the parser then refuses anyway.
    """
    import numpy as np

    s = _STRING.sub(b"", _ESCAPE.sub(b"", data))  # escapes first: \" ends no string
    s = s.translate(None, _NOT_BRACKET)
    if not s:
        return 0
    a = np.frombuffer(s, np.uint8)
    step = np.where((a == ord("[")) | (a == ord("{")), 1, -1).astype(np.int32)
    return int(step.cumsum().max())


def load_json(data: bytes | str, *, what: str, where, error=InputError,
              max_depth: int = JSON_DEPTH):
    """The JSON document `data`, its nesting at most `max_depth` deep.

    Raises
    ------
    error
        Nested too deeply, or not JSON (the parser's reason, one line).
    """
    raw = data.encode() if isinstance(data, str) else data
    d = json_depth(raw)
    if d > max_depth:
        raise error(f"{escape(where)}: damaged {what} (nested {d} deep, more than the "
                    f"{max_depth} levels it may have)")
    try:
        return json.loads(raw)
    except (ValueError, RecursionError) as e:
        raise error(f"{escape(where)}: damaged {what} (not JSON: "
                    f"{escape(' '.join(str(e).split())[:120])})") from None
