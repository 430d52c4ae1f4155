"""Reading YAML input: one safe loader (libyaml's when present), one error for every file kind.

Model files, task files, the catalogue spec, stored model texts and files named on the
command line are all parsed here, so a syntax error reads the same everywhere: the file, the
line and column, and what to check.
"""

from __future__ import annotations

import yaml

from cas_plugin.errors import ModelError
from cas_plugin.paths import read_text

__all__ = ["UniqueKeyLoader", "parse_yaml", "read_yaml", "yaml_safe_load"]

_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def yaml_safe_load(text):
    """``yaml.safe_load`` on libyaml's parser when available (the build parses a lot).

    >>> yaml_safe_load("a: [1, 2]")
    {'a': [1, 2]}
    """
    return yaml.load(text, Loader=_SAFE_LOADER)


class _DuplicateKey(Exception):
    def __init__(self, key):
        self.key = key


class UniqueKeyLoader(_SAFE_LOADER):
    """SafeLoader that refuses duplicate mapping keys (YAML silently keeps the last one).

    Built on libyaml's parser when PyYAML has it (several times faster; the theorem-base
    build parses every model once per test); the constructors are the same safe ones.
    """

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise _DuplicateKey(str(key))
            seen.add(key)
        return super().construct_mapping(node, deep)


UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                lambda loader, node: loader.construct_mapping(node))


def parse_yaml(text: str, path, *, unique_keys: bool = False):
    """The data of a YAML text read from ``path``; a :class:`ModelError` at the line of a syntax error.

    Examples
    --------
    >>> parse_yaml("{a: 1, a: 2}", "m.yaml", unique_keys=True)
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: m.yaml: field a: duplicate key in the YAML mapping. each field ...
    """
    try:
        return yaml.load(text, Loader=UniqueKeyLoader if unique_keys else _SAFE_LOADER)
    except _DuplicateKey as exc:
        raise ModelError("duplicate key in the YAML mapping", path=path, field=exc.key,
                         hint="each field appears once; merge the two entries") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ModelError(f"invalid YAML{where}", path=path,
                         hint="check indentation and quoting") from None


def read_yaml(path, what: str, *, unique_keys: bool = False):
    """Read and parse an input file (``what`` names its kind in the error of an unreadable file)."""
    return parse_yaml(read_text(path, what), path, unique_keys=unique_keys)
