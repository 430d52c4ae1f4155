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
    "MAX_QUOTED",
    "MissingExtraError",
    "ModelError",
    "TheoremBaseError",
    "quote",
]


MAX_QUOTED = 200
"""Characters of an offending value (or field, or path) quoted in a message at most."""

_CONTROL = {c: f"\\x{c:02x}" for c in (*range(0x00, 0x09), *range(0x0b, 0x20), 0x7f)}
_CONTROL.update({c: f"\\u{c:04x}" for c in (*range(0x80, 0xa0), 0x2028, 0x2029)})


def quote(text, limit: int = MAX_QUOTED) -> str:
    """``text`` safe to print on a terminal: control characters escaped, at most ``limit`` chars.

    >>> quote("a\\x1b[31mred")
    'a\\\\x1b[31mred'
    >>> quote("x" * 300)[195:]
    'xxxxx... (300 characters in all)'
    """
    text = str(text)
    total = len(text)
    text = text[: 4 * limit].translate(_CONTROL)
    if total > limit or len(text) > limit:
        text = f"{text[:limit]}... ({total} characters in all)"
    return text


def _quote_value(value) -> str:
    if isinstance(value, str) and len(value) > MAX_QUOTED:
        # the repr of a huge string is never built
        return quote(repr(value[:MAX_QUOTED])[:-1], 4 * MAX_QUOTED) + \
            f"... ({len(value)} characters in all)"
    return quote(repr(value))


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
            parts.append(quote(self.path, 4 * MAX_QUOTED))
        if field:
            parts.append(f"field {quote(field)}")
        where = ": ".join(parts)
        text = f"{where}: {message}" if where else message
        if value is not None:
            text += f" (value: {_quote_value(value)})"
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


class MissingExtraError(CasPluginError, ImportError):
    """A feature needs an optional extra that is not installed (exit 2 on the command line).

    The message ends with the line that installs it.

    >>> print(MissingExtraError("crosscheck", "numeric"))
    crosscheck needs the optional [numeric] extra; install it with:
      pip install "cas-plugin[numeric]"
    """

    def __init__(self, feature: str, extra: str):
        self.feature = feature
        self.extra = extra
        self.install = f'pip install "cas-plugin[{extra}]"'
        super().__init__(f"{feature} needs the optional [{extra}] extra; install it with:\n"
                         f"  {self.install}")


class TheoremBaseError(CasPluginError, OSError):
    """The theorem base file is missing, corrupt, foreign or locked."""

    def __init__(self, message, *, path=None):
        self.path = None if path is None else str(path)
        super().__init__(f"{self.path}: {message}" if self.path else message)
