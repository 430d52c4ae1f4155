"""Design reports: LaTeX compiles, PDF text, HTML in headless Chromium, escaping, atomic writes.

The external tools (pdflatex/latexmk, pdftotext, chromium, pandoc) are installed by CI
(.ci/run); when one is missing the test fails saying which, it is never skipped.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
import zipfile
import zlib
from pathlib import Path

import pytest

from cas_plugin import report as R
from cas_plugin.paths import library_dir
from cas_plugin.report import jobs, outputs
from cas_plugin.report import task as report_task
from cas_plugin.report.builder import finish_view, model_notation
from cas_plugin.report.notation import tex_width

HOSTILE_TITLE = "</h1><script>alert(1)</script>"
HOSTILE_TEXT = r"50% \input{/etc/passwd} & $x$ #1 ~ ^ _ {} | \\"


def require(tool: str, package: str) -> str:
    path = shutil.which(tool)
    if path is None:
        pytest.fail(f"{tool} is not on PATH: install the Debian package {package} "
                    "(.ci/run does)")
    return path


# --------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="module")
def paper_view():
    return R.paper_report()


@pytest.fixture(scope="module")
def paper_files(paper_view, tmp_path_factory):
    """The paper report in every format, written once for the module."""
    require("pdflatex", "texlive-latex-recommended")
    out = tmp_path_factory.mktemp("paper")
    files = R.write_report(paper_view, out, "paper", R.FORMATS)
    return files


@pytest.fixture(scope="module")
def hostile_view():
    """A report whose model carries hostile title and description strings."""
    from cas_plugin.model.contact_model import model_from_mapping

    model = model_from_mapping({
        "name": "hostile", "title": HOSTILE_TITLE, "description": HOSTILE_TEXT,
        "source": "%\\end{document}", "sensors": ["theta", "x"], "angles": ["theta"],
        "parameters": ["p1", "p2"], "equations": ["p1*cos(theta) + x - p2"]})
    b = R.ViewBuilder()
    block = R.model_block(b, model, "a", HOSTILE_TITLE)
    return finish_view(b, HOSTILE_TITLE, [R.prose(HOSTILE_TEXT)],
                     [{"id": "s", "title": HOSTILE_TEXT, "blocks": [block]}], 0,
                     stem="hostile")


def chromium(html_path: Path, tmp: Path, screenshot: Path) -> list[dict]:
    """Render a page headless; return the URL requests the *page* made (from the net log).

    The host resolver maps every name to nothing, so no request can leave the machine
    (Chromium's own background requests included).
    """
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail("chromium is not on PATH: install the Debian package chromium (.ci/run does)")
    netlog = tmp / "net.json"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run",
           f"--user-data-dir={tmp / 'profile'}", "--host-resolver-rules=MAP * ~NOTFOUND",
           "--window-size=1200,1600", f"--screenshot={screenshot}", f"--log-net-log={netlog}",
           html_path.resolve().as_uri()]
    proc = subprocess.run(cmd, capture_output=True, timeout=180, stdin=subprocess.DEVNULL)
    assert screenshot.exists(), f"chromium wrote no screenshot: {proc.stderr[-2000:]!r}"
    log = json.loads(netlog.read_text())
    types = {v: k for k, v in log["constants"]["logEventTypes"].items()}
    page = []
    for event in log["events"]:
        params = event.get("params") or {}
        if types.get(event["type"]) == "URL_REQUEST_START_JOB" and "url" in params:
            # requests of the page carry its (file) origin; the browser's own carry none
            if "file://" in str(params.get("network_isolation_key", "")) or \
                    params.get("initiator") not in (None, "not an origin"):
                page.append(params)
    return page


def png_ink(path: Path) -> float:
    """Fraction of pixels that are not (near) white, decoding the PNG without Pillow."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8: pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", chunk[:10])
            assert depth == 8 and color in (2, 6), "expected 8-bit RGB(A)"
            bpp = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * bpp
    prev = bytearray(stride)
    ink = total = 0
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        prev = line
        if y % 4 == 0:  # every fourth row is plenty
            for x in range(0, stride, bpp * 2):
                total += 1
                if min(line[x:x + 3]) < 200:
                    ink += 1
    return ink / max(total, 1)


def pdftotext(pdf: Path) -> str:
    exe = require("pdftotext", "poppler-utils")
    return subprocess.run([exe, "-layout", str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout


def compile_ok(tex: str) -> bytes:
    require("pdflatex", "texlive-latex-recommended")
    return R.compile_pdf(tex)


# --------------------------------------------------------------------------- escaping and environments

def test_tex_escape_every_special_character():
    out = R.tex_escape(r"\{}$&#^_~%<>|" + '"')
    assert out == (r"\textbackslash{}\{\}\$\&\#\textasciicircum{}\_\textasciitilde{}\%"
                   r"\textless{}\textgreater{}\textbar{}''")
    assert R.tex_escape("Ω emoji \U0001f600") == "? emoji ?"  # pdflatex-safe


def test_latex_environment_escapes_plain_strings_and_keeps_math():
    env = R.latex_environment()
    text = env.from_string("((( s ))) $((( math(m) )))$ ((( s|tex )))").render(
        s=HOSTILE_TEXT, m=R.Math(R.TexSafe(r"\hat{p}_{1}")))
    assert r"\input" not in text.replace(r"\textbackslash{}input", "")
    assert text.count(r"50\% \textbackslash{}input\{/etc/passwd\}") == 2  # no double escaping
    assert r"$\hat{p}_{1}$" in text


def test_environments_are_strict():
    import jinja2

    with pytest.raises(jinja2.UndefinedError):
        R.latex_environment().from_string("((( missing.attr )))").render()
    with pytest.raises(jinja2.UndefinedError):
        R.html_environment().from_string("{{ missing.attr }}").render()
    assert R.html_environment().from_string("{{ t }}").render(t=HOSTILE_TITLE) == \
        "&lt;/h1&gt;&lt;script&gt;alert(1)&lt;/script&gt;"


# --------------------------------------------------------------------------- typesetting (paper eqs. 14-15)

def test_coefficients_of_model_b_match_paper_eq15(paper_model):
    b = R.ViewBuilder()
    listing = b.listing(paper_model("B"), "b")
    n = model_notation(paper_model("B"))
    # eq. (15): b2 = q2 cos(theta0) + q1 sin(theta0), b3 = -q1 cos(theta0) + q2 sin(theta0)
    assert n.inline(listing.terms["b2"]) == r"q_{2} \cos {\theta_{0}} + q_{1} \sin {\theta_{0}}"
    assert n.inline(listing.terms["b3"]) == r"- q_{1} \cos {\theta_{0}} + q_{2} \sin {\theta_{0}}"
    # b7 = b8 = b9 = 0; b5 = -b3 and b6 = b2 (eq. 15 lists them; they repeat up to sign)
    assert listing.zeros == ["b7", "b8", "b9"]
    assert listing.duplicates == [("b5", -1, "b3"), ("b6", 1, "b2")]
    # eq. (14): a5 ... a9 = 0 for model A
    assert b.listing(paper_model("A"), "a").zeros == ["a5", "a6", "a7", "a8", "a9"]


def test_long_expressions_are_broken_into_lines(paper_model):
    b = R.ViewBuilder()
    listing = b.listing(paper_model("C"), "a")
    lines = R.typeset(listing.terms["a0"], model_notation(paper_model("C")))
    assert len(lines) >= 5
    assert all(tex_width(line) <= R.LINE_BUDGET + 40 for line in lines)
    # the first-order coefficient in x is K1 of eq. (20)
    assert model_notation(paper_model("C")).inline(listing.terms["a1"]) == \
        "p_{1} p_{4} p_{5} + p_{2} p_{6}"


def test_engine_strings_go_through_the_whitelist_parser():
    n = R.Notation().sensors(["x"], []).parameters(["p1"])
    assert n.inline(n.parse("p1^2*x - 3/2")) == r"- \frac{3}{2} + p_{1}^{2} x_{0}"
    from cas_plugin.errors import ExpressionError

    with pytest.raises(ExpressionError):
        n.parse("__import__('os').system('true')")


# --------------------------------------------------------------------------- the paper report

def test_paper_report_is_deterministic(paper_view):
    again = R.paper_report()
    assert R.render(paper_view, "tex") == R.render(again, "tex")
    assert R.render(paper_view, "html") == R.render(again, "html")


def test_paper_pdf_has_tables_1_and_2(paper_files):
    text = pdftotext(paper_files["pdf"])
    rows = {line.split()[1]: line.split()[2:] for line in text.splitlines()
            if re.match(r"^\s*Example [1-4]\s+\d", line)}
    # Table 1: Example 3 beta 3, nu_min 10, nu*_max 33, nu_max 927; Example 2 nu_max 11
    assert rows["3"][:4] == ["3", "10", "33", "927"], rows
    assert rows["2"][:4] == ["1", "5", "6", "11"], rows
    # Table 2: Example 4 beta 2, nu_min 3, nu_max 9, nu 5; Example 1 nu 8
    assert rows["4"][:4] == ["2", "3", "9", "5"], rows
    assert rows["1"][:4] == ["1", "2", "11", "8"], rows
    assert "paper 10" in text  # our nu for Example 3 differs and the paper's value is beside it
    for phrase in ("Example 1", "Example 4", "Appendix B. Evidence", "witness"):
        assert phrase in text


def test_paper_html_renders_offline_in_chromium(paper_files, tmp_path):
    html_text = paper_files["html"].read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html_text, re.I)
    assert "<script" not in html_text.lower()
    requests = chromium(paper_files["html"], tmp_path, tmp_path / "shot.png")
    assert requests == []
    assert png_ink(tmp_path / "shot.png") > 0.01


def test_network_check_detects_a_request(tmp_path):
    """Control: the net-log check sees a page that asks for a remote resource."""
    page = tmp_path / "control.html"
    page.write_text('<html><body><h1>control page</h1>'
                    '<img src="http://127.0.0.1:9/x.png"></body></html>')
    requests = chromium(page, tmp_path, tmp_path / "control.png")
    assert {r["url"] for r in requests} == {"http://127.0.0.1:9/x.png"}
    assert png_ink(tmp_path / "control.png") > 0.0005


def test_paper_html_mathml_holds_the_derivations(paper_files):
    html_text = paper_files["html"].read_text(encoding="utf-8")
    annotations = re.findall(r'<annotation encoding="application/x-tex">(.*?)</annotation>',
                             html_text)
    assert len(annotations) > 200
    joined = "\n".join(annotations)
    # b2 of eq. (15), the system (25) rows and the witness (27) q4 = -p3
    assert r"= q_{2} \cos {\theta_{0}} + q_{1} \sin {\theta_{0}}" in joined
    assert r"= - q_{4} \qquad (a_{3} = b_{3})" in joined
    assert "= -p_{3}" in joined
    assert html_text.count("<math ") == len(annotations)


def test_markdown_and_word_come_from_pandoc(paper_files):
    md = paper_files["md"].read_text(encoding="utf-8")
    assert "Table 1" in md and r"q_{2} \cos {\theta_{0}}" in md and "<div" not in md
    with zipfile.ZipFile(paper_files["docx"]) as docx:
        document = docx.read("word/document.xml").decode("utf-8")
    assert "<m:oMath" in document and "Table 2" in document


# --------------------------------------------------------------------------- escaping in both formats

def test_hostile_strings_are_escaped_in_html(hostile_view):
    html_text = R.render(hostile_view, "html")
    assert "<script>" not in html_text
    assert "&lt;/h1&gt;&lt;script&gt;alert(1)&lt;/script&gt;" in html_text
    assert r"50% \input{/etc/passwd}" in html_text


def test_hostile_strings_are_escaped_in_latex(hostile_view):
    tex = R.render(hostile_view, "tex")
    assert r"\input{/etc/passwd}" not in tex
    pdf_text = subprocess.run([require("pdftotext", "poppler-utils"), "-", "-"],
                              input=compile_ok(tex), capture_output=True, check=True).stdout
    text = pdf_text.decode("utf-8", "replace")
    assert "50% \\input{/etc/passwd}" in text
    assert "</h1><script>alert(1)</script>" in text.replace("\n", "")


# --------------------------------------------------------------------------- atomic writes

def test_a_failed_render_leaves_the_old_report_intact(hostile_view, tmp_path):
    written = R.write_report(hostile_view, tmp_path, "r", ["html", "tex"])
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    broken = dict(hostile_view, sections=[{"id": "x", "title": "t",
                                           "blocks": [{"kind": "model"}]}])
    import jinja2

    with pytest.raises(jinja2.UndefinedError):
        R.write_report(broken, tmp_path, "r", ["html", "tex"])
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert set(written) == {"html", "tex"}


def test_a_failed_pdf_leaves_every_format_intact(hostile_view, tmp_path):
    require("pdflatex", "texlive-latex-recommended")
    R.write_report(hostile_view, tmp_path, "r", ["html", "tex"])
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    bad = dict(hostile_view, abstract=[{"kind": "paragraph",
                                        "parts": [{"math": R.Math(R.TexSafe(r"\nosuchmacro"))}]}])
    with pytest.raises(R.ReportError, match="Undefined control sequence"):
        R.write_report(bad, tmp_path, "r", ["html", "tex", "pdf"])
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_missing_tools_are_named(monkeypatch, hostile_view):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(R.ReportError, match="pdflatex"):
        R.compile_pdf("x")
    monkeypatch.setattr(outputs, "pandoc_path", lambda: None)
    with pytest.raises(R.ReportError, match="pandoc"):
        R.convert_html("<p>x</p>", "docx")


def test_pdf_is_reproducible(hostile_view):
    tex = R.render(hostile_view, "tex")
    assert compile_ok(tex) == compile_ok(tex)


# --------------------------------------------------------------------------- command line

def test_cli_paper_report(cli, tmp_path):
    r = cli("report", "--paper", "-o", tmp_path, "--format", "html,tex", "--json")
    assert r.returncode == 0, r.stderr
    assert set(r.json()["paper"]) == {"html", "tex"}
    assert (tmp_path / "paper.tex").read_text().startswith("\\documentclass")


def test_cli_rejects_a_bad_format(cli, tmp_path):
    r = cli("report", "--paper", "-o", tmp_path, "--format", "html,ps")
    assert r.returncode == 2
    assert "--format" in r.stderr and "'ps'" in r.stderr
    assert not list(tmp_path.iterdir())


# --------------------------------------------------------------------------- task reports

HOSTILE_TASK = {
    "name": "hostile-task", "title": HOSTILE_TITLE, "description": HOSTILE_TEXT,
    "source": "%\\end{document}", "dimension": 2,
    "states": [
        {"name": "vertex-edge", "title": "</td></tr></table>",
        "contacts": [{"model": "paper-A", "features": {"vertex": "peg.v1 & <b>",
                                                      "edge": "hole.left 100%"}}]},
        {"name": "edge-vertex", "contacts": [{"model": "paper-B"}]}],
    "transitions": [["vertex-edge", "edge-vertex"]]}


@pytest.fixture(scope="module")
def user_base(tmp_path_factory):
    """A private user theorem base, so the tests never write to the real one."""
    path = tmp_path_factory.mktemp("base") / "user.sqlite"
    old = os.environ.get("CAS_PLUGIN_USER_BASE")
    os.environ["CAS_PLUGIN_USER_BASE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("CAS_PLUGIN_USER_BASE", None)
    else:
        os.environ["CAS_PLUGIN_USER_BASE"] = old


@pytest.fixture(scope="module")
def hostile_task_files(user_base, tmp_path_factory):
    import yaml

    require("pdflatex", "texlive-latex-recommended")
    out = tmp_path_factory.mktemp("hostile-task")
    path = out / "task.yaml"
    path.write_text(yaml.safe_dump(HOSTILE_TASK), encoding="utf-8")
    view = R.task_report(path)
    return view, R.write_report(view, out, view["stem"], ["html", "tex", "pdf"])


@pytest.fixture(scope="module")
def fig3_view(user_base, repo_root):
    return R.task_report(repo_root / "library" / "tasks" / "fig3-vertex-two-faces.yaml")


def test_task_report_escapes_hostile_strings(hostile_task_files):
    view, files = hostile_task_files
    html_text = files["html"].read_text(encoding="utf-8")
    assert "<script>" not in html_text and "<b>" not in html_text
    assert "&lt;/td&gt;&lt;/tr&gt;&lt;/table&gt;" in html_text  # the state title, escaped
    assert "&lt;/h1&gt;&lt;script&gt;alert(1)&lt;/script&gt;" in html_text
    tex = files["tex"].read_text(encoding="utf-8")
    assert r"\input{/etc/passwd}" not in tex and r"\end{document}" in tex  # only the real one
    assert tex.count(r"\end{document}") == 1
    text = pdftotext(files["pdf"])
    assert "50% \\input{/etc/passwd}" in text and "hole.left 100%" in text


def test_task_report_shows_the_paper_example_1_verdicts(hostile_task_files):
    view, files = hostile_task_files
    text = pdftotext(files["pdf"])
    # states A and B are each globally identifiable and distinguishable (paper Ex. 1, 2)
    assert re.search(r"Feasibility:\s+feasible", text)
    assert "globally identifiable" in text and "distinguishable" in text
    html_text = files["html"].read_text(encoding="utf-8")
    assert "<svg" in html_text and html_text.count("<rect") == 2  # one node per state


def test_fig3_task_report_gives_the_remedy_of_eq28(fig3_view, tmp_path):
    tex = R.render(fig3_view, "tex")
    html_text = R.render(fig3_view, "html")
    for text in (tex, html_text):
        assert "infeasible" in text and "indistinguishable" in text
        assert "known" in text and "verified" in text
    # the witness of eq. (27) is derived in the report: q4 = -p3
    assert "q_{4} &= -p_{3}" in tex
    svg = re.search(r"<svg.*?</svg>", html_text, re.S).group(0)
    assert svg.count("<rect") == 2 and "stroke-dasharray" in svg  # the confusable pair
    pdf = compile_ok(tex)
    assert pdf.startswith(b"%PDF")


def test_task_html_renders_in_chromium(hostile_task_files, tmp_path):
    view, files = hostile_task_files
    requests = chromium(files["html"], tmp_path, tmp_path / "task.png")
    assert requests == []
    assert png_ink(tmp_path / "task.png") > 0.01


def test_task_report_is_deterministic_from_the_base(hostile_task_files):
    """The first run computed the verdicts; the second reads them back: same report."""
    view, files = hostile_task_files
    again = R.task_report(Path(files["tex"]).parent / "task.yaml")
    assert R.render(again, "tex") == files["tex"].read_text(encoding="utf-8")
    assert R.render(again, "html") == files["html"].read_text(encoding="utf-8")


def test_main_job_without_arguments(monkeypatch, tmp_path, hostile_task_files):
    """``cas-plugin report`` alone: the default task and the paper, into ./reports."""
    from cas_plugin.cli import main

    assert R.default_task_path() == library_dir() / "tasks" / "planar-peg-in-hole.yaml"
    # the planar task's cold analysis takes minutes without a shipped base: the wiring is
    # exercised with the small two-state task instead
    small = Path(hostile_task_files[1]["tex"]).parent / "task.yaml"
    monkeypatch.setattr(jobs, "default_task_path", lambda: small)
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--format", "html,tex", "--json"]) == 0
    names = sorted(p.name for p in (tmp_path / "reports").iterdir())
    assert names == ["hostile-task.html", "hostile-task.tex", "paper.html", "paper.tex"]


def test_cli_rejects_a_bad_task_file(cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    r = cli("report", bad, "-o", tmp_path / "out")
    assert r.returncode == 2
    assert str(bad) in r.stderr and "dimension" in r.stderr
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- the data level beside the coefficients

def _visible(page: str) -> str:
    """The visible text of an HTML page (MathML annotations and tags removed)."""
    import html as _html

    page = re.sub(r"<annotation.*?</annotation>", "", page, flags=re.S)
    return re.sub(r"\s+", " ", _html.unescape(re.sub(r"<[^>]+>", " ", page)))


def _one_block_view(b, blocks, title="data level"):
    return finish_view(b, title, [], [{"id": "s", "title": title, "blocks": blocks}], 0,
                       stem="data")


@pytest.fixture(scope="module")
def model_a_ident(paper_model):
    from cas_plugin import identify

    return identify(paper_model("A"))


def test_model_a_shows_both_levels(paper_model, model_a_ident):
    """Model A: globally identifiable from its coefficients (Example 2), but F and -F have the
    same zero set, so sensor data leave 2 solutions (p1, p2, p5 -> -p1, -p2, -p5)."""
    b = R.ViewBuilder()
    block = R.identifiability_block(b, paper_model("A"), model_a_ident)
    assert block["verdict"] == "globally_identifiable" and block["solutions"] == 1
    data = block["data"]
    assert data["verdict"] == "locally_identifiable" and data["solutions"] == 2
    assert data["dimension"] == 0 and data["manifold_dimension"] == 2 and data["observed"] == 4
    assert data["agrees"] is False and any("same zero set" in r for r in data["reasons"])
    verdicts = {p["math"].tex: (p["verdict"], p["coefficient"]) for p in data["parameters"]}
    assert verdicts["p_{1}"] == ("locally_identifiable", "globally_identifiable")
    assert verdicts["p_{3}"] == ("globally_identifiable", "globally_identifiable")
    normal = next(q for q in data["quantities"] if q["name"] == "edge_normal")
    assert normal["direction"] == "identifiable" and normal["count"] == 2
    assert [s["proved"] for s in data["symmetries"]] == [True]
    assert data["symmetries"][0]["math"].tex == \
        r"p_{1} \mapsto - p_{1},\quad p_{2} \mapsto - p_{2},\quad p_{5} \mapsto - p_{5}"
    view = _one_block_view(b, [block])
    for text in (_visible(R.render(view, "html")), R.render(view, "tex")):
        assert "Verdict: globally identifiable" in text  # the coefficient block is unchanged
        assert "What sensor data can tell (Definition" in text
        assert "Sensor data: locally identifiable" in text
        assert "Where the two tests differ:" in text and "same zero set" in text
    sentence = R.identifiability_sentence("Model A", model_a_ident)
    assert sentence.startswith("Model A is globally identifiable: (11) has 1 solution")
    assert "From sensor data (Definition 2), Model A is locally identifiable: 2 solutions" \
        in sentence and "same zero set" in sentence


def test_paper_report_keeps_the_coefficient_verdicts(paper_view):
    """Examples 1-4 keep the paper's verdicts; the data level is added beside them."""
    html_text = R.render(paper_view, "html")
    sections = {m.group(1): m.group(2) for m in re.finditer(
        r'<section id="([^"]+)">(.*?)</section>', html_text, re.S)}
    ex2 = _visible(sections["example-2"])
    assert "Verdict: globally identifiable" in ex2 and "Model A is globally identifiable" in ex2
    assert "Sensor data: locally identifiable" in ex2 and "same zero set" in ex2
    ex4 = _visible(sections["example-4"])
    assert "Verdict: indistinguishable" in ex4 and "Verdict: distinguishable" in ex4
    assert "Sensor data: indistinguishable" in ex4 and "Sensor data: distinguishable" in ex4
    assert "once p3 = q3, p4 = q4 is known" in ex4
    ex1 = _visible(sections["example-1"])
    assert "Sensor data: distinguishable" in ex1 and "have no common solution" in ex1
    assert "The two tests agree." in ex1
    tables = _visible(sections["tables"])
    assert "Table 1" in tables and "Table 2" in tables and "What sensor data" not in tables


def test_face_on_plane_data_level(data_dir):
    """Three vertices of a held face on a plane: the three contacts are never observed apart,
    so the data leave a 7-dimensional family although the coefficients identify all ten."""
    from cas_plugin import identify
    from cas_plugin.model.contact_model import load_model

    model = load_model(data_dir / "data_level" / "face-on-plane.yaml")
    result = identify(model)
    b = R.ViewBuilder()
    block = R.identifiability_block(b, model, result)
    data = block["data"]
    assert block["verdict"] == "globally_identifiable"
    assert data["verdict"] == "unidentifiable" and data["dimension"] == 7
    assert data["manifold_dimension"] == 3 and data["observed"] == 1
    assert len(data["free"]) == 7 and len(data["directions"]) == 7
    assert data["agrees"] is False
    assert any("never observed apart" in r for r in data["reasons"])
    normal = next(q for q in data["quantities"] if q["name"] == "face_normal")
    assert normal["verdict"] == "unidentifiable" and normal["direction"] == "identifiable"
    view = _one_block_view(b, [block])
    html_text = _visible(R.render(view, "html"))
    tex = R.render(view, "tex")
    for text in (html_text, tex):
        assert "Sensor data: unidentifiable" in text
        assert "set of dimension 7" in text and "never observed apart" in text
        assert "Free directions" in text
    assert r"\delta d = 1" in tex
    assert compile_ok(tex).startswith(b"%PDF")


def test_pair_data_level_witness_where_coefficients_differ(paper_model, data_dir):
    """F and 2F: the coefficients differ (distinguishable) but every sensor path of one is a
    path of the other, with the proved identity map (indistinguishable from data)."""
    from cas_plugin import distinguish
    from cas_plugin.model.contact_model import load_model

    a, doubled = paper_model("A"), load_model(data_dir / "data_level" / "paper-A-doubled.yaml")
    result = distinguish(a, doubled)
    b = R.ViewBuilder()
    block = R.distinguishability_block(b, a, doubled, result)
    assert block["verdict"] == "distinguishable"
    data = block["data"]
    assert data["verdict"] == "indistinguishable" and data["agrees"] is False
    assert [d["verdict"] for d in data["directions"]] == ["witness", "witness"]
    assert all(d["witness_proved"] and d["proof"] for d in data["directions"])
    # B's parameters share A's names: the witness writes them with a bar
    assert r"\bar{p}_{1} = p_{1}" in data["directions"][0]["witness"].tex
    view = _one_block_view(b, [block])
    for text in (_visible(R.render(view, "html")), R.render(view, "tex")):
        assert "Verdict: distinguishable" in text and "Sensor data: indistinguishable" in text
        assert "Where the two tests differ:" in text and "proved map" in text
    sentence = R.distinguishability_sentence("A", "2A", result)
    assert sentence.startswith("A and 2A are distinguishable: a contradiction appears")
    assert "From sensor data (Definition 1) they are indistinguishable. Where the two tests " \
           "differ: " in sentence


def test_results_without_a_data_level_render_as_before(paper_model, model_a_ident):
    """Rows stored by an older engine have no ``data``: the coefficient block alone."""
    import dataclasses

    old = dataclasses.replace(model_a_ident, data=None)
    b = R.ViewBuilder()
    block = R.identifiability_block(b, paper_model("A"), old)
    assert block["data"] is None and R.data_identifiability_block(b, paper_model("A"), old) is None
    text = R.render(_one_block_view(b, [block]), "html")
    assert "Verdict: globally identifiable" in _visible(text) and "Sensor data" not in text
    assert R.identifiability_sentence("A", old) == R.identifiability_sentence("A", old, False)


def test_hostile_data_level_strings_are_escaped(paper_model, model_a_ident):
    import dataclasses

    data = dataclasses.replace(model_a_ident.data, agrees=False,
                               reasons=[HOSTILE_TITLE, HOSTILE_TEXT])
    result = dataclasses.replace(model_a_ident, data=data)
    b = R.ViewBuilder()
    view = _one_block_view(b, [R.identifiability_block(b, paper_model("A"), result)],
                           title=HOSTILE_TITLE)
    html_text = R.render(view, "html")
    assert "<script>" not in html_text
    assert html_text.count("&lt;/h1&gt;&lt;script&gt;alert(1)&lt;/script&gt;") >= 3
    assert "p1 -&gt; -p1" not in html_text  # these reasons replaced the engine's
    tex = R.render(view, "tex")
    assert r"\input{/etc/passwd}" not in tex
    assert r"\item 50\% \textbackslash{}input\{/etc/passwd\}" in tex
    assert compile_ok(tex).startswith(b"%PDF")


def test_state_and_pair_levels_of_old_rows():
    """Task rows without ``data`` (an older engine): the coefficient verdict, no reasons."""
    from types import SimpleNamespace

    from cas_plugin.engine.results import Distinguishability, Identifiability

    state = SimpleNamespace(status="ok", verdict=Identifiability.GLOBALLY,
                            coefficient_verdict=None, reason="no data-level verdict",
                            evidence={"solutions": 1, "dimension": 0, "free_parameters": [],
                                      "coefficient_verdict": "globally_identifiable"})
    levels = report_task._state_levels(state)
    assert levels == {"verdict": "not_computed", "coefficient": "globally_identifiable",
                      "differs": False, "reasons": []}
    assert report_task._state_detail(state) == "no data-level verdict"
    assert report_task._coefficient_detail(state) == "1 solution"
    pair = SimpleNamespace(coefficient_verdict=Distinguishability.DISTINGUISHABLE,
                           uniform_verdict=None, evidence={})
    assert report_task._pair_levels(pair)["coefficient"] == "distinguishable"
    assert report_task._pair_levels(pair)["differs"] is False


DIFF_TASK = {
    "name": "two-writings", "dimension": 2, "models": [],
    "states": [{"name": "single", "contacts": [{"model": "paper-A"}]},
               {"name": "doubled", "contacts": [{"model": "paper-A-doubled"}]}],
    "transitions": [["single", "doubled"]]}


@pytest.fixture(scope="module")
def diff_task_view(user_base, tmp_path_factory, data_dir):
    import yaml

    path = tmp_path_factory.mktemp("diff-task") / "task.yaml"
    path.write_text(yaml.safe_dump(dict(DIFF_TASK, models=[str(data_dir / "data_level")])),
                    encoding="utf-8")
    return R.task_report(path)


def test_task_report_shows_both_levels(diff_task_view):
    """States A and 2A: decided at the data level (indistinguishable, locally identifiable);
    the coefficient verdicts (distinguishable, globally identifiable) stand beside them."""
    view = diff_task_view
    rows = next(b for s in view["sections"] for b in s["blocks"] if b["kind"] == "states")["rows"]
    assert [(r["verdict"], r["coefficient"], r["differs"]) for r in rows] == \
        [("locally_identifiable", "globally_identifiable", True)] * 2
    assert all("same zero set" in r["reasons"][0] for r in rows)
    assert rows[0]["detail"] == "2 solutions" and rows[0]["coefficient_detail"] == "1 solution"
    pairs = next(b for s in view["sections"] for b in s["blocks"] if b["kind"] == "pairs")["rows"]
    assert [(p["verdict"], p["coefficient"], p["differs"]) for p in pairs] == \
        [("indistinguishable", "distinguishable", True)]
    matrix = next(b for s in view["sections"] for b in s["blocks"] if b["kind"] == "matrix")
    assert matrix["rows"][0]["cells"][1]["symbol"] == "I*"
    assert "coefficients: distinguishable" in matrix["rows"][0]["cells"][1]["title"]
    html_text = R.render(view, "html")
    text = _visible(html_text)
    assert "Feasibility: infeasible" in text
    assert text.index("follow the data-level tests") < text.index("Feasibility: infeasible")
    assert "sensor data (Def. 2)" in text and "coefficients (Def. 4)" in text
    assert "sensor data (Def. 1)" in text and "coefficients (Def. 3)" in text
    assert text.count("Where the two tests differ:") >= 3 + 2  # table rows, then the blocks
    assert "(coefficients: globally identifiable)" in html_text  # the graph's node titles
    tex = R.render(view, "tex")
    assert r"\multicolumn{4}" in tex and r"\multicolumn{6}" in tex
    assert compile_ok(tex).startswith(b"%PDF")


def _block(view, kind):
    return next(b for s in view["sections"] for b in s["blocks"] if b["kind"] == kind)


def test_task_report_sets_pose_beside_pose_and_wrench(fig3_view):
    """Fig. 3 (paper Example 4): the 90-degree witness maps the wrenches too, so the wrench
    changes nothing; the block is in the overview, after the feasibility."""
    overview = fig3_view["sections"][0]["blocks"]
    kinds = [b["kind"] for b in overview]
    assert kinds.index("sensors") == kinds.index("feasibility") + 1
    block = _block(fig3_view, "sensors")
    assert block["columns"] == ["pose alone", "pose + wrench"] and block["own"] == 0
    assert block["unavailable"] is None and block["changed"] == []
    assert [r["cells"] for r in block["rows"]] == [
        ["infeasible"] * 2, ["locally_identifiable"] * 2, ["locally_identifiable"] * 2,
        ["0 of 1"] * 2]
    text = _visible(R.render(fig3_view, "html"))
    assert "Sensors: pose alone and pose + wrench" in text and "No pair changes" in text
    assert "Sensors: pose alone and pose + wrench" in R.render(fig3_view, "tex")


def test_the_wrench_decides_the_nested_pairs_of_the_cube(user_base):
    """cube-in-corner: pose alone tells 4 of 28 pairs apart (the 24 nested pairs fit each
    other); with the wrench 26, every nested pair except the wall edge vs the wall face on
    the same wall (tests/task/test_task.py derives why), so 22 verdicts change."""
    from cas_plugin.task.analysis import analyse_task
    from cas_plugin.task.spec import load_task
    from cas_plugin.task.verdicts import VerdictSource, open_base

    task = load_task(library_dir() / "tasks" / "cube-in-corner.yaml")
    source = VerdictSource(open_base(user_base), budget=10.0)
    block = report_task.sensor_comparison(task, analyse_task(task, source=source, remedies=False),
                                          source)
    rows = {r["what"]: r["cells"] for r in block["rows"]}
    assert rows["feasibility"] == ["infeasible", "infeasible"]  # the states are not identifiable
    assert rows["pairs told apart"] == ["4 of 28", "26 of 28"]
    assert rows["state vertex-floor"] == ["globally_identifiable"] * 2
    assert len(block["changed"]) == 22
    assert all(c["cells"] == ["indistinguishable", "distinguishable"] for c in block["changed"])
    changed = {frozenset((c["a"], c["b"])) for c in block["changed"]}
    for wall in ("wall1", "wall2"):
        assert frozenset((f"face-floor-edge-{wall}", f"face-floor-face-{wall}")) not in changed


def test_a_model_without_lines_of_action_has_no_wrench_column(diff_task_view):
    block = _block(diff_task_view, "sensors")
    assert block["rows"] == [] and "lines of action" in block["unavailable"]
    assert "was not analysed with pose + wrench" in _visible(R.render(diff_task_view, "html"))
