"""Typesetting of engine polynomials and math: :class:`Math`, :class:`Display`, :class:`Notation`.

Engine polynomials are read as sparse *terms* (:func:`terms_from_sympy`,
:func:`terms_from_poly`) and written by :func:`typeset` as SymPy's LaTeX,
grouped by sensor monomial as in the paper's eqs. 14-15 and broken into lines
of about :data:`LINE_BUDGET` glyphs.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Iterable, Mapping, Sequence

from cas_plugin.report.escape import TexSafe

__all__ = [
    "Display",
    "LINE_BUDGET",
    "Math",
    "Notation",
    "Row",
    "Terms",
    "accented",
    "at_zero_tex",
    "natural_key",
    "number_tex",
    "symbol_tex",
    "terms_from_poly",
    "terms_from_sympy",
    "tex_width",
    "typeset",
]


LINE_BUDGET = 62  # rendered glyphs per display line before a break (A4, 11 pt, 2.2 cm margins)


@dataclass(frozen=True)
class Math:
    """A piece of LaTeX math produced by SymPy (no delimiters)."""

    tex: str
    display: bool = False


@dataclass(frozen=True)
class Row:
    """One row of a display: ``lhs rel line0``, continued by ``lines[1:]``."""

    lhs: str
    lines: tuple[str, ...]
    rel: str = "="


@dataclass(frozen=True)
class Display:
    """A numbered group of aligned equations (a paper-style ``cases`` block).

    ``tex`` is the body of an ``align*`` environment (it may break across
    pages); ``array`` is the same content as one ``array`` for MathML.
    """

    rows: tuple[Row, ...]
    number: int | None = None

    @property
    def tex(self) -> str:
        out = []
        for r in self.rows:
            first = f"{r.lhs} &{r.rel} {r.lines[0]}" if r.rel else f"{r.lhs} & {r.lines[0]}"
            out.append(" \\\\\n  &\\quad ".join([first] + list(r.lines[1:])))
        body = " \\\\\n".join(out)
        if self.number is not None:
            body += f" \\tag{{{self.number}}}"
        return TexSafe(body)

    @property
    def array(self) -> str:
        cells = []
        for r in self.rows:
            cells.append(f"{r.lhs} & {r.rel} {r.lines[0]}".rstrip())
            cells += [f" & \\quad {line}" for line in r.lines[1:]]
        return "\\begin{array}{rl}" + " \\\\ ".join(cells) + "\\end{array}"


Terms = dict  # {((name, exponent), ...) sorted by name: Fraction} -- a sparse polynomial


@lru_cache(maxsize=None)
def symbol_tex(name: str, accent: str | None = None) -> str:
    """SymPy's LaTeX of the symbol ``name``, with an accent (``hat``, ``bar``) on its base."""
    import sympy

    text = sympy.latex(sympy.Symbol(name))
    if accent:
        base, sep, rest = text.partition("_")
        text = f"\\{accent}{{{base}}}{sep}{rest}"
    return text


def at_zero_tex(name: str) -> str:
    """The LaTeX of the sensor ``name`` at the expansion point: ``x_{0}``, ``{q_{1}}_{0}``."""
    text = symbol_tex(name)
    return f"{text}_{{0}}" if "_" not in text else f"{{{text}}}_{{0}}"


def natural_key(name: str):
    """Sort key of names with a numeric suffix in natural order (``p2`` before ``p10``)."""
    m = re.match(r"^(.*?)(\d*)$", name)
    return (m.group(1), int(m.group(2) or 0), name)


class Notation:
    r"""How the engine's ring variables are typeset: parameters as ``p_{1}``, sensors at ``s_0``.

    Engine polynomials and expression strings use the ring's names: parameters
    (``p1``, or ``p1__b`` when two models share a name), positions (``x``
    standing for ``x_0``) and ``c_theta``/``s_theta`` for cos/sin of ``theta_0``.

    Examples
    --------
    >>> n = Notation().sensors(["theta", "x"], ["theta"]).parameters(["p1", "p2"])
    >>> print(n.inline(n.parse("p1*c_theta - p2*x")))
    p_{1} \cos {\theta_{0}} - p_{2} x_{0}
    """

    def __init__(self):
        self.kind = {}  # ring name -> "param" | "pos" | "trig"
        self.tex = {}  # ring name -> LaTeX (trig: the angle at s0)
        self.rank = {}  # ring name -> position in the printing order
        self.trig = {}  # trig ring name -> ("cos" | "sin", angle)
        self._parsed = {}
        self._keys = {}

    def _add(self, ring: str, kind: str, tex: str):
        self._keys.clear()
        if ring not in self.kind:
            self.rank[ring] = len(self.rank)
        self.kind[ring], self.tex[ring] = kind, tex

    def parameters(self, names: Iterable[str], *, rename: Mapping[str, str] | None = None,
                   accent: str | None = None) -> "Notation":
        """Declare parameters (``rename``: parameter -> ring name; ``accent``: ``hat`` ...).

        With an accent the ring name gets the suffix ``__<accent>`` (see :func:`accented`).
        """
        for p in names:
            ring = (rename or {}).get(p, p)
            self._add(f"{ring}__{accent}" if accent else ring, "param", symbol_tex(p, accent))
        return self

    def sensors(self, sensors: Sequence[str], angles: Sequence[str]) -> "Notation":
        """Declare sensor variables at the symbolic expansion point ``s0``."""
        return self._sensors(sensors, angles, at_zero_tex)

    def sensors_plain(self, sensors: Sequence[str], angles: Sequence[str]) -> "Notation":
        """Declare sensor variables as themselves (to write the model ``F(p, s)``)."""
        return self._sensors(sensors, angles, symbol_tex)

    def _sensors(self, sensors, angles, tex):
        for s in sensors:
            if s in angles:
                for fn in ("cos", "sin"):
                    self._add(f"{fn[0]}_{s}", "trig", tex(s))
                    self.trig[f"{fn[0]}_{s}"] = (fn, s)
            else:
                self._add(s, "pos", tex(s))
        return self

    def parse(self, text: str) -> Terms:
        """An engine expression string (ring names, ``^`` allowed) as sparse terms.

        The text goes through the whitelisted parser, never through ``sympify``.
        """
        if text not in self._parsed:
            import sympy

            from cas_plugin.model.expressions import parse_expression

            symbols = {n: sympy.Symbol(n) for n in self.kind}
            expr = parse_expression(str(text).replace("^", "**"), symbols, (),
                                    field="engine expression")
            self._parsed[text] = terms_from_sympy(expr)
        return self._parsed[text]

    def order_key(self, name: str):
        """Printing order: parameters, then positions, then cos/sin, each in declaration order."""
        key = self._keys.get(name)
        if key is None:
            kind = {"param": 0, "pos": 1, "trig": 2}[self.kind.get(name, "param")]
            key = self._keys[name] = (kind, self.rank.get(name, len(self.rank)), natural_key(name))
        return key

    def factor_tex(self, name: str, exponent: int) -> str:
        r"""SymPy's LaTeX of one factor ``name**exponent`` (``\cos^{2} {\theta_{0}}``)."""
        return _factor_tex(self.kind.get(name, "param"), self.tex.get(name) or symbol_tex(name),
                           self.trig.get(name, (None,))[0], exponent)

    def monomial_tex(self, monom) -> str:
        factors = sorted(monom, key=lambda f: self.order_key(f[0]))
        return " ".join(self.factor_tex(n, e) for n, e in factors)

    def inline(self, terms: Terms) -> str:
        """The terms on one line."""
        return " ".join(typeset(terms, self, budget=10 ** 9))


@lru_cache(maxsize=None)
def _factor_tex(kind: str, tex: str, function: str | None, exponent: int) -> str:
    import sympy

    base = sympy.Symbol("X")
    names = {base: tex}
    expr = getattr(sympy, function)(base) if kind == "trig" else base
    return sympy.latex(expr ** exponent, symbol_names=names, fold_func_brackets=True)


@lru_cache(maxsize=None)
def number_tex(value) -> str:
    """SymPy's LaTeX of a :class:`~fractions.Fraction`."""
    import sympy

    return sympy.latex(sympy.Rational(value.numerator, value.denominator))


def terms_from_sympy(expr) -> Terms:
    """Sparse terms of a polynomial SymPy expression.

    Examples
    --------
    >>> import sympy
    >>> terms_from_sympy(sympy.Symbol("p") ** 2 / 2 - 1)
    {(('p', 2),): Fraction(1, 2), (): Fraction(-1, 1)}
    """
    from fractions import Fraction

    import sympy

    gens = sorted(expr.free_symbols, key=str)
    if not gens:
        value = sympy.Rational(expr)
        return {(): Fraction(int(value.p), int(value.q))} if value else {}
    out = {}
    for monom, coeff in sympy.Poly(expr, *gens).terms():
        key = tuple((str(g), e) for g, e in zip(gens, monom) if e)
        out[key] = Fraction(int(coeff.p), int(coeff.q))
    return out


def terms_from_poly(poly, ring) -> Terms:
    """Sparse terms of an engine polynomial (``fmpq_mpoly`` in ``ring``).

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["p", "x"])
    >>> terms_from_poly(R.gen("p") * R.gen("x") - 3, R)
    {(('p', 1), ('x', 1)): Fraction(1, 1), (): Fraction(-3, 1)}
    """
    from fractions import Fraction

    out = {}
    for monom, coeff in poly.terms():
        key = tuple((n, e) for n, e in zip(ring.names, monom) if e)
        out[key] = Fraction(int(coeff.p), int(coeff.q))
    return out


def accented(terms: Terms, names: Iterable[str], accent: str = "hat") -> Terms:
    """``terms`` with each parameter ``p`` of ``names`` replaced by ``p__<accent>`` (eq. 11).

    Examples
    --------
    >>> n = Notation().parameters(["p1"]).parameters(["p1"], accent="hat")
    >>> print(n.inline(accented(n.parse("2*p1"), ["p1"])))
    2 \\hat{p}_{1}
    """
    names = set(names)
    return {tuple(sorted(((f"{n}__{accent}" if n in names else n), e) for n, e in m)): c
            for m, c in terms.items()}


def tex_width(tex: str) -> int:
    """Rough rendered width of a LaTeX math string, in glyphs."""
    text = re.sub(r"\\(left|right|quad|,)", "", tex)
    text = re.sub(r"\\(cos|sin)", "cos", text)
    text = re.sub(r"\\[A-Za-z]+", "x", text)
    text = re.sub(r"_\{[^{}]*\}", "x", text)
    return len(re.sub(r"[{}^_\s]", "", text))


def _groups(terms: Terms, notation: Notation):
    """Terms collected by sensor monomial, as in the paper's eqs. 14-15.

    Returns ``(sensor monomial, {rest monomial: coefficient})`` pairs: first the
    sensor-free terms, then each trigonometric monomial (its coefficient may
    contain positions), then each position monomial.
    """
    groups: dict = {}
    for monom, coeff in terms.items():
        trig = tuple(f for f in monom if notation.kind.get(f[0]) == "trig")
        pos = tuple(f for f in monom if notation.kind.get(f[0]) == "pos")
        key = trig if trig else pos
        rest = tuple(f for f in monom if f not in key)
        groups.setdefault(key, {})[rest] = coeff

    def rank(key):
        is_trig = any(notation.kind.get(n) == "trig" for n, _ in key)
        degree = sum(e for _, e in key)
        order = [(notation.order_key(n), -e) for n, e in sorted(key, key=lambda f: notation.order_key(f[0]))]
        return (0 if not key else (1 if is_trig else 2), degree, order)

    return [(key, groups[key]) for key in sorted(groups, key=rank)]


def _signed_terms(coeffs: dict, notation: Notation, sensor_tex: str) -> list[tuple[bool, str]]:
    """One group ``sum(c * m) * sensor``: a single term, or the common factor times ``( ... )``."""
    from fractions import Fraction
    from math import gcd

    items = sorted(coeffs.items(), key=lambda t: _term_key(t[0], notation))
    if not sensor_tex:
        return [_term(c, m, notation, "") for m, c in items]
    if len(items) == 1:
        (m, c), = items
        return [_term(c, m, notation, sensor_tex)]
    # common monomial and rational content, chosen so that the first inner term is positive
    common = {}
    names = set.intersection(*[{n for n, _ in m} for m, _ in items])
    for n in names:
        common[n] = min(dict(m)[n] for m, _ in items)
    num = 0
    den = 1
    for _, c in items:
        num = gcd(num, c.numerator)
        den = den * c.denominator // gcd(den, c.denominator)
    content = Fraction(num, den) * (1 if items[0][1] > 0 else -1)
    inner = []
    for m, c in items:
        rest = tuple((n, e - common.get(n, 0)) for n, e in m if e - common.get(n, 0))
        inner.append(_term(c / content, rest, notation, ""))
    inner_tex = _join(inner)
    lead = _term(abs(content), tuple(common.items()), notation, "")[1]
    lead = "" if lead == "1" else lead + " "
    return [(content < 0, f"{lead}\\left({inner_tex}\\right) {sensor_tex}")]


def _term_key(monom, notation):
    """Terms without sensors first, higher degree first, then by factor order."""
    sensors = sum(e for n, e in monom if notation.kind.get(n) in ("pos", "trig"))
    factors = sorted(monom, key=lambda f: notation.order_key(f[0]))
    return (sensors, -sum(e for _, e in monom), [(notation.order_key(n), -e) for n, e in factors])


def _term(coeff, monom, notation, sensor_tex) -> tuple[bool, str]:
    parts = []
    mono = notation.monomial_tex(monom) if monom else ""
    if abs(coeff) != 1 or not (mono or sensor_tex):
        parts.append(number_tex(abs(coeff)))
    parts += [p for p in (mono, sensor_tex) if p]
    return coeff < 0, " ".join(parts)


def _join(terms: list[tuple[bool, str]]) -> str:
    out = ""
    for i, (negative, body) in enumerate(terms):
        out += (("- " if negative else "") if i == 0 else (" - " if negative else " + ")) + body
    return out


def typeset(terms: Terms, notation: Notation, budget: int = LINE_BUDGET) -> tuple[str, ...]:
    r"""LaTeX lines of a polynomial, grouped by sensor monomial, broken every ~``budget`` glyphs.

    Examples
    --------
    >>> n = Notation().sensors(["theta", "x", "y"], ["theta"]).parameters(["p1", "p2", "p3", "p4"])
    >>> typeset(n.parse("c_theta*p1*p4 - c_theta*p2*p3 - p1*p3*s_theta - p2*x"), n)
    ('\\left(p_{1} p_{4} - p_{2} p_{3}\\right) \\cos {\\theta_{0}} - p_{1} p_{3} \\sin {\\theta_{0}} - p_{2} x_{0}',)
    """
    if not terms:
        return ("0",)
    pieces = []
    for key, coeffs in _groups(terms, notation):
        pieces += _signed_terms(coeffs, notation, notation.monomial_tex(key) if key else "")
    lines, current, width = [], "", 0
    for i, (negative, body) in enumerate(pieces):
        piece = (("- " if negative else "") if i == 0 else (" - " if negative else " + ")) + body
        w = tex_width(piece)
        if current and width + w > budget:
            lines.append(current)
            current, width = piece.lstrip(), w
        else:
            current, width = current + piece, width + w
    lines.append(current)
    return tuple(lines)
