"""The PMP residuals of a trajectory with a costate: what the certificate measures.

Every condition is evaluated with the Hamiltonian derived by AD (`indirect.PMPSystem`), library
convention ``H = L + p^T f``, and returned as a dimensionless relative number (0 on an exact
extremal). No tolerance is decided here: `crosscheck.certificate` compares these values with
tolerances measured from the solution's accuracy.

``costate_equation``
    ``p(t) - p(0) + integral_0^t dH/dx ds + sum_{t_j <= t} J_j = 0`` (the adjoint equation in
    integral form; composite Simpson on the trajectory's grid, so no derivative of sampled data
    is taken; ``J_j`` the path-constraint impulses), max over t, relative to max |p|, except
    at the nodes within one mesh interval of an isolated jump (`jump_windows`): a touch point
    lies somewhere inside an interval, and a nodal costate there is neither the value before
    the jump nor the one after. The integral form carries any error of the jump itself (a
    wrong size, a wrong direction) into every node after the window, where it is counted.
``control_minimality``
    ``H(t, x, u, p) - min_{v in U} H(t, x, v, p)`` at sampled nodes, relative to the scale of H,
    with the minimum found by `crosscheck.minimality` (dense sampling of U and a local NLP),
    never by the solver's own control law.
``stationarity``
    the box-KKT sign conditions of ``dH/du`` (zero inside the box, ``<= 0`` at an upper bound,
    ``>= 0`` at a lower one), relative to ``max(|dL/du| + |(df/du)^T p|)``.
``transversality``
    ``p(tf) = dphi/dx + (dh/dx)^T nu`` (nu least-squares when not given), relative to max |p|.
``free_time_hamiltonian``
    ``H(tf) + dphi/dt + nu^T dh/dt = 0`` for a free final time, relative to the scale of H.
``hamiltonian_constant``
    ``max H - min H`` along an autonomous problem's extremal, relative to the scale of H.
``feasibility_nodes``, ``feasibility_between``
    the largest relative violation of any constraint (initial state, control box, path,
    terminal, final time; `crosscheck.feasibility`) at the nodes, and between them on the
    trajectory's interpolant.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.integrate import cumulative_simpson

from crosscheck._checked import control_bounds, costate_of
from crosscheck.hamiltonian_minimum import minimality
from crosscheck.violations import feasibility
from indirect.pmp import PMPSystem
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["ACTIVE_BOUND", "JUMP_FLOOR", "Residuals", "jump_windows", "on_bounds", "pmp_residuals"]

# A control within this fraction of its box's span of a bound counts as on it: an interior-point
# NLP stopped at tol ~1e-8 leaves an active bound O(sqrt(tol)) away (1e-5 seen on a
# saturating Van der Pol control).
ACTIVE_BOUND = 1e-4
# An impulse below this fraction of max |p| gets no window: mislocated by a mesh step it moves a
# nodal costate by less than the certificate's costate floor (10 sqrt(tol) = 1e-4 at IPOPT's
# tol 1e-10), while the multipliers an interior-point method leaves on inactive constraints are
# ~1e-6 of it (1.5e-6 on the Mars landing, against 2e-2 at its glide-slope touch).
JUMP_FLOOR = 1e-4
# Smallest scale of a relative constraint violation, in the constraint's SI unit.
SCALE_FLOOR = 1.0

DESCRIPTIONS = {
    "costate_equation": "max_t |p(t) - p(0) + int_0^t dH/dx + sum J_j| / max|p|",
    "control_minimality": "max_t (H(u) - min_v H(v)) / scale(H)",
    "stationarity": "box-KKT residual of dH/du / max(|dL/du| + |f_u^T p|)",
    "transversality": "|p(tf) - dphi/dx - (dh/dx)^T nu| / max|p|",
    "free_time_hamiltonian": "|H(tf) + dphi/dt| / scale(H)",
    "hamiltonian_constant": "(max H - min H) / scale(H)",
    "feasibility_nodes": "max relative constraint violation at the nodes",
    "feasibility_between": "max relative constraint violation between the nodes",
}


@dataclass(frozen=True)
class Residuals:
    """The residual of each condition (relative), nu used, and the quadrature's own error.

    ``quadrature_error`` is a Richardson estimate of the costate equation's Simpson integral
    error (the cumulative integral on the grid against the same on every other node, / 15),
    relative to max |p|.
    """

    values: dict[str, float]
    nu: np.ndarray
    quadrature_error: float
    details: dict[str, str]


def _cumulative(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Cumulative integral of rows of y (rows, N) over t from t[0] (composite Simpson, O(h^4)).

    A repeated instant (a switch or phase boundary stored twice, with the values before and
    after) splits the grid into smooth pieces, each integrated on its own and chained.
    """
    out = np.zeros_like(y, dtype=float)
    cuts = np.concatenate([[0], np.nonzero(np.diff(t) == 0)[0] + 1, [t.size]])
    offset = np.zeros(y.shape[0])
    for a, b in zip(cuts[:-1], cuts[1:]):
        ts, ys = t[a:b], y[:, a:b]
        if ts.size >= 3:
            piece = cumulative_simpson(ys, x=ts, axis=-1, initial=0.0)
        elif ts.size == 2:
            piece = np.column_stack(
                [np.zeros(y.shape[0]), 0.5 * (ts[1] - ts[0]) * (ys[:, 0] + ys[:, 1])]
            )
        else:
            piece = np.zeros((y.shape[0], ts.size))
        out[:, a:b] = piece + offset[:, None]
        offset = out[:, b - 1]
    return out


def on_bounds(problem: OptimalControlProblem, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(at lower, at upper) masks of controls u (n_u, N), within ACTIVE_BOUND of the span.

    An infinite side never binds (the mask is False there whatever the tolerance).
    """
    lo, hi = (b[:, None] for b in control_bounds(problem))
    span = np.where(
        np.isfinite(hi - lo), hi - lo, np.maximum(np.abs(u).max(axis=1, keepdims=True), 1.0)
    )
    return u <= lo + ACTIVE_BOUND * span, u >= hi - ACTIVE_BOUND * span


def _impulse_sum(t: np.ndarray, impulses, n_x: int) -> np.ndarray:
    """Sum of the impulses at or before each node (p at a node is the value after it)."""
    t_j, J_j = np.asarray(impulses[0], float), np.asarray(impulses[1], float)
    order = np.argsort(t_j)
    cum = np.cumsum(J_j[:, order], axis=1)
    k = np.searchsorted(t_j[order] - 1e-12 * max(1.0, abs(t[-1])), t, side="right")
    return np.where(k > 0, cum[:, np.maximum(k - 1, 0)], np.zeros((n_x, 1)))


def jump_windows(t: np.ndarray, impulses, scale_p: float, step: float) -> list[tuple[float, float]]:
    """Time intervals around the costate's isolated jumps, where a nodal costate is mid-jump.

    Impulses above ``JUMP_FLOOR * scale_p`` at consecutive nodes form a cluster: one or two
    nodes are a touch point whose instant lies between them, a longer run a boundary arc
    (the multiplier is a measure spread along it, which the integral form follows) with its
    junctions at both ends. Each touch point, and each end of an arc, gets the window
    ``[t_first - step, t_last + step]`` (one mesh interval, ``step``, either side).
    """
    if impulses is None or not np.size(impulses[0]):
        return []
    t_j = np.asarray(impulses[0], float)
    big = np.max(np.abs(np.asarray(impulses[1], float)), axis=0) > JUMP_FLOOR * scale_p
    if not big.any():
        return []
    tol = 1e-9 * max(1.0, abs(t[-1]))
    k = np.unique(np.searchsorted(t, t_j[big] - tol))
    runs = np.split(k, np.nonzero(np.diff(k) > 1)[0] + 1)
    windows = []
    for run in runs:
        ends = [run] if run.size <= 2 else [run[:1], run[-1:]]
        windows += [(t[e[0]] - step, t[e[-1]] + step) for e in ends]
    return windows


def outside(t: np.ndarray, windows) -> np.ndarray:
    """Mask of the instants of ``t`` outside every window (closed intervals)."""
    keep = np.ones(t.size, bool)
    for a, b in windows:
        keep &= ~((t >= a) & (t <= b))
    return keep


def _costate_residual(problem, traj, pmp, Hx, impulses):
    """``p(t) - p(0) + int_0^t dH/dx + sum_{t_j <= t} J_j`` at the nodes.

    An impulse at a node makes dH/dx jump there: the node is doubled, with dH/dx at the value
    before the jump (``p + J``) ending the left piece, so that no Simpson panel straddles the
    jump. Returns the residual (n_x, N), the cumulative integral on the doubled grid, the grid
    and dH/dx on it (for the quadrature's own error estimate).
    """
    t, x, u, lam = traj.t, traj.x, traj.u, traj.costate
    pv = problem.parameter_values
    n_x = problem.n_x
    if impulses is None or not np.size(impulses[0]):
        integral = _cumulative(t, Hx)
        return lam - lam[:, :1] + integral, integral, t, Hx
    t_j, J_j = np.asarray(impulses[0], float), np.asarray(impulses[1], float)
    tol = 1e-9 * max(1.0, abs(t[-1]))
    at = np.searchsorted(t, t_j - tol)
    on_node = (at > 0) & (at < t.size - 1) & (np.abs(t[np.minimum(at, t.size - 1)] - t_j) <= tol)
    cols = np.unique(at[on_node])
    before = lam[:, cols].copy()
    for k, J in zip(at[on_node], J_j[:, on_node].T):
        before[:, np.searchsorted(cols, k)] += J
    Hx_before = evaluate_on_grid(pmp.Hx, t[cols], x[:, cols], u[:, cols], before, pv)[0]
    grid = np.insert(t, cols, t[cols])
    Hx_grid = np.insert(Hx, cols, Hx_before, axis=1) if cols.size else Hx
    integral = _cumulative(grid, Hx_grid)
    keep = np.ones(grid.size, bool)
    keep[cols + np.arange(cols.size)] = False  # drop the "before" copies
    residual = lam - lam[:, :1] + integral[:, keep] + _impulse_sum(t, impulses, n_x)
    return residual, integral, grid, Hx_grid


def _contact_impulses(problem, traj, pmp):
    """Costate impulses at the contacts of state path constraints, when none are supplied.

    A state constraint ``g(x) <= 0`` adjoined directly lets the costate jump where it is
    active, by ``p(t+) - p(t-) = -(dg/dx)^T nu`` with ``nu >= 0`` (direction and sign fixed by
    PMP, size free), as the LCVX duals of the glide slope give it. Like the terminal ``nu``,
    the sizes are estimated by nonnegative least squares on the costate equation's residual,
    at the interior nodes where a state-only path constraint is active (within 1e-6 of its
    scale); anything outside that cone stays in the residual. None when there is no contact.
    """
    from scipy.optimize import nnls

    g_expr = problem.path_constraints
    if not g_expr.shape[0]:
        return None
    state_only = [
        j for j in range(g_expr.shape[0]) if not ca.depends_on(g_expr[j], problem.control)
    ]
    if not state_only:
        return None
    t, x, u, lam = traj.t, traj.x, traj.u, traj.costate
    pv = problem.parameter_values
    g_rows = ca.vertcat(*[g_expr[j] for j in state_only])
    args = [problem.time, problem.state, problem.control, problem.parameters]
    g_fun = ca.Function("g_state", args, [g_rows])
    gx_fun = ca.Function("gx_T", args, [ca.jacobian(g_rows, problem.state).T])
    g = evaluate_on_grid(g_fun, t, x, u, pv)[0]
    scale = np.max(np.abs(g), axis=1, keepdims=True) + 1e-300
    active = np.abs(g) <= 1e-6 * scale
    active[:, [0, -1]] = False
    nodes = np.nonzero(active.any(axis=0))[0]
    if not nodes.size:
        return None
    # a discrete adjoint may carry the jump at the contact node or at the next one (its node
    # value then is the one before the jump): both are candidates
    nodes = np.unique(np.minimum(np.concatenate([nodes, nodes + 1]), t.size - 2))
    Hx = evaluate_on_grid(pmp.Hx, t, x, u, lam, pv)[0]
    base = lam - lam[:, :1] + _cumulative(t, Hx)
    n_x, n_g = problem.n_x, len(state_only)
    # columns: one per (contact node, constraint); the impulse counts from its node on
    A = np.zeros((n_x * t.size, nodes.size * n_g))
    G = {}
    for a, k in enumerate(nodes):
        G[k] = np.array(gx_fun(t[k], x[:, k], u[:, k], pv)).reshape(n_x, n_g, order="F")
        for j in range(n_g):
            col = np.zeros((n_x, t.size))
            col[:, k:] = G[k][:, j : j + 1]
            A[:, a * n_g + j] = col.ravel()
    nu, _ = nnls(A, -base.ravel())
    J = np.column_stack([G[k] @ nu[a * n_g : (a + 1) * n_g] for a, k in enumerate(nodes)])
    used = np.abs(J).max(axis=0) > 0
    return (t[nodes][used], J[:, used]) if used.any() else None


def _least_squares_nu(problem, pmp, tf, xf, pf):
    pv = problem.parameter_values
    args = [problem.time, problem.state, problem.parameters]
    hx = ca.Function("hx", args, [ca.jacobian(problem.terminal_expression, problem.state)])
    phix = ca.Function("phix", args, [ca.gradient(problem.terminal_cost, problem.state)])
    J = np.array(hx(tf, xf, pv))
    g = pf - np.array(phix(tf, xf, pv)).ravel()
    return np.linalg.lstsq(J.T, g, rcond=None)[0]


def pmp_residuals(
    problem: OptimalControlProblem,
    trajectory: Trajectory,
    pmp: PMPSystem,
    *,
    nu=None,
    impulses: tuple[np.ndarray, np.ndarray] | None = None,
    step: float | None = None,
    interpolant=None,
) -> Residuals:
    """Every PMP residual of ``trajectory`` (see the module docstring).

    ``step`` is the mesh interval [s] that sizes the windows around costate jumps (default:
    the largest node spacing of the trajectory's grid). ``interpolant`` (``t -> (x, u)``) is
    the method's between-node representation for ``feasibility_between`` (default linear).
    """
    t, x, u, lam = trajectory.t, trajectory.x, trajectory.u, costate_of(trajectory)
    pv = problem.parameter_values
    Hx = evaluate_on_grid(pmp.Hx, t, x, u, lam, pv)[0]
    Hu = evaluate_on_grid(pmp.Hu, t, x, u, lam, pv)[0]
    H = evaluate_on_grid(pmp.H, t, x, u, lam, pv)[0].ravel()
    L = evaluate_on_grid(problem.functions.L, t, x, u, pv)[0].ravel()
    f = evaluate_on_grid(problem.functions.f, t, x, u, pv)[0]
    scale_p = float(np.max(np.abs(lam))) + 1e-300
    scale_H = float(np.max(np.abs(L) + np.sum(np.abs(lam * f), axis=0))) + 1e-300
    # |dH/du| is measured against the size of its two parts, |dL/du| + |(df/du)^T p|, which
    # do not vanish at a stationary point (dH/du itself does).
    Lu = evaluate_on_grid(pmp.Lu, t, x, u, pv)[0]
    fu_p = evaluate_on_grid(pmp.fu_T_lam, t, x, u, lam, pv)[0]
    scale_Hu = float(np.max(np.abs(Lu) + np.abs(fu_p))) + 1e-300

    out: dict[str, float] = {}
    if impulses is None or not np.size(impulses[0]):
        impulses = _contact_impulses(problem, trajectory, pmp)
    residual, integral, grid, Hx_grid = _costate_residual(problem, trajectory, pmp, Hx, impulses)
    details: dict[str, str] = {}
    step = float(np.max(np.diff(t))) if step is None else step
    windows = jump_windows(t, impulses, scale_p, step)
    keep = outside(t, windows)
    out["costate_equation"] = float(np.max(np.abs(residual[:, keep]), initial=0.0)) / scale_p
    if windows:
        spans = ", ".join(f"[{a:.6g}, {b:.6g}]" for a, b in windows)
        details["costate_equation"] = (f"{np.count_nonzero(~keep)} nodes mid-jump left out, "
                                       f"t in {spans} s")  # fmt: skip
    err_q = 0.0
    if grid.size >= 7:
        idx = np.arange(0, grid.size, 2)  # Richardson: Simpson's error on h is (S_2h - S_h) / 15
        err_q = float(np.max(np.abs(integral[:, idx] - _cumulative(grid[idx], Hx_grid[:, idx]))))
        err_q /= 15.0 * scale_p
    mini = minimality(problem, trajectory)
    out["control_minimality"] = max(mini.gap, 0.0)
    details["control_minimality"] = mini.detail

    if "supplied" not in pmp.structure.kinds:  # not a box: control_minimality says it all
        # the nodes mid-jump are left out here too: their costate is on neither side of it
        out["stationarity"] = _stationarity(problem, pmp, u, Hu, keep) / scale_Hu
    nu_hat = _transversality(problem, pmp, t, x, lam, nu, out, scale_p, scale_H)
    if problem.is_autonomous:
        out["hamiltonian_constant"] = float(np.ptp(H)) / scale_H
    _feasibility(problem, trajectory, interpolant, out, details)
    return Residuals(out, np.asarray(nu_hat), err_q, details)


def _stationarity(problem, pmp: PMPSystem, u, Hu, keep) -> float:
    """max over nodes ``keep`` of the box KKT residual of dH/du (unscaled).

    On a bound only the sign that would push the control inward counts; on a bang-bang
    channel a node off both bounds straddles a switch and is no violation of the sign rule.
    """
    at_lo, at_hi = on_bounds(problem, u)
    kkt = np.where(at_hi, np.maximum(Hu, 0.0), np.where(at_lo, np.maximum(-Hu, 0.0), np.abs(Hu)))
    affine = list(pmp.structure.affine_channels)
    if affine:
        interior = ~(at_hi | at_lo)
        kkt[affine] = np.where(interior[affine], 0.0, kkt[affine])
    return float(np.max(kkt[:, keep], initial=0.0))


def _transversality(problem, pmp: PMPSystem, t, x, lam, nu, out, scale_p, scale_H):
    """Transversality (and free-time H(tf)) residuals into ``out``; returns the nu used
    (least squares on p(tf) when none is given)."""
    tf, xf, pf = float(t[-1]), x[:, -1], lam[:, -1]
    n_h = pmp.n_nu
    if nu is None and n_h:
        nu_hat = _least_squares_nu(problem, pmp, tf, xf, pf)
    else:
        nu_hat = np.zeros(n_h) if nu is None else np.asarray(nu, float).ravel()
    res = pmp.terminal_residual(tf, xf, pf, nu_hat)
    out["transversality"] = float(np.max(np.abs(res[n_h : n_h + problem.n_x]))) / scale_p
    if problem.final_time.is_free:
        out["free_time_hamiltonian"] = abs(float(res[-1])) / scale_H
    return nu_hat


def _feasibility(problem, trajectory, interpolant, out, details) -> None:
    """The worst relative path-constraint violation at the nodes and between them."""
    feas = feasibility(problem, trajectory, interpolant=interpolant)
    # A constraint on a state that stays near zero (a pitch angle held at 0) has a vanishing
    # natural scale, and its round-off would read as a 100 % violation: scales are floored at
    # one SI unit of the constraint.
    scale = {e.name: max(e.scale, SCALE_FLOOR) for e in feas.entries}
    nodes = {e.name: e.nodes / scale[e.name] for e in feas.entries}
    between = {e.name: e.between / scale[e.name] for e in feas.entries}
    for key, vals in (("feasibility_nodes", nodes), ("feasibility_between", between)):
        worst = max(vals, key=lambda name: vals[name], default=None)
        out[key] = vals[worst] if worst else 0.0
        if worst:
            e = next(e for e in feas.entries if e.name == worst)
            details[key] = f"worst: {worst} {vals[worst]:.2e} near t = {e.time:.6g} s"
