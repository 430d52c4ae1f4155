"""The Sphinx extension: a tiny project using each directive, built in a temporary folder.

Known answers (paper Section 4): models A/B are distinguishable with a contradiction
certificate (Example 1); models C'/D are indistinguishable with the witness that maps one
face onto the other (Example 4: q3 = p4, q4 = -p3); model A is globally identifiable
(Example 2).  The theorem base is built for the test from the paper's model files.
"""

from __future__ import annotations

import html
import io
import os
import re
import time
from pathlib import Path

import pytest
from sphinx.application import Sphinx

PAGES = {
    "index": """Test project
============

.. toctree::

   models
   theorems
   task_page
   other_task
   missing
""",
    "models": """Models
======

.. cas-plugin-model:: paper-A
""",
    "theorems": """Theorems
========

.. cas-plugin-theorem:: paper-A paper-B

.. cas-plugin-theorem:: paper-Cprime paper-D
   :show-derivation:
""",
    "task_page": """Task
====

.. cas-plugin-task:: tasks/ex1.yaml
""",
    "other_task": """Other task
==========

.. cas-plugin-task:: tasks/fig3.yaml
""",
    "missing": """Missing
=======

.. cas-plugin-model:: paper-Z

.. cas-plugin-theorem:: paper-A paper-Q

.. cas-plugin-task:: tasks/none.yaml
""",
}

EX1 = """name: ex1
dimension: 2
states:
  - name: vertex-edge
    contacts: [{model: paper-A}]
  - name: edge-vertex
    contacts: [{model: paper-B}]
transitions:
  - [vertex-edge, edge-vertex]
"""

# paper Fig. 3: the same vertex (p7-p9 = q7-q9) and the same environment rotation theta
# (p3, p4 = q3, q4 = cos, sin theta) in both states
FIG3 = """name: fig3
dimension: 3
states:
  - name: front
    contacts:
      - model: paper-Cprime
        shared: {p3: cos_theta, p4: sin_theta, p7: v_x, p8: v_y, p9: v_z}
  - name: side
    contacts:
      - model: paper-D
        shared: {q3: cos_theta, q4: sin_theta, q7: v_x, q8: v_y, q9: v_z}
transitions:
  - [front, side]
"""


@pytest.fixture(scope="module")
def project(tmp_path_factory, paper_dir):
    """A project folder with a theorem base of the paper's models A, B, C', D."""
    from cas_plugin.base.queries import TheoremBase
    from cas_plugin.model.contact_model import load_model

    root = tmp_path_factory.mktemp("sphinx")
    src = root / "src"
    (src / "tasks").mkdir(parents=True)
    with TheoremBase.open(root / "base.sqlite", writable=True) as tb:
        models = {k: load_model(paper_dir / f"{k}.yaml") for k in ("A", "B", "Cprime", "D")}
        for m in models.values():
            tb.ensure_identifiability(m)
        tb.ensure_distinguishability(models["A"], models["B"])
        tb.ensure_distinguishability(models["Cprime"], models["D"])
    (src / "conf.py").write_text('extensions = ["cas_plugin.sphinx"]\n'
                                 'cas_plugin_base = "../base.sqlite"\n'
                                 'cas_plugin_cache = "../cache.sqlite"\n')
    for name, text in PAGES.items():
        (src / f"{name}.rst").write_text(text)
    (src / "tasks" / "ex1.yaml").write_text(EX1)
    (src / "tasks" / "fig3.yaml").write_text(FIG3)
    return root


def _build(root: Path, builder: str = "html", fresh: bool = False):
    """Build the project; returns the application, the warnings and the documents read."""
    warnings, read = io.StringIO(), []
    app = Sphinx(str(root / "src"), str(root / "src"), str(root / "out" / builder),
                 str(root / "doctrees" / builder), builder, status=io.StringIO(),
                 warning=warnings, freshenv=fresh)
    app.connect("env-before-read-docs", lambda app, env, docnames: read.extend(docnames))
    app.build()
    return app, warnings.getvalue(), read


def _text(path: Path) -> str:
    """The visible text of an HTML page (MathML annotations and tags removed)."""
    page = re.sub(r"<annotation.*?</annotation>", "", path.read_text(), flags=re.S)
    return re.sub(r"\s+", " ", html.unescape(re.sub(r"<[^>]+>", " ", page)))


@pytest.fixture(scope="module")
def html_build(project):
    return _build(project, "html", fresh=True)


def test_setup_metadata():
    import cas_plugin.sphinx as ext

    class App:
        def __getattr__(self, name):
            return lambda *a, **k: None

    meta = ext.setup(App())
    assert meta["parallel_read_safe"] is True and meta["parallel_write_safe"] is True


def test_model_page_shows_equations_verdict_and_bounds(project, html_build):
    text = _text(project / "out" / "html" / "models.html")
    assert "Verdict: globally identifiable" in text
    assert "paper-A is globally identifiable" in text
    assert "Table 1 columns" in text  # the bound table
    page = (project / "out" / "html" / "models.html").read_text()
    assert "<math" in page and "cos" in page  # equations as MathML from the report partials


def test_theorem_page_certificate_and_witness(project, html_build):
    text = _text(project / "out" / "html" / "theorems.html")
    ab, cd = text.split("Distinguishability of paper-Cprime and paper-D")
    # Example 1: distinguishable, with a contradiction certificate in both directions
    assert "Verdict: distinguishable" in ab
    assert "alone has no solution" in ab
    assert "a to b" in ab and "b to a" in ab
    # Example 4: indistinguishable, with the proved witness map
    assert "Verdict: indistinguishable" in cd
    assert "fits for every parameter value (proved identically)" in cd
    assert "alone has no solution" not in cd
    # the witness display holds q3 = p4 and q4 = -p3 (the TeX annotations of its MathML)
    page = (project / "out" / "html" / "theorems.html").read_text()
    witness = page[page.index("the map"):]
    tex = "".join(re.findall(r'<annotation encoding="application/x-tex">(.*?)</annotation>',
                             witness, flags=re.S))
    tex = re.sub(r"\s|&amp;", "", html.unescape(tex))
    assert "q_{3}=p_{4}" in tex and "q_{4}=-p_{3}" in tex, tex[:500]
    # :show-derivation: adds the models before the second theorem, not before the first
    assert "Model A: paper-Cprime" in ab.split("Verdict: distinguishable")[-1]
    assert "Model A: paper-A" not in ab


def test_task_pages(project, html_build):
    ex1 = _text(project / "out" / "html" / "task_page.html")
    assert "Verdict: feasible" in ex1 and "distinguishable" in ex1
    assert "<svg" in (project / "out" / "html" / "task_page.html").read_text()
    fig3 = _text(project / "out" / "html" / "other_task.html")
    assert "Verdict: infeasible" in fig3 and "indistinguishable" in fig3
    # the remedy of eq. (28), re-checked by the engine: theta known makes the pair distinguishable
    remedy = re.search(r"pair front \| side: ([^.]*?) \u2014 verified by the engine "
                       r"\(distinguishability: distinguishable\)", fig3)
    assert remedy and "cos_theta" in remedy.group(1) and "sin_theta" in remedy.group(1), fig3


def test_missing_items_warn_with_file_and_line(html_build):
    _, warnings, _ = html_build
    assert re.search(r"missing\.rst:4: WARNING: cas-plugin: no model named 'paper-Z'", warnings)
    assert re.search(r"missing\.rst:6: WARNING: cas-plugin: no model named 'paper-Q'", warnings)
    assert re.search(r"missing\.rst:8: WARNING: cas-plugin: no task file 'tasks/none.yaml'",
                     warnings)
    others = [w for w in warnings.splitlines() if "WARNING" in w and "missing.rst" not in w]
    assert not others, others


def test_changed_task_file_rebuilds_only_its_page(project, html_build):
    out = project / "out" / "html"
    before = {p: (out / f"{p}.html").stat().st_mtime_ns for p in PAGES}
    # the page with warnings is re-read on every build (its missing task file is a
    # dependency that cannot be checked); every other page is current
    _, _, read = _build(project, "html")
    assert read == ["missing"]
    task = project / "src" / "tasks" / "ex1.yaml"
    task.write_text(EX1.replace("name: ex1", "name: ex1-renamed"))
    later = time.time() + 5  # past the recorded read time whatever the file-system resolution
    os.utime(task, (later, later))
    _, _, read = _build(project, "html")
    assert sorted(read) == ["missing", "task_page"]
    after = {p: (out / f"{p}.html").stat().st_mtime_ns for p in PAGES}
    assert after["task_page"] > before["task_page"]
    assert after["other_task"] == before["other_task"]
    assert after["theorems"] == before["theorems"]
    assert "Task ex1-renamed" in _text(out / "task_page.html")


def test_changed_base_rebuilds_every_page_using_it(project, html_build):
    base = project / "base.sqlite"
    later = time.time() + 10
    os.utime(base, (later, later))
    _, _, read = _build(project, "html")
    assert sorted(read) == ["missing", "models", "other_task", "task_page", "theorems"]


def test_latex_builder_gets_math_not_html(project):
    _build(project, "latex", fresh=True)
    tex = next((project / "out" / "latex").glob("*.tex")).read_text()
    assert "<math" not in tex and "<div" not in tex
    assert "\\begin{split}" in tex  # displays as math_block
    assert "Verdict: distinguishable" in tex and "Verdict: indistinguishable" in tex
    assert "\\(p_{1}\\)" in tex  # inline math nodes


# --------------------------------------------------------------------------- the data level

def test_model_page_shows_the_data_level_beside_the_coefficients(project, html_build):
    """Model A: the coefficients identify it globally (Example 2), sensor data only locally:
    F and -F have the same zero set (the proved symmetry p1, p2, p5 -> -p1, -p2, -p5)."""
    text = _text(project / "out" / "html" / "models.html")
    assert "Verdict: globally identifiable" in text
    assert "What sensor data can tell (Definition 2)" in text
    assert "Sensor data: locally identifiable" in text
    assert "2 complex solutions fit every path" in text
    assert "From sensor data (Definition 2), paper-A is locally identifiable" in text
    differ = text[text.index("Where the two tests differ:"):]
    assert "same zero set" in differ[:400]
    assert text.index("Verdict: globally identifiable") < text.index("Sensor data:")


def test_theorem_page_shows_the_data_level(project, html_build):
    text = _text(project / "out" / "html" / "theorems.html")
    ab, cd = text.split("Distinguishability of paper-Cprime and paper-D")
    assert "Sensor data: distinguishable" in ab and "have no common solution" in ab
    assert "Sensor data: indistinguishable" in cd
    assert "every path fits with the map (proved" in cd
    assert "The two tests agree." in ab and "The two tests agree." in cd


def test_task_page_shows_both_levels(project, html_build):
    import cas_plugin.sphinx as ext

    text = _text(project / "out" / "html" / "task_page.html")
    assert ext.LEVELS_NOTE.split(";")[0] in text
    assert "sensor data (Def. 2)" in text and "coefficients (Def. 4)" in text
    assert "Pairwise distinguishability (sensor data, Definition 1)" in text
    # paper-A is locally identifiable from data but globally from its coefficients
    assert re.search(r"vertex-edge paper-A locally identifiable globally identifiable", text), text
    differ = text[text.index("Where the two tests differ:"):]
    assert "state vertex-edge: sensor data locally identifiable, coefficients globally " \
           "identifiable" in differ and "same zero set" in differ


def test_old_rows_without_a_data_level():
    """A task analysis stored by an older engine (no ``data``): coefficient verdicts only."""
    from cas_plugin.sphinx.tasks import _normalise_task

    d = {"task": "t", "states": [{"name": "s", "contacts": [{"model": "m"}], "status": "ok",
                                  "verdict": "globally_identifiable", "evidence": {}}],
         "pairs": [], "transitions": [], "matrix": {}, "classes": [], "feasibility": "feasible",
         "failures": []}
    out = _normalise_task(d)
    assert out["states"][0]["identifiability"] is None
    assert out["states"][0]["coefficient"] == "globally_identifiable"
    assert out["differences"] == []


def test_latex_builder_gets_the_data_level(project):
    _build(project, "latex", fresh=True)
    tex = next((project / "out" / "latex").glob("*.tex")).read_text()
    assert "What sensor data can tell (Definition 2)" in tex
    assert "Sensor data: locally identifiable" in tex and "Sensor data: indistinguishable" in tex
    assert "Where the two tests differ:" in tex and "<div" not in tex


def test_a_stored_result_without_data_says_so(paper_model):
    """A base row of an older engine: the coefficient verdict, and a note instead of the data."""
    import dataclasses
    from types import SimpleNamespace

    import cas_plugin.sphinx as ext
    from cas_plugin import identify

    old = dataclasses.replace(identify(paper_model("A")), data=None)
    blocks = ext.model_blocks(SimpleNamespace(temp_data={}), paper_model("A"), old, "base",
                              derivation=False)
    kinds = [b["kind"] for b in blocks]
    assert "data_identifiability" not in kinds
    page = ext.render_html(blocks)
    assert "Verdict: globally identifiable" in page and "Sensor data" not in page
    assert "no data-level verdict" in page
