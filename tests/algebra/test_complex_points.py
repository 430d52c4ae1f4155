"""Proofs of consistency by certified complex points, and the trials they decide."""

import shutil

import numpy as np
import pytest

from cas_plugin.algebra.complex_points import (_circles, _newton, _Numeric, _terms,
                                              numeric_points, prove_consistent)
from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.polys import Ring
from cas_plugin.engine import certificates
from cas_plugin.engine.certificates import UnitTest, smallest_contradiction


def test_the_proof_box_holds_the_known_solution():
    # x^2 = 2, x*y = 1, z free: the box must contain (+-sqrt 2, +-1/sqrt 2) at the fixed z
    R = Ring(["x", "y", "z"])
    x, y, z = R.gen("x"), R.gen("y"), R.gen("z")
    proof = prove_consistent(R, [x**2 - 2, x * y - 1 + 0 * z])
    assert proof is not None and set(proof.centre) == {"x", "y"} and set(proof.fixed) == {"z"}
    cx, cy = proof.centre["x"], proof.centre["y"]
    root = 2 ** 0.5 if cx.real > 0 else -(2 ** 0.5)
    assert abs(cx - root) < proof.radius * 2 + 1e-12
    assert abs(cy - 1 / root) < proof.radius * 2 + 1e-12


def test_damped_steps_reach_a_zero_where_a_full_step_overshoots():
    # x^10 = 1 from x = 1/2: the full Newton step lands at x = 51.7, where |f| ~ 1e17 (a
    # start given up); halving the step until the residual falls reaches the root x = 1
    R = Ring(["x"])
    system = _Numeric([_terms(R.gen("x") ** 10 - 1)], 1)
    x = _newton(system, np.array([0.5 + 0j]))
    assert x is not None and abs(x[0] - 1) < 1e-12


def test_circle_equations_are_found_whatever_their_sign():
    R = Ring(["c", "s", "a", "b", "x"])
    c, s, a, b, x = (R.gen(n) for n in R.names)
    found = _circles([_terms(p) for p in [x * c - 1, 1 - a**2 - b**2, c**2 + s**2 - 1,
                                          c**2 + x**2 - 1, c**2 + 2 * s**2 - 1, a * b + x**2 - 1]])
    # c^2 + x^2 - 1 shares c with a pair already taken; the last two are no circles
    assert found == [(2, 3), (0, 1)]


@pytest.mark.skipif(shutil.which("Singular") is None, reason="the slice is decided modulo primes")
def test_real_angles_reach_a_zero_where_complex_starts_slide_to_infinity(crossing_trials,
                                                                        monkeypatch):
    # seven rotations (c, s on c^2 + s^2 = 1), a solution set of dimension 1: from complex
    # starts Gauss-Newton follows the asymptotes c = +-i s to coordinates of hundreds and stalls
    ring, polys = crossing_trials["consistent"]
    terms = [_terms(p) for p in polys]
    assert len(_circles(terms)) == 7
    system = _Numeric(terms, ring.nvars)
    rng = np.random.default_rng(0)
    starts = [rng.normal(size=ring.nvars) + 1j * rng.normal(size=ring.nvars) for _ in range(8)]
    assert all(_newton(system, x) is None for x in starts)
    points = [p for p in numeric_points(ring, polys, 0, 8) if p.rank < p.equations]
    assert points  # found from the real-angle starts, dependent equations there
    for point in points:
        x = np.array(point.values)
        assert np.abs(x.imag).max() == 0 and np.abs(system(x)[0]).max() < 1e-12
    # so a trial is proved consistent by a point and a slice (its basis modulo a prime has
    # dimension 1 in the rotations); the contradictory one has no point, and its basis is 1
    # the slice's basis gets 3 s, not the engine's 0.3 s: what is tested is that it decides,
    # and a loaded machine (tests run beside a library build) once took longer
    monkeypatch.setattr(certificates, "SLICE_SECONDS", 3.0)
    is_unit = UnitTest(ring, "modular", budget=20.0)
    assert is_unit._has_point(polys, 5.0) and not Ideal(ring, polys, "modular").is_unit
    ring, wrong = crossing_trials["contradictory"]
    assert list(numeric_points(ring, wrong, 0, 8)) == [] and not is_unit._has_point(wrong, 5.0)
    assert Ideal(ring, wrong, "modular").is_unit


def test_no_proof_for_contradictory_systems():
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    assert prove_consistent(R, [x**2 + y**2 - 1, x**2 + y**2 - 2]) is None
    assert prove_consistent(R, [x * y - 1, x]) is None
    assert list(numeric_points(R, [R.one() + 0 * x])) == []


def test_krawczyk_refuses_a_point_off_the_zero_set():
    # the test is rigorous: moved 1e-3 off the solution, no box of radius <= 1e-6 contracts
    from cas_plugin.algebra.complex_points import _krawczyk

    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    polys = [x**2 - 2 + 0 * y]
    import numpy as np

    near = np.array([2 ** 0.5 + 0j, 0.5 + 0j])
    assert _krawczyk(R, polys, [0], {1: 0.5 + 0j}, near) is not None
    assert _krawczyk(R, polys, [0], {1: 0.5 + 0j}, near + 1e-3) is None


def test_dependent_equations_are_proved_consistent_through_a_slice():
    # a face on a plane: three vertex equations of rank two on the solution set, in 13
    # unknowns (more than the fork limit, so trials are time-limited); the deletion filter
    # must decide every consistent trial without a full basis
    names = [f"u{i}" for i in range(13)]
    R = Ring(names)
    u = [R.gen(n) for n in names]
    plane = lambda p: u[0] * p[0] + u[1] * p[1] + u[2] * p[2] - u[3]
    f1, f2 = plane((u[4], u[5], u[6])), plane((u[7], u[8], u[9]))
    # the third equation lies in the ideal of the first two: the Jacobian drops rank on
    # the whole solution set, so Krawczyk's test cannot apply and the slice must decide
    f3 = u[12] * f1 + f2
    unit_normal = u[0] ** 2 + u[1] ** 2 + u[2] ** 2 - 1
    rows = [f1, f2, f3, unit_normal, u[10] * u[11] - 1, u[12] ** 2 - u[10]]
    contradiction = rows + [u[3] - 1, u[3] - 2]
    is_unit = UnitTest(R, "flint", budget=20.0)
    assert is_unit.seconds is not None
    labels = [f"e{i}" for i in range(len(contradiction))]
    cert, minimum, minimal = smallest_contradiction(is_unit, contradiction, labels)
    assert minimal and is_unit.undecided == 0
    assert set(cert) == {"e6", "e7"} and minimum
    # the point proofs (without the full basis) agree with the bases: a point is found and
    # proved exactly for the consistent trials, never for the contradictory ones
    for k in range(len(contradiction)):
        trial = [p for i, p in enumerate(contradiction) if i != k]
        consistent = k in (6, 7)
        assert Ideal(R, trial).is_unit is not consistent
        assert is_unit._has_point(trial, 5.0) is consistent
    # dependent equations: no Krawczyk proof, the slice decides
    trial = contradiction[:7]
    assert prove_consistent(R, trial) is None and is_unit._has_point(trial, 5.0)
