"""cas_plugin: distinguishability and identifiability of contact-state models.

The packages, bottom to top (docs/architecture.rst; ``tests/test_architecture.py`` holds them
to it): ``model`` (model files, the expression parser), ``algebra`` (polynomials, Gröbner
backends, ideals, sampling), ``engine`` (Taylor rows, the tests of the paper's Definitions 3 and
4, the data level of Definitions 1 and 2 attached to every result as ``.data``, bounds, results),
``geometry`` (principal contacts, the catalogue), ``base`` (the theorem base), ``numeric`` (the
numeric cross-check), ``task`` (task graphs), ``report``, ``sphinx`` and the command line
(``cli``, ``commands``).  Names are imported lazily (PEP 562) so that light entry points, such
as theorem-base queries, never load SymPy.
"""

from importlib import import_module

from cas_plugin._version import __version__

_EXPORTS = {
    "BudgetExceededError": "errors",
    "CasPluginError": "errors",
    "ComputationError": "errors",
    "ContactModel": "model.contact_model",
    "DataDirection": "engine.results",
    "DataDistinguishability": "engine.results",
    "DataIdentifiability": "engine.results",
    "DirectionResult": "engine.results",
    "DirectionVerdict": "engine.results",
    "Distinguishability": "engine.results",
    "DistinguishabilityResult": "engine.results",
    "ExpressionError": "errors",
    "Feasibility": "task",
    "GeometryError": "errors",
    "Identifiability": "engine.results",
    "IdentifiabilityResult": "engine.results",
    "MissingExtraError": "errors",
    "ModelError": "errors",
    "TaskAnalysis": "task",
    "TheoremBase": "base.queries",
    "TheoremBaseError": "errors",
    "analyse_task": "task",
    "apply_remedy": "task",
    "catalogue_models": "geometry.catalogue",
    "distinguish": "engine.distinguishability",
    "distinguishability_bounds": "engine.bounds",
    "generate_catalogue": "geometry.catalogue",
    "identify": "engine.identifiability",
    "identifiability_bounds": "engine.bounds",
    "load_model": "model.contact_model",
    "load_task": "task",
    "model_from_mapping": "model.contact_model",
    "task_graph": "task",
}

__all__ = sorted(_EXPORTS)


# the verbs are the modules' main functions (the modules themselves keep their concept names)
_ALIASES = {"identify": "identifiability", "distinguish": "distinguishability"}


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), _ALIASES.get(name, name))
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
