"""Gröbner backends agree: flint vs sympy, and Singular when it is installed.

The paper systems are the very ones the engine builds: a recording backend
captures every system handed to Gröbner during the paper's identifiability and
distinguishability runs, and each backend must return the same reduced basis.
"""

from __future__ import annotations

import random
import shutil
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import pytest

from cas_plugin.algebra import backends
from cas_plugin.algebra.backends import (FlintBackend, available_backends, format_singular_poly, get_backend,
                                         parse_singular_poly)
from cas_plugin.algebra.ideal import Ideal
from cas_plugin.algebra.polys import Ring
from cas_plugin.engine.distinguishability import distinguishability
from cas_plugin.engine.identifiability import identifiability
from cas_plugin.errors import ComputationError
from cas_plugin.model.contact_model import load_model

PAPER_DIR = Path(__file__).resolve().parents[2] / "library" / "paper"
HAVE_SINGULAR = shutil.which("Singular") is not None
needs_singular = pytest.mark.skipif(not HAVE_SINGULAR,
                                    reason="Singular not on PATH (CI installs it)")
OTHERS = ["sympy", pytest.param("singular", marks=needs_singular)]


class RecordingBackend(FlintBackend):
    """The flint backend, keeping every system it was asked to solve."""

    def __init__(self):
        self.systems = []

    # the engine calls groebner_z (integer polynomials) where the backend has it
    if hasattr(FlintBackend, "groebner_z"):
        def groebner_z(self, zpolys, ring):
            self.systems.append((list(zpolys), ring))
            return super().groebner_z(zpolys, ring)
    else:  # pragma: no cover - the rational-only interface
        def groebner(self, polys, ring):
            self.systems.append((list(polys), ring))
            return super().groebner(polys, ring)


def _distinct(systems):
    seen, out = set(), []
    for polys, ring in systems:
        key = (ring.names, tuple(sorted(str(p) for p in polys)))
        if key not in seen:
            seen.add(key)
            out.append((polys, ring))
    return out


@lru_cache(maxsize=None)
def paper_systems(case: str, limit: int = 10):
    """Distinct Gröbner inputs of one paper run: the largest ones (by length and variables)."""
    rec = RecordingBackend()
    names = case.split("/")
    models = [load_model(PAPER_DIR / f"{n}.yaml") for n in names[0].split("-")]
    if len(models) == 1:
        identifiability(models[0], backend=rec)
    else:
        distinguishability(*models, given=names[1] if len(names) > 1 else None, backend=rec)
    systems = _distinct(rec.systems)
    # the longest systems and those in the most variables (e.g. Rabinowitsch radical tests)
    by_length = sorted(systems, key=lambda s: (len(s[0]), s[1].nvars), reverse=True)
    by_vars = sorted(systems, key=lambda s: (s[1].nvars, len(s[0])), reverse=True)
    chosen = by_length[:limit // 2] + by_vars[:limit // 2]
    return [s for i, s in enumerate(chosen) if all(s is not t for t in chosen[:i])]


def as_text(basis):
    return [str(g) for g in basis]


def assert_reduced(basis, ring):
    """Monic, and no term of an element divisible by another element's leading monomial."""
    lms = [g.monoms()[0] for g in basis]
    for g, lm in zip(basis, lms):
        assert g.leading_coefficient() == 1
        for other in lms:
            if other is lm:
                continue
            for m in g.monoms():
                assert not all(a >= b for a, b in zip(m, other)), (str(g), other)


CASES = ["A", "C", "Cprime", "A-B", "Cprime-D", "Cprime-D/p3=q3,p4=q4"]


@pytest.mark.parametrize("backend", OTHERS)
@pytest.mark.parametrize("case", CASES)
def test_same_reduced_basis_on_paper_systems(case, backend):
    systems = paper_systems(case)
    assert systems, "the run made no Gröbner call"
    flint_b, other = get_backend("flint"), get_backend(backend)
    for polys, ring in systems:
        reference = flint_b.groebner(polys, ring)
        assert_reduced(reference, ring)
        assert as_text(other.groebner(polys, ring)) == as_text(reference), ring


def test_paper_systems_are_not_trivial():
    # the comparison above must cover the large systems, not just units and linear ones
    sizes = {case: max(len(polys) for polys, _ in paper_systems(case)) for case in CASES}
    assert sizes["C"] >= 30 and sizes["Cprime-D"] >= 30
    flint_b = get_backend("flint")
    units = [flint_b.groebner(p, r) == [r.one()] for p, r in paper_systems("A-B")]
    assert any(units) and not all(units)


def _random_system(rng: random.Random):
    n = rng.randint(1, 3)
    ring = Ring([f"v{i}" for i in range(n)])
    polys = []
    for _ in range(rng.randint(1, 3)):
        terms = {}
        for _ in range(rng.randint(1, 4)):
            monom = tuple(rng.randint(0, 2) for _ in range(n))
            if sum(monom) <= 3:
                terms[monom] = rng.randint(-5, 5) or 1
        if rng.random() < 0.3:
            terms[(0,) * n] = rng.randint(-3, 3) or 1
        poly = ring.from_terms({m: Fraction(c, rng.choice([1, 1, 2, 3]))
                                for m, c in terms.items()})
        if not poly.is_zero():
            polys.append(poly)
    return polys, ring


RANDOM_SYSTEMS = [_random_system(random.Random(seed)) for seed in range(60)]


@pytest.mark.parametrize("backend", OTHERS)
def test_same_reduced_basis_on_random_small_systems(backend):
    flint_b, other = get_backend("flint"), get_backend(backend)
    kinds = set()
    for polys, ring in RANDOM_SYSTEMS:
        reference = flint_b.groebner(polys, ring)
        assert_reduced(reference, ring)
        assert as_text(other.groebner(polys, ring)) == as_text(reference), [str(p) for p in polys]
        ideal = Ideal(ring, polys)
        kinds.add("unit" if ideal.is_unit else f"dim{ideal.dimension}")
    assert {"unit", "dim0"} <= kinds and len(kinds) >= 3  # the sample covers several cases


def test_known_basis():
    # x^2 - 1, y - x: reduced degrevlex basis {x - y, y^2 - 1} (x > y)
    R = Ring(["x", "y"])
    x, y = R.gen("x"), R.gen("y")
    for name in available_backends():
        assert as_text(get_backend(name).groebner([x ** 2 - 1, y - x], R)) == ["y^2 - 1", "x - y"]
        assert get_backend(name).groebner([x, x - 1], R) == [R.one()]
        assert get_backend(name).groebner([R.zero()], R) == []


# sympy needs ~20 s for all of C's systems and Singular ~5 s for C' (process start-ups):
# those pairs are covered by the system-by-system comparison above
@pytest.mark.parametrize("name, backend", [
    ("A", "sympy"), ("Cprime", "sympy"),
    pytest.param("A", "singular", marks=needs_singular),
    pytest.param("C", "singular", marks=needs_singular),
])
def test_whole_identifiability_run_agrees(paper_model, name, backend):
    ours = identifiability(paper_model(name)).to_dict()
    theirs = identifiability(paper_model(name), backend=backend).to_dict()
    for d in (ours, theirs):
        # both levels agree; the probability statement names the backend's own terms
        for level in (d, d["data"]):
            level.pop("backend"), level.pop("probability")
        d.pop("seconds")
    assert theirs == ours


@pytest.mark.parametrize("backend", ["sympy"])
def test_whole_distinguishability_run_agrees(paper_model, backend):
    ours = distinguishability(paper_model("Cprime"), paper_model("D")).to_dict()
    theirs = distinguishability(paper_model("Cprime"), paper_model("D"), backend=backend).to_dict()
    for d in (ours, theirs):
        # both levels agree; the probability statement names the backend's own terms
        for level in (d, d["data"]):
            level.pop("backend"), level.pop("probability")
        d.pop("seconds")
    assert theirs == ours


def test_backend_selection(monkeypatch):
    assert available_backends()[:2] == ["flint", "sympy"]
    assert ("singular" in available_backends()) == HAVE_SINGULAR
    assert get_backend("flint").name == "flint" and get_backend("sympy").name == "sympy"
    b = FlintBackend()
    assert get_backend(b) is b
    with pytest.raises(ValueError, match="unknown backend 'maple'"):
        get_backend("maple")
    monkeypatch.setattr(backends, "singular_path", lambda: None)
    monkeypatch.setattr(backends, "_SHARED", {})  # a machine without Singular, from the start
    for name in ("singular", "modular"):
        with pytest.raises(ComputationError, match="Singular is not on PATH"):
            get_backend(name)
    # without Singular, auto is the exact flint backend
    assert get_backend("auto").name == "flint" and "modular" not in available_backends()


def test_singular_output_parsing():
    R = Ring(["a", "b", "c"])
    a, b, c = R.gen("a"), R.gen("b"), R.gen("c")
    names = ["v1", "v2", "v3"]
    assert parse_singular_poly("2*v1^2*v2-1/3", R, names) == 2 * a ** 2 * b - R.constant(
        Fraction(1, 3))
    assert parse_singular_poly("-v3^2+v1*v2", R, names) == a * b - c ** 2
    assert parse_singular_poly("", R, names).is_zero()
    assert format_singular_poly(a * b - c ** 2, names) in ("(1)*v1^1*v2^1+(-1)*v3^2",
                                                           "(-1)*v3^2+(1)*v1^1*v2^1")
