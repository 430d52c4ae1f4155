"""The branch of a contact manifold through a rational point, in exact power series.

Near a smooth point ``s0`` of ``{s : G(s) = 0}`` the branch is a graph
``s_dep = g(s_ind)`` (implicit function theorem); along a line ``s_ind = s0_ind + t v``
every sensor variable, hence every sensor monomial, is a power series in ``t`` with
rational coefficients (Newton iteration on ``fmpq_series``; ``cos``/``sin`` of a series are
exact).  :class:`Branch` computes the *observable space* ``W`` of a list of monomials, the
span of their value vectors on the branch, from the coefficients of those series (see
:mod:`cas_plugin.engine.manifold` for the stopping rules).  The arithmetic is a field
object (:class:`_Rationals` here; :mod:`cas_plugin.engine.real_branch` plugs in reals).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Sequence

import flint

from cas_plugin.algebra.polys import PointValue, Ring, cos_name, sin_name
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.errors import ComputationError

__all__ = ["Branch", "NotSmoothError", "ObservableSpace", "rref_rows", "to_fmpq"]

START_PRECISION = 12
MAX_PRECISION = 96
MAX_LINES = 64
# the stopping rule's ranks are taken modulo this prime (the rational ones of a force-torque
# state's stacked jets took 1.3 s each, 78 s of one pair); the exact basis checks the last
RANK_PRIME = 2 ** 61 - 1


class NotSmoothError(ComputationError):
    """The point is not a smooth point of the contact manifold (the chart does not exist)."""


def to_fmpq(v) -> flint.fmpq:
    """``v`` (an int, Fraction or fmpq) as an ``fmpq``.

    >>> to_fmpq(Fraction(3, 4))
    3/4
    """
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
        return to_fmpq(v)

    @staticmethod
    def zero(c) -> bool:
        return c == 0

    @staticmethod
    def rank(rows, ncols) -> int:
        return flint.fmpq_mat(len(rows), ncols, [c for r in rows for c in r]).rank() if rows else 0

    @staticmethod
    def rank_mod_p(rows, ncols) -> int | None:
        """The rank modulo :data:`RANK_PRIME`: at most the rational rank, equal unless the
        prime divides its minors; None where it divides a denominator."""
        if not rows:
            return 0
        entries = []
        for r in rows:
            for c in r:
                q = int(c.q) % RANK_PRIME
                if q == 0:
                    return None
                entries.append(int(c.p) * pow(q, -1, RANK_PRIME) % RANK_PRIME)
        return flint.nmod_mat(len(rows), ncols, entries, RANK_PRIME).rank()

    @staticmethod
    def pivots(rows, ncols) -> list[int]:
        """Pivot columns of the row echelon form (the columns that add rank, left to right)."""
        if not rows:
            return []
        mat, rank = flint.fmpq_mat(len(rows), ncols, [c for r in rows for c in r]).rref()
        return [next(c for c in range(ncols) if mat[r, c] != 0) for r in range(rank)]

    @staticmethod
    def basis(rows) -> list[list]:
        return rref_rows(rows)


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
        self.seed = seed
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

    def fresh(self) -> "Branch":
        """This branch before any line is drawn: what a new one at its seed would be.

        Its random lines come in the order questions ask for them, so a branch shared by
        several computations (:func:`~cas_plugin.engine.observation.observed`) hands each one
        a fresh copy, and what each computes does not depend on what was asked before.
        """
        other = copy.copy(self)
        other.rng = Sampler(self.seed + 4241)
        other.lines = []
        return other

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

    def observable_space(self, monomials: Sequence[tuple]) -> ObservableSpace:
        """The span of the monomials' value vectors on the branch (see the module text)."""
        J = len(monomials)
        if J == 0:
            return ObservableSpace([], 0, 0, 0, [])
        F = self.field
        if self.dimension == 0:
            at = self._at_point()
            row = [at(self.ring.ctx.term(coeff=flint.fmpq(1), exp_vec=m)) for m in monomials]
            return ObservableSpace(F.basis([row]), 0, 1, 0, [1])
        # lines are added until one adds no rank; modulo a prime where the field has one,
        # and then the exact basis must have the rank found (else exact ranks decide: that
        # pass always ends the loop, an exact rank being its basis's length)
        for rank_of in (getattr(F, "rank_mod_p", None), F.rank):
            settled = self._settle(monomials, rank_of) if rank_of else None
            if settled is not None:
                stacked, rank, orders = settled
                basis = F.basis(stacked)
                if len(basis) == rank:
                    break
        return ObservableSpace(basis, len(orders), rank, max(orders), orders)

    def _settle(self, monomials, rank_of) -> tuple[list, int, list] | None:
        """Jets of lines until a line adds no rank: ``(rows, rank, orders)``; None where
        ``rank_of`` cannot tell."""
        J = len(monomials)
        stacked: list[list] = []
        rank, orders, i = 0, [], 0
        while True:
            if i >= MAX_LINES:
                raise NotSmoothError(f"the observable space did not settle within {MAX_LINES} lines")
            rows, used = self._line_jets(i, monomials)
            orders.append(used)
            stacked += rows
            new_rank = rank_of(stacked, J)
            if new_rank is None:
                return None
            if new_rank == rank and i > 0:
                break
            rank = new_rank
            i += 1
            if rank == J:
                break  # nothing can be added: every monomial is independent on the branch
        return stacked, rank, orders

    def _line_jets(self, i: int, monomials) -> tuple[list[list], int]:
        """Jets of line ``i`` up to the order where their span stops growing."""
        while len(self.lines) <= i:
            direction = [to_fmpq(self.rng.rational()) for _ in self.chart.independent]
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


def rref_rows(rows) -> list[list]:
    """The non-zero rows of the reduced row echelon form of rational ``rows``.

    >>> rref_rows([[flint.fmpq(2), flint.fmpq(4)], [flint.fmpq(1), flint.fmpq(2)]])
    [[1, 2]]
    """
    if not rows:
        return []
    J = len(rows[0])
    mat, rank = flint.fmpq_mat(len(rows), J, [c for r in rows for c in r]).rref()
    return [[mat[r, j] for j in range(J)] for r in range(rank)]
