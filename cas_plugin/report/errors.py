"""The error raised when a report cannot be produced (a missing tool, a failed conversion)."""

from __future__ import annotations

from cas_plugin.errors import ComputationError

__all__ = [
    "ReportError",
]


class ReportError(ComputationError):
    """A report could not be produced: a tool is missing or a conversion failed.

    Attributes
    ----------
    tool : str or None
        The missing or failing program (``pdflatex``, ``pandoc`` ...).
    """

    def __init__(self, message, *, tool=None, detail=None):
        self.tool = tool
        super().__init__(message, detail=detail)
