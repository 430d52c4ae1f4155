"""Design reports: the paper's Section 4 for a designer's own task, as LaTeX, PDF, HTML, Markdown, Word.

A report is built in two steps.  A *view* (plain dicts, lists, strings and the
math objects :class:`Math` and :class:`Display`) is assembled from engine
results: model equations, Taylor coefficients, the systems solved, solutions,
witnesses, certificates, bound tables, the task graph and the pairwise matrix.
The view is then rendered by Jinja2 templates shipped in
``cas_plugin/templates`` -- one LaTeX and one HTML layout sharing a partial per
concept.

Safety: every string that reaches LaTeX passes the :func:`tex_escape` filter
(the LaTeX environment also escapes any plain string it prints, so a forgotten
filter cannot inject TeX); HTML is autoescaped.  Math is produced by SymPy's
``latex()`` from expressions that went through the whitelisted parser
(:func:`cas_plugin.model.expressions.parse_expression`), never from user text.
Outputs are deterministic and written atomically (temporary file in the target
folder, then ``os.replace``), so a failed render leaves the old report intact.
"""

from __future__ import annotations

import html
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from itertools import count
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from cas_plugin.errors import ComputationError, ModelError
from cas_plugin.paths import library_dir, write_atomic

__all__ = [
    "DEFAULT_FORMATS",
    "Display",
    "FORMATS",
    "Math",
    "Notation",
    "ReportError",
    "TexSafe",
    "compile_pdf",
    "convert_html",
    "data_distinguishability_block",
    "data_identifiability_block",
    "default_job",
    "default_task_path",
    "distinguishability_sentence",
    "graph_layout",
    "html_environment",
    "identifiability_sentence",
    "latex_environment",
    "paper_report",
    "parse_formats",
    "render",
    "task_report",
    "tex_escape",
    "typeset",
    "write_report",
]

FORMATS = ("html", "tex", "pdf", "md", "docx")
DEFAULT_FORMATS = ("html", "tex", "pdf")
LINE_BUDGET = 62  # rendered glyphs per display line before a break (A4, 11 pt, 2.2 cm margins)
INLINE_LIMIT = 70  # an equation of a system is written out when both sides fit this budget
TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"


class ReportError(ComputationError):
    """A report could not be produced: a tool is missing or a conversion failed.

    Attributes
    ----------
    tool : str or None
        The missing or failing program (``pdflatex``, ``pandoc`` ...).
    """

    def __init__(self, message, *, tool=None, detail=None):
        self.tool = tool
        super().__init__(message, detail=detail)


# --------------------------------------------------------------------------- escaping

class TexSafe(str):
    """A string that is already valid LaTeX (escaped text or generated math)."""

    __slots__ = ()


_TEX_MAP = {
    "\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "$": r"\$", "&": r"\&", "#": r"\#",
    "^": r"\textasciicircum{}", "_": r"\_", "~": r"\textasciitilde{}", "%": r"\%",
    "<": r"\textless{}", ">": r"\textgreater{}", "|": r"\textbar{}", '"': "''",
    "\u2013": "--", "\u2014": "---", "\u2018": "`", "\u2019": "'", "\u201c": "``",
    "\u201d": "''", "\u2026": r"\ldots{}", "\u2212": "-", "\u00d7": r"\texttimes{}",
    "\u00b7": r"\textperiodcentered{}", "\u2192": r"\textrightarrow{}", "\u00a0": "~",
}


def tex_escape(value) -> TexSafe:
    """Escape a value for LaTeX text mode (the ``tex`` template filter).

    Characters outside printable Latin-1 become ``?`` so that any string
    compiles with pdflatex's standard fonts.

    Examples
    --------
    >>> print(tex_escape(r"50% \\input{/etc/passwd}"))
    50\\% \\textbackslash{}input\\{/etc/passwd\\}
    >>> tex_escape(tex_escape("a_b")) == tex_escape("a_b")
    True
    """
    if isinstance(value, TexSafe):
        return value
    out = []
    for ch in str(value):
        if ch in _TEX_MAP:
            out.append(_TEX_MAP[ch])
        elif ch in "\n\r\t":
            out.append(" ")
        elif " " <= ch <= "~" or "\u00c0" <= ch <= "\u00ff" and ch not in "\u00d7\u00f7":
            out.append(ch)
        else:
            out.append("?")
    return TexSafe("".join(out))


def _tex_finalize(value):
    # every value printed by the LaTeX templates passes here: plain strings are escaped
    if value is None:
        return TexSafe("--")
    if isinstance(value, (TexSafe, Math, Display)):
        return value if isinstance(value, TexSafe) else TexSafe(value.tex)
    if isinstance(value, bool):
        return TexSafe("yes" if value else "no")
    return tex_escape(value)


def _html_finalize(value):
    if value is None:
        return "\u2014"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return value


@lru_cache(maxsize=None)
def latex_environment():
    """The Jinja2 environment for LaTeX templates.

    Delimiters do not clash with TeX: blocks ``((* *))``, variables ``((( )))``,
    comments ``((= =))``; undefined names raise (``StrictUndefined``).

    Examples
    --------
    >>> env = latex_environment()
    >>> print(env.from_string(r"\\section{((( name|tex )))} ((( other )))").render(
    ...     name="50% & co", other="#1"))
    \\section{50\\% \\& co} \\#1
    """
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
        block_start_string="((*", block_end_string="*))",
        variable_start_string="(((", variable_end_string=")))",
        comment_start_string="((=", comment_end_string="=))",
        trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
        autoescape=False, undefined=jinja2.StrictUndefined, finalize=_tex_finalize)
    env.filters["tex"] = tex_escape
    env.filters["verdict"] = _verdict_words
    env.globals["math"] = lambda m: TexSafe(m.tex) if m is not None else TexSafe("--")
    env.globals["ref"] = lambda n: TexSafe(f"({int(n)})")
    return env


@lru_cache(maxsize=None)
def html_environment():
    """The Jinja2 environment for HTML templates (autoescape, ``StrictUndefined``).

    Examples
    --------
    >>> print(html_environment().from_string("<h1>{{ t }}</h1>").render(t="</h1><script>"))
    <h1>&lt;/h1&gt;&lt;script&gt;</h1>
    """
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), autoescape=True,
        trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined, finalize=_html_finalize)
    env.filters["verdict"] = _verdict_words
    env.globals["math"] = _mathml
    env.globals["ref"] = _html_ref
    env.globals.update({k: Math(v) for k, v in (("p", "p"), ("q", "q"), ("phat", r"\hat{p}"),
                                                 ("nu", r"\nu"), ("zero", "s_0"))})
    return env


def _html_ref(number) -> str:
    import markupsafe

    n = int(number)
    return markupsafe.Markup(f'<a href="#eq-{n}">({n})</a>')


def _verdict_words(value) -> str:
    """``globally_identifiable`` -> ``globally identifiable``."""
    return "--" if value is None else str(getattr(value, "value", value)).replace("_", " ")


# --------------------------------------------------------------------------- math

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
def _symbol_tex(name: str, accent: str | None = None) -> str:
    import sympy

    text = sympy.latex(sympy.Symbol(name))
    if accent:
        base, sep, rest = text.partition("_")
        text = f"\\{accent}{{{base}}}{sep}{rest}"
    return text


def _at_zero(name: str) -> str:
    text = _symbol_tex(name)
    return f"{text}_{{0}}" if "_" not in text else f"{{{text}}}_{{0}}"


def _natural(name: str):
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
            self._add(f"{ring}__{accent}" if accent else ring, "param", _symbol_tex(p, accent))
        return self

    def sensors(self, sensors: Sequence[str], angles: Sequence[str]) -> "Notation":
        """Declare sensor variables at the symbolic expansion point ``s0``."""
        return self._sensors(sensors, angles, _at_zero)

    def sensors_plain(self, sensors: Sequence[str], angles: Sequence[str]) -> "Notation":
        """Declare sensor variables as themselves (to write the model ``F(p, s)``)."""
        return self._sensors(sensors, angles, _symbol_tex)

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
            key = self._keys[name] = (kind, self.rank.get(name, len(self.rank)), _natural(name))
        return key

    def factor_tex(self, name: str, exponent: int) -> str:
        r"""SymPy's LaTeX of one factor ``name**exponent`` (``\cos^{2} {\theta_{0}}``)."""
        return _factor_tex(self.kind.get(name, "param"), self.tex.get(name) or _symbol_tex(name),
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
def _number_tex(value) -> str:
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


def _width(tex: str) -> int:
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
        parts.append(_number_tex(abs(coeff)))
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
        w = _width(piece)
        if current and width + w > budget:
            lines.append(current)
            current, width = piece.lstrip(), w
        else:
            current, width = current + piece, width + w
    lines.append(current)
    return tuple(lines)


def _mathml(obj) -> str:
    """MathML of a :class:`Math`, or of a :class:`Display` as an aligned table of MathML cells.

    Chromium's MathML Core ignores ``columnalign``, so a display is an HTML
    table (right-aligned left sides, left-aligned right sides) whose cells are
    ``<math displaystyle="true">`` elements; latex2mathml converts each cell
    separately, which also keeps it fast.  Every ``<math>`` keeps its TeX
    source as an annotation.
    """
    import markupsafe

    if obj is None:
        return markupsafe.Markup("\u2014")
    if not isinstance(obj, Display):
        return markupsafe.Markup(_math_element(obj.tex, obj.display))
    rows = []
    for r in obj.rows:
        cells = [(r.lhs, f"{r.rel} {r.lines[0]}".strip())]
        cells += [("", f"\\quad {line}") for line in r.lines[1:]]
        for left, right in cells:
            rows.append(f'<tr><td class="lhs">{_math_element(left, True) if left else ""}</td>'
                        f'<td class="rhs">{_math_element(right, True)}</td></tr>')
    return markupsafe.Markup('<table class="eqs">' + "".join(rows) + "</table>")


@lru_cache(maxsize=8192)
def _math_element(tex: str, display: bool) -> str:
    style = ' displaystyle="true"' if display else ""
    return (f'<math xmlns="http://www.w3.org/1998/Math/MathML"{style}><semantics><mrow>'
            f"{_inner_mathml(tex)}</mrow><annotation encoding=\"application/x-tex\">"
            f"{html.escape(tex, quote=False)}</annotation></semantics></math>")


def _tokens(tex: str) -> list[str]:
    """``tex`` split at the spaces outside groups and ``\\left( ... \\right)`` pairs."""
    out, depth, start, i = [], 0, 0, 0
    while i < len(tex):
        ch = tex[i]
        if ch == "\\":
            if tex.startswith("\\left", i):
                depth += 1
            elif tex.startswith("\\right", i):
                depth -= 1
            i += 2  # an escaped character (\{, \ , \,) or a command's first letter
            continue
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == " " and depth == 0:
            if i > start:
                out.append(tex[start:i])
            start = i + 1
        i += 1
    if start < len(tex):
        out.append(tex[start:])
    return out


_FENCE = '<mo stretchy="true" fence="true" form="{}">{}</mo>'


@lru_cache(maxsize=8192)
def _inner_mathml(tex: str) -> str:
    """MathML content (inside ``<math>``) of ``tex``, converted token by token.

    latex2mathml costs about a millisecond per call whatever the input, and the
    same few tokens (``p_{1}``, ``\\cos {\\theta_{0}}``, ``+`` ...) make up every
    coefficient: converting each top-level token once (cached) and concatenating
    the results is equivalent and an order of magnitude faster.  A
    ``\\left( ... \\right)`` token becomes a stretchy fenced row around its
    converted content.
    """
    out = []
    for token in _tokens(tex):
        if token.startswith("\\left(") and token.endswith("\\right)"):
            out.append("<mrow>" + _FENCE.format("prefix", "(") + _inner_mathml(token[6:-7])
                       + _FENCE.format("postfix", ")") + "</mrow>")
        else:
            out.append(_convert_piece(token))
    return "".join(out) or "<mrow></mrow>"


@lru_cache(maxsize=16384)
def _convert_piece(tex: str) -> str:
    if not tex.strip():
        return "<mrow></mrow>"
    try:
        from latex2mathml.converter import convert
    except ImportError:  # pragma: no cover - depends on the installation
        raise ReportError("HTML reports need latex2mathml: pip install latex2mathml",
                          tool="latex2mathml") from None
    mathml = convert(tex)
    return mathml[mathml.index(">") + 1: mathml.rindex("</math>")]


# --------------------------------------------------------------------------- view helpers

def _m(tex: str) -> Math:
    return Math(TexSafe(tex))


def _text(*parts) -> dict:
    """A paragraph: strings (escaped by the templates) and :class:`Math` pieces."""
    return {"kind": "paragraph", "parts": [
        {"math": p} if isinstance(p, Math) else {"text": str(p)} for p in parts if p != ""]}


def _chain(pieces: Sequence[str], budget: int = LINE_BUDGET) -> tuple[str, ...]:
    """Math pieces joined on lines of about ``budget`` glyphs (each piece carries its own glue)."""
    lines, current = [], ""
    for piece in pieces:
        if current and _width(current + piece) > budget:
            lines.append(current)
            current = piece.lstrip()
        else:
            current += piece
    lines.append(current or "\\;")
    return tuple(lines)


def _list_lines(pieces: Sequence[str], budget: int = LINE_BUDGET) -> tuple[str, ...]:
    """Comma-separated math items on lines of about ``budget`` glyphs (commas end the lines)."""
    glued = [p + (r",\ " if i < len(pieces) - 1 else "") for i, p in enumerate(pieces)]
    return _chain(glued, budget)


def _label_tex(label: str) -> str:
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


def _set_tex(items: Iterable[str]) -> str:
    return r"\{" + r",\ ".join(items) + r"\}"


def _derivative_tex(coeff, sensors_tex: Sequence[str], equation: int, n_equations: int) -> str:
    sub = " ".join(sensors_tex[i] for i in coeff.multi_index)
    base = "F" if n_equations == 1 else f"F^{{({equation + 1})}}"
    return f"{base}_{{{sub}}}" if sub else base


@dataclass
class _Listing:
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


def _listing(model, letter: str, body_order: int = 2) -> _Listing:
    from cas_plugin.algebra.polys import sign_normalized
    from cas_plugin.engine.identifiability import DEFAULT_MAX_ORDER
    from cas_plugin.engine.taylor import TaylorSeries, coefficient_rows, model_ring

    ring, _ = model_ring(model)
    eqs = [ring.from_sympy(e, path=model.path, field=f"equations[{i}]")
           for i, e in enumerate(model.equations)]
    series = TaylorSeries(ring, eqs, model.sensors, model.angles)
    rows, closure, reached = coefficient_rows([series], DEFAULT_MAX_ORDER)
    neq = len(eqs)
    sensors_tex = [_symbol_tex(s) for s in model.sensors]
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
    return _Listing(model, letter, ring, terms, listed, zeros, duplicates, body_order,
                    closure, reached, counted, series)


class _Builder:
    """One report under construction: numbered displays, models already shown, appendices."""

    def __init__(self):
        self._numbers = count(1)
        self.listings: dict[str, _Listing] = {}
        self.shown: dict[str, dict] = {}  # model name -> its block (numbers of its displays)
        self.appendix: list[dict] = []
        self.evidence: list[dict] = []

    def display(self, rows: Iterable[Row]) -> Display:
        return Display(tuple(rows), next(self._numbers))

    def listing(self, model, letter: str) -> _Listing:
        key = f"{model.name}/{letter}"
        if key not in self.listings:
            self.listings[key] = _listing(model, letter)
        return self.listings[key]


def _model_notation(model, at_zero: bool = True, accent=None) -> Notation:
    n = Notation()
    if at_zero:
        n.sensors(model.sensors, model.angles)
    else:
        n.sensors_plain(model.sensors, model.angles)
    return n.parameters(model.parameters).parameters(model.parameters, accent="hat")


def model_block(b: _Builder, model, letter: str = "a", role: str = "") -> dict:
    """The model partial: equations (as eqs. 12-13) and Taylor coefficients (as eqs. 14-15).

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "line", "sensors": ["x", "y"], "parameters": ["a", "b"],
    ...                         "equations": ["a*x + b*y - 1"]})
    >>> block = model_block(_Builder(), m)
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
    plain = _model_notation(model, at_zero=False)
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
    notation = _model_notation(model)
    coeff_rows = [Row(f"{_label_tex(lab)} = {deriv}(p, s_0)", typeset(listing.terms[lab], notation))
                  for lab, order, deriv in listing.rows if order <= listing.body_order]
    if listing.zeros:
        tex = [_label_tex(z) for z in listing.zeros]
        coeff_rows.append(Row(tex[0], _chain([" = " + t for t in tex[1:]] + [" = 0"],
                                             LINE_BUDGET - 16), rel=""))
    if listing.duplicates:
        pieces = [f"{_label_tex(d)} = {'-' if s < 0 else ''}{_label_tex(o)}"
                  for d, s, o in listing.duplicates]
        coeff_rows.append(Row("", _list_lines(pieces), rel=""))
    coefficient_display = b.display(coeff_rows)
    higher = [(lab, order, deriv) for lab, order, deriv in listing.rows
              if order > listing.body_order]
    appendix_ref = None
    if higher:
        disp = b.display([Row(f"{_label_tex(lab)} = {deriv}(p, s_0)",
                              typeset(listing.terms[lab], notation)) for lab, _, deriv in higher])
        b.appendix.append({"name": model.name, "title": model.title, "display": disp,
                           "orders": [listing.body_order + 1, max(o for _, o, _ in higher)]})
        appendix_ref = disp.number
    quantities = [{"name": q, "math": _m(r"\left(" + ",\\ ".join(
        plain.inline(terms_from_sympy(c)) for c in comps) + r"\right)")}
        for q, comps in model.quantities]
    block = {
        "kind": "model", "name": model.name, "title": model.title, "role": role,
        "description": model.description, "source": model.source, "letter": letter,
        "sensors": _m("s = (" + ", ".join(_symbol_tex(s) for s in model.sensors) + ")"),
        "angles": [_m(_symbol_tex(a)) for a in model.angles],
        "parameters": _m("p = (" + ", ".join(_symbol_tex(p) for p in model.parameters) + ")"),
        "known": [_m(_symbol_tex(k)) for k in model.known],
        "quantities": quantities, "equations": equations,
        "coefficient_display": coefficient_display, "body_order": listing.body_order,
        "n_listed": sum(1 for _, o, _ in listing.rows if o <= listing.body_order),
        "n_counted": listing.counted, "n_zero": len(listing.zeros),
        "n_duplicate": len(listing.duplicates), "n_higher": len(higher),
        "appendix": appendix_ref, "closure": listing.closure, "reached": listing.reached,
    }
    b.shown[key] = block
    return block


def _constraint_terms(model, ring, j) -> Terms:
    return terms_from_poly(ring.from_sympy(model.constraints[j]), ring)


def _equation_row(left: Terms, right: Terms, notation: Notation, tag: str,
                  fallback: tuple[str, str]) -> Row:
    """``left = right`` written out when short (with the coefficient's name), else by name."""
    if len(left) + len(right) > 12:  # too many terms to fit on one line: skip typesetting
        return Row(fallback[0], (fallback[1],))
    lt, rt = notation.inline(left), notation.inline(right)
    if _width(lt) + _width(rt) <= INLINE_LIMIT:
        return Row(lt, (f"{rt} \\qquad ({tag})",))
    return Row(fallback[0], (fallback[1],))


def _point_display(point: Mapping[str, str], notation: Notation, accent: str | None) -> Display:
    from fractions import Fraction

    pieces = []
    for i, (name, value) in enumerate(sorted(point.items(), key=lambda kv: _natural(kv[0]))):
        if name.startswith(("c_", "s_")) and name[2:] and name not in notation.kind:
            lhs = f"\\{'cos' if name[0] == 'c' else 'sin'} {_at_zero(name[2:])}"
        elif accent and notation.kind.get(name) == "param":
            lhs = _symbol_tex(name, accent)
        else:
            lhs = notation.tex.get(name) or _symbol_tex(name)
            if name.startswith(("c_", "s_")):
                lhs = f"\\{'cos' if name[0] == 'c' else 'sin'} {lhs}"
        frac = Fraction(value)
        pieces.append(f"{lhs} = {'-' if frac < 0 else ''}{_number_tex(abs(frac))}")
    return Display((Row("", _list_lines(pieces, LINE_BUDGET + 10), rel=""),), None)


def _evidence(what: str, result, origin: str, notation: Notation, extra=()) -> dict:
    from cas_plugin._version import __version__

    point = getattr(result, "point", None) or {}
    displays = []
    if point.get("p_hat"):
        displays.append(("sample parameters", _point_display(point["p_hat"], notation, "hat")))
    if point.get("s0"):
        displays.append(("sample sensor point", _point_display(point["s0"], notation, None)))
    second = result.second_point or {}
    return {"what": what, "origin": origin, "mode": result.mode, "backend": result.backend,
            "seed": result.seed, "engine": f"cas_plugin {__version__}",
            "second_seed": second.get("seed"), "second_agrees": second.get("agrees"),
            "probability": result.probability, "points": displays,
            "notes": list(result.notes) + list(extra)}


def identifiability_block(b: _Builder, model, result, origin: str = "engine",
                          letter: str = "a") -> dict:
    """System (11), its solutions and the identifiability verdict of one model.

    Examples
    --------
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> block = identifiability_block(_Builder(), m, identifiability(m))
    >>> block["verdict"], block["solutions"], block["system"].rows[0].lhs
    ('locally_identifiable', 2, '- 1 + a^{2} x_{0}')
    """
    listing = b.listing(model, letter)
    notation = _model_notation(model)
    unknowns = list(model.unknowns)
    rows = []
    for lab in result.nu_prefix:
        if re.match(r"^H\d+$", lab):
            t = _constraint_terms(model, listing.ring, int(lab[1:]) - 1)
            rows.append(Row(f"{_label_tex(lab)}(p)", (notation.inline(t) + " = 0",)))
            continue
        t = listing.terms_of(lab)
        tex = _label_tex(lab)
        rows.append(_equation_row(t, accented(t, unknowns), notation, tex,
                                  (f"{tex}(p, s_0)", f"{tex}(\\hat{{p}}, s_0)")))
    system = b.display(rows)
    family = None
    if result.family:
        fam_rows = []
        for eq in result.family:
            lines = typeset(notation.parse(eq.removesuffix(" = 0")), notation)
            fam_rows.append(Row("", lines[:-1] + (lines[-1] + " = 0",), rel=""))
        family = b.display(fam_rows)
    symmetries = []
    for sym in result.symmetries:
        maps = [f"{_symbol_tex(k)} \\mapsto {notation.inline(notation.parse(v))}"
                for k, v in sorted(sym["map"].items(), key=lambda kv: _natural(kv[0]))]
        symmetries.append({"math": _m(r",\quad ".join(maps)), "proved": sym["proved"],
                           "reasons": list(sym.get("reasons") or [])})
    parameters = [{"math": _m(_symbol_tex(p)), "verdict": v.value,
                   "count": result.parameter_values.get(p)}
                  for p, v in sorted(result.parameters.items(), key=lambda kv: _natural(kv[0]))]
    quantities = [{"name": q, "verdict": info["verdict"], "count": info.get("values"),
                   "math": _m(r"\left(" + ",\\ ".join(notation.inline(notation.parse(c))
                                                     for c in info["components"]) + r"\right)")}
                  for q, info in result.quantities.items()]
    b.evidence.append(_evidence(f"identifiability of {model.name}", result, origin, notation))
    data = data_identifiability_block(b, model, result, origin)
    return {
        "kind": "identifiability", "name": model.name, "verdict": result.verdict.value,
        "data": data,
        "system": system, "prefix": _m(_set_tex(_label_tex(x) for x in result.nu_prefix)),
        "certificate": _m(_set_tex(_label_tex(x) for x in result.certificate)),
        "certificate_minimum": result.certificate_minimum, "nu": result.nu,
        "nu_certificate": result.nu_certificate, "order": result.order,
        "closure_order": result.closure_order, "solutions": result.solutions,
        "real_solutions": result.real_solutions, "multiplicity": result.multiplicity,
        "dimension": result.dimension,
        "free": [_m(_symbol_tex(f)) for f in result.free_parameters], "family": family,
        "parameters": parameters, "quantities": quantities, "symmetries": symmetries,
        "bounds": dict(result.bounds), "notes": list(result.notes), "origin": origin,
        "known": [_m(_symbol_tex(k)) for k in model.known],
    }


# --------------------------------------------------------------------------- the data level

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


def _count_words(n, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _data_evidence(what: str, data, origin: str, notation: Notation | None) -> dict:
    """An evidence entry (Appendix B) of a data-level result: sample point, seeds, method."""
    from cas_plugin._version import __version__

    point = getattr(data, "point", None) or {}
    displays = []
    if notation is not None and point.get("p_hat"):
        displays.append(("sample parameters", _point_display(point["p_hat"], notation, "hat")))
    if notation is not None and point.get("s0"):
        displays.append(("sample sensor point", _point_display(point["s0"], notation, None)))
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


def data_identifiability_block(b: _Builder, model, result, origin: str = "engine") -> dict | None:
    """What sensor data can tell about one model (Definition 2), beside the coefficient test.

    The view of ``result.data`` (:class:`~cas_plugin.engine.results.DataIdentifiability`): the
    data verdict with its solutions or dimension, the branch of the contact manifold, the
    per-parameter and per-quantity verdicts (with the coefficient verdicts beside them),
    the free directions, the symmetries with the same zero set and, where the two tests
    differ, the reasons.  ``None`` when the result has no data level (an older engine).

    Examples
    --------
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "line", "sensors": ["x", "y"], "parameters": ["a"],
    ...                         "equations": ["a*x - y"]})
    >>> block = data_identifiability_block(_Builder(), m, identifiability(m))
    >>> block["verdict"], block["solutions"], block["agrees"]
    ('globally_identifiable', 1, True)
    """
    d = getattr(result, "data", None)
    if d is None:
        return None
    notation = _model_notation(model)
    plain = _model_notation(model, at_zero=False)
    decided = d.dimension is not None
    coef_params = result.parameters or {}
    parameters = [{"math": _m(_symbol_tex(p)), "verdict": v.value,
                   "count": d.parameter_values.get(p),
                   "coefficient": getattr(coef_params.get(p), "value", None)}
                  for p, v in sorted(d.parameters.items(), key=lambda kv: _natural(kv[0]))]
    quantities = []
    for q, info in d.quantities.items():
        comps = r",\ ".join(_expression_tex(notation, c) for c in info.get("components") or [])
        quantities.append({"name": q, "verdict": info["verdict"], "count": info.get("values"),
                           "direction": info.get("direction"),
                           "coefficient": (result.quantities.get(q) or {}).get("verdict"),
                           "math": _m(r"\left(" + comps + r"\right)")})
    directions = []
    for vec in d.free_directions:
        items = sorted(vec.items(), key=lambda kv: _natural(kv[0]))
        directions.append(_m(r",\ ".join(f"\\delta {_symbol_tex(k)} = "
                                          f"{_expression_tex(notation, v)}" for k, v in items)))
    symmetries = []
    for sym in d.symmetries:
        maps = [f"{_symbol_tex(k)} \\mapsto {_expression_tex(notation, v)}"
                for k, v in sorted(sym["map"].items(), key=lambda kv: _natural(kv[0]))]
        symmetries.append({"math": _m(r",\quad ".join(maps)), "proved": bool(sym.get("proved")),
                           "proof": sym.get("proof") or ""})
    equations = None
    if d.equations:
        rows = []
        for eq in d.equations:
            lines = typeset(notation.parse(eq["expression"]), notation) \
                if _parses(notation, eq["expression"]) else (_expression_tex(notation,
                                                                             eq["expression"]),)
            pivot = _expression_tex(plain, eq.get("pivot") or "1")
            rows.append(Row(f"{_label_tex(eq['label'])}\\colon", lines[:-1] + (
                f"{lines[-1]} = 0 \\qquad ({pivot})",), rel=""))
        equations = Display(tuple(rows), None)
    b.evidence.append(_data_evidence(f"data-level identifiability of {model.name} (Definition 2)",
                                     d, origin, notation))
    return {
        "kind": "data_identifiability", "name": model.name, "verdict": d.verdict.value,
        "coefficient_verdict": result.verdict.value, "decided": decided,
        "solutions": d.solutions, "real_solutions": d.real_solutions, "dimension": d.dimension,
        "manifold_dimension": d.manifold_dimension, "observed": d.observed,
        "coefficient_solutions": result.solutions, "coefficient_dimension": result.dimension,
        "free": [_m(_symbol_tex(f)) for f in d.free_parameters], "directions": directions,
        "parameters": parameters, "quantities": quantities, "symmetries": symmetries,
        "nu": d.nu, "certificate": _m(_set_tex(_label_tex(x) for x in d.certificate))
        if d.certificate else None, "certificate_minimum": d.certificate_minimum,
        "equations": equations, "agrees": d.agrees, "reasons": list(d.reasons),
        "second_agrees": (d.second_point or {}).get("agrees"), "notes": list(d.notes),
        "sentence": _data_ident_sentence(model.name, result),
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


def data_distinguishability_block(b: _Builder, model_a, model_b, result, origin: str = "engine",
                                  pair: "_Pair | None" = None) -> dict | None:
    """What sensor data can tell about two models (Definition 1), beside the coefficient test.

    The view of ``result.data`` (:class:`~cas_plugin.engine.results.DataDistinguishability`): the
    data verdict and, per direction, whether generic paths of one model fit the other (a
    certificate of contradiction, or a witness map with its proof) and, where the two tests
    differ, the reasons.  ``None`` when the result has no data level.

    Examples
    --------
    >>> from cas_plugin.engine.distinguishability import distinguishability
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["x", "y"], "parameters": ["p"],
    ...                         "equations": ["y - p*x"]})
    >>> c = model_from_mapping({"name": "c", "sensors": ["x", "y"], "parameters": ["q"],
    ...                         "equations": ["2*y - 2*q*x"]})
    >>> block = data_distinguishability_block(_Builder(), a, c, distinguishability(a, c))
    >>> block["verdict"], [d["verdict"] for d in block["directions"]]
    ('indistinguishable', ['witness', 'witness'])
    """
    d = getattr(result, "data", None)
    if d is None:
        return None
    if pair is None:
        if result.model_a == model_b.name and result.model_b == model_a.name != model_b.name:
            model_a, model_b = model_b, model_a
        pair = _Pair(b, model_a, model_b, result)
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
            for key, value in sorted(r.witness.items(), key=lambda kv: _natural(kv[0])):
                if name == "a_to_b":  # q = phi(p)
                    pieces.append(f"{pair.b_tex(key)} = {_expression_tex(n, value)}")
                else:  # p = psi(q)
                    pieces.append(f"{_symbol_tex(key)} = {_expression_tex(n, value, rename_b)}")
            witness = Display((Row("", _list_lines(pieces), rel=""),), None)
        coefficient = (result.directions.get(name) or {}).get("generic")
        directions.append({
            "direction": name, "question": question, "verdict": r.verdict.value,
            "outcome": _DATA_OUTCOMES.get(r.verdict.value, r.verdict.value),
            "solutions": r.solutions, "dimension": r.dimension, "nu": r.nu,
            "certificate": _m(_set_tex(pair.item_tex(x) for x in r.certificate))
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
        "sentence": _data_dist_sentence(result),
    }


_DIRECTIONS = (("a_to_b", "given p of A, is there q of B with the same coefficients?"),
               ("b_to_a", "given q of B, is there p of A with the same coefficients?"))


class _Pair:
    """Typesetting context of two models: B's parameters get a bar when names clash."""

    def __init__(self, b: _Builder, model_a, model_b, result):
        self.a, self.b = model_a, model_b
        self.la, self.lb = b.listing(model_a, "a"), b.listing(model_b, "b")
        self.clash = sorted(set(model_a.parameters) & set(model_b.parameters))
        sensors = list(model_a.sensors) + [s for s in model_b.sensors if s not in model_a.sensors]
        angles = [s for s in sensors if s in model_a.angles or s in model_b.angles]
        n = Notation().sensors(sensors, angles).parameters(model_a.parameters)
        n.parameters([q for q in model_b.parameters if q not in self.clash])
        n.parameters(self.clash, accent="bar")
        self.notation = n
        self.same_sensors = tuple(model_a.sensors) == tuple(model_b.sensors)
        self.records = {r["label"]: r for r in result.equations}

    def b_name(self, q: str) -> str:
        return f"{q}__bar" if q in self.clash else q

    def b_tex(self, q: str) -> str:
        return _symbol_tex(q, "bar") if q in self.clash else _symbol_tex(q)

    def _from_ring(self, terms: Terms, tag: str) -> Terms:
        """Engine pair-ring names (``p1__a``, ``p1__b``) to display names."""
        out = {}
        for m, c in terms.items():
            names = []
            for n, e in m:
                base, _, t = n.rpartition("__")
                if t == tag and base:
                    n = self.b_name(base) if tag == "b" else base
                names.append((n, e))
            out[tuple(sorted(names))] = c
        return out

    def sides(self, label: str) -> tuple[Terms, Terms] | None:
        """Both sides of ``aI=bJ``: from the models' own series, else from the result records."""
        left, _, right = label.partition("=")
        if self.same_sensors:
            # "0" stands for an equation the model lacks (states with fewer contacts)
            ta = {} if left == "0" else self.la.terms_of(left)
            tb = {} if right == "0" else {tuple(sorted((self.b_name(n), e) for n, e in m)): c
                                          for m, c in self.lb.terms_of(right).items()}
            return ta, tb
        rec = self.records.get(label)
        if rec is None:
            return None
        return (self._from_ring(self._parse_ring(rec["a"]), "a"),
                self._from_ring(self._parse_ring(rec["b"]), "b"))

    def _parse_ring(self, text: str) -> Terms:
        n = Notation()
        n.kind.update({k: v for k, v in self.notation.kind.items() if v != "param"})
        for p in self.a.parameters:
            n.kind[p] = n.kind[f"{p}__a"] = "param"
        for q in self.b.parameters:
            n.kind[q] = n.kind[f"{q}__b"] = "param"
        return n.parse(text)

    def item_tex(self, label: str) -> str:
        """A prefix or certificate item as math: ``a5=b5``, ``H_b1``, ``given p3=q3``."""
        if label.startswith("given "):
            left, _, right = label[6:].partition("=")
            return f"{_symbol_tex(left)} = {self.b_tex(right)}"
        if "=" in label:
            left, _, right = label.partition("=")
            return f"{_label_tex(left)} = {_label_tex(right)}"
        return _label_tex(label)


def _side_tex(label: str, arg: str) -> str:
    return "0" if label == "0" else f"{_label_tex(label)}({arg}, s_0)"


def _coefficient_sort_key(label: str):
    nums = [int(x) for x in re.findall(r"\d+", label)]
    kind = 2 if label.startswith("given ") else (1 if label.startswith("H") else 0)
    return (kind, nums, label)


def distinguishability_block(b: _Builder, model_a, model_b, result,
                             origin: str = "engine") -> dict:
    """System (10), the verdict of each direction, certificates and witnesses (eqs. 25-27).

    Examples
    --------
    >>> from cas_plugin.engine.distinguishability import distinguishability
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["x"], "parameters": ["p"],
    ...                         "equations": ["x - p"]})
    >>> b = model_from_mapping({"name": "b", "sensors": ["x"], "parameters": ["q"],
    ...                         "equations": ["x**2 - q"]})
    >>> block = distinguishability_block(_Builder(), a, b, distinguishability(a, b))
    >>> block["verdict"], [r.lhs for r in block["system"].rows][:2]
    ('distinguishable', ['- p + x_{0}', '1'])
    """
    if result.model_a == model_b.name and result.model_b == model_a.name != model_b.name:
        model_a, model_b = model_b, model_a  # the base returns a pair in its stored order
    pair = _Pair(b, model_a, model_b, result)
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
                rows.append(_equation_row(sides[0], sides[1], n, pair.item_tex(lab), fallback))
        elif lab.startswith("given "):
            rows.append(Row(pair.item_tex(lab), (r"\qquad (\text{given})",), rel=""))
        else:
            m = re.match(r"^H_([ab])(\d+)$", lab)
            model = model_a if m.group(1) == "a" else model_b
            listing = pair.la if m.group(1) == "a" else pair.lb
            t = _constraint_terms(model, listing.ring, int(m.group(2)) - 1)
            if m.group(1) == "b":
                t = {tuple(sorted((pair.b_name(x), e) for x, e in mm)): c for mm, c in t.items()}
            arg = "p" if m.group(1) == "a" else "q"
            rows.append(Row(f"{_label_tex(lab)}({arg})", (n.inline(t) + " = 0",)))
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
                "certificate": _m(_set_tex(pair.item_tex(x) for x in r.certificate))
                if r.certificate else None,
                "certificate_minimum": r.certificate_minimum, "witness": witness_number,
                "witness_proved": r.witness_proved, "notes": list(r.notes)})
    given = [_m(pair.item_tex(f"given {k}={v}")) for k, v in result.given.items()]
    b.evidence.append(_evidence(f"distinguishability of {model_a.name} and {model_b.name}"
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
        "clash": [_m(pair.b_tex(q)) for q in pair.clash],
    }


def _pair_notes(result) -> list[str]:
    """The result's notes without those already shown under their direction."""
    shown = {f"{d}/{s}: {n}" for d, by in result.directions.items() for s, r in by.items()
             for n in r.notes}
    return [n for n in result.notes if n not in shown]


def _witness_display(b: _Builder, pair: _Pair, direction: str, witness: Mapping[str, str]):
    """``q = phi(p)`` (a_to_b) or ``p = psi(q)`` (b_to_a), as in eq. (27)."""
    rows = []
    for key, value in sorted(witness.items(), key=lambda kv: _natural(kv[0])):
        sign = "-" if value.startswith("-") else ""
        name = value.lstrip("-")
        if direction == "a_to_b":
            lhs = pair.b_tex(key)
            rhs = _symbol_tex(name) if name in pair.a.parameters else tex_escape(name)
        else:
            lhs = _symbol_tex(key)
            rhs = pair.b_tex(name) if name in pair.b.parameters else tex_escape(name)
        rows.append(Row(lhs, (f"{sign}{rhs}",)))
    return b.display(rows)


# --------------------------------------------------------------------------- the paper report

_T1_COLUMNS = (("beta", r"\beta"), ("nu_min", r"\nu_{\min}"), ("nu_star_max", r"\nu^{*}_{\max}"),
               ("nu_max", r"\nu_{\max}"), ("nu", r"\nu"), ("nu_certificate", r"\nu_{\mathrm{cert}}"))
_T2_COLUMNS = (("beta", r"\beta"), ("nu_min", r"\nu_{\min}"), ("nu_max", r"\nu_{\max}"),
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
            "columns": [{"key": k, "math": _m(t)} for k, t in columns], "rows": out}


def identifiability_sentence(name: str, r, data: bool = True) -> str:
    """The verdict of an identifiability result in words: the coefficient test (Definition 4)
    and, with ``data``, what sensor data can tell (Definition 2) with the reasons they differ.

    Examples
    --------
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> print(identifiability_sentence("sq", identifiability(m), data=False))
    sq is locally identifiable: (11) has 2 solutions for p, found with nu = 1 equations up to order 0.
    """
    if r.dimension > 0:
        text = (f"{name} is {_verdict_words(r.verdict)}: the solutions of (11) form a set of "
                f"dimension {r.dimension} (free: {', '.join(r.free_parameters)}).")
    else:
        text = (f"{name} is {_verdict_words(r.verdict)}: (11) has {r.solutions} solution"
                f"{'s' if r.solutions != 1 else ''} for p, found with nu = {r.nu} equations up "
                f"to order {r.order}.")
    extra = _data_ident_sentence(name, r) if data else ""
    return f"{text} {extra}" if extra else text


def _data_ident_sentence(name: str, r) -> str:
    """What sensor data can tell (Definition 2), in one or two sentences ("" without data)."""
    d = getattr(r, "data", None)
    if d is None:
        return ""
    if d.dimension is None:
        text = f"From sensor data (Definition 2) the test could not decide for {name}"
    elif d.dimension > 0:
        text = (f"From sensor data (Definition 2), {name} is {_verdict_words(d.verdict)}: the "
                f"parameters that fit every sensor path form a set of dimension {d.dimension}")
    else:
        text = (f"From sensor data (Definition 2), {name} is {_verdict_words(d.verdict)}: "
                f"{_count_words(d.solutions, 'solution')} fit every sensor path")
    if d.agrees is False and d.reasons:
        return text + ". Where the two tests differ: " + "; ".join(d.reasons) + "."
    if d.agrees:
        return text + "; the two tests agree."
    return text + "."


def distinguishability_sentence(a: str, b: str, r, data: bool = True) -> str:
    """The verdict of a distinguishability result in words: the coefficient test
    (Definition 3) and, with ``data``, what sensor data can tell (Definition 1)."""
    text = f"{a} and {b} are {_verdict_words(r.verdict)}"
    if r.verdict.value == "distinguishable":
        text += (f": a contradiction appears at Taylor order {r.order}"
                 + (f" (nu = {r.nu} at uniform strength, {r.nu_generic} at a generic point)"
                    if r.nu is not None else f" (nu = {r.nu_generic} at a generic point)"))
    elif r.witness:
        text += ": a parameter map that fits for every parameter value was proved"
    text += "."
    extra = _data_dist_sentence(r) if data else ""
    return f"{text} {extra}" if extra else text


def _data_dist_sentence(r) -> str:
    """What sensor data can tell about a pair (Definition 1), in words ("" without data)."""
    d = getattr(r, "data", None)
    if d is None:
        return ""
    text = f"From sensor data (Definition 1) they are {_verdict_words(d.verdict)}"
    if d.agrees is False and d.reasons:
        return text + ". Where the two tests differ: " + "; ".join(d.reasons) + "."
    if d.agrees:
        return text + "; the two tests agree."
    return text + "."


_ident_sentence = identifiability_sentence  # the names used before the data level
_dist_sentence = distinguishability_sentence


def _paper_data(seed: int) -> tuple[dict, str]:
    """:func:`cas_plugin.engine.paper.paper_results`, from the theorem base when it can read one.

    The theorem base holds results of seed 0; ``paper_results`` takes it as ``base``
    when its signature offers that parameter, else it runs the engine.
    """
    import inspect

    from cas_plugin.engine.paper import paper_results

    if seed == 0 and "base" in inspect.signature(paper_results).parameters:
        try:
            from cas_plugin.base.store import TheoremBase

            return paper_results(seed=seed, base=TheoremBase.open()), "theorem base"
        except (ImportError, OSError):
            pass  # no usable base: compute
    return paper_results(seed=seed), "engine (cas_plugin.engine.paper.paper_results)"


def _results_from_paper(data: dict):
    from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult

    out = {}
    for key, value in data["results"].items():
        cls = DistinguishabilityResult if "model_a" in value else IdentifiabilityResult
        out[key] = cls.from_dict(value)
    return out


def paper_report(seed: int = 0, data: dict | None = None) -> dict:
    """The view of the paper reproduction: Examples 1-4 and Tables 1-2 (paper values beside ours).

    Parameters
    ----------
    seed : int
        Seed of the engine's random points.
    data : dict, optional
        The output of :func:`cas_plugin.engine.paper.paper_results` (computed when omitted).

    Examples
    --------
    >>> view = paper_report()
    >>> [s["id"] for s in view["sections"]]
    ['example-1', 'example-2', 'example-3', 'example-4', 'tables']
    """
    from cas_plugin.engine.paper import paper_dir
    from cas_plugin.model.contact_model import load_model

    origin = "given data"
    if data is None:
        data, origin = _paper_data(seed)
    res = _results_from_paper(data)
    models = {k: load_model(paper_dir() / f"{k}.yaml") for k in ("A", "B", "C", "Cprime", "D")}
    b = _Builder()
    ex1, ex2, ex3, ex3r = res["ex1"], res["ex2"], res["ex3"], res["ex3_reduced"]
    ex4, ex4k = res["ex4"], res["ex4_eq28"]
    checks = data["checks"]
    sections = []

    blocks = [_text("Contact state A: a vertex of the manipulated polygon on an edge of the "
                    "environment (paper eq. 12); contact state B: an edge of the manipulated "
                    "polygon on a vertex of the environment (eq. 13). The sensors are the gripper "
                    "pose ", _m(r"\theta, x, y"), "."),
              model_block(b, models["A"], "a", "Model A"),
              model_block(b, models["B"], "b", "Model B"),
              _text("Definition 3 combines the coefficients of both models with their "
                    "constraints in the form of (10). The engine adds coefficient equations in "
                    "graded order until the system has no solution, in each direction: at a "
                    "generic random parameter point and, at uniform strength, for symbolic "
                    "parameters constrained only by H."),
              distinguishability_block(b, models["A"], models["B"], ex1, origin),
              _text(_dist_sentence("A", "B", ex1))]
    sections.append({"id": "example-1", "blocks": blocks,
                     "title": "Example 1: distinguishability of polygonal vertex-edge contact "
                              "models"})

    blocks = [model_block(b, models["A"], "a", "Model A"),
              identifiability_block(b, models["A"], ex2, origin),
              _text(_ident_sentence("Model A", ex2))]
    sections.append({"id": "example-2", "blocks": blocks,
                     "title": "Example 2: identifiability of the polygonal vertex-edge model"})

    rank, fam = checks["eq22_rank"], checks["eq21_family"]
    blocks = [_text("Contact state C: a vertex of the manipulated polyhedron on a face of the "
                    "environment, whose orientation is given by three angles (paper eq. 19)."),
              model_block(b, models["C"], "a", "Model C"),
              identifiability_block(b, models["C"], ex3, origin),
              _text(_ident_sentence("Model C", ex3)),
              _text("The paper's claim after eq. (21) is that p3 = p3_hat and p4 = p4_hat along "
                    "the family. Under that claim K3(p) - K3(p_hat) = "
                    f"{fam['k3_difference_under_claim']}, which is not zero while p5 varies: the "
                    f"claim {'holds' if fam['holds'] else 'does not hold'}. "
                    f"{fam['explanation']}."),
              _text("The paper's claim after eq. (22) is that the four first-order equations in "
                    f"p7-p10 have rank {rank['claimed_rank']}; at a random point the engine finds "
                    f"rank {rank['rank']} (angle block rank {rank['angle_block_rank']}), so the "
                    f"claim {'holds' if rank['holds'] else 'does not hold'} and a second-order "
                    "coefficient is needed to identify p7-p10."),
              _text("Dropping the rotation about the face normal (p5 = 1, p6 = 0) gives model "
                    "C' (eq. 23):"),
              model_block(b, models["Cprime"], "a", "Model C'"),
              identifiability_block(b, models["Cprime"], ex3r, origin),
              _text(_ident_sentence("Model C'", ex3r, data=False)
                    + (" Its solutions differ by the proved sign symmetry listed above, which "
                       "leaves the face normal unchanged: the face normal is "
                       f"{_verdict_words(ex3r.quantities['face_normal']['verdict'])}."
                       if ex3r.symmetries and "face_normal" in ex3r.quantities else "")
                    + (" " + _data_ident_sentence("Model C'", ex3r) if ex3r.data else ""))]
    sections.append({"id": "example-3", "blocks": blocks,
                     "title": "Example 3: identifiability of the polyhedral vertex-face model"})

    given = ", ".join(f"{k} = {v}" for k, v in ex4k.given.items())
    blocks = [_text("The same vertex on two orthogonal faces of the environment: model C' (eq. 23) "
                    "and model D (eq. 24)."),
              model_block(b, models["Cprime"], "a", "Model C'"),
              model_block(b, models["D"], "b", "Model D"),
              distinguishability_block(b, models["Cprime"], models["D"], ex4, origin),
              _text(_dist_sentence("C'", "D", ex4)),
              _text(f"With the orientation angle about the front face known (eq. 28: {given}):"),
              distinguishability_block(b, models["Cprime"], models["D"], ex4k, origin),
              _text(_dist_sentence("C'", "D", ex4k, data=False).rstrip(".")
                    + f" once {given} is known."
                    + (" " + _data_dist_sentence(ex4k) if ex4k.data else ""))]
    sections.append({"id": "example-4", "blocks": blocks,
                     "title": "Example 4: distinguishability of polyhedral vertex-face models"})

    blocks = [_text("Bold entries differ from the paper (its value in parentheses); the notes "
                    "say why. nu_cert is the size of the smallest sufficient subset found."),
              bounds_block("Table 1. Bounds of the number of equations needed for "
                           "identifiability testing", _T1_COLUMNS, data["table1"]),
              bounds_block("Table 2. Bounds of the number of equations computed for "
                           "distinguishability testing", _T2_COLUMNS, data["table2"])]
    sections.append({"id": "tables", "blocks": blocks,
                     "title": "Section 5: complexity bounds (Tables 1 and 2)"})
    abstract = [_text("This report reproduces the examples of the paper's Section 4 and the bound "
                      "tables of Section 5 with the cas_plugin engine. Every equation below is "
                      "computed; numbers in parentheses after an equation are its number in this "
                      "report. The paper's values appear beside ours in Tables 1 and 2.")]
    return _finish(b, "Distinguishability and identifiability of contact state models: "
                      "the paper's examples reproduced", abstract, sections, seed)


def _finish(b: _Builder, title: str, abstract, sections, seed, graph=None, kind="paper",
            stem="paper") -> dict:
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


# --------------------------------------------------------------------------- rendering

def render(view: dict, fmt: str) -> str:
    """Render a view with the LaTeX (``"tex"``) or HTML (``"html"``) layout.

    Examples
    --------
    >>> view = {"title": "T", "subtitle": "s", "abstract": [], "sections": [], "appendix": [],
    ...         "evidence": [], "graph": None, "meta_lines": []}
    >>> "<h1>T</h1>" in render(view, "html") and "\\\\title{T}" in render(view, "tex")
    True
    """
    if fmt == "tex":
        return latex_environment().get_template("tex/report.tex.j2").render(report=view)
    if fmt == "html":
        return html_environment().get_template("html/report.html.j2").render(report=view)
    raise ModelError("unknown report format", field="--format", value=fmt,
                     hint=f"formats: {', '.join(FORMATS)}")


# --------------------------------------------------------------------------- outputs

def latex_engine() -> list[str] | None:
    """The LaTeX command on PATH (``latexmk -pdf`` preferred, else ``pdflatex``), or ``None``.

    Examples
    --------
    >>> latex_engine()[0] in ("latexmk", "pdflatex")  # CI installs TeX Live
    True
    """
    if shutil.which("latexmk") and shutil.which("pdflatex"):
        return ["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error", "-quiet"]
    if shutil.which("pdflatex"):
        return ["pdflatex", "-interaction=nonstopmode", "-halt-on-error"]
    return None


def compile_pdf(tex: str, timeout: float = 600.0) -> bytes:
    """Compile LaTeX source to PDF bytes in a private temporary folder.

    The build is reproducible: ``SOURCE_DATE_EPOCH`` is fixed and the layout
    omits the PDF date and trailer ID.

    Raises
    ------
    ReportError
        No LaTeX engine on PATH, or the compilation failed (with the log's errors).

    Examples
    --------
    >>> compile_pdf(r"\\documentclass{article}\\begin{document}x\\end{document}")[:5]
    b'%PDF-'
    """
    command = latex_engine()
    if command is None:
        raise ReportError("PDF output needs a LaTeX engine: pdflatex (and latexmk) not found on "
                          "PATH; install texlive-latex-recommended, texlive-latex-extra and "
                          "latexmk", tool="pdflatex")
    env = dict(os.environ, SOURCE_DATE_EPOCH="0", FORCE_SOURCE_DATE="1")
    with tempfile.TemporaryDirectory(prefix="cas-plugin-tex-") as work:
        source = Path(work) / "report.tex"
        source.write_text(tex, encoding="utf-8")
        runs = 1 if command[0] == "latexmk" else 3  # pdflatex: longtable widths settle
        for _ in range(runs):
            try:
                proc = subprocess.run(command + ["report.tex"], cwd=work, env=env,
                                      stdin=subprocess.DEVNULL, capture_output=True,
                                      timeout=timeout)
            except subprocess.TimeoutExpired:
                raise ReportError(f"{command[0]} took longer than {timeout:.0f} s",
                                  tool=command[0]) from None
            if proc.returncode != 0:
                log = Path(work) / "report.log"
                text = log.read_text(errors="replace") if log.exists() else \
                    proc.stdout.decode(errors="replace")
                errors = [ln for ln in text.splitlines() if ln.startswith("!")][:5]
                raise ReportError(f"{command[0]} failed: {'; '.join(errors) or 'see the log'}",
                                  tool=command[0], detail=text[-3000:])
        return (Path(work) / "report.pdf").read_bytes()


def pandoc_path() -> str | None:
    """The pandoc binary: the one shipped by ``pypandoc-binary``, else ``pandoc`` on PATH.

    Examples
    --------
    >>> os.path.basename(pandoc_path()).startswith("pandoc")
    True
    """
    try:
        import pypandoc

        path = pypandoc.get_pandoc_path()
        if path and os.path.exists(path):
            return path
    except (ImportError, OSError, RuntimeError):
        pass
    return shutil.which("pandoc")


def convert_html(html_text: str, fmt: str, timeout: float = 300.0) -> bytes:
    """Convert a rendered HTML report with pandoc: ``md`` (Markdown, TeX math) or ``docx``.

    Raises
    ------
    ReportError
        pandoc is not available or failed.

    Examples
    --------
    >>> print(convert_html("<h1>T</h1><p><em>x</em> = 1</p>", "md").decode().strip())
    # T
    <BLANKLINE>
    *x* = 1
    """
    pandoc = pandoc_path()
    if pandoc is None:
        raise ReportError("Markdown and Word output need pandoc: pip install pypandoc-binary",
                          tool="pandoc")
    # plain Markdown with TeX math: the layout's div/span wrappers are dropped
    target = {"md": "markdown-raw_html-native_divs-native_spans-fenced_divs-bracketed_spans"
                    "-header_attributes-link_attributes", "docx": "docx"}[fmt]
    with tempfile.TemporaryDirectory(prefix="cas-plugin-pandoc-") as work:
        out = Path(work) / f"report.{fmt}"
        try:
            proc = subprocess.run([pandoc, "-f", "html", "-t", target, "--wrap=none", "-s",
                                   "-o", str(out)], input=html_text.encode("utf-8"),
                                  capture_output=True, timeout=timeout, cwd=work,
                                  env=dict(os.environ, SOURCE_DATE_EPOCH="0"))
        except subprocess.TimeoutExpired:
            raise ReportError(f"pandoc took longer than {timeout:.0f} s", tool="pandoc") from None
        if proc.returncode != 0:
            raise ReportError(f"pandoc failed: {proc.stderr.decode(errors='replace')[:500]}",
                              tool="pandoc")
        return out.read_bytes()


def parse_formats(text: str | Sequence[str] | None) -> tuple[str, ...]:
    """``"html,tex,pdf"`` -> ``("html", "tex", "pdf")``, validated.

    >>> parse_formats("pdf, html")
    ('pdf', 'html')
    """
    if text is None:
        return DEFAULT_FORMATS
    items = text.split(",") if isinstance(text, str) else list(text)
    out = []
    for item in (i.strip().lower().lstrip(".") for i in items):
        if item not in FORMATS:
            raise ModelError("unknown report format", field="--format", value=item,
                             hint=f"choose among {', '.join(FORMATS)}")
        if item not in out:
            out.append(item)
    if not out:
        raise ModelError("no report format given", field="--format", value=text,
                         hint=f"choose among {', '.join(FORMATS)}")
    return tuple(out)


def write_report(view: dict, directory, stem: str, formats: Sequence[str] = DEFAULT_FORMATS,
                 *, pdf_optional: bool = False) -> dict[str, Path]:
    """Render ``view`` in every format and write ``directory/stem.<format>`` atomically.

    Everything is rendered (and the PDF compiled) before the first file is
    replaced, so a failure leaves every previous report intact.

    Parameters
    ----------
    pdf_optional : bool
        Skip the PDF, instead of failing, when no LaTeX engine is on PATH.

    Returns
    -------
    dict
        Format -> path written (a skipped PDF is absent).

    Examples
    --------
    >>> import tempfile
    >>> view = {"title": "T", "subtitle": "s", "abstract": [], "sections": [], "appendix": [],
    ...         "evidence": [], "graph": None, "meta_lines": []}
    >>> out = write_report(view, tempfile.mkdtemp(), "t", ["html", "tex"])
    >>> sorted(out), out["tex"].name
    (['html', 'tex'], 't.tex')
    """
    if not re.match(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$", stem):
        raise ModelError("not a valid report name", field="name", value=stem,
                         hint="letters, digits, '.', '-' and '_'")
    directory = Path(directory)
    formats = parse_formats(formats)
    rendered: dict[str, bytes] = {}
    tex = render(view, "tex") if {"tex", "pdf"} & set(formats) else None
    html_text = render(view, "html") if {"html", "md", "docx"} & set(formats) else None
    for fmt in formats:
        if fmt == "tex":
            rendered[fmt] = tex.encode("utf-8")
        elif fmt == "html":
            rendered[fmt] = html_text.encode("utf-8")
        elif fmt == "pdf":
            if latex_engine() is None and pdf_optional:
                continue
            rendered[fmt] = compile_pdf(tex)
        else:
            rendered[fmt] = convert_html(html_text, fmt)
    directory.mkdir(parents=True, exist_ok=True)
    written = {}
    for fmt, data in rendered.items():
        path = directory / f"{stem}.{fmt}"
        write_atomic(path, data)
        written[fmt] = path
    return written


# --------------------------------------------------------------------------- the main job

def default_task_path() -> Path:
    """The embedded default task of the main job: the planar peg-in-hole.

    Examples
    --------
    >>> default_task_path().name
    'planar-peg-in-hole.yaml'
    """
    tasks = library_dir() / "tasks"
    for name in ("planar-peg-in-hole.yaml", "planar_peg_in_hole.yaml", "peg-in-hole.yaml"):
        if (tasks / name).exists():
            return tasks / name
    found = sorted(tasks.glob("*peg*.yaml")) if tasks.is_dir() else []
    if not found:
        raise ModelError("the default task file is missing", path=tasks,
                         hint="expected library/tasks/planar-peg-in-hole.yaml")
    return found[0]


def default_job(tasks: Sequence = (), paper: bool = False, directory="reports",
                formats: Sequence[str] = DEFAULT_FORMATS, seed: int = 0,
                pdf_optional: bool = True) -> tuple[dict[str, dict[str, Path]], list[str]]:
    """Write the reports of ``tasks`` (task files) and, with ``paper``, the paper reproduction.

    With neither, the main job: the planar peg-in-hole task and the paper.

    Returns
    -------
    written : dict
        Report name -> {format: path}.
    skipped : list of str
        Reports whose PDF was skipped for lack of a LaTeX engine (``pdf_optional``).

    Examples
    --------
    >>> import tempfile
    >>> written, skipped = default_job(paper=True, directory=tempfile.mkdtemp(), formats=["tex"])
    >>> list(written), written["paper"]["tex"].name, skipped
    (['paper'], 'paper.tex', [])
    """
    tasks = list(tasks)
    if not tasks and not paper:
        tasks, paper = [default_task_path()], True
    views = [task_report(t, seed=seed) for t in tasks]
    if paper:
        views.append(paper_report(seed=seed))
    written, skipped = {}, []
    for view in views:
        files = write_report(view, directory, view["stem"], formats, pdf_optional=pdf_optional)
        written[view["stem"]] = files
        if "pdf" in formats and "pdf" not in files:
            skipped.append(view["stem"])
    return written, skipped


# --------------------------------------------------------------------------- the task graph

_NODE_H, _DX, _DY, _CHAR, _ARC = 34, 60, 26, 7.2, 40  # px: node height, gaps, character, arcs
MAX_ARCS = 12  # more pairs not proved distinguishable are left to the matrix


def graph_layout(states: Sequence[str], transitions: Sequence[Sequence[str]]) -> dict:
    """Deterministic layered layout of the task graph (no numpy, no graphviz).

    States are placed in breadth-first layers from the first state (networkx
    ``bfs_layers`` on the undirected graph; states not reached start new
    layers); each layer is a column, its states stacked in task order.

    Returns ``{"nodes": {name: (x, y, width)}, "width": W, "height": H}`` in px,
    ``(x, y)`` being a node's centre.

    Examples
    --------
    >>> g = graph_layout(["a", "b", "c"], [["a", "b"], ["a", "c"]])
    >>> g["nodes"]["b"][0] > g["nodes"]["a"][0], g["nodes"]["b"][1] < g["nodes"]["c"][1]
    (True, True)
    """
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
    widths = {s: max(70.0, _CHAR * len(_short(s)) + 24) for s in states}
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
    return {"nodes": nodes, "width": round(x - _DX / 2, 1), "height": round(height, 1)}


def _short(name: str, limit: int = 30) -> str:
    return name if len(name) <= limit else name[: limit - 1] + "\u2026"


_FILL = {True: "#e3f4df", False: "#f9dede", None: "#f6ecd2"}
_STROKE = {True: "#2d7a1f", False: "#a12a2a", None: "#8a6a10"}
_TIKZ = {True: "green!12", False: "red!12", None: "yellow!15"}


def graph_block(states: Sequence[dict], transitions, confusable) -> dict:
    """The task graph: transitions as arrows, states coloured by identifiability and
    joined by dashed arcs when their pair is not proved distinguishable.

    ``states``: ``{"name", "identifiable"}`` mappings, in task order; ``confusable``:
    the pairs ``(a, b)`` not proved distinguishable.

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
    layout = graph_layout(names, transitions)
    confusable = [tuple(pair) for pair in confusable]
    drawn = confusable if len(confusable) <= MAX_ARCS else []  # beyond, the matrix says it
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
    for a, b in confusable:
        # an arc, so that it does not run through the states between the two
        (x1, y1, _), (x2, y2, _) = nodes[a], nodes[b]
        cx, cy = round((x1 + x2) / 2 + (y1 - y2) * 0.3, 1), round((y1 + y2) / 2 - abs(x2 - x1) * 0.3
                                                            - _NODE_H, 1)
        parts.append(f'<path d="M {x1} {round(y1 - _NODE_H / 2, 1)} Q {cx} {cy} {x2} '
                     f'{round(y2 - _NODE_H / 2, 1)}" fill="none" stroke="#a12a2a" '
                     'stroke-width="2" stroke-dasharray="6 4"><title>'
                     f'{esc(a)} and {esc(b)} cannot be told apart</title></path>')
    for a, b, both in _arrows(transitions):
        x1, y1, x2, y2 = _edge_points(a, b, nodes)
        start = ' marker-start="url(#arrow)"' if both else ""
        arrow = "\u2194" if both else "\u2192"
        parts.append(f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="#333" '
                     f'stroke-width="1.5" marker-end="url(#arrow)"{start}><title>{esc(a)} '
                     f'{arrow} {esc(b)}</title></line>')
    for s in states:
        x, y, w = nodes[s["name"]]
        ok = s.get("identifiable")
        coefficient = s.get("coefficient")
        extra = (f" (coefficients: {_verdict_words(coefficient)})"
                 if coefficient and coefficient != s.get("verdict") else "")
        parts.append(f'<g><title>{esc(s["name"])}: '
                     f'{esc(_verdict_words(s.get("verdict") or "no verdict"))}{esc(extra)}'
                     f'</title><rect x="{round(x - w / 2, 1)}" y="{round(y - _NODE_H / 2, 1)}" '
                     f'width="{w}" height="{_NODE_H}" rx="8" fill="{_FILL[ok]}" '
                     f'stroke="{_STROKE[ok]}" stroke-width="1.5"/><text x="{x}" y="{y + 4.5}" '
                     f'text-anchor="middle">{esc(_short(s["name"]))}</text></g>')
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
                     f"(n{i}) at {pt(x, y)} {{{tex_escape(_short(s['name']))}}};")
    index = {s["name"]: i for i, s in enumerate(states)}
    for a, b in confusable:
        lines.append(f"\\draw[red!70!black, dashed, thick] (n{index[a]}.north) to[bend left=25] "
                     f"(n{index[b]}.north);")
    for a, b, both in _arrows(transitions):
        lines.append(f"\\draw[{'<->' if both else '->'}, >=stealth, thick] (n{index[a]}) -- "
                     f"(n{index[b]});")
    lines.append(r"\end{tikzpicture}")
    return TexSafe("\n".join(lines))


# --------------------------------------------------------------------------- the task report

FULL_PAIR_LIMIT = 10  # with more tested pairs, only failing and transition pairs get derivations

_SYMBOL = {"distinguishable": "D", "indistinguishable": "I", "inconclusive": "?",
           "not_checked": "\u00b7"}


def _contact_text(c) -> str:
    features = ", ".join(f"{k} {v}" for k, v in c.features.items())
    shared = ", ".join(f"{k} = {v}" for k, v in c.shared.items())
    extra = "; ".join(x for x in (features, f"shared {shared}" if shared else "",
                                  f"known {', '.join(c.known)}" if c.known else "",
                                  "fixed " + ", ".join(f"{k} = {v}" for k, v in c.fixed.items())
                                  if c.fixed else "") if x)
    return c.model + (f" ({extra})" if extra else "")


def _state_detail(s) -> str:
    """The data-level detail of a state (Definition 2): solutions or dimension and free
    parameters; the coefficient test's detail is :func:`_coefficient_detail`."""
    e = s.evidence or {}
    if s.status != "ok":
        return s.reason or s.status
    data = e.get("data")
    if data is None:
        return s.reason or "no data-level result"
    if data.get("dimension"):
        free = data.get("free_parameters") or []
        text = f"dimension {data['dimension']}" + (f", free {', '.join(free)}" if free else "")
    elif data.get("solutions") is not None:
        text = _count_words(data["solutions"], "solution")
    else:
        text = ""
    reasons = data.get("reasons") or []
    if s.reason and s.reason not in reasons and s.reason != "; ".join(reasons):
        text += ("; " if text else "") + s.reason
    return text


def _coefficient_detail(s) -> str:
    """The coefficient test's detail of a state (Definition 4)."""
    e = s.evidence or {}
    if s.status != "ok":
        return ""
    free = e.get("coefficient_free_parameters", e.get("free_parameters")) or []
    if e.get("dimension"):
        return f"dimension {e['dimension']}" + (f", free {', '.join(free)}" if free else "")
    if e.get("solutions") is None:
        return ""
    return _count_words(e["solutions"], "solution")


def _value(v):
    return getattr(v, "value", v)


def _state_levels(s) -> dict:
    """The two levels of a state: data verdict (Definition 2), coefficient verdict
    (Definition 4), and the data reasons where they differ."""
    e = s.evidence or {}
    data = e.get("data")
    coefficient = _value(s.coefficient_verdict) or e.get("coefficient_verdict")
    if s.status != "ok":
        verdict = s.status
    elif data is None:
        verdict, coefficient = "not_computed", coefficient or _value(s.verdict)
    else:
        verdict = _value(s.verdict) or s.status
    differs = data is not None and data.get("agrees") is False
    return {"verdict": verdict, "coefficient": coefficient, "differs": differs,
            "reasons": list(data.get("reasons") or []) if differs else []}


def _pair_levels(p) -> dict:
    """The two levels of a pair: data verdict (Definition 1), the coefficient verdict
    (Definition 3, generic and uniform) and the data reasons where they differ."""
    e = p.evidence or {}
    data = e.get("data")
    coefficient = _value(p.coefficient_verdict) or e.get("coefficient_verdict")
    differs = (data.get("agrees") is False) if data is not None else False
    return {"coefficient": coefficient, "uniform": _value(p.uniform_verdict),
            "differs": differs, "computed_data": data is not None,
            "reasons": list(data.get("reasons") or []) if differs else []}


def _matrix_block(analysis) -> dict:
    names = [s.name for s in analysis.states]
    pairs = {}
    for p in analysis.pairs:
        pairs[(p.a, p.b)] = pairs[(p.b, p.a)] = p
    rows, starred = [], False
    for a in names:
        cells = []
        for b in names:
            value = "self" if a == b else analysis.matrix[a][b]
            p = pairs.get((a, b)) if a != b else None
            coefficient = _pair_levels(p)["coefficient"] if p is not None else None
            differs = coefficient is not None and value in _SYMBOL and coefficient != value \
                and value != "not_checked"
            starred = starred or differs
            title = f"{a} / {b}: {value.replace('_', ' ')}"
            if differs:
                title += f" (coefficients: {coefficient.replace('_', ' ')})"
            cells.append({"value": value, "title": title, "differs": differs,
                          "symbol": "\u2014" if a == b else _SYMBOL.get(value, "?")
                          + ("*" if differs else "")})
        rows.append({"name": a, "short": _short(a, 24), "cells": cells})
    legend = ("Sensor data (Definition 1): D distinguishable, I indistinguishable, ? inconclusive, "
              "\u00b7 not tested"
              + (" (only transitions are tested)" if analysis.pairs_scope.value == "adjacent"
                 else "")
              + ("; *: the coefficient test (Definition 3) gives another verdict" if starred
                 else "") + ". States: " + ", ".join(f"{i} {n}" for i, n in
                                                     enumerate(names, 1)) + ".")
    return {"kind": "matrix", "states": names, "rows": rows, "legend": legend}


def _feasibility_block(analysis) -> dict:
    failures = []
    for f in analysis.failures:
        remedies = []
        for r in f.remedies:
            checks = [{"test": c.test, "what": " / ".join(c.states) or ", ".join(c.models),
                       "verdict": c.verdict, "passed": c.passed} for c in r.checks]
            remedies.append({"kind": r.kind.value, "description": r.description,
                             "verified": r.verified, "checks": checks})
        failures.append({"target": f.target, "verdict": f.verdict, "remedies": remedies,
                         "tried": f.tried, "searched": list(f.searched), "notes": list(f.notes)})
    classes = [c for c in analysis.classes if len(c) > 1]
    return {"kind": "feasibility", "verdict": analysis.feasibility.value,
            "reasons": list(analysis.reasons), "classes": classes, "failures": failures}


def _pair_row(p, result, pair: "_Pair | None") -> dict:
    order = nu = certificate = witness = None
    if result is not None:
        order, nu = result.order, result.nu if result.nu is not None else result.nu_generic
        d = result.directions.get("a_to_b", {}).get("generic")
        if d is not None and d.certificate and pair is not None:
            certificate = _m(_set_tex(pair.item_tex(x) for x in d.certificate))
        if result.witness and pair is not None:
            items = sorted(result.witness.items(), key=lambda kv: _natural(kv[0]))
            witness = _m(r",\ ".join(f"{pair.b_tex(k)} = {v.replace('-', '- ')}"
                                     if v.lstrip('-') not in pair.a.parameters else
                                     f"{pair.b_tex(k)} = {'-' if v.startswith('-') else ''}"
                                     f"{_symbol_tex(v.lstrip('-'))}" for k, v in items))
    levels = _pair_levels(p)
    reason = p.reason or ("same model: the identity map is a witness"
                          if (p.evidence or {}).get("identical_models") else None)
    if reason in levels["reasons"]:
        reason = None  # shown with the other reasons below the row
    return {"a": p.a, "b": p.b, "adjacent": p.adjacent, "verdict": p.verdict.value,
            "coefficient": levels["coefficient"], "uniform": levels["uniform"],
            "differs": levels["differs"], "reasons": levels["reasons"],
            "order": order, "nu": nu, "certificate": certificate, "witness": witness,
            "reason": reason}


def _outcome_result(outcome, cls):
    """The result object of a task-verdict outcome (``None`` unless its status is ``ok``)."""
    if outcome.status != "ok":
        return None
    result = getattr(outcome, "result", None)
    if result is None and getattr(outcome, "data", None) is not None:
        result = cls.from_dict(outcome.data)
    return result


def task_report(task, seed: int = 0, *, source=None, pairs: str = "all") -> dict:
    """The view of a task report: graph, states, pairwise matrix, feasibility and remedies,
    with the derivations of every state (and of the pairs) as in the paper's Section 4.

    Parameters
    ----------
    task : str, Path or Task
        A task file or a loaded :class:`cas_plugin.task.spec.Task`.
    seed : int
        Recorded for the evidence (verdicts come from the theorem base, seed 0).
    source : VerdictSource, optional
        Where verdicts come from (default: shipped + user theorem base).
    pairs : {"all", "adjacent"}

    Examples
    --------
    >>> import os, tempfile
    >>> from cas_plugin.task.spec import task_from_mapping
    >>> from cas_plugin.task.verdicts import VerdictSource, open_base
    >>> t = task_from_mapping({"name": "ex1", "dimension": 2, "states": [
    ...     {"name": "vertex-edge", "contacts": [{"model": "paper-A"}]},
    ...     {"name": "edge-vertex", "contacts": [{"model": "paper-B"}]}]})
    >>> src = VerdictSource(open_base(os.path.join(tempfile.mkdtemp(), "u.sqlite")), budget=None)
    >>> view = task_report(t, source=src)
    >>> view["stem"], [s["id"] for s in view["sections"]]
    ('ex1', ['overview', 'states', 'pairs'])
    """
    from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult
    from cas_plugin.task.analysis import analyse_task, pair_given
    from cas_plugin.task.compose import compose_task
    from cas_plugin.task.spec import Task, load_task
    from cas_plugin.task.verdicts import VerdictSource

    if not isinstance(task, Task):
        task = load_task(task)
    source = VerdictSource() if source is None else source
    analysis = analyse_task(task, pairs=pairs, source=source)
    composed = {cs.name: cs for cs in compose_task(task)}
    # one wording whether a verdict was read or computed now, so that reports are deterministic
    origin = lambda computed: ("theorem base (results the base lacked are computed by the engine "
                               "and stored in the user base)")
    b = _Builder()
    names = [s.name for s in analysis.states]

    overview = [_text(task.description or "", " " if task.description else "",
                      f"Dimension {task.dimension}; sensors ", _m(", ".join(
                          _symbol_tex(s) for s in task.sensors)),
                      (f"; held at known values: {', '.join(task.held_sensors)}"
                       if task.held_sensors else ""),
                      (f"; known task parameters: {', '.join(task.known)}" if task.known else ""),
                      f". {len(names)} states, {len(task.transitions)} transitions; "
                      f"{'every pair' if analysis.pairs_scope.value == 'all' else 'the transitions'}"
                      f" tested for distinguishability ({len(analysis.pairs)} "
                      f"pair{'s' if len(analysis.pairs) != 1 else ''})."
                      + (f" Source: {task.source}." if task.source else "")),
                _text("Decisions in this report \u2014 feasibility, the colours of the graph, the "
                      "matrix and the remedies \u2014 follow the data-level tests: what sensor data "
                      "can tell (Definitions 1-2: which parameters fit every sensor path on a "
                      "state's contact manifold, and whether the paths of one state fit another). "
                      "The paper's Taylor-coefficient verdicts (Definitions 3-4) are shown beside "
                      "them, with the reasons where the two levels differ."),
                graph_block([{"name": s.name, "identifiable": s.identifiable,
                              "verdict": s.verdict.value if s.verdict else s.status,
                              "coefficient": _state_levels(s)["coefficient"]}
                             for s in analysis.states], analysis.transitions,
                            [(p.a, p.b) for p in analysis.pairs if not p.distinguishable]),
                _feasibility_block(analysis)]
    overview += [_text("Note: ", n) for n in analysis.notes]
    sections = [{"id": "overview", "title": "Task, graph and feasibility", "blocks": overview}]

    state_blocks = [{"kind": "states", "rows": [
        {"name": s.name, "contacts": [_contact_text(c) for c in s.contacts],
         **_state_levels(s), "detail": _state_detail(s),
         "coefficient_detail": _coefficient_detail(s)}
        for s in analysis.states]}]
    bound_rows = {}
    for s in analysis.states:
        cs = composed[s.name]
        state_blocks.append({"kind": "heading", "title": f"State {s.name}"
                             + (f": {s.title}" if s.title else "")})
        state_blocks.append(_text("Contacts: ", "; ".join(_contact_text(c) for c in s.contacts),
                                  "."))
        state_blocks.append(model_block(b, cs.ident_model, "a", "Model"))
        outcome = source.identifiability(cs.ident_model)
        result = _outcome_result(outcome, IdentifiabilityResult)
        if result is not None:
            state_blocks.append(identifiability_block(b, cs.ident_model, result,
                                                      origin(outcome.computed)))
            bound_rows[s.name] = {"ours": {**result.bounds, "nu": result.nu,
                                           "nu_certificate": result.nu_certificate}}
        else:
            state_blocks.append(_text(f"No identifiability verdict: {outcome.reason}."))
    if bound_rows:
        state_blocks.append(bounds_block("Bounds of the number of equations for identifiability "
                                         "(as Table 1)", _T1_COLUMNS, bound_rows))
    sections.append({"id": "states", "title": "States and their identifiability",
                     "blocks": state_blocks})

    failing = {(p.a, p.b) for p in analysis.pairs if not p.distinguishable}
    full = len(analysis.pairs) <= FULL_PAIR_LIMIT
    pair_rows, pair_blocks, dist_rows = [], [], {}
    for p in analysis.pairs:
        ca, cb = composed[p.a], composed[p.b]
        result = pair = None
        if not (p.evidence or {}).get("identical_models"):
            outcome = source.distinguishability(ca.model, cb.model, pair_given(ca, cb) or None)
            result = _outcome_result(outcome, DistinguishabilityResult)
            if result is not None:
                ma, mb = ((ca.model, cb.model) if result.model_a == ca.model.name or
                          result.model_a != cb.model.name else (cb.model, ca.model))
                pair = _Pair(b, ma, mb, result)
                if full or (p.a, p.b) in failing or p.adjacent:
                    pair_blocks.append({"kind": "heading", "title": f"States {p.a} and {p.b}"})
                    pair_blocks.append(distinguishability_block(b, ma, mb, result,
                                                                origin(outcome.computed)))
                dist_rows[f"{p.a} / {p.b}"] = {"ours": {**result.bounds, "nu": result.nu,
                                                         "nu_certificate": result.nu_certificate}}
        pair_rows.append(_pair_row(p, result, pair))
    pair_section = [_matrix_block(analysis), {"kind": "pairs", "rows": pair_rows}]
    if not full:
        pair_section.append(_text("Derivations follow for the pairs joined by a transition and "
                                  "for every pair not proved distinguishable."))
    pair_section += pair_blocks
    if dist_rows:
        pair_section.append(bounds_block("Bounds of the number of equations for "
                                         "distinguishability (as Table 2)", _T2_COLUMNS,
                                         dist_rows))
    sections.append({"id": "pairs", "title": "Distinguishability of the states",
                     "blocks": pair_section})
    abstract = [_text(f"Design report for the task {task.name}: can a contact-state estimator "
                      "work with these contact models and sensors? Each state's model is tested "
                      "for identifiability and the states for distinguishability at two levels: "
                      "from sensor data (the paper's Definitions 2 and 1), which decides, and "
                      "from Taylor coefficients (Definitions 4 and 3); numbers in parentheses "
                      "are equation numbers of this report.")]
    title = task.title or f"Task {task.name}"
    view = _finish(b, title, abstract, sections, seed, graph=True, kind="task", stem=task.name)
    view["meta_lines"].append("Verdicts: the shipped theorem base, then the user base; a result "
                              "missing from both is computed by the engine (same seed, same "
                              "result) and stored in the user base.")
    return view
