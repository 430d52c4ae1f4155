"""The public API: a sorted, resolvable, lazy ``__all__``; frozen results that round-trip JSON."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import pytest

import cas_plugin
from cas_plugin import errors
from cas_plugin.engine.results import (DirectionResult, DirectionVerdict, Distinguishability,
                                       DistinguishabilityResult, Identifiability, IdentifiabilityResult)


def test_all_is_sorted_and_unique():
    names = cas_plugin.__all__
    assert list(names) == sorted(names) and len(set(names)) == len(names)


_RESOLVE = """
import importlib, json, sys, types
for module in sys.argv[1:]:
    importlib.import_module(module)
import cas_plugin
out = {}
for name in cas_plugin.__all__:
    value = getattr(cas_plugin, name)
    out[name] = [isinstance(value, types.ModuleType), getattr(value, "__module__", None),
                 getattr(value, "__name__", None), name in dir(cas_plugin)]
print(json.dumps(out))
"""


def _resolve(*modules):
    return json.loads(_fresh_python(_RESOLVE, *modules))


@pytest.fixture(scope="module")
def resolved():
    return _resolve()


@pytest.mark.parametrize("name", cas_plugin.__all__)
def test_every_public_name_resolves(resolved, name):
    is_module, module, own_name, listed = resolved[name]
    assert not is_module and listed
    assert module.startswith("cas_plugin.") and own_name  # a function, class or enum


def test_public_names_survive_submodule_imports():
    # importing a submodule binds it as a package attribute: an export named like a module
    # (cas_plugin.engine.identifiability) would be shadowed by it
    got = _resolve("cas_plugin.engine.identifiability", "cas_plugin.engine.distinguishability")
    shadowed = sorted(name for name, (is_module, *_rest) in got.items() if is_module)
    assert shadowed == []


def _fresh_python(code: str, *args: str) -> str:
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_unknown_attribute_raises():
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        cas_plugin.not_a_name  # noqa: B018


def test_version():
    assert isinstance(cas_plugin.__version__, str) and cas_plugin.__version__.count(".") == 2


_HEAVY = "print(sorted(m for m in ('sympy', 'flint') if m in sys.modules))"


def test_import_is_lazy():
    # importing the package and its errors must not load SymPy or flint
    assert _fresh_python("import sys, cas_plugin, cas_plugin.errors\n" + _HEAVY) == "[]"


def test_building_the_cli_parser_is_lazy():
    # every command module imports heavy modules inside its functions only
    code = "import sys\nfrom cas_plugin.cli import build_parser\nbuild_parser()\n" + _HEAVY
    assert _fresh_python(code) == "[]"


def test_error_hierarchy():
    for name in ("ModelError", "ExpressionError", "GeometryError", "ComputationError",
                 "BudgetExceededError", "TheoremBaseError"):
        assert issubclass(getattr(errors, name), errors.CasPluginError)
    assert issubclass(errors.ModelError, ValueError)
    assert issubclass(errors.ExpressionError, errors.ModelError)
    assert issubclass(errors.GeometryError, errors.ModelError)
    assert issubclass(errors.ComputationError, RuntimeError)
    assert issubclass(errors.BudgetExceededError, errors.ComputationError)
    assert issubclass(errors.BudgetExceededError, TimeoutError)
    assert issubclass(errors.TheoremBaseError, OSError)
    assert issubclass(errors.MissingExtraError, errors.CasPluginError)
    assert issubclass(errors.MissingExtraError, ImportError)
    err = errors.ModelError("bad", path="m.yaml", field="sensors", value="x, y", hint="use a list")
    assert str(err) == "m.yaml: field sensors: bad (value: 'x, y'). use a list"
    assert (err.path, err.field, err.value, err.hint) == ("m.yaml", "sensors", "x, y", "use a list")


def test_enum_values():
    assert [v.value for v in Identifiability] == [
        "globally_identifiable", "locally_identifiable", "unidentifiable", "inconclusive"]
    assert [v.value for v in Distinguishability] == [
        "distinguishable", "indistinguishable", "inconclusive"]
    assert {v.value for v in DirectionVerdict} == {"contradiction", "witness", "consistent", "open"}
    assert Identifiability("unidentifiable") is Identifiability.UNIDENTIFIABLE


# ---------------------------------------------------------------- results round-trip JSON

@pytest.fixture(scope="module")
def results(paper_model):
    from cas_plugin.engine.distinguishability import distinguishability
    from cas_plugin.engine.identifiability import identifiability

    return {
        "A": identifiability(paper_model("A")),
        "C": identifiability(paper_model("C")),
        "Cprime": identifiability(paper_model("Cprime")),
        "A/B": distinguishability(paper_model("A"), paper_model("B")),
        "Cprime/D": distinguishability(paper_model("Cprime"), paper_model("D")),
    }


@pytest.mark.parametrize("key", ["A", "C", "Cprime", "A/B", "Cprime/D"])
def test_results_round_trip_json(results, key):
    original = results[key]
    text = original.to_json()
    again = type(original).from_json(text)
    assert again == original
    assert again.to_json() == text
    assert type(original).from_dict(json.loads(text)) == original
    assert isinstance(again.verdict, (Identifiability, Distinguishability))


def test_revived_types(results):
    idf = IdentifiabilityResult.from_json(results["Cprime"].to_json())
    assert all(isinstance(v, Identifiability) for v in idf.parameters.values())
    dis = DistinguishabilityResult.from_json(results["A/B"].to_json())
    generic = dis.directions["a_to_b"]["generic"]
    assert isinstance(generic, DirectionResult)
    assert generic.verdict is DirectionVerdict.CONTRADICTION
    assert dis.uniform_verdict is Distinguishability.DISTINGUISHABLE


def test_results_are_frozen(results):
    with pytest.raises(dataclasses.FrozenInstanceError):
        results["A"].verdict = Identifiability.UNIDENTIFIABLE
    with pytest.raises(dataclasses.FrozenInstanceError):
        results["A/B"].directions["a_to_b"]["generic"].nu = 0


def test_json_is_plain_data(results):
    # only JSON types: no enums, tuples or objects leak into to_dict()
    def plain(x):
        if isinstance(x, dict):
            return all(isinstance(k, str) and plain(v) for k, v in x.items())
        if isinstance(x, list):
            return all(plain(v) for v in x)
        return x is None or type(x) in (str, int, float, bool)

    for r in results.values():
        assert plain(r.to_dict())
