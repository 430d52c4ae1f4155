"""Sub-commands of the ``cas-plugin`` command line.

Each module defines ``register(subparsers, library)`` that adds its parsers
(``library`` is the sub-parser group of ``cas-plugin library``) and sets
``func`` on each parser to a callable ``func(args) -> int`` (the exit code).
"""

COMMAND_MODULES = ("engine", "paper", "catalogue", "theorem_base", "task", "report", "crosscheck",
                   "doctor")
