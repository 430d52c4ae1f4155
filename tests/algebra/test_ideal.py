"""Ideals: budgeted unit tests (``unit_within``: decided, undecided, no orphans), and where
a small system's facts are computed (``primes``)."""

from __future__ import annotations

import shutil
import subprocess
import time

import pytest

from cas_plugin.algebra.backends import ModularBackend
from cas_plugin.algebra.ideal import Ideal, unit_within
from cas_plugin.algebra.polys import Ring


def test_unit_within_decides_small_systems_both_ways():
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    assert unit_within(Ideal(R, [x * y - 1, x]), 5.0) is True
    assert unit_within(Ideal(R, [x * y - 1, x - 2]), 5.0) is False
    assert unit_within(Ideal(R, [x * y - 1, x]), None) is True


def test_unit_within_gives_up_on_a_hard_system(hard_system):
    ring, polys = hard_system
    assert unit_within(Ideal(ring, polys), 0.3) is None


def test_a_trial_child_ends_at_its_deadline_when_the_parent_dies(hard_trial_process,
                                                                  process_running):
    """A killed worker must not leave a basis computing for hours behind it (the fork of the
    engine, where no unit server can run: tests/algebra/test_unit_server.py has the server)."""
    proc, parent = hard_trial_process(1.0, setup="""
from cas_plugin.algebra import ideal
def no_server(zpolys, seconds):
    raise OSError("no unit server")
ideal.decide_unit = no_server""")
    time.sleep(0.3)
    children = subprocess.run(["pgrep", "-P", str(parent)], capture_output=True,
                              text=True).stdout.split()
    proc.kill()
    proc.wait()
    assert children and all(process_running(c) for c in children)  # orphaned, still computing
    deadline = time.monotonic() + 10
    while any(process_running(c) for c in children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(process_running(c) for c in children)


@pytest.mark.skipif(shutil.which("Singular") is None,
                    reason="Singular not on PATH (CI installs it)")
def test_primes_send_a_small_system_to_a_modular_backend_only():
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    gens = [x**2 - 1, y - x]  # two points, (1, 1) and (-1, -1)
    backend = ModularBackend()
    assert not Ideal(R, gens, backend).modular  # 2 unknowns: exact over Q by default
    sent = Ideal(R, gens, backend, primes=True)
    assert sent.modular and not Ideal(R, gens, "flint", primes=True).modular
    calls = backend.calls
    assert (sent.is_unit, sent.dimension, sent.count_solutions()) == (False, 0, 2)
    assert backend.calls > calls  # decided modulo the primes
    assert Ideal(R, gens + [x - y - 1], backend, primes=True).is_unit
