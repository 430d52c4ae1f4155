"""Verdicts of task states and pairs: from verdict outcomes, or decided without the engine.

:func:`state_verdict` and :func:`pair_verdict` turn an
:class:`~cas_plugin.task.verdicts.Outcome` into the verdict a task analysis reports
(the data level decides; the coefficient verdict is kept as evidence).
:func:`decide_pair` settles the pairs that need no engine call (an observed contact
count, the same model, nested contacts); :func:`pair_given` and :func:`pair_models` are
the given condition and the two models of the pair test of two composed states.  Both the analysis
(:mod:`cas_plugin.task.analysis`) and the remedy search (:mod:`cas_plugin.task.remedies`)
judge through these functions.
"""

from __future__ import annotations

from cas_plugin.engine.results import Distinguishability, Identifiability
from cas_plugin.task.compose import ComposedState
from cas_plugin.task.verdicts import Outcome

__all__ = ["decide_pair", "nested_witness", "pair_given", "pair_models", "pair_verdict",
           "state_verdict"]

_IDENTIFIABLE = (Identifiability.GLOBALLY, Identifiability.LOCALLY)


def pair_given(a: ComposedState, b: ComposedState) -> dict[str, str]:
    """Known task parameters occurring in both states: ``{name in A: name in B}``.

    They enter Definition 3 as the paper's eq. (28) does (``p3 = q3``): both models
    take the same, known value.  A known parameter of only one of the two states
    is held by :func:`pair_models` instead.
    """
    out = {}
    for name_a, t in a.task_of.items():
        if name_a in a.known:
            name_b = b.local_of(t)
            if name_b is not None and name_b in b.known:
                out[name_a] = name_b
    return out


def _untied(a: ComposedState, b: ComposedState, given) -> tuple[set, set]:
    """The known parameters of A and of B that no given condition ties to the other state."""
    return set(a.known) - set(given), set(b.known) - set(given.values())


def pair_models(a: ComposedState, b: ComposedState, given):
    """The two models of the pair test of states ``a`` and ``b``.

    A parameter known in one state only (a private ``known`` parameter, or a known task
    parameter the other state does not involve) is known to the estimator when it tries
    that state's hypothesis: the state's model then declares its known parameters, and
    the engine holds a destination's known parameter at a generic constant, independent
    of the source's parameters (a wall whose normal is known does not turn to fit the
    data of another wall).  Known parameters tied by ``given`` enter as eq. (28).  Without
    untied known parameters the models are the states' own (the same stored rows).

    Examples
    --------
    >>> from cas_plugin.task.compose import compose_task
    >>> from cas_plugin.task.spec import task_from_mapping
    >>> wall = lambda n: {"name": f"on-{n}", "contacts": [{"model": "paper-A", "shared": {
    ...     "p1": f"{n}_c", "p2": f"{n}_s", "p3": "gx", "p4": "gy"}}]}
    >>> t = task_from_mapping({"name": "walls", "dimension": 2, "known": [
    ...     "w1_c", "w1_s", "w2_c", "w2_s"], "states": [wall("w1"), wall("w2")]})
    >>> a, b = compose_task(t)
    >>> ma, mb = pair_models(a, b, pair_given(a, b))
    >>> ma.known, mb.known
    (('p1', 'p2'), ('p1', 'p2'))
    """
    untied_a, untied_b = _untied(a, b, given)
    if untied_a or untied_b:
        return a.ident_model, b.ident_model
    return a.model, b.model


def decide_pair(source, a: ComposedState, b: ComposedState, given, count_observed=False):
    """``(verdict, reason, evidence)`` of a pair decided without the engine, else ``None``.

    * ``count_observed`` and different numbers of point contacts (equations):
      distinguishable under that assumption;
    * the same model (and a given condition equating each parameter with itself):
      indistinguishable, the identity is a witness;
    * nested contacts (:func:`nested_witness`): indistinguishable.
    """
    na, nb = _point_contacts(a), _point_contacts(b)
    if count_observed and na != nb:
        return (Distinguishability.DISTINGUISHABLE,
                f"{na} and {nb} point contacts: the number of active contacts is assumed "
                "observed", {"by_contact_count": True, "equations": [na, nb],
                              "computed": False,
                              "coefficient_verdict": Distinguishability.DISTINGUISHABLE.value})
    untied_a, untied_b = _untied(a, b, given)
    if source.digest(a.model) == source.digest(b.model) and all(
            k == v for k, v in given.items()) and not (untied_a or untied_b):
        return (Distinguishability.INDISTINGUISHABLE, "the two states have the same model",
                {"identical_models": True, "witness": "the identity map", "computed": False,
                 "coefficient_verdict": Distinguishability.INDISTINGUISHABLE.value})
    for small, large, untied in ((a, b, untied_a), (b, a, untied_b)):
        # the witness restricts the larger state's parameters to the smaller's: a known
        # parameter of the smaller state that the larger does not share is a constant there
        if untied:
            continue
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
    if any(_point_contacts(cs) != len(cs.model.equations) for cs in (small, large)):
        # equations of all contacts together (a wrench in the span of the contact wrenches):
        # the larger state's zero set no longer lies in the smaller's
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


def _point_contacts(cs: ComposedState) -> int:
    """The equations of the state's point contacts (one each; the wrench condition follows)."""
    return cs.spans[-1][1] if cs.spans else len(cs.model.equations)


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
