"""The benchmark harness: a subject and its baseline timed in one process, alternating.

A benchmark module ``benchmarks/bench_*.py`` defines ``BENCHMARKS = {name: setup}``, where
``setup()`` returns a `Benchmark`. The harness warms both callables up, then times them
alternately ``repeats`` times and reports the median ratio subject / baseline with both
medians. Some benchmarks report a ratio that is not a timing (a count of solves, a wall time
over a solver's self-reported time): they return it from ``measure`` instead.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class Benchmark:
    """One benchmark.

    Either ``subject`` and ``baseline`` (callables timed alternately), or ``measure`` (a
    callable returning a dict with at least ``ratio``, called ``repeats`` times; the median
    of each numeric entry is reported).
    ``target`` says what the ratio should be, e.g. ``"<= 1.2"``.
    """

    target: str
    subject: Callable[[], object] | None = None
    baseline: Callable[[], object] | None = None
    measure: Callable[[], dict] | None = None
    info: dict = field(default_factory=dict)
    repeats: int = 5
    warmup: int = 1


def _check(target: str, ratio: float) -> bool:
    op, value = target.split()
    value = float(value)
    return {"<=": ratio <= value, ">=": ratio >= value, "<": ratio < value, ">": ratio > value}[op]


def run_benchmark(bench: Benchmark) -> dict:
    if bench.measure is not None:
        for _ in range(bench.warmup):
            bench.measure()
        samples = [bench.measure() for _ in range(bench.repeats)]
        out = {
            k: statistics.median(s[k] for s in samples)
            for k in samples[0]
            if isinstance(samples[0][k], (int, float))
        }
        out.update({k: v for k, v in samples[0].items() if not isinstance(v, (int, float))})
        if len(samples) > 1:  # the spread behind each median
            out["samples"] = [
                {k: v for k, v in s.items() if isinstance(v, (int, float))} for s in samples
            ]
    else:
        for _ in range(bench.warmup):
            bench.subject()
            bench.baseline()
        ts, tb = [], []
        for _ in range(bench.repeats):
            t0 = time.perf_counter()
            bench.subject()
            ts.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            bench.baseline()
            tb.append(time.perf_counter() - t0)
        subject_s, baseline_s = statistics.median(ts), statistics.median(tb)
        out = {"ratio": subject_s / baseline_s, "subject_s": subject_s, "baseline_s": baseline_s}
    out["target"] = bench.target
    out["met"] = _check(bench.target, out["ratio"])
    out["repeats"] = bench.repeats
    out.update(bench.info)
    return out
