"""The command line's text views of engine results (``cas-plugin identify``/``distinguish``).

``str()`` of an :class:`~cas_plugin.engine.results.IdentifiabilityResult` or a
:class:`~cas_plugin.engine.results.DistinguishabilityResult` is this text; the commands print it.
The functions read the results' attributes only (no import of :mod:`.results`).
"""

from __future__ import annotations

__all__ = [
    "data_direction_evidence",
    "direction_evidence",
    "format_data_direction",
    "format_data_distinguishability",
    "format_data_identifiability",
    "format_direction",
    "format_distinguishability",
    "format_identifiability",
]


def format_identifiability(r) -> str:
    """The identifiability result ``r`` as the text ``cas-plugin identify`` prints."""
    lines = [f"{r.model}: {r.verdict.value} (Taylor coefficients, Definition 4)"]
    if r.dimension > 0:
        lines.append(f"  solution set of dimension {r.dimension}; free parameters: "
                     f"{', '.join(r.free_parameters)}")
    else:
        lines.append(f"  {r.solutions} complex solution(s), {r.real_solutions} real")
    lines.append("  parameters: " + ", ".join(f"{k} {v.value.split('_')[0]}"
                                             for k, v in r.parameters.items()))
    for q, info in r.quantities.items():
        lines.append(f"  quantity {q}: {info['verdict']}")
    for s in r.symmetries:
        lines.append(f"  symmetry {s['map']} ({'proved' if s['proved'] else 'not proved'})")
    lines.append(f"  nu = {r.nu} ({', '.join(r.nu_prefix)}); order {r.order}; "
                 f"certificate {', '.join(r.certificate)}")
    b = r.bounds
    lines.append(f"  bounds: beta={b['beta']} nu_min={b['nu_min']} nu*_max={b['nu_star_max']} "
                 f"nu_max={b['nu_max']} k_min={b['k_min']} k_max={b['k_max']}")
    lines.append(f"  mode {r.mode}, backend {r.backend}, seed {r.seed}, "
                 f"second point agrees: {r.second_point.get('agrees')}")
    lines += [f"  note: {n}" for n in r.notes]
    if r.data is not None:
        lines += format_data_identifiability(r.data)
    return "\n".join(lines)


def format_data_identifiability(d) -> list[str]:
    """The data-level block (Definition 2) of an identifiability result, as text lines."""
    if d.dimension is None:
        lines = [f"  data level (what sensor paths tell): {d.verdict.value}"]
    elif d.dimension > 0:
        lines = [f"  data level (what sensor paths tell): {d.verdict.value}, solution set of "
                 f"dimension {d.dimension}"]
    else:
        lines = [f"  data level (what sensor paths tell): {d.verdict.value}, {d.solutions} "
                 f"solution(s), {d.real_solutions} real"]
    if d.dimension is not None:
        lines.append(f"    branch of the contact manifold: {d.manifold_dimension} free sensor "
                     f"coordinate(s); {d.observed} independent observable function(s)")
        lines.append("    parameters: " + ", ".join(f"{k} {v.value.split('_')[0]}"
                                                  for k, v in d.parameters.items()))
        for q, info in d.quantities.items():
            extra = f" (direction {info['direction']})" if "direction" in info else ""
            lines.append(f"    quantity {q}: {info['verdict']}{extra}")
        for vec in d.free_directions:
            lines.append("    free direction: " + ", ".join(f"d{k} = {v}" for k, v in vec.items()))
        for s in d.symmetries:
            lines.append(f"    same zero set under {s['map']} "
                         f"({'proved' if s['proved'] else 'not proved'})")
        lines.append(f"    nu = {d.nu}; certificate {', '.join(d.certificate)}; second point "
                     f"agrees: {d.second_point.get('agrees')}")
    verdict = "agrees with" if d.agrees else "differs from"
    lines.append(f"    {verdict} the coefficient test" + ("" if d.agrees else ":"))
    lines += [f"    - {reason}" for reason in d.reasons]
    return lines


def format_data_distinguishability(d) -> list[str]:
    """The data-level block (Definition 1) of a distinguishability result, as text lines."""
    lines = [f"  data level (what sensor paths tell): {d.verdict.value}"]
    lines += [f"    {format_data_direction(res, name)}" for name, res in d.directions.items()]
    verdict = "agrees with" if d.agrees else "differs from"
    lines.append(f"    {verdict} the coefficient test" + ("" if d.agrees else ":"))
    lines += [f"    - {reason}" for reason in d.reasons]
    return lines


def format_distinguishability(r) -> str:
    """The distinguishability result ``r`` as the text ``cas-plugin distinguish`` prints."""
    lines = [f"{r.model_a} vs {r.model_b}: {r.verdict.value} (uniform: {r.uniform_verdict.value}; "
             "Taylor coefficients, Definition 3)"]
    for d, strengths in r.directions.items():
        lines += [f"  {format_direction(res, d, s)}" for s, res in strengths.items()]
    bounds = " ".join(f"{k}={v}" for k, v in r.bounds.items() if k not in ("nu", "nu_generic"))
    lines.append(f"  nu = {r.nu} (uniform), generic {r.nu_generic}; bounds: {bounds}")
    lines += [f"  note: {n}" for n in r.notes]
    if r.data is not None:
        lines += format_data_distinguishability(r.data)
    return "\n".join(lines)


def direction_evidence(res) -> str:
    """The certificate or witness of a :class:`DirectionResult`, as text (may be empty)."""
    if res.witness:
        return "witness " + ", ".join(f"{k}={v}" for k, v in res.witness.items())
    return f"certificate {{{', '.join(res.certificate)}}}" if res.certificate else ""


def format_direction(res, direction=None, strength=None) -> str:
    """One direction of the coefficient test (a :class:`DirectionResult`) as one text line.

    ``direction``/``strength`` default to the record's own (the keys it is stored under).
    """
    extra = direction_evidence(res)
    return (f"{direction or res.direction} {strength or res.strength}: {res.verdict.value} at "
            f"order {res.order}, nu={res.nu}" + (f" {extra}" if extra else ""))


def data_direction_evidence(res) -> str:
    """The certificate, witness or solution count of a :class:`DataDirection` (may be empty)."""
    if res.certificate:
        return f"certificate {{{', '.join(res.certificate)}}}"
    if res.witness:
        return ("witness " + ", ".join(f"{k} = {v}" for k, v in res.witness.items())
                + (" (proved)" if res.witness_proved else " (not proved)"))
    if res.dimension is not None and res.dimension >= 0:
        return (f"{res.solutions} solution(s)" if res.dimension == 0
                else f"a family of dimension {res.dimension}")
    return ""


def format_data_direction(res, name=None) -> str:
    """One direction of the data level (a :class:`DataDirection`) as one text line."""
    extra = data_direction_evidence(res)
    return f"{name or res.direction}: {res.verdict.value}" + (f" {extra}" if extra else "")
