"""The contact manifold as an ideal: normal forms, and irreducibility over Q.

Used when the manifold has no smooth rational point to expand at: the observable space
is then read from normal forms modulo the contact ideal (see :class:`ContactIdeal`).
"""

from __future__ import annotations

from typing import Sequence

import flint

from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.polys import Ring, evaluate
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.branch import NotSmoothError, ObservableSpace, rref_rows

__all__ = ["ContactIdeal"]


class ContactIdeal:
    """The contact manifold as an ideal, when it has no smooth rational point to expand at.

    ``W`` is then read from normal forms: ``sum_j c_j m_j`` vanishes on the zero set of
    ``I = (G(s), cos^2 + sin^2 - 1)`` iff it lies in ``I`` (the ideal is checked to be the ideal
    of one irreducible component over Q, so the zero set *is* the branch: see
    :meth:`irreducible`), i.e. iff ``sum_j c_j NF(m_j) = 0``; the rows of the matrix of the
    normal forms span ``W``.  A component is the whole zero set only when the zero set does
    not split over Q; a split one (flipped branches) is refused, since mixing branches would
    report too few free directions.  With a modular ``backend`` (large rings) emptiness and
    dimension are decided modulo its primes.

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

    def __init__(self, ring: Ring, equations: Sequence, seed: int = 0, backend="flint"):
        self.ring = ring
        trig = [ring.gen(ring.names[c]) ** 2 + ring.gen(ring.names[s]) ** 2 - ring.one()
                for c, s in ring.trig]
        # emptiness and dimension modulo the primes where the backend goes there (with std,
        # the faster on these ideals: see ALGORITHMS); irreducibility and normal forms need
        # the exact basis
        self.ideal = Ideal(ring, [e for e in equations if not e.is_zero()] + trig, backend,
                           algorithm="std")
        self.seed = seed
        if self.ideal.is_unit:
            raise NotSmoothError("the contact manifold is empty (even over the complex numbers)")
        # each trig pair is one coordinate: its relation is in the ideal
        self.dimension = self.ideal.dimension

    def fresh(self) -> "ContactIdeal":
        """Itself: its normal forms draw nothing at random (see :meth:`Branch.fresh`)."""
        return self

    def irreducible(self) -> bool:
        """Whether the zero set is one component over Q (with high probability).

        The variables of a maximal independent set are given random rational values: the
        fibre is finite, and by Hilbert's irreducibility theorem it stays irreducible over Q
        for almost every value when the variety is, so its points form one Galois orbit: the
        minimal polynomial of a random linear form on them (squarefree part) is irreducible.
        Two components over Q give two factors.
        """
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

    def observable_space(self, monomials: Sequence[tuple]) -> ObservableSpace:
        """The span of the rows of the monomials' normal forms (see the class text)."""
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
        basis = rref_rows(rows) if rows else []
        return ObservableSpace(basis, 0, len(basis), 0, [])
