"""``cas-plugin identify`` and ``cas-plugin distinguish``."""

from __future__ import annotations

from ..cli import emit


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
    from ..errors import ModelError

    if value is not None and not 0 <= value <= 30:
        raise ModelError("order out of range", field=name, value=value, hint="use 0 to 30")


def run_identify(args) -> int:
    from ..identifiability import identifiability
    from ..model import load_model

    _check_order(args.order, "--order")
    model = load_model(args.model)
    if args.exact:
        from ..exact import exact_identifiability

        result = exact_identifiability(model, order=args.order, seed=args.seed,
                                       budget=args.budget)
    else:
        result = identifiability(model, order=args.order, seed=args.seed, backend=args.backend)
    emit(_stable(result), args.json, format_identifiability(result))
    return 0


def run_distinguish(args) -> int:
    from ..distinguishability import distinguishability
    from ..model import load_model

    _check_order(args.max_order, "--max-order")
    a, b = load_model(args.model_a), load_model(args.model_b)
    result = distinguishability(a, b, max_order=args.max_order, given=_given(args.given),
                                seed=args.seed, backend=args.backend)
    emit(_stable(result), args.json, format_distinguishability(result))
    return 0


def format_identifiability(r) -> str:
    lines = [f"{r.model}: {r.verdict.value}"]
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
    return "\n".join(lines)


def format_distinguishability(r) -> str:
    lines = [f"{r.model_a} vs {r.model_b}: {r.verdict.value} (uniform: {r.uniform_verdict.value})"]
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
    return "\n".join(lines)


def _given(value):
    """``--given``: inline ``p3=q3,...`` or a YAML condition file with a ``given`` mapping."""
    import os

    import yaml

    from ..errors import ModelError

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
