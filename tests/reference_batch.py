"""The map's search with numpy's batch integrator: a cross-check of the kernel, for tests only.

The search of :func:`spiralctl.maps.recovery.recovery` (the travel step, the
bisection on the stall-limit step, the admissible grid, the beyond-stall
what-if, both criteria from the one search) over n cells at once, every round
of responses integrated together by the numpy batch integrator
(``tests/batch_integrator.py``: the same Dormand-Prince
5(4) as the kernel, written in numpy, with its own events) and the trims solved
by numpy (:func:`spiralctl.model.trim.solve_trim`). It shares no code with
the kernel's search (a bisection of the whole travel in every cell, no
seeding, no lanes), so the two agreeing cell for cell (``tests/maps``) checks
both. Constant-speed model only.
"""

import numpy as np

from spiralctl.analysis import criteria
from batch_integrator import integrate_batch
from spiralctl.codes import (CLASSES, COMPLETED, DECIDED, FAILED, NOT_RECOVERED,
                             NUMERICAL_FAULT, RECOVERED, STALL_LIMITED)
from spiralctl.maps import recovery as rec


class _Best:
    """Per cell, the largest pull meeting a criterion, with its run's numbers."""

    KEYS = ("t", "g", "h", "ht", "a", "n")

    def __init__(self, m):
        self.d = np.full(m, np.nan)
        self.v = {k: np.full(m, np.nan) for k in self.KEYS}
        self.partial = np.zeros(m, bool)  # the best run stopped before T

    def take(self, cell, d, r, ok):
        """Runs i with ok[i] (cell[i], step d[i], BatchResult r): keep larger pulls."""
        got = np.flatnonzero(ok)
        # most negative steps last, so that they win where a cell repeats
        for i in got[np.argsort(-d[got], kind="stable")]:
            c = cell[i]
            if not (self.d[c] <= d[i]):  # NaN: nothing yet
                self.d[c] = d[i]
                self.partial[c] = r.status[i] == DECIDED
                for k, arr in zip(self.KEYS, (r.t_recovery, r.gamma_min, r.height_lost,
                                              r.height_lost_total, r.alpha_max,
                                              r.load_factor_max)):
                    self.v[k][c] = arr[i]

    def forget(self, cells):
        """Nothing kept for `cells` (their latest run replaces what was kept)."""
        self.d[cells] = np.nan
        self.partial[cells] = False
        for k in self.KEYS:
            self.v[k][cells] = np.nan

    def merge(self, other):
        """Keep, per cell, the larger pull of this and `other`."""
        for c in np.flatnonzero(~np.isnan(other.d)):
            if not (self.d[c] <= other.d[c]):
                self.d[c] = other.d[c]
                self.partial[c] = other.partial[c]
                for k in self.KEYS:
                    self.v[k][c] = other.v[k][c]


class _Cells:
    """The trimmed cells of one search and its findings (per criterion: the
    best step, the class, the stall-limited step; per cell: a fault)."""

    def __init__(self, ac, x0, u0, V, P, g0, dT, T, rtol, atol, want_sus):
        self.ac, self.x0, self.u0, self.V, self.P, self.g0 = ac, x0, u0, V, P, g0
        self.dT, self.T, self.rtol, self.atol, self.want_sus = dT, T, rtol, atol, want_sus
        m = V.size
        self.best = {c: _Best(m) for c in criteria.CRITERIA}
        self.lc = {c: np.full(m, -1) for c in criteria.CRITERIA}  # local classes
        if not want_sus:
            self.lc["sustained"][:] = NOT_RECOVERED  # not asked (reported as "")
        self.fault = np.full(m, "", dtype=object)  # why a run failed (never decides alone)
        self.limit = {c: np.full(m, np.nan) for c in criteria.CRITERIA}

    def run(self, sel, d, *, stall=True, decide=False):
        """Integrate cells sel with steps d to T (or until both verdicts are
        known, where `decide`); return the BatchResult."""
        u = np.stack([self.u0[0, sel] + d, self.u0[1, sel], self.u0[2, sel]])
        return integrate_batch(
            self.x0[:, sel], u, self.V[sel], self.P[:, sel] if self.P.ndim == 2 else self.P,
            self.T, alpha_stop=self.ac.alpha_stall if stall else rec._NO_STALL,
            rtol=self.rtol, atol=self.atol, stop_when_decided=decide and self.want_sus,
            stop_at_recovery=decide and not self.want_sus, gamma0=self.g0[sel])

    def consider(self, sel, d, r, mask=None):
        """Keep, per cell and criterion, the largest pull that meets it."""
        mask = np.ones(sel.size, bool) if mask is None else mask
        self.best["eq21"].take(sel, d, r, mask & r.eq21())
        if self.want_sus:
            self.best["sustained"].take(sel, d, r, mask & r.sustained(self.g0[sel]))

    def stall_limit(self, sel, step_tol):
        """The travel step, then the bisection on the stall-limit step, all cells
        together: (the stall-limit steps, the cells whose stall is reachable).
        The verdicts of its runs are not kept, but for the last safe one of each
        cell: the run of its stall-limit step, judged with the grid below it."""
        m = self.V.size
        ds = np.where(~(self.dT < 0), 0.0, np.nan)
        reach = np.zeros(m, bool)
        if not sel.size:
            return ds, reach
        r = self.run(sel, self.dT[sel])
        self.fault[sel[r.status == FAILED]] = "travel step: integrator failed"
        done = r.status == COMPLETED
        self.consider(sel, self.dT[sel], r, mask=done)  # the travel step is the stall limit
        reach[sel[~done]] = True
        ds[sel[done]] = self.dT[sel[done]]
        at_ds = {c: _Best(m) for c in (self.best if self.want_sus else ("eq21",))}
        lo, hi = np.zeros(m), self.dT.copy()
        act = sel[~done]
        while act.size:
            act = act[lo[act] - hi[act] > step_tol]
            if not act.size:
                break
            mid = 0.5 * (lo[act] + hi[act])
            r = self.run(act, mid)
            c = r.status == COMPLETED
            lo[act[c]] = mid[c]
            hi[act[~c]] = mid[~c]  # stalled, or failed: taken as inadmissible
            for cr, b in at_ds.items():
                b.forget(act[c])
                b.take(act, mid, r, c & (r.eq21() if cr == "eq21" else r.sustained(self.g0[act])))
            for i in act[r.status == FAILED]:
                self.fault[i] = self.fault[i] or "stall search: integrator failed"
        ds[reach] = lo[reach]
        for cr, b in at_ds.items():
            self.best[cr].merge(b)
        return ds, reach

    def admissible(self, ds, step_spacing):
        """The admissible steps below the stall limit, stopped once both verdicts are known."""
        live = np.flatnonzero(ds < 0)
        if not live.size:
            return
        mm = np.array([rec._n_between(v, step_spacing) for v in ds[live]])
        cell = np.repeat(live, mm - 1)
        if not cell.size:
            return
        k = np.concatenate([np.arange(1, q) for q in mm])
        d = ds[cell] * k / mm[np.searchsorted(live, cell)]
        keep = ~((d >= self.best["eq21"].d[cell]) & (d >= self.best["sustained"].d[cell]))
        cell, d = cell[keep], d[keep]
        if cell.size:
            r = self.run(cell, d, decide=True)
            self.consider(cell, d, r)
            for i in cell[np.isnan(r.t_recovery) & (r.status == FAILED)]:
                self.fault[i] = self.fault[i] or "a tested step: integrator failed"

    def beyond_stall(self, ds, step_spacing):
        """Would a pull beyond the stall recover? The classes still open."""
        lc = self.lc
        what = np.flatnonzero((lc["eq21"] < 0) | (lc["sustained"] < 0))
        if not what.size:
            return
        mm = np.array([rec._n_between(self.dT[i] - ds[i], step_spacing) for i in what])
        cell = np.repeat(what, mm)
        k = np.concatenate([np.arange(1, q + 1) for q in mm])
        d = ds[cell] + (self.dT[cell] - ds[cell]) * k / np.repeat(mm, mm)
        r = self.run(cell, d, stall=False, decide=True)
        got = {"eq21": r.eq21(), "sustained": r.sustained(self.g0[cell]) if self.want_sus
               else np.zeros(cell.size, bool)}
        wfault = np.zeros(self.V.size, bool)
        wfault[cell[np.isnan(r.t_recovery) & (r.status == FAILED)]] = True
        for c in lc:
            # smallest pull (largest d) that would recover, per cell
            for c_, d_ in zip(cell[got[c]], d[got[c]]):
                if not (self.limit[c][c_] >= d_):
                    self.limit[c][c_] = d_
            lc[c][(lc[c] < 0) & ~np.isnan(self.limit[c])] = STALL_LIMITED
            lc[c][(lc[c] < 0) & wfault] = NUMERICAL_FAULT
            lc[c][lc[c] < 0] = NOT_RECOVERED
        for i in np.flatnonzero(wfault):
            self.fault[i] = self.fault[i] or "a beyond-stall step: integrator failed"


def classify_cells(aircraft, V, phi, gamma, *, T=rec.T_DEFAULT, alpha_stall=None,
                   step_tol=rec.STEP_TOL, step_spacing=rec.STEP_SPACING, rtol=1e-6,
                   atol=1e-8, criterion="eq21", both=None):
    """:func:`spiralctl.maps.recovery.classify_cells` (constant-speed model, the
    aircraft's parameters) by numpy: the same arguments and CellTable."""
    want_sus = (criterion == "sustained") if both is None else bool(both) or (
        criterion == "sustained")
    ac = rec._with_stall(aircraft, alpha_stall)
    V, phi, gamma, Pfull = rec.cells_of(ac, V, phi, gamma)
    n = V.size
    z, cls, reason = rec.trim_cells(ac, V, phi, gamma, P=Pfull, engine="numpy")
    ok = np.flatnonzero(cls < 0)
    x0, u0 = rec.trim_states(z[:, ok], phi[ok])
    dT = rec._travel_step(ac, u0[0])
    s = _Cells(ac, x0, u0, V[ok], Pfull, gamma[ok], dT, T, rtol, atol, want_sus)
    no_pull = ~(dT < 0)
    for c in s.lc:
        s.lc[c][no_pull] = NOT_RECOVERED
    ds, reach = s.stall_limit(np.flatnonzero(~no_pull), step_tol)
    s.admissible(ds, step_spacing)
    for c in s.lc:
        lc = s.lc[c]
        lc[(lc < 0) & ~np.isnan(s.best[c].d)] = RECOVERED
        lc[(lc < 0) & (s.fault != "")] = NUMERICAL_FAULT
        lc[(lc < 0) & ~reach] = NOT_RECOVERED
    s.beyond_stall(ds, step_spacing)
    # the whole run of each reported Eq. (21) step that stopped early: its height
    # lost and peaks over [0, T]
    b = s.best["eq21"]
    redo = np.flatnonzero((s.lc["eq21"] == RECOVERED) & b.partial)
    if redo.size:
        r = s.run(redo, b.d[redo])
        b.v["ht"][redo] = np.maximum(0.0, r.height_lost_total)
        b.v["a"][redo], b.v["n"][redo] = r.alpha_max, r.load_factor_max
    main = s.lc[criterion]
    cls_main = cls.copy()
    cls_main[ok] = main
    note = np.where(no_pull, "trim elevator at its nose-up travel limit", "")
    reason[ok] = np.where(main == NUMERICAL_FAULT, s.fault, note)
    out = {k: np.full(n, np.nan) for k in ("step", "stall_step", "t_recovery", "gamma_min",
                                           "height_lost", "height_lost_total", "alpha_max",
                                           "load_factor_max", "V_max")}
    out["stall_step"][ok] = ds
    b = s.best[criterion]
    out["step"][ok] = np.where(main == RECOVERED, b.d,
                               np.where(main == STALL_LIMITED, s.limit[criterion], np.nan))
    for key, k in (("t_recovery", "t"), ("gamma_min", "g"), ("height_lost", "h"),
                   ("height_lost_total", "ht"), ("alpha_max", "a"), ("load_factor_max", "n")):
        out[key][ok] = np.where(main == RECOVERED, b.v[k], np.nan)
    out["V_max"][ok] = np.where(main == RECOVERED, V[ok], np.nan)  # constant speed
    names = np.asarray(CLASSES, dtype=object)
    by = {}
    for c in s.lc:
        cc = cls.copy()
        cc[ok] = s.lc[c]
        by["class_" + c] = names[cc]
    if not want_sus:
        by["class_sustained"] = np.full(n, "", dtype=object)
    return rec.CellTable(V=V, phi=phi, gamma=gamma, classification=names[cls_main],
                         reason=reason, T=float(T), alpha_stall=float(ac.alpha_stall),
                         criterion=criterion, **by, **out)
