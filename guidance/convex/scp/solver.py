"""Successive convexification of an `OptimalControlProblem`: SCvx and PTR.

The nonconvex problem is discretised once (`guidance.convex.scp._discretize`: time dilation,
FOH or ZOH control, RK4 discrete map and its AD sensitivities) and solved as a sequence of
convex subproblems (`guidance.convex.scp._subproblem`: one DPP CVXPY problem, re-solved by
Clarabel with each reference's coefficients as parameters). Everything the vocabulary can
state goes through the same path: dynamics, running and terminal cost, control box, path
constraints ``g <= 0``, target or manifold, fixed or free final time.

Mesh (`SCvxOptions.breakpoints`, ``density``, ``control_jumps``). The nodes are the direct
methods' (`guidance.direct.mesh_nodes`: a node at every breakpoint, uniform between), so SCvx,
HS and Radau can be compared on the same mesh; with ``control_jumps`` each breakpoint is a
doubled node (a zero-length interval, the identity flow) whose two FOH controls are the left
and right limits, so a bang-bang switch put on it (`crosscheck.solve_scp_on_arcs`) leaves no
ramp. Measured on the seed's minimum-fuel landings at N = 50: 1e-11 from the closed form
(2.2e-4 on the uniform mesh), 4e-9 from HS and Radau on the same mesh.

Convexification (what is kept, what is linearised). The rule is uniform, with no detection of
convexity: every constraint function (dynamics, g, h) is linearised about the reference, each
with an l1-penalised buffer (virtual control ``nu`` on the dynamics and on h, a nonnegative
slack on g), so a linear constraint is kept exactly and a nonlinear one is replaced by its
tangent. The control box and the final-time bounds are kept as they are. The cost is replaced
by its exact first-order model plus the PSD part of its node-wise Hessian (trapezoidal weights;
exact for a convex quadratic L, as in the seed's problems). At a converged iterate the step is
zero, so every linearisation is exact there and the iterate satisfies the discrete problem
(defects, g and h at the nodes) to ``feasibility_tol``.

Free final time (`SCvxOptions.free_time`). The time dilation ``t = sigma s`` is part of the
discretisation (its sensitivity S_k is exact). By default (``"auto"``) sigma is first held at
the reference's value and chosen by an outer safeguarded secant search on ``dJ*/dtf = 0``, where
J*(tf) is the converged fixed-tf discrete optimum and dJ*/dtf its envelope derivative from the
dual of the held sigma (`SuccessiveConvexification._dcost_dtf`). Why not sigma as a variable:
on the seed's landing phases the bilinear ``sigma f(x, u)`` makes the linear model's error
``O(dsigma dx)``; from a straight line the l1 penalty first stretches tf (6 s to 10 s), then
every trust-region step on the way back moves tf by ~0.05 s at a ratio near 0.4 (60 SCvx
iterations did not converge); the same crawl follows release from a converged fixed-tf point
away from the optimal tf. Fixed-tf SCP converges in ~5-10 iterations on those problems, and
each outer step restarts from the previous solution (2-4 iterations).
Where the search cannot end on a converged fixed-tf solve -- a minimum-time problem, whose
fixed-tf problems are infeasible below the optimal tf and have ``dJ*/dtf = 1`` above it --
sigma is released from the best iterate: a variable of every subproblem, linearised with the
dynamics (``S_k dsigma``), bounded by the tf bounds and the trust radius (`_zeta_bounds`), so
that ``J = tf`` is a linear objective (Malyuta et al. 2022, "time dilation"). Measured on the
seed's ascent (N = 50): 13 iterations with tf free after the scan and search; from a straight
line with ``free_time="dilation"`` 51; both end at the same tf to 2e-14.

Merit function (Mao et al. 2016, Eq. 11), in the solver's scaled units::

    phi_lam(z) = J(z) / s_J + lam (sum |Dx^-1 d_k| + sum max(0, g / s_g) + sum |h / s_h|)

and the subproblem's optimal value L is its convex model. SCvx takes ``rho = (phi_lam(ref) -
phi_lam(cand)) / (phi_lam(ref) - L)`` and applies the update rule of `SCvxOptions`; PTR accepts
every step and penalises its size (`PTROptions`).

Statuses: SOLVED (converged and feasible), INFEASIBLE (converged to a point that violates the
constraints: the penalty cannot remove the virtual control), NOT_CONVERGED (trust region
collapsed), MAX_ITERATIONS, NUMERICAL_ERROR (a subproblem failed). The last accepted iterate is
returned in every case.

References
----------
Y. Mao, M. Szmuk, B. Acikmese, "Successive convexification of non-convex optimal control
problems and its convergence properties", IEEE CDC 2016 (arXiv:1608.05133), Algorithm 1.
D. Malyuta et al., "Convex optimization for trajectory generation", IEEE Control Systems
Magazine 42(5), 2022 (arXiv:2106.09125), Sec. "SCvx" and "PTR". Reference implementation:
SCPToolbox.jl (UW-ACL), src/solvers/scvx.jl, ptr.jl.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from guidance.convex._clarabel import status_from_cvxpy
from guidance.convex.scp._discretize import Discretization, Evaluation
from guidance.convex.scp._subproblem import Step, Subproblem, path_duals
from guidance.convex.scp.free_time import _FreeTime, _Run, _Scaling
from guidance.convex.scp.result import PTROptions, ScpIteration, ScpResult, SCvxOptions
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.problem import OptimalControlProblem, TargetState
from ocp.result import SolveResult, SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["SuccessiveConvexification", "solve_scvx", "solve_ptr", "straight_line_guess"]


@dataclass(frozen=True, eq=False)
class _Trial:
    """A candidate iterate of one subproblem and the verdict on it (`_trial`)."""

    X: np.ndarray
    U: np.ndarray
    sigma: float
    ev: Evaluation
    merit: float
    worst: float
    record: ScpIteration  # iteration, solver and wall times filled in by _iterate
    trust: float  # the next trust radius (SCvx) or weight (PTR)
    converged: bool


def _terminal_point(problem: OptimalControlProblem) -> np.ndarray:
    """A point on the terminal set near x0: the target, or Gauss-Newton on h(tf, x) = 0."""
    x = problem.initial_state.copy()
    if problem.terminal is None:
        return x
    if isinstance(problem.terminal, TargetState):
        x[list(problem.terminal.indices)] = problem.terminal.values
        return x
    tf = problem.final_time.guess
    fn = problem.functions
    jac = ca.Function("dh", [problem.state], [ca.jacobian(fn.h(tf, problem.state,
                      problem.parameter_values), problem.state)])  # fmt: skip
    for _ in range(20):  # min-norm Newton steps (the nearest point, to first order)
        h = np.array(fn.h(tf, x, problem.parameter_values)).ravel()
        if np.max(np.abs(h), initial=0.0) < 1e-12:
            break
        x = x - np.linalg.lstsq(np.array(jac(x)), h, rcond=None)[0]
    return x


def straight_line_guess(problem: OptimalControlProblem, intervals: int) -> Trajectory:
    """Guess states on the straight line from x0 to the terminal set, controls 0 in the box.

    The end point is the target (other states held at x0) or, for a manifold, the point that
    min-norm Newton steps on ``h(tf, x) = 0`` reach from x0. Time grid: the fixed tf or the
    free-time guess, N + 1 uniform nodes.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem.
    intervals : int
        N.

    Returns
    -------
    Trajectory
        ``x`` (n_x, N + 1), ``u`` (n_u, N + 1) (0 clipped to the control box), no costate.
    """
    N = intervals
    xf = _terminal_point(problem)
    s = np.linspace(0.0, 1.0, N + 1)
    X = problem.initial_state[:, None] * (1 - s) + xf[:, None] * s
    u = np.clip(0.0, problem.control_lower, problem.control_upper)
    U = np.repeat(u[:, None], N + 1, axis=1)
    return Trajectory.labelled(problem, t=problem.final_time.guess * s, x=X, u=U)


class SuccessiveConvexification(_FreeTime):
    """SCvx or PTR for one problem, built once (discretisation and DPP subproblem).

    Parameters
    ----------
    problem : OptimalControlProblem
    options : SCvxOptions or PTROptions
        The algorithm is the type of the options.

    Notes
    -----
    `solve` may be called repeatedly (new initial guesses, new initial states).
    """

    def __init__(
        self, problem: OptimalControlProblem, *, options: SCvxOptions | PTROptions | None = None
    ) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError(
                "problem", "an OptimalControlProblem", type(problem).__name__
            )
        options = SCvxOptions() if options is None else options
        if not isinstance(options, (SCvxOptions, PTROptions)):
            raise ProblemDefinitionError("options", "SCvxOptions or PTROptions", options)
        t0 = time.perf_counter()
        self.problem, self.options = problem, options
        self.algorithm = "scvx" if isinstance(options, SCvxOptions) else "ptr"
        self.disc = Discretization(problem, options.mesh, options.hold, options.rk4_steps)
        self.free = problem.final_time.is_free
        # the control box as arrays (OptimalControlProblem fills in +-inf where unbounded)
        self._lower = np.asarray(problem.control_lower, dtype=float)
        self._upper = np.asarray(problem.control_upper, dtype=float)
        self.sub = Subproblem(
            n_x=problem.n_x, n_u=problem.n_u, N=self.disc.N, n_g=self.disc.n_g,
            n_h=self.disc.n_h, free=self.free, hold=options.hold, lower=self._lower,
            upper=self._upper, algorithm=self.algorithm, lam=options.penalty, ds=self.disc.ds,
        )  # fmt: skip
        st, ctl, prm = problem.state, problem.control, problem.parameters
        self._gx = ca.Function("scp_gx", [problem.time, st, ctl, prm],
                               [ca.jacobian(problem.path_constraints, st)])  # fmt: skip
        self._hx = ca.Function("scp_hx", [problem.time, st, prm],
                               [ca.jacobian(problem.terminal_expression, st)])  # fmt: skip
        self.build_time = time.perf_counter() - t0

    # -- setup -----------------------------------------------------------------------------
    def _reference(
        self, guess: Trajectory | SolveResult | None
    ) -> tuple[np.ndarray, np.ndarray, float]:
        pr, N = self.problem, self.options.intervals
        if guess is None:
            guess = straight_line_guess(pr, N)
        if isinstance(guess, SolveResult):
            guess = guess.trajectory
        if not isinstance(guess, Trajectory) or guess.n_x != pr.n_x or guess.n_u != pr.n_u:
            raise ProblemDefinitionError(
                "guess", f"a Trajectory with {pr.n_x} states and {pr.n_u} controls", guess
            )
        lo, hi = self._tf_bounds() if self.free else (0.0, np.inf)
        sigma = float(np.clip(guess.tf - guess.t0, lo, hi)) if self.free else pr.final_time.guess
        span = guess.tf - guess.t0
        t = guess.t0 + span * self.disc.s
        X = guess(t)
        # the first node of a doubled pair (control_jumps) holds the left limit u(s_j-)
        left = np.flatnonzero(self.disc.ds == 0)
        tq = t.copy()
        tq[left] -= 1e-12 * span
        U = np.clip(guess.control_at(tq), self._lower[:, None], self._upper[:, None])
        if self.options.hold == "zoh":
            U[:, -1] = U[:, -2]
        return X, U, sigma

    def _scaling(self, X: np.ndarray, U: np.ndarray, sigma: float) -> _Scaling:
        def unit(v):
            # a range at rounding level (a warm start whose symmetric states are 1e-20, not 0)
            # is no scale: it would make the unit 1e-20 and the dual costate p = s_J y~ / Dx
            # 1e13 in those states; such rows get the unit 1, as an exactly zero range does
            return np.where(v > 1e-9 * max(float(np.max(v, initial=0.0)), 1.0), v, 1.0)

        # State units: the larger of the guess's range and that of the guess's controls flown
        # from x0 (capped at 10 max(line, 1), as an unstable flow may diverge); the straight
        # line alone says nothing of the states the dynamics move (the hover's mass, speeds).
        line = np.maximum(np.abs(X).max(axis=1), np.ptp(X, axis=1))
        with np.errstate(all="ignore"):
            flown = np.abs(self.disc.simulate(X[:, 0], U, sigma)).max(axis=1)
        flown = np.where(np.isfinite(flown), flown, 0.0)
        Dx = unit(np.maximum(line, np.minimum(flown, 10 * np.maximum(line, 1.0))))
        width = self._upper - self._lower
        Du = unit(np.where(np.isfinite(width), width / 2, np.abs(U).max(axis=1)))
        ev = self.disc.evaluate(X, U, sigma)
        lin = self.disc.linearize(X, U, sigma)
        bad = [
            k
            for k, v in vars(lin).items()
            if isinstance(v, np.ndarray) and not np.isfinite(v).all()
        ]
        if bad or not np.isfinite(ev.cost):
            raise ProblemDefinitionError(
                "guess",
                "a trajectory where f, L, phi, g and h are differentiable",
                f"non-finite derivatives ({', '.join(bad) or 'cost'}) at the guess",
            )
        sg = np.ones(self.disc.n_g)
        if self.disc.n_g:
            grad = np.concatenate([lin.Gx * Dx[None, None, :], lin.Gu * Du[None, None, :]], axis=2)
            sg = unit(np.linalg.norm(grad, axis=2).max(axis=0))
        sh = unit(np.linalg.norm(lin.Hx * Dx[None, :], axis=1)) if self.disc.n_h else np.ones(0)
        # sigma's unit is a tenth of the guess: sigma multiplies f, so a unit step in the
        # scaled time and the states at once is a bilinear change the linear model mispredicts
        return _Scaling(
            x=Dx, u=Du, sigma=0.1 * float(sigma), cost=max(abs(ev.cost), 1.0), g=sg, h=sh
        )

    def _merit(self, ev: Evaluation, sc: _Scaling) -> tuple[float, float]:
        """(penalised scaled cost, largest scaled violation) of an evaluated iterate."""
        d = np.abs(ev.defects) / sc.x[:, None]
        g = np.maximum(ev.g, 0.0) / sc.g[:, None]
        h = np.abs(ev.h) / sc.h
        pen = float(d.sum() + g.sum() + h.sum())
        worst = float(max(d.max(initial=0.0), g.max(initial=0.0), h.max(initial=0.0)))
        return ev.cost / sc.cost + self.options.penalty * pen, worst

    # -- the iteration ---------------------------------------------------------------------
    def solve(
        self,
        guess: Trajectory | SolveResult | None = None,
        *,
        initial_state: ArrayLike | None = None,
    ) -> ScpResult:
        """Run SCvx / PTR from ``guess``.

        Parameters
        ----------
        guess : Trajectory or SolveResult, optional
            Any trajectory or result with one (default a straight line,
            `straight_line_guess`), resampled on the mesh.
        initial_state : array_like, shape (n_x,), optional
            Replaces the problem's x0.

        Returns
        -------
        ScpResult
            Status, last accepted iterate, its discrete cost, per-iteration history.
        """
        opt, pr, disc = self.options, self.problem, self.disc
        x0 = pr.initial_state if initial_state is None else np.asarray(initial_state, float)
        if x0.shape != (pr.n_x,) or not np.all(np.isfinite(x0)):
            raise ProblemDefinitionError("initial_state", f"{pr.n_x} finite values", x0)
        start = time.perf_counter()
        X, U, sigma = self._reference(guess)
        X[:, 0] = x0
        sc = self._scaling(X, U, sigma)
        run = self._free_time(X, U, sigma, x0, sc) if self.free else None
        if run is None:
            run = _Run(X=X, U=U, sigma=sigma, x0=x0, sc=sc)
            self._iterate(run)
        traj = Trajectory.labelled(
            pr, t=run.sigma * disc.s, x=run.X, u=run.U, costate=self._costate(run)
        )
        nu = self._nu(run)
        solver_time = float(sum(it.solver_time for it in run.history))
        stats = SolverStats(
            backend="clarabel", raw_status=run.status.name, iterations=len(run.history),
            wall_time=time.perf_counter() - start, solver_time=solver_time,
            build_time=self.build_time,
            extra={"algorithm": self.algorithm},
        )  # fmt: skip
        return ScpResult(
            problem_name=pr.name, method=self.algorithm, status=run.status, trajectory=traj,
            cost=run.cost, stats=stats, detail=run.detail, final_time=float(run.sigma),
            history=tuple(run.history), defect=run.worst, algorithm=self.algorithm,
            options=opt, duals=run.duals, dcost_dtf=run.dcost_dtf, nu=nu,
            tf_search=tuple(run.tf_search), accuracy=self._accuracy(run),
            path_multipliers=path_duals(run.duals, run.sc),
        )  # fmt: skip

    def _iterate(self, run: _Run, tf: float | None = None, release: bool = False) -> None:
        """SCvx / PTR at a fixed tf from run's reference (updated in place).

        ``tf`` (default run.sigma): the first subproblem moves sigma there with the
        linearised time-dilation sensitivity, the later ones hold it. ``release``: sigma is
        a variable of every subproblem instead (time dilation), within the tf bounds and,
        for SCvx, the trust region.
        """
        opt, disc, sub = self.options, self.disc, self.sub
        sc = run.sc
        run.ev = disc.evaluate(run.X, run.U, run.sigma)
        merit, run.worst = self._merit(run.ev, sc)
        trust = opt.trust_radius if isinstance(opt, SCvxOptions) else opt.trust_weight
        kwargs = opt.clarabel.as_kwargs()
        lin = None
        run.status, run.detail = Status.MAX_ITERATIONS, ""
        for _ in range(max(opt.max_iterations - len(run.history), 0)):
            k = len(run.history)
            t_it = time.perf_counter()
            if lin is None:  # a rejected step keeps the reference and its linearisation
                lin = disc.linearize(run.X, run.U, run.sigma, **run.multipliers)
            dz = 0.0 if tf is None else (tf - run.sigma) / sc.sigma
            bounds = self._zeta_bounds(run.sigma, sc, trust) if release else None
            sub.set_reference(lin, run.X, run.U, run.sigma, run.x0, sc, self._lower,
                              self._upper, zeta_fixed=dz, zeta_bounds=bounds)  # fmt: skip
            sub.set_weight(trust)
            solved = sub.solve(kwargs)
            if solved.step is None:
                status = status_from_cvxpy(solved.raw_status)
                run.status = Status.NUMERICAL_ERROR if status.success else status
                run.detail = f"subproblem {k}: {solved.raw_status}"
                return
            trial = self._trial(run, solved.step, merit, dz, release, trust)
            run.history.append(replace(trial.record, iteration=k, solver_time=solved.solve_time,
                                       wall_time=time.perf_counter() - t_it))  # fmt: skip
            if trial.record.accepted:
                merit, lin, tf = trial.merit, None, None
                self._accept(run, trial)
            trust = trial.trust
            if trial.converged:
                self._converged(run, k, trial.record.accepted)
                return
            if isinstance(opt, SCvxOptions) and trust < opt.radius_min:
                run.status = Status.NOT_CONVERGED
                run.detail = f"trust region collapsed (r = {trust:.2e} < {opt.radius_min:g})"
                return
        run.detail = f"{opt.max_iterations} iterations, scaled violation {run.worst:.2e}"

    def _trial(
        self, run: _Run, step: Step, merit: float, dz: float, release: bool, trust: float
    ) -> _Trial:
        """The candidate of ``step`` from run's reference: its merit, the ratio test (SCvx) or
        acceptance (PTR), the next trust radius or weight, and whether the iteration has
        converged. ``dz``: the subproblem's held change of sigma (a released sigma's own
        ``step.zeta`` instead)."""
        opt, sc = self.options, run.sc
        assert run.ev is not None  # evaluated by _iterate before the first subproblem
        if release:
            dz = step.zeta  # the step's own change of sigma; no predictor
        X = run.X + sc.x[:, None] * step.xi
        U = run.U + sc.u[:, None] * step.mu
        sigma = run.sigma + sc.sigma * dz
        ev = self.disc.evaluate(X, U, sigma)
        merit_c, worst = self._merit(ev, sc)
        model = run.ev.cost / sc.cost + step.model + opt.penalty * step.penalty
        predicted = merit - model
        size = float(max(np.abs(step.xi).max(), np.abs(step.mu).max(),
                         abs(step.zeta) if release else 0.0))  # fmt: skip
        ratio = (merit - merit_c) / predicted if predicted > 0 else np.nan
        # PTR's proximal term shortens every step, so its predicted decrease is small long
        # before the optimum: it stops on the step alone
        small = predicted <= opt.tol * max(1.0, abs(merit)) and self.algorithm == "scvx"
        converged = (release or dz == 0) and (small or size <= opt.tol_step)
        accept, new_trust = self._update(ratio, trust)
        if dz != 0 and not release:  # the predictor to a new tf is a new problem's
            # reference: no ratio test
            accept, new_trust = True, trust
        record = ScpIteration(
            iteration=0, final_time=float(sigma), cost=ev.cost, defect=worst,
            virtual_control=step.virtual_control, trust=trust,
            ratio=float(ratio) if self.algorithm == "scvx" else np.nan,
            predicted=float(predicted), step=size, accepted=accept, solver_time=0.0,
            wall_time=0.0,
        )  # fmt: skip
        return _Trial(X, U, sigma, ev, merit_c, worst, record, new_trust, converged)

    def _accept(self, run: _Run, trial: _Trial) -> None:
        """The candidate becomes the reference, with the subproblem's duals."""
        run.X, run.U, run.sigma, run.ev, run.worst = (
            trial.X,
            trial.U,
            trial.sigma,
            trial.ev,
            trial.worst,
        )
        lagrangian = self.options.curvature == "lagrangian"
        run.multipliers = self.sub.multipliers(run.sc) if lagrangian else {}
        run.duals = self._duals()
        run.dcost_dtf = self._dcost_dtf(run.sc) if self.free else None

    def _converged(self, run: _Run, k: int, accepted: bool) -> None:
        """The outcome of a converged iteration k: SOLVED if feasible, else INFEASIBLE."""
        if not accepted and not run.duals:
            # a null step from a reference that is already the fixed point (a warm start at
            # a converged solution): this subproblem, linearised about it, holds its duals
            # (the costate), which no accepted step has set
            run.duals = self._duals()
            run.dcost_dtf = self._dcost_dtf(run.sc) if self.free else None
        if run.worst <= self.options.feasibility_tol:
            run.status = Status.SOLVED
            run.detail = f"converged in {k + 1} iterations"
        else:
            run.status = Status.INFEASIBLE
            run.detail = f"converged to an infeasible point (scaled violation {run.worst:.2e})"

    def _update(self, ratio: float, trust: float) -> tuple[bool, float]:
        """(accept, next trust radius / weight): Mao et al. 2016's rule; PTR accepts all."""
        opt = self.options
        if not isinstance(opt, SCvxOptions):
            return True, trust
        accept = bool(np.isfinite(ratio) and ratio >= opt.rho0)
        if not np.isfinite(ratio) or ratio < opt.rho1:
            return accept, trust / opt.alpha
        if ratio >= opt.rho2:
            return accept, min(opt.radius_max, opt.beta * trust)
        return accept, trust

    def _costate(self, run: _Run) -> np.ndarray | None:
        """p at the nodes from the last accepted subproblem's duals (see `ScpResult`).

        ``p(0)`` is ``p(0+)``: the dual of ``x_0 = x0`` is ``dJ*/dx0``, which also holds the
        multiplier of a path constraint active at the initial node (the ground under a
        lander starting on it: ``p0 = p(0+) + Gx_0^T yg_0`` by stationarity in x_0); that
        impulse at t0 belongs to the constraint, not to the costate the adjoint continues.
        """
        d = run.duals
        if "dynamics" not in d or "initial" not in d:
            return None
        y = -run.sc.cost * np.asarray(d["dynamics"]) / run.sc.x[:, None]
        p0 = -run.sc.cost * np.asarray(d["initial"]).ravel() / run.sc.x
        if self.disc.n_g and "path" in d:
            pr = self.problem
            yg0 = run.sc.cost * np.asarray(d["path"])[:, 0] / run.sc.g
            args = (0.0, run.X[:, 0], run.U[:, 0], pr.parameter_values)
            p0 = p0 - np.array(self._gx(*args)).T @ yg0
        out = np.column_stack([p0, y])
        return out if np.all(np.isfinite(out)) else None

    def _nu(self, run: _Run) -> np.ndarray:
        """Terminal multipliers nu (n_h,) in ``p(tf) = dphi/dx + (dh/dx)^T nu``.

        CVXPY's Lagrangian term of the terminal row is ``yh~^T (h / s_h + ... - nu_h)``, so in
        the physical Lagrangian ``J + y^T (F - x_+) + nu^T h`` (`ScpResult`) ``nu = s_J yh~ /
        s_h``; stationarity in x_N, ``dphi/dx - y_{N-1} + (dh/dx)^T nu = 0``, is then the
        transversality condition with ``p(tf) = y_{N-1}`` (plus ``Gx_N^T yg_N`` of a path
        constraint active at tf, folded into nu). Empty without a terminal set.
        """
        d = run.duals.get("terminal")
        if d is None or not self.disc.n_h:
            return np.zeros(0)
        nu = run.sc.cost * np.asarray(d, dtype=float).ravel() / run.sc.h
        if self.disc.n_g and "path" in run.duals:
            # a path constraint active at tf (the ground at touchdown) adds Gx_N^T yg_N to
            # the stationarity in x_N; where it duplicates a terminal row, the split between
            # the two multipliers is arbitrary: fold it into nu (least squares), as the
            # direct methods' `crosscheck.recover_costate` does
            pr, tf = self.problem, float(run.sigma)
            yg = run.sc.cost * np.asarray(run.duals["path"])[:, -1] / run.sc.g
            args = (tf, run.X[:, -1], run.U[:, -1], pr.parameter_values)
            push = np.array(self._gx(*args)).T @ yg
            if np.any(push):
                Hx = np.array(self._hx(tf, run.X[:, -1], pr.parameter_values))
                nu = np.linalg.lstsq(Hx.T, Hx.T @ nu + push, rcond=None)[0]
        return nu if np.all(np.isfinite(nu)) else np.zeros(0)

    def _accuracy(self, run: _Run) -> Accuracy:
        """What the returned iterate means (`ocp.Accuracy`).

        Orders: an FOH control is piecewise linear, so it approximates a smooth optimal
        control to O(h^2) and the states, the dual costate and the controls at the nodes are
        second order (the cost, stationary in the control, is fourth: the measured rate of
        `test_scvx`; superconvergence of the costate, measured 3.8 on the scalar LQ, is not
        claimed); ZOH is piecewise constant, first order. Solver tolerance: the largest of
        Clarabel's gap and feasibility tolerances and the iterate's measured scaled violation
        of the nonlinear constraints (its distance from the discrete problem's feasible set).
        """
        q = 2.0 if self.options.hold == "foh" else 1.0
        cl = self.options.clarabel
        violation = run.worst if np.isfinite(run.worst) else 1.0
        return Accuracy(
            method=self.algorithm, state_order=q, costate_order=q, control_order=q,
            step=float(run.sigma) * float(np.max(self.disc.ds)),
            solver_tolerance=float(max(cl.tol_gap_rel, cl.tol_feas, violation)),
        )  # fmt: skip

    def _duals(self) -> dict:
        return {
            name: np.array(c.dual_value)
            for name, c in self.sub.constraints.items()
            if c.dual_value is not None
        }


def solve_scvx(
    problem: OptimalControlProblem,
    *,
    options: SCvxOptions | None = None,
    guess: Trajectory | SolveResult | None = None,
) -> ScpResult:
    """Solve ``problem`` by SCvx (`SCvxOptions`); see the module docstring.

    Parameters
    ----------
    problem : OptimalControlProblem
        Any problem the vocabulary states (nonconvex included).
    options : SCvxOptions, optional
        Discretisation, trust region and tolerances (default ``SCvxOptions()``).
    guess : Trajectory or SolveResult, optional
        Default `straight_line_guess`.

    Returns
    -------
    ScpResult
        Never raises on non-convergence (status and last iterate instead).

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
    SCvx on 20 intervals (first-order hold) converges in a few convex subproblems:

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from guidance.convex import SCvxOptions, solve_scvx
    >>> result = solve_scvx(problem, options=SCvxOptions(intervals=20))
    >>> print(result.status.name, f"{result.cost:.5f}")
    SOLVED 2.25843
    >>> result.trajectory.x.shape  # (n_x, N + 1): time on the last axis
    (1, 21)
    """
    return _solve(problem, SCvxOptions, options, guess)


def solve_ptr(
    problem: OptimalControlProblem,
    *,
    options: PTROptions | None = None,
    guess: Trajectory | SolveResult | None = None,
) -> ScpResult:
    """Solve ``problem`` by PTR (`PTROptions`, penalised trust region); see the module docstring.

    Parameters
    ----------
    problem : OptimalControlProblem
        Any problem the vocabulary states (nonconvex included).
    options : PTROptions, optional
        Discretisation, trust weight and tolerances (default ``PTROptions()``).
    guess : Trajectory or SolveResult, optional
        Default `straight_line_guess`.

    Returns
    -------
    ScpResult
        Never raises on non-convergence (status and last iterate instead).

    Raises
    ------
    ProblemDefinitionError
        Bad input, before any solve.
    """
    return _solve(problem, PTROptions, options, guess)


def _solve(
    problem: OptimalControlProblem,
    kind: type[SCvxOptions] | type[PTROptions],
    options: SCvxOptions | PTROptions | None,
    guess: Trajectory | SolveResult | None,
) -> ScpResult:
    """`solve_scvx` / `solve_ptr`: ``options`` of type ``kind`` (default ``kind()``)."""
    options = kind() if options is None else options
    if not isinstance(options, kind):
        raise ProblemDefinitionError("options", kind.__name__, options)
    return SuccessiveConvexification(problem, options=options).solve(guess)
