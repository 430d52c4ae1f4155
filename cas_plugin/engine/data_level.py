"""Data-level verdicts (paper Definitions 1-2): what sensor paths on the contact manifold tell.

The coefficient test (Definitions 3-4) compares Taylor coefficients of ``F`` as a
function of all sensors.  A sensor path, however, stays on the branch ``V`` through
``s0`` of the contact manifold ``F(p_hat, s) = 0``: parameters ``p`` explain the data
of every such path exactly when each equation ``F_e(p, .)`` vanishes on ``V``.  With
``F_e(p, s) = sum_j c_ej(p) m_j(s)`` over sensor monomials ``m_j`` this is linear in
``c_e(p)``: ``c_e(p)`` must be orthogonal to the observable space ``W`` of
:mod:`cas_plugin.engine.manifold`.  For a reduced basis ``w_1 .. w_r`` of ``W`` the
data-level system is

    d_k.e(p) = sum_j w_kj c_ej(p) = 0   (k = 1..r, every equation e),   H(p) = 0,

polynomial in ``p``, decided by the same Gröbner machinery as the coefficient test
(dimension, solution counts, per-parameter and per-quantity verdicts, nu, a minimal
certificate).  It depends on the zero set only: ``2 F``, ``-F`` or another splitting
of the equations give the same ``W`` and the same solutions; a multiple contact is
observed on the common manifold of all its equations.

Distinguishability (Definition 1) asks the same of the other model: direction
``a_to_b`` takes generic paths of A (``p_hat``, the branch through ``s0``) and looks for
``q`` with every ``F_B,e(q, .)`` vanishing on A's branch.  No solution in both
directions: distinguishable.  A solution at the generic point (confirmed at a second
one) means the data of one model are explained by the other: indistinguishable; a map
``q = phi(p)`` is then searched (signed permutations, then affine maps through the
solutions at several points) and proved for every ``p``.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from typing import Sequence

import flint

from cas_plugin.algebra.ideal import Ideal, radical_contains
from cas_plugin.algebra.polys import Ring, evaluate, poly_text, to_fmpz_primitive, value_at
from cas_plugin.algebra.sampling import SAMPLE_SET_SIZE, Sampler
from cas_plugin.engine.identifiability import (_minimal_subset, _parameter_verdicts, _shortest_prefix,
                                               _value_verdict)
from cas_plugin.engine.manifold import NotSmoothError, observe
from cas_plugin.engine.results import (DataDirection, DataDistinguishability, DataIdentifiability,
                                       DirectionVerdict, Distinguishability, Identifiability)
from cas_plugin.engine.witness import affine_maps_through, affine_text, find_signed_maps, prove_fit
from cas_plugin.errors import ComputationError

__all__ = ["data_distinguishability", "data_identifiability", "observation_system"]

METHOD = ("observable space of the branch of the contact manifold through s0: exact power "
          "series of the sensor monomials along random lines of its chart (implicit function "
          "theorem, Newton's method on series); parameters fit when every equation is "
          "orthogonal to it")
METHOD_IDEAL = ("observable space from normal forms modulo the contact ideal at p_hat "
                "(no smooth rational point of the manifold was found; its zero set was checked "
                "to be irreducible over Q, so it is the branch); parameters fit when every "
                "equation is orthogonal to it; no non-degeneracy condition (a point is needed)")
METHOD_REAL = ("observable space of the branch through a real point s0 (no smooth rational "
               "point exists and the zero set splits over Q, so the branch is one of its "
               "components): power series along random lines in 1000-bit arithmetic, the "
               "rational reduced basis recovered exactly and checked on a further line; no "
               "non-degeneracy condition (s0 is irrational)")
AFFINE_SAMPLES_EXTRA = 2  # points beyond the number of source parameters + 1


class _Observation:
    """One model observed at one generic point: its branch (or contact ideal) at ``p_hat``."""

    def __init__(self, ring: Ring, equations, constraints, params, sensors, angles, seed):
        self.ring, self.params = ring, list(params)
        self.p_hat, s0, self.branch = observe(ring, equations, constraints, params, sensors,
                                              angles, seed)
        self.s0 = s0 or {}
        self.sensor_ring = self.branch.ring
        self.chart_rank = (len(self.branch.chart.equations) if s0 is not None else 0)

    @property
    def method(self) -> str:
        from cas_plugin.engine.manifold import RealBranch

        if isinstance(self.branch, RealBranch):
            return METHOD_REAL
        return METHOD if self.s0 else METHOD_IDEAL


def _split(ring: Ring, equations, n_params: int):
    """Sensor monomials (graded) and, per equation, ``{sensor monomial: {param monomial: c}}``."""
    parts, monoms = [], set()
    for f in equations:
        by = {}
        for mon, c in f.terms():
            by.setdefault(mon[n_params:], {})[mon[:n_params]] = c
        parts.append(by)
        monoms |= set(by)
    ordered = sorted(monoms, key=lambda m: (sum(m), tuple(-e for e in m)))
    return ordered, parts


def observation_system(ring: Ring, equations, params: Sequence[str], target: Ring,
                       values: dict, space_of):
    """The data-level equations ``sum_j w_kj c_ej(p)`` in ``target``.

    ``ring`` has the parameters first (as :func:`cas_plugin.engine.taylor.model_ring` builds it);
    parameters not in ``target`` take their ``values``; ``space_of(monomials)`` returns the
    observable space over those sensor monomials.  Returns the polynomials, their labels, the
    monomials and the space.
    """
    n = len(params)
    monoms, parts = _split(ring, equations, n)
    space = space_of(monoms)
    P = Ring.get(params)
    coeff_polys = []
    for by in parts:
        row = []
        for m in monoms:
            terms = by.get(m, {})
            poly = P.ctx.from_dict(terms) if terms else P.zero()
            row.append(evaluate(poly, P, values, target))
        coeff_polys.append(row)
    polys, labels, pivots = [], [], []
    neq = len(equations)
    for k, w in enumerate(space.basis):
        pivot = next(j for j, v in enumerate(w) if v != 0)
        for e, row in enumerate(coeff_polys):
            total = target.zero()
            for wj, c in zip(w, row):
                if wj != 0 and not c.is_zero():
                    total = total + c * wj
            if total.is_zero():
                continue
            polys.append(total)
            labels.append(f"d{k + 1}" + (f".{e + 1}" if neq > 1 else ""))
            pivots.append(monoms[pivot])
    return polys, labels, pivots, monoms, space


NONDEG = "_t"  # Rabinowitsch variable: t * det = 1 keeps the fitted contact non-degenerate


def nondegeneracy(ring: Ring, equations, params: Sequence[str], sensors, angles, target: Ring,
                  values: dict, rank: int, rng: Sampler):
    """``t * det(A J(p, s0) B) - 1`` with random ``A``, ``B``: the fitted contact keeps rank.

    ``J`` is the Jacobian of the equations by the sensor coordinates at ``s0``; by
    Cauchy-Binet ``det(A J B)`` is a random combination of its ``rank``-minors, so the
    condition removes exactly (with high probability) the parameters whose contact
    manifold at ``s0`` has lost rank, e.g. two edges of a corner made to coincide.  Those
    parameters describe another contact (fewer independent constraints), the issue's
    "non-vanishing condition" of the implicit-function formulation.
    """
    if rank == 0:
        # no point to hold the rank at: t is fixed to 1, so that it adds no dimension
        return target.zctx.gen(target.index[NONDEG]) - 1
    ops = [ring.derivative_operator(x, x in angles) for x in sensors]
    J = [[evaluate(op(f), ring, values, target) for op in ops] for f in equations]
    A = [[_fq(rng.rational()) for _ in equations] for _ in range(rank)]
    B = [[_fq(rng.rational()) for _ in range(rank)] for _ in sensors]
    AJ = [[sum((A[i][e] * J[e][k] for e in range(len(equations))), target.zero())
           for k in range(len(sensors))] for i in range(rank)]
    M = [[sum((AJ[i][k] * B[k][j] for k in range(len(sensors))), target.zero())
          for j in range(rank)] for i in range(rank)]
    det = _determinant([[_to_z(x, target) for x in row]
                        for row in M], target)
    if det.is_zero():
        return target.zctx.gen(target.index[NONDEG]) - 1
    return target.zctx.gen(target.index[NONDEG]) * det - 1


def _to_z(poly, ring):
    """``poly`` times the common denominator, as an integer polynomial (not primitive)."""
    import math
    if poly.is_zero():
        return ring.zctx.from_dict({})
    den = math.lcm(*(c.q for c in poly.coeffs()))
    return ring.zctx.from_dict({m: int((c * den).p) for m, c in poly.terms()})


def _determinant(M, ring):
    """Bareiss fraction-free determinant of a square matrix of integer polynomials."""
    n = len(M)
    a = [list(r) for r in M]
    prev = ring.zctx.from_dict({(0,) * ring.nvars: 1})
    sign = 1
    for k in range(n - 1):
        if a[k][k].is_zero():
            swap = next((r for r in range(k + 1, n) if not a[r][k].is_zero()), None)
            if swap is None:
                return ring.zctx.from_dict({})
            a[k], a[swap] = a[swap], a[k]
            sign = -sign
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                a[i][j] = (a[i][j] * a[k][k] - a[i][k] * a[k][j]) // prev
        prev = a[k][k]
    return a[n - 1][n - 1] * sign


def _fq(v):
    f = Fraction(v)
    return flint.fmpq(f.numerator, f.denominator)


def _monomial_text(ring: Ring, exps) -> str:
    names = [f"{n}^{e}" if e > 1 else n for n, e in zip(ring.names, exps) if e]
    return "*".join(names) or "1"


def _fmt(v) -> str:
    f = Fraction(int(v.p), int(v.q)) if isinstance(v, flint.fmpq) else Fraction(v)
    return str(f)


def _free_directions(polys, U: Ring, p_hat) -> list[dict[str, str]]:
    """Basis of the tangent space of the solution set at ``p_hat`` (kernel of the Jacobian)."""
    if not U.nvars:
        return []
    point = {n: p_hat.get(n, 1) for n in U.names}
    rows = [[value_at(p.derivative(i), U, point) for i in range(U.nvars)] for p in polys]
    rows = [r for r in rows if any(v != 0 for v in r)]
    n = U.nvars
    if not rows:
        kernel = [[flint.fmpq(int(i == j)) for i in range(n)] for j in range(n)]
    else:
        mat, rank = flint.fmpq_mat(len(rows), n, [c for r in rows for c in r]).rref()
        pivots = [next(c for c in range(n) if mat[r, c] != 0) for r in range(rank)]
        free = [c for c in range(n) if c not in pivots]
        kernel = []
        for f in free:
            vec = [flint.fmpq(0)] * n
            vec[f] = flint.fmpq(1)
            for r, pc in enumerate(pivots):
                vec[pc] = -mat[r, f]
            kernel.append(vec)
    out = []
    for vec in kernel:
        vec = [v if U.names[i] != NONDEG else flint.fmpq(0) for i, v in enumerate(vec)]
        if all(v == 0 for v in vec):
            continue
        lead = next(v for v in vec if v != 0)
        out.append({U.names[i]: _fmt(v / lead) for i, v in enumerate(vec) if v != 0})
    return out


def _quantities(ideal: Ideal, R: Ring, U: Ring, quantities, p_hat, known, seed):
    """Per-quantity verdicts; a quantity of several components also gets its direction."""
    out = {}
    sampler = Sampler(seed + 104729)
    for name, comps in quantities:
        polys = [evaluate(c, R, known, U) for c in comps]
        truths = [value_at(c, R, p_hat) for c in comps]
        form, true_form = U.zero(), flint.fmpq(0)
        for poly, t in zip(polys, truths):
            w = sampler.rational()
            w = flint.fmpq(w.numerator, w.denominator)
            form, true_form = form + poly * w, true_form + t * w
        verdict, count = _value_verdict(ideal, U, form, U.constant(true_form), seed)
        if ideal.dimension != 0 and verdict is Identifiability.GLOBALLY:
            if not all(radical_contains(ideal, p - U.constant(t)) for p, t in zip(polys, truths)):
                verdict, count = Identifiability.LOCALLY, None
        info = {"verdict": verdict.value, "values": count, "components": [str(c) for c in comps]}
        if len(polys) > 1 and any(t != 0 for t in truths):
            # the direction (up to scale and sign): every 2x2 minor with the true value vanishes
            minors = [polys[i] * truths[j] - polys[j] * truths[i]
                      for i in range(len(polys)) for j in range(i + 1, len(polys))]
            fixed = all(m.is_zero() or radical_contains(ideal, m) for m in minors)
            info["direction"] = "identifiable" if fixed else "not identifiable"
        out[name] = info
    return out


def _probability(seed) -> str:
    return (f"Random points (seed {seed}, confirmed at seed {seed + 1}) with coordinates from "
            f"about {SAMPLE_SET_SIZE} rationals, and random line directions through s0. A wrong "
            "answer needs the point or a direction on a proper algebraic subset (where the "
            "branch is singular, the span of the jets along a line stops growing early, or a "
            "line misses a function that is non-zero on the branch); by Schwartz-Zippel each "
            f"has probability at most D/{SAMPLE_SET_SIZE} for a subset of degree D.")


# -- identifiability -------------------------------------------------------------------------

def data_identifiability(prep, coefficient=None, *, seed: int = 0, backend: str = "flint",
                         second_point: bool = True, evidence: bool = True) -> DataIdentifiability:
    """Identifiability from sensor paths on the branch through ``s0`` (Definition 2).

    ``prep`` is the coefficient test's prepared model (ring, equations, constraints and
    quantities); ``coefficient`` its result, compared with this one in ``agrees`` and
    ``reasons``.  Use :func:`cas_plugin.identify`, which attaches this result as ``.data``.
    """
    model = prep.model
    try:
        main = _identify_at(prep, seed, backend, light=not evidence)
    except NotSmoothError as exc:
        return _inconclusive_identifiability(model, str(exc), seed, backend)
    second = {}
    notes = list(main.pop("notes"))
    if second_point:
        try:
            other = _identify_at(prep, seed + 1, backend, light=True)
            agrees = (other["verdict"] == main["verdict"] and other["solutions"] == main["solutions"]
                      and other["dimension"] == main["dimension"])
            second = {"seed": seed + 1, "verdict": other["verdict"].value,
                      "solutions": other["solutions"], "dimension": other["dimension"],
                      "agrees": agrees}
        except NotSmoothError as exc:
            agrees = False
            second = {"seed": seed + 1, "agrees": False, "reason": str(exc)}
        if not agrees:
            notes.append(f"DISAGREEMENT: the point of seed {seed + 1} gives "
                         f"{second.get('verdict', 'no answer')}; one of the points is degenerate")
    result = DataIdentifiability(
        verdict=main["verdict"], solutions=main["solutions"], real_solutions=main["real"],
        dimension=main["dimension"], manifold_dimension=main["manifold_dimension"],
        observed=main["observed"], parameters=main.get("parameters", {}),
        parameter_values=main.get("parameter_values", {}), quantities=main.get("quantities", {}),
        free_parameters=main.get("free_parameters", []),
        free_directions=main.get("free_directions", []), family=main.get("family", []),
        symmetries=main.get("symmetries", []), nu=main.get("nu"),
        nu_prefix=main.get("prefix", []), certificate=main.get("certificate", []),
        certificate_minimum=main.get("certificate_minimum", False), order=main["order"],
        equations=main.get("equations", []), method=main["point"].get("method", METHOD),
        point=main["point"], seed=seed,
        backend=backend, probability=_probability(seed), second_point=second, agrees=None,
        reasons=[], notes=notes)
    if coefficient is not None:
        result = compare_identifiability(result, coefficient, model)
    return result


def _inconclusive_identifiability(model, why, seed, backend) -> DataIdentifiability:
    return DataIdentifiability(
        verdict=Identifiability.INCONCLUSIVE, solutions=None, real_solutions=None,
        dimension=None, manifold_dimension=None, observed=None, parameters={},
        parameter_values={}, quantities={}, free_parameters=[], free_directions=[], family=[],
        symmetries=[], nu=None, nu_prefix=[], certificate=[], certificate_minimum=False,
        order=None, equations=[], method=METHOD, point={}, seed=seed, backend=backend,
        probability=_probability(seed), second_point={}, agrees=False,
        reasons=[f"the data-level test could not be run: {why}"], notes=[why])


def _identify_at(prep, seed, backend, light):
    model, R = prep.model, prep.ring
    U = Ring.get((NONDEG,) + tuple(model.unknowns))
    obs = _Observation(R, prep.equations, prep.constraints, model.parameters, model.sensors,
                       model.angles, seed)
    p_hat = obs.p_hat
    known = {k: p_hat[k] for k in model.known}
    polys, labels, pivots, monoms, space = observation_system(
        R, prep.equations, model.parameters, U, known, obs.branch.observable_space)
    truth = {n: p_hat[n] for n in model.unknowns}
    P = Ring.get(model.unknowns)
    for poly, label in zip(polys, labels):
        if value_at(evaluate(poly, U, {}, P), P, truth) != 0:
            raise ComputationError(f"data-level equation {label} does not vanish at p_hat: "
                                   "inconsistent observable space")
    hs = [evaluate(h, R, known, U) for h in prep.constraints]
    hs = [to_fmpz_primitive(h, U) for h in hs if not h.is_zero()]
    h_labels = [f"H{j + 1}" for j in range(len(hs))]
    values = {**known, **obs.s0}
    nondeg = nondegeneracy(R, prep.equations, model.parameters, model.sensors, model.angles, U,
                           values, obs.chart_rank, Sampler(seed + 3571))
    if nondeg is not None:
        hs.append(nondeg)
        h_labels.append("N")
        det_value = value_at(U.ctx.from_dict(dict(zip(nondeg.monoms(), nondeg.coeffs()))) + 1,
                             U, {**truth, NONDEG: 1})
        truth[NONDEG] = 1 / det_value
    eqs = [to_fmpz_primitive(p, U) for p in polys]
    full = Ideal(U, eqs + hs, backend)
    dim = full.dimension
    solutions = real = None
    if dim == 0:
        solutions = full.count_solutions(seed)
        real = full.count_real_solutions(seed)
        verdict = Identifiability.GLOBALLY if solutions == 1 else Identifiability.LOCALLY
    else:
        verdict = Identifiability.UNIDENTIFIABLE
    out = {"verdict": verdict, "solutions": solutions, "real": real, "dimension": dim,
           "manifold_dimension": obs.branch.dimension, "observed": space.rank,
           "order": space.order, "notes": [],
           "point": {"p_hat": {k: _fmt(v) for k, v in p_hat.items()},
                     "s0": {k: _fmt(v) for k, v in obs.s0.items()},
                     "lines": space.lines, "method": obs.method,
                     "chart": None if not obs.s0 else {
                         "free": [model.sensors[k] for k in obs.branch.chart.independent],
                         "solved": [model.sensors[k] for k in obs.branch.chart.dependent]}}}
    if light:
        return out
    n_prefix = _shortest_prefix(U, eqs, hs, full, backend, seed)
    prefix = labels[:n_prefix] + h_labels
    cert, minimum = _minimal_subset(U, eqs[:n_prefix] + hs, labels[:n_prefix] + h_labels,
                                    lambda J: _same(J, full, seed), backend,
                                    min_size=max(1, U.nvars - dim))
    params, values = _parameter_verdicts(full, U, model.unknowns, p_hat, seed)
    quantities = _quantities(full, R, U, prep.quantities, p_hat, known, seed)
    free = [U.names[i] for i in full.independent_set if U.names[i] != NONDEG] if dim > 0 else []
    symmetries = []
    if dim == 0 and solutions and solutions > 1:
        symmetries = _data_symmetries(prep, full, p_hat, backend)
    rational = [U.ctx.from_dict(dict(zip(h.monoms(), h.coeffs()))) for h in eqs + hs]
    out.update({
        "parameters": params, "parameter_values": values, "quantities": quantities,
        "free_parameters": free,
        "free_directions": _free_directions(rational, U, truth) if dim > 0 else [],
        "family": _family_without(full, U, free) if dim > 0 else [],
        "symmetries": symmetries, "nu": n_prefix + len(hs) - (nondeg is not None),
        "prefix": prefix,
        "certificate": cert, "certificate_minimum": minimum,
        "equations": [{"label": lab, "pivot": _monomial_text(obs.sensor_ring, piv),
                       "expression": poly_text(p)}
                      for lab, piv, p in zip(labels, pivots, polys)],
    })
    return out


def _family_without(full: Ideal, U: Ring, free) -> list[str]:
    """The lex family with the Rabinowitsch variable eliminated (it is ordered first)."""
    order = [NONDEG] + [n for n in U.names if n not in free and n != NONDEG] + list(free)
    lex = flint.fmpz_mpoly_ctx.get(tuple(order), "lex")
    gens = []
    for z in full.zbasis:
        terms = {tuple(m[U.index[n]] for n in order): c for m, c in z.to_dict().items()}
        gens.append(lex.from_dict(terms))
    try:
        basis = flint.fmpz_mpoly_vec(gens, lex).buchberger_naive().autoreduction()
    except Exception:  # pragma: no cover - flint raises only on resource exhaustion
        return []
    out = [poly_text(g) + " = 0" for g in basis if not g.degrees()[0]]
    return sorted(out, key=lambda t: (len(t), t))


def _same(sub: Ideal, full: Ideal, seed) -> bool:
    from cas_plugin.algebra.ideal import same_variety
    return same_variety(sub, full, seed)


def _data_symmetries(prep, full: Ideal, p_hat, backend) -> list[dict]:
    """Signed maps between the data-level solutions, proved to keep the zero set."""
    model, R = prep.model, prep.ring
    values = {p: p_hat[p] for p in model.unknowns}
    maps = find_signed_maps(full, list(model.unknowns), values,
                            preferred={p: p for p in model.unknowns}, limit=16)
    out = []
    for mapping in maps:
        if all(mapping[p] == p for p in model.unknowns):
            continue
        proved, proof = prove_fit(R, prep.equations, prep.constraints, R, prep.equations,
                                  prep.constraints, mapping, backend)
        changed = {k: v for k, v in mapping.items() if v != k}
        out.append({"map": changed, "proved": proved, "proof": proof})
    return out


def compare_identifiability(data: DataIdentifiability, coef, model) -> DataIdentifiability:
    """Set ``agrees`` and say, in a designer's words, why the two tests differ."""
    if data.verdict is Identifiability.INCONCLUSIVE:
        return data
    same = (data.verdict is coef.verdict and data.solutions == coef.solutions
            and data.dimension == coef.dimension)
    reasons = []
    n_eq = len(model.equations)
    unobservable = [q for q, info in data.quantities.items()
                    if info["verdict"] == Identifiability.UNIDENTIFIABLE.value]
    observable = [q for q, info in data.quantities.items()
                  if info["verdict"] != Identifiability.UNIDENTIFIABLE.value]
    directions = [q for q in unobservable if data.quantities[q].get("direction") == "identifiable"]
    if not same:
        if (data.dimension or 0) > (coef.dimension if coef.dimension > 0 else 0):
            if n_eq > 1:
                reasons.append(
                    f"the {n_eq} contacts are never observed apart: a sensor path stays on their "
                    f"common contact manifold ({data.manifold_dimension} free sensor "
                    f"coordinate{'s' if data.manifold_dimension != 1 else ''}), so only what that "
                    f"manifold determines is observable; {data.dimension} parameter "
                    f"direction{'s' if data.dimension != 1 else ''} stay free")
            else:
                reasons.append(
                    "the data fix the contact manifold, not the residual F itself: parameter "
                    f"changes that keep the zero set of F leave {data.dimension} direction"
                    f"{'s' if data.dimension != 1 else ''} free")
        elif data.solutions and coef.solutions and data.solutions > coef.solutions:
            maps = "; ".join(", ".join(f"{k} -> {v}" for k, v in s["map"].items())
                             for s in data.symmetries if s["proved"])
            reasons.append(
                f"F(p, s) and F(p', s) differ as functions but have the same zero set, so no "
                f"sensor path tells the {data.solutions} solutions apart"
                + (f" (e.g. {maps})" if maps else "")
                + "; the coefficient test counts F and -F (or another rescaling) as different")
        else:
            reasons.append(f"the data give {data.verdict.value} where the coefficients give "
                           f"{coef.verdict.value}")
    hidden = [q for q in unobservable if q not in directions]
    parts = []
    if observable:
        parts.append("observable: " + ", ".join(observable))
    if directions:
        parts.append("observable as a direction only (up to scale): " + ", ".join(directions))
    if hidden and (observable or directions):
        parts.append("not observable: " + ", ".join(hidden))
    if len(parts) > 1 or (parts and directions):
        reasons.append("; ".join(parts))
    return dataclasses.replace(data, agrees=same, reasons=reasons)


# -- distinguishability ----------------------------------------------------------------------

def data_distinguishability(pair, coefficient=None, *, seed: int = 0, backend: str = "flint",
                            second_point: bool = True,
                            evidence: bool = True) -> DataDistinguishability:
    """Distinguishability from sensor paths (Definition 1), both directions.

    ``pair`` is the coefficient test's prepared pair; ``coefficient`` its verdict (for
    ``agrees``/``reasons``).  Use :func:`cas_plugin.distinguish`, which attaches it as ``.data``.
    """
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
        backend=backend, probability=_probability(seed), second_point=second, agrees=None,
        reasons=[], notes=notes)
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


CERTIFICATE_SECONDS = 3.0  # total time of the nu and certificate trials of one direction


class _Unit:
    """``1 in ideal`` for subsets: True, False or None (undecided).

    Consistent trial systems are the expensive Gröbner bases: with many unknowns each
    trial gets the coefficient test's time limit, and all trials of one direction share
    :data:`CERTIFICATE_SECONDS`; an undecided trial keeps its equation (the certificate is
    still proved contradictory, but may not be minimal).
    """

    def __init__(self, ring, backend):
        import time

        from cas_plugin.engine.distinguishability import TRIAL_FORK_UNKNOWNS, TRIAL_SECONDS

        self.ring, self.backend = ring, backend
        # data-level rings carry the Rabinowitsch variable: fork one unknown earlier
        self.limit = TRIAL_SECONDS if ring.nvars > TRIAL_FORK_UNKNOWNS - 4 else None
        self.deadline = time.monotonic() + CERTIFICATE_SECONDS
        self.undecided = 0

    def __call__(self, polys):
        import time

        from cas_plugin.algebra.ideal import unit_within

        left = self.deadline - time.monotonic()
        if left <= 0:
            self.undecided += 1
            return None
        seconds = None if self.limit is None else min(self.limit, max(left, 0.05))
        answer = unit_within(Ideal(self.ring, polys, self.backend), seconds)
        self.undecided += answer is None
        return answer


def _ring_map(src, dst, pretty) -> dict[str, str]:
    """A witness in the models' names (as results show it) in the pair ring's names."""
    from cas_plugin.engine.witness import parse_affine
    out = {}
    for k, v in pretty.items():
        coeffs = {(src.rename.get(n, n) if n != "1" else "1"): c
                  for n, c in parse_affine(v).items()}
        out[dst.rename[k]] = affine_text(coeffs)
    return out


VISIT_LIMIT = 4000  # subsets visited (tried or skipped) by the minimum-certificate search
TRY_LIMIT = 200  # Gröbner bases among them


def _smallest_contradiction(is_unit, polys, labels) -> tuple[list[str], bool]:
    """A contradictory subset of ``polys`` (all of them are) and whether it is a minimum.

    A deletion filter gives an irredundant subset; smaller subsets are then searched
    exhaustively within :data:`VISIT_LIMIT` subsets and :data:`TRY_LIMIT` bases (data-level
    systems have many rows: one per observable function and equation).
    """
    from itertools import combinations

    keep = list(range(len(polys)))
    consistent: list[frozenset] = []
    for i in reversed(range(len(polys))):
        trial = [k for k in keep if k != i]
        answer = is_unit([polys[k] for k in trial])
        if answer:
            keep = trial
        elif answer is False:
            consistent.append(frozenset(trial))
    if len(keep) == 1:
        return [labels[k] for k in keep], True
    if is_unit.undecided:
        return [labels[k] for k in keep], False
    visited = tried = 0
    for size in range(1, len(keep)):
        for combo in combinations(range(len(polys)), size):
            visited += 1
            if visited > VISIT_LIMIT or tried > TRY_LIMIT:
                return [labels[k] for k in keep], False
            chosen = frozenset(combo)
            if any(chosen <= known for known in consistent):
                continue
            tried += 1
            answer = is_unit([polys[k] for k in combo])
            if answer:
                return [labels[k] for k in combo], True
            if answer is None:
                return [labels[k] for k in keep], False
            consistent.append(chosen)
    return [labels[k] for k in keep], True


def _direction(pair, src, dst, name, seed, backend, light, hint=None) -> DataDirection:
    from cas_plugin.engine.distinguishability import _shortest_contradiction

    try:
        obs = _Observation(src.ring, src.equations, src.constraints, src.params, pair.sensors,
                           pair.angles, seed)
    except NotSmoothError as exc:
        return DataDirection(name, DirectionVerdict.OPEN, None, None, None, [], [], False, None,
                             False, "", [f"not decided: {exc}"])
    system = _direction_system(pair, src, dst, obs, seed, backend)
    U, eqs, labels, base, base_labels, full, known_vals = system
    method_note = [] if obs.s0 else [f"{src.model.name} observed through {obs.method}"]
    if full.is_unit:
        if light:
            return DataDirection(name, DirectionVerdict.CONTRADICTION, None, -1, None, [], [],
                                 False, None, False, "")
        is_unit = _Unit(U, backend)
        n, _ = _shortest_contradiction(is_unit, base, eqs)
        cert, minimum = _smallest_contradiction(is_unit, base + eqs[:n], base_labels + labels[:n])
        if not minimum:
            notes_cert = ["the certificate is proved contradictory but may not be minimal: the "
                          f"search for a smaller one stopped (at most {VISIT_LIMIT} subsets and "
                          f"{CERTIFICATE_SECONDS:g} s of trials)"]
        else:
            notes_cert = []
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
    rank = _generic_rank(pair, dst, seed) if obs.s0 else 0
    nondeg = nondegeneracy(dst.ring, dst.equations, dst.params, pair.sensors, pair.angles, U,
                           {**known_vals, **obs.s0}, rank, Sampler(seed + 3571))
    for j, h in enumerate(dst.constraints):
        fixed = evaluate(h, dst.ring, known_vals, U)
        if not fixed.is_zero():
            base.append(fixed)
            base_labels.append(f"H_{dst.tag}{j + 1}")
    from cas_plugin.engine.distinguishability import _given_label
    for a_name, b_name in pair.given.items():
        s_name, d_name = (a_name, b_name) if src is pair.a else (b_name, a_name)
        if d_name in U.index:
            base.append(U.gen(d_name) - U.constant(obs.p_hat[s_name]))
            base_labels.append(_given_label(pair, a_name, b_name))
    base = [to_fmpz_primitive(b, U) for b in base]
    if nondeg is not None:
        base.append(nondeg)
        base_labels.append(f"N_{dst.tag}")
    eqs = [to_fmpz_primitive(e, U) for e in polys]
    labels = [f"{lab}[{dst.tag}]" for lab in labels]
    full = Ideal(U, base + eqs, backend)
    return U, eqs, labels, base, base_labels, full, known_vals


def _generic_rank(pair, side, seed) -> int:
    """The rank of a model's contact manifold at its own generic point (its chart's rows)."""
    ranks = pair.__dict__.setdefault("_data_ranks", {})
    if side.tag not in ranks:
        try:
            obs = _Observation(side.ring, side.equations, side.constraints, side.params,
                               pair.sensors, pair.angles, seed)
            ranks[side.tag] = obs.chart_rank
        except NotSmoothError:
            ranks[side.tag] = 0  # no point of its own: no rank condition
    return ranks[side.tag]


def _preferred(src, dst) -> dict:
    out = {}
    for d in dst.params:
        suffix = "".join(ch for ch in dst.back[d] if ch.isdigit())
        match = next((s for s in src.params
                      if "".join(ch for ch in src.back[s] if ch.isdigit()) == suffix), None)
        if match:
            out[d] = match
    return out


def _witness(pair, src, dst, full, obs, seed, backend, known_vals, hint=None):
    """A map ``q = phi(p)`` through the generic solutions, proved for every ``p``.

    The coefficient test's proved witness comes first: equal functions have equal zero sets.
    """
    if known_vals:
        return None, False, "known parameters of the destination are constants"
    if hint is not None:
        ok, proof = _prove(pair, src, dst, hint, backend)
        if ok:
            return _pretty(src, dst, hint), True, proof
    unknowns = [p for p in dst.params]
    src_vals = {p: obs.p_hat[p] for p in src.params}
    candidates = find_signed_maps(full, unknowns, src_vals, _preferred(src, dst), limit=4)
    tried = 0
    last = "no map of the form q = +-p, 0, +-1 fits"
    for mapping in candidates:
        tried += 1
        ok, proof = _prove(pair, src, dst, mapping, backend)
        if ok:
            return _pretty(src, dst, mapping), True, proof
        last = proof
    affine = _affine_candidates(pair, src, dst, full, obs, seed, backend, src_vals)
    for mapping in affine:
        ok, proof = _prove(pair, src, dst, mapping, backend)
        if ok:
            return _pretty(src, dst, mapping), True, proof
        last = proof
    first = candidates[0] if candidates else (affine[0] if affine else None)
    return (_pretty(src, dst, first) if first else None), False, last


def _affine_candidates(pair, src, dst, full, obs, seed, backend, src_vals):
    """Affine maps through the rational solutions at several independent generic points."""
    def sample(k):
        try:
            other = _Observation(src.ring, src.equations, src.constraints, src.params,
                                 pair.sensors, pair.angles, seed + 1000 + k)
        except NotSmoothError:
            return None
        system = _direction_system(pair, src, dst, other, seed + 1000 + k, backend)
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


def _pretty(src, dst, mapping):
    from cas_plugin.engine.witness import parse_affine
    out = {}
    for k, v in mapping.items():
        coeffs = {(src.back.get(n, n) if n != "1" else "1"): c for n, c in parse_affine(v).items()}
        out[dst.back[k]] = affine_text(coeffs)
    return out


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
