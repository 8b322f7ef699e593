"""guidance.convex.scp: successive convexification (SCvx, PTR) of any optimal control problem.

`solve_scvx` / `solve_ptr` solve an `ocp.OptimalControlProblem`, nonconvex ones included, as a
sequence of convex subproblems (FOH or ZOH control, the discrete map linearised by CasADi AD,
trust region and virtual control), each solved by Clarabel through CVXPY;
`SuccessiveConvexification` is built once and re-solved. A free final time is scanned and
searched (`guidance.convex.scp.free_time`). `SCvxOptions` / `PTROptions` are the options,
`ScpResult` the result (with its iterations, `ScpIteration`, and fixed-tf solves,
`FixedTfSolve`).

Every public name (`_EXPORTS`) is also exported by `guidance.convex`.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "SuccessiveConvexification": "guidance.convex.scp.solver",
    "solve_ptr": "guidance.convex.scp.solver",
    "solve_scvx": "guidance.convex.scp.solver",
    "straight_line_guess": "guidance.convex.scp.solver",
    "PTROptions": "guidance.convex.scp.result",
    "FixedTfSolve": "guidance.convex.scp.result",
    "ScpIteration": "guidance.convex.scp.result",
    "ScpResult": "guidance.convex.scp.result",
    "SCvxOptions": "guidance.convex.scp.result",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
