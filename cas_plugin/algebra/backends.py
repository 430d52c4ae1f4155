"""Gröbner-basis backends behind one small interface.

A backend turns a list of polynomials of a :class:`~cas_plugin.algebra.polys.Ring` into
the reduced Gröbner basis in degrevlex order (monic, sorted by leading
monomial, largest first).  Every higher layer uses only this.

* ``flint`` (default): python-flint's Buchberger over Z, then autoreduction.
* ``sympy``: :func:`sympy.groebner`, the pure-Python fallback.
* ``singular``: the ``Singular`` executable, when it is on PATH.
* ``modular``: decisions (unit ideal, leading monomials, counts, membership) computed by
  Singular modulo two random 30-bit primes (:mod:`cas_plugin.algebra.modular`); an exact
  basis, when one is asked for, still comes from flint over Q.

``auto`` is ``modular`` when Singular is installed and ``flint`` otherwise: measured in
``bench/engine.py``, the modular decisions are as fast as flint on the small systems and
hundreds of times faster on the large ones.
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
from fractions import Fraction
from typing import Sequence

import flint

from cas_plugin.algebra import modular
from cas_plugin.algebra.polys import Ring, to_fmpz_primitive
from cas_plugin.algebra.singular import INSTALL_HINT, killed_with_parent, singular_path
from cas_plugin.errors import BudgetExceededError, ComputationError

__all__ = ["BACKENDS", "Backend", "EXACT_TRIAL_SECONDS", "MODULAR_MIN_UNKNOWNS", "ModularBackend",
           "available_backends", "backend_statement", "get_backend", "resolve_backend_name",
           "singular_path", "unlucky_primes"]


class Backend:
    """Interface: the reduced degrevlex Gröbner basis of integer polynomials.

    ``groebner_z(zpolys, ring)`` takes primitive ``fmpz_mpoly`` of ``ring.zctx`` and returns
    the reduced basis as primitive integer polynomials with positive leading coefficient,
    sorted by leading monomial (largest first); ``[1]`` for the unit ideal.  This is the
    engine's path.  ``groebner(polys, ring)`` is the convenience form: rational or integer
    polynomials in, monic ``fmpq_mpoly`` out.
    """

    name = "abstract"
    modular = False

    def uses_primes(self, ring: Ring) -> bool:
        """Whether the decisions about systems of ``ring`` are computed modulo primes."""
        return False

    def groebner_z(self, zpolys: Sequence, ring: Ring) -> list:
        raise NotImplementedError

    def groebner(self, polys: Sequence, ring: Ring) -> list:
        zpolys = [p if p.context() is ring.zctx else to_fmpz_primitive(p, ring) for p in polys]
        return [to_monic_fmpq(g, ring) for g in self.groebner_z(zpolys, ring)]

    def __repr__(self):
        return f"<backend {self.name}>"


def to_monic_fmpq(z, ring: Ring):
    """An integer polynomial of ``ring.zctx`` as the monic rational polynomial of ``ring.ctx``."""
    p = ring.ctx.from_dict(dict(zip(z.monoms(), z.coeffs())))
    return p / p.leading_coefficient()


def _finish_z(polys, ring: Ring) -> list:
    """Primitive, positive leading coefficient, sorted; a basis with a constant becomes [1]."""
    out = []
    for p in polys:
        if p.is_zero():
            continue
        if p.is_constant():
            return [ring.zctx.from_dict({(0,) * ring.nvars: 1})]
        if p.leading_coefficient() < 0:
            p = -p
        out.append(p)
    # python-flint's terms are in the context's order, so the first monomial leads; a
    # reduced basis has distinct leading monomials; sort largest first
    out.sort(key=lambda q: _order_key(q.monoms()[0]), reverse=True)
    return out


def _finish(polys, ring: Ring) -> list:
    """Rational polynomials (any scaling) to the primitive sorted integer form."""
    return _finish_z([to_fmpz_primitive(p, ring) for p in polys if not p.is_zero()], ring)


def _order_key(monom):
    # degrevlex: higher total degree first; ties broken by the smaller last exponent
    return (sum(monom),) + tuple(-e for e in reversed(monom))


class FlintBackend(Backend):
    name = "flint"

    def groebner_z(self, zpolys, ring):
        gens = [g for g in zpolys if not g.is_zero()]
        if not gens:
            return []
        if any(g.is_constant() for g in gens):
            return [ring.zctx.from_dict({(0,) * ring.nvars: 1})]
        vec = flint.fmpz_mpoly_vec(gens, ring.zctx).buchberger_naive().autoreduction()
        return _finish_z(vec, ring)


class SympyBackend(Backend):
    name = "sympy"

    def groebner_z(self, zpolys, ring):
        import sympy

        gens = [sympy.Symbol(n) for n in ring.names]
        exprs = [ring.to_sympy(ring.ctx.from_dict(dict(zip(p.monoms(), p.coeffs()))))
                 for p in zpolys if not p.is_zero()]
        if not exprs:
            return []
        basis = sympy.groebner(exprs, *gens, order="grevlex", domain="QQ")
        out = []
        for g in basis.polys:
            terms = {m: Fraction(int(c.p), int(c.q)) for m, c in g.terms()}
            out.append(ring.from_terms(terms))
        return _finish(out, ring)


_TERM = re.compile(r"([+-]?)([^+-]+)")


def parse_singular_poly(text: str, ring: Ring, names: Sequence[str]):
    """Parse Singular's ``short=0`` output (e.g. ``2*v1^2*v2-1/3``) into the ring."""
    index = {n: i for i, n in enumerate(names)}
    text = text.replace(" ", "").strip()
    if not text:
        return ring.zero()
    terms: dict[tuple, Fraction] = {}
    for sign, body in _TERM.findall(text):
        coeff = Fraction(1)
        monom = [0] * ring.nvars
        for factor in body.split("*"):
            if "^" in factor:
                var, exp = factor.split("^")
                monom[index[var]] += int(exp)
            elif factor in index:
                monom[index[factor]] += 1
            else:
                coeff *= Fraction(factor)
        if sign == "-":
            coeff = -coeff
        key = tuple(monom)
        terms[key] = terms.get(key, 0) + coeff
    return ring.from_terms(terms)


def format_singular_poly(poly, names: Sequence[str]) -> str:
    parts = []
    for monom, coeff in poly.terms():
        factors = [f"({coeff.p}/{coeff.q})" if coeff.q != 1 else f"({coeff.p})"]
        factors += [f"{names[i]}^{e}" for i, e in enumerate(monom) if e]
        parts.append("*".join(factors))
    return "+".join(parts) or "0"


def run_singular(script: str, timeout: float | None = None) -> str:
    """Run a Singular script (text) and return its standard output."""
    exe = singular_path()
    if exe is None:
        raise ComputationError("Singular is not installed", backend="singular", detail=INSTALL_HINT)
    with tempfile.NamedTemporaryFile("w", suffix=".sing", delete=False) as fh:
        fh.write(script + "\nquit;\n")
        name = fh.name
    try:
        argv, options = killed_with_parent([exe, "-q", "--no-rc", "--no-warn", name])
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, **options)
    except subprocess.TimeoutExpired:
        raise BudgetExceededError(f"Singular exceeded the budget of {timeout} s", budget=timeout,
                                  backend="singular") from None
    finally:
        os.unlink(name)
    if proc.returncode != 0 or "? " in proc.stdout or "error" in proc.stderr.lower():
        raise ComputationError("Singular failed", backend="singular",
                               detail=(proc.stdout + proc.stderr)[-2000:])
    return proc.stdout


class SingularBackend(Backend):
    name = "singular"

    def __init__(self, timeout: float | None = 120.0):
        self.timeout = timeout

    def groebner_z(self, zpolys, ring):
        polys = [ring.ctx.from_dict(dict(zip(p.monoms(), p.coeffs())))
                 for p in zpolys if not p.is_zero()]
        if not polys:
            return []
        names = [f"v{i + 1}" for i in range(ring.nvars)]
        gens = ",\n".join(format_singular_poly(p, names) for p in polys)
        script = (f"option(redSB); short = 0;\nring r = 0, ({','.join(names)}), dp;\n"
                  f"ideal i = {gens};\nideal g = std(i);\n"
                  'int k; for (k = 1; k <= size(g); k++) { print("@" + string(g[k])); }')
        out = run_singular(script, self.timeout)
        lines = [ln[1:] for ln in out.splitlines() if ln.startswith("@")]
        return _finish([parse_singular_poly(ln, ring, names) for ln in lines], ring)


def _facts(answer):
    """What two primes must agree on: a basis's prime-free facts, or a plain answer."""
    return answer.facts() if isinstance(answer, modular.ModularBasis) else answer


EXACT_TRIAL_SECONDS = 1.0
"""How long a search trial below :data:`MODULAR_MIN_UNKNOWNS` may take over Q on the modular
backend before it goes to the primes: nearly all finish in milliseconds, a few consistent
trials of force-torque states took minutes (engine/certificates.py, ``UnitTest``)."""

MODULAR_MIN_UNKNOWNS = 12
"""Fewest unknowns for which the modular backend goes to the primes.

Measured on the paper and catalogue models (identify with all evidence, one run each):
flint alone 18.9 s; primes from 6 unknowns 24.5 s, from 8 21.6 s, from 10 20.2 s, from 12
19.3 s -- below 12 unknowns the exact bases are small and a Singular round trip per prime
costs more than flint's whole basis, above it the primes win by far (bench/engine.py).
"""


class ModularBackend(Backend):
    """Decisions modulo random 30-bit primes; exact bases from flint over Q.

    Every fact is computed modulo two primes and accepted when both agree; when they
    differ, a third prime decides and the outvoted prime is recorded in :attr:`unlucky`
    (an unlucky prime, e.g. one dividing a coefficient that matters).  Three different
    answers raise :class:`~cas_plugin.errors.ComputationError`.

    Parameters
    ----------
    seed : int
        Draws the primes (:func:`~cas_plugin.algebra.modular.random_primes`).
    primes : sequence of int, optional
        The primes themselves (tests use this to force an unlucky one).
    min_unknowns : int
        Systems with fewer unknowns are decided exactly by flint over Q, which is faster
        there (measured in ``bench/engine.py``); 0 sends every system to the primes.
    """

    name = "modular"
    modular = True

    def __init__(self, seed: int = 0, primes: Sequence[int] | None = None,
                 min_unknowns: int = MODULAR_MIN_UNKNOWNS):
        self.min_unknowns = min_unknowns
        self.primes = tuple(primes) if primes else modular.random_primes(seed, 3)
        if len(self.primes) < 3:
            raise ValueError("the modular backend needs three primes (two and a referee)")
        self.exact = FlintBackend()
        self.unlucky: list[int] = []
        self.calls = 0

    def groebner_z(self, zpolys, ring):
        return self.exact.groebner_z(zpolys, ring)

    def uses_primes(self, ring: Ring) -> bool:
        return ring.nvars >= self.min_unknowns

    def describe(self) -> str:
        """One line for the evidence of a verdict: engine, primes, probability term."""
        a, b = self.primes[:2]
        small = (f"systems of fewer than {self.min_unknowns} unknowns exactly over Q (flint), "
                 "larger ones, the time-limited trials of data-level certificate searches and "
                 f"search trials undecided over Q within {EXACT_TRIAL_SECONDS:g} s with "
                 if self.min_unknowns else "")
        return (small + "Singular std (more equations than unknowns, contact ideals), else "
                f"slimgb, modulo the random 30-bit primes {a} and {b} (agreeing; "
                f"{self.primes[2]} referees a disagreement); unlucky-prime term <= "
                f"{modular.unlucky_prime_bound():.1e}")

    def agreed(self, compute, both=None):
        """``compute(prime)`` for the first two primes (``both(primes)`` computes the two at
        once where given); a disagreement goes to the third."""
        self.calls += 1
        first, second = both(self.primes[:2]) if both else (compute(p) for p in self.primes[:2])
        if _facts(first) == _facts(second):
            return first
        third = _facts(compute(self.primes[2]))
        if third == _facts(first):
            self.unlucky.append(self.primes[1])
            return first
        if third == _facts(second):
            self.unlucky.append(self.primes[0])
            return second
        raise ComputationError("three random primes gave three different answers",
                               backend=self.name, detail=str(self.primes))

    def decide(self, zpolys, ring, timeout: float | None = None, probes=(),
               algorithm: str = "auto", count: bool = True) -> "modular.ModularBasis":
        options = {"probes": probes, "timeout": timeout, "algorithm": algorithm, "count": count}
        return self.agreed(lambda p: modular.basis_mod_p(zpolys, ring, p, **options),
                           lambda ps: modular.bases_mod_p(zpolys, ring, ps, **options))

    def count_values(self, zpolys, ring, zfunction, timeout: float | None = None) -> int:
        return self.agreed(lambda p: modular.values_mod_p(zpolys, ring, zfunction, p, timeout))

    def __repr__(self):
        return f"<backend modular primes={self.primes}>"


BACKENDS = {"flint": FlintBackend, "sympy": SympyBackend, "singular": SingularBackend,
            "modular": ModularBackend}

_SHARED: dict[str, Backend] = {}


def available_backends() -> list[str]:
    """Names of the backends usable on this machine."""
    names = ["flint", "sympy"]
    if singular_path():
        names += ["singular", "modular"]
    return names


def resolve_backend_name(name: str) -> str:
    """``auto`` as the backend it stands for here; other names unchanged.

    >>> resolve_backend_name("flint")
    'flint'
    """
    if name == "auto":
        return "modular" if singular_path() else "flint"
    return name


def get_backend(name: str | Backend = "flint") -> Backend:
    """A backend instance by name (``flint``, ``sympy``, ``singular``, ``modular``, ``auto``).

    Named backends are shared per process: the modular one keeps its primes and its
    record of unlucky ones across the ideals of a computation.
    """
    if isinstance(name, Backend):
        return name
    backend = _SHARED.get(name)
    if backend is not None:  # the engine asks for every ideal: the fast path
        return backend
    resolved = resolve_backend_name(name)
    if resolved not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; choose one of {sorted(BACKENDS) + ['auto']}")
    if resolved in ("singular", "modular") and singular_path() is None:
        raise ComputationError(f"backend {resolved!r} requested but Singular is not on PATH",
                               backend=resolved, detail=INSTALL_HINT)
    backend = _SHARED.get(resolved) or BACKENDS[resolved]()
    _SHARED[resolved] = backend
    if name == "auto":
        _SHARED["auto"] = backend
    return backend


def backend_statement(name: str) -> str:
    """What a verdict computed with backend ``name`` adds to its probability statement.

    >>> backend_statement("flint")
    ''
    """
    backend = get_backend(name)
    if not backend.modular:
        return ""
    return (" Gröbner bases of the decisions: " + backend.describe() + " (a wrong decision "
            "needs both primes to divide a fixed nonzero integer of the system, assumed of at "
            "most 10^5 bits; exact outputs such as witnesses, families and real solution "
            "counts are computed and proved over Q).")


def unlucky_primes(name: str, since: int = 0) -> list[int]:
    """Primes outvoted so far (after the first ``since``) by the shared backend ``name``."""
    backend = get_backend(name)
    return list(getattr(backend, "unlucky", [])[since:])

