"""Notebook views of task analyses (issue 18): short ``repr``, ``str`` = the CLI text, Markdown,
escaped HTML, ``_repr_pretty_``; the exported ``cas_plugin.task_graph``; JSON unchanged."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import networkx as nx
import pytest

import cas_plugin
from cas_plugin.task import VerdictSource, analyse_task, load_task, open_base
from cas_plugin.task.results import ContactRecord, Failure, PairRecord, StateRecord, TaskAnalysis

REPO = Path(__file__).resolve().parents[2]
FIG3 = REPO / "library" / "tasks" / "fig3-vertex-two-faces.yaml"
HOSTILE = "<script>alert('x')</script>"



@pytest.fixture(scope="module")
def user_base(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("display-base") / "user.sqlite"


@pytest.fixture(scope="module")
def fig3(user_base):
    return analyse_task(load_task(FIG3), source=VerdictSource(open_base(user_base), budget=None))


def _records(r):
    return [r, r.states[0], r.states[0].contacts[0], r.pairs[0], r.failures[0],
            *r.remedies()[:1], *[c for rem in r.remedies()[:1] for c in rem.checks[:1]]]


def test_records(fig3):
    kinds = {type(x).__name__ for x in _records(fig3)}
    assert {"TaskAnalysis", "StateRecord", "ContactRecord", "PairRecord", "Failure", "Remedy",
            "RemedyCheck"} <= kinds


def test_repr_is_one_short_line(fig3):
    assert repr(fig3) == ("<TaskAnalysis fig3-vertex-two-faces: infeasible, 2 state(s), "
                          "1 pair(s) (1 not distinguishable), 1 failure(s)>")
    assert repr(fig3.pair("front-face", "side-face")) == \
        "<PairRecord front-face | side-face: indistinguishable>"
    for x in _records(fig3):
        text = repr(x)
        assert len(text) < 200 and "\n" not in text and text.startswith(f"<{type(x).__name__} ")


def test_str_is_the_cli_text(cli, user_base, fig3):
    out = cli("task", "analyse", FIG3, "--base", user_base).stdout.splitlines()
    mine = str(fig3).splitlines()
    # the last line holds the wall-clock time of the run
    assert mine[:-1] == out[:-1]
    pattern = r"\d+ verdict look-up\(s\), \d+ computed now \(\d+ engine call\(s\)\); [\d.]+ s; "
    assert re.match(pattern, mine[-1]) and re.match(pattern, out[-1])


def test_str_from_json_is_the_same(fig3):
    again = TaskAnalysis.from_json(fig3.to_json())
    assert str(again) == str(fig3) and again == fig3 and again.to_json() == fig3.to_json()


def test_html(fig3):
    h = fig3._repr_html_()
    assert h.startswith("<div") and h.endswith("</div>")
    assert '<span style="color:#9b1c1c;font-weight:bold">infeasible</span>' in h
    assert '<span style="color:#9b1c1c;font-weight:bold">indistinguishable</span>' in h
    assert "<td>front-face</td>" in h and "<td>paper-Cprime</td>" in h
    assert '<span style="color:#9b1c1c;font-weight:bold">NO</span>' in h  # the matrix
    rem = fig3.remedies()[0]
    assert rem.description.replace("'", "&#x27;") in h  # the verified remedy (eq. 28)


def test_html_and_markdown_escape(fig3):
    state = dataclasses.replace(fig3.states[0], name=HOSTILE, title=HOSTILE)
    pair = dataclasses.replace(fig3.pairs[0], a=HOSTILE, reason=HOSTILE)
    bad = dataclasses.replace(fig3, task=HOSTILE, title=HOSTILE, states=[state, *fig3.states[1:]],
                              pairs=[pair], reasons=[HOSTILE], notes=[HOSTILE])
    for x in (bad, state, pair):
        for text in (x._repr_html_(), x._repr_markdown_()):
            assert "<script>" not in text and "&lt;script&gt;" in text, type(x)


def test_markdown(fig3):
    md = fig3._repr_markdown_()
    assert md.startswith("**task fig3-vertex-two-faces**")
    assert "| state | contacts | unknowns | sensor data | coefficients | evidence |" in md
    assert "| front-face | paper-Cprime |" in md
    assert "| 1 front-face | - | NO |" in md
    for x in _records(fig3):
        assert x._repr_markdown_()


def test_repr_pretty(fig3, pretty_printed):
    for x in _records(fig3):
        assert pretty_printed(x) == [[str(x)], [repr(x)]]
    try:
        from IPython.lib.pretty import pretty
    except ImportError:  # IPython is optional; the fake printer stands in for it
        return
    assert pretty(fig3) == str(fig3)


def test_record_types_keep_frozen_equality_and_drop_the_dataclass_repr():
    from cas_plugin.engine.display import Displayed

    for cls in (TaskAnalysis, StateRecord, PairRecord, ContactRecord, Failure):
        params = cls.__dataclass_params__
        assert params.frozen and params.eq and not params.repr
        assert cls.__repr__ is Displayed.__repr__


def test_task_graph_is_exported(fig3):
    assert "task_graph" in cas_plugin.__all__
    g = cas_plugin.task_graph(fig3)
    assert isinstance(g, nx.DiGraph)
    assert g.graph["feasibility"] == "infeasible" and g.graph["task"] == fig3.task
    assert g.nodes["side-face"]["identifiability"] == "locally_identifiable"
    assert g.edges["side-face", "front-face"]["distinguishability"] == "indistinguishable"
    assert json.loads(json.dumps(dict(g.nodes(data=True))))  # plain values
