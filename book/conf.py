"""Sphinx configuration of the impedlib course book.

Do not run ``sphinx-build`` on ``book/`` directly: build with ``impedlib book build`` (see
``impedlib/course/book.py``), which stages the lessons with their cell tags into ``book/_generated/<variant>/``,
fetches MathJax once (npm's ``mathjax@3``) so formulas render with no network, executes the lessons into
the jupyter-cache and then calls ``sphinx-build -W -c book book/_generated/<variant> OUT``.

The build passes its choices through environment variables:

``IMPEDLIB_BOOK_VARIANT``   ``student`` (lectures/, exercise stubs) or ``instructor`` (solutions/, toggles)
``IMPEDLIB_BOOK_CACHE``     the jupyter-cache folder (execution results reused between builds)
``IMPEDLIB_BOOK_MATHJAX``   a folder holding ``mathjax/tex-chtml.js`` and its fonts and extensions
``IMPEDLIB_BOOK_TIMEOUT``   the per-cell execution timeout in seconds
``IMPEDLIB_BOOK_EXECUTE``   ``0`` for a preview without executing the lessons (no outputs, no figures)
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # autodoc imports the working tree's impedlib

VARIANT = os.environ.get("IMPEDLIB_BOOK_VARIANT", "student")
if VARIANT not in ("student", "instructor"):
    raise ValueError(f"IMPEDLIB_BOOK_VARIANT must be 'student' or 'instructor', got {VARIANT!r}")

_mathjax_dir = os.environ.get("IMPEDLIB_BOOK_MATHJAX", str(HERE / "_build" / ".mathjax" / "static"))
if not (Path(_mathjax_dir) / "mathjax" / "tex-chtml.js").is_file():
    raise RuntimeError(
        f"MathJax not found in {_mathjax_dir}/mathjax: build the book with 'impedlib book build', "
        "which installs npm's mathjax@3 there once"
    )

# -- project ---------------------------------------------------------------------------------------
project = "Impedance control: a course that grades itself"
author = "the impedlib course team"
copyright = "2026, the impedlib course team"
release = "0.1.0"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_togglebutton",
]
exclude_patterns = ["_docs/**", "**/.ipynb_checkpoints", "_build", "Thumbs.db", ".DS_Store"]
templates_path: list[str] = []

# -- MyST / notebooks ------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# "off" only for quick previews (impedlib book build --no-execute): pages without outputs
nb_execution_mode = "cache" if os.environ.get("IMPEDLIB_BOOK_EXECUTE", "1") != "0" else "off"
nb_execution_cache_path = os.environ.get("IMPEDLIB_BOOK_CACHE", str(HERE / "_build" / ".jupyter_cache"))
nb_execution_timeout = int(os.environ.get("IMPEDLIB_BOOK_TIMEOUT", "300"))
nb_execution_raise_on_error = True  # a lesson that fails fails the build
nb_execution_show_tb = True
nb_execution_allow_errors = False  # only cells tagged raises-exception may raise (the exercise stubs)
nb_merge_streams = True
# tracebacks (the exercise stubs' check cells) in plain ANSI colours: the ipythontb lexer trips on backticks
nb_render_error_lexer = "myst-ansi"
# Widgets: the staged notebooks render widget output as plain (static) figures; never load the
# widget manager from a CDN.
nb_ipywidgets_js: dict = {}
nb_mime_priority_overrides = [
    ("html", "application/vnd.jupyter.widget-view+json", None),
    ("html", "application/vnd.jupyter.widget-state+json", None),
]

# -- API reference ---------------------------------------------------------------------------------
# A name a package re-exports (impedlib.grading.SpecError is impedlib.grading.compare.SpecError) is
# documented on both pages, so Sphinx finds two targets for it; either is right, and it links one.
# Only that ambiguity is silenced: a missing target is still reported (with -n) and a failing lesson fails.
suppress_warnings = ["ref.python"]
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# types stay plain text: "(n,) array" must not become cross-references to whatever is named n
napoleon_use_param = False
napoleon_use_keyword = False

# -- HTML ------------------------------------------------------------------------------------------
html_theme = "sphinx_book_theme"
html_title = "Impedance control" + (" (instructor)" if VARIANT == "instructor" else "")
html_static_path = ["_static", _mathjax_dir]
html_css_files = ["impedlib.css"]
html_theme_options = {
    "home_page_in_toc": True,
    "use_download_button": True,
    "use_fullscreen_button": False,
    "use_repository_button": False,
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "announcement": (
        "Instructor edition: solutions are folded under each exercise." if VARIANT == "instructor" else ""
    ),
}
# one search box: the header's search button (the theme's default sidebar adds a second search field)
html_sidebars = {"**": ["navbar-logo.html", "icon-links.html", "sbt-sidebar-nav.html"]}
html_context = {"default_mode": "light"}  # pydata theme: a mode, or it logs a console error
html_last_updated_fmt = None
html_show_sourcelink = False

# MathJax ships with the book (see IMPEDLIB_BOOK_MATHJAX above): a path relative to _static.
mathjax_path = "mathjax/tex-chtml.js"
# fonts and TeX extensions load from beside tex-chtml.js (MathJax finds its own folder), never a CDN
mathjax3_config = {"tex": {"tags": "ams"}}


# -- warnings --------------------------------------------------------------------------------------
# The build runs with -W: a broken cross-reference or a failing lesson fails it. Formatting problems
# inside the library's docstrings (RST that numpydoc accepts but docutils frowns on, an object
# documented twice) are reported, but do not fail the book unless IMPEDLIB_BOOK_STRICT_DOCSTRINGS=1.
STRICT_DOCSTRINGS = os.environ.get("IMPEDLIB_BOOK_STRICT_DOCSTRINGS", "") not in ("", "0")


def _location_text(record) -> str:
    from sphinx.util.logging import get_node_location

    loc = getattr(record, "location", None)
    if loc is None:
        return ""
    if isinstance(loc, tuple):
        return str(loc[0])
    if isinstance(loc, str):
        return loc
    try:
        return get_node_location(loc) or ""
    except Exception:  # noqa: BLE001 - a location we cannot read is not a docstring
        return ""


class _DocstringWarningsNotFatal:
    """A logging filter: prints docstring warnings with a marker and keeps them out of -W's count."""

    def filter(self, record) -> bool:
        import logging

        if record.levelno < logging.WARNING:
            return True
        text = record.getMessage()
        where = _location_text(record)
        if "docstring of " in where or text.startswith("duplicate object description"):
            sys.stderr.write(f"docstring warning (not fatal): {where}: {text}\n")
            return False
        return True


def _install_docstring_filter(app) -> None:
    import logging

    from sphinx.util.logging import NAMESPACE, WarningStreamHandler

    for handler in logging.getLogger(NAMESPACE).handlers:
        if isinstance(handler, WarningStreamHandler):
            handler.filters.insert(0, _DocstringWarningsNotFatal())


# Docstrings write magnitudes as |Z(j omega)| (plain text reads well in help()); in RST a bar pair is a
# substitution reference, so bars outside inline literals and roles are escaped for the book.
_BARS = re.compile(r"(``.*?``|:\w+:`[^`]*`|`[^`]*`)|\|")


def _escape_bars(app, what, name, obj, options, lines) -> None:
    for i, line in enumerate(lines):
        if "|" in line and not line.lstrip().startswith(">>>"):
            lines[i] = _BARS.sub(lambda m: m.group(1) or "\\|", line)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
    if not STRICT_DOCSTRINGS:
        _install_docstring_filter(app)
