"""Indirect single and multiple shooting on the canonical system of Pontryagin's principle.

The two-point boundary-value problem of `PMPSystem` (costate convention: minimisation,
``H = L + lam^T f``, ``lam(t) = dV/dx`` along the optimum)::

    dx/dt = f(t, x, u*),   dlam/dt = -dH/dx(t, x, u*, lam),   x(0) = x0
    h(tf, x(tf)) = 0,      lam(tf) = dphi/dx + (dh/dx)^T nu
    H(tf) + dphi/dt + nu^T dh/dt = 0                     (free final time only)

is solved for the unknowns ``w = [lam(0); nu; tf]`` (single shooting) or
``w = [lam(0); z_1; ...; z_{K-1}; nu; tf]`` with node states ``z_k = [x; lam](t_k)`` and
continuity residuals (multiple shooting), by a damped Newton iteration (minimum-norm
least-squares steps, Armijo backtracking, tf kept in its bounds) with the exact
Jacobian: variational equations of the canonical system (AD Jacobian) with the jump condition
at switching events (see `indirect._arcs`), and AD Jacobians of the transversality residual.
No finite differences are used.

Bang-bang channels switch at integration events on their switching functions; a smoothed law
(``smoothing=eps``) is available as a homotopy. Seeded multi-start reports how many starts
converged; among converged starts the cheapest one that satisfies the problem's path
constraints ``g <= 0`` is returned. A converged extremal that violates a path constraint comes
back with `Status.CONSTRAINT_VIOLATED`; no converged start gives `Status.NOT_CONVERGED` (or
`Status.MAX_ITERATIONS`) with the best iterate and its residual -- never an exception.

References
----------
J. Stoer, R. Bulirsch, *Introduction to Numerical Analysis*, 3rd ed., Springer 2002, 7.3.
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, ch. 2-3 (transversality, free tf).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from indirect._shooter import NewtonOutcome, Shooter, normalise_start
from indirect.pmp import PMPSystem
from indirect.shooting_methods import (
    IndirectMultipleShooting,
    ShootingMethod,
    ShootingOptions,
    SingleShooting,
)
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.limits import Deadline
from ocp.problem import FixedTime, OptimalControlProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.tolerances import SINGULAR_SHOOTING
from ocp.trajectory import Trajectory

__all__ = ["StartReport", "ShootingResult", "ShootingSolver", "solve_shooting"]


@dataclass(frozen=True, kw_only=True)
class StartReport:
    """Outcome of one start of a multi-start: status, residual norm (inf), cost, final time.

    Parameters
    ----------
    index : int
        The start's position (given guesses first).
    status : Status
        How its Newton iteration ended.
    residual_norm : float
        The shooting residual's norm at its last iterate (inf when the flow failed).
    cost : float or None
        Its cost (None without a trajectory).
    final_time : float
        Its final time [s].
    feasible : bool
        Whether its path-constraint violation is within ``ShootingOptions.path_tolerance``.
    detail : str
        The specific reason behind ``status``.
    """

    index: int
    status: Status
    residual_norm: float
    cost: float | None
    final_time: float
    feasible: bool
    detail: str = ""


@dataclass(frozen=True, kw_only=True, eq=False)
class ShootingResult(SolveResult):
    """Result of `solve_shooting`.

    Attributes
    ----------
    trajectory : Trajectory
        States, controls and costates (``costate`` with ``H = L + lam^T f``,
        ``lam = dV/dx``); a switching time appears twice in ``t`` (control before/after).
        On failure: the best iterate's propagation (possibly partial).
    nu : ndarray, shape (n_h,)
        Multipliers of the terminal manifold in ``lam(tf) = dphi/dx + (dh/dx)^T nu``.
    final_time : float
        tf [s].
    initial_costate : ndarray, shape (n_x,)
    switch_times : tuple of (float, int)
        ``(t_s, channel)`` of every bang-bang switch, in time order.
    residual : ndarray
        The shooting residual at the returned iterate (terminal block last).
    residual_norm : float
        ``||residual||_inf``.
    starts_tried, starts_converged : int
    starts : tuple of StartReport
    singular_channels : tuple of int
        Affine channels whose switching function vanishes along the extremal.
    max_path_violation : float
        ``max g`` over the samples (<= 0 when every path constraint holds).
    """

    nu: np.ndarray
    final_time: float
    initial_costate: np.ndarray
    switch_times: tuple[tuple[float, int], ...] = ()
    residual: np.ndarray
    residual_norm: float
    starts_tried: int = 1
    starts_converged: int = 0
    starts: tuple[StartReport, ...] = ()
    singular_channels: tuple[int, ...] = ()
    max_path_violation: float = 0.0


# ----------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True, eq=False)
class _Candidate:
    """One tried start: its Newton outcome and, once sampled, its trajectory and cost.

    ``traj`` is None (and ``cost`` None, ``violation`` inf) for a start that did not converge
    and has not been sampled: only the returned best iterate is.
    """

    index: int
    newton: NewtonOutcome
    norm: float
    traj: Trajectory | None = None
    switches: tuple[tuple[float, int], ...] = ()
    cost: float | None = None
    violation: float = math.inf
    feasible: bool = False

    @property
    def solved(self) -> bool:
        return self.newton.status is Status.SOLVED


def _inf_norm(r: np.ndarray | None) -> float:
    if r is None:
        return math.inf
    return float(np.max(np.abs(r))) if r.size else 0.0


def _validate_method(method: object) -> ShootingMethod:
    if not isinstance(method, (SingleShooting, IndirectMultipleShooting)):
        raise ProblemDefinitionError(
            "method", "SingleShooting() or IndirectMultipleShooting(segments=...)", method
        )
    return method


def _validate_options(options: object) -> ShootingOptions:
    if options is None:
        return ShootingOptions()
    if not isinstance(options, ShootingOptions):
        raise ProblemDefinitionError("options", "a ShootingOptions(...)", options)
    return options


def _validate_costate(problem: OptimalControlProblem, initial_costate) -> np.ndarray:
    n = problem.n_x
    if initial_costate is None:
        return np.zeros((1, n))
    try:
        lam = np.atleast_2d(np.asarray(initial_costate, dtype=float))
    except (TypeError, ValueError):
        raise ProblemDefinitionError(
            "initial_costate", f"an array of shape ({n},) or (k, {n})", initial_costate
        ) from None
    if lam.ndim != 2 or lam.shape[1] != n or not np.all(np.isfinite(lam)):
        raise ProblemDefinitionError(
            "initial_costate", f"finite values of shape ({n},) or (k, {n})", np.shape(lam)
        )
    return lam


def _validate_tf(problem: OptimalControlProblem, tf, k: int) -> np.ndarray:
    ft = problem.final_time
    if tf is None:
        return np.full(k, ft.guess)
    if not ft.is_free:
        raise ProblemDefinitionError(
            "tf", "None for a fixed-final-time problem (tf is the problem's)", tf
        )
    try:
        tfs = np.broadcast_to(np.asarray(tf, dtype=float).ravel(), (k,)).copy()
    except (TypeError, ValueError):
        raise ProblemDefinitionError("tf", f"a number or {k} numbers", tf) from None
    lo, hi = ft.bounds
    if not np.all(np.isfinite(tfs)) or np.any(tfs < lo) or np.any(tfs > hi):
        raise ProblemDefinitionError("tf", f"guesses in the bounds [{lo}, {hi}]", tf)
    return tfs


def _validate(problem, initial_costate, nu, tf, starts, seed):
    """The solve-time guesses, checked: ``(lam rows (k, n_x), tf guesses (k,), nu or None)``."""
    lam = _validate_costate(problem, initial_costate)
    k = lam.shape[0]
    tfs = _validate_tf(problem, tf, k)
    n_h = problem.terminal_expression.shape[0]
    if nu is not None:
        nu = np.asarray(nu, dtype=float).ravel()
        if nu.size != n_h or not np.all(np.isfinite(nu)):
            raise ProblemDefinitionError("nu", f"{n_h} finite values", nu)
    if not isinstance(starts, int) or isinstance(starts, bool) or starts < 1:
        raise ProblemDefinitionError("starts", "an integer >= 1", starts)
    if initial_costate is not None and k > 1 and starts not in (1, k):
        raise ProblemDefinitionError(
            "starts", f"1 or {k} (the number of rows of initial_costate)", starts
        )
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
        raise ProblemDefinitionError("seed", "an integer or None", seed)
    return lam, tfs, nu


class ShootingSolver:
    """Build once, solve many: the shooting machinery of one problem, method and options.

    Building (PMP system, canonical field, variational equations, CasADi buffers and
    integrators) happens once in the constructor; `solve` then runs multi-start shooting
    from any guesses. `solve_shooting` is ``ShootingSolver(...).solve(...)``.

    Parameters
    ----------
    problem : OptimalControlProblem
    method : SingleShooting or IndirectMultipleShooting, default SingleShooting()
    options : ShootingOptions, optional
        Tolerances, integrator, homotopy and time limit (default ``ShootingOptions()``).
    singular_controls : dict[int, float], optional
        Affine channels held at a value (a singular channel), passed to `PMPSystem`.
    minimiser : callable, optional
        Problem-supplied minimiser of H for non-box control sets, passed to `PMPSystem`.

    Attributes
    ----------
    pmp : PMPSystem
    build_time : float
        Seconds spent in the constructor.
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        method: ShootingMethod | None = None,
        *,
        options: ShootingOptions | None = None,
        singular_controls: dict[int, float] | None = None,
        minimiser: Callable | None = None,
    ) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
        method = _validate_method(SingleShooting() if method is None else method)
        o = _validate_options(options)
        self.problem, self.method, self.options = problem, method, o
        t_build = _time.perf_counter()
        self.pmp = PMPSystem(
            problem, smoothing=o.smoothing, minimiser=minimiser, singular_controls=singular_controls
        )
        self.shooter = Shooter(problem, method, self.pmp, o)
        # Homotopy stages only steer a start toward the right switching structure: they are
        # solved loosely (residual 1e-4, integration rtol 1e-6, at most 30 Newton steps); the
        # final exact stage alone decides convergence, at the method's own tolerances.
        loose = replace(
            o,
            tolerance=max(o.tolerance, 1e-4),
            rtol=max(o.rtol, 1e-6),
            atol=max(o.atol, 1e-8),
            max_iterations=min(o.max_iterations, 30),
        )
        self.stages = [
            Shooter(
                problem,
                method,
                PMPSystem(
                    problem, smoothing=eps, minimiser=minimiser, singular_controls=singular_controls
                ),
                loose,
            )
            for eps in o.homotopy
        ]
        self.build_time = _time.perf_counter() - t_build

    def solve(
        self,
        *,
        initial_costate: ArrayLike | None = None,
        nu: ArrayLike | None = None,
        tf: ArrayLike | None = None,
        starts: int = 1,
        seed: int | None = 0,
    ) -> ShootingResult:
        """Multi-start shooting from the given guesses (see `solve_shooting`).

        Parameters
        ----------
        initial_costate : array_like, shape (n_x,) or (k, n_x), optional
            Guess of lam(0) (default zeros); k rows are k explicit starts.
        nu : array_like, shape (n_h,), optional
            Guess of the manifold multipliers (default: least squares on lam(tf)).
        tf : float or array_like (k,), optional
            Guess of a free final time [s].
        starts : int
            Total number of starts (the given guesses first, then random ones).
        seed : int or None
            Seed of the random starts (``numpy.random.default_rng``).

        Returns
        -------
        ShootingResult
            The best start's solution (costate ``lam = dV/dx``, ``H = L + lam^T f``) and a
            `StartReport` per start tried.
        """
        lam, tfs, nu = _validate(self.problem, initial_costate, nu, tf, starts, seed)
        t_start = _time.perf_counter()
        deadline = Deadline(self.options.time_limit)
        for sh in (self.shooter, *self.stages):
            sh.deadline = deadline
        guesses = self._guesses(lam, tfs, starts, seed)
        tried: list[_Candidate] = []
        total_nfev = 0
        for i, (lam0, tf0) in enumerate(guesses):
            if tried and deadline.expired:
                break  # no new start after the time limit (the tried ones are reported)
            newton, nfev = self._run_start(lam0, float(tf0), nu, deadline)
            total_nfev += nfev
            tried.append(self._candidate(i, newton, tried, deadline))
        best, status, detail = self._choose(tried, len(guesses), deadline)
        return self._result(best, status, detail, tried, total_nfev, t_start)

    # -- the steps of a solve ------------------------------------------------------------
    def _guesses(self, lam, tfs, starts, seed) -> list[tuple[np.ndarray, float]]:
        """The given starts, then random ones up to ``starts`` (see `solve_shooting`)."""
        guesses = [(lam[i], float(tfs[i])) for i in range(lam.shape[0])]
        rng = np.random.default_rng(seed)
        ft = self.problem.final_time
        while len(guesses) < starts:
            lam0 = rng.normal(0.0, self.options.costate_scale, self.problem.n_x)
            tfr = float(ft.tf) if isinstance(ft, FixedTime) else float(rng.uniform(*ft.bounds))
            guesses.append((normalise_start(self.pmp, lam0), tfr))
        return guesses

    def _run_start(self, lam0, tf0, nu, deadline) -> tuple[NewtonOutcome, int]:
        """The homotopy stages (each warm-starting the next), then the exact law."""
        first = self.stages[0] if self.stages else self.shooter
        w = first.initial_w(lam0, tf0, nu)
        nfev = 0
        for stage in self.stages:
            outcome = stage.solve_start(w)
            w, nfev = outcome.w, nfev + outcome.iterations
            if deadline.expired:
                break
        outcome = self.shooter.solve_start(w)
        return outcome, nfev + outcome.iterations

    def _candidate(self, index, newton, tried, deadline) -> _Candidate:
        """A converged start sampled (once per distinct extremal); other starts unsampled."""
        cand = _Candidate(index=index, newton=newton, norm=_inf_norm(newton.residual))
        if newton.status is not Status.SOLVED:
            return cand  # sampled only if it ends up as the returned best iterate
        same = [
            o for o in tried if o.solved and np.allclose(o.newton.w, newton.w, rtol=1e-9, atol=1e-9)
        ]
        if same:  # the same extremal again (typical of multi-start): sample it once
            o = same[0]
            return replace(cand, traj=o.traj, switches=o.switches, cost=o.cost,
                           violation=o.violation, feasible=o.feasible)  # fmt: skip
        cand = self._sampled(cand)
        if cand.traj is None or cand.cost is None:  # converged, but out of time to sample it
            newton = replace(
                newton,
                status=Status.TIME_LIMIT,
                raw="time-limit",
                detail=deadline.message() + " while sampling the converged extremal",
            )
            return replace(cand, newton=newton, violation=math.inf, feasible=False)
        return cand

    def _sampled(self, cand: _Candidate) -> _Candidate:
        traj, switches, cost, complete = self.shooter.trajectory(cand.newton.w)
        viol = self.shooter.path_violation(traj)
        return replace(cand, traj=traj, switches=tuple(switches), cost=cost, violation=viol,
                       feasible=viol <= self.options.path_tolerance)  # fmt: skip

    def _choose(self, tried, n_guesses, deadline) -> tuple[_Candidate, Status, str]:
        """Among converged starts the cheapest feasible one, else the cheapest, else the best
        residual; with the solve's status and message."""
        converged = [o for o in tried if o.solved]
        feasible = [o for o in converged if o.feasible]
        if feasible:
            return min(feasible, key=lambda o: o.cost), Status.SOLVED, ""
        if converged:
            best = min(converged, key=lambda o: o.cost)
            name = _worst_constraint(self.problem, self.shooter, best.traj)
            detail = (
                f"every converged extremal violates a path constraint; the cheapest one "
                f"reaches {name} = {best.violation:.3g} > 0"
            )
            return best, Status.CONSTRAINT_VIOLATED, detail
        best = min(tried, key=lambda o: o.norm)
        status = best.newton.status if not best.solved else Status.NOT_CONVERGED
        if deadline.expired and status is not Status.TIME_LIMIT:
            status = Status.TIME_LIMIT  # the remaining starts were never tried
        detail = f"no start of {len(tried)} converged; best ||residual||_inf = {best.norm:.3g}" + (
            f" ({best.newton.detail})" if best.newton.detail else ""
        )
        if len(tried) < n_guesses:
            detail += f"; {deadline.message()} after {len(tried)} of {n_guesses} starts"
        if best.traj is None:
            best = self._sampled(best)
        return best, status, detail

    def _result(self, best, status, detail, tried, total_nfev, t_start) -> ShootingResult:
        shooter, opts, method = self.shooter, self.options, self.method
        lam0, _, nu_b, tf_b = shooter.unpack(best.newton.w)
        traj = best.traj
        singular: tuple[int, ...] = ()
        if traj is not None and status.success:
            singular = tuple(
                self.pmp.singular_channels(traj.t, traj.x, traj.costate, tol=SINGULAR_SHOOTING)
            )
        reports = tuple(
            StartReport(
                index=o.index,
                status=o.newton.status,
                residual_norm=o.norm,
                cost=o.cost,
                final_time=shooter.unpack(o.newton.w)[3],
                feasible=o.feasible,
                detail=o.newton.detail,
            )
            for o in tried
        )
        r = best.newton.residual
        return ShootingResult(
            problem_name=self.problem.name,
            method=method.name,
            status=status,
            trajectory=traj,
            cost=best.cost,
            stats=SolverStats(
                backend="newton+solve_ivp" + ("/cvodes" if opts.integrator == "cvodes" else ""),
                raw_status=best.newton.raw,
                iterations=total_nfev,
                wall_time=_time.perf_counter() - t_start,
                build_time=self.build_time,
                extra={"integrator": opts.integrator, "unknowns": shooter.n_w},
            ),
            detail=detail,
            nu=np.asarray(nu_b, float),
            final_time=float(tf_b),
            initial_costate=np.asarray(lam0, float),
            switch_times=best.switches,
            residual=r if r is not None else np.zeros(0),
            residual_norm=best.norm,
            starts_tried=len(tried),
            starts_converged=sum(o.solved for o in tried),
            starts=reports,
            singular_channels=singular,
            max_path_violation=best.violation,
            # an adaptive integration of the extremal: exact up to its tolerances; the
            # boundary residual measures how well the shooting equations were solved
            accuracy=Accuracy(
                method=method.name,
                state_order=math.inf,
                costate_order=math.inf,
                control_order=math.inf,
                step=0.0,
                solver_tolerance=opts.rtol,
                error_estimate=max(float(best.norm), opts.tolerance),
                error_source="shooting residual",
            ),
        )


def solve_shooting(
    problem: OptimalControlProblem,
    method: ShootingMethod | None = None,
    *,
    options: ShootingOptions | None = None,
    initial_costate: ArrayLike | None = None,
    nu: ArrayLike | None = None,
    tf: ArrayLike | None = None,
    starts: int = 1,
    seed: int | None = 0,
    singular_controls: dict[int, float] | None = None,
    minimiser: Callable | None = None,
) -> ShootingResult:
    """Solve the PMP boundary-value problem of ``problem`` by indirect shooting.

    Parameters
    ----------
    problem : OptimalControlProblem
    method : SingleShooting or IndirectMultipleShooting, default SingleShooting()
    options : ShootingOptions, optional
        Tolerances, integrator, homotopy and time limit (default ``ShootingOptions()``).
    initial_costate : array_like, shape (n_x,) or (k, n_x), optional
        Guess of lam(0) (default zeros). k rows are k explicit starts.
    nu : array_like, shape (n_h,), optional
        Guess of the manifold multipliers; by default fitted by linear least squares to the
        propagated lam(tf) (``lam(tf) = dphi/dx + (dh/dx)^T nu`` is linear in nu).
    tf : float or array_like (k,), optional
        Guess of a free final time [s] (default the problem's ``FreeTime.guess``).
    starts : int
        Total number of starts: the given guess first, then random ones drawn from
        ``numpy.random.default_rng(seed)``: lam(0) ~ N(0, costate_scale^2), tf uniform in
        its bounds; for a free-time autonomous problem each draw is scaled by c > 0 so that
        H(0) = 0 (necessary there, and a positive scale keeps the bang-bang structure).
    seed : int or None
    singular_controls : dict[int, float], optional
        Affine channels held at a value (a singular channel), passed to `PMPSystem`.
    minimiser : callable, optional
        Problem-supplied minimiser of H for non-box control sets, passed to `PMPSystem`.

    Returns
    -------
    ShootingResult
        Costate convention: minimisation, ``H = L + lam^T f``, ``lam = dV/dx``.

    Raises
    ------
    ProblemDefinitionError
        Bad input, before any solve.

    Examples
    --------
    The scalar LQ problem ``min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2``,
    ``dx/dt = 0.7 x + 1.3 u``, ``x(0) = 1.5``, whose optimum is known in closed form (the
    scalar Riccati equation solved by separation of variables, as in
    ``tests/indirect/test_riccati.py``): ``V(0, x0) = S(0) x0^2 = 2.258418`` and
    ``p(0) = 2 S(0) x0 = 3.011224``.
    Single shooting from the default guess ``lam(0) = 0`` reaches both to the integrator's
    tolerance:

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from indirect import solve_shooting
    >>> result = solve_shooting(problem)
    >>> print(result.status.name, f"{result.cost:.6f}")
    SOLVED 2.258418
    >>> print(f"{result.initial_costate[0]:.6f}")  # lam(0) = dV/dx at (0, x0)
    3.011224
    """
    return ShootingSolver(
        problem, method, options=options, singular_controls=singular_controls, minimiser=minimiser
    ).solve(initial_costate=initial_costate, nu=nu, tf=tf, starts=starts, seed=seed)


def _worst_constraint(problem, shooter, traj) -> str:
    G = evaluate_on_grid(shooter.g, traj.t, traj.x, traj.u, shooter.p)[0]
    k = int(np.argmax(np.max(G, axis=1)))
    names = problem.path_constraint_names
    return f"g[{names[k] if names else k}]"
