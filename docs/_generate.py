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
import re
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
LIBRARY = REPO / "library"
MODEL_DIRS = ("paper", "principal_contacts")
HELP_WIDTH = 88
"""Width of the generated help text: the longest line that fits a code block of the HTML theme
(``html_theme_options`` in ``conf.py`` sizes alabaster's page for it)."""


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
    return ".. code-block:: text\n\n" + "".join(f"   {line}\n" if line.strip() else "\n"
                              for line in text.rstrip().splitlines()) + "\n"


# -- CLI -----------------------------------------------------------------------------------

def _commands(parser: argparse.ArgumentParser, prefix: str):
    """``(command line, parser)`` of ``parser`` and every sub-command below it, in order."""
    yield prefix, parser
    for action in parser._actions:  # argparse keeps sub-parsers only here
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, f"{prefix} {name}")


def _stable(text: str) -> str:
    """``text`` with absolute paths of the library or the checkout as :func:`display_path` shows them.

    The help of ``library generate`` names its defaults from :func:`library_dir`, i.e. the
    build machine's folders; the page shows ``library/...`` instead.
    """
    from cas_plugin.paths import ROOT, display_path, library_dir

    for base in sorted({str(library_dir()), str(ROOT)}, key=len, reverse=True):
        text = re.sub(re.escape(base) + r"(?:/[^\s,;:)\]'\"]*)?",
                      lambda m: display_path(m.group(0)), text)
    return text


def _stable_parser(parser: argparse.ArgumentParser) -> None:
    """Stable paths in the texts of ``parser`` and a help formatter of :data:`HELP_WIDTH`.

    Changes only this parser object (built for the page), not the help users see.
    """
    formatter = parser.formatter_class
    parser.formatter_class = lambda prog: formatter(prog, width=HELP_WIDTH)
    for attr in ("description", "epilog", "usage"):
        if isinstance(getattr(parser, attr), str):
            setattr(parser, attr, _stable(getattr(parser, attr)))
    for action in parser._actions:
        if isinstance(action.help, str):
            action.help = _stable(action.help)
        if isinstance(action.default, (str, Path)):
            action.default = _stable(str(action.default))


def cli_page() -> str:
    """The text of ``generated/cli.rst``: the help of every command, wrapped at :data:`HELP_WIDTH`."""
    from cas_plugin.cli import build_parser

    parts = [".. This page is generated from cas_plugin.cli.build_parser(); do not edit.\n\n",
             _title("Command-line reference"),
             "\nEvery command prints stable JSON (sorted keys) with ``--json`` and readable text "
             "otherwise; messages go to stderr. Exit codes: 0 for any verdict, 2 for bad input, "
             "3 for a computation failure or an exceeded budget.\n\n"]
    commands = list(_commands(build_parser(), "cas-plugin"))
    for parser in {id(p): p for _, p in commands}.values():  # an alias shares its parser
        _stable_parser(parser)
    first = {}
    for line, parser in commands:
        label = f"cli-{line.replace(' ', '-')}"
        parts += [f"\n.. _{label}:\n\n", _title(f"``{line}``", "-"), "\n"]
        if id(parser) in first:  # an alias: one help block per command
            parts.append(f"Another name of :ref:`{first[id(parser)][0]} <{first[id(parser)][1]}>`.\n\n")
            continue
        first[id(parser)] = (line, label)
        parts.append(_literal(_stable(parser.format_help())))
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
    text.append(CATALOGUE_NAMES)
    return "".join(text)


CATALOGUE_NAMES = """\
.. _catalogue-names:

Names of the principal-contact models
-------------------------------------

The models of ``library/principal_contacts`` are generated by ``cas-plugin library generate``
from the families and variants of ``library/catalogue_spec.yaml``;
:func:`cas_plugin.geometry.catalogue.catalogue_entries` names each one

.. code-block:: text

   <dim>d-<contact>-env<code>-obj<code>[-<tag>]

``<dim>d``
   ``2d`` for a planar contact (polygons; a side's rotation is the one angle ``z``), ``3d`` for
   a spatial one (polyhedra; angles ``z``, ``y``, ``x``, composed Rz Ry Rx as in eq. 19).

``<contact>``
   The contact kind, *feature of the manipulated object* - *feature of the environment*:
   ``vertex-edge`` and ``edge-vertex`` (planar), ``vertex-face``, ``face-vertex`` and
   ``edge-edge`` (an edge crossing an edge: spatial principal contacts), ``edge-face``,
   ``face-edge`` and ``face-face`` (spatial formations of several point contacts).  The planar
   formation of an edge lying on an edge (spec contact ``planar-edge-edge``) is also named
   ``edge-edge``; its ``2d`` prefix tells it apart.

``env<code>``, ``obj<code>``
   What is unknown on the environment side (its pose and features in the world frame) and on
   the manipulated object's side (its pose and features in the gripper frame).  The code is the
   number of unknown rotation angles of that side, followed by ``t`` when anything positional
   is unknown (the side's translation, a vertex or edge point, or an edge or face offset); it is
   ``k`` when nothing on that side is unknown (every slot is known to the estimator or fixed).
   Edge directions and face normals are not part of the code (the spec gives them as numbers;
   the side's angles turn them).  So ``env3t`` is an environment with three unknown angles and an unknown position,
   ``obj0t`` an object whose orientation is not unknown but whose position is (the vertex in
   the gripper), ``objk`` a fully known object.

``-<tag>``
   A suffix the spec gives a variant only where the codes do not tell it apart from the
   others of its family (the codes count unknown slots, so they do not show whether an angle
   that is not unknown is known or fixed, nor a changed feature): ``known-angle`` -- the edge's
   angle (the environment's for ``vertex-edge``, the one in the gripper for ``edge-vertex``) is
   known to the estimator (listed under ``known:``, as in eq. 28); ``known-ry`` -- the
   ``y`` angle of the environment face is known; ``normal-x`` -- the environment face has its
   normal along the environment ``x`` axis instead of ``z``.  ``ft`` is the modality, not a
   variant: the same model sensed with a wrist force-torque sensor as well as the pose (the
   measured wrench is a further sensor; the spec's ``modalities: [pose, pose+wrench]``).

For example, ``2d-edge-edge-env1t-obj1t`` is the planar edge-on-edge formation with the
environment edge (one angle and its offset) and the edge in the gripper (one angle and a
position) unknown; ``3d-vertex-face-env3t-obj0t`` a vertex on a face with the full
environment orientation, the face offset and the vertex in the gripper unknown (paper
Example 3, model C); ``2d-vertex-edge-env0t-obj0t-known-angle`` a vertex on an edge whose
angle is known while its offset and the vertex are unknown.
"""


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
