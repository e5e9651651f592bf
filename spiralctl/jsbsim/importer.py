"""Aircraft data from a JSBSim flight dynamics model: probe, fit, write a data file.

:func:`import_jsbsim` loads one of JSBSim's aircraft (the ``jsbsim`` package,
``pip install "spiralctl[jsbsim]"``), probes its aerodynamics at the probe
speed and altitude, fits every derivative of the spiralctl model as a
polynomial in alpha over the flown alpha range and writes an aircraft file
in the format of :mod:`spiralctl.aircraft`, each key with a provenance note
(method, alpha range, fit residual). The fitted alpha range is written as
``[limits] alpha_data_min``, ``alpha_data_max``: a trim outside it warns.

How the FDM is probed (:class:`FDM`)
------------------------------------
* A state is set through JSBSim's initial conditions (``ic/vt-fps``,
  ``ic/alpha-rad``, ``ic/beta-rad``, ``ic/{p,q,r}-rad_sec``, ...) and
  evaluated by ``run_ic()``; the body-axis aerodynamic forces
  ``forces/fb[xyz]-aero-lbs`` and the moments ``moments/[lmn]-aero-lbsft``
  (about the centre of gravity, not about the aerodynamic reference point
  as the per-term ``aero/coefficient/*`` are) give the coefficients.
* ``forces/hold-down = 1`` zeroes the accelerations, so the alpha-dot
  terms vanish; CLadot and Cmadot are the difference between hold-down
  off and on at one state, over the alpha-dot JSBSim used. With hold-down
  off, ``run_ic()`` is repeated until alpha-dot is consistent with the
  accelerations (each call is one fixed-point step, contraction ~0.01).
* Control surfaces are commanded through ``fcs/*-cmd-norm`` with the trim
  status on (the FCS passes commands through at once) and derivatives are
  taken against the positions read back (``fcs/*-pos-rad``), never against
  the commands: the FCS rewrites the positions every frame.
* Alpha ascends (stall hysteresis) from -2 deg up to 20 deg (from -12 deg
  when the lift of 1 g at the probe speed lies below -2 deg: gliders); the probe
  altitude must be above 1.1 spans (no ground effect); the engine is off
  (no prop-wash), one file per flap setting. A lift still rising at 20 deg
  warns: alpha_stall is then the probe's edge, not the stall.
* Each derivative is a central difference (sideslip +-1 deg, each
  non-dimensional rate +-0.01, each surface command +-0.1).

Conventions: body axes, forces and moments about the centre of gravity;
CL is the lift, perpendicular to the velocity in the plane of symmetry
(-Z of the stability axes), Cy the body side force; delta_a is the
differential aileron (left - right)/2 with JSBSim's sign, so that the
fitted Clda carries the sign of the data; an FCS that gives both ailerons
the sign of the command (each position the differential deflection) has
delta_a = (left + right)/2, read from the ailerons' response to the
command (:meth:`FDM._aileron_convention`, named in the file's notes). The product of inertia is
minus JSBSim's ``inertia/ixz-slugs_ft2``: JSBSim's accelerations obey
L = Ixx p' - Ixy q' + ixz r' and N = Izz r' + ixz p' - Iyz q', so the usual
Ixz = integral of x z dm (L = Ix p' - Ixz r') is -ixz (checked by a test).
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .fdm import (FDM, FT, H_CMD, SLUG, JSBSimError,  # noqa: F401 (re-exported)
                  JSBSimImportWarning, bundled_aircraft, require_jsbsim)

__all__ = [
    "JSBSimError",
    "JSBSimImportWarning",
    "FDM",
    "Probe",
    "Fit",
    "ImportResult",
    "require_jsbsim",
    "bundled_aircraft",
    "probe",
    "fit_probe",
    "alpha_stall",
    "stall_beyond_probe",
    "import_jsbsim",
    "NEW_TERMS",
    "loader_knows_new_terms",
    "speed_free_limits",
    "sideslip_drag",
    "SideslipDrag",
]

#: Keys the model gained for real aircraft; omitted with ``new_terms=False``
#: (and so are ``[limits] alpha_data_min``, ``alpha_data_max``).
NEW_TERMS = ("Ixz", "Cy0", "Cl0", "Cn0")
#: Fit residual (max abs error over the range / max abs value) that warns.
RESIDUAL_WARN = 0.05
#: Lowest polynomial degree whose residual is at most this is kept.
RESIDUAL_GOOD = 0.005
#: Derivatives smaller than this (absolute) count as zero in the residual.
SCALE_FLOOR = 1e-4
#: Largest polynomial coefficient written: what the loader accepts
#: (:data:`spiralctl.aircraft.AERO_MAX`).
COEFF_MAX = 1000.0
#: Weight (against 1 inside the range) of the data between alpha = 0 and a range above it.
ANCHOR_WEIGHT = 0.05
#: One-sided control slopes differing by more than this share warn (surface nonlinearity).
NONLINEAR_WARN = 0.1
#: Ixz / Ixx above this warns (the model drops Ixz before it has it).
IXZ_WARN = 0.02
#: Equivalent aileron or rudder [deg] above which the aircraft counts as asymmetric.
ASYM_WARN_DEG = 0.5
#: A table kink is reported when its slope change over the range is this share of the values.
KINK_SIZE = 0.1
#: ... and no other break of a fifth of its size lies within this many degrees [deg].
KINK_ISOLATION = 3.0
#: The fit's slope departing from JSBSim's local (secant) slope by this share warns.
SLOPE_WARN = 0.02
#: Half-width of the local probe at --match-alpha [rad] (within one table segment).
H_LOCAL = math.radians(0.05)
#: Central-difference steps.
H_BETA = math.radians(1.0)
H_RATE = 0.01
#: Probe grid of alpha [deg] (ascending) and its step.
ALPHA_PROBE = (-2.0, 20.0)
#: Lowest alpha the probe reaches [deg]: when the 1-g lift lies below ALPHA_PROBE (a
#: glider, a fast probe), the probe starts here.
ALPHA_PROBE_MIN = -12.0
ALPHA_STEP = 0.5


def loader_knows_new_terms() -> bool:
    """Does :func:`spiralctl.aircraft.load_aircraft` accept Ixz, Cy0, Cl0 and Cn0?

    Tried, not guessed: the shipped aircraft file with the four keys added
    is parsed once.
    """
    global _KNOWS_NEW
    if _KNOWS_NEW is None:
        import warnings as _w

        from ..aircraft.aircraft_file import default_aircraft_path, parse_aircraft
        from ..errors import AircraftFileError

        from ..aircraft.aircraft_file import read_limited

        text = read_limited(default_aircraft_path(), "aircraft file").decode("utf-8")
        text = re.sub(r"(?m)^(Ixz|Cy0|Cl0|Cn0)\s*=.*$", "", text)  # the shipped file may hold them
        text = text.replace("[mass]\n", '[mass]\nIxz = "0 kg*m**2"\n', 1)
        text = text.replace("[aero]\n", "[aero]\nCy0 = 0.0\nCl0 = 0.0\nCn0 = 0.0\n", 1)
        try:
            with _w.catch_warnings():
                _w.simplefilter("ignore")
                parse_aircraft(text, "<new terms probe>")
            _KNOWS_NEW = True
        except AircraftFileError:
            _KNOWS_NEW = False
    return _KNOWS_NEW


_KNOWS_NEW = None


_COEF = {"CL": 0, "CD": 1, "Cy": 2, "Cl": 3, "Cm": 4, "Cn": 5}
_DERIVS = {
    # name: (coefficient, variable)
    "Cyb": ("Cy", "beta"), "Clb": ("Cl", "beta"), "Cnb": ("Cn", "beta"),
    "Cyp": ("Cy", "p"), "Clp": ("Cl", "p"), "Cnp": ("Cn", "p"),
    "CLq": ("CL", "q"), "Cmq": ("Cm", "q"),
    "Cyr": ("Cy", "r"), "Clr": ("Cl", "r"), "Cnr": ("Cn", "r"),
    "CLde": ("CL", "de"), "Cmde": ("Cm", "de"),
    "Clda": ("Cl", "da"), "Cnda": ("Cn", "da"),
    "Cydr": ("Cy", "dr"), "Cldr": ("Cl", "dr"), "Cndr": ("Cn", "dr"),
    "CLadot": ("CL", "adot"), "Cmadot": ("Cm", "adot"),
}
#: Terms JSBSim may have that the model has no place for (measured, reported).
_UNMODELLED = {"Cyda": ("Cy", "da"), "Clde": ("Cl", "de"), "Cnde": ("Cn", "de"),
               "Cmda": ("Cm", "da"), "Cmdr": ("Cm", "dr"), "CLb": ("CL", "beta"),
               "Cmb": ("Cm", "beta")}
#: An unmodelled derivative at a matched turn larger than this (absolute, per rad) warns.
UNMODELLED_WARN = 0.01
#: A coefficient changing with the speed at a fixed state by more than this per unit of
#: ln V (|dC/d ln V|: JSBSim's tables in Reynolds or Mach number) warns.
SPEED_WARN = 1e-4
#: Relative speed step of that measurement, and the sideslip step [rad] of the drag's
#: one-sided slopes in beta either side of beta = 0 (:func:`sideslip_drag`).
H_SPEED = 0.05
H_BETA_DRAG = math.radians(0.1)
#: A drag due to sideslip below this [1/rad] in magnitude is written as 0 (JSBSim's
#: aircraft without one measure 0 to round-off).
CD_BETA_ZERO = 1e-6


@dataclass(frozen=True)
class SideslipDrag:
    """JSBSim's drag due to sideslip as :func:`sideslip_drag` measured it.

    Attributes
    ----------
    value : float
        CD_beta [1/rad] of the model's term ``CD_beta |beta|`` (>= 0), the file's
        ``aero.CD_beta``.
    down, up : float
        The one-sided slopes dCD/dbeta [1/rad] below and above beta = 0.
    alpha : float
        alpha [rad] it was measured at.
    where : str
        At which state (for the file's note).
    """

    value: float
    down: float
    up: float
    alpha: float
    where: str


@dataclass(frozen=True)
class Probe:
    """Derivatives measured on an ascending alpha grid.

    Attributes
    ----------
    alpha : ndarray, shape (N,)
        Angle of attack [rad], ascending.
    static : dict of str to ndarray
        CL, CD, Cy, Cl, Cm, Cn at zero sideslip, rates and surfaces; CD_trim
        the drag with the elevator where it trims Cm = 0 (NaN where that is
        beyond its travel).
    derivs : dict of str to ndarray
        Each model derivative (per rad, or per non-dimensional rate).
    unmodelled : dict of str to ndarray
        Cross derivatives the model has no term for.
    """

    aircraft: str
    V: float
    altitude: float
    alpha: np.ndarray = field(repr=False)
    static: dict = field(repr=False)
    derivs: dict = field(repr=False)
    unmodelled: dict = field(repr=False)
    mass: dict = field(repr=False)
    geometry: dict = field(repr=False)
    limits: dict = field(repr=False)
    rho: float = 0.0
    g: float = 0.0
    flaps_deg: float = 0.0
    evaluations: int = 0
    seconds: float = 0.0
    #: Control derivative -> (N, 2) slopes for a positive and a negative deflection.
    one_sided: dict = field(default_factory=dict, repr=False)
    #: Properties the model reads that nothing defines, created at 0 (:meth:`FDM.run_ic`).
    missing_inputs: tuple = ()
    #: How delta_a is formed from JSBSim's aileron positions (:meth:`FDM._aileron_convention`).
    aileron: str = "(left - right)/2 of fcs/left-aileron-pos-rad, fcs/right-aileron-pos-rad"
    #: alpha [rad] the fits were matched at (import_jsbsim's match), and whether at a turn.
    match_alpha: float | None = None
    match_turn: bool = False
    #: Sideslip [rad] and non-dimensional rates p b/2V, q cbar/2V, r b/2V the probe was taken at.
    state_nd: tuple = (0.0, 0.0, 0.0, 0.0)
    #: "Cl", "Cn" -> {JSBSim function of the ROLL / YAW axis: its coefficient on the grid}
    #: at zero sideslip, rates and surfaces (the terms behind Cl0, Cn0).
    terms: dict = field(default_factory=dict, repr=False)


def probe(fdm: FDM, V: float = 35.0, alpha_deg=ALPHA_PROBE, step_deg: float = ALPHA_STEP,
          alphas=None, commands=(0.0, 0.0, 0.0), state=(0.0, 0.0, 0.0, 0.0)) -> Probe:
    """Measure the static coefficients and every derivative over an alpha grid.

    Parameters
    ----------
    fdm : FDM
    V : float
        Probe speed, true airspeed [m/s].
    alpha_deg : (float, float)
        Grid [deg], probed ascending (stall hysteresis).
    step_deg : float
        Grid step [deg].
    alphas : array of float, optional
        The grid itself [rad, ascending], instead of `alpha_deg`, `step_deg`.
    commands : (float, float, float)
        Elevator, aileron, rudder commands the probe is taken at (the
        surface derivatives are central differences about them); the
        positions there are in ``static["de"]``, ``["da"]``, ``["dr"]``.
    state : (float, float, float, float)
        Sideslip [rad] and body rates p, q, r [rad/s] the probe is taken at
        (the derivatives are central differences about them).

    Returns
    -------
    Probe
    """
    t0 = time.perf_counter()
    if not (math.isfinite(V) and 5.0 <= V <= 150.0):
        raise InputError(f"probe speed V must be in [5, 150] m/s, got {V:g}")
    lo, hi = alpha_deg
    grid = (np.radians(np.arange(lo, hi + 1e-9, step_deg)) if alphas is None
            else np.asarray(alphas, float))
    n_eval = 0
    b, c = fdm.b, fdm.cbar
    k_lat, k_lon = 2 * V / b, 2 * V / c  # non-dimensional rate -> rad/s
    static = {k: [] for k in _COEF}
    derivs = {k: [] for k in _DERIVS}
    unmod = {k: [] for k in _UNMODELLED}
    sides = {k: [] for k, (_c, v) in _DERIVS.items() if v in ("de", "da", "dr")}
    cd_trim = []
    pos0 = []
    base = dict(zip(("de", "da", "dr"), (float(c) for c in commands)))
    fdm.command(**base)
    fdm.check_open_loop(V)
    axis_fns = fdm.axis_functions()
    terms = {"Cl": {n: [] for n in axis_fns["ROLL"]}, "Cn": {n: [] for n in axis_fns["YAW"]}}
    for a in grid:
        def ev(beta=0.0, p=0.0, q=0.0, r=0.0, hold=True):
            nonlocal n_eval
            fdm.state(a, state[0] + beta, V=V, p=state[1] + p, q=state[2] + q,
                      r=state[3] + r, hold=hold)
            n_eval += 1 if hold else 4
            return fdm.coefficients()

        C0 = ev()
        qSb = fdm.get("aero/qbar-psf") * fdm.get("metrics/Sw-sqft") * fdm.get("metrics/bw-ft")
        for coef in terms.values():
            for n, vals in coef.items():
                vals.append(fdm.get(n) / qSb if qSb else 0.0)
        p0 = fdm.positions()
        pos0.append(p0)
        for k, i in _COEF.items():
            static[k].append(C0[i])
        d = {}
        d["beta"] = (ev(beta=H_BETA) - ev(beta=-H_BETA)) / (2 * H_BETA)
        d["p"] = (ev(p=H_RATE * k_lat) - ev(p=-H_RATE * k_lat)) / (2 * H_RATE)
        d["q"] = (ev(q=H_RATE * k_lon) - ev(q=-H_RATE * k_lon)) / (2 * H_RATE)
        d["r"] = (ev(r=H_RATE * k_lat) - ev(r=-H_RATE * k_lat)) / (2 * H_RATE)
        _surface_slopes(fdm, ev, base, C0, p0, d, cd_trim)
        # alpha-dot: hold-down off against on at one state with a pitch rate.
        qa = 0.5 * k_lon * 0.02
        on = ev(q=qa)
        off = ev(q=qa, hold=False)
        adh = fdm.get("aero/alphadot-rad_sec") * c / (2 * V)
        d["adot"] = (off - on) / adh if abs(adh) > 1e-6 else np.zeros(6)
        for name, (coef, var) in _DERIVS.items():
            derivs[name].append(d[var][_COEF[coef]])
        for name, (coef, var) in _UNMODELLED.items():
            unmod[name].append(d[var][_COEF[coef]])
        for name, (coef, var) in _DERIVS.items():
            if var in ("de", "da", "dr"):
                sides[name].append((d[var + "+"][_COEF[coef]], d[var + "-"][_COEF[coef]]))
    fdm.state(grid[0], 0.0, V=V, hold=True)
    mp = fdm.mass_properties()
    geo = {"S": fdm.S, "b": fdm.b, "cbar": fdm.cbar}
    rho = fdm.get("atmosphere/rho-slugs_ft3") * SLUG / FT**3
    g = fdm.get("accelerations/gravity-ft_sec2") * FT
    lim = fdm.surface_limits()
    arr = lambda dd: {k: np.array(v) for k, v in dd.items()}  # noqa: E731
    static["CD_trim"] = cd_trim
    for j, k in enumerate(("de", "da", "dr")):
        static[k] = [p[j] for p in pos0]
    fdm.command(0.0, 0.0, 0.0)
    return Probe(aircraft=fdm.name, V=V, altitude=fdm.altitude, alpha=grid, static=arr(static),
                 derivs=arr(derivs), unmodelled=arr(unmod), one_sided=arr(sides), mass=mp, geometry=geo, limits=lim,
                 rho=rho, g=g, flaps_deg=getattr(fdm, "flap_pos_deg", 0.0), evaluations=n_eval,
                 seconds=time.perf_counter() - t0, missing_inputs=tuple(fdm.missing_inputs),
                 aileron=fdm.aileron_convention,
                 state_nd=(state[0], state[1] / k_lat, state[2] / k_lon, state[3] / k_lat),
                 terms={c: {n: np.array(v) for n, v in d.items()} for c, d in terms.items()})


def _surface_slopes(fdm, ev, base, C0, p0, d, cd_trim):
    """The surfaces' derivatives at one probe state, into `d`; its pitch-trimmed drag onto `cd_trim`.

    Each surface command is moved +-H_CMD about `base` and the coefficients
    `ev()` gives are differenced over the positions read back (``d[s]``, and
    the one-sided ``d[s + "+"]``, ``d[s + "-"]`` about the positions `p0` of
    `C0`); the drag is taken with the elevator where it trims Cm = 0 (NaN
    beyond its travel). A surface that does not move is a :class:`JSBSimError`.
    """
    for j, (sname, kw) in enumerate((("de", "de"), ("da", "da"), ("dr", "dr"))):
        fdm.command(**{kw: base[kw] + H_CMD})
        Cp, pp = ev(), fdm.positions()[j]
        fdm.command(**{kw: base[kw] - H_CMD})
        Cm_, pm = ev(), fdm.positions()[j]
        fdm.command(**{kw: base[kw]})
        if abs(pp - pm) < 1e-9:
            what = {"de": ("elevator", fdm.de_prop), "da": ("aileron", " and ".join(
                fdm.da_props)), "dr": ("rudder", fdm.dr_prop)}[sname]
            raise JSBSimError(f"{fdm.name}: surface {sname} does not move with its command: "
                              f"the {what[0]} position ({what[1]}) stays put when "
                              f"fcs/{what[0]}-cmd-norm moves (this FCS drives the "
                              "aerodynamics through other properties, or has no such "
                              "surface)")
        d[sname] = (Cp - Cm_) / (pp - pm)
        if abs(pp - p0[j]) > 1e-9 and abs(p0[j] - pm) > 1e-9:
            d[sname + "+"] = (Cp - C0) / (pp - p0[j])
            d[sname + "-"] = (C0 - Cm_) / (p0[j] - pm)
        else:
            d[sname + "+"] = d[sname + "-"] = d[sname]
        if sname == "de":  # the drag with the elevator where it trims Cm = 0
            cmd = base["de"] - C0[4] / d["de"][4] / ((pp - pm) / (2 * H_CMD))
            if abs(cmd) <= 1.0:
                fdm.command(de=cmd)
                cd_trim.append(ev()[1])
                fdm.command(de=base["de"])
            else:
                cd_trim.append(math.nan)


# -- fitting -------------------------------------------------------------------

@dataclass(frozen=True)
class Fit:
    """One derivative fitted as a polynomial in alpha over the flown range.

    Attributes
    ----------
    coeffs : tuple of float
        Lowest order first, alpha in rad.
    residual : float
        max |fit - data| / max |data| over the range (data below
        :data:`SCALE_FLOOR` count as that) [-].
    kinks : tuple of float
        alpha [rad] of isolated slope breaks (table kinks) inside the range.
    """

    name: str
    coeffs: tuple
    residual: float
    kinks: tuple = ()
    note: str = ""


def _polyfit(a, y, max_deg, good=RESIDUAL_GOOD, ok=None, anchor=None, match=None):
    """Lowest-degree least-squares polynomial (<= max_deg) meeting `good`, or max_deg.

    Only candidates a data file can hold are taken: every coefficient at most
    :data:`COEFF_MAX` in magnitude, and ``ok(coeffs)`` true when given; of
    those the lowest degree meeting `good`, else the highest. A degree-0 fit
    (the mean) is always admissible. `anchor` (alpha, y) are data outside
    the range, fitted with the weight :data:`ANCHOR_WEIGHT` so that the
    polynomial does not swing where it is extrapolated; the residual is
    over `a` only. `match` (alpha0, value, slope or None) makes the
    polynomial pass exactly through the value (and slope) at alpha0.
    """
    P = np.polynomial.polynomial
    scale = max(float(np.max(np.abs(y))), SCALE_FLOOR)
    best = None
    if anchor is not None and anchor[0].size:  # data outside the range, weighted down
        aa, yy = np.r_[anchor[0], a], np.r_[anchor[1], y]
        ww = np.r_[np.full(anchor[0].size, ANCHOR_WEIGHT), np.ones(a.size)]
    else:
        aa, yy, ww = a, y, np.ones(a.size)
    n_con = 0 if match is None else (1 if match[2] is None else 2)
    for deg in range(max(0, n_con - 1), min(max_deg, a.size - 1) + 1):
        if match is None:
            c = P.polyfit(aa, yy, deg, w=ww)
        else:  # least squares with equality constraints (KKT system)
            k = np.arange(deg + 1)
            Vm = aa[:, None] ** k * ww[:, None]
            A = [match[0] ** k]
            b = [match[1]]
            if match[2] is not None:
                A.append(np.r_[0.0, k[1:] * match[0] ** (k[1:] - 1)])
                b.append(match[2])
            A = np.array(A)
            M = np.block([[2 * Vm.T @ Vm, A.T], [A, np.zeros((len(b), len(b)))]])
            rhs = np.r_[2 * Vm.T @ (yy * ww), b]
            c = np.linalg.lstsq(M, rhs, rcond=None)[0][:deg + 1]
        c = np.where(np.abs(c) < 1e-12, 0.0, c)
        res = float(np.max(np.abs(P.polyval(a, c) - y))) / scale
        if deg and (np.any(np.abs(c) > COEFF_MAX) or (ok is not None and not ok(c))):
            continue
        best = (c, res)
        if res <= good:
            break
    if best is None:  # (only with a slope to match: the straight line through it)
        c = np.array([match[1] - match[2] * match[0], match[2]])
        best = (c, float(np.max(np.abs(P.polyval(a, c) - y))) / scale)
    c, res = best
    return tuple(float(v) for v in c), res


def slope_error(a, y, coeffs, lo, hi):
    """Largest gap between a fit's slope and JSBSim's local slopes over [lo, hi].

    JSBSim's local slope is the secant between neighbouring probe points
    (a table's segment slope); the fit's is its derivative at the midpoint.
    Returns (gap relative to the largest local slope, alpha of the worst
    midpoint [rad], the fit's slope, JSBSim's) there.
    """
    P = np.polynomial.polynomial
    sel = (a >= lo - 1e-9) & (a <= hi + 1e-9)
    x, v = a[sel], y[sel]
    if x.size < 2:
        return 0.0, lo, 0.0, 0.0
    mid = 0.5 * (x[1:] + x[:-1])
    sec = np.diff(v) / np.diff(x)
    fit = P.polyval(mid, P.polyder(np.asarray(coeffs, float))) if len(coeffs) > 1 else \
        np.zeros(mid.size)
    gap = np.abs(fit - sec) / max(float(np.max(np.abs(sec))), SCALE_FLOOR)
    i = int(np.argmax(gap))
    return float(gap[i]), float(mid[i]), float(fit[i]), float(sec[i])


def _kinks(a, y, lo, hi):
    """alpha [rad] of isolated slope breaks of y(a) strictly inside (lo, hi).

    A break is a second difference whose slope change, over the width of
    the range, is at least :data:`KINK_SIZE` of the largest value, with no
    comparable break within :data:`KINK_ISOLATION` deg on either side (a
    table with many close breakpoints is a curve a polynomial follows; an
    isolated break, such as a table held flat beyond its last row, is not).
    """
    if a.size < 5:
        return ()
    h = float(a[1] - a[0])
    d2 = np.abs(y[2:] - 2 * y[1:-1] + y[:-2])
    ac = a[1:-1]
    inside = (ac > lo + 1e-9) & (ac < hi - 1e-9)
    in_rng = (a >= lo - 1e-9) & (a <= hi + 1e-9)
    scale = max(float(np.max(np.abs(y[in_rng]))), SCALE_FLOOR)
    big = d2 / h * (hi - lo) >= KINK_SIZE * scale
    win = int(round(math.radians(KINK_ISOLATION) / h))
    out = []
    for i in np.flatnonzero(inside & big):
        if i > 0 and d2[i - 1] > d2[i] or i + 1 < d2.size and d2[i + 1] >= d2[i]:
            continue  # the larger of the two grid points next to one break
        near = np.r_[d2[max(0, i - win):max(0, i - 1)], d2[i + 2:i + win + 1]]
        if near.size and np.max(near) > 0.2 * d2[i]:
            continue
        out.append(float(ac[i]))
    return tuple(out)


def fit_probe(pr: Probe, alpha_range=None, static_deg=(4, 4), local=None,
              cd_beta: float = 0.0) -> tuple[dict, tuple]:
    """Fit every derivative of the model over `alpha_range` [rad].

    CL0 + CLa(alpha) alpha and Cm0 + Cma(alpha) alpha together fit the
    static lift and pitching moment (CL0, Cm0 constants, CLa, Cma at most
    cubic); Cy0, Cl0, Cn0 are the side force and moments at zero sideslip,
    rates and surfaces; the others are the central differences.

    `static_deg` caps the degrees of the static CL and Cm polynomials.
    `local`, a :class:`Probe` of three alphas a0 - h, a0, a0 + h, makes
    every fit pass through JSBSim's value and local slope in alpha (the
    secant over +-h) at a0, so that the linearisation at a0 is JSBSim's.
    The drag's match is JSBSim's drag less the model's drag due to sideslip
    ``cd_beta |beta|`` at the local probe's sideslip (the polar itself is at
    zero sideslip). Every coefficient is at most :data:`COEFF_MAX`, and CLa(alpha) stays
    positive from alpha = 0 (or the range's low end, if lower) to its high
    end, as the loader requires.

    Returns
    -------
    fits : dict of str to Fit
    alpha_range : (float, float)
        The range used [rad].
    """
    a = pr.alpha
    lo, hi = alpha_range
    sel = (a >= lo - 1e-9) & (a <= hi + 1e-9)
    if sel.sum() < 4:
        raise InputError(f"alpha range {math.degrees(lo):g}..{math.degrees(hi):g} deg holds "
                         f"{int(sel.sum())} probe points; need at least 4 (probe step "
                         f"{ALPHA_STEP:g} deg over {math.degrees(a[0]):g}..{math.degrees(a[-1]):g} "
                         "deg)")
    x = a[sel]
    fits = {}
    a_chk = np.linspace(min(0.0, lo), hi, 33)

    adj = {}
    if local is not None:  # the local probe's statics less the model's surface terms
        ls, ld = local.static, local.derivs
        de, da, dr = (np.asarray(ls[k]) for k in ("de", "da", "dr"))
        be, ph, qh, rh = local.state_nd
        adj = {"CL": ls["CL"] - ld["CLde"] * de - ld["CLq"] * qh,
               "Cm": ls["Cm"] - ld["Cmde"] * de - ld["Cmq"] * qh,
               "Cy": ls["Cy"] - ld["Cydr"] * dr - ld["Cyb"] * be - ld["Cyp"] * ph
               - ld["Cyr"] * rh,
               "Cl": ls["Cl"] - ld["Clda"] * da - ld["Cldr"] * dr - ld["Clb"] * be
               - ld["Clp"] * ph - ld["Clr"] * rh,
               "Cn": ls["Cn"] - ld["Cnda"] * da - ld["Cndr"] * dr - ld["Cnb"] * be
               - ld["Cnp"] * ph - ld["Cnr"] * rh, "CD": ls["CD"] - cd_beta * abs(be)}

    def at(series, slope=False):  # the match of one series at a0, or None
        if local is None:
            return None
        v = np.asarray(series)
        s = (v[2] - v[0]) / (local.alpha[2] - local.alpha[0]) if slope else None
        return (float(local.alpha[1]), float(v[1]), s)

    def lift_rises(c):  # CLa(alpha) > 0: CL = c0 + (c1 + c2 a + ...) a
        return bool(np.all(np.polynomial.polynomial.polyval(a_chk, c[1:]) > 0)) if c.size > 1 \
            else False

    for (tot, c0, ca), mdeg in zip((("CL", "CL0", "CLa"), ("Cm", "Cm0", "Cma")), static_deg):
        y = pr.static[tot][sel]
        low = (a >= min(0.0, lo) - 1e-9) & (a < lo - 1e-9)
        coeffs, res = _polyfit(x, y, mdeg, ok=lift_rises if tot == "CL" else None,
                               anchor=(a[low], pr.static[tot][low]),
                               match=at(adj[tot], True) if local else None)
        coeffs = coeffs + (0.0,) * (2 - len(coeffs)) if len(coeffs) < 2 else coeffs
        kinks = _kinks(a, pr.static[tot], lo, hi)
        fits[c0] = Fit(c0, (coeffs[0],), res, kinks)
        fits[ca] = Fit(ca, tuple(coeffs[1:]), res, kinks)
    if "CD_trim" in pr.static:
        cd = pr.static["CD_trim"]
        ok_pts = sel & np.isfinite(cd)
        low = (a >= min(0.0, lo) - 1e-9) & (a < lo - 1e-9) & np.isfinite(cd)
        if ok_pts.sum() >= 4:
            m_cd = at(adj["CD"], True) if local else None
            coeffs, res = _polyfit(a[ok_pts], cd[ok_pts], 3, anchor=(a[low], cd[low]),
                                   ok=lambda c: bool(np.all(
                                       np.polynomial.polynomial.polyval(a_chk, c) > 0)),
                                   match=m_cd if m_cd and np.isfinite(m_cd[1]) else None)
            fits["CD"] = Fit("CD", coeffs, res, _kinks(a[np.isfinite(cd)],
                                                       cd[np.isfinite(cd)], lo, hi))
    for tot, name in (("Cy", "Cy0"), ("Cl", "Cl0"), ("Cn", "Cn0")):
        coeffs, res = _polyfit(x, pr.static[tot][sel], 3,
                               match=at(adj[tot], True) if local else None)
        fits[name] = Fit(name, coeffs, res, _kinks(a, pr.static[tot], lo, hi))
    for name in _DERIVS:
        coeffs, res = _polyfit(x, pr.derivs[name][sel], 3,
                               match=at(local.derivs[name], True) if local else None)
        fits[name] = Fit(name, coeffs, res, _kinks(a, pr.derivs[name], lo, hi))
    return fits, (lo, hi)


def alpha_stall(pr: Probe) -> float:
    """alpha [rad] of the largest static CL on the ascending probe (parabola-refined).

    When the largest CL is at the top of the probe (:func:`stall_beyond_probe`),
    that is the probe's edge, not the stall.
    """
    CL = pr.static["CL"]
    i = int(np.argmax(CL))
    if 0 < i < CL.size - 1:
        y0, y1, y2 = CL[i - 1:i + 2]
        den = y0 - 2 * y1 + y2
        h = pr.alpha[1] - pr.alpha[0]
        off = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        return float(pr.alpha[i] + np.clip(off, -0.5, 0.5) * h)
    return float(pr.alpha[i])


def stall_beyond_probe(pr: Probe) -> bool:
    """Is the largest static CL at the top end of the probe (CL still rising there)?"""
    CL = pr.static["CL"]
    return CL.size > 1 and int(np.argmax(CL)) == CL.size - 1


def one_g_alpha(pr: Probe) -> float:
    """alpha [rad] of wings-level flight at load factor 1, pitch-trimmed, rates neglected."""
    CL, Cm = pr.static["CL"], pr.static["Cm"]
    de = -Cm / pr.derivs["Cmde"]
    CLt = CL + pr.derivs["CLde"] * de
    need = pr.mass["m"] * pr.g / (0.5 * pr.rho * pr.V**2 * pr.geometry["S"])
    i = np.flatnonzero((CLt[:-1] - need) * (CLt[1:] - need) <= 0)
    if not i.size:
        top = float(np.max(CLt))
        if need > top:
            vs = pr.V * math.sqrt(need / top) if top > 0 else math.inf
            raise InputError(f"{pr.aircraft}: V = {pr.V:g} m/s is below the stall speed: the "
                             f"lift of 1 g needs CL = {need:.3g}, the probe's largest "
                             f"(pitch-trimmed) is {top:.3g} (1-g stall speed about {vs:.0f} "
                             f"m/s at {pr.altitude:g} m; import at a higher --V)")
        low = float(np.min(CLt))
        flat = np.flatnonzero(np.abs(CLt - CLt[0]) > 1e-3 * max(abs(CLt[0]), 1e-3))
        held = (f"; JSBSim's lift is held at CL = {CLt[0]:.3g} below alpha = "
                f"{math.degrees(pr.alpha[flat[0] - 1]):g} deg" if flat.size and flat[0] > 2
                else "")
        raise InputError(f"{pr.aircraft}: V = {pr.V:g} m/s is too fast for the probe: the lift "
                         f"of 1 g needs CL = {need:.3g}, below the lowest (pitch-trimmed) the "
                         f"probe finds from alpha = {math.degrees(pr.alpha[0]):g} deg, "
                         f"{low:.3g}{held} (import at a lower --V)")
    j = int(i[0])
    t = (need - CLt[j]) / (CLt[j + 1] - CLt[j])
    return float(pr.alpha[j] + t * (pr.alpha[j + 1] - pr.alpha[j]))


# -- the whole import ----------------------------------------------------------

@dataclass(frozen=True)
class ImportResult:
    """What :func:`import_jsbsim` measured, fitted, wrote and warned."""

    probe: Probe = field(repr=False)
    fits: dict = field(repr=False)
    alpha_range: tuple
    alpha_stall: float
    text: str = field(repr=False)
    warnings: tuple = ()
    path: str | None = None
    seconds: float = 0.0


def _fmt(v):
    return f"{v:.8g}"


def _poly_text(c):
    c = [float(v) for v in c]
    while len(c) > 1 and c[-1] == 0.0:
        c.pop()
    return _fmt(c[0]) if len(c) == 1 else "[" + ", ".join(_fmt(v) for v in c) + "]"


def import_jsbsim(aircraft: str, out=None, *, V: float = 35.0, altitude: float = 1000.0,
                  flaps_deg: float = 0.0, alpha_range_deg=None, loading: dict | None = None,
                  new_terms: bool = True, root=None, match_alpha_deg=None,
                  match_turn=None) -> ImportResult:
    """Probe a JSBSim aircraft and write a spiralctl aircraft file.

    Parameters
    ----------
    aircraft : str
        JSBSim aircraft name.
    out : str or Path, optional
        File to write (nothing written if None; the text is in the result).
    V : float
        Probe speed [m/s] (true airspeed; the non-dimensional rates use it).
    altitude : float
        Probe altitude [m]; sets rho and g of the file.
    flaps_deg : float
        Flap setting [deg]; one file per setting.
    alpha_range_deg : (float, float), optional
        Alpha range of the fit [deg]: the range the aircraft will fly.
        Default: from the 1-g alpha at V (rounded down to the probe step) to
        the stall alpha.
    loading : dict, optional
        Point-mass name or index -> weight [kg].
    new_terms : bool
        Write Ixz, Cy0, Cl0, Cn0 (the model terms for asymmetric aircraft
        and products of inertia), the drag and the engine-off thrust. False
        leaves them out, for a spiralctl whose loader does not know them.
    match_alpha_deg : float, optional
        An alpha [deg] in the fitted range where every fit passes through
        JSBSim's value, and the static lift and pitching moment through
        its local slope too (JSBSim's tables are piecewise linear: a
        polynomial over the range misses their local slopes, and with them
        the modes, e.g. by 19 % in the c172p's lift slope). Typically the
        trim alpha of the turn to be studied.
    match_turn : (float, float or None), optional
        Bank and flight-path angle [rad] (None: the free glide) of a turn
        at V: JSBSim is trimmed there (:func:`spiralctl.jsbsim.flight.jsbsim_trim`)
        and the fits match JSBSim at its trim alpha with its trim surfaces
        (the surface terms of the model taken off), so that the model's
        linearisation at that turn is JSBSim's. Overrides `match_alpha_deg`.

    Returns
    -------
    ImportResult
        Warnings (also issued as :class:`JSBSimImportWarning`) name the key.
    """
    t0 = time.perf_counter()
    V, altitude, flaps_deg, alpha_range_deg, match_alpha_deg, match_turn = _import_args(
        aircraft, out, V, altitude, flaps_deg, alpha_range_deg, loading, new_terms, root,
        match_alpha_deg, match_turn)
    fdm = FDM(aircraft, altitude=altitude, flaps_deg=flaps_deg, loading=loading, root=root)
    if match_alpha_deg is not None and not (math.isfinite(match_alpha_deg)
                                            and ALPHA_PROBE_MIN <= match_alpha_deg
                                            <= ALPHA_PROBE[1]):
        raise InputError(f"--match-alpha must be within {ALPHA_PROBE_MIN:g}..{ALPHA_PROBE[1]:g}"
                         f" deg, got {match_alpha_deg:g}")

    def fresh():  # a newly loaded model: no stall hysteresis left from an earlier probe
        return FDM(aircraft, altitude=altitude, flaps_deg=flaps_deg, loading=loading, root=root)

    low = ALPHA_PROBE[0] if alpha_range_deg is None else min(ALPHA_PROBE[0], alpha_range_deg[0])
    pr = probe(fdm, V, (low, ALPHA_PROBE[1]))
    if alpha_range_deg is None and low > ALPHA_PROBE_MIN and _below_probe(pr):
        # A glider (or a fast probe): the 1-g lift lies below the probe's lowest alpha.
        pr = probe(fresh(), V, (ALPHA_PROBE_MIN, ALPHA_PROBE[1]))
    a_stall = alpha_stall(pr)
    rng, a1g = _fit_range(pr, aircraft, V, a_stall, alpha_range_deg)
    idle = _idle_thrust(aircraft, V, altitude, loading, flaps_deg, root) if new_terms else None
    local = None
    if match_turn is not None:
        jt = _jsbsim_turn(pr, match_turn, altitude, loading, flaps_deg, root)
        local = probe(fresh(), V, alphas=[jt.alpha - H_LOCAL, jt.alpha, jt.alpha + H_LOCAL],
                      commands=jt.cmd, state=(jt.beta, jt.p, jt.q, jt.r))
    elif match_alpha_deg is not None:
        a0 = math.radians(match_alpha_deg)
        local = probe(fresh(), V, alphas=[a0 - H_LOCAL, a0, a0 + H_LOCAL])
    if local is not None:
        pr = dataclasses.replace(pr, match_alpha=float(local.alpha[1]),
                                 match_turn=match_turn is not None)
    if local is not None and not rng[0] - 1e-9 <= local.alpha[1] <= rng[1] + 1e-9:
        raise InputError(f"--match-alpha {match_alpha_deg:g} deg lies outside the fitted "
                         f"range {math.degrees(rng[0]):.1f}..{math.degrees(rng[1]):.1f} deg")
    extra, side = (), None
    if new_terms:
        cmd, st = ((jt.cmd, (jt.beta, jt.p, jt.q, jt.r)) if match_turn is not None
                   else ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)))
        if local is not None:
            extra = speed_free_limits(fresh(), V, float(local.alpha[1]), cmd, st)
        side = _sideslip_drag_of(fresh(), V, local, cmd, st, a1g, rng, match_turn is not None)
    fits, rng, warns, text = _fit_file(aircraft, V, pr, rng, local, a_stall, a1g, new_terms,
                                       fdm, idle, extra, side)
    if out is not None:
        from ..io.output import write_text

        write_text(out, text, "--out")
    for w in warns:
        warnings.warn(w, JSBSimImportWarning, stacklevel=2)
    return ImportResult(probe=pr, fits=fits, alpha_range=rng, alpha_stall=a_stall, text=text,
                        warnings=tuple(warns), path=None if out is None else str(out),
                        seconds=time.perf_counter() - t0)


def _import_args(aircraft, out, V, altitude, flaps_deg, alpha_range_deg, loading, new_terms,
                 root, match_alpha_deg, match_turn):
    """The arguments of :func:`import_jsbsim` checked (an :class:`InputError` names the
    first bad one): V, altitude, flaps_deg, alpha_range_deg, match_alpha_deg, match_turn
    as floats (and tuples of them)."""
    from ..validate import flag, positive, real, reals

    if not isinstance(aircraft, str):
        raise InputError(f"aircraft must be a JSBSim aircraft name (a str), got "
                         f"{type(aircraft).__name__}")
    V = positive(V, "V", unit="m/s")
    altitude, flaps_deg = real(altitude, "altitude", unit="m"), real(flaps_deg, "flaps_deg")
    if alpha_range_deg is not None:
        alpha_range_deg = tuple(reals(alpha_range_deg, "alpha_range_deg", size=2, ndim=1))
    if match_alpha_deg is not None:
        match_alpha_deg = real(match_alpha_deg, "match_alpha_deg", unit="deg")
    if match_turn is not None:
        if not (isinstance(match_turn, (tuple, list)) and len(match_turn) == 2):
            raise InputError(f"match_turn must be (phi, gamma or None) [rad], got {match_turn!r}")
        match_turn = (real(match_turn[0], "match_turn phi", unit="rad"),
                      None if match_turn[1] is None else real(match_turn[1], "match_turn gamma",
                                                              unit="rad"))
    if loading is not None:
        if not isinstance(loading, dict):
            raise InputError(f"loading must be a dict (point mass -> kg), got "
                             f"{type(loading).__name__}")
        for k, w in loading.items():
            if isinstance(k, bool) or not isinstance(k, (str, int)):
                raise InputError(f"loading: a point mass is a name or an index, got {k!r}")
            real(w, f"loading {k}", lo=0.0, unit="kg")
    flag(new_terms, "new_terms")
    for nm, p in (("root", root), ("out", out)):
        if p is not None and (not isinstance(p, (str, os.PathLike)) or "\0" in str(p)):
            raise InputError(f"{nm} must be a path (a str or a Path) or None, got {p!r}"[:200])
    for name, v in (("V", V), ("altitude", altitude), ("flaps", flaps_deg)):
        if not math.isfinite(v):
            raise InputError(f"{name} must be a finite number, got {v}")
    if not 0.0 <= altitude <= 15000.0:
        raise InputError(f"altitude must be in [0, 15000] m, got {altitude:g}")
    if alpha_range_deg is not None:
        lo, hi = alpha_range_deg
        if not (ALPHA_PROBE_MIN <= lo < hi <= ALPHA_PROBE[1]):
            raise InputError(f"--alpha {lo:g}:{hi:g}: need {ALPHA_PROBE_MIN:g} <= low < high "
                             f"<= {ALPHA_PROBE[1]:g} deg (the range the probe can cover)")
    return V, altitude, flaps_deg, alpha_range_deg, match_alpha_deg, match_turn


def _fit_range(pr, aircraft, V, a_stall, alpha_range_deg):
    """(range [rad], 1-g alpha [rad] or None) of the fit.

    Default: from the 1-g alpha at V (rounded down to the probe step) to the
    stall, refused when it holds fewer than 4 probe points; a given range
    keeps the 1-g alpha only when it lies inside it.
    """
    if alpha_range_deg is None:
        a1g = one_g_alpha(pr)
        lo = math.floor(math.degrees(a1g) / ALPHA_STEP) * ALPHA_STEP
        rng = (math.radians(lo), a_stall)
        if np.sum((pr.alpha >= rng[0] - 1e-9) & (pr.alpha <= rng[1] + 1e-9)) < 4:
            raise InputError(f"{aircraft}: at V = {V:g} m/s the 1-g alpha "
                             f"({math.degrees(a1g):.2f} deg) is within "
                             f"{math.degrees(a_stall - a1g):.2f} deg of the stall "
                             f"({math.degrees(a_stall):.2f} deg): too narrow a range to fit "
                             "(import at a higher --V)")
        return rng, a1g
    rng = tuple(math.radians(x) for x in alpha_range_deg)
    try:
        a1g = one_g_alpha(pr)
    except InputError:
        a1g = None
    if a1g is not None and not rng[0] <= a1g <= rng[1]:
        a1g = None  # the 1-g flight at V is outside the chosen range: not checked there
    return rng, a1g


def sideslip_drag(fdm: FDM, V: float, alpha: float, commands=(0.0, 0.0, 0.0),
                  rates=(0.0, 0.0, 0.0), where: str = "") -> SideslipDrag:
    """JSBSim's drag due to sideslip: the corner of its drag coefficient at beta = 0.

    At `alpha` [rad], the surface `commands` and the body `rates` p, q, r
    [rad/s], hold-down on, JSBSim's CD (:meth:`FDM.coefficients`: the force
    along the stability x-axis, as the model's drag) at beta = -h, 0, +h
    (h = :data:`H_BETA_DRAG`) gives the one-sided slopes ``down``, ``up``;
    the model's ``CD_beta |beta|`` is their half difference, ``(up - down) /
    2``: a term in ``|beta|`` (JSBSim's Cessnas: 0.17 ``aero/mag-beta-rad``,
    or a table in beta with a corner at 0) has slopes -CD_beta and +CD_beta,
    and a smooth term in beta adds the same to both and drops out. Below
    :data:`CD_BETA_ZERO` in magnitude, and below 0 (a drag that falls with
    sideslip either way, which the model's term, >= 0, cannot be), the value
    is 0.
    """
    p, q, r = (float(v) for v in rates)
    fdm.command(*commands)

    def cd(b_):
        fdm.state(alpha, b_, V=V, p=p, q=q, r=r, hold=True)
        return float(fdm.coefficients()[1])
    c0 = cd(0.0)
    up = (cd(H_BETA_DRAG) - c0) / H_BETA_DRAG
    down = (c0 - cd(-H_BETA_DRAG)) / H_BETA_DRAG
    fdm.command(0.0, 0.0, 0.0)
    kink = (up - down) / 2
    return SideslipDrag(kink if kink > CD_BETA_ZERO else 0.0, down, up, float(alpha), where)


def speed_free_limits(fdm: FDM, V: float, alpha: float, commands, state) -> list:
    """Warnings for what JSBSim's aerodynamics do at a state that the speed-free model cannot.

    At `alpha` [rad], the surface `commands` and `state` (sideslip [rad], body
    rates p, q, r [rad/s]), hold-down on: each coefficient's change with the
    speed at a fixed alpha, sideslip and non-dimensional rates, dC/d ln V
    (V +- :data:`H_SPEED` V, the rates scaled with it): the model's
    coefficients do not change (JSBSim's tables in Reynolds or Mach number
    do), warned above :data:`SPEED_WARN`. It reaches only the speed-free
    model (its phugoid and, through the rolling moment, its spiral); at
    constant speed V does not enter. (JSBSim's drag due to sideslip, which
    the model has, is imported: :func:`sideslip_drag`.)
    """
    beta, p, q, r = (float(v) for v in state)
    fdm.command(*commands)

    def coef(V_, b_=beta):
        k = V_ / V
        fdm.state(alpha, b_, V=V_, p=p * k, q=q * k, r=r * k, hold=True)
        return fdm.coefficients()
    dlnv = (coef(V * (1 + H_SPEED)) - coef(V * (1 - H_SPEED))) / (2 * H_SPEED)
    fdm.command(0.0, 0.0, 0.0)
    out = []
    at = (f"at alpha {math.degrees(alpha):.2f} deg, sideslip {math.degrees(beta):+.3f} deg, "
          f"V = {V:g} m/s")
    big = [(n, v) for n, v in zip(_COEF, dlnv) if abs(v) > SPEED_WARN]
    if big:
        out.append("aero: JSBSim's coefficients change with the speed at a fixed alpha, "
                   f"sideslip and non-dimensional rates {at} (tables in Reynolds or Mach "
                   "number): dC/dlnV " + ", ".join(f"{n} {v:+.3g}" for n, v in big)
                   + "; the model's do not: the speed-free model's slow modes can differ "
                   "from JSBSim's")
    return out


def _sideslip_drag_of(fdm, V, local, cmd, st, a1g, rng, at_turn):
    """:func:`sideslip_drag` where the import matches (the matched alpha, and at a turn its
    surfaces and rates), else at the 1-g alpha at V (the low end of the fitted range if
    that lies outside it), surfaces and rates zero."""
    deg = math.degrees
    if local is not None:
        a0 = float(local.alpha[1])
        where = (f"at the matched turn's alpha {deg(a0):.2f} deg, surfaces and body rates"
                 if at_turn else f"at the matched alpha {deg(a0):.2f} deg, surfaces and rates "
                                 "zero")
        return sideslip_drag(fdm, V, a0, cmd, st[1:], where)
    a0 = a1g if a1g is not None else rng[0]
    return sideslip_drag(fdm, V, a0, where=f"at alpha {deg(a0):.2f} deg ("
                         + ("the 1-g alpha" if a1g is not None else "the fitted range's low "
                            "end") + "), surfaces and rates zero")


def _fit_file(aircraft, V, pr, rng, local, a_stall, a1g, new_terms, fdm, idle, extra=(),
              side=None):
    """(fits, range, warnings, file text) of the first static degree caps whose file is usable.

    Each cap of :data:`_STATIC_DEGREES` is tried in turn; a file unusable for
    a reason that is not the fit's is a :class:`JSBSimError` at once, and so
    is no usable fit at all.
    """
    why = []
    for caps in _STATIC_DEGREES:
        fits, rng = fit_probe(pr, rng, caps, local, 0.0 if side is None else side.value)
        warns = _checks(pr, fits, rng, new_terms, None if local is None else local.alpha[1])
        if local is not None:
            for n, v in local.unmodelled.items():
                if abs(v[1]) > UNMODELLED_WARN:
                    warns.append(f"aero: JSBSim has {n} = {v[1]:+.4g} /rad at the matched "
                                 f"alpha {math.degrees(local.alpha[1]):.2f} deg (sideslip "
                                 f"{math.degrees(local.state_nd[0]):+.2f} deg), a term the model "
                                 "does not have: its modes there can differ from JSBSim's")
        warns.extend(extra)
        if new_terms and idle is None:
            warns.append("propulsion.idle_thrust: not measured (JSBSim does not trim a wings-"
                         f"level free glide at V = {V:g} m/s): the speed-free model takes 0 N")
        text = _file_text(pr, fits, rng, a_stall, new_terms, fdm, warns, idle, side)
        bad = _usable(text, pr, rng, a1g)
        if bad is None:
            return fits, rng, warns, text
        if "aero." not in bad and "trim" not in bad:  # not the fit's doing
            raise JSBSimError(f"{aircraft}: the JSBSim data make a file that {bad}")
        why.append(bad)
    raise JSBSimError(f"{aircraft}: no fit of the JSBSim data over alpha "
                      f"{math.degrees(rng[0]):.1f}..{math.degrees(rng[1]):.1f} deg makes a "
                      f"usable aircraft file: {why[0]} (choose another --alpha range or --V)")


def _jsbsim_turn(pr, turn, altitude, loading, flaps_deg, root=None):
    """JSBSim's trim (:func:`spiralctl.jsbsim.flight.jsbsim_trim`) of the turn (phi, gamma) at pr.V.

    The first guess is the probe's: the alpha of the turn's load factor on
    the pitch-trimmed lift, its elevator; a failure is a :class:`JSBSimError`.
    """
    from . import flight as cc
    from ..errors import TrimError

    phi, gamma = turn
    V = pr.V
    g0 = math.radians(-8) if gamma is None else gamma
    n = math.cos(g0) / math.cos(phi)
    CLt = pr.static["CL"] - pr.derivs["CLde"] * pr.static["Cm"] / pr.derivs["Cmde"]
    need = n * pr.mass["m"] * pr.g / (0.5 * pr.rho * V**2 * pr.geometry["S"])
    top = int(np.argmax(CLt))
    alpha = float(np.interp(need, CLt[:top + 1], pr.alpha[:top + 1]))
    de = float(np.interp(alpha, pr.alpha, -pr.static["Cm"] / pr.derivs["Cmde"]))
    guess = {"alpha": alpha, "beta": 0.0, "theta": g0 + alpha * math.cos(phi),
             "psi_dot": pr.g * math.tan(phi) * math.cos(g0) / V, "delta_e": de,
             "delta_a": 0.0, "delta_r": 0.0}
    try:
        model = cc.JSBSimModel(pr.aircraft, altitude, loading=loading, flaps_deg=flaps_deg,
                               root=root)
        return cc.jsbsim_trim(model, V, phi, gamma, guess)
    except TrimError as e:
        raise JSBSimError(f"{pr.aircraft}: cannot match the fits at the turn: {e}") from None


def _idle_thrust(aircraft, V, altitude, loading, flaps_deg, root=None):
    """(N, note) of the engine-off propulsive force at V, or None if JSBSim cannot glide there.

    JSBSim is trimmed in its wings-level free glide at V and flown 6 s with
    the speed held (:func:`spiralctl.jsbsim.flight.windmill_force`), so that a
    propeller could windmill; the force along the velocity is read then.
    """
    from . import flight as cc
    from ..errors import TrimError

    try:
        model = cc.JSBSimModel(aircraft, altitude, loading=loading, flaps_deg=flaps_deg,
                               root=root)
        tr = cc.jsbsim_trim(model, V, 0.0, None)
        F = cc.windmill_force(model, tr)
    except (TrimError, JSBSimError):
        return None
    F = 0.0 if abs(F) < 1e-6 else F
    note = (f"Engine off, as probed: JSBSim's propulsive force along the velocity "
            f"(forces/fb[xz]-prop-lbs) after 6 s of its wings-level free glide at V = {V:g} "
            f"m/s with the speed held, {F:.4g} N"
            + (" (JSBSim's stopped engine holds the propeller still: no windmilling drag)"
               if F == 0.0 else "; held constant at other speeds")
            + ". Speed-free model only (--thrust idle, --power-off).")
    return F, note


#: Degree caps (CL, Cm) of the static fits, tried in turn until the file loads and trims.
_STATIC_DEGREES = ((4, 4), (3, 4), (4, 3), (3, 3), (2, 4), (2, 3), (4, 2), (3, 2), (2, 2),
                   (1, 4), (1, 3), (1, 2), (4, 1), (3, 1), (2, 1), (1, 1))


def _below_probe(pr):
    """Is the lift of 1 g (pitch-trimmed) below the lift at the probe's lowest alpha?"""
    CLt = pr.static["CL"] - pr.derivs["CLde"] * pr.static["Cm"] / pr.derivs["Cmde"]
    need = pr.mass["m"] * pr.g / (0.5 * pr.rho * pr.V**2 * pr.geometry["S"])
    return bool(need < CLt[0])


def glide_angle(pr: Probe, alpha: float) -> float:
    """Flight-path angle [rad] of the engine-off glide at `alpha` [rad]: -atan(CD/CL)."""
    CL = float(np.interp(alpha, pr.alpha, pr.static["CL"]))
    CD = float(np.interp(alpha, pr.alpha, pr.static["CD"]))
    return -math.atan2(CD, CL)


def _usable(text, pr, rng, a1g):
    """None if `text` loads and trims where it says it flies; else why not (one line).

    The loader must accept it, and when the 1-g flight at the probe speed lies
    in the fitted range, spiralctl must trim it there (wings level, at the
    glide angle of JSBSim's lift and drag) with the trim alpha in the range.
    """
    from ..aircraft.aircraft_file import parse_aircraft
    from ..errors import AircraftFileError, TrimError
    from ..model.trim import trim

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            ac = parse_aircraft(text, f"<{pr.aircraft} imported>")
        except (AircraftFileError, InputError) as e:
            return f"the loader refuses it ({e})"
        if a1g is None:
            return None
        gamma = glide_angle(pr, a1g)
        try:
            t = trim(ac, pr.V, 0.0, gamma)
        except (TrimError, InputError) as e:
            return (f"it does not trim wings level at V = {pr.V:g} m/s, gamma = "
                    f"{math.degrees(gamma):.2f} deg ({e})")
    tol = math.radians(0.5)
    if not rng[0] - tol <= t.alpha <= rng[1] + tol:
        return (f"its wings-level trim at V = {pr.V:g} m/s lies at alpha = "
                f"{math.degrees(t.alpha):.2f} deg, outside the fitted range (JSBSim's 1-g "
                f"alpha {math.degrees(a1g):.2f} deg)")
    return None


def _checks(pr, fits, rng, new_terms, a0=None):
    """The warnings of an import, each naming its key."""
    out = []
    deg = math.degrees
    rtxt = f"{deg(rng[0]):.1f}..{deg(rng[1]):.1f} deg"
    for tot, c0, ca in (("CL", "CL0", "CLa"), ("Cm", "Cm0", "Cma")):
        gap, at, fit_s, jsb_s = slope_error(pr.alpha, pr.static[tot],
                                            fits[c0].coeffs + fits[ca].coeffs, *rng)
        if gap > SLOPE_WARN:
            out.append(f"aero.{ca}: the fit's slope d{tot}/dalpha departs from JSBSim's local "
                       f"slope by up to {100 * gap:.0f} % over alpha {rtxt} (at alpha = "
                       f"{deg(at):.2f} deg: {fit_s:.3f} against {jsb_s:.3f} /rad; JSBSim's table "
                       "is piecewise linear)"
                       + (f"; it is JSBSim's at alpha = {deg(a0):.2f} deg, where the fits "
                          "are matched"
                          if a0 is not None else "; --match-alpha DEG makes it JSBSim's at "
                          "the alpha of the turn to be studied, --alpha narrows the range"))
    if pr.missing_inputs:
        out.append(f"aircraft.source: the JSBSim model reads {len(pr.missing_inputs)} "
                   f"propert{'y' if len(pr.missing_inputs) == 1 else 'ies'} that nothing in it "
                   f"defines (inputs of a simulator around JSBSim, or a misspelt name), probed "
                   f"at 0: {', '.join(pr.missing_inputs)}")
    if stall_beyond_probe(pr):
        out.append(f"limits.alpha_stall: the static CL still rises at the top of the probe "
                   f"(CL = {pr.static['CL'][-1]:.4g} at alpha = {deg(pr.alpha[-1]):g} deg): the "
                   f"stall lies beyond the probe and alpha_stall is only the probe's edge; the "
                   f"probe range ({deg(pr.alpha[0]):g}..{deg(pr.alpha[-1]):g} deg) cannot be "
                   f"raised "
                   f"from the command line (--alpha chooses the fit range within it)")
    for name, f in fits.items():
        if name in ("CL0", "Cm0"):
            continue  # reported once under CLa / Cma
        if f.residual > RESIDUAL_WARN:
            out.append(f"aero.{name}: the polynomial fit misses the JSBSim data by "
                       f"{100 * f.residual:.1f} % over alpha {rtxt} (narrow the range with "
                       "--alpha)")
        if f.kinks:
            out.append(f"aero.{name}: a table kink at alpha = "
                       + ", ".join(f"{deg(k):.1f}" for k in f.kinks)
                       + f" deg sits in the fitted range {rtxt}")
    sel = (pr.alpha >= rng[0] - 1e-9) & (pr.alpha <= rng[1] + 1e-9)
    for name, sl in pr.one_sided.items():
        sl = sl[sel]
        big = np.max(np.abs(sl), axis=1)
        ok = big > SCALE_FLOOR
        if not ok.any():
            continue
        rel = np.abs(sl[ok, 0] - sl[ok, 1]) / big[ok]
        if rel.max() > NONLINEAR_WARN:
            i = int(np.argmax(rel))
            out.append(f"aero.{name}: JSBSim is not linear in the surface: slopes "
                       f"{sl[ok][i, 0]:.4g} for a positive and {sl[ok][i, 1]:.4g} for a negative "
                       f"deflection; the file holds their mean, so a trim far from neutral "
                       f"needs another deflection than JSBSim's")
    mp = pr.mass
    if abs(mp["Ixz"]) > IXZ_WARN * mp["Ix"]:
        out.append(f"mass.Ixz: Ixz/Ixx = {100 * mp['Ixz'] / mp['Ix']:.1f} % "
                   f"(above {100 * IXZ_WARN:g} %)"
                   + ("" if new_terms else "; omitted from the file"))
    a_ref = np.array([rng[0], 0.5 * (rng[0] + rng[1]), rng[1]])
    pv = lambda n: np.polynomial.polynomial.polyval(a_ref, fits[n].coeffs)  # noqa: E731
    da_eq = np.degrees(-pv("Cl0") / pv("Clda"))
    dr_eq = np.degrees(-pv("Cn0") / pv("Cndr"))
    big_a, big_r = np.max(np.abs(da_eq)) > ASYM_WARN_DEG, np.max(np.abs(dr_eq)) > ASYM_WARN_DEG
    if big_a or big_r:
        keys = ", ".join(k for k, big in (("aero.Cl0", big_a), ("aero.Cn0", big_r)) if big)
        causes = []
        for coef, big in (("Cl0", big_a), ("Cn0", big_r)):
            if big:
                causes.append(f"{coef} = {pv(coef)[1]:+.5f} at alpha = {deg(a_ref[1]):.1f} deg: "
                              + _asym_cause(pr, coef, a_ref[1], pv(coef)[1]))
        out.append(f"{keys}: the aircraft is asymmetric ({'; '.join(causes)}), equivalent to "
                   f"{da_eq[0]:+.2f} / {da_eq[1]:+.2f} / {da_eq[2]:+.2f} deg of aileron and "
                   f"{dr_eq[1]:+.2f} deg of rudder at alpha = {deg(a_ref[0]):.1f} / "
                   f"{deg(a_ref[1]):.1f} / {deg(a_ref[2]):.1f} deg"
                   + ("" if new_terms else "; Cy0, Cl0, Cn0 omitted from the file"))
    return out


def _asym_cause(pr, coef, alpha, total):
    """What makes `coef` (Cl0 or Cn0) nonzero at `alpha`: JSBSim's terms and the CG offset."""
    parts = []
    data = float(np.interp(alpha, pr.alpha, pr.static[coef[:2]]))
    rest = data
    for name, vals in pr.terms.get(coef[:2], {}).items():
        v = float(np.interp(alpha, pr.alpha, vals))
        if abs(v) > 0.1 * abs(total) and abs(v) > 1e-6:
            parts.append(f"JSBSim's {name} {v:+.5f}")
            rest -= v
    y = pr.mass["cg_in"][1]
    if abs(y) > 0.005:
        parts.append(f"the CG {y:+.2f} in off the centre line"
                     + (f" ({rest:+.5f})" if parts else ""))
    elif not parts:
        parts.append("the CG on the centre line, no single JSBSim term")
    if abs(data - total) > 0.1 * abs(total):
        parts.append(f"JSBSim's data {data:+.5f} there, the fit {total:+.5f}")
    return ", ".join(parts)


#: The [aero] keys in the order the file lists them (Cy0, Cl0, Cn0 only with the new terms).
_AERO_ORDER = ("CL0", "CLa", "CLq", "CLde", "CLadot", "Cm0", "Cma", "Cmq", "Cmde", "Cmadot",
               "Cy0", "Cyb", "Cyp", "Cyr", "Cydr", "Cl0", "Clb", "Clp", "Clr", "Clda", "Cldr",
               "Cn0", "Cnb", "Cnp", "Cnr", "Cnda", "Cndr")


def _file_text(pr, fits, rng, a_stall, new_terms, fdm, warns, idle=None, side=None):
    """The aircraft file: its header and data sections, then the [notes] of every key."""
    rtxt = f"alpha {math.degrees(rng[0]):.1f}..{math.degrees(rng[1]):.1f} deg"
    L = []
    _write_header(L.append, pr, rng, rtxt, warns)
    _write_data(L.append, pr, fits, rng, a_stall, new_terms, idle, side)
    _write_notes(L.append, pr, fits, new_terms, idle, rtxt, side)
    return "\n".join(L) + "\n"


def _source_text(pr, rtxt):
    """The [aircraft] source: the JSBSim model, the probe, the fitted range and any match."""
    deg = math.degrees
    return (f"JSBSim {_jsbsim_version()} aircraft '{pr.aircraft}', probed by spiralctl "
            f"import-jsbsim at V = {pr.V:g} m/s, altitude {pr.altitude:g} m, flaps "
            f"{pr.flaps_deg:g} deg, engine off; derivatives fitted over {rtxt}"
            + (f"; every fit through JSBSim's value and alpha-slope at alpha = "
               f"{deg(pr.match_alpha):.3f} deg" + (" (at the matched turn's sideslip, rates and "
               "surfaces, the model's terms for them taken off)" if pr.match_turn else "")
               if pr.match_alpha is not None else "")
            + (f"; properties nothing in the model defines probed at 0: "
               f"{', '.join(pr.missing_inputs)}" if pr.missing_inputs else ""))


def _write_header(w, pr, rng, rtxt, warns):
    """The comment lines at the top of the file (probe, range, axes, warnings) and [aircraft]."""
    mp = pr.mass
    n_pts = int(np.sum((pr.alpha >= rng[0] - 1e-9) & (pr.alpha <= rng[1] + 1e-9)))
    w(f"# Imported from the JSBSim aircraft '{pr.aircraft}' by spiralctl import-jsbsim.")
    w(f"# Probe: V = {pr.V:g} m/s, altitude {pr.altitude:g} m, flaps {pr.flaps_deg:g} deg, "
      f"engine off, {pr.evaluations} run_ic() evaluations in {pr.seconds:.2f} s.")
    w(f"# Fitted over {rtxt} ({n_pts} probe points): valid there only (limits.alpha_data_min, "
      "alpha_data_max; a trim outside warns).")
    w(f"# Body axes, forces and moments about the CG (CG at x, y, z = "
      f"{mp['cg_in'][0]:.2f}, {mp['cg_in'][1]:.2f}, {mp['cg_in'][2]:.2f} in, JSBSim "
      "structural frame).")
    for x in warns:
        w(f"# WARNING: {x}")
    w("")
    w("[aircraft]")
    w(f'name = "JSBSim {pr.aircraft}"')
    w(f'source = "{_source_text(pr, rtxt)}"')
    w("")


def _write_data(w, pr, fits, rng, a_stall, new_terms, idle, side=None):
    """The sections [mass] to [aero] (and [propulsion]): the values, in JSBSim's units."""
    deg = math.degrees
    mp, geo = pr.mass, pr.geometry
    k = SLUG * FT**2
    w("[mass]")
    w(f'm = "{_fmt(mp["m"] / SLUG)} slug"')
    for n in ("Ix", "Iy", "Iz"):
        w(f'{n} = "{_fmt(mp[n] / k)} slug*ft**2"')
    if new_terms:
        w(f'Ixz = "{_fmt(mp["Ixz"] / k)} slug*ft**2"')
    w("")
    w("[geometry]")
    w(f'S = "{_fmt(geo["S"] / FT**2)} ft**2"')
    w(f'b = "{_fmt(geo["b"] / FT)} ft"')
    w(f'cbar = "{_fmt(geo["cbar"] / FT)} ft"')
    w("")
    w("[environment]")
    w(f'rho = "{_fmt(pr.rho / (SLUG / FT**3))} slug/ft**3"')
    w(f'g = "{_fmt(pr.g / FT)} ft/s**2"')
    w("")
    w("[limits]")
    w(f'alpha_stall = "{deg(a_stall):.4f} deg"')
    lim = pr.limits
    w(f'delta_e_min = "{deg(lim["delta_e_min"]):.4f} deg"')
    w(f'delta_e_max = "{deg(lim["delta_e_max"]):.4f} deg"')
    w(f'delta_a_max = "{deg(lim["delta_a_max"]):.4f} deg"')
    w(f'delta_r_max = "{deg(lim["delta_r_max"]):.4f} deg"')
    w('surface_rate_max = "60 deg/s"')
    if new_terms:  # (keys a loader of older spiralctl does not know)
        w(f'alpha_data_min = "{deg(rng[0]):.4f} deg"')
        w(f'alpha_data_max = "{deg(rng[1]):.4f} deg"')
    w("")
    w("[aero]")
    for n in _AERO_ORDER:
        if n in ("Cy0", "Cl0", "Cn0") and not new_terms:
            continue
        f = fits[n]
        w(f"{n} = {_poly_text(f.coeffs)}  # fit residual {100 * f.residual:.2f} %")
    drag = new_terms and "CD" in fits
    if drag:
        f = fits["CD"]
        w(f"CD = {_poly_text(f.coeffs)}  # fit residual {100 * f.residual:.2f} %")
    if drag and side is not None:
        w(f"CD_beta = {_fmt(side.value)}  # per rad, drag due to sideslip CD_beta |beta|")
    if drag and idle is not None:
        w("")
        w("[propulsion]")
        w(f'idle_thrust = "{idle[0]:.6g} N"')
    w("")


def _write_notes(w, pr, fits, new_terms, idle, rtxt, side=None):
    """The [notes] section: where each value comes from (JSBSim property, method, fit)."""
    deg = math.degrees
    mp = pr.mass
    k = SLUG * FT**2
    w("[notes]")
    w('m = "inertia/mass-slugs of the loaded model (empty weight, point masses, fuel)."')
    for n in ("Ix", "Iy", "Iz"):
        w(f'{n} = "inertia/{n[0].lower()}{n[1].lower()}{n[1].lower()}-slugs_ft2, body axes '
          f'about the CG."')
    if new_terms:
        ratio = 100 * mp["Ixz"] / mp["Ix"]
        w(f'Ixz = "Minus inertia/ixz-slugs_ft2 (JSBSim has the opposite sign of Ixz = '
          f'integral of x z dm, L = Ix p\' - Ixz r\'); '
          f'Ixz/Ixx = {ratio:.2f} %. Ixy = {mp["Ixy"] / k:.4g}, Iyz = {mp["Iyz"] / k:.4g} '
          f'slug ft^2 are not in the model."')
    w('S = "metrics/Sw-sqft."')
    w('b = "metrics/bw-ft."')
    w('cbar = "metrics/cbarw-ft."')
    w(f'rho = "atmosphere/rho-slugs_ft3 at the probe altitude {pr.altitude:g} m."')
    w('g = "accelerations/gravity-ft_sec2 at the probe point."')
    if stall_beyond_probe(pr):
        w(f'alpha_stall = "The top of the ascending probe ({deg(pr.alpha[0]):g}..'
          f'{deg(pr.alpha[-1]):g} deg): the static CL still rises there, so the stall lies beyond '
          f'the probe and this is only the probe\'s edge."')
    else:
        w(f'alpha_stall = "alpha of the largest static CL on the ascending probe '
          f'({deg(pr.alpha[0]):g}..{deg(pr.alpha[-1]):g} deg, parabola-refined)."')
    if new_terms:
        for n, end in (("alpha_data_min", "low"), ("alpha_data_max", "high")):
            w(f'{n} = "The {end} end of the alpha range the derivatives were fitted over '
              f'({rtxt}); outside it they are extrapolated."')
    for n, what in (("delta_e_min", "elevator at command -1 / +1"),
                    ("delta_e_max", "elevator at command -1 / +1"),
                    ("delta_a_max", f"differential aileron, {pr.aileron}; the "
                                    "smaller of commands -1 and +1"),
                    ("delta_r_max", "rudder, the smaller of commands -1 and +1")):
        w(f'{n} = "Position read back: {what}."')
    w('surface_rate_max = "Not in the JSBSim FCS (no rate limit); 60 deg/s assumed."')
    methods = _fit_methods()
    for n in _AERO_ORDER:
        if n in ("Cy0", "Cl0", "Cn0") and not new_terms:
            continue
        f = fits[n]
        w(f'{n} = "{methods[n]}; fitted over {rtxt}, degree {len(f.coeffs) - 1}, fit residual '
          f'{100 * f.residual:.2f} % (max error / max value){_kink_text(f)}."')
    drag = new_terms and "CD" in fits
    if drag:
        f = fits["CD"]
        w(f'CD = "Drag of the speed-free model: the aerodynamic force along the velocity, '
          f'-X_stab/(qbar S) from forces/fb[xz]-aero-lbs, with the elevator at the position that '
          f'trims Cm = 0 at each alpha (a pitch-trimmed polar: the trim elevator\'s drag is in '
          f'it), zero sideslip, rates, aileron and rudder, engine off, hold-down on; fitted over '
          f'{rtxt}, degree {len(f.coeffs) - 1}, fit residual {100 * f.residual:.2f} % (max error '
          f'/ max value){_kink_text(f)}."')
    if drag and side is not None:
        w(f'CD_beta = "Drag due to sideslip of the speed-free model, the term CD_beta |beta| of '
          f'its drag coefficient: half the difference of JSBSim\'s one-sided slopes dCD/dbeta '
          f'at beta = 0 (steps of {deg(H_BETA_DRAG):g} deg: {side.down:+.4g} /rad below, '
          f'{side.up:+.4g} /rad above; the corner of a term in |beta|), {side.where}, V = '
          f'{pr.V:g} m/s, hold-down on'
          + ("; JSBSim\'s drag does not rise with sideslip there: 0" if side.value == 0.0
             else "") + '."')
    if drag and idle is not None:
        w(f'idle_thrust = "{idle[1]}"')


def _kink_text(f):
    """'; table kink at alpha = ... deg' for a fit with kinks, else ''."""
    return (f"; table kink at alpha = {', '.join(f'{math.degrees(x):.1f}' for x in f.kinks)} deg"
            if f.kinks else "")


def _fit_methods():
    """[aero] key -> how its data were measured (the start of its note)."""
    deg = math.degrees
    methods = {
        "CL0": "Static lift CL = CL0 + CLa(alpha) alpha fitted as one polynomial (degree <= 4) "
               "to -Z_stab/(qbar S) at zero rates, sideslip and surfaces, hold-down on",
        "Cm0": "Static pitching moment about the CG, Cm = Cm0 + Cma(alpha) alpha fitted as one "
               "polynomial (degree <= 4), hold-down on",
        "Cy0": "Side force at zero sideslip, rates and surfaces (asymmetry)",
        "Cl0": "Rolling moment about the CG at zero sideslip, rates and surfaces (asymmetry: "
               "CG off the centre line)",
        "Cn0": "Yawing moment about the CG at zero sideslip, rates and surfaces (asymmetry)",
    }
    methods["CLa"] = methods["CL0"]
    methods["Cma"] = methods["Cm0"]
    for n, (coef, var) in _DERIVS.items():
        how = {"beta": f"central difference in sideslip +-{deg(H_BETA):g} deg",
               "p": f"central difference in p b/2V +-{H_RATE:g}",
               "q": f"central difference in q cbar/2V +-{H_RATE:g}",
               "r": f"central difference in r b/2V +-{H_RATE:g}",
               "de": f"central difference in elevator command +-{H_CMD:g}, over the positions "
                     "read back",
               "da": f"central difference in aileron command +-{H_CMD:g}, over the "
                     "differential aileron position read back",
               "dr": f"central difference in rudder command +-{H_CMD:g}, over the positions "
                     "read back",
               "adot": "hold-down off minus on at one state, over the alpha-dot JSBSim used "
                       "(alphadot cbar/2V)"}[var]
        methods[n] = f"{coef} about the CG: {how}"
    return methods


def _jsbsim_version():
    try:
        import jsbsim

        return jsbsim.__version__
    except Exception:
        return "?"
