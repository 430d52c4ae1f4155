"""``cas-plugin identify`` and ``cas-plugin distinguish``."""

from __future__ import annotations

from cas_plugin.cli import emit, non_negative_int, seconds
from cas_plugin.engine.text import format_distinguishability, format_identifiability


EXACT_BUDGET = 120.0  # seconds of the exact mode when no --budget is given


def register(sub, library):
    p = sub.add_parser("identify", help="identifiability of one model (Definition 4)")
    p.add_argument("model", help="model file (YAML) or the name of a shipped model (paper-A)")
    p.add_argument("--order", type=int, default=None,
                   help="highest Taylor order (default: until the coefficients close, <= 10)")
    p.add_argument("--exact", action="store_true",
                   help="keep p_hat and s0 symbolic (Singular when on PATH, else sympy)")
    p.add_argument("--budget", type=seconds, default=None, dest="command_budget",
                   help="seconds for the whole command, reading the model included; at the "
                        "budget it stops with exit 3 (default: no limit; --exact alone "
                        f"stops at {EXACT_BUDGET:g} s)")
    _point_options(p)
    p.set_defaults(func=run_identify)

    d = sub.add_parser("distinguish", help="distinguishability of two models (Definition 3)")
    d.add_argument("model_a", metavar="A", help="first model: a file (YAML) or a shipped model's name")
    d.add_argument("model_b", metavar="B", help="second model: a file (YAML) or a shipped model's name")
    d.add_argument("--max-order", type=int, default=10,
                   help="highest Taylor order before a direction is left open (default 10)")
    d.add_argument("--given", default=None,
                   help='known equal parameters, e.g. "p3=q3,p4=q4", or a condition file such as '
                        "library/paper/ex4-known-angle.yaml (a mapping under 'given')")
    d.add_argument("--budget", type=seconds, default=None, dest="command_budget",
                   help="seconds for the whole command, reading the models included; at the "
                        "budget it stops with exit 3 (default: no limit)")
    _point_options(d)
    d.set_defaults(func=run_distinguish)


def _point_options(p) -> None:
    """The options identify and distinguish share: random points, Gröbner backend, JSON."""
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the random points (default 0, as in the theorem base); the "
                        "second, confirming point uses seed + 1")
    p.add_argument("--backend", default="auto",
                   choices=["auto", "modular", "flint", "sympy", "singular"],
                   help="Gröbner backend (default auto: decisions modulo two random 30-bit "
                        "primes with Singular when it is on PATH, else flint over Q; "
                        "'cas-plugin doctor' lists what is found)")
    p.add_argument("--json", action="store_true", help="stable JSON on stdout")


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
                                       budget=args.command_budget or EXACT_BUDGET)
        if result.data is None:
            # the data level is decided at generic points (exact mode is the coefficient test's)
            import dataclasses

            from cas_plugin.engine.data_level import data_identifiability
            from cas_plugin.engine.identifiability import DEFAULT_MAX_ORDER, PreparedModel

            prep = PreparedModel(model, DEFAULT_MAX_ORDER if args.order is None else args.order)
            result = dataclasses.replace(result, data=data_identifiability(
                prep, result, seed=args.seed, backend=args.backend))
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


def _given(value):
    """``--given``: inline ``p3=q3,...`` or a YAML condition file with a ``given`` mapping."""
    import os

    from cas_plugin.errors import ModelError
    from cas_plugin.model.yaml_text import read_yaml

    if not value or not os.path.exists(value):
        return value
    data = read_yaml(value, "condition file")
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
