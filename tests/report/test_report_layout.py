"""Task reports a designer reads in a minute (issue 18, point 3): the summary on the first
screen, the shipped cube-in-corner report within its size and page budget, compact math."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from cas_plugin.report.builder import ViewBuilder
from cas_plugin.report.notation import Math, Row
from cas_plugin.report.texlite import html_math, texlite

REPORTS = Path(__file__).resolve().parents[2] / "reports"


def test_compact_displays_keep_the_first_rows_and_count_the_rest():
    b = ViewBuilder(max_lines=2, max_rows=3)
    d = b.display([Row(f"a_{{{i}}}", ("x", "+ y", "+ z")) for i in range(6)])
    assert [r.lhs for r in d.rows[:3]] == ["a_{0}", "a_{1}", "a_{2}"]
    assert "3 more rows" in d.rows[-1].lines[0] and "2 more lines" in d.rows[0].lines[-1]
    whole = b.display([Row(f"q_{{{i}}}", ("p",)) for i in range(8)], cut=False)
    assert len(whole.rows) == 8  # witnesses are never cut
    assert len(ViewBuilder().display([Row("a", ("1",))] * 9).rows) == 9  # the paper: whole


def test_light_math_escapes_and_falls_back_to_mathml():
    assert texlite(r"\text{</td><script>} < \hat{p}_{1}") == "&lt;/td&gt;&lt;script&gt; &lt; p\u0302<sub>1</sub>"
    assert "<math" in html_math(Math(r"\sqrt{2}"))
    assert "<math" not in html_math(Math(r"\frac{1}{2} \alpha_{0}"))


def test_the_cube_report_fits_its_budget():
    html = REPORTS / "cube-in-corner.html"
    assert html.stat().st_size <= 400_000
    if shutil.which("pdfinfo") is None:
        pytest.skip("pdfinfo (poppler-utils) is not installed")
    info = subprocess.run(["pdfinfo", str(REPORTS / "cube-in-corner.pdf")], capture_output=True,
                          text=True, check=True).stdout
    assert int(re.search(r"Pages:\s+(\d+)", info).group(1)) <= 25
    text = html.read_text(encoding="utf-8")
    assert text.index('id="summary"') < text.index("<svg") < text.index('id="states"')
    assert "<details" in text and "A→B" in text


def test_the_summary_is_on_the_first_screen(tmp_path):
    """Headless Chromium at 1280x800: the summary box lies inside the first screen."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail("chromium is not on PATH: install the Debian package chromium (.ci/run does)")
    probe = ("<script>var r = document.getElementById('summary').getBoundingClientRect();"
             "document.body.setAttribute('data-box', JSON.stringify({top: r.top, "
             "bottom: r.bottom, left: r.left, right: r.right}));</script>")
    page = tmp_path / "cube.html"
    page.write_text((REPORTS / "cube-in-corner.html").read_text(encoding="utf-8")
                    .replace("</body>", probe + "</body>"), encoding="utf-8")
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run",
           f"--user-data-dir={tmp_path / 'profile'}", "--host-resolver-rules=MAP * ~NOTFOUND",
           "--window-size=1280,800", "--dump-dom", page.resolve().as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=180,
                         stdin=subprocess.DEVNULL).stdout
    box = json.loads(re.search(r'data-box="([^"]+)"', dom).group(1).replace("&quot;", '"'))
    assert 0 <= box["top"] < box["bottom"] <= 800 and 0 <= box["left"] < box["right"] <= 1280
