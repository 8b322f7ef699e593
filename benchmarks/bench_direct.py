"""Direct-transcription benchmarks (ratios measured in one run; see `_harness`).

``direct-resolve-overhead``: a warm re-solve of ``nonlinear-hover`` with Hermite-Simpson at 100
intervals (new initial state, 2 % off, warm-started from the previous solution's primal and
dual values), our wall time divided by IPOPT's own reported time (CasADi ``t_wall_total``,
which includes the NLP function evaluations). Target <= 1.2. Reported beside it: the first
build time, the time of a second build of the same structure (a cache hit, ~0), and the
one-off cost of the first warm start (it creates IPOPT's warm-start instance).
"""

from __future__ import annotations

import time

from _harness import Benchmark

from guidance.direct import DirectTranscription, HermiteSimpson, clear_cache
from lander import catalogue


def _resolve_overhead() -> Benchmark:
    clear_cache()
    method = HermiteSimpson(intervals=100)
    t0 = time.perf_counter()
    tr = DirectTranscription(catalogue.get("nonlinear-hover"), method)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    DirectTranscription(catalogue.get("nonlinear-hover"), method)  # a fresh, identical problem
    rebuild = time.perf_counter() - t0
    base = tr.solve()
    x0 = tr.problem.initial_state
    t0 = time.perf_counter()
    tr.solve(guess=base)  # the first warm start creates IPOPT's warm-start instance
    first_warm = time.perf_counter() - t0
    state = {"k": 0}

    def measure() -> dict:
        state["k"] += 1
        scale = 1.02 if state["k"] % 2 else 0.98
        res = tr.solve(initial_state=x0 * scale, guess=base)
        assert res.success, res.message
        return {
            "ratio": res.stats.wall_time / res.stats.solver_time,
            "subject_s": res.stats.wall_time,
            "baseline_s": res.stats.solver_time,
            "iterations": res.stats.iterations,
        }

    return Benchmark(
        target="<= 1.2",
        measure=measure,
        repeats=15,
        warmup=2,
        info={"build_s": build, "rebuild_s": rebuild, "first_warm_solve_s": first_warm},
    )


BENCHMARKS = {"direct-resolve-overhead": _resolve_overhead}
