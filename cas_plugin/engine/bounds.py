"""Section 5 bounds on the number of equations needed (paper eqs. 9, 29-37)."""

from __future__ import annotations

from math import comb

__all__ = ["distinguishability_bounds", "identifiability_bounds", "k_min", "n_c"]

CYCLICITY_ANGLE_IDENTIFIABILITY = 2  # eq. (32): C(s_a) = 2
CYCLICITY_POSITION = 1


def n_c(k: int, m: int) -> int:
    """Number of Taylor coefficients of order <= k in m sensor variables (eq. 9).

    >>> n_c(6, 6)
    924
    """
    return comb(k + m, m)


def k_min(nu_min: int, beta: int, m: int) -> int:
    """Smallest order k with n_c(k) - nu_min + beta > 0 (eq. 31).

    >>> k_min(5, 1, 3)
    2
    """
    k = 0
    while n_c(k, m) - nu_min + beta <= 0:
        k += 1
    return k


def identifiability_bounds(n: int, beta: int, m: int, n_angles: int, nu_star_max: int | None,
                           nu: int | None = None) -> dict:
    """Table 1 quantities for a model with n unknowns, beta constraints, m sensors.

    ``nu_star_max`` is the number of non-zero coefficients distinct up to sign plus beta,
    counted by the engine.

    >>> b = identifiability_bounds(10, 3, 6, 3, 33)
    >>> b["k_max"], b["nu_max"], b["nu_min"]
    (6, 927, 10)
    """
    kmax = n_angles * CYCLICITY_ANGLE_IDENTIFIABILITY  # eq. (33)
    return {
        "n": n,
        "beta": beta,
        "m": m,
        "nu_min": n,  # eq. (29)
        "n_c_min": max(n - beta, 0),  # eq. (30)
        "k_min": k_min(n, beta, m),  # eq. (31)
        "k_max": kmax,  # eq. (33)
        "nu_max": n_c(kmax, m) + beta,  # eq. (34)
        "nu_star_max": nu_star_max,
        "nu": nu,
    }


def distinguishability_bounds(beta: int, m: int, k_star: int | None, nu: int | None = None) -> dict:
    """Table 2 quantities: nu_min (eq. 36) and nu_max for the order k* reached (eq. 37).

    >>> distinguishability_bounds(2, 6, 1)["nu_max"]
    9
    """
    return {
        "beta": beta,
        "m": m,
        "nu_min": beta + 1,  # eq. (36)
        "k_star": k_star,
        "nu_max": None if k_star is None else n_c(k_star, m) + beta,  # eq. (37)
        "nu": nu,
    }
