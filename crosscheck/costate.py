"""Costates from the multipliers of a direct solve: the dual-to-costate maps.

Library convention: minimisation, ``H = L + p^T f``, ``p(t) = dV/dx`` (LQR: p = 2 S x). The NLP
Lagrangian of `guidance.direct` is ``J + sum_c lam_c^T c(z)`` with every defect written in
integrated form, ``x_next - x - h * (...) = 0``, and multipliers returned in problem units
(its scaling undone). Each map below follows from the stationarity of that Lagrangian with
respect to the node states; all Jacobians come from CasADi AD.

Trapezoidal (defects ``x_{k+1} - x_k - h/2 (f_k + f_{k+1})``, cost ``h/2 sum (L_k + L_{k+1})``)
    Stationarity in x_k couples the two intervals around node k; its "left" half is
    ``l_k = lam_k + h/2 (f_x,k^T lam_k - L_x,k)`` and ``p(t_k) = -l_k`` (k < N),
    ``p(t_N) = -(lam_{N-1} - h/2 (f_x,N^T lam_{N-1} - L_x,N))``. Second order at the nodes.

Hermite-Simpson (Simpson defect multipliers ``mu_k``, Hermite defect multipliers ``eta_k``)
    The raw ``-mu_k`` is only a second-order estimate of p at the midpoints (the Hermite
    multipliers are O(h) and are left out). With the Hermite defect ``= Psi - Phi/2`` in terms
    of the Lobatto IIIA stage and step equations, stationarity in x_k gives
    ``p(t_k) = -[mu_k + eta_k/2 + h/6 (f_x,k^T mu_k - L_x,k) + h/8 f_x,k^T eta_k]`` (k < N) and
    ``p(t_N) = -[mu_{N-1} - eta_{N-1}/2 - h/6 (f_x,N^T mu_{N-1} - L_x,N) + h/8 f_x,N^T eta_{N-1}]``:
    fourth order at the nodes, the order of the states (measured in the tests against
    2 S(t) x(t)). Reference: W. W. Hager, "Runge-Kutta methods in optimal control and the
    transformed adjoint system", Numer. Math. 87, 2000 (Hermite-Simpson is Lobatto IIIA).

Radau (LGR collocation, weights w_j on the unit segment)
    ``p(t_{k,j}) = -lam_{k,j} / (h w_j)`` scaled as `guidance.direct` returns it
    (``-lam / w_j``), at the collocation points; p(0) from the initial-condition multiplier.
    Order = degree at the points (measured).

Multiple shooting (defects ``x_{k+1} - Phi_h(x_k, u_k)``)
    ``p(t_{k+1}) = -lam_k``: the multiplier of a step is the costate at its end node; p(0) from
    the initial-condition multiplier. Order of the integrator (RK4: 4).

Initial condition ``x_0 - x0 = 0``: ``p(0) = -lam_initial``. Terminal manifold ``h = 0``:
``nu = +lam_terminal`` in ``p(tf) = dphi/dx + (dh/dx)^T nu``: stationarity in x_N reads
``dphi/dx + (last defect terms) + (dh/dx)^T lam_terminal = 0`` and the last defect terms are
``-p(t_N)`` by the maps above. (The raw block's docstring in `guidance.direct.result` had the
opposite sign; the certificate's transversality check is what caught it.)

A solution with a bang-bang control switching inside an interval is only first-order
accurate whatever the transcription: `orders` is then (1, 1) (see ``bang_bang``).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from crosscheck.certificate import on_bounds
from indirect import pmp_system
from ocp.errors import ProblemDefinitionError
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["RecoveredCostate", "recover_costate", "orders"]


@dataclass(frozen=True)
class RecoveredCostate:
    """A direct solution's trajectory with the costate recovered, its nu and its orders.

    ``order`` is the order of the recovered costate at its grid; ``control_order`` that of the
    controls there as seen by the pointwise PMP conditions (the NLP makes each node control
    stationary against a local average of the multipliers, which agrees with the node costate
    only to this order; multiple shooting holds the control over each interval).
    """

    trajectory: Trajectory
    nu: np.ndarray
    order: float
    control_order: float
    method: str
    step: float
    impulses: tuple[np.ndarray, np.ndarray] | None = None


def orders(method, *, bang_bang: bool = False) -> tuple[float, float]:
    """(costate order, control order) of a transcription object's recovered solution.

    Costate orders measured in the tests against 2 S(t) x(t): Trapezoidal 2, Hermite-Simpson
    4 (with the map above; 2 from the raw multipliers), Radau = degree, multiple shooting 4.
    """
    if bang_bang:
        return (1.0, 1.0)
    kind = type(method).__name__
    degree = float(getattr(method, "degree", 3))
    return {
        "Trapezoidal": (2.0, 1.0),
        "HermiteSimpson": (4.0, 2.0),
        "Radau": (degree, degree),
        "MultipleShooting": (4.0, 1.0),
    }[kind]


def _jacobians(problem: OptimalControlProblem):
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    fx = ca.Function("fx_T", [t, x, u, p], [ca.jacobian(problem.dynamics, x).T])
    Lx = ca.Function("Lx", [t, x, u, p], [ca.gradient(problem.running_cost, x)])
    return fx, Lx


def _on_nodes(fun, t, x, u, pv) -> np.ndarray:
    """fun evaluated at each node, shape (N, rows, cols)."""
    out = fun.map(t.size)(t[None, :], x, u, np.repeat(pv.reshape(-1, 1), t.size, axis=1))
    arr = np.array(out)
    rows = fun.size1_out(0)
    return arr.reshape(rows, t.size, -1).transpose(1, 0, 2)  # blocks [F_0, F_1, ...] side by side


def recover_costate(
    problem: OptimalControlProblem, result, *, bang_bang: bool | None = None
) -> RecoveredCostate:
    """The costate of a `guidance.direct` result, on the grid where the map is exact-order.

    Returns the solution resampled to that grid (nodes for Trapezoidal, Hermite-Simpson and
    multiple shooting; t0 and the collocation points for Radau) with ``costate`` filled in.
    """
    method = getattr(getattr(result, "transcription", None), "method", None)
    if method is None or not hasattr(result, "multipliers"):
        raise ProblemDefinitionError("result", "a guidance.direct DirectResult", type(result))
    kind = type(method).__name__
    mult = result.multipliers
    tr = result.trajectory
    pv = problem.parameter_values
    lam = mult["defects"].values
    p0 = -mult["initial"].values[:, 0]
    N = lam.shape[1] if kind != "Radau" else None
    if kind in ("Trapezoidal", "HermiteSimpson"):
        step = 2 if kind == "HermiteSimpson" else 1
        t, x, u = tr.t[::step], tr.x[:, ::step], tr.u[:, ::step]
        h = np.diff(t)
        fx_T, Lx = _jacobians(problem)
        FX = _on_nodes(fx_T, t, x, u, pv)  # (N+1, n, n): f_x^T at each node
        LX = _on_nodes(Lx, t, x, u, pv)[:, :, 0]  # (N+1, n)
        P = np.zeros((problem.n_x, t.size))
        c = 0.5 if kind == "Trapezoidal" else 1.0 / 6.0
        eta = mult["defects_hermite"].values if kind == "HermiteSimpson" else np.zeros_like(lam)
        for k in range(N):
            P[:, k] = -(lam[:, k] + eta[:, k] / 2 + c * h[k] * (FX[k] @ lam[:, k] - LX[k])
                        + h[k] / 8 * (FX[k] @ eta[:, k]) * (kind == "HermiteSimpson"))  # fmt: skip
        k = N - 1
        P[:, N] = -(lam[:, k] - eta[:, k] / 2 - c * h[k] * (FX[N] @ lam[:, k] - LX[N])
                    + h[k] / 8 * (FX[N] @ eta[:, k]) * (kind == "HermiteSimpson"))  # fmt: skip
    elif kind == "Radau":
        t_c, p_c = result.costate_estimate()
        t, x, u = tr.t, tr.x, tr.u
        if t.size != t_c.size + 1 or not np.allclose(t[1:], t_c):
            raise ProblemDefinitionError("result.trajectory", "t0 plus the Radau points", t.size)
        P = np.column_stack([p0, p_c])
    elif kind == "MultipleShooting":
        t, x, u = tr.t, tr.x, tr.u
        P = np.column_stack([p0, -lam])
    else:
        raise ProblemDefinitionError("result.transcription.method", "a known transcription", kind)
    traj = Trajectory.labelled(tr, t=t, x=x, u=u, costate=P)
    nu = mult["terminal"].values[:, 0] if "terminal" in mult else np.zeros(0)
    impulses = None
    if "path" in mult and problem.path_constraints.shape[0]:
        impulses, terminal_push = _path_impulses(problem, result)
        if np.any(terminal_push) and nu.size:
            # a path constraint active at tf (the ground at touchdown) pushes p(tf) along its
            # gradient; where that lies in the span of dh/dx it is part of the manifold
            # multiplier, which the least-squares fold below makes explicit
            hx = ca.Function("hx", [problem.time, problem.state, problem.parameters],
                             [ca.jacobian(problem.terminal_expression, problem.state)])  # fmt: skip
            Hx = np.array(hx(tr.tf, tr.x[:, -1], pv))
            nu = np.linalg.lstsq(Hx.T, Hx.T @ nu + terminal_push, rcond=None)[0]
        if kind == "MultipleShooting":
            # -lam_k is the costate just before node k+1's path impulse; the certificate
            # reads node values as just after it (p+ = p- - J), as the collocation maps give
            t_j, J_j = impulses
            k = np.searchsorted(traj.t, t_j)
            P = traj.costate.copy()
            np.subtract.at(P.T, k, J_j.T)
            traj = Trajectory.labelled(tr, t=t, x=x, u=u, costate=P)
    step = float(result.final_time) / method.intervals
    if bang_bang is None:  # H affine in some control: a switch may fall inside an interval
        bang_bang = bool(pmp_system(problem).structure.affine_channels)
    name = getattr(method, "name", kind)
    order, control_order = orders(method, bang_bang=bang_bang)
    if _has_control_corner(problem, traj):
        # a control that saturates on part of the horizon has a corner where it leaves the
        # bound: the nodes around it resolve the control only to first order
        control_order = min(control_order, 1.0)
    return RecoveredCostate(traj, nu, order, control_order, name, step, impulses=impulses)


def _has_control_corner(problem: OptimalControlProblem, traj: Trajectory) -> bool:
    """True when some control sits on a bound at some nodes and inside the box at others."""
    at_lo, at_hi = on_bounds(problem, traj.u)
    on = at_lo | at_hi
    return bool(np.any(on.any(axis=1) & ~on.all(axis=1)))


def _path_impulses(problem: OptimalControlProblem, result):
    """Costate impulses ``(dg/dx)^T nu_j`` of the path-constraint multipliers.

    In the NLP each path point j adds ``(dg/dx)^T nu_j`` to the stationarity in its state, so
    the discrete costate jumps by ``-(dg/dx)^T nu_j`` there (the direct adjoining of a state
    constraint). Returns the interior impulses ``(t_j, J_j)`` for the certificate's costate
    equation, and the one at tf, which belongs to the transversality condition.
    """
    tr, blk = result.trajectory, result.multipliers["path"]
    idx = np.searchsorted(tr.t, blk.t - 1e-12 * max(1.0, tr.tf))
    idx = np.clip(idx, 0, tr.t.size - 1)
    if not np.allclose(tr.t[idx], blk.t, rtol=0, atol=1e-9 * max(1.0, tr.tf)):
        raise ProblemDefinitionError(
            "result.multipliers['path'].t", "points of the trajectory", blk.t
        )
    gx_T = ca.Function("gx_T", [problem.time, problem.state, problem.control, problem.parameters],
                       [ca.jacobian(problem.path_constraints, problem.state).T])  # fmt: skip
    G = _on_nodes(gx_T, tr.t[idx], tr.x[:, idx], tr.u[:, idx], problem.parameter_values)
    J = np.einsum("kij,jk->ik", G, blk.values)  # (n_x, points)
    at_end = np.isclose(blk.t, tr.tf, rtol=0, atol=1e-9 * max(1.0, tr.tf))
    inside = (blk.t > tr.t[0]) & ~at_end
    return (blk.t[inside], J[:, inside]), J[:, at_end].sum(axis=1)
