"""The geometry layer: paper equations reproduced, hand-derived verdicts, formations, errors."""

from __future__ import annotations

import random
from fractions import Fraction
from pathlib import Path

import pytest
import sympy

from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.results import Identifiability
from cas_plugin.errors import GeometryError, ModelError
from cas_plugin.geometry import (Edge, PoseSpec, Side, Slot, contact_formation, edge_edge, edge_face,
                                 edge_vertex, face_edge, face_face, face_vertex, feature_from_data,
                                 planar_edge_edge, reduce_circles, vertex_edge, vertex_face)
from cas_plugin.model.contact_model import dump_model, load_model

PAPER = Path(__file__).resolve().parents[2] / "library" / "paper"
G, L, U = (Identifiability.GLOBALLY, Identifiability.LOCALLY, Identifiability.UNIDENTIFIABLE)


def side(role, dim, features, rotation=None, translation=None):
    data = {"features": features}
    if rotation is not None:
        data["rotation"] = rotation
    if translation is not None:
        data["translation"] = translation
    return Side.from_data(data, role, dim)


# --- the paper's models built from geometry -------------------------------------------------

def model_a():
    env = side("environment", 2, [{"kind": "edge", "direction": [1, 0], "offset": "u"}], {"z": "u"})
    obj = side("object", 2, [{"kind": "vertex", "point": ["u", "u"]}])
    return vertex_edge(env, obj, name="geo-A")


def model_b():
    env = side("environment", 2, [{"kind": "vertex", "point": ["u", "u"]}])
    obj = side("object", 2, [{"kind": "edge", "direction": [1, 0], "offset": "u"}], {"z": "u"})
    return edge_vertex(env, obj, name="geo-B")


def model_vertex_face(rotation, normal=(0, 0, 1), vertex=("u", "u", "u")):
    env = side("environment", 3, [{"kind": "face", "normal": list(normal), "offset": "u"}],
               rotation)
    obj = side("object", 3, [{"kind": "vertex", "point": list(vertex)}])
    return vertex_face(env, obj, name="geo-vf")


# parameter renaming builder name -> paper name; the paper's own files are the reference
RENAME = {
    "A": (model_a, {"ce": "p1", "se": "p2", "vm_x": "p3", "vm_y": "p4", "de": "p5"}),
    "B": (model_b, {"cm": "q1", "sm": "q2", "ve_x": "q3", "ve_y": "q4", "dm": "q5"}),
    "C": (lambda: model_vertex_face({"z": "u", "y": "u", "x": "u"}),
          {"ce_z": "p1", "se_z": "p2", "ce_y": "p3", "se_y": "p4", "ce_x": "p5", "se_x": "p6",
           "vm_x": "p7", "vm_y": "p8", "vm_z": "p9", "de": "p10"}),
    "Cprime": (lambda: model_vertex_face({"z": "u", "y": "u", "x": 0}),
               {"ce_z": "p1", "se_z": "p2", "ce_y": "p3", "se_y": "p4", "vm_x": "p7",
                "vm_y": "p8", "vm_z": "p9", "de": "p10"}),
    "D": (lambda: model_vertex_face({"z": "u", "y": "u", "x": 0}, normal=(1, 0, 0)),
          {"ce_z": "q1", "se_z": "q2", "ce_y": "q3", "se_y": "q4", "vm_x": "q7", "vm_y": "q8",
           "vm_z": "q9", "de": "q10"}),
}


def renamed(expr, rename):
    return expr.xreplace({sympy.Symbol(k): sympy.Symbol(v) for k, v in rename.items()})


@pytest.mark.parametrize("paper", sorted(RENAME))
def test_builders_reproduce_paper_equations(paper):
    """Eqs. (12), (13), (19), (23), (24): identical polynomials in sin/cos after renaming."""
    build, rename = RENAME[paper]
    ours, theirs = build(), load_model(PAPER / f"{paper}.yaml")
    assert sorted(rename[p] for p in ours.parameters) == sorted(theirs.parameters)
    assert (ours.sensors, ours.angles) == (theirs.sensors, theirs.angles)
    assert len(ours.equations) == len(theirs.equations) == 1
    assert sympy.expand(renamed(ours.equations[0], rename) - theirs.equations[0]) == 0
    assert {sympy.expand(renamed(h, rename)) for h in ours.constraints} == \
        {sympy.expand(h) for h in theirs.constraints}


def test_paper_face_normals_are_declared_quantities():
    # K1-K3 of eq. (19) and the normals of (23), (24) as the builder's quantity
    for paper in ("C", "Cprime", "D"):
        build, rename = RENAME[paper]
        ours, theirs = build(), load_model(PAPER / f"{paper}.yaml")
        normal = [renamed(c, rename) for c in ours.quantity("env_face_normal_in_world")]
        assert [sympy.expand(a - b) for a, b in zip(normal, theirs.quantity("face_normal"))] \
            == [0, 0, 0]


# --- an independent numeric check of the closure equation ------------------------------------

def _circle(rng):
    t = Fraction(rng.randint(-40, 40), rng.randint(1, 40))
    return (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)


def _matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))]
            for i in range(len(a))]


def _apply(m, v):
    return [sum(m[i][k] * v[k] for k in range(len(v))) for i in range(len(m))]


def _rz(c, s):
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def _ry(c, s):
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def _rx(c, s):
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def _value(model, values):
    subs = {sympy.Symbol(k): sympy.Rational(v.numerator, v.denominator) for k, v in values.items()
            if not k.startswith(("cos_", "sin_"))}
    for a in model.angles:
        subs[sympy.cos(sympy.Symbol(a))] = sympy.Rational(*_frac(values[f"cos_{a}"]))
        subs[sympy.sin(sympy.Symbol(a))] = sympy.Rational(*_frac(values[f"sin_{a}"]))
    return [Fraction(str(e.xreplace(subs))) for e in model.equations]


def _frac(f):
    return f.numerator, f.denominator


def _random_point(model, rng):
    values = {}
    for a in model.angles:
        values[f"cos_{a}"], values[f"sin_{a}"] = _circle(rng)
    for h in model.constraints:  # every constraint is a circle c**2 + s**2 - 1
        c, s = sorted(str(x) for x in h.free_symbols)
        c, s = (c, s) if c.startswith("c") else (s, c)
        values[c], values[s] = _circle(rng)
    for p in model.parameters:
        values.setdefault(p, Fraction(rng.randint(-9, 9), rng.randint(1, 9)))
    for x in model.positions:
        values[x] = Fraction(rng.randint(-9, 9), rng.randint(1, 9))
    return values


def _gripper(v):
    r = _matmul(_matmul(_rz(v["cos_alpha"], v["sin_alpha"]), _ry(v["cos_beta"], v["sin_beta"])),
                _rx(v["cos_gamma"], v["sin_gamma"]))
    return r, [v["x"], v["y"], v["z"]]


def _rzy(v, tag):
    return _matmul(_rz(v[f"c{tag}_z"], v[f"s{tag}_z"]), _ry(v[f"c{tag}_y"], v[f"s{tag}_y"]))


def test_edge_edge_equation_is_the_projected_closure_residual():
    """F = (R_g d_m x d_e) . (g + R_g c_m - c_e), computed here with plain fractions."""
    env = side("environment", 3, [{"kind": "edge", "direction": [1, 0, 0], "point": [0, "u", "u"]}],
               {"z": "u", "y": "u"})
    obj = side("object", 3, [{"kind": "edge", "direction": [1, 0, 0], "point": [0, "u", "u"]}],
               {"z": "u", "y": "u"})
    model = edge_edge(env, obj, name="ee")
    rng = random.Random(7)
    for _ in range(3):
        v = _random_point(model, rng)
        rg, g = _gripper(v)
        re_, rm = _rzy(v, "e"), _rzy(v, "m")
        d_e, d_m = _apply(re_, [1, 0, 0]), _apply(rg, _apply(rm, [1, 0, 0]))
        c_e = _apply(re_, [0, v["le_y"], v["le_z"]])
        c_m = [a + b for a, b in zip(g, _apply(rg, _apply(rm, [0, v["lm_y"], v["lm_z"]])))]
        expected = _dot(_cross(d_m, d_e), [a - b for a, b in zip(c_m, c_e)])
        assert _value(model, v) == [expected]


def test_face_vertex_and_face_edge_equations_are_the_projected_closure_residual():
    """Face on the object: n = R_g R_m e_z, F = n . (g + R_g c - v) with n.c the face offset."""
    env = side("environment", 3, [{"kind": "vertex", "point": [0, 0, 0]},
                                  {"kind": "vertex", "point": ["k", 0, 0]}],
               {"z": "u", "y": "u"}, ["u", "u", "u"])
    obj = side("object", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}],
               {"z": "u", "y": "u"})
    model = face_edge(env, obj, name="fe")
    rng = random.Random(11)
    v = _random_point(model, rng)
    rg, g = _gripper(v)
    n = _apply(rg, _apply(_rzy(v, "m"), [0, 0, 1]))
    c = [Fraction(0), Fraction(0), v["dm"]]  # a point of the face with m.c = dm (m = R_m e_z)
    c_world = [a + b for a, b in zip(g, _apply(rg, _apply(_rzy(v, "m"), c)))]
    te = [v["te_x"], v["te_y"], v["te_z"]]
    ends = [te, [a + b for a, b in zip(te, _apply(_rzy(v, "e"), [v["ve2_x"], 0, 0]))]]
    expected = [_dot(n, [a - b for a, b in zip(c_world, p)]) for p in ends]
    assert _value(model, v) == expected
    # the single face-vertex PC is the same construction with one free vertex
    one = face_vertex(side("environment", 3, [{"kind": "vertex", "point": ["u", "u", "u"]}]), obj,
                      name="fv")
    w = _random_point(one, rng)
    rg, g = _gripper(w)
    n = _apply(rg, _apply(_rzy(w, "m"), [0, 0, 1]))
    c_world = [a + b for a, b in zip(g, _apply(rg, _apply(_rzy(w, "m"), [0, 0, w["dm"]])))]
    assert _value(one, w) == [_dot(n, [a - b for a, b in
                                       zip(c_world, [w["ve_x"], w["ve_y"], w["ve_z"]])])]


def test_face_face_equations_are_the_projected_closure_residuals():
    """F_i = K . (g + R_g (t_m + R_m c_i)) + de with K = Rz Ry e_z, R_m = Rz Ry Rx."""
    env = side("environment", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}],
               {"z": "u", "y": "u"})
    points = [[0, 0, 0], ["k", 0, 0], [0, "k", 0]]
    obj = side("object", 3, [{"kind": "vertex", "point": p} for p in points],
               {"z": "u", "y": "u", "x": "u"}, ["u", "u", "u"])
    model = face_face(env, obj, name="ff")
    v = _random_point(model, random.Random(5))
    rg, g = _gripper(v)
    k = _apply(_rzy(v, "e"), [0, 0, 1])
    rm = _matmul(_rzy(v, "m"), _rx(v["cm_x"], v["sm_x"]))
    tm = [v["tm_x"], v["tm_y"], v["tm_z"]]
    local = [[0, 0, 0], [v["vm2_x"], 0, 0], [0, v["vm3_y"], 0]]
    expected = []
    for c in local:
        vertex = [a + b for a, b in zip(g, _apply(rg, [x + y for x, y in zip(tm, _apply(rm, c))]))]
        expected.append(_dot(k, vertex) + v["de"])
    assert _value(model, v) == expected


# --- identifiability verdicts, derived by hand -------------------------------------------------

def test_planar_vertex_edge_is_globally_identifiable():
    # F = de + se*x - ce*y + ...: F_x = se, F_y = -ce fix the edge angle; the theta
    # coefficients are linear in (vm_x, vm_y) with determinant -(ce^2 + se^2) = -1; a0 gives de.
    r = identifiability(model_a())
    assert (r.verdict, r.solutions, r.dimension) == (G, 1, 0)


def test_planar_edge_vertex_is_globally_identifiable():
    # F_x = sm cos(t0) + cm sin(t0), F_y = sm sin(t0) - cm cos(t0): a rotation of (sm, -cm), so
    # the angle is unique; F_theta is linear in (ve_x, ve_y) with a non-zero determinant; a0: dm.
    r = identifiability(model_b())
    assert (r.verdict, r.solutions) == (G, 1)


def test_vertex_face_with_three_environment_angles_is_unidentifiable():
    # The first-order x, y, z coefficients give the unit normal K (2 degrees of freedom) from
    # three angles: a one-parameter family (rotations about the face normal, eq. 21). The
    # vertex and the offset still follow uniquely from K (eq. 22).
    r = identifiability(model_vertex_face({"z": "u", "y": "u", "x": "u"}))
    assert (r.verdict, r.dimension) == (U, 1)
    assert r.quantities["env_face_normal_in_world"]["verdict"] == G.value
    assert all(r.parameters[p] is G for p in ("vm_x", "vm_y", "vm_z", "de"))


def test_vertex_face_with_two_angles_is_locally_identifiable_with_its_symmetry():
    # K = (ce_z se_y, se_z se_y, ce_y): ce_y = K3 is unique, se_y = +-sqrt(1 - K3^2), then
    # (ce_z, se_z) = (K1, K2)/se_y: two solutions, the chart's double cover a -> a + pi,
    # b -> -b, which leaves the normal (a globally identifiable quantity) unchanged.
    r = identifiability(model_vertex_face({"z": "u", "y": "u", "x": 0}))
    assert (r.verdict, r.solutions) == (L, 2)
    assert r.quantities["env_face_normal_in_world"]["verdict"] == G.value
    maps = [s["map"] for s in r.symmetries if s["proved"]]
    assert maps == [{"ce_z": "-ce_z", "se_z": "-se_z", "se_y": "-se_y"}]


def test_known_angle_makes_the_reduced_vertex_face_globally_identifiable():
    # eq. (28): with se_y known, (ce_z, se_z) = (K1, K2)/se_y is unique and ce_y = K3.
    m = model_vertex_face({"z": "u", "y": "k", "x": 0})
    assert m.known == ("ce_y", "se_y")
    r = identifiability(m)
    assert (r.verdict, r.solutions) == (G, 1)


def test_face_vertex_with_two_angles_is_locally_identifiable():
    # n = R_g m with m = Rz Ry e_z = (cm_z sm_y, sm_z sm_y, cm_y): R_g(s0)^T (F_x, F_y, F_z) = m,
    # then the same double cover as vertex-face; the vertex follows linearly, dm from a0.
    obj = side("object", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}],
               {"z": "u", "y": "u"})
    env = side("environment", 3, [{"kind": "vertex", "point": ["u", "u", "u"]}])
    r = identifiability(face_vertex(env, obj, name="fv"))
    assert (r.verdict, r.solutions) == (L, 2)
    assert [s["map"] for s in r.symmetries] == [{"cm_z": "-cm_z", "sm_z": "-sm_z", "sm_y": "-sm_y"}]


def test_edge_edge_environment_edge_is_locally_identifiable():
    # The x, y, z coefficients are n = a x d_e (a = R_g(s0) d_m known); their angle derivatives
    # (da) x d_e fix the direction d_e = Rz Ry e_x. The chart (a, b) -> (a + pi, pi - b) gives
    # the same d_e with R' = R diag(1, -1, -1), so the cross coordinates flip: 2 solutions.
    env = side("environment", 3, [{"kind": "edge", "direction": [1, 0, 0], "point": [0, "u", "u"]}],
               {"z": "u", "y": "u"})
    obj = side("object", 3, [{"kind": "edge", "direction": [1, 0, 0], "point": [0, "k", "k"]}],
               {"z": "k", "y": "k"})
    r = identifiability(edge_edge(env, obj, name="ee"))
    assert (r.verdict, r.solutions) == (L, 2)
    assert r.symmetries[0]["map"] == {"ce_z": "-ce_z", "se_z": "-se_z", "ce_y": "-ce_y",
                                      "le_y": "-le_y", "le_z": "-le_z"}
    assert r.quantities["env_edge_direction_in_world"]["verdict"] == G.value


# --- formations ---------------------------------------------------------------------------------

def test_planar_edge_edge_formation_shares_the_edge_and_the_object_pose():
    env = side("environment", 2, [{"kind": "edge", "direction": [1, 0], "offset": "u"}], {"z": "u"})
    obj = side("object", 2, [{"kind": "vertex", "point": [0, 0]},
                             {"kind": "vertex", "point": ["k", 0]}], {"z": "u"}, ["u", "u"])
    m = planar_edge_edge(env, obj, name="pee")
    assert len(m.equations) == 2
    first, second = ({str(s) for s in eq.free_symbols} for eq in m.equations)
    # both contacts use the one environment edge and the one object pose; vertex 1 sits at the
    # object origin (v1 = t_m), so only vertex 2 = t_m + k R_m e_x sees the object rotation
    assert {"ce", "se", "de", "tm_x", "tm_y"} <= first & second
    assert {"cm", "sm", "vm2_x"} <= second - first
    assert m.known == ("vm2_x",)
    # v1 = t_m, v2 = t_m + k R_m e_x: both vertices are determined by the edge contacts
    assert identifiability(m).verdict is G


@pytest.mark.parametrize("builder, count", [(edge_face, 2), (face_face, 3)])
def test_spatial_formations_have_one_equation_per_vertex_and_share_the_face(builder, count):
    env = side("environment", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}],
               {"z": "u", "y": "u"})
    points = [[0, 0, 0], ["k", 0, 0], [0, "k", 0]][:count]
    obj = side("object", 3, [{"kind": "vertex", "point": p} for p in points],
               {"z": "u", "y": "u"}, ["u", "u", "u"])
    m = builder(env, obj, name="f")
    assert len(m.equations) == count
    for i, eq in enumerate(m.equations):
        names = {str(s) for s in eq.free_symbols}
        assert {"ce_z", "se_z", "ce_y", "se_y", "de", "tm_x", "tm_y", "tm_z"} <= names
        assert ("cm_z" in names) == (i > 0)  # vertex 1 is the object origin
    assert len(m.constraints) == 4  # two environment and two object angle pairs, once each


def test_formation_builders_check_the_contact_kinds():
    env = side("environment", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}])
    obj = side("object", 3, [{"kind": "vertex", "point": ["u", "u", "u"]}])
    with pytest.raises(GeometryError, match="vertex-face"):
        face_face(env, obj, name="x")  # one vertex is one PC, not three
    with pytest.raises(GeometryError, match="not face-vertex"):
        vertex_face(side("environment", 3, [{"kind": "vertex", "point": [0, 0, 0]}]),
                    side("object", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}]),
                    name="x")


# --- the model round-trips through its YAML ------------------------------------------------------

def test_built_models_round_trip_through_yaml(tmp_path):
    for build, _ in RENAME.values():
        m = build()
        path = tmp_path / f"{m.name}.yaml"
        path.write_text(dump_model(m))
        assert load_model(path) == m


def test_reduce_circles_is_the_engine_normal_form():
    c, s, t = sympy.symbols("c s t")
    e = (c * sympy.cos(t) + s * sympy.sin(t)) ** 2 + (s * sympy.cos(t) - c * sympy.sin(t)) ** 2
    assert reduce_circles(e, [(c, s), (sympy.cos(t), sympy.sin(t))]) == 1


# --- bad geometry --------------------------------------------------------------------------------

def test_zero_length_edge_direction_is_rejected():
    with pytest.raises(GeometryError, match="zero-length edge direction") as exc:
        feature_from_data({"kind": "edge", "direction": [0, 0], "offset": "u"}, dim=2,
                          where="env.features[0]")
    assert exc.value.field == "env.features[0].direction"
    with pytest.raises(GeometryError, match="zero-length"):
        Edge(direction=(Fraction(0),) * 3, point=(Slot("unknown"),) * 3)


def test_unknown_feature_kind_is_rejected():
    with pytest.raises(GeometryError, match="unknown feature kind") as exc:
        feature_from_data({"kind": "sphere", "center": [0, 0, 0]}, dim=3)
    assert exc.value.value == "sphere" and "vertex, edge, face" in exc.value.hint


def test_known_face_normal_must_be_unit():
    with pytest.raises(GeometryError, match="unit vector") as exc:
        feature_from_data({"kind": "face", "normal": [1, 1, 0], "offset": "u"}, dim=3,
                          where="env.features[0]")
    assert exc.value.field == "env.features[0].normal" and exc.value.value == [1, 1, 0]
    # an exact rational unit normal is fine
    assert feature_from_data({"kind": "face", "normal": ["3/5", "4/5", 0], "offset": 0},
                             dim=3).normal[1] == Fraction(4, 5)


def test_contact_between_features_of_the_wrong_dimension_is_rejected():
    env3 = side("environment", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}])
    obj3 = side("object", 3, [{"kind": "vertex", "point": ["u", "u", "u"]}])
    obj2 = side("object", 2, [{"kind": "vertex", "point": ["u", "u"]}])
    with pytest.raises(GeometryError, match="3D in a 2D contact"):
        vertex_edge(env3, obj2, name="x")  # a spatial environment in a planar contact
    env2 = side("environment", 2, [{"kind": "edge", "direction": [1, 0], "offset": "u"}])
    with pytest.raises(GeometryError, match="edge-vertex contacts, not vertex-edge"):
        edge_vertex(env2, obj2, name="x")  # the edge is on the wrong side for this builder
    # a vertex against a vertex (both 0-dimensional) is no principal contact
    env_v = side("environment", 3, [{"kind": "vertex", "point": ["u", "u", "u"]}])
    with pytest.raises(GeometryError, match="no principal contact between a vertex .* vertex"):
        contact_formation(3, env_v, obj3, name="x")
    with pytest.raises(GeometryError, match="a face exists only in 3D"):
        feature_from_data({"kind": "face", "normal": [0, 1], "offset": "u"}, dim=2)
    with pytest.raises(GeometryError, match="2D point needs 2 entries"):
        side("object", 2, [{"kind": "vertex", "point": ["u", "u", "u"]}])


def test_other_bad_descriptions_are_rejected():
    with pytest.raises(GeometryError, match="no rotation axis 'y' in 2D"):
        PoseSpec.from_data({"rotation": {"y": "u"}}, dim=2)
    with pytest.raises(GeometryError, match="multiple of 90"):
        PoseSpec.from_data({"rotation": {"z": 45}}, dim=3)
    with pytest.raises(GeometryError, match="not on the unit circle"):
        PoseSpec.from_data({"rotation": {"z": [1, 1]}}, dim=3)
    with pytest.raises(GeometryError, match="not a slot"):
        Slot.parse("maybe")
    env = side("environment", 3, [{"kind": "edge", "direction": [1, 0, 0], "offset": "u"}])
    obj = side("object", 3, [{"kind": "edge", "direction": [1, 0, 0], "point": [0, "u", 0]}])
    with pytest.raises(GeometryError, match="a spatial edge needs a point"):
        edge_edge(env, obj, name="x")
    face = side("environment", 3, [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}])
    named = [{"kind": "vertex", "point": ["u", "u", "u"], "name": n} for n in ("A", "B")]
    assert "vmB_z" in edge_face(face, side("object", 3, named), name="x").parameters
    with pytest.raises(GeometryError, match="same parameter name"):
        edge_face(face, side("object", 3, [named[0], named[0]]), name="x")
    assert issubclass(GeometryError, ModelError)
