"""Task contact graphs: is every state identifiable and every pair distinguishable?

A task (peg-in-hole, cube-in-corner, the paper's Fig. 3) is a set of contact
states, each one or several principal contacts, and the transitions between them
(:mod:`.spec`).  Each state gets one model (:mod:`.compose`); the verdicts come from
the theorem base, missing ones are computed and cached (:mod:`.verdicts`) and
judged (:mod:`.decisions`); the analysis (:mod:`.analysis`) gives per-state
identifiability, pairwise distinguishability (all pairs or the transition edges),
the indistinguishability classes, a feasibility verdict and, for every failure,
remedies found by search and re-checked by the engine (:mod:`.remedies`).
:mod:`.export` writes the state graph as GraphML, DOT or JSON.

Examples
--------
>>> from cas_plugin.task import load_task
>>> from cas_plugin.paths import library_dir
>>> load_task(library_dir() / "tasks" / "fig3-vertex-two-faces.yaml").transitions
(('front-face', 'side-face'), ('side-face', 'front-face'))
"""

from importlib import import_module

_EXPORTS = {
    "ComposedState": "compose",
    "ContactRecord": "results",
    "ContactSpec": "spec",
    "DEFAULT_BUDGET": "verdicts",
    "Evaluator": "analysis",
    "FORMATS": "export",
    "Failure": "results",
    "Feasibility": "results",
    "ModelRegistry": "spec",
    "Outcome": "verdicts",
    "PairRecord": "results",
    "PairScope": "results",
    "Remedy": "results",
    "RemedyCheck": "results",
    "RemedyKind": "results",
    "StateRecord": "results",
    "StateSpec": "spec",
    "Task": "spec",
    "TaskAnalysis": "results",
    "VerdictSource": "verdicts",
    "analyse_task": "analysis",
    "apply_change": "remedies",
    "apply_remedy": "remedies",
    "build_graph": "analysis",
    "catalogue_variants": "remedies",
    "compose_state": "compose",
    "compose_task": "compose",
    "export_text": "export",
    "load_task": "spec",
    "open_base": "verdicts",
    "pair_given": "decisions",
    "search_remedies": "remedies",
    "task_from_mapping": "spec",
    "task_graph": "export",
    "write_export": "export",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    # lazy (PEP 562): the command line registers `cas-plugin task` without loading SymPy
    if name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
