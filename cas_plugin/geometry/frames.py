"""Frames, rotations and poses with unknown, known or fixed parts.

Every scalar of a geometric description is a :class:`Slot`: *unknown* (a new
model parameter), *known* (a parameter listed under ``known:``: the estimator
knows its value, the analysis keeps it generic) or *fixed* (an exact number).
An angle is an :class:`AngleSlot`; unknown and known angles become a cos/sin
parameter pair with the circle constraint ``c**2 + s**2 - 1``.

Conventions (paper, eq. 19): a spatial rotation is ``Rz(a) Ry(b) Rx(c)``; the
gripper pose is ``(x, y, z)`` and ``Rz(alpha) Ry(beta) Rx(gamma)``, the planar
gripper pose ``(x, y)`` and ``R(theta)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Mapping, Sequence

import sympy

from cas_plugin.errors import GeometryError

__all__ = [
    "AXES",
    "AngleSlot",
    "PLANAR_SENSORS",
    "ParameterBook",
    "Pose",
    "PoseSpec",
    "SPATIAL_SENSORS",
    "Slot",
    "gripper_pose",
    "planar_rotation",
    "reduce_circles",
    "rotation_x",
    "rotation_y",
    "rotation_z",
]

AXES = ("z", "y", "x")  # composition order of a spatial rotation: R = Rz Ry Rx (eq. 19)
PLANAR_SENSORS = ("theta", "x", "y")
SPATIAL_SENSORS = ("x", "y", "z", "alpha", "beta", "gamma")
_PLANAR_ANGLES = ("theta",)
_SPATIAL_ANGLES = ("alpha", "beta", "gamma")
_UNKNOWN = ("u", "unknown")
_KNOWN = ("k", "known")
_EXACT_DEGREES = {0: (1, 0), 90: (0, 1), 180: (-1, 0), 270: (0, -1)}


def _status_word(raw) -> str | None:
    """``"unknown"`` or ``"known"`` for the words (and their letters) a spec writes, else None."""
    word = raw.strip().lower() if isinstance(raw, str) else None
    return "unknown" if word in _UNKNOWN else "known" if word in _KNOWN else None


def _number(raw, where: str) -> Fraction:
    """An exact rational from an int, a decimal literal or a ``"p/q"`` string."""
    if isinstance(raw, bool):
        raise GeometryError("a number is expected", field=where, value=raw)
    if isinstance(raw, Fraction):
        return raw
    if isinstance(raw, int):
        return Fraction(raw)
    if isinstance(raw, (float, str)):
        try:
            # the decimal as written, never the binary float
            return Fraction(str(raw).strip())
        except (ValueError, ZeroDivisionError):
            pass
    raise GeometryError("not an exact number", field=where, value=raw,
                        hint="write an integer, a decimal or a fraction such as '3/5'")


class _Parsed:
    """The front both slot kinds share: an instance passes, ``u``/``k`` words give a status."""

    @classmethod
    def parse(cls, raw, where: str | None = None):
        """Read ``u``/``unknown``, ``k``/``known`` or the slot's fixed form (``_fixed``)."""
        if isinstance(raw, cls):
            return raw
        word = _status_word(raw)
        return cls(word) if word else cls._fixed(raw, where or cls._FIELD)


def _rational(value: Fraction) -> sympy.Rational:
    return sympy.Rational(value.numerator, value.denominator)


@dataclass(frozen=True)
class Slot(_Parsed):
    """How one scalar enters a model: ``unknown``, ``known`` or ``fixed`` to ``value``.

    Examples
    --------
    >>> Slot.parse("u"), Slot.parse(0.5)
    (Slot(status='unknown', value=None), Slot(status='fixed', value=Fraction(1, 2)))
    """

    status: str
    value: Fraction | None = None

    _FIELD = "slot"

    @classmethod
    def _fixed(cls, raw, where: str) -> "Slot":
        """Read an exact number (``parse`` reads ``u``/``unknown`` and ``k``/``known``)."""
        try:
            return cls("fixed", _number(raw, where))
        except GeometryError:
            raise GeometryError("not a slot", field=where, value=raw,
                                hint="use 'u' (unknown), 'k' (known) or an exact number") from None

    def to_data(self):
        """The spec form: ``"u"``, ``"k"`` or the number."""
        if self.status == "fixed":
            v = self.value
            return int(v) if v.denominator == 1 else f"{v.numerator}/{v.denominator}"
        return "u" if self.status == "unknown" else "k"


@dataclass(frozen=True)
class AngleSlot(_Parsed):
    """An angle: ``unknown``/``known`` (a cos/sin pair) or ``fixed`` to an exact (cos, sin).

    Examples
    --------
    >>> AngleSlot.parse(90).value, AngleSlot.parse(["3/5", "4/5"]).value
    ((Fraction(0, 1), Fraction(1, 1)), (Fraction(3, 5), Fraction(4, 5)))
    """

    status: str
    value: tuple[Fraction, Fraction] | None = None

    _FIELD = "angle"

    @classmethod
    def _fixed(cls, raw, where: str) -> "AngleSlot":
        """Read a multiple of 90 (degrees) or a rational ``[cos, sin]`` pair (``parse``: also u, k)."""
        if isinstance(raw, (list, tuple)):
            if len(raw) != 2:
                raise GeometryError("a fixed angle pair needs exactly [cos, sin]", field=where,
                                    value=raw)
            c, s = (_number(v, where) for v in raw)
            if c * c + s * s != 1:
                raise GeometryError("the [cos, sin] pair is not on the unit circle", field=where,
                                    value=raw, hint="e.g. [3/5, 4/5]: cos**2 + sin**2 must be 1")
            return cls("fixed", (c, s))
        if isinstance(raw, (int, float, str)) and not isinstance(raw, bool):
            try:
                degrees = _number(raw, where)
            except GeometryError:
                degrees = None
            if degrees is not None and degrees.denominator == 1 and int(degrees) % 90 == 0:
                c, s = _EXACT_DEGREES[int(degrees) % 360]
                return cls("fixed", (Fraction(c), Fraction(s)))
            if degrees is not None:
                raise GeometryError("a fixed angle in degrees must be a multiple of 90",
                                    field=where, value=raw,
                                    hint="other angles: give the exact pair [cos, sin], "
                                         "e.g. [3/5, 4/5]")
        raise GeometryError("not an angle slot", field=where, value=raw,
                            hint="use 'u' (unknown), 'k' (known), a multiple of 90 degrees or "
                                 "[cos, sin]")

    def to_data(self):
        """The spec form: ``"u"``, ``"k"``, degrees or ``[cos, sin]``."""
        if self.status != "fixed":
            return "u" if self.status == "unknown" else "k"
        for degrees, pair in _EXACT_DEGREES.items():
            if self.value == pair:
                return degrees
        return [Slot("fixed", v).to_data() for v in self.value]


@dataclass
class ParameterBook:
    """The parameters a geometric construction allocates, with their meaning.

    Examples
    --------
    >>> book = ParameterBook()
    >>> book.angle("ce", AngleSlot.parse("u"), "the environment rotation")
    (ce, se)
    >>> book.scalar("d", Slot.parse("k"), "an offset"), book.parameters, book.known
    (d, ['ce', 'se', 'd'], ['d'])
    >>> book.constraints
    [ce**2 + se**2 - 1]
    """

    parameters: list[str] = field(default_factory=list)
    known: list[str] = field(default_factory=list)
    constraints: list[sympy.Expr] = field(default_factory=list)
    meaning: list[tuple[str, tuple[str, ...], str]] = field(default_factory=list)
    pairs: list[tuple[sympy.Symbol, sympy.Symbol]] = field(default_factory=list)

    def _declare(self, name: str, status: str) -> sympy.Symbol:
        if name in self.parameters:
            raise GeometryError("two parts of the geometry claim the same parameter name",
                                field="parameters", value=name,
                                hint="give the features distinct names (field 'name')")
        self.parameters.append(name)
        if status == "known":
            self.known.append(name)
        return sympy.Symbol(name)

    def scalar(self, name: str, slot: Slot, what: str) -> sympy.Expr:
        """The expression of one scalar: a new symbol (unknown/known) or the fixed number."""
        return self.scalars([name], [slot], what)[0]

    def scalars(self, names: Sequence[str], slots: Sequence[Slot], what: str) -> list[sympy.Expr]:
        """Several scalars described together (a point): one line of meaning per status."""
        values = []
        groups: dict[str, list] = {}
        for name, slot in zip(names, slots):
            if slot.status == "fixed":
                values.append(_rational(slot.value))
                groups.setdefault("fixed", []).append(f"{name.rsplit('_', 1)[-1]} = "
                                                      f"{slot.to_data()}")
            else:
                values.append(self._declare(name, slot.status))
                groups.setdefault(slot.status, []).append(name)
        for status, items in groups.items():
            if status == "fixed":
                self.meaning.append(("fixed", (), f"{what}: {', '.join(items)}"))
            else:
                self.meaning.append((status, tuple(items), what))
        return values

    def angle(self, name: str, slot: AngleSlot, what: str) -> tuple[sympy.Expr, sympy.Expr]:
        """``(cos, sin)`` of an angle; unknown/known angles get the parameters ``c<name>``,
        ``s<name>`` (``name`` without its leading ``c``) and a circle constraint."""
        if slot.status == "fixed":
            self.meaning.append(("fixed", (), f"{what} fixed at {slot.to_data()} (degrees or "
                                              "[cos, sin])"))
            return _rational(slot.value[0]), _rational(slot.value[1])
        cname, sname = name, "s" + name[1:]
        cs = self._declare(cname, slot.status), self._declare(sname, slot.status)
        self.constraints.append(cs[0] ** 2 + cs[1] ** 2 - 1)
        self.pairs.append(cs)
        self.meaning.append((slot.status, (cname, sname), f"cos, sin of {what}"))
        return cs

    def summary(self) -> str:
        """What is unknown, known and fixed, in words (for a model's description)."""
        parts = []
        for status, label in (("unknown", "Unknown"), ("known", "Known to the estimator "
                                                                 "(generic values)"),
                              ("fixed", "Fixed")):
            items = [(f"{', '.join(names)}: {what}" if names else what)
                     for st, names, what in self.meaning if st == status]
            if items:
                parts.append(f"{label}: " + "; ".join(items) + ".")
        return " ".join(parts)


def planar_rotation(c, s) -> sympy.Matrix:
    """The planar rotation matrix of an angle with cosine ``c`` and sine ``s``.

    >>> planar_rotation(0, 1) * sympy.Matrix([1, 0])
    Matrix([
    [0],
    [1]])
    """
    return sympy.Matrix([[c, -s], [s, c]])


def rotation_z(c, s) -> sympy.Matrix:
    """Rotation about z (cos ``c``, sin ``s``)."""
    return sympy.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rotation_y(c, s) -> sympy.Matrix:
    """Rotation about y (cos ``c``, sin ``s``)."""
    return sympy.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rotation_x(c, s) -> sympy.Matrix:
    """Rotation about x (cos ``c``, sin ``s``).

    >>> rotation_z(0, 1) * rotation_y(1, 0) * rotation_x(1, 0) * sympy.Matrix([1, 0, 0])
    Matrix([
    [0],
    [1],
    [0]])
    """
    return sympy.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


_AXIS_ROTATION = {"z": rotation_z, "y": rotation_y, "x": rotation_x}


@dataclass(frozen=True)
class Pose:
    """A realised rigid transform ``u -> rotation * u + translation`` (sympy matrices)."""

    rotation: sympy.Matrix
    translation: sympy.Matrix

    def point(self, local) -> sympy.Matrix:
        """A point given in the local frame, in the reference frame."""
        return self.rotation * sympy.Matrix(local) + self.translation

    def vector(self, local) -> sympy.Matrix:
        """A direction given in the local frame, in the reference frame."""
        return self.rotation * sympy.Matrix(local)


@dataclass(frozen=True)
class PoseSpec:
    """Which parts of a frame's pose (in its reference frame) are unknown, known or fixed.

    Parameters
    ----------
    dim : {2, 3}
    rotation : tuple of (axis, AngleSlot)
        Spatial: axes among ``z, y, x`` composed as ``Rz Ry Rx`` (absent axes are not
        rotated); planar: at most one ``z`` angle.
    translation : tuple of Slot
        ``dim`` slots (default: the frame sits at the reference origin).

    Examples
    --------
    >>> spec = PoseSpec.from_data({"rotation": {"z": "u", "x": 0}}, dim=3)
    >>> book = ParameterBook()
    >>> pose = spec.realise(book, "e", "environment", "world")
    >>> book.parameters, pose.rotation[0, 1]
    (['ce_z', 'se_z'], -se_z)
    """

    dim: int
    rotation: tuple[tuple[str, AngleSlot], ...] = ()
    translation: tuple[Slot, ...] = ()

    def __post_init__(self):
        if self.dim not in (2, 3):
            raise GeometryError("a frame is planar (2) or spatial (3)", field="dim",
                                value=self.dim)
        allowed = ("z",) if self.dim == 2 else AXES
        axes = [a for a, _ in self.rotation]
        for a in axes:
            if a not in allowed:
                raise GeometryError(f"no rotation axis {a!r} in {self.dim}D", field="rotation",
                                    value=a, hint=f"axes: {', '.join(allowed)}")
        if len(set(axes)) != len(axes):
            raise GeometryError("a rotation axis is listed twice", field="rotation", value=axes)
        # keep the paper's composition order whatever order the caller listed
        ordered = tuple(sorted(self.rotation, key=lambda item: AXES.index(item[0])))
        object.__setattr__(self, "rotation", ordered)
        if not self.translation:
            object.__setattr__(self, "translation", (Slot("fixed", Fraction(0)),) * self.dim)
        if len(self.translation) != self.dim:
            raise GeometryError(f"a {self.dim}D translation has {self.dim} components",
                                field="translation", value=[s.to_data() for s in self.translation])

    @classmethod
    def from_data(cls, data: Mapping | None, dim: int, where: str = "pose") -> "PoseSpec":
        """Read ``{rotation: {z: u, y: k, x: 0}, translation: [u, u, 0]}``."""
        data = data or {}
        if not isinstance(data, Mapping):
            raise GeometryError("a pose must be a mapping", field=where, value=data,
                                hint="keys: rotation, translation")
        extra = sorted(set(data) - {"rotation", "translation"})
        if extra:
            raise GeometryError("unknown pose field", field=f"{where}.{extra[0]}",
                                hint="keys: rotation, translation")
        rot = data.get("rotation") or {}
        if not isinstance(rot, Mapping):
            raise GeometryError("rotation must map axes to angle slots", field=f"{where}.rotation",
                                value=rot, hint="e.g. {z: u, y: u, x: 0}")
        rotation = tuple((str(a), AngleSlot.parse(v, f"{where}.rotation.{a}"))
                         for a, v in rot.items())
        trans = data.get("translation") or ()
        if not isinstance(trans, (list, tuple)):
            raise GeometryError("translation must be a list", field=f"{where}.translation",
                                value=trans)
        translation = tuple(Slot.parse(v, f"{where}.translation[{i}]")
                            for i, v in enumerate(trans))
        return cls(dim, rotation, translation)

    def to_data(self) -> dict:
        """The spec form of the pose."""
        return {"rotation": {a: s.to_data() for a, s in self.rotation},
                "translation": [s.to_data() for s in self.translation]}

    def angles(self, status: str = "unknown") -> tuple[str, ...]:
        """Axes whose angle has the given status."""
        return tuple(a for a, s in self.rotation if s.status == status)

    def realise(self, book: ParameterBook, tag: str, owner: str, frame: str = "reference") -> Pose:
        """Allocate the pose's parameters in ``book`` (names ``c<tag>_<axis>``,
        ``t<tag>_<axis>``) and return the realised pose."""
        if self.dim == 2:
            rot = sympy.eye(2)
            for _, slot in self.rotation:
                rot = planar_rotation(*book.angle(f"c{tag}", slot,
                                                  f"the {owner} rotation ({frame} frame)"))
        else:
            rot = sympy.eye(3)
            for axis, slot in self.rotation:
                c, s = book.angle(f"c{tag}_{axis}", slot,
                                  f"the {owner} rotation about {axis} ({frame} frame)")
                rot = rot * _AXIS_ROTATION[axis](c, s)
        names = [f"t{tag}_{'xyz'[i]}" for i in range(self.dim)]
        trans = book.scalars(names, self.translation,
                             f"the {owner} frame origin in the {frame} frame")
        return Pose(rot, sympy.Matrix(trans))


def gripper_pose(dim: int) -> tuple[Pose, tuple[str, ...], tuple[str, ...]]:
    """The gripper pose from the sensors: ``(pose, sensors, angles)``.

    Planar: ``(x, y)`` and ``R(theta)``; spatial: ``(x, y, z)`` and
    ``Rz(alpha) Ry(beta) Rx(gamma)`` (paper, eq. 19).

    >>> pose, sensors, angles = gripper_pose(2)
    >>> sensors, pose.rotation[0, 1]
    (('theta', 'x', 'y'), -sin(theta))
    """
    if dim == 2:
        th = sympy.Symbol("theta")
        rot = planar_rotation(sympy.cos(th), sympy.sin(th))
        return Pose(rot, sympy.Matrix(sympy.symbols("x y"))), PLANAR_SENSORS, _PLANAR_ANGLES
    if dim == 3:
        a, b, g = sympy.symbols("alpha beta gamma")
        rot = (rotation_z(sympy.cos(a), sympy.sin(a)) * rotation_y(sympy.cos(b), sympy.sin(b))
               * rotation_x(sympy.cos(g), sympy.sin(g)))
        return Pose(rot, sympy.Matrix(sympy.symbols("x y z"))), SPATIAL_SENSORS, _SPATIAL_ANGLES
    raise GeometryError("a gripper moves in 2 or 3 dimensions", field="dim", value=dim)


def reduce_circles(expr, pairs: Sequence[tuple[sympy.Expr, sympy.Expr]]) -> sympy.Expr:
    """Expand ``expr`` and reduce it modulo ``c**2 + s**2 = 1`` for each (cos, sin) pair.

    The engine's normal form (:meth:`cas_plugin.algebra.polys.Ring.reduce_trig`): every ``c**k``
    with ``k >= 2`` is rewritten through ``c**2 = 1 - s**2``, so each cosine has degree at
    most 1 and two expressions equal on the circles give the same text.  Pairs are
    parameter symbols or ``(cos(a), sin(a))`` of a symbol ``a``.

    Examples
    --------
    >>> c, s = sympy.symbols("c s")
    >>> reduce_circles(c**2*s + c**3, [(c, s)])
    -c*s**2 + c - s**3 + s
    >>> t = sympy.Symbol("t")
    >>> reduce_circles(sympy.cos(t)**2 + sympy.sin(t)**2, [(sympy.cos(t), sympy.sin(t))])
    1
    """
    from cas_plugin.algebra.polys import Ring, cos_name, sin_name

    expr = sympy.sympify(expr) if not isinstance(expr, sympy.Basic) else expr
    if not expr.free_symbols:
        return sympy.expand(expr)
    names, ring_pairs, back = [], [], {}
    for c, s in pairs:
        if isinstance(c, sympy.cos):
            angle = c.args[0]
            cn, sn = cos_name(angle.name), sin_name(angle.name)
            back[sympy.Symbol(cn)], back[sympy.Symbol(sn)] = c, s
        else:
            cn, sn = c.name, s.name
        names += [cn, sn]
        ring_pairs.append((cn, sn))
    trig_args = {f.args[0] for f in expr.atoms(sympy.sin, sympy.cos)}
    names += sorted(str(x) for x in expr.free_symbols - trig_args if str(x) not in names)
    ring = Ring(names, ring_pairs)
    return ring.to_sympy(ring.from_sympy(expr)).xreplace(back)
