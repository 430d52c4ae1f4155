"""The branch through a real, irrational point of a contact manifold, in 1000-bit arithmetic.

When the manifold has no smooth rational point and its zero set splits over Q (a face that
can lie on a plane either way up), the branch through a real point is still one
component: :func:`real_point` finds such a point by Gauss-Newton steps and
:class:`RealBranch` expands there with :class:`_Reals`, recovering the rational observable
space exactly from the high-precision jets.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import flint

from cas_plugin.algebra.polys import Ring, cos_name, sin_name
from cas_plugin.engine.branch import START_PRECISION, Branch, NotSmoothError, to_fmpq

__all__ = ["REAL_BITS", "RealBranch", "real_point"]

REAL_BITS = 1000  # working precision of a real branch
_TOLERANCE_EXPONENT = -300  # |x| < 2^this (relative to the row scale) counts as zero
_NOISE_EXPONENT = -500  # a row below 2^this of the largest row is zero (the point has 700 bits)
RECONSTRUCTION_DENOMINATOR = 10 ** 60


def _arb(v):
    if isinstance(v, flint.arb):
        return v
    if isinstance(v, Fraction):
        v = flint.fmpq(v.numerator, v.denominator)
    return flint.arb(v)


def _mid_fraction(x) -> Fraction:
    mid = x.mid()
    if not mid.is_finite():
        # a division by a ball around 0 (a singular pivot): no usable value here
        raise NotSmoothError("a real computation divided by zero: the point is singular")
    mant, exp = mid.man_exp()
    mant, exp = int(mant), int(exp)
    return Fraction(mant * 2 ** exp) if exp >= 0 else Fraction(mant, 2 ** -exp)


class _Reals:
    """High-precision real arithmetic of a branch through an irrational point.

    Ranks and pivots come from Gaussian elimination with partial pivoting on rows scaled to
    unit maximum, an entry below ``2^-300`` of its row's scale counting as zero (the working
    precision is ``REAL_BITS``, and the point is exact to it); the reduced basis of ``W`` is
    rational whenever the branch is defined over Q, and is recovered entry by entry
    (best approximations with denominators below ``10^60``, each within ``10^-180``).
    """

    exact = False

    @staticmethod
    def series(coeffs, prec):
        return flint.arb_series([_arb(c) for c in coeffs], prec=prec)

    @staticmethod
    def number(v):
        return _arb(v)

    @staticmethod
    def zero(c) -> bool:
        return abs(_mid_fraction(c)) < Fraction(2) ** _TOLERANCE_EXPONENT

    @staticmethod
    def _echelon(rows, ncols):
        """Gauss-Jordan elimination with partial pivoting on the balls' midpoints (in C)."""
        tol = flint.arb(2) ** _TOLERANCE_EXPONENT
        work, scales = [], []
        for r in rows:
            r = [_arb(c).mid() for c in r]
            scales.append((max((abs(c) for c in r), key=_mid_fraction, default=flint.arb(0)), r))
        # a row far below the largest one is rounding noise of an exact zero (a jet order
        # where every monomial vanishes): scaled to unit size it would count as independent
        floor = max((sc for sc, _ in scales), key=_mid_fraction, default=flint.arb(0)) \
            * flint.arb(2) ** _NOISE_EXPONENT
        for scale, r in scales:
            if not scale.is_zero() and scale > floor:
                work.append([(c / scale).mid() for c in r])
        pivots, row = [], 0
        for col in range(ncols):
            if row >= len(work):
                break
            best = max(range(row, len(work)), key=lambda k: _mid_fraction(abs(work[k][col])))
            if abs(work[best][col]) < tol:
                for k in range(row, len(work)):
                    work[k][col] = flint.arb(0)
                continue
            work[row], work[best] = work[best], work[row]
            inv = 1 / work[row][col]
            work[row] = [(c * inv).mid() for c in work[row]]
            for k in range(len(work)):
                if k != row and not work[k][col].is_zero():
                    f = work[k][col]
                    work[k] = [(a - f * b).mid() for a, b in zip(work[k], work[row])]
                    work[k][col] = flint.arb(0)
            pivots.append(col)
            row += 1
        return pivots, [[_mid_fraction(c) for c in r] for r in work[:len(pivots)]]

    @classmethod
    def rank(cls, rows, ncols) -> int:
        return len(cls._echelon(rows, ncols)[0])

    @classmethod
    def pivots(cls, rows, ncols) -> list[int]:
        return cls._echelon(rows, ncols)[0]

    @classmethod
    def basis(cls, rows) -> list[list]:
        if not rows:
            return []
        pivots, reduced = cls._echelon(rows, len(rows[0]))
        out = []
        bound = Fraction(1, 10 ** 180)
        for r in reduced:
            exact = []
            for c in r:
                q = c.limit_denominator(RECONSTRUCTION_DENOMINATOR)
                if abs(q - c) > bound:
                    raise NotSmoothError("the observable space of the branch is not rational: "
                                         "its branch is not defined over Q")
                exact.append(flint.fmpq(q.numerator, q.denominator))
            out.append(exact)
        return out


class RealBranch(Branch):
    """The branch through a real, irrational point, in :data:`REAL_BITS`-bit arithmetic.

    Used when the contact manifold has no smooth rational point and its zero set splits over
    Q (a face that can lie on a plane either way up): the branch through a real point is
    then still one component, and its observable space, rational since the component is
    defined over Q, is recovered exactly from the high-precision jets (see :class:`_Reals`).
    """

    field = _Reals

    def __init__(self, *args, **kwargs):
        old = flint.ctx.prec
        flint.ctx.prec = REAL_BITS
        try:
            super().__init__(*args, **kwargs)
        finally:
            flint.ctx.prec = old

    def observable_space(self, monomials):
        old = flint.ctx.prec
        flint.ctx.prec = REAL_BITS
        try:
            space = super().observable_space(monomials)
            # check: a further random line's jets lie in the recovered rational space
            if space.basis and self.dimension:
                direction = [to_fmpq(self.rng.rational()) for _ in self.chart.independent]
                line = self._line(direction, START_PRECISION)
                extra = self._jets(line, monomials)
                stacked = [[_arb(c) for c in r] for r in space.basis] + extra
                if self.field.rank(stacked, len(monomials)) != space.rank:
                    raise NotSmoothError("the recovered observable space does not contain a "
                                         "further line's jets: the branch is not rational")
            return space
        finally:
            flint.ctx.prec = old

    def _at_point(self):
        return lambda poly: _eval_arb(poly, self.ring, self.point)


def real_point(ring: Ring, equations: Sequence, sensors: Sequence[str], angles: Sequence[str],
               seed: int, tries: int = 24) -> dict | None:
    """A real point of ``G = 0`` (values of the ring variables), by Gauss-Newton steps.

    From random starts in the sensor coordinates (angles as angles) the minimum-norm
    Newton step ``-J^T (J J^T)^-1 G`` converges quadratically to a nearby point of the
    manifold when one exists; the point is then polished to :data:`REAL_BITS` bits.  When
    no start converges so, Levenberg-Marquardt steps (see :func:`_damped_step`), then
    Newton on independent equations, are tried from the same starts.
    """
    import random

    old = flint.ctx.prec
    flint.ctx.prec = REAL_BITS
    try:
        ops = [ring.derivative_operator(x, x in angles) for x in sensors]
        jac = [[op(e) for op in ops] for e in equations]
        # plain Newton first (it finds the points it always found); the damped iteration
        # for states whose equations are dependent on the manifold (a face on a face)
        for damped in (False, True):
            rng = random.Random(seed + 7777)
            for _ in range(tries):
                sigma = [flint.arb(rng.uniform(-1.5, 1.5)) for _ in sensors]
                values = _newton(ring, equations, sensors, angles, jac, sigma, damped)
                if values is not None:
                    return values
        return None
    finally:
        flint.ctx.prec = old


def _newton(ring, equations, sensors, angles, jac, sigma, damped) -> dict | None:
    """At most 80 steps from ``sigma``: the ring values of the point reached, or None."""
    rows = None  # all equations until near the manifold, then independent ones (damped)
    for step in range(80):
        values = _ring_values(ring, sensors, angles, sigma)
        g = [_eval_arb(e, ring, values) for e in equations]
        if not all(x.mid().is_finite() for x in g):
            return None  # a step through a singular Gram matrix diverged
        norm = max((abs(_mid_fraction(x)) for x in g), default=Fraction(0))
        if norm < Fraction(2) ** (-(REAL_BITS * 7 // 10)):
            return values
        if norm > 10 ** 8 or step == 79:
            return None
        J = [[_eval_arb(d, ring, values) for d in row] for row in jac]
        if not damped:
            delta = _min_norm_step(J, g)
            if delta is None:
                return None
            sigma = [x - d for x, d in zip(sigma, delta)]
            continue
        if rows is None and norm < Fraction(2) ** -100:
            # dependent equations (three of a face on a face, of rank two) would make the
            # damped step as ill-conditioned as the distance left; plain Newton on
            # independent ones converges to the same component
            rows = _independent_rows(J)
        if rows is not None:
            J, g, norm = [J[i] for i in rows], [g[i] for i in rows], Fraction(0)
        delta = _damped_step(J, g, norm)
        if delta is None:
            return None
        # midpoints: the balls' radii would otherwise grow with every step until the
        # damped Gram matrix can no longer be inverted
        sigma = [(x - d).mid() for x, d in zip(sigma, delta)]
    return None


def _ring_values(ring, sensors, angles, sigma) -> dict:
    values = {}
    for name, x in zip(sensors, sigma):
        if name in angles:
            values[cos_name(name)], values[sin_name(name)] = x.cos(), x.sin()
        else:
            values[name] = x
    return values


def _eval_arb(poly, ring, values):
    point = [values[n] for n in ring.names]
    total = flint.arb(0)
    for exps, coeff in poly.terms():
        term = _arb(coeff)
        for v, e in zip(point, exps):
            if e:
                term = term * v ** e
        total += term
    return total


def _independent_rows(J) -> list[int]:
    """Indices of rows of ``J`` independent to 2^-40 of their length (Gram-Schmidt, in order)."""
    basis, keep = [], []
    tol = flint.arb(2) ** -40
    for i, row in enumerate(J):
        r = [c.mid() for c in row]
        length = sum(c * c for c in r).sqrt()
        for b in basis:
            dot = sum(x * y for x, y in zip(r, b))
            r = [(x - dot * y).mid() for x, y in zip(r, b)]
        rest = sum(c * c for c in r).sqrt()
        if not length.is_zero() and rest > tol * length:
            basis.append([(c / rest).mid() for c in r])
            keep.append(i)
    return keep


def _damped_step(J, g, norm):
    """The Levenberg-Marquardt step ``J^T (J J^T + mu I)^-1 g`` with ``mu = |g|^2``.

    A state of several contacts has more equations than independent ones (a face on a
    face: three equations of rank two), so ``J J^T`` becomes singular as the point nears
    the manifold and a plain minimum-norm step diverges; damping by ``|g|^2`` keeps the
    step bounded and still converges quadratically to a point of a consistent system
    (Yamashita and Fukushima's local error-bound theorem).  None when no step exists.
    """
    m = flint.arb_mat(len(J), len(J[0]), [c for r in J for c in r])
    mu = flint.arb(norm.numerator) / flint.arb(norm.denominator)
    mu = mu * mu
    gram = m * m.transpose()
    for i in range(len(J)):
        gram[i, i] += mu
    try:
        y = gram.solve(flint.arb_mat(len(g), 1, g))
    except (ZeroDivisionError, ValueError):
        return None
    step = m.transpose() * y
    return [step[k, 0] for k in range(len(J[0]))]


def _min_norm_step(J, g):
    """``J^T (J J^T)^-1 g`` for the rows of ``J`` that are independent (None if none)."""
    rows = [i for i in range(len(J))]
    m = flint.arb_mat(len(J), len(J[0]), [c for r in J for c in r])
    JJt = m * m.transpose()
    try:
        y = JJt.solve(flint.arb_mat(len(g), 1, g))
    except (ZeroDivisionError, ValueError):
        # dependent rows: drop rows one by one until the Gram matrix is invertible
        for drop in rows:
            keep = [i for i in rows if i != drop]
            if not keep:
                return None
            sub = flint.arb_mat(len(keep), len(J[0]), [c for i in keep for c in J[i]])
            try:
                y = (sub * sub.transpose()).solve(flint.arb_mat(len(keep), 1, [g[i] for i in keep]))
            except (ZeroDivisionError, ValueError):
                continue
            step = sub.transpose() * y
            return [step[k, 0] for k in range(len(J[0]))]
        return None
    step = m.transpose() * y
    return [step[k, 0] for k in range(len(J[0]))]
