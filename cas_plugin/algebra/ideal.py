"""Properties of polynomial ideals read from a degrevlex Gröbner basis.

Dimension and maximal independent sets come from the leading monomials; for a
zero-dimensional ideal the quotient ring is finite-dimensional and the number
of distinct complex solutions is the number of distinct eigenvalues of the
multiplication matrix of a random (separating) linear form, whose real
eigenvalues count the real solutions (Stickelberger).

With the ``modular`` backend the decisions -- unit ideal, leading monomials (so dimension,
independent sets, multiplicity), distinct solutions and values, membership -- come from
bases modulo random primes (:mod:`cas_plugin.algebra.modular`); what needs exact numbers
(normal forms, real solutions, multiplication matrices, families) still uses the rational
basis, computed only when asked for.
"""

from __future__ import annotations

import os
import random
import selectors
import signal
from functools import cached_property
from typing import Sequence

import flint

from cas_plugin.algebra.backends import Backend, FlintBackend, get_backend, to_monic_fmpq
from cas_plugin.algebra.polys import Ring, to_fmpz_primitive
from cas_plugin.algebra.unit_server import decide_unit
from cas_plugin.errors import BudgetExceededError

__all__ = ["Ideal", "count_real_roots", "radical_contains", "same_variety", "unit_within"]


class Ideal:
    """An ideal of a :class:`Ring` given by generators, with its Gröbner basis.

    ``primes`` overrides the backend's choice of where the facts are computed: True sends a
    small system to a modular backend's primes too (other backends ignore it), False keeps
    it exact over Q.  ``algorithm`` is Singular's basis algorithm modulo the primes
    (``slimgb``, ``std``, or ``auto`` by the system's shape: see
    :data:`~cas_plugin.algebra.modular.ALGORITHMS`).

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x", "y"])
    >>> x, y = R.gen("x"), R.gen("y")
    >>> I = Ideal(R, [x**2 - 1, y - x])
    >>> I.dimension, I.count_solutions(), I.count_real_solutions()
    (0, 2, 2)
    """

    def __init__(self, ring: Ring, generators: Sequence, backend: Backend | str = "flint",
                 primes: bool | None = None, algorithm: str = "auto"):
        self.ring = ring
        # generators may be rational (ring.ctx) or integer (ring.zctx); the algebra runs on
        # primitive integer polynomials, converted once here
        zctx = ring.zctx
        self.zgenerators = [g if g.context() is zctx else to_fmpz_primitive(g, ring)
                            for g in generators if not g.is_zero()]
        self.backend = get_backend(backend)
        # small systems are decided exactly: there flint over Q is the faster engine, except
        # where a caller asks for primes (time-limited search trials, whose bases over Q
        # cannot be stopped in-process)
        self.modular = (self.backend.uses_primes(ring) if primes is None
                        else primes and getattr(self.backend, "modular", False))
        self.algorithm = algorithm

    @cached_property
    def decision(self):
        """The modular facts (``modular`` backend only): leading monomials, distinct solutions."""
        return self.backend.decide(self.zgenerators, self.ring, algorithm=self.algorithm)

    @property
    def generators(self) -> list:
        return [to_monic_fmpq(g, self.ring) for g in self.zgenerators]

    @cached_property
    def zbasis(self) -> list:
        """The reduced Gröbner basis as primitive integer polynomials."""
        return self.backend.groebner_z(self.zgenerators, self.ring)

    @cached_property
    def basis(self) -> list:
        """The reduced Gröbner basis as monic rational polynomials."""
        return [to_monic_fmpq(g, self.ring) for g in self.zbasis]

    @property
    def is_unit(self) -> bool:
        """True when 1 is in the ideal (the system has no complex solution)."""
        if self.modular:
            return self.decision.unit
        b = self.zbasis
        return len(b) == 1 and b[0].is_constant()

    @cached_property
    def leading_monomials(self) -> list[tuple]:
        if self.modular:
            return list(self.decision.leading_monomials)
        return [g.monoms()[0] for g in self.zbasis]

    @cached_property
    def independent_set(self) -> tuple[int, ...]:
        """A maximal-size set of variable indices free of leading monomials (Krull dimension).

        Among the largest sets, the one of lexicographically latest variables is chosen.
        """
        if self.is_unit:
            return ()
        n = self.ring.nvars
        supports = [frozenset(i for i, e in enumerate(m) if e) for m in self.leading_monomials]
        best: tuple[int, ...] = ()
        order = list(reversed(range(n)))

        def ok(s):
            return not any(sup <= s for sup in supports)

        def extend(chosen, start):
            nonlocal best
            if len(chosen) > len(best):
                best = tuple(sorted(chosen))
            if len(chosen) + (len(order) - start) <= len(best):
                return
            for k in range(start, len(order)):
                cand = chosen | {order[k]}
                if ok(cand):
                    extend(cand, k + 1)

        extend(frozenset(), 0)
        return best

    @property
    def dimension(self) -> int:
        """Krull dimension; -1 for the unit ideal."""
        return -1 if self.is_unit else len(self.independent_set)

    @cached_property
    def standard_monomials(self) -> list[tuple]:
        """Monomials not divisible by a leading monomial (zero-dimensional ideals only)."""
        if self.dimension != 0:
            raise ValueError("standard monomials are finite only for zero-dimensional ideals")
        lms = self.leading_monomials
        n = self.ring.nvars
        out, frontier, seen = [], [(0,) * n], {(0,) * n}
        while frontier:
            m = frontier.pop()
            if any(all(a >= b for a, b in zip(m, lm)) for lm in lms):
                continue
            out.append(m)
            for i in range(n):
                nxt = m[:i] + (m[i] + 1,) + m[i + 1:]
                if nxt not in seen:
                    seen.add(nxt)
                    frontier.append(nxt)
        out.sort()
        return out

    def normal_form(self, poly):
        """The exact remainder of ``poly`` modulo the Gröbner basis."""
        basis = self.basis
        lms = self.leading_monomials
        ctx = self.ring.ctx
        rem = {}
        f = poly
        while not f.is_zero():
            monom = f.monoms()[0]
            coeff = f.leading_coefficient()
            for g, lm in zip(basis, lms):
                if all(a >= b for a, b in zip(monom, lm)):
                    shift = tuple(a - b for a, b in zip(monom, lm))
                    f = f - ctx.term(coeff=coeff, exp_vec=shift) * g
                    break
            else:
                rem[monom] = coeff
                f = f - ctx.term(coeff=coeff, exp_vec=monom)
        return ctx.from_dict(rem)

    def contains(self, poly) -> bool:
        """Ideal membership."""
        return self.normal_form(poly).is_zero()

    def contains_z(self, zpoly) -> bool:
        """Ideal membership of an integer polynomial (pseudo-division, no rationals)."""
        if self.is_unit:
            return True
        if self.modular:
            return self.contains_all_z([zpoly])
        vec = flint.fmpz_mpoly_vec(self.zbasis, self.ring.zctx)
        return zpoly.reduction_primitive_part(vec).is_zero()

    def contains_all_z(self, zpolys, timeout: float | None = None) -> bool:
        """Whether every integer polynomial of ``zpolys`` lies in the ideal (one modular call)."""
        if self.modular:
            probed = self.__dict__.get("_probed")
            if probed is not None and probed[0] is zpolys:
                return probed[1]
            if "decision" in self.__dict__ and self.decision.unit:
                return True
            # one script per prime: the basis facts and the membership together
            decision = self.backend.decide(self.zgenerators, self.ring, probes=list(zpolys),
                                           timeout=timeout, algorithm=self.algorithm)
            self.__dict__.setdefault("decision", decision)
            self._probed = (zpolys, decision.unit or decision.outside == 0)
            return self._probed[1]
        return all(self.contains_z(z) for z in zpolys)

    def multiplication_matrix(self, poly) -> flint.fmpq_mat:
        """Matrix of multiplication by ``poly`` on the quotient basis (columns = images)."""
        basis = self.standard_monomials
        pos = {m: i for i, m in enumerate(basis)}
        d = len(basis)
        entries = [[flint.fmpq(0)] * d for _ in range(d)]
        ctx = self.ring.ctx
        for j, m in enumerate(basis):
            img = self.normal_form(poly * ctx.term(coeff=flint.fmpq(1), exp_vec=m))
            for monom, coeff in img.terms():
                entries[pos[monom]][j] = coeff
        return flint.fmpq_mat(d, d, [e for row in entries for e in row])

    def value_polynomial(self, poly) -> flint.fmpq_poly:
        """Squarefree polynomial whose roots are the values of ``poly`` on the solutions."""
        if self.dimension != 0:
            raise ValueError("values are finite only for zero-dimensional ideals")
        charpoly = self.multiplication_matrix(poly).charpoly()
        return _squarefree(charpoly)

    def count_distinct_values(self, poly) -> int:
        """Distinct complex values of ``poly`` on the solutions (zero-dimensional ideals)."""
        if self.modular:
            if self.dimension != 0:
                raise ValueError("values are finite only for zero-dimensional ideals")
            return self.backend.count_values(self.zgenerators, self.ring,
                                             to_fmpz_primitive(poly, self.ring))
        return self.count_values(poly)[0]

    def count_values(self, poly) -> tuple[int, int]:
        """(distinct complex values, distinct real values) of ``poly`` on the solutions."""
        sq = self.value_polynomial(poly)
        return sq.degree(), count_real_roots(sq)

    def _separating_form(self, rng: random.Random):
        form = self.ring.zero()
        for name in self.ring.names:
            form = form + flint.fmpq(rng.randint(1, 10**6)) * self.ring.gen(name)
        return form

    def count_solutions(self, seed: int = 0) -> int:
        """Number of distinct complex solutions (zero-dimensional ideals)."""
        if self.modular:
            if self.dimension != 0:
                raise ValueError("solutions are finite only for zero-dimensional ideals")
            if self.decision.distinct is None:  # decided as a trial, which counts nothing
                del self.__dict__["decision"]
            return self.decision.distinct
        return self._counts(seed)[0]

    def count_real_solutions(self, seed: int = 0) -> int:
        """Number of distinct real solutions (zero-dimensional ideals)."""
        return self._counts(seed)[1]

    def _counts(self, seed):
        key = ("_counts", seed)
        cache = self.__dict__.setdefault("_count_cache", {})
        if key not in cache:
            rng = random.Random(seed)
            # a random form separates the points with high probability; take the best of two
            best = max(self.count_values(self._separating_form(rng)) for _ in range(2))
            cache[key] = best
        return cache[key]

    @property
    def multiplicity(self) -> int:
        """Dimension of the quotient ring (solutions counted with multiplicity)."""
        return len(self.standard_monomials)

    def with_generators(self, extra: Sequence) -> "Ideal":
        """The ideal generated by this one's basis and ``extra``."""
        known = self.zgenerators if self.modular else self.zbasis
        return Ideal(self.ring, list(known) + list(extra), self.backend)


def _squarefree(p: flint.fmpq_poly) -> flint.fmpq_poly:
    g = p.gcd(p.derivative())
    if g.degree() > 0:
        q, r = divmod(p, g)
        return q
    return p


def count_real_roots(p: flint.fmpq_poly) -> int:
    """Number of distinct real roots of a rational polynomial (Sturm's theorem).

    >>> count_real_roots(flint.fmpq_poly([-2, 0, 1]))
    2
    """
    p = _squarefree(p)
    if p.degree() <= 0:
        return 0
    seq = [p, p.derivative()]
    while seq[-1].degree() > 0:
        r = -(seq[-2] % seq[-1])
        if r.is_zero():
            break
        seq.append(r)

    def changes(signs):
        signs = [s for s in signs if s != 0]
        return sum(1 for a, b in zip(signs, signs[1:]) if a != b)

    def sign(c):
        return (c > 0) - (c < 0)

    at_pos = [sign(q.leading_coefficient()) for q in seq]
    at_neg = [sign(q.leading_coefficient()) * (-1) ** q.degree() for q in seq]
    return changes(at_neg) - changes(at_pos)


def radical_contains(ideal: Ideal, poly) -> bool:
    """Whether ``poly`` vanishes on every complex solution of ``ideal`` (Rabinowitsch trick)."""
    from cas_plugin.algebra.polys import embed

    ring = ideal.ring
    t = "_rabinowitsch"
    big = Ring(ring.names + (t,))
    # embed works on rational polynomials; the modular path needs no exact basis
    source = ideal.generators if ideal.modular else ideal.basis
    gens = [embed(g, ring, big) for g in source]
    gens.append(big.one() - big.gen(t) * embed(poly, ring, big))
    return Ideal(big, gens, ideal.backend).is_unit


def same_variety(sub: Ideal, full: Ideal, seed: int = 0,
                 seconds: float | None = None) -> bool | None:
    """For ``sub`` contained in ``full``: whether both have the same complex solution set.

    With the modular backend and ``seconds``, a basis of ``sub`` not found within ``seconds``
    (per prime) leaves the answer undecided: None.
    """
    if sub.modular and not full.is_unit:
        try:  # fetch the facts and the containment at once
            sub.contains_all_z(full.zgenerators, timeout=seconds)
        except BudgetExceededError:
            return None
    if sub.is_unit or full.is_unit:
        return sub.is_unit == full.is_unit
    if sub.dimension != full.dimension:
        return False
    if sub.dimension == 0:
        return sub.count_solutions(seed) == full.count_solutions(seed)
    # containing the generators of ``full`` is containing ``full``
    if sub.contains_all_z(full.zgenerators):
        return True
    return all(radical_contains(sub, g) for g in full.generators)


def unit_within(ideal: Ideal, seconds: float | None) -> bool | None:
    """``ideal.is_unit`` if decided within ``seconds``, else None (undecided).

    Trial systems of certificate and prefix searches are optional evidence: a consistent one
    with many unknowns can need a Gröbner basis no backend finishes in minutes, and a C call
    cannot be interrupted in-process.  So the basis is computed in another process that is
    killed at the deadline: the lean :mod:`~cas_plugin.algebra.unit_server` for flint's bases
    (about 0.2 ms per trial), else a forked child of this process (7-13 ms; POSIX only,
    elsewhere in-process).
    """
    if seconds is None or not hasattr(os, "fork"):
        return ideal.is_unit
    if ideal.modular:  # Singular runs in its own process: its deadline needs no fork
        # a trial asks only whether 1 is in the ideal: no solution count (on a consistent
        # zero-dimensional trial that is a second basis, see Ideal.count_solutions)
        if "decision" not in ideal.__dict__:
            try:
                ideal.__dict__["decision"] = ideal.backend.decide(
                    ideal.zgenerators, ideal.ring, timeout=seconds, algorithm=ideal.algorithm,
                    count=False)
            except BudgetExceededError:
                return None
        return ideal.is_unit
    if isinstance(getattr(ideal.backend, "exact", ideal.backend), FlintBackend):
        try:  # no fork of this process per trial
            return decide_unit(ideal.zgenerators, seconds)
        except ArithmeticError:  # its basis failed: compute here so the error surfaces
            return ideal.is_unit
        except OSError:  # no server: fork this process
            pass
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: compute, report one byte, leave without cleanup handlers
        os.close(read)
        # the kernel ends the child shortly after the deadline even if this parent was killed
        # meanwhile (an orphaned basis could otherwise run for hours)
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.setitimer(signal.ITIMER_REAL, seconds + 1.0)
        try:
            answer = b"1" if ideal.is_unit else b"0"
        except BaseException:
            answer = b"e"
        os.write(write, answer)
        os._exit(0)
    os.close(write)
    try:
        with selectors.DefaultSelector() as waiting:  # no FD_SETSIZE limit, unlike select()
            waiting.register(read, selectors.EVENT_READ)
            answer = os.read(read, 1) if waiting.select(seconds) else b""
    finally:
        os.close(read)
        if not answer:
            os.kill(pid, 9)
        os.waitpid(pid, 0)
    if answer == b"e":  # the child failed: compute here so the error surfaces normally
        return ideal.is_unit
    return {b"1": True, b"0": False}.get(answer)
