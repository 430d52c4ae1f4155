"""Cross-check benchmark: ``cas-plugin crosscheck --all`` on a fixed sample of its targets.

Run: ``python bench/crosscheck.py --every 15 --jobs 2 --out /tmp/cc.json``.  The targets are
those of ``--all`` (every model, then every pair and given condition, in that order); every
``--every``-th of them is checked (``--every 1``: all of them), with the default path length
and start count, so the time of the whole run is about ``every`` times the sample's.  The
JSON written to ``--out`` is the report without its timings (``seconds``), so that two runs
(old and new code, ``--jobs 1`` and ``--jobs 2``) compare byte for byte; ``--compare OLD.json``
compares what the checks conclude (verdicts per level and direction, convergence counts, the
findings without their numbers), which is what must stay the same when the floating-point
arithmetic of a fit changes in its last bits.

Issue: ``--all --jobs 2`` within 5 minutes on a 2-core machine, with the same findings.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))  # after $PYTHONPATH: another checkout can be measured


def _untimed(value):
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [_untimed(v) for v in value]
    return value


def _conclusions(report: dict) -> dict:
    """What each check concludes, keyed by its subject: no distances, residuals or values."""
    out = {}
    for c in report["identifiability"]:
        n = c["numeric"] or {}
        out[c["model"]] = {"agrees": c["agrees"], "verdict": n.get("verdict"),
                           "coefficient_verdict": n.get("coefficient_verdict"),
                           "found_true": n.get("found_true"),
                           "findings": sorted((f["aspect"], f["kind"], f["numeric"])
                                              for f in c["findings"])}
    for c in report["distinguishability"]:
        n = c["numeric"] or {}
        out[f"{c['model_a']} vs {c['model_b']} {c['given']}"] = {
            "agrees": c["agrees"], "verdict": n.get("verdict"),
            "coefficient_verdict": n.get("coefficient_verdict"),
            "directions": {k: (d["verdict"], d["coefficient_fit"],
                               (d["relation"] or {}).get("kind"))
                           for k, d in (n.get("directions") or {}).items()},
            "findings": sorted((f["aspect"], f["kind"], f["numeric"]) for f in c["findings"])}
    return out


def compare(old: dict, new: dict) -> list[str]:
    """The subjects whose conclusions differ between two untimed reports, with both sides."""
    a, b = _conclusions(old), _conclusions(new)
    lines = [f"only in one run: {k}" for k in sorted(set(a) ^ set(b))]
    lines += [f"{k}:\n  old {a[k]}\n  new {b[k]}" for k in sorted(set(a) & set(b)) if a[k] != b[k]]
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=int, default=15, help="check every N-th target")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--out", default=None, help="write the untimed report JSON here")
    parser.add_argument("--compare", default=None,
                        help="an earlier --out file: print the checks whose conclusions differ")
    args = parser.parse_args(argv)

    from cas_plugin.numeric.crosscheck import crosscheck
    from cas_plugin.numeric.targets import library_targets

    models, pairs = library_targets(all_models=True)
    targets = [("m", m) for m in models] + [("p", p) for p in pairs]
    sample = targets[::args.every]
    chosen_models = [t for k, t in sample if k == "m"]
    chosen_pairs = [t for k, t in sample if k == "p"]
    kwargs = {"jobs": args.jobs} if args.jobs != 1 else {}  # old code has no jobs keyword
    start, cpu0 = time.perf_counter(), os.times()
    report = crosscheck(chosen_models, chosen_pairs, **kwargs)
    elapsed, cpu1 = time.perf_counter() - start, os.times()
    # CPU time of this process and of its (joined) workers: the machine may be shared
    cpu = sum(b - a for a, b in zip(cpu0[:4], cpu1[:4]))
    if args.out:
        Path(args.out).write_text(json.dumps(_untimed(report.to_dict()), indent=1,
                                             sort_keys=True) + "\n")
    print(f"{len(chosen_models)} models + {len(chosen_pairs)} pairs of {len(targets)} targets "
          f"(every {args.every}), jobs {args.jobs}: {elapsed:.1f} s wall, {cpu:.1f} s CPU; "
          f"{report.disagreements} "
          f"disagreement(s), {report.unverified} unverified, {report.stale} stale, "
          f"{len(report.findings)} finding(s); whole run ~"
          f"{elapsed * len(targets) / len(sample) / 60:.1f} min wall")
    if args.compare:
        differ = compare(json.loads(Path(args.compare).read_text()),
                         json.loads(json.dumps(_untimed(report.to_dict()))))
        print("\n".join(differ) if differ else
              f"same conclusions as {args.compare} on all {len(sample)} checks")
        return 1 if differ else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
