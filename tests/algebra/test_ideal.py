"""Budgeted unit tests of ideals (``unit_within``): decided, undecided, no orphans."""

from __future__ import annotations

import subprocess
import time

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

