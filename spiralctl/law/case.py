"""One recovery case: the law designed for the aircraft, flown beside the elevator step.

:func:`recovery_case` is what ``spiralctl recover`` computes, and what the
paper's reproduction flies for the Fig. 4 case: the recovery law of
:mod:`spiralctl.law.law` designed at its design point (or, where that point
does not trim for the aircraft, at the requested turn: :func:`design_for`),
the elevator-only step and the law flown from the same gliding turn, the
closed loop's eigenvalues at the design turn and wings level, and, with a
reaction time, each recoverer flown with and without it. The command line
only renders the :class:`RecoveryCase` it returns (:meth:`RecoveryCase.to_dict`
is its ``--json``, :meth:`RecoveryCase.to_text` its text).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import TrimError
from ..model.trim import turn_of
from . import law as lawmod

__all__ = ["RecoveryCase", "design_for", "recovery_case"]

#: The note of a law designed at the requested turn (its design point does not trim).
FALLBACK_NOTE = ("the law's design point (the Fig. 4 case) does not trim for this aircraft; "
                 "designed at the requested turn instead")


def design_for(aircraft, turn):
    """The recovery law for `aircraft`: designed at its design point, or at
    `turn` where that point does not trim; (law, note), the note None or
    :data:`FALLBACK_NOTE`."""
    try:
        return lawmod.design(aircraft), None
    except TrimError:
        return lawmod.design(aircraft, turn), FALLBACK_NOTE


#: The keys of a flight's summary (:func:`spiralctl.law.law.summary`) that
#: :meth:`RecoveryCase.to_dict` names with their unit.
SUMMARY_UNITS = {"t_recovery": "t_recovery_s", "t_wings_level": "t_wings_level_s",
                 "V_min": "V_min_m_s", "V_max": "V_max_m_s"}


#: The names of the recoverers (:data:`spiralctl.law.law.DELAY_RECOVERERS`) in the text.
DELAY_LABELS = {"law": "recovery law", "elevator": "alpha-command pull",
                "pilot": "sequenced pilot"}


def with_units(summary: dict) -> dict:
    """A flight's summary with every dimensional key named with its unit
    (:data:`SUMMARY_UNITS`; the others already are: ``height_lost_m``, ``_deg``)."""
    return {SUMMARY_UNITS.get(k, k): v for k, v in summary.items()}


@dataclass
class RecoveryCase:
    """The elevator-only step and the recovery law from one gliding turn.

    Attributes
    ----------
    start : GlidingTurn or SpeedFreeTurn
        The turn flown (a SpeedFreeTurn on the speed-free model).
    law : RecoveryLaw
    note : str or None
        Why the law was designed elsewhere than its design point.
    d_delta_e, T : float
        The elevator-only step [rad] and the horizon [s].
    model : str
        The flight model (``constant-speed`` or ``speed-free``).
    elevator_only, flown : Response
        The two responses.
    eigenvalues, eigenvalues_wings_level : dict
        :func:`spiralctl.law.law.closed_loop_eigenvalues` at the design turn and
        wings level at the law's gamma_ref (where the recovery ends).
    tau : float or None
        The reaction time [s] of the delayed flights.
    delayed : dict or None
        {recoverer: (summary without delay, summary with it)}, recoverers of
        :data:`spiralctl.law.law.DELAY_RECOVERERS`.
    """

    start: object
    law: object
    note: str | None
    d_delta_e: float
    T: float
    model: str
    elevator_only: object
    flown: object
    eigenvalues: dict
    eigenvalues_wings_level: dict
    tau: float | None = None
    delayed: dict | None = None

    @property
    def turn(self):
        """The GlidingTurn of the start (the law's view of it)."""
        return turn_of(self.start)

    def to_dict(self) -> dict:
        """The case as plain numbers, every dimensional key with its unit (``_deg``,
        ``_m_s``, ``_s``, ``_m``; eigenvalues [1/s] as [real, imaginary] pairs): the JSON
        of ``spiralctl recover``."""
        turn = self.turn
        ac = turn.aircraft
        wl = lawmod.WINGS_LEVEL
        law = self.law

        def eig(d):
            return {k: [[float(z.real), float(z.imag)] for z in v] for k, v in d.items()}

        out = {"V_m_s": turn.V, "phi0_deg": math.degrees(turn.phi),
               "gamma0_deg": math.degrees(turn.gamma), "T_s": self.T,
               "alpha_stall_deg": math.degrees(ac.alpha_stall),
               "elevator_only": dict(with_units(lawmod.summary(self.elevator_only, wl)),
                                     d_delta_e_deg=math.degrees(self.d_delta_e)),
               "law": with_units(lawmod.summary(self.flown, wl)),
               "design_point": {"V_m_s": law.design_turn.V,
                                "phi_deg": math.degrees(law.design_turn.phi),
                                "gamma_deg": math.degrees(law.design_turn.gamma)},
               "K_lateral": law.K.tolist(), "K_elevator": law.K_lon.tolist(),
               "eigenvalues_1_s": eig(self.eigenvalues),
               "eigenvalues_wings_level_1_s": eig(self.eigenvalues_wings_level)}
        if self.note:
            out["note"] = self.note
        if self.model != "constant-speed":
            out["model"] = self.model
            for key, r in (("elevator_only", self.elevator_only), ("law", self.flown)):
                out[key].update(V_min_m_s=float(r.V.min()), V_max_m_s=float(r.V.max()),
                                overspeed=r.overspeed, overstress=r.overstress)
            out["trim_thrust_N"] = self.start.thrust
            out["law"]["thrust"] = lawmod.LAW_THRUST
        if self.delayed is not None:
            out["delay"] = {"tau_s": self.tau, "d_delta_e_deg": math.degrees(self.d_delta_e),
                            **{rec: {"no_delay": with_units(a), "delayed": with_units(b)}
                               for rec, (a, b) in self.delayed.items()}}
        out["aircraft"] = ac.name
        return out

    def to_text(self) -> str:
        """The two recoveries side by side, the notes, the closed-loop eigenvalues and,
        with a reaction time, the delayed flights: the text of ``spiralctl recover``."""
        lines = self._recovery_lines()
        if self.delayed is not None:
            lines += self._delay_lines()
        return "\n".join(lines)

    def _recovery_lines(self):
        from ..analysis.reports import eigenvalue_text

        out, turn, ac, law = self.to_dict(), self.turn, self.turn.aircraft, self.law
        mkw = self.model != "constant-speed"
        de = math.degrees(self.d_delta_e)

        def fmt(v, spec="{:.2f}"):
            return "never" if v is None else (spec.format(v) if isinstance(v, float) else str(v))

        def yes(v, no="NO"):
            return "yes" if v else no

        e, w = out["elevator_only"], out["law"]
        lines = [f"Recovery from V = {turn.V:g} m/s, phi0 = {math.degrees(turn.phi):g} deg, "
                 f"gamma0 = {math.degrees(turn.gamma):g} deg, T = {self.T:g} s (alpha_stall = "
                 f"{out['alpha_stall_deg']:g} deg)"]
        rows = [("", f"elevator {de:+g} deg", "law", ""),
                ("status", e["status"], w["status"], ""),
                ("recovered (Eq. 21)", yes(e["recovered"]), yes(w["recovered"]), ""),
                ("sustained", yes(e["sustained"]), yes(w["sustained"]),
                 "(gamma >= gamma0 after t*, ends level/climbing)"),
                ("time to wings level", fmt(e["t_wings_level_s"]), fmt(w["t_wings_level_s"]),
                 "s (|phi| < 5 deg)"),
                ("time to gamma > 0", fmt(e["t_recovery_s"]), fmt(w["t_recovery_s"]),
                 "s (and rising)"),
                ("height lost to t*", fmt(e["height_lost_m"], "{:.1f}"),
                 fmt(w["height_lost_m"], "{:.1f}"), "m (to the end if no t*)"),
                ("height lost, whole run", fmt(e["height_lost_total_m"], "{:.1f}"),
                 fmt(w["height_lost_total_m"], "{:.1f}"), "m"),
                ("peak load factor", fmt(e["load_factor_max"]), fmt(w["load_factor_max"]), "-"),
                ("peak alpha", fmt(e["alpha_max_deg"]), fmt(w["alpha_max_deg"]), "deg")]
        if mkw:
            rows += [("V min / max", f"{e['V_min_m_s']:.1f} / {e['V_max_m_s']:.1f}",
                      f"{w['V_min_m_s']:.1f} / {w['V_max_m_s']:.1f}",
                      f"m/s (speed-free; thrust {self.start.thrust_law.kind} elevator only, "
                      f"{lawmod.LAW_THRUST} with the law)"),
                     ("overspeed / overstress",
                      f"{'YES' if e['overspeed'] else 'no'} / {'YES' if e['overstress'] else 'no'}",
                      f"{'YES' if w['overspeed'] else 'no'} / {'YES' if w['overstress'] else 'no'}",
                      f"(V_NE {ac.V_NE:.4g} m/s, n_limit {ac.n_limit:g})")]
        wd = max(len(r[0]) for r in rows)
        for name, a, b, unit in rows:
            lines.append(f"  {name:<{wd}}  {a:>16}  {b:>10}  {unit}")
        for label, r in (("elevator only", self.elevator_only), ("law", self.flown)):
            if r.status != "completed":
                lines.append(f"  note ({label}): {r.message}")
        if self.note:
            lines.append(f"  note: {self.note}")
        dp = out["design_point"]
        lines.append(f"Closed-loop eigenvalues [1/s] (law designed at V = {dp['V_m_s']:g} m/s, "
                     f"phi = {dp['phi_deg']:g} deg, gamma = {dp['gamma_deg']:g} deg):")
        for key, what in (("lateral", "lateral design model, A - B K"),
                          ("short_period", "elevator design model (alpha, q, integral)"),
                          ("full", "full linear airframe + servos + integrator, at the design "
                                   "turn")):
            lines.append(f"  {what}:")
            lines.append("    " + ", ".join(eigenvalue_text(z) for z in self.eigenvalues[key]))
        lines.append(f"  full loop wings level at gamma = {math.degrees(law.params.gamma_ref):g} "
                     "deg (where the recovery ends):")
        lines.append("    " + ", ".join(eigenvalue_text(z)
                                        for z in self.eigenvalues_wings_level["full"]))
        return lines

    def _delay_lines(self):
        def f(v, spec="{:.1f}"):
            return "never" if v is None else spec.format(v)

        de, tau = math.degrees(self.d_delta_e), self.tau
        lines = [f"Reaction time: the controls as flown (elevator {de:+g} deg step at t = 0, "
                 f"aileron and rudder at trim) until t = {tau:g} s, then the recovery; "
                 "heights from t = 0 to t* (Eq. 21), or to the end if never",
                 f"  {'':<20} {'height lost [m]':>16} {'':>10} {'t* [s]':>8} {'':>8} "
                 f"{'extra':>8}  {'sustained':>9} {'':>5}",
                 f"  {'':<20} {'no delay':>16} {f'{tau:g} s':>10} {'no delay':>8} "
                 f"{f'{tau:g} s':>8} {'[m]':>8}  {'no delay':>9} {f'{tau:g} s':>5}"]
        for rec, (a, b) in self.delayed.items():
            extra = (b["height_lost_m"] - a["height_lost_m"]) \
                if a["recovered"] and b["recovered"] else None
            ha = f(a["height_lost_m"]) + ("" if a["recovered"] else "*")
            hb = f(b["height_lost_m"]) + ("" if b["recovered"] else "*")
            lines.append(f"  {DELAY_LABELS[rec]:<20} {ha:>16} {hb:>10} "
                         f"{f(a['t_recovery'], '{:.2f}'):>8} {f(b['t_recovery'], '{:.2f}'):>8} "
                         f"{'-' if extra is None else f(extra):>8}  "
                         f"{'yes' if a['sustained'] else 'no':>9} "
                         f"{'yes' if b['sustained'] else 'no':>5}")
        if any(not (a["recovered"] and b["recovered"]) for a, b in self.delayed.values()):
            lines.append("  * not recovered within T: height lost to the end of the flight")
        return lines


def recovery_case(start, d_delta_e: float, T: float, *, model: str = "constant-speed",
                  tau: float | None = None) -> RecoveryCase:
    """Fly the elevator-only step `d_delta_e` [rad] and the recovery law from
    `start` for `T` s (speed free: `start` a SpeedFreeTurn, the elevator-only
    pull on its thrust law, the law on :data:`spiralctl.law.law.LAW_THRUST`),
    with the law's closed-loop eigenvalues; with `tau` [s], also each
    recoverer engaged after that reaction time (constant speed only)."""
    from ..analysis.simulate import simulate
    from ..errors import InputError
    from ..model.trim import GlidingTurn, SpeedFreeTurn, check_elevator_step, trim
    from ..validate import choice, instance, positive, real

    choice(model, "model", ("constant-speed", "speed-free"))
    if model == "speed-free":
        instance(start, "start", SpeedFreeTurn, "a SpeedFreeTurn (the speed-free model)")
    else:
        instance(start, "start", (GlidingTurn, SpeedFreeTurn))
    check_elevator_step(turn_of(start), d_delta_e)
    T = positive(T, "horizon T", unit="s")
    if tau is not None:
        real(tau, "reaction time tau", lo=0.0, unit="s")
    if tau is not None and model != "constant-speed":
        raise InputError("a reaction time is not yet supported with the speed-free model")
    if tau is not None and tau >= T:
        raise InputError(f"the reaction time {tau:g} s must be shorter than the horizon "
                         f"{T:g} s")
    turn = turn_of(start)
    ac = turn.aircraft
    law, note = design_for(ac, turn)
    mkw = {"model": model, "thrust": start.thrust_law.kind} if model != "constant-speed" else {}
    elev = simulate(turn, d_delta_e, T, **mkw)
    # the law sees the GlidingTurn; speed free, it flies the law's thrust (LAW_THRUST)
    flown = lawmod.fly(law, turn, T, **(dict(mkw, thrust=lawmod.LAW_THRUST) if mkw else {}))
    eig = lawmod.closed_loop_eigenvalues(law)
    end = trim(ac, turn.V, 0.0, law.params.gamma_ref, climb=True)
    eig_end = lawmod.closed_loop_eigenvalues(law, end)
    delayed = None
    if tau is not None:
        delayed = {}
        for rec in lawmod.DELAY_RECOVERERS:
            r0 = lawmod.fly_delayed(law, turn, 0.0, d_delta_e, T, recoverer=rec)
            r1 = lawmod.fly_delayed(law, turn, tau, d_delta_e, T, recoverer=rec)
            delayed[rec] = (lawmod.summary(r0), lawmod.summary(r1))
    return RecoveryCase(start=start, law=law, note=note, d_delta_e=d_delta_e, T=T, model=model,
                        elevator_only=elev, flown=flown, eigenvalues=eig,
                        eigenvalues_wings_level=eig_end, tau=tau, delayed=delayed)
