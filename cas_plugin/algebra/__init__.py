"""Polynomial algebra: flint polynomial rings (``polys``), Gröbner backends (``backends``),
ideals (``ideal``) and random points of zero sets (``sampling``).

Plain functions on a canonical representation; no contact models, no verdicts.
"""

__all__: list[str] = []
