"""The command line's text view of a task analysis (``cas-plugin task analyse``).

``str()`` of a :class:`~cas_plugin.task.results.TaskAnalysis` is this text; the command prints
it.  The functions read the records' attributes only (no import of :mod:`.results`).
"""

from __future__ import annotations

__all__ = ["format_analysis", "pair_line", "remedy_line", "state_row"]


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


def state_row(s) -> tuple:
    """A state's row of the analysis table: name, contacts, number of unknowns, sensor-data
    verdict, coefficient verdict, evidence."""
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
    return (s.name, _contacts(s), len(s.unknowns), verdict, coefficient, extra)


def pair_line(p) -> str:
    """A pair's line of the analysis text: ``a | b: verdict (coefficients: ...) (why)``."""
    return (f"{p.a} | {p.b}: {p.verdict.value}"
            + (f" (coefficients: {p.coefficient_verdict.value})"
               if p.coefficient_verdict and p.coefficient_verdict is not p.verdict else "")
            + (f" ({_why(p)})" if _why(p) else ""))


def remedy_line(rem) -> str:
    """A remedy's line of the analysis text: kind, description, the engine's re-checks."""
    checks = "; ".join(f"{c.test} of {' | '.join(c.states)}: {c.verdict}" for c in rem.checks)
    same = f" (= {rem.equivalent_model})" if rem.equivalent_model else ""
    return f"[{rem.kind.value}] {rem.description}{same} -> re-checked: {checks}"


def format_analysis(r) -> str:
    """The analysis as a readable report: states, pair matrix, classes, feasibility, remedies."""
    out = [f"task {r.task}: {r.title}".rstrip(": "),
           f"  dimension {r.dimension}; sensors {', '.join(r.sensors)}"
           + (f"; held fixed: {', '.join(r.held_sensors)}" if r.held_sensors else "")
           + (f"; known: {', '.join(r.known)}" if r.known else ""), ""]
    rows, differ = [], []
    for s in r.states:
        data = s.evidence.get("data") or {}
        rows.append(state_row(s))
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
    out += [f"  {pair_line(p)}" for p in failing if not p.evidence.get("nested")]
    out += ["", "indistinguishability classes: "
            + "  ".join("{" + ", ".join(c) + "}" for c in r.classes),
            f"feasibility: {r.feasibility.value.upper()}"]
    out += _bullets(r.reasons)
    shown = [f for f in r.failures if f.remedies or f.searched]
    silent = len(r.failures) - len(shown)
    for f in shown:
        out.append(f"remedies for {f.target} ({f.verdict}; {f.tried} candidate(s) re-checked):")
        out += [f"  * {remedy_line(rem)}" for rem in f.remedies]
        out += [f"  note: {n}" for n in f.notes]
    if silent:
        out.append(f"no remedy search for {silent} failure(s) (nested contacts or no verdict; "
                   "see --json)")
    out += [f"note: {n}" for n in r.notes]
    out.append(f"{r.lookups} verdict look-up(s), {r.computed} computed now "
               f"({r.engine_calls} engine call(s)); {r.seconds:.2f} s; base: "
               f"{', '.join(r.base) or 'none'}")
    return "\n".join(out)
