"""Progress on stderr (cas_plugin.progress): a bar on a terminal, silence on a pipe."""

from __future__ import annotations

import os
import pty
import subprocess
import sys

from cas_plugin.progress import Progress
from cas_plugin.task import VerdictSource, analyse_task, load_task, open_base

ARGS = ["task", "analyse", "fig3-vertex-two-faces", "--no-remedies"]


class _Recorder:
    def __init__(self):
        self.total, self.labels = 0, []

    def add(self, steps):
        self.total += steps

    def advance(self, label, verdict=""):
        self.labels.append((label, verdict))


def test_an_analysis_advances_once_per_state_and_pair(repo_root, tmp_path):
    task = load_task(repo_root / "library" / "tasks" / "fig3-vertex-two-faces.yaml")
    rec = _Recorder()
    a = analyse_task(task, source=VerdictSource(open_base(tmp_path / "u.sqlite"), budget=None),
                     remedies=False, progress=rec)
    assert rec.total == len(rec.labels) == len(a.states) + len(a.pairs) == 3
    assert rec.labels[-1] == (f"pair {a.pairs[0].a} | {a.pairs[0].b}", "indistinguishable")


def _run(repo_root, tmp_path, stderr_terminal: bool):
    env = {**os.environ, "PYTHONPATH": str(repo_root), "COLUMNS": "120",
           "CAS_PLUGIN_USER_BASE": str(tmp_path / "u.sqlite")}
    env.pop("CI", None)
    cmd = [sys.executable, "-m", "cas_plugin.cli", *ARGS]
    if not stderr_terminal:
        p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
        return p.returncode, p.stdout, p.stderr
    master, slave = pty.openpty()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    out = p.communicate(timeout=120)[0]
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # the terminal closed with the process
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return p.returncode, out, b"".join(chunks).decode("utf-8", "replace")


def test_task_analyse_shows_a_bar_on_a_terminal_and_nothing_on_a_pipe(repo_root, tmp_path):
    rc, out, err = _run(repo_root, tmp_path, stderr_terminal=True)
    assert rc == 0 and "feasibility" in out
    assert "task fig3-vertex-two-faces" in err and "3/3" in err, err[-500:]
    rc, out_piped, err_piped = _run(repo_root, tmp_path, stderr_terminal=False)
    assert rc == 0 and err_piped == ""
    assert out_piped.splitlines()[:3] == out.splitlines()[:3]


def test_plain_lines_off_a_terminal_when_asked(capsys):
    with Progress("theorem base", 2, plain=True) as bar:
        bar.advance("paper-A", "globally_identifiable", 0.25)
        bar.add(1)
        bar.advance("paper-B", "globally_identifiable")
    err = capsys.readouterr().err.splitlines()
    assert err == ["[1/2] paper-A: globally_identifiable (0.2 s)",
                   "[2/3] paper-B: globally_identifiable"]
