"""The installed JSBSim aircraft ranked by their susceptibility to the spiral dive.

:func:`fleet` takes each aircraft of a list (default: every aircraft of
:func:`spiralctl.jsbsim.importer.bundled_aircraft`) through the same steps:

1. The 1-g stall speed. The aircraft is probed once at :data:`PROBE_V`
   (:func:`spiralctl.jsbsim.importer.import_jsbsim`); the largest
   pitch-trimmed lift coefficient of the probe, CL_max (the lift at the
   elevator that trims Cm = 0, as :func:`spiralctl.jsbsim.importer.one_g_alpha`
   forms it), gives V_s = sqrt(2 m g / (rho S CL_max)). Where the probe
   speed is below the stall, the importer's refusal names the stall speed
   and the probe is taken again above it; where it is too fast for the
   probe (a light glider), it is taken again at :data:`SLOW_PROBES`.
2. At each speed factor (default 1.3 and 1.6 times V_s) the aircraft is
   imported again, its fits through JSBSim's values and alpha-slopes at
   JSBSim's free gliding turn at that speed and :data:`HQ_PHI` of bank
   (as ``spiralctl crosscheck`` imports it; where JSBSim does not trim
   there, without the match, and the row says so).
3. On that file: the handling-qualities levels of the lateral modes
   (:func:`spiralctl.analysis.hq.assess`) at the gliding turn V, :data:`HQ_PHI`,
   :data:`HQ_GAMMA`; the elevator-only recovery map over the bank grid
   ``phi`` at the flight-path angles ``gammas`` and its boundary
   (:func:`spiralctl.maps.recovery.map_boundary`: the smallest bank of a
   non-recovery cell); the recovery law (:func:`spiralctl.law.law.design`,
   designed at the aircraft's own speed) flown from every cell of that map
   (:func:`spiralctl.law.law.law_map`), and from its worst cell (the largest
   height lost) with a reaction delay (:func:`spiralctl.law.law.delayed_cells`,
   the trim controls held until the law engages); the cross-check's largest
   relative mode gap against JSBSim's constant-speed linearisation
   (:func:`spiralctl.jsbsim.crosscheck.crosscheck`).
   The maps and the law are flown on the constant-speed model and, where
   the file has a drag model, on the speed-free model; the delayed flight
   runs on the constant-speed model only (the delayed maps have no
   speed-free model).
4. An aircraft the importer refuses is one row holding the refusal's
   one-line message.

The rows are ranked by the boundary bank at gamma0 = -10 deg (constant
speed), smallest first: the aircraft whose elevator step fails from
the shallowest bank is the most susceptible. Rows without a boundary on
the map follow: every cell flown was recovered by the pull, up to the
largest bank that trims (its ``reach``; beyond it no cell trims or the
flight failed numerically), the largest reach first; then the refused.

Everything runs in process, or with ``scheduler`` each aircraft is one task
on that Dask cluster (:mod:`spiralctl.sweep.cluster`; the rows are the
same, the order of completion aside). With ``out_dir`` each
aircraft's rows are written to ``<out_dir>/<name>.json`` atomically
(temporary file and rename) as soon as they are computed; with ``resume``
a file that parses, names the aircraft, holds the expected keys and was
computed with the same settings is reused instead of recomputed.
SI and radians inside; :meth:`FleetResult.to_dict` is in degrees and metres, and
:meth:`FleetResult.to_text` and :meth:`FleetResult.columns` are the table and the CSV
of ``spiralctl fleet``.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, SpiralctlError

__all__ = ["FleetResult", "fleet", "stall_speed", "aircraft_rows", "ROW_KEYS", "rank_key",
           "boundary_at", "reach_at", "load_done"]

#: Speed of the first probe, the one the stall speed is computed from [m/s].
PROBE_V = 35.0
#: Slower probes [m/s] of an aircraft too light for the first (its 1-g lift below the probe).
SLOW_PROBES = (20.0, 12.0, 8.0)
#: Bank [rad] and flight-path angle [rad] of the turn of the handling qualities,
#: of the import's match and of the cross-check (its glide angle is JSBSim's own).
HQ_PHI = math.radians(30.0)
HQ_GAMMA = math.radians(-5.0)
#: Speed factors on the 1-g stall speed.
SPEED_FACTORS = (1.3, 1.6)
#: Flight-path angles of the maps [rad]; the ranking's is RANK_GAMMA.
GAMMAS = tuple(math.radians(g) for g in (-5.0, -10.0, -20.0))
RANK_GAMMA = math.radians(-10.0)
#: Bank grid of the maps: start, stop, step [rad].
PHI_GRID = (0.0, math.radians(70.0), math.radians(2.0))
#: Reaction delay of the delayed law [s].
TAU = 2.0
#: Elevator step of the cross-check [rad] and its horizon [s].
CROSSCHECK_STEP = math.radians(-3.0)
CROSSCHECK_T = 10.0
#: The keys every row of an imported aircraft holds (a refused one: aircraft, refused).
ROW_KEYS = ("aircraft", "refused", "speed_factor", "V", "V_stall", "import_note", "hq",
            "models", "crosscheck")
MODELS = ("constant-speed", "speed-free")
#: Classes of a map cell that was not flown to a verdict.
UNFLOWN = ("trim_infeasible", "numerical_fault")
#: Version of the per-aircraft files' layout (a file of another is recomputed).
FILE_FORMAT = 2


@dataclass
class FleetResult:
    """The ranked rows of :func:`fleet`.

    Attributes
    ----------
    rows : list of dict
        One per aircraft and speed (one per refused aircraft), ranked by
        :func:`rank_key`; SI and radians.
    settings : dict
        The grid and conditions the rows were computed with (SI, radians).
    seconds : float
        Wall time [s].
    reused : list of str
        Aircraft whose rows were read back from ``out_dir`` (``resume``).
    """

    rows: list
    settings: dict
    seconds: float = 0.0
    reused: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready: angles in degrees (``_deg``), speeds in m/s, heights in m."""
        return {"settings": _settings_deg(self.settings), "time_s": self.seconds,
                "reused": list(self.reused),
                "rows": [row_to_deg(r) for r in self.rows]}

    def flat_rows(self) -> list:
        """One flat dict per row, in rank order (degrees, metres; None where not
        computed, '' where no note): the rows of :meth:`to_text` and :meth:`columns`."""
        return [_flat(r) for r in self.to_dict()["rows"]]

    def columns(self) -> dict:
        """The flat rows as named columns for a CSV: numbers (NaN where None) where every
        value is a number or None, else text ('' where None)."""
        flat = self.flat_rows()
        cols = {}
        for k in flat[0]:
            vals = [f[k] for f in flat]
            if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
                   for v in vals):
                cols[k] = np.array([math.nan if v is None else float(v) for v in vals])
            else:
                cols[k] = ["" if v is None else str(v) for v in vals]
        return cols

    def to_text(self) -> str:
        """The ranked table, its legend and the notes: the text of ``spiralctl fleet``."""
        return _table_text(self, self.flat_rows())


def _deg(x):
    """[rad] -> [deg], rounded off the grid arithmetic's last bits."""
    return round(math.degrees(x), 9)


def _settings_deg(s):
    d = _deg
    return {"speed_factors": list(s["speed_factors"]),
            "phi_grid_deg": [d(x) for x in s["phi_grid"]],
            "gammas_deg": [d(x) for x in s["gammas"]],
            "rank_gamma_deg": d(s["rank_gamma"]),
            "hq_phi_deg": d(s["hq_phi"]), "hq_gamma_deg": d(s["hq_gamma"]),
            "tau_s": s["tau"], "crosscheck": s["crosscheck"],
            "crosscheck_step_deg": d(s["crosscheck_step"]), "crosscheck_T_s": s["crosscheck_T"],
            "altitude_m": s["altitude"], "T_s": s["T"], "probe_V_m_s": s["probe_V"]}


def row_to_deg(r: dict) -> dict:
    """One row in degrees and metres (the layout of :meth:`FleetResult.to_dict`)."""
    d = _deg
    out = {"aircraft": r["aircraft"], "refused": r["refused"]}
    if r["refused"] is not None:
        return out
    out.update({"speed_factor": r["speed_factor"], "V_m_s": r["V"], "V_stall_m_s": r["V_stall"],
                "import_note": r["import_note"], "hq": r["hq"], "crosscheck": r["crosscheck"]})
    models = {}
    for name, m in r["models"].items():
        if "not_run" in m:
            models[name] = dict(m)
            continue
        mm = {"boundary_deg": {f"{d(g):g}": (None if b is None else d(b))
                               for g, b in zip(m["gammas"], m["boundary"])},
              "reach_deg": {f"{d(g):g}": (None if b is None else d(b))
                            for g, b in zip(m["gammas"], m["reach"])},
              "map_cells": m["map_cells"], "map_counts": m["map_counts"], "law": m["law"]}
        if isinstance(m["law"], dict) and "worst_cell" in m["law"]:
            law = dict(m["law"])
            wc = law.pop("worst_cell")
            law["worst_cell_deg"] = None if wc is None else [d(wc[0]), d(wc[1])]
            mm["law"] = law
        mm["delay"] = m["delay"]
        models[name] = mm
    out["models"] = models
    return out


def _settings(speed_factors, phi, gammas, tau, crosscheck, altitude, T):
    return {"speed_factors": [float(k) for k in speed_factors],
            "phi_grid": [float(x) for x in phi], "gammas": [float(g) for g in gammas],
            "rank_gamma": RANK_GAMMA, "hq_phi": HQ_PHI, "hq_gamma": HQ_GAMMA, "tau": float(tau),
            "crosscheck": bool(crosscheck), "crosscheck_step": CROSSCHECK_STEP,
            "crosscheck_T": CROSSCHECK_T, "altitude": float(altitude), "T": float(T),
            "probe_V": PROBE_V}


def _one_line(e: BaseException) -> str:
    text = str(e).strip() or type(e).__name__
    text = " ".join(text.split())
    return text if isinstance(e, SpiralctlError) else f"{type(e).__name__}: {text}"


def _quiet_import(name, V, altitude, match_turn=None):
    from .importer import import_jsbsim, loader_knows_new_terms

    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = import_jsbsim(name, None, V=V, altitude=altitude, new_terms=loader_knows_new_terms(),
                          match_turn=match_turn)
    return r, len(w)


def stall_speed(pr) -> float:
    """1-g stall speed [m/s] of a probe: sqrt(2 m g / (rho S CL_max)), CL_max the
    largest pitch-trimmed lift coefficient on the probe's alpha grid."""
    CL, Cm = pr.static["CL"], pr.static["Cm"]
    CLt = CL + pr.derivs["CLde"] * (-Cm / pr.derivs["Cmde"])
    top = float(np.nanmax(CLt))
    if not top > 0:
        raise InputError(f"{pr.aircraft}: the probe's largest pitch-trimmed lift coefficient "
                         f"is {top:.3g}: no stall speed")
    return math.sqrt(2 * pr.mass["m"] * pr.g / (pr.rho * pr.geometry["S"] * top))


_BELOW = re.compile(r"1-g stall speed about (\d+(?:\.\d+)?) m/s")


def _probe_stall(name, altitude):
    """(V_s [m/s], the probe's speed [m/s]); raises the importer's refusal.

    Probed at :data:`PROBE_V`; below the stall, again at 1.3 times the stall
    speed the refusal names; too fast for the probe (a light glider), again
    at each of :data:`SLOW_PROBES` until one imports (the first refusal is
    raised if none does)."""
    try:
        r, _n = _quiet_import(name, PROBE_V, altitude)
    except InputError as e:
        m = _BELOW.search(str(e))
        if m:
            r, _n = _quiet_import(name, 1.3 * float(m.group(1)), altitude)
        elif "too fast for the probe" in str(e):
            for v in SLOW_PROBES:
                try:
                    r, _n = _quiet_import(name, v, altitude)
                    break
                except InputError as e2:
                    m = _BELOW.search(str(e2))
                    if m:
                        r, _n = _quiet_import(name, 1.3 * float(m.group(1)), altitude)
                        break
            else:
                raise e from None
        else:
            raise
    return stall_speed(r.probe), r.probe.V


def _hq(turn):
    from ..analysis import hq

    a = hq.assess(turn)

    def val(j):
        v = j.value
        return None if v is None or math.isnan(v) else (math.inf if math.isinf(v) else v)
    return {"roll_level": a["roll_tau"].level, "roll_tau_s": val(a["roll_tau"]),
            "spiral_level": a["spiral_t2"].level, "spiral_t2_s": val(a["spiral_t2"]),
            "dutch_roll_level": a.dutch_roll_level, "dr_zeta": val(a["dr_zeta"]),
            "dr_wn": val(a["dr_wn"]), "worst_level": a.level, "class": a.cls,
            "category": a.category}


def _law_for(ac, V):
    """The law designed at the Fig. 4 case's bank and glide angle at V, else at
    30 deg, -10 deg; (law, the design turn's (phi, gamma) [rad])."""
    from ..errors import TrimError
    from ..law import law as lawmod
    from ..law.design_point import DESIGN_POINT
    from ..model.trim import trim

    for phi, gam in ((DESIGN_POINT[1], DESIGN_POINT[2]), (math.radians(30), math.radians(-10))):
        try:
            return lawmod.design(ac, trim(ac, V, phi, gam)), (phi, gam)
        except TrimError:
            continue
    raise TrimError(f"the law's design turns (40 deg, -11.5 deg and 30 deg, -10 deg) do not "
                    f"trim at V = {V:.1f} m/s")


def _model_block(ac, V, phi, gammas, model, tau, T):
    from ..law import law as lawmod
    from ..maps.recovery import map_boundary, recovery_map

    kw = {} if model == "constant-speed" else {"model": model}
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tab = recovery_map(ac, np.array([V]), np.asarray(phi), np.asarray(gammas), T=T, **kw)
    g, b = map_boundary(tab, V)
    bmap = {float(x): (None if math.isnan(y) else float(y)) for x, y in zip(g, b)}
    out["gammas"] = [float(x) for x in gammas]
    out["boundary"] = [bmap.get(float(x)) for x in gammas]
    # The largest bank classified at each gamma (trimmed and flown): where the boundary
    # is None, the map holds no non-recovery cell up to that bank (beyond it, none trims).
    flown = ~np.isin(tab.classification, UNFLOWN)
    reach = []
    for x in gammas:
        sel = flown & (np.abs(tab.gamma - x) < 1e-12)
        reach.append(float(np.max(np.abs(tab.phi[sel]))) if sel.any() else None)
    out["reach"] = reach
    out["map_cells"] = len(tab)
    out["map_counts"] = {k: v for k, v in tab.counts().items() if v}
    try:
        law, (dphi, dgam) = _law_for(ac, V)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lm = lawmod.law_map(law, ac, np.array([V]), np.asarray(phi), np.asarray(gammas),
                                T=T, **kw)
        cls = lm.cells.classification
        trimmable = cls != "trim_infeasible"
        rec = cls == "recovered"
        hl = np.where(rec, lm.cells.height_lost, np.nan)
        worst = int(np.nanargmax(hl)) if rec.any() else None
        out["law"] = {"design_phi_deg": math.degrees(dphi), "design_gamma_deg": math.degrees(dgam),
                      "trimmable": int(trimmable.sum()), "recovered": int(rec.sum()),
                      "recovers_all": bool(trimmable.any() and np.all(rec[trimmable])),
                      "counts": {k: v for k, v in lm.counts().items() if v},
                      "worst_height_lost_m": None if worst is None else float(hl[worst]),
                      "worst_cell": None if worst is None else
                      [float(lm.cells.phi[worst]), float(lm.cells.gamma[worst])]}
    except Exception as e:  # noqa: BLE001 - reported in the row, never a traceback
        out["law"] = {"error": _one_line(e)}
        out["delay"] = {"not_run": "no law"}
        return out
    if model != "constant-speed":
        out["delay"] = {"not_run": "the delayed maps fly the constant-speed model only"}
    elif worst is None:
        out["delay"] = {"not_run": "the law recovers no cell of the map"}
    else:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                dm = lawmod.delayed_cells(law, ac, V, lm.cells.phi[worst], lm.cells.gamma[worst],
                                          tau, 0.0, T=T)
            c = str(dm.cells.classification[0])
            h = float(dm.cells.height_lost[0])
            out["delay"] = {"tau_s": tau, "class": c,
                            "height_lost_m": h if math.isfinite(h) else None,
                            "reason": str(dm.cells.reason[0])}
        except Exception as e:  # noqa: BLE001
            out["delay"] = {"error": _one_line(e)}
    return out


def _crosscheck_gap(ac, name, V, altitude):
    from .crosscheck import crosscheck, mode_gaps

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = crosscheck(ac, name, V, HQ_PHI, None, CROSSCHECK_STEP, CROSSCHECK_T,
                       altitude=altitude)
    gaps = {a.name: max(gre, gim or 0.0) for a, b, gre, gim in
            mode_gaps(c.modes_jsbsim, c.modes_spiralctl) if b is not None}
    worst = max(gaps, key=gaps.get)
    return {"worst_mode": worst, "worst_gap": gaps[worst], "gaps": gaps,
            "gamma_jsbsim_deg": math.degrees(c.jsbsim_trim.gamma)}


def aircraft_rows(name: str, settings: dict) -> list:
    """The rows of one aircraft (:data:`ROW_KEYS`), or one row with its refusal."""
    from ..aircraft.aircraft_file import parse_aircraft
    from ..model.trim import trim

    alt = settings["altitude"]
    try:
        Vs, _pv = _probe_stall(name, alt)
    except Exception as e:  # noqa: BLE001 - the refusal is the row
        return [{"aircraft": name, "refused": _one_line(e)}]
    rows = []
    phi = np.asarray(settings["phi_grid"])
    for k in settings["speed_factors"]:
        V = round(k * Vs, 1)
        row = {"aircraft": name, "refused": None, "speed_factor": k, "V": V, "V_stall": Vs,
               "import_note": None, "hq": None, "models": {}, "crosscheck": None}
        try:
            try:
                r, nw = _quiet_import(name, V, alt, match_turn=(settings["hq_phi"], None))
                row["import_note"] = (f"fits through JSBSim at its free glide at "
                                      f"{math.degrees(settings['hq_phi']):g} deg of bank; "
                                      f"{nw} import warning(s)")
            except SpiralctlError as e:
                r, nw = _quiet_import(name, V, alt)
                row["import_note"] = (f"not matched at the turn ({_one_line(e)}); "
                                      f"{nw} import warning(s)")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ac = parse_aircraft(r.text, f"<{name} imported at {V:g} m/s>")
        except Exception as e:  # noqa: BLE001
            rows.append({"aircraft": name, "refused": f"at {k:g} V_s = {V:g} m/s: "
                         + _one_line(e)})
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                row["hq"] = _hq(trim(ac, V, settings["hq_phi"], settings["hq_gamma"]))
        except Exception as e:  # noqa: BLE001
            row["hq"] = {"error": _one_line(e)}
        for model in MODELS:
            if model == "speed-free" and ac.drag is None:
                row["models"][model] = {"not_run": "the file has no drag model"}
                continue
            try:
                row["models"][model] = _model_block(ac, V, phi, settings["gammas"], model,
                                                    settings["tau"], settings["T"])
            except Exception as e:  # noqa: BLE001
                row["models"][model] = {"not_run": "failed: " + _one_line(e)}
        if settings["crosscheck"]:
            try:
                row["crosscheck"] = _crosscheck_gap(ac, name, V, alt)
            except Exception as e:  # noqa: BLE001
                row["crosscheck"] = {"error": _one_line(e)}
        else:
            row["crosscheck"] = {"not_run": "crosscheck off"}
        rows.append(row)
    return rows


def boundary_at(row: dict, gamma: float = RANK_GAMMA, model: str = "constant-speed"):
    """The row's boundary bank [rad] at `gamma` (None: none on the map, or not computed)."""
    m = (row.get("models") or {}).get(model) or {}
    for g, b in zip(m.get("gammas", ()), m.get("boundary", ())):
        if abs(g - gamma) < 1e-9:
            return b
    return None


def reach_at(row: dict, gamma: float = RANK_GAMMA, model: str = "constant-speed"):
    """The largest bank [rad] of a cell flown to a verdict at `gamma` (None: none)."""
    m = (row.get("models") or {}).get(model) or {}
    for g, b in zip(m.get("gammas", ()), m.get("reach", ())):
        if abs(g - gamma) < 1e-9:
            return b
    return None


def rank_key(row: dict):
    """Smallest boundary bank at gamma0 = -10 deg first; then the rows without a
    boundary on the map (no non-recovery cell up to the largest bank flown, beyond
    which no cell trims), the largest such bank first; then rows whose map failed;
    then the refused."""
    if row["refused"] is not None:
        return (3, 0.0, row["aircraft"], 0.0)
    m = row["models"].get("constant-speed", {})
    b = boundary_at(row)
    if b is not None:
        return (0, b, row["aircraft"], row["speed_factor"])
    if "boundary" in m:
        r = reach_at(row)
        return (1, -(r if r is not None else -1.0), row["aircraft"], row["speed_factor"])
    return (2, 0.0, row["aircraft"], row["speed_factor"])


def _valid(doc, name, settings) -> bool:
    if not isinstance(doc, dict) or doc.get("aircraft") != name:
        return False
    if doc.get("format") != FILE_FORMAT:
        return False
    if doc.get("settings") != json.loads(json.dumps(settings)):
        return False
    rows = doc.get("rows")
    if not isinstance(rows, list) or not rows:
        return False
    for r in rows:
        if not isinstance(r, dict) or r.get("aircraft") != name or "refused" not in r:
            return False
        if r["refused"] is None and not all(k in r for k in ROW_KEYS):
            return False
        if r["refused"] is None and not isinstance(r["models"], dict):
            return False
    return True


def load_done(path, name, settings):
    """The rows of a per-aircraft file if it parses, names `name`, holds the keys and
    was computed with `settings`; else None."""
    from ..io.read import CAPS, load_json, read_bytes

    try:
        doc = load_json(read_bytes(path, limit=CAPS["fleet"], what="a fleet result file",
                                   follow=False), what="fleet result file", where=path)
    except SpiralctlError:  # missing, not a regular file, too large, not JSON: computed again
        return None
    return doc["rows"] if _valid(doc, name, settings) else None


def _json_safe(v):
    if isinstance(v, dict):
        return {str(k): _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else (None if math.isnan(v) else
                                           ("inf" if v > 0 else "-inf"))
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _write_atomic(path: Path, doc: dict):
    from ..io.output import write_atomic

    write_atomic(path, json.dumps(doc, indent=1, allow_nan=False), "--out")


def _cluster_rows(name, settings):
    """:func:`aircraft_rows` on a Dask worker (one kernel thread: the cluster's
    parallelism is its workers)."""
    from ..maps import kernel

    kernel.set_threads(1)
    return aircraft_rows(name, settings)


def _on_cluster(names, settings, scheduler, connect_timeout, finish):
    """Each aircraft of `names` as one task on the Dask cluster of `scheduler`;
    ``finish(name, rows)`` as each completes."""
    from ..sweep.cluster import close, connect, lost_cluster, lost_error

    client = connect(scheduler, connect_timeout)
    try:
        from distributed import as_completed

        tag = f"{os.getpid()}-{time.monotonic_ns()}"
        futs = {client.submit(_cluster_rows, name, settings, key=f"spiralctl-fleet-{tag}-{i}",
                              pure=False, retries=1): name for i, name in enumerate(names)}
        try:
            for f in as_completed(list(futs), loop=client.loop):
                finish(futs[f], f.result())
        except Exception as e:  # noqa: BLE001 - a lost cluster raises many kinds
            if not lost_cluster(e):
                raise
            raise lost_error(scheduler, "the fleet", e) from None
    finally:
        close(client)


def _writable_folder(out_dir: Path) -> Path:
    """`out_dir`, created if need be, once a file could be made in it (or InputError)."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out_dir, prefix=".probe.", delete=True)
        probe.close()
    except OSError as e:
        raise InputError(f"cannot write in {out_dir} ({e.strerror or type(e).__name__})") \
            from None
    return out_dir


def fleet(names=None, *, speed_factors=SPEED_FACTORS, phi=None, gammas=GAMMAS, tau: float = TAU,
          crosscheck: bool = True, altitude: float = 1000.0, T: float = 20.0, out_dir=None,
          resume: bool = False, progress=None, scheduler: str | None = None,
          connect_timeout: float = 10.0) -> FleetResult:
    """Rank JSBSim aircraft by the spiral dive (module docstring).

    Parameters
    ----------
    names : list of str, optional
        JSBSim aircraft; default every bundled one. An unknown name raises
        :class:`InputError` before any work.
    speed_factors : sequence of float
        Speeds as multiples of the 1-g stall speed.
    phi : array_like, optional
        Bank grid of the maps [rad] (default 0..70 deg by 2 deg).
    gammas : sequence of float
        Flight-path angles of the maps [rad]; must hold -10 deg (the ranking's).
    tau : float
        Reaction delay of the delayed law [s].
    crosscheck : bool
        Cross-check each aircraft and speed against JSBSim.
    altitude : float
        Probe and cross-check altitude [m].
    T : float
        Horizon of the maps' flights [s].
    out_dir : str or Path, optional
        Write ``<name>.json`` per aircraft there (atomically).
    resume : bool
        Reuse the valid files of `out_dir` (:func:`load_done`).
    progress : callable, optional
        Called as ``progress(name, rows, reused)`` after each aircraft.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler: each aircraft not reused is
        a task on its cluster (its workers need spiralctl and JSBSim); its
        file is written as its task completes. A cluster that cannot be
        reached, or is lost, raises :class:`InputError` (the files already
        written stay, for ``resume``).
    connect_timeout : float
        Seconds to wait for the scheduler.

    Returns
    -------
    FleetResult
    """
    from ..maps.recovery import grid
    from .importer import bundled_aircraft

    from ..validate import flag, positive, real, reals

    if names is not None and (not isinstance(names, (list, tuple))
                              or not all(isinstance(n, str) for n in names)):
        raise InputError(f"names must be a list of JSBSim aircraft names or None, got "
                         f"{names!r}"[:200])
    reals(speed_factors, "speed_factors", lo=0.0, lo_open=True, ndim=1)
    reals(gammas, "gammas", lo=-math.pi / 2, hi=0.0, lo_open=True, ndim=1, unit="rad")
    if phi is not None:
        reals(phi, "phi", lo=-math.pi / 2, hi=math.pi / 2, lo_open=True, hi_open=True,
                    ndim=1, unit="rad")
    tau = real(tau, "tau", lo=0.0, unit="s")
    altitude = real(altitude, "altitude", unit="m")
    T = positive(T, "horizon T", unit="s")
    flag(crosscheck, "crosscheck"), flag(resume, "resume")
    if out_dir is not None and (not isinstance(out_dir, (str, os.PathLike))
                                or "\0" in str(out_dir)):
        raise InputError(f"out_dir must be a folder (a str or a Path) or None, got "
                         f"{out_dir!r}"[:200])
    if progress is not None and not callable(progress):
        raise InputError(f"progress must be a function or None, got {type(progress).__name__}")
    t0 = time.perf_counter()
    known = bundled_aircraft()
    names = list(known) if names is None else list(names)
    bad = [n for n in names if n not in known]
    if bad:
        raise InputError(f"unknown JSBSim aircraft {', '.join(map(repr, bad))} (installed: "
                         f"{', '.join(known)})")
    if not names:
        raise InputError("no aircraft to rank")
    if not any(abs(g - RANK_GAMMA) < 1e-9 for g in gammas):
        raise InputError("the maps' flight-path angles must include -10 deg (the ranking's)")
    phi = grid(*PHI_GRID) if phi is None else np.asarray(phi, float)
    settings = _settings(speed_factors, phi, gammas, tau, crosscheck, altitude, T)
    if resume and out_dir is None:
        raise InputError("resume needs an output directory")
    out_dir = None if out_dir is None else _writable_folder(Path(out_dir))
    rows, reused, todo = [], [], []
    for name in names:
        path = None if out_dir is None else out_dir / f"{name}.json"
        done = load_done(path, name, settings) if (resume and path is not None) else None
        if done is not None:
            rows.extend(done)
            reused.append(name)
            if progress is not None:
                progress(name, done, True)
        else:
            todo.append(name)

    def finish(name, got):
        got = _json_safe(got)
        if out_dir is not None:
            _write_atomic(out_dir / f"{name}.json", {"aircraft": name, "format": FILE_FORMAT,
                                                     "settings": _json_safe(settings),
                                                     "rows": got})
        rows.extend(got)
        if progress is not None:
            progress(name, got, False)

    if scheduler is None:
        if todo:
            # (on a fresh installation every entry of the kernel then compiles at
            # once while the first aircraft is probed, not one by one as needed)
            from ..maps import kernel

            kernel.prefetch(kernel.ALL_ENTRIES)
        for name in todo:
            finish(name, aircraft_rows(name, settings))
    elif todo:
        _on_cluster(todo, settings, scheduler, connect_timeout, finish)
    rows.sort(key=rank_key)
    return FleetResult(rows=rows, settings=settings, seconds=time.perf_counter() - t0,
                       reused=reused)


# -- the table of ``spiralctl fleet`` ---------------------------------------------

def _flat(r):
    """One row of the table and the CSV (a row of :meth:`FleetResult.to_dict`: degrees,
    metres; None where not computed)."""
    out = {"aircraft": r["aircraft"], "refused": r["refused"] or ""}
    cs = (r.get("models") or {}).get("constant-speed", {})
    sf = (r.get("models") or {}).get("speed-free", {})
    hq = r.get("hq") or {}
    out.update({"speed_factor": r.get("speed_factor"), "V_m_s": r.get("V_m_s"),
                "V_stall_m_s": r.get("V_stall_m_s"),
                "hq_roll_level": hq.get("roll_level"), "hq_spiral_level": hq.get("spiral_level"),
                "hq_dutch_roll_level": hq.get("dutch_roll_level"),
                "hq_error": hq.get("error") or ""})
    for tag, m in (("cs", cs), ("sf", sf)):
        bd, rd = m.get("boundary_deg", {}), m.get("reach_deg", {})
        for g in ("-5", "-10", "-20"):
            out[f"{tag}_boundary_{g}_deg"] = bd.get(g)
        for g in ("-5", "-10", "-20"):
            out[f"{tag}_reach_{g}_deg"] = rd.get(g)
        law = m.get("law", {}) if isinstance(m.get("law"), dict) else {}
        out[f"{tag}_law_recovers_all"] = law.get("recovers_all")
        out[f"{tag}_law_worst_height_lost_m"] = law.get("worst_height_lost_m")
        out[f"{tag}_run"] = bool(m) and "not_run" not in m
        out[f"{tag}_note"] = m.get("not_run") or law.get("error") or ""
    dl = cs.get("delay", {})
    out["cs_delay_height_lost_m"] = dl.get("height_lost_m")
    out["cs_delay_class"] = dl.get("class") or dl.get("not_run") or dl.get("error") or ""
    xc = r.get("crosscheck") or {}
    out["crosscheck_worst_gap_pct"] = (None if xc.get("worst_gap") is None
                                       else 100 * xc["worst_gap"])
    out["crosscheck_worst_mode"] = xc.get("worst_mode") or ""
    out["crosscheck_error"] = xc.get("error") or xc.get("not_run") or ""
    return out


def _bound_text(f, tag, g):
    """The boundary [deg], or '>R' (none up to the largest bank flown, R), or '-'."""
    b, r = f[f"{tag}_boundary_{g}_deg"], f[f"{tag}_reach_{g}_deg"]
    if b is not None:
        return f"{b:.0f}"
    return "-" if r is None else f">{r:.0f}"


def _yn(v):
    return "-" if v is None else ("yes" if v else "NO")


def _m(v, fmt=".0f"):
    return "-" if v is None else format(v, fmt)


def _table_text(res, flat):
    """The text of :meth:`FleetResult.to_text` from its flat rows."""
    s = res.settings
    lines = [f"JSBSim aircraft ranked by the spiral dive: boundary bank of non-recovery by "
             f"elevator only at gamma0 = -10 deg, smallest first ({len(flat)} rows, "
             f"{res.seconds:.0f} s"
             + (f", {len(res.reused)} aircraft reused" if res.reused else "") + ")",
             f"  maps: phi0 {math.degrees(s['phi_grid'][0]):g}.."
             f"{math.degrees(s['phi_grid'][-1]):g} deg, gamma0 "
             + ", ".join(f"{math.degrees(g):g}" for g in s["gammas"])
             + f" deg; HQ at phi0 {math.degrees(s['hq_phi']):g} deg, gamma0 "
             f"{math.degrees(s['hq_gamma']):g} deg; delay {s['tau']:g} s"]
    head = (f"  {'#':>2} {'aircraft':<10} {'V/Vs':>4} {'V':>5}  {'HQ R/S/D':<8} "
            f"{'bound -5/-10/-20':>16} {'law all':>7} {'law dh':>6} {'delay dh':>8}  "
            f"{'SF -5/-10/-20':>13} {'SF law':>6} {'SF dh':>5}  {'xcheck gap':<22}")
    lines += [head, "  " + "-" * (len(head) - 2)]
    for i, f in enumerate(flat, 1):
        if f["refused"]:
            lines.append(f"  {i:>2} {f['aircraft']:<10} refused: {f['refused']}")
            continue
        hq = f"{_m(f['hq_roll_level'], 'd')}/{_m(f['hq_spiral_level'], 'd')}/" \
             f"{_m(f['hq_dutch_roll_level'], 'd')}"
        b = "/".join(_bound_text(f, "cs", g) for g in ("-5", "-10", "-20"))
        if not f["sf_run"]:
            sfb, sfl, sfh = "not run", "-", "-"
        else:
            sfb = "/".join(_bound_text(f, "sf", g) for g in ("-5", "-10", "-20"))
            sfl, sfh = _yn(f["sf_law_recovers_all"]), _m(f["sf_law_worst_height_lost_m"])
        xg = f["crosscheck_worst_gap_pct"]
        xc = (f"{xg:.1f} % ({f['crosscheck_worst_mode']})" if xg is not None
              else "not run" if f["crosscheck_error"] == "crosscheck off" else "failed (note)")
        lines.append(f"  {i:>2} {f['aircraft']:<10} {f['speed_factor']:>4g} {f['V_m_s']:5.1f}  "
                     f"{hq:<8} {b:>16} {_yn(f['cs_law_recovers_all']):>7} "
                     f"{_m(f['cs_law_worst_height_lost_m']):>6} "
                     f"{_m(f['cs_delay_height_lost_m']):>8}  {sfb:>13} {sfl:>6} {sfh:>5}  {xc}")
    lines.append("  HQ R/S/D: MIL-F-8785C levels of the roll mode, spiral and Dutch roll (Class "
                 "I, category B); bound: bank [deg] of the first non-recovery cell, '>R': none "
                 "up to R, the largest bank that trims and flies; law all: the law recovers "
                 "every trimmable cell; dh: its worst height lost [m]; delay dh: height lost "
                 "[m] with the delay from that cell; SF: speed-free model; xcheck gap: largest "
                 "relative mode gap against JSBSim (constant speed)")
    for f in flat:
        if f["refused"]:
            continue
        seen = []
        xc_err = "" if f["crosscheck_error"] == "crosscheck off" else f["crosscheck_error"]
        for what, n in (("HQ", f["hq_error"]), ("law", f["cs_note"]),
                        ("speed-free", f["sf_note"]), ("xcheck", xc_err)):
            if n and n not in seen:
                seen.append(n)
                lines.append(f"  note {f['aircraft']} {f['speed_factor']:g} V_s, {what}: {n}")
    return "\n".join(lines)
