"""Every file spiralctl writes, and every piece of text it echoes, goes through here.

- :func:`escape` makes text from a user or a data file safe to print on one
  line: control characters (newlines, terminal escapes, ...) are shown as
  Python escapes (``\\n``, ``\\x1b``), so an echoed key, table name,
  aircraft name or path cannot forge a second ``spiralctl: error:`` line
  or drive the terminal.
- :func:`target` is the path a write will really produce (a figure without
  a suffix gets ``.png``) after checking that it can be written;
  :func:`write_text`, :func:`write_csv`, :func:`write_atomic` and
  :func:`save_figure` write it and return that path, and turn any
  :class:`OSError` (a full device, a directory in the way, no permission)
  into a one-line :class:`OutputError`.
- :func:`atomic_file` is how every one of them writes: a temporary file
  beside the target (unnamed until it is whole, where Linux's ``O_TMPFILE``
  allows), flushed and ``fsync``-ed, then renamed over it, so a write that
  fails (a full disk, ``ulimit -f``, ``kill -9``) leaves the old file as it
  was and no partial file.
"""

from __future__ import annotations

import csv
import errno
import io
import os
import re
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterable

from ..errors import SpiralctlError

__all__ = ["OutputError", "escape", "target", "write_text", "write_csv", "write_atomic",
           "atomic_file", "cannot_write", "save_figure", "FIGURE_FORMATS"]


class OutputError(SpiralctlError):
    """A file that cannot be written (the message names it and the reason)."""


# C0 and C1 controls, DEL, and the Unicode line/paragraph separators and
# bidirectional overrides (text that prints as something else).
_UNSAFE = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


def escape(text) -> str:
    """`text` with every control character shown as an escape (one printable line)."""
    s = str(text)
    return _UNSAFE.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"), s)


#: Figure formats (extensions) the figures can be written in.
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff",
                  "webp", "gif")


def _reason(e: OSError) -> str:
    return e.strerror or type(e).__name__


def target(path, flag: str, *, figure: bool = False) -> Path:
    """The path a write of `path` will produce, checked before any work.

    Parameters
    ----------
    path : str or Path
    flag : str
        The option that named it (``--csv``, ``--plot``, ...), for messages.
    figure : bool
        A figure: no suffix means ``.png``; the suffix must be one of
        :data:`FIGURE_FORMATS`.

    Raises
    ------
    OutputError
        A directory in the way, a missing or unwritable directory, an
        unsupported figure format.
    """
    p = Path(path)
    if str(path) == "" or str(path).endswith(os.sep):
        raise OutputError(f"{flag} {escape(path)!s}: not a file name")
    if p.is_dir():
        raise OutputError(f"{flag} {escape(p)}: is a directory")
    if figure:
        ext = p.suffix[1:].lower()
        if not ext:
            p = p.with_name(p.name + ".png")
        elif ext not in FIGURE_FORMATS:
            raise OutputError(f"{flag} {escape(path)}: unsupported figure format "
                              f"'{escape(p.suffix[1:])}' "
                              f"(one of {', '.join(FIGURE_FORMATS)})")
    shown = escape(p)
    if p.is_dir():
        raise OutputError(f"{flag} {shown}: is a directory")
    d = p.parent if str(p.parent) else Path(".")
    if not d.is_dir():
        raise OutputError(f"{flag} {shown}: directory {escape(d)} does not exist")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputError(f"{flag} {shown}: not writable (permission denied)")
    if not p.exists() and not os.access(d, os.W_OK | os.X_OK):
        raise OutputError(f"{flag} {shown}: directory {escape(d)} is not writable")
    return p


def write_text(path, text: str, flag: str = "output") -> Path:
    """Write `text` to `path` (after :func:`target`), atomically (:func:`atomic_file`);
    the path written."""
    p = target(path, flag)
    with atomic_file(p, flag, "w") as fh:
        fh.write(text)
    return p


def _csv_text(header: Iterable, rows: Iterable[Iterable]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(list(header))
    w.writerows(rows)
    return buf.getvalue()


def write_csv(path, header: Iterable, rows: Iterable[Iterable], flag: str = "--out") -> Path:
    """Write a CSV file (header, then rows); the path written."""
    return write_text(path, _csv_text(header, rows), flag)


def write_atomic(path, data: bytes | str, flag: str = "--out", *, follow: bool = True) -> Path:
    """Write `data` to `path` through :func:`atomic_file` (`follow` as there): the file
    is whole (the new bytes) or as it was. The path written."""
    p = Path(path)
    with atomic_file(p, flag, follow=follow) as fh:
        fh.write(data.encode() if isinstance(data, str) else data)
    return p


def cannot_write(p, e: BaseException, flag: str | None = None) -> OutputError:
    """The one-line error of a write of `p` that failed with `e`: the path, the
    reason and its errno name (``cannot write fig.png (File too large, EFBIG)``)."""
    reason = _reason(e) if isinstance(e, OSError) else type(e).__name__
    code = errno.errorcode.get(getattr(e, "errno", None) or -1)
    if code and code not in reason:
        reason = f"{reason}, {code}"
    return OutputError(f"{flag + ' ' if flag else ''}{escape(p)}: cannot write ({reason})")


@contextmanager
def atomic_file(path, flag: str = "--out", mode: str = "wb", *, follow: bool = True):
    """A file object on a new temporary file beside `path` (same folder); when the
    block ends it is flushed, ``fsync``-ed and renamed over `path` (:func:`os.replace`).

    The temporary file has no name while it is written where the system allows
    (Linux's ``O_TMPFILE``; elsewhere :func:`tempfile.mkstemp` names it ``.tmp-*``).
    Whatever fails (a full device, ``ulimit -f``, an exception in the block, and
    with ``O_TMPFILE`` a ``kill -9``), no temporary file remains and `path` is left
    as it was: never a partial file.
    A write that is not to a regular file (``/dev/null``, ``/dev/stdout``, a FIFO
    given by the user) is written to it directly, as a rename cannot replace it;
    a symbolic link is followed (the file it names is replaced, the link kept).
    With `follow` False (a file that must be in its folder, such as a sweep
    store's), whatever is at `path`, a link, a FIFO or a device, is replaced by
    the new regular file and nothing it points to is touched.

    Raises
    ------
    OutputError
        The write failed: the path, the reason and its errno name.
    """
    p = Path(path)
    if follow and p.is_symlink():
        p = Path(os.path.realpath(p))  # the file the link names, written atomically
    try:
        st = os.stat(p) if follow else os.lstat(p)
    except OSError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode) and not follow:
        st = None  # replaced, as a new file
    if st is not None and not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):
        try:  # a device or FIFO named by the user: written in place
            with open(p, mode, **({} if "b" in mode else {"newline": ""})) as fh:
                yield fh
                fh.flush()
        except OSError as e:
            raise cannot_write(p, e, flag) from None
        return
    tmp = None
    try:
        fd, tmp = _open_beside(p, st)
        with os.fdopen(fd, mode, **({} if "b" in mode else {"newline": ""})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
            if tmp is None:  # unnamed until now: a name beside the target, for the rename
                tmp = _link_beside(p, fh.fileno())
        os.replace(tmp, p)
        tmp = None
    except OSError as e:
        raise cannot_write(p, e, flag) from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _open_beside(p: Path, st):
    """(descriptor, name) of a new file in `p`'s folder, with the old file's permissions
    (`st`) or those ``open()`` gives a new one.

    Where the system allows it (Linux, ``O_TMPFILE``) the file has no name (name None)
    until it is whole (:func:`_link_beside`): a process killed while it writes leaves
    nothing behind. Elsewhere :func:`tempfile.mkstemp` names it ``.tmp-*``.
    """
    d = p.parent if str(p.parent) else Path(".")
    mode = stat.S_IMODE(st.st_mode) if st is not None else 0o666
    if getattr(os, "O_TMPFILE", 0) and os.path.isdir("/proc/self/fd"):
        try:
            fd = os.open(d, os.O_TMPFILE | os.O_WRONLY | os.O_CLOEXEC, mode)  # less the umask
        except OSError as e:
            if e.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
                raise
        else:
            if st is not None:
                _chmod(fd, mode)  # exactly the old file's
            return fd, None
    fd, name = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=p.suffix)
    _chmod(fd, mode if st is not None else 0o666 & ~_umask())
    return fd, name


def _link_beside(p: Path, fd: int) -> str:
    """Give the unnamed file `fd` a hidden name beside `p` (to be renamed over it)."""
    import secrets

    d = p.parent if str(p.parent) else Path(".")
    dfd = os.open(d, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        for _ in range(100):
            name = f".tmp-{secrets.token_hex(6)}{p.suffix}"
            try:  # linkat(..., AT_SYMLINK_FOLLOW): the file /proc/self/fd/N stands for
                os.link(f"/proc/self/fd/{fd}", name, dst_dir_fd=dfd, follow_symlinks=True)
                return os.path.join(d, name)
            except FileExistsError:
                continue
    finally:
        os.close(dfd)
    raise FileExistsError(errno.EEXIST, "no free temporary name")


def _chmod(fd, mode):
    try:
        os.fchmod(fd, mode)
    except OSError:
        pass


def _umask() -> int:
    """This process's umask (read from /proc where it is: setting it to read it would
    change it for a moment for every thread)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def save_figure(fig, path, flag: str = "--plot", *, dpi: int = 110,
                close: Callable | None = None) -> Path:
    """Save a matplotlib figure to `path` (``.png`` added if no suffix), atomically
    (:func:`atomic_file`); the path written."""
    p = target(path, flag, figure=True)
    try:
        with atomic_file(p, flag) as fh:
            fig.savefig(fh, dpi=dpi, format=p.suffix[1:].lower())
    except ValueError as e:  # a format matplotlib refuses after all
        raise OutputError(f"{flag} {escape(p)}: {escape(' '.join(str(e).split()))}") from None
    finally:
        if close is not None:
            close(fig)
    return p
