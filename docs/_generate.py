"""Pages generated at build time from the code and the library (written only when changed).

* ``generated/cli.rst``: the help text of every ``cas-plugin`` command, from
  :func:`cas_plugin.cli.build_parser` itself.
* ``generated/models/<name>.rst``: one page per model file of the library
  (``library/paper``, ``library/principal_contacts``), each rendered by the
  ``cas-plugin-model`` directive from the theorem base.
* ``generated/tasks/<name>.rst``: one page per example task (``library/tasks``),
  rendered by the ``cas-plugin-task`` directive.

Files are rewritten only when their text changes, so Sphinx re-reads only what
really changed; pages of models or tasks that no longer exist are removed.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
LIBRARY = REPO / "library"
MODEL_DIRS = ("paper", "principal_contacts")
HELP_WIDTH = 96


def generate(srcdir: Path) -> None:
    """Write every generated page under ``srcdir/generated``."""
    out = srcdir / "generated"
    _sync(out, {"cli.rst": cli_page()})
    models = library_models()
    _sync(out / "models", {f"{name}.rst": model_page(name, path) for name, path in models}
          | {"index.rst": model_index(models)})
    tasks = library_tasks()
    _sync(out / "tasks", {f"{stem}.rst": task_page(stem, path, title) for stem, path, title in
                          tasks} | {"index.rst": task_index(tasks)})


def _sync(folder: Path, pages: dict[str, str]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("*.rst"):
        if old.name not in pages:
            old.unlink()
    for name, text in pages.items():
        path = folder / name
        if path.exists() and path.read_text(encoding="utf-8") == text:
            continue  # unchanged: keep the timestamp so Sphinx does not re-read the page
        tmp = path.with_name(f".{name}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)


def _title(text: str, char: str = "=") -> str:
    return f"{text}\n{char * len(text)}\n"


def _literal(text: str) -> str:
    return "::\n\n" + "".join(f"   {line}\n" if line.strip() else "\n"
                              for line in text.rstrip().splitlines()) + "\n"


# -- CLI -----------------------------------------------------------------------------------

def _commands(parser: argparse.ArgumentParser, prefix: str):
    """``(command line, parser)`` of ``parser`` and every sub-command below it, in order."""
    yield prefix, parser
    for action in parser._actions:  # argparse keeps sub-parsers only here
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, f"{prefix} {name}")


def cli_page() -> str:
    from cas_plugin.cli import build_parser

    parts = [".. This page is generated from cas_plugin.cli.build_parser(); do not edit.\n\n",
             _title("Command-line reference"),
             "\nEvery command prints stable JSON (sorted keys) with ``--json`` and readable text "
             "otherwise; messages go to stderr. Exit codes: 0 for any verdict, 2 for bad input, "
             "3 for a computation failure or an exceeded budget.\n\n"]
    for line, parser in _commands(build_parser(), "cas-plugin"):
        parser.formatter_class = lambda prog: argparse.HelpFormatter(prog, width=HELP_WIDTH)
        parts += [f"\n.. _cli-{line.replace(' ', '-')}:\n\n", _title(f"``{line}``", "-"), "\n",
                  _literal(parser.format_help())]
    return "".join(parts)


# -- models --------------------------------------------------------------------------------

def library_models() -> list[tuple[str, Path]]:
    """``(name, path)`` of every model file of the library, sorted by name."""
    found = []
    for sub in MODEL_DIRS:
        for path in sorted((LIBRARY / sub).rglob("*.yaml")) if (LIBRARY / sub).is_dir() else []:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
            if isinstance(data, dict) and "equations" in data and "name" in data:
                found.append((str(data["name"]), path))
    return sorted(found)


def model_page(name: str, path: Path) -> str:
    rel = path.relative_to(REPO).as_posix()
    return (f".. Generated from {rel}; do not edit.\n\n{_title(name)}\n"
            f"Model file: ``{rel}``.\n\n.. cas-plugin-model:: {name}\n   :show-derivation:\n")


def model_index(models) -> str:
    paper = [n for n, p in models if p.parent.name == "paper"]
    rest = [n for n, p in models if p.parent.name != "paper"]
    text = [_title("Model catalogue"), "\nOne page per model file of ``library/``: its "
            "equations and Taylor coefficients, the identifiability verdict with its evidence and "
            "the bounds of Section 5, read from the shipped theorem base.\n\n"]
    for caption, names in (("Models of the paper", paper), ("Principal contacts", rest)):
        if names:
            text.append(f".. toctree::\n   :caption: {caption}\n   :maxdepth: 1\n\n"
                        + "".join(f"   {n}\n" for n in names) + "\n")
    return "".join(text)


# -- tasks ---------------------------------------------------------------------------------

def library_tasks() -> list[tuple[str, Path, str]]:
    """``(stem, path, title)`` of every task file in ``library/tasks``."""
    folder = LIBRARY / "tasks"
    out = []
    for path in sorted(folder.glob("*.yaml")) if folder.is_dir() else []:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        title = str(data.get("title") or data.get("name") or path.stem)
        out.append((path.stem, path, title))
    return out


def task_page(stem: str, path: Path, title: str) -> str:
    rel = path.relative_to(REPO).as_posix()
    return (f".. Generated from {rel}; do not edit.\n\n{_title(title)}\n"
            f"Task file: ``{rel}``.\n\n.. literalinclude:: /../{rel}\n   :language: yaml\n\n"
            f".. cas-plugin-task:: /../{rel}\n")


def task_index(tasks) -> str:
    text = [_title("Example tasks"), "\nThe task files shipped in ``library/tasks``, each "
            "analysed with the ``cas-plugin-task`` directive: the contact graph, per-state "
            "identifiability, the pairwise distinguishability matrix, the feasibility verdict "
            "and the remedies the engine verified.\n\n"]
    if tasks:
        text.append(".. toctree::\n   :maxdepth: 1\n\n" + "".join(f"   {s}\n" for s, _, _ in tasks))
    else:
        text.append("No task files are shipped yet.\n")
    return "".join(text)
