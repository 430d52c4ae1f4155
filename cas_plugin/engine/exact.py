"""Exact identifiability: ``p_hat`` and ``s0`` kept symbolic (paper Definition 4 as stated).

Circle pairs of ``p_hat`` and of the sensor angles are written through the
rational parameterisation ``t -> ((1-t^2)/(1+t^2), 2t/(1+t^2))``; every other
parameter and position sensor is a free symbol.  The coefficient field is then
``Q(t..., h..., x...)`` and the verdict holds for *generic* values of all of
them without any random choice.  Singular does the algebra when it is on PATH;
otherwise SymPy's ``groebner`` over the fraction field runs in a child process
under the time budget.
"""

from __future__ import annotations

import multiprocessing as mp
import re
import time
from dataclasses import replace

from cas_plugin.algebra.backends import run_singular, singular_path
from cas_plugin.algebra.polys import Ring, cos_name, sin_name
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.identifiability import PreparedModel, identifiability, open_verdict
from cas_plugin.engine.results import Identifiability, IdentifiabilityResult
from cas_plugin.errors import BudgetExceededError, ComputationError
from cas_plugin.model.contact_model import ContactModel

__all__ = ["exact_identifiability", "exact_system"]


def _circle_pairs(prep: PreparedModel):
    """Parameters constrained as ``u**2 + v**2 - 1`` (pairs), from the model's constraints."""
    from cas_plugin.algebra.sampling import unit_sphere

    pairs = []
    for h in prep.constraints:
        names = unit_sphere(prep.ring, h)
        if names and len(names) == 2:
            pairs.append(tuple(sorted(names, key=prep.model.parameters.index)))
    return pairs


def exact_system(model: ContactModel, order: int | None = None, symbolic_s0: bool | None = None,
                 seed: int = 0):
    """The identifiability system with symbolic ``p_hat`` (and ``s0`` where feasible), as text.

    ``s0`` is symbolic by default for models with at most one angle; for spatial models the
    coefficient field with symbolic angles is too expensive (minutes in Singular for model C),
    so ``s0`` is a seeded random rational point there.

    Returns ``(field_parameters, unknowns, generators, hat_values, notes)`` where the
    generators are strings in the unknowns ``v1..vn`` over ``Q(field_parameters)``.
    """
    prep = PreparedModel(model, 10 if order is None else order)
    unknowns = list(model.unknowns)
    var = {p: f"v{i + 1}" for i, p in enumerate(unknowns)}
    field, hat, s0, notes = [], {}, {}, []
    pairs = _circle_pairs(prep)
    in_pair = {n for pr in pairs for n in pr}
    for k, (u, v) in enumerate(pairs):
        t = f"t{k + 1}"
        field.append(t)
        hat[u], hat[v] = f"((1-{t}^2)/(1+{t}^2))", f"((2*{t})/(1+{t}^2))"
    for i, p in enumerate(model.parameters):
        if p not in in_pair:
            h = f"h{i + 1}"
            field.append(h)
            hat[p] = h
    leftover = [h for h in prep.constraints if not _is_pair(prep, h, pairs)]
    if leftover:
        raise ComputationError("exact mode handles constraints of the form u**2 + v**2 - 1 only",
                               detail=f"other constraints: {len(leftover)}; use the generic mode")
    if symbolic_s0 is None:
        symbolic_s0 = len(model.angles) <= 1
    sampler = Sampler(seed)
    for j, a in enumerate(model.angles):
        if symbolic_s0:
            t = f"a{j + 1}"
            field.append(t)
            s0[cos_name(a)], s0[sin_name(a)] = f"((1-{t}^2)/(1+{t}^2))", f"((2*{t})/(1+{t}^2))"
        else:
            c, s = sampler.circle()
            s0[cos_name(a)], s0[sin_name(a)] = f"({c})", f"({s})"
    for j, s in enumerate(model.positions):
        if symbolic_s0:
            x = f"x{j + 1}"
            field.append(x)
            s0[s] = x
        else:
            s0[s] = f"({sampler.rational()})"
    if not symbolic_s0:
        notes.append(f"s0 is a random rational point (seed {seed}); p_hat is symbolic")
    known = {k: hat[k] for k in model.known}
    gens = []
    for row in prep.rows:
        lhs = _format(row.polys[0], prep.ring, {**s0, **known}, var)
        rhs = _format(row.polys[0], prep.ring, {**s0, **hat}, var)
        gens.append(f"({lhs})-({rhs})")
    for h in prep.constraints:
        gens.append(_format(h, prep.ring, known, var))
    return (field, [var[p] for p in unknowns], gens, {var[p]: hat[p] for p in unknowns}, prep,
            notes, symbolic_s0, {k: v for k, v in s0.items()})


def _is_pair(prep, h, pairs):
    from cas_plugin.algebra.sampling import unit_sphere

    names = unit_sphere(prep.ring, h)
    return bool(names) and tuple(sorted(names, key=prep.model.parameters.index)) in pairs


def _format(poly, ring: Ring, values: dict, var: dict) -> str:
    parts = []
    for monom, coeff in poly.terms():
        factors = [f"({coeff.p}/{coeff.q})" if coeff.q != 1 else f"({coeff.p})"]
        for i, e in enumerate(monom):
            if e:
                name = ring.names[i]
                base = values.get(name, var.get(name))
                if base is None:
                    raise ComputationError(f"no symbolic value for {name}")
                factors.append(f"{base}^{e}" if e > 1 else base)
        parts.append("*".join(factors))
    return "+".join(parts) or "0"


def exact_identifiability(model: ContactModel, *, order: int | None = None, seed: int = 0,
                          budget: float = 120.0) -> IdentifiabilityResult:
    """Identifiability with ``p_hat`` and ``s0`` symbolic; agrees with the generic mode.

    The generic result supplies the evidence records (certificates, symmetries); the
    verdict, dimension, solution count and per-parameter verdicts are replaced by the
    exact computation, and any disagreement is reported in ``notes``.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "line", "sensors": ["x"], "parameters": ["a", "b"],
    ...                         "equations": ["a*x + b"]})
    >>> exact_identifiability(m).verdict.value
    'globally_identifiable'
    """
    start = time.perf_counter()
    generic = identifiability(model, order=order, seed=seed)
    field, unknowns, gens, hat, prep, notes, symbolic_s0, s0 = exact_system(model, order,
                                                                            seed=seed)
    distinct_lower = 1 + sum(1 for s in generic.symmetries if s["proved"])
    if singular_path():
        backend = "singular"
        data = _singular(field, unknowns, gens, hat, budget, distinct_lower)
    else:
        backend = "sympy"
        data = _sympy_in_child(field, unknowns, gens, hat, budget)
    dim = data["dim"]
    solutions = data.get("solutions") if dim == 0 else None
    if dim > 0:
        verdict = Identifiability.UNIDENTIFIABLE
    else:
        verdict = Identifiability.GLOBALLY if solutions == 1 else Identifiability.LOCALLY
    verdict = open_verdict(verdict, order, prep)[0]  # the note is the generic run's
    params = {}
    for p, v in zip(model.unknowns, unknowns):
        if data["members"][v]:
            params[p] = Identifiability.GLOBALLY
        elif dim == 0:
            params[p] = Identifiability.LOCALLY
        else:
            params[p] = generic.parameters[p]  # finiteness along a family: generic evidence
    notes = list(generic.notes) + notes
    for key, mine, theirs in (("verdict", verdict, generic.verdict), ("dimension", dim,
                              generic.dimension), ("solutions", solutions, generic.solutions)):
        if mine != theirs:
            notes.append(f"DISAGREEMENT exact vs generic on {key}: {mine} vs {theirs}")
    for p in model.unknowns:
        if params[p] != generic.parameters[p]:
            notes.append(f"DISAGREEMENT exact vs generic on parameter {p}")
    point = {"field": field, "p_hat": {p: hat[v] for p, v in zip(model.unknowns, unknowns)},
             "s0": ("symbolic: angles a_j via ((1-a^2)/(1+a^2), 2a/(1+a^2)), positions x_j"
                    if symbolic_s0 else s0),
             "on_manifold": None}
    family = generic.family
    if dim > 0 and backend == "singular":
        by_name = dict(zip(model.unknowns, unknowns))
        free = [by_name[p] for p in generic.free_parameters]
        rename = {v: p for p, v in by_name.items()}
        raw = _singular_family(field, unknowns, gens, free, budget)
        family = [re.sub(r"\bv\d+\b", lambda m_: rename[m_.group(0)], f) for f in raw]
    return replace(generic, verdict=verdict, dimension=dim, solutions=solutions,
                   real_solutions=generic.real_solutions if solutions == generic.solutions else None,
                   parameters=params, family=family, mode="exact", backend=backend, point=point,
                   probability="exact: no random choice in the verdict (evidence records from the "
                               f"generic mode, seed {seed})",
                   notes=notes, seconds=round(time.perf_counter() - start, 4))


def _singular(field, unknowns, gens, hat, budget, distinct_lower=1):
    n = len(unknowns)
    # distinct solutions >= 1 + proved symmetries and <= vdim: the radical is needed only
    # when the two bounds differ
    lines = ['LIB "primdec.lib";', "option(redSB);", "short = 0;",
             f"ring r = (0,{','.join(field)}), ({','.join(unknowns)}), dp;",
             "ideal i = " + ",\n".join(gens) + ";", "ideal g = std(i);",
             'print("@dim " + string(dim(g)));',
             'if (dim(g) == 0) { print("@vdim " + string(vdim(g))); '
             f'if (vdim(g) > {distinct_lower}) {{ '
             'print("@rvdim " + string(vdim(std(radical(i))))); } '
             'else { print("@rvdim " + string(vdim(g))); } }']
    for v in unknowns:
        lines.append(f'print("@member {v} " + string(reduce({v} - {hat[v]}, g) == 0));')
    out = run_singular("\n".join(lines), timeout=budget)
    data = {"members": {}}
    for ln in out.splitlines():
        if ln.startswith("@dim "):
            data["dim"] = int(ln.split()[1])
        elif ln.startswith("@vdim "):
            data["multiplicity"] = int(ln.split()[1])
        elif ln.startswith("@rvdim "):
            data["solutions"] = int(ln.split()[1])
        elif ln.startswith("@member "):
            _, v, flag = ln.split()
            data["members"][v] = flag == "1"
    if "dim" not in data or len(data["members"]) != n:
        raise ComputationError("unexpected Singular output", backend="singular", detail=out[-2000:])
    if data["dim"] > 0:
        # a member test modulo g misses radical members; check those with Rabinowitsch
        pending = [v for v in unknowns if not data["members"][v]]
        if pending:
            extra = _singular_radical_members(field, unknowns, gens, hat, pending, budget)
            data["members"].update(extra)
    return data


def _singular_family(field, unknowns, gens, free, budget) -> list[str]:
    """The solution family over Q(p_hat): a basis for a block order with the free variables last."""
    deps = [v for v in unknowns if v not in free]
    order = f"(dp({len(deps)}),dp({len(free)}))" if deps and free else "dp"
    lines = ["option(redSB);", "short = 0;",
             f"ring r = (0,{','.join(field)}), ({','.join(deps + list(free))}), {order};",
             "ideal i = " + ",\n".join(gens) + ";", "ideal g = std(i);",
             'int k; for (k = 1; k <= size(g); k++) { print("@" + string(g[k])); }']
    out = run_singular("\n".join(lines), timeout=budget)
    return [ln[1:] + " = 0" for ln in out.splitlines() if ln.startswith("@")]


def _singular_radical_members(field, unknowns, gens, hat, pending, budget):
    out = {}
    lines = ["option(redSB);", f"ring r = (0,{','.join(field)}), ({','.join(unknowns)},tt), dp;",
             "ideal i = " + ",\n".join(gens) + ";"]
    for v in pending:
        lines.append(f"ideal j_{v} = i, 1 - tt*({v} - {hat[v]});")
        lines.append(f'print("@member {v} " + string(std(j_{v})[1] == 1));')
    text = run_singular("\n".join(lines), timeout=budget)
    for ln in text.splitlines():
        if ln.startswith("@member "):
            _, v, flag = ln.split()
            out[v] = flag == "1"
    return out


def _sympy_worker(field, unknowns, gens, hat, queue):
    try:
        import sympy

        from cas_plugin.model.expressions import parse_expression

        syms = {n: sympy.Symbol(n) for n in field + unknowns}
        # the generators are our own text (not user input), but parse them with the whitelist anyway
        exprs = [parse_expression(g.replace("^", "**"), syms, (), rational=True) for g in gens]
        domain = sympy.QQ.frac_field(*[syms[f] for f in field])
        gb = sympy.groebner(exprs, *[syms[u] for u in unknowns], order="grevlex", domain=domain)
        lms = [g.monoms(order="grevlex")[0] for g in gb.polys]
        dim = _dimension_from_lms(lms, len(unknowns)) if not gb.exprs == [1] else -1
        members = {}
        for u in unknowns:
            h = parse_expression(hat[u].replace("^", "**"), syms, (), rational=True)
            members[u] = gb.reduce(syms[u] - h)[1] == 0
        data = {"dim": dim, "members": members}
        if dim == 0:
            data["solutions"] = _count_standard(lms, len(unknowns))
        queue.put(data)
    except Exception as exc:  # pragma: no cover - reported to the parent
        queue.put({"error": repr(exc)})


def _dimension_from_lms(lms, n):
    from itertools import combinations

    supports = [frozenset(i for i, e in enumerate(m) if e) for m in lms]
    for size in range(n, -1, -1):
        for combo in combinations(range(n), size):
            s = frozenset(combo)
            if not any(sup <= s for sup in supports):
                return size
    return 0


def _count_standard(lms, n):
    count, frontier, seen = 0, [(0,) * n], {(0,) * n}
    while frontier:
        m = frontier.pop()
        if any(all(a >= b for a, b in zip(m, lm)) for lm in lms):
            continue
        count += 1
        for i in range(n):
            nxt = m[:i] + (m[i] + 1,) + m[i + 1:]
            if nxt not in seen:
                seen.add(nxt)
                frontier.append(nxt)
    return count


def _sympy_in_child(field, unknowns, gens, hat, budget):
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_sympy_worker, args=(field, unknowns, gens, hat, queue))
    proc.start()
    proc.join(budget)
    if proc.is_alive():
        proc.kill()
        proc.join()
        raise BudgetExceededError(f"exact mode with sympy exceeded the budget of {budget} s; "
                                  "install Singular (apt-get install --no-install-recommends "
                                  "singular) or raise --budget", budget=budget, backend="sympy")
    data = queue.get() if not queue.empty() else {"error": "no result"}
    if "error" in data:
        raise ComputationError("exact mode with sympy failed", backend="sympy",
                               detail=data["error"])
    return data
