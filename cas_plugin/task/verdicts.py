"""Where task verdicts come from: the theorem base, computing and caching what is missing.

This is the one place that talks to the theorem base (:mod:`cas_plugin.base.queries`).
A verdict is looked up by model name when the stored hash under that name is the
model's own (a dictionary look-up, no hashing of sympy expressions per pair); otherwise
``ensure_*`` looks it up by content hash and, on a miss, runs the engine and
stores the result in the user base, so a second analysis needs no engine call.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from cas_plugin.base.keys import DEFAULT_BUDGET, model_hash
from cas_plugin.errors import BudgetExceededError, ComputationError

__all__ = ["DEFAULT_BUDGET", "Outcome", "VerdictSource", "open_base"]



@dataclass(frozen=True)
class Outcome:
    """A verdict request's outcome.

    Attributes
    ----------
    status : str
        ``ok`` (``data`` holds the engine result), ``inconclusive`` (the budget ran
        out) or ``error`` (the engine failed; ``reason`` says how).
    data : dict or None
        The result's ``to_dict()`` form (an
        :class:`~cas_plugin.engine.results.IdentifiabilityResult` or
        :class:`~cas_plugin.engine.results.DistinguishabilityResult`); read straight from the
        base's JSON, since reviving dataclasses costs more than the look-up.
    reason : str or None
    computed : bool
        Whether the engine ran for it now (a miss in the base).
    """

    status: str
    data: dict | None = None
    reason: str | None = None
    computed: bool = False


def open_base(user_path=None):
    """The shipped theorem base with a writable user base behind it.

    ``user_path`` replaces the user base location (default
    :func:`cas_plugin.base.store.user_base_path`, ``$CAS_PLUGIN_USER_BASE``).
    """
    from cas_plugin.base.queries import TheoremBase
    from cas_plugin.base.store import Store, shipped_base_path

    if user_path is None:
        return TheoremBase.open()
    stores = []
    shipped = shipped_base_path()
    if shipped.exists():
        stores.append(Store(shipped))
    user = Store(Path(os.fspath(user_path)), writable=True)
    return TheoremBase(stores + [user], write_path=user.path, write_store=user)


class VerdictSource:
    """Identifiability and distinguishability verdicts for task analysis.

    Parameters
    ----------
    base : TheoremBase, optional
        Default: :func:`open_base` (shipped base + user base).
    budget : float or None
        Seconds per engine computation, run in a killable worker; ``None`` computes in
        this process without a limit.

    Examples
    --------
    >>> import tempfile, os
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> src = VerdictSource(open_base(os.path.join(tempfile.mkdtemp(), "u.sqlite")), budget=None)
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> src.identifiability(m).data["verdict"], src.engine_calls
    ('locally_identifiable', 1)
    >>> src.identifiability(m).computed, src.engine_calls
    (False, 1)
    """

    def __init__(self, base=None, budget: float | None = DEFAULT_BUDGET):
        self.base = open_base() if base is None else base
        self.budget = budget
        self._digests: dict[int, tuple[object, str]] = {}
        self._indexed_ok: dict[int, bool] = {}

    @property
    def engine_calls(self) -> int:
        """Engine computations performed so far (0 when everything came from the base)."""
        return self.base.engine_calls

    @property
    def paths(self) -> list[str]:
        """The base files read."""
        return [str(p) for p in self.base.paths]

    def digest(self, model) -> str:
        """The model's content hash (computed once per model object)."""
        key = id(model)
        if key not in self._digests:
            self._digests[key] = (model, model_hash(model))  # keep the model alive: id stays valid
        return self._digests[key][1]

    def _indexed(self, model) -> bool:
        """Whether the base's entry under ``model.name`` is this very model (same hash)."""
        key = id(model)
        if not self._indexed_ok.get(key):
            try:
                found = self.base.model_info(model.name).get("hash") == self.digest(model)
            except KeyError:
                found = False
            self._indexed_ok[key] = found
        return self._indexed_ok[key]

    def identifiability(self, model) -> Outcome:
        """Definition 4 for ``model``."""
        if self._indexed(model):
            row = self.base.entry(model.name)
            if row is not None and row.status == "ok":
                return Outcome("ok", row.data())
        return self._ensure(model, lambda: self.base.ensure_identifiability(
            model, budget=self.budget))

    def distinguishability(self, model_a, model_b, given=None) -> Outcome:
        """Definition 3 for the pair (``given`` maps parameters of A to equal ones of B)."""
        if self._indexed(model_a) and self._indexed(model_b):
            row = self.base.entry(model_a.name, model_b.name, given)
            if row is not None and row.status == "ok":
                return Outcome("ok", row.data())
        return self._ensure(model_a, lambda: self.base.ensure_distinguishability(
            model_a, model_b, given=given, budget=self.budget), model_b)

    def _ensure(self, model, call, other=None) -> Outcome:
        before = self.engine_calls
        try:
            result = call()
        except BudgetExceededError as exc:
            return Outcome("inconclusive", None, str(exc), self.engine_calls > before)
        except ComputationError as exc:
            return Outcome("error", None, str(exc), self.engine_calls > before)
        for m in (model, other):  # the name may now be indexed
            if m is not None:
                self._indexed_ok.pop(id(m), None)
        return Outcome("ok", result.to_dict(), None, self.engine_calls > before)
