"""Sphinx configuration of the spiralctl documentation.

Build (warnings are errors, the gallery scripts run)::

    pip install ".[docs]"
    python -m sphinx -W -b html docs docs/_build/html

Every figure comes from code: the sphinx-gallery scripts in ``analysis/``
run at build time, and the theory, data and CLI pages are generated from
the package itself by the local extension ``docs/_ext/spiralctl_docs.py``.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))  # the package from this checkout
os.environ.setdefault("MPLBACKEND", "Agg")

project = "spiralctl"
author = "spiralctl developers"
copyright = "spiralctl developers"
try:
    from importlib.metadata import version as _v

    release = _v("spiralctl")
except Exception:  # pragma: no cover - not installed
    release = "unknown"
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
    "spiralctl_docs",
]

#: THE list of documented modules, by subpackage as the package is laid out (one
#: place): the API reference has a section per subpackage, its modules in this order.
#: A module that does not import (e.g. an optional dependency missing) is left out
#: of the API reference and named on the page; add new modules here.
API_MODULES = {
    "spiralctl.aircraft": ["spiralctl.aircraft.aircraft_file", "spiralctl.aircraft.cache"],
    "spiralctl.model": ["spiralctl.model.symbolic", "spiralctl.model.numeric",
                        "spiralctl.model.flight", "spiralctl.model.trim"],
    "spiralctl.analysis": ["spiralctl.analysis.simulate", "spiralctl.analysis.criteria",
                           "spiralctl.analysis.linear", "spiralctl.analysis.modes",
                           "spiralctl.analysis.hq", "spiralctl.analysis.compare_models",
                           "spiralctl.analysis.study", "spiralctl.analysis.reports"],
    "spiralctl.maps": ["spiralctl.maps.recovery", "spiralctl.maps.map_run", "spiralctl.maps.kernel",
                       "spiralctl.maps._kernel_build", "spiralctl.maps._kernel_jit"],
    "spiralctl.law": ["spiralctl.law.law", "spiralctl.law.rates", "spiralctl.law.case",
                      "spiralctl.law.pilot"],
    "spiralctl.sweep": ["spiralctl.sweep.variants", "spiralctl.sweep.store",
                        "spiralctl.sweep.executors", "spiralctl.sweep.cluster",
                        "spiralctl.sweep.summary", "spiralctl.sweep.sweep_run"],
    "spiralctl.jsbsim": ["spiralctl.jsbsim.fdm", "spiralctl.jsbsim.flight",
                         "spiralctl.jsbsim.importer", "spiralctl.jsbsim.crosscheck",
                         "spiralctl.jsbsim.crosscheck_run", "spiralctl.jsbsim.fleet",
                         "spiralctl.jsbsim.import_run"],
    "spiralctl.reproduce": ["spiralctl.reproduce.reproduce"],
    "spiralctl.plotting": ["spiralctl.plotting.plotting"],
    "spiralctl.io": ["spiralctl.io.output", "spiralctl.io.read", "spiralctl.io.csvfile"],
    "spiralctl.cli": ["spiralctl.cli"],
    "spiralctl": ["spiralctl.errors", "spiralctl.validate", "spiralctl.codes",
                  "spiralctl.cache_dir"],
}
spiralctl_api_modules = API_MODULES

exclude_patterns = ["_build", "**.ipynb_checkpoints", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip"]
templates_path = ["_templates"]

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

from spiralctl_docs import ListedOrder  # noqa: E402

#: The gallery in the order of the paper (and of ``spiralctl reproduce``'s index);
#: a script not listed comes after these, by file name.
GALLERY_ORDER = [
    "plot_fig2_flight_path.py",
    "plot_fig3_flow_of_events.py",
    "plot_fig4_spiral_dive.py",
    "plot_fig6_7_nonrecovery_maps.py",
    "plot_fig8_9_linear_models.py",
    "plot_python_control.py",
    "plot_control_linear_model.py",
    "plot_control_nlsys.py",
    "plot_fig_eq17_cs_speed_bank.py",
    "plot_law_recovery.py",
    "plot_cnb_sensitivity.py",
]


sphinx_gallery_conf = {
    "examples_dirs": ["../analysis"],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"__init__\.py|/noplot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": ListedOrder(GALLERY_ORDER),
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "abort_on_example_error": True,
    "show_memory": False,
}

html_theme = "pydata_sphinx_theme"
html_title = "spiralctl"
#: Pages whose equations, tables or command lines (up to about 100 characters)
#: need the full width: no right-hand page outline on them.
#: (Named one by one: the theme refuses a page matched by two patterns.)
WIDE_PAGES = (["index", "theory", "data", "model", "own_aircraft", "validation", "fleet",
               "reproduce", "errors", "cli", "auto_examples/index", "api/index"]
              + [f"auto_examples/{p.stem}" for p in (HERE.parent / "analysis").glob("plot_*.py")]
              + [f"api/{m}" for mods in API_MODULES.values() for m in mods])

html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": {"**": ["page-toc"], **{page: [] for page in WIDE_PAGES}},
    # The top bar in one row at 1280 px: the first pages, the rest under "More"
    # (the left sidebar lists every page).
    "header_links_before_dropdown": 3,
}
# The left sidebar lists every page (the theme's section navigation would be
# empty: all pages are top-level entries of the one toctree).
html_sidebars = {"**": ["sidebar-all-pages"]}
html_static_path = ["_static"]
html_css_files = ["spiralctl.css"]
html_show_sourcelink = False

# The package's docstrings cite the paper as "Eq. (N) in [1]_" with the
# footnote ``.. [1]`` once in the module docstring (house style): keep the
# label as written so that those references resolve on the module's page.
numpydoc_citation_re = r"(?!)"

# Docstrings write absolute values as |theta| (escaped for reST by
# docs/_ext/spiralctl_docs.py); the CLI help text, rendered by sphinx-argparse,
# does too, so those names are defined as their literal text.
rst_epilog = "\n".join(
    rf".. |{n}| replace:: \|{n}\|"
    for n in ("alpha", "beta", "gamma", "phi", "theta", "psi", "psi_dot", "p", "q", "r",
              "lambda", "delta_e", "delta_a", "delta_r")
)
smartquotes = False  # option names such as --V must stay as typed
