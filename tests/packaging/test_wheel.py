"""The wheel works anywhere: built, installed in a fresh virtual environment outside the
repository, and run from a folder outside it, it gives the answers the checkout gives.

The wheel carries ``library/`` as ``cas_plugin/_library`` (``setup.py``); the checkout's
``library/`` stays the one source.  The wheel is built the way a release is, with
``python -m build`` (an sdist, then the wheel from the sdist, so ``MANIFEST.in`` is checked
too), from a copy of the work tree so that nothing is written into the checkout and no stale
``build/`` folder leaks into the wheel.  Dependencies come from the package registry (pip's
cache makes the install fast).  Marked ``slow``: about a minute.
"""

from __future__ import annotations

import filecmp
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]

# what a copy of the work tree leaves out (never part of a build)
_IGNORE = shutil.ignore_patterns(".git", ".venv", "venv", "build", "dist", "*.egg-info", "__pycache__",
                                 ".pytest_cache", ".hypothesis", "_build", "generated", "reports",
                                 "*.sqlite-wal", "*.sqlite-shm", "*.sqlite.lock", "*.sqlite.rebuild*",
                                 "_library", "*.whl")

# the commands compared, with their JSON output (``report`` writes files instead)
COMMANDS = {
    "paper": ("paper", "--json"),
    "query": ("library", "query", "paper-A", "paper-B", "--json"),
    "task": ("task", "analyse", "cube-in-corner", "--json"),
    "identify": ("identify", "paper-A", "--json"),
}


def _clean_env(user_base: Path) -> dict[str, str]:
    """The environment without anything pointing into the checkout, and a private user base."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("CAS_PLUGIN_") and k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["CAS_PLUGIN_USER_BASE"] = str(user_base)
    env["PYTHONHASHSEED"] = "0"
    return env


def _run(command: list[str], cwd: Path, env: dict, timeout: float = 600):
    proc = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, (f"{command} exited {proc.returncode}\nstdout:\n{proc.stdout[-4000:]}"
                                  f"\nstderr:\n{proc.stderr[-4000:]}")
    return proc


def _build_wheel(tmp: Path) -> Path:
    source = tmp / "source"
    shutil.copytree(REPO, source, ignore=_IGNORE)
    dist = tmp / "dist"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if importlib.util.find_spec("build") is not None:  # the [test] extra has it
        command = [sys.executable, "-m", "build", "--outdir", str(dist), str(source)]
    else:  # pragma: no cover - without the [test] extra: pip builds the wheel
        command = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(dist), str(source)]
    _run(command, tmp, env)
    wheels = sorted(dist.glob("cas_plugin-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


@pytest.fixture(scope="module")
def wheel_install(tmp_path_factory):
    """``(cas-plugin executable of a fresh venv with the wheel installed, the wheel)``."""
    tmp = tmp_path_factory.mktemp("wheel")
    wheel = _build_wheel(tmp)
    env_dir = tmp / "venv"
    venv.EnvBuilder(with_pip=True, system_site_packages=False, symlinks=os.name != "nt").create(env_dir)
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    env = _clean_env(tmp / "unused.sqlite")
    _run([str(bindir / "python"), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)],
         tmp, env)
    where = _run([str(bindir / "python"), "-c", "from cas_plugin.paths import library_dir; "
                  "print(library_dir())"], tmp, env).stdout.strip()
    assert Path(where).parts[-2:] == ("cas_plugin", "_library"), where
    return bindir / "cas-plugin", wheel, where


@pytest.fixture(scope="module")
def outside(tmp_path_factory):
    """A working folder outside the repository."""
    folder = tmp_path_factory.mktemp("outside")
    assert REPO not in folder.resolve().parents
    return folder


def _normalised(value, places: dict[str, str]):
    """The JSON without what legitimately differs between the two runs.

    Timings (``seconds``) are dropped; absolute file paths (``task analyse`` prints the task
    file, the model files and the theorem bases as absolute paths) have the folder of the
    library and of the run's own files replaced by a name (``places``: prefix -> name).
    """
    if isinstance(value, dict):
        return {k: _normalised(v, places) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [_normalised(v, places) for v in value]
    if isinstance(value, str):
        for prefix, name in places.items():
            if value == prefix or value.startswith(prefix + "/"):
                return name + value[len(prefix):]
    return value


def test_wheel_carries_the_library(wheel_install):
    import zipfile

    _, wheel, _ = wheel_install
    names = set(zipfile.ZipFile(wheel).namelist())
    for member in ("paper/A.yaml", "principal_contacts/index.yaml", "tasks/cube-in-corner.yaml",
                   "theorem_base.sqlite", "catalogue_spec.yaml"):
        assert f"cas_plugin/_library/{member}" in names
    assert not any(n.endswith(("-wal", "-shm")) for n in names)
    assert not any(n.split("/")[0] in ("library", "tests", "build") for n in names)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_installed_wheel_answers_like_the_checkout(wheel_install, outside, tmp_path, name):
    exe, _, wheel_library = wheel_install
    args = list(COMMANDS[name])
    installed = _run([str(exe), *args], outside, _clean_env(tmp_path / "wheel" / "user.sqlite"))
    checkout = _run([sys.executable, "-m", "cas_plugin.cli", *args], REPO,
                    dict(_clean_env(tmp_path / "repo" / "user.sqlite"), PYTHONPATH=str(REPO)))
    mine = _normalised(json.loads(installed.stdout), {wheel_library: "LIBRARY",
                                                      str(tmp_path / "wheel"): "RUN"})
    theirs = _normalised(json.loads(checkout.stdout), {str(REPO / "library"): "LIBRARY",
                                                       str(tmp_path / "repo"): "RUN"})
    assert mine == theirs


def test_installed_wheel_writes_the_same_reports(wheel_install, outside, tmp_path):
    exe, _, _ = wheel_install
    mine, theirs = tmp_path / "wheel-reports", tmp_path / "repo-reports"
    _run([str(exe), "report", "-o", str(mine)], outside, _clean_env(tmp_path / "user-wheel.sqlite"))
    _run([sys.executable, "-m", "cas_plugin.cli", "report", "-o", str(theirs)], REPO,
         dict(_clean_env(tmp_path / "user-repo.sqlite"), PYTHONPATH=str(REPO)))
    assert sorted(p.name for p in mine.iterdir()) == sorted(p.name for p in theirs.iterdir())
    texts = sorted(p.name for p in theirs.iterdir() if p.suffix in (".html", ".tex"))
    assert {"planar-peg-in-hole.html", "planar-peg-in-hole.tex", "paper.html", "paper.tex"} <= set(texts)
    match, mismatch, errors = filecmp.cmpfiles(mine, theirs, texts, shallow=False)
    assert not mismatch and not errors, (mismatch, errors)


def test_installed_wheel_names_a_missing_extra(wheel_install, outside, tmp_path):
    """The fresh venv has NumPy (a core dependency) but no SciPy: ``crosscheck`` exits 2
    with the install line."""
    exe, _, _ = wheel_install
    env = _clean_env(tmp_path / "user.sqlite")
    proc = subprocess.run([str(exe), "crosscheck", "paper-A"], cwd=outside, env=env,
                          capture_output=True, text=True, timeout=300)
    if proc.returncode == 0:  # pragma: no cover - scipy came in through some other route
        pytest.skip("scipy is importable in the fresh environment")
    assert proc.returncode == 2, proc.stderr
    assert 'pip install "cas-plugin[numeric]"' in proc.stderr
    assert "Traceback" not in proc.stderr
