"""JSBSim's own flight: its trimmed gliding turn, its linear model, an elevator step flown.

:class:`JSBSimModel` (a JSBSim aircraft at an altitude and loading, its
speed optionally held by a force of our own), :func:`jsbsim_trim` (JSBSim's
free gliding turn), :func:`jsbsim_linearize`, :func:`fly_jsbsim` (the pull
flown in JSBSim, recorded as a :class:`History`) and the engine-off
propeller's force. :mod:`spiralctl.jsbsim.importer` and
:mod:`spiralctl.jsbsim.crosscheck` both use it.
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

from ..errors import TrimError
from .fdm import FDM, FT, JSBSimError, read_xml, require_jsbsim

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
    tmp = _Tmp()

    def add_force(top):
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

    _edited_copy(Path(root or jsbsim.get_default_root_dir()), tmp.path / aircraft, aircraft,
                 add_force)
    return tmp.path, tmp


def _edited_copy(src_root: Path, dst: Path, aircraft: str, edit):
    """The folder `dst` (made here) as a copy of JSBSim aircraft `aircraft` of the root
    `src_root`: every file a link to its original but the aircraft's XML, which is read,
    edited in place by ``edit(top)`` (its root element) and written (atomically).
    Returns what `edit` returns."""
    from ..io.output import atomic_file

    src = src_root / "aircraft" / aircraft
    dst.mkdir(parents=True)
    for f in src.iterdir():
        if f.name != f"{aircraft}.xml":
            (dst / f.name).symlink_to(f)
    top = read_xml(src / f"{aircraft}.xml")
    out = edit(top)
    with atomic_file(dst / f"{aircraft}.xml", "--out") as fh:
        ET.ElementTree(top).write(fh)
    return out


#: Sideslip properties a drag function may read (:func:`edited_root`).
BETA_PROPS = ("aero/beta-rad", "aero/mag-beta-rad", "aero/beta-deg", "aero/mag-beta-deg")


def frozen_name(prop: str) -> str:
    """The property that stands in for `prop` when :func:`edited_root` freezes it."""
    return "spiralctl/frozen-" + prop.replace("/", "-")


def edited_root(aircraft: str, *, drop_sideslip_drag: bool = False,
                frozen: dict | None = None, root=None):
    """A temporary JSBSim root whose copy of `aircraft` lacks a feature the model does not have.

    For experiments on JSBSim itself (the bundled files are not touched):
    with `drop_sideslip_drag` every function of the DRAG axis that reads the
    sideslip (:data:`BETA_PROPS`, e.g. the c172p's ``CD_beta |beta|``) is
    removed; with `frozen` ({property: value}, e.g. ``{"aero/Re": 3e6}`` or
    ``{"velocities/mach": 0.07}``) every element of the aircraft that reads
    one of those properties reads a constant instead (a property of its own,
    :func:`frozen_name`, declared in ``<aerodynamics>``), so that its
    coefficients no longer change with the speed through the Reynolds or
    Mach number.

    Returns
    -------
    (root, keeper, edits)
        The root folder to load from (``root=`` of :class:`JSBSimModel`,
        :func:`spiralctl.jsbsim.importer.import_jsbsim`), an object that
        deletes it when dropped, and the number of elements edited.
    """
    jsbsim = require_jsbsim()
    src_root = Path(root or jsbsim.get_default_root_dir())
    tmp = _Tmp()
    for sub in ("engine", "systems"):
        if (src_root / sub).exists():
            (tmp.path / sub).symlink_to(src_root / sub)
    frozen = dict(frozen or {})

    def edit(top):
        edits = 0
        if drop_sideslip_drag:
            for axis in top.iter("axis"):
                if axis.get("name") != "DRAG":
                    continue
                for fn in list(axis.findall("function")):
                    if any((e.text or "").strip() in BETA_PROPS for e in fn.iter()):
                        axis.remove(fn)
                        edits += 1
        for e in top.iter():
            if (e.text or "").strip() in frozen:
                e.text = frozen_name(e.text.strip())
                edits += 1
        aero = top.find("aerodynamics")
        if frozen and aero is None:
            raise JSBSimError(f"{aircraft}: no <aerodynamics> section to declare the frozen "
                              "properties in")
        for name, value in frozen.items():
            prop = ET.Element("property", value=f"{float(value):.9g}")
            prop.text = frozen_name(name)
            aero.insert(0, prop)
        return edits

    edits = _edited_copy(src_root, tmp.path / "aircraft" / aircraft, aircraft, edit)
    return tmp.path, tmp, edits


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
        """The trim's numbers; with `degrees` angles in deg, rates in deg/s, every
        dimensional key named with its unit (``V_m_s``, ``phi_deg``, ``p_deg_s``)."""
        k = 180 / math.pi if degrees else 1.0
        out = {"V" + ("_m_s" if degrees else ""): self.V}
        for n in ("phi", "gamma", "alpha", "beta", "theta", "psi_dot", "p", "q", "r",
                  "delta_e", "delta_a", "delta_r"):
            rate = n in ("psi_dot", "p", "q", "r")
            out[n + (("_deg_s" if rate else "_deg") if degrees else "")] = getattr(self, n) * k
        out.update(hold_force_N=self.hold_force, residual=self.residual,
                   evaluations=self.evaluations)
        return out


class JSBSimModel:
    """A loaded JSBSim model with the speed-holding force, evaluated at trim states.

    `root` is the JSBSim root folder the aircraft is read from (default: the
    package's own), e.g. one holding an edited copy of a bundled aircraft.
    """

    def __init__(self, aircraft, altitude, loading=None, flaps_deg=0.0, root=None):
        plain = FDM(aircraft, altitude=altitude, loading=loading, flaps_deg=flaps_deg, root=root)
        plain.state(0.1, 0.0, V=35.0, hold=True)
        cg = plain.mass_properties()["cg_in"]
        folder, self._keep = held_speed_copy(aircraft, cg, root)
        self.fdm = FDM(aircraft, altitude=altitude, loading=loading, flaps_deg=flaps_deg,
                       root=root, aircraft_path=folder / aircraft)
        f = self.fdm
        f.check_open_loop()  # an FCS in the loop: the model cannot fly its manoeuvre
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


def jsbsim_trim(model: JSBSimModel, V, phi, gamma=None, guess=None, *, tol=1e-9, max_iter=30):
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


def jsbsim_linearize(model: JSBSimModel, tr: JSBSimTrim, h=1e-5, *, speed_free: bool = False):
    """A = df/dx of JSBSim's equations at constant speed, by central differences.

    States alpha, beta, p, q, r, phi, theta of the spiralctl model; the
    controls and the force along the velocity stay at the trim. alpha-dot
    and beta-dot come from JSBSim's body accelerations, p', q', r' are
    JSBSim's, phi' and theta' the Euler kinematics (Eqs. 6-7). With
    `speed_free` the speed V [m/s] is an eighth state (last, as in the
    speed-free model of :mod:`spiralctl.model.flight`), V' the component of
    JSBSim's body acceleration along the velocity (the force along the
    velocity held at its trim value: zero for a free glide); 8 x 8.
    """
    m = model
    n = 8 if speed_free else 7

    def f(x):
        al, be, p, q, r, ph, th = x[:7]
        m.fdm.command(*tr.cmd)
        m.fdm.set(m.force_prop, tr.hold_force / 4.4482216152605)
        m.fdm.state(al, be, V=x[7] if speed_free else tr.V, p=p, q=q, r=r, phi=ph, theta=th,
                    hold=False)
        g = m.fdm.get
        u, v, w = g("velocities/u-fps"), g("velocities/v-fps"), g("velocities/w-fps")
        ud, vd, wd, pd, qd, rd = m.accelerations()
        Vt = math.sqrt(u * u + v * v + w * w)
        Vd = (u * ud + v * vd + w * wd) / Vt
        ad = (u * wd - w * ud) / (u * u + w * w)
        bd = (vd * Vt - v * Vd) / (Vt * math.sqrt(u * u + w * w))
        phd = p + (q * math.sin(ph) + r * math.cos(ph)) * math.tan(th)  # Eq. (6)
        thd = q * math.cos(ph) - r * math.sin(ph)  # Eq. (7)
        out = [ad, bd, pd, qd, rd, phd, thd]
        return np.array(out + [Vd * 0.3048] if speed_free else out)  # ft/s^2 -> m/s^2

    x0 = np.append(tr.x, tr.V) if speed_free else tr.x
    A = np.empty((n, n))
    for j in range(n):
        xp, xm = x0.copy(), x0.copy()
        step = h * max(1.0, abs(x0[j])) if j == 7 else h
        xp[j] += step
        xm[j] -= step
        A[:, j] = (f(xp) - f(xm)) / (2 * step)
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
    #: JSBSim: the force along the velocity applied over each step [N] (None elsewhere).
    hold_force: np.ndarray | None = field(default=None, repr=False)


def fly_jsbsim(model: JSBSimModel, tr: JSBSimTrim, d_delta_e: float, T: float, *, hold_speed: bool,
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
    if not dt > 0:
        raise JSBSimError(f"{f.name}: JSBSim's time step is {dt:g} s: the model cannot be flown")
    n = int(round(T / dt))
    names = ("aero/alpha-rad", "aero/beta-rad", "velocities/p-rad_sec", "velocities/q-rad_sec",
             "velocities/r-rad_sec", "attitude/phi-rad", "attitude/theta-rad",
             "flight-path/gamma-rad", "velocities/vt-fps", "position/h-sl-meters",
             f.de_prop, model.force_prop)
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
            if not f.run():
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
                V=rec[:, 9] * FT, height=rec[:, 10], delta_e=rec[:, 11], status=status, turn=tr,
                hold_force=rec[:, 12] * 4.4482216152605)
    from ..analysis import criteria

    sg = np.sin(h.gamma)
    return dataclasses.replace(h, t_recovery=criteria.eq21_time(h.t, sg, np.gradient(sg, h.t)))


def windmill_force(model: JSBSimModel, tr: JSBSimTrim, T: float = 6.0) -> float:
    """The engine-off propulsive force along the velocity [N], the propeller free to windmill.

    JSBSim's trim (``run_ic()``) starts the engine-off propeller at rest.
    From the trim `tr`, JSBSim is flown `T` s with its speed held
    (:func:`fly_jsbsim`, no step) and its propulsive force
    (``forces/fb[xz]-prop-lbs``) read at the end, along the velocity
    (positive forward; a windmilling propeller's drag is negative). JSBSim's
    piston engines with the engine stopped hold the propeller still: 0.
    """
    h = fly_jsbsim(model, tr, 0.0, T, hold_speed=True, label="windmilling")
    if h.status != "completed":
        raise JSBSimError(f"{model.fdm.name}: the flight to measure the engine-off propeller "
                          f"ended early ({h.status})")
    g = model.fdm.get
    a = g("aero/alpha-rad")
    X, Z = g("forces/fbx-prop-lbs"), g("forces/fbz-prop-lbs")
    return float((X * math.cos(a) + Z * math.sin(a)) * 4.4482216152605)


def windmill_glide(model: JSBSimModel, tr: JSBSimTrim, T: float = 6.0) -> float:
    """JSBSim's free glide angle [rad] at tr.V and tr.phi with the engine-off propeller's force.

    The free glide of :func:`jsbsim_trim` (propeller at rest) corrected by
    the force of :func:`windmill_force`: sin(gamma) = sin(gamma_0) + F / (m g).
    """
    F = windmill_force(model, tr, T)
    m = model.mass * 14.593902937206364
    g = model.fdm.get("accelerations/gravity-ft_sec2") * FT
    return math.asin(math.sin(tr.gamma) + F / (m * g))
