"""ocp: what an optimal control problem *is*.

Problem data types, vehicle models, `Trajectory`, `Status`, the result protocol and the error
hierarchy. Depends on numpy and casadi only; never on a solver.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "LanderGuidanceError": "ocp.errors",
    "ProblemDefinitionError": "ocp.errors",
    "SolveFailedError": "ocp.errors",
    "SolverError": "ocp.errors",
    "LinearPlant": "ocp.linear",
    "linearize": "ocp.linear",
    "lq_problem": "ocp.linear",
    "reference_interpolant": "ocp.linear",
    "FixedTime": "ocp.problem",
    "FreeTime": "ocp.problem",
    "MultiPhaseProblem": "ocp.problem",
    "OptimalControlProblem": "ocp.problem",
    "ProblemFunctions": "ocp.problem",
    "QuadraticWeights": "ocp.problem",
    "TargetState": "ocp.problem",
    "TerminalManifold": "ocp.problem",
    "SolveResult": "ocp.result",
    "SolverStats": "ocp.result",
    "Status": "ocp.status",
    "Trajectory": "ocp.trajectory",
    "Deadline": "ocp.limits",
    "TimeLimitReached": "ocp.limits",
    "check_time_limit": "ocp.limits",
    "Accuracy": "ocp.accuracy",
    "GODDARD_FINAL_ALTITUDE": "ocp.classics",
    "bryson_denham_cost": "ocp.classics",
    "bryson_denham_jump": "ocp.classics",
    "bryson_denham_problem": "ocp.classics",
    "goddard_problem": "ocp.classics",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
