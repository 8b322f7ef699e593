"""Results of a direct solve: `DirectResult` and the NLP multipliers by named block.

Multiplier convention (CasADi / IPOPT): the NLP Lagrangian is
``J + sum_c lam_c^T c(z) + lam_z^T z`` for constraints ``c(z)`` (equalities or ``g <= 0``) and
variable bounds on ``z``. Hence ``lam_c = -dJ*/db`` for an equality ``c(z) = b``, a path
constraint multiplier is >= 0 where ``g = 0`` is active, and a bound multiplier is > 0 at an
active upper bound and < 0 at an active lower bound.

All multipliers are returned in the problem's own units: the nondimensional scaling used
inside the solver is undone (``lam = lam_scaled * s_J / s_c`` for a constraint scaled by
``1/s_c`` and an objective scaled by ``1/s_J``).

Relation to the PMP costate (library convention: minimisation, ``H = L + p^T f``,
``p(t) = dV/dx``): every defect is written in integrated form ("x_next - x - h * ..."), so a
defect multiplier approximates ``-p`` times the quadrature weight of its point. Each
transcription owns its exact-order map (`TranscriptionMethod.costate_map`, derivations in the
methods' docstrings); `DirectResult.costate_trajectory` applies it. ``initial``:
``lam_initial = -dJ*/dx0 = -p(0)``; ``terminal``: ``nu = lam_terminal`` in the transversality
``p(tf) = dphi/dx + (dh/dx)^T nu`` (stationarity of the Lagrangian in x(tf):
``dphi/dx + (dh/dx)^T lam_terminal + lam_last = 0`` with ``lam_last ~ -p(tf)``); ``path``: a
multiplier ``nu_j >= 0`` of ``g(x_j) <= 0`` makes the costate jump by ``-(dg/dx)^T nu_j`` at its
point (`DirectResult.path_impulses`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ocp.evaluation import path_impulses_on_grid
from ocp.result import SolveResult
from ocp.status import Status
from ocp.trajectory import Trajectory

if TYPE_CHECKING:
    from guidance.direct.transcription import DirectTranscription

__all__ = ["DirectResult", "IpoptAttempt", "MultiplierBlock", "Multipliers", "NlpPoint"]


@dataclass(frozen=True)
class IpoptAttempt:
    """One IPOPT run of a solve (the first, or a step of the fallback ladder).

    Attributes
    ----------
    stage : str
        ``"default"``, ``"mu_strategy=adaptive"``, ``"relaxed"``, ``"restart-from-relaxed"``
        (`IpoptOptions.fallback`) or ``"joint"`` (`guidance.direct.solve_joint`).
    status : Status
        The run's own status (`status_from_ipopt` of ``raw_status``).
    raw_status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations of the run.
    solver_time : float
        IPOPT's own wall time [s] (CasADi ``t_wall_total``).
    wall_time : float
        Wall time of the solver call [s].
    """

    stage: str
    status: Status
    raw_status: str
    iterations: int
    solver_time: float
    wall_time: float


@dataclass(frozen=True, eq=False)
class NlpPoint:
    """The NLP's primal-dual point in problem units, which a warm start reads back.

    `DirectTranscription.solve` with the result as ``guess`` restarts IPOPT from it
    when the structure is the same.

    Attributes
    ----------
    z : ndarray, shape (n_z,)
        Decision vector ``[X (column-major), U (column-major), tf if free]``.
    lam_g : ndarray, shape (n_g,)
        Constraint multipliers, blocks stacked in the order of `Multipliers`.
    lam_x : ndarray, shape (n_z,)
        Variable-bound multipliers.
    """

    z: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)
class MultiplierBlock:
    """Multipliers of one constraint block.

    Attributes
    ----------
    values : ndarray, shape (n_rows, n_points)
        One column per time point of the block.
    t : ndarray, shape (n_points,)
        Time [s] each column belongs to (midpoints, collocation points, nodes, tf, ...).
    description : str
        What the constraint is, in words and with its equation.
    """

    values: np.ndarray
    t: np.ndarray
    description: str = ""


@dataclass(frozen=True, eq=False)
class Multipliers:
    """NLP multipliers by block name (see the module docstring for signs and meaning).

    Block names: ``initial`` (x(0) = x0), ``defects`` (and ``defects_hermite`` for
    Hermite-Simpson), ``terminal`` (h(tf, x(tf)) = 0, when present), ``path`` (g <= 0, when
    present), ``control_bounds`` (box on the control variables), ``final_time_bounds`` (free tf).

    Parameters
    ----------
    blocks : dict of str to MultiplierBlock
        The blocks by name (``multipliers["defects"]`` reads one).
    """

    blocks: dict[str, MultiplierBlock] = field(default_factory=dict)

    def __getitem__(self, name: str) -> MultiplierBlock:
        return self.blocks[name]

    def __contains__(self, name: str) -> bool:
        return name in self.blocks

    def names(self) -> list[str]:
        """The block names, in the order the NLP builds them.

        Returns
        -------
        list of str
        """
        return list(self.blocks)


@dataclass(frozen=True, kw_only=True, eq=False)
class DirectResult(SolveResult):
    """The outcome of a direct transcription solve (the fields of `SolveResult`, and more).

    Attributes
    ----------
    multipliers : Multipliers
        NLP multipliers by named block, in problem units, with their time grids.
    final_time : float
        tf [s] (the optimised one for a free final time).
    transcription : DirectTranscription
        The `DirectTranscription` that produced it (for warm starts and re-solves).
    raw : NlpPoint or None
        The NLP's primal and dual vectors, used to warm-start a re-solve of the same
        structure.
    attempts : tuple of IpoptAttempt
        Every IPOPT run of the solve, in order (more than one after a fallback).
    """

    multipliers: Multipliers = field(default_factory=Multipliers)
    final_time: float = 0.0
    transcription: DirectTranscription | None = None
    raw: NlpPoint | None = None
    attempts: tuple[IpoptAttempt, ...] = ()

    def costate_trajectory(self) -> Trajectory:
        """The solution on its costate map's grid with the costate recovered from the duals.

        The grid is the method's own (`TranscriptionMethod.costate_map`: the mesh nodes for
        trapezoidal, Hermite-Simpson and multiple shooting, t0 and the collocation points for
        Radau), where the map has the method's ``costate_order``. Convention: minimisation,
        ``H = L + p^T f``, ``p = dV/dx``; at a path-constraint point, the value after its jump.

        Returns
        -------
        Trajectory
            ``t`` (M,), ``x`` (n_x, M), ``u`` (n_u, M) and ``costate`` (n_x, M) on that grid.

        Raises
        ------
        ValueError
            The result carries no trajectory.
        """
        traj, tr = self._solved()
        t, x, u, p = tr.method.costate_map(tr.problem, self)
        return Trajectory.labelled(traj, t=t, x=x, u=u, costate=p)

    def _solved(self) -> tuple[Trajectory, DirectTranscription]:
        """The trajectory and the transcription behind it (a result without them: ValueError)."""
        if self.trajectory is None or self.transcription is None:
            raise ValueError("this result carries no trajectory")
        return self.trajectory, self.transcription

    def path_impulses(self) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray]:
        """Costate impulses ``J_j = (dg/dx)^T nu_j`` of the path-constraint multipliers.

        In the NLP each path point j adds ``(dg/dx)^T nu_j`` to the stationarity in its state,
        so the discrete costate jumps by ``-J_j`` there (the direct adjoining of a state
        constraint). Returns the interior impulses ``(t_j, J_j)``, shapes (K,) and (n_x, K),
        and the sum of those at tf (n_x,), which belongs to the transversality condition.
        No path block: empty arrays.

        Returns
        -------
        interior : tuple of ndarray
            ``(t_j, J_j)``: times [s] (K,) and impulses (n_x, K) before tf.
        at_tf : ndarray, shape (n_x,)
            The sum of the impulses at tf.

        Raises
        ------
        ValueError
            No trajectory, or path multipliers not at points of the trajectory.
        """
        tr, transcription = self._solved()
        problem = transcription.problem
        n_x = problem.n_x
        if "path" not in self.multipliers or not problem.functions.g.size1_out(0):
            return (np.zeros(0), np.zeros((n_x, 0))), np.zeros(n_x)
        blk = self.multipliers["path"]
        scale = 1e-9 * max(1.0, tr.tf)
        idx = np.clip(np.searchsorted(tr.t, blk.t - 1e-3 * scale), 0, tr.t.size - 1)
        if not np.allclose(tr.t[idx], blk.t, rtol=0, atol=scale):
            raise ValueError("the path multipliers are not at points of the trajectory")
        J = path_impulses_on_grid(problem, tr, blk.values, idx)
        at_end = np.isclose(blk.t, tr.tf, rtol=0, atol=scale)
        inside = (blk.t > tr.t[0]) & ~at_end
        return (blk.t[inside], J[:, inside]), J[:, at_end].sum(axis=1)
