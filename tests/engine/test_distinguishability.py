"""Search internals of distinguishability and witnesses, on hand-checkable systems.

The paper's verdicts are in ``test_known_answers.py``; these tests pin the pieces that make
the catalogue build fast without changing answers: the slice proof of consistency at the
uniform strength, the prefix and pruned minimum-certificate searches and the evaluation-based
witness search on finite solution sets.  Budgeted bases are in ``test_ideal.py``.
"""

from __future__ import annotations

import shutil
import time
from fractions import Fraction
from itertools import combinations

import flint
import pytest
import sympy

from cas_plugin.algebra.backends import ModularBackend
from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.polys import Ring, Substitution, to_fmpz_primitive
from cas_plugin.engine.certificates import (LONG_TRIAL_SECONDS, QUICK_SECONDS, TRIAL_SECONDS,
                                            UnitTest, _connected, certificate_notes,
                                            shortest_contradiction, smallest_contradiction)
from cas_plugin.engine.witness import find_signed_maps
from cas_plugin.model.expressions import parse_expression


def _parse(texts, ring):
    """Integer polynomials of ``ring`` from text, through the whitelist parser."""
    symbols = {n: sympy.Symbol(n) for n in ring.names}
    return [to_fmpz_primitive(ring.from_sympy(parse_expression(t, symbols)), ring)
            for t in texts]


def test_shortest_prefix_reports_what_is_proved():
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    eqs = [to_fmpz_primitive(p, R) for p in (x - 1, y - 2, x + y, x * y)]
    test = UnitTest(R, "flint")
    n, consistent = shortest_contradiction(test, [], eqs)
    # {x-1, y-2} is consistent, adding x+y makes it contradictory
    assert (n, consistent) == (3, 2)
    # a known-consistent start skips the short prefixes and proves nothing new below it
    n, consistent = shortest_contradiction(test, [], eqs, lo=2)
    assert n == 3 and consistent >= 1


class _ShortPrefixesHard(UnitTest):
    """Quick trials of consistent systems with fewer than ``hard`` equations come back
    undecided, as the short prefixes of a uniform-strength system do at their short basis;
    ``whole`` counts the trials that are not quick."""

    def __init__(self, ring, hard):
        super().__init__(ring, "flint")
        self.hard, self.whole = hard, []

    def __call__(self, polys, quick=False, look=None, limit=None):
        if not quick:
            self.whole.append(len(polys))
        elif len(polys) < self.hard and not Ideal(self.ring, polys).is_unit:
            self.undecided += 1
            return None
        return super().__call__(polys, quick, look, limit)


@pytest.mark.parametrize("hard, whole", [(4, []), (7, [6])])
def test_prefix_search_spends_a_whole_trial_only_next_to_the_shortest(hard, whole):
    R = Ring(["x", "y", "z", "w"])
    # the first six equations leave only x = y = z = w = 0; the seventh contradicts them
    eqs = _parse(["x - y", "y - z", "z - w", "x + w", "y + 2*w", "z - 3*w", "x - 1"], R)
    test = _ShortPrefixesHard(R, hard)
    assert shortest_contradiction(test, [], eqs) == (7, 6)
    # the bisection's undecided short prefix (three equations) costs no whole trial; when the
    # prefix of six is quick-undecided too, one whole trial proves seven the shortest
    assert test.whole == whole


def test_prefix_search_goes_on_below_a_whole_trial_that_contradicts():
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    eqs = [to_fmpz_primitive(p, R) for p in (x - 1, x - 2, y, x + y, y - 1)]

    class QuickBlind(UnitTest):
        """Short bases decide nothing: every quick trial is undecided."""

        def __call__(self, polys, quick=False, look=None, limit=None):
            if quick:
                self.undecided += 1
                return None
            return super().__call__(polys, look=look, limit=limit)

    # the bisection alone ends at the whole system; the whole trials walk down to two
    assert shortest_contradiction(QuickBlind(R, "flint"), [], eqs) == (2, 1)


def _brute_force_minimum(polys, ring):
    for size in range(1, len(polys) + 1):
        for combo in combinations(range(len(polys)), size):
            if Ideal(ring, [polys[k] for k in combo]).is_unit:
                return size
    return None


@pytest.mark.parametrize("texts", [
    # {x*y-1, x} and {z-2, z-3} are the two smallest contradictions
    ["x*y - 1", "x", "y - 1", "z - 2", "z - 3"],
    # disconnected consistent pieces around one contradiction of size 3
    ["x**2 - 1", "y - 5", "x - y", "z**2 + 1", "x + 1", "z*x - 4"],
    # only the whole set is contradictory
    ["x + y + z - 1", "x - y", "y - z", "3*z - 2"],
])
def test_minimum_certificate_matches_brute_force(texts):
    R = Ring(["x", "y", "z"])
    polys = _parse(texts, R)
    labels = [f"e{i}" for i in range(len(polys))]
    cert, minimum, minimal = smallest_contradiction(UnitTest(R, "flint"), polys, labels)
    assert minimum and minimal
    chosen = [polys[labels.index(c)] for c in cert]
    assert Ideal(R, chosen).is_unit
    assert len(cert) == _brute_force_minimum(polys, R)


@pytest.mark.parametrize("try_limit, seconds, minimum_search_trials", [
    (9, 0.0, 9),  # it can end: its nine bases, whatever the time for one that cannot
    (5, 10.0, 5),  # it cannot: the first five, all consistent
    (5, 0.0, 0),  # it cannot, and has no time: none
])
def test_a_minimum_search_that_cannot_end_gets_its_own_time(try_limit, seconds,
                                                             minimum_search_trials):
    R = Ring(["x", "y", "a", "b"])
    # the contradiction x = y, x + y = 2, x - 2y + 7 = 0 comes first: the deletion filter
    # drops b and a (two contradictory trials), then proves {e0, e1}, {e0, e2}, {e1, e2}
    # consistent (three trials).  Below size 3, the two singletons {a}, {b} and the seven
    # pairs not within those sets are the candidates: 9 bases, more than a limit of 5
    polys = _parse(["x - y", "x + y - 2", "x - 2*y + 7", "a", "b"], R)
    labels = [f"e{i}" for i in range(len(polys))]
    is_unit = UnitTest(R, "flint")
    cert, minimum, minimal = smallest_contradiction(is_unit, polys, labels, try_limit=try_limit,
                                                    connected_only=False, endless_seconds=seconds)
    ends = try_limit == 9
    assert cert == ["e0", "e1", "e2"] and minimal and minimum is ends
    assert is_unit.trials == 5 + minimum_search_trials
    (note,) = certificate_notes(is_unit, minimum, minimal, "at most 5 bases") or [None]
    if ends:
        assert is_unit.endless == "" and note is None
    else:
        assert is_unit.endless == ("more than 5 smaller subsets would each need a basis; the "
                                   f"smallest were tried for {seconds:g} s")
        assert note.endswith("could not end within its limits (at most 5 bases), as more than "
                             f"5 smaller subsets would each need a basis; the smallest were tried "
                             f"for {seconds:g} s")


def test_sets_known_consistent_spare_the_deletion_filter_their_trials():
    R = Ring(["x", "y"])
    polys = _parse(["x - 1", "y - 1", "x + y - 3"], R)
    labels = ["a", "b", "c"]
    # a prefix search proved {a, b} consistent: the deletion of c needs no trial
    for known, trials in (([], 3), ([range(2)], 2)):
        is_unit = UnitTest(R, "flint")
        assert smallest_contradiction(is_unit, polys, labels, consistent=known) == (
            labels, True, True)
        assert is_unit.trials == trials


class _LargeConsistentUndecided(UnitTest):
    """Trials that are consistent and have at least ``large`` equations come back undecided,
    as the consistent trials of many unknowns do at their time limit."""

    def __init__(self, ring, large):
        super().__init__(ring, "flint")
        self.large, self.limits = large, []

    def __call__(self, polys, quick=False, look=None, limit=None):
        self.limits.append(limit)
        if len(polys) >= self.large and not Ideal(self.ring, polys).is_unit:
            self.undecided += 1
            return None
        return super().__call__(polys, quick, look, limit)


def test_a_whole_trial_skips_the_short_basis_its_quick_trial_left_undecided(monkeypatch):
    import cas_plugin.engine.certificates as certificates

    R = Ring(["x", "y"])
    polys = _parse(["x - 1", "y - 2"], R)
    is_unit = UnitTest(R, "flint")
    is_unit.seconds = TRIAL_SECONDS  # time-limited, as trials of many unknowns are
    short = []

    def blind_short_basis(ideal, seconds):
        short.append(seconds == QUICK_SECONDS)
        return None if seconds == QUICK_SECONDS else ideal.is_unit

    monkeypatch.setattr(certificates, "unit_within", blind_short_basis)
    assert is_unit(polys, quick=True) is None
    # the deletion filter's second pass: the same polynomials, whole; the point proves them
    # consistent (Krawczyk) without the short basis a second time
    assert is_unit(list(polys)) is False and short == [True]
    assert is_unit.proved_numerically == 1


def test_a_search_looks_for_a_point_only_once_one_of_its_short_bases_was_undecided(monkeypatch):
    import cas_plugin.engine.certificates as certificates

    R = Ring(["x", "y"])
    consistent, other = _parse(["x - 1", "y - 2"], R), _parse(["x*y - 1", "x - y"], R)
    is_unit = UnitTest(R, "flint")
    is_unit.seconds = TRIAL_SECONDS  # time-limited, as trials of many unknowns are
    looks, blind = [], []
    has_point = UnitTest._has_point

    def recorded(self, polys, seconds, *args, **kwargs):
        looks.append(kwargs.get("real_only", False))
        return has_point(self, polys, seconds, *args, **kwargs)

    monkeypatch.setattr(UnitTest, "_has_point", recorded)
    monkeypatch.setattr(certificates, "unit_within", lambda ideal, seconds: (
        None if blind and seconds == QUICK_SECONDS else ideal.is_unit))
    assert is_unit(consistent) is False and looks == []  # short bases decide: no look
    blind.append(True)
    assert is_unit(other, quick=True) is None and looks == []  # a quick trial never looks
    blind.clear()
    assert is_unit(list(consistent)) is False and looks == [True]  # now the whole trial looks


@pytest.mark.parametrize("large, minimal", [(5, True), (1, False)])
def test_undecided_deletions_are_tried_again_from_the_smaller_set(large, minimal):
    R = Ring(["x", "y", "z", "w"])
    # the contradiction {x - 1, x - 2} comes last, so the deletion filter tries to drop its
    # equations first, from five others: consistent trials of five equations, undecided
    polys = _parse(["y", "z", "y + z", "w", "x - 1", "x - 2"], R)
    labels = [f"e{i}" for i in range(len(polys))]
    is_unit = _LargeConsistentUndecided(R, large)
    cert, minimum, claimed = smallest_contradiction(is_unit, polys, labels)
    assert cert == ["e4", "e5"]
    # tried again from {x - 1, x - 2}, each deletion is a decided trial of one equation;
    # when every consistent trial is undecided, both are tried once more (the set shrank),
    # then once with long trials (the set did not shrink), and stay kept without a claim
    assert is_unit.undecided == (2 if minimal else 6)
    long = [LONG_TRIAL_SECONDS] * 2
    assert (is_unit.limits[-2:] == long) is not minimal and is_unit.limits.count(None) == (
        len(is_unit.limits) - (0 if minimal else 2))
    assert (claimed, minimum, is_unit.kept) == ((True, True, 0) if minimal else (False, False, 2))


def test_connected_groups_by_shared_variables():
    supports = [frozenset({0}), frozenset({1}), frozenset({0, 1}), frozenset({2})]
    assert _connected((0, 2, 1), supports)
    assert not _connected((0, 1), supports)
    assert not _connected((0, 2, 3), supports)


def test_uniform_slice_proves_consistency_and_unit_comes_from_the_full_system():
    # unknowns (p, q); the slice p := 2 stands for the generic point of the source
    R = Ring(["p", "q"])
    p, q = R.gen("p"), R.gen("q")
    small = Ring(["q"])
    test = UnitTest(R, "flint", (Substitution(R, {"p": Fraction(2)}, small), small))
    assert test([to_fmpz_primitive(q - p, R)]) is False
    # contradictory only at p = 2: the slice says unit, the full system is consistent
    assert test([to_fmpz_primitive((p - 2) * q - 1, R)]) is False
    assert test([to_fmpz_primitive(q - p, R), to_fmpz_primitive(q - p - 1, R)]) is True


def test_the_uniform_slice_is_given_up_at_the_trial_limit(hard_system):
    # the slice is the 12-unknown hard fixture (consistent; over Q no basis in minutes):
    # unbounded, it held a catalogue search for 204 s; bounded, the trial ends in seconds
    ring, polys = hard_system
    R = Ring(list(ring.names) + ["p"])
    lifted = [flint.fmpz_mpoly(str(f), R.zctx) for f in polys]
    lifted.append(to_fmpz_primitive(R.gen("p") - 2, R))
    test = UnitTest(R, "flint", (Substitution(R, {"p": Fraction(2)}, ring), ring))
    assert test.seconds == TRIAL_SECONDS  # 13 unknowns: every trial is time-limited
    start = time.monotonic()
    assert test(lifted) is not True  # consistent, proved by a point or undecided
    assert time.monotonic() - start < 6 * TRIAL_SECONDS


def test_signed_maps_on_a_finite_solution_set():
    # solutions (q1, q2) = (2/3, -5/7) and (-2/3, 5/7), with p1 = 2/3, p2 = 5/7
    R = Ring(["q1", "q2"])
    q1, q2 = R.gen("q1"), R.gen("q2")
    ideal = Ideal(R, [q1 ** 2 - flint.fmpq(4, 9), q2 + flint.fmpq(15, 14) * q1])
    maps = find_signed_maps(ideal, ["q1", "q2"], {"p1": Fraction(2, 3), "p2": Fraction(5, 7)},
                            {"q1": "p1", "q2": "p2"})
    assert maps == [{"q1": "p1", "q2": "-p2"}, {"q1": "-p1", "q2": "p2"}]
    # no signed map when a coordinate is not +-p, 0 or +-1
    ideal = Ideal(R, [q1 - flint.fmpq(2, 3), q2 - flint.fmpq(1, 2)])
    assert find_signed_maps(ideal, ["q1", "q2"],
                            {"p1": Fraction(2, 3), "p2": Fraction(5, 7)}) == []



@pytest.mark.skipif(shutil.which("Singular") is None,
                    reason="Singular not on PATH (CI installs it)")
def test_signed_maps_on_a_family_are_the_same_modulo_a_prime_and_over_q():
    # q1^2 + q2^2 = 1, q3 = q1 q2 (a curve) at p = (3/5, 4/5, 12/25): by hand, q1 = +-p1 or
    # +-p2 with q2 the other (either sign) and q3 = +-p3 to match, then (0, +-1, 0), (+-1, 0, 0)
    R = Ring(["q1", "q2", "q3"])
    q1, q2, q3 = R.gen("q1"), R.gen("q2"), R.gen("q3")
    polys = [q1 ** 2 + q2 ** 2 - 1, q3 - q1 * q2]
    point = {"p1": Fraction(3, 5), "p2": Fraction(4, 5), "p3": Fraction(12, 25)}
    expected = [("p1", "p2", "p3"), ("p1", "-p2", "-p3"), ("-p1", "p2", "-p3"),
                ("-p1", "-p2", "p3"), ("p2", "p1", "p3"), ("p2", "-p1", "-p3"),
                ("-p2", "p1", "-p3"), ("-p2", "-p1", "p3"), ("0", "1", "0"), ("0", "-1", "0"),
                ("1", "0", "0"), ("-1", "0", "0")]
    exact = Ideal(R, polys)
    modular = Ideal(R, polys, ModularBackend(min_unknowns=0))
    assert modular.modular and not exact.modular and exact.dimension == 1
    # 30 tests reach the second map: q1 = p1 is test 1, q2 = p2 test 4, q3 = p3 test 9, ...,
    # q3 = -p3 under q2 = -p2 test 20, then q2's last five and q1 = -p1, q2 = p1 (29, 30)
    for limit, budget, found in ((20, 4000, 12), (5, 4000, 5), (20, 30, 2)):
        maps = [find_signed_maps(ideal, ["q1", "q2", "q3"], point, limit=limit, budget=budget)
                for ideal in (exact, modular)]
        assert maps[0] == maps[1]
        assert [tuple(m[t] for t in ("q1", "q2", "q3")) for m in maps[0]] == expected[:found]


# ---------------------------------------------------------------- the other direction's witness
def _model(mapping):
    from cas_plugin.model.contact_model import model_from_mapping

    return model_from_mapping(mapping)


def test_the_inverse_witness_is_proved_for_the_other_direction(paper_model):
    from cas_plugin.engine.distinguishability import distinguishability

    r = distinguishability(paper_model("Cprime"), paper_model("D"))
    forward = r.directions["a_to_b"]["generic"]
    backward = r.directions["b_to_a"]["generic"]
    assert forward.witness == {"q1": "p1", "q2": "p2", "q3": "p4", "q4": "-p3", "q7": "p7",
                               "q8": "p8", "q9": "p9", "q10": "p10"}
    # p = phi^-1(q), in the parameter order of C' and proved, not assumed
    assert backward.witness == {"p1": "q1", "p2": "q2", "p3": "-q4", "p4": "q3", "p7": "q7",
                                "p8": "q8", "p9": "q9", "p10": "q10"}
    assert backward.witness_proved
    assert any("inverse of the other direction's witness" in n for n in backward.notes)
    assert not any("inverse" in n for n in forward.notes)


# (model a, model b, witness a -> b, verdict b -> a): neither inverse may be taken
NO_INVERSE = [
    # b -> a: p = q would need q1^2 + q2^2 = 1 for every q: the inverse fails its proof, and
    # at a generic q the coefficients contradict H_a
    ({"name": "a", "sensors": ["x", "y"], "parameters": ["p1", "p2"],
      "equations": ["x - p1 - p2*y"], "constraints": ["p1**2 + p2**2 - 1"]},
     {"name": "b", "sensors": ["x", "y"], "parameters": ["q1", "q2"],
      "equations": ["x - q1 - q2*y"]},
     {"q1": "p1", "q2": "p2"}, "contradiction"),
    # q2 = 0 is not invertible; F_A = x - p1 cannot produce the q2*x^2 term of a generic b
    ({"name": "a", "sensors": ["x"], "parameters": ["p1"], "equations": ["x - p1"]},
     {"name": "b", "sensors": ["x"], "parameters": ["q1", "q2"],
      "equations": ["x - q1 + q2*x**2"]},
     {"q1": "p1", "q2": "0"}, "contradiction"),
]


@pytest.mark.parametrize("a, b, witness, backward", NO_INVERSE)
def test_no_inverse_shortcut_where_the_inverse_does_not_hold(a, b, witness, backward):
    from cas_plugin.engine.distinguishability import DirectionVerdict, distinguishability

    r = distinguishability(_model(a), _model(b))
    forward = r.directions["a_to_b"]["generic"]
    back = r.directions["b_to_a"]["generic"]
    assert forward.verdict is DirectionVerdict.WITNESS and forward.witness == witness
    assert back.verdict.value == backward
    assert not any("inverse" in n for n in back.notes)


def test_certificate_notes_tell_minimal_from_minimum():
    R = Ring(["x"])
    is_unit = UnitTest(R, "flint")
    assert certificate_notes(is_unit, True, True, "limits") == []
    (minimal,) = certificate_notes(is_unit, False, True, "at most 200 bases")
    assert "is minimal (no equation can be dropped)" in minimal and "at most 200 bases" in minimal
    assert "may not be minimal" not in minimal
    is_unit.kept = 2
    (kept,) = certificate_notes(is_unit, False, False, "limits")
    assert kept.startswith("2 trial systems") and "may not be minimal" in kept
