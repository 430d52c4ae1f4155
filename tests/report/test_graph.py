"""The task graph (cas_plugin.report.graph): Graphviz dot routes every edge around the states.

CI installs Graphviz (Debian ``graphviz``); the layered fallback is tested with ``dot`` hidden.
"""

from __future__ import annotations

import shutil

import pytest

from cas_plugin.report.graph import _arrows, graph_block, graph_layout
from cas_plugin.task import analyse_task, load_task

TASKS = ("cube-in-corner", "planar-peg-in-hole", "peg-in-hole-3d", "fig3-vertex-two-faces")
NODE_H = 34


def _graph(repo_root, name, engine="auto"):
    task = load_task(repo_root / "library" / "tasks" / f"{name}.yaml")
    a = analyse_task(task, remedies=False)  # shipped base: no engine call
    states = [{"name": s.name, "identifiable": s.identifiable,
               "verdict": s.verdict.value if s.verdict else None} for s in a.states]
    confusable = [(p.a, p.b) for p in a.pairs if not p.distinguishable]
    return task, graph_block(states, task.transitions, confusable, engine=engine)


def _bezier(points, samples=24):
    xy = list(zip(points[::2], points[1::2]))
    for i in range(0, len(xy) - 3, 3):
        p0, p1, p2, p3 = xy[i:i + 4]
        for k in range(samples + 1):
            t = k / samples
            u = 1 - t
            yield tuple(u ** 3 * a + 3 * u * u * t * b + 3 * u * t * t * c + t ** 3 * d
                        for a, b, c, d in zip(p0, p1, p2, p3))


def _inside(point, node, margin=1.0):
    (x, y), (cx, cy, w) = point, node
    return abs(x - cx) < w / 2 - margin and abs(y - cy) < NODE_H / 2 - margin


@pytest.mark.parametrize("name", TASKS)
def test_dot_routes_no_edge_through_a_state(repo_root, name):
    if shutil.which("dot") is None:
        pytest.fail("Graphviz dot is not on PATH: install the Debian package graphviz "
                    "(.ci/run does)")
    task, g = _graph(repo_root, name)
    layout = g["layout"]
    assert layout["engine"] == "dot"
    ends = {f"t{k}": (a, b) for k, (a, b, _) in enumerate(_arrows(task.transitions))}
    ends.update({f"c{k}": pair for k, pair in enumerate(g["confusable"][:g["arcs"]])})
    assert set(layout["edges"]) == set(ends)  # every arrow and drawn arc has its spline
    for edge, (a, b) in ends.items():
        points = layout["edges"][edge]
        assert len(points) % 2 == 0 and (len(points) // 2 - 1) % 3 == 0
        for other, node in layout["nodes"].items():
            if other not in (a, b):
                assert not any(_inside(p, node) for p in _bezier(points)), (edge, a, b, other)
    # the same drawing in the report's SVG and TikZ, twice the same
    assert g["svg"].count("<path") >= len(ends) and " C " in g["svg"]
    assert ".. controls" in g["tikz"]
    assert _graph(repo_root, name)[1]["svg"] == g["svg"]


def test_without_dot_the_layered_layout_draws_the_graph(repo_root, monkeypatch):
    monkeypatch.setenv("PATH", "")
    task, g = _graph(repo_root, "planar-peg-in-hole")
    assert g["layout"]["engine"] == "layered" and "edges" not in g["layout"]
    assert g["svg"].count("<line") == len(_arrows(task.transitions))
    assert g["svg"].count("stroke-dasharray") == g["arcs"] == 5
    forced = graph_layout(["a", "b"], [["a", "b"]], engine="layered")
    assert forced["engine"] == "layered"
    with pytest.raises(ValueError, match="unknown graph layout engine"):
        graph_layout(["a"], [], engine="neato")
