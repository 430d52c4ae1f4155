"""Numeric identifiability evidence: a model fitted to its own simulated path from many starts.

The zero-residual solutions form one cluster (global), several (local) or a
continuum (unidentifiable: the Jacobian of the stacked residuals
``[F(p, s_i); H(p)]`` has rank below the number of unknowns).  Two levels are
reported: what sensor data show (zero sets), and the *same-function* level --
solutions whose residual equals ``F(p_hat, s)`` at random sensor points off the
manifold -- which is what the paper's Definition 4 decides.

The robotics baseline of the paper's introduction -- singular values and the
condition number of the parameter Jacobian at ``p_hat``, "identifiable when the
condition number is below 100" (its ref. [5]) -- is reported beside, labelled as
local evidence: it depends on scaling and says nothing about other solutions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from cas_plugin.engine.results import Identifiability, Record
from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import ContactModel
from cas_plugin.numeric.compiled import CompiledModel, compile_model
from cas_plugin.numeric.fitting import (CLUSTER_TOL, DEFAULT_STARTS, RELATION_TOL, RESIDUAL_TOL, ResidualFit,
                                        check_sizes, cluster, length_note, multistart, numeric_rank,
                                        path_length_for, path_weights, random_starts, relation)
from cas_plugin.numeric.records import RunSettings
from cas_plugin.numeric.simulation import (DEFAULT_PATH_LENGTH, off_manifold_points, parameter_values,
                                           simulate_path)
from cas_plugin.numeric.wrench_data import wrench_sensing

__all__ = [
    "CONDITION_RULE",
    "NULL_TOL",
    "NumericIdentifiability",
    "NumericLevel",
    "identifiability_evidence",
]

CONDITION_RULE = 100.0  # paper ref. [5]: condition number below 100 -> locally identifiable
NULL_TOL = 1e-6  # a parameter moves along the null space if its component exceeds this


@dataclass(frozen=True)
class NumericLevel(Record):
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
class NumericIdentifiability(RunSettings):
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
    paper's ref. [5] rule (condition number < 100): local evidence only.  The
    settings (:class:`~cas_plugin.numeric.records.RunSettings`) give the path
    length actually used.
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
    rejected_points: int
    solved_sensors: list[str]
    best_residual: float | None
    notes: list[str] = field(default_factory=list)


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
    check_sizes(path_length, starts)
    cm = compile_model(model)
    if cm.n_free == 0:
        raise ModelError("the model has no unknown parameter", path=model.path, field="known")
    values = parameter_values(model, p_hat, seed)
    p = cm.vector(values)
    requested, path_length = path_length, path_length_for(path_length, cm)
    path = simulate_path(model, values, path_length, seed=seed, compiled=cm)
    rng = np.random.default_rng([seed, 11])
    S_off = off_manifold_points(cm, rng)
    f_hat = cm.f(p, S_off)
    data = ResidualFit(cm, p, path.points, path_weights(cm, p, path.points))
    func = ResidualFit(cm, p, S_off, np.ones(len(S_off)), target=f_hat)
    u_hat = p[cm.free_index]
    scales = 2.0 * np.maximum(1.0, np.abs(u_hat))
    runs = multistart(data, data.jac, random_starts(rng, starts, scales))
    accepted = [x for x, r in runs if r < RESIDUAL_TOL]
    kinds = [relation(f_hat, cm.f(cm.with_free(p, x), S_off))["kind"] for x in accepted]
    same = [x for x, k in zip(accepted, kinds) if k == "identical"]
    if numeric_rank(_sv(data, u_hat)) < numeric_rank(_sv(func, u_hat)):
        # the data solutions fill a continuum on which the same-function solutions are isolated
        # points no random start hits: search those directly, as the coefficient test does
        same += [x for x, r in multistart(func, func.jac, random_starts(rng, starts, scales))
                 if r < RESIDUAL_TOL]
    data_level, data_null = _level(cm, p, data, u_hat, accepted)
    coef_level, _ = _level(cm, p, func, u_hat, same)
    excess = _excess(cm, p, S_off, f_hat, data_null, data_level.dimension - coef_level.dimension)
    others = cluster([x for x, k in zip(accepted, kinds) if k != "identical"])
    twins = [{"solution": dict(zip(cm.free, map(float, x))),
              **relation(f_hat, cm.f(cm.with_free(p, x), S_off))} for x in others[:20]]
    notes = [] if path_length == requested else [length_note(requested, path_length, cm)]
    sensing = wrench_sensing(model)
    if sensing is not None:  # how the wrench readings were made: lambda_i >= 0, or not
        notes.append(sensing.note)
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


def _sv(fit: ResidualFit, x) -> np.ndarray:
    return np.linalg.svd(fit.jac(x), compute_uv=False)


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


def _level(cm: CompiledModel, p, fit: ResidualFit, u_hat,
           solutions) -> tuple[NumericLevel, np.ndarray]:
    """Rank at p_hat, continuum test, clusters and per-parameter verdicts for one fit."""
    n = len(u_hat)
    _, sv, vt = np.linalg.svd(fit.jac(u_hat))
    rank = numeric_rank(sv)
    null = vt[rank:].T  # basis of the tangent space of the solution set at p_hat
    notes, confirmed, verdict = [], None, None
    isolated = [x for x in solutions if numeric_rank(np.linalg.svd(fit.jac(x), compute_uv=False)) == n]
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
    reps = cluster([u_hat] + (isolated if rank == n else list(solutions)))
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


def _null_vector(fit: ResidualFit, x) -> np.ndarray:
    return np.linalg.svd(fit.jac(x))[2][-1]


def _continuum(fit: ResidualFit, x, v) -> bool:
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
    return Identifiability.GLOBALLY if len(cluster(values)) == 1 else Identifiability.LOCALLY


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


