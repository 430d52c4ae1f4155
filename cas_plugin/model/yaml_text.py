"""Reading YAML input: one safe loader (libyaml's when present), one error for every file kind.

Model files, task files, the catalogue spec, stored model texts and files named on the
command line are all parsed here, so a syntax error reads the same everywhere: the file, the
line and column, and what to check.
"""

from __future__ import annotations

import yaml

from cas_plugin.errors import ModelError
from cas_plugin.paths import read_text

__all__ = ["MAX_YAML_CHARS", "MAX_YAML_NODES", "UniqueKeyLoader", "parse_yaml", "read_yaml",
           "yaml_safe_load"]

MAX_YAML_NODES = 100_000
"""Most values (scalars, lists, mappings) a YAML text may hold with its aliases expanded."""
MAX_YAML_CHARS = 1 << 22
"""Most characters of scalars a YAML text may hold with its aliases expanded (4 Mi)."""

_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def yaml_safe_load(text):
    """``yaml.safe_load`` on libyaml's parser when available (the build parses a lot).

    Aliases are bounded as in :func:`parse_yaml`.

    >>> yaml_safe_load("a: [1, 2]")
    {'a': [1, 2]}
    """
    return _load(text, _SAFE_LOADER)


class _DuplicateKey(Exception):
    def __init__(self, key):
        self.key = key


class _UnhashableKey(Exception):
    def __init__(self, key, mark):
        self.key = key
        self.mark = mark


class _Alias(Exception):
    def __init__(self, mark, message):
        self.mark = mark
        self.message = message


class UniqueKeyLoader(_SAFE_LOADER):
    """SafeLoader that refuses duplicate mapping keys (YAML silently keeps the last one).

    Built on libyaml's parser when PyYAML has it (several times faster; the theorem-base
    build parses every model once per test); the constructors are the same safe ones.
    A key that is a list or a mapping (unhashable) is refused with its line.
    """

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                hash(key)
            except TypeError:
                raise _UnhashableKey(key, key_node.start_mark) from None
            if key in seen:
                raise _DuplicateKey(str(key))
            seen.add(key)
        return super().construct_mapping(node, deep)


UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                lambda loader, node: loader.construct_mapping(node))


def _children(node):
    if isinstance(node, yaml.SequenceNode):
        return node.value
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return ()


def _bound_aliases(root) -> None:
    """Raise :class:`_Alias` for a recursive alias, or when the text with its aliases expanded
    holds more than :data:`MAX_YAML_NODES` values or :data:`MAX_YAML_CHARS` characters.

    Counts on the composed node graph (an alias is the same node again), each node once, so an
    alias bomb (a few hundred bytes expanding to gigabytes) is refused in time linear in the
    text, before anything is expanded.
    """
    sizes, open_nodes, stack = {}, set(), [(root, False)]
    while stack:
        node, closing = stack.pop()
        key = id(node)
        if closing:
            open_nodes.discard(key)
            nodes, chars = 1, len(node.value) if isinstance(node, yaml.ScalarNode) else 0
            for child in _children(node):
                n, c = sizes[id(child)]
                nodes, chars = nodes + n, chars + c
            sizes[key] = nodes, chars
            if nodes > MAX_YAML_NODES or chars > MAX_YAML_CHARS:
                raise _Alias(node.start_mark, f"with its aliases expanded the YAML holds more "
                             f"than {MAX_YAML_NODES} values or {MAX_YAML_CHARS} characters")
            continue
        if key in sizes:
            continue
        open_nodes.add(key)
        stack.append((node, True))
        for child in _children(node):
            if id(child) in open_nodes:
                raise _Alias(child.start_mark, "a YAML alias refers to a value that contains it")
            if id(child) not in sizes:
                stack.append((child, False))


def _load(text, loader_class):
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _bound_aliases(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _where(mark) -> str:
    return f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""


def parse_yaml(text: str, path, *, unique_keys: bool = True):
    """The data of a YAML text read from ``path``; a :class:`ModelError` at the line of a syntax error.

    Duplicate keys are refused (``unique_keys=False`` keeps YAML's last-one-wins for generated
    files), and so are keys that are lists or mappings, recursive aliases, and texts that hold
    more than :data:`MAX_YAML_NODES` values or :data:`MAX_YAML_CHARS` characters once their
    aliases are expanded (a few hundred bytes of nested aliases expand to gigabytes).

    Examples
    --------
    >>> parse_yaml("{a: 1, a: 2}", "m.yaml")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: m.yaml: field a: duplicate key in the YAML mapping. each field ...
    >>> parse_yaml("a: &x [1]\\nb: *x", "m.yaml")
    {'a': [1], 'b': [1]}
    >>> parse_yaml("a: &x [*x]", "m.yaml")
    Traceback (most recent call last):
    ...
    cas_plugin.errors.ModelError: m.yaml: a YAML alias refers to a value that contains it (at line 1, ...
    """
    try:
        return _load(text, UniqueKeyLoader if unique_keys else _SAFE_LOADER)
    except _DuplicateKey as exc:
        raise ModelError("duplicate key in the YAML mapping", path=path, field=exc.key,
                         hint="each field appears once; merge the two entries") from None
    except _UnhashableKey as exc:
        raise ModelError(f"a YAML key must be a plain value, not a "
                         f"{type(exc.key).__name__}{_where(exc.mark)}", path=path,
                         hint="write keys as names, e.g. 'equations:'") from None
    except _Alias as exc:
        raise ModelError(f"{exc.message} ({_where(exc.mark).strip()})", path=path,
                         hint="cas_plugin.model.yaml_text.MAX_YAML_NODES and MAX_YAML_CHARS bound "
                              "the expanded text; write fewer '*alias' references") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or ""
        if "unhashable" in problem:
            raise ModelError(f"a YAML key must be a plain value{_where(mark)}", path=path,
                             hint="write keys as names, e.g. 'equations:'") from None
        raise ModelError(f"invalid YAML{_where(mark)}", path=path,
                         hint="check indentation and quoting") from None
    except RecursionError:
        raise ModelError("YAML nested too deeply", path=path,
                         hint="input files need only a few levels of nesting") from None


def read_yaml(path, what: str, *, unique_keys: bool = True):
    """Read and parse an input file (``what`` names its kind in the error of an unreadable file)."""
    return parse_yaml(read_text(path, what), path, unique_keys=unique_keys)
