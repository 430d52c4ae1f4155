"""The layout: the import graph of ``cas_plugin`` read with ``ast``, checked against the declared layers.

Data flow one way — model text -> polynomials -> Taylor rows and ideals -> verdicts -> theorem base
-> task graph -> report / docs — so a module may import its own layer and the layers below, never
one above; there are no cycles at all (also none inside a layer), and no module is over
:data:`MAX_LINES` lines.  docs/architecture.rst draws the same table.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cas_plugin"

# bottom to top; a module belongs to the first prefix that matches it
LAYERS = (
    ("core", ("cas_plugin._version", "cas_plugin.errors", "cas_plugin.paths",
              "cas_plugin.progress")),
    ("model", ("cas_plugin.model",)),
    ("algebra", ("cas_plugin.algebra",)),
    ("engine", ("cas_plugin.engine",)),
    ("geometry", ("cas_plugin.geometry",)),
    ("base", ("cas_plugin.base",)),
    ("numeric", ("cas_plugin.numeric",)),
    ("task", ("cas_plugin.task",)),
    ("report", ("cas_plugin.report",)),
    ("sphinx", ("cas_plugin.sphinx",)),
    ("interface", ("cas_plugin.commands", "cas_plugin.cli", "cas_plugin")),
)
MAX_LINES = 800
LONG_MODULES: dict[str, str] = {}  # module -> why it may be longer (none today)
PUBLIC_ONLY = ("sphinx", "interface")  # layers that use other packages' public names only


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer_of(module: str) -> int:
    for rank, (_, prefixes) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return rank
    raise AssertionError(f"{module} is in no declared layer")


def _imports(module: str) -> list[tuple[str, str, int]]:
    """(imported module, imported name or '', line) for every import of ``module``, nested ones too."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(a.name, "", node.lineno) for a in node.names if a.name.startswith("cas_plugin")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "cas_plugin":
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.append((sub, "", node.lineno) if sub in MODULES else (target, alias.name, node.lineno))
    return found


def import_graph() -> nx.DiGraph:
    graph = nx.DiGraph()
    graph.add_nodes_from(MODULES)
    for module in MODULES:
        for target, _, _ in _imports(module):
            if target in MODULES and target != module:
                graph.add_edge(module, target)
    return graph


def test_every_module_is_in_a_layer():
    for module in MODULES:
        layer_of(module)


def test_no_import_cycles():
    cycles = list(nx.simple_cycles(import_graph()))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c + c[:1]) for c in cycles)


def test_no_upward_imports():
    upward = [f"{a} ({LAYERS[layer_of(a)][0]}) imports {b} ({LAYERS[layer_of(b)][0]})"
              for a, b in import_graph().edges if layer_of(b) > layer_of(a)]
    assert not upward, "\n".join(upward)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_size(module):
    lines = len(MODULES[module].read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_LINES or module in LONG_MODULES, f"{module}: {lines} lines > {MAX_LINES}"


def test_upper_layers_use_public_names_only():
    private = []
    for module in MODULES:
        if LAYERS[layer_of(module)][0] not in PUBLIC_ONLY:
            continue
        top = module.split(".")[:2]
        for target, name, line in _imports(module):
            leaf = name or target.rpartition(".")[2]
            if target.split(".")[:2] != top and leaf.startswith("_") and leaf != "__version__" \
                    and target != "cas_plugin._version":
                private.append(f"{module}:{line} imports {target}.{leaf}")
    assert not private, "\n".join(private)


EXPORTING = sorted(m for m in MODULES if m != "cas_plugin.cli" and not m.startswith("cas_plugin.commands"))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_has_a_docstring(module):
    assert ast.get_docstring(ast.parse(MODULES[module].read_text(encoding="utf-8"))), module


@pytest.mark.parametrize("module", EXPORTING)
def test_module_declares_a_sorted_complete_all(module):
    """``__all__`` is sorted, and every name in it is defined (or imported) by the module.

    The command modules register parsers and export nothing, so they are left out.
    """
    import importlib

    mod = importlib.import_module(module)
    names = getattr(mod, "__all__", None)
    assert names is not None, f"{module} has no __all__"
    assert list(names) == sorted(names), f"{module}.__all__ is not sorted"
    missing = [n for n in names if n not in dir(mod)]
    assert not missing, f"{module}.__all__ names undefined: {missing}"
