"""The restored catalogue variants (12 and 14 unknowns) are decided, and numerics agree.

Over Q they took more than 10 minutes and 96 s; modulo primes they are back in the
catalogue.  Their verdicts have no hand-derived answer, so the independent numeric check
(many-start fits to simulated paths, :mod:`cas_plugin.numeric`) is the reference: the same
dimension of the solution set at both levels.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cas_plugin.engine.identifiability import identifiability
from cas_plugin.model.contact_model import load_model
from cas_plugin.numeric.identifiability import identifiability_evidence

CATALOGUE = Path(__file__).resolve().parents[2] / "library" / "principal_contacts"

pytestmark = pytest.mark.skipif(shutil.which("Singular") is None,
                                reason="Singular not on PATH (CI installs it)")


@pytest.mark.parametrize("name", ["3d-edge-edge-env2t-obj2t", "3d-face-face-env2t-obj3t"])
def test_restored_variants_agree_with_the_numeric_check(name):
    model = load_model(CATALOGUE / f"{name}.yaml")
    result = identifiability(model, second_point=False)
    assert result.backend == "modular"
    assert "modulo the random 30-bit primes" in result.probability
    numeric = identifiability_evidence(model)
    assert result.dimension == numeric.coefficients.dimension
    assert result.data.dimension == numeric.data.dimension
    if result.dimension == 0:
        assert result.verdict == numeric.coefficient_verdict
    assert result.data.verdict == numeric.verdict


def test_all_eight_solutions_of_the_two_unknown_edges_are_found_numerically():
    """The count is derived by hand in tests/geometry/test_catalogue.py; 40 starts find 7 of
    the 8 basins, 200 find all."""
    model = load_model(CATALOGUE / "3d-edge-edge-env2t-obj2t.yaml")
    result = identifiability(model, second_point=False)
    numeric = identifiability_evidence(model, starts=200)
    assert result.solutions == result.real_solutions == numeric.coefficients.clusters == 8
