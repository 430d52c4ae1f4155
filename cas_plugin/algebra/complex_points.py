"""Proofs that a polynomial system is consistent: a certified complex solution.

A Gröbner basis decides consistency either way, but for a consistent system of many unknowns
the basis can take hours even modulo a prime, while a contradictory one is usually quick.  A
consistent system whose equations are independent somewhere on its zero set (a complete
intersection there, as most trial systems of certificate searches are) has a cheap proof
instead: Gauss-Newton steps from a random complex start reach a point of the zero set; with
the Jacobian of full row rank ``m`` there, ``n - m`` unknowns are fixed at nearby Gaussian
rationals and the Krawczyk operator of the remaining square system, evaluated in ball
arithmetic (flint's ``acb``), maps a small box into its interior -- which proves that the box
holds a solution (Krawczyk 1969; Moore 1977; Rump's verification methods).  The proof is
rigorous: floating point only proposes the point; the exact integer polynomials are evaluated
in balls.  When no proof is found the caller's Gröbner basis decides as before.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Sequence

import flint

__all__ = ["ConsistencyProof", "NumericPoint", "certify", "numeric_points", "prove_consistent"]

_PREC = 128  # bits of the ball arithmetic of the Krawczyk test
_NEWTON_STEPS = 60
_STARTS = 3  # random starts of prove_consistent
# evaluations of the system a real-angle start may take: in a first look, and otherwise.  On
# two slow catalogue pairs the 198 starts that converged took 5-97 (90% at most 26-51); the
# 183 that failed up to 714, 90% of them more than 17-25
_LOOK_EVALUATIONS = 40
_ANGLE_EVALUATIONS = 120


@dataclass(frozen=True)
class ConsistencyProof:
    """A box that holds a complex solution, with how it was proved.

    ``fixed`` are the unknowns fixed at Gaussian rationals (``(re, im)`` as fractions with a
    power-of-two denominator); ``centre`` and ``radius`` give the box of the others, in
    which the Krawczyk operator of the square system was proved contracting.
    """

    fixed: dict
    centre: dict
    radius: float

    def __repr__(self):
        return (f"<ConsistencyProof: {len(self.centre)} unknowns in a box of radius "
                f"{self.radius:.1e}, {len(self.fixed)} fixed>")


@dataclass(frozen=True)
class NumericPoint:
    """A floating-point complex zero of a system and the unknowns its equations determine.

    ``free`` are the unknowns of a well-conditioned maximal minor of the Jacobian there
    (``rank`` of them, by pivoted Gram-Schmidt on its columns): near the point the zero set
    is a graph over the others, so fixing those at generic values keeps it nonempty when the
    point is smooth on its component.
    """

    values: tuple
    free: tuple
    rank: int
    equations: int
    # the floating-point system it was found with, for :func:`certify` (not part of the point)
    system: object = field(default=None, repr=False, compare=False)


def numeric_points(ring, polys: Sequence, seed: int = 0, starts: int = _STARTS,
                   real_only: bool = False):
    """Numerical complex zeros of ``polys`` by Gauss-Newton steps from random starts.

    Yields a :class:`NumericPoint` for each of ``starts`` random starts that converges (none
    for a contradictory system, and none proves anything by itself).  Where the system holds
    rotations (``c^2 + s^2 - 1``), two of three starts are real angles (:func:`_angle_newton`);
    with ``real_only`` all are, and a system without rotations gets none (a cheap first look).

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x", "y"])
    >>> x, y = R.gen("x"), R.gen("y")
    >>> pt = next(numeric_points(R, [x**2 + y**2 - 1, (x**2 + y**2 - 1) * x]))
    >>> pt.rank, pt.equations, len(pt.free)
    (1, 2, 1)
    """
    import numpy as np

    terms = [_terms(p) for p in polys if not p.is_zero()]
    if not terms or any(len(c) == 1 and not E.any() for E, c in terms):
        return  # nothing to solve, or a nonzero constant
    circles = _circles(terms)
    if real_only and not circles:
        return  # before the Jacobian's arrays are built: most looks end here
    system = _Numeric(terms, ring.nvars)
    rng = np.random.default_rng(seed)
    for start in range(starts):
        if circles and (real_only or start % 3 != 2):
            x = _angle_newton(system, circles, rng.uniform(0, 2 * np.pi, len(circles)),
                              rng.normal(size=ring.nvars - 2 * len(circles)),
                              _LOOK_EVALUATIONS if real_only else _ANGLE_EVALUATIONS)
        else:
            x = _newton(system, rng.normal(size=ring.nvars) + 1j * rng.normal(size=ring.nvars))
        if x is not None:
            free = _pivot_columns(system(x)[1])
            yield NumericPoint(tuple(complex(v) for v in x), tuple(free), len(free), len(terms),
                               system)


def prove_consistent(ring, polys: Sequence, seed: int = 0) -> ConsistencyProof | None:
    """A proof that ``polys`` have a common complex zero, or None when none was found.

    None says nothing: the system may be contradictory, or consistent only where its
    equations are dependent (then :func:`numeric_points` still tells which unknowns to fix).

    Parameters
    ----------
    ring : Ring
    polys : sequence of fmpz_mpoly or fmpq_mpoly
    seed : int
        Seed of the random complex starts.

    Returns
    -------
    ConsistencyProof or None

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x", "y", "z"])
    >>> x, y, z = R.gen("x"), R.gen("y"), R.gen("z")
    >>> proof = prove_consistent(R, [x**2 + y**2 - 1, x*y*z - 3])
    >>> len(proof.fixed), len(proof.centre)
    (1, 2)
    >>> prove_consistent(R, [x - 1, x - 2]) is None
    True
    """
    for point in numeric_points(ring, polys, seed):
        if point.rank == point.equations:
            proof = certify(ring, polys, point)
            if proof is not None:
                return proof
    return None


def _terms(poly):
    """Exponent matrix and float coefficients of ``poly``, scaled to a largest coefficient 1."""
    import numpy as np

    exps, coeffs = [], []
    for e, c in poly.terms():
        exps.append(e)
        coeffs.append(Fraction(int(c.numer()), int(c.denom())) if hasattr(c, "denom")
                      else Fraction(int(c)))
    top = max(abs(c) for c in coeffs)
    return np.array(exps, dtype=np.int64), np.array([float(c / top) for c in coeffs])


class _Numeric:
    """The system and its Jacobian as stacked monomial arrays, evaluated in one NumPy pass."""

    def __init__(self, terms, n):
        import numpy as np

        self.m, self.n = len(terms), n
        self.E = np.vstack([E for E, _ in terms])
        self.c = np.concatenate([c for _, c in terms])
        self.row = np.concatenate([np.full(len(c), i) for i, (_, c) in enumerate(terms)])
        # d/dx_j of each term: coefficient times exponent, exponent of x_j lowered by one
        dE, dc, cell = [], [], []
        for j in range(n):
            has = self.E[:, j] > 0
            E = self.E[has].copy()
            dc.append(self.c[has] * E[:, j])
            E[:, j] -= 1
            dE.append(E)
            cell.append(self.row[has] * n + j)
        self.dE, self.dc, self.cell = np.vstack(dE), np.concatenate(dc), np.concatenate(cell)

    def __call__(self, x):
        import numpy as np

        mono = (x[None, :] ** self.E).prod(axis=1) * self.c
        f = np.zeros(self.m, dtype=complex)
        np.add.at(f, self.row, mono)
        dmono = (x[None, :] ** self.dE).prod(axis=1) * self.dc
        J = np.zeros(self.m * self.n, dtype=complex)
        np.add.at(J, self.cell, dmono)
        return f, J.reshape(self.m, self.n)


def _newton(system, x):
    """Damped minimum-norm Gauss-Newton steps from ``x``: a point of the zero set, or None.

    Each step is halved until the residual falls (Armijo).  Full steps from a random start
    overshoot on the high-degree systems of several contacts: on ten hard trial systems of
    22-28 unknowns, 16 starts converged 3-16 times with damping and 0-13 times without.
    """
    return _descend(lambda y: (*system(y), y), x)


def _angle_newton(system, circles, angles, rest, evaluations: int | None = None):
    """:func:`_newton` over real angles ``(c, s) = (cos t, sin t)`` of the ``circles``.

    A rotation's cosine and sine satisfy ``c^2 + s^2 = 1``; over C that curve has asymptotes
    ``c = +-i s``, and Gauss-Newton from complex starts slides out along them: on six
    consistent 14-equation trial systems of crossing edges (rotations only, solution sets of
    dimension 1-2) none of 24 complex starts converged on five of them (coordinates of 50 to
    1,100, the residual stalled), 6 of 24 on the sixth.  Real angles cannot leave the
    circles, and a system with real solutions (geometry often has them) converged there from
    21-34 of 40 starts in about 5 ms each (a failed start about 7 ms, a failed complex one
    40 ms).  The other unknowns, ``rest``, stay real too.  A start is given up after
    ``evaluations`` of the system: on larger systems (face-face prefixes) a failed start took
    up to 714 of 0.4 ms each.
    """
    import numpy as np

    cos, sin = (np.array(side) for side in zip(*circles))
    others = np.setdiff1d(np.arange(system.n), np.concatenate([cos, sin]))
    k = len(circles)

    def evaluate(u):
        x = np.zeros(system.n, dtype=complex)
        x[cos], x[sin], x[others] = np.cos(u[:k]), np.sin(u[:k]), u[k:]
        f, J = system(x)
        # d/dt of (cos t, sin t) is (-sin t, cos t): the chain rule on the two columns
        Ju = np.hstack([J[:, sin] * x[cos] - J[:, cos] * x[sin], J[:, others]])
        return f.real, Ju.real, x

    return _descend(evaluate, np.concatenate([angles, rest]), evaluations)


def _descend(evaluate, u, evaluations: int | None = None):
    """Damped minimum-norm Gauss-Newton in the coordinates ``u``; the point ``x`` or None.

    ``evaluate(u)`` gives the residual, its Jacobian in ``u`` and the point ``x`` they are at;
    past ``evaluations`` of it (halved steps included) the start is given up.
    """
    import numpy as np

    f, J, x = evaluate(u)
    norm, spent = np.linalg.norm(f), 1
    for _ in range(_NEWTON_STEPS):
        if not np.isfinite(norm):
            return None
        if np.abs(f).max() < 1e-13 * max(1.0, np.abs(x).max()):
            return x
        du = np.linalg.lstsq(J, f, rcond=None)[0]
        t = 1.0
        while True:
            if evaluations is not None and spent >= evaluations:
                return None
            v = u - t * du
            g, K, y = evaluate(v)
            spent += 1
            now = np.linalg.norm(g)
            if np.isfinite(now) and now < (1 - t / 4) * norm:
                break
            t /= 2
            if t < 1e-4:
                return None  # no descent: a local minimum of the residual, not a zero
        u, f, J, x, norm = v, g, K, y, now
    return None


def _circles(terms) -> list[tuple[int, int]]:
    """Disjoint pairs ``(c, s)`` of unknowns whose ``c^2 + s^2 - 1`` is in the system.

    Read from the equations, not from :attr:`Ring.trig`: only an equation of the system
    makes the circle a constraint that real angles may assume (and trial rings have none).
    """
    circles, used = [], set()
    for E, c in terms:
        # _terms lists the monomials in degrevlex order: two squares, then the constant
        if len(c) != 3 or (E.sum(axis=1) != [2, 2, 0]).any() or (E[:2].max(axis=1) != 2).any():
            continue
        pair = tuple(int(e.argmax()) for e in E[:2])
        if c[0] == c[1] == -c[2] and pair[0] != pair[1] and not used & set(pair):
            circles.append(pair)
            used |= set(pair)
    return circles


def certify(ring, polys, point: NumericPoint) -> ConsistencyProof | None:
    """Krawczyk's test near ``point`` (equations independent there), the others fixed.

    ``point`` comes from :func:`numeric_points` of the same ``polys``.
    """
    import numpy as np

    system = point.system  # the same polynomials' system, built by numeric_points
    if system is None:
        system = _Numeric([_terms(p) for p in polys if not p.is_zero()], ring.nvars)
    x = np.array(point.values)
    chosen = list(point.free)
    grid = 2.0 ** 40
    fixed = {j: complex(round(x[j].real * grid) / grid, round(x[j].imag * grid) / grid)
             for j in range(ring.nvars) if j not in chosen}
    # Newton on the square system with the fixed unknowns at their rounded values
    y = x.copy()
    for j, v in fixed.items():
        y[j] = v
    for _ in range(8):
        f, Jy = system(y)
        try:
            y[chosen] = y[chosen] - np.linalg.solve(Jy[:, chosen], f)
        except np.linalg.LinAlgError:
            return None
    return _krawczyk(ring, polys, chosen, fixed, y)


def _pivot_columns(J):
    """Columns of ``J`` (m x n) spanning its column space well, by pivoted Gram-Schmidt."""
    import numpy as np

    m, n = J.shape
    A = J / np.maximum(np.abs(J).max(axis=1, keepdims=True), 1e-300)
    cols = [A[:, j].copy() for j in range(n)]
    chosen = []
    top = max(np.linalg.norm(c) for c in cols)
    for _ in range(min(m, n)):
        j = max((k for k in range(n) if k not in chosen), key=lambda k: np.linalg.norm(cols[k]))
        norm = np.linalg.norm(cols[j])
        if norm < 1e-8 * top:
            break  # the rank: the remaining columns are in the span
        q = cols[j] / norm
        chosen.append(j)
        for k in range(n):
            if k not in chosen:
                cols[k] = cols[k] - q * (np.vdot(q, cols[k]))
    return sorted(chosen)


def _acb(z: complex):
    return flint.acb(flint.arb(z.real), flint.arb(z.imag))


def _krawczyk(ring, polys, chosen, fixed, y) -> ConsistencyProof | None:
    """Whether the Krawczyk operator maps a box around ``y[chosen]`` into its interior."""
    old = flint.ctx.prec
    flint.ctx.prec = _PREC
    try:
        names = ring.names
        polys = [p for p in polys if not p.is_zero()]
        derivs = [[p.derivative(names[j]) for j in chosen] for p in polys]
        centre = [_acb(complex(y[j])) for j in chosen]
        base = {j: _acb(v) for j, v in fixed.items()}
        g = [_eval_acb(p, {**base, **dict(zip(chosen, centre))}) for p in polys]
        m = len(chosen)
        radius = None
        for rho in (1e-12, 1e-9, 1e-6):
            r = flint.arb(0, rho)
            box = [c + flint.acb(r, r) for c in centre]
            at_box = {**base, **dict(zip(chosen, box))}
            Jb = flint.acb_mat([[_eval_acb(d, at_box) for d in row] for row in derivs])
            try:
                C = flint.acb_mat([[e.mid() for e in row] for row in Jb.mid().inv().tolist()])
            except (ZeroDivisionError, ValueError):
                return None
            Cg = C * flint.acb_mat([[v] for v in g])
            delta = flint.acb_mat([[flint.acb(r, r)] for _ in range(m)])
            eye = flint.acb_mat([[1 if i == k else 0 for k in range(m)] for i in range(m)])
            K = (eye - C * Jb) * delta - Cg  # K(Y) - centre
            if all(delta[i, 0].contains_interior(K[i, 0]) for i in range(m)):
                radius = rho
                break
        if radius is None:
            return None
        return ConsistencyProof(
            fixed={names[j]: (Fraction(v.real), Fraction(v.imag)) for j, v in fixed.items()},
            centre={names[j]: complex(y[j]) for j in chosen}, radius=radius)
    finally:
        flint.ctx.prec = old


def _eval_acb(poly, values):
    """``poly`` at ball values ``{variable index: acb}`` (exact integer or rational coefficients)."""
    total = flint.acb(0)
    for exps, coeff in poly.terms():
        term = flint.acb(coeff if not hasattr(coeff, "denom") else flint.arb(coeff))
        for j, e in enumerate(exps):
            if e:
                term = term * values[j] ** e
        total += term
    return total
