"""Shared fixtures: repository paths, the paper's model files and a CLI runner.

Fixtures rather than importable helpers because pytest runs with
``--import-mode=importlib``, under which test modules cannot import each other.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER_DIR = REPO / "library" / "paper"
DATA_DIR = Path(__file__).resolve().parent / "data"
PAPER_MODELS = ("A", "B", "C", "Cprime", "D")


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root (contains ``cas_plugin/`` and ``library/``)."""
    return REPO


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """``tests/data``."""
    return DATA_DIR


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    """``library/paper`` (models A, B, C, Cprime, D of the paper)."""
    return PAPER_DIR


@pytest.fixture(scope="session")
def paper_paths() -> dict[str, Path]:
    """Paths of the paper's models by short name (``"A"`` ... ``"D"``)."""
    paths = {name: PAPER_DIR / f"{name}.yaml" for name in PAPER_MODELS}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    assert not missing, f"paper model files missing: {missing}"
    return paths


@lru_cache(maxsize=None)
def _load(name: str):
    from cas_plugin.model.contact_model import load_model

    return load_model(PAPER_DIR / f"{name}.yaml")


@pytest.fixture(scope="session")
def paper_model():
    """``paper_model("A")`` -> the loaded :class:`ContactModel` (cached for the session)."""
    return _load


@dataclass(frozen=True)
class CliResult:
    """One finished ``cas-plugin`` process."""

    args: tuple[str, ...]
    returncode: int
    stdout: str
    stderr: str

    def json(self):
        """The parsed JSON of stdout (fails the test with the output when it is not JSON)."""
        try:
            return json.loads(self.stdout)
        except json.JSONDecodeError as exc:  # pragma: no cover - only on failure
            pytest.fail(f"stdout of {self.args} is not JSON ({exc}):\n{self.stdout}\n"
                        f"stderr:\n{self.stderr}")


def _run_cli(*args, cwd=None, timeout=300) -> CliResult:
    env = dict(os.environ)
    # the package is used from the checkout, installed or not
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    proc = subprocess.run([sys.executable, "-m", "cas_plugin.cli", *map(str, args)],
                          cwd=cwd or REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)
    return CliResult(tuple(map(str, args)), proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture(scope="session")
def cli():
    """``cli("identify", path, "--json")`` runs ``python -m cas_plugin.cli`` in a subprocess."""
    return _run_cli


HARD_SYSTEM = DATA_DIR / "hard" / "consistent_12_unknowns.json"
CROSSING_TRIALS = DATA_DIR / "hard" / "crossing_edges_trials.json"


def _parsed_system(names, texts):
    """``(ring, integer polynomials)`` of polynomial texts, with the whitelist parser."""
    import sympy

    from cas_plugin.algebra.polys import Ring, to_fmpz_primitive
    from cas_plugin.model.expressions import parse_expression

    ring = Ring(names)
    symbols = {n: sympy.Symbol(n) for n in ring.names}
    return ring, [to_fmpz_primitive(ring.from_sympy(parse_expression(
        t.replace("^", "**"), symbols, rational=True)), ring) for t in texts]


@pytest.fixture(scope="session")
def hard_system():
    """11 equations in 12 unknowns from a catalogue pair: consistent, and no backend here
    finishes its Gröbner basis in minutes (Singular was stopped after 120 s).

    Returns ``(ring, integer polynomials)``, parsed with the whitelist parser.
    """
    data = json.loads(HARD_SYSTEM.read_text())
    return _parsed_system(data["names"], data["polys"])


@pytest.fixture(scope="session")
def crossing_trials():
    """Two 14-equation trial systems in 22 unknowns (seven rotations) of a crossing-edge
    certificate search: ``{"consistent": (ring, polys), "contradictory": (ring, polys)}``."""
    data = json.loads(CROSSING_TRIALS.read_text())
    return {key: _parsed_system(data["names"], data[key])
            for key in ("consistent", "contradictory")}


class _FakePrinter:
    """The part of IPython's ``PrettyPrinter`` that ``_repr_pretty_`` uses."""

    def __init__(self):
        self.out = []

    def text(self, s):
        self.out.append(s)


@pytest.fixture(scope="session")
def pretty_printed():
    """``record -> [output, output in a cycle]`` of ``_repr_pretty_`` (IPython need not be installed)."""
    def run(record):
        outputs = []
        for cycle in (False, True):
            printer = _FakePrinter()
            record._repr_pretty_(printer, cycle)
            outputs.append(printer.out)
        return outputs
    return run


def _process_running(pid) -> bool:
    """Whether a process exists and is not a zombie (Linux /proc)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return False


@pytest.fixture(scope="session")
def process_running():
    """``process_running(pid)``: the process exists and is not a zombie."""
    return _process_running


@pytest.fixture(scope="session")
def hard_trial_process(repo_root, hard_system):
    """``start(seconds, setup="")``: a Python process that runs ``setup``, prints its pid and
    decides the hard system by ``unit_within(..., seconds)``; returns ``(Popen, pid)``."""
    import subprocess
    import sys

    ring, polys = hard_system

    def start(seconds: float, setup: str = ""):
        code = f"""
import os, sys
sys.path.insert(0, {str(repo_root)!r})
import flint
from cas_plugin.algebra.ideal import Ideal, unit_within
from cas_plugin.algebra.polys import Ring
{setup}
ring = Ring({list(ring.names)!r})
polys = [flint.fmpz_mpoly(text, ring.zctx) for text in {[str(p) for p in polys]!r}]
print(os.getpid(), flush=True)
unit_within(Ideal(ring, polys), {seconds!r})
"""
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        return proc, int(proc.stdout.readline())

    return start
