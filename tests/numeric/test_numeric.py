"""Numeric evidence (cas_plugin.numeric): simulated paths, multistart fits, Jacobian SVD.

The expected answers are derived by hand in the comments (or are the paper's);
none is read back from the code under test.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from cas_plugin.engine.results import Distinguishability, Identifiability
from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import model_from_mapping
from cas_plugin.numeric.compiled import CompiledModel, compile_model
from cas_plugin.numeric.distinguishability import NumericDistinguishability, fit_evidence
from cas_plugin.numeric.fitting import relation
from cas_plugin.numeric.identifiability import (CONDITION_RULE, NumericIdentifiability,
                                                identifiability_evidence)
from cas_plugin.numeric.simulation import sample_parameters, simulate_path

G, L, U = (Identifiability.GLOBALLY, Identifiability.LOCALLY, Identifiability.UNIDENTIFIABLE)


def tiny(name, equations, parameters, sensors=("x", "y"), angles=(), constraints=()):
    return model_from_mapping({"name": name, "sensors": list(sensors), "angles": list(angles),
                               "parameters": list(parameters), "equations": list(equations),
                               "constraints": list(constraints)})


def strip_seconds(d):
    if isinstance(d, dict):
        return {k: strip_seconds(v) for k, v in d.items() if k != "seconds"}
    if isinstance(d, list):
        return [strip_seconds(v) for v in d]
    return d


# -- compiled models and paths ------------------------------------------------------------------

def test_compiled_derivatives_match_finite_differences(paper_model):
    cm = CompiledModel(paper_model("A"))
    rng = np.random.default_rng(1)
    p = rng.normal(size=5)
    S = rng.normal(size=(4, 3))
    h = 1e-6
    fp = cm.f_p(p, S)
    fs = cm.f_s(p, S)
    for j in range(5):
        e = np.zeros(5)
        e[j] = h
        assert np.allclose((cm.f(p + e, S) - cm.f(p - e, S)) / (2 * h), fp[:, :, j], atol=1e-6)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        assert np.allclose((cm.f(p, S + e) - cm.f(p, S - e)) / (2 * h), fs[:, :, k], atol=1e-6)
    # H = p1^2 + p2^2 - 1, dH/dp = (2 p1, 2 p2, 0, 0, 0)
    assert np.allclose(cm.h_p(p), [[2 * p[0], 2 * p[1], 0, 0, 0]])


def test_fixed_points_form_gives_the_lambdified_values_and_derivatives():
    # a spatial catalogue model (rotations: many monomials in the parameters), at a point with
    # a parameter exactly zero (the derivative needs no division) and at a complex point
    from cas_plugin.numeric.targets import library_targets

    (model,), _ = library_targets(["3d-face-face-env2t-obj3t"], pairs=False)
    cm = CompiledModel(model)
    rng = np.random.default_rng(3)
    S = rng.normal(size=(6, cm.n_sensors))
    at = cm.at_points(S)
    for p in (np.where(np.arange(len(cm.parameters)) == 1, 0.0, rng.normal(size=len(cm.parameters))),
              rng.normal(size=len(cm.parameters)) + 1j * rng.normal(size=len(cm.parameters))):
        scale = 1 + np.abs(cm.f(p, S)).max()
        assert np.allclose(at.f(p), cm.f(p, S), rtol=0, atol=1e-12 * scale)
        h = 1e-6
        for j in range(cm.n_free):
            e = np.zeros(len(p))
            e[cm.free_index[j]] = h
            fd = (cm.f(p + e, S) - cm.f(p - e, S)) / (2 * h)
            assert np.allclose(at.f_p(p)[:, :, j], fd, rtol=1e-6, atol=1e-6 * scale)


def test_a_pair_space_and_a_fitted_subset_pick_columns_of_the_model_s_own_functions(paper_model):
    # model A in a larger, reordered sensor space with p2 held: the same numbers, by column,
    # and the compiled functions are shared (compiled once per model)
    model = paper_model("A")
    own = CompiledModel(model)
    wide = CompiledModel(model, ("z", "y", "theta", "x"), ("theta",),
                         [q for q in model.parameters if q != "p2"])
    assert wide._fn is own._fn
    rng = np.random.default_rng(2)
    p = rng.normal(size=5)
    S = rng.normal(size=(3, 4))
    S_own = S[:, [2, 3, 1]]  # theta, x, y
    assert np.allclose(wide.f(p, S), own.f(p, S_own))
    keep = [i for i, q in enumerate(model.parameters) if q != "p2"]
    assert np.allclose(wide.f_p(p, S), own.f_p(p, S_own)[:, :, keep])
    fs = wide.f_s(p, S)
    assert np.all(fs[:, :, 0] == 0)  # z enters no equation of A
    assert np.allclose(fs[:, :, [2, 3, 1]], own.f_s(p, S_own))
    assert np.allclose(wide.h_p(p), own.h_p(p)[:, keep])
    # the one-point float functions of path walks give the same numbers
    for s in S:
        assert np.allclose(wide.f_at(p, s), wide.f(p, s[None, :])[0], rtol=1e-13, atol=1e-13)
        assert np.allclose(wide.f_s_at(p, s), wide.f_s(p, s[None, :])[0], rtol=1e-13,
                           atol=1e-13)


def test_sampled_parameters_lie_on_the_constraints(paper_model):
    p = sample_parameters(paper_model("C"), seed=5)
    for a, b in (("p1", "p2"), ("p3", "p4"), ("p5", "p6")):
        assert p[a] ** 2 + p[b] ** 2 == 1  # exact rationals


@pytest.mark.parametrize("name", ["A", "B", "Cprime"])
def test_paths_lie_on_the_contact_manifold_away_from_gimbal_lock(paper_model, name):
    model = paper_model(name)
    p_hat = {k: float(v) for k, v in sample_parameters(model, 0).items()}
    path = simulate_path(model, p_hat, 25, seed=3)
    cm = compile_model(model)
    assert path.points.shape == (25, len(model.sensors))
    assert np.max(np.abs(cm.f(cm.vector(p_hat), path.points))) < 1e-10
    angles = path.points[:, cm.angle_index]
    assert np.all(np.abs(np.cos(angles)) >= 0.05) and np.all(np.abs(np.sin(angles)) >= 0.05)
    # kinematic models are affine in the positions: solved by one linear solve, no root finder
    assert set(path.solved) <= set(model.positions)
    # an exciting path: the points are spread, not repeated
    assert len(np.unique(path.points.round(6), axis=0)) == 25


def test_path_solves_a_nonlinear_sensor_with_the_root_finder():
    # x^2 + y^2 = r^2 is affine in neither position: the root finder places the points
    circle = tiny("circle", ["x**2 + y**2 - r**2"], ["r"])
    path = simulate_path(circle, {"r": 1.5}, 10, seed=0)
    assert np.allclose(np.hypot(path.points[:, 0], path.points[:, 1]), 1.5)


def test_newton_placement_converges_near_a_root_and_hands_over_outside_its_basin():
    from cas_plugin.numeric.simulation import _newton

    res = lambda x: np.array([x[0] ** 2 - 2.0])  # roots +-sqrt(2)
    jac = lambda x: np.array([[2.0 * x[0]]])
    assert np.isclose(_newton(res, jac, [1.3])[0], np.sqrt(2), atol=1e-13)
    assert np.isclose(_newton(res, jac, [-1.3])[0], -np.sqrt(2), atol=1e-13)  # the near root
    # a singular start (zero derivative): no step, Levenberg-Marquardt takes over
    assert _newton(res, jac, [0.0]) is None
    # no real root: the residual stops shrinking and Newton gives up
    assert _newton(lambda x: np.array([x[0] ** 2 + 1.0]), jac, [0.3]) is None


def test_a_walk_follows_the_branch_of_its_start():
    # two roots y = +-sqrt(r^2 - x^2): a connected path stays on the start's half-circle
    circle = tiny("circle", ["x**2 + y**2 - r**2"], ["r"])
    path = simulate_path(circle, {"r": 1.5}, 30, seed=3)
    sides = np.sign(path.points[:, path.sensors.index(path.solved[0])])
    assert len(set(sides)) == 1


def test_paths_are_deterministic(paper_model):
    model = paper_model("B")
    p_hat = {k: float(v) for k, v in sample_parameters(model, 2).items()}
    a = simulate_path(model, p_hat, 8, seed=4).points
    b = simulate_path(model, p_hat, 8, seed=4).points
    c = simulate_path(model, p_hat, 8, seed=5).points
    assert np.array_equal(a, b) and not np.allclose(a, c)


def test_relation_classifies_residual_multiples():
    fa = np.array([[1.0, 2.0], [3.0, -1.0], [0.5, 4.0], [2.0, 2.0]])
    assert relation(fa, fa)["kind"] == "identical"
    assert relation(fa, fa[:, ::-1])["kind"] == "permuted"
    assert relation(fa, fa @ np.array([[1.0, 2.0], [0.0, 1.0]]))["kind"] == "scaled"
    assert relation(fa, fa ** 2)["kind"] == "other"
    assert relation(fa, 0 * fa)["kind"] == "degenerate"


# -- identifiability: one tiny model per verdict kind, then the paper --------------------------

def test_global_tiny_model():
    # a*x + y - 1 = 0: a = (1 - y)/x from any one point with x != 0 -> unique
    e = identifiability_evidence(tiny("lin", ["a*x + y - 1"], ["a"]), path_length=6, starts=8)
    assert e.verdict is G and e.coefficient_verdict is G
    assert e.coefficients.rank == 1 and e.coefficients.clusters == 1 and e.found_true


def test_local_tiny_model_has_two_clusters():
    # a^2 x - 1 = 0 (the brief's example): a = +-1/sqrt(x) -> two real solutions
    e = identifiability_evidence(tiny("sq", ["a**2*x - 1"], ["a"], sensors=["x"]),
                                 path_length=5, starts=12)
    assert e.verdict is L and e.coefficient_verdict is L
    assert e.coefficients.clusters == 2
    values = sorted(s["a"] for s in e.coefficients.solutions)
    assert values[0] == pytest.approx(-values[1])


def test_unidentifiable_tiny_model_is_a_confirmed_continuum():
    # (a + b) x - 1 = 0 fixes only a + b: a line of solutions, Jacobian rank 1 < 2
    e = identifiability_evidence(tiny("sum", ["(a + b)*x - 1"], ["a", "b"], sensors=["x"]),
                                 path_length=5, starts=8)
    assert e.verdict is U and e.coefficient_verdict is U
    assert (e.coefficients.rank, e.coefficients.dimension) == (1, 1)
    assert e.coefficients.continuum_confirmed is True
    assert e.coefficients.singular_values[-1] < 1e-10 * e.coefficients.singular_values[0]
    # every fitted solution keeps a + b
    sums = {round(s["a"] + s["b"], 8) for s in e.coefficients.solutions}
    assert len(sums) == 1
    assert e.baseline["condition_number"] is None  # singular: the ref. [5] rule also says so
    assert e.baseline["rule_verdict"] == "unidentifiable"


def test_sign_twin_is_seen_by_data_but_not_by_coefficients():
    # F = a x + b y - a: (a, b) -> (-a, -b) multiplies F by -1 -- same zero set,
    # other coefficients; the constraint a^2 + b^2 = 1 keeps both on the circle
    m = tiny("twin", ["a*x + b*y - a"], ["a", "b"], constraints=["a**2 + b**2 - 1"])
    e = identifiability_evidence(m, path_length=8, starts=16)
    assert e.coefficient_verdict is G and e.verdict is L
    assert e.data.clusters == 2 and e.coefficients.clusters == 1
    assert [t["kind"] for t in e.twins] == ["scaled"] and e.twins[0]["matrix"] == [[-1.0]]


def test_unconstrained_scale_is_a_data_continuum():
    # a x + b y + c = 0 without constraint: (a, b, c) -> lambda (a, b, c) fits any path;
    # as functions they differ, so the coefficient test says globally identifiable
    e = identifiability_evidence(tiny("homog", ["a*x + b*y + c"], ["a", "b", "c"]),
                                 path_length=8, starts=8)
    assert e.coefficient_verdict is G
    assert e.verdict is U and e.data.dimension == 1
    assert e.excess == {"dimensions": 1, "rescaling": True, "unexcited": 0}


def test_paper_example_2_model_A(paper_model):
    # paper Example 2: A is globally identifiable (eq. 12); sensor data also admit the
    # F -> -F twin (p1, p2, p5) -> -(p1, p2, p5): the edge line is the same, its normal flipped
    e = identifiability_evidence(paper_model("A"), path_length=15, starts=12)
    assert e.coefficient_verdict is G and e.coefficients.rank == 5
    assert all(v is G for v in e.coefficients.parameters.values())
    assert e.verdict is L and e.data.clusters == 2
    twin = e.twins[0]
    assert twin["kind"] == "scaled" and twin["matrix"] == [[-1.0]]
    for k in ("p1", "p2", "p5"):
        assert twin["solution"][k] == pytest.approx(-e.p_hat[k], abs=1e-7)
    for k in ("p3", "p4"):
        assert twin["solution"][k] == pytest.approx(e.p_hat[k], abs=1e-7)
    assert e.baseline["condition_number"] is not None
    assert e.baseline["rows"] == 15 + 1


def test_paper_example_3_model_C_is_unidentifiable(paper_model):
    # paper Example 3 / eq. (21): the rotation about the face normal is free -> one-dimensional
    # family; the vertex p7-p9, the offset p10 and the face normal K stay fixed
    e = identifiability_evidence(paper_model("C"), path_length=15, starts=6)
    c = e.coefficients
    assert e.coefficient_verdict is U and (c.rank, c.dimension) == (9, 1)
    assert c.continuum_confirmed
    assert {k for k, v in c.parameters.items() if v is U} == {f"p{i}" for i in range(1, 7)}
    assert all(c.parameters[f"p{i}"] is G for i in (7, 8, 9, 10))
    assert c.quantities["face_normal"] is G and c.quantities["vertex_in_gripper"] is G
    assert e.baseline["rule_verdict"] == "unidentifiable"


def test_paper_example_3_reduced_model_Cprime(paper_model):
    # C' (eq. 23): the normal (p1 p4, p2 p4, p3) is unchanged by (p1, p2, p4) -> -(p1, p2, p4):
    # two parameter solutions, one face normal; p3 and p7-p10 unique
    e = identifiability_evidence(paper_model("Cprime"), path_length=15, starts=16)
    c = e.coefficients
    assert e.coefficient_verdict is L and c.clusters == 2 and c.rank == 8
    assert {k for k, v in c.parameters.items() if v is L} == {"p1", "p2", "p4"}
    assert c.quantities["face_normal"] is G
    # with the F -> -F twins the data see four solutions
    assert e.data.clusters == 4


def test_given_point_and_json_round_trip(paper_model):
    model = paper_model("B")
    p_hat = {k: str(v) for k, v in sample_parameters(model, 9).items()}  # fraction strings
    e = identifiability_evidence(model, p_hat=p_hat, path_length=10, starts=4, seed=2)
    assert e.p_hat == {k: float(__import__("fractions").Fraction(v)) for k, v in p_hat.items()}
    again = NumericIdentifiability.from_json(e.to_json())
    assert again == e
    json.dumps(e.to_dict(), allow_nan=False)  # strict JSON: no inf/nan anywhere


def test_identifiability_evidence_is_deterministic(paper_model):
    a = identifiability_evidence(paper_model("A"), path_length=8, starts=4, seed=3)
    b = identifiability_evidence(paper_model("A"), path_length=8, starts=4, seed=3)
    assert strip_seconds(a.to_dict()) == strip_seconds(b.to_dict())


def test_bad_sizes_are_rejected(paper_model):
    with pytest.raises(ModelError, match="positive"):
        identifiability_evidence(paper_model("A"), path_length=0)
    with pytest.raises(ModelError, match="p_hat misses a parameter"):
        identifiability_evidence(paper_model("A"), p_hat={"p1": 1.0})


def test_condition_rule_constant_is_the_papers():
    assert CONDITION_RULE == 100.0


# -- distinguishability --------------------------------------------------------------------

def test_paper_example_1_A_and_B_cannot_fit_each_other(paper_model):
    r = fit_evidence(paper_model("A"), paper_model("B"), path_length=15, starts=10)
    assert r.verdict is Distinguishability.DISTINGUISHABLE
    assert r.coefficient_verdict is Distinguishability.DISTINGUISHABLE
    for d in r.directions.values():
        assert d.verdict == "cannot_fit" and not d.coefficient_fit
        assert d.distance > 1e-3 and d.validation_distance > 1e-3  # far from an exact fit


def test_paper_example_4_Cprime_and_D_fit_each_other_exactly(paper_model):
    r = fit_evidence(paper_model("Cprime"), paper_model("D"), path_length=15, starts=10)
    assert r.coefficient_verdict is Distinguishability.INDISTINGUISHABLE
    for d in r.directions.values():
        assert d.verdict == "fits" and d.coefficient_fit
        assert d.relation["kind"] == "identical"
        assert d.distance < 1e-10 and d.validation_distance < 1e-10
    # the paper's eq. (27): q3 = p4 and q4 = -p3 (up to the C' symmetry signs), q7-q10 = p7-p10
    d = r.directions["a_to_b"]
    p, q = d.source_parameters, d.fitted
    for i in (7, 8, 9, 10):
        assert q[f"q{i}"] == pytest.approx(p[f"p{i}"], abs=1e-7)
    assert q["q4"] == pytest.approx(-p["p3"], abs=1e-7)
    assert abs(q["q3"]) == pytest.approx(abs(p["p4"]), abs=1e-7)


def test_paper_example_4_known_angle_makes_them_distinguishable(paper_model):
    r = fit_evidence(paper_model("Cprime"), paper_model("D"), given="p3=q3,p4=q4",
                     path_length=15, starts=10)
    assert r.verdict is Distinguishability.DISTINGUISHABLE
    assert r.given == {"p3": "q3", "p4": "q4"}
    # the held parameters are really held at the source's values
    d = r.directions["a_to_b"]
    assert d.fitted["q3"] == pytest.approx(d.source_parameters["p3"], abs=1e-6)
    assert all(v.distance > 1e-3 for v in r.directions.values())


def test_scaled_models_fit_as_zero_sets_only():
    # x - p and 2 x - 2 q have the same zero set but coefficients 1 vs 2
    a = tiny("a", ["x - p*y"], ["p"])
    b = tiny("b", ["2*x - 2*q*y"], ["q"])
    r = fit_evidence(a, b, path_length=6, starts=6)
    assert r.verdict is Distinguishability.INDISTINGUISHABLE
    assert r.coefficient_verdict is Distinguishability.DISTINGUISHABLE
    assert r.directions["a_to_b"].relation == {"kind": "scaled", "matrix": [[2.0]],
                                               "mismatch": pytest.approx(0, abs=1e-9)}


def test_complex_fit_explains_a_real_misfit():
    # B: x - q y - s^2 cannot fit A: x - p y - r with r < 0 over the reals; s = i sqrt(-r) does
    a = tiny("a", ["x - p*y - r"], ["p", "r"])
    b = tiny("b", ["x - q*y - s**2"], ["q", "s"])
    r = fit_evidence(a, b, path_length=8, starts=6, complex_starts=8,
                     points={"a_to_b": {"p": 0.5, "r": -2.25}})
    d = r.directions["a_to_b"]
    assert d.verdict == "cannot_fit"
    assert d.complex_fit["found"]
    s_re, s_im = d.complex_fit["solution"]["s"]
    assert abs(s_re) < 1e-6 and abs(s_im) == pytest.approx(1.5, abs=1e-6)
    assert r.directions["b_to_a"].verdict == "fits"  # r = s^2 always fits


def test_fit_evidence_round_trips_and_is_deterministic(paper_model):
    a = fit_evidence(paper_model("A"), paper_model("B"), path_length=6, starts=3, seed=1)
    b = fit_evidence(paper_model("A"), paper_model("B"), path_length=6, starts=3, seed=1)
    assert strip_seconds(a.to_dict()) == strip_seconds(b.to_dict())
    assert NumericDistinguishability.from_json(a.to_json()) == a


def test_a_fit_running_to_infinity_is_continued_until_it_has_escaped():
    # an edge-edge path fitted by a vertex on an edge of known angle: only the vertex sent to
    # infinity along the edge approaches it (distance ~ 1/|q|), and the solver may stop
    # anywhere on that run -- also inside the ambiguous band; continued, it escapes
    from cas_plugin.numeric.distinguishability import ESCAPE
    from cas_plugin.numeric.targets import library_targets

    _, [(a, b, _)] = library_targets(["2d-edge-edge-env1t-objk",
                                      "2d-edge-vertex-env0t-obj0t-known-angle"])
    d = fit_evidence(a, b).directions["a_to_b"]
    assert d.verdict == "degenerate" and d.converged == 0
    scale = max(1.0, max(abs(v) for v in d.source_parameters.values()))
    assert max(abs(v) for v in d.fitted.values()) > ESCAPE * scale


def test_multistart_drops_starts_whose_residuals_are_not_finite():
    from cas_plugin.numeric.fitting import multistart

    def res(u):  # finite only for u > 0
        return np.array([np.sqrt(u[0]) - 1.0, 0.0]) if u[0] > 0 else np.array([np.nan, 0.0])

    def jac(u):
        return np.array([[0.5 / np.sqrt(u[0]) if u[0] > 0 else np.nan], [0.0]])

    runs = multistart(res, jac, np.array([[-4.0], [4.0]]))
    assert len(runs) == 1 and abs(runs[0][0][0] - 1.0) < 1e-9 and runs[0][1] < 1e-12
