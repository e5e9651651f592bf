"""``spiralctl map``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import math
import sys

from .common import (aircraft_arg, aircraft_from, batch_model_kw, check_writable, grid_args,
                     grid_cells, int_at_least_1, json_arg, path_arg, print_json, print_written,
                     progress_arg,
                     progress_disabled, quiet_dask, scheduler_args, scheduler_timeout_of,
                     speeds_of, UsageError, write_csv)


class _NoBar:
    """What a disabled progress bar does (nothing), without importing tqdm."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def update(self, n=1):
        pass


def _bar(no_progress: bool, **kw):
    """A tqdm progress bar on stderr, or one that draws nothing when it is disabled
    (see :func:`progress_disabled`; tqdm is then not imported)."""
    if progress_disabled(no_progress):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(file=sys.stderr, **kw)


#: Largest grid (cells) of a map: the default of the limit ``cells`` of
#: :mod:`spiralctl.validate` (``--limit cells=N`` raises it).
MAP_MAX_CELLS = 20000


def add_parser(sub):
    p = sub.add_parser("map", help="non-recovery map over bank and glide angle (Figs. 6-7)",
                       description="Classify a grid of gliding turns by the recovery-by-"
                                   "elevator-only criterion of Eq. (21) (or --criterion "
                                   "sustained): recovered, not_recovered, stall_limited, "
                                   "trim_infeasible, numerical_fault, and with --model "
                                   "speed-free overspeed or overstress (see "
                                   "spiralctl.maps.recovery). Ranges are "
                                   "start:stop:step in degrees, stop included when on the "
                                   "grid.")
    grid_args(p)
    aircraft_arg(p)
    p.add_argument("--out", type=path_arg, metavar="FILE.csv", help="write one row per cell as CSV")
    p.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="plot the classified map with its boundary (as paper Figs. 6-7)")
    p.add_argument("--metric", choices=("height_lost", "height_lost_total", "t_recovery",
                                        "load_factor_max", "alpha_max", "V_max"), default=None,
                   help="with --plot: draw this number of each cell's recovering step "
                        "instead of the classes (height lost to t* or over the run [m], "
                        "time to recover [s], peak load factor, peak alpha [deg], peak speed "
                        "[m/s], with --model speed-free); the CSV always has them all")
    p.add_argument("--force", action="store_true",
                   help=f"deprecated, use --limit cells=N: still lifts the limit of "
                        f"{MAP_MAX_CELLS} cells to this grid's size, with a warning")
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=int_at_least_1("--workers"), default=None, metavar="N",
                    help="threads of the compiled map kernel, at most the machine's cores "
                         "(default: every core)")
    scheduler_args(ex, p)
    progress_arg(p)
    json_arg(p)
    p.add_argument("--law", action="store_true",
                   help="also fly the designed recovery law (spiralctl.law.law, designed once at "
                        "the Fig. 4 case) from every cell: --out then writes the law's map to "
                        "FILE_law.csv next to FILE.csv, --plot draws the two maps side by side "
                        "(the law's flights run on this machine, also with --scheduler)")
    return p


def _law_path(path):
    """FILE.csv -> FILE_law.csv (where ``map --law`` writes the law's map)."""
    import os

    stem, ext = os.path.splitext(path)
    return f"{stem}_law{ext or '.csv'}"


def run(args):
    import numpy as np

    from ..errors import InputError
    from ..maps.recovery import grid, map_boundary, recovery_map
    from ..validate import limit

    Vs = speeds_of(args, "map")
    try:
        # Sizes from the range arithmetic, checked before any grid is built.
        n = grid_cells(Vs, args)
        max_cells = limit("cells")
        if n > max_cells and args.force:
            import warnings

            warnings.warn(f"map --force is deprecated: give --limit cells={n} (or more) "
                          "instead", DeprecationWarning)
        elif n > max_cells:
            raise InputError(f"{n} cells is more than the maximum of {max_cells:g} (raise it "
                             f"with --limit cells={n})")
        phi = grid(*args.phi)
        gam = grid(*args.gamma)
    except InputError as e:
        raise UsageError(f"map: {e}") from None
    if args.metric and not args.plot:
        raise UsageError("map --metric chooses what the plot draws: give --plot FILE.png too "
                         "(the CSV of --out has every metric)")
    if args.metric and args.law:
        raise UsageError("map --metric is not drawn with --law (its plot shows the classes "
                         "of both maps); leave out one of them")
    law_out = _law_path(args.out) if args.law and args.out else None
    for flag, path in (("--out", args.out), ("--plot", args.plot), ("--out", law_out)):
        if path:
            check_writable(path, flag, figure=flag == "--plot")
    mkw = batch_model_kw(args, "map", law=args.law)
    ac = aircraft_from(args)
    if args.workers is not None:
        from ..maps import kernel

        kernel.set_threads(args.workers)
    kw = {"T": args.T, "criterion": args.criterion, **mkw}
    if args.alpha_stall is not None:
        kw["alpha_stall"] = math.radians(args.alpha_stall)
    timeout = scheduler_timeout_of(args, "map")
    if args.scheduler is not None:
        quiet_dask()
        kw.update(scheduler=args.scheduler, connect_timeout=timeout)
    if args.scheduler is None:  # the kernel loads while the cells are trimmed
        from ..maps import kernel

        kernel.prefetch()
    with _bar(args.no_progress, total=n, unit="cell", desc="map") as bar:
        tab = recovery_map(ac, np.array(Vs), np.radians(phi), np.radians(gam),
                           chunk_size=256 if args.scheduler is not None else 8192,
                           progress=bar.update, **kw)
    lm = None
    if args.law:
        import dataclasses

        from ..errors import TrimError
        from ..law import law as lawmod

        ac_law = ac if args.alpha_stall is None else dataclasses.replace(
            ac, alpha_stall=kw["alpha_stall"])
        try:
            law = lawmod.design(ac_law)
        except TrimError as e:
            raise UsageError(f"map --law: the law's design point (the Fig. 4 case) does not "
                             f"trim for this aircraft: {e}") from None
        with _bar(args.no_progress, total=n, unit="cell", desc="law map") as bar:
            lm = lawmod.law_map(law, ac_law, np.array(Vs), np.radians(phi), np.radians(gam),
                                T=args.T, chunk_size=2048, progress=bar.update,
                                criterion=args.criterion, **mkw)
    written = []
    if args.out:
        written.append(write_csv(args.out, tab.columns(degrees=True)))
    if law_out:
        written.append(write_csv(law_out, lm.columns(degrees=True)))
    if args.plot and lm is not None:
        from ..plotting.plotting import plot_law_map

        written.append(plot_law_map(tab, lm, args.plot))
    elif args.plot and args.metric:
        from ..plotting.plotting import metric_map_figure, save

        written.append(save(metric_map_figure(tab, args.metric), args.plot))
    elif args.plot:
        from ..plotting.plotting import plot_map

        written.append(plot_map(tab, args.plot))
    both = args.criterion == "sustained"
    if args.json:
        res = {"aircraft": ac.name, "V": Vs, "T": args.T, "criterion": args.criterion,
               "phi0_deg": {"start": args.phi[0], "stop": args.phi[1], "step": args.phi[2],
                            "n": int(phi.size)},
               "gamma0_deg": {"start": args.gamma[0], "stop": args.gamma[1],
                              "step": args.gamma[2], "n": int(gam.size)},
               "cells": n, "counts": tab.counts(),
               "counts_by_criterion": {c: tab.counts(c) for c in
                                       (("eq21", "sustained") if both else ("eq21",))},
               "law_counts": lm.counts() if lm is not None else None,
               "boundary": [{"V": V, "gamma0_deg": [float(g) for g in gam],
                             "phi_b_deg": [None if math.isnan(b) else float(math.degrees(b))
                                           for b in map_boundary(tab, V)[1]]}
                            for V in Vs]}
        print_json("map", res, {"csv": args.out, "law_csv": law_out,
                                "plot": written[-1] if args.plot else None})
        return 0
    where = f"V = {', '.join(f'{v:g}' for v in Vs)} m/s, T = {args.T:g} s"
    if args.model == "speed-free":
        where += ", speed-free model"
    for c in ("eq21", "sustained") if both else ("eq21",):
        counts = tab.counts(c)
        mark = " (the 'class' column)" if both and c == args.criterion else ""
        print(f"{n} cells ({where}), criterion {c}{mark}: " +
              ", ".join(f"{k} {v}" for k, v in counts.items()))
    if both:
        differ = int(np.sum(tab.class_eq21 != tab.class_sustained))
        only = int(np.sum((tab.class_eq21 == "recovered") & (tab.class_sustained != "recovered")))
        print(f"  the criteria differ at {differ} cells (recovered by Eq. (21) but not "
              f"sustained: {only})")
    if lm is not None:
        print("with the recovery law: " + ", ".join(f"{k} {v}" for k, v in lm.counts().items()))
    print_written(written)
    return 0
