"""The indirect methods as `crosscheck.registry.Method` objects.

Each solves the PMP boundary-value problem; its costate is part of its answer, so none has a
dual map. Shooting and collocation need a start, and no costate is ever guessed by hand: with
no ``guess`` they start from a Hermite-Simpson solution's recovered duals on ``intervals``
(costate, nu, tf and the singular channels), as `crosscheck.crosscheck_ocp` does; a guess is
a direct result to start from. The registry imports this module when one of them is first
looked up (it sits above `crosscheck.pipeline`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from crosscheck._checked import costate_of
from crosscheck.arcs import solve_indirect_from_direct
from crosscheck.methods import _mesh, problem_size
from crosscheck.pipeline import direct_run, indirect_from_direct
from crosscheck.registry import METHODS, MIN_INTERVALS, Kind, Role
from indirect.mission import PhaseSetup, solve_mission
from indirect.pmp import PMPSystem
from indirect.riccati import solve_riccati
from ocp.errors import ProblemDefinitionError
from ocp.problem import MultiPhaseProblem, OptimalControlProblem
from ocp.tolerances import SINGULAR_DIRECT

__all__ = [
    "COLLOCATION",
    "Collocation",
    "MULTI_ARC",
    "MultiArc",
    "RICCATI",
    "Riccati",
    "SHOOTING",
    "Shooting",
]


@dataclass(frozen=True)
class Riccati:
    """The finite-horizon LQ sweep (`indirect.solve_riccati`), the continuous closed loop:
    its cost is the exact optimum V(0, x0). ``intervals`` samples it on N + 1 uniform
    instants (default: the sweep's own 400)."""

    name: str = "riccati"
    role: Role = Role.INDIRECT
    accepts: tuple[type, ...] = (OptimalControlProblem,)
    min_intervals: int = 1

    def options(self, *, max_iter: int | None = None, tol: float | None = None) -> None:
        """None: the sweep has no iterations and integrates to its own tolerances."""
        return None

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        grid = None
        if intervals is not None:
            grid = np.linspace(0.0, problem.final_time.tf, _mesh(intervals, self) + 1)
        return solve_riccati(problem, hold=False, t_grid=grid)

    def memory(self, problem, intervals=None) -> float:
        _, n_x, _ = problem_size(problem)
        return 8.0 * n_x * n_x * (400 if intervals is None else intervals) + 0.2 * 1024.0**3


@dataclass(frozen=True)
class _FromDirect:
    """Shooting or collocation started from a Hermite-Simpson solution's recovered duals."""

    name: str
    role: Role = Role.INDIRECT
    min_intervals: int = MIN_INTERVALS  # its Hermite-Simpson start is certified

    def options(self, *, max_iter: int | None = None, tol: float | None = None) -> None:
        """None: the start's IPOPT and the boundary-value solver's defaults."""
        return None

    def _start(self, problem, guess, intervals):
        if guess is not None:
            return guess
        return METHODS["hermite-simpson"].solve(problem, intervals=intervals)

    def memory(self, problem, intervals=None) -> float:
        # dominated by its Hermite-Simpson start on the same mesh
        return METHODS["hermite-simpson"].memory(problem, intervals)


@dataclass(frozen=True)
class Shooting(_FromDirect):
    """Indirect shooting (`indirect.solve_shooting`; a mission by phases, `solve_mission`)."""

    name: str = "shooting"
    accepts: tuple[type, ...] = (OptimalControlProblem, MultiPhaseProblem)

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        start = self._start(problem, guess, intervals)
        if not start.success:
            return start
        if isinstance(problem, MultiPhaseProblem):
            return _mission(problem, start)
        run, _ = indirect_from_direct(
            problem, Kind.BANG_BANG, direct_run(problem, start, start.method)
        )
        return run.result


@dataclass(frozen=True)
class Collocation(_FromDirect):
    """Indirect collocation (`indirect.solve_collocation`, SciPy ``solve_bvp``)."""

    name: str = "collocation"
    accepts: tuple[type, ...] = (OptimalControlProblem,)

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        if isinstance(problem, MultiPhaseProblem):
            raise ProblemDefinitionError("problem", "a single-phase problem for collocation",
                                         "a MultiPhaseProblem")  # fmt: skip
        start = self._start(problem, guess, intervals)
        if not start.success:
            return start
        run, _ = indirect_from_direct(
            problem, Kind.NONLINEAR, direct_run(problem, start, start.method)
        )
        return run.result


@dataclass(frozen=True)
class MultiArc(_FromDirect):
    """Multi-arc shooting on the arc structure read off a direct solution's duals
    (`crosscheck.solve_indirect_from_direct`): singular arcs and state constraints, the exact
    law on each arc, junction times and costate jumps as unknowns."""

    name: str = "multi-arc"
    accepts: tuple[type, ...] = (OptimalControlProblem,)

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        start = self._start(problem, guess, intervals)
        if not start.success:
            return start
        _, res = solve_indirect_from_direct(problem, start)
        return res


def _mission(problem: MultiPhaseProblem, start) -> Any:
    """Each phase shot from its own piece of the multi-phase direct solution."""
    setups = []
    for k, (phase, res) in enumerate(zip(problem.phases, start.phases)):
        x0 = problem.phases[0].initial_state if k == 0 else start.phases[k - 1].trajectory.x[:, -1]
        phase = phase.with_initial_state(x0)
        run = direct_run(phase, res, res.method)
        if run.trajectory is None:
            raise ProblemDefinitionError("start", "a solved multi-phase start", run.status)
        tr = run.trajectory
        lam = costate_of(tr, "start.trajectory")
        singular = PMPSystem(phase).singular_channels(tr.t, tr.x, lam, tol=SINGULAR_DIRECT)
        setups.append(PhaseSetup(
            initial_costate=lam[:, 0], nu=run.nu, tf=run.final_time,
            singular_controls={ch: float(np.median(tr.u[ch])) for ch in singular} or None,
        ))  # fmt: skip
    return solve_mission(problem, phases=setups)


RICCATI = Riccati()
SHOOTING = Shooting()
COLLOCATION = Collocation()
MULTI_ARC = MultiArc()
