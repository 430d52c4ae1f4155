"""``cas-plugin identify`` and ``cas-plugin distinguish``."""

from __future__ import annotations

from cas_plugin.cli import emit


def register(sub, library):
    p = sub.add_parser("identify", help="identifiability of one model (Definition 4)")
    p.add_argument("model", help="model file (YAML)")
    p.add_argument("--order", type=int, default=None,
                   help="highest Taylor order (default: until the coefficients close, <= 10)")
    p.add_argument("--exact", action="store_true",
                   help="keep p_hat and s0 symbolic (Singular when on PATH, else sympy)")
    p.add_argument("--budget", type=float, default=120.0,
                   help="seconds allowed for --exact (default 120)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--backend", default="flint", choices=["flint", "sympy", "singular"])
    p.add_argument("--json", action="store_true", help="stable JSON on stdout")
    p.set_defaults(func=run_identify)

    d = sub.add_parser("distinguish", help="distinguishability of two models (Definition 3)")
    d.add_argument("model_a")
    d.add_argument("model_b")
    d.add_argument("--max-order", type=int, default=10)
    d.add_argument("--given", default=None,
                   help='known equal parameters, e.g. "p3=q3,p4=q4", or a condition file such as '
                        "library/paper/ex4-known-angle.yaml (a mapping under 'given')")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--backend", default="flint", choices=["flint", "sympy", "singular"])
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=run_distinguish)


def _check_order(value, name):
    from cas_plugin.errors import ModelError

    if value is not None and not 0 <= value <= 30:
        raise ModelError("order out of range", field=name, value=value, hint="use 0 to 30")


def run_identify(args) -> int:
    from cas_plugin.engine.identifiability import identifiability
    from cas_plugin.model.contact_model import load_model

    _check_order(args.order, "--order")
    model = load_model(args.model)
    if args.exact:
        from cas_plugin.engine.exact import exact_identifiability

        result = exact_identifiability(model, order=args.order, seed=args.seed,
                                       budget=args.budget)
        if result.data is None:
            # the data level is decided at generic points (exact mode is the coefficient test's)
            import dataclasses

            from cas_plugin.engine.data_level import data_identifiability
            from cas_plugin.engine.identifiability import DEFAULT_MAX_ORDER, PreparedModel

            prep = PreparedModel(model, DEFAULT_MAX_ORDER if args.order is None else args.order)
            result = dataclasses.replace(result, data=data_identifiability(
                prep, result, seed=args.seed, backend="flint"))
    else:
        result = identifiability(model, order=args.order, seed=args.seed, backend=args.backend)
    emit(_stable(result), args.json, format_identifiability(result))
    return 0


def run_distinguish(args) -> int:
    from cas_plugin.engine.distinguishability import distinguishability
    from cas_plugin.model.contact_model import load_model

    _check_order(args.max_order, "--max-order")
    a, b = load_model(args.model_a), load_model(args.model_b)
    result = distinguishability(a, b, max_order=args.max_order, given=_given(args.given),
                                seed=args.seed, backend=args.backend)
    emit(_stable(result), args.json, format_distinguishability(result))
    return 0


def format_identifiability(r) -> str:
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
    for name, res in d.directions.items():
        extra = ""
        if res.certificate:
            extra = f" certificate {{{', '.join(res.certificate)}}}"
        elif res.witness:
            extra = (" witness " + ", ".join(f"{k} = {v}" for k, v in res.witness.items())
                     + (" (proved)" if res.witness_proved else " (not proved)"))
        elif res.dimension is not None and res.dimension >= 0:
            extra = (f" {res.solutions} solution(s)" if res.dimension == 0
                     else f" a family of dimension {res.dimension}")
        lines.append(f"    {name}: {res.verdict.value}{extra}")
    verdict = "agrees with" if d.agrees else "differs from"
    lines.append(f"    {verdict} the coefficient test" + ("" if d.agrees else ":"))
    lines += [f"    - {reason}" for reason in d.reasons]
    return lines


def format_distinguishability(r) -> str:
    lines = [f"{r.model_a} vs {r.model_b}: {r.verdict.value} (uniform: {r.uniform_verdict.value}; "
             "Taylor coefficients, Definition 3)"]
    for d, strengths in r.directions.items():
        for s, res in strengths.items():
            extra = ""
            if res.certificate:
                extra = f" certificate {{{', '.join(res.certificate)}}}"
            if res.witness:
                extra = " witness " + ", ".join(f"{k}={v}" for k, v in res.witness.items())
            lines.append(f"  {d} {s}: {res.verdict.value} at order {res.order}, nu={res.nu}{extra}")
    lines.append(f"  nu = {r.nu} (uniform), generic {r.nu_generic}; bounds {r.bounds}")
    lines += [f"  note: {n}" for n in r.notes]
    if r.data is not None:
        lines += format_data_distinguishability(r.data)
    return "\n".join(lines)


def _given(value):
    """``--given``: inline ``p3=q3,...`` or a YAML condition file with a ``given`` mapping."""
    import os

    import yaml

    from cas_plugin.errors import ModelError

    if not value or not os.path.isfile(value):
        return value
    try:
        with open(value, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as exc:
        raise ModelError(f"cannot read condition file: {exc}", path=value) from None
    given = data.get("given") if isinstance(data, dict) else None
    if not isinstance(given, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                              for k, v in given.items()):
        raise ModelError("a condition file needs a mapping 'given' of A parameter to B parameter",
                         path=value, field="given", value=given, hint="given: {p3: q3, p4: q4}")
    return given


def _stable(result) -> dict:
    """The result without its wall-clock time (reported on stderr), so JSON output is stable."""
    import sys

    data = result.to_dict()
    seconds = data.pop("seconds", None)
    if seconds is not None:
        print(f"cas-plugin: computed in {seconds:.3f} s", file=sys.stderr)
    return data
