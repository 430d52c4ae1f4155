"""Findings: every difference between the numeric evidence and a symbolic verdict, explained.

Each difference becomes a :class:`Finding` of one kind:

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

A finding whose ``numbers`` hold ``retry: True`` is one that more starts may
remove (:mod:`cas_plugin.numeric.crosscheck` retries once).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from cas_plugin.engine.results import (DirectionVerdict, Distinguishability, DistinguishabilityResult,
                                       Identifiability, IdentifiabilityResult, Record)
from cas_plugin.numeric.compiled import compile_model
from cas_plugin.numeric.distinguishability import NumericDistinguishability
from cas_plugin.numeric.fitting import relation
from cas_plugin.numeric.identifiability import NumericIdentifiability
from cas_plugin.numeric.records import pair_subject
from cas_plugin.numeric.simulation import off_manifold_points

__all__ = [
    "BASELINE",
    "DISAGREEMENT",
    "Finding",
    "LIMIT",
    "REAL",
    "STALE",
    "UNVERIFIED",
    "format_condition",
    "identifiability_findings",
    "pair_findings",
    "stale_witness",
    "unverified",
    "witness_check",
]

DISAGREEMENT, LIMIT, REAL, BASELINE = "disagreement", "limit", "real-vs-complex", "baseline"
UNVERIFIED = "unverified"  # no numeric evidence could be produced (the reason is given)
STALE = "stale"  # the stored symbolic result contradicts the current engine's rules


@dataclass(frozen=True)
class Finding(Record):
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



def format_condition(c) -> str:
    """A condition number for text: ``inf`` for None (numerically singular), else 3 digits."""
    return "inf" if c is None else f"{c:.3g}"


def unverified(subject, verdict, exc) -> Finding:
    """The ``unverified`` finding for a computation error ``exc`` that left no numeric evidence."""
    detail = f" ({exc.detail})" if getattr(exc, "detail", None) else ""
    return Finding(subject, "numeric evidence", UNVERIFIED, verdict, "none",
                   f"{exc}{detail}")



def _adder(name: str, out: list):
    """``add(aspect, kind, symbolic, numeric, why, **numbers)``: append a finding on ``name`` to ``out``."""

    def add(aspect, kind, sym_text, num_text, why, **numbers):
        out.append(Finding(name, aspect, kind, str(sym_text), str(num_text), why, numbers))

    return add


def identifiability_findings(name, sym: IdentifiabilityResult,
                             num: NumericIdentifiability) -> list[Finding]:
    """The findings of one model: numeric identifiability evidence against the symbolic result."""
    out = []
    coef, data = num.coefficients, num.data
    add = _adder(name, out)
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
            f"{rule} (condition number {format_condition(base['condition_number'])})",
            "the local condition-number rule misjudges this model (it depends on units and "
            "scaling, and cannot see other solutions)",
            condition_number=base["condition_number"],
            scaled_condition_number=base["scaled_condition_number"])
    return out


def _data_level_findings(name, level, data, complex_only) -> list[Finding]:
    """The symbolic data-level verdict (Definition 2) against the numeric zero-set fits."""
    out = []
    add = _adder(name, out)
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


# -- distinguishability -------------------------------------------------------------------------

_EXPECT = {DirectionVerdict.CONTRADICTION: "cannot_fit", DirectionVerdict.WITNESS: "fits",
           DirectionVerdict.CONSISTENT: "fits"}


def pair_findings(sym: DistinguishabilityResult, num: NumericDistinguishability,
                  witness: dict | None) -> list[Finding]:
    """The findings of one pair: each direction's numeric fit against the symbolic verdict.

    ``witness`` is the result of :func:`witness_check`.
    """
    subject = num.subject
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


def stale_witness(sym: DistinguishabilityResult, model_a, model_b, source) -> list[Finding]:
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
                pair_subject(sym.model_a, sym.model_b), f"symbolic direction {d}", STALE,
                res.verdict.value, "n/a",
                f"the {source} result's witness assigns {', '.join(bad)}, which "
                f"{targets[d].name} declares known (constants): the current engine never does "
                "this, so the stored result predates its known-parameter rule; rebuild the "
                "theorem base with a new ENGINE_VERSION", {"witness": res.witness}))
    return out


def witness_check(model_a, model_b, sym: DistinguishabilityResult,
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
        S = off_manifold_points(cs, np.random.default_rng([num.seed, 17]))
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

