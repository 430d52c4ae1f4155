"""Data-level distinguishability (paper Definition 1): can the data of one model's paths be fitted by the other?

Direction ``a_to_b`` takes generic paths of A (``p_hat``, the branch through ``s0``) and
looks for ``q`` with every ``F_B,e(q, .)`` vanishing on A's branch: the observation system
of B on A's observable space (:mod:`cas_plugin.engine.observation`).  No solution in both
directions: distinguishable.  A solution at the generic point (confirmed at a second one)
means the data of one model are explained by the other: indistinguishable; a map
``q = phi(p)`` is then searched (signed permutations, then affine maps through the
solutions at several points) and proved for every ``p``.  A contradiction gets nu and a
certificate, searched under a shared time budget (:data:`CERTIFICATE_SECONDS`).
"""

from __future__ import annotations

import dataclasses

from cas_plugin.algebra.backends import backend_statement, resolve_backend_name, unlucky_primes
from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.polys import Ring, evaluate, to_fmpz_primitive
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.branch import NotSmoothError
from cas_plugin.engine.certificates import (TRIAL_FORK_UNKNOWNS, UnitTest, certificate_notes,
                                            shortest_contradiction,
                                            smallest_contradiction, unlucky_notes)
from cas_plugin.engine.observation import (METHOD, NONDEG, Observation, data_probability, nondegeneracy,
                                           observation_system, observed)
from cas_plugin.engine.pairs import given_label, preferred_by_suffix, pretty_map, rename_affine
from cas_plugin.engine.results import (DataDirection, DataDistinguishability, DirectionVerdict,
                                       Distinguishability)
from cas_plugin.engine.witness import affine_maps_through, find_signed_maps, prove_fit

__all__ = ["CERTIFICATE_SECONDS", "compare_distinguishability", "data_distinguishability"]

AFFINE_SAMPLES_EXTRA = 2  # points beyond the number of source parameters + 1
CERTIFICATE_SECONDS = 3.0  # time of the nu trials of one direction, and of its certificate's
VISIT_LIMIT = 4000  # subsets visited (tried or skipped) by the minimum-certificate search
TRY_LIMIT = 201  # Gröbner bases among them


def data_distinguishability(pair, coefficient=None, *, seed: int = 0, backend: str = "auto",
                            second_point: bool = True,
                            evidence: bool = True) -> DataDistinguishability:
    """Distinguishability from sensor paths (Definition 1), both directions.

    ``pair`` is the coefficient test's prepared pair; ``coefficient`` its verdict (for
    ``agrees``/``reasons``).  Use :func:`cas_plugin.distinguish`, which attaches it as ``.data``.
    """
    backend = resolve_backend_name(backend)
    outvoted = len(unlucky_primes(backend))
    directions, notes = {}, []
    for name, src, dst in (("a_to_b", pair.a, pair.b), ("b_to_a", pair.b, pair.a)):
        hint = None
        if coefficient is not None:
            res = coefficient.directions[name]["generic"]
            if res.witness_proved and res.witness:
                hint = _ring_map(src, dst, res.witness)
        directions[name] = _direction(pair, src, dst, name, seed, backend, light=not evidence,
                                      hint=hint)
    verdict = _overall(directions)
    second = {}
    if second_point:
        other = {name: _direction(pair, src, dst, name, seed + 1, backend, light=True)
                 for name, src, dst in (("a_to_b", pair.a, pair.b), ("b_to_a", pair.b, pair.a))}
        contra = lambda r: r.verdict is DirectionVerdict.CONTRADICTION
        agrees = all(contra(other[d]) == contra(directions[d]) for d in other)
        second = {"seed": seed + 1, "agrees": agrees,
                  "directions": {d: other[d].verdict.value for d in other}}
        if not agrees:
            notes.append("DISAGREEMENT between the two random points: " + ", ".join(
                f"{d}: {directions[d].verdict.value} vs {other[d].verdict.value}" for d in other))
            verdict = Distinguishability.INCONCLUSIVE
    witness = next((d.witness for d in directions.values()
                    if d.verdict is DirectionVerdict.WITNESS), None)
    for d in directions.values():
        notes += [f"{d.direction}: {n}" for n in d.notes]
    result = DataDistinguishability(
        verdict=verdict, directions=directions, witness=witness, method=METHOD, seed=seed,
        backend=backend, probability=data_probability(seed) + backend_statement(backend),
        second_point=second, agrees=None, reasons=[],
        notes=notes + unlucky_notes(backend, outvoted))
    if coefficient is not None:
        result = compare_distinguishability(result, coefficient, pair)
    return result


def _overall(directions) -> Distinguishability:
    verdicts = [d.verdict for d in directions.values()]
    if all(v is DirectionVerdict.CONTRADICTION for v in verdicts):
        return Distinguishability.DISTINGUISHABLE
    if any(v in (DirectionVerdict.WITNESS, DirectionVerdict.CONSISTENT) for v in verdicts):
        return Distinguishability.INDISTINGUISHABLE
    return Distinguishability.INCONCLUSIVE


def _ring_map(src, dst, pretty) -> dict[str, str]:
    """A witness in the models' names (as results show it) in the pair ring's names."""
    return {dst.rename[k]: rename_affine(v, src.rename) for k, v in pretty.items()}


def _direction(pair, src, dst, name, seed, backend, light, hint=None) -> DataDirection:
    # a real branch's observable space can fail to be rational (its component is not defined
    # over Q): that is found when the system is built, and leaves the direction open too
    try:
        obs = _observation(pair, src, seed, backend)
        system = _direction_system(pair, src, dst, obs, seed, backend)
    except NotSmoothError as exc:
        return DataDirection(name, DirectionVerdict.OPEN, None, None, None, [], [], False, None,
                             False, "", [f"not decided: {exc}"])
    U, eqs, labels, base, base_labels, full, known_vals = system
    method_note = [] if obs.s0 else [f"{src.model.name} observed through {obs.method}"]
    if full.is_unit:
        if light:
            return DataDirection(name, DirectionVerdict.CONTRADICTION, None, -1, None, [], [],
                                 False, None, False, "")
        # the prefix search and the certificate have CERTIFICATE_SECONDS each; data-level
        # rings carry the Rabinowitsch variable, so a trial is forked earlier than the
        # coefficient test's
        is_unit = UnitTest(U, backend, fork_unknowns=TRIAL_FORK_UNKNOWNS - 4,
                           budget=CERTIFICATE_SECONDS)
        n, proved = shortest_contradiction(is_unit, base, eqs)
        is_unit.renew(CERTIFICATE_SECONDS)
        cert, minimum, minimal = smallest_contradiction(
            is_unit, base + eqs[:n], base_labels + labels[:n], try_limit=TRY_LIMIT,
            visit_limit=VISIT_LIMIT, connected_only=False,
            consistent=[range(len(base) + proved)] if proved >= 0 else [])
        notes_cert = certificate_notes(is_unit, minimum, minimal, f"at most {VISIT_LIMIT} "
                                       f"subsets and {CERTIFICATE_SECONDS:g} s of trials")
        beta = len(dst.constraints)
        return DataDirection(name, DirectionVerdict.CONTRADICTION, None, -1, n + beta,
                             labels[:n] + base_labels, cert, minimum, None, False, "",
                             method_note + notes_cert)
    dim = full.dimension
    count = full.count_solutions(seed) if dim == 0 else None
    notes = method_note + [f"the data of generic paths of {src.model.name} are fitted by parameters of "
             f"{dst.model.name} ({'%d solution(s)' % count if dim == 0 else 'a family of dimension %d' % dim})"]
    if light:
        return DataDirection(name, DirectionVerdict.CONSISTENT, count, dim, None, [], [], False,
                             None, False, "", notes)
    witness, proved, proof = _witness(pair, src, dst, full, obs, seed, backend, known_vals, hint)
    verdict = DirectionVerdict.WITNESS if proved else DirectionVerdict.CONSISTENT
    if witness and not proved:
        notes.append(f"a map fits at the generic point but was not proved for every parameter: {proof}")
    return DataDirection(name, verdict, count, dim, None, labels + base_labels, [], False,
                         witness, proved, proof if proved else "", notes)


def _direction_system(pair, src, dst, obs, seed, backend):
    tied = set(pair.given.values()) if src is pair.a else set(pair.given.keys())
    known_names = [dst.rename[k] for k in dst.model.known if dst.rename[k] not in tied]
    known_vals = {}
    if known_names:
        dst_point = Sampler(seed + 7).parameters(dst.ring, dst.constraints, dst.params)
        known_vals = {k: dst_point[k] for k in known_names}
    unknowns = [p for p in dst.params if p not in known_vals]
    U = Ring.get((NONDEG,) + tuple(unknowns))
    polys, labels, _, _, _ = observation_system(dst.ring, dst.equations, dst.params, U,
                                                known_vals, obs.branch.observable_space)
    base, base_labels = [], []
    rank = _generic_rank(pair, dst, seed, backend) if obs.s0 else 0
    nondeg = nondegeneracy(dst.ring, dst.equations, dst.params, pair.sensors, pair.angles, U,
                           {**known_vals, **obs.s0}, rank, Sampler(seed + 3571))
    for j, h in enumerate(dst.constraints):
        fixed = evaluate(h, dst.ring, known_vals, U)
        if not fixed.is_zero():
            base.append(fixed)
            base_labels.append(f"H_{dst.tag}{j + 1}")
    for a_name, b_name in pair.given.items():
        s_name, d_name = (a_name, b_name) if src is pair.a else (b_name, a_name)
        if d_name in U.index:
            base.append(U.gen(d_name) - U.constant(obs.p_hat[s_name]))
            base_labels.append(given_label(pair, a_name, b_name))
    base = [to_fmpz_primitive(b, U) for b in base]
    if nondeg is not None:
        base.append(nondeg)
        base_labels.append(f"N_{dst.tag}")
    eqs = [to_fmpz_primitive(e, U) for e in polys]
    labels = [f"{lab}[{dst.tag}]" for lab in labels]
    full = Ideal(U, base + eqs, backend)
    return U, eqs, labels, base, base_labels, full, known_vals


def _observation(pair, side, seed, backend) -> Observation:
    """``side`` observed at ``seed``: a direction's source is the other's destination, whose
    chart rank it needs, and the pairs of a build share their models (see :func:`observed`)."""
    return observed(side.ring, side.equations, side.constraints, side.params, pair.sensors,
                    pair.angles, seed, backend)


def _generic_rank(pair, side, seed, backend) -> int:
    """The rank of a model's contact manifold at its own generic point (its chart's rows),
    at the first ``seed`` asked (the rank is the same at every generic point)."""
    ranks = pair.__dict__.setdefault("_data_ranks", {})
    if side.tag not in ranks:
        try:
            ranks[side.tag] = _observation(pair, side, seed, backend).chart_rank
        except NotSmoothError:
            ranks[side.tag] = 0  # no point of its own: no rank condition
    return ranks[side.tag]


def _witness(pair, src, dst, full, obs, seed, backend, known_vals, hint=None):
    """A map ``q = phi(p)`` through the generic solutions, proved for every ``p``.

    The coefficient test's proved witness comes first: equal functions have equal zero sets.
    """
    if known_vals:
        return None, False, "known parameters of the destination are constants"
    if hint is not None:
        ok, proof = _prove(pair, src, dst, hint, backend)
        if ok:
            return pretty_map(src, dst, hint), True, proof
    unknowns = [p for p in dst.params]
    src_vals = {p: obs.p_hat[p] for p in src.params}
    candidates = find_signed_maps(full, unknowns, src_vals, preferred_by_suffix(src, dst), limit=4)
    tried = 0
    last = "no map of the form q = +-p, 0, +-1 fits"
    for mapping in candidates:
        tried += 1
        ok, proof = _prove(pair, src, dst, mapping, backend)
        if ok:
            return pretty_map(src, dst, mapping), True, proof
        last = proof
    affine = _affine_candidates(pair, src, dst, full, obs, seed, backend, src_vals)
    for mapping in affine:
        ok, proof = _prove(pair, src, dst, mapping, backend)
        if ok:
            return pretty_map(src, dst, mapping), True, proof
        last = proof
    first = candidates[0] if candidates else (affine[0] if affine else None)
    return (pretty_map(src, dst, first) if first else None), False, last


def _affine_candidates(pair, src, dst, full, obs, seed, backend, src_vals):
    """Affine maps through the rational solutions at several independent generic points."""
    def sample(k):
        try:
            other = _observation(pair, src, seed + 1000 + k, backend)
            system = _direction_system(pair, src, dst, other, seed + 1000 + k, backend)
        except NotSmoothError:
            return None
        return {p: other.p_hat[p] for p in src.params}, system[5]

    return affine_maps_through(full, src_vals, src.params,
                               [n for n in full.ring.names if n != NONDEG], sample,
                               AFFINE_SAMPLES_EXTRA)


def _prove(pair, src, dst, mapping, backend):
    for a_name, b_name in pair.given.items():
        s_name, d_name = (a_name, b_name) if src is pair.a else (b_name, a_name)
        if mapping.get(d_name) != s_name:
            return False, "the map violates a given condition"
    return prove_fit(src.ring, src.equations, src.constraints, dst.ring, dst.equations,
                     dst.constraints, mapping, backend)


def compare_distinguishability(data: DataDistinguishability, coef, pair) -> DataDistinguishability:
    """Set ``agrees`` and explain a difference with the coefficient test."""
    same = data.verdict is coef.verdict
    reasons = []
    a, b = pair.a.model, pair.b.model
    fits = [d for d in data.directions.values()
            if d.verdict in (DirectionVerdict.WITNESS, DirectionVerdict.CONSISTENT)]
    if data.verdict is Distinguishability.INDISTINGUISHABLE:
        for d in fits:
            src, dst = (a, b) if d.direction == "a_to_b" else (b, a)
            how = (f"the proved map {', '.join(f'{k} = {v}' for k, v in d.witness.items())}"
                   if d.witness_proved and d.witness else
                   f"{'%d parameter value(s)' % d.solutions if d.dimension == 0 else 'a family of parameters'}")
            reasons.append(f"every sensor path of {src.name} is also a path of {dst.name}, with "
                           f"{how}: an estimator cannot tell {src.name} from {dst.name}")
        if coef.verdict is Distinguishability.DISTINGUISHABLE:
            reasons.append("the coefficient test calls them distinguishable because the residual "
                           "functions differ (scale, sign, or equations observed apart), which "
                           "sensor data cannot show")
    elif data.verdict is Distinguishability.DISTINGUISHABLE and not same:
        reasons.append("no parameters of either model explain generic paths of the other, "
                       "although the coefficient test could not show a contradiction")
    return dataclasses.replace(data, agrees=same, reasons=reasons)
