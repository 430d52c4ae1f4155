"""Compact, JSON-ready summaries of checks: the evidence appendix of a report.

:func:`evidence_dict` summarises one check; :func:`numeric_evidence` runs the
check for a model or a pair and returns that summary.
"""

from __future__ import annotations

from cas_plugin.model.contact_model import ContactModel
from cas_plugin.numeric.crosscheck import (DistinguishabilityCheck, IdentifiabilityCheck,
                                           check_distinguishability, check_identifiability)
from cas_plugin.numeric.findings import UNVERIFIED, format_condition
from cas_plugin.numeric.fitting import DEFAULT_STARTS
from cas_plugin.numeric.simulation import DEFAULT_PATH_LENGTH

__all__ = [
    "evidence_dict",
    "numeric_evidence",
]


def evidence_dict(check: IdentifiabilityCheck | DistinguishabilityCheck) -> dict:
    """A compact, JSON-ready summary of one check for a report's evidence appendix.

    Keys: ``kind`` (``identifiability`` / ``distinguishability``), ``subject``,
    ``source`` of the symbolic verdict, ``symbolic``, ``numeric``, ``baseline``
    (identifiability only: the ref. [5] condition-number rule), ``agrees``,
    ``findings`` (list of dicts), ``settings`` and a one-line ``summary``;
    ``numeric`` is None when no numeric evidence could be produced.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "lin", "sensors": ["x", "y"], "parameters": ["a"],
    ...                         "equations": ["a*x + y - 1"]})
    >>> e = evidence_dict(check_identifiability(m, path_length=5, starts=3, use_base=False))
    >>> e["summary"].split(";")[0]
    'lin: symbolic globally_identifiable (engine)'
    """
    if check.numeric is None:
        return _unverified_dict(check)
    if isinstance(check, IdentifiabilityCheck):
        n = check.numeric
        b = n.baseline
        numeric = {
            "verdict": n.verdict.value, "coefficient_verdict": n.coefficient_verdict.value,
            "n_parameters": n.n_parameters, "rank": n.coefficients.rank,
            "data_rank": n.data.rank, "dimension": n.coefficients.dimension,
            "clusters": n.coefficients.clusters, "data_clusters": n.data.clusters,
            "converged": n.converged, "starts": n.starts, "path_length": n.path_length,
            "twins": [{"kind": t["kind"], "matrix": t["matrix"]} for t in n.twins],
            "parameters": {k: v.value for k, v in n.coefficients.parameters.items()},
            "quantities": {k: v.value for k, v in n.coefficients.quantities.items()},
            "p_hat": n.p_hat}
        baseline = {k: b[k] for k in ("condition_number", "scaled_condition_number",
                                      "singular_values", "rule_verdict", "rule", "scope")}
        summary = (f"{check.model}: symbolic {check.symbolic['verdict']} ({check.source}); "
                   f"numeric {n.coefficient_verdict.value} (rank {n.coefficients.rank}/"
                   f"{n.n_parameters}, {n.coefficients.clusters} solution cluster(s)); sensor "
                   f"data {n.verdict.value}; condition number "
                   f"{format_condition(b['condition_number'])} -> rule says {b['rule_verdict']}")
        out = {"kind": "identifiability", "subject": check.model, "baseline": baseline}
    else:
        n = check.numeric
        numeric = {"verdict": n.verdict.value, "coefficient_verdict": n.coefficient_verdict.value,
                   "directions": {d: {"verdict": v.verdict,
                                      "coefficient_verdict": v.coefficient_verdict,
                                      "distance": v.distance,
                                      "validation_distance": v.validation_distance,
                                      "relation": None if v.relation is None else
                                      {"kind": v.relation["kind"], "matrix": v.relation["matrix"]}}
                                  for d, v in n.directions.items()},
                   "starts": n.starts, "path_length": n.path_length}
        dist = ", ".join(f"{d} {v.coefficient_verdict} (distance {v.distance:.2g})"
                         for d, v in n.directions.items())
        subject = check.subject
        summary = (f"{subject}: symbolic {check.symbolic['verdict']} ({check.source}); numeric "
                   f"{n.coefficient_verdict.value} ({dist}); sensor data {n.verdict.value}")
        out = {"kind": "distinguishability", "subject": subject, "given": dict(check.given),
               "witness_check": check.witness_check}
    out.update({"source": check.source, "symbolic": dict(check.symbolic), "numeric": numeric,
                "agrees": check.agrees, "findings": [f.to_dict() for f in check.findings],
                "settings": {"seed": check.numeric.seed, "path_length": check.numeric.path_length,
                             "starts": check.numeric.starts},
                "summary": summary})
    return out


def _unverified_dict(check) -> dict:
    kind = "identifiability" if isinstance(check, IdentifiabilityCheck) else "distinguishability"
    reason = "; ".join(f.explanation for f in check.findings if f.kind == UNVERIFIED)
    return {"kind": kind, "subject": check.subject, "source": check.source,
            "symbolic": dict(check.symbolic), "numeric": None, "agrees": check.agrees,
            "findings": [f.to_dict() for f in check.findings], "settings": None,
            "summary": f"{check.subject}: symbolic {check.symbolic['verdict']} "
                       f"({check.source}); no numeric evidence: {reason}"}


def numeric_evidence(model: ContactModel, other: ContactModel | None = None, *, given=None,
                     symbolic=None, seed: int = 0, path_length: int = DEFAULT_PATH_LENGTH,
                     starts: int = DEFAULT_STARTS, use_base: bool = True) -> dict:
    """Numeric evidence for one model (identifiability) or a pair, as a plain dict.

    ``symbolic`` may pass the result the caller already has (an
    :class:`~cas_plugin.engine.results.IdentifiabilityResult` or
    :class:`~cas_plugin.engine.results.DistinguishabilityResult`); otherwise it is
    taken from the theorem base or the engine.  See :func:`evidence_dict` for
    the keys.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> sq, line = (model_from_mapping({"name": n, "sensors": ["x"], "parameters": ["a"],
    ...                                 "equations": [e]})
    ...             for n, e in (("sq", "a**2*x - 1"), ("line", "a*x - 1")))
    >>> e = numeric_evidence(sq, path_length=5, starts=8, use_base=False)
    >>> e["kind"], e["numeric"]["clusters"], e["agrees"]
    ('identifiability', 2, True)
    >>> e = numeric_evidence(sq, line, path_length=5, starts=8, use_base=False)
    >>> e["kind"], e["subject"], e["settings"]["starts"]
    ('distinguishability', 'sq vs line', 8)
    """
    source = "caller" if symbolic is not None else None
    if other is None:
        check = check_identifiability(model, seed=seed, path_length=path_length, starts=starts,
                                      symbolic=symbolic, source=source, use_base=use_base)
    else:
        check = check_distinguishability(model, other, given=given, seed=seed,
                                         path_length=path_length, starts=starts,
                                         symbolic=symbolic, source=source, use_base=use_base)
    return evidence_dict(check)
