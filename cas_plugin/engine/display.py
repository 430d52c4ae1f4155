"""Notebook views of engine results: a one-line ``repr``, text, Markdown and compact HTML.

:class:`Displayed` is the mixin the result records of :mod:`.results` inherit: ``repr()`` is
one line, ``str()`` the command line's text (:mod:`.text`), and Jupyter/IPython find
``_repr_markdown_``, ``_repr_html_`` and ``_repr_pretty_``.  The builders read attributes only
(this module does not import :mod:`.results`), escape every string that comes from a model
or a result (:func:`html.escape`), and colour verdicts as the reports do (green, red, amber).

Examples
--------
>>> from types import SimpleNamespace as NS
>>> verdict_html(NS(value="globally_identifiable"))
'<span style="color:#0a5d00;font-weight:bold">globally_identifiable</span>'
>>> table_html(["model"], [["<b>"]])
'<table><tr><th>model</th></tr><tr><td>&lt;b&gt;</td></tr></table>'
>>> print(table_markdown(["a", "b"], [["x|y", 1]]))
| a | b |
|---|---|
| x\\|y | 1 |
"""

from __future__ import annotations

import html
import textwrap

from cas_plugin.engine import text as _text

__all__ = [
    "COLOURS",
    "Displayed",
    "Html",
    "VIEWS",
    "View",
    "cell_markdown",
    "esc",
    "html_box",
    "html_list",
    "html_paragraph",
    "mapping_text",
    "markdown_text",
    "short",
    "table_html",
    "table_markdown",
    "verdict_html",
    "verdict_text",
]

COLOURS = {
    "globally_identifiable": "#0a5d00", "distinguishable": "#0a5d00", "feasible": "#0a5d00",
    "indistinguishable": "#9b1c1c", "unidentifiable": "#9b1c1c", "infeasible": "#9b1c1c",
    "inconclusive": "#8a5a00", "locally_identifiable": "#8a5a00",
}
"""Verdict -> colour, as ``report/templates/html/report.html.j2`` colours ``.v-<verdict>``."""


class Html(str):
    """Text that is already HTML: :func:`table_html` and :func:`esc` leave it as it is."""


def esc(value) -> Html:
    """``value`` as escaped HTML text (``None`` as an empty string; :class:`Html` unchanged)."""
    if isinstance(value, Html):
        return value
    return Html(html.escape("" if value is None else str(getattr(value, "value", value))))


def verdict_text(verdict) -> str:
    """The verdict's value (an enum's ``.value``, a string as it is, ``None`` as ``-``)."""
    return "-" if verdict is None else str(getattr(verdict, "value", verdict))


def verdict_html(verdict, label=None) -> Html:
    """The verdict in bold, coloured green (holds), red (fails) or amber (local, inconclusive).

    ``label`` is the text shown (default: the verdict's value).
    """
    word = verdict_text(verdict)
    colour = COLOURS.get(word)
    style = f"color:{colour};font-weight:bold" if colour else "font-weight:bold"
    return Html(f'<span style="{style}">{esc(word if label is None else label)}</span>')


def short(value, limit: int = 60) -> str:
    """``str(value)`` on one line, cut to ``limit`` characters with an ellipsis."""
    line = " ".join(str(value).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def mapping_text(mapping, sep: str = " = ") -> str:
    """``{"p1": "-p1"}`` as ``p1 = -p1``, entries separated by commas."""
    return ", ".join(f"{k}{sep}{v}" for k, v in (mapping or {}).items())


def table_html(headers, rows) -> Html:
    """A plain HTML table; cells are escaped unless they are :class:`Html`."""
    head = "".join(f"<th>{esc(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>" for row in rows)
    return Html(f"<table><tr>{head}</tr>{body}</table>")


def cell_markdown(value) -> str:
    """One Markdown table cell: HTML-escaped (Jupyter renders raw HTML), ``|`` escaped."""
    return " ".join(html.escape(verdict_text(value), quote=False).split()).replace("|", "\\|")


def table_markdown(headers, rows) -> str:
    """A Markdown (GitHub) table."""
    line = lambda cells: "| " + " | ".join(cell_markdown(c) for c in cells) + " |"
    return "\n".join([line(headers), "|" + "---|" * len(headers), *map(line, rows)])


def html_box(parts, kind: str = "result") -> Html:
    """The outer ``<div class="cas-plugin-KIND">`` of a view; empty parts are left out."""
    body = "".join(p for p in parts if p)
    return Html(f'<div class="cas-plugin-{kind}" style="line-height:1.4">{body}</div>')


def html_paragraph(content, small: bool = False) -> Html:
    """A paragraph of already-escaped ``content`` (``small``: the grey footnote style)."""
    style = ' style="color:#555;font-size:90%"' if small else ""
    return Html(f"<p{style}>{content}</p>")


def html_list(items) -> Html:
    """A bullet list of plain strings (escaped), or nothing for no items."""
    items = list(items)
    return Html("<ul>" + "".join(f"<li>{esc(i)}</li>" for i in items) + "</ul>") if items else \
        Html("")


_box, _p, _list = html_box, html_paragraph, html_list


def markdown_text(value) -> str:
    """``value`` as Markdown text on one line, with ``<``, ``>`` and ``&`` escaped."""
    return " ".join(html.escape(str(value), quote=False).split())


_md = markdown_text


def _footer(r) -> Html:
    agrees = (r.second_point or {}).get("agrees")
    return _p(f"seed {esc(r.seed)}, backend {esc(r.backend)}"
              + (f", mode {esc(r.mode)}" if getattr(r, "mode", None) else "")
              + f", second point agrees: {esc(agrees)}<br>probability bound: "
              + esc(r.probability), small=True)


def _agrees_text(level) -> str:
    return "agrees with" if level.agrees else "differs from"


# -- identifiability -------------------------------------------------------------------------

def _identifiability_summary(r) -> str:
    data = f" (data: {verdict_text(r.data.verdict)})" if r.data is not None else ""
    return f"{short(r.model)}: {verdict_text(r.verdict)}{data} order {r.order}"


def _solutions_text(r) -> str:
    if r.dimension is None:
        return ""
    if r.dimension > 0:
        return (f"solution set of dimension {r.dimension}; free parameters: "
                f"{', '.join(r.free_parameters) or '-'}")
    return f"{r.solutions} complex solution(s), {r.real_solutions} real"


def _parameter_rows(r):
    data = r.data.parameters if r.data is not None else {}
    return [(k, v, data.get(k)) for k, v in r.parameters.items()]


def _quantity_rows(r):
    data = r.data.quantities if r.data is not None else {}
    rows = []
    for q, info in r.quantities.items():
        d = data.get(q) or {}
        extra = f" (direction {d['direction']})" if "direction" in d else ""
        rows.append((q, info.get("verdict"), d.get("verdict"), extra))
    return rows


def _identifiability_markdown(r) -> str:
    head = f"**{_md(r.model)}**: {verdict_text(r.verdict)} (Taylor coefficients, Definition 4)"
    if r.data is not None:
        head += (f"; sensor data (Definition 2): {verdict_text(r.data.verdict)}, "
                 f"{_agrees_text(r.data)} the coefficient test")
    parts = [head, _md(_solutions_text(r)),
             table_markdown(("parameter", "coefficients", "sensor data"), _parameter_rows(r))]
    if r.quantities:
        parts.append(table_markdown(("quantity", "coefficients", "sensor data"),
                                    [(q, v, f"{verdict_text(d)}{x}")
                                     for q, v, d, x in _quantity_rows(r)]))
    parts.append(f"certificate {_md(', '.join(r.certificate))}; nu = {r.nu}; order {r.order}")
    if r.data is not None and r.data.reasons:
        parts.append("\n".join(f"- {_md(x)}" for x in r.data.reasons))
    parts.append(f"seed {r.seed}, backend {_md(r.backend)}, mode {_md(r.mode)}; probability "
                 f"bound: {_md(r.probability)}")
    return "\n\n".join(p for p in parts if p)


def _data_identifiability_html(d) -> Html:
    rows = [("sensor data (Definition 2)", verdict_html(d.verdict))]
    if d.dimension is not None:
        rows.append(("solutions", f"dimension {d.dimension}" if d.dimension > 0
                     else f"{d.solutions} complex, {d.real_solutions} real"))
        rows.append(("branch", f"{d.manifold_dimension} free sensor coordinate(s); "
                               f"{d.observed} observable function(s)"))
    rows.append(("certificate", f"{', '.join(d.certificate) or '-'} (nu = {d.nu})"))
    rows += [("same zero set under", f"{mapping_text(s.get('map'), ' -> ')} "
                                     f"({'proved' if s.get('proved') else 'not proved'})")
             for s in d.symmetries]
    rows += [("free direction", mapping_text({f"d{k}": v for k, v in vec.items()}))
             for vec in d.free_directions]
    rows.append(("coefficient test", f"{_agrees_text(d)} it"))
    return Html(table_html(("data level", ""), rows) + _list(d.reasons) + _list(d.notes))


def _identifiability_html(r) -> Html:
    head = _p(f"<b>{esc(r.model)}</b>: {verdict_html(r.verdict)} "
              "<span style=\"color:#555\">(Taylor coefficients, Definition 4)</span>"
              + (f"; sensor data: {verdict_html(r.data.verdict)}" if r.data is not None else ""))
    params = table_html(("parameter", "coefficients", "sensor data"),
                        [(k, verdict_html(v), verdict_html(d) if d is not None else "-")
                         for k, v, d in _parameter_rows(r)])
    quantities = table_html(("quantity", "coefficients", "sensor data"),
                            [(q, verdict_html(v), Html(verdict_html(d) + esc(x)))
                             for q, v, d, x in _quantity_rows(r)]) \
        if r.quantities else ""
    symmetries = [f"symmetry {mapping_text(s.get('map'), ' -> ')} "
                  f"({'proved' if s.get('proved') else 'not proved'})" for s in r.symmetries]
    evidence = _p(f"{esc(_solutions_text(r))}<br>certificate <code>{esc(', '.join(r.certificate))}"
                  f"</code> (nu = {esc(r.nu)}, order {esc(r.order)}, minimal: "
                  f"{esc(r.certificate_minimum)})")
    data = _data_identifiability_html(r.data) if r.data is not None else ""
    return _box([head, params, quantities, evidence, _list(symmetries), _list(r.notes), data,
                 _footer(r)])


def _identifiability_text(r) -> str:
    return _text.format_identifiability(r)


def _data_identifiability_summary(d) -> str:
    count = (f", {d.solutions} solution(s)" if d.dimension == 0 else
             f", dimension {d.dimension}" if d.dimension else "")
    return f"{verdict_text(d.verdict)}{count} (agrees: {d.agrees})"


def _data_identifiability_markdown(d) -> str:
    parts = [f"**sensor data** (Definition 2): {verdict_text(d.verdict)}, {_agrees_text(d)} the "
             "coefficient test",
             table_markdown(("parameter", "sensor data"), list(d.parameters.items())),
             f"certificate {_md(', '.join(d.certificate))}; nu = {d.nu}",
             "\n".join(f"- {_md(x)}" for x in d.reasons),
             f"seed {d.seed}, backend {_md(d.backend)}; probability bound: {_md(d.probability)}"]
    return "\n\n".join(p for p in parts if p)


def _data_identifiability_box(d) -> Html:
    params = table_html(("parameter", "sensor data"),
                        [(k, verdict_html(v)) for k, v in d.parameters.items()])
    return _box([_data_identifiability_html(d), params, _footer(d)])


# -- distinguishability ----------------------------------------------------------------------

def _distinguishability_summary(r) -> str:
    data = f", data: {verdict_text(r.data.verdict)}" if r.data is not None else ""
    return (f"{short(r.model_a, 40)} vs {short(r.model_b, 40)}: {verdict_text(r.verdict)} "
            f"(uniform: {verdict_text(r.uniform_verdict)}{data}) order {r.order}")


def _direction_rows(r):
    for d, strengths in r.directions.items():
        for s, res in strengths.items():
            yield d, s, res.verdict, res.order, res.nu, _text.direction_evidence(res)


_data_direction_evidence = _text.data_direction_evidence


def _distinguishability_markdown(r) -> str:
    head = (f"**{_md(r.model_a)}** vs **{_md(r.model_b)}**: {verdict_text(r.verdict)} (uniform: "
            f"{verdict_text(r.uniform_verdict)}; Taylor coefficients, Definition 3)")
    if r.data is not None:
        head += (f"; sensor data (Definition 1): {verdict_text(r.data.verdict)}, "
                 f"{_agrees_text(r.data)} the coefficient test")
    parts = [head, table_markdown(("direction", "strength", "verdict", "order", "nu", "evidence"),
                                  list(_direction_rows(r)))]
    if r.data is not None:
        parts.append(table_markdown(("direction", "sensor data", "evidence"),
                                    [(n, x.verdict, _data_direction_evidence(x))
                                     for n, x in r.data.directions.items()]))
        parts.append("\n".join(f"- {_md(x)}" for x in r.data.reasons))
    if r.witness:
        parts.append(f"witness {_md(mapping_text(r.witness))}")
    if r.given:
        parts.append(f"given {_md(mapping_text(r.given))}")
    parts.append(f"seed {r.seed}, backend {_md(r.backend)}, mode {_md(r.mode)}; probability "
                 f"bound: {_md(r.probability)}")
    return "\n\n".join(p for p in parts if p)


def _data_distinguishability_html(d) -> Html:
    rows = [(n, verdict_html(x.verdict), _data_direction_evidence(x))
            for n, x in d.directions.items()]
    head = _p(f"sensor data (Definition 1): {verdict_html(d.verdict)}, {_agrees_text(d)} the "
              "coefficient test")
    witness = _p(f"witness <code>{esc(mapping_text(d.witness))}</code>") if d.witness else ""
    return Html(head + table_html(("direction", "sensor data", "evidence"), rows) + witness
                + _list(d.reasons) + _list(d.notes))


def _distinguishability_html(r) -> Html:
    head = _p(f"<b>{esc(r.model_a)}</b> vs <b>{esc(r.model_b)}</b>: {verdict_html(r.verdict)} "
              f"(uniform: {verdict_html(r.uniform_verdict)}) <span style=\"color:#555\">"
              "(Taylor coefficients, Definition 3)</span>"
              + (f"; sensor data: {verdict_html(r.data.verdict)}" if r.data is not None else ""))
    rows = [(d, s, verdict_html(v), o, n, e) for d, s, v, o, n, e in _direction_rows(r)]
    table = table_html(("direction", "strength", "verdict", "order", "nu", "evidence"), rows)
    facts = []
    if r.witness:
        facts.append(f"witness <code>{esc(mapping_text(r.witness))}</code>")
    if r.given:
        facts.append(f"given {esc(mapping_text(r.given))}")
    facts.append(f"nu = {esc(r.nu)} (uniform), generic {esc(r.nu_generic)}; order {esc(r.order)}")
    data = _data_distinguishability_html(r.data) if r.data is not None else ""
    return _box([head, table, _p("<br>".join(facts)), _list(r.notes), data, _footer(r)])


def _data_distinguishability_summary(d) -> str:
    return f"{verdict_text(d.verdict)} (agrees: {d.agrees})"


def _data_distinguishability_markdown(d) -> str:
    parts = [f"**sensor data** (Definition 1): {verdict_text(d.verdict)}, {_agrees_text(d)} the "
             "coefficient test",
             table_markdown(("direction", "sensor data", "evidence"),
                            [(n, x.verdict, _data_direction_evidence(x))
                             for n, x in d.directions.items()]),
             "\n".join(f"- {_md(x)}" for x in d.reasons),
             f"seed {d.seed}, backend {_md(d.backend)}; probability bound: {_md(d.probability)}"]
    return "\n\n".join(p for p in parts if p)


# -- directions ------------------------------------------------------------------------------

def _direction_summary(res) -> str:
    return f"{res.direction} {res.strength}: {verdict_text(res.verdict)} at order {res.order}"


def _direction_markdown(res) -> str:
    return table_markdown(("direction", "strength", "verdict", "order", "nu", "evidence"),
                          [(res.direction, res.strength, res.verdict, res.order, res.nu,
                            _text.direction_evidence(res))])


def _direction_html(res) -> Html:
    evidence = _text.direction_evidence(res)
    return _box([table_html(("direction", "strength", "verdict", "order", "nu", "evidence"),
                            [(res.direction, res.strength, verdict_html(res.verdict), res.order,
                              res.nu, evidence)]), _list(res.notes)])


def _data_direction_summary(res) -> str:
    return f"{res.direction}: {verdict_text(res.verdict)}"


def _data_direction_markdown(res) -> str:
    return table_markdown(("direction", "sensor data", "evidence"),
                          [(res.direction, res.verdict, _data_direction_evidence(res))])


def _data_direction_html(res) -> Html:
    return _box([table_html(("direction", "sensor data", "evidence"),
                            [(res.direction, verdict_html(res.verdict),
                              _data_direction_evidence(res))]), _list(res.notes)])


class View:
    """The four views of one record type: ``summary`` (one line), ``text``, ``markdown``,
    ``html`` -- functions of the record."""

    __slots__ = ("summary", "text", "markdown", "html")

    def __init__(self, summary, text, markdown, html):
        self.summary, self.text, self.markdown, self.html = summary, text, markdown, html


def _dedented(format_lines):
    """The CLI's indented data-level lines as a text of their own."""
    return lambda d: textwrap.dedent("\n".join(format_lines(d)))


VIEWS = {
    "IdentifiabilityResult": View(_identifiability_summary, _identifiability_text,
                                  _identifiability_markdown, _identifiability_html),
    "DataIdentifiability": View(_data_identifiability_summary,
                                _dedented(_text.format_data_identifiability),
                                _data_identifiability_markdown, _data_identifiability_box),
    "DistinguishabilityResult": View(_distinguishability_summary, _text.format_distinguishability,
                                     _distinguishability_markdown, _distinguishability_html),
    "DataDistinguishability": View(_data_distinguishability_summary,
                                   _dedented(_text.format_data_distinguishability),
                                   _data_distinguishability_markdown,
                                   lambda d: _box([_data_distinguishability_html(d),
                                                   _footer(d)])),
    "DirectionResult": View(_direction_summary, _text.format_direction, _direction_markdown,
                            _direction_html),
    "DataDirection": View(_data_direction_summary, _text.format_data_direction,
                          _data_direction_markdown, _data_direction_html),
}
"""Class name -> :class:`View` for the records of :mod:`cas_plugin.engine.results`."""


class Displayed:
    """Mixin: a one-line ``repr``, ``str`` = the command line's text, notebook views.

    A subclass names its views in the class attribute ``_views`` (class name ->
    :class:`View`; default :data:`VIEWS`).  Declare the dataclass with ``repr=False`` so that
    the dataclass does not replace :meth:`__repr__`.
    """

    _views = VIEWS

    def _view(self) -> View:
        return self._views[type(self).__name__]

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self._view().summary(self)}>"

    def __str__(self) -> str:
        return self._view().text(self)

    def _repr_markdown_(self) -> str:
        """Markdown for Jupyter (every string from the model escaped)."""
        return self._view().markdown(self)

    def _repr_html_(self) -> str:
        """A compact HTML view for Jupyter (every string from the model escaped)."""
        return str(self._view().html(self))

    def _repr_pretty_(self, p, cycle) -> None:
        """IPython's pretty printer: the text view (the one-line ``repr`` inside a cycle)."""
        p.text(repr(self) if cycle else str(self))
