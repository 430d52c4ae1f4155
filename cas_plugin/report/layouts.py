"""The Jinja2 environments of the LaTeX and HTML layouts, and :func:`render`.

The templates ship in ``cas_plugin/report/templates`` (:data:`TEMPLATE_DIR`):
one LaTeX and one HTML layout sharing a partial per concept.  The LaTeX
environment escapes any plain string it prints; HTML is autoescaped.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from cas_plugin.errors import ModelError
from cas_plugin.report.escape import TexSafe, tex_escape, verdict_words
from cas_plugin.report.mathml import mathml
from cas_plugin.report.notation import Display, Math
from cas_plugin.report.texlite import html_math

__all__ = [
    "FORMATS",
    "TEMPLATE_DIR",
    "html_environment",
    "latex_environment",
    "render",
]


FORMATS = ("html", "tex", "pdf", "md", "docx")
TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"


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
    env.filters["verdict"] = verdict_words
    env.globals["math"] = lambda m: TexSafe(m.tex) if m is not None else TexSafe("--")
    env.globals["ref"] = lambda n: TexSafe(f"({int(n)})")
    env.globals["digest"] = False  # the derivation partial sets it: displays left to the HTML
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
    env.filters["verdict"] = verdict_words

    @jinja2.pass_context
    def math(ctx, obj):
        # inside a derivation partial (``lite`` set) math is light HTML text, MathML elsewhere
        return html_math(obj) if ctx.get("lite") else mathml(obj)

    env.globals["math"] = math
    env.globals["ref"] = _html_ref
    env.globals.update({k: Math(v) for k, v in (("p", "p"), ("q", "q"), ("phat", r"\hat{p}"),
                                                 ("nu", r"\nu"), ("zero", "s_0"))})
    return env


def _html_ref(number) -> str:
    import markupsafe

    n = int(number)
    return markupsafe.Markup(f'<a href="#eq-{n}">({n})</a>')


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
