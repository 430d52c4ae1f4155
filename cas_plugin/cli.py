"""The ``cas-plugin`` command line: JSON on stdout, messages on stderr.

Exit codes: 0 any verdict, 2 bad input, 3 computation failure or budget exceeded.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

from cas_plugin.errors import CasPluginError, ComputationError, ModelError

__all__ = ["EXIT_BAD_INPUT", "EXIT_COMPUTATION", "EXIT_OK", "build_parser", "emit", "main"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_COMPUTATION = 0, 2, 3


def build_parser() -> argparse.ArgumentParser:
    from cas_plugin.commands import COMMAND_MODULES

    parser = argparse.ArgumentParser(
        prog="cas-plugin",
        description="Distinguishability and identifiability of contact-state models.")
    parser.add_argument("--version", action="version", version="cas-plugin 0.1.0")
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


def _usage(parser) -> int:
    parser.print_help(sys.stderr)
    return EXIT_BAD_INPUT


def emit(data, as_json: bool, text: str | None = None) -> None:
    """Write a result: stable JSON (sorted keys) with ``--json``, else the readable text."""
    if as_json:
        json.dump(data, sys.stdout, indent=2, sort_keys=True)
        sys.stdout.write("\n")
    else:
        sys.stdout.write((text if text is not None else json.dumps(data, indent=2)) + "\n")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args) or 0)
    except ModelError as exc:
        print(f"cas-plugin: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ComputationError as exc:
        detail = f"\n{exc.detail}" if getattr(exc, "detail", None) else ""
        print(f"cas-plugin: computation failed: {exc}{detail}", file=sys.stderr)
        return EXIT_COMPUTATION
    except CasPluginError as exc:
        print(f"cas-plugin: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
