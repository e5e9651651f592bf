"""The user's own cache folder: the only place spiralctl keeps files between runs.

Two caches live here: the map kernel's machine code (numba's own cache,
``cache=True``) and the parsed aircraft files. numba's cache files are
pickles of machine code: whoever can write them runs code as the next
process that loads them. So a folder is used only if it is private:

* the folder itself is a real folder (not a symbolic link), owned by this
  user and not writable by group or others;
* every folder above it is owned by this user or by root and is not
  writable by group or others, unless it is sticky (as ``/tmp``), where no
  one else can rename or remove what is ours.

The folder is ``$SPIRALCTL_CACHE_DIR``, else ``$XDG_CACHE_HOME/spiralctl``,
else ``~/.cache/spiralctl`` (created with mode 0700);
``SPIRALCTL_CACHE_DIR=off`` keeps nothing on disk. Where that folder is
not private, or cannot be made, a fresh private temporary folder
(:func:`tempfile.mkdtemp`, removed when the process ends) is used instead,
and one line on standard error says why: nothing is lost but the speed of
the next run.
"""

from __future__ import annotations

import atexit
import os
import shutil
import stat
import sys
import tempfile
import threading
from pathlib import Path

__all__ = ["cache_root", "check_private", "numba_cache", "private_file", "NotPrivate"]


class NotPrivate(OSError):
    """A folder that others could write (or that is not a folder of ours)."""


def _configured() -> Path | None:
    d = os.environ.get("SPIRALCTL_CACHE_DIR")
    if d == "off":
        return None
    if d:
        return Path(d)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "spiralctl"


def check_private(path) -> None:
    """Raise :class:`NotPrivate` (its message the reason) unless `path` is a
    private folder of this user, as the module's docstring defines it."""
    p = Path(os.path.abspath(path))
    uid = os.getuid()
    st = os.lstat(p)
    if stat.S_ISLNK(st.st_mode):
        raise NotPrivate(f"{p} is a symbolic link")
    if not stat.S_ISDIR(st.st_mode):
        raise NotPrivate(f"{p} is not a folder")
    if st.st_uid != uid:
        raise NotPrivate(f"{p} is owned by another user (uid {st.st_uid})")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise NotPrivate(f"{p} is writable by group or others (mode {st.st_mode & 0o777:o})")
    above = Path(os.path.realpath(p.parent))
    for a in [above, *above.parents]:
        sa = os.stat(a)
        if sa.st_uid not in (uid, 0):
            raise NotPrivate(f"{a}, above {p}, is owned by another user (uid {sa.st_uid})")
        if sa.st_mode & (stat.S_IWGRP | stat.S_IWOTH) and not sa.st_mode & stat.S_ISVTX:
            raise NotPrivate(f"{a}, above {p}, is writable by group or others")


def private_file(path) -> bool:
    """True if `path` is a regular file (not a link) of this user's that
    group and others cannot write: a cache entry that may be read."""
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return (stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid()
            and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


_LOCK = threading.Lock()
#: The folder chosen in this process for each folder asked for.
_ROOT: dict = {}


def cache_root() -> Path | None:
    """This process's private cache folder (created if need be), or None when
    caching is off (``SPIRALCTL_CACHE_DIR=off``). Chosen once per process
    (and folder asked for): a fallback is announced once."""
    want = _configured()
    if want is None:
        return None
    with _LOCK:
        if want not in _ROOT:
            _ROOT[want] = _choose(want)
        return _ROOT[want]


def _make_private(path) -> None:
    """Create the folder `path` (mode 0700) if nothing is there, then
    :func:`check_private` it; OSError (:class:`NotPrivate` among them) if it
    cannot be made or is not private."""
    if not os.path.lexists(path):
        os.makedirs(path, mode=0o700)
    check_private(path)


def _choose(want: Path) -> Path:
    try:
        _make_private(want)
        return want
    except OSError as e:
        why = e.args[0] if isinstance(e, NotPrivate) else f"cannot create {want} ({e.strerror})"
    tmp = Path(tempfile.mkdtemp(prefix="spiralctl-cache-"))
    atexit.register(shutil.rmtree, tmp, True)
    note(f"cache folder not used: {why}; this run caches in a private temporary folder "
         f"(set SPIRALCTL_CACHE_DIR to a folder of your own to keep the cache)")
    return tmp


def note(text: str) -> None:
    """One line on standard error, prefixed ``spiralctl:`` (never raises)."""
    try:
        print(f"spiralctl: {text}", file=sys.stderr, flush=True)
    except (OSError, ValueError):  # pragma: no cover - a closed standard error
        pass


def numba_cache(digest: str) -> bool:
    """Point numba's cache at a private folder before numba is imported;
    True if the caller may compile with ``cache=True``.

    A ``NUMBA_CACHE_DIR`` of the user's is used if it is private (created
    with mode 0700 if missing); else the folder ``numba-<digest>`` of
    :func:`cache_root`, `digest` naming the sources of the compiled code (so
    that a change of any of them compiles afresh: numba itself checks only
    the file that defines each function). The choice is made for the whole
    process, whose other numba code then caches there too. False (compile
    without a cache) when caching is off, or when numba was imported before
    with another cache folder (numba reads it once, at its import)."""
    given = os.environ.get("NUMBA_CACHE_DIR", "")
    target = None
    if given:
        try:
            _make_private(given)
            target = given
        except OSError as e:
            why = e.args[0] if isinstance(e, NotPrivate) else f"cannot create it ({e.strerror})"
            note(f"NUMBA_CACHE_DIR not used: {why}; the map kernel caches in spiralctl's "
                 f"own folder instead")
    if target is None:
        root = cache_root()
        if root is None:
            return _numba_agrees(None)
        target = str(root / f"numba-{digest}")
        try:
            _make_private(target)
        except OSError as e:
            note(f"the map kernel compiles without a cache: {e}")
            return _numba_agrees(None)
    os.environ["NUMBA_CACHE_DIR"] = target
    return _numba_agrees(target)


def _numba_agrees(target) -> bool:
    if "numba" not in sys.modules:
        return target is not None
    import numba

    if target is not None and os.path.abspath(numba.config.CACHE_DIR or ".") != \
            os.path.abspath(target):
        note("numba was imported before spiralctl chose its cache folder: the map kernel "
             "compiles without a cache in this process")
        return False
    return target is not None
