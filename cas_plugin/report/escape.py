"""Escaping of text for LaTeX, and verdicts in words.

Every string that reaches LaTeX passes :func:`tex_escape` (the ``tex`` template
filter); a :class:`TexSafe` string is already valid LaTeX and passes unchanged.
"""

from __future__ import annotations

__all__ = [
    "TexSafe",
    "tex_escape",
    "verdict_words",
]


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


def verdict_words(value) -> str:
    """``globally_identifiable`` -> ``globally identifiable``."""
    return "--" if value is None else str(getattr(value, "value", value)).replace("_", " ")
