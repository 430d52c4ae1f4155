"""The report view blocks of the model and theorem directives.

The blocks come from the public view builders of :mod:`cas_plugin.report`;
equation numbers run across a page (one
:class:`~cas_plugin.report.builder.ViewBuilder` per document read).
"""

from __future__ import annotations

from cas_plugin.report.builder import ViewBuilder, prose
from cas_plugin.report.sentences import identifiability_sentence
from cas_plugin.report.views import (TABLE1_COLUMNS, TABLE2_COLUMNS, bounds_block, distinguishability_block,
                                     identifiability_block, model_block)

__all__ = [
    "NO_DATA_NOTE",
    "model_blocks",
    "model_intro",
    "theorem_blocks",
    "verdict_paragraph",
]


def _view_builder(env):
    """The report's :class:`ViewBuilder` of the document being read (numbers run across a page)."""
    key = "cas_plugin_builder"
    if key not in env.temp_data:
        env.temp_data[key] = ViewBuilder()
    return env.temp_data[key]


def _evidence_paragraph(result, origin: str) -> dict:
    second = result.second_point or {}
    agrees = ""
    if second.get("seed") is not None:
        agrees = f"; second point (seed {second['seed']}) agrees: {second.get('agrees')}"
    text = (f"Evidence: {origin}; mode {result.mode}, backend {result.backend}, "
            f"seed {result.seed}{agrees}. {result.probability}")
    data = getattr(result, "data", None)
    if data is not None:  # the data level (Definitions 1-2) has its own random points
        second = data.second_point or {}
        text += (f" Data level: backend {data.backend}, seed {data.seed}"
                 + (f"; second point (seed {second['seed']}) agrees: {second.get('agrees')}"
                    if second.get("seed") is not None else "") + f". {data.probability}")
    return prose(text)


def model_blocks(env, model, result, origin: str, derivation: bool) -> list[dict]:
    """View blocks of ``.. cas-plugin-model::``: equations, verdict and the bound table.

    The verdict is shown at both levels: the paper's Taylor-coefficient test (Definition 4)
    and what sensor data can tell (Definition 2, a ``data_identifiability`` block), with the
    reasons where the two differ.  A stored result without a data level shows only the first.

    Parameters
    ----------
    env : sphinx.environment.BuildEnvironment
        Only its ``temp_data`` is used (equation numbers run across a page).
    model : ContactModel
    result : IdentifiabilityResult or None
    origin : str
        Where the result comes from (shown with the evidence).
    derivation : bool
        Add the Taylor coefficients, system (11), its solutions and the evidence.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.report.examples import example_model
    >>> from cas_plugin.sphinx.html_output import render_html
    >>> m = example_model("sq")
    >>> blocks = model_blocks(SimpleNamespace(temp_data={}), m, identifiability(m), "engine",
    ...                       derivation=False)
    >>> [b["kind"] for b in blocks]
    ['heading', 'paragraph', 'display', 'verdict', 'parameters', 'data_identifiability', 'bounds']
    >>> blocks[3]["verdict"], blocks[5]["verdict"]
    ('locally_identifiable', 'locally_identifiable')
    >>> page = render_html(blocks)
    >>> "Verdict: locally identifiable" in page, "Sensor data: locally identifiable" in page
    (True, True)
    """
    b = _view_builder(env)
    full = model_block(b, model, "a", "Model")
    if derivation:
        blocks = [full]
    else:  # the model's own equations only; the Taylor coefficients belong to the derivation
        blocks = [{"kind": "heading", "title": f"{model.name}: {model.title}" if model.title
                   else model.name},
                  prose(*model_intro(full)),
                  {"kind": "display", "d": full["equations"]}]
    if result is None:
        return blocks
    ident = identifiability_block(b, model, result, origin)
    if derivation:
        blocks += [ident, _evidence_paragraph(result, origin)]
    else:
        ident_params = {"kind": "parameters", "rows": ident["parameters"] + ident["quantities"]}
        blocks += [verdict_paragraph(result.verdict.value,
                                     identifiability_sentence(model.name, result)),
                   ident_params]
        if ident.get("data") is not None:  # what sensor data can tell (Definition 2)
            blocks.append(ident["data"])
    if ident.get("data") is None:
        blocks.append(prose(NO_DATA_NOTE))
    row = dict(result.bounds, nu=result.nu, nu_certificate=result.nu_certificate)
    blocks.append(bounds_block(f"Bounds of the number of equations for {model.name} "
                               "(paper Section 5, Table 1 columns)",
                               TABLE1_COLUMNS,
                               {model.name: {"ours": row, "paper": None}}))
    return blocks


NO_DATA_NOTE = ("The theorem base holds no data-level verdict for this result (it was stored by an "
                "older engine): only the Taylor-coefficient test is shown.")


def model_intro(block: dict) -> list:
    """A model's introduction as text and math parts: description, source, sensors, parameters."""
    parts = []
    if block["description"]:
        parts.append(block["description"] + " ")
    if block["source"]:
        parts.append(f"Source: {block['source']}. ")
    parts += ["Sensors ", block["sensors"], "; unknown parameters ", block["parameters"]]
    if block["known"]:
        parts.append(", of which known ")
        for i, k in enumerate(block["known"]):
            parts += ([", "] if i else []) + [k]
    parts.append(".")
    return parts


def verdict_paragraph(verdict: str, sentence: str) -> dict:
    """A ``verdict`` block: the verdict, then the sentence that explains it."""
    return {"kind": "verdict", "verdict": verdict, "text": sentence}


def theorem_blocks(env, model_a, model_b, result, origin: str, derivation: bool) -> list[dict]:
    """View blocks of ``.. cas-plugin-theorem::``: system (10), certificates or witness, verdict.

    The distinguishability block carries the data level (Definition 1) beside the coefficient
    test (Definition 3): per direction a certificate or a witness map with its proof, and the
    reasons where the two tests differ.

    The parameters are those of :func:`model_blocks`, with the two models and their
    :class:`~cas_plugin.engine.results.DistinguishabilityResult`; ``derivation`` adds both
    models (equations and Taylor coefficients) and the evidence.
    """
    b = _view_builder(env)
    blocks = []
    if derivation:
        blocks += [model_block(b, model_a, "a", "Model A"),
                   model_block(b, model_b, "b", "Model B")]
    block = distinguishability_block(b, model_a, model_b, result, origin)
    blocks.append(block)
    if block.get("data") is None:
        blocks.append(prose(NO_DATA_NOTE))
    row = dict(result.bounds, nu=result.nu, nu_certificate=result.nu_certificate)
    blocks.append(bounds_block(f"Bounds of the number of equations for {model_a.name} / "
                               f"{model_b.name} (paper Section 5, Table 2 columns)",
                               TABLE2_COLUMNS,
                               {f"{model_a.name} / {model_b.name}": {"ours": row,
                                                                   "paper": None}}))
    if derivation:
        blocks.append(_evidence_paragraph(result, origin))
    return blocks
