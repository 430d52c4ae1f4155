"""Where the project's files are, and how paths are shown in results and reports.

Imports nothing heavy: the theorem-base query path uses it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["ROOT", "display_path"]

ROOT = Path(__file__).resolve().parent.parent
"""The project root: holds ``cas_plugin/`` and ``library/``."""


def display_path(path) -> str | None:
    """A file path as results and reports show it: relative to :data:`ROOT` when inside it.

    Keeps stored results and generated reports the same wherever the checkout lives.

    >>> display_path(ROOT / "library" / "paper" / "A.yaml")
    'library/paper/A.yaml'
    """
    if path is None:
        return None
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(ROOT).as_posix()
    except ValueError:
        return resolved.as_posix()
