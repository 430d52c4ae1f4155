"""Export of a task's state graph: GraphML, Graphviz DOT or node-link JSON.

The graph is rebuilt from a :class:`~cas_plugin.task.results.TaskAnalysis` (or its
``to_dict()``), so an analysis read back from JSON exports the same graph.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import networkx as nx

from cas_plugin.paths import write_atomic
from cas_plugin.task.analysis import build_graph, graph_dict

__all__ = ["FORMATS", "export_text", "task_graph", "write_export"]

FORMATS = ("graphml", "dot", "json")


def task_graph(analysis) -> nx.DiGraph:
    """The analysed task as a :class:`networkx.DiGraph` (nodes: states; edges: transitions).

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> a = NS(to_dict=lambda: {"states": [{"name": "s", "title": "", "model": "m",
    ...     "contacts": [{"model": "m"}], "verdict": "globally_identifiable",
    ...     "status": "ok", "identifiable": True}], "transitions": [], "pairs": [],
    ...     "classes": [["s"]], "task": "t", "feasibility": "feasible"})
    >>> task_graph(a).nodes["s"]["identifiability"]
    'globally_identifiable'
    """
    data = analysis if isinstance(analysis, dict) else analysis.to_dict()
    g = build_graph(data["states"], data["transitions"], data["pairs"], data["classes"])
    g.graph.update(task=data["task"], feasibility=data["feasibility"])
    return g


def _plain_graph(g: nx.DiGraph) -> nx.DiGraph:
    """A copy whose attributes GraphML can store (lists as text, None left out)."""
    h = nx.DiGraph()
    fix = lambda attrs: {k: (", ".join(map(str, v)) if isinstance(v, list) else v)
                         for k, v in attrs.items() if v is not None and not isinstance(v, dict)}
    h.add_nodes_from((n, fix(a)) for n, a in g.nodes(data=True))
    h.add_edges_from((u, v, fix(a)) for u, v, a in g.edges(data=True))
    h.graph.update({k: v for k, v in g.graph.items() if isinstance(v, str)})
    return h


def _dot_id(text) -> str:
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


_NODE_COLOURS = {True: "palegreen", False: "lightpink", None: "lightgrey"}


def _dot(g: nx.DiGraph) -> str:
    lines = [f"digraph {_dot_id(g.graph.get('task', 'task'))} {{",
             f"  label={_dot_id('feasibility: ' + str(g.graph.get('feasibility', '')))};",
             "  node [shape=box, style=filled];"]
    for n, a in g.nodes(data=True):
        label = f"{n}\n{', '.join(a.get('contacts', []))}\n{a.get('identifiability')}"
        lines.append(f"  {_dot_id(n)} [label={_dot_id(label)}, "
                     f"fillcolor={_NODE_COLOURS.get(a.get('identifiable'), 'lightgrey')}];")
    for u, v, a in g.edges(data=True):
        verdict = a.get("distinguishability", "")
        colour = "darkgreen" if verdict == "distinguishable" else "red"
        lines.append(f"  {_dot_id(u)} -> {_dot_id(v)} [label={_dot_id(verdict)}, "
                     f"color={colour}];")
    for p in g.graph.get("pairs", []):
        if not p["adjacent"] and p["verdict"] != "distinguishable":
            lines.append(f"  {_dot_id(p['a'])} -> {_dot_id(p['b'])} [dir=none, style=dashed, "
                         f"color=red, constraint=false, label={_dot_id(p['verdict'])}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def export_text(analysis, fmt: str) -> str:
    """The state graph as text in ``fmt`` (``graphml``, ``dot`` or ``json``)."""
    g = task_graph(analysis)
    if fmt == "json":
        return json.dumps({"task": g.graph["task"], "feasibility": g.graph["feasibility"],
                           **graph_dict(g)}, indent=2, sort_keys=True) + "\n"
    if fmt == "dot":
        return _dot(g)
    if fmt == "graphml":
        buf = io.BytesIO()
        nx.write_graphml(_plain_graph(g), buf, encoding="utf-8")
        return buf.getvalue().decode("utf-8")
    raise ValueError(f"unknown export format {fmt!r}; use one of {', '.join(FORMATS)}")


def write_export(text: str, path) -> Path:
    """Write ``text`` atomically (temporary file in the same folder, then ``os.replace``)."""
    return write_atomic(path, text)
