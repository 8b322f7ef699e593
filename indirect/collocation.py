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
Python loop. Two evaluators run the same Functions (`Collocation.evaluator`):
`casadi.Function.map` (cached by mesh size), or the C that CasADi generates from them,
looped over the nodes natively and called on numpy buffers (no per-entry conversion; the
default when a C compiler is present). The Jacobians travel as their structural nonzeros and
are scattered into solve_bvp's ``(n, n, m)`` array.

Path constraints ``g <= 0`` are not imposed by the canonical system (PMP with state
constraints is not implemented here); they are checked on the solution, and a violated one
gives `Status.CONSTRAINT_VIOLATED`. A bang-bang channel can be smoothed
(``mid - half tanh(S / eps)``) and the smoothing driven toward zero by continuation
(`Collocation.smoothing`), each solve warm-starting the next.

References
----------
J. Kierzenka, L. F. Shampine, "A BVP solver based on residual control and the MATLAB PSE",
ACM Trans. Math. Softw. 27(3), 2001 (the algorithm of `scipy.integrate.solve_bvp`).
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, ch. 2-3 (terminal constraints and
their multipliers, free final time, H constant along autonomous extremals).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.integrate import solve_bvp
from scipy.interpolate import CubicHermiteSpline

from indirect._compiled import compile_mapped
from indirect.pmp import PMPSystem, evaluate_on_grid
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError, SolverError
from ocp.limits import Deadline, TimeLimitReached, check_time_limit
from ocp.problem import OptimalControlProblem
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = [
    "Collocation",
    "CollocationResult",
    "CollocationSolver",
    "solve_collocation",
    "bvp_status",
]

# The one place where solve_bvp's termination codes become a `Status` (scipy docs,
# `solve_bvp`, "status", and its TERMINATION_MESSAGES, which add code 3): every code has a
# test in tests/indirect/test_collocation.py.
_BVP_STATUS = {
    0: Status.SOLVED,
    1: Status.MAX_MESH_NODES,
    2: Status.NUMERICAL_ERROR,  # singular Jacobian of the collocation system
    3: Status.NOT_CONVERGED,  # boundary conditions not met within the Newton iterations
}


def bvp_status(code: int) -> Status:
    """Map a `scipy.integrate.solve_bvp` status code to a `Status`.

    ``0`` SOLVED, ``1`` MAX_MESH_NODES, ``2`` NUMERICAL_ERROR (singular collocation
    Jacobian), ``3`` NOT_CONVERGED (boundary-condition tolerance not met).

    Raises
    ------
    SolverError
        For a code scipy does not document (a backend outcome we cannot interpret).
    """
    try:
        return _BVP_STATUS[int(code)]
    except (KeyError, TypeError, ValueError):
        raise SolverError("solve_bvp", code, "undocumented solve_bvp status") from None


def _positive(name: str, value, *, integer: bool = False, allow_zero: bool = False):
    kinds = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    ok = isinstance(value, kinds) and not isinstance(value, bool)  # 4.0 is not an integer
    if ok:
        ok = np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        kind = "an integer" if integer else "a finite number"
        raise ProblemDefinitionError(name, f"{kind} {'>= 0' if allow_zero else '> 0'}", value)
    return int(value) if integer else float(value)


@dataclass(frozen=True, kw_only=True)
class Collocation:
    """Indirect collocation by `scipy.integrate.solve_bvp` (options; immutable).

    Parameters
    ----------
    tol : float, default 1e-6
        solve_bvp's tolerance on the relative RMS collocation residual of each interval
        (the seed report's 1e-6).
    bc_tol : float, optional
        Tolerance on each boundary residual (solve_bvp's default: ``tol``).
    max_nodes : int, default 5000
        Mesh-node limit; reaching it gives `Status.MAX_MESH_NODES` with the last iterate.
    nodes : int, default 101
        Size of the uniform initial mesh when no initial guess supplies one.
    smoothing : tuple of float, default ()
        Continuation schedule ``(eps_1, eps_2, ...)`` for bang-bang channels, each solve
        warm-starting the next (e.g. ``(1.0, 0.3, 0.1, 0.03)``); empty for the exact law.
        Irrelevant (but harmless) when no channel is affine in H.
    constraint_tol : float, default 1e-6
        A path constraint above this on the solution gives `Status.CONSTRAINT_VIOLATED`.
    evaluator : {"auto", "compiled", "map"}
        How the AD-derived right-hand side and Jacobians are evaluated over the mesh:
        ``"map"``, one `casadi.Function.map` call per evaluation; ``"compiled"``, the same
        Functions emitted as C by CasADi's code generator and looped over the nodes natively
        (needs a C compiler; built once per problem and cached on disk), which avoids the
        per-entry numpy/CasADi conversion; ``"auto"``, compiled when a compiler is found.
    verbose : {0, 1, 2}
        solve_bvp's verbosity.
    time_limit : float or None
        Wall-time limit of one `CollocationSolver.solve` call, continuation stages included
        [s] (None: no limit). solve_bvp has no callback, so the clock is checked in each of
        its evaluations of the right-hand side, its Jacobian and the boundary conditions;
        reaching it returns `Status.TIME_LIMIT` with the last iterate solve_bvp evaluated
        the Jacobian at (its current mesh and solution).

    Raises
    ------
    TypeError
        An unknown option name, at construction.
    ProblemDefinitionError
        An invalid value, naming the option.
    """

    tol: float = 1e-6
    bc_tol: float | None = None
    max_nodes: int = 5000
    nodes: int = 101
    smoothing: tuple[float, ...] = ()
    constraint_tol: float = 1e-6
    evaluator: str = "auto"
    verbose: int = 0
    time_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "time_limit", check_time_limit("Collocation.time_limit", self.time_limit)
        )
        object.__setattr__(self, "tol", _positive("Collocation.tol", self.tol))
        if self.bc_tol is not None:
            object.__setattr__(self, "bc_tol", _positive("Collocation.bc_tol", self.bc_tol))
        max_nodes = _positive("Collocation.max_nodes", self.max_nodes, integer=True)
        nodes = _positive("Collocation.nodes", self.nodes, integer=True)
        if nodes < 2:
            raise ProblemDefinitionError("Collocation.nodes", "at least 2 nodes", nodes)
        object.__setattr__(self, "max_nodes", max_nodes)
        object.__setattr__(self, "nodes", nodes)
        try:
            raw = np.atleast_1d(np.asarray(self.smoothing, dtype=object)).ravel()
            # No bool, string or complex read as a number (float(True) == 1.0).
            if isinstance(self.smoothing, (str, bytes)) or not all(
                isinstance(e, (int, float, np.integer, np.floating)) and not isinstance(e, bool)
                for e in raw
            ):
                raise TypeError
            eps = tuple(float(e) for e in raw)
        except (TypeError, ValueError):
            raise ProblemDefinitionError(
                "Collocation.smoothing", "a sequence of eps >= 0", self.smoothing
            ) from None
        if any(not (np.isfinite(e) and e >= 0) for e in eps):
            raise ProblemDefinitionError(
                "Collocation.smoothing", "a sequence of finite eps >= 0", self.smoothing
            )
        object.__setattr__(self, "smoothing", eps)
        object.__setattr__(
            self,
            "constraint_tol",
            _positive("Collocation.constraint_tol", self.constraint_tol, allow_zero=True),
        )
        if self.evaluator not in ("auto", "compiled", "map"):
            raise ProblemDefinitionError(
                "Collocation.evaluator", "'auto', 'compiled' or 'map'", self.evaluator
            )
        if isinstance(self.verbose, bool) or self.verbose not in (0, 1, 2):
            raise ProblemDefinitionError("Collocation.verbose", "0, 1 or 2", self.verbose)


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
    """

    nu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    final_time: float = 0.0
    mesh_nodes: int = 0
    max_residual: float = float("inf")
    bc_residual: float = float("inf")
    hamiltonian: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def hamiltonian_drift(self) -> float:
        """``max H - min H`` on the mesh (0 for an exact autonomous extremal)."""
        return float(np.ptp(self.hamiltonian)) if self.hamiltonian.size else float("inf")


def _guess_trajectory(initial_guess) -> Trajectory | None:
    if initial_guess is None or isinstance(initial_guess, Trajectory):
        return initial_guess
    traj = getattr(initial_guess, "trajectory", None)
    if isinstance(traj, Trajectory):
        return traj
    raise ProblemDefinitionError(
        "initial_guess",
        "a Trajectory, a result with a .trajectory (e.g. a RiccatiResult), or None",
        type(initial_guess).__name__,
    )


class CollocationSolver:
    """Indirect collocation for one problem, built once and solved many times.

    Building derives the PMP system and the vectorised CasADi Functions; `solve` runs
    solve_bvp from a warm start. `solve_collocation` is the one-call form.

    Parameters
    ----------
    problem : OptimalControlProblem
    method : Collocation
    minimiser : callable, optional
        ``minimiser(t, x, lam, p) -> u`` in CasADi symbols, passed to `PMPSystem`: needed where
        H's pointwise minimum is not the projected stationary point or bang-bang (a control
        set that is not a box, a non-positive curvature in u).
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        method: Collocation | None = None,
        *,
        minimiser=None,
    ) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
        method = Collocation() if method is None else method
        if not isinstance(method, Collocation):
            raise ProblemDefinitionError("method", "a Collocation(...)", method)
        self.problem = problem
        self.method = method
        self.free_time = problem.final_time.is_free
        schedule = method.smoothing or (0.0,)
        if minimiser is not None and not callable(minimiser):
            raise ProblemDefinitionError("minimiser", "a callable (t, x, lam, p) -> u", minimiser)
        self.minimiser = minimiser
        self._systems = [
            self._build(PMPSystem(problem, smoothing=eps, minimiser=minimiser)) for eps in schedule
        ]
        self.n_nu = self._systems[0]["pmp"].n_nu

    # -- functions ----------------------------------------------------------------------
    def _build(self, pmp: PMPSystem) -> dict:
        prob = self.problem
        sym = type(prob.state)
        n_x, n_nu = prob.n_x, pmp.n_nu
        k = n_nu + (1 if self.free_time else 0)
        pv = ca.DM(prob.parameter_values)
        s = sym.sym("s")
        z = sym.sym("z", 2 * n_x)
        P = sym.sym("P", k)
        nu = P[:n_nu]
        if self.free_time:
            T = P[n_nu]
            t, scale = s * T, T
        else:
            T = ca.DM(prob.final_time.tf)
            t, scale = s, 1.0
        F = scale * pmp.canonical(t, z, pv)
        rhs = ca.Function("bvp_rhs", [s, z, P], [ca.densify(F)])
        # The Jacobians are returned as their structural nonzeros only (a dense column), and
        # scattered into solve_bvp's (n, n, m) array with the triplets kept here: converting
        # CasADi matrices to numpy costs per entry, and most entries are structural zeros.
        jac_z, jac_p = ca.jacobian(F, z), ca.jacobian(F, P)
        triplets = [jac.sparsity().get_triplet() for jac in (jac_z, jac_p)]
        nonzeros = [ca.vertcat(sym(0, 1), *jac.nonzeros()) for jac in (jac_z, jac_p)]
        rhs_jac = ca.Function("bvp_rhs_jac", [s, z, P], nonzeros)
        ya, yb = sym.sym("ya", 2 * n_x), sym.sym("yb", 2 * n_x)
        res = ca.vertcat(
            ya[:n_x] - ca.DM(prob.initial_state),
            pmp.terminal(T, yb[:n_x], yb[n_x:], nu, pv),
        )
        bc = ca.Function("bvp_bc", [ya, yb, P], [res])
        bc_jac = ca.Function(
            "bvp_bc_jac",
            [ya, yb, P],
            [ca.jacobian(res, ya), ca.jacobian(res, yb), ca.jacobian(res, P)],
        )
        # Along the solution: u*, H and L at physical time tt (one evaluation for all three).
        tt = sym.sym("tt")
        x_, lam_ = z[:n_x], z[n_x:]
        u_star = pmp.control(tt, x_, lam_, pv)
        post = ca.Function(
            "bvp_post",
            [tt, z],
            [
                ca.densify(u_star),
                ca.densify(pmp.H(tt, x_, u_star, lam_, pv)),
                ca.densify(prob.functions.L(tt, x_, u_star, pv)),
            ],
        )
        compiled = None
        if self.method.evaluator != "map":
            compiled = compile_mapped([rhs, rhs_jac, post])
            if compiled is None and self.method.evaluator == "compiled":
                raise ProblemDefinitionError(
                    "Collocation.evaluator",
                    "'compiled' only with a working C compiler (set CC), else 'auto' or 'map'",
                    self.method.evaluator,
                )
        return {
            "pmp": pmp,
            "compiled": compiled,
            "post": post,
            "rhs": rhs,
            "rhs_jac": rhs_jac,
            "jac_triplets": triplets,
            "bc": bc,
            "bc_jac": bc_jac,
            "k": k,
            "cache": {},  # mapped Functions by mesh size, kept across solves
        }

    @staticmethod
    def _mapped(cache: dict, fun: ca.Function, n: int) -> ca.Function:
        key = (fun.name(), n)
        out = cache.get(key)
        if out is None:
            out = cache[key] = fun.map(n, "serial")
        return out

    def _callbacks(self, system: dict, deadline: Deadline, last: dict):
        """solve_bvp's fun, fun_jac, bc, bc_jac, all vectorised CasADi evaluations.

        Each checks ``deadline``; ``fun_jac`` records solve_bvp's current iterate in ``last``
        (it is evaluated at the mesh and solution of every Newton step).
        """
        check = deadline.check
        cache = system["cache"]
        n = 2 * self.problem.n_x
        k = system["k"]
        rhs, rhs_jac, bcf, bcj = (system[key] for key in ("rhs", "rhs_jac", "bc", "bc_jac"))
        (rz, cz), (rp, cp) = system["jac_triplets"]
        compiled = system["compiled"]
        mapped = self._mapped
        if compiled is not None:
            c_rhs, c_jac = compiled["bvp_rhs"], compiled["bvp_rhs_jac"]

            def rhs_eval(s, y, p):
                return c_rhs(s[None, :], y, params(p))[0]

            def jac_eval(s, y, p):
                return c_jac(s[None, :], y, params(p))
        else:

            def rhs_eval(s, y, p):
                # Fortran order is CasADi's own (column-major): the conversion is a copy.
                out = mapped(cache, rhs, y.shape[1])(s[None, :], np.asfortranarray(y), params(p))
                return out.full()

            def jac_eval(s, y, p):
                f = mapped(cache, rhs_jac, y.shape[1])
                return [v.full() for v in f(s[None, :], np.asfortranarray(y), params(p))]

        def params(p):
            return np.zeros((0, 1)) if p is None else np.asarray(p, float).reshape(k, 1)

        def fun(s, y, p=None):
            check()
            return rhs_eval(s, y, p)

        def fun_jac(s, y, p=None):
            check()
            last.update(x=s.copy(), y=y.copy(), p=None if p is None else np.array(p, float))
            m = y.shape[1]
            nz_z, nz_p = jac_eval(s, y, p)
            dy = np.zeros((n, n, m))
            dy[rz, cz, :] = nz_z
            if p is None:
                return dy
            dp = np.zeros((n, k, m))
            dp[rp, cp, :] = nz_p
            return dy, dp

        def bc(ya, yb, p=None):
            check()
            return np.array(bcf(ya, yb, params(p))).ravel()

        def bc_jac(ya, yb, p=None):
            da, db, dp = (np.array(v) for v in bcj(ya, yb, params(p)))
            return (da, db) if p is None else (da, db, dp)

        return fun, fun_jac, bc, bc_jac

    # -- initial guess --------------------------------------------------------------------
    def _initial(self, initial_guess, nu, tf):
        prob = self.problem
        n_x = prob.n_x
        traj = _guess_trajectory(initial_guess)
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
                raise ProblemDefinitionError(
                    "initial_guess.x", f"{n_x} states", f"{traj.n_x} states"
                )
            if abs(traj.t0) > 1e-12 * max(1.0, traj.tf):
                raise ProblemDefinitionError("initial_guess.t", "a grid starting at t = 0", traj.t0)
            keep = np.concatenate([[True], np.diff(traj.t) > 0])  # solve_bvp: strictly increasing
            t, x = traj.t[keep], traj.x[:, keep]
            lam = np.zeros_like(x) if traj.costate is None else traj.costate[:, keep]
            if t.size < 2:
                raise ProblemDefinitionError("initial_guess.t", "two distinct times", traj.t)
            T = t[-1] if tf is None else tf
            if not self.free_time and not np.isclose(
                t[-1], prob.final_time.tf, rtol=1e-9, atol=1e-12
            ):
                raise ProblemDefinitionError(
                    "initial_guess.t", f"a grid ending at tf = {prob.final_time.tf} s", t[-1]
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
    def solve(self, initial_guess=None, *, nu=None, tf=None) -> CollocationResult:
        """Solve from a warm start (see `solve_collocation` for the arguments)."""
        mesh, y, p = self._initial(initial_guess, nu, tf)
        n_x = self.problem.n_x
        t_guess = mesh * p[-1] if self.free_time else mesh
        # a curvature in u that depends on (t, x, lam) is checked where it is known: here on
        # the warm start, and on the solution below (`PMPSystem.check_curvature`)
        self._systems[-1]["pmp"].check_curvature(t_guess, y[:n_x], y[n_x:])
        history = []
        wall = 0.0
        result = None
        deadline = Deadline(self.method.time_limit)
        for system in self._systems:
            result = self._solve_one(system, mesh, y, p, deadline)
            wall += result.stats.wall_time
            history.append(
                {
                    "smoothing": system["pmp"].smoothing,
                    "status": result.stats.raw_status,
                    "mesh_nodes": result.mesh_nodes,
                }
            )
            # A converged step warm-starts the next, even if its extremal violates a path
            # constraint (only the last step's verdict counts); anything else ends the homotopy.
            converged = result.status in (Status.SOLVED, Status.CONSTRAINT_VIOLATED)
            if not converged or result.trajectory is None:
                break
            mesh, y, p = result.stats.extra.pop("_warm")
        result.stats.extra.pop("_warm", None)
        result.stats.extra["continuation"] = history
        if result.trajectory is not None:
            tr = result.trajectory
            self._systems[-1]["pmp"].check_curvature(tr.t, tr.x, tr.costate)
        if len(history) < len(self._systems):
            detail = f"continuation stopped at smoothing eps = {history[-1]['smoothing']:g}"
            result = _replace(result, detail=_join(result.detail, detail))
        return _replace(result, stats=_replace(result.stats, wall_time=wall))

    def _solve_one(self, system, mesh, y, p, deadline) -> CollocationResult:
        prob, method = self.problem, self.method
        last = {"x": mesh, "y": y, "p": p if system["k"] else None}
        fun, fun_jac, bc, bc_jac = self._callbacks(system, deadline, last)
        k = system["k"]
        t0 = time.perf_counter()
        try:
            sol = solve_bvp(
                fun,
                bc,
                mesh,
                y,
                p=p if k else None,
                fun_jac=fun_jac,
                bc_jac=bc_jac,
                tol=method.tol,
                bc_tol=method.bc_tol,
                max_nodes=method.max_nodes,
                verbose=method.verbose,
            )
            status = bvp_status(sol.status)
        except TimeLimitReached as err:
            sol = _Iterate(**last, message=str(err))
            status = Status.TIME_LIMIT
            # The iterate is sampled without the clock (one vectorised evaluation), with the
            # C1 cubic interpolant solve_bvp itself would return for it.
            fun, fun_jac, bc, bc_jac = self._callbacks(system, Deadline(None), {})
            f_nodes = fun(sol.x, sol.y, sol.p if k else None)
            sol.sol = CubicHermiteSpline(sol.x, sol.y, f_nodes, axis=1)
        wall = time.perf_counter() - t0
        p_out = np.zeros(0) if sol.p is None else np.asarray(sol.p, float)
        nu = p_out[: self.n_nu]
        T = float(p_out[self.n_nu]) if self.free_time else prob.final_time.tf
        detail = sol.message
        stats = dict(
            backend="solve_bvp",
            raw_status=sol.status if isinstance(sol, _Iterate) else int(sol.status),
            iterations=int(sol.niter),
        )
        finite = np.all(np.isfinite(sol.y)) and np.all(np.isfinite(p_out)) and np.isfinite(T)
        if not finite or T <= 0:
            # No trajectory can carry this iterate: a non-finite one, or a free final time
            # that went non-positive (the other root of H(tf) = 0, typically).
            if not finite:
                bad, why = Status.NUMERICAL_ERROR, "the last iterate is not finite"
            else:
                bad, why = Status.CONSTRAINT_VIOLATED, f"tf = {T:.6g} s <= 0"
            return CollocationResult(
                problem_name=prob.name,
                method="collocation",
                status=bad if status.success else status,
                trajectory=None,
                cost=None,
                stats=SolverStats(wall_time=wall, **stats),
                detail=_join(detail, why),
                nu=nu if finite else np.zeros(self.n_nu),
                final_time=T if np.isfinite(T) else 0.0,
                mesh_nodes=int(sol.x.size),
            )
        pmp: PMPSystem = system["pmp"]
        t = sol.x * T if self.free_time else sol.x
        x, lam = sol.y[: prob.n_x], sol.y[prob.n_x :]
        u, H, L_nodes = self._post(system, t, sol.y)
        H = H.ravel()
        cost = self._cost(system, sol, t, T, L_nodes.ravel())
        bc_res = float(np.max(np.abs(bc(sol.y[:, 0], sol.y[:, -1], sol.p if k else None))))
        max_res = float(np.max(sol.rms_residuals)) if sol.rms_residuals.size else np.inf
        if status is Status.SOLVED:
            violation = self._violation(t, x, u, T)
            if violation:
                status, detail = Status.CONSTRAINT_VIOLATED, violation
        traj = Trajectory.labelled(
            prob, t=t, x=x, u=u, costate=lam,
            meta={"method": "collocation", "smoothing": pmp.smoothing},
        )  # fmt: skip
        extra = {"rms_residuals": np.asarray(sol.rms_residuals), "_warm": (sol.x, sol.y, sol.p)}
        return CollocationResult(
            problem_name=prob.name,
            method="collocation",
            status=status,
            trajectory=traj,
            cost=cost,
            stats=SolverStats(wall_time=wall, extra=extra, **stats),
            detail=detail,
            nu=nu,
            final_time=T,
            mesh_nodes=int(sol.x.size),
            max_residual=max_res,
            bc_residual=bc_res,
            hamiltonian=H,
            # solve_bvp: fourth-order collocation whose mesh adapts until every interval's
            # relative RMS residual is below tol; the largest one is its error estimate
            accuracy=Accuracy(
                method="collocation",
                state_order=4,
                costate_order=4,
                control_order=4,
                step=float(np.max(np.diff(t))),
                solver_tolerance=self.method.tol,
                error_estimate=max(max_res, bc_res),
                error_source="solve_bvp residual",
            ),
        )

    def _post(self, system, t, z):
        """(u*, H, L) on the columns of z at times t, with the system's evaluator."""
        if system["compiled"] is not None:
            return system["compiled"]["bvp_post"](t[None, :], z)
        return evaluate_on_grid(system["post"], t, z)

    def _cost(self, system, sol, t, T, L_nodes) -> float:
        """J = phi(tf, x(tf)) + integral L dt by Simpson's rule on each mesh interval.

        The interval midpoints come from solve_bvp's C1 cubic interpolant, so the quadrature
        error is of the order of the collocation error (O(h^4)), not the trapezoid's O(h^2).
        """
        prob = self.problem
        s_mid = 0.5 * (sol.x[1:] + sol.x[:-1])
        t_mid = s_mid * T if self.free_time else s_mid
        L_mid = self._post(system, t_mid, sol.sol(s_mid))[2].ravel()
        h = np.diff(t)
        integral = float(np.sum(h / 6.0 * (L_nodes[:-1] + 4.0 * L_mid + L_nodes[1:])))
        phi = float(prob.functions.phi(T, sol.y[: prob.n_x, -1], prob.parameter_values))
        return phi + integral

    def _violation(self, t, x, u, T) -> str:
        prob = self.problem
        tol = self.method.constraint_tol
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
    initial_guess=None,
    nu=None,
    tf: float | None = None,
    minimiser=None,
) -> CollocationResult:
    """Solve the PMP boundary-value problem of ``problem`` by indirect collocation.

    Parameters
    ----------
    problem : OptimalControlProblem
        Any problem whose Hamiltonian `PMPSystem` can minimise (box-projected quadratic with
        positive curvature, or bang-bang channels), or any problem with ``minimiser``.
    method : Collocation, optional
        Options (default ``Collocation()``).
    initial_guess : Trajectory, result with ``.trajectory``, or None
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
        ``minimiser(t, x, lam, p) -> u`` (CasADi), the pointwise minimiser of H over the
        control set, for problems the automatic classification refuses (see `PMPSystem`).

    Returns
    -------
    CollocationResult
        ``status`` from solve_bvp's code (`bvp_status`), then `Status.CONSTRAINT_VIOLATED`
        if a path constraint or the tf bounds fail on a converged solution. On failure the
        last iterate is returned with its residuals; no exception.

    Raises
    ------
    ProblemDefinitionError
        Bad problem, method or warm start (before any solve); a stationary-point control law
        whose curvature in u is not positive (constant: before any solve; state- or
        costate-dependent: on the warm start or the solution), asking for ``minimiser=``.
    SolverError
        solve_bvp returned an undocumented status.

    Notes
    -----
    The costate convention: ``H = L + lam^T f``, ``lam(t) = dV/dx`` (LQR: ``lam = 2 S x``).
    """
    return CollocationSolver(problem, method, minimiser=minimiser).solve(
        initial_guess, nu=nu, tf=tf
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


def _replace(obj, **changes):
    from dataclasses import replace

    return replace(obj, **changes)


def _join(a: str, b: str) -> str:
    return f"{a}; {b}" if a else b
