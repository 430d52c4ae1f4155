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
    """The analysed task as a :class:`networkx.DiGraph`: states are nodes, transitions edges.

    Parameters
    ----------
    analysis : TaskAnalysis or dict
        From :func:`~cas_plugin.task.analysis.analyse_task`, or its ``to_dict()`` (an
        analysis read back from JSON gives the same graph).

    Returns
    -------
    networkx.DiGraph
        Node attributes: ``title``, ``model`` (the state's model in the theorem base),
        ``contacts`` (model names), ``identifiability`` (the data-level verdict of
        Definition 2, or the status when there is none), ``identifiable`` (bool or
        ``None``) and ``indistinguishability_class`` (index into ``analysis.classes``).
        Edge attribute: ``distinguishability`` (the data-level verdict of Definition 1 for
        the pair, ``"not_checked"`` when the pair was not tested).  Graph attributes:
        ``task``, ``feasibility`` and ``pairs`` (every tested pair, on a transition or not:
        ``a``, ``b``, ``adjacent``, ``verdict``).

    See Also
    --------
    export_text : the same graph as GraphML, DOT or node-link JSON.

    Examples
    --------
    >>> from cas_plugin.base.queries import TheoremBase
    >>> from cas_plugin.paths import library_dir
    >>> from cas_plugin.task import VerdictSource, analyse_task, load_task
    >>> task = load_task(library_dir() / "tasks" / "fig3-vertex-two-faces.yaml")
    >>> base = TheoremBase.open(library_dir() / "theorem_base.sqlite")
    >>> analysis = analyse_task(task, source=VerdictSource(base), remedies=False)
    >>> g = task_graph(analysis)
    >>> sorted(g.nodes), g.graph["feasibility"]
    (['front-face', 'side-face'], 'infeasible')
    >>> g.nodes["front-face"]["identifiability"], g.nodes["front-face"]["contacts"]
    ('locally_identifiable', ['paper-Cprime'])
    >>> g.edges["front-face", "side-face"]["distinguishability"]
    'indistinguishable'
    >>> task_graph(analysis.to_dict()).edges == g.edges
    True
    >>> base.close()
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
