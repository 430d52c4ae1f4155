"""Certificates: the shortest prefix and the smallest subset of a system that decide it.

Every test of the engine solves a polynomial system built in graded order (coefficient
rows, or data-level rows, with the constraints ``H``).  Its evidence is the shortest
prefix that already decides the verdict (the paper's ``nu``) and a smallest subset that
does (the certificate).  Identifiability asks for the same solution set
(:func:`shortest_prefix`, :func:`minimal_subset`); distinguishability for a contradiction,
``1`` in the ideal (:func:`shortest_contradiction`, :func:`smallest_contradiction`), whose
trials are decided by a :class:`UnitTest` under time limits.
"""

from __future__ import annotations

import random
import time
from itertools import combinations

from cas_plugin.algebra.backends import EXACT_TRIAL_SECONDS, get_backend, unlucky_primes
from cas_plugin.algebra.complex_points import certify, numeric_points
from cas_plugin.algebra.ideal import Ideal, same_variety, unit_within
from cas_plugin.algebra.polys import Ring, Substitution

__all__ = ["CONTRADICTION_TRIES", "DELETION_BUDGET", "ENDLESS_SECONDS", "EXHAUSTIVE_LIMIT",
           "EXHAUSTIVE_SECONDS", "LONG_TRIAL_SECONDS", "LOOK_STARTS", "MINIMUM_SECONDS",
           "MODULAR_TRIALS_BUDGET", "MODULAR_TRIAL_SECONDS", "POINT_STARTS", "QUICK_SECONDS",
           "SLICE_SECONDS", "TRIAL_FORK_UNKNOWNS", "TRIAL_SECONDS", "UnitTest",
           "certificate_notes", "minimal_subset", "shortest_contradiction", "shortest_prefix",
           "smallest_contradiction", "trial_budget", "trial_seconds", "unbounded_on_modular",
           "unlucky_notes"]

EXHAUSTIVE_LIMIT = 600  # subsets tried when searching a minimum certificate of a solution set
EXHAUSTIVE_SECONDS = 5.0  # and the time they may take (a 12-unknown data-level search: 99 s)
CONTRADICTION_TRIES = 200  # Gröbner bases tried when searching a smallest contradiction
# trial systems (prefixes, certificate candidates) with more unknowns than this run under
# TRIAL_SECONDS each: a consistent one can need a Gröbner basis that takes hours
TRIAL_FORK_UNKNOWNS = 10
MODULAR_TRIAL_SECONDS = 1.0  # per trial and prime on the modular path (see trial_seconds)
MODULAR_TRIALS_BUDGET = 4.0  # all trials of one direction's prefix search, modular path
# and of its deletion filter: every equation of a minimal certificate costs a trial proved
# consistent, a point and a slice of 0.2-1.5 s in 22 unknowns.  A crossing-edge pair's
# 14-equation certificate took 6-8 s alone; with two rows at once (library build --jobs 2)
# four such pairs ran out of 12 s and kept an undecided equation ("may not be minimal")
DELETION_BUDGET = 20.0
# and after it the search for a minimum below the minimal certificate: the minimal one is
# the evidence, the minimum a refinement worth a second, not the budget
MINIMUM_SECONDS = 1.0
# or, where it cannot end within its limits (more smaller subsets than bases it may try),
# the time it looks among the smallest ones (see smallest_contradiction)
ENDLESS_SECONDS = 0.25
TRIAL_SECONDS = 1.0
LONG_TRIAL_SECONDS = 5.0  # a deletion still undecided after whole trials (smallest_contradiction)
QUICK_SECONDS = 0.15  # the first, short basis of a time-limited trial
POINT_STARTS = 8  # Gauss-Newton starts looking for a point of a consistent trial system
LOOK_STARTS = 2  # real-angle starts of the first look, before any basis (see UnitTest)
SLICE_SECONDS = 0.3  # the basis of one slice through such a point


def unlucky_notes(backend: str, since: int) -> list[str]:
    """Notes naming the primes a third prime outvoted since mark ``since`` (modular backend)."""
    return [f"the random prime {p} gave a different answer than two others (an unlucky prime, "
            "outvoted)" for p in unlucky_primes(backend, since)]


def certificate_notes(is_unit: "UnitTest", minimum: bool, minimal: bool, stopped: str) -> list[str]:
    """What a certificate search could not claim, for the result's notes (none for a minimum).

    ``stopped`` says where the search for a smaller certificate stops (its limits), and
    ``is_unit.endless`` why it could not end within them.
    """
    if minimum:
        return []
    if not minimal:
        return [f"{is_unit.kept} trial systems (consistent ones are the hard Gröbner "
                f"bases) were undecided within {is_unit.seconds or TRIAL_SECONDS:g} s each: their "
                "equations were kept, so the certificate may not be minimal"]
    if is_unit.endless:
        return ["the certificate is minimal (no equation can be dropped) but not proved the "
                f"smallest: a search for a smaller one could not end within its limits "
                f"({stopped}), as {is_unit.endless}"]
    return ["the certificate is minimal (no equation can be dropped) but not proved the "
            f"smallest: the search for a smaller one stopped ({stopped})"]


def trial_seconds(backend, ring) -> float | None:
    """The time limit of one search trial: :data:`MODULAR_TRIAL_SECONDS` on the modular path.

    Modulo a prime a trial's basis can be stopped (Singular runs in its own process), so a
    search never waits on one underdetermined subset; over Q trials run to the end.
    """
    return MODULAR_TRIAL_SECONDS if get_backend(backend).uses_primes(ring) else None


def unbounded_on_modular(backend, seconds: float | None) -> bool:
    """Whether trials without a time limit (``seconds`` None: small rings, exact over Q) run
    on a modular backend, whose primes can bound them instead.

    >>> unbounded_on_modular("flint", None), unbounded_on_modular("flint", 1.0)
    (False, False)
    """
    return seconds is None and getattr(get_backend(backend), "modular", False)


def trial_budget(backend, ring, total: float = MODULAR_TRIALS_BUDGET) -> float | None:
    """Seconds all trials of one search may take: ``total`` modulo primes, else no limit.

    The consistent trials of a uniform-strength system of 16 or more unknowns are
    positive-dimensional bases that take minutes even modulo a prime; each is undecided at
    :func:`trial_seconds` unless a point proves it, and without a total a search of 20
    equations could spend 20 s learning only that it cannot claim a minimum.
    """
    return total if trial_seconds(backend, ring) is not None else None


def shortest_prefix(ring, eqs, hs, full: Ideal, backend, seed) -> tuple[int, int]:
    """Fewest leading ``eqs`` that, with all of ``hs``, have the solution set of ``full``.

    Returns ``(n, undecided)``: ``n`` is the shortest prefix unless ``undecided`` trials (past
    :func:`trial_seconds`) were counted as too short, and then an upper bound.

    Parameters
    ----------
    ring : Ring
    eqs, hs : sequence of fmpz_mpoly
        The graded equations and the constraints (always kept).
    full : Ideal
        The whole system.
    backend : str
    seed : int
        Seed of the random comparison of solution sets.

    Returns
    -------
    tuple of int

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x", "y"])
    >>> x, y = R.gen("x"), R.gen("y")
    >>> eqs = [x - 1, y - 2, x + y - 3]
    >>> shortest_prefix(R, eqs, [], Ideal(R, eqs), "flint", 0)
    (2, 0)
    """
    seconds = trial_seconds(backend, ring)
    # Krull: fewer than n - dim generators cannot cut out a set of dimension dim
    lo, hi = min(len(eqs), max(0, ring.nvars - full.dimension - len(hs))), len(eqs)
    undecided = 0
    while lo < hi:
        mid = (lo + hi) // 2
        same = same_variety(Ideal(ring, eqs[:mid] + hs, backend), full, seed, seconds)
        undecided += same is None
        if same:
            hi = mid
        else:
            lo = mid + 1
    return lo, undecided


def minimal_subset(ring, polys, labels, good, backend, min_size=1,
                   limit: int = EXHAUSTIVE_LIMIT,
                   seconds: float | None = EXHAUSTIVE_SECONDS,
                   primes: bool | None = None) -> tuple[list[str], bool]:
    """A smallest subset with property ``good`` (exhaustive when small), else an irredundant one.

    Parameters
    ----------
    ring : Ring
    polys : sequence of polynomials
        The whole set has the property.
    labels : sequence of str
        One per polynomial.
    good : callable
        ``good(Ideal) -> bool``, monotone in the subset.
    backend : str
    min_size : int
        No subset below this size can be good (Krull: fewer than ``n - dim`` equations
        cannot cut out a set of dimension ``dim``).
    limit : int
        Subsets tried by the exhaustive search.
    seconds : float, optional
        Time of the exhaustive search (default :data:`EXHAUSTIVE_SECONDS`): past it, or past
        ``limit``, the irredundant subset is returned without the minimum claim.
    primes : bool, optional
        Where the trial ideals' facts are computed (:class:`Ideal`'s ``primes``).

    Returns
    -------
    labels : list of str
        The subset found.
    minimum : bool
        Whether no smaller subset has the property.

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x"])
    >>> x = R.gen("x")
    >>> minimal_subset(R, [x**2 - 1, x - 1, x**2 - x], ["a", "b", "c"],
    ...                lambda J: not J.is_unit and J.dimension == 0 and J.count_solutions() == 1,
    ...                "flint")
    (['b'], True)
    """
    keep = list(range(len(polys)))
    undecided = False  # ``good`` may answer None (a trial past its time limit): not good
    for i in reversed(range(len(polys))):
        trial = [k for k in keep if k != i]
        answer = good(Ideal(ring, [polys[k] for k in trial], backend, primes))
        undecided |= answer is None
        if answer:
            keep = trial
    greedy = keep
    tried = 0
    deadline = None if seconds is None else time.monotonic() + seconds
    for size in range(min_size, len(greedy)):
        for combo in combinations(range(len(polys)), size):
            tried += 1
            if tried > limit or (deadline is not None and time.monotonic() > deadline):
                return [labels[k] for k in greedy], False
            answer = good(Ideal(ring, [polys[k] for k in combo], backend, primes))
            undecided |= answer is None
            if answer:
                return [labels[k] for k in combo], not undecided
    return [labels[k] for k in greedy], not undecided


class UnitTest:
    """Decide ``1 in ideal`` for subsets of one system: True, False or None (undecided).

    With a ``slice_`` ``(substitution, small ring)`` (at the uniform strength the source
    parameters are unknowns, and substituting the generic point for them is a slice) a
    consistent sliced system proves the full one consistent (its solutions extend).  Sliced
    systems have far fewer unknowns, which is what keeps the prefix and certificate searches,
    whose consistent trials are the expensive Gröbner bases, cheap.  A unit answer always
    comes from the full system; with more than ``fork_unknowns`` unknowns it gets
    :data:`TRIAL_SECONDS` and may come back undecided.  A ``budget`` (seconds) is shared by
    all trials: once spent, every further trial is undecided.

    Parameters
    ----------
    ring : Ring
    backend : str
    slice_ : tuple, optional
    fork_unknowns : int
    budget : float, optional

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x"])
    >>> x = R.gen("x")
    >>> is_unit = UnitTest(R, "flint")
    >>> is_unit([x - 1, x - 2]), is_unit([x - 1]), is_unit.undecided
    (True, False, 0)
    """

    def __init__(self, ring, backend, slice_=None, *, fork_unknowns: int = TRIAL_FORK_UNKNOWNS,
                 budget: float | None = None, seed: int = 0):
        self.ring, self.backend, self.slice, self.seed = ring, backend, slice_, seed
        # modulo primes Singular's deadline stops a trial; over Q a forked child does
        self.seconds = trial_seconds(backend, ring)
        if self.seconds is None and ring.nvars > fork_unknowns:
            self.seconds = TRIAL_SECONDS
        # a modular backend's small systems are exact over Q, where a few consistent trials
        # of wrench minors took minutes: each gets EXACT_TRIAL_SECONDS, then the primes
        self.capped = unbounded_on_modular(backend, self.seconds)
        self.deadline = None if budget is None else time.monotonic() + budget
        self.undecided = 0
        self.kept = 0  # equations the last certificate search kept, their deletion undecided
        self.endless = ""  # why the last minimum search could not end (see there)
        self.trials = 0
        self.proved_numerically = 0  # consistent trials proved by a point (see _has_point)
        self._short_undecided: set[tuple] = set()  # trials whose short basis was undecided
        self._slices: dict[int, tuple] = {}  # see _sliced

    def __call__(self, polys, quick: bool = False, look: bool | None = None,
                 limit: float | None = None) -> bool | None:
        """True (contradictory), False (consistent) or None; ``quick``: the short basis only.

        A time-limited trial gets a first look for a point from real angles (``look``; by
        default unless ``quick``), the short basis, then a point search, then the full basis;
        a ``quick`` one stops after the short basis (the bisection of a prefix search, the
        first pass of a deletion filter).  ``limit`` replaces its time limit (seconds).
        """
        seconds = self.seconds if self.seconds is None or limit is None else limit
        if self.deadline is not None:
            left = self.deadline - time.monotonic()
            if left <= 0:
                self.undecided += 1
                return None
            if seconds is not None:
                seconds = min(seconds, max(left, 0.05))
        if self.slice is not None:
            sub, small = self.slice
            sliced = []
            for z in polys:
                p = self._sliced(z, sub)
                if p.is_constant() and not p.is_zero():
                    sliced = None  # a nonzero constant: the slice says nothing
                    break
                sliced.append(p)
            # bounded like the trial: a sliced subset of a few equations can still be a
            # positive-dimensional basis of minutes (measured: 204 s for 4 equations)
            if sliced is not None and self._decide(small, sliced, seconds) is False:
                return False
        self.trials += 1
        if seconds is not None:
            # a first look from real angles: a few milliseconds where the system holds
            # rotations, and a consistent trial is proved without a basis.  Whole trials and
            # the deletion filter's quick pass look; a prefix bisection does not (its
            # undecided short prefixes need slices of many unknowns, undecided in turn).
            # Only a search that has met a short basis left undecided looks: where short
            # bases decide every trial (most pairs) a look costs more than it saves
            looks = (not quick if look is None else look) and self._short_undecided
            if looks and self._has_point(polys, min(QUICK_SECONDS, seconds), LOOK_STARTS,
                                         real_only=True):
                self.proved_numerically += 1
                return False
            # most trials are decided by a quick basis (contradictory ones nearly always);
            # a consistent one that is not may still have a point proving it.  A deletion
            # filter's second pass repeats trials its quick first pass left undecided (the
            # same polynomial objects): their short basis is not computed again
            key = tuple(map(id, polys))
            if quick or key not in self._short_undecided:
                answer = unit_within(Ideal(self.ring, polys, self.backend),
                                     min(QUICK_SECONDS, seconds))
                if answer is None:
                    self._short_undecided.add(key)
                if answer is not None or quick:
                    self.undecided += answer is None
                    return answer
            if self._has_point(polys, seconds / 2):
                self.proved_numerically += 1
                return False
        answer = self._decide(self.ring, polys, seconds)
        self.undecided += answer is None
        return answer

    def _decide(self, ring, polys, seconds) -> bool | None:
        """``1 in (polys)`` within ``seconds``; capped: over Q within a limit, else the primes."""
        if not self.capped or seconds is not None:
            return unit_within(Ideal(ring, polys, self.backend), seconds)
        answer = unit_within(Ideal(ring, polys, self.backend), EXACT_TRIAL_SECONDS)
        if answer is None:
            answer = unit_within(Ideal(ring, polys, self.backend, primes=True),
                                 MODULAR_TRIAL_SECONDS)
        return answer

    def renew(self, budget: float | None) -> None:
        """Give the next search its own ``budget`` (seconds; None: no total).

        A certificate search after a prefix search: what the prefix search spent is not
        taken from the certificate, whose minimality is the claim a result makes.
        """
        self.deadline = None if budget is None else time.monotonic() + budget

    def _rational(self, z):
        """An integer polynomial of the ring as a rational one (what substitutions take)."""
        return self.ring.ctx.from_dict(dict(zip(z.monoms(), z.coeffs())))

    def _sliced(self, z, sub):
        """``sub`` of ``z`` as a rational polynomial, once per polynomial of the searches.

        Their trials are subsets of one system: a deletion filter slices each equation
        hundreds of times.  The cache holds ``z`` itself, so its ``id`` is not reused.
        """
        hit = self._slices.get(id(z))
        if hit is None or hit[0] is not z:
            hit = self._slices[id(z)] = (z, sub(self._rational(z)))
        return hit[1]

    def _has_point(self, polys, seconds, starts: int = POINT_STARTS,
                   real_only: bool = False) -> bool:
        """Whether a zero of ``polys`` is proved without their (possibly hours-long) basis.

        Gauss-Newton steps propose a complex zero (:func:`numeric_points`).  Where the
        equations are independent there, Krawczyk's test proves a solution in a box
        (:func:`certify`, exact over Q).  Where they are dependent (several contacts), the
        unknowns outside the Jacobian's maximal minor are fixed at random integers: near a
        smooth point the zero set is a graph over them, so a generic fibre is nonempty, and
        the sliced system -- finitely many solutions, a quick basis, decided like any trial
        (modulo the primes on the modular path) -- has a solution exactly when that fibre
        does; a solution of it is one of ``polys``.  A contradictory or unlucky slice proves
        nothing and the full basis decides.  ``starts`` and ``real_only`` go to
        :func:`numeric_points` (the first look of a whole trial: two real-angle starts).
        """
        if sum(not p.is_zero() for p in polys) > self.ring.nvars:
            return False  # overdetermined: seldom independent, and contradictory ones are quick
        deadline = time.monotonic() + seconds
        seed = (self.seed * 7919 + self.trials) * 2 + real_only  # the look: its own starts
        for start, point in enumerate(numeric_points(self.ring, polys, seed, starts, real_only)):
            if point.rank == point.equations:
                if certify(self.ring, polys, point) is not None:
                    return True
            elif self._slice_consistent(polys, point, seed + start, deadline):
                return True
            if time.monotonic() > deadline:
                break
        return False

    def _slice_consistent(self, polys, point, seed, deadline) -> bool:
        """Whether ``polys`` with the unknowns ``point`` leaves bound fixed at random integers
        have a solution (decided by their basis before ``deadline``)."""
        rng = random.Random(seed)
        names = self.ring.names
        free = Ring.get([names[j] for j in point.free])
        sub = Substitution(self.ring, {names[j]: rng.choice((-3, -2, -1, 1, 2, 3, 4, 5))
                                       for j in range(len(names)) if j not in point.free}, free)
        sliced = [sub(self._rational(z)) for z in polys]
        if any(p.is_constant() and not p.is_zero() for p in sliced):
            return False
        seconds = min(SLICE_SECONDS, deadline - time.monotonic())
        return seconds > 0 and unit_within(Ideal(free, sliced, self.backend), seconds) is False


def shortest_contradiction(is_unit, base, eqs, lo: int = 0) -> tuple[int, int]:
    """Fewest leading equations that, with ``base``, are contradictory (``lo`` known short).

    Returns ``(n, consistent)``: ``base + eqs[:n]`` is contradictory (the caller knows the
    whole system is) and ``base + eqs[:consistent]`` is proved consistent; ``n`` is the
    shortest prefix exactly when ``consistent == n - 1`` (or ``n == 0``).  An undecided
    trial counts as consistent for the search, not for the proof.

    The bisection tries short bases only (``is_unit(..., quick=True)``).  Its undecided trials
    are the short prefixes, consistent with solution sets of high dimension, whose bases are
    the slowest; a whole trial (point proof, full basis) is spent only on the prefix just
    short of the one found, which is what proves it the shortest.  Should that prefix be
    contradictory after all, the bisection goes on below it.

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x"])
    >>> x = R.gen("x")
    >>> shortest_contradiction(UnitTest(R, "flint"), [x - 1], [x**2 - 1, x - 2, x - 3])
    (2, 1)
    """
    hi, consistent = len(eqs), lo - 1
    while True:
        while lo < hi:
            mid = (lo + hi) // 2
            answer = is_unit(base + eqs[:mid], quick=True)
            if answer:
                hi = mid
            else:
                if answer is False:
                    consistent = max(consistent, mid)
                lo = mid + 1
        if hi == 0 or consistent >= hi - 1:
            return hi, consistent
        answer = is_unit(base + eqs[:hi - 1])
        if answer is None:
            return hi, consistent  # an upper bound, as the caller's note says
        if answer is False:
            return hi, hi - 1
        hi, lo = hi - 1, consistent + 1


def smallest_contradiction(is_unit, polys, labels, *, try_limit: int = CONTRADICTION_TRIES,
                           visit_limit: int | None = None, connected_only: bool = True,
                           seconds: float | None = None, consistent=(),
                           endless_seconds: float | None = None) -> tuple[list[str], bool, bool]:
    """A contradictory subset of ``polys`` (all of them are), whether it is a minimum, and minimal.

    A deletion filter gives an irredundant subset; an exhaustive search over smaller
    subsets then proves it a minimum or finds one.  The search skips, without a basis,
    subsets of a set known consistent and, with ``connected_only``, subsets whose
    polynomials fall into several variable-disjoint groups (one group would be a smaller
    contradiction, found earlier).  It stops before a basis beyond ``try_limit`` or a subset
    beyond ``visit_limit`` (tried or skipped: data-level systems have many rows, one per
    observable function and equation).  With ``endless_seconds`` its candidates are counted
    first: when they go past those limits it cannot end (``is_unit.endless`` says why), and
    it tries the first, the smallest subsets, for ``endless_seconds`` only: a smaller
    contradiction among them is still a minimum, but no time proves one.  The deletion filter
    first tries short bases only (``is_unit(polys, quick=True)``); a deletion left undecided
    is tried again with a whole trial, from the smaller set the other deletions leave, as
    long as that set shrinks, and then with long trials (:data:`LONG_TRIAL_SECONDS`); one
    still undecided keeps its equation and forgoes both claims (their number is
    ``is_unit.kept``).  A subset whose deletions were all decided is minimal (no
    equation can be dropped) even when the search for a smaller one stops.

    Parameters
    ----------
    is_unit : UnitTest
    polys : sequence of fmpz_mpoly
    labels : sequence of str
    try_limit : int
        Default :data:`CONTRADICTION_TRIES`.
    visit_limit : int, optional
    connected_only : bool
    seconds : float, optional
        Time the search below the minimal subset may take (the deletion filter has none).
    endless_seconds : float, optional
        Its time when it cannot end (default ``seconds``).  Measured on 51 catalogue pairs,
        one of 66 coefficient-level searches that could not end found a smaller
        certificate, after 0.08 s; the others spent 48 s (:data:`ENDLESS_SECONDS`).
    consistent : iterable of sets of int, optional
        Index sets already proved consistent (a prefix search's): no trial within one.

    Returns
    -------
    tuple
        ``(labels of the subset, whether it is a minimum, whether it is minimal)``.

    Examples
    --------
    >>> from cas_plugin.algebra.polys import Ring
    >>> R = Ring(["x", "y"])
    >>> x, y = R.gen("x"), R.gen("y")
    >>> smallest_contradiction(UnitTest(R, "flint"), [x - 1, y, x - 2, y - 1],
    ...                        ["a", "b", "c", "d"])
    (['a', 'c'], True, True)
    """
    consistent = [frozenset(c) for c in consistent]
    keep = _deletion_filter(is_unit, polys, consistent)
    is_unit.endless = ""
    if len(keep) == 1:  # nothing smaller can be contradictory
        return [labels[k] for k in keep], True, True
    if is_unit.kept:
        return [labels[k] for k in keep], False, False
    supports = [frozenset(i for i, e in enumerate(p.degrees()) if e) for p in polys]
    start = time.monotonic()
    deadline = None if seconds is None else start + seconds
    stop: list[str] = []
    candidates = _candidates(len(polys), len(keep), consistent, supports, connected_only,
                             (try_limit, visit_limit), deadline, stop)
    if endless_seconds is not None:  # counted first: a search that cannot end is shorter
        candidates = list(candidates)
        if stop:
            is_unit.endless = f"{stop[0]}; the smallest were tried for {endless_seconds:g} s"
            deadline = start + endless_seconds
    for combo in candidates:
        if deadline is not None and time.monotonic() > deadline:
            return [labels[k] for k in keep], False, True
        answer = is_unit([polys[k] for k in combo])
        if answer:
            return [labels[k] for k in combo], True, True
        if answer is None:
            return [labels[k] for k in keep], False, True
    return [labels[k] for k in keep], not stop, True


def _deletion_filter(is_unit, polys, consistent: list) -> list[int]:
    """The indices of an irredundant contradictory subset of ``polys`` (see
    :func:`smallest_contradiction`); ``consistent`` gains every set a trial proved consistent.
    """
    keep = list(range(len(polys)))
    # a first pass with short bases only drops what is quickly contradictory; the deletions
    # it leaves undecided get whole trials, tried again as long as the others shrink
    # ``keep``: a consistent trial of 20 equations in 22 unknowns, undecided at 1 s, becomes
    # one of 12 equations, decided in milliseconds.  What whole trials leave undecided gets
    # long ones (LONG_TRIAL_SECONDS, within the search's budget): a consistent 14-equation
    # trial of crossing edges can need a 1-6 s basis where its slices fail
    stages = iter(("whole", "long"))
    pending, stage = list(reversed(range(len(polys)))), "quick"
    while pending:
        before, undecided = len(keep), []
        for i in pending:
            trial = [k for k in keep if k != i]
            chosen = frozenset(trial)
            if any(chosen <= known for known in consistent):
                continue  # within a set proved consistent: ``i`` stays, without a trial
            answer = is_unit([polys[k] for k in trial], quick=stage == "quick", look=True,
                             limit=LONG_TRIAL_SECONDS if stage == "long" else None)
            if answer:
                keep = trial
            elif answer is False:
                consistent.append(chosen)
            else:
                undecided.append(i)
        is_unit.kept = len(undecided)
        if stage == "quick" or len(keep) == before:  # a stage is repeated while keep shrinks
            stage = next(stages, None)
        pending = undecided if stage else []
    return keep


def _candidates(n, below, consistent, supports, connected_only, limits, deadline, stop: list):
    """The subsets of ``range(n)`` smaller than ``below`` that a minimum search must try, by
    size; at the ``limits`` ``(try_limit, visit_limit)`` or ``deadline`` they end, and
    ``stop`` gets the reason.

    Subsets within a set of ``consistent`` (or, with ``connected_only``, not connected
    through shared variables) need no trial.  A tried subset never prunes a later one: those
    are as large or larger.
    """
    (try_limit, visit_limit), found, visited = limits, 0, 0
    for size in range(1, below):
        for combo in combinations(range(n), size):
            visited += 1
            if visit_limit is not None and visited > visit_limit:
                stop.append(f"more than {visit_limit} smaller subsets would be visited")
                return
            if deadline is not None and visited % 256 == 0 and time.monotonic() > deadline:
                stop.append("counting the smaller subsets took the search's time")
                return
            chosen = frozenset(combo)
            if any(chosen <= known for known in consistent) or (
                    connected_only and not _connected(combo, supports)):
                continue
            if found == try_limit:
                stop.append(f"more than {try_limit} smaller subsets would each need a basis")
                return
            found += 1
            yield combo


def _connected(combo, supports) -> bool:
    """Whether the polynomials ``combo`` form one group under sharing a variable."""
    reached = set(supports[combo[0]])
    pending = list(combo[1:])
    grew = True
    while pending and grew:
        grew = False
        for k in list(pending):
            if supports[k] & reached:
                reached |= supports[k]
                pending.remove(k)
                grew = True
    return not pending
