"""``spiralctl map``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.maps.map_run.run_map` and renders its
:class:`spiralctl.maps.map_run.MapRun` (``--json`` is its ``to_dict``), with the
progress bars and the files written.
"""

from __future__ import annotations

import math
import sys

from .common import (aircraft_arg, aircraft_from, batch_model_kw, check_writable, grid_args,
                     grid_cells, int_at_least_1, json_arg, path_arg, print_json, print_written,
                     progress_arg, progress_disabled, quiet_dask, scheduler_args,
                     scheduler_timeout_of, speeds_of, UsageError, write_csv)


class _Bars:
    """The progress bars of one map on stderr, one per part (``map``, ``law map``), each
    made at its first update and closed at the end; none at all when progress is
    disabled (:func:`progress_disabled`; tqdm is then not imported)."""

    def __init__(self, no_progress: bool, total: int):
        self.off, self.total, self.bars = progress_disabled(no_progress), total, {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for b in self.bars.values():
            b.close()
        return False

    def update(self, what: str, n: int):
        if self.off:
            return
        if what not in self.bars:
            from tqdm import tqdm

            for b in self.bars.values():  # the map is done when the law's map starts
                b.close()
            self.bars[what] = tqdm(file=sys.stderr, total=self.total, unit="cell", desc=what)
        self.bars[what].update(n)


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
    from ..errors import InputError
    from ..maps.map_run import run_map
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
    batch_model_kw(args, "map", law=args.law)
    ac = aircraft_from(args)
    timeout = scheduler_timeout_of(args, "map")
    if args.scheduler is not None:
        quiet_dask()
    with _Bars(args.no_progress, n) as bars:
        try:
            res = run_map(ac, Vs, args.phi, args.gamma, T=args.T, criterion=args.criterion,
                          model=args.model, law=args.law, workers=args.workers,
                          alpha_stall=None if args.alpha_stall is None
                          else math.radians(args.alpha_stall),
                          scheduler=args.scheduler, connect_timeout=timeout,
                          progress=bars.update)
        except InputError as e:
            raise UsageError(f"map: {e}") from None
    written = []
    if args.out:
        written.append(write_csv(args.out, res.table.columns(degrees=True)))
    if law_out:
        written.append(write_csv(law_out, res.law_map.columns(degrees=True)))
    if args.plot:
        written.append(_plot(res, args))
    if args.json:
        print_json("map", res.to_dict(), {"csv": args.out, "law_csv": law_out,
                                          "plot": written[-1] if args.plot else None})
        return 0
    print(res.to_text())
    print_written(written)
    return 0


def _plot(res, args):
    """The figure of --plot: the two maps with --law, a metric with --metric, else the
    classes; the path written."""
    if res.law_map is not None:
        from ..plotting.plotting import plot_law_map

        return plot_law_map(res.table, res.law_map, args.plot)
    if args.metric:
        from ..plotting.plotting import metric_map_figure, save

        return save(metric_map_figure(res.table, args.metric), args.plot)
    from ..plotting.plotting import plot_map

    return plot_map(res.table, args.plot)
