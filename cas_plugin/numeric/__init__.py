"""The numeric cross-check: simulated sensor paths and least-squares fits (``simulation``), compared with
the symbolic verdicts (``crosscheck``).
"""

__all__: list[str] = []
