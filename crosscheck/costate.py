"""Costates from the multipliers of a direct solve: one recovery path, owned by the method.

Library convention: minimisation, ``H = L + p^T f``, ``p(t) = dV/dx`` (LQR: p = 2 S x). Each
transcription owns its dual-to-costate map (`guidance.direct.TranscriptionMethod.costate_map`,
with the derivation in each method's docstring); `recover_costate` calls it, then adds what
the certificate needs beyond the costate: the terminal multipliers ``nu``, the costate
impulses of the path constraints, and the accuracy of the recovered solution.

Initial condition ``x_0 - x0 = 0``: ``p(0) = -lam_initial``. Terminal manifold ``h = 0``:
``nu = +lam_terminal`` in ``p(tf) = dphi/dx + (dh/dx)^T nu``: stationarity in x_N reads
``dphi/dx + (last defect terms) + (dh/dx)^T lam_terminal = 0`` and the last defect terms are
``-p(t_N)`` by the maps.

A solution with a bang-bang control switching inside an interval is only first-order
accurate whatever the transcription; a control that leaves a bound has a corner that the
nodes resolve only to first order. The recovered `Accuracy` says so.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from crosscheck._checked import path_count
from crosscheck._owner import method_of
from crosscheck.residuals import on_bounds
from guidance.direct import DirectResult
from indirect.pmp import PMPSystem, pmp_system
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["RecoveredCostate", "recover_costate", "transcription_costate"]


@dataclass(frozen=True)
class RecoveredCostate:
    """A direct solution's trajectory with the costate recovered, its nu and its accuracy.

    ``accuracy.costate_order`` is the order of the recovered costate at its grid;
    ``accuracy.control_order`` that of the controls there as seen by the pointwise PMP
    conditions. ``impulses`` are the interior path-constraint jumps ``(t_j, J_j)``
    (``p(t_j+) - p(t_j-) = -J_j``); the costate at such a point is the value after the jump.
    ``result`` is the direct result it came from (for re-solves that measure its error).

    Parameters
    ----------
    trajectory : Trajectory
        The solution with ``costate`` (n_x, N) on the costate map's grid: minimisation,
        ``H = L + p^T f``, ``p = dV/dx``.
    nu : ndarray, shape (n_h,)
        The terminal-manifold multipliers (``p(tf) = dphi/dx + (dh/dx)^T nu``).
    accuracy : Accuracy
        As above.
    impulses : tuple of ndarray, optional
        ``(t_j, J_j)``, shapes (K,) and (n_x, K); None without path constraints.
    result : DirectResult or ScpResult, optional
        As above.
    """

    trajectory: Trajectory
    nu: np.ndarray
    accuracy: Accuracy
    impulses: tuple[np.ndarray, np.ndarray] | None = None
    # the DirectResult (or SCP result) it came from, read by attribute
    result: Any = None

    @property
    def method(self) -> str:
        return self.accuracy.method


def recover_costate(
    problem: OptimalControlProblem,
    result: Any,
    *,
    bang_bang: bool | None = None,
    pmp: PMPSystem | None = None,
    minimiser: Callable | None = None,
) -> RecoveredCostate:
    """The costate of a direct result, by the dual map of the method that produced it.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``result`` solved.
    result : guidance.direct.DirectResult, guidance.convex.ScpResult or RecoveredCostate
        A result of a direct method (`crosscheck.methods.method_of` finds its owner: a
        transcription's `costate_map`, SCP's last-subproblem duals, or a user's registered
        method); a `RecoveredCostate` is returned as it is.
    bang_bang : bool, optional
        Whether a control switches inside intervals (orders drop to 1). Default: whether H is
        affine in some control channel, read from ``pmp``.
    pmp : PMPSystem, optional
        The PMP system of the problem (needed when its control set is not a box).
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u``, to build ``pmp`` when it is not given.

    Returns
    -------
    RecoveredCostate
        The solution on the map's grid with ``costate`` filled (minimisation,
        ``H = L + p^T f``, ``p = dV/dx``), nu, the path impulses and the accuracy.

    Raises
    ------
    ProblemDefinitionError
        When no registered direct method owns ``result``.
    """
    if isinstance(result, RecoveredCostate):
        return result
    owner = method_of(result)
    if owner is None:
        raise ProblemDefinitionError(
            "result", "a result of a direct method (crosscheck.registry.METHODS)", type(result)
        )
    return owner.costate(problem, result, bang_bang=bang_bang, pmp=pmp, minimiser=minimiser)


def transcription_costate(
    problem: OptimalControlProblem,
    result: Any,
    *,
    bang_bang: bool | None = None,
    pmp: PMPSystem | None = None,
    minimiser: Callable | None = None,
) -> RecoveredCostate:
    """The costate of a `guidance.direct` result, on the grid where its map is exact-order.

    Parameters
    ----------
    problem : OptimalControlProblem
    result : guidance.direct.DirectResult
        A transcription's result (`recover_costate` dispatches any direct result here or to
        its own method's map).
    bang_bang : bool, optional
        Whether a control switches inside intervals (orders drop to 1). Default: whether H is
        affine in some control channel, read from ``pmp``.
    pmp : PMPSystem, optional
        The PMP system of the problem (needed when its control set is not a box).
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u``, to build ``pmp`` when it is not given.

    Returns
    -------
    RecoveredCostate
        The solution resampled to the map's grid (nodes for trapezoidal, Hermite-Simpson and
        multiple shooting; t0 and the collocation points for Radau) with ``costate`` filled.
    """
    if not isinstance(result, DirectResult) or result.transcription is None:
        raise ProblemDefinitionError("result", "a guidance.direct DirectResult", type(result))
    method = result.transcription.method
    if result.trajectory is None:
        raise ProblemDefinitionError("result.trajectory", "a solved direct result", None)
    traj = result.costate_trajectory()
    mult = result.multipliers
    nu = mult["terminal"].values[:, 0] if "terminal" in mult else np.zeros(0)
    impulses = None
    if "path" in mult and path_count(problem):
        impulses, terminal_push = result.path_impulses()
        if np.any(terminal_push) and nu.size:
            # a path constraint active at tf (the ground at touchdown) pushes p(tf) along its
            # gradient; where that lies in the span of dh/dx it is part of the manifold
            # multiplier, which the least-squares fold below makes explicit
            tr = result.trajectory
            hx = ca.Function("hx", [problem.time, problem.state, problem.parameters],
                             [ca.jacobian(problem.terminal_expression, problem.state)])  # fmt: skip
            Hx = np.array(hx(tr.tf, tr.x[:, -1], problem.parameter_values))
            nu = np.linalg.lstsq(Hx.T, Hx.T @ nu + terminal_push, rcond=None)[0]
    if bang_bang is None:  # H affine in some control: a switch may fall inside an interval
        if pmp is None:
            pmp = PMPSystem(problem, minimiser=minimiser) if minimiser else pmp_system(problem)
        bang_bang = bool(pmp.structure.affine_channels)
    acc = result.accuracy or method.accuracy(result.final_time, 1e-8)
    if bang_bang:
        acc = replace(acc, state_order=1.0, costate_order=1.0, control_order=1.0)
    elif _has_control_corner(problem, traj):
        # a control that saturates on part of the horizon has a corner where it leaves the
        # bound: the nodes around it resolve the control only to first order
        acc = replace(acc, control_order=min(acc.control_order, 1.0))
    return RecoveredCostate(traj, nu, acc, impulses=impulses, result=result)


def _has_control_corner(problem: OptimalControlProblem, traj: Trajectory) -> bool:
    """True when some control sits on a bound at some nodes and inside the box at others."""
    at_lo, at_hi = on_bounds(problem, traj.u)
    on = at_lo | at_hi
    return bool(np.any(on.any(axis=1) & ~on.all(axis=1)))
