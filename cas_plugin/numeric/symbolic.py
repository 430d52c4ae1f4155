"""The symbolic verdicts to compare with: the theorem base when it holds the same model, else the engine.

The base is used only when it holds the same model (content hash, not just the
name) at the base's seed; a base entry recording a budget overrun or failure is
passed on as "no symbolic verdict" rather than re-running the engine unbidden.
"""

from __future__ import annotations

from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult
from cas_plugin.errors import ComputationError, TheoremBaseError
from cas_plugin.model.contact_model import ContactModel

__all__ = [
    "open_base",
    "symbolic_distinguishability",
    "symbolic_identifiability",
]


def open_base(path=None):
    """The theorem base (shipped + user, or the file ``path``), or None when unavailable."""
    try:
        from cas_plugin.base.queries import TheoremBase

        return TheoremBase.open(path) if path is not None else TheoremBase.open()
    except (ImportError, TheoremBaseError, OSError):
        if path is not None:
            raise
        return None


def _stored_hash_matches(tb, model: ContactModel) -> bool:
    """The base holds the same mathematics under this name (content hash, not just the name)."""
    from cas_plugin.base.keys import model_hash

    try:
        return tb.model_info(model.name).get("hash") == model_hash(model)
    except KeyError:
        return False


def _stored(tb, seed, models, *names_and_given):
    """``(result, source)`` from the base, ``(None, reason)`` for a stored non-result, else None."""
    if tb is None or seed != _base_seed() or not all(_stored_hash_matches(tb, m) for m in models):
        return None
    try:
        entry = tb.entry(*names_and_given)
    except (KeyError, TheoremBaseError):
        return None
    if entry is None or entry.status == "skipped":
        return None
    if entry.status != "ok":
        # the builder already spent its budget on this: do not re-run the engine unbidden
        return None, f"theorem-base ({entry.status}: {entry.reason})"
    return entry.result(), "theorem-base"


def symbolic_identifiability(model: ContactModel, *, seed: int = 0, use_base: bool = True,
                             base=None) -> tuple[IdentifiabilityResult | None, str]:
    """The symbolic identifiability of ``model`` and where it came from.

    ``(result, "theorem-base")`` when the base holds the same model (content
    hash) at the base's seed; ``(None, "theorem-base (inconclusive: ...)")``
    when the base records that the engine ran out of budget or failed on it;
    otherwise the engine's ``(result, "engine")`` (``(None, "engine (failed:
    ...)")`` if it raises a computation error).

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> result, source = symbolic_identifiability(m, use_base=False)
    >>> result.solutions, source
    (2, 'engine')
    """
    tb = (base or open_base()) if use_base else None
    stored = _stored(tb, seed, [model], model.name)
    if stored is not None:
        return stored
    from cas_plugin.engine.identifiability import identifiability

    try:
        return identifiability(model, seed=seed), "engine"
    except ComputationError as exc:
        return None, f"engine (failed: {exc})"


def symbolic_distinguishability(model_a: ContactModel, model_b: ContactModel, *, given=None,
                                seed: int = 0, use_base: bool = True, base=None
                                ) -> tuple[DistinguishabilityResult | None, str]:
    """The symbolic distinguishability of a pair and where it came from (as above).

    A pair stored in the base as ``(b, a)`` is returned as stored: check ``model_a``.
    """
    tb = (base or open_base()) if use_base else None
    stored = _stored(tb, seed, [model_a, model_b], model_a.name, model_b.name, given or None)
    if stored is not None:
        return stored
    from cas_plugin.engine.distinguishability import distinguishability

    try:
        return distinguishability(model_a, model_b, given=given, seed=seed), "engine"
    except ComputationError as exc:
        return None, f"engine (failed: {exc})"


def _base_seed() -> int:
    try:
        from cas_plugin.base.keys import SEED
    except ImportError:
        return 0
    return SEED

