"""The lean server deciding search trials over Q: same answers as a basis here, deadlines
that hold, a replacement after a kill, and no process outliving the engine."""

from __future__ import annotations

import io
import itertools
import os
import subprocess
import time

import flint
import pytest

from cas_plugin.algebra import ideal as ideal_module
from cas_plugin.algebra import unit_server
from cas_plugin.algebra.ideal import Ideal, unit_within
from cas_plugin.algebra.polys import Ring


@pytest.fixture
def plane():
    ring = Ring(["x", "y", "z"])
    return ring, [ring.zctx.gen(i) for i in range(3)]


def test_answers_are_those_of_a_basis_computed_here(plane):
    ring, (x, y, z) = plane
    systems = [
        [x * y - 1, x],  # x = 0 leaves -1: unit
        [x * y - 1, x - 2],  # x = 2, y = 1/2
        [x**2 + y**2 - 1, x - y, 2 * x**2 - 1],  # x = y = +-1/sqrt 2: consistent
        [x**2 + y**2 - 1, x - y, x**2 - 1],  # then 2 = 1: unit
        [x * z - 1, y * z - 2, 2 * x - y + 1],  # y = 2 x and 2 x - y = -1: unit
    ]
    expected = [True, False, False, True, True]
    for system, unit in zip(systems, expected):
        assert Ideal(ring, system).is_unit is unit
        assert unit_server.decide_unit(system, 5.0) is unit


def test_trivial_systems_need_no_server(plane, monkeypatch):
    ring, (x, y, z) = plane
    monkeypatch.setattr(unit_server, "_server", lambda: pytest.fail("a server was asked"))
    assert unit_server.decide_unit([ring.zctx.from_dict({})], 1.0) is False
    assert unit_server.decide_unit([x, ring.zctx.from_dict({(0, 0, 0): 3})], 1.0) is True


def test_a_trial_past_its_deadline_is_undecided_and_the_next_server_answers(hard_system, plane):
    ring, polys = hard_system
    start = time.monotonic()
    assert unit_server.decide_unit(polys, 0.3) is None
    assert time.monotonic() - start < 2.0
    _, (x, y, z) = plane
    assert unit_server.decide_unit([x * y - 1, x], 5.0) is True
    # the killed server's polynomials are sent afresh to its successor
    assert unit_server.decide_unit(polys[:1], 5.0) is False


def test_a_server_killed_between_trials_is_replaced(plane, monkeypatch):
    ring, (x, y, z) = plane
    assert unit_server.decide_unit([x * y - 1, x], 5.0) is True
    server = unit_server._server()
    server.proc.kill()
    server.proc.wait()
    assert unit_server.decide_unit([x * y - 1, x - 2], 5.0) is False  # a new server answers
    # killed in the instant after the check that it runs: its pipe is broken, the trial
    # undecided, and the next one goes to its successor
    server = unit_server._server()
    server.proc.kill()
    server.proc.wait()
    monkeypatch.setattr(type(server.proc), "poll", lambda self: None)
    assert unit_server.decide_unit([x * y - 1, x - 2], 5.0) is None
    monkeypatch.undo()
    assert unit_server.decide_unit([x * y - 1, x], 5.0) is True


def test_unit_within_goes_to_the_server_not_to_a_fork_of_the_engine(plane, monkeypatch):
    ring, (x, y, z) = plane
    monkeypatch.setattr(os, "fork", lambda: pytest.fail("the engine forked"))
    assert unit_within(Ideal(ring, [x * y - 1, x]), 5.0) is True
    assert unit_within(Ideal(ring, [x * y - 1, x - 2]), 5.0) is False


def test_unit_within_forks_where_no_server_can_run(plane, monkeypatch):
    ring, (x, y, z) = plane

    def no_server(zpolys, seconds):
        raise OSError("no unit server in this process")

    monkeypatch.setattr(ideal_module, "decide_unit", no_server)
    assert unit_within(Ideal(ring, [x * y - 1, x]), 5.0) is True
    assert unit_within(Ideal(ring, [x * y - 1, x - 2]), 5.0) is False


def test_the_server_loop_announces_itself_and_refuses_what_it_cannot_read(monkeypatch):
    ctx = flint.fmpz_mpoly_ctx.get(("a", "b"), "degrevlex")
    a, b = ctx.gens()
    monkeypatch.setattr(unit_server, "_HELD", {})
    engine_side = unit_server._Server.__new__(unit_server._Server)  # its encoder, no process
    engine_side.sent, engine_side.keys = {}, itertools.count()
    unit, consistent = [a * b - 1, a], [a * b - 1, a - 1]
    first = engine_side.encode(unit, 1.0)
    again = engine_side.encode([unit[0], consistent[1]], 1.0)  # a * b - 1 goes by its key
    assert b'"new":[[0,' in first and b'"new":[[2,' in again and b'"g":[0,2]' in again
    requests = (first + b"\n" + again + b'1.0 {"names": ["a"], "new": [[9, "a +* 1"]], '
                b'"g": [9], "reset": false}\n' + b"1.0 not json\n"
                + b'1.0 {"names": ["a"], "new": [], "g": [7], "reset": false}\n')
    out = io.BytesIO()
    assert unit_server.serve(io.BytesIO(requests), out) == 0
    assert out.getvalue() == b"r\n1\n0\nx\nx\nx\n"
    # past HELD_POLYNOMIALS both sides start afresh: every polynomial is sent again
    monkeypatch.setattr(unit_server, "HELD_POLYNOMIALS", 3)
    fresh = engine_side.encode(consistent, 1.0)
    assert b'"reset":true' in fresh and b'"new":[[3,' in fresh and b'"g":[3,4]' in fresh


def test_the_server_dies_with_the_engine_thread_that_started_it(hard_trial_process,
                                                                process_running):
    """A killed engine must not leave a basis computing behind it (PR_SET_PDEATHSIG)."""
    proc, parent = hard_trial_process(60.0)
    deadline = time.monotonic() + 10
    servers: list[str] = []
    while not servers and time.monotonic() < deadline:  # the server boots, then computes
        time.sleep(0.2)
        servers = subprocess.run(["pgrep", "-P", str(parent)], capture_output=True,
                                 text=True).stdout.split()
    assert servers and all(process_running(s) for s in servers)
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while any(process_running(s) for s in servers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(process_running(s) for s in servers)
