"""Least-squares fitting: multistart fits of stacked residuals, solution clusters and ranks.

A fit solves ``[w_i F(p, s_i); sqrt(N) H(p)] = 0`` in the free parameters with
:func:`scipy.optimize.least_squares` from many random starts
(:func:`multistart`); the zero-residual solutions are then grouped
(:func:`cluster`), and :func:`relation` tells how two residual functions relate
at the same sensor points (same function, permuted, scaled, or unrelated).
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares, leastsq

from cas_plugin.errors import ModelError
from cas_plugin.numeric.compiled import CompiledModel

__all__ = [
    "CLUSTER_TOL",
    "DEFAULT_STARTS",
    "RANK_TOL",
    "RELATION_TOL",
    "RESIDUAL_TOL",
    "ResidualFit",
    "SPARE_POINTS",
    "check_sizes",
    "cluster",
    "length_note",
    "multistart",
    "numeric_rank",
    "path_length_for",
    "path_weights",
    "random_starts",
    "refine",
    "relation",
]

DEFAULT_STARTS = 40
RESIDUAL_TOL = 1e-9  # rms of the weighted residual that counts as an exact fit
RANK_TOL = 1e-8  # singular values below RANK_TOL * largest count as zero
CLUSTER_TOL = 1e-6  # relative distance below which two solutions are the same
RELATION_TOL = 1e-7  # relative misfit below which residuals are related by a constant matrix
SPARE_POINTS = 5  # a path has at least (fitted parameters + SPARE_POINTS) points


def multistart(res, jac, x0s):
    """Run least squares from every start; returns (x, rms residual) per start."""
    out = []
    for x0 in x0s:
        if len(x0) == 0:  # nothing left to fit (every parameter held by a given condition)
            out.append((x0, float(np.sqrt(np.mean(res(x0) ** 2)))))
            continue
        n_rows = len(res(x0))
        try:
            if n_rows >= len(x0):
                x = _lmder(res, jac, x0, 200 * (len(x0) + 1))
            else:
                x = least_squares(res, x0, jac=jac, method="trf", xtol=1e-15, ftol=1e-15,
                                  gtol=1e-15, max_nfev=200 * (len(x0) + 1)).x
        except (ValueError, TypeError, np.linalg.LinAlgError, FloatingPointError):
            continue
        rms = float(np.sqrt(np.mean(res(x) ** 2))) if np.all(np.isfinite(x)) else np.nan
        if np.isfinite(rms):  # (least_squares refused a start whose residuals are not finite)
            out.append((x, rms))
    return out


def refine(res, jac, x):
    """One more least-squares run from ``x`` (a fresh trust region and evaluation budget).

    Examples
    --------
    >>> res = lambda u: np.array([u[0] - 2.0, 0.0])
    >>> jac = lambda u: np.array([[1.0], [0.0]])
    >>> refine(res, jac, np.array([5.0])).tolist()
    [2.0]
    """
    return _lmder(res, jac, x, 200 * (len(x) + 1))


def _lmder(res, jac, x0, max_nfev):
    """MINPACK's Levenberg-Marquardt (``lmder``) from ``x0``, called as
    ``least_squares(method="lm")`` calls it (scaling by the Jacobian's columns, ``diag=None``)
    but through :func:`scipy.optimize.leastsq`, without the per-evaluation wrappers that were a
    third of a fit's time.  MINPACK's "tolerance too small" exits are its normal end at
    these tolerances, not failures (``least_squares`` does not warn of them either)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        x, _ = leastsq(res, np.array(x0, dtype=float), Dfun=jac, ftol=1e-15, xtol=1e-15,
                       gtol=1e-15, maxfev=max_nfev, factor=100, diag=None)
    return np.atleast_1d(x)


def cluster(points: Sequence[np.ndarray]) -> list[np.ndarray]:
    """One representative per group of points closer than ``CLUSTER_TOL`` (relative), in order.

    Examples
    --------
    >>> [x.tolist() for x in cluster([np.array([1.0]), np.array([1.0 + 1e-9]), np.array([-1.0])])]
    [[1.0], [-1.0]]
    """
    reps: list[np.ndarray] = []
    for x in points:
        if not any(np.linalg.norm(x - r) <= CLUSTER_TOL * (1 + np.linalg.norm(r)) for r in reps):
            reps.append(x)
    return reps


def numeric_rank(sv) -> int:
    """The number of singular values ``sv`` (largest first) above ``RANK_TOL`` times the largest.

    Examples
    --------
    >>> numeric_rank([2.0, 1.0, 1e-12]), numeric_rank([])
    (2, 0)
    """
    sv = np.asarray(sv)
    return int(np.sum(sv > RANK_TOL * sv[0])) if len(sv) and sv[0] > 0 else 0


class ResidualFit:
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
        # the points stay fixed while the parameters move: their sensor coefficients once
        self._at = cm.at_points(S)

    def __call__(self, u):
        p = self.cm.with_free(self.base, u)
        return np.concatenate([((self._at.f(p) - self.target) * self.w[:, None]).ravel(),
                               self.hw * self._at.h(p)])

    def jac(self, u):
        p = self.cm.with_free(self.base, u)
        n = self.cm.n_free
        return np.vstack([(self._at.f_p(p) * self.w[:, None, None]).reshape(-1, n),
                          self.hw * self._at.h_p(p)])


def path_weights(cm: CompiledModel, p, S) -> np.ndarray:
    """``1 / |dF/ds|`` per point: residual rows become first-order distances in sensor space."""
    g = np.linalg.norm(cm.f_s(p, S).reshape(len(S), -1), axis=1)
    return 1.0 / np.maximum(g, 1e-12)


def random_starts(rng, count, scales) -> np.ndarray:
    scales = np.asarray(scales, float)
    return rng.uniform(-1.0, 1.0, (count, len(scales))) * scales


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


def path_length_for(requested: int, cm: CompiledModel) -> int:
    """The paper's "sensor path of sufficient length": at least the fitted parameters + spare."""
    return max(requested, cm.n_free + SPARE_POINTS)


def length_note(requested, used, cm) -> str:
    """The note saying that a path was lengthened from ``requested`` to ``used`` points."""
    return (f"path length raised from {requested} to {used}: {cm.n_free} parameters need at "
            f"least {cm.n_free + SPARE_POINTS} points to be excited and cross-validated")


def check_sizes(path_length, starts):
    """Raise :class:`~cas_plugin.errors.ModelError` unless both counts are positive."""
    if path_length < 1 or starts < 1:
        raise ModelError("path length and start count must be positive",
                         field="path_length/starts", value=(path_length, starts),
                         hint="e.g. --path-length 40 --starts 40")

