"""Random rational points: parameters on their constraint set, sensor points on the contact manifold.

Circle constraints ``u**2 + v**2 - 1`` are sampled from the rational
parameterisation ``t -> ((1-t^2)/(1+t^2), 2t/(1+t^2))`` with ``t`` avoiding 0 and
+-1 (the values where sin, cos vanish and, for a gripper angle, gimbal lock).
Spheres use the stereographic parameterisation; any other constraint must be
solvable for a variable that appears in it linearly.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations
from typing import Mapping, Sequence

import flint

from cas_plugin.algebra.polys import PointValue, Ring, cos_name, evaluate, sin_name
from cas_plugin.errors import ComputationError

__all__ = ["HEIGHT", "SAMPLE_SET_SIZE", "Sampler", "solve_affine", "unit_sphere"]

HEIGHT = 40
# |{a/b : |a| <= H, 1 <= b <= H}| is about (12/pi^2) H^2
SAMPLE_SET_SIZE = int(12 / 3.14159265 ** 2 * HEIGHT ** 2)


@dataclass
class Sampler:
    """A seeded source of generic rational values."""

    seed: int

    def __post_init__(self):
        self.rng = random.Random(self.seed)

    def rational(self, avoid=()) -> Fraction:
        while True:
            value = Fraction(self.rng.randint(-HEIGHT, HEIGHT), self.rng.randint(1, HEIGHT))
            if value not in avoid and value != 0:
                return value

    def circle(self) -> tuple[Fraction, Fraction]:
        t = self.rational(avoid={Fraction(1), Fraction(-1)})
        # ((1-t^2)/(1+t^2), 2t/(1+t^2)) with t = a/b, in integers: two normalisations
        a, b = t.numerator, t.denominator
        norm = b * b + a * a
        return Fraction(b * b - a * a, norm), Fraction(2 * a * b, norm)

    def sphere(self, k: int) -> tuple[Fraction, ...]:
        coords = [self.rational() for _ in range(k - 1)]
        norm = sum(c * c for c in coords)
        return tuple(2 * c / (norm + 1) for c in coords) + ((norm - 1) / (norm + 1),)

    def parameters(self, ring: Ring, constraints: Sequence, names: Sequence[str]) -> dict:
        """A random rational point of ``names`` satisfying every constraint polynomial."""
        values: dict[str, Fraction] = {}
        for poly in constraints:
            self._satisfy(ring, poly, values)
        for n in names:
            if n not in values:
                values[n] = self.rational()
        at = PointValue(ring, values)
        for poly in constraints:
            if at(poly) != 0:
                raise ComputationError(f"sampled point violates constraint {poly}")
        return values

    def _satisfy(self, ring, poly, values):
        degrees = poly.degrees()
        free = [name for name, d in zip(ring.names, degrees) if d and name not in values]
        if not free:
            return
        sphere = unit_sphere(ring, poly)
        if sphere and all(v in free for v in sphere):
            point = self.circle() if len(sphere) == 2 else self.sphere(len(sphere))
            values.update(zip(sphere, point))
            return
        for var in free:
            i = ring.index[var]
            if degrees[i] != 1:
                continue
            trial = dict(values)
            for other in free:
                if other != var:
                    trial[other] = self.rational()
            solved = solve_affine(ring, poly, var, trial)
            if solved is None:
                continue
            trial[var] = solved
            values.update(trial)
            return
        if len(free) == 1:
            # a finite constraint set (e.g. p**2 - 1): one of its rational roots at random
            roots = _rational_roots(ring, poly, free[0], values)
            if roots:
                values[free[0]] = roots[self.rng.randrange(len(roots))]
                return
        raise ComputationError(
            f"cannot sample a rational point on the constraint {poly}: it is neither a unit "
            "circle/sphere nor linear in one of its variables, nor a polynomial in one variable "
            "with a rational root",
            detail="rewrite the constraint, or use --exact")

    def sensor_point(self, ring: Ring, equations: Sequence, sensors: Sequence[str],
                     angles: Sequence[str], fixed: Mapping[str, Fraction]) -> tuple[dict, bool]:
        """A sensor point ``s0`` with ``F(fixed, s0) = 0`` for all equations, when possible.

        Angles are drawn on their circles and all but ``len(equations)`` position sensors at
        random; the remaining positions are solved from the equations when they enter
        affinely with a non-singular matrix.  Returns the values of the sensor ring variables
        and whether the point lies on the contact manifold.
        """
        values = dict(fixed)
        for a in angles:
            c, s = self.circle()
            values[cos_name(a)], values[sin_name(a)] = c, s
        positions = [s for s in sensors if s not in angles]
        drawn = {p: self.rational() for p in positions}
        for chosen in combinations(positions, min(len(equations), len(positions))):
            if len(chosen) < len(equations):
                break
            trial = dict(values)
            trial.update({p: v for p, v in drawn.items() if p not in chosen})
            if len(chosen) == 1:
                solved = solve_affine(ring, equations[0], chosen[0], trial)
                if solved is None:
                    continue
                trial[chosen[0]] = solved
                return trial, True
            target = Ring.get(chosen)
            rows, rhs, affine = [], [], True
            for poly in equations:
                lin = evaluate(poly, ring, trial, target)
                terms = lin.to_dict()
                if any(sum(m) > 1 for m in terms):
                    affine = False
                    break
                unit = [tuple(int(i == j) for i in range(len(chosen))) for j in range(len(chosen))]
                rows.append([terms.get(u, flint.fmpq(0)) for u in unit])
                rhs.append(-terms.get((0,) * len(chosen), flint.fmpq(0)))
            if not affine:
                continue
            k = len(chosen)
            mat = flint.fmpq_mat(k, k, [c for row in rows for c in row])
            if mat.rank() < k:
                continue
            sol = mat.solve(flint.fmpq_mat(k, 1, rhs))
            for j, p in enumerate(chosen):
                trial[p] = Fraction(int(sol[j, 0].p), int(sol[j, 0].q))
            return trial, True
        values.update(drawn)
        return values, False


def solve_affine(ring: Ring, poly, var: str, values: Mapping[str, Fraction]):
    """The value of ``var`` solving ``poly = 0`` when every other variable has its value.

    ``None`` when ``poly`` is not affine in ``var`` there or its slope vanishes (the caller
    tries another variable).
    """
    i = ring.index[var]
    degree = poly.degrees()[i]
    if degree > 1:
        # the degree can drop once the other variables are fixed: decide on the restriction
        lin = evaluate(poly, ring, values, Ring.get([var]))
        if lin.degrees()[0] > 1:
            return None
        terms = lin.to_dict()
        slope, const = terms.get((1,), flint.fmpq(0)), terms.get((0,), flint.fmpq(0))
    else:
        at = PointValue(ring, {**values, var: 0})
        slope = at(poly.derivative(i)) if degree else flint.fmpq(0)
        const = at(poly)
    if slope == 0:
        return None
    sol = -const / slope
    return Fraction(int(sol.p), int(sol.q))


def _rational_roots(ring: Ring, poly, var: str, values) -> list[Fraction]:
    """The rational roots in ``var`` of ``poly`` with the other variables at ``values``."""
    lin = evaluate(poly, ring, values, Ring.get([var]))
    coeffs = [flint.fmpq(0)] * (lin.degrees()[0] + 1)
    for (e,), c in lin.terms():
        coeffs[e] = c
    roots = []
    for factor, _ in flint.fmpq_poly(coeffs).factor()[1]:
        if factor.degree() == 1:
            a, b = factor.coeffs()[1], factor.coeffs()[0]
            r = -b / a
            roots.append(Fraction(int(r.p), int(r.q)))
    return sorted(roots)


def unit_sphere(ring: Ring, poly):
    """Variables ``(u, v, ...)`` if ``poly`` is ``u**2 + v**2 + ... - 1``."""
    terms = poly.to_dict()
    const = terms.get((0,) * ring.nvars)
    if const != -1:
        return None
    names = []
    for monom, coeff in terms.items():
        if sum(monom) == 0:
            continue
        if coeff != 1 or sum(monom) != 2 or max(monom) != 2:
            return None
        names.append(ring.names[monom.index(2)])
    return names if len(names) >= 2 else None
