"""cas_plugin: distinguishability and identifiability of contact-state models.

The layers, bottom to top: polynomials and Gröbner backends (``polys``,
``backends``, ``ideal``), Taylor coefficients (``taylor``), model files
(``model``, ``expressions``), the tests of the paper's Definitions 3 and 4
(``identifiability``, ``distinguishability``, ``bounds``) and the command line
(``cli``).
"""

from .bounds import distinguishability_bounds, identifiability_bounds
from .distinguishability import distinguishability
from .errors import (BudgetExceededError, CasPluginError, ComputationError, ExpressionError,
                     GeometryError, ModelError, TheoremBaseError)
from .identifiability import identifiability
from .model import ContactModel, load_model, model_from_mapping
from .results import (DirectionResult, DirectionVerdict, Distinguishability,
                      DistinguishabilityResult, Identifiability, IdentifiabilityResult)

__version__ = "0.1.0"

__all__ = [
    "BudgetExceededError",
    "CasPluginError",
    "ComputationError",
    "ContactModel",
    "DirectionResult",
    "DirectionVerdict",
    "Distinguishability",
    "DistinguishabilityResult",
    "ExpressionError",
    "GeometryError",
    "Identifiability",
    "IdentifiabilityResult",
    "ModelError",
    "TheoremBaseError",
    "distinguishability",
    "distinguishability_bounds",
    "identifiability",
    "identifiability_bounds",
    "load_model",
    "model_from_mapping",
]
