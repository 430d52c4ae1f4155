"""Simulated sensor data: random parameter points, sensor points and connected sensor paths.

A model is simulated as a robot would see it -- a path of sensor points ``s_i``
on the contact manifold ``F(p_hat, s) = 0`` -- with the parameters ``p_hat``
drawn from the engine's sampler (a random rational point on the constraint
set).  A force-torque model's wrench readings are what its contacts exert along
a path of its pose equations (:mod:`cas_plugin.numeric.wrench_data`).  Random
sensor points *off* every manifold are where two residual functions are
compared (:func:`off_manifold_points`).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping

import numpy as np
from scipy.optimize import least_squares

from cas_plugin.algebra.polys import Ring
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.errors import ComputationError, ModelError
from cas_plugin.model.contact_model import ContactModel
from cas_plugin.numeric.compiled import CompiledModel, compile_model
from cas_plugin.numeric.wrench_data import (LAMBDA_RANGE, WrenchSensing, check_wrench_path,
                                            contact_wrench_values, draw_multipliers, measured_wrenches,
                                            wrench_sensing)

__all__ = [
    "ANGLE_MARGIN",
    "DEFAULT_PATH_LENGTH",
    "MAX_SOLVED",
    "OFF_POINTS",
    "PATH_STEP",
    "PATH_SUBSTEPS",
    "POSITION_RANGE",
    "SensorPath",
    "off_manifold_points",
    "parameter_values",
    "sample_parameters",
    "share_paths",
    "simulate_path",
]

DEFAULT_PATH_LENGTH = 40
POSITION_RANGE = 2.0  # free position sensors are drawn uniformly from [-2, 2]
ANGLE_MARGIN = 0.05  # reject angles with |cos| or |sin| below this (gimbal lock, axis poses)
MAX_SOLVED = 25.0 * POSITION_RANGE  # a solved position farther out makes a badly scaled path
OFF_POINTS = 24  # random off-manifold points at which two residual functions are compared
PATH_STEP = 1.0  # standard deviation of a path step (position units and radians) ...
PATH_SUBSTEPS = 5  # ... walked in this many substeps, each solved from the last
NEWTON_STEPS = 12  # Newton steps of a placement before Levenberg-Marquardt takes over
PATH_CACHE_SIZE = 1024  # simulated paths (and failures) kept per process, see simulate_path
_PATHS: OrderedDict = OrderedDict()
_SHARED: list = []  # [mapping] while worker processes share their paths (share_paths)


def share_paths(store) -> None:
    """Look paths up in (and add them to) ``store`` too; ``None`` stops sharing.

    ``store`` is a mapping shared by worker processes (a ``multiprocessing`` manager's
    dict): a path one worker simulated is not simulated again by another.  A path is the
    same wherever it is computed (it depends only on its key), so sharing changes no result.
    """
    _SHARED[:] = [] if store is None else [store]


def _shared_key(model: ContactModel, key) -> str:
    """The key of a path in a shared store: plain text, the model by its name and content."""
    _, sensors, angle_index, p, length, seed, data = key
    return repr((model.name, tuple(map(str, model.equations)), tuple(map(str, model.parameters)),
                 sensors, angle_index, p.hex(), length, seed, data))


def _data_kind(model: ContactModel) -> tuple:
    """How the path's readings are made, as plain text: part of every path key.

    The model's name and equations do not say it (the shared store keys by text): the same
    equations with and without lines of action, or with other ones, give other wrench data.
    """
    sensing = wrench_sensing(model)
    if sensing is None or not sensing.simulated:
        return ("manifold",)
    return ("wrench", LAMBDA_RANGE, tuple(str(line) for line in model.wrenches))


def _from_store(model, key):
    try:
        found = _SHARED[0].get(_shared_key(model, key)) if _SHARED else None
    except Exception:  # noqa: BLE001 -- the store is a cache: without it, simulate
        return None
    if found is None:
        return None
    if found[0] == "path":
        for array in (found[1].points, found[1].multipliers):
            if array is not None:
                array.setflags(write=False)
        return found[1]
    return ComputationError(found[1], detail=found[2])


def _to_store(model, key, hit) -> None:
    if not _SHARED:
        return
    value = ("path", hit) if isinstance(hit, SensorPath) else ("error", str(hit), hit.detail)
    try:
        _SHARED[0][_shared_key(model, key)] = value
    except Exception:  # noqa: BLE001 -- the store is a cache: a lost entry is simulated again
        pass


@dataclass(frozen=True)
class SensorPath:
    """Sensor points on a contact manifold (rows of ``points`` follow ``sensors``).

    ``multipliers`` (wrench data only, else None): the ``lambda_i`` of each point's measured
    wrench ``sum_i lambda_i W_i``, one row per point, one column per contact.
    """

    sensors: tuple[str, ...]
    points: np.ndarray
    rejected: int
    solved: tuple[str, ...]
    multipliers: np.ndarray | None = None

    def rows(self, start: int, stop: int) -> "SensorPath":
        """The points ``start:stop`` (and their multipliers) as a path of their own."""
        lam = None if self.multipliers is None else self.multipliers[start:stop]
        return SensorPath(self.sensors, self.points[start:stop], self.rejected, self.solved, lam)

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
    J = cm.f_s_at(p, s)
    sv = np.linalg.svd(J, compute_uv=False)
    if sv[0] < 1e-8 or sv[-1] < 1e-4 * sv[0]:
        return False
    return float(np.max(np.abs(cm.f_at(p, s)))) <= 1e-10 * (1 + sv[0] * (1 + np.abs(s).max()))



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
    solved = list(plans[0][0])
    for j in range(1, PATH_SUBSTEPS + 1):
        s = prev + (target - prev) * (j / PATH_SUBSTEPS)
        s[solved] = cur[solved]  # the solved sensors start from the last substep's root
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


def _newton(res, jac, x0, steps: int = NEWTON_STEPS):
    """A root of ``res`` near ``x0`` (residual below 1e-12) by Newton's method, else None.

    It stops as soon as a step fails to shrink the residual: then the start is not in the
    root's basin, and the caller's Levenberg-Marquardt search takes over.
    """
    x = np.array(x0, dtype=float)
    r = res(x)
    size = np.max(np.abs(r)) if np.all(np.isfinite(r)) else np.inf
    for _ in range(steps):
        if size < 1e-12:
            return x
        try:
            dx = np.linalg.lstsq(jac(x), -r, rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        x = x + dx
        r = res(x)
        new = np.max(np.abs(r)) if np.all(np.isfinite(r)) else np.inf
        if not new < size:
            return None
        size = new
    return x if size < 1e-12 else None


def _place(cm: CompiledModel, p, s, plans, rng, restarts: bool = True):
    for combo, affine in plans:
        idx = list(combo)
        trial = s.copy()
        if affine:
            # F is affine in these positions: one linear solve puts the point on the manifold
            trial[idx] = 0.0
            A = cm.f_s_at(p, trial)[:, idx]
            if np.linalg.cond(A) > 1e6:
                continue
            trial[idx] = np.linalg.solve(A, -cm.f_at(p, trial))
        else:
            def res(x):
                t = trial.copy()
                t[idx] = x
                return cm.f_at(p, t)

            def jac(x):
                t = trial.copy()
                t[idx] = x
                return cm.f_s_at(p, t)[:, idx]

            span = np.array([np.pi if i in cm.angle_index else POSITION_RANGE for i in idx])
            # Newton from the start first: a path substep starts next to its root, where it
            # converges in a few steps at a fraction of least_squares' cost per call
            x = _newton(res, jac, trial[idx])
            for attempt in range(4 if restarts else 1):
                if x is not None:
                    break
                x0 = trial[idx] if attempt == 0 else rng.uniform(-span, span)
                sol = least_squares(res, x0, jac=jac, method="lm", xtol=1e-15, ftol=1e-15,
                                    gtol=1e-15)
                if np.max(np.abs(sol.fun)) < 1e-12:
                    x = sol.x
            if x is None:
                continue
            trial[idx] = x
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

    A force-torque model that carries its lines of action (``model.wrenches``) is simulated
    as its robot measures it: the path follows its pose equations alone, and each point's
    wrench is ``sum_i lambda_i W_i`` with random ``lambda_i`` in
    :data:`~cas_plugin.numeric.wrench_data.LAMBDA_RANGE` (``SensorPath.multipliers``), drawn
    from the path's random generator; every equation, the minors included, is then checked
    on it (:func:`~cas_plugin.numeric.wrench_data.check_wrench_path`).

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
    # a path depends only on these (not on which parameters a caller fits): the same source
    # path serves every pair it is part of, and a failure is not searched for again
    key = (model, cm.sensors, tuple(cm.angle_index), p.tobytes(), length, seed, _data_kind(model))
    hit = _PATHS.get(key)
    if hit is None:
        hit = _from_store(model, key)
        if hit is None:
            try:
                hit = _simulate(model, cm, p, length, seed)
            except ComputationError as exc:
                hit = exc
            _to_store(model, key, hit)
        _PATHS[key] = hit
        if len(_PATHS) > PATH_CACHE_SIZE:
            _PATHS.popitem(last=False)
    else:
        _PATHS.move_to_end(key)
    if isinstance(hit, ComputationError):
        raise hit.with_traceback(None)
    return hit


def _simulate(model: ContactModel, cm: CompiledModel, p, length: int, seed: int) -> SensorPath:
    """The path of ``simulate_path``: wrench data when the model can make them, else a walk."""
    rng = np.random.default_rng([seed, 7])
    sensing = wrench_sensing(model)
    if sensing is not None and sensing.simulated:
        return _wrench_path(model, cm, sensing, p, length, rng)
    return _walk(model, cm, p, length, rng)


def _wrench_path(model: ContactModel, cm: CompiledModel, sensing: WrenchSensing, p,
                 length: int, rng) -> SensorPath:
    """A walk on the pose equations, then the measured wrenches ``sum_i lambda_i W_i``.

    The pose walk uses the same generator first, so the robot's motion is the pose model's
    path of the same seed; the multipliers follow from it, one independent row per point.
    """
    pose_sensors = tuple(s for s in cm.sensors if s not in sensing.sensors)
    angles = [cm.sensors[i] for i in cm.angle_index]
    pose = _walk(sensing.pose, compile_model(sensing.pose, pose_sensors, angles), p, length, rng)
    S = np.zeros((length, cm.n_sensors))
    S[:, [cm.sensors.index(s) for s in pose_sensors]] = pose.points
    lam = draw_multipliers(rng, length, len(model.wrenches))
    W = contact_wrench_values(model, cm.sensors, p, S)  # free of the wrench columns (still 0)
    S[:, [cm.sensors.index(s) for s in sensing.sensors]] = measured_wrenches(W, lam)
    check_wrench_path(model, cm, p, S)
    for array in (S, lam):
        array.setflags(write=False)  # shared by every caller of the cache
    return SensorPath(cm.sensors, S, pose.rejected, pose.solved, lam)


def _walk(model: ContactModel, cm: CompiledModel, p, length: int, rng) -> SensorPath:
    """``length`` connected regular points of ``F(p, s) = 0`` (see :func:`simulate_path`)."""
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
    points = np.array(points)
    points.setflags(write=False)  # shared by every caller of the cache
    return SensorPath(cm.sensors, points, rejected, solved_names)


def off_manifold_points(cm: CompiledModel, rng, count: int = OFF_POINTS) -> np.ndarray:
    """Random sensor points, not on any manifold: where two functions are compared."""
    return np.array([_draw(cm, rng) for _ in range(count)])


def parameter_values(model: ContactModel, p_hat, seed) -> dict[str, float]:
    """Every parameter of ``model`` as a float: from ``p_hat``, else sampled with ``seed``.

    Parameters
    ----------
    model : ContactModel
    p_hat : mapping or None
        Values (floats, Fractions or fraction strings such as ``"-3/5"``); None
        for :func:`sample_parameters` at ``seed``.
    seed : int

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "l", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a*x - 1"]})
    >>> parameter_values(m, {"a": "-3/5"}, 0)
    {'a': -0.6}
    """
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

