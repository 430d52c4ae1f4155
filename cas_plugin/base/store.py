"""The theorem-base file: SQLite schema, validation at open, typed rows, one transaction per write.

The paper's promise (end of Section 1) is that testing a principal-contact set
"need be done only once to establish these properties for all tasks composed
from this model set".  The theorem base is that "once": an SQLite file holding
one row per model (Definition 4) and one per unordered pair of models
(Definition 3), each as JSON, keyed by the SHA-256 of the model's canonical
text plus :data:`~cas_plugin.base.keys.ENGINE_VERSION` (:mod:`cas_plugin.base.keys`).
Model names are only an index onto those hashes, so renaming a model or its file
invalidates nothing while changing an equation does.

This module is one file (:class:`Store`) and where the files are
(:func:`shipped_base_path`, :func:`user_base_path`).  It imports neither SymPy nor
the engine; the read API over the shipped and user bases is
:class:`cas_plugin.base.queries.TheoremBase`, the builder that fills a file is
:mod:`cas_plugin.base.builder`.

Files
-----
The *shipped* base is ``library/theorem_base.sqlite`` (read-only, written only by
``cas-plugin library build``); the *user* base
(``platformdirs.user_data_dir("cas-plugin")/theorem_base.sqlite``, or
``$CAS_PLUGIN_USER_BASE``) receives results computed on demand and is created on
first write.  A writable store uses SQLite's WAL journal with a 60 s busy timeout,
so concurrent writers wait for each other; every write is one ``BEGIN IMMEDIATE``
transaction, so a killed writer leaves either the whole row or nothing.

Rows
----
Each result row has a ``status``: ``ok`` (the result JSON is stored),
``inconclusive`` (the per-test budget ran out; ``reason`` says so), ``error``
(the engine raised; ``reason`` has the message) or ``skipped`` (a pair of
models on different sensor sets, which the builder does not compare; see
:mod:`cas_plugin.base.builder`).  :class:`Entry` is one row whatever its status.

The result JSON is stored with sorted keys and without the ``seconds`` field
(timing has its own column) so that rebuilding gives byte-identical JSON.

Integrity
---------
Each row has a ``checksum`` (schema version 2, :mod:`cas_plugin.base.integrity`) written in
its transaction; reads verify it and the columns against the result JSON, and a damaged row
raises :class:`~cas_plugin.base.integrity.DamagedRowError` instead of being returned.  A
version-1 base is upgraded in place when opened writable, read without checksums when
opened read-only, and upgraded through a copy by :func:`add_checksums`.
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from cas_plugin.base.files import check_header, create_whole
from cas_plugin.base.integrity import (CHECKSUM_TABLES, KEY_COLUMNS, STATUSES, DamagedRowError, damage_text,
                                       decode_text, describe_key, replace_with_sealed_copy, row_problems, seal_all,
                                       seal_row)
from cas_plugin.base.keys import (BACKEND, ENGINE_VERSION, MAX_ORDER, SEED, SETTINGS, normalize_result_json,
                                  rename_models, reverse_given)
from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult
from cas_plugin.errors import TheoremBaseError
from cas_plugin.paths import library_dir

__all__ = [
    "APPLICATION_ID",
    "BASE_FILE",
    "DamagedRowError",
    "Entry",
    "SCHEMA_VERSION",
    "STATUSES",
    "Store",
    "add_checksums",
    "shipped_base_path",
    "user_base_path",
]

SCHEMA_VERSION = 2
"""``PRAGMA user_version`` of the file layout this module writes (2: per-row checksums)."""

_UNSEALED_VERSION = 1  # the layout before checksums: still read, upgraded when written

APPLICATION_ID = 0x43415342  # "CASB": marks the file as a cas-plugin theorem base

BASE_FILE = "theorem_base.sqlite"
"""File name of the shipped and of the user base."""

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE models (
    name TEXT PRIMARY KEY,
    hash TEXT NOT NULL,
    path TEXT,
    title TEXT NOT NULL DEFAULT '',
    sensors TEXT NOT NULL,
    angles TEXT NOT NULL,
    parameters TEXT NOT NULL,
    text TEXT NOT NULL,
    origin TEXT NOT NULL,
    settings TEXT NOT NULL,
    checksum TEXT
);
CREATE INDEX models_hash ON models (hash);
CREATE TABLE conditions (
    name TEXT PRIMARY KEY,
    path TEXT,
    model_a TEXT NOT NULL,
    model_b TEXT NOT NULL,
    given TEXT NOT NULL,
    source TEXT NOT NULL DEFAULT '',
    origin TEXT NOT NULL,
    checksum TEXT
);
CREATE TABLE identifiability (
    hash TEXT PRIMARY KEY,
    engine_version INTEGER NOT NULL,
    model TEXT NOT NULL,
    status TEXT NOT NULL,
    verdict TEXT,
    bounds TEXT,
    certificate TEXT,
    result TEXT,
    reason TEXT,
    budget REAL,
    seconds REAL,
    checksum TEXT
);
CREATE TABLE distinguishability (
    hash_a TEXT NOT NULL,
    hash_b TEXT NOT NULL,
    given TEXT NOT NULL DEFAULT '',
    engine_version INTEGER NOT NULL,
    model_a TEXT NOT NULL,
    model_b TEXT NOT NULL,
    status TEXT NOT NULL,
    verdict TEXT,
    uniform_verdict TEXT,
    bounds TEXT,
    certificate TEXT,
    witness TEXT,
    result TEXT,
    reason TEXT,
    budget REAL,
    seconds REAL,
    checksum TEXT,
    PRIMARY KEY (hash_a, hash_b, given)
);
"""


#: SQLite errors of access (permissions, read-only media), not of a damaged file
_ACCESS_ERRORS = frozenset({"SQLITE_READONLY", "SQLITE_READONLY_DIRECTORY", "SQLITE_CANTOPEN",
                            "SQLITE_PERM", "SQLITE_AUTH"})


def _from_environment(variable: str) -> Path | None:
    value = os.environ.get(variable)
    return Path(value) if value else None


def shipped_base_path() -> Path:
    """Path of the theorem base shipped with the library (``library/theorem_base.sqlite``).

    ``$CAS_PLUGIN_SHIPPED_BASE`` overrides it (used by tests and packagers).

    Examples
    --------
    >>> shipped_base_path().name
    'theorem_base.sqlite'
    """
    return _from_environment("CAS_PLUGIN_SHIPPED_BASE") or library_dir() / BASE_FILE


def user_base_path() -> Path:
    """Path of the per-user theorem base for user models.

    ``$CAS_PLUGIN_USER_BASE`` overrides the platformdirs location
    ``user_data_dir("cas-plugin")/theorem_base.sqlite``.
    """
    path = _from_environment("CAS_PLUGIN_USER_BASE")
    if path is None:
        import platformdirs  # only when a user base is really wanted

        path = Path(platformdirs.user_data_dir("cas-plugin", appauthor=False)) / BASE_FILE
    return path


@dataclass(frozen=True)
class Entry:
    """One stored row: an identifiability (``b is None``) or a distinguishability result.

    Attributes
    ----------
    kind : str
        ``"identifiability"`` or ``"distinguishability"``.
    a, b : str
        Model names as stored (``b`` is ``None`` for identifiability).
    given : str
        Canonical given condition (``""`` for none).
    status : str
        ``ok``, ``inconclusive``, ``error`` or ``skipped``.
    verdict, uniform_verdict : str or None
    reason : str or None
        Why the row is not ``ok``.
    seconds, budget : float or None
        Time taken by the computation and the budget it ran under.
    engine_version : int
    result_json : str or None
        The stored result (deterministic JSON without ``seconds``).
    """

    kind: str
    a: str
    b: str | None
    given: str
    status: str
    verdict: str | None
    uniform_verdict: str | None
    reason: str | None
    seconds: float | None
    budget: float | None
    engine_version: int
    result_json: str | None

    def data(self) -> dict | None:
        """The stored result as plain data under this entry's names, with the stored seconds
        (``None`` unless ``status == "ok"``); see :func:`~cas_plugin.base.keys.rename_models`."""
        if self.status != "ok" or self.result_json is None:
            return None
        data = json.loads(self.result_json)
        keys = ("model",) if self.kind == "identifiability" else ("model_a", "model_b")
        data = rename_models(data, {data.get(k): n for k, n in zip(keys, (self.a, self.b))})
        data.update(zip(keys, (self.a, self.b)), seconds=self.seconds or 0.0)
        return data

    def result(self):
        """The decoded result (``None`` unless ``status == "ok"``), with the stored seconds."""
        data = self.data()
        if data is None:
            return None
        kind = IdentifiabilityResult if self.kind == "identifiability" else DistinguishabilityResult
        return kind.from_dict(data)

    def to_dict(self) -> dict:
        """Plain mapping (the result JSON decoded), for ``--json`` output."""
        out = {k: getattr(self, k) for k in ("kind", "a", "b", "given", "status", "verdict",
                                              "uniform_verdict", "reason", "seconds", "budget",
                                              "engine_version")}
        result = self.result()
        out["result"] = None if result is None else result.to_dict()
        return out


@contextmanager
def _immediate(conn: sqlite3.Connection):
    """One ``BEGIN IMMEDIATE`` transaction: committed at the end, rolled back on any error."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield
        conn.execute("COMMIT")
    except BaseException:
        if conn.in_transaction:
            conn.execute("ROLLBACK")
        raise


def _initialise(conn: sqlite3.Connection) -> None:
    """Write the schema, the meta rows and the file's stamps in one transaction (nothing when
    another process stamped the file meanwhile)."""
    conn.execute("PRAGMA journal_mode = WAL")
    with _immediate(conn):
        if conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID:
            return
        for statement in _SCHEMA.split(";"):
            if statement.strip():
                conn.execute(statement)  # not executescript: it would COMMIT first
        conn.executemany("INSERT INTO meta VALUES (?, ?)", _meta_rows())
        conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")


def _no_schema(conn: sqlite3.Connection) -> bool:
    """True for an SQLite database without a single table, index or view."""
    return conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0] == 0


class Store:
    """One theorem-base file: validation at open, typed reads, one transaction per write.

    Parameters
    ----------
    path : str or Path
    writable : bool
        Open for writing, creating the file and its schema when missing.

    Raises
    ------
    TheoremBaseError
        When the file is missing (read-only), empty, truncated, foreign, of another schema
        version or fails SQLite's quick check.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     s = Store(os.path.join(d, "tb.sqlite"), writable=True)
    ...     s.names(), s.meta()["engine_version"] == str(ENGINE_VERSION)
    ([], True)
    """

    #: seconds between checks for commits by other connections (a cheap PRAGMA)
    INDEX_RECHECK = 0.05

    def __init__(self, path, writable: bool = False):
        self.path = Path(path)
        self.writable = writable
        self._index = None
        self._index_checked = 0.0
        self._data_version = None
        self._sound: dict = {}  # verified index entries: (table, key) -> value, per index
        self.checksums = True  # False: a read-only base of schema version 1
        if self.path.exists() and not self.path.is_file():
            raise TheoremBaseError("not a theorem base file (a directory, device or other "
                                   "non-regular file)", path=self.path)
        if writable and not self.path.exists() and self.path.parent.exists() and \
                not self.path.parent.is_dir():
            raise TheoremBaseError(f"cannot be written: {self.path.parent} is not a folder",
                                   path=self.path)
        try:
            if writable and (not self.path.exists() or self.path.stat().st_size == 0):
                create_whole(self.path, _initialise)
            if not self.path.exists():
                raise TheoremBaseError("no theorem base at this path; build it with "
                                       "`cas-plugin library build`", path=self.path)
            check_header(self.path)
            self.conn = self._connect()
            self.conn.text_factory = decode_text  # damaged UTF-8 reaches the checksum
            self._validate()
        except sqlite3.DatabaseError as exc:
            if getattr(exc, "sqlite_errorname", "") in _ACCESS_ERRORS:
                # permissions, a read-only file system or folder: the file is not damaged
                verb = "cannot be written" if writable else "cannot be opened"
                raise TheoremBaseError(f"{verb} ({exc}); check the permissions of the file "
                                       "and its folder", path=self.path) from None
            raise TheoremBaseError(f"corrupt theorem base ({exc}); rebuild it with "
                                   "`cas-plugin library build --rebuild`", path=self.path) from None
        except OSError as exc:
            verb = "cannot be written" if writable else "cannot open the theorem base"
            raise TheoremBaseError(f"{verb}: {exc.strerror or exc}", path=self.path) from None

    # -- opening ---------------------------------------------------------------------------
    def _connect(self) -> sqlite3.Connection:
        if self.writable:
            conn = sqlite3.connect(self.path, timeout=60, isolation_level=None)
            conn.execute("PRAGMA busy_timeout = 60000")
            return conn
        uri = self.path.resolve().as_uri()
        try:
            conn = sqlite3.connect(f"{uri}?mode=ro", uri=True, isolation_level=None)
            conn.execute("PRAGMA schema_version").fetchone()
            return conn
        except sqlite3.OperationalError:
            # a WAL file in a read-only directory (an installed package) cannot get its -shm;
            # the shipped base is not written while installed, so read it as immutable
            return sqlite3.connect(f"{uri}?mode=ro&immutable=1", uri=True, isolation_level=None)

    def _validate(self) -> None:
        app = self.conn.execute("PRAGMA application_id").fetchone()[0]
        if app == 0 and _no_schema(self.conn):
            # an SQLite file with nothing in it: a creation in place that was interrupted
            # (an earlier cas-plugin created the base in place)
            if not self.writable:
                raise TheoremBaseError("the theorem base is empty (its creation was "
                                       "interrupted); build it with `cas-plugin library build`",
                                       path=self.path)
            _initialise(self.conn)
            return
        if app != APPLICATION_ID:
            raise TheoremBaseError(
                f"a foreign SQLite database (application_id {app:#x}, a theorem base has "
                f"{APPLICATION_ID:#x}); point --base elsewhere or rebuild it with "
                "`cas-plugin library build --rebuild`", path=self.path)
        version = self.conn.execute("PRAGMA user_version").fetchone()[0]
        if version not in (SCHEMA_VERSION, _UNSEALED_VERSION):
            raise TheoremBaseError(
                f"theorem base of schema version {version}, this cas-plugin reads versions "
                f"{_UNSEALED_VERSION} and {SCHEMA_VERSION}; rebuild it with "
                "`cas-plugin library build --rebuild`", path=self.path)
        check = self.conn.execute("PRAGMA quick_check").fetchone()[0]
        if check != "ok":
            check = " ".join(check.split())[:160]
            raise TheoremBaseError(f"corrupt theorem base (quick_check: {check}); rebuild it "
                                   "with `cas-plugin library build --rebuild`", path=self.path)
        if version == _UNSEALED_VERSION:
            if self.writable:
                self._upgrade()
            else:
                self.checksums = False

    def _upgrade(self) -> None:
        """Add the checksums to a writable version-1 base in place, in one transaction (not
        through a copy: a process that has the base open would write to the replaced file)."""
        conn = self.conn
        with _immediate(conn):
            if conn.execute("PRAGMA user_version").fetchone()[0] == _UNSEALED_VERSION:
                seal_all(conn)  # (not when another process upgraded it meanwhile)
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    def close(self) -> None:
        """Close the connection (checkpointing the WAL into the main file when writable)."""
        if self.writable:
            try:
                self.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            except sqlite3.DatabaseError:
                pass  # another connection is reading; SQLite checkpoints later
        self.conn.close()

    # -- reads -----------------------------------------------------------------------------
    def _query(self, sql: str, args=()) -> list[tuple]:
        try:
            return self.conn.execute(sql, args).fetchall()
        except sqlite3.DatabaseError as exc:
            raise TheoremBaseError(f"cannot read the theorem base ({exc}); rebuild it with "
                                   "`cas-plugin library build --rebuild`", path=self.path) from None

    def _rows(self, table: str, where: str = "", args=()):
        """Every column (the checksum too) of the rows of ``table`` matching ``where``, as dicts."""
        sql = f"SELECT * FROM {table}" + (f" WHERE {where}" if where else "")
        try:
            cursor = self.conn.execute(sql, args)
            names = [d[0] for d in cursor.description]
            for values in cursor:
                yield dict(zip(names, values))
        except sqlite3.DatabaseError as exc:
            raise TheoremBaseError(f"cannot read the theorem base ({exc}); rebuild it with "
                                   "`cas-plugin library build --rebuild`", path=self.path) from None

    def _row(self, table: str, where: str, args) -> dict | None:
        """The row matching ``where`` (or ``None``); :class:`DamagedRowError` if it is damaged."""
        for row in list(self._rows(table, where, args)):
            problems = row_problems(table, row, self.checksums)
            if problems:
                raise DamagedRowError(f"{damage_text(table, row, problems)}; the row is not "
                                      "used (a build, or computing the result again, replaces "
                                      "it)", path=self.path, table=table,
                                      key=describe_key(table, row), problems=problems)
            return row
        return None

    def damaged_rows(self) -> list[str]:
        """Every damaged row (checksum, inconsistent columns, unparsable JSON), described."""
        return [damage_text(table, row, problems) for table in CHECKSUM_TABLES
                for row in self._rows(table)
                for problems in [row_problems(table, row, self.checksums)] if problems]

    def meta(self) -> dict[str, str]:
        """The meta table (format, engine version, seed, backend, max order)."""
        return dict(self._query("SELECT key, value FROM meta"))

    def names(self) -> list[str]:
        """Model names, sorted."""
        return [r[0] for r in self._query("SELECT name FROM models ORDER BY name")]

    def condition_names(self) -> list[str]:
        """Names of the stored given-condition files, sorted."""
        return [r[0] for r in self._query("SELECT name FROM conditions ORDER BY name")]

    def _named(self, table: str, name: str, verify: bool) -> dict | None:
        if verify:
            return self._row(table, "name = ?", (name,))
        return next(iter(list(self._rows(table, "name = ?", (name,)))), None)

    def model_info(self, name: str, verify: bool = True) -> dict | None:
        """The model's row (hash, path, title, sensors, angles, parameters, text, origin).

        ``verify=False`` returns a damaged row too (for ``--check``, which reports it).
        """
        row = self._named("models", name, verify)
        return None if row is None else _model_row(row)

    def known_texts(self) -> dict[str, dict]:
        """Model-file text -> its row, for sound rows hashed under the current :data:`SETTINGS`.

        Lets the builder skip parsing (and SymPy) for files that did not change.
        """
        return {row["text"]: _model_row(row) for row in self._rows("models", "settings = ?",
                                                                    (SETTINGS,))
                if not row_problems("models", row, self.checksums)}

    def models(self, verify: bool = True) -> list[dict]:
        """Every model row (as :meth:`model_info`), sorted by name."""
        return [self.model_info(n, verify) for n in self.names()]

    def condition(self, name: str, verify: bool = True) -> dict | None:
        """A stored given condition: name, path, model_a, model_b, given, source, origin."""
        row = self._named("conditions", name, verify)
        keys = ("name", "path", "model_a", "model_b", "given", "source", "origin")
        return None if row is None else {k: row[k] for k in keys}

    def _verdict_index(self) -> tuple[dict, dict, dict]:
        """Names -> hashes and keys -> ``(status, verdict)``, held in memory.

        Verdict queries of a read-only store are dictionary look-ups (a writable store, written
        row by row, queries SQLite instead); each row found is verified once, when first asked
        for (:meth:`_verified`).  The index is rebuilt, at most :attr:`INDEX_RECHECK` seconds
        late, after another connection's commit (``PRAGMA data_version`` changes).
        """
        now = time.monotonic()
        if self._index is not None and now - self._index_checked < self.INDEX_RECHECK:
            return self._index
        self._index_checked = now
        version = self._query("PRAGMA data_version")[0][0]
        if self._index is None or version != self._data_version:
            self._data_version = version
            self._sound = {}
            self._index = (
                dict(self._query("SELECT name, hash FROM models")),
                {h: (st, v) for h, st, v in self._query(
                    "SELECT hash, status, verdict FROM identifiability")},
                {(a, b, g): (st, v) for a, b, g, st, v in self._query(
                    "SELECT hash_a, hash_b, given, status, verdict FROM distinguishability")})
        return self._index

    def _verified(self, table: str, key: tuple, pick):
        """``pick(row)`` of an indexed row, read and verified on the first look-up only."""
        if (table, key) not in self._sound:
            where = " AND ".join(f"{c} = ?" for c in KEY_COLUMNS[table])
            row = self._row(table, where, key)
            self._sound[(table, key)] = None if row is None else pick(row)
        return self._sound[(table, key)]

    def hash_of(self, name: str) -> str | None:
        """Content hash of the model called ``name``."""
        if self.writable:  # written row by row (ensure_*): no index to rebuild after each
            row = self._row("models", "name = ?", (name,))
            return None if row is None else row["hash"]
        if name not in self._verdict_index()[0]:
            return None
        return self._verified("models", (name,), lambda row: row["hash"])

    def identifiability_row(self, digest: str, name: str) -> Entry | None:
        """The identifiability row of the model of hash ``digest``, reported under ``name``."""
        row = self._row("identifiability", "hash = ?", (digest,))
        if row is None:
            return None
        return Entry("identifiability", name, None, "", row["status"], row["verdict"], None,
                     row["reason"], row["seconds"], row["budget"], row["engine_version"],
                     row["result"])

    def _pair(self, hash_a: str, hash_b: str, given: str):
        """``(row, swapped)`` of the pair row in either stored order, or ``(None, False)``."""
        for key, swapped in (((hash_a, hash_b, given), False),
                             ((hash_b, hash_a, reverse_given(given)), True)):
            row = self._row("distinguishability", "hash_a = ? AND hash_b = ? AND given = ?", key)
            if row is not None:
                return row, swapped
        return None, False

    def pair_row(self, hash_a: str, hash_b: str, given: str, name_a: str, name_b: str
                 ) -> Entry | None:
        """The pair row of two hashes in either stored order, with the names in stored order."""
        row, swapped = self._pair(hash_a, hash_b, given)
        if row is None:
            return None
        na, nb = (name_b, name_a) if swapped else (name_a, name_b)
        return Entry("distinguishability", na, nb, row["given"], row["status"], row["verdict"],
                     row["uniform_verdict"], row["reason"], row["seconds"], row["budget"],
                     row["engine_version"], row["result"])

    def verdict_of(self, hash_a: str, hash_b: str | None = None, given: str = ""):
        """``(status, verdict)`` of a stored row (verified), or ``None``."""
        if self.writable:
            row = self._row("identifiability", "hash = ?", (hash_a,)) if hash_b is None \
                else self._pair(hash_a, hash_b, given)[0]
            return None if row is None else (row["status"], row["verdict"])
        _, models, pairs = self._verdict_index()
        pick = lambda row: (row["status"], row["verdict"])  # noqa: E731
        if hash_b is None:
            return self._verified("identifiability", (hash_a,), pick) if hash_a in models else None
        for key in ((hash_a, hash_b, given), (hash_b, hash_a, reverse_given(given))):
            if key in pairs:
                return self._verified("distinguishability", key, pick)
        return None

    def has_identifiability(self, digest: str) -> bool:
        """Whether any row exists for the model hash."""
        return bool(self._query("SELECT 1 FROM identifiability WHERE hash = ?", (digest,)))

    def result_keys(self, verify: bool = True) -> tuple[dict, dict]:
        """All stored hashes and (hash_a, hash_b, given) keys with their status and budget.

        With ``verify`` (what the builder plans from) damaged rows are left out, so a build
        computes them again; ``verify=False`` reads only the key columns.
        """
        if not verify:
            ident = {r[0]: (r[1], r[2]) for r in
                     self._query("SELECT hash, status, budget FROM identifiability")}
            pairs = {(r[0], r[1], r[2]): (r[3], r[4]) for r in
                     self._query("SELECT hash_a, hash_b, given, status, budget "
                                 "FROM distinguishability")}
            return ident, pairs
        sound = lambda table: (r for r in self._rows(table)  # noqa: E731
                               if not row_problems(table, r, self.checksums))
        return ({r["hash"]: (r["status"], r["budget"]) for r in sound("identifiability")},
                {(r["hash_a"], r["hash_b"], r["given"]): (r["status"], r["budget"])
                 for r in sound("distinguishability")})

    def dump_rows(self) -> dict[str, list[tuple]]:
        """Every row of every table except timing and checksum columns, sorted: for comparing."""
        out = {}
        for table in CHECKSUM_TABLES:
            cols = [r[1] for r in self._query(f"PRAGMA table_info({table})")
                    if r[1] not in ("seconds", "checksum")]
            out[table] = sorted(self._query(f"SELECT {', '.join(cols)} FROM {table}"),
                                key=lambda row: tuple("" if v is None else str(v) for v in row))
        return out

    # -- writes (each one transaction) ---------------------------------------------------
    def _write(self, statements, seal=()) -> None:
        """Run ``statements`` and write the checksums of the rows ``seal`` names, atomically.

        ``seal`` holds ``(table, key)`` pairs (the key as in :data:`KEY_COLUMNS`).
        """
        if not self.writable:
            raise TheoremBaseError("the theorem base is open read-only", path=self.path)
        conn = self.conn
        try:
            with _immediate(conn):
                for sql, args in statements:
                    conn.execute(sql, args)
                for table, key in seal:
                    seal_row(conn, table, key)
        except sqlite3.DatabaseError as exc:
            raise TheoremBaseError(f"cannot write the theorem base ({exc})",
                                   path=self.path) from None

    def _put(self, table: str, values: dict, before=()) -> None:
        """``INSERT OR REPLACE`` one row (columns by name) and seal it, after ``before``."""
        sql = (f"INSERT OR REPLACE INTO {table} ({', '.join(values)}) "
               f"VALUES ({', '.join('?' * len(values))})")
        key = tuple(values[c] for c in KEY_COLUMNS[table])
        self._write([*before, (sql, tuple(values.values()))], seal=[(table, key)])

    def put_meta(self) -> None:
        """Record the current engine version and settings in the meta table."""
        if self.meta() != dict(_meta_rows()):
            self._write([("INSERT OR REPLACE INTO meta VALUES (?, ?)", row)
                         for row in _meta_rows()])

    def put_model(self, *, name, digest, path, title, sensors, angles, parameters, text,
                  origin) -> None:
        """Insert or update a model's index row."""
        self._put("models", {"name": name, "hash": digest, "path": path, "title": title or "",
                             "sensors": json.dumps(list(sensors)),
                             "angles": json.dumps(list(angles)),
                             "parameters": json.dumps(list(parameters)), "text": text,
                             "origin": origin, "settings": SETTINGS})

    def put_condition(self, *, name, path, model_a, model_b, given, source, origin) -> None:
        """Insert or update a given-condition row."""
        self._put("conditions", {"name": name, "path": path, "model_a": model_a,
                                 "model_b": model_b, "given": given, "source": source or "",
                                 "origin": origin})

    def put_identifiability(self, digest: str, model: str, outcome: Mapping) -> None:
        """Store a worker outcome (see :func:`cas_plugin.base.outcome.run_payload`) for a model hash."""
        result, seconds, verdict, bounds, cert = _unpack(outcome)
        if result is not None:
            data = json.loads(result)
            verdict = data["verdict"]
            bounds, cert = json.dumps(data["bounds"], sort_keys=True), json.dumps(
                data["certificate"])
        self._put("identifiability", {
            "hash": digest, "engine_version": ENGINE_VERSION, "model": model,
            "status": outcome["status"], "verdict": verdict, "bounds": bounds,
            "certificate": cert, "result": result, "reason": outcome.get("reason"),
            "budget": outcome.get("budget"), "seconds": seconds})

    def put_pair(self, hash_a: str, hash_b: str, given: str, model_a: str, model_b: str,
                 outcome: Mapping) -> None:
        """Store a worker outcome for the ordered pair ``(hash_a, hash_b)`` under ``given``."""
        result, seconds, verdict, bounds, cert = _unpack(outcome)
        uniform = witness = None
        if result is not None:
            data = json.loads(result)
            verdict, uniform = data["verdict"], data["uniform_verdict"]
            bounds = json.dumps(data["bounds"], sort_keys=True)
            cert = json.dumps(data["certificate"], sort_keys=True)
            witness = None if data["witness"] is None else json.dumps(data["witness"],
                                                                      sort_keys=True)
        self._put("distinguishability", {
            "hash_a": hash_a, "hash_b": hash_b, "given": given,
            "engine_version": ENGINE_VERSION, "model_a": model_a, "model_b": model_b,
            "status": outcome["status"], "verdict": verdict, "uniform_verdict": uniform,
            "bounds": bounds, "certificate": cert, "witness": witness, "result": result,
            "reason": outcome.get("reason"), "budget": outcome.get("budget"),
            "seconds": seconds},
            before=[("DELETE FROM distinguishability WHERE hash_a = ? AND hash_b = ? AND "
                     "given = ?", (hash_b, hash_a, reverse_given(given)))])

    def prune(self, keep_models, keep_conditions, origin: str = "build") -> int:
        """Drop index rows of ``origin`` not kept, then results no model refers to.

        Returns the number of rows deleted.
        """
        keep_models, keep_conditions = set(keep_models), set(keep_conditions)
        gone_m = [n for (n, o) in self._query("SELECT name, origin FROM models")
                  if o == origin and n not in keep_models]
        gone_c = [n for (n, o) in self._query("SELECT name, origin FROM conditions")
                  if o == origin and n not in keep_conditions]
        statements = [("DELETE FROM models WHERE name = ?", (n,)) for n in gone_m]
        statements += [("DELETE FROM conditions WHERE name = ?", (n,)) for n in gone_c]
        live = "(SELECT hash FROM models)"
        counts = "SELECT (SELECT COUNT(*) FROM identifiability) + " \
                 "(SELECT COUNT(*) FROM distinguishability)"
        before = self._query(counts)[0][0]
        statements += [(f"DELETE FROM identifiability WHERE hash NOT IN {live}", ()),
                       (f"DELETE FROM distinguishability WHERE hash_a NOT IN {live} "
                        f"OR hash_b NOT IN {live}", ())]
        self._write(statements)
        return len(gone_m) + len(gone_c) + before - self._query(counts)[0][0]


def _meta_rows() -> list[tuple[str, str]]:
    return sorted({"format": "cas-plugin theorem base", "engine_version": str(ENGINE_VERSION),
                   "seed": str(SEED), "backend": BACKEND, "max_order": str(MAX_ORDER)}.items())


_MODEL_KEYS = ("name", "hash", "path", "title", "sensors", "angles", "parameters", "text",
               "origin")


def _model_row(row: Mapping) -> dict:
    """The model fields of a ``models`` row, the JSON lists decoded (``None`` if they do not parse)."""
    info = {key: row[key] for key in _MODEL_KEYS}
    for key in ("sensors", "angles", "parameters"):
        try:
            info[key] = json.loads(info[key])
        except (TypeError, ValueError):
            info[key] = None  # a damaged row read with verify=False (``--check`` reports it)
    return info


def _unpack(outcome: Mapping):
    """(normalized result JSON or None, seconds, verdict, bounds, certificate) of an outcome."""
    status = outcome["status"]
    if status not in STATUSES:
        raise ValueError(f"unknown row status {status!r}")
    if status == "ok":
        result, seconds = normalize_result_json(outcome["result"])
        return result, seconds, None, None, None
    verdict = "inconclusive" if status == "inconclusive" else None
    return None, outcome.get("seconds"), verdict, None, None


def add_checksums(path) -> int:
    """Give a theorem base of schema version 1 its checksums; the number of rows sealed.

    A sealed copy replaces the file in one ``os.replace``, so the base is never half-written
    (:func:`cas_plugin.base.integrity.replace_with_sealed_copy`; rows whose columns contradict
    their result JSON stay unsealed, i.e. damaged).  A base with checksums is left untouched
    (``0``): running it twice changes nothing.  Nothing else may write the base meanwhile
    (``cas-plugin library build --add-checksums`` holds the build lock).

    Raises
    ------
    TheoremBaseError
        The file is missing, foreign, corrupt or cannot be written.
    """
    path = Path(path)
    source = Store(path)  # validated: header, application id, schema version, quick_check
    try:
        if source.checksums:
            return 0
        return replace_with_sealed_copy(source.conn, path, SCHEMA_VERSION, source.close)
    except (sqlite3.DatabaseError, OSError) as exc:
        if isinstance(exc, TheoremBaseError):
            raise
        raise TheoremBaseError(f"cannot add checksums ({exc})", path=path) from None
    finally:
        source.close()
