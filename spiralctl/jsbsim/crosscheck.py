"""An independent check: the same pull from the same gliding turn in JSBSim and in spiralctl.

:func:`crosscheck` takes an aircraft file (typically made by
``spiralctl import-jsbsim``) and the JSBSim aircraft it came from, and

1. trims both: JSBSim by Newton's method on its own accelerations
   (:func:`jsbsim_trim`; the glide angle free, engine off: the speed
   equation picks it; or the glide angle given, with the speed-holding
   force below as the extra unknown), spiralctl by
   :func:`spiralctl.trim.trim` at the same V, phi and gamma;
2. linearises JSBSim's equations at constant speed about its trim by
   central differences of its accelerations (:func:`jsbsim_linearize`: the
   seven states of the spiralctl model, alpha-dot and beta-dot from the
   body accelerations, which a force along the velocity does not change)
   and names the modes as :func:`spiralctl.modes.modes` does;
3. flies the same actual elevator step (position, not command) in JSBSim
   with the speed held, in JSBSim with the speed free, and in spiralctl
   (:func:`spiralctl.simulate.simulate`, constant speed). JSBSim flies with
   its trim status on, so that its FCS actuators are perfect and the
   surfaces sit at the commanded positions (the step; aileron and rudder at
   trim), as in spiralctl: the c172x's elevator actuator has lag, a 0.05 rad
   hysteresis and a bias that would otherwise fly a smaller step. At
   altitude, engine off, nothing else in JSBSim reads the trim status;
4. compares: gamma min/max, bank max/final, alpha max, height lost, the
   Eq. (21) verdict of [1]_ and the RMS gaps against spiralctl.

Holding JSBSim's speed
----------------------
The spiralctl model holds V constant (Sec. II of [1]_). JSBSim is held to
the same by a force along the velocity at the centre of gravity: an
``<external_reactions>`` force in JSBSim's WIND frame (x along the
relative wind), added to a temporary copy of the aircraft definition
(:func:`held_speed_copy`; the bundled files are not touched), whose
magnitude is set before every time step to cancel the along-path
acceleration of the last step plus a proportional correction of the speed
error (time constant 0.5 s). A force along the velocity changes neither
alpha-dot nor beta-dot nor any moment, so the held JSBSim is exactly the
constant-speed idealisation of the full 6-DOF model, and nothing else.
Rescaling (u, v, w) every step through ``ic/`` and ``run_ic()`` was
rejected: it restarts JSBSim's multistep integrators every frame. With
the speed free, the force stays at its trim value (zero for a free glide).

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. II, Sec. IV, Eq. (21) (full reference: the model reference, section The
   paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .fdm import JSBSimError
from .flight import (History, JSBSimModel, JSBSimTrim, fly_jsbsim,  # noqa: F401
                     held_speed_copy, jsbsim_linearize, jsbsim_trim, windmill_force,
                     windmill_glide)

__all__ = [
    "JSBSimTrim",
    "History",
    "CrossCheck",
    "held_speed_copy",
    "jsbsim_trim",
    "jsbsim_linearize",
    "fly_jsbsim",
    "crosscheck",
    "verdict",
    "match_modes",
    "mode_gaps",
    "summary",
    "rms_gap",
    "FLEET",
    "fleet",
    "windmill_force",
    "windmill_glide",
]

def verdict(h: History, alpha_stall: float, T: float | None = None):
    """The verdicts of :mod:`spiralctl.criteria` on a history.

    Returns (recovered, sustained, t_star, height_lost): recovered is Eq. (21)
    of [1]_ (t* with gamma > 0 and rising, alpha below alpha_stall over the
    run), sustained the stricter criterion; height lost is from the start to
    t* (or to the end without one) [m].
    """
    from ..analysis import criteria

    sg = np.sin(h.gamma)
    t_star = criteria.eq21_time(h.t, sg, np.gradient(sg, h.t))
    stalled = bool(np.any(h.alpha >= alpha_stall))
    T = float(h.t[-1]) if T is None else T
    sus = criteria.sustained(h.t, h.gamma, h.phi, t_star, float(h.gamma[0]), T,
                             stalled=stalled, reached_T=h.t[-1] >= T - 1e-9)
    tend = t_star if t_star is not None else h.t[-1]
    dh = h.height[h.t <= tend] - h.height[0]
    lost = float(-min(dh.min(initial=0.0), 0.0))
    return (t_star is not None and not stalled), bool(sus), t_star, lost


def _history_of(resp, label) -> History:
    return History(label=label, t=resp.t, alpha=resp.alpha, beta=resp.beta, p=resp.p, q=resp.q,
                   r=resp.r, phi=resp.phi, theta=resp.theta, gamma=resp.gamma,
                   V=(np.full(resp.t.size, resp.turn.V) if resp.V is None
                      else np.asarray(resp.V, dtype=float)), height=resp.position[2],
                   delta_e=resp.delta_e, status=resp.status, turn=resp.turn,
                   t_recovery=resp.t_recovery)


#: Why a run ended, by status.
END_REASON = {"completed": "ran to the horizon", "stalled": "stalled (alpha reached alpha_stall)",
              "failed": "the integration failed",
              "euler_singularity": "pitch attitude beyond 85 deg (Euler angles singular)"}


def _first(t, mask):
    i = np.flatnonzero(mask)
    return float(t[i[0]]) if i.size else None


def run_events(h: History, alpha_stall: float, T: float) -> dict:
    """Where a run leaves the model's domain: its end, first stall alpha, first bank past 90 deg.

    Returns t_end [s], status, ended_early (before `T`), t_alpha_stall and
    t_bank_beyond_90 [s] (None if never), and a sentence ``end`` saying
    where and why.
    """
    t_end = float(h.t[-1])
    t_st = _first(h.t, h.alpha >= alpha_stall)
    t_90 = _first(h.t, np.abs(h.phi) >= math.pi / 2)
    early = t_end < T - 1e-6
    why = END_REASON.get(h.status, h.status)
    text = f"ends at {t_end:.2f} s: {why}" if early else f"runs the {T:g} s"
    extra = []
    if t_st is not None and h.status != "stalled":
        extra.append(f"alpha passes alpha_stall = {math.degrees(alpha_stall):.2f} deg at "
                     f"{t_st:.2f} s")
    if t_90 is not None:
        extra.append(f"departs: bank beyond 90 deg at {t_90:.2f} s (largest "
                     f"{math.degrees(np.max(np.abs(h.phi))):.0f} deg)")
    if extra:
        text += "; " + "; ".join(extra)
    return {"t_end": t_end, "status": h.status, "ended_early": early, "t_alpha_stall": t_st,
            "t_bank_beyond_90": t_90, "end": text}


def summary(h: History, alpha_stall: float, phi0: float, T: float | None = None) -> dict:
    """The compared numbers of one history (degrees), with where and why it ended."""
    rec, sus, t_star, lost = verdict(h, alpha_stall, T)
    s = 1.0 if phi0 >= 0 else -1.0
    d = math.degrees
    return {**run_events(h, alpha_stall, float(h.t[-1]) if T is None else T),
            "gamma_min_deg": d(h.gamma.min()), "gamma_max_deg": d(h.gamma.max()),
            "bank_max_deg": d(s * h.phi.max() if s > 0 else h.phi.min()),
            "bank_final_deg": d(h.phi[-1]), "alpha_max_deg": d(h.alpha.max()),
            "height_lost_m": lost, "recovered": rec, "sustained": sus, "t_recovery": t_star,
            "V_min": float(h.V.min()), "V_max": float(h.V.max())}


def rms_gap(a: History, b: History, names=("alpha", "beta", "phi", "gamma", "p", "r")):
    """RMS differences [rad, rad/s] of b against a on a's time grid, over the common time."""
    tend = min(a.t[-1], b.t[-1])
    sel = a.t <= tend
    return {n: float(np.sqrt(np.mean((getattr(a, n)[sel]
                                      - np.interp(a.t[sel], b.t, getattr(b, n))) ** 2)))
            for n in names}


#: The keys of a summary (:func:`summary`) that :meth:`CrossCheck.as_dict` names with
#: their unit.
SUMMARY_UNITS = {"t_recovery": "t_recovery_s", "V_min": "V_min_m_s", "V_max": "V_max_m_s",
                 "t_end": "t_end_s", "t_alpha_stall": "t_alpha_stall_s",
                 "t_bank_beyond_90": "t_bank_beyond_90_s"}


@dataclass(frozen=True)
class CrossCheck:
    """Everything :func:`crosscheck` compared."""

    jsbsim_trim: JSBSimTrim
    turn: object  # spiralctl GlidingTurn
    modes_jsbsim: tuple
    modes_spiralctl: tuple
    held: History
    free: History
    spiralctl: History
    summaries: dict
    rms: dict
    d_delta_e: float
    actual_step: float
    A_jsbsim: np.ndarray = field(repr=False)
    #: label -> end of the common time [s] of the RMS gap (the shorter of the two runs).
    rms_window: dict = field(default_factory=dict)
    T: float = 20.0
    #: spiralctl's flight model (and JSBSim's linearisation): constant-speed or speed-free.
    model: str = "constant-speed"
    #: Speed free: spiralctl's trim thrust at JSBSim's free glide [N] (held over the run);
    #: the drag of the file minus JSBSim's, as a force. None at constant speed.
    thrust: float | None = None

    def as_dict(self) -> dict:
        """The comparison as plain numbers, every dimensional key with its unit (``_deg``,
        ``_deg_s``, ``_m_s``, ``_s``, ``_m``, ``_1_s``, ``_rad_s``): the JSON of
        ``spiralctl crosscheck``."""
        def modes(ms):
            return [{"name": m.name, "real_1_s": m.eigenvalue.real,
                     "imag_rad_s": abs(m.eigenvalue.imag)} for m in ms]
        d = math.degrees
        return {"jsbsim_trim": self.jsbsim_trim.as_dict(),
                "spiralctl_trim": self.turn.as_dict(degrees=True),
                "modes": {"jsbsim": modes(self.modes_jsbsim),
                          "spiralctl": modes(self.modes_spiralctl)},
                "d_delta_e_deg": d(self.d_delta_e), "jsbsim_actual_step_deg": d(self.actual_step),
                "summaries": {k: {SUMMARY_UNITS.get(n, n): v for n, v in s.items()}
                              for k, s in self.summaries.items()},
                "rms_vs_spiralctl": {k: {n + ("_deg_s" if n in ("p", "q", "r") else "_deg"):
                                         d(v) for n, v in r.items()}
                                     for k, r in self.rms.items()},
                "rms_window_s": {k: [0.0, w] for k, w in self.rms_window.items()},
                "rms_over_overlap_only": {k: w < self.T - 1e-6
                                          for k, w in self.rms_window.items()},
                "T_s": self.T, "model": self.model, "thrust_N": self.thrust}


def crosscheck(aircraft, jsbsim_aircraft: str, V: float, phi: float, gamma: float | None,
               d_delta_e: float, T: float = 20.0, *, altitude: float = 1000.0,
               loading=None, flaps_deg: float = 0.0,
               model: str = "constant-speed") -> CrossCheck:
    """Trim, linearise and fly the same elevator step in JSBSim and in spiralctl.

    Parameters
    ----------
    aircraft : Aircraft
        The spiralctl aircraft (e.g. imported from `jsbsim_aircraft`).
    jsbsim_aircraft : str
        JSBSim aircraft name.
    V, phi : float
        Speed [m/s], bank [rad].
    gamma : float or None
        Flight-path angle [rad]; None: JSBSim's free glide (engine off) at
        V and phi, and spiralctl trimmed at that glide angle.
    d_delta_e : float
        Elevator step [rad] (negative: pull), as a position in both.
    altitude : float
        Altitude [m] JSBSim flies at (use the probe altitude of the file).
    model : str
        ``"constant-speed"`` (the paper's model; JSBSim linearised at
        constant speed, 7 states) or ``"speed-free"``: spiralctl flies its
        speed-free model (:mod:`spiralctl.model.flight`) from the same trim,
        its thrust held at the trim value that holds V at JSBSim's free
        glide (``thrust``: zero if the file's drag is JSBSim's), and JSBSim
        is linearised with V an eighth state; the aircraft needs a drag
        model. The RMS gaps are to this run in both cases.
    """
    from ..analysis.modes import modes, mode_table
    from ..analysis.simulate import simulate
    from ..aircraft.aircraft_file import Aircraft
    from ..model.trim import check_condition, trim
    from ..validate import instance, real

    instance(aircraft, "aircraft", Aircraft)
    if not isinstance(jsbsim_aircraft, str):
        raise InputError(f"jsbsim_aircraft must be a JSBSim aircraft name (a str), got "
                         f"{type(jsbsim_aircraft).__name__}")
    for nm, v in (("V", V), ("phi", phi), ("gamma", gamma)):
        if np.ndim(v) and v is not None:
            raise InputError(f"{nm} must be one number, got an array")
    check_condition(V, phi, 0.0 if gamma is None else gamma)
    d_delta_e = real(d_delta_e, "elevator step d_delta_e", unit="rad")
    T = real(T, "horizon T", unit="s")
    altitude, flaps_deg = real(altitude, "altitude", unit="m"), real(flaps_deg, "flaps_deg")
    if loading is not None and not isinstance(loading, dict):
        raise InputError(f"loading must be a dict (point mass -> kg) or None, got "
                         f"{type(loading).__name__}")
    if not isinstance(model, str) or model not in ("constant-speed", "speed-free"):
        raise InputError(f"model must be 'constant-speed' or 'speed-free', got {model!r}")
    free_model = model == "speed-free"
    if free_model:
        from ..model.flight import free_params

        free_params(aircraft)  # a drag model, or a clear error, before any JSBSim work
    if not (math.isfinite(d_delta_e) and abs(d_delta_e) < math.radians(40)):
        raise InputError(f"elevator step must be within +-40 deg, got {math.degrees(d_delta_e):g}")
    from ..validate import T_MIN

    if not (math.isfinite(T) and T_MIN <= T <= 120):
        raise InputError(f"horizon T must be in [{T_MIN:g}, 120] s, got {T:g}")
    jm = JSBSimModel(jsbsim_aircraft, altitude, loading=loading, flaps_deg=flaps_deg)
    # Guess for JSBSim from spiralctl at a typical glide.
    try:
        g0 = trim(aircraft, V, phi, math.radians(-8) if gamma is None else gamma)
        guess = {k: getattr(g0, k) for k in ("alpha", "beta", "theta", "psi_dot", "delta_e",
                                               "delta_a", "delta_r")}
    except Exception:
        guess = None
    jt = jsbsim_trim(jm, V, phi, gamma, guess)
    turn = trim(aircraft, V, phi, jt.gamma)
    A = jsbsim_linearize(jm, jt, speed_free=free_model)
    mj = modes(A)
    ms = mode_table(turn, model=model).modes
    lo_e, hi_e = float(np.min(jm.pos[0])), float(np.max(jm.pos[0]))
    if not lo_e <= jt.delta_e + d_delta_e <= hi_e:
        raise InputError(f"elevator step {math.degrees(d_delta_e):g} deg puts JSBSim's elevator at "
                         f"{math.degrees(jt.delta_e + d_delta_e):.1f} deg, beyond its travel "
                         f"[{math.degrees(lo_e):.1f}, {math.degrees(hi_e):.1f}] deg")
    held = fly_jsbsim(jm, jt, d_delta_e, T, hold_speed=True, label="JSBSim, speed held")
    free = fly_jsbsim(jm, jt, d_delta_e, T, hold_speed=False, label="JSBSim, speed free")
    # The step JSBSim flew: the elevator position read back, after the servo's first 0.1 s.
    late = held.t >= min(0.1, held.t[-1])
    actual = float(np.median(held.delta_e[late]) - jt.delta_e)
    if abs(actual - d_delta_e) > max(0.02 * abs(d_delta_e), math.radians(0.01)):
        raise JSBSimError(f"{jsbsim_aircraft}: JSBSim flew an elevator step of "
                          f"{math.degrees(actual):+.3f} deg where {math.degrees(d_delta_e):+g} "
                          "deg was asked: its flight control system does not hold the surface "
                          "at the command, so the two runs would not be the same manoeuvre")
    thrust = None
    if free_model:
        from ..model.trim import speed_free_turn

        sturn = speed_free_turn(turn, "trim")
        thrust = float(sturn.thrust)
        resp = simulate(sturn, d_delta_e, T, model="speed-free")
    else:
        resp = simulate(turn, d_delta_e, T)
    sp = _history_of(resp, "spiralctl (speed free)" if free_model
                     else "spiralctl (constant speed)")
    a_s = aircraft.alpha_stall
    summaries = {h.label: summary(h, a_s, phi, T) for h in (held, free, sp)}
    # spiralctl's own verdicts (event-located t*), not a resampled one.
    summaries[sp.label].update(recovered=bool(resp.recovered), sustained=bool(resp.sustained),
                               t_recovery=resp.t_recovery, height_lost_m=resp.height_lost)
    if resp.status != "completed" and getattr(resp, "message", ""):
        summaries[sp.label]["end"] = (f"ends at {sp.t[-1]:.2f} s: {resp.message}"
                                      + summaries[sp.label]["end"].partition(";")[1]
                                      + summaries[sp.label]["end"].partition(";")[2])
    rms = {held.label: rms_gap(sp, held), free.label: rms_gap(sp, free)}
    window = {h.label: float(min(sp.t[-1], h.t[-1])) for h in (held, free)}
    return CrossCheck(jsbsim_trim=jt, turn=turn, modes_jsbsim=mj, modes_spiralctl=ms, held=held,
                      free=free, spiralctl=sp, summaries=summaries, rms=rms,
                      d_delta_e=d_delta_e, actual_step=actual, A_jsbsim=A, rms_window=window,
                      T=T, model=model, thrust=thrust)


def match_modes(a, b):
    """Pairs (mode of a, mode of b or None) by name, then by nearest eigenvalue."""
    out, used = [], set()
    for m in a:
        cand = [x for x in b if x.name == m.name and id(x) not in used]
        if not cand:
            cand = [x for x in b if id(x) not in used]
        if not cand:
            out.append((m, None))
            continue
        best = min(cand, key=lambda x: abs(x.eigenvalue - m.eigenvalue))
        used.add(id(best))
        out.append((m, best))
    return out


def mode_gaps(a, b):
    """(mode of a, mode of b or None, real-part gap, imaginary-part gap) of each mode of
    `a` paired by :func:`match_modes`: each gap relative to `a`'s (a fraction; inf where
    `a`'s part is 0), the imaginary gap None for a mode of `a` that does not oscillate,
    both None where the mode has no match."""
    out = []
    for ma, mb in match_modes(a, b):
        if mb is None:
            out.append((ma, None, None, None))
            continue
        la, lb = ma.eigenvalue, mb.eigenvalue
        gre = abs(lb.real - la.real) / abs(la.real) if la.real else math.inf
        gim = abs(abs(lb.imag) - abs(la.imag)) / abs(la.imag) if ma.oscillatory else None
        out.append((ma, mb, gre, gim))
    return out


#: The bundled JSBSim aircraft of the validation: (name, V [m/s], phi [deg], step [deg]),
#: each at a light-aircraft gliding turn it can fly (engine off, glide angle free) and
#: with a pull that keeps spiralctl's constant-speed model below its stall alpha.
FLEET = (
    ("c172p", 35.0, 40.0, -5.0),
    ("c172p", 35.0, -40.0, -5.0),
    ("c172x", 35.0, 40.0, -5.0),
    ("c172x", 35.0, -40.0, -5.0),
    ("c172r", 40.0, 40.0, -5.0),
    ("c182", 40.0, 40.0, -5.0),
    ("pa28", 45.0, 40.0, -5.0),
    ("c310", 60.0, 40.0, -5.0),
    ("J3Cub", 30.0, 30.0, -3.0),
)


def fleet(cases=FLEET, T: float = 20.0, altitude: float = 1000.0):
    """Import and cross-check each case of `cases`; one row (dict) per case.

    Each aircraft is imported at the case's speed (:func:`import_jsbsim`,
    with Ixz, Cy0, Cl0, Cn0 when the loader knows them) and cross-checked
    at its free glide. Rows hold the trims, the largest relative mode gap
    (real and imaginary parts, JSBSim's constant-speed linearisation against
    spiralctl's) and the flown numbers of JSBSim (speed held and free) and
    spiralctl.
    """
    import warnings

    from ..aircraft.aircraft_file import parse_aircraft
    from .importer import import_jsbsim, loader_knows_new_terms

    new = loader_knows_new_terms()
    rows = []
    for name, V, phi, de in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = import_jsbsim(name, None, V=V, altitude=altitude, new_terms=new)
            ac = parse_aircraft(r.text, f"<{name} imported>")
        c = crosscheck(ac, name, V, math.radians(phi), None, math.radians(de), T,
                       altitude=altitude)
        gaps = {a.name: (gre, gim or 0.0) for a, b, gre, gim in
                mode_gaps(c.modes_jsbsim, c.modes_spiralctl) if b is not None}
        s = c.summaries
        held, free, sp = (s[k] for k in ("JSBSim, speed held", "JSBSim, speed free",
                                         "spiralctl (constant speed)"))
        d = math.degrees
        rows.append({
            "aircraft": name, "V": V, "phi_deg": phi, "step_deg": de,
            "gamma0_deg": d(c.jsbsim_trim.gamma), "new_terms": new,
            "alpha_jsbsim_deg": d(c.jsbsim_trim.alpha), "alpha_spiralctl_deg": d(c.turn.alpha),
            "de_jsbsim_deg": d(c.jsbsim_trim.delta_e), "de_spiralctl_deg": d(c.turn.delta_e),
            "da_jsbsim_deg": d(c.jsbsim_trim.delta_a), "da_spiralctl_deg": d(c.turn.delta_a),
            "mode_gap_max": max(max(g) for g in gaps.values()),
            "mode_gap_worst": max(gaps, key=lambda k: max(gaps[k])),
            "modes": {m.name: [m.eigenvalue.real, abs(m.eigenvalue.imag)]
                      for m in c.modes_jsbsim},
            "modes_spiralctl": {m.name: [m.eigenvalue.real, abs(m.eigenvalue.imag)]
                                for m in c.modes_spiralctl},
            "bank_max_held": held["bank_max_deg"], "bank_max_free": free["bank_max_deg"],
            "bank_max_spiralctl": sp["bank_max_deg"],
            "gamma_min_held": held["gamma_min_deg"], "gamma_min_free": free["gamma_min_deg"],
            "gamma_min_spiralctl": sp["gamma_min_deg"],
            "recovered_held": held["recovered"], "recovered_spiralctl": sp["recovered"],
            "rms_phi_held_deg": d(c.rms["JSBSim, speed held"]["phi"]),
            "rms_gamma_held_deg": d(c.rms["JSBSim, speed held"]["gamma"]),
            "check": c,
        })
    return rows
