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


def format_number(v) -> str:
    """A number as written in the CSV files: ``SIGNIFICANT_DIGITS`` significant digits.

    NaN and infinities are written ``nan``, ``inf``, ``-inf``.
    """
    return _FORMAT(float(v))


def write_columns(path, cols, flag: str = "--out") -> Path:
    """Write named columns of equal length as a CSV with a header row.

    The bytes go through :func:`spiralctl.output.write_csv` (the real path
    reported, a write error one line naming `flag`).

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
    from .output import write_csv

    names = list(cols)
    text = []  # column by column: a numeric array's values formatted in one pass
    for k in names:
        c = cols[k]
        if isinstance(c, np.ndarray) and c.dtype.kind in "fiub":
            text.append(list(map(_FORMAT, c.astype(float).ravel().tolist())))
        else:
            text.append([v if isinstance(v, str) else format_number(v) for v in c])
    if len({len(t) for t in text}) > 1:
        raise ValueError("write_columns: columns of unequal length")
    return write_csv(path, names, zip(*text), flag)
