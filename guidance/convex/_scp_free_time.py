"""The free final time of successive convexification: scan, secant search, time dilation.

A mixin of `guidance.convex.scp.SuccessiveConvexification` (its strategy, `SCvxOptions.free_time`,
is described in that module's docstring); kept apart so that each module stays short. Holds the
state of one solve, `_Run`, which both use.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ocp.status import Status

__all__: list[str] = []

# Failed fixed-tf solves the tf search steps around before it gives up (and reports the failure).
_TF_RETRIES = 3


@dataclass
class _Run:
    """The state of one solve: reference, its evaluation, history, last duals."""

    X: np.ndarray
    U: np.ndarray
    sigma: float
    x0: np.ndarray
    sc: object
    ev: dict = field(default_factory=dict)
    worst: float = np.inf
    history: list = field(default_factory=list)
    duals: dict = field(default_factory=dict)
    multipliers: dict = field(default_factory=dict)
    dcost_dtf: float | None = None
    status: Status = Status.MAX_ITERATIONS
    detail: str = ""
    tf_search: list = field(default_factory=list)


class _FreeTime:
    """Free-final-time strategies (mixin: needs ``options``, ``problem``, ``sub``, ``_iterate``)."""

    def _zeta_bounds(self, sigma: float, sc, trust: float) -> tuple[float, float]:
        """Scaled bounds of a released sigma's step: the tf bounds and, for SCvx, the trust
        radius (the bilinear ``sigma f(x, u)`` is trusted as far as the states are)."""
        lo, hi = self.problem.final_time.bounds
        zlo, zhi = (lo - sigma) / sc.sigma, (hi - sigma) / sc.sigma
        if self.algorithm == "scvx":
            zlo, zhi = max(zlo, -trust), min(zhi, trust)
        return float(min(zlo, 0.0)), float(max(zhi, 0.0))

    def _dcost_dtf(self, sc) -> float:
        """dJ*/dtf of the fixed-tf discrete problem at the last accepted solve [cost/s].

        sigma is held by ``zeta_lo <= zeta <= zeta_hi`` with both bounds at 0; by the
        envelope theorem the optimal value moves with the common bound c as
        ``dV/dc = y_lo - y_hi`` (CVXPY duals, both >= 0), in scaled units; exact for the
        discrete problem once the step and the virtual control vanish.
        """
        C = self.sub.constraints
        y = float(C["final_time_lower"].dual_value) - float(C["final_time_upper"].dual_value)
        return y * sc.cost / sc.sigma

    def _free_time(self, X, U, sigma, x0, sc) -> _Run:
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
        if opt.free_time == "search" or run.status is Status.SOLVED:
            return run
        # the held-tf solves did not converge to a feasible point (a minimum-time problem
        # below its optimal tf, or "dilation" asked): release sigma from the best iterate
        if opt.free_time == "auto":
            run.tf_search.append((float(run.sigma), run.dcost_dtf, run.ev.get("cost"),
                                  f"{run.status.name}: released"))  # fmt: skip
        searched = len(run.history)
        self._iterate(run, release=True)
        if run.status is Status.SOLVED:
            run.dcost_dtf = self._dcost_dtf(sc) if run.duals else None
            run.detail = (f"converged in {len(run.history)} iterations, tf by time dilation "
                          f"({len(run.history) - searched} iterations with tf free)")  # fmt: skip
        return run

    def _scan_final_time(self, X, U, sigma, x0, sc) -> _Run:
        """Fixed-tf solves from the guess at its tf and ``tf_scan`` log-spaced final times
        (`SCvxOptions.tf_scan`); returns the cheapest converged one (else the guess's own),
        carrying every scan iteration in its history and each solve in ``tf_search``."""
        lo, hi = self.problem.final_time.bounds
        grid = np.geomspace(lo, hi, self.options.tf_scan) if self.options.tf_scan > 1 else [lo]
        history: list = []
        scans: list = []
        best = None
        for tf in [sigma, *grid]:
            r = _Run(X=X.copy(), U=U.copy(), sigma=float(tf), x0=x0, sc=sc, history=history)
            self._iterate(r)
            scans.append((float(tf), r.dcost_dtf, r.ev["cost"], r.status.name))
            ok = r.status is Status.SOLVED
            if best is None or (ok and (best.status is not Status.SOLVED
                                        or r.ev["cost"] < best.ev["cost"])):  # fmt: skip
                best = r
            if len(history) >= self.options.max_iterations:
                break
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
        lo, hi = self.problem.final_time.bounds
        pts = [(run.sigma, run.dcost_dtf)]
        tol_cost = opt.tol * max(1.0, abs(run.ev["cost"]))
        best = (run.X, run.U, run.sigma, run.ev, run.worst, run.duals, run.dcost_dtf)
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
            run.tf_search.append((tf_new, run.dcost_dtf, run.ev["cost"], run.status.name))
            if run.status is not Status.SOLVED:
                run.X, run.U, run.sigma, run.ev, run.worst, run.duals, run.dcost_dtf = best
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
            if run.ev["cost"] < best[3]["cost"]:
                best = (run.X, run.U, run.sigma, run.ev, run.worst, run.duals, run.dcost_dtf)
            elif run.ev["cost"] - best[3]["cost"] <= tol_cost:
                break  # no better tf within tol: J(tf) is flat here
            pts.append((run.sigma, run.dcost_dtf))
        # the envelope derivative carries the inner iteration's O(step) error, which on a flat
        # J(tf) can point uphill: the result is the best solve of the search
        run.X, run.U, run.sigma, run.ev, run.worst, run.duals, run.dcost_dtf = best
        run.detail = (
            f"converged in {len(run.history)} iterations, tf by {len(run.tf_search)} "
            f"fixed-tf solves (dJ/dtf = {run.dcost_dtf:.2e})"
        )
