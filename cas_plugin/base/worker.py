"""The worker process of a build: ``python -m cas_plugin.base.worker --serve``.

It reads tests as JSON lines on stdin (:func:`cas_plugin.base.outcome.run_payload`
payloads) and answers each with its outcome as one JSON line on the original stdout;
anything the engine prints goes to ``/dev/null`` instead, so it cannot corrupt the
protocol.  It imports the engine before announcing ``{"ready": true}``, and exits when
its input ends or its parent (the coordinator, :mod:`cas_plugin.base.executors`) dies,
even while the engine sits in a long C call (Linux's parent-death signal).

Each worker caps its address space (``RLIMIT_AS``) at :data:`WORKER_MEMORY`, or at
``$CAS_PLUGIN_WORKER_MEMORY`` (bytes, or a number with ``K``, ``M``, ``G`` or ``T``;
``unlimited`` for none), once the engine is imported: a test that runs out of memory
becomes an ``inconclusive`` outcome with the reason "memory limit" instead of taking the
machine or the build down.
"""

from __future__ import annotations

import json
import os
import re
import sys
import threading
import time
from importlib import import_module

from cas_plugin.base.outcome import memory_outcome, run_payload
from cas_plugin.errors import ModelError

__all__ = ["MEMORY_VARIABLE", "WORKER_MEMORY", "main", "memory_limit", "serve"]

WORKER_MEMORY = 4 << 30
"""Default address-space ceiling of a worker process, in bytes (4 GiB)."""

MEMORY_VARIABLE = "CAS_PLUGIN_WORKER_MEMORY"
"""The environment variable that overrides :data:`WORKER_MEMORY`."""

_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def memory_limit(environ=None) -> int | None:
    """The worker's address-space ceiling in bytes (``None``: unlimited).

    >>> memory_limit({}) == WORKER_MEMORY, memory_limit({MEMORY_VARIABLE: "512M"})
    (True, 536870912)
    >>> memory_limit({MEMORY_VARIABLE: "unlimited"}) is None
    True
    """
    text = (os.environ if environ is None else environ).get(MEMORY_VARIABLE, "").strip()
    if not text:
        return WORKER_MEMORY
    if text.lower() in ("unlimited", "none"):
        return None
    match = re.fullmatch(r"(\d{1,16})\s*([KMGT]?)(?:i?B)?", text, re.IGNORECASE)
    if not match or int(match.group(1)) == 0:
        raise ModelError("not a memory size", field=f"${MEMORY_VARIABLE}", value=text[:40],
                         hint="use bytes or a number with K, M, G or T (binary units), e.g. 4G, "
                              "or 'unlimited'")
    return int(match.group(1)) * _UNITS[match.group(2).upper()]


def _limit_memory() -> int | None:
    """Apply :func:`memory_limit` as ``RLIMIT_AS`` (never above the hard limit)."""
    try:
        import resource

        limit = memory_limit()
    except (ImportError, ModelError):  # not POSIX; a bad value is refused by the coordinator
        return None
    if limit is None:
        return None
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = limit if hard == resource.RLIM_INFINITY else min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    return limit


def _die_with_parent(parent: int) -> None:
    """Have Linux kill this worker when the thread that started it exits.

    The watchdog thread of :func:`serve` cannot run while the engine sits in a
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


def serve(argv=()) -> int:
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
    for module in ("cas_plugin.engine.distinguishability", "cas_plugin.engine.identifiability"):
        import_module(module)  # warm up before announcing readiness

    limit = _limit_memory()
    # encoded before any test runs: at the limit, even a small allocation may fail
    out_of_memory = json.dumps(memory_outcome(limit)).encode("utf-8") + b"\n"
    generic = memory_outcome()["reason"]  # what run_payload records (it does not know the limit)
    channel.write(b'{"ready": true}\n')
    channel.flush()
    for line in sys.stdin.buffer:
        if line.strip():
            try:
                outcome = run_payload(json.loads(line))
                if outcome.get("reason") == generic:
                    outcome = {**memory_outcome(limit), "seconds": outcome.get("seconds", 0.0)}
                answer = json.dumps(outcome).encode("utf-8") + b"\n"
            except MemoryError:
                answer = out_of_memory
            channel.write(answer)
            channel.flush()
    return 0


def main(argv=None) -> int:
    """``python -m cas_plugin.base.worker --serve [--die-with-parent]``: run a worker."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] != ["--serve"]:
        print("usage: python -m cas_plugin.base.worker --serve [--die-with-parent]\n"
              "(a build's worker process; run builds with `cas-plugin library build`)",
              file=sys.stderr)
        return 2
    return serve(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
