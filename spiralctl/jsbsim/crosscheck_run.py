"""One cross-check as ``spiralctl crosscheck`` runs it: :func:`crosscheck_run`.

The aircraft file given, or one imported from the JSBSim model now (at the
speed, altitude and turn of the check: its fits through JSBSim's values and
alpha-slopes there), then :func:`spiralctl.jsbsim.crosscheck.crosscheck`. The
command line only renders the :class:`CrossCheckRun` it returns:
:meth:`CrossCheckRun.to_dict` is its ``--json``, :meth:`CrossCheckRun.to_text` its
text.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

__all__ = ["CrossCheckRun", "crosscheck_run"]


@dataclass
class CrossCheckRun:
    """A cross-check with what it was asked.

    Attributes
    ----------
    check : CrossCheck
        What :func:`spiralctl.jsbsim.crosscheck.crosscheck` compared.
    aircraft : Aircraft
        The spiralctl aircraft compared (given, or imported now).
    jsbsim : str
        The JSBSim aircraft name.
    V, phi : float
        Speed [m/s] and bank [rad] asked.
    gamma : float or None
        Flight-path angle asked [rad]; None: JSBSim's free glide.
    altitude : float
        [m]
    """

    check: object
    aircraft: object
    jsbsim: str
    V: float
    phi: float
    gamma: float | None
    altitude: float

    def to_dict(self) -> dict:
        """:meth:`CrossCheck.as_dict` (every dimensional key with its unit): the JSON of
        ``spiralctl crosscheck``."""
        return self.check.as_dict()

    def to_text(self) -> str:
        """The trims and modes side by side, then the three flights and their RMS gaps."""
        from .crosscheck import mode_gaps

        d = math.degrees
        cc = self.check
        jt, st = cc.jsbsim_trim, cc.turn
        lines = [f"Cross-check of the aircraft file '{self.aircraft.name}' against the JSBSim "
                 f"model {self.jsbsim}: V = {self.V:g} m/s, phi0 = {d(self.phi):g} deg, "
                 f"gamma0 = {d(jt.gamma):.3f} deg"
                 + (" (JSBSim's free glide)" if self.gamma is None else "")
                 + f", altitude {self.altitude:g} m",
                 f"  {'trim':<16} {'JSBSim':>10} {'spiralctl':>10}"]
        for n in ("alpha", "beta", "theta", "psi_dot", "delta_e", "delta_a", "delta_r"):
            unit = "deg/s" if n == "psi_dot" else "deg"
            lines.append(f"  {n:<16} {d(getattr(jt, n)):10.3f} {d(getattr(st, n)):10.3f}  {unit}")
        lines.append(f"  JSBSim trim: {jt.evaluations} evaluations, residual {jt.residual:.2g}, "
                     f"force along the velocity {jt.hold_force:.1f} N")
        if cc.thrust is not None:
            lines.append(f"  spiralctl speed free: trim thrust at JSBSim's glide {cc.thrust:.1f} N "
                         "(held; zero if the file's drag is JSBSim's)")
        jsb = "JSBSim (constant V)" if cc.thrust is None else "JSBSim (V free)"
        lines.append(f"  {'mode':<16} {jsb:>24} {'spiralctl eig':>24}  gap re, im")

        def ev(lam, osc):
            return f"{lam.real:.4g} +- {abs(lam.imag):.4g}j" if osc else f"{lam.real:.4g}"
        for a, b, gre, gim in mode_gaps(cc.modes_jsbsim, cc.modes_spiralctl):
            la = a.eigenvalue
            if b is None:
                lines.append(f"  {a.name:<16} {ev(la, a.oscillatory):>24} {'-':>24}")
                continue
            lb = b.eigenvalue
            gap = f"{gre * 100:.1f} %" + (f", {gim * 100:.1f} %" if gim is not None else "")
            lines.append(f"  {a.name:<16} {ev(la, a.oscillatory):>24} "
                         f"{ev(lb, b.oscillatory):>24}  {gap}")
        return "\n".join(lines + self._flight_lines())

    def _flight_lines(self):
        d = math.degrees
        cc = self.check
        sms = cc.summaries
        labels = list(sms)
        lines = [f"Elevator step {d(cc.d_delta_e):+g} deg (JSBSim's actual step "
                 f"{d(cc.actual_step):+.3f} deg), T = {cc.T:g} s",
                 f"  {'':<18}" + "".join(f"{lab:>28}" for lab in labels)]
        rows = (("gamma min", "gamma_min_deg", "deg"), ("gamma max", "gamma_max_deg", "deg"),
                ("bank max", "bank_max_deg", "deg"), ("bank final", "bank_final_deg", "deg"),
                ("alpha max", "alpha_max_deg", "deg"), ("height lost", "height_lost_m", "m"),
                ("V min", "V_min", "m/s"))
        for name, key, unit in rows:
            lines.append(f"  {name:<18}" + "".join(f"{sms[lab][key]:28.3f}" for lab in labels)
                         + f"  {unit}")

        def verdict(sm):
            return (f"RECOVERED t*={sm['t_recovery']:.2f} s" if sm["recovered"]
                    else "NOT RECOVERED")
        lines.append(f"  {'Eq. (21) verdict':<18}" + "".join(f"{verdict(sms[lab]):>28}"
                                                             for lab in labels))
        lines.append(f"  {'sustained':<18}" + "".join(
            f"{'yes' if sms[lab]['sustained'] else 'no':>28}" for lab in labels))
        for name, key in (("run ends [s]", "t_end"), ("alpha_stall at [s]", "t_alpha_stall"),
                          ("bank > 90 deg at", "t_bank_beyond_90")):
            lines.append(f"  {name:<18}" + "".join(
                f"{'-' if sms[lab][key] is None else format(sms[lab][key], '.2f'):>28}"
                for lab in labels))
        for lab in labels:
            sm = sms[lab]
            if sm["ended_early"] or sm["t_alpha_stall"] is not None or sm["t_bank_beyond_90"]:
                lines.append(f"  {lab}: {sm['end']}")
        if any(sm["ended_early"] for sm in sms.values()):
            lines.append("  (each column's numbers cover its own run: the runs end at "
                         "different times)")
        for lab, r in cc.rms.items():
            w = cc.rms_window[lab]
            span = (f"over the overlap 0..{w:.2f} s only" if w < cc.T - 1e-6
                    else f"over 0..{w:g} s")
            lines.append(f"  RMS gap of {lab} to spiralctl {span} [deg, deg/s]: "
                         + ", ".join(f"{n} {d(v):.3g}" for n, v in r.items()))
        return lines


def crosscheck_run(jsbsim_aircraft: str, V: float, phi: float, gamma: float | None,
                   d_delta_e: float, T: float = 20.0, *, aircraft=None,
                   altitude: float = 1000.0, loading=None,
                   flaps_deg: float = 0.0, model: str = "constant-speed") -> CrossCheckRun:
    """Cross-check `aircraft` (default: imported from `jsbsim_aircraft` now, at `V`,
    `altitude` and the turn (`phi`, `gamma`), its import warnings silenced) against the
    JSBSim model: :func:`spiralctl.jsbsim.crosscheck.crosscheck` with the same arguments
    (V [m/s], angles [rad], T [s], altitude [m]; `model`: spiralctl's flight model,
    constant-speed or speed-free)."""
    from ..model.trim import check_condition
    from .crosscheck import crosscheck

    check_condition(V, phi, 0.0 if gamma is None else gamma)
    if aircraft is None:
        from ..aircraft.aircraft_file import parse_aircraft
        from .importer import import_jsbsim, loader_knows_new_terms

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = import_jsbsim(jsbsim_aircraft, None, V=V, altitude=altitude,
                              flaps_deg=flaps_deg, loading=loading,
                              new_terms=loader_knows_new_terms(), match_turn=(phi, gamma))
            aircraft = parse_aircraft(r.text, f"<{jsbsim_aircraft} imported>")
    cc = crosscheck(aircraft, jsbsim_aircraft, V, phi, gamma, d_delta_e, T, altitude=altitude,
                    loading=loading, flaps_deg=flaps_deg, model=model)
    return CrossCheckRun(cc, aircraft, jsbsim_aircraft, V, phi, gamma, altitude)
