"""The package version (one place, read by the reports, the Sphinx extension and ``--version``)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
