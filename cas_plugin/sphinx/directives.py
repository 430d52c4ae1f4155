"""The three directives: ``cas-plugin-model``, ``cas-plugin-theorem`` and ``cas-plugin-task``."""

from __future__ import annotations

from pathlib import Path

from docutils.parsers.rst import directives
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

from cas_plugin.report.builder import prose
from cas_plugin.sphinx.base import open_theorem_base, stored_model
from cas_plugin.sphinx.blocks import model_blocks, theorem_blocks, verdict_paragraph
from cas_plugin.sphinx.doctree import cas_plugin_view
from cas_plugin.sphinx.tasks import task_blocks

logger = logging.getLogger(__name__)

__all__ = [
    "CasPluginModel",
    "CasPluginTask",
    "CasPluginTheorem",
]


class _Directive(SphinxDirective):
    """Shared by the three directives: base resolution, dependencies, warnings."""

    option_spec = {"base": directives.unchanged_required, "show-derivation": directives.flag}

    def base_path(self) -> Path | None:
        option = self.options.get("base")
        if option:
            return Path(self.env.relfn2path(option)[1])
        configured = self.config.cas_plugin_base  # absolute: see _resolve_settings
        return Path(configured) if configured else None

    def cache_path(self) -> Path | None:
        configured = self.config.cas_plugin_cache
        return Path(configured) if configured else None

    @property
    def derivation(self) -> bool:
        return "show-derivation" in self.options or bool(self.config.cas_plugin_show_derivation)

    def open_base(self):
        from cas_plugin.errors import TheoremBaseError

        path = self.base_path()
        try:
            tb = open_theorem_base(path)
        except TheoremBaseError as exc:
            if path is not None:
                self.env.note_dependency(str(path))
            self.warn(f"cannot open the theorem base: {exc}")
            return None
        for p in tb.paths:
            self.env.note_dependency(str(p))
        return tb

    def warn(self, message: str) -> list:
        logger.warning(f"cas-plugin: {message}", location=self.get_location(),
                       type="cas_plugin", subtype="missing")
        return []

    def no_result(self, entry, what: str) -> dict:
        """The block shown when the base holds no result; a warning unless the row is an
        honest ``inconclusive`` (the budget ran out when the base was built)."""
        if entry is not None and entry.status == "inconclusive":
            return verdict_paragraph("inconclusive", f"The {what} is inconclusive: "
                                     f"{entry.reason}.")
        reason = ("nothing is stored" if entry is None
                  else f"the stored row is {entry.status}: {entry.reason}")
        self.warn(f"no result for the {what} in the theorem base ({reason})")
        return prose(f"No result is stored for the {what} ({reason}).")

    def view(self, blocks: list[dict]) -> list:
        node = cas_plugin_view()
        node["blocks"] = blocks
        self.set_source_info(node)
        return [node]

    def origin(self, tb) -> str:
        return "theorem base " + ", ".join(Path(p).name for p in tb.paths)


class CasPluginModel(_Directive):
    """``.. cas-plugin-model:: NAME``: a model's equations, identifiability verdict and bounds."""

    required_arguments = 1

    def run(self):
        tb = self.open_base()
        if tb is None:
            return []
        name = self.arguments[0]
        try:
            model = stored_model(tb, name)
            entry = tb.entry(name)
        except KeyError as exc:
            return self.warn(str(exc.args[0]))
        result = None if entry is None else entry.result()
        blocks = model_blocks(self.env, model, result, self.origin(tb), self.derivation)
        if result is None:
            blocks.append(self.no_result(entry, f"identifiability of {name}"))
        return self.view(blocks)


class CasPluginTheorem(_Directive):
    """``.. cas-plugin-theorem:: A B``: distinguishability with its certificate or witness."""

    required_arguments = 2
    option_spec = dict(_Directive.option_spec, given=directives.unchanged)

    def run(self):
        tb = self.open_base()
        if tb is None:
            return []
        a, b = self.arguments
        given = self.options.get("given") or None
        try:
            models = {n: stored_model(tb, n) for n in (a, b)}
            entry = tb.entry(a, b, given)
        except KeyError as exc:
            return self.warn(str(exc.args[0]))
        result = None if entry is None else entry.result()
        if result is None:
            return self.view([self.no_result(entry, f"distinguishability of {a} and {b}"
                                             + (f" given {given}" if given else ""))])
        first, second = (models[result.model_a], models[result.model_b]) if (
            result.model_a in models and result.model_b in models) else (models[a], models[b])
        return self.view(theorem_blocks(self.env, first, second, result, self.origin(tb),
                                        self.derivation))


class CasPluginTask(_Directive):
    """``.. cas-plugin-task:: path/to/task.yaml``: graph, pairwise matrix, verdict, remedies."""

    required_arguments = 1
    option_spec = dict(_Directive.option_spec, pairs=lambda v: directives.choice(
        v, ("all", "adjacent")))

    def run(self):
        from cas_plugin.errors import CasPluginError

        rel, path = self.env.relfn2path(self.arguments[0])
        self.env.note_dependency(rel)
        if not Path(path).is_file():
            return self.warn(f"no task file {self.arguments[0]!r} (looked for {path})")
        tb = self.open_base()
        if tb is None:
            return []
        try:
            blocks = task_blocks(Path(path), tb, self.options.get("pairs", "all"),
                                 self.cache_path())
        except CasPluginError as exc:
            return self.warn(f"task {self.arguments[0]!r}: {exc}")
        return self.view(blocks)
