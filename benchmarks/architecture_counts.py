"""The architecture counts of the package: import cycles, private names used
across modules, functions over 120 and over 80 lines (the rules of
tests/test_architecture.py, which this runs on a source folder).

    python benchmarks/architecture_counts.py            # the installed package
    python benchmarks/architecture_counts.py some/spiralctl
    python benchmarks/architecture_counts.py -v         # and each violation
"""
import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _rules():
    spec = importlib.util.spec_from_file_location(
        "architecture_rules", HERE.parent / "tests" / "test_architecture.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (dataclasses look their module up)
    spec.loader.exec_module(mod)
    return mod


def main(argv):
    verbose = "-v" in argv
    args = [a for a in argv if a != "-v"]
    rules = _rules()
    root = Path(args[0]) if args else rules.package_root()
    report = rules.scan(root)
    for k, v in report.counts().items():
        print(f"{k}: {v}")
    if verbose:
        for c in sorted(report.cycles()):
            print("cycle:", " <-> ".join(c))
        for p in sorted(report.private):
            print("private:", p)
        for k in sorted(report.long(rules.LONG_LINES), key=lambda k: -report.lengths[k]):
            print(f"long: {k} {report.lengths[k]}")


if __name__ == "__main__":
    main(sys.argv[1:])
