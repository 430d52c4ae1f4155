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
from cas_plugin.results import (DirectionResult, DirectionVerdict, Distinguishability,
                                DistinguishabilityResult, Identifiability, IdentifiabilityResult)


def test_all_is_sorted_and_unique():
    names = cas_plugin.__all__
    assert list(names) == sorted(names) and len(set(names)) == len(names)


@pytest.mark.parametrize("name", cas_plugin.__all__)
def test_every_public_name_resolves(name):
    value = getattr(cas_plugin, name)
    assert value is not None
    assert name in dir(cas_plugin)
    # the object lives in a cas_plugin module under that name
    module = getattr(value, "__module__", "") or ""
    assert module.startswith("cas_plugin"), (name, module)


def test_unknown_attribute_raises():
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        cas_plugin.not_a_name  # noqa: B018


def test_version():
    assert isinstance(cas_plugin.__version__, str) and cas_plugin.__version__.count(".") == 2


def _fresh_python(code: str) -> str:
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_import_is_lazy():
    # importing the package, its errors and the CLI parser must not load SymPy or flint
    out = _fresh_python("import sys, cas_plugin, cas_plugin.errors\n"
                        "from cas_plugin.cli import build_parser\n"
                        "build_parser()\n"
                        "print(sorted(m for m in ('sympy', 'flint') if m in sys.modules))")
    assert out == "[]"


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
    err = errors.ModelError("bad", path="m.yaml", field="sensors", value="x, y", hint="use a list")
    assert str(err) == "m.yaml: field sensors: bad (value: 'x, y'). use a list"
    assert (err.path, err.field, err.value, err.hint) == ("m.yaml", "sensors", "x, y", "use a list")


def test_enum_values():
    assert [v.value for v in Identifiability] == [
        "globally_identifiable", "locally_identifiable", "unidentifiable"]
    assert [v.value for v in Distinguishability] == [
        "distinguishable", "indistinguishable", "inconclusive"]
    assert {v.value for v in DirectionVerdict} == {"contradiction", "witness", "consistent", "open"}
    assert Identifiability("unidentifiable") is Identifiability.UNIDENTIFIABLE


# ---------------------------------------------------------------- results round-trip JSON

@pytest.fixture(scope="module")
def results(paper_model):
    return {
        "A": cas_plugin.identifiability(paper_model("A")),
        "C": cas_plugin.identifiability(paper_model("C")),
        "Cprime": cas_plugin.identifiability(paper_model("Cprime")),
        "A/B": cas_plugin.distinguishability(paper_model("A"), paper_model("B")),
        "Cprime/D": cas_plugin.distinguishability(paper_model("Cprime"), paper_model("D")),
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
