"""Successive convexification in the crosscheck: its costate, its measured error, its reference.

An `guidance.convex.ScpResult` carries the costate of its last accepted convex subproblem
(the method owns that map: `guidance.convex.ScpResult`, derivation in its docstring). Shortly:
the subproblem linearises the RK4 discrete map ``x_{k+1} = F_k(x_k, u_k, u_{k+1}, sigma)``
about the reference, ``xi_{k+1} = A_k xi_k + Bm_k mu_k + Bp_k mu_{k+1} + d_k + nu_k``; at a
converged iterate the step, the defect d_k and the virtual control nu_k vanish, so the
subproblem's KKT system is the discrete problem's, and its dynamics duals are the discrete
adjoint ``y_k = A_{k+1}^T y_{k+1} + dl_{k+1}/dx`` of the order-q map. With the physical
Lagrangian ``J + sum_k y_k^T (F_k - x_{k+1}) + nu^T h(x_N)`` the envelope theorem gives
``p(t_{k+1}) = dJ*/dx_{k+1} = y_k``, ``p(0) = dJ*/dx0`` and ``p(tf) = dphi/dx + (dh/dx)^T nu``:
the library's convention (minimisation, ``H = L + p^T f``, ``p = dV/dx``). CVXPY scales these
(the subproblem is written in ``xi = Dx^-1 (x - xb)`` and ``J / s_J``), which the result undoes:
``p(t_{k+1}) = -s_J y~_k / Dx``, ``p(0) = -s_J y~_0 / Dx``, ``nu = s_J yh~ / s_h``.

This is the SOCP map of `crosscheck.convex.socp_costate` extended to the linearised dynamics:
LCVX's dynamics are already linear (``A_k``, ``B_k`` exact, no defect), so its duals are the
discrete costate directly; here the same map holds only at the fixed point of the iteration,
which is why the costate is read from the *last accepted* subproblem and is exact for the
discrete problem once the step and the virtual control vanish.

Measured errors. As for a direct transcription (`crosscheck.measure`), the same algorithm
solves the same problem on N/2 intervals, warm-started from the fine solution (cached per
result): its PMP residuals are the certificate's reference (`scp_reference`), and the
differences of cost, final time and costate are Richardson error estimates (`scp_errors`,
used by `crosscheck.compare`).

Path impulses. The subproblem adjoins the path constraints at the nodes, ``+ sum_k yg_k^T
g(x_k, u_k)`` (`ScpResult.path_multipliers`, physical units); stationarity in an interior
x_k then reads ``y_{k-1} = A_k^T y_k + dl_k/dx + (dg/dx)_k^T yg_k``, so the dual costate
``p(t_k) = y_{k-1}`` is the value *before* node k's constraint and the adjoint continued
from the right reaches ``p(t_k+) = p(t_k-) - J_k`` with ``J_k = (dg/dx)_k^T yg_k``: the
direct adjoining's costate jump, in the form the direct methods' path impulses take
(`guidance.direct.DirectResult.path_impulses`). `scp_costate` returns the impulses with the
nodal costate moved to the value after each jump (the library's convention at a jump, as
for p(0+) in `ScpResult`), so `crosscheck.jump_check`, the arc reader and the jump windows
of `crosscheck.compare` take an SCP solution as they take a direct one. No quadrature
weight enters: the node multiplier is already a discrete measure (the integral of the
continuous multiplier over the node's cell, FOH and ZOH alike: both impose g at the nodes);
a touch point's impulse is spread over the nodes around it, which the sum in
`crosscheck.compare_jumps` collects.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from crosscheck._checked import path_count
from crosscheck.certificate import ASYMPTOTIC, SAFETY, Reference
from crosscheck.comparison import (
    SolutionErrors,
    costate_gap,
    solution_jumps,
    switch_limited,
    switching_times,
)
from crosscheck.costate import RecoveredCostate, _has_control_corner
from crosscheck.measure import extremal_rate, richardson
from crosscheck.registry import MIN_INTERVALS
from crosscheck.residuals import pmp_residuals
from indirect.pmp import PMPSystem, pmp_system
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import path_impulses_on_grid
from ocp.problem import OptimalControlProblem

__all__ = [
    "coarse_scp",
    "scp_costate",
    "scp_errors",
    "scp_impulses",
    "scp_reference",
]

# Impulses whose total is below this fraction of max|p| are the solver's floor (`scp_impulses`)
_IMPULSE_FLOOR = 1e-6


def scp_costate(
    problem: OptimalControlProblem,
    result: Any,
    *,
    bang_bang: bool | None = None,
    pmp: PMPSystem | None = None,
    minimiser: Callable | None = None,
) -> RecoveredCostate:
    """An SCP result as a `crosscheck.RecoveredCostate` (its nodes, its dual costate and nu).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``result`` solved.
    result : guidance.convex.ScpResult
        With a costate (a subproblem was accepted).
    bang_bang : bool, optional
        Whether a control switches inside intervals, which makes every order 1 (default:
        whether H is affine in some control channel, read from ``pmp``), as for a direct
        solution (`crosscheck.recover_costate`).
    pmp, minimiser : optional
        The PMP system, or the control law to build it with, when the control set is not a box.

    Returns
    -------
    RecoveredCostate
        The SCP nodes with the costate from its duals (``H = L + p^T f``, ``p = dV/dx``), its
        ``nu`` and an `Accuracy` whose orders reflect ``bang_bang``.

    Raises
    ------
    ProblemDefinitionError
        When ``result`` has no trajectory or no costate.
    """
    tr = result.trajectory
    if tr is None or tr.costate is None:
        raise ProblemDefinitionError(
            "result", "an ScpResult with a costate (an accepted subproblem)", result.message
        )
    if bang_bang is None:
        if pmp is None:
            pmp = PMPSystem(problem, minimiser=minimiser) if minimiser else pmp_system(problem)
        bang_bang = bool(pmp.structure.affine_channels)
    acc = result.accuracy
    if bang_bang:
        acc = replace(acc, state_order=1.0, costate_order=1.0, control_order=1.0)
    elif _has_control_corner(problem, tr):
        acc = replace(acc, control_order=min(acc.control_order, 1.0))
    impulses = scp_impulses(problem, result)
    if impulses is not None:
        # p(t_k) = y_{k-1} is the value before node k's jump; the convention is after it
        k = np.searchsorted(tr.t, impulses[0])
        costate = tr.costate.copy()
        costate[:, k] -= impulses[1]
        tr = replace(tr, costate=costate)
    nu = np.asarray(result.nu, dtype=float)
    return RecoveredCostate(tr, nu, acc, impulses=impulses, result=result)


def scp_impulses(problem: OptimalControlProblem, result: Any):
    """The path-constraint impulses of an SCP solution, in the direct methods' form.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``result`` solved.
    result : guidance.convex.ScpResult
        With ``path_multipliers`` (n_g, N+1) from its last accepted subproblem.

    Returns
    -------
    (t_j, J_j) or None
        Interior nodes ``t_j`` (K,) among t_1 .. t_{N-1} [s] and ``J_j = (dg/dx)(t_j)^T yg_j``
        (n_x, K), with ``p(t_j+) - p(t_j-) = -J_j`` (module docstring); None without path
        constraints or multipliers. The smallest impulses, whose total is below 1e-6 of
        max|p| (the interior-point floor of inactive nodes), are left out. So are the nodes
        t_0 and t_N, as on the direct side: the constraint's multiplier at t_0 is part of
        ``dJ*/dx0`` (`ScpResult`: the costate there is p(0+)) and that at t_N is folded into
        nu (transversality).
    """
    yg = np.asarray(getattr(result, "path_multipliers", np.zeros((0, 0))), dtype=float)
    tr = result.trajectory
    n_g = path_count(problem)
    if tr is None or not n_g or yg.shape != (n_g, tr.t.size):
        return None
    J = path_impulses_on_grid(problem, tr, yg)[:, 1:-1]
    # the interior-point floor on inactive nodes (~1e-9 of max|p|) is no impulse: each would
    # split the certificate's Simpson quadrature at its node (`crosscheck.residuals`), which
    # cost the seed's flat landing a 250-fold larger costate residual. Left out: the smallest
    # impulses whose total moves no nodal costate by more than FLOOR x max|p|
    size = np.max(np.abs(J), axis=0)
    order = np.argsort(size)
    dropped = np.cumsum(size[order]) <= _IMPULSE_FLOOR * np.max(np.abs(tr.costate))
    keep = np.ones(size.size, bool)
    keep[order[dropped]] = False
    return tr.t[1:-1][keep], J[:, keep]


def coarse_scp(problem, result):
    """The same SCP algorithm on half the intervals, warm-started from ``result`` (cached).

    Returns None when the mesh cannot be halved (fewer than 4 intervals).
    """
    if "coarse" in result.derived:  # measured once per result, kept with it
        return result.derived["coarse"]
    # lazy: CVXPY (the SCP subproblems), only when an SCP result is measured
    from guidance.convex.scp.solver import SuccessiveConvexification

    opt = result.options
    if opt.intervals < MIN_INTERVALS:
        return None
    # from the fine solution: no tf scan (`SCvxOptions.tf_scan`), its local search alone
    coarse_opt = replace(opt, intervals=opt.intervals // 2, tf_scan=0)
    coarse = SuccessiveConvexification(problem, options=coarse_opt)
    out = coarse.solve(result.trajectory)
    result.derived["coarse"] = out
    return out


def scp_reference(problem, result, pmp):
    """The certificate's `Reference`: the PMP residuals of the N/2 solve (None if it fails)."""
    coarse = coarse_scp(problem, result)
    if coarse is None or not coarse.success or coarse.trajectory.costate is None:
        return None
    rec = scp_costate(problem, coarse, bang_bang=False, pmp=pmp)
    # with its impulses, as the fine solution is certified (and as `_direct_reference` does)
    res = pmp_residuals(problem, rec.trajectory, pmp, nu=rec.nu if rec.nu.size else None,
                        impulses=rec.impulses, step=coarse.accuracy.step)  # fmt: skip
    rate = extremal_rate(problem, rec.trajectory, pmp)
    label = f"N/2 = {coarse.options.intervals} intervals ({result.algorithm})"
    return Reference(res, coarse.accuracy.step, label, rate)


def scp_errors(problem, solution, pmp):
    """Measured relative errors (`crosscheck.comparison.SolutionErrors`) of an SCP solution.

    ``solution`` is the `RecoveredCostate` of `scp_costate`. Richardson against the N/2
    solve, ``|y_N - y_{N/2}| / (2^q - 1)`` (q from the solution's `Accuracy`; 0 when the
    coarse mesh does not resolve the extremal's fastest rate), plus the solver's floors: the
    cost to ``SAFETY x solver tolerance`` (Clarabel's tolerances and the iterate's measured
    violation), the costate and the switch times to ``SAFETY x sqrt(solver tolerance)`` (an
    interior-point dual stopped at tol). The costate difference leaves out both solutions'
    jump windows (`crosscheck.comparison.solution_jumps`, from the path impulses), as
    `crosscheck.comparison.solution_errors` does for a direct solution. With a bang-bang
    switch, the switch time's error is at least one interval (tf / N) and the costate's at
    least its largest change across one interval (`crosscheck.comparison.switch_limited`).
    """
    acc, res = solution.accuracy, solution.result
    coarse = coarse_scp(problem, res)
    inf = float("inf")
    if coarse is None or not coarse.success or coarse.trajectory.costate is None:
        why = "cannot halve the mesh" if coarse is None else coarse.status.name
        return SolutionErrors(inf, inf, inf, inf, f"{acc.method}: coarse solve failed ({why})")
    rec_c = scp_costate(problem, coarse, bang_bang=False, pmp=pmp)
    coarse_t = rec_c.trajectory
    q_x, q_p = acc.state_order, acc.costate_order
    if not coarse.accuracy.step * extremal_rate(problem, coarse_t, pmp) <= ASYMPTOTIC:
        q_x = q_p = 0.0  # not asymptotic: the difference itself is the estimate
    cost = richardson(res.cost, coarse.cost, 2.0, q_x) / max(abs(res.cost), 1e-300)
    tf = richardson(res.final_time, coarse.final_time, 2.0, q_x) / res.final_time
    # outside both solutions' jump windows, as for a direct solution (`solution_errors`): a
    # touch point moves within its interval from N to N/2, where the nodal costates sit on
    # different sides of the jump
    gaps = solution_jumps(problem, solution, pmp) + solution_jumps(problem, rec_c, pmp)
    costate = costate_gap(solution.trajectory, coarse_t, gaps) / max(2.0**q_p - 1.0, 1.0)
    sw_f = switching_times(problem, solution.trajectory, pmp)
    sw_c = switching_times(problem, coarse_t, pmp)
    if {k: len(v) for k, v in sw_f.items()} != {k: len(v) for k, v in sw_c.items()}:
        switch = inf
    else:
        gaps = [abs(a - b) for ch in sw_f for a, b in zip(sw_f[ch], sw_c[ch])]
        switch = max(gaps, default=0.0) / res.final_time / max(2.0**q_x - 1.0, 1.0)
    source = f"{acc.method}: Richardson against N/2 = {coarse.options.intervals} intervals"
    switch, costate, source = switch_limited(solution, sw_f, switch, costate, source)
    f_cost = SAFETY * acc.solver_tolerance
    f_p = SAFETY * math.sqrt(acc.solver_tolerance)
    return SolutionErrors(cost + f_cost, tf + f_cost, costate + f_p, switch + f_p,
                          source + " + solver floors")  # fmt: skip
