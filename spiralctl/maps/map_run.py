"""One recovery map as ``spiralctl map`` computes it: :func:`run_map` and its :class:`MapRun`.

:func:`run_map` builds the grid of the ranges (in degrees, as given), classifies
every cell (:func:`spiralctl.maps.recovery.recovery_map`: on this machine's
compiled kernel, or on a Dask cluster), and with ``law=True`` also flies the
designed recovery law (:func:`spiralctl.law.law.law_map`) from every cell. The
command line only renders the :class:`MapRun` it returns:
:meth:`MapRun.to_dict` is its ``--json``, :meth:`MapRun.to_text` its text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import TrimError

__all__ = ["MapRun", "run_map"]


@dataclass
class MapRun:
    """A classified map of gliding turns, with the recovery law's map if it was flown.

    Attributes
    ----------
    aircraft : Aircraft
    V : list of float
        The speeds [m/s].
    phi_range, gamma_range : tuple
        (start, stop, step) of the bank and flight-path angle grids [deg], as given.
    phi, gamma : ndarray
        The grids [deg].
    T : float
        Horizon of every cell's runs [s].
    criterion, model : str
        The verdict of the ``class`` column (``eq21`` or ``sustained``) and the flight model.
    table : CellTable
        The classified cells (:func:`spiralctl.maps.recovery.recovery_map`).
    law_map : LawMap or None
        The recovery law's map (:func:`spiralctl.law.law.law_map`), with ``law=True``.
    """

    aircraft: object
    V: list
    phi_range: tuple
    gamma_range: tuple
    phi: np.ndarray
    gamma: np.ndarray
    T: float
    criterion: str
    model: str
    table: object
    law_map: object = None

    @property
    def cells(self) -> int:
        """Cells of the grid (V x phi x gamma)."""
        return len(self.V) * self.phi.size * self.gamma.size

    @property
    def criteria(self) -> tuple:
        """The verdicts searched: eq21, and sustained with ``criterion="sustained"``."""
        return ("eq21", "sustained") if self.criterion == "sustained" else ("eq21",)

    def to_dict(self) -> dict:
        """The map as plain numbers (degrees and SI, each key with its unit): the JSON of
        ``spiralctl map``."""
        from .recovery import map_boundary

        def rng(r, grid):
            return {"start": r[0], "stop": r[1], "step": r[2], "n": int(grid.size)}

        tab = self.table
        return {"aircraft": self.aircraft.name, "V_m_s": list(self.V), "T_s": self.T,
                "criterion": self.criterion,
                "phi0_deg": rng(self.phi_range, self.phi),
                "gamma0_deg": rng(self.gamma_range, self.gamma),
                "cells": self.cells, "counts": tab.counts(),
                "counts_by_criterion": {c: tab.counts(c) for c in self.criteria},
                "law_counts": self.law_map.counts() if self.law_map is not None else None,
                "boundary": [{"V_m_s": V, "gamma0_deg": [float(g) for g in self.gamma],
                              "phi_b_deg": [None if math.isnan(b) else float(math.degrees(b))
                                            for b in map_boundary(tab, V)[1]]}
                             for V in self.V]}

    def to_text(self) -> str:
        """The counts per class (per criterion searched), and the law's: the text of
        ``spiralctl map``."""
        tab = self.table
        both = self.criterion == "sustained"
        where = f"V = {', '.join(f'{v:g}' for v in self.V)} m/s, T = {self.T:g} s"
        if self.model == "speed-free":
            where += ", speed-free model"
        lines = []
        for c in self.criteria:
            mark = " (the 'class' column)" if both and c == self.criterion else ""
            lines.append(f"{self.cells} cells ({where}), criterion {c}{mark}: "
                         + ", ".join(f"{k} {v}" for k, v in tab.counts(c).items()))
        if both:
            differ = int(np.sum(tab.class_eq21 != tab.class_sustained))
            only = int(np.sum((tab.class_eq21 == "recovered")
                              & (tab.class_sustained != "recovered")))
            lines.append(f"  the criteria differ at {differ} cells (recovered by Eq. (21) but "
                         f"not sustained: {only})")
        if self.law_map is not None:
            lines.append("with the recovery law: "
                         + ", ".join(f"{k} {v}" for k, v in self.law_map.counts().items()))
        return "\n".join(lines)


def run_map(aircraft, V, phi_range, gamma_range, *, T: float = 20.0, criterion: str = "eq21",
            model: str = "constant-speed", alpha_stall: float | None = None,
            law: bool = False, workers: int | None = None, scheduler: str | None = None,
            connect_timeout: float = 10.0, progress=None) -> MapRun:
    """Classify the grid V x phi x gamma and, with `law`, fly the recovery law from every cell.

    Parameters
    ----------
    aircraft : Aircraft
    V : list of float
        Speeds [m/s].
    phi_range, gamma_range : tuple
        (start, stop, step) [deg] (:func:`spiralctl.maps.recovery.grid`).
    T : float
        Horizon [s].
    criterion : str
        ``eq21`` or ``sustained`` (the verdict of the ``class`` column).
    model : str
        ``constant-speed`` or ``speed-free``.
    alpha_stall : float or None
        Stall angle of attack [rad] (default the aircraft's).
    law : bool
        Also fly the recovery law (designed once at its design point) from every cell.
    workers : int or None
        Threads of the compiled kernel (default every core).
    scheduler, connect_timeout
        A Dask scheduler's address to run the chunks on, and the seconds to wait for it.
    progress : callable or None
        ``progress(what, n)``: `n` more cells done of the map ``"map"`` or ``"law map"``.

    Raises
    ------
    InputError
        A range that is not one.
    TrimError
        With `law`: the law's design point does not trim for the aircraft.
    """
    import dataclasses

    from .recovery import grid, recovery_map

    phi, gam = grid(*phi_range), grid(*gamma_range)
    mkw = {} if model == "constant-speed" else {"model": model}
    if workers is not None:
        from . import kernel

        kernel.set_threads(workers)
    kw = {"T": T, "criterion": criterion, **mkw}
    if alpha_stall is not None:
        kw["alpha_stall"] = alpha_stall
    if scheduler is not None:
        kw.update(scheduler=scheduler, connect_timeout=connect_timeout)
    else:  # the kernel loads while the cells are trimmed
        from . import kernel

        kernel.prefetch(kernel.map_entries(model == "speed-free"))

    def bar(what):
        return (lambda n: progress(what, n)) if progress is not None else None

    tab = recovery_map(aircraft, np.array(V), np.radians(phi), np.radians(gam),
                       chunk_size=256 if scheduler is not None else 8192,
                       progress=bar("map"), **kw)
    lm = None
    if law:
        from ..law import law as lawmod

        ac_law = aircraft if alpha_stall is None else dataclasses.replace(
            aircraft, alpha_stall=alpha_stall)
        try:
            designed = lawmod.design(ac_law)
        except TrimError as e:
            raise TrimError(f"the recovery law's design point (the Fig. 4 case) does not "
                            f"trim for this aircraft: {e}") from None
        lm = lawmod.law_map(designed, ac_law, np.array(V), np.radians(phi), np.radians(gam),
                            T=T, chunk_size=2048, progress=bar("law map"),
                            criterion=criterion, **mkw)
    return MapRun(aircraft, list(V), tuple(phi_range), tuple(gamma_range), phi, gam, T,
                  criterion, model, tab, lm)
