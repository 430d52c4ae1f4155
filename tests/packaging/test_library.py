"""Where the library is found, shipped models and tasks by name, and missing optional extras.

Fast companions of ``test_wheel.py``: :func:`cas_plugin.paths.library_dir` (checkout,
``$CAS_PLUGIN_LIBRARY``, ``--library DIR``), ``display_path`` of library files, ``load_model`` /
``load_task`` by name, and the exit-2 refusal naming the extra to install.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

from cas_plugin import cli
from cas_plugin.errors import MissingExtraError, ModelError
from cas_plugin.model.contact_model import load_model
from cas_plugin.paths import ROOT, display_path, library_dir
from cas_plugin.task.spec import load_task

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def own_library(tmp_path, monkeypatch):
    """A library folder of its own (paper model A only), named by ``$CAS_PLUGIN_LIBRARY``."""
    folder = tmp_path / "mylib"
    (folder / "paper").mkdir(parents=True)
    shutil.copy(REPO / "library" / "paper" / "A.yaml", folder / "paper" / "A.yaml")
    monkeypatch.setenv("CAS_PLUGIN_LIBRARY", str(folder))
    return folder


def test_checkout_uses_its_own_library(monkeypatch):
    monkeypatch.delenv("CAS_PLUGIN_LIBRARY", raising=False)
    assert library_dir() == REPO / "library" and ROOT == REPO
    assert not (REPO / "cas_plugin" / "_library").exists()  # only a wheel holds the copy
    assert display_path(REPO / "library" / "paper" / "A.yaml") == "library/paper/A.yaml"
    assert display_path(REPO / "tests" / "data") == "tests/data"


def test_environment_names_another_library(own_library):
    assert library_dir() == own_library.resolve()
    assert display_path(own_library / "paper" / "A.yaml") == "library/paper/A.yaml"
    assert load_model("A").name == "paper-A"
    with pytest.raises(ModelError, match="paper-B: no such model file"):
        load_model("paper-B")


def test_library_flag_sets_the_environment(own_library, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("CAS_PLUGIN_LIBRARY", str(tmp_path / "elsewhere"))  # restored afterwards
    monkeypatch.setenv("CAS_PLUGIN_USER_BASE", str(tmp_path / "user.sqlite"))
    assert cli.main(["--library", str(own_library), "identify", "A", "--json"]) == 0
    assert '"model": "paper-A"' in capsys.readouterr().out
    with pytest.raises(SystemExit) as stop:
        cli.main(["--library", str(tmp_path / "missing"), "library", "list"])
    assert stop.value.code == 2
    assert "not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("name, model", [("paper-A", "paper-A"), ("A", "paper-A"),
                                         ("Cprime", "paper-Cprime"),
                                         ("3d-face-face-env2t-obj0t", "3d-face-face-env2t-obj0t")])
def test_models_by_name_or_stem(name, model, monkeypatch):
    monkeypatch.delenv("CAS_PLUGIN_LIBRARY", raising=False)
    assert load_model(name).name == model


def test_an_existing_path_wins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = (REPO / "library" / "paper" / "B.yaml").read_text(encoding="utf-8")
    Path("paper-A").write_text(text, encoding="utf-8")
    assert load_model("paper-A").name == "paper-B"


def test_unknown_names_list_close_ones(monkeypatch):
    monkeypatch.delenv("CAS_PLUGIN_LIBRARY", raising=False)
    with pytest.raises(ModelError, match=r"paper-Q: no such model file.*Close names: .*paper-"):
        load_model("paper-Q")
    with pytest.raises(ModelError, match="cannot read model file"):
        load_model("missing/paper-A.yaml")  # a path stays a path
    with pytest.raises(ModelError, match=r"fig3-vertex-two-face: no such task file.*fig3-vertex-two-faces"):
        load_task("fig3-vertex-two-face")


def test_tasks_by_name(monkeypatch):
    monkeypatch.delenv("CAS_PLUGIN_LIBRARY", raising=False)
    assert Path(load_task("fig3-vertex-two-faces").path) == library_dir() / "tasks" / "fig3-vertex-two-faces.yaml"


def _without(monkeypatch, *missing):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a, **k: None if name in missing else real(name, *a, **k))


def test_crosscheck_without_scipy_names_the_extra(monkeypatch, capsys):
    _without(monkeypatch, "scipy")
    assert cli.main(["crosscheck", "paper-A"]) == 2
    err = capsys.readouterr().err
    assert 'pip install "cas-plugin[numeric]"' in err and "Traceback" not in err


def test_dask_executor_without_dask_names_the_extra(monkeypatch, tmp_path, capsys):
    from cas_plugin.base.executors import DaskExecutor

    _without(monkeypatch, "distributed")
    with pytest.raises(MissingExtraError) as caught:
        DaskExecutor(1)
    assert caught.value.extra == "dask"
    assert cli.main(["library", "build", "--executor", "dask", "--base", str(tmp_path / "b.sqlite"),
                     "--models", str(REPO / "library" / "paper" / "A.yaml"), "--no-progress"]) == 2
    assert 'pip install "cas-plugin[dask]"' in capsys.readouterr().err
    assert not (tmp_path / "b.sqlite").exists()
