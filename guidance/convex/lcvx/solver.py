"""Lossless convexification of powered-descent guidance (A&P 2007; Blackmore et al. 2010).

The min-fuel problem is solved as the SOCP P4 in the variables ``z = ln m``, ``u = T/m`` and
the slack ``sigma >= ||u||`` (A&P 2007, problem 4, Eq. 17-22)::

    minimise   -z(tf)                              (= maximise the final mass)
    subject to x_{k+1} = Phi x_k + Gm w_k + Gp w_{k+1} + cd     (exact ZOH / FOH)
               ||u_k|| <= sigma_k
               mu1_k (1 - d_k + d_k^2/2) <= sigma_k <= mu2_k (1 - d_k),  d_k = z_k - z0(t_k)
               z0(t_k) <= z_k <= ln(m_wet - alpha rho1 t_k),  z_N >= ln m_dry
               cot(gs) ||S (r_k - r_N)|| <= e1 . (r_k - r_N)           glide slope
               e1 . u_k >= cos(theta_p) sigma_k,  ||v_k|| <= V_max       (when enabled)
               x_0 = [r0, v0, ln m_wet];  r_N = q, v_N = 0

The landing-error problem P3 (Blackmore 2010) replaces ``r_N = q`` by ``e1.r_N = e1.q`` and
minimises ``||S (r_N - q)||``; the following P4 bounds that distance by the P3 optimum.

Each problem is a CVXPY problem built once per `ConvexLandingGuidance` and DPP-parametrised by
the initial state, the target, the error bound and every tf-dependent coefficient (``Phi``,
``Gm``, ``Gp``, ``cd``, the thrust and mass bounds), so neither a new initial state nor a new
tf re-canonicalises. Clarabel is called with ``warm_start=True`` and presolve off, which lets
CVXPY update the cached Clarabel solver's data instead of setting it up again.

References
----------
B. Acikmese, S. R. Ploen, J. Guid. Control Dyn. 30(5), 2007, pp. 1353-1366 (problems 3-4,
Eq. 17-22, the tf bracket of Section IV). L. Blackmore, B. Acikmese, D. P. Scharf, J. Guid.
Control Dyn. 33(4), 2010 (problems 3 and 4). Data as used in public re-implementations.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import replace

import casadi as ca
import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from guidance.convex._clarabel import SOLVER_ERROR, ClarabelOptions, status_from_cvxpy
from guidance.convex.lcvx import _build, _tf_search
from guidance.convex.lcvx._clarabel_format import SOLVER
from guidance.convex.lcvx._discretize import (
    PARAM_NAMES,
    Scaling,
    choose_scaling,
    discretization_function,
)
from guidance.convex.lcvx._socp import HOLDS, MODES, _Outcome, _Socp
from guidance.convex.lcvx.result import LcvxResult, SocpSolve, TfSearch
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IZ3

__all__ = ["ConvexLandingGuidance", "P4_ERROR_MARGIN", "solve_lcvx"]

#: Relative slack on the P3 landing error given to the following P4 (1.7 cm on 1.7 km).
P4_ERROR_MARGIN = 1e-5


class ConvexLandingGuidance:
    """Lossless-convexification guidance for one `PoweredDescentProblem`, built once.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The landing problem (its ``initial_position``, ``initial_velocity`` and ``target`` are
        the defaults of `solve`; vehicle, cones and mesh are fixed at construction).
    hold : {"foh", "zoh"}
        First-order hold (controls linear between nodes, N+1 control nodes) or zero-order hold
        (piecewise constant, N control nodes).
    options : ClarabelOptions, optional
    elastic_weight : float
        Weight of the terminal miss (scaled units) in the elastic SOCP used by the tf search;
        large enough to act as an exact penalty (the miss is 0 where the landing is feasible).

    Notes
    -----
    ``solve(initial_position=..., initial_velocity=..., target=...)`` re-solves with new values
    of CVXPY Parameters (DPP): no re-canonicalisation, and Clarabel's data is updated in place.
    """

    def __init__(
        self,
        problem: PoweredDescentProblem,
        *,
        hold: str = "foh",
        options: ClarabelOptions | None = None,
        elastic_weight: float = 10.0,
    ) -> None:
        if not isinstance(problem, PoweredDescentProblem):
            raise ProblemDefinitionError("problem", "a PoweredDescentProblem", problem)
        if hold not in HOLDS:
            raise ProblemDefinitionError("hold", f"one of {HOLDS}", hold)
        if options is None:
            options = ClarabelOptions()
        if not isinstance(options, ClarabelOptions):
            raise ProblemDefinitionError("options", "ClarabelOptions", options)
        if not (np.isfinite(elastic_weight) and elastic_weight > 0):
            raise ProblemDefinitionError("elastic_weight", "a positive number", elastic_weight)
        t0 = time.perf_counter()
        self.problem = problem
        self.hold = hold
        self.options = options
        self.elastic_weight = float(elastic_weight)
        self.scaling: Scaling = choose_scaling(problem)
        N = problem.intervals
        self.n_w = N if hold == "zoh" else N + 1
        lo, hi = problem.bracket
        if problem.final_time is not None:
            hi = max(hi, problem.final_time)
        self._tf_max = 4.0 * hi
        self._disc = discretization_function(problem, self.scaling, hold, self._tf_max)
        self._dLdtf = self._lagrangian_derivative()
        self._socps: dict[str, _Socp] = {}
        # every SOCP solved by the current `solve` call, in order (LcvxResult.socps)
        self._trace: list[SocpSolve] = []
        self.build_time = time.perf_counter() - t0

    # -- construction helpers -------------------------------------------------------------
    def _lagrangian_derivative(self) -> ca.Function:
        """``dL/dtf`` of the tf-dependent constraint terms, by AD (the envelope theorem:
        ``dJ*/dtf = dL/dtf`` at a primal-dual optimum, with ``L = J + sum y (lhs - rhs)``).

        Written with matrix (MX) symbols around one call of the discretization function, so
        the graph has a fixed number of nodes whatever N and AD differentiates the call
        through the discretization's own forward derivative: the build is linear in N (an
        SX graph of the whole Lagrangian took 1.4 s to build at N = 800, 0.1 s at N = 100).
        """
        N, n_w = self.problem.intervals, self.n_w
        tf, z_init = ca.MX.sym("tf"), ca.MX.sym("z_init")
        th = dict(zip(PARAM_NAMES, self._disc(tf, z_init)))
        X, W = ca.MX.sym("X", 7, N + 1), ca.MX.sym("W", 4, n_w)
        Yd = ca.MX.sym("Yd", 7, N)
        Ylo, Yhi = ca.MX.sym("Ylo", n_w), ca.MX.sym("Yhi", n_w)
        Yzl, Yzh = ca.MX.sym("Yzl", N + 1), ca.MX.sym("Yzh", N + 1)
        ones = ca.DM.ones(1, N)
        rhs = ca.mtimes(th["Phi"], X[:, :N]) + ca.mtimes(th["cd"], ones)
        if self.hold == "zoh":
            rhs += ca.mtimes(th["Gm"], W)
        else:
            rhs += ca.mtimes(th["Gm"], W[:, :N]) + ca.mtimes(th["Gp"], W[:, 1:])
        z = X[IZ3.z, :].T
        zc, sig = z[:n_w], W[3, :].T
        lower = th["c1"] - th["mu1"] * zc + (th["a"] * zc - th["b"]) ** 2 - sig
        upper = sig - (th["c2"] - th["mu2"] * zc)
        L = (
            ca.sum1(ca.sum2(Yd * (X[:, 1:] - rhs)))
            + ca.dot(Ylo, lower)
            + ca.dot(Yhi, upper)
            + ca.dot(Yzl, th["zlo"] - z)
            + ca.dot(Yzh, z - th["zhi"])
        )
        return ca.Function(
            "dLdtf", [tf, z_init, X, W, Yd, Ylo, Yhi, Yzl, Yzh], [ca.jacobian(L, tf)]
        )

    def _socp(self, mode: str) -> _Socp:
        if mode not in self._socps:
            self._socps[mode] = _Socp(self, mode)
        return self._socps[mode]

    def prepare(self, *modes: str) -> ConvexLandingGuidance:
        """Build (canonicalise) the SOCPs of the given modes now rather than on first use.

        Parameters
        ----------
        *modes : str
            Among ``MODES`` (default ``"fuel"`` alone).

        Returns
        -------
        ConvexLandingGuidance
            ``self``, for chaining.

        Raises
        ------
        ProblemDefinitionError
            An unknown mode.
        """
        for mode in modes or ("fuel",):
            if mode not in MODES:
                raise ProblemDefinitionError("modes", f"any of {MODES}", mode)
            self._socp(mode)
        return self

    # -- one SOCP -------------------------------------------------------------------------
    def _solve_socp(
        self, mode: str, tf: float, x0: np.ndarray, q: np.ndarray, dmax: float | None = None
    ) -> _Outcome:
        """Solve the SOCP ``mode`` at ``tf`` from ``x0`` (6 or 7 values) to ``q`` (scaled)."""
        t_wall = time.perf_counter()
        if not 0 < tf <= self._tf_max:
            raise ProblemDefinitionError("tf", f"a final time in (0, {self._tf_max:.6g}] s", tf)
        socp = self._socp(mode)
        z_init = self._set_parameters(socp, tf, x0, q, dmax)
        try:
            with warnings.catch_warnings():
                # "Solution may be inaccurate": the status (SOLVED_INACCURATE) says so.
                warnings.simplefilter("ignore", UserWarning)
                socp.problem.solve(solver=SOLVER, warm_start=True, **self.options.as_kwargs())
            raw = socp.problem.status
        except cp.error.SolverError:
            raw = SOLVER_ERROR
        st = socp.problem.solver_stats
        iters = getattr(st, "num_iters", None) if st is not None else None
        status = status_from_cvxpy(raw, iters, self.options.max_iter)
        solver_time = float(getattr(st, "solve_time", 0.0) or 0.0) if st else 0.0
        solution = {}
        if status.success and socp.X.value is not None:
            solution = self._solution(socp, tf, z_init)
        wall = time.perf_counter() - t_wall
        self._trace.append(SocpSolve(mode, tf, status, iters, solver_time, wall))
        return _Outcome(status=status, raw=raw, tf=tf, mode=mode, iterations=iters,
                        solver_time=solver_time, wall_time=wall, **solution)  # fmt: skip

    def _set_parameters(
        self, socp: _Socp, tf: float, x0: np.ndarray, q: np.ndarray, dmax: float | None
    ) -> float:
        """Write the SOCP's parameter values; returns the initial log-mass offset z~_0."""
        sc, P = self.scaling, socp.params
        # x0 may carry the initial mass as a 7th entry (a re-plan); z~_0 = ln m0 - ln m_wet.
        z_init = float(np.log(x0[6]) - sc.ln_m_wet) if x0.size == 7 else 0.0
        # The coefficients are only re-set when tf or the initial mass changes.
        if socp.tf != tf or socp.z_init != z_init:
            vals = dict(zip(PARAM_NAMES, (np.array(v) for v in self._disc(tf, z_init))))
            for name in PARAM_NAMES:
                P[name].value = vals[name].reshape(P[name].shape)
            socp.tf, socp.z_init = tf, z_init
        P["x0"].value = np.concatenate([x0[:3] / sc.L, x0[3:6] / sc.V, [z_init]])
        P["q"].value = q / sc.L
        if dmax is not None:
            P["dmax"].value = dmax / sc.L
        return z_init

    def _solution(self, socp: _Socp, tf: float, z_init: float) -> dict:
        """The solved SOCP's values, duals and envelope derivative (`_Outcome` fields)."""
        X, W = np.array(socp.X.value), np.array(socp.W.value)
        C = socp.constraints
        duals = {
            k: np.array(c.dual_value)
            for k, c in C.items()
            if c.dual_value is not None and not isinstance(c.dual_value, list)
        }
        names = ("dynamics", "thrust_lower", "thrust_upper", "mass_lower", "mass_upper")
        try:
            d = self._dLdtf(tf, z_init, X, W, *(C[k].dual_value for k in names))
            derivative: float | None = float(d)
        except (TypeError, RuntimeError):  # pragma: no cover - duals missing
            derivative = None
        value = float(socp.problem.value)
        return {"X": X, "W": W, "value": value, "duals": duals, "derivative": derivative}

    # -- tf search ------------------------------------------------------------------------
    def search_tf(
        self,
        x0: ArrayLike | None = None,
        q: ArrayLike | None = None,
        *,
        tol: float = 0.01,
        max_solves: int = 30,
        guess: float | None = None,
    ) -> TfSearch:
        """Minimise the elastic objective over tf in the problem's bracket.

        The derivative ``dJ~/dtf`` of every solve comes from its duals (envelope theorem,
        `_lagrangian_derivative`), so the search is a safeguarded secant iteration on
        ``dJ~/dtf = 0``: a bracket ``[a, b]`` with ``J' (a) < 0 < J' (b)`` is kept, each step is
        the secant root of the last two derivatives when it falls inside the bracket and the
        bisection otherwise. Once the step falls below ``tol / 2`` one more solve just beyond
        the estimate closes the bracket; the search stops when solves on both sides of the root
        lie within ``tol`` [s] of each other (``TfSearch.step`` is that width, so the reported
        tf is within ``tol`` of the minimiser of a unimodal objective). An infeasible elastic
        SOCP can only come from the mass bounds (too long a burn) or the path cones; it shrinks
        the bracket from above. ``guess`` [s] is the first tf tried (default 40 % into the
        bracket). From a solve outside the landing window (the target missed, the propellant
        spent) the derivative is the exact penalty's, so the next tf is a Newton step on
        ``penalty(tf) = 0`` (times 1.5, `guidance.convex.lcvx._tf_search`), which lands inside the
        window rather than across it (mars-min-fuel, N = 100: 7 solves, 9 with the fixed 10 %
        step before).

        Parameters
        ----------
        x0 : array_like, shape (6,) or (7,), optional
            ``[r (m), v (m/s)]`` (and m [kg]); default the problem's initial state.
        q : array_like, shape (3,), optional
            Target [m]; default the problem's.
        tol : float
            Width [s] of the final bracket.
        max_solves : int
            SOCPs solved at most.
        guess : float, optional
            First tf [s].

        Returns
        -------
        TfSearch
            Every SOCP of the search, the chosen tf (None if none was feasible) and its width.
        """
        x0v, qv = self._state_and_target(x0, q)
        if guess is not None and not np.isfinite(guess):
            raise ProblemDefinitionError("guess", "a finite time [s]", guess)
        return _tf_search.search_tf(self._solve_socp, x0v, qv, self.problem.bracket, self.scaling,
                                    tol=tol, max_solves=max_solves, guess=guess)  # fmt: skip

    # -- public solve ---------------------------------------------------------------------
    def _state_and_target(
        self, x0: ArrayLike | None, q: ArrayLike | None
    ) -> tuple[np.ndarray, np.ndarray]:
        pr = self.problem
        x = (
            np.concatenate([pr.initial_position, pr.initial_velocity])
            if x0 is None
            else np.asarray(x0, dtype=float).ravel()
        )
        if x.size not in (6, 7) or not np.all(np.isfinite(x)):
            raise ProblemDefinitionError(
                "initial_state", "six finite numbers [r (m), v (m/s)] (and m [kg])", x0
            )
        veh = pr.vehicle
        if x.size == 7 and not veh.dry_mass < x[6] <= veh.wet_mass:
            raise ProblemDefinitionError(
                "initial_mass", f"a mass in ({veh.dry_mass}, {veh.wet_mass}] kg", x[6]
            )
        target = pr.target if q is None else np.asarray(q, dtype=float).ravel()
        if target.size != 3 or not np.all(np.isfinite(target)):
            raise ProblemDefinitionError("target", "three finite numbers [m]", target)
        return x, target

    def solve(
        self,
        tf: float | None = None,
        *,
        initial_position: ArrayLike | None = None,
        initial_velocity: ArrayLike | None = None,
        target: ArrayLike | None = None,
        tf_guess: float | None = None,
        initial_mass: float | None = None,
    ) -> LcvxResult:
        """Solve the problem (P4, or P3 then P4 for ``objective="min-error"``).

        Parameters
        ----------
        tf : float, optional
            Final time [s]; default the problem's ``final_time``, else a tf search
            (`search_tf`) inside ``problem.bracket``.
        initial_position, initial_velocity : (3,) [m], [m/s], optional
            A new initial state (default: the problem's).
        target : (3,) [m], optional
            A new landing target (default: the problem's).
        tf_guess : float, optional
            First tf [s] of the search (default 40 % into the bracket); in a re-planning loop
            the previous optimum (minus the elapsed time) makes the search short.
        initial_mass : float, optional
            Initial mass m0 [kg] in (m_dry, m_wet] (default m_wet): a re-plan from the current
            mass. The mass bounds and the thrust-bound expansion are rebased on m0 and
            ``fuel`` is ``m0 - m(tf)``.

        Returns
        -------
        LcvxResult
            Never raises on infeasibility: an infeasible tf gives ``Status.INFEASIBLE`` and no
            trajectory.
        """
        t_start = time.perf_counter()
        self._trace = []
        x0 = self._initial_state(initial_position, initial_velocity, initial_mass)
        x0, q = self._state_and_target(x0, target)
        tf = self.problem.final_time if tf is None else tf
        if tf is not None:
            tf = float(tf)
            if not (np.isfinite(tf) and tf > 0):
                raise ProblemDefinitionError("tf", "a final time > 0 [s]", tf)
            return self._at(tf, None, x0, q, t_start)
        if tf_guess is not None and not np.isfinite(tf_guess):
            raise ProblemDefinitionError("tf_guess", "a finite time [s]", tf_guess)
        empty = _build.empty_bracket(self, t_start)
        if empty is not None:
            return empty
        search = self.search_tf(x0, q, guess=tf_guess)
        if search.tf is None:
            return _build.failed_search(self, search, self._trace, t_start)
        return self._at(search.tf, search, x0, q, t_start)

    def _initial_state(
        self, r0: ArrayLike | None, v0: ArrayLike | None, m0: float | None
    ) -> np.ndarray:
        pr = self.problem
        r = pr.initial_position if r0 is None else r0
        v = pr.initial_velocity if v0 is None else v0
        try:
            x0 = np.concatenate([np.asarray(r, float).ravel(), np.asarray(v, float).ravel()])
            return x0 if m0 is None else np.append(x0, float(m0))
        except (TypeError, ValueError):
            raise ProblemDefinitionError(
                "initial_position", "three finite numbers [m]", r
            ) from None

    def _at(
        self, tf: float, search: TfSearch | None, x0: np.ndarray, q: np.ndarray, t_start: float
    ) -> LcvxResult:
        """P4 at ``tf`` (min-fuel) or P3 then P4 within its error (min-error)."""
        if self.problem.objective == "min-fuel":
            return self._min_fuel(tf, search, x0, q, t_start)
        return self._min_error(tf, search, x0, q, t_start)

    def _min_fuel(
        self, tf: float, search: TfSearch | None, x0: np.ndarray, q: np.ndarray, t_start: float
    ) -> LcvxResult:
        o = self._solve_socp("fuel", tf, x0, q)
        solves = (search.solves if search else 0) + 1
        res = _build.build(self, o, x0, q, "P4", search, solves, t_start, self._trace)
        if search is None or res.success:
            return res
        best = min(
            (e for e in search.evaluations if e.miss is not None),
            key=lambda e: e.miss or 0.0,
            default=None,
        )
        if best is None or best.miss is None or best.miss <= 1e-6 * self.scaling.L:
            return res
        return replace(
            res,
            detail=res.detail + f"; the target looks out of reach (the closest elastic solve "
            f"missed it by {best.miss:.4g} m); objective 'min-error' lands as close as possible",
        )

    def _min_error(
        self, tf: float, search: TfSearch | None, x0: np.ndarray, q: np.ndarray, t_start: float
    ) -> LcvxResult:
        o3 = self._solve_socp("error", tf, x0, q)
        n_p3 = 1
        if search is not None and o3.status.success and o3.value is not None and o3.value > 1e-6:
            # Out of reach: the elastic optimum trades miss for fuel, so refine tf on the P3
            # landing error itself (its tf-derivative comes from the same envelope theorem).
            o3, extra = _tf_search.refine_p3(
                self._solve_socp, o3, x0, q, self.problem.bracket, self.scaling.L
            )
            n_p3 = len(extra) + 1
            search = TfSearch(search.bracket, search.evaluations + extra, o3.tf, search.step)
            tf = o3.tf
        n_search = (search.solves if search else 0) - n_p3 + 1
        p3 = _build.build(self, o3, x0, q, "P3", search, n_search + n_p3, t_start,
                          list(self._trace))  # fmt: skip
        if not o3.status.success or o3.value is None:
            return p3
        d_star = float(o3.value) * self.scaling.L
        # At the P3 optimum the P4 feasible set has (nearly) empty interior (typically the
        # propellant is exhausted exactly), which an interior-point method solves only
        # inaccurately; P4 is therefore given the bound d* (1 + P4_ERROR_MARGIN).
        o4 = self._solve_socp("within", tf, x0, q, dmax=d_star * (1 + P4_ERROR_MARGIN) + 1e-9)
        return _build.build(self, o4, x0, q, "P4-within", search, n_search + n_p3 + 1,
                            t_start, self._trace, p3=p3)  # fmt: skip


def solve_lcvx(
    problem: PoweredDescentProblem,
    *,
    tf: float | None = None,
    hold: str = "foh",
    options: ClarabelOptions | None = None,
) -> LcvxResult:
    """Solve a `PoweredDescentProblem` by lossless convexification (the common case).

    ``min-fuel``: P4 at ``tf`` (or at the tf found by the search in the problem's bracket).
    ``min-error``: P3 (minimum landing error) then P4 within that error. See
    `ConvexLandingGuidance` for repeated solves.

    Parameters
    ----------
    problem : PoweredDescentProblem
        SI units, e1 up; ``problem.intervals`` sets the mesh (N intervals, N+1 nodes).
    tf : float, optional
        Final time [s]; default ``problem.final_time``, else searched in ``problem.bracket``.
    hold : {"foh", "zoh"}
        Control parametrisation between nodes.
    options : ClarabelOptions, optional

    Returns
    -------
    LcvxResult
        ``trajectory.x`` (7, N+1) ``[r (m), v (m/s), m (kg)]``, ``trajectory.u`` (3, N+1) thrust
        [N]; ``fuel`` [kg], ``landing_error`` [m], ``lossless_gap``, ``tf_search``, ``duals``.
        Infeasibility is a status (``Status.INFEASIBLE``), not an exception.

    Raises
    ------
    ProblemDefinitionError
        Bad input (hold, options, a non-positive tf), before any solve.

    References
    ----------
    A&P 2007 (problem 4); Blackmore et al. 2010 (problems 3, 4). Data as used in public
    re-implementations.

    Examples
    --------
    A&P 2007's Mars landing (`ocp.seed.mars_min_fuel`) on a coarse 20-interval mesh, tf
    searched in the paper's bracket (the fuel is printed to the tf search's resolution):

    >>> from guidance.convex import solve_lcvx
    >>> from ocp.seed.mars import mars_min_fuel
    >>> result = solve_lcvx(mars_min_fuel(intervals=20))
    >>> print(result.status.name, f"{result.fuel:.1f} kg", f"tf = {result.final_time:.1f} s")
    SOLVED 398.4 kg tf = 77.8 s
    >>> result.trajectory.x.shape, result.trajectory.u.shape  # [r, v, m] and thrust [N]
    ((7, 21), (3, 21))
    """
    return ConvexLandingGuidance(problem, hold=hold, options=options).solve(tf)
