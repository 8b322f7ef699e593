"""guidance.convex.lcvx: lossless convexification of powered descent (A&P 2007, Blackmore 2010).

A `ocp.landing.PoweredDescentProblem` becomes a family of SOCPs in scaled log-mass variables
(exact ZOH/FOH discretisation symbolic in tf, DPP Parameters), solved by Clarabel through CVXPY
with a final-time search on the envelope derivative ``dJ~/dtf``. `solve_lcvx` handles the common
case; `ConvexLandingGuidance` is built once and re-solved with a new initial state, target or tf.
`LcvxResult` is what a solve returns (its SOCPs in `SocpSolve`, its tf search in `TfSearch`);
`resimulate` integrates the plan's held acceleration through the nonlinear point-mass dynamics.

Every public name (`_EXPORTS`) is also exported by `guidance.convex`.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "HOLDS": "guidance.convex.lcvx._socp",
    "P4_ERROR_MARGIN": "guidance.convex.lcvx.solver",
    "ConvexLandingGuidance": "guidance.convex.lcvx.solver",
    "solve_lcvx": "guidance.convex.lcvx.solver",
    "HELD_QUANTITIES": "guidance.convex.lcvx.resimulation",
    "Resimulation": "guidance.convex.lcvx.resimulation",
    "resimulate": "guidance.convex.lcvx.resimulation",
    "LcvxResult": "guidance.convex.lcvx.result",
    "SocpSolve": "guidance.convex.lcvx.result",
    "TfEvaluation": "guidance.convex.lcvx.result",
    "TfSearch": "guidance.convex.lcvx.result",
    "constraint_violation": "guidance.convex.lcvx.result",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
