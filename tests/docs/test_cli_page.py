"""The generated documentation pages and the quick start, checked without a Sphinx build.

* ``generated/cli.rst`` (:func:`docs._generate.cli_page`): plain-text help blocks no wider
  than the theme's code blocks, no path of the build machine, a section per sub-command;
* ``generated/models/index.rst``: the naming scheme of the catalogue matches the names
  :mod:`cas_plugin.geometry.catalogue` builds;
* ``docs/quickstart.rst`` carries the README's quick start verbatim.
"""

from __future__ import annotations

import importlib.util
import re
import shutil

import pytest

from cas_plugin.paths import ROOT, library_dir

DOCS = ROOT / "docs"
README = ROOT / "README.md"

SUBCOMMANDS = ("identify", "distinguish", "paper", "library generate", "library build",
               "library list", "library show", "library query", "task analyse", "task export",
               "report", "crosscheck")


def _load_generator():
    spec = importlib.util.spec_from_file_location("docs_generate", DOCS / "_generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GEN = _load_generator()


@pytest.fixture(scope="module")
def page() -> str:
    return GEN.cli_page()


def rst_code_blocks(text: str, language: str | None = None) -> list[str]:
    """The contents of the ``.. code-block::`` directives of ``text`` (indent removed)."""
    blocks, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = re.match(r"\.\. code-block::\s*(\S+)\s*$", lines[i])
        i += 1
        if not m or (language is not None and m.group(1) != language):
            continue
        body = []
        while i < len(lines) and (not lines[i].strip() or lines[i].startswith("   ")):
            body.append(lines[i][3:])
            i += 1
        blocks.append("\n".join(body).strip("\n"))
    return blocks


def sections(text: str) -> dict[str, str]:
    """``title -> body`` of the ``-``-underlined sections of ``text``."""
    parts = re.split(r"^(.+)\n-+\n", text, flags=re.M)
    return {parts[i].strip(): parts[i + 1] for i in range(1, len(parts) - 1, 2)}


# -- CLI page ------------------------------------------------------------------------------

def test_help_blocks_are_plain_text(page):
    assert "\n::\n" not in page and ".. code-block:: python" not in page
    assert len(rst_code_blocks(page, "text")) >= len(SUBCOMMANDS)
    assert rst_code_blocks(page) == rst_code_blocks(page, "text")


def test_no_line_of_a_help_block_is_wider_than_the_theme_shows(page):
    assert GEN.HELP_WIDTH <= 90
    too_long = [line for block in rst_code_blocks(page) for line in block.splitlines()
                if len(line) > GEN.HELP_WIDTH]
    assert not too_long, too_long


def test_the_theme_shows_the_help_width():
    """alabaster: 0.9 x 17px monospace glyphs (~0.6em) in a block padded 2 x 30px, in a body
    padded 2 x 30px beside the 220px sidebar; the body is at most ``body_max_width`` wide."""
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    page_width = int(re.search(r'"page_width":\s*"(\d+)px"', conf).group(1))
    body_width = int(re.search(r'"body_max_width":\s*"(\d+)px"', conf).group(1))
    text = GEN.HELP_WIDTH * 0.6 * 0.9 * 17 * 1.02  # 2 % for wider glyphs of a fallback font
    assert body_width >= text + 2 * 30
    assert page_width >= body_width + 2 * 30 + 220


def test_no_path_of_the_checkout_or_library(page):
    for base in (ROOT, library_dir()):
        assert str(base) not in page
    assert "library/principal_contacts" in page and "library/catalogue_spec.yaml" in page


def test_a_library_elsewhere_is_shown_as_library(tmp_path, monkeypatch):
    elsewhere = tmp_path / "mylib"
    shutil.copytree(library_dir() / "paper", elsewhere / "paper")
    monkeypatch.setenv("CAS_PLUGIN_LIBRARY", str(elsewhere))
    page = GEN.cli_page()
    assert str(tmp_path) not in page and str(ROOT) not in page
    assert "(default: library/principal_contacts)" in page


def test_every_subcommand_has_a_section_with_its_help(page):
    found = sections(page)
    for command in SUBCOMMANDS:
        title = f"``cas-plugin {command}``"
        assert title in found, command
        assert rst_code_blocks(found[title], "text"), command
        assert f"usage: cas-plugin {command}" in found[title]


def test_the_users_help_is_unchanged(capsys):
    """The page's width and paths are set on its own parser only."""
    from cas_plugin.cli import build_parser

    GEN.cli_page()
    parser = build_parser()
    assert parser.formatter_class.__name__ == "HelpFormatter"
    sub = next(a for a in parser._actions if a.dest == "command").choices["library"]
    generate = next(a for a in sub._actions if a.dest == "library_command").choices["generate"]
    helps = " ".join(a.help or "" for a in generate._actions)
    assert str(library_dir() / "principal_contacts") in helps


# -- catalogue names -----------------------------------------------------------------------

def test_the_catalogue_names_follow_the_documented_scheme():
    from cas_plugin.geometry.catalogue import catalogue_entries

    index = GEN.model_index(GEN.library_models())
    assert "<dim>d-<contact>-env<code>-obj<code>[-<tag>]" in index
    scheme = re.compile(r"(?P<dim>[23])d-(?P<contact>[a-z]+-[a-z]+)-env(\d+t?|k)-obj(\d+t?|k)"
                        r"(?:-(?P<tag>[A-Za-z0-9-]+))?")
    for entry in catalogue_entries():
        m = scheme.fullmatch(entry.name)
        assert m, entry.name
        assert int(m["dim"]) == entry.dim
        assert f"``{m['contact']}``" in index, entry.name
        if m["tag"]:
            assert f"``{m['tag']}``" in index, entry.name
    for example in re.findall(r"``([23]d-[^`]+)``", index):
        assert example in {e.name for e in catalogue_entries()}, example


# -- quick start ---------------------------------------------------------------------------

def _readme_quick_start() -> str:
    text = README.read_text(encoding="utf-8")
    start = text.index("## Quick start (fresh machine)")
    end = text.index("\n#", start + 1)
    return text[start:end]


def _plain(text: str) -> str:
    return " ".join(text.replace("``", "`").replace("`", "").split())


def test_the_quick_start_commands_are_the_readmes():
    readme = re.findall(r"```bash\n(.*?)\n```", _readme_quick_start(), flags=re.S)
    assert len(readme) == 2
    docs = rst_code_blocks((DOCS / "quickstart.rst").read_text(encoding="utf-8"), "bash")
    assert docs[:2] == readme


def test_the_quick_start_explanation_is_the_readmes():
    readme = _readme_quick_start()
    explanation = readme[readme.index("The first command"):].strip()
    assert _plain(explanation) in _plain((DOCS / "quickstart.rst").read_text(encoding="utf-8"))
