"""``cas-plugin task analyse`` and ``cas-plugin task export``."""

from __future__ import annotations

from cas_plugin.cli import emit
from cas_plugin.task.text import format_analysis


def register(sub, library):
    p = sub.add_parser("task", help="task contact graphs: can a contact-state estimator work?")
    actions = p.add_subparsers(dest="task_command", metavar="ACTION")
    p.set_defaults(func=lambda args: _usage(p))

    a = actions.add_parser("analyse", aliases=["analyze"],
                           help="identifiability of every state, distinguishability of the "
                                "pairs, classes, feasibility and remedies")
    _common(a)
    a.add_argument("--json", action="store_true", help="stable JSON on stdout")
    a.add_argument("--no-remedies", action="store_true", help="do not search remedies")
    a.set_defaults(func=run_analyse)

    e = actions.add_parser("export", help="the state graph as GraphML, DOT or JSON")
    _common(e)
    e.add_argument("--format", required=True, choices=["graphml", "dot", "json"],
                   help="GraphML (yEd, Gephi), Graphviz dot, or node-link JSON (networkx)")
    e.add_argument("-o", "--output", default=None, help="output file (default: stdout)")
    e.set_defaults(func=run_export)


def _common(p):
    from cas_plugin.cli import seconds_or_zero
    from cas_plugin.task.verdicts import DEFAULT_BUDGET

    p.add_argument("task", help="task file (YAML), e.g. library/tasks/fig3-vertex-two-faces.yaml")
    p.add_argument("--pairs", default="all", choices=["all", "adjacent"],
                   help="test every pair of states (default) or only the transition edges")
    p.add_argument("--budget", type=seconds_or_zero, default=DEFAULT_BUDGET,
                   help=f"seconds per missing verdict, computed in a killable worker "
                        f"(default {DEFAULT_BUDGET:g}; 0: in this process, no limit)")
    p.add_argument("--count-observed", action="store_true",
                   help="assume the number of active point contacts is observed (e.g. by "
                        "force sensing): states with different numbers are distinguishable")
    p.add_argument("--base", default=None,
                   help="user theorem base that stores computed verdicts (default: "
                        "$CAS_PLUGIN_USER_BASE or the platform's user data folder)")


def _usage(parser) -> int:
    import sys

    parser.print_help(sys.stderr)
    return 2


def _analyse(args, remedies=True):
    from cas_plugin.errors import ModelError
    from cas_plugin.task import VerdictSource, analyse_task, load_task, open_base

    if args.budget < 0:
        raise ModelError("the budget must be >= 0 seconds", field="--budget", value=args.budget)
    from cas_plugin.progress import Progress

    task = load_task(args.task)
    source = VerdictSource(open_base(args.base), budget=args.budget or None)
    with Progress(f"task {task.name}") as bar:  # a bar on a terminal only
        return analyse_task(task, pairs=args.pairs, source=source, remedies=remedies,
                            count_observed=args.count_observed, progress=bar)


def run_analyse(args) -> int:
    result = _analyse(args, remedies=not args.no_remedies)
    emit(result.to_dict(), args.json, format_analysis(result))
    return 0


def run_export(args) -> int:
    from cas_plugin.paths import check_output
    from cas_plugin.task import export_text, write_export

    if args.output is not None:
        check_output(args.output)
    text = export_text(_analyse(args, remedies=False), args.format)
    if args.output is not None:
        write_export(text, args.output)
    else:
        import sys

        sys.stdout.write(text)
    return 0
