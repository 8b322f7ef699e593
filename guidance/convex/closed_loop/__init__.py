"""guidance.convex.closed_loop: re-planned convex guidance flying a dispersed truth plant.

`ClosedLoopLanding` (or `simulate_closed_loop`) re-solves the LCVX of `guidance.convex.lcvx`
from the navigated state at every guidance step, with a shrinking horizon, while a
`TruthPlant` flies the commanded acceleration under a `Dispersion` (initial state, mass,
thrust, pointing, Isp, disturbance, navigation noise; `Navigation`: the error the plans
see). `ClosedLoopOptions` says how it runs (`planning_problem`: the problem with the
options' margins taken off the vehicle). Its last seconds fly open loop or with the E-guidance
terminal law of `guidance.convex.closed_loop.terminal`, and a flight whose guidance ends above
the ground flies the constant-rate terminal descent of `guidance.convex.closed_loop.touchdown`
to contact. `ClosedLoopResult` is what a flight returns (its `ClosedLoopStatus` and every
re-plan, `PlanRecord`).

Every public name (`_EXPORTS`) is also exported by `guidance.convex`.
"""

from __future__ import annotations

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562)
_EXPORTS = {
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
}

# everything exported lazily is public, and nothing else
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
