"""Canonical polynomial representation: python-flint ``fmpq_mpoly`` over named variables.

Sin and cos of an angle ``t`` become the variables ``c_t`` and ``s_t`` with the
relation ``c_t**2 + s_t**2 = 1``; polynomials are kept reduced modulo these
relations (no power of ``c_t`` above one), which makes equality of reduced
polynomials equality of trigonometric functions.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from typing import Iterable, Mapping, Sequence

import flint
import sympy

from cas_plugin.errors import ModelError

__all__ = [
    "PointValue",
    "Ring",
    "Substitution",
    "cos_name",
    "embed",
    "evaluate",
    "iter_monomials_sorted",
    "poly_text",
    "sign_normalized",
    "sin_name",
    "to_fmpz_primitive",
    "value_at",
]


def cos_name(angle: str) -> str:
    return f"c_{angle}"


def sin_name(angle: str) -> str:
    return f"s_{angle}"


class Ring:
    """A polynomial ring ``Q[vars]`` in degrevlex order, with trig pairs.

    Parameters
    ----------
    names : sequence of str
        Variable names, in order (the first is the largest).
    trig_pairs : sequence of (str, str)
        ``(cos_var, sin_var)`` pairs that satisfy ``c**2 + s**2 = 1``.
    """

    def __init__(self, names: Sequence[str], trig_pairs: Sequence[tuple[str, str]] = ()):
        self.names = tuple(names)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"duplicate variable names in {self.names}")
        self.index = {n: i for i, n in enumerate(self.names)}
        self.ctx = flint.fmpq_mpoly_ctx.get(self.names or ("_unused",), "degrevlex")
        self.zctx = flint.fmpz_mpoly_ctx.get(self.names or ("_unused",), "degrevlex")
        self.trig = tuple((self.index[c], self.index[s]) for c, s in trig_pairs)
        self.gens = dict(zip(self.names, self.ctx.gens()))
        self._trig_relations = {self.index[c]: self.gens[c] ** 2 + self.gens[s] ** 2 - self.one()
                                for c, s in trig_pairs}

    @classmethod
    def get(cls, names: Sequence[str], trig_pairs: Sequence[tuple[str, str]] = ()) -> "Ring":
        """The shared ring with these variables (rings are immutable, like flint's contexts)."""
        return _interned_ring(tuple(names), tuple(map(tuple, trig_pairs)))

    def __repr__(self):
        return f"Ring({', '.join(self.names)})"

    @property
    def nvars(self) -> int:
        return len(self.names)

    def zero(self):
        return self.ctx.constant(0)

    def one(self):
        return self.ctx.constant(1)

    def constant(self, value):
        if not isinstance(value, flint.fmpq):
            value = flint.fmpq(*_as_pair(value))
        return self.ctx.constant(value)

    def gen(self, name: str):
        return self.gens[name]

    def from_terms(self, terms: Mapping[tuple, object]):
        return self.ctx.from_dict({k: flint.fmpq(*_as_pair(v)) for k, v in terms.items() if v})

    def from_sympy(self, expr, *, path=None, field=None, rename=None):
        """Convert a SymPy expression with sin/cos of angles into the ring (reduced).

        The expression tree is walked with flint arithmetic (no SymPy expansion), which is
        what makes model conversion cheap.  ``rename`` maps symbol names to ring names.
        """
        if isinstance(expr, (int, Fraction)):
            expr = sympy.Rational(Fraction(expr).numerator, Fraction(expr).denominator)
        gens = self.gens
        if rename:
            gens = {**gens, **{old: gens[new] for old, new in rename.items()}}
        try:
            return self.reduce_trig(self._walk(expr, gens))
        except _NotPolynomial:
            pass
        if rename:
            expr = expr.xreplace({sympy.Symbol(a): sympy.Symbol(b) for a, b in rename.items()})
        replaced = _replace_trig(sympy.expand(expr), self)
        gens = [sympy.Symbol(n) for n in self.names]
        free = replaced.free_symbols - set(gens)
        if free:
            raise ModelError("expression uses symbols outside the ring", path=path, field=field,
                             value=str(expr), hint=f"unexpected: {sorted(map(str, free))}")
        if not gens:
            return self.constant(Fraction(str(sympy.nsimplify(replaced))))
        poly = sympy.Poly(replaced, *gens, domain="QQ")
        terms = {m: Fraction(int(c.p), int(c.q)) for m, c in poly.terms()}
        return self.reduce_trig(self.from_terms(terms))

    def _walk(self, expr, gens):
        if expr.is_Symbol:
            if expr.name not in gens:
                raise _NotPolynomial
            return gens[expr.name]
        if expr.is_Rational:
            return self.constant(flint.fmpq(int(expr.p), int(expr.q)))
        if expr.is_Add:
            out = self.zero()
            for a in expr.args:
                out = out + self._walk(a, gens)
            return out
        if expr.is_Mul:
            out = self.one()
            for a in expr.args:
                out = out * self._walk(a, gens)
            return out
        if expr.is_Pow:
            base, exp = expr.args
            if exp.is_Integer and exp >= 0:
                return self._walk(base, gens) ** int(exp)
            raise _NotPolynomial
        if isinstance(expr, (sympy.sin, sympy.cos)) and expr.args[0].is_Symbol:
            name = (sin_name if isinstance(expr, sympy.sin) else cos_name)(expr.args[0].name)
            if name in self.gens:
                return self.gens[name]
        raise _NotPolynomial

    def to_sympy(self, poly):
        """The polynomial as a SymPy expression in the ring's variable names."""
        gens = [sympy.Symbol(n) for n in self.names]
        terms = []
        for monom, coeff in poly.terms():
            factors = [g ** e for g, e in zip(gens, monom) if e]
            terms.append(sympy.Mul(sympy.Rational(int(coeff.p), int(coeff.q)), *factors))
        # one Add of all terms: adding them one by one re-sorts the sum each time (quadratic)
        return sympy.Add(*terms)

    def reduce_trig(self, poly):
        """Rewrite ``c**2`` as ``1 - s**2`` for every trig pair until no power of ``c`` exceeds 1.

        This is the remainder modulo ``c**2 + s**2 - 1`` (leading term ``c**2`` since ``c``
        precedes ``s``); the pairs share no variable, so one division per pair suffices.
        """
        if not self.trig or poly.is_zero():
            return poly
        degrees = poly.degrees()
        for c, s in self.trig:
            if degrees[c] > 1:
                poly = poly % self._trig_relations[c]
        return poly

    def derivation(self, poly, var: str, angle: bool):
        """d/d(var) of ``poly``; for an angle ``t``: ``c_t * d/ds_t - s_t * d/dc_t``."""
        return self.derivative_operator(var, angle)(poly)

    def derivative_operator(self, var: str, angle: bool):
        """``poly -> d poly / d var`` on reduced polynomials, keeping them reduced.

        Built once per sensor: variable indices (python-flint is several times faster with
        them than with names) and, for an angle, the one relation its derivative can break.
        """
        if not angle:
            i = self.index[var]
            return lambda poly: poly.derivative(i)
        ci, si = self.index[cos_name(var)], self.index[sin_name(var)]
        c, s = self.gens[cos_name(var)], self.gens[sin_name(var)]
        relation = self._trig_relations[ci]

        def d_angle(poly):
            # c-degree <= 1 before, so <= 2 after: one remainder restores the reduced form
            return (c * poly.derivative(si) - s * poly.derivative(ci)) % relation

        return d_angle


@functools.lru_cache(maxsize=1024)
def _interned_ring(names: tuple, trig_pairs: tuple) -> Ring:
    return Ring(names, trig_pairs)


class _NotPolynomial(Exception):
    """Internal: the fast conversion met a node it does not handle."""


def _as_pair(value):
    if isinstance(value, flint.fmpq):
        return int(value.p), int(value.q)
    if isinstance(value, sympy.Rational):
        return int(value.p), int(value.q)
    frac = Fraction(value)
    return frac.numerator, frac.denominator


def _replace_trig(expr, ring: Ring):
    mapping = {}
    for f in expr.atoms(sympy.sin, sympy.cos):
        (arg,) = f.args
        if not isinstance(arg, sympy.Symbol):
            raise ModelError("sin/cos of a non-symbol argument", value=str(f))
        name = (sin_name if isinstance(f, sympy.sin) else cos_name)(arg.name)
        if name not in ring.index:
            raise ModelError("trigonometric function of a symbol that is not a declared angle",
                             value=str(f))
        mapping[f] = sympy.Symbol(name)
    return expr.xreplace(mapping) if mapping else expr


class Substitution:
    """Substitute fixed rational values for some variables of ``source`` and move to ``target``.

    The images of the variables are built once, so applying it to many polynomials costs one
    C-level ``compose`` each.  Variables neither given a value nor in ``target`` map to zero
    and must not occur in the polynomials (checked).
    """

    def __init__(self, source: Ring, values: Mapping[str, object], target: Ring):
        self.source, self.target = source, target
        images, self.dropped = [], []
        for i, n in enumerate(source.names):
            if n in values:
                images.append(target.constant(values[n]))
            elif n in target.gens:
                images.append(target.gens[n])
            else:
                images.append(target.zero())
                self.dropped.append(i)
        self.images = images

    def __call__(self, poly):
        if self.dropped:
            degrees = poly.degrees()
            missing = [self.source.names[i] for i in self.dropped if degrees[i] > 0]
            if missing:
                raise KeyError(f"no value for {missing}")
        if not self.source.names:
            return self.target.zero()
        return poly.compose(*self.images, ctx=self.target.ctx)


def evaluate(poly, source: Ring, values: Mapping[str, object], target: Ring):
    """Substitute ``values`` (rationals) for some variables and move the result to ``target``."""
    return Substitution(source, values, target)(poly)


def embed(poly, source: Ring, target: Ring, rename: Mapping[str, str] | None = None):
    """Move ``poly`` into ``target``, renaming variables by ``rename`` (default: same names)."""
    rename = rename or {}
    idx = [target.index[rename.get(n, n)] for n in source.names]
    out = {}
    for monom, coeff in poly.terms():
        new = [0] * target.nvars
        for i, e in enumerate(monom):
            if e:
                new[idx[i]] += e
        out[tuple(new)] = coeff
    return target.ctx.from_dict(out)


def sign_normalized(poly):
    """``(+1, poly)`` or ``(-1, -poly)`` so that the leading coefficient is positive."""
    if poly.is_zero() or poly.leading_coefficient() > 0:
        return 1, poly
    return -1, -poly


def to_fmpz_primitive(poly, ring: Ring):
    """The integer primitive polynomial with positive leading coefficient proportional to ``poly``."""
    if poly.is_zero():
        return ring.zctx.from_dict({})
    coeffs = poly.coeffs()
    den = math.lcm(*(c.q for c in coeffs))
    scaled = (poly * den) if den != 1 else poly
    z = ring.zctx.from_dict(dict(zip(scaled.monoms(), (c.p for c in scaled.coeffs()))))
    _, prim = z.primitive()
    return -prim if prim.leading_coefficient() < 0 else prim


def _gcd(a, b):
    while b:
        a, b = b, a % b
    return a


def iter_monomials_sorted(poly) -> Iterable[tuple]:
    return poly.monoms()


class PointValue:
    """Evaluate polynomials of ``ring`` at one rational point (arguments built once)."""

    def __init__(self, ring: Ring, values: Mapping[str, object]):
        zero = flint.fmpq(0)
        self.args = [flint.fmpq(*_as_pair(values[n])) if n in values else zero
                     for n in ring.names]

    def __call__(self, poly) -> flint.fmpq:
        if poly.is_constant():
            return poly.leading_coefficient() if not poly.is_zero() else flint.fmpq(0)
        return poly(*self.args)


def value_at(poly, ring: Ring, values: Mapping[str, object]) -> flint.fmpq:
    """The rational value of ``poly`` when every variable it uses is given a value."""
    return PointValue(ring, values)(poly)


def poly_text(poly) -> str:
    """The polynomial in Python syntax (``**`` powers), readable by ``parse_expression``."""
    return str(poly).replace("^", "**")
