"""``spiralctl sweep``: its parser (:func:`add_parser`) and its run (:func:`run`).

It only parses, calls :func:`spiralctl.sweep.sweep_run.sweep_run` and renders its
:class:`spiralctl.sweep.sweep_run.SweepRun` (``--json`` is its ``to_dict``), with the
progress bar and the plot.
"""

from __future__ import annotations

import argparse
import math
import sys

from .common import (aircraft_arg, aircraft_from, batch_model_kw, check_writable, did_you_mean,
                     finite_float, grid_args, int_at_least_1, json_arg, path_arg, print_json,
                     print_written, progress_arg, progress_disabled, quiet_dask, range_arg,
                     scheduler_args, scheduler_timeout_of, speeds_of, suggest, UsageError)


def vary_arg(text: str):
    """argparse type: ``NAME=START:STOP:STEP`` (or ``NAME=VALUE``) for --vary."""
    from ..aircraft.aircraft_file import AERO_NAMES

    name, eq, rng = text.partition("=")
    if not eq or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=START:STOP:STEP, got {text!r}")
    name = name.strip()
    if name not in AERO_NAMES:
        raise argparse.ArgumentTypeError(
            f"unknown derivative {name!r}{did_you_mean(suggest(name, AERO_NAMES))} (one of "
            f"{', '.join(AERO_NAMES)})")
    return name, range_arg(rng)


def add_parser(sub):
    p = sub.add_parser("sweep", help="sensitivity of the non-recovery map to the derivatives",
                       description="Classify a grid of gliding turns (as 'spiralctl map') for "
                                   "many aircraft variants: a family in one derivative "
                                   "(--vary Cnb=0.04:0.09:0.005; repeat for one-at-a-time "
                                   "families in several) or Monte Carlo draws with every "
                                   "derivative scaled by 1 + U(-p, p) (--monte-carlo N "
                                   "--perturb p --seed S). Chunks run in-process, on a local "
                                   "process pool (--workers) or on a Dask cluster "
                                   "(--scheduler); each finished chunk is written at once "
                                   "as a CSV part in --out, and --resume continues an "
                                   "interrupted sweep. Prints the boundary of non-recovery "
                                   "at a few gamma0 per variant and the fraction recovered.")
    grid_args(p.add_argument_group("grid (as 'spiralctl map')"), p)
    aircraft_arg(p)
    v = p.add_argument_group("variants (default: the aircraft alone)")
    vx = v.add_mutually_exclusive_group()
    vx.add_argument("--vary", type=vary_arg, action="append", metavar="NAME=START:STOP:STEP",
                    help="a family: the constant term of derivative NAME [1/rad] at each "
                         "value of the range; repeat for several derivatives (one at a time)")
    vx.add_argument("--monte-carlo", type=int, metavar="N",
                    help="N random aircraft, each derivative scaled by 1 + U(-p, p)")
    v.add_argument("--perturb", type=finite_float, default=None, metavar="P",
                   help="relative half-width p of the Monte Carlo perturbation, in [0, 1) "
                        "(default 0.2)")
    v.add_argument("--seed", type=int, default=None, metavar="S",
                   help="seed of the Monte Carlo draws (default 0)")
    r = p.add_argument_group("execution and output")
    r.add_argument("--out", type=path_arg, metavar="DIR", required=True,
                   help="output directory: manifest.json and parts/part-NNNNNN.csv (one per "
                        "finished chunk; readable while the sweep runs)")
    r.add_argument("--resume", action="store_true",
                   help="continue the interrupted sweep in --out (same options)")
    ex = r.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=int_at_least_1("--workers"), default=0, metavar="N",
                    help="run the chunks on a local pool of N processes (default: in-process)")
    scheduler_args(ex, r)
    r.add_argument("--chunk-size", type=int_at_least_1("--chunk-size"), default=1024,
                   metavar="CELLS", help="cells per chunk (default 1024); part of the sweep's "
                                         "definition")
    r.add_argument("--plot", type=path_arg, metavar="FILE.png",
                   help="--vary: the boundary family; otherwise: the fraction of the variants "
                        "recovered over (phi0, gamma0) with boundary percentiles")
    progress_arg(r)
    json_arg(r)
    return p


def run(args):
    from ..sweep.sweep_run import sweep_run

    if args.monte_carlo is None and (args.perturb is not None or args.seed is not None):
        raise UsageError("sweep: --perturb and --seed need --monte-carlo")
    Vs = speeds_of(args, "sweep")
    ac = aircraft_from(args)
    model = batch_model_kw(args, "sweep").get("model", "constant-speed")
    if args.plot:
        check_writable(args.plot, "--plot", figure=True)
    bar = []  # made at the first progress call: no bar before an error of the setup

    def progress(n, total):
        if not bar:
            from tqdm import tqdm

            bar.append(tqdm(total=total, unit="cell", file=sys.stderr,
                            disable=progress_disabled(args.no_progress), desc="sweep",
                            smoothing=0.1))
        bar[0].update(n)

    timeout = scheduler_timeout_of(args, "sweep")
    if args.scheduler is not None:
        quiet_dask()
    try:
        rep = sweep_run(ac, Vs, args.phi, args.gamma, args.out, T=args.T,
                        criterion=args.criterion, model=model,
                        alpha_stall=None if args.alpha_stall is None
                        else math.radians(args.alpha_stall),
                        vary=args.vary, monte_carlo=args.monte_carlo, perturb=args.perturb,
                        seed=args.seed, chunk_size=args.chunk_size, workers=args.workers,
                        scheduler=args.scheduler, resume=args.resume, progress=progress,
                        connect_timeout=timeout)
    finally:
        if bar:
            bar[0].close()
    if args.plot:
        from ..plotting.plotting import plot_sweep

        plotted = plot_sweep(rep.result, args.plot, kind="family" if args.vary else "spread")
    if args.json:
        print_json("sweep", rep.to_dict(), {"out": args.out,
                                            "plot": plotted if args.plot else None})
        return 0
    print(rep.to_text())
    if args.plot:
        print_written([plotted])
    return 0
