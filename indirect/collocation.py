"""Indirect collocation: the PMP boundary-value problem solved by `scipy.integrate.solve_bvp`.

For an `OptimalControlProblem` the canonical system of `PMPSystem` (states and costates with
the minimising control substituted) is solved as a boundary-value problem::

    dx/dt   =  f(t, x, u*(t, x, lam))                  x(0) = x0
    dlam/dt = -dH/dx(t, x, u*, lam)                    lam(tf) = dphi/dx + (dh/dx)^T nu
                                                        h(tf, x(tf)) = 0
                                                        H(tf) + dphi/dt + nu^T dh/dt = 0  (free tf)

with the costate convention of the library: minimisation, ``H = L + lam^T f``, so that
``lam(t) = dV/dx`` along the optimum (LQR: ``lam = 2 S x``).

The unknown constants, the terminal multipliers ``nu`` and (for a free final time) ``tf``, are
solve_bvp's parameters ``p = [nu; tf]``. A free final time is handled on the normalised time
``s = t / tf in [0, 1]``, where ``dz/ds = tf * F(s tf, z)``; a fixed final time keeps the
physical time on ``[0, tf]``. The right-hand side, its Jacobians with respect to ``z`` and
``p``, the boundary residual and its Jacobians are CasADi Functions derived by AD from the
problem, evaluated over the whole mesh in one call: no finite differences and no per-node
Python loop. Two evaluators run the same Functions (`CollocationOptions.evaluator`):
`casadi.Function.map` (cached by mesh size), or the C that CasADi generates from them,
looped over the nodes natively and called on numpy buffers (no per-entry conversion; the
default when a C compiler is present). The Jacobians travel as their structural nonzeros and
are scattered into solve_bvp's ``(n, n, m)`` array.

Path constraints ``g <= 0`` are not imposed by the canonical system (PMP with state
constraints is not implemented here); they are checked on the solution, and a violated one
gives `Status.CONSTRAINT_VIOLATED`. A bang-bang channel can be smoothed
(``mid - half tanh(S / eps)``) and the smoothing driven toward zero by continuation
(`CollocationOptions.smoothing`), each solve warm-starting the next.

References
----------
J. Kierzenka, L. F. Shampine, "A BVP solver based on residual control and the MATLAB PSE",
ACM Trans. Math. Softw. 27(3), 2001 (the algorithm of `scipy.integrate.solve_bvp`).
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, ch. 2-3 (terminal constraints and
their multipliers, free final time, H constant along autonomous extremals).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_bvp
from scipy.interpolate import CubicHermiteSpline

from indirect._bvp_functions import BVPFunctions, build_bvp_functions, bvp_callbacks
from indirect.collocation_options import (
    Collocation,
    CollocationOptions,
    _positive,
    status_from_bvp,
)
from indirect.pmp import PMPSystem
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.limits import Deadline, TimeLimitReached
from ocp.problem import FixedTime, OptimalControlProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["ContinuationStep", "CollocationResult", "CollocationSolver", "solve_collocation"]


@dataclass(frozen=True, kw_only=True)
class ContinuationStep:
    """One solve of the smoothing continuation (`CollocationOptions.smoothing`).

    Attributes
    ----------
    smoothing : float
        eps of the step (0: the exact bang-bang law).
    raw_status : int or str
        solve_bvp's status code (``"time-limit"`` when the clock stopped it).
    mesh_nodes : int
        Nodes of the step's final mesh.
    """

    smoothing: float
    raw_status: int | str
    mesh_nodes: int


@dataclass(frozen=True, kw_only=True, eq=False)
class _WarmStart:
    """A converged step's mesh, solution and parameters, the next step's initial iterate."""

    mesh: np.ndarray
    y: np.ndarray
    p: np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)
class CollocationResult(SolveResult):
    """Outcome of `solve_collocation` (a `SolveResult`).

    Attributes
    ----------
    trajectory : Trajectory
        States, minimising controls and costates ``lam`` (``H = L + lam^T f``,
        ``lam = dV/dx``) on the final mesh, in physical time [s]. On failure: the last
        iterate (``None`` only when it was not finite).
    nu : ndarray, shape (n_h,)
        Terminal multipliers: ``lam(tf) = dphi/dx + (dh/dx)^T nu``.
    final_time : float
        tf [s] (the fixed one, or the free one found).
    mesh_nodes : int
        Nodes of the final mesh.
    max_residual : float
        Largest relative RMS collocation residual over the mesh intervals (solve_bvp's
        ``rms_residuals``), to compare with ``tol``.
    bc_residual : float
        Largest absolute boundary residual (initial state, transversality, free-tf condition).
    hamiltonian : ndarray, shape (N,)
        H(t, x, u*, lam) on the mesh; constant on an autonomous extremal.
    continuation : tuple of ContinuationStep
        The smoothing continuation's steps, in order (one step without smoothing).
    """

    nu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    final_time: float = 0.0
    mesh_nodes: int = 0
    max_residual: float = float("inf")
    bc_residual: float = float("inf")
    hamiltonian: np.ndarray = field(default_factory=lambda: np.zeros(0))
    continuation: tuple[ContinuationStep, ...] = ()

    @property
    def hamiltonian_drift(self) -> float:
        """``max H - min H`` on the mesh (0 for an exact autonomous extremal)."""
        return float(np.ptp(self.hamiltonian)) if self.hamiltonian.size else float("inf")


def _guess_trajectory(guess) -> Trajectory | None:
    if guess is None or isinstance(guess, Trajectory):
        return guess
    traj = getattr(guess, "trajectory", None)
    if isinstance(traj, Trajectory):
        return traj
    raise ProblemDefinitionError(
        "guess",
        "a Trajectory, a result with a .trajectory (e.g. a RiccatiResult), or None",
        type(guess).__name__,
    )


class CollocationSolver:
    """Indirect collocation for one problem, built once and solved many times.

    Building derives the PMP system and the vectorised CasADi Functions; `solve` runs
    solve_bvp from a warm start. `solve_collocation` is the one-call form.

    Parameters
    ----------
    problem : OptimalControlProblem
    method : Collocation, optional
        The initial mesh (default ``Collocation()``).
    options : CollocationOptions, optional
        Tolerances, mesh limit, continuation, evaluator and time limit (default
        ``CollocationOptions()``).
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u`` in CasADi symbols, passed to `PMPSystem`: needed where
        H's pointwise minimum is not the projected stationary point or bang-bang (a control
        set that is not a box, a non-positive curvature in u).
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        method: Collocation | None = None,
        *,
        options: CollocationOptions | None = None,
        minimiser: Callable | None = None,
    ) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
        method = Collocation() if method is None else method
        if not isinstance(method, Collocation):
            raise ProblemDefinitionError("method", "a Collocation(...)", method)
        options = CollocationOptions() if options is None else options
        if not isinstance(options, CollocationOptions):
            raise ProblemDefinitionError("options", "a CollocationOptions(...)", options)
        if minimiser is not None and not callable(minimiser):
            raise ProblemDefinitionError(
                "minimiser", "a callable (t, x, lam, params) -> u", minimiser
            )
        self.problem, self.method, self.options = problem, method, options
        self.free_time = problem.final_time.is_free
        self.minimiser = minimiser
        self._systems = [
            build_bvp_functions(
                problem,
                PMPSystem(problem, smoothing=eps, minimiser=minimiser),
                free_time=self.free_time,
                evaluator=options.evaluator,
            )
            for eps in options.smoothing or (0.0,)
        ]
        self.n_nu = self._systems[0].pmp.n_nu

    # -- initial guess --------------------------------------------------------------------
    def _initial(self, guess, nu, tf):
        prob = self.problem
        n_x = prob.n_x
        traj = _guess_trajectory(guess)
        if tf is not None:
            tf = _positive("tf", tf)
            if not self.free_time:
                if not np.isclose(tf, prob.final_time.tf, rtol=1e-12, atol=0):
                    raise ProblemDefinitionError(
                        "tf", f"None or the fixed final time {prob.final_time.tf}", tf
                    )
            else:
                lo, hi = prob.final_time.bounds
                if not lo <= tf <= hi:
                    raise ProblemDefinitionError("tf", f"a guess in [{lo}, {hi}] s", tf)
        if traj is None:
            T = prob.final_time.guess if tf is None else tf
            t = np.linspace(0.0, T, self.method.nodes)
            x = np.repeat(prob.initial_state[:, None], t.size, axis=1)
            lam = np.zeros_like(x)
        else:
            if traj.n_x != n_x:
                raise ProblemDefinitionError("guess.x", f"{n_x} states", f"{traj.n_x} states")
            if abs(traj.t0) > 1e-12 * max(1.0, traj.tf):
                raise ProblemDefinitionError("guess.t", "a grid starting at t = 0", traj.t0)
            keep = np.concatenate([[True], np.diff(traj.t) > 0])  # solve_bvp: strictly increasing
            t, x = traj.t[keep], traj.x[:, keep]
            lam = np.zeros_like(x) if traj.costate is None else traj.costate[:, keep]
            if t.size < 2:
                raise ProblemDefinitionError("guess.t", "two distinct times", traj.t)
            T = t[-1] if tf is None else tf
            if not self.free_time and not np.isclose(
                t[-1], prob.final_time.tf, rtol=1e-9, atol=1e-12
            ):
                raise ProblemDefinitionError(
                    "guess.t", f"a grid ending at tf = {prob.final_time.tf} s", t[-1]
                )
        if nu is None:
            nu = np.zeros(self.n_nu)
        else:
            nu = np.asarray(nu, dtype=float).ravel()
            if nu.size != self.n_nu or not np.all(np.isfinite(nu)):
                raise ProblemDefinitionError("nu", f"{self.n_nu} finite multipliers", nu)
        if self.free_time:
            mesh = t / t[-1]
            p = np.concatenate([nu, [T]])
        else:
            mesh = t
            p = nu
        return mesh, np.vstack([x, lam]), p

    # -- solve ----------------------------------------------------------------------------
    def solve(
        self,
        guess: object = None,
        *,
        nu: ArrayLike | None = None,
        tf: float | None = None,
    ) -> CollocationResult:
        """Solve from a warm start (see `solve_collocation` for the arguments).

        Parameters
        ----------
        guess : Trajectory, result with ``.trajectory``, or None
            The warm start: its grid is the initial mesh, its states and costates the
            initial iterate (None: constant initial state, zero costate).
        nu : array_like, shape (n_h,), optional
            Guess of the terminal multipliers (default zeros).
        tf : float, optional
            Guess of a free final time [s].

        Returns
        -------
        CollocationResult
            As `solve_collocation`.
        """
        mesh, y, p = self._initial(guess, nu, tf)
        n_x = self.problem.n_x
        t_guess = mesh * p[-1] if self.free_time else mesh
        # a curvature in u that depends on (t, x, lam) is checked where it is known: here on
        # the warm start, and on the solution below (`PMPSystem.check_curvature`)
        self._systems[-1].pmp.check_curvature(t_guess, y[:n_x], y[n_x:])
        history: list[ContinuationStep] = []
        wall = 0.0
        deadline = Deadline(self.options.time_limit)
        warm: _WarmStart | None = _WarmStart(mesh=mesh, y=y, p=p)
        for system in self._systems:
            assert warm is not None  # the loop breaks as soon as a step gives none
            result, warm = self._solve_one(system, warm, deadline)
            wall += result.stats.wall_time
            history.append(
                ContinuationStep(
                    smoothing=system.pmp.smoothing,
                    raw_status=result.stats.raw_status,
                    mesh_nodes=result.mesh_nodes,
                )
            )
            # A converged step warm-starts the next, even if its extremal violates a path
            # constraint (only the last step's verdict counts); anything else ends the homotopy.
            converged = result.status in (Status.SOLVED, Status.CONSTRAINT_VIOLATED)
            if not converged or warm is None:
                break
        tr = result.trajectory
        if tr is not None and tr.costate is not None:  # the costate is always set here
            self._systems[-1].pmp.check_curvature(tr.t, tr.x, tr.costate)
        detail = result.detail
        if len(history) < len(self._systems):
            stopped = f"continuation stopped at smoothing eps = {history[-1].smoothing:g}"
            detail = _join(detail, stopped)
        stats = replace(result.stats, wall_time=wall)
        return replace(result, detail=detail, stats=stats, continuation=tuple(history))

    def _run_bvp(self, system: BVPFunctions, warm: _WarmStart, deadline: Deadline):
        """solve_bvp from ``warm``: its solution (or the last iterate when the clock stopped
        it, as an `_Iterate` with solve_bvp's own C1 interpolant), and the status."""
        k, n = system.k, 2 * self.problem.n_x
        last: dict[str, Any] = {"x": warm.mesh, "y": warm.y, "p": warm.p if k else None}
        fun, fun_jac, bc, bc_jac = bvp_callbacks(system, n, deadline, last)
        o = self.options
        try:
            sol = solve_bvp(fun, bc, warm.mesh, warm.y, p=warm.p if k else None, fun_jac=fun_jac,
                            bc_jac=bc_jac, tol=o.tol, bc_tol=o.bc_tol, max_nodes=o.max_nodes,
                            verbose=o.verbose)  # fmt: skip
            return sol, status_from_bvp(sol.status)
        except TimeLimitReached as err:
            it = _Iterate(x=last["x"], y=last["y"], p=last["p"], message=str(err))
            # The iterate is sampled without the clock (one vectorised evaluation), with the
            # C1 cubic interpolant solve_bvp itself would return for it.
            fun = bvp_callbacks(system, n, Deadline(None), {})[0]
            f_nodes = fun(it.x, it.y, it.p if k else None)
            it.sol = CubicHermiteSpline(it.x, it.y, f_nodes, axis=1)
            return it, Status.TIME_LIMIT

    def _solve_one(
        self, system: BVPFunctions, warm: _WarmStart, deadline: Deadline
    ) -> tuple[CollocationResult, _WarmStart | None]:
        """One step of the continuation: its result, and the warm start of the next step
        (None when the iterate carries no trajectory)."""
        prob = self.problem
        t0 = time.perf_counter()
        sol, status = self._run_bvp(system, warm, deadline)
        wall = time.perf_counter() - t0
        p_out = np.zeros(0) if sol.p is None else np.asarray(sol.p, float)
        nu = p_out[: self.n_nu]
        ft = prob.final_time
        T = ft.tf if isinstance(ft, FixedTime) else float(p_out[self.n_nu])
        raw = sol.status if isinstance(sol, _Iterate) else int(sol.status)
        stats = SolverStats(
            backend="solve_bvp", raw_status=raw, iterations=int(sol.niter), wall_time=wall
        )
        finite = np.all(np.isfinite(sol.y)) and np.all(np.isfinite(p_out)) and np.isfinite(T)
        if not finite or T <= 0:
            return self._no_trajectory(sol, status, stats, nu, T, bool(finite)), None
        t = sol.x * T if self.free_time else sol.x
        x, lam = sol.y[: prob.n_x], sol.y[prob.n_x :]
        u, H, L_nodes = system.along(t, sol.y)
        cost = self._cost(system, sol, t, T, L_nodes.ravel())
        bc = bvp_callbacks(system, 2 * prob.n_x, Deadline(None), {})[2]
        bc_res = float(np.max(np.abs(bc(sol.y[:, 0], sol.y[:, -1], sol.p if system.k else None))))
        max_res = float(np.max(sol.rms_residuals)) if sol.rms_residuals.size else np.inf
        detail = sol.message
        if status is Status.SOLVED:
            violation = self._violation(t, x, u, T)
            if violation:
                status, detail = Status.CONSTRAINT_VIOLATED, violation
        traj = Trajectory.labelled(
            prob, t=t, x=x, u=u, costate=lam,
            meta={"method": "collocation", "smoothing": system.pmp.smoothing},
            dense=_dense(system, sol, prob.n_x, T if self.free_time else 1.0),
        )  # fmt: skip
        stats = replace(stats, extra={"rms_residuals": np.asarray(sol.rms_residuals)})
        result = CollocationResult(
            problem_name=prob.name,
            method=self.method.name,
            status=status,
            trajectory=traj,
            cost=cost,
            stats=stats,
            detail=detail,
            nu=nu,
            final_time=T,
            mesh_nodes=int(sol.x.size),
            max_residual=max_res,
            bc_residual=bc_res,
            hamiltonian=H.ravel(),
            # solve_bvp: fourth-order collocation whose mesh adapts until every interval's
            # relative RMS residual is below tol; the largest one is its error estimate
            accuracy=Accuracy(
                method=self.method.name,
                state_order=4,
                costate_order=4,
                control_order=4,
                step=float(np.max(np.diff(t))),
                solver_tolerance=self.options.tol,
                error_estimate=max(max_res, bc_res),
                error_source="solve_bvp residual",
            ),
        )
        p_warm = np.zeros(0) if sol.p is None else np.asarray(sol.p, float)
        return result, _WarmStart(mesh=sol.x, y=sol.y, p=p_warm)

    def _no_trajectory(self, sol, status, stats, nu, T, finite: bool) -> CollocationResult:
        """The result of an iterate no trajectory can carry: a non-finite one, or a free final
        time that went non-positive (the other root of H(tf) = 0, typically)."""
        if not finite:
            bad, why = Status.NUMERICAL_ERROR, "the last iterate is not finite"
        else:
            bad, why = Status.CONSTRAINT_VIOLATED, f"tf = {T:.6g} s <= 0"
        return CollocationResult(
            problem_name=self.problem.name,
            method=self.method.name,
            status=bad if status.success else status,
            trajectory=None,
            cost=None,
            stats=stats,
            detail=_join(sol.message, why),
            nu=nu if finite else np.zeros(self.n_nu),
            final_time=T if np.isfinite(T) else 0.0,
            mesh_nodes=int(sol.x.size),
        )

    def _cost(self, system: BVPFunctions, sol, t, T, L_nodes) -> float:
        """J = phi(tf, x(tf)) + integral L dt by Simpson's rule on each mesh interval.

        The interval midpoints come from solve_bvp's C1 cubic interpolant, so the quadrature
        error is of the order of the collocation error (O(h^4)), not the trapezoid's O(h^2).
        """
        prob = self.problem
        s_mid = 0.5 * (sol.x[1:] + sol.x[:-1])
        t_mid = s_mid * T if self.free_time else s_mid
        L_mid = system.along(t_mid, sol.sol(s_mid))[2].ravel()
        h = np.diff(t)
        integral = float(np.sum(h / 6.0 * (L_nodes[:-1] + 4.0 * L_mid + L_nodes[1:])))
        phi = float(prob.functions.phi(T, sol.y[: prob.n_x, -1], prob.parameter_values))
        return phi + integral

    def _violation(self, t, x, u, T) -> str:
        prob = self.problem
        tol = self.options.constraint_tol
        msgs = []
        if prob.path_constraints.shape[0]:
            g = evaluate_on_grid(prob.functions.g, t, x, u, prob.parameter_values)[0]
            worst = np.max(g, axis=1)
            names = prob.path_constraint_names or tuple(f"g{i}" for i in range(g.shape[0]))
            msgs += [f"{n} = {w:.3g} > 0" for n, w in zip(names, worst) if w > tol]
        if self.free_time:
            lo, hi = prob.final_time.bounds
            if not lo - tol <= T <= hi + tol:
                msgs.append(f"tf = {T:.6g} s outside [{lo}, {hi}]")
        return (
            ("path constraints are not imposed by collocation; " + ", ".join(msgs)) if msgs else ""
        )


def solve_collocation(
    problem: OptimalControlProblem,
    method: Collocation | None = None,
    *,
    options: CollocationOptions | None = None,
    guess: object = None,
    nu: ArrayLike | None = None,
    tf: float | None = None,
    minimiser: Callable | None = None,
) -> CollocationResult:
    """Solve the PMP boundary-value problem of ``problem`` by indirect collocation.

    Parameters
    ----------
    problem : OptimalControlProblem
        Any problem whose Hamiltonian `PMPSystem` can minimise (box-projected quadratic with
        positive curvature, or bang-bang channels), or any problem with ``minimiser``.
    method : Collocation, optional
        The initial mesh (default ``Collocation()``).
    options : CollocationOptions, optional
        Tolerances, mesh limit, continuation, evaluator and time limit (default
        ``CollocationOptions()``).
    guess : Trajectory, result with ``.trajectory``, or None
        Warm start: its time grid becomes the initial mesh (repeated instants dropped), its
        states and costates the initial iterate (a trajectory without costate gives
        ``lam = 0``). A `RiccatiResult` (costate ``2 (S x + v)``) or any solver's result
        works. ``None``: the constant initial state with zero costate on ``method.nodes``
        uniform nodes over [0, tf guess]. For a fixed final time the grid must span [0, tf].
    nu : array_like, shape (n_h,), optional
        Guess of the terminal multipliers (default zeros).
    tf : float, optional
        Guess of a free final time [s] (default: the guess's end time, else
        ``problem.final_time.guess``).
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u`` (CasADi), the pointwise minimiser of H over the
        control set, for problems the automatic classification refuses (see `PMPSystem`).

    Returns
    -------
    CollocationResult
        ``status`` from solve_bvp's code (`status_from_bvp`), then `Status.CONSTRAINT_VIOLATED`
        if a path constraint or the tf bounds fail on a converged solution. On failure the
        last iterate is returned with its residuals; no exception.

    Raises
    ------
    ProblemDefinitionError
        Bad problem, method, options or warm start (before any solve); a stationary-point
        control law whose curvature in u is not positive (constant: before any solve; state-
        or costate-dependent: on the warm start or the solution), asking for ``minimiser=``.
    SolverError
        solve_bvp returned an undocumented status.

    Notes
    -----
    The costate convention: ``H = L + lam^T f``, ``lam(t) = dV/dx`` (LQR: ``lam = 2 S x``).

    Examples
    --------
    The scalar LQ problem ``min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2``,
    ``dx/dt = 0.7 x + 1.3 u``, ``x(0) = 1.5``, whose optimum is known in closed form (the
    scalar Riccati equation solved by separation of variables, as in
    ``tests/indirect/test_riccati.py``): ``V(0, x0) = S(0) x0^2 = 2.258418`` and
    ``p(0) = 2 S(0) x0 = 3.011224``.
    Collocation from the constant guess on 11 uniform nodes (solve_bvp refines the mesh to
    its tolerance):

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from indirect import Collocation, solve_collocation
    >>> result = solve_collocation(problem, Collocation(nodes=11))
    >>> print(result.status.name, f"{result.cost:.6f}")
    SOLVED 2.258418
    >>> print(f"{result.trajectory.costate[0, 0]:.6f}")  # lam(0), shape (n_x, N) = (1, N)
    3.011224
    """
    return CollocationSolver(problem, method, options=options, minimiser=minimiser).solve(
        guess, nu=nu, tf=tf
    )


@dataclass
class _Iterate:
    """solve_bvp's current iterate when the time limit stopped it (fields as its result)."""

    x: np.ndarray
    y: np.ndarray
    p: np.ndarray | None
    message: str
    status: str = "time-limit"
    niter: int = 0
    rms_residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sol: object = None


def _join(a: str, b: str) -> str:
    return f"{a}; {b}" if a else b


def _dense(system: Any, sol: Any, n: int, scale: float) -> Callable | None:
    """``t -> (x, u, lam)`` on solve_bvp's own C1 cubic (`ocp.Trajectory.dense`), the control
    from the minimiser along it; ``scale`` maps the clock to solve_bvp's (T for a free final
    time, solved on s = t / T). None for an iterate without the cubic (a time limit)."""
    cubic = getattr(sol, "sol", None)
    if not callable(cubic):
        return None

    def evaluate(tq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y = cubic(np.asarray(tq, dtype=float) / scale)
        return y[:n], system.along(tq, y)[0], y[n:]

    return evaluate
