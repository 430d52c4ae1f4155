"""Engine benchmark: our pipeline vs a SymPy-only pipeline, and our Gröbner layer vs bare flint.

Run: ``python bench/engine.py`` (``--scale`` for the modular section alone).  Everything is measured side by side in this one run on the
same systems (same random point).  Targets (issue 2): ours >= 100x faster than SymPy-only, and
our Gröbner call <= 2x the bare python-flint call.

The data-level test (issue 13: what sensor paths on the contact manifold tell) is timed beside
the coefficient test on the same models, verdict only, one random point each, in the same
rounds; target: at most 3x the coefficient test.

A time-limited search trial over Q (issue 15: certificates and ``nu`` make hundreds per pair)
is timed in the unit server (:mod:`cas_plugin.algebra.unit_server`) beside a fork of this
process and the bare flint basis in-process; target: the server at most 2x the bare basis.

Protocol: each side computes from the loaded models, with no memo from an earlier run: ours
keeps none across calls, and SymPy's process-wide cache is cleared before each of its runs.
Each case runs three rounds of our best of 15 beside one SymPy run; the median ratio is judged.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import flint  # noqa: E402
import sympy  # noqa: E402

from cas_plugin.algebra.backends import FlintBackend  # noqa: E402
from cas_plugin.algebra.polys import evaluate, to_fmpz_primitive, value_at  # noqa: E402
from cas_plugin.algebra.sampling import Sampler  # noqa: E402
from cas_plugin.engine.data_distinction import data_distinguishability  # noqa: E402
from cas_plugin.engine.data_level import data_identifiability  # noqa: E402
from cas_plugin.engine.distinguishability import distinguishability  # noqa: E402
from cas_plugin.engine.identifiability import PreparedModel, identifiability  # noqa: E402
from cas_plugin.engine.pairs import prepare_pair  # noqa: E402
from cas_plugin.model.contact_model import load_model  # noqa: E402

PAPER = ROOT / "library" / "paper"


def best(fn, repeat=15, setup=None):
    """Smallest time of ``repeat`` runs (the machine is shared: the minimum is the stable one)."""
    times = []
    for _ in range(repeat):
        if setup is not None:
            setup()
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


# ---------------------------------------------------------------- SymPy-only reference pipeline
def sympy_coefficients(model, order):
    """All partial derivatives up to ``order`` with sympy.diff, deduplicated up to sign."""
    syms = {s: sympy.Symbol(s) for s in model.sensors}
    from itertools import combinations_with_replacement

    cache = {(): [sympy.expand(e) for e in model.equations]}
    rows, seen = [], set()
    for k in range(order + 1):
        for mi in combinations_with_replacement(range(len(model.sensors)), k):
            if mi not in cache:
                cache[mi] = [sympy.expand(sympy.diff(e, syms[model.sensors[mi[-1]]]))
                             for e in cache[mi[:-1]]]
            for e in cache[mi]:
                if e == 0 or e in seen or -e in seen:
                    continue
                seen.add(e)
                rows.append(e)
    return rows


def sympy_point(model, seed):
    """The same random point as the engine (same sampler), as a sympy substitution."""
    prep = PreparedModel(model, 0)
    sampler = Sampler(seed)
    p_hat = sampler.parameters(prep.ring, prep.constraints, model.parameters)
    s0, _ = sampler.sensor_point(prep.ring, prep.equations, model.sensors, model.angles, p_hat)
    subs = {}
    for a in model.angles:
        subs[sympy.cos(sympy.Symbol(a))] = sympy.Rational(str(s0[f"c_{a}"]))
        subs[sympy.sin(sympy.Symbol(a))] = sympy.Rational(str(s0[f"s_{a}"]))
    for s in model.positions:
        subs[sympy.Symbol(s)] = sympy.Rational(str(s0[s]))
    return {sympy.Symbol(k): sympy.Rational(str(v)) for k, v in p_hat.items()}, subs


def sympy_identifiability(model, order, seed=0):
    rows = sympy_coefficients(model, order)
    hat, at_s0 = sympy_point(model, seed)
    eqs = []
    for r in rows:
        lhs = sympy.expand(r.xreplace(at_s0))
        rhs = lhs.xreplace(hat)
        if sympy.expand(lhs - rhs) != 0:
            eqs.append(lhs - rhs)
    eqs += list(model.constraints)
    gens = [sympy.Symbol(p) for p in model.unknowns]
    gb = sympy.groebner(eqs, *gens, order="grevlex")
    lms = [g.monoms(order="grevlex")[0] for g in gb.polys]
    return _dimension(lms, len(gens))


def _dimension(lms, n):
    from itertools import combinations

    supports = [frozenset(i for i, e in enumerate(m) if e) for m in lms]
    for size in range(n, -1, -1):
        for combo in combinations(range(n), size):
            if not any(sup <= frozenset(combo) for sup in supports):
                return size
    return -1


def sympy_distinguish(a, b, order, seed=0):
    """Direction a -> b at a generic point: is the coefficient system contradictory?"""
    rows_a = sympy_coefficients_paired(a, b, order)
    hat, at_s0 = sympy_point(a, seed)
    eqs = []
    for ea, eb in rows_a:
        lhs = sympy.expand(eb.xreplace(at_s0))
        rhs = sympy.expand(ea.xreplace(at_s0).xreplace(hat))
        if sympy.expand(lhs - rhs) != 0:
            eqs.append(lhs - rhs)
    eqs += list(b.constraints)
    gb = sympy.groebner(eqs, *[sympy.Symbol(q) for q in b.unknowns], order="grevlex")
    return gb.exprs == [1]


def sympy_coefficients_paired(a, b, order):
    from itertools import combinations_with_replacement

    syms = {s: sympy.Symbol(s) for s in a.sensors}
    cache = {(): (sympy.expand(a.equations[0]), sympy.expand(b.equations[0]))}
    rows, seen = [], set()
    for k in range(order + 1):
        for mi in combinations_with_replacement(range(len(a.sensors)), k):
            if mi not in cache:
                v = syms[a.sensors[mi[-1]]]
                ea, eb = cache[mi[:-1]]
                cache[mi] = (sympy.expand(sympy.diff(ea, v)), sympy.expand(sympy.diff(eb, v)))
            ea, eb = cache[mi]
            if (ea, eb) == (0, 0) or (ea, eb) in seen or (-ea, -eb) in seen:
                continue
            seen.add((ea, eb))
            rows.append((ea, eb))
    return rows


# ---------------------------------------------------------------- Gröbner layer vs bare flint
def identifiability_system(model, seed=0):
    prep = PreparedModel(model, 10)
    R, U = prep.ring, prep.unknown_ring
    sampler = Sampler(seed)
    p_hat = sampler.parameters(R, prep.constraints, model.parameters)
    s0, _ = sampler.sensor_point(R, prep.equations, model.sensors, model.angles, p_hat)
    at = {k: v for k, v in s0.items() if k not in model.parameters}
    eqs = [evaluate(r.polys[0], R, at, U) - U.constant(value_at(r.polys[0], R, {**s0, **p_hat}))
           for r in prep.rows]
    eqs = [e for e in eqs if not e.is_zero()] + [evaluate(h, R, {}, U) for h in prep.constraints]
    return U, eqs, prep.reached


# ---------------------------------------------------------------- A/B by hand
def flint_by_hand_ab(seed=0):
    """The A/B verdict specialised by hand to these two models, in python-flint alone.

    A fixed ring, Taylor rows of the 10 multi-indices up to order 2, no closure proof, one random
    point per direction, one basis.  It shows how much of our A/B time is python-flint's own
    per-call cost (compose, conversion to integer polynomials, basis), which any engine built on
    it pays, and how much is the engine's general model handling.
    """
    import random

    names = ("p1", "p2", "p3", "p4", "p5", "q1", "q2", "q3", "q4", "q5", "c", "s", "x", "y")
    ctx = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    p1, p2, p3, p4, p5, q1, q2, q3, q4, q5, c, s, x, y = ctx.gens()
    fa = p5 + (p2 * p3 - p1 * p4) * c - (p1 * p3 + p2 * p4) * s + p2 * x - p1 * y
    fb = q5 + (q1 * q4 - q2 * q3 + q2 * x - q1 * y) * c - (q1 * q3 + q2 * q4 - q1 * x - q2 * y) * s
    trig = c ** 2 + s ** 2 - 1
    ic, is_, ix, iy = (names.index(v) for v in ("c", "s", "x", "y"))
    derivs = (lambda f: (c * f.derivative(is_) - s * f.derivative(ic)) % trig,
              lambda f: f.derivative(ix), lambda f: f.derivative(iy))
    rng = random.Random(seed)

    def rational():
        return flint.fmpq(rng.choice([-1, 1]) * rng.randint(1, 40), rng.randint(1, 40))

    def circle():
        a, b = rng.randint(2, 40), rng.randint(1, 40)
        return flint.fmpq(b * b - a * a, a * a + b * b), flint.fmpq(2 * a * b, a * a + b * b)

    def direction(f_src, src, f_dst, dst):
        point = dict(zip(src[:2], circle()))
        point.update({v: rational() for v in src[2:]})
        point["c"], point["s"] = circle()
        point["x"] = rational()
        # y from F_src = 0 (it enters linearly)
        args = [point.get(n, flint.fmpq(0)) for n in names]
        slope = f_src.derivative(iy)(*args)
        point["y"] = -f_src(*args) / slope
        args = [point.get(n, flint.fmpq(0)) for n in names]
        zctx = flint.fmpz_mpoly_ctx.get(dst, "degrevlex")
        qctx = flint.fmpq_mpoly_ctx.get(dst, "degrevlex")
        images = [qctx.gen(dst.index(n)) if n in dst else
                  (qctx.constant(point[n]) if n in ("c", "s", "x", "y") else qctx.constant(0))
                  for n in names]
        # distinct multi-indices only (each extended by sensors from its last one on)
        rows, level = [], [(0, f_src, f_dst)]
        for _ in range(3):
            rows += [(a, b) for _, a, b in level]
            level = [(k, derivs[k](a), derivs[k](b)) for last, a, b in level
                     for k in range(last, 3)]
        eqs = [zctx.from_dict({(2, 0, 0, 0, 0): 1, (0, 2, 0, 0, 0): 1, (0,) * 5: -1})]
        for a, b in rows:
            e = b.compose(*images, ctx=qctx) - a(*args)
            if not e.is_zero():
                terms = e.to_dict()
                den = 1
                for v in terms.values():
                    den = den * int(v.q) // math.gcd(den, int(v.q))
                eqs.append(zctx.from_dict({k: int(v * den) for k, v in terms.items()}))
        basis = flint.fmpz_mpoly_vec(eqs, zctx).buchberger_naive().autoreduction()
        return len(basis) == 1 and basis[0].is_constant()

    src_a, src_b = ("p1", "p2", "p3", "p4", "p5"), ("q1", "q2", "q3", "q4", "q5")
    return direction(fa, src_a, fb, src_b) and direction(fb, src_b, fa, src_a)


ROUNDS = 3


def side_by_side(ours, reference, check):
    """Ratios of ``ROUNDS`` rounds, each timing ours (best of 15) next to one cold reference run.

    SymPy memoizes expansions and derivatives process-wide: without clearing, a repeated run of
    the reference reuses the previous run's results (and the first one those of model loading
    and earlier cases), while our engine keeps no memo across calls.  Clearing the cache before
    each reference run makes it compute what it reports, as every run of ours does.

    A burst of load from another user of the machine slows whichever side runs during it; taking
    the median of per-round ratios keeps one burst from deciding the result either way.
    """
    rounds = []
    for _ in range(ROUNDS):
        t_ours, result = best(ours)
        t_ref, answer = best(reference, 1, setup=sympy.core.cache.clear_cache)
        check(result, answer)
        rounds.append((t_ours, t_ref))
    return rounds


def main():
    L = lambda n: load_model(PAPER / f"{n}.yaml")
    A, B, C, Cp, D = L("A"), L("B"), L("C"), L("Cprime"), L("D")
    print(f"engine benchmark (2-core shared machine): {ROUNDS} rounds per case, each our best of 15 "
          "runs beside one SymPy-only run from a cleared cache; the median ratio is judged")
    cases = []
    U, eqs, reached = identifiability_system(C)

    def same_dimension(r, dim):
        assert dim == r.dimension == 1, (dim, r.dimension)

    cases.append(("identifiability C (verdict)", side_by_side(
        lambda: identifiability(C, evidence=False),
        lambda: sympy_identifiability(C, reached), same_dimension)))
    t_full, _ = best(lambda: identifiability(C), repeat=2)
    for name, a, b in (("distinguish A/B (verdict)", A, B), ("distinguish C'/D (verdict)", Cp, D)):
        r = distinguishability(a, b, evidence=False)
        order = max(d["generic"].order for d in r.directions.values())
        if r.verdict.value == "distinguishable":
            reference = lambda: sympy_distinguish(a, b, order) and sympy_distinguish(b, a, order)
        else:
            # same algorithm on SymPy primitives: sympy.diff coefficients, then the engine's
            # witness search and proof with sympy.groebner as the backend
            def reference():
                sympy_coefficients_paired(a, b, order)
                return distinguishability(a, b, evidence=False, backend="sympy").verdict == r.verdict

        def agrees(mine, answer):
            assert answer and mine.verdict == r.verdict

        cases.append((name, side_by_side(lambda: distinguishability(a, b, evidence=False),
                                         reference, agrees)))
    print(f"{'case':30s}{'ours [ms]':>11s}{'sympy-only [s]':>16s}   speed-up per round   median")
    medians = []
    for name, rounds in cases:
        ratios = sorted(t_ref / t_ours for t_ours, t_ref in rounds)
        median = ratios[len(ratios) // 2]
        medians.append(median)
        mark = "ok" if median >= 100 else "below target"
        ours = min(t for t, _ in rounds)
        ref = min(t for _, t in rounds)
        per_round = " ".join(f"{t_ref / t_ours:4.0f}x" for t_ours, t_ref in rounds)
        print(f"{name:30s}{ours * 1e3:11.2f}{ref:16.3f}   {per_round:18s}  {median:5.0f}x  {mark}")
    t_hand, contradicts = best(flint_by_hand_ab, 20)
    assert contradicts
    t_ab_sym = min(t for _, t in cases[1][1])
    print(f"A/B by hand: the verdict specialised to A and B in python-flint alone (fixed ring, "
          f"no closure proof or general model handling) takes {t_hand * 1e3:.2f} ms, "
          f"{t_ab_sym / t_hand:.0f}x the SymPy-only time: per row and direction it pays the same "
          "compose and rational-to-integer conversion as the engine")
    print(f"(identifiability C with all evidence: {t_full:.3f} s)")
    # Gröbner layer: our backend call (conversion, primitive parts, monic, sort) vs bare flint
    z = [to_fmpz_primitive(e, U) for e in eqs]
    t_bare, _ = best(lambda: flint.fmpz_mpoly_vec(z, U.zctx).buchberger_naive().autoreduction(), 20)
    t_layer, _ = best(lambda: FlintBackend().groebner_z(z, U), 20)
    print(f"Groebner, identifiability system of C ({len(eqs)} equations, {U.nvars} unknowns): "
          f"bare flint {t_bare * 1e3:.2f} ms, our backend {t_layer * 1e3:.2f} ms, "
          f"ratio {t_layer / t_bare:.2f} (target <= 2)")
    trial_costs(U, z)
    print(f"smallest median speed-up over SymPy-only: {min(medians):.0f}x (target >= 100x)")
    data_level_costs(C, Cp, D)


def trial_costs(U, z):
    """A time-limited trial over Q (the search trials of certificates and nu): the unit server
    beside a fork of this process and the bare flint basis in-process, on the same system."""
    from cas_plugin.algebra import ideal as ideal_module
    from cas_plugin.algebra.ideal import Ideal, unit_within

    def forked():
        def no_server(zpolys, seconds):
            raise OSError("measuring the fork")

        served, ideal_module.decide_unit = ideal_module.decide_unit, no_server
        try:
            return unit_within(Ideal(U, z), 5.0)
        finally:
            ideal_module.decide_unit = served

    t_bare, unit = best(lambda: flint.fmpz_mpoly_vec(z, U.zctx).buchberger_naive(), 20)
    t_server, answer = best(lambda: unit_within(Ideal(U, z), 5.0), 20)
    t_fork, forked_answer = best(forked, 20)
    assert answer is forked_answer is False  # the identifiability system is consistent
    print(f"time-limited trial over Q, the same system: unit server {t_server * 1e3:.2f} ms, "
          f"fork of the engine {t_fork * 1e3:.2f} ms, bare flint basis {t_bare * 1e3:.2f} ms; "
          f"server/bare {t_server / t_bare:.2f} (target <= 2), fork/server "
          f"{t_fork / t_server:.1f}x")


def data_level_costs(C, Cp, D):
    """Data-level verdict beside the coefficient verdict: median of ``ROUNDS`` round ratios."""
    print("data level vs coefficient test (verdict only, one point; best of 15 per round):")
    cases = [
        ("identify C", lambda: identifiability(C, evidence=False),
         lambda: data_identifiability(PreparedModel(C, 10), None, second_point=False,
                                      evidence=False),
         lambda coef, data: coef.dimension == data.dimension == 1),
        ("distinguish C'/D", lambda: distinguishability(Cp, D, evidence=False),
         lambda: data_distinguishability(prepare_pair(Cp, D, {}), None, second_point=False,
                                         evidence=False),
         lambda coef, data: coef.verdict == data.verdict),
    ]
    worst = 0.0
    for name, coef_run, data_run, check in cases:
        ratios, times = [], []
        for _ in range(ROUNDS):
            t_coef, coef = best(coef_run)
            t_data, data = best(data_run)
            assert check(coef, data), name
            ratios.append(t_data / t_coef)
            times.append((t_coef, t_data))
        ratios.sort()
        median = ratios[len(ratios) // 2]
        worst = max(worst, median)
        t_coef = min(t for t, _ in times)
        t_data = min(t for _, t in times)
        print(f"  {name:18s} coefficients {t_coef * 1e3:7.2f} ms   data level {t_data * 1e3:7.2f} ms"
              f"   ratio per round {' '.join(f'{r:.2f}' for r in ratios)}   median {median:.2f}"
              f"  {'ok' if median <= 3 else 'above target'}")
    print(f"largest median data/coefficient ratio: {worst:.2f} (target <= 3)")


# ---------------------------------------------------------------- scale: modular vs Q (issue 15)
HARD = ROOT / "tests" / "data" / "hard" / "consistent_12_unknowns.json"
CATALOGUE = ROOT / "library" / "principal_contacts"
Q_CAP = 120.0  # seconds given to a computation over Q before it is reported as "> cap"


def hard_system():
    import json

    from cas_plugin.algebra.polys import Ring
    from cas_plugin.model.expressions import parse_expression

    data = json.loads(HARD.read_text())
    ring = Ring(data["names"])
    symbols = {n: sympy.Symbol(n) for n in ring.names}
    polys = [to_fmpz_primitive(ring.from_sympy(parse_expression(t.replace("^", "**"), symbols,
                                                                   rational=True)), ring)
             for t in data["polys"]]
    return ring, polys


def raw_singular(polys, ring, primes, together=False):
    """The bare backend call: the engine's algorithm modulo each prime in a running Singular,
    text prepared; ``together``: one running Singular per prime, side by side (``run_all``)."""
    from cas_plugin.algebra.modular import _ideal_text, basis_algorithm
    from cas_plugin.algebra.singular import run_all, side_by_side

    names = [f"v{i + 1}" for i in range(ring.nvars)]
    algorithm = basis_algorithm(polys, ring.nvars)
    scripts = [f"ring R_ = {p}, ({','.join(names)}), dp; ideal i_ = {_ideal_text(polys, p, names)};"
               f"\nideal g_ = {algorithm}(i_); print(size(g_));" for p in primes]

    def call():
        before = side_by_side(together)
        try:
            return run_all(scripts)
        finally:
            side_by_side(before)

    return call


def capped(code: str, cap: float = Q_CAP) -> float | None:
    """Seconds a Python snippet takes in a fresh process, or None past ``cap`` (killed)."""
    import subprocess

    import os
    import signal

    start = time.perf_counter()
    paths = [str(ROOT), str(ROOT / "bench")]
    # a group of its own: at the cap the Singular grandchild is killed with it
    proc = subprocess.Popen([sys.executable, "-c", f"import sys; sys.path[:0] = {paths!r}\n" + code],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        _, err = proc.communicate(timeout=cap)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        return None
    if proc.returncode:
        raise RuntimeError(err.decode()[-2000:])
    return time.perf_counter() - start


def _q_text(t):
    return f"> {Q_CAP:.0f} s" if t is None else f"{t:.2f} s"


def unknown_knowns(path):
    """A catalogue model with its known parameters (the generic lengths k) made unknown."""
    from cas_plugin.model.contact_model import model_from_mapping
    from cas_plugin.model.yaml_text import read_yaml

    data = read_yaml(path, "model")
    data.pop("known", None)
    data["name"] = data["name"] + "-all-unknown"
    return model_from_mapping(data)


def scale_costs():
    """Modular decisions beside Q (Singular and our flint path) and the bare modular call."""
    from cas_plugin.algebra.backends import get_backend
    from cas_plugin.algebra.ideal import Ideal
    from cas_plugin.algebra.singular import side_by_side

    print("scale (issue 15): our time (auto = modular where Singular is) beside the same over Q")
    ring, polys = hard_system()
    backend = get_backend("modular")
    t_ours, dim = best(lambda: Ideal(ring, polys, "modular").dimension, repeat=5)
    t_raw, _ = best(raw_singular(polys, ring, backend.primes[:2]), repeat=5)
    t_two, _ = best(raw_singular(polys, ring, backend.primes[:2], together=True), repeat=5)
    # like for like: ours runs the two primes side by side where it may use two cores
    t_like = t_two if side_by_side() else t_raw
    q_code = ("from engine import hard_system\nfrom cas_plugin.algebra.backends import "
              "SingularBackend\nr, p = hard_system()\nSingularBackend(timeout=None).groebner_z(p, r)")
    t_q = capped(q_code)
    print(f"  hard fixture ({len(polys)} equations, {ring.nvars} unknowns, dimension {dim}): ours "
          f"{t_ours:.3f} s (target <= 0.5 s), raw Singular (same algorithm) modulo the two primes "
          f"{t_raw:.3f} s one after the other, {t_two:.3f} s side by side, overhead "
          f"{t_ours / t_like:.2f}x (target <= 2; against the raw call run as ours runs), "
          f"Singular std over Q {_q_text(t_q)}")
    cases = [("3d-edge-edge-env2t-obj2t (12 unknowns, restored)",
              f"load_model({str(CATALOGUE / '3d-edge-edge-env2t-obj2t.yaml')!r})"),
             ("3d-face-face-env2t-obj3t (14 unknowns, restored)",
              f"load_model({str(CATALOGUE / '3d-face-face-env2t-obj3t.yaml')!r})"),
             ("3d-edge-face-env2t-obj2t, k unknown (13)",
              f"unknown_knowns({str(CATALOGUE / '3d-edge-face-env2t-obj2t.yaml')!r})"),
             ("3d-face-face-env2t-obj3t, k unknown (16)",
              f"unknown_knowns({str(CATALOGUE / '3d-face-face-env2t-obj3t.yaml')!r})")]
    head = ("from engine import unknown_knowns, peg_pair\n"
            "from cas_plugin.model.contact_model import load_model\n"
            "from cas_plugin.engine.identifiability import identifiability\n"
            "from cas_plugin.engine.distinguishability import distinguishability\n")
    for name, make in cases:
        ours = capped(head + f"identifiability({make}, backend='auto')")
        over_q = capped(head + f"identifiability({make}, backend='flint')")
        print(f"  identify {name:48s} ours {_q_text(ours):>9s} (target <= 10 s)   "
              f"flint over Q {_q_text(over_q)}")
    for backend in ("auto", "flint"):
        t = capped(head + f"a, b, given = peg_pair()\n"
                          f"distinguishability(a, b, given=given, backend={backend!r})")
        label = "ours" if backend == "auto" else "flint over Q"
        print(f"  distinguish peg-in-hole-3d two-faces | seated (12 + 12 unknowns, the task's "
              f"largest pair): {label} {_q_text(t)}" + (" (target <= 10 s)" if backend == "auto"
                                                        else ""))


def peg_pair():
    """The largest pair of the spatial peg-in-hole task, as the task analysis poses it."""
    from cas_plugin.task.compose import compose_task
    from cas_plugin.task.decisions import pair_given
    from cas_plugin.task.spec import load_task

    states = {s.name: s for s in compose_task(load_task(ROOT / "library/tasks/peg-in-hole-3d.yaml"))}
    a, b = states["two-faces"], states["seated"]
    return a.model, b.model, pair_given(a, b) or None


if __name__ == "__main__":
    if "--scale" not in sys.argv[1:]:
        main()
    scale_costs()
