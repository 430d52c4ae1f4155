"""Composition: the model of every contact state, built from its principal contacts.

A state with one contact uses the catalogue model itself, so that its verdicts
come straight from the theorem base.  A state with several contacts combines
their equations into one :class:`~cas_plugin.model.contact_model.ContactModel` (one equation
per contact): a parameter shared as task parameter ``t`` is called ``t`` in the
combined model, a private parameter keeps its name unless another contact of the
state uses it (then it gets the contact's number, ``p3_2``).  Renaming and
fixing are SymPy substitutions of symbols; no text is evaluated.

A sensor that the task does not measure is held at a known constant: an angle
``a`` becomes the known pair ``held_cos_a, held_sin_a`` on the unit circle, a
position ``x`` the known parameter ``held_x``.  These are task parameters
shared by every state, so they are equal in every pair test.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import sympy

from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import ContactModel
from cas_plugin.paths import display_path
from cas_plugin.task.spec import ANGLES, SENSORS, StateSpec, Task

__all__ = ["ComposedState", "compose_state", "compose_task", "held_parameters",
           "known_task_parameters"]


@dataclass(frozen=True)
class ComposedState:
    """One state with its models and the naming of its parameters.

    Attributes
    ----------
    spec : StateSpec
    model : ContactModel
        The model used in pair tests (a catalogue model when the state has one
        unchanged contact).
    ident_model : ContactModel
        ``model`` with every known parameter declared known (identifiability, and pair tests
        with a parameter known in one state only: :func:`~cas_plugin.task.decisions.pair_models`).
    local : tuple of dict
        Per contact: model parameter -> name in ``model`` (fixed ones omitted).
    task_of : dict
        Name in ``model`` -> task parameter, for shared and held parameters.
    origin : dict
        Name in ``model`` -> ``(contact index, model parameter)``; held sensors
        give ``(None, sensor)``.
    known : tuple of str
        Names in ``model`` known to the estimator.
    spans : tuple of (int, int)
        Per contact: the slice of ``model.equations`` that are its equations.
    """

    spec: StateSpec
    model: ContactModel
    ident_model: ContactModel
    local: tuple
    task_of: dict
    origin: dict
    known: tuple
    spans: tuple = ()

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def composed(self) -> bool:
        """Whether ``model`` was built here (not a library model used as it is)."""
        return len(self.spec.contacts) != 1 or self.model.name != self.spec.contacts[0].model

    def local_of(self, task_param: str) -> str | None:
        """The name of task parameter ``task_param`` in this state's model, if it occurs."""
        for name, t in self.task_of.items():
            if t == task_param:
                return name
        return None


def held_parameters(task: Task) -> dict[str, tuple[str, ...]]:
    """Sensor -> the known task parameters that hold it (angles: a cos/sin pair)."""
    angles = ANGLES[task.dimension]
    return {s: ((f"held_cos_{s}", f"held_sin_{s}") if s in angles else (f"held_{s}",))
            for s in task.held_sensors}


def known_task_parameters(task: Task) -> set[str]:
    """Task parameters known to the estimator: declared known, or known in a library model."""
    known = set(task.known)
    for state in task.states:
        for c in state.contacts:
            model = task.registry.load(c.model)
            known |= {t for p, t in c.shared.items() if p in model.known}
    for names in held_parameters(task).values():
        known |= set(names)
    return known


def compose_task(task: Task) -> list[ComposedState]:
    """The composed model of every state of ``task``, in file order.

    Examples
    --------
    >>> from cas_plugin.task.spec import task_from_mapping
    >>> t = task_from_mapping({"name": "t", "dimension": 2, "states": [
    ...     {"name": "two", "contacts": [{"model": "paper-A"}, {"model": "paper-A",
    ...                                   "shared": {"p1": "e1"}}]}]})
    >>> s = compose_task(t)[0]
    >>> s.model.name, len(s.model.equations), s.model.parameters
    ('t.two', 2, ('p1', 'p2_1', 'p3_1', 'p4_1', 'p5_1', 'e1', 'p2_2', 'p3_2', 'p4_2', 'p5_2'))
    """
    known = known_task_parameters(task)
    return [compose_state(task, s, known) for s in task.states]


def _where(task: Task, state: StateSpec, k: int | None = None) -> str:
    i = [s.name for s in task.states].index(state.name)
    return f"states[{i}]" + (f".contacts[{k}]" if k is not None else "")


def _local_names(task, state, models) -> list[dict]:
    single = len(state.contacts) == 1
    shared_names = {t for c in state.contacts for t in c.shared.values()}
    count: dict[str, int] = {}
    for c, m in zip(state.contacts, models):
        for p in m.parameters:
            if p not in c.shared and p not in c.fixed:
                count[p] = count.get(p, 0) + 1
    taken = set(shared_names)
    maps = []
    for k, (c, m) in enumerate(zip(state.contacts, models)):
        names = {}
        for p in m.parameters:
            if p in c.fixed:
                continue
            if single:
                names[p] = p  # a single contact keeps its model: base look-ups by hash
                continue
            if p in c.shared:
                names[p] = c.shared[p]
                continue
            name = p if count[p] == 1 and p not in shared_names else f"{p}_{k + 1}"
            while name in taken:
                name += "_"
            taken.add(name)
            names[p] = name
        maps.append(names)
    return maps


def compose_state(task: Task, state: StateSpec, known_task: set[str] | None = None
                  ) -> ComposedState:
    """The models of one state (see the module docstring).

    Raises
    ------
    ModelError
        A fixed value violates a constraint, a parameter vanishes, an equation loses
        every measured sensor, or a held sensor enters other than through sin/cos.
    """
    known_task = known_task_parameters(task) if known_task is None else known_task
    models = [task.registry.load(c.model) for c in state.contacts]
    maps = _local_names(task, state, models)
    held = held_parameters(task)
    hold = _hold_rule(task, held)
    equations, constraints, quantities, wrenches = [], [], [], []
    touching = []  # (feature label, frame, components) of each touching held vertex
    params, task_of, origin, known, spans = [], {}, {}, set(), []
    for k, (c, m, names) in enumerate(zip(state.contacts, models, maps)):
        spans.append((len(equations), len(equations) + len(m.equations)))
        rule = {sympy.Symbol(p): sympy.Symbol(n) for p, n in names.items() if p != n}
        rule.update({sympy.Symbol(p): sympy.Rational(v.numerator, v.denominator)
                     for p, v in c.fixed.items()})
        sub = (lambda e: e.xreplace(rule)) if rule else (lambda e: e)
        where = _where(task, state, k)
        for i, e in enumerate(m.equations):
            equations.append(_held(hold(sub(e)), task, where, c.model, i))
        for h in m.constraints:
            _add_constraint(constraints, sub(h), where, c)
        if task.wrench:
            wrenches += _lines_of_action(m, lambda e: hold(sub(e)), task, where)
        for q, comps in m.quantities:
            _add_quantity(quantities, q, tuple(sub(x) for x in comps), k, len(models))
            if q.startswith("obj_vertex_in_"):
                touching.append((_feature_label(c, k), q[len("obj_vertex_in_"):],
                                 tuple(sub(x) for x in comps)))
        for p, n in names.items():
            if n not in params:
                params.append(n)
                origin[n] = (k, p)
            if p in c.shared:
                task_of[n] = c.shared[p]
                if c.shared[p] in known_task:
                    known.add(n)
            if p in c.known or p in m.known:
                known.add(n)
    for sensor, names in held.items():
        symbols = set().union(*(e.free_symbols for e in equations))
        if any(sympy.Symbol(n) in symbols for n in names):
            for n in names:
                if n in params:
                    raise ModelError("a model parameter has the name of a held sensor value",
                                     path=task.path, field=_where(task, state), value=n,
                                     hint="rename the model parameter")
                params.append(n)
                task_of[n], origin[n] = n, (None, sensor)
                known.add(n)
            if len(names) == 2:
                constraints.append(sympy.Symbol(names[0]) ** 2 + sympy.Symbol(names[1]) ** 2 - 1)
    for name, comps in _held_geometry(touching):
        _add_quantity(quantities, name, comps, 0, len(models))
    params, constraints = _drop_unseen_shared(params, equations, constraints, task_of, origin,
                                              known)
    sensors = [s for s in SENSORS[task.dimension]
               if s in task.sensors and any(s in m.sensors for m in models)]
    model = _state_model(task, state, models, maps, sensors, params, equations, constraints,
                         quantities, known)
    if task.wrench:
        model = _force_torque(model, wrenches)
    ident_known = tuple(p for p in model.parameters if p in known)
    ident = model if set(ident_known) == set(model.known) else replace(
        model, known=ident_known, name=f"{task.name}.{state.name}.identify")
    return ComposedState(spec=state, model=model, ident_model=ident, local=tuple(maps),
                         task_of=task_of, origin=origin, known=ident_known, spans=tuple(spans))


def _lines_of_action(model, sub, task, where) -> list:
    """The lines of action of one contact model, in the state's names."""
    if not model.wrenches:
        raise ModelError(f"model {model.name} carries no lines of action of its contacts, so "
                         "the wrench it transmits is unknown", path=task.path,
                         field=f"{where}.model", value=model.name,
                         hint="use catalogue models (built from geometry), or add wrenches: "
                              "[{force: [...], point: [...]}] to the model file")
    return [tuple(tuple(sub(x) for x in v) for v in line) for line in model.wrenches]


def _force_torque(model, wrenches) -> ContactModel:
    """The state sensed by pose and a wrist force-torque sensor (multipliers eliminated)."""
    from cas_plugin.geometry.wrench import force_torque

    # "-ft" also on composed states: the same task with a sensor added (a remedy) must not
    # reuse the names of its pose-only models
    return force_torque(replace(model, wrenches=tuple(wrenches)), name=f"{model.name}-ft",
                        allow_full=True)


def _drop_unseen_shared(params, equations, constraints, task_of, origin, known):
    """``params`` and ``constraints`` without the shared parameters no equation holds.

    The fixed values of a state can take a shared quantity out of all its equations (the
    contacts on the bottom of a hole involve neither the hole's horizontal position nor its
    yaw): the state then does not observe it, exactly as it does not observe the task
    parameters of contacts it lacks, and a unit circle of such parameters alone goes with
    them.  A private parameter that vanishes stays an error (``_state_model``).
    """
    seen = set().union(*(e.free_symbols for e in equations))
    shared = {p for p in params if p in task_of and origin[p][0] is not None}
    unseen = {sympy.Symbol(p) for p in shared} - seen
    kept = [h for h in constraints if not h.free_symbols <= unseen]
    used = seen.union(*(h.free_symbols for h in kept))
    gone = {p for p in shared if sympy.Symbol(p) not in used}
    for p in gone:
        del task_of[p], origin[p]
        known.discard(p)
    return [p for p in params if p not in gone], kept


def _state_model(task, state, models, maps, sensors, params, equations, constraints,
                 quantities, known) -> ContactModel:
    single = models[0] if len(models) == 1 else None
    if single is not None and not state.contacts[0].fixed and set(sensors) == set(single.sensors):
        return single
    used = set().union(*(e.free_symbols for e in equations + constraints))
    for p in params:
        if sympy.Symbol(p) not in used:
            raise ModelError("after fixing, a parameter appears in no equation or constraint",
                             path=task.path, field=_where(task, state), value=p,
                             hint="fix it as well, or fix fewer parameters")
    lib_known = {n for c, m, names in zip(state.contacts, models, maps)
                 for p, n in names.items() if p in m.known}
    title = " + ".join(m.title or m.name for m in models)
    return ContactModel(
        name=f"{task.name}.{state.name}", sensors=tuple(sensors),
        angles=tuple(s for s in sensors if s in ANGLES[task.dimension]),
        parameters=tuple(params), equations=tuple(equations), constraints=tuple(constraints),
        quantities=tuple(quantities), known=tuple(p for p in params if p in lib_known),
        title=f"{state.title or state.name}: {title}"[:300],
        description=f"State {state.name} of task {task.name}: "
                    + "; ".join(f"contact {k + 1} = {c.model}"
                                + (f" (shared {c.shared})" if c.shared else "")
                                + (f" (fixed {dict((p, str(v)) for p, v in c.fixed.items())})"
                                   if c.fixed else "")
                                for k, c in enumerate(state.contacts)),
        source="composed by cas_plugin.task from "
               + (display_path(task.path) if task.path else task.name))


def _hold_rule(task: Task, held: dict):
    if not held:
        return lambda e: e
    rule = {}
    for sensor, names in held.items():
        s = sympy.Symbol(sensor)
        if len(names) == 2:
            rule[sympy.cos(s)] = sympy.Symbol(names[0])
            rule[sympy.sin(s)] = sympy.Symbol(names[1])
        else:
            rule[s] = sympy.Symbol(names[0])
    return lambda e: e.xreplace(rule)


def _held(expr, task, where, model_name, i):
    left = {str(s) for s in expr.free_symbols} & set(task.held_sensors)
    if left:
        raise ModelError(f"held sensor {sorted(left)[0]!r} enters model {model_name} other "
                         "than through sin/cos", path=task.path, field=where,
                         value=f"equations[{i}]", hint="measure this sensor (task `sensors`)")
    sensors = {str(s) for s in expr.free_symbols} & set(task.sensors)
    if not sensors:
        raise ModelError(f"equation {i} of model {model_name} involves no measured sensor",
                         path=task.path, field=where, value=str(expr),
                         hint=f"measured sensors: {', '.join(task.sensors)}")
    return expr


def _add_constraint(out: list, h, where, contact) -> None:
    h_exp = sympy.expand(h)
    if h_exp == 0:
        return  # the fixed values satisfy it identically
    if not h_exp.free_symbols:
        raise ModelError("the fixed values violate a constraint of the model",
                         field=f"{where}.fixed", value={k: str(v) for k, v in
                                                        contact.fixed.items()},
                         hint=f"the constraint becomes {h_exp} = 0")
    if all(sympy.expand(g - h_exp) != 0 for g in out):
        out.append(h_exp if contact.fixed else h)


def _feature_label(contact, k) -> str:
    """A short name-safe label of a contact's held vertex (``cube.a`` -> ``a``)."""
    text = str(contact.features.get("vertex", "")).rpartition(".")[2]
    text = "".join(ch if ch.isalnum() else "_" for ch in text).strip("_")
    return text if text and text[0].isalpha() else f"v{k + 1}"


def _held_geometry(touching) -> list[tuple[str, tuple]]:
    """What several touching vertices of the held object span, as quantities.

    Several contacts of one state are never observed apart (the sensor path stays on their
    common manifold), so what the data can fix is often the geometry the vertices span
    rather than the vertices: the direction of the edge through two of them, the normal of
    the plane through three (identifiable as directions, up to scale).
    """
    points, seen = [], set()
    for label, frame, comps in touching:
        key = tuple(str(sympy.expand(c)) for c in comps)
        if key not in seen:
            seen.add(key)
            points.append((label, frame, comps))
    if len(points) < 2 or len({frame for _, frame, _ in points}) != 1:
        return []
    frame = points[0][1]
    (la, _, a), (lb, _, b) = points[0], points[1]
    u = tuple(sympy.expand(y - x) for x, y in zip(a, b))  # expanded: a model file round-trips
    out = [(f"obj_edge_{la}_{lb}_direction_in_{frame}", u)]
    if len(points) >= 3 and len(a) == 3:
        lc, _, c = points[2]
        v = tuple(y - x for x, y in zip(a, c))
        normal = tuple(sympy.expand(c) for c in (u[1] * v[2] - u[2] * v[1],
                                                 u[2] * v[0] - u[0] * v[2],
                                                 u[0] * v[1] - u[1] * v[0]))
        out.append((f"obj_plane_{la}_{lb}_{lc}_normal_in_{frame}", normal))
    return out


def _add_quantity(out: list, name, comps, k, n_contacts) -> None:
    if all(not c.free_symbols for c in comps):
        return
    for _, other in out:
        if len(other) == len(comps) and all(sympy.expand(a - b) == 0
                                            for a, b in zip(other, comps)):
            return
    taken = {q for q, _ in out}
    label = name if name not in taken else f"{name}_{k + 1}"
    while label in taken:
        label += "_"
    out.append((label, comps))
