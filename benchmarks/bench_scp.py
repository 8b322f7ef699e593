"""Successive convexification: the cost of an SCP iteration beyond its convex solve.

``scvx-iteration-overhead``: `SuccessiveConvexification` (SCvx, FOH, 100 intervals) for the
seed's nonlinear hover is built once (discretisation Functions, DPP subproblem canonicalised);
each sample solves it from the straight-line guess and reports the summed wall time of its
iterations -- linearisation about the reference (one mapped CasADi call per function), the
new Parameter values, CVXPY's parameter map and Clarabel's in-place data update, the solve,
the unpacking, the nonlinear evaluation of the candidate and the ratio test -- divided by the
summed solve times Clarabel itself reports for the same subproblems (the floor: the same conic
data cannot be solved faster than Clarabel solves it).
"""

from __future__ import annotations

from _harness import Benchmark

from guidance.convex import SCvxOptions, SuccessiveConvexification
from ocp import seed


def _iteration_overhead() -> Benchmark:
    scp = SuccessiveConvexification(
        seed.nonlinear_hover_problem(), options=SCvxOptions(intervals=100)
    )

    def measure() -> dict:
        res = scp.solve()
        wall = float(res.history_array("wall_time").sum())
        clarabel = float(res.history_array("solver_time").sum())
        return {
            "ratio": wall / clarabel,
            "subject_s": wall,
            "baseline_s": clarabel,
            "iterations": res.iterations,
            "status": res.status.name,
        }

    return Benchmark(target="<= 1.3", measure=measure, repeats=3, warmup=1,
                     info={"build_s": scp.build_time})  # fmt: skip


BENCHMARKS = {"scvx-iteration-overhead": _iteration_overhead}
