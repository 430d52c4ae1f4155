"""``cas-plugin library build | list | show | query``: the theorem base.

Queries open the shipped base read-only (plus the user base) and never import
SymPy; only ``build`` loads the engine, in its worker processes.
"""

from __future__ import annotations

import sys

from cas_plugin.cli import EXIT_BAD_INPUT, EXIT_COMPUTATION, EXIT_OK, cap_jobs, emit, positive_int, seconds

EXIT_STALE = 1


def register(sub, library):
    b = library.add_parser("build", help="analyse the model files into the theorem base")
    b.add_argument("--jobs", "-j", type=positive_int, default=1,
                   help="worker processes (default 1; at most the number of CPUs)")
    b.add_argument("--budget", type=seconds, default=None,
                   help="seconds per test before it is killed and stored as inconclusive "
                        "(default 30, cas_plugin.base.builder.DEFAULT_BUDGET); a larger budget "
                        "later retries exactly the rows that ran out")
    b.add_argument("--executor", choices=["process", "dask"], default="process",
                   help="where tests run: worker processes on this machine (default) or a Dask "
                        "cluster (needs the dask extra; --scheduler names one)")
    b.add_argument("--scheduler", default=None,
                   help="address of an existing Dask scheduler (implies --executor dask)")
    b.add_argument("--rebuild", action="store_true",
                   help="recompute everything (recovers a corrupt or foreign base)")
    b.add_argument("--prune", action="store_true",
                   help="delete the rows of models and conditions not in the model files given "
                        "(without it nothing is ever deleted; the shipped base also needs "
                        "--rebuild)")
    b.add_argument("--check", action="store_true",
                   help="compute nothing; exit 1 when the base is stale for the model files, "
                        "has damaged rows (checksum, verdict columns, JSON) or no checksums")
    b.add_argument("--add-checksums", action="store_true",
                   help="compute nothing; give a base built before row checksums its "
                        "checksums (a checked copy replaces the file; a no-op when it has "
                        "them), then --check if given")
    b.add_argument("--base", default=None, help="the base file (default: the shipped base)")
    b.add_argument("--models", nargs="+", default=None, metavar="PATH",
                   help="model directories or files (default: library/paper and "
                        "library/principal_contacts)")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    b.set_defaults(func=run_build)

    for name, helptext, func in (("list", "models in the theorem base", run_list),
                                 ("show", "everything stored about one model", run_show)):
        p = library.add_parser(name, help=helptext)
        if name == "show":
            p.add_argument("name", help="a model name, as `library list` prints it")
        p.add_argument("--base", default=None, help="a base file (default: shipped + user base)")
        p.add_argument("--json", action="store_true", help="stable JSON on stdout")
        p.set_defaults(func=func)

    q = library.add_parser("query", help="the stored identifiability of A, or A vs B")
    q.add_argument("a", metavar="A", help="a model name (or a given-condition name)")
    q.add_argument("b", metavar="B", nargs="?", default=None,
                   help="a second model: the stored distinguishability of A and B")
    q.add_argument("--given", default=None, help='known equal parameters, e.g. "p3=q3,p4=q4"')
    q.add_argument("--base", default=None, help="a base file (default: shipped + user base)")
    q.add_argument("--json", action="store_true", help="stable JSON on stdout")
    q.set_defaults(func=run_query)


def _warn(message: str) -> None:
    print(f"cas-plugin: {message}", file=sys.stderr)


def _open(args):
    from cas_plugin.base.queries import TheoremBase

    tb = TheoremBase.open(args.base)
    for warning in getattr(tb, "warnings", []):
        _warn(warning)
    tb.on_warning = _warn  # e.g. a damaged row answered by another layer
    return tb


def _problem_line(problem: str) -> str:
    return problem if problem.startswith(("damaged row", "no checksums")) else f"stale: {problem}"


def run_build(args) -> int:
    from cas_plugin.base.builder import DEFAULT_BUDGET, build, check, upgrade

    if args.add_checksums:
        from cas_plugin.base.store import shipped_base_path

        base = args.base or shipped_base_path()
        sealed = upgrade(base)
        print(f"cas-plugin: {base}: " + (f"checksums added to {sealed} rows" if sealed else
                                         "has checksums already (unchanged)"), file=sys.stderr)
        if not args.check:
            return EXIT_OK
    if args.check:
        from cas_plugin.errors import TheoremBaseError

        try:
            problems = check(args.models, args.base)
        except TheoremBaseError as exc:
            problems = [str(exc)]
        damaged = [p for p in problems if p.startswith("damaged row")]
        emit({"stale": bool(problems), "problems": problems, "damaged": damaged}, args.json,
             "\n".join(map(_problem_line, problems)) or "theorem base is up to date")
        return EXIT_STALE if problems else EXIT_OK
    executor = "dask" if args.scheduler else args.executor
    jobs = args.jobs if args.scheduler else cap_jobs(args.jobs)
    summary = build(args.models, args.base, jobs=jobs, prune=args.prune,
                    budget=DEFAULT_BUDGET if args.budget is None else args.budget,
                    executor=executor, scheduler=args.scheduler, rebuild=args.rebuild,
                    progress=not args.no_progress)
    if args.json:
        emit(summary.to_dict(), True)
    print(summary.text(), file=sys.stderr)
    return EXIT_COMPUTATION if summary.errors else EXIT_OK


def _ident_line(entry) -> str:
    if entry is None:
        return "not analysed"
    if entry.status != "ok":
        return f"{entry.status}: {entry.reason}"
    import json

    data = json.loads(entry.result_json)
    count = (f"{data['solutions']} solution(s)" if data["dimension"] == 0
             else f"dimension {data['dimension']}")
    level = data.get("data")
    if not level:
        return f"{entry.verdict} ({count})"
    dcount = (f"{level['solutions']} solution(s)" if level["dimension"] == 0
              else f"dimension {level['dimension']}" if level["dimension"] is not None else "")
    return f"{entry.verdict} ({count}); data: {level['verdict']}" + (f" ({dcount})" if dcount else "")


def run_list(args) -> int:
    with _open(args) as tb:
        rows, lines = [], []
        for name in tb.names():
            info = _unless_damaged(tb.model_info, name)
            entry = _DAMAGED if info is _DAMAGED else _unless_damaged(tb.entry, name)
            damaged = entry is _DAMAGED
            if info is _DAMAGED:
                info = {"sensors": [], "path": None, "title": "", "hash": None}
            rows.append({"name": name, "sensors": info["sensors"], "path": info["path"],
                         "title": info["title"], "hash": info["hash"],
                         "status": "damaged" if damaged else None if entry is None else
                         entry.status,
                         "verdict": None if damaged or entry is None else entry.verdict})
            lines.append(_DAMAGED_LINE if damaged else _ident_line(entry))
        conditions = tb.condition_names()
        width = max([len(r["name"]) for r in rows] + [4])
        text = [f"{r['name']:<{width}}  {line:<40}  ({', '.join(r['sensors'])})"
                for r, line in zip(rows, lines)]
        text += [f"given condition: {c}" for c in conditions]
        emit({"models": rows, "conditions": conditions, "bases": [str(p) for p in tb.paths]},
             args.json, "\n".join(text) or "the theorem base is empty")
    return EXIT_OK


def run_show(args) -> int:
    from cas_plugin.engine.text import format_identifiability

    with _open(args) as tb:
        info = _model_info(tb, args.name)
        if info is None:
            return EXIT_BAD_INPUT
        entry = tb.entry(args.name)
        pairs = []
        for other in tb.names():
            if other != args.name:
                row = _unless_damaged(tb.entry, args.name, other)
                if row is _DAMAGED:
                    pairs.append({"with": other, "status": "damaged", "verdict": None,
                                  "data_verdict": None, "uniform_verdict": None,
                                  "reason": _DAMAGED_LINE})
                    continue
                pairs.append({"with": other, "status": None if row is None else row.status,
                              "verdict": None if row is None else row.verdict,
                              "data_verdict": _data_verdict(row),
                              "uniform_verdict": None if row is None else row.uniform_verdict,
                              "reason": None if row is None else row.reason})
        result = None if entry is None else entry.result()
        lines = [f"{args.name}: {info['title']}", f"  file {info['path']}, hash {info['hash'][:16]}",
                 f"  sensors ({', '.join(info['sensors'])}), parameters "
                 f"({', '.join(info['parameters'])})"]
        lines.append(format_identifiability(result) if result is not None
                     else f"  identifiability: {_ident_line(entry)}")
        for p in pairs:
            if p["status"] == "ok":
                lines.append(f"  vs {p['with']}: {p['verdict']} (uniform: {p['uniform_verdict']}; "
                             f"data: {p['data_verdict']})")
            elif p["status"] == "skipped":
                lines.append(f"  vs {p['with']}: not compared (different sensor sets)")
            else:
                lines.append(f"  vs {p['with']}: {p['status'] or 'not analysed'}"
                             + (f" ({p['reason']})" if p["reason"] else ""))
        info = {k: v for k, v in info.items() if k != "text"}
        emit({"model": info, "identifiability": None if entry is None else entry.to_dict(),
              "pairs": pairs}, args.json, "\n".join(lines))
    return EXIT_OK


_DAMAGED = object()
_DAMAGED_LINE = "damaged row (see `cas-plugin library build --check`)"


def _unless_damaged(read, *args):
    """``read(*args)``, or ``_DAMAGED`` for a damaged row (warned about on stderr): one
    damaged row does not end a whole listing."""
    from cas_plugin.base.integrity import DamagedRowError

    try:
        return read(*args)
    except DamagedRowError as exc:
        _warn(str(exc))
        return _DAMAGED


def _data_verdict(row):
    """The data-level verdict stored in a pair row's result (None when absent)."""
    if row is None or not row.result_json:
        return None
    import json

    return (json.loads(row.result_json).get("data") or {}).get("verdict")


def _model_info(tb, name):
    try:
        return tb.model_info(name)
    except KeyError as exc:
        print(f"cas-plugin: error: {exc.args[0]}", file=sys.stderr)
        return None


def run_query(args) -> int:
    from cas_plugin.engine.text import format_distinguishability, format_identifiability

    with _open(args) as tb:
        a, b, given = args.a, args.b, args.given
        condition = tb.condition(a) if b is None else None
        if condition is not None:
            a, b, given = condition["model_a"], condition["model_b"], condition["given"]
        for name in (a, b):
            if name is not None and _model_info(tb, name) is None:
                return EXIT_BAD_INPUT
        entry = tb.entry(a, b, given)
        if entry is None:
            what = a if b is None else f"{a} vs {b}" + (f" given {given}" if given else "")
            print(f"cas-plugin: error: {what} is not in the theorem base; run "
                  "`cas-plugin library build` (or the identify/distinguish commands)",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        result = entry.result()
        if result is None:
            text = (f"{entry.a}" + (f" vs {entry.b}" if entry.b else "")
                    + f": {entry.verdict or entry.status} ({entry.reason})")
        elif b is None:
            text = format_identifiability(result)
        else:
            text = format_distinguishability(result)
        emit(entry.to_dict(), args.json, text)
    return EXIT_OK
