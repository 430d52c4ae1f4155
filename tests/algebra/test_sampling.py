"""Random points: constraint sets and contact manifolds (hand-checkable models)."""

from __future__ import annotations

from fractions import Fraction

import sympy

from cas_plugin.algebra.polys import PointValue, Ring
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.model.expressions import parse_expression


def _ring_poly(names, text, pairs=()):
    ring = Ring(names, pairs)
    symbols = {n: sympy.Symbol(n) for n in names}
    return ring, ring.from_sympy(parse_expression(text, symbols))


def test_affine_constraint_is_solved_for_its_linear_variable():
    ring, h = _ring_poly(["a", "b"], "a*b**2 + 3*a - b")
    point = Sampler(3).parameters(ring, [h], ["a", "b"])
    assert PointValue(ring, point)(h) == 0
    assert all(isinstance(v, Fraction) for v in point.values())


def test_sensor_point_skips_a_position_that_enters_quadratically():
    # y enters squared, x linearly: x is solved, y drawn
    ring, f = _ring_poly(["p", "x", "y"], "p*y**2 + y - x")
    point, on_manifold = Sampler(0).sensor_point(ring, [f], ["x", "y"], [], {"p": Fraction(2)})
    assert on_manifold
    assert PointValue(ring, point)(f) == 0


def test_sensor_point_uses_a_degree_that_drops_at_the_point():
    # y**2 has coefficient p, which is 0 here: the restriction is affine in y
    ring, f = _ring_poly(["p", "y", "x"], "p*y**2 + y - x")
    point, on_manifold = Sampler(1).sensor_point(ring, [f], ["y", "x"], [], {"p": Fraction(0)})
    assert on_manifold
    assert point["y"] == point["x"]


def test_same_seed_same_point():
    ring, f = _ring_poly(["p", "c_t", "s_t", "x"], "p*c_t + s_t*x - 1", [("c_t", "s_t")])
    one = Sampler(5).sensor_point(ring, [f], ["t", "x"], ["t"], {"p": Fraction(1, 3)})
    two = Sampler(5).sensor_point(ring, [f], ["t", "x"], ["t"], {"p": Fraction(1, 3)})
    assert one == two and one[1]
    assert PointValue(ring, one[0])(f) == 0
