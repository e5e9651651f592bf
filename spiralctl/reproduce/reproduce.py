"""The paper reproduced: every figure and table of the analysis, into one folder.

``spiralctl reproduce --out DIR`` runs :func:`reproduce`: each entry of
:data:`REGISTRY` is a :class:`Producer` (name, title, function) whose
function writes its figures and tables into DIR and returns their paths;
an ``index.html`` then shows them all, in the order of the paper [1]_.

Adding a figure is one entry in :data:`REGISTRY`. A producer lists the
modules it needs in ``requires``; while one of them is not importable
(an optional dependency missing) the producer is skipped and the index says so,
which is not an error. A producer with ``func=None`` is a planned figure
that nobody has written yet, shown in the index as such.

The small analyses behind the figures that no other module owns are here:
:func:`spiral_coefficient_grid` (Cs of Eq. 17 over speed and bank) and
:func:`event_phases` (the phase boundaries of Sec. III, for Fig. 3).

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a
   Spiral Dive, Secs. III-IV, Figs. 2-9, Eq. (17) (full reference: the model
   reference, section The paper).
"""

from __future__ import annotations

import csv
import html
import math
import time
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..aircraft.aircraft_file import Aircraft, default_aircraft
from ..errors import InputError, SpiralctlError
from ..io.output import OutputError, cannot_write

__all__ = [
    "Producer",
    "Outcome",
    "Report",
    "REGISTRY",
    "CsGrid",
    "ReproduceError",
    "FIG4",
    "FIG5",
    "reproduce",
    "write_index",
    "spiral_coefficient_grid",
    "event_phases",
    "horizon_boundaries",
]

#: The paper's Fig. 4 case: V [m/s], phi0 [deg], gamma0 [deg], elevator step [deg].
FIG4 = {"V": 35.0, "phi_deg": 40.0, "gamma_deg": -11.5, "de_deg": -5.0}
#: The paper's Fig. 5 case: the same pull from a shallower glide.
FIG5 = {"V": 35.0, "phi_deg": 40.0, "gamma_deg": -0.5, "de_deg": -5.0}
#: Horizon of the responses [s] (the model reference, section Responses).
T_RESPONSE = 20.0


class ReproduceError(SpiralctlError):
    """The output folder cannot be used, or a producer failed."""


@dataclass(frozen=True)
class Producer:
    """One figure or table of the paper's analysis.

    Attributes
    ----------
    name : str
        Short identifier, also the stem of its files (``fig4_spiral_dive``).
    title : str
        Heading in the index, naming the paper figure (``Figure 4: ...``).
    func : callable or None
        ``func(outdir: Path, aircraft: Aircraft) -> list[Path]``: writes the
        files into `outdir` and returns them. None: planned, not written yet.
    requires : tuple of str
        Modules that must be importable (e.g. ``"spiralctl.maps.recovery"``).
    source : str
        The module (and function) it comes from, for the index.
    captions : dict
        PNG file name -> caption shown under the figure in the index: what the
        figure shows, in a sentence or three. A PNG without one gets the title.
    needs_drag : bool
        It flies the speed-free model, which needs the aircraft's drag model:
        skipped (and the index says why) for an aircraft without one.
    """

    name: str
    title: str
    func: Callable[[Path, Aircraft], list] | None
    requires: tuple[str, ...] = ()
    source: str = ""
    captions: dict = field(default_factory=dict, compare=False)
    needs_drag: bool = False


@dataclass(frozen=True)
class Outcome:
    """What one producer did: files written, or why it was skipped or failed."""

    producer: Producer
    files: tuple[Path, ...] = ()
    skipped: str | None = None
    error: str | None = None
    seconds: float = 0.0


@dataclass(frozen=True)
class Report:
    """The result of :func:`reproduce`."""

    outdir: Path
    index: Path
    outcomes: tuple[Outcome, ...] = field(default_factory=tuple)
    seconds: float = 0.0

    @property
    def failed(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.error]

    @property
    def files(self) -> list[Path]:
        return [f for o in self.outcomes for f in o.files]

    @property
    def error(self) -> ReproduceError | None:
        """The producers that failed, as one error naming each and why (None if none did)."""
        if not self.failed:
            return None
        return ReproduceError("; ".join(f"{o.producer.name} failed: {o.error}"
                                        for o in self.failed))

    def to_dict(self) -> dict:
        """Time, folder, and per producer its files, skip, error and time; the error of
        the run if a producer failed: the JSON of ``spiralctl reproduce``."""
        err = self.error
        return {"time_s": self.seconds, "outdir": str(self.outdir),
                "producers": [{"name": o.producer.name, "title": o.producer.title,
                               "files": [str(f) for f in o.files], "skipped": o.skipped,
                               "error": o.error, "time_s": o.seconds} for o in self.outcomes],
                **({"error": {"type": type(err).__name__, "message": str(err)}}
                   if err else {})}

    def to_text(self) -> str:
        """How many files and figures were written and skipped, and the index: the text of
        ``spiralctl reproduce``."""
        done = [o for o in self.outcomes if o.files]
        skipped = [o for o in self.outcomes if o.skipped]
        return (f"wrote {len(self.files)} files for {len(done)} figures/tables in "
                f"{self.seconds:.1f} s; {len(skipped)} skipped (see the index)\n"
                f"wrote {self.index}")


# -- analyses that no other module owns ---------------------------------------

@dataclass(frozen=True)
class CsGrid:
    """Cs (Eq. 17) at the trim angle of attack on a grid of bank and speed.

    Attributes
    ----------
    V : ndarray, shape (nV,)
        Speeds [m/s].
    phi : ndarray, shape (nphi,)
        Bank angles [rad].
    gamma : float
        Flight-path angle of every trim [rad].
    alpha : ndarray, shape (nphi, nV)
        Trim angle of attack [rad]; NaN where there is no trim below the stall.
    Cs : ndarray, shape (nphi, nV)
        Spiral stability coefficient [-]; NaN where alpha is NaN.
    alpha_stall : float
        The aircraft's stall angle of attack [rad].
    """

    V: np.ndarray
    phi: np.ndarray
    gamma: float
    alpha: np.ndarray
    Cs: np.ndarray
    alpha_stall: float


def spiral_coefficient_grid(aircraft: Aircraft, V, phi, gamma: float) -> CsGrid:
    """Spiral stability coefficient of the gliding turn over speed and bank.

    Trims every (phi, V) pair at `gamma` with the vectorised Newton solve
    and evaluates Eq. (17) of [1]_ at the trim angle of attack (Clr, and so
    Cs, depend on alpha). A trim that does not converge, or needs alpha at
    or above alpha_stall, is NaN.

    .. math:: C_s = C_{l_\\beta} C_{n_r} - C_{n_\\beta} C_{l_r}(\\alpha_0)

    Parameters
    ----------
    aircraft : Aircraft
    V : array_like, shape (nV,)
        Speeds [m/s].
    phi : array_like, shape (nphi,)
        Bank angles [rad].
    gamma : float
        Flight-path angle [rad].

    Returns
    -------
    CsGrid

    Examples
    --------
    >>> import math
    >>> g = spiral_coefficient_grid(default_aircraft(), [30.0, 40.0], [math.radians(40)],
    ...                             math.radians(-5))
    >>> bool(g.Cs[0, 0] < g.Cs[0, 1] < 0)   # negative, more negative at lower speed
    True
    """
    from ..model.trim import TRIM_TOL, check_condition, solve_trim
    from ..validate import instance, reals

    instance(aircraft, "aircraft", Aircraft)
    V = reals(V, "V").ravel()
    phi = reals(phi, "phi").ravel()
    check_condition(V, phi, gamma)
    if np.ndim(gamma):
        raise InputError(f"gamma must be one number, got shape {np.shape(gamma)}")
    VV, PP = np.meshgrid(V, phi)
    z, res, _its = solve_trim(aircraft, VV.ravel(), PP.ravel(), gamma)
    alpha = z[0].reshape(VV.shape)
    ok = (res.reshape(VV.shape) < TRIM_TOL) & (alpha < aircraft.alpha_stall)
    alpha = np.where(ok, alpha, np.nan)
    Cs = np.where(ok, aircraft.spiral_coefficient(np.where(ok, alpha, 0.0)), np.nan)  # [1] Eq. (17)
    return CsGrid(V=V, phi=phi, gamma=float(gamma), alpha=alpha, Cs=Cs,
                  alpha_stall=aircraft.alpha_stall)


def event_phases(resp, band: float = 0.1, hold: float = 1.0) -> tuple[float, float]:
    """Boundaries of the three phases of Sec. III of [1]_ in a response [s].

    Phase A (fast longitudinal motion) ends when alpha has reached the
    longitudinal quasi-equilibrium alpha1 (alpha' = q' = 0 with the lateral
    states frozen at trim and the stepped elevator, the model reference, section
    Linearisations):
    the first time from which alpha stays within ``band`` of the change
    alpha1 - alpha0 for ``hold`` seconds. Phase C (combined kinematic
    response) is taken to start at the maximum of gamma, after which the
    descent steepens; phase B (divergent lateral motion) lies between.

    Parameters
    ----------
    resp : Response
        Response to an elevator step.
    band : float
        Tolerance as a fraction of alpha1 - alpha0 [-].
    hold : float
        How long alpha must stay in the band [s].

    Returns
    -------
    t_a, t_c : float
        End of phase A and start of phase C [s] (t_c >= t_a).
    """
    from ..analysis.simulate import Response
    from ..model.trim import longitudinal_quasi_equilibrium
    from ..validate import instance, positive

    instance(resp, "resp", Response, "a Response (from simulate())")
    band, hold = positive(band, "band"), positive(hold, "hold", unit="s")
    turn = resp.turn
    u = turn.u.copy()
    u[0] += resp.d_delta_e
    a1 = longitudinal_quasi_equilibrium(turn.aircraft, turn.x, u, turn.V)[0]
    inside = np.abs(resp.alpha - a1) <= band * abs(a1 - turn.alpha)
    dt = float(np.median(np.diff(resp.t)))
    n_hold = max(1, int(round(hold / dt)))
    t_a = float(resp.t[-1])
    for i in range(len(inside) - n_hold):
        if inside[i:i + n_hold].all():
            t_a = float(resp.t[i])
            break
    after = resp.t >= t_a
    t_c = float(resp.t[after][np.argmax(resp.gamma[after])])
    return t_a, t_c


# -- producers ------------------------------------------------------------------

def _turn(aircraft, case):
    from ..model.trim import trim

    return trim(aircraft, case["V"], math.radians(case["phi_deg"]),
                math.radians(case["gamma_deg"]))


def _response(aircraft, case, T=T_RESPONSE):
    from ..analysis.simulate import simulate

    return simulate(_turn(aircraft, case), math.radians(case["de_deg"]), T)


def _write_csv(path: Path, header: Sequence[str], rows) -> Path:
    from ..io.output import write_csv

    return write_csv(path, header, rows, "--out")


#: The recovery law's eigenvalue sets as the index names them (as ``recover`` does).
_EIG_NAMES = {
    "open_lateral": "lateral design model, open loop (A)",
    "lateral": "lateral design model, closed loop (A - B K)",
    "open_short_period": "elevator design model (alpha, q), open loop",
    "short_period": "elevator design model (alpha, q, integral), closed loop",
    "open_full": "full linear airframe, open loop, at the design turn",
    "full": "full linear airframe + servos + integrator, closed loop, at the design turn",
}


def _fig2(outdir: Path, aircraft: Aircraft) -> list[Path]:
    from ..analysis.simulate import simulate
    from ..plotting.plotting import flight_path_figure, save

    turn = _turn(aircraft, FIG4)
    period = 2 * math.pi / abs(turn.psi_dot)
    steady = simulate(turn, 0.0, 1.1 * period)
    dive = _response(aircraft, FIG4)
    fig = flight_path_figure(
        [steady, dive],
        labels=[f"equilibrium gliding turn ({1.1 * period:.0f} s)",
                f"after a {FIG4['de_deg']:g} deg elevator step ({T_RESPONSE:g} s)"],
        cylinder_radius=turn.turn_radius)
    png = outdir / "fig2_flight_path.png"
    save(fig, png)
    return [png]


def _fig3(outdir: Path, aircraft: Aircraft) -> list[Path]:
    from ..plotting.plotting import events_figure, save

    resp = _response(aircraft, FIG4)
    t_a, t_c = event_phases(resp)
    png = outdir / "fig3_flow_of_events.png"
    save(events_figure(resp, t_a, t_c), png)
    return [png]


def _response_producer(case, fig, stem, what):
    def produce(outdir: Path, aircraft: Aircraft) -> list[Path]:
        from ..errors import TrimError
        from ..model.trim import steady_state
        from ..plotting.plotting import response_figure, save, verdict_text

        resp = _response(aircraft, case)
        try:
            ss = steady_state(resp.turn, math.radians(case["de_deg"]))
        except TrimError:
            ss = None
        title = (f"Paper Fig. {fig}: {what} ({case['de_deg']:g} deg elevator step, "
                 f"V = {case['V']:g} m/s, phi0 = {case['phi_deg']:g} deg, gamma0 = "
                 f"{case['gamma_deg']:g} deg)\n{verdict_text(resp)}")
        png = outdir / f"{stem}.png"
        save(response_figure(resp, title=title, steady=ss), png)
        deg = np.degrees
        rows = [
            ("status", resp.status, ""),
            ("gamma min", f"{deg(resp.gamma.min()):.4g}", "deg"),
            ("gamma max", f"{deg(resp.gamma.max()):.4g}", "deg"),
            ("phi final", f"{deg(resp.phi[-1]):.4g}", "deg"),
            ("alpha max", f"{deg(resp.alpha.max()):.4g}", "deg"),
            ("load factor max", f"{resp.load_factor.max():.4g}", "-"),
            ("recovered (Eq. 21)", str(resp.recovered), ""),
            ("t* (Eq. 21)", "-" if resp.t_recovery is None else f"{resp.t_recovery:.4g}", "s"),
            ("sustained", str(resp.sustained), ""),
            ("height lost to t* (or the end)", f"{resp.height_lost:.4g}", "m"),
            ("height lost over the run", f"{resp.height_lost_total:.4g}", "m"),
        ]
        if ss is not None:
            zeta, wn = ss.slow_mode()
            rows += [("post-pull equilibrium gamma", f"{deg(ss.gamma):.4g}", "deg"),
                     ("post-pull equilibrium phi", f"{deg(ss.phi):.4g}", "deg"),
                     ("post-pull equilibrium alpha", f"{deg(ss.alpha):.4g}", "deg"),
                     ("post-pull equilibrium stable", str(ss.stable), ""),
                     ("its slowest mode: damping ratio", f"{zeta:.3g}", "-"),
                     ("its slowest mode: natural frequency", f"{wn:.3g}", "rad/s")]
        summary = _write_csv(outdir / f"{stem}_summary.csv", ["quantity", "value", "unit"], rows)
        return [png, summary]

    return produce


def _fig8_9(outdir: Path, aircraft: Aircraft) -> list[Path]:
    from ..analysis.linear import compare_linear
    from ..plotting.plotting import linear_comparison_figure, save

    cmp = compare_linear(_turn(aircraft, FIG4), math.radians(FIG4["de_deg"]), T_RESPONSE)
    png8 = outdir / "fig8_linear_about_turn.png"
    save(linear_comparison_figure(cmp, "turn"), png8)
    png9 = outdir / "fig9_linear_about_quasi_equilibrium.png"
    save(linear_comparison_figure(cmp, "qe"), png9)
    table = _write_csv(outdir / "fig8_9_linear_models_rms.csv",
                       ["linear model", "RMS error of gamma over 0-10 s [deg]"],
                       [("about the gliding turn (Fig. 8)",
                         f"{math.degrees(cmp.rms['turn']['gamma']):.3g}"),
                        ("about the longitudinal quasi-equilibrium (Fig. 9)",
                         f"{math.degrees(cmp.rms['qe']['gamma']):.3g}")])
    return [png8, png9, table]


def _mode_table(outdir: Path, aircraft: Aircraft) -> list[Path]:
    from ..analysis.modes import mode_table

    d = mode_table(_turn(aircraft, FIG4)).as_dict()
    cols = ("name", "real_1_s", "imag_rad_s", "wn_rad_s", "zeta", "period_s", "time_constant_s",
            "t_half_s", "t_double_s", "dominant")
    fmt = lambda v: ("" if v is None else ", ".join(v) if isinstance(v, list)  # noqa: E731
                     else f"{v:.4g}" if isinstance(v, float) else str(v))
    rows = [[fmt(m.get(c)) for c in cols] for m in d["modes"]]
    modes = _write_csv(outdir / "mode_table.csv",
                       ["mode", "real [1/s]", "imag [rad/s]", "wn [rad/s]", "zeta [-]",
                        "period [s]", "time constant [s]", "t_half [s]", "t_double [s]",
                        "dominant states"], rows)
    coeff = _write_csv(outdir / "mode_table_coefficients.csv", ["quantity", "value", "unit"],
                       [(*_COEFF_NAMES.get(k, (k, ""))[:1], fmt(float(v)) if v is not None
                         else "", _COEFF_NAMES.get(k, (k, ""))[1])
                        for k, v in d.items() if k != "modes"])
    return [modes, coeff]


#: The mode table's coefficients as the index shows them: key -> (name, unit).
_COEFF_NAMES = {
    "V": ("speed V", "m/s"), "V_m_s": ("speed V", "m/s"),
    "phi_deg": ("bank phi0", "deg"), "gamma_deg": ("glide angle gamma0", "deg"),
    "alpha_deg": ("angle of attack alpha", "deg"),
    "Cs": ("spiral stability coefficient Cs (Eq. 17)", "-"),
    "Cl_alpha": ("Cl_alpha (Eq. 13)", "1/rad"),
    "separation_ratio": ("time-scale separation, min |lambda| fast / max |lambda| slow", "-"),
}

#: The grid of paper Figs. 6-7: speeds [m/s], bank and glide ranges [deg] (start, stop, step).
MAP_SPEEDS = (30.0, 35.0)
MAP_PHI_DEG = (0.0, 70.0, 1.0)
MAP_GAMMA_DEG = (-25.0, 0.0, 0.5)
_MAP_CACHE: dict = {}


def _map_table(aircraft: Aircraft):
    """Both speeds' maps, computed once per aircraft and shared by Figs. 6 and 7."""
    from ..maps.recovery import grid, recovery_map

    key = tuple(aircraft.param_vector()) + (aircraft.alpha_stall,)
    if key not in _MAP_CACHE:
        _MAP_CACHE.clear()
        _MAP_CACHE[key] = recovery_map(aircraft, MAP_SPEEDS, grid(*np.radians(MAP_PHI_DEG)),
                                       grid(*np.radians(MAP_GAMMA_DEG)), both=True)
    return _MAP_CACHE[key]


def _map_producer(speeds, stem):
    def produce(outdir: Path, aircraft: Aircraft) -> list[Path]:
        import dataclasses

        from ..io.csvfile import write_columns
        from ..maps.recovery import RECOVERY_FIELDS
        from ..plotting.plotting import map_figure, save

        tab = _map_table(aircraft)
        sel = np.isin(tab.V, speeds)
        sub = dataclasses.replace(tab, **{k: getattr(tab, k)[sel] for k in RECOVERY_FIELDS})
        png = outdir / f"{stem}.png"
        save(map_figure(sub), png)
        cols = sub.columns(degrees=True)
        csv_path = write_columns(outdir / f"{stem}.csv", cols)  # as map --out writes it
        counts = _write_csv(outdir / f"{stem}_counts.csv", ["V [m/s]"] + [f"{c.replace('_', ' ')} [cells]" for c in sub.counts()], [
            [f"{v:g}"] + [int(np.sum((sub.V == v) & (sub.classification == c)))
                          for c in sub.counts()] for v in speeds])
        return [png, counts, csv_path]

    return produce


#: The Cnb family of the sensitivity figure (start, stop, step) and its coarser grid [deg].
CNB_VALUES = (0.04, 0.09, 0.01)
CNB_PHI_DEG = (0.0, 60.0, 2.0)
CNB_GAMMA_DEG = (-25.0, 0.0, 1.0)


def _cnb(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """Cnb, missing from the paper's table (the model reference, section Data), varied."""
    import shutil

    from ..maps.recovery import grid
    from ..plotting.plotting import plot_sweep
    from ..sweep.executors import run_sweep
    from ..sweep.store import boundary, load
    from ..sweep.variants import SweepSpec, Variant, variants_vary

    variants = [Variant("nominal")] + variants_vary(aircraft, "Cnb", grid(*CNB_VALUES))
    spec = SweepSpec(aircraft, np.array([35.0]), np.radians(grid(*CNB_PHI_DEG)),
                     np.radians(grid(*CNB_GAMMA_DEG)), variants=variants)
    work = outdir / "cnb_sweep"
    if work.exists():
        shutil.rmtree(work)
    run_sweep(spec, work)
    res = load(work)
    png = outdir / "cnb_sensitivity.png"
    plot_sweep(res, png, kind="family")
    rows = []
    for vi, v in enumerate(variants):
        g, phi_b = boundary(res, vi)
        rows.append([v.label] + ["" if not np.isfinite(b) else f"{math.degrees(b):g}"
                                 for b in phi_b])
    table = _write_csv(outdir / "cnb_sensitivity_boundary.csv",
                       ["variant"]
                       + [f"phi_b [deg] at gamma0 = {math.degrees(x):g} deg" for x in g],
                       rows)
    # (the sweep's store, its parts verified when loaded: spiralctl.sweep.store.load(work))
    return [png, table, work / "manifest.json"]


def _law(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """The Fig. 4 case flown by elevator only and by the recovery law."""
    from ..law import law as lawmod
    from ..law.case import recovery_case
    from ..plotting.plotting import plot_recovery

    case = recovery_case(_turn(aircraft, FIG4), math.radians(FIG4["de_deg"]), T_RESPONSE)
    elev, flown = case.elevator_only, case.flown
    png = outdir / "recovery_law.png"
    plot_recovery([elev, flown], [f"elevator only ({FIG4['de_deg']:+g} deg step)",
                                  "recovery law"], png, alpha_stall=aircraft.alpha_stall,
                  title=(f"Beyond the paper: the Fig. 4 case (V = {FIG4['V']:g} m/s, phi0 = "
                         f"{FIG4['phi_deg']:g} deg, gamma0 = {FIG4['gamma_deg']:g} deg) "
                         "by elevator only and by the recovery law"))
    e, w = lawmod.summary(elev), lawmod.summary(flown)
    fmt = lambda v: "never" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    rows = [(label, fmt(e[k]), fmt(w[k]), unit) for label, k, unit in (
        ("recovered (Eq. 21)", "recovered", ""), ("time to gamma > 0", "t_recovery", "s"),
        ("time to wings level (|phi| < 5 deg)", "t_wings_level", "s"),
        ("height lost", "height_lost_m", "m"), ("peak load factor", "load_factor_max", "-"),
        ("peak alpha", "alpha_max_deg", "deg"))]
    table = _write_csv(outdir / "recovery_law.csv",
                       ["quantity", "elevator only", "recovery law", "unit"], rows)
    eig = case.eigenvalues
    eigs = _write_csv(outdir / "recovery_law_eigenvalues.csv",
                      ["system", "eigenvalues [1/s]"],
                      [(_EIG_NAMES.get(k, k), "; ".join(f"{z.real:.4g}{z.imag:+.4g}j" if z.imag else f"{z.real:.4g}"
                                     for z in v)) for k, v in eig.items()])
    return [png, table, eigs]


def _law_maps(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """The maps of Figs. 6-7 flown by the recovery law, next to the elevator-only ones."""
    from ..law import law as lawmod
    from ..maps.recovery import grid
    from ..plotting.plotting import plot_law_map

    table = _map_table(aircraft)
    law = lawmod.design(aircraft)
    lm = lawmod.law_map(law, aircraft, MAP_SPEEDS, grid(*np.radians(MAP_PHI_DEG)),
                        grid(*np.radians(MAP_GAMMA_DEG)))
    png = outdir / "recovery_law_maps.png"
    plot_law_map(table, lm, png)
    rows = []
    for v in MAP_SPEEDS:
        sel = lm.cells.V == v
        rec = sel & (lm.cells.classification == "recovered")
        trimmable = sel & (lm.cells.classification != "trim_infeasible")
        worst = int(np.flatnonzero(rec)[np.argmax(lm.cells.height_lost[rec])]) if rec.any() \
            else None
        rows.append([f"{v:g}", int(trimmable.sum()), int(rec.sum()),
                     int(np.sum(sel & (table.classification == "recovered"))),
                     "" if worst is None else f"{lm.cells.height_lost[worst]:.1f}",
                     "" if worst is None else f"{math.degrees(lm.cells.phi[worst]):g}",
                     "" if worst is None else f"{math.degrees(lm.cells.gamma[worst]):g}"])
    table_path = _write_csv(outdir / "recovery_law_maps.csv",
                            ["V [m/s]", "trimmable [cells]", "recovered by the law [cells]",
                             "recovered by elevator only [cells]",
                             "worst height lost by the law [m]",
                             "at phi0 [deg]", "at gamma0 [deg]"], rows)
    return [png, table_path]


#: Reaction-time maps: delays [s], speed [m/s], grids [deg], bank limits of the summary [deg].
DELAY_TAUS = (0.0, 1.0, 2.0, 3.0)
DELAY_V = 35.0
DELAY_PHI_DEG = (0.0, 70.0, 2.0)
DELAY_GAMMA_DEG = (-25.0, 0.0, 1.0)
DELAY_BANKS_DEG = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0)
DELAY_RECOVERERS = ("law", "pilot", "elevator")


def _law_map_slice(m, sl):
    """Cells `sl` of a :class:`spiralctl.law.law.LawMap`."""
    import dataclasses

    from ..law.law import LawMap
    from ..maps.recovery import RECOVERY_FIELDS

    cells = dataclasses.replace(m.cells, **{k: getattr(m.cells, k)[sl] for k in RECOVERY_FIELDS})
    return LawMap(cells=cells, t_wings_level=m.t_wings_level[sl], alpha_max=m.alpha_max[sl],
                  load_factor_max=m.load_factor_max[sl])


def _delay_maps(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """Height needed to recover over (phi0, gamma0) for reaction times of 0-3 s."""
    from ..law import law as lawmod
    from ..law.pilot import SequencedPilot
    from ..maps.recovery import grid
    from ..plotting.plotting import delay_map_figure, minimum_altitude_figure, save

    law = lawmod.design(aircraft)
    pilot = SequencedPilot.design(aircraft)
    de = math.radians(FIG4["de_deg"])
    phi, gam = grid(*np.radians(DELAY_PHI_DEG)), grid(*np.radians(DELAY_GAMMA_DEG))
    # One batch per recoverer with every delay in it (the batch engine's cost is per step,
    # nearly independent of the number of cells): cells (tau, phi0, gamma0), tau slowest.
    P, G = np.meshgrid(phi, gam, indexing="ij")
    n = P.size
    taus = np.repeat(np.array(DELAY_TAUS, float), n)
    maps = {}
    for r in DELAY_RECOVERERS:
        m = lawmod.delayed_cells(law, aircraft, DELAY_V, np.tile(P.ravel(), len(DELAY_TAUS)),
                                 np.tile(G.ravel(), len(DELAY_TAUS)), taus, de, recoverer=r,
                                 pilot=pilot)
        maps[r] = {tau: _law_map_slice(m, slice(k * n, (k + 1) * n))
                   for k, tau in enumerate(DELAY_TAUS)}
    png = outdir / "reaction_time_maps.png"
    save(delay_map_figure(maps, de), png)
    tables = {r: lawmod.minimum_altitude(maps[r], DELAY_BANKS_DEG) for r in DELAY_RECOVERERS}
    png2 = outdir / "reaction_time_minimum_altitude.png"
    save(minimum_altitude_figure(tables, title=(
        f"Minimum altitude for recovery from a spiral dive at V = {DELAY_V:g} m/s, glide "
        f"angles {DELAY_GAMMA_DEG[0]:g} to {DELAY_GAMMA_DEG[1]:g} deg, after a reaction time "
        f"tau (elevator {FIG4['de_deg']:+g} deg flown until tau)")), png2)
    labels = {"law": "recovery law", "pilot": "sequenced pilot", "elevator": "alpha-command pull"}
    header = (["technique", "bank up to [deg]", "trimmable dives [cells]"]
              + [f"height needed [m], tau = {t:g} s" for t in DELAY_TAUS]
              + [f"not recovered, tau = {t:g} s [cells]" for t in DELAY_TAUS])
    rows = []
    for r in DELAY_RECOVERERS:
        for row in tables[r]:
            b = row["bank_max_deg"]
            rows.append([labels[r], f"{b:g}" + (" (worst case)" if b == DELAY_BANKS_DEG[-1]
                                                 else ""), row["cells"]]
                        + ["" if not np.isfinite(row["height_m"][t]) else
                           f"{row['height_m'][t]:.1f}" for t in DELAY_TAUS]
                        + [row["lost"][t] for t in DELAY_TAUS])
    summary = _write_csv(outdir / "reaction_time_minimum_altitude.csv", header, rows)
    turn = _turn(aircraft, FIG4)
    fig4 = []
    for r in DELAY_RECOVERERS:
        for tau in DELAY_TAUS:
            s = lawmod.summary(lawmod.fly_delayed(law, turn, tau, de, T_RESPONSE, recoverer=r,
                                                  pilot=pilot))
            fig4.append([labels[r], f"{tau:g}", "yes" if s["recovered"] else "no",
                         f"{s['height_lost_m']:.2f}",
                         "" if s["t_recovery"] is None else f"{s['t_recovery']:.2f}",
                         f"{s['load_factor_max']:.2f}", f"{s['alpha_max_deg']:.2f}"])
    fig4_csv = _write_csv(outdir / "reaction_time_fig4.csv",
                          ["technique", "tau [s]", "recovered (Eq. 21) [yes/no]", "height lost [m]",
                           "t* [s]", "peak load factor [-]", "peak alpha [deg]"], fig4)
    cells = []
    for r in DELAY_RECOVERERS:
        for tau in DELAY_TAUS:
            c = maps[r][tau].cells
            for i in range(len(c)):
                cells.append([r, f"{tau:g}", f"{math.degrees(c.phi[i]):g}",
                              f"{math.degrees(c.gamma[i]):g}", c.classification[i],
                              "" if np.isnan(c.height_lost[i]) else f"{c.height_lost[i]:.2f}",
                              "" if np.isnan(c.t_recovery[i]) else f"{c.t_recovery[i]:.3f}",
                              c.reason[i]])
    cells_csv = _write_csv(outdir / "reaction_time_cells.csv",
                           ["technique", "tau [s]", "phi0 [deg]", "gamma0 [deg]",
                            "classification", "height lost [m]", "t* [s]", "reason"], cells)
    return [png, png2, summary, fig4_csv, cells_csv]


#: Handling-qualities figure: speeds [m/s], banks [deg], glide angle [deg], class, category.
HQ_SPEEDS = tuple(float(v) for v in range(26, 58, 4))
HQ_BANKS_DEG = (-60.0, 60.0, 10.0)
HQ_GAMMA_DEG = 0.0
HQ_CLASS, HQ_CATEGORY = "I", "B"


def _hq(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """MIL-F-8785C levels of the lateral modes over speed and bank, and the wings-level spiral."""
    from ..analysis import hq
    from ..maps.recovery import grid
    from ..model.trim import trim
    from ..plotting.plotting import plot_hq

    g = hq.assess_grid(aircraft, np.array(HQ_SPEEDS), np.radians(grid(*HQ_BANKS_DEG)),
                       math.radians(HQ_GAMMA_DEG), HQ_CLASS, HQ_CATEGORY)
    png = outdir / "handling_qualities.png"
    plot_hq(g, png)
    rows = []
    for v in HQ_SPEEDS:
        try:
            t = trim(aircraft, v, 0.0, math.radians(HQ_GAMMA_DEG))
        except SpiralctlError:
            continue
        a = {c: hq.assess(t, HQ_CLASS, c) for c in hq.CATEGORIES}
        j = a["B"]
        t2 = j["spiral_t2"].value
        rows.append([f"{v:g}", "stable" if math.isinf(t2) else f"{t2:.2f}"]
                    + [hq.LEVEL_NAMES[a[c]["spiral_t2"].level] for c in hq.CATEGORIES]
                    + [f"{j['roll_tau'].value:.3f}", hq.LEVEL_NAMES[j["roll_tau"].level],
                       f"{j['dr_zeta'].value:.3f}", f"{j['dr_wn'].value:.3f}",
                       hq.LEVEL_NAMES[j.dutch_roll_level]])
    table = _write_csv(outdir / "handling_qualities_wings_level.csv",
                       ["V [m/s]", "spiral T2 [s]", "spiral, cat. A [level]", "spiral, cat. B [level]",
                        "spiral, cat. C [level]", "roll tau_R [s]", "roll, cat. B [level]",
                        "Dutch roll zeta [-]", "Dutch roll wn [rad/s]",
                        "Dutch roll, cat. B [level]"], rows)
    return [png, table]


#: Speeds [m/s], banks [deg] and glide angle [deg] of the Cs table.
CS_SPEEDS = tuple(float(v) for v in range(26, 52, 2))
CS_BANKS_DEG = (0.0, 20.0, 30.0, 40.0, 50.0, 60.0)
CS_GAMMA_DEG = -5.0


def _cs(outdir: Path, aircraft: Aircraft) -> list[Path]:
    from ..plotting.plotting import save, spiral_coefficient_figure

    grid = spiral_coefficient_grid(aircraft, CS_SPEEDS, np.radians(CS_BANKS_DEG),
                                   math.radians(CS_GAMMA_DEG))
    png = outdir / "cs_speed_bank.png"
    save(spiral_coefficient_figure(grid), png)
    from ..model.trim import stall_bank

    def cell(c, V, phi_deg):
        if np.isfinite(c):
            return f"{c:.5f}"
        # No gliding turn below the stall here, or none at all.
        phis = stall_bank(aircraft, V, math.radians(CS_GAMMA_DEG))
        return ("stall" if phis is not None and abs(math.radians(phi_deg)) >= phis - 1e-9
                else "no trim")

    rows = [[f"{v:g}"] + [cell(c, v, b) for c, b in zip(grid.Cs[:, j], CS_BANKS_DEG)]
            for j, v in enumerate(grid.V)]
    table = _write_csv(outdir / "cs_speed_bank.csv",
                       ["V [m/s]"] + [f"Cs at phi0 = {b:g} deg [-]" for b in CS_BANKS_DEG], rows)
    return [png, table]


def _jsbsim_validation(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """Bundled JSBSim aircraft imported and cross-checked (independent of `aircraft`)."""
    from ..jsbsim.crosscheck import fleet
    from ..plotting.plotting import crosscheck_figure, save

    rows = fleet()
    table = _write_csv(
        outdir / "jsbsim_validation.csv",
        ["aircraft", "V [m/s]", "phi0 [deg]", "step [deg]", "gamma0 (JSBSim glide) [deg]",
         "alpha JSBSim / spiralctl [deg]", "delta_e JSBSim / spiralctl [deg]",
         "largest mode gap [%] (mode)", "bank max held / free / spiralctl [deg]",
         "gamma min held / free / spiralctl [deg]", "RMS phi, gamma held vs spiralctl [deg]",
         "Eq. (21) held / spiralctl"],
        [(r["aircraft"], f"{r['V']:g}", f"{r['phi_deg']:g}", f"{r['step_deg']:g}",
          f"{r['gamma0_deg']:.2f}",
          f"{r['alpha_jsbsim_deg']:.2f} / {r['alpha_spiralctl_deg']:.2f}",
          f"{r['de_jsbsim_deg']:.2f} / {r['de_spiralctl_deg']:.2f}",
          f"{100 * r['mode_gap_max']:.1f} ({r['mode_gap_worst']})",
          f"{r['bank_max_held']:.1f} / {r['bank_max_free']:.1f} / {r['bank_max_spiralctl']:.1f}",
          f"{r['gamma_min_held']:.1f} / {r['gamma_min_free']:.1f} / "
          f"{r['gamma_min_spiralctl']:.1f}",
          f"{r['rms_phi_held_deg']:.2f}, {r['rms_gamma_held_deg']:.2f}",
          f"{'yes' if r['recovered_held'] else 'no'} / "
          f"{'yes' if r['recovered_spiralctl'] else 'no'}") for r in rows])
    png = outdir / "jsbsim_crosscheck_c172p.png"
    save(crosscheck_figure(rows[0]["check"]), png)
    return [table, png]


def _published_modes(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """Aircraft with published modes, loaded from their files (independent of `aircraft`)."""
    from ..aircraft.published import cases, compare

    def root(lam):
        return (f"{lam.real:.5g}" if lam.imag == 0 else
                f"{lam.real:.5g} +- {abs(lam.imag):.5g}j")

    def pair(r):
        if r is None:
            return "-", "-"
        gaps = f"{100 * r['gap_re']:.2f}" + (
            "" if r["gap_im"] is None else f" / {100 * r['gap_im']:.2f}")
        return root(r["eigenvalue"]), gaps

    rows = []
    for case in cases():
        for r in compare(case):
            rows.append((case.aircraft.name, r["mode"], root(r["published"]),
                         *pair(r["speed-free"]), *pair(r["constant-speed"])))
    # (the sources, table by table, are in the aircraft files and published_modes.toml)
    return [_write_csv(outdir / "published_modes.csv",
                       ["aircraft", "mode", "published root [1/s]",
                        "spiralctl speed-free root [1/s]", "gap re / im [%]",
                        "spiralctl constant-speed root [1/s]", "gap re / im [%]"],
                       rows)]


def _criteria(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """Eq. (21) against the sustained criterion on the maps of Figs. 6-7."""
    from ..plotting.plotting import criteria_figure, save

    tab = _map_table(aircraft)
    png = outdir / "criteria_eq21_sustained.png"
    save(criteria_figure(tab), png)
    rows = []
    for V in MAP_SPEEDS:
        sel = tab.V == V
        e, su = tab.class_eq21[sel], tab.class_sustained[sel]
        rows.append([f"{V:g}", int(np.sum(e == "recovered")), int(np.sum(su == "recovered")),
                     int(np.sum((e == "recovered") & (su != "recovered"))),
                     int(np.sum(e == "trim_infeasible"))])
    table = _write_csv(outdir / "criteria_eq21_sustained.csv",
                       ["V [m/s]", "recovered (Eq. 21) [cells]", "recovered (sustained) [cells]",
                        "Eq. (21) only [cells]", "trim infeasible [cells]"], rows)
    return [png, table]


#: Horizons of the boundary figure [s], its speed [m/s] and grid [deg].
HORIZONS = (10.0, 20.0, 40.0, 60.0)
HORIZON_V = 35.0
HORIZON_PHI_DEG = (20.0, 70.0, 1.0)
HORIZON_GAMMA_DEG = (-25.0, 0.0, 1.0)


def horizon_boundaries(aircraft: Aircraft, V: float = HORIZON_V, horizons=HORIZONS,
                       phi_deg=HORIZON_PHI_DEG, gamma_deg=HORIZON_GAMMA_DEG) -> dict:
    """The non-recovery boundary by Eq. (21) at speed V for each horizon T.

    Returns
    -------
    dict
        T [s] -> (gamma0 [rad], boundary bank [rad]): the smallest bank of
        the grid that is not recovered (with a trim) at each gamma0; NaN
        where every trimmable bank recovers.
    """
    from ..maps.recovery import NON_RECOVERY, grid, recovery_map
    from ..validate import instance, positive, reals, triple

    instance(aircraft, "aircraft", Aircraft)
    V = positive(V, "V", unit="m/s")
    reals(horizons, "horizons", lo=0.0, lo_open=True, ndim=1, unit="s")
    phi_deg, gamma_deg = triple(phi_deg, "phi_deg"), triple(gamma_deg, "gamma_deg")
    ph, gm = grid(*np.radians(phi_deg)), grid(*np.radians(gamma_deg))
    out = {}
    for T in horizons:
        tab = recovery_map(aircraft, V, ph, gm, T=T)
        pb = np.full(gm.size, np.nan)
        for j, g in enumerate(gm):
            sel = (tab.gamma == g) & np.isin(tab.classification, NON_RECOVERY)
            if sel.any():
                pb[j] = tab.phi[sel].min()
        out[float(T)] = (gm, pb)
    return out


def _horizon(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """The boundary of Fig. 6 for T = 10, 20, 40, 60 s."""
    from ..plotting.plotting import horizon_figure, save

    b = horizon_boundaries(aircraft)
    png = outdir / "horizon_boundary.png"
    save(horizon_figure(b, HORIZON_V), png)
    Ts = sorted(b)
    gm = b[Ts[0]][0]
    rows = [[f"{math.degrees(g):g}"] + ["-" if np.isnan(b[T][1][j]) else
                                        f"{math.degrees(b[T][1][j]):g}" for T in Ts]
            for j, g in enumerate(gm)]
    table = _write_csv(outdir / "horizon_boundary.csv",
                       ["gamma0 [deg]"] + [f"phi_b at T = {T:g} s [deg]" for T in Ts], rows)
    return [png, table]


#: Horizon of the two-model comparison [s]: past the 25 s at which the speed-free
#: Fig. 4 case first climbs.
T_SPEED_FREE = 30.0


def _speed_free(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """Figs. 4 and 5 on both models (one figure) and their numbers (a table)."""
    from ..analysis.compare_models import compare_models
    from ..plotting.plotting import model_comparison_figure, save

    cases = ((FIG4, "Fig. 4 case"), (FIG5, "Fig. 5 case"))
    cmps = [compare_models(_turn(aircraft, c), math.radians(c["de_deg"]), T_SPEED_FREE)
            for c, _ in cases]
    heads = [f"{lab}: V = {c['V']:g} m/s, phi0 = {c['phi_deg']:g} deg, gamma0 = "
             f"{c['gamma_deg']:g} deg\n{c['de_deg']:g} deg elevator step; trim thrust "
             f"{m.turn.thrust:.0f} N" + (" (a drag device)" if m.turn.needs_drag_device else "")
             for (c, lab), m in zip(cases, cmps)]
    fig = model_comparison_figure(
        cmps, heads, title="What the constant-speed assumption costs: the same trim and "
                           "elevator step on both models\n(dotted: t* of Eq. 21; grey: until "
                           "the two gamma histories differ by 2 deg)")
    png = outdir / "speed_free_fig4_fig5.png"
    save(fig, png)
    rows = []
    for (c, lab), m in zip(cases, cmps):
        for key, r in (("constant speed", m.constant), ("speed free", m.free)):
            rows.append((lab, key, f"{np.min(r.V):.2f}", f"{np.max(r.V):.2f}",
                         f"{np.max(r.load_factor):.3f}", f"{math.degrees(np.min(r.gamma)):.2f}",
                         "" if r.t_recovery is None else f"{r.t_recovery:.2f}",
                         "yes" if (r.t_recovery is not None and r.t_recovery <= T_RESPONSE
                                   and r.status != "stalled") else "no",
                         "yes" if r.recovered else "no", "yes" if r.sustained else "no",
                         "yes" if r.overspeed else "no", "yes" if r.overstress else "no",
                         f"{m.turn.thrust:.1f}",
                         "" if m.t_depart is None else f"{m.t_depart:.2f}"))
    table = _write_csv(outdir / "speed_free_fig4_fig5.csv",
                       ["case", "model", "V min [m/s]", "V max [m/s]", "load factor max [-]",
                        "gamma min [deg]", "t* [s]", f"Eq. (21) by T = {T_RESPONSE:g} s [yes/no]",
                        f"Eq. (21) by T = {T_SPEED_FREE:g} s [yes/no]", "sustained [yes/no]",
                        "overspeed [yes/no]", "overstress [yes/no]", "trim thrust [N]",
                        "gamma leaves constant speed by 2 deg at [s]"], rows)
    return [png, table]


def _sf_map_table(aircraft: Aircraft):
    """The speed-free maps of both speeds (elevator only), computed once per aircraft."""
    from ..maps.recovery import grid, recovery_map

    key = ("speed-free", id(aircraft), MAP_SPEEDS, MAP_PHI_DEG, MAP_GAMMA_DEG)
    if key not in _MAP_CACHE:
        _MAP_CACHE[key] = recovery_map(aircraft, MAP_SPEEDS, grid(*np.radians(MAP_PHI_DEG)),
                                       grid(*np.radians(MAP_GAMMA_DEG)), model="speed-free")
    return _MAP_CACHE[key]


def _model_maps(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """The maps of Figs. 6-7 on the speed-free model beside the constant-speed ones."""
    from ..maps.recovery import CLASSES
    from ..plotting.plotting import model_maps_figure, save

    cs = _map_table(aircraft)
    sf = _sf_map_table(aircraft)
    png = outdir / "maps_both_models.png"
    save(model_maps_figure(cs, sf), png)
    rows = []
    for V in MAP_SPEEDS:
        sel = cs.V == V
        rows.append([f"{V:g}", int(np.sum(cs.classification[sel] != sf.classification[sel]))]
                    + [int(np.sum(sf.classification[sel] == c)) for c in CLASSES])
    table = _write_csv(outdir / "maps_both_models.csv",
                       ["V [m/s]", "changed class [cells]"]
                       + [f"speed free: {c.replace('_', ' ')} [cells]" for c in CLASSES], rows)
    return [png, table]


def _law_speed_free(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """The recovery law on the speed-free model over the maps of Figs. 6-7."""
    from ..law import law as lawmod
    from ..maps.recovery import grid
    from ..plotting.plotting import plot_law_map

    el = _sf_map_table(aircraft)
    law = lawmod.design(aircraft)
    lm = lawmod.law_map(law, aircraft, MAP_SPEEDS, grid(*np.radians(MAP_PHI_DEG)),
                        grid(*np.radians(MAP_GAMMA_DEG)), model="speed-free")
    png = outdir / "recovery_law_speed_free.png"
    plot_law_map(el, lm, png, model="speed free")
    c, e = lm.cells, el

    def f(a, k, digits=1):  # a statistic of the cells, blank if there are none
        return "" if not a.size else f"{k(a):.{digits}f}"

    rows = []
    for v in MAP_SPEEDS:
        sel = c.V == v
        trimmable = sel & (c.classification != "trim_infeasible")
        rec = sel & (c.classification == "recovered")
        stalled = trimmable & np.array(["alpha reached alpha_stall" in r for r in c.reason])
        both = rec & (e.classification == "recovered")
        ratio = c.height_lost_total[both] / np.maximum(e.height_lost_total[both], 1e-9)
        rows.append([f"{v:g}", int(trimmable.sum()), int(rec.sum()),
                     int(np.sum(sel & (c.classification == "overspeed"))),
                     int(np.sum(sel & (c.classification == "overstress"))), int(stalled.sum()),
                     int(np.sum(sel & (e.classification == "recovered"))),
                     f(c.V_max[trimmable], np.max), f(lm.load_factor_max[trimmable], np.max),
                     f(np.degrees(lm.alpha_max[trimmable]), np.max, 2),
                     f(c.height_lost_total[rec], np.max),
                     f(c.height_lost_total[both], np.median),
                     f(e.height_lost_total[both], np.median),
                     f(ratio, np.median, 2)])
    table = _write_csv(outdir / "recovery_law_speed_free.csv",
                       ["V [m/s]", "trimmable [cells]", "recovered by the law [cells]",
                        "overspeed [cells]", "overstress [cells]", "stalled [cells]",
                        "recovered by elevator only [cells]",
                        "peak speed [m/s]", "peak load factor [-]", "peak alpha [deg]",
                        "worst height lost by the law [m]",
                        "median height lost, law [m]", "median height lost, elevator only [m]",
                        "median ratio law / elevator only [-]"], rows)
    return [png, table]


#: Readings of the missing-data study in ``reproduce`` (more in analysis/).
STUDY_READINGS = 48


def _missing_data(outdir: Path, aircraft: Aircraft) -> list[Path]:
    """The readings of the unknowns consistent with the paper (spiralctl.analysis.study)."""
    from ..analysis.study import STATEMENTS, UNKNOWNS, Reading, draw_readings, study
    from ..plotting.plotting import save, study_figure

    shipped = Reading(Cnb=float(aircraft.aero["Cnb"][0]),
                      Cnr_1=float((list(aircraft.aero["Cnr"]) + [0.0])[1]),
                      alpha_stall=aircraft.alpha_stall, T=T_RESPONSE)
    res = study(aircraft, [shipped] + draw_readings(STUDY_READINGS, seed=0))
    png = outdir / "missing_data.png"
    save(study_figure(res, default_boundary=res.boundary[0, 1]), png)
    ok = res.consistent
    rows = [[s, int(res.holds[1:, k].sum()), STUDY_READINGS] for k, s in enumerate(STATEMENTS)]
    rows.append(["all (consistent)", int(ok[1:].sum()), STUDY_READINGS])
    rows.append(["shipped reading consistent", str(bool(ok[0])), ""])
    rows.append(["Fig. 5 sustained (of the consistent)", int(res.fig5_sustained[ok].sum()),
                 int(ok.sum())])
    for k, (lo, hi) in res.ranges().items():
        rows.append([f"{k} range over the consistent set [{UNKNOWNS[k][2]}]",
                     f"{lo:.4g}", f"{hi:.4g}"])
    td = res.t_double[ok]
    td = td[np.isfinite(td)]
    if td.size:
        rows.append(["spiral time to double, wings level, 35 m/s, gamma -5 deg [s]: "
                     "min / median", f"{td.min():.3g}", f"{np.median(td):.3g}"])
    table = _write_csv(outdir / "missing_data.csv", ["quantity", "value", "of (or upper end)"], rows)
    return [png, table]


#: The figures and tables, in the order of the paper. One entry per figure:
#: add yours here (see the module docstring).
REGISTRY: list[Producer] = [
    Producer("fig2_flight_path", "Figure 2: gliding-turn flight path (3-D)", _fig2,
             source="spiralctl.analysis.simulate (Response.position)",
             captions={"fig2_flight_path.png":
                       "The equilibrium gliding turn of Fig. 4 (V = 35 m/s, phi0 = 40 deg, "
                       "gamma0 = -11.5 deg) flown for a little more than one turn: a helix on "
                       "a vertical cylinder (grey wireframe, the turn radius), and the flight "
                       "path after the -5 deg elevator step, which tightens and steepens into "
                       "the spiral dive. Black dot: the start; axes to scale."}),
    Producer("fig3_flow_of_events", "Figure 3: flow of events of the spiral dive", _fig3,
             source="spiralctl.analysis.simulate, spiralctl.model.trim.longitudinal_quasi_equilibrium",
             captions={"fig3_flow_of_events.png":
                       "Top: the chain of causes of Sec. III (Eqs. 11-20), coloured by "
                       "phase. Below: the Fig. 4 response with the three phases shaded: A, "
                       "alpha and q settle (until alpha reaches the longitudinal "
                       "quasi-equilibrium); B, the lateral divergence; C, from the highest "
                       "gamma on, bank up, pitch and flight path down, to the deepest point "
                       "of the dive near 10 s. After it, with the controls held, the motion "
                       "swings back: a lightly damped oscillation about the post-pull "
                       "equilibrium (Fig. 4)."}),
    Producer("fig4_spiral_dive", "Figure 4: time history of the spiral dive",
             _response_producer(FIG4, 4, "fig4_spiral_dive", "spiral dive"),
             source="spiralctl.analysis.simulate",
             captions={"fig4_spiral_dive.png":
                       "Response of the nonlinear model to a -5 deg elevator step from the "
                       "gliding turn V = 35 m/s, phi0 = 40 deg, gamma0 = -11.5 deg, aileron "
                       "and rudder held: gamma first rises, then falls far below gamma0 as "
                       "the bank grows: the spiral dive. With the controls held the motion "
                       "is then a lightly damped oscillation about the post-pull "
                       "equilibrium (dashed), a steady spiral steeper than the start. Not "
                       "recovered by Eq. (21)."}),
    Producer("fig5_recovery", "Figure 5: time history of a recovery",
             _response_producer(FIG5, 5, "fig5_recovery", "recovery"),
             source="spiralctl.analysis.simulate",
             captions={"fig5_recovery.png":
                       "The same -5 deg step from the shallower glide gamma0 = -0.5 deg: "
                       "gamma becomes positive while rising, which is recovery by Eq. (21) "
                       "(t* = 0.37 s); with the controls held the aircraft then banks further "
                       "and dives below gamma0, as the figure's title says: not a recovery "
                       "by the sustained criterion."}),
    Producer("fig6_nonrecovery_map", "Figure 6: non-recovery domain (V = 35 m/s)",
             _map_producer((35.0,), "fig6_nonrecovery_map"),
             requires=("spiralctl.maps.recovery",), source="spiralctl.maps.recovery.recovery_map",
             captions={"fig6_nonrecovery_map.png":
                       "Every gliding turn of the (phi0, gamma0) grid at V = 35 m/s, "
                       "classified by recovery by elevator only (Eq. 21, T = 20 s): green "
                       "recovered, red not recovered, salmon stall limited (only a pull that "
                       "stalls first would recover), grey no trim below the stall, blue "
                       "numerical fault. The black staircase is the boundary of "
                       "non-recovery: the left edge of the first not-recovered or "
                       "stall-limited cell at each gamma0."}),
    Producer("fig7_nonrecovery_speeds", "Figure 7: non-recovery domain at 30 and 35 m/s",
             _map_producer((30.0, 35.0), "fig7_nonrecovery_speeds"),
             requires=("spiralctl.maps.recovery",), source="spiralctl.maps.recovery.recovery_map",
             captions={"fig7_nonrecovery_speeds.png":
                       "The boundary of non-recovery at 30 m/s (black, solid, wide) and "
                       "35 m/s (purple, dashed, with a white edge), over the classes of the "
                       "30 m/s map (the 35 m/s classes are those of Fig. 6): the domain "
                       "grows at the lower speed, its boundary 15-18 deg of bank lower."}),
    Producer("criteria", "Beyond the paper: Eq. (21) against the sustained criterion "
             "(the cells where they differ, 30 and 35 m/s)", _criteria,
             requires=("spiralctl.maps.recovery",), source="spiralctl.analysis.criteria",
             captions={"criteria_eq21_sustained.png":
                       "The maps of Figs. 6-7 judged by both criteria: green cells recover "
                       "by Eq. (21) and stay recovered (gamma never again below gamma0, "
                       "ending climbing or wings level); orange cells meet Eq. (21) and then "
                       "dive again, as the Fig. 5 case does; red cells recover by neither."}),
    Producer("horizon", "Beyond the paper: the boundary of Fig. 6 for horizons T = 10, 20, "
             "40, 60 s", _horizon, requires=("spiralctl.maps.recovery",),
             source="spiralctl.reproduce.reproduce.horizon_boundaries",
             captions={"horizon_boundary.png":
                       "The smallest bank not recovered by Eq. (21) at 35 m/s, for horizons "
                       "T of 10 to 60 s: steep glides do not move, the shallow ones do (at "
                       "gamma0 = -5 deg from 45 deg of bank at T = 20 s to 52 deg at 40 s), "
                       "because a longer window lets a slow pull-up count."}),
    Producer("fig8_9_linear_models",
             "Figures 8-9: the two linear models (about the gliding turn, about the "
             "longitudinal quasi-equilibrium) vs nonlinear", _fig8_9,
             requires=("spiralctl.analysis.linear",), source="spiralctl.analysis.linear.compare_linear",
             captions={"fig8_linear_about_turn.png":
                       "Fig. 8: the Fig. 4 step with the nonlinear model (circles) and the "
                       "model linearised about the equilibrium gliding turn (triangles): after "
                       "the first seconds its phi and gamma lag the nonlinear dive, then "
                       "overshoot it (RMS errors over 0-10 s in the title).",
                       "fig9_linear_about_quasi_equilibrium.png":
                       "Fig. 9: the same step with the first-order model about the "
                       "longitudinal quasi-equilibrium (alpha' = q' = 0 with the lateral "
                       "states frozen), with its constant forcing: it follows the first "
                       "part of the nonlinear dive much more closely in gamma (compare the "
                       "RMS errors in the titles and the table below), then departs too."}),
    Producer("mode_table", "Table: modes of the gliding turn of Fig. 4 (eigenvalues, time "
             "scales)", _mode_table, requires=("spiralctl.analysis.modes",),
             source="spiralctl.analysis.modes.mode_table"),
    Producer("cs_speed_bank", "Table and figure: spiral stability coefficient Cs (Eq. 17) "
             "over speed and bank", _cs, source="spiralctl.reproduce.reproduce.spiral_coefficient_grid",
             captions={"cs_speed_bank.png":
                       "Left: Cs = Clb Cnr - Cnb Clr(alpha0) (Eq. 17) of the gliding turn at "
                       "gamma0 = -5 deg over speed, one line per bank: negative (spiral "
                       "divergence) and more negative at lower speed. Right: the trim angle "
                       "of attack through which it depends on speed and bank. A line ends "
                       "where the turn reaches alpha_stall; in the table such cells read "
                       "'stall' (at 26 m/s even wings level is below the stall speed)."}),
    Producer("recovery_law", "Beyond the paper: the roll-levelling recovery law", _law,
             requires=("spiralctl.law.law",), source="spiralctl.law.law",
             captions={"recovery_law.png":
                       "The Fig. 4 case flown by elevator only (-5 deg step) and by the "
                       "designed law (level the wings with aileron and rudder while a "
                       "pull-up capped at alpha_stall - 1 deg blends in): time histories of "
                       "the states, load factor "
                       "and surfaces (dashed: the stall), and the two flight paths in 3-D, "
                       "axes to scale."}),
    Producer("recovery_law_maps", "Beyond the paper: the maps of Figs. 6-7 with the recovery "
             "law flying", _law_maps, requires=("spiralctl.law.law", "spiralctl.maps.recovery"),
             source="spiralctl.law.law.law_map",
             captions={"recovery_law_maps.png":
                       "Left: the elevator-only maps of Figs. 6-7 at 30 and 35 m/s; right: "
                       "the same grid flown by the recovery law. Classes as in Fig. 6."}),
    Producer("speed_free_fig4_fig5", "Beyond the paper: the Fig. 4 and Fig. 5 cases on the "
             "constant-speed and the speed-free models", _speed_free,
             requires=("spiralctl.analysis.compare_models",),
             source="spiralctl.analysis.compare_models.compare_models",
             needs_drag=True,
             captions={"speed_free_fig4_fig5.png":
                       "The Fig. 4 (left) and Fig. 5 (right) cases, -5 deg elevator step "
                       "from the same trim, on the paper's constant-speed model (dashed) and "
                       "the speed-free model with the thrust held at its trim value (solid): "
                       "flight-path angle, bank, speed, load factor and angle of attack over "
                       "30 s. Dotted: t* of Eq. (21); grey: until the two gamma histories "
                       "differ by 2 deg; red: alpha_stall (and V_NE, the limit load factor "
                       "where the axes reach them)."}),
    Producer("recovery_law_speed_free", "Beyond the paper: the recovery law on the speed-free "
             "model over the maps of Figs. 6-7", _law_speed_free,
             requires=("spiralctl.law.law", "spiralctl.maps.kernel"),
             source="spiralctl.law.law.law_map (model='speed-free')",
             needs_drag=True,
             captions={"recovery_law_speed_free.png":
                       "Speed free. Left: elevator-only maps (-1 to the full travel, thrust "
                       "held at trim) at 30 and 35 m/s; right: the same grid flown by the "
                       "recovery law, which sheds any drag device as it engages "
                       "(spiralctl.law.law.LAW_THRUST). Refused: above V_NE (overspeed) or the "
                       "limit load factor (overstress)."}),
    Producer("maps_both_models", "Beyond the paper: the maps of Figs. 6-7 with speed free "
             "(what the constant-speed assumption costs)", _model_maps,
             requires=("spiralctl.maps.kernel", "numba"), source="spiralctl.maps.kernel (speed-free)",
             needs_drag=True,
             captions={"maps_both_models.png":
                       "Left, the paper's constant-speed maps at 30 and 35 m/s; right, the "
                       "same cells and the same elevator search with the speed free (thrust "
                       "held at each cell's trim value): many cells that recover at constant "
                       "speed are stall-limited once the pull-up bleeds speed. Below the "
                       "natural glide (about -4.6 deg at 35 m/s) the trim 'thrust' is "
                       "negative, a drag device held through the pull, which is why the steep "
                       "wings-level glides stall with speed free."}),
    Producer("missing_data", "Beyond the paper: the missing data (Cnb, the alpha term of Cnr, "
             "alpha_stall, T) bounded by the paper's own statements", _missing_data,
             requires=("spiralctl.analysis.study",), source="spiralctl.analysis.study",
             captions={"missing_data.png":
                       "Readings of the four unknowns (Latin hypercube): green circles are "
                       "consistent with every statement of the paper (Fig. 4 dives, Fig. 5 "
                       "recovers, recovery harder with bank, steeper glide and lower speed, "
                       "Cs < 0), red crosses are not; right, the boundary of non-recovery at "
                       "35 m/s over the consistent readings against the shipped reading."}),
    Producer("handling_qualities", "Beyond the paper: handling-qualities levels (MIL-F-8785C "
             "3.3.1.1-3.3.1.3) of the lateral modes over speed and bank, Class I, category B",
             _hq, requires=("spiralctl.analysis.hq",), source="spiralctl.analysis.hq.assess_grid",
             captions={"handling_qualities.png":
                       "MIL-F-8785C levels (Class I, category B) of the roll mode, the spiral "
                       "and the Dutch roll over speed and bank: green Level 1, yellow Level 2, "
                       "orange Level 3, red worse; the spiral requirement is stated wings "
                       "level, its banked cells (hatched) are an extension."}),
    Producer("reaction_time", "Beyond the paper: pilot reaction time, the height needed to "
             "recover for delays of 0-3 s (law, sequenced pilot, alpha-command pull)",
             _delay_maps, requires=("spiralctl.law.law", "spiralctl.law.pilot", "spiralctl.maps.recovery"),
             source="spiralctl.law.law.delay_map, spiralctl.law.law.minimum_altitude",
             captions={"reaction_time_maps.png":
                       "Height lost before the recovery is complete, over bank and glide at "
                       "35 m/s, when the law (or the sequenced pilot) starts 0, 1, 2 or 3 s "
                       "after the -5 deg pull of Fig. 4: the dive goes on while nobody acts.",
                       "reaction_time_minimum_altitude.png":
                       "The instructor's summary: the worst height needed to recover over the "
                       "map, against the reaction time, for the law, the sequenced pilot and "
                       "the elevator alone (constant-speed model: not a placard)."}),
    Producer("cnb_sensitivity", "Beyond the paper: sensitivity of the non-recovery boundary "
             "to Cnb (missing from the paper's table)", _cnb,
             requires=("spiralctl.maps.recovery", "spiralctl.sweep.executors"),
             source="spiralctl.sweep with Cnb = 0.04..0.09",
             captions={"cnb_sensitivity.png":
                       "The boundary of non-recovery at V = 35 m/s (smallest bank not "
                       "recovered at each gamma0, the values of the table below, marked) "
                       "for Cnb from 0.04 to 0.09 per rad; widest line first, so that "
                       "coinciding boundaries stay visible. The assumed 0.065 lies between "
                       "0.06 and 0.07; its boundary is the table's first row (not drawn). "
                       "The sweep's grid is 2 deg of bank (0-60 deg) by 1 deg of gamma0, so "
                       "its boundaries can differ from Fig. 6's by one bank step; a blank "
                       "means that no cell of that gamma0 on the grid is not recovered (the "
                       "turns stop trimming first)."}),
    Producer("published_modes", "Validation: aircraft with published modes (the Navion of "
             "NASA CR-96008, the NT-33A of NASA CR-2144) loaded from their files and compared "
             "mode by mode", _published_modes, source="spiralctl.aircraft.published"),
    Producer("jsbsim_validation", "Validation: bundled JSBSim aircraft imported and "
             "cross-checked (modes, the same pull flown in JSBSim and in spiralctl)",
             _jsbsim_validation, requires=("jsbsim", "spiralctl.jsbsim.crosscheck"),
             source="spiralctl.jsbsim.crosscheck.fleet; needs pip install 'spiralctl[jsbsim]'",
             captions={"jsbsim_crosscheck_c172p.png":
                       "The same -5 deg elevator step from a 40 deg banked glide of the "
                       "c172p flown in JSBSim (speed held by a force along the velocity, and "
                       "speed free) and in spiralctl on the imported aircraft file: the "
                       "constant-speed model follows JSBSim with speed held."}),
]


# -- running ----------------------------------------------------------------------

def _missing(requires: Sequence[str]) -> list[str]:
    out = []
    for mod in requires:
        try:
            import_module(mod)
        except ImportError:
            out.append(mod)
    return out


def reproduce(outdir, aircraft: Aircraft | None = None, producers: Sequence[Producer] | None =
              None, progress: bool = True) -> Report:
    """Run every producer into `outdir` and write ``index.html``.

    Parameters
    ----------
    outdir : str or Path
        Output folder; created if missing (its parent must exist).
    aircraft : Aircraft, optional
        Default: the shipped Appendix A aircraft.
    producers : sequence of Producer, optional
        Default: :data:`REGISTRY`.
    progress : bool
        Show a tqdm progress bar on stderr.

    Returns
    -------
    Report
        Failures (a producer that raised) are recorded, not raised; the
        CLI turns them into an error after the index is written.

    Raises
    ------
    ReproduceError
        `outdir` exists and is not a folder, or cannot be created.
    """
    from tqdm import tqdm

    from ..validate import flag, instance

    if not isinstance(outdir, (str, Path)) or "\0" in str(outdir):
        raise InputError(f"outdir must be a folder (a str or a Path), got {outdir!r}"[:200])
    if aircraft is not None:
        instance(aircraft, "aircraft", Aircraft)
    if producers is not None and (not isinstance(producers, (list, tuple)) or not all(
            isinstance(p, Producer) for p in producers)):
        raise InputError("producers must be a list of Producer (from REGISTRY) or None")
    flag(progress, "progress")
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise ReproduceError(f"--out {outdir}: exists and is not a directory")
    if not outdir.parent.is_dir():
        raise ReproduceError(f"--out {outdir}: parent directory {outdir.parent} does not exist")
    created = not outdir.exists()
    try:
        outdir.mkdir(exist_ok=True)
    except OSError as e:
        raise ReproduceError(f"--out {outdir}: cannot create it ({e.strerror})") from None
    try:
        _write_placeholder(outdir / "index.html")  # a folder that cannot take a file: now
    except OutputError:
        if created:  # nothing left behind, not even the folder
            try:
                outdir.rmdir()
            except OSError:
                pass
        raise
    aircraft = default_aircraft() if aircraft is None else aircraft
    producers = list(REGISTRY if producers is None else producers)
    t0 = time.perf_counter()
    from ..maps import kernel

    if kernel.available() and producers:
        # every entry the figures fly, compiled (or loaded) at once: on a first
        # run one compilation, announced by one line, instead of one per entry
        kernel.prepare(kernel.ALL_ENTRIES)
    outcomes = []
    bar = tqdm(producers, desc="reproduce", unit="fig", disable=not progress)
    for p in bar:
        bar.set_postfix_str(p.name)
        missing = _missing(p.requires)
        if missing:
            outcomes.append(Outcome(p, skipped=f"needs {', '.join(missing)} "
                                               f"(not importable yet; {p.source})"))
            continue
        if p.func is None:
            outcomes.append(Outcome(p, skipped=f"planned, no producer yet ({p.source})"))
            continue
        if p.needs_drag and aircraft.drag is None:
            outcomes.append(Outcome(p, skipped="the speed-free model needs a drag model, and "
                                               f"{aircraft.name} has none (give [aero] CD, or "
                                               "CD0 with span_efficiency or "
                                               "induced_drag_factor)"))
            continue
        t1 = time.perf_counter()
        try:
            files = tuple(Path(f) for f in p.func(outdir, aircraft))
        except OutputError:  # a full disk, a file too large: no later write would do
            bar.close()
            raise
        except OSError as e:  # a write not made through spiralctl.io (a library's)
            bar.close()
            raise cannot_write(getattr(e, "filename", None) or outdir, e, "--out") from None
        except Exception as e:  # recorded in the index, reported by the caller
            outcomes.append(Outcome(p, error=f"{type(e).__name__}: {e}",
                                    seconds=time.perf_counter() - t1))
            continue
        outcomes.append(Outcome(p, files=files, seconds=time.perf_counter() - t1))
    bar.close()
    report = Report(outdir=outdir, index=outdir / "index.html", outcomes=tuple(outcomes),
                    seconds=time.perf_counter() - t0)
    write_index(report, aircraft)
    return report


def _write_placeholder(index: Path):
    """An ``index.html`` saying the folder is being written (replaced at the end): a
    folder that cannot take a file (a full disk) is found before any work."""
    from ..io.output import write_atomic

    write_atomic(index, "<!DOCTYPE html><html><head><meta charset='utf-8'><title>spiralctl: "
                 "the paper reproduced</title></head><body><p>spiralctl reproduce is writing "
                 "this folder; this page is replaced by the index when it ends.</p>"
                 "</body></html>\n", "--out")


#: Widest the index page shows a figure [px] (its CSS: the body's max-width); a
#: figure twice as wide says so in its caption (every figure links to its file).
_PAGE_PX = 1200


def _png_width(path) -> int:
    """Width [px] of a PNG from its header (0 if it is not one)."""
    from ..io.read import read_head

    try:
        head = read_head(path, 24, what="a figure")
    except SpiralctlError:
        return 0
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return 0
    return int.from_bytes(head[16:20], "big")


def _csv_table(path: Path, max_rows: int = 60) -> str:
    import io

    from ..io.read import CAPS, read_text

    try:  # a table too large to show (or not a regular file) is linked, not shown
        text = read_text(path, limit=CAPS["index_table"], what="a table")
    except SpiralctlError:
        return ""
    rows = list(csv.reader(io.StringIO(text, newline="")))
    if not rows or len(rows) > max_rows + 1:
        return ""
    head = "".join(f"<th>{html.escape(c)}</th>" for c in rows[0])
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                   for r in rows[1:])
    return (f"<div class='table-wrap'><table><thead><tr>{head}</tr></thead><tbody>{body}"
            "</tbody></table></div>")


_CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       line-height: 1.4; color: #222; }
section { border-top: 1px solid #ccc; padding: 1em 0; }
img { max-width: 100%; border: 1px solid #ddd; }
figure { margin: 0.5em 0 1em 0; }
figcaption { font-size: 0.95em; color: #333; max-width: 60em; margin-top: 0.3em; }
.table-wrap { max-width: 100%; overflow-x: auto; }
.table-wrap th:first-child, .table-wrap td:first-child { position: sticky; left: 0;
       background: #f8f8f8; text-align: left; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
td, th { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: right; }
th { background: #eee; }
.skipped { color: #777; }
.failed { color: #b00; }
"""


def write_index(report: Report, aircraft: Aircraft) -> Path:
    """Write ``index.html`` in the report's folder, linking only files that exist."""
    out = report.outdir.resolve()
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'>"
             f"<title>spiralctl: the paper reproduced</title><style>{_CSS}</style></head><body>",
             "<h1>spiralctl: the paper reproduced</h1>",
             f"<p>Aircraft: {html.escape(aircraft.name)} "
             f"({html.escape(aircraft.source)}). Written in {report.seconds:.1f} s.</p><ul>"]
    for o in report.outcomes:
        state = ("skipped: " + o.skipped if o.skipped else "FAILED: " + o.error if o.error
                 else f"{len(o.files)} file(s), {o.seconds:.1f} s")
        parts.append(f"<li><a href='#{o.producer.name}'>{html.escape(o.producer.title)}</a>"
                     f" &mdash; {html.escape(state)}</li>")
    parts.append("</ul>")
    for o in report.outcomes:
        p = o.producer
        parts.append(f"<section id='{p.name}'><h2>{html.escape(p.title)}</h2>")
        if o.skipped:
            parts.append(f"<p class='skipped'>Skipped: {html.escape(o.skipped)}.</p>")
        elif o.error:
            parts.append(f"<p class='failed'>FAILED: {html.escape(o.error)}</p>")
        for f in o.files:
            f = Path(f)
            if not f.is_file():
                parts.append(f"<p class='failed'>missing file {html.escape(f.name)}</p>")
                continue
            try:
                rel = f.resolve().relative_to(out).as_posix()
            except ValueError:
                parts.append(f"<p class='failed'>{html.escape(str(f))} is outside the "
                             f"output folder</p>")
                continue
            href = html.escape(rel, quote=True)
            if f.suffix == ".png":
                cap = p.captions.get(f.name, p.title)
                full = (" (The page shows it reduced: select the figure for its full size.)"
                        if _png_width(f) >= 2 * _PAGE_PX else "")
                parts.append(f"<figure><a href='{href}'><img src='{href}' "
                             f"alt='{html.escape(cap, quote=True)}'></a>"
                             f"<figcaption>{html.escape(cap + full)}</figcaption></figure>")
            elif f.suffix == ".csv":
                parts.append(_csv_table(f))
                parts.append(f"<p><a href='{href}'>{html.escape(rel)}</a></p>")
            else:
                parts.append(f"<p><a href='{href}'>{html.escape(rel)}</a></p>")
        if p.source:
            parts.append(f"<p class='skipped'>Source: {html.escape(p.source)}</p>")
        parts.append("</section>")
    parts.append("</body></html>\n")
    from ..io.output import write_atomic

    return write_atomic(report.index, "\n".join(parts).encode("utf-8"), "--out")
