"""Modular decisions agree with the exact path over Q on every paper and catalogue model.

Every system goes to the primes here (``min_unknowns=0``), however small, against flint's
exact Gröbner bases over Q: the same verdicts, solution counts, dimensions and nu at both
levels (coefficient test and data level), and the same pair verdicts.  The two restored
catalogue variants (12 and 14 unknowns) are left out because over Q they take minutes
(bench/engine.py times them); their verdicts are checked in tests/engine/test_scale.py.  So
are the spatial models over Q that took more than 60 s each (the peg's 14-parameter vertex on
a face and four force-torque models, whose wrench minors are large): they exist for the
modular path and are checked through their tasks and tests/geometry/test_catalogue.py.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cas_plugin.algebra.backends import ModularBackend
from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.model.contact_model import load_model

LIBRARY = Path(__file__).resolve().parents[2] / "library"
RESTORED = {"3d-edge-edge-env2t-obj2t", "3d-face-face-env2t-obj3t"}
SLOW_OVER_Q = {"3d-vertex-face-env3t-obj2t", "3d-edge-face-env2t-obj2t-ft",
               "3d-face-edge-env2t-obj2t-ft", "3d-face-vertex-env0t-obj3t-ft",
               "3d-vertex-face-env3t-obj0t-ft"}
MODELS = sorted([p for p in (LIBRARY / "paper").glob("*.yaml") if p.stem in
                 {"A", "B", "C", "Cprime", "D"}]
                + [p for p in (LIBRARY / "principal_contacts").glob("*.yaml")
                   if p.stem != "index" and p.stem not in RESTORED | SLOW_OVER_Q])

pytestmark = pytest.mark.skipif(shutil.which("Singular") is None,
                                reason="Singular not on PATH (CI installs it)")


def _facts(level, data: bool):
    out = {"verdict": level.verdict.value, "solutions": level.solutions,
           "dimension": level.dimension, "nu": level.nu,
           "parameter_values": dict(level.parameter_values),
           "real_solutions": level.real_solutions}
    if not data:
        out["certificate_size"] = len(level.certificate)
    return out


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_identifiability_is_the_same_modulo_primes(path):
    model = load_model(path)
    backend = ModularBackend(min_unknowns=0)
    exact = identifiability(model, backend="flint")
    modular = identifiability(model, backend=backend)
    assert _facts(modular, False) == _facts(exact, False)
    assert _facts(modular.data, True) == _facts(exact.data, True)
    assert backend.calls > 0 and backend.unlucky == []


PAIRS = [("paper/A", "paper/B", None), ("paper/C", "paper/Cprime", None),
         ("paper/Cprime", "paper/D", None), ("paper/Cprime", "paper/D", "p3=q3,p4=q4"),
         ("principal_contacts/2d-vertex-edge-env1t-obj0t",
          "principal_contacts/2d-edge-edge-env1t-obj1t", None),
         ("principal_contacts/3d-vertex-face-env2t-obj0t",
          "principal_contacts/3d-edge-face-env2t-obj0t", None)]


@pytest.mark.parametrize("a, b, given", PAIRS)
def test_distinguishability_is_the_same_modulo_primes(a, b, given):
    ma, mb = load_model(LIBRARY / f"{a}.yaml"), load_model(LIBRARY / f"{b}.yaml")
    exact = distinguishability(ma, mb, given=given, backend="flint")
    modular = distinguishability(ma, mb, given=given, backend=ModularBackend(min_unknowns=0))
    assert modular.verdict == exact.verdict and modular.data.verdict == exact.data.verdict
    for name, d in exact.directions.items():
        assert modular.directions[name]["generic"].verdict == d["generic"].verdict
        assert modular.directions[name]["generic"].nu == d["generic"].nu
        if d["uniform"].verdict.value != "open":  # over Q, > 12 unknowns are not attempted
            assert modular.directions[name]["uniform"].verdict == d["uniform"].verdict
        assert modular.data.directions[name].verdict == exact.data.directions[name].verdict


SMALL = ["paper/A", "paper/C", "principal_contacts/2d-edge-edge-env1t-obj1t",
         "principal_contacts/3d-vertex-face-env2t-obj0t"]


@pytest.mark.parametrize("name", SMALL)
def test_small_data_level_certificate_trials_go_to_the_primes(name, monkeypatch):
    # below the primes' threshold the data-level certificate search's trials would be bases
    # over Q that cannot be stopped (a force-torque model's ran for minutes): the modular
    # backend decides them modulo its primes within a time limit, with the exact certificate
    from cas_plugin.engine import data_level
    from cas_plugin.engine.certificates import MODULAR_TRIAL_SECONDS

    model = load_model(LIBRARY / f"{name}.yaml")
    exact = identifiability(model, backend="flint")
    seen, same_variety = [], data_level.same_variety

    def spy(sub, full, seed, seconds):
        seen.append((sub.modular, full.modular, seconds))
        return same_variety(sub, full, seed, seconds)

    monkeypatch.setattr(data_level, "same_variety", spy)
    backend = ModularBackend()
    modular = identifiability(model, backend=backend)
    assert seen and all(s and not f and t == MODULAR_TRIAL_SECONDS for s, f, t in seen)
    assert modular.data.certificate == exact.data.certificate
    assert modular.data.certificate_minimum == exact.data.certificate_minimum
    assert modular.data.verdict == exact.data.verdict and backend.unlucky == []


CAPPED = [("paper/A", "paper/B"), ("principal_contacts/2d-vertex-edge-env1t-obj0t",
                                  "principal_contacts/2d-edge-edge-env1t-obj1t")]


@pytest.mark.parametrize("a, b", CAPPED)
def test_small_trials_undecided_over_q_go_to_the_primes(a, b, monkeypatch):
    # below the primes' threshold a certificate trial is exact over Q, but a force-torque
    # pair's consistent trials took minutes there: past its limit a trial goes to the
    # primes.  Here every capped trial over Q is made to time out: the primes then decide
    # all of them, and the verdicts, nu and certificates must be flint's exact ones
    from cas_plugin.engine import certificates

    ma, mb = load_model(LIBRARY / f"{a}.yaml"), load_model(LIBRARY / f"{b}.yaml")
    exact = distinguishability(ma, mb, backend="flint")
    limit, seen, unit_within = 0.375, [], certificates.unit_within

    def timed_out_over_q(ideal, seconds):
        seen.append((ideal.modular, seconds))
        if not ideal.modular and seconds == limit:
            return None
        return unit_within(ideal, seconds)

    monkeypatch.setattr(certificates, "EXACT_TRIAL_SECONDS", limit)
    monkeypatch.setattr(certificates, "unit_within", timed_out_over_q)
    backend = ModularBackend()
    modular = distinguishability(ma, mb, backend=backend)
    capped = seen.count((False, limit))
    assert capped and seen.count((True, certificates.MODULAR_TRIAL_SECONDS)) == capped
    assert modular.verdict == exact.verdict and modular.data.verdict == exact.data.verdict
    for name, d in exact.directions.items():
        for kind in ("generic", "uniform"):
            got, want = modular.directions[name][kind], d[kind]
            if want.verdict.value == "open":  # over Q, > 12 unknowns are not attempted
                continue
            assert (got.verdict, got.nu, got.certificate) == (want.verdict, want.nu,
                                                              want.certificate)
    assert backend.unlucky == []


def test_a_contact_ideal_on_the_primes_expands_at_a_real_point_with_the_same_answer():
    # an edge on a face of unknown normal has no smooth rational point at a random p: over Q
    # its zero set is proved irreducible and W read from normal forms; modulo the primes (no
    # exact basis) the branch through a real point is expanded instead.  Two independent
    # methods, one answer per direction
    P = LIBRARY / "principal_contacts"
    ma = load_model(P / "3d-edge-face-envk-obj2t.yaml")
    mb = load_model(P / "3d-face-vertex-envk-obj2t.yaml")
    exact = distinguishability(ma, mb, backend="flint")
    modular = distinguishability(ma, mb, backend=ModularBackend(min_unknowns=0))

    def methods(result):
        return {name: " ".join(d.notes) for name, d in result.data.directions.items()}

    ideal = [n for n, text in methods(exact).items() if "normal forms" in text]
    assert ideal and all("through a real point" in methods(modular)[n] for n in ideal)
    assert modular.data.verdict == exact.data.verdict
    for name, d in exact.data.directions.items():
        assert modular.data.directions[name].verdict == d.verdict
