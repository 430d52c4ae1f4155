"""A pair of contact models prepared for comparison, in one common sensor ring.

Both directions of distinguishability, at the coefficient level
(:mod:`cas_plugin.engine.distinguishability`) and at the data level
(:mod:`cas_plugin.engine.data_distinction`), work on a :class:`Pair`: each model as a
:class:`Side` with its parameters renamed apart where they clash, the given equal
parameters, the matchings of the equations, and the caches both directions share.  Maps
``q = phi(p)`` between the models are written in the ring's names and shown in the
models' own (:func:`pretty_map`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import permutations
from typing import Mapping

from cas_plugin.engine.taylor import TaylorSeries, model_ring
from cas_plugin.engine.witness import affine_text, parse_affine
from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import ContactModel

__all__ = ["Pair", "Side", "common_sensors", "given_label", "parse_given", "preferred_by_suffix",
           "prepare_pair", "pretty_map", "rename_affine"]


def parse_given(text: str | None, model_a: ContactModel, model_b: ContactModel) -> dict[str, str]:
    """Parse ``"p3=q3,p4=q4"`` into ``{"p3": "q3", ...}`` (A's parameter = B's parameter).

    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["x"], "parameters": ["p"], "equations": ["p*x"]})
    >>> b = model_from_mapping({"name": "b", "sensors": ["x"], "parameters": ["q"], "equations": ["q*x"]})
    >>> parse_given("p=q", a, b)
    {'p': 'q'}
    """
    out: dict[str, str] = {}
    if not text:
        return out
    items = text.items() if isinstance(text, Mapping) else (
        part.split("=", 1) if "=" in part else (part, None) for part in text.split(","))
    for left, right in items:
        left = (left or "").strip()
        right = (right or "").strip() if right is not None else None
        if right is None or not left or not right:
            raise ModelError("a given condition must read A_PARAM=B_PARAM", field="--given",
                             value=text, hint="e.g. --given \"p3=q3,p4=q4\"")
        if left in out:
            raise ModelError(f"parameter {left!r} is given twice", field="--given", value=text,
                             hint="give each parameter of A once")
        if left not in model_a.parameters:
            raise ModelError(f"{left!r} is not a parameter of {model_a.name}", field="--given",
                             value=text, hint=f"parameters of A: {', '.join(model_a.parameters)}")
        if right not in model_b.parameters:
            raise ModelError(f"{right!r} is not a parameter of {model_b.name}", field="--given",
                             value=text, hint=f"parameters of B: {', '.join(model_b.parameters)}")
        out[left] = right
    return out


def common_sensors(a: ContactModel, b: ContactModel) -> tuple[list[str], list[str]]:
    """The sensors of a pair (those of ``a``, then the new ones of ``b``) and which are angles.

    Raises
    ------
    ModelError
        A shared sensor is an angle in one model and a position in the other.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["theta", "x"], "angles": ["theta"],
    ...                         "parameters": ["p"], "equations": ["x - p*cos(theta)"]})
    >>> b = model_from_mapping({"name": "b", "sensors": ["y", "theta"], "angles": ["theta"],
    ...                         "parameters": ["q"], "equations": ["y - q*sin(theta)"]})
    >>> common_sensors(a, b)
    (['theta', 'x', 'y'], ['theta'])
    """
    for s in set(a.sensors) & set(b.sensors):
        if (s in a.angles) != (s in b.angles):
            raise ModelError(f"sensor {s!r} is an angle in one model and a position in the other",
                             path=b.path, field="angles", value=s,
                             hint="both models must give each sensor the same role")
    sensors = list(a.sensors) + [s for s in b.sensors if s not in a.sensors]
    angles = [s for s in sensors if s in a.angles or s in b.angles]
    return sensors, angles


class Side:
    """One model in the pair's common sensor ring, with its own renamed parameters.

    Parameters
    ----------
    model : ContactModel
    tag : {"a", "b"}
    sensors, angles : sequence of str
        The pair's sensors (:func:`common_sensors`).
    clash : set of str
        Parameter names of both models: renamed ``name__tag``.
    """

    def __init__(self, model: ContactModel, tag: str, sensors, angles, clash: set):
        self.model = model
        self.tag = tag  # "a" or "b"
        rename = {p: (f"{p}__{tag}" if p in clash else p) for p in model.parameters}
        self.rename = rename
        self.back = {v: k for k, v in rename.items()}
        self.ring, _ = model_ring(model, rename, sensors, angles)
        renamed = {p: r for p, r in rename.items() if p != r}
        conv = lambda e, f: self.ring.from_sympy(e, path=model.path, field=f, rename=renamed)
        self.equations = [conv(e, f"equations[{i}]") for i, e in enumerate(model.equations)]
        self.constraints = [conv(h, f"constraints[{i}]") for i, h in enumerate(model.constraints)]
        self.series = TaylorSeries(self.ring, self.equations, sensors, angles)
        self.params = [rename[p] for p in model.parameters]


@dataclass
class Pair:
    """Two :class:`Side` objects, the given conditions, the equation matchings and caches."""

    a: Side
    b: Side
    sensors: list
    angles: list
    given: dict  # ring names: a-name -> b-name
    assignments: list
    rows_cache: dict = dataclasses.field(default_factory=dict)
    consistent_rows: dict = dataclasses.field(default_factory=dict)
    # proved witness maps (ring names) by (source is A, matching)
    witnesses: dict = dataclasses.field(default_factory=dict)


def prepare_pair(model_a: ContactModel, model_b: ContactModel, given: dict) -> Pair:
    """The :class:`Pair` of two models; ``given`` maps A's parameters to B's (model names).

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["x"], "parameters": ["p"], "equations": ["p*x"]})
    >>> b = model_from_mapping({"name": "b", "sensors": ["x"], "parameters": ["p"], "equations": ["p*x**2"]})
    >>> pair = prepare_pair(a, b, {"p": "p"})
    >>> pair.a.params, pair.b.params, pair.given
    (['p__a'], ['p__b'], {'p__a': 'p__b'})
    """
    for model in (model_a, model_b):
        if not model.unknowns:
            raise ModelError("the model has no unknown parameters (none declared, or all known)",
                             path=model.path, field="parameters", value=list(model.parameters),
                             hint="declare at least one unknown parameter (not listed under "
                                  "'known')")
    sensors, angles = common_sensors(model_a, model_b)
    clash = set(model_a.parameters) & set(model_b.parameters)
    a = Side(model_a, "a", sensors, angles, clash)
    b = Side(model_b, "b", sensors, angles, clash)
    given_ring = {a.rename[k]: b.rename[v] for k, v in given.items()}
    na, nb = len(model_a.equations), len(model_b.equations)
    n = max(na, nb)
    # equations of a multiple contact are unordered: compare under every matching
    if n <= 3 and na == nb:
        assignments = [list(p) for p in permutations(range(n))]
    else:
        assignments = [list(range(n))]
    return Pair(a, b, sensors, angles, given_ring, assignments)


def given_label(pair: Pair, a_name: str, b_name: str) -> str:
    """``given p3=q3``: the label of a given condition, in the models' own names."""
    return f"given {pair.a.back[a_name]}={pair.b.back[b_name]}"


def preferred_by_suffix(src: Side, dst: Side) -> dict[str, str]:
    """Destination parameters paired with the source's of the same numeric suffix (q3 <-> p3).

    A witness search tries these pairs before the others.
    """
    out = {}
    for d in dst.params:
        suffix = "".join(ch for ch in dst.back[d] if ch.isdigit())
        match = next((s for s in src.params
                      if "".join(ch for ch in src.back[s] if ch.isdigit()) == suffix), None)
        if match:
            out[d] = match
    return out


def rename_affine(text: str, names: Mapping[str, str]) -> str:
    """An affine map's text with its variables renamed (``1`` stays the constant term).

    >>> rename_affine("-p__a + 1", {"p__a": "p"})
    '-p + 1'
    """
    coeffs = parse_affine(text)
    return affine_text({names.get(n, n): c for n, c in coeffs.items()})


def pretty_map(src: Side, dst: Side, mapping: Mapping[str, str]) -> dict[str, str]:
    """A map ``dst param -> affine text in src params`` from ring names to the models' names."""
    return {dst.back[k]: rename_affine(v, src.back) for k, v in mapping.items()}
