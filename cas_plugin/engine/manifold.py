"""The branch of a contact manifold through a point, and what functions on it can tell.

A sensor path of a contact stays on the contact manifold ``M(p) = {s : F(p, s) = 0}``
and, being connected, on its branch through the start point ``s0``.  What the data
of such paths can tell about a function ``f(s) = sum_j c_j m_j(s)`` (``m_j`` sensor
monomials, angles through ``cos``/``sin``) is whether it vanishes on that branch:
``f`` vanishes there iff ``c`` is orthogonal to the *observable space*

    W = span{ (m_1(s), ..., m_J(s)) : s on the branch near s0 },

a subspace of ``Q^J``.  ``W`` is computed exactly from power series: near a smooth
``s0`` the branch is a graph ``s_dep = g(s_ind)`` (implicit function theorem), and
along a line ``s_ind = s0_ind + t v`` every sensor variable, hence every monomial,
is a power series in ``t`` with rational coefficients (Newton iteration on
``fmpq_series``; ``cos``/``sin`` of a series are exact).  The coefficients of the
series of ``(m_j)`` span the values of the monomials on that curve; lines in random
directions are added until one adds nothing.  Both stopping rules are the generic
point arguments of the theory page: at a generic point of a curve the span of the
derivatives up to order ``k`` grows until it is complete (Wronskian), and a random
line misses the proper subset of directions along which a non-zero function of the
branch vanishes identically.

Points ``(p_hat, s0)`` are generic rational points of the incidence variety
``F(p, s) = 0, H(p) = 0``: first a point of the constraint set with a sensor point
solved on its manifold; when that has no rational solution (multiple contacts,
whose common manifold fixes angles), the point is drawn jointly, eliminating the
variables the equations are affine in and solving the remaining relations on
circles.  The branch is always the one through that point; the other branches of
the algebraic zero set (a flipped object, say) are never visited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Sequence

import flint

from cas_plugin.algebra.polys import PointValue, Ring, cos_name, evaluate, sin_name
from cas_plugin.algebra.sampling import Sampler, _solve_affine, _unit_sphere
from cas_plugin.errors import ComputationError

__all__ = ["Branch", "ContactIdeal", "NotSmoothError", "RealBranch", "incidence_point",
           "observe", "real_point"]

START_PRECISION = 12
MAX_PRECISION = 96
MAX_LINES = 64


class NotSmoothError(ComputationError):
    """The point is not a smooth point of the contact manifold (the chart does not exist)."""


def _fq(v) -> flint.fmpq:
    if isinstance(v, flint.fmpq):
        return v
    f = Fraction(v)
    return flint.fmpq(f.numerator, f.denominator)


class _Rationals:
    """Exact arithmetic of the branch: rational series and matrices."""

    exact = True

    @staticmethod
    def series(coeffs, prec):
        return flint.fmpq_series(coeffs, prec=prec)

    @staticmethod
    def number(v):
        return _fq(v)

    @staticmethod
    def zero(c) -> bool:
        return c == 0

    @staticmethod
    def rank(rows, ncols) -> int:
        return flint.fmpq_mat(len(rows), ncols, [c for r in rows for c in r]).rank() if rows else 0

    @staticmethod
    def pivots(rows, ncols) -> list[int]:
        """Pivot columns of the row echelon form (the columns that add rank, left to right)."""
        if not rows:
            return []
        mat, rank = flint.fmpq_mat(len(rows), ncols, [c for r in rows for c in r]).rref()
        return [next(c for c in range(ncols) if mat[r, c] != 0) for r in range(rank)]

    @staticmethod
    def basis(rows) -> list[list]:
        return _rref_rows(rows)


REAL_BITS = 1000  # working precision of a real branch
_TOLERANCE_EXPONENT = -300  # |x| < 2^this (relative to the row scale) counts as zero
RECONSTRUCTION_DENOMINATOR = 10 ** 60


def _arb(v):
    if isinstance(v, flint.arb):
        return v
    if isinstance(v, Fraction):
        v = flint.fmpq(v.numerator, v.denominator)
    return flint.arb(v)


def _mid_fraction(x) -> Fraction:
    mant, exp = x.mid().man_exp()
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
        work = []
        for r in rows:
            r = [_arb(c).mid() for c in r]
            scale = max((abs(c) for c in r), key=_mid_fraction, default=flint.arb(0))
            if not scale.is_zero():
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


@dataclass
class _Chart:
    independent: list[int]  # sensor positions (indices into sensors) kept free
    dependent: list[int]  # sensor positions solved for
    equations: list[int]  # equations whose Jacobian rows are independent


class Branch:
    """The branch through ``s0`` of ``{s : G(s) = 0}`` for polynomials ``G`` of a sensor ring.

    Parameters
    ----------
    ring : Ring
        The sensor ring (positions, and ``c_t``/``s_t`` per angle ``t``).
    equations : sequence of fmpq_mpoly
        ``F(p_hat, s)``, polynomials of ``ring``.
    sensors, angles : sequence of str
    point : mapping
        ``s0``: a value per ring variable, with every equation vanishing there.
    seed : int
        Seed of the random line directions.

    Examples
    --------
    >>> R = Ring(["x", "y"])
    >>> x, y = R.gen("x"), R.gen("y")
    >>> b = Branch(R, [x - y], ["x", "y"], [], {"x": 1, "y": 1}, seed=0)
    >>> b.dimension
    1
    >>> W = b.observable_space([(0, 0), (1, 0), (0, 1)])   # 1, x, y on the line x = y
    >>> W.rank
    2
    """

    field = _Rationals

    def __init__(self, ring: Ring, equations: Sequence, sensors: Sequence[str],
                 angles: Sequence[str], point: Mapping[str, object], seed: int = 0):
        self.ring = ring
        self.sensors = list(sensors)
        self.angles = set(angles)
        F = self.field
        self.point = {n: F.number(point[n]) for n in ring.names}
        self.equations = [e for e in equations if not e.is_zero()]
        self.rng = Sampler(seed + 4241)
        at = self._at_point()
        for i, e in enumerate(self.equations):
            if not F.zero(at(e)):
                raise NotSmoothError(f"equation {i + 1} does not vanish at s0")
        # the derivative of every equation by every sensor coordinate (angle: d/dtheta)
        ops = [ring.derivative_operator(s, s in self.angles) for s in self.sensors]
        self.jacobian = [[op(e) for op in ops] for e in self.equations]
        self.chart = self._chart(at)
        self.dimension = len(self.chart.independent)
        self.lines: list[dict] = []

    def _at_point(self):
        return PointValue(self.ring, self.point)

    def _is_zero(self, series) -> bool:
        return all(self.field.zero(c) for c in series.coeffs())

    # -- the chart ---------------------------------------------------------------------------
    def _chart(self, at) -> _Chart:
        n = len(self.sensors)
        F = self.field
        rows = [[at(d) for d in row] for row in self.jacobian]
        chosen, basis = [], []
        for i, row in enumerate(rows):
            trial = basis + [row]
            if F.rank(trial, n) == len(trial):
                chosen.append(i)
                basis = trial
        r = len(chosen)
        if r == 0:
            if self.equations:
                raise NotSmoothError("every equation is singular at s0 (zero Jacobian)")
            return _Chart(list(range(n)), [], [])
        # positions first as dependent coordinates: they enter polynomially (cheaper series)
        order = [k for k in range(n) if self.sensors[k] not in self.angles] + \
                [k for k in range(n) if self.sensors[k] in self.angles]
        dependent: list[int] = []
        for k in order:
            trial = dependent + [k]
            sub = [[basis[i][c] for c in trial] for i in range(r)]
            if F.rank(sub, len(trial)) == len(trial):
                dependent = trial
            if len(dependent) == r:
                break
        independent = [k for k in range(n) if k not in dependent]
        return _Chart(independent, sorted(dependent), chosen)

    # -- series along a line -----------------------------------------------------------------
    def _variable_series(self, coords: dict, prec: int) -> list:
        """Series of every ring variable from the series of the sensor coordinates."""
        out = [None] * self.ring.nvars
        for k, s in enumerate(self.sensors):
            series = coords[k]
            if s in self.angles:
                c0, s0 = self.point[cos_name(s)], self.point[sin_name(s)]
                cd, sd = series.cos(), series.sin()  # series = deviation from theta0
                out[self.ring.index[cos_name(s)]] = cd * c0 - sd * s0
                out[self.ring.index[sin_name(s)]] = cd * s0 + sd * c0
            else:
                out[self.ring.index[s]] = series
        return out

    def _evaluate(self, poly, values, prec, powers):
        series, number = self.field.series, self.field.number
        total = series([0], prec)
        for exps, coeff in poly.terms():
            coeff = number(coeff)
            term = _monomial(exps, values, powers)
            total += (term * coeff) if term is not None else series([coeff], prec)
        return total

    def _line(self, direction: list, prec: int) -> dict:
        chart = self.chart
        coords = {}
        for k, v in zip(chart.independent, direction):
            base = 0 if self.sensors[k] in self.angles else self.point[self.sensors[k]]
            coords[k] = self.field.series([base, v], prec)
        for k in chart.dependent:
            base = 0 if self.sensors[k] in self.angles else self.point[self.sensors[k]]
            coords[k] = self.field.series([base], prec)
        eqs = [self.equations[i] for i in chart.equations]
        jac = [[self.jacobian[i][k] for k in chart.dependent] for i in chart.equations]
        # Newton's method: the error order doubles per step (exact series arithmetic)
        for _ in range(2 * max(1, math.ceil(math.log2(prec))) + 4):
            values = self._variable_series(coords, prec)
            powers = [dict() for _ in values]
            residual = [self._evaluate(e, values, prec, powers) for e in eqs]
            if all(self._is_zero(r) for r in residual):
                break
            matrix = [[self._evaluate(d, values, prec, powers) for d in row] for row in jac]
            step = _solve_series(matrix, residual, self.field.zero)
            for k, dk in zip(chart.dependent, step):
                coords[k] = coords[k] - dk
        else:
            raise NotSmoothError("Newton's method did not converge on the branch")
        values = self._variable_series(coords, prec)
        powers = [dict() for _ in values]
        for i, e in enumerate(self.equations):
            if i not in chart.equations and not self._is_zero(self._evaluate(e, values, prec,
                                                                             powers)):
                raise NotSmoothError(
                    f"equation {i + 1} does not vanish on the branch cut out by the others: "
                    "s0 is not a smooth point of the expected dimension")
        return {"direction": direction, "prec": prec, "values": values, "powers": powers}

    def _jets(self, line: dict, monomials: Sequence[tuple]) -> list[list]:
        """Rows: the t^k coefficients (k < prec) of every monomial's series."""
        prec, values, powers = line["prec"], line["values"], line["powers"]
        cols = []
        for exps in monomials:
            term = _monomial(exps, values, powers)
            number = self.field.number
            coeffs = [number(1)] if term is None else list(term.coeffs())
            cols.append(coeffs + [number(0)] * (prec - len(coeffs)))
        return [[cols[j][k] for j in range(len(monomials))] for k in range(prec)]

    def observable_space(self, monomials: Sequence[tuple]) -> "ObservableSpace":
        """The span of the monomials' value vectors on the branch (see the module text)."""
        J = len(monomials)
        if J == 0:
            return ObservableSpace([], 0, 0, 0, [])
        F = self.field
        if self.dimension == 0:
            at = self._at_point()
            row = [at(self.ring.ctx.term(coeff=flint.fmpq(1), exp_vec=m)) for m in monomials]
            return ObservableSpace(F.basis([row]), 0, 1, 0, [1])
        stacked: list[list] = []
        rank, orders, i = 0, [], 0
        while True:
            if i >= MAX_LINES:
                raise NotSmoothError(f"the observable space did not settle within {MAX_LINES} lines")
            rows, used = self._line_jets(i, monomials)
            orders.append(used)
            stacked += rows
            new_rank = F.rank(stacked, J)
            if new_rank == rank and i > 0:
                break
            rank = new_rank
            i += 1
            if rank == J:
                break  # nothing can be added: every monomial is independent on the branch
        basis = F.basis(stacked)
        return ObservableSpace(basis, len(orders), rank, max(orders), orders)

    def _line_jets(self, i: int, monomials) -> tuple[list[list], int]:
        """Jets of line ``i`` up to the order where their span stops growing."""
        while len(self.lines) <= i:
            direction = [_fq(self.rng.rational()) for _ in self.chart.independent]
            self.lines.append(self._line(direction, START_PRECISION))
        J = len(monomials)
        while True:
            line = self.lines[i]
            rows = self._jets(line, monomials)
            prec = line["prec"]
            # columns = orders: the pivots of the transpose are the orders that add rank
            pivots = self.field.pivots([[rows[k][j] for k in range(prec)] for j in range(J)],
                                       prec)
            rank = len(pivots)
            last = pivots[-1] if pivots else 0
            if last <= prec - 3 or rank == J:
                return rows[:last + 2], last + 1
            if prec >= MAX_PRECISION:
                raise NotSmoothError(f"the jets along a line did not settle by order {prec}")
            self.lines[i] = self._line(line["direction"], 2 * prec)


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
                direction = [_fq(self.rng.rational()) for _ in self.chart.independent]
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
    manifold when one exists; the point is then polished to :data:`REAL_BITS` bits.
    """
    import random

    rng = random.Random(seed + 7777)
    old = flint.ctx.prec
    flint.ctx.prec = REAL_BITS
    try:
        ops = [ring.derivative_operator(x, x in angles) for x in sensors]
        jac = [[op(e) for op in ops] for e in equations]
        for _ in range(tries):
            sigma = [flint.arb(rng.uniform(-1.5, 1.5)) for _ in sensors]
            for step in range(80):
                values = _ring_values(ring, sensors, angles, sigma)
                g = [_eval_arb(e, ring, values) for e in equations]
                norm = max((abs(_mid_fraction(x)) for x in g), default=Fraction(0))
                if norm < Fraction(2) ** (-(REAL_BITS * 7 // 10)):
                    return values
                if norm > 10 ** 8 or step == 79:
                    break
                J = [[_eval_arb(d, ring, values) for d in row] for row in jac]
                delta = _min_norm_step(J, g)
                if delta is None:
                    break
                sigma = [x - d for x, d in zip(sigma, delta)]
        return None
    finally:
        flint.ctx.prec = old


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


@dataclass(frozen=True)
class ObservableSpace:
    """``W`` in reduced row echelon form, with how it was obtained."""

    basis: list  # rows (lists of fmpq) over the requested monomials
    lines: int
    rank: int
    order: int  # highest order of a jet that added to W along a line
    orders: list


def _monomial(exps, values, powers):
    """The series of a monomial from the variables' series (powers cached); None for 1."""
    term = None
    for i, e in enumerate(exps):
        if e:
            p = powers[i].get(e)
            if p is None:
                p = powers[i][e] = values[i] ** e
            term = p if term is None else term * p
    return term


def _solve_series(matrix, rhs, zero=lambda c: c == 0):
    """Solve ``matrix * x = rhs`` over power series (constant-term matrix invertible)."""
    n = len(rhs)
    a = [list(row) + [rhs[i]] for i, row in enumerate(matrix)]
    is_zero = lambda ser: all(zero(c) for c in ser.coeffs())
    for col in range(n):
        piv = next(r for r in range(col, n) if a[r][col].coeffs()
                   and not zero(a[r][col].coeffs()[0]))
        a[col], a[piv] = a[piv], a[col]
        inv = 1 / a[col][col]
        a[col] = [v * inv for v in a[col]]
        for r in range(n):
            if r != col and not is_zero(a[r][col]):
                f = a[r][col]
                a[r] = [v - f * w for v, w in zip(a[r], a[col])]
    return [a[r][n] for r in range(n)]


def _rref_rows(rows) -> list[list]:
    if not rows:
        return []
    J = len(rows[0])
    mat, rank = flint.fmpq_mat(len(rows), J, [c for r in rows for c in r]).rref()
    return [[mat[r, j] for j in range(J)] for r in range(rank)]


class ContactIdeal:
    """The contact manifold as an ideal, when it has no smooth rational point to expand at.

    ``W`` is then read from normal forms: ``sum_j c_j m_j`` vanishes on the zero set of
    ``I = (G(s), cos^2 + sin^2 - 1)`` iff it lies in ``I`` (the ideal is checked to be the ideal
    of one irreducible component over Q, so the zero set *is* the branch: see
    :meth:`irreducible`), i.e. iff ``sum_j c_j NF(m_j) = 0``; the rows of the matrix of the
    normal forms span ``W``.  A component is the whole zero set only when the zero set does
    not split over Q; a split one (flipped branches) is refused, since mixing branches would
    report too few free directions.

    Examples
    --------
    >>> R = Ring(["x", "y"])
    >>> x, y = R.gen("x"), R.gen("y")
    >>> c = ContactIdeal(R, [x**2 - 2*y**2 - 1], seed=0)   # a conic without chart at a point
    >>> c.dimension, c.irreducible()
    (1, True)
    >>> c.observable_space([(0, 0), (2, 0), (0, 2)]).rank   # 1, x^2, y^2: one relation
    2
    """

    def __init__(self, ring: Ring, equations: Sequence, seed: int = 0):
        from cas_plugin.algebra.ideal import Ideal

        self.ring = ring
        trig = [ring.gen(ring.names[c]) ** 2 + ring.gen(ring.names[s]) ** 2 - ring.one()
                for c, s in ring.trig]
        self.ideal = Ideal(ring, [e for e in equations if not e.is_zero()] + trig)
        self.seed = seed
        if self.ideal.is_unit:
            raise NotSmoothError("the contact manifold is empty (even over the complex numbers)")
        # each trig pair is one coordinate: its relation is in the ideal
        self.dimension = self.ideal.dimension

    def irreducible(self) -> bool:
        """Whether the zero set is one component over Q (with high probability).

        The variables of a maximal independent set are given random rational values: the
        fibre is finite, and by Hilbert's irreducibility theorem it stays irreducible over Q
        for almost every value when the variety is, so its points form one Galois orbit: the
        minimal polynomial of a random linear form on them (squarefree part) is irreducible.
        Two components over Q give two factors.
        """
        from cas_plugin.algebra.ideal import Ideal

        rng = Sampler(self.seed + 9973)
        ring = self.ring
        free = [ring.names[i] for i in self.ideal.independent_set]
        values = {n: rng.rational() for n in free}
        rest = Ring.get([n for n in ring.names if n not in values])
        fibre = Ideal(rest, [evaluate(g, ring, values, rest) for g in self.ideal.basis])
        if fibre.dimension != 0:
            return False
        form = rest.zero()
        for k, n in enumerate(rest.names):
            form = form + rest.gen(n) * (rng.rng.randint(1, 97) + k)
        factors = fibre.value_polynomial(form).factor()[1]
        return len(factors) == 1

    def observable_space(self, monomials: Sequence[tuple]) -> "ObservableSpace":
        if not monomials:
            return ObservableSpace([], 0, 0, 0, [])
        ring = self.ring
        forms = [self.ideal.normal_form(ring.ctx.term(coeff=flint.fmpq(1), exp_vec=m))
                 for m in monomials]
        support: dict[tuple, int] = {}
        for f in forms:
            for m in f.monoms():
                support.setdefault(m, len(support))
        rows = [[flint.fmpq(0)] * len(monomials) for _ in support]
        for j, f in enumerate(forms):
            for m, c in f.terms():
                rows[support[m]][j] = c
        basis = _rref_rows(rows) if rows else []
        return ObservableSpace(basis, 0, len(basis), 0, [])


def observe(ring: Ring, equations: Sequence, constraints: Sequence, params: Sequence[str],
            sensors: Sequence[str], angles: Sequence[str], seed: int):
    """A generic observation of a model: ``(p_hat, s0 or None, branch or contact ideal)``.

    A smooth rational point gives the :class:`Branch` through it (exact series); a joint
    point is accepted only when its branch has the manifold's generic dimension (a point
    solved on a degenerate configuration, e.g. an edge of length zero, is refused).  With
    no such point, the :class:`ContactIdeal` at a random ``p_hat`` is used when its zero set
    is irreducible over Q; otherwise :class:`NotSmoothError`.
    """
    from cas_plugin.engine.taylor import sensor_variables

    svars = sensor_variables(sensors, angles)
    S = Ring.get(svars, [(cos_name(a), sin_name(a)) for a in angles])
    sampler = Sampler(seed)
    p_hat = sampler.parameters(ring, constraints, params)
    s0, on = sampler.sensor_point(ring, equations, sensors, angles, p_hat)

    def branch_at(p, s):
        G = [evaluate(f, ring, p, S) for f in equations]
        return Branch(S, G, sensors, angles, {n: s[n] for n in svars}, seed)

    if on:
        s0 = {k: v for k, v in s0.items() if k not in p_hat}
        return p_hat, s0, branch_at(p_hat, s0)
    try:
        generic = ContactIdeal(S, [evaluate(f, ring, p_hat, S) for f in equations], seed)
    except NotSmoothError:
        # empty at a random p: the contact itself constrains the parameters (a face on the
        # floor and a face on a wall need the held faces' angle to match the corner's), so
        # only joint points of the incidence variety are generic
        generic = None
    rng = Sampler(seed + 15485863)
    exclude: set = set()
    for _ in range(12):
        try:
            found = _joint_point(ring, equations, constraints, params, sensors, angles, rng,
                                 frozenset(exclude))
        except _Degenerate as exc:
            exclude |= set(exc.names)
            continue
        if found is None:
            continue
        joint_p = {p: found[p] for p in params}
        joint_s = {k: v for k, v in found.items() if k not in params}
        try:
            branch = branch_at(joint_p, joint_s)
        except NotSmoothError:
            continue
        expected = generic.dimension if generic is not None else ContactIdeal(
            S, [evaluate(f, ring, joint_p, S) for f in equations], seed).dimension
        if branch.dimension == expected:
            return joint_p, joint_s, branch
    if generic is None:
        raise NotSmoothError(
            "the contact manifold is empty at a random p (the contact constrains the parameters "
            "themselves) and no smooth joint point of parameters and sensors was found")
    if generic.irreducible():
        return p_hat, None, generic
    # several components over Q: the branch through a real point is one of them
    G = [evaluate(f, ring, p_hat, S) for f in equations]
    point = real_point(S, G, sensors, angles, seed)
    if point is None:
        raise NotSmoothError(
            "no smooth rational point of the contact manifold was found, its zero set splits "
            "over Q into several components (e.g. flipped branches), which must not be mixed, "
            "and no real point was found to expand at")
    branch = RealBranch(S, G, sensors, angles, point, seed)
    if branch.dimension != generic.dimension:
        raise NotSmoothError("the real point found is not a smooth point of the manifold")
    return p_hat, None, branch


# -- points of the incidence variety --------------------------------------------------------

def incidence_point(ring: Ring, equations: Sequence, constraints: Sequence,
                    params: Sequence[str], sensors: Sequence[str], angles: Sequence[str],
                    seed: int, tries: int = 12) -> tuple[dict, dict] | None:
    """A random rational ``(p_hat, s0)`` with ``H(p_hat) = 0`` and ``F(p_hat, s0) = 0``.

    First a point of the constraint set and a sensor point solved on its manifold (the
    coefficient test's point, so both tests start from the same data where they can); when
    that has no rational solution, a joint point (see the module text).  ``None`` when no
    rational point is found.
    """
    sampler = Sampler(seed)
    p_hat = sampler.parameters(ring, constraints, params)
    s0, on = sampler.sensor_point(ring, equations, sensors, angles, p_hat)
    if on:
        return p_hat, {k: v for k, v in s0.items() if k not in p_hat}
    rng = Sampler(seed + 15485863)
    exclude: set = set()
    for _ in range(tries):
        try:
            found = _joint_point(ring, equations, constraints, params, sensors, angles, rng,
                                 frozenset(exclude))
        except _Degenerate as exc:
            exclude |= set(exc.names)
            continue
        if found is not None:
            values = found
            return ({p: values[p] for p in params},
                    {k: v for k, v in values.items() if k not in params})
    return None


def _circle_pairs(ring, constraints, angles):
    pairs = [(cos_name(a), sin_name(a)) for a in angles]
    for h in constraints:
        sphere = _unit_sphere(ring, h)
        if sphere and len(sphere) == 2:
            pairs.append(tuple(sphere))
    return pairs


def _joint_point(ring, equations, constraints, params, sensors, angles, rng, exclude=frozenset()):
    names = list(params) + [v for v in ring.names if v not in params]
    pairs = _circle_pairs(ring, constraints, angles)
    circle_vars = {v for pair in pairs for v in pair}
    other_constraints = [h for h in constraints if not (_unit_sphere(ring, h) and
                                                        len(_unit_sphere(ring, h)) == 2)]
    constrained = {ring.names[i] for h in other_constraints
                   for i, d in enumerate(h.degrees()) if d}
    # variables the equations are jointly affine in (no product of two of them)
    affine: list[str] = []
    for v in names:
        if v in circle_vars or v in constrained or v not in ring.index or v in exclude:
            continue
        i = ring.index[v]
        ok = True
        for e in equations:
            for exps in e.monoms():
                if exps[i] > 1 or (exps[i] and any(exps[ring.index[a]] for a in affine)):
                    ok = False
                    break
            if not ok:
                break
        if ok and any(e.degrees()[i] for e in equations):
            affine.append(v)
    idx = [ring.index[a] for a in affine]
    # F = M a + f0 with M, f0 free of the affine variables; eliminate fraction-free
    rows = []
    for e in equations:
        coeffs = [e.derivative(i) for i in idx]
        f0 = e.compose(*[ring.zero() if k in idx else ring.gens[n]
                         for k, n in enumerate(ring.names)], ctx=ring.ctx)
        rows.append(coeffs + [f0])
    residual = []
    work = [list(r) for r in rows]
    col_pivots = []
    r0 = 0
    for col in range(len(idx)):
        piv = next((r for r in range(r0, len(work)) if not work[r][col].is_zero()), None)
        if piv is None:
            continue
        work[r0], work[piv] = work[piv], work[r0]
        for r in range(len(work)):
            if r != r0 and not work[r][col].is_zero():
                f, g = work[r0][col], work[r][col]
                work[r] = [ring.reduce_trig(f * a - g * b) for a, b in zip(work[r], work[r0])]
        col_pivots.append(col)
        r0 += 1
    for r in range(r0, len(work)):
        if not work[r][-1].is_zero():
            residual.append(work[r][-1])
    values: dict[str, Fraction] = {}
    for h in other_constraints:
        try:
            rng._satisfy(ring, h, values)
        except ComputationError:
            return None
    for g in sorted(residual, key=lambda g: sum(1 for d in g.degrees() if d)):
        if not _solve_residual(ring, g, values, pairs, rng):
            return None
    for u, v in pairs:
        if u not in values and v not in values:
            values[u], values[v] = rng.circle()
        elif (u in values) != (v in values):
            return None
    for n in ring.names:
        if n not in values and n not in affine:
            values[n] = rng.rational()
    # the affine variables: random values off the pivots, then a linear solve
    for k, a in enumerate(affine):
        if k not in col_pivots:
            values[a] = rng.rational()
    chosen = [affine[c] for c in col_pivots]
    if chosen:
        target = Ring.get(chosen)
        lin_rows, rhs = [], []
        for e in equations:
            lin = evaluate(e, ring, values, target)
            terms = lin.to_dict()
            if any(sum(m) > 1 for m in terms):
                return None
            unit = [tuple(int(i == j) for i in range(len(chosen))) for j in range(len(chosen))]
            lin_rows.append([terms.get(u, flint.fmpq(0)) for u in unit])
            rhs.append(-terms.get((0,) * len(chosen), flint.fmpq(0)))
        mat = flint.fmpq_mat(len(lin_rows), len(chosen), [c for r in lin_rows for c in r])
        if mat.rank() < len(chosen):
            return None
        # least-squares-free: pick independent rows
        pick, basis = [], []
        for i, row in enumerate(lin_rows):
            trial = basis + [row]
            if flint.fmpq_mat(len(trial), len(chosen), [c for r in trial for c in r]).rank() == len(trial):
                pick.append(i)
                basis = trial
        k = len(chosen)
        sol = flint.fmpq_mat(k, k, [c for r in basis for c in r]).solve(
            flint.fmpq_mat(k, 1, [rhs[i] for i in pick]))
        for j, a in enumerate(chosen):
            values[a] = Fraction(int(sol[j, 0].p), int(sol[j, 0].q))
    at = PointValue(ring, values)
    if any(at(e) != 0 for e in equations) or any(at(h) != 0 for h in constraints):
        return None
    zero = [a for a in chosen if values[a] == 0]
    if zero:
        # solved to 0: a factor of an equation (an edge of length 0), a degenerate point;
        # the caller retries with it among the other variables
        raise _Degenerate(zero)
    return values


class _Degenerate(Exception):
    def __init__(self, names):
        self.names = names


def _solve_residual(ring, g, values, pairs, rng) -> bool:
    """Satisfy one relation free of the affine variables: on a circle it is linear in."""
    free = [ring.names[i] for i, d in enumerate(g.degrees()) if d and ring.names[i] not in values]
    if not free:
        return PointValue(ring, values)(g) == 0
    for u, v in pairs:
        if u not in free or v not in free:
            continue
        iu, iv = ring.index[u], ring.index[v]
        if any(m[iu] + m[iv] > 1 for m in g.monoms()):
            continue
        for _ in range(8):
            trial = dict(values)
            for n in free:
                if n in (u, v) or n in trial:
                    continue
                pair = next((p for p in pairs if n in p), None)
                if pair is not None:
                    trial[pair[0]], trial[pair[1]] = rng.circle()
                else:
                    trial[n] = rng.rational()
            lin = evaluate(g, ring, trial, Ring.get([u, v])).to_dict()
            a, b, e = (_fraction(lin.get(k, 0)) for k in ((1, 0), (0, 1), (0, 0)))
            point = _circle_line(a, b, e, rng)
            if point is not None:
                trial[u], trial[v] = point
                values.update(trial)
                return True
    for var in free:
        if var in {x for p in pairs for x in p}:
            continue
        i = ring.index[var]
        if all(m[i] for m in g.monoms()):
            continue  # a factor: its root 0 is a degenerate configuration (edge of length 0)
        trial = dict(values)
        for n in free:
            if n != var and n not in trial:
                pair = next((p for p in pairs if n in p), None)
                if pair is not None:
                    trial[pair[0]], trial[pair[1]] = rng.circle()
                else:
                    trial[n] = rng.rational()
        solved = _solve_affine(ring, g, var, trial)
        if solved is not None:
            trial[var] = solved
            values.update(trial)
            return True
    return False


def _circle_line(a: Fraction, b: Fraction, e: Fraction, rng) -> tuple | None:
    """A rational point of ``a u + b v + e = 0`` on ``u^2 + v^2 = 1``, if there is one."""
    n2 = a * a + b * b
    if n2 == 0:
        return None
    disc = n2 - e * e
    if disc < 0:
        return None
    root = _rational_sqrt(disc)
    if root is None:
        return None
    sign = 1 if rng.rng.random() < 0.5 else -1
    u = (-a * e + sign * b * root) / n2
    v = (-b * e - sign * a * root) / n2
    return u, v


def _fraction(v) -> Fraction:
    if isinstance(v, flint.fmpq):
        return Fraction(int(v.p), int(v.q))
    return Fraction(v)


def _rational_sqrt(x: Fraction) -> Fraction | None:
    n, d = x.numerator, x.denominator
    rn, rd = math.isqrt(n), math.isqrt(d)
    if rn * rn == n and rd * rd == d:
        return Fraction(rn, rd)
    return None
