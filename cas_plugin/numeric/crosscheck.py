"""Compare the numeric evidence of :mod:`cas_plugin.numeric.simulation` with the symbolic verdicts.

The symbolic verdicts come from the theorem base when it holds the same
mathematics (content hash), otherwise from the engine; each check says which.
Numeric fits see *zero sets* (what sensor data can tell), while the paper's
coefficient test compares *functions*: ``F`` and ``-F`` share their zero set
but not their Taylor coefficients.  The numeric side reports both levels: the
function level is compared with the coefficient verdict, the zero-set level
with the engine's data-level verdict (:mod:`cas_plugin.engine.data_level`), so no
difference between the two levels is left unexplained.  Only a symbolic result
without a data level (an older theorem base) still gets the ``limit`` finding
for the levels' difference.

Every difference becomes a :class:`Finding`:

* ``disagreement`` -- numeric and symbolic contradict each other (after one
  retry with four times the starts when the numeric search may have missed
  solutions); investigate;
* ``limit`` -- explained: degenerate numeric fits (no contact normal) that
  both symbolic levels exclude, or, for results without a data level, the
  coefficient test comparing functions, not zero sets;
* ``real-vs-complex`` -- the symbolic count includes complex solutions,
  which a real fit cannot find;
* ``unverified`` -- no numeric evidence (e.g. no real sensor path exists), or
  no symbolic verdict (the theorem base records a budget overrun);
* ``stale`` -- a stored symbolic result that the current engine cannot have
  produced (a witness assigning a parameter the target declares known): the
  theorem base needs a rebuild with a new ``ENGINE_VERSION``;
* ``baseline`` -- the paper's ref. [5] rule (condition number < 100) misjudges
  the model; shown because it is what a robotics user would otherwise run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations
from pathlib import Path
from typing import Any, Iterable, Optional, Sequence

import numpy as np

from cas_plugin.engine.results import (DirectionVerdict, Distinguishability, DistinguishabilityResult,
                                       Identifiability, IdentifiabilityResult, _Record)
from cas_plugin.errors import ComputationError, ModelError, TheoremBaseError
from cas_plugin.model.contact_model import ContactModel, load_model
from cas_plugin.numeric.simulation import (DEFAULT_PATH_LENGTH, DEFAULT_STARTS, NumericDistinguishability,
                                           NumericIdentifiability, _off_manifold, compile_model, fit_evidence,
                                           identifiability_evidence, relation)
from cas_plugin.paths import ROOT

__all__ = [
    "CrosscheckReport",
    "DistinguishabilityCheck",
    "Finding",
    "IdentifiabilityCheck",
    "check_distinguishability",
    "check_identifiability",
    "crosscheck",
    "evidence_dict",
    "library_targets",
    "numeric_evidence",
    "symbolic_distinguishability",
    "symbolic_identifiability",
]

RETRY_FACTOR = 4  # a possibly incomplete multistart is repeated once with this many more starts
DISAGREEMENT, LIMIT, REAL, BASELINE = "disagreement", "limit", "real-vs-complex", "baseline"
UNVERIFIED = "unverified"  # no numeric evidence could be produced (the reason is given)
STALE = "stale"  # the stored symbolic result contradicts the current engine's rules


@dataclass(frozen=True)
class Finding(_Record):
    """One difference between the numeric evidence and the symbolic verdict."""

    subject: str
    aspect: str
    kind: str
    symbolic: str
    numeric: str
    explanation: str
    numbers: dict[str, Any] = field(default_factory=dict)

    def line(self) -> str:
        return (f"[{self.kind}] {self.subject} / {self.aspect}: symbolic {self.symbolic}, "
                f"numeric {self.numeric} -- {self.explanation}")


@dataclass(frozen=True)
class IdentifiabilityCheck(_Record):
    """Symbolic identifiability of one model beside its numeric evidence.

    ``agrees`` is None when one side is missing (see the ``unverified`` findings).
    """

    model: str
    source: str
    symbolic: dict[str, Any]
    numeric: Optional[NumericIdentifiability]  # Optional: results._revive reads typing.Union
    agrees: bool | None
    findings: list[Finding]
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class DistinguishabilityCheck(_Record):
    """Symbolic distinguishability of a pair beside its numeric evidence (``agrees`` as above)."""

    model_a: str
    model_b: str
    given: dict[str, str]
    source: str
    symbolic: dict[str, Any]
    numeric: Optional[NumericDistinguishability]
    witness_check: dict[str, Any] | None
    agrees: bool | None
    findings: list[Finding]
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class CrosscheckReport(_Record):
    """Every check of one ``crosscheck`` run, with the settings that make it reproducible."""

    seed: int
    path_length: int
    starts: int
    identifiability: list[IdentifiabilityCheck]
    distinguishability: list[DistinguishabilityCheck]
    disagreements: int
    unverified: int = 0
    stale: int = 0
    seconds: float = 0.0

    @property
    def findings(self) -> list[Finding]:
        return [f for c in self.identifiability + self.distinguishability for f in c.findings]


# -- symbolic sources ---------------------------------------------------------------------------

def _open_base(path=None):
    """The theorem base (shipped + user, or the file ``path``), or None when unavailable."""
    try:
        from cas_plugin.base.store import TheoremBase

        return TheoremBase.open(path) if path is not None else TheoremBase.open()
    except (ImportError, TheoremBaseError, OSError):
        if path is not None:
            raise
        return None


def _stored_hash_matches(tb, model: ContactModel) -> bool:
    """The base holds the same mathematics under this name (content hash, not just the name)."""
    from cas_plugin.base.builder import model_hash

    try:
        return tb.model_info(model.name).get("hash") == model_hash(model)
    except KeyError:
        return False


def _stored(tb, seed, models, *names_and_given):
    """``(result, source)`` from the base, ``(None, reason)`` for a stored non-result, else None."""
    if tb is None or seed != _base_seed() or not all(_stored_hash_matches(tb, m) for m in models):
        return None
    try:
        entry = tb.entry(*names_and_given)
    except (KeyError, TheoremBaseError):
        return None
    if entry is None or entry.status == "skipped":
        return None
    if entry.status != "ok":
        # the builder already spent its budget on this: do not re-run the engine unbidden
        return None, f"theorem-base ({entry.status}: {entry.reason})"
    return entry.result(), "theorem-base"


def symbolic_identifiability(model: ContactModel, *, seed: int = 0, use_base: bool = True,
                             base=None) -> tuple[IdentifiabilityResult | None, str]:
    """The symbolic identifiability of ``model`` and where it came from.

    ``(result, "theorem-base")`` when the base holds the same model (content
    hash) at the base's seed; ``(None, "theorem-base (inconclusive: ...)")``
    when the base records that the engine ran out of budget or failed on it;
    otherwise the engine's ``(result, "engine")`` (``(None, "engine (failed:
    ...)")`` if it raises a computation error).

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> result, source = symbolic_identifiability(m, use_base=False)
    >>> result.solutions, source
    (2, 'engine')
    """
    tb = (base or _open_base()) if use_base else None
    stored = _stored(tb, seed, [model], model.name)
    if stored is not None:
        return stored
    from cas_plugin.engine.identifiability import identifiability

    try:
        return identifiability(model, seed=seed), "engine"
    except ComputationError as exc:
        return None, f"engine (failed: {exc})"


def symbolic_distinguishability(model_a: ContactModel, model_b: ContactModel, *, given=None,
                                seed: int = 0, use_base: bool = True, base=None
                                ) -> tuple[DistinguishabilityResult | None, str]:
    """The symbolic distinguishability of a pair and where it came from (as above).

    A pair stored in the base as ``(b, a)`` is returned as stored: check ``model_a``.
    """
    tb = (base or _open_base()) if use_base else None
    stored = _stored(tb, seed, [model_a, model_b], model_a.name, model_b.name, given or None)
    if stored is not None:
        return stored
    from cas_plugin.engine.distinguishability import distinguishability

    try:
        return distinguishability(model_a, model_b, given=given, seed=seed), "engine"
    except ComputationError as exc:
        return None, f"engine (failed: {exc})"


def _base_seed() -> int:
    try:
        from cas_plugin.base.store import SEED
    except ImportError:
        return 0
    return SEED


# -- identifiability ----------------------------------------------------------------------------

def _symbolic_summary(r: IdentifiabilityResult) -> dict:
    return {"verdict": r.verdict.value, "solutions": r.solutions,
            "real_solutions": r.real_solutions, "dimension": r.dimension,
            "parameters": {k: v.value for k, v in r.parameters.items()},
            "quantities": {k: v["verdict"] for k, v in r.quantities.items()},
            "free_parameters": list(r.free_parameters), "seed": r.seed,
            "p_hat": dict(r.point.get("p_hat", {})),
            "data": None if r.data is None else {
                "verdict": r.data.verdict.value, "solutions": r.data.solutions,
                "real_solutions": r.data.real_solutions, "dimension": r.data.dimension}}


def _symbolic_point(model: ContactModel, r: IdentifiabilityResult):
    """The engine's own p_hat, so that real-solution counts are compared at the same point."""
    p_hat = r.point.get("p_hat") or {}
    if all(p in p_hat for p in model.parameters):
        return {p: Fraction(p_hat[p]) for p in model.parameters}
    return None


def check_identifiability(model: ContactModel, *, seed: int = 0,
                          path_length: int = DEFAULT_PATH_LENGTH, starts: int = DEFAULT_STARTS,
                          symbolic: IdentifiabilityResult | None = None, source: str | None = None,
                          use_base: bool = True) -> IdentifiabilityCheck:
    """Cross-check the identifiability verdict of one model numerically.

    The numeric fit runs at the symbolic result's ``p_hat`` (so the real
    solution counts refer to the same point); a count the multistart may have
    missed is retried once with ``RETRY_FACTOR`` times the starts.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sum", "sensors": ["x"], "parameters": ["a", "b"],
    ...                         "equations": ["(a + b)*x - 1"]})
    >>> c = check_identifiability(m, path_length=6, starts=6, use_base=False)
    >>> c.symbolic["verdict"], c.numeric.coefficient_verdict.value, c.agrees
    ('unidentifiable', 'unidentifiable', True)
    """
    if symbolic is None and source is None:
        symbolic, source = symbolic_identifiability(model, seed=seed, use_base=use_base)
    if symbolic is None:
        return _numeric_only_identifiability(model, source, seed, path_length, starts)
    notes = []
    try:
        point = _path_point(model, _symbolic_point(model, symbolic), seed, notes)
        numeric = identifiability_evidence(model, p_hat=point, seed=seed,
                                           path_length=path_length, starts=starts)
        findings = _identifiability_findings(model.name, symbolic, numeric)
        if any(f.kind == DISAGREEMENT and f.numbers.get("retry") for f in findings):
            more = starts * RETRY_FACTOR
            notes.append(f"retried with {more} starts after: "
                         + "; ".join(f.line() for f in findings if f.numbers.get("retry")))
            numeric = identifiability_evidence(model, p_hat=point, seed=seed,
                                               path_length=path_length, starts=more)
            findings = _identifiability_findings(model.name, symbolic, numeric)
    except ComputationError as exc:
        numeric, findings = None, [_unverified(model.name, symbolic.verdict.value, exc)]
    return IdentifiabilityCheck(
        model=model.name, source=source or "given", symbolic=_symbolic_summary(symbolic),
        numeric=numeric, agrees=_agrees(numeric, findings), findings=findings, notes=notes)


def _numeric_only_identifiability(model, source, seed, path_length, starts):
    """No symbolic verdict (budget or failure): the numeric evidence alone, flagged unverified."""
    finding = Finding(model.name, "symbolic verdict", UNVERIFIED, "unavailable", "see numeric",
                      f"no symbolic verdict to compare with: {source}")
    try:
        numeric = identifiability_evidence(model, seed=seed, path_length=path_length,
                                           starts=starts)
        findings = [finding]
    except ComputationError as exc:
        numeric, findings = None, [finding, _unverified(model.name, "unavailable", exc)]
    return IdentifiabilityCheck(model=model.name, source=source,
                                symbolic={"verdict": "unavailable", "reason": source},
                                numeric=numeric, agrees=None, findings=findings)


def _agrees(numeric, findings) -> bool | None:
    return None if numeric is None else not any(f.kind == DISAGREEMENT for f in findings)


def _unverified(subject, verdict, exc) -> Finding:
    detail = f" ({exc.detail})" if getattr(exc, "detail", None) else ""
    return Finding(subject, "numeric evidence", UNVERIFIED, verdict, "none",
                   f"{exc}{detail}")


def _path_point(model: ContactModel, point, seed: int, notes: list) -> dict:
    """``point`` if a regular real sensor path exists there, else a random point that has one.

    The engine's p_hat is rational and generic over the complex numbers, but its *real*
    contact manifold can be empty (e.g. ``sin(u) = b - a cos(t)`` with large ``a, b``).
    """
    from cas_plugin.numeric.simulation import sample_parameters, simulate_path

    candidates = [("the symbolic p_hat", point)] if point is not None else []
    candidates += [(f"a random point (seed {seed + k})", None) for k in range(3)]
    last = None
    for k, (label, values) in enumerate(candidates):
        values = values if values is not None else sample_parameters(model, seed + k)
        try:
            simulate_path(model, {p: float(v) for p, v in values.items()}, 3, seed=seed)
        except ComputationError as exc:
            last = exc
            continue
        if k:
            notes.append(f"no regular real sensor path at {candidates[0][0]}; used {label}, so "
                         "real solution counts refer to a different point than the symbolic "
                         "result's")
        return values
    raise last


def _identifiability_findings(name, sym: IdentifiabilityResult,
                              num: NumericIdentifiability) -> list[Finding]:
    out = []
    coef, data = num.coefficients, num.data

    def add(aspect, kind, sym_text, num_text, why, **numbers):
        out.append(Finding(name, aspect, kind, str(sym_text), str(num_text), why, numbers))

    if sym.dimension != coef.dimension:
        add("dimension", DISAGREEMENT, sym.dimension, coef.dimension,
            "the dimension of the solution set differs (numeric: parameters minus the rank of "
            "the Jacobian of F at random sensor points stacked with H)",
            rank=coef.rank, n=num.n_parameters, singular_values=coef.singular_values)
    complex_only = False
    if sym.dimension == 0 and coef.dimension == 0:
        real = sym.real_solutions if sym.real_solutions is not None else sym.solutions
        complex_only = sym.solutions is not None and real is not None and sym.solutions > real
        if real is not None and coef.clusters != real:
            fewer = coef.clusters < real
            add("solutions", DISAGREEMENT, f"{real} real solution(s)",
                f"{coef.clusters} cluster(s)",
                "the multistart found fewer real solutions than the engine counts" if fewer
                else "the fits found more solutions than the engine counts",
                converged=num.converged, starts=num.starts, retry=fewer)
        if complex_only:
            add("solutions", REAL, f"{sym.solutions} complex solution(s)",
                f"{coef.clusters} real cluster(s)",
                f"{sym.solutions - real} solution(s) are complex: a fit to real data cannot "
                "find them, so global vs local is compared over the reals only")
    for kind_name, sym_map, num_map in (
            ("parameter", {k: v.value for k, v in sym.parameters.items()},
             {k: v.value for k, v in coef.parameters.items()}),
            ("quantity", {k: v["verdict"] for k, v in sym.quantities.items()},
             {k: v.value for k, v in coef.quantities.items()})):
        for key, s in sym_map.items():
            n = num_map.get(key)
            if n is None or n == s:
                continue
            if complex_only and {s, n} == {Identifiability.LOCALLY.value,
                                           Identifiability.GLOBALLY.value}:
                add(f"{kind_name} {key}", REAL, s, n, "other values are complex")
            else:
                add(f"{kind_name} {key}", DISAGREEMENT, s, n,
                    f"the {kind_name}'s verdict differs", retry=(
                        s == Identifiability.LOCALLY.value and n == Identifiability.GLOBALLY.value))
    level = sym.data
    if level is not None and level.dimension is not None:
        out += _data_level_findings(name, level, data, complex_only)
    elif data.verdict != coef.verdict or data.clusters != coef.clusters or \
            data.dimension != coef.dimension:
        add("zero set vs coefficients", LIMIT, sym.verdict.value,
            f"{data.verdict.value} from sensor data", _limit_reason(num),
            data_clusters=data.clusters, data_dimension=data.dimension,
            coefficient_clusters=coef.clusters, coefficient_dimension=coef.dimension,
            twins=num.twins[:5], excess=num.excess)
    base = num.baseline
    rule = base["rule_verdict"]
    # the rule judges what data tell: compare it with the data level when there is one
    judged = sym.data.verdict if sym.data is not None and sym.data.dimension is not None \
        else sym.verdict
    sym_ok = judged is not Identifiability.UNIDENTIFIABLE
    if (rule == Identifiability.LOCALLY.value) != sym_ok:
        add("ref. [5] rule", BASELINE, judged.value,
            f"{rule} (condition number {_fmt_cond(base['condition_number'])})",
            "the local condition-number rule misjudges this model (it depends on units and "
            "scaling, and cannot see other solutions)",
            condition_number=base["condition_number"],
            scaled_condition_number=base["scaled_condition_number"])
    return out


def _data_level_findings(name, level, data, complex_only) -> list[Finding]:
    """The symbolic data-level verdict (Definition 2) against the numeric zero-set fits."""
    out = []

    def add(aspect, kind, sym_text, num_text, why, **numbers):
        out.append(Finding(name, aspect, kind, str(sym_text), str(num_text), why, numbers))

    if level.dimension != data.dimension:
        add("data-level dimension", DISAGREEMENT, level.dimension, data.dimension,
            "the dimension of the parameters fitting sensor data differs (numeric: parameters "
            "minus the rank of the Jacobian of F at the path points stacked with H)",
            rank=data.rank, singular_values=data.singular_values)
        return out
    if level.dimension == 0:
        real = level.real_solutions if level.real_solutions is not None else level.solutions
        if real is not None and data.clusters != real:
            fewer = data.clusters < real
            add("data-level solutions", DISAGREEMENT, f"{real} real solution(s)",
                f"{data.clusters} cluster(s)",
                "the multistart found fewer real data-level solutions than the engine counts"
                if fewer else "the fits found more data-level solutions than the engine counts "
                "(degenerate fits, whose contact manifold loses rank at the path, are excluded "
                "symbolically)", retry=fewer)
        if level.solutions is not None and real is not None and level.solutions > real:
            add("data-level solutions", REAL, f"{level.solutions} complex solution(s)",
                f"{data.clusters} real cluster(s)",
                f"{level.solutions - real} data-level solution(s) are complex: a fit to real "
                "data cannot find them")
    complex_level = level.solutions is not None and level.real_solutions is not None and \
        level.solutions > level.real_solutions
    for key, s in ((k, v.value) for k, v in level.parameters.items()):
        n = data.parameters.get(key)
        n = None if n is None else n.value
        if n is None or n == s:
            continue
        if (complex_only or complex_level) and {s, n} == {Identifiability.LOCALLY.value,
                                                        Identifiability.GLOBALLY.value}:
            add(f"data-level parameter {key}", REAL, s, n, "other values are complex")
        else:
            add(f"data-level parameter {key}", DISAGREEMENT, s, n,
                "the parameter's data-level verdict differs", retry=(
                    s == Identifiability.LOCALLY.value and n == Identifiability.GLOBALLY.value))
    return out


def _limit_reason(num: NumericIdentifiability) -> str:
    """Why sensor data see more solutions than the coefficient test, in words."""
    parts = []
    scaled = [t for t in num.twins if t["kind"] in ("scaled", "permuted")]
    other = [t for t in num.twins if t["kind"] not in ("scaled", "permuted")]
    if scaled:
        shown = "; ".join(f"{t['kind']} by {t['matrix']} at "
                          + ", ".join(f"{k}={v:.4g}" for k, v in t["solution"].items())
                          for t in scaled[:2])
        parts.append(f"{len(scaled)} other solution(s) give a residual M F(p_hat, s) with a "
                     "constant matrix M (a multiple of F for one equation, a combination of the "
                     f"equations of a multiple contact) ({shown}): same zero set, so an "
                     "estimator cannot tell them from p_hat, but different Taylor "
                     "coefficients, so Definition 4 does not count them")
    ex = num.excess
    if ex.get("rescaling"):
        parts.append("one direction of the data-level continuum multiplies F by a constant: the "
                     "constraints H do not fix the scale of F, which the coefficient test does")
    if ex.get("unexcited") or other:
        parts.append(f"{ex.get('unexcited', 0)} direction(s) and {len(other)} solution(s) fit the "
                     "path with a residual that differs from F(p_hat, s) off the contact "
                     "manifold: paths on the manifold do not excite them, while the Taylor "
                     "coefficients also differentiate across the manifold")
    return "; ".join(parts) or "the data-level and coefficient-level solution sets differ"


def _fmt_cond(c) -> str:
    return "inf" if c is None else f"{c:.3g}"


# -- distinguishability -------------------------------------------------------------------------

_EXPECT = {DirectionVerdict.CONTRADICTION: "cannot_fit", DirectionVerdict.WITNESS: "fits",
           DirectionVerdict.CONSISTENT: "fits"}


def _pair_summary(r: DistinguishabilityResult) -> dict:
    return {"verdict": r.verdict.value, "uniform_verdict": r.uniform_verdict.value,
            "directions": {d: v["generic"].verdict.value for d, v in r.directions.items()},
            "witness": r.witness, "order": r.order, "seed": r.seed, "given": dict(r.given),
            "data": None if r.data is None else {
                "verdict": r.data.verdict.value,
                "directions": {d: v.verdict.value for d, v in r.data.directions.items()}}}


def check_distinguishability(model_a: ContactModel, model_b: ContactModel, *, given=None,
                             seed: int = 0, path_length: int = DEFAULT_PATH_LENGTH,
                             starts: int = DEFAULT_STARTS,
                             symbolic: DistinguishabilityResult | None = None,
                             source: str | None = None, use_base: bool = True
                             ) -> DistinguishabilityCheck:
    """Cross-check the distinguishability verdict of a pair numerically.

    The check follows the symbolic result's orientation (the theorem base may
    store the pair as ``(b, a)``).  A proved witness ``q = phi(p)`` is also
    evaluated: its residual must be the same function as the source's.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> a = model_from_mapping({"name": "a", "sensors": ["x"], "parameters": ["p"],
    ...                         "equations": ["x - p"]})
    >>> b = model_from_mapping({"name": "b", "sensors": ["x"], "parameters": ["q"],
    ...                         "equations": ["x**2 - q"]})
    >>> c = check_distinguishability(a, b, path_length=6, starts=6, use_base=False)
    >>> c.symbolic["verdict"], c.numeric.coefficient_verdict.value, c.agrees
    ('distinguishable', 'distinguishable', True)
    """
    from cas_plugin.engine.distinguishability import parse_given

    if symbolic is None and source is None:
        symbolic, source = symbolic_distinguishability(model_a, model_b, given=given, seed=seed,
                                                       use_base=use_base)
    if symbolic is None:
        return _numeric_only_pair(model_a, model_b, given, source, seed, path_length, starts)
    if symbolic.model_a == model_b.name and symbolic.model_b == model_a.name \
            and model_a.name != model_b.name:
        model_a, model_b = model_b, model_a
    given_map = dict(symbolic.given) if symbolic.given else parse_given(given, model_a, model_b)
    notes = []
    try:
        numeric = fit_evidence(model_a, model_b, given=given_map, seed=seed,
                               path_length=path_length, starts=starts)
        witness = _witness_check(model_a, model_b, symbolic, numeric)
        findings = _pair_findings(symbolic, numeric, witness)
        findings += _stale_witness(symbolic, model_a, model_b, source)
        # a stale symbolic result explains a misfit; more starts would not
        if any(f.kind == DISAGREEMENT and f.numbers.get("retry") for f in findings) \
                and not any(f.kind == STALE for f in findings):
            more = starts * RETRY_FACTOR
            notes.append(f"retried with {more} real and complex starts after: "
                         + "; ".join(f.line() for f in findings if f.numbers.get("retry")))
            numeric = fit_evidence(model_a, model_b, given=given_map, seed=seed,
                                   path_length=path_length, starts=more, complex_starts=more)
            witness = _witness_check(model_a, model_b, symbolic, numeric)
            findings = _pair_findings(symbolic, numeric, witness)
            findings += _stale_witness(symbolic, model_a, model_b, source)
    except ComputationError as exc:
        numeric, witness = None, None
        findings = [_unverified(f"{model_a.name} vs {model_b.name}", symbolic.verdict.value, exc)]
    return DistinguishabilityCheck(
        model_a=model_a.name, model_b=model_b.name, given=given_map, source=source or "given",
        symbolic=_pair_summary(symbolic), numeric=numeric, witness_check=witness,
        agrees=_agrees(numeric, findings), findings=findings, notes=notes)


def _numeric_only_pair(model_a, model_b, given, source, seed, path_length, starts):
    from cas_plugin.engine.distinguishability import parse_given

    subject = f"{model_a.name} vs {model_b.name}"
    finding = Finding(subject, "symbolic verdict", UNVERIFIED, "unavailable", "see numeric",
                      f"no symbolic verdict to compare with: {source}")
    given_map = parse_given(given, model_a, model_b)
    try:
        numeric = fit_evidence(model_a, model_b, given=given_map, seed=seed,
                               path_length=path_length, starts=starts)
        findings = [finding]
    except ComputationError as exc:
        numeric, findings = None, [finding, _unverified(subject, "unavailable", exc)]
    return DistinguishabilityCheck(model_a=model_a.name, model_b=model_b.name, given=given_map,
                                   source=source, symbolic={"verdict": "unavailable",
                                                            "reason": source},
                                   numeric=numeric, witness_check=None, agrees=None,
                                   findings=findings)


def _pair_findings(sym: DistinguishabilityResult, num: NumericDistinguishability,
                   witness: dict | None) -> list[Finding]:
    subject = f"{num.model_a} vs {num.model_b}" + (
        " given " + ",".join(f"{k}={v}" for k, v in num.given.items()) if num.given else "")
    out = []
    for d, nd in num.directions.items():
        sv = sym.directions[d]["generic"].verdict
        expected = _EXPECT.get(sv)
        got = nd.coefficient_verdict
        numbers = {"distance": nd.distance, "validation_distance": nd.validation_distance,
                   "residual": nd.residual, "converged": nd.converged,
                   "relation": nd.relation}
        if expected is None:
            out.append(Finding(subject, f"direction {d}", "open", sv.value, got,
                               "the symbolic test reached its maximum order without a verdict; "
                               "the numeric result is a hint only", numbers))
        elif got != expected and expected == "fits" and (nd.complex_fit or {}).get("found") \
                and nd.complex_fit["max_imaginary"] > 1e-6:
            out.append(Finding(subject, f"direction {d}", REAL, sv.value, got,
                               "no real parameters fit, complex ones do (max |Im| "
                               f"{nd.complex_fit['max_imaginary']:.3g}): the coefficient test "
                               "admits complex solutions, sensor data cannot",
                               {**numbers, "complex_fit": nd.complex_fit}))
        elif got != expected:
            why = ("a same-function fit exists although the coefficients contradict: check the "
                   "certificate" if got == "fits" else
                   "no fit found although the coefficients admit one (complex solution, or the "
                   "multistart missed it)" if expected == "fits" else
                   f"the numeric fit is {got}")
            out.append(Finding(subject, f"direction {d}", DISAGREEMENT, sv.value, got, why,
                               {**numbers, "retry": expected == "fits"}))
        if nd.verdict == "degenerate":
            out.append(Finding(
                subject, f"direction {d} degenerate", LIMIT, sv.value, "degenerate fit",
                f"some parameters of {nd.target} make its equation vanish identically in the "
                "sensors (e.g. parallel edges: no contact normal), so they 'fit' every path "
                "trivially; they are not a contact: the coefficient test rejects them, and so "
                "does the data-level test (its fitted contact must keep the rank of its "
                "manifold at the path)", numbers))
        level = sym.data.directions.get(d) if sym.data is not None else None
        if level is not None and level.verdict is not DirectionVerdict.OPEN:
            want = "cannot_fit" if level.verdict is DirectionVerdict.CONTRADICTION else "fits"
            got_data = nd.verdict if nd.verdict != "degenerate" else "cannot_fit"
            complex_only = want == "fits" and got_data == "cannot_fit" and \
                (nd.complex_fit or {}).get("found") and nd.complex_fit["max_imaginary"] > 1e-6
            if complex_only:
                out.append(Finding(
                    subject, f"data-level direction {d}", REAL, level.verdict.value, nd.verdict,
                    "no real parameters fit the data, complex ones do (max |Im| "
                    f"{nd.complex_fit['max_imaginary']:.3g}): the data-level test admits complex "
                    "solutions, a real estimator cannot", {**numbers,
                                                            "complex_fit": nd.complex_fit}))
            elif got_data != want:
                out.append(Finding(
                    subject, f"data-level direction {d}", DISAGREEMENT, level.verdict.value,
                    nd.verdict, "the symbolic data-level test and the numeric fits to sensor "
                    "data disagree on whether the target explains the source's paths",
                    {**numbers, "retry": want == "fits"}))
            continue
        if nd.verdict == "fits" and not nd.coefficient_fit:
            rel = nd.relation or {}
            how = ("a residual that is a constant multiple of the source's (matrix "
                   f"{rel.get('matrix')}): the zero sets coincide" if rel.get("kind") in
                   ("scaled", "permuted") else
                   "a residual that vanishes on the source's path but is no constant multiple "
                   "of the source's: the target's zero set contains the path")
            out.append(Finding(
                subject, f"direction {d} zero set", LIMIT, sv.value,
                f"fits sensor data ({rel.get('kind')} residual)",
                f"{nd.target} fits every point of {nd.source}'s path (and a fresh one), but only "
                f"with {how}; the Taylor coefficients differ, so Definition 3 separates what "
                "sensor data in this direction cannot", numbers))
    if sym.verdict is Distinguishability.INCONCLUSIVE:
        out.append(Finding(subject, "verdict", "open", sym.verdict.value,
                           num.coefficient_verdict.value,
                           "symbolically inconclusive; the numeric verdict is a hint only"))
    for d, w in (witness or {}).items():
        if w.get("kind") not in ("identical", "permuted"):
            out.append(Finding(subject, f"witness {d}", DISAGREEMENT, str(w.get("map")),
                               str(w.get("kind")),
                               "the proved witness does not give the same residual function "
                               "numerically", {"mismatch": w.get("mismatch")}))
    return out


def _stale_witness(sym: DistinguishabilityResult, model_a, model_b, source) -> list[Finding]:
    """A witness that assigns a known parameter of its target: the current engine holds known
    parameters at constants and never searches a witness then, so the result is older."""
    out = []
    targets = {"a_to_b": model_b, "b_to_a": model_a}
    tied = set(sym.given.values()) | set(sym.given.keys())
    for d, strengths in sym.directions.items():
        res = strengths["generic"]
        bad = sorted(set(res.witness or {}) & (set(targets[d].known) - tied))
        if res.verdict is DirectionVerdict.WITNESS and bad:
            out.append(Finding(
                f"{sym.model_a} vs {sym.model_b}", f"symbolic direction {d}", STALE,
                res.verdict.value, "n/a",
                f"the {source} result's witness assigns {', '.join(bad)}, which "
                f"{targets[d].name} declares known (constants): the current engine never does "
                "this, so the stored result predates its known-parameter rule; rebuild the "
                "theorem base with a new ENGINE_VERSION", {"witness": res.witness}))
    return out


def _witness_check(model_a, model_b, sym: DistinguishabilityResult,
                   num: NumericDistinguishability) -> dict | None:
    """Evaluate each proved witness ``target = phi(source)`` at the numeric source point."""
    out = {}
    models = {"a_to_b": (model_a, model_b), "b_to_a": (model_b, model_a)}
    from cas_plugin.engine.distinguishability import common_sensors

    sensors, angles = common_sensors(model_a, model_b)
    for d, strengths in sym.directions.items():
        res = strengths["generic"]
        if not (res.witness and res.witness_proved):
            continue
        src, dst = models[d]
        values = num.directions[d].source_parameters
        try:
            # parameters the witness does not map (held constants) keep the fit's values
            q = {**num.directions[d].fitted,
                 **{t: _witness_value(expr, values) for t, expr in res.witness.items()}}
        except ValueError as exc:
            out[d] = {"map": res.witness, "kind": "unparsed", "mismatch": None, "error": str(exc)}
            continue
        cs = compile_model(src, sensors, angles, free=src.parameters)
        cd = compile_model(dst, sensors, angles, free=dst.parameters)
        S = _off_manifold(cs, np.random.default_rng([num.seed, 17]))
        rel = relation(cs.f(cs.vector(values), S), cd.f(cd.vector(q), S))
        out[d] = {"map": res.witness, "kind": rel["kind"], "mismatch": rel["mismatch"]}
    return out or None


def _witness_value(expr: str, values) -> float:
    """Value of a witness entry: ``name``, ``-name`` or an integer (the engine's signed maps)."""
    text = str(expr).strip()
    sign = -1.0 if text.startswith("-") else 1.0
    body = text.lstrip("+-").strip()
    if body in values:
        return sign * float(values[body])
    try:
        return sign * float(Fraction(body))
    except ValueError:
        raise ValueError(f"witness entry {expr!r} is not +-parameter or a number") from None


# -- runs over the library ----------------------------------------------------------------------

def library_targets(names: Sequence[str] = (), *, all_models: bool = False, pairs: bool = True,
                    given: str | None = None):
    """Models and pairs to check: ``(models, [(a, b, given), ...])``.

    ``names`` are model names (``paper-A``), file stems (``A``), given-condition
    names (``paper-ex4-known-angle``) or paths to model / given-condition files.
    With ``all_models`` every model of the library (paper + catalogue) and every
    given condition is included.  Pairs (unless ``pairs`` is false): every two
    models on the same sensor set (the theorem base's rule), the given conditions
    and, for exactly two models, the pair under ``given``.  A named given
    condition is checked as a pair even with ``pairs`` false.

    Examples
    --------
    >>> models, pairs = library_targets(["A", "paper-B"])
    >>> [m.name for m in models], [(a.name, b.name, g) for a, b, g in pairs]
    (['paper-A', 'paper-B'], [('paper-A', 'paper-B', None)])
    """
    from cas_plugin.base.builder import discover

    catalogue = discover()
    records = {m.name: m for m in catalogue.models}
    stems = {}
    for m in catalogue.models:
        stems.setdefault(Path(m.path).stem, m.name)
    conditions = {c.name: (c.model_a, c.model_b, c.given) for c in catalogue.conditions}
    loaded: dict[str, ContactModel] = {}

    def model(name):
        if name not in loaded:
            loaded[name] = load_model(_resolve(records[name].path))
        return loaded[name]

    chosen, wanted = [], []
    if all_models:
        chosen = [model(n) for n in records]
        wanted = list(conditions.values()) if pairs else []
    for n in names:
        if _looks_like_path(n):
            kind, item = _load_path(n, records, model)
            (chosen if kind == "model" else wanted).append(item)
        elif n in records or n in stems:
            chosen.append(model(records[n].name if n in records else stems[n]))
        elif n in conditions:
            wanted.append(conditions[n])
        else:
            shown = ", ".join(sorted(records)[:15])
            raise ModelError("unknown model name", field="NAME", value=n,
                             hint=f"use a model name, file stem or path (models: {shown} ...)")
    pair_list = []
    for a_name, b_name, g in wanted:
        for side in (a_name, b_name):
            if side not in records and side not in {m.name for m in chosen}:
                raise ModelError("the given condition names an unknown model", field="models",
                                 value=side)
        by_name = {m.name: m for m in chosen}
        a, b = (by_name.get(x) or model(x) for x in (a_name, b_name))
        pair_list.append((a, b, g))
    unique = list({m.name: m for m in chosen}.values())
    plain = []
    if pairs:
        for a, b in combinations(unique, 2):
            if set(a.sensors) == set(b.sensors) and set(a.angles) == set(b.angles):
                plain.append((a, b, given if len(unique) == 2 else None))
    if not unique and not pair_list:
        raise ModelError("nothing to check", field="NAME",
                         hint="name models (e.g. paper-A or library/paper/A.yaml) or use --all")
    return unique, plain + pair_list


def _load_path(name, records, model):
    """A model or a given condition ``(a, b, given)`` from a file given on the command line."""
    import yaml

    path = Path(name)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModelError(f"cannot read the file: {exc.strerror}", path=path) from None
    except yaml.YAMLError:
        raise ModelError("invalid YAML", path=path, hint="check indentation and quoting") from None
    if isinstance(data, dict) and "equations" in data:
        hit = next((n for n, r in records.items() if _resolve(r.path) == path.resolve()), None)
        return "model", (model(hit) if hit else load_model(path))
    if isinstance(data, dict) and "models" in data and "given" in data:
        pair, given = data["models"], data["given"]
        if not (isinstance(pair, list) and len(pair) == 2 and all(p in records for p in pair)):
            raise ModelError("must list two model names of the library", path=path,
                             field="models", value=pair, hint=f"models: {', '.join(records)}")
        if not isinstance(given, dict) or not given:
            raise ModelError("must map parameters of the first model to the second", path=path,
                             field="given", value=given, hint="e.g. given: {p3: q3}")
        return "condition", (pair[0], pair[1], ",".join(f"{k}={v}" for k, v in given.items()))
    raise ModelError("neither a model file (no 'equations') nor a given condition", path=path)


def _looks_like_path(name: str) -> bool:
    return name.endswith((".yaml", ".yml")) or "/" in name or "\\" in name


def _resolve(path) -> Path:
    p = Path(path)
    if not p.is_absolute():
        p = ROOT / p
    return p.resolve()


def crosscheck(models: Iterable[ContactModel] = (), pairs: Iterable = (), *, seed: int = 0,
               path_length: int = DEFAULT_PATH_LENGTH, starts: int = DEFAULT_STARTS,
               use_base: bool = True, base_path=None, progress=None) -> CrosscheckReport:
    """Check every model's identifiability and every pair's distinguishability.

    Parameters
    ----------
    models : iterable of ContactModel
    pairs : iterable of (ContactModel, ContactModel, given or None)
    seed, path_length, starts : int
    use_base : bool
        Take symbolic verdicts from the theorem base when it has them.
    base_path : path, optional
        That theorem-base file instead of the shipped + user base.
    progress : callable, optional
        Called with a short text before each check.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sum", "sensors": ["x", "y"], "parameters": ["a", "b"],
    ...                         "equations": ["(a + b)*x + y - 1"]})
    >>> r = crosscheck([m], path_length=6, starts=4, use_base=False)
    >>> r.identifiability[0].numeric.coefficient_verdict.value, r.disagreements
    ('unidentifiable', 0)
    """
    start = time.perf_counter()
    tb = _open_base(base_path) if use_base else None
    idents, dists = [], []
    for m in models:
        if progress:
            progress(f"identifiability {m.name}")
        sym, src = symbolic_identifiability(m, seed=seed, use_base=tb is not None, base=tb)
        idents.append(check_identifiability(m, seed=seed, path_length=path_length,
                                            starts=starts, symbolic=sym, source=src))
    for a, b, given in pairs:
        if progress:
            progress(f"distinguishability {a.name} vs {b.name}" + (f" given {given}" if given
                                                                   else ""))
        sym, src = symbolic_distinguishability(a, b, given=given, seed=seed,
                                               use_base=tb is not None, base=tb)
        dists.append(check_distinguishability(a, b, given=given, seed=seed,
                                              path_length=path_length, starts=starts,
                                              symbolic=sym, source=src))
    kinds = [f.kind for c in idents + dists for f in c.findings]
    return CrosscheckReport(seed=seed, path_length=path_length, starts=starts,
                            identifiability=idents, distinguishability=dists,
                            disagreements=kinds.count(DISAGREEMENT),
                            unverified=kinds.count(UNVERIFIED), stale=kinds.count(STALE),
                            seconds=round(time.perf_counter() - start, 3))


# -- the reports' evidence appendix ------------------------------------------------------------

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
                   f"{_fmt_cond(b['condition_number'])} -> rule says {b['rule_verdict']}")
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
        subject = _subject(check)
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


def _subject(check) -> str:
    if isinstance(check, IdentifiabilityCheck):
        return check.model
    return f"{check.model_a} vs {check.model_b}" + (
        " given " + ",".join(f"{k}={v}" for k, v in check.given.items()) if check.given else "")


def _unverified_dict(check) -> dict:
    kind = "identifiability" if isinstance(check, IdentifiabilityCheck) else "distinguishability"
    reason = "; ".join(f.explanation for f in check.findings if f.kind == UNVERIFIED)
    return {"kind": kind, "subject": _subject(check), "source": check.source,
            "symbolic": dict(check.symbolic), "numeric": None, "agrees": check.agrees,
            "findings": [f.to_dict() for f in check.findings], "settings": None,
            "summary": f"{_subject(check)}: symbolic {check.symbolic['verdict']} "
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
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> e = numeric_evidence(m, path_length=5, starts=8, use_base=False)
    >>> e["kind"], e["numeric"]["clusters"], e["agrees"]
    ('identifiability', 2, True)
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
