"""What identifies a stored result: the computation settings, model hashes, given conditions.

Every row of the theorem base is keyed by content, not by name: the SHA-256 of a
model's canonical text together with :data:`SETTINGS` (:func:`model_hash`), and for
a pair the canonical text of the given condition (:func:`canonical_given`).  This
module is the bottom of :mod:`cas_plugin.base`: the store, the queries, the records
and the workers all use it, and it imports nothing but the standard library.
"""

from __future__ import annotations

import hashlib
import json
import re
from typing import Mapping

__all__ = [
    "BACKEND",
    "DEFAULT_BUDGET",
    "ENGINE_VERSION",
    "MAX_ORDER",
    "SEED",
    "SETTINGS",
    "canonical_given",
    "model_hash",
    "normalize_result_json",
    "rename_models",
    "reverse_given",
]

ENGINE_VERSION = 14
"""Integer version of the engine's results; bump it when a change alters any result."""

# Computation settings of every stored result (also recorded in the meta table).
SEED = 0
BACKEND = "auto"
MAX_ORDER = 10

# The time limit of one computation: not a setting of the results (a retry may raise it).
DEFAULT_BUDGET = 30.0
"""Seconds one test may take before its worker is killed (``--budget``).

Most tests of the catalogue take well under 3 s; a test still running after 30 s
is, with the current engine, one of the multi-contact spatial pairs that do not
finish within minutes either.  Its row says so, and a later build with a larger
``--budget`` retries exactly those rows.
"""

SETTINGS = f"engine_version={ENGINE_VERSION}\nseed={SEED}\nbackend={BACKEND}\nmax_order={MAX_ORDER}"
"""What, besides the model, decides a result; part of every content hash."""


def model_hash(model) -> str:
    """SHA-256 of the model's canonical text and :data:`SETTINGS`.

    Names, titles and file paths do not enter, so renaming changes nothing;
    the expanded equations, constraints, sensor roles, parameters, known
    parameters and quantities do.  The text is built from SymPy's ``srepr``, which
    does not depend on ``PYTHONHASHSEED``.

    Examples
    --------
    >>> from cas_plugin.model.contact_model import model_from_mapping
    >>> m = {"name": "a", "sensors": ["x"], "parameters": ["p"], "equations": ["p*x - 1"]}
    >>> h = model_hash(model_from_mapping(m))
    >>> len(h), h == model_hash(model_from_mapping({**m, "name": "renamed"}))
    (64, True)
    >>> h == model_hash(model_from_mapping({**m, "equations": ["p*x - 2"]}))
    False
    """
    # the settings every stored result is computed with are part of the key too
    text = f"cas-plugin model\n{SETTINGS}\n{model.canonical_text()}"
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def canonical_given(given) -> str:
    """Canonical text of a given condition: ``"p3=q3,p4=q4"`` with sorted, stripped items.

    Accepts ``None``, a mapping ``{a_param: b_param}`` or the command-line text.

    Examples
    --------
    >>> canonical_given({"p4": "q4", "p3": "q3"})
    'p3=q3,p4=q4'
    >>> canonical_given(" p4 = q4, p3=q3 ")
    'p3=q3,p4=q4'
    >>> canonical_given(None)
    ''
    """
    return ",".join(f"{a}={b}" for a, b in sorted(_given_items(given)))


def _given_items(given) -> list[tuple[str, str]]:
    if not given:
        return []
    if isinstance(given, Mapping):
        return [(str(a).strip(), str(b).strip()) for a, b in given.items()]
    items = []
    for part in str(given).split(","):
        if part.strip():
            left, _, right = part.partition("=")
            items.append((left.strip(), right.strip()))
    return items


def reverse_given(text: str) -> str:
    """The given condition seen from the other model: ``"p3=q3"`` becomes ``"q3=p3"``.

    >>> reverse_given("p3=q3,p4=q5")
    'q3=p3,q5=p4'
    """
    return canonical_given({b: a for a, b in _given_items(text)})


def normalize_result_json(text: str) -> tuple[str, float | None]:
    """Split a result's JSON into deterministic JSON (sorted keys, no ``seconds``) and seconds.

    Examples
    --------
    >>> normalize_result_json('{"seconds": 1.5, "b": 1, "a": [2]}')
    ('{"a":[2],"b":1}', 1.5)
    """
    data = json.loads(text)
    seconds = data.pop("seconds", None)
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False), seconds


def rename_models(data, names: dict):
    """Result data (plain JSON data) with each model name of ``names`` replaced by its value
    wherever it stands as a whole name: ``paper-C`` is not a part of ``paper-Cprime``, nor
    ``task.a`` of ``task.a.b``; a full stop after a name is punctuation.

    Rows are keyed by content (:func:`model_hash`), so one computed under some names is
    read under others (a remedy's twin of another task's state), whose notes must name them.

    >>> rename_models({"notes": ["paths of a-ft fit a-ftx", "a-ft.b", "not a-ft."]}, {"a-ft": "z"})
    {'notes': ['paths of z fit a-ftx', 'a-ft.b', 'not z.']}
    """
    names = {old: new for old, new in names.items() if old and new and old != new}
    if not names:
        return data
    pattern = re.compile(r"(?<![A-Za-z0-9_.\-])(" + "|".join(
        re.escape(n) for n in sorted(names, key=len, reverse=True)) + r")(?![A-Za-z0-9_\-]|\.\w)")

    def walk(x):
        if isinstance(x, str):
            return pattern.sub(lambda m: names[m.group(1)], x)
        if isinstance(x, list):
            return [walk(v) for v in x]
        if isinstance(x, dict):
            return {k: walk(v) for k, v in x.items()}
        return x

    return walk(data)
