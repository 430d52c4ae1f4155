"""Force-torque wrench models (cas_plugin.geometry.wrench): hand-derived known answers.

The nested-state tests use a calibrated floor (normal ``e_z``, fixed; its height ``de``
known and given equal in both models, as a task shares it) and unknown vertex positions
in the gripper, named ``a``, ``b``, ``c`` in every state, so the states share parameter
names as a task's would.
"""

from __future__ import annotations

import time

import pytest
import sympy

from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.observation import METHOD, Observation
from cas_plugin.engine.results import DirectionVerdict
from cas_plugin.engine.taylor import model_ring
from cas_plugin.errors import GeometryError
from cas_plugin.geometry.contacts import Side, contact_formation
from cas_plugin.geometry.frames import gripper_pose, reduce_circles
from cas_plugin.geometry.wrench import (WRENCH_SENSORS, contact_wrenches, eliminate_multipliers,
                                        with_wrench, wrench_formation)
from cas_plugin.model.contact_model import load_model

ALPHA, BETA, GAMMA = sympy.symbols("alpha beta gamma")
X, Y, Z = sympy.symbols("x y z")
W = sympy.symbols(WRENCH_SENSORS[3])
TRIG = [(sympy.cos(a), sympy.sin(a)) for a in (ALPHA, BETA, GAMMA)]
FLOOR = {"features": [{"kind": "face", "normal": [0, 0, 1], "offset": "k"}]}
ENGINE_SECONDS = 60


def _env(data=FLOOR):
    return Side.from_data(data, "environment", dim=3)


def _vertices(names, point=("u", "u", "u")):
    return Side.from_data({"features": [{"kind": "vertex", "point": list(point), "name": n}
                                        for n in names]}, "object", dim=3)


def _zero(expr, pairs=TRIG) -> bool:
    return reduce_circles(sympy.expand(expr), pairs) == 0


def _timed(call, *args, **kwargs):
    start = time.perf_counter()
    result = call(*args, **kwargs)
    seconds = time.perf_counter() - start
    assert seconds < ENGINE_SECONDS, f"engine call took {seconds:.0f} s"
    return result


# --- the wrench of one contact ----------------------------------------------------------------

def test_vertex_on_tilted_face_wrench_is_n_and_c_cross_n():
    # face normal n = (3/5, 0, 4/5) (fixed); the vertex (1, 0, 0) of the gripper is at
    # c = R e_x + (x, y, z), R e_x = (cos a cos b, sin a cos b, -sin b) for R = Rz Ry Rx;
    # c x n = (4/5 c_y, 3/5 c_z - 4/5 c_x, -3/5 c_y) by hand
    env = _env({"features": [{"kind": "face", "normal": ["3/5", 0, "4/5"], "offset": 0}]})
    [w] = contact_wrenches(3, env, _vertices([""], (1, 0, 0)))
    cx = X + sympy.cos(ALPHA) * sympy.cos(BETA)
    cy = Y + sympy.sin(ALPHA) * sympy.cos(BETA)
    cz = Z - sympy.sin(BETA)
    r = sympy.Rational
    expected = [r(3, 5), 0, r(4, 5), r(4, 5) * cy, r(3, 5) * cz - r(4, 5) * cx, -r(3, 5) * cy]
    assert all(_zero(a - b) for a, b in zip(w, expected)), list(w)


def test_planar_vertex_on_edge_wrench():
    # edge along x, normal (d_y, -d_x) = (0, -1); the vertex at the gripper origin is at
    # c = (x, y): W = (n_x, n_y, c_x n_y - c_y n_x) = (0, -1, -x)
    env = Side.from_data({"features": [{"kind": "edge", "direction": [1, 0], "offset": 0}]},
                         "environment", dim=2)
    obj = Side.from_data({"features": [{"kind": "vertex", "point": [0, 0]}]}, "object", dim=2)
    [w] = contact_wrenches(2, env, obj)
    assert list(w) == [0, -1, -X]
    m = wrench_formation(2, env, obj, name="ve")
    assert m.sensors == ("theta", "x", "y", "f_x", "f_y", "m_z")
    # rank 1 of 3 components: two equations, f_x = 0 and f_y x - m_z = 0 (up to sign)
    fx, fy, mz = sympy.symbols("f_x f_y m_z")
    assert len(m.equations) == 3
    assert {sympy.expand(e) for e in m.equations[1:]} <= {fx, -fx, fy * X - mz, mz - fy * X}


def test_face_vertex_wrench_uses_the_environment_vertex():
    # a face of the gripped object (normal e_z in the gripper) on the environment vertex c:
    # n = R e_z (third column of R), c = (vex, vey, vez) in the world, W = (n, c x n)
    env = Side.from_data({"features": [{"kind": "vertex", "point": ["u", "u", "u"]}]},
                         "environment", dim=3)
    obj = Side.from_data({"features": [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}]},
                         "object", dim=3)
    [w] = contact_wrenches(3, env, obj)
    R = gripper_pose(3)[0].rotation
    n = R[:, 2]
    c = sympy.Matrix(sympy.symbols("ve_x ve_y ve_z"))
    assert all(_zero(a - b) for a, b in zip(w, list(n) + list(c.cross(n))))


# --- rank and minors --------------------------------------------------------------------------

@pytest.mark.parametrize("names, rank", [("a", 1), ("ab", 2), ("abc", 3)])
def test_rank_and_generating_minors(names, rank):
    env = _env({"rotation": {"z": "k", "y": "k"},
                "features": [{"kind": "face", "normal": [0, 0, 1], "offset": "k"}]})
    obj = _vertices(names)
    pose = contact_formation(3, env, obj, name="pose")
    wrenches = contact_wrenches(3, env, obj)
    elim = eliminate_multipliers(pose, wrenches)
    assert elim.rank == rank and len(elim.columns) == rank
    assert len(elim.equations) == 6 - rank  # the codimension: no redundant minor
    for e in elim.equations:
        assert sympy.expand(e) != 0
        assert sympy.expand(e).free_symbols & set(W)  # each involves the wrench
        assert sympy.Poly(sympy.expand(e), *W).total_degree() == 1  # linear in w
    # every w = sum lambda_i W_i satisfies them (the multipliers are eliminated exactly)
    lam = sympy.symbols(f"lam1:{len(names) + 1}")
    w = sum((l * Wi for l, Wi in zip(lam, wrenches)), sympy.zeros(6, 1))
    pairs = TRIG + [(sympy.Symbol("ce_z"), sympy.Symbol("se_z")),
                    (sympy.Symbol("ce_y"), sympy.Symbol("se_y"))]
    for e in elim.equations:
        assert _zero(e.xreplace(dict(zip(W, w))), pairs)
    # and a wrench off the span violates one: a pure moment about the face normal
    n = wrenches[0][:3, 0]
    off = {**dict(zip(W, w)), **{W[3 + i]: w[3 + i] + n[i] for i in range(3)}}
    assert not all(_zero(e.xreplace(off), pairs) for e in elim.equations)


def test_face_minors_are_f_parallel_n_and_m_orthogonal_n():
    # three vertices of a face: span {(f n, m) : m . n = 0}; after the area factor is divided
    # out the minors are two components of f x n (up to a parameter factor) and n . m, here
    # with n = (ce_z se_y, se_z se_y, ce_y)
    env = _env({"rotation": {"z": "k", "y": "k"},
                "features": [{"kind": "face", "normal": [0, 0, 1], "offset": "k"}]})
    m = wrench_formation(3, env, _vertices("abc"), name="face")
    ce_z, se_z, ce_y, se_y = sympy.symbols("ce_z se_z ce_y se_y")
    n = sympy.Matrix([ce_z * se_y, se_z * se_y, ce_y])
    f, mom = sympy.Matrix(W[:3]), sympy.Matrix(W[3:])
    physical = [sympy.expand(c) for c in f.cross(n)] + [sympy.expand(n.dot(mom))]
    got = [sympy.expand(e) for e in m.equations[3:]]
    assert len(got) == 3

    def proportional(e, g):  # equal up to a factor of the parameters (a content divided out)
        ratio = sympy.cancel(g / e)
        return ratio != 0 and not ratio.free_symbols & set(W)

    assert all(any(proportional(e, g) for g in physical) for e in got), got
    assert any(proportional(e, physical[3]) for e in got)  # m . n = 0 itself


def test_full_rank_raises_a_clear_error():
    # three independent planar wrenches span all of (f_x, f_y, m_z): no equation is left
    m = load_model("paper-A")
    with pytest.raises(GeometryError, match="components"):
        eliminate_multipliers(m, [sympy.Matrix([1, 0, 0]), sympy.Matrix([0, 1, 0]),
                                  sympy.Matrix([0, 0, 1])])


# --- the engine: nested states ----------------------------------------------------------------

def _pair(small, large, wrench):
    build = wrench_formation if wrench else contact_formation
    a = build(3, _env(), _vertices(small), name=f"on-floor-{small}")
    b = build(3, _env(), _vertices(large), name=f"on-floor-{large}")
    return a, b, _timed(distinguishability, a, b, given={"de": "de"})


FITS = (DirectionVerdict.WITNESS, DirectionVerdict.CONSISTENT)


@pytest.mark.parametrize("names", ["ab", "abc"])
def test_floor_wrench_models_have_a_smooth_rational_point(names):
    # f_x = f_y = m_z = 0 on the whole manifold: coordinates of a smooth point, not a
    # degenerate draw, so the model has its branch through s0 and a rank condition
    m = wrench_formation(3, _env(), _vertices(names), name=f"on-floor-{names}")
    R, _ = model_ring(m)
    obs = Observation(R, [R.from_sympy(e) for e in m.equations], [], m.parameters,
                      m.sensors, m.angles, seed=0)
    assert obs.method == METHOD and obs.chart_rank == len(m.equations)
    assert obs.s0["f_x"] == obs.s0["f_y"] == obs.s0["m_z"] == 0


@pytest.mark.parametrize("small, large", [("a", "ab"), ("ab", "abc")])
def test_pose_alone_nested_states_are_indistinguishable(small, large):
    # the fit of the smaller state holds at both random points; the other direction is
    # refused at one point and (wrongly, through the degenerate fit) accepted at the other
    a, b, r = _pair(small, large, wrench=False)
    assert r.data.verdict.value == "indistinguishable"
    assert r.data.second_point["agrees"]


@pytest.mark.parametrize("small, large", [("a", "ab"), ("ab", "abc")])
def test_pose_alone_the_smaller_state_fits_the_larger_ones_motions(small, large):
    a, b, r = _pair(small, large, wrench=False)
    # every motion of the larger state keeps the smaller state's vertices on the floor
    # (vertex: the same vertex; edge in the face: any two points of the face, a family)
    assert r.data.directions["b_to_a"].verdict in FITS
    assert r.data.second_point["directions"]["b_to_a"] in ("witness", "consistent")
    assert r.data.verdict.value != "distinguishable"


def test_with_wrench_an_edges_data_are_not_fitted_by_a_vertex():
    a, b, r = _pair("a", "ab", wrench=True)
    # the edge's wrenches fill a 2-dimensional span, the vertex's a line
    assert r.data.directions["b_to_a"].verdict is DirectionVerdict.CONTRADICTION
    assert r.data.second_point["directions"]["b_to_a"] == "contradiction"


def _planar_obj(names):
    return Side.from_data({"features": [{"kind": "vertex", "point": ["u", "u"], "name": n}
                                        for n in names]}, "object", dim=2)


@pytest.fixture(scope="module")
def planar_pair():
    """A tilted environment edge (normal (4/5, -3/5)): a vertex (rank 1) and an edge (rank 2)
    of the manipulated polygon on it, with the wrench, and their distinguishability."""
    env = Side.from_data({"features": [{"kind": "edge", "direction": ["3/5", "4/5"],
                                        "offset": "k"}]}, "environment", dim=2)
    pv, pe = (wrench_formation(2, env, _planar_obj(n), name=f"on-edge-{n}") for n in ("a", "ab"))
    return env, pv, pe, _timed(distinguishability, pv, pe, given={"de": "de"})


def test_planar_with_wrench_an_edges_data_are_not_fitted_by_a_vertex(planar_pair):
    env, pv, pe, r = planar_pair
    assert [str(e) for e in pe.equations[2:]] == ["3*f_x + 4*f_y"]  # f parallel to n only
    pose = _timed(distinguishability, contact_formation(2, env, _planar_obj("a"), name="pv"),
                  contact_formation(2, env, _planar_obj("ab"), name="pe"), given={"de": "de"})
    assert pose.data.directions["b_to_a"].verdict in FITS
    assert r.data.directions["b_to_a"].verdict is DirectionVerdict.CONTRADICTION


def test_planar_with_wrench_nested_states_are_distinguishable(planar_pair):
    r = planar_pair[3]
    assert r.data.directions["a_to_b"].verdict is DirectionVerdict.CONTRADICTION
    assert r.data.verdict.value == "distinguishable"


def test_with_wrench_a_face_s_data_are_not_fitted_by_an_edge():
    a, b, r = _pair("ab", "abc", wrench=True)
    assert r.data.directions["b_to_a"].verdict is DirectionVerdict.CONTRADICTION


@pytest.mark.parametrize("small, large", [("a", "ab"), ("ab", "abc")])
def test_with_wrench_nested_states_are_distinguishable(small, large):
    a, b, r = _pair(small, large, wrench=True)
    assert r.data.directions["a_to_b"].verdict is DirectionVerdict.CONTRADICTION
    assert r.data.verdict.value == "distinguishable"


# --- the engine: single-contact catalogue and paper models ------------------------------------

def test_catalogue_vertex_face_keeps_its_identifiability_with_wrench():
    env = _env({"rotation": {"z": "k", "y": "k", "x": 0},
                "features": [{"kind": "face", "normal": [0, 0, 1], "offset": "k"}]})
    obj = _vertices([""])
    lib = load_model("3d-vertex-face-envk-obj0t")
    assert contact_formation(3, env, obj, name=lib.name).canonical_text() == lib.canonical_text()
    ft = wrench_formation(3, env, obj, name=lib.name)
    assert ft.name == lib.name + "-ft" and ft.parameters == lib.parameters
    assert ft.known == lib.known and len(ft.equations) == 1 + 5
    pose, force = _timed(identifiability, lib), _timed(identifiability, ft)
    assert pose.verdict.value == force.verdict.value == "globally_identifiable"
    assert pose.data.verdict.value == force.data.verdict.value == "globally_identifiable"


def _paper_ft(model, normal, vertex):
    grip = gripper_pose(3)[0]
    n = sympy.Matrix(sympy.sympify(normal))
    c = grip.point(sympy.Matrix(sympy.symbols(vertex)))
    return with_wrench(model, [n.col_join(c.cross(n))], note="wrench from eq. (23)/(24)")


def test_paper_cprime_wrench_model_is_the_pose_model_plus_five_minors():
    C = load_model("paper-Cprime")
    ft = _paper_ft(C, ["p1*p4", "p2*p4", "p3"], "p7 p8 p9")
    assert ft.name == "paper-Cprime-ft" and ft.sensors == C.sensors + WRENCH_SENSORS[3]
    assert ft.equations[0] == C.equations[0] and len(ft.equations) == 6
    assert "rank 1" in ft.description


@pytest.mark.slow
def test_paper_cprime_and_d_stay_indistinguishable_with_wrench():
    # a vertex on one of two orthogonal faces (Example 4): the 90-degree rotation of the
    # environment about its front face maps C' to D, and it maps the wrench too (the line of
    # action is the face normal through the same vertex), so the witness (27) survives
    # (about 60 s here; with eq. (28) given the pair is distinguishable at both levels, but
    # that call takes about 210 s and is not run)
    C, D = load_model("paper-Cprime"), load_model("paper-D")
    cf = _paper_ft(C, ["p1*p4", "p2*p4", "p3"], "p7 p8 p9")
    df = _paper_ft(D, ["q1*q3", "q2*q3", "-q4"], "q7 q8 q9")
    r = distinguishability(cf, df)
    assert r.data.verdict.value == "indistinguishable"
    assert r.data.witness == {"q1": "p1", "q2": "p2", "q3": "p4", "q4": "-p3", "q7": "p7",
                              "q8": "p8", "q9": "p9", "q10": "p10"}


@pytest.mark.slow
def test_paper_cprime_keeps_its_data_level_identifiability_with_wrench():
    # the data level is unchanged: 4 solutions, the sign changes of the normal's
    # parameterization ((p1, p2, p4) -> -, which keeps n, and (p3, p4, p10) -> -, which flips
    # n and the offset), since W and -W span the same line.  The coefficient verdict is not
    # kept: (p1, p2, p4) -> - changes the sign of the minors f_x p2 - f_y p1, ..., which the
    # coefficient test (equal Taylor coefficients, not equal zero sets) counts as a difference
    C = load_model("paper-Cprime")
    cf = _paper_ft(C, ["p1*p4", "p2*p4", "p3"], "p7 p8 p9")
    pose, force = identifiability(C), identifiability(cf)
    assert pose.data.verdict.value == force.data.verdict.value == "locally_identifiable"
    assert pose.data.solutions == force.data.solutions == 4
    assert (pose.verdict.value, force.verdict.value) == ("locally_identifiable",
                                                         "globally_identifiable")
