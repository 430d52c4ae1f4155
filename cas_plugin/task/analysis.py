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
from cas_plugin.task.compose import ComposedState, compose_task
from cas_plugin.task.results import (ContactRecord, Feasibility, PairRecord, PairScope, StateRecord,
                                     TaskAnalysis)
from cas_plugin.task.spec import Task
from cas_plugin.task.verdicts import Outcome, VerdictSource

__all__ = ["Evaluator", "analyse_task", "build_graph", "decide_pair", "nested_witness",
           "pair_given"]

_IDENTIFIABLE = (Identifiability.GLOBALLY, Identifiability.LOCALLY)


def pair_given(a: ComposedState, b: ComposedState) -> dict[str, str]:
    """Known task parameters occurring in both states: ``{name in A: name in B}``.

    They enter Definition 3 as the paper's eq. (28) does (``p3 = q3``): both models
    take the same, known value.  Known parameters that occur in only one of the
    two states are left unknown in the pair test, which can only make a
    ``distinguishable`` verdict harder to reach (never wrongly reached).
    """
    out = {}
    for name_a, t in a.task_of.items():
        if name_a in a.known:
            name_b = b.local_of(t)
            if name_b is not None and name_b in b.known:
                out[name_a] = name_b
    return out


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
        decided = decide_pair(self.source, a, b, given, self.count_observed)
        if decided is not None:
            verdict, reason, evidence = decided
            uniform, status = verdict, "ok"
        else:
            outcome = self.distinguishability(a.model, b.model, given)
            verdict, uniform, reason, evidence = pair_verdict(outcome)
            status = outcome.status
        return PairRecord(a=a.name, b=b.name, adjacent=adjacent, model_a=a.model.name,
                          model_b=b.model.name, given=given, status=status, verdict=verdict,
                          uniform_verdict=uniform,
                          distinguishable=verdict is Distinguishability.DISTINGUISHABLE,
                          reason=reason, evidence=evidence,
                          coefficient_verdict=_coefficient(Distinguishability, evidence, verdict))


def _coefficient(enum, evidence, default=None):
    value = evidence.get("coefficient_verdict")
    return enum(value) if value else default


def decide_pair(source, a: ComposedState, b: ComposedState, given, count_observed=False):
    """``(verdict, reason, evidence)`` of a pair decided without the engine, else ``None``.

    * ``count_observed`` and different numbers of point contacts (equations):
      distinguishable under that assumption;
    * the same model (and a given condition equating each parameter with itself):
      indistinguishable, the identity is a witness;
    * nested contacts (:func:`nested_witness`): indistinguishable.
    """
    na, nb = len(a.model.equations), len(b.model.equations)
    if count_observed and na != nb:
        return (Distinguishability.DISTINGUISHABLE,
                f"{na} and {nb} point contacts: the number of active contacts is assumed "
                "observed", {"by_contact_count": True, "equations": [na, nb],
                              "computed": False,
                              "coefficient_verdict": Distinguishability.DISTINGUISHABLE.value})
    if source.digest(a.model) == source.digest(b.model) and all(
            k == v for k, v in given.items()):
        return (Distinguishability.INDISTINGUISHABLE, "the two states have the same model",
                {"identical_models": True, "witness": "the identity map", "computed": False,
                 "coefficient_verdict": Distinguishability.INDISTINGUISHABLE.value})
    for small, large in ((a, b), (b, a)):
        witness = nested_witness(small, large)
        if witness is not None:
            return (Distinguishability.INDISTINGUISHABLE,
                    f"every contact of {small.name} is a contact of {large.name}: with its "
                    f"parameters restricted, {large.name}'s data fit {small.name} (Definition "
                    "3 fails in that direction)",
                    {"nested": True, "smaller": small.name, "larger": large.name,
                     "witness": witness, "computed": False,
                     # the smaller state's equations are some of the larger's: the zero set
                     # of the larger lies in the smaller's, so the data level agrees
                     "coefficient_verdict": Distinguishability.INDISTINGUISHABLE.value})
    return None


def nested_witness(small: ComposedState, large: ComposedState) -> dict[str, str] | None:
    """The witness ``{name in small: name in large}`` when every contact of ``small`` is a
    contact of ``large`` (same model, shared, known and fixed parameters), else ``None``.

    Then, in Definition 3 with each equation of the smaller state compared with its own
    contact's equation in the larger one, the larger state's parameters restricted by
    this map reproduce the smaller state's coefficients: the pair is indistinguishable
    (the smaller state explains every motion of the larger).  The identity of the
    renamed equations and constraints is checked by expansion.
    """
    if len(small.spec.contacts) > len(large.spec.contacts):
        return None
    mapping, used, matched = {}, set(), []
    for k, c in enumerate(small.spec.contacts):
        j = next((j for j, d in enumerate(large.spec.contacts) if j not in used and (
            c.model, c.shared, c.known, c.fixed) == (d.model, d.shared, d.known, d.fixed)), None)
        if j is None:
            return None
        used.add(j)
        matched.append((k, j))
        for p, name in small.local[k].items():
            if mapping.setdefault(name, large.local[j][p]) != large.local[j][p]:
                return None
    for name in small.model.parameters:  # held sensor values: the same task parameter
        if name not in mapping:
            if name not in large.model.parameters:
                return None
            mapping[name] = name
    return mapping if _renamed_subset(small, large, mapping, matched) else None


def _renamed_subset(small, large, mapping, matched) -> bool:
    import sympy

    rule = {sympy.Symbol(a): sympy.Symbol(b) for a, b in mapping.items()}
    for k, j in matched:
        (a0, a1), (b0, _) = small.spans[k], large.spans[j]
        for i in range(a1 - a0):
            e, f = small.model.equations[a0 + i].xreplace(rule), large.model.equations[b0 + i]
            if e != f and sympy.expand(e - f) != 0:  # structural equality first: cheap
                return False
    return all(any(h.xreplace(rule) == g or sympy.expand(h.xreplace(rule) - g) == 0
                   for g in large.model.constraints) for h in small.model.constraints)


_DATA_STATE_KEYS = ("verdict", "solutions", "dimension", "manifold_dimension", "observed",
                    "parameters", "quantities", "free_parameters", "free_directions",
                    "certificate", "nu", "agrees", "reasons", "second_point")


def state_verdict(outcome: Outcome):
    """``(verdict, identifiable, reason, evidence)`` of an identifiability outcome.

    The decision follows the data level (Definition 2: what sensor paths on the contact
    manifold tell); the paper's coefficient verdict (Definition 4) is kept in the evidence
    as ``coefficient_verdict``, and the data-level evidence as ``data``.
    """
    if outcome.status != "ok":
        return None, None, outcome.reason, {"computed": outcome.computed}
    r = outcome.data
    coefficient = Identifiability(r["verdict"])
    keys = ("model", "solutions", "real_solutions", "dimension", "free_parameters",
            "parameters", "certificate", "order", "nu", "second_point", "seed", "backend",
            "notes", "seconds")
    evidence = {k: r.get(k) for k in keys}
    evidence.update(symmetries=len(r.get("symmetries") or []), computed=outcome.computed,
                    source="theorem base", coefficient_verdict=coefficient.value)
    data = r.get("data")
    reason = None
    if data is None:
        verdict = coefficient
        reason = "no data-level verdict in this result (computed by an older engine)"
        identifiable = None
    else:
        evidence["data"] = {k: data.get(k) for k in _DATA_STATE_KEYS}
        evidence["coefficient_free_parameters"] = evidence["free_parameters"]
        evidence["free_parameters"] = data.get("free_parameters") or []
        verdict = Identifiability(data["verdict"])
        identifiable = verdict in _IDENTIFIABLE
        if verdict is Identifiability.INCONCLUSIVE:
            identifiable, reason = None, "; ".join(data.get("reasons") or ["data level undecided"])
        elif data.get("agrees") is False and data.get("reasons"):
            reason = data["reasons"][0]
        if (data.get("second_point") or {}).get("agrees") is False:
            identifiable, reason = None, "the data-level test's two random points disagree"
    if (r.get("second_point") or {}).get("agrees") is False:
        identifiable, reason = None, "the engine's two random points disagree"
    return verdict, identifiable, reason, evidence


def pair_verdict(outcome: Outcome):
    """``(verdict, uniform verdict, reason, evidence)`` of a distinguishability outcome."""
    if outcome.status != "ok":
        return (Distinguishability.INCONCLUSIVE, None, outcome.reason,
                {"computed": outcome.computed})
    r = outcome.data
    keys = ("model_a", "model_b", "order", "nu", "nu_generic", "certificate", "witness",
            "given", "second_point", "seed", "backend", "notes", "seconds")
    evidence = {k: r.get(k) for k in keys}
    evidence["directions"] = {d: {s: res["verdict"] for s, res in v.items()}
                              for d, v in (r.get("directions") or {}).items()}
    coefficient = Distinguishability(r["verdict"])
    evidence.update(computed=outcome.computed, source="theorem base",
                    coefficient_verdict=coefficient.value)
    uniform = Distinguishability(r["uniform_verdict"]) if r.get("uniform_verdict") else None
    data = r.get("data")
    reason = None
    if data is None:
        verdict = Distinguishability.INCONCLUSIVE
        reason = "no data-level verdict in this result (computed by an older engine)"
    else:
        verdict = Distinguishability(data["verdict"])
        evidence["data"] = {
            "verdict": data["verdict"], "witness": data.get("witness"),
            "agrees": data.get("agrees"), "reasons": data.get("reasons") or [],
            "second_point": data.get("second_point"),
            "directions": {d: {"verdict": v["verdict"], "solutions": v.get("solutions"),
                               "dimension": v.get("dimension"), "certificate": v.get("certificate"),
                               "witness": v.get("witness"),
                               "witness_proved": v.get("witness_proved")}
                           for d, v in (data.get("directions") or {}).items()}}
        if data.get("agrees") is False and data.get("reasons"):
            reason = data["reasons"][-1] if coefficient is Distinguishability.DISTINGUISHABLE \
                else data["reasons"][0]
    if (r.get("second_point") or {}).get("agrees") is False and \
            coefficient is not Distinguishability.INCONCLUSIVE:
        reason = (f"the engine's verdict {coefficient.value} at the first random point is not "
                  "confirmed at the second")
        verdict = Distinguishability.INCONCLUSIVE
    return verdict, uniform, reason, evidence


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


def analyse_task(task: Task, *, pairs: str | PairScope = PairScope.ALL,
                 source: VerdictSource | None = None, remedies: bool = True,
                 max_known: int = 2, count_observed: bool = False) -> TaskAnalysis:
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
    from cas_plugin.task.remedies import search_remedies

    start = time.perf_counter()
    scope = PairScope(pairs)
    source = VerdictSource() if source is None else source
    calls_before = source.engine_calls
    ev = Evaluator(source, count_observed)
    composed = {cs.name: cs for cs in compose_task(task)}
    states = [ev.state_record(task, cs) for cs in composed.values()]
    pair_records = [ev.pair_record(composed[a], composed[b], adj)
                    for a, b, adj in _pairs(task, scope)]
    names = list(composed)
    classes = classes_of(names, pair_records)
    feasibility, reasons = _feasibility(states, pair_records)
    failures = search_remedies(task, composed, states, pair_records, ev, max_known=max_known) \
        if remedies else []
    graph = graph_dict(build_graph(states, task.transitions, pair_records, classes))
    notes = []
    if any(p.given for p in pair_records) or task.known:
        notes.append("known parameters shared by two states enter their pair test as equal "
                     "known values (paper eq. 28); a known parameter occurring in only one "
                     "of the two states is treated as unknown there (conservative)")
    if count_observed:
        notes.append("assumption: the number of active point contacts is observed, so states "
                     "with different numbers of contacts are distinguishable")
    if any(p.evidence.get("nested") for p in pair_records):
        notes.append("nested states: when every contact of one state is a contact of another, "
                     "the smaller state's model fits every motion of the larger one, so "
                     "Definition 3 cannot separate them; an estimator must observe the number "
                     "of active contacts (count_observed) to tell them apart")
    if task.held_sensors:
        notes.append(f"sensors not measured, held at known values: "
                     f"{', '.join(task.held_sensors)}")
    return TaskAnalysis(
        task=task.name, title=task.title, description=task.description, source=task.source,
        path=task.path, dimension=task.dimension, sensors=list(task.sensors),
        held_sensors=list(task.held_sensors), known=list(task.known), pairs_scope=scope,
        states=states, transitions=[list(t) for t in task.transitions], pairs=pair_records,
        matrix=_matrix(names, pair_records), classes=classes, feasibility=feasibility,
        reasons=reasons, failures=failures, graph=graph,
        engine_calls=source.engine_calls - calls_before, computed=ev.computed,
        lookups=ev.lookups, base=source.paths, count_observed=count_observed, notes=notes,
        seconds=round(time.perf_counter() - start, 4))
