"""Remedies for failing states and pairs, found by search and re-checked by the engine.

Three kinds of change are searched, each as an edit of the task file so that the
re-check is simply the analysis of the edited task:

* a **known parameter** (paper eq. 28 for Example 4): a group of parameters tied by
  a constraint (a cos/sin pair is one angle) is made known; for a pair only task
  parameters occurring in both states can help, as the pair test equates them;
* a **reduced parameterization** (C' for C in Example 3): a contact's model is
  replaced by a library variant with fewer parameters that is a specialization of
  it (the dropped parameters fixed at 0 or +-1, verified by expansion), or, for an
  unidentifiable state, the free parameters the engine reports are fixed (a circle
  pair at cos, sin = 1, 0), exactly the paper's reduction of C to C';
* an **added sensor**: a sensor the task holds fixed is measured; for nested states, which
  no other change separates, a wrist force-torque sensor is added (the paper's Section 6):
  the states become their wrench models.

Single changes are tried first; when none works, unions of two known-parameter
groups.  A remedy is listed only when every re-check passes; its verdicts are
part of the record.
"""

from __future__ import annotations

import random
from dataclasses import replace
from fractions import Fraction
from itertools import combinations, product

import networkx as nx
import sympy

from cas_plugin.engine.results import Distinguishability
from cas_plugin.errors import ModelError
from cas_plugin.task.compose import ComposedState, compose_state, known_task_parameters
from cas_plugin.task.decisions import (decide_pair, pair_given, pair_models, pair_verdict,
                                       state_verdict)
from cas_plugin.task.results import Failure, PairRecord, Remedy, RemedyCheck, RemedyKind, StateRecord
from cas_plugin.task.spec import Task

__all__ = ["apply_change", "apply_remedy", "catalogue_variants", "search_remedies"]

MAX_CANDIDATES = 40
"""Remedy candidates re-checked per failure at most."""


def apply_change(task: Task, change: dict, name: str | None = None) -> Task:
    """The task with a remedy's ``change`` applied (see :class:`~cas_plugin.task.results.Remedy`).

    Examples
    --------
    >>> from cas_plugin.task.spec import task_from_mapping
    >>> t = task_from_mapping({"name": "t", "dimension": 2, "sensors": ["x", "y"],
    ...     "states": [{"name": "a", "contacts": [{"model": "paper-A"}]}]})
    >>> apply_change(t, {"sensors": ["theta"]}).sensors
    ('theta', 'x', 'y')
    """
    new = task
    if change.get("known"):
        new = new.with_known(change["known"])
    for edit in change.get("contacts", ()):
        state, k = edit["state"], edit["contact"]
        c = new.state(state).contacts[k]
        if "model" in edit:
            model = task.registry.load(edit["model"])
            keep = set(model.parameters)
            c = replace(c, model=edit["model"],
                        shared={p: t for p, t in c.shared.items() if p in keep},
                        known=tuple(p for p in c.known if p in keep),
                        fixed={p: v for p, v in c.fixed.items() if p in keep})
        if "known" in edit:
            c = replace(c, known=c.known + tuple(p for p in edit["known"] if p not in c.known))
        if "fixed" in edit:
            c = replace(c, fixed={**c.fixed, **{p: Fraction(v) for p, v in edit["fixed"].items()}})
        new = new.with_contact(state, k, model=c.model, shared=c.shared, known=c.known,
                               fixed=c.fixed)
    if change.get("sensors"):
        new = new.with_sensors(change["sensors"])
    return replace(new, name=name) if name else new


def apply_remedy(task: Task, remedy: Remedy) -> Task:
    """The task with ``remedy`` applied (same name, ready to be analysed again)."""
    return apply_change(task, remedy.change)


# -- library variants -----------------------------------------------------------------------

def catalogue_variants(registry, name: str) -> list[tuple[str, dict[str, Fraction]]]:
    """Library models that reduce model ``name``: ``[(variant, {dropped parameter: value})]``.

    A variant has the same sensors and number of equations, a strict subset of the
    parameters (same names), no more known parameters, fewer unknowns, and equals the
    model with the dropped parameters fixed at values in {1, 0, -1} that satisfy its
    constraints (checked at a random point, then by expansion).

    Examples
    --------
    >>> from cas_plugin.task.spec import ModelRegistry
    >>> catalogue_variants(ModelRegistry(), "paper-C")
    [('paper-Cprime', {'p5': Fraction(1, 1), 'p6': Fraction(0, 1)})]
    """
    model = registry.load(name)
    info = registry.info(name)
    out = []
    for other in registry.names():
        o_info = registry.info(other)
        if other == name or registry.dimension(other) != registry.dimension(name):
            continue
        if info.get("contact") and o_info.get("contact") not in (None, info["contact"]):
            continue
        if o_info.get("equations") not in (None, len(model.equations)):
            continue
        if o_info.get("unknowns") is not None and o_info["unknowns"] >= len(model.unknowns):
            continue
        variant = registry.load(other)
        dropped = [p for p in model.parameters if p not in variant.parameters]
        if (not dropped or not set(variant.parameters) <= set(model.parameters)
                or set(variant.sensors) != set(model.sensors)
                or len(variant.equations) != len(model.equations)
                or not set(variant.known) <= set(model.known)
                or len(variant.unknowns) >= len(model.unknowns) or len(dropped) > 4):
            continue
        values = _specialization(model, variant, dropped)
        if values is not None:
            out.append((other, values))
    return out


def _specialization(model, variant, dropped):
    rng = random.Random(0)
    symbols = set().union(*(e.free_symbols for e in model.equations))
    point = {s: sympy.Rational(rng.randint(-50, 50), rng.randint(1, 50)) for s in symbols}
    for values in product((1, 0, -1), repeat=len(dropped)):
        fix = {sympy.Symbol(p): sympy.Integer(v) for p, v in zip(dropped, values)}
        if any(sympy.expand(h.xreplace(fix)).free_symbols == set()
               and sympy.expand(h.xreplace(fix)) != 0 for h in model.constraints):
            continue
        rest = {s: v for s, v in point.items() if s not in fix}
        if any((e.xreplace(fix) - f).xreplace(rest) != 0
               for e, f in zip(model.equations, variant.equations)):
            continue
        if all(sympy.expand(e.xreplace(fix) - f) == 0
               for e, f in zip(model.equations, variant.equations)):
            return {p: Fraction(v) for p, v in zip(dropped, values)}
    return None


# -- the search -----------------------------------------------------------------------------

def _groups(models, names) -> list[list[str]]:
    """``names`` split into groups tied by constraints (a cos/sin pair is one group)."""
    wanted = list(dict.fromkeys(names))
    g = nx.Graph()
    g.add_nodes_from(wanted)
    for model, rename in models:
        for h in model.constraints:
            linked = [rename.get(str(s)) for s in h.free_symbols]
            linked = sorted({n for n in linked if n in g})
            g.add_edges_from(zip(linked, linked[1:]))
    order = {n: i for i, n in enumerate(wanted)}
    return sorted((sorted(c, key=order.get) for c in nx.connected_components(g)),
                  key=lambda c: order[c[0]])


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_.-" else "-" for ch in text)[:80]


class _Search:
    """Candidate remedies of one failure, re-checked through the evaluator."""

    def __init__(self, task: Task, ev, composed: dict[str, ComposedState]):
        self.task = task
        self.ev = ev
        self.composed = composed
        self.tried = 0

    def variant_task(self, change: dict, tag: str) -> Task:
        return apply_change(self.task, change, name=_slug(f"{self.task.name}.{tag}"))

    def check_state(self, task: Task, state: str) -> RemedyCheck:
        cs = compose_state(task, task.state(state), known_task_parameters(task))
        outcome = self.ev.identifiability(cs.ident_model)
        verdict, identifiable, _, evidence = state_verdict(outcome)
        return RemedyCheck(test="identifiability", states=[state], models=[cs.ident_model.name],
                           given={}, status=outcome.status,
                           verdict=verdict.value if verdict else None,
                           passed=identifiable is True, computed=outcome.computed,
                           evidence=evidence)

    def check_pair(self, task: Task, a: str, b: str) -> RemedyCheck:
        known = known_task_parameters(task)
        ca, cb = (compose_state(task, task.state(n), known) for n in (a, b))
        given = pair_given(ca, cb)
        model_a, model_b = pair_models(ca, cb, given)
        models = [model_a.name, model_b.name]
        decided = decide_pair(self.ev.source, ca, cb, given, self.ev.count_observed)
        if decided is not None:
            verdict, _, evidence = decided
            return RemedyCheck(test="distinguishability", states=[a, b], models=models,
                               given=given, status="ok", verdict=verdict.value,
                               passed=verdict is Distinguishability.DISTINGUISHABLE,
                               computed=False, evidence=evidence)
        outcome = self.ev.distinguishability(model_a, model_b, given)
        verdict, _, _, evidence = pair_verdict(outcome)
        return RemedyCheck(test="distinguishability", states=[a, b], models=models,
                           given=given, status=outcome.status, verdict=verdict.value,
                           passed=verdict is Distinguishability.DISTINGUISHABLE,
                           computed=outcome.computed, evidence=evidence)

    def attempt(self, kind, target, description, change, tag, checks_of, equivalent=None):
        """Re-check one candidate; the :class:`Remedy` if every check passes, else None."""
        if self.tried >= MAX_CANDIDATES:
            return None
        self.tried += 1
        try:
            task = self.variant_task(change, tag)
            checks = checks_of(task)
        except ModelError:
            return None  # the change does not give a valid model (e.g. a violated constraint)
        if not all(c.passed for c in checks):
            return None
        return Remedy(kind=kind, target=target, description=description, change=change,
                      checks=checks, verified=True,
                      equivalent_model=equivalent(task) if equivalent else None)

    # -- known parameters ---------------------------------------------------------------
    def known_candidates(self, groups, max_known, attempt_group, free_dimension=0):
        """Known-parameter remedies: single groups first, then combinations of groups.

        Declaring ``k`` parameters known lowers the dimension of the solution set by at most
        ``k``, so candidates with fewer names than ``free_dimension`` cannot succeed and are
        not re-checked.
        """
        enough = lambda names: len(names) >= free_dimension
        found = [r for r in (attempt_group(list(g)) for g in groups if enough(g)) if r]
        size = 2
        while not found and size <= max_known and len(groups) >= size:
            for combo in combinations(groups, size):
                names = [n for g in combo for n in g]
                r = attempt_group(names) if enough(names) else None
                if r:
                    found.append(r)
            size += 1
        return found


def _known_change(cs: ComposedState, names) -> tuple[dict, str]:
    task_params = [cs.task_of[n] for n in names if n in cs.task_of]
    edits: dict[int, list[str]] = {}
    for n in names:
        if n not in cs.task_of:
            k, p = cs.origin[n]
            edits.setdefault(k, []).append(p)
    change, words = {}, []
    if task_params:
        change["known"] = task_params
        words.append("task parameter" + ("s " if len(task_params) > 1 else " ")
                     + ", ".join(task_params))
    if edits:
        change["contacts"] = [{"state": cs.name, "contact": k, "known": ps}
                              for k, ps in sorted(edits.items())]
        words += [f"{', '.join(ps)} of contact {k + 1} ({cs.spec.contacts[k].model}) in "
                  f"state {cs.name}" for k, ps in sorted(edits.items())]
    return change, "make " + " and ".join(words) + " known"


def _free_reduction(cs: ComposedState, free: list[str]) -> dict | None:
    """Fix the engine's free parameters and their constraint partners (circle: 1, 0)."""
    model = cs.ident_model
    groups = _groups([(model, {p: p for p in model.parameters})], model.unknowns)
    fixed: dict[int, dict[str, int]] = {}
    for group in groups:
        if not set(group) & set(free):
            continue
        if any(n in cs.task_of for n in group):
            return None  # a shared parameter is not fixed in one contact only
        values = [1] + [0] * (len(group) - 1) if _is_circle(model, group) else [0] * len(group)
        for n, v in zip(group, values):
            k, p = cs.origin[n]
            fixed.setdefault(k, {})[p] = v
    if not fixed:
        return None
    return {"contacts": [{"state": cs.name, "contact": k, "fixed": f}
                         for k, f in sorted(fixed.items())]}


def _is_circle(model, group) -> bool:
    target = sum(sympy.Symbol(n) ** 2 for n in group) - 1
    return any(sympy.expand(h - target) == 0 for h in model.constraints)


def _equivalent(task: Task, state: str, source):
    """A library model with the same mathematics as the (single-contact) state's model."""
    def find(new_task):
        cs = compose_state(new_task, new_task.state(state), known_task_parameters(new_task))
        if len(cs.spec.contacts) != 1:
            return None
        digest = source.digest(cs.model)
        reg = task.registry
        for name in reg.names():
            info = reg.info(name)
            if reg.dimension(name) != task.dimension or info.get("equations") not in (None, 1):
                continue
            if info.get("unknowns") not in (None, len(cs.model.unknowns)):
                continue
            if source.digest(reg.load(name)) == digest:
                return name
        return None
    return find


def _state_failure(search: _Search, record: StateRecord, max_known: int) -> Failure:
    task, cs = search.task, search.composed[record.name]
    target = f"state {record.name}"
    remedies = []
    check = lambda t: [search.check_state(t, record.name)]

    def known_group(names):
        change, text = _known_change(cs, names)
        return search.attempt(RemedyKind.KNOWN_PARAMETER, target, text, change,
                              f"{record.name}.known-{'-'.join(names)}", check)

    groups = _groups([(cs.ident_model, {p: p for p in cs.ident_model.parameters})],
                     cs.ident_model.unknowns)
    dimension = (record.evidence.get("data") or {}).get("dimension") or 0
    remedies += search.known_candidates(groups, max_known, known_group, max(dimension, 0))
    for k, c in enumerate(cs.spec.contacts):
        for variant, values in catalogue_variants(task.registry, c.model):
            fixed = ", ".join(f"{p} = {v}" for p, v in values.items())
            r = search.attempt(
                RemedyKind.REDUCED_PARAMETERIZATION, target,
                f"replace {c.model} (contact {k + 1}) by its reduced variant {variant} "
                f"({fixed})", {"contacts": [{"state": record.name, "contact": k,
                                             "model": variant}]},
                f"{record.name}.variant-{k + 1}-{variant}", check)
            if r:
                remedies.append(r)
    free = record.evidence.get("free_parameters") or []
    change = _free_reduction(cs, free) if free else None
    if change:
        text = "; ".join(
            f"fix {', '.join(f'{p} = {v}' for p, v in e['fixed'].items())} in contact "
            f"{e['contact'] + 1} ({cs.spec.contacts[e['contact']].model})"
            for e in change["contacts"])
        r = search.attempt(RemedyKind.REDUCED_PARAMETERIZATION, target,
                           f"reduce the parameterization: {text} (the engine reports "
                           f"{', '.join(free)} free)", change, f"{record.name}.reduced", check,
                           equivalent=_equivalent(task, record.name, search.ev.source))
        if r:
            remedies.append(r)
    remedies += _sensor_remedies(search, target, check, record.name)
    return Failure(target=target, kind="state", states=[record.name],
                   verdict=record.verdict.value, remedies=remedies, tried=search.tried,
                   searched=[k.value for k in RemedyKind])


def _sensor_remedies(search, target, check, tag):
    out = []
    for s in search.task.held_sensors:
        r = search.attempt(RemedyKind.ADDED_SENSOR, target, f"measure the sensor {s}",
                           {"sensors": [s]}, f"{tag}.sensor-{s}", check)
        if r:
            out.append(r)
    return out


def _wrench_remedy(search, target, check, tag) -> list:
    """"Add a wrist force-torque sensor": the states' wrench models, re-checked (Section 6)."""
    if search.task.wrench:
        return []
    r = search.attempt(RemedyKind.ADDED_SENSOR, target,
                       "add a wrist force-torque sensor (measure the contact wrench)",
                       {"sensors": ["wrench"]}, f"{tag}.sensor-wrench", check)
    return [r] if r else []


def _pair_failure(search: _Search, record: PairRecord, max_known: int) -> Failure:
    task = search.task
    ca, cb = search.composed[record.a], search.composed[record.b]
    target = f"pair {record.a} | {record.b}"
    check = lambda t: [search.check_pair(t, record.a, record.b)]
    known = known_task_parameters(task)
    common = [t for t in ca.task_of.values() if t in set(cb.task_of.values()) and t not in known]
    groups = _groups([(ca.model, ca.task_of), (cb.model, cb.task_of)], common)

    def known_group(names):
        return search.attempt(RemedyKind.KNOWN_PARAMETER, target,
                              f"make the task parameter{'s' if len(names) > 1 else ''} "
                              f"{', '.join(names)} known", {"known": names},
                              f"{record.a}.{record.b}.known-{'-'.join(names)}", check)

    remedies = search.known_candidates(groups, max_known, known_group)
    for cs in (ca, cb):
        for k, c in enumerate(cs.spec.contacts):
            for variant, values in catalogue_variants(task.registry, c.model):
                change = {"contacts": [{"state": cs.name, "contact": k, "model": variant}]}
                fixed = ", ".join(f"{p} = {v}" for p, v in values.items())
                r = search.attempt(
                    RemedyKind.REDUCED_PARAMETERIZATION, target,
                    f"replace {c.model} (contact {k + 1} of state {cs.name}) by its reduced "
                    f"variant {variant} ({fixed})", change,
                    f"{record.a}.{record.b}.variant-{cs.name}-{k + 1}-{variant}",
                    lambda t, s=cs.name: check(t) + [search.check_state(t, s)])
                if r:
                    remedies.append(r)
    remedies += _sensor_remedies(search, target, check, f"{record.a}.{record.b}")
    return Failure(target=target, kind="pair", states=[record.a, record.b],
                   verdict=record.verdict.value, remedies=remedies, tried=search.tried,
                   searched=[k.value for k in RemedyKind])


def _nested_failure(search: _Search, record: PairRecord) -> Failure:
    """Nested states: only a sensor of the contact forces can separate them."""
    target = f"pair {record.a} | {record.b}"
    check = lambda t: [search.check_pair(t, record.a, record.b)]
    remedies = _wrench_remedy(search, target, check, f"{record.a}.{record.b}")
    note = ("nested contacts: a known parameter, a reduced variant used in both states or an "
            "added pose sensor keeps the witness (restriction of the larger state's "
            "parameters), so no remedy of those kinds exists; ")
    note += ("a wrist force-torque sensor does separate them (the larger state's wrenches "
             "leave the smaller one's span)" if remedies else
             "only observing the number of active contacts separates them")
    return Failure(target=target, kind="pair", states=[record.a, record.b],
                   verdict=record.verdict.value, remedies=remedies, tried=search.tried,
                   searched=[RemedyKind.ADDED_SENSOR.value] if search.tried else [],
                   notes=[note])


def search_remedies(task: Task, composed: dict[str, ComposedState], states, pairs, ev,
                    max_known: int = 2) -> list[Failure]:
    """A :class:`Failure` (with its verified remedies) for every failing state and pair.

    A state fails when it is unidentifiable, a pair when it is not proved
    distinguishable.  Failures without a verdict (budget exceeded, engine error)
    get no search; a note says so.
    """
    out = []
    for record in states:
        if record.identifiable is False:
            out.append(_state_failure(_Search(task, ev, composed), record, max_known))
        elif record.identifiable is None:
            out.append(Failure(target=f"state {record.name}", kind="state",
                               states=[record.name], verdict=record.status, remedies=[],
                               tried=0, searched=[],
                               notes=[f"no verdict ({record.reason}); no remedy search"]))
    for record in pairs:
        if record.distinguishable:
            continue
        if record.status != "ok":
            out.append(Failure(target=f"pair {record.a} | {record.b}", kind="pair",
                               states=[record.a, record.b], verdict=record.status, remedies=[],
                               tried=0, searched=[],
                               notes=[f"no verdict ({record.reason}); no remedy search"]))
            continue
        if record.evidence.get("nested"):
            out.append(_nested_failure(_Search(task, ev, composed), record))
            continue
        out.append(_pair_failure(_Search(task, ev, composed), record, max_known))
    for f in out:
        if f.searched and not f.remedies:
            f.notes.append(f"no remedy found among {f.tried} candidate(s) re-checked")
        if f.tried >= MAX_CANDIDATES:
            f.notes.append(f"the search stopped after {MAX_CANDIDATES} candidates")
    return out
