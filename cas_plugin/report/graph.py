"""The task graph: a deterministic layered layout, drawn as SVG (HTML) and TikZ (LaTeX).

States are coloured by identifiability and joined by dashed arcs when their
pair is not proved distinguishable; transitions are arrows.
"""

from __future__ import annotations

from typing import Sequence

from cas_plugin.report.escape import TexSafe, tex_escape, verdict_words

__all__ = [
    "MAX_ARCS",
    "graph_block",
    "graph_layout",
    "short_name",
]


_NODE_H, _DX, _DY, _CHAR, _ARC = 34, 60, 26, 7.2, 40  # px: node height, gaps, character, arcs
MAX_ARCS = 12  # more pairs not proved distinguishable are left to the matrix


def graph_layout(states: Sequence[str], transitions: Sequence[Sequence[str]],
                 confusable: Sequence[Sequence[str]] = (), engine: str = "auto") -> dict:
    """Layered layout of the task graph: Graphviz ``dot`` when it is on PATH, else our own.

    ``dot`` (Debian package ``graphviz``) ranks the states from left to right and routes
    every transition and every arc of ``confusable`` pairs as a spline around the state
    boxes.  Without it (or with ``engine="layered"``), states are placed in breadth-first
    layers from the first state (networkx ``bfs_layers`` on the undirected graph; states
    not reached start new layers), each layer a column in task order, and arcs bend over
    the columns.  Both are deterministic.

    Returns ``{"nodes": {name: (x, y, width)}, "width": W, "height": H, "engine": ...}`` in
    px, ``(x, y)`` being a node's centre; with ``dot`` also ``"edges"``: per drawn edge id
    (``t<k>`` the k-th arrow of :func:`_arrows`, ``c<k>`` the k-th confusable pair) the
    points ``[x0, y0, x1, y1, ...]`` of a cubic Bezier spline (1 + 3m points).

    Examples
    --------
    >>> g = graph_layout(["a", "b", "c"], [["a", "b"], ["a", "c"]], engine="layered")
    >>> g["nodes"]["b"][0] > g["nodes"]["a"][0], g["nodes"]["b"][1] < g["nodes"]["c"][1]
    (True, True)
    """
    if engine not in ("auto", "dot", "layered"):
        raise ValueError(f"unknown graph layout engine {engine!r}")
    widths = {s: max(70.0, _CHAR * len(short_name(s)) + 24) for s in states}
    if engine != "layered":
        layout = _dot_layout(states, transitions, confusable, widths)
        if layout is not None or engine == "dot":
            return layout
    return _layered_layout(states, transitions, widths)


def _dot_layout(states, transitions, confusable, widths) -> dict | None:
    """The layout computed by Graphviz ``dot`` (``None`` when it is missing or fails)."""
    import json
    import shutil
    import subprocess

    exe = shutil.which("dot")
    if exe is None:
        return None
    ids = {s: f"n{i}" for i, s in enumerate(states)}
    # the labels are drawn by us: dot only needs the box sizes (pt = px here)
    lines = ["digraph task {", "rankdir=LR; nodesep=0.5; ranksep=0.9; splines=true;",
             f'node [shape=box, fixedsize=true, height={_NODE_H / 72:.4f}, label=""];']
    lines += [f"{ids[s]} [width={widths[s] / 72:.4f}];" for s in states]
    lines += [f'{ids[a]} -> {ids[b]} [dir=none, id="t{k}"];'
              for k, (a, b, _) in enumerate(_arrows(transitions))]
    lines += [f'{ids[a]} -> {ids[b]} [dir=none, constraint=false, id="c{k}"];'
              for k, (a, b) in enumerate(confusable)]
    lines.append("}")
    try:
        proc = subprocess.run([exe, "-Tjson"], input="\n".join(lines), capture_output=True,
                              text=True, timeout=20, check=True)
        data = json.loads(proc.stdout)
        _, _, bw, bh = (float(v) for v in data["bb"].split(","))
        pad = 4.0

        def xy(text):
            x, y = (float(v) for v in text.split(",")[-2:])
            return round(x + pad, 1), round(bh - y + pad, 1)  # dot's y grows upwards

        by_id = {o["name"]: o for o in data.get("objects", [])}
        nodes = {s: (*xy(by_id[ids[s]]["pos"]), round(widths[s], 1)) for s in states}
        edges = {e["id"]: [c for p in e["pos"].split() for c in xy(p)]
                 for e in data.get("edges", [])}
    except (OSError, subprocess.SubprocessError, ValueError, KeyError):
        return None
    return {"nodes": nodes, "width": round(bw + 2 * pad, 1), "height": round(bh + 2 * pad, 1),
            "engine": "dot", "edges": edges}


def _layered_layout(states, transitions, widths) -> dict:
    import networkx as nx

    graph = nx.Graph()
    graph.add_nodes_from(states)
    graph.add_edges_from((a, b) for a, b in transitions)
    order = {s: i for i, s in enumerate(states)}
    layers, seen = [], set()
    for start in states:
        if start in seen:
            continue
        for layer in nx.bfs_layers(graph, [start]):
            layers.append(sorted(layer, key=order.get))
            seen.update(layer)
    col_w = [max(widths[s] for s in layer) for layer in layers]
    # room above the nodes for the arcs joining states that cannot be told apart
    height = max(len(layer) for layer in layers) * (_NODE_H + _DY) + _DY + _ARC
    nodes, x = {}, _DX / 2
    for layer, w in zip(layers, col_w):
        top = _ARC + (height - _ARC - len(layer) * (_NODE_H + _DY) + _DY) / 2
        for i, s in enumerate(layer):
            nodes[s] = (round(x + w / 2, 1), round(top + i * (_NODE_H + _DY) + _NODE_H / 2, 1),
                        round(widths[s], 1))
        x += w + _DX
    return {"nodes": nodes, "width": round(x - _DX / 2, 1), "height": round(height, 1),
            "engine": "layered"}


def short_name(name: str, limit: int = 30) -> str:
    """``name`` cut to ``limit`` characters with an ellipsis (graph nodes, matrix rows)."""
    return name if len(name) <= limit else name[: limit - 1] + "\u2026"


_FILL = {True: "#e3f4df", False: "#f9dede", None: "#f6ecd2"}
_STROKE = {True: "#2d7a1f", False: "#a12a2a", None: "#8a6a10"}
_TIKZ = {True: "green!12", False: "red!12", None: "yellow!15"}


def graph_block(states: Sequence[dict], transitions, confusable, engine: str = "auto") -> dict:
    """The task graph: transitions as arrows, states coloured by identifiability and
    joined by dashed arcs when their pair is not proved distinguishable.

    ``states``: ``{"name", "identifiable"}`` mappings, in task order; ``confusable``:
    the pairs ``(a, b)`` not proved distinguishable; ``engine``: see :func:`graph_layout`.

    Examples
    --------
    >>> g = graph_block([{"name": "a", "identifiable": True}, {"name": "b"}], [["a", "b"]],
    ...                 [("a", "b")])
    >>> g["svg"].count("<rect"), "marker-end" in g["svg"], g["tikz"].count(r"\\node")
    (2, True, 2)
    >>> g["svg"].count("stroke-dasharray")
    1
    """
    names = [s["name"] for s in states]
    confusable = [tuple(pair) for pair in confusable]
    drawn = confusable if len(confusable) <= MAX_ARCS else []  # beyond, the matrix says it
    layout = graph_layout(names, transitions, drawn, engine=engine)
    return {"kind": "graph", "layout": layout, "states": list(states),
            "transitions": [list(t) for t in transitions], "confusable": confusable,
            "arcs": len(drawn), "svg": _svg(layout, states, transitions, drawn),
            "tikz": _tikz(layout, states, transitions, drawn)}


def _arrows(transitions) -> list[tuple[str, str, bool]]:
    """Transitions as arrows; a transition and its reverse make one double arrow."""
    pairs = {(a, b) for a, b in transitions}
    out, seen = [], set()
    for a, b in transitions:
        if (a, b) in seen:
            continue
        both = (b, a) in pairs and a != b
        seen.update({(a, b), (b, a)} if both else {(a, b)})
        out.append((a, b, both))
    return out


def _edge_points(a, b, nodes):
    """Endpoints of a segment between two node boxes, clipped at their borders."""
    (x1, y1, w1), (x2, y2, w2) = nodes[a], nodes[b]
    dx, dy = x2 - x1, y2 - y1

    def clip(w, sign):
        hx, hy = w / 2, _NODE_H / 2
        t = min(hx / abs(dx) if dx else 1e9, hy / abs(dy) if dy else 1e9)
        return sign * dx * t, sign * dy * t

    ax, ay = clip(w1, 1)
    bx, by = clip(w2, -1)
    return (round(x1 + ax, 1), round(y1 + ay, 1), round(x2 + bx, 1), round(y2 + by, 1))


def _svg_spline(points) -> str:
    """SVG path data of a cubic Bezier spline ``[x0, y0, x1, y1, ...]`` (1 + 3m points)."""
    xy = [f"{points[i]} {points[i + 1]}" for i in range(0, len(points), 2)]
    return f"M {xy[0]} " + " ".join(f"C {', '.join(xy[i:i + 3])}" for i in range(1, len(xy), 3))


def _svg(layout, states, transitions, confusable) -> str:
    import markupsafe

    esc = markupsafe.escape
    nodes = layout["nodes"]
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" role="img" width="{layout["width"]}" '
             f'height="{layout["height"]}" viewBox="0 0 {layout["width"]} {layout["height"]}" '
             'font-family="DejaVu Sans, sans-serif" font-size="13">',
             "<title>Task graph: states and transitions</title>",
             '<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" '
             'markerHeight="7" orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" '
             'fill="#333"/></marker></defs>']
    splines = layout.get("edges", {})
    for k, (a, b) in enumerate(confusable):
        if f"c{k}" in splines:
            d = _svg_spline(splines[f"c{k}"])
        else:  # an arc, so that it does not run through the states between the two
            (x1, y1, _), (x2, y2, _) = nodes[a], nodes[b]
            cx = round((x1 + x2) / 2 + (y1 - y2) * 0.3, 1)
            cy = round((y1 + y2) / 2 - abs(x2 - x1) * 0.3 - _NODE_H, 1)
            d = (f"M {x1} {round(y1 - _NODE_H / 2, 1)} Q {cx} {cy} {x2} "
                 f"{round(y2 - _NODE_H / 2, 1)}")
        parts.append(f'<path d="{d}" fill="none" stroke="#a12a2a" stroke-width="2" '
                     'stroke-dasharray="6 4"><title>'
                     f'{esc(a)} and {esc(b)} cannot be told apart</title></path>')
    for k, (a, b, both) in enumerate(_arrows(transitions)):
        start = ' marker-start="url(#arrow)"' if both else ""
        arrow = "\u2194" if both else "\u2192"
        title = f"<title>{esc(a)} {arrow} {esc(b)}</title>"
        if f"t{k}" in splines:
            parts.append(f'<path d="{_svg_spline(splines[f"t{k}"])}" fill="none" stroke="#333" '
                         f'stroke-width="1.5" marker-end="url(#arrow)"{start}>{title}</path>')
            continue
        x1, y1, x2, y2 = _edge_points(a, b, nodes)
        parts.append(f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="#333" '
                     f'stroke-width="1.5" marker-end="url(#arrow)"{start}>{title}</line>')
    for s in states:
        x, y, w = nodes[s["name"]]
        ok = s.get("identifiable")
        coefficient = s.get("coefficient")
        extra = (f" (coefficients: {verdict_words(coefficient)})"
                 if coefficient and coefficient != s.get("verdict") else "")
        parts.append(f'<g><title>{esc(s["name"])}: '
                     f'{esc(verdict_words(s.get("verdict") or "no verdict"))}{esc(extra)}'
                     f'</title><rect x="{round(x - w / 2, 1)}" y="{round(y - _NODE_H / 2, 1)}" '
                     f'width="{w}" height="{_NODE_H}" rx="8" fill="{_FILL[ok]}" '
                     f'stroke="{_STROKE[ok]}" stroke-width="1.5"/><text x="{x}" y="{y + 4.5}" '
                     f'text-anchor="middle">{esc(short_name(s["name"]))}</text></g>')
    parts.append("</svg>")
    return markupsafe.Markup("".join(parts))


def _tikz(layout, states, transitions, confusable) -> TexSafe:
    # same coordinates as the SVG, scaled to fit the text width (y grows downwards there)
    scale = min(1.0, 430.0 / max(layout["width"], 1))  # 430 pt of text width
    nodes = layout["nodes"]

    def pt(x, y):
        return f"({x * scale:.1f}pt,{-y * scale:.1f}pt)"

    font = next(f for limit, f in ((0.75, "small"), (0.6, "footnotesize"), (0.5, "scriptsize"),
                                   (0.0, "tiny")) if scale >= limit)
    lines = [f"\\begin{{tikzpicture}}[font=\\{font}]"]
    for i, s in enumerate(states):
        x, y, w = nodes[s["name"]]
        ok = s.get("identifiable")
        lines.append(f"\\node[draw, rounded corners, fill={_TIKZ[ok]}, minimum height="
                     f"{_NODE_H * scale:.1f}pt, minimum width={w * scale:.1f}pt, inner sep=2pt] "
                     f"(n{i}) at {pt(x, y)} {{{tex_escape(short_name(s['name']))}}};")
    index = {s["name"]: i for i, s in enumerate(states)}
    splines = layout.get("edges", {})

    def spline(points):
        xy = [pt(points[i], points[i + 1]) for i in range(0, len(points), 2)]
        return xy[0] + "".join(f" .. controls {xy[i]} and {xy[i + 1]} .. {xy[i + 2]}"
                               for i in range(1, len(xy), 3))

    for k, (a, b) in enumerate(confusable):
        path = spline(splines[f"c{k}"]) if f"c{k}" in splines else (
            f"(n{index[a]}.north) to[bend left=25] (n{index[b]}.north)")
        lines.append(f"\\draw[red!70!black, dashed, thick] {path};")
    for k, (a, b, both) in enumerate(_arrows(transitions)):
        path = spline(splines[f"t{k}"]) if f"t{k}" in splines else (
            f"(n{index[a]}) -- (n{index[b]})")
        lines.append(f"\\draw[{'<->' if both else '->'}, >=stealth, thick] {path};")
    lines.append(r"\end{tikzpicture}")
    return TexSafe("\n".join(lines))
