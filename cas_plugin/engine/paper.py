"""Reproduction of the paper's Examples 1-4 and Tables 1-2, with the two claims it checks.

The paper's values are data (``PAPER_TABLE_1``/``PAPER_TABLE_2``); ours are
computed by the engine.  Where they differ the row carries the reason.
"""

from __future__ import annotations

from pathlib import Path

import flint
import sympy

from cas_plugin.algebra.polys import Ring, evaluate
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.taylor import TaylorSeries, model_ring
from cas_plugin.model.contact_model import load_model
from cas_plugin.paths import library_dir

__all__ = ["PAPER_TABLE_1", "PAPER_TABLE_2", "paper_dir", "paper_results"]

PAPER_TABLE_1 = {  # identifiability (Table 1)
    "Example 2": {"beta": 1, "nu_min": 5, "nu_star_max": 6, "nu_max": 11, "nu": 5},
    "Example 3": {"beta": 3, "nu_min": 10, "nu_star_max": 33, "nu_max": 927, "nu": 10},
}
PAPER_TABLE_2 = {  # distinguishability (Table 2)
    "Example 1": {"beta": 1, "nu_min": 2, "nu_max": 11, "nu": 8},
    "Example 4": {"beta": 2, "nu_min": 3, "nu_max": 9, "nu": 5},
}
EX4_GIVEN = "p3=q3,p4=q4"  # eq. (28): the angle theta is known, shared by both models


def paper_dir() -> Path:
    """The folder holding the paper's model files (``library/paper``)."""
    return library_dir() / "paper"


def _models():
    d = paper_dir()
    return {k: load_model(d / f"{k}.yaml") for k in ("A", "B", "C", "Cprime", "D")}


def paper_results(seed: int = 0) -> dict:
    """Run Examples 1-4 and build Tables 1-2 (paper values beside ours).

    Returns a JSON-ready dict with keys ``examples``, ``table1``, ``table2``,
    ``checks`` (the claims after eqs. 21 and 22) and ``results`` (full records).

    Examples
    --------
    >>> paper_results()["examples"]["Example 2"]["verdict"]
    'globally_identifiable'
    """
    m = _models()
    ex1 = distinguishability(m["A"], m["B"], seed=seed)
    ex2 = identifiability(m["A"], seed=seed)
    ex3 = identifiability(m["C"], seed=seed)
    ex3r = identifiability(m["Cprime"], seed=seed)
    ex4 = distinguishability(m["Cprime"], m["D"], seed=seed)
    ex4k = distinguishability(m["Cprime"], m["D"], given=EX4_GIVEN, seed=seed)
    checks = {"eq22_rank": check_eq22_rank(m["C"], seed), "eq21_family": check_eq21(m["C"], ex3)}
    examples = {
        "Example 1": {"pair": ["paper-A", "paper-B"], "verdict": ex1.verdict.value,
                      "uniform_verdict": ex1.uniform_verdict.value, "order": ex1.order,
                      "nu": ex1.nu, "nu_generic": ex1.nu_generic, "certificate": ex1.certificate,
                      "nu_certificate": ex1.nu_certificate},
        "Example 2": {"model": "paper-A", "verdict": ex2.verdict.value, "solutions": ex2.solutions,
                      "nu": ex2.nu, "certificate": ex2.certificate},
        "Example 3": {"model": "paper-C", "verdict": ex3.verdict.value, "dimension": ex3.dimension,
                      "parameters": {k: v.value for k, v in ex3.parameters.items()},
                      "quantities": {k: v["verdict"] for k, v in ex3.quantities.items()},
                      "free_parameters": ex3.free_parameters, "family": ex3.family,
                      "reduced": {"model": "paper-Cprime", "verdict": ex3r.verdict.value,
                                  "solutions": ex3r.solutions,
                                  "symmetries": ex3r.symmetries,
                                  "face_normal": ex3r.quantities["face_normal"]}},
        "Example 4": {"pair": ["paper-Cprime", "paper-D"], "verdict": ex4.verdict.value,
                      "witness": ex4.witness,
                      "with_eq28": {"given": EX4_GIVEN, "verdict": ex4k.verdict.value,
                                    "uniform_verdict": ex4k.uniform_verdict.value,
                                    "order": ex4k.order, "nu": ex4k.nu_generic,
                                    "certificate": ex4k.certificate}},
    }
    table1 = {
        "Example 2": _row(PAPER_TABLE_1["Example 2"], _ident_row(ex2), _why_ex2(ex2)),
        "Example 3": _row(PAPER_TABLE_1["Example 3"], _ident_row(ex3), _why_ex3(ex3, checks)),
    }
    table2 = {
        "Example 1": _row(PAPER_TABLE_2["Example 1"], _dist_row(ex1, ex1.nu), _why_ex1(ex1)),
        "Example 4": _row(PAPER_TABLE_2["Example 4"], _dist_row(ex4k, ex4k.nu_generic),
                          _why_ex4(ex4, ex4k)),
    }
    return {"examples": examples, "table1": table1, "table2": table2, "checks": checks,
            "seed": seed,
            "results": {"ex1": ex1.to_dict(), "ex2": ex2.to_dict(), "ex3": ex3.to_dict(),
                        "ex3_reduced": ex3r.to_dict(), "ex4": ex4.to_dict(),
                        "ex4_eq28": ex4k.to_dict()}}


def _ident_row(r) -> dict:
    b = r.bounds
    return {"beta": b["beta"], "nu_min": b["nu_min"], "nu_star_max": b["nu_star_max"],
            "nu_max": b["nu_max"], "nu": r.nu, "nu_certificate": r.nu_certificate}


def _dist_row(r, nu) -> dict:
    b = r.bounds
    return {"beta": b["beta"], "nu_min": b["nu_min"], "nu_max": b["nu_max"], "nu": nu,
            "nu_certificate": r.nu_certificate}


def _row(paper: dict, ours: dict, why: dict) -> dict:
    differs = {k: why.get(k, "differs") for k in paper if paper[k] != ours.get(k)}
    return {"paper": paper, "ours": ours, "differences": differs}


def _why_ex2(r) -> dict:
    return {"nu": (f"our nu counts the graded prefix {', '.join(r.nu_prefix)} (coefficients + beta): "
                   f"a0 and a4 share the combination that fixes p5, so a4 is needed; the smallest "
                   f"sufficient subset has {r.nu_certificate} equations ({', '.join(r.certificate)}), "
                   "the paper's 5")}


def _why_ex3(r, checks) -> dict:
    rank = checks["eq22_rank"]
    return {"nu": (f"the four first-order equations (22) for p7-p10 have rank {rank['rank']}, not 4, "
                   f"so a second-order coefficient ({_second_order(r)}) is needed: prefix "
                   f"{', '.join(r.nu_prefix)}; smallest sufficient subset {r.nu_certificate}")}


def _second_order(r) -> str:
    labels = set(r.nu_prefix)
    return ", ".join(f"{e['label']} = {e['derivative']}" for e in r.equations
                     if e["label"] in labels and e["order"] == 2)


def _why_ex1(r) -> dict:
    return {"nu": f"uniform nu {r.nu}; at a generic p the prefix is shorter (nu {r.nu_generic})"}


def _why_ex4(plain, known) -> dict:
    return {"nu": (f"without eq. (28) the pair is {plain.verdict.value} (witness), so nu counts the "
                   f"system (25); with eq. (28) our graded prefix gives nu {known.nu_generic}")}


def check_eq22_rank(model, seed: int = 0) -> dict:
    """Rank of the first-order equations (22) in p7-p10 at a random point (paper claims 4).

    With K fixed, a0, F_alpha, F_beta, F_gamma are linear in (p7, p8, p9, p10); the three angle
    rows are K^T R_i v with R_i = Omega_i R, all orthogonal to K, hence rank 2 and total rank 3.
    """
    R, _ = model_ring(model)
    eqs = [R.from_sympy(e) for e in model.equations]
    series = TaylorSeries(R, eqs, model.sensors, model.angles)
    sampler = Sampler(seed)
    p_hat = sampler.parameters(R, [R.from_sympy(h) for h in model.constraints], model.parameters)
    s0, _ = sampler.sensor_point(R, eqs, model.sensors, model.angles, p_hat)
    linear = ["p7", "p8", "p9", "p10"]
    U = Ring(linear)
    fixed = {k: v for k, v in {**s0, **p_hat}.items() if k not in linear}
    wanted = ["F"] + [f"F_{a}" for a in model.angles]
    coeffs = {c.derivative: c.polys[0] for c in series.up_to(1)}
    rows = []
    for name in wanted:
        lin = evaluate(coeffs[name], R, fixed, U).to_dict()
        rows.append([lin.get(tuple(int(i == j) for i in range(4)), flint.fmpq(0))
                     for j in range(4)])
    mat = flint.fmpq_mat(4, 4, [c for row in rows for c in row])
    angle_block = flint.fmpq_mat(3, 3, [c for row in rows[1:] for c in row[:3]])
    return {"equations": wanted, "unknowns": linear, "rank": mat.rank(),
            "angle_block_rank": angle_block.rank(), "claimed_rank": 4,
            "holds": mat.rank() == 4, "seed": seed}


def check_eq21(model, result) -> dict:
    """Check eq. (21): it keeps p3 = p3_hat although K3 = p3 p5 is fixed while p5 is free."""
    p3, p5, p3h, p5h = sympy.symbols("p3 p5 p3_hat p5_hat")
    k3_difference = sympy.expand(p3h * p5 - p3h * p5h)  # K3(p) - K3(p_hat) under p3 = p3_hat
    return {
        "claim": "p3 = p3_hat and p4 = p4_hat along the family, p5 and p6 free",
        "k3_difference_under_claim": str(sympy.factor(k3_difference)),
        "holds": k3_difference == 0,
        "engine_p3": result.parameters["p3"].value,
        "engine_p4": result.parameters["p4"].value,
        "engine_face_normal": result.quantities["face_normal"]["verdict"],
        "explanation": ("K3 = p3*p5 is globally identifiable while p5 varies on the family, so "
                        "p3 = K3_hat/p5 varies too: p3 and p4 are unidentifiable, only the face "
                        "normal K and p7-p10 are identified"),
    }
