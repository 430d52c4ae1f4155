"""The theorem base: every identifiability and distinguishability result, analysed once.

Modules, bottom to top (each imports only those before it):

* :mod:`~cas_plugin.base.keys`: computation settings, model content hashes, given conditions;
* :mod:`~cas_plugin.base.integrity`: the checksum of a row and the consistency of its columns;
* :mod:`~cas_plugin.base.store`: one SQLite file (schema, validation, rows, writes) and
  where the shipped and user bases are;
* :mod:`~cas_plugin.base.records`: model files as records with their hash, discovery of a
  library;
* :mod:`~cas_plugin.base.outcome`: what one test computes, from plain data to plain data;
* :mod:`~cas_plugin.base.worker`: the worker process (``python -m cas_plugin.base.worker
  --serve``);
* :mod:`~cas_plugin.base.executors`: killable worker processes, locally or inside Dask;
* :mod:`~cas_plugin.base.queries`: :class:`~cas_plugin.base.queries.TheoremBase`, the read
  API, computing misses through an injected ``compute`` (default: the executors');
* :mod:`~cas_plugin.base.builder`: ``cas-plugin library build``: plan, run, resume, check.

Queries never import SymPy or the engine: ``keys``, ``store``, ``records`` and
``queries`` load them only to compute a missing result.
"""

__all__: list[str] = []
