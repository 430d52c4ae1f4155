"""Independent numeric evidence: simulated sensor paths, least-squares fits and Jacobian SVD.

Nothing here uses Taylor coefficients or Gröbner bases.  A model is simulated as
a robot would see it -- a path of sensor points ``s_i`` on the contact manifold
``F(p_hat, s) = 0`` -- and then fitted with :func:`scipy.optimize.least_squares`
from many random starts:

* identifiability: fit ``p`` to the model's own path; the zero-residual
  solutions form one cluster (global), several (local) or a continuum
  (unidentifiable: the Jacobian of the stacked residuals ``[F(p, s_i); H(p)]``
  has rank below the number of unknowns);
* distinguishability: fit model B to a path of model A (and the reverse); the
  smallest residual, as a distance in sensor space relative to the path's
  spread, separates "fits exactly" from "cannot fit".

Sensor data only see zero sets, while the paper's Taylor-coefficient test
compares functions: ``F`` and ``-F`` (or, for a multiple contact, any constant
combination ``M F`` of its equations) fit the same paths but have different
coefficients.  Every result therefore has two levels: what the data show, and
the *same-function* level -- solutions whose residual equals ``F(p_hat, s)`` at
random sensor points off the manifold -- which is what Definitions 3 and 4
decide and what :mod:`cas_plugin.numeric.crosscheck` compares with the symbolic
verdicts.  The coefficient test also works over the complex numbers; when no
real parameters fit, a complex fit can be searched (``complex_starts``).

The robotics baseline of the paper's introduction -- singular values and the
condition number of the parameter Jacobian at ``p_hat``, "identifiable when the
condition number is below 100" (its ref. [5]) -- is reported beside, labelled as
local evidence: it depends on scaling and says nothing about other solutions.

Expressions are the model's already-parsed SymPy objects, turned into NumPy
functions by :func:`sympy.lambdify`; no string is ever evaluated.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from itertools import combinations, permutations
from typing import Any, Mapping, Sequence

import numpy as np
import sympy
from scipy.optimize import least_squares

from cas_plugin.algebra.polys import Ring
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.results import Distinguishability, Identifiability, _Record
from cas_plugin.errors import ComputationError, ModelError
from cas_plugin.model.contact_model import ContactModel

__all__ = [
    "CONDITION_RULE",
    "CompiledModel",
    "DEFAULT_PATH_LENGTH",
    "DEFAULT_STARTS",
    "NumericDirection",
    "NumericDistinguishability",
    "NumericIdentifiability",
    "NumericLevel",
    "SensorPath",
    "compile_model",
    "fit_evidence",
    "identifiability_evidence",
    "relation",
    "sample_parameters",
    "simulate_path",
]

DEFAULT_PATH_LENGTH = 40
DEFAULT_STARTS = 40
CONDITION_RULE = 100.0  # paper ref. [5]: condition number below 100 -> locally identifiable
POSITION_RANGE = 2.0  # free position sensors are drawn uniformly from [-2, 2]
ANGLE_MARGIN = 0.05  # reject angles with |cos| or |sin| below this (gimbal lock, axis poses)
MAX_SOLVED = 25.0 * POSITION_RANGE  # a solved position farther out makes a badly scaled path
RESIDUAL_TOL = 1e-9  # rms of the weighted residual that counts as an exact fit
RANK_TOL = 1e-8  # singular values below RANK_TOL * largest count as zero
NULL_TOL = 1e-6  # a parameter moves along the null space if its component exceeds this
CLUSTER_TOL = 1e-6  # relative distance below which two solutions are the same
FIT_EXACT = 1e-8  # relative sensor-space distance below which a model fits a path exactly
FIT_NONE = 1e-5  # ... and above which it cannot fit (between: ambiguous)
RELATION_TOL = 1e-7  # relative misfit below which residuals are related by a constant matrix
OFF_POINTS = 24  # random off-manifold points at which two residual functions are compared
SPARE_POINTS = 5  # a path has at least (fitted parameters + SPARE_POINTS) points


def _vector_fn(exprs: Sequence[sympy.Expr], args: Sequence[sympy.Symbol]):
    """A NumPy function of ``args`` returning ``exprs`` stacked as ``(len(exprs), *shape)``."""
    exprs = list(exprs)
    fn = sympy.lambdify(list(args), exprs, modules="numpy", cse=True) if exprs else None

    def call(*values):
        shape = np.broadcast_shapes(*(np.shape(v) for v in values)) if values else ()
        if fn is None:
            return np.zeros((0,) + shape)
        out = fn(*values)
        # complex parameters (the complex fit) keep their imaginary parts
        dtype = complex if any(np.iscomplexobj(v) for v in values) else float
        return np.stack([np.broadcast_to(np.asarray(o, dtype=dtype), shape) for o in out])

    return call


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
        psym = [sympy.Symbol(p) for p in self.parameters]
        ssym = [sympy.Symbol(s) for s in self.sensors]
        fsym = [sympy.Symbol(p) for p in self.free]
        args = psym + ssym
        eqs = list(model.equations)
        self.n_eq, self.n_free, self.n_sensors = len(eqs), len(fsym), len(ssym)
        self._f = _vector_fn(eqs, args)
        self._fp = _vector_fn([sympy.diff(e, v) for e in eqs for v in fsym], args)
        self._fs = _vector_fn([sympy.diff(e, v) for e in eqs for v in ssym], args)
        self._h = _vector_fn(model.constraints, psym)
        self._hp = _vector_fn([sympy.diff(h, v) for h in model.constraints for v in fsym], psym)
        self.quantities = tuple(q for q, _ in model.quantities)
        self._q = {q: _vector_fn(c, psym) for q, c in model.quantities}
        self._qp = {q: _vector_fn([sympy.diff(e, v) for e in c for v in fsym], psym)
                    for q, c in model.quantities}
        self._terms = [sympy.Add.make_args(sympy.expand(e)) for e in eqs]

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

    def f(self, p, S) -> np.ndarray:
        """``F(p, s_i)`` as an ``(N, n_eq)`` array."""
        return self._f(*p, *np.asarray(S, float).T).T

    def f_p(self, p, S) -> np.ndarray:
        """``dF/dp_free`` as ``(N, n_eq, n_free)``."""
        S = np.asarray(S, float)
        return self._fp(*p, *S.T).T.reshape(len(S), self.n_eq, self.n_free)

    def f_s(self, p, S) -> np.ndarray:
        """``dF/ds`` as ``(N, n_eq, n_sensors)``."""
        S = np.asarray(S, float)
        return self._fs(*p, *S.T).T.reshape(len(S), self.n_eq, self.n_sensors)

    def h(self, p) -> np.ndarray:
        return self._h(*p)

    def h_p(self, p) -> np.ndarray:
        return self._hp(*p).reshape(-1, self.n_free)

    def quantity(self, name, p) -> np.ndarray:
        return self._q[name](*p)

    def quantity_p(self, name, p) -> np.ndarray:
        return self._qp[name](*p).reshape(-1, self.n_free)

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


@lru_cache(maxsize=64)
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


@dataclass(frozen=True)
class SensorPath:
    """Sensor points on a contact manifold (rows of ``points`` follow ``sensors``)."""

    sensors: tuple[str, ...]
    points: np.ndarray
    rejected: int
    solved: tuple[str, ...]

    @property
    def scale(self) -> float:
        """RMS spread of the path about its mean (the unit of relative residuals)."""
        return float(np.sqrt(np.mean(np.var(self.points, axis=0))))


def sample_parameters(model: ContactModel, seed: int = 0) -> dict[str, Fraction]:
    """A random rational point on the constraint set, from the engine's sampler.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "c", "sensors": ["x"], "parameters": ["u", "v"],
    ...     "equations": ["u*x - v"], "constraints": ["u**2 + v**2 - 1"]})
    >>> p = sample_parameters(m, seed=3)
    >>> p["u"] ** 2 + p["v"] ** 2
    Fraction(1, 1)
    """
    ring = Ring(model.parameters)
    hs = [ring.from_sympy(h, path=model.path, field=f"constraints[{i}]")
          for i, h in enumerate(model.constraints)]
    values = Sampler(seed).parameters(ring, hs, model.parameters)
    return {p: values[p] for p in model.parameters}


def _angles_ok(s, angle_index) -> bool:
    a = s[angle_index]
    return bool(np.all(np.abs(np.cos(a)) >= ANGLE_MARGIN)
                and np.all(np.abs(np.sin(a)) >= ANGLE_MARGIN))


def _draw(cm: CompiledModel, rng) -> np.ndarray:
    s = rng.uniform(-POSITION_RANGE, POSITION_RANGE, cm.n_sensors)
    for i in cm.angle_index:
        while True:
            s[i] = rng.uniform(-np.pi, np.pi)
            if _angles_ok(s, [i]):
                break
    return s


def _regular(cm: CompiledModel, p, s) -> bool:
    """On the manifold, away from gimbal lock, bounded, and with a non-vanishing derivative."""
    if not _angles_ok(s, cm.angle_index):
        return False
    if np.any(np.abs(s[cm.position_index]) > MAX_SOLVED):
        return False
    J = cm.f_s(p, s[None, :])[0]
    sv = np.linalg.svd(J, compute_uv=False)
    if sv[0] < 1e-8 or sv[-1] < 1e-4 * sv[0]:
        return False
    return float(np.max(np.abs(cm.f(p, s[None, :])))) <= 1e-10 * (1 + sv[0] * (1 + np.abs(s).max()))


ESCAPE = 1e6  # fitted parameters this many times the source's scale have escaped to infinity
PATH_STEP = 1.0  # standard deviation of a path step (position units and radians) ...
PATH_SUBSTEPS = 5  # ... walked in this many substeps, each solved from the last


def _continue(cm: CompiledModel, p, prev, plans, rng):
    """The next path point: a random step from ``prev``, followed along the manifold.

    The step is walked in :data:`PATH_SUBSTEPS` substeps, each solved for the start's
    sensors from the previous substep's values, so that the point stays on the branch of
    ``prev`` (a substep whose solution jumps, e.g. to the flipped root pi away, is refused)
    while the path still spreads as far as independent points would.
    """
    target = prev + rng.normal(0.0, PATH_STEP, cm.n_sensors)
    cur, plan = prev, None
    limit = 4 * PATH_STEP / PATH_SUBSTEPS
    for j in range(1, PATH_SUBSTEPS + 1):
        s = prev + (target - prev) * (j / PATH_SUBSTEPS)
        point, plan = _place(cm, p, s, plans, rng, restarts=False)
        if point is None or np.max(np.abs(_wrapped(cm, point - cur))) > limit:
            return None, None
        cur = point
    return cur, plan


def _wrapped(cm: CompiledModel, delta):
    """Differences with angles taken modulo 2 pi (in [-pi, pi))."""
    out = np.array(delta, dtype=float)
    for i in cm.angle_index:
        out[i] = (out[i] + np.pi) % (2 * np.pi) - np.pi
    return out


def _place(cm: CompiledModel, p, s, plans, rng, restarts: bool = True):
    for combo, affine in plans:
        idx = list(combo)
        trial = s.copy()
        if affine:
            # F is affine in these positions: one linear solve puts the point on the manifold
            trial[idx] = 0.0
            A = cm.f_s(p, trial[None, :])[0][:, idx]
            if np.linalg.cond(A) > 1e6:
                continue
            trial[idx] = np.linalg.solve(A, -cm.f(p, trial[None, :])[0])
        else:
            def res(x):
                t = trial.copy()
                t[idx] = x
                return cm.f(p, t[None, :])[0]

            def jac(x):
                t = trial.copy()
                t[idx] = x
                return cm.f_s(p, t[None, :])[0][:, idx]

            span = np.array([np.pi if i in cm.angle_index else POSITION_RANGE for i in idx])
            for attempt in range(4 if restarts else 1):
                x0 = trial[idx] if attempt == 0 else rng.uniform(-span, span)
                sol = least_squares(res, x0, jac=jac, method="lm", xtol=1e-15, ftol=1e-15,
                                    gtol=1e-15)
                if np.max(np.abs(sol.fun)) < 1e-12:
                    trial[idx] = sol.x
                    break
            else:
                continue
            for i in idx:
                if i in cm.angle_index:
                    trial[i] = np.angle(np.exp(1j * trial[i]))
        if _regular(cm, p, trial):
            return trial, (combo, affine)
    return None, None


def simulate_path(model: ContactModel, p_hat: Mapping[str, float], length: int, *, seed: int = 0,
                  sensors=None, angles=None, compiled: CompiledModel | None = None) -> SensorPath:
    """``length`` non-degenerate sensor points with ``F(p_hat, s) = 0``, on one branch.

    The first point's free sensors are drawn at random (positions in ``[-2, 2]``,
    angles away from multiples of 90 degrees, which excludes gimbal lock); one sensor
    per equation is then solved -- a linear solve when the equations are affine in
    some positions (the kinematic models), a root finder otherwise.  Every further
    point is a random step of :data:`PATH_STEP` from the previous one, solved from the
    previous values and kept only when it lands near them: a robot's path is
    connected, so it stays on the branch of the contact manifold through its start
    (independent points would also visit, e.g., the flipped object of two vertices on
    an edge, and see one parameter direction less).  Points where the manifold is
    singular (tiny ``dF/ds``) or that land far away are rejected.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "l", "sensors": ["x", "y"], "parameters": ["a", "b"],
    ...                         "equations": ["a*x + b*y - 1"]})
    >>> path = simulate_path(m, {"a": 1.0, "b": 2.0}, 5, seed=1)
    >>> path.points.shape, path.solved
    ((5, 2), ('x',))
    >>> bool(np.allclose(path.points @ [1.0, 2.0], 1.0))
    True
    """
    cm = compiled or compile_model(model, sensors, angles)
    p = cm.vector(p_hat)
    rng = np.random.default_rng([seed, 7])
    plans = cm.solve_plans()
    points, rejected, solved = [], 0, set()
    while len(points) < length:
        if rejected > 50 * length + 200:
            raise ComputationError(
                f"cannot place a path of {length} regular points on the contact manifold of "
                f"{model.name}: {rejected} points rejected",
                detail="the manifold may be empty or singular at these parameter values")
        if points and rejected % 25 == 24:
            points.pop()  # a dead end (singular or bounded region): step back along the path
            rejected += 1
            continue
        if points:
            point, plan = _continue(cm, p, points[-1], plans[:1], rng)
        else:
            s = _draw(cm, rng)
            point, plan = _place(cm, p, s, plans, rng)
        if point is None:
            rejected += 1
            continue
        if plan != plans[0]:  # try the plan that worked first next time (multiple contacts)
            plans = [plan] + [q for q in plans if q != plan]
        points.append(point)
        solved.update(cm.sensors[i] for i in plan[0])
    solved_names = tuple(n for n in cm.sensors if n in solved)
    return SensorPath(cm.sensors, np.array(points), rejected, solved_names)


# -- fitting ------------------------------------------------------------------------------------

def _multistart(res, jac, x0s):
    """Run least squares from every start; returns (x, rms residual) per start."""
    out = []
    for x0 in x0s:
        if len(x0) == 0:  # nothing left to fit (every parameter held by a given condition)
            out.append((x0, float(np.sqrt(np.mean(res(x0) ** 2)))))
            continue
        n_rows = len(res(x0))
        method = "lm" if n_rows >= len(x0) else "trf"
        try:
            sol = least_squares(res, x0, jac=jac, method=method, xtol=1e-15, ftol=1e-15,
                                gtol=1e-15, max_nfev=200 * (len(x0) + 1))
        except (ValueError, np.linalg.LinAlgError, FloatingPointError):
            continue
        if np.all(np.isfinite(sol.x)):
            out.append((sol.x, float(np.sqrt(np.mean(sol.fun ** 2)))))
    return out


def _cluster(points: Sequence[np.ndarray]) -> list[np.ndarray]:
    reps: list[np.ndarray] = []
    for x in points:
        if not any(np.linalg.norm(x - r) <= CLUSTER_TOL * (1 + np.linalg.norm(r)) for r in reps):
            reps.append(x)
    return reps


def _rank(sv) -> int:
    sv = np.asarray(sv)
    return int(np.sum(sv > RANK_TOL * sv[0])) if len(sv) and sv[0] > 0 else 0


class _Fit:
    """Stacked residuals ``[w_i (F(p, s_i) - t_i); sqrt(N) H(p)]`` in the free parameters.

    With zero targets ``t_i`` on a path this is the estimator's fit; with targets
    ``F(p_hat, s_k)`` at points off the manifold it asks for the same *function*
    of the sensors, which is what equal Taylor coefficients mean.
    """

    def __init__(self, cm: CompiledModel, base: np.ndarray, S: np.ndarray, weights: np.ndarray,
                 target: np.ndarray | None = None):
        self.cm, self.base, self.S = cm, base, S
        self.w = weights  # (N,) one weight per point
        self.hw = np.sqrt(len(S))
        self.target = np.zeros((len(S), cm.n_eq)) if target is None else target

    def __call__(self, u):
        p = self.cm.with_free(self.base, u)
        return np.concatenate([((self.cm.f(p, self.S) - self.target) * self.w[:, None]).ravel(),
                               self.hw * self.cm.h(p)])

    def jac(self, u):
        p = self.cm.with_free(self.base, u)
        n = self.cm.n_free
        return np.vstack([(self.cm.f_p(p, self.S) * self.w[:, None, None]).reshape(-1, n),
                          self.hw * self.cm.h_p(p)])


def _weights(cm: CompiledModel, p, S) -> np.ndarray:
    """1 / |dF/ds| per point: residual rows become first-order distances in sensor space."""
    g = np.linalg.norm(cm.f_s(p, S).reshape(len(S), -1), axis=1)
    return 1.0 / np.maximum(g, 1e-12)


def _starts(rng, count, scales) -> np.ndarray:
    scales = np.asarray(scales, float)
    return rng.uniform(-1.0, 1.0, (count, len(scales))) * scales


def _off_manifold(cm: CompiledModel, rng, count: int = OFF_POINTS) -> np.ndarray:
    """Random sensor points, not on any manifold: where two functions are compared."""
    return np.array([_draw(cm, rng) for _ in range(count)])


def _point_values(model: ContactModel, p_hat, seed) -> dict[str, float]:
    if p_hat is None:
        p_hat = sample_parameters(model, seed)
    out = {}
    for name in model.parameters:
        if name not in p_hat:
            raise ModelError("p_hat misses a parameter", path=model.path, field="parameters",
                             value=name)
        v = p_hat[name]
        out[name] = float(Fraction(v) if isinstance(v, str) else v)
    return out


def relation(fa: np.ndarray, fb: np.ndarray) -> dict:
    """How residual values ``fb`` (K x mb) relate to ``fa`` (K x ma) at the same points.

    ``fb = fa @ M.T`` with a constant matrix ``M`` means the two share their zero
    set; ``identical`` (``M = I``) means the same function (equal Taylor
    coefficients), ``permuted`` the same equations in another order, ``scaled``
    any other constant ``M`` (e.g. ``F -> -F``).  ``other``: no constant relation.

    Examples
    --------
    >>> fa = np.array([[1.0], [2.0], [-3.0]])
    >>> relation(fa, -2 * fa)["kind"], relation(fa, fa)["kind"], relation(fa, fa ** 2)["kind"]
    ('scaled', 'identical', 'other')
    """
    size = float(np.linalg.norm(fb))
    if size < 1e-12 * (1 + float(np.linalg.norm(fa))):
        return {"kind": "degenerate", "matrix": None, "mismatch": 0.0}
    C, *_ = np.linalg.lstsq(fa, fb, rcond=None)
    mismatch = float(np.linalg.norm(fb - fa @ C) / size)
    if mismatch > RELATION_TOL:
        return {"kind": "other", "matrix": None, "mismatch": mismatch}
    M = C.T
    kind = "scaled"
    if M.shape[0] == M.shape[1]:
        rounded = np.round(M)
        if np.allclose(M, np.eye(len(M)), atol=1e-6):
            kind = "identical"
        elif (np.allclose(M, rounded, atol=1e-6) and np.all((rounded == 0) | (rounded == 1))
              and np.all(rounded.sum(axis=0) == 1) and np.all(rounded.sum(axis=1) == 1)):
            kind = "permuted"
    return {"kind": kind, "matrix": [[round(float(v), 9) for v in row] for row in M],
            "mismatch": mismatch}


@dataclass(frozen=True)
class NumericLevel(_Record):
    """The solution set seen at one level: sensor data (zero sets) or functions (coefficients)."""

    verdict: Identifiability
    rank: int
    dimension: int
    singular_values: list[float]
    clusters: int
    solutions: list[dict[str, float]]
    continuum_confirmed: bool | None
    parameters: dict[str, Identifiability]
    quantities: dict[str, Identifiability]
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class NumericIdentifiability(_Record):
    """Numeric identifiability evidence for one model (multistart fits on a simulated path).

    Two levels are reported.  ``data`` is what an estimator fitting sensor data
    can establish: the zero-residual solutions of ``F(p, s_i) = 0, H(p) = 0`` --
    a continuum when the stacked Jacobian has rank below ``n_parameters``
    (unidentifiable), else one cluster (global) or several (local).
    ``coefficients`` keeps only the solutions whose residual is the *same
    function* of the sensors as at ``p_hat`` (checked at random points off the
    manifold), and takes the rank from ``F(p, s_k)`` at those points: that is
    the paper's Definition 4.  ``twins`` lists the data solutions the coefficient
    test does not count (residual scaled, e.g. ``F -> -F``, or equations
    permuted) -- the limit of the coefficient test; ``excess`` explains a data-level
    continuum the coefficient level does not have: ``rescaling`` (a direction
    that multiplies ``F`` by a constant: ``H`` does not fix the scale of ``F``)
    and ``unexcited`` (further directions the path cannot excite).  ``baseline`` holds the
    paper's ref. [5] rule (condition number < 100): local evidence only.
    """

    model: str
    verdict: Identifiability
    coefficient_verdict: Identifiability
    n_parameters: int
    data: NumericLevel
    coefficients: NumericLevel
    twins: list[dict[str, Any]]
    excess: dict[str, Any]
    converged: int
    found_true: bool
    baseline: dict[str, Any]
    p_hat: dict[str, float]
    path_length: int
    rejected_points: int
    solved_sensors: list[str]
    starts: int
    seed: int
    best_residual: float | None
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0


def identifiability_evidence(model: ContactModel, *, p_hat: Mapping[str, Any] | None = None,
                             seed: int = 0, path_length: int = DEFAULT_PATH_LENGTH,
                             starts: int = DEFAULT_STARTS) -> NumericIdentifiability:
    """Fit the model to its own simulated path from many random starts.

    Parameters
    ----------
    model : ContactModel
    p_hat : mapping, optional
        True parameter values (floats, Fractions or fraction strings such as
        ``"-3/5"``); default: a random rational point on the constraint set.
    seed : int
        Seeds ``p_hat``, the path and the starts.
    path_length, starts : int
        Points per path (raised to the fitted parameters + ``SPARE_POINTS``) and
        random starts.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> e = identifiability_evidence(m, path_length=5, starts=10)
    >>> e.verdict.value, e.data.clusters, e.data.rank
    ('locally_identifiable', 2, 1)
    """
    start = time.perf_counter()
    _check_sizes(path_length, starts)
    cm = compile_model(model)
    if cm.n_free == 0:
        raise ModelError("the model has no unknown parameter", path=model.path, field="known")
    values = _point_values(model, p_hat, seed)
    p = cm.vector(values)
    requested, path_length = path_length, _length(path_length, cm)
    path = simulate_path(model, values, path_length, seed=seed, compiled=cm)
    rng = np.random.default_rng([seed, 11])
    S_off = _off_manifold(cm, rng)
    f_hat = cm.f(p, S_off)
    data = _Fit(cm, p, path.points, _weights(cm, p, path.points))
    func = _Fit(cm, p, S_off, np.ones(len(S_off)), target=f_hat)
    u_hat = p[cm.free_index]
    scales = 2.0 * np.maximum(1.0, np.abs(u_hat))
    runs = _multistart(data, data.jac, _starts(rng, starts, scales))
    accepted = [x for x, r in runs if r < RESIDUAL_TOL]
    kinds = [relation(f_hat, cm.f(cm.with_free(p, x), S_off))["kind"] for x in accepted]
    same = [x for x, k in zip(accepted, kinds) if k == "identical"]
    if _rank(_sv(data, u_hat)) < _rank(_sv(func, u_hat)):
        # the data solutions fill a continuum on which the same-function solutions are isolated
        # points no random start hits: search those directly, as the coefficient test does
        same += [x for x, r in _multistart(func, func.jac, _starts(rng, starts, scales))
                 if r < RESIDUAL_TOL]
    data_level, data_null = _level(cm, p, data, u_hat, accepted)
    coef_level, _ = _level(cm, p, func, u_hat, same)
    excess = _excess(cm, p, S_off, f_hat, data_null, data_level.dimension - coef_level.dimension)
    others = _cluster([x for x, k in zip(accepted, kinds) if k != "identical"])
    twins = [{"solution": dict(zip(cm.free, map(float, x))),
              **relation(f_hat, cm.f(cm.with_free(p, x), S_off))} for x in others[:20]]
    notes = [] if path_length == requested else [_length_note(requested, path_length, cm)]
    if cm.n_sensors <= cm.n_eq:
        notes.append(f"{cm.n_eq} equation(s) in {cm.n_sensors} sensor(s): the contact manifold "
                     "is a finite set of sensor points, so the path repeats them")
    found_true = any(_close(x, u_hat) for x in accepted)
    if not found_true and data_level.dimension == 0:
        notes.append("no random start converged to p_hat itself")
    return NumericIdentifiability(
        model=model.name, verdict=data_level.verdict, coefficient_verdict=coef_level.verdict,
        n_parameters=cm.n_free, data=data_level, coefficients=coef_level, twins=twins,
        excess=excess, converged=len(accepted), found_true=found_true,
        baseline=_baseline(cm, p, path.points),
        p_hat=values, path_length=path_length, rejected_points=path.rejected,
        solved_sensors=list(path.solved), starts=starts, seed=seed,
        best_residual=min([r for _, r in runs], default=None), notes=notes,
        seconds=round(time.perf_counter() - start, 4))


def _sv(fit: _Fit, x) -> np.ndarray:
    return np.linalg.svd(fit.jac(x), compute_uv=False)


def _length(requested: int, cm: CompiledModel) -> int:
    """The paper's "sensor path of sufficient length": at least the fitted parameters + spare."""
    return max(requested, cm.n_free + SPARE_POINTS)


def _length_note(requested, used, cm) -> str:
    return (f"path length raised from {requested} to {used}: {cm.n_free} parameters need at "
            f"least {cm.n_free + SPARE_POINTS} points to be excited and cross-validated")


def _check_sizes(path_length, starts):
    if path_length < 1 or starts < 1:
        raise ModelError("path length and start count must be positive",
                         field="path_length/starts", value=(path_length, starts),
                         hint="e.g. --path-length 40 --starts 40")


def _close(x, y) -> bool:
    return bool(np.linalg.norm(x - y) <= CLUSTER_TOL * (1 + np.linalg.norm(y)))


def _excess(cm, p, S_off, f_hat, null, extra: int) -> dict:
    """Why the data level has ``extra`` more dimensions than the coefficient level."""
    if extra <= 0:
        return {"dimensions": 0, "rescaling": False, "unexcited": 0}
    # is some tangent direction v of the data solution set a rescaling: dF/dp . v = F ?
    D = np.einsum("kmn,nd->kmd", cm.f_p(p, S_off), null).reshape(-1, null.shape[1])
    target = f_hat.ravel()
    c, *_ = np.linalg.lstsq(D, target, rcond=None)
    rescaling = bool(np.linalg.norm(D @ c - target) <= RELATION_TOL * np.linalg.norm(target))
    return {"dimensions": extra, "rescaling": rescaling, "unexcited": extra - int(rescaling)}


def _level(cm: CompiledModel, p, fit: _Fit, u_hat, solutions) -> tuple[NumericLevel, np.ndarray]:
    """Rank at p_hat, continuum test, clusters and per-parameter verdicts for one fit."""
    n = len(u_hat)
    _, sv, vt = np.linalg.svd(fit.jac(u_hat))
    rank = _rank(sv)
    null = vt[rank:].T  # basis of the tangent space of the solution set at p_hat
    notes, confirmed, verdict = [], None, None
    isolated = [x for x in solutions if _rank(np.linalg.svd(fit.jac(x), compute_uv=False)) == n]
    if rank < n:
        confirmed = _continuum(fit, u_hat, null[:, -1])
        verdict = Identifiability.UNIDENTIFIABLE
        if not confirmed:
            notes.append("the Jacobian is rank deficient at p_hat but no solution was found a "
                         "small step away: p_hat may be an isolated singular solution")
    else:
        elsewhere = [x for x in solutions if not any(x is y for y in isolated)
                     and _continuum(fit, x, _null_vector(fit, x))]
        if elsewhere:
            confirmed, verdict = True, Identifiability.UNIDENTIFIABLE
            notes.append(f"p_hat is isolated but {len(elsewhere)} fitted solution(s) lie on a "
                         "continuum elsewhere")
    reps = _cluster([u_hat] + (isolated if rank == n else list(solutions)))
    if verdict is None:
        verdict = Identifiability.GLOBALLY if len(reps) == 1 else Identifiability.LOCALLY
    everything = [u_hat] + list(solutions)
    params = {name: _value_verdict([x[j:j + 1] for x in everything],
                                   rank < n and float(np.linalg.norm(null[j])) > NULL_TOL)
              for j, name in enumerate(cm.free)}
    quantities = {}
    for q in cm.quantities:
        grad = cm.quantity_p(q, p)
        moves = rank < n and float(np.linalg.norm(grad @ null)) > NULL_TOL * (
            1 + float(np.linalg.norm(grad)))
        quantities[q] = _value_verdict([cm.quantity(q, cm.with_free(p, x)) for x in everything],
                                       moves)
    if len(reps) > 20:
        notes.append(f"{len(reps)} solution clusters; the first 20 are listed")
    return NumericLevel(verdict=verdict, rank=rank, dimension=n - rank,
                        singular_values=[float(v) for v in sv], clusters=len(reps),
                        solutions=[dict(zip(cm.free, map(float, x))) for x in reps[:20]],
                        continuum_confirmed=confirmed, parameters=params, quantities=quantities,
                        notes=notes), null


def _null_vector(fit: _Fit, x) -> np.ndarray:
    return np.linalg.svd(fit.jac(x))[2][-1]


def _continuum(fit: _Fit, x, v) -> bool:
    """Is there a zero-residual solution a step ``h`` away from ``x`` along ``v``?

    Adds the row ``v . (y - x) = h`` and solves; an isolated (even singular)
    solution cannot satisfy it with zero residual, a curve through ``x`` can.
    """
    h = 1e-3 * (1 + np.linalg.norm(x))
    weight = np.sqrt(len(fit.S))

    def res(y):
        return np.concatenate([fit(y), [weight * (v @ (y - x) - h)]])

    def jac(y):
        return np.vstack([fit.jac(y), weight * v[None, :]])

    sol = least_squares(res, x + h * v, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return bool(np.sqrt(np.mean(sol.fun ** 2)) < RESIDUAL_TOL)


def _value_verdict(values: Sequence[np.ndarray], moves: bool) -> Identifiability:
    if moves:
        return Identifiability.UNIDENTIFIABLE
    return Identifiability.GLOBALLY if len(_cluster(values)) == 1 else Identifiability.LOCALLY


def _baseline(cm: CompiledModel, p, S) -> dict:
    """The robotics user's local test: SVD and condition number of the plain parameter Jacobian."""
    J = np.vstack([cm.f_p(p, S).reshape(-1, cm.n_free), cm.h_p(p)])
    sv = np.linalg.svd(J, compute_uv=False)
    norms = np.linalg.norm(J, axis=0)
    svs = np.linalg.svd(J / np.where(norms > 0, norms, 1.0), compute_uv=False)
    cond, scond = _condition(sv), _condition(svs)
    rule = Identifiability.LOCALLY if cond is not None and cond < CONDITION_RULE \
        else Identifiability.UNIDENTIFIABLE
    return {
        "scope": "local evidence at p_hat only (paper ref. [5]); depends on units and scaling",
        "rule": f"condition number < {CONDITION_RULE:g} -> locally identifiable, else not",
        "singular_values": [float(v) for v in sv],
        "condition_number": cond,
        "scaled_condition_number": scond,
        "rule_verdict": rule.value,
        "rows": int(J.shape[0]),
    }


def _condition(sv):
    """sigma_max / sigma_min; None (JSON has no infinity) when numerically singular."""
    return float(sv[0] / sv[-1]) if sv[-1] > 1e-13 * sv[0] else None


# -- distinguishability -------------------------------------------------------------------------

@dataclass(frozen=True)
class NumericDirection(_Record):
    """One direction: can the target model fit a path generated by the source model?

    ``distance`` is the RMS first-order distance (``|pinv(dF/ds) F|``) of the path
    points from the fitted target manifold, divided by the path's spread;
    ``validation_distance`` the same on a fresh path.  ``verdict`` (zero sets,
    what sensor data shows) is ``fits`` (both below ``FIT_EXACT``),
    ``cannot_fit`` (both above ``FIT_NONE``), ``ambiguous`` otherwise, or
    ``degenerate`` when the fitted target equation has a vanishing sensor
    gradient.  The target's declared known parameters are held at a generic
    point of its own constraint set (known constants, as in the engine).
    ``coefficient_fit``: some fit has the *same function* as the
    source (same equations, possibly reordered) -- what equal Taylor
    coefficients require; ``relation`` says how the chosen fit's residual
    relates to the source's (see :func:`relation`).  ``complex_fit`` (searched only
    when asked and no real fit exists): whether complex parameters fit the real
    path -- the coefficient test works over the complex numbers.
    """

    direction: str
    source: str
    target: str
    verdict: str
    coefficient_fit: bool
    relation: dict[str, Any] | None
    distance: float
    validation_distance: float
    residual: float
    path_scale: float
    points: int
    converged: int
    fitted: dict[str, float]
    source_parameters: dict[str, float]
    complex_fit: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def coefficient_verdict(self) -> str:
        """``fits`` with a same-function fit; ``cannot_fit`` without one -- a degenerate fit
        (target residual identically zero) is no same-function fit either."""
        if self.coefficient_fit:
            return "fits"
        return "ambiguous" if self.verdict == "ambiguous" else "cannot_fit"


@dataclass(frozen=True)
class NumericDistinguishability(_Record):
    """Numeric distinguishability evidence for a pair: both directions of fitting.

    ``verdict`` from the zero sets (sensor data), ``coefficient_verdict`` from
    same-function fits (comparable with the paper's Definition 3).
    """

    model_a: str
    model_b: str
    verdict: Distinguishability
    coefficient_verdict: Distinguishability
    directions: dict[str, NumericDirection]
    given: dict[str, str]
    path_length: int
    starts: int
    seed: int
    seconds: float = 0.0


def _pair_verdict(verdicts) -> Distinguishability:
    if all(v == "cannot_fit" for v in verdicts):
        return Distinguishability.DISTINGUISHABLE
    if any(v == "fits" for v in verdicts):
        return Distinguishability.INDISTINGUISHABLE
    return Distinguishability.INCONCLUSIVE


def fit_evidence(model_a: ContactModel, model_b: ContactModel, *, given=None, seed: int = 0,
                 path_length: int = DEFAULT_PATH_LENGTH, starts: int = DEFAULT_STARTS,
                 points: Mapping[str, Mapping[str, Any]] | None = None,
                 complex_starts: int = 0) -> NumericDistinguishability:
    """Fit each model to a path simulated with the other (Definition 3, numerically).

    Parameters
    ----------
    model_a, model_b : ContactModel
    given : str or mapping, optional
        Known equal parameters ``"p3=q3,p4=q4"``: the fitted model's parameter is
        held at the source's true value.
    seed, path_length, starts : int
    points : mapping, optional
        ``{"a_to_b": p_hat_of_a, "b_to_a": q_hat_of_b}`` true values to use.
    complex_starts : int
        When a direction cannot fit, search complex parameters from this many starts.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["x"], "parameters": ["p"],
    ...                         "equations": ["x - p"]})
    >>> b = model_from_mapping({"name": "b", "sensors": ["x"], "parameters": ["q"],
    ...                         "equations": ["2*x - 2*q"]})
    >>> r = fit_evidence(a, b, path_length=4, starts=5)
    >>> r.verdict.value, r.coefficient_verdict.value, r.directions["a_to_b"].relation["kind"]
    ('indistinguishable', 'distinguishable', 'scaled')
    """
    from cas_plugin.engine.distinguishability import common_sensors, parse_given

    start = time.perf_counter()
    _check_sizes(path_length, starts)
    given_map = parse_given(given, model_a, model_b)
    sensors, angles = common_sensors(model_a, model_b)
    points = dict(points or {})
    # the engine compares a multiple contact's equations under every matching (up to 3)
    permute = len(model_a.equations) == len(model_b.equations) <= 3
    directions = {}
    for name, src, dst, gmap in (("a_to_b", model_a, model_b, given_map),
                                 ("b_to_a", model_b, model_a,
                                  {v: k for k, v in given_map.items()})):
        directions[name] = _direction_fit(name, src, dst, gmap, sensors, angles, seed,
                                          path_length, starts, points.get(name), permute,
                                          complex_starts)
    return NumericDistinguishability(
        model_a=model_a.name, model_b=model_b.name,
        verdict=_pair_verdict([d.verdict for d in directions.values()]),
        coefficient_verdict=_pair_verdict([d.coefficient_verdict for d in directions.values()]),
        directions=directions, given=given_map, path_length=path_length, starts=starts,
        seed=seed, seconds=round(time.perf_counter() - start, 4))


def _distance(cm: CompiledModel, q, S, scale) -> tuple[float, bool]:
    """RMS first-order distance of the points from ``F(q, .) = 0``, relative to ``scale``."""
    d, degenerate = [], False
    for Fi, Gi in zip(cm.f(q, S), cm.f_s(q, S)):
        sv = np.linalg.svd(Gi, compute_uv=False)
        if sv[0] < 1e-10 * (1 + np.abs(Fi).max()):
            degenerate = True
        d.append(np.linalg.norm(np.linalg.pinv(Gi, rcond=1e-12) @ Fi))
    return float(np.sqrt(np.mean(np.square(d))) / max(scale, 1e-12)), degenerate


def _direction_fit(name, src, dst, gmap, sensors, angles, seed, length, starts, point, permute,
                   complex_starts=0):
    cs = compile_model(src, sensors, angles, free=src.parameters)
    # held, not fitted: a given parameter at the source's value; the target's declared known
    # parameters (ContactModel.known) at a generic point of its own -- known constants, as in the
    # engine, not the source's values
    constants = {k: float(v) for k, v in sample_parameters(dst, seed + 7).items()
                 if k in dst.known and k not in set(gmap.values())}
    held = set(gmap.values()) | set(constants)
    cd = compile_model(dst, sensors, angles, free=[q for q in dst.parameters if q not in held])
    tag = 1 if name == "a_to_b" else 2
    values, path, fresh = _source_paths(src, cs, point, seed, tag, _length(length, cd))
    p = cs.vector(values)
    zero = np.zeros(len(cd.parameters))
    for k, v in {**constants, **{d: values[s_] for s_, d in gmap.items()}}.items():
        zero[cd.parameters.index(k)] = v
    fit = _Fit(cd, zero, path.points, _weights(cs, p, path.points))
    rng = np.random.default_rng([seed, 13, tag])
    scales = [2.0 * max(1.0, float(np.max(np.abs(p))))] * cd.n_free
    runs = _multistart(fit, fit.jac, _starts(rng, starts, scales))
    if not runs:
        raise ComputationError(f"every least-squares fit of {dst.name} to {src.name} failed")
    S_off = _off_manifold(cs, rng)
    f_src = cs.f(p, S_off)
    notes = []
    fitting = _cluster([x for x, r in runs if r < RESIDUAL_TOL])
    chosen = _same_function(cd, zero, fitting, S_off, f_src, permute)
    if chosen is None and fitting and cs.n_eq == cd.n_eq:
        # zero sets agree but no start found the same function: ask for it directly
        chosen = _function_fit(cd, zero, S_off, f_src, rng, starts, scales, permute)
        if chosen is None:
            notes.append(f"{len(fitting)} zero-set fit(s), none with the same residual function "
                         "(also searched directly at points off the manifold)")
    coefficient_fit = chosen is not None
    if chosen is None:
        chosen = fitting[0] if fitting else min(runs, key=lambda r: r[1])[0]
    x = chosen
    q = cd.with_free(zero, x)
    rel = relation(f_src, cd.f(q, S_off)) if fitting else None
    dist, deg1 = _distance(cd, q, path.points, path.scale)
    vdist, deg2 = _distance(cd, q, fresh.points, fresh.scale)
    # parameters escaping to infinity (a vertex sent far along a line) make the relative
    # residual vanish in the limit without any finite contact fitting: not a fit
    escaped = float(np.max(np.abs(q))) > ESCAPE * max(1.0, float(np.max(np.abs(p))))
    verdict = _fit_verdict(dist, vdist, deg1 or deg2 or escaped)
    if verdict == "degenerate":
        notes.append(f"the fitted {dst.name} equation has a vanishing sensor gradient on the "
                     "path, or parameters escaping to infinity: it holds only in a limit "
                     "rather than defining a contact")
    if _length(length, cd) != length:
        notes.append(_length_note(length, _length(length, cd), cd))
    if dist < FIT_EXACT <= vdist:
        notes.append("fits the path but not a fresh one: the path does not excite "
                     f"all {cd.n_free} parameters")
    found_complex = None
    if verdict == "cannot_fit" and complex_starts > 0:
        found_complex = _complex_fit(fit, rng, complex_starts, scales)
    return NumericDirection(
        direction=name, source=src.name, target=dst.name, verdict=verdict,
        coefficient_fit=coefficient_fit, relation=rel, distance=dist, validation_distance=vdist,
        residual=float(np.sqrt(np.mean(fit(x) ** 2))), path_scale=path.scale,
        points=len(path.points),
        converged=sum(1 for _, r in runs if r < RESIDUAL_TOL),
        fitted=dict(zip(cd.parameters, map(float, q))), source_parameters=values,
        complex_fit=found_complex, notes=notes)


def _same_function(cd, zero, fitting, S_off, f_src, permute):
    """The first zero-set fit whose residual is the source's function (maybe reordered)."""
    good = {"identical", "permuted"} if permute else {"identical"}
    for x in fitting:
        if relation(f_src, cd.f(cd.with_free(zero, x), S_off))["kind"] in good:
            return x
    return None


def _source_paths(src, cs, point, seed, tag, length):
    """The source's point and two paths, the fitting one and a fresh one that continues it
    (one robot path: the same branch of the manifold); a sampled point whose real manifold is
    (nearly) empty is replaced by the next seed's, up to three times."""
    tries = [point] if point is not None else [None, None, None]
    for k, given_point in enumerate(tries):
        values = _point_values(src, given_point, seed + k)
        try:
            whole = simulate_path(src, values, 2 * length, seed=seed * 10 + tag, compiled=cs)
            halves = [SensorPath(whole.sensors, pts, whole.rejected, whole.solved)
                      for pts in (whole.points[:length], whole.points[length:])]
            return (values, *halves)
        except ComputationError:
            if k == len(tries) - 1:
                raise
    raise AssertionError("unreachable")  # pragma: no cover


def _fit_verdict(dist, vdist, degenerate) -> str:
    if degenerate:
        return "degenerate"
    if max(dist, vdist) < FIT_EXACT:
        return "fits"
    if min(dist, vdist) > FIT_NONE:
        return "cannot_fit"
    return "ambiguous"


def _complex_fit(fit: _Fit, rng, starts, scales) -> dict:
    """Search complex parameters with zero residual on the (real) path.

    The residual is holomorphic in the parameters, so the real Jacobian of
    ``(Re r, Im r)`` in ``(Re q, Im q)`` is ``[[Re J, -Im J], [Im J, Re J]]``.
    """
    n = fit.cm.n_free

    def res(z):
        r = fit(z[:n] + 1j * z[n:])
        return np.concatenate([r.real, r.imag])

    def jac(z):
        J = fit.jac(z[:n] + 1j * z[n:])
        return np.block([[J.real, -J.imag], [J.imag, J.real]])

    x0s = np.hstack([_starts(rng, starts, scales), _starts(rng, starts, scales)])
    hits = [x for x, r in _multistart(res, jac, x0s) if r < RESIDUAL_TOL]
    if not hits:
        return {"found": False, "starts": starts}
    z = min(hits, key=lambda x: np.abs(x[n:]).max())
    return {"found": True, "starts": starts, "max_imaginary": float(np.abs(z[n:]).max()),
            "solution": {k: [float(a), float(b)] for k, a, b in zip(fit.cm.free, z[:n], z[n:])}}


def _function_fit(cd, zero, S_off, f_src, rng, starts, scales, permute):
    """A parameter point whose residual equals the source's at off-manifold points, if found."""
    orders = list(permutations(range(cd.n_eq))) if permute else [tuple(range(cd.n_eq))]
    for order in orders:
        fit = _Fit(cd, zero, S_off, np.ones(len(S_off)), target=f_src[:, list(order)])
        for x, r in _multistart(fit, fit.jac, _starts(rng, starts, scales)):
            if r < RESIDUAL_TOL:
                return x
    return None
