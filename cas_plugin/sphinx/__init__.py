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

Rendering goes through the report partials of :mod:`cas_plugin.report`: the
directive stores the report *view blocks* in a :class:`cas_plugin_view` node;
when the doctree is resolved, HTML builders get the HTML partials' output as a
raw HTML node, and every other builder (LaTeX in particular) gets docutils
nodes whose math is ``nodes.math``/``nodes.math_block`` from the same SymPy
LaTeX, never raw HTML.  ``:show-derivation:`` adds the Taylor coefficients, the
systems solved and the evidence.

A model, pair or task that is missing is a Sphinx warning located at the
directive's file and line (an error under ``sphinx-build -W``), not a crash.
"""

from __future__ import annotations

import os
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

__all__ = [
    "CasPluginModel",
    "CasPluginTask",
    "CasPluginTheorem",
    "cas_plugin_view",
    "setup",
]

logger = logging.getLogger(__name__)

_CSS = """<style>
.cas-plugin .display{display:flex;align-items:center;margin:.6rem 0;overflow-x:auto}
.cas-plugin .display .m{flex:1}.cas-plugin .display .eqno{padding-left:1rem;color:#444}
.cas-plugin table{border-collapse:collapse;margin:.6rem 0}
.cas-plugin th,.cas-plugin td{border:1px solid #ddd;padding:.2rem .6rem;text-align:left}
.cas-plugin table.eqs,.cas-plugin table.eqs td{border:none;padding:.12rem 0}
.cas-plugin table.eqs td.lhs{text-align:right;padding-right:.25em}
.cas-plugin .verdict{font-weight:bold}
.cas-plugin .v-distinguishable,.cas-plugin .v-globally_identifiable,
.cas-plugin .v-feasible{color:#0a5d00}
.cas-plugin .v-indistinguishable,.cas-plugin .v-unidentifiable,
.cas-plugin .v-infeasible{color:#9b1c1c}
.cas-plugin .v-inconclusive,.cas-plugin .v-locally_identifiable{color:#8a5a00}
.cas-plugin .note{font-style:italic;color:#444}
.cas-plugin .data-level{border-left:3px solid #7a9cc6;padding-left:.9rem;margin:1rem 0}
.cas-plugin .differs-box,.cas-plugin tr.differs td{background:#fff4dc}
.cas-plugin .differs-box{border:1px solid #e0b85a;padding:.2rem .8rem}
</style>"""


class cas_plugin_view(nodes.General, nodes.Element):  # noqa: N801 - docutils node naming
    """Placeholder for rendered results; ``node["blocks"]`` holds report view blocks.

    Replaced when the doctree is resolved (:func:`_resolve`), by raw HTML for
    HTML builders and by docutils nodes otherwise.
    """


# --------------------------------------------------------------------------- the report adapter
# The one place that knows the report module's view builders (the switch point of the brief).

def _report():
    from cas_plugin import report

    return report


def _view_builder(env):
    """The report ``_Builder`` of the document being read: equation numbers run across a page."""
    key = "cas_plugin_builder"
    if key not in env.temp_data:
        env.temp_data[key] = _report()._Builder()
    return env.temp_data[key]


def _columns(table: int):
    """The bound-table columns of the paper's Table 1 or 2 (Section 5), as the reports use."""
    r = _report()
    return getattr(r, f"TABLE{table}_COLUMNS", None) or getattr(r, f"_T{table}_COLUMNS")


def _paragraph(*parts) -> dict:
    return _report()._text(*parts)


def _verdict_words(value) -> str:
    return str(getattr(value, "value", value)).replace("_", " ")


def _evidence_paragraph(result, origin: str) -> dict:
    second = result.second_point or {}
    agrees = ""
    if second.get("seed") is not None:
        agrees = f"; second point (seed {second['seed']}) agrees: {second.get('agrees')}"
    text = (f"Evidence: {origin}; mode {result.mode}, backend {result.backend}, "
            f"seed {result.seed}{agrees}. {result.probability}")
    data = getattr(result, "data", None)
    if data is not None:  # the data level (Definitions 1-2) has its own random points
        second = data.second_point or {}
        text += (f" Data level: backend {data.backend}, seed {data.seed}"
                 + (f"; second point (seed {second['seed']}) agrees: {second.get('agrees')}"
                    if second.get("seed") is not None else "") + f". {data.probability}")
    return _paragraph(text)


def model_blocks(env, model, result, origin: str, derivation: bool) -> list[dict]:
    """View blocks of ``.. cas-plugin-model::``: equations, verdict and the bound table.

    The verdict is shown at both levels: the paper's Taylor-coefficient test (Definition 4)
    and what sensor data can tell (Definition 2, a ``data_identifiability`` block), with the
    reasons where the two differ.  A stored result without a data level shows only the first.

    Parameters
    ----------
    env : sphinx.environment.BuildEnvironment
        Only its ``temp_data`` is used (equation numbers run across a page).
    model : ContactModel
    result : IdentifiabilityResult or None
    origin : str
        Where the result comes from (shown with the evidence).
    derivation : bool
        Add the Taylor coefficients, system (11), its solutions and the evidence.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> blocks = model_blocks(SimpleNamespace(temp_data={}), m, identifiability(m), "engine",
    ...                       derivation=False)
    >>> [b["kind"] for b in blocks]
    ['heading', 'paragraph', 'display', 'verdict', 'parameters', 'data_identifiability', 'bounds']
    >>> blocks[3]["verdict"], blocks[5]["verdict"]
    ('locally_identifiable', 'locally_identifiable')
    >>> page = render_html(blocks)
    >>> "Verdict: locally identifiable" in page, "Sensor data: locally identifiable" in page
    (True, True)
    """
    r = _report()
    b = _view_builder(env)
    full = r.model_block(b, model, "a", "Model")
    if derivation:
        blocks = [full]
    else:  # the model's own equations only; the Taylor coefficients belong to the derivation
        blocks = [{"kind": "heading", "title": f"{model.name}: {model.title}" if model.title
                   else model.name},
                  _paragraph(*_model_intro(full)),
                  {"kind": "display", "d": full["equations"]}]
    if result is None:
        return blocks
    ident = r.identifiability_block(b, model, result, origin)
    if derivation:
        blocks += [ident, _evidence_paragraph(result, origin)]
    else:
        ident_params = {"kind": "parameters", "rows": ident["parameters"] + ident["quantities"]}
        blocks += [_verdict_paragraph(result.verdict.value,
                                      r.identifiability_sentence(model.name, result)),
                   ident_params]
        if ident.get("data") is not None:  # what sensor data can tell (Definition 2)
            blocks.append(ident["data"])
    if ident.get("data") is None:
        blocks.append(_paragraph(NO_DATA_NOTE))
    row = dict(result.bounds, nu=result.nu, nu_certificate=result.nu_certificate)
    blocks.append(r.bounds_block(f"Bounds of the number of equations for {model.name} "
                                 "(paper Section 5, Table 1 columns)",
                                 _columns(1),
                                 {model.name: {"ours": row, "paper": None}}))
    return blocks


NO_DATA_NOTE = ("The theorem base holds no data-level verdict for this result (it was stored by an "
                "older engine): only the Taylor-coefficient test is shown.")


def _model_intro(block: dict) -> list:
    parts = []
    if block["description"]:
        parts.append(block["description"] + " ")
    if block["source"]:
        parts.append(f"Source: {block['source']}. ")
    parts += ["Sensors ", block["sensors"], "; unknown parameters ", block["parameters"]]
    if block["known"]:
        parts.append(", of which known ")
        for i, k in enumerate(block["known"]):
            parts += ([", "] if i else []) + [k]
    parts.append(".")
    return parts


def _verdict_paragraph(verdict: str, sentence: str) -> dict:
    return {"kind": "verdict", "verdict": verdict, "text": sentence}


def theorem_blocks(env, model_a, model_b, result, origin: str, derivation: bool) -> list[dict]:
    """View blocks of ``.. cas-plugin-theorem::``: system (10), certificates or witness, verdict.

    The distinguishability block carries the data level (Definition 1) beside the coefficient
    test (Definition 3): per direction a certificate or a witness map with its proof, and the
    reasons where the two tests differ.

    The parameters are those of :func:`model_blocks`, with the two models and their
    :class:`~cas_plugin.engine.results.DistinguishabilityResult`; ``derivation`` adds both
    models (equations and Taylor coefficients) and the evidence.
    """
    r = _report()
    b = _view_builder(env)
    blocks = []
    if derivation:
        blocks += [r.model_block(b, model_a, "a", "Model A"),
                   r.model_block(b, model_b, "b", "Model B")]
    block = r.distinguishability_block(b, model_a, model_b, result, origin)
    blocks.append(block)
    if block.get("data") is None:
        blocks.append(_paragraph(NO_DATA_NOTE))
    row = dict(result.bounds, nu=result.nu, nu_certificate=result.nu_certificate)
    blocks.append(r.bounds_block(f"Bounds of the number of equations for {model_a.name} / "
                                 f"{model_b.name} (paper Section 5, Table 2 columns)",
                                 _columns(2),
                                 {f"{model_a.name} / {model_b.name}": {"ours": row,
                                                                     "paper": None}}))
    if derivation:
        blocks.append(_evidence_paragraph(result, origin))
    return blocks


# --------------------------------------------------------------------------- the theorem base

_BASES: dict = {}


def _open_base(path: Path | None):
    """A read-only :class:`~cas_plugin.base.store.TheoremBase`, cached per process and file.

    The cache key holds the process id (a SQLite connection must not cross a
    fork, and parallel reads fork) and the file's modification time (a rebuilt
    base is reopened).
    """
    from cas_plugin.base.store import TheoremBase, shipped_base_path

    target = shipped_base_path() if path is None else path
    stamp = target.stat().st_mtime_ns if target.exists() else None
    key = (os.getpid(), str(target), stamp)
    if key not in _BASES:
        for old in [k for k in _BASES if k[:2] == key[:2]]:  # the file changed: drop the old one
            _BASES.pop(old).close()
        _BASES[key] = TheoremBase.open(path, user=False) if path is None else TheoremBase.open(
            path)
    return _BASES[key]


def _model_of(tb, name: str):
    """The :class:`~cas_plugin.model.contact_model.ContactModel` stored in the base under ``name``."""
    from cas_plugin.model.contact_model import model_from_mapping, yaml_safe_load

    info = tb.model_info(name)
    return model_from_mapping(yaml_safe_load(info["text"]), path=info.get("path"))


# --------------------------------------------------------------------------- directives

class _Directive(SphinxDirective):
    """Shared by the three directives: base resolution, dependencies, warnings."""

    option_spec = {"base": directives.unchanged_required, "show-derivation": directives.flag}

    def base_path(self) -> Path | None:
        option = self.options.get("base")
        if option:
            return Path(self.env.relfn2path(option)[1])
        configured = self.config.cas_plugin_base  # absolute: see _resolve_settings
        return Path(configured) if configured else None

    def cache_path(self) -> Path | None:
        configured = self.config.cas_plugin_cache
        return Path(configured) if configured else None

    @property
    def derivation(self) -> bool:
        return "show-derivation" in self.options or bool(self.config.cas_plugin_show_derivation)

    def open_base(self):
        from cas_plugin.errors import TheoremBaseError

        path = self.base_path()
        try:
            tb = _open_base(path)
        except TheoremBaseError as exc:
            if path is not None:
                self.env.note_dependency(str(path))
            self.warn(f"cannot open the theorem base: {exc}")
            return None
        for p in tb.paths:
            self.env.note_dependency(str(p))
        return tb

    def warn(self, message: str) -> list:
        logger.warning(f"cas-plugin: {message}", location=self.get_location(),
                       type="cas_plugin", subtype="missing")
        return []

    def no_result(self, entry, what: str) -> dict:
        """The block shown when the base holds no result; a warning unless the row is an
        honest ``inconclusive`` (the budget ran out when the base was built)."""
        if entry is not None and entry.status == "inconclusive":
            return _verdict_paragraph("inconclusive", f"The {what} is inconclusive: "
                                      f"{entry.reason}.")
        reason = ("nothing is stored" if entry is None
                  else f"the stored row is {entry.status}: {entry.reason}")
        self.warn(f"no result for the {what} in the theorem base ({reason})")
        return _paragraph(f"No result is stored for the {what} ({reason}).")

    def view(self, blocks: list[dict]) -> list:
        node = cas_plugin_view()
        node["blocks"] = blocks
        self.set_source_info(node)
        return [node]

    def origin(self, tb) -> str:
        return "theorem base " + ", ".join(Path(p).name for p in tb.paths)


class CasPluginModel(_Directive):
    """``.. cas-plugin-model:: NAME``: a model's equations, identifiability verdict and bounds."""

    required_arguments = 1

    def run(self):
        tb = self.open_base()
        if tb is None:
            return []
        name = self.arguments[0]
        try:
            model = _model_of(tb, name)
            entry = tb.entry(name)
        except KeyError as exc:
            return self.warn(str(exc.args[0]))
        result = None if entry is None else entry.result()
        blocks = model_blocks(self.env, model, result, self.origin(tb), self.derivation)
        if result is None:
            blocks.append(self.no_result(entry, f"identifiability of {name}"))
        return self.view(blocks)


class CasPluginTheorem(_Directive):
    """``.. cas-plugin-theorem:: A B``: distinguishability with its certificate or witness."""

    required_arguments = 2
    option_spec = dict(_Directive.option_spec, given=directives.unchanged)

    def run(self):
        tb = self.open_base()
        if tb is None:
            return []
        a, b = self.arguments
        given = self.options.get("given") or None
        try:
            models = {n: _model_of(tb, n) for n in (a, b)}
            entry = tb.entry(a, b, given)
        except KeyError as exc:
            return self.warn(str(exc.args[0]))
        result = None if entry is None else entry.result()
        if result is None:
            return self.view([self.no_result(entry, f"distinguishability of {a} and {b}"
                                             + (f" given {given}" if given else ""))])
        first, second = (models[result.model_a], models[result.model_b]) if (
            result.model_a in models and result.model_b in models) else (models[a], models[b])
        return self.view(theorem_blocks(self.env, first, second, result, self.origin(tb),
                                        self.derivation))


class CasPluginTask(_Directive):
    """``.. cas-plugin-task:: path/to/task.yaml``: graph, pairwise matrix, verdict, remedies."""

    required_arguments = 1
    option_spec = dict(_Directive.option_spec, pairs=lambda v: directives.choice(
        v, ("all", "adjacent")))

    def run(self):
        from cas_plugin.errors import CasPluginError

        rel, path = self.env.relfn2path(self.arguments[0])
        self.env.note_dependency(rel)
        if not Path(path).is_file():
            return self.warn(f"no task file {self.arguments[0]!r} (looked for {path})")
        tb = self.open_base()
        if tb is None:
            return []
        try:
            blocks = task_blocks(Path(path), tb, self.options.get("pairs", "all"),
                                 self.cache_path())
        except CasPluginError as exc:
            return self.warn(f"task {self.arguments[0]!r}: {exc}")
        return self.view(blocks)


# --------------------------------------------------------------------------- tasks

def task_blocks(path: Path, tb, pairs: str, cache: Path | None = None) -> list[dict]:
    """View blocks of a task: graph figure, pairwise matrix, verdict and remedies.

    The analysis is :mod:`cas_plugin.task`'s (its result's ``to_dict()``), read
    from the base ``tb`` and computing-then-caching only what the base lacks.
    """
    data = _task_analysis(path, tb, pairs, cache)
    states = [s["name"] for s in data["states"]]
    blocks = [{"kind": "heading", "title": f"Task {data['name']}"}]
    if data.get("title") or data.get("description"):
        blocks.append(_paragraph(" ".join(x for x in (data.get("title"), data.get("description"))
                                          if x)))
    blocks.append({"kind": "graph", "states": states,
                   "edges": [tuple(e) for e in data["transitions"]]})
    blocks.append(_paragraph(LEVELS_NOTE))
    blocks.append({"kind": "states", "rows": [
        {"name": s["name"], "models": ", ".join(s.get("models", [])),
         "verdict": s.get("identifiability"), "coefficient": s.get("coefficient")}
        for s in data["states"]]})
    blocks.append({"kind": "matrix", "states": states, "cells": data["matrix"]})
    if data.get("differences"):
        blocks.append({"kind": "differences", "rows": data["differences"]})
    blocks.append(_verdict_paragraph(data["feasibility"], _task_sentence(data)))
    if data.get("remedies"):
        blocks.append({"kind": "remedies", "rows": data["remedies"]})
    return blocks


LEVELS_NOTE = ("Decisions (feasibility, the matrix and the remedies) follow what sensor data can "
               "tell (the paper's Definitions 1-2); the Taylor-coefficient verdicts "
               "(Definitions 3-4) are shown beside them, with the reasons where they differ.")


def _task_sentence(data: dict) -> str:
    text = f"Task {data['name']} is {data['feasibility']}"
    if data["reasons"]:
        text += ": " + "; ".join(data["reasons"])
    classes = [c for c in data["classes"] if len(c) > 1]
    if classes:
        text += "; states that cannot be told apart: " + "; ".join(
            "{" + ", ".join(c) + "}" for c in classes)
    return text + "."


def _task_analysis(path: Path, tb, pairs: str, cache: Path | None) -> dict:
    """The task analysis as plain data -- the single switch point onto :mod:`cas_plugin.task`.

    Verdicts are read from ``tb``; those it lacks (states combining several
    contacts, remedies) are computed by the engine and cached in ``cache``
    (default: the user theorem base), never in ``tb``.

    Returns a mapping with ``name``, ``title``, ``description``, ``states``
    (``name``, ``models``, ``identifiability`` -- the data level, Definition 2 --
    and ``coefficient``, Definition 4), ``transitions`` (pairs of state names),
    ``matrix`` (state -> state -> data-level verdict or ``None``), ``classes``,
    ``feasibility``, ``remedies`` (``target``, ``text``) and ``differences``
    (``target``, ``data``, ``coefficient``, ``reasons``: the states and pairs where
    the two levels differ).
    """
    from cas_plugin.base.store import Store, TheoremBase, user_base_path
    from cas_plugin.task.analysis import analyse_task
    from cas_plugin.task.spec import load_task
    from cas_plugin.task.verdicts import VerdictSource

    writable = Store(user_base_path() if cache is None else cache, writable=True)
    layered = TheoremBase([Store(p) for p in tb.paths] + [writable], write_path=writable.path,
                          write_store=writable)
    result = analyse_task(load_task(path), pairs=pairs, source=VerdictSource(layered))
    return _normalise_task(result.to_dict())


def _normalise_task(d: dict) -> dict:
    """Map a :class:`~cas_plugin.task.results.TaskAnalysis` dict onto the fields shown."""
    states, differences = [], []
    for s in d["states"]:
        evidence = s.get("evidence") or {}
        data = evidence.get("data")
        coefficient = s.get("coefficient_verdict") or evidence.get("coefficient_verdict")
        verdict = s["verdict"] if s["status"] == "ok" else s["status"]
        if s["status"] == "ok" and data is None:
            verdict, coefficient = None, coefficient or s["verdict"]  # an older engine's row
        states.append({"name": s["name"], "models": [c["model"] for c in s["contacts"]],
                       "identifiability": verdict,
                       "coefficient": coefficient if s["status"] == "ok" else None})
        if data is not None and data.get("agrees") is False:
            differences.append({"target": f"state {s['name']}", "data": verdict,
                                "coefficient": coefficient,
                                "reasons": list(data.get("reasons") or [])})
    for p in d.get("pairs", []):
        evidence = p.get("evidence") or {}
        data = evidence.get("data")
        if data is not None and data.get("agrees") is False:
            differences.append({"target": f"pair {p['a']} | {p['b']}", "data": p["verdict"],
                                "coefficient": p.get("coefficient_verdict")
                                or evidence.get("coefficient_verdict"),
                                "reasons": list(data.get("reasons") or [])})
    remedies = []
    for f in d["failures"]:
        for r in f["remedies"]:
            checks = ", ".join(f"{c['test']}: {_verdict_words(c['verdict'] or c['status'])}"
                               for c in r["checks"])
            remedies.append({"target": f["target"], "text": f"{r['description']} \u2014 "
                             + ("verified" if r["verified"] else "not verified")
                             + f" by the engine ({checks})"})
        if not f["remedies"]:
            searched = ", ".join(_verdict_words(k) for k in f.get("searched", []))
            remedies.append({"target": f["target"], "text": f"no remedy found ({f['tried']} "
                             "candidates re-checked" + (f"; searched: {searched}" if searched
                                                        else "") + ")"})
    return {"name": d["task"], "title": d.get("title"), "description": d.get("description"),
            "states": states, "transitions": [tuple(t[:2]) for t in d["transitions"]],
            "matrix": d["matrix"], "classes": d["classes"], "feasibility": d["feasibility"],
            "reasons": d.get("reasons", []), "remedies": remedies, "differences": differences}


# --------------------------------------------------------------------------- rendering

def _resolve(app, doctree, docname) -> None:
    """Replace every :class:`cas_plugin_view` by the builder's rendering."""
    found = list(doctree.findall(cas_plugin_view))
    if not found:
        return
    html = app.builder.format == "html"
    for i, node in enumerate(found):
        if html:
            text = (_CSS if i == 0 else "") + render_html(node["blocks"])
            node.replace_self(nodes.raw("", text, format="html"))
        else:
            container = nodes.container(classes=["cas-plugin"])
            for block in node["blocks"]:
                container += _NODE_RENDERERS[block["kind"]](block)
            node.replace_self(container)


def render_html(blocks: list[dict]) -> str:
    """HTML of view blocks through the report's HTML partials (``templates/html/_KIND.html.j2``).

    The blocks this extension adds (``display``, ``verdict``, ``parameters``,
    ``graph``, ``states``, ``matrix``, ``differences``, ``remedies``) are rendered
    by small templates below, in the same autoescaping environment; the data-level
    blocks (``data_identifiability``, ``data_distinguishability``) by the report's.

    Examples
    --------
    >>> print(render_html([{"kind": "heading", "title": "<b>A</b>"}]))
    <div class="cas-plugin">
    <h3>&lt;b&gt;A&lt;/b&gt;</h3>
    <BLANKLINE>
    </div>
    """
    env = _report().html_environment()
    out = ['<div class="cas-plugin">']
    for block in blocks:
        kind = block["kind"]
        if kind in _HTML_EXTRA:
            out.append(env.from_string(_HTML_EXTRA[kind]).render(block=block, d=block.get("d")))
        elif kind == "graph":
            out.append(_graph_svg(block))
        else:
            out.append(env.get_template(f"html/_{kind}.html.j2").render(block=block))
    out.append("</div>")
    return "\n".join(out)


_HTML_EXTRA = {
    "display": '{% include "html/_display.html.j2" %}',
    "verdict": '<p><span class="verdict v-{{ block.verdict }}">Verdict: '
               '{{ block.verdict|verdict }}</span>. {{ block.text }}</p>',
    "parameters": '<table><thead><tr><th>parameter</th><th>verdict</th><th>values</th></tr>'
                  '</thead><tbody>{% for q in block.rows %}<tr><td>{{ math(q.math) }}</td>'
                  '<td class="v-{{ q.verdict }}">{{ q.verdict|verdict }}</td>'
                  '<td>{{ q.count }}</td></tr>{% endfor %}</tbody></table>',
    "states": '<table><thead><tr><th>state</th><th>contact models</th>'
              '<th>sensor data (Def. 2)</th><th>coefficients (Def. 4)</th>'
              '</tr></thead><tbody>{% for s in block.rows %}<tr><th>{{ s.name }}</th>'
              '<td>{{ s.models }}</td><td class="v-{{ s.verdict }}">{{ s.verdict|verdict }}'
              '</td><td class="v-{{ s.coefficient }}">{{ s.coefficient|verdict }}</td></tr>'
              '{% endfor %}</tbody></table>',
    "differences": '<div class="differs-box"><p><strong>Where the two tests differ:</strong></p>'
                   '<ul>{% for r in block.rows %}<li>{{ r.target }}: sensor data '
                   '{{ r.data|verdict }}, coefficients {{ r.coefficient|verdict }}: '
                   '{% for x in r.reasons %}{{ x }}{% if not loop.last %}; {% endif %}'
                   '{% endfor %}.</li>{% endfor %}</ul></div>',
    "matrix": '<table><caption>Pairwise distinguishability (sensor data, Definition 1)</caption>'
              '<thead><tr><th></th>'
              '{% for s in block.states %}<th>{{ s }}</th>{% endfor %}</tr></thead><tbody>'
              '{% for a in block.states %}<tr><th>{{ a }}</th>{% for b in block.states %}'
              '{% set v = block.cells.get(a, {}).get(b) %}<td class="v-{{ v }}">'
              '{% if a == b %}{% elif v is none %}not checked{% else %}{{ v|verdict }}{% endif %}'
              '</td>{% endfor %}</tr>{% endfor %}</tbody></table>',
    "remedies": '<p>Remedies (each re-checked by the engine):</p><ul>{% for r in block.rows %}'
                '<li>{{ r.target }}: {{ r.text }}</li>{% endfor %}</ul>',
}


def _graph_layout(states: list[str]) -> dict:
    import math

    n = max(len(states), 1)
    radius = 40.0 + 18.0 * n
    return {s: (radius + 80 + radius * math.cos(2 * math.pi * i / n - math.pi / 2),
                radius + 30 + radius * math.sin(2 * math.pi * i / n - math.pi / 2))
            for i, s in enumerate(states)}


def _arrow(start, end, offset: float, gap: float = 9.0) -> str:
    """An SVG arrow between two node centres, stopping ``gap`` short of each node and
    shifted sideways by ``offset`` so that the two edges of a reciprocal pair stay apart."""
    import math

    (x1, y1), (x2, y2) = start, end
    length = math.hypot(x2 - x1, y2 - y1) or 1.0
    ux, uy = (x2 - x1) / length, (y2 - y1) / length
    nx, ny = -uy * offset, ux * offset
    return (f'<line x1="{x1 + ux * gap + nx:.1f}" y1="{y1 + uy * gap + ny:.1f}" '
            f'x2="{x2 - ux * gap + nx:.1f}" y2="{y2 - uy * gap + ny:.1f}" stroke="#555" '
            'marker-end="url(#cas-arrow)"/>')


def _graph_svg(block: dict) -> str:
    """The task graph as inline SVG: states on a circle, transitions as arrows."""
    from html import escape

    pos = _graph_layout(block["states"])
    diameter = 2 * (40.0 + 18.0 * max(len(pos), 1))
    out = [f'<figure><svg xmlns="http://www.w3.org/2000/svg" width="{diameter + 260:.0f}" '
           f'height="{diameter + 60:.0f}" role="img" aria-label="task graph">',
           '<defs><marker id="cas-arrow" viewBox="0 0 10 10" refX="10" refY="5" '
           'markerWidth="6" markerHeight="6" orient="auto-start-reverse">'
           '<path d="M0 0 L10 5 L0 10 z"/></marker></defs>']
    edges = set(block["edges"])
    for a, b in block["edges"]:
        out.append(_arrow(pos[a], pos[b], offset=3.0 if (b, a) in edges else 0.0))
    for s, (x, y) in pos.items():
        out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="5" fill="#1a1a1a"/>'
                   f'<text x="{x + 8:.1f}" y="{y - 8:.1f}" font-size="12">{escape(s)}</text>')
    out.append("</svg><figcaption>Contact states and transitions</figcaption></figure>")
    return "".join(out)


# docutils nodes for non-HTML builders: math as nodes.math / nodes.math_block

def _math_node(m):
    return nodes.math(m.tex, m.tex) if m is not None else nodes.Text("\u2014")


def _display_node(d):
    if d is None or not d.rows:
        return []
    r = _report()
    tex = str(r.Display(d.rows, None).tex)  # no \tag: Sphinx wraps the body in split
    node = nodes.math_block(tex, tex, nowrap=False, number=None)
    if d.number is not None:
        return [node, nodes.paragraph("", f"(display {d.number})", classes=["eqno"])]
    return [node]


def _para(*parts):
    p = nodes.paragraph()
    for part in parts:
        if part is None:
            continue
        p += nodes.Text(part) if isinstance(part, str) else _math_node(part)
    return p


def _table(header: list[str], rows: list[list]):
    table = nodes.table()
    group = nodes.tgroup(cols=len(header))
    table += group
    for _ in header:
        group += nodes.colspec(colwidth=1)
    head, body = nodes.thead(), nodes.tbody()
    group += head
    group += body
    for target, cells in ((head, [header]), (body, rows)):
        for cells_row in cells:
            row = nodes.row()
            for cell in cells_row:
                entry = nodes.entry()
                entry += _para(cell if not isinstance(cell, (int, float)) else str(cell)) \
                    if cell is not None else _para("\u2014")
                row += entry
            target += row
    return table


def _node_paragraph(block):
    return [_para(*[p["math"] if "math" in p else p["text"] for p in block["parts"]])]


def _node_model(block):
    out = [nodes.rubric("", f"{block['role'] + ': ' if block['role'] else ''}{block['name']}"),
           _para(*_model_intro(block))]
    out += _display_node(block["equations"])
    out.append(_para(f"Taylor coefficients about s0 up to order {block['body_order']} "
                     f"({block['n_listed']} distinct and non-zero, {block['n_zero']} zero, "
                     f"{block['n_duplicate']} equal to a listed one up to sign):"))
    out += _display_node(block["coefficient_display"])
    return out


def _node_model_ref(block):
    return [_para(f"{block['name']}: equations (display {block['equation']}), Taylor "
                  f"coefficients (display {block['coefficients']}).")]


def _node_identifiability(block):
    out = [nodes.rubric("", f"Identifiability of {block['name']}"),
           _para("Graded prefix solved ", block["prefix"], f" (nu = {block['nu']} equations, "
                 f"Taylor order {block['order']}):")]
    out += _display_node(block["system"])
    if block["dimension"] > 0:
        out.append(_para(f"Verdict: {_verdict_words(block['verdict'])}; the solutions form a set "
                         f"of dimension {block['dimension']}, free parameters ",
                         *block["free"], "."))
        out += _display_node(block["family"])
    else:
        out.append(_para(f"Verdict: {_verdict_words(block['verdict'])}: {block['solutions']} "
                         f"complex solutions ({block['real_solutions']} real)."))
    out.append(_para("Smallest sufficient subset found: ", block["certificate"],
                     f" ({block['nu_certificate']} equations)."))
    for s in block["symmetries"]:
        out.append(_para("Symmetry ", s["math"], " (proved)." if s["proved"] else " (not proved)."))
    out += _node_parameters({"rows": block["parameters"] + block["quantities"]})
    if block.get("data") is not None:
        out += _node_data_identifiability(block["data"])
    return out


def _reasons_nodes(block) -> list:
    """The reasons of a data-level block: "Where the two tests differ" when they do."""
    if not block["reasons"]:
        return [_para("The two tests agree.")] if block["agrees"] else []
    items = nodes.bullet_list()
    for reason in block["reasons"]:
        item = nodes.list_item()
        item += _para(reason)
        items += item
    if block["agrees"] is False:
        head = nodes.paragraph()
        head += nodes.strong("", "Where the two tests differ:")
        return [head, items]
    return [_para("The two tests agree. What the data show:" if block["agrees"] else
                  "What the data show:"), items]


def _node_data_identifiability(block):
    """What sensor data can tell (Definition 2), for non-HTML builders."""
    out = [nodes.rubric("", "What sensor data can tell (Definition 2)")]
    verdict = f"Sensor data: {_verdict_words(block['verdict'])}"
    if not block["decided"]:
        out.append(_para(verdict + "."))
    elif block["dimension"] > 0:
        out.append(_para(verdict + f"; the parameters that fit every path form a set of dimension "
                         f"{block['dimension']}" + (", free " if block["free"] else ""),
                         *block["free"], "."))
    else:
        out.append(_para(verdict + f": {block['solutions']} complex solutions fit every path "
                         f"({block['real_solutions']} real)."))
    out.append(_para(f"Coefficients (Definition 4): "
                     f"{_verdict_words(block['coefficient_verdict'])}."))
    if block["decided"]:
        out.append(_para(f"Along the branch of the contact manifold the sensors have "
                         f"{block['manifold_dimension']} free coordinates; the data determine "
                         f"{block['observed']} independent observable functions."))
    rows = [[q["math"], _verdict_words(q["verdict"]), q["count"],
             _verdict_words(q["coefficient"]) if q["coefficient"] else None]
            for q in block["parameters"]]
    rows += [[q["math"], _verdict_words(q["verdict"]) + f" ({q['name']}"
              + (f"; direction {q['direction']}" if q["direction"] else "") + ")", q["count"],
              _verdict_words(q["coefficient"]) if q["coefficient"] else None]
             for q in block["quantities"]]
    if rows:
        out.append(_table(["parameter", "sensor data (Def. 2)", "values",
                           "coefficients (Def. 4)"], rows))
    for v in block["directions"]:
        out.append(_para("Free direction: ", v, "."))
    for s in block["symmetries"]:
        out.append(_para("Same zero set under ", s["math"],
                         f" (proved: {s['proof']})." if s["proved"] else " (not proved)."))
    return out + _reasons_nodes(block)


def _node_data_distinguishability(block):
    """What sensor data can tell about a pair (Definition 1), for non-HTML builders."""
    out = [nodes.rubric("", "What sensor data can tell (Definition 1)"),
           _para(f"Sensor data: {_verdict_words(block['verdict'])}. Coefficients (Definition 3): "
                 f"{_verdict_words(block['coefficient_verdict'])} (uniform strength: "
                 f"{_verdict_words(block['uniform_verdict'])}).")]
    out.append(_table(["direction", "sensor data (Def. 1)", "coefficients (Def. 3, generic)"],
                      [[f"{d['direction'].replace('_', ' ')}: {d['question']}", d["outcome"],
                        _verdict_words(d["coefficient"]) if d["coefficient"] else None]
                       for d in block["directions"]]))
    for d in block["directions"]:
        where = f"{d['direction'].replace('_', ' ')}, sensor data: "
        if d["certificate"] is not None:
            out.append(_para(where + "the data-level equations ", d["certificate"],
                             " have no common solution."))
        if d["witness"] is not None:
            out.append(_para(where + "every path fits with the map" + (
                f" (proved: {d['proof']}):" if d["witness_proved"] else " (not proved):")))
            out += _display_node(d["witness"])
    return out + _reasons_nodes(block)


def _node_parameters(block):
    return [_table(["parameter", "verdict", "values"],
                   [[q["math"], _verdict_words(q["verdict"]), q["count"]]
                    for q in block["rows"]])]


def _node_distinguishability(block):
    out = [nodes.rubric("", f"Distinguishability of {block['a']} and {block['b']}")]
    if block["given"]:
        out.append(_para("Known equal parameters: ", *block["given"], "."))
    out.append(_para("Equations (10) used by the tests, in graded order:"))
    out += _display_node(block["system"])
    out.append(_table(["direction", "strength", "outcome", "order", "nu"],
                      [[d["direction"].replace("_", " "), d["strength"], d["verdict"], d["order"],
                        d["nu"]] for d in block["directions"]]))
    for d in block["directions"]:
        where = f"{d['direction'].replace('_', ' ')}, {d['strength']}: "
        if d["certificate"] is not None:
            out.append(_para(where + "the certificate ", d["certificate"],
                             " alone has no solution."))
        if d["witness"] is not None:
            out.append(_para(where + f"the witness map (display {d['witness']}) fits for every "
                             "parameter value" + (" (proved identically)." if d["witness_proved"]
                                                  else " (not proved).")))
    for w in block["witnesses"]:
        out += _display_node(w)
    out.append(_para(f"Verdict: {_verdict_words(block['verdict'])} (uniform strength: "
                     f"{_verdict_words(block['uniform_verdict'])})."))
    if block.get("data") is not None:
        out += _node_data_distinguishability(block["data"])
    return out


def _node_bounds(block):
    header = [""] + [c["math"].tex for c in block["columns"]]
    rows = [[row["name"]] + [c["ours"] for c in row["cells"]] for row in block["rows"]]
    table = _table(header, rows)
    for entry, col in zip(list(table.findall(nodes.entry))[1:len(header)], block["columns"]):
        entry.clear()
        entry += _para(col["math"])
    return [nodes.rubric("", block["caption"]), table]


def _node_graph(block):
    return [_para("Transitions: " + (", ".join(f"{a} \u2192 {b}" for a, b in block["edges"])
                                     or "none") + ".")]


def _node_states(block):
    return [_table(["state", "contact models", "sensor data (Def. 2)", "coefficients (Def. 4)"],
                   [[s["name"], s["models"], _verdict_words(s["verdict"]) if s["verdict"]
                     else None, _verdict_words(s["coefficient"]) if s.get("coefficient")
                     else None] for s in block["rows"]])]


def _node_differences(block):
    items = nodes.bullet_list()
    for r in block["rows"]:
        item = nodes.list_item()
        words = [_verdict_words(v) if v else "\u2014" for v in (r["data"], r["coefficient"])]
        item += _para(f"{r['target']}: sensor data {words[0]}, coefficients {words[1]}: "
                      + "; ".join(r["reasons"]) + ".")
        items += item
    head = nodes.paragraph()
    head += nodes.strong("", "Where the two tests differ:")
    return [head, items]


def _node_matrix(block):
    states = block["states"]
    rows = [[a] + ["" if a == b else (_verdict_words(block["cells"].get(a, {}).get(b))
                                      if block["cells"].get(a, {}).get(b) else "not checked")
                   for b in states] for a in states]
    return [nodes.rubric("", "Pairwise distinguishability (sensor data, Definition 1)"),
            _table([""] + states, rows)]


def _node_remedies(block):
    items = nodes.bullet_list()
    for r in block["rows"]:
        item = nodes.list_item()
        item += _para(f"{r['target']}: {r['text']}")
        items += item
    return [_para("Remedies (each re-checked by the engine):"), items]


_NODE_RENDERERS = {
    "paragraph": _node_paragraph,
    "heading": lambda b: [nodes.rubric("", b["title"])],
    "display": lambda b: _display_node(b["d"]),
    "verdict": lambda b: [_para(f"Verdict: {_verdict_words(b['verdict'])}. {b['text']}")],
    "parameters": _node_parameters,
    "model": _node_model,
    "model_ref": _node_model_ref,
    "identifiability": _node_identifiability,
    "distinguishability": _node_distinguishability,
    "data_identifiability": _node_data_identifiability,
    "data_distinguishability": _node_data_distinguishability,
    "differences": _node_differences,
    "bounds": _node_bounds,
    "graph": _node_graph,
    "states": _node_states,
    "matrix": _node_matrix,
    "remedies": _node_remedies,
}


# --------------------------------------------------------------------------- setup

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
