"""``cas-plugin task analyse`` and ``cas-plugin task export``."""

from __future__ import annotations

from cas_plugin.cli import emit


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
    e.add_argument("--format", required=True, choices=["graphml", "dot", "json"])
    e.add_argument("-o", "--output", default=None, help="output file (default: stdout)")
    e.set_defaults(func=run_export)


def _common(p):
    from cas_plugin.task.verdicts import DEFAULT_BUDGET

    p.add_argument("task", help="task file (YAML), e.g. library/tasks/fig3-vertex-two-faces.yaml")
    p.add_argument("--pairs", default="all", choices=["all", "adjacent"],
                   help="test every pair of states (default) or only the transition edges")
    p.add_argument("--budget", type=float, default=DEFAULT_BUDGET,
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
    task = load_task(args.task)
    source = VerdictSource(open_base(args.base), budget=args.budget or None)
    return analyse_task(task, pairs=args.pairs, source=source, remedies=remedies,
                        count_observed=args.count_observed)


def run_analyse(args) -> int:
    result = _analyse(args, remedies=not args.no_remedies)
    emit(result.to_dict(), args.json, format_analysis(result))
    return 0


def run_export(args) -> int:
    from cas_plugin.task import export_text, write_export

    text = export_text(_analyse(args, remedies=False), args.format)
    if args.output:
        write_export(text, args.output)
    else:
        import sys

        sys.stdout.write(text)
    return 0


def _table(headers, rows) -> list[str]:
    widths = [max(len(str(x)) for x in col) for col in zip(headers, *rows)]
    line = lambda cells: "  ".join(str(c).ljust(w) for c, w in zip(cells, widths)).rstrip()
    return [line(headers), line("-" * w for w in widths)] + [line(r) for r in rows]


_SHORT = {"globally_identifiable": "global", "locally_identifiable": "local",
          "unidentifiable": "UNIDENT", "distinguishable": "yes", "indistinguishable": "NO",
          "inconclusive": "?", "not_checked": "."}


def _why(pair) -> str:
    if pair.reason:
        return pair.reason
    witness = pair.evidence.get("witness")
    if isinstance(witness, dict):
        return "witness " + ", ".join(f"{k}={v}" for k, v in witness.items())
    return witness or ""


def _contacts(state) -> str:
    """Contact models of a state, runs of one model written once with a count."""
    runs = []
    for c in state.contacts:
        if runs and runs[-1][0] == c.model:
            runs[-1][1] += 1
        else:
            runs.append([c.model, 1])
    return " + ".join(m if n == 1 else f"{n} x {m}" for m, n in runs)


def _bullets(lines, limit=12) -> list[str]:
    shown = [f"  - {x}" for x in lines[:limit]]
    if len(lines) > limit:
        shown.append(f"  ... and {len(lines) - limit} more (see --json)")
    return shown


def format_analysis(r) -> str:
    """The analysis as a readable report: states, pair matrix, classes, feasibility, remedies."""
    out = [f"task {r.task}: {r.title}".rstrip(": "),
           f"  dimension {r.dimension}; sensors {', '.join(r.sensors)}"
           + (f"; held fixed: {', '.join(r.held_sensors)}" if r.held_sensors else "")
           + (f"; known: {', '.join(r.known)}" if r.known else ""), ""]
    rows, differ = [], []
    for s in r.states:
        verdict = s.verdict.value if s.verdict else s.status
        coefficient = s.coefficient_verdict.value if s.coefficient_verdict else "-"
        data = s.evidence.get("data") or {}
        extra = ""
        if data.get("free_parameters"):
            extra = f"dimension {data.get('dimension')}"
        elif data.get("solutions") is not None:
            extra = f"{data['solutions']} solution(s)"
        elif s.reason:
            extra = s.reason
        rows.append((s.name, _contacts(s), len(s.unknowns), verdict, coefficient, extra))
        if data.get("agrees") is False and data.get("reasons"):
            differ.append(f"{s.name}: " + "; ".join(data["reasons"]))
    out.append("decisions (feasibility, classes, remedies) follow what sensor data tell "
               "(Definitions 1-2); the paper's coefficient verdicts (Definitions 3-4) are beside")
    out += _table(("state", "contacts", "unknowns", "sensor data", "coefficients", "evidence"),
                  rows)
    if differ:
        out.append("where the two tests differ:")
        out += _bullets(differ)
    names = [s.name for s in r.states]
    out += ["", f"distinguishability ({r.pairs_scope.value} pairs; yes = distinguishable, "
                "NO = indistinguishable, ? = inconclusive, . = not checked):"]
    index = {n: str(i + 1) for i, n in enumerate(names)}
    out += _table(["", *index.values()],
                  [[f"{index[a]} {a}", *("-" if a == b else _SHORT.get(r.matrix[a][b],
                                                                       r.matrix[a][b])
                                         for b in names)] for a in names])
    failing = [p for p in r.pairs if not p.distinguishable]
    nested = [p for p in failing if p.evidence.get("nested")]
    if nested:
        out.append("  nested (every contact of the first is a contact of the second): "
                   + ", ".join(f"{p.evidence['smaller']} < {p.evidence['larger']}"
                               for p in nested))
    out += [f"  {p.a} | {p.b}: {p.verdict.value}"
            + (f" (coefficients: {p.coefficient_verdict.value})"
               if p.coefficient_verdict and p.coefficient_verdict is not p.verdict else "")
            + (f" ({_why(p)})" if _why(p) else "")
            for p in failing if not p.evidence.get("nested")]
    out += ["", "indistinguishability classes: "
            + "  ".join("{" + ", ".join(c) + "}" for c in r.classes),
            f"feasibility: {r.feasibility.value.upper()}"]
    out += _bullets(r.reasons)
    shown = [f for f in r.failures if f.remedies or f.searched]
    silent = len(r.failures) - len(shown)
    for f in shown:
        out.append(f"remedies for {f.target} ({f.verdict}; {f.tried} candidate(s) re-checked):")
        for rem in f.remedies:
            checks = "; ".join(f"{c.test} of {' | '.join(c.states)}: {c.verdict}"
                               for c in rem.checks)
            same = f" (= {rem.equivalent_model})" if rem.equivalent_model else ""
            out.append(f"  * [{rem.kind.value}] {rem.description}{same} -> re-checked: {checks}")
        out += [f"  note: {n}" for n in f.notes]
    if silent:
        out.append(f"no remedy search for {silent} failure(s) (nested contacts or no verdict; "
                   "see --json)")
    out += [f"note: {n}" for n in r.notes]
    out.append(f"{r.lookups} verdict look-up(s), {r.computed} computed now "
               f"({r.engine_calls} engine call(s)); {r.seconds:.2f} s; base: "
               f"{', '.join(r.base) or 'none'}")
    return "\n".join(out)
