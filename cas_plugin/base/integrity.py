"""Integrity of theorem-base rows: a content checksum per row and the consistency of its columns.

SQLite's ``quick_check`` sees damaged pages, not damaged values: random bytes inside a stored
result JSON, or a ``verdict`` column changed to disagree with it, pass it.  Two checks close
that gap (issue 17):

* every row of ``models``, ``conditions``, ``identifiability`` and ``distinguishability``
  carries ``checksum``, the SHA-256 of :func:`canonical_row` (the table name and every other
  column, by column name, so it does not depend on the column order in SQLite);
* the denormalised columns of a result row (``status``, ``verdict``, ``uniform_verdict``,
  ``bounds``, ``certificate``, ``witness``) must say what its ``result`` JSON says
  (:func:`row_problems`).

A row failing either is *damaged*: :class:`~cas_plugin.base.store.Store` never returns it
(it raises :class:`DamagedRowError`), and ``cas-plugin library build --check`` lists it.
This module is plain data to plain data; the store applies it.
"""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import stat
import tempfile
from pathlib import Path
from typing import Mapping

from cas_plugin.errors import TheoremBaseError

__all__ = [
    "CHECKSUM_TABLES",
    "DamagedRowError",
    "KEY_COLUMNS",
    "STATUSES",
    "canonical_row",
    "damage_text",
    "decode_text",
    "describe_key",
    "replace_with_sealed_copy",
    "row_checksum",
    "row_problems",
    "seal_all",
    "seal_row",
]

STATUSES = ("ok", "inconclusive", "error", "skipped")
"""Statuses of a result row (see :mod:`cas_plugin.base.store`)."""

KEY_COLUMNS = {"models": ("name",), "conditions": ("name",), "identifiability": ("hash",),
               "distinguishability": ("hash_a", "hash_b", "given")}
"""The primary key of each checksummed table."""

CHECKSUM_TABLES = tuple(KEY_COLUMNS)
"""The tables whose rows carry a ``checksum`` column (``meta`` does not)."""


class DamagedRowError(TheoremBaseError):
    """A stored row failed its checksum, or its columns contradict its result JSON.

    Attributes
    ----------
    table : str
    key : str
        The row's key as :func:`describe_key` prints it (model name, hashes, given).
    problems : list of str
    """

    def __init__(self, message, *, path=None, table=None, key=None, problems=()):
        self.table, self.key, self.problems = table, key, list(problems)
        super().__init__(message, path=path)


def decode_text(data: bytes) -> str:
    """SQLite text as ``str``, invalid UTF-8 kept as surrogates (``text_factory`` of the store).

    Flipped bytes inside a stored JSON must reach the checksum (and fail it) rather than stop
    the read with a decoding error that names no row; ``surrogateescape`` gives the exact
    bytes back to :func:`canonical_row`.
    """
    return data.decode("utf-8", "surrogateescape")


def _field(data: bytes) -> bytes:
    return b"%d:%s" % (len(data), data)


def _value(value) -> bytes:
    """A column value, tagged by type and length-prefixed: ``1``, ``1.0``, ``"1"`` stay distinct."""
    if value is None:
        return b"n"
    if isinstance(value, bool):  # SQLite returns no booleans; refuse rather than guess
        raise TypeError("a boolean column value")
    if isinstance(value, int):
        return b"i" + _field(str(value).encode("ascii"))
    if isinstance(value, float):
        return b"f" + _field(repr(value).encode("ascii"))
    if isinstance(value, str):
        return b"s" + _field(value.encode("utf-8", "surrogateescape"))
    if isinstance(value, (bytes, bytearray, memoryview)):
        return b"b" + _field(bytes(value))
    raise TypeError(f"a column value of type {type(value).__name__}")


def canonical_row(table: str, row: Mapping[str, object]) -> bytes:
    """The canonical serialisation a row's checksum is taken of.

    The table name, then for every column but ``checksum``, sorted by name, the column name
    and its value; every piece is length-prefixed (``<length>:<bytes>``) and every value
    tagged by type (``n`` NULL, ``i`` integer, ``f`` float by ``repr``, ``s`` UTF-8 text,
    ``b`` blob), so the encoding is unambiguous and independent of the column order.

    Examples
    --------
    >>> canonical_row("t", {"b": 1.5, "a": "x", "checksum": "ignored", "c": None})
    b'1:t1:as1:x1:bf3:1.51:cn'
    """
    parts = [_field(table.encode("utf-8"))]
    for column in sorted(row):
        if column != "checksum":
            parts += [_field(column.encode("utf-8", "surrogateescape")), _value(row[column])]
    return b"".join(parts)


def row_checksum(table: str, row: Mapping[str, object]) -> str:
    """SHA-256 (hex) of :func:`canonical_row`: what the ``checksum`` column must hold.

    Examples
    --------
    >>> row_checksum("t", {"a": 1}) == row_checksum("t", {"a": 1, "checksum": "x"})
    True
    >>> row_checksum("t", {"a": 1}) == row_checksum("t", {"a": 1.0})
    False
    """
    return hashlib.sha256(canonical_row(table, row)).hexdigest()


def _shown(value) -> str:
    """A key value for a message (invalid UTF-8 of a damaged row as ``\\udcxx`` escapes)."""
    return str(value).encode("utf-8", "backslashreplace").decode("utf-8")


def describe_key(table: str, row: Mapping[str, object]) -> str:
    """The row's key for messages: ``model tiny``, ``hash 7590… (model tiny)``, ``hashes …``."""
    get = lambda column: _shown(row.get(column))  # noqa: E731
    if table == "models":
        return f"model {get('name')}"
    if table == "conditions":
        return f"given condition {get('name')}"
    if table == "identifiability":
        return f"hash {get('hash')} (model {get('model')})"
    given = f", given {get('given')}" if row.get("given") else ""
    return (f"hashes {get('hash_a')}, {get('hash_b')}{given} "
            f"(models {get('model_a')} vs {get('model_b')})")


def row_problems(table: str, row: Mapping[str, object], checksums: bool = True) -> list[str]:
    """Why a row (column name -> value, as read from SQLite) is damaged; empty when it is sound.

    Parameters
    ----------
    table : str
    row : mapping
    checksums : bool
        Whether the base has checksums (schema version 2); without them only the
        consistency of the columns is checked.

    Examples
    --------
    >>> row = {"hash": "h", "model": "m", "status": "ok", "verdict": "unidentifiable",
    ...        "result": '{"verdict": "globally_identifiable", "bounds": {}, "certificate": []}',
    ...        "bounds": "{}", "certificate": "[]"}
    >>> row_problems("identifiability", row, checksums=False)
    ["verdict column 'unidentifiable' but the result JSON says 'globally_identifiable'"]
    """
    problems = []
    if checksums:
        stored = row.get("checksum")
        if stored is None:
            problems.append("no checksum (written without one, or the checksum was removed)")
        elif stored != row_checksum(table, row):
            problems.append("checksum mismatch (the row was changed outside cas-plugin)")
    if table in ("identifiability", "distinguishability"):
        problems += _result_problems(table, row)
    elif table == "models":
        for column in ("sensors", "angles", "parameters"):
            if not isinstance(_json(row.get(column)), list):
                problems.append(f"the {column} column is not a JSON list")
    return problems


_MISSING = object()


def _json(text):
    """The decoded JSON text, ``None`` for NULL, :data:`_MISSING` when it does not parse."""
    if text is None:
        return None
    if not isinstance(text, str):
        return _MISSING
    try:
        return json.loads(text)
    except ValueError:
        return _MISSING


def _result_problems(table: str, row: Mapping[str, object]) -> list[str]:
    pair = table == "distinguishability"
    status, result = row.get("status"), row.get("result")
    if status not in STATUSES:
        return [f"unknown status {status!r}"]
    if status != "ok":
        out = [] if result is None else [f"status {status} but a result is stored"]
        expected = "inconclusive" if status == "inconclusive" else None
        if row.get("verdict") != expected:
            out.append(f"verdict column {row.get('verdict')!r} but status {status} means "
                       f"{expected!r}")
        if pair and row.get("uniform_verdict") is not None:
            out.append(f"uniform_verdict column {row.get('uniform_verdict')!r} but status "
                       f"{status} means None")
        return out
    if result is None:
        return ["status ok with no result (result is NULL)"]
    data = _json(result)
    if data is _MISSING:
        return ["the result JSON does not parse"]
    if not isinstance(data, dict):
        return ["the result JSON is not an object"]
    out = []
    for column in ("verdict", "uniform_verdict") if pair else ("verdict",):
        if row.get(column) != data.get(column):
            out.append(f"{column} column {row.get(column)!r} but the result JSON says "
                       f"{data.get(column)!r}")
    for column in ("bounds", "certificate", "witness") if pair else ("bounds", "certificate"):
        stored = _json(row.get(column))
        if stored is _MISSING:
            out.append(f"the {column} column does not parse")
        elif stored != data.get(column):
            out.append(f"the {column} column disagrees with the result JSON")
    return out


def damage_text(table: str, row: Mapping[str, object], problems) -> str:
    """``damaged row in table T, KEY: PROBLEM; PROBLEM``: one line for a damaged row."""
    return f"damaged row in table {table}, {describe_key(table, row)}: {'; '.join(problems)}"


def _where(table: str) -> str:
    return " AND ".join(f"{column} = ?" for column in KEY_COLUMNS[table])


def seal_row(conn, table: str, key) -> None:
    """Write the checksum of the row of ``table`` keyed ``key``, as SQLite stored it.

    Called inside the transaction that wrote the row: the checksum is taken of the values read
    back, so column affinity (an integer budget stored as REAL) cannot make it disagree.
    """
    cursor = conn.execute(f"SELECT * FROM {table} WHERE {_where(table)}", tuple(key))
    names = [d[0] for d in cursor.description]
    for values in cursor.fetchall():
        conn.execute(f"UPDATE {table} SET checksum = ? WHERE {_where(table)}",
                     (row_checksum(table, dict(zip(names, values))), *key))


def seal_all(conn) -> int:
    """Add the ``checksum`` columns where missing and fill them; the number of rows sealed.

    Runs inside the caller's transaction (which also sets the schema version).  A row whose
    columns already contradict its result JSON is left without a checksum: it stays reported
    as damaged instead of being sealed as sound.
    """
    count = 0
    for table in CHECKSUM_TABLES:
        if "checksum" not in [r[1] for r in conn.execute(f"PRAGMA table_info({table})")]:
            conn.execute(f"ALTER TABLE {table} ADD COLUMN checksum TEXT")
        cursor = conn.execute(f"SELECT * FROM {table}")
        names = [d[0] for d in cursor.description]
        updates = []
        for values in cursor:
            row = dict(zip(names, values))
            if not row_problems(table, row, checksums=False):
                updates.append((row_checksum(table, row), *(row[c] for c in KEY_COLUMNS[table])))
        conn.executemany(f"UPDATE {table} SET checksum = ? WHERE {_where(table)}", updates)
        count += len(updates)
    return count


def replace_with_sealed_copy(conn, path: Path, version: int, close_source) -> int:
    """Copy the base open on ``conn`` beside ``path``, seal the copy, replace ``path`` with it.

    The copy (SQLite's backup: a WAL's commits come along) gets :func:`seal_all` and
    ``PRAGMA user_version = version`` in one transaction, is flushed to disk and only then
    renamed over ``path``; ``close_source()`` closes ``conn`` first.  The old file's ``-wal``
    and ``-shm`` are removed before the rename (replayed into the new file they would damage
    it).  On any failure the copy is removed and ``path`` is untouched.  Returns the rows sealed.
    """
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".checksums", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        copy = sqlite3.connect(tmp, isolation_level=None)
        copy.text_factory = decode_text
        try:
            conn.backup(copy)
            wal = copy.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
            copy.execute("PRAGMA journal_mode = DELETE")
            copy.execute("BEGIN IMMEDIATE")
            count = seal_all(copy)
            copy.execute(f"PRAGMA user_version = {int(version)}")
            copy.execute("COMMIT")
            if wal:
                copy.execute("PRAGMA journal_mode = WAL")
        finally:
            copy.close()
        os.chmod(tmp, stat.S_IMODE(path.stat().st_mode))
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        close_source()
        for suffix in ("-wal", "-shm"):
            Path(str(path) + suffix).unlink(missing_ok=True)
        os.replace(tmp, path)
    except BaseException:
        for suffix in ("", "-journal", "-wal", "-shm"):
            Path(str(tmp) + suffix).unlink(missing_ok=True)
        raise
    return count
