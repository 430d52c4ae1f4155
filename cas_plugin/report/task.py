"""The task report: graph, states, pairwise matrix, feasibility and remedies, with derivations."""

from __future__ import annotations

from cas_plugin.report.builder import ViewBuilder, finish_view, prose, set_tex, tex_math
from cas_plugin.report.escape import verdict_words
from cas_plugin.report.graph import graph_block, short_name
from cas_plugin.report.notation import natural_key, symbol_tex
from cas_plugin.report.pair import ModelPair
from cas_plugin.report.sentences import count_words
from cas_plugin.report.views import (TABLE1_COLUMNS, TABLE2_COLUMNS, bounds_block, distinguishability_block,
                                     identifiability_block, model_block)

__all__ = [
    "FULL_PAIR_LIMIT",
    "sensor_comparison",
    "task_report",
]


FULL_PAIR_LIMIT = 10  # with more tested pairs, only failing and transition pairs get derivations
COMPACT_LINES = 2  # display rows of a task report longer than this are cut (full in the JSON)
COMPACT_ROWS = 3  # and displays with more rows keep their first rows

_SYMBOL = {"distinguishable": "D", "indistinguishable": "I", "inconclusive": "?",
           "not_checked": "\u00b7"}


def _contacts_short(contacts) -> list[str]:
    """The contacts as the states table shows them: each model once, with the features of
    its contacts (``vertex/face``); shared, known and fixed parameters are in the prose."""
    by_model: dict[str, list[str]] = {}
    for c in contacts:
        by_model.setdefault(c.model, []).append("/".join(str(v) for v in c.features.values()))
    return [m + (f" ({len(f)} contacts)" if len(f) > 1 else "")
            + (": " + ", ".join(x for x in f if x) if any(f) else "")
            for m, f in by_model.items()]


def _contact_text(c) -> str:
    features = ", ".join(f"{k} {v}" for k, v in c.features.items())
    shared = ", ".join(f"{k} = {v}" for k, v in c.shared.items())
    extra = "; ".join(x for x in (features, f"shared {shared}" if shared else "",
                                  f"known {', '.join(c.known)}" if c.known else "",
                                  "fixed " + ", ".join(f"{k} = {v}" for k, v in c.fixed.items())
                                  if c.fixed else "") if x)
    return c.model + (f" ({extra})" if extra else "")


def _state_detail(s) -> str:
    """The data-level detail of a state (Definition 2): solutions or dimension and free
    parameters; the coefficient test's detail is :func:`_coefficient_detail`."""
    e = s.evidence or {}
    if s.status != "ok":
        return s.reason or s.status
    data = e.get("data")
    if data is None:
        return s.reason or "no data-level result"
    if data.get("dimension"):
        free = data.get("free_parameters") or []
        text = f"dimension {data['dimension']}" + (f", free {', '.join(free)}" if free else "")
    elif data.get("solutions") is not None:
        text = count_words(data["solutions"], "solution")
    else:
        text = ""
    reasons = data.get("reasons") or []
    if s.reason and s.reason not in reasons and s.reason != "; ".join(reasons):
        text += ("; " if text else "") + s.reason
    return text


def _coefficient_detail(s) -> str:
    """The coefficient test's detail of a state (Definition 4)."""
    e = s.evidence or {}
    if s.status != "ok":
        return ""
    free = e.get("coefficient_free_parameters", e.get("free_parameters")) or []
    if e.get("dimension"):
        return f"dimension {e['dimension']}" + (f", free {', '.join(free)}" if free else "")
    if e.get("solutions") is None:
        return ""
    return count_words(e["solutions"], "solution")


def _value(v):
    return getattr(v, "value", v)


def _state_levels(s) -> dict:
    """The two levels of a state: data verdict (Definition 2), coefficient verdict
    (Definition 4), and the data reasons where they differ."""
    e = s.evidence or {}
    data = e.get("data")
    coefficient = _value(s.coefficient_verdict) or e.get("coefficient_verdict")
    if s.status != "ok":
        verdict = s.status
    elif data is None:
        verdict, coefficient = "not_computed", coefficient or _value(s.verdict)
    else:
        verdict = _value(s.verdict) or s.status
    differs = data is not None and data.get("agrees") is False
    return {"verdict": verdict, "coefficient": coefficient, "differs": differs,
            "reasons": list(data.get("reasons") or []) if differs else []}


def _pair_levels(p) -> dict:
    """The two levels of a pair: data verdict (Definition 1), the coefficient verdict
    (Definition 3, generic and uniform) and the data reasons where they differ."""
    e = p.evidence or {}
    data = e.get("data")
    coefficient = _value(p.coefficient_verdict) or e.get("coefficient_verdict")
    differs = (data.get("agrees") is False) if data is not None else False
    return {"coefficient": coefficient, "uniform": _value(p.uniform_verdict),
            "differs": differs, "computed_data": data is not None,
            "reasons": list(data.get("reasons") or []) if differs else []}


def _matrix_block(analysis) -> dict:
    names = [s.name for s in analysis.states]
    pairs = {}
    for p in analysis.pairs:
        pairs[(p.a, p.b)] = pairs[(p.b, p.a)] = p
    rows, starred = [], False
    for a in names:
        cells = []
        for b in names:
            value = "self" if a == b else analysis.matrix[a][b]
            p = pairs.get((a, b)) if a != b else None
            coefficient = _pair_levels(p)["coefficient"] if p is not None else None
            differs = coefficient is not None and value in _SYMBOL and coefficient != value \
                and value != "not_checked"
            starred = starred or differs
            title = f"{a} / {b}: {value.replace('_', ' ')}"
            if differs:
                title += f" (coefficients: {coefficient.replace('_', ' ')})"
            cells.append({"value": value, "title": title, "differs": differs,
                          "symbol": "\u2014" if a == b else _SYMBOL.get(value, "?")
                          + ("*" if differs else "")})
        rows.append({"name": a, "short": short_name(a, 24), "cells": cells})
    legend = ("Sensor data (Definition 1): D distinguishable, I indistinguishable, ? inconclusive, "
              "\u00b7 not tested"
              + (" (only transitions are tested)" if analysis.pairs_scope.value == "adjacent"
                 else "")
              + ("; *: the coefficient test (Definition 3) gives another verdict" if starred
                 else "") + ". States: " + ", ".join(f"{i} {n}" for i, n in
                                                     enumerate(names, 1)) + ".")
    return {"kind": "matrix", "states": names, "rows": rows, "legend": legend}


def _feasibility_block(analysis) -> dict:
    failures = []
    for f in analysis.failures:
        remedies = []
        for r in f.remedies:
            checks = [{"test": c.test, "what": " / ".join(c.states) or ", ".join(c.models),
                       "verdict": c.verdict, "passed": c.passed} for c in r.checks]
            remedies.append({"kind": r.kind.value, "description": r.description,
                             "verified": r.verified, "checks": checks})
        failures.append({"target": f.target, "verdict": f.verdict, "remedies": remedies,
                         "tried": f.tried, "searched": list(f.searched), "notes": list(f.notes)})
    classes = [c for c in analysis.classes if len(c) > 1]
    groups: dict[str, dict] = {}  # failures with the same verdict, remedies and notes: once
    for f in failures:
        shape = [(r["kind"], r["description"], r["verified"],
                  [(c["test"], c["verdict"], c["passed"]) for c in r["checks"]])
                 for r in f["remedies"]]
        key = repr((f["verdict"], shape, f["tried"], f["searched"], f["notes"]))
        if key not in groups:
            groups[key] = {**f, "targets": [], "checks": []}
        groups[key]["targets"].append(f["target"])
        for c in (c for r in f["remedies"] for c in r["checks"]):
            text = f"{c['test']} of {c['what']}: {verdict_words(c['verdict'])}"
            groups[key]["checks"].append(text)
    for g in groups.values():  # a re-check repeated (one per remedy) is written once, counted
        counts = {t: g["checks"].count(t) for t in g["checks"]}
        g["checks"] = [t + (f" ({n} remedies)" if n > 1 else "") for t, n in counts.items()]
    return {"kind": "feasibility", "verdict": analysis.feasibility.value,
            "reasons": list(analysis.reasons), "classes": classes, "failures": failures,
            "groups": list(groups.values())}


def _summary_block(analysis) -> dict:
    """The one-screen summary: feasible or not, why in one sentence, what fails, the best
    verified remedy (the one that fixes the most failures)."""
    states = [s.name for s in analysis.states if not s.identifiable]
    pairs = [f"{p.a} / {p.b}" for p in analysis.pairs if not p.distinguishable]
    parts = []
    if states:
        parts.append(f"{len(states)} of {len(analysis.states)} state"
                     f"{'s' if len(analysis.states) != 1 else ''} "
                     f"{'is' if len(states) == 1 else 'are'} not identifiable")
    if pairs:
        parts.append(f"{len(pairs)} of {len(analysis.pairs)} tested pair"
                     f"{'s' if len(analysis.pairs) != 1 else ''} "
                     f"{'is' if len(pairs) == 1 else 'are'} indistinguishable")
    reason = (" and ".join(parts) if parts else
              "every state is identifiable and every tested pair distinguishable") + "."
    fixes: dict[str, list[str]] = {}
    for f in analysis.failures:
        for r in f.remedies:
            if r.verified and f.target not in fixes.setdefault(r.description, []):
                fixes[r.description].append(f.target)
    best = max(fixes.items(), key=lambda kv: len(kv[1]), default=None)
    remedy = None if best is None else {"description": best[0], "fixes": len(best[1]),
                                        "of": len(analysis.failures)}
    return {"kind": "summary", "verdict": analysis.feasibility.value,
            "reason": reason[0].upper() + reason[1:], "states": states, "pairs": pairs,
            "remedy": remedy}


def _sensor_twin(task):
    """The task with the other sensor set: without the wrench if it measures one, else with it."""
    from dataclasses import replace

    return replace(task, wrench=False) if task.wrench else task.with_sensors(["wrench"])


def _state_cell(s) -> str:
    return (_value(s.verdict) if s.status == "ok" and s.verdict is not None else s.status) or ""


def sensor_comparison(task, analysis, source, pairs: str = "all", progress=None) -> dict:
    """The block setting the task's analysis beside the same task with the other sensor set.

    Pose alone and pose + wrist force-torque sensor, whichever the task declares: the
    feasibility, each state's identifiability and the pairs told apart (all at the data
    level, Definitions 1-2), and the pairs whose verdict the wrench changes.  The other
    analysis is read from (or computed into) the same verdict source, without remedies.

    Parameters
    ----------
    task : Task
        The task as declared.
    analysis : TaskAnalysis
        Its analysis (with ``source``).
    source : VerdictSource
        Where the other sensor set's verdicts come from.
    pairs : {"all", "adjacent"}
    progress : cas_plugin.progress.Progress, optional

    Returns
    -------
    dict
        A ``sensors`` block: ``columns``, ``rows`` (``what``, ``cells``), ``changed`` pairs and
        ``unavailable`` (why the other set could not be analysed, else ``None``).

    Examples
    --------
    >>> import os, tempfile
    >>> from cas_plugin.task.analysis import analyse_task
    >>> from cas_plugin.task.spec import task_from_mapping
    >>> from cas_plugin.task.verdicts import VerdictSource, open_base
    >>> t = task_from_mapping({"name": "ex", "dimension": 2, "states": [
    ...     {"name": "vertex-edge", "contacts": [{"model": "paper-A"}]},
    ...     {"name": "edge-vertex", "contacts": [{"model": "paper-B"}]}]})
    >>> src = VerdictSource(open_base(os.path.join(tempfile.mkdtemp(), "u.sqlite")), budget=None)
    >>> block = sensor_comparison(t, analyse_task(t, source=src, remedies=False), src)
    >>> block["columns"], [(r["what"], r["cells"]) for r in block["rows"]][-1], block["changed"]
    (['pose alone', 'pose + wrench'], ('pairs told apart', ['1 of 1', '1 of 1']), [])
    """
    from cas_plugin.errors import CasPluginError
    from cas_plugin.task.analysis import analyse_task

    columns = ["pose alone", "pose + wrench"]
    own = 1 if task.wrench else 0
    block = {"kind": "sensors", "columns": columns, "own": own, "rows": [], "changed": [],
             "unavailable": None}
    try:
        other = analyse_task(_sensor_twin(task), pairs=pairs, source=source, remedies=False,
                             progress=progress)
    except CasPluginError as exc:  # e.g. a contact model without lines of action
        block["unavailable"] = str(exc)
        return block
    both = (analysis, other) if own == 0 else (other, analysis)
    block["rows"].append({"what": "feasibility",
                          "cells": [_value(a.feasibility) for a in both]})
    for s in analysis.states:
        block["rows"].append({"what": f"state {s.name}", "cells": [
            _state_cell(a.state(s.name)) for a in both]})
    block["rows"].append({"what": "pairs told apart", "cells": [
        f"{sum(p.distinguishable for p in a.pairs)} of {len(a.pairs)}" for a in both]})
    for p in both[0].pairs:
        q = both[1].pair(p.a, p.b)
        if _value(p.verdict) != _value(q.verdict):
            block["changed"].append({"a": p.a, "b": p.b,
                                     "cells": [_value(p.verdict), _value(q.verdict)]})
    return block


def _pair_row(p, result, pair: "ModelPair | None") -> dict:
    order = nu = certificate = witness = direction = None
    if result is not None:
        order, nu = result.order, result.nu if result.nu is not None else result.nu_generic
        for name in ("a_to_b", "b_to_a"):  # the first direction with a certificate, named
            d = result.directions.get(name, {}).get("generic")
            if d is not None and d.certificate and pair is not None:
                certificate = tex_math(set_tex(pair.item_tex(x) for x in d.certificate))
                direction = name
                break
        if result.witness and pair is not None:
            items = sorted(result.witness.items(), key=lambda kv: natural_key(kv[0]))
            witness = tex_math(r",\ ".join(f"{pair.b_tex(k)} = {v.replace('-', '- ')}"
                                           if v.lstrip('-') not in pair.a.parameters else
                                           f"{pair.b_tex(k)} = {'-' if v.startswith('-') else ''}"
                                           f"{symbol_tex(v.lstrip('-'))}" for k, v in items))
    levels = _pair_levels(p)
    reason = p.reason or ("same model: the identity map is a witness"
                          if (p.evidence or {}).get("identical_models") else None)
    if reason in levels["reasons"]:
        reason = None  # shown with the other reasons below the row
    return {"a": p.a, "b": p.b, "adjacent": p.adjacent, "verdict": p.verdict.value,
            "coefficient": levels["coefficient"], "uniform": levels["uniform"],
            "differs": levels["differs"], "reasons": levels["reasons"],
            "order": order, "nu": nu, "certificate": certificate, "witness": witness,
            "direction": direction,
            "reason": reason}


def _lists_of_notes(node):
    """The ``notes`` and ``reasons`` lists (of strings) inside the view blocks ``node``."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ("notes", "reasons") and isinstance(value, list) and \
                    all(isinstance(v, str) for v in value):
                yield value
            else:
                yield from _lists_of_notes(value)
    elif isinstance(node, list):
        for value in node:
            yield from _lists_of_notes(value)


def _common_notes(blocks, statements: dict, tabled=frozenset()) -> None:
    """Notes and reasons that recur in the derivations ``blocks``: those of the tables of
    states and pairs (``tabled``) cited as such, the others stated once among the numbered
    statements of the evidence appendix and cited by number where they recur."""
    from collections import Counter

    lists = list(_lists_of_notes(blocks))
    counts = Counter(text for notes in lists for text in set(notes))
    for notes in lists:
        for i, text in enumerate(notes):
            if text in tabled:
                notes[i] = "as stated in the table of the states and pairs"
            elif counts[text] > 1:
                n = statements.setdefault(text, len(statements) + 1)
                notes[i] = f"statement [{n}] of Appendix B"


def _group_evidence(b: ViewBuilder, statements: dict | None = None) -> None:
    """Compact evidence: each distinct source, probability statement and note once (numbered;
    the entries cite them, ``statements``), sample points cut as the displays are (in full in
    the JSON)."""
    from cas_plugin.report.notation import Display

    statements = {} if statements is None else statements
    for e in b.evidence:
        e["origin"] = f"[{statements.setdefault(e['origin'], len(statements) + 1)}]"
        refs = []
        for text in [e["probability"]] + list(e["notes"]):
            if text:
                refs.append(statements.setdefault(text, len(statements) + 1))
        e["statements"] = refs
        e["points"] = [(label, Display(b.compact_rows(d.rows), d.number))
                       for label, d in e["points"]]
    b.statements = [{"number": n, "text": t} for t, n in statements.items()]


def _outcome_result(outcome, cls):
    """The result object of a task-verdict outcome (``None`` unless its status is ``ok``)."""
    if outcome.status != "ok":
        return None
    result = getattr(outcome, "result", None)
    if result is None and getattr(outcome, "data", None) is not None:
        result = cls.from_dict(outcome.data)
    return result


def task_report(task, seed: int = 0, *, source=None, pairs: str = "all",
                progress=None) -> dict:
    """The view of a task report: graph, states, pairwise matrix, feasibility and remedies,
    with the derivations of every state (and of the pairs) as in the paper's Section 4.

    Parameters
    ----------
    task : str, Path or Task
        A task file or a loaded :class:`cas_plugin.task.spec.Task`.
    seed : int
        Recorded for the evidence (verdicts come from the theorem base, seed 0).
    source : VerdictSource, optional
        Where verdicts come from (default: shipped + user theorem base).
    pairs : {"all", "adjacent"}
    progress : cas_plugin.progress.Progress, optional
        Advanced per state and pair of the task's analyses (both sensor sets).

    Examples
    --------
    >>> import os, tempfile
    >>> from cas_plugin.paths import library_dir
    >>> from cas_plugin.task.verdicts import VerdictSource, open_base
    >>> user = open_base(os.path.join(tempfile.mkdtemp(), "u.sqlite"))
    >>> # a budget keeps the shipped rows left inconclusive at a larger one (no budget retries them)
    >>> view = task_report(library_dir() / "tasks" / "planar-peg-in-hole.yaml",
    ...                    source=VerdictSource(user, budget=10))
    >>> view["stem"], [s["id"] for s in view["sections"]]
    ('planar-peg-in-hole', ['overview', 'states', 'pairs'])
    """
    from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult
    from cas_plugin.task.analysis import analyse_task, pair_given
    from cas_plugin.task.compose import compose_task
    from cas_plugin.task.spec import Task, load_task
    from cas_plugin.task.verdicts import VerdictSource

    if not isinstance(task, Task):
        task = load_task(task)
    source = VerdictSource() if source is None else source
    analysis = analyse_task(task, pairs=pairs, source=source, progress=progress)
    composed = {cs.name: cs for cs in compose_task(task)}
    # one wording whether a verdict was read or computed now, so that reports are deterministic
    origin = lambda computed: ("theorem base (results the base lacked are computed by the engine "
                               "and stored in the user base)")
    b = ViewBuilder(max_lines=COMPACT_LINES, max_rows=COMPACT_ROWS)
    names = [s.name for s in analysis.states]

    overview = [prose(task.description or "", " " if task.description else "",
                      f"Dimension {task.dimension}; sensors ", tex_math(", ".join(
                          symbol_tex(s) for s in task.sensors)),
                      (f"; held at known values: {', '.join(task.held_sensors)}"
                       if task.held_sensors else ""),
                      (f"; known task parameters: {', '.join(task.known)}" if task.known else ""),
                      f". {len(names)} states, {len(task.transitions)} transitions; "
                      f"{'every pair' if analysis.pairs_scope.value == 'all' else 'the transitions'}"
                      f" tested for distinguishability ({len(analysis.pairs)} "
                      f"pair{'s' if len(analysis.pairs) != 1 else ''})."
                      + (f" Source: {task.source}." if task.source else "")),
                prose("Decisions in this report \u2014 feasibility, the colours of the graph, the "
                      "matrix and the remedies \u2014 follow the data-level tests: what sensor data "
                      "can tell (Definitions 1-2: which parameters fit every sensor path on a "
                      "state's contact manifold, and whether the paths of one state fit another). "
                      "The paper's Taylor-coefficient verdicts (Definitions 3-4) are shown beside "
                      "them, with the reasons where the two levels differ."),
                graph_block([{"name": s.name, "identifiable": s.identifiable,
                              "verdict": s.verdict.value if s.verdict else s.status,
                              "coefficient": _state_levels(s)["coefficient"]}
                             for s in analysis.states], analysis.transitions,
                            [(p.a, p.b) for p in analysis.pairs if not p.distinguishable]),
                _matrix_block(analysis),
                _feasibility_block(analysis),
                sensor_comparison(task, analysis, source, pairs, progress=progress)]
    overview += [prose("Note: ", n) for n in analysis.notes]
    sections = [{"id": "overview", "title": "Task, graph and feasibility", "blocks": overview}]

    state_blocks = [{"kind": "states", "rows": [
        {"name": s.name, "contacts": _contacts_short(s.contacts),
         **_state_levels(s), "detail": _state_detail(s),
         "coefficient_detail": _coefficient_detail(s)}
        for s in analysis.states]}]
    bound_rows = {}
    for s in analysis.states:
        cs = composed[s.name]
        derivation = [prose("Contacts: ", "; ".join(_contact_text(c) for c in s.contacts), "."),
                      model_block(b, cs.ident_model, "a", "Model")]
        state_blocks.append({"kind": "derivation", "title": f"State {s.name}"
                             + (f": {s.title}" if s.title else ""),
                             "verdict": _state_cell(s), "blocks": derivation})
        outcome = source.identifiability(cs.ident_model)
        result = _outcome_result(outcome, IdentifiabilityResult)
        if result is not None:
            derivation.append(identifiability_block(b, cs.ident_model, result,
                                                    origin(outcome.computed)))
            bound_rows[s.name] = {"ours": {**result.bounds, "nu": result.nu,
                                           "nu_certificate": result.nu_certificate}}
        else:
            derivation.append(prose(f"No identifiability verdict: {outcome.reason}."))
    if bound_rows:
        state_blocks.append(bounds_block("Bounds of the number of equations for identifiability "
                                         "(as Table 1)", TABLE1_COLUMNS, bound_rows))
    sections.append({"id": "states", "title": "States and their identifiability",
                     "blocks": state_blocks})

    failing = {(p.a, p.b) for p in analysis.pairs if not p.distinguishable}
    full = len(analysis.pairs) <= FULL_PAIR_LIMIT
    pair_rows, pair_blocks, dist_rows = [], [], {}
    for p in analysis.pairs:
        ca, cb = composed[p.a], composed[p.b]
        result = pair = None
        if not (p.evidence or {}).get("identical_models"):
            outcome = source.distinguishability(ca.model, cb.model, pair_given(ca, cb) or None)
            result = _outcome_result(outcome, DistinguishabilityResult)
            if result is not None:
                ma, mb = ((ca.model, cb.model) if result.model_a == ca.model.name or
                          result.model_a != cb.model.name else (cb.model, ca.model))
                pair = ModelPair(b, ma, mb, result)
                if full or (p.a, p.b) in failing or p.adjacent:
                    pair_blocks.append({"kind": "derivation", "title": f"States {p.a} and {p.b}",
                                        "verdict": p.verdict.value, "blocks": [
                                            distinguishability_block(b, ma, mb, result,
                                                                     origin(outcome.computed))]})
                dist_rows[f"{p.a} / {p.b}"] = {"ours": {**result.bounds, "nu": result.nu,
                                                         "nu_certificate": result.nu_certificate}}
        pair_rows.append(_pair_row(p, result, pair))
    pair_section = [{"kind": "pairs", "rows": pair_rows}]
    if not full:
        pair_section.append(prose("Derivations follow for the pairs joined by a transition and "
                                  "for every pair not proved distinguishable."))
    pair_section += pair_blocks
    if dist_rows:
        pair_section.append(bounds_block("Bounds of the number of equations for "
                                         "distinguishability (as Table 2)", TABLE2_COLUMNS,
                                         dist_rows))
    sections.append({"id": "pairs", "title": "Distinguishability of the states",
                     "blocks": pair_section})
    abstract = [_summary_block(analysis), prose(f"Design report for the task {task.name}: can a contact-state estimator "
                      "work with these contact models and sensors? Each state's model is tested "
                      "for identifiability and the states for distinguishability at two levels: "
                      "from sensor data (the paper's Definitions 2 and 1), which decides, and "
                      "from Taylor coefficients (Definitions 4 and 3); numbers in parentheses "
                      "are equation numbers of this report.")]
    statements: dict[str, int] = {}
    tabled = {r for blk in state_blocks[:1] + [{"rows": pair_rows}] for row in blk["rows"]
              for r in row["reasons"]}
    _common_notes([blk for sec in sections for blk in sec["blocks"] if blk["kind"] == "derivation"],
                  statements, tabled)
    _group_evidence(b, statements)
    title = task.title or f"Task {task.name}"
    view = finish_view(b, title, abstract, sections, seed, graph=True, kind="task", stem=task.name)
    view["statements"] = b.statements
    view["meta_lines"].append("Verdicts: the shipped theorem base, then the user base; a result "
                              "missing from both is computed by the engine (same seed, same "
                              "result) and stored in the user base.")
    return view
