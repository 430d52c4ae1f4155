"""The paper reproduction: Examples 1-4 of Section 4 and Tables 1-2 of Section 5."""

from __future__ import annotations

from cas_plugin.report.builder import ViewBuilder, finish_view, prose, tex_math
from cas_plugin.report.escape import verdict_words
from cas_plugin.report.sentences import (data_distinguishability_sentence, data_identifiability_sentence,
                                         distinguishability_sentence, identifiability_sentence)
from cas_plugin.report.views import (TABLE1_COLUMNS, TABLE2_COLUMNS, bounds_block, distinguishability_block,
                                     identifiability_block, model_block)

__all__ = [
    "paper_report",
]


def _paper_data(seed: int) -> tuple[dict, str]:
    """:func:`cas_plugin.engine.paper.paper_results`, from the theorem base when it can read one.

    The theorem base holds results of seed 0; ``paper_results`` takes it as ``base``
    when its signature offers that parameter, else it runs the engine.
    """
    import inspect

    from cas_plugin.engine.paper import paper_results

    if seed == 0 and "base" in inspect.signature(paper_results).parameters:
        try:
            from cas_plugin.base.queries import TheoremBase

            return paper_results(seed=seed, base=TheoremBase.open()), "theorem base"
        except (ImportError, OSError):
            pass  # no usable base: compute
    return paper_results(seed=seed), "engine (cas_plugin.engine.paper.paper_results)"


def _results_from_paper(data: dict):
    from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult

    out = {}
    for key, value in data["results"].items():
        cls = DistinguishabilityResult if "model_a" in value else IdentifiabilityResult
        out[key] = cls.from_dict(value)
    return out


def paper_report(seed: int = 0, data: dict | None = None) -> dict:
    """The view of the paper reproduction: Examples 1-4 and Tables 1-2 (paper values beside ours).

    Parameters
    ----------
    seed : int
        Seed of the engine's random points.
    data : dict, optional
        The output of :func:`cas_plugin.engine.paper.paper_results` (computed when omitted).

    Examples
    --------
    >>> view = paper_report()
    >>> [s["id"] for s in view["sections"]]
    ['example-1', 'example-2', 'example-3', 'example-4', 'tables']
    """
    from cas_plugin.engine.paper import paper_dir
    from cas_plugin.model.contact_model import load_model

    origin = "given data"
    if data is None:
        data, origin = _paper_data(seed)
    res = _results_from_paper(data)
    models = {k: load_model(paper_dir() / f"{k}.yaml") for k in ("A", "B", "C", "Cprime", "D")}
    b = ViewBuilder()
    ex1, ex2, ex3, ex3r = res["ex1"], res["ex2"], res["ex3"], res["ex3_reduced"]
    ex4, ex4k = res["ex4"], res["ex4_eq28"]
    checks = data["checks"]
    sections = []

    blocks = [prose("Contact state A: a vertex of the manipulated polygon on an edge of the "
                    "environment (paper eq. 12); contact state B: an edge of the manipulated "
                    "polygon on a vertex of the environment (eq. 13). The sensors are the gripper "
                    "pose ", tex_math(r"\theta, x, y"), "."),
              model_block(b, models["A"], "a", "Model A"),
              model_block(b, models["B"], "b", "Model B"),
              prose("Definition 3 combines the coefficients of both models with their "
                    "constraints in the form of (10). The engine adds coefficient equations in "
                    "graded order until the system has no solution, in each direction: at a "
                    "generic random parameter point and, at uniform strength, for symbolic "
                    "parameters constrained only by H."),
              distinguishability_block(b, models["A"], models["B"], ex1, origin),
              prose(distinguishability_sentence("A", "B", ex1))]
    sections.append({"id": "example-1", "blocks": blocks,
                     "title": "Example 1: distinguishability of polygonal vertex-edge contact "
                              "models"})

    blocks = [model_block(b, models["A"], "a", "Model A"),
              identifiability_block(b, models["A"], ex2, origin),
              prose(identifiability_sentence("Model A", ex2))]
    sections.append({"id": "example-2", "blocks": blocks,
                     "title": "Example 2: identifiability of the polygonal vertex-edge model"})

    rank, fam = checks["eq22_rank"], checks["eq21_family"]
    blocks = [prose("Contact state C: a vertex of the manipulated polyhedron on a face of the "
                    "environment, whose orientation is given by three angles (paper eq. 19)."),
              model_block(b, models["C"], "a", "Model C"),
              identifiability_block(b, models["C"], ex3, origin),
              prose(identifiability_sentence("Model C", ex3)),
              prose("The paper's claim after eq. (21) is that p3 = p3_hat and p4 = p4_hat along "
                    "the family. Under that claim K3(p) - K3(p_hat) = "
                    f"{fam['k3_difference_under_claim']}, which is not zero while p5 varies: the "
                    f"claim {'holds' if fam['holds'] else 'does not hold'}. "
                    f"{fam['explanation']}."),
              prose("The paper's claim after eq. (22) is that the four first-order equations in "
                    f"p7-p10 have rank {rank['claimed_rank']}; at a random point the engine finds "
                    f"rank {rank['rank']} (angle block rank {rank['angle_block_rank']}), so the "
                    f"claim {'holds' if rank['holds'] else 'does not hold'} and a second-order "
                    "coefficient is needed to identify p7-p10."),
              prose("Dropping the rotation about the face normal (p5 = 1, p6 = 0) gives model "
                    "C' (eq. 23):"),
              model_block(b, models["Cprime"], "a", "Model C'"),
              identifiability_block(b, models["Cprime"], ex3r, origin),
              prose(identifiability_sentence("Model C'", ex3r, data=False)
                    + (" Its solutions differ by the proved sign symmetry listed above, which "
                       "leaves the face normal unchanged: the face normal is "
                       f"{verdict_words(ex3r.quantities['face_normal']['verdict'])}."
                       if ex3r.symmetries and "face_normal" in ex3r.quantities else "")
                    + (" " + data_identifiability_sentence("Model C'", ex3r) if ex3r.data else ""))]
    sections.append({"id": "example-3", "blocks": blocks,
                     "title": "Example 3: identifiability of the polyhedral vertex-face model"})

    given = ", ".join(f"{k} = {v}" for k, v in ex4k.given.items())
    blocks = [prose("The same vertex on two orthogonal faces of the environment: model C' (eq. 23) "
                    "and model D (eq. 24)."),
              model_block(b, models["Cprime"], "a", "Model C'"),
              model_block(b, models["D"], "b", "Model D"),
              distinguishability_block(b, models["Cprime"], models["D"], ex4, origin),
              prose(distinguishability_sentence("C'", "D", ex4)),
              prose(f"With the orientation angle about the front face known (eq. 28: {given}):"),
              distinguishability_block(b, models["Cprime"], models["D"], ex4k, origin),
              prose(distinguishability_sentence("C'", "D", ex4k, data=False).rstrip(".")
                    + f" once {given} is known."
                    + (" " + data_distinguishability_sentence(ex4k) if ex4k.data else ""))]
    sections.append({"id": "example-4", "blocks": blocks,
                     "title": "Example 4: distinguishability of polyhedral vertex-face models"})

    blocks = [prose("Bold entries differ from the paper (its value in parentheses); the notes "
                    "say why. nu_cert is the size of the smallest sufficient subset found."),
              bounds_block("Table 1. Bounds of the number of equations needed for "
                           "identifiability testing", TABLE1_COLUMNS, data["table1"]),
              bounds_block("Table 2. Bounds of the number of equations computed for "
                           "distinguishability testing", TABLE2_COLUMNS, data["table2"])]
    sections.append({"id": "tables", "blocks": blocks,
                     "title": "Section 5: complexity bounds (Tables 1 and 2)"})
    abstract = [prose("This report reproduces the examples of the paper's Section 4 and the bound "
                      "tables of Section 5 with the cas_plugin engine. Every equation below is "
                      "computed; numbers in parentheses after an equation are its number in this "
                      "report. The paper's values appear beside ours in Tables 1 and 2.")]
    return finish_view(b, "Distinguishability and identifiability of contact state models: "
                      "the paper's examples reproduced", abstract, sections, seed)
