"""The theorem base: store, builder, query path, safety (issue 4).

Most tests share one small model set: paper models A and B (planar, paper
eqs. 12-13) and a hand-checkable planar model ``tiny`` (``p1**2*x + y - p2``:
the coefficients give ``p1**2`` and ``p2``, so p1 is known up to sign and p2
exactly: locally identifiable with two solutions).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cas_plugin.base.builder import build, check
from cas_plugin.base import executors
from cas_plugin.base.executors import compute_outcome, dask_task
from cas_plugin.base.keys import model_hash
from cas_plugin.base.outcome import run_payload
from cas_plugin.base.queries import TheoremBase
from cas_plugin.base.records import discover, model_record
from cas_plugin.base.store import Store
from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.results import Distinguishability, Identifiability
from cas_plugin.errors import BudgetExceededError, ModelError, TheoremBaseError
from cas_plugin.model.contact_model import load_model, model_from_mapping

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "library" / "paper"
TINY = """\
name: tiny
title: A hand-checkable planar model
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1**2*x + y - p2"
"""
N_TESTS = 6  # 3 identifiability + 3 pairs of the small set
LINEAR = {"name": "linear", "sensors": ["theta", "x", "y"], "angles": ["theta"],
          "parameters": ["p1", "p2"], "equations": ["p1*x + y - p2"]}  # globally identifiable


def _env(**extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.update(extra)
    return env


def cli(*args, env=None, check_rc=None):
    proc = subprocess.run([sys.executable, "-m", "cas_plugin.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, env=env or _env(),
                          timeout=300)
    if check_rc is not None:
        assert proc.returncode == check_rc, proc.stderr
    return proc


def result_rows(base) -> dict:
    store = Store(base)
    try:
        rows = store.dump_rows()
    finally:
        store.close()
    return rows


def without_seconds(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "seconds"}


@pytest.fixture(scope="module")
def models_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("models")
    for name in ("A.yaml", "B.yaml"):
        shutil.copy(PAPER / name, d / name)
    (d / "tiny.yaml").write_text(TINY)
    return d


@pytest.fixture(scope="module")
def built(models_dir, tmp_path_factory):
    base = tmp_path_factory.mktemp("base") / "tb.sqlite"
    summary = build([models_dir], base, jobs=2, progress=False)
    return base, summary


# -- hashing ---------------------------------------------------------------------------

def test_hash_is_stable_across_processes_and_hash_seeds():
    code = ("import json; from pathlib import Path; from cas_plugin.model.contact_model import load_model; "
            "from cas_plugin.base.keys import model_hash; "
            f"print(json.dumps({{p.name: model_hash(load_model(p)) for p in "
            f"sorted(Path({str(PAPER)!r}).glob('[A-D]*.yaml'))}}))")
    outs = [json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                      text=True, check=True, env=_env(PYTHONHASHSEED=seed),
                                      cwd=ROOT).stdout) for seed in ("1", "2")]
    here = {p.name: model_hash(load_model(p)) for p in sorted(PAPER.glob("[A-D]*.yaml"))}
    assert outs[0] == outs[1] == here
    assert len(set(here.values())) == 5


def test_hash_ignores_names_and_sees_equations():
    data = {"name": "a", "title": "t", "sensors": ["x", "y"], "parameters": ["p", "q"],
            "equations": ["p*x + q*y - 1"]}
    h = model_hash(model_from_mapping(data))
    assert model_hash(model_from_mapping({**data, "name": "b", "title": "other"})) == h
    # the same polynomial written differently expands to the same canonical text
    assert model_hash(model_from_mapping({**data, "equations": ["q*y + x*p - 1"]})) == h
    assert model_hash(model_from_mapping({**data, "equations": ["p*x + q*y - 2"]})) != h
    assert model_hash(model_from_mapping({**data, "known": ["q"]})) != h


# -- build and query ---------------------------------------------------------------------

def test_build_stores_every_model_and_pair(built):
    base, summary = built
    assert (summary.models, summary.computed, summary.ok, summary.errors) == (3, N_TESTS,
                                                                              N_TESTS, 0)
    with TheoremBase.open(base) as tb:
        assert tb.names() == ["paper-A", "paper-B", "tiny"]
        assert list(tb) == tb.names()
        tiny = tb.identifiability("tiny")
        # hand derivation: a_x = p1**2 and a_0, a_y give p2 -> p1 = +-p1_hat, p2 unique
        assert tiny.verdict is Identifiability.LOCALLY
        assert (tiny.solutions, tiny.real_solutions) == (2, 2)
        assert tiny.parameters["p1"] is Identifiability.LOCALLY
        assert tiny.parameters["p2"] is Identifiability.GLOBALLY
        assert tb.identifiability("paper-A").verdict is Identifiability.GLOBALLY
        ab = tb.distinguishability("paper-A", "paper-B")
        # paper Example 1: vertex-edge and edge-vertex contacts are distinguishable
        assert ab.verdict is Distinguishability.DISTINGUISHABLE
        assert ab.seconds > 0  # timing comes back from its own column
        assert tb.engine_calls == 0


def test_stored_results_equal_a_fresh_computation(built, models_dir):
    base, _ = built
    a, b = load_model(models_dir / "A.yaml"), load_model(models_dir / "B.yaml")
    with TheoremBase.open(base) as tb:
        stored_id = tb.identifiability("paper-A").to_dict()
        stored_pair = tb.distinguishability("paper-B", "paper-A")  # stored as (A, B)
    assert without_seconds(stored_id) == without_seconds(identifiability(a).to_dict())
    assert stored_pair.model_a == "paper-A"
    assert without_seconds(stored_pair.to_dict()) == without_seconds(
        distinguishability(a, b).to_dict())


def test_rebuild_gives_byte_identical_results(built, models_dir, tmp_path):
    base, _ = built
    copy = tmp_path / "tb.sqlite"
    shutil.copy(base, copy)
    summary = build([models_dir], copy, jobs=1, rebuild=True, progress=False)
    assert summary.computed == N_TESTS and summary.settled == 0
    assert result_rows(copy) == result_rows(base)  # includes the result JSON, byte for byte
    assert not (tmp_path / "tb.sqlite.rebuild").exists()


def test_rename_keeps_results_and_an_edited_equation_invalidates(built, models_dir, tmp_path):
    base, _ = built
    copy = tmp_path / "tb.sqlite"
    shutil.copy(base, copy)
    moved = tmp_path / "moved"
    shutil.copytree(models_dir, moved)
    (moved / "A.yaml").rename(moved / "renamed-file.yaml")
    assert check([moved], copy) == []
    summary = build([moved], copy, progress=False)
    assert summary.computed == 0 and summary.settled == N_TESTS
    # renaming the model itself re-indexes the name onto the same results
    text = (moved / "tiny.yaml").read_text()
    (moved / "tiny.yaml").write_text(text.replace("name: tiny", "name: tiny2"))
    assert any("tiny2" in p for p in check([moved], copy))
    assert build([moved], copy, progress=False, prune=True).computed == 0
    with TheoremBase.open(copy) as tb:
        assert "tiny" not in tb and tb.identifiability("tiny2").model == "tiny2"
    # an edited equation is a new model: its identifiability and its two pairs are computed
    (moved / "tiny.yaml").write_text(text.replace("p1**2*x", "p1*x").replace(
        "name: tiny", "name: tiny2"))
    problems = check([moved], copy)
    assert any("tiny2" in p and "changed" in p for p in problems)
    summary = build([moved], copy, progress=False, prune=True)
    assert summary.computed == 3 and summary.pruned == 3  # old rows of the old tiny dropped
    with TheoremBase.open(copy) as tb:
        # a_x = p1 now fixes p1 itself: one solution
        edited = tb.identifiability("tiny2")
        assert edited.verdict is Identifiability.GLOBALLY and edited.solutions == 1
    assert check([moved], copy) == []


def test_check_command_exit_codes(built, models_dir, tmp_path):
    base, _ = built
    cli("library", "build", "--check", "--base", base, "--models", models_dir, check_rc=0)
    extra = tmp_path / "models"
    shutil.copytree(models_dir, extra)
    shutil.copy(PAPER / "Cprime.yaml", extra / "Cprime.yaml")
    proc = cli("library", "build", "--check", "--base", base, "--models", extra, check_rc=1)
    assert "paper-Cprime" in proc.stdout
    proc = cli("library", "build", "--check", "--base", tmp_path / "missing.sqlite",
               "--models", models_dir, check_rc=1)
    assert "no theorem base" in proc.stdout


HEAVY = ("sympy", "flint", "yaml")


def _fresh_interpreter(code: str):
    code += f"\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT, env=_env()).stdout.splitlines()
    return [json.loads(line) for line in out]


def test_api_query_never_imports_sympy(built):
    base, _ = built
    out = _fresh_interpreter(f"""
import json, os, sys, time
from cas_plugin.base.queries import TheoremBase
with TheoremBase.open({str(base)!r}) as tb:
    print(json.dumps([tb.identifiability("tiny").verdict.value,
                      tb.distinguishability("paper-A", "tiny").verdict.value,
                      tb.verdict("paper-A", "paper-B"), list(tb)]))
""")
    assert out == [["locally_identifiable", "distinguishable", "distinguishable",
                    ["paper-A", "paper-B", "tiny"]], []]


def test_cli_query_never_imports_sympy(built):
    """``cas-plugin library query`` loads every command module: each must import lazily."""
    base, _ = built
    out = _fresh_interpreter(f"""
import contextlib, io, json, sys
from cas_plugin.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    rc = main(["library", "query", "paper-A", "paper-B", "--base", {str(base)!r}, "--json"])
print(json.dumps(rc))
""")
    assert out == [0, []]


def test_cli_list_show_query(built):
    base, _ = built
    out = cli("library", "list", "--base", base, check_rc=0).stdout
    assert "tiny" in out and "locally_identifiable (2 solution(s))" in out
    data = json.loads(cli("library", "query", "paper-A", "tiny", "--base", base, "--json",
                          check_rc=0).stdout)
    assert data["verdict"] == "distinguishable" and data["result"]["model_a"] == "paper-A"
    out = cli("library", "query", "tiny", "--base", base, check_rc=0).stdout
    assert out.startswith("tiny: locally_identifiable")
    out = cli("library", "show", "paper-B", "--base", base, check_rc=0).stdout
    assert "vs paper-A: distinguishable" in out and "vs tiny: distinguishable" in out
    proc = cli("library", "query", "nonesuch", "--base", base, check_rc=2)
    assert "no model named 'nonesuch'" in proc.stderr and "paper-A" in proc.stderr


def test_paper_models_and_given_condition(tmp_path):
    """The paper's pairs: C'/D indistinguishable (Example 4), distinguishable given eq. 28."""
    models = tmp_path / "m"
    models.mkdir()
    for name in ("A.yaml", "Cprime.yaml", "D.yaml", "ex4-known-angle.yaml"):
        shutil.copy(PAPER / name, models / name)
    (models / "notes.yaml").write_text("comment: not a model\n")
    base = tmp_path / "tb.sqlite"
    summary = build([models], base, jobs=2, progress=False)
    assert summary.conditions == 1 and summary.skipped_pairs == 2
    assert summary.ignored == [[(models / "notes.yaml").as_posix(),
                                "not a model file (no 'equations' key)"]]
    with TheoremBase.open(base) as tb:
        cd = tb.distinguishability("paper-D", "paper-Cprime")
        assert cd.verdict is Distinguishability.INDISTINGUISHABLE and cd.witness
        known = tb.distinguishability("paper-Cprime", "paper-D", given="p4=q4,p3=q3")
        assert known.verdict is Distinguishability.DISTINGUISHABLE
        assert tb.distinguishability("paper-D", "paper-Cprime", given="q3=p3,q4=p4") == known
        skipped = tb.entry("paper-A", "paper-D")
        assert skipped.status == "skipped" and "different sensor sets" in skipped.reason
        assert tb.distinguishability("paper-A", "paper-D") is None
        assert tb.condition_names() == ["paper-ex4-known-angle"]
    out = cli("library", "query", "paper-ex4-known-angle", "--base", base, check_rc=0).stdout
    assert out.startswith("paper-Cprime vs paper-D: distinguishable")


def test_discover_rejects_duplicate_names_and_bad_conditions(tmp_path):
    (tmp_path / "one.yaml").write_text(TINY)
    (tmp_path / "two.yaml").write_text(TINY)
    with pytest.raises(ModelError, match="defined twice") as err:
        discover([tmp_path])
    assert "two.yaml" in str(err.value) and "one.yaml" in str(err.value)
    (tmp_path / "two.yaml").write_text("name: c\nmodels: [tiny]\ngiven: {p1: q1}\n")
    with pytest.raises(ModelError, match="exactly two model names"):
        discover([tmp_path])


# -- safety ----------------------------------------------------------------------------

def _count_results(base) -> int:
    try:
        conn = sqlite3.connect(f"{Path(base).as_uri()}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT (SELECT COUNT(*) FROM identifiability) + "
                                "(SELECT COUNT(*) FROM distinguishability)").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has exited and only waits to be reaped


def test_kill_9_mid_build_loses_nothing_and_resumes(built, models_dir, tmp_path):
    base = tmp_path / "tb.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "cas_plugin.cli", "library", "build",
                             "--base", str(base), "--models", str(models_dir), "--jobs", "1",
                             "--no-progress"], cwd=ROOT, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while _count_results(base) == 0 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = _children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = _count_results(base)
    assert 1 <= finished < N_TESTS, "the build was not interrupted mid-way"
    assert workers, "the build had no worker process"
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in workers), "workers outlived the killed build"
    summary = build([models_dir], base, progress=False)
    assert summary.settled == finished and summary.computed == N_TESTS - finished
    assert result_rows(base) == result_rows(built[0])



_READER = """
import json, os, sys, time
from cas_plugin.base.queries import TheoremBase
from cas_plugin.errors import TheoremBaseError
base, n, stop = sys.argv[1], int(sys.argv[2]), sys.argv[3]
keys = [["tiny"], ["paper-A"], ["paper-B"], ["paper-A", "paper-B"], ["paper-A", "tiny"],
        ["paper-B", "tiny"]]
seen, errors, done, rows, start = {}, [], 0, 0, time.monotonic()
# at least n queries, and on until the builds are over (the stop file), paced to span them
while (done < n or not os.path.exists(stop)) and time.monotonic() - start < 240:
    time.sleep(0.005)
    try:
        with TheoremBase.open(base) as tb:
            for k in keys:
                done += 1
                try:
                    e = tb.entry(*k)
                except KeyError:  # the model row is not written yet
                    continue
                if e is not None:
                    rows += 1
                    seen.setdefault("|".join(k), set()).add(
                        json.dumps([e.status, e.verdict, e.uniform_verdict, e.result_json]))
    except TheoremBaseError as exc:  # not there yet: not a query answered
        errors.append(str(exc))
        time.sleep(0.01)
print(json.dumps({"seen": {k: sorted(v) for k, v in seen.items()}, "errors": errors,
                  "done": done, "rows": rows}))
"""


def _entries(base) -> dict:
    """Key -> what the reader records for it, from a finished base."""
    out = {}
    with TheoremBase.open(base) as tb:
        for k in (["tiny"], ["paper-A"], ["paper-B"], ["paper-A", "paper-B"], ["paper-A", "tiny"],
                  ["paper-B", "tiny"]):
            e = tb.entry(*k)
            out["|".join(k)] = json.dumps([e.status, e.verdict, e.uniform_verdict, e.result_json])
    return out


def test_kills_at_random_moments_and_a_reader_see_only_whole_rows(built, models_dir, tmp_path):
    """kill -9 at random moments of a build and 1,000 queries meanwhile: a query sees a row
    whole and right or not at all, and the resumed build ends equal to a clean one."""
    import random

    base = tmp_path / "tb.sqlite"
    rng = random.Random(17)
    stop = tmp_path / "stop"
    reader = subprocess.Popen([sys.executable, "-c", _READER, str(base), "1000", str(stop)],
                              cwd=ROOT,
                              env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    args = [sys.executable, "-m", "cas_plugin.cli", "library", "build", "--base", str(base),
            "--models", str(models_dir), "--jobs", "1", "--no-progress"]
    kills = 0
    # Kill at random moments *of the build's progress*, not of the clock: a fixed sleep misses on
    # a fast machine (the resumed build is done before it), so each round waits for 0 or 1 new
    # rows, then a random few ms, and kills there: during start-up, a computation or a commit.
    for _ in range(12):
        if kills == 3 or _count_results(base) == N_TESTS:
            break
        before = _count_results(base)
        proc = subprocess.Popen(args, cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        wait_rows = rng.choice((0, 1, 1))
        deadline = time.monotonic() + 120
        while (_count_results(base) < before + wait_rows and proc.poll() is None
               and time.monotonic() < deadline):
            time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.03) if wait_rows else rng.uniform(0.2, 1.0))
        if proc.poll() is None and _count_results(base) < N_TESTS:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait()
    summary = build([models_dir], base, progress=False)
    stop.touch()
    out, err = reader.communicate(timeout=300)
    assert reader.returncode == 0, err
    found = json.loads(out)
    clean = _entries(built[0])
    assert kills >= 2 and summary.settled + summary.computed == N_TESTS
    assert result_rows(base) == result_rows(built[0])
    for key, values in found["seen"].items():
        assert values == [clean[key]], key  # never a half-written or different row
    # a reader may only find the file not there yet or not yet initialised
    assert all(("no theorem base" in e or "empty" in e) for e in found["errors"]), found["errors"]
    assert found["done"] >= 1000 and found["rows"] > 0, found  # the queries really ran


def test_two_builders_at_once(built, models_dir, tmp_path):
    base = tmp_path / "tb.sqlite"
    args = [sys.executable, "-m", "cas_plugin.cli", "library", "build", "--base", str(base),
            "--models", str(models_dir), "--no-progress", "--json"]
    procs = [subprocess.Popen(args, cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [o[1] for o in outs]
    summaries = [json.loads(o[0]) for o in outs]
    # the lock serialises them: one computes everything, the other finds it stored
    assert sorted(s["computed"] for s in summaries) == [0, N_TESTS]
    assert result_rows(base) == result_rows(built[0])


def test_truncated_and_foreign_files_are_detected_and_rebuild_recovers(built, models_dir,
                                                                         tmp_path):
    base = tmp_path / "tb.sqlite"
    data = built[0].read_bytes()
    base.write_bytes(data[: len(data) // 2])
    with pytest.raises(TheoremBaseError, match="truncated"):
        TheoremBase.open(base)
    proc = cli("library", "query", "tiny", "--base", base, check_rc=2)
    assert "truncated" in proc.stderr and "--rebuild" in proc.stderr
    cli("library", "build", "--base", base, "--models", models_dir, "--no-progress",
        check_rc=2)
    cli("library", "build", "--rebuild", "--base", base, "--models", models_dir,
        "--no-progress", check_rc=0)
    assert result_rows(base) == result_rows(built[0])

    foreign = tmp_path / "foreign.sqlite"
    foreign.write_text("name: not a database\n" * 10)
    with pytest.raises(TheoremBaseError, match="not an SQLite file"):
        TheoremBase.open(foreign)
    other = tmp_path / "other.sqlite"
    conn = sqlite3.connect(other)
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()
    with pytest.raises(TheoremBaseError, match="foreign SQLite database"):
        TheoremBase.open(other)
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    with pytest.raises(TheoremBaseError, match="empty"):
        TheoremBase.open(empty)
    with pytest.raises(TheoremBaseError, match="no theorem base"):
        TheoremBase.open(tmp_path / "absent.sqlite")


def test_damaged_pages_are_detected(built, tmp_path):
    base = tmp_path / "tb.sqlite"
    data = bytearray(built[0].read_bytes())
    page = int.from_bytes(data[16:18], "big")
    data[2 * page: 3 * page] = b"\xff" * page  # overwrite a b-tree page of the schema
    base.write_bytes(bytes(data))
    with pytest.raises(TheoremBaseError, match="corrupt|malformed"):
        with TheoremBase.open(base) as tb:
            for name in tb:
                tb.identifiability(name)


def test_budget_turns_a_runaway_into_an_inconclusive_row(models_dir, tmp_path):
    models = tmp_path / "m"
    models.mkdir()
    shutil.copy(models_dir / "A.yaml", models / "A.yaml")
    (models / "tiny.yaml").write_text(TINY)
    base = tmp_path / "tb.sqlite"
    summary = build([models], base, jobs=2, budget=0.001, progress=False)
    assert (summary.inconclusive, summary.ok, summary.errors) == (3, 0, 0)
    with TheoremBase.open(base, writable=True) as tb:
        row = tb.entry("tiny")
        assert row.status == "inconclusive" and "budget of 0.001 s" in row.reason
        assert tb.identifiability("tiny") is None
        with pytest.raises(BudgetExceededError, match="budget"):
            tb.ensure_identifiability(load_model(models / "tiny.yaml"), budget=0.0005)
    # the same budget does not retry; a larger one does
    assert build([models], base, budget=0.001, progress=False).computed == 0
    summary = build([models], base, jobs=2, progress=False)
    assert (summary.computed, summary.ok) == (3, 3)
    # the same path inside a Dask worker: a persistent worker process, killed on overrun
    spec = model_record(load_model(models / "tiny.yaml")).payload()
    assert dask_task({"models": [spec], "given": ""}, 0.001)["status"] == "inconclusive"
    assert json.loads(dask_task({"models": [spec], "given": ""}, 60)["result"])["solutions"] == 2



def test_budgeted_tests_share_a_worker_and_one_killed_at_its_budget_is_replaced(monkeypatch):
    tiny = model_from_mapping(__import__("yaml").safe_load(TINY))
    solutions = lambda outcome: json.loads(outcome["result"])["solutions"]
    worker = lambda: executors._KEPT.kept[1]
    assert solutions(compute_outcome(tiny, budget=60)) == 2
    first = worker()
    assert solutions(compute_outcome(tiny, budget=60)) == 2
    assert worker() is first and first.proc.poll() is None  # kept
    assert compute_outcome(tiny, budget=1e-4)["status"] == "inconclusive"
    assert first.proc.poll() is not None  # killed at the budget
    assert solutions(compute_outcome(tiny, budget=60)) == 2
    second = worker()
    assert second is not first
    # a worker started with another environment is not what a fresh one would be
    monkeypatch.setenv("CAS_PLUGIN_MAX_INPUT_BYTES", "1000000")
    assert solutions(compute_outcome(tiny, budget=60)) == 2
    assert worker() is not second and second.proc.poll() is not None


def test_an_inconclusive_row_records_its_budget_and_a_larger_one_retries(tmp_path):
    tiny = model_from_mapping(__import__("yaml").safe_load(TINY))
    with TheoremBase.open(tmp_path / "tb.sqlite", writable=True) as tb:
        with pytest.raises(BudgetExceededError):
            tb.ensure_identifiability(tiny, budget=0.001)
        assert tb.entry("tiny").budget == 0.001 and tb.engine_calls == 1
        with pytest.raises(BudgetExceededError):  # the same budget: the stored answer
            tb.ensure_identifiability(tiny, budget=0.001)
        assert tb.engine_calls == 1
        assert tb.ensure_identifiability(tiny, budget=60).solutions == 2
        assert tb.engine_calls == 2


def test_a_row_stored_without_its_budget_had_its_seconds():
    from types import SimpleNamespace

    from cas_plugin.base.queries import _retry

    old = SimpleNamespace(status="inconclusive", budget=None, seconds=30.07)  # bases before
    assert not _retry(old, 30) and _retry(old, 60) and _retry(old, None)
    assert not _retry(SimpleNamespace(status="ok", budget=None, seconds=1.0), None)

def test_run_payload_reports_errors_as_rows():
    bad = {"name": "bad", "path": "bad.yaml", "text": "name: bad\nsensors: [x]\n"
           "parameters: [p]\nequations: ['p*x']\n", "hash": "0" * 64}
    out = run_payload({"models": [bad], "given": ""})
    assert out["status"] == "error" and "changed between planning" in out["reason"]


# -- ensure_* and layering ---------------------------------------------------------------

def test_ensure_computes_once_and_stores(built, tmp_path):
    base = tmp_path / "tb.sqlite"
    shutil.copy(built[0], base)
    new = model_from_mapping(LINEAR)
    with TheoremBase.open(base, writable=True) as tb:
        r = tb.ensure_identifiability(new)
        assert r.verdict is Identifiability.GLOBALLY and tb.engine_calls == 1
        assert tb.ensure_identifiability(new) == r and tb.engine_calls == 1
        pair = tb.ensure_distinguishability(new, load_model(PAPER / "A.yaml"))
        assert pair.model_a == "linear" and tb.engine_calls == 2
        assert tb.identifiability("linear") == r
    with TheoremBase.open(base, writable=True) as tb:
        assert tb.ensure_identifiability(new) == r
        b, a = load_model(PAPER / "B.yaml"), load_model(PAPER / "A.yaml")
        assert tb.ensure_distinguishability(b, a).model_a == "paper-A"  # as stored
        assert tb.ensure_distinguishability(a, new).model_a == "linear"
        assert tb.engine_calls == 0
    with TheoremBase.open(built[0]) as tb:
        with pytest.raises(TheoremBaseError, match="read-only"):
            tb.ensure_identifiability(new)


def test_ensure_computes_misses_through_the_injected_compute(tmp_path):
    """The read API does not know the engine: a miss goes to the ``compute`` it was opened with."""
    calls = []

    def compute(model_a, model_b, given, budget):
        calls.append((model_a.name, model_b, given, budget))
        return {"status": "inconclusive", "reason": "not computed here", "seconds": 0.0}

    new = model_from_mapping(LINEAR)
    with TheoremBase.open(tmp_path / "tb.sqlite", writable=True, compute=compute) as tb:
        with pytest.raises(BudgetExceededError, match="not computed here"):
            tb.ensure_identifiability(new, budget=5)
        assert calls == [("linear", None, "", 5)] and tb.engine_calls == 1
        row = tb.entry("linear")
        assert (row.status, row.reason) == ("inconclusive", "not computed here")


def test_read_only_reader_sees_another_writers_commit(built, tmp_path):
    """Verdict queries read an in-memory index; a commit elsewhere reaches it (data_version)."""
    base = tmp_path / "tb.sqlite"
    shutil.copy(built[0], base)
    new = model_from_mapping(LINEAR)
    with TheoremBase.open(base, user=False) as reader:
        assert reader.verdict("paper-A") == "globally_identifiable"
        assert "linear" not in reader
        with TheoremBase.open(base, writable=True) as writer:
            writer.ensure_identifiability(new)
        time.sleep(Store.INDEX_RECHECK * 2)
        assert reader.verdict("linear") == "globally_identifiable"
        assert reader.verdict("linear", "paper-A") is None  # the pair is not stored


def test_ensure_with_budget_runs_in_a_worker(tmp_path):
    m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
                            "equations": ["a**2*x - 1/2"]})
    with TheoremBase.open(tmp_path / "tb.sqlite", writable=True) as tb:
        r = tb.ensure_identifiability(m, budget=60)
    assert without_seconds(r.to_dict()) == without_seconds(identifiability(m).to_dict())


def test_layered_base_writes_misses_to_the_user_base(built, tmp_path, monkeypatch):
    shipped = tmp_path / "shipped.sqlite"
    shutil.copy(built[0], shipped)
    before = shipped.read_bytes()
    user = tmp_path / "user" / "tb.sqlite"
    monkeypatch.setenv("CAS_PLUGIN_SHIPPED_BASE", str(shipped))
    monkeypatch.setenv("CAS_PLUGIN_USER_BASE", str(user))
    new = model_from_mapping(LINEAR)
    with TheoremBase.open() as tb:
        assert tb.ensure_identifiability(load_model(PAPER / "A.yaml")).model == "paper-A"
        assert tb.engine_calls == 0 and not user.exists()
        tb.ensure_identifiability(new)
        assert tb.engine_calls == 1 and user.exists()
    with TheoremBase.open() as tb:
        assert tb.names() == ["paper-A", "paper-B", "tiny", "linear"]
        assert tb.identifiability("linear").verdict is Identifiability.GLOBALLY
        assert tb.model_info("linear")["base"] == str(user)
    assert shipped.read_bytes() == before
    elsewhere = tmp_path / "elsewhere.sqlite"
    with TheoremBase.layered(user=elsewhere) as tb:  # an explicit user-base file
        assert "linear" not in tb and not elsewhere.exists()
        tb.ensure_identifiability(new)
        assert tb.engine_calls == 1 and elsewhere.exists()
    with TheoremBase.open(user=False) as tb:
        assert "linear" not in tb
        with pytest.raises(TheoremBaseError, match="read-only"):
            tb.ensure_identifiability(new)
    proc = cli("library", "query", "linear", env=_env(CAS_PLUGIN_SHIPPED_BASE=str(shipped),
                                                     CAS_PLUGIN_USER_BASE=str(user)),
               check_rc=0)
    assert proc.stdout.startswith("linear: globally_identifiable")


# -- Dask --------------------------------------------------------------------------------

def test_dask_local_cluster_build_matches_local_build(built, models_dir, tmp_path):
    # no skip: CI installs the [dask] extra, and a missing install must fail loudly
    base = tmp_path / "tb.sqlite"
    summary = build([models_dir], base, jobs=2, executor="dask", progress=False)
    assert summary.executor == "dask" and summary.computed == N_TESTS and summary.ok == N_TESTS
    assert result_rows(base) == result_rows(built[0])


def test_unwritable_user_base_is_not_called_corrupt(tmp_path):
    """A user base that cannot be written says so (issue 17); root-proof: its parent is a file."""
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    model = model_from_mapping(LINEAR)
    for user in (blocker / "tb.sqlite", blocker / "sub" / "tb.sqlite"):
        tb = TheoremBase.layered(user=user, compute=lambda *a: pytest.fail("no compute"))
        with pytest.raises(TheoremBaseError, match="cannot be written") as info:
            tb.ensure_identifiability(model)
        assert "corrupt" not in str(info.value) and str(user) in str(info.value)
        tb.close()


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root writes into read-only folders")
def test_user_base_in_a_read_only_folder_is_read_not_called_corrupt(built, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    shutil.copy(built[0], folder / "tb.sqlite")
    folder.chmod(0o555)
    try:
        tb = TheoremBase.layered(shipped=built[0], user=folder / "tb.sqlite")
        assert any("cannot be" in w and "corrupt" not in w for w in tb.warnings), tb.warnings
        with pytest.raises(TheoremBaseError, match="cannot be"):
            tb.ensure_identifiability(model_from_mapping(LINEAR))
        tb.close()
    finally:
        folder.chmod(0o755)


def test_memory_limit_turns_an_allocation_failure_into_an_inconclusive_row(models_dir, tmp_path,
                                                                            monkeypatch):
    """Workers cap their address space (issue 17); a tiny ceiling stores 'memory limit'."""
    from cas_plugin.base.worker import MEMORY_VARIABLE, WORKER_MEMORY, memory_limit

    assert WORKER_MEMORY == 4 << 30 and memory_limit({}) == WORKER_MEMORY
    with pytest.raises(ModelError, match="not a memory size"):
        memory_limit({MEMORY_VARIABLE: "lots"})
    monkeypatch.setenv(MEMORY_VARIABLE, "1M")  # below what the warmed-up worker maps already
    base = tmp_path / "tb.sqlite"
    summary = build([models_dir], base, jobs=1, progress=False)
    assert summary.errors == 0 and summary.inconclusive >= 1
    with TheoremBase.open(base) as tb:
        rows = [tb.entry(name) for name in ("paper-A", "paper-B", "tiny")]
        memory = [r for r in rows if r.status == "inconclusive"]
        assert memory and all("memory limit of 1 MiB" in r.reason for r in memory), rows
    monkeypatch.delenv(MEMORY_VARIABLE)
    assert build([models_dir], base, jobs=1, rebuild=True, progress=False).inconclusive == 0


def test_a_base_is_created_whole_and_an_interrupted_creation_recovers(tmp_path):
    """The path holds nothing or a whole base: it is built aside and linked in.  A creation in
    place that a kill -9 cut short (an SQLite file with no schema) reads as empty and a writer
    initialises it; a dead creator's temporary file is swept."""
    base = tmp_path / "tb.sqlite"
    stale = tmp_path / ".tb.sqlite.999999999.new"  # no such pid
    stale.write_bytes(b"left by a killed creation")
    Store(base, writable=True).conn.close()
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tb.sqlite"]  # no temporary left
    assert TheoremBase.open(base).names() == []

    cut = tmp_path / "cut.sqlite"
    conn = sqlite3.connect(cut)
    conn.execute("PRAGMA journal_mode = WAL")  # the header written, the schema not yet
    conn.close()
    with pytest.raises(TheoremBaseError, match="empty"):
        TheoremBase.open(cut)
    Store(cut, writable=True).conn.close()
    assert TheoremBase.open(cut).names() == []

    foreign = tmp_path / "foreign.sqlite"
    conn = sqlite3.connect(foreign)
    conn.execute("CREATE TABLE t (x)")  # someone's data: never taken over
    conn.commit()
    conn.close()
    with pytest.raises(TheoremBaseError, match="foreign"):
        Store(foreign, writable=True)
