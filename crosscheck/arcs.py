"""The arc structure of a direct solution, and the indirect solve it seeds.

`arc_structure` recovers the costate and the path impulses of a `guidance.direct` result
(`crosscheck.recover_costate`) and reads the arcs off them (`indirect.detect_arc_structure`).
`solve_indirect_from_direct` then solves the multi-arc boundary-value problem with that
structure, every shooting node, the junction times, tf, nu and the jump multipliers seeded
from the direct solution (`indirect.solve_multiarc`). `compare_jumps` sets the indirect jump
multipliers eta (``lam+ = lam- - eta dg/dx``) against the direct solution's path impulses
``(dg/dx)^T nu_j`` summed around each junction: both are the same measure of the state
constraint (direct adjoining), so they agree to the direct solution's accuracy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from crosscheck.certificate import Certificate
    from guidance.direct.options import IpoptOptions
    from indirect.pmp import PMPSystem

from dataclasses import dataclass

import casadi as ca
import numpy as np

from crosscheck._checked import path_constraints_of, solved
from crosscheck.certificate import SAFETY, Check, certify
from crosscheck.comparison import ASYMPTOTIC, compare, costate_gap
from crosscheck.costate import RecoveredCostate, recover_costate
from crosscheck.measure import MARGIN, coarse_direct, extremal_rate, intervals_of, richardson
from guidance.direct import solve_direct
from indirect.arcs_structure import ArcStructure, detect_arc_structure
from indirect.collocation_options import Collocation, CollocationOptions
from indirect.multiarc import MultiArcOptions, MultiArcResult, solve_multiarc
from indirect.pmp import pmp_system
from indirect.singular import singular_arc
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = [
    "JumpComparison",
    "arc_structure",
    "certify_multiarc",
    "compare_jumps",
    "compare_multiarc",
    "costate_gap_by_arcs",
    "jump_check",
    "junction_impulses",
    "refine_singular_junctions",
    "solve_direct_on_arcs",
    "solve_indirect_from_direct",
]


def arc_structure(
    problem: OptimalControlProblem, direct_result: Any, *,
    recovered: RecoveredCostate | None = None, minimiser: Callable | None = None,
    refine: bool = True, **detect_options: Any,
) -> ArcStructure:  # fmt: skip
    """The `ArcStructure` of a direct solution (costate and impulses recovered from its duals).

    ``minimiser``: a supplied minimiser of H for a control set that is not a box (an
    `indirect.SwitchedMinimiser` labels its branches). ``detect_options`` go to
    `indirect.detect_arc_structure` (``singular_tol``, ``active_tol``, ``min_nodes``, ...).
    ``refine``: bang/singular junctions moved to the zero of the bang arc's switching
    function (`refine_singular_junctions`; sub-step, against one to three steps unrefined).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``direct_result`` solved.
    direct_result : DirectResult or ScpResult
        A solution with multipliers.
    recovered : RecoveredCostate, optional
        Its costate, when already recovered (default `recover_costate`).
    minimiser : callable, optional
        As above.
    refine : bool
        As above (default True).
    **detect_options
        As above.

    Returns
    -------
    ArcStructure
        Arcs with a law per channel, junction times [s] and touch points.
    """
    pmp = pmp_system(problem, minimiser=minimiser)
    rc = recovered or recover_costate(problem, direct_result, pmp=pmp)
    structure = detect_arc_structure(pmp, rc.trajectory, impulses=rc.impulses, **detect_options)
    return refine_singular_junctions(pmp, rc.trajectory, structure) if refine else structure


BANG = ("upper", "lower")


def refine_singular_junctions(
    pmp: PMPSystem, trajectory: Trajectory, structure: ArcStructure, *, nodes: int = 6
) -> ArcStructure:
    """Each bang/singular junction moved to the zero of the bang arc's switching function.

    At a junction of a bang arc with a singular arc of order p, S and its first 2p - 1 time
    derivatives vanish: they do not contain the control, so they are continuous across the
    junction, and they are zero along the singular arc. On the bang side therefore
    ``S ~ c (t - T)^(2p)`` (McDanell & Powers 1971, the junction theorem), and
    ``|S|^(1/(2p))`` has a simple zero at T. It is fitted by a quadratic in t on the
    ``nodes`` samples of the bang arc nearest the junction that carry the bang's sign of S
    (the singular side holds only a direct solution's chattering, ``|S|`` at its noise
    level). The fit's zero nearest those samples (ahead of them, within 16 of the largest
    grid gaps) replaces the estimate, which `indirect.detect_arc_structure` reads where
    ``|S|`` crosses its singular threshold, one to four steps into the bang arc.

    Parameters
    ----------
    pmp : PMPSystem
        Of the problem (the switching functions and the singular order, by AD).
    trajectory : Trajectory
        With a costate (a direct solution's recovered one): t (N,), x, costate (n_x, N).
    structure : ArcStructure
        Read off ``trajectory``; other junctions (bang/bang, boundary, touch points) and the
        laws are kept.
    nodes : int
        Samples of the bang arc in each fit (>= 3).

    Returns
    -------
    ArcStructure
        The same laws with the refined junction times (a junction whose fit has no zero
        near it keeps its time).
    """
    if not isinstance(nodes, int) or isinstance(nodes, bool) or nodes < 3:
        raise ProblemDefinitionError("nodes", "an integer >= 3", nodes)
    affine = pmp.structure.affine_channels
    arcs = structure.arcs
    if not affine or len(arcs) < 2 or trajectory.costate is None:
        return structure
    prob = pmp.problem
    t = trajectory.t
    S_all = evaluate_on_grid(pmp.switching, t, trajectory.x, trajectory.costate,
                             prob.parameter_values)[0]  # fmt: skip
    h = float(np.max(np.diff(t)))
    orders: dict[int, int] = {}
    times = list(structure.junction_times)
    for j in range(len(arcs) - 1):
        a, b = arcs[j], arcs[j + 1]
        for i in affine:
            pair = (a.controls[i], b.controls[i])
            if not ("singular" in pair and (pair[0] in BANG or pair[1] in BANG)):
                continue
            if i not in orders:
                orders[i] = _singular_order(pmp, i, singular_arc)
            bang_before = pair[0] in BANG
            bang = a if bang_before else b
            S = S_all[affine.index(i)] * (-1.0 if bang.controls[i] == "upper" else 1.0)
            new = _zero_of_bang_side(t, S, times[j], bang, bang_before, nodes, orders[i], h)
            if new is not None and a.t_start < new < b.t_end:
                times[j] = new
            break
    return structure.with_junction_times(times, structure.tf)


def _singular_order(pmp, channel: int, singular_arc) -> int:
    """The singular order p of ``channel`` (AD, `indirect.singular_arc`); 1 if not found."""
    n, prob = pmp.problem.n_x, pmp.problem
    syms = (ca.SX.sym("t"), ca.SX.sym("z", 2 * n), ca.SX.sym("p", prob.n_p))
    try:
        return int(singular_arc(pmp, channel, syms).order)
    except ProblemDefinitionError:
        return 1


def _zero_of_bang_side(t, S, T0, bang, before: bool, nodes: int, order: int, h: float):
    """The zero of the quadratic fitted to ``S^(1/(2p))`` (S > 0 on the bang arc, as
    signed) on the bang arc's ``nodes`` samples nearest T0, or None."""
    if before:
        idx = np.flatnonzero((t >= bang.t_start) & (t < T0) & (S > 0))[::-1]
    else:
        idx = np.flatnonzero((t <= bang.t_end) & (t > T0) & (S > 0))
    idx = idx[:nodes]
    if idx.size < 3:
        return None
    s = (t[idx] - T0) / h  # scaled: the fit is well conditioned
    y = S[idx] ** (1.0 / (2 * order))
    near = float(s[0])
    for degree in (2, 1):
        roots = np.roots(np.polyfit(s, y, degree))
        roots = roots[np.isreal(roots)].real
        # on the junction's side of the samples, within 16 of the largest grid gaps (Radau:
        # half an interval) of them: the raw estimate can sit four intervals into the bang arc
        ahead = (near - roots) if not before else (roots - near)
        ok = roots[(ahead >= -1e-9) & (ahead <= 16.0)]
        if ok.size:
            return float(T0 + h * ok[np.argmin(np.abs(ok - near))])
    return None


def solve_indirect_from_direct(
    problem: OptimalControlProblem,
    direct_result: Any,
    *,
    structure: ArcStructure | None = None,
    options: MultiArcOptions | CollocationOptions | None = None,
    minimiser: Callable | None = None,
    recovered: RecoveredCostate | None = None,
    method: Collocation | None = None,
) -> tuple[ArcStructure, MultiArcResult]:
    """Detect the arcs of ``direct_result`` (or take ``structure``) and solve them indirectly.

    Every shooting node, the junction times, tf and nu are seeded from the direct solution
    (its recovered costate: ``H = L + p^T f``, ``p = dV/dx``); a singular channel that PMP
    leaves free is held at the direct control's median on its arcs. ``options`` (tolerances,
    segments, ``time_limit`` [s]) go to `indirect.solve_multiarc`, as does ``minimiser`` (a
    supplied minimiser of H, e.g. an `indirect.SwitchedMinimiser`; it also reads the arcs).
    ``recovered`` is ``direct_result``'s costate when already recovered (with the same
    minimiser's PMP system). ``method``: None for multi-arc shooting, ``Collocation(nodes=..)``
    for multi-arc collocation (then ``options`` is a `CollocationOptions`).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``direct_result`` solved.
    direct_result : DirectResult or ScpResult
        The direct solution that seeds everything.
    structure : ArcStructure, optional
        The arcs (default `arc_structure` of ``direct_result``).
    options : MultiArcOptions or CollocationOptions, optional
        As above.
    minimiser : callable, optional
        As above.
    recovered : RecoveredCostate, optional
        As above.
    method : Collocation, optional
        As above.

    Returns
    -------
    (ArcStructure, MultiArcResult)
        The structure used (detected or given) and the solution, with the solved junction
        times in ``result.structure`` and the jump multipliers in ``result.junctions``.
    """
    pmp = pmp_system(problem, minimiser=minimiser)
    rc = recovered or recover_costate(problem, direct_result, pmp=pmp)
    if structure is None:
        structure = arc_structure(problem, direct_result, recovered=rc, minimiser=minimiser)
    tr = rc.trajectory
    # the direct solution's median on its singular arcs, for channels PMP leaves free there
    held = {}
    for i in range(problem.n_u):
        on = np.zeros(tr.t.size, dtype=bool)
        for arc in structure.arcs:
            if arc.controls[i] == "singular":
                on |= (tr.t >= arc.t_start) & (tr.t <= arc.t_end)
        if on.any():
            held[i] = float(np.median(tr.u[i, on]))
    result = solve_multiarc(
        problem,
        structure,
        rc.trajectory,
        singular_controls=held,
        nu=rc.nu if rc.nu.size == len(problem.terminal_names) else None,  # one per h_i
        options=options,
        minimiser=minimiser,
        method=method,
    )
    return structure, result


@dataclass(frozen=True)
class JumpComparison:
    """One junction: the indirect eta and the direct impulse summed around it.

    Parameters
    ----------
    t : float
        The junction's time [s] (the multi-arc solution's).
    kind : {"entry", "exit", "touch"}
        As `indirect.Junction`.
    eta : float
        The multi-arc jump multiplier (``lam+ = lam- - eta dg/dx``).
    direct : float
        The direct impulses near ``t`` projected on ``dg/dx`` and summed (`compare_jumps`).
    """

    t: float
    kind: str
    eta: float
    direct: float

    @property
    def relative_gap(self) -> float:
        return abs(self.eta - self.direct) / max(abs(self.eta), abs(self.direct), 1e-300)


def compare_jumps(
    problem: OptimalControlProblem,
    result: MultiArcResult,
    recovered: RecoveredCostate,
    *,
    window: float | None = None,
) -> tuple[JumpComparison, ...]:
    """Compare each indirect jump multiplier with the direct impulses near its time.

    The direct impulses ``J_j = (dg/dx)^T nu_j`` within ``window`` (default three direct
    steps) of a junction are projected on ``dg/dx`` and summed: the discrete counterpart of
    the costate jump ``eta dg/dx``.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem both solved.
    result : MultiArcResult
        Its junctions carry the indirect ``eta``.
    recovered : RecoveredCostate
        The direct solution's costate and impulses.
    window : float, optional
        The half-width [s] around a junction (default three direct steps).

    Returns
    -------
    tuple of JumpComparison
        One per junction; empty when the direct solution has no impulses.
    """
    if recovered.impulses is None:
        return ()
    t_j, J_j = recovered.impulses
    window = 3.0 * recovered.accuracy.step if window is None else float(window)
    tr = recovered.trajectory
    t, x, p = problem.time, problem.state, problem.parameters
    out = []
    for jn in result.junctions:
        g = path_constraints_of(problem)[jn.constraint]
        gx = ca.Function("gx", [t, x, p], [ca.gradient(g, x)])
        d = np.array(gx(jn.t, tr(jn.t), problem.parameter_values)).ravel()
        sel = np.abs(t_j - jn.t) <= window
        direct = float(np.sum(d @ J_j[:, sel]) / max(d @ d, 1e-300))
        out.append(JumpComparison(jn.t, jn.kind, jn.eta, direct))
    return tuple(out)


def junction_impulses(
    problem: OptimalControlProblem, result: MultiArcResult
) -> tuple[np.ndarray, np.ndarray]:
    """The multi-arc solution's costate jumps as impulses ``(t_j, J_j = eta_j dg/dx)``.

    Shapes (K,) and (n_x, K): the form `crosscheck.certify` takes (``p+ - p- = -J``) and
    the direct solutions' path impulses have.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``result`` solved.
    result : MultiArcResult
        With a trajectory.

    Returns
    -------
    t_j : ndarray, shape (K,)
        The junction times [s].
    J : ndarray, shape (n_x, K)
        ``eta_j dg/dx`` at each.
    """
    tr, _ = solved(result)
    t, x, p = problem.time, problem.state, problem.parameters
    gx = ca.Function("gx", [t, x, p], [ca.jacobian(path_constraints_of(problem), x).T])
    t_j = np.array([jn.t for jn in result.junctions])
    J = np.zeros((problem.n_x, t_j.size))
    for k, jn in enumerate(result.junctions):
        G = np.array(gx(jn.t, tr(jn.t), problem.parameter_values))
        J[:, k] = jn.eta * G[:, jn.constraint]
    return t_j, J


def certify_multiarc(
    problem: OptimalControlProblem, result: MultiArcResult, **kwargs: Any
) -> Certificate:
    """The PMP certificate of a multi-arc solution, its costate jumps passed as impulses.

    The trajectory holds the value after each jump at its instant (the library's
    convention), as the certificate expects. Tolerances come from ``result.accuracy`` (exact
    laws: the Newton tolerance and the RK4 error estimate). ``kwargs`` go to
    `crosscheck.certify` (``pmp``, ...).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``result`` solved.
    result : MultiArcResult
        A multi-arc solution (its ``nu``, junctions and ``interpolant`` are used).
    **kwargs
        As above (``method`` defaults to ``"multi-arc"``).

    Returns
    -------
    Certificate
        As `crosscheck.certify`.
    """
    t_j, J = junction_impulses(problem, result)
    traj = result.trajectory
    if traj is None:
        raise ProblemDefinitionError("result.trajectory", "a solved multi-arc result", None)
    kwargs.setdefault("method", "multi-arc")
    kwargs.setdefault("interpolant", result.interpolant)  # each arc's own law between nodes
    return certify(problem, traj, nu=result.nu, impulses=(t_j, J) if t_j.size else None,
                   accuracy=result.accuracy, **kwargs)  # fmt: skip


def solve_direct_on_arcs(
    problem: OptimalControlProblem,
    direct_result: Any,
    *,
    structure: ArcStructure | None = None,
    options: IpoptOptions | None = None,
    passes: int = 2,
) -> Any:
    """Re-solve ``direct_result`` on a mesh with a node at every junction of its arcs.

    Mesh refinement as part of the direct method (Betts 2010, Sec. 4.7): the same
    transcription with the same number of intervals, its mesh cut at the junction times read
    off the previous solve (``structure`` for the first pass, default `arc_structure`) as
    normalized breakpoints ``t_j / tf`` (`guidance.direct.mesh_nodes`), warm-started from
    it. No interval then straddles a switch or the entry or exit of a boundary arc, so the
    transcription's measured errors (its N/2 solve keeps the breakpoints) are not capped by a
    discontinuity inside an interval. Touch points are cut too.

    Up to ``passes`` re-solves: a boundary junction is read off the impulses around it
    (`indirect.detect_arc_structure`), and a junction a fraction of a step from its node
    leaves part of its impulse on the next point, so the next pass moves the node onto the
    impulse-weighted mean; the passes stop when the breakpoints no longer move (1e-9).
    Nothing indirect enters. Returns the first result unchanged when it has no interior
    junction or failed.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem ``direct_result`` solved.
    direct_result : DirectResult
        The first solve: its transcription method, given the breakpoints, is re-solved.
    structure : ArcStructure, optional
        The arcs for the first pass (default `arc_structure` of ``direct_result``).
    options : IpoptOptions, optional
        For the re-solves (default ``IpoptOptions()``).
    passes : int
        The most re-solves.

    Returns
    -------
    DirectResult
        The last re-solve on the junction-aligned mesh (or ``direct_result``).
    """
    from dataclasses import replace

    current: Any = direct_result  # a DirectResult (single phase)
    previous: tuple[float, ...] = ()
    for k in range(passes):
        if not current.success:
            break
        if k or structure is None:
            structure = arc_structure(problem, current)
        bp = _breakpoints(structure, float(current.final_time))
        method = current.transcription.method
        if not bp or "breakpoints" not in getattr(method, "__dataclass_fields__", {}):
            break
        if len(bp) == len(previous) and np.allclose(bp, previous, rtol=0, atol=1e-9):
            break
        aligned = replace(method, breakpoints=bp)
        current = solve_direct(problem, aligned, guess=current, options=options)
        previous = bp
    return current


def _breakpoints(structure: ArcStructure, tf: float) -> tuple[float, ...]:
    """The junction and touch times of ``structure`` as normalized breakpoints in (0, 1)."""
    times = (*structure.junction_times, *(tp.t for tp in structure.touch_points))
    bp = sorted({round(t / tf, 12) for t in times if 0 < t < tf})
    return tuple(float(b) for b in bp if 1e-9 < b < 1 - 1e-9)


def _gap_by_arcs(ref: Trajectory, cuts, traj: Trajectory, window: float) -> float:
    """``max |p - p_ref| / max |p_ref|`` on traj's grid (normalised time), points within
    ``window`` of a cut [s, ref's clock] left out and ``p_ref`` never interpolated across one
    (`crosscheck.comparison.costate_gap` with the cuts' windows as its gaps)."""
    t0, span = ref.t[0], ref.tf - ref.t[0]
    gaps = [((tc - window - t0) / span, (tc + window - t0) / span) for tc in cuts]
    return costate_gap(ref, traj, gaps)


def _cuts(result: MultiArcResult) -> tuple[float, ...]:
    return result.structure.junction_times + tuple(tp.t for tp in result.structure.touch_points)


def costate_gap_by_arcs(result: MultiArcResult, trajectory: Trajectory, window: float) -> float:
    """``max |p - p_ref| / max |p_ref|`` on ``trajectory``'s grid, arc by arc.

    ``p_ref`` is the multi-arc costate interpolated within each of its arcs (normalised
    time); points within ``window`` [s] of a junction are left out: there the costate jumps
    (boundary junctions) or turns a corner (singular junctions), and a junction the direct
    solution places a fraction of a step away would compare one side with the other.

    Parameters
    ----------
    result : MultiArcResult
        The reference costate and its arcs.
    trajectory : Trajectory
        The compared solution, with a costate (n_x, N).
    window : float
        Half-width [s] left out around each junction.

    Returns
    -------
    float
        The relative costate gap (``p = dV/dx`` both).
    """
    return _gap_by_arcs(solved(result)[0], _cuts(result), trajectory, window)


def _coarse_costate(problem, recovered, pmp):
    """``(trajectory, q)``: the costate of the N/2 solve of ``recovered``'s direct result
    (`crosscheck.measure.coarse_direct`) and the order its change from the fine costate is
    Richardson-scaled at (the costate order; 0 when the coarse mesh is not asymptotic, the
    difference itself then being the estimate). None: no N/2 solve."""
    coarse = coarse_direct(problem, recovered.result)
    if coarse is None or not coarse.success:
        return None
    tr_c = recover_costate(problem, coarse, bang_bang=False, pmp=pmp).trajectory
    q = recovered.accuracy.costate_order
    if not coarse.accuracy.step * extremal_rate(problem, tr_c, pmp) <= ASYMPTOTIC:
        q = 0.0
    return tr_c, q


def _costate_error_by_arcs(problem, result: MultiArcResult, recovered, pmp):
    """Measured relative costate error of a direct solution, arc by arc: its change from the
    N/2 solve (`_coarse_costate`) away from the junctions, Richardson at the costate order,
    plus the interior-point floor ``SAFETY sqrt(tol)``. None: no N/2."""
    import math

    measured = _coarse_costate(problem, recovered, pmp)
    if measured is None:
        return None
    (tr_c, q), acc = measured, recovered.accuracy
    fine = recovered.trajectory
    # the cuts on the fine solution's clock (the multi-arc junctions, scaled by the tf ratio)
    cuts = [tc * fine.tf / solved(result)[0].tf for tc in _cuts(result)]
    window = 2.0 * float(np.max(np.diff(tr_c.t)))
    diff = _gap_by_arcs(fine, cuts, tr_c, window)
    return richardson(diff, 0.0, 2.0, q) + SAFETY * math.sqrt(acc.solver_tolerance)


def compare_multiarc(problem: OptimalControlProblem, result: MultiArcResult,
                     recovered: RecoveredCostate, *, pmp: PMPSystem | None = None,
                     prefix: str = "", label: str | None = None) -> list[Check]:  # fmt: skip
    """`crosscheck.compare` of a direct solution against a multi-arc one, arc by arc.

    ``cost_gap`` and ``final_time_gap`` are `compare`'s. ``costate_error`` is measured by
    `costate_gap_by_arcs` (two direct steps around each junction left out, as the control
    comparison leaves out a switch) against a tolerance measured the same way:
    ``MARGIN`` x (the direct costate's change from its N/2 solve away from the junctions,
    Richardson at its costate order, + ``SAFETY sqrt(tol)`` + the multi-arc solution's own
    error). `compare`'s ``switch_times`` is left out: it reads isolated sign changes of the
    switching function, which vanishes on a singular arc and does not describe a boundary
    arc; the junctions are checked by the jump multipliers and the costate on either side.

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
        ``cost_gap``, ``final_time_gap`` (free tf) and ``costate_error``.
    """
    pmp = pmp or pmp_system(problem)
    out = []
    window = 2.0 * float(np.max(np.diff(recovered.trajectory.t)))
    for c in compare(problem, result, recovered, pmp=pmp, prefix=prefix, label=label):
        if c.name == prefix + "switch_times":
            continue
        if c.name == prefix + "costate_error":
            gap = costate_gap_by_arcs(result, recovered.trajectory, window)
            err = _costate_error_by_arcs(problem, result, recovered, pmp)
            acc = solved(result)[1]
            own = SAFETY * (acc.solver_tolerance + (acc.error_estimate or 0.0))
            tol = float("inf") if err is None else MARGIN * (err + own) + 1e-12
            source = (f"{MARGIN:g} x (the direct costate's change from N/2 away from the "
                      f"junctions, Richardson at order {recovered.accuracy.costate_order:g}, + "
                      "10 sqrt(solver tolerance) + the multi-arc solution's errors)")  # fmt: skip
            what = f", arc by arc (+-{window:.3g} s around junctions left out)"
            c = Check(c.name, c.method, gap, tol, source, c.detail + what)
        out.append(c)
    return out


def jump_check(problem: OptimalControlProblem, result: MultiArcResult,
               direct_result: Any, *, prefix: str = "", label: str = "direct",
               pmp: PMPSystem | None = None) -> Check:  # fmt: skip
    """The multi-arc jump multipliers against the direct impulses summed around them.

    Value: ``max_j |eta_j - D_j| / |eta_j|`` with ``D_j`` the impulses of ``direct_result``
    near junction j (`compare_jumps`). Give it a solve on a mesh the junctions cut through
    (a uniform one, the first solve of `solve_direct_on_arcs`): there the impulse is spread
    over the interval holding the junction, a first-order error that the same sum on the
    N/2 solve (`crosscheck.measure.coarse_direct`) measures, ``|D_j - D_j'|`` (Richardson,
    ratio 2, order 1). On a junction-aligned mesh the sum is not first order in h (it
    carries the junction's placement and the interior-point slack, which N/2 does not
    change), so that measurement would not hold. Tolerance: ``MARGIN`` x (that error + the
    multi-arc solution's own).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem both solved.
    result : MultiArcResult
        Its jump multipliers are checked.
    direct_result : DirectResult
        The direct solve whose impulses they are compared with.
    prefix : str
        Prepended to the check name ``jump_multipliers``.
    label : str
        The method named in the check.
    pmp : PMPSystem, optional
        For the costate recovery (default `indirect.pmp_system`).

    Returns
    -------
    Check
    """
    comps = compare_jumps(problem, result, recover_costate(problem, direct_result, pmp=pmp))
    gap = max((c.relative_gap for c in comps), default=0.0)
    detail = ", ".join(f"{c.kind} t={c.t:.4g}: eta {c.eta:.6g} vs {c.direct:.6g}" for c in comps)
    coarse = coarse_direct(problem, direct_result)
    acc = solved(result)[1]
    own = SAFETY * (acc.solver_tolerance + (acc.error_estimate or 0.0))
    if coarse is None or not coarse.success:
        return Check(f"{prefix}jump_multipliers", label, gap, float("inf"),
                     "no N/2 solve to measure the direct impulses' error", detail)  # fmt: skip
    comps_c = compare_jumps(problem, result, recover_costate(problem, coarse, pmp=pmp))
    err = max((richardson(c.direct, k.direct, 2.0, 1.0) / max(abs(c.eta), 1e-300)
               for c, k in zip(comps, comps_c)), default=0.0)  # fmt: skip
    tol = MARGIN * (err + own) + 1e-12
    n = intervals_of(direct_result)
    source = (f"{MARGIN:g} x (direct impulses' change from {n} to N/2 = {n // 2} intervals, "
              f"first order, {err:.2e} + multi-arc solution's errors)")  # fmt: skip
    return Check(f"{prefix}jump_multipliers", label, gap, tol, source, detail)
