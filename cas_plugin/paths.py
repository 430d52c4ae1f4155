"""Where the project's files are, and how paths are shown in results and reports.

Imports nothing heavy: the theorem-base query path uses it.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["ROOT", "display_path", "library_dir", "read_text", "write_atomic"]

ROOT = Path(__file__).resolve().parent.parent
"""The project root: holds ``cas_plugin/`` and ``library/``."""


def library_dir() -> Path:
    """The shipped model library (``library/`` beside the package).

    Examples
    --------
    >>> (library_dir() / "paper" / "A.yaml").is_file()
    True
    """
    return ROOT / "library"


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


def read_text(path, what: str) -> str:
    """The UTF-8 text of an input file; a :class:`~cas_plugin.errors.ModelError` naming it if unreadable.

    Every file the program reads goes through here, so the refusal of a missing or unreadable
    file reads the same everywhere (``what`` names the kind of file).

    >>> read_text("/nonexistent/A.yaml", "model file")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: /nonexistent/A.yaml: cannot read model file: No such file or directory
    """
    from cas_plugin.errors import ModelError

    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelError(f"cannot read {what}: {exc.strerror}", path=path) from None


def write_atomic(path, data: bytes | str) -> Path:
    """Write ``data`` (text as UTF-8) through a temporary file in the same folder, then replace.

    A failed write leaves the old file intact; the new file gets the permissions an ordinary
    file would (``mkstemp`` makes 0600, and reports, catalogue files and exports are shared).

    >>> import tempfile
    >>> write_atomic(Path(tempfile.mkdtemp()) / "a.txt", "text").read_text()
    'text'
    """
    path = Path(path)
    if isinstance(data, str):
        data = data.encode("utf-8")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
