"""Model files: the expression parser (``expressions``) and contact models read from YAML (``contact_model``).

The bottom of the pipeline: model text becomes SymPy expressions checked against a whitelist;
nothing here knows about polynomials over flint, verdicts or the theorem base.
"""

__all__: list[str] = []
