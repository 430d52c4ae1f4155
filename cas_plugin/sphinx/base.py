"""The theorem bases read by the directives, opened once per process and file."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "open_theorem_base",
    "stored_model",
]


_BASES: dict = {}


def open_theorem_base(path: Path | None):
    """A read-only :class:`~cas_plugin.base.queries.TheoremBase`, cached per process and file.

    The cache key holds the process id (a SQLite connection must not cross a
    fork, and parallel reads fork) and the file's modification time (a rebuilt
    base is reopened).
    """
    from cas_plugin.base.queries import TheoremBase
    from cas_plugin.base.store import shipped_base_path

    target = shipped_base_path() if path is None else path
    stamp = target.stat().st_mtime_ns if target.exists() else None
    key = (os.getpid(), str(target), stamp)
    if key not in _BASES:
        for old in [k for k in _BASES if k[:2] == key[:2]]:  # the file changed: drop the old one
            _BASES.pop(old).close()
        _BASES[key] = TheoremBase.open(path, user=False) if path is None else TheoremBase.open(
            path)
    return _BASES[key]


def stored_model(tb, name: str):
    """The :class:`~cas_plugin.model.contact_model.ContactModel` stored in the base under ``name``."""
    from cas_plugin.model.contact_model import model_from_mapping
    from cas_plugin.model.yaml_text import yaml_safe_load

    info = tb.model_info(name)
    return model_from_mapping(yaml_safe_load(info["text"]), path=info.get("path"))
