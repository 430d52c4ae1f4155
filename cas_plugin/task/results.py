"""Frozen, JSON round-trippable records of a task analysis."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from cas_plugin.engine.results import Distinguishability, Identifiability, Record
from cas_plugin.task.display import TaskDisplayed

__all__ = [
    "ContactRecord",
    "Failure",
    "Feasibility",
    "PairRecord",
    "PairScope",
    "Remedy",
    "RemedyCheck",
    "RemedyKind",
    "StateRecord",
    "TaskAnalysis",
]


class Feasibility(str, enum.Enum):
    """Can a contact-state estimator work for the task with these models and sensors?"""

    FEASIBLE = "feasible"  # every state identifiable, every checked pair distinguishable
    INFEASIBLE = "infeasible"  # some state unidentifiable or some pair indistinguishable
    INCONCLUSIVE = "inconclusive"  # no failure proved, but some verdict is missing


class PairScope(str, enum.Enum):
    """Which pairs of states are tested for distinguishability."""

    ALL = "all"  # every pair: an estimator that may have to tell any state from any other
    ADJACENT = "adjacent"  # the transition edges: an estimator that tracks transitions


class RemedyKind(str, enum.Enum):
    """The kinds of change searched for a failing state or pair."""

    KNOWN_PARAMETER = "known_parameter"  # as eq. 28 does for Example 4
    REDUCED_PARAMETERIZATION = "reduced_parameterization"  # as C' does for C (Example 3)
    ADDED_SENSOR = "added_sensor"  # measure a sensor that the task holds fixed


@dataclass(frozen=True, repr=False)
class ContactRecord(Record, TaskDisplayed):
    """One principal-contact instance of a state."""

    model: str
    path: str | None
    title: str
    features: dict[str, str]
    shared: dict[str, str]  # model parameter -> task parameter
    known: list[str]
    fixed: dict[str, str]
    parameters: dict[str, str]  # model parameter -> name in the state's model


@dataclass(frozen=True, repr=False)
class StateRecord(Record, TaskDisplayed):
    """A state, its model and its identifiability.

    ``verdict`` and ``identifiable`` are the data-level decision (Definition 2: what sensor
    paths on the state's contact manifold tell); ``coefficient_verdict`` is the paper's
    Taylor-coefficient verdict (Definition 4); ``evidence["data"]`` holds the data level's
    per-parameter and per-quantity verdicts, free directions and reasons.
    """

    name: str
    title: str
    contacts: list[ContactRecord]
    model: str  # the model used in pair tests (its name in the theorem base)
    identify_model: str  # the model with every known parameter declared known
    composed: bool  # the model was combined here (several contacts, fixed or held values)
    hash: str
    sensors: list[str]
    angles: list[str]
    parameters: list[str]
    known: list[str]
    unknowns: list[str]
    equations: list[str]
    constraints: list[str]
    task_parameters: dict[str, str]  # name in the model -> task parameter
    status: str  # ok, inconclusive (budget), error
    verdict: Identifiability | None
    identifiable: bool | None  # decided at the data level (Definition 2)
    reason: str | None
    evidence: dict[str, Any]
    coefficient_verdict: Identifiability | None = None  # the paper's Definition 4


@dataclass(frozen=True, repr=False)
class PairRecord(Record, TaskDisplayed):
    """Distinguishability of two states.

    ``verdict`` and ``distinguishable`` are the data-level decision (Definition 1);
    ``coefficient_verdict`` and ``uniform_verdict`` are the paper's Definition 3 at the
    generic and uniform strengths.
    """

    a: str
    b: str
    adjacent: bool  # a transition joins them (either direction)
    model_a: str
    model_b: str
    given: dict[str, str]  # parameter of A's model -> equal, known parameter of B's model
    status: str
    verdict: Distinguishability
    uniform_verdict: Distinguishability | None
    distinguishable: bool  # decided at the data level (Definition 1)
    reason: str | None
    evidence: dict[str, Any]
    coefficient_verdict: Distinguishability | None = None  # the paper's Definition 3


@dataclass(frozen=True, repr=False)
class RemedyCheck(Record, TaskDisplayed):
    """The engine's re-check of one test after a remedy is applied."""

    test: str  # "identifiability" or "distinguishability"
    states: list[str]
    models: list[str]
    given: dict[str, str]
    status: str
    verdict: str | None
    passed: bool
    computed: bool
    evidence: dict[str, Any]


@dataclass(frozen=True, repr=False)
class Remedy(Record, TaskDisplayed):
    """A change that makes a failing state identifiable or a failing pair distinguishable.

    ``change`` is the edit of the task file: ``{"known": [...]}`` (task parameters),
    ``{"state": S, "contact": i, "known": [...]}`` (private parameters),
    ``{"state": S, "contact": i, "fixed": {...}}`` or ``{"state": S, "contact": i,
    "model": NAME}`` (reduced parameterizations), ``{"sensors": [...]}`` (added sensors).
    """

    kind: RemedyKind
    target: str
    description: str
    change: dict[str, Any]
    checks: list[RemedyCheck]
    verified: bool
    equivalent_model: str | None = None  # a library model equal to the reduced one


@dataclass(frozen=True, repr=False)
class Failure(Record, TaskDisplayed):
    """A state that is not identifiable or a pair that is not distinguishable, with remedies."""

    target: str  # "state S" or "pair A | B"
    kind: str  # "state" or "pair"
    states: list[str]
    verdict: str
    remedies: list[Remedy]
    tried: int  # remedy candidates re-checked (verified or not)
    searched: list[str]  # the kinds of remedy searched
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True, repr=False)
class TaskAnalysis(Record, TaskDisplayed):
    """The analysis of a task: per-state identifiability, pairwise distinguishability,
    indistinguishability classes, feasibility and remedies."""

    task: str
    title: str
    description: str
    source: str
    path: str | None
    dimension: int
    sensors: list[str]
    held_sensors: list[str]
    known: list[str]
    pairs_scope: PairScope
    states: list[StateRecord]
    transitions: list[list[str]]
    pairs: list[PairRecord]
    matrix: dict[str, dict[str, str]]
    classes: list[list[str]]
    feasibility: Feasibility
    reasons: list[str]
    failures: list[Failure]
    graph: dict[str, Any]
    engine_calls: int
    computed: int  # verdicts computed now (misses), out of `lookups`
    lookups: int
    base: list[str]
    count_observed: bool = False  # assumption: the number of active contacts is observed
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def feasible(self) -> bool:
        return self.feasibility is Feasibility.FEASIBLE

    def state(self, name: str) -> StateRecord:
        """The record of state ``name``."""
        return next(s for s in self.states if s.name == name)

    def pair(self, a: str, b: str) -> PairRecord:
        """The record of the pair ``a, b`` (either order)."""
        return next(p for p in self.pairs if {p.a, p.b} == {a, b})

    def remedies(self) -> list[Remedy]:
        """Every verified remedy of every failure."""
        return [r for f in self.failures for r in f.remedies]
