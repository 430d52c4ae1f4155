"""Benchmark of the theorem base (issue 4), every number measured in this one run.

    python bench/theorem_base.py [--models DIR ...] [--repeat N]

Prints: full build time with ``--jobs 2`` (target <= 60 s), the speed-up of
``--jobs 2`` over ``--jobs 1`` (target >= 1.7x), the time to add one new model
to a built base (target <= 5 s), the in-process query time (target <= 1 ms)
and its ratio to recomputing the same verdict (target >= 1000x), and the
whole-process ``cas-plugin library query`` time (target <= 0.3 s) next to a bare
``python -c pass`` on the same machine.  Builds run on copies in a temporary
directory; the shipped base is not touched.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

NEW_MODEL = """\
name: bench-new-vertex-edge
title: Vertex at a known gripper point (1, 0) on an environment edge (a new model)
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2, p5]
equations:
  - "p5 + p2*cos(theta) - p1*sin(theta) + p2*x - p1*y"
constraints:
  - "p1**2 + p2**2 - 1"
"""


def cli(*args) -> tuple[float, subprocess.CompletedProcess]:
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "cas_plugin.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    elapsed = time.perf_counter() - start
    if proc.returncode not in (0,):
        raise SystemExit(f"command failed ({proc.returncode}): {' '.join(map(str, args))}\n"
                         f"{proc.stderr}")
    return elapsed, proc


def timed_build(base, models, jobs) -> tuple[float, dict]:
    elapsed, proc = cli("library", "build", "--base", base, "--models", *models, "--jobs", jobs,
                        "--no-progress", "--json")
    return elapsed, json.loads(proc.stdout)


def per_call(fn, repeat: int) -> float:
    """Median seconds per call over ``repeat`` calls (in 5 batches)."""
    batch = max(1, repeat // 5)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(batch):
            fn()
        times.append((time.perf_counter() - start) / batch)
    return statistics.median(times)


def line(label, value, unit, target, ok):
    print(f"{label:<52} {value:>10.4g} {unit:<3} target {target:<10} "
          f"{'PASS' if ok else 'MISS'}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=None,
                        help="model directories (default: the library's)")
    parser.add_argument("--repeat", type=int, default=2000, help="query repetitions")
    args = parser.parse_args(argv)

    from cas_plugin.build import default_model_paths

    sources = [Path(p) for p in args.models] if args.models else default_model_paths()
    work = Path(tempfile.mkdtemp(prefix="cas-bench-"))
    try:
        models = []
        for i, src in enumerate(sources):
            dst = work / f"models{i}"
            shutil.copytree(src, dst)
            models.append(dst)

        t2, s2 = timed_build(work / "jobs2.sqlite", models, 2)
        t1, s1 = timed_build(work / "jobs1.sqlite", models, 1)
        print(f"catalogue: {s2['models']} models, {s2['conditions']} given conditions, "
              f"{s2['computed']} tests computed, {s2['skipped_pairs']} pairs on different "
              f"sensor sets skipped; errors {s2['errors']}, inconclusive {s2['inconclusive']}")
        print(f"cpu count {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} at start of "
              "the query phase")

        new_dir = work / "new"
        new_dir.mkdir()
        (new_dir / "new.yaml").write_text(NEW_MODEL)
        t_add, s_add = timed_build(work / "jobs2.sqlite", models + [new_dir], 2)

        from cas_plugin.distinguishability import distinguishability
        from cas_plugin.identifiability import identifiability
        from cas_plugin.model import model_from_mapping
        from cas_plugin.theorem_base import TheoremBase

        tb = TheoremBase.open(work / "jobs2.sqlite")
        import yaml

        a, b = (model_from_mapping(yaml.safe_load(tb.model_info(n)["text"]))
                for n in ("paper-A", "paper-B"))
        q_ident = per_call(lambda: tb.identifiability("paper-A"), args.repeat)
        q_pair = per_call(lambda: tb.distinguishability("paper-A", "paper-B"), args.repeat)
        r_ident = per_call(lambda: identifiability(a), 5)
        r_pair = per_call(lambda: distinguishability(a, b), 5)
        assert tb.identifiability("paper-A").verdict == identifiability(a).verdict
        tb.close()

        whole = [cli("library", "query", "paper-A", "paper-B", "--base",
                     work / "jobs2.sqlite")[0] for _ in range(7)]
        bare = []
        for _ in range(7):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-c", "pass"], check=True)
            bare.append(time.perf_counter() - start)

        print()
        line("full build, --jobs 2", t2, "s", "<= 60 s", t2 <= 60)
        line("full build, --jobs 1", t1, "s", "(ref)", True)
        line("speed-up --jobs 2 over --jobs 1", t1 / t2, "x", ">= 1.7x", t1 / t2 >= 1.7)
        line(f"add one model ({s_add['computed']} tests), --jobs 2", t_add, "s", "<= 5 s",
             t_add <= 5)
        line("in-process query: identifiability(paper-A)", q_ident * 1e3, "ms", "<= 1 ms",
             q_ident <= 1e-3)
        line("in-process query: distinguishability(A, B)", q_pair * 1e3, "ms", "<= 1 ms",
             q_pair <= 1e-3)
        line("recompute identifiability(paper-A)", r_ident, "s", "(ref)", True)
        line("recompute distinguishability(A, B)", r_pair, "s", "(ref)", True)
        line("ratio recompute/query, identifiability", r_ident / q_ident, "x", ">= 1000x",
             r_ident / q_ident >= 1000)
        line("ratio recompute/query, distinguishability", r_pair / q_pair, "x", ">= 1000x",
             r_pair / q_pair >= 1000)
        med = statistics.median(whole)
        line("whole process `cas-plugin library query A B`", med, "s", "<= 0.3 s", med <= 0.3)
        line("  bare `python -c pass` (same machine, same run)", statistics.median(bare), "s",
             "(ref)", True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
