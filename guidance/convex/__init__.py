"""guidance.convex: convex optimisation for powered descent (CVXPY + Clarabel).

Three subpackages, every public name re-exported here:

- `guidance.convex.lcvx`, lossless convexification: `solve_lcvx` handles the common case;
  `ConvexLandingGuidance` is built once and re-solved with a new initial state, target or tf
  (DPP). `resimulate` integrates the held acceleration through the nonlinear point-mass
  dynamics.
- `guidance.convex.scp`, successive convexification: `solve_scvx` / `solve_ptr` solve any
  `ocp.OptimalControlProblem`, nonconvex ones included, as a sequence of convex programs.
- `guidance.convex.closed_loop`, the closed loop: `ClosedLoopLanding` re-plans (LCVX) from a
  navigated state while a dispersed `TruthPlant` flies (`Dispersion`: initial state, mass,
  thrust, pointing, Isp, disturbance, navigation noise); its last seconds fly open loop or
  with the E-guidance terminal law of `guidance.convex.closed_loop.terminal` (time to go the
  plan's or D'Souza's, re-estimated), and a flight whose guidance ends above the ground flies
  the constant-rate terminal descent of `guidance.convex.closed_loop.touchdown` to contact.

What LCVX and SCP share, the Clarabel settings (`ClarabelOptions`) and the mapping of a
CVXPY/Clarabel outcome to a `Status`, sits beside them in `guidance.convex._clarabel`.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
    "HOLDS": "guidance.convex.lcvx._socp",
    "ClarabelOptions": "guidance.convex._clarabel",
    "P4_ERROR_MARGIN": "guidance.convex.lcvx.solver",
    "ConvexLandingGuidance": "guidance.convex.lcvx.solver",
    "solve_lcvx": "guidance.convex.lcvx.solver",
    "TF_POLICIES": "guidance.convex.closed_loop.options",
    "ClosedLoopLanding": "guidance.convex.closed_loop.landing",
    "ClosedLoopOptions": "guidance.convex.closed_loop.options",
    "ClosedLoopResult": "guidance.convex.closed_loop.result",
    "ClosedLoopStatus": "guidance.convex.closed_loop.result",
    "PlanRecord": "guidance.convex.closed_loop.result",
    "planning_problem": "guidance.convex.closed_loop.options",
    "simulate_closed_loop": "guidance.convex.closed_loop.landing",
    "Dispersion": "guidance.convex.closed_loop.plant",
    "TruthPlant": "guidance.convex.closed_loop.plant",
    "Navigation": "guidance.convex.closed_loop.plant",
    "TERMINAL_LAWS": "guidance.convex.closed_loop.terminal",
    "TerminalContext": "guidance.convex.closed_loop.terminal",
    "e_guidance": "guidance.convex.closed_loop.terminal",
    "fly_terminal": "guidance.convex.closed_loop.terminal",
    "plan_state": "guidance.convex.closed_loop.terminal",
    "project_thrust": "guidance.convex.closed_loop.terminal",
    "velocity_nulling": "guidance.convex.closed_loop.terminal",
    "TGO_POLICIES": "guidance.convex.closed_loop.terminal",
    "fly_reestimated": "guidance.convex.closed_loop.terminal",
    "optimal_tgo": "guidance.convex.closed_loop.terminal",
    "tgo_weight": "guidance.convex.closed_loop.terminal",
    "DESCENT_MODES": "guidance.convex.closed_loop.touchdown",
    "DescentContext": "guidance.convex.closed_loop.touchdown",
    "descent_acceleration": "guidance.convex.closed_loop.touchdown",
    "fly_descent": "guidance.convex.closed_loop.touchdown",
    "HELD_QUANTITIES": "guidance.convex.lcvx.resimulation",
    "Resimulation": "guidance.convex.lcvx.resimulation",
    "resimulate": "guidance.convex.lcvx.resimulation",
    "LcvxResult": "guidance.convex.lcvx.result",
    "SocpSolve": "guidance.convex.lcvx.result",
    "TfEvaluation": "guidance.convex.lcvx.result",
    "TfSearch": "guidance.convex.lcvx.result",
    "constraint_violation": "guidance.convex.lcvx.result",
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
