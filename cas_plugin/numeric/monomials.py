"""A model's equations as sensor coefficients times parameter monomials, for fast fits.

The parser lets parameters enter polynomially (``sin``/``cos`` take angle sensors
only), so every expanded term of an equation splits into a factor in the sensors and
a monomial in the parameters: ``F(p, s) = C(s) m(p)`` and ``H(p) = C_H m(p)``.  A
least-squares fit holds its sensor points fixed while the parameters move, so ``C``
is evaluated once per path, and each residual and Jacobian the solver asks for is a
matrix product with ``m(p)`` and ``dm/dp`` -- instead of the lambdified equations and
their parameter derivatives on every call, which was most of a cross-check's time.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import sympy

__all__ = [
    "MonomialForm",
]

# below this, m_k / p_j could underflow where p_j^(e-1) times the rest does not
_TINY = 1e-100


class MonomialForm:
    """``F(p, s) = C(s) m(p)`` and ``H(p) = C_H m(p)`` over one set of parameter monomials.

    Build it with :meth:`build`; ``coefficients(*sensor_columns, shape=..., dtype=...)``
    returns the nonzero entries of ``C`` stacked as ``(len(slots), *shape)``.

    Examples
    --------
    >>> a, b, x = sympy.symbols("a b x")
    >>> form = MonomialForm.build([[a**2 * x, -b]], [a**2 + b**2 - 1], [a, b], [x], _lambdify)
    >>> p = np.array([2.0, 3.0])
    >>> C = form.at([np.array([0.5, 1.0])], 2)
    >>> (C @ form.values(p)).tolist(), (form.h_matrix @ form.values(p)).tolist()
    ([-1.0, 1.0], [12.0])
    >>> form.exponents.tolist()  # the monomials a^2, b, 1, b^2
    [[2, 0], [0, 1], [0, 0], [0, 2]]
    >>> form.derivatives(p, form.values(p), [0, 1]).tolist()
    [[4.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 6.0]]
    >>> form.derivatives(np.array([0.0, 3.0]), form.values(np.array([0.0, 3.0])), [0]).tolist()
    [[0.0], [0.0], [0.0], [0.0]]
    """

    def __init__(self, exponents: np.ndarray, slots: np.ndarray, coefficients: Callable,
                 n_eq: int, h_matrix: np.ndarray):
        self.exponents = exponents  # (K, n_parameters) ints
        self.slots = slots  # flat position (equation * K + k) of each coefficient function
        self.coefficients = coefficients
        self.n_eq = n_eq
        self.h_matrix = h_matrix  # (n_constraints, K) constants

    @classmethod
    def build(cls, terms: Sequence[Sequence[sympy.Expr]], constraints: Sequence[sympy.Expr],
              psym: Sequence[sympy.Symbol], ssym: Sequence[sympy.Symbol],
              vector_fn: Callable) -> "MonomialForm | None":
        """The form of the expanded equations ``terms`` (one tuple of terms per equation) and
        of ``constraints``; None if a term is not polynomial in ``psym`` (the parser never
        makes one).  ``vector_fn(exprs, args)`` compiles the sensor coefficients."""
        index = {p: i for i, p in enumerate(psym)}
        exps: dict[tuple, int] = {}

        def split(term):
            coeff, mono = term.as_independent(*psym, as_Add=False)
            vec = [0] * len(psym)
            for base, power in mono.as_powers_dict().items():
                if base == 1:
                    continue
                if base not in index or not (power.is_Integer and power > 0):
                    return None
                vec[index[base]] += int(power)
            return coeff, exps.setdefault(tuple(vec), len(exps))

        parts: dict[tuple[int, int], list] = {}
        hparts: dict[tuple[int, int], list] = {}
        rows = [(e, eq_terms, parts) for e, eq_terms in enumerate(terms)]
        rows += [(i, sympy.Add.make_args(sympy.expand(h)), hparts)
                 for i, h in enumerate(constraints)]
        for row, row_terms, into in rows:
            for term in row_terms:
                found = split(term)
                if found is None:
                    return None
                into.setdefault((row, found[1]), []).append(found[0])
        K = max(len(exps), 1)
        exponents = np.array(list(exps) or [[0] * len(psym)], dtype=int).reshape(K, len(psym))
        h_matrix = np.zeros((len(constraints), K))
        for (i, k), coeffs in hparts.items():
            try:
                h_matrix[i, k] = float(sympy.Add(*coeffs))
            except TypeError:  # a constraint coefficient that is not a number
                return None
        keys = sorted(parts)
        slots = np.array([e * K + k for e, k in keys], dtype=int)
        return cls(exponents, slots, vector_fn([sympy.Add(*parts[key]) for key in keys], ssym),
                   len(terms), h_matrix)

    def at(self, sensor_columns, n: int) -> np.ndarray:
        """``C(S)`` as ``(n * n_eq, K)`` from the sensor columns of ``n`` points."""
        K = len(self.exponents)
        C = np.zeros((n, self.n_eq * K))
        if len(self.slots):
            C[:, self.slots] = self.coefficients(*sensor_columns, shape=(n,), dtype=float).T
        return C.reshape(n * self.n_eq, K)

    def values(self, p) -> np.ndarray:
        """``m_k(p)`` for every monomial ``k``."""
        return np.prod(np.power(p, self.exponents), axis=1)

    def derivatives(self, p, m, columns) -> np.ndarray:
        """``dm_k/dp_j`` for ``j`` in ``columns`` as ``(K, len(columns))``; ``m = values(p)``.

        ``e_kj m_k / p_j`` where every ``|p_j|`` is comfortably nonzero; otherwise products of
        every other power (prefix and suffix products) times ``e_kj p_j^(e_kj - 1)``.
        """
        E = self.exponents[:, columns]
        pc = np.asarray(p)[columns]
        if len(pc) == 0 or np.min(np.abs(pc)) > _TINY:
            return E * (m[:, None] / pc)
        full = self.exponents
        P = np.power(p, full)
        ones = np.ones((len(full), 1), dtype=P.dtype)
        before = np.cumprod(np.hstack([ones, P[:, :-1]]), axis=1)
        after = np.cumprod(np.hstack([ones, P[:, :0:-1]]), axis=1)[:, ::-1]
        lower = np.power(p, np.maximum(full - 1, 0)) * full
        return (before * after * lower)[:, columns]


def _lambdify(exprs, args):  # the doctest's compiler; CompiledModel passes its own
    fn = sympy.lambdify(list(args), list(exprs), modules="numpy")

    def call(*values, shape, dtype):
        out = np.empty((len(exprs),) + shape, dtype=dtype)
        for i, o in enumerate(fn(*values)):
            out[i] = o
        return out

    return call
