"""Build the theorem base: plan what is missing or stale, run it under a budget, resume, check.

``cas-plugin library build`` reads the model files (``library/paper`` and
``library/principal_contacts`` by default; :func:`cas_plugin.base.records.discover`),
and computes what the base lacks:

* the identifiability of every distinct model;
* the distinguishability of every unordered pair of models on the same sensor
  set (a pair on different sensor sets, e.g. a planar and a spatial contact,
  belongs to different tasks and is told apart by its sensors alone: it gets a
  ``skipped`` row with that reason instead of an analysis);
* every given-condition file (``name``, ``models: [A, B]``, ``given``), e.g. the
  paper's eq. (28).

The tests run in killable worker processes (:mod:`cas_plugin.base.executors`); a
test that exceeds the per-test budget becomes an ``inconclusive`` row saying so.
The coordinator alone writes SQLite, one transaction per finished result, so a
build killed with ``kill -9`` loses nothing finished and the next build resumes.  A
lock file beside the base serialises builders.  With ``--executor dask`` the same
workers run inside Dask workers.

Results are deterministic (fixed seed, workers run with ``PYTHONHASHSEED=0``):
rebuilding from scratch gives byte-identical result JSON.

A damaged row (:mod:`cas_plugin.base.integrity`: checksum, columns that contradict the
result JSON) counts as missing, so a build computes it again; :func:`check` lists it.
:func:`upgrade` gives a base built before checksums its checksums.
"""

from __future__ import annotations

import json
import os
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from cas_plugin.base.executors import DaskExecutor, ProcessExecutor
from cas_plugin.base.keys import DEFAULT_BUDGET, reverse_given
from cas_plugin.base.records import Catalogue, ModelRecord, discover
from cas_plugin.base.store import DamagedRowError, Store, add_checksums, shipped_base_path
from cas_plugin.errors import ModelError, TheoremBaseError
from cas_plugin.progress import Progress

__all__ = ["BuildSummary", "DEFAULT_BUDGET", "add_checksums_command", "build", "check", "upgrade"]


@dataclass(frozen=True)
class _Task:
    key: tuple  # ("ident", hash) or ("pair", hash_a, hash_b, given)
    label: str
    names: tuple[str, ...]
    payload: dict
    cost: int


def _same_sensors(a: ModelRecord, b: ModelRecord) -> bool:
    return set(a.sensors) == set(b.sensors) and set(a.angles) == set(b.angles)


def _skip_reason(a: ModelRecord, b: ModelRecord) -> str:
    return (f"different sensor sets: {a.name} senses ({', '.join(a.sensors)}), {b.name} senses "
            f"({', '.join(b.sensors)}); contacts of different tasks are told apart by their "
            "sensors alone, so the pair is not analysed")


def _pairs(catalogue: Catalogue):
    """Every unordered pair to store, ``(a, b, given, label)``, deduplicated by content."""
    models, seen = catalogue.models, set()
    for i, a in enumerate(models):
        for b in models[i + 1:]:
            key = frozenset((a.digest, b.digest))
            if key not in seen:
                seen.add(key)
                yield a, b, "", f"{a.name} vs {b.name}"
    names = catalogue.by_name()
    for c in catalogue.conditions:
        if c.model_a in names and c.model_b in names:
            yield names[c.model_a], names[c.model_b], c.given, f"{c.name} ({c.given})"


def _stored(rows: dict, key, budget) -> bool:
    """Whether a stored row settles ``key`` (an overrun row is retried with a larger budget)."""
    if key not in rows:
        return False
    status, old_budget = rows[key]
    if status != "inconclusive":
        return True
    return budget is not None and old_budget is not None and budget <= old_budget


def _plan(store: Store, catalogue: Catalogue, budget):
    ident_rows, pair_rows = store.result_keys()
    tasks, skips, settled, seen = [], [], 0, set()
    for m in catalogue.models:
        if m.digest in seen:
            continue
        seen.add(m.digest)
        if _stored(ident_rows, m.digest, budget):
            settled += 1
        else:
            tasks.append(_Task(("ident", m.digest), m.name, (m.name,),
                               {"models": [m.payload()], "given": ""},
                               len(m.parameters) * len(m.sensors)))
    for a, b, given, label in _pairs(catalogue):
        key = ("pair", a.digest, b.digest, given)
        if any(_stored(pair_rows, k, budget) for k in (
                key[1:], (b.digest, a.digest, reverse_given(given)))):
            settled += 1
        elif not given and not _same_sensors(a, b):
            skips.append((a, b, _skip_reason(a, b)))
        else:
            cost = (len(a.parameters) + len(b.parameters)) * len(set(a.sensors) | set(b.sensors))
            tasks.append(_Task(key, label, (a.name, b.name),
                               {"models": [a.payload(), b.payload()], "given": given}, 2 * cost))
    # longest first keeps both workers busy to the end; ties in a fixed order
    tasks.sort(key=lambda t: (-t.cost, t.label))
    return tasks, skips, settled


@dataclass(frozen=True)
class BuildSummary:
    """What a build did (``to_dict`` for ``--json``; ``text`` for people)."""

    base: str
    models: int
    conditions: int
    ignored: list[list[str]]
    planned: int
    computed: int
    settled: int
    ok: int
    inconclusive: int
    errors: int
    skipped_pairs: int
    pruned: int
    seconds: float
    jobs: int
    executor: str
    budget: float | None
    verdicts: dict[str, int] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)

    def text(self) -> str:
        lines = [f"theorem base {self.base}: {self.models} models, {self.conditions} given "
                 f"conditions; {self.computed} tests computed in {self.seconds:.1f} s "
                 f"({self.executor}, {self.jobs} job{'s' * (self.jobs != 1)}), {self.settled} "
                 f"already stored, {self.skipped_pairs} pairs on different sensor sets skipped",
                 f"  ok {self.ok}, inconclusive (budget {self.budget:g} s) {self.inconclusive}, "
                 f"errors {self.errors}; pruned {self.pruned} stale rows"
                 if self.budget is not None else
                 f"  ok {self.ok}, inconclusive {self.inconclusive}, errors {self.errors}; "
                 f"pruned {self.pruned} stale rows"]
        if self.verdicts:
            lines.append("  verdicts: " + ", ".join(f"{k} {v}" for k, v in
                                                    sorted(self.verdicts.items())))
        lines += [f"  ignored {p}: {why}" for p, why in self.ignored]
        lines += [f"  FAILED {f}" for f in self.failures]
        return "\n".join(lines)


class _BuildLock:
    """An exclusive ``flock`` on ``<base>.lock``: a second builder waits for the first."""

    def __init__(self, base: Path, wait: bool = True, console=None):
        self.path = base.with_name(base.name + ".lock")
        self.wait = wait
        self.console = console

    def __enter__(self):
        import fcntl

        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.handle = open(self.path, "a+")
        except OSError as exc:
            raise TheoremBaseError(f"cannot create the lock file: {exc.strerror or exc}",
                                   path=self.path) from None
        try:
            fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.handle.seek(0)
            holder = self.handle.read().strip() or "?"
            if not self.wait:
                self.handle.close()
                raise TheoremBaseError(f"another build (pid {holder}) holds the lock",
                                       path=self.path) from None
            print(f"cas-plugin: waiting for another build (pid {holder}) of the same base",
                  file=sys.stderr)
            fcntl.flock(self.handle, fcntl.LOCK_EX)
        self.handle.seek(0)
        self.handle.truncate()
        self.handle.write(str(os.getpid()))
        self.handle.flush()
        return self

    def __exit__(self, *exc):
        import fcntl

        fcntl.flock(self.handle, fcntl.LOCK_UN)
        self.handle.close()


def _open_target(path: Path) -> Store:
    try:
        return Store(path, writable=True)
    except TheoremBaseError:
        # only a --rebuild target (ours alone) may be discarded when unreadable
        for suffix in ("", "-wal", "-shm"):
            Path(str(path) + suffix).unlink(missing_ok=True)
        return Store(path, writable=True)


def _record(store: Store, task: _Task, outcome: dict, budget) -> None:
    outcome = {**outcome, "budget": budget}
    if task.key[0] == "ident":
        store.put_identifiability(task.key[1], task.names[0], outcome)
    else:
        store.put_pair(task.key[1], task.key[2], task.key[3], task.names[0], task.names[1],
                       outcome)


def _verdict(outcome: dict) -> str:
    if outcome["status"] != "ok":
        return outcome["status"]
    return json.loads(outcome["result"])["verdict"]


def build(paths=None, base=None, *, jobs: int = 1, budget: float | None = DEFAULT_BUDGET,
          executor: str = "process", scheduler: str | None = None, rebuild: bool = False,
          progress: bool = True, wait: bool = True, prune: bool = False) -> BuildSummary:
    """Bring the theorem base up to date with the model files.

    Parameters
    ----------
    paths : list of path, optional
        Model directories or files (default :func:`default_model_paths`).
    base : path, optional
        The base file (default the shipped ``library/theorem_base.sqlite``).
    jobs : int
        Worker processes (Dask workers for a LocalCluster).
    budget : float or None
        Seconds per test before its worker is killed and the row becomes ``inconclusive``.
    executor : {"process", "dask"}
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``).
    rebuild : bool
        Recompute everything into ``<base>.rebuild`` and replace the base at the end
        (recovers a corrupt or foreign file; the old base stays until the new one is whole).
    progress : bool
        Show a progress bar on stderr.
    wait : bool
        Wait for another builder's lock instead of failing.
    prune : bool
        Delete the rows of models and conditions that are not in ``paths`` (and results no
        model refers to any more).  Without it a build only adds and updates rows, so
        ``paths`` naming a few files never loses the others.  Pruning the shipped base needs
        ``rebuild`` too.

    Returns
    -------
    BuildSummary
    """
    if executor not in ("process", "dask"):
        raise ModelError("unknown executor", field="--executor", value=executor,
                         hint="use process or dask")
    if budget is not None and not budget > 0:
        raise ModelError("the budget must be positive", field="--budget", value=budget)
    start = time.perf_counter()
    base = Path(shipped_base_path() if base is None else base)
    if prune and not rebuild and _same_file(base, shipped_base_path()):
        raise ModelError("--prune on the shipped theorem base needs --rebuild", field="--prune",
                         hint="add --rebuild (recomputes the base from the model files given), "
                              "or prune a copy with --base")
    if base.exists() and not base.is_file():
        raise TheoremBaseError("not a theorem base file (a directory, device or other "
                               "non-regular file)", path=base)
    runner = DaskExecutor(jobs, scheduler) if executor == "dask" else ProcessExecutor(jobs)
    with _BuildLock(base, wait=wait):
        target = base.with_name(base.name + ".rebuild") if rebuild else base
        store = _open_target(target) if rebuild else Store(target, writable=True)
        try:
            store.put_meta()
            catalogue = discover(paths, store.known_texts(), before_parsing=runner.prestart)
            for m in catalogue.models:
                info = _unless_damaged(store.model_info, m.name)  # a damaged row is replaced
                fields = m.index_fields()
                if info is None or any(info[k] != (list(v) if isinstance(v, tuple) else v)
                                       for k, v in fields.items() if k != "digest") \
                        or info["hash"] != m.digest or info["origin"] != "build":
                    store.put_model(**fields, origin="build")
            for c in catalogue.conditions:
                if _unless_damaged(store.condition, c.name) != {**asdict(c), "origin": "build"}:
                    store.put_condition(**asdict(c), origin="build")
            pruned = store.prune([m.name for m in catalogue.models],
                                 [c.name for c in catalogue.conditions]) if prune or rebuild else 0
            tasks, skips, settled = _plan(store, catalogue, budget)
            if not tasks:
                runner.discard()
            for a, b, reason in skips:
                store.put_pair(a.digest, b.digest, "", a.name, b.name,
                               {"status": "skipped", "reason": reason})
            counts = {"ok": 0, "inconclusive": 0, "error": 0}
            verdicts: dict[str, int] = {}
            failures = []
            by_key = {t.key: t for t in tasks}
            with Progress("theorem base", len(tasks), enabled=progress, plain=True) as bar:
                for key, outcome in runner.run([(t.key, t.payload) for t in tasks], budget):
                    task = by_key[key]
                    _record(store, task, outcome, budget)
                    counts[outcome["status"]] += 1
                    verdict = _verdict(outcome)
                    verdicts[verdict] = verdicts.get(verdict, 0) + 1
                    if outcome["status"] != "ok":
                        failures.append(f"{task.label}: {outcome['reason'].splitlines()[0]}")
                    bar.advance(task.label, verdict, outcome.get("seconds"))
        finally:
            runner.discard()
            store.close()
        if rebuild:
            for suffix in ("-wal", "-shm"):
                # a stale WAL beside the new file would be replayed into it
                Path(str(base) + suffix).unlink(missing_ok=True)
            os.replace(target, base)
    return BuildSummary(
        base=str(base), models=len(catalogue.models), conditions=len(catalogue.conditions),
        ignored=[list(i) for i in catalogue.ignored], planned=len(tasks), computed=len(tasks),
        settled=settled, ok=counts["ok"], inconclusive=counts["inconclusive"],
        errors=counts["error"], skipped_pairs=len(skips), pruned=pruned,
        seconds=round(time.perf_counter() - start, 3), jobs=runner.jobs, executor=runner.name,
        budget=budget, verdicts=verdicts, failures=sorted(failures))


def _unless_damaged(read, name):
    try:
        return read(name)
    except DamagedRowError:
        return None


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == Path(b).resolve() or a.samefile(b)
    except OSError:
        return False


def check(paths=None, base=None) -> list[str]:
    """What in the base is damaged or stale for the model files (empty when it is up to date).

    Reports every damaged row first (``damaged row in table T, KEY: PROBLEM``: a checksum
    mismatch, columns that contradict the result JSON, unparsable JSON, ``status=ok`` with
    no result), then a base without checksums (``no checksums: run ...``, the command that
    adds them), then missing, changed (hash differs) and removed models and given
    conditions, and missing identifiability and pair rows.  File paths are not compared: a
    renamed file invalidates nothing.

    Raises
    ------
    TheoremBaseError
        The base is missing, truncated, foreign or corrupt.
    """
    base = Path(shipped_base_path() if base is None else base)
    store = Store(base)
    try:
        problems = store.damaged_rows()
        if not store.checksums:
            problems.append(f"no checksums: run `{add_checksums_command(base)}` (the base was "
                            "built before rows had checksums; nothing is recomputed)")
        catalogue = discover(paths, store.known_texts())
        stored = {m["name"]: m for m in store.models(verify=False) if m["origin"] == "build"}
        for m in catalogue.models:
            if m.name not in stored:
                problems.append(f"model {m.name} ({m.path}) is not in the base")
            elif stored[m.name]["hash"] != m.digest:
                problems.append(f"model {m.name} ({m.path}) changed since the base was built")
        for name in sorted(set(stored) - {m.name for m in catalogue.models}):
            problems.append(f"model {name} is in the base but no longer in the model files")
        stored_c = set(store.condition_names())
        for c in catalogue.conditions:
            found = store.condition(c.name, verify=False)
            if found is None or found["given"] != c.given:
                problems.append(f"given condition {c.name} is missing or changed")
        for name in sorted(stored_c - {c.name for c in catalogue.conditions}):
            problems.append(f"given condition {name} is no longer in the model files")
        ident, pairs = store.result_keys(verify=False)  # damaged rows are reported above
        for m in catalogue.models:
            if m.digest not in ident:
                problems.append(f"identifiability of {m.name} is not stored")
        for a, b, given, label in _pairs(catalogue):
            if not _same_sensors(a, b):
                continue  # never analysed (see _skip_reason), so never missing
            if (a.digest, b.digest, given) not in pairs and \
                    (b.digest, a.digest, reverse_given(given)) not in pairs:
                problems.append(f"pair {label} is not stored")
        return problems
    finally:
        store.close()


def add_checksums_command(base) -> str:
    """The command that gives ``base`` its checksums (what ``--check`` tells to run)."""
    return f"cas-plugin library build --add-checksums --base {shlex.quote(str(base))}"


def upgrade(base=None, *, wait: bool = True) -> int:
    """Give a base built before checksums (schema version 1) its checksums, under the build lock.

    :func:`cas_plugin.base.store.add_checksums` (a sealed copy replaces the file); returns
    the number of rows sealed, ``0`` when the base has checksums already (nothing written).
    """
    base = Path(shipped_base_path() if base is None else base)
    if not base.is_file():
        return add_checksums(base)  # its message: missing, or not a regular file
    with _BuildLock(base, wait=wait):
        return add_checksums(base)
