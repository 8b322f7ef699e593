"""Multi-phase problems solved phase after phase with the state handoff (seed Part III mission).

Costate convention of every phase: minimisation, ``H = L + lam^T f``, ``lam = dV/dx``.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from numpy.typing import ArrayLike

from indirect.shooting import ShootingResult, solve_shooting
from indirect.shooting_methods import (
    IndirectMultipleShooting,
    ShootingMethod,
    ShootingOptions,
    SingleShooting,
)
from ocp.errors import ProblemDefinitionError
from ocp.limits import Deadline, check_time_limit
from ocp.problem import MultiPhaseProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["MissionResult", "PhaseSetup", "solve_mission"]


@dataclass(frozen=True, kw_only=True, eq=False)
class PhaseSetup:
    """How one phase of `solve_mission` is solved: its method, options and guesses.

    Every field left at None takes the mission's value (``method``, ``options``) or the
    `solve_shooting` default.

    Parameters
    ----------
    method : SingleShooting or IndirectMultipleShooting, optional
        This phase's method (default: the mission's ``method``).
    options : ShootingOptions, optional
        This phase's options (default: the mission's ``options``).
    initial_costate : array_like, shape (n_x,) or (k, n_x), optional
        Guess of lam(0) at the phase's start.
    nu : array_like, shape (n_h,), optional
        Guess of the phase's terminal multipliers.
    tf : float or array_like (k,), optional
        Guess of the phase's free duration [s].
    starts : int, default 1
        Multi-start count of the phase (see `solve_shooting`).
    seed : int or None, default 0
        Seed of the phase's random starts.
    singular_controls : dict[int, float], optional
        Affine channels held at a value during the phase.
    minimiser : callable, optional
        Problem-supplied minimiser of the phase's H (see `PMPSystem`).
    """

    method: ShootingMethod | None = None
    options: ShootingOptions | None = None
    initial_costate: ArrayLike | None = None
    nu: ArrayLike | None = None
    tf: ArrayLike | None = None
    starts: int = 1
    seed: int | None = 0
    singular_controls: dict[int, float] | None = None
    minimiser: Callable | None = None

    def __post_init__(self) -> None:
        if self.method is not None and not isinstance(
            self.method, (SingleShooting, IndirectMultipleShooting)
        ):
            raise ProblemDefinitionError(
                "PhaseSetup.method", "SingleShooting() or IndirectMultipleShooting()", self.method
            )
        if self.options is not None and not isinstance(self.options, ShootingOptions):
            raise ProblemDefinitionError("PhaseSetup.options", "a ShootingOptions", self.options)


@dataclass(frozen=True, kw_only=True, eq=False)
class MissionResult(SolveResult):
    """Result of `solve_mission`: phases solved in sequence with the state handoff.

    Attributes
    ----------
    phases : tuple of ShootingResult
        One per phase, each on its own clock starting at 0.
    phase_start_times : tuple of float
        Mission time [s] at which each phase starts (the first is 0).
    final_time : float
        Mission time [s] at the end of the last phase solved (the sum of the durations).
    trajectory : Trajectory
        The phases concatenated on the mission clock (the handoff instant appears twice;
        the costate jumps there because each phase has its own cost).
    """

    phases: tuple[ShootingResult, ...]
    phase_start_times: tuple[float, ...]
    final_time: float


def _phase_setups(problem: MultiPhaseProblem, phases) -> list[PhaseSetup]:
    n_ph = len(problem.phases)
    if phases is None:
        return [PhaseSetup() for _ in range(n_ph)]
    if isinstance(phases, (str, bytes)) or not isinstance(phases, Sequence):
        raise ProblemDefinitionError("phases", f"a sequence of {n_ph} PhaseSetup", phases)
    setups = [PhaseSetup() if p is None else p for p in phases]
    if len(setups) != n_ph or not all(isinstance(p, PhaseSetup) for p in setups):
        raise ProblemDefinitionError(
            "phases", f"{n_ph} PhaseSetup (or None)", [type(p).__name__ for p in phases]
        )
    return setups


def solve_mission(
    problem: MultiPhaseProblem,
    method: ShootingMethod | None = None,
    *,
    options: ShootingOptions | None = None,
    phases: Sequence[PhaseSetup | None] | None = None,
    time_limit: float | None = None,
) -> MissionResult:
    """Solve the phases of a `MultiPhaseProblem` in sequence with the state handoff.

    Phase ``k+1`` starts from the final state of phase ``k`` (its own ``initial_state`` is
    replaced) on a clock starting at zero; each phase is optimal for its own cost given the
    handoff. The mission stops at the first phase that fails (its result is kept).

    Parameters
    ----------
    problem : MultiPhaseProblem
    method : SingleShooting or IndirectMultipleShooting, default SingleShooting()
        Used for every phase whose `PhaseSetup` gives no ``method``.
    options : ShootingOptions, optional
        Used for every phase whose `PhaseSetup` gives no ``options`` (default
        ``ShootingOptions()``).
    phases : sequence of PhaseSetup or None, optional
        One per phase: its guesses, multi-start and, optionally, its own method and options.
    time_limit : float, optional
        Wall-time limit of the whole mission [s]: each phase runs with the time left (or its
        own ``options.time_limit`` if smaller); when it runs out the mission stops with
        `Status.TIME_LIMIT` and the phases solved so far.

    Returns
    -------
    MissionResult

    Raises
    ------
    ProblemDefinitionError
        Bad input, before any solve.
    """
    if not isinstance(problem, MultiPhaseProblem):
        raise ProblemDefinitionError("problem", "a MultiPhaseProblem", problem)
    n_ph = len(problem.phases)
    setups = _phase_setups(problem, phases)
    if options is not None and not isinstance(options, ShootingOptions):
        raise ProblemDefinitionError("options", "a ShootingOptions(...)", options)
    options = ShootingOptions() if options is None else options
    method = SingleShooting() if method is None else method
    deadline = Deadline(check_time_limit("time_limit", time_limit))
    t0 = _time.perf_counter()
    results, starts_at, clock = _solve_phases(problem, setups, method, options, deadline)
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
        cost=float(sum(c for c in costs if c is not None)) if ok and None not in costs else None,
        stats=SolverStats(
            backend="newton+solve_ivp (per phase)",
            raw_status=[r.stats.raw_status for r in results],
            iterations=sum(r.stats.iterations or 0 for r in results),
            wall_time=_time.perf_counter() - t0,
        ),
        detail=detail,
        phases=tuple(results),
        phase_start_times=tuple(starts_at),
        final_time=clock,
    )


def _solve_phases(
    problem: MultiPhaseProblem,
    setups: list[PhaseSetup],
    method: ShootingMethod,
    options: ShootingOptions,
    deadline: Deadline,
) -> tuple[list[ShootingResult], list[float], float]:
    """Each phase from the previous one's final state, until one fails or time runs out:
    the results, the mission time at which each started, and the mission time reached (the
    end of the last phase solved)."""
    results: list[ShootingResult] = []
    starts_at: list[float] = []
    x_handoff = problem.phases[0].initial_state
    clock = 0.0
    for k, phase in enumerate(problem.phases):
        ph = phase if k == 0 else phase.with_initial_state(x_handoff)
        setup = setups[k]
        opts = setup.options or options
        if deadline.limit is not None:
            if deadline.expired:
                break
            own = opts.time_limit
            left = deadline.remaining if own is None else min(own, deadline.remaining)
            opts = replace(opts, time_limit=left)
        res = solve_shooting(
            ph,
            setup.method or method,
            options=opts,
            initial_costate=setup.initial_costate,
            nu=setup.nu,
            tf=setup.tf,
            starts=setup.starts,
            seed=setup.seed,
            singular_controls=setup.singular_controls,
            minimiser=setup.minimiser,
        )
        results.append(res)
        starts_at.append(clock)
        if not res.success or res.trajectory is None:
            break
        clock += res.final_time
        x_handoff = res.trajectory.x[:, -1]
    return results, starts_at, float(clock)
