"""Signed-permutation maps between parameter sets, found at generic points and proved exactly.

A symmetry of a model (``F(sigma(p), s) == F(p, s)``) or a witness of
indistinguishability (``F_B(phi(p), s) == F_A(p, s)``) is searched among maps
sending each target parameter to ``+-`` a source parameter, ``0`` or ``+-1``:
candidates are tested for consistency with the coefficient ideal at a random
point, then the complete map is *proved* by reducing the difference of the
models modulo the constraints and ``c**2 + s**2 - 1``.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import flint

from .ideal import Ideal
from .polys import Ring, to_fmpz_primitive

__all__ = ["find_signed_maps", "prove_map"]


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
    complete maps, as text (``"-p3"``).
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

    def search(i, current: Ideal, chosen: dict):
        nonlocal calls
        if len(found) >= limit or calls > budget:
            return
        if i == len(targets):
            found.append(dict(chosen))
            return
        t = targets[i]
        tried = set()
        for sign, src in _candidates(t, sources, preferred.get(t)):
            v = value(sign, src)
            key = (int(v.p), int(v.q))
            if key in tried:
                continue
            tried.add(key)
            calls += 1
            nxt = Ideal(ring, list(current.zbasis) + [fixes(t, v)], current.backend)
            if not nxt.is_unit:
                chosen[t] = text(sign, src)
                search(i + 1, nxt, chosen)
                del chosen[t]
                if len(found) >= limit:
                    return

    if ideal.is_unit:
        return found
    if ideal.dimension == 0 and set(targets) == set(ring.names):
        return _finite_maps(ideal, targets, sources, preferred, value, text, limit, budget)
    search(0, ideal, {})
    return found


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
    substitution = {}
    for t, expr in mapping.items():
        sign = -1 if expr.startswith("-") else 1
        name = expr.lstrip("-")
        if name == "0":
            substitution[t] = source_ring.zero()
        elif name == "1":
            substitution[t] = source_ring.constant(sign)
        else:
            substitution[t] = source_ring.gen(name) * sign
    trig = [source_ring.gen(source_ring.names[c]) ** 2 + source_ring.gen(source_ring.names[s]) ** 2
            - source_ring.one() for c, s in source_ring.trig]
    hyp = Ideal(source_ring, list(hypotheses) + trig, backend)
    reasons = []

    # compose (in C): target parameters -> substitution, sensors -> same-named source variables
    images = [substitution[n] if n in substitution else source_ring.gen(n)
              for n in target_ring.names]

    def pull(poly):
        return poly.compose(*images, ctx=source_ring.ctx)

    def vanishes(poly):
        return poly.is_zero() or hyp.contains_z(to_fmpz_primitive(poly, source_ring))

    for i, (fs, ft) in enumerate(zip(source_eqs, target_eqs)):
        if not vanishes(pull(ft) - fs):
            reasons.append(f"equation {i + 1} differs")
    for j, h in enumerate(target_constraints):
        if not vanishes(pull(h)):
            reasons.append(f"constraint {j + 1} of the target is not implied")
    return not reasons, reasons
