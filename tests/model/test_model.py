"""Model files: the paper's library loads, round-trips, and every malformed file gets its own error.

The malformed cases are driven by ``tests/data/malformed/_cases.yaml``: file -> expected
field, value and message fragment.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import sympy
import yaml

from cas_plugin import errors
from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import ContactModel, dump_model, load_model, model_from_mapping

MALFORMED = Path(__file__).resolve().parents[1] / "data" / "malformed"
CASES = yaml.safe_load((MALFORMED / "_cases.yaml").read_text(encoding="utf-8"))
SENTINEL = Path("/tmp/cas_plugin_malformed_pwned")  # named inside two malformed files


def _case_params():
    for name, case in sorted(CASES.items()):
        marks = [pytest.mark.xfail(strict=True, reason=case["xfail"])] if "xfail" in case else []
        yield pytest.param(name, case, id=name, marks=marks)


def test_case_table_covers_every_file():
    files = {p.name for p in MALFORMED.glob("*.yaml") if not p.name.startswith("_")}
    assert files == set(CASES), "every malformed file needs exactly one entry in _cases.yaml"
    assert len([c for c in CASES.values() if "xfail" not in c]) >= 15


@pytest.mark.parametrize("name, case", list(_case_params()))
def test_malformed_file_has_its_specific_error(name, case):
    path = MALFORMED / name
    SENTINEL.unlink(missing_ok=True)
    expected_type = getattr(errors, case.get("error", "ModelError"))
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    message = str(err)
    assert type(err) is expected_type, message
    # the message names the file, the field and the offending value
    assert err.path == str(path) and message.startswith(str(path) + ": "), message
    assert err.field == case["field"], message
    if case["field"] is not None:
        assert f"field {case['field']}: " in message
    if "value" in case:
        assert err.value == case["value"], message
        assert f"(value: {case['value']!r})" in message
    assert case["message"] in message
    assert not SENTINEL.exists(), "a model file executed code"


def test_missing_file(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(ModelError, match="cannot read model file") as info:
        load_model(path)
    assert info.value.path == str(path)


def test_errors_from_mappings_have_no_path():
    with pytest.raises(ModelError) as info:
        model_from_mapping({"name": "m", "sensors": ["x"], "parameters": ["p"],
                            "equations": ["p*y"]})
    assert info.value.path is None and info.value.field == "equations[0]"
    assert str(info.value).startswith("field equations[0]: unknown symbol 'y'")


# ---------------------------------------------------------------- the paper's library

@pytest.mark.parametrize("name, sensors, angles, n_params, n_constraints, quantities", [
    ("A", ("theta", "x", "y"), ("theta",), 5, 1, {"edge_normal", "vertex_in_gripper", "edge_offset"}),
    ("B", ("theta", "x", "y"), ("theta",), 5, 1,
     {"edge_normal_in_gripper", "vertex_in_world", "edge_offset"}),
    ("C", ("x", "y", "z", "alpha", "beta", "gamma"), ("alpha", "beta", "gamma"), 10, 3,
     {"face_normal", "vertex_in_gripper", "face_offset"}),
    ("Cprime", ("x", "y", "z", "alpha", "beta", "gamma"), ("alpha", "beta", "gamma"), 8, 2,
     {"face_normal", "vertex_in_gripper", "face_offset"}),
    ("D", ("x", "y", "z", "alpha", "beta", "gamma"), ("alpha", "beta", "gamma"), 8, 2,
     {"face_normal", "vertex_in_gripper", "face_offset"}),
])
def test_paper_models_load(paper_model, name, sensors, angles, n_params, n_constraints,
                           quantities):
    m = paper_model(name)
    assert isinstance(m, ContactModel)
    assert m.sensors == sensors and m.angles == angles
    assert len(m.parameters) == n_params and len(m.constraints) == n_constraints
    assert {q for q, _ in m.quantities} == quantities
    assert m.unknowns == m.parameters and m.known == ()
    assert m.positions == tuple(s for s in sensors if s not in angles)


def test_model_A_is_eq_12(paper_model):
    p1, p2, p3, p4, p5, th, x, y = sympy.symbols("p1 p2 p3 p4 p5 theta x y")
    eq12 = (p5 + (p2 * p3 - p1 * p4) * sympy.cos(th) - (p1 * p3 + p2 * p4) * sympy.sin(th)
            + p2 * x - p1 * y)
    m = paper_model("A")
    assert sympy.expand(m.equations[0] - eq12) == 0
    assert sympy.expand(m.constraints[0] - (p1 ** 2 + p2 ** 2 - 1)) == 0


def test_model_C_has_K_written_out_and_reduces_to_Cprime(paper_model):
    # eq. (23) is eq. (19) with p5 = 1, p6 = 0
    c, cp = paper_model("C"), paper_model("Cprime")
    p5, p6 = sympy.symbols("p5 p6")
    reduced = c.equations[0].xreplace({p5: 1, p6: 0})
    assert sympy.expand(reduced - cp.equations[0]) == 0


def test_model_D_is_Cprime_on_the_orthogonal_face(paper_model):
    # eq. (24): the face normal (q1 q3, q2 q3, -q4) replaces (p1 p4, p2 p4, p3)
    cp, d = paper_model("Cprime"), paper_model("D")
    p = {n: sympy.Symbol(n) for n in cp.parameters}
    q = {n: sympy.Symbol(n) for n in d.parameters}
    subs = {q["q1"]: p["p1"], q["q2"]: p["p2"], q["q3"]: p["p4"], q["q4"]: -p["p3"]}
    subs.update({q[f"q{i}"]: p[f"p{i}"] for i in (7, 8, 9, 10)})
    assert sympy.expand(d.equations[0].xreplace(subs) - cp.equations[0]) == 0


@pytest.mark.parametrize("name", ["A", "B", "C", "Cprime", "D"])
def test_dump_and_reload_is_the_same_model(paper_model, name, tmp_path):
    m = paper_model(name)
    text = dump_model(m)
    assert text == dump_model(m)  # deterministic
    path = tmp_path / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    again = load_model(path)
    assert again == m and again.canonical_text() == m.canonical_text()
    assert again.path == str(path)


def test_canonical_text_ignores_names_and_titles(paper_model):
    m = paper_model("A")
    renamed = dataclasses.replace(m, name="other", title="another title", source="x")
    assert renamed.canonical_text() == m.canonical_text()
    swapped = dataclasses.replace(m, sensors=("x", "theta", "y"))
    assert swapped.canonical_text() != m.canonical_text()  # sensor order fixes coefficient order


def test_models_are_frozen(paper_model):
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper_model("A").name = "changed"


def test_with_known(paper_model):
    m = paper_model("Cprime").with_known(["p3", "p4"])
    assert m.known == ("p3", "p4")
    assert m.unknowns == ("p1", "p2", "p7", "p8", "p9", "p10")
    with pytest.raises(ModelError) as info:
        paper_model("Cprime").with_known(["q3"])
    assert info.value.field == "known" and info.value.value == "q3"


def test_definitions_and_quantities():
    m = model_from_mapping({
        "name": "defs", "sensors": ["theta", "x"], "angles": ["theta"],
        "parameters": ["p1", "p2"], "definitions": {"K": "p1*p2"},
        "equations": ["K*cos(theta) + x - p2"], "constraints": ["K - 1"],
        "quantities": {"k": "K", "both": ["p1", "p2"]}})
    p1, p2, th, x = sympy.symbols("p1 p2 theta x")
    assert m.equations == (p1 * p2 * sympy.cos(th) + x - p2,)
    assert m.constraints == (p1 * p2 - 1,)
    assert dict(m.quantities) == {"k": (p1 * p2,), "both": (p1, p2)}
    assert m.quantity("both") == (p1, p2)


def test_inline_mapping_equals_file(paper_model, paper_paths):
    data = yaml.safe_load(paper_paths["B"].read_text(encoding="utf-8"))
    assert model_from_mapping(data) == paper_model("B")


def test_sympy_expressions_are_held_to_the_whitelist():
    """The Python API may pass SymPy expressions: the same model as from text (same hash),
    and what a file could not say is refused the same way, naming the field."""
    t, x, p1, p2 = sympy.symbols("theta x p1 p2")
    base = {"name": "v", "sensors": ["theta", "x"], "angles": ["theta"],
            "parameters": ["p1", "p2"]}
    text = model_from_mapping({**base, "equations": ["p1*cos(theta) + x - p2/2"]})
    built = model_from_mapping({**base, "equations": [p1 * sympy.cos(t) + x - p2 / 2]})
    assert built.equations == text.equations and built.canonical_text() == text.canonical_text()
    for bad, words in ((p1 * sympy.exp(t) + x, "function exp is not allowed"),
                       (p1 * sympy.Symbol("q9") + x, "q9")):
        with pytest.raises(errors.ExpressionError, match=words) as info:
            model_from_mapping({**base, "equations": [x, bad]})
        assert "equations[1]" in str(info.value)


def test_an_equation_void_on_the_circle_is_refused_and_one_that_is_not_is_kept():
    """(cos^2 + sin^2 - 1) * f says nothing on the circle; adding it to an equation is harmless."""
    def model(eq):
        return {"name": "m", "sensors": ["theta", "x"], "angles": ["theta"],
                "parameters": ["p1"], "equations": [eq]}

    with pytest.raises(ModelError, match="vanishes identically on the unit circles"):
        model_from_mapping(model("(cos(theta)**2 + sin(theta)**2 - 1)*(p1 - x)"))
    kept = model_from_mapping(model("cos(theta)**2 + sin(theta)**2 - 1 + p1 - x"))
    assert len(kept.equations) == 1


@pytest.mark.parametrize("equation", ["t*x - p", "t - p", "cos(t) + t**2 - p"])
def test_an_angle_outside_sin_and_cos_is_refused(equation):
    with pytest.raises(ModelError, match="appears outside sin/cos") as info:
        model_from_mapping({"name": "m", "sensors": ["t", "u", "x"], "angles": ["t", "u"],
                            "parameters": ["p"], "equations": ["cos(u) + " + equation]})
    assert info.value.field == "equations[0]" and info.value.value == "t"


def test_angles_inside_sin_and_cos_are_accepted_also_through_shared_definitions():
    m = model_from_mapping({"name": "m", "sensors": ["t", "x"], "angles": ["t"],
                            "parameters": ["p"], "definitions": {"r": "p*cos(t) + x*sin(t)"},
                            "equations": ["r*r + r - sin(t)**2*x"]})
    assert m.angles == ("t",)
