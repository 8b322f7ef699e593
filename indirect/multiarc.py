"""Multi-arc indirect solutions of a prescribed arc structure, with the exact law on each arc.

Two methods impose the same conditions (`indirect._multiarc_build.ArcSystem`): indirect
multiple shooting (the default, below) and multi-arc collocation (``method=Collocation(..)``,
`indirect.multiarc_collocation`: each arc on its own normalised time, by solve_bvp).

Given an `ArcStructure` (bang, singular, interior and boundary arcs, touch points; typically
read off a direct solution by `crosscheck.arcs.arc_structure`), the multi-point boundary-value
problem of Pontryagin's principle is solved with the junction times as unknowns and no
smoothing (costate convention: minimisation, ``H = L + lam^T f``, ``lam = dV/dx``; state
constraints by direct adjoining, ``lam(t+) = lam(t-) - eta dg/dx`` at a junction)::

    x(0) = x0;  z continuous inside an arc (multiple-shooting defects)
    bang -> bang switch of channel i:     S_i(T-) = 0   (of a SwitchedMinimiser: its S(T-) = 0)
    bang -> singular entry (order p):     S_i = S_i' = ... = S_i^(2p-1) = 0 at T
    boundary entry (order q of g):        g = ... = g^(q-1) = 0 at T-,  Phi_0..Phi_r = 0 at T+
                                          z(T+) = z(T-) - [0; eta dg/dx]   (q = 2)
    boundary exit (q = 2):                z(T+) = z(T-) - [0; eta dg/dx]
    touch point (q >= 2):                 g = g' = 0,  z(T+) = z(T-) - [0; eta dg/dx]
    terminal: h = 0,  lam(tf) = dphi/dx + (dh/dx)^T nu,  (free tf) H(tf) + dphi/dt = 0

(see `indirect.singular` and `indirect.state_constraints` for the singular and boundary
laws, derived by AD). The unknowns ``[Z; T; tf; nu; eta]`` are seeded at every node from a
trajectory with a costate (the direct solution's), the Newton iteration is damped
(minimum-norm least-squares steps, backtracking that keeps the junction times ordered) with
the exact Jacobian of the RK4-discretised flow by CasADi AD.

References
----------
H. J. Oberle, W. Grimm, "BNDSCO: a program for the numerical solution of optimal control
problems", DLR report 515-89/22, 1989 (multi-point BVPs with switching and junction
conditions). R. Bulirsch, F. Montrone, H. J. Pesch, "Abort landing in the presence of
windshear as a minimax optimal control problem", JOTA 70, 1991 (junction conditions).
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from indirect._multiarc_result import Junction, MultiArcResult, _Samples, _Unknowns, assemble_result
from indirect._multiarc_shooting import ResidualSystem
from indirect.arcs_structure import ArcStructure
from indirect.collocation_options import Collocation, CollocationOptions
from indirect.multiarc_collocation import check_options, solve_multiarc_collocation
from indirect.pmp import PMPSystem
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.limits import Deadline, check_time_limit
from ocp.problem import OptimalControlProblem
from ocp.result import SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["Junction", "MultiArcOptions", "MultiArcResult", "solve_multiarc"]


@dataclass(frozen=True, kw_only=True)
class MultiArcOptions:
    """Options of `solve_multiarc` (typos fail at construction).

    Parameters
    ----------
    tolerance : float
        Convergence test ``||r||_inf <= tolerance`` on the (unscaled) residual.
    max_iterations : int
        Newton steps.
    segments : int
        Shooting segments over [0, tf], shared among the arcs by duration (>= 1 per arc).
    steps : int
        RK4 steps per segment. The returned ``integration_error`` compares with twice as many.
    path_tolerance : float
        A free arc violates a path constraint when ``max g > path_tolerance``.
    time_limit : float or None
        Wall seconds from the call (the build included); checked before each Newton step (a
        Jacobian evaluation is not started when the last one would not fit in the time left)
        and each line-search trial. When reached the last iterate comes back with
        `Status.TIME_LIMIT`.
    """

    tolerance: float = 1e-10
    max_iterations: int = 60
    segments: int = 40
    steps: int = 10
    path_tolerance: float = 1e-7
    time_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "time_limit", check_time_limit("options.time_limit", self.time_limit)
        )
        for name in ("tolerance", "path_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ProblemDefinitionError(f"options.{name}", "a finite number > 0", v)
        for name in ("max_iterations", "segments", "steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ProblemDefinitionError(f"options.{name}", "an integer >= 1", v)


def solve_multiarc(
    problem: OptimalControlProblem,
    structure: ArcStructure,
    guess: Trajectory,
    *,
    nu: ArrayLike | None = None,
    jumps: ArrayLike | None = None,
    singular_controls: dict[int, float] | None = None,
    options: MultiArcOptions | CollocationOptions | None = None,
    minimiser: Callable | None = None,
    method: Collocation | None = None,
) -> MultiArcResult:
    """Solve the multi-arc boundary-value problem of ``structure``, seeded from ``guess``.

    Parameters
    ----------
    problem : OptimalControlProblem
    structure : ArcStructure
        Laws and first estimates of the junction times (its ``tf`` seeds a free final time).
    guess : Trajectory
        With a costate (``H = L + lam^T f``): x and lam seed every shooting node (taken from
        the arc the node lies in, so a costate jump at a junction is not smeared).
    nu : array_like (n_h,), optional
        Seed of the terminal multipliers (default 0).
    jumps : sequence of float, optional
        Seeds of the jump multipliers in junction order (default 0).
    singular_controls : dict[int, float], optional
        Value held by a singular channel that PMP leaves free (its switching function vanishes
        identically along the flow, so no derivative yields a law: the torque of a vertical
        ascent); other singular channels follow the AD law.
    options : MultiArcOptions or CollocationOptions, optional
        Multiple shooting: `MultiArcOptions` (tolerances, segments, RK4 steps,
        ``time_limit`` [s]). Collocation: `CollocationOptions` (``tol``, ``bc_tol``,
        ``max_nodes``, ``constraint_tol``, ``time_limit``; no ``smoothing``), default
        ``CollocationOptions(tol=1e-8)``.
    minimiser : callable, optional
        A supplied pointwise minimiser of H (`indirect.PMPSystem`'s ``minimiser=``) for control
        sets that are not boxes. An `indirect.SwitchedMinimiser` has its two laws labelled
        ``"upper"`` (S < 0) and ``"lower"`` (S > 0) on every channel in ``structure``, each
        used exactly on its arcs, with ``S(T-) = 0`` at a switch; a plain callable is used as
        one ``"interior"`` law.
    method : Collocation, optional
        None (default): indirect multiple shooting (damped Newton on the RK4 flow).
        ``Collocation(nodes=...)``: multi-arc collocation by `scipy.integrate.solve_bvp`,
        every arc on its own normalised time ``tau in [0, 1]`` with an initial mesh of
        ``nodes`` points (`indirect.multiarc_collocation`). Both impose the same junction and
        terminal conditions and return the same result.

    Returns
    -------
    MultiArcResult
        Never raises on non-convergence: status MAX_ITERATIONS, NOT_CONVERGED,
        NUMERICAL_ERROR or TIME_LIMIT with the last iterate (collocation also
        MAX_MESH_NODES, `indirect.status_from_bvp`).

    Raises
    ------
    ProblemDefinitionError
        Bad input (before any solve): a structure whose arcs do not match the problem's
        channels or constraints, a guess without a costate.

    Examples
    --------
    Bryson-Denham with the limit ``x1 <= 0.2``, whose optimum touches the constraint once at
    ``t = 1/2`` (closed form: ``J = 2.24``, jump multiplier ``eta = 48 - 192 l = 9.6``;
    Bryson & Ho 1975, Sec. 3.11, and `ocp.bryson_denham_jump`), from the unconstrained
    extremal ``x1 = t - t^2``, ``lam = (0, 2)`` and a first estimate 0.45 of the touch time:

    >>> import numpy as np
    >>> from indirect import Arc, ArcStructure, TouchPoint, solve_multiarc
    >>> from ocp import Trajectory, bryson_denham_problem
    >>> t = np.linspace(0.0, 1.0, 21)
    >>> guess = Trajectory(
    ...     t=t, x=np.vstack([t - t**2, 1 - 2 * t]), u=np.full((1, 21), -2.0),
    ...     costate=np.vstack([np.zeros(21), np.full(21, 2.0)]),
    ... )
    >>> structure = ArcStructure(
    ...     arcs=(Arc(0.0, 1.0, ("interior",)),), touch_points=(TouchPoint(0.45, 0),)
    ... )
    >>> result = solve_multiarc(bryson_denham_problem(0.2), structure, guess)
    >>> print(result.status.name, f"{result.cost:.6f}")
    SOLVED 2.240000
    >>> (touch,) = result.junctions
    >>> print(touch.kind, f"{touch.t:.6f}", f"{touch.eta:.6f}")
    touch 0.500000 9.600000
    """
    if method is not None and not isinstance(method, Collocation):
        raise ProblemDefinitionError("method", "None (shooting) or Collocation(...)", method)
    if method is None:
        options = options or MultiArcOptions()
        if not isinstance(options, MultiArcOptions):
            raise ProblemDefinitionError("options", "MultiArcOptions", type(options))
    if not isinstance(problem, OptimalControlProblem):
        raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
    if not isinstance(structure, ArcStructure):
        raise ProblemDefinitionError("structure", "an ArcStructure", structure)
    if any(len(a.controls) != problem.n_u for a in structure.arcs):
        raise ProblemDefinitionError("structure", f"{problem.n_u} laws per arc", structure)
    if not isinstance(guess, Trajectory) or guess.costate is None:
        raise ProblemDefinitionError("guess", "a Trajectory with a costate", type(guess))
    if method is not None:
        options = check_options(options)
        deadline = Deadline(options.time_limit)  # the build counts, as in shooting
        return solve_multiarc_collocation(
            PMPSystem(problem, minimiser=minimiser), structure, guess, method=method,
            options=options, deadline=deadline, nu=nu, jumps=jumps,
            singular_controls=singular_controls,
        )  # fmt: skip
    assert isinstance(options, MultiArcOptions)
    deadline = Deadline(options.time_limit)
    pmp = PMPSystem(problem, minimiser=minimiser)
    system = ResidualSystem(pmp, structure, options, singular_controls)
    w = system.seed(guess, nu, jumps)
    w, status, detail, iterations = _newton(system, w, options, deadline)
    return _result(system, w, status, detail, iterations, _time.perf_counter() - deadline.start)


def _result(system, w, status, detail, iterations, wall) -> MultiArcResult:
    t, z, u, owner, err = system.sample(w)
    _, T, tf, nu, eta = system.unpack(np.asarray(w, dtype=float))
    # exact laws on each arc: the answer is exact up to the Newton residual and the RK4 error
    # (measured by re-integrating every segment with twice the steps)
    accuracy = Accuracy(
        method="multi-arc",
        state_order=math.inf,
        costate_order=math.inf,
        control_order=math.inf,
        step=0.0,
        solver_tolerance=max(system.options.tolerance, err),
        error_estimate=err,
        error_source="max defect of the segments re-integrated with twice the RK4 steps",
    )
    stats = SolverStats(
        backend="newton (CasADi AD)",
        raw_status=detail,
        iterations=iterations,
        wall_time=wall,
        extra={"unknowns": system.size, "segments": sum(p.segments for p in system.pieces)},
    )
    return assemble_result(
        system, _Samples(t, z, u, owner), _Unknowns(T, float(tf), np.asarray(nu, float), eta),
        status=status, detail=detail, dense=_interpolant(system, t, z, owner),
        path_tolerance=system.options.path_tolerance, method="multi-arc shooting",
        stats=stats, accuracy=accuracy, cost=system.cost(w),
        residual_norm=float(np.max(np.abs(system.residual(w)))), integration_error=err,
    )  # fmt: skip


def _interpolant(system, t, z, owner):
    """``t -> (x, u, p)`` (`ocp.Trajectory.dense`): z = (x, p) linear within the arc holding
    t, so a costate jump at a junction is never smeared across it; u from that arc's law."""
    n, pv = system.n, system.problem.parameter_values
    spans = [(k, t[owner == k]) for k in range(len(system.pieces))]
    ends = np.array([ts[-1] for _, ts in spans])

    def evaluate(tq):
        tq = np.atleast_1d(np.asarray(tq, dtype=float))
        piece = np.minimum(np.searchsorted(ends, tq, side="left"), len(ends) - 1)
        x, p = np.zeros((n, tq.size)), np.zeros((n, tq.size))
        u = np.zeros((system.problem.n_u, tq.size))
        for k, ts in spans:
            sel = piece == k
            if not sel.any():
                continue
            zk = z[:, owner == k]
            zq = np.vstack([np.interp(tq[sel], ts, row) for row in zk])
            u[:, sel] = evaluate_on_grid(system.pieces[k].law.u, tq[sel], zq, pv)[0]
            x[:, sel], p[:, sel] = zq[:n], zq[n:]
        return x, u, p

    return evaluate


def _newton_step(J, r) -> np.ndarray:
    """Solve ``J dw = -r`` by dense LU; minimum-norm least squares where J is singular.

    Dense LAPACK, not SuperLU: the systems have a few hundred unknowns (568 on the ascent), and
    SuperLU's ``spsolve`` crashed the process (SIGSEGV in CI) on the ascent's Jacobian, which the
    held singular torque leaves of rank 564.
    """
    A = J.toarray()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
            return scipy.linalg.solve(A, -r)
    except (scipy.linalg.LinAlgError, scipy.linalg.LinAlgWarning):
        return scipy.linalg.lstsq(A, -r)[0]


def _newton(system, w, options, deadline: Deadline):
    """Damped Newton on r(w) = 0 with the AD Jacobian; returns (w, status, detail, its)."""
    try:
        r = system.residual(w)
    except (RuntimeError, FloatingPointError) as err:
        return w, Status.NUMERICAL_ERROR, f"residual at the seed: {err}", 0
    if not np.all(np.isfinite(r)):
        return w, Status.NUMERICAL_ERROR, "non-finite residual at the seed", 0
    jac_time = 0.0
    for it in range(options.max_iterations + 1):
        norm = float(np.max(np.abs(r)))
        if norm <= options.tolerance:
            return w, Status.SOLVED, f"||r||_inf = {norm:.2e}", it
        if it == options.max_iterations:
            break
        if deadline.expired or deadline.remaining < jac_time:
            # a Jacobian that would not finish in time is not started: the limit is kept to
            # within one residual evaluation instead of one Jacobian
            detail = f"{deadline.message()} after {it} iterations, ||r|| = {norm:.2e}"
            return w, Status.TIME_LIMIT, detail, it
        t_jac = _time.perf_counter()
        J = system.jacobian(w)
        jac_time = _time.perf_counter() - t_jac
        if not np.all(np.isfinite(J.data)):
            return w, Status.NUMERICAL_ERROR, "non-finite Jacobian", it
        dw = _newton_step(J, r)
        alpha, f0 = 1.0, float(r @ r)
        while True:
            trial = w + alpha * dw
            if system.ordered(trial):
                r_t = system.residual(trial)
                if np.all(np.isfinite(r_t)) and r_t @ r_t <= (1 - 1e-4 * alpha) * f0:
                    break
            alpha *= 0.5
            if alpha < 1e-10:
                return w, Status.NOT_CONVERGED, f"line search failed, ||r|| = {norm:.2e}", it
            if deadline.expired:
                detail = f"{deadline.message()} in a line search, ||r|| = {norm:.2e}"
                return w, Status.TIME_LIMIT, detail, it
        w, r = trial, r_t
    return w, Status.MAX_ITERATIONS, f"||r||_inf = {float(np.max(np.abs(r))):.2e}", it
