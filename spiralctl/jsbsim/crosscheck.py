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
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a
   Spiral Dive (seed paper), Sec. II, Sec. IV, Eq. (21).
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, TrimError
from .importer import FDM, FT, JSBSimError, require_jsbsim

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
    "summary",
    "rms_gap",
    "FLEET",
    "fleet",
]

HOLD_FORCE = "spiralctl_speed_hold"
#: Time constant of the speed-error correction of the held speed [s].
HOLD_TAU = 0.5


class _Tmp:
    """A temporary folder removed when the object is collected."""

    def __init__(self):
        self.path = Path(tempfile.mkdtemp(prefix="spiralctl-jsbsim-"))

    def __del__(self):
        shutil.rmtree(self.path, ignore_errors=True)


def held_speed_copy(aircraft: str, cg_in, root=None):
    """A temporary copy of a JSBSim aircraft with a force along the velocity at the CG.

    Parameters
    ----------
    aircraft : str
        JSBSim aircraft name.
    cg_in : (float, float, float)
        Centre of gravity in JSBSim's structural frame [in].

    Returns
    -------
    (folder, keeper)
        The aircraft folder to load from, and an object that deletes it
        when dropped. The force's magnitude is the property
        ``external_reactions/spiralctl_speed_hold/magnitude`` [lbf].
    """
    jsbsim = require_jsbsim()
    root = Path(root or jsbsim.get_default_root_dir())
    src = root / "aircraft" / aircraft
    tmp = _Tmp()
    dst = tmp.path / aircraft
    dst.mkdir()
    for f in src.iterdir():
        if f.name != f"{aircraft}.xml":
            (dst / f.name).symlink_to(f)
    tree = ET.parse(src / f"{aircraft}.xml")
    top = tree.getroot()
    ext = top.find("external_reactions")
    if ext is None:
        ext = ET.SubElement(top, "external_reactions")
    force = ET.SubElement(ext, "force", name=HOLD_FORCE, frame="WIND")
    loc = ET.SubElement(force, "location", unit="IN")
    for ax, v in zip("xyz", cg_in):
        ET.SubElement(loc, ax).text = f"{v:.9g}"
    d = ET.SubElement(force, "direction")
    for ax, v in zip("xyz", (1, 0, 0)):
        ET.SubElement(d, ax).text = str(v)
    tree.write(dst / f"{aircraft}.xml")
    return dst.parent, tmp


@dataclass(frozen=True)
class JSBSimTrim:
    """A gliding turn of the JSBSim model (SI, radians).

    ``hold_force`` is the force along the velocity [N] (0 for a free glide);
    ``cmd`` the surface commands; ``delta_*`` the positions read back.
    """

    V: float
    phi: float
    gamma: float
    alpha: float
    beta: float
    theta: float
    psi_dot: float
    p: float
    q: float
    r: float
    delta_e: float
    delta_a: float
    delta_r: float
    cmd: tuple
    hold_force: float
    residual: float
    evaluations: int

    @property
    def x(self):
        """State [alpha, beta, p, q, r, phi, theta]."""
        return np.array([self.alpha, self.beta, self.p, self.q, self.r, self.phi, self.theta])

    def as_dict(self, degrees=True):
        k = 180 / math.pi if degrees else 1.0
        out = {"V": self.V}
        for n in ("phi", "gamma", "alpha", "beta", "theta", "psi_dot", "p", "q", "r",
                  "delta_e", "delta_a", "delta_r"):
            out[n + ("_deg" if degrees else "")] = getattr(self, n) * k
        out.update(hold_force_N=self.hold_force, residual=self.residual,
                   evaluations=self.evaluations)
        return out


class _Model:
    """A loaded JSBSim model with the speed-holding force, evaluated at trim states."""

    def __init__(self, aircraft, altitude, loading=None, flaps_deg=0.0):
        plain = FDM(aircraft, altitude=altitude, loading=loading, flaps_deg=flaps_deg)
        plain.state(0.1, 0.0, V=35.0, hold=True)
        cg = plain.mass_properties()["cg_in"]
        folder, self._keep = held_speed_copy(aircraft, cg)
        self.fdm = FDM(aircraft, altitude=altitude, loading=loading, flaps_deg=flaps_deg,
                       aircraft_path=folder / aircraft)
        f = self.fdm
        self.mass = f.get("inertia/mass-slugs")  # slug
        self.force_prop = f"external_reactions/{HOLD_FORCE}/magnitude"
        if self.force_prop not in f.catalog:
            raise JSBSimError(f"{aircraft}: the speed-holding force did not load")
        # Command -> position maps of the three surfaces (piecewise linear, monotonic).
        self.cmds = np.linspace(-1, 1, 41)
        pos = []
        for c in self.cmds:
            f.command(c, c, c)
            f.state(0.1, 0.0, V=35.0, hold=True)
            pos.append(f.positions())
        f.command(0.0, 0.0, 0.0)
        self.pos = np.array(pos).T  # (3, 41)

    def cmd_for(self, j, position):
        """Command of surface j (0 e, 1 a, 2 r) that gives `position` [rad]."""
        p = self.pos[j]
        if p[-1] < p[0]:
            return float(np.interp(position, p[::-1], self.cmds[::-1]))
        return float(np.interp(position, p, self.cmds))

    def set_trim_state(self, V, phi, alpha, beta, theta, psi_dot, cmd, force_N, h=None):
        f = self.fdm
        p = -psi_dot * math.sin(theta)
        q = psi_dot * math.sin(phi) * math.cos(theta)
        r = psi_dot * math.cos(phi) * math.cos(theta)
        f.command(*cmd)
        f.set(self.force_prop, force_N / 4.4482216152605)
        f.state(alpha, beta, V=V, p=p, q=q, r=r, phi=phi, theta=theta, h=h, hold=False)
        return p, q, r

    def accelerations(self):
        g = self.fdm.get
        return np.array([g("accelerations/udot-ft_sec2"), g("accelerations/vdot-ft_sec2"),
                         g("accelerations/wdot-ft_sec2"), g("accelerations/pdot-rad_sec2"),
                         g("accelerations/qdot-rad_sec2"), g("accelerations/rdot-rad_sec2")])

    def sin_gamma(self):
        g = self.fdm.get
        return -g("velocities/v-down-fps") / g("velocities/vt-fps")


def jsbsim_trim(model: _Model, V, phi, gamma=None, guess=None, *, tol=1e-9, max_iter=30):
    """Newton's method on JSBSim's accelerations for the gliding turn.

    Unknowns alpha, beta, theta, psi_dot and the three surface commands
    (plus the force along the velocity when `gamma` is given); equations:
    the six body accelerations vanish, the side force vanishes (coordinated,
    as Eq. 10 of the spiralctl trim), and, with `gamma` given, the flight
    path angle is gamma. Engine off: with `gamma` None the glide angle is
    what the speed equation makes it.

    Parameters
    ----------
    guess : dict, optional
        alpha, beta, theta, psi_dot [rad], delta_e, delta_a, delta_r
        (positions [rad]), e.g. from the spiralctl trim.
    """
    m = model
    given = gamma is not None
    if guess is None:
        guess = {"alpha": math.radians(8), "beta": 0.0,
                 "theta": (gamma or math.radians(-8)) + math.radians(8) * math.cos(phi),
                 "psi_dot": 9.81 * math.tan(phi) / V, "delta_e": math.radians(-8),
                 "delta_a": 0.0, "delta_r": 0.0}
    z = np.array([guess["alpha"], guess["beta"], guess["theta"], guess["psi_dot"],
                  m.cmd_for(0, guess["delta_e"]), m.cmd_for(1, guess["delta_a"]),
                  m.cmd_for(2, guess["delta_r"])] + ([0.0] if given else []))
    Vf = V / FT
    n_eval = 0

    def resid(zz):
        nonlocal n_eval
        n_eval += 1
        force = zz[7] if given else 0.0
        m.set_trim_state(V, phi, zz[0], zz[1], zz[2], zz[3], tuple(zz[4:7]), force * 1000.0)
        a = m.accelerations()
        out = [a[0] / Vf, a[1] / Vf, a[2] / Vf, a[3], a[4], a[5],
               m.fdm.get("forces/fby-aero-lbs") / (m.mass * Vf)]
        if given:
            out.append(m.sin_gamma() - math.sin(gamma))
        return np.array(out)

    R = resid(z)
    for _ in range(max_iter):
        if np.max(np.abs(R)) < tol:
            break
        J = np.empty((R.size, z.size))
        for j in range(z.size):
            h = 1e-6 if j < 4 else 1e-5
            if given and j == 7:
                h = 1e-4
            zp, zm = z.copy(), z.copy()
            zp[j] += h
            zm[j] -= h
            J[:, j] = (resid(zp) - resid(zm)) / (2 * h)
        try:
            step = -np.linalg.solve(J, R)
        except np.linalg.LinAlgError:
            raise TrimError("JSBSim trim: singular Jacobian") from None
        lam = 1.0
        for _ls in range(12):
            zt = z + lam * step
            Rt = resid(zt)
            if np.all(np.isfinite(Rt)) and np.max(np.abs(Rt)) < np.max(np.abs(R)):
                z, R = zt, Rt
                break
            lam /= 2
        else:
            break
    res = float(np.max(np.abs(R)))
    if not res < 1e-6:
        raise TrimError(f"JSBSim trim at V = {V:g} m/s, phi = {math.degrees(phi):g} deg did not "
                        f"converge (residual {res:.3g} after {n_eval} evaluations)")
    force = z[7] * 1000.0 if given else 0.0
    p, q, r = m.set_trim_state(V, phi, z[0], z[1], z[2], z[3], tuple(z[4:7]), force)
    de, da, dr = m.fdm.positions()
    cmd = tuple(float(v) for v in z[4:7])
    if np.any(np.abs(cmd) >= 1.0):
        raise TrimError(f"JSBSim trim needs a surface at full travel (commands {cmd})")
    return JSBSimTrim(V=V, phi=phi, gamma=math.asin(m.sin_gamma()), alpha=z[0], beta=z[1],
                      theta=z[2], psi_dot=z[3], p=p, q=q, r=r, delta_e=de, delta_a=da,
                      delta_r=dr, cmd=cmd, hold_force=force, residual=res, evaluations=n_eval)


def jsbsim_linearize(model: _Model, tr: JSBSimTrim, h=1e-5):
    """A = df/dx of JSBSim's equations at constant speed, by central differences.

    States alpha, beta, p, q, r, phi, theta of the spiralctl model; the
    controls and the force along the velocity stay at the trim. alpha-dot
    and beta-dot come from JSBSim's body accelerations, p', q', r' are
    JSBSim's, phi' and theta' the Euler kinematics (Eqs. 6-7).
    """
    m = model

    def f(x):
        al, be, p, q, r, ph, th = x
        m.fdm.command(*tr.cmd)
        m.fdm.set(m.force_prop, tr.hold_force / 4.4482216152605)
        m.fdm.state(al, be, V=tr.V, p=p, q=q, r=r, phi=ph, theta=th, hold=False)
        g = m.fdm.get
        u, v, w = g("velocities/u-fps"), g("velocities/v-fps"), g("velocities/w-fps")
        ud, vd, wd, pd, qd, rd = m.accelerations()
        Vt = math.sqrt(u * u + v * v + w * w)
        Vd = (u * ud + v * vd + w * wd) / Vt
        ad = (u * wd - w * ud) / (u * u + w * w)
        bd = (vd * Vt - v * Vd) / (Vt * math.sqrt(u * u + w * w))
        phd = p + (q * math.sin(ph) + r * math.cos(ph)) * math.tan(th)  # Eq. (6)
        thd = q * math.cos(ph) - r * math.sin(ph)  # Eq. (7)
        return np.array([ad, bd, pd, qd, rd, phd, thd])

    x0 = tr.x
    A = np.empty((7, 7))
    for j in range(7):
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        A[:, j] = (f(xp) - f(xm)) / (2 * h)
    return A


@dataclass(frozen=True)
class History:
    """A flown time history (SI, radians); any source.

    ``turn`` is the trim it started from (a :class:`JSBSimTrim` or a
    :class:`spiralctl.trim.GlidingTurn`); ``t_recovery`` the t* of Eq. (21).
    """

    label: str
    t: np.ndarray = field(repr=False)
    alpha: np.ndarray = field(repr=False)
    beta: np.ndarray = field(repr=False)
    p: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    r: np.ndarray = field(repr=False)
    phi: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    gamma: np.ndarray = field(repr=False)
    V: np.ndarray = field(repr=False)
    height: np.ndarray = field(repr=False)
    delta_e: np.ndarray = field(repr=False)
    status: str = "completed"
    turn: object = field(default=None, repr=False)
    t_recovery: float | None = None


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


def fly_jsbsim(model: _Model, tr: JSBSimTrim, d_delta_e: float, T: float, *, hold_speed: bool,
               label: str) -> History:
    """Fly JSBSim from its trim after an elevator step of `d_delta_e` [rad] (position).

    Aileron and rudder commands stay at trim. With `hold_speed` the force
    along the velocity is updated every step to keep V (module docstring);
    otherwise it stays at its trim value.
    """
    f = model.fdm
    g = f.get
    m_slug = model.mass
    V0 = tr.V / FT
    model.set_trim_state(tr.V, tr.phi, tr.alpha, tr.beta, tr.theta, tr.psi_dot, tr.cmd,
                         tr.hold_force)
    # Controls fixed at positions, as in spiralctl: JSBSim flies with its trim
    # status on, so that its FCS actuators are perfect (lag, rate limit,
    # hysteresis and delays bypassed; the c172x's elevator has a 0.05 rad
    # hysteresis that would otherwise shrink the step). At altitude with the
    # engine off nothing else in JSBSim reads the trim status (ground
    # reactions, fuel burn).
    f.fdm.set_trim_status(True)
    f.command(de=model.cmd_for(0, tr.delta_e + d_delta_e))
    F = tr.hold_force / 4.4482216152605
    dt = f.fdm.get_delta_t()
    n = int(round(T / dt))
    names = ("aero/alpha-rad", "aero/beta-rad", "velocities/p-rad_sec", "velocities/q-rad_sec",
             "velocities/r-rad_sec", "attitude/phi-rad", "attitude/theta-rad",
             "flight-path/gamma-rad", "velocities/vt-fps", "position/h-sl-meters",
             f.de_prop)
    rec = np.empty((n + 1, len(names) + 1))
    status = "completed"
    k = 0
    try:
        for k in range(n + 1):
            rec[k, 0] = g("simulation/sim-time-sec")
            for j, nm in enumerate(names):
                rec[k, j + 1] = g(nm)
            if k == n:
                break
            if hold_speed:
                u, v, w = g("velocities/u-fps"), g("velocities/v-fps"), g("velocities/w-fps")
                Vt = math.sqrt(u * u + v * v + w * w)
                Vd = (u * g("accelerations/udot-ft_sec2") + v * g("accelerations/vdot-ft_sec2")
                      + w * g("accelerations/wdot-ft_sec2")) / Vt
                F = F - m_slug * Vd + m_slug * (V0 - Vt) / HOLD_TAU
            f.set(model.force_prop, F)
            if not f.fdm.run():
                status = "failed"
                break
            if abs(g("attitude/theta-rad")) > math.radians(85):
                status = "euler_singularity"
                k += 1
                rec[k, 0] = g("simulation/sim-time-sec")
                for j, nm in enumerate(names):
                    rec[k, j + 1] = g(nm)
                break
    finally:
        f.command(*tr.cmd)
    rec = rec[:k + 1]
    t = rec[:, 0] - rec[0, 0]
    h = History(label=label, t=t, alpha=rec[:, 1], beta=rec[:, 2], p=rec[:, 3], q=rec[:, 4],
                r=rec[:, 5], phi=rec[:, 6], theta=rec[:, 7], gamma=rec[:, 8],
                V=rec[:, 9] * FT, height=rec[:, 10], delta_e=rec[:, 11], status=status, turn=tr)
    from ..analysis import criteria

    sg = np.sin(h.gamma)
    return dataclasses.replace(h, t_recovery=criteria.eq21_time(h.t, sg, np.gradient(sg, h.t)))


def _history_of(resp, label) -> History:
    return History(label=label, t=resp.t, alpha=resp.alpha, beta=resp.beta, p=resp.p, q=resp.q,
                   r=resp.r, phi=resp.phi, theta=resp.theta, gamma=resp.gamma,
                   V=np.full(resp.t.size, resp.turn.V), height=resp.position[2],
                   delta_e=resp.delta_e, status=resp.status, turn=resp.turn,
                   t_recovery=resp.t_recovery)


def summary(h: History, alpha_stall: float, phi0: float, T: float | None = None) -> dict:
    """The compared numbers of one history (degrees)."""
    rec, sus, t_star, lost = verdict(h, alpha_stall, T)
    s = 1.0 if phi0 >= 0 else -1.0
    d = math.degrees
    return {"status": h.status, "t_end": float(h.t[-1]),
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

    def as_dict(self) -> dict:
        def modes(ms):
            return [{"name": m.name, "real": m.eigenvalue.real, "imag": abs(m.eigenvalue.imag)}
                    for m in ms]
        d = math.degrees
        return {"jsbsim_trim": self.jsbsim_trim.as_dict(),
                "spiralctl_trim": self.turn.as_dict(degrees=True),
                "modes": {"jsbsim": modes(self.modes_jsbsim),
                          "spiralctl": modes(self.modes_spiralctl)},
                "d_delta_e_deg": d(self.d_delta_e), "jsbsim_actual_step_deg": d(self.actual_step),
                "summaries": self.summaries,
                "rms_vs_spiralctl_deg": {k: {n: d(v) for n, v in r.items()}
                                         for k, r in self.rms.items()}}


def crosscheck(aircraft, jsbsim_aircraft: str, V: float, phi: float, gamma: float | None,
               d_delta_e: float, T: float = 20.0, *, altitude: float = 1000.0,
               loading=None, flaps_deg: float = 0.0) -> CrossCheck:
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
    """
    from ..analysis.modes import modes, mode_table
    from ..analysis.simulate import simulate
    from ..model.trim import check_condition, trim

    check_condition(V, phi, 0.0 if gamma is None else gamma)
    if not (math.isfinite(d_delta_e) and abs(d_delta_e) < math.radians(40)):
        raise InputError(f"elevator step must be within +-40 deg, got {math.degrees(d_delta_e):g}")
    if not (math.isfinite(T) and 0 < T <= 120):
        raise InputError(f"horizon T must be in (0, 120] s, got {T:g}")
    model = _Model(jsbsim_aircraft, altitude, loading=loading, flaps_deg=flaps_deg)
    # Guess for JSBSim from spiralctl at a typical glide.
    try:
        g0 = trim(aircraft, V, phi, math.radians(-8) if gamma is None else gamma)
        guess = {k: getattr(g0, k) for k in ("alpha", "beta", "theta", "psi_dot", "delta_e",
                                               "delta_a", "delta_r")}
    except Exception:
        guess = None
    jt = jsbsim_trim(model, V, phi, gamma, guess)
    turn = trim(aircraft, V, phi, jt.gamma)
    A = jsbsim_linearize(model, jt)
    mj = modes(A)
    ms = mode_table(turn).modes
    held = fly_jsbsim(model, jt, d_delta_e, T, hold_speed=True, label="JSBSim, speed held")
    free = fly_jsbsim(model, jt, d_delta_e, T, hold_speed=False, label="JSBSim, speed free")
    # The step JSBSim flew: the elevator position read back, after the servo's first 0.1 s.
    late = held.t >= min(0.1, held.t[-1])
    actual = float(np.median(held.delta_e[late]) - jt.delta_e)
    resp = simulate(turn, d_delta_e, T)
    sp = _history_of(resp, "spiralctl (constant speed)")
    a_s = aircraft.alpha_stall
    summaries = {h.label: summary(h, a_s, phi, T) for h in (held, free, sp)}
    # spiralctl's own verdicts (event-located t*), not a resampled one.
    summaries[sp.label].update(recovered=bool(resp.recovered), sustained=bool(resp.sustained),
                               t_recovery=resp.t_recovery, height_lost_m=resp.height_lost)
    rms = {held.label: rms_gap(sp, held), free.label: rms_gap(sp, free)}
    return CrossCheck(jsbsim_trim=jt, turn=turn, modes_jsbsim=mj, modes_spiralctl=ms, held=held,
                      free=free, spiralctl=sp, summaries=summaries, rms=rms,
                      d_delta_e=d_delta_e, actual_step=actual, A_jsbsim=A)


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
        gaps = {}
        for a, b in match_modes(c.modes_jsbsim, c.modes_spiralctl):
            la, lb = a.eigenvalue, b.eigenvalue
            gaps[a.name] = (abs(lb.real - la.real) / abs(la.real),
                            abs(abs(lb.imag) - abs(la.imag)) / abs(la.imag)
                            if a.oscillatory else 0.0)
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
