"""Signed-permutation maps between parameter sets, found at generic points and proved exactly.

A symmetry of a model (``F(sigma(p), s) == F(p, s)``) or a witness of
indistinguishability (``F_B(phi(p), s) == F_A(p, s)``) is searched among maps
sending each target parameter to ``+-`` a source parameter, ``0`` or ``+-1``:
candidates are tested for consistency with the coefficient ideal at a random
point, then the complete map is *proved* by reducing the difference of the
models modulo the constraints and ``c**2 + s**2 - 1``.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Mapping, Sequence

import flint

from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.modular import consistent_choices_mod_p
from cas_plugin.algebra.polys import Ring, to_fmpz_primitive

__all__ = ["affine_maps_through", "affine_text", "find_affine_maps", "find_signed_maps", "parse_affine", "prove_fit",
           "prove_map", "rational_points"]


def _candidates(target: str, source_names: Sequence[str], preferred: str | None):
    order = []
    if preferred:
        order += [(1, preferred), (-1, preferred)]
    for s in source_names:
        if s != preferred:
            order += [(1, s), (-1, s)]
    order += [(0, None), (1, "1"), (-1, "1")]
    return order


def find_signed_maps(ideal: Ideal, targets: Sequence[str], source_values: Mapping[str, object],
                     preferred: Mapping[str, str] | None = None, limit: int = 8,
                     budget: int = 4000) -> list[dict[str, str]]:
    """Consistent assignments ``target -> +-source | 0 | +-1`` at the ideal's random point.

    ``ideal`` lives in a ring containing the ``targets``; ``source_values`` are the
    rational values of the source parameters at the point.  Returns up to ``limit``
    complete maps, as text (``"-p3"``), found depth first within ``budget`` tests of partial
    maps; modulo primes the whole search is one Singular script
    (:func:`~cas_plugin.algebra.modular.consistent_choices_mod_p`).
    """
    ring = ideal.ring
    preferred = dict(preferred or {})
    sources = list(source_values)
    found: list[dict[str, str]] = []
    calls = 0

    exact = {src: _fmpq(v) for src, v in source_values.items()}
    exact["1"] = flint.fmpq(1)

    def value(sign, src):
        if sign == 0:
            return flint.fmpq(0)
        return exact[src] if sign > 0 else -exact[src]

    zctx = ring.zctx

    def fixes(t, v):
        # t - v as a primitive integer polynomial: q*t - p
        return zctx.gen(ring.index[t]) * int(v.q) - int(v.p)

    def text(sign, src):
        if sign == 0:
            return "0"
        return (src if sign > 0 else f"-{src}")

    def level(t):
        # one candidate per value: two sources (or +-1 and a source) may share one
        out, seen = [], set()
        for sign, src in _candidates(t, sources, preferred.get(t)):
            v = value(sign, src)
            key = (int(v.p), int(v.q))  # hashing an fmpq goes through Fraction, slowly
            if key not in seen:
                seen.add(key)
                out.append((fixes(t, v), text(sign, src)))
        return out

    def search(i, current: Ideal, chosen: dict):
        nonlocal calls
        if len(found) >= limit or calls > budget:
            return
        if i == len(targets):
            found.append(dict(chosen))
            return
        t = targets[i]
        for fix, label in levels[i]:
            calls += 1
            nxt = Ideal(ring, list(current.zbasis) + [fix], current.backend)
            if not nxt.is_unit:
                chosen[t] = label
                search(i + 1, nxt, chosen)
                del chosen[t]
                if len(found) >= limit:
                    return

    if ideal.is_unit:
        return found
    if ideal.dimension == 0 and set(targets) == set(ring.names):
        return _finite_maps(ideal, targets, sources, preferred, value, text, limit, budget)
    levels = [level(t) for t in targets]
    if ideal.modular:
        return _maps_mod_p(ideal, targets, levels, limit, budget)
    search(0, ideal, {})
    return found


def _maps_mod_p(ideal: Ideal, targets, levels, limit, budget):
    """The general search modulo the first prime, as one Singular script.

    The same maps in the same order within the same ``budget`` of tests as the search over
    partial maps, whose thousands of tests each cost a round trip and a basis from scratch.
    The search only filters candidates: every complete map it returns is proved exactly
    (:func:`prove_map`) before it counts, so one prime (no second prime, no solution count)
    suffices here; an unlucky prime could only hide a map, with the usual small probability.
    """
    chosen, _ = consistent_choices_mod_p(ideal.zgenerators, ideal.ring, ideal.backend.primes[0],
                                         [[fix for fix, _ in level] for level in levels],
                                         limit=limit, budget=budget)
    return [{t: levels[i][k][1] for i, (t, k) in enumerate(zip(targets, ks))} for ks in chosen]


def _finite_maps(ideal: Ideal, targets, sources, preferred, value, text, limit, budget):
    """Signed maps on a finite solution set, as points where the basis vanishes.

    A complete assignment is a point, and it is a solution exactly when every basis
    polynomial vanishes there; each basis polynomial is checked as soon as its variables
    are assigned, and the targets are visited so that small-support polynomials (in a
    zero-dimensional basis usually univariate or two-variable) prune early.  Only when
    that search overruns ``budget`` are the candidates first filtered by the roots of each
    target's value polynomial (multiplication matrices: exact but slower).  Maps come back
    in the order of the general search.
    """
    ring = ideal.ring
    # the candidate values without a preferred source, deduplicated once
    shared, seen = [], set()
    for sign, src in _candidates(None, sources, None):
        v = value(sign, src)
        key = (int(v.p), int(v.q))  # hashing an fmpq goes through Fraction, slowly
        if key not in seen:
            seen.add(key)
            shared.append((v, text(sign, src)))
    options = []
    for t in targets:
        pref = preferred.get(t)
        if pref is None:
            options.append(shared)
            continue
        mine = [(value(1, pref), text(1, pref))]
        if value(-1, pref) != mine[0][0]:
            mine.append((value(-1, pref), text(-1, pref)))
        taken = [v for v, _ in mine]  # a list: hashing fmpq goes through Fraction, slowly
        options.append(mine + [o for o in shared if o[0] not in taken])
    basis = ideal.basis
    supports = [frozenset(i for i, e in enumerate(g.degrees()) if e) for g in basis]
    order: list[int] = []
    for sup in sorted(supports, key=len):
        order += [ring.index.get(t) for t in targets
                  if ring.index[t] in sup and ring.index[t] not in order]
    order += [ring.index[t] for t in targets if ring.index[t] not in order]
    position = {ring.index[t]: k for k, t in enumerate(targets)}
    found = _point_search(basis, supports, ring.nvars, order,
                          [options[position[i]] for i in order], budget)
    if found is None:
        filtered = []
        for t, mine in zip(targets, options):
            roots = ideal.value_polynomial(ring.gen(t))
            filtered.append([o for o in mine if roots(o[0]) == 0])
        order = [ring.index[t] for t in targets]
        found = _point_search(basis, supports, ring.nvars, order, filtered, None) or []
    # rank = candidate positions in target order: the general search's order
    ranked = []
    for point in found:
        labels = {}
        rank = []
        for t, mine in zip(targets, options):
            k = next(j for j, o in enumerate(mine) if o[0] == point[ring.index[t]])
            rank.append(k)
            labels[t] = mine[k][1]
        ranked.append((rank, labels))
    ranked.sort(key=lambda r: r[0])
    return [labels for _, labels in ranked[:limit]]


def _point_search(basis, supports, nvars, order, choices, budget):
    """All points with coordinates from ``choices`` (per variable in ``order``) where the
    basis vanishes; None when more than ``budget`` candidates were tried."""
    depth = {i: d for d, i in enumerate(order)}
    due: list[list] = [[] for _ in order]
    for g, sup in zip(basis, supports):
        due[max((depth[i] for i in sup), default=0)].append(g)
    # a due polynomial linear in the new variable forces its value: one look-up, not a scan
    forced = []
    for d, var in enumerate(order):
        lin = next((g for g in due[d] if g.degrees()[var] == 1), None)
        forced.append(None if lin is None else (lin, lin.derivative(var)))
    point = [flint.fmpq(0)] * nvars
    found: list[list] = []
    calls = 0
    zero = flint.fmpq(0)

    def search(d) -> bool:
        nonlocal calls
        if d == len(order):
            found.append(list(point))
            return True
        here = choices[d]
        if forced[d] is not None:
            lin, slope = forced[d]
            point[order[d]] = zero
            a = slope(*point)
            if a != 0:
                forced_value = -lin(*point) / a
                here = [o for o in here if o[0] == forced_value]
        for v, _ in here:
            calls += 1
            if budget is not None and calls > budget:
                return False
            point[order[d]] = v
            if all(g(*point) == 0 for g in due[d]) and not search(d + 1):
                return False
        point[order[d]] = zero
        return True

    return found if search(0) else None


def _fmpq(v):
    from fractions import Fraction

    f = Fraction(v)
    return flint.fmpq(f.numerator, f.denominator)


def prove_map(source_ring: Ring, source_eqs: Sequence, hypotheses: Sequence,
              target_ring: Ring, target_eqs: Sequence, target_constraints: Sequence,
              mapping: Mapping[str, str], backend="flint") -> tuple[bool, list[str]]:
    """Prove ``F_target(mapping(p), s) == F_source(p, s)`` and ``H_target(mapping(p)) == 0``.

    Both sides are reduced modulo ``hypotheses`` (the source constraints and the trig
    relations) in ``source_ring``; returns (proved, reasons for failure).
    """
    hyp, pull = _pullback(source_ring, hypotheses, target_ring, mapping, backend)
    reasons = []

    def vanishes(poly):
        return poly.is_zero() or hyp.contains_z(to_fmpz_primitive(poly, source_ring))

    for i, (fs, ft) in enumerate(zip(source_eqs, target_eqs)):
        if not vanishes(pull(ft) - fs):
            reasons.append(f"equation {i + 1} differs")
    for j, h in enumerate(target_constraints):
        if not vanishes(pull(h)):
            reasons.append(f"constraint {j + 1} of the target is not implied")
    return not reasons, reasons


def _pullback(source_ring: Ring, hypotheses, target_ring: Ring, mapping, backend):
    """The hypothesis ideal (constraints and trig relations) and ``poly -> poly(mapping(p))``."""
    substitution = {t: _affine_poly(source_ring, parse_affine(expr)) for t, expr in mapping.items()}
    trig = [source_ring.gen(source_ring.names[c]) ** 2 + source_ring.gen(source_ring.names[s]) ** 2
            - source_ring.one() for c, s in source_ring.trig]
    hyp = Ideal(source_ring, list(hypotheses) + trig, backend)
    # compose (in C): target parameters -> substitution, sensors -> same-named source variables
    images = [substitution[n] if n in substitution else source_ring.gen(n)
              for n in target_ring.names]

    def pull(poly):
        return poly.compose(*images, ctx=source_ring.ctx)

    return hyp, pull


def parse_affine(text: str) -> dict[str, Fraction]:
    """``"3/5*p1 - 4/5*p2 + 3"`` (or a signed name, ``0``, ``-1``) as ``{name or "1": coeff}``.

    Only the texts :func:`affine_text` writes are read (maps are the engine's own output).

    >>> parse_affine("-p3")
    {'p3': Fraction(-1, 1)}
    >>> parse_affine("3/5*p1 - 4/5*p2 + 3") == {"p1": Fraction(3, 5), "p2": Fraction(-4, 5), "1": 3}
    True
    """
    out: dict[str, Fraction] = {}
    text = text.replace(" ", "")
    if not text:
        raise ValueError("empty map")
    terms, start = [], 0
    for i, ch in enumerate(text):
        if ch in "+-" and i > start:
            terms.append(text[start:i])
            start = i
    terms.append(text[start:])
    for term in terms:
        sign = Fraction(-1) if term.startswith("-") else Fraction(1)
        term = term.lstrip("+-")
        if "*" in term:
            coeff, name = term.split("*", 1)
            value = sign * Fraction(coeff)
        elif term and (term[0].isdigit()):
            name, value = "1", sign * Fraction(term)
        else:
            name, value = term, sign
        if value:
            out[name] = out.get(name, Fraction(0)) + value
    return {k: v for k, v in out.items() if v}


def affine_text(coeffs: Mapping[str, object]) -> str:
    """The text of an affine map, in the form :func:`parse_affine` reads.

    >>> affine_text({"p1": Fraction(3, 5), "p2": Fraction(-4, 5), "1": 3})
    '3/5*p1 - 4/5*p2 + 3'
    >>> affine_text({"p3": -1}), affine_text({})
    ('-p3', '0')
    """
    parts = []
    for name, value in coeffs.items():
        if name == "1":
            continue
        v = Fraction(value)
        if v == 0:
            continue
        mag = abs(v)
        body = name if mag == 1 else f"{mag}*{name}"
        parts.append(("-" if v < 0 else "+", body))
    const = Fraction(coeffs.get("1", 0))
    if const:
        parts.append(("-" if const < 0 else "+", str(abs(const))))
    if not parts:
        return "0"
    first_sign, first = parts[0]
    text = ("-" if first_sign == "-" else "") + first
    for sign, body in parts[1:]:
        text += f" {sign} {body}"
    return text


def _affine_poly(ring: Ring, coeffs: Mapping[str, Fraction]):
    out = ring.zero()
    for name, value in coeffs.items():
        v = flint.fmpq(Fraction(value).numerator, Fraction(value).denominator)
        out = out + (ring.constant(v) if name == "1" else ring.gen(name) * v)
    return out


def prove_fit(source_ring: Ring, source_eqs: Sequence, hypotheses: Sequence,
              target_ring: Ring, target_eqs: Sequence, target_constraints: Sequence,
              mapping: Mapping[str, str], backend="flint") -> tuple[bool, str]:
    """Prove that the zero set of ``F_source(p, .)`` lies in that of ``F_target(mapping(p), .)``.

    The proof is a constant matrix ``L`` with ``F_target(mapping(p), s) = L F_source(p, s)``
    modulo the source constraints and the trig relations (then every sensor path of the
    source, on any branch, satisfies the target's equations), and ``H_target(mapping(p))``
    vanishing there.  Returns (proved, the proof or the reason it failed).
    """
    hyp, pull = _pullback(source_ring, hypotheses, target_ring, mapping, backend)
    normal = [hyp.normal_form(f) for f in source_eqs]
    for j, h in enumerate(target_constraints):
        if not hyp.normal_form(pull(h)).is_zero():
            return False, f"constraint {j + 1} of the target is not implied"
    rows = []
    for i, ft in enumerate(target_eqs):
        goal = hyp.normal_form(pull(ft))
        coeffs = _combination(normal, goal)
        if coeffs is None:
            return False, f"equation {i + 1} of the target is not a constant combination of the source's"
        rows.append(coeffs)
    text = "; ".join(
        f"F{i + 1}' = " + (" + ".join(f"({c})*F{k + 1}" for k, c in enumerate(row) if c) or "0")
        for i, row in enumerate(rows))
    return True, (f"{text} modulo the source constraints and cos^2 + sin^2 = 1 (F: source, "
                  "F': target at the mapped parameters)")


def _combination(basis: Sequence, goal) -> list[Fraction] | None:
    """Rational ``c`` with ``goal = sum c_k basis_k`` (exactly), or None."""
    if goal.is_zero():
        return [Fraction(0)] * len(basis)
    monoms: dict[tuple, int] = {}
    for poly in list(basis) + [goal]:
        for m in poly.monoms():
            monoms.setdefault(m, len(monoms))
    n, k = len(monoms), len(basis)
    entries = [[flint.fmpq(0)] * (k + 1) for _ in range(n)]
    for col, poly in enumerate(list(basis) + [goal]):
        for m, c in poly.terms():
            entries[monoms[m]][col] = c
    mat = flint.fmpq_mat(n, k + 1, [e for row in entries for e in row])
    reduced, rank = mat.rref()
    solution = [Fraction(0)] * k
    for r in range(rank):
        pivot = next(c for c in range(k + 1) if reduced[r, c] != 0)
        if pivot == k:
            return None  # the goal is not in the span
        v = reduced[r, k]
        solution[pivot] = Fraction(int(v.p), int(v.q))
    return solution


def rational_points(ideal: Ideal, limit: int = 16) -> list[dict[str, flint.fmpq]] | None:
    """The rational solutions of a zero-dimensional ideal (None when there are too many)."""
    if ideal.is_unit:
        return []
    if ideal.dimension != 0 or ideal.multiplicity > 64:
        return None
    ring = ideal.ring
    choices = []
    for name in ring.names:
        roots = []
        for factor, _ in ideal.value_polynomial(ring.gen(name)).factor()[1]:
            if factor.degree() == 1:
                a, b = factor.coeffs()[1], factor.coeffs()[0]
                roots.append((-b / a, ""))
        if not roots:
            return []
        choices.append(roots)
    basis = ideal.basis
    supports = [frozenset(i for i, e in enumerate(g.degrees()) if e) for g in basis]
    found = _point_search(basis, supports, ring.nvars, list(range(ring.nvars)), choices, 20000)
    if found is None or len(found) > limit:
        return None
    return [dict(zip(ring.names, point)) for point in found]


def find_affine_maps(samples: Sequence[tuple[Mapping, Sequence[Mapping]]],
                     sources: Sequence[str], targets: Sequence[str],
                     limit: int = 4) -> list[dict[str, str]]:
    """Affine maps ``target = A source + b`` through one solution at every sample.

    ``samples`` are ``(source values, rational solutions of the targets)`` at independent
    generic points; a map must pass through one solution of each.  Returns the maps (as
    texts) determined by the samples; each still needs its proof.
    """
    ncols = len(sources) + 1
    found: list[dict[str, str]] = []

    def rows_of(chosen):
        return [[flint.fmpq(*_pair(vals[s])) for s in sources] + [flint.fmpq(1)]
                for vals, _ in chosen]

    def consistent(chosen, picks) -> dict | None:
        a = rows_of(chosen)
        n = len(a)
        out = {}
        for t in targets:
            rhs = [flint.fmpq(*_pair(p[t])) for p in picks]
            mat = flint.fmpq_mat(n, ncols + 1, [c for row, r in zip(a, rhs) for c in row + [r]])
            reduced, rank = mat.rref()
            coeffs = {}
            for r in range(rank):
                pivot = next(c for c in range(ncols + 1) if reduced[r, c] != 0)
                if pivot == ncols:
                    return None
                coeffs[pivot] = reduced[r, ncols]
            out[t] = coeffs
        return out

    def search(i, picks):
        if len(found) >= limit:
            return
        if i == len(samples):
            solved = consistent(samples, picks)
            if solved is None:
                return
            mapping = {}
            for t in targets:
                coeffs = {("1" if c == len(sources) else sources[c]):
                          Fraction(int(v.p), int(v.q)) for c, v in solved[t].items()}
                mapping[t] = affine_text(coeffs)
            if mapping not in found:
                found.append(mapping)
            return
        for point in samples[i][1]:
            if consistent(samples[:i + 1], picks + [point]) is not None:
                search(i + 1, picks + [point])

    search(0, [])
    return found


def affine_maps_through(ideal: Ideal, source_values: Mapping, sources: Sequence[str],
                        targets: Sequence[str], sample, extra: int = 2) -> list[dict[str, str]]:
    """Affine maps through the rational solutions of ``ideal`` and of further generic points.

    ``sample(k)`` gives ``(source values, ideal)`` at the k-th further random point, ``None``
    when there is no point there (it is skipped); an ideal of ``None`` or without rational
    solutions ends the search (no affine map fits).  ``len(sources) + 1 + extra`` points in
    all determine the map with ``extra`` to spare.
    """
    if ideal.dimension != 0:
        return []
    points = rational_points(ideal)
    if not points:
        return []
    samples = [(source_values, points)]
    for k in range(1, len(sources) + 1 + extra):
        got = sample(k)
        if got is None:
            continue
        values, other = got
        found = rational_points(other) if other is not None else None
        if not found:
            return []
        samples.append((values, found))
    return find_affine_maps(samples, list(sources), list(targets))


def _pair(v):
    f = Fraction(int(v.p), int(v.q)) if isinstance(v, flint.fmpq) else Fraction(v)
    return f.numerator, f.denominator
