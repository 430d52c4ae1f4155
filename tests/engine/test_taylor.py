"""Taylor coefficients (paper eqs. 7-9, 14, 15): order, values, zeros and duplicates.

Reference values are the paper's printed expressions (eq. 14 for model A, eq. 15 for
B), first checked against SymPy's own derivatives so that a transcription slip
cannot hide, then compared with the engine's coefficients as reduced polynomials
in p, cos and sin.
"""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
import sympy

from cas_plugin.algebra.polys import value_at
from cas_plugin.engine.bounds import n_c
from cas_plugin.engine.taylor import (TaylorSeries, coefficient_rows, graded_indices, model_ring,
                                      n_coefficients)

p1, p2, p3, p4, p5 = sympy.symbols("p1 p2 p3 p4 p5")
q1, q2, q3, q4, q5 = sympy.symbols("q1 q2 q3 q4 q5")
th, x, y = sympy.symbols("theta x y")
c, s = sympy.cos(th), sympy.sin(th)

# eq. (14), a0 ... a9, as printed (F_theta, F_x, F_y, F_theta_theta, F_theta_x, ...)
EQ14 = [
    p5 + (p2 * p3 - p1 * p4) * c - (p1 * p3 + p2 * p4) * s + p2 * x - p1 * y,
    -(p1 * p3 + p2 * p4) * c - (p2 * p3 - p1 * p4) * s,
    p2,
    -p1,
    -(p2 * p3 - p1 * p4) * c + (p1 * p3 + p2 * p4) * s,
    *[sympy.Integer(0)] * 5,
]
# eq. (15), b0 ... b9
_U = q1 * q4 - q2 * q3 + q2 * x - q1 * y
_V = q1 * q3 + q2 * q4 - q1 * x - q2 * y
EQ15 = [
    q5 + _U * c - _V * s,
    -_V * c - _U * s,
    q2 * c + q1 * s,
    -q1 * c + q2 * s,
    -_U * c + _V * s,
    -q2 * s + q1 * c,
    q1 * s + q2 * c,
    *[sympy.Integer(0)] * 3,
]
PAPER_DERIVATIVES = ["F", "F_theta", "F_x", "F_y", "F_theta_theta", "F_theta_x", "F_theta_y",
                     "F_x_x", "F_x_y", "F_y_y"]


def series_of(model, sensors=None):
    ring, _ = model_ring(model, sensors=sensors)
    eqs = [ring.from_sympy(e) for e in model.equations]
    return ring, TaylorSeries(ring, eqs, sensors or model.sensors, model.angles)


def sympy_derivative(expr, sensors, multi_index):
    for i in multi_index:
        expr = sympy.diff(expr, sympy.Symbol(sensors[i]))
    return expr


def up_to_sign_classes(polys):
    """Number of distinct non-zero polynomials when p and -p count as one."""
    keys = set()
    for p in polys:
        if not p.is_zero():
            keys.add(min(str(p), str(-p)))
    return len(keys)


# ---------------------------------------------------------------- order of the coefficients

def test_number_of_coefficients_eq_9():
    assert n_coefficients(2, 3) == 10 and n_c(2, 3) == 10
    assert n_coefficients(6, 6) == 924
    assert n_coefficients(1, 6) == 7  # "7 Taylor coefficients through first-order expansion"
    assert [n_coefficients(k, 3) for k in range(4)] == [1, 4, 10, 20]


def test_graded_order_follows_sensor_order():
    assert list(graded_indices(3, 1)) == [(0,), (1,), (2,)]
    assert list(graded_indices(3, 2)) == [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    for k in range(5):
        assert len(list(graded_indices(4, k))) == n_coefficients(k, 4) - (
            n_coefficients(k - 1, 4) if k else 0)


@pytest.mark.parametrize("name", ["A", "B"])
def test_paper_order_of_a0_to_a9(paper_model, name):
    _, series = series_of(paper_model(name))
    coeffs = series.up_to(2)
    assert [co.index for co in coeffs] == list(range(10))
    assert [co.derivative for co in coeffs] == PAPER_DERIVATIVES
    assert [co.order for co in coeffs] == [0, 1, 1, 1, 2, 2, 2, 2, 2, 2]


# ---------------------------------------------------------------- values: eqs. (14) and (15)

@pytest.mark.parametrize("name, printed", [("A", EQ14), ("B", EQ15)])
def test_printed_coefficients_are_the_derivatives(paper_model, name, printed):
    # guards the transcription above: the paper's expressions are SymPy's derivatives
    m = paper_model(name)
    for i, mi in enumerate(idx for k in range(3) for idx in graded_indices(3, k)):
        assert sympy.expand(sympy_derivative(m.equations[0], m.sensors, mi) - printed[i]) == 0, i


@pytest.mark.parametrize("name, printed", [("A", EQ14), ("B", EQ15)])
def test_engine_coefficients_equal_eq_14_15(paper_model, name, printed):
    ring, series = series_of(paper_model(name))
    for co, expr in zip(series.up_to(2), printed):
        assert co.polys[0] == ring.from_sympy(expr), (co.index, co.derivative)


def test_zero_coefficients_a5_to_a9_and_b7_to_b9(paper_model):
    _, sa = series_of(paper_model("A"))
    _, sb = series_of(paper_model("B"))
    assert [co.index for co in sa.up_to(2) if co.polys[0].is_zero()] == [5, 6, 7, 8, 9]
    assert [co.index for co in sb.up_to(2) if co.polys[0].is_zero()] == [7, 8, 9]


def test_b3_and_b5_give_the_same_equation(paper_model):
    # Section 5.1: "b3 and b5 yield the same equations" (b3 = -b5); likewise b2 = b6
    _, sb = series_of(paper_model("B"))
    b = [co.polys[0] for co in sb.up_to(2)]
    assert b[3] == -b[5] and b[2] == b[6]


@pytest.mark.parametrize("name, distinct", [("A", 5), ("B", 5)])
def test_higher_orders_repeat_up_to_sign(paper_model, name, distinct):
    # "derivative terms beyond second order do not generate independent equations"
    _, series = series_of(paper_model(name))
    assert up_to_sign_classes(co.polys[0] for co in series.up_to(2)) == distinct
    assert up_to_sign_classes(co.polys[0] for co in series.up_to(6)) == distinct
    rows, closure, reached = coefficient_rows([series], 10)
    assert len(rows) == distinct and closure == 2 and reached == 3


def test_sensor_order_changes_the_numbering(paper_model):
    ring, series = series_of(paper_model("A"), sensors=["x", "y", "theta"])
    first = series.order(1)
    assert [co.derivative for co in first] == ["F_x", "F_y", "F_theta"]
    assert first[0].polys[0] == ring.from_sympy(p2) and first[1].polys[0] == ring.from_sympy(-p1)


def test_trig_reduction_makes_equal_functions_equal_polynomials(paper_model):
    ring, _ = series_of(paper_model("A"))
    assert ring.from_sympy(c ** 2 + s ** 2 - 1).is_zero()
    assert ring.from_sympy(c ** 3) == ring.from_sympy(c - c * s ** 2)
    assert ring.from_sympy(sympy.expand((c + s) ** 2)) == ring.from_sympy(1 + 2 * c * s)


# ---------------------------------------------------------------- model C: 924 coefficients

def _random_point(ring, model, seed):
    """Exact rational values of every ring variable (angles on the unit circle)."""
    rng = random.Random(seed)
    values = {}
    for name in model.parameters + model.positions:
        values[name] = Fraction(rng.randint(-30, 30), rng.randint(1, 30))
    for a in model.angles:
        t = Fraction(rng.randint(2, 30), rng.randint(1, 30))
        values[f"c_{a}"], values[f"s_{a}"] = (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)
    return values


def test_model_C_has_924_coefficients_to_order_6_and_30_distinct(paper_model):
    ring, series = series_of(paper_model("C"))
    coeffs = series.up_to(6)
    assert len(coeffs) == 924 == n_c(6, 6)
    assert [co.index for co in coeffs] == list(range(924))
    polys = [co.polys[0] for co in coeffs]
    assert up_to_sign_classes(polys) == 30
    # independent fingerprint: exact values at a random rational point, up to sign
    point = _random_point(ring, paper_model("C"), seed=3)
    values = {abs(value_at(p, ring, point)) for p in polys if not p.is_zero()}
    assert len(values) == 30 and 0 not in values
    # order 6 (= k_max, eq. 33) still adds one; order 7 adds none: the coefficients close
    rows, closure, reached = coefficient_rows([series], 10)
    assert len(rows) == 30 and closure == 6 and reached == 7
    assert [sum(r.order == k for r in rows) for k in range(7)] == [1, 6, 6, 7, 6, 3, 1]


def test_model_C_coefficients_match_sympy_derivatives(paper_model):
    # independent derivative: SymPy's diff of the trig expression, evaluated exactly
    m = paper_model("C")
    ring, series = series_of(m)
    point = _random_point(ring, m, seed=11)
    subs = {sympy.Symbol(n): sympy.Rational(v.numerator, v.denominator)
            for n, v in point.items() if not n.startswith(("c_", "s_"))}
    for a in m.angles:
        cv, sv = point[f"c_{a}"], point[f"s_{a}"]
        subs[sympy.cos(sympy.Symbol(a))] = sympy.Rational(cv.numerator, cv.denominator)
        subs[sympy.sin(sympy.Symbol(a))] = sympy.Rational(sv.numerator, sv.denominator)
    coeffs = series.up_to(4)
    chosen = [co for co in coeffs if co.order <= 2] + coeffs[28::11]
    assert len(chosen) > 40
    for co in chosen:
        reference = sympy_derivative(m.equations[0], m.sensors, co.multi_index).xreplace(subs)
        engine = value_at(co.polys[0], ring, point)
        assert Fraction(int(engine.p), int(engine.q)) == Fraction(int(reference.p),
                                                                   int(reference.q)), co.derivative


def test_model_C_first_order_coefficients_of_eq_20(paper_model):
    # eq. (20): a1 = K1, a2 = K2, a3 = K3
    m = paper_model("C")
    ring, series = series_of(m)
    K = dict(m.quantities)["face_normal"]
    first = series.order(1)
    assert [co.derivative for co in first[:3]] == ["F_x", "F_y", "F_z"]
    for co, k in zip(first[:3], K):
        assert co.polys[0] == ring.from_sympy(k)


def test_rings_are_shared_by_their_variables():
    from cas_plugin.algebra.polys import Ring

    assert Ring.get(["p", "x"]) is Ring.get(("p", "x"))
    assert Ring.get(["p", "x"]) is not Ring.get(["x", "p"])
    assert Ring.get(["c_t", "s_t"], [("c_t", "s_t")]) is not Ring.get(["c_t", "s_t"])


def test_derivatives_of_polynomials_free_of_a_sensor_are_zero_without_computing(paper_model):
    from cas_plugin.engine.taylor import TaylorSeries, model_ring

    model = paper_model("A")
    ring, _ = model_ring(model)
    series = TaylorSeries(ring, [ring.from_sympy(e) for e in model.equations],
                          model.sensors, model.angles)
    # F_y = -p1 is free of every sensor: all its derivatives vanish
    (f_y,) = series.derivative_polys((2,))
    assert f_y == -ring.gen("p1")
    assert all(p.is_zero() for i in range(3) for p in series.derivative_polys((2, i)))
