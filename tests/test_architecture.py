"""The package's architecture, read from its source with :mod:`ast`.

Three rules, each over every module of ``spiralctl`` (the generated model
files, whose first line says ``GENERATED``, are left out):

1. No import cycle among the package's modules. An import is an edge from the
   importing module to the module it names, wherever the import statement
   sits (module level or inside a function: both count). ``from P import n``
   is an edge to ``P.n`` when that is a module, else to ``P`` itself; so a
   module importing a name re-exported by a package's ``__init__`` has an
   edge to that ``__init__``, and through the ``__init__``'s own imports to
   the modules it re-exports: a cycle is reported only when that chain
   really comes back. The implicit import of the parent packages (Python
   runs ``spiralctl/__init__.py`` before any submodule) is not an edge.
   A cycle is a strongly connected component of that graph, named by its
   sorted modules.
2. No use of another module's private name (leading underscore, not a
   dunder): neither ``from .x import _y`` nor ``x._y`` where ``x`` is bound
   to a module of the package by an import. A private *module* may be
   imported from its own subpackage only (``maps/kernel.py`` importing
   ``maps/_kernel_jit.py``).
3. No hand-written function (or method) longer than 120 lines, counted
   from its ``def`` line to its last line.

What cannot be removed yet is listed below, exactly: the test fails on a
violation not listed, and also on a listed entry that is no longer a
violation, so that the lists only shrink. ``python
benchmarks/architecture_counts.py`` prints the counts.
"""
from __future__ import annotations

import ast
import os
from dataclasses import dataclass, field
from pathlib import Path

#: Longest function allowed [lines].
MAX_LINES = 120
#: The length reported as a second count [lines].
LONG_LINES = 80

#: Cycles not removed yet (sorted module names of each strongly connected
#: component): none.
KNOWN_CYCLES: set = set()

#: Private names used across modules, as "importer: target.name": none.
KNOWN_PRIVATE: set = set()

#: Functions over MAX_LINES lines, as "module:qualified name": none.
KNOWN_LONG: set = set()


@dataclass
class Module:
    name: str            # dotted: spiralctl.maps.kernel
    path: Path
    is_package: bool
    tree: ast.Module


@dataclass
class Report:
    edges: dict = field(default_factory=dict)       # module -> set of modules
    private: set = field(default_factory=set)       # "importer: target.name"
    lengths: dict = field(default_factory=dict)     # "module:qualname" -> lines

    def cycles(self) -> set:
        return _components(self.edges)

    def long(self, limit: int = MAX_LINES) -> set:
        return {k for k, n in self.lengths.items() if n > limit}

    def counts(self) -> dict:
        return {"cycles": len(self.cycles()), "private-name imports": len(self.private),
                f"functions over {MAX_LINES} lines": len(self.long(MAX_LINES)),
                f"functions over {LONG_LINES} lines": len(self.long(LONG_LINES))}


def _generated(path: Path) -> bool:
    with open(path, encoding="utf-8") as fh:
        return fh.readline().lstrip('"').startswith("GENERATED")


def modules(root: Path, package: str = "spiralctl") -> dict:
    """Every hand-written module under `root` (the package's folder), by name."""
    found = {}
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        rel = Path(dirpath).relative_to(root)
        if rel != Path(".") and not (Path(dirpath) / "__init__.py").exists():
            dirnames[:] = []  # not a package (data)
            continue
        parts = [package, *([] if rel == Path(".") else rel.parts)]
        for f in sorted(filenames):
            if not f.endswith(".py"):
                continue
            path = Path(dirpath) / f
            if _generated(path):
                continue
            is_pkg = f == "__init__.py"
            name = ".".join(parts if is_pkg else [*parts, f[:-3]])
            found[name] = Module(name, path, is_pkg,
                                 ast.parse(path.read_text(encoding="utf-8"), str(path)))
    return found


def _all_names(root: Path, package: str) -> set:
    """Dotted names of every module, generated ones included (import targets)."""
    names = set()
    for path in root.rglob("*.py"):
        if "__pycache__" in path.parts:
            continue
        rel = path.relative_to(root).with_suffix("")
        parts = [package, *rel.parts]
        names.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _parent(name: str) -> str:
    return name.rpartition(".")[0]


def scan(root: Path | str, package: str = "spiralctl") -> Report:
    """The import graph, the private names used and the function lengths."""
    root = Path(root)
    mods = modules(root, package)
    every = _all_names(root, package)
    report = Report()

    def existing(name):  # the longest prefix of `name` that is a module
        while name and name not in every:
            name = _parent(name)
        return name

    for m in mods.values():
        here = m.name if m.is_package else _parent(m.name)
        edges = report.edges.setdefault(m.name, set())
        bound = {}  # local name -> module of the package

        def use(importer, target, name=None):
            if target != importer:
                edges.add(target)
            # a private module: from its own subpackage only
            for i, part in enumerate(target.split(".")):
                if _private(part) and _parent(target) != _parent(importer) \
                        and ".".join(target.split(".")[:i + 1]) != importer:
                    report.private.add(f"{importer}: {target}")
                    break
            if name is not None and _private(name) and target != importer:
                report.private.add(f"{importer}: {target}.{name}")

        for node in ast.walk(m.tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name == package or a.name.startswith(package + "."):
                        target = existing(a.name)
                        use(m.name, target)
                        if a.asname:
                            bound[a.asname] = target
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here
                    for _ in range(node.level - 1):
                        base = _parent(base)
                    base = f"{base}.{node.module}" if node.module else base
                else:
                    base = node.module or ""
                if not (base == package or base.startswith(package + ".")):
                    continue
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    if sub in every:
                        use(m.name, sub)
                        bound[a.asname or a.name] = sub
                    else:
                        use(m.name, existing(base), a.name)
        for node in ast.walk(m.tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in bound and _private(node.attr)):
                target = bound[node.value.id]
                sub = f"{target}.{node.attr}"
                if sub in every:
                    use(m.name, sub)
                elif target != m.name:
                    report.private.add(f"{m.name}: {target}.{node.attr}")
        _lengths(m.name, m.tree, "", report.lengths)
    return report


def _lengths(module, node, prefix, out):
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            qual = f"{prefix}{child.name}"
            if not isinstance(child, ast.ClassDef):
                out[f"{module}:{qual}"] = child.end_lineno - child.lineno + 1
            _lengths(module, child, qual + ".", out)
        else:
            _lengths(module, child, prefix, out)


def _components(edges: dict) -> set:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), set()
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.add(tuple(sorted(comp)))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def package_root() -> Path:
    import spiralctl

    return Path(spiralctl.__file__).parent


_REPORT = None


def _report() -> Report:
    global _REPORT
    if _REPORT is None:
        _REPORT = scan(package_root())
    return _REPORT


def _compare(found: set, known: set, what: str):
    new, stale = sorted(found - known), sorted(known - found)
    assert not new, f"new {what}: {new}"
    assert not stale, f"{what} listed as known but no longer found (remove them): {stale}"


def test_no_import_cycle():
    _compare(_report().cycles(), KNOWN_CYCLES, "import cycles")


def test_no_private_name_of_another_module():
    _compare(_report().private, KNOWN_PRIVATE, "private names used across modules")


def test_no_function_over_the_limit():
    _compare(_report().long(), KNOWN_LONG, f"functions over {MAX_LINES} lines")


def test_counts(capsys):
    counts = _report().counts()
    with capsys.disabled():
        print("\narchitecture:", ", ".join(f"{k} {v}" for k, v in counts.items()))
    assert counts["cycles"] == len(KNOWN_CYCLES)


def test_the_rules_see_what_they_should(tmp_path):
    """The scanner on a small package: a cycle through a function-level import,
    a private name, a private module from another subpackage, a long function."""
    pkg = tmp_path / "spiralctl"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import b\n    return b._x\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("from . import _c\nfrom .. import a\n_x = 1\n")
    (pkg / "sub" / "_c.py").write_text("def g():\n" + "    pass\n" * 130)
    (pkg / "d.py").write_text("from .sub import _c\nfrom .sub.b import _x\n"
                              "from . import f\n")
    r = scan(pkg)
    assert r.cycles() == {("spiralctl.a", "spiralctl.sub.b")}
    assert r.private == {"spiralctl.a: spiralctl.sub.b._x",
                         "spiralctl.d: spiralctl.sub._c",
                         "spiralctl.d: spiralctl.sub.b._x"}
    assert r.long() == {"spiralctl.sub._c:g"}


def test_no_public_name_is_a_submodule():
    """No public name of ``spiralctl`` is also the name of one of its modules or
    subpackages: importing a submodule binds its name on the package, and would
    replace (or be hidden by) the function."""
    import spiralctl

    root = package_root()
    subs = {p.stem for p in root.glob("*.py")} | {
        p.name for p in root.iterdir() if (p / "__init__.py").exists()}
    assert not set(spiralctl.__all__) & subs


_IMPORT_ORDERS = [
    "import spiralctl; import spiralctl.analysis.simulate, spiralctl.model.trim",
    "import spiralctl.analysis.simulate, spiralctl.model.trim; import spiralctl",
    "import spiralctl; spiralctl.simulate; import spiralctl.analysis.simulate",
    "from spiralctl.analysis import simulate; from spiralctl.model import trim; import spiralctl",
    "import spiralctl.cli, spiralctl.reproduce.reproduce; import spiralctl",
]


def test_simulate_and_trim_stay_functions():
    """``spiralctl.simulate`` and ``spiralctl.trim`` are the functions whatever was
    imported before, and stay so (checked twice), in fresh interpreters."""
    import subprocess
    import sys

    check = ("; import spiralctl as s, inspect; "
             "assert inspect.isfunction(s.simulate) and inspect.isfunction(s.trim); "
             "from spiralctl import simulate, trim; "
             "assert inspect.isfunction(simulate) and inspect.isfunction(trim); "
             "import spiralctl.analysis.simulate; "
             "assert inspect.isfunction(s.simulate) and inspect.isfunction(s.trim)")
    code = "\n".join(f"exec({(order + check)!r}, {{}})" for order in _IMPORT_ORDERS)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    import spiralctl
    import spiralctl.analysis.simulate
    import spiralctl.model.trim

    for _ in range(2):
        assert callable(spiralctl.simulate) and callable(spiralctl.trim)
        assert spiralctl.simulate is spiralctl.analysis.simulate.simulate
        assert spiralctl.trim is spiralctl.model.trim.trim


def test_pyproject_lists_every_subpackage():
    """``[tool.setuptools] packages`` names every folder of the package with an
    ``__init__.py`` (a subpackage left out would be missing from the wheel)."""
    import tomllib

    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    if not pyproject.exists():  # (an installed copy of the tests)
        import pytest

        pytest.skip("no pyproject.toml beside the tests")
    listed = set(tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["packages"])
    root = package_root()
    found = {".".join(("spiralctl",) + p.parent.relative_to(root).parts)
             for p in root.rglob("__init__.py") if "__pycache__" not in p.parts}
    data = {n for n in listed if n.startswith("spiralctl.data")}
    assert listed - data == found
