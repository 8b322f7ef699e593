"""Convex landing guidance: DPP re-solve overhead and the number of SOCPs of the tf search.

``convex-resolve-overhead``: `ConvexLandingGuidance` for ``mars-min-fuel`` at 100 intervals is
built once; each sample re-solves it at the optimal tf with a new initial state (DPP: new
Parameter values, no re-canonicalisation; Clarabel's data updated in place) and divides the
wall time of the whole ``solve`` call by the honest floor: a *fresh* Clarabel solver built
from the same conic data (CVXPY's own ``get_problem_data`` at the same parameter values, taken
outside the timing) and solved, timed in the same sample. (Dividing by the solve time CVXPY
reports inside the re-solve flattered: it exceeds a fresh solve of the same data, 66 vs
47 ms at N = 100.) ``scratch_ratio`` is the wall time of `solve_lcvx` on a new problem over
the same floor.

``convex-build-growth``: the whole build (`ConvexLandingGuidance` with its CasADi
discretization and tf-derivative, then the DPP canonicalisation of the fuel SOCP, the first
``get_problem_data``) at N = 800 intervals divided by the same at N = 100, after one warm-up
pair (imports and first-call caches out of the timing). Linear growth gives at most 8 (less
where a fixed cost remains); target at most 10. Before issue 12's second session it was
N^1.9: CVXPY's SOC row formatting on the parametrised tensor (``_clarabel``) and an SX graph
of the whole Lagrangian for the tf-derivative.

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
        solve_lcvx(replace(problem, initial_position=r0, initial_velocity=v0), tf=tf)
        wall = time.perf_counter() - t0
        guidance.solve(tf, initial_position=r0, initial_velocity=v0)  # the same conic data
        scratch.append(wall / _fresh_clarabel(guidance._socp("fuel"), guidance.options)[0])

    def measure() -> dict:
        r0, v0 = new_state()
        t0 = time.perf_counter()
        res = guidance.solve(tf, initial_position=r0, initial_velocity=v0)
        wall = time.perf_counter() - t0
        floor, fresh = _fresh_clarabel(guidance._socp("fuel"), guidance.options)
        value = guidance._socp("fuel").problem.value
        if abs(fresh - value) > 1e-6 * max(1.0, abs(value)):
            raise RuntimeError(f"the floor solved other data: {fresh} vs the re-solve's")
        return {
            "ratio": wall / floor,
            "subject_s": wall,
            "baseline_s": floor,
            "status": res.status.name,
        }

    info = {"tf": tf, "scratch_ratio": float(np.median(scratch))}
    return Benchmark(target="<= 1.15", measure=measure, repeats=9, warmup=2, info=info)


def _fresh_clarabel(socp, options) -> tuple[float, float]:
    """Wall time [s] of a fresh Clarabel solve of ``socp``'s conic data, and its objective."""
    import clarabel
    import scipy.sparse as sp
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import dims_to_solver_cones

    from guidance.convex.lcvx._clarabel_format import SOLVER

    data, _, _ = socp.problem.get_problem_data(SOLVER)  # the re-solve's own cached chain
    q, A, b = data["c"], data["A"], data["b"]
    P = sp.triu(data["P"]).tocsc() if "P" in data else sp.csc_matrix((q.size, q.size))
    cones = dims_to_solver_cones(data["dims"])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for key, value in options.as_kwargs().items():
        setattr(settings, key, value)
    t0 = time.perf_counter()
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    wall = time.perf_counter() - t0
    return wall, float(sol.obj_val) + float(data.get("offset", 0.0))


def _tf_search_solves() -> Benchmark:
    guidance = ConvexLandingGuidance(mars_min_fuel(100)).prepare("elastic")

    def measure() -> dict:
        search = guidance.search_tf(tol=0.01)
        return {"ratio": float(search.solves), "tf": search.tf, "last_step_s": search.step}

    # issue 12's target; 9 before its second session (the default first tf, 40 % into the
    # bracket, and a fixed 10 % second step both landed outside the landing window); the
    # Newton step on the elastic penalty now lands inside from the first one
    return Benchmark(target="<= 8", measure=measure, repeats=3)


def _build_growth() -> Benchmark:
    def build(n: int) -> float:
        t0 = time.perf_counter()
        ConvexLandingGuidance(mars_min_fuel(n)).prepare("fuel")
        return time.perf_counter() - t0

    def measure() -> dict:
        small, large = build(100), build(800)
        return {"ratio": large / small, "subject_s": large, "baseline_s": small}

    return Benchmark(target="<= 10", measure=measure, repeats=3, warmup=1)


BENCHMARKS = {
    "convex-build-growth": _build_growth,
    "convex-resolve-overhead": _resolve_overhead,
    "convex-tf-search-solves": _tf_search_solves,
}
