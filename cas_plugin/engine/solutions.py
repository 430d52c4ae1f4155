"""What the solution set of an identifiability system tells, beyond its verdict.

Both identifiability tests (the coefficient test of Definition 4 and the data level of
Definition 2) end with an ideal ``full`` of the unknowns whose zero set holds the true
point ``p_hat``.  From it come the per-parameter and per-quantity verdicts (the number of
values a function takes on the solutions), the solution family as a lex Gröbner basis,
and the record of the check at a second random point.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import flint

from cas_plugin.algebra.ideal import Ideal, radical_contains
from cas_plugin.algebra.polys import Ring, evaluate, poly_text, value_at
from cas_plugin.algebra.sampling import Sampler
from cas_plugin.engine.results import Identifiability

__all__ = ["fraction_text", "lex_family", "parameter_verdicts", "quantity_verdicts",
           "second_point_record", "value_verdict"]


def fraction_text(v) -> str:
    """A rational (``fmpq``, ``Fraction`` or int) as text: ``"3/4"``.

    >>> fraction_text(flint.fmpq(6, 8)), fraction_text(2)
    ('3/4', '2')
    """
    f = Fraction(int(v.p), int(v.q)) if isinstance(v, flint.fmpq) else Fraction(v)
    return str(f)


def value_verdict(full: Ideal, U: Ring, poly, true_value, seed):
    """Verdict for the values a polynomial function takes on the solution set.

    Parameters
    ----------
    full : Ideal
        The system, in the unknowns ``U``.
    U : Ring
    poly, true_value : fmpq_mpoly
        The function and its value at the true point (a constant of ``U``).
    seed : int

    Returns
    -------
    tuple
        ``(Identifiability, number of values or None)``.

    Examples
    --------
    >>> U = Ring(["a"])
    >>> a = U.gen("a")
    >>> value_verdict(Ideal(U, [a**2 - 4]), U, a, U.constant(2), 0)
    (<Identifiability.LOCALLY: 'locally_identifiable'>, 2)
    """
    if full.dimension == 0:
        count = full.count_distinct_values(poly)
        return (Identifiability.GLOBALLY if count == 1 else Identifiability.LOCALLY), count
    if radical_contains(full, poly - true_value):
        return Identifiability.GLOBALLY, 1
    # finitely many values iff a random value is (generically) not taken
    r = Sampler(seed + 7919).rational()
    if full.with_generators([poly - U.constant(r)]).is_unit:
        return Identifiability.LOCALLY, None
    return Identifiability.UNIDENTIFIABLE, None


def parameter_verdicts(full: Ideal, U: Ring, unknowns, p_hat, seed):
    """:func:`value_verdict` of every unknown: ``({name: verdict}, {name: count})``."""
    verdicts, values = {}, {}
    for name in unknowns:
        verdict, count = value_verdict(full, U, U.gen(name), U.constant(p_hat[name]), seed)
        verdicts[name], values[name] = verdict, count
    return verdicts, values


def quantity_verdicts(full: Ideal, R: Ring, U: Ring, quantities, p_hat, known, seed,
                      directions: bool = False) -> dict[str, dict]:
    """Per-quantity verdicts: a random combination of its components, each checked if constant.

    Parameters
    ----------
    full : Ideal
    R, U : Ring
        The model ring (quantities are polynomials of it) and the ring of the unknowns.
    quantities : sequence of (str, list)
        Names and component polynomials.
    p_hat, known : dict
        The true point, and the values of the known parameters.
    seed : int
    directions : bool
        Also say whether the direction (up to scale and sign) of a quantity of several
        components is identifiable.

    Returns
    -------
    dict
        ``{name: {"verdict", "values", "components"[, "direction"]}}``.
    """
    out = {}
    sampler = Sampler(seed + 104729)
    for name, comps in quantities:
        polys = [evaluate(c, R, known, U) for c in comps]
        truths = [value_at(c, R, p_hat) for c in comps]
        form, true_form = U.zero(), flint.fmpq(0)
        for poly, t in zip(polys, truths):
            w = sampler.rational()
            w = flint.fmpq(w.numerator, w.denominator)
            form, true_form = form + poly * w, true_form + t * w
        verdict, count = value_verdict(full, U, form, U.constant(true_form), seed)
        if full.dimension != 0 and verdict is Identifiability.GLOBALLY:
            # a random combination could be constant by accident: check each component
            if not all(radical_contains(full, p - U.constant(t)) for p, t in zip(polys, truths)):
                verdict, count = Identifiability.LOCALLY, None
        info = {"verdict": verdict.value, "values": count, "components": [str(c) for c in comps]}
        if directions and len(polys) > 1 and any(t != 0 for t in truths):
            # the direction (up to scale and sign): every 2x2 minor with the true value vanishes
            minors = [polys[i] * truths[j] - polys[j] * truths[i]
                      for i in range(len(polys)) for j in range(i + 1, len(polys))]
            fixed = all(m.is_zero() or radical_contains(full, m) for m in minors)
            info["direction"] = "identifiable" if fixed else "not identifiable"
        out[name] = info
    return out


def lex_family(full: Ideal, U: Ring, free: Sequence[str], eliminate: str | None = None) -> list[str]:
    """The solution set as a lex Gröbner basis with the free parameters smallest.

    With ``eliminate`` (an auxiliary variable such as the Rabinowitsch one) that variable is
    ordered first and the basis elements involving it are left out.

    Examples
    --------
    >>> U = Ring(["a", "b"])
    >>> a, b = U.gen("a"), U.gen("b")
    >>> lex_family(Ideal(U, [a * b - 1]), U, ["b"])
    ['a*b - 1 = 0']
    """
    first = [eliminate] if eliminate is not None else []
    order = first + [n for n in U.names if n not in free and n != eliminate] + list(free)
    lex = flint.fmpz_mpoly_ctx.get(tuple(order), "lex")
    gens = []
    for z in full.zbasis:
        terms = {tuple(m[U.index[n]] for n in order): c for m, c in z.to_dict().items()}
        gens.append(lex.from_dict(terms))
    try:
        basis = flint.fmpz_mpoly_vec(gens, lex).buchberger_naive().autoreduction()
    except Exception:  # pragma: no cover - flint raises only on resource exhaustion
        return [] if eliminate is not None else [poly_text(g) + " = 0" for g in full.basis]
    out = [poly_text(g) + " = 0" for g in basis if eliminate is None or not g.degrees()[0]]
    return sorted(out, key=lambda t: (len(t), t))


def second_point_record(main: dict, other: dict, seed: int) -> tuple[bool, dict]:
    """Whether the analysis at seed ``seed + 1`` agrees with the main one, and its record.

    Both are dicts with ``verdict`` (an :class:`Identifiability`), ``solutions`` and
    ``dimension``.

    Examples
    --------
    >>> r = {"verdict": Identifiability.GLOBALLY, "solutions": 1, "dimension": 0}
    >>> second_point_record(r, dict(r), 0)
    (True, {'seed': 1, 'verdict': 'globally_identifiable', 'solutions': 1, 'dimension': 0, 'agrees': True})
    """
    agrees = (other["verdict"] == main["verdict"] and other["solutions"] == main["solutions"]
              and other["dimension"] == main["dimension"])
    return agrees, {"seed": seed + 1, "verdict": other["verdict"].value,
                    "solutions": other["solutions"], "dimension": other["dimension"],
                    "agrees": agrees}
