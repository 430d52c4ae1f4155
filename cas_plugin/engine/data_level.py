"""Data-level identifiability (paper Definition 2): what sensor paths on the contact manifold tell.

The coefficient test (Definition 4) compares Taylor coefficients of ``F`` as a function of
all sensors.  A sensor path, however, stays on the branch ``V`` through ``s0`` of the
contact manifold ``F(p_hat, s) = 0``: parameters ``p`` explain the data of every such
path exactly when each equation ``F_e(p, .)`` vanishes on ``V``, which is the observation
system of :mod:`cas_plugin.engine.observation`.  It is polynomial in ``p`` and decided by
the same Gröbner machinery as the coefficient test (dimension, solution counts,
per-parameter and per-quantity verdicts, nu, a minimal certificate).  It depends on the
zero set only: ``2 F``, ``-F`` or another splitting of the equations give the same ``W``
and the same solutions; a multiple contact is observed on the common manifold of all its
equations.  Distinguishability at the data level (Definition 1) is
:mod:`cas_plugin.engine.data_distinction`.
"""

from __future__ import annotations

import dataclasses

from cas_plugin.algebra.backends import backend_statement, resolve_backend_name, unlucky_primes
from cas_plugin.algebra.ideal import Ideal, same_variety
from cas_plugin.algebra.polys import Ring, evaluate, poly_text, to_fmpz_primitive, value_at
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.branch import NotSmoothError
from cas_plugin.engine.certificates import (MODULAR_TRIAL_SECONDS, minimal_subset, shortest_prefix,
                                            trial_seconds, unbounded_on_modular, unlucky_notes)
from cas_plugin.engine.observation import (METHOD, NONDEG, data_probability, free_directions,
                                           monomial_text, nondegeneracy, observation_system,
                                           observed)
from cas_plugin.engine.results import DataIdentifiability, Identifiability
from cas_plugin.engine.solutions import (fraction_text, lex_family, parameter_verdicts, quantity_verdicts,
                                         second_point_record)
from cas_plugin.engine.witness import find_signed_maps, prove_fit
from cas_plugin.errors import ComputationError

__all__ = ["compare_identifiability", "data_identifiability"]


def data_identifiability(prep, coefficient=None, *, seed: int = 0, backend: str = "auto",
                         second_point: bool = True, evidence: bool = True) -> DataIdentifiability:
    """Identifiability from sensor paths on the branch through ``s0`` (Definition 2).

    ``prep`` is the coefficient test's prepared model (ring, equations, constraints and
    quantities); ``coefficient`` its result, compared with this one in ``agrees`` and
    ``reasons``.  Use :func:`cas_plugin.identify`, which attaches this result as ``.data``.
    """
    model = prep.model
    backend = resolve_backend_name(backend)
    outvoted = len(unlucky_primes(backend))
    try:
        main = _identify_at(prep, seed, backend, light=not evidence)
    except NotSmoothError as exc:
        return _inconclusive_identifiability(model, str(exc), seed, backend)
    second = {}
    notes = list(main.pop("notes"))
    if second_point:
        try:
            other = _identify_at(prep, seed + 1, backend, light=True)
            agrees, second = second_point_record(main, other, seed)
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
        backend=backend, probability=data_probability(seed) + backend_statement(backend),
        second_point=second, agrees=None, reasons=[],
        notes=notes + unlucky_notes(backend, outvoted))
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
        probability=data_probability(seed), second_point={}, agrees=False,
        reasons=[f"the data-level test could not be run: {why}"], notes=[why])


def _identify_at(prep, seed, backend, light):
    model, R = prep.model, prep.ring
    U = Ring.get((NONDEG,) + tuple(model.unknowns))
    obs = observed(R, prep.equations, prep.constraints, model.parameters, model.sensors,
                   model.angles, seed, backend)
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
           "point": {"p_hat": {k: fraction_text(v) for k, v in p_hat.items()},
                     "s0": {k: fraction_text(v) for k, v in obs.s0.items()},
                     "lines": space.lines, "method": obs.method,
                     "chart": None if not obs.s0 else {
                         "free": [model.sensors[k] for k in obs.branch.chart.independent],
                         "solved": [model.sensors[k] for k in obs.branch.chart.dependent]}}}
    if light:
        return out
    n_prefix, undecided = shortest_prefix(U, eqs, hs, full, backend, seed)
    seconds = trial_seconds(backend, U)
    if undecided:
        out["notes"].append(f"nu is an upper bound: {undecided} shorter prefix(es) could not be "
                     f"compared within {seconds:g} s per prime")
    # below the primes' threshold the certificate trials would be bases over Q, which cannot
    # be stopped: a modular backend decides them modulo its primes within the same limit
    primes = unbounded_on_modular(backend, seconds) or None  # None: the backend's own choice
    if primes:
        seconds = MODULAR_TRIAL_SECONDS
    prefix = labels[:n_prefix] + h_labels
    cert, minimum = minimal_subset(U, eqs[:n_prefix] + hs, labels[:n_prefix] + h_labels,
                                    lambda J: same_variety(J, full, seed, seconds), backend,
                                    min_size=max(1, U.nvars - dim), primes=primes)
    params, values = parameter_verdicts(full, U, model.unknowns, p_hat, seed)
    quantities = quantity_verdicts(full, R, U, prep.quantities, p_hat, known, seed,
                                   directions=True)
    free = [U.names[i] for i in full.independent_set if U.names[i] != NONDEG] if dim > 0 else []
    symmetries = []
    if dim == 0 and solutions and solutions > 1:
        symmetries = _data_symmetries(prep, full, p_hat, backend)
    rational = [U.ctx.from_dict(dict(zip(h.monoms(), h.coeffs()))) for h in eqs + hs]
    out.update({
        "parameters": params, "parameter_values": values, "quantities": quantities,
        "free_parameters": free,
        "free_directions": free_directions(rational, U, truth) if dim > 0 else [],
        "family": lex_family(full, U, free, eliminate=NONDEG) if dim > 0 else [],
        "symmetries": symmetries, "nu": n_prefix + len(hs) - (nondeg is not None),
        "prefix": prefix,
        "certificate": cert, "certificate_minimum": minimum,
        "equations": [{"label": lab, "pivot": monomial_text(obs.sensor_ring, piv),
                       "expression": poly_text(p)}
                      for lab, piv, p in zip(labels, pivots, polys)],
    })
    return out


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
    # point contacts: one equation each, or the lines of action a force-torque model carries
    n_eq = len(model.wrenches) or len(model.equations)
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
