"""Hostile input: every case gets a clear message, exit 2 (or 3), in bounded time and memory.

Each case runs ``python -m cas_plugin.cli`` in a child process and asserts its exit code, what
its message says, a wall time of at most 10 s and a peak RSS of at most 500 MB (measured with
``os.wait4`` on that child; an address-space limit guards the machine if a limit regresses).
The fixtures are generated in ``tmp_path``: alias bombs, FIFOs, devices, non-UTF-8 and binary
files, expansion bombs, fullwidth identifiers, bad numbers, and output targets that must never
be replaced.
"""

from __future__ import annotations

import os
import resource
import shutil
import sqlite3
import stat
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "library" / "paper"
TASK = REPO / "library" / "tasks" / "fig3-vertex-two-faces.yaml"
WALL_SECONDS = 10.0
PEAK_RSS_MB = 500
ADDRESS_SPACE = 6 << 30  # a guard only: the assertion is on the measured RSS

GOOD = """\
name: good
sensors: [x]
parameters: [p1]
equations: ["x - p1"]
"""

OTHER = """\
name: other
sensors: [x]
parameters: [q1, q2]
equations: ["q1*x - q2"]
"""


def _bomb(field: str, levels: int = 7) -> str:
    """A 'billion laughs' model file: ``field`` holds 9**levels copies of one string."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    fields = {"name": "bomb", "sensors": "[x]", "parameters": "[p1]", "equations": "['x - p1']"}
    fields[field] = "[" + ", ".join([f"*a{levels - 1}"] * 9) + "]"
    return "\n".join(lines + [f"{k}: {v}" for k, v in fields.items()]) + "\n"


def _model(equation: str, *, parameters="[p1, p2, p3, p4, p5]", sensors="[x, y]",
           extra: str = "") -> str:
    return (f"name: hostile\nsensors: {sensors}\nparameters: {parameters}\n"
            f"equations: [{equation!r}]\n{extra}")


@dataclass(frozen=True)
class Run:
    returncode: int
    stdout: str
    stderr: str
    seconds: float
    peak_mb: float


def _limit_child():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def run_cli(*args, cwd=None, env=None) -> Run:
    """Run the CLI; the wall time and peak RSS are those of this child alone (``os.wait4``)."""
    full_env = dict(os.environ)
    full_env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO),
                                                           full_env.get("PYTHONPATH")]))
    full_env.update(env or {})
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.monotonic()
        proc = subprocess.Popen([sys.executable, "-m", "cas_plugin.cli", *map(str, args)],
                                cwd=cwd or REPO, env=full_env, stdin=subprocess.DEVNULL,
                                stdout=out, stderr=err, preexec_fn=_limit_child)
        timer = threading.Timer(3 * WALL_SECONDS, proc.kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
        seconds = time.monotonic() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return Run(proc.returncode, out.read().decode("utf-8", "replace"),
                   err.read().decode("utf-8", "replace"), seconds, usage.ru_maxrss / 1024)


def check(run: Run, rc: int, *needles: str) -> None:
    where = f"rc {run.returncode}, {run.seconds:.1f} s, {run.peak_mb:.0f} MB\n{run.stderr[-3000:]}"
    assert run.returncode == rc, where
    assert "Traceback" not in run.stderr, where
    assert run.seconds <= WALL_SECONDS, where
    assert run.peak_mb <= PEAK_RSS_MB, where
    assert len(run.stderr) < 4000, where  # a value is quoted, never dumped
    assert "\x1b" not in run.stderr and "\x1b" not in run.stdout, where
    for needle in needles:
        assert needle in run.stderr, f"{needle!r} not in the message\n{where}"


# -- input files ------------------------------------------------------------------------------

def _fifo(tmp: Path) -> Path:
    path = tmp / "fifo.yaml"
    os.mkfifo(path)
    return path


def _write(name: str, data):
    def make(tmp: Path) -> Path:
        path = tmp / name
        if isinstance(data, str):
            path.write_text(data, encoding="utf-8")
        else:
            path.write_bytes(data)
        return path
    return make


def _fixed(path):
    return lambda tmp: Path(path)


def _dir(tmp: Path) -> Path:
    (tmp / "adir.yaml").mkdir()
    return tmp / "adir.yaml"


def _symlink_to(target):
    def make(tmp: Path) -> Path:
        link = tmp / "link.yaml"
        link.symlink_to(target)
        return link
    return make


INPUTS = {
    "fifo": (_fifo, "not a regular file (a FIFO)"),
    "dev-zero": (_fixed("/dev/zero"), "not a regular file (a character device)"),
    "dev-null": (_fixed("/dev/null"), "not a regular file (a character device)"),
    "symlink-to-dev-zero": (_symlink_to("/dev/zero"), "a character device"),
    "directory": (_dir, "not a regular file (a directory)"),
    "missing": (_fixed("/nonexistent/model.yaml"), "No such file or directory"),
    "oversize": (_write("big.yaml", GOOD + "#" * (1 << 20) + "\n"), "larger than the limit of 1048576 bytes"),
    "latin-1": (_write("latin1.yaml", GOOD.replace("good", "g\xe9od").encode("latin-1")),
                "not UTF-8 text: invalid byte 0xe9 at byte offset 7"),
    "utf-16-le": (_write("u16le.yaml", GOOD.encode("utf-16")), "UTF-16"),
    "utf-16-be": (_write("u16be.yaml", b"\xfe\xff" + GOOD.encode("utf-16-be")), "UTF-16"),
    "nul-bytes": (_write("nul.yaml", GOOD.encode() + b"\0\0\0"), "NUL byte at byte offset"),
    "random-binary": (_write("bin.yaml", bytes(range(128, 256)) * 64), "not UTF-8 text"),
    "alias-bomb-title": (_write("b1.yaml", _bomb("title")), "aliases expanded"),
    "alias-bomb-name": (_write("b2.yaml", _bomb("name")), "aliases expanded"),
    "alias-bomb-sensors": (_write("b3.yaml", _bomb("sensors")), "aliases expanded"),
    "alias-bomb-equations": (_write("b4.yaml", _bomb("equations")), "aliases expanded"),
    "alias-bomb-definitions": (_write("b5.yaml", _bomb("definitions")), "aliases expanded"),
    "alias-bomb-long-string": (_write("b6.yaml", "s: &s '" + "x" * 4000 + "'\n" + _bomb("title", 4)
                                      .replace('"lol"', "*s")), "aliases expanded"),
    "recursive-alias": (_write("rec.yaml", GOOD + "title: &t [*t]\n"), "contains it"),
    "merge-key-bomb": (_write("merge.yaml", "".join(
        f"m{i}: &m{i} {{" + ", ".join(f"k{j}: *m{i - 1}" for j in range(9)) + "}\n"
        if i else "m0: &m0 {a: lol, b: lol}\n" for i in range(7)) + GOOD), "aliases expanded"),
    "unhashable-key-list": (_write("uk1.yaml", GOOD + "? [a, b]\n: 1\n"),
                            "a YAML key must be a plain value, not a list at line 5"),
    "unhashable-key-map": (_write("uk2.yaml", GOOD + "? {a: 1}\n: 1\n"),
                           "a YAML key must be a plain value, not a dict"),
    "duplicate-key": (_write("dup.yaml", GOOD + "sensors: [y]\n"), "duplicate key"),
    "deep-yaml": (_write("deep.yaml", "title: " + "[" * 5000 + "]" * 5000 + "\n" + GOOD),
                  "cas-plugin: error:"),
    "invalid-yaml": (_write("inv.yaml", "name: [unclosed\n"), "invalid YAML at line"),
    "esc-in-name": (_write("esc.yaml", GOOD.replace("good", '"\\e[2J\\e[31mowned"')),
                    "cas-plugin: error:"),
    "huge-value": (_write("huge.yaml", GOOD.replace("sensors: [x]", "sensors: " + "x" * 500_000)),
                   "characters in all"),
}


@pytest.mark.parametrize("case", sorted(INPUTS))
def test_hostile_model_file(case, tmp_path):
    make, needle = INPUTS[case]
    run = run_cli("identify", make(tmp_path))
    check(run, 2, needle)


@pytest.mark.parametrize("case", ["fifo", "dev-zero", "directory", "latin-1", "utf-16-le",
                                  "alias-bomb-title", "duplicate-key", "unhashable-key-list"])
def test_hostile_task_file(case, tmp_path):
    make, needle = INPUTS[case]
    if case == "duplicate-key":
        path = tmp_path / "task.yaml"
        text = TASK.read_text(encoding="utf-8")
        path.write_text(text + "\ndimension: 2\n", encoding="utf-8")
        needle = "duplicate key"
    else:
        path = make(tmp_path)
    run = run_cli("task", "analyse", path, "--base", tmp_path / "user.sqlite")
    check(run, 2, needle)


def test_shipped_task_with_aliases_still_parses():
    from cas_plugin.model.yaml_text import read_yaml

    data = read_yaml(REPO / "library" / "tasks" / "cube-in-corner.yaml", "task file")
    assert data["name"] == "cube-in-corner"


def test_esc_in_value_is_escaped(tmp_path):
    path = tmp_path / "esc.yaml"
    path.write_text(GOOD.replace("sensors: [x]", 'sensors: "\\e]0;pwned\\a"'), encoding="utf-8")
    run = run_cli("identify", path)
    check(run, 2, "\\x1b]0;pwned")


def test_esc_in_title_is_escaped_in_text_output(tmp_path):
    path = tmp_path / "esc.yaml"
    path.write_text(GOOD + 'title: "\\e[31mred"\n', encoding="utf-8")
    from cas_plugin.cli import _printable

    assert _printable("a\x1b[31mred\n\tb") == "a\\x1b[31mred\n\tb"
    check(run_cli("identify", path), 0)


# -- expressions ------------------------------------------------------------------------------

EXPRESSIONS = {
    "power-of-sum": (_model("(p1+p2+p3+p4+p5+x+y)**64"), "above the limit of 20000"),
    "product-of-powers": (_model("(x+p1+1)**20*(y+p2+1)**20"), "above the limit of 20000"),
    "degree": (_model("x**64*x**64*x**64*x**64*x**64 - p1"), "above the limit of 256"),
    "exponent-literal": (_model("x**65 - p1"), "exponent larger than 64"),
    "exponent-huge": (_model("x**" + "9" * 100 + " - p1"), "exponent larger than 64"),
    "number-bits": (_model("(((9**64)**64)**64)*x - p1"), "above the limit of 4096"),
    "decimal-exponent": (_model("1e999*x - p1"), "number too large"),
    "chained-definitions": (_model("d9 - p1", extra="definitions: {" + ", ".join(
        ["d0: '(x + y + p2)**2'"] + [f"d{i}: 'd{i - 1}**2'" for i in range(1, 10)]) + "}\n"),
        "definitions.d"),
    "chained-products": (_model("d9 - p1", extra="definitions: {" + ", ".join(
        ["d0: '(x + y + p2 + 1)'"] + [f"d{i}: 'd{i - 1}*(d{i - 1} + p3)'" for i in range(1, 10)])
        + "}\n"), "above the limit"),
    "fullwidth-x": (_model("\uff58 - p1"), "U+FF58"),
    "fullwidth-p5": (_model("x - \uff505"), "which Python would silently read as 'p'"),
    "fullwidth-sin": (_model("\uff53\uff49\uff4e(theta) - p1", sensors="[theta, x]",
                             extra="angles: [theta]\n"), "non-ASCII character"),
    "greek-name": (_model("\u03b8 - p1"), "U+03B8"),
    "long": (_model("+".join(["x"] * 12000)), "longer than 20000"),
    "deep-parens": (_model("(" * 500 + "x" + ")" * 500), "syntax error"),
    "deep-unary": (_model("-" * 400 + "x"), "nested deeper"),
    "dunder": (_model("x.__class__"), "not allowed"),
    "lambda": (_model("(lambda: x)()"), "not allowed"),
    "void-on-circle": (_model("(cos(theta)**2 + sin(theta)**2 - 1)*(p1*x + p2*y + p3 + p4 + p5)",
                              sensors="[theta, x, y]", extra="angles: [theta]\n"),
                       "vanishes identically on the unit circles"),
    "void-on-circle-expanded": (_model("p1*x*cos(t)**2 + p1*x*sin(t)**2 - p1*x + (p2 + p3 + p4 "
                                       "+ p5)*(cos(u)**4 - sin(u)**4 - cos(u)**2 + sin(u)**2)",
                                       sensors="[t, u, x]", extra="angles: [t, u]\n"),
                                "vanishes identically on the unit circles"),
    "no-parameters": (_model("x - 1", parameters="[]"), "no unknown parameters"),
    "all-known": (_model("x - p1", parameters="[p1]", extra="known: [p1]\n"),
                  "no unknown parameters"),
}


@pytest.mark.parametrize("case", sorted(EXPRESSIONS))
def test_hostile_expression(case, tmp_path):
    text, needle = EXPRESSIONS[case]
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    check(run_cli("identify", path), 2, needle)


# -- command-line arguments -------------------------------------------------------------------

A, B = PAPER / "A.yaml", PAPER / "B.yaml"
ARGUMENTS = {
    "identify-budget-nan": (["identify", A, "--exact", "--budget", "nan"], "finite number > 0"),
    "identify-budget-inf": (["identify", A, "--budget", "inf"], "finite number > 0"),
    "identify-budget-negative": (["identify", A, "--budget", "-1"], "finite number > 0"),
    "identify-budget-zero": (["identify", A, "--budget", "0"], "finite number > 0"),
    "identify-budget-text": (["identify", A, "--budget", "soon"], "is not a number"),
    "task-budget-nan": (["task", "analyse", TASK, "--budget", "nan"], "finite number >= 0"),
    "task-budget-negative": (["task", "analyse", TASK, "--budget", "-1"], "finite number >= 0"),
    "build-budget-nan": (["library", "build", "--budget", "nan"], "finite number > 0"),
    "build-budget-inf": (["library", "build", "--budget", "inf"], "finite number > 0"),
    "build-jobs-zero": (["library", "build", "--jobs", "0"], "use an integer >= 1"),
    "build-jobs-negative": (["library", "build", "--jobs", "-3"], "use an integer >= 1"),
    "identify-seed-negative": (["identify", A, "--seed", "-5"], "negative"),
    "distinguish-seed-negative": (["distinguish", A, B, "--seed", "-5"], "negative"),
    "report-seed-negative": (["report", "--seed", "-1"], "negative"),
    "paper-seed-negative": (["paper", "--seed", "-1"], "negative"),
    "seed-text": (["identify", A, "--seed", "abc"], "is not an integer"),
    "given-repeated": (["distinguish", A, B, "--given", "p3=q3,p3=q4"], "'p3' is given twice"),
    "order-huge": (["identify", A, "--order", "1000000000"], "order out of range"),
}


@pytest.mark.parametrize("case", sorted(ARGUMENTS))
def test_hostile_argument(case):
    args, needle = ARGUMENTS[case]
    check(run_cli(*args), 2, needle)


@pytest.mark.parametrize("case", ["fifo", "latin-1", "alias-bomb-title", "duplicate-key",
                                  "directory"])
def test_hostile_given_file(case, tmp_path):
    make, needle = INPUTS[case]
    path = make(tmp_path)
    if case == "duplicate-key":
        path.write_text("given: {p3: q3}\ngiven: {p4: q4}\n", encoding="utf-8")
    check(run_cli("distinguish", A, B, "--given", path), 2, needle)


# -- outputs ----------------------------------------------------------------------------------

def test_export_never_replaces_a_device(tmp_path):
    before = os.stat("/dev/null")
    check(run_cli("task", "export", TASK, "--format", "json", "-o", "/dev/null"), 2,
          "not a regular file (a character device)")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert os.stat("/dev/null").st_ino == before.st_ino


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_export_never_replaces_dev_full():
    check(run_cli("task", "export", TASK, "--format", "dot", "-o", "/dev/full"), 2,
          "a character device")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_export_to_a_directory_fifo_symlink_or_empty_path(tmp_path):
    (tmp_path / "d").mkdir()
    os.mkfifo(tmp_path / "fifo")
    target = tmp_path / "target.txt"
    target.write_text("keep")
    (tmp_path / "link").symlink_to(target)
    for out, needle in ((tmp_path / "d", "a directory"), (tmp_path / "fifo", "a FIFO"),
                        (tmp_path / "link", "a symbolic link"), ("", "the output path is empty")):
        check(run_cli("task", "export", TASK, "--format", "json", "-o", out), 2, needle)
    assert target.read_text() == "keep" and (tmp_path / "link").is_symlink()
    assert (tmp_path / "d").is_dir() and stat.S_ISFIFO(os.stat(tmp_path / "fifo").st_mode)


def test_export_under_a_file_says_why(tmp_path):
    (tmp_path / "file.txt").write_text("x")
    check(run_cli("task", "export", TASK, "--format", "json", "-o", tmp_path / "file.txt" / "o"),
          2, "Not a directory")


def test_write_atomic_refusals(tmp_path):
    from cas_plugin.errors import ModelError
    from cas_plugin.paths import write_atomic

    out = write_atomic(tmp_path / "new" / "deeper" / "a.txt", "text")  # missing folders made
    assert out.read_text() == "text"
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(ModelError, match="Permission denied"):
            write_atomic(ro / "a.txt", "text")
    for bad in (tmp_path, "/dev/null", ""):
        with pytest.raises(ModelError):
            write_atomic(bad, "text")


def test_report_output_refusals(tmp_path):
    (tmp_path / "file.txt").write_text("x")
    check(run_cli("report", "--paper", "--format", "md", "-o", tmp_path / "file.txt"), 2,
          "not a folder")
    check(run_cli("report", "--paper", "--format", "md", "-o", ""), 2, "output folder is empty")


@pytest.mark.parametrize("command", [("library", "list"), ("library", "show", "paper-A"),
                                     ("library", "query", "paper-A"),
                                     ("library", "build", "--no-progress"),
                                     ("task", "analyse", str(TASK))])
@pytest.mark.parametrize("kind", ["directory", "dev-null"])
def test_base_that_is_not_a_file(command, kind, tmp_path):
    base = tmp_path if kind == "directory" else Path("/dev/null")
    check(run_cli(*command, "--base", base), 2, "not a theorem base file")
    assert not (tmp_path.parent / (tmp_path.name + ".lock")).exists()


# -- no silent data loss ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_base(tmp_path_factory):
    from cas_plugin.base.builder import build

    d = tmp_path_factory.mktemp("models")
    (d / "good.yaml").write_text(GOOD)
    (d / "other.yaml").write_text(OTHER)
    base = tmp_path_factory.mktemp("base") / "tb.sqlite"
    build([d], base, jobs=1, progress=False)
    return d, base


def _rows(base) -> tuple[int, int, int]:
    with sqlite3.connect(base) as conn:
        return tuple(conn.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
                     for t in ("models", "identifiability", "distinguishability"))


def _copied(small_base, tmp_path, name="tb.sqlite"):
    """The small base's models folder and a fresh copy of its base."""
    models, base = small_base
    shutil.copy(base, tmp_path / name)
    return models, tmp_path / name


def test_build_with_some_models_deletes_nothing(small_base, tmp_path):
    models, copy = _copied(small_base, tmp_path)
    before = _rows(copy)
    run = run_cli("library", "build", "--no-progress", "--base", copy, "--models",
                  models / "good.yaml")
    check(run, 0, "pruned 0 stale rows")
    assert _rows(copy) == before


def test_prune_is_explicit(small_base, tmp_path):
    models, copy = _copied(small_base, tmp_path)
    run = run_cli("library", "build", "--no-progress", "--prune", "--base", copy, "--models",
                  models / "good.yaml")
    check(run, 0)
    assert _rows(copy)[0] == 1


def test_prune_of_the_shipped_base_needs_rebuild(small_base, tmp_path):
    models, shipped = _copied(small_base, tmp_path, "shipped.sqlite")
    before = _rows(shipped)
    run = run_cli("library", "build", "--no-progress", "--prune", "--models", models / "good.yaml",
                  env={"CAS_PLUGIN_SHIPPED_BASE": str(shipped)})
    check(run, 2, "--prune on the shipped theorem base needs --rebuild")
    assert _rows(shipped) == before


def test_jobs_are_capped(small_base, tmp_path):
    models, copy = _copied(small_base, tmp_path)
    run = run_cli("library", "build", "--no-progress", "--jobs", "1000", "--base", copy,
                  "--models", models)
    check(run, 0, "--jobs 1000 capped to")


# -- honest verdicts and failures (issue 17) --------------------------------------------------

def test_order_below_closure_is_inconclusive():
    run = run_cli("identify", PAPER / "A.yaml", "--order", "1")
    check(run, 0)
    assert run.stdout.startswith("paper-A: inconclusive"), run.stdout
    assert "not closed yet" in run.stdout and "by order 1" in run.stdout, run.stdout
    assert "unidentifiable (Taylor" not in run.stdout
    default = run_cli("identify", PAPER / "A.yaml")
    check(default, 0)
    assert default.stdout.startswith("paper-A: globally_identifiable"), default.stdout
    assert "not closed yet" not in default.stdout


def test_corrupt_user_base_does_not_break_shipped_queries(tmp_path):
    user = tmp_path / "user.sqlite"
    user.write_bytes(os.urandom(8192))
    before = user.read_bytes()
    run = run_cli("library", "query", "paper-A", "paper-B", "--json",
                  env={"CAS_PLUGIN_USER_BASE": str(user)})
    check(run, 0, str(user), "user theorem base", "answering from the shipped theorem base")
    assert '"a": "paper-A"' in run.stdout and '"b": "paper-B"' in run.stdout
    assert user.read_bytes() == before  # never overwritten


def test_a_tampered_row_is_refused_by_name(small_base, tmp_path):
    """Bytes changed inside a stored result pass SQLite's quick_check, not the row checksum."""
    models, copy = _copied(small_base, tmp_path)
    conn = sqlite3.connect(copy)
    try:
        digest, = conn.execute("SELECT hash FROM identifiability WHERE model = 'good'").fetchone()
        conn.execute("UPDATE identifiability SET result = replace(result, 'globally', 'GLOBALLY') "
                     "WHERE hash = ?", (digest,))
        conn.commit()
        assert conn.execute("PRAGMA quick_check").fetchone()[0] == "ok"
    finally:
        conn.close()
    run = run_cli("library", "query", "good", "--base", copy)
    check(run, 2, str(copy), "table identifiability", digest, "checksum mismatch")
    run = run_cli("library", "build", "--check", "--base", copy, "--models", models)
    check(run, 1)
    assert f"damaged row in table identifiability, hash {digest} (model good): checksum " \
           "mismatch" in run.stdout


def test_unreachable_scheduler_fails_fast(tmp_path):
    pytest.importorskip("distributed")
    run = run_cli("library", "build", "--no-progress", "--base", tmp_path / "tb.sqlite",
                  "--models", PAPER / "A.yaml", "--scheduler", "tcp://127.0.0.1:1")
    check(run, 3, "cannot reach the Dask scheduler at tcp://127.0.0.1:1")
