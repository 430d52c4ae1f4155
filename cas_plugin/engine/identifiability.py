"""Identifiability of a contact model (paper Definition 4, eq. 11).

At a random rational point ``p_hat`` on the constraint set and a random sensor
point ``s0`` on its contact manifold, the coefficient equations
``a_i(p, s0) = a_i(p_hat, s0)`` plus ``H(p) = 0`` are solved for ``p`` through a
Gröbner basis: dimension > 0 -> unidentifiable, one solution -> globally,
finitely many -> locally identifiable.  The computation is repeated at a
second independent point and any disagreement is reported.
"""

from __future__ import annotations

import time

from cas_plugin.algebra.backends import backend_statement, resolve_backend_name, unlucky_primes
from cas_plugin.algebra.ideal import Ideal, same_variety
from cas_plugin.algebra.polys import PointValue, Ring, Substitution, evaluate, poly_text, to_fmpz_primitive
from cas_plugin.algebra.sampling import SAMPLE_SET_SIZE, Sampler
from cas_plugin.engine.bounds import identifiability_bounds
from cas_plugin.engine.certificates import minimal_subset, shortest_prefix, trial_seconds, unlucky_notes
from cas_plugin.engine.data_level import data_identifiability
from cas_plugin.engine.results import Identifiability, IdentifiabilityResult, with_data
from cas_plugin.engine.solutions import (fraction_text, lex_family, parameter_verdicts, quantity_verdicts,
                                         second_point_record)
from cas_plugin.engine.taylor import TaylorSeries, coefficient_rows, model_ring
from cas_plugin.engine.witness import find_signed_maps, prove_map
from cas_plugin.errors import ComputationError, ModelError
from cas_plugin.model.contact_model import ContactModel

__all__ = ["DEFAULT_MAX_ORDER", "PreparedModel", "identifiability", "open_verdict", "row_label"]

DEFAULT_MAX_ORDER = 10


def open_verdict(verdict: Identifiability, order: int | None, prep: "PreparedModel"):
    """The verdict a run with an explicit ``--order`` below closure may state, with its note.

    Higher orders only add equations: a single solution stays single, but a family or several
    solutions may still shrink.  Below closure (``prep.closure is None``) with an explicit
    ``order``, anything but ``globally_identifiable`` is therefore ``inconclusive``.  Default
    runs (``order=None``) are unchanged.  Returns ``(verdict, note or None)``.
    """
    if order is None or prep.closure is not None or verdict is Identifiability.GLOBALLY:
        return verdict, None
    return Identifiability.INCONCLUSIVE, (
        f"not closed yet: the coefficients did not close by order {prep.reached} (--order "
        f"{order}); up to that order the answer is {verdict.value}, higher orders might still "
        "decide it")


def row_label(row, letter="a", n_equations=1) -> str:
    """Label of a coefficient row in the paper's style: ``a5`` (``a5.2`` for equation 2)."""
    return f"{letter}{row.index}" + (f".{row.equation + 1}" if n_equations > 1 else "")


class PreparedModel:
    """Model converted to polynomials, with its Taylor rows (shared by both sample points).

    Parameters
    ----------
    model : ContactModel
    max_order : int
        Highest Taylor order of the coefficient rows.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> prep = PreparedModel(model_from_mapping(
    ...     {"name": "line", "sensors": ["s"], "parameters": ["k", "c"], "equations": ["k*s + c"]}), 3)
    >>> prep.labels, prep.closure
    (['a0', 'a1'], 1)
    """

    def __init__(self, model: ContactModel, max_order: int):
        if not model.unknowns:
            raise ModelError("the model has no unknown parameters (none declared, or all known)",
                             path=model.path, field="parameters", value=list(model.parameters),
                             hint="declare at least one unknown parameter (not listed under "
                                  "'known')")
        self.model = model
        self.ring, _ = model_ring(model)
        R = self.ring
        self.equations = [R.from_sympy(e, path=model.path, field=f"equations[{i}]")
                          for i, e in enumerate(model.equations)]
        self.constraints = [R.from_sympy(h, path=model.path, field=f"constraints[{i}]")
                            for i, h in enumerate(model.constraints)]
        self.quantities = [(q, [R.from_sympy(c) for c in comps]) for q, comps in model.quantities]
        self.series = TaylorSeries(R, self.equations, model.sensors, model.angles)
        self.rows, self.closure, self.reached = coefficient_rows([self.series], max_order)
        self.unknown_ring = Ring.get(model.unknowns)
        neq = len(model.equations)
        self.labels = [row_label(r, "a", neq) for r in self.rows]


def identifiability(model: ContactModel, *, order: int | None = None, seed: int = 0,
                    backend: str = "auto", second_point: bool = True,
                    evidence: bool = True, data: bool | None = None) -> IdentifiabilityResult:
    """Decide the identifiability of ``model`` at generic points (Definition 4).

    Parameters
    ----------
    model : ContactModel
    order : int, optional
        Highest Taylor order used (default: until the coefficients close, at most 10).
    seed : int
        Seed of the random point; the second point uses ``seed + 1``.
    backend : {"auto", "modular", "flint", "sympy", "singular"}
        ``auto``: modular decisions when Singular is installed, else flint over Q.
    second_point : bool
        Repeat at an independent point and report disagreement.
    evidence : bool
        Compute nu, certificates, per-parameter and quantity verdicts, family and symmetries
        (default).  ``False`` decides the verdict alone (used by benchmarks).
    data : bool, optional
        Also run the data-level test (Definition 2, :mod:`cas_plugin.engine.data_level`) and attach
        it as ``.data``; default: with ``evidence``.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> r = identifiability(m)
    >>> r.verdict.value, r.solutions, r.real_solutions
    ('locally_identifiable', 2, 2)
    >>> r.data.verdict.value, r.data.solutions     # the data fix a**2, as the coefficients do
    ('locally_identifiable', 2)
    """
    start = time.perf_counter()
    backend = resolve_backend_name(backend)
    outvoted = len(unlucky_primes(backend))
    prep = PreparedModel(model, DEFAULT_MAX_ORDER if order is None else order)
    main = _analyse_at_point(prep, seed, backend, light=not evidence)
    if not evidence:
        main.update({"nu": 0, "prefix": [], "certificate": [], "certificate_minimum": False,
                     "order": prep.reached, "parameters": {}, "parameter_values": {},
                     "quantities": {}, "free_parameters": [], "family": [], "symmetries": [],
                     "point": {}})
        second_point = False
    notes = list(main["notes"])
    second = {}
    if second_point:
        other = _analyse_at_point(prep, seed + 1, backend, light=True)
        agrees, second = second_point_record(main, other, seed)
        if not agrees:
            notes.append(f"DISAGREEMENT: the point of seed {seed + 1} gives "
                         f"{other['verdict'].value} (solutions {other['solutions']}, dimension "
                         f"{other['dimension']}); one of the points is degenerate")
    main["verdict"], open_note = open_verdict(main["verdict"], order, prep)
    if open_note:
        notes.append(open_note)
    n_unknown = len(model.unknowns)
    beta = len(model.constraints)
    bounds = identifiability_bounds(n_unknown, beta, len(model.sensors), len(model.angles),
                                    _nu_star_max(prep) + beta, main["nu"])
    bounds["nu_certificate"] = len(main["certificate"])
    if prep.closure is None and not open_note:
        notes.append(f"coefficients did not close by order {prep.reached}: higher orders "
                     "might still add equations")
    degree = max([sum(m) for e in prep.equations for m in e.monoms()] + [1])
    probability = (
        f"Two independent random points (seeds {seed}, {seed + 1}); each coordinate is drawn "
        f"from about {SAMPLE_SET_SIZE} rationals (circle coordinates through t -> ((1-t^2)/(1+t^2), "
        "2t/(1+t^2))). A wrong verdict needs the point to lie on a proper algebraic subset where "
        "the solution count drops; by Schwartz-Zippel, if that subset has degree D the chance is "
        f"at most D/{SAMPLE_SET_SIZE} per point (model degree {degree})."
        + backend_statement(backend))
    notes += unlucky_notes(backend, outvoted)
    result = IdentifiabilityResult(
        model=model.name, verdict=main["verdict"], solutions=main["solutions"],
        real_solutions=main["real_solutions"], dimension=main["dimension"],
        parameters=main["parameters"], parameter_values=main["parameter_values"],
        quantities=main["quantities"], free_parameters=main["free_parameters"],
        family=main["family"], symmetries=main["symmetries"], order=main["order"],
        closure_order=prep.closure, nu=main["nu"], nu_prefix=main["prefix"],
        certificate=main["certificate"], nu_certificate=len(main["certificate"]),
        certificate_minimum=main["certificate_minimum"], equations=_equation_records(prep) if evidence else [],
        bounds=bounds, mode="generic", seed=seed, backend=backend, point=main["point"],
        probability=probability, second_point=second, notes=notes,
        multiplicity=main["multiplicity"], seconds=round(time.perf_counter() - start, 4))
    if data if data is not None else evidence:
        level = data_identifiability(prep, result, seed=seed, backend=backend,
                                     second_point=second_point, evidence=evidence)
        result = with_data(result, level, start)
    return result


def _nu_star_max(prep: PreparedModel) -> int:
    """Non-zero coefficients distinct up to sign, up to the paper's k_max (eq. 33)."""
    kmax = 2 * len(prep.model.angles)
    return sum(1 for r in prep.rows if r.order <= max(kmax, 0))


def _equation_records(prep: PreparedModel) -> list[dict]:
    out = []
    for label, row in zip(prep.labels, prep.rows):
        out.append({"label": label, "order": row.order, "derivative": row.derivative,
                    "equation": row.equation, "expression": poly_text(row.polys[0])})
    for j, h in enumerate(prep.constraints):
        out.append({"label": f"H{j + 1}", "order": None, "derivative": "H",
                    "equation": None, "expression": poly_text(h)})
    return out


def _analyse_at_point(prep: PreparedModel, seed: int, backend: str, light: bool = False) -> dict:
    model, R, U = prep.model, prep.ring, prep.unknown_ring
    sampler = Sampler(seed)
    p_hat = sampler.parameters(R, prep.constraints, model.parameters)
    s0, on_manifold = sampler.sensor_point(R, prep.equations, model.sensors, model.angles, p_hat)
    known = {k: p_hat[k] for k in model.known}
    at_s0 = {**s0}
    for p in model.unknowns:
        at_s0.pop(p, None)
    at_s0.update(known)
    full_point = {**s0, **p_hat}
    eqs, labels = [], []
    substitute, value = Substitution(R, at_s0, U), PointValue(R, full_point)
    for label, row in zip(prep.labels, prep.rows):
        poly = substitute(row.polys[0]) - U.constant(value(row.polys[0]))
        if not poly.is_zero():
            eqs.append(poly)
            labels.append(label)
    hs = [evaluate(h, R, known, U) for h in prep.constraints]
    h_labels = [f"H{j + 1}" for j in range(len(hs))]
    # convert once: every ideal below is built from these integer polynomials
    eqs = [to_fmpz_primitive(e, U) for e in eqs]
    hs = [to_fmpz_primitive(h, U) for h in hs if not h.is_zero()]
    full = Ideal(U, eqs + hs, backend)
    if full.is_unit:
        raise ComputationError("the identifiability system has no solution although p = p_hat "
                               "solves it: inconsistent model conversion", backend=backend)
    dim = full.dimension
    notes = []
    if not on_manifold:
        notes.append("s0 could not be placed on the contact manifold rationally; the "
                     "coefficients were compared at an arbitrary generic s0")
    solutions = real = mult = None
    if dim == 0:
        solutions = full.count_solutions(seed)
        real = full.count_real_solutions(seed)
        mult = full.multiplicity
        verdict = Identifiability.GLOBALLY if solutions == 1 else Identifiability.LOCALLY
    else:
        verdict = Identifiability.UNIDENTIFIABLE
    result = {"verdict": verdict, "solutions": solutions, "real_solutions": real,
              "dimension": dim, "notes": notes, "multiplicity": mult}
    if light:
        return result
    # nu: shortest graded prefix (with all constraints) that already has the final solution set
    n_prefix, undecided = shortest_prefix(U, eqs, hs, full, backend, seed)
    seconds = trial_seconds(backend, U)
    if undecided:
        notes.append(f"nu is an upper bound: {undecided} shorter prefix(es) could not be "
                     f"compared within {seconds:g} s per prime")
    prefix = labels[:n_prefix] + h_labels
    order_needed = max([r.order for lab, r in zip(prep.labels, prep.rows)
                        if lab in set(labels[:n_prefix])] + [0])
    # Krull: fewer than n - dim equations cannot cut out a set of dimension dim
    cert, minimum = minimal_subset(U, eqs[:n_prefix] + hs, labels[:n_prefix] + h_labels,
                                    lambda J: same_variety(J, full, seed, seconds), backend,
                                    min_size=max(1, U.nvars - dim))
    params, values = parameter_verdicts(full, U, model.unknowns, p_hat, seed)
    quantities = quantity_verdicts(full, R, U, prep.quantities, p_hat, known, seed)
    free = [U.names[i] for i in full.independent_set] if dim > 0 else []
    family = lex_family(full, U, free) if dim > 0 else []
    symmetries = []
    if dim == 0 and solutions and solutions > 1:
        symmetries = _symmetries(prep, full, p_hat)
    nu = sum(1 for lab in prefix if not lab.startswith("H")) + len(hs)
    result.update({
        "nu": nu, "prefix": prefix, "certificate": cert, "certificate_minimum": minimum,
        "order": order_needed, "parameters": params, "parameter_values": values,
        "quantities": quantities, "free_parameters": free, "family": family,
        "symmetries": symmetries,
        "point": {"p_hat": {k: fraction_text(v) for k, v in p_hat.items()},
                  "s0": {k: fraction_text(v) for k, v in s0.items() if k not in p_hat},
                  "on_manifold": on_manifold},
    })
    return result


def _symmetries(prep: PreparedModel, full: Ideal, p_hat) -> list[dict]:
    model = prep.model
    values = {p: p_hat[p] for p in model.unknowns}
    maps = find_signed_maps(full, list(model.unknowns), values,
                            preferred={p: p for p in model.unknowns}, limit=16)
    out = []
    R = prep.ring
    for mapping in maps:
        if all(mapping[p] == p for p in model.unknowns):
            continue
        proved, reasons = prove_map(R, prep.equations, prep.constraints, R, prep.equations,
                                    prep.constraints, mapping)
        changed = {k: v for k, v in mapping.items() if v != k}
        out.append({"map": changed, "proved": proved, "reasons": reasons})
    return out
