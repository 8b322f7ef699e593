"""Multi-phase problems solved phase after phase with the state handoff (seed Part III mission).

Costate convention of every phase: minimisation, ``H = L + lam^T f``, ``lam = dV/dx``.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, replace

from indirect.shooting import MultipleShooting, SingleShooting, solve_shooting
from ocp.errors import ProblemDefinitionError
from ocp.limits import Deadline, check_time_limit
from ocp.problem import MultiPhaseProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["MissionResult", "solve_mission"]


@dataclass(frozen=True, kw_only=True, eq=False)
class MissionResult(SolveResult):
    """Result of `solve_mission`: phases solved in sequence with the state handoff.

    Attributes
    ----------
    phases : tuple of ShootingResult
        One per phase, each on its own clock starting at 0.
    phase_start_times : tuple of float
        Mission time [s] at which each phase starts.
    mission_time : float
        Sum of the phase durations [s].
    trajectory : Trajectory
        The phases concatenated on the mission clock (the handoff instant appears twice;
        the costate jumps there because each phase has its own cost).
    """

    phases: tuple
    phase_start_times: tuple
    mission_time: float


def solve_mission(
    problem: MultiPhaseProblem,
    method: SingleShooting | MultipleShooting | None = None,
    *,
    phase_options: list[dict] | None = None,
    time_limit: float | None = None,
) -> MissionResult:
    """Solve the phases of a `MultiPhaseProblem` in sequence with the state handoff.

    Phase ``k+1`` starts from the final state of phase ``k`` (its own ``initial_state`` is
    replaced) on a clock starting at zero; each phase is optimal for its own cost given the
    handoff. The mission stops at the first phase that fails (its result is kept).

    Parameters
    ----------
    problem : MultiPhaseProblem
    method : SingleShooting or MultipleShooting, default SingleShooting()
        Used for every phase unless a phase's options give ``method``.
    phase_options : list of dict, optional
        Keyword arguments of `solve_shooting` per phase (``initial_costate``, ``tf``,
        ``starts``, ``seed``, ``singular_controls``, ``method``, ...).
    time_limit : float, optional
        Wall-time limit of the whole mission [s]: each phase runs with the time left (or its
        own ``options.time_limit`` if smaller); when it runs out the mission stops with
        `Status.TIME_LIMIT` and the phases solved so far.

    Returns
    -------
    MissionResult
    """
    if not isinstance(problem, MultiPhaseProblem):
        raise ProblemDefinitionError("problem", "a MultiPhaseProblem", problem)
    n_ph = len(problem.phases)
    phase_options = [{} for _ in range(n_ph)] if phase_options is None else list(phase_options)
    if len(phase_options) != n_ph or not all(isinstance(d, dict) for d in phase_options):
        raise ProblemDefinitionError("phase_options", f"a list of {n_ph} dicts", phase_options)
    allowed = {
        "initial_costate",
        "nu",
        "tf",
        "starts",
        "seed",
        "singular_controls",
        "minimiser",
        "method",
    }
    for k, d in enumerate(phase_options):
        bad = set(d) - allowed
        if bad:
            raise ProblemDefinitionError(
                f"phase_options[{k}]", f"keys among {sorted(allowed)}", sorted(bad)
            )
    method = SingleShooting() if method is None else method
    deadline = Deadline(check_time_limit("time_limit", time_limit))
    t0 = _time.perf_counter()
    results, starts_at = [], []
    x_handoff = problem.phases[0].initial_state
    clock = 0.0
    for k, phase in enumerate(problem.phases):
        ph = phase if k == 0 else phase.with_initial_state(x_handoff)
        kw = dict(phase_options[k])
        m = kw.pop("method", method)
        if deadline.limit is not None:
            if deadline.expired:
                break
            own = m.options.time_limit
            left = deadline.remaining if own is None else min(own, deadline.remaining)
            m = replace(m, options=replace(m.options, time_limit=left))
        res = solve_shooting(ph, m, **kw)
        results.append(res)
        starts_at.append(clock)
        if not res.success or res.trajectory is None:
            break
        clock += res.final_time
        x_handoff = res.trajectory.x[:, -1]
    ok = len(results) == n_ph and all(r.success for r in results)
    trajs = [r.trajectory for r in results if r.trajectory is not None]
    traj = None
    if trajs:
        traj = Trajectory.concatenate(
            trajs, starts=starts_at[: len(trajs)], meta={"phase_start_times": tuple(starts_at)}
        )
    if ok:
        status, detail = Status.SOLVED, ""
    elif results and not results[-1].success:
        bad = results[-1]
        status = bad.status
        detail = f"phase {len(results) - 1} ({bad.problem_name}): {bad.message}"
    else:  # out of time between two phases
        status = Status.TIME_LIMIT
        detail = f"{deadline.message()} after {len(results)} of {n_ph} phases"
    costs = [r.cost for r in results]
    return MissionResult(
        problem_name=problem.name,
        method=method.name,
        status=status,
        trajectory=traj,
        cost=float(sum(costs)) if ok and all(c is not None for c in costs) else None,
        stats=SolverStats(
            backend="newton+solve_ivp (per phase)",
            raw_status=[r.stats.raw_status for r in results],
            iterations=sum(r.stats.iterations or 0 for r in results),
            wall_time=_time.perf_counter() - t0,
        ),
        detail=detail,
        phases=tuple(results),
        phase_start_times=tuple(starts_at),
        mission_time=float(sum(r.final_time for r in results)) if ok else float(clock),
    )
