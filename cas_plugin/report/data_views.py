"""View blocks of the data level: what sensor data can tell (Definitions 1-2).

Beside the coefficient tests of :mod:`cas_plugin.report.views`, the blocks of
``result.data``: solutions or dimension, the branch of the contact manifold,
certificates and witness maps, and the reasons where the two tests differ.
"""

from __future__ import annotations

from cas_plugin.errors import ModelError
from cas_plugin.report.builder import (ViewBuilder, label_tex, list_lines, model_notation, point_display,
                                       set_tex, tex_math)
from cas_plugin.report.escape import tex_escape
from cas_plugin.report.notation import Display, Notation, Row, natural_key, symbol_tex, typeset
from cas_plugin.report.pair import ModelPair
from cas_plugin.report.sentences import data_distinguishability_sentence, data_identifiability_sentence

__all__ = [
    "data_distinguishability_block",
    "data_identifiability_block",
]


def _expression_tex(notation: Notation, text, rename=None) -> str:
    """An engine expression (or rational) as math, through the whitelisted parser.

    ``rename`` maps parsed names to ring names of ``notation`` (B's clashing parameters).
    Text that does not parse is set upright as escaped text, never as TeX.
    """
    try:
        terms = notation.parse(str(text))
    except (ModelError, ValueError, TypeError, ArithmeticError):
        return r"\text{" + tex_escape(text) + "}"
    if rename:
        terms = {tuple(sorted((rename.get(n, n), e) for n, e in m)): c for m, c in terms.items()}
    return notation.inline(terms)


def _data_evidence(what: str, data, origin: str, notation: Notation | None) -> dict:
    """An evidence entry (Appendix B) of a data-level result: sample point, seeds, method."""
    from cas_plugin._version import __version__

    point = getattr(data, "point", None) or {}
    displays = []
    if notation is not None and point.get("p_hat"):
        displays.append(("sample parameters", point_display(point["p_hat"], notation, "hat")))
    if notation is not None and point.get("s0"):
        displays.append(("sample sensor point", point_display(point["s0"], notation, None)))
    chart = point.get("chart") or {}
    notes = [f"Method: {data.method}."] if data.method else []
    if chart.get("free"):
        notes.append("Chart of the branch: free sensor coordinates " + ", ".join(chart["free"])
                     + (", solved " + ", ".join(chart["solved"]) if chart.get("solved") else "")
                     + (f"; {point['lines']} random lines through s0" if point.get("lines")
                        else "") + ".")
    second = data.second_point or {}
    return {"what": what, "origin": origin, "mode": "data level", "backend": data.backend,
            "seed": data.seed, "engine": f"cas_plugin {__version__}",
            "second_seed": second.get("seed"), "second_agrees": second.get("agrees"),
            "probability": data.probability, "points": displays,
            "notes": notes + list(data.notes)}


def data_identifiability_block(b: ViewBuilder, model, result,
                               origin: str = "engine") -> dict | None:
    """What sensor data can tell about one model (Definition 2), beside the coefficient test.

    The view of ``result.data`` (:class:`~cas_plugin.engine.results.DataIdentifiability`): the
    data verdict with its solutions or dimension, the branch of the contact manifold, the
    per-parameter and per-quantity verdicts (with the coefficient verdicts beside them),
    the free directions, the symmetries with the same zero set and, where the two tests
    differ, the reasons.  ``None`` when the result has no data level (an older engine).

    Examples
    --------
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.report.examples import example_model
    >>> m = example_model("line")
    >>> result = identifiability(m)
    >>> block = data_identifiability_block(ViewBuilder(), m, result)
    >>> block["verdict"], block["solutions"], block["agrees"]
    ('globally_identifiable', 1, True)
    >>> import dataclasses
    >>> data_identifiability_block(ViewBuilder(), m, dataclasses.replace(result, data=None)) is None
    True
    """
    d = getattr(result, "data", None)
    if d is None:
        return None
    notation = model_notation(model)
    plain = model_notation(model, at_zero=False)
    decided = d.dimension is not None
    coef_params = result.parameters or {}
    parameters = [{"math": tex_math(symbol_tex(p)), "verdict": v.value,
                   "count": d.parameter_values.get(p),
                   "coefficient": getattr(coef_params.get(p), "value", None)}
                  for p, v in sorted(d.parameters.items(), key=lambda kv: natural_key(kv[0]))]
    quantities = []
    for q, info in d.quantities.items():
        comps = r",\ ".join(_expression_tex(notation, c) for c in info.get("components") or [])
        quantities.append({"name": q, "verdict": info["verdict"], "count": info.get("values"),
                           "direction": info.get("direction"),
                           "coefficient": (result.quantities.get(q) or {}).get("verdict"),
                           "math": tex_math(r"\left(" + comps + r"\right)")})
    directions = []
    for vec in d.free_directions:
        items = sorted(vec.items(), key=lambda kv: natural_key(kv[0]))
        directions.append(tex_math(r",\ ".join(f"\\delta {symbol_tex(k)} = "
                                          f"{_expression_tex(notation, v)}" for k, v in items)))
    symmetries = []
    for sym in d.symmetries:
        maps = [f"{symbol_tex(k)} \\mapsto {_expression_tex(notation, v)}"
                for k, v in sorted(sym["map"].items(), key=lambda kv: natural_key(kv[0]))]
        symmetries.append({"math": tex_math(r",\quad ".join(maps)),
                           "proved": bool(sym.get("proved")), "proof": sym.get("proof") or ""})
    equations = None
    if d.equations:
        rows = []
        for eq in d.equations:
            lines = typeset(notation.parse(eq["expression"]), notation) \
                if _parses(notation, eq["expression"]) else (_expression_tex(notation,
                                                                             eq["expression"]),)
            pivot = _expression_tex(plain, eq.get("pivot") or "1")
            rows.append(Row(f"{label_tex(eq['label'])}\\colon", lines[:-1] + (
                f"{lines[-1]} = 0 \\qquad ({pivot})",), rel=""))
        equations = Display(b.compact_rows(rows), None)
    b.evidence.append(_data_evidence(f"data-level identifiability of {model.name} (Definition 2)",
                                     d, origin, notation))
    return {
        "kind": "data_identifiability", "name": model.name, "verdict": d.verdict.value,
        "coefficient_verdict": result.verdict.value, "decided": decided,
        "solutions": d.solutions, "real_solutions": d.real_solutions, "dimension": d.dimension,
        "manifold_dimension": d.manifold_dimension, "observed": d.observed,
        "coefficient_solutions": result.solutions, "coefficient_dimension": result.dimension,
        "free": [tex_math(symbol_tex(f)) for f in d.free_parameters], "directions": directions,
        "parameters": parameters, "quantities": quantities, "symmetries": symmetries,
        "nu": d.nu, "certificate": tex_math(set_tex(label_tex(x) for x in d.certificate))
        if d.certificate else None, "certificate_minimum": d.certificate_minimum,
        "equations": equations, "agrees": d.agrees, "reasons": list(d.reasons),
        "second_agrees": (d.second_point or {}).get("agrees"), "notes": list(d.notes),
        "sentence": data_identifiability_sentence(model.name, result),
    }


def _parses(notation: Notation, text) -> bool:
    try:
        notation.parse(str(text))
    except (ModelError, ValueError, TypeError, ArithmeticError):
        return False
    return True


_DATA_DIRECTIONS = (("a_to_b", "do generic sensor paths of A fit some parameters q of B?"),
                    ("b_to_a", "do generic sensor paths of B fit some parameters p of A?"))
_DATA_OUTCOMES = {"contradiction": "no parameters fit (contradiction)",
                  "witness": "a proved parameter map fits every path",
                  "consistent": "parameters fit (no closed-form map proved)",
                  "open": "undecided"}


def data_distinguishability_block(b: ViewBuilder, model_a, model_b, result, origin: str = "engine",
                                  pair: "ModelPair | None" = None) -> dict | None:
    """What sensor data can tell about two models (Definition 1), beside the coefficient test.

    The view of ``result.data`` (:class:`~cas_plugin.engine.results.DataDistinguishability`): the
    data verdict and, per direction, whether generic paths of one model fit the other (a
    certificate of contradiction, or a witness map with its proof) and, where the two tests
    differ, the reasons.  ``None`` when the result has no data level.

    Examples
    --------
    >>> from cas_plugin.engine.distinguishability import distinguishability
    >>> from cas_plugin.report.examples import example_model
    >>> a, c = example_model("slope-p"), example_model("slope-q")  # y = p x and 2 y = 2 q x
    >>> block = data_distinguishability_block(ViewBuilder(), a, c, distinguishability(a, c))
    >>> block["verdict"], [d["verdict"] for d in block["directions"]]
    ('indistinguishable', ['witness', 'witness'])
    """
    d = getattr(result, "data", None)
    if d is None:
        return None
    if pair is None:
        if result.model_a == model_b.name and result.model_b == model_a.name != model_b.name:
            model_a, model_b = model_b, model_a
        pair = ModelPair(b, model_a, model_b, result)
    n = pair.notation
    rename_b = {q: pair.b_name(q) for q in model_b.parameters}
    directions = []
    for name, question in _DATA_DIRECTIONS:
        r = d.directions.get(name)
        if r is None:
            continue
        witness = None
        if r.witness:
            pieces = []
            for key, value in sorted(r.witness.items(), key=lambda kv: natural_key(kv[0])):
                if name == "a_to_b":  # q = phi(p)
                    pieces.append(f"{pair.b_tex(key)} = {_expression_tex(n, value)}")
                else:  # p = psi(q)
                    pieces.append(f"{symbol_tex(key)} = {_expression_tex(n, value, rename_b)}")
            witness = Display((Row("", list_lines(pieces), rel=""),), None)
        coefficient = (result.directions.get(name) or {}).get("generic")
        directions.append({
            "direction": name, "question": question, "verdict": r.verdict.value,
            "outcome": _DATA_OUTCOMES.get(r.verdict.value, r.verdict.value),
            "solutions": r.solutions, "dimension": r.dimension, "nu": r.nu,
            "certificate": tex_math(set_tex(pair.item_tex(x) for x in r.certificate))
            if r.certificate else None, "certificate_minimum": r.certificate_minimum,
            "witness": witness, "witness_proved": r.witness_proved, "proof": r.proof or "",
            "notes": list(r.notes),
            "coefficient": coefficient.verdict.value if coefficient is not None else None})
    shown = {f"{r.direction}: {note}" for r in d.directions.values() for note in r.notes}
    b.evidence.append(_data_evidence(f"data-level distinguishability of {model_a.name} and "
                                     f"{model_b.name} (Definition 1)", d, origin, None))
    return {
        "kind": "data_distinguishability", "a": model_a.name, "b": model_b.name,
        "verdict": d.verdict.value, "coefficient_verdict": result.verdict.value,
        "uniform_verdict": result.uniform_verdict.value, "directions": directions,
        "agrees": d.agrees, "reasons": list(d.reasons),
        "second_agrees": (d.second_point or {}).get("agrees"),
        "notes": [note for note in d.notes if note not in shown],
        "sentence": data_distinguishability_sentence(result),
    }
