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

The branch itself is :class:`cas_plugin.engine.branch.Branch` (exact series at a rational
point), :class:`cas_plugin.engine.real_branch.RealBranch` (at a real point) or, without a
smooth point, :class:`cas_plugin.engine.contact_ideal.ContactIdeal`; this module chooses
among them (:func:`observe`) and draws the points.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Iterator, Sequence

import flint

from cas_plugin.algebra.polys import PointValue, Ring, cos_name, evaluate, sin_name
from cas_plugin.algebra.sampling import Sampler, solve_affine, unit_sphere
from cas_plugin.engine.branch import Branch, NotSmoothError
from cas_plugin.engine.contact_ideal import ContactIdeal
from cas_plugin.engine.real_branch import RealBranch, real_point
from cas_plugin.engine.taylor import sensor_variables
from cas_plugin.errors import ComputationError

__all__ = ["incidence_point", "joint_points", "observe"]

JOINT_TRIES = 12  # joint points drawn before giving up
JOINT_SEED_OFFSET = 15485863  # the joint points' random stream: seed + this


def observe(ring: Ring, equations: Sequence, constraints: Sequence, params: Sequence[str],
            sensors: Sequence[str], angles: Sequence[str], seed: int, backend="flint"):
    """A generic observation of a model: ``(p_hat, s0 or None, branch or contact ideal)``.

    A smooth rational point gives the :class:`Branch` through it (exact series); a joint
    point is accepted only when its branch has the manifold's generic dimension (a point
    solved on a degenerate configuration, e.g. an edge of length zero, is refused).  With
    no such point, the :class:`ContactIdeal` at a random ``p_hat`` is used when its zero set
    is irreducible over Q, else the :class:`RealBranch` through a real point; where the
    contact ideal is decided modulo primes (``backend``, large rings) its irreducibility test
    needs the exact basis the primes avoid, so the real branch is tried first.  Otherwise
    :class:`NotSmoothError`.

    Parameters
    ----------
    ring : Ring
        The model ring (parameters first).
    equations, constraints : sequence of fmpq_mpoly
        ``F(p, s)`` and ``H(p)``.
    params, sensors, angles : sequence of str
    seed : int
    backend : str or Backend
        Where the contact ideal's emptiness and dimension are decided.

    Returns
    -------
    tuple
        ``(p_hat, s0, branch)``: ``s0`` is None for a contact ideal or a real branch.

    Examples
    --------
    >>> R = Ring(["p", "x", "y"])
    >>> p, x, y = R.gen("p"), R.gen("x"), R.gen("y")
    >>> p_hat, s0, branch = observe(R, [y - p * x], [], ["p"], ["x", "y"], [], seed=0)
    >>> branch.dimension, s0["y"] == p_hat["p"] * s0["x"]
    (1, True)
    """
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
        generic = ContactIdeal(S, [evaluate(f, ring, p_hat, S) for f in equations], seed,
                               backend)
    except NotSmoothError:
        # empty at a random p: the contact itself constrains the parameters (a face on the
        # floor and a face on a wall need the held faces' angle to match the corner's), so
        # only joint points of the incidence variety are generic
        generic = None
    for joint_p, joint_s in joint_points(ring, equations, constraints, params, sensors, angles,
                                         seed):
        try:
            branch = branch_at(joint_p, joint_s)
        except NotSmoothError:
            continue
        expected = generic.dimension if generic is not None else ContactIdeal(
            S, [evaluate(f, ring, joint_p, S) for f in equations], seed, backend).dimension
        if branch.dimension == expected:
            return joint_p, joint_s, branch
    if generic is None:
        raise NotSmoothError(
            "the contact manifold is empty at a random p (the contact constrains the parameters "
            "themselves) and no smooth joint point of parameters and sensors was found")
    # the irreducibility test and normal forms need the contact ideal's exact basis, which
    # the primes avoid (a force-torque state's took minutes over Q): there a real point first
    exact_first = not generic.ideal.modular
    if exact_first and generic.irreducible():
        return p_hat, None, generic
    # the branch through a real point is one component, whether or not the zero set splits
    G = [evaluate(f, ring, p_hat, S) for f in equations]
    point = real_point(S, G, sensors, angles, seed)
    if point is not None:
        branch = RealBranch(S, G, sensors, angles, point, seed)
        # a branch of lower dimension lies on a smaller component (at a point of one of
        # the generic dimension the free directions are at least that many): the zero set
        # splits, so the contact ideal is not the branch either
        if branch.dimension != generic.dimension:
            raise NotSmoothError("the real point found is not a smooth point of the manifold")
        return p_hat, None, branch
    if not exact_first and generic.irreducible():
        return p_hat, None, generic
    raise NotSmoothError(
        "no smooth rational point of the contact manifold was found, its zero set splits "
        "over Q into several components (e.g. flipped branches), which must not be mixed, "
        "and no real point was found to expand at")


# -- points of the incidence variety --------------------------------------------------------

def incidence_point(ring: Ring, equations: Sequence, constraints: Sequence,
                    params: Sequence[str], sensors: Sequence[str], angles: Sequence[str],
                    seed: int, tries: int = JOINT_TRIES) -> tuple[dict, dict] | None:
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
    return next(joint_points(ring, equations, constraints, params, sensors, angles, seed,
                             tries), None)


def joint_points(ring: Ring, equations: Sequence, constraints: Sequence, params: Sequence[str],
                 sensors: Sequence[str], angles: Sequence[str], seed: int,
                 tries: int = JOINT_TRIES) -> Iterator[tuple[dict, dict]]:
    """Random rational points ``(p, s)`` of the incidence variety, drawn jointly.

    The variables the equations are jointly affine in are solved for, the remaining
    relations on circles (see the module text); a variable solved to 0 (a degenerate
    configuration, e.g. an edge of length zero) is moved among the others for the next
    draws, unless the equations force it to that value (:func:`_forced_constants`, e.g. a
    force sensor that is 0 on the whole manifold).  Yields up to ``tries`` points, from the
    stream of ``seed + JOINT_SEED_OFFSET``.

    Parameters
    ----------
    ring, equations, constraints, params, sensors, angles, seed
        As for :func:`observe`.
    tries : int
        Draws before giving up.

    Yields
    ------
    tuple of dict
        ``(values of the parameters, values of the other ring variables)``.

    Examples
    --------
    >>> R = Ring(["p", "x"])
    >>> p, x = R.gen("p"), R.gen("x")
    >>> point, sensor = next(joint_points(R, [x - p], [], ["p"], ["x"], [], seed=0))
    >>> point["p"] == sensor["x"]
    True
    """
    rng = Sampler(seed + JOINT_SEED_OFFSET)
    exclude: set = set()
    eliminated: dict = {}
    for _ in range(tries):
        try:
            found = _joint_point(ring, equations, constraints, params, sensors, angles, rng,
                                 frozenset(exclude), eliminated)
        except _Degenerate as exc:
            exclude |= set(exc.names)
            continue
        if found is not None:
            yield ({p: found[p] for p in params},
                   {k: v for k, v in found.items() if k not in params})


def _circle_pairs(ring, constraints, angles):
    pairs = [(cos_name(a), sin_name(a)) for a in angles]
    for h in constraints:
        sphere = unit_sphere(ring, h)
        if sphere and len(sphere) == 2:
            pairs.append(tuple(sphere))
    return pairs


def _joint_point(ring, equations, constraints, params, sensors, angles, rng, exclude=frozenset(),
                 eliminated=None):
    """One joint draw; ``eliminated`` caches :func:`_elimination` per ``exclude`` (the same
    fraction-free elimination for every draw: 26 of a force-torque pair's 35 s of draws)."""
    if eliminated is None:
        eliminated = {}
    if exclude not in eliminated:
        eliminated[exclude] = _elimination(ring, equations, constraints, params, angles,
                                           exclude)
    return _draw(ring, equations, constraints, rng, *eliminated[exclude])


def _elimination(ring, equations, constraints, params, angles, exclude):
    """What every joint draw shares: circle pairs, other constraints, the affine variables,
    their pivots and the residual relations after the fraction-free elimination."""
    names = list(params) + [v for v in ring.names if v not in params]
    pairs = _circle_pairs(ring, constraints, angles)
    circle_vars = {v for pair in pairs for v in pair}
    other_constraints = [h for h in constraints if not (unit_sphere(ring, h) and
                                                        len(unit_sphere(ring, h)) == 2)]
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
    return pairs, other_constraints, affine, col_pivots, residual


def _draw(ring, equations, constraints, rng, pairs, other_constraints, affine, col_pivots,
          residual):
    """Random values through an :func:`_elimination`: the point, or None."""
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
    # solved to 0 through the random choices: a factor of an equation (an edge of length 0),
    # a degenerate point, and the caller retries with it among the other variables; solved to
    # 0 because the equations allow no other value (f_x = 0 of a floor contact), it is a
    # coordinate of every point, and drawing it at random instead would miss every point
    degenerate = [a for a in zero if a not in _forced_constants(ring, equations, zero)]
    if degenerate:
        raise _Degenerate(degenerate)
    return values


def _forced_constants(ring, equations, names) -> set[str]:
    """The variables among ``names`` that the equations force to a constant.

    ``v`` is forced when a combination of the equations with rational coefficients is
    ``c v + d`` with ``c != 0``: then ``v = -d/c`` at every point of the incidence variety,
    whatever the other coordinates are (a sensor that is identically 0 on the contact
    manifold, e.g. the tangential force ``f_x`` of a frictionless floor contact).  That is
    the case exactly when the column of ``v`` in the equations' coefficient matrix is not in
    the span of the columns of the other non-constant monomials (the combination must cancel
    all of them but not ``v``).  A value forced only through a factor (``v g = 0``) is not
    detected: there ``g = 0`` is the generic choice and ``v = 0`` the degenerate one.

    Parameters
    ----------
    ring : Ring
    equations : sequence of fmpq_mpoly
        Polynomials of ``ring`` (kept reduced modulo the circle relations, so that equal
        functions have equal coefficients).
    names : sequence of str
        The variables to test.

    Returns
    -------
    set of str

    Examples
    --------
    >>> R = Ring(["x", "y", "z"])
    >>> x, y, z = R.gen("x"), R.gen("y"), R.gen("z")
    >>> sorted(_forced_constants(R, [x + y * z - 2, y * z], ["x", "y", "z"]))  # x = 2, y z = 0
    ['x']
    """
    if not names:
        return set()
    terms = [e.to_dict() for e in equations]
    constant = (0,) * ring.nvars
    monoms = sorted({m for t in terms for m in t} - {constant})

    def rank(columns) -> int:
        if not columns:
            return 0
        entries = [t.get(m, flint.fmpq(0)) for t in terms for m in columns]
        return flint.fmpq_mat(len(terms), len(columns), entries).rank()

    forced = set()
    for name in names:
        unit = tuple(int(j == ring.index[name]) for j in range(ring.nvars))
        others = [m for m in monoms if m != unit]
        if unit in monoms and rank(others + [unit]) > rank(others):
            forced.add(name)
    return forced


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
        solved = solve_affine(ring, g, var, trial)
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
