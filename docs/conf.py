"""Sphinx configuration of the cas_plugin documentation.

Build with ``sphinx-build -W -b html docs docs/_build/html`` (and ``-b latex``).
Verdicts on these pages come from the shipped theorem base through the
``cas_plugin.sphinx`` extension; the CLI reference, the catalogue pages and the
task pages are generated at build time (:mod:`docs._generate`), so none of them
can go stale.
"""

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))  # the package from this checkout
sys.path.insert(0, str(DOCS))

import cas_plugin  # noqa: E402

project = "cas_plugin"
author = "cas_plugin developers"
copyright = "cas_plugin developers"
release = version = cas_plugin.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax",
              "cas_plugin.sphinx"]

root_doc = "index"
exclude_patterns = ["_build"]
templates_path = []
html_theme = "alabaster"
# A code block shows _generate.HELP_WIDTH (88) characters without a scroll bar: alabaster's code
# font is 0.9 x 17px, a monospace glyph ~0.6em wide (~9.2px), so 88 characters need ~810px plus
# 2 x 30px padding of the block: the body (at most body_max_width, default 800px) needs 900px,
# and the page that plus 2 x 30px body padding and the 220px sidebar (default 940px).
html_theme_options = {"page_width": "1180px", "body_max_width": "900px"}
html_static_path = []

# numpydoc docstrings
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True  # "Attributes" as fields: dataclass fields are documented once
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the docstrings state the types; signatures stay readable
autodoc_default_options = {"members": True, "undoc-members": False}
# Field names such as ``path`` or ``verdict`` are attributes of several documented classes, so
# the type cross-references napoleon makes of them are ambiguous; only that kind of warning is
# silenced (missing verdicts, missing pages and broken markup still fail the -W build).
suppress_warnings = ["ref.python"]

# cas_plugin.sphinx: the shipped theorem base (library/theorem_base.sqlite)
cas_plugin_base = None
# verdicts the base lacks (task states combining several contacts, remedies) are computed once
# and cached here, inside the build folder, instead of in the user's theorem base
cas_plugin_cache = "_build/task_cache.sqlite"
cas_plugin_show_derivation = False

latex_documents = [("index", "cas_plugin.tex", r"cas\_plugin documentation", r"cas\_plugin developers",
                    "manual")]  # LaTeX markup: the underscore is escaped
# Computer Modern (no font package): compiles with texlive-latex-recommended alone
latex_elements = {"preamble": r"\usepackage{amsmath}", "fontpkg": ""}


def setup(app):
    from _generate import generate

    app.connect("builder-inited", lambda app: generate(Path(app.srcdir)))
