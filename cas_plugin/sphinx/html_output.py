"""HTML of the view blocks, through the report's HTML partials, and the page style."""

from __future__ import annotations

from cas_plugin.report.layouts import html_environment

__all__ = [
    "CSS",
    "render_html",
]


CSS = """<style>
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
    env = html_environment()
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
    """The task graph as inline SVG: the report's drawing when the block carries it (task
    pages), else states on a circle with transitions as arrows."""
    from html import escape

    if block.get("svg"):
        arcs = (" Dashed arcs join states that cannot be told apart."
                if block.get("arcs") else "")
        svg = block["svg"].replace("<svg ", '<svg style="max-width:100%;height:auto" ', 1)
        return (f'<figure class="cas-task-graph">{svg}<figcaption>Contact states (green: '
                f"identifiable, red: not, yellow: undecided) and transitions.{arcs}"
                "</figcaption></figure>")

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
