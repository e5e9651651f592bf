"""The CSV writer of named columns writes the bytes of the csv module's default dialect."""

import csv
import io

import numpy as np
import pytest

from spiralctl.io.csvfile import format_number, write_columns


def _reference(cols) -> bytes:
    """The same columns through csv.writer, each number by format_number."""
    text = []
    for c in cols.values():
        if isinstance(c, np.ndarray) and c.dtype.kind in "fiub":
            text.append([format_number(v) for v in c.astype(float).ravel()])
        else:
            text.append([v if isinstance(v, str) else format_number(v) for v in c])
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(list(cols))
    w.writerows(zip(*text))
    return buf.getvalue().encode()


STRINGS = ["recovered", "", "a, b", 'say "no"', "two\nlines", "cr\rhere", " lead", "x,\"y\""]


@pytest.mark.parametrize("ncols", [1, 2, 5])
def test_bytes_equal_the_csv_module(tmp_path, ncols):
    rng = np.random.default_rng(ncols)
    n = 64
    pool = {
        "V [m/s]": rng.normal(0, 1e3, n) * 10.0 ** rng.integers(-320, 300, n),
        "class, quoted": np.array(rng.choice(STRINGS, n)),
        "int": rng.integers(-10**6, 10**6, n),
        "flag": rng.random(n) < 0.5,
        "listed": [float(v) if i % 3 else STRINGS[i % len(STRINGS)]
                   for i, v in enumerate(rng.normal(size=n))],
    }
    pool["V [m/s]"][::5] = np.nan
    pool["V [m/s]"][1::7] = np.inf
    pool["V [m/s]"][2::7] = -np.inf
    pool["V [m/s]"][3::11] = -0.0
    names = list(pool)
    for first in range(len(names)):  # every column once as the lone one
        cols = {k: pool[k] for k in (names[first:] + names[:first])[:ncols]}
        p = write_columns(tmp_path / "c.csv", cols)
        assert p.read_bytes() == _reference(cols), list(cols)


def test_a_lone_empty_field_is_quoted_as_the_csv_module_does(tmp_path):
    cols = {"reason": ["", "x", ""]}
    p = write_columns(tmp_path / "c.csv", cols)
    assert p.read_bytes() == b'reason\r\n""\r\nx\r\n""\r\n' == _reference(cols)


def test_unequal_columns_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unequal length"):
        write_columns(tmp_path / "c.csv", {"a": np.zeros(2), "b": np.zeros(3)})
