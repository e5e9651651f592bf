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
"""

from __future__ import annotations

import csv
import io
import os
import re
import tempfile
from pathlib import Path
from typing import Callable, Iterable

from ..errors import SpiralctlError

__all__ = ["OutputError", "escape", "target", "write_text", "write_csv", "write_atomic",
           "save_figure", "FIGURE_FORMATS"]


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
    """Write `text` to `path` (after :func:`target`); the path written."""
    p = target(path, flag)
    try:
        with open(p, "w", newline="") as fh:
            fh.write(text)
            fh.flush()
            if _is_regular(fh):
                os.fsync(fh.fileno())
    except OSError as e:
        raise OutputError(f"{flag} {escape(p)}: cannot write ({_reason(e)})") from None
    return p


def _is_regular(fh) -> bool:
    import stat

    try:
        return stat.S_ISREG(os.fstat(fh.fileno()).st_mode)
    except OSError:
        return False


def _csv_text(header: Iterable, rows: Iterable[Iterable]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(list(header))
    w.writerows(rows)
    return buf.getvalue()


def write_csv(path, header: Iterable, rows: Iterable[Iterable], flag: str = "--out") -> Path:
    """Write a CSV file (header, then rows); the path written."""
    return write_text(path, _csv_text(header, rows), flag)


def write_atomic(path, data: bytes | str, flag: str = "--out") -> Path:
    """Write `data` to a temporary file in the same directory, flush it to disk and
    rename it over `path`: the file is whole or absent. The path written."""
    p = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=".tmp-", suffix=p.suffix)
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except OSError as e:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        raise OutputError(f"{flag} {escape(p)}: cannot write ({_reason(e)})") from None
    return p


def save_figure(fig, path, flag: str = "--plot", *, dpi: int = 110,
                close: Callable | None = None) -> Path:
    """Save a matplotlib figure to `path` (``.png`` added if no suffix); the path written."""
    p = target(path, flag, figure=True)
    try:
        fig.savefig(p, dpi=dpi)
    except OSError as e:
        raise OutputError(f"{flag} {escape(p)}: cannot write ({_reason(e)})") from None
    except ValueError as e:  # a format matplotlib refuses after all
        raise OutputError(f"{flag} {escape(p)}: {escape(' '.join(str(e).split()))}") from None
    finally:
        if close is not None:
            close(fig)
    return p
