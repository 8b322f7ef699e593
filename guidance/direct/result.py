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
``p(t) = dV/dx``). Every defect below is written in integrated form ("x_next - x - h * ..."),
so the defect multiplier approximates ``-p`` times the quadrature weight of its point:

* Trapezoidal: ``p(t_{k+1/2}) ~ -lam_defects[:, k]`` (interval midpoints).
* Hermite-Simpson: ``p(t_{k+1/2}) ~ -lam_defects[:, k]`` (Simpson defect, midpoints); the
  Hermite-interpolation defect's multipliers are O(h).
* Radau: ``p(t_{k,j}) ~ -lam_defects[:, kd+j] / w_j`` (collocation points, LGR weights w_j
  on the unit segment).
* Multiple shooting: ``p(t_{k+1}) ~ -lam_defects[:, k]`` (the node at each interval's end).
* ``initial``: ``lam_initial = -dJ*/dx0 = -p(0)``.
* ``terminal``: ``nu = lam_terminal`` in the transversality ``p(tf) = dphi/dx + (dh/dx)^T nu``
  (stationarity of the Lagrangian in x(tf): ``dphi/dx + (dh/dx)^T lam_terminal + lam_last = 0``
  with ``lam_last ~ -p(tf)``).

`DirectResult.costate_estimate` applies these maps; ``crosscheck`` holds the certified ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ocp.result import SolveResult
from ocp.trajectory import Trajectory

__all__ = ["DirectResult", "MultiplierBlock", "Multipliers"]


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
    """

    blocks: dict[str, MultiplierBlock] = field(default_factory=dict)

    def __getitem__(self, name: str) -> MultiplierBlock:
        return self.blocks[name]

    def __contains__(self, name: str) -> bool:
        return name in self.blocks

    def names(self) -> list[str]:
        return list(self.blocks)


@dataclass(frozen=True, kw_only=True, eq=False)
class DirectResult(SolveResult):
    """The outcome of a direct transcription solve.

    Attributes (beyond `SolveResult`)
    ---------------------------------
    multipliers : Multipliers
        NLP multipliers by named block, in problem units, with their time grids.
    final_time : float
        tf [s] (the optimised one for a free final time).
    transcription : object
        The `DirectTranscription` that produced it (for warm starts and re-solves).
    raw : dict
        Scaled primal and dual vectors as IPOPT returned them (``z``, ``lam_g``, ``lam_x``),
        used to warm-start a re-solve of the same structure.
    """

    multipliers: Multipliers = field(default_factory=Multipliers)
    final_time: float = 0.0
    transcription: object = None
    raw: dict = field(default_factory=dict)

    def costate_estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Costate estimate from the defect multipliers: ``(t, p)`` with p of shape (n_x, len(t)).

        Convention: minimisation, ``H = L + p^T f``, ``p = dV/dx`` (LQR: p = 2 S x). The map
        per method is in the module docstring; its accuracy is measured against the analytic
        LQR costate in ``tests/guidance/direct/test_multipliers.py``.
        """
        block = self.multipliers["defects"]
        weights = self.transcription.method._defect_weights()
        return block.t.copy(), -block.values / weights[None, :]

    def costate_trajectory(self) -> Trajectory:
        """The trajectory with a costate on its own grid (for warm-starting indirect methods).

        Interior values interpolate `costate_estimate` linearly; the end points use the exact
        multiplier relations where the defect grid does not reach them:
        ``p(0) = -lam_initial`` and ``p(tf) = dphi/dx + (dh/dx)^T lam_terminal`` (by AD).
        Convention: minimisation, ``H = L + p^T f``, ``p = dV/dx``.
        """
        tr = self.trajectory
        if tr is None:
            raise ValueError("this result carries no trajectory")
        t, p = self.costate_estimate()
        tf = tr.tf
        if t[0] > tr.t0:
            t = np.concatenate([[tr.t0], t])
            p = np.column_stack([-self.multipliers["initial"].values[:, 0], p])
        if t[-1] < tf:
            problem = self.transcription.problem
            pv = problem.parameter_values
            xN = tr.x[:, -1]
            x = problem.state
            grad_phi = ca.Function(
                "dphi",
                [problem.time, x, problem.parameters],
                [ca.gradient(problem.terminal_cost, x)],
            )
            pf = np.array(grad_phi(tf, xN, pv)).ravel()
            if "terminal" in self.multipliers:
                jac_h = ca.Function(
                    "dh",
                    [problem.time, x, problem.parameters],
                    [ca.jacobian(problem.terminal_expression, x)],
                )
                nu = self.multipliers["terminal"].values[:, 0]
                pf = pf + np.array(jac_h(tf, xN, pv)).T @ nu
            t = np.concatenate([t, [tf]])
            p = np.column_stack([p, pf])
        costate = np.vstack([np.interp(tr.t, t, row) for row in p])
        return replace(tr, costate=costate)
