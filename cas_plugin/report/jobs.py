"""The main job of ``cas-plugin report``: task reports and the paper reproduction."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from cas_plugin.errors import ModelError
from cas_plugin.paths import library_dir
from cas_plugin.report.outputs import DEFAULT_FORMATS, write_report
from cas_plugin.report.paper import paper_report
from cas_plugin.report.task import task_report

__all__ = [
    "default_job",
    "default_task_path",
]


def default_task_path() -> Path:
    """The embedded default task of the main job: the planar peg-in-hole.

    Examples
    --------
    >>> default_task_path().name
    'planar-peg-in-hole.yaml'
    """
    tasks = library_dir() / "tasks"
    for name in ("planar-peg-in-hole.yaml", "planar_peg_in_hole.yaml", "peg-in-hole.yaml"):
        if (tasks / name).exists():
            return tasks / name
    found = sorted(tasks.glob("*peg*.yaml")) if tasks.is_dir() else []
    if not found:
        raise ModelError("the default task file is missing", path=tasks,
                         hint="expected library/tasks/planar-peg-in-hole.yaml")
    return found[0]


def default_job(tasks: Sequence = (), paper: bool = False, directory="reports",
                formats: Sequence[str] = DEFAULT_FORMATS, seed: int = 0,
                pdf_optional: bool = True, progress=None
                ) -> tuple[dict[str, dict[str, Path]], list[str]]:
    """Write the reports of ``tasks`` (task files) and, with ``paper``, the paper reproduction.

    With neither, the main job: the planar peg-in-hole task and the paper.  ``progress`` (a
    :class:`cas_plugin.progress.Progress`) is advanced per state and pair of each task.

    Returns
    -------
    written : dict
        Report name -> {format: path}.
    skipped : list of str
        Reports whose PDF was skipped for lack of a LaTeX engine (``pdf_optional``).

    Examples
    --------
    >>> import tempfile
    >>> written, skipped = default_job(paper=True, directory=tempfile.mkdtemp(), formats=["tex"])
    >>> list(written), written["paper"]["tex"].name, skipped
    (['paper'], 'paper.tex', [])
    """
    tasks = list(tasks)
    if not tasks and not paper:
        tasks, paper = [default_task_path()], True
    views = [task_report(t, seed=seed, progress=progress) for t in tasks]
    if paper:
        views.append(paper_report(seed=seed))
    written, skipped = {}, []
    for view in views:
        files = write_report(view, directory, view["stem"], formats, pdf_optional=pdf_optional)
        written[view["stem"]] = files
        if "pdf" in formats and "pdf" not in files:
            skipped.append(view["stem"])
    return written, skipped
