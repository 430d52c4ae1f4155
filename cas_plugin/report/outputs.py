"""Report files: PDF by LaTeX, Markdown and Word by pandoc, atomic writes.

Outputs are deterministic and written atomically (temporary file in the target
folder, then ``os.replace``), so a failed render leaves the old report intact.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Sequence

from cas_plugin.errors import ModelError
from cas_plugin.paths import write_atomic
from cas_plugin.report.errors import ReportError
from cas_plugin.report.layouts import FORMATS, render

__all__ = [
    "DEFAULT_FORMATS",
    "compile_pdf",
    "convert_html",
    "latex_engine",
    "pandoc_path",
    "parse_formats",
    "write_report",
]


DEFAULT_FORMATS = ("html", "tex", "pdf")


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
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ModelError("the output folder is a file, not a folder", path=directory,
                         field="-o", hint="give a folder (it is created when missing)") from None
    except OSError as exc:
        raise ModelError(f"cannot create the output folder: {exc.strerror or exc}",
                         path=directory, field="-o",
                         hint="give a folder you can write to") from None
    written = {}
    for fmt, data in rendered.items():
        path = directory / f"{stem}.{fmt}"
        write_atomic(path, data)
        written[fmt] = path
    return written
