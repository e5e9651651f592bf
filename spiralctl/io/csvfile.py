"""The one CSV writer of named columns (``map --out``, ``simulate --csv``, reproduce's maps).

Every CSV of named columns that spiralctl writes goes through
:func:`write_columns`, so that the same quantity has the same precision
wherever it is written: numbers with :data:`SIGNIFICANT_DIGITS` significant
digits (``repr``-free, locale-free), strings (a map cell's class, a reason)
as they are.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["SIGNIFICANT_DIGITS", "format_number", "write_columns"]

#: Significant digits of every number written by :func:`write_columns`.
SIGNIFICANT_DIGITS = 10
#: The format of one number (it writes NaN and the infinities nan, inf, -inf).
_FORMAT = f"{{:.{SIGNIFICANT_DIGITS}g}}".format
#: The same format for %-formatting a whole row (the same digits, nan, inf, -inf).
_PERCENT = f"%.{SIGNIFICANT_DIGITS}g"


def format_number(v) -> str:
    """A number as written in the CSV files: ``SIGNIFICANT_DIGITS`` significant digits.

    NaN and infinities are written ``nan``, ``inf``, ``-inf``.
    """
    return _FORMAT(float(v))


def write_columns(path, cols, flag: str = "--out") -> Path:
    """Write named columns of equal length as a CSV with a header row.

    The bytes are those of the csv module's default dialect (minimal quoting,
    ``\\r\\n`` line ends), formatted a row at a time; they go through
    :func:`spiralctl.io.output.write_text` (the real path reported, a write error
    one line naming `flag`).

    Parameters
    ----------
    path : str or Path
        File to write (overwritten).
    cols : dict
        Column name -> sequence of numbers or strings.
    flag : str
        The option that named the file, for the error message.

    Returns
    -------
    Path
        The path written.
    """
    from .output import write_text

    names = list(cols)
    fields, formats = [], []  # column by column: a numeric array is formatted by one %
    for k in names:
        c = cols[k]
        if isinstance(c, np.ndarray) and c.dtype.kind in "fiub":
            fields.append(c.astype(float).ravel().tolist())
            formats.append(_PERCENT)
        else:
            fields.append(_text_fields(c))
            formats.append("%s")
    if len({len(f) for f in fields}) > 1:
        raise ValueError("write_columns: columns of unequal length")
    head = ",".join(_quoted(str(k)) for k in names)
    if len(names) == 1:  # the csv module writes a row of one empty field as ""
        lines = [head] + [_FORMAT(v) if formats[0] == _PERCENT else v for v in fields[0]]
        return write_text(path, "".join((v or '""') + "\r\n" for v in lines), flag)
    row = ",".join(formats) + "\r\n"
    return write_text(path, head + "\r\n" + "".join([row % r for r in zip(*fields)]), flag)


def _text_fields(c) -> list:
    """The fields of a column of strings (or numbers among them), quoted as needed."""
    memo = {}  # a column of strings holds few values (a map's classes): each quoted once
    out = []
    for v in c:
        if isinstance(v, str):
            f = memo.get(v)
            if f is None:
                f = memo[v] = _quoted(v)
        else:
            f = _quoted(format_number(v))
        out.append(f)
    return out


def _quoted(v: str) -> str:
    # As the csv module writes a field (its default dialect, minimal quoting).
    if "," in v or '"' in v or "\r" in v or "\n" in v:
        return '"' + v.replace('"', '""') + '"'
    return v
