"""Crosscheck a convex powered-descent problem: LCVX against the NLP, costates from the SOCP duals.

The SOCP solution (tf searched) fixes tf; ``problem.to_ocp(tf)`` goes through the direct
transcriptions from the LCVX trajectory; every solution is certified with the thrust-annulus
minimiser, and the max-min-max thrust structure is read off both costates. The glide slope
touches the trajectory: `crosscheck.convex.multiarc_run` solves the problem indirectly with it
(the touch point's jump multiplier an unknown, the arcs read off the direct solutions), against
LCVX and the direct impulses; smoothed shooting runs on the same problem without the glide
slope, against LCVX on that problem (the "(no glide slope)" rows).

References
----------
Acikmese, B., Ploen, S. R. (2007). Convex programming approach to powered descent guidance
for Mars landing. JGCD 30(5), 1353-1366.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any

from crosscheck.certificate import SAFETY, Check, Reference, certify
from crosscheck.comparison import (
    SolutionErrors,
    compare,
    costate_gap,
    relative_gap,
    solution_jumps,
    switching_times,
)
from crosscheck.convex import (
    multiarc_run,
    p4_bound_restriction,
    shoot_from_socp,
    socp_costate,
    thrust_switches,
)
from crosscheck.measure import richardson
from crosscheck.pipeline import (
    DEFAULT_DIRECT,
    MethodRun,
    ProblemReport,
    _certificate_checks,
    _direct_runs,
    _fmt,
    _recover,
    _timed,
)
from crosscheck.registry import INTERVALS
from crosscheck.residuals import pmp_residuals
from guidance.convex.lcvx.solver import solve_lcvx
from indirect.landing import powered_descent_minimiser
from indirect.pmp import PMPSystem
from ocp.landing import PoweredDescentProblem

__all__ = ["LCVX_CERT_INTERVALS", "convex_direct_checks", "crosscheck_landing"]

# Mesh of the LCVX solve that is certified and compared (at the tf the problem's own mesh
# found). The SOCP is first order, and at the glide slope's touch point its costate is first
# order with a constant that depends on where the touch falls between two nodes: against N/2,
# the mars-min-fuel costate differs by 4.4e-3 at 400 intervals and by 1.3e-3 at 800 (and a
# 400-interval SOCP is within 4e-5 of Hermite-Simpson on 200, which shares its nodes). At 400 the
# comparison's measured tolerance was 2.04e-2, above the ceiling; at 800 it is 1.4e-2.
LCVX_CERT_INTERVALS = 800
# The glide-slope-free variant (compared with shooting only, tolerances ~2e-3 at 400) keeps 400.
LCVX_VARIANT_INTERVALS = 400


def _solved(method: str, message: str) -> Check:
    """The failing check of a solve that did not succeed."""
    return Check("solved", method, 1.0, 0.0, "the solve must succeed", message)


def _structure(method: str, pattern: str, expected: str, detail: str) -> Check:
    """Exact check that a thrust-magnitude pattern matches ``expected``."""
    return Check("thrust_structure", method, 0.0 if pattern == expected else 1.0, 0.0,
                 "exact: the pattern must match", detail)  # fmt: skip


def crosscheck_landing(
    problem: PoweredDescentProblem,
    *,
    name: str | None = None,
    methods: tuple[str, ...] = DEFAULT_DIRECT,
    intervals: int = INTERVALS,
    progress: Callable[[str], None] = lambda s: None,
) -> ProblemReport:
    """Solve a convex landing by LCVX and by the NLP of the same problem, and certify both.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The landing (its vehicle, glide slope, thrust annulus); its own ``intervals`` is the
        LCVX mesh of the tf search.
    name : str, optional
        The report's name; default ``problem.name``.
    methods : tuple of str
        Names of direct methods in `crosscheck.registry.METHODS` (``crosscheckable()``), run
        on ``problem.to_ocp(tf)`` from the LCVX trajectory.
    intervals : int
        The mesh of every transcription.
    progress : callable
        Called with one line per solve (for stderr).

    Returns
    -------
    ProblemReport
        Kind ``"convex"``; the costs are fuel [kg] (``m_wet - m(tf)``); ``references`` holds
        the LCVX solution each direct run was compared with and its measured errors.
    """
    name = name or problem.name
    report = ProblemReport(name, "convex")
    lc, wall = _timed(lambda: _solve_lcvx(problem))
    progress(f"  lcvx: {lc.status.name}, fuel {_fmt(lc.fuel)} kg, tf {_fmt(lc.final_time)} s, "
             f"{wall:.2f} s")  # fmt: skip
    report.methods["lcvx"] = lc_run = MethodRun("lcvx", lc.status.name, lc.success, lc.fuel,
                                                lc.final_time, wall, result=lc)  # fmt: skip
    if not lc.success:
        report.checks.append(_solved("lcvx", lc.message))
        return report
    ocp = problem.to_ocp(lc.final_time)
    direct = _direct_runs(ocp, methods, intervals, progress, guess=lc.trajectory)
    wet = problem.vehicle.wet_mass
    for run in direct.values():
        run.cost = None if run.cost is None else wet + run.cost  # fuel = m_wet - m(tf)
        report.methods[run.name] = run
    leg = _without_glide_slope(problem, report, progress)

    t0 = time.perf_counter()
    pmp = PMPSystem(ocp, minimiser=powered_descent_minimiser(problem))
    lcvx, lcvx_errors, checks = _certify_lcvx(problem, lc, lc_run, pmp, ocp)
    if lcvx is None:
        report.checks = checks
        return report
    checks = leg.checks + checks
    for run in direct.values():
        if not run.success:
            checks.append(_solved(run.name, run.status))
            continue
        _recover(ocp, run, bang_bang=True, pmp=pmp)  # the thrust magnitude is bang-bang
        checks += convex_direct_checks(problem, ocp, run, lcvx, lcvx_errors, pmp)
    arc_run, arc_checks = multiarc_run(problem, ocp, direct, lcvx, lcvx_errors, pmp, progress)
    checks += arc_checks
    if arc_run is not None:
        report.methods[arc_run.name] = arc_run
    checks += leg.compare()
    report.checks = checks
    report.pmp_systems[name] = pmp
    report.references[name] = (lcvx, lcvx_errors)
    report.phases.append((name, ocp, {k: v for k, v in report.methods.items()
                                      if k in ("lcvx", "multi-arc", *direct)}))  # fmt: skip
    report.check_time = leg.check_time + time.perf_counter() - t0
    report.solve_time = (wall + leg.lcvx_time + sum(r.solve_time for r in direct.values())
                         + (leg.shot.solve_time if leg.shot else 0.0))  # fmt: skip
    return report


def _solve_lcvx(problem: PoweredDescentProblem):
    return solve_lcvx(problem)


def _certify_lcvx(problem, lc, lc_run: MethodRun, pmp, ocp):
    """The LCVX run's certificate, on a finer mesh, and its thrust structure.

    The SOCP is first order (a held control, costates from discrete duals): on the problem's
    own mesh its costate equation is met to a few per cent, above the ceiling. It is certified
    on a finer mesh at the tf it found, against the same solve on half that mesh. Returns
    (LCVX stand-in solution, its measured errors, checks); (None, None, [failing check]) if
    the fine solve failed.
    """
    fine_pb = replace(problem, intervals=LCVX_CERT_INTERVALS, final_time=lc.final_time)
    lc_fine = _solve_lcvx(fine_pb)
    if not lc_fine.success:
        return None, None, [_solved(f"lcvx ({LCVX_CERT_INTERVALS} intervals)", lc_fine.message)]
    socp = socp_costate(fine_pb, lc_fine)
    lc_run.trajectory = socp
    lcvx, lcvx_errors, ref = _socp_solution(fine_pb, lc_fine, socp, pmp, ocp)
    lc_run.certificate = certify(ocp, socp, accuracy=lc_fine.accuracy, pmp=pmp, reference=ref,
                                 method="lcvx")  # fmt: skip
    checks = _certificate_checks({"lcvx": lc_run})
    _, pattern = thrust_switches(problem, socp)
    checks.append(_structure("lcvx", pattern, "max-min-max", f"{pattern} (A&P: max-min-max)"))
    return lcvx, lcvx_errors, checks


@dataclass
class _GlideSlopeFree:
    """The glide-slope-free leg: LCVX and smoothed shooting on the problem without it."""

    variant: PoweredDescentProblem
    lcvx: Any = None
    lcvx_time: float = 0.0
    shot: MethodRun | None = None
    previous: Any = None  # the shooting solution one smoothing step before the last
    checks: list[Check] | None = None
    check_time: float = 0.0

    def compare(self) -> list[Check]:
        """Shooting against LCVX on the variant (cost gap and costate error only)."""
        if self.shot is None:
            return []
        if not self.shot.success:
            return [_solved(self.shot.name, self.shot.status)]
        variant, lc2 = self.variant, self.lcvx
        ocp2 = variant.to_ocp(lc2.final_time)
        pmp2 = PMPSystem(ocp2, minimiser=powered_descent_minimiser(variant))
        fine2 = replace(variant, intervals=LCVX_VARIANT_INTERVALS, final_time=lc2.final_time)
        lc2_fine = _solve_lcvx(fine2)
        if not lc2_fine.success:  # the problem's own mesh is the reference then
            fine2, lc2_fine = variant, lc2
        socp2 = socp_costate(fine2, lc2_fine)
        lcvx2, errors2, _ = _socp_solution(fine2, lc2_fine, socp2, pmp2, ocp2)
        found = compare(ocp2, lcvx2, self.shot.result, pmp=pmp2, errors_a=errors2,
                        errors_b=_smoothing_errors(self.shot.result, self.previous),
                        label=self.shot.name)  # fmt: skip
        return [replace(c, detail=c.detail + ", without glide slope") for c in found
                if c.name in ("cost_gap", "costate_error")]  # fmt: skip


def _without_glide_slope(problem, report: ProblemReport, progress) -> _GlideSlopeFree:
    """Solve the glide-slope-free variant by LCVX and by smoothed shooting from its duals."""
    leg = _GlideSlopeFree(replace(problem, glide_slope_deg=None), checks=[])
    lc2, leg.lcvx_time = _timed(lambda: _solve_lcvx(leg.variant))
    leg.lcvx = lc2
    t0 = time.perf_counter()
    socp2 = socp_costate(leg.variant, lc2) if lc2.success else None
    leg.check_time = time.perf_counter() - t0
    if socp2 is None:
        # the glide-slope-free leg is part of the plan: its failure is a failing check
        leg.checks = [_solved("lcvx (no glide slope)", lc2.message)]
        return leg
    ocp2 = leg.variant.to_ocp(lc2.final_time)
    (res, eps, leg.previous), wall = _timed(lambda: shoot_from_socp(leg.variant, ocp2, socp2))
    wet = problem.vehicle.wet_mass
    leg.shot = MethodRun("shooting (no glide slope)", res.status.name, res.success,
                         None if res.cost is None else wet + res.cost, res.final_time,
                         wall, res.trajectory, res.nu, result=res)  # fmt: skip
    report.methods["lcvx (no glide slope)"] = MethodRun(
        "lcvx (no glide slope)", lc2.status.name, lc2.success, lc2.fuel, lc2.final_time,
        leg.lcvx_time, socp2, result=lc2)  # fmt: skip
    report.methods[leg.shot.name] = leg.shot
    progress(f"  {leg.shot.name}: {leg.shot.status}, fuel {_fmt(leg.shot.cost)} kg "
             f"(smoothing to {eps:g})")  # fmt: skip
    return leg


def _socp_solution(problem, lc, socp, pmp, ocp):
    """A stand-in result of an LCVX solve for `compare` and its measured errors.

    The LCVX solve is repeated on half the intervals at the same tf; its Richardson
    differences (first order: a held control and discrete duals) are its measured errors, and
    the coarse solution's PMP residuals are the reference of its certificate.
    """
    acc = lc.accuracy
    wet = problem.vehicle.wet_mass
    solution = SimpleNamespace(trajectory=socp, cost=lc.fuel - wet, final_time=lc.final_time,
                               accuracy=acc)  # fmt: skip
    coarse_pb = replace(problem, intervals=problem.intervals // 2, final_time=lc.final_time)
    lc_c = _solve_lcvx(coarse_pb)
    if not lc_c.success:
        inf = float("inf")
        why = f"lcvx: the N/2 solve failed ({lc_c.status.name})"
        return solution, SolutionErrors(inf, inf, inf, inf, why), None
    socp_c = socp_costate(coarse_pb, lc_c)
    coarse = SimpleNamespace(trajectory=socp_c, accuracy=lc_c.accuracy)
    jumps = solution_jumps(ocp, solution, pmp) + solution_jumps(ocp, coarse, pmp)
    q = acc.state_order
    sw_f, sw_c = switching_times(ocp, socp, pmp), switching_times(ocp, socp_c, pmp)
    gaps = [abs(a - b) for ch in sw_f for a, b in zip(sw_f[ch], sw_c[ch])]
    # P4 is not quite the exact problem (its Taylor thrust bounds): a model error on top of
    # the discretisation error, measured along the solution (crosscheck.convex)
    model = p4_bound_restriction(problem, socp)
    errors = SolutionErrors(
        cost=richardson(lc.fuel - wet, lc_c.fuel - wet, 2.0, q) / abs(lc.fuel - wet) + model,
        final_time=0.0,
        costate=costate_gap(socp, socp_c, jumps) / max(2.0**acc.costate_order - 1.0, 1.0) + model,
        switch_times=max(gaps, default=0.0) / lc.final_time + model,
        source=f"lcvx: Richardson against N/2 = {coarse_pb.intervals} intervals + P4's "
        f"thrust-bound model error {model:.1e}",
    )
    ref = Reference(pmp_residuals(ocp, socp_c, pmp, step=lc_c.accuracy.step), lc_c.accuracy.step,
                    f"N/2 = {coarse_pb.intervals} intervals")  # fmt: skip
    return solution, errors, ref


def _smoothing_errors(last, previous):
    """Measured errors of a smoothed shooting solution: its integration and residual errors
    plus the change over the last smoothing step (the smoothing is O(eps), eps cut 3x a step,
    so the change bounds what the last eps leaves)."""
    acc = last.accuracy
    base = SAFETY * (acc.solver_tolerance + (acc.error_estimate or 0.0))
    if previous is None or not previous.success:
        return SolutionErrors(base, base, base, base, f"{acc.method}: no smoothing step to compare")
    d_cost = relative_gap(previous.cost, last.cost)
    d_p = costate_gap(previous.trajectory, last.trajectory)
    return SolutionErrors(
        base + d_cost,
        base + d_cost,
        base + d_p,
        base + d_p,
        f"{acc.method}: tolerances + change over the last smoothing step",
    )


def convex_direct_checks(problem, ocp, run: MethodRun, lcvx, lcvx_errors, pmp) -> list[Check]:
    """A direct run of a convex landing: its certificate and its comparison with LCVX.

    The comparison's tolerances are the measured errors of both (the direct one against its
    own N/2 solve, LCVX's against its N/2 solve); the thrust structure must match exactly.
    """
    cert = certify(ocp, run.recovered, pmp=pmp, method=run.name)
    run.certificate = cert
    checks = list(cert.checks)
    checks += compare(ocp, lcvx, run.recovered, pmp=pmp, errors_a=lcvx_errors, label=run.name)
    _, pattern_socp = thrust_switches(problem, lcvx.trajectory)
    _, pattern = thrust_switches(problem, run.recovered.trajectory)
    checks.append(_structure(run.name, pattern, pattern_socp, f"{pattern} vs lcvx {pattern_socp}"))
    return checks
