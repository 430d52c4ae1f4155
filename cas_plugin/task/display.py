"""Notebook views of task analyses: a one-line ``repr``, text, Markdown and compact HTML.

The records of :mod:`.results` inherit :class:`TaskDisplayed`: ``str()`` of a
:class:`~cas_plugin.task.results.TaskAnalysis` is the text ``cas-plugin task analyse`` prints
(:mod:`.text`), ``repr()`` one line, and Jupyter finds ``_repr_markdown_``/``_repr_html_``.
The builders read attributes only (no import of :mod:`.results`) and escape every string.

Examples
--------
>>> from types import SimpleNamespace as NS
>>> p = NS(a="s<1>", b="t", verdict=NS(value="indistinguishable"), coefficient_verdict=None,
...        reason=None, evidence={})
>>> VIEWS["PairRecord"].summary(p)
's<1> | t: indistinguishable'
>>> "s&lt;1&gt;" in VIEWS["PairRecord"].html(p)
True
"""

from __future__ import annotations

from cas_plugin.engine.display import VIEWS as ENGINE_VIEWS
from cas_plugin.engine.display import (Displayed, Html, View, esc, html_box, html_list, html_paragraph,
                                       mapping_text, markdown_text, short, table_html, table_markdown,
                                       verdict_html, verdict_text)
from cas_plugin.task import text as _text

__all__ = ["TaskDisplayed", "VIEWS"]


_md = markdown_text


def _box(parts) -> Html:
    return html_box(parts, "task")


_p, _list = html_paragraph, html_list


def _state_verdict(s):
    return s.verdict if s.verdict is not None else s.status


def _state_rows(states, coloured: bool):
    rows = []
    for s in states:
        name, contacts, unknowns, _, _, extra = _text.state_row(s)
        verdict, coefficient = _state_verdict(s), s.coefficient_verdict
        if coloured:
            verdict, coefficient = verdict_html(verdict), verdict_html(coefficient)
        rows.append((name, contacts, unknowns, verdict, coefficient, extra))
    return rows


_STATE_HEADERS = ("state", "contacts", "unknowns", "sensor data", "coefficients", "evidence")
_PAIR_HEADERS = ("pair", "adjacent", "sensor data", "coefficients", "uniform", "why")


def _pair_rows(pairs, coloured: bool):
    colour = verdict_html if coloured else (lambda v: v)
    return [(f"{p.a} | {p.b}", "yes" if getattr(p, "adjacent", False) else "no",
             colour(p.verdict), colour(p.coefficient_verdict),
             colour(getattr(p, "uniform_verdict", None)), _text._why(p)) for p in pairs]


# -- the analysis ----------------------------------------------------------------------------

def _analysis_summary(r) -> str:
    failing = sum(1 for p in r.pairs if not p.distinguishable)
    return (f"{short(r.task)}: {verdict_text(r.feasibility)}, {len(r.states)} state(s), "
            f"{len(r.pairs)} pair(s) ({failing} not distinguishable), "
            f"{len(r.failures)} failure(s)")


def _matrix_cells(r, cell):
    names = [s.name for s in r.states]
    return [[f"{i + 1} {a}", *("-" if a == b else cell(r.matrix.get(a, {}).get(b, "not_checked"))
                               for b in names)] for i, a in enumerate(names)]


def _analysis_markdown(r) -> str:
    head = f"**task {_md(r.task)}**: {_md(r.title)}" if r.title else f"**task {_md(r.task)}**"
    parts = [head + f" — feasibility: **{verdict_text(r.feasibility)}**",
             f"dimension {r.dimension}; sensors {_md(', '.join(r.sensors))}",
             table_markdown(_STATE_HEADERS, _state_rows(r.states, coloured=False)),
             table_markdown(["", *map(str, range(1, len(r.states) + 1))],
                            _matrix_cells(r, lambda v: _text._SHORT.get(v, v))),
             "indistinguishability classes: "
             + _md("  ".join("{" + ", ".join(c) + "}" for c in r.classes)),
             "\n".join(f"- {_md(x)}" for x in r.reasons),
             "\n".join(f"- remedy: {_md(_text.remedy_line(rem))}" for f in r.failures
                       for rem in f.remedies)]
    return "\n\n".join(p for p in parts if p)


def _analysis_html(r) -> Html:
    head = _p(f"<b>task {esc(r.task)}</b>" + (f": {esc(r.title)}" if r.title else "")
              + f" — feasibility: {verdict_html(r.feasibility)}")
    facts = _p(f"dimension {esc(r.dimension)}; sensors {esc(', '.join(r.sensors))}"
               + (f"; held fixed: {esc(', '.join(r.held_sensors))}" if r.held_sensors else "")
               + (f"; known: {esc(', '.join(r.known))}" if r.known else ""))
    states = table_html(_STATE_HEADERS, _state_rows(r.states, coloured=True))
    matrix = table_html(["", *map(str, range(1, len(r.states) + 1))],
                        _matrix_cells(r, lambda v: verdict_html(v, _text._SHORT.get(v, v))))
    failing = [p for p in r.pairs if not p.distinguishable]
    pairs = table_html(_PAIR_HEADERS, _pair_rows(failing, coloured=True)) if failing else ""
    classes = _p("indistinguishability classes: "
                 + esc("  ".join("{" + ", ".join(c) + "}" for c in r.classes)))
    remedies = [_text.remedy_line(rem) for f in r.failures for rem in f.remedies]
    footer = _p(f"{esc(r.lookups)} verdict look-up(s), {esc(r.computed)} computed now; base: "
                f"{esc(', '.join(r.base) or 'none')}", small=True)
    return _box([head, facts, states, _p("distinguishability (yes, NO, ?, .):"), matrix,
                 _p("pairs that are not distinguishable:") if failing else "", pairs, classes,
                 _list(r.reasons), _p("remedies:") if remedies else "", _list(remedies),
                 _list(f"note: {n}" for n in r.notes), footer])


# -- the records -----------------------------------------------------------------------------

def _state_summary(s) -> str:
    coefficient = (f" (coefficients: {verdict_text(s.coefficient_verdict)})"
                   if s.coefficient_verdict is not None else "")
    return f"{short(s.name, 40)}: {verdict_text(_state_verdict(s))}{coefficient} " \
           f"{short(_text._contacts(s), 60)}"


def _state_text(s) -> str:
    return "\n".join(_text._table(_STATE_HEADERS, [_text.state_row(s)]))


def _state_markdown(s) -> str:
    return table_markdown(_STATE_HEADERS, _state_rows([s], coloured=False))


def _state_html(s) -> Html:
    return _box([table_html(_STATE_HEADERS, _state_rows([s], coloured=True)),
                 _p(f"model {esc(s.model)}; unknowns {esc(', '.join(s.unknowns))}", small=True)])


def _pair_summary(p) -> str:
    coefficient = (f" (coefficients: {verdict_text(p.coefficient_verdict)})"
                   if p.coefficient_verdict is not None
                   and p.coefficient_verdict is not p.verdict else "")
    return f"{short(p.a, 40)} | {short(p.b, 40)}: {verdict_text(p.verdict)}{coefficient}"


def _pair_markdown(p) -> str:
    return table_markdown(_PAIR_HEADERS, _pair_rows([p], coloured=False))


def _pair_html(p) -> Html:
    return _box([table_html(_PAIR_HEADERS, _pair_rows([p], coloured=True))])


def _remedy_summary(rem) -> str:
    return (f"{verdict_text(rem.kind)} for {short(rem.target, 40)}: {short(rem.description)}"
            + (" (verified)" if rem.verified else ""))


def _remedy_rows(rem, coloured: bool):
    colour = verdict_html if coloured else (lambda v: v)
    return [(c.test, " | ".join(c.states), colour(c.verdict), "yes" if c.passed else "no")
            for c in rem.checks]


_CHECK_HEADERS = ("re-check", "states", "verdict", "passed")


def _remedy_markdown(rem) -> str:
    return (f"**{_md(verdict_text(rem.kind))}** for {_md(rem.target)}: {_md(rem.description)}"
            + (f" (= {_md(rem.equivalent_model)})" if rem.equivalent_model else "")
            + f"; verified: {rem.verified}\n\n"
            + table_markdown(_CHECK_HEADERS, _remedy_rows(rem, coloured=False)))


def _remedy_html(rem) -> Html:
    return _box([_p(f"<b>{esc(verdict_text(rem.kind))}</b> for {esc(rem.target)}: "
                    f"{esc(rem.description)}"
                    + (f" (= {esc(rem.equivalent_model)})" if rem.equivalent_model else "")
                    + f"; verified: {esc(rem.verified)}"),
                 table_html(_CHECK_HEADERS, _remedy_rows(rem, coloured=True))])


def _failure_summary(f) -> str:
    return (f"{short(f.target)}: {verdict_text(f.verdict)}, {len(f.remedies)} remedy(ies) of "
            f"{f.tried} tried")


def _failure_text(f) -> str:
    lines = [f"remedies for {f.target} ({f.verdict}; {f.tried} candidate(s) re-checked):"]
    lines += [f"  * {_text.remedy_line(rem)}" for rem in f.remedies]
    return "\n".join(lines + [f"  note: {n}" for n in f.notes])


def _failure_markdown(f) -> str:
    return "\n".join([f"**{_md(f.target)}**: {_md(f.verdict)} ({f.tried} candidate(s) re-checked)",
                      *(f"- {_md(_text.remedy_line(rem))}" for rem in f.remedies),
                      *(f"- note: {_md(n)}" for n in f.notes)])


def _failure_html(f) -> Html:
    return _box([_p(f"<b>{esc(f.target)}</b>: {verdict_html(f.verdict)} ({esc(f.tried)} "
                    "candidate(s) re-checked)"),
                 _list(_text.remedy_line(rem) for rem in f.remedies),
                 _list(f"note: {n}" for n in f.notes)])


def _contact_summary(c) -> str:
    return f"{short(c.model)} ({short(mapping_text(c.features, ': '), 100)})"


def _contact_text(c) -> str:
    return (f"{c.model}: {c.title}\n  features: {mapping_text(c.features, ': ')}\n"
            f"  parameters: {mapping_text(c.shared, ' -> ')}")


def _contact_markdown(c) -> str:
    return table_markdown(("model", "features", "shared parameters"),
                          [(c.model, mapping_text(c.features, ": "),
                            mapping_text(c.shared, " -> "))])


def _contact_html(c) -> Html:
    return _box([table_html(("model", "features", "shared parameters"),
                            [(c.model, mapping_text(c.features, ": "),
                              mapping_text(c.shared, " -> "))])])


def _check_summary(c) -> str:
    return (f"{c.test} of {short(' | '.join(c.states), 80)}: {verdict_text(c.verdict)}"
            f" ({'passed' if c.passed else 'failed'})")


def _check_markdown(c) -> str:
    return table_markdown(_CHECK_HEADERS, [(c.test, " | ".join(c.states), c.verdict,
                                            "yes" if c.passed else "no")])


def _check_html(c) -> Html:
    return _box([table_html(_CHECK_HEADERS, [(c.test, " | ".join(c.states),
                                              verdict_html(c.verdict),
                                              "yes" if c.passed else "no")])])


VIEWS = {
    **ENGINE_VIEWS,
    "TaskAnalysis": View(_analysis_summary, _text.format_analysis, _analysis_markdown,
                         _analysis_html),
    "StateRecord": View(_state_summary, _state_text, _state_markdown, _state_html),
    "PairRecord": View(_pair_summary, _text.pair_line, _pair_markdown, _pair_html),
    "Remedy": View(_remedy_summary, _text.remedy_line, _remedy_markdown, _remedy_html),
    "Failure": View(_failure_summary, _failure_text, _failure_markdown, _failure_html),
    "ContactRecord": View(_contact_summary, _contact_text, _contact_markdown, _contact_html),
    "RemedyCheck": View(_check_summary, _check_summary, _check_markdown, _check_html),
}
"""Class name -> :class:`~cas_plugin.engine.display.View` for the task records."""


class TaskDisplayed(Displayed):
    """:class:`~cas_plugin.engine.display.Displayed` with the task records' views."""

    _views = VIEWS
