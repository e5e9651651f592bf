"""JSBSim's flight dynamics model driven from Python: loading an aircraft, its states, its forces.

:class:`FDM` loads a JSBSim aircraft (quietly, its missing properties created
and named), sets states and controls and reads the aerodynamic coefficients;
the JSBSim side that both :mod:`spiralctl.jsbsim.importer` (probe and fit)
and :mod:`spiralctl.jsbsim.crosscheck` (the same pull flown in JSBSim) use.
Only JSBSim's public Python API (``jsbsim.FGFDMExec`` and its properties).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import SpiralctlError

SLUG = 14.593902937206364  #: kg
FT = 0.3048  #: m
LBF = 4.4482216152605  #: N
#: Latitude of every probed and flown state [deg]: near the pole, where the Earth's
#: rotation adds no centrifugal term to JSBSim's gravity (at the equator it takes 0.3 %
#: off it, which the model's flat, non-rotating Earth does not have).
LATITUDE_DEG = 89.0
#: Central-difference step of the commands.
H_CMD = 0.1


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


def read_xml(path, what: str = "a JSBSim aircraft file") -> ET.Element:
    """The root element of a JSBSim XML file: a regular file of at most
    ``CAPS["jsbsim_xml"]`` bytes (:func:`spiralctl.io.read.read_bytes`), read before
    JSBSim itself reads it (a FIFO, a device or a file of 100 MB is one line).

    Raises
    ------
    JSBSimError
        Not a regular file, too large, unreadable or not XML.
    """
    from ..io.output import escape
    from ..io.read import CAPS, read_bytes

    data = read_bytes(path, limit=CAPS["jsbsim_xml"], what=what, error=JSBSimError)
    try:
        return ET.fromstring(data)
    except (ET.ParseError, ValueError, RecursionError) as e:
        raise JSBSimError(f"{escape(path)}: not an XML file ({escape(e)})") from None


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


#: JSBSim's message for a property read that no part of the model defines.
_MISSING_RE = re.compile(r"[Tt]he property (\S+) does not exist")
#: Most such properties created at 0 before the model counts as not JSBSim's.
_MAX_MISSING = 40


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
        if not (xml.exists() or xml.is_symlink()):
            names = bundled_aircraft(root)
            import difflib

            close = difflib.get_close_matches(aircraft, names, n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise JSBSimError(f"unknown JSBSim aircraft {aircraft!r}{hint}; {len(names)} are "
                              f"bundled: {', '.join(names[:12])}, ...")
        self.name = aircraft
        self.xml = xml
        self._tree = read_xml(xml)  # checked (a regular file, capped) before JSBSim reads it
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
        #: Properties the model reads that nothing defines, created at 0 (see :meth:`run_ic`).
        self.missing_inputs = []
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
        self.da_sign = -1.0  # delta_a = (left + da_sign * right) / 2
        self._set_flaps(self.flaps_deg)
        self.aileron_convention = self._aileron_convention()
        self.state(0.0, 0.0, hold=True, V=35.0)
        self.S = self.get("metrics/Sw-sqft") * FT**2
        self.b = self.get("metrics/bw-ft") * FT
        self.cbar = self.get("metrics/cbarw-ft") * FT
        for key, what, v in (("wingarea", "wing area", self.S), ("wingspan", "wing span", self.b),
                             ("chord", "mean chord", self.cbar)):
            if not (math.isfinite(v) and v > 0):  # the coefficients divide by them
                raise JSBSimError(f"{aircraft}: the {what} (<{key}> of <metrics>) is {v:g}; "
                                  "it must be > 0")
        if self.altitude < 1.1 * self.b:
            raise JSBSimError(f"probe altitude {self.altitude:g} m is within 1.1 spans "
                              f"({1.1 * self.b:.1f} m) of the ground: ground effect")

    # -- setup ------------------------------------------------------------------
    def _first(self, prop):
        if prop not in self.catalog:
            raise JSBSimError(f"{self.name}: no property {prop} (not a conventional "
                              "fixed-wing FCS)")
        return prop

    def axis_functions(self):
        """Names of the functions of JSBSim's ROLL and YAW axes: {"ROLL": [...], "YAW": [...]}.

        Read from the aircraft file's ``<aerodynamics>`` (or the file it
        names); only the names are taken, the values are JSBSim's.
        """
        out = {"ROLL": [], "YAW": []}
        try:
            aero = self._tree.find("aerodynamics")
            if aero is not None and aero.get("file"):
                sub = self.xml.parent / (aero.get("file") + ("" if aero.get("file").endswith(
                    ".xml") else ".xml"))
                aero = read_xml(sub, "a JSBSim aerodynamics file")
        except JSBSimError:
            return out
        if aero is None:
            return out
        for ax in aero.findall("axis"):
            name = (ax.get("name") or "").upper()
            if name in out:
                out[name] += [f.get("name") for f in ax.findall("function")
                              if f.get("name") in self.catalog]
        return out

    def _pointmass_names(self):
        mb = self._tree.find("mass_balance")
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
        s("ic/lat-geod-deg", LATITUDE_DEG)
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
            self.run_ic()

    def run_ic(self):
        """``run_ic()``; an input no part of the model defines is created at 0 (and listed).

        Aircraft written for FlightGear read properties FlightGear provides
        (``/sim/model/pushback/...``, ``/controls/engines/...``) or that a
        file names with a typo; JSBSim alone raises on the first read of
        each. Each is created once at 0 (in the air, levers at rest) and
        recorded in :attr:`missing_inputs`; any other JSBSim error is a
        :class:`JSBSimError`.
        """
        self._guarded(self.fdm.run_ic)

    def run(self):
        """One time step (``run()``), missing inputs handled as by :meth:`run_ic`."""
        return self._guarded(self.fdm.run)

    def _guarded(self, call):
        for _ in range(_MAX_MISSING):
            try:
                return call()
            except Exception as e:  # JSBSim raises its own BaseError subclasses
                if self.fdm.get_delta_t() == 0.0:  # run_ic() stopped between its suspend
                    self.fdm.resume_integration()  # and resume of the integration
                m = _MISSING_RE.search(str(e))
                if m is None or m.group(1) in self.missing_inputs:
                    raise JSBSimError(f"{self.name}: JSBSim fails: "
                                      f"{' '.join(str(e).split())[:200]}") from None
                node = self.fdm.get_property_manager().get_node(m.group(1), True)
                if node is None:
                    raise JSBSimError(f"{self.name}: the model reads {m.group(1)}, which "
                                      "does not exist and cannot be created") from None
                node.set_double_value(0.0)
                self.missing_inputs.append(m.group(1))
        raise JSBSimError(f"{self.name}: the model reads more than {_MAX_MISSING} properties "
                          "that nothing defines (a FlightGear aircraft, not a JSBSim one): "
                          + ", ".join(self.missing_inputs[:5]) + ", ...")

    def positions(self):
        """Surface positions read back [rad]: delta_e, delta_a (differential), delta_r."""
        g = self.get
        if len(self.da_props) == 2:
            da = 0.5 * (g(self.da_props[0]) + self.da_sign * g(self.da_props[1]))
        else:
            da = g(self.da_props[0])
        return g(self.de_prop), da, g(self.dr_prop)

    def check_open_loop(self, V: float = 35.0):
        """Refuse an FCS that moves the surfaces with the state (an FCS in the loop).

        The model flies surface positions; an FCS that feeds back alpha, the
        rates or the accelerations (the f16's fly-by-wire) moves them while
        the commands stay put, so neither its derivatives nor a step of its
        command mean what they mean in the model. The positions at the
        present commands are read at states that differ in alpha, sideslip,
        each rate, and with the accelerations on; any change beyond 1e-6 rad
        is a :class:`JSBSimError` naming the surface and the state.
        """
        deg = math.degrees
        k = 2 * V / max(self.b, 1e-3)
        states = (("alpha 0 deg", dict(alpha=0.0, beta=0.0)),
                  ("alpha 10 deg", dict(alpha=math.radians(10), beta=0.0)),
                  ("sideslip 5 deg", dict(alpha=0.05, beta=math.radians(5))),
                  ("a roll rate", dict(alpha=0.05, beta=0.0, p=0.05 * k)),
                  ("a pitch rate", dict(alpha=0.05, beta=0.0, q=0.05 * k)),
                  ("a yaw rate", dict(alpha=0.05, beta=0.0, r=0.05 * k)),
                  ("the accelerations on (hold-down off)", dict(alpha=0.05, beta=0.0,
                                                                q=0.02 * k, hold=False)))
        ref = None
        for what, kw in states:
            kw.setdefault("hold", True)
            a, b = kw.pop("alpha"), kw.pop("beta")
            self.state(a, b, V=V, **kw)
            pos = np.array(self.positions())
            if ref is None:
                ref = pos
                continue
            moved = np.abs(pos - ref) > 1e-6
            if moved.any():
                j = int(np.argmax(moved))
                name = ("elevator", "aileron", "rudder")[j]
                raise JSBSimError(f"{self.name}: the flight control system moves the {name} "
                                  f"with the state ({deg(ref[j]):+.3f} deg at alpha 0 deg, "
                                  f"{deg(pos[j]):+.3f} deg at {what}, the commands unchanged): "
                                  f"an FCS in the loop, which the model (surface positions "
                                  f"flown directly) cannot represent")
        self.state(0.0, 0.0, V=V, hold=True)

    def _aileron_convention(self):
        """How the FCS signs the two ailerons, read from their response to the command.

        Most FCS give the right aileron the opposite sign of the left one
        (each position its own trailing-edge deflection): delta_a is then
        (left - right)/2. Some drive both with the sign of the command (each
        position the differential deflection): delta_a is their mean. One
        that stays put leaves the other. Returns a sentence for the notes.
        """
        if len(self.da_props) == 1:
            return f"{self.da_props[0]}"
        moves = []
        for c in (H_CMD, -H_CMD):
            self.command(da=c)
            self.state(0.0, 0.0, hold=True, V=35.0)
            moves.append([self.get(p) for p in self.da_props])
        self.command(da=0.0)
        self.state(0.0, 0.0, hold=True, V=35.0)
        dl, dr = (moves[0][i] - moves[1][i] for i in (0, 1))
        left, right = self.da_props
        if abs(dl) < 1e-9 and abs(dr) < 1e-9:
            return f"(left - right)/2 of {left}, {right}"  # refused by the probe: does not move
        if abs(dr) < 1e-9:
            self.da_props = (left,)
            return f"{left} (the right aileron does not follow the command)"
        if abs(dl) < 1e-9:
            self.da_props = (right,)
            return f"{right} (the left aileron does not follow the command)"
        if dl * dr > 0:
            self.da_sign = 1.0
            return (f"(left + right)/2 of {left}, {right}: this FCS gives both ailerons the "
                    "sign of the command")
        return f"(left - right)/2 of {left}, {right}"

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
