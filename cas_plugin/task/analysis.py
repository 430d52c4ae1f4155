"""Task analysis: identifiability of every state, distinguishability of the pairs, classes,
feasibility and remedies.

The paper (end of Section 1) counts the tests a task needs: one identifiability
test per contact state and ``C(n, 2)`` distinguishability tests.  Composed from a
principal-contact set analysed once (the theorem base), a task is then judged by
look-ups; only new combined states cost engine time, and those results are stored
so that the next analysis needs none.
"""

from __future__ import annotations

import time
from itertools import combinations

import networkx as nx

from cas_plugin.engine.results import Distinguishability, Identifiability
from cas_plugin.geometry.wrench import WRENCH_SENSORS
from cas_plugin.task.compose import ComposedState, compose_task
from cas_plugin.task.decisions import (decide_pair, pair_given, pair_models, pair_verdict,
                                       state_verdict)
from cas_plugin.task.remedies import search_remedies
from cas_plugin.task.results import (ContactRecord, Feasibility, PairRecord, PairScope, StateRecord,
                                     TaskAnalysis)
from cas_plugin.task.spec import Task
from cas_plugin.task.verdicts import Outcome, VerdictSource

__all__ = ["Evaluator", "analyse_task", "build_graph", "classes_of", "graph_dict"]


class Evaluator:
    """State and pair verdicts through a :class:`VerdictSource`, memoised per model content.

    Counts the look-ups and how many of them ran the engine (``computed``).
    """

    def __init__(self, source: VerdictSource, count_observed: bool = False):
        self.source = source
        self.count_observed = count_observed
        self.lookups = 0
        self.computed = 0
        self._memo: dict[tuple, Outcome] = {}

    def _get(self, key, call) -> Outcome:
        if key not in self._memo:
            outcome = call()
            self.lookups += 1
            self.computed += outcome.computed
            self._memo[key] = outcome
        return self._memo[key]

    def identifiability(self, model) -> Outcome:
        return self._get(("i", self.source.digest(model)),
                         lambda: self.source.identifiability(model))

    def distinguishability(self, model_a, model_b, given) -> Outcome:
        key = ("d", self.source.digest(model_a), self.source.digest(model_b),
               tuple(sorted(given.items())))
        return self._get(key, lambda: self.source.distinguishability(model_a, model_b,
                                                                     given or None))

    # -- records ------------------------------------------------------------------------
    def state_record(self, task: Task, cs: ComposedState) -> StateRecord:
        outcome = self.identifiability(cs.ident_model)
        verdict, identifiable, reason, evidence = state_verdict(outcome)
        model = cs.ident_model
        contacts = []
        for c, names in zip(cs.spec.contacts, cs.local):
            m = task.registry.load(c.model)
            contacts.append(ContactRecord(
                model=c.model, path=str(task.registry.path(c.model)), title=m.title,
                features=dict(c.features), shared=dict(c.shared), known=list(c.known),
                fixed={k: str(v) for k, v in c.fixed.items()}, parameters=dict(names)))
        return StateRecord(
            name=cs.name, title=cs.spec.title, contacts=contacts, model=cs.model.name,
            identify_model=model.name, composed=cs.composed,
            hash=self.source.digest(cs.model), sensors=list(model.sensors),
            angles=list(model.angles), parameters=list(model.parameters),
            known=list(model.known), unknowns=list(model.unknowns),
            equations=[str(e) for e in model.equations],
            constraints=[str(h) for h in model.constraints],
            task_parameters=dict(cs.task_of), status=outcome.status, verdict=verdict,
            identifiable=identifiable, reason=reason, evidence=evidence,
            coefficient_verdict=_coefficient(Identifiability, evidence))

    def pair_record(self, a: ComposedState, b: ComposedState, adjacent: bool) -> PairRecord:
        given = pair_given(a, b)
        model_a, model_b = pair_models(a, b, given)
        decided = decide_pair(self.source, a, b, given, self.count_observed)
        if decided is not None:
            verdict, reason, evidence = decided
            uniform, status = verdict, "ok"
        else:
            outcome = self.distinguishability(model_a, model_b, given)
            verdict, uniform, reason, evidence = pair_verdict(outcome)
            status = outcome.status
        return PairRecord(a=a.name, b=b.name, adjacent=adjacent, model_a=model_a.name,
                          model_b=model_b.name, given=given, status=status, verdict=verdict,
                          uniform_verdict=uniform,
                          distinguishable=verdict is Distinguishability.DISTINGUISHABLE,
                          reason=reason, evidence=evidence,
                          coefficient_verdict=_coefficient(Distinguishability, evidence, verdict))


def _coefficient(enum, evidence, default=None):
    value = evidence.get("coefficient_verdict")
    return enum(value) if value else default


def _pairs(task: Task, scope: PairScope) -> list[tuple[str, str, bool]]:
    names = [s.name for s in task.states]
    edges = {frozenset(t) for t in task.transitions}
    if scope is PairScope.ALL:
        return [(a, b, frozenset((a, b)) in edges) for a, b in combinations(names, 2)]
    order = {n: i for i, n in enumerate(names)}
    seen, out = set(), []
    for t in task.transitions:
        key = frozenset(t)
        if key not in seen:
            seen.add(key)
            a, b = sorted(t, key=order.get)
            out.append((a, b, True))
    return out


def classes_of(names, pairs) -> list[list[str]]:
    """Connected components of the "cannot tell apart" graph (pairs not proved distinguishable).

    >>> from types import SimpleNamespace as P
    >>> classes_of(["a", "b", "c"], [P(a="a", b="c", distinguishable=False)])
    [['a', 'c'], ['b']]
    """
    g = nx.Graph()
    g.add_nodes_from(names)
    g.add_edges_from((p.a, p.b) for p in pairs if not p.distinguishable)
    order = {n: i for i, n in enumerate(names)}
    comps = [sorted(c, key=order.get) for c in nx.connected_components(g)]
    return sorted(comps, key=lambda c: order[c[0]])


def _matrix(names, pairs) -> dict[str, dict[str, str]]:
    m = {a: {b: "not_checked" for b in names if b != a} for a in names}
    for p in pairs:
        m[p.a][p.b] = m[p.b][p.a] = p.verdict.value
    return m


def _feasibility(states, pairs) -> tuple[Feasibility, list[str]]:
    reasons = []
    for s in states:
        if s.identifiable is False:
            reasons.append(f"state {s.name} is {s.verdict.value}")
        elif s.identifiable is None:
            reasons.append(f"state {s.name}: no identifiability verdict ({s.reason})")
    for p in pairs:
        if p.verdict is Distinguishability.INDISTINGUISHABLE:
            reasons.append(f"states {p.a} and {p.b} are indistinguishable")
        elif p.verdict is Distinguishability.INCONCLUSIVE:
            reasons.append(f"states {p.a} and {p.b}: distinguishability inconclusive"
                           + (f" ({p.reason})" if p.reason else ""))
    if any(s.identifiable is False for s in states) or any(
            p.verdict is Distinguishability.INDISTINGUISHABLE for p in pairs):
        return Feasibility.INFEASIBLE, reasons
    if reasons:
        return Feasibility.INCONCLUSIVE, reasons
    return Feasibility.FEASIBLE, ["every state is identifiable and every checked pair of states "
                                  "is distinguishable"]


def build_graph(states, transitions, pairs, classes) -> nx.DiGraph:
    """The task's state graph: nodes are states, edges transitions, with verdict attributes.

    ``states``, ``pairs`` are :class:`StateRecord` / :class:`PairRecord` objects or their
    ``to_dict()`` mappings; pairs not on a transition are kept in the graph attribute
    ``pairs`` (the DiGraph's edges are exactly the transitions).
    """
    get = lambda obj, key: obj[key] if isinstance(obj, dict) else getattr(obj, key)
    value = lambda v: getattr(v, "value", v)
    cls = {n: i for i, c in enumerate(classes) for n in c}
    verdicts = {frozenset((get(p, "a"), get(p, "b"))): value(get(p, "verdict")) for p in pairs}
    g = nx.DiGraph()
    for s in states:
        name = get(s, "name")
        g.add_node(name, title=get(s, "title"), model=get(s, "model"),
                   contacts=[get(c, "model") for c in get(s, "contacts")],
                   identifiability=value(get(s, "verdict")) or get(s, "status"),
                   identifiable=get(s, "identifiable"), indistinguishability_class=cls.get(name))
    for a, b in transitions:
        g.add_edge(a, b, distinguishability=verdicts.get(frozenset((a, b)), "not_checked"))
    g.graph["pairs"] = [{"a": get(p, "a"), "b": get(p, "b"), "adjacent": get(p, "adjacent"),
                         "verdict": value(get(p, "verdict"))} for p in pairs]
    return g


def graph_dict(g: nx.DiGraph) -> dict:
    """Node and edge lists of a state graph (stable order, plain JSON values)."""
    return {"directed": True,
            "nodes": [{"id": n, **attrs} for n, attrs in g.nodes(data=True)],
            "edges": [{"source": a, "target": b, **attrs} for a, b, attrs in g.edges(data=True)],
            "pairs": list(g.graph.get("pairs", []))}


def _step(progress, label: str, record):
    """``record``, once ``progress`` shows it done."""
    if progress is not None:
        progress.advance(label, record.verdict.value if record.verdict else record.status)
    return record


def analyse_task(task: Task, *, pairs: str | PairScope = PairScope.ALL,
                 source: VerdictSource | None = None, remedies: bool = True,
                 max_known: int = 2, count_observed: bool = False,
                 progress=None) -> TaskAnalysis:
    """Analyse a task: can a contact-state estimator work with these models and sensors?

    Parameters
    ----------
    task : Task
        From :func:`~cas_plugin.task.spec.load_task`.
    pairs : {"all", "adjacent"}
        Test every pair of states, or only the transition edges.
    source : VerdictSource, optional
        Where verdicts come from (default: shipped + user theorem base).
    remedies : bool
        Search remedies for every failing state and pair (each re-checked by the engine).
    max_known : int
        Largest number of parameter groups made known together in one remedy.
    count_observed : bool
        Assume the estimator observes the number of active point contacts (for
        instance from force sensing): states with different numbers are then
        distinguishable.  Off by default: Definition 3 compares coefficients only,
        and a state whose contacts are a subset of another's is indistinguishable
        from it.
    progress : cas_plugin.progress.Progress, optional
        Advanced once per state and pair (a command's bar on stderr).

    Examples
    --------
    >>> import os, tempfile
    >>> from cas_plugin.task.spec import task_from_mapping
    >>> from cas_plugin.task.verdicts import VerdictSource, open_base
    >>> t = task_from_mapping({"name": "ex1", "dimension": 2, "states": [
    ...     {"name": "vertex-edge", "contacts": [{"model": "paper-A"}]},
    ...     {"name": "edge-vertex", "contacts": [{"model": "paper-B"}]}]})
    >>> src = VerdictSource(open_base(os.path.join(tempfile.mkdtemp(), "u.sqlite")), budget=None)
    >>> r = analyse_task(t, source=src)
    >>> r.feasibility.value, r.pair("vertex-edge", "edge-vertex").verdict.value
    ('feasible', 'distinguishable')
    """
    start = time.perf_counter()
    scope = PairScope(pairs)
    source = VerdictSource() if source is None else source
    calls_before = source.engine_calls
    ev = Evaluator(source, count_observed)
    composed = {cs.name: cs for cs in compose_task(task)}
    todo = _pairs(task, scope)
    if progress is not None:
        progress.add(len(composed) + len(todo))
    states = [_step(progress, f"state {cs.name}", ev.state_record(task, cs))
              for cs in composed.values()]
    pair_records = [_step(progress, f"pair {a} | {b}", ev.pair_record(composed[a], composed[b],
                                                                        adj))
                    for a, b, adj in todo]
    names = list(composed)
    classes = classes_of(names, pair_records)
    feasibility, reasons = _feasibility(states, pair_records)
    failures = search_remedies(task, composed, states, pair_records, ev, max_known=max_known) \
        if remedies else []
    graph = graph_dict(build_graph(states, task.transitions, pair_records, classes))
    notes = []
    if any(p.given for p in pair_records) or task.known:
        notes.append("known parameters shared by two states enter their pair test as equal "
                     "known values (paper eq. 28); a known parameter of only one of the two "
                     "states is a known constant when that state's model is tried")
    if count_observed:
        notes.append("assumption: the number of active point contacts is observed, so states "
                     "with different numbers of contacts are distinguishable")
    if any(p.evidence.get("nested") for p in pair_records):
        notes.append("nested states: when every contact of one state is a contact of another, "
                     "the smaller state's model fits every motion of the larger one, so "
                     "Definition 3 cannot separate them; an estimator must observe the number "
                     "of active contacts (count_observed) or the contact forces (a wrist "
                     "force-torque sensor, task sensors [pose, wrench]) to tell them apart")
    if task.wrench:
        notes.append("a wrist force-torque sensor measures the contact wrench: each state is "
                     "its wrench model (the wrench in the span of the contact wrenches, the "
                     "multipliers eliminated), and nested states are tested, not assumed "
                     "indistinguishable")
    if task.held_sensors:
        notes.append(f"sensors not measured, held at known values: "
                     f"{', '.join(task.held_sensors)}")
    return TaskAnalysis(
        task=task.name, title=task.title, description=task.description, source=task.source,
        path=task.path, dimension=task.dimension,
        sensors=list(task.sensors) + (list(WRENCH_SENSORS[task.dimension]) if task.wrench else []),
        held_sensors=list(task.held_sensors), known=list(task.known), pairs_scope=scope,
        states=states, transitions=[list(t) for t in task.transitions], pairs=pair_records,
        matrix=_matrix(names, pair_records), classes=classes, feasibility=feasibility,
        reasons=reasons, failures=failures, graph=graph,
        engine_calls=source.engine_calls - calls_before, computed=ev.computed,
        lookups=ev.lookups, base=source.paths, count_observed=count_observed, notes=notes,
        seconds=round(time.perf_counter() - start, 4))
