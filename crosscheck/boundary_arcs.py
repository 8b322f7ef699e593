"""The costate of a direct solution on a boundary arc of a higher-order state constraint.

On a boundary arc of a constraint of order ``q >= 2`` (Bryson-Denham's ``x <= l``:
``g'' = u``) the direct solution's path multipliers are IPOPT's discrete measure of the
constraint, and the pointwise costate read off them (`crosscheck.recover_costate`) does not
converge there: against the exact multi-arc costate (p1 = 0 on the arc) Radau's gap is
1.7e-4, 2.5e-4 and 5.6e-4 at N = 50, 100 and 200 (Hermite-Simpson's 8.7e-5, 2.0e-5, 3.1e-4),
while off the arc it is 2-8e-5 (1-11e-5). A tolerance measured from the change
between N and N/2 assumes convergence, so it cannot judge those points. What does converge,
and is checked elsewhere, is the measure's effect: the jump multipliers summed around each
junction (`crosscheck.jump_check`) and the costate on the free arcs after it, which carries
every impulse.

`compare_on_free_arcs` therefore compares the costates outside the order >= 2 boundary arcs
(plus the junction windows `crosscheck.compare_multiarc` already leaves out), with the
tolerance measured the same way, and reports the gap on those arcs as a separate check,
``costate_on_boundary_arcs``, INCONCLUSIVE with the reason. Order-1 boundary arcs (the
multiplier is a function there; the glide slope of a landing) are compared as before.

References
----------
R. F. Hartl, S. P. Sethi, R. G. Vickson, "A survey of the maximum principles for optimal
control problems with state constraints", SIAM Review 37 (1995) 181-218 (direct adjoining:
the multiplier of a state constraint is a measure; for q >= 2 it has atoms at the junctions).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from crosscheck._checked import solved
from crosscheck.arcs import _coarse_costate, _cuts, compare_multiarc
from crosscheck.certificate import SAFETY, Check
from crosscheck.comparison import costate_gap
from crosscheck.measure import MARGIN, richardson
from indirect.pmp import pmp_system
from indirect.state_constraints import constraint_order

if TYPE_CHECKING:
    from crosscheck.costate import RecoveredCostate
    from indirect.multiarc import MultiArcResult
    from indirect.pmp import PMPSystem
    from ocp.problem import OptimalControlProblem
    from ocp.trajectory import Trajectory

__all__ = ["compare_on_free_arcs", "high_order_boundary_arcs"]

#: Constraint order from which a boundary arc's pointwise costate is not compared
HIGH_ORDER = 2


def high_order_boundary_arcs(
    problem: OptimalControlProblem, result: MultiArcResult
) -> tuple[tuple[float, float, int, int], ...]:
    """The boundary arcs of ``result`` whose constraint has order >= 2 (by AD).

    Returns ``((t_entry, t_exit, constraint, order), ...)`` [s] on ``result``'s clock, from
    its solved structure (`indirect.constraint_order`).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``result`` solved.
    result : MultiArcResult
        Its ``structure`` holds the solved arcs.

    Returns
    -------
    tuple of (float, float, int, int)
        Entry and exit times [s], the constraint index and its order, per arc.
    """
    out = []
    for arc in result.structure.arcs:
        if arc.constraint is None:
            continue
        order = constraint_order(problem, arc.constraint).order
        if order >= HIGH_ORDER:
            out.append((float(arc.t_start), float(arc.t_end), int(arc.constraint), order))
    return tuple(out)


def _gaps(cuts, arcs, window: float, t0: float, span: float) -> list[tuple[float, float]]:
    """Normalised windows: ``window`` [s] around each cut, and each arc widened by it."""
    spans = [(tc - window, tc + window) for tc in cuts] + [(a - window, b + window)
                                                           for a, b in arcs]  # fmt: skip
    return [((a - t0) / span, (b - t0) / span) for a, b in spans]


def _gap_outside(ref: Trajectory, traj: Trajectory, cuts, arcs, window: float) -> float:
    """`crosscheck.comparison.costate_gap` of ``traj`` against ``ref`` outside the windows
    (cuts, arcs and ``window`` in seconds on ``ref``'s clock)."""
    return costate_gap(ref, traj, _gaps(cuts, arcs, window, ref.t[0], ref.tf - ref.t[0]))


def _gap_on_arcs(ref: Trajectory, traj: Trajectory, arcs, window: float) -> float:
    """``max |p - p_ref|`` on ``traj``'s points inside the arcs (``window`` clear of their
    ends, seconds on ``ref``'s clock), relative to ``max |p_ref|`` over the whole solution."""
    scale = ref.tf / traj.tf
    t_ref = traj.t * scale
    inside = np.zeros(traj.t.size, dtype=bool)
    for a, b in arcs:
        inside |= (t_ref > a + window) & (t_ref < b - window)
    if not inside.any() or ref.costate is None or traj.costate is None:
        return 0.0
    p_ref = np.asarray(ref.costate_at(t_ref[inside]))
    return float(np.max(np.abs(traj.costate[:, inside] - p_ref)) / np.max(np.abs(ref.costate)))


def _measured_error(problem, recovered, ref, cuts, arcs, pmp) -> tuple[float | None, float]:
    """The direct costate's relative error outside the windows: its change from the N/2 solve
    there (Richardson at the costate order; the difference itself when the coarse mesh is not
    asymptotic) + ``SAFETY sqrt(tol)``; and the change on the arcs. None: no N/2 solve."""
    measured = _coarse_costate(problem, recovered, pmp)
    if measured is None:
        return None, float("nan")
    (tr_c, q), fine, acc = measured, recovered.trajectory, recovered.accuracy
    # windows on the fine solution's clock (the multi-arc times scaled by the tf ratio)
    r = fine.tf / ref.tf
    cuts_f, arcs_f = [c * r for c in cuts], [(a * r, b * r) for a, b in arcs]
    window = 2.0 * float(np.max(np.diff(tr_c.t)))
    diff = _gap_outside(fine, tr_c, cuts_f, arcs_f, window)
    on_arcs = _gap_on_arcs(fine, tr_c, arcs_f, window)
    return richardson(diff, 0.0, 2.0, q) + SAFETY * math.sqrt(acc.solver_tolerance), on_arcs


def compare_on_free_arcs(problem: OptimalControlProblem, result: MultiArcResult,
                         recovered: RecoveredCostate, *, pmp: PMPSystem | None = None,
                         prefix: str = "", label: str | None = None) -> list[Check]:  # fmt: skip
    """`crosscheck.compare_multiarc`, its costate compared off the order >= 2 boundary arcs.

    Without such arcs: `compare_multiarc` unchanged. With them, its ``costate_error`` is
    replaced by the same measurement outside those arcs (each widened by the junction window
    of two coarse direct steps), against a tolerance measured the same way: ``MARGIN`` x (the
    direct costate's change from its N/2 solve there, Richardson at its costate order, +
    ``SAFETY sqrt(tol)`` + the multi-arc solution's own errors); and a check
    ``costate_on_boundary_arcs`` reports the gap on the arcs with an infinite tolerance
    (INCONCLUSIVE: the quantity does not converge, see the module docstring), the change from
    N/2 there in its detail.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem both solved.
    result : MultiArcResult
        The reference.
    recovered : RecoveredCostate
        The direct solution checked.
    pmp : PMPSystem, optional
        Default `indirect.pmp_system` of ``problem``.
    prefix : str
        Prepended to every check name.
    label : str, optional
        The method named in the checks (default the direct solution's).

    Returns
    -------
    list of Check
        `compare_multiarc`'s checks, with ``costate_error`` and ``costate_on_boundary_arcs``
        as above.
    """
    pmp = pmp or pmp_system(problem)
    checks = compare_multiarc(problem, result, recovered, pmp=pmp, prefix=prefix, label=label)
    found = high_order_boundary_arcs(problem, result)
    name = prefix + "costate_error"
    if not found or not any(c.name == name for c in checks):
        return checks
    ref, acc = solved(result)
    arcs, cuts = [(a, b) for a, b, *_ in found], _cuts(result)
    tr = recovered.trajectory
    window = 2.0 * float(np.max(np.diff(tr.t)))
    gap = _gap_outside(ref, tr, cuts, arcs, window)
    on_arcs = _gap_on_arcs(ref, tr, arcs, window)
    err, change = _measured_error(problem, recovered, ref, cuts, arcs, pmp)
    own = SAFETY * (acc.solver_tolerance + (acc.error_estimate or 0.0))
    tol = float("inf") if err is None else MARGIN * (err + own) + 1e-12
    where = ", ".join(f"[{a:.4g}, {b:.4g}] s (order {q})" for a, b, _, q in found)
    method = label or recovered.accuracy.method
    out: list[Check] = []
    for c in checks:
        if c.name == name:
            c = Check(name, c.method, gap, tol,
                      f"{MARGIN:g} x (the direct costate's change from N/2 off the junctions "
                      f"and the boundary arcs, Richardson at order "
                      f"{recovered.accuracy.costate_order:g}, + 10 sqrt(solver tolerance) + "
                      "the multi-arc solution's errors)",
                      f"arc by arc, off the boundary arcs {where} and +-{window:.3g} s around "
                      "junctions")  # fmt: skip
        out.append(c)
    out.append(Check(
        prefix + "costate_on_boundary_arcs", method, on_arcs, float("inf"),
        "none: the direct multipliers of a state constraint of order >= 2 do not converge "
        "pointwise on a boundary arc (a measure with atoms at the junctions; the jump "
        "multipliers and the costate after the arc are checked instead)",
        f"on {where}; change from N/2 there {change:.3g}",
    ))  # fmt: skip
    return out
