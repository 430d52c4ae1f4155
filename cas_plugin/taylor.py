"""Taylor coefficients of a contact model about a symbolic sensor point (paper eqs. 7-9).

The coefficient of multi-index ``alpha`` is the partial derivative
``d^|alpha| F / ds^alpha`` evaluated at a symbolic ``s0``; since ``s0`` stays
symbolic, it *is* the derivative polynomial in the ring ``Q[p, s]`` (angles as
cos/sin pairs).  Coefficients are listed in graded order following the model's
sensor order, so for sensors ``[theta, x, y]`` they are the paper's ``a0 ... a9``
of eq. (14).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations_with_replacement
from math import comb
from typing import Sequence

from .polys import Ring, cos_name, sign_normalized, sin_name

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
    return Ring(names, pairs), rename


@dataclass(frozen=True)
class Coefficient:
    """One Taylor coefficient: position in graded order, multi-index and its polynomials."""

    index: int
    order: int
    multi_index: tuple[int, ...]
    derivative: str  # e.g. "F_theta_x" ("F" for order 0)
    polys: tuple  # one reduced polynomial per equation


class TaylorSeries:
    """Lazily computed Taylor coefficients of a list of equations in a ring.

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
        self._cache: dict[tuple[int, ...], tuple] = {(): self.equations}
        self._orders: dict[int, list[Coefficient]] = {}

    def derivative_polys(self, multi_index: tuple[int, ...]) -> tuple:
        if multi_index in self._cache:
            return self._cache[multi_index]
        prev = self.derivative_polys(multi_index[:-1])
        var = self.sensors[multi_index[-1]]
        polys = tuple(self.ring.reduce_trig(self.ring.derivation(p, var, var in self.angles))
                      for p in prev)
        self._cache[multi_index] = polys
        return polys

    def order(self, k: int) -> list[Coefficient]:
        """The coefficients of exact order ``k``, in graded order."""
        if k not in self._orders:
            start = n_coefficients(k - 1, len(self.sensors)) if k > 0 else 0
            out = []
            for j, mi in enumerate(graded_indices(len(self.sensors), k)):
                name = "F" if not mi else "F_" + "_".join(self.sensors[i] for i in mi)
                out.append(Coefficient(start + j, k, mi, name, self.derivative_polys(mi)))
            self._orders[k] = out
        return self._orders[k]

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


def coefficient_rows(series: Sequence[TaylorSeries], max_order: int,
                     assignment: Sequence[int] | None = None):
    """Distinct non-trivial coefficient rows, in graded order, up to closure or ``max_order``.

    A row is trivial when all its polynomials are zero and a duplicate when it equals an
    earlier row up to a common sign.  When a whole order adds no new row, every higher
    order is redundant too (derivatives of duplicates are duplicates), which is reported
    as the closure order: the rows then carry *all* the information of the Taylor series.

    Returns
    -------
    rows : list of Row
    closure : int or None
        Highest order that contributed a row, when closure was proved; else None.
    reached : int
        Highest order computed.
    """
    first = series[0]
    neq = len(first.equations)
    assignment = list(assignment) if assignment is not None else list(range(neq))
    seen: set = set()
    rows: list[Row] = []
    last_informative = 0
    for k in range(max_order + 1):
        new = 0
        per_series = [s.order(k) for s in series]
        for j, coeff in enumerate(per_series[0]):
            for e in range(neq):
                polys = [coeff.polys[e]]
                for s_i in range(1, len(series)):
                    other = per_series[s_i][j].polys
                    idx = assignment[e]
                    polys.append(other[idx] if idx < len(other) else series[s_i].ring.zero())
                if all(p.is_zero() for p in polys):
                    continue
                lead = next(p for p in polys if not p.is_zero())
                sign = 1 if lead.leading_coefficient() > 0 else -1
                key = tuple(str(sign * p) for p in polys)
                if key in seen:
                    continue
                seen.add(key)
                rows.append(Row(coeff.index, k, coeff.derivative, e, tuple(polys)))
                new += 1
        if new:
            last_informative = k
        elif k > 0:
            return rows, last_informative, k
    return rows, None, max_order
