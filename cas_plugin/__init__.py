"""cas_plugin: distinguishability and identifiability of contact-state models.

The layers, bottom to top: polynomials and Gröbner backends (``polys``,
``backends``, ``ideal``), Taylor coefficients (``taylor``), model files
(``model``, ``expressions``), the tests of the paper's Definitions 3 and 4
(``identifiability``, ``distinguishability``, ``bounds``), the data-level tests of
Definitions 1 and 2 (``manifold``, ``data_level``: what sensor paths on the contact
manifold tell, attached to every result as ``.data``) and the command line (``cli``).  Names are imported lazily (PEP 562) so that light entry points,
such as theorem-base queries, never load SymPy.
"""

from importlib import import_module

__version__ = "0.1.0"

_EXPORTS = {
    "BudgetExceededError": "errors",
    "CasPluginError": "errors",
    "ComputationError": "errors",
    "ContactModel": "model",
    "DataDirection": "results",
    "DataDistinguishability": "results",
    "DataIdentifiability": "results",
    "DirectionResult": "results",
    "DirectionVerdict": "results",
    "Distinguishability": "results",
    "DistinguishabilityResult": "results",
    "ExpressionError": "errors",
    "Feasibility": "task",
    "GeometryError": "errors",
    "Identifiability": "results",
    "IdentifiabilityResult": "results",
    "ModelError": "errors",
    "TaskAnalysis": "task",
    "TheoremBase": "theorem_base",
    "TheoremBaseError": "errors",
    "analyse_task": "task",
    "apply_remedy": "task",
    "catalogue_models": "catalogue",
    "distinguish": "distinguishability",
    "distinguishability_bounds": "bounds",
    "generate_catalogue": "catalogue",
    "identify": "identifiability",
    "identifiability_bounds": "bounds",
    "load_model": "model",
    "load_task": "task",
    "model_from_mapping": "model",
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
