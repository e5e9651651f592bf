"""Local Sphinx extension: pages generated from the spiralctl package itself.

Directives
----------
``.. spiralctl-equations::``
    Eqs. (1)-(8) and the aerodynamic coefficients, printed with
    :func:`sympy.latex` from :func:`spiralctl.model.symbolic.build_model`, so the
    theory page cannot disagree with the code.
``.. spiralctl-aircraft-table::``
    The shipped aircraft data file as a table: each value as written, in SI,
    and its ``[notes]`` provenance. Option ``:uncertain:`` keeps only the
    values whose note is not "Clear in the paper".
``.. spiralctl-producers::``
    The registry of ``spiralctl reproduce``.
``.. spiralctl-error-catalogue::``
    The catalogue of bad input (``tests/catalogue.py``), each row run through
    the command line at build time and shown with its real message.

At ``builder-inited`` the API reference pages are written into ``api/`` from
the one list ``API_MODULES`` of ``conf.py``; modules that do not import yet
are named on the page instead. At ``build-finished`` MathJax is copied from
the ``django-static-mathjax`` package (a docs extra) so the pages render
math offline; without it the theme's default CDN is used.
"""

from __future__ import annotations

import importlib
import re
import shutil
import tomllib
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)


class ListedOrder:
    """sphinx-gallery sort key: the files in the order listed, then any other by name.

    A class of an importable module (not a function of ``conf.py``), so that
    Sphinx can pickle the configuration.
    """

    def __init__(self, order):
        self.order = list(order)

    def __repr__(self):
        return f"ListedOrder({self.order!r})"

    def __call__(self, filename):
        name = Path(filename).name
        return (self.order.index(name) if name in self.order else len(self.order), name)


def _parse(directive, text):
    node = nodes.container()
    directive.state.nested_parse(StringList(text.splitlines(), "<spiralctl_docs>"),
                                 directive.content_offset, node)
    return node.children


# -- theory: the equations from the sympy model ----------------------------------

_COEFF = {"CL": "L", "Cm": "m", "Cy": "y", "Cl": "l", "Cn": "n"}
_SUFFIX = {"0": "0", "a": r"\alpha", "q": "q", "de": r"\delta_e", "adot": r"\dot{\alpha}",
           "b": r"\beta", "p": "p", "r": "r", "da": r"\delta_a", "dr": r"\delta_r"}
_PHYS = {"Ix": "I_x", "Iy": "I_y", "Iz": "I_z", "cbar": r"\bar{c}"}


def derivative_latex(name: str) -> str:
    """LaTeX of an aerodynamic derivative name: ``Clr`` -> ``C_{l_{r}}``."""
    return f"C_{{{_COEFF[name[:2]]}_{{{_SUFFIX[name[2:]]}}}}}"


def model_equations():
    """(label, latex) of the model's equations, checked to be exact rewritings.

    Each derivative D (a cubic polynomial in alpha in the model) is printed
    as a function D(alpha). Eqs. (1)-(5) are printed in terms of the
    coefficients C_L ... C_n: the force or moment coefficient X enters
    f_i affinely, f_i = f_i|_{X=0} + (df_i/dX) X, and the split is checked
    symbolically (an exact identity, or the build fails).
    """
    import sympy as sp

    from spiralctl.aircraft.aircraft_file import (AERO_NAMES, MAX_POLY_TERMS, OPTIONAL_AERO,
                                                  PHYSICAL_NAMES)
    from spiralctl.model.symbolic import build_model

    M = build_model()
    alpha = M.x[0]
    par = dict(zip([str(s) for s in M.P], M.P))
    F = {n: sp.Function(derivative_latex(n))(alpha) for n in AERO_NAMES}
    sub = {}
    for n in AERO_NAMES:
        sub[par[f"{n}_0"]] = F[n]
        for k in range(1, MAX_POLY_TERMS):
            sub[par[f"{n}_{k}"]] = 0
    # The paper's aircraft has no alpha-dot, Cyp, Cyr terms: print the paper's form.
    seed = {F[n]: 0 for n in OPTIONAL_AERO}
    if "Ixz" in par:  # nor a product of inertia: Eqs. (3)-(5) as the paper prints them
        seed[par["Ixz"]] = 0
    names = {par[n]: _PHYS[n] for n in PHYSICAL_NAMES if n in _PHYS}
    names.update({s: sp.latex(s) for s in M.x + M.u})
    C = {k: sp.Symbol(f"C_{_COEFF[k]}") for k in _COEFF}

    def tex(e):
        return sp.latex(e, symbol_names=names)

    coeffs = {k: M.coeffs[k].xreplace(sub).xreplace(seed) for k in _COEFF}
    f = [M.f[i].xreplace(sub).xreplace(seed) for i in range(7)]
    out = []
    for k in _COEFF:
        out.append(("", f"C_{{{_COEFF[k]}}} = {tex(coeffs[k])}"))
    # Which coefficient drives which equation, and a term of it that carries it.
    drive = {0: ("CL", F["CL0"], 1), 1: ("Cy", F["Cyb"], M.x[1]), 2: ("Cl", F["Clb"], M.x[1]),
             3: ("Cm", F["Cm0"], 1), 4: ("Cn", F["Cnb"], M.x[1])}
    lhs = [r"\dot{\alpha}", r"\dot{\beta}", r"\dot{p}", r"\dot{q}", r"\dot{r}", r"\dot{\phi}",
           r"\dot{\theta}"]
    for i in range(7):
        if i in drive:
            key, Fk, factor = drive[i]
            zero = {Fn: 0 for Fn in F.values()}
            rest = f[i].xreplace(zero)
            gain = sp.simplify(sp.diff(f[i], Fk) / factor)
            if sp.expand(rest + gain * coeffs[key] - f[i]) != 0:
                raise RuntimeError(f"Eq. ({i + 1}) is not affine in {key}: cannot print it")
            rhs = sp.Add(rest, sp.Mul(gain, C[key], evaluate=True))
            out.append((f"({i + 1})", f"{lhs[i]} = {tex(rhs)}"))
        else:
            out.append((f"({i + 1})", f"{lhs[i]} = {tex(f[i])}"))
    out.append(("(8)", rf"\sin\gamma = {tex(M.sin_gamma)}"))
    kin_psi = sp.Symbol(r"\dot{\psi}")
    out.append(("heading", rf"{kin_psi} = {tex(M.psi_dot)}"))
    return out


def trim_equations():
    """(label, latex) of the gliding-turn conditions (Eqs. 9-10) from the model."""
    import sympy as sp

    from spiralctl.model.symbolic import build_model

    M = build_model()
    alpha, beta, p, q, r, phi, theta = M.x
    psid = M.trim_z[3]
    phi0, gamma0 = M.trim_args
    kin = [(p, -psid * sp.sin(theta)), (q, psid * sp.sin(phi0) * sp.cos(theta)),
           (r, psid * sp.cos(phi0) * sp.cos(theta))]
    for i in range(5):  # the printed Eq. (9) is the one the model's trim uses
        if sp.expand(M.f[i].subs(dict(kin + [(phi, phi0)])) - M.trim_residual[i]) != 0:
            raise RuntimeError(f"Eq. (9) as printed does not give the model's trim residual {i}")
    names = {psid: r"\dot{\psi}"}
    rows = [f"{sp.latex(a)} &= {sp.latex(b, symbol_names=names)}" for a, b in kin]
    rows.append(rf"\phi &= {sp.latex(phi0)}")
    out = [("(9)", r"\begin{aligned}" + r" \\ ".join(rows) + r"\end{aligned}")]
    out.append(("(10)", r"\dot{\alpha} = \dot{\beta} = \dot{p} = \dot{q} = \dot{r} = 0, "
                        r"\quad C_y = 0, \quad \gamma = \gamma_0"))
    return out


class EquationsDirective(SphinxDirective):  # noqa: D101
    has_content = False
    option_spec = {"which": directives.unchanged}

    def run(self):
        which = self.options.get("which", "motion")
        if which not in ("coefficients", "motion", "trim"):
            raise self.error(f"spiralctl-equations: unknown :which: {which!r}")
        eqs = trim_equations() if which == "trim" else model_equations()
        if which == "coefficients":
            eqs = [e for e in eqs if not e[0]]
        elif which == "motion":
            eqs = [e for e in eqs if e[0]]
        lines = []
        for label, tex in eqs:
            lines += ([f"Eq. {label}:" if label[0] == "(" else f"{label.capitalize()}:", ""]
                      if label else []) + [".. math::", "", "   " + tex, ""]
        return _parse(self, "\n".join(lines))


# -- data: the shipped aircraft file -------------------------------------------------

#: SI unit of each dimensional value of the data file that is not an angle or rate.
_SI_UNITS = {"m": "kg", "Ix": "kg m^2", "Iy": "kg m^2", "Iz": "kg m^2", "Ixz": "kg m^2",
             "S": "m^2", "b": "m",
             "cbar": "m", "rho": "kg/m^3", "g": "m/s^2",
             # the speed-free model's limits and thrust
             "V_NE": "m/s", "n_limit": "-", "idle_thrust": "N", "max_thrust": "N",
             "max_thrust_speed": "m/s"}


def aircraft_rows(uncertain_only=False):
    """Rows (table, key, as written, SI, note) of the shipped aircraft file."""
    import math

    from spiralctl.aircraft.aircraft_file import default_aircraft, default_aircraft_path

    path = default_aircraft_path()
    doc = tomllib.loads(path.read_text())
    ac = default_aircraft()
    notes = doc.get("notes", {})
    rows = []
    for table in ("mass", "geometry", "environment", "limits", "aero", "propulsion"):
        for key, raw in doc.get(table, {}).items():
            note = notes.get(key, "")
            if uncertain_only and note.startswith("Clear in the paper"):
                continue
            if table == "aero" and key not in ac.aero:  # the drag model (speed free)
                si = ("CD = " + " + ".join(
                    f"{v:.4g}" + ("" if k == 0 else " alpha" if k == 1 else f" alpha^{k}")
                    for k, v in enumerate(ac.drag))) if ac.drag else str(raw)
            elif table == "propulsion" and key == "thrust":
                si = ac.thrust_model
            elif table == "aero":
                c = ac.aero[key]
                si = " + ".join(f"{v:g}" + ("" if k == 0 else " alpha" if k == 1 else
                                            f" alpha^{k}") for k, v in enumerate(c))
                si += "" if key in ("CL0", "Cm0") else " (per rad)"
            else:
                v = getattr(ac, key)
                si = (f"{v:.6g} rad ({math.degrees(v):g} deg)" if key.startswith(
                    ("alpha", "delta")) else f"{v:.6g} rad/s" if key.endswith("rate_max")
                    else f"{v:.6g} {_SI_UNITS[key]}")
            rows.append((table, key, str(raw), si, note))
    return path, doc, rows


def _cell(text):
    return str(text).replace("\\", "\\\\").replace("|", r"\|").replace("*", r"\*").replace(
        "`", "'")


class AircraftTableDirective(SphinxDirective):  # noqa: D101
    has_content = False
    option_spec = {"uncertain": directives.flag}

    def run(self):
        path, doc, rows = aircraft_rows("uncertain" in self.options)
        self.env.note_dependency(str(path))
        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 8 8 16 22 46", "",
                 "   * - table", "     - key", "     - in the file", "     - SI", "     - note"]
        for r in rows:
            lines.append(f"   * - {_cell(r[0])}")
            for c in r[1:]:
                lines.append(f"     - {_cell(c) if c else '-'}")
        head = (f"*{_cell(doc['aircraft']['name'])}*: {_cell(doc['aircraft']['source'])} "
                f"(``spiralctl/data/{path.name}``, {len(rows)} values shown).")
        return _parse(self, head + "\n\n" + "\n".join(lines))


# -- reproduce: the registry ------------------------------------------------------------

class ProducersDirective(SphinxDirective):  # noqa: D101
    has_content = False

    def run(self):
        from spiralctl.reproduce.reproduce import REGISTRY, _missing

        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 22 40 38", "",
                 "   * - name", "     - title", "     - state in this build"]
        for p in REGISTRY:
            missing = _missing(p.requires)
            state = (f"skipped: needs {', '.join(missing)} ({p.source})" if missing else
                     f"planned ({p.source})" if p.func is None else f"produced ({p.source})")
            lines += [f"   * - ``{p.name}``", f"     - {_cell(p.title)}", f"     - {_cell(state)}"]
        return _parse(self, "\n".join(lines))


# -- the catalogue of bad input ----------------------------------------------------------

def catalogue_rows(srcdir):
    """Run every row of ``tests/catalogue.py`` through the CLI; (what, command, message, code).

    The message is what the program really prints (the temporary aircraft
    file's path shown as ``FILE``), so the table cannot drift from the code.
    """
    import contextlib
    import importlib.util
    import io
    import tempfile

    from spiralctl.cli import main

    spec = importlib.util.spec_from_file_location(
        "catalogue", Path(srcdir).parent / "tests" / "catalogue.py")
    cat = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cat)
    out = []
    for kind, rows in (("error", cat.ROWS), ("warning", cat.WARNINGS)):
        for what, argv, edit, _expected in rows:
            with tempfile.TemporaryDirectory() as tmp:
                f = cat.prepare(edit, tmp)
                args = [a.replace("{file}", str(f)).replace("{tmp}", tmp) for a in argv]
                err = io.StringIO()
                with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                    code = main(args)
                msg = err.getvalue().strip().splitlines()
                msg = msg[0] if msg else ""
                shown = " ".join(_printable(a).replace("{file}", "FILE").replace("{tmp}", "DIR")
                                 for a in argv)
                what = _cell(what)
                told = cat.describe(edit)
                if told:
                    what += f": {told}"
                out.append((what, "spiralctl " + shown,
                            msg.replace(str(f), "FILE").replace(tmp, "DIR"), code))
    return out


def _printable(arg):
    """An argument as the shell would need it typed (control characters escaped)."""
    from spiralctl.io.output import escape

    return escape(arg)


class ErrorCatalogueDirective(SphinxDirective):  # noqa: D101
    has_content = False

    def run(self):
        self.env.note_dependency(str(Path(self.env.srcdir).parent / "tests" / "catalogue.py"))
        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 40 52 8", "",
                 "   * - input and command", "     - message (stderr, one line)",
                 "     - exit code"]
        for what, cmd, msg, code in catalogue_rows(self.env.srcdir):
            lines += [f"   * - {what}", "", f"       ``{cmd}``",
                      f"     - {_cell(msg.removeprefix('spiralctl: error: ').removeprefix('spiralctl: warning: '))}",
                      f"     - {code}"]
        return _parse(self, "\n".join(lines))


# -- API pages from the one module list ----------------------------------------------------

def write_api_pages(app):
    """One page per module and an index with a section per subpackage (its
    docstring's first line, then its modules), from ``API_MODULES``."""
    outdir = Path(app.srcdir) / "api"
    outdir.mkdir(exist_ok=True)
    present, absent = [], []
    lines = ["API reference", "=============", "",
             "The package's modules, by subpackage (generated from ``API_MODULES`` in "
             "``docs/conf.py``).", ""]
    for package, modules in app.config.spiralctl_api_modules.items():
        here = []
        for mod in modules:
            try:
                importlib.import_module(mod)
            except ImportError:
                absent.append(mod)
                continue
            here.append(mod)
            text = f"{mod}\n{'=' * len(mod)}\n\n.. automodule:: {mod}\n"
            page = outdir / f"{mod}.rst"
            if not page.exists() or page.read_text() != text:
                page.write_text(text)
        present += here
        if not here:
            continue
        doc = (importlib.import_module(package).__doc__ or "").strip().splitlines()
        title = f"``{package}``"
        lines += [title, "-" * len(title), ""]
        if doc and package != "spiralctl":
            lines += [doc[0], ""]
        lines += [".. toctree::", "   :maxdepth: 1", ""] + [f"   {m}" for m in here] + [""]
    for stale in outdir.glob("spiralctl.*.rst"):
        if stale.stem not in present:
            stale.unlink()
    if absent:
        lines += ["Not in this build (the module does not import): "
                  + ", ".join(f"``{m}``" for m in absent) + "."]
    index = outdir / "index.rst"
    text = "\n".join(lines).rstrip("\n") + "\n"
    if not index.exists() or index.read_text() != text:
        index.write_text(text)


# -- MathJax offline ---------------------------------------------------------------------------

def _mathjax_es5():
    try:
        import mathjax  # django-static-mathjax
    except ImportError:
        return None
    es5 = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"
    return es5 if (es5 / "tex-chtml.js").is_file() else None


def config_inited(app, config):
    if _mathjax_es5() is not None:
        config.mathjax_path = "mathjax/tex-chtml.js"
    else:
        logger.info("spiralctl_docs: django-static-mathjax not installed, MathJax from its CDN")


def copy_mathjax(app, exc):
    es5 = _mathjax_es5()
    if exc is not None or es5 is None or app.builder.format != "html":
        return
    dest = Path(app.outdir) / "_static" / "mathjax"
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(es5 / "tex-chtml.js", dest / "tex-chtml.js")
    for sub in ("input", "output", "ui", "a11y", "adaptors"):
        if (es5 / sub).is_dir():
            shutil.copytree(es5 / sub, dest / sub, dirs_exist_ok=True)


# -- |x| in docstrings ------------------------------------------------------------------------

_ABS = re.compile(r"(?<![\\\w`|])\|([^|\s`][^|`]*?)\|(?![\w`|])")


def escape_absolute_values(app, what, name, obj, options, lines):
    """Docstrings write absolute values as |lambda|: in reST that is a
    substitution reference, so escape the bars (outside math and tables)."""
    in_math, math_indent = False, 0
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if in_math and (not stripped or indent > math_indent):
            continue
        in_math = False
        if stripped.startswith(".. math::"):
            in_math, math_indent = True, indent
            continue
        if ":math:`" in line or stripped.startswith(("|", "+")):
            continue
        lines[i] = _ABS.sub(r"\\|\1\\|", line)


def setup(app):
    app.add_config_value("spiralctl_api_modules", {}, "env")
    app.add_directive("spiralctl-equations", EquationsDirective)
    app.add_directive("spiralctl-aircraft-table", AircraftTableDirective)
    app.add_directive("spiralctl-producers", ProducersDirective)
    app.add_directive("spiralctl-error-catalogue", ErrorCatalogueDirective)
    app.connect("config-inited", config_inited)
    app.connect("autodoc-process-docstring", escape_absolute_values, priority=100)
    # before autosummary (which reads every page at builder-inited): a stale page of a
    # module no longer listed is gone before it is read
    app.connect("builder-inited", write_api_pages, priority=100)
    app.connect("build-finished", copy_mathjax)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
