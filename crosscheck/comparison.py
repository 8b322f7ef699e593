"""Comparing two solutions of one problem: cost, final time, switches, and trajectories.

`compare_trajectories` measures the differences of two trajectories: on normalised time
s = t / tf, on a common uniform grid, relative to the larger of the two signals' magnitudes per
component (so a state in metres and one in kilograms weigh alike).

`compare(problem, a, b)` turns the differences of two solver results into `Check`s whose
tolerances are the two results' *measured* errors (`SolutionErrors`): a direct (or SCP,
`crosscheck.scp.scp_errors`) result is solved again on half the intervals and each quantity's
error is its Richardson estimate
``|y_N - y_{N/2}| / (2^q - 1)``; an adaptive or a-posteriori-estimated result contributes
``SAFETY x (solver tolerance + estimate)``. A tolerance above `CEILING` is inconclusive.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np
from scipy.interpolate import CubicSpline

from crosscheck._checked import costate_of
from crosscheck._owner import method_of
from crosscheck.certificate import ASYMPTOTIC, SAFETY, Check
from crosscheck.costate import RecoveredCostate, recover_costate
from crosscheck.measure import MARGIN, coarse_direct, extremal_rate, richardson
from crosscheck.residuals import _contact_impulses, jump_windows, outside
from crosscheck.violations import feasibility
from indirect.pmp import PMPSystem, pmp_system
from ocp.accuracy import Accuracy
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.tolerances import SINGULAR_DIRECT
from ocp.trajectory import Trajectory

__all__ = [
    "Comparison",
    "SolutionErrors",
    "compare",
    "compare_trajectories",
    "cost_slope_in_tf",
    "cubic",
    "relative_gap",
    "solution_errors",
    "switching_times",
]


def relative_gap(a: float, b: float) -> float:
    """``|a - b| / max(|a|, |b|, tiny)``.

    Parameters
    ----------
    a, b : float

    Returns
    -------
    float
        0 when both are 0.
    """
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def switching_times(
    problem: OptimalControlProblem, traj: Trajectory, pmp: PMPSystem | None = None
) -> dict[int, list[float]]:
    """Zero crossings of each bang-bang channel's switching function S = dH/du along ``traj``.

    Returns ``{channel: [t_switch, ...]}`` (linear interpolation between the bracketing nodes);
    needs the trajectory's costate. Channels where H is quadratic in u have no switches, and
    singular channels (S identically zero along the arc, `PMPSystem.singular_channels`) are
    left out.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem.
    traj : Trajectory
        With a costate (``H = L + p^T f``); without one the result is empty.
    pmp : PMPSystem, optional
        Default `indirect.pmp_system` of ``problem``.

    Returns
    -------
    dict of int to list of float
        The switch times [s] of each bang-bang channel.
    """
    pmp = pmp or pmp_system(problem)
    channels = pmp.structure.affine_channels
    if not channels or traj.costate is None:
        return {}
    S = evaluate_on_grid(pmp.switching, traj.t, traj.x, traj.costate, problem.parameter_values)[0]
    singular = pmp.singular_channels(traj.t, traj.x, traj.costate, tol=SINGULAR_DIRECT)
    out: dict[int, list[float]] = {}
    for k, ch in enumerate(channels):
        if ch in singular:  # S vanishes along the arc: its sign changes are round-off
            continue
        s = S[k]
        scale = np.max(np.abs(s))
        if scale == 0:
            out[ch] = []
            continue
        sign = np.sign(np.where(np.abs(s) < 1e-9 * scale, 0.0, s))
        nz = np.nonzero(sign)[0]
        ts = []
        for i, j in zip(nz[:-1], nz[1:]):
            if sign[i] == sign[j]:
                continue
            if j == i + 1:  # a crossing inside one interval: interpolate linearly
                ts.append(float(traj.t[i] - s[i] * (traj.t[j] - traj.t[i]) / (s[j] - s[i])))
            else:  # S vanished on nodes i+1 .. j-1: the switch is at their centre
                ts.append(float(0.5 * (traj.t[i + 1] + traj.t[j - 1])))
        out[ch] = ts
    return out


@dataclass(frozen=True)
class Comparison:
    """Differences between two solutions (b measured against a).

    Parameters
    ----------
    cost_gap : float
        ``|J_a - J_b| / max(|J_a|, |J_b|)``.
    final_time_gap : float
        The same of the final times.
    state_error, control_error : float
        ``max |a - b|`` over a common normalised grid, each row scaled by its largest
        magnitude (the control away from the switches of ``a``).
    costate_error : float or None
        The same of the costates (None unless both have one).
    switches : dict
        ``{"a": ..., "b": ...}``, each `switching_times`.
    """

    cost_gap: float
    final_time_gap: float
    state_error: float
    control_error: float
    costate_error: float | None
    switches: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """The fields by name, for JSON output.

        Returns
        -------
        dict
        """
        return {
            "cost_gap": self.cost_gap,
            "final_time_gap": self.final_time_gap,
            "state_error": self.state_error,
            "control_error": self.control_error,
            "costate_error": self.costate_error,
            "switches": self.switches,
        }


def _relative_error(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.maximum(np.max(np.abs(a), axis=1), np.max(np.abs(b), axis=1))
    scale = np.where(scale > 0, scale, 1.0)
    return float(np.max(np.abs(a - b) / scale[:, None]))


def compare_trajectories(
    problem: OptimalControlProblem,
    a: Trajectory,
    b: Trajectory,
    *,
    cost_a: float,
    cost_b: float,
    points: int = 201,
    exclude_switches: float = 0.02,
    pmp: PMPSystem | None = None,
    minimiser: Callable | None = None,
) -> Comparison:
    """Compare ``b`` against ``a`` on a common normalised grid.

    Near a switch of a bang-bang control the two controls legitimately differ over a mesh
    interval; points within ``exclude_switches`` (fraction of tf), or two mesh intervals, of a
    switch of ``a`` are left out of the control error. ``pmp`` (or the ``minimiser`` to
    build it with) is needed when the control set is not a box.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem both solve.
    a, b : Trajectory
        The reference and the compared solution.
    cost_a, cost_b : float
        Their costs.
    points : int
        Size of the common grid in normalised time ``s = t / tf``.
    exclude_switches : float
        Half-width of the window left out around each switch, as a fraction of tf.
    pmp : PMPSystem, optional
        For the switching functions (default `indirect.pmp_system` of ``problem``).
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u`` to build ``pmp`` with.

    Returns
    -------
    Comparison
    """
    s = np.linspace(0.0, 1.0, points)
    ta, tb = a.t[0] + s * (a.tf - a.t[0]), b.t[0] + s * (b.tf - b.t[0])
    xa, xb = a(ta), b(tb)
    ua, ub = a.control_at(ta), b.control_at(tb)
    pmp = pmp or (PMPSystem(problem, minimiser=minimiser) if minimiser else pmp_system(problem))
    switches_a = switching_times(problem, a, pmp)
    switches_b = switching_times(problem, b, pmp)
    keep = np.ones(points, bool)
    window = max(exclude_switches * (a.tf - a.t[0]), 2 * np.diff(a.t).max(), 2 * np.diff(b.t).max())
    for ts in switches_a.values():
        for tsw in ts:
            keep &= np.abs(ta - tsw) > window
    costate_error = None
    if a.costate is not None and b.costate is not None:
        costate_error = _relative_error(a.costate_at(ta), b.costate_at(tb))
    return Comparison(
        cost_gap=relative_gap(cost_a, cost_b),
        final_time_gap=relative_gap(a.tf, b.tf),
        state_error=_relative_error(xa, xb),
        control_error=_relative_error(ua[:, keep], ub[:, keep]) if keep.any() else 0.0,
        costate_error=costate_error,
        switches={"a": switches_a, "b": switches_b},
    )


def cubic(t: np.ndarray, y: np.ndarray, tq: np.ndarray, gaps=()) -> np.ndarray:
    """Cubic-spline interpolation of rows of y, piece by piece between repeated instants.

    Linear interpolation of one solution onto another's grid would add an O(h^2) error of its
    own to a comparison; a switch stored twice splits the pieces. ``gaps`` are closed time
    intervals (a costate's jumps, `jump_windows`) whose data are left out and which split the
    pieces too, so no spline rings across a jump; queries inside a gap give NaN.
    """
    t = np.asarray(t, float)
    keep = outside(t, gaps)
    t, y = t[keep], y[:, keep]
    breaks = np.diff(t) == 0
    for a, _ in gaps:
        breaks |= (t[:-1] < a) & (t[1:] > a)
    cuts = np.concatenate([[0], np.nonzero(breaks)[0] + 1, [t.size]])
    out = np.full((y.shape[0], tq.size), np.nan)
    for a, b in zip(cuts[:-1], cuts[1:]):
        sel = (tq >= t[a]) & (tq <= t[b - 1])
        if b - a >= 4:
            out[:, sel] = CubicSpline(t[a:b], y[:, a:b], axis=1)(tq[sel])
        elif b - a >= 2:
            out[:, sel] = np.vstack([np.interp(tq[sel], t[a:b], row) for row in y[:, a:b]])
    out[:, ~outside(tq, gaps)] = np.nan
    return out


def _normalised(traj: Trajectory, t: np.ndarray) -> np.ndarray:
    return (np.asarray(t, float) - traj.t[0]) / (traj.tf - traj.t[0])


def _on_normalised(src: Trajectory, values: np.ndarray, dst: Trajectory, gaps=()) -> np.ndarray:
    """``values`` (rows on src's grid) at dst's grid, both on normalised time t / tf.

    ``gaps`` are windows in normalised time (NaN inside them)."""
    span = src.tf - src.t[0]
    src_gaps = [(src.t[0] + a * span, src.t[0] + b * span) for a, b in gaps]
    return cubic(src.t, values, src.t[0] + _normalised(dst, dst.t) * span, src_gaps)


def solution_jumps(problem, solution, pmp) -> list[tuple[float, float]]:
    """Windows (normalised time) around the isolated costate jumps of a solution.

    The jumps are a recovered costate's path impulses, or, for a bare trajectory with a
    costate (the SOCP's), the impulses its state constraints' contacts imply
    (`crosscheck.residuals`); each window spans one mesh interval either side (`jump_windows`).
    Two solutions are compared outside the union of both one's windows: the position of a
    touch point is known to a mesh interval, and inside that interval the two nodal costates
    sit on different sides of the jump. The jump's size still counts: every node after the
    window carries it.
    """
    traj = solution.trajectory
    if traj.costate is None:
        return []
    impulses = getattr(solution, "impulses", None)
    if impulses is None:
        impulses = _contact_impulses(problem, traj, pmp)
    acc = getattr(solution, "accuracy", None)
    step = acc.step if acc is not None and acc.step else float(np.max(np.diff(traj.t)))
    windows = jump_windows(traj.t, impulses, float(np.max(np.abs(traj.costate))), step)
    return [tuple(_normalised(traj, np.array(w))) for w in windows]


def costate_gap(a: Trajectory, b: Trajectory, gaps=()) -> float:
    """max |p_b - p_a| / max |p_a| on b's grid (a interpolated on normalised time), outside
    the windows ``gaps`` (normalised time; see `solution_jumps`)."""
    ref = _on_normalised(a, costate_of(a, "a"), b, gaps)
    return float(np.nanmax(np.abs(costate_of(b, "b") - ref)) / np.nanmax(np.abs(ref)))


@dataclass(frozen=True)
class SolutionErrors:
    """Measured relative errors of one solution: cost, final time, costate, switch times."""

    cost: float
    final_time: float
    costate: float
    switch_times: float
    source: str


def _adaptive_errors(acc: Accuracy) -> SolutionErrors:
    e = SAFETY * (acc.solver_tolerance + (acc.error_estimate or 0.0))
    what = f"{acc.method}: {SAFETY:g} x (solver tolerance"
    what += f" + {acc.error_source})" if acc.error_estimate else ")"
    return SolutionErrors(e, e, e, e, what)


def solution_errors(problem, solution, pmp: PMPSystem | None = None) -> SolutionErrors:
    """The measured errors of ``solution`` (a `RecoveredCostate` or a solver result)."""
    acc = solution.accuracy
    direct = solution.result if isinstance(solution, RecoveredCostate) else None
    owner = None if direct is None else method_of(direct)
    if owner is not None and not acc.adaptive:
        own = owner.errors(problem, solution, pmp)  # a method that measures its own errors
        if own is not None:
            return own
    if direct is None or acc.adaptive:
        if acc.adaptive or acc.error_estimate is not None:
            return _adaptive_errors(acc)
        inf = float("inf")
        return SolutionErrors(inf, inf, inf, inf, f"{acc.method}: no measured error")
    coarse = coarse_direct(problem, direct)
    if coarse is None or not coarse.success:
        inf = float("inf")
        why = "cannot halve the mesh" if coarse is None else coarse.status.name
        return SolutionErrors(inf, inf, inf, inf, f"{acc.method}: coarse solve failed ({why})")
    rec_c = recover_costate(problem, coarse, bang_bang=False, pmp=pmp)
    q_x, q_p = acc.state_order, acc.costate_order
    if not coarse.accuracy.step * extremal_rate(problem, rec_c.trajectory, pmp) <= ASYMPTOTIC:
        q_x = q_p = 0.0  # the coarse mesh is not asymptotic: its difference is the estimate
    fine_t, coarse_t = solution.trajectory, rec_c.trajectory
    gaps = solution_jumps(problem, solution, pmp) + solution_jumps(problem, rec_c, pmp)
    cost = richardson(direct.cost, coarse.cost, 2.0, q_x) / max(abs(direct.cost), 1e-300)
    tf = richardson(direct.final_time, coarse.final_time, 2.0, q_x) / direct.final_time
    costate = costate_gap(fine_t, coarse_t, gaps) / max(2.0**q_p - 1.0, 1.0)
    sw_f = switching_times(problem, fine_t, pmp)
    sw_c = switching_times(problem, coarse_t, pmp)
    if {k: len(v) for k, v in sw_f.items()} != {k: len(v) for k, v in sw_c.items()}:
        switch = float("inf")
    else:
        dts = [abs(a - b) for ch in sw_f for a, b in zip(sw_f[ch], sw_c[ch])]
        switch = max(dts, default=0.0) / direct.final_time / max(2.0**q_x - 1.0, 1.0)
    n = coarse.transcription.method.intervals
    source = f"{acc.method}: Richardson against N/2 = {n} intervals"
    if direct.transcription.method.switch_at_nodes:
        switch, costate, source = switch_limited(solution, sw_f, switch, costate, source)
    # solver floors: the cost is exact up to the solver tolerance and the constraint violation
    # it left at the nodes (measured); the multipliers, hence the costate, only to about
    # sqrt(tol) (an interior-point method stopped at tol: the certificate's floor)
    violation = max((e.relative_nodes for e in feasibility(problem, direct.trajectory).entries),
                    default=0.0)  # fmt: skip
    f_cost = SAFETY * (acc.solver_tolerance + violation)
    f_p = SAFETY * math.sqrt(acc.solver_tolerance)
    return SolutionErrors(cost + f_cost, tf + f_cost, costate + f_p, switch + f_p,
                          source + " + solver floors")  # fmt: skip


def switch_limited(solution, switches, switch: float, costate: float, source: str):
    """The switch-time and costate errors of a solution whose control changes only at mesh
    nodes (trapezoidal, direct multiple shooting, a linear control, SCP's FOH/ZOH), floored
    where it has a bang-bang switch.

    Such a switch sits on a node, and on nested meshes (N, N/2) that node is at the same
    normalised time, so the N/2 difference cannot see the error (seed ascent, SCvx: s =
    0.6400 at N = 50, 100 and 200 against the closed form's 0.6418). The grid resolves the
    switch to one interval and the costate to its change across one: those are the floors,
    measured on the solution's own nodes. Returns ``(switch, costate, source)``.
    """
    if not any(switches.values()):
        return switch, costate, source
    traj = solution.trajectory
    p = traj.costate
    step = float(np.max(np.diff(traj.t)))
    switch = max(switch, step / traj.tf)
    costate = max(costate, float(np.max(np.abs(np.diff(p, axis=1))) / np.max(np.abs(p))))
    return switch, costate, source + " (switch-limited: one interval's resolution at least)"


def cost_slope_in_tf(problem: OptimalControlProblem, tf: float) -> float | None:
    """dJ/dtf when the cost is a function of the final time alone, else None.

    With a running cost ``L(t)`` and a terminal cost ``phi(t)`` free of the state and the
    control (minimum time: L = 1), ``J = int_0^tf L(t) dt + phi(tf)`` whatever the
    trajectory, so ``dJ/dtf = L(tf) + dphi/dt(tf)`` (CasADi AD) [cost units / s]. None for
    a fixed final time, a cost that depends on x or u, or a slope that vanishes.
    """
    if not problem.final_time.is_free:
        return None
    t, x, u = problem.time, problem.state, problem.control
    L, phi = problem.running_cost, problem.terminal_cost
    if any(ca.depends_on(e, v) for e in (L, phi) for v in (x, u) if v.numel()):
        return None
    slope = ca.Function("dJ_dtf", [t, x, u, problem.parameters], [L + ca.jacobian(phi, t)])
    zx, zu = np.zeros(problem.n_x), np.zeros(problem.n_u)
    value = float(slope(tf, zx, zu, problem.parameter_values))
    return value if np.isfinite(value) and value != 0.0 else None


def _free_time(problem, e: SolutionErrors, cost: float, tf: float) -> SolutionErrors:
    """The final-time error a cost error implies, and the costate and switch-time errors it
    adds (costates are compared on normalised time, which a tf error shifts).

    Two cases. A cost that is a function of tf alone (minimum time; `cost_slope_in_tf`) fixes
    tf to first order: ``e_tf = e_J |J| / (tf |dJ/dtf|)`` (relative errors; J = tf gives
    ``e_tf = e_J``); the optimum sits on the feasibility boundary of the fixed-tf problems,
    where J*(tf) has slope dJ/dtf, not on a stationary point. Otherwise the free-tf optimum
    is interior, dJ*/dtf = 0 (H(tf) = 0), and a cost known to e_J fixes tf only to about
    ``sqrt(e_J)``. Either way the measured tf error is kept when larger.
    """
    if not problem.final_time.is_free:
        return e
    slope = cost_slope_in_tf(problem, tf)
    if slope is not None:
        implied = e.cost * abs(cost) / (abs(tf) * abs(slope))
        why = ", tf to the cost error (J a function of tf alone)"
    else:
        implied, why = math.sqrt(e.cost), ", tf to sqrt(cost error)"
    e_tf = max(e.final_time, implied)
    return replace(e, final_time=e_tf, costate=e.costate + e_tf, switch_times=e.switch_times + e_tf,
                   source=e.source + why)  # fmt: skip


def _unpack(problem, x, pmp):
    """(solution for solution_errors, trajectory with costate, cost, final time)."""
    owner = method_of(x)
    if owner is not None:  # a direct answer: its costate by its own method's dual map
        x = owner.costate(problem, x, pmp=pmp)
    if isinstance(x, RecoveredCostate):
        return x, x.trajectory, x.result.cost, x.result.final_time
    tf = getattr(x, "final_time", None) or x.trajectory.tf
    return x, x.trajectory, x.cost, tf


def compare(
    problem: OptimalControlProblem,
    a: Any,
    b: Any,
    *,
    pmp: PMPSystem | None = None,
    minimiser: Callable | None = None,
    errors_a: SolutionErrors | None = None,
    errors_b: SolutionErrors | None = None,
    prefix: str = "",
    label: str | None = None,
) -> list[Check]:
    """Check ``b`` against the reference ``a``, with tolerances from measured errors.

    ``a`` and ``b`` are solver results (a direct result's costate is recovered) or
    `RecoveredCostate`s. Checks: ``cost_gap``, ``final_time_gap`` (free final time),
    ``switch_times`` (bang-bang channels), ``costate_error``; each tolerance is
    ``MARGIN x (e_a + e_b)`` from `solution_errors` (or the ``errors_*`` overrides).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem both solve.
    a : solver result or RecoveredCostate
        The reference solution; its measured errors add to ``b``'s in every tolerance.
    b : solver result or RecoveredCostate
        The solution checked; the checks carry its method as theirs.
    pmp : PMPSystem, optional
        The PMP system for the switching functions and the jump windows (default
        `indirect.pmp_system` of ``problem``, or built with ``minimiser``).
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u`` for a control set that is not a box.
    errors_a, errors_b : SolutionErrors, optional
        The measured errors of ``a`` and ``b`` (default `solution_errors`: a direct result
        against the same transcription on half the intervals, an adaptive solver its own
        error estimate; without one the error is infinite and the checks INCONCLUSIVE).
    prefix : str
        Prepended to every check name (``"phase_1."``, say).
    label : str, optional
        The method named in the checks (default ``b``'s accuracy method).

    Returns
    -------
    list of Check
        ``cost_gap`` (relative ``|J_b - J_a| / |J|``), ``final_time_gap`` for a free final
        time, ``switch_times`` for bang-bang channels (the largest switch-time difference over
        tf) and ``costate_error`` (``max|p_b - p_a| / max|p|``, outside the windows around
        costate jumps) when both carry a costate (``p = dV/dx``).

    Examples
    --------
    The scalar LQ problem ``min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2``,
    ``dx/dt = 0.7 x + 1.3 u``, ``x(0) = 1.5``, whose optimum is known in closed form (the
    scalar Riccati equation solved by separation of variables, as in
    ``tests/indirect/test_riccati.py``): ``V(0, x0) = S(0) x0^2 = 2.258418`` and
    ``p(0) = 2 S(0) x0 = 3.011224``.
    A 20-interval Hermite-Simpson solution against single shooting:

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from crosscheck import compare
    >>> from guidance.direct import HermiteSimpson, solve_direct
    >>> from indirect import solve_shooting
    >>> direct = solve_direct(problem, HermiteSimpson(intervals=20))
    >>> for check in compare(problem, solve_shooting(problem), direct):
    ...     print(check.name, check.method, check.verdict.name)
    cost_gap hermite-simpson PASS
    costate_error hermite-simpson PASS
    """
    pmp = pmp or (PMPSystem(problem, minimiser=minimiser) if minimiser else pmp_system(problem))
    sa, ta, ja, tfa = _unpack(problem, a, pmp)
    sb, tb, jb, tfb = _unpack(problem, b, pmp)
    ea = _free_time(problem, errors_a or solution_errors(problem, sa, pmp), ja, tfa)
    eb = _free_time(problem, errors_b or solution_errors(problem, sb, pmp), jb, tfb)
    name_a, name_b = sa.accuracy.method, label or sb.accuracy.method
    src = f"{MARGIN:g} x measured errors ({ea.source}; {eb.source})"

    def check(name, value, ka, detail):
        tol = MARGIN * (getattr(ea, ka) + getattr(eb, ka)) + 1e-12
        return Check(prefix + name, name_b, value, tol, src, detail)

    out = [check("cost_gap", relative_gap(ja, jb), "cost", f"|J_{name_b} - J_{name_a}| / |J|")]
    if problem.final_time.is_free:
        out.append(check("final_time_gap", relative_gap(tfa, tfb), "final_time",
                         "|tf_b - tf_a| / tf"))  # fmt: skip
    if pmp.structure.affine_channels and ta.costate is not None and tb.costate is not None:
        sw_a, sw_b = switching_times(problem, ta, pmp), switching_times(problem, tb, pmp)
        same = {k: len(v) for k, v in sw_a.items()} == {k: len(v) for k, v in sw_b.items()}
        gap = max((abs(x - y) for ch in sw_a for x, y in zip(sw_a[ch], sw_b[ch])), default=0.0)
        out.append(check("switch_times", gap / tfa if same else 1.0, "switch_times",
                         f"switches {sw_a} vs {sw_b}: max |dt_s| / tf"))  # fmt: skip
    if ta.costate is not None and tb.costate is not None:
        gaps = solution_jumps(problem, sa, pmp) + solution_jumps(problem, sb, pmp)
        detail = f"max|p_{name_b} - p_{name_a}| / max|p|"
        if gaps:
            spans = ", ".join(f"[{x:.4f}, {y:.4f}]" for x, y in gaps)
            detail += f", outside the jump windows t/tf in {spans}"
        out.append(check("costate_error", costate_gap(ta, tb, gaps), "costate", detail))
    return out
