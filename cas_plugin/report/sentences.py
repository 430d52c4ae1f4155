"""Verdicts in words: identifiability and distinguishability at both levels.

The coefficient tests (the paper's Definitions 3-4) and what sensor data can
tell (Definitions 1-2), with the reasons where the two differ.
"""

from __future__ import annotations

from cas_plugin.report.escape import verdict_words

__all__ = [
    "count_words",
    "data_distinguishability_sentence",
    "data_identifiability_sentence",
    "distinguishability_sentence",
    "identifiability_sentence",
]


def count_words(n, noun: str) -> str:
    """``n`` and ``noun`` in the plural unless ``n`` is 1: ``2 solutions``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _agreement(text: str, d) -> str:
    """``text`` ended by whether the data level ``d`` agrees with the coefficient test."""
    if d.agrees is False and d.reasons:
        return text + ". Where the two tests differ: " + "; ".join(d.reasons) + "."
    if d.agrees:
        return text + "; the two tests agree."
    return text + "."


def identifiability_sentence(name: str, r, data: bool = True) -> str:
    """The verdict of an identifiability result in words: the coefficient test (Definition 4)
    and, with ``data``, what sensor data can tell (Definition 2) with the reasons they differ.

    Examples
    --------
    >>> from cas_plugin.engine.identifiability import identifiability
    >>> from cas_plugin.report.examples import example_model
    >>> m = example_model("sq")
    >>> print(identifiability_sentence("sq", identifiability(m), data=False))
    sq is locally identifiable: (11) has 2 solutions for p, found with nu = 1 equations up to order 0.
    """
    if r.dimension > 0:
        text = (f"{name} is {verdict_words(r.verdict)}: the solutions of (11) form a set of "
                f"dimension {r.dimension} (free: {', '.join(r.free_parameters)}).")
    else:
        text = (f"{name} is {verdict_words(r.verdict)}: (11) has {r.solutions} solution"
                f"{'s' if r.solutions != 1 else ''} for p, found with nu = {r.nu} equations up "
                f"to order {r.order}.")
    extra = data_identifiability_sentence(name, r) if data else ""
    return f"{text} {extra}" if extra else text


def data_identifiability_sentence(name: str, r) -> str:
    """What sensor data can tell (Definition 2), in one or two sentences ("" without data)."""
    d = getattr(r, "data", None)
    if d is None:
        return ""
    if d.dimension is None:
        text = f"From sensor data (Definition 2) the test could not decide for {name}"
    elif d.dimension > 0:
        text = (f"From sensor data (Definition 2), {name} is {verdict_words(d.verdict)}: the "
                f"parameters that fit every sensor path form a set of dimension {d.dimension}")
    else:
        text = (f"From sensor data (Definition 2), {name} is {verdict_words(d.verdict)}: "
                f"{count_words(d.solutions, 'solution')} fit every sensor path")
    return _agreement(text, d)


def distinguishability_sentence(a: str, b: str, r, data: bool = True) -> str:
    """The verdict of a distinguishability result in words: the coefficient test
    (Definition 3) and, with ``data``, what sensor data can tell (Definition 1)."""
    text = f"{a} and {b} are {verdict_words(r.verdict)}"
    if r.verdict.value == "distinguishable":
        text += (f": a contradiction appears at Taylor order {r.order}"
                 + (f" (nu = {r.nu} at uniform strength, {r.nu_generic} at a generic point)"
                    if r.nu is not None else f" (nu = {r.nu_generic} at a generic point)"))
    elif r.witness:
        text += ": a parameter map that fits for every parameter value was proved"
    text += "."
    extra = data_distinguishability_sentence(r) if data else ""
    return f"{text} {extra}" if extra else text


def data_distinguishability_sentence(r) -> str:
    """What sensor data can tell about a pair (Definition 1), in words ("" without data)."""
    d = getattr(r, "data", None)
    if d is None:
        return ""
    text = f"From sensor data (Definition 1) they are {verdict_words(d.verdict)}"
    return _agreement(text, d)
