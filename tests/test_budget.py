"""--budget bounds the whole command, reading the model included (issue 15)."""

from __future__ import annotations

import time

import pytest

from cas_plugin.cli import EXIT_COMPUTATION, run_within

HARD_MODEL = "tests/data/hard/face-face-16-unknowns.yaml"


# against the model it extends: 21.6 s unbudgeted (against itself it takes under 2 s, the
# two sides sharing one observation, and would not test the budget)
@pytest.mark.parametrize("command", [["identify", HARD_MODEL],
                                     ["distinguish", HARD_MODEL, "3d-face-face-env2t-obj3t"]])
def test_the_budget_holds_on_the_16_unknown_model(cli, repo_root, command):
    start = time.monotonic()
    result = cli(*command, "--budget", "2", cwd=repo_root)
    elapsed = time.monotonic() - start
    assert result.returncode == EXIT_COMPUTATION, result.stderr
    assert "the budget of 2 s was reached" in result.stderr
    assert elapsed < 2 + 1 + 1.0  # the budget, the 1 s allowance, the interpreter's start


def test_a_command_within_its_budget_runs_normally(cli, repo_root):
    result = cli("identify", "paper-A", "--budget", "60", cwd=repo_root)
    assert result.returncode == 0 and "globally" in result.stdout


def test_run_within_returns_the_exit_code_and_kills_at_the_deadline():
    assert run_within(5.0, lambda: 7) == 7
    start = time.monotonic()
    assert run_within(0.2, time.sleep, 30) == EXIT_COMPUTATION
    assert time.monotonic() - start < 1.2
