"""The free final time of successive convexification: scan, secant search, time dilation.

This module owns how `SuccessiveConvexification` finds a free tf (the strategy of
`SCvxOptions.free_time`; its measurements are in `guidance.convex.scp.solver`'s docstring):

- `_FreeTime._free_time` chooses the strategy: the optional scan of ``tf_scan`` log-spaced
  final times (`_FreeTime._scan_final_time`), the safeguarded secant search for
  ``dJ*/dtf = 0`` over fixed-tf solves (`_FreeTime._search_final_time`, the envelope
  derivative `_FreeTime._dcost_dtf` from the held-sigma bounds' duals), and time dilation,
  sigma released as a decision variable within the tf bounds (`_FreeTime._zeta_bounds`);
- `_Run` is the mutable state of one solve (the reference and its evaluation, the history,
  the duals, the fixed-tf solves of the search) and `_Best` the best converged fixed-tf solve
  the search restores; `_Scaling` holds the solve's internal units.

`_FreeTime` is a mixin of `SuccessiveConvexification` rather than a set of functions: the
strategies drive the solver's own inner loop (``_iterate``: one SCP iteration sequence at a
fixed or released tf) and read its options, problem and subproblem. Nothing here is public.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from guidance.convex.scp._discretize import Evaluation
from guidance.convex.scp.result import FixedTfSolve, ScpIteration
from ocp.status import Status

if TYPE_CHECKING:
    from guidance.convex.scp._subproblem import Subproblem
    from guidance.convex.scp.result import PTROptions, SCvxOptions
    from ocp.problem import OptimalControlProblem

__all__: list[str] = []

# Failed fixed-tf solves the tf search steps around before it gives up (and reports the failure).
_TF_RETRIES = 3


@dataclass(frozen=True, eq=False)
class _Scaling:
    """Internal units: x = Dx * x~, u = Du * u~, sigma = s_sigma sigma~, J = s_J J~, ..."""

    x: np.ndarray
    u: np.ndarray
    sigma: float
    cost: float
    g: np.ndarray
    h: np.ndarray


@dataclass
class _Run:
    """The state of one solve (mutable, updated by every accepted step): the reference, its
    evaluation, the history, the last duals, the outcome so far."""

    X: np.ndarray
    U: np.ndarray
    sigma: float
    x0: np.ndarray
    sc: _Scaling
    ev: Evaluation | None = None
    worst: float = np.inf
    history: list[ScpIteration] = field(default_factory=list)
    duals: dict = field(default_factory=dict)
    multipliers: dict = field(default_factory=dict)
    dcost_dtf: float | None = None
    status: Status = Status.MAX_ITERATIONS
    detail: str = ""
    tf_search: list[FixedTfSolve] = field(default_factory=list)

    @property
    def cost(self) -> float:
        """The reference's discrete cost (NaN before its first evaluation)."""
        return self.ev.cost if self.ev is not None else float("nan")

    def record(self, outcome: str | None = None, tf: float | None = None) -> None:
        """Append the current fixed-tf solve (at ``tf``, default sigma) to ``tf_search``;
        ``outcome`` defaults to the status's name."""
        name = self.status.name if outcome is None else outcome
        at = float(self.sigma if tf is None else tf)
        self.tf_search.append(FixedTfSolve(at, self.dcost_dtf, self.cost, name))


@dataclass(frozen=True, eq=False)
class _Best:
    """The best converged fixed-tf solve of a search, to restore into the run."""

    X: np.ndarray
    U: np.ndarray
    sigma: float
    ev: Evaluation | None
    worst: float
    duals: dict
    dcost_dtf: float | None

    @classmethod
    def of(cls, run: _Run) -> _Best:
        return cls(run.X, run.U, run.sigma, run.ev, run.worst, run.duals, run.dcost_dtf)

    @property
    def cost(self) -> float:
        return self.ev.cost if self.ev is not None else float("nan")

    def restore(self, run: _Run) -> None:
        run.X, run.U, run.sigma, run.ev = self.X, self.U, self.sigma, self.ev
        run.worst, run.duals, run.dcost_dtf = self.worst, self.duals, self.dcost_dtf


class _FreeTime:
    """The free-final-time strategies of `SuccessiveConvexification` (a mixin: the class
    provides ``options``, ``problem``, ``algorithm``, ``sub`` and ``_iterate``)."""

    options: SCvxOptions | PTROptions
    problem: OptimalControlProblem
    algorithm: str
    sub: Subproblem

    def _iterate(self, run: _Run, tf: float | None = None, release: bool = False) -> None:
        raise NotImplementedError  # SuccessiveConvexification._iterate

    def _tf_bounds(self) -> tuple[float, float]:
        bounds = self.problem.final_time.bounds
        if bounds is None:  # pragma: no cover - FreeTime.__post_init__ rejects it
            raise ValueError("a free final time without bounds")
        return float(bounds[0]), float(bounds[1])

    def _zeta_bounds(self, sigma: float, sc: _Scaling, trust: float) -> tuple[float, float]:
        """Scaled bounds of a released sigma's step: the tf bounds and, for SCvx, the trust
        radius (the bilinear ``sigma f(x, u)`` is trusted as far as the states are)."""
        lo, hi = self._tf_bounds()
        zlo, zhi = (lo - sigma) / sc.sigma, (hi - sigma) / sc.sigma
        if self.algorithm == "scvx":
            zlo, zhi = max(zlo, -trust), min(zhi, trust)
        return float(min(zlo, 0.0)), float(max(zhi, 0.0))

    def _dcost_dtf(self, sc: _Scaling) -> float:
        """dJ*/dtf of the fixed-tf discrete problem at the last accepted solve [cost/s].

        sigma is held by ``zeta_lo <= zeta <= zeta_hi`` with both bounds at 0; by the
        envelope theorem the optimal value moves with the common bound c as
        ``dV/dc = y_lo - y_hi`` (CVXPY duals, both >= 0), in scaled units; exact for the
        discrete problem once the step and the virtual control vanish.
        """
        C = self.sub.constraints
        y = float(C["final_time_lower"].dual_value) - float(C["final_time_upper"].dual_value)
        return y * sc.cost / sc.sigma

    def _free_time(
        self, X: np.ndarray, U: np.ndarray, sigma: float, x0: np.ndarray, sc: _Scaling
    ) -> _Run:
        """A free tf by the strategy of `SCvxOptions.free_time`: the scan (if asked) and the
        secant search over fixed-tf solves, then, for ``"auto"`` where those did not end
        converged and feasible, time dilation from their best iterate; or dilation alone."""
        opt = self.options
        if opt.tf_scan:
            run = self._scan_final_time(X, U, sigma, x0, sc)
        elif opt.free_time == "dilation":
            run = _Run(X=X, U=U, sigma=sigma, x0=x0, sc=sc)
        else:
            run = _Run(X=X, U=U, sigma=sigma, x0=x0, sc=sc)
            self._iterate(run)
        if opt.free_time != "dilation" and run.status is Status.SOLVED:
            self._search_final_time(run)
        if opt.free_time == "search" or (run.status is Status.SOLVED and not opt.breakpoints):
            return run
        # With breakpoints (normalized times), a switch on a breakpoint makes J*(tf) kinked
        # at the optimum: off it the switch leaves the node and ramps in a neighbouring
        # interval. The search then ends on the kink, its cost right but its held-sigma duals
        # one side's (measured on M1 minimum fuel, switch on a node: dJ/dtf = -4.6 where the
        # free-tf condition is H = 0). "auto" finishes with sigma released there: its dual is
        # the discrete H(tf) = 0 condition (1 iteration from the search's end, measured). Else,
        # the held-tf solves did not converge to a feasible point (a minimum-time problem
        # below its optimal tf, or "dilation" asked): release sigma from the best iterate
        if opt.free_time == "auto":
            run.record(f"{run.status.name}: released")
        searched = len(run.history)
        self._iterate(run, release=True)
        if run.status is Status.SOLVED:
            run.dcost_dtf = self._dcost_dtf(sc) if run.duals else None
            run.detail = (f"converged in {len(run.history)} iterations, tf by time dilation "
                          f"({len(run.history) - searched} iterations with tf free)")  # fmt: skip
        return run

    def _scan_final_time(
        self, X: np.ndarray, U: np.ndarray, sigma: float, x0: np.ndarray, sc: _Scaling
    ) -> _Run:
        """Fixed-tf solves from the guess at its tf and ``tf_scan`` log-spaced final times
        (`SCvxOptions.tf_scan`); returns the cheapest converged one (else the guess's own),
        carrying every scan iteration in its history and each solve in ``tf_search``."""
        lo, hi = self._tf_bounds()
        grid = np.geomspace(lo, hi, self.options.tf_scan) if self.options.tf_scan > 1 else [lo]
        history: list[ScpIteration] = []
        scans: list[FixedTfSolve] = []
        best = None
        for tf in [sigma, *grid]:
            r = _Run(X=X.copy(), U=U.copy(), sigma=float(tf), x0=x0, sc=sc, history=history)
            self._iterate(r)
            scans.append(FixedTfSolve(float(tf), r.dcost_dtf, r.cost, r.status.name))
            ok = r.status is Status.SOLVED
            if best is None or (ok and (best.status is not Status.SOLVED
                                        or r.cost < best.cost)):  # fmt: skip
                best = r
            if len(history) >= self.options.max_iterations:
                break
        assert best is not None  # the loop runs at least once (the guess's own tf)
        best.tf_search = scans
        return best

    def _search_final_time(self, run: _Run) -> None:
        """Free tf: a safeguarded secant search for dJ*/dtf = 0 over fixed-tf solves.

        Each solve starts from the previous solution, moved to the new tf by one subproblem
        with the time-dilation sensitivity (a predictor step). Stops when the next tf step
        would change the cost by less than ``tol`` (relative) or is below ``tol_step`` times
        the bounds' width, or at a bound whose derivative points out.
        """
        opt = self.options
        lo, hi = self._tf_bounds()
        pts = [(run.sigma, run.dcost_dtf)]
        tol_cost = opt.tol * max(1.0, abs(run.cost))
        best = _Best.of(run)
        bracket = [lo, hi]
        width = max(hi - lo, 1e-12)
        failures = 0
        for _ in range(60):
            tf, g = pts[-1]
            if g is None or not np.isfinite(g):
                break
            if (tf <= lo and g > 0) or (tf >= hi and g < 0):
                break  # the optimum is at a bound
            if g > 0:
                bracket[1] = min(bracket[1], tf)
            else:
                bracket[0] = max(bracket[0], tf)
            if (
                len(pts) >= 2
                and pts[-2][1] is not None
                and (g - pts[-2][1]) * (tf - pts[-2][0]) > 0
            ):
                tf_new = tf - g * (tf - pts[-2][0]) / (g - pts[-2][1])
            else:  # first step or negative curvature: 10 % downhill
                tf_new = tf - 0.1 * tf * np.sign(g)
            a, b = bracket
            if not a < tf_new < b:  # outside the bracket: bisect it
                tf_new = 0.5 * (a + b)
            tf_new = float(np.clip(tf_new, lo, hi))
            # done when the step in tf can change the cost by less than tol (relative): J(tf)
            # may be so flat that tf itself is determined only loosely (seed landing, M1)
            if abs(g * (tf_new - tf)) <= tol_cost or abs(tf_new - tf) <= opt.tol_step * width:
                break
            self._iterate(run, tf_new)
            run.record(tf=tf_new)
            if run.status is not Status.SOLVED:
                best.restore(run)
                failures += 1
                if failures <= _TF_RETRIES:
                    # a trial tf whose fixed-tf solve fails (a subproblem Clarabel cannot
                    # solve, a collapsed trust region) is excluded like a point beyond the
                    # optimum: the bracket shrinks to the best solve's side of it, and the
                    # secant restarts from the best solve
                    side = 1 if tf_new > run.sigma else 0
                    bracket[side] = tf_new
                    pts = [(run.sigma, run.dcost_dtf)]
                    run.status = Status.SOLVED
                    continue
                run.detail = (  # keep the failure's status, not its iterate
                    f"tf search stopped at tf = {tf_new:.6g} s ({run.detail}); returned: the "
                    f"best converged fixed-tf solve, tf = {run.sigma:.6g} s, not stationary in tf"
                )
                return
            if run.cost < best.cost:
                best = _Best.of(run)
            elif run.cost - best.cost <= tol_cost:
                break  # no better tf within tol: J(tf) is flat here
            pts.append((run.sigma, run.dcost_dtf))
        # the envelope derivative carries the inner iteration's O(step) error, which on a flat
        # J(tf) can point uphill: the result is the best solve of the search
        best.restore(run)
        run.detail = (
            f"converged in {len(run.history)} iterations, tf by {len(run.tf_search)} "
            f"fixed-tf solves (dJ/dtf = {run.dcost_dtf:.2e})"
        )
