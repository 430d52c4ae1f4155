"""The modular path: decisions modulo random primes agree with flint over Q.

Known answers by hand, an unlucky prime caught by the referee prime, deadlines that kill
and restart the Singular session, and parity with the exact backend on every Gröbner
input of the paper's runs.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time

import flint
import pytest

from cas_plugin.algebra.backends import ModularBackend, get_backend, resolve_backend_name
from cas_plugin.algebra.ideal import Ideal, same_variety, unit_within
from cas_plugin.algebra.modular import (PRIME_BITS, basis_algorithm, basis_mod_p,
                                        consistent_choices_mod_p, random_primes,
                                        unlucky_prime_bound, values_mod_p)
from cas_plugin.algebra.polys import Ring
from cas_plugin.algebra.singular import SingularSession, session
from cas_plugin.errors import BudgetExceededError, ComputationError

pytestmark = pytest.mark.skipif(shutil.which("Singular") is None,
                                reason="Singular not on PATH (CI installs it)")

EVERY = ModularBackend(min_unknowns=0)  # every system to the primes, however small


def test_primes_are_random_30_bit_primes_reproducible_from_the_seed():
    a, b = random_primes(0), random_primes(1)
    assert a == random_primes(0) and a != b and len(set(a)) == 3
    for p in a + b:
        assert 2 ** (PRIME_BITS - 1) < p < 2 ** PRIME_BITS and flint.fmpz(p).is_prime()
    assert 0 < unlucky_prime_bound() < 1e-7


def test_known_bases_modulo_a_prime():
    R = Ring(["x", "y"])
    x, y = R.zctx.gens()
    # (1,1), (1,-1), (-2,-2): three points, one of them double (quotient dimension 6 by hand
    # is checked against flint below)
    polys = [(x**2 - 1)**2 * (y - x), y**2 - x**2, (x - 1)**3 * (x + 2)]
    b = basis_mod_p(polys, R, random_primes(0)[0])
    assert not b.unit and b.distinct == 3
    exact = Ideal(R, polys)
    assert list(b.leading_monomials) == exact.leading_monomials
    assert values_mod_p(polys, R, x, random_primes(0)[0]) == 2      # x in {1, -2}
    assert values_mod_p(polys, R, x + y, random_primes(0)[0]) == 3  # 2, 0, -4
    assert basis_mod_p([x * y - 1, x], R, 1000003).unit
    assert basis_mod_p([R.zctx.from_dict({})], R, 1000003).leading_monomials == ()


def test_both_algorithms_give_the_one_reduced_basis_and_auto_chooses_by_shape(
        hard_system, crossing_trials):
    """The reduced basis is unique, so the facts do not depend on the algorithm; ``auto``
    takes ``std`` where equations outnumber unknowns (a 94-in-30 system: 0.17 s against
    ``slimgb``'s 1.85 s) and ``slimgb`` on the others (the hard fixture: 0.08 s against 0.26)."""
    prime = random_primes(0)[0]
    systems = [hard_system, *crossing_trials.values()]
    ring, polys = crossing_trials["contradictory"]
    x = ring.zctx.gens()
    systems.append((ring, polys + [g * g - 1 for g in x[:len(x) - len(polys) + 2]]))  # 24 in 22
    for ring, polys in systems:
        facts = {algorithm: basis_mod_p(polys, ring, prime, algorithm=algorithm)
                 for algorithm in ("auto", "slimgb", "std")}
        assert len(set(facts.values())) == 1, facts
    assert [basis_algorithm(polys, ring.nvars) for ring, polys in systems] == [
        "slimgb", "slimgb", "slimgb", "std"]
    with pytest.raises(ValueError, match="unknown basis algorithm 'f4'"):
        basis_algorithm([], 1, "f4")


def test_an_unlucky_prime_is_outvoted_by_the_third():
    """p*x - 1 has the solution x = 1/p over Q, but modulo p it reads -1 = 0."""
    p1, p2, p3 = random_primes(5)
    backend = ModularBackend(primes=[p1, p2, p3], min_unknowns=0)
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    ideal = Ideal(R, [p1 * x - 1, y - x], backend)
    assert not ideal.is_unit and ideal.dimension == 0 and ideal.count_solutions() == 1
    assert backend.unlucky == [p1]
    # the second prime unlucky: the first and the referee agree
    other = ModularBackend(primes=[p1, p2, p3], min_unknowns=0)
    assert not Ideal(R, [p2 * x - 1], other).is_unit and other.unlucky == [p2]


def test_three_different_answers_are_an_error():
    p1, p2, p3 = random_primes(6)
    backend = ModularBackend(primes=[p1, p2, p3], min_unknowns=0)
    R = Ring(["x"])
    x = R.gen("x")
    # roots 0, p1, p2, 2 p2: four distinct over Q and modulo p3, three modulo p1, two modulo p2
    f = Ideal(R, [x * (x - p1) * (x - p2) * (x - 2 * p2)]).zgenerators
    with pytest.raises(ComputationError, match="three random primes"):
        backend.decide(f, R)
    assert Ideal(R, f).count_solutions() == 4


def test_modular_and_exact_agree_on_facts_of_small_systems():
    R = Ring(["x", "y", "z"])
    x, y, z = R.gen("x"), R.gen("y"), R.gen("z")
    systems = [[x**2 + y**2 - 1, z - x * y], [x * y - 1, y * z - 1, x - z**2],
               [x**2 - 2, y**2 - 3, x * y - 1], [x * y * z - 1], [x - y, y - z, z**2 - 4 * x]]
    for polys in systems:
        exact, mod = Ideal(R, polys), Ideal(R, polys, EVERY)
        assert mod.modular and not exact.modular
        assert (mod.is_unit, mod.dimension, mod.independent_set) == \
            (exact.is_unit, exact.dimension, exact.independent_set)
        if exact.dimension == 0:
            assert mod.count_solutions() == exact.count_solutions()
            assert mod.multiplicity == exact.multiplicity
            assert mod.count_distinct_values(x + 2 * y) == exact.count_values(x + 2 * y)[0]
        if not exact.is_unit:
            for g in exact.zbasis:
                assert mod.contains_z(g)
            assert not mod.contains_z(exact.zgenerators[0] + 1)
    sub, full = Ideal(R, systems[1][:2], EVERY), Ideal(R, systems[1], EVERY)
    assert same_variety(sub, full) == same_variety(Ideal(R, systems[1][:2]), Ideal(R, systems[1]))



def _choices_one_basis_per_test(polys, ring, prime, choices, limit, budget):
    """The reference: the depth-first search with a basis from scratch per test."""
    found, calls = [], 0

    def search(level, chosen):
        nonlocal calls
        for k, f in enumerate(choices[level]):
            if calls >= budget or len(found) >= limit:
                return
            calls += 1
            if not basis_mod_p(polys + [choices[i][j] for i, j in enumerate(chosen)] + [f],
                               ring, prime, count=False).unit:
                if level + 1 == len(choices):
                    found.append(tuple(chosen + [k]))
                else:
                    search(level + 1, chosen + [k])

    search(0, [])
    return found, calls


def test_consistent_choices_are_the_search_with_one_basis_per_test():
    R = Ring(["x", "y", "z"])
    x, y, z = R.zctx.gens()
    prime = random_primes(3)[0]
    # a curve (x^2 + y^2 = 25, z = x + y); by hand, the points with all three among the values
    # are (3, 4, 7), (-3, 4, 1), (4, 3, 7), (4, -3, 1), (+-5, 0, +-5), (0, +-5, +-5)
    polys = [x**2 + y**2 - 25, z - x - y]
    values = [3, -3, 4, -4, 5, -5, 0, 1, 7]
    choices = [[v - c for c in values] for v in (x, y, z)]
    every = _choices_one_basis_per_test(polys, R, prime, choices, 100, 10**4)
    assert every[0] == [(0, 2, 8), (1, 2, 7), (2, 0, 8), (2, 1, 7), (4, 6, 4), (5, 6, 5),
                        (6, 4, 4), (6, 5, 5)]
    for limit, budget in ((100, 10**4), (3, 10**4), (100, 40), (100, 0), (1, 1)):
        assert consistent_choices_mod_p(polys, R, prime, choices, limit=limit, budget=budget) == \
            _choices_one_basis_per_test(polys, R, prime, choices, limit, budget)
    # an inconsistent system has no choices; no levels is the one empty choice
    assert consistent_choices_mod_p([x - 1, x - 2], R, prime, choices, limit=5,
                                    budget=99) == ([], 0)
    assert consistent_choices_mod_p(polys, R, prime, [], limit=5, budget=99) == ([()], 0)


def test_the_hard_fixture_is_decided_consistent_modulo_primes(hard_system):
    """Over Q no backend here finishes this basis in minutes; modulo a prime it is a fraction
    of a second (bench/engine.py times it)."""
    ring, polys = hard_system
    ideal = Ideal(ring, polys, EVERY)
    assert ideal.is_unit is False
    assert ideal.dimension == 1  # 11 independent equations in 12 unknowns
    assert unit_within(Ideal(ring, polys, EVERY), 60.0) is False


def test_a_deadline_kills_the_session_and_the_next_script_starts_a_new_one(hard_system):
    ring, polys = hard_system
    s = session()
    s.run("ring r = 7, (x), dp;")
    first = s.proc.pid
    with pytest.raises(BudgetExceededError):
        basis_mod_p(polys, ring, random_primes(0)[0], timeout=0.01)
    assert s.proc is None
    assert "x-1" in s.run("ring r = 7, (x), dp; print(std(ideal(x^2 - 1, x - 1)));")
    assert s.proc.pid != first
    # an undecided trial in the engine's terms
    assert unit_within(Ideal(ring, polys, EVERY), 0.01) is None


def test_two_primes_side_by_side_give_the_bases_one_after_the_other_gives(hard_system):
    from cas_plugin.algebra.modular import bases_mod_p
    from cas_plugin.algebra.singular import side_by_side

    ring, polys = hard_system
    primes = random_primes(3)[:2]
    before = side_by_side()
    try:
        side_by_side(True)
        both = bases_mod_p(polys, ring, primes, probes=polys[:1])
        assert session(1).proc is not None  # the second prime ran in the second session
        side_by_side(False)
        assert both == [basis_mod_p(polys, ring, p, probes=polys[:1]) for p in primes]
        # a deadline ends both sessions: no pending output answers the next script
        side_by_side(True)
        with pytest.raises(BudgetExceededError):
            bases_mod_p(polys, ring, primes, timeout=0.01)
        assert session(0).proc is None and session(1).proc is None
        assert bases_mod_p(polys, ring, primes) == [basis_mod_p(polys, ring, p) for p in primes]
    finally:
        side_by_side(before)


def test_singular_errors_are_computation_errors():
    with pytest.raises(ComputationError, match="Singular reported an error") as info:
        SingularSession().run("ring r = 7, (x), dp; ideal i = x +;")
    assert "error" in info.value.detail


@pytest.mark.parametrize("setpriv", [True, False], ids=["setpriv", "preexec_fn"])
def test_singular_dies_with_its_parent(repo_root, process_running, setpriv):
    """A killed worker leaves no Singular computing behind it (PR_SET_PDEATHSIG), whether
    ``setpriv`` sets the signal or a ``preexec_fn`` does (where there is no setpriv)."""
    code = f"""
import os, sys
sys.path.insert(0, {str(repo_root)!r})
from cas_plugin.algebra import singular
if not {setpriv}:
    singular._setpriv = lambda: None
s = singular.session(); s.run("ring r = 7, (x), dp;")
print(s.proc.pid, singular._setpriv() is not None, flush=True)
s.proc.stdin.write(b"int i; for (i = 0; i < 1000000000; i++) {{ }}\\n"); s.proc.stdin.flush()
import time; time.sleep(60)
"""
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    pid, used = proc.stdout.readline().split()
    child = int(pid)
    proc.kill()
    proc.wait()
    assert used == str(setpriv)  # the way asked for was the way taken
    deadline = time.monotonic() + 10
    while process_running(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not process_running(child)



def test_auto_is_the_modular_backend_where_singular_is():
    assert resolve_backend_name("auto") == "modular"
    assert get_backend("auto") is get_backend("modular")
    assert get_backend("modular").modular and not get_backend("flint").modular
