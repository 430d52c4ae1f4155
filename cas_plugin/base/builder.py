"""Build the theorem base: analyse what is missing or stale, in parallel, under a budget.

``cas-plugin library build`` reads the model files (``library/paper`` and
``library/principal_contacts`` by default), hashes each model's canonical text
(:func:`model_hash`), and computes what the base lacks:

* the identifiability of every distinct model;
* the distinguishability of every unordered pair of models on the same sensor
  set (a pair on different sensor sets, e.g. a planar and a spatial contact,
  belongs to different tasks and is told apart by its sensors alone: it gets a
  ``skipped`` row with that reason instead of an analysis);
* every given-condition file (``name``, ``models: [A, B]``, ``given``), e.g. the
  paper's eq. (28).

Each test runs in a worker *process* (``python -m cas_plugin.base.builder --serve``)
that receives the model files' text as JSON lines and answers with the result's
JSON, so no SymPy object ever crosses a process boundary.  A worker that
exceeds the per-test budget is killed and replaced; its test becomes an
``inconclusive`` row saying so.  The coordinator alone writes SQLite, one
transaction per finished result, so a build killed with ``kill -9`` loses
nothing finished and the next build resumes.  A lock file beside the base
serialises builders.  With ``--executor dask`` the same workers run inside Dask
workers (a ``distributed.LocalCluster`` of processes, or ``--scheduler ADDR``).

Results are deterministic (fixed seed, workers run with ``PYTHONHASHSEED=0``):
rebuilding from scratch gives byte-identical result JSON.
"""

from __future__ import annotations

import hashlib
import json
import os
import selectors
import subprocess
import sys
import threading
import time
import traceback
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Iterable, Iterator

from cas_plugin.base.store import (BACKEND, MAX_ORDER, SEED, SETTINGS, Store, canonical_given, reverse_given,
                                   shipped_base_path)
from cas_plugin.errors import BudgetExceededError, CasPluginError, ModelError, TheoremBaseError
from cas_plugin.paths import ROOT, display_path, library_dir

__all__ = [
    "DEFAULT_BUDGET",
    "BuildSummary",
    "Catalogue",
    "ConditionRecord",
    "ModelRecord",
    "build",
    "check",
    "compute_outcome",
    "default_model_paths",
    "discover",
    "model_hash",
    "model_record",
    "run_payload",
]

DEFAULT_BUDGET = 30.0
"""Seconds one test may take before its worker is killed (``--budget``).

Most tests of the catalogue take well under 3 s; a test still running after 30 s
is, with the current engine, one of the multi-contact spatial pairs that do not
finish within minutes either.  Its row says so, and a later build with a larger
``--budget`` retries exactly those rows.
"""

STARTUP_TIMEOUT = 120.0  # seconds a fresh worker may take to import the engine
_ROOT = ROOT


def default_model_paths() -> list[Path]:
    """The model directories of the shipped library that exist: paper models, then the catalogue.

    Examples
    --------
    >>> [p.name for p in default_model_paths()][:1]
    ['paper']
    """
    lib = library_dir()
    return [p for p in (lib / "paper", lib / "principal_contacts") if p.is_dir()]


# -- hashing and records ---------------------------------------------------------------

def model_hash(model) -> str:
    """SHA-256 of the model's canonical text and :data:`~cas_plugin.base.store.SETTINGS`.

    Names, titles and file paths do not enter, so renaming changes nothing;
    the expanded equations, constraints, sensor roles, parameters, known
    parameters and quantities do.  The text is built from SymPy's ``srepr``, which
    does not depend on ``PYTHONHASHSEED``.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = {"name": "a", "sensors": ["x"], "parameters": ["p"], "equations": ["p*x - 1"]}
    >>> h = model_hash(model_from_mapping(m))
    >>> len(h), h == model_hash(model_from_mapping({**m, "name": "renamed"}))
    (64, True)
    >>> h == model_hash(model_from_mapping({**m, "equations": ["p*x - 2"]}))
    False
    """
    # the settings every stored result is computed with are part of the key too
    text = f"cas-plugin model\n{SETTINGS}\n{model.canonical_text()}"
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class ModelRecord:
    """A model as the builder handles it: its file text (what workers rebuild it from) and hash."""

    name: str
    path: str | None
    text: str
    digest: str
    title: str
    sensors: tuple[str, ...]
    angles: tuple[str, ...]
    parameters: tuple[str, ...]

    def index_fields(self) -> dict:
        """Keyword arguments of :meth:`cas_plugin.base.store.Store.put_model` (no origin)."""
        return {"name": self.name, "digest": self.digest, "path": self.path, "title": self.title,
                "sensors": self.sensors, "angles": self.angles, "parameters": self.parameters,
                "text": self.text}

    def payload(self) -> dict:
        return {"name": self.name, "path": self.path, "text": self.text, "hash": self.digest}


@dataclass(frozen=True)
class ConditionRecord:
    """A given-condition file: the pair ``model_a, model_b`` analysed with ``given``."""

    name: str
    path: str | None
    model_a: str
    model_b: str
    given: str
    source: str = ""


@dataclass(frozen=True)
class Catalogue:
    """What :func:`discover` found: models, given conditions and ignored files (with reasons)."""

    models: tuple[ModelRecord, ...]
    conditions: tuple[ConditionRecord, ...]
    ignored: tuple[tuple[str, str], ...]

    def by_name(self) -> dict[str, ModelRecord]:
        return {m.name: m for m in self.models}


def model_record(model, text: str | None = None) -> ModelRecord:
    """The :class:`ModelRecord` of a :class:`~cas_plugin.model.contact_model.ContactModel`.

    ``text`` is the model file's text; by default the model is dumped as YAML.
    """
    from cas_plugin.model.contact_model import dump_model

    return ModelRecord(name=model.name, path=display_path(model.path),
                       text=dump_model(model) if text is None else text,
                       digest=model_hash(model), title=model.title, sensors=tuple(model.sensors),
                       angles=tuple(model.angles), parameters=tuple(model.parameters))


def _yaml_files(paths: Iterable) -> list[Path]:
    files = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            files += sorted(q for q in p.rglob("*") if q.suffix in (".yaml", ".yml")
                            and q.is_file())
        elif p.is_file():
            files.append(p)
        else:
            raise ModelError("no such model file or directory", path=p, field="--models")
    return files


def discover(paths=None, known=None, before_parsing=None) -> Catalogue:
    """Read the model files under ``paths`` (directories or files; default the library).

    Files without an ``equations`` key are not models: a mapping with ``models``
    and ``given`` is a given condition, anything else is ignored with a reason.

    Parameters
    ----------
    paths : list of path, optional
    known : mapping, optional
        File text -> stored model row (:meth:`~cas_plugin.base.store.Store.known_texts`):
        a file whose text is unchanged is not parsed again, so an up-to-date library
        is checked without loading SymPy.
    before_parsing : callable, optional
        Called once before the first model has to be parsed (the builder starts its
        workers then, so their start-up overlaps the parsing).

    Raises
    ------
    ModelError
        A model file is invalid or two files define the same model name.
    """
    known = known or {}
    models, conditions, ignored, fresh, seen = [], [], [], [], {}

    def add(record, file):
        if record.name in seen:
            raise ModelError("the model name is defined twice", path=file, field="name",
                             value=record.name,
                             hint=f"it is also defined in {seen[record.name]}")
        seen[record.name] = file
        models.append(record)

    for file in _yaml_files(default_model_paths() if paths is None else paths):
        try:
            text = file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(f"cannot read the file ({type(exc).__name__})", path=file,
                             hint="fix or remove the file") from None
        if text in known:
            row = known[text]
            add(ModelRecord(row["name"], display_path(file), text, row["hash"], row["title"],
                            tuple(row["sensors"]), tuple(row["angles"]),
                            tuple(row["parameters"])), file)
            continue
        data = _load_yaml(text, file)
        if isinstance(data, dict) and "equations" in data:
            fresh.append((file, text, data))
        elif isinstance(data, dict) and "models" in data and "given" in data:
            conditions.append(_condition(data, file))
        else:
            ignored.append((display_path(file), "not a model file (no 'equations' key)"))
    if fresh:
        if before_parsing is not None:
            before_parsing()
        from cas_plugin.model.contact_model import model_from_mapping

        for file, text, data in fresh:
            add(model_record(model_from_mapping(data, path=file), text), file)
    models.sort(key=lambda m: m.name)
    conditions.sort(key=lambda c: c.name)
    return Catalogue(tuple(models), tuple(conditions), tuple(ignored))


def _load_yaml(text, file):
    import yaml

    from cas_plugin.model.contact_model import yaml_safe_load

    try:
        return yaml_safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ModelError(f"invalid YAML{where}", path=file,
                         hint="check indentation and quoting") from None


def _condition(data, file) -> ConditionRecord:
    pair, given, name = data.get("models"), data.get("given"), data.get("name", Path(file).stem)
    if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(m, str) for m in pair)):
        raise ModelError("must list exactly two model names", path=file, field="models",
                         value=pair, hint="e.g. models: [paper-Cprime, paper-D]")
    if not isinstance(given, dict) or not given or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in given.items()):
        raise ModelError("must map parameters of the first model to parameters of the second",
                         path=file, field="given", value=given, hint="e.g. given: {p3: q3}")
    if not isinstance(name, str):
        raise ModelError("must be a string", path=file, field="name", value=name)
    return ConditionRecord(name, display_path(file), pair[0], pair[1], canonical_given(given),
                           str(data.get("source", "")))


# -- the worker side -------------------------------------------------------------------

def _rebuild(spec: dict):
    from cas_plugin.model.contact_model import model_from_mapping, yaml_safe_load

    model = model_from_mapping(yaml_safe_load(spec["text"]), path=spec.get("path"))
    if spec.get("hash") and model_hash(model) != spec["hash"]:
        raise ModelError("the model text changed between planning and computing", path=spec.get(
            "path"), hint="run the build again")
    return model


def _compute(models, given):
    if len(models) == 1:
        from cas_plugin.engine.identifiability import identifiability

        return identifiability(models[0], seed=SEED, backend=BACKEND)
    from cas_plugin.engine.distinguishability import distinguishability

    return distinguishability(models[0], models[1], max_order=MAX_ORDER, given=given or None,
                              seed=SEED, backend=BACKEND)


def _failure(exc) -> dict:
    if isinstance(exc, BudgetExceededError):
        return {"status": "inconclusive", "reason": f"budget exceeded inside the engine: {exc}"}
    if isinstance(exc, CasPluginError):
        return {"status": "error", "reason": f"{type(exc).__name__}: {exc}"}
    # an engine bug: keep the build going and record where it happened
    tail = traceback.format_exception(exc)[-3:]
    return {"status": "error", "reason": f"{type(exc).__name__}: {exc}\n" + "".join(tail)}


def run_payload(payload: dict) -> dict:
    """Run one test described by plain data and return its outcome as plain data.

    ``payload`` holds ``models`` (one or two of ``{"name", "path", "text", "hash"}``)
    and ``given``; the outcome holds ``status`` (``ok``, ``inconclusive``, ``error``),
    ``result`` (the result's JSON) or ``reason``, and ``seconds``.  This is what a
    worker process runs; it never raises.

    Examples
    --------
    >>> spec = {"name": "sq", "path": None, "text": "name: sq\\nsensors: [x]\\n"
    ...         "parameters: [a]\\nequations: ['a**2*x - 1']\\n"}
    >>> out = run_payload({"models": [spec], "given": ""})
    >>> out["status"], json.loads(out["result"])["verdict"]
    ('ok', 'locally_identifiable')
    """
    start = time.perf_counter()
    try:
        models = [_rebuild(spec) for spec in payload["models"]]
        outcome = {"status": "ok", "result": _compute(models, payload.get("given")).to_json()}
    except Exception as exc:
        outcome = _failure(exc)
    outcome["seconds"] = round(time.perf_counter() - start, 4)
    return outcome


def compute_outcome(model_a, model_b=None, given: str = "", budget: float | None = None) -> dict:
    """Outcome of one test on model objects: in this process, or in a killable worker if budgeted."""
    if budget is None:
        start = time.perf_counter()
        try:
            outcome = {"status": "ok", "result": _compute(
                [m for m in (model_a, model_b) if m is not None], given).to_json()}
        except Exception as exc:
            if not isinstance(exc, CasPluginError) or isinstance(exc, ModelError):
                raise  # bad input or an engine bug: the caller should see it, not a stored row
            outcome = _failure(exc)
        outcome["seconds"] = round(time.perf_counter() - start, 4)
        return outcome
    specs = [model_record(m).payload() for m in (model_a, model_b) if m is not None]
    child = _Child()
    try:
        return child.run({"models": specs, "given": given}, budget)
    finally:
        child.close()


def _die_with_parent(parent: int) -> None:
    """Have Linux kill this worker when the thread that started it exits.

    The watchdog thread of :func:`_serve` cannot run while the engine sits in a
    long C call holding the GIL, so after a ``kill -9`` of the coordinator the
    kernel must do it.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, 9)  # PR_SET_PDEATHSIG, SIGKILL
    except (OSError, AttributeError):  # not Linux: the watchdog alone
        return
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _serve(argv=()) -> int:
    """Worker loop: JSON lines in on stdin, JSON lines out on the original stdout."""
    channel = os.fdopen(os.dup(1), "wb")
    # anything the engine prints must not corrupt the protocol
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    parent = os.getppid()
    if "--die-with-parent" in argv:
        _die_with_parent(parent)

    def watchdog():  # exit when the coordinator dies (kill -9) instead of lingering
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watchdog, daemon=True).start()
    import cas_plugin.engine.distinguishability  # noqa: F401  warm up before announcing readiness
    import cas_plugin.engine.identifiability  # noqa: F401

    channel.write(b'{"ready": true}\n')
    channel.flush()
    for line in sys.stdin.buffer:
        if line.strip():
            outcome = run_payload(json.loads(line))
            channel.write(json.dumps(outcome).encode("utf-8") + b"\n")
            channel.flush()
    return 0


class _Child:
    """One worker process speaking JSON lines; killed when a test overruns its budget."""

    def __init__(self):
        env = dict(os.environ, PYTHONHASHSEED="0")
        env["PYTHONPATH"] = os.pathsep.join(
            [str(_ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        command = [sys.executable, "-m", "cas_plugin.base.builder", "--serve"]
        if threading.current_thread() is threading.main_thread():
            # the kernel's parent-death signal follows the spawning thread: only the main
            # thread lives as long as the coordinator (Dask runs tasks in pool threads)
            command.append("--die-with-parent")
        self.proc = subprocess.Popen(command,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, env=env, cwd=str(_ROOT))
        self.fd = self.proc.stdout.fileno()
        self.buffer = b""
        self.ready = False
        self.started = time.monotonic()
        self.task = None  # (key, deadline or None, start)

    def send(self, payload: dict) -> None:
        self.proc.stdin.write(json.dumps(payload).encode("utf-8") + b"\n")
        self.proc.stdin.flush()

    def read_lines(self) -> list[bytes] | None:
        """Lines now available (``None`` at end of file: the worker died)."""
        data = os.read(self.fd, 1 << 20)
        if not data:
            return None
        self.buffer += data
        *lines, self.buffer = self.buffer.split(b"\n")
        return lines

    def died(self) -> dict:
        code = self.proc.wait()
        return {"status": "error", "reason": f"the worker process died (exit code {code}) "
                                             "during the test"}

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self._close_pipes()

    def close(self) -> None:
        """Ask the worker to exit (end of input); kill it if it does not within 5 s."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._close_pipes()

    def _close_pipes(self):
        for pipe in (self.proc.stdin, self.proc.stdout):
            try:
                pipe.close()
            except OSError:
                pass

    def _wait_line(self, deadline):
        while True:
            timeout = None if deadline is None else deadline - time.monotonic()
            if timeout is not None and timeout <= 0:
                return "timeout"
            with selectors.DefaultSelector() as sel:
                sel.register(self.fd, selectors.EVENT_READ)
                if not sel.select(timeout):
                    return "timeout"
            lines = self.read_lines()
            if lines is None:
                return None
            if lines:
                return lines[0]

    def run(self, payload: dict, budget: float | None) -> dict:
        """Run one payload synchronously; a budget overrun kills the worker (it is then dead)."""
        if not self.ready:
            line = self._wait_line(time.monotonic() + STARTUP_TIMEOUT)
            if line in (None, "timeout"):
                self.kill()
                return {"status": "error", "reason": "the worker process did not start"}
            self.ready = True
        start = time.monotonic()
        self.send(payload)
        line = self._wait_line(None if budget is None else start + budget)
        if line == "timeout":
            self.kill()
            return _over_budget(budget, time.monotonic() - start)
        if line is None:
            return self.died()
        return json.loads(line)


def _over_budget(budget, elapsed) -> dict:
    return {"status": "inconclusive", "seconds": round(elapsed, 4),
            "reason": f"budget of {budget:g} s per test exceeded: the worker process was killed "
                      "(raise --budget to try again)"}


# -- executors -------------------------------------------------------------------------

class ProcessExecutor:
    """Run payloads on ``jobs`` local worker processes, killing any that overrun the budget."""

    name = "process"

    def __init__(self, jobs: int = 1):
        self.jobs = max(1, int(jobs))
        self._warm: list[_Child] = []

    def prestart(self) -> None:
        """Start the workers now, so that their imports overlap the coordinator's work."""
        while len(self._warm) < self.jobs:
            self._warm.append(_Child())

    def discard(self) -> None:
        """Kill prestarted workers that were not needed."""
        while self._warm:
            self._warm.pop().kill()

    def run(self, items, budget: float | None) -> Iterator[tuple[object, dict]]:
        """Yield ``(key, outcome)`` as tests finish, for ``items`` of ``(key, payload)``."""
        pending = deque(items)
        children: list[_Child] = []
        sel = selectors.DefaultSelector()

        def spawn():
            child = self._warm.pop() if self._warm else _Child()
            children.append(child)
            sel.register(child.fd, selectors.EVENT_READ, child)

        def retire(child):
            sel.unregister(child.fd)
            children.remove(child)

        try:
            for _ in range(min(self.jobs, len(pending))):
                spawn()
            while children:
                for child in list(children):
                    if child.ready and child.task is None:
                        if not pending:
                            retire(child)
                            child.close()
                            continue
                        key, payload = pending.popleft()
                        start = time.monotonic()
                        child.task = (key, None if budget is None else start + budget, start)
                        child.send(payload)
                if not children:
                    break
                deadlines = [c.task[1] for c in children if c.task and c.task[1] is not None]
                deadlines += [c.started + STARTUP_TIMEOUT for c in children if not c.ready]
                timeout = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
                for event, _ in sel.select(timeout):
                    child = event.data
                    lines = child.read_lines()
                    if lines is None:
                        retire(child)
                        if child.task is None:
                            raise TheoremBaseError(
                                "a worker process exited unexpectedly (exit code "
                                f"{child.proc.wait()}); try `python -m cas_plugin.base.builder --serve`"
                                " to see why")
                        yield child.task[0], child.died()
                        child.kill()
                        if pending:
                            spawn()
                        continue
                    for line in lines:
                        if not child.ready:
                            child.ready = True
                        else:
                            key, child.task = child.task[0], None
                            yield key, json.loads(line)
                now = time.monotonic()
                for child in list(children):
                    if child.task and child.task[1] is not None and now >= child.task[1]:
                        retire(child)
                        child.kill()
                        yield child.task[0], _over_budget(budget, now - child.task[2])
                        if pending:
                            spawn()
                    elif not child.ready and now >= child.started + STARTUP_TIMEOUT:
                        child.kill()
                        raise TheoremBaseError("a worker process did not start within "
                                               f"{STARTUP_TIMEOUT:g} s")
        finally:
            for child in children:
                child.kill()
            self.discard()
            sel.close()


_DASK_LOCAL = threading.local()  # one engine process per Dask worker thread


def dask_task(payload: dict, budget: float | None) -> dict:
    """Run one payload inside a Dask worker, through a persistent killable worker process.

    Each worker thread keeps its own engine process, so workers with several
    threads run several tests at once; an overrun kills that process and the
    next test starts a fresh one.
    """
    child = getattr(_DASK_LOCAL, "child", None)
    if child is None or child.proc.poll() is not None:
        child = _DASK_LOCAL.child = _Child()
    outcome = child.run(payload, budget)
    if child.proc.poll() is not None or outcome.get("status") == "inconclusive":
        _DASK_LOCAL.child = None
    return outcome


class DaskExecutor:
    """Run payloads on a Dask cluster: a new LocalCluster of processes, or ``scheduler``."""

    name = "dask"

    def __init__(self, jobs: int = 1, scheduler: str | None = None):
        self.jobs = max(1, int(jobs))
        self.scheduler = scheduler

    def prestart(self) -> None:
        """Nothing to warm up locally: the cluster starts when there is work."""

    def discard(self) -> None:
        """Nothing to discard."""

    def run(self, items, budget: float | None) -> Iterator[tuple[object, dict]]:
        """Yield ``(key, outcome)`` as tests finish; the caller (coordinator) writes SQLite."""
        items = list(items)
        if not items:
            return
        try:
            import logging

            from distributed import Client, LocalCluster, as_completed
        except ImportError:
            raise TheoremBaseError("--executor dask needs the [dask] extra: "
                                   "pip install 'cas-plugin[dask]'") from None
        cluster = None
        if self.scheduler:
            client = Client(self.scheduler)
        else:
            cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
            client = Client(cluster)
        try:
            futures = {}
            for key, payload in items:
                name = "cas-plugin-" + hashlib.sha256(repr(key).encode()).hexdigest()[:24]
                futures[client.submit(dask_task, payload, budget, key=name, pure=False)] = key
            for future in as_completed(futures):
                try:
                    outcome = future.result()
                except Exception as exc:  # the dask worker itself failed
                    outcome = {"status": "error", "reason": f"dask task failed: {exc!r}"}
                yield futures[future], outcome
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


# -- planning, building, checking ------------------------------------------------------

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

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.handle = open(self.path, "a+")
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


class _Progress:
    """A rich progress bar on a terminal; on a pipe (CI logs) one plain line per finished test."""

    def __init__(self, enabled: bool, total: int):
        from rich.console import Console

        self.console = Console(stderr=True)
        self.total, self.done = total, 0
        self.live = enabled and self.console.is_terminal
        self.plain = enabled and not self.live
        self.bar = None

    def __enter__(self):
        if self.live:
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                       TimeRemainingColumn)

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                MofNCompleteColumn(), TimeElapsedColumn(), TextColumn("ETA"),
                                TimeRemainingColumn(), console=self.console)
            self.bar.__enter__()
            self.job = self.bar.add_task("theorem base", total=self.total)
        return self

    def advance(self, label: str, verdict: str, seconds) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(self.job, advance=1, description=f"{label}: {verdict}")
        elif self.plain:
            took = "" if seconds is None else f" ({seconds:.1f} s)"
            print(f"[{self.done}/{self.total}] {label}: {verdict}{took}", file=sys.stderr,
                  flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)


def build(paths=None, base=None, *, jobs: int = 1, budget: float | None = DEFAULT_BUDGET,
          executor: str = "process", scheduler: str | None = None, rebuild: bool = False,
          progress: bool = True, wait: bool = True) -> BuildSummary:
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
    runner = DaskExecutor(jobs, scheduler) if executor == "dask" else ProcessExecutor(jobs)
    with _BuildLock(base, wait=wait):
        target = base.with_name(base.name + ".rebuild") if rebuild else base
        store = _open_target(target) if rebuild else Store(target, writable=True)
        try:
            store.put_meta()
            catalogue = discover(paths, store.known_texts(), before_parsing=runner.prestart)
            for m in catalogue.models:
                info = store.model_info(m.name)
                fields = m.index_fields()
                if info is None or any(info[k] != (list(v) if isinstance(v, tuple) else v)
                                       for k, v in fields.items() if k != "digest") \
                        or info["hash"] != m.digest or info["origin"] != "build":
                    store.put_model(**fields, origin="build")
            for c in catalogue.conditions:
                if store.condition(c.name) != {**asdict(c), "origin": "build"}:
                    store.put_condition(**asdict(c), origin="build")
            pruned = store.prune([m.name for m in catalogue.models],
                                 [c.name for c in catalogue.conditions])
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
            with _Progress(progress, len(tasks)) as bar:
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


def check(paths=None, base=None) -> list[str]:
    """What in the base is stale for the model files (empty when it is up to date).

    Reports missing, changed (hash differs) and removed models and given conditions,
    and missing identifiability and pair rows.  File paths are not compared: a renamed
    file invalidates nothing.

    Raises
    ------
    TheoremBaseError
        The base is missing, truncated, foreign or corrupt.
    """
    base = Path(shipped_base_path() if base is None else base)
    store = Store(base)
    try:
        catalogue = discover(paths, store.known_texts())
        problems = []
        stored = {m["name"]: m for m in store.models() if m["origin"] == "build"}
        for m in catalogue.models:
            if m.name not in stored:
                problems.append(f"model {m.name} ({m.path}) is not in the base")
            elif stored[m.name]["hash"] != m.digest:
                problems.append(f"model {m.name} ({m.path}) changed since the base was built")
        for name in sorted(set(stored) - {m.name for m in catalogue.models}):
            problems.append(f"model {name} is in the base but no longer in the model files")
        stored_c = set(store.condition_names())
        for c in catalogue.conditions:
            if store.condition(c.name) is None or store.condition(c.name)["given"] != c.given:
                problems.append(f"given condition {c.name} is missing or changed")
        for name in sorted(stored_c - {c.name for c in catalogue.conditions}):
            problems.append(f"given condition {name} is no longer in the model files")
        ident, pairs = store.result_keys()
        for m in catalogue.models:
            if m.digest not in ident:
                problems.append(f"identifiability of {m.name} is not stored")
        for a, b, given, label in _pairs(catalogue):
            if (a.digest, b.digest, given) not in pairs and \
                    (b.digest, a.digest, reverse_given(given)) not in pairs:
                problems.append(f"pair {label} is not stored")
        return problems
    finally:
        store.close()


def main(argv=None) -> int:
    """``python -m cas_plugin.base.builder``: ``--serve`` runs a worker, anything else is ``library build``."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--serve"]:
        return _serve(argv[1:])
    from cas_plugin.cli import main as cli_main

    return cli_main(["library", "build", *argv])


if __name__ == "__main__":
    sys.exit(main())
