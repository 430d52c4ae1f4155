"""Data-driven known answers (tests/data/known_answers/*.yaml), plus independent checks.

Every entry runs the engine once; each expected key is its own test, so a wrong
``nu`` does not hide a right verdict.  The second half re-derives some answers
without the engine (SymPy algebra, exact and floating-point evaluation): the
witnesses and symmetries the engine reports are substituted into the models, the
certificates of Example 1 are reduced by hand, and two claims of the paper are
checked (after eq. 22 and in eq. 21) rather than copied.

Expectation keys
----------------
identify: verdict, solutions, real_solutions, dimension, multiplicity, parameters,
parameter_values, quantities ({name: verdict}), free_parameters ({count, among}),
symmetries (list of maps, each proved), nu, nu_prefix, nu_certificate, certificate
(a set), order, bounds (a subset), second_point_agrees.
distinguish: verdict, uniform_verdict, order, nu, nu_generic, nu_certificate, witness,
directions ({direction: {strength: verdict}}), direction_nu, certificates (sets),
direction_witness, bounds (a subset), second_point_agrees.
"""

from __future__ import annotations

import math
import random
import shutil
from fractions import Fraction
from functools import lru_cache
from itertools import zip_longest
from pathlib import Path

import pytest
import sympy
import yaml

from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.model.contact_model import load_model, model_from_mapping
from cas_plugin.model.expressions import parse_expression

REPO = Path(__file__).resolve().parents[2]
TABLE_DIR = Path(__file__).resolve().parents[1] / "data" / "known_answers"


def _entries():
    out = []
    for path in sorted(TABLE_DIR.glob("*.yaml")):
        for entry in yaml.safe_load(path.read_text(encoding="utf-8")):
            out.append((path.stem, entry))
    return out


ENTRIES = _entries()
BY_ID = {f"{stem}:{e['id']}": e for stem, e in ENTRIES}


def _model(spec):
    if isinstance(spec, str):
        return load_model(REPO / spec)
    return model_from_mapping(spec)


@lru_cache(maxsize=None)
def run(key: str):
    entry = BY_ID[key]
    options = dict(entry.get("options") or {})
    if entry["check"] == "identify":
        return identifiability(_model(entry["model"]), **options)
    return distinguishability(_model(entry["model"]), _model(entry["model_b"]),
                              given=entry.get("given"), **options)


# ---------------------------------------------------------------- key checkers

def _as_set(labels):
    return set(labels)


def check_identify(result, key, expected):
    d = result.to_dict()
    if key in ("verdict", "solutions", "real_solutions", "dimension", "multiplicity", "nu",
               "nu_prefix", "nu_certificate", "order", "parameters", "parameter_values"):
        assert d[key] == expected
    elif key == "quantities":
        assert {q: info["verdict"] for q, info in d["quantities"].items()} == expected
    elif key == "free_parameters":
        free = d["free_parameters"]
        assert len(free) == expected["count"]
        assert set(free) <= set(expected.get("among", free))
    elif key == "symmetries":
        assert all(s["proved"] for s in d["symmetries"]), d["symmetries"]
        got = {frozenset(s["map"].items()) for s in d["symmetries"]}
        assert got == {frozenset(m.items()) for m in expected}
    elif key == "certificate":
        assert _as_set(d["certificate"]) == _as_set(expected)
        assert d["nu_certificate"] == len(expected)
    elif key == "bounds":
        assert {k: d["bounds"][k] for k in expected} == expected
    elif key == "second_point_agrees":
        assert d["second_point"]["agrees"] is expected, d["notes"]
        assert any(n.startswith("DISAGREEMENT") for n in d["notes"]) is not expected
    else:  # pragma: no cover - a typo in a table
        pytest.fail(f"unknown identify expectation {key!r}")


def check_distinguish(result, key, expected):
    d = result.to_dict()
    if key in ("verdict", "uniform_verdict", "order", "nu", "nu_generic", "nu_certificate",
               "witness"):
        assert d[key] == expected
    elif key == "directions":
        got = {dr: {s: d["directions"][dr][s]["verdict"] for s in strengths}
               for dr, strengths in expected.items()}
        assert got == expected
    elif key == "direction_nu":
        got = {dr: {s: d["directions"][dr][s]["nu"] for s in strengths}
               for dr, strengths in expected.items()}
        assert got == expected
    elif key == "certificates":
        for dr, strengths in expected.items():
            for s, labels in strengths.items():
                assert _as_set(d["certificate"][dr][s]) == _as_set(labels), (dr, s)
                assert d["directions"][dr][s]["certificate_minimum"] is True
    elif key == "direction_witness":
        for dr, mapping in expected.items():
            r = d["directions"][dr]["generic"]
            assert r["witness"] == mapping and r["witness_proved"] is True
    elif key == "bounds":
        assert {k: d["bounds"][k] for k in expected} == expected
    elif key == "second_point_agrees":
        assert d["second_point"]["agrees"] is expected, d["notes"]
        assert any(n.startswith("DISAGREEMENT") for n in d["notes"]) is not expected
    else:  # pragma: no cover
        pytest.fail(f"unknown distinguish expectation {key!r}")


def _params():
    for stem, entry in ENTRIES:
        key = f"{stem}:{entry['id']}"
        xfails = entry.get("xfail") or {}
        for name in entry["expect"]:
            marks = [pytest.mark.xfail(strict=True, reason=xfails[name])] if name in xfails else []
            yield pytest.param(key, name, id=f"{key}:{name}", marks=marks)


@pytest.mark.parametrize("entry_key, name", list(_params()))
def test_known_answer(entry_key, name):
    entry = BY_ID[entry_key]
    result = run(entry_key)
    checker = check_identify if entry["check"] == "identify" else check_distinguish
    checker(result, name, entry["expect"][name])


def test_table_is_complete():
    ids = [key for key in BY_ID]
    assert len(ids) == len(ENTRIES), "duplicate ids"
    verdicts = {(e["check"], e["expect"].get("verdict")) for _, e in ENTRIES}
    for kind in [("identify", "globally_identifiable"), ("identify", "locally_identifiable"),
                 ("identify", "unidentifiable"), ("distinguish", "distinguishable"),
                 ("distinguish", "indistinguishable")]:
        assert kind in verdicts
    for _, e in ENTRIES:
        assert set(e["xfail"] if "xfail" in e else ()) <= set(e["expect"]), e["id"]


# ---------------------------------------------------------------- independent checks

def _symbols(model):
    return {n: sympy.Symbol(n) for n in model.parameters + model.sensors}


def _map_to_sympy(mapping, names):
    """``{"q3": "-p4"}`` -> SymPy substitution, parsed with the whitelist parser."""
    syms = {n: sympy.Symbol(n) for n in names}
    return {sympy.Symbol(k): parse_expression(v, syms) for k, v in mapping.items()}


def vanishes_modulo(expr, hypotheses, trig_angles):
    """Whether ``expr`` is 0 modulo ``hypotheses`` and cos^2 + sin^2 = 1 (SymPy Gröbner)."""
    expr = sympy.expand(expr)
    if expr == 0:
        return True
    trig = {}
    for a in trig_angles:
        t = sympy.Symbol(a)
        trig[sympy.cos(t)], trig[sympy.sin(t)] = sympy.Symbol(f"C_{a}"), sympy.Symbol(f"S_{a}")
    expr = expr.xreplace(trig)
    hyps = [sympy.expand(h).xreplace(trig) for h in hypotheses]
    hyps += [trig[sympy.cos(sympy.Symbol(a))] ** 2 + trig[sympy.sin(sympy.Symbol(a))] ** 2 - 1
             for a in trig_angles]
    gens = sorted(set().union(expr.free_symbols, *(h.free_symbols for h in hyps)), key=str)
    basis = sympy.groebner(hyps, *gens, order="grevlex")
    return basis.reduce(expr)[1] == 0


WITNESS_ENTRIES = [k for k, e in BY_ID.items()
                   if e["check"] == "distinguish" and e["expect"].get("witness")]
SYMMETRY_ENTRIES = [k for k, e in BY_ID.items()
                    if e["check"] == "identify" and e["expect"].get("symmetries")]


@pytest.mark.parametrize("entry_key", WITNESS_ENTRIES)
def test_reported_witness_maps_one_model_onto_the_other(entry_key):
    # F_B(phi(p), s) == F_A(p, s) modulo H_A: substituted and reduced outside the engine
    entry = BY_ID[entry_key]
    a, b = _model(entry["model"]), _model(entry["model_b"])
    result = run(entry_key)
    phi = _map_to_sympy(result.witness, a.parameters)
    # an equation without a partner must vanish on its own (zip_longest, not zip)
    for fa, fb in zip_longest(a.equations, b.equations, fillvalue=sympy.Integer(0)):
        assert vanishes_modulo(fb.xreplace(phi) - fa, a.constraints, a.angles)
    for hb in b.constraints:
        assert vanishes_modulo(hb.xreplace(phi), a.constraints, a.angles)


@pytest.mark.parametrize("entry_key", SYMMETRY_ENTRIES)
def test_reported_symmetries_leave_the_model_unchanged(entry_key):
    m = _model(BY_ID[entry_key]["model"])
    for sym in run(entry_key).symmetries:
        sigma = _map_to_sympy(sym["map"], m.parameters)
        for f in m.equations:
            assert vanishes_modulo(f.xreplace(sigma) - f, m.constraints, m.angles)
        for h in m.constraints:
            assert vanishes_modulo(h.xreplace(sigma), m.constraints, m.angles)


FAMILY_ENTRIES = [k for k, e in BY_ID.items()
                  if e["check"] == "identify" and (e["expect"].get("dimension") or 0) > 0]


@pytest.mark.parametrize("entry_key", FAMILY_ENTRIES)
def test_reported_family_contains_p_hat(entry_key):
    result = run(entry_key)
    m = _model(BY_ID[entry_key]["model"])
    syms = {n: sympy.Symbol(n) for n in m.parameters}
    p_hat = {syms[k]: sympy.Rational(Fraction(v).numerator, Fraction(v).denominator)
             for k, v in result.point["p_hat"].items()}
    assert result.family
    for relation in result.family:
        lhs, rhs = relation.split(" = ")
        assert rhs == "0"
        assert parse_expression(lhs.replace("^", "**"), syms).xreplace(p_hat) == 0, relation


def test_example_1_certificates_by_hand(paper_model):
    # Generic (i): (a3 - b3) + (a5 - b5) = -p1, so {a3=b3, a5=b5} forces p1 = 0.
    # Uniform: b5^2 + b6^2 = (q1^2 + q2^2)(c^2 + s^2), so with a5 = a6 = 0 and H_b: 1 = 0.
    from cas_plugin.engine.taylor import graded_indices

    a, b = paper_model("A"), paper_model("B")

    def coeff(model, index):
        mi = [m for k in range(3) for m in graded_indices(3, k)][index]
        expr = model.equations[0]
        for i in mi:
            expr = sympy.diff(expr, sympy.Symbol(model.sensors[i]))
        return expr

    p1 = sympy.Symbol("p1")
    assert sympy.expand((coeff(a, 3) - coeff(b, 3)) + (coeff(a, 5) - coeff(b, 5)) + p1) == 0
    a5, a6 = coeff(a, 5), coeff(a, 6)
    assert a5 == 0 and a6 == 0
    b5, b6 = coeff(b, 5), coeff(b, 6)
    one = (b5 ** 2 + b6 ** 2) - b.constraints[0]
    assert vanishes_modulo(one - 1, [], ["theta"])


def _rational_point(model, seed):
    """Exact rational p on the unit circles of its constraints (pairs in constraint order)."""
    rng = random.Random(seed)
    values = {}
    for h in model.constraints:
        u, v = sorted(h.free_symbols, key=lambda s: int(s.name[1:]))
        t = Fraction(rng.randint(2, 20), rng.randint(1, 20))
        values[u], values[v] = (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)
    for n in model.parameters:
        values.setdefault(sympy.Symbol(n), Fraction(rng.randint(-20, 20), rng.randint(1, 20)))
    return {k: sympy.Rational(v.numerator, v.denominator) for k, v in values.items()}


@pytest.mark.parametrize("name, unknowns, first, second", [
    ("C", ["p7", "p8", "p9", "p10"], ["", "alpha", "beta", "gamma"], ["alpha", "alpha"]),
    ("Cprime", ["p7", "p8", "p9", "p10"], ["", "alpha", "beta", "gamma"], ["alpha", "alpha"]),
])
def test_after_eq_22_first_order_is_rank_3_not_4(paper_model, name, unknowns, first, second):
    # The paper says a0, a4, a5, a6 are independent in p7..p10.  They are linear in
    # (p7, p8, p9, p10); at a random p and s their coefficient matrix has rank 3, because the
    # three angle derivatives are K.(w x R v) with every axis w x K perpendicular to K.
    # Adding the second-order F_alpha_alpha (a22) gives rank 4.
    m = paper_model(name)
    p = _rational_point(m, seed=5)
    rng = random.Random(9)
    s = {}
    for n in m.sensors:
        if n in m.angles:
            t = sympy.Rational(rng.randint(2, 20), rng.randint(1, 20))
            s[sympy.cos(sympy.Symbol(n))] = (1 - t * t) / (1 + t * t)
            s[sympy.sin(sympy.Symbol(n))] = 2 * t / (1 + t * t)
        else:
            s[sympy.Symbol(n)] = sympy.Rational(rng.randint(-20, 20), rng.randint(1, 20))
    fixed = {k: v for k, v in p.items() if k.name not in unknowns}

    def row(derivs):
        expr = m.equations[0]
        for d in derivs:
            expr = sympy.diff(expr, sympy.Symbol(d))
        expr = sympy.expand(expr.xreplace(fixed)).xreplace(s)
        return [sympy.diff(expr, sympy.Symbol(u)) for u in unknowns]

    rows = [row([d] if d else []) for d in first]
    assert sympy.Matrix(rows).rank() == 3
    assert sympy.Matrix(rows + [row(second)]).rank() == 4


def test_eq_21_p3_is_not_fixed_in_model_C(paper_model):
    # eq. (21) keeps p3 = p3_hat, but K3 = p3 p5 is what is fixed and p5 is free: choose another
    # p5 on its circle, p3 = K3 / p5, p4 = sqrt(1 - p3^2), and (p1, p2) from K1, K2 (a 2x2 system;
    # p1^2 + p2^2 = 1 follows).  F(p, s) = F(p_hat, s) at random s, yet p3 != p3_hat.
    m = paper_model("C")
    rng = random.Random(2)
    hat = {"p1": 0.6, "p2": 0.8, "p3": 0.28, "p4": 0.96, "p5": 0.8, "p6": 0.6,
           "p7": 0.3, "p8": -1.1, "p9": 0.7, "p10": 2.0}
    k1 = hat["p1"] * hat["p4"] * hat["p5"] + hat["p2"] * hat["p6"]
    k2 = hat["p2"] * hat["p4"] * hat["p5"] - hat["p1"] * hat["p6"]
    k3 = hat["p3"] * hat["p5"]
    other = dict(hat)
    other["p5"], other["p6"] = 0.6, 0.8
    other["p3"] = k3 / other["p5"]
    other["p4"] = math.sqrt(1 - other["p3"] ** 2)
    a, bb = other["p4"] * other["p5"], other["p6"]  # K1 = a p1 + bb p2, K2 = a p2 - bb p1
    det = a * a + bb * bb
    other["p1"], other["p2"] = (a * k1 - bb * k2) / det, (bb * k1 + a * k2) / det
    assert abs(other["p1"] ** 2 + other["p2"] ** 2 - 1) < 1e-12
    assert abs(other["p3"] - hat["p3"]) > 0.05
    params = [sympy.Symbol(n) for n in m.parameters]
    sensors = [sympy.Symbol(n) for n in m.sensors]

    def f(p_values, s_values):
        subs = dict(zip(params, p_values)) | dict(zip(sensors, s_values))
        return float(m.equations[0].evalf(subs=subs))

    for _ in range(10):
        s = [rng.uniform(-3, 3) for _ in m.sensors]
        assert abs(f([other[n] for n in m.parameters], s)
                   - f([hat[n] for n in m.parameters], s)) < 1e-9
    # and the engine agrees: p3 is not identifiable in C
    assert run("paper:ex3-C").parameters["p3"].value == "unidentifiable"


# ---------------------------------------------------------------- exact mode agrees

needs_singular = pytest.mark.skipif(shutil.which("Singular") is None,
                                    reason="Singular not on PATH (CI installs it)")


def _agreement(exact, generic):
    assert exact.mode == "exact"
    assert (exact.verdict, exact.dimension, exact.solutions) == (
        generic.verdict, generic.dimension, generic.solutions)
    assert exact.parameters == generic.parameters
    assert not [n for n in exact.notes if n.startswith("DISAGREEMENT")], exact.notes


@needs_singular
@pytest.mark.parametrize("name", ["A", "Cprime", "C"])
def test_exact_mode_agrees_with_generic(paper_model, name):
    from cas_plugin.engine.exact import exact_identifiability

    exact = exact_identifiability(paper_model(name), budget=120)
    assert exact.backend == "singular"
    _agreement(exact, identifiability(paper_model(name)))


def test_exact_mode_without_singular_agrees(paper_model, monkeypatch):
    from cas_plugin.engine import exact as exact_module

    monkeypatch.setattr(exact_module, "singular_path", lambda: None)
    result = exact_module.exact_identifiability(paper_model("A"), budget=120)
    assert result.backend == "sympy"
    _agreement(result, identifiability(paper_model("A")))
