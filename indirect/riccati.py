"""Finite-horizon Riccati sweeps for linear-quadratic problems (LTI, LTV, affine, tracking).

Any `OptimalControlProblem` whose dynamics are affine and whose costs are quadratic in (x, u)
(checked by AD, not assumed) is reduced to its LQ data, read off by CasADi AD at each time::

    f = A(t) x + B(t) u + c(t)
    L = x^T Q x + u^T R u + 2 x^T N u + 2 q^T x + 2 r^T u + l0          (no 1/2 factors)
    phi = x^T Qf x + 2 qf^T x + phi0

With the value function ``V(t, x) = x^T S x + 2 v^T x + w`` the HJB equation splits into the
Riccati equation, the feedforward equation and the constant (derivation in `_rhs`)::

    -dS/dt = A^T S + S A + Q - (S B + N) R^-1 (B^T S + N^T),          S(tf) = Qf
    -dv/dt = (A - B K)^T v + S c + q - K^T r,                          v(tf) = qf
    -dw/dt = l0 + 2 v^T c - k^T R k,                                   w(tf) = phi0
    u* = -K x - k,   K = R^-1 (B^T S + N^T),   k = R^-1 (B^T v + r)

so the costate is ``p = dV/dx = 2 (S x + v)`` (library convention H = L + p^T f). The seed
report writes ``P = 2 S`` and its feedforward ``s = 2 v``; tracking ``(x - x_ref)^T Q (x - x_ref)``
gives ``q = -Q x_ref`` and the feedforward ``u_ff = -k = -1/2 R^-1 B^T s`` of its Section V.

References
----------
B. D. O. Anderson, J. B. Moore, *Optimal Control: Linear Quadratic Methods*, 1990, ch. 2-4.
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, sec. 5.2.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import NumericFunction, integrate, path_violation, trajectory_cost
from ocp.problem import FixedTime, OptimalControlProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = [
    "LQData",
    "lq_data",
    "RiccatiSweep",
    "riccati_sweep",
    "simulate_closed_loop",
    "RiccatiResult",
    "solve_riccati",
]


class LQData:
    """The LQ data of a problem as CasADi Functions of time (read off by AD).

    ``L = x^T Q x + u^T R u + 2 x^T N u + 2 q^T x + 2 r^T u + l0`` (half the Hessian and
    half the gradient of L at the origin), ``phi = x^T Qf x + 2 qf^T x + phi0``,
    ``dx/dt = A x + B u + c``.

    Parameters
    ----------
    problem : OptimalControlProblem
        Affine dynamics, quadratic costs, a fixed final time and a free terminal state.

    Attributes
    ----------
    dynamics : Function t -> (A, B, c)
    running : Function t -> (Q, R, N, q, r, l0)
    terminal : Function tf -> (Qf, qf, phi0)

    Raises
    ------
    ProblemDefinitionError
        If the dynamics are not affine in (x, u), a cost is not quadratic, the terminal state
        is constrained or the final time is free (a Riccati sweep solves none of those).
    """

    def __init__(self, problem: OptimalControlProblem) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
        if problem.final_time.is_free:
            raise ProblemDefinitionError(
                "final_time", "FixedTime for a Riccati sweep", problem.final_time
            )
        if problem.terminal is not None:
            raise ProblemDefinitionError(
                "terminal", "a free terminal state (None) for a Riccati sweep", problem.terminal
            )
        t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
        pv = ca.DM(problem.parameter_values)
        xu = ca.vertcat(x, u)
        zero_x, zero_u = ca.DM.zeros(problem.n_x), ca.DM.zeros(problem.n_u)

        def at_origin(exprs):
            return [ca.substitute([e], [x, u, p], [zero_x, zero_u, pv])[0] for e in exprs]

        f = problem.dynamics
        A, B = ca.jacobian(f, x), ca.jacobian(f, u)
        if ca.depends_on(ca.vertcat(ca.vec(A), ca.vec(B)), xu):
            raise ProblemDefinitionError(
                "dynamics", "dynamics affine in (x, u) for a Riccati sweep", "nonlinear terms"
            )
        L = problem.running_cost
        Lxu = ca.hessian(L, xu)[0]
        if ca.depends_on(Lxu, xu):
            raise ProblemDefinitionError(
                "running_cost", "a running cost quadratic in (x, u)", "higher-order terms"
            )
        n_x = problem.n_x
        grad = ca.gradient(L, xu)
        Q, R, N = 0.5 * Lxu[:n_x, :n_x], 0.5 * Lxu[n_x:, n_x:], 0.5 * Lxu[:n_x, n_x:]
        q, r = 0.5 * grad[:n_x], 0.5 * grad[n_x:]
        self.dynamics = ca.Function(
            "lq_dynamics", [t], at_origin([A, B, f]), ["t"], ["A", "B", "c"]
        )
        self.running = ca.Function(
            "lq_running",
            [t],
            at_origin([Q, R, N, q, r, L]),
            ["t"],
            ["Q", "R", "N", "q", "r", "l0"],
        )
        phi = problem.terminal_cost
        phixx = ca.hessian(phi, x)[0]
        if ca.depends_on(phixx, x):
            raise ProblemDefinitionError(
                "terminal_cost", "a terminal cost quadratic in x", "higher-order terms"
            )
        self.terminal = ca.Function(
            "lq_terminal",
            [t],
            at_origin([0.5 * phixx, 0.5 * ca.gradient(phi, x), phi]),
            ["tf"],
            ["Qf", "qf", "phi0"],
        )
        self.n_x, self.n_u = problem.n_x, problem.n_u
        self.time_invariant = not any(
            ca.depends_on(e, t) for e in at_origin([A, B, f, Q, R, N, q, r, L])
        )
        self._rhs = self._build_rhs()

    def numeric_rhs(self) -> Callable[[float, np.ndarray], np.ndarray]:
        """``rhs(t, y) -> dy/dt`` as a plain Python callable for `solve_ivp`.

        Time-invariant data (hover LTI) is evaluated once and the equations run in numpy;
        otherwise each call evaluates the CasADi Function through its buffer
        (`NumericFunction`), since a plain call's conversion overhead dominates for small n.

        Returns
        -------
        callable
            ``rhs(t, y)`` with ``y = [vec(S) (column-major), v, w]``, shape (n_x^2 + n_x + 1,):
            the backward Riccati, feedforward and constant equations.
        """
        if not self.time_invariant:
            fun = NumericFunction(self._rhs)
            return lambda t, y: fun(t, y)[0].ravel()
        n = self.n_x
        A, B, c = (np.array(a) for a in self.dynamics(0.0))
        Q, R, N, q, r, l0 = (np.array(a) for a in self.running(0.0))
        c, q, r, l0_value = c.ravel(), q.ravel(), r.ravel(), float(l0.item())
        Rinv = np.linalg.inv(R)

        def rhs(t, y):
            S = y[: n * n].reshape(n, n, order="F")
            S = 0.5 * (S + S.T)
            v = y[n * n : n * n + n]
            K = Rinv @ (B.T @ S + N.T)
            k = Rinv @ (B.T @ v + r)
            dS = -(A.T @ S + S @ A + Q - (S @ B + N) @ K)
            dv = -((A - B @ K).T @ v + S @ c + q - K.T @ r)
            dw = -(l0_value + 2 * v @ c - k @ R @ k)
            return np.concatenate([dS.ravel(order="F"), dv, [dw]])

        return rhs

    def _build_rhs(self) -> ca.Function:
        """Backward RHS of (S, v, w), stacked as y = [vec(S); v; w], as one CasADi Function.

        Derivation: insert V = x'Sx + 2v'x + w in -V_t = min_u {L + V_x' f}. The minimiser is
        u* = -Kx - k; at it the u-terms equal -(Kx + k)' R (Kx + k). Matching the x-quadratic,
        x-linear and constant parts gives the three equations of the module docstring.
        """
        n, m = self.n_x, self.n_u
        t = ca.SX.sym("t")
        y = ca.SX.sym("y", n * n + n + 1)
        S = ca.reshape(y[: n * n], n, n)
        S = 0.5 * (S + S.T)  # keep the integrated S symmetric against round-off
        v = y[n * n : n * n + n]
        A, B, c = self.dynamics(t)
        Q, R, N, q, r, l0 = self.running(t)
        Rinv = ca.inv(R) if m else ca.SX(0, 0)
        K = ca.mtimes(Rinv, ca.mtimes(B.T, S) + N.T)
        k = ca.mtimes(Rinv, ca.mtimes(B.T, v) + r)
        dS = -(ca.mtimes(A.T, S) + ca.mtimes(S, A) + Q - ca.mtimes((ca.mtimes(S, B) + N), K))
        dv = -(ca.mtimes((A - ca.mtimes(B, K)).T, v) + ca.mtimes(S, c) + q - ca.mtimes(K.T, r))
        dw = -(l0 + 2 * ca.dot(v, c) - ca.bilin(R, k, k))
        return ca.Function("riccati_rhs", [t, y], [ca.vertcat(ca.vec(dS), dv, dw)])


def lq_data(problem: OptimalControlProblem) -> LQData:
    """`LQData` of a problem, built once per problem object (problems are immutable).

    Parameters
    ----------
    problem : OptimalControlProblem
        An LQ problem (see `LQData`).

    Returns
    -------
    LQData
        Built once, kept in ``problem.derived``.

    Raises
    ------
    ProblemDefinitionError
        The problem is not LQ, or its final time is free or its terminal state constrained.
    """
    if "lq_data" not in problem.derived:  # kept with the problem (immutable)
        problem.derived["lq_data"] = LQData(problem)
    return problem.derived["lq_data"]


@dataclass(frozen=True, eq=False)
class RiccatiSweep:
    """The backward sweep: S(t), v(t), w(t) as dense interpolants, and the law built on them.

    Costate convention: ``p(t, x) = 2 (S(t) x + v(t))``; the seed report's ``P = 2 S``.

    Parameters
    ----------
    data : LQData
        The problem's LQ data.
    solution : scipy OdeSolution
        The dense output of the backward integration of ``y = [vec(S), v, w]``.
    t0, tf : float
        The interval [s]; a query outside it is clamped.
    nfev : int
        Right-hand-side evaluations of the integration.
    """

    data: LQData
    solution: object  # scipy OdeSolution on [0, tf]
    t0: float
    tf: float
    nfev: int

    # -- pickling: the fields; the memos of the law (`_law_data`, `_law`) fill again on use --
    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_law")}

    def __setstate__(self, state: dict) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)

    def _y(self, t):
        return self.solution(np.clip(t, self.t0, self.tf))

    def S(self, t: float) -> np.ndarray:
        """Riccati matrix S(t), shape (n_x, n_x).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        ndarray, shape (n_x, n_x)
            Symmetric (symmetrised from the integrated values).
        """
        n = self.data.n_x
        S = self._y(float(t))[: n * n].reshape(n, n, order="F")
        return 0.5 * (S + S.T)

    def v(self, t: float) -> np.ndarray:
        """Feedforward vector v(t), shape (n_x,) (the report's s = 2 v).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        ndarray, shape (n_x,)
        """
        n = self.data.n_x
        return self._y(float(t))[n * n : n * n + n]

    def w(self, t: float) -> float:
        """The constant term w(t) of the value function ``V = x^T S x + 2 v^T x + w``.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        float
        """
        return float(self._y(float(t))[-1])

    def _law_data(self, t: float) -> tuple[np.ndarray, ...]:
        """(B, R, N, r) at ``t``; read once when the LQ data do not depend on time.

        A continuous closed loop asks for the law at every right-hand-side evaluation of its
        integrator (thousands of instants): one buffered call each (plain calls converted
        nine DMs to numpy per instant, 45 % of the loop), none when the data are constant.
        """
        constant = self.__dict__.get("_law_constant")
        if constant is not None:
            return constant
        law = self.__dict__.get("_law_function")
        if law is None:  # one Function of t, evaluated through its buffer (`NumericFunction`)
            tau = ca.MX.sym("t")
            _, B, _ = self.data.dynamics(tau)
            _, R, N, _, r, _ = self.data.running(tau)
            law = NumericFunction(ca.Function("lq_law", [tau], [B, R, N, r]))
            self.__dict__["_law_function"] = law
        B, R, N, r = law(t)
        out = (B, R, N, r.ravel())
        if self.data.time_invariant:
            self.__dict__["_law_constant"] = out
        return out

    def _law(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(K(t), u_ff(t)), memoised per instant: closed loops revisit the same grid."""
        t = float(t)
        cache = self.__dict__.setdefault("_law_cache", {})
        if t not in cache:
            B, R, N, r = self._law_data(t)
            n = self.data.n_x
            y = self._y(t)  # S and v from one evaluation of the dense output
            S = y[: n * n].reshape(n, n, order="F")
            S = 0.5 * (S + S.T)
            K = np.linalg.solve(R, B.T @ S + N.T)
            u_ff = -np.linalg.solve(R, B.T @ y[n * n : n * n + n] + r)
            cache[t] = (K, u_ff)
        return cache[t]

    def gain(self, t: float) -> np.ndarray:
        """Feedback gain K(t) = R^-1 (B^T S + N^T), shape (n_u, n_x).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        ndarray, shape (n_u, n_x)
        """
        return self._law(t)[0]

    def feedforward(self, t: float) -> np.ndarray:
        """Feedforward control u_ff(t) = -R^-1 (B^T v + r), shape (n_u,).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        ndarray, shape (n_u,)
        """
        return self._law(t)[1]

    def control(self, t: float, x: ArrayLike) -> np.ndarray:
        """The unconstrained LQ-optimal law u = -K(t) x + u_ff(t).

        Parameters
        ----------
        t : float
            Time [s].
        x : array_like, shape (n_x,)
            State.

        Returns
        -------
        ndarray, shape (n_u,)
            Not clipped to the control box.
        """
        K, u_ff = self._law(t)
        return -K @ np.asarray(x, float) + u_ff

    def costate(self, t: float, x: ArrayLike) -> np.ndarray:
        """p(t, x) = 2 (S(t) x + v(t)) = dV/dx.

        Parameters
        ----------
        t : float
            Time [s].
        x : array_like, shape (n_x,)
            State.

        Returns
        -------
        ndarray, shape (n_x,)
            The costate (minimisation, ``H = L + p^T f``).
        """
        return 2.0 * (self.S(t) @ np.asarray(x, float) + self.v(t))

    def value(self, t: float, x: ArrayLike) -> float:
        """Optimal cost-to-go V(t, x) = x^T S x + 2 v^T x + w.

        Parameters
        ----------
        t : float
            Time [s].
        x : array_like, shape (n_x,)
            State.

        Returns
        -------
        float
            The exact optimum of the unconstrained LQ problem from ``(t, x)``.
        """
        x = np.asarray(x, float)
        return float(x @ self.S(t) @ x + 2 * self.v(t) @ x + self.w(t))

    def terminal_residual(self) -> float:
        """||S(tf) - Qf||_inf + ||v(tf) - qf||_inf (zero up to the integrator's round-off).

        Returns
        -------
        float
            The residual of the terminal conditions (max-abs entries, problem units).
        """
        Qf, qf, _ = (np.array(a) for a in self.data.terminal(self.tf))
        return float(
            np.abs(self.S(self.tf) - Qf).max() + np.abs(self.v(self.tf) - qf.ravel()).max()
        )


def riccati_sweep(
    problem: OptimalControlProblem, *, rtol: float = 1e-10, atol: float = 1e-12
) -> RiccatiSweep:
    """Integrate (S, v, w) backward from tf to 0 with `scipy.integrate.solve_ivp` (DOP853).

    The right-hand side is one CasADi Function of (t, y) (numpy on constant data, see
    `LQData.numeric_rhs`); the dense output interpolates the gains for the forward pass.

    Parameters
    ----------
    problem : OptimalControlProblem
        An LQ problem (see `LQData`).
    rtol, atol : float
        The integrator's relative and absolute tolerances.

    Returns
    -------
    RiccatiSweep
        S, v, w on [0, tf] with the law and the value function built on them.

    Raises
    ------
    ProblemDefinitionError
        The problem is not LQ (`lq_data`).
    """
    data = lq_data(problem)
    ft = problem.final_time
    assert isinstance(ft, FixedTime)  # lq_data refuses a free final time
    tf = ft.tf
    Qf, qf, phi0 = (np.array(a) for a in data.terminal(tf))
    y_f = np.concatenate([Qf.ravel(order="F"), qf.ravel(), np.atleast_1d(phi0).ravel()])
    sol = solve_ivp(
        data.numeric_rhs(), (tf, 0.0), y_f, method="DOP853", rtol=rtol, atol=atol, dense_output=True
    )
    if not sol.success:  # pragma: no cover - smooth linear ODE; a failure here is a bug
        raise RuntimeError(f"Riccati integration failed: {sol.message}")
    return RiccatiSweep(data=data, solution=sol.sol, t0=0.0, tf=tf, nfev=sol.nfev)


def simulate_closed_loop(
    problem: OptimalControlProblem,
    controller: Callable[[float, np.ndarray], np.ndarray],
    t_grid: ArrayLike,
    *,
    initial_state: ArrayLike | None = None,
    saturate: bool = True,
    costate: Callable[[float, np.ndarray], np.ndarray] | None = None,
    hold: bool = True,
) -> tuple[Trajectory, bool]:
    """Fly ``u = controller(t, x)`` on the problem's own dynamics.

    With ``hold`` (default, the seed report's simulation): fixed-step RK4, the control computed
    at the start of each step, clipped to the problem's control box when ``saturate``, and held
    over the step. Without it: the continuous closed loop by `solve_ivp` (DOP853, rtol 1e-11),
    sampled on ``t_grid``; this is the trajectory an LQ optimum actually is. ``problem`` may be
    nonlinear: this is how a linear law is flown on the true plant.

    Parameters
    ----------
    problem : OptimalControlProblem
        Its dynamics, control box and initial state are flown.
    controller : callable
        ``controller(t, x) -> u``, shapes (n_x,) -> (n_u,).
    t_grid : array_like, shape (N,)
        Increasing sample times [s], at least two.
    initial_state : array_like, shape (n_x,), optional
        Default ``problem.initial_state``.
    saturate : bool
        Clip the commands to the problem's control box.
    costate : callable, optional
        ``costate(t, x) -> p`` (n_x,), sampled along the flown states into the trajectory's
        costate (e.g. `RiccatiSweep.costate`); default none.
    hold : bool
        Fixed-step RK4 with a zero-order-held control (True), or the continuous loop.

    Returns
    -------
    trajectory : Trajectory
        States on ``t_grid``; ``u[:, k]`` is the command issued at node k, held to k + 1.
    saturated : bool
        Whether any commanded control was clipped.
    """
    t = np.asarray(t_grid, dtype=float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ProblemDefinitionError("t_grid", "an increasing grid of >= 2 times", t_grid)
    x0 = problem.initial_state if initial_state is None else np.asarray(initial_state, float)
    f = NumericFunction(problem.functions.f)
    pv = problem.parameter_values
    lo, hi = problem.control_lower, problem.control_upper
    X = np.zeros((problem.n_x, t.size))
    U = np.zeros((problem.n_u, t.size))
    X[:, 0] = x0
    saturated = False

    def rate(tk, xk, uk):
        return f(tk, xk, uk, pv)[0].ravel()

    def command(k):
        nonlocal saturated
        u = np.asarray(controller(t[k], X[:, k]), float)
        if saturate:
            clipped = np.clip(u, lo, hi)
            saturated |= bool(np.any(clipped != u))
            u = clipped
        U[:, k] = u
        return u

    if not hold:

        def closed_loop(tk, xk):
            uk = np.asarray(controller(tk, xk), float)
            return rate(tk, xk, np.clip(uk, lo, hi) if saturate else uk)

        sol = solve_ivp(closed_loop, (t[0], t[-1]), x0, method="DOP853", t_eval=t,
                        rtol=1e-11, atol=1e-11)  # fmt: skip
        X[:, :] = sol.y
        for k in range(t.size):
            command(k)
        return _closed_loop_trajectory(problem, t, X, U, costate), saturated

    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        u = command(k)
        k1 = rate(t[k], X[:, k], u)
        k2 = rate(t[k] + h / 2, X[:, k] + h / 2 * k1, u)
        k3 = rate(t[k] + h / 2, X[:, k] + h / 2 * k2, u)
        k4 = rate(t[k] + h, X[:, k] + h * k3, u)
        X[:, k + 1] = X[:, k] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    command(t.size - 1)  # the law's value at the final node (it acts over no step)
    return _closed_loop_trajectory(problem, t, X, U, costate), saturated


def _closed_loop_trajectory(problem, t, X, U, costate) -> Trajectory:
    lam = None
    if costate is not None:
        lam = np.column_stack([costate(tk, X[:, k]) for k, tk in enumerate(t)])
    return Trajectory.labelled(problem, t=t, x=X, u=U, costate=lam)


@dataclass(frozen=True, kw_only=True, eq=False)
class RiccatiResult(SolveResult):
    """Result of `solve_riccati`.

    Attributes
    ----------
    sweep : RiccatiSweep
        S(t), v(t), the gains and the value function.
    predicted_cost : float
        V(0, x0) = x0^T S(0) x0 + 2 v(0)^T x0 + w(0): the exact optimum of the unconstrained
        LQ problem (``cost`` is the trapezoid cost of the simulated trajectory).
    saturated : bool
        The simulated law hit the control box (then it is no longer optimal for the boxed
        problem, and the status is `SOLVED_INACCURATE`).
    control_energy : float
        integral u^T R u dt along the simulated trajectory.
    """

    sweep: RiccatiSweep
    predicted_cost: float
    saturated: bool
    control_energy: float


def solve_riccati(
    problem: OptimalControlProblem,
    *,
    t_grid: ArrayLike | None = None,
    saturate: bool = True,
    hold: bool = True,
    rtol: float = 1e-10,
) -> RiccatiResult:
    """Solve an LQ problem by a backward Riccati sweep and a forward closed-loop RK4 pass.

    Parameters
    ----------
    problem : OptimalControlProblem
        Affine dynamics, quadratic costs, fixed tf, free terminal state (checked by AD).
    t_grid : array_like, optional
        Forward-simulation grid; default 401 uniform points on [0, tf] (seed-notes.md).
    saturate : bool
        Clip the law to the control box in the forward pass.
    hold : bool
        True: the seed report's RK4 with the control held over each step; False: the
        continuous closed loop (the LQ optimum itself, used by the crosscheck).
    rtol : float
        Relative tolerance of the backward sweep (DOP853; absolute 1e-12).

    Returns
    -------
    RiccatiResult
        Trajectory with costate ``p = 2 (S x + v)``; `SOLVED`, or `SOLVED_INACCURATE` if the
        box clipped the law, or `CONSTRAINT_VIOLATED` if a path constraint is violated.
    """
    start = _time.perf_counter()
    sweep = riccati_sweep(problem, rtol=rtol)
    ft = problem.final_time
    assert isinstance(ft, FixedTime)  # riccati_sweep refuses a free final time
    tf = ft.tf
    grid = np.linspace(0.0, tf, 401) if t_grid is None else np.asarray(t_grid, float)
    traj, saturated = simulate_closed_loop(
        problem, sweep.control, grid, saturate=saturate, costate=sweep.costate, hold=hold
    )
    wall = _time.perf_counter() - start
    R = np.array(sweep.data.running(0.0)[1])
    energy = integrate(traj.t, np.einsum("it,ij,jt->t", traj.u, R, traj.u))
    violation = path_violation(problem, traj)
    status, detail = Status.SOLVED, ""
    if saturated:
        status = Status.SOLVED_INACCURATE
        detail = (
            "the LQ law was clipped to the control box, so it is not optimal for the boxed problem"
        )
    if violation.size and violation.max() > 1e-9:
        names = problem.path_constraint_names or tuple(f"g{i}" for i in range(violation.size))
        bad = [f"{n} by {v:.3g}" for n, v in zip(names, violation) if v > 1e-9]
        status, detail = Status.CONSTRAINT_VIOLATED, "path constraint violated: " + ", ".join(bad)
    return RiccatiResult(
        problem_name=problem.name,
        method="riccati",
        status=status,
        detail=detail,
        trajectory=traj,
        # held control: the cost of what was flown; continuous loop: the exact optimum V(0, x0)
        cost=(
            trajectory_cost(problem, traj)
            if hold or saturated
            else sweep.value(0.0, problem.initial_state)
        ),  # fmt: skip
        stats=SolverStats(
            backend="riccati",
            raw_status="ok",
            iterations=None,
            wall_time=wall,
            extra={"rhs_evaluations": sweep.nfev, "terminal_residual": sweep.terminal_residual()},
        ),
        sweep=sweep,
        predicted_cost=sweep.value(0.0, problem.initial_state),
        saturated=saturated,
        control_energy=energy,
        accuracy=_accuracy(grid, hold, rtol),
    )


def _accuracy(grid: np.ndarray, hold: bool, rtol: float) -> Accuracy:
    """Held control: RK4 with a zero-order hold, first order in the grid step (the held
    control differs from the continuous law at O(dt)); continuous loop: exact up to the
    integrators (sweep at ``rtol``, closed loop at 1e-11)."""
    if hold:
        step = float(np.max(np.diff(grid)))
        return Accuracy(method="riccati", state_order=1, costate_order=1, control_order=1,
                        step=step, solver_tolerance=rtol)  # fmt: skip
    inf = math.inf
    return Accuracy(method="riccati", state_order=inf, costate_order=inf, control_order=inf,
                    step=0.0, solver_tolerance=max(rtol, 1e-11))  # fmt: skip
