"""Contact models ``F(p, s) = 0, H(p) = 0`` and their YAML files."""

from __future__ import annotations

import difflib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import sympy
import yaml

from cas_plugin.errors import ModelError
from cas_plugin.model.expressions import parse_expression
from cas_plugin.model.yaml_text import read_yaml

__all__ = ["ContactModel", "dump_model", "line_of_action_text", "load_model", "model_from_mapping"]

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_MODEL_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
_RESERVED = {"sin", "cos", "sqrt", "pi", "E", "I", "oo", "S", "N", "O", "Q"}
_REQUIRED = ("name", "sensors", "parameters", "equations")
_OPTIONAL = ("title", "angles", "constraints", "quantities", "known", "definitions", "source",
             "description", "wrenches")


@dataclass(frozen=True)
class ContactModel:
    """A contact-state model: sensor equations ``F(p, s) = 0`` and constraints ``H(p) = 0``.

    Parameters
    ----------
    name : str
        Identifier (file stem style, e.g. ``paper-A``).
    sensors : tuple of str
        Ordered sensor variables; the order fixes the Taylor coefficient order.
    angles : tuple of str
        Sensors that enter only through ``sin``/``cos``.
    parameters : tuple of str
        Unknown constant parameters ``p``.
    equations : tuple of sympy.Expr
        ``F(p, s)``; several equations form a multiple contact.
    constraints : tuple of sympy.Expr
        ``H(p)``.
    quantities : tuple of (str, tuple of sympy.Expr)
        Physical quantities whose identifiability is reported.
    known : tuple of str
        Parameters whose values the estimator knows (eq. 28 of the paper).
    wrenches : tuple of (force, point, direction)
        Optional: the line of action of each frictionless point contact in the world frame
        (3-vectors, planar 2): its wrench is ``(force, point x direction)``
        (:func:`cas_plugin.geometry.wrench.wrench_of`), from which
        :func:`cas_plugin.geometry.wrench.with_wrench` builds the force-torque model of
        this state or of a composition of it.  They are not part of the pose model's
        mathematics (:meth:`canonical_text` leaves them out).

    Examples
    --------
    >>> m = model_from_mapping({"name": "line", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a*x - 1"]})
    >>> m.parameters, m.equations
    (('a',), (a*x - 1,))
    """

    name: str
    sensors: tuple[str, ...]
    parameters: tuple[str, ...]
    equations: tuple[sympy.Expr, ...]
    angles: tuple[str, ...] = ()
    constraints: tuple[sympy.Expr, ...] = ()
    quantities: tuple[tuple[str, tuple[sympy.Expr, ...]], ...] = ()
    known: tuple[str, ...] = ()
    wrenches: tuple[tuple[tuple[sympy.Expr, ...], ...], ...] = ()
    title: str = ""
    source: str = ""
    description: str = ""
    path: str | None = field(default=None, compare=False)

    @property
    def unknowns(self) -> tuple[str, ...]:
        """Parameters that are actually unknown (declared minus known)."""
        return tuple(p for p in self.parameters if p not in self.known)

    @property
    def positions(self) -> tuple[str, ...]:
        """Sensors that are not angles."""
        return tuple(s for s in self.sensors if s not in self.angles)

    def symbol(self, name: str) -> sympy.Symbol:
        """The SymPy symbol used for a parameter or sensor name."""
        return sympy.Symbol(name)

    def quantity(self, name: str) -> tuple[sympy.Expr, ...]:
        """The components of a declared quantity."""
        return dict(self.quantities)[name]

    def with_known(self, known: Sequence[str]) -> "ContactModel":
        """A copy in which ``known`` parameters are declared known."""
        unknown = [k for k in known if k not in self.parameters]
        if unknown:
            raise ModelError("cannot declare an undeclared parameter known", path=self.path,
                             field="known", value=unknown[0],
                             hint=f"parameters: {', '.join(self.parameters)}")
        merged = tuple(p for p in self.parameters if p in set(self.known) | set(known))
        return _replace(self, known=merged, name=self.name + "+known-" + "-".join(known))

    def to_mapping(self) -> dict:
        """A plain mapping in the model-file schema (expressions as strings)."""
        data = {"name": self.name, **{k: v for k, v in (("title", self.title),
                                                        ("description", self.description)) if v}}
        data["sensors"] = list(self.sensors)
        data["angles"] = list(self.angles)
        data["parameters"] = list(self.parameters)
        data["equations"] = [_to_text(e) for e in self.equations]
        data["constraints"] = [_to_text(e) for e in self.constraints]
        if self.quantities:
            data["quantities"] = {q: [_to_text(c) for c in comps] for q, comps in self.quantities}
        if self.known:
            data["known"] = list(self.known)
        if self.wrenches:
            data["wrenches"] = [line_of_action_text(w) for w in self.wrenches]
        if self.source:
            data["source"] = self.source
        return data

    def canonical_text(self) -> str:
        """A canonical, process-independent text of the model's mathematics.

        Expanded equations and constraints (SymPy ``srepr`` of the expanded form),
        sensor roles, unknown parameters and quantities; names and titles are
        excluded so renaming a file does not change it.
        """
        lines = ["sensors=" + ",".join(self.sensors), "angles=" + ",".join(self.angles),
                 "parameters=" + ",".join(self.parameters), "known=" + ",".join(self.known)]
        lines += ["F=" + sympy.srepr(sympy.expand(e)) for e in self.equations]
        lines += ["H=" + sympy.srepr(sympy.expand(e)) for e in self.constraints]
        lines += ["Q:" + q + "=" + ";".join(sympy.srepr(sympy.expand(c)) for c in comps)
                  for q, comps in self.quantities]
        return "\n".join(lines)


def _replace(model, **changes):
    from dataclasses import replace
    return replace(model, **changes)


def _to_text(expr) -> str:
    return str(expr)


def line_of_action_text(line) -> dict:
    """A line of action ``(force, point, direction)`` in the model-file schema.

    Examples
    --------
    >>> import sympy
    >>> x = sympy.Symbol("x")
    >>> line_of_action_text(((0, 0, 1), (x, 0, 0), (0, 0, 1)))
    {'force': ['0', '0', '1'], 'point': ['x', '0', '0']}
    """
    force, point, direction = ([_to_text(c) for c in v] for v in line)
    out = {"force": force, "point": point}
    if direction != force:
        out["direction"] = direction
    return out


def _fail(msg, path, field_, value=None, hint=""):
    raise ModelError(msg, path=path, field=field_, value=value, hint=hint)


def _name_list(data, key, path, *, required):
    if key not in data or data[key] is None:
        if required:
            _fail("missing required field", path, key,
                  hint=f"a model file needs the fields {', '.join(_REQUIRED)}")
        return ()
    value = data[key]
    if not isinstance(value, list):
        _fail("must be a list of names", path, key, value, hint="e.g. [x, y, theta]")
    seen = set()
    for i, name in enumerate(value):
        if not isinstance(name, str) or not _NAME.match(name):
            _fail("not a valid name", path, f"{key}[{i}]", name,
                  hint="names start with a letter and contain letters, digits and _")
        if name in _RESERVED:
            _fail("reserved name", path, f"{key}[{i}]", name,
                  hint=f"do not use {', '.join(sorted(_RESERVED))} as names")
        if name in seen:
            _fail("duplicate name", path, f"{key}[{i}]", name, hint="each name appears once")
        seen.add(name)
    return tuple(value)


def _expr_list(data, key, path, symbols, angles, definitions, *, required):
    value = data.get(key)
    if value is None:
        if required:
            _fail("missing required field", path, key, hint="list at least one equation")
        return ()
    if not isinstance(value, list):
        _fail("must be a list of expressions", path, key, value)
    if required and not value:
        _fail("empty list", path, key, hint="a contact model needs at least one equation F(p, s)")
    exprs = []
    for i, text in enumerate(value):
        expr = parse_expression(text, symbols, angles, definitions, path=path, field=f"{key}[{i}]")
        if sympy.expand(expr) == 0:
            _fail("expression is identically zero", path, f"{key}[{i}]", text,
                  hint="remove it or fix the expression")
        exprs.append(expr)
    return tuple(exprs)


def model_from_mapping(data, path=None) -> ContactModel:
    """Validate a mapping in the model-file schema and build a :class:`ContactModel`.

    Expressions are strings, numbers or SymPy expressions; all go through the same whitelist
    parser (:func:`cas_plugin.model.expressions.parse_expression`).

    Raises
    ------
    ModelError
        Naming the file, the field, the value and what is allowed.

    Examples
    --------
    >>> m = model_from_mapping({"name": "v", "sensors": ["theta", "x"], "angles": ["theta"],
    ...     "parameters": ["p1", "p2"], "equations": ["p1*cos(theta) + x - p2"]})
    >>> m.angles
    ('theta',)
    """
    path = None if path is None else str(path)
    if not isinstance(data, dict):
        _fail("a model file must be a mapping", path, None, type(data).__name__,
              hint=f"top-level keys: {', '.join(_REQUIRED + _OPTIONAL)}")
    unknown_keys = sorted(set(data) - set(_REQUIRED) - set(_OPTIONAL))
    if unknown_keys:
        _fail("unknown field", path, unknown_keys[0], hint=f"allowed fields: "
              f"{', '.join(_REQUIRED + _OPTIONAL)}")
    for key in _REQUIRED:
        if key not in data:
            _fail("missing required field", path, key,
                  hint=f"a model file needs the fields {', '.join(_REQUIRED)}")
    name = data["name"]
    if not isinstance(name, str) or not _MODEL_NAME.match(name):
        _fail("not a valid model name", path, "name", name,
              hint="letters, digits, '.', '-' and '_', starting with a letter or digit")
    sensors = _name_list(data, "sensors", path, required=True)
    if not sensors:
        _fail("empty list", path, "sensors", hint="a contact model needs at least one sensor")
    angles = _name_list(data, "angles", path, required=False)
    for i, a in enumerate(angles):
        if a not in sensors:
            _fail("angle is not a sensor", path, f"angles[{i}]", a,
                  hint=f"angles must be listed under sensors ({', '.join(sensors)})")
    parameters = _name_list(data, "parameters", path, required=True)
    clash = sorted(set(parameters) & set(sensors))
    if clash:
        _fail("name declared both as parameter and sensor", path, "parameters", clash[0])
    symbols = {n: sympy.Symbol(n) for n in sensors + parameters}
    definitions = _definitions(data, path, symbols, angles)
    equations = _expr_list(data, "equations", path, symbols, angles, definitions, required=True)
    psymbols = {n: symbols[n] for n in parameters}
    constraints = _expr_list(data, "constraints", path, psymbols, (),
                             {k: v for k, v in definitions.items()
                              if v.free_symbols <= set(psymbols.values())}, required=False)
    quantities = _quantities(data, path, psymbols, definitions)
    wrenches = _wrenches(data, path, symbols, angles, definitions)
    known = _name_list(data, "known", path, required=False)
    for i, k in enumerate(known):
        if k not in parameters:
            _fail("known parameter is not declared", path, f"known[{i}]", k,
                  hint=f"parameters: {', '.join(parameters)}")
    for i, eq in enumerate(equations):
        _check_angles_only_in_trig(eq, angles, symbols, path, f"equations[{i}]")
        _check_not_void_on_circles(eq, angles, symbols, path, f"equations[{i}]")
    used = set().union(*(e.free_symbols for e in equations))
    for i, eq in enumerate(equations):
        if not any(symbols[s] in eq.free_symbols for s in sensors):
            _fail("equation does not involve any sensor", path, f"equations[{i}]", str(eq),
                  hint="sensor-free relations belong under 'constraints'")
    unused = [p for p in parameters if symbols[p] not in used and not any(
        symbols[p] in c.free_symbols for c in constraints)]
    if unused:
        _fail("parameter appears in no equation or constraint", path, "parameters", unused[0],
              hint="remove it from the parameter list")
    for key in ("title", "source", "description"):
        if key in data and not isinstance(data[key], str):
            _fail("must be a string", path, key, data[key])
    return ContactModel(name=name, sensors=sensors, angles=angles, parameters=parameters,
                        equations=equations, constraints=constraints, quantities=quantities,
                        known=known, wrenches=wrenches, title=data.get("title", ""),
                        source=data.get("source", ""),
                        description=data.get("description", ""), path=path)


def _angles_outside_trig(expr, angle_symbols) -> set:
    """The angle symbols that occur in ``expr`` other than as ``sin(a)`` or ``cos(a)``.

    One walk over the expression graph, each shared subexpression once (a definition used in
    many places is one object), where an ``xreplace`` per angle rebuilt the whole tree.
    """
    found, seen, stack = set(), set(), [expr]
    while stack:
        e = stack.pop()
        if id(e) in seen:
            continue
        seen.add(id(e))
        if e.is_Symbol:
            if e in angle_symbols:
                found.add(e)
        elif not (isinstance(e, (sympy.sin, sympy.cos)) and e.args[0] in angle_symbols):
            stack.extend(e.args)
    return found


def _check_angles_only_in_trig(expr, angles, symbols, path, field_):
    """An angle sensor may enter only through sin/cos (else it is not an angle)."""
    outside = _angles_outside_trig(expr, {symbols[a] for a in angles})
    for a in angles:
        if symbols[a] in outside:
            _fail(f"angle {a!r} appears outside sin/cos in {expr}", path, field_, a,
                  hint=f"an angle enters only as sin({a}) or cos({a}); if it enters polynomially, "
                       "list it as a position sensor instead")


def _check_not_void_on_circles(expr, angles, symbols, path, field_):
    """An equation that vanishes wherever cos(a)**2 + sin(a)**2 = 1 says nothing: refuse it.

    A value at a random rational point of the circles (and of the other symbols) that is not
    zero settles it at once; else the equation is reduced modulo each circle
    (sin(a)**2 -> 1 - cos(a)**2, a division by a monic polynomial) and compared with zero.
    """
    if not angles:
        return
    import random

    rng = random.Random(0)  # any point will do: a zero only leads to the exact check
    point = {}
    for a in angles:
        t = sympy.Rational(rng.randint(1, 997), rng.randint(998, 2003))
        point[sympy.cos(symbols[a])] = (1 - t * t) / (1 + t * t)
        point[sympy.sin(symbols[a])] = 2 * t / (1 + t * t)
    for sym in expr.free_symbols:
        if sym.name not in angles:
            point[sym] = sympy.Rational(rng.randint(-997, 997), rng.randint(1, 101))
    if expr.xreplace(point) != 0:
        return
    reduced = expr
    for a in angles:
        c, s = sympy.Dummy("c"), sympy.Dummy("s")
        reduced = reduced.xreplace({sympy.cos(symbols[a]): c, sympy.sin(symbols[a]): s})
        poly = sympy.Poly(reduced, s)
        if poly.degree() >= 2:
            reduced = sympy.rem(poly, sympy.Poly(s ** 2 + c ** 2 - 1, s)).as_expr()
        reduced = reduced.xreplace({c: sympy.cos(symbols[a]), s: sympy.sin(symbols[a])})
    if sympy.expand(reduced) == 0:
        _fail("equation vanishes identically on the unit circles cos(a)**2 + sin(a)**2 = 1 "
              f"of the angles ({', '.join(angles)}): it constrains nothing", path, field_,
              str(expr), hint="remove the factor that vanishes on the circle")


def _definitions(data, path, symbols, angles):
    raw = data.get("definitions") or {}
    if not isinstance(raw, dict):
        _fail("must be a mapping of name to expression", path, "definitions", raw)
    out = {}
    for key, text in raw.items():
        if not isinstance(key, str) or not _NAME.match(key) or key in symbols or key in _RESERVED:
            _fail("not a valid new name", path, "definitions", key,
                  hint="definition names must differ from sensors and parameters")
        out[key] = parse_expression(text, symbols, angles, out, path=path,
                                    field=f"definitions.{key}")
    return out


def _quantities(data, path, psymbols, definitions):
    raw = data.get("quantities") or {}
    if not isinstance(raw, dict):
        _fail("must be a mapping of name to a list of expressions", path, "quantities", raw)
    out = []
    for key, comps in raw.items():
        if not isinstance(key, str) or not _NAME.match(key):
            _fail("not a valid quantity name", path, "quantities", key)
        if isinstance(comps, (str, int, float)):
            comps = [comps]
        if not isinstance(comps, list) or not comps:
            _fail("must be a non-empty list of expressions", path, f"quantities.{key}", comps)
        defs = {k: v for k, v in definitions.items() if v.free_symbols <= set(psymbols.values())}
        parsed = tuple(parse_expression(c, psymbols, (), defs, path=path,
                                        field=f"quantities.{key}[{i}]")
                       for i, c in enumerate(comps))
        out.append((key, parsed))
    return tuple(out)


def _wrenches(data, path, symbols, angles, definitions):
    """``wrenches``: per point contact its line of action ``{force, point[, direction]}``."""
    raw = data.get("wrenches")
    if raw is None:
        return ()
    if not isinstance(raw, list):
        _fail("must be a list of lines of action", path, "wrenches", raw,
              hint="each entry: {force: [...], point: [...], direction: [...] (optional)}")
    out, size = [], None
    for i, entry in enumerate(raw):
        where = f"wrenches[{i}]"
        if not isinstance(entry, dict) or set(entry) - {"force", "point", "direction"} \
                or not {"force", "point"} <= set(entry):
            _fail("a line of action is a mapping with force, point and optionally direction",
                  path, where, entry)
        vectors = []
        for key in ("force", "point", "direction"):
            comps = entry.get(key, entry["force"])
            size = size or (len(comps) if isinstance(comps, list) else None)
            if not isinstance(comps, list) or len(comps) not in (2, 3) or len(comps) != size:
                _fail("a vector of 3 components (planar 2), the same size in every entry",
                      path, f"{where}.{key}", comps)
            vector = []
            for j, text in enumerate(comps):
                at = f"{where}.{key}[{j}]"
                expr = parse_expression(text, symbols, angles, definitions, path=path, field=at)
                _check_angles_only_in_trig(expr, angles, symbols, path, at)
                vector.append(expr)
            vectors.append(tuple(vector))
        out.append(tuple(vectors))
    return tuple(out)


def load_model(path) -> ContactModel:
    """Load and validate a model file (YAML), or a model of the library by name.

    ``path`` is a file; when no such file exists and it is a bare name (no folder, no
    ``.yaml``), the model of the library (:func:`cas_plugin.paths.library_dir`) called so: by
    its ``name:`` (``paper-A``) or its file stem (``A``) in ``paper/`` or ``principal_contacts/``.
    An existing path always wins.

    Raises
    ------
    ModelError
        A malformed file, or an unknown name (with the closest names of the library).

    Examples
    --------
    >>> from pathlib import Path
    >>> from cas_plugin.paths import library_dir
    >>> load_model(library_dir() / "paper" / "A.yaml").parameters
    ('p1', 'p2', 'p3', 'p4', 'p5')
    >>> load_model("paper-A").name, load_model("Cprime").name
    ('paper-A', 'paper-Cprime')
    >>> load_model("paper-Z")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: paper-Z: no such model file, nor a model of the library of that name. Close names: paper-D, ...
    """
    path = _model_file(path)
    data = read_yaml(path, "model file", unique_keys=True)
    return model_from_mapping(data, path=os.fspath(path))


_LIBRARY_MODEL_FOLDERS = ("paper", "principal_contacts")


def _is_bare_name(text: str) -> bool:
    return (bool(_MODEL_NAME.match(text)) and not text.endswith((".yaml", ".yml"))
            and os.sep not in text and "/" not in text)


def _model_file(path) -> Path:
    """``path`` itself, unless it names no file and is a bare name: then the library's model file."""
    p = Path(path)
    text = os.fspath(path)
    if p.exists() or not _is_bare_name(text):
        return p
    files = _library_model_files()
    if text in files:
        return files[text]
    close = difflib.get_close_matches(text, list(files), n=5, cutoff=0.5)
    hint = (f"Close names: {', '.join(close)}" if close else
            "give a model file or a model name such as paper-A (`cas-plugin library list`)")
    raise ModelError("no such model file, nor a model of the library of that name", path=text,
                     hint=hint)


def _library_model_files() -> dict[str, Path]:
    """Model name, then file stem -> file, over the library's ``paper/`` and ``principal_contacts/``.

    Names before stems, ``paper/`` before the catalogue; files without ``equations`` (given
    conditions) are not models.  The catalogue's ``index.yaml`` is read when it lists the files.
    """
    from cas_plugin.model.yaml_text import yaml_safe_load
    from cas_plugin.paths import library_dir

    names: dict[str, Path] = {}
    stems: dict[str, Path] = {}
    for folder in (library_dir() / f for f in _LIBRARY_MODEL_FOLDERS):
        if not folder.is_dir():
            continue
        try:
            index = yaml_safe_load((folder / "index.yaml").read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError):
            index = None
        if isinstance(index, list) and index and all(
                isinstance(r, dict) and isinstance(r.get("name"), str) and isinstance(r.get("file"), str)
                for r in index):
            rows = [(r["name"], folder / r["file"]) for r in index]
        else:
            rows = []
            for f in sorted(folder.glob("*.yaml")):
                try:
                    data = yaml_safe_load(f.read_text(encoding="utf-8"))
                except (OSError, yaml.YAMLError):
                    continue  # reported when loaded by its path
                if isinstance(data, dict) and "equations" in data and isinstance(data.get("name"), str):
                    rows.append((data["name"], f))
        for name, f in rows:
            names.setdefault(name, f)
            stems.setdefault(f.stem, f)
    return {**stems, **names}


def dump_model(model: ContactModel) -> str:
    """The model as YAML text in the model-file schema (deterministic)."""
    return yaml.safe_dump(model.to_mapping(), sort_keys=False, allow_unicode=True, width=100)
