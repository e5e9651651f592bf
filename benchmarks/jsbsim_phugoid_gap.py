"""Why the speed-free phugoid (and the J3Cub's spiral) differ from JSBSim's: terms the model lacks.

The speed-free cross-check (``spiralctl crosscheck --model speed-free``) compares
spiralctl's eight-state linear model about the free glide with JSBSim's own
(:func:`spiralctl.jsbsim.flight.jsbsim_linearize`, central differences of its
accelerations, V an eighth state, engine off). This script measures where the
phugoid's gap comes from, by experiment on JSBSim itself: each case is imported
and linearised as ``benchmarks/validation_table.py`` does, then again from an
edited copy of the JSBSim aircraft (a temporary JSBSim root; the bundled files
are not touched) without one feature the speed-free model has no term for:

``no sideslip drag``
    the drag axis's functions of the sideslip removed (the c172p, c172r, c182,
    pa28, c310, J3Cub and sgs126 carry a drag ``CD_beta |beta|``; at a trim sideslip
    of a degree its one-sided slope is in JSBSim's dV'/dbeta; the model's drag
    ``qbar S (CD(alpha) + CD_beta |beta|)`` has it too, imported as
    ``aero.CD_beta``, so this row now checks that the import follows JSBSim's
    sideslip drag: with it and without it the phugoid is JSBSim's);
``Re and Mach frozen``
    every lookup of the Reynolds number (``aero/Re``) and of the Mach number
    (``velocities/mach``) reads a constant instead, its value at the trim
    (the J3Cub's lift, drag, pitching moment, roll and yaw derivatives are
    tables in Re, some of the sgs126's in Mach: at fixed alpha, beta and
    non-dimensional rates their coefficients change with V; the model's do
    not).

Each edited aircraft is imported and linearised again (both sides from the
same edited JSBSim). A gap that closes when a feature is removed from JSBSim
is that feature's. It also prints the measured elements behind it: JSBSim's
and spiralctl's dV'/dbeta and dp'/dV, and JSBSim's engine-off propulsive force
at V - 5, V, V + 5 m/s (the thrust law's dT/dV = 0 against JSBSim's).

It writes ``docs/validation_phugoid_gap.csv`` (and its ``.txt`` stamp), which
the validation page includes. Usage (from the repository root; about 10 s in all)::

    python benchmarks/jsbsim_phugoid_gap.py                 # the validation table's cases
    python benchmarks/jsbsim_phugoid_gap.py --only c172p,J3Cub
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

def linear_pair(name, V, phi, root=None):
    """(spiralctl's speed-free A, JSBSim's A, their modes, the JSBSim model and trim)."""
    from spiralctl.aircraft.aircraft_file import parse_aircraft
    from spiralctl.analysis.linear import about_turn
    from spiralctl.analysis.modes import modes
    from spiralctl.jsbsim.flight import JSBSimModel, jsbsim_linearize, jsbsim_trim
    from spiralctl.jsbsim.importer import import_jsbsim, loader_knows_new_terms
    from spiralctl.model.trim import trim

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim(name, None, V=V, altitude=1000.0, new_terms=loader_knows_new_terms(),
                          match_turn=(phi, None), root=root)
        ac = parse_aircraft(r.text, f"<{name} imported>")
    jm = JSBSimModel(name, 1000.0, root=root)
    jt = jsbsim_trim(jm, V, phi, None)
    turn = trim(ac, V, phi, jt.gamma)
    As = np.asarray(about_turn(turn, model="speed-free").A, float)
    Aj = jsbsim_linearize(jm, jt, speed_free=True)
    return As, Aj, modes(As), modes(Aj), jm, jt


def gaps(mj, ms):
    from spiralctl.jsbsim.crosscheck import mode_gaps

    out = {}
    for a, b, gre, gim in mode_gaps(mj, ms):
        if b is not None and a.name in ("phugoid", "spiral"):
            out[a.name] = (gre, gim, a.eigenvalue, b.eigenvalue)
    return out


def propulsive_force(jm, jt, V):
    """JSBSim's engine-off propulsive force along the velocity [N] at speed V, trim state."""
    g = jm.fdm.get
    jm.set_trim_state(V, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
    X, Z = g("forces/fbx-prop-lbs"), g("forces/fbz-prop-lbs")
    return (X * math.cos(jt.alpha) + Z * math.sin(jt.alpha)) * 4.4482216152605


#: The variants of the experiment: (label, drop the sideslip drag, freeze the Reynolds number).
VARIANTS = (("as bundled", False, False), ("no sideslip drag", True, False),
            ("Re and Mach frozen", False, True), ("both", True, True))
#: The properties through which JSBSim's coefficients change with the speed at a fixed state.
SPEED_PROPS = ("aero/Re", "velocities/mach")
COLUMNS = ("aircraft", "V [m/s]", "phi0 [deg]", "JSBSim trim beta [deg]",
           "dV'/dbeta [m/s^2/rad] JSBSim, spiralctl", "dV'/dV [1/s] JSBSim, spiralctl",
           "dp'/dV [rad/s^2/(m/s)] JSBSim, spiralctl",
           "JSBSim engine-off propulsive force at V-5, V, V+5 [N]") + tuple(
               f"gaps [%], {v[0]}: phugoid (re, im); spiral" for v in VARIANTS)


def _gap_text(g):
    return "; ".join(f"{k} {100 * gre:.1f}" + (f", {100 * gim:.1f}" if gim is not None else "")
                     for k, (gre, gim, _lj, _ls) in g.items())


def _eig_text(g):
    return "; ".join(f"{k}: JSBSim {lj.real:+.5f}, spiralctl {ls.real:+.5f} 1/s"
                     for k, (_gre, _gim, lj, ls) in g.items())


def one(name, V, phi_deg):
    """One row: the measured elements, and the slow modes' gaps of each variant."""
    from spiralctl.jsbsim.flight import edited_root

    phi = math.radians(phi_deg)
    As, Aj, ms, mj, jm, jt = linear_pair(name, V, phi)
    jm.set_trim_state(V, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
    xml = jm.fdm.xml.read_text()
    frozen = {k: jm.fdm.get(k) for k in SPEED_PROPS if f">{k}<" in xml.replace(" ", "")}
    T = [propulsive_force(jm, jt, v) for v in (V - 5, V, V + 5)]
    row = dict.fromkeys(COLUMNS, "n/a")
    row.update({"aircraft": name, "V [m/s]": f"{V:g}", "phi0 [deg]": f"{phi_deg:g}",
                "JSBSim trim beta [deg]": f"{math.degrees(jt.beta):+.3f}",
                COLUMNS[4]: f"{Aj[7, 1]:+.3f}, {As[7, 1]:+.3f}",
                COLUMNS[5]: f"{Aj[7, 7]:+.5f}, {As[7, 7]:+.5f}",
                COLUMNS[6]: f"{Aj[2, 7]:+.5f}, {As[2, 7]:+.5f}",
                COLUMNS[7]: ", ".join(f"{t:.3g}" for t in T)})
    print(f"{name} V = {V:g} m/s, phi = {phi_deg:g} deg: " + "; ".join(
        f"{k} {row[k]}" for k in COLUMNS[3:8]))
    for (label, nb, fr), col in zip(VARIANTS, COLUMNS[8:]):
        if fr and not frozen:
            row[col] = "(no Reynolds- or Mach-number tables)"
            continue
        if label == "as bundled":
            g = gaps(mj, ms)
        else:
            root, keep, n_edit = edited_root(name, drop_sideslip_drag=nb,
                                             frozen=frozen if fr else None)
            if not n_edit:
                continue
            try:
                _As, _Aj, ms2, mj2, _jm, _jt = linear_pair(name, V, phi, root=root)
            finally:
                del keep
            g = gaps(mj2, ms2)
        row[col] = _gap_text(g)
        print(f"  {label:<19} {row[col]}   ({_eig_text(g)})")
    sys.stdout.flush()
    return row


def main(argv=None):
    import jsbsim

    from benchmarks.validation_table import CASES

    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(here, "docs", "validation_phugoid_gap.csv"),
                    help="CSV to write (default: the validation page's)")
    ap.add_argument("--only", default=None, help="NAME,NAME: only these aircraft")
    args = ap.parse_args(argv)
    only = None if args.only is None else set(args.only.split(","))
    t0 = time.monotonic()
    rows = []
    for name, V, phi, _de in CASES:
        if only is not None and name not in only:
            continue
        try:
            rows.append(one(name, V, phi))
        except Exception as e:  # a case the import refuses (the validation table says why)
            print(f"{name} V = {V:g} m/s: skipped: {type(e).__name__}: "
                  f"{' '.join(str(e).split())[:160]}")
    with open(args.out + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    os.replace(args.out + ".tmp", args.out)
    stamp = os.path.splitext(args.out)[0] + ".txt"
    with open(stamp + ".tmp", "w") as f:
        f.write(f"Measured by ``benchmarks/jsbsim_phugoid_gap.py`` with JSBSim "
                f"{jsbsim.__version__} on {time.strftime('%Y-%m-%d', time.gmtime())} "
                f"(altitude 1000 m, {len(rows)} aircraft in {time.monotonic() - t0:.0f} s).\n")
    os.replace(stamp + ".tmp", stamp)
    print(f"wrote {args.out} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
