"""The result of a multi-arc solve (`indirect.solve_multiarc`), assembled the same way by both
of its methods: multiple shooting (`indirect.multiarc`) and collocation
(`indirect.multiarc_collocation`), each of which imports it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from indirect.arcs_structure import ArcStructure, TouchPoint
from ocp.result import SolveResult
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["Junction", "MultiArcResult", "assemble_result"]


@dataclass(frozen=True)
class Junction:
    """A junction or touch point with a costate jump ``lam+ = lam- - eta dg/dx``.

    Parameters
    ----------
    t : float
        Its time [s].
    constraint : int
        The index of the path constraint.
    eta : float
        The jump multiplier, >= 0 at a minimising junction.
    kind : {"entry", "exit", "touch"}
        Entry or exit of a boundary arc, or a touch point.
    """

    t: float
    constraint: int
    eta: float
    kind: str  # "entry", "exit" or "touch"


@dataclass(frozen=True, kw_only=True, eq=False)
class MultiArcResult(SolveResult):
    """Result of `solve_multiarc`.

    Attributes
    ----------
    trajectory : Trajectory
        States, controls, costates at the RK4 nodes (collocation: at the final mesh nodes of
        every arc, mapped to physical time); a junction time without a costate jump
        appears twice (before and after); at a jump the node holds the value after it (the
        library's convention: the value before is ``lam + eta dg/dx``).
    structure : ArcStructure
        The input laws with the solved junction times and final time.
    nu : ndarray (n_h,)
        Terminal multipliers in ``lam(tf) = dphi/dx + (dh/dx)^T nu``.
    junctions : tuple of Junction
        The jump multipliers eta (to compare with a direct solution's path impulses).
    final_time : float
    residual_norm : float
        ``||r||_inf`` at the returned iterate (collocation: of the boundary conditions).
    integration_error : float
        Max defect of the segments re-integrated with twice the RK4 steps (collocation:
        solve_bvp's largest relative RMS residual over the mesh intervals).
    checks : dict
        Sign conditions: ``"switching_sign"`` (worst wrong-sign S on bang arcs, <= 0 is good),
        ``"legendre_clebsch"`` (min of (-1)^p dS^(2p)/du on singular arcs, >= 0 good),
        ``"mu"`` (min boundary multiplier, >= 0 good), ``"eta"`` (min jump, >= 0 good),
        ``"path"`` (max g, <= path_tolerance good).
    interpolant : callable or None
        ``t (M,) -> (x (n_x, M), u (n_u, M))`` between the nodes: ``z = [x; lam]`` linear
        within its arc and each arc's own law ``u(t, z)`` (the control a linear interpolation
        of u would cut short: a thrust vector rotating at constant magnitude), for
        `crosscheck.certify`'s ``interpolant``.

    Notes
    -----
    Pickled (sent to another process), a result keeps every field but ``interpolant``, a
    closure over the solver's arcs: it arrives as None, as its trajectory's own ``dense``
    (`ocp.Trajectory`), so evaluations between the nodes interpolate the samples linearly.
    """

    structure: ArcStructure
    nu: np.ndarray
    junctions: tuple = ()
    final_time: float
    residual_norm: float
    integration_error: float = 0.0
    checks: dict
    interpolant: object = None

    def __getstate__(self) -> dict:
        return {**self.__dict__, "interpolant": None}


@dataclass(frozen=True, eq=False)
class _Samples:
    """A multi-arc solution at its nodes: t (N,), z = [x; lam] (2n, N), u (n_u, N) and the
    index of the piece each node belongs to (a junction appears in both pieces)."""

    t: np.ndarray
    z: np.ndarray
    u: np.ndarray
    owner: np.ndarray


@dataclass(frozen=True, eq=False)
class _Unknowns:
    """The solved constants: junction times (one per piece boundary), tf, nu, eta."""

    T: list
    tf: float
    nu: np.ndarray
    eta: list


def assemble_result(system, samples: _Samples, unknowns: _Unknowns, *, status, detail, dense,
                    path_tolerance, method, stats, accuracy, cost, residual_norm,
                    integration_error) -> MultiArcResult:  # fmt: skip
    """The `MultiArcResult` of either multi-arc solver (shooting or collocation) from its
    samples and solved constants: junctions, sign checks, the path test, the trajectory in the
    library's jump convention and the structure with the solved times."""
    prob = system.problem
    t, z, u, owner = samples.t, samples.z, samples.u, samples.owner
    T, tf = unknowns.T, unknowns.tf
    junctions = tuple(
        Junction(float(T[k]), c, float(unknowns.eta[j]), kind)
        for j, (k, c, kind) in enumerate(system.jumps)
    )
    checks = system.checks(t, z, u, owner, [j.eta for j in junctions])
    if status is Status.SOLVED and checks["path"] > path_tolerance:
        status = Status.CONSTRAINT_VIOLATED
        detail = f"max g = {checks['path']:.3g} > {path_tolerance:g}"
    n = prob.n_x
    # the library's convention at a costate jump: the node holds the value after it (the
    # value before is lam+ + eta dg/dx); a switch without a jump keeps both copies
    keep = np.ones(t.size, dtype=bool)
    for jn in junctions:
        dup = np.flatnonzero(t == jn.t)
        keep[dup[:-1]] = False
    traj = Trajectory.labelled(prob, t=t[keep], x=z[:n, keep], u=u[:, keep],
                               costate=z[n:, keep], dense=dense)  # fmt: skip
    solved = system.structure.with_junction_times(
        [float(v) for v in _arc_times(system, T)], float(tf)
    )
    touches = tuple(TouchPoint(j.t, j.constraint) for j in junctions if j.kind == "touch")
    if len(touches) == len(solved.touch_points):  # the solved touch times, not the seed's
        solved = replace(solved, touch_points=touches)
    return MultiArcResult(
        problem_name=prob.name,
        method=method,
        status=status,
        trajectory=traj,
        cost=cost,
        stats=stats,
        detail=detail,
        accuracy=accuracy,
        structure=solved,
        nu=unknowns.nu,
        junctions=junctions,
        final_time=float(tf),
        residual_norm=residual_norm,
        integration_error=integration_error,
        checks=checks,
        interpolant=lambda tq: dense(tq)[:2],
    )


def _arc_times(system, T):
    """The solved junction times of the input structure's arcs (touch points removed)."""
    out = []
    for k, piece in enumerate(system.pieces[:-1]):
        if piece.touch_after is None:
            out.append(T[k])
    n_arcs = len(system.structure.arcs) - 1
    if len(out) != n_arcs:  # arcs of one law were merged: keep the input's times there
        return list(system.structure.junction_times)
    return out
