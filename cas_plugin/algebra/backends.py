"""Gröbner-basis backends behind one small interface.

A backend turns a list of polynomials of a :class:`~cas_plugin.algebra.polys.Ring` into
the reduced Gröbner basis in degrevlex order (monic, sorted by leading
monomial, largest first).  Every higher layer uses only this.

* ``flint`` (default): python-flint's Buchberger over Z, then autoreduction.
* ``sympy``: :func:`sympy.groebner`, the pure-Python fallback.
* ``singular``: the ``Singular`` executable, when it is on PATH.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from fractions import Fraction
from typing import Sequence

import flint

from cas_plugin.algebra.polys import Ring, to_fmpz_primitive
from cas_plugin.errors import BudgetExceededError, ComputationError

__all__ = ["BACKENDS", "Backend", "available_backends", "get_backend", "singular_path"]


class Backend:
    """Interface: the reduced degrevlex Gröbner basis of integer polynomials.

    ``groebner_z(zpolys, ring)`` takes primitive ``fmpz_mpoly`` of ``ring.zctx`` and returns
    the reduced basis as primitive integer polynomials with positive leading coefficient,
    sorted by leading monomial (largest first); ``[1]`` for the unit ideal.  This is the
    engine's path.  ``groebner(polys, ring)`` is the convenience form: rational or integer
    polynomials in, monic ``fmpq_mpoly`` out.
    """

    name = "abstract"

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


def singular_path() -> str | None:
    """The Singular executable on PATH, or None."""
    return shutil.which("Singular")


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
        raise ComputationError("Singular is not installed",
                               backend="singular", detail="apt-get install --no-install-recommends singular")
    with tempfile.NamedTemporaryFile("w", suffix=".sing", delete=False) as fh:
        fh.write(script + "\nquit;\n")
        name = fh.name
    try:
        proc = subprocess.run([exe, "-q", "--no-rc", "--no-warn", name], capture_output=True,
                              text=True, timeout=timeout)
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


BACKENDS = {"flint": FlintBackend, "sympy": SympyBackend, "singular": SingularBackend}


def available_backends() -> list[str]:
    """Names of the backends usable on this machine."""
    names = ["flint", "sympy"]
    if singular_path():
        names.append("singular")
    return names


def get_backend(name: str | Backend = "flint") -> Backend:
    """A backend instance by name (``flint``, ``sympy``, ``singular``)."""
    if isinstance(name, Backend):
        return name
    try:
        cls = BACKENDS[name]
    except KeyError:
        raise ValueError(f"unknown backend {name!r}; choose one of {sorted(BACKENDS)}") from None
    if name == "singular" and singular_path() is None:
        raise ComputationError("backend 'singular' requested but Singular is not on PATH",
                               backend="singular",
                               detail="apt-get install --no-install-recommends singular")
    return cls()
