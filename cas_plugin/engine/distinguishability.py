"""Distinguishability of two contact models (paper Definition 3, eq. 10).

Direction (i) ``a_to_b``: given the parameters ``p`` of A, is there ``q`` of B
with the same Taylor coefficients?  Direction (ii) ``b_to_a`` swaps the roles.
Each direction is decided at two strengths:

* *generic*: ``p`` is a random rational point on ``H_a`` and ``s0`` a random
  point of A's contact manifold (Walter's "for almost any p");
* *uniform*: ``p`` stays symbolic, constrained only by ``H_a`` (the paper's
  "valid for all choices of parameters"), ``s0`` random.

The order is raised from 0 and coefficient equations are added in graded order
until the system becomes contradictory (1 in the ideal); the shortest
contradictory prefix gives ``nu`` and a smallest contradictory subset is the
certificate.  When the coefficients close without contradiction a witness
``q = phi(p)`` is searched and proved identically.
"""

from __future__ import annotations

import dataclasses
import time

from cas_plugin.algebra.backends import backend_statement, get_backend, resolve_backend_name, unlucky_primes
from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.polys import PointValue, Ring, Substitution, evaluate, poly_text, to_fmpz_primitive
from cas_plugin.algebra.sampling import SAMPLE_SET_SIZE, Sampler
from cas_plugin.engine.bounds import distinguishability_bounds
from cas_plugin.engine.certificates import (CONTRADICTION_TRIES, DELETION_BUDGET, ENDLESS_SECONDS,
                                            MINIMUM_SECONDS, TRIAL_SECONDS, UnitTest,
                                            certificate_notes, shortest_contradiction,
                                            smallest_contradiction, trial_budget, unlucky_notes)
from cas_plugin.engine.data_distinction import data_distinguishability
from cas_plugin.engine.pairs import (Pair, Side, common_sensors, given_label, parse_given,
                                     preferred_by_suffix, prepare_pair, pretty_map)
from cas_plugin.engine.results import (DirectionResult, DirectionVerdict, Distinguishability,
                                       DistinguishabilityResult, with_data)
from cas_plugin.engine.taylor import coefficient_rows
from cas_plugin.engine.witness import affine_maps_through, find_signed_maps, prove_map
from cas_plugin.model.contact_model import ContactModel

# common_sensors and parse_given live in cas_plugin.engine.pairs; they are exported here too
__all__ = ["DEFAULT_MAX_ORDER", "common_sensors", "distinguishability", "parse_given"]

DEFAULT_MAX_ORDER = 10
UNIFORM_MAX_UNKNOWNS = 12  # over Q larger symbolic-p systems are left to the generic strength


def distinguishability(model_a: ContactModel, model_b: ContactModel, *,
                       max_order: int = DEFAULT_MAX_ORDER, given=None, seed: int = 0,
                       backend: str = "auto", second_point: bool = True,
                       evidence: bool = True, data: bool | None = None) -> DistinguishabilityResult:
    """Decide whether two models are distinguishable (Definition 3), both directions.

    Parameters
    ----------
    model_a, model_b : ContactModel
    max_order : int
        Highest Taylor order tried (the paper gives up at 10).
    given : str or mapping, optional
        Known equal parameters, ``"p3=q3,p4=q4"`` (eq. 28).
    seed : int
    backend : {"auto", "modular", "flint", "sympy", "singular"}
        ``auto``: modular decisions when Singular is installed, else flint over Q.
    evidence : bool
        With ``False`` only the generic strength is decided, without nu or certificates
        (used by benchmarks); a witness is still searched and proved.
    data : bool, optional
        Whether to attach the data-level verdict (Definition 1, decided by
        :mod:`cas_plugin.engine.data_distinction`) as ``.data``; by default when ``evidence``.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> point = model_from_mapping({"name": "point", "sensors": ["u"], "parameters": ["p"],
    ...                             "equations": ["u - p"]})
    >>> cube = model_from_mapping({"name": "cube", "sensors": ["u"], "parameters": ["q"],
    ...                            "equations": ["u**3 - q"]})
    >>> r = distinguishability(point, cube)
    >>> r.verdict.value          # the functions u - p and u**3 - q differ for every p, q
    'distinguishable'
    >>> r.data.verdict.value     # but the only sensor stays at u = p: q = p**3 fits that path
    'indistinguishable'
    """
    start = time.perf_counter()
    backend = resolve_backend_name(backend)
    outvoted = len(unlucky_primes(backend))
    given_names = parse_given(given, model_a, model_b) if not isinstance(given, dict) else dict(given)
    if isinstance(given, dict):
        parse_given(given, model_a, model_b)
    pair = prepare_pair(model_a, model_b, given_names)
    directions = {}
    notes = []
    for name, src, dst in (("a_to_b", pair.a, pair.b), ("b_to_a", pair.b, pair.a)):
        generic = _direction(pair, src, dst, name, "generic", max_order, seed, backend,
                             light=not evidence)
        if not evidence:
            directions[name] = {"generic": generic, "uniform": generic}
            continue
        if generic.verdict is DirectionVerdict.WITNESS:
            # the witness is proved identically in p, so it holds at the uniform strength too
            uniform = dataclasses.replace(generic, strength="uniform", notes=list(generic.notes))
        else:
            uniform = _direction(pair, src, dst, name, "uniform", max_order, seed, backend)
            if uniform.verdict is DirectionVerdict.CONSISTENT:
                uniform.notes[:] = ["no contradiction holds for every p: exceptional parameter "
                                    "values admit a fit (the generic strength decides)"]
        directions[name] = {"generic": generic, "uniform": uniform}
    verdict = _overall(directions, "generic")
    uniform = _overall(directions, "uniform")
    second = {}
    if second_point and evidence:
        other = {name: _direction(pair, src, dst, name, "generic", max_order, seed + 1, backend,
                                  light=True)
                 for name, src, dst in (("a_to_b", pair.a, pair.b), ("b_to_a", pair.b, pair.a))}
        # the second point decides contradiction or not; it does not search witnesses again
        contradicts = lambda r: r.verdict is DirectionVerdict.CONTRADICTION
        agrees = all(contradicts(other[d]) == contradicts(directions[d]["generic"]) for d in other)
        second = {"seed": seed + 1, "agrees": agrees,
                  "directions": {d: other[d].verdict.value for d in other}}
        if not agrees:
            notes.append("DISAGREEMENT between the two random points: "
                         + ", ".join(f"{d}: {directions[d]['generic'].verdict.value} vs "
                                     f"{other[d].verdict.value}" for d in other))
    for d in directions.values():
        for r in d.values():
            notes += [f"{r.direction}/{r.strength}: {n}" for n in r.notes]
    gen_nus = [d["generic"].nu for d in directions.values() if d["generic"].nu is not None]
    uni_nus = [d["uniform"].nu for d in directions.values() if d["uniform"].nu is not None]
    cert_sizes = [len(r.certificate) for d in directions.values() for r in d.values()
                  if r.verdict is DirectionVerdict.CONTRADICTION]
    order = max(d["generic"].order for d in directions.values())
    witness = next((d[s].witness for d in directions.values() for s in ("generic", "uniform")
                    if d[s].verdict is DirectionVerdict.WITNESS), None)
    beta = len(model_b.constraints)
    k_star = order if verdict is Distinguishability.DISTINGUISHABLE else None
    nu = max(uni_nus) if uni_nus and uniform is Distinguishability.DISTINGUISHABLE else None
    bounds = distinguishability_bounds(beta, len(pair.sensors), k_star, nu)
    bounds["nu_generic"] = max(gen_nus) if gen_nus else None
    degree = max([sum(m) for e in pair.a.equations + pair.b.equations for m in e.monoms()] + [1])
    probability = (
        f"Generic strength: random points (seed {seed}, confirmed at seed {seed + 1}) with "
        f"coordinates from about {SAMPLE_SET_SIZE} rationals; a contradiction found at a random p "
        "holds for p off a proper algebraic subset of degree D with probability at least "
        f"1 - D/{SAMPLE_SET_SIZE} (Schwartz-Zippel; model degree {degree}). Uniform strength keeps "
        "p symbolic: its contradictions hold for every p on H, at the random s0."
        + backend_statement(backend))
    notes += unlucky_notes(backend, outvoted)
    result = DistinguishabilityResult(
        model_a=model_a.name, model_b=model_b.name, verdict=verdict, uniform_verdict=uniform,
        directions=directions, order=order, nu=nu,
        nu_generic=max(gen_nus) if gen_nus and verdict is Distinguishability.DISTINGUISHABLE else None,
        nu_certificate=max(cert_sizes) if cert_sizes else None,
        certificate={d: {s: r.certificate for s, r in v.items()} for d, v in directions.items()},
        witness=witness, given=given_names, equations=_equation_records(pair) if evidence else [],
        bounds=bounds, mode="generic+uniform", seed=seed, backend=backend,
        probability=probability, second_point=second, notes=notes,
        seconds=round(time.perf_counter() - start, 4))
    if data if data is not None else evidence:
        level = data_distinguishability(pair, result, seed=seed, backend=backend,
                                        second_point=second_point, evidence=evidence)
        result = with_data(result, level, start)
    return result


def _overall(directions, strength) -> Distinguishability:
    res = [d[strength].verdict for d in directions.values()]
    if all(v is DirectionVerdict.CONTRADICTION for v in res):
        return Distinguishability.DISTINGUISHABLE
    if any(v is DirectionVerdict.WITNESS for v in res):
        return Distinguishability.INDISTINGUISHABLE
    return Distinguishability.INCONCLUSIVE


def _side_label(letter, index, equation, n_equations):
    """``a5`` (``a5.2`` for equation 2 of a multiple contact); ``0`` for a padded equation."""
    if equation >= n_equations:
        return "0"
    return f"{letter}{index}" + (f".{equation + 1}" if n_equations > 1 else "")


def _label(row, neq_a, neq_b, eq_a, eq_b):
    """Label of a row comparing equation ``eq_a`` of A with ``eq_b`` of B, A on the left."""
    return f"{_side_label('a', row.index, eq_a, neq_a)}={_side_label('b', row.index, eq_b, neq_b)}"


def _equation_records(pair: Pair) -> list[dict]:
    rows, _, _ = coefficient_rows([pair.a.series, pair.b.series], 2, pair.assignments[0])
    out = []
    na, nb = len(pair.a.equations), len(pair.b.equations)
    for row in rows:
        out.append({"label": _label(row, na, nb, row.equation,
                                    pair.assignments[0][row.equation]), "order": row.order,
                    "derivative": row.derivative,
                    "a": poly_text(row.polys[0]),
                    "b": poly_text(row.polys[1])})
    return out


def _direction(pair: Pair, src: Side, dst: Side, name: str, strength: str, max_order: int,
               seed: int, backend: str, light: bool = False) -> DirectionResult:
    """Run one direction under every equation assignment; contradiction needs all of them."""
    runs = [_direction_assignment(pair, src, dst, name, strength, max_order, seed, backend,
                                  assignment, light)
            for assignment in pair.assignments]
    results = [r for r, _ in runs]
    failing = [r for r in results if r.verdict is not DirectionVerdict.CONTRADICTION]
    if failing:
        best = next((r for r in failing if r.verdict is DirectionVerdict.WITNESS), failing[0])
        return best
    # only the matching shown gets a certificate: its search is the expensive part
    worst = max(range(len(runs)), key=lambda k: (results[k].nu or 0, -k))
    result, certify = runs[worst]
    if certify is not None:
        result = certify()
    if len(results) > 1:
        result.notes.append(f"all {len(results)} matchings of the equations are contradictory; "
                            "the one needing most equations is shown")
    return result


def _direction_assignment(pair, src, dst, name, strength, max_order, seed, backend, assignment,
                          light):
    # rows pair the source's equation e with the destination's equation assignment[e]
    if src is pair.a:
        series, assign = [pair.a.series, pair.b.series], assignment
    else:
        inverse = [0] * len(assignment)
        for i, j in enumerate(assignment):
            inverse[j] = i
        series, assign = [pair.b.series, pair.a.series], inverse
    # rows depend on the direction and matching only: share them between strengths and points
    cache_key = (src is pair.a, tuple(assign), max_order)
    mirror = (src is not pair.a, tuple(assign), max_order)
    if cache_key not in pair.rows_cache:
        if mirror in pair.rows_cache and list(assign) == sorted(assign):
            # under the identity matching the rows of the other direction are these rows with
            # the two sides swapped (same graded order, signs common to both sides)
            rows, closure, reached = pair.rows_cache[mirror]
            pair.rows_cache[cache_key] = ([dataclasses.replace(r, polys=r.polys[::-1])
                                           for r in rows], closure, reached)
        else:
            pair.rows_cache[cache_key] = coefficient_rows(series, max_order, assign)
    rows, closure, reached = pair.rows_cache[cache_key]
    na, nb = len(pair.a.equations), len(pair.b.equations)
    a_first = src is pair.a

    def label(row):
        # keep A on the left of every label whatever the direction
        if a_first:
            return _label(row, na, nb, row.equation, assign[row.equation])
        return _label(row, na, nb, assign[row.equation], row.equation)

    # the destination's known parameters (ContactModel.known) are constants: fixed at a generic
    # point of its constraint set, unless a given condition ties them to the source
    tied = set(pair.given.values()) if a_first else set(pair.given.keys())
    known_names = [dst.rename[k] for k in dst.model.known if dst.rename[k] not in tied]
    if strength == "generic" and closure is not None and not known_names:
        inverse = _inverse_witness(pair, src, dst, assignment, a_first, backend)
        if inverse is not None:
            # a proved map solves every coefficient equation: no point, basis or search needed
            labels = [label(row) for row in rows if not _identically_equal(row, src, dst)]
            base_labels = [f"H_{dst.tag}{j + 1}" for j, h in enumerate(dst.constraints)
                           if not h.is_zero()]
            base_labels += [given_label(pair, a, b) for a, b in pair.given.items()]
            notes = ["witness: the inverse of the other direction's witness, proved for this "
                     "direction"]
            return (DirectionResult(name, strength, DirectionVerdict.WITNESS, closure, None,
                                    labels + base_labels, [], False, inverse, True, assignment,
                                    notes), None)
    sampler = Sampler(seed)
    src_point = sampler.parameters(src.ring, src.constraints, src.params)
    s0, on_manifold = sampler.sensor_point(src.ring, src.equations, pair.sensors, pair.angles,
                                           src_point)
    s0 = {k: v for k, v in s0.items() if k not in src_point}
    notes = []
    known_vals = {}
    if known_names:
        dst_point = Sampler(seed + 7).parameters(dst.ring, dst.constraints, dst.params)
        known_vals = {k: dst_point[k] for k in known_names}
    dst_unknowns = [p for p in dst.params if p not in known_vals]
    if (strength == "uniform" and len(src.params) + len(dst_unknowns) > UNIFORM_MAX_UNKNOWNS
            and not get_backend(backend).modular):
        notes.append(f"uniform strength not attempted: {len(src.params) + len(dst_unknowns)} "
                     f"unknowns exceed {UNIFORM_MAX_UNKNOWNS} (Gröbner bases of such systems can "
                     "run for hours); the generic strength decides")
        return (DirectionResult(name, strength, DirectionVerdict.OPEN, 0, None, [], [], False,
                                None, False, assignment, notes), None)
    if strength == "generic":
        unknown = Ring.get(dst_unknowns)
        src_value = PointValue(src.ring, {**src_point, **s0})
        lift_src = lambda poly: unknown.constant(src_value(poly))
        if not on_manifold:
            notes.append("s0 is not on the source's contact manifold (no rational solution)")
    else:
        unknown = Ring.get(src.params + dst_unknowns)
        lift_src = Substitution(src.ring, s0, unknown)
    eqs, labels, orders, row_of = [], [], [], []
    dst_at_s0 = Substitution(dst.ring, {**s0, **known_vals}, unknown)
    for r, row in enumerate(rows):
        poly = dst_at_s0(row.polys[1]) - lift_src(row.polys[0])
        if poly.is_zero():
            continue
        eqs.append(poly)
        labels.append(label(row))
        orders.append(row.order)
        row_of.append(r)
    base, base_labels = [], []
    for j, h in enumerate(dst.constraints):
        fixed = evaluate(h, dst.ring, known_vals, unknown)
        if not fixed.is_zero():
            base.append(fixed)
            base_labels.append(f"H_{dst.tag}{j + 1}")
    if strength == "uniform":
        for j, h in enumerate(src.constraints):
            base.append(evaluate(h, src.ring, {}, unknown))
            base_labels.append(f"H_{src.tag}{j + 1}")
    for a_name, b_name in pair.given.items():
        s_name, d_name = (a_name, b_name) if a_first else (b_name, a_name)
        rhs = unknown.gen(s_name) if strength == "uniform" else unknown.constant(src_point[s_name])
        base.append(unknown.gen(d_name) - rhs)
        base_labels.append(given_label(pair, a_name, b_name))
    beta = len(dst.constraints)
    # convert once: every ideal below is built from these integer polynomials
    base = [to_fmpz_primitive(b, unknown) for b in base]
    eqs = [to_fmpz_primitive(e, unknown) for e in eqs]
    # rows proved consistent at the generic point (same seed, matching): at the uniform
    # strength their systems are consistent too, being the generic ones before slicing
    hint_key = (src is pair.a, tuple(assign), max_order, seed)
    if strength == "uniform":
        consistent_rows = pair.consistent_rows.get(hint_key, 0)
        is_unit = UnitTest(unknown, backend,
                            (Substitution(unknown, src_point, Ring.get(dst_unknowns)),
                             Ring.get(dst_unknowns)), budget=trial_budget(backend, unknown))
    else:
        consistent_rows = 0
        is_unit = UnitTest(unknown, backend, budget=trial_budget(backend, unknown))
    full = Ideal(unknown, base + eqs, backend)
    if consistent_rows == len(rows):
        contradictory = False  # the generic system is consistent: so is the uniform one
    else:
        contradictory = full.is_unit
    if contradictory and light:
        return (DirectionResult(name, strength, DirectionVerdict.CONTRADICTION,
                                orders[-1] if orders else 0, None, [], [], False, None, False,
                                assignment, notes), None)
    if strength == "generic" and not light and not contradictory:
        pair.consistent_rows[hint_key] = len(rows)  # every row: the uniform run is consistent
    if contradictory:
        lo = sum(1 for r in row_of if r < consistent_rows)
        n, proved = shortest_contradiction(is_unit, base, eqs, lo)
        order = orders[n - 1] if n else 0
        nu = n + beta
        prefix = labels[:n] + base_labels
        if n and proved < n - 1:
            notes.append(f"nu = {nu} is an upper bound: the shorter prefixes after the first "
                         f"{max(proved, 0)} equations (proved consistent) could not be decided "
                         f"within {is_unit.seconds or TRIAL_SECONDS:g} s each")
        if strength == "generic" and not light:
            pair.consistent_rows[hint_key] = row_of[proved] if proved >= 0 else 0
        if light:
            return (DirectionResult(name, strength, DirectionVerdict.CONTRADICTION, order, None,
                                    [], [], False, None, False, assignment, notes), None)

        def certify():
            budget = trial_budget(backend, unknown, DELETION_BUDGET)
            seconds = MINIMUM_SECONDS if budget else None
            is_unit.renew(budget)
            cert, minimum, minimal = smallest_contradiction(
                is_unit, base + eqs[:n], base_labels + labels[:n], seconds=seconds,
                endless_seconds=ENDLESS_SECONDS if budget else None,
                consistent=[range(len(base) + proved)] if proved >= 0 else [])
            notes.extend(certificate_notes(is_unit, minimum, minimal, f"at most "
                                           f"{CONTRADICTION_TRIES} bases" + (
                                               f" and {seconds:g} s" if seconds else "")))
            return DirectionResult(name, strength, DirectionVerdict.CONTRADICTION, order, nu,
                                   prefix, cert, minimum, None, False, assignment, notes)

        return DirectionResult(name, strength, DirectionVerdict.CONTRADICTION, order, nu, prefix,
                               [], False, None, False, assignment, notes), certify
    order = rows[-1].order if rows else 0
    if closure is None:
        notes.append(f"no contradiction up to order {reached} and the coefficients did not close")
        return (DirectionResult(name, strength, DirectionVerdict.OPEN, reached, None,
                                labels + base_labels, [], False, None, False, assignment,
                                notes), None)
    if known_vals:
        notes.append("solutions exist with all coefficients (closure at order "
                     f"{closure}); no witness is searched because {', '.join(known_names)} of "
                     f"{dst.model.name} are known constants")
        return (DirectionResult(name, strength, DirectionVerdict.CONSISTENT, closure, None,
                                labels + base_labels, [], False, None, False, assignment,
                                notes), None)
    witness, proved, why = _witness(pair, src, dst, full if strength == "generic" else None,
                                    src_point, assignment, a_first, backend, seed)
    if witness and proved:
        return (DirectionResult(name, strength, DirectionVerdict.WITNESS, closure, None,
                                labels + base_labels, [], False, witness, True, assignment,
                                notes), None)
    notes.append("solutions exist with all coefficients (closure at order "
                 f"{closure}) but no witness map was proved" + (f": {why}" if why else ""))
    return (DirectionResult(name, strength, DirectionVerdict.CONSISTENT, closure, None,
                            labels + base_labels, [], False, witness, False, assignment,
                            notes), None)


def _witness(pair, src, dst, generic_ideal, src_point, assignment, a_first, backend, seed):
    """Search ``dst params = phi(src params)`` consistent at a generic point, then prove it.

    Signed maps (``q = +-p, 0, +-1``) first; then affine maps through the rational
    solutions at several independent generic points (a fixed rotation of a normal, a
    shifted offset), each proved identically like the signed ones.
    """
    if generic_ideal is None:
        return None, False, "witnesses are searched at the generic strength"
    src_vals = {p: src_point[p] for p in src.params}
    # pair parameters by their numeric suffix (q3 <-> p3) before trying the others
    maps = find_signed_maps(generic_ideal, dst.params, src_vals, preferred_by_suffix(src, dst),
                            limit=4)
    last = "no map of the form q = +-p, 0, +-1 fits"
    for mapping in maps:
        pretty, proved, why = _prove_witness(pair, src, dst, mapping, assignment, a_first, backend)
        if proved:
            return pretty, True, ""
        last = why
    affine = _affine_maps(pair, src, dst, generic_ideal, src_vals, assignment, seed, backend)
    for mapping in affine:
        pretty, proved, why = _prove_witness(pair, src, dst, mapping, assignment, a_first, backend)
        if proved:
            return pretty, True, ""
        last = why
    if not maps and not affine:
        return None, False, last + "; no affine map through the generic solutions fits"
    return pretty_map(src, dst, (maps or affine)[0]), False, last


AFFINE_EXTRA_POINTS = 2


def _affine_maps(pair, src, dst, generic_ideal, src_vals, assignment, seed, backend):
    """Affine maps through one rational solution at each of several generic points."""
    def sample(k):
        ideal, values = _generic_ideal(pair, src, dst, assignment, seed + 1000 + k, backend)
        return values, ideal

    return affine_maps_through(generic_ideal, src_vals, src.params, dst.params, sample,
                               AFFINE_EXTRA_POINTS)


def _generic_ideal(pair, src, dst, assignment, seed, backend):
    """The generic-strength system of one direction at another random point (no knowns)."""
    if src is pair.a:
        assign = assignment
    else:
        assign = [0] * len(assignment)
        for i, j in enumerate(assignment):
            assign[j] = i
    cached = [v for k, v in pair.rows_cache.items() if k[0] == (src is pair.a)
              and k[1] == tuple(assign)]
    if not cached:
        return None, None
    rows = cached[0][0]
    sampler = Sampler(seed)
    src_point = sampler.parameters(src.ring, src.constraints, src.params)
    s0, _ = sampler.sensor_point(src.ring, src.equations, pair.sensors, pair.angles, src_point)
    s0 = {k: v for k, v in s0.items() if k not in src_point}
    unknown = Ring.get(dst.params)
    src_value = PointValue(src.ring, {**src_point, **s0})
    dst_at_s0 = Substitution(dst.ring, s0, unknown)
    polys = [dst_at_s0(row.polys[1]) - unknown.constant(src_value(row.polys[0])) for row in rows]
    polys += [evaluate(h, dst.ring, {}, unknown) for h in dst.constraints]
    a_first = src is pair.a
    for a_name, b_name in pair.given.items():
        s_name, d_name = (a_name, b_name) if a_first else (b_name, a_name)
        polys.append(unknown.gen(d_name) - unknown.constant(src_point[s_name]))
    return Ideal(unknown, [p for p in polys if not p.is_zero()], backend), \
        {p: src_point[p] for p in src.params}


def _prove_witness(pair, src, dst, mapping, assignment, a_first, backend):
    """Prove ``F_dst(mapping(p), s) == F_src(p, s)`` on the source's constraint set.

    Returns ``(pretty map, proved, reason)``; a proved map is kept on the pair, where the
    other direction finds its inverse.
    """
    given_ok = all((mapping.get(b) == a) if a_first else (mapping.get(a) == b)
                   for a, b in pair.given.items())
    if not given_ok:
        return None, False, "map violates a given condition"
    # map the source's equations onto the destination's matching equations; the shorter
    # residual vector is padded with zeros, so an unmatched equation must vanish identically
    n = len(assignment)
    src_eqs = [src.equations[e] if e < len(src.equations) else src.ring.zero() for e in range(n)]
    if a_first:
        match = {e: assignment[e] for e in range(n)}
    else:
        match = {j: i for i, j in enumerate(assignment)}
    dst_eqs = [dst.equations[match[e]] if match[e] < len(dst.equations) else dst.ring.zero()
               for e in range(n)]
    proved, reasons = prove_map(src.ring, src_eqs, src.constraints, dst.ring, dst_eqs,
                                dst.constraints, mapping, backend)
    if not proved:
        return None, False, "; ".join(reasons)
    pair.witnesses[(a_first, tuple(assignment))] = dict(mapping)
    return pretty_map(src, dst, mapping), True, ""


def _identically_equal(row, src, dst) -> bool:
    """Both sides of ``row`` are the same polynomial in the sensors alone (an identity).

    Such a row vanishes at every point, so the generic system never contains it; any other
    row is an equation on the parameters.
    """
    a, b = row.polys
    if any(a.degrees()[:len(src.params)]) or any(b.degrees()[:len(dst.params)]):
        return False
    # the sensor variables come last in both rings, in the same order: equal text, equal poly
    return str(a) == str(b)


def _inverse_witness(pair, src, dst, assignment, a_first, backend):
    """The other direction's proved witness inverted and proved here, if it is invertible.

    Only a signed permutation (each parameter to +-one parameter, bijectively) has an
    inverse of the same form; the inverse still needs its own proof, since the map may send
    the destination's constraint set outside the source's.
    """
    other = pair.witnesses.get((not a_first, tuple(assignment)))
    if other is None or len(other) != len(src.params) or len(src.params) != len(dst.params):
        return None
    inverse = {}
    for target, expr in other.items():
        name = expr.lstrip("-")
        if name not in dst.params or name in inverse:
            return None
        inverse[name] = ("-" if expr.startswith("-") else "") + target
    inverse = {d: inverse[d] for d in dst.params}  # the search's order
    pretty, proved, _ = _prove_witness(pair, src, dst, inverse, assignment, a_first, backend)
    return pretty if proved else None
