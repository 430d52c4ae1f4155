"""Generated LaTeX math as light HTML text (``<sub>``, ``<sup>``, Unicode) for compact reports.

The derivations of a task report hold thousands of small expressions; as
MathML each costs about half a kilobyte.  :func:`texlite` writes the report's
own math vocabulary (subscripts, Greek letters, ``\\frac``, ``\\hat`` ...) as
plain HTML text a tenth of the size, and :func:`html_math` falls back to MathML
for anything outside that vocabulary.  Every text piece is HTML-escaped.
"""

from __future__ import annotations

import html
from functools import lru_cache

from cas_plugin.report.notation import Display

__all__ = [
    "LiteError",
    "html_math",
    "texlite",
]


class LiteError(ValueError):
    """A TeX construct the light writer does not know (MathML is used instead)."""


_GREEK = {name: chr(code) for name, code in (
    ("alpha", 0x3B1), ("beta", 0x3B2), ("gamma", 0x3B3), ("delta", 0x3B4), ("epsilon", 0x3B5),
    ("zeta", 0x3B6), ("eta", 0x3B7), ("theta", 0x3B8), ("iota", 0x3B9), ("kappa", 0x3BA),
    ("lambda", 0x3BB), ("mu", 0x3BC), ("nu", 0x3BD), ("xi", 0x3BE), ("pi", 0x3C0),
    ("rho", 0x3C1), ("sigma", 0x3C3), ("tau", 0x3C4), ("phi", 0x3C6), ("chi", 0x3C7),
    ("psi", 0x3C8), ("omega", 0x3C9), ("Gamma", 0x393), ("Delta", 0x394), ("Theta", 0x398),
    ("Phi", 0x3A6), ("Psi", 0x3A8), ("Omega", 0x3A9), ("Sigma", 0x3A3), ("Lambda", 0x39B))}
_SYMBOLS = {"dots": "\u2026", "ldots": "\u2026", "cdots": "\u22ef", "vdots": "\u22ee",
            "cdot": "\u00b7", "times": "\u00d7", "mapsto": " \u21a6 ", "to": " \u2192 ",
            "leq": " \u2264 ", "geq": " \u2265 ", "neq": " \u2260 ", "le": " \u2264 ",
            "ge": " \u2265 ", "pm": "\u00b1", "infty": "\u221e", "colon": ":", "quad": "\u2003",
            "qquad": "\u2003\u2003", "max": "max", "min": "min", "in": " \u2208 "}
_FUNCTIONS = ("sin", "cos", "tan", "exp", "log")
_ACCENTS = {"hat": "\u0302", "bar": "\u0304", "tilde": "\u0303", "dot": "\u0307"}
_TEXT = ("text", "mathrm", "operatorname", "mathit", "textrm")
_SPACES = {",": "\u2009", ";": " ", ":": " ", " ": " ", "!": "", "{": "{", "}": "}",
           "_": "_", "%": "%", "&": "&", "#": "#", "$": "$"}


class _Reader:
    def __init__(self, tex: str):
        self.tex, self.i = tex, 0

    def more(self) -> bool:
        return self.i < len(self.tex)

    def peek(self) -> str:
        return self.tex[self.i] if self.more() else ""

    def command(self) -> str:
        j = self.i + 1
        if j < len(self.tex) and not self.tex[j].isalpha():
            self.i = j + 1
            return self.tex[j]
        while j < len(self.tex) and self.tex[j].isalpha():
            j += 1
        name, self.i = self.tex[self.i + 1:j], j
        return name

    def skip_spaces(self) -> None:
        while self.peek() == " ":
            self.i += 1

    def raw_group(self) -> str:
        """The raw text of the next ``{...}`` group (or the next character)."""
        self.skip_spaces()
        if self.peek() != "{":
            if not self.more():
                raise LiteError("missing argument")
            if self.peek() == "\\":
                start = self.i
                self.command()
                return self.tex[start:self.i]
            self.i += 1
            return self.tex[self.i - 1]
        depth, start = 0, self.i
        while self.more():
            ch = self.tex[self.i]
            if ch == "\\":
                self.i += 2
                continue
            depth += ch == "{"
            depth -= ch == "}"
            self.i += 1
            if depth == 0:
                return self.tex[start + 1:self.i - 1]
        raise LiteError("unbalanced braces")


def _atom(text: str) -> bool:
    return len(text) <= 1 or text.replace(".", "").isalnum()


def _convert(tex: str) -> str:
    r = _Reader(tex)
    out = []
    while r.more():
        ch = r.peek()
        if ch == "\\":
            name = r.command()
            if name == "":  # a trailing backslash (the glue "\\ " cut at a line end)
                out.append(" ")
            elif name in _GREEK:
                out.append(_GREEK[name])
            elif name in _SYMBOLS:
                out.append(_SYMBOLS[name])
            elif name in _SPACES:
                out.append(html.escape(_SPACES[name]))
            elif name in _FUNCTIONS:
                out.append(name + " ")
            elif name in ("left", "right", "big", "Big", "bigl", "bigr"):
                r.skip_spaces()
                if r.peek() == ".":
                    r.i += 1
            elif name in _ACCENTS:
                inner = _convert(r.raw_group())
                if "<" in inner or "&" in inner:
                    raise LiteError("accent on a compound")
                out.append(inner[:1] + _ACCENTS[name] + inner[1:])
            elif name in _TEXT:
                group = r.raw_group()
                if "\\" in group:
                    raise LiteError("command in text")
                out.append(html.escape(group))
            elif name == "frac":
                num, den = _convert(r.raw_group()), _convert(r.raw_group())
                num = num if _atom(num) else f"({num})"
                den = den if _atom(den) else f"({den})"
                out.append(f"{num}/{den}")
            else:
                raise LiteError(f"unknown command \\{name}")
        elif ch in "_^":
            r.i += 1
            tag = "sub" if ch == "_" else "sup"
            out.append(f"<{tag}>{_convert(r.raw_group())}</{tag}>")
        elif ch == "{":
            out.append(_convert(r.raw_group()))
        elif ch == "}" or ch == "&":
            raise LiteError(f"stray {ch}")
        elif ch == "-":
            r.i += 1
            out.append("\u2212")
        elif ch == " ":
            r.i += 1
            if out and not out[-1].endswith(" "):
                out.append(" ")
        else:
            r.i += 1
            out.append(html.escape(ch))
    return "".join(out)


@lru_cache(maxsize=16384)
def texlite(tex: str) -> str:
    """``tex`` (the reports' generated math) as light HTML; :class:`LiteError` if unknown.

    Examples
    --------
    >>> print(texlite(r"\\hat{p}_{1} = \\frac{1}{2} \\cos{\\left(\\theta_{0} \\right)}"))
    p̂<sub>1</sub> = 1/2 cos (θ<sub>0</sub> )
    >>> try:
    ...     texlite(r"\\begin{array}")
    ... except LiteError as exc:
    ...     print(exc)
    unknown command \\begin
    """
    return _convert(tex)


def html_math(obj) -> str:
    """A :class:`Math` or :class:`Display` as light HTML (MathML where the writer cannot).

    Examples
    --------
    >>> from cas_plugin.report.notation import Math, Row
    >>> print(html_math(Math("a_{1} < b")))
    <span class="tl">a<sub>1</sub> &lt; b</span>
    >>> print(html_math(Display((Row("x", ("1",)),), 3)))
    <table class="eqs"><tr><td class="lhs"><span class="tl">x</span></td><td class="rhs"><span class="tl">= 1</span></td></tr></table>
    """
    import markupsafe

    from cas_plugin.report.mathml import mathml

    if obj is None:
        return markupsafe.Markup("\u2014")
    try:
        if not isinstance(obj, Display):
            return markupsafe.Markup(f'<span class="tl">{texlite(obj.tex)}</span>')
        rows = []
        for r in obj.rows:
            cells = [(r.lhs, f"{r.rel} {r.lines[0]}".strip())]
            cells += [("", f"\\quad {line}") for line in r.lines[1:]]
            for left, right in cells:
                lhs = f'<span class="tl">{texlite(left)}</span>' if left else ""
                rows.append(f'<tr><td class="lhs">{lhs}</td>'
                            f'<td class="rhs"><span class="tl">{texlite(right)}</span></td></tr>')
        return markupsafe.Markup('<table class="eqs">' + "".join(rows) + "</table>")
    except LiteError:
        return mathml(obj)
