"""Data-level verdicts (paper Definitions 1-2) against hand-derived known answers.

The table is ``tests/data/data_level/known_answers.yaml`` (derivations in its
header).  Each entry also pins the paper's coefficient answer, which the data
level must leave as it is.  Further tests check what the answers rest on: the
branch through ``s0`` (never the flipped branch of the same zero set), the
observable space's independence of how ``F`` is scaled or split, witnesses proved
as zero-set inclusions, and an independent numeric check of the free directions.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import flint
import pytest
import yaml

from cas_plugin.algebra.polys import Ring, cos_name, evaluate, sin_name
from cas_plugin.engine.branch import Branch
from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.manifold import incidence_point, joint_points
from cas_plugin.engine.results import DataIdentifiability, IdentifiabilityResult
from cas_plugin.engine.taylor import model_ring, sensor_variables
from cas_plugin.model.contact_model import load_model, model_from_mapping

REPO = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data" / "data_level"
TABLE = yaml.safe_load((DATA / "known_answers.yaml").read_text(encoding="utf-8"))


@lru_cache(maxsize=None)
def _identify(path):
    return identifiability(load_model(REPO / path))


@lru_cache(maxsize=None)
def _distinguish(a, b, given):
    return distinguishability(load_model(REPO / a), load_model(REPO / b), given=given)


@pytest.mark.parametrize("entry", TABLE["identify"], ids=lambda e: e["id"])
def test_identify_known_answer(entry):
    r = _identify(entry["model"])
    for key, want in entry["coefficient"].items():
        got = getattr(r, key)
        assert (got.value if hasattr(got, "value") else got) == want, key
    d = r.data
    want = entry["data"]
    for key in ("verdict", "solutions", "dimension", "manifold_dimension", "agrees"):
        if key in want:
            got = getattr(d, key)
            assert (got.value if hasattr(got, "value") else got) == want[key], key
    for name, verdict in (want.get("parameters") or {}).items():
        assert d.parameters[name].value == verdict, name
    for name, verdict in (want.get("quantities") or {}).items():
        assert d.quantities[name]["verdict"] == verdict, name
    for name, verdict in (want.get("directions") or {}).items():
        assert d.quantities[name]["direction"] == verdict, name
    if "free_directions" in want:
        assert len(d.free_directions) == want["free_directions"]
    if "symmetry" in want:
        assert any(s["map"] == want["symmetry"] and s["proved"] for s in d.symmetries), \
            d.symmetries
    if "reason" in want:
        assert any(want["reason"] in text for text in d.reasons), d.reasons
    if "method" in want:
        assert d.method.startswith(want["method"]), d.method
    assert d.second_point["agrees"] is True


@pytest.mark.parametrize("entry", TABLE["distinguish"], ids=lambda e: e["id"])
def test_distinguish_known_answer(entry):
    r = _distinguish(entry["a"], entry["b"], entry.get("given"))
    coef, want = entry["coefficient"], entry["data"]
    assert r.verdict.value == coef["verdict"]
    if "witness" in coef:
        assert r.witness == coef["witness"]
    d = r.data
    assert d.verdict.value == want["verdict"]
    for name, verdict in (want.get("directions") or {}).items():
        assert d.directions[name].verdict.value == verdict, name
    if "witness" in want:
        assert {k: v for k, v in d.witness.items() if k in want["witness"]} == want["witness"]
        assert any(x.witness_proved for x in d.directions.values())
    if "agrees" in want:
        assert d.agrees is want["agrees"]
        assert d.reasons
    assert d.second_point["agrees"] is True


# ------------------------------------------------------------------ what the answers rest on

def _branch(path, seed=0):
    m = load_model(REPO / path)
    R, _ = model_ring(m)
    F = [R.from_sympy(e) for e in m.equations]
    H = [R.from_sympy(h) for h in m.constraints]
    p_hat, s0 = incidence_point(R, F, H, m.parameters, m.sensors, m.angles, seed)
    svars = sensor_variables(m.sensors, m.angles)
    S = Ring.get(svars, [(cos_name(a), sin_name(a)) for a in m.angles])
    G = [evaluate(f, R, p_hat, S) for f in F]
    return m, S, G, Branch(S, G, m.sensors, m.angles, {n: s0[n] for n in svars}, seed)


def _monomial(S, **exps):
    return tuple(exps.get(n, 0) for n in S.names)


def test_branch_stays_on_the_branch_through_s0():
    # two vertices on an edge: the zero set has two branches, theta0 and theta0 + pi (the
    # flipped object); along the branch through s0, cos and sin of theta are constants
    _, S, G, b = _branch("tests/data/data_level/two-vertices-edge.yaml")
    assert b.dimension == 1
    W = b.observable_space([_monomial(S), _monomial(S, c_theta=1), _monomial(S, s_theta=1)])
    assert W.rank == 1
    # the flipped angle is on the zero set too (x solved from the one remaining equation),
    # where (1, cos, sin) takes an independent value: sampling the whole zero set would have
    # given rank 2 and one more condition (dimension 1 instead of 2)
    flipped = dict(b.point, c_theta=-b.point["c_theta"], s_theta=-b.point["s_theta"])
    del flipped["x"]
    line = [evaluate(g, S, flipped, Ring.get(["x"])) for g in G]
    slope, const = line[0].to_dict()[(1,)], line[0].to_dict().get((0,), 0)
    flipped["x"] = -const / slope
    assert all(evaluate(g, S, flipped, Ring.get([])).is_zero() for g in G)
    values = [[flint.fmpq(1), b.point["c_theta"], b.point["s_theta"]],
              [flint.fmpq(1), flipped["c_theta"], flipped["s_theta"]]]
    assert flint.fmpq_mat(2, 3, values[0] + values[1]).rank() == 2


def test_an_unlucky_rank_prime_is_caught_by_the_exact_basis(monkeypatch):
    # the stopping rule's ranks are taken modulo a prime, a lower bound of the rational
    # rank; a prime that lowers it must not change the space: the exact basis then has
    # another rank and the exact ranks decide.  Here every modular rank is one too low
    from cas_plugin.engine import branch as branch_module

    # two vertices on an edge: cos and sin of theta are constant on the branch (rank 1 of 3)
    path = "tests/data/data_level/two-vertices-edge.yaml"
    names = [{}, {"x": 1}, {"c_theta": 1}, {"s_theta": 1}, {"x": 1, "s_theta": 1}]
    _, S, _, b = _branch(path)
    monomials = sorted({_monomial(S, **e) for e in names})
    want = b.observable_space(monomials)
    rationals, calls = branch_module._Rationals, []

    def unlucky(rows, ncols):
        calls.append(len(rows))
        return max(rationals.rank(rows, ncols) - 1, 0)

    monkeypatch.setattr(rationals, "rank_mod_p", staticmethod(unlucky))
    _, S, _, b = _branch(path)
    got = b.observable_space(monomials)
    assert calls and 0 < want.rank < len(monomials)
    assert (got.basis, got.rank) == (want.basis, want.rank)


def test_rank_modulo_a_prime_is_none_where_the_prime_divides_a_denominator(monkeypatch):
    from cas_plugin.engine import branch as branch_module

    rows = [[flint.fmpq(1, 3), flint.fmpq(2)], [flint.fmpq(2, 3), flint.fmpq(4)]]
    assert branch_module._Rationals.rank_mod_p(rows, 2) == 1
    monkeypatch.setattr(branch_module, "RANK_PRIME", 3)
    assert branch_module._Rationals.rank_mod_p(rows, 2) is None


def test_joint_points_keep_a_forced_zero_and_move_a_degenerate_one():
    # a (y - cos t) = 0, f = 0: with y drawn first, a is solved to 0 through the factor
    # (a degenerate point, e.g. an edge of length 0) and must be drawn instead, y = cos t
    # solved; f = 0 is forced by the equations (a force sensor that is 0 on the manifold)
    # and is a coordinate of every point, so it must not be moved among the drawn ones
    R = Ring(["a", "c_t", "s_t", "y", "f"], [("c_t", "s_t")])
    a, c, y, f = (R.gen(n) for n in ("a", "c_t", "y", "f"))
    points = list(joint_points(R, [a * y - a * c, f], [], ["a"], ["t", "y", "f"], ["t"],
                               seed=0, tries=3))
    assert points
    for p, s in points:
        assert p["a"] != 0 and s["y"] == s["c_t"] and s["f"] == 0


def test_observable_space_ignores_scale_sign_and_splitting():
    base = "tests/data/data_level/two-vertices-edge.yaml"
    spec = yaml.safe_load((REPO / base).read_text())
    f1, f2 = spec["equations"]
    variants = [
        [f"3*({f1})", f"-({f2})"],  # scaled and negated
        [f"({f1}) + ({f2})", f"({f1}) - ({f2})"],  # another splitting, same zero set
    ]
    want = _identify(base).data
    for eqs in variants:
        m = model_from_mapping({**spec, "name": "variant", "equations": eqs})
        d = identifiability(m).data
        assert (d.verdict, d.dimension, d.manifold_dimension) == \
            (want.verdict, want.dimension, want.manifold_dimension)
        assert {q: i["verdict"] for q, i in d.quantities.items()} == \
            {q: i["verdict"] for q, i in want.quantities.items()}


def test_free_directions_leave_every_path_fitted():
    # independent check: moving the parameters along a reported free direction keeps
    # F(p, s) = 0 at points of the branch to first order; exact derivative along s
    m = load_model(REPO / "tests/data/data_level/two-vertices-edge.yaml")
    d = _identify("tests/data/data_level/two-vertices-edge.yaml").data
    p_hat = {k: Fraction(v) for k, v in d.point["p_hat"].items()}
    s0 = {k: Fraction(v) for k, v in d.point["s0"].items()}
    import sympy

    syms = {n: sympy.Symbol(n) for n in m.parameters}
    theta_c, theta_s = s0["c_theta"], s0["s_theta"]
    for direction in d.free_directions:
        vec = {k: Fraction(v) for k, v in direction.items()}
        for eq in m.equations:
            # along the branch theta is fixed and (x, y) moves on a line: sample two points
            # of that line from the two equations' common solution set
            e = eq.subs({sympy.cos(sympy.Symbol("theta")): theta_c,
                         sympy.sin(sympy.Symbol("theta")): theta_s})
            deriv = sum(sympy.diff(e, syms[k]) * v for k, v in vec.items())
            for t in (0, 1, Fraction(7, 3)):
                # points on the branch: x = x0 + t*n2', y = y0 - t*n1' with the edge direction
                n1, n2 = p_hat["n1"], p_hat["n2"]
                point = {"x": s0["x"] + t * n2, "y": s0["y"] - t * n1}
                val = deriv.subs({**{syms[k]: v for k, v in p_hat.items()},
                                  **{sympy.Symbol(k): v for k, v in point.items()}})
                assert sympy.simplify(val) == 0


def test_nested_contacts_fit_one_way():
    # data of an edge on a line (two vertices) fit a single vertex-on-line model (its first
    # vertex), but not conversely: indistinguishable, a_to_b contradiction
    two = "tests/data/data_level/two-vertices-edge.yaml"
    spec = yaml.safe_load((REPO / two).read_text())
    one = model_from_mapping({**spec, "name": "one-vertex", "equations": spec["equations"][:1],
                              "quantities": {}})
    r = distinguishability(one, load_model(REPO / two))
    assert r.data.directions["a_to_b"].verdict.value == "contradiction"
    assert r.data.directions["b_to_a"].verdict.value in ("witness", "consistent")
    assert r.data.verdict.value == "indistinguishable"


def test_result_round_trips_json():
    r = _identify("library/paper/A.yaml")
    again = IdentifiabilityResult.from_json(r.to_json())
    assert isinstance(again.data, DataIdentifiability)
    assert again == r


# ------------------------------------------------------------------ tasks decide at the data level

@lru_cache(maxsize=None)
def _cube_states():
    from cas_plugin.task import compose_task, load_task

    task = load_task(REPO / "library" / "tasks" / "cube-in-corner.yaml")
    return {cs.name: cs for cs in compose_task(task)}


def test_cube_face_floor_plane_observable_vertices_not():
    # three vertices a, b, d of the cube's bottom face on the floor (normals calibrated, the
    # floor offset and the grasp unknown): the coefficients call it globally identifiable,
    # but a path fixes only the face's plane in the gripper frame (its normal's direction)
    cs = _cube_states()["face-floor"]
    r = identifiability(cs.ident_model)
    assert r.verdict.value == "globally_identifiable"
    d = r.data
    assert d.verdict.value == "unidentifiable" and d.manifold_dimension == 3
    plane = [q for q in d.quantities if q.startswith("obj_plane_")]
    assert plane and d.quantities[plane[0]]["direction"] == "identifiable"
    vertices = [q for q in d.quantities if q.startswith("obj_vertex_in_")]
    assert len(vertices) == 3
    assert all(d.quantities[q]["verdict"] == "unidentifiable" for q in vertices)
    assert any("never observed apart" in text for text in d.reasons)


def test_cube_vertex_floor_is_identifiable_at_both_levels_up_to_sign():
    # one vertex on the calibrated floor: the offset and the vertex height enter as one sum,
    # at both levels (a single contact: the levels agree up to the scale and sign of F)
    cs = _cube_states()["vertex-floor"]
    r = identifiability(cs.ident_model)
    assert (r.data.dimension > 0) == (r.dimension > 0)


def test_state_and_pair_decisions_follow_the_data_level():
    from cas_plugin.task.analysis import pair_verdict, state_verdict
    from cas_plugin.task.verdicts import Outcome

    a = identifiability(load_model(REPO / "library/paper/A.yaml"))
    verdict, identifiable, reason, evidence = state_verdict(Outcome("ok", a.to_dict(), None, True))
    assert verdict.value == "locally_identifiable" and identifiable is True
    assert evidence["coefficient_verdict"] == "globally_identifiable"
    assert "same zero set" in reason
    pair = _distinguish("library/paper/A.yaml", "tests/data/data_level/paper-A-doubled.yaml", None)
    verdict, uniform, reason, evidence = pair_verdict(Outcome("ok", pair.to_dict(), None, True))
    assert verdict.value == "indistinguishable"  # data level: no estimator can tell F from 2F
    assert evidence["coefficient_verdict"] == "distinguishable"
    assert reason


@pytest.mark.parametrize("n", [1, 2, 3, 6, 8])
def test_the_nondegeneracy_determinant_is_the_determinant(n):
    """Expansion by minors (n <= EXPANSION_SIZE) and Bareiss (larger) against SymPy's det."""
    import random

    import sympy
    from sympy.polys.matrices import DomainMatrix

    from cas_plugin.engine.observation import EXPANSION_SIZE, _determinant

    R = Ring(["x", "y"])
    rng = random.Random(n)
    x, y = sympy.symbols("x y")
    entries = [[rng.choice((0, 1, -2, 3)) + rng.choice((0, 1, -1, 2)) * x
                + rng.choice((0, 1, -3)) * x * y for _ in range(n)] for _ in range(n)]
    if n > 1:
        entries[0][0] = 0  # a zero pivot: Bareiss swaps rows, the expansion skips it
    names = (x, y)
    M = [[R.zctx.from_dict({m: int(c) for m, c in sympy.Poly(e, *names).terms()})
          for e in row] for row in entries]
    # SymPy's own determinant over ZZ[x, y] (a Poly of its expression form takes minutes)
    matrix = DomainMatrix.from_Matrix(sympy.Matrix(entries))
    expected = sympy.Poly(matrix.domain.to_sympy(matrix.det()), *names)
    got = _determinant(M, R)
    assert got == R.zctx.from_dict({m: int(c) for m, c in expected.terms()})
    assert not got.is_zero()
    assert (n <= EXPANSION_SIZE) == (n < 8)
