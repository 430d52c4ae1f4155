"""The theorem-base file on disk: its header read before SQLite opens it, and its creation whole.

SQLite writes a database header before any schema, so a base created in place is, for a
moment (forever, after a ``kill -9``), an SQLite file of no theorem base.  :func:`create_whole`
builds it under a temporary name and links it into place instead.  Plain functions on paths;
the :class:`~cas_plugin.base.store.Store` uses them.
"""

from __future__ import annotations

import os
import sqlite3
import struct
from pathlib import Path

from cas_plugin.errors import TheoremBaseError

__all__ = [
    "SQLITE_MAGIC",
    "check_header",
    "create_whole",
]

SQLITE_MAGIC = b"SQLite format 3\x00"


def check_header(path: Path) -> None:
    """Detect a foreign or truncated file from its SQLite header, before SQLite reads it."""
    size = path.stat().st_size
    with open(path, "rb") as handle:
        header = handle.read(100)
    if size == 0:
        raise TheoremBaseError("the file is empty (a truncated theorem base?); rebuild it with "
                               "`cas-plugin library build --rebuild`", path=path)
    if len(header) < 100 or not header.startswith(SQLITE_MAGIC):
        raise TheoremBaseError("not an SQLite file: a foreign or truncated file, not a theorem "
                               "base; rebuild it with `cas-plugin library build --rebuild`",
                               path=path)
    page_size = struct.unpack(">H", header[16:18])[0]
    page_size = 65536 if page_size == 1 else page_size
    change_counter, page_count = struct.unpack(">II", header[24:32])
    valid_for = struct.unpack(">I", header[92:96])[0]
    if page_size < 512 or size % page_size:
        raise TheoremBaseError(f"truncated SQLite file ({size} bytes is not a multiple of the "
                               f"page size {page_size}); rebuild it with "
                               "`cas-plugin library build --rebuild`", path=path)
    if valid_for == change_counter and page_count * page_size > size:
        raise TheoremBaseError(f"truncated SQLite file: the header announces {page_count} pages "
                               f"of {page_size} bytes but the file has {size} bytes; rebuild it "
                               "with `cas-plugin library build --rebuild`", path=path)


def create_whole(path: Path, initialise) -> None:
    """Create a database whole under a temporary name, then link it into place at ``path``.

    The path holds nothing or the whole initialised file, never a half-made one; a file
    another process linked there meanwhile is kept (the link fails, theirs stays), and an
    empty file is replaced.  Temporaries of creators that died are swept first.

    Parameters
    ----------
    path : Path
    initialise : callable
        ``initialise(conn)`` writes the schema through the ``sqlite3`` connection.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = Path(d) / "tb.sqlite"
    ...     create_whole(p, lambda c: c.execute("CREATE TABLE t (x)"))
    ...     sorted(q.name for q in Path(d).iterdir()), SQLITE_MAGIC == p.read_bytes()[:16]
    (['tb.sqlite'], True)
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale_creations(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.new")
    _unlink_with_sidecars(tmp)
    try:
        conn = sqlite3.connect(tmp, isolation_level=None)
        try:
            initialise(conn)
        finally:
            conn.close()  # the last connection: SQLite folds the WAL back and removes it
        if path.exists() and path.stat().st_size == 0:
            os.replace(tmp, path)  # an empty file holds nothing to keep
            return
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links
            if not path.exists():
                os.replace(tmp, path)
    finally:
        _unlink_with_sidecars(tmp)


def _unlink_with_sidecars(path: Path) -> None:
    for p in (path, path.with_name(path.name + "-wal"), path.with_name(path.name + "-shm"),
              path.with_name(path.name + "-journal")):
        try:
            p.unlink()
        except FileNotFoundError:
            pass


def _sweep_stale_creations(path: Path) -> None:
    """Remove the temporary files of creations whose process is gone (a kill -9)."""
    prefix = f".{path.name}."
    for p in path.parent.glob(f"{prefix}*.new"):
        pid = p.name[len(prefix):-len(".new")]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            _unlink_with_sidecars(p)
        except OSError:  # alive, of another user
            pass
