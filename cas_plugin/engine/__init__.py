"""The tests: Taylor rows (``taylor``), the coefficient test of Definitions 3 and 4
(``identifiability``, ``distinguishability``, ``bounds``, ``witness``, ``exact``), the data level of
Definitions 1 and 2 (``manifold``, ``data_level``), result types (``results``) and the paper
reproduction (``paper``).
"""

__all__: list[str] = []
