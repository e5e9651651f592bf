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
* Alpha ascends (stall hysteresis) from -2 deg up to 20 deg; the probe
  altitude must be above 1.1 spans (no ground effect); the engine is off
  (no prop-wash), one file per flap setting. A lift still rising at 20 deg
  warns: alpha_stall is then the probe's edge, not the stall.
* Each derivative is a central difference (sideslip +-1 deg, each
  non-dimensional rate +-0.01, each surface command +-0.1).

Conventions: body axes, forces and moments about the centre of gravity;
CL is the lift, perpendicular to the velocity in the plane of symmetry
(-Z of the stability axes), Cy the body side force; delta_a is the
differential aileron (left - right)/2 with JSBSim's sign, so that the
fitted Clda carries the sign of the data. The product of inertia is
minus JSBSim's ``inertia/ixz-slugs_ft2``: JSBSim's accelerations obey
L = Ixx p' - Ixy q' + ixz r' and N = Izz r' + ixz p' - Iyz q', so the usual
Ixz = integral of x z dm (L = Ix p' - Ixz r') is -ixz (checked by a test).
"""

from __future__ import annotations

import math
import re
import time
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, SpiralctlError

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
]

SLUG = 14.593902937206364  #: kg
FT = 0.3048  #: m
LBF = 4.4482216152605  #: N
#: Keys the model gained for real aircraft; omitted with ``new_terms=False``
#: (and so are ``[limits] alpha_data_min``, ``alpha_data_max``).
NEW_TERMS = ("Ixz", "Cy0", "Cl0", "Cn0")
#: Fit residual (max abs error over the range / max abs value) that warns.
RESIDUAL_WARN = 0.05
#: Lowest polynomial degree whose residual is at most this is kept.
RESIDUAL_GOOD = 0.005
#: Derivatives smaller than this (absolute) count as zero in the residual.
SCALE_FLOOR = 1e-4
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
#: Central-difference steps.
H_BETA = math.radians(1.0)
H_RATE = 0.01
H_CMD = 0.1
#: Probe grid of alpha [deg] (ascending) and its step.
ALPHA_PROBE = (-2.0, 20.0)
ALPHA_STEP = 0.5


class JSBSimError(SpiralctlError):
    """JSBSim is missing, the aircraft is unknown, or the probe cannot run."""


class JSBSimImportWarning(UserWarning):
    """A fit or a property of the imported aircraft that deserves a look."""


def require_jsbsim():
    """The ``jsbsim`` module, or :class:`JSBSimError` naming the extra to install."""
    try:
        import jsbsim
    except ImportError:
        raise JSBSimError("the jsbsim package is not installed (pip install "
                          "'spiralctl[jsbsim]')") from None
    return jsbsim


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

        text = default_aircraft_path().read_text()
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


def bundled_aircraft(root=None) -> list[str]:
    """Names of the aircraft JSBSim ships (folders ``aircraft/NAME/NAME.xml``)."""
    jsbsim = require_jsbsim()
    base = Path(root or jsbsim.get_default_root_dir()) / "aircraft"
    return sorted(d.name for d in base.iterdir() if (d / f"{d.name}.xml").is_file())


def _quiet_jsbsim(jsbsim):
    """Silence JSBSim's console banner and messages (it prints on stdout)."""
    try:
        class _Silent(jsbsim.FGLogger):
            def set_level(self, level):
                pass

            def file_location(self, filename, line):
                pass

            def message(self, message):
                pass

            def format(self, fmt):
                pass

            def flush(self):
                pass

        jsbsim.set_logger(_Silent())
    except Exception:  # older bindings: no logger API
        pass


class FDM:
    """One loaded JSBSim model, evaluated state by state through ``run_ic()``.

    Parameters
    ----------
    aircraft : str
        A JSBSim aircraft name (``c172p``, see :func:`bundled_aircraft`).
    altitude : float
        Altitude above sea level (and ground) [m].
    flaps_deg : float
        Flap setting [deg] (``fcs/flap-pos-deg``).
    loading : dict, optional
        Point-mass name (case-insensitive) or index -> weight [kg].
    root : str, optional
        JSBSim root folder (default: the package's own).
    aircraft_path : str, optional
        Folder holding ``NAME.xml`` instead of ``root/aircraft/NAME``.
    """

    def __init__(self, aircraft: str, *, altitude: float = 1000.0, flaps_deg: float = 0.0,
                 loading: dict | None = None, root=None, aircraft_path=None):
        jsbsim = require_jsbsim()
        _quiet_jsbsim(jsbsim)
        root = Path(root or jsbsim.get_default_root_dir())
        if not re.fullmatch(r"[A-Za-z0-9_.+-]{1,64}", aircraft or ""):
            raise JSBSimError(f"not a JSBSim aircraft name: {aircraft!r}")
        xml = Path(aircraft_path or root / "aircraft" / aircraft) / f"{aircraft}.xml"
        if not xml.is_file():
            names = bundled_aircraft(root)
            import difflib

            close = difflib.get_close_matches(aircraft, names, n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise JSBSimError(f"unknown JSBSim aircraft {aircraft!r}{hint}; {len(names)} are "
                              f"bundled: {', '.join(names[:12])}, ...")
        self.name = aircraft
        self.xml = xml
        fdm = jsbsim.FGFDMExec(str(root))
        fdm.set_debug_level(0)
        try:
            if aircraft_path is None:
                ok = fdm.load_model(aircraft)
            else:
                ok = fdm.load_model_with_paths(aircraft, str(Path(aircraft_path).parent),
                                               str(root / "engine"),
                                               str(root / "systems"))
        except Exception as e:  # JSBSim raises its own BaseError
            raise JSBSimError(f"JSBSim cannot load {aircraft!r}: {e}") from None
        if not ok:
            raise JSBSimError(f"JSBSim cannot load {aircraft!r}")
        self.fdm = fdm
        self.set = fdm.set_property_value
        self.get = fdm.get_property_value
        cat = set(p.split(" ")[0] for p in fdm.query_property_catalog("").split("\n"))
        self.catalog = cat
        self.altitude = float(altitude)
        self.flaps_deg = float(flaps_deg)
        self.pointmasses = self._pointmass_names()
        if loading:
            self._load(loading)
        # Engines off (no prop-wash), throttle closed.
        for k in ("fcs/throttle-cmd-norm", "fcs/mixture-cmd-norm"):
            if k in cat:
                self.set(k, 0.0)
        for i in range(16):
            k = f"propulsion/engine[{i}]/set-running" if i else "propulsion/engine/set-running"
            if k in cat:
                self.set(k, 0)
        fdm.set_trim_status(True)  # the FCS passes commands straight through
        # Surfaces: which position properties exist.
        self.de_prop = self._first("fcs/elevator-pos-rad")
        self.dr_prop = self._first("fcs/rudder-pos-rad")
        if "fcs/left-aileron-pos-rad" in cat and "fcs/right-aileron-pos-rad" in cat:
            self.da_props = ("fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad")
        else:
            self.da_props = (self._first("fcs/aileron-pos-rad"),)
        self.cmd = {"de": 0.0, "da": 0.0, "dr": 0.0}
        self._set_flaps(self.flaps_deg)
        self.state(0.0, 0.0, hold=True, V=35.0)
        self.S = self.get("metrics/Sw-sqft") * FT**2
        self.b = self.get("metrics/bw-ft") * FT
        self.cbar = self.get("metrics/cbarw-ft") * FT
        if self.altitude < 1.1 * self.b:
            raise JSBSimError(f"probe altitude {self.altitude:g} m is within 1.1 spans "
                              f"({1.1 * self.b:.1f} m) of the ground: ground effect")

    # -- setup ------------------------------------------------------------------
    def _first(self, prop):
        if prop not in self.catalog:
            raise JSBSimError(f"{self.name}: no property {prop} (not a conventional "
                              "fixed-wing FCS)")
        return prop

    def _pointmass_names(self):
        try:
            tree = ET.parse(self.xml)
        except ET.ParseError:
            return []
        mb = tree.getroot().find("mass_balance")
        if mb is None:
            return []
        return [(pm.get("name") or f"pointmass {i}") for i, pm in enumerate(mb.findall("pointmass"))]

    def _load(self, loading):
        for key, kg in loading.items():
            if isinstance(key, int) or (isinstance(key, str) and key.isdigit()):
                i = int(key)
            else:
                low = [n.lower() for n in self.pointmasses]
                if str(key).lower() not in low:
                    raise JSBSimError(f"{self.name}: no point mass {key!r}; point masses: "
                                      f"{', '.join(self.pointmasses) or 'none'}")
                i = low.index(str(key).lower())
            if not 0 <= i < len(self.pointmasses):
                raise JSBSimError(f"{self.name}: point mass index {i} out of range "
                                  f"(0..{len(self.pointmasses) - 1})")
            if not (math.isfinite(kg) and 0 <= kg < 1e5):
                raise JSBSimError(f"point mass weight must be in [0, 1e5) kg, got {kg}")
            prop = "inertia/pointmass-weight-lbs" + (f"[{i}]" if i else "")
            self.set(prop, kg / 0.45359237)

    def _set_flaps(self, deg):
        if "fcs/flap-cmd-norm" not in self.catalog:
            if deg:
                raise JSBSimError(f"{self.name}: no flaps")
            return
        lo, hi = 0.0, 1.0
        self.set("fcs/flap-cmd-norm", hi)
        self.state(0.0, 0.0, hold=True, V=35.0)
        top = self.get("fcs/flap-pos-deg")
        if not -1e-9 <= deg <= top + 1e-9:
            raise JSBSimError(f"{self.name}: flap setting {deg:g} deg outside 0..{top:g} deg")
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            self.set("fcs/flap-cmd-norm", mid)
            self.state(0.0, 0.0, hold=True, V=35.0)
            if self.get("fcs/flap-pos-deg") < deg:
                lo = mid
            else:
                hi = mid
        self.set("fcs/flap-cmd-norm", hi if deg > 0 else 0.0)
        self.state(0.0, 0.0, hold=True, V=35.0)
        self.flap_pos_deg = self.get("fcs/flap-pos-deg")

    # -- evaluation -------------------------------------------------------------
    def command(self, de=None, da=None, dr=None):
        """Set surface commands (normalised, -1..1); None leaves one unchanged."""
        for k, v, prop in (("de", de, "fcs/elevator-cmd-norm"), ("da", da, "fcs/aileron-cmd-norm"),
                           ("dr", dr, "fcs/rudder-cmd-norm")):
            if v is not None:
                self.cmd[k] = float(v)
                self.set(prop, float(v))

    def state(self, alpha, beta, *, V, p=0.0, q=0.0, r=0.0, phi=0.0, theta=None, psi=0.0,
              h=None, hold=True, iterations=4):
        """Set a state through the initial conditions and evaluate the FDM.

        Angles [rad], rates [rad/s] (body), V [m/s] true airspeed, h [m]
        (default: the probe altitude). theta defaults to alpha (level
        flight path, wings level). With ``hold=False`` ``run_ic()`` is
        repeated `iterations` times so that alpha-dot is consistent.
        """
        s = self.set
        s("ic/h-sl-ft", (self.altitude if h is None else h) / FT)
        s("ic/vt-fps", V / FT)
        s("ic/alpha-rad", alpha)
        s("ic/beta-rad", beta)
        s("ic/phi-rad", phi)
        s("ic/theta-rad", alpha if theta is None else theta)
        s("ic/psi-true-rad", psi)
        s("ic/p-rad_sec", p)
        s("ic/q-rad_sec", q)
        s("ic/r-rad_sec", r)
        s("forces/hold-down", 1 if hold else 0)
        for _ in range(1 if hold else iterations):
            self.fdm.run_ic()

    def positions(self):
        """Surface positions read back [rad]: delta_e, delta_a (differential), delta_r."""
        g = self.get
        if len(self.da_props) == 2:
            da = 0.5 * (g(self.da_props[0]) - g(self.da_props[1]))
        else:
            da = g(self.da_props[0])
        return g(self.de_prop), da, g(self.dr_prop)

    def coefficients(self):
        """CL, CD, Cy, Cl, Cm, Cn at the current state (body axes, about the CG)."""
        g = self.get
        qbar = g("aero/qbar-psf")
        S, b, c = g("metrics/Sw-sqft"), g("metrics/bw-ft"), g("metrics/cbarw-ft")
        a = g("aero/alpha-rad")
        X, Y, Z = g("forces/fbx-aero-lbs"), g("forces/fby-aero-lbs"), g("forces/fbz-aero-lbs")
        qS = qbar * S
        return np.array([(X * math.sin(a) - Z * math.cos(a)) / qS,
                         -(X * math.cos(a) + Z * math.sin(a)) / qS,
                         Y / qS,
                         g("moments/l-aero-lbsft") / (qS * b),
                         g("moments/m-aero-lbsft") / (qS * c),
                         g("moments/n-aero-lbsft") / (qS * b)])

    def mass_properties(self):
        """m [kg], Ix, Iy, Iz, Ixz, Ixy, Iyz [kg m^2], CG (x, y, z) [in, structural]."""
        g = self.get
        k = SLUG * FT**2
        return {"m": g("inertia/mass-slugs") * SLUG,
                "Ix": g("inertia/ixx-slugs_ft2") * k, "Iy": g("inertia/iyy-slugs_ft2") * k,
                "Iz": g("inertia/izz-slugs_ft2") * k,
                # JSBSim's ixz has the opposite sign (its accelerations obey
                # L = Ixx p' - Ixy q' + ixz r'): Ixz = integral of x z dm = -ixz.
                "Ixz": -g("inertia/ixz-slugs_ft2") * k,
                "Ixy": g("inertia/ixy-slugs_ft2") * k, "Iyz": g("inertia/iyz-slugs_ft2") * k,
                "cg_in": (g("inertia/cg-x-in"), g("inertia/cg-y-in"), g("inertia/cg-z-in"))}

    def surface_limits(self):
        """Elevator (min, max), aileron max, rudder max [rad] at full command."""
        out = {}
        for c in (-1.0, 1.0):
            self.command(c, c, c)
            self.state(0.0, 0.0, hold=True, V=35.0)
            out[c] = self.positions()
        self.command(0.0, 0.0, 0.0)
        de = sorted((out[-1][0], out[1][0]))
        return {"delta_e_min": de[0], "delta_e_max": de[1],
                "delta_a_max": min(abs(out[-1][1]), abs(out[1][1])),
                "delta_r_max": min(abs(out[-1][2]), abs(out[1][2]))}


# -- probing -------------------------------------------------------------------

#: Probed quantities: name -> (coefficient index into FDM.coefficients, variable).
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
               "Cmda": ("Cm", "da"), "Cmdr": ("Cm", "dr")}


@dataclass(frozen=True)
class Probe:
    """Derivatives measured on an ascending alpha grid.

    Attributes
    ----------
    alpha : ndarray, shape (N,)
        Angle of attack [rad], ascending.
    static : dict of str to ndarray
        CL, CD, Cy, Cl, Cm, Cn at zero sideslip, rates and surfaces.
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


def probe(fdm: FDM, V: float = 35.0, alpha_deg=ALPHA_PROBE, step_deg: float = ALPHA_STEP) -> Probe:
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

    Returns
    -------
    Probe
    """
    t0 = time.perf_counter()
    if not (math.isfinite(V) and 5.0 <= V <= 150.0):
        raise InputError(f"probe speed V must be in [5, 150] m/s, got {V:g}")
    lo, hi = alpha_deg
    grid = np.radians(np.arange(lo, hi + 1e-9, step_deg))
    n_eval = 0
    b, c = fdm.b, fdm.cbar
    k_lat, k_lon = 2 * V / b, 2 * V / c  # non-dimensional rate -> rad/s
    static = {k: [] for k in _COEF}
    derivs = {k: [] for k in _DERIVS}
    unmod = {k: [] for k in _UNMODELLED}
    sides = {k: [] for k, (_c, v) in _DERIVS.items() if v in ("de", "da", "dr")}
    fdm.command(0.0, 0.0, 0.0)
    for a in grid:
        def ev(beta=0.0, p=0.0, q=0.0, r=0.0, hold=True):
            nonlocal n_eval
            fdm.state(a, beta, V=V, p=p, q=q, r=r, hold=hold)
            n_eval += 1 if hold else 4
            return fdm.coefficients()

        C0 = ev()
        p0 = fdm.positions()
        for k, i in _COEF.items():
            static[k].append(C0[i])
        d = {}
        d["beta"] = (ev(beta=H_BETA) - ev(beta=-H_BETA)) / (2 * H_BETA)
        d["p"] = (ev(p=H_RATE * k_lat) - ev(p=-H_RATE * k_lat)) / (2 * H_RATE)
        d["q"] = (ev(q=H_RATE * k_lon) - ev(q=-H_RATE * k_lon)) / (2 * H_RATE)
        d["r"] = (ev(r=H_RATE * k_lat) - ev(r=-H_RATE * k_lat)) / (2 * H_RATE)
        for j, (sname, kw) in enumerate((("de", "de"), ("da", "da"), ("dr", "dr"))):
            fdm.command(**{kw: H_CMD})
            Cp, pp = ev(), fdm.positions()[j]
            fdm.command(**{kw: -H_CMD})
            Cm_, pm = ev(), fdm.positions()[j]
            fdm.command(**{kw: 0.0})
            if abs(pp - pm) < 1e-9:
                raise JSBSimError(f"{fdm.name}: surface {sname} does not move with its command")
            d[sname] = (Cp - Cm_) / (pp - pm)
            if abs(pp - p0[j]) > 1e-9 and abs(p0[j] - pm) > 1e-9:
                d[sname + "+"] = (Cp - C0) / (pp - p0[j])
                d[sname + "-"] = (C0 - Cm_) / (p0[j] - pm)
            else:
                d[sname + "+"] = d[sname + "-"] = d[sname]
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
    return Probe(aircraft=fdm.name, V=V, altitude=fdm.altitude, alpha=grid, static=arr(static),
                 derivs=arr(derivs), unmodelled=arr(unmod), one_sided=arr(sides), mass=mp, geometry=geo, limits=lim,
                 rho=rho, g=g, flaps_deg=getattr(fdm, "flap_pos_deg", 0.0), evaluations=n_eval,
                 seconds=time.perf_counter() - t0)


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


def _polyfit(a, y, max_deg, good=RESIDUAL_GOOD):
    """Lowest-degree least-squares polynomial (<= max_deg) meeting `good`, or max_deg."""
    scale = max(float(np.max(np.abs(y))), SCALE_FLOOR)
    best = None
    for deg in range(0, min(max_deg, a.size - 1) + 1):
        c = np.polynomial.polynomial.polyfit(a, y, deg)
        res = float(np.max(np.abs(np.polynomial.polynomial.polyval(a, c) - y))) / scale
        best = (c, res)
        if res <= good:
            break
    c, res = best
    c = np.where(np.abs(c) < 1e-12, 0.0, c)
    return tuple(float(v) for v in c), res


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


def fit_probe(pr: Probe, alpha_range=None) -> tuple[dict, tuple]:
    """Fit every derivative of the model over `alpha_range` [rad].

    CL0 + CLa(alpha) alpha and Cm0 + Cma(alpha) alpha together fit the
    static lift and pitching moment (CL0, Cm0 constants, CLa, Cma at most
    cubic); Cy0, Cl0, Cn0 are the side force and moments at zero sideslip,
    rates and surfaces; the others are the central differences.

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
                         f"{ALPHA_STEP:g} deg over {ALPHA_PROBE[0]:g}..{ALPHA_PROBE[1]:g} deg)")
    x = a[sel]
    fits = {}
    for tot, c0, ca in (("CL", "CL0", "CLa"), ("Cm", "Cm0", "Cma")):
        y = pr.static[tot][sel]
        coeffs, res = _polyfit(x, y, 4)
        coeffs = coeffs + (0.0,) * (2 - len(coeffs)) if len(coeffs) < 2 else coeffs
        kinks = _kinks(a, pr.static[tot], lo, hi)
        fits[c0] = Fit(c0, (coeffs[0],), res, kinks)
        fits[ca] = Fit(ca, tuple(coeffs[1:]), res, kinks)
    for tot, name in (("Cy", "Cy0"), ("Cl", "Cl0"), ("Cn", "Cn0")):
        coeffs, res = _polyfit(x, pr.static[tot][sel], 3)
        fits[name] = Fit(name, coeffs, res, _kinks(a, pr.static[tot], lo, hi))
    for name in _DERIVS:
        coeffs, res = _polyfit(x, pr.derivs[name][sel], 3)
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
        raise InputError(f"{pr.aircraft}: no alpha in the probe gives the lift of 1 g at "
                         f"V = {pr.V:g} m/s (below the stall speed, or too fast)")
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
                  new_terms: bool = True, root=None) -> ImportResult:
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
        and products of inertia). False leaves them out, for a spiralctl
        whose loader does not know them.

    Returns
    -------
    ImportResult
        Warnings (also issued as :class:`JSBSimImportWarning`) name the key.
    """
    t0 = time.perf_counter()
    for name, v in (("V", V), ("altitude", altitude), ("flaps", flaps_deg)):
        if not math.isfinite(v):
            raise InputError(f"{name} must be a finite number, got {v}")
    if not 0.0 <= altitude <= 15000.0:
        raise InputError(f"altitude must be in [0, 15000] m, got {altitude:g}")
    fdm = FDM(aircraft, altitude=altitude, flaps_deg=flaps_deg, loading=loading, root=root)
    pr = probe(fdm, V)
    a_stall = alpha_stall(pr)
    if alpha_range_deg is None:
        lo = math.floor(math.degrees(one_g_alpha(pr)) / ALPHA_STEP) * ALPHA_STEP
        rng = (math.radians(lo), a_stall)
    else:
        lo, hi = alpha_range_deg
        if not (ALPHA_PROBE[0] <= lo < hi <= ALPHA_PROBE[1]):
            raise InputError(f"--alpha {lo:g}:{hi:g}: need {ALPHA_PROBE[0]:g} <= low < high <= "
                             f"{ALPHA_PROBE[1]:g} deg (the probed range)")
        rng = (math.radians(lo), math.radians(hi))
    fits, rng = fit_probe(pr, rng)
    warns = _checks(pr, fits, rng, new_terms)
    text = _file_text(pr, fits, rng, a_stall, new_terms, fdm, warns)
    if out is not None:
        try:
            Path(out).write_text(text)
        except OSError as e:
            raise InputError(f"--out {out}: cannot write ({e.strerror})") from None
    for w in warns:
        warnings.warn(w, JSBSimImportWarning, stacklevel=2)
    return ImportResult(probe=pr, fits=fits, alpha_range=rng, alpha_stall=a_stall, text=text,
                        warnings=tuple(warns), path=None if out is None else str(out),
                        seconds=time.perf_counter() - t0)


def _checks(pr, fits, rng, new_terms):
    """The warnings of an import, each naming its key."""
    out = []
    deg = math.degrees
    rtxt = f"{deg(rng[0]):.1f}..{deg(rng[1]):.1f} deg"
    if stall_beyond_probe(pr):
        out.append(f"limits.alpha_stall: the static CL still rises at the top of the probe "
                   f"(CL = {pr.static['CL'][-1]:.4g} at alpha = {deg(pr.alpha[-1]):g} deg): the "
                   f"stall lies beyond the probe and alpha_stall is only the probe's edge; the "
                   f"probe range ({ALPHA_PROBE[0]:g}..{ALPHA_PROBE[1]:g} deg) cannot be raised "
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
    if np.max(np.abs(da_eq)) > ASYM_WARN_DEG or np.max(np.abs(dr_eq)) > ASYM_WARN_DEG:
        cg = mp["cg_in"]
        out.append(f"aero.Cl0, aero.Cn0: the aircraft is asymmetric (CG {cg[1]:+.2f} in off the "
                   f"centre line): Cl0 = {pv('Cl0')[1]:+.5f} at alpha = {deg(a_ref[1]):.1f} deg, "
                   f"equivalent to {da_eq[0]:+.2f} / {da_eq[1]:+.2f} / {da_eq[2]:+.2f} deg of "
                   f"aileron and {dr_eq[1]:+.2f} deg of rudder at alpha = "
                   f"{deg(a_ref[0]):.1f} / {deg(a_ref[1]):.1f} / {deg(a_ref[2]):.1f} deg"
                   + ("" if new_terms else "; Cy0, Cl0, Cn0 omitted from the file"))
    return out


def _file_text(pr, fits, rng, a_stall, new_terms, fdm, warns):
    deg = math.degrees
    mp, geo = pr.mass, pr.geometry
    rtxt = f"alpha {deg(rng[0]):.1f}..{deg(rng[1]):.1f} deg"
    n_pts = int(np.sum((pr.alpha >= rng[0] - 1e-9) & (pr.alpha <= rng[1] + 1e-9)))
    src = (f"JSBSim {_jsbsim_version()} aircraft '{pr.aircraft}', probed by spiralctl "
           f"import-jsbsim at V = {pr.V:g} m/s, altitude {pr.altitude:g} m, flaps "
           f"{pr.flaps_deg:g} deg, engine off; derivatives fitted over {rtxt}")
    k = SLUG * FT**2
    L = []
    w = L.append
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
    w(f'source = "{src}"')
    w("")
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
    order = ["CL0", "CLa", "CLq", "CLde", "CLadot", "Cm0", "Cma", "Cmq", "Cmde", "Cmadot",
             "Cy0", "Cyb", "Cyp", "Cyr", "Cydr", "Cl0", "Clb", "Clp", "Clr", "Clda", "Cldr",
             "Cn0", "Cnb", "Cnp", "Cnr", "Cnda", "Cndr"]
    for n in order:
        if n in ("Cy0", "Cl0", "Cn0") and not new_terms:
            continue
        f = fits[n]
        w(f"{n} = {_poly_text(f.coeffs)}  # fit residual {100 * f.residual:.2f} %")
    w("")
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
        w(f'alpha_stall = "The top of the ascending probe ({ALPHA_PROBE[0]:g}..'
          f'{ALPHA_PROBE[1]:g} deg): the static CL still rises there, so the stall lies beyond '
          f'the probe and this is only the probe\'s edge."')
    else:
        w(f'alpha_stall = "alpha of the largest static CL on the ascending probe '
          f'({ALPHA_PROBE[0]:g}..{ALPHA_PROBE[1]:g} deg, parabola-refined)."')
    if new_terms:
        for n, end in (("alpha_data_min", "low"), ("alpha_data_max", "high")):
            w(f'{n} = "The {end} end of the alpha range the derivatives were fitted over '
              f'({rtxt}); outside it they are extrapolated."')
    for n, what in (("delta_e_min", "elevator at command -1 / +1"),
                    ("delta_e_max", "elevator at command -1 / +1"),
                    ("delta_a_max", "differential aileron (left - right)/2, the smaller of "
                                    "commands -1 and +1"),
                    ("delta_r_max", "rudder, the smaller of commands -1 and +1")):
        w(f'{n} = "Position read back: {what}."')
    w('surface_rate_max = "Not in the JSBSim FCS (no rate limit); 60 deg/s assumed."')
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
    for n in order:
        if n in ("Cy0", "Cl0", "Cn0") and not new_terms:
            continue
        f = fits[n]
        kink = (f"; table kink at alpha = {', '.join(f'{deg(x):.1f}' for x in f.kinks)} deg"
                if f.kinks else "")
        w(f'{n} = "{methods[n]}; fitted over {rtxt}, degree {len(f.coeffs) - 1}, fit residual '
          f'{100 * f.residual:.2f} % (max error / max value){kink}."')
    return "\n".join(L) + "\n"


def _jsbsim_version():
    try:
        import jsbsim

        return jsbsim.__version__
    except Exception:
        return "?"
