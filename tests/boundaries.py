"""The class boundaries of a map, for the checks against a reference (the tests and
``benchmarks/bench_map.py``)."""

import numpy as np


def near_boundary(c):
    """Cells of a 2-D array of classes with a 4-neighbour (one grid step away) of
    another class."""
    c = np.asarray(c)
    nb = np.zeros(c.shape, bool)
    nb[1:] |= c[1:] != c[:-1]
    nb[:-1] |= c[:-1] != c[1:]
    nb[:, 1:] |= c[:, 1:] != c[:, :-1]
    nb[:, :-1] |= c[:, :-1] != c[:, 1:]
    return nb


def boundary_sides(c):
    """{(class, neighbouring class): [(i, j), ...]} over a 2-D array of classes: the
    cells of the first class (trimmable) with a 4-neighbour of the second."""
    c = np.asarray(c)
    sides = {}
    for i, j in np.ndindex(c.shape):
        for ii, jj in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if (c[i, j] != "trim_infeasible" and 0 <= ii < c.shape[0]
                    and 0 <= jj < c.shape[1] and c[ii, jj] != c[i, j]):
                sides.setdefault((str(c[i, j]), str(c[ii, jj])), []).append((i, j))
    return sides


def covering_cells(*maps):
    """Few cells that hold, for each 2-D class array of `maps` (one per criterion, the
    same grid), a cell on each side of every kind of its class boundaries: a greedy
    cover (the cell on the most sides not yet held first; ties to the first in grid
    order). Returns the cells [(i, j), ...] and the sides [(k, a, b), ...] (k: which
    map) that they hold."""
    on = {}  # cell -> the sides it is on
    for k, c in enumerate(maps):
        for (a, b), cells in boundary_sides(c).items():
            for ij in cells:
                on.setdefault(ij, set()).add((k, a, b))
    left = set().union(*on.values()) if on else set()
    sides, chosen = sorted(left), []
    while left:
        best = max(sorted(on), key=lambda ij: len(on[ij] & left))
        chosen.append(best)
        left -= on[best]
    return chosen, sides
