"""Model files as the theorem base handles them: records with their content hash, and discovery.

A :class:`ModelRecord` is a model reduced to plain data: its file text (from which a
worker rebuilds it), its content hash (:func:`cas_plugin.base.keys.model_hash`) and the
index fields of its row.  :func:`discover` reads the model files of a library (paper
models, the principal-contact catalogue, given-condition files) into a
:class:`Catalogue`; a file whose text is already stored is not parsed again, so an
up-to-date library is checked without loading SymPy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from cas_plugin.base.keys import canonical_given, model_hash
from cas_plugin.errors import ModelError
from cas_plugin.paths import display_path, library_dir, read_text

__all__ = [
    "Catalogue",
    "ConditionRecord",
    "ModelRecord",
    "default_model_paths",
    "discover",
    "model_record",
]


def default_model_paths() -> list[Path]:
    """The model directories of the shipped library that exist: paper models, then the catalogue.

    Examples
    --------
    >>> [p.name for p in default_model_paths()][:1]
    ['paper']
    """
    lib = library_dir()
    return [p for p in (lib / "paper", lib / "principal_contacts") if p.is_dir()]


@dataclass(frozen=True)
class ModelRecord:
    """A model as the builder handles it: its file text (what workers rebuild it from) and hash."""

    name: str
    path: str | None
    text: str
    digest: str
    title: str
    sensors: tuple[str, ...]
    angles: tuple[str, ...]
    parameters: tuple[str, ...]

    def index_fields(self) -> dict:
        """Keyword arguments of :meth:`cas_plugin.base.store.Store.put_model` (no origin)."""
        return {"name": self.name, "digest": self.digest, "path": self.path, "title": self.title,
                "sensors": self.sensors, "angles": self.angles, "parameters": self.parameters,
                "text": self.text}

    def payload(self) -> dict:
        return {"name": self.name, "path": self.path, "text": self.text, "hash": self.digest}


@dataclass(frozen=True)
class ConditionRecord:
    """A given-condition file: the pair ``model_a, model_b`` analysed with ``given``."""

    name: str
    path: str | None
    model_a: str
    model_b: str
    given: str
    source: str = ""


@dataclass(frozen=True)
class Catalogue:
    """What :func:`discover` found: models, given conditions and ignored files (with reasons)."""

    models: tuple[ModelRecord, ...]
    conditions: tuple[ConditionRecord, ...]
    ignored: tuple[tuple[str, str], ...]

    def by_name(self) -> dict[str, ModelRecord]:
        return {m.name: m for m in self.models}


def model_record(model, text: str | None = None) -> ModelRecord:
    """The :class:`ModelRecord` of a :class:`~cas_plugin.model.contact_model.ContactModel`.

    ``text`` is the model file's text; by default the model is dumped as YAML.
    """
    from cas_plugin.model.contact_model import dump_model

    return ModelRecord(name=model.name, path=display_path(model.path),
                       text=dump_model(model) if text is None else text,
                       digest=model_hash(model), title=model.title, sensors=tuple(model.sensors),
                       angles=tuple(model.angles), parameters=tuple(model.parameters))


def _yaml_files(paths: Iterable) -> list[Path]:
    files = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            files += sorted(q for q in p.rglob("*") if q.suffix in (".yaml", ".yml")
                            and q.is_file())
        elif p.is_file():
            files.append(p)
        else:
            raise ModelError("no such model file or directory", path=p, field="--models")
    return files


def discover(paths=None, known=None, before_parsing=None) -> Catalogue:
    """Read the model files under ``paths`` (directories or files; default the library).

    Files without an ``equations`` key are not models: a mapping with ``models``
    and ``given`` is a given condition, anything else is ignored with a reason.

    Parameters
    ----------
    paths : list of path, optional
    known : mapping, optional
        File text -> stored model row (:meth:`~cas_plugin.base.store.Store.known_texts`):
        a file whose text is unchanged is not parsed again, so an up-to-date library
        is checked without loading SymPy.
    before_parsing : callable, optional
        Called once before the first model has to be parsed (the builder starts its
        workers then, so their start-up overlaps the parsing).

    Raises
    ------
    ModelError
        A model file is invalid or two files define the same model name.
    """
    known = known or {}
    models, conditions, ignored, fresh, seen = [], [], [], [], {}

    def add(record, file):
        if record.name in seen:
            raise ModelError("the model name is defined twice", path=file, field="name",
                             value=record.name,
                             hint=f"it is also defined in {seen[record.name]}")
        seen[record.name] = file
        models.append(record)

    for file in _yaml_files(default_model_paths() if paths is None else paths):
        text = read_text(file, "model file")
        if text in known:
            row = known[text]
            add(ModelRecord(row["name"], display_path(file), text, row["hash"], row["title"],
                            tuple(row["sensors"]), tuple(row["angles"]),
                            tuple(row["parameters"])), file)
            continue
        data = _load_yaml(text, file)
        if isinstance(data, dict) and "equations" in data:
            fresh.append((file, text, data))
        elif isinstance(data, dict) and "models" in data and "given" in data:
            conditions.append(_condition(data, file))
        else:
            ignored.append((display_path(file), "not a model file (no 'equations' key)"))
    if fresh:
        if before_parsing is not None:
            before_parsing()
        from cas_plugin.model.contact_model import model_from_mapping

        for file, text, data in fresh:
            add(model_record(model_from_mapping(data, path=file), text), file)
    models.sort(key=lambda m: m.name)
    conditions.sort(key=lambda c: c.name)
    return Catalogue(tuple(models), tuple(conditions), tuple(ignored))


def _load_yaml(text, file):
    from cas_plugin.model.yaml_text import parse_yaml

    return parse_yaml(text, file)


def _condition(data, file) -> ConditionRecord:
    pair, given, name = data.get("models"), data.get("given"), data.get("name", Path(file).stem)
    if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(m, str) for m in pair)):
        raise ModelError("must list exactly two model names", path=file, field="models",
                         value=pair, hint="e.g. models: [paper-Cprime, paper-D]")
    if not isinstance(given, dict) or not given or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in given.items()):
        raise ModelError("must map parameters of the first model to parameters of the second",
                         path=file, field="given", value=given, hint="e.g. given: {p3: q3}")
    if not isinstance(name, str):
        raise ModelError("must be a string", path=file, field="name", value=name)
    return ConditionRecord(name, display_path(file), pair[0], pair[1], canonical_given(given),
                           str(data.get("source", "")))
