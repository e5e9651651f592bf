"""Published data: aircraft whose modes are published, compared mode by mode.

The aircraft files in ``spiralctl/data/published/`` carry the data of an
aircraft as a source tabulates it (mass, inertias, geometry, every
derivative, each key with the table it comes from), and
``published_modes.toml`` carries that source's modes at the same flight
condition. :func:`compare` trims spiralctl at that condition, linearises it
exactly (:func:`spiralctl.analysis.modes.mode_table`) and sets the two side by side:
natural frequency and damping of each oscillatory mode, the root of each
real one, with the relative gaps of the eigenvalues' real and imaginary
parts. The speed-free model gives all five classical modes; the
constant-speed model of the paper all but the phugoid.

The bundled cases:

* the Navion, NASA CR-96008 (Teper, 1969), Section X: level flight at sea
  level, 176 ft/s;
* the NT-33A, NASA CR-2144 (Heffley and Jewell, 1972), Section II, flight
  condition 1: power approach at sea level, 228 ft/s, with a product of
  inertia and stability-axis derivatives.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources

from ..errors import InputError
from .aircraft_file import Aircraft, load_aircraft

__all__ = ["PublishedMode", "PublishedCase", "cases", "compare", "MODE_NAMES"]

#: The modes a case may give (spiralctl's names of the wings-level modes).
MODE_NAMES = ("short period", "phugoid", "roll subsidence", "spiral", "Dutch roll")


@dataclass(frozen=True)
class PublishedMode:
    """One published mode: ``wn`` [rad/s] and ``zeta`` of a pair, or ``inv_T``
    [1/s] of a real root (positive: a convergence, root -inv_T)."""

    name: str
    wn: float | None = None
    zeta: float | None = None
    inv_T: float | None = None
    note: str = ""

    @property
    def oscillatory(self) -> bool:
        return self.wn is not None

    @property
    def eigenvalue(self) -> complex:
        """The root (of a pair, the one with positive imaginary part) [1/s]."""
        if self.oscillatory:
            return complex(-self.zeta * self.wn, self.wn * math.sqrt(1 - self.zeta ** 2))
        return complex(-self.inv_T, 0.0)


@dataclass(frozen=True)
class PublishedCase:
    """An aircraft file, the source's flight condition [m/s, rad] and its modes."""

    aircraft: Aircraft
    file: str
    source: str
    V: float
    phi: float
    gamma: float
    modes: tuple


def _folder():
    return resources.files("spiralctl.data") / "published"


def _number(v, key):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"published_modes.toml: {key} must be a finite number, got {v!r}")
    return float(v)


def cases() -> list[PublishedCase]:
    """The bundled cases of ``published_modes.toml``, with their aircraft loaded."""
    from .aircraft_file import parse_quantity

    def fail(key, reason):
        raise InputError(f"published_modes.toml: {key}: {reason}")

    from .. import validate
    from ..io.read import read_text

    doc = tomllib.loads(read_text(_folder() / "published_modes.toml",
                                  limit=int(validate.limit("file_bytes")),
                                  what="a data file of spiralctl"))
    out = []
    for i, c in enumerate(doc.get("case", [])):
        where = f"case {i + 1}"
        with resources.as_file(_folder() / c["aircraft"]) as path:
            ac = load_aircraft(path)
        modes = []
        for m in c.get("mode", []):
            if m.get("name") not in MODE_NAMES:
                fail(f"{where}.mode", f"unknown mode {m.get('name')!r}")
            if "wn" in m:
                pm = PublishedMode(m["name"], wn=_number(m["wn"], "wn"),
                                   zeta=_number(m["zeta"], "zeta"), note=m.get("note", ""))
                if not (pm.wn > 0 and 0 <= pm.zeta < 1):
                    fail(f"{where}.{m['name']}", "needs wn > 0 and 0 <= zeta < 1")
            else:
                pm = PublishedMode(m["name"], inv_T=_number(m["inv_T"], "inv_T"),
                                   note=m.get("note", ""))
            modes.append(pm)
        out.append(PublishedCase(
            aircraft=ac, file=c["aircraft"], source=c["source"],
            V=parse_quantity(c["V"], "[length]/[time]", f"{where}.V", fail),
            phi=parse_quantity(c["phi"], "angle", f"{where}.phi", fail),
            gamma=parse_quantity(c["gamma"], "angle", f"{where}.gamma", fail),
            modes=tuple(modes)))
    return out


def _gap(a: float, b: float) -> float:
    """Relative gap |a - b| / |b| (b the published value)."""
    return abs(a - b) / abs(b) if b else abs(a - b)


def compare(case: PublishedCase) -> list[dict]:
    """spiralctl's modes against the published ones, one dict per published mode.

    Each dict has ``mode``, ``published`` (the root [1/s]), ``wn``/``zeta``
    or ``inv_T`` published, and for each model (``speed-free``,
    ``constant-speed``) the root, the same quantities and the relative gaps
    (``gap_re``, ``gap_im`` of the root's parts; ``gap_wn``, ``gap_zeta`` or
    ``gap_inv_T``); a model without the mode (the phugoid at constant speed)
    gives None.
    """
    from ..analysis.modes import mode_table
    from ..model.trim import trim

    turn = trim(case.aircraft, case.V, case.phi, case.gamma)
    tables = {m: mode_table(turn, model=m) for m in ("speed-free", "constant-speed")}
    rows = []
    for pm in case.modes:
        row = {"mode": pm.name, "published": pm.eigenvalue, "wn": pm.wn, "zeta": pm.zeta,
               "inv_T": pm.inv_T, "note": pm.note}
        lam0 = pm.eigenvalue
        for model, mt in tables.items():
            try:
                m = mt[pm.name]
            except KeyError:
                row[model] = None
                continue
            lam = m.eigenvalue
            r = {"eigenvalue": lam, "gap_re": _gap(lam.real, lam0.real),
                 "gap_im": _gap(lam.imag, lam0.imag) if pm.oscillatory else None}
            if pm.oscillatory:
                r.update(wn=m.wn, zeta=m.zeta, gap_wn=_gap(m.wn, pm.wn),
                         gap_zeta=_gap(m.zeta, pm.zeta))
            else:
                r.update(inv_T=-lam.real, gap_inv_T=_gap(-lam.real, pm.inv_T))
            row[model] = r
        rows.append(row)
    return rows
