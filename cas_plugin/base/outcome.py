"""What one test computes: a model or a pair rebuilt from plain data, run through the engine.

A test travels as plain data (``{"models": [...], "given": "..."}``, the models as
:meth:`~cas_plugin.base.records.ModelRecord.payload`) and comes back as plain data
(an *outcome*: ``status``, ``result`` JSON or ``reason``, ``seconds``), so no SymPy
object crosses a process boundary.  :func:`run_payload` is what a worker process
runs (:mod:`cas_plugin.base.worker`); :func:`compute_here` runs a test on model
objects in this process.  The engine is imported on the first computation.
"""

from __future__ import annotations

import time
import traceback

from cas_plugin.base.keys import BACKEND, MAX_ORDER, SEED, model_hash
from cas_plugin.errors import BudgetExceededError, CasPluginError, ModelError

__all__ = ["compute_here", "memory_outcome", "over_budget", "run_payload"]


def _rebuild(spec: dict):
    from cas_plugin.model.contact_model import model_from_mapping
    from cas_plugin.model.yaml_text import yaml_safe_load

    model = model_from_mapping(yaml_safe_load(spec["text"]), path=spec.get("path"))
    if spec.get("hash") and model_hash(model) != spec["hash"]:
        raise ModelError("the model text changed between planning and computing", path=spec.get(
            "path"), hint="run the build again")
    return model


def _compute(models, given):
    if len(models) == 1:
        from cas_plugin.engine.identifiability import identifiability

        return identifiability(models[0], seed=SEED, backend=BACKEND)
    from cas_plugin.engine.distinguishability import distinguishability

    return distinguishability(models[0], models[1], max_order=MAX_ORDER, given=given or None,
                              seed=SEED, backend=BACKEND)


def _failure(exc) -> dict:
    if isinstance(exc, MemoryError):
        return memory_outcome()
    if isinstance(exc, BudgetExceededError):
        return {"status": "inconclusive", "reason": f"budget exceeded inside the engine: {exc}"}
    if isinstance(exc, CasPluginError):
        return {"status": "error", "reason": f"{type(exc).__name__}: {exc}"}
    # an engine bug: keep the build going and record where it happened
    tail = traceback.format_exception(exc)[-3:]
    return {"status": "error", "reason": f"{type(exc).__name__}: {exc}\n" + "".join(tail)}


def run_payload(payload: dict) -> dict:
    """Run one test described by plain data and return its outcome as plain data.

    ``payload`` holds ``models`` (one or two of ``{"name", "path", "text", "hash"}``)
    and ``given``; the outcome holds ``status`` (``ok``, ``inconclusive``, ``error``),
    ``result`` (the result's JSON) or ``reason``, and ``seconds``.  This is what a
    worker process runs; it never raises.

    Examples
    --------
    >>> spec = {"name": "sq", "path": None, "text": "name: sq\\nsensors: [x]\\n"
    ...         "parameters: [a]\\nequations: ['a**2*x - 1']\\n"}
    >>> import json
    >>> out = run_payload({"models": [spec], "given": ""})
    >>> out["status"], json.loads(out["result"])["verdict"]
    ('ok', 'locally_identifiable')
    """
    return _timed(lambda: [_rebuild(spec) for spec in payload["models"]], payload.get("given"))


def compute_here(model_a, model_b=None, given: str = "") -> dict:
    """Outcome of one test on model objects, computed in this process without a time limit.

    Engine failures that are results (a budget exceeded inside the engine, a failed
    computation) become ``inconclusive`` / ``error`` outcomes; bad input
    (:class:`~cas_plugin.errors.ModelError`) and engine bugs raise.
    """
    return _timed(lambda: [m for m in (model_a, model_b) if m is not None], given, strict=True)


def _timed(models, given, strict: bool = False) -> dict:
    """The outcome of ``_compute(models(), given)`` with its seconds; ``strict`` re-raises
    bad input and engine bugs instead of recording them."""
    start = time.perf_counter()
    try:
        outcome = {"status": "ok", "result": _compute(models(), given).to_json()}
    except Exception as exc:
        if strict and (not isinstance(exc, CasPluginError) or isinstance(exc, ModelError)):
            raise  # bad input or an engine bug: the caller should see it, not a stored row
        outcome = _failure(exc)
    outcome["seconds"] = round(time.perf_counter() - start, 4)
    return outcome


def memory_outcome(limit: int | None = None) -> dict:
    """The ``inconclusive`` outcome of a test that ran out of memory (the worker's ceiling).

    >>> memory_outcome(1 << 30)["reason"]
    'memory limit of 1 GiB reached (raise $CAS_PLUGIN_WORKER_MEMORY and build with --rebuild)'
    """
    size = "" if limit is None else f" of {_size(limit)}"
    return {"status": "inconclusive", "seconds": 0.0,
            "reason": f"memory limit{size} reached (raise $CAS_PLUGIN_WORKER_MEMORY and build with "
                      "--rebuild)"}


def _size(n: int) -> str:
    for unit, shift in (("TiB", 40), ("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << shift and n % (1 << (shift - 10) if shift > 10 else 1) == 0:
            return f"{n / (1 << shift):g} {unit}"
    return f"{n} bytes"


def over_budget(budget: float, elapsed: float) -> dict:
    """The ``inconclusive`` outcome of a test whose worker was killed at the budget.

    >>> over_budget(2, 2.00004)["status"]
    'inconclusive'
    """
    return {"status": "inconclusive", "seconds": round(elapsed, 4), "budget": budget,
            "reason": f"budget of {budget:g} s per test exceeded: the worker process was killed "
                      "(raise --budget to try again)"}
