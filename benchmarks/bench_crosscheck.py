"""Crosscheck benchmarks.

``crosscheck-overhead``: in the default ``lander crosscheck`` run, the time spent recovering
costates, certifying and comparing divided by the time spent solving (direct and indirect,
builds included). Target: at most 0.2. The whole run's wall time is reported beside it.
"""

from __future__ import annotations

import time

from _harness import Benchmark

from crosscheck.cli.crosscheck_command import _problems
from crosscheck.runner import crosscheck_problem


def _measure() -> dict:
    start = time.perf_counter()
    reports = [crosscheck_problem(name) for name in _problems()]
    wall = time.perf_counter() - start
    solve = sum(r.solve_time for r in reports)
    check = sum(r.check_time for r in reports)
    return {"ratio": check / solve, "solve_s": solve, "check_s": check, "wall_s": wall,
            "all_passed": all(r.passed for r in reports)}  # fmt: skip


def _setup() -> Benchmark:
    return Benchmark(target="<= 0.2", measure=_measure, repeats=3, warmup=1)


BENCHMARKS = {"crosscheck-overhead": _setup}
