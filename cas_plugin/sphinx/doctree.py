"""The placeholder node of the directives and its docutils rendering for non-HTML builders.

Math becomes ``nodes.math``/``nodes.math_block`` from the same SymPy LaTeX as
the HTML pages, never raw HTML.
"""

from __future__ import annotations

from docutils import nodes

from cas_plugin.report.escape import verdict_words
from cas_plugin.report.notation import Display
from cas_plugin.sphinx.blocks import model_intro

__all__ = [
    "NODE_RENDERERS",
    "cas_plugin_view",
]


class cas_plugin_view(nodes.General, nodes.Element):  # noqa: N801 - docutils node naming
    """Placeholder for rendered results; ``node["blocks"]`` holds report view blocks.

    Replaced when the doctree is resolved (see :func:`cas_plugin.sphinx.setup`), by raw HTML for
    HTML builders and by docutils nodes otherwise.
    """


def _math_node(m):
    return nodes.math(m.tex, m.tex) if m is not None else nodes.Text("\u2014")


def _display_node(d):
    if d is None or not d.rows:
        return []
    tex = str(Display(d.rows, None).tex)  # no \tag: Sphinx wraps the body in split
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
           _para(*model_intro(block))]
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
        out.append(_para(f"Verdict: {verdict_words(block['verdict'])}; the solutions form a set "
                         f"of dimension {block['dimension']}, free parameters ",
                         *block["free"], "."))
        out += _display_node(block["family"])
    else:
        out.append(_para(f"Verdict: {verdict_words(block['verdict'])}: {block['solutions']} "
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
    verdict = f"Sensor data: {verdict_words(block['verdict'])}"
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
                     f"{verdict_words(block['coefficient_verdict'])}."))
    if block["decided"]:
        out.append(_para(f"Along the branch of the contact manifold the sensors have "
                         f"{block['manifold_dimension']} free coordinates; the data determine "
                         f"{block['observed']} independent observable functions."))
    rows = [[q["math"], verdict_words(q["verdict"]), q["count"],
             verdict_words(q["coefficient"]) if q["coefficient"] else None]
            for q in block["parameters"]]
    rows += [[q["math"], verdict_words(q["verdict"]) + f" ({q['name']}"
              + (f"; direction {q['direction']}" if q["direction"] else "") + ")", q["count"],
              verdict_words(q["coefficient"]) if q["coefficient"] else None]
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


def _direction_nodes(d, level: str, certificate: tuple[str, str], witness: str) -> list:
    """The certificate and the witness sentences of one direction ``d`` of a pair.

    ``level`` is ``sensor data`` or the strength of the coefficient test; ``certificate`` the
    words before and after the certificate; ``witness`` the sentence on the witness map.
    """
    where = f"{d['direction'].replace('_', ' ')}, {level}: "
    out = []
    if d["certificate"] is not None:
        out.append(_para(where + certificate[0], d["certificate"], certificate[1]))
    if d["witness"] is not None:
        out.append(_para(where + witness))
    return out


def _node_data_distinguishability(block):
    """What sensor data can tell about a pair (Definition 1), for non-HTML builders."""
    out = [nodes.rubric("", "What sensor data can tell (Definition 1)"),
           _para(f"Sensor data: {verdict_words(block['verdict'])}. Coefficients (Definition 3): "
                 f"{verdict_words(block['coefficient_verdict'])} (uniform strength: "
                 f"{verdict_words(block['uniform_verdict'])}).")]
    out.append(_table(["direction", "sensor data (Def. 1)", "coefficients (Def. 3, generic)"],
                      [[f"{d['direction'].replace('_', ' ')}: {d['question']}", d["outcome"],
                        verdict_words(d["coefficient"]) if d["coefficient"] else None]
                       for d in block["directions"]]))
    for d in block["directions"]:
        out += _direction_nodes(d, "sensor data", ("the data-level equations ",
                                                   " have no common solution."),
                                "every path fits with the map" + (
                                    f" (proved: {d['proof']}):" if d["witness_proved"]
                                    else " (not proved):"))
        if d["witness"] is not None:
            out += _display_node(d["witness"])
    return out + _reasons_nodes(block)


def _node_parameters(block):
    return [_table(["parameter", "verdict", "values"],
                   [[q["math"], verdict_words(q["verdict"]), q["count"]]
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
        out += _direction_nodes(d, d["strength"], ("the certificate ", " alone has no solution."),
                                f"the witness map (display {d['witness']}) fits for every "
                                "parameter value" + (" (proved identically)."
                                                     if d["witness_proved"] else " (not proved)."))
    for w in block["witnesses"]:
        out += _display_node(w)
    out.append(_para(f"Verdict: {verdict_words(block['verdict'])} (uniform strength: "
                     f"{verdict_words(block['uniform_verdict'])})."))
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
                   [[s["name"], s["models"], verdict_words(s["verdict"]) if s["verdict"]
                     else None, verdict_words(s["coefficient"]) if s.get("coefficient")
                     else None] for s in block["rows"]])]


def _node_differences(block):
    items = nodes.bullet_list()
    for r in block["rows"]:
        item = nodes.list_item()
        words = [verdict_words(v) if v else "\u2014" for v in (r["data"], r["coefficient"])]
        item += _para(f"{r['target']}: sensor data {words[0]}, coefficients {words[1]}: "
                      + "; ".join(r["reasons"]) + ".")
        items += item
    head = nodes.paragraph()
    head += nodes.strong("", "Where the two tests differ:")
    return [head, items]


def _node_matrix(block):
    states = block["states"]
    rows = [[a] + ["" if a == b else (verdict_words(block["cells"].get(a, {}).get(b))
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


NODE_RENDERERS = {
    "paragraph": _node_paragraph,
    "heading": lambda b: [nodes.rubric("", b["title"])],
    "display": lambda b: _display_node(b["d"]),
    "verdict": lambda b: [_para(f"Verdict: {verdict_words(b['verdict'])}. {b['text']}")],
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
