"""Where the project's files are, and how paths are shown in results and reports.

Imports nothing heavy: the theorem-base query path uses it.
"""

from __future__ import annotations

import functools
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["MAX_INPUT_BYTES", "ROOT", "check_output", "display_path", "library_dir", "read_text",
           "write_atomic"]

ROOT = Path(__file__).resolve().parent.parent
"""The folder holding the ``cas_plugin`` package.

In a source checkout or an editable install it is the project root, beside ``library/``; in
an installed wheel it is ``site-packages`` (the library then lives inside the package).
"""


def library_dir() -> Path:
    """The model library: the paper's models, the catalogue, the tasks, the shipped theorem base.

    The one place that decides, first match wins:

    1. the folder named by ``$CAS_PLUGIN_LIBRARY`` (``cas-plugin --library DIR`` sets it);
    2. the copy inside an installed wheel, ``cas_plugin/_library`` (found with
       :mod:`importlib.resources`; the build copies ``library/`` there, see ``setup.py``);
    3. ``library/`` of the source checkout beside the package (an editable install), the
       single source of the library.

    Examples
    --------
    >>> (library_dir() / "paper" / "A.yaml").is_file()
    True
    """
    named = os.environ.get("CAS_PLUGIN_LIBRARY")
    if named:
        return Path(named).expanduser().resolve()
    packaged = _packaged_library()
    return packaged if packaged is not None else ROOT / "library"


@functools.lru_cache(maxsize=None)
def _packaged_library() -> Path | None:
    """``cas_plugin/_library`` of an installed wheel, or ``None`` (a checkout has none)."""
    from importlib.resources import files

    folder = files(__package__ or "cas_plugin") / "_library"
    return folder.resolve() if isinstance(folder, Path) and folder.is_dir() else None


def display_path(path) -> str | None:
    """A file path as results and reports show it.

    ``library/...`` for a file of the library wherever :func:`library_dir` is (checkout,
    installed wheel, ``$CAS_PLUGIN_LIBRARY``); in a checkout, other files inside :data:`ROOT`
    relative to it; anything else absolute.  Keeps stored results and generated reports the
    same wherever the checkout lives and however the package is installed.

    >>> display_path(library_dir() / "paper" / "A.yaml")
    'library/paper/A.yaml'
    """
    if path is None:
        return None
    resolved = Path(path).resolve()
    bases = [(library_dir(), Path("library"))]
    if _packaged_library() is None:
        bases.append((ROOT, Path()))
    for base, shown in bases:
        try:
            return (shown / resolved.relative_to(base)).as_posix()
        except ValueError:
            continue
    return resolved.as_posix()


MAX_INPUT_BYTES = 1 << 20
"""The largest input file read (1 MiB; model, task and condition files are a few kB).

``$CAS_PLUGIN_MAX_INPUT_BYTES`` overrides it."""


def _input_limit() -> int:
    value = os.environ.get("CAS_PLUGIN_MAX_INPUT_BYTES", "")
    return int(value) if value.isdigit() and int(value) > 0 else MAX_INPUT_BYTES


def read_text(path, what: str) -> str:
    """The UTF-8 text of an input file; a :class:`~cas_plugin.errors.ModelError` naming it if unreadable.

    Every file the program reads goes through here, so the refusal of a missing or unreadable
    file reads the same everywhere (``what`` names the kind of file).  Only regular files are
    read (a FIFO, device, socket or directory is refused before it is opened for reading, so
    nothing blocks), at most :data:`MAX_INPUT_BYTES`, decoded as strict UTF-8 without NUL bytes.

    >>> read_text("/nonexistent/A.yaml", "model file")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: /nonexistent/A.yaml: cannot read model file: No such file or directory
    >>> read_text("/dev/null", "model file")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: /dev/null: cannot read model file: not a regular file (a character device). ...
    """
    from cas_plugin.errors import ModelError

    limit = _input_limit()
    try:
        info = os.stat(path)
        _check_regular(info, path, f"cannot read {what}", "give the path of a file")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        try:
            # the file may have been swapped between stat and open
            _check_regular(os.fstat(fd), path, f"cannot read {what}", "give the path of a file")
            chunks, size = [], 0
            while size <= limit:
                chunk = os.read(fd, min(1 << 16, limit + 1 - size))
                if not chunk:
                    break
                chunks.append(chunk)
                size += len(chunk)
        finally:
            os.close(fd)
    except OSError as exc:
        raise ModelError(f"cannot read {what}: {exc.strerror or exc}", path=path) from None
    if size > limit:
        raise ModelError(f"{what} larger than the limit of {limit} bytes", path=path,
                         hint="input files are limited by cas_plugin.paths.MAX_INPUT_BYTES "
                              "($CAS_PLUGIN_MAX_INPUT_BYTES overrides it)")
    data = b"".join(chunks)
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ModelError(f"{what} is UTF-16 text, not UTF-8", path=path,
                         hint="save the file as UTF-8")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(f"{what} is not UTF-8 text: invalid byte 0x{data[exc.start]:02x} at "
                         f"byte offset {exc.start}", path=path,
                         hint="save the file as UTF-8 (binary files are not read)") from None
    if "\0" in text:
        raise ModelError(f"{what} contains a NUL byte at byte offset {data.index(0)}", path=path,
                         hint="a binary file is not a text input; save the file as UTF-8 text")
    return text


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"), (stat.S_ISLNK, "a symbolic link"))


def _kind(mode) -> str | None:
    """What a non-regular file is (``None`` for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _check_regular(info, path, action: str, hint: str) -> None:
    from cas_plugin.errors import ModelError

    kind = _kind(info.st_mode)
    if kind is not None:
        raise ModelError(f"{action}: not a regular file ({kind})", path=path, hint=hint)


def check_output(path) -> Path:
    """``path`` as an output file: refused (a :class:`~cas_plugin.errors.ModelError`) when empty
    or when something other than a regular file is there (a directory, device, FIFO, socket or
    symbolic link is never replaced).  Commands call it before computing what they write.

    >>> check_output("")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: cannot write: the output path is empty. give the path of a file
    """
    from cas_plugin.errors import ModelError

    if not str(path).strip():
        raise ModelError("cannot write: the output path is empty", path=None,
                         hint="give the path of a file")
    path = Path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return path
    except OSError as exc:
        raise ModelError(f"cannot write: {exc.strerror or exc}", path=path) from None
    _check_regular(info, path, "cannot write",
                   "give the path of a regular file (it is never replaced otherwise)")
    return path


def write_atomic(path, data: bytes | str) -> Path:
    """Write ``data`` (text as UTF-8) through a temporary file in the same folder, then replace.

    A failed write leaves the old file intact; the new file gets the permissions an ordinary
    file would (``mkstemp`` makes 0600, and reports, catalogue files and exports are shared).
    Only a regular file is replaced: a directory, a device, a FIFO, a socket or a symbolic link
    at ``path`` is refused (never replaced), a missing parent folder is created, and every
    failure is a :class:`~cas_plugin.errors.ModelError` saying why.

    >>> import tempfile
    >>> write_atomic(Path(tempfile.mkdtemp()) / "a.txt", "text").read_text()
    'text'
    >>> write_atomic("/dev/null", "text")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: /dev/null: cannot write: not a regular file (a character device). ...
    """
    from cas_plugin.errors import ModelError

    if isinstance(data, str):
        data = data.encode("utf-8")
    path = check_output(path)
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelError(f"cannot create the folder {parent}: {exc.strerror or exc}",
                         path=path, hint="create the folder or choose another output") from None
    if not parent.is_dir():
        raise ModelError(f"cannot write: {parent} is not a folder", path=path,
                         hint="give a path in a folder")
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise ModelError(f"cannot write: {exc.strerror or exc}", path=path,
                         hint="check that the folder exists, is writable and has space") from None
    except BaseException:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
