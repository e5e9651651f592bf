"""What ``trim``, ``simulate``, ``compare-linear``, ``eig`` and ``hq`` compute, as result
objects the command line renders.

- :func:`trim_report` -> :class:`TrimReport`: the trim of a gliding turn and, after
  an elevator step, its post-pull equilibrium;
- :func:`elevator_step` -> :class:`ElevatorStep`: the nonlinear response to an
  elevator step from a gliding turn, its verdicts, the post-pull equilibrium,
  and on the speed-free model the same step at constant speed beside it;
- :func:`linear_report` -> :class:`LinearReport`: the same step on the nonlinear
  model and on the two linear models (:func:`spiralctl.analysis.linear.compare_linear`);
- :func:`mode_report` -> :class:`ModeReport`: the named modes about a gliding
  turn (:func:`spiralctl.analysis.modes.mode_table`) with the turn they are of;
- :func:`hq_report` -> :class:`HQReport`: the handling-qualities levels at one
  condition or over a V x phi grid (:mod:`spiralctl.analysis.hq`).

Each has ``to_dict()`` (plain numbers, every dimensional key with its unit:
``_deg``, ``_deg_s``, ``_m_s``, ``_m``, ``_s``, ``_rad_s``, ``_N``; the
``--json`` of its command) and ``to_text()`` (the command's text).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.trim import turn_of

__all__ = ["ElevatorStep", "HQReport", "LinearReport", "ModeReport", "TrimReport",
           "eigenvalue_text", "elevator_step", "hq_report", "linear_report", "mode_report",
           "table_text", "trim_report"]


def table_text(rows, title=None) -> str:
    """Rows (name, value, unit) as aligned text lines under `title`."""
    lines = [title] if title else []
    w = max(len(r[0]) for r in rows)
    for name, value, unit in rows:
        if isinstance(value, float):
            value = f"{value:12.6g}" if math.isfinite(value) else f"{value!s:>12}"
        lines.append(f"  {name:<{w}}  {value!s:>12}  {unit}")
    return "\n".join(lines)


def thrust_law_text(law, digits) -> str:
    """'T0 + T1 V N' of a thrust law, the sign of T1 written once ('2200 - 14.1 V N')."""
    sign = "-" if law.T_1 < 0 else "+"
    return f"{law.T_0:.{digits}g} {sign} {abs(law.T_1):.{digits}g} V N"


def _bank(phi):
    """A bank angle [rad] in [-pi, pi] (unchanged when it is already)."""
    return phi if abs(phi) <= math.pi else math.remainder(phi, 2 * math.pi)


# ---------------------------------------------------------------------------
# trim
# ---------------------------------------------------------------------------

def eigenvalue_text(z) -> str:
    """An eigenvalue as short text: ``-8.221`` (real) or ``-2.847+4.383j``."""
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


#: The rows of the trim's table: (key of :meth:`GlidingTurn.as_dict`, unit).
_TRIM_ROWS = (
    ("alpha", "deg"), ("beta", "deg"), ("theta", "deg"), ("psi_dot", "deg/s"),
    ("p", "deg/s"), ("q", "deg/s"), ("r", "deg/s"), ("delta_e", "deg"), ("delta_a", "deg"),
    ("delta_r", "deg"), ("load_factor", "-"), ("turn_radius", "m"), ("Cs", "- (Eq. 17)"),
    ("Cl_alpha", "1/rad (Eq. 13)"), ("residual", "-"), ("iterations", "-"),
)


@dataclass
class TrimReport:
    """A gliding turn's trim and, after an elevator step, its post-pull equilibrium
    (``spiralctl trim``).

    Attributes
    ----------
    start : GlidingTurn or SpeedFreeTurn
        The trim.
    d_delta_e : float or None
        The elevator step [rad] of the post-pull equilibrium, None for none asked.
    steady : SteadyState or None
        The post-pull equilibrium (Sec. III.C of the paper), None where none was
        asked or found.
    steady_error : str or None
        Why no post-pull equilibrium was found (the message of its TrimError).
    """

    start: object
    d_delta_e: object = None
    steady: object = None
    steady_error: object = None

    @property
    def turn(self):
        """The GlidingTurn of the start."""
        return turn_of(self.start)

    @property
    def speed_free(self) -> bool:
        """The start is a trim of the speed-free model (a SpeedFreeTurn)."""
        return hasattr(self.start, "thrust_law")

    def to_dict(self) -> dict:
        """The trim (:meth:`GlidingTurn.as_dict` or :meth:`SpeedFreeTurn.as_dict`, degrees),
        the aircraft and the post-pull equilibrium (or why there is none): the JSON of
        ``trim``."""
        d = self.start.as_dict(degrees=True)
        d["aircraft"] = self.turn.aircraft.name
        if self.d_delta_e is not None:
            de = math.degrees(self.d_delta_e)
            d["post_pull"] = (dict(self.steady.as_dict(degrees=True), d_delta_e_deg=de)
                              if self.steady is not None else
                              {"d_delta_e_deg": de, "error": self.steady_error})
        return d

    def to_text(self) -> str:
        """The trim's table (with thrust and drag on the speed-free model) and the
        post-pull equilibrium's: the text of ``trim``."""
        from ..io.output import escape

        d = self.start.as_dict(degrees=True)
        rows = [(k, d.get(k + "_deg", d.get(k + "_deg_s", d.get(k + "_m", d.get(k)))), unit)
                for k, unit in _TRIM_ROWS]
        if self.speed_free:
            rows += self._free_rows()
        lines = [table_text(rows, f"Equilibrium gliding turn of {escape(self.turn.aircraft.name)}: "
                                  f"V = {self.turn.V:g} m/s, phi0 = {d['phi_deg']:g} deg, "
                                  f"gamma0 = {d['gamma_deg']:g} deg")]
        if self.d_delta_e is not None:
            de = math.degrees(self.d_delta_e)
            if self.steady is None:
                lines.append(f"Post-pull equilibrium (elevator {de:+g} deg, aileron and rudder "
                             f"held): none found: {self.steady_error}")
            else:
                lines.append(table_text(self._steady_rows(),
                                        f"Post-pull equilibrium (Sec. III.C): elevator {de:+g} "
                                        "deg, aileron and rudder held at trim"))
        return "\n".join(lines)

    def _free_rows(self):
        """Table rows of a speed-free trim: thrust, drag and the drag-device flag."""
        t = self.start
        rows = [("model", "speed-free", ""),
                ("thrust", t.thrust, "N (trim unknown: V' = 0)"), ("drag", t.drag, "N"),
                ("thrust law", t.thrust_law.kind,
                 f"T = {thrust_law_text(t.thrust_law, 6)}")]
        if t.power_off:
            rows.append(("power-off glide", "yes", "gamma solved for with the idle thrust"))
        if t.needs_drag_device:
            rows.append(("NEEDS A DRAG DEVICE", f"{t.thrust:.0f}", "N of thrust < 0: steeper "
                         "than the natural glide at this speed and bank"))
        return rows

    def _steady_rows(self):
        ss = self.steady
        d = ss.as_dict(degrees=True)
        zeta, wn = ss.slow_mode()
        return [("alpha", d["alpha_deg"], "deg"), ("beta", d["beta_deg"], "deg"),
                ("phi", d["phi_deg"], "deg"), ("theta", d["theta_deg"], "deg"),
                ("gamma", d["gamma_deg"], "deg"), ("psi_dot", d["psi_dot_deg_s"], "deg/s"),
                ("delta_e", d["delta_e_deg"], "deg"), ("load_factor", d["load_factor"], "-"),
                ("stable", "yes" if ss.stable else "NO", ""),
                ("slowest mode", f"zeta {zeta:.3f}", f"wn {wn:.4g} rad/s"),
                ("eigenvalues", ", ".join(eigenvalue_text(z) for z in sorted(
                    ss.eigenvalues, key=lambda z: (z.real, z.imag))), "1/s")]


def trim_report(start, d_delta_e=None) -> TrimReport:
    """The trim `start` and, for an elevator step, its post-pull equilibrium.

    Parameters
    ----------
    start : GlidingTurn or SpeedFreeTurn
        The trim (:func:`spiralctl.model.trim.trim` or, speed free,
        :func:`spiralctl.model.trim.trim_speed_free`).
    d_delta_e : float, optional
        Elevator step [rad]: also the steady turn with the elevator stepped and aileron,
        rudder held (:func:`spiralctl.model.trim.steady_state`), on the constant-speed
        model only.

    Returns
    -------
    TrimReport
        Its ``steady`` is None and ``steady_error`` says why where no such steady turn
        is found.

    Raises
    ------
    InputError
        A step from a speed-free trim (not yet supported).
    """
    from ..errors import InputError, TrimError

    rep = TrimReport(start, d_delta_e)
    if d_delta_e is None:
        return rep
    if rep.speed_free:
        raise InputError("the post-pull equilibrium is not yet supported on the speed-free "
                         "model")
    from ..model.trim import steady_state

    try:
        rep.steady = steady_state(start, d_delta_e)
    except TrimError as e:
        rep.steady_error = str(e)
    return rep


# ---------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------

@dataclass
class ElevatorStep:
    """An elevator step flown from a gliding turn (``spiralctl simulate``).

    Attributes
    ----------
    start : GlidingTurn or SpeedFreeTurn
        The trim flown from.
    d_delta_e, T : float
        The step [rad] and the horizon [s].
    response : Response
        The nonlinear response (on the speed-free model with ``comparison``).
    steady : SteadyState or None
        The post-pull equilibrium (constant speed, a nonzero step, where one is found).
    comparison : ModelComparison or None
        On the speed-free model: the same step on both models.
    """

    start: object
    d_delta_e: float
    T: float
    response: object
    steady: object = None
    comparison: object = None

    @property
    def turn(self):
        """The GlidingTurn of the start."""
        return turn_of(self.start)

    def to_dict(self) -> dict:
        """The summary (degrees and SI, each key with its unit): the JSON of ``simulate``."""
        r, t, deg = self.response, self.turn, np.degrees
        out = {
            "V_m_s": t.V, "phi0_deg": math.degrees(t.phi), "gamma0_deg": math.degrees(t.gamma),
            "d_delta_e_deg": math.degrees(self.d_delta_e), "T_s": self.T,
            "status": r.status, "message": r.message, "t_end_s": float(r.t[-1]),
            "gamma_min_deg": float(deg(r.gamma.min())),
            "gamma_max_deg": float(deg(r.gamma.max())),
            # (the history's bank is unwrapped, continuous through a roll; the final bank
            # is given in (-180, 180] deg)
            "phi_final_deg": float(deg(_bank(float(r.phi[-1])))),
            "gamma_final_deg": float(deg(r.gamma[-1])),
            "alpha_max_deg": float(deg(r.alpha.max())),
            "theta_max_deg": float(deg(r.theta.max())),
            "load_factor_max": float(r.load_factor.max()),
            "recovered": bool(r.recovered), "sustained": bool(r.sustained),
            "verdicts": r.verdicts, "t_recovery_s": r.t_recovery,
            "dives_after_recovery": r.dives_after_recovery,
            "height_lost_m": r.height_lost, "height_lost_total_m": r.height_lost_total,
            "post_pull_equilibrium": (self.steady.as_dict(degrees=True)
                                      if self.steady is not None else None),
            "aircraft": t.aircraft.name,
        }
        if self.comparison is not None:
            out.update(self._free_summary())
        return out

    def _free_summary(self):
        cmp = self.comparison
        r, t = cmp.free, cmp.turn
        ac = t.aircraft
        return {"model": "speed-free", "V_min_m_s": float(np.min(r.V)),
                "V_max_m_s": float(np.max(r.V)), "V_final_m_s": float(r.V[-1]),
                "V_NE_m_s": ac.V_NE, "n_limit": ac.n_limit,
                "overspeed": r.overspeed, "overstress": r.overstress,
                "trim_thrust_N": t.thrust, "thrust_model": t.thrust_law.kind,
                "thrust_law": {"T_0_N": t.thrust_law.T_0, "T_1_N_s_m": t.thrust_law.T_1},
                "needs_drag_device": t.needs_drag_device, "power_off": t.power_off,
                "t_depart_constant_speed_s": cmp.t_depart,
                "gamma_tol_deg": math.degrees(cmp.gamma_tol),
                "derivative_mismatch_t0": cmp.derivative_mismatch,
                "constant_speed": cmp.as_dict()["constant_speed"]}

    def to_text(self) -> str:
        """The table, the notes and the verdict lines: the text of ``simulate``."""
        r, s, ss, cmp = self.response, self.to_dict(), self.steady, self.comparison
        deg = np.degrees
        rows = [("status", r.status, ""), ("gamma min", s["gamma_min_deg"], "deg"),
                ("gamma max", s["gamma_max_deg"], "deg"),
                ("gamma final", s["gamma_final_deg"], "deg"),
                ("phi final", s["phi_final_deg"], "deg"),
                ("alpha max", s["alpha_max_deg"], "deg"),
                ("theta max", s["theta_max_deg"], "deg"),
                ("load factor max", s["load_factor_max"], "-"),
                ("t*", r.t_recovery if r.t_recovery is not None else "never",
                 "s (gamma > 0 and rising, Eq. 21)"),
                ("height lost to t*", s["height_lost_m"], "m (to the end if no t*)"),
                ("height lost, whole run", s["height_lost_total_m"], "m")]
        if cmp is not None:
            rows += _free_rows(s, cmp.turn)
        if ss is not None:
            rows += [("post-pull equilibrium", f"{deg(ss.gamma):.2f}",
                      f"deg gamma, phi {deg(ss.phi):.2f} deg, alpha {deg(ss.alpha):.2f} deg, "
                      + ("stable" if ss.stable else "UNSTABLE")
                      + f" (zeta {ss.slow_mode()[0]:.3f})")]
        lines = [table_text(rows, f"Elevator step {s['d_delta_e_deg']:+g} deg from V = "
                                  f"{s['V_m_s']:g} m/s, phi0 = {s['phi0_deg']:g} deg, gamma0 = "
                                  f"{s['gamma0_deg']:g} deg, T = {self.T:g} s"
                                  + (" (speed-free model)" if cmp is not None else ""))]
        if r.status != "completed":
            lines.append(f"  note: {r.message}")
        lines.append(verdict_line(r))
        if cmp is not None:
            lines.append("constant-speed model from the same trim: "
                         + verdict_line(cmp.constant))
        return "\n".join(lines)


def _free_rows(s, t):
    vne = f"{s['V_NE_m_s']:.4g} m/s" if math.isfinite(s["V_NE_m_s"]) else "not given"
    rows = [("V min", s["V_min_m_s"], "m/s"), ("V max", s["V_max_m_s"], "m/s"),
            ("overspeed", "YES" if s["overspeed"] else "no", f"(V > V_NE = {vne})"),
            ("overstress", "YES" if s["overstress"] else "no",
             f"(load factor > n_limit = {s['n_limit']:g})"),
            ("thrust", f"{t.thrust_law.kind}", f"T = {thrust_law_text(t.thrust_law, 6)} "
             f"(trim thrust {t.thrust:.1f} N)"),
            ("leaves constant speed",
             "never" if s["t_depart_constant_speed_s"] is None else s["t_depart_constant_speed_s"],
             f"s (|gamma - gamma_constant_speed| > {s['gamma_tol_deg']:g} deg)"),
            ("derivatives at t=0", s["derivative_mismatch_t0"],
             "max |f_free - f_constant| (and |V'|) at the trim")]
    if t.needs_drag_device:
        rows.append(("NEEDS A DRAG DEVICE", f"{t.thrust:.0f}",
                     "N of trim thrust < 0 (held negative: an air brake)"))
    return rows


def verdict_line(r) -> str:
    """RECOVERED / NOT RECOVERED by Eq. (21), and the sustained verdict, of a Response."""
    if r.recovered:
        eq = f"RECOVERED at t* = {r.t_recovery:.2f} s by Eq. (21) (gamma > 0 and rising)"
    elif r.status == "failed":  # no t* before the failure: no verdict either way
        return ("NO VERDICT: the integration failed before T without meeting Eq. (21) "
                "(see the note)")
    else:
        eq = "NOT RECOVERED by the criterion of Eq. (21)"
    if r.sustained:
        su = "sustained: yes (gamma stays above gamma0 after t*, ends climbing or wings level)"
    elif r.recovered and r.dives_after_recovery:
        su = (f"sustained: NO -- meets Eq. (21), then dives (gamma falls to "
              f"{math.degrees(r.gamma[r.t >= r.t_recovery].min()):.1f} deg, below gamma0)")
    else:
        su = "sustained: NO"
    return f"{eq}; {su}"


def elevator_step(start, d_delta_e: float, T: float, *,
                  model: str = "constant-speed") -> ElevatorStep:
    """Fly the elevator step `d_delta_e` [rad] from the trim `start` for `T` s.

    On the constant-speed model, also the post-pull equilibrium of a nonzero
    step (:func:`spiralctl.model.trim.steady_state`; None where it is not
    found); on the speed-free model (`start` a SpeedFreeTurn), the same step on
    both models (:func:`spiralctl.analysis.compare_models.compare_models`).
    """
    from ..errors import TrimError

    if model == "speed-free":
        from .compare_models import compare_models

        cmp = compare_models(start, d_delta_e, T)
        return ElevatorStep(start, d_delta_e, T, cmp.free, None, cmp)
    from ..model.trim import steady_state
    from .simulate import simulate

    r = simulate(start, d_delta_e, T)
    ss = None
    if d_delta_e != 0:
        try:
            ss = steady_state(start, d_delta_e)
        except TrimError:
            ss = None
    return ElevatorStep(start, d_delta_e, T, r, ss)


# ---------------------------------------------------------------------------
# compare-linear
# ---------------------------------------------------------------------------

@dataclass
class LinearReport:
    """The nonlinear response against the two linear models (``spiralctl compare-linear``,
    paper Figs. 8-9).

    Attributes
    ----------
    start : GlidingTurn or SpeedFreeTurn
        The trim flown from.
    model : str
        The flight model of the three responses.
    comparison : LinearComparison
        :func:`spiralctl.analysis.linear.compare_linear`.
    """

    start: object
    model: str
    comparison: object

    @property
    def turn(self):
        """The GlidingTurn of the start."""
        return turn_of(self.start)

    def to_dict(self) -> dict:
        """The metrics (:meth:`LinearComparison.as_dict`, degrees), the model when speed
        free, and the aircraft: the JSON of ``compare-linear``."""
        d = self.comparison.as_dict(degrees=True)
        if self.model == "speed-free":
            d["model"] = "speed-free"
        d["aircraft"] = self.turn.aircraft.name
        return d

    def to_text(self) -> str:
        """The RMS errors, the lowest gamma and the departure times: the text of
        ``compare-linear``."""
        c, t = self.comparison, self.turn
        deg = math.degrees
        lines = [f"Elevator step {deg(c.nonlinear.d_delta_e):+g} deg from V = {t.V:g} m/s, "
                 f"phi0 = {deg(t.phi):g} deg, gamma0 = {deg(t.gamma):g} deg: nonlinear vs "
                 "linear models (paper Figs. 8-9)"
                 + (", speed-free model" if self.model == "speed-free" else "")]
        if c.nonlinear.status != "completed":
            lines.append(f"  note: nonlinear response {c.nonlinear.message}; compared up to "
                         f"t = {c.t[-1]:.2f} s")
        w = c.rms_window
        lines.append(f"  RMS error over 0-{w:g} s      {'about turn':>12} {'about quasi-eq':>15} "
                     f"{'ratio':>7}")
        for s, unit in (("phi", "deg"), ("gamma", "deg"), ("p", "deg/s")):
            a, b = deg(c.rms["turn"][s]), deg(c.rms["qe"][s])
            lines.append(f"    {s:<6} [{unit}] {'':<13} {a:12.4g} {b:15.4g} "
                         f"{c.rms_ratio(s):7.3g}")
        if c.rms_by_window:
            lines.append("  gamma RMS error [deg] by window  " + "  ".join(
                f"{f'0-{wv:g} s':>9}" for wv in c.rms_by_window))
            for key, label in (("turn", "about turn"), ("qe", "about quasi-eq")):
                lines.append(f"    {label:<30}" + "  ".join(
                    f"{deg(c.rms_by_window[wv][key]['gamma']):9.3g}" for wv in c.rms_by_window))
        lines.append("  gamma min [deg]: " + ", ".join(
            f"{lab} {deg(c.gamma_min[k]):.1f}" for k, lab in
            (("nonlinear", "nonlinear"), ("turn", "about turn"), ("qe", "about quasi-eq"))))
        tol = ", ".join(f"{s} {deg(v):g} {'deg/s' if s == 'p' else 'deg'}"
                        for s, v in c.tolerances.items())
        lines.append(f"  leaves the tolerance ({tol}) at:")
        for key, label in (("turn", "about the gliding turn"),
                           ("qe", "about the quasi-equilibrium")):
            td = c.t_depart[key]
            when = (f"t = {td:.2f} s (first in {c.t_depart_signal[key]})" if td is not None
                    else f"never within {c.t[-1]:.2f} s")
            lines.append(f"    linear {label:<28} {when}")
        return "\n".join(lines)


def linear_report(start, d_delta_e: float, T: float, *,
                  model: str = "constant-speed") -> LinearReport:
    """The elevator step `d_delta_e` [rad] from the trim `start`, for `T` s, on the
    nonlinear model and on both linear models of `model`.

    Parameters
    ----------
    start : GlidingTurn or SpeedFreeTurn
        The trim (a SpeedFreeTurn with ``model="speed-free"``).
    d_delta_e : float
        Elevator step [rad].
    T : float
        Horizon [s].
    model : str
        ``"constant-speed"`` (default) or ``"speed-free"``.

    Returns
    -------
    LinearReport
        With the :func:`spiralctl.analysis.linear.compare_linear` comparison.
    """
    from .linear import compare_linear

    return LinearReport(start, model, compare_linear(start, d_delta_e, T, model=model))


# ---------------------------------------------------------------------------
# eig
# ---------------------------------------------------------------------------

#: Why Cs < 0 (Eq. 17) and a stable spiral-path pair can both be true.
CS_NOTE = ("Cs (Eq. 17) is the wings-level static criterion of the spiral mode; in a banked "
           "turn the spiral and path modes merge into one lightly damped spiral-path pair, "
           "whose stability Cs does not decide")


def _fmt(v, spec="9.4g", none="-"):
    if v is None:
        return f"{none:>{spec.split('.')[0]}}"
    return format(v, spec)


@dataclass
class ModeReport:
    """The named modes about a gliding turn (``spiralctl eig``).

    Attributes
    ----------
    start : GlidingTurn or SpeedFreeTurn
    model : str
    table : ModeTable
    """

    start: object
    model: str
    table: object

    @property
    def turn(self):
        return turn_of(self.start)

    def to_dict(self) -> dict:
        """The modes and coefficients (:meth:`ModeTable.as_dict`), the aircraft, the note on
        Cs and, speed free, the trim thrust: the JSON of ``eig``."""
        d = self.table.as_dict(degrees=True)
        d["aircraft"] = self.turn.aircraft.name
        d["Cs_note"] = CS_NOTE
        if self.model == "speed-free":
            d["trim_thrust_N"] = self.start.thrust
            d["thrust_model"] = self.start.thrust_law.kind
        return d

    def to_text(self) -> str:
        """The table of modes, the phugoid's periods, Cs, Cl_alpha, the separation ratio."""
        from .modes import phugoid_periods

        from ..io.output import escape

        t, mt = self.turn, self.table
        free = self.model == "speed-free"
        lines = [f"Modes of the linear model about the gliding turn of {escape(t.aircraft.name)}: "
                 f"V = {t.V:g} m/s, phi0 = {math.degrees(t.phi):g} deg, gamma0 = "
                 f"{math.degrees(t.gamma):g} deg (alpha = {math.degrees(t.alpha):.2f} deg)"
                 + (f", speed-free model (8 states, thrust {self.start.thrust_law.kind}: "
                    f"{thrust_law_text(self.start.thrust_law, 4)})" if free else ""),
                 f"  {'mode':<16} {'eigenvalue [1/s]':>24} {'wn [rad/s]':>10} {'zeta [-]':>9} "
                 f"{'period [s]':>10} {'t_half [s]':>10} {'t_double[s]':>11}  dominant states"]
        for m in mt.modes:
            lam = m.eigenvalue
            ev = f"{lam.real:.5g} {'+-' if m.oscillatory else '  '} {abs(lam.imag):.5g}j" \
                if m.oscillatory else f"{lam.real:.5g}"
            lines.append(f"  {m.name:<16} {ev:>24} {_fmt(m.wn, '10.4g')} {_fmt(m.zeta, '9.4f')} "
                         f"{_fmt(m.period, '10.4g')} {_fmt(m.t_half, '10.4g')} "
                         f"{_fmt(m.t_double, '11.4g')}  {', '.join(m.dominant)}")
        if "phugoid" in mt and mt["phugoid"].period is not None:
            T_l, T_c = phugoid_periods(self.start)
            lines.append(f"  phugoid period {mt['phugoid'].period:.4g} s; Lanchester's 2 pi V / "
                         f"(g sqrt 2) = {T_l:.4g} s, with the lift lost to pitch rate "
                         f"{T_c:.4g} s (wings-level estimates)")
        lines.append(table_text([("Cs", mt.Cs, "- (Eq. 17; < 0: spiral divergence wings level)"),
                                 ("Cl_alpha", mt.Cl_alpha, "1/rad (Eq. 13)"),
                                 ("separation ratio", mt.separation,
                                  "- (min |lambda| fast / max |lambda| slow)")]))
        merged = [m for m in mt.modes if m.name == "spiral-path"]
        if merged and mt.Cs < 0:
            state = "stable" if merged[0].eigenvalue.real < 0 else "unstable"
            lines.append(f"  why both: Cs < 0 is the wings-level static criterion (Eq. 17); in "
                         f"this banked turn the spiral and path modes merge into the lightly "
                         f"damped spiral-path pair, {state} here")
        return "\n".join(lines)


def mode_report(start, model: str = "constant-speed") -> ModeReport:
    """The named modes of the linear model (`model`) about the trim `start`."""
    from .modes import mode_table

    return ModeReport(start, model, mode_table(start, model))


# ---------------------------------------------------------------------------
# hq
# ---------------------------------------------------------------------------

def _hq_value(v, unit):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    if math.isinf(v):
        return "stable"
    return f"{v:.4g}" + ("" if unit == "-" else f" {unit}")


@dataclass
class HQReport:
    """Handling-qualities levels at one condition or over a V x phi grid (``spiralctl hq``).

    Attributes
    ----------
    aircraft : Aircraft
    V, phi : ndarray
        The speeds [m/s] and banks [deg] judged.
    gamma : float
        Flight-path angle [deg].
    assessment : Assessment or None
        At one condition (:func:`spiralctl.analysis.hq.assess`).
    grid : HQGrid or None
        Over the grid (:func:`spiralctl.analysis.hq.assess_grid`).
    """

    aircraft: object
    V: np.ndarray
    phi: np.ndarray
    gamma: float
    assessment: object = None
    grid: object = None

    def to_dict(self) -> dict:
        """The judgements (one condition) or the levels of every cell: the JSON of ``hq``."""
        if self.assessment is not None:
            d = self.assessment.as_dict(degrees=True)
            d["aircraft"] = self.aircraft.name
            return d
        g = self.grid
        return {"aircraft": self.aircraft.name, "class": g.cls, "category": g.category,
                "gamma_deg": self.gamma,
                "limits": {q: {"bound": lim.bound, "values": list(lim.values),
                               "unit": lim.unit, "requirement": lim.source}
                           for q, lim in g.limits.items()},
                "cells": [{k: (None if isinstance(v, float) and math.isnan(v) else
                               ("inf" if isinstance(v, float) and math.isinf(v) else v))
                           for k, v in r.items()} for r in g.rows(degrees=True)]}

    def columns(self) -> dict:
        """The grid's cells as named columns for a CSV (:meth:`HQGrid.rows`, degrees)."""
        rows = list(self.grid.rows(degrees=True))
        return {k: np.array([r[k] for r in rows]) for k in rows[0]}

    def to_text(self) -> str:
        """The judgements as a table (one condition), or the level of every cell per
        requirement (a grid)."""
        from . import hq

        if self.assessment is None:
            return self._grid_text()
        a = self.assessment
        lines = [f"Handling qualities (MIL-F-8785C) of {self.aircraft.name}, Class {a.cls}, "
                 f"flight-phase category {a.category}: V = {self.V[0]:g} m/s, phi0 = "
                 f"{self.phi[0]:g} deg, gamma0 = {self.gamma:g} deg (alpha = "
                 f"{math.degrees(a.alpha):.2f} deg)",
                 f"  {'quantity':<32} {'mode':<16} {'value':>12}  {'level':<19} "
                 f"{'limit met':<14} {'limits L1 / L2 / L3':<28} requirement"]
        for j in a.judgements:
            lim = j.limit
            op = ">=" if lim.bound == "min" else "<="
            ls = " / ".join("-" if v is None else f"{v:g}" for v in lim.values)
            u = "" if lim.unit == "-" else f" {lim.unit}"
            lines.append(f"  {hq.QUANTITIES[j.quantity][1]:<32} {j.mode or '-':<16} "
                         f"{_hq_value(j.value, lim.unit):>12}  {hq.LEVEL_NAMES[j.level]:<19} "
                         f"{j.met:<14} {op + ' ' + ls + u:<28} {lim.source}")
        lines.append(f"  Dutch roll overall: {hq.LEVEL_NAMES[a.dutch_roll_level]}; worst of all: "
                     f"{hq.LEVEL_NAMES[a.level]}")
        for j in a.judgements:
            if j.note:
                lines.append(f"  note ({hq.QUANTITIES[j.quantity][1]}): {j.note}")
        return "\n".join(lines)

    def _grid_text(self):
        from . import hq

        g, Vs, phis = self.grid, self.V, self.phi
        lines = [f"Handling-qualities levels (MIL-F-8785C) of {self.aircraft.name}, Class "
                 f"{g.cls}, category {g.category}, gamma0 = {self.gamma:g} deg, "
                 f"{Vs.size * phis.size} cells (level per cell; 0: the turn does not trim; "
                 "4: worse than Level 3)"]
        for q, (_mode, label, _unit) in hq.QUANTITIES.items():
            lim = g.limits.get(q)
            lines.append(f"  {label} ({lim.source if lim else ''}):")
            lines.append("    phi [deg] \\ V [m/s] " + " ".join(f"{v:>5g}" for v in Vs))
            for j, p in enumerate(phis):
                lines.append(f"    {p:>20g} " + " ".join(f"{g.levels[q][i, j]:>5d}"
                                                         for i in range(Vs.size)))
        return "\n".join(lines)


def hq_report(aircraft, V, phi, gamma: float = 0.0, cls: str = "I", category: str = "B", *,
              grid: bool = False) -> HQReport:
    """Handling-qualities levels of `aircraft` at the speeds `V` [m/s] and banks `phi`
    [deg] (flight-path angle `gamma` [deg]): at the one condition (one V, one phi, not
    `grid`) the full judgements, else the levels of every cell."""
    from . import hq

    V, phi = np.atleast_1d(np.asarray(V, float)), np.atleast_1d(np.asarray(phi, float))
    if V.size * phi.size == 1 and not grid:
        from ..model.trim import trim

        turn = trim(aircraft, float(V[0]), math.radians(phi[0]), math.radians(gamma))
        return HQReport(aircraft, V, phi, gamma,
                        assessment=hq.assess(turn, cls, category))
    g = hq.assess_grid(aircraft, V, np.radians(phi), math.radians(gamma), cls, category)
    return HQReport(aircraft, V, phi, gamma, grid=g)
