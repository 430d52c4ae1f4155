"""A contact model compiled to vectorised NumPy functions: equations, constraints, derivatives.

Expressions are the model's already-parsed SymPy objects, turned into NumPy
functions by :func:`sympy.lambdify`; no string is ever evaluated.  Compiling
(differentiating and lambdifying) is the slow part of a numeric check, so
:func:`compile_model` caches its results.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import combinations
from typing import Mapping, Sequence

import numpy as np
import sympy

from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import ContactModel
from cas_plugin.numeric.monomials import MonomialForm

__all__ = [
    "CompiledModel",
    "PointsForm",
    "compile_model",
]


def _vector_fn(exprs: Sequence[sympy.Expr], args: Sequence[sympy.Symbol]):
    """A NumPy function of ``args`` returning ``exprs`` stacked as ``(len(exprs), *shape)``.

    ``call(*values, shape=..., dtype=...)`` may be told the broadcast shape and the dtype
    (as :class:`CompiledModel` does: it knows them); otherwise they come from ``values``.
    The entries are written into one preallocated array (no per-entry ``broadcast_to`` and
    ``stack``): the values are exactly those of the generated function.
    """
    exprs = list(exprs)
    fn = sympy.lambdify(list(args), exprs, modules="numpy", cse=True) if exprs else None
    count = len(exprs)

    def call(*values, shape=None, dtype=None):
        if shape is None:
            shape = np.broadcast_shapes(*(np.shape(v) for v in values)) if values else ()
        if fn is None:
            return np.zeros((0,) + shape)
        if dtype is None:
            # complex parameters (the complex fit) keep their imaginary parts
            dtype = complex if any(np.iscomplexobj(v) for v in values) else float
        out = np.empty((count,) + shape, dtype=dtype)
        for i, o in enumerate(fn(*values)):
            out[i] = o
        return out

    return call


class PointsForm:
    """``F``, ``H`` and their parameter derivatives at fixed sensor points (a fit's path).

    The sensor coefficients of the :class:`~cas_plugin.numeric.monomials.MonomialForm` are
    evaluated once; each parameter vector then costs matrix products, and its monomials are
    kept for the derivative the solver asks for next at the same point.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "l", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> at = CompiledModel(m).at_points(np.array([[0.5], [1.0]]))
    >>> at.f(np.array([2.0])).tolist(), at.f_p(np.array([2.0])).tolist()
    ([[1.0], [3.0]], [[[2.0]], [[4.0]]])
    """

    def __init__(self, cm: "CompiledModel", S):
        self.cm, self.S, self.n = cm, S, len(S)
        self._form = cm._fn.form
        self._key = None
        self._C = self._form.at(cm._columns(S)[0], self.n)

    def _monomials(self, p):
        """``m(p)``, recomputed only when ``p`` changes (then ``dm/dp`` is forgotten too)."""
        key = (p.dtype.char, p.tobytes())
        if key != self._key:
            self._key, self._m, self._D = key, self._form.values(p), None
        return self._m

    def _derivatives(self, p):
        m = self._monomials(p)
        if self._D is None:
            self._D = self._form.derivatives(p, m, self.cm.free_index)
        return self._D

    def f(self, p) -> np.ndarray:
        """``F(p, s_i)`` as ``(N, n_eq)``."""
        return (self._C @ self._monomials(p)).reshape(self.n, self.cm.n_eq)

    def f_p(self, p) -> np.ndarray:
        """``dF/dp_free`` as ``(N, n_eq, n_free)``."""
        return (self._C @ self._derivatives(p)).reshape(self.n, self.cm.n_eq, self.cm.n_free)

    def h(self, p) -> np.ndarray:
        """``H(p)``."""
        return self._form.h_matrix @ self._monomials(p)

    def h_p(self, p) -> np.ndarray:
        """``dH/dp_free``."""
        return self._form.h_matrix @ self._derivatives(p)


def _dtype(p):
    """``complex`` for a complex parameter vector (the complex fit), else ``float``."""
    return complex if np.iscomplexobj(p) else float


def _points(S) -> tuple:
    """The broadcast shape of the sensor columns ``S.T``: ``(N,)`` (``()`` without sensors)."""
    if S.ndim == 2 and S.shape[1]:
        return S.shape[:1]
    return np.broadcast_shapes(*(np.shape(c) for c in S.T))


class _Functions:
    """A model's NumPy functions over its own sensors and all its parameters."""

    def __init__(self, model: ContactModel):
        psym = [sympy.Symbol(p) for p in model.parameters]
        ssym = [sympy.Symbol(s) for s in model.sensors]
        args = psym + ssym
        eqs = list(model.equations)
        self.f = _vector_fn(eqs, args)
        fs = [sympy.diff(e, v) for e in eqs for v in ssym]
        self.fs = _vector_fn(fs, args)
        self.h = _vector_fn(model.constraints, psym)
        self.hp = _vector_fn([sympy.diff(h, v) for h in model.constraints for v in psym], psym)
        self.q = {q: _vector_fn(c, psym) for q, c in model.quantities}
        self.qp = {q: _vector_fn([sympy.diff(e, v) for e in c for v in psym], psym)
                   for q, c in model.quantities}
        self.q_rows = {q: len(c) for q, c in model.quantities}
        self.terms = [sympy.Add.make_args(sympy.expand(e)) for e in eqs]
        self._scalar_exprs = (args, eqs, fs)
        self._scalar = None
        # F = C(s) m(p): the parameter derivatives come from it (no lambdified dF/dp)
        self.form = MonomialForm.build(self.terms, model.constraints, psym, ssym, _vector_fn)
        if self.form is None:  # pragma: no cover -- the parser keeps p polynomial
            raise ModelError("an equation or constraint is not polynomial in the parameters",
                             path=model.path, field="equations")

    def scalar(self):
        """``(F, dF/ds)`` as plain-float functions of one point (``math``, not NumPy): a path
        walk evaluates one point at a time, where NumPy's per-operation overhead dominates.
        Compiled on first use (only source models of paths need them)."""
        if self._scalar is None:
            args, *exprs = self._scalar_exprs
            self._scalar = tuple(sympy.lambdify(args, e, modules="math", cse=True)
                                 for e in exprs)
        return self._scalar


@lru_cache(maxsize=256)
def _model_functions(model: ContactModel) -> _Functions:
    return _Functions(model)


class CompiledModel:
    """A model's equations, constraints and derivatives as vectorised NumPy functions.

    Parameters
    ----------
    model : ContactModel
    sensors, angles : sequence of str, optional
        The sensor space (default: the model's own); a superset for model pairs.
    free : sequence of str, optional
        Parameters that are fitted (default: the model's unknowns); the others
        are held at the values of the point passed in.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "l", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a*x - 1"]})
    >>> cm = CompiledModel(m)
    >>> cm.f(np.array([2.0]), np.array([[0.5], [1.0]])).tolist()
    [[0.0], [1.0]]
    """

    def __init__(self, model: ContactModel, sensors=None, angles=None, free=None):
        self.model = model
        self.sensors = tuple(model.sensors if sensors is None else sensors)
        angle_set = set(model.angles if angles is None else angles)
        missing = [s for s in model.sensors if s not in self.sensors]
        if missing:
            raise ModelError("sensor space misses a sensor of the model", path=model.path,
                             field="sensors", value=missing[0])
        self.angle_index = [i for i, s in enumerate(self.sensors) if s in angle_set]
        self.position_index = [i for i, s in enumerate(self.sensors) if s not in angle_set]
        self.parameters = tuple(model.parameters)
        self.free = tuple(model.unknowns if free is None else free)
        self.free_index = np.array([self.parameters.index(p) for p in self.free], dtype=int)
        self.n_eq, self.n_free, self.n_sensors = (len(model.equations), len(self.free),
                                                  len(self.sensors))
        self.quantities = tuple(q for q, _ in model.quantities)
        # the functions are the model's own (its sensors, every parameter), compiled once per
        # model: a pair's sensor space and fitted set only pick their columns
        self._fn = _model_functions(model)
        self._own = [self.sensors.index(s) for s in model.sensors]
        self._terms = self._fn.terms

    # -- evaluation -------------------------------------------------------------------------
    def vector(self, values: Mapping[str, float]) -> np.ndarray:
        """The full parameter vector (model order) from a name -> value mapping."""
        try:
            return np.array([float(values[p]) for p in self.parameters])
        except KeyError as exc:
            raise ModelError("no value for a parameter", path=self.model.path,
                             field="parameters", value=exc.args[0]) from None

    def with_free(self, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        out = np.array(p, dtype=complex if np.iscomplexobj(u) else float)
        out[self.free_index] = u
        return out

    def _columns(self, S) -> tuple:
        """The model's own sensor columns of ``S`` and the broadcast shape of its points."""
        S = np.asarray(S, float)
        return S[:, self._own].T if S.ndim == 2 else S[self._own], _points(S), len(S)

    def f(self, p, S) -> np.ndarray:
        """``F(p, s_i)`` as an ``(N, n_eq)`` array."""
        cols, shape, _ = self._columns(S)
        return self._fn.f(*p, *cols, shape=shape, dtype=_dtype(p)).T

    def f_p(self, p, S) -> np.ndarray:
        """``dF/dp_free`` as ``(N, n_eq, n_free)``."""
        return self.at_points(S).f_p(p)

    def at_points(self, S) -> "PointsForm":
        """``F``, ``H`` and their derivatives in the free parameters at the fixed sensor points
        ``S`` (a fit's path): the sensor coefficients are evaluated once, each parameter vector
        then costs a matrix product."""
        return PointsForm(self, S)

    def f_s(self, p, S) -> np.ndarray:
        """``dF/ds`` as ``(N, n_eq, n_sensors)`` (zero in the sensors the model does not use)."""
        cols, shape, n = self._columns(S)
        return self._in_space(self._fn.fs(*p, *cols, shape=shape, dtype=_dtype(p)).T, (n,))

    def f_at(self, p, s) -> np.ndarray:
        """``F(p, s)`` at one real point ``s`` (the values of :meth:`f`, computed in floats)."""
        return np.array(self._fn.scalar()[0](*p.tolist(), *s[self._own].tolist()), dtype=float)

    def f_s_at(self, p, s) -> np.ndarray:
        """``dF/ds`` at one real point ``s`` as ``(n_eq, n_sensors)``."""
        own = np.array(self._fn.scalar()[1](*p.tolist(), *s[self._own].tolist()),
                       dtype=float)
        return self._in_space(own, ())

    def _in_space(self, own, lead: tuple) -> np.ndarray:
        """``dF/ds`` over the model's own sensors, spread into this sensor space (zeros)."""
        out = np.zeros(lead + (self.n_eq, self.n_sensors), dtype=own.dtype)
        out[..., self._own] = own.reshape(lead + (self.n_eq, len(self._own)))
        return out

    def h(self, p) -> np.ndarray:
        return self._fn.h(*p, shape=(), dtype=_dtype(p))

    def h_p(self, p) -> np.ndarray:
        full = self._fn.hp(*p, shape=(), dtype=_dtype(p))
        return full.reshape(len(self.model.constraints), len(self.parameters))[:, self.free_index]

    def quantity(self, name, p) -> np.ndarray:
        return self._fn.q[name](*p, shape=(), dtype=_dtype(p))

    def quantity_p(self, name, p) -> np.ndarray:
        full = self._fn.qp[name](*p, shape=(), dtype=_dtype(p))
        return full.reshape(self._fn.q_rows[name], len(self.parameters))[:, self.free_index]

    # -- which sensors to solve for ---------------------------------------------------------
    def _affine_in(self, names: set) -> bool:
        """Every equation has total degree <= 1 in these (position) sensors.

        Positions enter polynomially (the parser allows sin/cos of angles only),
        so the degree of each expanded term is the sum of its powers of them.
        """
        for terms in self._terms:
            for term in terms:
                powers = term.as_powers_dict()
                if sum(int(e) for b, e in powers.items() if str(b) in names
                       and isinstance(b, sympy.Symbol)) > 1:
                    return False
        return True

    def solve_plans(self) -> list[tuple[tuple[int, ...], bool]]:
        """Sensor subsets to solve the equations for, affine position subsets first."""
        m = self.n_eq
        plans = []
        for pool in (self.position_index, list(range(self.n_sensors))):
            for combo in combinations(pool, m):
                plan = (combo, all(i in self.position_index for i in combo)
                        and self._affine_in({self.sensors[i] for i in combo}))
                if plan not in plans:
                    plans.append(plan)
        plans.sort(key=lambda pl: (not pl[1], any(i in self.angle_index for i in pl[0])))
        return plans


@lru_cache(maxsize=1024)
def _compiled_cached(model, sensors, angles, free) -> CompiledModel:
    return CompiledModel(model, sensors, angles, free)


def compile_model(model: ContactModel, sensors=None, angles=None, free=None) -> CompiledModel:
    """A cached :class:`CompiledModel` (differentiating and lambdifying is the slow part).

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "l", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a*x - 1"]})
    >>> compile_model(m) is compile_model(m)
    True
    """
    key = lambda v: None if v is None else tuple(v)
    return _compiled_cached(model, key(sensors), key(angles), key(free))

