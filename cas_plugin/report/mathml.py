"""LaTeX to MathML for the HTML reports: a tokenizer in front of latex2mathml.

:func:`mathml` converts a :class:`~cas_plugin.report.notation.Math` or a
:class:`~cas_plugin.report.notation.Display`; the TeX is split into top-level
tokens, each converted once (cached), which is equivalent to converting the
whole string and an order of magnitude faster.
"""

from __future__ import annotations

import html
from functools import lru_cache

from cas_plugin.report.errors import ReportError
from cas_plugin.report.notation import Display

__all__ = [
    "mathml",
]


def mathml(obj) -> str:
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
