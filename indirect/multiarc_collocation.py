"""Multi-arc indirect collocation: every arc on its own normalised time, by `solve_bvp`.

The multi-point boundary-value problem of `indirect.multiarc` (the same arcs, exact laws and
junction conditions, `indirect._multiarc_build.ArcSystem`) becomes a two-point one for
`scipy.integrate.solve_bvp`. Arc k runs on ``tau in [0, 1]``,
``t = T_{k-1} + tau (T_k - T_{k-1})`` (``T_0 = t0``, ``T_K = tf``), so that all arcs share one
mesh and their state-costate vectors ``z_k = [x; lam]`` are stacked with one running-cost
quadrature ``c_k`` each::

    dz_k/dtau = (T_k - T_{k-1}) F_k(t, z_k)        (F_k: the canonical field of arc k's law)
    dc_k/dtau = (T_k - T_{k-1}) L(t, x_k, u_k)

The junction times, the free final time, the terminal multipliers nu and the jump
multipliers eta are solve_bvp's unknown parameters. The boundary conditions are
``x_1(0) = x0``, ``c_k(0) = 0``, at each junction ``z_{k+1}(0) = z_k(1) - [0; eta dg/dx]`` with
its switching / tangency / entry conditions, and the terminal conditions (transversality,
``h = 0``, ``H(tf) = 0`` for a free tf) — the very Functions multiple shooting imposes. The
right-hand side, the boundary residual and their Jacobians are CasADi AD (no finite
differences); solve_bvp then adapts the shared mesh to its residual tolerance.

References
----------
U. M. Ascher, R. M. M. Mattheij, R. D. Russell, *Numerical Solution of Boundary Value
Problems for ODEs*, SIAM 1995, Sec. 1.4 (multi-point problems mapped to a fixed interval).
H. J. Oberle, W. Grimm, DLR report 515-89/22, 1989 (the junction conditions).
"""

from __future__ import annotations

import time as _time
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate import solve_bvp

from indirect._multiarc_build import ArcSystem
from indirect._multiarc_result import (
    Junction,
    MultiArcResult,
    _Samples,
    _Unknowns,
    assemble_result,
)
from indirect.collocation_options import Collocation, CollocationOptions, status_from_bvp
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import GridFunction, evaluate_on_grid
from ocp.limits import Deadline, TimeLimitReached
from ocp.result import SolverStats
from ocp.status import Status

__all__ = ["CollocationSystem", "check_options", "solve_multiarc_collocation"]


class CollocationSystem(ArcSystem):
    """The stacked arcs of one structure as solve_bvp's ``fun``, ``bc`` and their Jacobians.

    ``y = [z_1; c_1; ...; z_K; c_K]`` (K pieces, ``2 n + 1`` rows each) on ``tau in [0, 1]``;
    parameters ``q = [T; (tf); nu; eta]`` (`ArcSystem.split_parameters`).
    """

    def __init__(self, pmp, structure, singular_controls=None):
        super().__init__(pmp, structure, singular_controls)
        self.block = 2 * self.n + 1
        self.n_y = self.block * len(self.pieces)
        self._build()

    def blocks(self, y):
        """``[(z_k, c_k)]`` of a stacked vector or array (rows first)."""
        b, n2 = self.block, 2 * self.n
        return [(y[k * b : k * b + n2], y[k * b + n2]) for k in range(len(self.pieces))]

    def edges(self, q) -> list:
        T, tf, _, _ = self.split_parameters(q)
        return [self.edges0[0], *T, tf]

    def _build(self) -> None:
        prob, n = self.problem, self.n
        tau = ca.SX.sym("tau")
        y = ca.SX.sym("y", self.n_y)
        q = ca.SX.sym("q", self.n_parameters)
        p = ca.DM(prob.parameter_values) if prob.n_p else ca.DM(0, 1)
        edges = self.edges(q)
        rhs = []
        for k, (piece, (z, _)) in enumerate(zip(self.pieces, self.blocks(y))):
            dt = edges[k + 1] - edges[k]
            t = edges[k] + tau * dt
            rhs += [dt * piece.law.field(t, z, p), dt * piece.law.running(t, z, p)]
        F = ca.vertcat(*rhs)
        Fy, Fq = ca.jacobian(F, y), ca.jacobian(F, q)
        self.jac_pattern = (Fy.sparsity().get_triplet(), Fq.sparsity().get_triplet())
        self.rhs = GridFunction(ca.Function("rhs", [tau, y, q], [F]))
        self.rhs_jac = GridFunction(
            ca.Function(
                "rhs_jac", [tau, y, q], [ca.vertcat(*Fy.nonzeros()), ca.vertcat(*Fq.nonzeros())]
            )  # fmt: skip
        )
        ya, yb = ca.SX.sym("ya", self.n_y), ca.SX.sym("yb", self.n_y)
        start, end = self.blocks(ya), self.blocks(yb)
        _, tf, nu, eta = self.split_parameters(q)
        res = [start[0][0][:n] - prob.initial_state, *[c for _, c in start]]
        for k in range(self.n_T):
            res += self.junction_residuals(k, edges[k + 1], end[k][0], start[k + 1][0], eta, p)
        zf = end[-1][0]
        res.append(self.terminal(tf, zf[:n], zf[n:], nu, p))
        r = ca.vertcat(*res)
        if r.shape[0] != self.n_y + self.n_parameters:
            raise ProblemDefinitionError(
                "structure",
                "as many junction and terminal conditions as unknowns",
                f"{r.shape[0]} conditions for {self.n_y + self.n_parameters} unknowns",
            )
        self.bc = ca.Function("bc", [ya, yb, q], [r])
        self.bc_jac = ca.Function(
            "bc_jac", [ya, yb, q], [ca.jacobian(r, ya), ca.jacobian(r, yb), ca.jacobian(r, q)]
        )
        cost = sum(c for _, c in end) + prob.functions.phi(tf, zf[:n], p)
        self.cost = ca.Function("cost", [yb, q], [cost])

    def callbacks(self, deadline: Deadline, last: dict):
        """solve_bvp's ``fun, bc, fun_jac, bc_jac``; each checks ``deadline`` and ``fun_jac``
        records the iterate (solve_bvp evaluates it at every Newton step's mesh and y)."""
        ny, k = self.n_y, self.n_parameters
        (rz, cz), (rq, cq) = self.jac_pattern

        def fun(s, y, q):
            deadline.check()
            return self.rhs(s, y, q)[0]

        def fun_jac(s, y, q):
            # solve_bvp calls fun_jac once per Newton step; a step that would not fit in the
            # time left (the last one's duration) is not started, as in multi-arc shooting
            now = _time.perf_counter()
            if now - last.get("step_at", now) > deadline.remaining:
                raise TimeLimitReached(deadline.message())
            deadline.check()
            last.update(x=s.copy(), y=y.copy(), p=np.array(q, dtype=float), step_at=now)
            nz_y, nz_q = self.rhs_jac(s, y, q)
            dy, dq = np.zeros((ny, ny, s.size)), np.zeros((ny, k, s.size))
            dy[rz, cz, :] = nz_y
            dq[rq, cq, :] = nz_q
            return dy, dq

        def bc(ya, yb, q):
            deadline.check()
            return np.array(self.bc(ya, yb, q)).ravel()

        def bc_jac(ya, yb, q):
            return tuple(np.array(v) for v in self.bc_jac(ya, yb, q))

        return fun, bc, fun_jac, bc_jac

    def seed(self, guess, nodes: int, nu, jumps):
        """The initial mesh (``nodes`` uniform in tau), y on it and the parameters."""
        tau = np.linspace(0.0, 1.0, nodes)
        edges = self.seed_edges()
        y = np.zeros((self.n_y, nodes))
        for k in range(len(self.pieces)):
            times = edges[k] + tau * (edges[k + 1] - edges[k])
            y[k * self.block : k * self.block + 2 * self.n] = self.seed_on_arc(
                guess, k, edges, times
            )
        return tau, y, self.seed_parameters(guess, nu, jumps)

    def samples(self, tau, y, q) -> _Samples:
        """The solution at the mesh nodes of every arc in physical time (each junction in
        both adjacent pieces), with each arc's own control law."""
        edges = self.edges(np.asarray(q, dtype=float))
        pv = self.problem.parameter_values
        ts, zs, us, owner = [], [], [], []
        for k, (piece, (z, _)) in enumerate(zip(self.pieces, self.blocks(y))):
            t = edges[k] + tau * (edges[k + 1] - edges[k])
            t[-1] = edges[k + 1]  # the junction exactly (the result's duplicate test)
            ts.append(t)
            zs.append(z)
            us.append(evaluate_on_grid(piece.law.u, t, z, pv)[0])
            owner.append(np.full(tau.size, k))
        return _Samples(np.concatenate(ts), np.hstack(zs), np.hstack(us), np.concatenate(owner))

    def dense(self, sol_fun, q):
        """``t -> (x, u, lam)``: solve_bvp's C1 cubic of the arc holding t (so no costate
        jump is smeared) and that arc's law."""
        edges = np.asarray(self.edges(np.asarray(q, dtype=float)), dtype=float)
        n, pv, n_pieces = self.n, self.problem.parameter_values, len(self.pieces)

        def evaluate(tq):
            tq = np.atleast_1d(np.asarray(tq, dtype=float))
            piece = np.clip(np.searchsorted(edges[1:-1], tq, side="left"), 0, n_pieces - 1)
            x, lam = np.zeros((n, tq.size)), np.zeros((n, tq.size))
            u = np.zeros((self.problem.n_u, tq.size))
            for k in range(n_pieces):
                sel = piece == k
                if not sel.any():
                    continue
                tau = (tq[sel] - edges[k]) / (edges[k + 1] - edges[k])
                z = self.blocks(sol_fun(tau))[k][0]
                u[:, sel] = evaluate_on_grid(self.pieces[k].law.u, tq[sel], z, pv)[0]
                x[:, sel], lam[:, sel] = z[:n], z[n:]
            return x, u, lam

        return evaluate


def check_options(options: Any) -> CollocationOptions:
    """``options`` validated for multi-arc collocation (default: ``tol=1e-8``)."""
    options = options or CollocationOptions(tol=1e-8)
    if not isinstance(options, CollocationOptions):
        raise ProblemDefinitionError(
            "options", "CollocationOptions with method=Collocation", type(options)
        )
    if options.smoothing:
        raise ProblemDefinitionError(
            "options.smoothing", "() for multi-arc collocation (exact laws)", options.smoothing
        )
    return options


def solve_multiarc_collocation(
    pmp, structure, guess, *, method: Collocation, options: CollocationOptions,
    deadline: Deadline, nu=None, jumps=None, singular_controls=None,
) -> MultiArcResult:  # fmt: skip
    """Multi-arc collocation (`indirect.solve_multiarc` with ``method=Collocation(...)``).

    Inputs are validated by `indirect.solve_multiarc`; ``options`` (`check_options`) is a
    `CollocationOptions` (``tol``, ``bc_tol``, ``max_nodes``, ``constraint_tol``,
    ``verbose``; ``smoothing`` must be empty and ``evaluator`` is not used: the Functions are
    mapped); ``deadline`` is started from ``options.time_limit`` by the caller. solve_bvp
    has no callback: the clock is checked in each of its evaluations of the right-hand side,
    its Jacobian and the boundary conditions, and a Newton step (one Jacobian evaluation, one
    sparse factorisation) is not started when the previous one would not fit in the time left.
    """
    system = CollocationSystem(pmp, structure, singular_controls)
    tau, y, q = system.seed(guess, method.nodes, nu, jumps)
    last: dict[str, Any] = {"x": tau, "y": y, "p": q}
    fun, bc, fun_jac, bc_jac = system.callbacks(deadline, last)
    try:
        sol = solve_bvp(fun, bc, tau, y, p=q, fun_jac=fun_jac, bc_jac=bc_jac, tol=options.tol,
                        bc_tol=options.bc_tol, max_nodes=options.max_nodes,
                        verbose=options.verbose)  # fmt: skip
        status, detail, niter = status_from_bvp(sol.status), sol.message, int(sol.niter)
        tau, y, q = sol.x, sol.y, np.asarray(sol.p, dtype=float)
        sol_fun, rms = sol.sol, float(np.max(sol.rms_residuals, initial=0.0))
    except TimeLimitReached as err:
        from scipy.interpolate import CubicHermiteSpline

        tau, y, q = last["x"], last["y"], last["p"]
        free = system.callbacks(Deadline(None), {})[0]  # the iterate sampled without the clock
        sol_fun = CubicHermiteSpline(tau, y, free(tau, y, q), axis=1)
        status, detail, niter, rms = Status.TIME_LIMIT, str(err), 0, np.inf
    return _result(system, tau, y, q, sol_fun, status, detail, niter, rms, options, deadline)


def _result(system, tau, y, q, sol_fun, status, detail, niter, rms, options, deadline):
    T, tf, nu, eta = system.split_parameters(q)
    stats = SolverStats(
        backend="solve_bvp", raw_status=detail, iterations=niter,
        wall_time=_time.perf_counter() - deadline.start,
        extra={"mesh_nodes": int(tau.size), "arcs": len(system.pieces)},
    )  # fmt: skip
    finite = bool(np.all(np.isfinite(y)) and np.all(np.isfinite(q)))
    edges = np.array([system.edges0[0], *T, tf], dtype=float) if finite else np.zeros(0)
    if not (finite and np.all(np.diff(edges) > 0)):
        return _no_trajectory(system, q, status, detail, stats, finite)
    if status is Status.SOLVED and not system.ordered_times(T, tf):
        lo, hi = system.problem.final_time.bounds
        status, detail = Status.CONSTRAINT_VIOLATED, f"tf = {tf:.6g} outside [{lo:g}, {hi:g}]"
    bc_res = float(np.max(np.abs(np.array(system.bc(y[:, 0], y[:, -1], q)))))
    # solve_bvp's own measure: the relative RMS residual of the collocating cubic on each
    # interval and the boundary residual (the certificate's estimate of this solution)
    est = max(rms, bc_res)
    samples = system.samples(tau, y, q)
    accuracy = Accuracy(
        method="multi-arc collocation",
        state_order=4,
        costate_order=4,
        control_order=4,
        step=float(np.max(np.abs(np.diff(samples.t)), initial=0.0)),
        solver_tolerance=options.tol,
        error_estimate=est if np.isfinite(est) else None,
        error_source="solve_bvp residual",
    )
    return assemble_result(
        system, samples, _Unknowns(T, float(tf), np.asarray(nu, float), eta),
        status=status, detail=detail, dense=system.dense(sol_fun, q),
        path_tolerance=options.constraint_tol, method="multi-arc collocation", stats=stats,
        accuracy=accuracy, cost=float(system.cost(y[:, -1], q)), residual_norm=bc_res,
        integration_error=rms if np.isfinite(rms) else 0.0,
    )  # fmt: skip


def _no_trajectory(system, q, status, detail, stats, finite: bool) -> MultiArcResult:
    """An iterate no trajectory can carry: non-finite, or junction times out of order (solve_bvp
    has no line search keeping them ordered); the iterate's eta and tf come back in
    ``junctions`` and ``final_time``."""
    T, tf, nu, eta = system.split_parameters(np.asarray(q, dtype=float))
    why = "the last iterate is not finite" if not finite else (
        f"junction times out of order: T = "
        f"{np.round(np.asarray(T, dtype=float), 6).tolist()}, tf = {float(tf):.6g}")  # fmt: skip
    junctions = tuple(
        Junction(float(T[k]), c, float(eta[j]), kind) for j, (k, c, kind) in enumerate(system.jumps)
    )
    return MultiArcResult(
        problem_name=system.problem.name,
        method="multi-arc collocation",
        status=Status.NUMERICAL_ERROR if status.success else status,
        trajectory=None,
        cost=None,
        stats=stats,
        detail=f"{detail}; {why}",
        structure=system.structure,
        nu=np.asarray(nu, dtype=float),
        junctions=junctions,
        final_time=float(tf),
        residual_norm=np.inf,
        checks={},
    )
