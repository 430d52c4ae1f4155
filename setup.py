"""Build step of the wheel: the top-level ``library/`` travels inside the package.

``library/`` (the paper's models, the principal-contact catalogue, the tasks, the shipped
theorem base ``theorem_base.sqlite`` and ``catalogue_spec.yaml``) is the single source in the
repository; a wheel carries a copy as ``cas_plugin/_library``, which
:func:`cas_plugin.paths.library_dir` finds at run time.  An editable install
(``pip install -e .``) copies nothing: the package then reads the checkout's ``library/``.
Everything else is declared in ``pyproject.toml``.
"""

from __future__ import annotations

import fnmatch
import os
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

LIBRARY = Path(__file__).resolve().parent / "library"
TARGET = ("cas_plugin", "_library")
SKIP = ("*.sqlite-wal", "*.sqlite-shm", "*.sqlite-journal", "*.sqlite.lock", "*.sqlite.rebuild*",
        "__pycache__", "*.pyc", ".*")


def library_files() -> list[Path]:
    """The files of ``library/`` a wheel carries (no SQLite side files, locks or hidden files)."""
    found = []
    for folder, dirs, files in os.walk(LIBRARY):
        dirs[:] = sorted(d for d in dirs if not any(fnmatch.fnmatch(d, p) for p in SKIP))
        found += [Path(folder, f) for f in sorted(files) if not any(fnmatch.fnmatch(f, p) for p in SKIP)]
    return found


class BuildWithLibrary(build_py):
    """``build_py`` that also copies ``library/`` to ``cas_plugin/_library`` in the build folder."""

    def run(self):
        if getattr(self, "editable_mode", False):
            super().run()
            return  # an editable install reads the checkout's library/ directly
        # the package is laid out anew: a build folder left by an earlier build of another
        # layout (moved or deleted modules) would otherwise leak into the wheel
        shutil.rmtree(Path(self.build_lib, TARGET[0]), ignore_errors=True)
        super().run()
        if not (LIBRARY / "paper").is_dir():
            raise SystemExit(f"{LIBRARY}: the model library is missing; build from a checkout "
                             "or an sdist that holds library/")
        target = Path(self.build_lib, *TARGET)
        for source in library_files():
            out = target / source.relative_to(LIBRARY)
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, out)

    def get_outputs(self, include_bytecode=True):
        outputs = super().get_outputs(include_bytecode)
        if getattr(self, "editable_mode", False):
            return outputs
        target = Path(self.build_lib, *TARGET)
        return outputs + [str(target / f.relative_to(LIBRARY)) for f in library_files()]


setup(cmdclass={"build_py": BuildWithLibrary})
