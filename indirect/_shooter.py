"""The shooting residual, its exact Jacobian and the damped Newton iteration (private).

Used by `indirect.shooting`; see there for the boundary-value problem and the unknowns.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from indirect._arcs import CanonicalArcs, PropagationError
from indirect.pmp import PMPSystem
from indirect.shooting_methods import ShootingMethod, ShootingOptions
from ocp.evaluation import GridFunction, NumericFunction, evaluate_on_grid
from ocp.limits import Deadline, TimeLimitReached
from ocp.status import Status
from ocp.trajectory import Trajectory

# Fraction of ``time_limit`` allowed for sampling the returned iterate after the deadline.
SAMPLING_ALLOWANCE = 0.05


@dataclass(frozen=True, kw_only=True, eq=False)
class NewtonOutcome:
    """What one damped Newton run (`Shooter.solve_start`) ends with.

    Attributes
    ----------
    w : ndarray, shape (n_w,)
        The returned unknowns (the best iterate seen when not converged).
    residual : ndarray or None
        The shooting residual at ``w``; None when it could not be evaluated there (a failed
        propagation, or the time limit reached before any evaluation).
    status : Status
    detail : str
        Why it stopped, for the result's message ("" when converged).
    iterations : int
        Newton steps taken.
    raw : str
        The iteration's own stop reason: "converged", "max-iterations", "stagnated",
        "propagation-error", "numerical-error" or "time-limit".
    """

    w: np.ndarray
    residual: np.ndarray | None
    status: Status
    detail: str
    iterations: int
    raw: str


class Shooter:
    """Shooting residual and exact Jacobian of one problem for one method and its options."""

    def __init__(self, problem, method: ShootingMethod, pmp: PMPSystem, options: ShootingOptions):
        self.problem, self.method, self.pmp = problem, method, pmp
        self.opts = options
        self.arcs = CanonicalArcs(pmp)
        self.n = problem.n_x
        self.n_nu = pmp.n_nu
        self.free = problem.final_time.is_free
        self.K = method.segments
        self.x0 = problem.initial_state
        self.p = problem.parameter_values
        sym = ca.SX
        tf, x, lam = sym.sym("tf"), sym.sym("x", self.n), sym.sym("lam", self.n)
        nu, p = sym.sym("nu", self.n_nu), sym.sym("p", problem.n_p)
        R = pmp.terminal(tf, x, lam, nu, p)
        z = ca.vertcat(x, lam)
        self.terminal_jac = NumericFunction(
            ca.Function(
                "terminal_jac",
                [tf, z, nu, p],
                [R, ca.jacobian(R, tf), ca.jacobian(R, z), ca.jacobian(R, nu)],
            )
        )
        self.g = problem.functions.g
        self._cache = None
        # (norm, w, r) of the best residual seen in the current start
        self.best: tuple[float, np.ndarray, np.ndarray] | None = None
        self.deadline: Deadline | None = None  # of the running solve (set by the solver)

    # -- unknowns ------------------------------------------------------------------------
    @property
    def n_w(self) -> int:
        return self.n + (self.K - 1) * 2 * self.n + self.n_nu + int(self.free)

    def unpack(self, w):
        n, K = self.n, self.K
        lam0 = w[:n]
        nodes = w[n : n + (K - 1) * 2 * n].reshape((K - 1, 2 * n))
        nu = w[n + (K - 1) * 2 * n : n + (K - 1) * 2 * n + self.n_nu]
        tf = float(w[-1]) if self.free else self.problem.final_time.tf
        return lam0, nodes, nu, tf

    def pack(self, lam0, nodes, nu, tf):
        parts = [lam0, np.ravel(nodes), nu] + ([[tf]] if self.free else [])
        return np.concatenate([np.ravel(p) for p in parts]).astype(float)

    def grid(self, tf):
        return np.linspace(0.0, tf, self.K + 1)

    def prop_kwargs(self):
        o = self.opts
        return dict(
            method=o.integrator,
            rtol=o.rtol,
            atol=o.atol,
            max_switches=o.max_switches,
            deadline=self.deadline,
        )

    # -- residual and Jacobian -----------------------------------------------------------
    def evaluate(self, w):
        if self._cache is not None and np.array_equal(self._cache[0], w):
            return self._cache[1], self._cache[2]
        n, K, n2 = self.n, self.K, 2 * self.n
        lam0, nodes, nu, tf = self.unpack(w)
        tk = self.grid(tf)
        s = tk / tf
        res, rows = [], []
        J = np.zeros((0, w.size))
        col_tf = w.size - 1
        for k in range(K):
            if k == 0:
                z_start = np.concatenate([self.x0, lam0])
                seed = np.vstack([np.zeros((n, n)), np.eye(n)])
            else:
                z_start = nodes[k - 1]
                seed = np.eye(n2)
            pr = self.arcs.propagate(tk[k], z_start, tk[k + 1], seed=seed, **self.prop_kwargs())
            Phi = pr.phi_end
            F_end = self.arcs.field.column(tk[k + 1], pr.z_end, self.p, pr.v_end)
            # d z_end / d w for this segment
            D = np.zeros((n2, w.size))
            if k == 0:
                D[:, :n] = Phi
            else:
                c0 = n + (k - 1) * n2
                D[:, c0 : c0 + n2] = Phi
            if self.free:
                dz_dtf = F_end * s[k + 1]
                if k > 0:
                    v0 = self.arcs.initial_values(tk[k], z_start)
                    F_start = self.arcs.field.column(tk[k], z_start, self.p, v0)
                    dz_dtf = dz_dtf - Phi @ F_start * s[k]
                D[:, col_tf] = dz_dtf
            if k < K - 1:
                c1 = n + k * n2
                block = D.copy()
                block[:, c1 : c1 + n2] -= np.eye(n2)
                res.append(pr.z_end - nodes[k])
                rows.append(block)
            else:
                R, R_tf, R_z, R_nu = (
                    np.array(a) for a in self.terminal_jac(tf, pr.z_end, nu, self.p)
                )
                block = R_z @ D
                c_nu = n + (K - 1) * n2
                block[:, c_nu : c_nu + self.n_nu] += R_nu
                if self.free:
                    block[:, col_tf] += R_tf.ravel()
                res.append(R.ravel())
                rows.append(block)
        r = np.concatenate(res)
        J = np.vstack(rows)
        self._cache = (w.copy(), r, J)
        norm = float(np.max(np.abs(r))) if r.size else 0.0
        if self.best is None or norm < self.best[0]:
            self.best = (norm, w.copy(), r.copy())
        return r, J

    # -- initial guesses -----------------------------------------------------------------
    def initial_w(self, lam0, tf, nu=None):
        """Complete a guess (lam0, tf[, nu]): nodes from one propagation, nu by least squares."""
        n, K = self.n, self.K
        tk = self.grid(tf)
        z = np.concatenate([self.x0, lam0])
        nodes = np.tile(z, (K - 1, 1))
        z_end = None
        try:
            for k in range(K):
                pr = self.arcs.propagate(tk[k], z, tk[k + 1], **self.prop_kwargs())
                z = pr.z_end
                if k < K - 1:
                    nodes[k] = z
            z_end = z
        except (PropagationError, TimeLimitReached):
            pass
        if nu is None:
            nu = np.zeros(self.n_nu)
            if z_end is not None and self.n_nu:
                # lam(tf) = dphi/dx + Jh^T nu is linear in nu: fit it to the propagated lam(tf).
                R, _, _, R_nu = (np.array(a) for a in self.terminal_jac(tf, z_end, nu, self.p))
                lam_rows = slice(self.n_nu, self.n_nu + n)
                nu = np.linalg.lstsq(R_nu[lam_rows], -R[lam_rows].ravel(), rcond=None)[0]
        return self.pack(lam0, nodes, np.asarray(nu, float), tf)

    def bounds(self):
        lo = -np.inf * np.ones(self.n_w)
        hi = np.inf * np.ones(self.n_w)
        if self.free:
            lo[-1], hi[-1] = self.problem.final_time.bounds
        return lo, hi

    # -- one start -----------------------------------------------------------------------
    def solve_start(self, w0: np.ndarray) -> NewtonOutcome:
        """Damped Newton from w0, ending in a `NewtonOutcome`.

        The step is the minimum-norm least-squares solution of ``J dw = -r`` (a rank-deficient
        Jacobian, e.g. costates that only drive a held singular channel, leaves those
        unknowns alone), halved until ``||r||_2`` decreases (Armijo); tf is clipped to its
        bounds. Quadratic convergence near a regular extremal, unlike a trust-region method
        that keeps rejecting full steps.
        """
        self._cache, self.best = None, None
        lo, hi = self.bounds()
        w = np.clip(w0, lo, hi)
        detail, raw, it = "", "max-iterations", 0
        try:
            r, J = self.evaluate(w)
            history = [float(np.linalg.norm(r))]
            while it < self.opts.max_iterations:
                if _inf_norm(r) <= self.opts.tolerance:
                    raw = "converged"
                    break
                it += 1
                step = self._line_search(w, np.linalg.lstsq(J, -r, rcond=1e-13)[0], history[-1])
                if step is None:
                    raw, detail = "stagnated", "the Newton step no longer decreases the residual"
                    break
                w, r, J = step
                history.append(float(np.linalg.norm(r)))
                stalled = self._stalled(history)
                if stalled:
                    raw, detail = "stagnated", stalled
                    break
        except PropagationError as err:
            detail, raw = f"propagation failed: {err}", "propagation-error"
        except (ValueError, np.linalg.LinAlgError) as err:
            detail, raw = f"linear algebra failed: {err}", "numerical-error"
        except TimeLimitReached as err:
            # No evaluation after the deadline: the best iterate seen is returned as it is.
            w_b, r_b = (self.best[1], self.best[2]) if self.best is not None else (w, None)
            return NewtonOutcome(w=w_b, residual=r_b, status=Status.TIME_LIMIT, detail=str(err),
                                 iterations=it, raw="time-limit")  # fmt: skip
        return self._outcome(w, it, raw, detail)

    def _line_search(self, w, dw, norm2):
        """Armijo backtracking along dw (halving, at most 10 times): ``(w, r, J)`` at the first
        step that decreases ``||r||_2`` enough, or None. tf is clipped to its bounds."""
        lo, hi = self.bounds()
        alpha = 1.0
        while alpha >= 1.0 / 1024:
            w_try = np.clip(w + alpha * dw, lo, hi)
            try:
                r_try, J_try = self.evaluate(w_try)
            except PropagationError:
                alpha *= 0.5
                continue
            if float(np.linalg.norm(r_try)) <= (1.0 - 1e-4 * alpha) * norm2:
                return w_try, r_try, J_try
            alpha *= 0.5
        return None

    def _stalled(self, history: list[float]) -> str:
        """Why the start is abandoned for slow progress ("" to go on).

        Newton near a regular root gains orders of magnitude in a few steps; less than a
        halving over the last `stall_iterations` steps means the start is wandering
        (typically: no switch inside [0, tf], so the exact law gives no sensitivity to the
        costate).
        """
        k = self.opts.stall_iterations
        if k and len(history) > k and history[-1] > 0.5 * history[-1 - k]:
            return f"less than a halving of the residual in {k} Newton steps"
        return ""

    def _outcome(self, w, it: int, raw: str, detail: str) -> NewtonOutcome:
        """The outcome at the end of the iteration: the best iterate seen, its residual and
        the status its residual (or the iteration's stop reason) gives."""
        if self.best is not None and self._norm_at(w) > self.best[0]:
            w = self.best[1]
        r = self._residual_at(w)
        if r is None and self.deadline is not None and self.deadline.expired:
            why = self.deadline.message()
            return NewtonOutcome(w=w, residual=None, status=Status.TIME_LIMIT, detail=why,
                                 iterations=it, raw="time-limit")  # fmt: skip
        if r is None:
            why = detail or "propagation failed"
            return NewtonOutcome(w=w, residual=None, status=Status.NUMERICAL_ERROR, detail=why,
                                 iterations=it, raw=raw)  # fmt: skip
        norm = _inf_norm(r)
        if norm <= self.opts.tolerance:
            w, r = self._minimum_norm(w, r)
            return NewtonOutcome(
                w=w, residual=r, status=Status.SOLVED, detail="", iterations=it, raw="converged"
            )
        status = {
            "max-iterations": Status.MAX_ITERATIONS,
            "propagation-error": Status.NUMERICAL_ERROR,
            "numerical-error": Status.NUMERICAL_ERROR,
        }.get(raw, Status.NOT_CONVERGED)
        detail = detail or f"||residual||_inf = {norm:.3g} > tolerance {self.opts.tolerance:g}"
        detail += f" (||residual||_inf = {norm:.3g})" if "residual" not in detail else ""
        return NewtonOutcome(w=w, residual=r, status=status, detail=detail, iterations=it, raw=raw)

    def _residual_at(self, w):
        try:
            return self.evaluate(w)[0]
        except (PropagationError, TimeLimitReached):
            return None

    def _norm_at(self, w):
        r = self._residual_at(w)
        return np.inf if r is None else _inf_norm(r)

    def _minimum_norm(self, w, r):
        """Among a continuum of extremals (rank-deficient Jacobian), the minimum-norm one.

        A channel held at a fixed singular value leaves the costates that only drive it
        undetermined; projecting w onto the orthogonal complement of null(J) removes that
        arbitrary part (exactly, when the residual is affine along the null space) and the
        projected point is kept only if it still satisfies the tolerance.
        """
        _, J = self.evaluate(w)
        if J.size == 0:
            return w, r
        _, sv, Vt = np.linalg.svd(J)
        rank = int(np.sum(sv > 1e-9 * sv[0])) if sv.size else 0
        N = Vt[rank:].T
        if N.shape[1] == 0:
            return w, r
        if self.free:
            N = N[:, np.abs(N[-1]) < 1e-12]  # never move tf along a null direction
            if N.shape[1] == 0:
                return w, r
        w_new = w - N @ (N.T @ w)
        r_new = self._residual_at(w_new)
        if r_new is not None and float(np.max(np.abs(r_new))) <= self.opts.tolerance:
            return w_new, r_new
        self._residual_at(w)  # restores the cache (and the Jacobian) at w
        return w, r

    # -- the returned trajectory ---------------------------------------------------------
    def trajectory(self, w):
        """Dense propagation of the iterate (segment by segment from its nodes)."""
        lam0, nodes, nu, tf = self.unpack(w)
        tk = self.grid(tf)
        dense = np.linspace(0.0, tf, self.opts.samples)
        # Sampling the returned iterate gets its own short allowance (5 % of the limit)
        # so that a timed-out solve still ends promptly, with a partial trajectory if need be.
        running, limit = self.deadline, self.opts.time_limit
        self.deadline = None if limit is None else Deadline(SAMPLING_ALLOWANCE * limit)
        arcs, switches, cost = [], [], 0.0
        complete = True
        z = np.concatenate([self.x0, lam0])
        for k in range(self.K):
            z_start = z if k == 0 else nodes[k - 1]
            try:
                pr = self.arcs.propagate(
                    tk[k], z_start, tk[k + 1], dense=dense, with_cost=True, **self.prop_kwargs()
                )
            except (PropagationError, TimeLimitReached):
                complete = False
                break
            arcs += pr.arcs
            switches += pr.switch_times
            cost += pr.cost
        self.deadline = running
        if not arcs:
            return None, switches, None, complete
        ts, zs, us = [], [], []
        law = GridFunction(self.arcs.control.fun)  # one vectorised call per arc
        for a in arcs:
            ts.append(a.t)
            zs.append(a.z)
            us.append(law(a.t, a.z, self.p, a.v)[0])
        t = np.concatenate(ts)
        Z = np.hstack(zs)
        U = np.hstack(us)
        prob = self.problem
        if complete:
            x_f = Z[: self.n, -1]
            cost += float(prob.functions.phi(tf, x_f, self.p))
        dense = _arcs_dense(arcs, law, self.p, self.n)
        traj = Trajectory.labelled(prob, t=t, x=Z[: self.n], u=U, costate=Z[self.n :], dense=dense)
        return traj, switches, (cost if complete else None), complete

    def path_violation(self, traj) -> float:
        if traj is None or self.problem.path_constraints.shape[0] == 0:
            return 0.0
        G = evaluate_on_grid(self.g, traj.t, traj.x, traj.u, self.p)[0]
        return float(np.max(G)) if G.size else 0.0


def _inf_norm(r: np.ndarray) -> float:
    return float(np.max(np.abs(r))) if r.size else 0.0


def normalise_start(pmp: PMPSystem, lam0: np.ndarray) -> np.ndarray:
    """Scale a random lam(0) by c > 0 so that H(0) = 0 when that is necessary.

    For a free final time and an autonomous problem H is constant along an extremal and
    vanishes at tf, so H(0) = 0 too; a random draw is therefore moved onto that condition by
    a positive scaling (which keeps the sign of every switching function, hence the arc
    structure of a bang-bang start). Found on a log grid of c then refined by Brent's method;
    a draw without a root is kept as drawn.
    """
    prob = pmp.problem
    if not (prob.final_time.is_free and prob.is_autonomous) or ca.depends_on(
        prob.terminal_cost, prob.time
    ):
        return lam0
    from scipy.optimize import brentq

    x0, pv = prob.initial_state, prob.parameter_values

    def H(logc):
        z = np.concatenate([x0, np.exp(logc) * lam0])
        return float(pmp.hamiltonian(0.0, z, pv))

    grid = np.linspace(np.log(1e-4), np.log(1e4), 33)
    vals = [H(g) for g in grid]
    for a, b, fa, fb in zip(grid, grid[1:], vals, vals[1:]):
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb <= 0:
            return np.exp(brentq(H, a, b, xtol=1e-12)) * lam0
    return lam0


def _arcs_dense(arcs: list, law: GridFunction, p: np.ndarray, n: int) -> Callable:
    """``t -> (x, u, lam)`` (`ocp.Trajectory.dense`) on the arcs' own solve_ivp dense output,
    the control from each arc's law with its held bang-bang values; at a switch instant the
    arc after it (the library's convention for a value at a jump)."""
    starts = np.array([a.t[0] for a in arcs])

    def evaluate(tq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tq = np.atleast_1d(np.asarray(tq, dtype=float))
        owner = np.clip(np.searchsorted(starts, tq, side="right") - 1, 0, len(arcs) - 1)
        z = np.empty((2 * n, tq.size))
        u: np.ndarray | None = None
        for k in np.unique(owner):
            a, sel = arcs[k], owner == k
            if a.sol is not None:
                z[:, sel] = a.sol(tq[sel])[: 2 * n]
            else:  # an empty span: its two samples
                z[:, sel] = np.vstack([np.interp(tq[sel], a.t, row) for row in a.z])
            u_k = law(tq[sel], z[:, sel], p, a.v)[0]
            if u is None:
                u = np.empty((u_k.shape[0], tq.size))
            u[:, sel] = u_k
        assert u is not None  # at least one arc owns every query
        return z[:n], u, z[n:]

    return evaluate
