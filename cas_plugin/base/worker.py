"""The worker process of a build: ``python -m cas_plugin.base.worker --serve``.

It reads tests as JSON lines on stdin (:func:`cas_plugin.base.outcome.run_payload`
payloads) and answers each with its outcome as one JSON line on the original stdout;
anything the engine prints goes to ``/dev/null`` instead, so it cannot corrupt the
protocol.  It imports the engine before announcing ``{"ready": true}``, and exits when
its input ends or its parent (the coordinator, :mod:`cas_plugin.base.executors`) dies,
even while the engine sits in a long C call (Linux's parent-death signal).
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from importlib import import_module

from cas_plugin.base.outcome import run_payload

__all__ = ["main", "serve"]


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

    channel.write(b'{"ready": true}\n')
    channel.flush()
    for line in sys.stdin.buffer:
        if line.strip():
            outcome = run_payload(json.loads(line))
            channel.write(json.dumps(outcome).encode("utf-8") + b"\n")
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
