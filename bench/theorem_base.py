"""Benchmark of the theorem base (issue 4), every number measured in this one run.

    python bench/theorem_base.py [--models DIR ...] [--repeat N]
    python bench/theorem_base.py --modalities [--jobs N]

Prints: full build time with ``--jobs 2`` (target <= 60 s), the speed-up of
``--jobs 2`` over ``--jobs 1`` (target >= 1.7x), the time to add one new model
to a built base (target <= 5 s), the in-process query time (target <= 1 ms)
and its ratio to recomputing the same verdict (target >= 1000x), and the
whole-process ``cas-plugin library query`` time (target <= 0.3 s) next to a bare
``python -c pass`` on the same machine.  Builds run on copies in a temporary
directory; the shipped base is not touched.

``--modalities`` measures instead what force-torque sensing adds (issue 16, target
<= 2x): the full build of the library's models, and the same build without the
wrench models (those measuring a wrench: ``f_x`` among their sensors), side by side, wall clock and the
summed engine seconds of the stored tests (inconclusive tests count their budget).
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


def timed_build(base, models, jobs, budget=None) -> tuple[float, dict]:
    extra = [] if budget is None else ["--budget", budget]
    elapsed, proc = cli("library", "build", "--base", base, "--models", *models, "--jobs", jobs,
                        "--no-progress", "--json", *extra)
    return elapsed, json.loads(proc.stdout)


def stored_split(base) -> dict:
    """Engine seconds of a base's stored tests by origin (library build, or task analysis:
    ``ensure``) and by whether a wrench model takes part: ``{(origin, wrench): (secs, n,
    inconclusive)}``; an inconclusive test counts its budget."""
    import sqlite3

    conn = sqlite3.connect(f"{Path(base).as_uri()}?mode=ro", uri=True)
    try:
        models = {name: (origin, "f_x" in json.loads(sensors)) for name, origin, sensors in
                  conn.execute("SELECT name, origin, sensors FROM models")}
        rows = [((r[0],), r[1:]) for r in conn.execute(
            "SELECT model, status, seconds, budget FROM identifiability")]
        rows += [((r[0], r[1]), r[2:]) for r in conn.execute(
            "SELECT model_a, model_b, status, seconds, budget FROM distinguishability")]
    finally:
        conn.close()
    out: dict = {}
    for names, (status, seconds, budget) in rows:
        key = ("task" if any(models[n][0] == "ensure" for n in names) else "library",
               any(models[n][1] for n in names))
        stuck = status == "inconclusive"
        secs, n, k = out.get(key, (0.0, 0, 0))
        out[key] = (secs + (max(seconds or 0.0, budget or 0.0) if stuck else (seconds or 0.0)),
                    n + 1, k + stuck)
    return out


def engine_seconds(base) -> tuple[float, int, int]:
    """Summed engine seconds of a base's stored tests, their count and the inconclusive ones."""
    parts = stored_split(base).values()
    return tuple(sum(v[i] for v in parts) for i in range(3))


def modalities(jobs: int, budget) -> int:
    """Full build vs the build without wrench models, side by side in this run."""
    import yaml

    from cas_plugin.base.records import default_model_paths

    work = Path(tempfile.mkdtemp(prefix="cas-bench-ft-"))
    try:
        full, pose = [], []
        for i, src in enumerate(default_model_paths()):
            shutil.copytree(src, work / f"full{i}")
            full.append(work / f"full{i}")
            (work / f"pose{i}").mkdir()
            pose.append(work / f"pose{i}")
            for f in sorted(Path(src).glob("*.yaml")):
                data = yaml.safe_load(f.read_text())
                # pose models carry their lines of action too; a wrench model measures one
                if not (isinstance(data, dict) and "f_x" in (data.get("sensors") or ())):
                    shutil.copy(f, work / f"pose{i}" / f.name)
        load0 = os.getloadavg()[0]
        t_pose, s_pose = timed_build(work / "pose.sqlite", pose, jobs, budget)
        t_full, s_full = timed_build(work / "full.sqlite", full, jobs, budget)
        e_pose, e_full = engine_seconds(work / "pose.sqlite"), engine_seconds(work / "full.sqlite")
        print(f"cpu count {os.cpu_count()}; load average (1 min) {load0:.2f} before, "
              f"{os.getloadavg()[0]:.2f} after; --jobs {jobs}, budget {s_full['budget']:g} s")
        for label, s, (secs, n, stuck) in (("pose only", s_pose, e_pose),
                                             ("pose + wrench", s_full, e_full)):
            print(f"{label}: {s['models']} models, {n} tests stored ({stuck} inconclusive), "
                  f"{secs:.0f} engine seconds")
        print()
        line("build without wrench models", t_pose, "s", "(ref)", True)
        line("full build (with wrench models)", t_full, "s", "(ref)", True)
        line("ratio full/pose-only, wall clock", t_full / t_pose, "x", "<= 2x",
             t_full / t_pose <= 2)
        line("ratio full/pose-only, engine seconds", e_full[0] / e_pose[0], "x", "<= 2x",
             e_full[0] / e_pose[0] <= 2)
        # the tasks' pairs are computed by `task analyse` one at a time (hours of wall clock
        # for both modalities): their share is read from the shipped base's stored seconds
        from cas_plugin.base.store import shipped_base_path

        split = stored_split(shipped_base_path())
        print()
        for (origin, wrench), (secs, n, _) in sorted(split.items()):
            print(f"shipped base, {origin} rows {'with' if wrench else 'without'} a wrench "
                  f"model: {n} tests, {secs:.0f} engine seconds")
        pose_secs = sum(v[0] for k, v in split.items() if not k[1])
        all_secs = sum(v[0] for v in split.values())
        line("shipped base (library and tasks): all/pose-only engine seconds",
             all_secs / pose_secs, "x", "<= 2x", all_secs / pose_secs <= 2)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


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
    print(f"{label:<64} {value:>10.4g} {unit:<3} target {target:<10} "
          f"{'PASS' if ok else 'MISS'}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=None,
                        help="model directories (default: the library's)")
    parser.add_argument("--repeat", type=int, default=2000, help="query repetitions")
    parser.add_argument("--budget", type=float, default=None,
                        help="per-test budget of the builds (default: the build's, 30 s)")
    parser.add_argument("--modalities", action="store_true",
                        help="measure the build with and without the wrench models instead")
    parser.add_argument("--jobs", type=int, default=2, help="workers of --modalities builds")
    args = parser.parse_args(argv)
    if args.modalities:
        return modalities(args.jobs, args.budget)

    from cas_plugin.base.records import default_model_paths

    sources = [Path(p) for p in args.models] if args.models else default_model_paths()
    work = Path(tempfile.mkdtemp(prefix="cas-bench-"))
    try:
        models = []
        for i, src in enumerate(sources):
            dst = work / f"models{i}"
            shutil.copytree(src, dst)
            models.append(dst)

        load0 = os.getloadavg()[0]
        t2, s2 = timed_build(work / "jobs2.sqlite", models, 2, args.budget)
        t1, s1 = timed_build(work / "jobs1.sqlite", models, 1, args.budget)
        print(f"catalogue: {s2['models']} models, {s2['conditions']} given conditions, "
              f"{s2['computed']} tests computed, {s2['skipped_pairs']} pairs on different "
              f"sensor sets skipped; budget {s2['budget']:g} s per test; errors "
              f"{s2['errors']}, inconclusive (budget) {s2['inconclusive']} with --jobs 2, "
              f"{s1['inconclusive']} with --jobs 1")
        print(f"cpu count {os.cpu_count()}; load average (1 min) {load0:.2f} before the builds, "
              f"{os.getloadavg()[0]:.2f} after them (other processes share the machine)")

        new_dir = work / "new"
        new_dir.mkdir()
        (new_dir / "new.yaml").write_text(NEW_MODEL)
        t_add, s_add = timed_build(work / "jobs2.sqlite", models + [new_dir], 2, args.budget)

        from cas_plugin.base.queries import TheoremBase
        from cas_plugin.engine.distinguishability import distinguishability
        from cas_plugin.engine.identifiability import identifiability
        from cas_plugin.model.contact_model import model_from_mapping

        tb = TheoremBase.open(work / "jobs2.sqlite")
        import yaml

        a, b = (model_from_mapping(yaml.safe_load(tb.model_info(n)["text"]))
                for n in ("paper-A", "paper-B"))
        queries = {
            "verdict(paper-A)": lambda: tb.verdict("paper-A"),
            "verdict(paper-A, paper-B)": lambda: tb.verdict("paper-A", "paper-B"),
            "identifiability(paper-A) (full result)": lambda: tb.identifiability("paper-A"),
            "distinguishability(paper-A, paper-B) (full result)":
                lambda: tb.distinguishability("paper-A", "paper-B"),
        }
        q = {label: per_call(fn, args.repeat) for label, fn in queries.items()}
        r_ident = per_call(lambda: identifiability(a), 5)
        r_pair = per_call(lambda: distinguishability(a, b), 5)
        assert tb.verdict("paper-A") == identifiability(a).verdict.value
        entries = [tb.entry(n) for n in tb.names()]
        entries += [tb.entry(x, y) for i, x in enumerate(tb.names()) for y in tb.names()[i + 1:]]
        stored = [e.seconds for e in entries if e is not None and e.status == "ok"]
        mean_test = statistics.mean(stored)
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
        for label, seconds in q.items():
            line(f"in-process query: {label}", seconds * 1e3, "ms", "<= 1 ms", seconds <= 1e-3)
        line("recompute identifiability(paper-A)", r_ident, "s", "(ref)", True)
        line("recompute distinguishability(paper-A, paper-B)", r_pair, "s", "(ref)", True)
        line(f"mean engine time of the {len(stored)} stored tests", mean_test, "s", "(ref)", True)
        for label, recompute, query in (
                ("identifiability(paper-A), verdict", r_ident, q["verdict(paper-A)"]),
                ("identifiability(paper-A), full result", r_ident,
                 q["identifiability(paper-A) (full result)"]),
                ("distinguishability(A, B), verdict", r_pair, q["verdict(paper-A, paper-B)"]),
                ("distinguishability(A, B), full result", r_pair,
                 q["distinguishability(paper-A, paper-B) (full result)"]),
                ("mean stored test, pair verdict", mean_test, q["verdict(paper-A, paper-B)"]),
                ("mean stored test, full pair result", mean_test,
                 q["distinguishability(paper-A, paper-B) (full result)"])):
            # the target is for the verdict ("the same verdict"); a full result also decodes
            # its evidence (JSON -> frozen dataclasses), shown for reference
            judged = label.endswith("verdict")
            line(f"ratio recompute/query: {label}", recompute / query, "x",
                 ">= 1000x" if judged else "(ref)", recompute / query >= 1000 or not judged)
        med = statistics.median(whole)
        line("whole process `cas-plugin library query A B`", med, "s", "<= 0.3 s", med <= 0.3)
        line("  bare `python -c pass` (same machine, same run)", statistics.median(bare), "s",
             "(ref)", True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
