"""Principal contacts (PCs) and contact formations, derived from the closure equation.

Each point contact gives one equation: the kinematic closure residual of eq. (2),
``eps = T_o^g(t) T_g^m C^m - T_o^c C^c`` (manipulated-object point minus environment
point, world frame), projected on the contact normal ``n`` as in eq. (3):
``F = eps . n``.  The time-varying contact coordinates drop out because ``n`` is
orthogonal to the feature that carries them.  Contact normals:

* vertex-edge / edge-vertex (planar): the edge normal, the edge direction turned by
  -90 degrees (eqs. 12-13);
* vertex-face / face-vertex (spatial): the face normal (eq. 19);
* edge-edge (spatial, crossing edges): ``d_m x d_e``, manipulated edge direction cross
  environment edge direction (order guessed: the paper gives no edge-edge equation).

A formation (several PCs) is one model whose equations share the parameters of the
two objects' poses and features.  Equations are expanded and reduced modulo the
circle relations of every cos/sin pair, a normal form with each sine of degree <= 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import sympy

from cas_plugin.errors import GeometryError
from cas_plugin.geometry.features import Edge, Feature, Vertex, feature_from_data
from cas_plugin.geometry.frames import ParameterBook, PoseSpec, gripper_pose, reduce_circles
from cas_plugin.model.contact_model import ContactModel, line_of_action_text, model_from_mapping

__all__ = [
    "CONVENTIONS",
    "PRINCIPAL_CONTACTS",
    "Side",
    "contact_formation",
    "edge_edge",
    "edge_face",
    "edge_vertex",
    "face_edge",
    "face_face",
    "face_vertex",
    "line_of_action",
    "planar_edge_edge",
    "vertex_edge",
    "vertex_face",
]

# (dim, manipulated feature, environment feature) -> principal contact name
PRINCIPAL_CONTACTS = {
    (2, "vertex", "edge"): "vertex-edge",
    (2, "edge", "vertex"): "edge-vertex",
    (3, "vertex", "face"): "vertex-face",
    (3, "face", "vertex"): "face-vertex",
    (3, "edge", "edge"): "edge-edge",
}
CONVENTIONS = (
    "Derived by cas_plugin.geometry from the closure equation (2) projected on the contact "
    "normal (3). Conventions: gripper rotation R(theta) (planar) and Rz(alpha) Ry(beta) "
    "Rx(gamma) (eq. 19); object and environment rotations use the same Z-Y-X composition "
    "(guessed; it reproduces K1-K3 of eq. 19 with the face normal along the environment z "
    "axis); planar edge normal = edge direction turned by -90 degrees (from eqs. 12-13); an "
    "edge/face offset parameter is the feature's term in eps.n, -n.c on the environment and "
    "+n.c on the manipulated object (guessed: the only sign convention under which eqs. 12 "
    "and 13 both hold as printed)")
_ROLES = {"environment": ("e", "world"), "object": ("m", "gripper")}
_KIND_NOTES = {  # conventions that only some contacts use
    "edge-edge": "crossing-edge normal n = d_m x d_e, manipulated edge direction first (order "
                 "guessed: the paper gives no edge-edge equation; the opposite order only "
                 "flips the sign of F)",
}


@dataclass(frozen=True)
class Side:
    """One object of a contact: its pose in its reference frame and its features.

    Parameters
    ----------
    role : {"environment", "object"}
        The environment object (reference frame: world) or the manipulated object
        (reference frame: gripper).
    pose : PoseSpec
    features : tuple of Feature

    Examples
    --------
    >>> env = Side.from_data({"rotation": {"z": "u"},
    ...     "features": [{"kind": "edge", "direction": [1, 0], "offset": "u"}]},
    ...     "environment", dim=2)
    >>> env.features[0].kind, env.pose.angles()
    ('edge', ('z',))
    """

    role: str
    pose: PoseSpec
    features: tuple[Feature, ...]

    def __post_init__(self):
        if self.role not in _ROLES:
            raise GeometryError("a side is the 'environment' or the manipulated 'object'",
                                field="role", value=self.role)
        if not self.features:
            raise GeometryError(f"the {self.role} side has no feature", field="features",
                                hint="list at least one vertex, edge or face")
        for i, f in enumerate(self.features):
            if f.dim != self.pose.dim:
                raise GeometryError(f"a {f.dim}D {f.kind} on a {self.pose.dim}D {self.role}",
                                    field=f"{self.role}.features[{i}]", value=f.kind,
                                    hint="all features of a contact have the pose's dimension")

    @classmethod
    def from_data(cls, data: Mapping, role: str, dim: int, where: str | None = None) -> "Side":
        """Read ``{rotation: ..., translation: ..., features: [...]}``."""
        where = where or role
        if not isinstance(data, Mapping):
            raise GeometryError("a side must be a mapping", field=where, value=data,
                                hint="keys: rotation, translation, features")
        extra = sorted(set(data) - {"rotation", "translation", "features"})
        if extra:
            raise GeometryError("unknown side field", field=f"{where}.{extra[0]}",
                                hint="keys: rotation, translation, features")
        pose = PoseSpec.from_data({k: data[k] for k in ("rotation", "translation") if k in data},
                                  dim, where)
        raw = data.get("features")
        if not isinstance(raw, list) or not raw:
            raise GeometryError("a side needs a non-empty list of features",
                                field=f"{where}.features", value=raw)
        feats = tuple(feature_from_data(f, dim, f"{where}.features[{i}]")
                      for i, f in enumerate(raw))
        return cls(role, pose, feats)

    def to_data(self) -> dict:
        """The spec form of the side."""
        return {**self.pose.to_data(), "features": [f.to_data() for f in self.features]}


@dataclass
class _Placed:
    """A feature realised in its side's reference frame."""

    kind: str
    side: str
    point: sympy.Matrix | None = None  # reference frame
    direction: sympy.Matrix | None = None  # reference frame
    normal: sympy.Matrix | None = None  # reference frame (edge in 2D, face)
    term: sympy.Expr | None = None  # the feature's term in eps.n (reference frame)
    label: str = ""
    quantities: list = field(default_factory=list)


class _Scene:
    """Allocates the parameters of both sides and realises their features."""

    def __init__(self, dim: int, env: Side, obj: Side):
        for side, role in ((env, "environment"), (obj, "object")):
            if not isinstance(side, Side) or side.role != role:
                raise GeometryError(f"expected the {role} side", field=role,
                                    value=getattr(side, "role", side))
            if side.pose.dim != dim:
                raise GeometryError(f"the {role} is {side.pose.dim}D in a {dim}D contact",
                                    field=role, value=side.pose.dim)
        self.dim = dim
        self.book = ParameterBook()
        self.grip, self.sensors, self.angles = gripper_pose(dim)
        self.placed = {"environment": self._place(env), "object": self._place(obj)}

    def _place(self, side: Side) -> list[_Placed]:
        tag, frame = _ROLES[side.role]
        owner = "environment" if side.role == "environment" else "manipulated object"
        pose = side.pose.realise(self.book, tag, owner, frame)
        # feature slots live in the object's own frame; it is the reference frame only when
        # the pose is the identity
        identity = all(a.status == "fixed" and a.value == (1, 0) for _, a in side.pose.rotation) \
            and all(t.status == "fixed" and t.value == 0 for t in side.pose.translation)
        local = f"{frame} frame" if identity else f"{owner} frame"
        # features that allocate the same parameter letters are numbered when there are several
        groups = [_group(f) for f in side.features]
        seen: dict[str, int] = {}
        out = []
        for f, group in zip(side.features, groups):
            seen[group] = seen.get(group, 0) + 1
            index = f.name or (str(seen[group]) if groups.count(group) > 1 else "")
            out.append(self._place_feature(f, side.role, tag, local, owner, pose, index))
        return out

    def _point(self, slots, prefix, what, pose):
        names = [f"{prefix}_{'xyz'[i]}" for i in range(len(slots))]
        local = self.book.scalars(names, slots, what)
        return pose.point(local)

    def _place_feature(self, f: Feature, role, tag, local, owner, pose, index) -> _Placed:
        sign = -1 if role == "environment" else 1  # the sign of this side's point in eps (eq. 2)
        label = f"{f.kind}{index}"
        placed = _Placed(f.kind, role, label=label)
        where = f"{owner} {f.kind}{(' ' + index) if index else ''}"
        frame = _ROLES[role][1]
        if isinstance(f, Vertex):
            placed.point = self._point(f.point, f"v{tag}{index}", f"the {where} position in the "
                                       f"{local}", pose)
            placed.quantities.append((f"{label}_in_{frame}", list(placed.point)))
            return placed
        if isinstance(f, Edge):
            if self.dim == 3 and f.point is None:
                raise GeometryError("a spatial edge needs a point", field=f"{role}.{label}",
                                    value="offset", hint="an offset replaces the point only for "
                                                         "a planar edge")
            placed.direction = pose.vector(list(f.direction))
            if self.dim == 2:
                placed.normal = sympy.Matrix([placed.direction[1], -placed.direction[0]])
        else:
            placed.normal = pose.vector(list(f.normal))
        if getattr(f, "point", None) is not None:
            placed.point = self._point(f.point, f"l{tag}{index}",
                                       f"a point of the {where} ({local})", pose)
        if placed.normal is not None:
            if f.offset is not None:
                offset = self.book.scalar(f"d{tag}{index}", f.offset,
                                          f"the {where} offset (its term {'+' if sign > 0 else '-'}"
                                          f"n.c in eps.n, {local})")
                placed.term = offset + sign * _dot(placed.normal, pose.translation)
            else:
                placed.term = sign * _dot(placed.normal, placed.point)
            placed.quantities.append((f"{label}_normal_in_{frame}", list(placed.normal)))
            placed.quantities.append((f"{label}_offset", [placed.term]))
        else:
            placed.quantities.append((f"{label}_direction_in_{frame}", list(placed.direction)))
            # the line's moment d x c is what the geometry fixes (c slides along the edge)
            placed.quantities.append((f"{label}_moment_in_{frame}",
                                      list(placed.direction.cross(placed.point))))
        return placed

    def world_point(self, p: _Placed) -> sympy.Matrix:
        return self.grip.point(p.point) if p.side == "object" else p.point

    def world_vector(self, v, side) -> sympy.Matrix:
        return self.grip.vector(v) if side == "object" else v

    def equation(self, m: _Placed, e: _Placed) -> tuple[str, sympy.Expr]:
        """The projected residual of one point contact between ``m`` and ``e``."""
        kind = PRINCIPAL_CONTACTS.get((self.dim, m.kind, e.kind))
        if kind is None:
            pcs = ", ".join(f"{a}-{b} ({d}D)" for d, a, b in PRINCIPAL_CONTACTS)
            raise GeometryError(f"no principal contact between a {m.kind} of the manipulated "
                                f"object and a {e.kind} of the environment in {self.dim}D",
                                field="pairs", value=f"{m.kind}-{e.kind}",
                                hint=f"principal contacts: {pcs}")
        if kind == "edge-edge":  # spatial edges always have a point (checked when placed)
            n = self.world_vector(m.direction, "object").cross(e.direction)
            eps = self.world_point(m) - self.world_point(e)
            return kind, _dot(n, eps)
        vertex, plane = (m, e) if m.kind == "vertex" else (e, m)
        n = self.world_vector(plane.normal, plane.side)
        vsign = 1 if vertex.side == "object" else -1
        # the plane side's point enters eps.n only through its (constant) term
        plane_term = plane.term + (_dot(n, self.grip.translation) if plane.side == "object" else 0)
        return kind, vsign * _dot(n, self.world_point(vertex)) + plane_term


def _group(f: Feature) -> str:
    """The parameter family a feature allocates: vertex ``v``, edge point ``l``, offset ``d``."""
    return "offset" if getattr(f, "offset", None) is not None else f.kind


def _dot(a, b) -> sympy.Expr:
    return sum((x * y for x, y in zip(a, b)), sympy.Integer(0))


def line_of_action(scene: _Scene, m, e) -> tuple:
    """``(f, P, d)`` of the point contact between object feature ``m`` and environment ``e``.

    The contact's wrench is ``(f, P x d)`` (planar ``(f_x, f_y, P_x d_y - P_y d_x)``): the
    force ``f`` along the contact normal, ``P`` a point of its line of action, ``d`` the
    normal itself (``f`` scaled to stay polynomial for crossing edges), all in the world frame.
    """
    kind = PRINCIPAL_CONTACTS.get((scene.dim, m.kind, e.kind))
    if kind is None:
        scene.equation(m, e)  # raises the GeometryError naming the principal contacts
    if kind == "edge-edge":
        # crossing edges: the line of action passes through the crossing point
        # c = a + tau d_e, with tau = -num/den from (c - b) . (d_m x n) = 0; den = -|n|^2 != 0,
        # and the column is scaled by den (the same line of action, a polynomial wrench)
        d_m, d_e = scene.world_vector(m.direction, "object"), e.direction
        n = d_m.cross(d_e)
        a, b = scene.world_point(e), scene.world_point(m)
        num, den = _dot(a - b, d_m.cross(n)), _dot(d_e, d_m.cross(n))
        return den * n, den * a - num * d_e, n
    vertex, plane = (m, e) if m.kind == "vertex" else (e, m)
    n = scene.world_vector(plane.normal, plane.side)
    return n, scene.world_point(vertex), n


def _pairs_of(pairs, env: Side, obj: Side):
    if pairs is None:
        if len(env.features) == 1:
            pairs = [(i, 0) for i in range(len(obj.features))]
        elif len(obj.features) == 1:
            pairs = [(0, j) for j in range(len(env.features))]
        else:
            raise GeometryError("several features on both sides: say which touch which",
                                field="pairs", hint="pairs: [[object index, environment index], "
                                                    "...]")
    out = []
    for k, pair in enumerate(pairs):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise GeometryError("a pair is [object feature index, environment feature index]",
                                field=f"pairs[{k}]", value=pair)
        i, j = pair
        if not (isinstance(i, int) and 0 <= i < len(obj.features)):
            raise GeometryError("no such object feature", field=f"pairs[{k}]", value=pair)
        if not (isinstance(j, int) and 0 <= j < len(env.features)):
            raise GeometryError("no such environment feature", field=f"pairs[{k}]", value=pair)
        out.append((i, j))
    if len(set(out)) != len(out):
        raise GeometryError("a point contact is listed twice", field="pairs", value=pairs)
    return out


def contact_formation(dim: int, env: Side, obj: Side, *, name: str, pairs=None, title: str = "",
                      description: str = "", source: str = "",
                      expect: Sequence[str] | None = None) -> ContactModel:
    """A contact model with one equation per point contact between the two sides.

    Parameters
    ----------
    dim : {2, 3}
    env, obj : Side
        The environment and the manipulated object.
    name : str
        Model name.
    pairs : list of (int, int), optional
        ``(object feature, environment feature)`` per point contact; by default every
        feature of the side with several features touches the other side's single one.
    title, description, source : str
        Text for the model file; the description is followed by the list of unknown,
        known and fixed parts, and the source by the conventions used.
    expect : sequence of str, optional
        The principal contact each pair must be (e.g. ``["vertex-face"]``).

    Returns
    -------
    ContactModel
        Built through :func:`cas_plugin.model.contact_model.model_from_mapping` from the printed
        expressions, so it equals the model its YAML file loads to.

    Examples
    --------
    >>> env = Side.from_data({"rotation": {"z": "u"},
    ...     "features": [{"kind": "edge", "direction": [1, 0], "offset": "u"}]},
    ...     "environment", dim=2)
    >>> obj = Side.from_data({"features": [{"kind": "vertex", "point": ["u", "u"]}]},
    ...     "object", dim=2)
    >>> m = contact_formation(2, env, obj, name="ve")
    >>> m.parameters, m.constraints
    (('ce', 'se', 'de', 'vm_x', 'vm_y'), (ce**2 + se**2 - 1,))
    >>> m.equations[0]  # eq. (12) with p1..p5 = ce, se, vm_x, vm_y, de
    -ce*y + de + se*x + vm_x*(-ce*sin(theta) + se*cos(theta)) + vm_y*(-ce*cos(theta) - se*sin(theta))
    """
    scene = _Scene(dim, env, obj)
    pairs = _pairs_of(pairs, env, obj)
    if expect is not None and len(pairs) != len(expect):
        raise GeometryError(f"this builder makes {len(expect)} point contact(s) "
                            f"({', '.join(expect)}), the sides give {len(pairs)}",
                            field="features", value=len(pairs),
                            hint="check the number of features of each side")
    kinds, equations = [], []
    for k, (i, j) in enumerate(pairs):
        kind, eq = scene.equation(scene.placed["object"][i], scene.placed["environment"][j])
        if expect is not None and kind != expect[k]:
            raise GeometryError(f"this builder makes {expect[k]} contacts, not {kind}",
                                field="features", value=kind,
                                hint="check the feature kinds of the object and the environment")
        kinds.append(kind)
        equations.append(eq)
    # the lines of action of the same scene ride along, so that a composition of this model
    # (a task state) can be sensed by force-torque too (cas_plugin.geometry.wrench)
    lines = [line_of_action_text(line_of_action(scene, scene.placed["object"][i],
                                          scene.placed["environment"][j])) for i, j in pairs]
    return _model(scene, equations, kinds, name, title, description, source, lines)


def _model(scene: _Scene, equations, kinds, name, title, description, source,
           wrenches=None) -> ContactModel:
    book = scene.book
    sensor_pairs = [(sympy.cos(sympy.Symbol(a)), sympy.sin(sympy.Symbol(a))) for a in scene.angles]
    pairs = sensor_pairs + book.pairs
    # group by the symbols that enter linearly (positions, offsets) as the paper prints them
    paired = {str(s) for pair in book.pairs for s in pair}
    linear = [sympy.Symbol(n) for n in list(scene.sensors) + book.parameters
              if n not in scene.angles and n not in paired]
    eqs = [sympy.collect(reduce_circles(e, pairs), linear) for e in equations]
    unknown = {sympy.Symbol(p) for p in book.parameters if p not in book.known}
    quantities = {}
    for side in ("environment", "object"):
        for placed in scene.placed[side]:
            for qname, comps in placed.quantities:
                comps = [reduce_circles(c, book.pairs) for c in comps]
                if any(c.free_symbols & unknown for c in comps):
                    quantities[f"{'env' if side == 'environment' else 'obj'}_{qname}"] = comps
    summary = book.summary()
    kinds_text = ", ".join(kinds)
    text = (description.strip() + " " if description else "") + (
        f"{len(eqs)} point contact(s): {kinds_text}. " if len(eqs) > 1 else "") + summary
    data = {
        "name": name,
        "title": title or f"{kinds_text} ({scene.dim}D)",
        "description": text,
        "sensors": list(scene.sensors),
        "angles": list(scene.angles),
        "parameters": list(book.parameters),
        "equations": [str(e) for e in eqs],
        "constraints": [str(h) for h in book.constraints],
        "quantities": {q: [str(c) for c in comps] for q, comps in quantities.items()},
        "source": (source.strip() + ". " if source else "") + CONVENTIONS + "".join(
            f"; {_KIND_NOTES[k]}" for k in dict.fromkeys(kinds) if k in _KIND_NOTES) + ".",
    }
    if book.known:
        data["known"] = list(book.known)
    if wrenches:
        data["wrenches"] = wrenches
    return model_from_mapping(data)


def _single(kind: str, dim: int):
    def build(env: Side, obj: Side, *, name: str, title: str = "", description: str = "",
              source: str = "") -> ContactModel:
        return contact_formation(dim, env, obj, name=name, pairs=[(0, 0)], title=title,
                                 description=description, source=source, expect=[kind])
    build.__name__ = kind.replace("-", "_")
    build.__doc__ = (f"The {dim}D {kind} principal contact (first {kind.split('-')[0]} of the "
                     f"manipulated object on the first {kind.split('-')[1]} of the environment)."
                     "\n\nSee :func:`contact_formation` for the parameters.")
    return build


vertex_edge = _single("vertex-edge", 2)
edge_vertex = _single("edge-vertex", 2)
vertex_face = _single("vertex-face", 3)
face_vertex = _single("face-vertex", 3)
edge_edge = _single("edge-edge", 3)


def _formation(kind: str, dim: int, pcs: str, count: int, doc: str):
    def build(env: Side, obj: Side, *, name: str, title: str = "", description: str = "",
              source: str = "") -> ContactModel:
        return contact_formation(dim, env, obj, name=name, title=title, description=description,
                                 source=source, expect=[pcs] * count)
    build.__name__ = kind
    build.__doc__ = doc + "\n\nSee :func:`contact_formation` for the parameters."
    return build


planar_edge_edge, edge_face, face_edge, face_face = (_formation(*spec) for spec in (
    ("planar_edge_edge", 2, "vertex-edge", 2, "Planar edge-edge formation: two vertices of the "
     "manipulated object on one environment edge (two vertex-edge PCs)."),
    ("edge_face", 3, "vertex-face", 2, "Edge-face formation: the two end vertices of a manipulated "
     "edge on one environment face (two vertex-face PCs)."),
    ("face_edge", 3, "face-vertex", 2, "Face-edge formation: the two end vertices of an environment "
     "edge on one face of the manipulated object (two face-vertex PCs)."),
    ("face_face", 3, "vertex-face", 3, "Face-face formation: three vertices of a manipulated face "
     "on one environment face (three vertex-face PCs)."),
))
