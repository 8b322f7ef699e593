"""Run the benchmarks: ``python benchmarks/run.py [NAME ...] [--json] [--repeats N]``.

Each benchmark times its subject and its baseline in this one process (alternating, after a
warm-up) and prints the median ratio subject / baseline beside both medians and the target.
Exit code 0 when every selected benchmark meets its target, 1 otherwise, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from _harness import run_benchmark  # noqa: E402


def discover() -> dict:
    found = {}
    for info in sorted(pkgutil.iter_modules([str(HERE)]), key=lambda i: i.name):
        if info.name.startswith("bench_"):
            found.update(importlib.import_module(info.name).BENCHMARKS)
    return found


def main(argv=None) -> int:
    registry = discover()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"any of: {', '.join(registry)}")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=None, help="timed runs per benchmark")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in registry]
    if unknown:
        parser.error(f"unknown benchmark(s): {', '.join(unknown)}")
    results = {}
    for name in args.names or list(registry):
        bench = registry[name]()
        if args.repeats:
            bench.repeats = args.repeats
        if not args.json:
            print(f"running {name} ...", file=sys.stderr, flush=True)
        results[name] = run_benchmark(bench)
    if args.json:
        print(json.dumps(results, indent=2, default=float))
    else:
        print(f"{'benchmark':32s} {'ratio':>9s} {'target':>8s}  met  subject_s  baseline_s")
        for name, r in results.items():
            met = "yes" if r["met"] else "NO "
            subject, baseline = r.get("subject_s", float("nan")), r.get("baseline_s", float("nan"))
            print(
                f"{name:32s} {r['ratio']:9.3f} {r['target']:>8s}  {met}"
                f"  {subject:9.4f}  {baseline:10.4f}"
            )
    return 0 if all(r["met"] for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
