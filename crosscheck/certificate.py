"""The PMP certificate: Pontryagin's necessary conditions checked with measured tolerances.

``certify(problem, result)`` takes any solver result that carries a costate (a Riccati sweep,
shooting, collocation, a `guidance.direct` result whose costate it recovers from the duals, a
`guidance.convex.ScpResult` with its subproblem's dual costate, a `RecoveredCostate`) or a
`Trajectory` with an explicit ``accuracy=``. Each condition's residual (`crosscheck.residuals`)
is compared with a tolerance that comes from a *measured* error:

* a direct (or SCP, `crosscheck.scp`) solution is solved again on half the intervals
  (`crosscheck.measure`): the coarse solution's residual, scaled by ``2^-q`` (q the
  solution's order for that condition, from its `Accuracy`) and by ``MARGIN``, is the
  tolerance of the fine one;
* a solution whose method reports an a-posteriori error (solve_bvp's collocation residual) or
  that is exact up to its integrator tolerance (shooting, Riccati) gets
  ``SAFETY * (estimate + quadrature error + solver tolerance)``, the quadrature error being a
  Richardson estimate of the certificate's own Simpson integral.

A tolerance above ``CEILING`` (2e-2 relative) means the measurement cannot tell a correct
solution from a wrong one at that accuracy: such a check is INCONCLUSIVE (never PASS) unless
its value exceeds even that tolerance, which is a FAIL. A certificate fails when any check
fails, is inconclusive when none fails and some are, and passes otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from crosscheck._owner import method_of
from crosscheck.costate import RecoveredCostate, transcription_costate
from crosscheck.hamiltonian_minimum import check_costate_trajectory
from crosscheck.measure import MARGIN, coarse_transcription, extremal_rate
from crosscheck.residuals import DESCRIPTIONS, Residuals, on_bounds, pmp_residuals
from crosscheck.verdict import CEILING, Verdict
from indirect.pmp import PMPSystem, pmp_system
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.problem import OptimalControlProblem
from ocp.result import SolveResult
from ocp.trajectory import Trajectory

__all__ = [
    "CEILING",
    "SAFETY",
    "Certificate",
    "Check",
    "Reference",
    "Verdict",
    "certify",
    "on_bounds",
    "verdict_of",
]

# Multiplies a solver's own tolerance and a-posteriori estimate (not a measured difference).
SAFETY = 10.0
# A coarse mesh with h rho above this (rho the extremal's fastest rate) is not in the
# asymptotic range: its residual is a bound for the fine mesh's, not a prediction scaled by h^q.
ASYMPTOTIC = 1.0


@dataclass(frozen=True)
class Check:
    """One condition: its value and tolerance (relative), and where the tolerance came from.

    ``verdict``: FAIL when the value exceeds the tolerance (or is not finite), INCONCLUSIVE when
    it does not but the tolerance exceeds `CEILING` (or is not finite), PASS otherwise.

    Parameters
    ----------
    name : str
        The condition (``"costate_equation"``, ``"cost_gap"``, ...).
    method : str
        The solution's method.
    value : float
        The relative residual or gap.
    tolerance : float
        Its relative tolerance (inf: no measured error).
    tolerance_source : str
        Where the tolerance came from, in words.
    detail : str
        What the value measures and where it is worst.
    """

    name: str
    method: str
    value: float
    tolerance: float
    tolerance_source: str = ""
    detail: str = ""

    @property
    def verdict(self) -> Verdict:
        if not (np.isfinite(self.value) and self.value <= self.tolerance):
            return Verdict.FAIL
        if not (np.isfinite(self.tolerance) and self.tolerance <= CEILING):
            return Verdict.INCONCLUSIVE
        return Verdict.PASS

    @property
    def passed(self) -> bool:
        return self.verdict is Verdict.PASS

    def renamed(self, prefix: str) -> Check:
        """The same check with ``prefix`` before its name.

        Parameters
        ----------
        prefix : str
            E.g. ``"phase_1."``.

        Returns
        -------
        Check
        """
        return Check(prefix + self.name, self.method, self.value, self.tolerance,
                     self.tolerance_source, self.detail)  # fmt: skip

    def as_dict(self) -> dict:
        """The check as a JSON-ready dict.

        Returns
        -------
        dict
            ``name``, ``method``, ``value``, ``tolerance``, ``tolerance_source``, ``verdict``
            (its string value) and ``detail``.
        """
        return {
            "name": self.name,
            "method": self.method,
            "value": float(self.value),
            "tolerance": float(self.tolerance),
            "tolerance_source": self.tolerance_source,
            "verdict": self.verdict.value,
            "detail": self.detail,
        }


def verdict_of(checks) -> Verdict:
    """FAIL if any check fails, else INCONCLUSIVE if any is, else PASS (FAIL when empty)."""
    verdicts = [c.verdict for c in checks]
    if not verdicts or Verdict.FAIL in verdicts:
        return Verdict.FAIL
    return Verdict.INCONCLUSIVE if Verdict.INCONCLUSIVE in verdicts else Verdict.PASS


@dataclass(frozen=True)
class Certificate:
    """All checks of one solution, the nu they used and the accuracy they were judged by.

    Parameters
    ----------
    problem_name : str
        The problem's name.
    method : str
        The solution's method.
    checks : tuple of Check
        One per condition (see `certify`).
    nu : ndarray, shape (n_h,)
        The terminal multipliers the transversality check used.
    accuracy : Accuracy, optional
        The record that set the tolerances.
    """

    problem_name: str
    method: str
    checks: tuple[Check, ...]
    nu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    accuracy: Accuracy | None = None

    @property
    def verdict(self) -> Verdict:
        return verdict_of(self.checks)

    @property
    def passed(self) -> bool:
        return self.verdict is Verdict.PASS

    def check(self, name: str) -> Check:
        """The check called ``name``.

        Parameters
        ----------
        name : str
            E.g. ``"stationarity"``.

        Returns
        -------
        Check

        Raises
        ------
        KeyError
            No check has that name.
        """
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)


@dataclass(frozen=True)
class Reference:
    """The residuals of the same method on a coarser mesh of step ``step`` [s]."""

    residuals: Residuals
    step: float
    label: str
    rate: float = 0.0  # the coarse extremal's fastest rate [1/s] (0: unknown, no credit)


def _order(name: str, acc: Accuracy) -> float:
    """The order at which condition ``name``'s residual vanishes with the step."""
    if name == "transversality":
        return min(acc.costate_order, acc.state_order)
    if name in ("control_minimality", "stationarity"):
        return min(acc.control_order, acc.costate_order)
    return min(acc.state_order, acc.costate_order, acc.control_order)


def _tolerance(name: str, acc: Accuracy, fine: Residuals, ref: Reference | None):
    floor = SAFETY * acc.solver_tolerance
    if name == "feasibility_nodes":
        # the solver satisfies its constraints at the nodes to its own tolerance: its stated
        # tolerance, its measured boundary residual (shooting, collocation), and what the same
        # solver left on the coarse solve (IPOPT stops on a scaled KKT error, not on each
        # constraint)
        est = acc.error_estimate or 0.0
        r_c = ref.residuals.values.get(name, 0.0) if ref is not None else 0.0
        extra = f" + {acc.error_source or 'error estimate'} {est:.1e}" if est else ""
        extra += f" + violation {r_c:.1e} at {ref.label}" if r_c and ref is not None else ""
        return SAFETY * (acc.solver_tolerance + est + r_c), (
            f"{SAFETY:g} x (solver tolerance {acc.solver_tolerance:.0e}{extra})"
        )
    if name == "feasibility_between" and ref is not None and name in ref.residuals.values:
        # between the nodes a constraint is met only to the interpolant's accuracy: measured
        # on the coarse solve, second order for the trajectory's linear interpolation
        r_c = ref.residuals.values[name]
        ratio = acc.step / ref.step if ref.step > 0 else 1.0
        node_tol, _ = _tolerance("feasibility_nodes", acc, fine, ref)
        return MARGIN * r_c * ratio**2 + node_tol, (
            f"{MARGIN:g} x violation {r_c:.2e} between the nodes at {ref.label} x "
            "(h/h_coarse)^2 (linear interpolant) + node tolerance"
        )
    quad = fine.quadrature_error if name == "costate_equation" else 0.0
    if acc.adaptive or (ref is None and acc.error_estimate is not None):
        est = acc.error_estimate or 0.0
        tol = SAFETY * (est + quad) + floor
        parts = [f"solver tolerance {acc.solver_tolerance:.0e}"]
        if est:
            parts.append(f"{acc.error_source or 'error estimate'} {est:.1e}")
        if quad:
            parts.append(f"quadrature {quad:.1e}")
        return tol, f"{SAFETY:g} x ({' + '.join(parts)})"
    if ref is not None and name in ref.residuals.values:
        r_c = ref.residuals.values[name]
        q = _order(name, acc)
        # an interior-point solution stopped at tol has its multipliers, hence the recovered
        # costate, and its active bounds only to about sqrt(tol) (the ACTIVE_BOUND argument)
        floor = SAFETY * math.sqrt(acc.solver_tolerance)
        ratio = acc.step / ref.step if ref.step > 0 else 1.0
        if q <= 1.0:
            # a switch or corner inside an interval: the error is O(h) with a constant that
            # depends on where the switch falls in its interval, which changes from mesh to
            # mesh, so the coarse residual bounds the fine one but does not predict it
            tol = MARGIN * r_c + floor
            how = "(switch/corner-limited: no credit for the finer mesh)"
        elif not 0.0 < ref.step * ref.rate <= ASYMPTOTIC:
            # the coarse mesh does not resolve the extremal's fastest time scale: its residual
            # need not shrink as h^q yet (issue 9's -20 x + u on 5 intervals: h rho = 16)
            tol = MARGIN * r_c + floor
            how = f"(h rho = {ref.step * ref.rate:.2g} at N/2: not asymptotic, no credit)"
        else:
            tol = MARGIN * r_c * ratio**q + floor
            how = f"x (h/h_coarse)^{q:g}"
        return tol, (
            f"{MARGIN:g} x residual {r_c:.2e} measured at {ref.label} {how}"
            f" + {SAFETY:g} x sqrt(solver tolerance)"
        )
    return math.inf, "no measured error (no coarser solve, no a-posteriori estimate)"


def _unpack(problem, result, pmp, minimiser):
    """(trajectory, nu, impulses, accuracy, direct result or None) of any supported result."""
    if isinstance(result, Trajectory):
        return result, None, None, None, None
    owner = method_of(result)
    if owner is not None:  # a direct answer: its costate by its own method's dual map
        result = owner.costate(problem, result, pmp=pmp, minimiser=minimiser)
    if isinstance(result, RecoveredCostate):
        return result.trajectory, result.nu, result.impulses, result.accuracy, result.result
    traj = getattr(result, "trajectory", None)
    if traj is None:
        raise ProblemDefinitionError("result", "a solver result with a trajectory", result)
    nu = getattr(result, "nu", None)
    return traj, (None if nu is None or not np.size(nu) else nu), None, result.accuracy, None


def certify(
    problem: OptimalControlProblem,
    result: SolveResult | RecoveredCostate | Trajectory,
    *,
    nu: np.ndarray | None = None,
    impulses: tuple[np.ndarray, np.ndarray] | None = None,
    accuracy: Accuracy | None = None,
    pmp: PMPSystem | None = None,
    minimiser: Callable | None = None,
    reference: Reference | None = None,
    method: str | None = None,
    interpolant: Callable | None = None,
) -> Certificate:
    """Check the PMP conditions on a solution, with tolerances from its measured accuracy.

    Parameters
    ----------
    problem : OptimalControlProblem
    result : solver result, RecoveredCostate or Trajectory
        Must carry (or, for a direct result, let us recover) a costate, shape (n_x, N), with
        the library's convention ``H = L + p^T f``, ``p = dV/dx``.
    nu : array_like, optional
        Terminal-manifold multipliers (default: the result's; least squares when it has none).
    impulses : (t_j, J_j), optional
        Costate jumps ``p(t_j+) - p(t_j-) = -J_j`` of active path constraints, shapes (K,)
        and (n_x, K) (default: a recovered costate's); a node value is the value after its
        jump.
    accuracy : Accuracy, optional
        Overrides the result's own record (required for a bare Trajectory).
    pmp, minimiser : optional
        The PMP system, or the ``minimiser(t, x, lam, params) -> u`` to build it with, when the
        control set is not a box.
    reference : Reference, optional
        Residuals measured on a coarser solve (default for a direct result: its own
        transcription on half the intervals).
    method : str, optional
        Label of the solution (default: the accuracy's method).
    interpolant : callable, optional
        ``t (M,) -> (x (n_x, M), u (n_u, M))``: the method's own between-node representation
        for the feasibility between the nodes (`crosscheck.feasibility`; default linear).

    Returns
    -------
    Certificate
        One `Check` per PMP condition (``costate_equation``, ``control_minimality``,
        ``stationarity`` for a box control set, ``transversality``,
        ``free_time_hamiltonian`` for a free final time, ``hamiltonian_constant`` for an
        autonomous problem, ``feasibility_nodes`` and ``feasibility_between``), each with its
        relative residual, its tolerance and that tolerance's source; ``verdict`` is the
        worst of them (a tolerance above `CEILING` makes its check INCONCLUSIVE, never PASS).

    Examples
    --------
    The scalar LQ problem ``min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2``,
    ``dx/dt = 0.7 x + 1.3 u``, ``x(0) = 1.5``, whose optimum is known in closed form (the
    scalar Riccati equation solved by separation of variables, as in
    ``tests/indirect/test_riccati.py``): ``V(0, x0) = S(0) x0^2 = 2.258418`` and
    ``p(0) = 2 S(0) x0 = 3.011224``.
    A Hermite-Simpson solution on 20 intervals, its costate recovered from the multipliers and
    each condition judged against the same transcription on 10 intervals:

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from crosscheck import certify
    >>> from guidance.direct import HermiteSimpson, solve_direct
    >>> certificate = certify(problem, solve_direct(problem, HermiteSimpson(intervals=20)))
    >>> print(certificate.verdict.name, certificate.method)
    PASS hermite-simpson
    >>> for check in certificate.checks:
    ...     print(f"{check.name:22} {check.verdict.name}")
    costate_equation       PASS
    control_minimality     PASS
    stationarity           PASS
    transversality         PASS
    hamiltonian_constant   PASS
    feasibility_nodes      PASS
    feasibility_between    PASS
    """
    traj, nu0, imp0, acc0, direct = _unpack(problem, result, pmp, minimiser)
    acc = accuracy or acc0
    if acc is None:
        raise ProblemDefinitionError("accuracy", "an Accuracy for a bare trajectory", None)
    check_costate_trajectory(problem, traj)
    if pmp is None:
        pmp = PMPSystem(problem, minimiser=minimiser) if minimiser else pmp_system(problem)
    nu = nu0 if nu is None else nu
    impulses = imp0 if impulses is None else impulses
    fine = pmp_residuals(problem, traj, pmp, nu=nu, impulses=impulses, step=acc.step or None,
                         interpolant=interpolant)  # fmt: skip
    if reference is None and direct is not None and not acc.adaptive:
        owner = method_of(direct)
        reference = None if owner is None else owner.reference(problem, direct, pmp)
    label = method or acc.method
    checks = []
    for name, value in fine.values.items():
        tol, source = _tolerance(name, acc, fine, reference)
        detail = DESCRIPTIONS[name] + (f"; {fine.details[name]}" if name in fine.details else "")
        checks.append(Check(name, label, value, tol, source, detail))
    return Certificate(problem.name, label, tuple(checks), nu=fine.nu, accuracy=acc)


def transcription_reference(problem, direct, pmp) -> Reference | None:
    """The residuals of ``direct``'s transcription on half the intervals (None if it fails)."""
    coarse = coarse_transcription(problem, direct)
    if coarse is None or not coarse.success:
        return None
    rec = transcription_costate(problem, coarse, bang_bang=False, pmp=pmp)
    res = pmp_residuals(problem, rec.trajectory, pmp, nu=rec.nu, impulses=rec.impulses,
                        step=coarse.accuracy.step)  # fmt: skip
    n = coarse.transcription.method.intervals
    rate = extremal_rate(problem, rec.trajectory, pmp)
    return Reference(res, coarse.accuracy.step, f"N/2 = {n} intervals", rate)
