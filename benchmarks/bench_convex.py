"""Convex landing guidance: DPP re-solve overhead and the number of SOCPs of the tf search.

``convex-resolve-overhead``: `ConvexLandingGuidance` for ``mars-min-fuel`` at 100 intervals is
built once; each sample re-solves it at the optimal tf with a new initial state (DPP: new
Parameter values, no re-canonicalisation; Clarabel's data updated in place) and reports the wall
time of the whole ``solve`` call divided by Clarabel's own solve time. ``scratch_ratio`` is the
same ratio for building everything from scratch (`solve_lcvx` on a new problem).

``convex-tf-search-solves``: the number of SOCPs the tf search solves to locate the optimal tf
to 0.01 s (secant iteration on the envelope-theorem derivative from the duals).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from _harness import Benchmark

from guidance.convex import ConvexLandingGuidance, solve_lcvx
from ocp.seed.mars import mars_min_fuel


def _resolve_overhead() -> Benchmark:
    problem = mars_min_fuel(100)
    guidance = ConvexLandingGuidance(problem).prepare("fuel", "elastic")
    tf = guidance.solve().final_time
    rng = np.random.default_rng(5)
    r_nom, v_nom = problem.initial_position, problem.initial_velocity

    def new_state():
        return r_nom + rng.uniform(-30, 30, 3), v_nom + rng.uniform(-2, 2, 3)

    # From scratch, for context (measured before, not interleaved: a fresh build between two
    # re-solves evicts the cached solver's working set and would inflate the subject).
    scratch = []
    for _ in range(3):
        r0, v0 = new_state()
        t0 = time.perf_counter()
        fresh = solve_lcvx(replace(problem, initial_position=r0, initial_velocity=v0), tf=tf)
        scratch.append((time.perf_counter() - t0) / fresh.stats.solver_time)

    def measure() -> dict:
        r0, v0 = new_state()
        t0 = time.perf_counter()
        res = guidance.solve(tf, initial_position=r0, initial_velocity=v0)
        wall = time.perf_counter() - t0
        return {
            "ratio": wall / res.stats.solver_time,
            "subject_s": wall,
            "baseline_s": res.stats.solver_time,
            "status": res.status.name,
        }

    info = {
        "tf": tf,
        "scratch_ratio": float(np.median(scratch)),
        "note": "Clarabel's solve_time measured ~2 ms above the wall time of its solve() call "
        "(it appears to include the in-place data update)",
    }
    return Benchmark(target="<= 1.1", measure=measure, repeats=9, warmup=2, info=info)


def _tf_search_solves() -> Benchmark:
    guidance = ConvexLandingGuidance(mars_min_fuel(100)).prepare("elastic")

    def measure() -> dict:
        search = guidance.search_tf(tol=0.01)
        return {"ratio": float(search.solves), "tf": search.tf, "last_step_s": search.step}

    return Benchmark(target="<= 12", measure=measure, repeats=3)


BENCHMARKS = {
    "convex-resolve-overhead": _resolve_overhead,
    "convex-tf-search-solves": _tf_search_solves,
}
