"""Design reports: the paper's Section 4 for a designer's own task, as LaTeX, PDF, HTML, Markdown, Word.

A report is built in two steps.  A *view* (plain dicts, lists, strings and the
math objects :class:`Math` and :class:`Display`) is assembled from engine
results: model equations, Taylor coefficients, the systems solved, solutions,
witnesses, certificates, bound tables, the task graph and the pairwise matrix.
The view is then rendered by Jinja2 templates shipped in
``cas_plugin/report/templates`` -- one LaTeX and one HTML layout sharing a
partial per concept.

Safety: every string that reaches LaTeX passes the :func:`tex_escape` filter
(the LaTeX environment also escapes any plain string it prints, so a forgotten
filter cannot inject TeX); HTML is autoescaped.  Math is produced by SymPy's
``latex()`` from expressions that went through the whitelisted parser
(:func:`cas_plugin.model.expressions.parse_expression`), never from user text.
Outputs are deterministic and written atomically (temporary file in the target
folder, then ``os.replace``), so a failed render leaves the old report intact.

The package holds one concept per module, each layer importing only those
below it:

- :mod:`~cas_plugin.report.errors` -- :class:`ReportError`;
- :mod:`~cas_plugin.report.escape` -- LaTeX escaping, verdicts in words;
- :mod:`~cas_plugin.report.notation` -- math objects and the typesetting of polynomials;
- :mod:`~cas_plugin.report.mathml` -- LaTeX to MathML for HTML;
- :mod:`~cas_plugin.report.layouts` -- the Jinja2 environments of the layouts, :func:`render`;
- :mod:`~cas_plugin.report.outputs` -- PDF, Markdown and Word conversion, atomic writes;
- :mod:`~cas_plugin.report.builder` -- the report under construction and shared view helpers;
- :mod:`~cas_plugin.report.pair` -- the typesetting context of two models;
- :mod:`~cas_plugin.report.sentences` -- verdicts in words;
- :mod:`~cas_plugin.report.data_views` -- view blocks of the data level (Definitions 1-2);
- :mod:`~cas_plugin.report.views` -- view blocks of models, the coefficient tests and bounds;
- :mod:`~cas_plugin.report.paper` -- the paper reproduction;
- :mod:`~cas_plugin.report.graph` -- the task graph (layout, SVG, TikZ);
- :mod:`~cas_plugin.report.task` -- the task report;
- :mod:`~cas_plugin.report.jobs` -- the main job of ``cas-plugin report``.

The names below are re-exported here, so ``from cas_plugin.report import X`` works.
"""

from __future__ import annotations

from cas_plugin.report.builder import ViewBuilder, prose
from cas_plugin.report.data_views import data_distinguishability_block, data_identifiability_block
from cas_plugin.report.errors import ReportError
from cas_plugin.report.escape import TexSafe, tex_escape, verdict_words
from cas_plugin.report.graph import graph_block, graph_layout
from cas_plugin.report.jobs import default_job, default_task_path
from cas_plugin.report.layouts import FORMATS, TEMPLATE_DIR, html_environment, latex_environment, render
from cas_plugin.report.notation import LINE_BUDGET, Display, Math, Notation, typeset
from cas_plugin.report.outputs import (DEFAULT_FORMATS, compile_pdf, convert_html, latex_engine, pandoc_path,
                                       parse_formats, write_report)
from cas_plugin.report.paper import paper_report
from cas_plugin.report.sentences import distinguishability_sentence, identifiability_sentence
from cas_plugin.report.task import task_report
from cas_plugin.report.views import (TABLE1_COLUMNS, TABLE2_COLUMNS, bounds_block, distinguishability_block,
                                     identifiability_block, model_block)

__all__ = [
    "DEFAULT_FORMATS",
    "Display",
    "FORMATS",
    "LINE_BUDGET",
    "Math",
    "Notation",
    "ReportError",
    "TABLE1_COLUMNS",
    "TABLE2_COLUMNS",
    "TEMPLATE_DIR",
    "TexSafe",
    "ViewBuilder",
    "bounds_block",
    "compile_pdf",
    "convert_html",
    "data_distinguishability_block",
    "data_identifiability_block",
    "default_job",
    "default_task_path",
    "distinguishability_block",
    "distinguishability_sentence",
    "graph_block",
    "graph_layout",
    "html_environment",
    "identifiability_block",
    "identifiability_sentence",
    "latex_engine",
    "latex_environment",
    "model_block",
    "pandoc_path",
    "paper_report",
    "parse_formats",
    "prose",
    "render",
    "task_report",
    "tex_escape",
    "typeset",
    "verdict_words",
    "write_report",
]
