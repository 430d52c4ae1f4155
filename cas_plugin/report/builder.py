"""A report under construction (:class:`ViewBuilder`) and the helpers its view blocks share.

A view is plain dicts, lists, strings and math objects; the builder numbers
the displays, keeps the Taylor-coefficient listing of every model
(:class:`CoefficientListing`), the models already shown, the appendix and the
evidence, and :func:`finish_view` turns it into the view of a whole report.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import count
from typing import Iterable, Mapping, Sequence

from cas_plugin.report.escape import TexSafe
from cas_plugin.report.notation import (LINE_BUDGET, Display, Math, Notation, Row, Terms, at_zero_tex,
                                        natural_key, number_tex, symbol_tex, terms_from_poly, tex_width)

__all__ = [
    "CoefficientListing",
    "INLINE_LIMIT",
    "ViewBuilder",
    "chain_lines",
    "coefficient_listing",
    "constraint_terms",
    "equation_row",
    "evidence_entry",
    "finish_view",
    "label_tex",
    "list_lines",
    "model_notation",
    "point_display",
    "prose",
    "set_tex",
    "tex_math",
]


INLINE_LIMIT = 70  # an equation of a system is written out when both sides fit this budget


def tex_math(tex: str) -> Math:
    """Generated LaTeX as a :class:`Math` piece (built here, never from user text)."""
    return Math(TexSafe(tex))


def prose(*parts) -> dict:
    """A paragraph: strings (escaped by the templates) and :class:`Math` pieces."""
    return {"kind": "paragraph", "parts": [
        {"math": p} if isinstance(p, Math) else {"text": str(p)} for p in parts if p != ""]}


def chain_lines(pieces: Sequence[str], budget: int = LINE_BUDGET) -> tuple[str, ...]:
    """Math pieces joined on lines of about ``budget`` glyphs (each piece carries its own glue)."""
    lines, current = [], ""
    for piece in pieces:
        if current and tex_width(current + piece) > budget:
            lines.append(current)
            current = piece.lstrip()
        else:
            current += piece
    lines.append(current or "\\;")
    return tuple(lines)


def list_lines(pieces: Sequence[str], budget: int = LINE_BUDGET) -> tuple[str, ...]:
    """Comma-separated math items on lines of about ``budget`` glyphs (commas end the lines)."""
    glued = [p + (r",\ " if i < len(pieces) - 1 else "") for i, p in enumerate(pieces)]
    return chain_lines(glued, budget)


def label_tex(label: str) -> str:
    """Engine labels as math: ``a12`` -> ``a_{12}``, ``a3.2`` -> ``a_{3.2}``, ``H_b1`` -> ``H^{b}_{1}``,
    ``d4[b]`` -> ``d^{b}_{4}`` (a data-level equation of model B)."""
    if label == "0":
        return "0"
    m = re.match(r"^H_?([ab]?)(\d+)$", label)
    if m:
        return f"H^{{{m.group(1)}}}_{{{m.group(2)}}}" if m.group(1) else f"H_{{{m.group(2)}}}"
    m = re.match(r"^([a-z])(\d+(?:\.\d+)?)$", label)
    if m:
        return f"{m.group(1)}_{{{m.group(2)}}}"
    m = re.match(r"^([a-z])(\d+(?:\.\d+)?)\[([ab])\]$", label)  # data level: d4[b]
    if m:
        return f"{m.group(1)}^{{{m.group(3)}}}_{{{m.group(2)}}}"
    return r"\mathrm{" + re.sub(r"[^A-Za-z0-9]", "", label) + "}"


def set_tex(items: Iterable[str]) -> str:
    r"""Math items as a set: ``\{a_{1},\ a_{2}\}``."""
    return r"\{" + r",\ ".join(items) + r"\}"


def _derivative_tex(coeff, sensors_tex: Sequence[str], equation: int, n_equations: int) -> str:
    sub = " ".join(sensors_tex[i] for i in coeff.multi_index)
    base = "F" if n_equations == 1 else f"F^{{({equation + 1})}}"
    return f"{base}_{{{sub}}}" if sub else base


@dataclass
class CoefficientListing:
    """A model's Taylor coefficients (eqs. 14-15): distinct non-zero rows up to closure."""

    model: object
    letter: str
    ring: object
    terms: dict  # label -> Terms (ring names)
    rows: list  # (label, order, derivative tex)
    zeros: list  # labels of zero coefficients up to the body order
    duplicates: list  # (label, sign, label of the listed row)
    body_order: int
    closure: int | None
    reached: int
    counted: int  # coefficients up to the body order
    series: object = None

    def terms_of(self, label: str) -> Terms:
        """The terms of any coefficient label (``a12``, ``a3.2``), listed or not."""
        if label in self.terms:
            return self.terms[label]
        m = re.match(rf"^{self.letter}(\d+)(?:\.(\d+))?$", label)
        if not m:
            raise KeyError(label)
        index, e = int(m.group(1)), int(m.group(2) or 1) - 1
        if e >= len(self.model.equations):
            return {}  # a pair row matching an equation the other model lacks: zero here
        k = 0
        while True:
            for coeff in self.series.order(k):
                if coeff.index == index:
                    return terms_from_poly(self.series.derivative_polys(coeff.multi_index)[e], self.ring)
            k += 1


def coefficient_listing(model, letter: str, body_order: int = 2) -> CoefficientListing:
    """The Taylor-coefficient listing of ``model`` (coefficients named ``letter`` + index)."""
    from cas_plugin.algebra.polys import sign_normalized
    from cas_plugin.engine.identifiability import DEFAULT_MAX_ORDER
    from cas_plugin.engine.taylor import TaylorSeries, coefficient_rows, model_ring

    ring, _ = model_ring(model)
    eqs = [ring.from_sympy(e, path=model.path, field=f"equations[{i}]")
           for i, e in enumerate(model.equations)]
    series = TaylorSeries(ring, eqs, model.sensors, model.angles)
    rows, closure, reached = coefficient_rows([series], DEFAULT_MAX_ORDER)
    neq = len(eqs)
    sensors_tex = [symbol_tex(s) for s in model.sensors]
    body_order = min(body_order, closure if closure is not None else reached)

    def label(index, e):
        return f"{letter}{index}" + (f".{e + 1}" if neq > 1 else "")

    by_multi = {c.index: c for c in series.up_to(max(r.order for r in rows))} if rows else {}
    terms, listed, keys = {}, [], {}
    for r in rows:
        lab = label(r.index, r.equation)
        # the derivative itself (engine rows are normalised up to sign)
        poly = series.derivative_polys(by_multi[r.index].multi_index)[r.equation]
        terms[lab] = terms_from_poly(poly, ring)
        listed.append((lab, r.order, _derivative_tex(by_multi[r.index], sensors_tex,
                                                     r.equation, neq)))
        sign, normal = sign_normalized(poly)
        keys[str(normal)] = (lab, sign)
    zeros, duplicates, counted = [], [], 0
    listed_labels = set(terms)
    for coeff in series.up_to(body_order):
        for e, poly in enumerate(series.derivative_polys(coeff.multi_index)):
            counted += 1
            lab = label(coeff.index, e)
            if poly.is_zero():
                zeros.append(lab)
            elif lab not in listed_labels:
                sign, normal = sign_normalized(poly)
                other, other_sign = keys[str(normal)]
                duplicates.append((lab, sign * other_sign, other))
    return CoefficientListing(model, letter, ring, terms, listed, zeros, duplicates, body_order,
                              closure, reached, counted, series)


class ViewBuilder:
    """One report under construction: numbered displays, models already shown, appendices."""

    def __init__(self, max_lines: int | None = None, max_rows: int | None = None):
        self._numbers = count(1)
        self.max_lines = max_lines  # compact reports: rows longer than this are cut
        self.max_rows = max_rows  # compact reports: displays longer than this are cut
        self.cut = 0  # rows cut so far
        self.listings: dict[str, CoefficientListing] = {}
        self.shown: dict[str, dict] = {}  # model name -> its block (numbers of its displays)
        self.appendix: list[dict] = []
        self.evidence: list[dict] = []

    def display(self, rows: Iterable[Row], cut: bool = True) -> Display:
        """A numbered display; with ``max_lines``, a longer row keeps its first lines and the
        count of the lines cut, with ``max_rows`` a longer display its first rows and the count
        of the rows cut (the full expressions are in the analysis JSON); ``cut=False`` keeps
        every row (witnesses)."""
        rows = self.compact_rows(rows) if cut else tuple(rows)
        return Display(rows, next(self._numbers))

    def compact_rows(self, rows: Iterable[Row]) -> tuple[Row, ...]:
        """``rows`` as a compact report shows them (unchanged without ``max_lines``, ``max_rows``)."""
        rows = tuple(rows)
        if self.max_lines is not None:
            rows = tuple(self._cut(r) for r in rows)
        if self.max_rows is not None and len(rows) > self.max_rows + 1:
            self.cut += 1
            more = len(rows) - self.max_rows
            rows = rows[:self.max_rows] + (Row("", (
                rf"\dots\ \text{{and {more} more rows (in full in the analysis JSON)}}",),
                rel=""),)
        return rows

    def _cut(self, row: Row) -> Row:
        if len(row.lines) <= self.max_lines:
            return row
        self.cut += 1
        rest = len(row.lines) - self.max_lines + 1
        return Row(row.lhs, row.lines[:self.max_lines - 1] + (
            rf"+ \dots\ (\text{{{rest} more lines; in full in the analysis JSON}})",), row.rel)

    def listing(self, model, letter: str) -> CoefficientListing:
        key = f"{model.name}/{letter}"
        if key not in self.listings:
            self.listings[key] = coefficient_listing(model, letter)
        return self.listings[key]


def model_notation(model, at_zero: bool = True, accent=None) -> Notation:
    """A model's notation: sensors at ``s_0`` (or plain), parameters with and without a hat."""
    n = Notation()
    if at_zero:
        n.sensors(model.sensors, model.angles)
    else:
        n.sensors_plain(model.sensors, model.angles)
    return n.parameters(model.parameters).parameters(model.parameters, accent="hat")


def constraint_terms(model, ring, j) -> Terms:
    """The terms of the model's constraint ``H_{j+1}`` in ``ring``."""
    return terms_from_poly(ring.from_sympy(model.constraints[j]), ring)


def equation_row(left: Terms, right: Terms, notation: Notation, tag: str,
                 fallback: tuple[str, str]) -> Row:
    """``left = right`` written out when short (with the coefficient's name), else by name."""
    if len(left) + len(right) > 12:  # too many terms to fit on one line: skip typesetting
        return Row(fallback[0], (fallback[1],))
    lt, rt = notation.inline(left), notation.inline(right)
    if tex_width(lt) + tex_width(rt) <= INLINE_LIMIT:
        return Row(lt, (f"{rt} \\qquad ({tag})",))
    return Row(fallback[0], (fallback[1],))


def point_display(point: Mapping[str, str], notation: Notation, accent: str | None) -> Display:
    """A random point of the evidence (``name -> rational``) as one unnumbered display."""
    from fractions import Fraction

    pieces = []
    for i, (name, value) in enumerate(sorted(point.items(), key=lambda kv: natural_key(kv[0]))):
        if name.startswith(("c_", "s_")) and name[2:] and name not in notation.kind:
            lhs = f"\\{'cos' if name[0] == 'c' else 'sin'} {at_zero_tex(name[2:])}"
        elif accent and notation.kind.get(name) == "param":
            lhs = symbol_tex(name, accent)
        else:
            lhs = notation.tex.get(name) or symbol_tex(name)
            if name.startswith(("c_", "s_")):
                lhs = f"\\{'cos' if name[0] == 'c' else 'sin'} {lhs}"
        frac = Fraction(value)
        pieces.append(f"{lhs} = {'-' if frac < 0 else ''}{number_tex(abs(frac))}")
    return Display((Row("", list_lines(pieces, LINE_BUDGET + 10), rel=""),), None)


def evidence_entry(what: str, result, origin: str, notation: Notation, extra=()) -> dict:
    """An evidence entry (Appendix B) of a coefficient-test result: sample points, seeds, method."""
    from cas_plugin._version import __version__

    point = getattr(result, "point", None) or {}
    displays = []
    if point.get("p_hat"):
        displays.append(("sample parameters", point_display(point["p_hat"], notation, "hat")))
    if point.get("s0"):
        displays.append(("sample sensor point", point_display(point["s0"], notation, None)))
    second = result.second_point or {}
    return {"what": what, "origin": origin, "mode": result.mode, "backend": result.backend,
            "seed": result.seed, "engine": f"cas_plugin {__version__}",
            "second_seed": second.get("seed"), "second_agrees": second.get("agrees"),
            "probability": result.probability, "points": displays,
            "notes": list(result.notes) + list(extra)}


def finish_view(b: ViewBuilder, title: str, abstract, sections, seed, graph=None, kind="paper",
                stem="paper") -> dict:
    """The view of a whole report: ``sections``, the builder's appendix and evidence, metadata."""
    import flint
    import sympy

    from cas_plugin._version import __version__

    meta = [f"Engine: cas_plugin {__version__} (python-flint {flint.__version__}, "
            f"SymPy {sympy.__version__}); random points from seed {seed}.",
            "Verdicts hold with the probability stated for each test (Schwartz-Zippel); "
            "witnesses and symmetries marked proved hold identically."]
    return {"kind": kind, "stem": stem, "title": title, "subtitle": "cas_plugin design report",
            "abstract": abstract, "sections": sections, "appendix": b.appendix,
            "evidence": b.evidence, "graph": graph, "meta_lines": meta}
