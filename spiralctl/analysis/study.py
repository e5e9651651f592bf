"""The paper's missing data, bounded by what the paper says.

The OCR copy of Appendix A lost two numbers: the directional stability
``Cnb`` (absent) and the alpha term of ``Cnr`` (illegible); the stall angle
and the horizon T of Eq. (21) are not given either. This module draws
readings of these four unknowns and keeps the ones consistent with every
statement the paper makes about its aircraft:

- S1: the Fig. 4 case dives: V = 35 m/s, phi0 = 40 deg, gamma0 = -11.5 deg
  and a -5 deg elevator step is not recovered (Sec. III, Fig. 4);
- S2: the Fig. 5 case recovers: the same pull from gamma0 = -0.5 deg meets
  Eq. (21) (Fig. 5);
- S3: recovery is harder with bank: at every gamma0 of the map, no cell
  recovers at a bank above a cell that does not (Figs. 6-7);
- S4: recovery is harder on a steeper glide: the boundary bank does not grow
  as gamma0 falls (Fig. 6);
- S5: recovery is harder at lower speed: the non-recovery domain at 30 m/s
  contains the one at 35 m/s (Fig. 7);
- S6: the spiral is divergent: Cs < 0 (Eq. 17) at the Fig. 4 trim.

S1, S2 and S6 are checked per reading exactly; S3-S5 on a coarse map at 30
and 35 m/s (the map engine of :mod:`spiralctl.maps.recovery`, with per-cell
parameters). Each statement is judged by the paper's Eq. (21); S1 and S2 are
also reported by the sustained criterion (:mod:`spiralctl.analysis.criteria`).

:func:`study` returns the readings with their verdicts; the consistent set,
its ranges, the percentile bands of the boundary over it and the spiral's
time to double (the handling-qualities view of the same data) are what the
documentation and ``spiralctl reproduce`` show.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..aircraft.aircraft_file import Aircraft
from ..maps.recovery import NON_RECOVERY

__all__ = ["UNKNOWNS", "Reading", "StudyResult", "draw_readings", "study"]

#: The unknowns and the ranges drawn: name -> (low, high, unit shown).
#: Cnb: a light aircraft's usual 0.03-0.10 per rad (the shipped 0.065 mid-range);
#: Cnr_1: the alpha term of Cnr, either sign, up to 0.4 per rad^2; alpha_stall in
#: 13-18 deg; the horizon T of Eq. (21) in 10-40 s.
UNKNOWNS = {"Cnb": (0.03, 0.10, "1/rad"), "Cnr_1": (-0.4, 0.4, "1/rad^2"),
            "alpha_stall": (13.0, 18.0, "deg"), "T": (10.0, 40.0, "s")}
STATEMENTS = ("S1", "S2", "S3", "S4", "S5", "S6")


@dataclass(frozen=True)
class Reading:
    """One reading of the unknowns (SI: alpha_stall in rad)."""

    Cnb: float
    Cnr_1: float
    alpha_stall: float
    T: float

    def apply(self, aircraft: Aircraft) -> Aircraft:
        cnr = list(aircraft.aero["Cnr"]) + [0.0]
        cnr = [cnr[0], self.Cnr_1] + cnr[2:-1]
        ac = aircraft.with_derivatives(Cnb=[self.Cnb] + list(aircraft.aero["Cnb"][1:]),
                                       Cnr=cnr)
        return dataclasses.replace(ac, alpha_stall=float(self.alpha_stall))


def draw_readings(n: int, seed: int = 0) -> list[Reading]:
    """`n` readings by Latin-hypercube sampling of :data:`UNKNOWNS` (uniform)."""
    from scipy.stats import qmc

    from ..validate import check_size, integer

    check_size(integer(n, "n", lo=1), "variants", f"{n} readings drawn")
    seed = integer(seed, "seed", lo=0)
    u = qmc.LatinHypercube(d=len(UNKNOWNS), seed=seed).random(n)
    lo = np.array([v[0] for v in UNKNOWNS.values()])
    hi = np.array([v[1] for v in UNKNOWNS.values()])
    x = lo + u * (hi - lo)
    return [Reading(Cnb=r[0], Cnr_1=r[1], alpha_stall=math.radians(r[2]), T=r[3]) for r in x]


@dataclass(frozen=True)
class StudyResult:
    """Readings, their verdicts on S1-S6, and their maps' boundaries.

    Attributes
    ----------
    readings : list of Reading
    holds : ndarray of bool, shape (n, 6)
        Statement k holds for reading i.
    fig4_sustained, fig5_sustained : ndarray of bool, shape (n,)
        The Fig. 4 and Fig. 5 verdicts by the sustained criterion.
    t_double : ndarray, shape (n,)
        Time to double of the wings-level spiral at 35 m/s, gamma = -5 deg
        [s] (inf when it converges).
    gamma_grid : ndarray
        gamma0 of the maps [rad].
    boundary : ndarray, shape (n, 2, n_gamma)
        Boundary bank at 30 and 35 m/s [rad] (NaN: none in the grid).
    """

    readings: list
    holds: np.ndarray
    fig4_sustained: np.ndarray
    fig5_sustained: np.ndarray
    t_double: np.ndarray
    gamma_grid: np.ndarray
    boundary: np.ndarray

    @property
    def consistent(self) -> np.ndarray:
        """Readings for which every statement holds."""
        return np.all(self.holds, axis=1)

    def ranges(self) -> dict:
        """name -> (min, max) of each unknown over the consistent set (deg for the stall)."""
        ok = self.consistent
        out = {}
        for k in UNKNOWNS:
            v = np.array([getattr(r, k) for r in self.readings])[ok]
            if k == "alpha_stall":
                v = np.degrees(v)
            out[k] = (float(v.min()), float(v.max())) if v.size else (math.nan, math.nan)
        return out


def _boundary(cls2d, phi):
    """Smallest bank not recovered per gamma (cls2d shape (n_phi, n_gamma))."""
    nonrec = np.isin(cls2d, NON_RECOVERY)
    out = np.full(cls2d.shape[1], np.nan)
    for j in range(cls2d.shape[1]):
        i = np.flatnonzero(nonrec[:, j])
        if i.size:
            out[j] = phi[i[0]]
    return out


def _monotone_in_bank(cls2d) -> bool:
    """No recovered cell at a larger bank than a not-recovered one (per gamma)."""
    for j in range(cls2d.shape[1]):
        col = cls2d[:, j]
        bad = np.isin(col, NON_RECOVERY)
        if bad.any() and np.any(col[np.argmax(bad):] == "recovered"):
            return False
    return True


def study(aircraft: Aircraft, readings, *, phi_deg=(0.0, 70.0, 5.0),
          gamma_deg=(-25.0, 0.0, 2.5)) -> StudyResult:
    """Judge every reading against S1-S6 (see the module docstring).

    Parameters
    ----------
    aircraft : Aircraft
        The shipped aircraft (its other data fixed).
    readings : list of Reading
    phi_deg, gamma_deg : (start, stop, step)
        The coarse map of S3-S5 [deg].
    """
    from ..errors import TrimError
    from ..maps.recovery import classify_cells, grid
    from ..model.trim import trim
    from .modes import mode_table
    from .simulate import simulate

    from ..errors import InputError
    from ..validate import instance, triple

    instance(aircraft, "aircraft", Aircraft)
    if isinstance(readings, (str, bytes, dict)) or not hasattr(readings, "__len__") or \
            not all(isinstance(r, Reading) for r in readings):
        raise InputError("readings must be a list of Reading (from draw_readings())")
    phi_deg, gamma_deg = triple(phi_deg, "phi_deg"), triple(gamma_deg, "gamma_deg")
    phi, gam = np.radians(grid(*phi_deg)), np.radians(grid(*gamma_deg))
    n = len(readings)
    holds = np.zeros((n, len(STATEMENTS)), bool)
    bnd = np.full((n, 2, gam.size), np.nan)
    f4s, f5s, tdbl = np.zeros(n, bool), np.zeros(n, bool), np.full(n, np.nan)
    for i, rd in enumerate(readings):
        ac = rd.apply(aircraft)
        try:
            t4 = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
            r4 = simulate(t4, math.radians(-5), rd.T)
            t5 = trim(ac, 35.0, math.radians(40), math.radians(-0.5))
            r5 = simulate(t5, math.radians(-5), rd.T)
        except TrimError:
            continue
        holds[i, 0] = not r4.recovered
        holds[i, 1] = r5.recovered
        f4s[i], f5s[i] = r4.sustained, r5.sustained
        holds[i, 5] = t4.Cs < 0
        try:
            lvl = trim(ac, 35.0, 0.0, math.radians(-5))
            sp = [m for m in mode_table(lvl).modes if m.name == "spiral"]
            lam = sp[0].eigenvalue.real if sp else math.nan
            tdbl[i] = math.log(2) / lam if lam > 0 else math.inf
        except TrimError:
            pass
        maps = []
        for V in (30.0, 35.0):
            Vg, Pg, Gg = (a.ravel() for a in np.meshgrid([V], phi, gam, indexing="ij"))
            tab = classify_cells(ac, Vg, Pg, Gg, T=rd.T)
            maps.append(tab.classification.reshape(phi.size, gam.size))
        for k, c2 in enumerate(maps):
            bnd[i, k] = _boundary(c2, phi)
        holds[i, 2] = all(_monotone_in_bank(c2) for c2 in maps)
        b35 = bnd[i, 1]
        fin = np.isfinite(b35)
        # S4: going to steeper glides (decreasing gamma), the boundary does not grow
        holds[i, 3] = bool(np.all(np.diff(b35[fin]) >= -1e-12))
        nr30 = np.isin(maps[0], NON_RECOVERY)
        nr35 = np.isin(maps[1], NON_RECOVERY)
        holds[i, 4] = bool(np.all(nr30 | ~nr35 | (maps[0] == "trim_infeasible")))
    return StudyResult(readings=list(readings), holds=holds, fig4_sustained=f4s,
                       fig5_sustained=f5s, t_double=tdbl, gamma_grid=gam, boundary=bnd)
