"""Decisions about integer polynomial systems modulo a large prime, computed by Singular.

Over Q the coefficients of a Gröbner basis grow until systems of 12-16 unknowns stall;
modulo a prime they cannot grow, and the same basis takes a fraction of a second.  For
all but finitely many primes (the *unlucky* ones, which divide one of finitely many
nonzero integers fixed by the system) the reduced basis modulo ``p`` is the reduction of
the rational one, so its leading monomials -- hence unit ideal, dimension, independent
sets, multiplicity -- and the numbers of distinct solutions and of distinct values of a
function are those over Q.  This is what SIAN and StructuralIdentifiability.jl do.  Each
function here computes one such fact for one prime; :class:`~cas_plugin.algebra.backends.ModularBackend`
repeats it with a second random prime and settles a disagreement with a third.

Primes have :data:`PRIME_BITS` bits and are drawn at random from a seed
(:func:`random_primes`); :func:`unlucky_prime_bound` is the probability term they add.
"""

from __future__ import annotations

import random
from collections import OrderedDict
from dataclasses import dataclass
from typing import Sequence

import flint

from cas_plugin.algebra.polys import Ring
from cas_plugin.algebra.singular import format_mod_p, run_all, session

__all__ = [
    "ALGORITHMS",
    "ModularBasis",
    "PRIMES_OF_30_BITS",
    "PRIME_BITS",
    "bases_mod_p",
    "basis_algorithm",
    "basis_mod_p",
    "consistent_choices_mod_p",
    "random_primes",
    "unlucky_prime_bound",
    "values_mod_p",
]

ALGORITHMS = ("auto", "slimgb", "std")
"""Singular's basis algorithms a modular basis may use; ``auto`` (the default) chooses by the
system's shape (:func:`basis_algorithm`). Neither is faster everywhere. ``slimgb`` is on square
and underdetermined search trials: the hard 12-unknown fixture (11 equations) 0.08 s against
0.26 s, a consistent crossing-edge trial (14 in 22) 0.17 against 0.32. ``std`` is on systems of
more equations than unknowns: of the 307 bases over 80 ms that seven of the slowest catalogue
pairs asked, the 120 with more equations went twice as fast with ``std`` 72 times and with
``slimgb`` 3 times (a full 94-equation system in 30 unknowns: 0.17 s against 1.85 s), and at
their own time limits ``slimgb`` left 50 of them undecided, ``std`` 29; on the other 187 the
two were close (32.5 s against ``slimgb``'s 37.9 s in all, 134 and 136 undecided). And ``std``
is on the contact ideals of force-torque states, few generators of degree up to 5 in 15 sensor
unknowns (1.7 s against 11.6 s, 3.0 against 5.3 s, per prime): those ask for it."""


def basis_algorithm(zpolys: Sequence, nvars: int, algorithm: str = "auto") -> str:
    """Singular's algorithm for the basis of ``zpolys`` in ``nvars`` unknowns: ``algorithm``,
    unless ``auto``: ``std`` for more equations than unknowns, else ``slimgb`` (see
    :data:`ALGORITHMS`).

    >>> basis_algorithm([1, 2, 3], 2), basis_algorithm([1, 2], 2), basis_algorithm([1], 2, "std")
    ('std', 'slimgb', 'std')
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown basis algorithm {algorithm!r}; choose one of {ALGORITHMS}")
    if algorithm != "auto":
        return algorithm
    return "std" if len(zpolys) > nvars else "slimgb"


PRIME_BITS = 30
"""Bits of every prime: below 2^31, the largest characteristic Singular accepts."""

PRIMES_OF_30_BITS = 26_648_510
"""pi(2^30) - pi(2^29): how many primes a random 30-bit prime is drawn from."""


def random_primes(seed: int, count: int = 3) -> tuple[int, ...]:
    """``count`` distinct random primes of :data:`PRIME_BITS` bits, reproducible from ``seed``.

    >>> random_primes(0) == random_primes(0), all(2**29 < p < 2**30 for p in random_primes(0))
    (True, True)
    """
    rng = random.Random(f"cas_plugin modular primes {seed}")
    out: list[int] = []
    while len(out) < count:
        n = rng.randrange(2 ** (PRIME_BITS - 1), 2 ** PRIME_BITS) | 1
        while not flint.fmpz(n).is_prime():
            n += 2
        if n < 2 ** PRIME_BITS and n not in out:
            out.append(n)
    return tuple(out)


def unlucky_prime_bound(bits: int = 10**5, primes: int = 2) -> float:
    """Probability that ``primes`` independent random primes are all unlucky.

    A prime is unlucky only if it divides a fixed nonzero integer of the system; one of
    ``bits`` bits has at most ``bits / (PRIME_BITS - 1)`` prime factors of this size.  The
    size is not known in advance; ``bits = 10**5`` (far beyond the coefficient growth of
    any basis here) is the stated assumption.

    >>> unlucky_prime_bound() < 1e-7
    True
    """
    one = bits / (PRIME_BITS - 1) / PRIMES_OF_30_BITS
    return min(1.0, one) ** primes


@dataclass(frozen=True)
class ModularBasis:
    """What the reduced degrevlex basis modulo ``prime`` says.

    ``leading_monomials`` are the minimal leading exponents, largest first; ``distinct``
    the number of distinct solutions over the algebraic closure (zero-dimensional systems
    only, else None).
    """

    prime: int
    leading_monomials: tuple[tuple[int, ...], ...]
    distinct: int | None
    outside: int | None = None  # how many probe polynomials are not in the ideal

    @property
    def unit(self) -> bool:
        return any(not any(m) for m in self.leading_monomials)

    def facts(self):
        """The prime-independent content (what two primes must agree on)."""
        return self.leading_monomials, self.distinct, self.outside


def _names(n: int) -> list[str]:
    return [f"v{i + 1}" for i in range(n)]


# Singular text of the polynomials recently sent: the subset searches send the same
# polynomial objects (one system's equations) hundreds of times, and formatting them was a
# tenth of a verdict's time.  Keyed by identity (flint polynomials are not hashable); the entry
# holds the polynomial, so its id is not reused while the entry lives.
_TEXTS: "OrderedDict[tuple, tuple]" = OrderedDict()
_TEXTS_SIZE = 4096


def _text(zpoly, prime: int, names) -> str:
    key = (id(zpoly), prime, tuple(names))
    hit = _TEXTS.get(key)
    if hit is not None and hit[0] is zpoly:
        try:
            _TEXTS.move_to_end(key)
        except KeyError:  # evicted meanwhile by another thread (a Dask worker's)
            pass
        return hit[1]
    text = format_mod_p(zpoly, prime, names)
    _TEXTS[key] = (zpoly, text)
    if len(_TEXTS) > _TEXTS_SIZE:
        _TEXTS.popitem(last=False)
    return text


def _ideal_text(zpolys, prime, names) -> str:
    texts = [_text(p, prime, names) for p in zpolys]
    return ",\n".join(t for t in texts if t != "0") or "0"


def _order_key(monom):
    # degrevlex, as in the backends: higher degree first, then the smaller last exponent
    return (sum(monom),) + tuple(-e for e in reversed(monom))


def _minimal(monoms) -> tuple[tuple[int, ...], ...]:
    # Singular's simplify(., 32) already dropped the leading monomials divisible by others
    return tuple(sorted(set(monoms), key=_order_key, reverse=True))


# the squarefree parts of the univariate eliminants make a zero-dimensional ideal radical
# (Seidenberg); its vdim is then the number of distinct solutions
_COUNT = """
if (size(g_) > 0) { if (deg(g_[1]) > 0) { if (dim(g_) == 0) {
  ideal u_ = finduni(g_); ideal s_ = g_; poly f_;
  for (k_ = 1; k_ <= size(u_); k_++) { f_ = u_[k_]; s_ = s_, f_ / gcd(f_, diff(f_, var(k_))); }
  print("@D" + string(vdim(slimgb(s_))));
} } }
"""


def basis_mod_p(zpolys: Sequence, ring: Ring, prime: int, *, count: bool = True,
                probes: Sequence = (), timeout: float | None = None,
                algorithm: str = "auto") -> ModularBasis:
    """Leading monomials (and distinct solutions) of the basis of ``zpolys`` modulo ``prime``.

    ``probes`` are polynomials tested for membership in the same script (``outside`` counts
    those not in the ideal): a comparison of two ideals then costs one basis, not two.
    ``algorithm`` is Singular's, ``slimgb`` or ``std``; ``auto`` chooses
    (:func:`basis_algorithm`).

    Examples
    --------
    >>> from cas_plugin.algebra.singular import singular_path
    >>> R = Ring(["x", "y"])
    >>> x, y = R.zctx.gens()
    >>> b = basis_mod_p([x**2 - 1, y - x], R, 1000003) if singular_path() else None
    >>> (b.leading_monomials, b.distinct, b.unit) if b else (((0, 2), (1, 0)), 2, False)
    (((0, 2), (1, 0)), 2, False)
    """
    return bases_mod_p(zpolys, ring, [prime], count=count, probes=probes, timeout=timeout,
                       algorithm=algorithm)[0]


def bases_mod_p(zpolys: Sequence, ring: Ring, primes: Sequence[int], *, count: bool = True,
                probes: Sequence = (), timeout: float | None = None,
                algorithm: str = "auto") -> list[ModularBasis]:
    """:func:`basis_mod_p` modulo each of ``primes``, side by side where two cores are ours
    (:func:`~cas_plugin.algebra.singular.run_all`; each prime has ``timeout`` seconds).

    Examples
    --------
    >>> from cas_plugin.algebra.singular import singular_path
    >>> R = Ring(["x"])
    >>> x, = R.zctx.gens()
    >>> bs = bases_mod_p([x**2 - 1], R, [1000003, 1000033]) if singular_path() else None
    >>> [b.distinct for b in bs] if bs else [2, 2]
    [2, 2]
    """
    algorithm = basis_algorithm(zpolys, ring.nvars, algorithm)
    n = ring.nvars
    if n == 0:
        out = []
        for prime in primes:
            unit = any(int(c) % prime for p in zpolys for c in p.coeffs())
            out.append(ModularBasis(prime, ((),) if unit else (), 1 if not unit else None))
        return out
    names = _names(n)
    scripts = []
    for prime in primes:
        script = (f"ring R_ = {prime}, ({','.join(names)}), dp; option(redSB);\n"
                  f"ideal i_ = {_ideal_text(zpolys, prime, names)};\n"
                  f"ideal g_ = {algorithm}(i_); int k_; ideal m_ = simplify(g_, 34);\n"
                  'for (k_ = 1; k_ <= size(m_); k_++) { print("@L" + string(leadexp(m_[k_]))); }\n')
        if count:
            script += _COUNT
        if probes:
            script += (f"ideal q_ = {_ideal_text(probes, prime, names)};\n"
                       'print("@C" + string(size(reduce(q_, g_))));\n')
        scripts.append(script)
    return [_parsed(out, prime) for out, prime in zip(run_all(scripts, timeout), primes)]


def _parsed(out: str, prime: int) -> ModularBasis:
    lms, distinct, outside = [], None, None
    for line in out.splitlines():
        if line.startswith("@L"):
            lms.append(tuple(int(e) for e in line[2:].split(",")))
        elif line.startswith("@D"):
            distinct = int(line[2:])
        elif line.startswith("@C"):
            outside = int(line[2:])
    return ModularBasis(prime, _minimal(lms), distinct, outside)


def values_mod_p(zpolys: Sequence, ring: Ring, zfunction, prime: int,
                 timeout: float | None = None) -> int:
    """Distinct values of ``zfunction`` on the (finite) solution set modulo ``prime``.

    The degree of the squarefree part of the eliminant of ``t - f``: a function takes as many
    values as its minimal polynomial on the quotient has distinct roots.
    """
    names = _names(ring.nvars) + ["t_"]
    sub = list(zpolys)
    body = format_mod_p(zfunction, prime, names)
    script = (f"ring R_ = {prime}, ({','.join(names)}), dp;\n"
              f"ideal i_ = {_ideal_text(sub, prime, names)}, t_ - ({body});\n"
              f"ideal e_ = eliminate(i_, {'*'.join(names[:-1])});\n"
              "poly u_ = e_[1]; int k_;\n"
              "for (k_ = 2; k_ <= size(e_); k_++) { if (deg(e_[k_]) < deg(u_)) { u_ = e_[k_]; } }\n"
              'print("@V" + string(deg(u_ / gcd(u_, diff(u_, t_)))));\n')
    out = session().run(script, timeout)
    return int(next(ln for ln in out.splitlines() if ln.startswith("@V"))[2:])


# a depth-first search over one candidate polynomial per level: g_[k] is the standard basis of
# the ideal with the choices of levels 1..k-1, extended by each candidate in turn (std(G, f)
# with G a standard basis adds one polynomial, far cheaper than a basis from scratch)
_CHOICES = """
int cn_ = size(cc_); int ccalls_ = 0; int cfound_ = 0; int cd_ = 1; ideal ch_;
list cg_; cg_[1] = std(i_); intvec cat_ = 0:cn_;
if (deg(cg_[1][1]) == 0) { cd_ = 0; }
while (cd_ >= 1) {
  cat_[cd_] = cat_[cd_] + 1;
  if (cat_[cd_] > size(cc_[cd_])) { cat_[cd_] = 0; cd_ = cd_ - 1; continue; }
  if (ccalls_ >= cbudget_) { break; }
  ccalls_ = ccalls_ + 1;
  ch_ = std(cg_[cd_], cc_[cd_][cat_[cd_]]);
  if (deg(ch_[1]) != 0) {
    if (cd_ == cn_) {
      print("@M" + string(cat_)); cfound_ = cfound_ + 1; if (cfound_ >= climit_) { break; }
    }
    else { cg_[cd_ + 1] = ch_; cd_ = cd_ + 1; }
  }
}
print("@N" + string(ccalls_));
kill cn_, ccalls_, cfound_, cd_, cat_, climit_, cbudget_;
"""


def consistent_choices_mod_p(zpolys: Sequence, ring: Ring, prime: int, choices: Sequence[Sequence],
                             *, limit: int, budget: int,
                             timeout: float | None = None) -> tuple[list[tuple[int, ...]], int]:
    """The first ``limit`` ways to add one polynomial of each level of ``choices`` to ``zpolys``
    consistently modulo ``prime``, in depth-first order, within ``budget`` tests.

    A level's candidates are tried in their order, each added to the ideal of the choices
    above it; a consistent one (1 not in the ideal) opens the next level.  The whole search
    is one Singular script: the signed-map searches test thousands of partial maps, and a
    script per test cost a round trip and a basis from scratch each.

    Returns
    -------
    tuple
        ``(choices found, as candidate indices per level; tests made)``.

    Examples
    --------
    >>> from cas_plugin.algebra.singular import singular_path
    >>> R = Ring(["x", "y"])
    >>> x, y = R.zctx.gens()
    >>> choices = [[x - 1, x - 2, x + 1], [y - 1, y + 1]]  # y = x = +-1: two of six choices
    >>> out = (consistent_choices_mod_p([x**2 - 1, y - x], R, 1000003, choices, limit=4, budget=99)
    ...        if singular_path() else ([(0, 0), (2, 1)], 7))
    >>> out
    ([(0, 0), (2, 1)], 7)
    """
    if not choices:
        return [()], 0
    if ring.nvars == 0 or any(not level for level in choices):
        raise ValueError("choices need unknowns and at least one candidate per level")
    names = _names(ring.nvars)
    # every candidate keeps its place (a zero one is the zero polynomial, not dropped)
    levels = "".join(f"cc_[{k + 1}] = list({','.join(_text(p, prime, names) for p in level)});\n"
                     for k, level in enumerate(choices))
    script = (f"ring R_ = {prime}, ({','.join(names)}), dp; option(redSB);\n"
              f"ideal i_ = {_ideal_text(zpolys, prime, names)};\n"
              f"list cc_;\n{levels}int climit_ = {int(limit)}; int cbudget_ = {int(budget)};\n"
              + _CHOICES)
    found, calls = [], 0
    for line in session().run(script, timeout).splitlines():
        if line.startswith("@M"):
            found.append(tuple(int(k) - 1 for k in line[2:].split(",")))
        elif line.startswith("@N"):
            calls = int(line[2:])
    return found, calls
