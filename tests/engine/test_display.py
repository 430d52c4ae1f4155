"""Notebook views of engine results (issue 18): short ``repr``, ``str`` = the CLI text, Markdown,
escaped HTML, IPython's ``_repr_pretty_``; JSON and equality unchanged."""

from __future__ import annotations

import dataclasses
import json

import pytest

from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.results import (DataDirection, DataDistinguishability, DataIdentifiability,
                                       DirectionResult, DistinguishabilityResult, IdentifiabilityResult)
from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import model_from_mapping

HOSTILE = "<script>alert('x')</script>"


@pytest.fixture(scope="module")
def ident_A(paper_model):
    return identifiability(paper_model("A"))


@pytest.fixture(scope="module")
def dist_AB(paper_model):
    return distinguishability(paper_model("A"), paper_model("B"))


@pytest.fixture(scope="module")
def hostile(ident_A):
    """A result whose strings are hostile HTML, as a tampered JSON file could carry."""
    with pytest.raises(ModelError, match="not a valid model name"):
        model_from_mapping({"name": HOSTILE, "sensors": ["x"], "parameters": ["a"],
                            "equations": ["a**2*x - 1"]})
    m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
                            "equations": ["a**2*x - 1"]})
    r = identifiability(m)
    data = json.loads(r.to_json())
    data["model"] = HOSTILE
    data["notes"] = [HOSTILE]
    data["probability"] = HOSTILE
    return IdentifiabilityResult.from_json(json.dumps(data))


def _records(ident, dist):
    return [ident, ident.data, dist, dist.data, dist.directions["a_to_b"]["generic"],
            dist.data.directions["a_to_b"]]


def test_types(ident_A, dist_AB):
    assert [type(r) for r in _records(ident_A, dist_AB)] == [
        IdentifiabilityResult, DataIdentifiability, DistinguishabilityResult,
        DataDistinguishability, DirectionResult, DataDirection]


def test_repr_is_one_short_line(ident_A, dist_AB, hostile):
    assert repr(ident_A) == ("<IdentifiabilityResult paper-A: globally_identifiable "
                             "(data: locally_identifiable) order 2>")
    assert repr(dist_AB).startswith("<DistinguishabilityResult paper-A vs paper-B: "
                                    "distinguishable (uniform: distinguishable")
    for r in _records(ident_A, dist_AB) + [hostile]:
        text = repr(r)
        assert len(text) < 200 and "\n" not in text, text
        assert text.startswith(f"<{type(r).__name__} ") and text.endswith(">")


def test_str_is_the_cli_text(cli, paper_paths, ident_A, dist_AB):
    assert str(ident_A) + "\n" == cli("identify", paper_paths["A"]).stdout
    assert str(dist_AB) + "\n" == cli("distinguish", paper_paths["A"], paper_paths["B"]).stdout


def test_str_of_the_parts(ident_A, dist_AB):
    assert str(ident_A.data).startswith("data level (what sensor paths tell): "
                                        "locally_identifiable, 2 solution(s)")
    assert str(ident_A.data) in "\n".join(line[2:] for line in str(ident_A).splitlines())
    assert str(dist_AB.directions["a_to_b"]["generic"]) == \
        "a_to_b generic: contradiction at order 2, nu=7 certificate {a3=b3, a5=b5}"
    assert str(dist_AB.data.directions["a_to_b"]) == \
        "a_to_b: contradiction certificate {H_b1, d4[b], d5[b]}"


def test_html_shows_both_levels_parameters_certificate_and_settings(ident_A):
    h = ident_A._repr_html_()
    assert h.startswith("<div") and h.endswith("</div>")
    assert '<span style="color:#0a5d00;font-weight:bold">globally_identifiable</span>' in h
    assert '<span style="color:#8a5a00;font-weight:bold">locally_identifiable</span>' in h
    for p in ident_A.parameters:
        assert f"<td>{p}</td>" in h
    assert "a0, a1, a2, a3, a4" in h and "d1, d2, d3, d4, H1, N" in h  # both certificates
    assert "seed 0" in h and f"backend {ident_A.backend}" in h and "Schwartz-Zippel" in h
    assert "differs from" in h and "same zero set" in h


def test_html_of_distinguishability(dist_AB):
    h = dist_AB._repr_html_()
    assert h.count('color:#0a5d00;font-weight:bold">distinguishable<') >= 3
    assert "certificate {a3=b3, a5=b5}" in h and "certificate {H_b1, d4[b], d5[b]}" in h
    assert "seed 0" in h and "Schwartz-Zippel" in h


def test_html_and_markdown_escape(hostile):
    for text in (hostile._repr_html_(), hostile._repr_markdown_()):
        assert "<script>" not in text and "&lt;script&gt;" in text


def test_markdown_has_the_tables(ident_A, dist_AB):
    md = ident_A._repr_markdown_()
    assert md.startswith("**paper-A**: globally_identifiable")
    assert "| parameter | coefficients | sensor data |\n|---|---|---|" in md
    assert "| p1 | globally_identifiable | locally_identifiable |" in md
    assert "| edge_normal | globally_identifiable | locally_identifiable (direction " \
           "identifiable) |" in md
    md = dist_AB._repr_markdown_()
    assert "| a_to_b | generic | contradiction | 2 | 7 | certificate {a3=b3, a5=b5} |" in md
    for r in _records(ident_A, dist_AB):
        assert "|---|" in r._repr_markdown_()


def test_repr_pretty_with_a_fake_printer(ident_A, dist_AB, pretty_printed):
    for r in _records(ident_A, dist_AB):
        assert pretty_printed(r) == [[str(r)], [repr(r)]]


def test_repr_pretty_with_ipython_when_installed(ident_A):
    try:
        from IPython.lib.pretty import pretty
    except ImportError:  # not a dependency: the fake printer above stands in for it
        pretty = None
    if pretty is not None:
        assert pretty(ident_A) == str(ident_A)
        assert pretty([ident_A]).startswith("[")


def test_json_and_equality_unchanged(ident_A, dist_AB):
    for r in _records(ident_A, dist_AB):
        again = type(r).from_json(r.to_json())
        assert again == r and again.to_json() == r.to_json()
        assert r.to_dict() == {f.name: json.loads(r.to_json())[f.name]
                               for f in dataclasses.fields(r)}
    assert dataclasses.replace(ident_A) == ident_A


def test_record_types_keep_frozen_equality_and_drop_the_dataclass_repr():
    from cas_plugin.engine.display import Displayed

    for cls in (IdentifiabilityResult, DataIdentifiability, DistinguishabilityResult,
                DataDistinguishability, DirectionResult, DataDirection):
        params = cls.__dataclass_params__
        assert params.frozen and params.eq and not params.repr
        assert cls.__repr__ is Displayed.__repr__
