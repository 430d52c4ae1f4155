"""View blocks of the coefficient tests: models, identifiability, distinguishability, bounds.

The blocks follow the paper's Section 4: the model equations and Taylor
coefficients (eqs. 12-15), system (11) and its solutions, system (10) with the
certificates and witnesses of each direction (eqs. 25-27), and the bound
tables of Section 5.
"""

from __future__ import annotations

import re
from typing import Mapping

from cas_plugin.report.builder import (LINE_BUDGET, ViewBuilder, chain_lines, constraint_terms, equation_row,
                                       evidence_entry, label_tex, list_lines, model_notation, set_tex,
                                       tex_math)
from cas_plugin.report.data_views import data_distinguishability_block, data_identifiability_block
from cas_plugin.report.escape import tex_escape
from cas_plugin.report.notation import (Row, accented, natural_key, symbol_tex, terms_from_poly,
                                        terms_from_sympy, typeset)
from cas_plugin.report.pair import ModelPair

__all__ = [
    "TABLE1_COLUMNS",
    "TABLE2_COLUMNS",
    "bounds_block",
    "distinguishability_block",
    "identifiability_block",
    "model_block",
]


def model_block(b: ViewBuilder, model, letter: str = "a", role: str = "") -> dict:
    """The model partial: equations (as eqs. 12-13) and Taylor coefficients (as eqs. 14-15).

    Examples
    --------
    >>> from cas_plugin.report.examples import example_model
    >>> m = example_model("plane")
    >>> block = model_block(ViewBuilder(), m)
    >>> print(block["coefficient_display"].tex)
    a_{0} = F(p, s_0) &= - 1 + a x_{0} + b y_{0} \\\\
    a_{1} = F_{x}(p, s_0) &= a \\\\
    a_{2} = F_{y}(p, s_0) &= b \\tag{2}
    """
    key = f"{model.name}/{letter}"
    if key in b.shown:
        return {"kind": "model_ref", "name": model.name, "title": model.title, "role": role,
                "equation": b.shown[key]["equations"].number,
                "coefficients": b.shown[key]["coefficient_display"].number}
    from cas_plugin.engine.taylor import model_ring

    ring, _ = model_ring(model)
    plain = model_notation(model, at_zero=False)
    neq = len(model.equations)
    rows = []
    for i, e in enumerate(model.equations):
        lines = typeset(terms_from_poly(ring.from_sympy(e), ring), plain)
        lhs = "F(p, s)" if neq == 1 else f"F^{{({i + 1})}}(p, s)"
        rows.append(Row(lhs, lines[:-1] + (lines[-1] + " = 0",)))
    for j, h in enumerate(model.constraints):
        lines = typeset(terms_from_poly(ring.from_sympy(h), ring), plain)
        rows.append(Row(f"H_{{{j + 1}}}(p)", lines[:-1] + (lines[-1] + " = 0",)))
    equations = b.display(rows)
    listing = b.listing(model, letter)
    notation = model_notation(model)
    coeff_rows = [Row(f"{label_tex(lab)} = {deriv}(p, s_0)", typeset(listing.terms[lab], notation))
                  for lab, order, deriv in listing.rows if order <= listing.body_order]
    if listing.zeros:
        tex = [label_tex(z) for z in listing.zeros]
        coeff_rows.append(Row(tex[0], chain_lines([" = " + t for t in tex[1:]] + [" = 0"],
                                                  LINE_BUDGET - 16), rel=""))
    if listing.duplicates:
        pieces = [f"{label_tex(d)} = {'-' if s < 0 else ''}{label_tex(o)}"
                  for d, s, o in listing.duplicates]
        coeff_rows.append(Row("", list_lines(pieces), rel=""))
    coefficient_display = b.display(coeff_rows)
    higher = [(lab, order, deriv) for lab, order, deriv in listing.rows
              if order > listing.body_order]
    appendix_ref = None
    if higher:
        disp = b.display([Row(f"{label_tex(lab)} = {deriv}(p, s_0)",
                              typeset(listing.terms[lab], notation)) for lab, _, deriv in higher])
        b.appendix.append({"name": model.name, "title": model.title, "display": disp,
                           "orders": [listing.body_order + 1, max(o for _, o, _ in higher)]})
        appendix_ref = disp.number
    quantities = [{"name": q, "math": tex_math(r"\left(" + ",\\ ".join(
        plain.inline(terms_from_sympy(c)) for c in comps) + r"\right)")}
        for q, comps in model.quantities]
    block = {
        "kind": "model", "name": model.name, "title": model.title, "role": role,
        "description": model.description, "source": model.source, "letter": letter,
        "sensors": tex_math("s = (" + ", ".join(symbol_tex(s) for s in model.sensors) + ")"),
        "angles": [tex_math(symbol_tex(a)) for a in model.angles],
        "parameters": tex_math("p = (" + ", ".join(symbol_tex(p) for p in model.parameters) + ")"),
        "known": [tex_math(symbol_tex(k)) for k in model.known],
        "quantities": quantities, "equations": equations,
        "coefficient_display": coefficient_display, "body_order": listing.body_order,
        "n_listed": sum(1 for _, o, _ in listing.rows if o <= listing.body_order),
        "n_counted": listing.counted, "n_zero": len(listing.zeros),
        "n_duplicate": len(listing.duplicates), "n_higher": len(higher),
        "appendix": appendix_ref, "closure": listing.closure, "reached": listing.reached,
    }
    b.shown[key] = block
    return block


def identifiability_block(b: ViewBuilder, model, result, origin: str = "engine",
                          letter: str = "a") -> dict:
    """System (11), its solutions and the identifiability verdict of one model.

    Parameters
    ----------
    b : ViewBuilder
        The report under construction (it numbers the displays and collects the evidence).
    model : ContactModel
    result : IdentifiabilityResult
        The engine's result for ``model``; its data level becomes the ``data`` entry
        (:func:`~cas_plugin.report.data_views.data_identifiability_block`).
    origin : str
        Where the result comes from (shown with the evidence).
    letter : str
        The letter of the model's Taylor coefficients (``a``: ``a_{1}``, ``a_{2}`` ...).

    Examples
    --------
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.report.examples import example_model
    >>> m = example_model("sq")
    >>> block = identifiability_block(ViewBuilder(), m, identifiability(m))
    >>> block["verdict"], block["solutions"], block["system"].rows[0].lhs
    ('locally_identifiable', 2, '- 1 + a^{2} x_{0}')
    """
    listing = b.listing(model, letter)
    notation = model_notation(model)
    unknowns = list(model.unknowns)
    rows = []
    for lab in result.nu_prefix:
        if re.match(r"^H\d+$", lab):
            t = constraint_terms(model, listing.ring, int(lab[1:]) - 1)
            rows.append(Row(f"{label_tex(lab)}(p)", (notation.inline(t) + " = 0",)))
            continue
        t = listing.terms_of(lab)
        tex = label_tex(lab)
        rows.append(equation_row(t, accented(t, unknowns), notation, tex,
                                 (f"{tex}(p, s_0)", f"{tex}(\\hat{{p}}, s_0)")))
    system = b.display(rows)
    family = None
    if result.family:
        fam_rows = []
        for eq in result.family:
            lines = typeset(notation.parse(eq.removesuffix(" = 0")), notation)
            fam_rows.append(Row("", lines[:-1] + (lines[-1] + " = 0",), rel=""))
        family = b.display(fam_rows, cut=False)  # the family of solutions, whole
    symmetries = []
    for sym in result.symmetries:
        maps = [f"{symbol_tex(k)} \\mapsto {notation.inline(notation.parse(v))}"
                for k, v in sorted(sym["map"].items(), key=lambda kv: natural_key(kv[0]))]
        symmetries.append({"math": tex_math(r",\quad ".join(maps)), "proved": sym["proved"],
                           "reasons": list(sym.get("reasons") or [])})
    parameters = [{"math": tex_math(symbol_tex(p)), "verdict": v.value,
                   "count": result.parameter_values.get(p)}
                  for p, v in sorted(result.parameters.items(), key=lambda kv: natural_key(kv[0]))]
    quantities = [{"name": q, "verdict": info["verdict"], "count": info.get("values"),
                   "math": tex_math(r"\left(" + ",\\ ".join(notation.inline(notation.parse(c))
                                                     for c in info["components"]) + r"\right)")}
                  for q, info in result.quantities.items()]
    b.evidence.append(evidence_entry(f"identifiability of {model.name}", result, origin, notation))
    data = data_identifiability_block(b, model, result, origin)
    return {
        "kind": "identifiability", "name": model.name, "verdict": result.verdict.value,
        "data": data,
        "system": system, "prefix": tex_math(set_tex(label_tex(x) for x in result.nu_prefix)),
        "certificate": tex_math(set_tex(label_tex(x) for x in result.certificate)),
        "certificate_minimum": result.certificate_minimum, "nu": result.nu,
        "nu_certificate": result.nu_certificate, "order": result.order,
        "closure_order": result.closure_order, "solutions": result.solutions,
        "real_solutions": result.real_solutions, "multiplicity": result.multiplicity,
        "dimension": result.dimension,
        "free": [tex_math(symbol_tex(f)) for f in result.free_parameters], "family": family,
        "parameters": parameters, "quantities": quantities, "symmetries": symmetries,
        "bounds": dict(result.bounds), "notes": list(result.notes), "origin": origin,
        "known": [tex_math(symbol_tex(k)) for k in model.known],
    }


_DIRECTIONS = (("a_to_b", "given p of A, is there q of B with the same coefficients?"),
               ("b_to_a", "given q of B, is there p of A with the same coefficients?"))


def _side_tex(label: str, arg: str) -> str:
    return "0" if label == "0" else f"{label_tex(label)}({arg}, s_0)"


def _coefficient_sort_key(label: str):
    nums = [int(x) for x in re.findall(r"\d+", label)]
    kind = 2 if label.startswith("given ") else (1 if label.startswith("H") else 0)
    return (kind, nums, label)


def distinguishability_block(b: ViewBuilder, model_a, model_b, result,
                             origin: str = "engine") -> dict:
    """System (10), the verdict of each direction, certificates and witnesses (eqs. 25-27).

    Examples
    --------
    >>> from cas_plugin.engine.distinguishability import distinguishability
    >>> from cas_plugin.report.examples import example_model
    >>> a = example_model("point")
    >>> b = example_model("parabola")
    >>> block = distinguishability_block(ViewBuilder(), a, b, distinguishability(a, b))
    >>> block["verdict"], [r.lhs for r in block["system"].rows][:2]
    ('distinguishable', ['- p + x_{0}', '1'])
    """
    if result.model_a == model_b.name and result.model_b == model_a.name != model_b.name:
        model_a, model_b = model_b, model_a  # the base returns a pair in its stored order
    pair = ModelPair(b, model_a, model_b, result)
    n = pair.notation
    labels = sorted({lab for d in result.directions.values() for r in d.values()
                     for lab in r.prefix}, key=_coefficient_sort_key)
    rows = []
    for lab in labels:
        if "=" in lab and not lab.startswith("given "):
            sides = pair.sides(lab)
            left, _, right = lab.partition("=")
            fallback = (_side_tex(left, "p"), _side_tex(right, "q"))
            if sides is None:
                rows.append(Row(*fallback[:1], (fallback[1],)))
            else:
                rows.append(equation_row(sides[0], sides[1], n, pair.item_tex(lab), fallback))
        elif lab.startswith("given "):
            rows.append(Row(pair.item_tex(lab), (r"\qquad (\text{given})",), rel=""))
        else:
            m = re.match(r"^H_([ab])(\d+)$", lab)
            model = model_a if m.group(1) == "a" else model_b
            listing = pair.la if m.group(1) == "a" else pair.lb
            t = constraint_terms(model, listing.ring, int(m.group(2)) - 1)
            if m.group(1) == "b":
                t = {tuple(sorted((pair.b_name(x), e) for x, e in mm)): c for mm, c in t.items()}
            arg = "p" if m.group(1) == "a" else "q"
            rows.append(Row(f"{label_tex(lab)}({arg})", (n.inline(t) + " = 0",)))
    system = b.display(rows)
    directions = []
    witnesses = {}
    for name, question in _DIRECTIONS:
        for strength in ("generic", "uniform"):
            r = result.directions.get(name, {}).get(strength)
            if r is None:
                continue
            witness_number = None
            if r.witness:
                key = tuple(sorted(r.witness.items()))
                if key not in witnesses:
                    witnesses[key] = _witness_display(b, pair, name, r.witness)
                witness_number = witnesses[key].number
            directions.append({
                "direction": name, "question": question, "strength": strength,
                "verdict": r.verdict.value, "order": r.order, "nu": r.nu,
                "certificate": tex_math(set_tex(pair.item_tex(x) for x in r.certificate))
                if r.certificate else None,
                "certificate_minimum": r.certificate_minimum, "witness": witness_number,
                "witness_proved": r.witness_proved, "notes": list(r.notes)})
    given = [tex_math(pair.item_tex(f"given {k}={v}")) for k, v in result.given.items()]
    b.evidence.append(evidence_entry(f"distinguishability of {model_a.name} and {model_b.name}"
                                     + (" given " + ", ".join(f"{k}={v}" for k, v in
                                                              result.given.items())
                                        if result.given else ""), result, origin, n))
    data = data_distinguishability_block(b, model_a, model_b, result, origin, pair)
    return {
        "data": data,
        "kind": "distinguishability", "a": model_a.name, "b": model_b.name,
        "a_title": model_a.title, "b_title": model_b.title,
        "verdict": result.verdict.value, "uniform_verdict": result.uniform_verdict.value,
        "system": system, "directions": directions,
        "witnesses": list(witnesses.values()), "given": given, "order": result.order,
        "nu": result.nu, "nu_generic": result.nu_generic,
        "nu_certificate": result.nu_certificate, "bounds": dict(result.bounds),
        "notes": _pair_notes(result), "origin": origin,
        "clash": [tex_math(pair.b_tex(q)) for q in pair.clash],
    }


def _pair_notes(result) -> list[str]:
    """The result's notes without those already shown under their direction."""
    shown = {f"{d}/{s}: {n}" for d, by in result.directions.items() for s, r in by.items()
             for n in r.notes}
    return [n for n in result.notes if n not in shown]


def _witness_display(b: ViewBuilder, pair: ModelPair, direction: str,
                     witness: Mapping[str, str]):
    """``q = phi(p)`` (a_to_b) or ``p = psi(q)`` (b_to_a), as in eq. (27)."""
    rows = []
    for key, value in sorted(witness.items(), key=lambda kv: natural_key(kv[0])):
        sign = "-" if value.startswith("-") else ""
        name = value.lstrip("-")
        if direction == "a_to_b":
            lhs = pair.b_tex(key)
            rhs = symbol_tex(name) if name in pair.a.parameters else tex_escape(name)
        else:
            lhs = symbol_tex(key)
            rhs = pair.b_tex(name) if name in pair.b.parameters else tex_escape(name)
        rows.append(Row(lhs, (f"{sign}{rhs}",)))
    return b.display(rows, cut=False)  # a witness is shown whole


TABLE1_COLUMNS = (("beta", r"\beta"), ("nu_min", r"\nu_{\min}"),
                  ("nu_star_max", r"\nu^{*}_{\max}"), ("nu_max", r"\nu_{\max}"), ("nu", r"\nu"),
                  ("nu_certificate", r"\nu_{\mathrm{cert}}"))
TABLE2_COLUMNS = (("beta", r"\beta"), ("nu_min", r"\nu_{\min}"), ("nu_max", r"\nu_{\max}"),
                  ("nu", r"\nu"), ("nu_certificate", r"\nu_{\mathrm{cert}}"))


def bounds_block(caption: str, columns, rows: Mapping[str, Mapping]) -> dict:
    """A bound table: ``rows`` maps a row name to ``{"ours": {...}, "paper": {...} or None,
    "differences": {column: why}}`` (the shape of :func:`cas_plugin.engine.paper.paper_results`).

    Examples
    --------
    >>> t = bounds_block("Table", [("nu", r"\\nu")], {"Ex": {"ours": {"nu": 6}, "paper": {"nu": 5}}})
    >>> t["rows"][0]["cells"]
    [{'ours': 6, 'paper': 5, 'same': False}]
    """
    out = []
    for name, row in rows.items():
        paper = row.get("paper") or {}
        cells = []
        for key, _ in columns:
            theirs = paper.get(key)
            ours = row["ours"].get(key)
            cells.append({"ours": ours, "paper": theirs, "same": theirs is None or theirs == ours})
        notes = [f"{k}: {v}" for k, v in (row.get("differences") or {}).items()]
        out.append({"name": name, "cells": cells, "notes": notes})
    return {"kind": "bounds", "caption": caption,
            "columns": [{"key": k, "math": tex_math(t)} for k, t in columns], "rows": out}
