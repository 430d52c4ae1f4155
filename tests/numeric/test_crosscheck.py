"""Numeric evidence beside the symbolic verdicts (cas_plugin.numeric.crosscheck, ``cas-plugin crosscheck``).

The paper's four examples, one tiny model per verdict kind, planted wrong
verdicts (the check must catch them), the theorem-base source, the CLI and --
marked ``slow`` -- a run over the whole library (paper + catalogue) with small
path lengths and start counts.
"""

from __future__ import annotations

import dataclasses
import json

import pytest

from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.engine.results import DirectionVerdict, Distinguishability, Identifiability
from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import model_from_mapping
from cas_plugin.numeric.crosscheck import (CrosscheckReport, IdentifiabilityCheck, check_distinguishability,
                                           check_identifiability, crosscheck)
from cas_plugin.numeric.summary import numeric_evidence
from cas_plugin.numeric.symbolic import symbolic_identifiability
from cas_plugin.numeric.targets import library_targets

FAST = {"path_length": 10, "starts": 8, "use_base": False}


def tiny(name, equations, parameters, sensors=("x", "y"), constraints=()):
    return model_from_mapping({"name": name, "sensors": list(sensors),
                               "parameters": list(parameters), "equations": list(equations),
                               "constraints": list(constraints)})


def kinds(check):
    return sorted({f.kind for f in check.findings})


# -- the paper's examples ----------------------------------------------------------------------

def test_example_1_A_B_distinguishable(paper_model):
    c = check_distinguishability(paper_model("A"), paper_model("B"), **FAST)
    assert c.symbolic["verdict"] == "distinguishable" and c.source == "engine"
    assert c.numeric.coefficient_verdict is Distinguishability.DISTINGUISHABLE
    assert c.agrees is True and c.findings == []


def test_example_2_A_globally_identifiable_with_the_sign_twin_explained(paper_model):
    c = check_identifiability(paper_model("A"), **FAST)
    assert c.symbolic["verdict"] == "globally_identifiable"
    assert c.numeric.coefficient_verdict is Identifiability.GLOBALLY
    assert c.agrees is True
    # sensor data see the F -> -F twin (2 clusters), and so does the engine's data level
    # (2 solutions): compared level with level, nothing is left to explain
    assert kinds(c) == []
    assert c.numeric.data.clusters == 2
    assert c.symbolic["verdict"] == "globally_identifiable"
    # the numeric fit ran at the engine's own p_hat
    assert c.numeric.p_hat == {k: float(__import__("fractions").Fraction(v))
                               for k, v in c.symbolic["p_hat"].items()}


def test_example_3_C_unidentifiable_and_Cprime_local(paper_model):
    c = check_identifiability(paper_model("C"), path_length=12, starts=6, use_base=False)
    assert c.symbolic["verdict"] == "unidentifiable" and c.symbolic["dimension"] == 1
    assert c.numeric.coefficients.dimension == 1 and c.agrees is True
    r = check_identifiability(paper_model("Cprime"), path_length=12, starts=12, use_base=False)
    assert r.symbolic["verdict"] == "locally_identifiable" and r.symbolic["real_solutions"] == 2
    assert r.numeric.coefficients.clusters == 2 and r.agrees is True


def test_example_4_Cprime_D_indistinguishable_with_the_witness_checked(paper_model):
    c = check_distinguishability(paper_model("Cprime"), paper_model("D"), **FAST)
    assert c.symbolic["verdict"] == "indistinguishable"
    assert c.numeric.coefficient_verdict is Distinguishability.INDISTINGUISHABLE
    # the engine's proved witness q = phi(p) gives the same residual function numerically
    assert c.witness_check and all(w["kind"] == "identical" for w in c.witness_check.values())
    assert c.agrees is True


def test_example_4_known_angle_distinguishable(paper_model):
    c = check_distinguishability(paper_model("Cprime"), paper_model("D"), given="p3=q3,p4=q4",
                                 **FAST)
    assert c.symbolic["verdict"] == "distinguishable"
    assert c.numeric.coefficient_verdict is Distinguishability.DISTINGUISHABLE
    assert c.given == {"p3": "q3", "p4": "q4"} and c.agrees is True


# -- one tiny model per verdict kind ---------------------------------------------------------

@pytest.mark.parametrize("equation, parameters, verdict", [
    ("a*x + y - 1", ["a"], "globally_identifiable"),        # a = (1 - y)/x
    ("a**2*x + y - 1", ["a"], "locally_identifiable"),      # a = +-sqrt((1 - y)/x)
    ("(a + b)*x + y - 1", ["a", "b"], "unidentifiable"),    # only a + b
])
def test_each_identifiability_verdict_agrees(equation, parameters, verdict):
    c = check_identifiability(tiny("t", [equation], parameters), **FAST)
    assert c.symbolic["verdict"] == verdict
    assert c.numeric.coefficient_verdict.value == verdict
    assert c.agrees is True and "disagreement" not in kinds(c)


def test_complex_solutions_are_reported_not_counted_as_disagreement():
    # a^3 x + y - 1: three complex cube roots, one real
    c = check_identifiability(tiny("cube", ["a**3*x + y - 1"], ["a"]), **FAST)
    assert (c.symbolic["solutions"], c.symbolic["real_solutions"]) == (3, 1)
    assert c.numeric.coefficients.clusters == 1
    assert c.agrees is True and kinds(c) == ["real-vs-complex"]


def test_indistinguishable_pair_with_a_witness():
    a = tiny("a", ["x - p*y - r"], ["p", "r"])
    b = tiny("b", ["x - q*y - s"], ["q", "s"])
    c = check_distinguishability(a, b, **FAST)
    assert c.symbolic["verdict"] == "indistinguishable" and c.agrees is True
    assert c.witness_check["a_to_b"]["kind"] == "identical"


def test_scaled_pair_agrees_level_with_level():
    # same zero set, residuals differ by the factor 2: Definition 3 says distinguishable,
    # sensor data cannot tell them apart, and neither can the engine's data level: the
    # numeric zero-set fits agree with it, the same-function fits with the coefficients
    a = tiny("a", ["x - p*y"], ["p"])
    b = tiny("b2", ["2*x - 2*q*y"], ["q"])
    c = check_distinguishability(a, b, **FAST)
    assert c.symbolic["verdict"] == "distinguishable"
    assert c.numeric.verdict is Distinguishability.INDISTINGUISHABLE
    assert c.numeric.coefficient_verdict is Distinguishability.DISTINGUISHABLE
    assert c.agrees is True and kinds(c) == []


def test_a_wrong_data_level_direction_is_a_disagreement():
    import dataclasses as dc

    a = tiny("a", ["x - p*y"], ["p"])
    b = tiny("b2", ["2*x - 2*q*y"], ["q"])
    sym = distinguishability(a, b)
    wrong = dc.replace(sym.data, directions={
        k: dc.replace(v, verdict=DirectionVerdict.CONTRADICTION)
        for k, v in sym.data.directions.items()})
    c = check_distinguishability(a, b, symbolic=dc.replace(sym, data=wrong), source="planted",
                                 path_length=10, starts=8)
    assert c.agrees is False
    assert any(f.aspect.startswith("data-level direction") for f in c.findings)


def test_inconclusive_pair_needs_complex_parameters():
    # A: x - p y - r, B: x - q y - s^2. A -> B needs s^2 = r, real only for r > 0: the
    # coefficient test finds a (complex) solution; the complex fit confirms it
    a = tiny("a", ["x - p*y - r"], ["p", "r"])
    b = tiny("b3", ["x - q*y - s**2"], ["q", "s"])
    sym = distinguishability(a, b)
    assert sym.directions["a_to_b"]["generic"].verdict is DirectionVerdict.CONSISTENT
    c = check_distinguishability(a, b, symbolic=sym, path_length=10, starts=6)
    assert c.agrees is True
    if c.numeric.directions["a_to_b"].verdict == "cannot_fit":  # r_hat < 0 at this seed
        assert "real-vs-complex" in kinds(c)


# -- planted wrong verdicts are caught -----------------------------------------------------

def test_known_parameters_are_held_at_p_hat(paper_model):
    # C' with p3, p4 (the front-face angle) known: the sign symmetry (p1, p2, p4) -> -(...)
    # needs p4 to flip, so the model becomes globally identifiable
    m = paper_model("Cprime").with_known(["p3", "p4"])
    c = check_identifiability(m, **FAST)
    assert c.symbolic["verdict"] == "globally_identifiable"
    assert c.numeric.coefficient_verdict is Identifiability.GLOBALLY
    assert c.numeric.n_parameters == 6 and c.agrees is True


def test_a_wrong_identifiability_verdict_is_a_disagreement():
    m = tiny("sq", ["a**2*x + y - 1"], ["a"])
    true = identifiability(m)
    wrong = dataclasses.replace(true, verdict=Identifiability.GLOBALLY, solutions=1,
                                real_solutions=1, parameters={"a": Identifiability.GLOBALLY})
    c = check_identifiability(m, symbolic=wrong, source="planted", path_length=8, starts=8)
    assert c.agrees is False
    aspects = {f.aspect for f in c.findings if f.kind == "disagreement"}
    assert aspects == {"solutions", "parameter a"}


def test_a_wrong_dimension_is_a_disagreement():
    m = tiny("sum", ["(a + b)*x + y - 1"], ["a", "b"])
    wrong = dataclasses.replace(identifiability(m), dimension=0, solutions=1, real_solutions=1,
                                verdict=Identifiability.GLOBALLY)
    c = check_identifiability(m, symbolic=wrong, source="planted", path_length=8, starts=6)
    assert c.agrees is False and "dimension" in {f.aspect for f in c.findings}


def test_a_wrong_distinguishability_verdict_is_a_disagreement(paper_model):
    a, b = paper_model("A"), paper_model("B")
    true = distinguishability(a, b)
    direction = true.directions["a_to_b"]["generic"]
    forged = dataclasses.replace(direction, verdict=DirectionVerdict.CONSISTENT)
    wrong = dataclasses.replace(true, verdict=Distinguishability.INDISTINGUISHABLE,
                                directions={**true.directions,
                                            "a_to_b": {**true.directions["a_to_b"],
                                                       "generic": forged}})
    c = check_distinguishability(a, b, symbolic=wrong, source="planted", path_length=8, starts=3)
    assert c.agrees is False
    assert [f.aspect for f in c.findings if f.kind == "disagreement"] == ["direction a_to_b"]
    assert c.notes and "retried with 12 real and complex starts" in c.notes[0]


# -- where the symbolic verdict comes from ---------------------------------------------------

def test_theorem_base_is_used_only_for_the_same_mathematics(tmp_path):
    from cas_plugin.base.queries import TheoremBase

    m = tiny("tb-model", ["a**2*x + y - 1"], ["a"])
    base = TheoremBase.open(tmp_path / "tb.sqlite", writable=True)
    base.ensure_identifiability(m)
    result, source = symbolic_identifiability(m, base=base)
    assert source == "theorem-base" and result.solutions == 2
    # same name, other equation: the content hash differs, so the engine is asked
    changed = tiny("tb-model", ["a*x + y - 1"], ["a"])
    result, source = symbolic_identifiability(changed, base=base)
    assert source == "engine" and result.solutions == 1
    base.close()
    report = crosscheck([m], seed=0, path_length=6, starts=6, base_path=tmp_path / "tb.sqlite")
    assert report.identifiability[0].source == "theorem-base"


# -- library targets, evidence dicts, JSON ---------------------------------------------------

def test_library_targets_resolve_names_stems_paths_and_conditions(paper_dir):
    models, pairs = library_targets(["A", "paper-B", str(paper_dir / "D.yaml"),
                                     "paper-ex4-known-angle"])
    names = [m.name for m in models]
    assert names == ["paper-A", "paper-B", "paper-D"]  # a condition adds its pair only
    shown = [(a.name, b.name, g) for a, b, g in pairs]
    # A/B share (theta, x, y); D has other sensors; the condition adds the given pair
    assert ("paper-A", "paper-B", None) in shown
    assert ("paper-Cprime", "paper-D", "p3=q3,p4=q4") in shown
    assert not any({"paper-A", "paper-D"} <= {a, b} for a, b, _ in shown)  # other sensors
    with pytest.raises(ModelError, match="unknown model name") as err:
        library_targets(["no-such-model"])
    assert "no-such-model" in str(err.value)


def test_evidence_dict_is_plain_json(paper_model):
    e = numeric_evidence(paper_model("A"), paper_model("B"), path_length=6, starts=3,
                         use_base=False)
    text = json.dumps(e, allow_nan=False)
    assert e["kind"] == "distinguishability" and e["agrees"] is True
    assert set(e) >= {"subject", "source", "symbolic", "numeric", "findings", "settings",
                      "summary", "agrees"}
    assert json.loads(text)["numeric"]["directions"]["a_to_b"]["verdict"] == "cannot_fit"
    sym = identifiability(paper_model("A"))
    e = numeric_evidence(paper_model("A"), symbolic=sym, path_length=6, starts=3)
    assert e["source"] == "caller" and e["baseline"]["rule"].startswith("condition number < 100")
    json.dumps(e, allow_nan=False)


def test_report_round_trips(paper_model):
    report = crosscheck([paper_model("A")], [(paper_model("A"), paper_model("B"), None)],
                        path_length=6, starts=3, use_base=False)
    again = CrosscheckReport.from_json(report.to_json())
    assert again == report and isinstance(again.identifiability[0], IdentifiabilityCheck)
    assert report.disagreements == 0


# -- the command line ---------------------------------------------------------------------------

def test_cli_json_on_the_paper_pair(cli):
    r = cli("crosscheck", "A", "B", "--engine", "--path-length", "8", "--starts", "4", "--json",
            "--quiet")
    assert r.returncode == 0, r.stderr
    data = r.json()
    assert data["disagreements"] == 0 and data["seed"] == 0
    assert [c["model"] for c in data["identifiability"]] == ["paper-A", "paper-B"]
    assert data["distinguishability"][0]["symbolic"]["verdict"] == "distinguishable"


def test_cli_text_and_bad_input(cli):
    r = cli("crosscheck", "paper-ex4-known-angle", "--no-pairs", "--engine", "--path-length",
            "6", "--starts", "3", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "paper-Cprime vs paper-D given p3=q3,p4=q4: distinguishable" in r.stdout
    bad = cli("crosscheck", "nope")
    assert bad.returncode == 2 and "unknown model name" in bad.stderr and "nope" in bad.stderr
    bad = cli("crosscheck", "A", "--starts", "0")
    assert bad.returncode == 2 and "--starts" in bad.stderr
    bad = cli("crosscheck")
    assert bad.returncode == 2 and "nothing to check" in bad.stderr


# -- parallel runs (--jobs) --------------------------------------------------------------------

def _untimed(data):
    """The report without its wall-clock timings (``seconds``), which no two runs share."""
    if isinstance(data, dict):
        return {k: _untimed(v) for k, v in data.items() if k != "seconds"}
    if isinstance(data, list):
        return [_untimed(v) for v in data]
    return data


def test_cli_jobs_2_gives_the_same_report_as_jobs_1(cli):
    """Paper models and pairs, checked in one process and in two workers: the same JSON."""
    args = ("crosscheck", "A", "B", "paper-ex4-known-angle", "--path-length", "8", "--starts",
            "4", "--json")
    one = cli(*args, "--quiet")
    two = cli(*args, "--jobs", "2")
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    assert len(one.json()["distinguishability"]) == 2
    assert json.dumps(_untimed(one.json()), sort_keys=True) == json.dumps(
        _untimed(two.json()), sort_keys=True)
    # progress still reaches stderr, one line per target as it finishes
    done = [line for line in two.stderr.splitlines() if line.startswith("crosscheck: ")]
    assert len(done) == 4 and all("(done " in line for line in done), two.stderr


@pytest.mark.parametrize("value", ["0", "-1", "100000"])
def test_cli_rejects_bad_jobs(cli, value):
    bad = cli("crosscheck", "A", "--jobs", value, "--quiet")
    assert bad.returncode == 2 and "--jobs" in bad.stderr and value in bad.stderr, bad.stderr


def test_jobs_must_be_positive():
    m = tiny("line", ["a*x + y - 1"], ["a"])
    with pytest.raises(ModelError) as exc:
        crosscheck([m], jobs=0, use_base=False)
    assert exc.value.field == "jobs"


def _explodes():
    raise RuntimeError("planted failure")


def _dies():
    import os

    os._exit(3)


@pytest.mark.parametrize("failure, text", [(_explodes, "planted failure"), (_dies, "died")])
def test_a_failing_worker_is_named_not_a_hang(monkeypatch, failure, text):
    """Workers are forked, so a patched check runs in them; the parent names the target."""
    import multiprocessing

    from cas_plugin.errors import ComputationError
    from cas_plugin.numeric import crosscheck as module

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("needs the fork start method")
    real = module.check_identifiability

    def planted(model, **kwargs):
        return failure() if model.name == "line" else real(model, **kwargs)

    monkeypatch.setattr(module, "check_identifiability", planted)
    models = [tiny("line", ["a*x + y - 1"], ["a"]), tiny("other", ["x + a*y - 1"], ["a"])]
    with pytest.raises(ComputationError) as exc:
        crosscheck(models, jobs=2, use_base=False, path_length=6, starts=3)
    assert text in str(exc.value) and "identifiability line" in str(exc.value)


# -- the whole library ------------------------------------------------------------------------

def _chain(pairs):
    """Paper pairs, given conditions, and each model with the next one on its sensor set."""
    keep, seen = [], set()
    for a, b, g in pairs:
        paper = a.name.startswith("paper-") and b.name.startswith("paper-")
        if g or paper or a.name not in seen:
            keep.append((a, b, g))
            seen.add(a.name)
    return keep


@pytest.mark.slow
def test_whole_library_agrees(repo_root):
    """CI run over the library: every model (paper + catalogue) and a chain of pairs.

    Small path length and start count; the complete pair run is ``cas-plugin crosscheck
    --all`` (minutes).  Symbolic verdicts come from the shipped theorem base where it holds
    the model, else the engine.  Every check must have numeric evidence and agree; ``limit``
    and ``real-vs-complex`` findings are explained differences, not failures.
    """
    models, pairs = library_targets(all_models=True)
    catalogue = sorted(p.stem for p in (repo_root / "library" / "principal_contacts").glob("*.yaml")
                       if p.name != "index.yaml")
    names = {m.name for m in models}
    assert {"paper-A", "paper-B", "paper-C", "paper-Cprime", "paper-D"} <= names
    assert len(names) >= 5 + len(catalogue)
    # 8 real solutions cannot all be found by 6 (retry: 24) starts; tests/engine/test_scale.py
    # finds all 8 numerically with 200
    many = {"3d-edge-edge-env2t-obj2t"}
    models = [m for m in models if m.name not in many]
    chain = _chain([(a, b, g) for a, b, g in pairs if not {a.name, b.name} & many])
    report = crosscheck(models, chain, path_length=8, starts=6)
    stale = [f.line() for f in report.findings if f.kind == "stale"]
    assert not stale, "the theorem base is stale, rebuild it:\n" + "\n".join(stale)
    bad = [f.line() for f in report.findings if f.kind == "disagreement"]
    assert not bad, "\n".join(bad)
    missing = [f.line() for f in report.findings if f.kind == "unverified"
               and "symbolic verdict" not in f.aspect]
    assert not missing, "\n".join(missing)
    assert any(c.given for c in report.distinguishability)  # the paper's eq. (28) pair
    assert len(report.distinguishability) >= len(catalogue) // 2
