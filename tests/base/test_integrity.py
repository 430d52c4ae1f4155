"""Integrity of stored rows (issue 17, "Integrity gaps"): checksums, verdict columns, migration.

SQLite's ``quick_check`` passes a row whose values were changed; these tests change values with
plain ``sqlite3`` (as a bit flip on disk or a hand edit would) and check that the store never
returns such a row, names the file, table and key, that ``library build --check`` reports it,
that bases without checksums are upgraded, and that a damaged user base does not stop queries
of shipped models.

The model set is two planar models of one sensor set (``tiny``, ``linear``): two
identifiability rows and one pair, computed in a few seconds.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from cas_plugin.base.builder import build, check
from cas_plugin.base.integrity import CHECKSUM_TABLES, DamagedRowError, canonical_row, row_checksum
from cas_plugin.base.keys import model_hash
from cas_plugin.base.queries import TheoremBase
from cas_plugin.base.store import SCHEMA_VERSION, Store, add_checksums
from cas_plugin.errors import TheoremBaseError
from cas_plugin.model.contact_model import load_model

ROOT = Path(__file__).resolve().parents[2]
TINY = """\
name: tiny
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1**2*x + y - p2"
"""
LINEAR = """\
name: linear
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*x + y - p2"
"""


def cli(*args, env=None):
    full = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    return subprocess.run([sys.executable, "-m", "cas_plugin.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, env=full, timeout=300)


@pytest.fixture(scope="module")
def models_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("models")
    (d / "tiny.yaml").write_text(TINY)
    (d / "linear.yaml").write_text(LINEAR)
    return d


@pytest.fixture(scope="module")
def built(models_dir, tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("base") / "tb.sqlite"
    summary = build([models_dir], base, jobs=1, progress=False)
    assert (summary.computed, summary.ok) == (3, 3)
    return base


@pytest.fixture
def base(built, tmp_path) -> Path:
    """A fresh copy of the built base, to damage."""
    shutil.copy(built, tmp_path / "tb.sqlite")
    return tmp_path / "tb.sqlite"


def digest(models_dir, name) -> str:
    return model_hash(load_model(models_dir / f"{name}.yaml"))


def execute(path, sql, args=()) -> None:
    conn = sqlite3.connect(path)
    try:
        conn.execute(sql, args)
        conn.commit()
    finally:
        conn.close()


def flip_result_bytes(path, key: str, byte: int = 0x01) -> None:
    """XOR bytes in the middle of the stored result JSON of the identifiability row ``key``."""
    conn = sqlite3.connect(path)
    try:
        data = bytearray(conn.execute("SELECT CAST(result AS BLOB) FROM identifiability "
                                      "WHERE hash = ?", (key,)).fetchone()[0])
        middle = len(data) // 2
        for i in range(middle, middle + 4):
            data[i] ^= byte
        conn.execute("UPDATE identifiability SET result = CAST(? AS TEXT) WHERE hash = ?",
                     (bytes(data), key))
        conn.commit()
        assert conn.execute("PRAGMA quick_check").fetchone()[0] == "ok"  # the gap closed here
    finally:
        conn.close()


def reseal(path, table: str, where: str, args) -> None:
    """Recompute a row's checksum as a careless writer would: only the column checks remain."""
    conn = sqlite3.connect(path)
    try:
        cursor = conn.execute(f"SELECT * FROM {table} WHERE {where}", args)
        names = [d[0] for d in cursor.description]
        row = dict(zip(names, cursor.fetchone()))
        conn.execute(f"UPDATE {table} SET checksum = ? WHERE {where}",
                     (row_checksum(table, row), *args))
        conn.commit()
    finally:
        conn.close()


def answers(path) -> dict:
    with TheoremBase.open(path) as tb:
        out = {name: tb.identifiability(name).to_dict() for name in tb.names()}
        out["pair"] = tb.distinguishability("tiny", "linear").to_dict()
        out["verdicts"] = [tb.verdict("tiny"), tb.verdict("linear"), tb.verdict("tiny", "linear")]
    for d in out.values():
        if isinstance(d, dict):
            d.pop("seconds", None)
    return out


def strip_checksums(path) -> None:
    """Turn a base into one of schema version 1 (every base built before checksums)."""
    conn = sqlite3.connect(path)
    try:
        for table in CHECKSUM_TABLES:
            conn.execute(f"ALTER TABLE {table} DROP COLUMN checksum")
        conn.execute("PRAGMA user_version = 1")
        conn.commit()
    finally:
        conn.close()


def dump(path) -> dict:
    store = Store(path)
    try:
        return store.dump_rows()
    finally:
        store.close()


def checksums(path) -> dict:
    conn = sqlite3.connect(f"{Path(path).as_uri()}?mode=ro", uri=True)
    try:
        return {t: sorted(r[0] for r in conn.execute(f"SELECT checksum FROM {t}"))
                for t in CHECKSUM_TABLES}
    finally:
        conn.close()


# -- the checksum itself ---------------------------------------------------------------------

def test_checksum_is_canonical_and_sees_every_column():
    row = {"hash": "h", "status": "ok", "budget": 30.0, "result": "{}", "seconds": None}
    same = dict(reversed(list(row.items())))  # another column order
    assert row_checksum("identifiability", row) == row_checksum("identifiability", same)
    assert row_checksum("identifiability", row) == row_checksum(
        "identifiability", {**row, "checksum": "anything"})
    for change in ({"budget": 30}, {"budget": 30.000000000000004}, {"result": "{ }"},
                   {"seconds": 0.0}, {"extra": None}):
        assert row_checksum("identifiability", {**row, **change}) != row_checksum(
            "identifiability", row), change
    assert row_checksum("distinguishability", row) != row_checksum("identifiability", row)
    # length prefixes: moving text from one column to the next changes the serialisation
    assert canonical_row("t", {"a": "xy", "b": "z"}) != canonical_row("t", {"a": "x", "b": "yz"})


def test_rows_are_written_with_their_checksum(built):
    store = Store(built)
    try:
        assert store.checksums and store.damaged_rows() == []
    finally:
        store.close()
    conn = sqlite3.connect(built)
    try:
        assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        for table in CHECKSUM_TABLES:
            cursor = conn.execute(f"SELECT * FROM {table}")
            names = [d[0] for d in cursor.description]
            for values in cursor:
                row = dict(zip(names, values))
                assert row["checksum"] == row_checksum(table, row), (table, row)
    finally:
        conn.close()


# -- (a) bytes flipped inside a stored result ---------------------------------------------------

@pytest.mark.parametrize("byte", [0x01, 0x80], ids=["ascii", "invalid-utf8"])
def test_flipped_bytes_in_a_result_are_a_checksum_mismatch(built, base, models_dir, byte):
    key = digest(models_dir, "tiny")
    flip_result_bytes(base, key, byte)
    with TheoremBase.open(base) as tb:
        for query in (lambda: tb.identifiability("tiny"), lambda: tb.entry("tiny"),
                      lambda: tb.verdict("tiny")):
            with pytest.raises(DamagedRowError, match="checksum mismatch") as info:
                query()
            message = str(info.value)
            assert str(base) in message and "table identifiability" in message
            assert key in message and "model tiny" in message
            assert isinstance(info.value, TheoremBaseError)
            assert (info.value.table, info.value.path) == ("identifiability", str(base))
        # the other rows are sound and still answer
        assert tb.identifiability("linear").verdict.value == "globally_identifiable"
        assert tb.verdict("tiny", "linear") == answers(built)["verdicts"][2]
    proc = cli("library", "query", "tiny", "--base", base)
    assert proc.returncode == 2 and "checksum mismatch" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    proc = cli("library", "build", "--check", "--base", base, "--models", models_dir)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert f"damaged row in table identifiability, hash {key} (model tiny): checksum " \
           "mismatch" in proc.stdout
    assert "up to date" not in proc.stdout
    # a build counts the damaged row as missing: it computes it again and the base is whole
    summary = build([models_dir], base, progress=False)
    assert summary.computed == 1 and check([models_dir], base) == []
    assert answers(base) == answers(built)


def test_a_damaged_model_row_is_reported_not_followed(base, models_dir):
    """A models row pointing a name at another hash would answer with another model's result."""
    execute(base, "UPDATE models SET hash = ? WHERE name = 'tiny'", (digest(models_dir, "linear"),))
    with TheoremBase.open(base) as tb:
        with pytest.raises(DamagedRowError, match="table models, model tiny: checksum mismatch"):
            tb.identifiability("tiny")
    problems = check([models_dir], base)
    assert any(p.startswith("damaged row in table models, model tiny") for p in problems)


# -- (b) a verdict column that disagrees with the result JSON -----------------------------------

def test_a_changed_verdict_column_is_detected(base, models_dir):
    key = digest(models_dir, "tiny")
    execute(base, "UPDATE identifiability SET verdict = 'globally_identifiable' WHERE hash = ?",
            (key,))
    with TheoremBase.open(base) as tb:
        with pytest.raises(DamagedRowError, match="checksum mismatch") as info:
            tb.verdict("tiny")  # the fast path reads only the columns: it must verify too
        assert "verdict column 'globally_identifiable' but the result JSON says " \
               "'locally_identifiable'" in str(info.value)
    # with a recomputed checksum only the cross-check is left, and it is enough
    reseal(base, "identifiability", "hash = ?", (key,))
    with TheoremBase.open(base) as tb:
        with pytest.raises(DamagedRowError, match="verdict column") as info:
            tb.verdict("tiny")
        assert "checksum" not in str(info.value)
    problems = check([models_dir], base)
    assert [p for p in problems if p.startswith("damaged")] == [
        f"damaged row in table identifiability, hash {key} (model tiny): verdict column "
        "'globally_identifiable' but the result JSON says 'locally_identifiable'"]


def test_a_changed_pair_verdict_is_detected_in_a_writable_store(base, models_dir):
    execute(base, "UPDATE distinguishability SET uniform_verdict = 'indistinguishable'")
    conn = sqlite3.connect(base)
    keys = conn.execute("SELECT hash_a, hash_b, given FROM distinguishability").fetchall()
    conn.close()
    reseal(base, "distinguishability", "hash_a = ? AND hash_b = ? AND given = ?", keys[0])
    with TheoremBase.open(base, writable=True) as tb:  # writable: SQLite, not the index
        with pytest.raises(DamagedRowError, match="table distinguishability") as info:
            tb.verdict("linear", "tiny")
        assert "uniform_verdict column 'indistinguishable'" in str(info.value)
        assert "models linear vs tiny" in str(info.value) or "models tiny vs linear" in str(
            info.value)
        with pytest.raises(DamagedRowError):
            tb.distinguishability("tiny", "linear")


# -- (c) status ok without a result -----------------------------------------------------------

def test_status_ok_with_a_null_result_is_detected(base, models_dir):
    key = digest(models_dir, "linear")
    execute(base, "UPDATE identifiability SET result = NULL WHERE hash = ?", (key,))
    reseal(base, "identifiability", "hash = ?", (key,))
    with TheoremBase.open(base) as tb:
        with pytest.raises(DamagedRowError, match="status ok with no result"):
            tb.identifiability("linear")
    proc = cli("library", "build", "--check", "--json", "--base", base, "--models", models_dir)
    assert proc.returncode == 1
    assert f"hash {key} (model linear): status ok with no result" in proc.stdout
    execute(base, "UPDATE identifiability SET result = '{not json' WHERE hash = ?", (key,))
    assert any("the result JSON does not parse" in p for p in check([models_dir], base))


# -- (d) bases without checksums ----------------------------------------------------------------

def test_a_base_without_checksums_is_read_and_upgraded(built, base, models_dir):
    before = answers(built)
    strip_checksums(base)
    store = Store(base)  # read-only: read as before, without checksums
    try:
        assert not store.checksums and store.damaged_rows() == []
    finally:
        store.close()
    assert answers(base) == before
    command = f"cas-plugin library build --add-checksums --base {base}"
    assert check([models_dir], base) == [
        f"no checksums: run `{command}` (the base was built before rows had checksums; "
        "nothing is recomputed)"]
    proc = cli("library", "build", "--check", "--base", base, "--models", models_dir)
    assert proc.returncode == 1 and f"no checksums: run `{command}`" in proc.stdout

    proc = cli(*command.split()[1:])
    assert proc.returncode == 0 and "checksums added to 5 rows" in proc.stderr, proc.stderr
    assert answers(base) == before
    assert check([models_dir], base) == []
    assert checksums(base) == checksums(built)  # the same as rows written with checksums
    assert dump(base) == dump(built)
    data = base.read_bytes()
    assert add_checksums(base) == 0 and base.read_bytes() == data  # twice: nothing changes
    proc = cli(*command.split()[1:])
    assert proc.returncode == 0 and "has checksums already" in proc.stderr
    assert base.read_bytes() == data
    assert not [p for p in base.parent.iterdir() if ".checksums" in p.name]  # no copy left


def test_a_writable_base_without_checksums_is_upgraded_on_open(built, base):
    strip_checksums(base)
    TheoremBase.open(base, writable=True).close()
    conn = sqlite3.connect(base)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    conn.close()
    assert checksums(base) == checksums(built)


def test_upgrading_does_not_seal_a_row_that_is_already_inconsistent(base, models_dir):
    strip_checksums(base)
    key = digest(models_dir, "tiny")
    execute(base, "UPDATE identifiability SET verdict = 'unidentifiable' WHERE hash = ?", (key,))
    with TheoremBase.open(base) as tb:  # without checksums the columns are still checked
        with pytest.raises(DamagedRowError, match="verdict column 'unidentifiable'"):
            tb.verdict("tiny")
    assert add_checksums(base) == 4  # 2 models, 2 identifiability rows, 1 pair: one left out
    problems = check([models_dir], base)
    assert len(problems) == 1 and problems[0].startswith(
        f"damaged row in table identifiability, hash {key} (model tiny): no checksum")
    assert build([models_dir], base, progress=False).computed == 1  # and a build mends it
    assert check([models_dir], base) == []


def test_the_shipped_base_upgrades_cleanly(tmp_path):
    """What `cas-plugin library build --add-checksums` does to library/theorem_base.sqlite."""
    copy = tmp_path / "shipped.sqlite"
    shutil.copy(ROOT / "library" / "theorem_base.sqlite", copy)
    with TheoremBase.open(copy) as tb:
        names = tb.names()[:: max(1, len(tb.names()) // 20)]
        before = [tb.verdict(n) for n in names] + [tb.verdict("paper-A", "paper-B")]
    add_checksums(copy)
    store = Store(copy)
    try:
        assert store.checksums and store.damaged_rows() == []
    finally:
        store.close()
    with TheoremBase.open(copy) as tb:
        assert [tb.verdict(n) for n in names] + [tb.verdict("paper-A", "paper-B")] == before
    digest_before = hashlib.sha256(copy.read_bytes()).hexdigest()
    assert add_checksums(copy) == 0
    assert hashlib.sha256(copy.read_bytes()).hexdigest() == digest_before


# -- (e) a damaged user base and the shipped base ---------------------------------------------

def _layered(shipped, user):
    return TheoremBase.layered(shipped=shipped, user=user)


def test_a_damaged_user_row_does_not_break_shipped_queries(built, models_dir, tmp_path):
    tiny, linear = digest(models_dir, "tiny"), digest(models_dir, "linear")
    shipped, user = tmp_path / "shipped.sqlite", tmp_path / "user.sqlite"
    shutil.copy(built, shipped)
    shutil.copy(built, user)
    # the shipped base does not know `linear`: only the user base answers for it
    for sql, args in (("DELETE FROM models WHERE name = 'linear'", ()),
                      ("DELETE FROM identifiability WHERE hash = ?", (linear,)),
                      ("DELETE FROM distinguishability", ())):
        execute(shipped, sql, args)
    # the user base holds a damaged copy of the shipped model's rows
    flip_result_bytes(user, tiny)
    execute(user, "UPDATE models SET title = 'edited' WHERE name = 'tiny'")
    expected = answers(built)["tiny"]
    with _layered(shipped, user) as tb:
        got = tb.identifiability("tiny").to_dict()
        got.pop("seconds")
        assert got == expected and tb.verdict("tiny") == "locally_identifiable"
        assert tb.model_info("tiny")["base"] == str(shipped)
        # one damaged row does not discard the user base: its sound rows answer
        assert tb.identifiability("linear").verdict.value == "globally_identifiable"
        assert tb.verdict("tiny", "linear") == answers(built)["verdicts"][2]
        assert not [w for w in tb.warnings if "damaged" in w]
    env = {"CAS_PLUGIN_SHIPPED_BASE": str(shipped), "CAS_PLUGIN_USER_BASE": str(user)}
    proc = cli("library", "query", "tiny", env=env)
    assert proc.returncode == 0 and proc.stdout.startswith("tiny: locally_identifiable"), \
        proc.stderr
    # a damaged row of a user-only model: listed as damaged, the rest still answers
    flip_result_bytes(user, linear)
    proc = cli("library", "list", env=env)
    assert proc.returncode == 0, proc.stderr
    line, = [x for x in proc.stdout.splitlines() if x.startswith("linear")]
    assert "damaged row" in line and "checksum mismatch" in proc.stderr
    assert "tiny" in proc.stdout and "locally_identifiable" in proc.stdout
    proc = cli("library", "query", "tiny", "linear", env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split(":")[0] in ("tiny vs linear", "linear vs tiny"), proc.stdout


def test_a_damaged_row_falls_back_to_another_layer_or_is_computed_again(built, models_dir,
                                                                          tmp_path):
    linear = digest(models_dir, "linear")
    shipped, user = tmp_path / "shipped.sqlite", tmp_path / "user.sqlite"
    shutil.copy(built, shipped)
    shutil.copy(built, user)
    flip_result_bytes(shipped, linear)  # the shipped row is damaged, the user's is sound
    with _layered(shipped, user) as tb:
        assert tb.identifiability("linear").verdict.value == "globally_identifiable"
        warning, = [w for w in tb.warnings if "checksum mismatch" in w]
        assert str(shipped) in warning and f"answered from {user}" in warning
    flip_result_bytes(user, linear)  # now no layer has a sound row
    with _layered(shipped, user) as tb:
        with pytest.raises(DamagedRowError, match="checksum mismatch") as info:
            tb.identifiability("linear")
        assert str(shipped) in str(info.value)
        model = load_model(models_dir / "linear.yaml")
        assert tb.ensure_identifiability(model).verdict.value == "globally_identifiable"
        assert tb.engine_calls == 1
        assert any("computing it again" in w for w in tb.warnings)
    store = Store(user)
    try:  # the user's damaged row was replaced by the new one
        assert store.damaged_rows() == []
    finally:
        store.close()
    with _layered(shipped, user) as tb:
        assert tb.identifiability("linear").verdict.value == "globally_identifiable"
