"""Compare the numeric evidence with the symbolic verdicts, model by model and pair by pair.

The symbolic verdicts come from the theorem base when it holds the same
mathematics (content hash), otherwise from the engine; each check says which
(:mod:`cas_plugin.numeric.symbolic`).  Numeric fits see *zero sets* (what
sensor data can tell), while the paper's coefficient test compares *functions*:
``F`` and ``-F`` share their zero set but not their Taylor coefficients.  The
numeric side reports both levels: the function level is compared with the
coefficient verdict, the zero-set level with the engine's data-level verdict
(:mod:`cas_plugin.engine.data_level`), so no difference between the two levels
is left unexplained.  Only a symbolic result without a data level (an older
theorem base) still gets the ``limit`` finding for the levels' difference.
Every difference becomes a :class:`~cas_plugin.numeric.findings.Finding`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Iterable, Optional

from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult, Record
from cas_plugin.errors import ComputationError, ModelError
from cas_plugin.model.contact_model import ContactModel
from cas_plugin.numeric.distinguishability import NumericDistinguishability, fit_evidence
from cas_plugin.numeric.findings import (DISAGREEMENT, STALE, UNVERIFIED, Finding, identifiability_findings,
                                         pair_findings, stale_witness, unverified, witness_check)
from cas_plugin.numeric.fitting import DEFAULT_STARTS
from cas_plugin.numeric.identifiability import NumericIdentifiability, identifiability_evidence
from cas_plugin.numeric.records import ModelPair, RunSettings, pair_subject
from cas_plugin.numeric.simulation import DEFAULT_PATH_LENGTH, sample_parameters, simulate_path
from cas_plugin.numeric.symbolic import open_base, symbolic_distinguishability, symbolic_identifiability

__all__ = [
    "Check",
    "CrosscheckReport",
    "DistinguishabilityCheck",
    "IdentifiabilityCheck",
    "RETRY_FACTOR",
    "check_distinguishability",
    "check_identifiability",
    "crosscheck",
]

RETRY_FACTOR = 4  # a possibly incomplete multistart is repeated once with this many more starts


@dataclass(frozen=True, kw_only=True)
class Check(Record):
    """A symbolic verdict beside its numeric evidence: where the verdict came from, and the findings.

    ``agrees`` is None when one side is missing (see the ``unverified`` findings).
    """

    source: str
    symbolic: dict[str, Any]
    agrees: bool | None
    findings: list[Finding]
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class IdentifiabilityCheck(Check):
    """Symbolic identifiability of one model beside its numeric evidence."""

    model: str
    numeric: Optional[NumericIdentifiability]  # Optional: results._revive reads typing.Union

    @property
    def subject(self) -> str:
        """The model's name, as findings and summaries call it."""
        return self.model


@dataclass(frozen=True)
class DistinguishabilityCheck(ModelPair, Check):
    """Symbolic distinguishability of a pair beside its numeric evidence."""

    numeric: Optional[NumericDistinguishability]
    witness_check: dict[str, Any] | None


@dataclass(frozen=True)
class CrosscheckReport(RunSettings):
    """Every check of one ``crosscheck`` run, with the settings that make it reproducible."""

    identifiability: list[IdentifiabilityCheck]
    distinguishability: list[DistinguishabilityCheck]
    disagreements: int
    unverified: int = 0
    stale: int = 0

    @property
    def findings(self) -> list[Finding]:
        return [f for c in self.identifiability + self.distinguishability for f in c.findings]


def _with_retry(run, starts: int, notes: list, what: str = ""):
    """``run(starts, False)`` -> ``(evidence, findings)``, run once more as ``run(more, True)``.

    The retry, with ``RETRY_FACTOR`` times the starts, happens when a disagreement may
    come from solutions the multistart missed -- unless a stale symbolic result
    explains it (more starts would not).
    """
    evidence, findings = run(starts, False)
    if any(f.kind == DISAGREEMENT and f.numbers.get("retry") for f in findings) \
            and not any(f.kind == STALE for f in findings):
        more = starts * RETRY_FACTOR
        notes.append(f"retried with {more} {what}starts after: "
                     + "; ".join(f.line() for f in findings if f.numbers.get("retry")))
        evidence, findings = run(more, True)
    return evidence, findings


def _numeric_alone(subject: str, source: str, evidence):
    """No symbolic verdict (budget or failure): ``evidence()`` alone, flagged unverified."""
    finding = Finding(subject, "symbolic verdict", UNVERIFIED, "unavailable", "see numeric",
                      f"no symbolic verdict to compare with: {source}")
    try:
        return evidence(), [finding]
    except ComputationError as exc:
        return None, [finding, unverified(subject, "unavailable", exc)]


def _agrees(numeric, findings) -> bool | None:
    return None if numeric is None else not any(f.kind == DISAGREEMENT for f in findings)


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
        numeric, findings = _numeric_alone(model.name, source, lambda: identifiability_evidence(
            model, seed=seed, path_length=path_length, starts=starts))
        return IdentifiabilityCheck(model=model.name, source=source,
                                    symbolic={"verdict": "unavailable", "reason": source},
                                    numeric=numeric, agrees=None, findings=findings)
    notes = []

    def run(count, _retry):
        numeric = identifiability_evidence(model, p_hat=point, seed=seed,
                                           path_length=path_length, starts=count)
        return numeric, identifiability_findings(model.name, symbolic, numeric)

    try:
        point = _path_point(model, _symbolic_point(model, symbolic), seed, notes)
        numeric, findings = _with_retry(run, starts, notes)
    except ComputationError as exc:
        numeric, findings = None, [unverified(model.name, symbolic.verdict.value, exc)]
    return IdentifiabilityCheck(
        model=model.name, source=source or "given", symbolic=_symbolic_summary(symbolic),
        numeric=numeric, agrees=_agrees(numeric, findings), findings=findings, notes=notes)


def _path_point(model: ContactModel, point, seed: int, notes: list) -> dict:
    """``point`` if a regular real sensor path exists there, else a random point that has one.

    The engine's p_hat is rational and generic over the complex numbers, but its *real*
    contact manifold can be empty (e.g. ``sin(u) = b - a cos(t)`` with large ``a, b``).
    """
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




# -- distinguishability -------------------------------------------------------------------------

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
    >>> line, curve = (model_from_mapping({"name": n, "sensors": ["x", "y"], "parameters": [p],
    ...                                    "equations": [e]})
    ...                for n, p, e in (("line", "p", "x + y - p"), ("curve", "q", "x*y - q")))
    >>> c = check_distinguishability(line, curve, path_length=6, starts=6, use_base=False)
    >>> c.symbolic["verdict"], c.numeric.coefficient_verdict.value, c.agrees
    ('distinguishable', 'distinguishable', True)
    """
    from cas_plugin.engine.distinguishability import parse_given

    if symbolic is None and source is None:
        symbolic, source = symbolic_distinguishability(model_a, model_b, given=given, seed=seed,
                                                       use_base=use_base)
    if symbolic is None:
        given_map = parse_given(given, model_a, model_b)
        numeric, findings = _numeric_alone(
            pair_subject(model_a.name, model_b.name), source,
            lambda: fit_evidence(model_a, model_b, given=given_map, seed=seed,
                                 path_length=path_length, starts=starts))
        return DistinguishabilityCheck(model_a=model_a.name, model_b=model_b.name,
                                       given=given_map, source=source,
                                       symbolic={"verdict": "unavailable", "reason": source},
                                       numeric=numeric, witness_check=None, agrees=None,
                                       findings=findings)
    if symbolic.model_a == model_b.name and symbolic.model_b == model_a.name \
            and model_a.name != model_b.name:
        model_a, model_b = model_b, model_a
    given_map = dict(symbolic.given) if symbolic.given else parse_given(given, model_a, model_b)
    notes = []

    def run(count, retry):
        # the retry also searches complex parameters where no real ones fit
        numeric = fit_evidence(model_a, model_b, given=given_map, seed=seed,
                               path_length=path_length, starts=count,
                               complex_starts=count if retry else 0)
        witness = witness_check(model_a, model_b, symbolic, numeric)
        findings = pair_findings(symbolic, numeric, witness)
        return (numeric, witness), findings + stale_witness(symbolic, model_a, model_b, source)

    try:
        (numeric, witness), findings = _with_retry(run, starts, notes, "real and complex ")
    except ComputationError as exc:
        numeric, witness = None, None
        findings = [unverified(pair_subject(model_a.name, model_b.name), symbolic.verdict.value,
                               exc)]
    return DistinguishabilityCheck(
        model_a=model_a.name, model_b=model_b.name, given=given_map, source=source or "given",
        symbolic=_pair_summary(symbolic), numeric=numeric, witness_check=witness,
        agrees=_agrees(numeric, findings), findings=findings, notes=notes)


# -- runs ---------------------------------------------------------------------------------------

def _label(task) -> str:
    """The progress text of one target: ``identifiability M`` or ``distinguishability A vs B``."""
    kind, item = task
    if kind == "identifiability":
        return f"identifiability {item.name}"
    a, b, given = item
    return f"distinguishability {a.name} vs {b.name}" + (f" given {given}" if given else "")


def _check(task, seed, path_length, starts, tb):
    """One target's check; its seeds are ``seed`` itself, whatever ran before or beside it."""
    kind, item = task
    if kind == "identifiability":
        sym, src = symbolic_identifiability(item, seed=seed, use_base=tb is not None, base=tb)
        return check_identifiability(item, seed=seed, path_length=path_length, starts=starts,
                                     symbolic=sym, source=src)
    a, b, given = item
    sym, src = symbolic_distinguishability(a, b, given=given, seed=seed,
                                           use_base=tb is not None, base=tb)
    return check_distinguishability(a, b, given=given, seed=seed, path_length=path_length,
                                    starts=starts, symbolic=sym, source=src)


_WORKER: dict = {}  # in a worker process: its targets, settings and own theorem-base handle


def _worker_init(tasks, settings, use_base, base_path, paths) -> None:
    from cas_plugin.algebra.singular import side_by_side
    from cas_plugin.numeric.simulation import share_paths

    share_paths(paths)
    side_by_side(False)  # the workers fill the cores: one Singular process each
    _WORKER.update(tasks=tasks, settings=settings,
                   base=open_base(base_path) if use_base else None)


def _worker_check(index: int):
    """``("ok", check)`` or ``("error", text, traceback)``: every failure travels back as data."""
    import traceback

    try:
        return "ok", _check(_WORKER["tasks"][index], *_WORKER["settings"], _WORKER["base"])
    except Exception as exc:  # noqa: BLE001 -- reported by the parent with the target named
        return "error", f"{type(exc).__name__}: {exc}", traceback.format_exc()


def _usable_cpus() -> int:
    import os

    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover -- not Linux
        return max(1, os.cpu_count() or 1)


def _run_parallel(tasks, jobs, settings, use_base, base_path, progress) -> list:
    """Every task's check in worker processes, in the order of ``tasks``.

    The workers are forked (the targets are inherited, not pickled; ``spawn`` where there
    is no fork); each opens its own theorem-base handle, and they share their simulated
    sensor paths (a model's path serves every pair it is the source of; see
    :func:`~cas_plugin.numeric.simulation.share_paths`).  A worker that raises, or dies,
    stops the run with a :class:`~cas_plugin.errors.ComputationError` naming the target.
    """
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    methods = mp.get_all_start_methods()
    ctx = mp.get_context("fork" if "fork" in methods else "spawn")
    results: list = [None] * len(tasks)
    manager = ctx.Manager()
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init,
                               initargs=(tasks, settings, use_base, base_path, manager.dict()))
    finished = False
    try:
        futures = {pool.submit(_worker_check, i): i for i in range(len(tasks))}
        pending, done_count = set(futures), 0
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in sorted(done, key=futures.get):
                i = futures[future]
                try:
                    outcome = future.result()
                except BrokenProcessPool as exc:
                    raise ComputationError(
                        f"a crosscheck worker process died while checking {_label(tasks[i])}",
                        detail=f"{exc} (killed, out of memory, or a crash in compiled code); "
                               "rerun with --jobs 1 to see the target's own error") from None
                if outcome[0] == "error":
                    raise ComputationError(f"crosscheck of {_label(tasks[i])} failed in a "
                                           f"worker process: {outcome[1]}", detail=outcome[2])
                results[i] = outcome[1]
                done_count += 1
                if progress:
                    progress(f"{_label(tasks[i])} (done {done_count}/{len(tasks)})")
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:  # an error or an interrupt: stop the other workers now, do not wait for them
            workers = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in workers:
                if proc.is_alive():
                    proc.kill()
        manager.shutdown()
    return results


def crosscheck(models: Iterable[ContactModel] = (), pairs: Iterable = (), *, seed: int = 0,
               path_length: int = DEFAULT_PATH_LENGTH, starts: int = DEFAULT_STARTS,
               use_base: bool = True, base_path=None, progress=None,
               jobs: int = 1) -> CrosscheckReport:
    """Check every model's identifiability and every pair's distinguishability.

    Every target (a model, a pair or a given condition) is checked on its own: its
    random points, paths and starts are seeded by ``seed`` alone, never by what ran
    before or beside it, and the checks keep the order of ``models`` and ``pairs``, so
    ``jobs`` changes neither what is checked nor the report's order.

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
        Called with a short text before each check (``jobs=1``), or as each check
        finishes (``jobs > 1``: ``"... (done k/n)"``, in the order they finish).
    jobs : int
        Worker processes checking targets side by side (1: in this process).  The
        checks are collected in the order of ``models`` and ``pairs`` whatever the
        order they finish in.

    Returns
    -------
    CrosscheckReport

    Raises
    ------
    ModelError
        ``jobs`` is not a positive integer.
    ComputationError
        A worker process failed or died (the target is named).

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sum", "sensors": ["x", "y"], "parameters": ["a", "b"],
    ...                         "equations": ["(a + b)*x + y - 1"]})
    >>> r = crosscheck([m], path_length=6, starts=4, use_base=False)
    >>> r.identifiability[0].numeric.coefficient_verdict.value, r.disagreements
    ('unidentifiable', 0)
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ModelError("out of range", field="jobs", value=jobs,
                         hint=f"use 1 to {_usable_cpus()} worker processes")
    start = time.perf_counter()
    models, pairs = list(models), list(pairs)
    tasks = [("identifiability", m) for m in models] + [("distinguishability", tuple(p))
                                                        for p in pairs]
    tb = open_base(base_path) if use_base else None
    settings = (seed, path_length, starts)
    if jobs > 1 and len(tasks) > 1:
        if tb is not None:
            tb.close()  # each worker opens its own handle
        checks = _run_parallel(tasks, min(jobs, len(tasks)), settings, use_base, base_path,
                               progress)
    else:
        checks = []
        for task in tasks:
            if progress:
                progress(_label(task))
            checks.append(_check(task, *settings, tb))
    idents, dists = checks[:len(models)], checks[len(models):]
    kinds = [f.kind for c in idents + dists for f in c.findings]
    return CrosscheckReport(seed=seed, path_length=path_length, starts=starts,
                            identifiability=idents, distinguishability=dists,
                            disagreements=kinds.count(DISAGREEMENT),
                            unverified=kinds.count(UNVERIFIED), stale=kinds.count(STALE),
                            seconds=round(time.perf_counter() - start, 3))
