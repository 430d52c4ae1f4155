"""Sphinx extension: theorem-base verdicts rendered into documentation pages.

Enable it with ``extensions = ["cas_plugin.sphinx"]`` in ``conf.py``.  It adds
three directives::

    .. cas-plugin-model:: paper-A          (equations, verdict, bound table)
    .. cas-plugin-theorem:: paper-A paper-B (distinguishability: certificate or witness)
    .. cas-plugin-task:: tasks/peg.yaml     (graph figure, matrix, verdict, remedies)

Every verdict is *read* from a theorem base (:mod:`cas_plugin.base.store`),
never pasted: a page shows what the base holds when the docs are built.  The
base is the shipped one by default; ``cas_plugin_base`` in ``conf.py`` or the
``:base:`` option (relative to the document) names another file.  Each
directive records the base file (and the task file) with
``env.note_dependency``, so Sphinx re-reads exactly the pages that use a file
when that file changes.

Rendering goes through the report partials of :mod:`cas_plugin.report` (public
names only): the directive stores the report *view blocks* in a
:class:`~cas_plugin.sphinx.doctree.cas_plugin_view` node;
when the doctree is resolved, HTML builders get the HTML partials' output as a
raw HTML node, and every other builder (LaTeX in particular) gets docutils
nodes whose math is ``nodes.math``/``nodes.math_block`` from the same SymPy
LaTeX, never raw HTML.  ``:show-derivation:`` adds the Taylor coefficients, the
systems solved and the evidence.

A model, pair or task that is missing is a Sphinx warning located at the
directive's file and line (an error under ``sphinx-build -W``), not a crash.

Modules: :mod:`~cas_plugin.sphinx.directives` (the directives),
:mod:`~cas_plugin.sphinx.base` (the theorem bases read), :mod:`~cas_plugin.sphinx.blocks`
and :mod:`~cas_plugin.sphinx.tasks` (the view blocks of models, pairs and tasks),
:mod:`~cas_plugin.sphinx.html_output` (HTML) and :mod:`~cas_plugin.sphinx.doctree`
(the placeholder node and docutils nodes for other builders); this package
registers them (:func:`setup`).
"""

from __future__ import annotations

from pathlib import Path

from docutils import nodes

from cas_plugin.sphinx.blocks import NO_DATA_NOTE, model_blocks, theorem_blocks
from cas_plugin.sphinx.directives import CasPluginModel, CasPluginTask, CasPluginTheorem
from cas_plugin.sphinx.doctree import NODE_RENDERERS, cas_plugin_view
from cas_plugin.sphinx.html_output import CSS, render_html
from cas_plugin.sphinx.tasks import LEVELS_NOTE, task_blocks

__all__ = [
    "CasPluginModel",
    "CasPluginTask",
    "CasPluginTheorem",
    "LEVELS_NOTE",
    "NO_DATA_NOTE",
    "cas_plugin_view",
    "model_blocks",
    "render_html",
    "setup",
    "task_blocks",
    "theorem_blocks",
]


def _resolve(app, doctree, docname) -> None:
    """Replace every :class:`~cas_plugin.sphinx.doctree.cas_plugin_view` by the builder's output."""
    found = list(doctree.findall(cas_plugin_view))
    if not found:
        return
    html = app.builder.format == "html"
    for i, node in enumerate(found):
        if html:
            text = (CSS if i == 0 else "") + render_html(node["blocks"])
            node.replace_self(nodes.raw("", text, format="html"))
        else:
            container = nodes.container(classes=["cas-plugin"])
            for block in node["blocks"]:
                container += NODE_RENDERERS[block["kind"]](block)
            node.replace_self(container)


def _resolve_settings(app, config) -> None:
    """Make the file settings absolute (they are given relative to ``conf.py``)."""
    for name in ("cas_plugin_base", "cas_plugin_cache"):
        value = getattr(config, name)
        if value:
            setattr(config, name, str(Path(app.confdir, value).resolve()))


def setup(app):
    """Register the directives, the ``cas_plugin_*`` settings and the renderer.

    Settings: ``cas_plugin_base`` (theorem-base file relative to ``conf.py``;
    default the shipped base), ``cas_plugin_cache`` (where task verdicts missing
    from the base are cached; default the user base) and ``cas_plugin_show_derivation`` (default
    ``False``: derivations only where ``:show-derivation:`` asks).
    """
    from cas_plugin._version import __version__

    app.add_config_value("cas_plugin_base", None, "env", types=frozenset({str, type(None)}))
    app.add_config_value("cas_plugin_cache", None, "env", types=frozenset({str, type(None)}))
    app.add_config_value("cas_plugin_show_derivation", False, "env", types=frozenset({bool}))
    app.add_node(cas_plugin_view)
    app.add_directive("cas-plugin-model", CasPluginModel)
    app.add_directive("cas-plugin-theorem", CasPluginTheorem)
    app.add_directive("cas-plugin-task", CasPluginTask)
    app.connect("config-inited", _resolve_settings)
    app.connect("doctree-resolved", _resolve)
    # env_version: bump whenever the shape of the stored view blocks changes, so that Sphinx
    # discards environments pickled by an older version instead of rendering stale blocks
    return {"version": __version__, "env_version": 3, "parallel_read_safe": True,
            "parallel_write_safe": True}
