"""The theorem base: the SQLite store and its queries (``store``) and the builder that fills it (``builder``).

The store is read without SymPy: queries of the shipped base never import the engine.
"""

__all__: list[str] = []
