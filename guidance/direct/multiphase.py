"""Multi-phase problems solved directly: phases in sequence with a state handoff.

Semantics (those of `ocp.MultiPhaseProblem` and of the seed report's mission): phase k + 1
starts from the final state of phase k (the linkage ``x_{k+1}(0) = x_k(tf_k)``) and is optimal
for its own cost given that state; each phase's clock starts at zero. The mission cost is the
sum of the phase costs and the mission time the sum of the phase durations; the result reports
the phases on the mission clock (`MultiPhaseResult.phase_start_times`, ``final_time``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from guidance.direct.result import DirectResult
from ocp.problem import MultiPhaseProblem, OptimalControlProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

if TYPE_CHECKING:
    from guidance.direct.transcription import DirectTranscription

__all__ = ["MultiPhaseResult", "solve_phases"]


@dataclass(frozen=True, kw_only=True, eq=False)
class MultiPhaseResult(SolveResult):
    """Outcome of a sequential multi-phase solve (the fields of `SolveResult`, and more).

    Attributes
    ----------
    phases : tuple of DirectResult
        One result per phase that was attempted (a failed phase stops the sequence).
    final_time : float
        Mission time [s]: the end of the last phase attempted on the mission clock (the sum
        of the phase durations).
    phase_start_times : tuple of float
        Start of each attempted phase on the mission clock [s]: ``(0, tf_0, tf_0 + tf_1,
        ...)``; phase k spans ``[phase_start_times[k], phase_start_times[k] +
        phases[k].final_time]``.

    ``trajectory`` concatenates the phases on the mission clock (the handoff instant appears
    twice); ``cost`` is the sum of the phase costs.
    """

    phases: tuple[DirectResult, ...] = ()
    final_time: float = 0.0
    phase_start_times: tuple[float, ...] = ()


def _concatenate(results: Sequence[DirectResult], starts: Sequence[float]) -> Trajectory | None:
    """The phases on the mission clock (phase k shifted to ``starts[k]``)."""
    trajectories = [r.trajectory for r in results]
    if any(t is None for t in trajectories):
        return None
    return Trajectory.concatenate([t for t in trajectories if t is not None], starts=starts)


def solve_phases(
    problem: MultiPhaseProblem,
    transcribe: Callable[[OptimalControlProblem], DirectTranscription],
    guesses: Sequence[object] | None = None,
) -> MultiPhaseResult:
    """Solve the phases of ``problem`` in sequence.

    Parameters
    ----------
    problem : MultiPhaseProblem
        The phases; phase k + 1 starts from phase k's final state.
    transcribe : callable
        ``transcribe(phase_problem) -> DirectTranscription`` (cached builds make this cheap).
    guesses : sequence of (Trajectory or DirectResult or None), optional
        One initial guess per phase.

    Returns
    -------
    MultiPhaseResult
        A failed phase stops the sequence; its status is the mission's.
    """
    t0 = time.perf_counter()
    results: list[DirectResult] = []
    x_start = problem.phases[0].initial_state
    starts = list(guesses) if guesses is not None else [None] * len(problem.phases)
    for k, phase in enumerate(problem.phases):
        tr = transcribe(phase)
        res = tr.solve(initial_state=x_start, guess=starts[k])  # type: ignore[arg-type]
        results.append(res)
        if not res.success or res.trajectory is None:
            break
        x_start = res.trajectory.x[:, -1]
    failed = next((r for r in results if not r.success), None)
    status = failed.status if failed is not None else results[-1].status
    if failed is None and any(r.status is Status.SOLVED_INACCURATE for r in results):
        status = Status.SOLVED_INACCURATE
    costs = [r.cost for r in results]
    detail = "; ".join(f"phase {k}: {r.message}" for k, r in enumerate(results))
    stats = SolverStats(
        backend="ipopt",
        raw_status=[r.stats.raw_status for r in results],
        iterations=sum(r.stats.iterations or 0 for r in results),
        wall_time=time.perf_counter() - t0,
        solver_time=sum(r.stats.solver_time or 0.0 for r in results),
        build_time=sum(r.stats.build_time or 0.0 for r in results),
        extra={"phases_solved": len(results), "phase_costs": costs},
    )
    return _from_phases(problem, results, status, stats, detail)


def _from_phases(
    problem: MultiPhaseProblem,
    results: Sequence[DirectResult],
    status: Status,
    stats: SolverStats,
    detail: str,
) -> MultiPhaseResult:
    """The mission result of per-phase results: concatenated trajectory, summed cost and time."""
    costs = [r.cost for r in results]
    ends = np.cumsum([r.final_time for r in results])
    starts = (0.0, *(float(e) for e in ends[:-1]))
    return MultiPhaseResult(
        problem_name=problem.name,
        method=results[0].method,
        status=status,
        trajectory=_concatenate(results, starts),
        cost=None if any(c is None for c in costs) else float(sum(c or 0.0 for c in costs)),
        stats=stats,
        detail=detail,
        phases=tuple(results),
        final_time=float(ends[-1]),
        phase_start_times=starts,
    )
