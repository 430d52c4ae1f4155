"""A long-lived Singular process: scripts in, text out, with a deadline per script.

Starting ``Singular`` costs about 15 ms; a script sent to a running process costs about
0.4 ms.  The modular decisions send hundreds of small systems per verdict, so one process
per Python process is kept and fed through its standard input (the way Sage's pexpect
interface drives it).  A script that runs past its deadline kills the process (a Gröbner
basis cannot be interrupted politely); the next script starts a new one.
"""

from __future__ import annotations

import functools
import os
import selectors
import shutil
import subprocess
import threading
import time

from cas_plugin.errors import BudgetExceededError, ComputationError

__all__ = ["INSTALL_HINT", "SingularSession", "die_with_parent", "end_process", "format_mod_p",
           "killed_with_parent", "run_all", "session", "side_by_side", "singular_path"]

INSTALL_HINT = "apt-get install --no-install-recommends singular"
_END = "@@cas_plugin_end@@"


@functools.lru_cache(maxsize=None)
def singular_path() -> str | None:
    """The Singular executable on PATH, or None (looked up once per process: every ideal asks)."""
    return shutil.which("Singular")


def die_with_parent():
    """Linux: the kernel kills Singular when its parent dies (a killed worker leaves no basis
    computing behind it); elsewhere Singular ends at the end of its input."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, 9)  # PR_SET_PDEATHSIG, SIGKILL
    except (OSError, AttributeError):
        pass


@functools.lru_cache(maxsize=None)
def _setpriv() -> str | None:
    """util-linux's ``setpriv`` if it can set the parent-death signal here (checked once)."""
    exe = shutil.which("setpriv")
    try:
        ok = exe and subprocess.run([exe, "--pdeathsig", "KILL", "true"], capture_output=True,
                                    timeout=5).returncode == 0
    except (OSError, subprocess.SubprocessError):
        ok = False
    return exe if ok else None


def killed_with_parent(argv: list[str]) -> tuple[list[str], dict]:
    """``argv`` and the :class:`subprocess.Popen` options of a child that dies with this process.

    ``setpriv --pdeathsig KILL`` sets the signal and runs ``argv``: a ``preexec_fn`` would do
    the same, but it makes Popen fork this whole process instead of spawning (measured here:
    5-13 ms per start against 0.2 ms, and a timed-out trial restarts Singular).

    >>> argv, options = killed_with_parent(["Singular", "-q"])
    >>> argv[-2:], sorted(options) in ([], ["preexec_fn"])
    (['Singular', '-q'], True)
    """
    exe = _setpriv()
    if exe:
        return [exe, "--pdeathsig", "KILL", *argv], {}
    return list(argv), {"preexec_fn": die_with_parent}


def end_process(proc) -> None:
    """Kill a piped child process (it may be inside a long computation), reap it and close
    its pipes (a Singular session, a unit server)."""
    try:
        proc.kill()
        proc.wait()
    except OSError:
        pass
    for stream in (proc.stdin, proc.stdout):
        try:
            stream.close()
        except OSError:
            pass


class SingularSession:
    """One ``Singular -q`` process read and written through pipes.

    Examples
    --------
    >>> s = SingularSession()
    >>> s.run("ring r = 7, (x), dp; print(std(ideal(x^2 - 1, x - 1)));") if s.available else "x-1\\n"
    'x-1\\n'
    """

    def __init__(self):
        self.exe = singular_path()
        self.proc = None
        self.scripts = 0

    @property
    def available(self) -> bool:
        return self.exe is not None

    def _start(self):
        if self.exe is None:
            raise ComputationError("Singular is not installed", backend="singular",
                                   detail=INSTALL_HINT)
        argv, options = killed_with_parent([self.exe, "-q", "--no-rc", "--no-warn"])
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, bufsize=0, **options)

    def close(self):
        """End the process (killed: it may be inside a long computation)."""
        if self.proc is not None:
            end_process(self.proc)
            self.proc = None

    def run(self, script: str, timeout: float | None = None) -> str:
        """Run ``script`` and return what it printed; errors raise ComputationError.

        Raises
        ------
        BudgetExceededError
            The script did not finish within ``timeout`` seconds (the process is killed).
        """
        self.send(script)
        return self.receive(None if timeout is None else time.monotonic() + timeout, timeout)

    def send(self, script: str) -> None:
        """Start ``script`` (its output is read by :meth:`receive`)."""
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        try:
            self.proc.stdin.write((script + f'\nprint("{_END}");\n').encode())
            self.proc.stdin.flush()
        except OSError as exc:
            self.close()
            raise ComputationError("Singular stopped unexpectedly", backend="singular",
                                   detail=str(exc)) from None

    def receive(self, deadline: float | None, timeout: float | None = None) -> str:
        """The output of the script sent last, read until ``deadline`` (``time.monotonic``)."""
        proc = self.proc
        chunks, tail = [], b""
        marker = (_END + "\n").encode()
        with selectors.DefaultSelector() as waiting:
            waiting.register(proc.stdout, selectors.EVENT_READ)
            while not tail.endswith(marker):
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and (left <= 0 or not waiting.select(left)):
                    self.close()
                    raise BudgetExceededError(f"Singular exceeded the budget of {timeout:.3g} s",
                                              budget=timeout, backend="singular")
                chunk = os.read(proc.stdout.fileno(), 1 << 16)
                if not chunk:
                    self.close()
                    raise ComputationError("Singular stopped unexpectedly", backend="singular",
                                           detail=b"".join(chunks)[-2000:].decode(errors="replace"))
                chunks.append(chunk)
                tail = (tail + chunk)[-len(marker) - 1:]
        self.scripts += 1
        out = b"".join(chunks).decode(errors="replace")[:-len(marker)]
        if "? " in out:
            raise ComputationError("Singular reported an error", backend="singular",
                                   detail=out[-2000:])
        return out


_SESSIONS: dict[tuple[int, int], SingularSession] = {}


def session(slot: int = 0) -> SingularSession:
    """The Singular session of this thread of this process (``slot``: a second one beside it).

    A forked child gets its own (the parent's pipes are not its to use), and so does every
    thread (a Dask worker runs tasks in threads; one pipe cannot carry two conversations).
    """
    key = (os.getpid(), threading.get_ident(), slot)
    s = _SESSIONS.get(key)
    if s is None:
        for other in [k for k in _SESSIONS if k[0] != key[0]]:
            del _SESSIONS[other]
        s = _SESSIONS[key] = SingularSession()
    return s


def format_mod_p(zpoly, prime: int, names) -> str:
    """An integer polynomial as Singular text with coefficients reduced modulo ``prime``.

    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y"), "degrevlex")
    >>> x, y = ctx.gens()
    >>> format_mod_p(3*x**2*y - 10, 7, ["v1", "v2"])
    '3*v1^2*v2+4'
    """
    parts = []
    for monom, coeff in zip(zpoly.monoms(), zpoly.coeffs()):
        c = int(coeff) % prime
        if c == 0:
            continue
        factors = [str(c)] if c != 1 or not any(monom) else []
        factors += [names[i] if e == 1 else f"{names[i]}^{e}" for i, e in enumerate(monom) if e]
        parts.append("*".join(factors))
    return "+".join(parts) or "0"


def _usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover -- not Linux
        return os.cpu_count() or 1


# scripts side by side in two processes where this process may use two cores; the parallel
# builds and cross-checks turn it off in their workers (their workers already fill the cores):
# $CAS_PLUGIN_SIDE_BY_SIDE=0 for the build's worker processes, side_by_side(False) in forks
_SIDE_BY_SIDE = [_usable_cpus() >= 2 and os.environ.get("CAS_PLUGIN_SIDE_BY_SIDE", "1") != "0"]


def side_by_side(enabled: bool | None = None) -> bool:
    """Whether :func:`run_all` runs its scripts side by side; ``enabled`` sets it.

    >>> before = side_by_side()
    >>> side_by_side(False), side_by_side(before) == before
    (False, True)
    """
    if enabled is not None:
        _SIDE_BY_SIDE[0] = bool(enabled)
    return _SIDE_BY_SIDE[0]


def run_all(scripts, timeout: float | None = None) -> list[str]:
    """The outputs of ``scripts``, each within ``timeout`` seconds.

    Side by side (:func:`side_by_side`): script ``k`` goes to session ``k`` and all are read
    against one deadline, so each has the same ``timeout`` of its own core as when they run one
    after the other -- which they do otherwise.  If one fails, the sessions not yet read are
    ended (their pending output must not answer the next script).

    Examples
    --------
    >>> run_all(["print(1 + 1);", "print(2 + 2);"]) if singular_path() else ["2\\n", "4\\n"]
    ['2\\n', '4\\n']
    """
    scripts = list(scripts)
    if not side_by_side() or len(scripts) < 2:
        return [session().run(script, timeout) for script in scripts]
    sessions = [session(k) for k in range(len(scripts))]
    deadline = None if timeout is None else time.monotonic() + timeout
    outs: list[str] = []
    try:
        for s, script in zip(sessions, scripts):
            s.send(script)
        for s in sessions:
            outs.append(s.receive(deadline, timeout))
    except BaseException:
        for s in sessions[len(outs):]:
            s.close()
        raise
    return outs
