"""guidance.convex: lossless-convexification SOCPs for powered descent (CVXPY + Clarabel).

`solve_lcvx` handles the common case; `ConvexLandingGuidance` is built once and re-solved with a
new initial state, target or tf (DPP). `resimulate` integrates the held acceleration through the
nonlinear point-mass dynamics. `ClosedLoopLanding` re-plans from a navigated state while a
dispersed `TruthPlant` flies (`Dispersion`: initial state, mass, thrust, pointing, Isp,
disturbance, navigation noise); its last seconds fly open loop or with the E-guidance terminal
law of `guidance.convex.terminal` (time to go the plan's or D'Souza's, re-estimated), and a
flight whose guidance ends above the ground flies the constant-rate terminal descent of
`guidance.convex.touchdown` to contact. `solve_scvx` / `solve_ptr` (successive
convexification) solve any `ocp.OptimalControlProblem`, nonconvex ones included, as a
sequence of convex programs.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "HOLDS": "guidance.convex._socp",
    "ClarabelOptions": "guidance.convex._clarabel_options",
    "P4_ERROR_MARGIN": "guidance.convex.lcvx",
    "ConvexLandingGuidance": "guidance.convex.lcvx",
    "solve_lcvx": "guidance.convex.lcvx",
    "TF_POLICIES": "guidance.convex.closed_loop",
    "ClosedLoopLanding": "guidance.convex.closed_loop",
    "ClosedLoopOptions": "guidance.convex.closed_loop",
    "ClosedLoopResult": "guidance.convex.closed_loop",
    "ClosedLoopStatus": "guidance.convex.closed_loop",
    "PlanRecord": "guidance.convex.closed_loop",
    "planning_problem": "guidance.convex.closed_loop",
    "simulate_closed_loop": "guidance.convex.closed_loop",
    "Dispersion": "guidance.convex.plant",
    "TruthPlant": "guidance.convex.plant",
    "Navigation": "guidance.convex.plant",
    "TERMINAL_LAWS": "guidance.convex.terminal",
    "TerminalContext": "guidance.convex.terminal",
    "e_guidance": "guidance.convex.terminal",
    "fly_terminal": "guidance.convex.terminal",
    "plan_state": "guidance.convex.terminal",
    "project_thrust": "guidance.convex.terminal",
    "velocity_nulling": "guidance.convex.terminal",
    "TGO_POLICIES": "guidance.convex.terminal",
    "fly_reestimated": "guidance.convex.terminal",
    "optimal_tgo": "guidance.convex.terminal",
    "tgo_weight": "guidance.convex.terminal",
    "DESCENT_MODES": "guidance.convex.touchdown",
    "DescentContext": "guidance.convex.touchdown",
    "descent_acceleration": "guidance.convex.touchdown",
    "fly_descent": "guidance.convex.touchdown",
    "HELD_QUANTITIES": "guidance.convex.resimulation",
    "Resimulation": "guidance.convex.resimulation",
    "resimulate": "guidance.convex.resimulation",
    "LcvxResult": "guidance.convex.results",
    "SocpSolve": "guidance.convex.results",
    "TfEvaluation": "guidance.convex.results",
    "TfSearch": "guidance.convex.results",
    "constraint_violation": "guidance.convex.results",
    "SuccessiveConvexification": "guidance.convex.scp",
    "solve_ptr": "guidance.convex.scp",
    "solve_scvx": "guidance.convex.scp",
    "straight_line_guess": "guidance.convex.scp",
    "PTROptions": "guidance.convex.scp_result",
    "FixedTfSolve": "guidance.convex.scp_result",
    "ScpIteration": "guidance.convex.scp_result",
    "ScpResult": "guidance.convex.scp_result",
    "SCvxOptions": "guidance.convex.scp_result",
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
