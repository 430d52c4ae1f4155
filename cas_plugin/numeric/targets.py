"""What to check: models and pairs of the library, named on the command line or all of them.

Names are model names (``paper-A``), file stems (``A``), given-condition names
(``paper-ex4-known-angle``) or paths to model / given-condition files; pairs
follow the theorem base's rule (every two models on the same sensor set).
"""

from __future__ import annotations

from itertools import combinations
from pathlib import Path
from typing import Sequence

from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import ContactModel, load_model
from cas_plugin.model.yaml_text import read_yaml
from cas_plugin.paths import ROOT, library_dir

__all__ = [
    "library_targets",
]


def library_targets(names: Sequence[str] = (), *, all_models: bool = False, pairs: bool = True,
                    given: str | None = None):
    """Models and pairs to check: ``(models, [(a, b, given), ...])``.

    ``names`` are model names (``paper-A``), file stems (``A``), given-condition
    names (``paper-ex4-known-angle``) or paths to model / given-condition files.
    With ``all_models`` every model of the library (paper + catalogue) and every
    given condition is included.  Pairs (unless ``pairs`` is false): every two
    models on the same sensor set (the theorem base's rule), the given conditions
    and, for exactly two models, the pair under ``given``.  A named given
    condition is checked as a pair even with ``pairs`` false.

    Examples
    --------
    >>> models, pairs = library_targets(["A", "paper-B"])
    >>> [m.name for m in models], [(a.name, b.name, g) for a, b, g in pairs]
    (['paper-A', 'paper-B'], [('paper-A', 'paper-B', None)])
    """
    from cas_plugin.base.records import discover

    catalogue = discover()
    records = {m.name: m for m in catalogue.models}
    stems = {}
    for m in catalogue.models:
        stems.setdefault(Path(m.path).stem, m.name)
    conditions = {c.name: (c.model_a, c.model_b, c.given) for c in catalogue.conditions}
    loaded: dict[str, ContactModel] = {}

    def model(name):
        if name not in loaded:
            loaded[name] = load_model(_resolve(records[name].path))
        return loaded[name]

    chosen, wanted = [], []
    if all_models:
        chosen = [model(n) for n in records]
        wanted = list(conditions.values()) if pairs else []
    for n in names:
        if _looks_like_path(n):
            kind, item = _load_path(n, records, model)
            (chosen if kind == "model" else wanted).append(item)
        elif n in records or n in stems:
            chosen.append(model(records[n].name if n in records else stems[n]))
        elif n in conditions:
            wanted.append(conditions[n])
        else:
            shown = ", ".join(sorted(records)[:15])
            raise ModelError("unknown model name", field="NAME", value=n,
                             hint=f"use a model name, file stem or path (models: {shown} ...)")
    pair_list = []
    for a_name, b_name, g in wanted:
        for side in (a_name, b_name):
            if side not in records and side not in {m.name for m in chosen}:
                raise ModelError("the given condition names an unknown model", field="models",
                                 value=side)
        by_name = {m.name: m for m in chosen}
        a, b = (by_name.get(x) or model(x) for x in (a_name, b_name))
        pair_list.append((a, b, g))
    unique = list({m.name: m for m in chosen}.values())
    plain = []
    if pairs:
        for a, b in combinations(unique, 2):
            if set(a.sensors) == set(b.sensors) and set(a.angles) == set(b.angles):
                plain.append((a, b, given if len(unique) == 2 else None))
    if not unique and not pair_list:
        raise ModelError("nothing to check", field="NAME",
                         hint="name models (e.g. paper-A or library/paper/A.yaml) or use --all")
    return unique, plain + pair_list


def _load_path(name, records, model):
    """A model or a given condition ``(a, b, given)`` from a file given on the command line."""
    path = Path(name)
    data = read_yaml(path, "the file")
    if isinstance(data, dict) and "equations" in data:
        hit = next((n for n, r in records.items() if _resolve(r.path) == path.resolve()), None)
        return "model", (model(hit) if hit else load_model(path))
    if isinstance(data, dict) and "models" in data and "given" in data:
        pair, given = data["models"], data["given"]
        if not (isinstance(pair, list) and len(pair) == 2 and all(p in records for p in pair)):
            raise ModelError("must list two model names of the library", path=path,
                             field="models", value=pair, hint=f"models: {', '.join(records)}")
        if not isinstance(given, dict) or not given:
            raise ModelError("must map parameters of the first model to the second", path=path,
                             field="given", value=given, hint="e.g. given: {p3: q3}")
        return "condition", (pair[0], pair[1], ",".join(f"{k}={v}" for k, v in given.items()))
    raise ModelError("neither a model file (no 'equations') nor a given condition", path=path)


def _looks_like_path(name: str) -> bool:
    return name.endswith((".yaml", ".yml")) or "/" in name or "\\" in name


def _resolve(path) -> Path:
    """A file from its shown path (:func:`cas_plugin.paths.display_path`): ``library/...`` is in
    the library wherever it is installed, other relative paths are relative to the checkout."""
    p = Path(path)
    if not p.is_absolute():
        p = library_dir().joinpath(*p.parts[1:]) if p.parts[:1] == ("library",) else ROOT / p
    return p.resolve()

