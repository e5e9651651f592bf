"""``spiralctl sweep``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

import argparse
import math
import sys

from .common import (aircraft_arg, aircraft_from, batch_model_kw, check_writable, did_you_mean,
                     esc, finite_float, grid_args, grid_cells, int_at_least_1, json_arg, path_arg,
                     print_json, print_written, progress_arg, progress_disabled, quiet_dask,
                     range_arg, scheduler_args, scheduler_timeout_of, speeds_of, suggest,
                     UsageError)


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


def _sweep_spec(args):
    import numpy as np

    from ..errors import InputError
    from ..maps.recovery import grid
    from ..sweep.variants import SweepSpec, Variant, variants_monte_carlo, variants_vary

    from ..validate import check_size, range_count

    mc = args.monte_carlo is not None
    if not mc and (args.perturb is not None or args.seed is not None):
        raise UsageError("sweep: --perturb and --seed need --monte-carlo")
    Vs = speeds_of(args, "sweep")
    try:
        # Sizes from the arithmetic alone, checked before anything is built.
        n_grid = grid_cells(Vs, args)
        n_var = (1 + sum(range_count(*rg) for _name, rg in args.vary) if args.vary else
                 args.monte_carlo if mc and args.monte_carlo >= 1 else 1)
        check_size(n_var, "variants", "sweep variants")
        check_size(n_var * n_grid, "sweep_cells", f"sweep of {n_var} variant(s) x {n_grid} "
                                                  "cells")
        check_size(math.ceil(n_var * n_grid / args.chunk_size), "chunks",
                   f"sweep in chunks of {args.chunk_size} cells: chunks")
        phi = grid(*args.phi)
        gam = grid(*args.gamma)
        vary = [(name, grid(*rg)) for name, rg in (args.vary or [])]
    except InputError as e:
        raise UsageError(f"sweep: {e}") from None
    ac = aircraft_from(args)
    if vary:
        variants = [Variant("nominal")]
        seen = set()
        for name, values in vary:
            if name in seen:
                raise UsageError(f"sweep: --vary {name} given twice")
            seen.add(name)
            variants += variants_vary(ac, name, values)
    elif mc:
        variants = variants_monte_carlo(ac, args.monte_carlo,
                                        0.2 if args.perturb is None else args.perturb,
                                        0 if args.seed is None else args.seed)
    else:
        variants = [Variant("nominal")]
    crit = {"T": args.T, **batch_model_kw(args, "sweep")}
    if args.criterion != "eq21":  # (eq21 left implicit: the same definition as before)
        crit["criterion"] = args.criterion
    if args.alpha_stall is not None:
        crit["alpha_stall"] = math.radians(args.alpha_stall)
    return SweepSpec(ac, np.array(Vs), np.radians(phi), np.radians(gam),
                     variants=variants, criterion=crit, chunk_size=args.chunk_size)


def run(args):
    import time

    from tqdm import tqdm

    from ..sweep.executors import run_sweep
    from ..sweep.store import load

    spec = _sweep_spec(args)
    if args.plot:
        check_writable(args.plot, "--plot", figure=True)
    bar = []  # made at the first progress call: no bar before an error of the setup

    def progress(n):
        if not bar:
            bar.append(tqdm(total=spec.n_cells, unit="cell", file=sys.stderr,
                            disable=progress_disabled(args.no_progress), desc="sweep",
                            smoothing=0.1))
        bar[0].update(n)

    timeout = scheduler_timeout_of(args, "sweep")
    if args.scheduler is not None:
        quiet_dask()
    t0 = time.perf_counter()
    try:
        info = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                         resume=args.resume, progress=progress,
                         connect_timeout=timeout)
    finally:
        if bar:
            bar[0].close()
    wall = time.perf_counter() - t0
    res = load(args.out)
    where = (f"Dask cluster {args.scheduler}" if args.scheduler is not None else
             f"{args.workers} local worker processes" if args.workers else "this process")
    from ..sweep.summary import sweep_summary

    summary = sweep_summary(res, spec, [name for name, _rg in args.vary or ()])
    if args.plot:
        from ..plotting.plotting import plot_sweep

        plotted = plot_sweep(res, args.plot, kind="family" if args.vary else "spread")
    if args.json:
        out = {"aircraft": spec.aircraft.name, "variants": len(spec.variants),
               "cells_per_variant": spec.n_grid, "cells": spec.n_cells,
               "chunks": spec.n_chunks, "chunk_size": spec.chunk_size,
               "chunks_run": info["chunks_run"], "chunks_skipped": info["chunks_skipped"],
               "executor": where, "time_s": wall, "counts": res.counts()}
        out.update(summary)
        print_json("sweep", out, {"out": args.out, "plot": plotted if args.plot else None})
        return 0
    print(f"sweep: {len(spec.variants)} variant(s) x {spec.n_grid} cells = {spec.n_cells} "
          f"cells in {spec.n_chunks} chunks of <= {spec.chunk_size} ({info['chunks_run']} run on "
          f"{where} in {wall:.1f} s, {info['chunks_skipped']} already done) -> {esc(args.out)}")
    print("  classes: " + ", ".join(f"{k} {v}" for k, v in res.counts().items()))
    _print_sweep_summary(summary, spec)
    if args.plot:
        print_written([plotted])
    return 0


#: Most columns of the sweep's boundary table per block of text (wrapped beyond,
#: into blocks of equal size).
SWEEP_COLUMNS_PER_BLOCK = 13


#: At most this many gamma0 columns are printed; with more, an evenly spaced
#: subset (both ends included) is printed and the header says which.
SWEEP_MAX_COLUMNS = 26


def _cols9(values, spec=".4g"):
    return "".join(f"{v:>9{spec}}" if v is not None and math.isfinite(v) else f"{'-':>9}"
                   for v in values)


def _every_kth(m: int, most: int) -> list[int]:
    """Indices 0, k, 2k, ... and m - 1 with at most about `most` of them; k divides
    m - 1 when a divisor is near, so that the columns stay evenly spaced."""
    k0 = -(-(m - 1) // (most - 1))
    k = next((k for k in range(k0, 2 * k0 + 1) if (m - 1) % k == 0), k0)
    return sorted(set(range(0, m, k)) | {m - 1})


def _print_sweep_summary(summary, spec):
    nv = len(spec.variants)
    for d in summary["boundary"]:
        V, g = d["V_m_s"], d["gamma0_deg"]
        m = len(g)
        if m <= SWEEP_MAX_COLUMNS:
            pick = list(range(m))
            which = f"all {m} gamma0 of the grid"
        else:
            pick = _every_kth(m, SWEEP_MAX_COLUMNS)
            k = pick[1] - pick[0]
            which = (f"{len(pick)} of the {m} gamma0 of the grid (one in {k}"
                     f"{'' if (m - 1) % k == 0 else ', and the last'}); --json gives all")
        labels = list(d["phi_b_deg"])
        rows = [(lab, [d["phi_b_deg"][lab][j] for j in pick], ".4g") for lab in
                (labels if nv <= 25 else [])]
        tail = ""
        for name, sl in d.get("slope_deg_per_unit", {}).items():
            rows.append((f"d phi_b/d {name}", [round(sl[j], 1) + 0.0 if math.isfinite(sl[j])
                                               else math.nan for j in pick], ".1f"))
            tail = ("; slopes in deg per 1/rad, least squares over the family, '-' if a "
                    "member has none")
        for q, v in d.get("percentiles", {}).items():
            rows.append((f"percentile {q}", [v[j] for j in pick], ".4g"))
        w = max([len(r[0]) for r in rows] + [len("gamma0 [deg]")])
        print(f"  boundary of non-recovery phi_b [deg] at V = {V:g} m/s (smallest bank not "
              f"recovered; '-': none in the grid)")
        print(f"    ({which}{tail})")
        nblk = -(-len(pick) // SWEEP_COLUMNS_PER_BLOCK)
        step = -(-len(pick) // nblk)
        for b in range(0, len(pick), step):
            cols = slice(b, b + step)
            print(f"    {'gamma0 [deg]':<{w}}" + _cols9([g[j] for j in pick[cols]]))
            for label, vals, fmt in rows:
                print(f"    {label:<{w}}" + _cols9(vals[cols], fmt))
        f = d["fraction_recovered"]
        print(f"  fraction recovered at V = {V:g} m/s (of the cells with a trim and a verdict): "
              f"{f['all']:.4f} over all variants; per variant min {f['min']:.4f}, median "
              f"{f['median']:.4f}, max {f['max']:.4f}")
