"""How a closed-loop landing runs (`ClosedLoopOptions`) and what its guidance plans
(`planning_problem`: the problem with the options' margins taken off the vehicle)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from guidance.convex._clarabel import ClarabelOptions
from guidance.convex.closed_loop import terminal
from guidance.convex.closed_loop.touchdown import DESCENT_MODES
from guidance.convex.lcvx._socp import HOLDS
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem

__all__ = ["TF_POLICIES", "ClosedLoopOptions", "planning_problem"]

TF_POLICIES = ("previous", "search")


@dataclass(frozen=True, kw_only=True)
class ClosedLoopOptions:
    """How the guidance loop runs (unknown names fail at construction).

    Parameters
    ----------
    period : float
        Guidance re-plan period [s] (> 0).
    min_horizon : float
        Below this time to go [s] the last plan is flown open loop (>= 0).
    tf_policy : {"previous", "search"}
        Horizon of each re-plan: the last plan's tf minus the elapsed time, or a tf search.
    hold : {"zoh", "foh"}
        The SOCP's control hold, also the plant's.
    rtol, atol : float
        `solve_ivp` (DOP853) tolerances of the truth integration.
    options : ClarabelOptions
        Solver settings of every SOCP.
    thrust_margin : float
        Throttle margin m in [0, 1): plans use the upper thrust bound ``rho2 (1 - m)`` while the
        engine can give ``rho2``, so the loop keeps ``m rho2`` of authority to correct
        dispersions on the max-thrust arcs of a minimum-fuel plan (see `planning_problem`). A
        re-plan that has no solution within the margins is tried again with the full
        ``rho2`` before it falls back to P3, which always plans with full authority
        (`PlanRecord.authority`). 0: plan at ``rho2``.
    propellant_reserve : float
        Propellant [kg] >= 0 the plans keep: they end at ``m(tf) >= m_dry + reserve``. Like the
        throttle margin it is released (``m(tf) >= m_dry``) when no plan keeps it.
    max_touchdown_speed : float
        Largest speed [m/s] at the end of the flight that counts as a landing (default 2 m/s,
        a legged lander's touchdown limit); faster is `ClosedLoopStatus.HARD_LANDING`, not a
        success, whatever the landing error.
    terminal : {"open-loop", "e-guidance"}
        How the last ``min_horizon`` seconds are flown: the last plan open loop (the
        default, as before), or the plan corrected by the minimum-energy (E-guidance) law on
        the deviation from it (`guidance.convex.closed_loop.terminal.fly_terminal`). The law
        also takes over, instead of an abort, when the last re-plan before the terminal phase
        (``t_go <= min_horizon + period``) has no solution; the flight is then a fallback.
    terminal_period : float
        Period [s] (> 0) at which the terminal law and the descent are evaluated from the
        navigated state and held (the navigation rate of the last seconds; the navigation
        error is the one drawn at the last re-plan, `guidance.convex.closed_loop.plant.Navigation`).
    terminal_tgo : {"plan", "re-estimated"}
        The E-guidance law's time to go: the plan's remaining time, the law flying the
        deviation from the plan (the default), or D'Souza's optimal t_go re-estimated from the
        navigated state at every update, the law flying the whole state to the target
        (`guidance.convex.closed_loop.terminal.fly_reestimated`).
    descent : {"constant-rate", "engine-cut"}
        How a flight whose guidance ends above the ground reaches it: the terminal descent of
        `guidance.convex.closed_loop.touchdown` (the default: hold ``descent_rate`` down, null the
        horizontal velocity, cut the engine at contact) or the engine cut at the guidance's
        end and a fall (the behaviour before the descent existed). Without dispersion a plan
        ends on the ground and neither is flown.
    descent_rate : float
        Descent rate ``v_d`` [m/s] (> 0) held to contact (default 1 m/s, half the default
        touchdown limit: room for the navigation error and the law's transient).
    descent_gain, descent_horizontal_gain : float
        Velocity-error gains ``k_v``, ``k_h`` [1/s] (> 0) of the vertical and horizontal
        channels; each ``k * terminal_period < 2`` (the held law's stability).
    descent_gate_altitude : float
        Altitude [m] (>= 0) above the target below which a re-plan with no solution hands the
        flight to the descent (a fallback) instead of aborting: near the ground the SOCP's
        shrinking horizon has no feasible plan (see docs/campaigns.md), and an abort is not
        something a lander can do there. 0 (or ``descent = "engine-cut"``): abort as before.
    descent_coast : bool
        True (default): the descent cuts the engine while its law asks for less than the
        lowest thrust rho1 (an engine that relights); False: it flies rho1 then.
    replan_scan : tuple of float
        Factors s > 0 of the last horizon: a re-plan whose P4 and P3 (horizon, then tf
        search) have no solution tries P3 at the fixed horizons ``s * t_go``, in this order,
        before it aborts (empty: abort as before). Near the ground the feasible tf window is
        narrow and a search can miss it (docs/campaigns.md).
    """

    period: float = 2.0
    min_horizon: float = 4.0
    tf_policy: str = "previous"
    hold: str = "zoh"
    rtol: float = 1e-9
    atol: float = 1e-8
    options: ClarabelOptions = field(default_factory=ClarabelOptions)
    thrust_margin: float = 0.0
    propellant_reserve: float = 0.0
    max_touchdown_speed: float = 2.0
    terminal: str = "open-loop"
    terminal_period: float = 0.1
    terminal_tgo: str = "plan"
    descent: str = "constant-rate"
    descent_rate: float = 1.0
    descent_gain: float = 2.0
    descent_horizontal_gain: float = 1.0
    descent_gate_altitude: float = 50.0
    descent_coast: bool = True
    replan_scan: tuple[float, ...] = (0.95, 1.05, 0.9, 1.1, 1.2, 0.8)

    def __post_init__(self) -> None:
        positive = ("period", "rtol", "atol", "max_touchdown_speed", "terminal_period")
        for name in (*positive, "descent_rate", "descent_gain", "descent_horizontal_gain"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (
                isinstance(v, (int, float)) and np.isfinite(v) and v > 0
            ):
                raise ProblemDefinitionError(name, "a positive number", v)
        if not (isinstance(self.min_horizon, (int, float)) and self.min_horizon >= 0):
            raise ProblemDefinitionError("min_horizon", "a time >= 0 [s]", self.min_horizon)
        if self.tf_policy not in TF_POLICIES:
            raise ProblemDefinitionError("tf_policy", f"one of {TF_POLICIES}", self.tf_policy)
        if self.hold not in HOLDS:
            raise ProblemDefinitionError("hold", f"one of {HOLDS}", self.hold)
        if self.terminal not in terminal.TERMINAL_LAWS:
            raise ProblemDefinitionError(
                "terminal", f"one of {terminal.TERMINAL_LAWS}", self.terminal
            )
        scan = self.replan_scan
        if not isinstance(scan, tuple) or not all(
            isinstance(s, (int, float)) and not isinstance(s, bool) and np.isfinite(s) and s > 0
            for s in scan
        ):
            raise ProblemDefinitionError("replan_scan", "a tuple of factors > 0", scan)
        object.__setattr__(self, "replan_scan", tuple(float(s) for s in scan))
        if self.terminal_tgo not in terminal.TGO_POLICIES:
            raise ProblemDefinitionError(
                "terminal_tgo", f"one of {terminal.TGO_POLICIES}", self.terminal_tgo
            )
        if not isinstance(self.descent_coast, bool):
            raise ProblemDefinitionError("descent_coast", "True or False", self.descent_coast)
        if self.descent not in DESCENT_MODES:
            raise ProblemDefinitionError("descent", f"one of {DESCENT_MODES}", self.descent)
        for name in ("descent_gain", "descent_horizontal_gain"):
            if getattr(self, name) * self.terminal_period >= 2.0:
                limit = 2.0 / self.terminal_period
                raise ProblemDefinitionError(
                    name, f"a gain < 2 / terminal_period = {limit:g} 1/s", getattr(self, name)
                )
        h = self.descent_gate_altitude
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not np.isfinite(h) or h < 0:
            raise ProblemDefinitionError("descent_gate_altitude", "an altitude >= 0 [m]", h)
        if not isinstance(self.options, ClarabelOptions):
            raise ProblemDefinitionError("options", "ClarabelOptions", self.options)
        m = self.thrust_margin
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not 0 <= m < 1:
            raise ProblemDefinitionError("thrust_margin", "a fraction in [0, 1)", m)
        r = self.propellant_reserve
        if (
            isinstance(r, bool)
            or not isinstance(r, (int, float))
            or not (np.isfinite(r) and r >= 0)
        ):
            raise ProblemDefinitionError("propellant_reserve", "a mass >= 0 [kg]", r)
        object.__setattr__(self, "thrust_margin", float(m))
        object.__setattr__(self, "propellant_reserve", float(r))


def planning_problem(
    problem: PoweredDescentProblem, *, thrust_margin: float = 0.0, propellant_reserve: float = 0.0
) -> PoweredDescentProblem:
    """The problem the guidance plans: ``problem`` with its margins taken off the vehicle.

    ``thrust_max -> rho2 (1 - thrust_margin)`` and ``dry_mass -> m_dry + propellant_reserve``;
    everything else (and the paper's tf bracket, which follows the vehicle) is the problem's.
    With both zero the problem itself is returned, so a zero margin plans exactly as before.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The nominal landing.
    thrust_margin : float
        Fraction of rho2 held back from the planner, in ``[0, 1 - rho1 / rho2)``.
    propellant_reserve : float
        Propellant [kg] the plan may not use.

    Returns
    -------
    PoweredDescentProblem

    Raises
    ------
    ProblemDefinitionError
        ``thrust_margin`` leaving no throttle range (``rho2 (1 - m) <= rho1``) or
        ``propellant_reserve`` not below the propellant load ``m_wet - m_dry``.
    """
    if thrust_margin == 0 and propellant_reserve == 0:
        return problem
    veh = problem.vehicle
    rho2 = veh.thrust_max * (1.0 - thrust_margin)
    if rho2 <= veh.thrust_min:
        limit = 1.0 - veh.thrust_min / veh.thrust_max
        raise ProblemDefinitionError(
            "thrust_margin", f"a margin < 1 - rho1 / rho2 = {limit:.4g}", thrust_margin
        )
    if propellant_reserve >= veh.fuel_mass:
        raise ProblemDefinitionError(
            "propellant_reserve",
            f"a reserve below the propellant load m_wet - m_dry = {veh.fuel_mass:.6g} kg",
            propellant_reserve,
        )
    planned = replace(veh, thrust_max=rho2, dry_mass=veh.dry_mass + propellant_reserve)
    return replace(problem, vehicle=planned)
