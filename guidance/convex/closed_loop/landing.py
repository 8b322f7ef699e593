"""Closed-loop powered descent: re-planned convex guidance flying a dispersed truth plant.

At every guidance step ``t_k = k * period`` the guidance takes the navigated state
``x^ = [r + n_r, v + n_v, m^]`` (white navigation noise on r and v; ``m^`` is the on-board
mass estimate, see `TruthPlant`) and re-solves the built-once DPP SOCP of `ConvexLandingGuidance`
from it with a shrinking horizon::

    tf_k = tf_{k-1} - (t_k - t_{k-1})          ("previous": the horizon of the last plan)
    tf_k = argmin of the tf search, guess tf_{k-1} - (t_k - t_{k-1})     ("search")

(a "previous" horizon that has become infeasible is re-searched). When the pinpoint P4 has no
solution the guidance falls back to P3 (minimum landing error, then minimum fuel within it;
Blackmore et al. 2010; the P3 landing itself when that second SOCP fails numerically) and,
once it has fallen back, keeps re-planning P3; when both fail the run stops with
`ClosedLoopStatus.ABORTED` and the truth state at that instant. The plan's acceleration is
held as the SOCP holds it (ZOH/FOH on ``u = T/m``); below ``min_horizon`` seconds to go the
last plan is flown to its end, open loop (``terminal = "open-loop"``, the default) or with
the E-guidance correction of the deviation from it at ``terminal_period``
(``"e-guidance"``, `guidance.convex.closed_loop.terminal`), which also takes over when the
last re-plan before the terminal phase fails. The flight ends at touchdown (``r_1`` reaching
the target's altitude) or when the true mass reaches the dry mass. A plan that ends with the
vehicle still above the ground (dispersions, navigation error) is followed by the terminal
descent to contact (constant descent rate, horizontal velocity nulled,
`guidance.convex.closed_loop.touchdown`; or, ``descent = "engine-cut"``, a fall), and below
``descent_gate_altitude`` the descent also takes over a re-plan that has no solution. The
contact is judged by its speed (`ClosedLoopStatus.HARD_LANDING` above ``max_touchdown_speed``).

References
----------
B. Acikmese, S. R. Ploen, J. Guid. Control Dyn. 30(5), 2007 (P4, the re-planning argument of
Section I). L. Blackmore, B. Acikmese, D. P. Scharf, J. Guid. Control Dyn. 33(4), 2010 (P3).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

from guidance.convex.closed_loop import terminal, touchdown
from guidance.convex.closed_loop._flight import FlightLog, violations
from guidance.convex.closed_loop.options import TF_POLICIES, ClosedLoopOptions, planning_problem
from guidance.convex.closed_loop.plant import Dispersion, Navigation, TruthPlant
from guidance.convex.closed_loop.result import ClosedLoopResult, ClosedLoopStatus, PlanRecord
from guidance.convex.closed_loop.touchdown import DescentContext
from guidance.convex.lcvx.result import LcvxResult
from guidance.convex.lcvx.solver import ConvexLandingGuidance
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IX3

__all__ = [
    "TF_POLICIES",
    "ClosedLoopLanding",
    "ClosedLoopOptions",
    "ClosedLoopResult",
    "ClosedLoopStatus",
    "PlanRecord",
    "planning_problem",
    "simulate_closed_loop",
]


class ClosedLoopLanding:
    """Closed-loop convex guidance for one landing problem, built once and flown many times.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The nominal problem: the vehicle the plant flies and the constraints the flight is
        judged by. The guidance plans `planning_problem` of it (the options' margins; its
        objective is the first choice, P4 for ``min-fuel``). Re-plans search tf in
        ``(max(0.5, min_horizon / 2), bracket[1])`` s, the planning problem's bracket.
    options : ClosedLoopOptions, optional

    Attributes
    ----------
    planning : PoweredDescentProblem
        The problem every plan solves (``problem`` itself without margins).
    open_loop : LcvxResult
        The nominal plan of ``planning``.

    Notes
    -----
    The P4 and P3 guidance are built at construction and the nominal plan of each solved once
    (the P4 plan's tf is the first re-plan's guess; see the comment in ``__init__`` on why both
    are primed).
    """

    def __init__(
        self, problem: PoweredDescentProblem, options: ClosedLoopOptions | None = None
    ) -> None:
        if not isinstance(problem, PoweredDescentProblem):
            raise ProblemDefinitionError("problem", "a PoweredDescentProblem", problem)
        options = ClosedLoopOptions() if options is None else options
        if not isinstance(options, ClosedLoopOptions):
            raise ProblemDefinitionError("options", "ClosedLoopOptions", options)
        self.problem, self.options = problem, options
        self.planning = planning_problem(
            problem,
            thrust_margin=options.thrust_margin,
            propellant_reserve=options.propellant_reserve,
        )
        # (name, P4, P3) guidance families, tried in order at each re-plan: the margins' plans,
        # then (with margins) the vehicle's full authority, which is what the margins held back
        # for the loop: near the end a min-fuel plan sits on its thrust bound, and a dispersed
        # state is then out of reach for the reduced bound but not for the engine's.
        self._families: list[tuple[str, ConvexLandingGuidance, ConvexLandingGuidance]] = [
            ("margin", *self._pair(self.planning))
        ]
        self.open_loop: LcvxResult = self._families[0][1].solve(self.planning.final_time)
        if self.planning is not problem:
            self._families.append(("full", *self._pair(problem)))

    def _pair(
        self, problem: PoweredDescentProblem
    ) -> tuple[ConvexLandingGuidance, ConvexLandingGuidance]:
        """P4 and P3 guidance of ``problem``, each solved once now: CVXPY sets Clarabel up on
        a problem's first solve and updates its data in place afterwards, and the two paths
        differ in the last bits. Priming them makes every flight take the same path, so a
        flight's result does not depend on which flights this object flew before
        (reproducible campaigns)."""
        hi = problem.bracket[1]
        lo = max(0.5, 0.5 * self.options.min_horizon)
        search = replace(problem, tf_bracket=(lo, hi), final_time=None)
        out = []
        for objective in ("min-fuel", "min-error"):
            g = ConvexLandingGuidance(
                replace(search, objective=objective),
                hold=self.options.hold,
                options=self.options.options,
            )
            g.solve(problem.final_time)
            out.append(g)
        return out[0], out[1]

    # -- guidance -------------------------------------------------------------------------
    def _replan(self, xhat: np.ndarray, t_go: float | None, fallback: bool):
        """First successful plan of P4 (horizon, then search) with the margins and then, if
        the options have margins, with full authority; then P3 (likewise) with the most
        authority available. Returns
        (plan or None, every result tried, family name or the reason no SOCP was tried)."""
        first = None if (t_go is None or self.options.tf_policy == "search") else t_go
        # A family whose mass floor is at or above the estimate has no plan (and its solve
        # would refuse the initial mass).
        families = [f for f in self._families if f[1].problem.vehicle.dry_mass < xhat[6]]
        if not families:
            floor = self.planning.vehicle.dry_mass
            return (
                None,
                [],
                f"the mass estimate {xhat[6]:.6g} kg is at the mass floor {floor:.6g} kg",
            )
        order = [] if fallback else [(f, "P4", tf) for f in families for tf in (first, None)]
        # P3 only with the most authority: a fallback is about landing as close as possible,
        # and the margins would only move its landing further from the target.
        order += [(families[-1], "P3", tf) for tf in (first, None)]
        # then fixed horizons around the last one: at a few seconds to go the feasible tf
        # window is ~0.5 s wide and the search from the previous horizon can miss it
        if t_go is not None:
            order += [(families[-1], "P3", s * t_go) for s in self.options.replan_scan]
        tried, seen = [], set()
        for (name, p4, p3), which, tf in order:
            if (name, which, tf) in seen:
                continue
            seen.add((name, which, tf))
            g = p4 if which == "P4" else p3
            guess = t_go if t_go is not None else self.open_loop.final_time
            res = g.solve(
                tf,
                initial_position=xhat[:3],
                initial_velocity=xhat[3:6],
                initial_mass=xhat[6],
                tf_guess=None if tf is not None else guess,
            )
            tried.append(res)
            if res.success:
                return res, tried, name
            sub = res.p3
            if which == "P3" and sub is not None and sub.success and sub.trajectory is not None:
                # P4 within the P3 error failed numerically (its feasible set has an empty
                # interior at the P3 optimum); the P3 landing itself is a valid plan.
                return sub, tried, name
        return None, tried, "; ".join(r.message for r in tried)

    @staticmethod
    def _command(plan: LcvxResult, tau: float) -> np.ndarray:
        """The plan's held acceleration [m/s^2] at plan time tau [s] (ZOH or FOH)."""
        # a plan is a successful result: it has its trajectory, horizon and acceleration
        assert plan.trajectory is not None and plan.final_time is not None
        assert plan.acceleration is not None
        acc, N = plan.acceleration, plan.trajectory.t.size - 1
        s = np.clip(tau / plan.final_time * N, 0.0, N)
        k = min(int(np.floor(s)), N - 1)
        if plan.hold == "zoh":
            return acc[:, k]
        lam = s - k
        return (1 - lam) * acc[:, k] + lam * acc[:, k + 1]

    def _terminal_context(self, log) -> terminal.TerminalContext:
        pr, veh = self.problem, self.problem.vehicle
        return terminal.TerminalContext(
            gravity=np.asarray(veh.gravity),
            thrust_min=veh.thrust_min,
            thrust_max=veh.thrust_max,
            pointing_deg=pr.pointing_deg,
            period=self.options.terminal_period,
            command=self._command,
            piece=lambda a, b, y, u: self._piece(a, b, y, lambda s: u, log),
            target=np.asarray(pr.target, float),
            tgo=self.options.terminal_tgo,
        )

    def _descent_context(self, log) -> DescentContext:
        pr, opt = self.problem, self.options
        return DescentContext(
            gravity=np.asarray(pr.vehicle.gravity, float),
            ground=float(pr.target[0]),
            thrust_min=pr.vehicle.thrust_min,
            thrust_max=pr.vehicle.thrust_max,
            pointing_deg=pr.pointing_deg,
            period=opt.terminal_period,
            rate=opt.descent_rate,
            gain=opt.descent_gain,
            horizontal_gain=opt.descent_horizontal_gain,
            coast=opt.descent_coast,
            piece=lambda a, b, y, u: self._piece(a, b, y, lambda s: u, log),
        )

    def _to_ground(self, t, y, nav_error, log):
        """The guidance has ended: the descent (or the engine cut) to the ground.
        Returns ``(y, t, end, note)`` (`guidance.convex.closed_loop.touchdown`)."""
        ctx = self._descent_context(log)
        if self.options.descent == "engine-cut":
            return touchdown.fall(t, y, ctx)
        return touchdown.fly_descent(t, y, nav_error, ctx)

    def _gate(self, xhat: np.ndarray) -> bool:
        """True when a failed re-plan at the navigated state hands over to the descent."""
        opt = self.options
        height = float(xhat[IX3.r1] - self.problem.target[0])
        return opt.descent != "engine-cut" and height < opt.descent_gate_altitude

    # -- the flight -----------------------------------------------------------------------
    def fly(self, dispersion: Dispersion | None = None) -> ClosedLoopResult:
        """Fly one closed-loop landing under ``dispersion`` (default: none).

        Parameters
        ----------
        dispersion : Dispersion, optional
            The truth-side errors of this flight (initial state, mass, thrust, pointing, Isp,
            disturbance, navigation noise).

        Returns
        -------
        ClosedLoopResult
            The truth trajectory (x (7, K), thrust u (3, K) [N]), every re-plan
            (`PlanRecord`), the landing error [m], touchdown speed [m/s], fuel [kg] and the
            flight's status.
        """
        d = Dispersion() if dispersion is None else dispersion
        pr, opt = self.problem, self.options
        plant = TruthPlant(pr.vehicle, d)
        y = plant.initial_state(pr.initial_position, pr.initial_velocity)
        run = _Run(Navigation(d), FlightLog(plant, y))
        t, plan, t_plan, end = 0.0, None, 0.0, None
        while True:
            t_go = None if plan is None else plan.final_time - (t - t_plan)
            if t_go is None or t_go > opt.min_horizon:  # (t_go is None: no plan yet)
                new, xhat = self._replan_at(t, y, plan, t_go, run)
                if new is not None:
                    plan, t_plan, t_go = new, t, new.final_time
                elif run.handover:  # a failed last re-plan: the terminal law takes over
                    pass
                elif self._gate(xhat):  # below the gate the descent takes over
                    run.handover = f"descent from t = {t:.4g} s after: {run.why}"
                    run.records.append(PlanRecord(t, "descent", t_go, None, None, 0, 0.0, ""))
                    break
                else:
                    run.notes.append(f"at t = {t:.4g} s: {run.why}")
                    return self._result(y, t, "abort", run)
            # here there is a plan (a failed first re-plan has aborted or handed over)
            assert plan is not None and plan.final_time is not None and t_go is not None
            if opt.terminal != "open-loop" and (run.handover or t_go <= opt.min_horizon):
                y, t, end = terminal.fly_terminal(
                    plan, t_plan, t, y, run.nav.error, self._terminal_context(run.log)
                )
                break
            t_stop = t + (t_go if t_go <= opt.min_horizon else min(opt.period, t_go))
            y, t, end = self._integrate(plan, t_plan, t, t_stop, y, run.log)
            if end is not None or t >= t_plan + plan.final_time - 1e-9:
                break
        return self._finish(t, y, end, run)

    def _finish(self, t, y, end, run: _Run) -> ClosedLoopResult:
        """The end of a flight: the descent (or engine cut) when the guidance ended above the
        ground, then, if the propellant ran out, the fall to the ground; the contact is
        judged (a soft one after a burn-out a few decimetres up is a landing)."""
        if end is None:  # the guidance has ended above the ground
            y, t, end, note = self._to_ground(t, y, run.nav.error, run.log)
            run.notes.append(note)
        if end == "propellant":  # the engine stops; nothing holds the vehicle up
            run.burnout = np.array(y[:7])
            ctx = self._descent_context(run.log)
            y, t, end, note = touchdown.fall(t, y, ctx, cause="the propellant ran out")
            run.notes.append(note or "the propellant ran out at the ground")
        return self._result(y, t, end, run)

    def descend(self, state: np.ndarray, dispersion: Dispersion | None = None) -> ClosedLoopResult:
        """Fly only the end of a flight: the descent (or engine cut) from a gate state.

        ``state`` (7,) is the truth ``[r, v, m]`` [m, m/s, kg] where the guidance hands over;
        the flight software's mass estimate starts at ``m``, the navigation error is one
        draw of ``dispersion``'s (held). Returns the `ClosedLoopResult` of that end alone
        (``fuel`` from ``m``, time from 0, no plans), judged as `fly` judges a flight.

        Parameters
        ----------
        state : ndarray, shape (7,)
            The truth ``[r (m), v (m/s), m (kg)]`` at the hand-over, e1 up.
        dispersion : Dispersion, optional
            The truth-side errors (default none).

        Returns
        -------
        ClosedLoopResult

        Raises
        ------
        ProblemDefinitionError
            ``state`` not seven finite numbers with a mass above the dry mass.
        """
        x = np.asarray(state, dtype=float).ravel()
        dry = self.problem.vehicle.dry_mass
        if x.size != 7 or not np.all(np.isfinite(x)) or x[IX3.m] <= dry:
            raise ProblemDefinitionError(
                "state", f"[r (3), v (3), m] finite, m > m_dry = {dry:g} kg", state
            )
        d = Dispersion() if dispersion is None else dispersion
        y = np.append(x, x[IX3.m])
        run = _Run(Navigation(d), FlightLog(TruthPlant(self.problem.vehicle, d), y))
        run.nav.draw()
        return self._finish(0.0, y, None, run)

    def _replan_at(self, t, y, plan, t_go, run: _Run):
        """Re-plan from the navigated state at time t; record it in ``run``. Returns the new
        plan (or None, with ``run.why`` and perhaps the terminal law's ``run.handover``) and
        the navigated state."""
        pr, opt = self.problem, self.options
        xhat = np.concatenate([y[:6] + run.nav.draw(), [min(y[7], pr.vehicle.wet_mass)]])
        fallback = plan is not None and plan.stage != "P4"
        new, tried, why = self._replan(xhat, t_go, fallback)
        run.solves += sum(r.solves for r in tried)
        run.solver_time += sum(_solver_time(r) for r in tried)
        if new is not None:
            run.first = new if run.first is None else run.first
            run.records.append(_record(t, new, why))
            return new, xhat
        run.why = why
        run.records.append(PlanRecord(t, "failed", t_go, None, None, len(tried), 0.0, ""))
        last_plan = plan is not None and t_go <= opt.min_horizon + opt.period
        if last_plan and opt.terminal != "open-loop":
            # the last re-plan before the terminal phase failed (short horizons are
            # ill-conditioned): the terminal law, due next anyway, takes over now; it needs
            # no feasible plan, only the last plan's time to go
            run.handover = f"terminal guidance from t = {t:.4g} s after: {why}"
            run.records.append(PlanRecord(t, "terminal", t_go, None, None, 0, 0.0, ""))
        return None, xhat

    def _result(self, y, t, end, run: _Run) -> ClosedLoopResult:
        pr = self.problem
        if end == "abort":
            status, detail = ClosedLoopStatus.ABORTED, "; ".join(run.notes)
        else:
            status, detail = touchdown.verdict(
                [r.stage for r in run.records],
                y,
                end,
                max_speed=self.options.max_touchdown_speed,
                target=pr.target,
                notes=run.notes,
                handover=run.handover,
                burnout=run.burnout is not None,
            )
        traj = run.log.trajectory()
        return ClosedLoopResult(
            status=status,
            detail=detail,
            trajectory=traj,
            final_time=float(t),
            landing_error=float(np.linalg.norm(y[:3] - pr.target)),
            touchdown_speed=float(np.linalg.norm(y[3:6])),
            fuel=float(run.log.y0[IX3.m] - y[IX3.m]),
            plans=tuple(run.records),
            socp_solves=int(run.solves),
            solver_time=float(run.solver_time),
            violations=violations(pr, traj),
            abort_state=run.burnout
            if run.burnout is not None
            else (None if end == "touchdown" else np.array(y[:7])),
            first_plan=run.first,
            wall_time=time.perf_counter() - run.t_wall,
        )

    def _integrate(self, plan, t_plan, t0, t1, y, log):
        """Integrate the plant on [t0, t1] with the plan's hold, piece by piece (the hold's
        corners are break points). Returns (y, t, end) with end None, "touchdown" or
        "propellant"."""
        N = plan.trajectory.t.size - 1
        h = plan.final_time / N
        nodes = t_plan + h * np.arange(N + 1)
        cuts = np.unique(np.concatenate([[t0, t1], nodes[(nodes > t0) & (nodes < t1)]]))
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b - a <= 1e-12:
                continue
            if plan.hold == "zoh":
                u = self._command(plan, 0.5 * (a + b) - t_plan)
                y, t, end = self._piece(a, b, y, lambda s, u=u: u, log)
            else:
                y, t, end = self._piece(a, b, y, lambda s: self._command(plan, s - t_plan), log)
            if end is not None:
                return y, t, end
        return y, float(t1), None

    def _piece(self, a, b, y, command, log):
        """Integrate the plant on [a, b] under ``command(t)`` (acceleration [m/s^2]); stop at
        touchdown or at the dry mass. Returns (y, t, end)."""
        pr, opt = self.problem, self.options
        deriv = log.plant.derivative

        def touchdown(s, z):
            return z[IX3.r1] - pr.target[0]

        dry = pr.vehicle.dry_mass

        def propellant(s, z):
            return z[IX3.m] - dry

        touchdown.terminal = propellant.terminal = True
        touchdown.direction = propellant.direction = -1
        log.add(a, y, command(a))
        sol = solve_ivp(
            lambda s, z: deriv(s, z, command(s)),
            (a, b),
            y,
            method="DOP853",
            rtol=opt.rtol,
            atol=opt.atol,
            # at the dry mass already (to the event's 1 mg; the fall after a burn-out) only the
            # ground can end it
            events=(touchdown, propellant) if y[IX3.m] > dry + 1e-6 else (touchdown,),
        )
        y, t = sol.y[:, -1], float(sol.t[-1])
        log.add(t, y, command(t))
        if sol.status == 1:
            return y, t, "touchdown" if sol.t_events[0].size else "propellant"
        return y, t, None


@dataclass
class _Run:
    """The bookkeeping of one flight (`ClosedLoopLanding.fly`)."""

    nav: Navigation
    log: FlightLog
    records: list[PlanRecord] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    solves: int = 0
    solver_time: float = 0.0
    first: LcvxResult | None = None
    handover: str = ""
    why: str = ""
    burnout: np.ndarray | None = None  # the truth state where the propellant ran out
    t_wall: float = field(default_factory=time.perf_counter)


def _record(t: float, plan: LcvxResult, authority: str) -> PlanRecord:
    return PlanRecord(
        t,
        plan.stage,
        plan.final_time,
        plan.fuel,
        plan.landing_error,
        plan.solves,
        _solver_time(plan),
        authority=authority,
    )


def _solver_time(res: LcvxResult) -> float:
    return float(res.stats.extra.get("solver_time_total", res.stats.solver_time or 0.0))


def simulate_closed_loop(
    problem: PoweredDescentProblem,
    dispersion: Dispersion | None = None,
    *,
    options: ClosedLoopOptions | None = None,
) -> ClosedLoopResult:
    """Fly one closed-loop landing (the common case; see `ClosedLoopLanding` for many).

    Parameters
    ----------
    problem : PoweredDescentProblem
        The nominal landing the guidance re-plans (SI units, e1 up).
    dispersion : Dispersion, optional
        The truth-side errors (default none).
    options : ClosedLoopOptions, optional
        Re-plan period, margins, terminal law and descent (default ``ClosedLoopOptions()``).

    Returns
    -------
    ClosedLoopResult
        As `ClosedLoopLanding.fly`.
    """
    return ClosedLoopLanding(problem, options).fly(dispersion)
