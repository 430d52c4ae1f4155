"""Frozen, JSON round-trippable result records and verdict enums."""

from __future__ import annotations

import dataclasses
import enum
import functools
import json
import time
import types
import typing
from dataclasses import dataclass, field
from typing import Any

from cas_plugin.engine.display import Displayed

__all__ = [
    "DataDirection",
    "DataDistinguishability",
    "DataIdentifiability",
    "DirectionResult",
    "DirectionVerdict",
    "Distinguishability",
    "DistinguishabilityResult",
    "Identifiability",
    "IdentifiabilityResult",
    "Record",
    "with_data",
]


class Identifiability(str, enum.Enum):
    """Definition 4: unique -> global, finite -> local, infinite -> unidentifiable."""

    GLOBALLY = "globally_identifiable"
    LOCALLY = "locally_identifiable"
    UNIDENTIFIABLE = "unidentifiable"
    INCONCLUSIVE = "inconclusive"  # the data-level test could not decide (no smooth point)


class Distinguishability(str, enum.Enum):
    """Definition 3 verdict for a pair of models."""

    DISTINGUISHABLE = "distinguishable"
    INDISTINGUISHABLE = "indistinguishable"
    INCONCLUSIVE = "inconclusive"


class DirectionVerdict(str, enum.Enum):
    """Outcome of one direction of Definition 3 at one strength."""

    CONTRADICTION = "contradiction"  # no parameters of the other model fit
    WITNESS = "witness"  # a proved map q = phi(p) fits for every p
    CONSISTENT = "consistent"  # solutions exist but no closed-form witness was proved
    OPEN = "open"  # maximum order reached without contradiction or closure


class Record:
    """Mixin: ``to_dict``/``from_dict``/``to_json``/``from_json`` for frozen dataclasses."""

    def to_dict(self) -> dict:
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, **kw)

    @classmethod
    def from_dict(cls, data: dict):
        hints = _type_hints(cls)
        kwargs = {}
        for f in dataclasses.fields(cls):
            if f.name in data:
                kwargs[f.name] = _revive(hints[f.name], data[f.name])
        return cls(**kwargs)

    @classmethod
    def from_json(cls, text: str):
        return cls.from_dict(json.loads(text))


@functools.lru_cache(maxsize=None)
def _type_hints(cls) -> dict:
    # get_type_hints re-evaluates every annotation string on each call; results are queried often
    return typing.get_type_hints(cls)


def _plain(value):
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _revive(hint, value):
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if value is None:
        return None
    if origin is typing.Union or origin is types.UnionType:
        for a in args:
            if a is type(None):
                continue
            try:
                return _revive(a, value)
            except (TypeError, ValueError, KeyError):
                continue
        return value
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return hint(value)
    if isinstance(hint, type) and issubclass(hint, Record):
        return hint.from_dict(value)
    if origin is dict and args:
        return {k: _revive(args[1], v) for k, v in value.items()}
    if origin in (list, tuple) and args:
        return [_revive(args[0], v) for v in value]
    return value


@dataclass(frozen=True, repr=False)
class DataIdentifiability(Record, Displayed):
    """Identifiability from sensor data (paper Definition 2): what paths on the branch tell.

    ``dimension``/``solutions`` describe the parameters that fit every sensor path of the
    branch of the contact manifold through ``s0`` at the true parameters; ``observed`` is the
    number of independent observable functions and ``manifold_dimension`` the number of free
    sensor coordinates along the branch.
    """

    verdict: Identifiability
    solutions: int | None
    real_solutions: int | None
    dimension: int | None
    manifold_dimension: int | None
    observed: int | None
    parameters: dict[str, Identifiability]
    parameter_values: dict[str, int | None]
    quantities: dict[str, dict[str, Any]]
    free_parameters: list[str]
    free_directions: list[dict[str, str]]
    family: list[str]
    symmetries: list[dict[str, Any]]
    nu: int | None
    nu_prefix: list[str]
    certificate: list[str]
    certificate_minimum: bool
    order: int | None
    equations: list[dict[str, Any]]
    method: str
    point: dict[str, Any]
    seed: int
    backend: str
    probability: str
    second_point: dict[str, Any]
    agrees: bool | None  # same class and count as the coefficient test
    reasons: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def identifiable(self) -> bool:
        return self.verdict in (Identifiability.GLOBALLY, Identifiability.LOCALLY)


@dataclass(frozen=True, repr=False)
class DataDirection(Record, Displayed):
    """One direction at the data level: do generic paths of the source fit the destination?"""

    direction: str  # "a_to_b": paths of A, parameters of B
    verdict: DirectionVerdict  # contradiction, witness (proved map), consistent (fits), open
    solutions: int | None
    dimension: int | None
    nu: int | None
    prefix: list[str]
    certificate: list[str]
    certificate_minimum: bool
    witness: dict[str, str] | None
    witness_proved: bool
    proof: str
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True, repr=False)
class DataDistinguishability(Record, Displayed):
    """Distinguishability from sensor data (paper Definition 1), both directions."""

    verdict: Distinguishability
    directions: dict[str, DataDirection]
    witness: dict[str, str] | None
    method: str
    seed: int
    backend: str
    probability: str
    second_point: dict[str, Any]
    agrees: bool | None  # same verdict as the coefficient test
    reasons: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True, repr=False)
class IdentifiabilityResult(Record, Displayed):
    """Identifiability of one model (Definition 4) with its evidence."""

    model: str
    verdict: Identifiability
    solutions: int | None
    real_solutions: int | None
    dimension: int
    parameters: dict[str, Identifiability]
    parameter_values: dict[str, int | None]
    quantities: dict[str, dict[str, Any]]
    free_parameters: list[str]
    family: list[str]
    symmetries: list[dict[str, Any]]
    order: int
    closure_order: int | None
    nu: int
    nu_prefix: list[str]
    certificate: list[str]
    nu_certificate: int
    certificate_minimum: bool
    equations: list[dict[str, Any]]
    bounds: dict[str, Any]
    mode: str
    seed: int
    backend: str
    point: dict[str, Any]
    probability: str
    second_point: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    multiplicity: int | None = None
    seconds: float = 0.0
    data: DataIdentifiability | None = None  # Definition 2, beside the coefficient test

    @property
    def identifiable(self) -> bool:
        return self.verdict is not Identifiability.UNIDENTIFIABLE


@dataclass(frozen=True, repr=False)
class DirectionResult(Record, Displayed):
    """One direction of Definition 3 ("given p of A, is there a q of B?") at one strength."""

    direction: str  # "a_to_b" or "b_to_a"
    strength: str  # "generic" or "uniform"
    verdict: DirectionVerdict
    order: int  # Taylor order reached
    nu: int | None  # equations in the graded prefix (coefficients + beta), paper counting
    prefix: list[str]
    certificate: list[str]
    certificate_minimum: bool
    witness: dict[str, str] | None
    witness_proved: bool
    assignment: list[int]  # equation i of A is compared with equation assignment[i] of B
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True, repr=False)
class DistinguishabilityResult(Record, Displayed):
    """Distinguishability of two models (Definition 3) with its evidence."""

    model_a: str
    model_b: str
    verdict: Distinguishability
    uniform_verdict: Distinguishability
    directions: dict[str, dict[str, DirectionResult]]
    order: int
    nu: int | None
    nu_generic: int | None
    nu_certificate: int | None
    certificate: dict[str, dict[str, list[str]]]
    witness: dict[str, str] | None
    given: dict[str, str]
    equations: list[dict[str, Any]]
    bounds: dict[str, Any]
    mode: str
    seed: int
    backend: str
    probability: str
    second_point: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    data: DataDistinguishability | None = None  # Definition 1, beside the coefficient test


def with_data(result, level, start: float):
    """``result`` with the data-level verdict ``level`` attached as ``.data``.

    ``seconds`` is then the time since ``start`` (a :func:`time.perf_counter` reading), so
    that it covers both tests.
    """
    return dataclasses.replace(result, data=level, seconds=round(time.perf_counter() - start, 4))
