"""``cas-plugin crosscheck``: numeric evidence (simulated paths, fits) beside symbolic verdicts."""

from __future__ import annotations

import sys

from cas_plugin.cli import emit, non_negative_int


def register(sub, library):
    p = sub.add_parser(
        "crosscheck",
        help="check symbolic verdicts against simulated sensor paths and least-squares fits",
        description="Simulate sensor paths on each model's contact manifold, fit the model (and "
                    "every other model on the same sensors) from random starts, and compare with "
                    "the symbolic verdicts (theorem base, else engine). Lists every "
                    "disagreement with its numbers. Exit code 0 whatever the verdicts.")
    p.add_argument("names", nargs="*", metavar="NAME|PATH",
                   help="model name (paper-A), file stem (A), given condition "
                        "(paper-ex4-known-angle) or a model/given-condition file")
    p.add_argument("--all", action="store_true", dest="all_models",
                   help="every model and given condition of the library (paper + catalogue)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of points, paths and starts")
    p.add_argument("--path-length", type=int, default=None,
                   help="sensor points per simulated path (default 40)")
    p.add_argument("--starts", type=int, default=None,
                   help="random starts per fit (default 40)")
    p.add_argument("--given", default=None,
                   help='for exactly two models: known equal parameters, e.g. "p3=q3,p4=q4"')
    p.add_argument("--no-pairs", action="store_true",
                   help="no automatic pairs of models on the same sensors (named given "
                        "conditions are still checked)")
    p.add_argument("--engine", action="store_true",
                   help="take symbolic verdicts from the engine, not the theorem base")
    p.add_argument("--base", default=None, metavar="PATH",
                   help="theorem-base file to read (default: the shipped base + user base)")
    p.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                   help="worker processes checking models and pairs side by side (default 1, "
                        "at most the CPU count); every target is seeded by --seed alone and "
                        "the report keeps the order of --jobs 1")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--json", action="store_true", help="stable JSON on stdout")
    p.set_defaults(func=run)


def _positive(value, name, default):
    from cas_plugin.errors import ModelError

    if value is None:
        return default
    if not 1 <= value <= 100_000:
        raise ModelError("out of range", field=name, value=value, hint="use 1 to 100000")
    return value


def _jobs(value):
    """``--jobs``: 1 to the number of CPUs this process may use."""
    import os

    from cas_plugin.errors import ModelError

    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cpus = max(1, cpus or 1)
    if not 1 <= value <= cpus:
        raise ModelError("out of range", field="--jobs", value=value,
                         hint=f"use 1 to {cpus} (the CPUs available)")
    return value


_NUMERIC = ("numpy", "scipy")
"""The packages of the ``[numeric]`` extra the cross-check needs."""


def _require_numeric() -> None:
    """Refuse (exit 2, with the install line) when the ``[numeric]`` extra is missing."""
    import importlib.util

    from cas_plugin.errors import MissingExtraError

    if any(importlib.util.find_spec(name) is None for name in _NUMERIC):
        raise MissingExtraError("crosscheck", "numeric")


def run(args) -> int:
    from cas_plugin.errors import MissingExtraError, ModelError

    _require_numeric()
    jobs = _jobs(args.jobs)
    try:
        from cas_plugin.numeric.crosscheck import crosscheck
        from cas_plugin.numeric.fitting import DEFAULT_STARTS
        from cas_plugin.numeric.simulation import DEFAULT_PATH_LENGTH
        from cas_plugin.numeric.targets import library_targets
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] not in _NUMERIC:
            raise
        raise MissingExtraError("crosscheck", "numeric") from None

    if not args.names and not args.all_models:
        raise ModelError("nothing to check", field="NAME",
                         hint="name models (e.g. paper-A or library/paper/A.yaml) or use --all")
    length = _positive(args.path_length, "--path-length", DEFAULT_PATH_LENGTH)
    starts = _positive(args.starts, "--starts", DEFAULT_STARTS)
    models, pairs = library_targets(args.names, all_models=args.all_models,
                                    pairs=not args.no_pairs, given=args.given)
    progress = None if args.quiet else (lambda text: print(f"crosscheck: {text}",
                                                           file=sys.stderr, flush=True))
    report = crosscheck(models, pairs, seed=args.seed, path_length=length, starts=starts,
                        use_base=not args.engine, base_path=args.base, progress=progress,
                        jobs=jobs)
    emit(report.to_dict(), args.json, format_report(report))
    return 0


def _mark(agrees) -> str:
    return {True: "ok ", False: "XX ", None: "-- "}[agrees]


def format_report(report) -> str:
    """The readable text: one line per check, then every finding."""
    from cas_plugin.numeric.findings import format_condition
    from cas_plugin.numeric.summary import evidence_dict

    lines = [f"crosscheck: seed {report.seed}, path length {report.path_length}, "
             f"{report.starts} starts"]
    if report.identifiability:
        lines.append("identifiability (symbolic coefficients, data level | numeric, same-function "
                     "level | sensor data | ref. [5] condition-number rule)")
    for c in report.identifiability:
        if c.numeric is None:
            lines.append(f"  -- {c.model}: {c.symbolic['verdict']} [{c.source}] | no numeric "
                         "evidence (see findings)")
            continue
        n, b = c.numeric, c.numeric.baseline
        cond = format_condition(b["condition_number"])
        mark = _mark(c.agrees)
        lines.append(
            f"  {mark}{c.model}: {c.symbolic['verdict']}, data "
            f"{(c.symbolic.get('data') or {}).get('verdict', 'n/a')} [{c.source}] | "
            f"{n.coefficient_verdict.value} (rank {n.coefficients.rank}/{n.n_parameters}, "
            f"{n.coefficients.clusters} cluster(s)) | {n.verdict.value} "
            f"({n.data.clusters} cluster(s)) | cond {cond} -> {b['rule_verdict']}")
    if report.distinguishability:
        lines.append("distinguishability (symbolic coefficients, data level | numeric, "
                     "same-function level | sensor data)")
    for c in report.distinguishability:
        e = evidence_dict(c)
        n = c.numeric
        if n is None:
            lines.append(f"  -- {e['subject']}: {c.symbolic['verdict']} [{c.source}] | no "
                         "numeric evidence (see findings)")
            continue
        dirs = ", ".join(f"{d} {v.coefficient_verdict} ({v.distance:.2g})"
                         for d, v in n.directions.items())
        mark = _mark(c.agrees)
        lines.append(f"  {mark}{e['subject']}: {c.symbolic['verdict']}, data "
                     f"{(c.symbolic.get('data') or {}).get('verdict', 'n/a')} [{c.source}] | "
                     f"{n.coefficient_verdict.value}: {dirs} | {n.verdict.value}")
    findings = report.findings
    lines.append(f"{report.disagreements} disagreement(s), {report.unverified} unverified, "
                 f"{report.stale} stale symbolic result(s); {len(findings)} finding(s) in "
                 f"{report.seconds:.1f} s")
    lines += ["  " + f.line() for f in findings]
    return "\n".join(lines)
