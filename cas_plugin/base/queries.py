"""Queries of the theorem base: the shipped base layered over the user base, by name or by content.

:class:`TheoremBase` is the read API (:meth:`~TheoremBase.entry`,
:meth:`~TheoremBase.verdict`, :meth:`~TheoremBase.identifiability`,
:meth:`~TheoremBase.distinguishability`) over one or more
:class:`~cas_plugin.base.store.Store` files.  Importing this module, opening a base and
querying it load neither SymPy nor the engine, so a query costs a dictionary look-up
and a JSON decode.

``ensure_identifiability`` / ``ensure_distinguishability`` look a model up by content
hash and, on a miss, compute it through the ``compute`` callable the base was opened
with (default :func:`cas_plugin.base.executors.compute_outcome`, imported on the first
miss), then store the outcome.

Layers
------
``TheoremBase.open()`` (no path) reads the *shipped* base
(:func:`~cas_plugin.base.store.shipped_base_path`, read-only) and, when it exists, the
*user* base (:func:`~cas_plugin.base.store.user_base_path`).  Look-ups try the shipped
base first.  Results that ``ensure_*`` has to compute are written to the user base,
created on first write; the shipped file is never written outside
``cas-plugin library build``.  ``TheoremBase.open(path)`` opens one file read-only,
where ``ensure_*`` raises :class:`~cas_plugin.errors.TheoremBaseError` on a miss;
``TheoremBase.open(path, writable=True)`` opens (or creates) one file for writing.
:meth:`TheoremBase.identifiability` and :meth:`TheoremBase.distinguishability` return a
result only for ``ok`` rows; :meth:`TheoremBase.entry` returns the row whatever its status.

Damaged rows
------------
A row that fails its checksum or contradicts its result JSON
(:class:`~cas_plugin.base.integrity.DamagedRowError`) is never returned.  A later layer
answers in its place when it has the row, with a warning (:attr:`TheoremBase.warnings`);
otherwise the query raises the error, which names the file, the table and the key.
``ensure_*`` computes a damaged row again and stores it (in the user base, replacing a
damaged row there), also with a warning.  Since the shipped base is read first, a damaged
user base never changes the answer for a shipped model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterator

from cas_plugin.base.keys import canonical_given, model_hash
from cas_plugin.base.records import model_record
from cas_plugin.base.store import DamagedRowError, Entry, Store, shipped_base_path, user_base_path
from cas_plugin.engine.results import DistinguishabilityResult, IdentifiabilityResult
from cas_plugin.errors import BudgetExceededError, ComputationError, TheoremBaseError

__all__ = ["Compute", "TheoremBase"]

Compute = Callable[..., dict]
"""``compute(model_a, model_b, given, budget) -> outcome``: what ``ensure_*`` runs on a miss.

``model_b`` is ``None`` for identifiability; the outcome is the plain mapping of
:func:`cas_plugin.base.outcome.run_payload`.
"""


_AGAIN = "computing it again"


def _default_compute(model_a, model_b, given, budget) -> dict:
    from cas_plugin.base.executors import compute_outcome  # the engine, on a miss only

    return compute_outcome(model_a, model_b, given, budget)


class TheoremBase:
    """Stored identifiability and distinguishability results, looked up in microseconds.

    Open it with :meth:`open` (shipped + user base, or one file) rather than the
    constructor.  Iterating yields model names.

    Attributes
    ----------
    engine_calls : int
        Engine computations this object performed in ``ensure_*`` (0 when every
        result came from the base).
    warnings : list of str
        What went wrong without stopping the query: a missing shipped base, a user base that
        cannot be written, a damaged row answered by another layer or computed again.
    on_warning : callable, optional
        Called with each warning as it is added (the command line prints it).

    Parameters
    ----------
    stores : list of Store
        The files read, in look-up order.
    write_path : path, optional
        Where ``ensure_*`` writes a miss (the file is created on the first write).
    write_store : Store, optional
        The writable store already open at ``write_path``.
    compute : callable, optional
        See :data:`Compute`; default :func:`cas_plugin.base.executors.compute_outcome`.

    Examples
    --------
    >>> import tempfile, os
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> d = tempfile.mkdtemp()
    >>> tb = TheoremBase.open(os.path.join(d, "tb.sqlite"), writable=True)
    >>> m = model_from_mapping({"name": "sq", "sensors": ["x"], "parameters": ["a"],
    ...                         "equations": ["a**2*x - 1"]})
    >>> tb.ensure_identifiability(m).verdict.value, tb.engine_calls
    ('locally_identifiable', 1)
    >>> tb.ensure_identifiability(m).solutions, tb.engine_calls
    (2, 1)
    >>> tb.identifiability("sq").verdict.value, tb.names()
    ('locally_identifiable', ['sq'])
    >>> tb.close()
    """

    def __init__(self, stores, write_path=None, write_store=None, compute: Compute | None = None):
        self._stores = list(stores)
        self._write_path = None if write_path is None else Path(write_path)
        self._write_store = write_store
        self._compute = _default_compute if compute is None else compute
        self.engine_calls = 0
        self.warnings: list[str] = []  # e.g. "no shipped theorem base" from layered()
        self.on_warning: Callable[[str], None] | None = None
        self._write_problem: str | None = None  # why the user base cannot be written, if so

    @classmethod
    def open(cls, path=None, *, writable: bool = False, user=True,
             compute: Compute | None = None) -> "TheoremBase":
        """Open a theorem base.

        Parameters
        ----------
        path : str or Path, optional
            ``None``: the shipped base, read-only, layered over the user base
            (see :meth:`layered`).  Otherwise this one file.
        writable : bool
            With ``path``: open for writing (created when missing) so ``ensure_*`` can store.
        user : bool or path
            With ``path=None``: also read (and write misses to) the user base, or to
            this file (see :meth:`layered`).
        compute : callable, optional
            What ``ensure_*`` runs on a miss (see :data:`Compute`).

        Raises
        ------
        TheoremBaseError
            The file is missing (read-only), truncated, foreign or corrupt.
        """
        if path is None:
            return cls.layered(user=user, compute=compute)
        store = Store(path, writable=writable)
        return cls([store], write_store=store if writable else None, compute=compute)

    @classmethod
    def layered(cls, shipped=None, user=True, compute: Compute | None = None) -> "TheoremBase":
        """The shipped base (read-only) with the user base behind it; misses go to the user base.

        A missing shipped base is tolerated only when a user base is used (a
        message in :attr:`warnings` says so); a corrupt one raises.  A user base that cannot
        be written is read only, and a corrupt or foreign one is skipped: shipped models still
        answer, :attr:`warnings` names the user base and ``ensure_*`` raises on a miss.

        Parameters
        ----------
        shipped : path, optional
            Default :func:`shipped_base_path`.
        user : bool or path
            ``True``: the user base at :func:`user_base_path`; a path: that file
            instead; ``False``: no user base (``ensure_*`` then raises on a miss).
            The user base is created on the first write.
        compute : callable, optional
            What ``ensure_*`` runs on a miss (see :data:`Compute`).
        """
        shipped = shipped_base_path() if shipped is None else Path(shipped)
        stores, warnings = [], []
        if shipped.exists() or user is False:
            stores.append(Store(shipped))
        else:
            warnings.append(f"{shipped}: no shipped theorem base; build it with "
                            "`cas-plugin library build`")
        write_path = write_store = problem = None
        if user is not False:
            write_path = user_base_path() if user is True else Path(user)
            if write_path.exists():
                write_store, problem = _open_user_base(write_path)
                if problem is not None:
                    warnings.append(f"{problem}; answering from the shipped theorem base "
                                    "(set $CAS_PLUGIN_USER_BASE to use another user base)")
                    if write_store is not None:
                        stores.append(write_store)  # read-only: its rows still answer
                    write_store = None
                else:
                    stores.append(write_store)
        tb = cls(stores, write_path=write_path, write_store=write_store, compute=compute)
        tb.warnings = warnings
        tb._write_problem = problem
        return tb

    # -- lifecycle ---------------------------------------------------------------------
    def close(self) -> None:
        """Close every file."""
        for store in self._stores:
            store.close()
        self._stores = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self) -> str:
        """``<TheoremBase path (N models, I identifiability, P pairs; engine version V), ...>``.

        Counts come from SQLite ``COUNT(*)`` (no rows are read or decoded).
        """
        if not self._stores:
            return "<TheoremBase closed>"
        parts = []
        for store in self._stores:
            try:
                count = lambda table: store._query(f"SELECT COUNT(*) FROM {table}")[0][0]
                version = store.meta().get("engine_version", "?")
                parts.append(f"{store.path} ({count('models')} models, "
                             f"{count('identifiability')} identifiability, "
                             f"{count('distinguishability')} pairs; engine version {version})")
            except Exception as exc:  # a repr must not raise (closed or damaged file)
                parts.append(f"{store.path} (unreadable: {type(exc).__name__})")
        writes = "" if self._write_path is None else f"; writes to {self._write_path}"
        return f"<TheoremBase {', '.join(parts)}{writes}>"

    def _warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)
            if self.on_warning is not None:
                self.on_warning(message)

    def _first(self, read, recover: str | None = None):
        """``read(store)`` of the first layer that answers (not ``None``), past damaged rows.

        A damaged row in one layer is passed over (with a warning) when a later layer answers;
        when none does the damage is raised, or with ``recover`` (``ensure_*``, which stores
        the row again; the text says how) warned about and ``None`` returned.
        """
        damage = None
        for store in self._stores:
            try:
                found = read(store)
            except DamagedRowError as exc:
                damage = damage or exc
                continue
            if found is not None:
                if damage is not None:
                    self._warn(f"{damage}; answered from {store.path}")
                return found
        if damage is not None:
            if not recover:
                raise damage
            self._warn(f"{damage}; {recover}")
        return None

    @property
    def paths(self) -> list[Path]:
        """The files read, in look-up order."""
        return [s.path for s in self._stores]

    # -- names -------------------------------------------------------------------------
    def names(self) -> list[str]:
        """Model names of every layer (first layer first, then new names of later layers)."""
        seen, out = set(), []
        for store in self._stores:
            for name in store.names():
                if name not in seen:
                    seen.add(name)
                    out.append(name)
        return out

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __contains__(self, name) -> bool:
        return self._find_model(name) is not None

    def condition_names(self) -> list[str]:
        """Names of the stored given conditions (e.g. ``paper-ex4-known-angle``)."""
        return sorted({n for s in self._stores for n in s.condition_names()})

    def _find_model(self, name, recover: str | None = None):
        def read(store):
            digest = store.hash_of(name)
            return None if digest is None else (store, digest)

        return self._first(read, recover)

    def model_info(self, name: str) -> dict:
        """The stored facts about a model: name, hash, path, title, sensors, angles, parameters,
        text (the model file), origin and the base file it came from.

        Raises
        ------
        KeyError
            No model of that name.
        """
        def read(store):
            info = store.model_info(name)
            return None if info is None else {**info, "base": str(store.path)}

        info = self._first(read)
        if info is None:
            raise KeyError(self._unknown(name))
        return info

    def condition(self, name: str) -> dict | None:
        """A stored given condition by name, or ``None``."""
        return self._first(lambda store: store.condition(name))

    def _unknown(self, name) -> str:
        names = self.names()
        shown = ", ".join(names[:12]) + (" ..." if len(names) > 12 else "")
        where = ", ".join(str(p) for p in self.paths) or "no base"
        return f"no model named {name!r} in {where} (models: {shown or 'none'})"

    # -- reads -------------------------------------------------------------------------
    def entry(self, a: str, b: str | None = None, given=None) -> Entry | None:
        """The stored row for model ``a`` (identifiability) or the pair ``a, b``, any status.

        ``None`` when the names are known but nothing is stored for them.

        Raises
        ------
        KeyError
            A name is not in the base.
        """
        found_a = self._find_model(a)
        if found_a is None:
            raise KeyError(self._unknown(a))
        if b is None:
            return self._ident_entry(found_a[1], a)
        found_b = self._find_model(b)
        if found_b is None:
            raise KeyError(self._unknown(b))
        return self._pair_entry(found_a[1], found_b[1], canonical_given(given), a, b)

    def _ident_entry(self, digest, name, recover: str | None = None):
        return self._first(lambda store: store.identifiability_row(digest, name), recover)

    def _pair_entry(self, ha, hb, given, a, b, recover: str | None = None):
        return self._first(lambda store: store.pair_row(ha, hb, given, a, b), recover)

    def verdict(self, a: str, b: str | None = None, given=None) -> str | None:
        """Just the stored verdict of ``a`` (or of the pair ``a, b``): the fastest query.

        Returns the verdict's value (``"globally_identifiable"``, ``"distinguishable"`` ...),
        ``"inconclusive"`` for a row whose budget ran out, ``None`` when nothing usable is
        stored (missing, skipped or failed).

        Raises
        ------
        KeyError
            A name is not in the base.
        """
        hashes = []
        for name in (a, b) if b is not None else (a,):
            found = self._find_model(name)
            if found is None:
                raise KeyError(self._unknown(name))
            hashes.append(found[1])
        key = canonical_given(given) if b is not None else ""
        row = self._first(lambda store: store.verdict_of(*hashes, given=key))
        if row is not None:
            return row[1] if row[0] in ("ok", "inconclusive") else None
        return None

    def identifiability(self, name: str) -> IdentifiabilityResult | None:
        """The stored identifiability of model ``name`` (``None`` if not stored or not ``ok``).

        Raises
        ------
        KeyError
            No model of that name.
        """
        row = self.entry(name)
        return None if row is None else row.result()

    def distinguishability(self, a: str, b: str, given=None) -> DistinguishabilityResult | None:
        """The stored distinguishability of the unordered pair ``a, b``.

        The result is returned in the order it was computed: check ``.model_a``.
        ``None`` when the pair is not stored or its row is not ``ok`` (see :meth:`entry`).

        Raises
        ------
        KeyError
            A name is not in the base.
        """
        row = self.entry(a, b, given)
        return None if row is None else row.result()

    # -- ensure (compute on a miss) --------------------------------------------------
    def _target(self) -> Store:
        if self._write_store is not None:
            return self._write_store
        if self._write_problem is not None:
            raise TheoremBaseError(f"{self._write_problem}: the result cannot be stored; "
                                   "set $CAS_PLUGIN_USER_BASE to a writable file")
        if self._write_path is None:
            raise TheoremBaseError(
                "the result is not in this read-only theorem base; open it with "
                "TheoremBase.open(path, writable=True) or use TheoremBase.open() (shipped base "
                "plus user base) to compute and store it",
                path=self._stores[0].path if self._stores else None)
        self._write_store = Store(self._write_path, writable=True)
        self._stores.append(self._write_store)
        return self._write_store

    def ensure_identifiability(self, model, budget: float | None = None) -> IdentifiabilityResult:
        """The identifiability of ``model``: looked up by content hash, else computed and stored.

        Parameters
        ----------
        model : ContactModel
        budget : float, optional
            Seconds allowed; the computation then runs in a separate process that is
            killed when the budget is exceeded.  Default: compute in this process.

        Raises
        ------
        BudgetExceededError
            The budget (now or when the stored row was built) ran out.
        ComputationError
            The stored row records an engine failure.
        TheoremBaseError
            A miss on a read-only base opened with an explicit path.
        """
        digest = model_hash(model)
        row = self._ident_entry(digest, model.name, recover=_AGAIN)
        if row is None or _retry(row, budget):
            target = self._target()
            record = model_record(model)
            outcome = self._compute(model, None, "", budget)
            self.engine_calls += 1
            target.put_model(**record.index_fields(), origin="ensure")
            target.put_identifiability(digest, model.name, outcome)
            row = target.identifiability_row(digest, model.name)
        elif self._write_store is not None and \
                self._find_model(model.name, "indexing the name again") is None:
            # same mathematics under a new name: index the name so later look-ups by name work
            self._write_store.put_model(**model_record(model).index_fields(), origin="ensure")
        return _result_or_raise(row)

    def ensure_distinguishability(self, model_a, model_b, given=None,
                                  budget: float | None = None) -> DistinguishabilityResult:
        """The distinguishability of two models: looked up by content hashes, else computed.

        A pair stored as ``(b, a)`` is returned as stored (check ``.model_a``).  The
        parameters and exceptions are those of :meth:`ensure_identifiability`; ``given``
        is as for :func:`cas_plugin.engine.distinguishability.distinguishability`.
        """
        ha, hb, g = model_hash(model_a), model_hash(model_b), canonical_given(given)
        row = self._pair_entry(ha, hb, g, model_a.name, model_b.name, recover=_AGAIN)
        if row is None or _retry(row, budget):
            target = self._target()
            ra, rb = model_record(model_a), model_record(model_b)
            outcome = self._compute(model_a, model_b, g, budget)
            self.engine_calls += 1
            for rec in (ra, rb):  # the row refers to both hashes: index both in its file
                if _stored_hash(target, rec.name) != rec.digest:
                    target.put_model(**rec.index_fields(), origin="ensure")
            target.put_pair(ha, hb, g, model_a.name, model_b.name, outcome)
            row = target.pair_row(ha, hb, g, model_a.name, model_b.name)
        return _result_or_raise(row)


def _open_user_base(path: Path):
    """``(store, problem)``: the user base opened for writing, else read-only, else neither.

    A user base that cannot be written (permissions, a read-only folder) is read when it can
    be; a corrupt or foreign one is skipped.  ``problem`` is the message, or None.
    """
    try:
        return Store(path, writable=True), None
    except TheoremBaseError as exc:
        problem = f"user theorem base {exc}"
    try:
        return Store(path), problem
    except TheoremBaseError as exc:
        return None, f"user theorem base {exc}"


def _stored_hash(store: Store, name: str):
    """The hash ``store`` indexes ``name`` under; ``None`` for a damaged row (it is replaced)."""
    try:
        return store.hash_of(name)
    except DamagedRowError:
        return None


def _retry(row: Entry, budget) -> bool:
    """Recompute a budget-exceeded row when a larger (or no) budget is offered.

    A row stored without its budget (older bases) ran for at most its ``seconds``: that is
    the budget it had, so a larger one still retries it.
    """
    if row.status != "inconclusive":
        return False
    spent = row.budget if row.budget is not None else row.seconds
    return budget is None or (spent is not None and budget > spent)


def _result_or_raise(row: Entry):
    if row.status == "ok":
        return row.result()
    what = row.a if row.b is None else f"{row.a} vs {row.b}"
    if row.status == "inconclusive":
        raise BudgetExceededError(f"{what}: {row.reason}", budget=row.budget)
    raise ComputationError(f"{what}: {row.status}: {row.reason}")
