"""Wrench data as a robot measures them: the contacts push, ``w = sum_i lambda_i W_i, lambda_i > 0``.

A force-torque model (:mod:`cas_plugin.geometry.wrench`) has the pose sensors, the wrench
sensors ``f_x .. m_z`` and, beside the pose equations, the minors of ``[W_1 .. W_k | w]``,
from which the multipliers ``lambda_i`` were eliminated.  The minors hold for every
``lambda`` of either sign, so generic points of that algebraic manifold include wrenches no
frictionless contact can exert (a pulling contact).  A robot's wrench sensor only ever sees
the pushing ones, so a path of such a model is simulated as the robot moves: a pose path on
the manifold of the pose equations alone and, at each of its points, the measured wrench
``w = sum_i lambda_i W_i(p_hat, s)`` with ``lambda_i`` drawn from :data:`LAMBDA_RANGE`.
That path must satisfy every equation of the model, minors included
(:func:`check_wrench_path`): a point that does not would mean a wrong elimination.

The contact wrenches are those of the lines of action the model carries (``wrenches``),
built by :func:`cas_plugin.geometry.wrench.wrench_of` -- the convention of the elimination
itself.  A model with wrench sensors but no lines of action (written by hand) cannot be
simulated so; it keeps generic points of its manifold, and :func:`wrench_sensing` says so.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import sympy

from cas_plugin.errors import ComputationError, ModelError
from cas_plugin.geometry.wrench import WRENCH_SENSORS, wrench_of
from cas_plugin.model.contact_model import ContactModel
from cas_plugin.numeric.compiled import CompiledModel

__all__ = [
    "LAMBDA_RANGE",
    "WRENCH_CHECK_TOL",
    "WrenchSensing",
    "check_wrench_path",
    "contact_wrench_values",
    "draw_multipliers",
    "measured_wrenches",
    "wrench_sensing",
]

# lambda_i uniform in [0.1, 2]: bounded away from 0 so that every contact pushes at every point
# (a vanishing lambda_i is the reading of the state without contact i, whose span may be
# smaller: not this state's data), and bounded above so that the wrench columns keep the scale
# of the pose columns (the path's spread is the unit of the fit distances)
LAMBDA_RANGE = (0.1, 2.0)
WRENCH_CHECK_TOL = 1e-8  # relative residual of an equation on the simulated wrench data


@dataclass(frozen=True)
class WrenchSensing:
    """How the wrench sensors of a model are simulated.

    Attributes
    ----------
    sensors : tuple of str
        The model's wrench sensors, in the order of the wrench components
        (:data:`~cas_plugin.geometry.wrench.WRENCH_SENSORS`).
    pose : ContactModel or None
        The pose model (the model without its wrench sensors and without the equations in
        them) whose manifold the pose path follows; None when the wrench readings cannot be
        simulated from lines of action and are generic points of the manifold instead.
    note : str
        What the result's notes say about the wrench data.
    """

    sensors: tuple[str, ...]
    pose: ContactModel | None
    note: str

    @property
    def simulated(self) -> bool:
        """The readings are ``sum_i lambda_i W_i`` (not generic points of the manifold)."""
        return self.pose is not None


def _generic(sensors, why: str) -> WrenchSensing:
    return WrenchSensing(tuple(sensors), None, (
        f"the wrench readings ({', '.join(sensors)}) are generic points of the model's "
        f"manifold, not sum_i lambda_i W_i with lambda_i >= 0: {why}; they include wrenches "
        "no frictionless contact exerts (pulling contacts)"))


@lru_cache(maxsize=256)
def wrench_sensing(model: ContactModel) -> WrenchSensing | None:
    """How ``model``'s wrench readings are simulated; None when it has no wrench sensor.

    Parameters
    ----------
    model : ContactModel

    Returns
    -------
    WrenchSensing or None

    Raises
    ------
    ModelError
        A line of action names a symbol that is neither a parameter nor a pose sensor.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "floor-ft", "sensors": ["z", "f_x", "f_y", "f_z", "m_x",
    ...     "m_y", "m_z"], "parameters": ["d"], "equations": ["z - d", "f_x", "f_y", "m_x", "m_y",
    ...     "m_z"], "wrenches": [{"force": [0, 0, 1], "point": [0, 0, "z"]}]})
    >>> w = wrench_sensing(m)
    >>> w.simulated, w.pose.sensors, w.pose.equations
    (True, ('z',), (-d + z,))
    """
    if model.wrenches:
        names = WRENCH_SENSORS[len(model.wrenches[0][0])]
    else:
        names = WRENCH_SENSORS[3 if "f_z" in model.sensors else 2]
    present = [n for n in names if n in model.sensors]
    if not present:
        return None  # a pose model (it may carry lines of action for its -ft model)
    if not model.wrenches:
        return _generic(present, "the model carries no lines of action of its contacts "
                                 "(wrenches:)")
    if len(present) < len(names):
        return _generic(present, f"the model has only some of the wrench sensors {names}")
    wrench = {sympy.Symbol(n) for n in names}
    pose_eqs = tuple(e for e in model.equations if not e.free_symbols & wrench)
    if not pose_eqs:
        return _generic(names, "no equation is free of the wrench sensors (no pose path)")
    known = {sympy.Symbol(v) for v in model.parameters + model.sensors} - wrench
    for i, line in enumerate(model.wrenches):
        stray = set().union(*(sympy.sympify(c).free_symbols for v in line for c in v)) - known
        if stray:
            raise ModelError("a line of action uses a symbol that is neither a parameter nor a "
                             "pose sensor", path=model.path, field=f"wrenches[{i}]",
                             value=str(sorted(stray, key=str)[0]))
    pose = replace(model, name=f"{model.name} (pose)", wrenches=(), equations=pose_eqs,
                   sensors=tuple(s for s in model.sensors if s not in names))
    low, high = LAMBDA_RANGE
    return WrenchSensing(names, pose, (
        f"wrench readings as a robot measures them: w = sum_i lambda_i W_i over the "
        f"{len(model.wrenches)} contact wrench(es) along a path of the pose equations, "
        f"lambda_i uniform in [{low:g}, {high:g}] (every contact pushes)"))


@lru_cache(maxsize=256)
def _wrench_fn(model: ContactModel, sensors: tuple[str, ...]):
    """A NumPy function of (parameters, sensors) returning every component of every W_i."""
    exprs = [c for line in model.wrenches for c in wrench_of(*line)]
    args = [sympy.Symbol(v) for v in model.parameters + sensors]
    return sympy.lambdify(args, exprs, modules="numpy", cse=True), len(exprs)


def contact_wrench_values(model: ContactModel, sensors, p, S) -> np.ndarray:
    """The contact wrenches ``W_i(p, s)`` at the points ``S``: ``(N, contacts, components)``.

    Parameters
    ----------
    model : ContactModel
        A model carrying lines of action (``wrenches``).
    sensors : sequence of str
        The columns of ``S`` (a superset of the model's sensors).
    p : ndarray
        The parameters, in the model's order.
    S : ndarray
        ``(N, len(sensors))`` sensor points.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "v", "sensors": ["x", "y"], "parameters": ["a"],
    ...     "equations": ["y - a"], "wrenches": [{"force": [0, 1], "point": ["x", "y"]}]})
    >>> contact_wrench_values(m, ("x", "y"), np.array([1.0]), np.array([[2.0, 1.0]])).tolist()
    [[[0.0, 1.0, 2.0]]]
    """
    fn, count = _wrench_fn(model, tuple(sensors))
    S = np.asarray(S, float)
    out = np.empty((count, len(S)))
    for i, v in enumerate(fn(*p, *S.T)):
        out[i] = v  # a constant component (a fixed normal) broadcasts over the points
    return out.T.reshape(len(S), len(model.wrenches), -1)


def draw_multipliers(rng, points: int, contacts: int) -> np.ndarray:
    """``(points, contacts)`` multipliers ``lambda_i``, independent, uniform in :data:`LAMBDA_RANGE`."""
    return rng.uniform(*LAMBDA_RANGE, (points, contacts))


def measured_wrenches(W: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
    """``w = sum_i lambda_i W_i`` per point: ``(N, components)`` from ``W`` ``(N, k, components)``.

    Examples
    --------
    >>> W = np.array([[[1.0, 0.0, 2.0], [0.0, 1.0, -1.0]]])
    >>> measured_wrenches(W, np.array([[0.5, 2.0]])).tolist()
    [[0.5, 2.0, -1.0]]
    """
    return np.einsum("nkc,nk->nc", W, multipliers)


def check_wrench_path(model: ContactModel, cm: CompiledModel, p, S) -> None:
    """Raise unless every equation of ``model`` vanishes (relative :data:`WRENCH_CHECK_TOL`) on ``S``.

    The residual of an equation is measured against ``1 + |dF/ds| (1 + |s|)``, the size of
    its terms at the point, as the path simulation measures the pose equations.

    Raises
    ------
    ComputationError
        Some equation (a minor, if the pose path is right) does not vanish on the simulated
        wrench data: the elimination of the multipliers would be wrong.
    """
    F = cm.f(p, S)
    size = 1.0 + np.linalg.norm(cm.f_s(p, S), axis=2) * (1.0 + np.abs(S).max(axis=1))[:, None]
    relative = np.abs(F) / size
    if not np.all(relative <= WRENCH_CHECK_TOL):
        point, eq = np.unravel_index(int(np.argmax(relative)), relative.shape)
        raise ComputationError(
            f"simulated wrench data of {model.name} (w = sum_i lambda_i W_i, lambda_i >= 0) do "
            f"not satisfy its equation {eq}: relative residual {relative[point, eq]:.3g} at "
            f"path point {point}", detail=f"equation: {model.equations[eq]}; the elimination "
            "of the multipliers (cas_plugin.geometry.wrench) or the lines of action are wrong")
