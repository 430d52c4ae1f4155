"""Where the tests of a build run: killable worker processes, locally or inside Dask.

Each test runs in a worker *process* (:mod:`cas_plugin.base.worker`) that receives
the models' file text as JSON lines and answers with the result's JSON, so no SymPy
object ever crosses a process boundary.  A worker that exceeds the per-test budget is
killed (``SIGKILL``) and replaced; its test becomes an ``inconclusive`` outcome saying
so (:func:`cas_plugin.base.outcome.over_budget`).  Workers run with
``PYTHONHASHSEED=0`` and die with the coordinator, even after a ``kill -9`` of it.

:class:`ProcessExecutor` runs ``jobs`` such workers; :class:`DaskExecutor` runs the
same workers inside Dask workers (a ``distributed.LocalCluster`` of processes, or an
existing scheduler); :func:`compute_outcome` runs one test on model objects, in this
process or, under a budget, in a killable worker kept for the next test.  The executors
only yield outcomes: the coordinator (:func:`cas_plugin.base.builder.build`) writes SQLite.

Why not a pool library: ``pebble.ProcessPool`` (per-task timeouts) starts its workers
with :mod:`multiprocessing`, which refuses to start children inside a Dask worker (a
daemonic process: "daemonic processes are not allowed to have children"), forks them
with the coordinator's random hash seed (or gives spawned ones a fresh random seed)
instead of ``PYTHONHASHSEED=0``, and leaves a worker busy in a test running after a
``kill -9`` of the coordinator; ``loky`` has no per-task timeout (a running future
cannot be cancelled).  A worker here is a plain ``subprocess`` speaking JSON lines.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import selectors
import subprocess
import sys
import threading
import time
from collections import deque
from typing import Iterator

from cas_plugin.base.outcome import compute_here, over_budget
from cas_plugin.base.records import model_record
from cas_plugin.base.worker import memory_limit
from cas_plugin.errors import ComputationError, MissingExtraError, TheoremBaseError
from cas_plugin.paths import ROOT

__all__ = ["CONNECT_TIMEOUT", "DaskExecutor", "ProcessExecutor", "STARTUP_TIMEOUT", "WORKER_COMMAND",
           "compute_outcome", "dask_task"]

CONNECT_TIMEOUT = 3.0
"""Seconds to reach an existing Dask scheduler (``--scheduler``) before the build fails."""

STARTUP_TIMEOUT = 120.0
"""Seconds a fresh worker may take to import the engine."""

WORKER_COMMAND = (sys.executable, "-m", "cas_plugin.base.worker", "--serve")
"""How a worker process is started (see :mod:`cas_plugin.base.worker`)."""

_ROOT = ROOT if (ROOT / "pyproject.toml").is_file() else None
"""The source checkout workers import the package from (their ``PYTHONPATH`` and working
folder); ``None`` in an installed wheel, where the interpreter finds the package itself."""


def compute_outcome(model_a, model_b=None, given: str = "", budget: float | None = None) -> dict:
    """Outcome of one test on model objects: in this process, or in a killable worker if budgeted
    (one kept per thread for the tests that follow: see :func:`_run_kept`).

    This is the default ``compute`` of :class:`cas_plugin.base.queries.TheoremBase`.
    """
    if budget is None:
        return compute_here(model_a, model_b, given)
    from cas_plugin.algebra.singular import side_by_side

    specs = [model_record(m).payload() for m in (model_a, model_b) if m is not None]
    # the one computation running: as it would run here
    return _run_kept(_KEPT, {"models": specs, "given": given}, budget, side_by_side())


_KEPT = threading.local()  # this thread's worker for compute_outcome
_ALL_KEPT: list = []  # (pid, _Child) of every thread's kept worker, closed at exit


def _run_kept(local, payload: dict, budget: float | None, side_by_side: bool = False) -> dict:
    """``payload`` run in the worker ``local`` (a thread-local) keeps from one test to the next.

    A task analysis asks for tens of tests: a worker per test paid its start (0.6 s of
    imports, then Singular and the unit server) every time, and lost what the engine keeps
    per process (a force-torque state's observation, seconds, asked by every pair with it;
    see :func:`cas_plugin.engine.observation.observed`).  A worker is replaced at the next
    test when it died, was killed at its budget or answered ``inconclusive`` (perhaps at its
    memory ceiling), and when a fresh one would differ: another process (a fork), another
    environment or ``side_by_side`` setting.
    """
    started_as = (os.getpid(), side_by_side, dict(os.environ))
    kept = getattr(local, "kept", None)
    if kept is None or kept[0] != started_as or kept[1].proc.poll() is not None:
        if kept is not None and kept[0][0] == os.getpid():
            kept[1].kill()
        kept = local.kept = (started_as, _Child(side_by_side))
        _ALL_KEPT[:] = [(p, c) for p, c in _ALL_KEPT if p == os.getpid() and c.proc.poll() is None]
        _ALL_KEPT.append((os.getpid(), kept[1]))
    outcome = kept[1].run(payload, budget)
    if outcome.get("status") == "inconclusive":
        kept[1].kill()
        local.kept = None
    return outcome


@atexit.register
def _close_kept() -> None:
    for pid, child in _ALL_KEPT:
        if pid == os.getpid() and child.proc.poll() is None:
            child.close()


class _Child:
    """One worker process speaking JSON lines; killed when a test overruns its budget."""

    def __init__(self, side_by_side: bool = False):
        # a worker among others keeps to one core: its two primes one after the other
        env = dict(os.environ, PYTHONHASHSEED="0",
                   CAS_PLUGIN_SIDE_BY_SIDE="1" if side_by_side else "0")
        if _ROOT is not None:
            env["PYTHONPATH"] = os.pathsep.join(
                [str(_ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        command = list(WORKER_COMMAND)
        if threading.current_thread() is threading.main_thread():
            # the kernel's parent-death signal follows the spawning thread: only the main
            # thread lives as long as the coordinator (Dask runs tasks in pool threads)
            command.append("--die-with-parent")
        self.proc = subprocess.Popen(command,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, env=env,
                                     cwd=None if _ROOT is None else str(_ROOT))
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
            return over_budget(budget, time.monotonic() - start)
        if line is None:
            return self.died()
        return json.loads(line)



class ProcessExecutor:
    """Run payloads on ``jobs`` local worker processes, killing any that overrun the budget."""

    name = "process"

    def __init__(self, jobs: int = 1):
        memory_limit()  # refuse a bad $CAS_PLUGIN_WORKER_MEMORY before any worker starts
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
                                f"{child.proc.wait()}); try `python -m cas_plugin.base.worker --serve`"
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
                            (key, deadline, begun), child.task = child.task, None
                            now = time.monotonic()
                            # a result read after its deadline is over budget, as if the
                            # kill below had come first (which of the two wins is a race)
                            yield key, (over_budget(budget, now - begun)
                                        if deadline is not None and now > deadline
                                        else json.loads(line))
                now = time.monotonic()
                for child in list(children):
                    if child.task and child.task[1] is not None and now >= child.task[1]:
                        retire(child)
                        child.kill()
                        yield child.task[0], over_budget(budget, now - child.task[2])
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
    return _run_kept(_DASK_LOCAL, payload, budget)


class DaskExecutor:
    """Run payloads on a Dask cluster: a new LocalCluster of processes, or ``scheduler``."""

    name = "dask"

    def __init__(self, jobs: int = 1, scheduler: str | None = None):
        import importlib.util

        if importlib.util.find_spec("distributed") is None:  # refuse before any work starts
            raise MissingExtraError("--executor dask", "dask")
        self.jobs = max(1, int(jobs))
        self.scheduler = scheduler
        memory_limit()  # refuse a bad $CAS_PLUGIN_WORKER_MEMORY before any work starts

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
            raise MissingExtraError("--executor dask", "dask") from None
        cluster = None
        if self.scheduler:
            try:
                client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ComputationError(
                    f"cannot reach the Dask scheduler at {self.scheduler} within "
                    f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__}: {str(exc)[:200]}); start it or "
                    "check --scheduler") from None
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
