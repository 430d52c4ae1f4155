"""The observation system: what the data of sensor paths on the contact manifold say about ``p``.

A sensor path stays on the branch ``V`` through ``s0`` of the contact manifold
``F(p_hat, s) = 0`` (:mod:`cas_plugin.engine.manifold`).  Parameters ``p`` explain the data
of every such path exactly when each equation ``F_e(p, .)`` vanishes on ``V``.  With
``F_e(p, s) = sum_j c_ej(p) m_j(s)`` over sensor monomials ``m_j`` this is linear in
``c_e(p)``: ``c_e(p)`` must be orthogonal to the observable space ``W`` of the branch.  For a
reduced basis ``w_1 .. w_r`` of ``W`` the data-level system is

    d_k.e(p) = sum_j w_kj c_ej(p) = 0   (k = 1..r, every equation e),   H(p) = 0,

(:func:`observation_system`), with a Rabinowitsch condition that keeps the fitted contact
non-degenerate at ``s0`` (:func:`nondegeneracy`).  Both data-level verdicts,
:mod:`cas_plugin.engine.data_level` and :mod:`cas_plugin.engine.data_distinction`, build on it.
"""

from __future__ import annotations

import copy
import math
import threading
from collections import OrderedDict
from itertools import combinations
from typing import Sequence

import flint

from cas_plugin.algebra.polys import Ring, evaluate, value_at
from cas_plugin.algebra.sampling import SAMPLE_SET_SIZE, Sampler
from cas_plugin.engine.branch import NotSmoothError, to_fmpq
from cas_plugin.engine.manifold import observe
from cas_plugin.engine.real_branch import RealBranch
from cas_plugin.engine.solutions import fraction_text

__all__ = ["EXPANSION_SIZE", "METHOD", "METHOD_IDEAL", "METHOD_REAL", "NONDEG",
           "OBSERVATIONS_HELD", "Observation", "data_probability", "free_directions",
           "monomial_text", "nondegeneracy", "observation_system", "observed"]

METHOD = ("observable space of the branch of the contact manifold through s0: exact power "
          "series of the sensor monomials along random lines of its chart (implicit function "
          "theorem, Newton's method on series); parameters fit when every equation is "
          "orthogonal to it")
METHOD_IDEAL = ("observable space from normal forms modulo the contact ideal at p_hat "
                "(no smooth rational point of the manifold was found; its zero set was checked "
                "to be irreducible over Q, so it is the branch); parameters fit when every "
                "equation is orthogonal to it; no non-degeneracy condition (a point is needed)")
METHOD_REAL = ("observable space of the branch through a real point s0 (no smooth rational "
               "point was found; the branch is one component of the zero set, which may "
               "split over Q): power series along random lines in 1000-bit arithmetic, the "
               "rational reduced basis recovered exactly and checked on a further line; no "
               "non-degeneracy condition (s0 is irrational)")


class Observation:
    """One model observed at one generic point: its branch (or contact ideal) at ``p_hat``.

    Parameters
    ----------
    ring : Ring
        The model ring (parameters first).
    equations, constraints : sequence of fmpq_mpoly
    params, sensors, angles : sequence of str
    seed : int
    backend : str or Backend
        Where the contact ideal is decided, if one is needed (see :func:`observe`).

    Examples
    --------
    >>> R = Ring(["p", "x", "y"])
    >>> p, x, y = R.gen("p"), R.gen("x"), R.gen("y")
    >>> obs = Observation(R, [y - p * x], [], ["p"], ["x", "y"], [], seed=0)
    >>> obs.chart_rank, obs.method == METHOD
    (1, True)
    """

    def __init__(self, ring: Ring, equations, constraints, params, sensors, angles, seed,
                 backend="flint"):
        self.ring, self.params = ring, list(params)
        self.p_hat, s0, self.branch = observe(ring, equations, constraints, params, sensors,
                                              angles, seed, backend)
        self.s0 = s0 or {}
        self.sensor_ring = self.branch.ring
        self.chart_rank = (len(self.branch.chart.equations) if s0 is not None else 0)

    def fresh(self) -> "Observation":
        """This observation with its branch before any line is drawn (see ``Branch.fresh``)."""
        other = copy.copy(self)
        other.branch = self.branch.fresh()
        return other

    @property
    def method(self) -> str:
        """How the observable space is obtained (:data:`METHOD` and its variants)."""
        if isinstance(self.branch, RealBranch):
            return METHOD_REAL
        return METHOD if self.s0 else METHOD_IDEAL


OBSERVATIONS_HELD = 32
"""Observations a process keeps (:func:`observed`): a build's worker meets each model in some
thirty pairs, and a pair asks each side at two or three seeds."""

_HELD: OrderedDict = OrderedDict()
_HELD_LOCK = threading.Lock()  # a Dask worker computes in threads


def observed(ring: Ring, equations, constraints, params, sensors, angles, seed,
             backend: str = "flint") -> Observation:
    """The :class:`Observation` of these inputs, computed once per process.

    An observation depends on its inputs only (its points come from ``seed``), so the pairs
    of a build that share a model share its observation: tens of milliseconds for most
    catalogue models, seconds for a force-torque state (6.5 s for one contact ideal modulo
    the primes).  The inputs are the key, by their text, so a model rebuilt from its file
    hits too.  Each caller gets a :meth:`~Observation.fresh` copy, so its answers do not
    depend on the questions earlier callers asked.  A
    :class:`~cas_plugin.engine.branch.NotSmoothError` is kept like a result and raised
    again; ``backend`` is a name (a backend object is not kept: its primes are its own).

    Examples
    --------
    >>> R = Ring(["p", "x", "y"])
    >>> p, x, y = R.gen("p"), R.gen("x"), R.gen("y")
    >>> one = observed(R, [y - p * x], [], ["p"], ["x", "y"], [], 0)
    >>> two = observed(R, [y - p * x], [], ["p"], ["x", "y"], [], 0)
    >>> one.p_hat is two.p_hat, one.branch is two.branch   # one computation, fresh branches
    (True, False)
    """
    make = lambda: Observation(ring, equations, constraints, params, sensors, angles, seed,
                               backend)
    if not isinstance(backend, str):
        return make()
    key = (ring, tuple(map(str, equations)), tuple(map(str, constraints)), tuple(params),
           tuple(sensors), tuple(angles), seed, backend)
    with _HELD_LOCK:
        hit = _HELD.get(key)
        if hit is not None:
            _HELD.move_to_end(key)
    if hit is None:
        try:
            hit = make()
        except NotSmoothError as exc:
            hit = exc
        with _HELD_LOCK:
            _HELD[key] = hit
            while len(_HELD) > OBSERVATIONS_HELD:
                _HELD.popitem(last=False)
    if isinstance(hit, NotSmoothError):
        raise hit.with_traceback(None)
    return hit.fresh()


def _split(ring: Ring, equations, n_params: int):
    """Sensor monomials (graded) and, per equation, ``{sensor monomial: {param monomial: c}}``."""
    parts, monoms = [], set()
    for f in equations:
        by = {}
        for mon, c in f.terms():
            by.setdefault(mon[n_params:], {})[mon[:n_params]] = c
        parts.append(by)
        monoms |= set(by)
    ordered = sorted(monoms, key=lambda m: (sum(m), tuple(-e for e in m)))
    return ordered, parts


def observation_system(ring: Ring, equations, params: Sequence[str], target: Ring,
                       values: dict, space_of):
    """The data-level equations ``sum_j w_kj c_ej(p)`` in ``target``.

    ``ring`` has the parameters first (as :func:`cas_plugin.engine.taylor.model_ring` builds it);
    parameters not in ``target`` take their ``values``; ``space_of(monomials)`` returns the
    observable space over those sensor monomials.  Returns the polynomials, their labels, the
    monomials and the space.
    """
    n = len(params)
    monoms, parts = _split(ring, equations, n)
    space = space_of(monoms)
    P = Ring.get(params)
    coeff_polys = []
    for by in parts:
        row = []
        for m in monoms:
            terms = by.get(m, {})
            poly = P.ctx.from_dict(terms) if terms else P.zero()
            row.append(evaluate(poly, P, values, target))
        coeff_polys.append(row)
    polys, labels, pivots = [], [], []
    neq = len(equations)
    for k, w in enumerate(space.basis):
        pivot = next(j for j, v in enumerate(w) if v != 0)
        for e, row in enumerate(coeff_polys):
            total = target.zero()
            for wj, c in zip(w, row):
                if wj != 0 and not c.is_zero():
                    total = total + c * wj
            if total.is_zero():
                continue
            polys.append(total)
            labels.append(f"d{k + 1}" + (f".{e + 1}" if neq > 1 else ""))
            pivots.append(monoms[pivot])
    return polys, labels, pivots, monoms, space


NONDEG = "_t"  # Rabinowitsch variable: t * det = 1 keeps the fitted contact non-degenerate


def nondegeneracy(ring: Ring, equations, params: Sequence[str], sensors, angles, target: Ring,
                  values: dict, rank: int, rng: Sampler):
    """``t * det(A J(p, s0) B) - 1`` with random ``A``, ``B``: the fitted contact keeps rank.

    ``J`` is the Jacobian of the equations by the sensor coordinates at ``s0``; by
    Cauchy-Binet ``det(A J B)`` is a random combination of its ``rank``-minors, so the
    condition removes exactly (with high probability) the parameters whose contact
    manifold at ``s0`` has lost rank, e.g. two edges of a corner made to coincide.  Those
    parameters describe another contact (fewer independent constraints), the issue's
    "non-vanishing condition" of the implicit-function formulation.
    """
    if rank == 0:
        # no point to hold the rank at: t is fixed to 1, so that it adds no dimension
        return target.zctx.gen(target.index[NONDEG]) - 1
    ops = [ring.derivative_operator(x, x in angles) for x in sensors]
    J = [[evaluate(op(f), ring, values, target) for op in ops] for f in equations]
    A = [[to_fmpq(rng.rational()) for _ in equations] for _ in range(rank)]
    B = [[to_fmpq(rng.rational()) for _ in range(rank)] for _ in sensors]
    AJ = [[sum((A[i][e] * J[e][k] for e in range(len(equations))), target.zero())
           for k in range(len(sensors))] for i in range(rank)]
    M = [[sum((AJ[i][k] * B[k][j] for k in range(len(sensors))), target.zero())
          for j in range(rank)] for i in range(rank)]
    # one scale per row: det(D M) = det(D) det(M) for a diagonal D; scaling each entry by its
    # own denominator would not be a multiple of det(M) (a zero-length edge then escaped N)
    det = _determinant([_row_to_z(row, target) for row in M], target)
    if det.is_zero():
        return target.zctx.gen(target.index[NONDEG]) - 1
    return target.zctx.gen(target.index[NONDEG]) * det - 1


def _row_to_z(row, ring) -> list:
    """A row of rational polynomials times the common denominator of all its coefficients."""
    den = math.lcm(1, *(c.q for poly in row for c in poly.coeffs()))
    return [ring.zctx.from_dict({m: int((c * den).p) for m, c in poly.terms()}) for poly in row]


# up to this size the determinant is expanded by minors (n 2^(n-1) products, no division);
# Bareiss's exact divisions of polynomials with 1,000-bit coefficients took 2.4-3.9 s for the
# 6 x 6 matrices of wrench models, the expansion 0.16-0.18 s
EXPANSION_SIZE = 7


def _determinant(M, ring):
    """Determinant of a square matrix of integer polynomials, by minors or by Bareiss."""
    n = len(M)
    if n <= EXPANSION_SIZE:
        return _expanded(M, ring)
    a = [list(r) for r in M]
    prev = ring.zctx.from_dict({(0,) * ring.nvars: 1})
    sign = 1
    for k in range(n - 1):
        if a[k][k].is_zero():
            swap = next((r for r in range(k + 1, n) if not a[r][k].is_zero()), None)
            if swap is None:
                return ring.zctx.from_dict({})
            a[k], a[swap] = a[swap], a[k]
            sign = -sign
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                a[i][j] = (a[i][j] * a[k][k] - a[i][k] * a[k][j]) // prev
        prev = a[k][k]
    return a[n - 1][n - 1] * sign


def _expanded(M, ring):
    """Laplace expansion along the columns, each minor of the leading columns computed once."""
    n = len(M)
    minors = {(r,): M[r][0] for r in range(n)}  # rows -> minor of the first len(rows) columns
    for k in range(1, n):
        wider = {}
        for rows in combinations(range(n), k + 1):
            total = ring.zctx.from_dict({})
            for pos, r in enumerate(rows):
                minor = minors[rows[:pos] + rows[pos + 1:]]
                if minor.is_zero() or M[r][k].is_zero():
                    continue
                total = total - M[r][k] * minor if (k - pos) % 2 else total + M[r][k] * minor
            wider[rows] = total
        minors = wider
    return minors[tuple(range(n))]


def monomial_text(ring: Ring, exps) -> str:
    """A monomial of ``ring`` from its exponents: ``x^2*y`` (``1`` for the constant).

    >>> monomial_text(Ring(["x", "y"]), (2, 1))
    'x^2*y'
    """
    names = [f"{n}^{e}" if e > 1 else n for n, e in zip(ring.names, exps) if e]
    return "*".join(names) or "1"


def free_directions(polys, U: Ring, p_hat) -> list[dict[str, str]]:
    """Basis of the tangent space of the solution set at ``p_hat`` (kernel of the Jacobian).

    Each direction is scaled to a leading 1 and shown as ``{unknown: coefficient}``; the
    Rabinowitsch variable :data:`NONDEG` is left out.

    >>> U = Ring(["a", "b"])
    >>> free_directions([U.gen("a") - U.gen("b")], U, {"a": 1, "b": 1})
    [{'a': '1', 'b': '1'}]
    """
    if not U.nvars:
        return []
    point = {n: p_hat.get(n, 1) for n in U.names}
    rows = [[value_at(p.derivative(i), U, point) for i in range(U.nvars)] for p in polys]
    rows = [r for r in rows if any(v != 0 for v in r)]
    n = U.nvars
    if not rows:
        kernel = [[flint.fmpq(int(i == j)) for i in range(n)] for j in range(n)]
    else:
        mat, rank = flint.fmpq_mat(len(rows), n, [c for r in rows for c in r]).rref()
        pivots = [next(c for c in range(n) if mat[r, c] != 0) for r in range(rank)]
        free = [c for c in range(n) if c not in pivots]
        kernel = []
        for f in free:
            vec = [flint.fmpq(0)] * n
            vec[f] = flint.fmpq(1)
            for r, pc in enumerate(pivots):
                vec[pc] = -mat[r, f]
            kernel.append(vec)
    out = []
    for vec in kernel:
        vec = [v if U.names[i] != NONDEG else flint.fmpq(0) for i, v in enumerate(vec)]
        if all(v == 0 for v in vec):
            continue
        lead = next(v for v in vec if v != 0)
        out.append({U.names[i]: fraction_text(v / lead) for i, v in enumerate(vec) if v != 0})
    return out


def data_probability(seed) -> str:
    """The data-level verdicts' statement of how likely a wrong answer is."""
    return (f"Random points (seed {seed}, confirmed at seed {seed + 1}) with coordinates from "
            f"about {SAMPLE_SET_SIZE} rationals, and random line directions through s0. A wrong "
            "answer needs the point or a direction on a proper algebraic subset (where the "
            "branch is singular, the span of the jets along a line stops growing early, or a "
            "line misses a function that is non-zero on the branch); by Schwartz-Zippel each "
            f"has probability at most D/{SAMPLE_SET_SIZE} for a subset of degree D.")
