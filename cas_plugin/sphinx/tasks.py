"""The view blocks of ``.. cas-plugin-task::``: the task analysis of :mod:`cas_plugin.task`."""

from __future__ import annotations

from pathlib import Path

from cas_plugin.report import graph_block
from cas_plugin.report.builder import prose
from cas_plugin.report.escape import verdict_words
from cas_plugin.sphinx.blocks import verdict_paragraph

__all__ = [
    "LEVELS_NOTE",
    "task_blocks",
]


def task_blocks(path: Path, tb, pairs: str, cache: Path | None = None) -> list[dict]:
    """View blocks of a task: graph figure, pairwise matrix, verdict and remedies.

    The analysis is :mod:`cas_plugin.task`'s (its result's ``to_dict()``), read
    from the base ``tb`` and computing-then-caching only what the base lacks.
    """
    data = _task_analysis(path, tb, pairs, cache)
    states = [s["name"] for s in data["states"]]
    blocks = [{"kind": "heading", "title": f"Task {data['name']}"}]
    if data.get("title") or data.get("description"):
        blocks.append(prose(" ".join(x for x in (data.get("title"), data.get("description"))
                                     if x)))
    # the report's drawing (Graphviz dot when on PATH), the same SVG as in the task reports
    drawing = graph_block([{"name": s["name"], "identifiable": s.get("identifiable"),
                            "verdict": s.get("identifiability"),
                            "coefficient": s.get("coefficient")} for s in data["states"]],
                          data["transitions"], data.get("confusable", []))
    blocks.append({"kind": "graph", "states": states,
                   "edges": [tuple(e) for e in data["transitions"]], "svg": str(drawing["svg"]),
                   "arcs": drawing["arcs"], "confusable": drawing["confusable"]})
    blocks.append(prose(LEVELS_NOTE))
    blocks.append({"kind": "states", "rows": [
        {"name": s["name"], "models": ", ".join(s.get("models", [])),
         "verdict": s.get("identifiability"), "coefficient": s.get("coefficient")}
        for s in data["states"]]})
    blocks.append({"kind": "matrix", "states": states, "cells": data["matrix"]})
    if data.get("differences"):
        blocks.append({"kind": "differences", "rows": data["differences"]})
    blocks.append(verdict_paragraph(data["feasibility"], _task_sentence(data)))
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
    from cas_plugin.base.queries import TheoremBase
    from cas_plugin.base.store import Store, user_base_path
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
                       "identifiability": verdict, "identifiable": s.get("identifiable"),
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
            checks = ", ".join(f"{c['test']}: {verdict_words(c['verdict'] or c['status'])}"
                               for c in r["checks"])
            remedies.append({"target": f["target"], "text": f"{r['description']} \u2014 "
                             + ("verified" if r["verified"] else "not verified")
                             + f" by the engine ({checks})"})
        if not f["remedies"]:
            searched = ", ".join(verdict_words(k) for k in f.get("searched", []))
            remedies.append({"target": f["target"], "text": f"no remedy found ({f['tried']} "
                             "candidates re-checked" + (f"; searched: {searched}" if searched
                                                        else "") + ")"})
    return {"name": d["task"], "title": d.get("title"), "description": d.get("description"),
            "states": states, "transitions": [tuple(t[:2]) for t in d["transitions"]],
            "confusable": [(p["a"], p["b"]) for p in d.get("pairs", [])
                           if not p.get("distinguishable")],
            "matrix": d["matrix"], "classes": d["classes"], "feasibility": d["feasibility"],
            "reasons": d.get("reasons", []), "remedies": remedies, "differences": differences}
