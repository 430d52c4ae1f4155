"""Record bases shared by the numeric results: the settings of a run, and a pair of models.

Both are keyword-only dataclass bases (:class:`~cas_plugin.engine.results.Record`
gives them ``to_dict``/``from_dict``/JSON); their fields come first in
``to_dict`` but JSON output sorts keys, so it does not depend on the order.
"""

from __future__ import annotations

from dataclasses import dataclass

from cas_plugin.engine.results import Record

__all__ = [
    "ModelPair",
    "RunSettings",
    "pair_subject",
]


def pair_subject(model_a: str, model_b: str, given=None) -> str:
    """The name of a pair in findings and summaries: ``"a vs b"``, maybe ``" given p3=q3"``.

    Examples
    --------
    >>> pair_subject("paper-A", "paper-B"), pair_subject("a", "b", {"p3": "q3", "p4": "q4"})
    ('paper-A vs paper-B', 'a vs b given p3=q3,p4=q4')
    """
    return f"{model_a} vs {model_b}" + (
        " given " + ",".join(f"{k}={v}" for k, v in given.items()) if given else "")


@dataclass(frozen=True, kw_only=True)
class RunSettings(Record):
    """What reproduces a numeric run (path length, starts, seed), and how long it took."""

    path_length: int
    starts: int
    seed: int
    seconds: float = 0.0


@dataclass(frozen=True, kw_only=True)
class ModelPair(Record):
    """Two models by name, and the known equal parameters ``given`` (first model's -> second's)."""

    model_a: str
    model_b: str
    given: dict[str, str]

    @property
    def subject(self) -> str:
        """The pair's name: :func:`pair_subject` of the two models and ``given``."""
        return pair_subject(self.model_a, self.model_b, self.given)
