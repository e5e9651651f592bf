"""Rows of a sweep's chunk made up from the cells alone (deterministic and
instant): the engine's stand-in in the store's tests (tests/sweep/test_store.py,
tests/test_fuzz.py)."""
import math

import numpy as np

from spiralctl.sweep import variants


def fake_rows(spec, k):
    """Rows of chunk k as the engine writes them, from the cell alone (deterministic)."""
    cells = np.fromiter(spec.chunk_cells(k), int)
    vi, V, phi, gamma = spec.cell_conditions(cells)
    classes = ("recovered", "not_recovered", "stall_limited", "trim_infeasible")
    f = variants._fmt
    return [[str(c), str(v), spec.variants[v].label, f(Vc), f(math.degrees(p)),
             f(math.degrees(g)), classes[c % 4], f(-0.1 * (c % 5)), f(1.0 + c / 7) if c % 4 == 0
             else "", f(10.0 * c), f(math.degrees(g) - 1), "", ""]
            for c, v, Vc, p, g in zip(cells, vi, V, phi, gamma)]


def fake_store(spec, out):
    """A whole sweep of `spec` written to `out` with :func:`fake_rows` as its engine."""
    import pytest

    from spiralctl.sweep import executors

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(executors, "chunk_rows", fake_rows)
        executors.run_sweep(spec, out)
    return out
