"""Taylor coefficients of a contact model about a symbolic sensor point (paper eqs. 7-9).

The coefficient of multi-index ``alpha`` is the partial derivative
``d^|alpha| F / ds^alpha`` evaluated at a symbolic ``s0``; since ``s0`` stays
symbolic, it *is* the derivative polynomial in the ring ``Q[p, s]`` (angles as
cos/sin pairs).  Coefficients are listed in graded order following the model's
sensor order, so for sensors ``[theta, x, y]`` they are the paper's ``a0 ... a9``
of eq. (14).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations_with_replacement
from math import comb
from typing import Sequence

from cas_plugin.algebra.polys import Ring, cos_name, sign_normalized, sin_name

__all__ = ["Coefficient", "TaylorSeries", "graded_indices", "model_ring", "n_coefficients"]


def n_coefficients(order: int, m: int) -> int:
    """Number of Taylor coefficients up to ``order`` in ``m`` variables (paper eq. 9).

    >>> n_coefficients(2, 3)
    10
    """
    return comb(order + m, m)


def graded_indices(m: int, order: int):
    """Multi-indices (as sorted tuples of sensor positions) of one order, in the paper's order.

    >>> list(graded_indices(3, 2))
    [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    """
    return combinations_with_replacement(range(m), order)


def derivative_name(multi_index, sensors) -> str:
    """``F`` for order 0, else ``F_`` and the sensors, e.g. ``F_theta_x``.

    >>> derivative_name((0, 1), ("theta", "x"))
    'F_theta_x'
    """
    return "F" if not multi_index else "F_" + "_".join(sensors[i] for i in multi_index)


def sensor_variables(sensors: Sequence[str], angles: Sequence[str]) -> list[str]:
    out = []
    for s in sensors:
        out += [cos_name(s), sin_name(s)] if s in angles else [s]
    return out


def model_ring(model, rename: dict | None = None, sensors=None, angles=None) -> tuple[Ring, dict]:
    """The ring ``Q[parameters, sensors]`` of a model.

    ``rename`` maps parameter names to ring names (to keep two models apart);
    ``sensors``/``angles`` override the model's own (a union for model pairs).
    Returns the ring and the parameter-name map.
    """
    rename = {p: (rename or {}).get(p, p) for p in model.parameters}
    sensors = model.sensors if sensors is None else sensors
    angles = model.angles if angles is None else angles
    names = [rename[p] for p in model.parameters] + sensor_variables(sensors, angles)
    pairs = [(cos_name(a), sin_name(a)) for a in angles]
    return Ring.get(names, pairs), rename


@dataclass(frozen=True)
class Coefficient:
    """One Taylor coefficient: position in graded order, multi-index and its polynomials."""

    index: int
    order: int
    multi_index: tuple[int, ...]
    keys: tuple  # one (sign, canonical id) per equation; see TaylorSeries.poly
    series: "TaylorSeries" = field(default=None, compare=False, repr=False)

    @property
    def derivative(self) -> str:
        """The derivative's name, e.g. ``F_theta_x`` (``F`` for order 0)."""
        return derivative_name(self.multi_index, self.series.sensors)

    @property
    def polys(self) -> tuple:
        """One reduced polynomial per equation."""
        return tuple(self.series.poly(k) for k in self.keys)


class TaylorSeries:
    """Lazily computed Taylor coefficients of a list of equations in a ring.

    Every coefficient is stored as ``sign * canonical[cid]``: polynomials equal up to sign
    share one canonical entry, and the derivative of a canonical polynomial is computed once
    per sensor.  Since kinematic models have few distinct coefficients (30 for model C to
    any order), high orders cost dictionary look-ups, not polynomial arithmetic.

    Parameters
    ----------
    ring : Ring
        Contains the sensor variables (angles as cos/sin pairs).
    equations : sequence of fmpq_mpoly
        ``F(p, s)``, already in ``ring``.
    sensors, angles : sequence of str
        The sensor order defines the coefficient order.
    """

    def __init__(self, ring: Ring, equations, sensors: Sequence[str], angles: Sequence[str]):
        self.ring = ring
        self.equations = tuple(ring.reduce_trig(e) for e in equations)
        self.sensors = tuple(sensors)
        self.angles = frozenset(angles)
        self.canonical = [ring.zero()]  # cid 0 is the zero polynomial
        # ring variables each sensor enters through: a canonical polynomial free of them has
        # a zero derivative, which a degree look-up decides without computing it
        self._sensor_vars = [(ring.index[cos_name(v)], ring.index[sin_name(v)])
                             if v in self.angles else (ring.index[v],) for v in self.sensors]
        self._degrees = [()]
        self._derivatives: list[list] = [[(0, 0)] * len(self.sensors)]
        self._cid: dict[tuple, list[int]] = {}
        self._keys: dict[tuple[int, ...], tuple] = {(): tuple(self._intern(e) for e in self.equations)}
        self._orders: dict[int, list[Coefficient]] = {}
        self._operators = [ring.derivative_operator(v, v in self.angles) for v in self.sensors]

    def _intern(self, poly) -> tuple[int, int]:
        if poly.is_zero():
            return 0, 0
        sign, normal = sign_normalized(poly)
        # flint polynomials are unhashable and printing them is slow: bucket by a cheap
        # invariant, then compare exactly
        bucket = self._cid.setdefault((len(normal), normal.total_degree()), [])
        for cid in bucket:
            if self.canonical[cid] == normal:
                return sign, cid
        cid = len(self.canonical)
        self.canonical.append(normal)
        self._degrees.append(normal.degrees())
        self._derivatives.append([None] * len(self.sensors))
        bucket.append(cid)
        return sign, cid

    def _derive(self, key: tuple[int, int], i: int) -> tuple[int, int]:
        sign, cid = key
        if cid == 0:
            return 0, 0
        # _derivatives[cid][i]: the derivative of the canonical polynomial, computed once
        row = self._derivatives[cid]
        base = row[i]
        if base is None:
            degrees = self._degrees[cid]
            if any(degrees[v] for v in self._sensor_vars[i]):
                base = self._intern(self._operators[i](self.canonical[cid]))
            else:
                base = (0, 0)
            row[i] = base
        return base if sign == 1 else (-base[0], base[1])

    def keys(self, multi_index: tuple[int, ...]) -> tuple:
        """``(sign, canonical id)`` of the coefficient of each equation."""
        found = self._keys.get(multi_index)
        if found is None:
            # graded enumeration computes prefixes first, so this recursion is one level deep
            prev = self.keys(multi_index[:-1])
            last = multi_index[-1]
            derive = self._derive
            found = self._keys[multi_index] = tuple([derive(k, last) for k in prev])
        return found

    def derivative_polys(self, multi_index: tuple[int, ...]) -> tuple:
        return tuple(self.canonical[cid] * sign if sign else self.ring.zero()
                     for sign, cid in self.keys(multi_index))

    def order(self, k: int) -> list[Coefficient]:
        """The coefficients of exact order ``k``, in graded order."""
        if k not in self._orders:
            start = n_coefficients(k - 1, len(self.sensors)) if k > 0 else 0
            out = []
            for j, mi in enumerate(graded_indices(len(self.sensors), k)):
                out.append(Coefficient(start + j, k, mi, self.keys(mi), self))
            self._orders[k] = out
        return self._orders[k]

    def poly(self, key: tuple[int, int]):
        sign, cid = key
        return self.canonical[cid] * sign if sign else self.ring.zero()

    def up_to(self, k: int) -> list[Coefficient]:
        out = []
        for j in range(k + 1):
            out += self.order(j)
        return out


def scalar_key(poly):
    """A hashable key identifying a polynomial up to sign, and the sign used."""
    sign, normal = sign_normalized(poly)
    return str(normal), sign


@dataclass(frozen=True)
class Row:
    """One scalar coefficient equation: a multi-index of one equation (or of a pair)."""

    index: int  # position of the multi-index in graded order (paper's a_i subscript)
    order: int
    derivative: str
    equation: int  # equation number (0-based) of the first model
    polys: tuple  # one polynomial per series


def graded_rank(multi_index: Sequence[int], m: int) -> int:
    """Position of a sorted multi-index among those of its order, in graded order.

    >>> [graded_rank(t, 3) for t in graded_indices(3, 2)]
    [0, 1, 2, 3, 4, 5]
    """
    rank, prev, k = 0, 0, len(multi_index)
    for pos, x in enumerate(multi_index):
        rest = k - pos - 1
        for v in range(prev, x):
            rank += comb(rest + (m - v) - 1, rest)
        prev = x
    return rank


def coefficient_rows(series: Sequence[TaylorSeries], max_order: int,
                     assignment: Sequence[int] | None = None):
    """Distinct non-trivial coefficient rows, in graded order, up to closure or ``max_order``.

    A row is trivial when all its polynomials are zero and a duplicate when it equals an
    earlier row up to a common sign.  Mixed partials commute, so the rows of order ``k + 1``
    are the derivatives of the rows of order ``k``: when an order adds no new row, no higher
    order can (closure), and the rows then carry *all* the information of the Taylor series.
    Each row is labelled by its first multi-index in graded order; inserting the same index
    into two sorted multi-indices keeps their order, so first appearances propagate from one
    order to the next without enumerating all multi-indices.

    Returns
    -------
    rows : list of Row
    closure : int or None
        Highest order that contributed a row, when closure was proved; else None.
    reached : int
        Highest order examined.
    """
    first = series[0]
    neq = max(len(s.equations) for s in series)
    # a model with fewer equations is compared through zero equations (its residual vector
    # padded with 0): F_A = F_B then needs the extra equations of the other to vanish
    assignment = list(assignment) if assignment is not None else list(range(neq))
    m = len(first.sensors)

    def normalize(keys):
        lead = next((sign for sign, _ in keys if sign), 0)
        return tuple((sign * lead, cid) for sign, cid in keys) if lead else None

    memo: dict = {}  # after closure every order repeats the keys of the last one

    def derive(key, i):
        found = memo.get((key, i), memo)
        if found is memo:
            found = memo[(key, i)] = normalize([s._derive(k, i) for s, k in zip(series, key)])
        return found

    level: dict = {}  # key -> first (multi-index, equation) of the current order
    for e in range(len(assignment)):
        own0 = first.keys(())
        per = [own0[e] if e < len(own0) else (0, 0)]
        for s in series[1:]:
            own = s.keys(())
            per.append(own[assignment[e]] if assignment[e] < len(own) else (0, 0))
        key = normalize(per)
        if key is not None and key not in level:
            level[key] = ((), e)
    seen: set = set()
    rows: list[Row] = []
    last_informative = 0
    for k in range(max_order + 1):
        if k > 0:
            nxt: dict = {}
            for key, (mi, e) in level.items():
                for i in range(m):
                    d = derive(key, i)
                    if d is None:
                        continue
                    cand = (tuple(sorted(mi + (i,))), e)
                    if d not in nxt or cand < nxt[d]:
                        nxt[d] = cand
            level = nxt
        new = sorted((where, key) for key, where in level.items() if key not in seen)
        if not new and k > 0:
            return rows, last_informative, k
        start = n_coefficients(k - 1, m) if k > 0 else 0
        for (mi, e), key in new:
            polys = tuple(s.poly(kk) for s, kk in zip(series, key))
            rows.append(Row(start + graded_rank(mi, m), k, derivative_name(mi, first.sensors),
                            e, polys))
        seen |= level.keys()
        if level:
            last_informative = k
    return rows, None, max_order
