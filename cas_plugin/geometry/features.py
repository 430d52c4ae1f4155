"""Contact features of a polygon or polyhedron: vertex, edge and face.

A feature is described in its object's frame.  Its position entries are
:class:`~cas_plugin.geometry.frames.Slot` (unknown / known / fixed); directions
and normals are exact numbers, because the orientation uncertainty of a feature
belongs to its object's rotation (:class:`~cas_plugin.geometry.frames.PoseSpec`).

The *offset* of an edge or face (the alternative to a point) is the constant
term the feature's position contributes to the projected residual
``eps . n`` of eqs. (2)-(3): ``-n.c`` for an environment feature, ``+n.c`` for
a feature of the manipulated object (``c`` any point of the feature in its
reference frame).  That is the meaning of ``p5`` in (12), ``q5`` in (13) and
``p10`` in (19), and the only sign convention under which (12) and (13) both
hold as printed.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Union

from cas_plugin.errors import GeometryError
from cas_plugin.geometry.frames import Slot, _number

__all__ = ["Edge", "FEATURE_KINDS", "Face", "Feature", "Vertex", "feature_from_data"]

FEATURE_KINDS = ("vertex", "edge", "face")


def _vector(raw, dim: int, where: str) -> tuple[Fraction, ...]:
    if not isinstance(raw, (list, tuple)) or len(raw) != dim:
        raise GeometryError(f"a {dim}D vector needs {dim} numbers", field=where, value=raw)
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(raw))


def _slots(raw, dim: int, where: str) -> tuple[Slot, ...]:
    if not isinstance(raw, (list, tuple)) or len(raw) != dim:
        raise GeometryError(f"a {dim}D point needs {dim} entries", field=where, value=raw,
                            hint="each entry is 'u' (unknown), 'k' (known) or a number")
    return tuple(Slot.parse(v, f"{where}[{i}]") for i, v in enumerate(raw))


@dataclass(frozen=True)
class Vertex:
    """A vertex: a point of the object (slots), optionally named.

    >>> Vertex.from_data({"kind": "vertex", "point": ["u", "u", 0]}, dim=3).dim
    3
    """

    point: tuple[Slot, ...]
    name: str = ""

    kind = "vertex"

    @property
    def dim(self) -> int:
        return len(self.point)

    @classmethod
    def from_data(cls, data: Mapping, dim: int, where: str = "feature") -> "Vertex":
        _only(data, ("kind", "point", "name"), where)
        return cls(_slots(data.get("point"), dim, f"{where}.point"), _name(data, where))

    def to_data(self) -> dict:
        out = {"kind": "vertex", "point": [s.to_data() for s in self.point]}
        return {**out, "name": self.name} if self.name else out


@dataclass(frozen=True)
class Edge:
    """An edge: a line through ``point`` (slots) along ``direction`` (exact, non-zero).

    For a planar edge that carries the contact normal, ``offset`` may replace the point
    (see the module docstring).  The planar normal is the direction turned by -90 degrees,
    ``(d_y, -d_x)``, as in eqs. (12)-(13).

    >>> Edge.from_data({"kind": "edge", "direction": [0, 0, 0], "point": [0, 0, 0]}, dim=3)
    Traceback (most recent call last):
    ...
    cas_plugin.errors.GeometryError: field feature.direction: zero-length edge direction ...
    """

    direction: tuple[Fraction, ...]
    point: tuple[Slot, ...] | None = None
    offset: Slot | None = None
    name: str = ""

    kind = "edge"

    def __post_init__(self):
        _check_edge(self.direction, self.point, self.offset, "feature")

    @property
    def dim(self) -> int:
        return len(self.direction)

    @classmethod
    def from_data(cls, data: Mapping, dim: int, where: str = "feature") -> "Edge":
        _only(data, ("kind", "direction", "point", "offset", "name"), where)
        direction = _vector(data.get("direction"), dim, f"{where}.direction")
        point = _slots(data["point"], dim, f"{where}.point") if "point" in data else None
        offset = Slot.parse(data["offset"], f"{where}.offset") if "offset" in data else None
        _check_edge(direction, point, offset, where)
        return cls(direction, point, offset, _name(data, where))

    def to_data(self) -> dict:
        out = {"kind": "edge", "direction": [Slot("fixed", v).to_data() for v in self.direction]}
        if self.point is not None:
            out["point"] = [s.to_data() for s in self.point]
        else:
            out["offset"] = self.offset.to_data()
        return {**out, "name": self.name} if self.name else out


@dataclass(frozen=True)
class Face:
    """A face: a plane with an exact unit ``normal`` and an ``offset`` (slot, see module).

    >>> Face.from_data({"kind": "face", "normal": [0, 0, 2], "offset": "u"}, dim=3)
    Traceback (most recent call last):
    ...
    cas_plugin.errors.GeometryError: field feature.normal: a known face normal must be a unit
    vector (value: [0, 0, 2]). its squared length is 4; use e.g. [0, 0, 1] or [3/5, 4/5, 0]
    """

    normal: tuple[Fraction, ...]
    offset: Slot
    name: str = ""

    kind = "face"

    def __post_init__(self):
        _check_normal(self.normal, "feature")

    @property
    def dim(self) -> int:
        return 3

    @classmethod
    def from_data(cls, data: Mapping, dim: int, where: str = "feature") -> "Face":
        _only(data, ("kind", "normal", "offset", "name"), where)
        if dim != 3:
            raise GeometryError("a face exists only in 3D (a planar contact uses an edge)",
                                field=f"{where}.kind", value="face")
        normal = _vector(data.get("normal"), 3, f"{where}.normal")
        if "offset" not in data:
            raise GeometryError("a face needs an offset", field=f"{where}.offset",
                                hint="'u' (unknown), 'k' (known) or a number")
        offset = Slot.parse(data["offset"], f"{where}.offset")
        _check_normal(normal, where)
        return cls(normal, offset, _name(data, where))

    def to_data(self) -> dict:
        out = {"kind": "face", "normal": [Slot("fixed", v).to_data() for v in self.normal],
               "offset": self.offset.to_data()}
        return {**out, "name": self.name} if self.name else out


def _shown(vector):
    return [int(v) if v.denominator == 1 else str(v) for v in vector]


def _check_edge(direction, point, offset, where):
    if all(v == 0 for v in direction):
        raise GeometryError("zero-length edge direction", field=f"{where}.direction",
                            value=_shown(direction),
                            hint="an edge needs a non-zero direction vector")
    if (point is None) == (offset is None):
        raise GeometryError("an edge needs exactly one of point and offset", field=where,
                            hint="point: a point of the line; offset: its term in eps.n "
                                 "(planar contacts only)")
    if point is not None and len(point) != len(direction):
        raise GeometryError("edge point and direction differ in dimension",
                            field=f"{where}.point", value=[s.to_data() for s in point])


def _check_normal(normal, where):
    if len(normal) != 3:
        raise GeometryError("a face exists only in 3D (a planar contact uses an edge)",
                            field=f"{where}.kind", value="face")
    norm2 = sum(v * v for v in normal)
    if norm2 != 1:
        raise GeometryError("a known face normal must be a unit vector",
                            field=f"{where}.normal", value=_shown(normal),
                            hint=f"its squared length is {norm2}; use e.g. [0, 0, 1] or "
                                 "[3/5, 4/5, 0]")


Feature = Union[Vertex, Edge, Face]
_CLASSES = {"vertex": Vertex, "edge": Edge, "face": Face}


def _only(data, keys, where):
    extra = sorted(set(data) - set(keys))
    if extra:
        raise GeometryError("unknown feature field", field=f"{where}.{extra[0]}",
                            hint=f"a {data.get('kind')} has: {', '.join(keys)}")


def _name(data, where):
    name = data.get("name", "")
    if not isinstance(name, str) or (name and not name.isalnum()):
        raise GeometryError("a feature name is letters and digits", field=f"{where}.name",
                            value=name)
    return name


def feature_from_data(data, dim: int, where: str = "feature") -> Feature:
    """Build a feature from its spec mapping (``kind: vertex | edge | face``).

    Raises
    ------
    GeometryError
        For an unknown kind, a wrong dimension, a zero edge direction or a non-unit normal.

    Examples
    --------
    >>> feature_from_data({"kind": "face", "normal": [1, 0, 0], "offset": "u"}, dim=3).kind
    'face'
    >>> feature_from_data({"kind": "cylinder"}, dim=3)
    Traceback (most recent call last):
    ...
    cas_plugin.errors.GeometryError: field feature.kind: unknown feature kind (value: 'cylinder').
    kinds: vertex, edge, face
    """
    if not isinstance(data, Mapping):
        raise GeometryError("a feature must be a mapping", field=where, value=data,
                            hint="e.g. {kind: vertex, point: [u, u, u]}")
    kind = data.get("kind")
    if kind not in _CLASSES:
        raise GeometryError("unknown feature kind", field=f"{where}.kind", value=kind,
                            hint=f"kinds: {', '.join(FEATURE_KINDS)}")
    return _CLASSES[kind].from_data(data, dim, where)
