"""``spiralctl reproduce``: its parser (:func:`add_parser`) and its run (:func:`run`)."""

from __future__ import annotations

from .common import (aircraft_arg, aircraft_from, json_arg, path_arg, print_json, progress_arg,
                     progress_disabled)


def add_parser(sub):
    p = sub.add_parser("reproduce", help="write every figure and table of the paper into a folder",
                       description="From the aircraft (default: the shipped Appendix A "
                                   "aircraft), write every figure and table of the paper's "
                                   "analysis that the installed modules can make into DIR, "
                                   "with an index.html that shows them (a figure whose module "
                                   "cannot be imported is listed there as skipped).")
    p.add_argument("--out", type=path_arg, metavar="DIR", default="spiralctl-reproduce",
                   help="output folder, created if missing (default: spiralctl-reproduce)")
    aircraft_arg(p)
    progress_arg(p)
    json_arg(p)
    return p


def run(args):
    from ..reproduce.reproduce import ReproduceError, reproduce

    rep = reproduce(args.out, aircraft=aircraft_from(args) if args.aircraft else None,
                    progress=not progress_disabled(args.no_progress))
    done = [o for o in rep.outcomes if o.files]
    skipped = [o for o in rep.outcomes if o.skipped]
    failed = ReproduceError("; ".join(f"{o.producer.name} failed: {o.error}"
                                      for o in rep.failed)) if rep.failed else None
    if args.json:  # (a failure is in the one JSON object; the error line follows on stderr)
        print_json("reproduce", {
            "time_s": rep.seconds, "outdir": str(rep.outdir),
            "producers": [{"name": o.producer.name, "title": o.producer.title,
                           "files": [str(f) for f in o.files], "skipped": o.skipped,
                           "error": o.error, "time_s": o.seconds} for o in rep.outcomes],
            **({"error": {"type": type(failed).__name__, "message": str(failed)}}
               if failed else {})},
            {"index": rep.index})
    else:
        print(f"wrote {len(rep.files)} files for {len(done)} figures/tables in "
              f"{rep.seconds:.1f} s; {len(skipped)} skipped (see the index)")
        print(f"wrote {rep.index}")
    if failed:
        raise failed
    return 0
