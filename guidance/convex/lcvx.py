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

import casadi as ca
import cvxpy as cp
import numpy as np

from guidance.convex._clarabel import SOLVER
from guidance.convex._discretize import (
    PARAM_NAMES,
    Scaling,
    choose_scaling,
    discretization_function,
)
from guidance.convex._socp import HOLDS, MODES, ClarabelOptions, _Outcome, _Socp
from guidance.convex._status import SOLVER_ERROR, status_from_cvxpy
from guidance.convex.results import LcvxResult, TfEvaluation, TfSearch, constraint_violation
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IZ3, PointMassLander
from ocp.result import SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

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
        # every SOCP solved by the current `solve` call, in order (LcvxResult.stats.extra)
        self._trace: list[dict] = []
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
        """Build (canonicalise) the SOCPs of the given modes now rather than on first use."""
        for mode in modes or ("fuel",):
            if mode not in MODES:
                raise ProblemDefinitionError("modes", f"any of {MODES}", mode)
            self._socp(mode)
        return self

    # -- one SOCP -------------------------------------------------------------------------
    def _solve_socp(self, mode, tf, x0, q, dmax=None) -> _Outcome:
        t_wall = time.perf_counter()
        sc = self.scaling
        if not 0 < tf <= self._tf_max:
            raise ProblemDefinitionError("tf", f"a final time in (0, {self._tf_max:.6g}] s", tf)
        socp = self._socp(mode)
        P = socp.params
        # x0 may carry the initial mass as a 7th entry (a re-plan); z~_0 = ln m0 - ln m_wet.
        z_init = float(np.log(x0[6]) - sc.ln_m_wet) if x0.size == 7 else 0.0
        # The coefficients are only re-set when tf or the initial mass changes.
        if socp.tf != tf or getattr(socp, "z_init", 0.0) != z_init:
            vals = dict(zip(PARAM_NAMES, (np.array(v) for v in self._disc(tf, z_init))))
            for name in PARAM_NAMES:
                P[name].value = vals[name].reshape(P[name].shape)
            socp.tf, socp.z_init = tf, z_init
        P["x0"].value = np.concatenate([x0[:3] / sc.L, x0[3:6] / sc.V, [z_init]])
        P["q"].value = q / sc.L
        if dmax is not None:
            P["dmax"].value = dmax / sc.L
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
        out = _Outcome(status=status, raw=raw, tf=tf, mode=mode, iterations=iters)
        out.solver_time = float(getattr(st, "solve_time", 0.0) or 0.0) if st else 0.0
        if status.success and socp.X.value is not None:
            out.X, out.W = np.array(socp.X.value), np.array(socp.W.value)
            out.value = float(socp.problem.value)
            out.duals = {
                k: np.array(c.dual_value)
                for k, c in socp.constraints.items()
                if c.dual_value is not None and not isinstance(c.dual_value, list)
            }
            C = socp.constraints
            try:
                d = self._dLdtf(
                    tf,
                    z_init,
                    out.X,
                    out.W,
                    C["dynamics"].dual_value,
                    C["thrust_lower"].dual_value,
                    C["thrust_upper"].dual_value,
                    C["mass_lower"].dual_value,
                    C["mass_upper"].dual_value,
                )
                out.derivative = float(d)
            except (TypeError, RuntimeError):  # pragma: no cover - duals missing
                out.derivative = None
        out.wall_time = time.perf_counter() - t_wall
        self._trace.append(
            {"mode": mode, "tf": tf, "status": status.name, "iterations": iters,
             "solver_time": out.solver_time, "wall_time": out.wall_time}
        )  # fmt: skip
        return out

    # -- tf search ------------------------------------------------------------------------
    def search_tf(
        self,
        x0=None,
        q=None,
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
        ``penalty(tf) = 0`` (times `_EDGE_OVERSHOOT`), which lands inside the window rather
        than across it (mars-min-fuel, N = 100: 7 solves, 9 with the fixed 10 % step before).
        """
        x0, q = self._state_and_target(x0, q)
        lo, hi = self.problem.bracket
        if guess is not None and not np.isfinite(guess):
            raise ProblemDefinitionError("guess", "a finite time [s]", guess)
        evals: list[TfEvaluation] = []
        penalty: list[float | None] = []
        a, b = lo, hi
        pts: list[tuple[float, float]] = []  # (tf, derivative) of feasible solves

        def evaluate(t: float) -> _Outcome:
            o = self._solve_socp("elastic", t, x0, q)
            miss = None
            if o.X is not None:
                rN, vN = o.X[0:3, -1] * self.scaling.L, o.X[3:6, -1] * self.scaling.V
                miss = float(np.linalg.norm(rN - q) + np.linalg.norm(vN))
            evals.append(TfEvaluation(t, o.value, o.derivative, miss, o.status, o.solver_time))
            # the penalty part of the elastic objective J~ = -z~_N + penalty
            penalty.append(None if o.X is None else float(o.value + o.X[IZ3.z, -1]))
            return o

        # A step inside the landing window (no terminal miss) has a smooth derivative; one
        # outside it mostly carries the penalty's, good for its sign only.
        inside: list[tuple[float, float]] = []
        da = db = None
        last_side = None
        t_next = lo + 0.4 * (hi - lo) if guess is None else float(np.clip(guess, lo, hi))
        step = None
        while len(evals) < max_solves:
            o = evaluate(t_next)
            miss = evals[-1].miss
            if o.derivative is None:
                b, db = t_next, None
            else:
                pts.append((t_next, o.derivative))
                if miss is not None and miss <= 1e-6 * self.scaling.L:
                    inside.append((t_next, o.derivative))
                side = "a" if o.derivative < 0 else "b"
                if side == "a":
                    a, da = t_next, o.derivative
                    if last_side == "a" and db is not None:
                        db *= 0.5  # Illinois: the retained end's weight halves
                else:
                    b, db = t_next, o.derivative
                    if last_side == "b" and da is not None:
                        da *= 0.5
                last_side = side
            # Keeps a step off a bracket end; bounded by tol so a wide, one-sided bracket does
            # not turn a good secant step next to its known end into a bisection.
            margin = min(1e-3 * (b - a), 0.25 * tol)
            cand = None
            if len(inside) >= 2:
                (t1, d1), (t2, d2) = inside[-2], inside[-1]
                if d2 != d1:
                    cand = t2 - d2 * (t2 - t1) / (d2 - d1)
            elif len(inside) == 1:
                t1, d1 = inside[0]
                cand = t1 - np.sign(d1) * min(1.0, 0.05 * (hi - lo))
            elif da is not None and db is not None:
                cand = a - da * (b - a) / (db - da)
            elif pts:
                t1, d1 = pts[-1]
                cand = t1 - np.sign(d1) * 0.1 * (hi - lo)
                if penalty[-1] is not None and penalty[-1] > 0 and d1 != 0:
                    # Outside the window the propellant is spent (-z~_N at its bound), so the
                    # derivative is the penalty's: a Newton step towards penalty = 0, pushed
                    # past it because the penalty is convex there and Newton falls short.
                    cand = t1 - _EDGE_OVERSHOOT * penalty[-1] / d1
            inside_ab = cand is not None and a <= cand <= b
            if da is not None and db is not None and b - a <= tol:
                # Solves on both sides of the root within tol: any point between is within tol.
                t_next, step = (float(cand) if inside_ab else 0.5 * (a + b)), b - a
                break
            if b - a <= tol:  # the root sits against an infeasible end of the bracket
                t_next, step = a, b - a
                break
            if inside_ab and abs(cand - t_next) < 0.5 * tol:
                # Converging: close the bracket with a solve just beyond the estimate.
                d_last = pts[-1][1] if pts else -1.0
                sgn = np.sign(cand - t_next) or -np.sign(d_last) or 1.0
                cand = float(np.clip(cand + sgn * 0.5 * tol, a, b))
            elif cand is None or not (a + margin < cand < b - margin):
                cand = 0.5 * (a + b)
            step = abs(cand - t_next)
            t_next = float(cand)
        tf = t_next if pts else None
        return TfSearch((lo, hi), tuple(evals), tf, step)

    def _refine_p3(self, o3: _Outcome, x0, q, tol: float = 0.01, max_solves: int = 20):
        """Secant iteration on d(error)/dtf = 0 from a feasible P3 solve ``o3``.

        Infeasible P3 solves (no stop possible, or too long a burn) shrink the bracket on their
        side of the best point. Returns the best P3 outcome and the extra evaluations.
        """
        lo, hi = self.problem.bracket
        a, b = lo, hi
        best = o3
        pts = [(o3.tf, o3.derivative)]
        evals: list[TfEvaluation] = []
        t_next = None
        for _ in range(max_solves):
            (t1, d1) = pts[-1]
            if d1 is None:
                break
            if d1 < 0:
                a = max(a, t1)
            else:
                b = min(b, t1)
            if len(pts) >= 2 and pts[-2][1] is not None and pts[-2][1] != d1:
                t0, d0 = pts[-2]
                cand = t1 - d1 * (t1 - t0) / (d1 - d0)
            else:
                cand = t1 - np.sign(d1) * min(1.0, 0.05 * (hi - lo))
            if a <= cand <= b and abs(cand - t1) < tol:
                break
            margin = 1e-3 * (b - a)
            if not (a + margin < cand < b - margin):
                cand = 0.5 * (a + b) if t_next is None else 0.5 * (best.tf + (a if d1 < 0 else b))
            if abs(cand - best.tf) < tol or b - a < tol:
                break
            t_next = float(cand)
            o = self._solve_socp("error", t_next, x0, q)
            miss = None if o.value is None else o.value * self.scaling.L
            evals.append(
                TfEvaluation(t_next, o.value, o.derivative, miss, o.status, o.solver_time, "P3")
            )
            if not o.status.success or o.derivative is None:
                if t_next > best.tf:
                    b = t_next
                else:
                    a = t_next
                pts.append((best.tf, best.derivative))
                continue
            if o.value < best.value:
                best = o
            pts.append((t_next, o.derivative))
        return best, tuple(evals)

    # -- public solve ---------------------------------------------------------------------
    def _state_and_target(self, x0, q):
        pr = self.problem
        if x0 is None:
            x0 = np.concatenate([pr.initial_position, pr.initial_velocity])
        x0 = np.asarray(x0, dtype=float).ravel()
        if x0.size not in (6, 7) or not np.all(np.isfinite(x0)):
            raise ProblemDefinitionError(
                "initial_state", "six finite numbers [r (m), v (m/s)] (and m [kg])", x0
            )
        veh = pr.vehicle
        if x0.size == 7 and not veh.dry_mass < x0[6] <= veh.wet_mass:
            raise ProblemDefinitionError(
                "initial_mass", f"a mass in ({veh.dry_mass}, {veh.wet_mass}] kg", x0[6]
            )
        q = pr.target if q is None else np.asarray(q, dtype=float).ravel()
        if q.size != 3 or not np.all(np.isfinite(q)):
            raise ProblemDefinitionError("target", "three finite numbers [m]", q)
        return x0, q

    def solve(
        self,
        tf: float | None = None,
        *,
        initial_position=None,
        initial_velocity=None,
        target=None,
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
        pr = self.problem
        r0 = pr.initial_position if initial_position is None else initial_position
        v0 = pr.initial_velocity if initial_velocity is None else initial_velocity
        try:
            x0 = np.concatenate([np.asarray(r0, float).ravel(), np.asarray(v0, float).ravel()])
            if initial_mass is not None:
                x0 = np.append(x0, float(initial_mass))
        except (TypeError, ValueError):
            raise ProblemDefinitionError(
                "initial_position", "three finite numbers [m]", r0
            ) from None
        x0, q = self._state_and_target(x0, target)
        if tf is None:
            tf = pr.final_time
        search = None
        if tf is None:
            if tf_guess is not None and not np.isfinite(tf_guess):
                raise ProblemDefinitionError("tf_guess", "a finite time [s]", tf_guess)
            empty = self._empty_bracket(t_start)
            if empty is not None:
                return empty
            search = self.search_tf(x0, q, guess=tf_guess)
            if search.tf is None:
                return self._failed_result(search, t_start)
            tf = search.tf
        else:
            tf = float(tf)
            if not (np.isfinite(tf) and tf > 0):
                raise ProblemDefinitionError("tf", "a final time > 0 [s]", tf)
        n_search = search.solves if search else 0
        if pr.objective == "min-fuel":
            o = self._solve_socp("fuel", tf, x0, q)
            res = self._result(o, x0, q, "P4", search, n_search + 1, t_start)
            if search is not None and not res.success:
                best = min(
                    (e for e in search.evaluations if e.miss is not None),
                    key=lambda e: e.miss,
                    default=None,
                )
                if best is not None and best.miss > 1e-6 * self.scaling.L:
                    res = _replace(
                        res,
                        detail=res.detail
                        + f"; the target looks out of reach (the closest elastic solve "
                        f"missed it by {best.miss:.4g} m); objective 'min-error' "
                        "lands as close as possible",
                    )
            return res
        o3 = self._solve_socp("error", tf, x0, q)
        n_p3 = 1
        if search is not None and o3.status.success and o3.value > 1e-6:
            # Out of reach: the elastic optimum trades miss for fuel, so refine tf on the P3
            # landing error itself (its tf-derivative comes from the same envelope theorem).
            o3, extra = self._refine_p3(o3, x0, q)
            n_p3 = len(extra) + 1
            search = TfSearch(search.bracket, search.evaluations + extra, o3.tf, search.step)
            tf = o3.tf
        n_search = (search.solves if search else 0) - n_p3 + 1
        p3 = self._result(o3, x0, q, "P3", search, n_search + n_p3, t_start)
        if not o3.status.success:
            return p3
        d_star = float(o3.value) * self.scaling.L
        # At the P3 optimum the P4 feasible set has (nearly) empty interior (typically the
        # propellant is exhausted exactly), which an interior-point method solves only
        # inaccurately; P4 is therefore given the bound d* (1 + P4_ERROR_MARGIN).
        o4 = self._solve_socp("within", tf, x0, q, dmax=d_star * (1 + P4_ERROR_MARGIN) + 1e-9)
        return self._result(o4, x0, q, "P4-within", search, n_search + n_p3 + 1, t_start, p3=p3)

    # -- results --------------------------------------------------------------------------
    def _empty_bracket(self, t_start: float) -> LcvxResult | None:
        """INFEASIBLE without a solve when A&P's tf bracket is empty (too little propellant).

        ``t_min = m_dry ||v0|| / rho2`` is the shortest burn that can cancel v0 and
        ``t_max = m_fuel / (alpha rho1)`` the longest the propellant allows at minimum thrust;
        ``t_min > t_max`` means no landing exists (A&P 2007, Sec. IV).
        """
        pr = self.problem
        if pr.tf_bracket is not None:
            return None
        t_min, t_max = pr.paper_bracket
        if t_min < t_max:
            return None
        veh = pr.vehicle
        detail = (
            f"not enough propellant to land: stopping from |v0| = "
            f"{np.linalg.norm(pr.initial_velocity):.4g} m/s needs a burn of at least "
            f"t_min = m_dry |v0| / rho2 = {t_min:.4g} s, but the propellant "
            f"(wet_mass - dry_mass = {veh.fuel_mass:.4g} kg) lasts at most "
            f"t_max = m_fuel / (alpha rho1) = {t_max:.4g} s"
        )
        return LcvxResult(
            problem_name=pr.name,
            method="lcvx",
            status=Status.INFEASIBLE,
            trajectory=None,
            cost=None,
            stats=SolverStats(
                backend="clarabel", raw_status=None, wall_time=time.perf_counter() - t_start
            ),
            detail=detail,
            tf_search=None,
            solves=0,
            hold=self.hold,
        )

    def _failed_result(self, search: TfSearch, t_start: float) -> LcvxResult:
        last = search.evaluations[-1].status if search.evaluations else Status.INFEASIBLE
        status = last if not last.success else Status.INFEASIBLE
        return LcvxResult(
            problem_name=self.problem.name,
            method="lcvx",
            status=status,
            trajectory=None,
            cost=None,
            stats=SolverStats(
                backend="clarabel",
                raw_status=None,
                wall_time=time.perf_counter() - t_start,
                solver_time=sum(s["solver_time"] for s in self._trace),
                extra={"socps": list(self._trace), "socp_solves": len(self._trace)},
            ),
            detail=f"no feasible tf found in the bracket {search.bracket} s",
            tf_search=search,
            solves=search.solves,
            hold=self.hold,
        )

    def _result(self, o: _Outcome, x0, q, stage, search, solves, t_start, p3=None) -> LcvxResult:
        sc = self.scaling
        pr = self.problem
        N = pr.intervals
        # Every SOCP of this solve (tf search, P3, P4), not only the last one: solver_time and
        # iterations are their totals, extra["socps"] lists each (mode, tf, status,
        # iterations, Clarabel's solve_time, wall time of the re-solve call).
        trace = list(self._trace)
        total = sum(s["solver_time"] for s in trace) if trace else o.solver_time
        stats = SolverStats(
            backend="clarabel",
            raw_status=o.raw,
            iterations=sum(s["iterations"] or 0 for s in trace) if trace else o.iterations,
            wall_time=time.perf_counter() - t_start,
            solver_time=total,
            build_time=self.build_time + sum(s.build_time for s in self._socps.values()),
            extra={
                "socp_solves": solves,
                "socps": trace,
                "last_solver_time": o.solver_time,
                "last_wall_time": o.wall_time,
                "solver_time_total": total,
                "total_time": time.perf_counter() - t_start,
                "scaling": {"L": sc.L, "V": sc.V, "T": sc.T, "A": sc.A},
            },
        )
        common = dict(
            problem_name=pr.name,
            method="lcvx",
            stats=stats,
            stage=stage,
            p3=p3,
            tf_search=search,
            solves=solves,
            hold=self.hold,
            final_time=o.tf,
            dual_scaling={"L": sc.L, "V": sc.V, "T": sc.T, "A": sc.A, "ln_m_wet": sc.ln_m_wet},
        )
        if not o.status.success or o.X is None:
            detail = {
                "P3": f"no landing with zero final velocity exists at tf = {o.tf:.6g} s",
            }.get(stage, f"no landing satisfies every constraint at tf = {o.tf:.6g} s")
            if o.status is not Status.INFEASIBLE:
                detail = f"CVXPY/Clarabel status {o.raw!r} at tf = {o.tf:.6g} s"
            return LcvxResult(status=o.status, trajectory=None, cost=None, detail=detail, **common)
        X, W = o.X, o.W
        t = np.linspace(0.0, o.tf, N + 1)
        r, v = X[0:3] * sc.L, X[3:6] * sc.V
        m = np.exp(X[IZ3.z] + sc.ln_m_wet)
        acc, sig = W[0:3] * sc.A, W[3] * sc.A
        n_w = self.n_w
        thrust = acc * m[:n_w]
        if self.hold == "zoh":
            thrust = np.hstack([thrust, thrust[:, -1:]])
        traj = Trajectory(
            t=t,
            x=np.vstack([r, v, m]),
            u=thrust,
            state_names=PointMassLander.state_names,
            control_names=PointMassLander.control_names,
            state_units=PointMassLander.state_units,
            control_units=PointMassLander.control_units,
            meta={"hold": self.hold, "stage": stage},
        )
        gap = float(np.max((sig - np.linalg.norm(acc, axis=0)) / sig))
        fuel = float(m[0] - m[-1])
        err = float(np.linalg.norm(r[:, -1] - q))
        dfuel = None
        if o.derivative is not None and o.mode in ("fuel", "within"):
            # J~ = -z~_N so fuel = m_wet (1 - exp(-J~)); d fuel / d tf = m_N dJ~/dtf.
            dfuel = float(m[-1] * o.derivative)
        viol = constraint_violation(pr, traj, x0=x0, target=q, stage=stage, hold=self.hold)
        status, detail = o.status, ""
        worst = max(viol.values())
        if worst > _VIOLATION_TOL or (stage != "P3" and gap > _GAP_TOL):
            status = Status.CONSTRAINT_VIOLATED
            detail = (
                f"largest relative constraint violation {worst:.3g}, lossless gap {gap:.3g}; "
                "the trajectory is withheld"
            )
            traj = None
        cost = float(o.value) * (sc.L if stage == "P3" else 1.0)
        if stage != "P3":
            cost = fuel
        return LcvxResult(
            status=status,
            trajectory=traj,
            cost=cost,
            detail=detail,
            fuel=fuel,
            landing_error=err,
            lossless_gap=gap,
            dfuel_dtf=dfuel,
            duals=o.duals,
            acceleration=acc,
            sigma=sig,
            constraint_violation=viol,
            # a held control and a costate from the discrete duals: first order in the step
            accuracy=Accuracy(
                method="lcvx",
                state_order=1,
                costate_order=1,
                control_order=1,
                step=float(o.tf) / N,
                solver_tolerance=max(self.options.tol_gap_rel, self.options.tol_feas),
            ),
            **common,
        )


#: Factor on the tf search's Newton step from outside the landing window to its edge (the
#: penalty is convex in tf there, so the plain step stops short of the edge; on mars-min-fuel
#: it lands 0.5-0.8 s outside from either side, and 1.5 puts the next solve inside).
_EDGE_OVERSHOOT = 1.5
#: Relative violation above which a trajectory is withheld (Clarabel solves the scaled problem
#: to ~1e-9; the conservative thrust bounds add no violation).
_VIOLATION_TOL = 1e-6
#: Lossless gap above which the relaxation is not tight and the trajectory is withheld.
_GAP_TOL = 1e-5


def _replace(res: LcvxResult, **kw) -> LcvxResult:
    from dataclasses import replace

    return replace(res, **kw)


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
    """
    return ConvexLandingGuidance(problem, hold=hold, options=options).solve(tf)
