"""One exception hierarchy for cas_plugin.

Every exception derives from :class:`CasPluginError` and also from the fitting
built-in, so callers may catch either.  Each keeps the offending objects as
attributes and its message says how to fix the problem.
"""

from __future__ import annotations

__all__ = [
    "BudgetExceededError",
    "CasPluginError",
    "ComputationError",
    "ExpressionError",
    "GeometryError",
    "ModelError",
    "TheoremBaseError",
]


class CasPluginError(Exception):
    """Root of every error raised by cas_plugin."""


class ModelError(CasPluginError, ValueError):
    """A contact model (file or object) is malformed.

    Attributes
    ----------
    path : str or None
        The model file, when the model came from a file.
    field : str or None
        The offending field (``equations[0]``, ``sensors`` ...).
    value : object
        The offending value.
    hint : str
        What is allowed instead.
    """

    def __init__(self, message, *, path=None, field=None, value=None, hint=""):
        self.path = None if path is None else str(path)
        self.field = field
        self.value = value
        self.hint = hint
        parts = []
        if self.path:
            parts.append(self.path)
        if field:
            parts.append(f"field {field!s}")
        where = ": ".join(parts)
        text = f"{where}: {message}" if where else message
        if value is not None:
            text += f" (value: {value!r})"
        if hint:
            text += f". {hint}"
        super().__init__(text)


class ExpressionError(ModelError):
    """An expression string is outside the whitelisted grammar."""


class GeometryError(ModelError):
    """A geometric description (frame, feature, contact) is inconsistent."""


class ComputationError(CasPluginError, RuntimeError):
    """An algebraic computation failed (backend error, unexpected result)."""

    def __init__(self, message, *, backend=None, detail=None):
        self.backend = backend
        self.detail = detail
        super().__init__(message)


class BudgetExceededError(ComputationError, TimeoutError):
    """A computation exceeded its time budget."""

    def __init__(self, message, *, budget=None, backend=None):
        self.budget = budget
        super().__init__(message, backend=backend)


class TheoremBaseError(CasPluginError, OSError):
    """The theorem base file is missing, corrupt, foreign or locked."""

    def __init__(self, message, *, path=None):
        self.path = None if path is None else str(path)
        super().__init__(f"{self.path}: {message}" if self.path else message)
