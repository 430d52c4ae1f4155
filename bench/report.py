"""Benchmark of the main job, ``cas-plugin report`` (issue 6), measured in this one run.

    python bench/report.py [--repeat N]

Prints the wall time of the default job (planar peg-in-hole task + paper
reproduction, formats html and tex, i.e. without the PDF compilation) in a fresh
process: first with the shipped theorem base and an empty user base (what a
fresh clone pays for the verdicts the shipped base lacks), then with every
verdict stored (target <= 5 s), its ratio to the target, the CPU time (the wall
time of a shared machine overstates it), the time of ``python -c pass`` on the
same machine for comparison, an in-process breakdown (imports, paper data and
view, task view, HTML and LaTeX rendering) and, separately, the PDF compilation
time.  Outputs go to a temporary folder; ``reports/`` is not touched.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
TARGET = 5.0


CPU: list[float] = []  # CPU seconds (user + system) of each timed child process


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_cli(args, env) -> float:
    cpu0 = _child_cpu()
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "cas_plugin.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    CPU.append(_child_cpu() - cpu0)
    if proc.returncode != 0:
        raise SystemExit(f"cas-plugin {' '.join(args)} failed ({proc.returncode}):\n"
                         f"{proc.stderr}")
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)

    from cas_plugin.base.store import shipped_base_path

    shipped = shipped_base_path()
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        env = dict(os.environ, PYTHONPATH=str(ROOT),
                   CAS_PLUGIN_USER_BASE=str(Path(tmp) / "user.sqlite"))
        print(f"shipped theorem base: {shipped} ({'present' if shipped.exists() else 'MISSING'})")
        # a fresh clone: the shipped base only; whatever it lacks is computed by the first run
        # and stored in the (temporary) user base
        first = timed_cli(["report", "-o", str(Path(tmp) / "first"), "--format", "html,tex"], env)
        print(f"first run, empty user base: {first:.2f} s wall, {CPU[-1]:.2f} s CPU "
              "(computes the verdicts the shipped base lacks)")
        CPU.clear()
        times = [timed_cli(["report", "-o", str(Path(tmp) / f"run{i}"), "--format", "html,tex"],
                           env) for i in range(args.repeat)]
        cpu = statistics.median(CPU)
        bare = statistics.median(
            timed_cli_bare() for _ in range(args.repeat))
        best, median = min(times), statistics.median(times)
        print(f"default job (html + tex), fresh process, every verdict stored: median "
              f"{median:.2f} s, best {best:.2f} s "
              f"over {len(times)} runs; target {TARGET:.1f} s -> ratio {median / TARGET:.2f} "
              f"({'meets' if median <= TARGET else 'MISSES'} the target)")
        print(f"CPU time of the default job (user + system): median {cpu:.2f} s; wall/CPU "
              f"{median / cpu:.1f} (above 1 the machine is shared; load average "
              f"{os.getloadavg()[0]:.1f})")
        print(f"python -c pass on this machine: {bare:.3f} s")
        os.environ["CAS_PLUGIN_USER_BASE"] = env["CAS_PLUGIN_USER_BASE"]
        breakdown(Path(tmp))
    return 0


def timed_cli_bare() -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - start


def breakdown(tmp: Path) -> None:
    """In-process times of the steps of the default job (after the runs above)."""
    t0 = time.perf_counter()
    from cas_plugin import report as R

    t1 = time.perf_counter()
    paper = R.paper_report()
    t2 = time.perf_counter()
    task = R.task_report(R.default_task_path())
    t3 = time.perf_counter()
    html = [R.render(v, "html") for v in (paper, task)]
    t4 = time.perf_counter()
    tex = [R.render(v, "tex") for v in (paper, task)]
    t5 = time.perf_counter()
    print(f"breakdown (in process): imports {t1 - t0:.2f} s, paper data + view {t2 - t1:.2f} s, "
          f"task view {t3 - t2:.2f} s, HTML {t4 - t3:.2f} s, LaTeX {t5 - t4:.2f} s")
    if R.latex_engine() is None:
        print("PDF: no LaTeX engine on PATH")
        return
    t6 = time.perf_counter()
    for source in tex:
        R.compile_pdf(source)
    print(f"PDF compilation of both reports (not part of the target): "
          f"{time.perf_counter() - t6:.2f} s; HTML sizes {', '.join(str(len(h)) for h in html)} "
          "characters")


if __name__ == "__main__":
    sys.exit(main())
