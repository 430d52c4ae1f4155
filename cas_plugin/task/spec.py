"""Task files: the contact states of a task, their principal contacts and transitions.

A task file (YAML) reads::

    name: fig3-vertex-two-faces
    dimension: 3                      # 2 (sensors theta, x, y) or 3 (x, y, z, alpha, beta, gamma)
    sensors: [pose, wrench]           # optional: what is measured (default [pose]): pose
                                      # sensor names or `pose` (all), and `wrench` (a wrist
                                      # force-torque sensor)
    known: [cos_theta, sin_theta]     # optional: task parameters known to the estimator
    models: [my_models/]              # optional: extra model files or folders (relative)
    states:
      - name: front-face
        contacts:                     # one or several principal contacts (PC instances)
          - model: paper-Cprime       # a model name of the catalogue / paper library
            features: {vertex: cube.v1, face: box.front}    # what touches what (labels)
            shared: {p3: cos_theta, p4: sin_theta}          # model parameter -> task parameter
            known: [p10]              # optional: private parameters known in this contact
            fixed: {p5: 1, p6: 0}     # optional: private parameters fixed (reduced model)
    transitions:
      - [front-face, side-face]       # or {from: front-face, to: side-face}

A model parameter listed under ``shared`` is the task parameter it maps to, the
same quantity in every contact and state that maps to that name (the pose of
the manipulated object in the gripper, an environment face ...); every other
parameter is private to its contact.  A sensor that the task does not measure
is held at a known constant (see :mod:`cas_plugin.task.compose`).
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path

from cas_plugin.errors import ModelError
from cas_plugin.model.yaml_text import read_yaml

__all__ = [
    "ContactSpec",
    "ModelRegistry",
    "PLANAR_SENSORS",
    "SPATIAL_SENSORS",
    "StateSpec",
    "Task",
    "default_model_paths",
    "load_task",
    "task_from_mapping",
]

PLANAR_SENSORS = ("theta", "x", "y")
PLANAR_ANGLES = ("theta",)
SPATIAL_SENSORS = ("x", "y", "z", "alpha", "beta", "gamma")
SPATIAL_ANGLES = ("alpha", "beta", "gamma")
SENSORS = {2: PLANAR_SENSORS, 3: SPATIAL_SENSORS}
ANGLES = {2: PLANAR_ANGLES, 3: SPATIAL_ANGLES}

# model names of model.py; task and state names are used inside model names
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
_PARAM = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_RESERVED = {"sin", "cos", "sqrt", "pi", "E", "I", "oo", "S", "N", "O", "Q"}
_TASK_KEYS = ("name", "dimension", "states", "transitions", "known", "sensors", "models",
              "title", "description", "source")
_STATE_KEYS = ("name", "contacts", "title", "description")
_CONTACT_KEYS = ("model", "features", "shared", "known", "fixed")


@dataclass(frozen=True)
class ContactSpec:
    """One principal-contact instance of a state, as written in the task file.

    Attributes
    ----------
    model : str
        Model name (catalogue or paper library).
    features : dict of str to str
        Feature labels (``{"vertex": "peg.v1", "edge": "hole.left"}``); informative.
    shared : dict of str to str
        Model parameter -> task parameter.
    known : tuple of str
        Private model parameters known to the estimator in this contact.
    fixed : dict of str to Fraction
        Private model parameters fixed to a value (a reduced parameterization).
    """

    model: str
    features: dict = field(default_factory=dict)
    shared: dict = field(default_factory=dict)
    known: tuple = ()
    fixed: dict = field(default_factory=dict)

    def to_mapping(self) -> dict:
        """The contact in the task-file schema."""
        out = {"model": self.model}
        if self.features:
            out["features"] = dict(self.features)
        if self.shared:
            out["shared"] = dict(self.shared)
        if self.known:
            out["known"] = list(self.known)
        if self.fixed:
            out["fixed"] = {k: _number_text(v) for k, v in self.fixed.items()}
        return out


@dataclass(frozen=True)
class StateSpec:
    """A contact state: one or several principal contacts active at once."""

    name: str
    contacts: tuple
    title: str = ""
    description: str = ""

    def to_mapping(self) -> dict:
        out = {"name": self.name}
        if self.title:
            out["title"] = self.title
        if self.description:
            out["description"] = self.description
        out["contacts"] = [c.to_mapping() for c in self.contacts]
        return out


@dataclass(frozen=True)
class Task:
    """A validated task: states, transitions, measured sensors and known task parameters.

    Examples
    --------
    >>> t = task_from_mapping({"name": "t", "dimension": 2, "states": [
    ...     {"name": "a", "contacts": [{"model": "paper-A"}]},
    ...     {"name": "b", "contacts": [{"model": "paper-B"}]}],
    ...     "transitions": [["a", "b"]]})
    >>> [s.name for s in t.states], t.transitions, t.sensors
    (['a', 'b'], (('a', 'b'),), ('theta', 'x', 'y'))
    """

    name: str
    dimension: int
    states: tuple
    transitions: tuple = ()
    known: tuple = ()
    sensors: tuple = ()
    wrench: bool = False  # a wrist force-torque sensor measures the contact wrench
    title: str = ""
    description: str = ""
    source: str = ""
    path: str | None = field(default=None, compare=False)
    registry: "ModelRegistry | None" = field(default=None, compare=False, repr=False)
    model_paths: tuple = ()

    @property
    def held_sensors(self) -> tuple:
        """Sensors of the dimension that the task does not measure (held at known values)."""
        return tuple(s for s in SENSORS[self.dimension] if s not in self.sensors)

    def state(self, name: str) -> StateSpec:
        """The state called ``name``."""
        for s in self.states:
            if s.name == name:
                return s
        raise KeyError(name)

    def task_parameters(self) -> list[str]:
        """Every task parameter (a ``shared`` target), in order of first use."""
        out = []
        for s in self.states:
            for c in s.contacts:
                out += [t for t in c.shared.values() if t not in out]
        return out

    def with_known(self, names) -> "Task":
        """A copy in which the task parameters ``names`` are known as well."""
        extra = [n for n in names if n not in self.known]
        return replace(self, known=self.known + tuple(extra))

    def with_sensors(self, names) -> "Task":
        """A copy measuring the sensors ``names`` as well (``wrench``: a wrist F/T sensor)."""
        wanted = set(self.sensors) | set(names)
        return replace(self, sensors=tuple(s for s in SENSORS[self.dimension] if s in wanted),
                       wrench=self.wrench or "wrench" in wanted)

    def with_contact(self, state: str, index: int, **changes) -> "Task":
        """A copy in which contact ``index`` of ``state`` has the given fields replaced."""
        states = []
        for s in self.states:
            if s.name == state:
                contacts = list(s.contacts)
                contacts[index] = replace(contacts[index], **changes)
                s = replace(s, contacts=tuple(contacts))
            states.append(s)
        return replace(self, states=tuple(states))

    def to_mapping(self) -> dict:
        """The task in the task-file schema (for writing a modified task back)."""
        out = {"name": self.name}
        for key in ("title", "description", "source"):
            if getattr(self, key):
                out[key] = getattr(self, key)
        out["dimension"] = self.dimension
        if self.sensors != SENSORS[self.dimension] or self.wrench:
            pose = ["pose"] if self.sensors == SENSORS[self.dimension] else list(self.sensors)
            out["sensors"] = pose + (["wrench"] if self.wrench else [])
        if self.known:
            out["known"] = list(self.known)
        if self.model_paths:
            out["models"] = list(self.model_paths)
        out["states"] = [s.to_mapping() for s in self.states]
        out["transitions"] = [list(t) for t in self.transitions]
        return out


def _number_text(value: Fraction):
    return int(value) if value.denominator == 1 else str(value)


# -- the model registry ----------------------------------------------------------------------

def default_model_paths() -> list[Path]:
    """The library folders searched for model names: the catalogue, then the paper's models."""
    from cas_plugin.paths import library_dir

    root = library_dir()
    return [root / "principal_contacts", root / "paper"]


class ModelRegistry:
    """Model names -> model files, from ``index.yaml`` files or by reading each YAML file.

    Files without an ``equations`` key (such as the given-condition file
    ``library/paper/ex4-known-angle.yaml``) are not models and are skipped.  An
    earlier path wins when two paths define the same name.

    Examples
    --------
    >>> r = ModelRegistry()
    >>> r.path("paper-A").name, r.dimension("paper-A"), r.dimension("paper-D")
    ('A.yaml', 2, 3)
    """

    def __init__(self, paths=None):
        self.paths = [Path(p) for p in (default_model_paths() if paths is None else paths)]
        self._files: dict[str, Path] = {}
        self._info: dict[str, dict] = {}
        self._models: dict[str, object] = {}
        for p in self.paths:
            self._scan(p)

    def _scan(self, path: Path) -> None:
        if path.is_file():
            self._add_file(path)
            return
        if not path.is_dir():
            return
        index = path / "index.yaml"
        if index.is_file():
            try:
                rows = read_yaml(index, "the catalogue index") or []
            except ModelError:
                rows = None
            if isinstance(rows, list) and all(isinstance(r, dict) and "name" in r and "file" in r
                                              for r in rows):
                for row in rows:
                    self._files.setdefault(str(row["name"]), path / str(row["file"]))
                    self._info.setdefault(str(row["name"]), dict(row))
                return
        for f in sorted(path.glob("*.yaml")) + sorted(path.glob("*.yml")):
            if f.name != "index.yaml":
                self._add_file(f)

    def _add_file(self, f: Path) -> None:
        try:
            data = read_yaml(f, "model file")  # a FIFO or a huge file here is refused, not read
        except ModelError:
            return  # not readable as a model: reported only if someone asks for it by name
        if isinstance(data, dict) and "equations" in data and isinstance(data.get("name"), str):
            self._files.setdefault(data["name"], f)
            sensors = data.get("sensors") or []
            self._info.setdefault(data["name"], {"name": data["name"], "file": f.name,
                                                 "dim": _dimension_of(sensors)})

    def names(self) -> list[str]:
        """Every model name found."""
        return sorted(self._files)

    def __contains__(self, name) -> bool:
        return name in self._files

    def path(self, name: str) -> Path:
        """The file of model ``name``."""
        return self._files[name]

    def info(self, name: str) -> dict:
        """Index facts about a model (``dim``, and for catalogue models ``contact``, ...)."""
        return dict(self._info.get(name, {}))

    def dimension(self, name: str) -> int:
        """2 for planar models, 3 for spatial ones."""
        dim = self._info.get(name, {}).get("dim")
        if dim in (2, 3):
            return dim
        return _dimension_of(self.load(name).sensors)

    def load(self, name: str):
        """The :class:`~cas_plugin.model.contact_model.ContactModel` called ``name`` (loaded once)."""
        if name not in self._models:
            from cas_plugin.model.contact_model import load_model

            model = load_model(self._files[name])
            if model.name != name:
                raise ModelError("the index names a file holding another model",
                                 path=self._files[name], field="name", value=model.name,
                                 hint=f"expected {name!r}; regenerate the index")
            self._models[name] = model
        return self._models[name]

    def close_matches(self, name: str) -> list[str]:
        return difflib.get_close_matches(name, self.names(), n=3, cutoff=0.5)


def _dimension_of(sensors) -> int:
    return 2 if set(sensors) <= set(PLANAR_SENSORS) else 3


# -- validation -----------------------------------------------------------------------------

class _Checker:
    """Raises :class:`ModelError` naming the task file, the field and the value."""

    def __init__(self, path):
        self.path = None if path is None else str(path)

    def fail(self, message, field_=None, value=None, hint=""):
        raise ModelError(message, path=self.path, field=field_, value=value, hint=hint)

    def mapping(self, data, where, keys, required=()):
        if not isinstance(data, dict):
            self.fail("must be a mapping", where, data if not isinstance(data, (list, dict))
                      else type(data).__name__, hint=f"keys: {', '.join(keys)}")
        for k in data:
            if k not in keys:
                self.fail("unknown field", _join(where, k), hint=f"allowed fields: {', '.join(keys)}")
        for k in required:
            if k not in data or data[k] is None:
                self.fail("missing required field", _join(where, k),
                          hint=f"required fields: {', '.join(required)}")

    def text(self, data, key, where):
        value = data.get(key, "")
        if value is None:
            return ""
        if not isinstance(value, str):
            self.fail("must be a string", _join(where, key), value)
        return value

    def name(self, value, where, pattern=_NAME, what="name"):
        if not isinstance(value, str) or not pattern.match(value) or value in _RESERVED:
            hint = ("letters, digits, '_', '.' and '-', starting with a letter or digit"
                    if pattern is _NAME else
                    "letters, digits and '_', starting with a letter (not sin, cos, sqrt, pi ...)")
            self.fail(f"not a valid {what}", where, value, hint=hint)
        return value

    def name_list(self, value, where, what):
        if value is None:
            return ()
        if not isinstance(value, list):
            self.fail("must be a list", where, value)
        seen = []
        for i, v in enumerate(value):
            self.name(v, f"{where}[{i}]", _PARAM, what)
            if v in seen:
                self.fail("listed twice", f"{where}[{i}]", v)
            seen.append(v)
        return tuple(seen)


def _join(where, key):
    return f"{where}.{key}" if where else str(key)


def load_task(path, registry: ModelRegistry | None = None) -> Task:
    """Load and validate a task file.

    Parameters
    ----------
    path : str or Path
    registry : ModelRegistry, optional
        Where model names are looked up (default: the task's ``models`` paths, then
        the catalogue and the paper's models).

    Raises
    ------
    ModelError
        Naming the file, the field (``states[1].contacts[0].model``) and the value.

    Examples
    --------
    >>> from cas_plugin.paths import library_dir
    >>> t = load_task(library_dir() / "tasks" / "fig3-vertex-two-faces.yaml")
    >>> [s.contacts[0].model for s in t.states]
    ['paper-Cprime', 'paper-D']
    >>> load_task("planar-peg-in-hole").name
    'planar-peg-in-hole'
    """
    path = _task_file(path)
    data = read_yaml(path, "task file")
    return task_from_mapping(data, path=path, registry=registry)


def _task_file(path) -> Path:
    """``path`` itself, unless it names no file and is a bare name: then ``library/tasks/NAME.yaml``.

    An existing path always wins; an unknown name is refused with the closest shipped tasks.
    """
    from cas_plugin.paths import library_dir

    p = Path(path)
    text = str(path)
    if p.exists() or not _NAME.match(text) or text.endswith((".yaml", ".yml")):
        return p
    folder = library_dir() / "tasks"
    shipped = {f.stem: f for f in sorted(folder.glob("*.yaml")) + sorted(folder.glob("*.yml"))}
    if text in shipped:
        return shipped[text]
    close = difflib.get_close_matches(text, list(shipped), n=5, cutoff=0.5)
    raise ModelError("no such task file, nor a task of the library of that name", path=text,
                     hint=(f"Close names: {', '.join(close)}" if close
                           else f"shipped tasks: {', '.join(shipped) or 'none'}"))


def task_from_mapping(data, path=None, registry: ModelRegistry | None = None) -> Task:
    """Validate a mapping in the task-file schema and build a :class:`Task`.

    See :func:`load_task`; ``path`` is used in messages and to resolve ``models``.
    """
    ck = _Checker(path)
    ck.mapping(data, "", _TASK_KEYS, required=("name", "dimension", "states"))
    name = ck.name(data["name"], "name", what="task name")
    dimension = data["dimension"]
    if dimension not in (2, 3) or isinstance(dimension, bool):
        ck.fail("dimension must be 2 (planar) or 3 (spatial)", "dimension", dimension)
    model_paths = _model_paths(ck, data.get("models"), path)
    if registry is None:
        registry = ModelRegistry([p for _, p in model_paths] + default_model_paths())
    raw_states = data["states"]
    if not isinstance(raw_states, list) or not raw_states:
        ck.fail("must be a non-empty list of states", "states",
                raw_states if not isinstance(raw_states, list) else None,
                hint="each state: {name: ..., contacts: [{model: ...}, ...]}")
    states, seen = [], set()
    for i, raw in enumerate(raw_states):
        state = _state(ck, raw, f"states[{i}]", registry, dimension)
        if state.name in seen:
            ck.fail("duplicate state name", f"states[{i}].name", state.name,
                    hint="state names must be unique")
        seen.add(state.name)
        states.append(state)
    transitions = _transitions(ck, data.get("transitions"), seen)
    sensors, wrench = _sensors(ck, data.get("sensors"), dimension)
    task_params = set()
    for s in states:
        for c in s.contacts:
            task_params |= set(c.shared.values())
    known = ck.name_list(data.get("known"), "known", "parameter name")
    for i, k in enumerate(known):
        if k not in task_params:
            ck.fail("known parameter is not a task parameter", f"known[{i}]", k,
                    hint="list task parameters (the targets of `shared`); a parameter private "
                         "to one contact is made known in that contact's `known` list"
                         + (f"; task parameters: {', '.join(sorted(task_params))}"
                            if task_params else ""))
    return Task(name=name, dimension=dimension, states=tuple(states),
                transitions=transitions, known=known, sensors=sensors, wrench=wrench,
                title=ck.text(data, "title", ""), description=ck.text(data, "description", ""),
                source=ck.text(data, "source", ""), path=None if path is None else str(path),
                registry=registry, model_paths=tuple(raw for raw, _ in model_paths))


def _model_paths(ck, raw, path):
    if raw is None:
        return []
    if not isinstance(raw, list):
        ck.fail("must be a list of model files or folders", "models", raw)
    base = Path(path).parent if path is not None else Path.cwd()
    out = []
    for i, entry in enumerate(raw):
        if not isinstance(entry, str) or not entry:
            ck.fail("must be a path", f"models[{i}]", entry)
        p = (base / entry).resolve()
        if not p.exists():
            ck.fail("no such model file or folder", f"models[{i}]", entry,
                    hint=f"paths are relative to the task file ({base})")
        out.append((entry, p))
    return out


def _state(ck, raw, where, registry, dimension) -> StateSpec:
    ck.mapping(raw, where, _STATE_KEYS, required=("name",))
    name = ck.name(raw["name"], f"{where}.name", what="state name")
    contacts = raw.get("contacts")
    if not contacts:
        ck.fail("state with no contacts", f"{where}.contacts", name,
                hint="a contact state lists at least one principal contact: "
                     "contacts: [{model: paper-A}]")
    if not isinstance(contacts, list):
        ck.fail("must be a list of contacts", f"{where}.contacts", contacts)
    specs = tuple(_contact(ck, c, f"{where}.contacts[{j}]", registry, dimension)
                  for j, c in enumerate(contacts))
    for j, c in enumerate(specs):
        for k in range(j):
            if specs[k] == c:
                ck.fail("the same contact is listed twice", f"{where}.contacts[{j}]", c.model,
                        hint="give the second instance other features or other shared "
                             "parameters, or remove it")
    return StateSpec(name=name, contacts=specs, title=ck.text(raw, "title", where),
                     description=ck.text(raw, "description", where))


def _contact(ck, raw, where, registry, dimension) -> ContactSpec:
    if isinstance(raw, str):
        raw = {"model": raw}
    ck.mapping(raw, where, _CONTACT_KEYS, required=("model",))
    model_name = raw["model"]
    if not isinstance(model_name, str) or model_name not in registry:
        close = registry.close_matches(model_name) if isinstance(model_name, str) else []
        ck.fail("unknown model", f"{where}.model", model_name,
                hint=(f"did you mean {', '.join(close)}? " if close else "")
                + f"models are looked up in {', '.join(str(p) for p in registry.paths)}")
    model_dim = registry.dimension(model_name)
    if model_dim != dimension:
        ck.fail(f"mixing 2D and 3D: the model is {model_dim}D but the task is {dimension}D",
                f"{where}.model", model_name,
                hint="use planar models (sensors theta, x, y) in a dimension-2 task and "
                     "spatial ones (x, y, z, alpha, beta, gamma) in a dimension-3 task")
    model = registry.load(model_name)
    params = set(model.parameters)

    def param_of_model(p, field_):
        if p not in params:
            ck.fail(f"not a parameter of model {model_name}", field_, p,
                    hint=f"parameters: {', '.join(model.parameters)}")

    features = raw.get("features") or {}
    if not isinstance(features, dict) or not all(
            isinstance(k, str) and isinstance(v, (str, int)) for k, v in features.items()):
        ck.fail("must be a mapping of feature role to feature label", f"{where}.features",
                features, hint="e.g. {vertex: peg.v1, edge: hole.left}")
    features = {k: str(v) for k, v in features.items()}
    shared = raw.get("shared") or {}
    if not isinstance(shared, dict):
        ck.fail("must be a mapping of model parameter to task parameter", f"{where}.shared",
                shared, hint="e.g. {p3: cos_theta, p4: sin_theta}")
    targets = {}
    for p, t in shared.items():
        param_of_model(p, f"{where}.shared")
        ck.name(t, f"{where}.shared.{p}", _PARAM, "task parameter name")
        if t in targets:
            ck.fail("two parameters of one contact map to the same task parameter",
                    f"{where}.shared.{p}", t, hint=f"{targets[t]} already maps to {t}")
        targets[t] = p
    known = ck.name_list(raw.get("known"), f"{where}.known", "parameter name")
    for i, k in enumerate(known):
        param_of_model(k, f"{where}.known[{i}]")
        if k in shared:
            ck.fail("a shared parameter is made known for the whole task, not per contact",
                    f"{where}.known[{i}]", k,
                    hint=f"list the task parameter {shared[k]!r} under the task's `known`")
    fixed = _fixed(ck, raw.get("fixed"), where, param_of_model, shared, known)
    return ContactSpec(model=model_name, features=features, shared=dict(shared), known=known,
                       fixed=fixed)


def _fixed(ck, raw, where, param_of_model, shared, known) -> dict:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        ck.fail("must be a mapping of model parameter to a number", f"{where}.fixed", raw,
                hint="e.g. {p5: 1, p6: 0}")
    out = {}
    for p, v in raw.items():
        param_of_model(p, f"{where}.fixed")
        if p in shared or p in known:
            ck.fail("a fixed parameter cannot also be shared or known", f"{where}.fixed.{p}", v)
        try:
            if isinstance(v, bool) or not isinstance(v, (int, str)):
                raise ValueError
            out[p] = Fraction(v)
        except (ValueError, ZeroDivisionError):
            ck.fail("must be an integer or a fraction such as '1/2'", f"{where}.fixed.{p}", v)
    return out


def _transitions(ck, raw, names) -> tuple:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        ck.fail("must be a list of [from, to] pairs", "transitions", raw)
    out = []
    for i, t in enumerate(raw):
        where = f"transitions[{i}]"
        if isinstance(t, dict):
            ck.mapping(t, where, ("from", "to"), required=("from", "to"))
            pair = (t["from"], t["to"])
        elif isinstance(t, list) and len(t) == 2:
            pair = tuple(t)
        else:
            ck.fail("a transition is [from, to] or {from: ..., to: ...}", where, t)
        for end, label in zip(pair, ("from", "to")):
            if not isinstance(end, str) or end not in names:
                close = difflib.get_close_matches(str(end), sorted(names), n=3, cutoff=0.5)
                ck.fail(f"transition {label} an unknown state", where, end,
                        hint=(f"did you mean {', '.join(close)}? " if close else "")
                        + f"states: {', '.join(sorted(names))}")
        if pair[0] == pair[1]:
            ck.fail("a transition joins two different states", where, pair[0])
        if pair in out:
            ck.fail("duplicate transition", where, list(pair))
        out.append(pair)
    return tuple(out)


def _sensors(ck, raw, dimension) -> tuple[tuple, bool]:
    """The measured pose sensors and whether a wrist force-torque sensor is there."""
    allowed = SENSORS[dimension]
    groups = ("pose", "wrench")
    if raw is None:
        return allowed, False
    if not isinstance(raw, list) or not raw:
        ck.fail("must be a non-empty list of sensor names", "sensors", raw,
                hint=f"dimension {dimension}: pose (= {', '.join(allowed)}) or some of them, "
                     "and wrench")
    for i, s in enumerate(raw):
        if s not in allowed and s not in groups:
            ck.fail(f"not a sensor of a dimension-{dimension} task", f"sensors[{i}]", s,
                    hint=f"sensors: {', '.join(allowed)}, pose (all of them), wrench (a wrist "
                         "force-torque sensor)")
    if len(set(raw)) != len(raw) or ("pose" in raw and set(raw) & set(allowed)):
        ck.fail("a sensor is listed twice", "sensors", raw)
    pose = allowed if "pose" in raw else tuple(s for s in allowed if s in raw)
    if not pose:
        ck.fail("a task measures the pose (some pose sensor)", "sensors", raw,
                hint="add pose, or the pose sensors measured")
    return pose, "wrench" in raw
