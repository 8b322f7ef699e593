"""Problem data of the seed report's Parts III and IV (free-final-time mission, nonlinear hover).

Sources: the seed report (``docs/reference/seed-report.txt``), Sections VI-VII, and the data it
leaves out, from ``docs/reference/seed-notes.md``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ocp.errors import ProblemDefinitionError
from ocp.models.planar import IU, IX
from ocp.problem import (
    FixedTime,
    FreeTime,
    MultiPhaseProblem,
    OptimalControlProblem,
    QuadraticWeights,
    TargetState,
    TerminalManifold,
)
from ocp.seed.lq import COST_PRESETS, seed_lander, seed_plant

__all__ = [
    "ASCENT_ALTITUDE",
    "ASCENT_TIME_BOUNDS",
    "LANDING_TIME_BOUNDS",
    "PLATFORM_RADIUS",
    "NONLINEAR_X0",
    "NONLINEAR_HORIZON",
    "ascent_problem",
    "landing_problem",
    "mission_problem",
    "nonlinear_hover_problem",
]

# Source: seed report, Section VI, Phase A: x_sky = (0, 8, 0, v_z,sky, 0, 0), t1 in [0.3, 5] s.
ASCENT_ALTITUDE = 8.0
ASCENT_TIME_BOUNDS = (0.3, 5.0)
# Not in the report: a bracket for the Phase B duration wide enough for both manifolds
# (report: 5.94 s on M1, 5.16 s on M2).
LANDING_TIME_BOUNDS = (0.5, 20.0)
# Source: seed-notes.md, Part III Phase B: platform centre p_c = 0, radius r = 5 m.
PLATFORM_RADIUS = 5.0
PLATFORM_CENTRE = 0.0
# Source: seed-notes.md, Part III Phase B weights; M2 replaces Q_px, Q_pz, Q_vz by 4, 15, 5.
_LANDING_Q = {
    "flat": (0.5, 8, 0.5, 3, 8, 4, 0.01),
    "platform": (4, 15, 0.5, 5, 8, 4, 0.01),
}
_LANDING_R = (0.05, 1)
# Source: seed report, Section VII, "Numerical Implementation": x0 and t_f = 4 s.
NONLINEAR_X0 = np.array([1.0, 1.5, 0.4, -0.25, 0.12, 0.0, 0.05])
NONLINEAR_HORIZON = 4.0


def _ground(x) -> ca.SX:
    """Path constraint p_z >= 0 written as g = -p_z <= 0."""
    return -x[IX.pz]


def ascent_problem(
    vz_sky: float = 0.0, *, linearization: str = "published"
) -> OptimalControlProblem:
    """Part III Phase A: minimum-time ascent from hover to the rendezvous x_sky.

    ``J = t1`` (L = 1) on the hover plant (as published by default: seed-notes.md, the
    +0.037 kg handoff mass comes from the omitted hover burn). The first six states are fixed
    at t1, the mass is free; H is affine in u, so the thrust is bang-bang and the torque
    channel is singular (tau = 0 in vertical ascent). Free t1 in `ASCENT_TIME_BOUNDS`.
    """
    lander = seed_lander()
    plant = seed_plant("hover", linearization)
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 7)
    u = ca.SX.sym("u", 2)
    target = (0.0, ASCENT_ALTITUDE, 0.0, float(vz_sky), 0.0, 0.0)
    return OptimalControlProblem(
        name="ascent",
        state=x,
        control=u,
        time=t,
        dynamics=plant.expression(t, x, u, drift=False),
        running_cost=1.0,
        initial_state=np.zeros(7),
        final_time=FreeTime(guess=2.0, bounds=ASCENT_TIME_BOUNDS),
        terminal=TargetState(indices=tuple(range(6)), values=target),
        path_constraints=_ground(x),
        path_constraint_names=("ground",),
        description=f"Part III-A minimum-time ascent to p_z = 8 m, v_z = {vz_sky:+g} m/s",
        meta={"vz_sky": float(vz_sky), "plant": plant.name},
        **lander.problem_fields(),
    )


def landing_problem(
    manifold: str = "flat",
    *,
    initial_state: ArrayLike | None = None,
    linearization: str = "published",
    cost: str = "energy",
) -> OptimalControlProblem:
    """Part III Phase B: free-final-time return-and-land onto a terminal manifold.

    ``cost="energy"`` (the seed's, minimum energy): ``J = integral x^T Q x + u^T R u dt``.
    ``cost="fuel"`` (minimum fuel, not in the report): ``J = integral alpha T dt`` [kg], the
    propellant burnt, with ``T = m0 g + dT`` the total thrust and alpha the vehicle's mass
    flow per newton; the cost is linear in the thrust and free of the torque, so the thrust
    is bang-bang (off, then full, for a vertical descent) and the torque channel singular.
    On the hover plant, free duration in `LANDING_TIME_BOUNDS`, terminal manifold

    * ``"flat"`` (M1): h = (p_z, v_z, theta) = 0;
    * ``"platform"`` (M2): h = ((p_x - p_c)^2 + p_z^2 - r^2, v_z, theta) = 0.

    ``initial_state`` defaults to zeros: in the mission it is replaced by Phase A's end state.
    """
    if manifold not in _LANDING_Q:
        raise ProblemDefinitionError("manifold", "'flat' or 'platform'", manifold)
    if cost not in ("energy", "fuel"):
        raise ProblemDefinitionError("cost", "'energy' or 'fuel'", cost)
    lander = seed_lander()
    plant = seed_plant("hover", linearization)
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 7)
    u = ca.SX.sym("u", 2)
    Q = ca.DM(np.diag(_LANDING_Q[manifold]))
    R = ca.DM(np.diag(_LANDING_R))
    if manifold == "flat":
        h = ca.vertcat(x[IX.pz], x[IX.vz], x[IX.theta])
        names = ("p_z(tf)", "v_z(tf)", "theta(tf)")
    else:
        sphere = (x[IX.px] - PLATFORM_CENTRE) ** 2 + x[IX.pz] ** 2 - PLATFORM_RADIUS**2
        h = ca.vertcat(sphere, x[IX.vz], x[IX.theta])
        names = ("platform(tf)", "v_z(tf)", "theta(tf)")
    x0 = np.zeros(7) if initial_state is None else np.asarray(initial_state, dtype=float)
    prm = lander.params
    if cost == "fuel":
        running = prm.alpha * (prm.hover_thrust + u[IU.dT])
    else:
        running = ca.bilin(Q, x, x) + ca.bilin(R, u, u)
    return OptimalControlProblem(
        name=f"landing-{manifold}" + ("-min-fuel" if cost == "fuel" else ""),
        state=x,
        control=u,
        time=t,
        dynamics=plant.expression(t, x, u, drift=False),
        running_cost=running,
        initial_state=x0,
        final_time=FreeTime(guess=6.0, bounds=LANDING_TIME_BOUNDS),
        terminal=TerminalManifold(expression=h, names=names),
        path_constraints=_ground(x),
        path_constraint_names=("ground",),
        description=f"Part III-B free-time minimum-{cost} landing on manifold {manifold}",
        meta={"manifold": manifold, "plant": plant.name, "cost": cost},
        # the weights of the energy cost; the fuel cost is linear in the thrust, not quadratic
        quadratic_weights=(
            QuadraticWeights(Q=np.array(Q), R=np.array(R)) if cost == "energy" else None
        ),
        **lander.problem_fields(),
    )


def mission_problem(manifold: str = "flat", *, vz_sky: float = 0.0) -> MultiPhaseProblem:
    """Part III: minimum-time ascent (Phase A), then free-time landing (Phase B), in sequence.

    Phase B starts from Phase A's final state (`MultiPhaseProblem` handoff); the reported
    mission time is t1 + (Phase B duration).
    """
    return MultiPhaseProblem(
        name=f"mission-{manifold}",
        phases=(ascent_problem(vz_sky), landing_problem(manifold)),
        description=f"Part III mission: ascent to 8 m, then landing on manifold {manifold}",
    )


def nonlinear_hover_problem(
    *,
    preset: str = "balanced",
    initial_state: ArrayLike = NONLINEAR_X0,
    tf: float = NONLINEAR_HORIZON,
) -> OptimalControlProblem:
    """Part IV: fixed-time quadratic regulation of the full nonlinear lander near hover.

    ``J = x(tf)^T Qf x(tf) + integral x^T Q x + u^T R u dt`` (preset weights, seed Part I) on
    the nonlinear EOM of `PlanarLander` (g = 9.8, with the hover burn), controls boxed to the
    actuator range. Autonomous with fixed tf: H is constant along the extremal (~34.7 in the
    report).
    """
    cp = COST_PRESETS[preset]
    lander = seed_lander()
    x, u = lander.state, lander.control
    Q, R, Qf = (ca.DM(np.diag(w)) for w in (cp.Q, cp.R, cp.Qf))
    return OptimalControlProblem(
        name="nonlinear-hover",
        state=x,
        control=u,
        time=lander.time,
        dynamics=lander.dynamics,
        running_cost=ca.bilin(Q, x, x) + ca.bilin(R, u, u),
        terminal_cost=ca.bilin(Qf, x, x),
        initial_state=np.asarray(initial_state, dtype=float),
        final_time=FixedTime(tf),
        description="Part IV nonlinear quadratic regulation near hover",
        meta={"preset": preset},
        quadratic_weights=QuadraticWeights(Q=np.array(Q), R=np.array(R), Qf=np.array(Qf)),
        **lander.problem_fields(),
    )
