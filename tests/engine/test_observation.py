"""Observations shared within a process: one computation per inputs, the same answers.

A build's worker meets each model in some thirty pairs, so :func:`observed` computes a model's
observation once.  What makes that safe is checked here: a caller's answers equal those of a
brand-new :class:`Observation`, whatever earlier callers asked, and a failure is kept too.
"""

from __future__ import annotations

from collections import OrderedDict

import pytest

from cas_plugin.algebra.polys import Ring
from cas_plugin.engine import observation
from cas_plugin.engine.branch import NotSmoothError
from cas_plugin.engine.observation import OBSERVATIONS_HELD, Observation, observed

R = Ring.get(["p", "x", "y"])
P, X, Y = R.gen("p"), R.gen("x"), R.gen("y")
# a parabola: its monomials need jets of several orders along a line
CURVE = [Y**2 - P * X]
MONOMIALS = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (0, 3)]


@pytest.fixture
def made(monkeypatch):
    """The observations computed (not looked up) while a test runs, in an empty store."""
    calls = []
    real = Observation.__init__

    def counted(self, *args, **kwargs):
        calls.append(args)
        real(self, *args, **kwargs)

    monkeypatch.setattr(Observation, "__init__", counted)
    monkeypatch.setattr(observation, "_HELD", OrderedDict())
    return calls


def _observe(equations=CURVE, seed=0):
    return observed(R, equations, [], ["p"], ["x", "y"], [], seed)


def test_an_observation_is_computed_once_per_inputs(made):
    first, again = _observe(), _observe()
    assert len(made) == 1 and first.p_hat == again.p_hat and first.s0 == again.s0
    _observe(seed=1)
    assert len(made) == 2  # another seed is another point


def test_answers_do_not_depend_on_what_earlier_callers_asked(made):
    # the first caller asks a smaller question first: lines are drawn, their jets deepened
    first = _observe()
    first.branch.observable_space(MONOMIALS[:3])
    first.branch.observable_space(MONOMIALS)
    later = _observe()
    assert later.branch is not first.branch and later.branch.lines == []
    alone = Observation(R, CURVE, [], ["p"], ["x", "y"], [], 0)  # computed afresh
    assert later.branch.observable_space(MONOMIALS) == alone.branch.observable_space(MONOMIALS)
    assert later.chart_rank == alone.chart_rank == 1


def test_a_manifold_without_a_smooth_point_is_kept_as_a_result(made):
    parallel = [X - P, X - P - 1]  # no sensor point at any p: the manifold is empty
    for _ in range(2):
        with pytest.raises(NotSmoothError, match="empty"):
            _observe(parallel)
    assert len(made) == 1


def test_the_store_keeps_the_latest_observations_only(made):
    for seed in range(OBSERVATIONS_HELD + 1):
        _observe(seed=seed)
    _observe(seed=OBSERVATIONS_HELD)
    assert len(made) == OBSERVATIONS_HELD + 1  # the latest is still held
    _observe(seed=0)
    assert len(made) == OBSERVATIONS_HELD + 2  # the oldest was let go
