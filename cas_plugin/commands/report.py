"""``cas-plugin report``: design reports (LaTeX, PDF, HTML, Markdown, Word).

``cas-plugin report`` alone is the main job: the planar peg-in-hole task and the
paper reproduction, written to ``reports/``.
"""

from __future__ import annotations

import sys

from cas_plugin.cli import emit, non_negative_int


def register(sub, library):
    p = sub.add_parser(
        "report", help="write design reports (default: peg-in-hole task + paper, to reports/)",
        description="Write design reports. Without arguments: the planar peg-in-hole task and "
                    "the paper reproduction, written to reports/.")
    p.add_argument("tasks", nargs="*", metavar="TASK.yaml", help="task files to report on")
    p.add_argument("--paper", action="store_true",
                   help="the paper reproduction (Examples 1-4, Tables 1-2)")
    p.add_argument("--format", default=None, metavar="LIST",
                   help="comma-separated formats among html,tex,pdf,md,docx "
                        "(default html,tex,pdf; pdf is skipped when no LaTeX engine is on PATH)")
    p.add_argument("-o", "--output", default="reports", metavar="DIR",
                   help="output folder (default: reports)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the engine's random points")
    p.add_argument("--json", action="store_true", help="list the files written as JSON")
    p.set_defaults(func=run)


def _check_output(directory: str) -> None:
    """Refuse an output folder that cannot be one before anything is computed."""
    import os

    from cas_plugin.errors import ModelError

    if not directory.strip():
        raise ModelError("the output folder is empty", field="-o", value=directory,
                         hint="give a folder, e.g. -o reports (it is created when missing)")
    if os.path.lexists(directory) and not os.path.isdir(directory):
        raise ModelError("the output folder is not a folder", path=directory, field="-o",
                         hint="give a folder (it is created when missing)")


def run(args) -> int:
    from cas_plugin.progress import Progress
    from cas_plugin.report import default_job, parse_formats

    explicit = args.format is not None
    formats = parse_formats(args.format)
    _check_output(args.output)
    with Progress("report") as bar:  # a bar on a terminal only
        written, skipped = default_job(tasks=args.tasks, paper=args.paper,
                                       directory=args.output, formats=formats, seed=args.seed,
                                       pdf_optional=not explicit, progress=bar)
    for name in skipped:
        print(f"cas-plugin: note: {name}: no LaTeX engine on PATH, PDF skipped "
              "(install texlive-latex-recommended, texlive-latex-extra, latexmk)", file=sys.stderr)
    data = {name: {fmt: str(path) for fmt, path in files.items()}
            for name, files in written.items()}
    text = "\n".join(f"{name}: " + ", ".join(str(p) for p in files.values())
                     for name, files in data.items())
    emit(data, args.json, text)
    return 0
