"""The ``cas-plugin`` command line: JSON on stdout, messages on stderr.

Exit codes: 0 any verdict, 2 bad input, 3 computation failure or budget exceeded.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys

from cas_plugin._version import __version__
from cas_plugin.errors import CasPluginError, ComputationError, ModelError, quote

__all__ = ["EXIT_BAD_INPUT", "EXIT_COMPUTATION", "EXIT_OK", "build_parser", "cap_jobs", "emit",
           "main", "non_negative_int", "positive_int", "run_within", "seconds", "seconds_or_zero"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_COMPUTATION = 0, 2, 3


def _number(text: str, kind):
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{quote(text, 40)!s} is not {'an integer' if kind is int else 'a number'}") from None


def _budget(text: str, zero: bool) -> float:
    value = _number(text, float)
    if not math.isfinite(value) or value < 0 or (value == 0 and not zero):
        raise argparse.ArgumentTypeError(f"{quote(text, 40)} seconds: the budget must be a "
                                         f"finite number {'>=' if zero else '>'} 0")
    return value


def seconds(text: str) -> float:
    """An argparse type: a finite number of seconds > 0 (``nan``, ``inf``, 0 and -1 refused)."""
    return _budget(text, zero=False)


def seconds_or_zero(text: str) -> float:
    """An argparse type: a finite number of seconds >= 0 (0 has a documented meaning)."""
    return _budget(text, zero=True)


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0 (seeds)."""
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is negative; use an integer >= 0")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (worker counts)."""
    value = _number(text, int)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value}: use an integer >= 1")
    return value


def cap_jobs(jobs: int, items: int | None = None) -> int:
    """``jobs`` capped by the CPUs of this machine (and ``items``, the work items), noted on stderr."""
    import os

    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    limit = max(1, cpus or 1)
    reason = f"{limit} CPU(s)"
    if items is not None and 0 < items < limit:
        limit, reason = items, f"{items} work item(s)"
    if jobs > limit:
        print(f"cas-plugin: note: --jobs {jobs} capped to {limit} ({reason})", file=sys.stderr)
        return limit
    return jobs


def build_parser() -> argparse.ArgumentParser:
    from cas_plugin.commands import COMMAND_MODULES

    parser = argparse.ArgumentParser(
        prog="cas-plugin",
        description="Distinguishability and identifiability of contact-state models.")
    parser.add_argument("--version", action="version", version=f"cas-plugin {__version__}")
    parser.add_argument("--library", metavar="DIR", type=_library_folder,
                        help="model library folder to use instead of the shipped one (sets "
                             "$CAS_PLUGIN_LIBRARY for this run and its workers)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    library = sub.add_parser("library", help="the principal-contact catalogue and theorem base")
    library_sub = library.add_subparsers(dest="library_command", metavar="ACTION")
    library.set_defaults(func=lambda args: _usage(library))
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__package__}.commands.{name}":
                raise
            continue
        module.register(sub, library_sub)
    return parser


def _library_folder(text: str) -> str:
    """``--library DIR``: an existing folder, exported as ``$CAS_PLUGIN_LIBRARY`` at parse time."""
    import os

    if not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{quote(text)}: not a folder")
    os.environ["CAS_PLUGIN_LIBRARY"] = os.path.abspath(text)
    return text


def _usage(parser) -> int:
    parser.print_help(sys.stderr)
    return EXIT_BAD_INPUT


def emit(data, as_json: bool, text: str | None = None) -> None:
    """Write a result: stable JSON (sorted keys) with ``--json``, else the readable text."""
    if as_json:
        json.dump(data, sys.stdout, indent=2, sort_keys=True)
        sys.stdout.write("\n")
    else:
        text = text if text is not None else json.dumps(data, indent=2)
        sys.stdout.write(_printable(text) + "\n")


_CONTROL = {c: f"\\x{c:02x}" for c in (*range(0x00, 0x09), *range(0x0b, 0x20), 0x7f)}


def _printable(text: str) -> str:
    """Text for a terminal: control characters (ESC ...) escaped; newlines and tabs kept."""
    return text.translate(_CONTROL)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    seconds = getattr(args, "command_budget", None)
    if seconds is not None:
        return run_within(seconds, _dispatch, args)
    return _dispatch(args)


def run_within(seconds: float, func, *args) -> int:
    """``func(*args)`` (an exit code) in a forked child killed at ``seconds``: then exit 3.

    The whole command runs in the child -- reading and expanding the model files included
    -- in a process group of its own, so a Gröbner basis in Singular (a grandchild) ends
    with it.  The parent only waits, so the budget holds to the scheduler's precision.
    """
    import os
    import time

    if not hasattr(os, "fork"):
        return func(*args)
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # child: run, flush, leave without the parent's cleanup handlers
        code = EXIT_COMPUTATION
        try:
            os.setpgid(0, 0)
            code = func(*args)
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            finally:
                os._exit(code if isinstance(code, int) else 0)
    try:
        os.setpgid(pid, pid)  # also here: whichever runs first, the group exists
    except OSError:
        pass
    deadline = time.monotonic() + seconds
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                code = os.waitstatus_to_exitcode(status)
                return code if code >= 0 else EXIT_COMPUTATION
            if time.monotonic() >= deadline:
                break
            time.sleep(0.005)
    except BaseException:
        _kill_group(pid)
        raise
    _kill_group(pid)
    print(f"cas-plugin: computation stopped: the budget of {seconds:g} s was reached "
          "(--budget; nothing was stored)", file=sys.stderr)
    return EXIT_COMPUTATION


def _kill_group(pid: int) -> None:
    import os
    import signal

    for kill in (lambda: os.killpg(pid, signal.SIGKILL), lambda: os.kill(pid, signal.SIGKILL)):
        try:
            kill()
        except OSError:
            pass
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass


def _dispatch(args) -> int:
    try:
        return int(args.func(args) or 0)
    except ModelError as exc:
        print(f"cas-plugin: error: {_printable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ComputationError as exc:
        detail = f"\n{exc.detail}" if getattr(exc, "detail", None) else ""
        print(f"cas-plugin: computation failed: {_printable(str(exc) + detail)}", file=sys.stderr)
        return EXIT_COMPUTATION
    except CasPluginError as exc:
        print(f"cas-plugin: error: {_printable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # the reader went away (``cas-plugin paper --json | head``): stop quietly, as cat does
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except MemoryError:
        print("cas-plugin: computation failed: out of memory (the input is too large; see "
              "'Security and limits' in the README)", file=sys.stderr)
        return EXIT_COMPUTATION


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
