"""A lean process that decides ``1 in ideal`` over Q within a deadline (the search trials).

A Gröbner basis in python-flint is one C call that cannot be interrupted, so a trial with a
time limit must run outside the engine's process, to be killed at its deadline.  Forking the
engine for each trial costs 7-13 ms on this project's machines (fork and exit of a process
that holds NumPy, SymPy and the models; even a bare Python forks in 0.9 ms there), and a
catalogue pair makes hundreds of trials, nearly all decided in well under a millisecond.
So a server process that imports only python-flint computes them, one after the other: the
engine sends a trial as one line (its deadline, then JSON: the variable names, and the
polynomials as flint prints them, or by key those it sent before) and reads ``1`` (unit),
``0`` (not), ``e`` (the basis failed) or ``x`` (the trial could not be read).  At the
deadline the engine kills the server and starts the next one at once; it announces ``r``
once flint is imported, and the engine waits for that before a deadline starts, so a trial's
time is never spent booting.

Each thread of an engine process has its own server, started on first use; the kernel kills
it when that thread ends (Linux's parent-death signal), so no basis outlives the engine.
Run by :func:`decide_unit` as ``python -m cas_plugin.algebra.unit_server``, never by hand;
the module imports nothing of the engine, so the server stays lean.
"""

from __future__ import annotations

import importlib
import itertools
import json
import os
import selectors
import subprocess
import sys
import threading
from pathlib import Path

__all__ = ["BOOT_SECONDS", "HELD_POLYNOMIALS", "decide_unit", "serve"]

HELD_POLYNOMIALS = 20_000
"""Polynomials a server holds for later trials (see ``_Server.encode``) before it starts afresh."""

BOOT_SECONDS = 30.0
"""How long the engine waits for a new server to import flint (a loaded machine: 0.1 s when
idle) before it gives up on servers in that process and forks for its trials instead."""

_ANSWERS = {b"1": True, b"0": False}
_LOCAL = threading.local()  # this thread's server: (owner pid, _Server)
_UNAVAILABLE: set[int] = set()  # engine processes where a server failed to start


class _Server:
    """The engine side: one server process, its pipes, and whether it announced itself."""

    def __init__(self):
        from cas_plugin.algebra.singular import killed_with_parent

        # the package this module came from, whether installed or on a path set at run time
        root = str(Path(__file__).resolve().parents[2])
        path = os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH"))))
        argv, options = killed_with_parent([sys.executable, "-m",
                                            "cas_plugin.algebra.unit_server"])
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     bufsize=0, env=dict(os.environ, PYTHONPATH=path), **options)
        self.ready = False
        self.sent: dict[int, tuple] = {}  # id(z) -> (z, key): the polynomials the server holds
        self.keys = itertools.count()

    def encode(self, zpolys, seconds: float) -> bytes:
        """The request for ``zpolys``: what the server holds goes by its key, the rest as flint
        prints it.  The trials of one search are subsets of one system (a deletion filter
        sends each equation in hundreds of them), so most trials are keys only, and neither
        side prints or parses a polynomial twice.  ``self.sent`` holds each ``z``, so its
        ``id`` is not reused; past :data:`HELD_POLYNOMIALS` both sides start afresh."""
        reset = len(self.sent) + len(zpolys) > HELD_POLYNOMIALS
        if reset:
            self.sent.clear()
        fresh, keys = [], []
        for z in zpolys:
            hit = self.sent.get(id(z))
            if hit is None or hit[0] is not z:
                hit = self.sent[id(z)] = (z, next(self.keys))
                fresh.append([hit[1], str(z)])
            keys.append(hit[1])
        body = json.dumps({"names": zpolys[0].context().names(), "new": fresh, "g": keys,
                           "reset": reset}, separators=(",", ":"))
        return f"{seconds!r} {body}\n".encode()

    def read(self, seconds: float | None) -> bytes:
        """The next one-byte message, b"" at EOF or when none came within ``seconds``."""
        out = self.proc.stdout.fileno()
        with selectors.DefaultSelector() as waiting:  # no FD_SETSIZE limit, unlike select()
            waiting.register(out, selectors.EVENT_READ)
            if not waiting.select(seconds):
                return b""
        return os.read(out, 2)[:1]

    def ask(self, request: bytes, seconds: float) -> bytes:
        """The answer to ``request`` within ``seconds``; b"" if none came (or the server died).

        Raises
        ------
        OSError
            The server did not announce itself (it cannot start in this environment).
        """
        if not self.ready:
            if self.read(BOOT_SECONDS) != b"r":
                raise OSError("the unit server did not start")
            self.ready = True
        try:
            self.proc.stdin.write(request)
            self.proc.stdin.flush()
        except BrokenPipeError:  # it died since it announced itself: like a death inside a basis
            return b""
        return self.read(seconds)

    def close(self):
        """Kill the server (it may be inside a long basis) and reap it."""
        from cas_plugin.algebra.singular import end_process

        end_process(self.proc)


def _server() -> _Server:
    """This thread's server, started if there is none (or it belongs to a forked parent)."""
    owned = getattr(_LOCAL, "server", None)
    if owned is not None and owned[0] == os.getpid() and owned[1].proc.poll() is None:
        return owned[1]
    if owned is not None and owned[0] == os.getpid():
        owned[1].close()  # it died: reap it
    if os.getpid() in _UNAVAILABLE:
        raise OSError("no unit server in this process")
    try:
        _LOCAL.server = (os.getpid(), _Server())
    except OSError:  # no process can be started here
        _UNAVAILABLE.add(os.getpid())
        raise
    return _LOCAL.server[1]


def decide_unit(zpolys, seconds: float) -> bool | None:
    """Whether the integer polynomials ``zpolys`` generate the unit ideal: True, False, or
    None when the server did not answer within ``seconds`` (it is killed and replaced).

    Raises
    ------
    OSError
        No server can run in this process, or it could not read the trial (the caller
        forks itself instead).
    ArithmeticError
        The basis failed in the server (the caller computes in-process, where the error
        surfaces).

    Examples
    --------
    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y"), "degrevlex")
    >>> x, y = ctx.gens()
    >>> decide_unit([x * y - 1, x], 5.0), decide_unit([x * y - 1, x - 2], 5.0)
    (True, False)
    """
    gens = [z for z in zpolys if not z.is_zero()]
    if not gens:
        return False
    if any(z.is_constant() for z in gens):
        return True
    server = _server()
    try:
        answer = server.ask(server.encode(gens, seconds), seconds)
    except OSError:  # it could not start
        server.close()
        _UNAVAILABLE.add(os.getpid())
        raise
    if answer in _ANSWERS:
        return _ANSWERS[answer]
    if answer == b"e":
        raise ArithmeticError("the unit server's basis failed")
    # past the deadline, or the server died inside the basis (out of memory, say), or it
    # could not read the trial (what it holds is then unknown): the next server boots
    # while the engine goes on
    server.close()
    try:
        _LOCAL.server = (os.getpid(), _Server())
    except OSError:  # the next trial tries again (or forks)
        _LOCAL.server = None
    if answer == b"x":
        raise OSError("the unit server could not read the trial")
    return None


def _is_unit(polys) -> bool:
    """1 in the ideal: a Gröbner basis of it then holds a constant (its leading term divides 1)."""
    import flint

    basis = flint.fmpz_mpoly_vec(polys, polys[0].context()).buchberger_naive()
    return any(basis[i].is_constant() for i in range(len(basis)))


_HELD: dict[int, object] = {}  # the server's side of _Server.sent: key -> fmpz_mpoly


def _answer(line: bytes) -> bytes:
    """``1``, ``0``, ``e`` (the basis failed) or ``x`` (the trial could not be read)."""
    import flint

    try:
        request = json.loads(line.partition(b" ")[2])
        if request["reset"]:
            _HELD.clear()
        ctx = flint.fmpz_mpoly_ctx.get(tuple(request["names"]), "degrevlex")
        for key, text in request["new"]:
            _HELD[key] = flint.fmpz_mpoly(text, ctx)
        polys = [_HELD[key] for key in request["g"]]
    except Exception:  # a name flint does not parse, say
        return b"x"
    try:
        return b"1" if _is_unit(polys) else b"0"
    except Exception:
        return b"e"


def serve(stdin=None, stdout=None) -> int:
    """The server loop: ``r`` once ready, then a one-byte answer per request line, until EOF."""
    importlib.import_module("flint")  # before announcing readiness: no deadline waits for it

    stdin = sys.stdin.buffer if stdin is None else stdin
    stdout = sys.stdout.buffer if stdout is None else stdout
    stdout.write(b"r\n")
    stdout.flush()
    for line in stdin:
        if line.strip():
            stdout.write(_answer(line) + b"\n")
            stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(serve())
