"""Benchmark of task analysis (issue 5): a 20-state task from a warm theorem base.

    python bench/task.py [--repeat N] [--budget SECONDS]

Writes a 20-state planar task (every planar one-contact catalogue and paper model
as a state, then more states of the same models on other features) to a
temporary folder, analyses it once cold into a temporary user base (the shipped
base, when present, is read first) and then ``--repeat`` times warm.  Prints, all
measured in this run: the cold time and engine calls, the warm in-process analysis
time (target <= 1 s) with its engine calls (must be 0), the same with the task
file's loading included, and the warm whole-process ``cas-plugin task analyse``
time next to ``python -c "import sympy"`` on the same machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

TARGET = 1.0


def bench_task(registry) -> dict:
    """20 states: every planar one-contact model, then the same models on other features.

    Only one-contact states: the engine's pairs of states with different numbers of
    contacts take minutes (see the report), and this benchmark measures look-ups.
    """
    singles = [n for n in registry.names()
               if registry.dimension(n) == 2 and len(registry.load(n).equations) == 1]
    states = [{"name": f"s{i + 1:02d}-{n}", "contacts": [{"model": n}]}
              for i, n in enumerate(singles)]
    k = 0
    while len(states) < 20:  # the same model on another feature pair: identical models
        n = singles[k % len(singles)]
        states.append({"name": f"s{len(states) + 1:02d}-{n}-again",
                       "contacts": [{"model": n, "features": {"copy": str(k)}}]})
        k += 1
    names = [s["name"] for s in states]
    return {"name": "bench-20-states", "dimension": 2, "states": states,
            "transitions": [[a, b] for a, b in zip(names, names[1:])]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--budget", type=float, default=60.0,
                    help="seconds per verdict in the cold run (default 60)")
    args = ap.parse_args()

    from cas_plugin.task import VerdictSource, analyse_task, load_task, open_base
    from cas_plugin.task.spec import ModelRegistry

    with tempfile.TemporaryDirectory() as tmp:
        task_path = Path(tmp) / "bench-20-states.yaml"
        task_path.write_text(yaml.safe_dump(bench_task(ModelRegistry()), sort_keys=False))
        base = Path(tmp) / "user.sqlite"
        task = load_task(task_path)
        assert len(task.states) == 20, len(task.states)

        start = time.perf_counter()
        cold = analyse_task(task, source=VerdictSource(open_base(base), budget=args.budget))
        cold_s = time.perf_counter() - start
        print(f"task: {len(cold.states)} states, {len(cold.pairs)} pairs, "
              f"feasibility {cold.feasibility.value}")
        print(f"cold: {cold_s:.1f} s, {cold.engine_calls} engine call(s), "
              f"{cold.lookups} verdict look-ups")

        warm, loaded, calls = [], [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            fresh = load_task(task_path)
            t1 = time.perf_counter()
            r = analyse_task(fresh, source=VerdictSource(open_base(base), budget=args.budget))
            t2 = time.perf_counter()
            warm.append(t2 - t1)
            loaded.append(t2 - t0)
            calls.append(r.engine_calls)
        w, lw = statistics.median(warm), statistics.median(loaded)
        print(f"warm analysis (median of {args.repeat}): {w:.3f} s, target <= {TARGET} s: "
              f"{'OK' if w <= TARGET else 'MISSED'} (ratio to target {w / TARGET:.2f}); "
              f"engine calls {max(calls)}")
        print(f"warm, task file loading included: {lw:.3f} s")

        env = dict(os.environ, PYTHONPATH=str(ROOT), CAS_PLUGIN_USER_BASE=str(base))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import sympy"], check=True, env=env)
        t1 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "cas_plugin.cli", "task", "analyse",
                               str(task_path), "--json", "--budget", str(args.budget)],
                              capture_output=True, text=True, env=env, cwd=ROOT)
        t2 = time.perf_counter()
        if proc.returncode:
            print(proc.stderr, file=sys.stderr)
            return 1
        print(f"warm whole process `cas-plugin task analyse --json`: {t2 - t1:.2f} s "
              f"(python -c 'import sympy' alone: {t1 - t0:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
