"""Successive convexification on a mesh cut at the junctions of its own arcs.

`solve_scp_on_arcs` is `crosscheck.solve_direct_on_arcs` for an SCP result: it reads the arc
structure off the solve's dual costate (`crosscheck.arc_structure` with
`crosscheck.scp_costate`), puts a mesh node at every junction
(`guidance.convex.SCvxOptions.breakpoints`, the direct methods' `guidance.direct.mesh_nodes`)
with the FOH control free to jump there (``control_jumps``), and re-solves. A switch inside an
interval is what limits every method's accuracy on a bang-bang control to O(h^2) (the FOH
ramp) or O(h); with the switch on a node, each arc is smooth and each method is back to its
smooth-arc order.

Where a bang-bang switch is (`bang_switch_times`). The switching function of a discrete
solution does not locate its switch: its dual costate makes ``S`` vanish at the node that holds
the ramp's intermediate control (stationarity of that node value), which on the seed's
minimum-fuel landing is 0.29 h from the switch, and re-meshing there moves the ramp to the
neighbouring interval instead of removing it (measured: the crossing then alternates between
two nodes). The discrete control itself does: between the last node at one bound and the
first at the other, the bang-bang control that has the same integral as the discrete one
(its hold's quadrature) switches at ``t_s`` with::

    a (t_s - t_L) + b (t_R - t_s) = int_{t_L}^{t_R} u dt      (a, b the two bounds)

the first-order equivalent of the discrete control's impulse. Measured on M1 at N = 50
(s = t / tf): 2.6e-6 from the closed-form switch (Meditch 1964) on the uniform solve, whose
own tf is 2.2e-4 off (S's zero: 5.8e-3); 9e-10 after the next pass, on the aligned mesh.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from crosscheck.arcs import _breakpoints, arc_structure
from crosscheck.scp import scp_costate
from ocp.errors import ProblemDefinitionError

if TYPE_CHECKING:
    from indirect.arcs_structure import ArcStructure
    from ocp.problem import OptimalControlProblem

__all__ = ["bang_switch_times", "solve_scp_on_arcs"]

#: Relative distance to a bound below which a node control is saturated.
BOUND_TOL = 1e-6


def _window(u: np.ndarray, t: np.ndarray, tj: float, a: float, b: float, tol: float):
    """(k_L, k_R): the last node at ``a`` at or before ``tj`` and the first at ``b`` after it
    (None when either run is missing: not a clean switch from ``a`` to ``b``)."""
    kl = int(np.searchsorted(t, tj, side="right")) - 1
    while kl > 0 and abs(u[kl] - a) > tol:
        kl -= 1
    kr = int(np.searchsorted(t, tj, side="left"))
    while kr < t.size - 1 and abs(u[kr] - b) > tol:
        kr += 1
    if abs(u[kl] - a) > tol or abs(u[kr] - b) > tol or kr <= kl:
        return None
    return kl, kr


def bang_switch_times(
    problem: OptimalControlProblem, result: Any, structure: ArcStructure
) -> tuple[float, ...]:
    """The junction times of ``structure``, each bang-bang switch refined by equal impulse.

    Parameters
    ----------
    problem : OptimalControlProblem
        With the control box the arcs' ``"lower"`` / ``"upper"`` laws refer to.
    result : guidance.convex.ScpResult
        The solve the structure was read from: its node controls and hold (FOH: linear
        between nodes, trapezoidal integral; ZOH: ``u_k`` on ``[t_k, t_{k+1})``).
    structure : indirect.ArcStructure
        Its arcs (`crosscheck.arc_structure`).

    Returns
    -------
    tuple of float
        One time per junction [s]: where some channel goes from one bound to the other, the
        switch of the bang-bang control with the discrete control's integral over the
        transition (module docstring); any other junction (a singular or boundary arc's
        entry or exit) as the structure has it.
    """
    tr = result.trajectory
    t, U = np.asarray(tr.t), np.asarray(tr.u)
    foh = getattr(result.options, "hold", "foh") == "foh"
    bounds = {"lower": problem.control_lower, "upper": problem.control_upper}
    out = []
    for left, right, tj in zip(structure.arcs[:-1], structure.arcs[1:], structure.junction_times):
        ts = float(tj)
        for i, (la, lb) in enumerate(zip(left.controls, right.controls)):
            if {la, lb} != {"lower", "upper"}:
                continue
            a, b = float(bounds[la][i]), float(bounds[lb][i])
            win = _window(U[i], t, ts, a, b, BOUND_TOL * abs(b - a))
            if win is None:
                continue
            kl, kr = win
            tw, uw = t[kl : kr + 1], U[i, kl : kr + 1]
            dt = np.diff(tw)
            integral = np.sum(0.5 * (uw[:-1] + uw[1:]) * dt) if foh else np.sum(uw[:-1] * dt)
            # a (ts - tL) + b (tR - ts) = integral
            cand = (integral + a * tw[0] - b * tw[-1]) / (a - b)
            if tw[0] <= cand <= tw[-1]:
                ts = float(cand)
                break
        out.append(ts)
    return tuple(out)


def solve_scp_on_arcs(
    problem: OptimalControlProblem,
    scp_result: Any,
    *,
    structure: ArcStructure | None = None,
    control_jumps: bool = True,
    passes: int = 3,
) -> Any:
    """Re-solve an SCP result on a mesh with a node at every junction of its arcs.

    `crosscheck.solve_direct_on_arcs` for successive convexification: the junction times
    read off the previous solve (``structure`` for the first pass, default `arc_structure` of
    its dual costate, bang-bang switches refined by `bang_switch_times`) become the
    normalized breakpoints of `guidance.convex.SCvxOptions`, and the same algorithm
    re-solves from the previous result with its other options (no tf scan). The result's
    ``options.breakpoints`` is the mesh to give HS or Radau for the same-mesh comparison
    (``HermiteSimpson(N, breakpoints=...)``).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``scp_result`` solved.
    scp_result : guidance.convex.ScpResult
        An SCvx or PTR result with a costate.
    structure : indirect.ArcStructure, optional
        The arcs of the first pass (default: read off ``scp_result``).
    control_jumps : bool
        Let the FOH control jump at each breakpoint (`SCvxOptions.control_jumps`; ZOH jumps
        at every node already). Without it a switch on a node keeps an FOH ramp in one of
        the two intervals beside it.
    passes : int
        Re-solves at most; they stop when the breakpoints move by less than 1e-9.

    Returns
    -------
    guidance.convex.ScpResult
        The last re-solve, or ``scp_result`` itself when it failed or has no interior
        junction.

    Raises
    ------
    ProblemDefinitionError
        ``passes`` not a positive integer.
    """
    # lazy: CVXPY (the SCP subproblems), only when SCP is solved on arcs
    from guidance.convex.scp.solver import SuccessiveConvexification

    if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)) or passes < 1:
        raise ProblemDefinitionError("passes", "a positive integer", passes)
    current: Any = scp_result
    previous = tuple(current.options.breakpoints)
    for k in range(passes):
        if not current.success or current.trajectory.costate is None:
            break
        if k or structure is None:
            structure = arc_structure(problem, current, recovered=scp_costate(problem, current))
        tf = float(current.final_time)
        times = bang_switch_times(problem, current, structure)
        bp = _breakpoints(_with_times(structure, times), tf)
        if not bp or (len(bp) == len(previous) and np.allclose(bp, previous, rtol=0, atol=1e-9)):
            break
        jumps = bool(control_jumps and current.options.hold == "foh")
        opt = replace(current.options, breakpoints=bp, control_jumps=jumps, tf_scan=0)
        current = SuccessiveConvexification(problem, options=opt).solve(current)
        previous = bp
    return current


def _with_times(structure: ArcStructure, times: tuple[float, ...]) -> ArcStructure:
    """``structure`` with new junction times (its final time unchanged)."""
    return structure.with_junction_times(times) if times else structure
