"""Force-torque (wrench) models of contact formations, built from the same geometry as the pose.

A frictionless point contact with normal ``n`` at the contact point ``c`` can only push
along its line of action: its wrench is ``W = (n, c x n)`` (force, moment about the world
origin; planar: ``(n_x, n_y, c_x n_y - c_y n_x)``).  A contact state with point contacts
``W_1 .. W_k`` admits the measured wrenches ``w = sum_i lambda_i W_i`` with unknown,
time-varying multipliers ``lambda_i``, which are no model parameters and are eliminated
exactly: ``w`` lies in the column space of ``M = [W_1 .. W_k]``, i.e. every ``(r+1)``-minor
of ``[M | w]`` vanishes, ``r`` the generic rank of ``M`` on the contact manifold.

Why this generating set.  The wrench condition has codimension ``6 - r`` (planar
``3 - r``).  Where the ``r x r`` minor of the basis columns on the pivot rows ``I`` is non-zero,
the ``(r+1)``-minors through the rows ``I + {j}``, ``j`` not in ``I``, generate all others (each
is linear in ``w``, its coefficients are cofactors): so exactly ``6 - r`` equations, one per
row outside ``I``, describe the branch through a generic point -- no identically zero minor,
none a multiple of another.  A complete intersection also lets the engine solve a sensor
point from the equations (it solves as many position sensors as there are equations).  The
pivot rows are chosen generically (non-zero minor at a random point of the contact manifold),
then among those the set giving the fewest terms.  Each minor is ``sum_i a_i(p, s) w_i``; the
``w``-free content ``gcd(a_i)`` is divided out when it does not vanish at that point of the
manifold (an irreducible branch on which the product vanishes and the content does not must
lie in the zero set of the quotient): for three vertices of a face it is the face's area
factor, and what remains is ``f x n = 0`` and ``m . n = 0``, as physics says.

Every vector is expressed in the world frame: the environment's normals and points are
there, the gripper pose maps the manipulated object's; a wrist sensor's reading is mapped
into it by the known gripper pose, an invertible known transform of the data, which changes
no parameter fit.  The wrench sensors ``f_x .. m_z`` are position-type sensors (they enter
polynomially, never through sin/cos).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations
from typing import Sequence

import flint
import sympy

from cas_plugin.algebra.polys import PointValue, Ring, cos_name, evaluate, sin_name, to_fmpz_primitive
from cas_plugin.algebra.sampling import Sampler, unit_sphere
from cas_plugin.errors import GeometryError
from cas_plugin.geometry.contacts import Side, _model, _pairs_of, _Scene, line_of_action
from cas_plugin.geometry.frames import reduce_circles
from cas_plugin.model.contact_model import ContactModel, model_from_mapping

__all__ = [
    "WRENCH_SENSORS",
    "WrenchElimination",
    "contact_wrenches",
    "eliminate_multipliers",
    "force_torque",
    "with_wrench",
    "wrench_formation",
    "wrench_of",
]

WRENCH_SENSORS = {2: ("f_x", "f_y", "m_z"), 3: ("f_x", "f_y", "f_z", "m_x", "m_y", "m_z")}
POINT_TRIES = 40  # random points tried before falling back to a point off the contact manifold


@dataclass(frozen=True)
class WrenchElimination:
    """The wrench condition of a contact state, with the multipliers eliminated.

    Attributes
    ----------
    rank : int
        Generic rank ``r`` of the contact wrenches.
    columns : tuple of int
        The ``r`` contact wrenches used as a basis of their span.
    rows : tuple of int
        The pivot rows ``I`` (wrench components, ``f_x`` first).
    equations : tuple of sympy.Expr
        One ``(r+1)``-minor per row outside ``I``, its ``w``-free content divided out,
        reduced modulo the circle relations.
    on_manifold : bool
        Whether the rank, the pivots and the contents were checked at a point of the
        contact manifold (else at a random point of the circles only).
    """

    rank: int
    columns: tuple[int, ...]
    rows: tuple[int, ...]
    equations: tuple[sympy.Expr, ...]
    on_manifold: bool


def wrench_of(force, point, direction) -> sympy.Matrix:
    """The wrench ``(f, P x d)`` of a line of action (planar: 3 components)."""
    f, p, d = (sympy.Matrix(list(v)) for v in (force, point, direction))
    if len(f) == 2:
        return sympy.Matrix([f[0], f[1], p[0] * d[1] - p[1] * d[0]])
    return f.col_join(p.cross(d))


def _wrench(scene: _Scene, m, e) -> sympy.Matrix:
    """The wrench of the point contact between object feature ``m`` and environment ``e``."""
    return wrench_of(*line_of_action(scene, m, e))


def _dot(a, b) -> sympy.Expr:
    return sum((x * y for x, y in zip(a, b)), sympy.Integer(0))


def _scene_wrenches(dim, env, obj, pairs):
    scene = _Scene(dim, env, obj)
    pairs = _pairs_of(pairs, env, obj)
    kinds, equations, wrenches = [], [], []
    for i, j in pairs:
        m, e = scene.placed["object"][i], scene.placed["environment"][j]
        kind, eq = scene.equation(m, e)
        kinds.append(kind)
        equations.append(eq)
        wrenches.append(_wrench(scene, m, e))
    # not reduced modulo the circles: polynomial factors (an area, |n|^2) stay visible to the
    # content removal of eliminate_multipliers, which reduces its results itself
    return scene, kinds, equations, wrenches


def contact_wrenches(dim: int, env: Side, obj: Side, *, pairs=None) -> list[sympy.Matrix]:
    """The contact wrenches ``W_i = (n_i, c_i x n_i)`` of a formation, in the world frame.

    Built from the scene of :func:`cas_plugin.geometry.contacts.contact_formation` (same
    parameter names, same normals and contact points): vertex-face / face-vertex use the face
    normal at the vertex, planar vertex-edge / edge-vertex the edge normal at the vertex
    (``W = (n_x, n_y, c_x n_y - c_y n_x)``), crossing edges ``n = d_m x d_e`` at the crossing
    point (scaled by ``-|n|**2`` to stay polynomial).  Gripper angles enter through
    ``sin``/``cos``; every component is reduced modulo the circle relations.

    Parameters
    ----------
    dim : {2, 3}
    env, obj : Side
    pairs : list of (int, int), optional
        As for :func:`~cas_plugin.geometry.contacts.contact_formation`.

    Returns
    -------
    list of sympy.Matrix
        One column (6 components, planar 3) per point contact, in the order of ``pairs``.

    Examples
    --------
    A vertex at ``(0, 0, 1)`` in the gripper on the floor ``z = 0``: the force is along
    ``n = (0, 0, 1)``, the moment is ``c x n = (c_y, -c_x, 0)`` with ``c = R e_z + (x, y, z)`` the
    vertex in the world (``R = Rz(alpha) Ry(beta) Rx(gamma)``, whose third column has
    ``y``-component ``sin(alpha) sin(beta) cos(gamma) - cos(alpha) sin(gamma)``).

    >>> env = Side.from_data({"features": [{"kind": "face", "normal": [0, 0, 1], "offset": 0}]},
    ...                      "environment", dim=3)
    >>> obj = Side.from_data({"features": [{"kind": "vertex", "point": [0, 0, 1]}]}, "object", dim=3)
    >>> [w] = contact_wrenches(3, env, obj)
    >>> list(w[:3]), w[3]
    ([0, 0, 1], y + sin(alpha)*sin(beta)*cos(gamma) - sin(gamma)*cos(alpha))
    """
    scene, _, _, wrenches = _scene_wrenches(dim, env, obj, pairs)
    circle = [(sympy.cos(sympy.Symbol(a)), sympy.sin(sympy.Symbol(a))) for a in scene.angles]
    circle += scene.book.pairs
    return [sympy.Matrix([reduce_circles(x, circle) for x in w]) for w in wrenches]


# --- the elimination ------------------------------------------------------------------------


def _rings(model: ContactModel, wrench_names: Sequence[str]):
    """The model's variables as ring names: parameters, positions, (cos, sin) of angles, w."""
    trig = [(cos_name(a), sin_name(a)) for a in model.angles]
    names = list(model.parameters) + [s for s in model.sensors if s not in model.angles]
    names += [v for pair in trig for v in pair] + list(wrench_names)
    return Ring.get(names, trig), Ring.get(names), trig


def _point(model: ContactModel, ring: Ring, trig, seed: int):
    """``(values, on)``: a random rational point of the parameters (on their circles) and
    sensors, solved onto the contact manifold ``F = 0`` when possible.

    Random values first; then as many variables as equations (non-circle parameters first,
    then positions) are solved from the equations when these are affine in them with a
    non-singular matrix, as the engine's joint points do.
    """
    rng = Sampler(seed)
    constraints = [ring.from_sympy(h) for h in model.constraints]
    equations = [ring.from_sympy(e) for e in model.equations]
    pairs = [tuple(unit_sphere(ring, h)) for h in constraints if unit_sphere(ring, h)
             and len(unit_sphere(ring, h)) == 2] + list(trig)
    circle = {v for pair in pairs for v in pair}
    wrench = set(WRENCH_SENSORS[3])
    free = [n for n in ring.names if n not in circle and n not in wrench]
    for attempt in range(POINT_TRIES):
        values = {}
        for u, v in pairs:
            values[u], values[v] = rng.circle()
        for n in ring.names:
            values.setdefault(n, rng.rational())
        if any(PointValue(ring, values)(h) != 0 for h in constraints):
            continue
        for chosen in combinations(free, len(equations)):
            solved = _solve(ring, equations, values, chosen)
            if solved is not None:
                return solved, True
            if attempt:  # one full sweep of the combinations is enough
                break
    return values, False


def _solve(ring, equations, values, chosen):
    target = Ring.get(list(chosen))
    rest = {k: v for k, v in values.items() if k not in chosen}
    rows, rhs = [], []
    unit = [tuple(int(i == j) for i in range(len(chosen))) for j in range(len(chosen))]
    for e in equations:
        terms = evaluate(e, ring, rest, target).to_dict()
        if any(sum(m) > 1 for m in terms):
            return None
        rows.append([terms.get(u, flint.fmpq(0)) for u in unit])
        rhs.append(-terms.get((0,) * len(chosen), flint.fmpq(0)))
    k = len(chosen)
    mat = flint.fmpq_mat(k, k, [c for r in rows for c in r])
    if mat.rank() < k:
        return None
    sol = mat.solve(flint.fmpq_mat(k, 1, rhs))
    out = dict(rest)
    for j, n in enumerate(chosen):
        out[n] = Fraction(int(sol[j, 0].p), int(sol[j, 0].q))
        if out[n] == 0:
            return None  # a degenerate configuration (a length solved to zero)
    return out


def _det(matrix):
    """Determinant of a small square matrix of polynomials (Laplace along the first row)."""
    if len(matrix) == 1:
        return matrix[0][0]
    total = matrix[0][0] * 0
    for k, entry in enumerate(matrix[0]):
        if not entry.is_zero():
            sub = [row[:k] + row[k + 1:] for row in matrix[1:]]
            total += (entry if k % 2 == 0 else -entry) * _det(sub)
    return total


def _rank(rows) -> int:
    return flint.fmpq_mat(len(rows), len(rows[0]), [c for r in rows for c in r]).rank()


def eliminate_multipliers(model: ContactModel, wrenches: Sequence, *, seed: int = 0,
                          allow_full: bool = False) -> WrenchElimination:
    """Eliminate the multipliers of ``w = sum_i lambda_i W_i``: the generating minors.

    Parameters
    ----------
    model : ContactModel
        The pose model whose contact manifold the wrenches live on (its parameters, sensors,
        angles and constraints name the symbols of ``wrenches``).
    wrenches : sequence of sympy vectors
        The contact wrenches (6 components, planar 3), e.g. from :func:`contact_wrenches`.
    seed : int
        Seed of the random points (the rank is the maximum over two points).
    allow_full : bool
        When the wrenches span every wrench, return an elimination without equations (the
        reading is unconstrained; in a task it still tells this state from states of smaller
        span) instead of raising.

    Returns
    -------
    WrenchElimination

    Raises
    ------
    GeometryError
        Wrenches of mixed or wrong length, identically zero, or spanning every wrench (no
        equation is left: the reading says nothing).

    Examples
    --------
    A vertex at an unknown point ``(u, v, 0)`` of the plane of the floor ``z = 0``
    (pose-free toy model): force along ``z``, and the moment fixes ``u``, ``v`` through ``f_z``.

    >>> m = model_from_mapping({"name": "toy", "sensors": ["z"], "parameters": ["u", "v"],
    ...                         "equations": ["z - u - v"]})
    >>> u, v = sympy.symbols("u v")
    >>> e = eliminate_multipliers(m, [sympy.Matrix([0, 0, 1, v, -u, 0])])
    >>> e.rank, e.rows, e.equations
    (1, (2,), (f_x, f_y, f_z*v - m_x, f_z*u + m_y, m_z))
    """
    lengths = {len(w) for w in wrenches}
    if len(lengths) != 1 or next(iter(lengths)) not in (3, 6):
        raise GeometryError("contact wrenches have 6 components (planar 3), all the same",
                            field="wrenches", value=sorted(lengths))
    size = next(iter(lengths))
    names = WRENCH_SENSORS[3 if size == 6 else 2]
    clash = sorted(set(names) & (set(model.parameters) | set(model.sensors)))
    if clash:
        raise GeometryError("a wrench sensor name is already used by the model",
                            field="sensors", value=clash[0])
    ring, raw, trig = _rings(model, names)
    back = {sympy.Symbol(c): sympy.cos(sympy.Symbol(a)) for a, (c, _) in zip(model.angles, trig)}
    back.update({sympy.Symbol(s): sympy.sin(sympy.Symbol(a)) for a, (_, s) in zip(model.angles, trig)})
    # raw polynomials (no circle reduction): factors such as an area survive as polynomials
    M = [[raw.from_sympy(w[i]) for w in wrenches] for i in range(size)]
    points = [_point(model, ring, trig, seed + k) for k in range(2)]
    on = all(ok for _, ok in points)
    numeric = [[[PointValue(raw, vals)(x) for x in row] for row in M] for vals, _ in points]
    ranks = [_rank(num) for num in numeric]
    r = max(ranks)
    if r == 0:
        raise GeometryError("the contact wrenches vanish identically", field="wrenches")
    if r == size and not allow_full:
        raise GeometryError(f"the contact wrenches span all {size} wrench components: the "
                            "multipliers absorb any reading, no equation is left",
                            field="wrenches", value=r,
                            hint="a force-torque sensor adds nothing to this state alone "
                                 "(allow_full=True keeps it: the reading is unconstrained)")
    num = numeric[ranks.index(r)]
    values = points[ranks.index(r)][0]
    at = PointValue(raw, values)
    cols: list[int] = []
    for k in range(len(wrenches)):
        if _rank([[row[c] for c in cols + [k]] for row in num]) > len(cols):
            cols.append(k)
    if r == size:  # every reading is some combination of the contact wrenches
        return WrenchElimination(r, tuple(cols), tuple(range(size)), (), on)
    minors = {}

    def minor(rows):
        if rows not in minors:
            minors[rows] = _det([[M[i][c] for c in cols] for i in rows])
        return minors[rows]

    w = [raw.gen(n) for n in names]
    best = None
    for I in combinations(range(size), r):
        if at(minor(I)) == 0:
            continue
        eqs = []
        for j in (j for j in range(size) if j not in I):
            rows = tuple(sorted(I + (j,)))
            # expansion along the w column: coefficient of w_t is the signed cofactor
            coeffs = [(-1) ** (k + r) * minor(rows[:k] + rows[k + 1:]) for k in range(r + 1)]
            content = coeffs[0]
            for c in coeffs[1:]:
                content = content.gcd(c)
            if at(content) == 0:
                content = raw.one()  # it may vanish on the manifold: keep it
            poly = sum((c / content * w[t] for c, t in zip(coeffs, rows)), raw.zero())
            eqs.append(poly)
        score = (sum(len(e) for e in eqs), max(e.total_degree() for e in eqs))
        if best is None or score < best[0]:
            best = (score, I, eqs)
    _, I, eqs = best
    out = []
    for poly in eqs:
        prim = to_fmpz_primitive(ring.reduce_trig(poly), ring)
        expr = raw.to_sympy(raw.ctx.from_dict({m: flint.fmpq(int(c)) for m, c in prim.terms()}))
        out.append(expr.xreplace(back))
    linear = [sympy.Symbol(n) for n in names]
    out = tuple(sympy.collect(sympy.expand(e), linear) for e in out)
    return WrenchElimination(r, tuple(cols), I, out, on)


def with_wrench(model: ContactModel, wrenches: Sequence, *, name: str | None = None,
                seed: int = 0, note: str = "", allow_full: bool = False) -> ContactModel:
    """``model`` with the wrench sensors and the minors of :func:`eliminate_multipliers` added.

    The result has the sensors ``f_x, f_y, f_z, m_x, m_y, m_z`` (planar ``f_x, f_y, m_z``) after
    the pose sensors, as position sensors, and ``6 - r`` more equations ``F(p, s, w) = 0``; the
    parameters, constraints, known parameters and quantities are the model's.

    Parameters
    ----------
    model : ContactModel
        The pose model of the state.
    wrenches : sequence of sympy vectors
        Its contact wrenches in the model's symbols (world frame).
    name : str, optional
        Default: the model's name with ``-ft``.
    seed : int
    note : str
        Extra text for the description (e.g. how the wrenches were reconstructed).
    allow_full : bool
        See :func:`eliminate_multipliers`: a state whose wrenches span every wrench gets the
        wrench sensors and no equation.

    Examples
    --------
    >>> m = model_from_mapping({"name": "toy", "sensors": ["z"], "parameters": ["u", "v"],
    ...                         "equations": ["z - u - v"]})
    >>> u, v = sympy.symbols("u v")
    >>> ft = with_wrench(m, [sympy.Matrix([0, 0, 1, v, -u, 0])])
    >>> ft.name, ft.sensors, len(ft.equations)
    ('toy-ft', ('z', 'f_x', 'f_y', 'f_z', 'm_x', 'm_y', 'm_z'), 6)
    """
    elim = eliminate_multipliers(model, wrenches, seed=seed, allow_full=allow_full)
    size = len(wrenches[0])
    names = WRENCH_SENSORS[3 if size == 6 else 2]
    comps = ", ".join(names)
    rows = ", ".join(names[i] for i in elim.rows)
    where = ("a random point of the contact manifold" if elim.on_manifold else
             "a random point of the parameter and angle circles (no point of the contact "
             "manifold was solved)")
    text = (f"Force-torque sensing: the measured wrench ({comps}, world frame) is "
            f"sum_i lambda_i W_i over the {len(wrenches)} frictionless contact wrench(es) "
            f"W_i = (n_i, c_i x n_i), which span every wrench (rank {elim.rank} at {where}): "
            "any reading is admitted, no equation is added.") if not elim.equations else (
            f"Force-torque sensing: the measured wrench ({comps}, world frame) is "
            f"sum_i lambda_i W_i over the {len(wrenches)} frictionless contact wrench(es) "
            f"W_i = (n_i, c_i x n_i); the multipliers lambda_i are eliminated exactly: w lies in "
            f"the span of the W_i, of generic rank {elim.rank} (at {where}), so the "
            f"{elim.rank + 1}-minors of [W_{', W_'.join(str(c + 1) for c in elim.columns)} | w] "
            f"vanish; {len(elim.equations)} of them generate the condition where the pivot rows "
            f"({rows}) of the basis have a non-zero minor (w-free factors divided out).")
    data = model.to_mapping()
    data["name"] = name or (model.name if model.name.endswith("-ft") else model.name + "-ft")
    data["description"] = " ".join(t for t in (model.description.strip(), note.strip(), text) if t)
    data["title"] = (model.title + " with force-torque sensing") if model.title else ""
    data["sensors"] = list(model.sensors) + list(names)
    data["equations"] = data["equations"] + [str(e) for e in elim.equations]
    return model_from_mapping(data)


def force_torque(model: ContactModel, *, name: str | None = None, seed: int = 0,
                 allow_full: bool = False) -> ContactModel:
    """The force-torque model of ``model`` from the lines of action it carries (``wrenches``).

    Catalogue models and the task states composed of them carry the lines of action of their
    point contacts; this is :func:`with_wrench` of the model and their wrenches.

    Raises
    ------
    GeometryError
        When the model carries no lines of action (a hand-written model without
        ``wrenches:``).

    Examples
    --------
    >>> m = model_from_mapping({"name": "floor", "sensors": ["z"], "parameters": ["d"],
    ...     "equations": ["z - d"], "wrenches": [{"force": [0, 0, 1], "point": [0, 0, "z"]}]})
    >>> ft = force_torque(m)
    >>> ft.name, ft.equations[1:]
    ('floor-ft', (f_x, f_y, m_x, m_y, m_z))
    """
    if not model.wrenches:
        raise GeometryError("the model carries no lines of action of its contacts",
                            path=model.path, field="wrenches", value=model.name,
                            hint="models from cas_plugin.geometry (the catalogue) carry them; "
                                 "add wrenches: [{force: [...], point: [...]}] per contact")
    return with_wrench(model, [wrench_of(*w) for w in model.wrenches], name=name, seed=seed,
                       allow_full=allow_full)


def wrench_formation(dim: int, env: Side, obj: Side, *, name: str, pairs=None, title: str = "",
                     description: str = "", source: str = "", seed: int = 0) -> ContactModel:
    """A contact formation sensed by pose and force-torque: closure equations plus minors.

    The pose equations are those of :func:`~cas_plugin.geometry.contacts.contact_formation`
    (same scene, same parameters); the wrenches are :func:`contact_wrenches`; the model is
    :func:`with_wrench` of the two, named ``name`` with the suffix ``-ft``.

    Examples
    --------
    A known vertex on the floor ``z = 0``, at an unknown height ``de`` of the floor: one pose
    equation and five wrench equations (rank 1).

    >>> env = Side.from_data({"features": [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}]},
    ...                      "environment", dim=3)
    >>> obj = Side.from_data({"features": [{"kind": "vertex", "point": [0, 0, 0]}]}, "object", dim=3)
    >>> m = wrench_formation(3, env, obj, name="floor")
    >>> m.name, m.parameters, len(m.equations)
    ('floor-ft', ('de',), 6)
    >>> m.equations[1:]
    (f_x, f_y, f_z*y - m_x, f_z*x + m_y, m_z)
    """
    scene, kinds, equations, wrenches = _scene_wrenches(dim, env, obj, pairs)
    base = _model(scene, equations, kinds, name, title, description, source)
    return with_wrench(base, wrenches, name=name if name.endswith("-ft") else name + "-ft",
                       seed=seed)
