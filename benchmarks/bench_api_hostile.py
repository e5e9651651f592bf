"""Hostile arguments to the Python API: each public function, called with wrong
types and bad values one argument at a time, must return a result or raise a
:class:`spiralctl.errors.SpiralctlError` (for a bad argument, an
:class:`~spiralctl.errors.InputError` naming it), within a second.

    python benchmarks/bench_api_hostile.py [-v] [--timeout S] [FILTER]

Every call runs in this process under a watchdog (SIGALRM after ``--timeout``
seconds, default 5, raises into the call; ``faulthandler`` dumps the stacks
and exits if even that does not stop it). Prints every raw exception (any
other exception type), every hang, every refusal slower than 1 s and every
wrong type accepted (a str, None, complex, bool, list or dict where a number
is expected), then the counts. ``-v`` prints every call. A FILTER keeps the
cases whose label contains it. Exit code 1 if any raw exception, hang or
accepted wrong type.

The cases (:func:`cases`) are also run by ``tests/test_api_hypothesis.py``.

Measured on a 2-core virtual machine (3276 calls, watchdog 5 s): before the
argument checks 1433 raw exceptions, 16 hangs (``simulate`` with rtol NaN or
inf, atol NaN, 0 or -0.0; ``integrate_batch`` with T NaN, inf or 1e300, h0 or
h_max NaN, 0 or -0.0; ``steady_state`` with n_steps = 10**30; ``recovery_case`` with
tau = True), 3 refusals slower than 1 s and 237 wrong types accepted; after,
none of each (3184 refusals, 92 results, the run in about 2 min).
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import math
import os
import resource
import shutil
import signal
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Wrong types, by the name printed.
TYPES = {"str": "abc", "None": None, "complex": 1j, "bool": True, "list": [1.0],
         "dict": {"a": 1}}
#: Bad values of a number.
VALUES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "-0.0": -0.0, "0": 0,
          "neg": -1.0, "huge": 1e300}


def hostile(kind: str) -> dict:
    """The hostile values for an argument of `kind` (name -> value).

    Kinds: ``num`` a real number; ``num?`` a real number or None; ``int`` an
    integer; ``arr`` a real number or array of them; ``str`` a name out of a
    few; ``str?`` one or None; ``obj`` an object of the package (an aircraft, a
    turn, ...); ``obj?`` one or None; ``bool`` a flag; ``path`` a path.
    """
    t = dict(TYPES)
    if kind in ("num", "num?"):
        out = {**t, **VALUES}
    elif kind == "int":
        out = {**t, **VALUES, "float": 1.5, "bigint": 10**30}
    elif kind == "arr":
        out = {**t, **VALUES, "[nan]": [math.nan], "[]": [], "['a']": ["a"],
               "[[1,2],[3]]": [[1.0, 2.0], [3.0]], "obj-array": np.array([1.0, "x"], dtype=object),
               "complex-array": np.array([1j])}
        del out["list"]
    elif kind in ("str", "str?"):
        out = {"float": 1.0, "None": None, "bool": True, "list": ["a"], "dict": {"a": 1},
               "unknown": "no-such-name", "nul": "a\0b"}
    elif kind in ("obj", "obj?"):
        out = {"str": "abc", "None": None, "float": 1.0, "bool": True, "list": [1.0],
               "dict": {"a": 1}}
    elif kind == "bool":
        out = {"str": "no", "None": None, "float": 1.5, "complex": 1j, "list": [], "nan": math.nan}
    elif kind == "path":
        out = {"float": 1.0, "bool": True, "list": [], "dict": {"a": 1}, "complex": 1j,
               "nul": "a\0b"}
    else:
        raise ValueError(kind)
    if kind.endswith("?"):
        out.pop("None", None)
    return out


#: Hostile values that are wrong types for a number (their acceptance is a failure).
WRONG_TYPES = {"str", "None", "complex", "bool", "list", "dict", "['a']", "obj-array",
               "complex-array", "[[1,2],[3]]"}


@dataclass
class Case:
    """One public callable with valid arguments and the kinds of those to attack."""
    label: str
    fn: object
    kw: dict
    kinds: dict
    args: tuple = ()
    skip: dict = field(default_factory=dict)  # arg -> hostile names that are valid there
    #: What the valid call gives: "ok", or "refused" where the case's object is broken on
    #: purpose (a JSBSim folder with a wing area of 0) or empty (no aircraft to rank), so
    #: that an accepted bad argument cannot start a long computation.
    baseline: str = "ok"

    def calls(self):
        for name, kind in self.kinds.items():
            for hname, v in hostile(kind).items():
                if hname in self.skip.get(name, ()):
                    continue
                yield f"{self.label}({name}={hname})", name, hname, {**self.kw, name: v}


class Hang(BaseException):
    """Raised into a call by the watchdog."""


def _alarm(signum, frame):
    raise Hang()


def run_call(fn, args, kw, timeout: float):
    """(outcome, seconds, exception) of fn(*args, **kw) under the watchdog.

    outcome: 'ok' (returned), 'refused' (a SpiralctlError), 'raw' (another
    exception), 'hang' (the watchdog fired).
    """
    from spiralctl.errors import SpiralctlError

    old = signal.signal(signal.SIGALRM, _alarm)
    faulthandler.dump_traceback_later(timeout + 20, exit=True)
    t0 = time.perf_counter()
    try:
        signal.setitimer(signal.ITIMER_REAL, timeout)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fn(*args, **kw)
        out, exc = "ok", None
    except Hang as e:
        out, exc = "hang", e
    except SpiralctlError as e:
        out, exc = "refused", e
    except MemoryError as e:
        out, exc = "raw", e
    except Exception as e:  # noqa: BLE001 - what this script counts
        out, exc = "raw", e
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        faulthandler.cancel_dump_traceback_later()
        signal.signal(signal.SIGALRM, old)
    return out, time.perf_counter() - t0, exc


def _zero_wing_root(tmp: Path) -> Path:
    """A JSBSim root whose c172p has a wing area of 0 (a broken aircraft folder)."""
    import jsbsim

    src = Path(jsbsim.get_default_root_dir())
    root = tmp / "jsbsim-root"
    (root / "aircraft").mkdir(parents=True)
    for sub in ("engine", "systems"):
        os.symlink(src / sub, root / sub)
    shutil.copytree(src / "aircraft" / "c172p", root / "aircraft" / "c172p", symlinks=True)
    xml = root / "aircraft" / "c172p" / "c172p.xml"
    text = xml.read_text()
    import re

    xml.write_text(re.sub(r"(<wingarea[^>]*>)\s*[^<]+(</wingarea>)", r"\g<1> 0 \g<2>", text))
    return root


def fixtures(tmp: Path, heavy: bool = True) -> dict:
    """Valid objects the cases need (an aircraft, a turn, a response, a law, a sweep...);
    not `heavy`: without the law, the sweep, the map kernel and JSBSim."""
    from spiralctl import default_aircraft, trim
    from spiralctl.analysis.linear import about_turn
    from spiralctl.analysis.modes import mode_table
    from spiralctl.analysis.simulate import simulate
    from spiralctl.law.law import design
    from spiralctl.model.trim import speed_free_turn
    from spiralctl.sweep.executors import run_sweep
    from spiralctl.sweep.variants import SweepSpec

    ac = default_aircraft()
    turn = trim(ac, 35.0, math.radians(40), math.radians(-5))
    fx = {"ac": ac, "turn": turn, "tmp": tmp}
    fx["resp"] = simulate(turn, math.radians(-2), 5.0)
    fx["lm"] = about_turn(turn)
    fx["mt"] = mode_table(turn)
    fx["sft"] = speed_free_turn(turn)
    if not heavy:
        return fx
    fx["law"] = design(ac)
    spec = SweepSpec(ac, np.array([35.0]), np.array([math.radians(40)]),
                     np.array([math.radians(-5)]), criterion={"T": 5.0}, chunk_size=1)
    fx["spec"] = spec
    fx["sweep_dir"] = tmp / "sweep"
    run_sweep(spec, fx["sweep_dir"])
    from spiralctl.sweep.store import load

    fx["sweep_res"] = load(fx["sweep_dir"])
    # The map kernel's entries loaded (or compiled, once) before any call is timed.
    from spiralctl.law.law import delayed_cells, law_cells
    from spiralctl.maps.recovery import classify_cells

    cell = dict(V=[35.0], phi=[math.radians(40)], gamma=[math.radians(-5)], T=5.0)
    classify_cells(ac, **cell)
    law_cells(fx["law"], ac, **cell)
    delayed_cells(fx["law"], ac, tau=0.5, d_delta_e=math.radians(-2), **cell)
    try:
        fx["jsb_root"] = _zero_wing_root(tmp)
    except Exception:  # noqa: BLE001 - JSBSim absent: its cases are left out
        fx["jsb_root"] = None
    return fx


def cases(fx: dict) -> list[Case]:
    """The public callables, each with valid arguments and the kinds to attack."""
    import spiralctl
    from spiralctl.analysis import compare_models as cm, hq, linear, modes
    from spiralctl.analysis import study
    from spiralctl.law import case as lcase, law, pilot
    from spiralctl.maps import recovery as rec
    from spiralctl.model import flight, trim as tr
    from spiralctl.reproduce import reproduce as rp
    from spiralctl.sweep import executors, store, variants

    ac, turn, resp = fx["ac"], fx["turn"], fx["resp"]
    p40, gm5, de = math.radians(40), math.radians(-5), math.radians(-2)
    ang0 = {"0", "-0.0", "neg"}
    C = Case
    out = [
        C("load_aircraft", spiralctl.load_aircraft, {}, {"path": "path"}),
        C("trim", spiralctl.trim, dict(aircraft=ac, V=35.0, phi=p40, gamma=gm5),
          {"aircraft": "obj", "V": "num", "phi": "num", "gamma": "num", "tol": "num",
           "climb": "bool"}, skip={"phi": ang0, "gamma": ang0}),
        C("simulate", spiralctl.simulate, dict(turn=turn, d_delta_e=de, T=5.0),
          {"turn": "obj", "d_delta_e": "num", "T": "num", "dt": "num", "rtol": "num",
           "atol": "num", "method": "str", "model": "str?", "thrust": "str?",
           "max_step": "num", "control": "obj?", "controller": "obj?"},
          skip={"d_delta_e": ang0}),
        C("Aircraft.deriv", ac.deriv, dict(name="Cnb", alpha=0.1),
          {"name": "str", "alpha": "arr"}, skip={"alpha": ang0 | {"[]"}}),
        C("Aircraft.deriv_dalpha", ac.deriv_dalpha, dict(name="Cnb", alpha=0.1),
          {"name": "str", "alpha": "arr"}, skip={"alpha": ang0 | {"[]"}}),
        C("Aircraft.spiral_coefficient", ac.spiral_coefficient, dict(alpha=0.1),
          {"alpha": "arr"}, skip={"alpha": ang0 | {"[]"}}),
        C("Aircraft.cross_coupling", ac.cross_coupling, dict(alpha=0.1, r=0.2, V=35.0),
          {"alpha": "arr", "r": "arr", "V": "arr"},
          skip={"alpha": ang0 | {"[]"}, "r": ang0 | {"[]"}}),
        C("Aircraft.with_derivatives", ac.with_derivatives, dict(Cnb=0.06),
          {"Cnb": "num"}, skip={"Cnb": ang0 | {"list"}}),
        C("Aircraft.stall_lift", ac.stall_lift, {}, {"trimmed": "bool"}),
        C("Aircraft.stall_speed", ac.stall_speed, dict(n=1.0, gamma=0.0),
          {"n": "num", "gamma": "num", "trimmed": "bool"}, skip={"gamma": ang0}),
        C("trim_speed_free", tr.trim_speed_free, dict(aircraft=ac, V=35.0, phi=p40, gamma=gm5),
          {"aircraft": "obj", "V": "num", "phi": "num", "gamma": "num", "thrust": "str?",
           "tol": "num"}, skip={"phi": ang0, "gamma": ang0}),
        C("trim_power_off", tr.trim_power_off, dict(aircraft=ac, V=35.0, phi=p40),
          {"aircraft": "obj", "V": "num", "phi": "num", "tol": "num", "gamma_tol": "num"},
          skip={"phi": ang0}),
        C("speed_free_turn", tr.speed_free_turn, dict(turn=turn),
          {"turn": "obj", "thrust": "str?", "power_off": "bool"}),
        C("steady_state", tr.steady_state, dict(turn=turn, d_delta_e=de),
          {"turn": "obj", "d_delta_e": "num", "tol": "num", "n_steps": "int"},
          skip={"d_delta_e": ang0}),
        C("stall_bank", tr.stall_bank, dict(aircraft=ac, V=35.0, gamma=gm5),
          {"aircraft": "obj", "V": "num", "gamma": "num", "tol": "num", "max_iter": "int"},
          skip={"gamma": ang0}),
        C("about_turn", linear.about_turn, dict(turn=turn), {"turn": "obj", "model": "str?"}),
        C("about_quasi_equilibrium", linear.about_quasi_equilibrium,
          dict(turn=turn, d_delta_e=de), {"turn": "obj", "d_delta_e": "num", "model": "str?"},
          skip={"d_delta_e": ang0}),
        C("linearize", linear.linearize, dict(aircraft=ac, x0=turn.x, u0=turn.u, V=35.0),
          {"aircraft": "obj", "x0": "arr", "u0": "arr", "V": "num", "kind": "str",
           "name": "str?", "model": "str?"}, skip={"kind": {"unknown"}, "name": {"unknown"}}),
        C("nonlinear_system", linear.nonlinear_system, dict(aircraft=ac, V=35.0),
          {"aircraft": "obj", "V": "num", "name": "str", "model": "str?"},
          skip={"name": {"unknown"}}),
        C("compare_linear", linear.compare_linear, dict(turn=turn, d_delta_e=de, T=5.0),
          {"turn": "obj", "d_delta_e": "num", "T": "num", "dt": "num", "tolerances": "obj?",
           "rms_window": "num", "model": "str?"}, skip={"d_delta_e": ang0}),
        C("LinearModel.response", fx["lm"].response,
          dict(x_init=np.zeros(fx["lm"].x0.shape), u=np.zeros(fx["lm"].u0.shape), T=5.0),
          {"x_init": "arr", "u": "arr", "T": "num", "dt": "num"},
          skip={"x_init": {"0", "-0.0", "neg"}, "u": {"0", "-0.0", "neg"}}),
        C("output_names", linear.output_names, {}, {"mdl": "str?"}),
        C("modes", modes.modes, dict(A_or_sys=fx["lm"].A if hasattr(fx["lm"], "A")
                                     else fx["lm"].sys.A), {"A_or_sys": "arr"}),
        C("participation_factors", modes.participation_factors,
          dict(A_or_sys=fx["lm"].sys.A), {"A_or_sys": "arr"}),
        C("mode_table", modes.mode_table, dict(turn=turn), {"turn": "obj", "model": "str?"}),
        C("separation_ratio", modes.separation_ratio, dict(mode_list=fx["mt"].modes),
          {"mode_list": "obj"}, skip={"mode_list": {"list"}}),
        C("phases", modes.phases, dict(resp=resp), {"resp": "obj", "settle": "num"}),
        C("modes.spiral_coefficient", modes.spiral_coefficient, dict(aircraft=ac, alpha=0.1),
          {"aircraft": "obj", "alpha": "num"}, skip={"alpha": ang0}),
        C("modes.cross_coupling", modes.cross_coupling, dict(aircraft=ac, alpha=0.1, r=0.2,
                                                             V=35.0),
          {"aircraft": "obj", "alpha": "num", "r": "num", "V": "num"},
          skip={"alpha": ang0, "r": ang0}),
        C("phugoid_periods", modes.phugoid_periods, dict(turn=turn), {"turn": "obj"}),
        C("normalise_class", hq.normalise_class, dict(cls="I"), {"cls": "str"}),
        C("roll_mode_limit", hq.roll_mode_limit, dict(cls="I", cat="B"),
          {"cls": "str", "cat": "str"}),
        C("spiral_limit", hq.spiral_limit, dict(cls="I", cat="B"), {"cls": "str", "cat": "str"}),
        C("dutch_roll_limits", hq.dutch_roll_limits, dict(cls="I", cat="B", wn=2.0,
                                                          phi_beta=1.0),
          {"cls": "str", "cat": "str", "wn": "num?", "phi_beta": "num?"}),
        C("phi_beta_increment", hq.phi_beta_increment, dict(wn=2.0, phi_beta=1.0),
          {"wn": "num", "phi_beta": "num"}),
        C("level_of", hq.level_of, dict(value=0.5, limit=hq.spiral_limit("I", "B")),
          {"value": "num?", "limit": "obj"}),
        C("assess_modes", hq.assess_modes, dict(mt=fx["mt"]),
          {"mt": "obj", "cls": "str", "category": "str", "wings_level_tol": "num"}),
        C("assess", hq.assess, dict(turn=turn), {"turn": "obj", "cls": "str", "category": "str"}),
        C("assess_grid", hq.assess_grid, dict(aircraft=ac, V=[35.0], phi=[p40], gamma=gm5),
          {"aircraft": "obj", "V": "arr", "phi": "arr", "gamma": "num", "cls": "str",
           "category": "str"}, skip={"phi": ang0, "gamma": ang0}),
        C("compare_models", cm.compare_models, dict(turn=turn, d_delta_e=de, T=5.0),
          {"turn": "obj", "d_delta_e": "num", "T": "num", "dt": "num", "thrust": "str?",
           "gamma_tol": "num", "constant": "obj?"}, skip={"d_delta_e": ang0}),
        C("derivatives_at_trim", cm.derivatives_at_trim, dict(turn=fx["sft"]),
          {"turn": "obj", "d_delta_e": "num"}, skip={"d_delta_e": ang0}),
        C("draw_readings", study.draw_readings, dict(n=2), {"n": "int", "seed": "int"},
          skip={"seed": {"0", "-0.0"}}),
        C("recovery", rec.recovery, dict(turn=turn, T=5.0),
          {"turn": "obj", "T": "num", "alpha_stall": "num?", "step_tol": "num",
           "step_spacing": "num", "rtol": "num", "atol": "num", "criterion": "str",
           "model": "str"}),
        C("recovery_at", rec.recovery_at, dict(aircraft=ac, V=35.0, phi=p40, gamma=gm5, T=5.0),
          {"aircraft": "obj", "V": "num", "phi": "num", "gamma": "num"},
          skip={"phi": ang0, "gamma": ang0}),
        C("classify_cells", rec.classify_cells,
          dict(aircraft=ac, V=[35.0], phi=[p40], gamma=[gm5], T=5.0),
          {"aircraft": "obj", "V": "arr", "phi": "arr", "gamma": "arr", "T": "num",
           "alpha_stall": "num?", "step_tol": "num", "step_spacing": "num", "rtol": "num",
           "atol": "num", "criterion": "str"},
          skip={"phi": ang0 | {"[]"}, "gamma": ang0 | {"[]"}, "V": {"[]"}}),
        C("trim_cells", rec.trim_cells, dict(aircraft=ac, V=[35.0], phi=[p40], gamma=[gm5]),
          {"aircraft": "obj", "V": "arr", "phi": "arr", "gamma": "arr", "engine": "str"},
          skip={"phi": ang0 | {"[]"}, "gamma": ang0 | {"[]"}, "V": {"[]"}}),
        C("recovery_map", rec.recovery_map,
          dict(aircraft=ac, V=[35.0], phi=[p40], gamma=[gm5], T=5.0),
          {"aircraft": "obj", "V": "arr", "phi": "arr", "gamma": "arr", "chunk_size": "int",
           "T": "num", "rtol": "num", "atol": "num", "criterion": "str",
           "connect_timeout": "num", "progress": "obj?"},
          skip={"phi": ang0 | {"[]"}, "gamma": ang0 | {"[]"}, "V": {"[]"}}),
        C("thrust_law", flight.thrust_law, dict(aircraft=ac, turn=turn),
          {"aircraft": "obj", "kind": "str?"}),
        C("free_params", flight.free_params, dict(aircraft=ac), {"aircraft": "obj", "law": "arr"}),
        C("get_model", flight.get_model, {}, {"model": "str?"}),
        C("spiral_coefficient_grid", rp.spiral_coefficient_grid,
          dict(aircraft=ac, V=[35.0], phi=[p40], gamma=gm5),
          {"aircraft": "obj", "V": "arr", "phi": "arr", "gamma": "num"},
          skip={"phi": ang0, "gamma": ang0}),
        C("event_phases", rp.event_phases, dict(resp=resp),
          {"resp": "obj", "band": "num", "hold": "num"}),
        C("reproduce", rp.reproduce, dict(outdir=fx["tmp"] / "rp", producers=[], progress=False),
          {"outdir": "path", "aircraft": "obj?", "producers": "obj?", "progress": "bool"},
          skip={"producers": {"list"}}),
        C("study", study.study, dict(aircraft=ac, readings=study.draw_readings(1),
                                     phi_deg=(30.0, 40.0, 10.0), gamma_deg=(-5.0, 0.0, 5.0)),
          {"aircraft": "obj", "readings": "obj", "phi_deg": "obj", "gamma_deg": "obj"}),
        C("grid", rec.grid, dict(start=0.0, stop=1.0, step=0.5),
          {"start": "num", "stop": "num", "step": "num"},
          skip={"start": {"0", "-0.0", "neg"}, "stop": {"0", "-0.0"}}),
    ]
    out += [
        C("LawParameters", law.LawParameters, {},
          {"beta_max": "num", "p_max": "num", "phi_max": "num", "delta_e_scale": "num"}),
        C("PilotParameters", pilot.PilotParameters, {},
          {"p_max": "num", "k_phi": "num", "n_max": "num"}),
    ]
    if "law" in fx:
        out += [
            C("design", law.design, dict(aircraft=ac),
              {"aircraft": "obj", "turn": "obj?", "params": "obj?"}),
            C("law_cells", law.law_cells,
              dict(law=fx["law"], aircraft=ac, V=[35.0], phi=[p40], gamma=[gm5], T=5.0),
              {"law": "obj", "aircraft": "obj?", "V": "arr", "phi": "arr", "gamma": "arr",
               "T": "num", "rtol": "num", "atol": "num", "h_max": "num", "criterion": "str",
               "model": "str?", "thrust": "str"},
              skip={"phi": ang0 | {"[]"}, "gamma": ang0 | {"[]"}, "V": {"[]"}}),
            C("law_map", law.law_map,
              dict(law=fx["law"], aircraft=ac, V=[35.0], phi=[p40], gamma=[gm5], T=5.0),
              {"law": "obj", "V": "arr", "T": "num", "chunk_size": "int", "progress": "obj?"},
              skip={"V": {"[]"}}),
            C("fly", law.fly, dict(law=fx["law"], turn=turn, T=5.0),
              {"law": "obj", "turn": "obj", "T": "num"}),
            C("fly_delayed", law.fly_delayed,
              dict(law=fx["law"], turn=turn, tau=0.5, d_delta_e=de, T=5.0),
              {"law": "obj", "turn": "obj", "tau": "num", "d_delta_e": "num", "T": "num",
               "recoverer": "str", "pilot": "obj?"}, skip={"tau": {"0", "-0.0"}, "d_delta_e": ang0}),
            C("delayed_cells", law.delayed_cells,
              dict(law=fx["law"], aircraft=ac, V=[35.0], phi=[p40], gamma=[gm5], tau=0.5,
                   d_delta_e=de, T=5.0),
              {"tau": "arr", "d_delta_e": "num", "T": "num", "recoverer": "str", "rtol": "num",
               "atol": "num", "h_max": "num"}, skip={"tau": {"0", "-0.0"}, "d_delta_e": ang0}),
            C("closed_loop_eigenvalues", law.closed_loop_eigenvalues, dict(law=fx["law"]),
              {"law": "obj", "turn": "obj?"}),
            C("lateral_model", law.lateral_model, dict(turn=turn), {"turn": "obj"}),
            C("short_period_model", law.short_period_model, dict(turn=turn), {"turn": "obj"}),
            C("law.summary", law.summary, dict(resp=resp), {"resp": "obj", "wings_level": "num"}),
            C("elevator_only", law.elevator_only, dict(law=fx["law"]), {"law": "obj"}),
            C("held_controls", law.held_controls, dict(aircraft=ac, u_trim=turn.u, d_delta_e=de,
                                                       tau=0.5),
              {"aircraft": "obj", "u_trim": "arr", "d_delta_e": "num", "tau": "num"},
              skip={"u_trim": {"0", "-0.0", "neg"}, "tau": {"0", "-0.0"}, "d_delta_e": ang0}),
            C("recovery_case", lcase.recovery_case, dict(start=turn, d_delta_e=de, T=5.0),
              {"start": "obj", "d_delta_e": "num", "T": "num", "model": "str", "tau": "num?"},
              skip={"d_delta_e": ang0, "tau": {"0", "-0.0"}}),
            C("SequencedPilot.design", pilot.SequencedPilot.design, dict(aircraft=ac),
              {"aircraft": "obj", "params": "obj?", "turn": "obj?"}),
            C("alpha_for_load_factor", pilot.alpha_for_load_factor,
              dict(aircraft=ac, V=35.0, n=1.5),
              {"aircraft": "obj", "V": "num", "n": "num"}),
        ]
    if "spec" not in fx:
        return out
    out += [
        C("variants_vary", variants.variants_vary, dict(aircraft=ac, name="Cnb",
                                                        values=[0.05, 0.06]),
          {"aircraft": "obj", "name": "str", "values": "arr"},
          skip={"values": {"0", "-0.0", "neg"}}),
        C("variants_monte_carlo", variants.variants_monte_carlo,
          dict(aircraft=ac, n=2, perturb=0.1, seed=0),
          {"aircraft": "obj", "n": "int", "perturb": "num", "seed": "int", "names": "obj?"},
          skip={"seed": {"0", "-0.0"}, "perturb": {"0", "-0.0"}}),
        C("SweepSpec", variants.SweepSpec,
          dict(aircraft=ac, V=np.array([35.0]), phi=np.array([p40]), gamma=np.array([gm5])),
          {"aircraft": "obj", "V": "arr", "phi": "arr", "gamma": "arr", "variants": "obj",
           "criterion": "obj", "chunk_size": "int"},
          skip={"phi": ang0, "gamma": ang0, "criterion": {"dict"}}),
        C("run_sweep", executors.run_sweep, dict(spec=fx["spec"], out=fx["tmp"] / "s2"),
          {"spec": "obj", "out": "path", "workers": "int", "scheduler": "str?",
           "resume": "bool", "progress": "obj?", "connect_timeout": "num"},
          skip={"workers": {"0", "-0.0"}}),
        C("sweep.load", store.load, dict(out=fx["sweep_dir"]), {"out": "path"}),
        C("sweep.verify", store.verify, dict(out=fx["sweep_dir"]), {"out": "path"}),
        C("sweep.boundary", store.boundary, dict(res=fx["sweep_res"], variant=0),
          {"res": "obj", "variant": "int", "V": "num?"}, skip={"variant": {"0", "-0.0"}}),
        C("fraction_recovered", store.fraction_recovered, dict(res=fx["sweep_res"]),
          {"res": "obj", "V": "num?"}),
    ]
    if fx.get("jsb_root") is not None:
        from spiralctl.jsbsim import crosscheck as xc, fleet as jfleet, importer

        out += [
            C("import_jsbsim", importer.import_jsbsim, dict(aircraft="c172p",
                                                            root=fx["jsb_root"]),
              {"aircraft": "str", "V": "num", "altitude": "num", "flaps_deg": "num",
               "alpha_range_deg": "obj?", "loading": "obj?", "new_terms": "bool",
               "match_alpha_deg": "num?", "root": "path"},
              skip={"flaps_deg": {"0", "-0.0"}, "altitude": {"0", "-0.0"}},
              baseline="refused"),
            C("fleet", jfleet.fleet, dict(names=[]),
              {"names": "obj?", "speed_factors": "arr", "phi": "arr", "gammas": "arr",
               "tau": "num", "crosscheck": "bool", "altitude": "num", "T": "num",
               "out_dir": "path", "resume": "bool", "progress": "obj?"},
              skip={"names": {"list"}}, baseline="refused"),
            C("crosscheck", xc.crosscheck,
              dict(aircraft=ac, jsbsim_aircraft="c172p", V=35.0, phi=p40, gamma=gm5,
                   d_delta_e=de, T=5.0),
              {"V": "num", "phi": "num", "gamma": "num?", "d_delta_e": "num", "T": "num",
               "altitude": "num", "flaps_deg": "num"},
              skip={"phi": ang0, "gamma": ang0, "d_delta_e": ang0,
                    "flaps_deg": {"0", "-0.0"}}),
        ]
    return out


def expected_refusal(hname: str) -> bool:
    return hname in WRONG_TYPES


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("filter", nargs="?", default="")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--timeout", type=float, default=5.0)
    a = ap.parse_args(argv)
    # Big allocations fail (MemoryError, counted raw) instead of swapping the machine.
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = 6 << 30
    if hard == resource.RLIM_INFINITY or hard > cap:
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    counts = {"ok": 0, "refused": 0, "raw": 0, "hang": 0, "slow": 0, "accepted": 0}
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        t0 = time.perf_counter()
        fx = fixtures(Path(tmp))
        print(f"fixtures in {time.perf_counter() - t0:.1f} s", flush=True)
        n = 0
        for case in cases(fx):
            if a.filter not in case.label:
                continue
            # The valid call itself must work (else the case is wrong).
            o, dt, e = run_call(case.fn, case.args, case.kw, a.timeout)
            if o != case.baseline:
                print(f"BASELINE {case.label}: {o} {type(e).__name__}: {e}", flush=True)
            for label, _name, hname, kw in case.calls():
                n += 1
                o, dt, e = run_call(case.fn, case.args, kw, a.timeout)
                counts[o] += 1
                line = f"{label:<60} {o:<8} {dt:5.2f}s"
                if e is not None:
                    line += f"  {type(e).__name__}: {str(e).splitlines()[0][:150] if str(e) else ''}"
                flag = ""
                if o in ("raw", "hang"):
                    flag = o.upper()
                elif o == "ok" and expected_refusal(hname):
                    counts["accepted"] += 1
                    flag = "ACCEPTED"
                elif o == "refused" and dt > 1.0:
                    counts["slow"] += 1
                    flag = "SLOW"
                if flag or a.verbose:
                    print(f"{flag:<9}{line}", flush=True)
    print(f"\n{n} calls: {counts['ok']} returned, {counts['refused']} refused, "
          f"{counts['raw']} raw exceptions, {counts['hang']} hangs (> {a.timeout:g} s), "
          f"{counts['slow']} refusals slower than 1 s, {counts['accepted']} wrong types accepted")
    return 1 if counts["raw"] or counts["hang"] or counts["accepted"] else 0


if __name__ == "__main__":
    sys.exit(main())
