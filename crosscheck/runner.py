"""Solve one catalogue problem indirectly and directly, and certify each answer by the other.

For every problem the direct transcriptions run first; the indirect method is then started
from the direct solution's recovered costate (and nu, tf, switching structure), so that no
costate is ever guessed by hand; LQ problems use the Riccati sweep, which needs no start.
Every solution that carries a costate gets a PMP certificate, and every direct solution is
compared with the indirect one (cost gap, costate error, final time).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from crosscheck import catalogue
from crosscheck.arcs import (
    certify_multiarc,
    compare_multiarc,
    jump_check,
    solve_direct_on_arcs,
    solve_indirect_from_direct,
)
from crosscheck.certificate import Certificate, Check, Verdict, certify, verdict_of
from crosscheck.comparison import compare
from crosscheck.costate import recover_costate
from guidance.direct import (
    DirectMultipleShooting,
    HermiteSimpson,
    IpoptOptions,
    Radau,
    Trapezoidal,
    solve_direct,
)
from indirect import PMPSystem, pmp_system, solve_collocation, solve_riccati, solve_shooting
from ocp.problem import MultiPhaseProblem, OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = [
    "DIRECT_METHODS",
    "SCP_METHODS",
    "MethodRun",
    "ProblemReport",
    "crosscheck_problem",
    "direct_checks",
    "direct_run",
    "indirect_from_direct",
]

INTERVALS = 100
# Mesh of the LCVX solve that is certified and compared (at the tf the problem's own mesh
# found). The SOCP is first order, and at the glide slope's touch point its costate is first
# order with a constant that depends on where the touch falls between two nodes: against N/2,
# the mars-min-fuel costate differs by 4.4e-3 at 400 intervals and by 1.3e-3 at 800 (and a
# 400-interval SOCP is within 4e-5 of Hermite-Simpson on 200, which shares its nodes). At 400 the
# comparison's measured tolerance was 2.04e-2, above the ceiling; at 800 it is 1.4e-2.
LCVX_CERT_INTERVALS = 800
# The glide-slope-free variant (compared with shooting only, tolerances ~2e-3 at 400) keeps 400.
LCVX_VARIANT_INTERVALS = 400
DIRECT_METHODS: dict[str, Callable[[int], object]] = {
    "hermite-simpson": lambda n: HermiteSimpson(intervals=n),
    "radau": lambda n: Radau(intervals=n, degree=3),
    "trapezoidal": lambda n: Trapezoidal(intervals=n),
    "multiple-shooting": lambda n: DirectMultipleShooting(intervals=n),
}
DEFAULT_DIRECT = ("hermite-simpson", "radau")


SCP_TF_SCAN = 6
SCP_MAX_ITERATIONS = 200


def _scp_options(algorithm: str) -> Callable[[int], object]:
    def options(n: int):
        from guidance.convex import PTROptions, SCvxOptions  # CVXPY only when asked for

        # a free final time is scanned across its bounds first (`SCvxOptions.tf_scan`: J*(tf)
        # has two branches on the platform landing); the scan's solves count as iterations
        cls = SCvxOptions if algorithm == "scvx" else PTROptions
        return cls(intervals=n, tf_scan=SCP_TF_SCAN, max_iterations=SCP_MAX_ITERATIONS)

    return options


# Successive convexification (opt-in, `--method scvx` / `ptr`): FOH on the same mesh, from the
# straight line (`guidance.convex.straight_line_guess`) or, for a convex landing, from the
# LCVX trajectory as the transcriptions are; certified and compared like a direct method, its
# costate from the last subproblem's duals (`crosscheck.scp`).
SCP_METHODS: dict[str, Callable[[int], object]] = {
    "scvx": _scp_options("scvx"),
    "ptr": _scp_options("ptr"),
}


@dataclass
class MethodRun:
    """One method's solution of one problem (or of one phase)."""

    name: str
    status: str
    success: bool
    cost: float | None
    final_time: float | None
    solve_time: float
    trajectory: Trajectory | None = None
    nu: np.ndarray | None = None
    certificate: Certificate | None = None
    result: object = None
    recovered: object = None
    # the first (uniform-mesh) solve a junction-aligned run was re-solved from
    first: object = None

    def summary(self) -> dict:
        return {
            "status": self.status,
            "cost": self.cost,
            "final_time": self.final_time,
            "solve_time": self.solve_time,
        }


@dataclass
class ProblemReport:
    """Everything the crosscheck found for one problem."""

    problem: str
    kind: str
    methods: dict[str, MethodRun] = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)
    phases: list[tuple[str, OptimalControlProblem, dict[str, MethodRun]]] = field(
        default_factory=list
    )
    solve_time: float = 0.0
    check_time: float = 0.0
    # the PMP system each phase was certified with, by phase name (a phase whose control law
    # the problem supplies, such as the convex landing's thrust annulus, cannot rebuild it)
    pmp_systems: dict[str, PMPSystem] = field(default_factory=dict)
    # what a direct run of a convex landing is compared with: (LCVX solution, its errors)
    references: dict[str, tuple] = field(default_factory=dict)
    # (caption, base64 PNG) of the report's figures, drawn where the report was solved (a
    # worker process, `detached`); None: draw them from the solutions when needed
    figures: list[tuple[str, str]] | None = None

    def detached(self, figures: list[tuple[str, str]] | None = None) -> ProblemReport:
        """A copy with only what the summary, the JSON record and the page need.

        Each method keeps its status, cost, final time and solve time (no solution, no
        certificate object: the checks carry the verdicts); no phases, PMP systems or
        references. Small and picklable, so a worker process can send it back; ``figures``
        are drawn beforehand from the full report (`crosscheck.report.problem_figures`).
        """
        methods = {
            k: MethodRun(m.name, m.status, m.success, m.cost, m.final_time, m.solve_time)
            for k, m in self.methods.items()
        }
        return ProblemReport(self.problem, self.kind, methods, list(self.checks),
                             solve_time=self.solve_time, check_time=self.check_time,
                             figures=figures)  # fmt: skip

    def pmp(self, phase_name: str, problem: OptimalControlProblem) -> PMPSystem:
        """The PMP system phase ``phase_name`` was certified with (the default one otherwise)."""
        return self.pmp_systems.get(phase_name) or pmp_system(problem)

    @property
    def verdict(self) -> Verdict:
        """FAIL if a check fails or a method did not solve, else the checks' verdict."""
        if not all(m.success for m in self.methods.values()):
            return Verdict.FAIL
        return verdict_of(self.checks)

    @property
    def passed(self) -> bool:
        return self.verdict is Verdict.PASS

    def as_dict(self) -> dict:
        return {
            "problem": self.problem,
            "verdict": self.verdict.value,
            "passed": self.passed,
            "methods": {k: m.summary() for k, m in self.methods.items()},
            "checks": [c.as_dict() for c in self.checks],
        }


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def _fmt(value: float | None, spec: str = ".8g") -> str:
    """A number for a progress line, or "-" for a failed solve's missing value."""
    return "-" if value is None else format(value, spec)


def _direct_runs(problem, names, intervals, progress, guess=None):
    runs = {}
    for name in names:
        if name in SCP_METHODS:
            res, wall = _timed(lambda n=name: _solve_scp(problem, n, intervals, guess))
        else:
            method = DIRECT_METHODS[name](intervals)
            res, wall = _timed(lambda m=method: solve_direct(
                problem, m, initial_guess=guess, options=IpoptOptions(tol=1e-10)))  # fmt: skip
        runs[name] = MethodRun(name, res.status.name, res.success, res.cost, res.final_time,
                               wall, result=res)  # fmt: skip
        extra = f", {res.stats.iterations} iterations" if name in SCP_METHODS else ""
        progress(f"  {name}: {res.status.name}, J = {_fmt(res.cost)}, {wall:.2f} s{extra}")
    return runs


def _solve_scp(problem, name, intervals, guess):
    from guidance.convex import SuccessiveConvexification

    return SuccessiveConvexification(problem, options=SCP_METHODS[name](intervals)).solve(guess)


def direct_run(problem, result, name: str, wall: float = 0.0) -> MethodRun:
    """A `MethodRun` of a direct result with its costate recovered (a start for indirect)."""
    run = MethodRun(name, result.status.name, result.success, result.cost, result.final_time,
                    wall, result=result)  # fmt: skip
    if result.success:
        _recover(problem, run)
    return run


def _recover(problem, run: MethodRun, bang_bang: bool | None = None, pmp=None) -> None:
    """Fill in a direct (or SCP) run's costate trajectory and nu from its multipliers."""
    from crosscheck.scp import is_scp, scp_costate

    recover = scp_costate if is_scp(run.result) else recover_costate
    rec = recover(problem, run.result, bang_bang=bang_bang, pmp=pmp)
    run.trajectory, run.nu, run.recovered = rec.trajectory, rec.nu, rec


def _certify(problem, run: MethodRun, pmp: PMPSystem | None = None) -> None:
    """Attach the PMP certificate to a run; its accuracy record sets every tolerance."""
    if not run.success or run.trajectory is None:
        return
    if run.name == "multi-arc":  # its costate jumps go to the certificate as impulses
        run.certificate = certify_multiarc(problem, run.result, pmp=pmp)
        return
    run.certificate = certify(problem, run.recovered or run.result, pmp=pmp, method=run.name)


def indirect_from_direct(problem, kind, direct: MethodRun | None, progress=lambda s: None):
    """The indirect solution, started from the direct one where a start is needed.

    Returns the run and the PMP system it was solved with (singular controls detected from
    the direct solution's switching functions, never set by hand).
    """
    pmp = pmp_system(problem)
    if kind == "lq":
        res, wall = _timed(lambda: solve_riccati(problem, hold=False, saturate=False))
        run = MethodRun("riccati", res.status.name, res.success, res.predicted_cost,
                        problem.final_time.tf, wall, res.trajectory, np.zeros(0),
                        result=res)  # fmt: skip
    elif kind == "nonlinear":
        res, wall = _timed(lambda: solve_collocation(problem, initial_guess=direct.trajectory))
        run = MethodRun("collocation", res.status.name, res.success, res.cost, res.final_time,
                        wall, res.trajectory, res.nu, result=res)  # fmt: skip
    elif kind == "multi-arc":  # singular / state-constrained: arcs read off the duals
        (_, res), wall = _timed(lambda: solve_indirect_from_direct(problem, direct.result))
        run = MethodRun("multi-arc", res.status.name, res.success, res.cost, res.final_time,
                        wall, res.trajectory, res.nu, result=res)  # fmt: skip
    else:  # bang-bang or a free-time phase: shooting from the direct duals
        tr = direct.trajectory
        singular = pmp.singular_channels(tr.t, tr.x, tr.costate, tol=1e-6)
        singular_controls = {ch: float(np.median(tr.u[ch])) for ch in singular}
        if singular_controls:
            pmp = PMPSystem(problem, singular_controls=singular_controls)
        res, wall = _timed(lambda: solve_shooting(
            problem, initial_costate=tr.costate[:, 0], nu=direct.nu,
            tf=direct.final_time if problem.final_time.is_free else None,
            singular_controls=singular_controls or None, starts=1))  # fmt: skip
        run = MethodRun("shooting", res.status.name, res.success, res.cost, res.final_time,
                        wall, res.trajectory, res.nu, result=res)  # fmt: skip
    progress(f"  {run.name}: {run.status}, J = {_fmt(run.cost)}, {run.solve_time:.2f} s")
    return run, pmp


def direct_checks(problem, run: MethodRun, indirect: MethodRun, pmp=None, prefix="") -> list:
    """Every check of one direct run: its certificate, and its comparison with ``indirect``.

    The tolerances come from the runs' measured errors (see `crosscheck.certify` and
    `crosscheck.compare`), so a run whose recovered costate is replaced (as the corruption
    tests do) is judged by the same tolerances as the original.
    """
    if not run.success:
        return [Check(prefix + "solved", run.name, 1.0, 0.0, "the solve must succeed",
                      run.status)]  # fmt: skip
    cert = certify(problem, run.recovered, pmp=pmp, method=run.name)
    run.certificate = cert
    checks = [c.renamed(prefix) for c in cert.checks]
    if indirect.success and indirect.name == "multi-arc":  # a costate with jumps, by arcs
        checks += compare_multiarc(problem, indirect.result, run.recovered, pmp=pmp,
                                   prefix=prefix, label=run.name)  # fmt: skip
    elif indirect.success:
        checks += compare(problem, indirect.result, run.recovered, pmp=pmp, prefix=prefix,
                          label=run.name)  # fmt: skip
    if indirect.success:
        if getattr(indirect.result, "junctions", ()):
            first = run.first if run.first is not None else run.result
            checks.append(jump_check(problem, indirect.result, first, prefix=prefix,
                                     label=run.name))  # fmt: skip
    return checks


def _on_junctions(problem, runs: dict[str, MethodRun], progress) -> dict[str, MethodRun]:
    """Each direct run re-solved with a mesh node at every junction it shows (same N).

    Arcs with a singular or boundary control meet at junctions the uniform mesh cuts through;
    the re-solve (`crosscheck.arcs.solve_direct_on_arcs`) is the direct method's own mesh
    refinement, from its own first solve: nothing indirect enters it.
    """
    out = {}
    for name, run in runs.items():
        res, wall = _timed(lambda r=run: solve_direct_on_arcs(
            problem, r.result, options=IpoptOptions(tol=1e-10)))  # fmt: skip
        out[name] = MethodRun(name, res.status.name, res.success, res.cost, res.final_time,
                              run.solve_time + wall, result=res, first=run.result)  # fmt: skip
        bp = getattr(res.transcription.method, "breakpoints", ()) if res.transcription else ()
        progress(f"  {name} on its junctions {tuple(round(b, 4) for b in bp)}: "
                 f"{res.status.name}, J = {_fmt(res.cost)}, {wall:.2f} s")  # fmt: skip
    return out


def _certificate_checks(runs: dict[str, MethodRun], prefix="") -> list[Check]:
    out = []
    for run in runs.values():
        if run.certificate is not None:
            out += [c.renamed(prefix) for c in run.certificate.checks]
        elif not run.success:
            out.append(Check(prefix + "solved", run.name, 1.0, 0.0, "the solve must succeed",
                             run.status))  # fmt: skip
    return out


def _solve_single(problem, kind, names, intervals, progress, prefix=""):
    """Solve one phase every way; returns (runs, checks, time spent checking, pmp)."""
    direct = _direct_runs(problem, names, intervals, progress)
    if kind == "multi-arc":
        direct = _on_junctions(problem, direct, progress)
    t0 = time.perf_counter()
    for run in direct.values():
        if run.success:
            _recover(problem, run)
    check_time = time.perf_counter() - t0
    start = next((r for r in direct.values() if r.success), None)
    if start is None and kind != "lq":
        fail = Check(prefix + "solved", "direct", 1.0, 0.0, "a direct solve must succeed",
                     "no direct solution")  # fmt: skip
        return direct, [fail], 0.0, pmp_system(problem)
    indirect, pmp = indirect_from_direct(problem, kind, start, progress)
    runs = {indirect.name: indirect, **direct}
    t0 = time.perf_counter()
    _certify(problem, indirect, pmp)
    checks = _certificate_checks({indirect.name: indirect}, prefix)
    for run in direct.values():
        checks += direct_checks(problem, run, indirect, pmp, prefix)
    return runs, checks, check_time + time.perf_counter() - t0, pmp


def crosscheck_problem(
    name: str,
    *,
    methods: tuple[str, ...] = DEFAULT_DIRECT,
    intervals: int | None = None,
    progress: Callable[[str], None] = lambda s: None,
    problem=None,
) -> ProblemReport:
    """Solve ``name`` from the catalogue every way and return the report.

    ``problem`` replaces the entry's own problem with a variant of it (same kind, e.g. its
    data dispersed by a campaign); default ``entry.build()``. ``intervals`` is the mesh of
    every transcription; default the entry's own (`catalogue.CatalogueEntry.intervals`), else
    ``INTERVALS``.
    """
    entry = catalogue.entry(name)
    problem = entry.build() if problem is None else problem
    if intervals is None:
        intervals = entry.intervals or INTERVALS
    if entry.kind == "convex":
        return _crosscheck_convex(name, problem, methods, intervals, progress)
    report = ProblemReport(name, entry.kind)
    start = time.perf_counter()
    check_time = 0.0
    if isinstance(problem, MultiPhaseProblem):
        x0 = problem.phases[0].initial_state
        total = {}
        for k, phase in enumerate(problem.phases):
            phase = phase.with_initial_state(x0)
            kind = "bang-bang" if pmp_system(phase).structure.affine_channels else "free-time"
            progress(f" phase {k} ({phase.name})")
            runs, checks, spent, pmp = _solve_single(phase, kind, methods, intervals, progress,
                                                     f"phase{k}.")  # fmt: skip
            check_time += spent
            report.pmp_systems[phase.name] = pmp
            report.phases.append((phase.name, phase, runs))
            report.checks += checks
            for mname, run in runs.items():
                agg = total.setdefault(mname, [])
                agg.append(run)
            ref = runs.get("shooting") or next(iter(runs.values()))
            if ref.trajectory is None:
                break
            x0 = ref.trajectory.x[:, -1]
        for mname, parts in total.items():
            ok = all(p.success for p in parts) and len(parts) == len(problem.phases)
            report.methods[mname] = MethodRun(
                mname, "SOLVED" if ok else parts[-1].status, ok,
                sum(p.cost for p in parts if p.cost is not None),
                sum(p.final_time for p in parts if p.final_time is not None),
                sum(p.solve_time for p in parts),
            )  # fmt: skip
    else:
        report.methods, report.checks, check_time, pmp = _solve_single(
            problem, entry.kind, methods, intervals, progress
        )
        report.pmp_systems[problem.name] = pmp
        report.phases.append((problem.name, problem, report.methods))
    report.check_time = check_time
    report.solve_time = time.perf_counter() - start - check_time
    return report


def _socp_solution(problem, lc, socp, pmp, ocp):
    """A stand-in result of an LCVX solve for `compare` and its measured errors.

    The LCVX solve is repeated on half the intervals at the same tf; its Richardson
    differences (first order: a held control and discrete duals) are its measured errors, and
    the coarse solution's PMP residuals are the reference of its certificate.
    """
    from dataclasses import replace

    from crosscheck.certificate import Reference
    from crosscheck.comparison import SolutionErrors, costate_gap, solution_jumps, switching_times
    from crosscheck.convex import p4_bound_restriction, socp_costate
    from crosscheck.measure import richardson
    from crosscheck.residuals import pmp_residuals
    from guidance.convex import solve_lcvx

    acc = lc.accuracy
    wet = problem.vehicle.wet_mass
    solution = SimpleNamespace(trajectory=socp, cost=lc.fuel - wet, final_time=lc.final_time,
                               accuracy=acc)  # fmt: skip
    coarse_pb = replace(problem, intervals=problem.intervals // 2, final_time=lc.final_time)
    lc_c = solve_lcvx(coarse_pb)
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


def _crosscheck_convex(name, problem, methods, intervals, progress) -> ProblemReport:
    """Convex landing: LCVX against the NLP of the same problem, costates from the SOCP duals.

    The SOCP solution (tf searched) fixes tf; `to_ocp(tf)` goes through the transcriptions
    from the LCVX trajectory; every solution is certified with the annulus minimiser, and the
    max-min-max thrust structure is read off both costates. The glide slope touches the
    trajectory: `crosscheck.convex.multiarc_run` solves the problem indirectly with it (the
    touch point's jump multiplier an unknown, the arcs read off the direct solutions), against
    LCVX and the direct impulses; smoothed shooting runs on the same problem without the glide
    slope, against LCVX on that problem (the "(no glide slope)" rows).
    """
    from dataclasses import replace

    from crosscheck.convex import multiarc_run, shoot_from_socp, socp_costate, thrust_switches
    from guidance.convex import solve_lcvx

    report = ProblemReport(name, "convex")
    wet = problem.vehicle.wet_mass
    lc, wall = _timed(lambda: solve_lcvx(problem))
    progress(f"  lcvx: {lc.status.name}, fuel {_fmt(lc.fuel)} kg, tf {_fmt(lc.final_time)} s, "
             f"{wall:.2f} s")  # fmt: skip
    report.methods["lcvx"] = lc_run = MethodRun("lcvx", lc.status.name, lc.success, lc.fuel,
                                                lc.final_time, wall, result=lc)  # fmt: skip
    if not lc.success:
        report.checks.append(Check("solved", "lcvx", 1.0, 0.0, "the solve must succeed",
                                   lc.message))  # fmt: skip
        return report
    ocp = problem.to_ocp(lc.final_time)
    direct = _direct_runs(ocp, methods, intervals, progress, guess=lc.trajectory)
    for run in direct.values():
        run.cost = None if run.cost is None else wet + run.cost  # fuel = m_wet - m(tf)
        report.methods[run.name] = run

    variant = replace(problem, glide_slope_deg=None)
    lc2, wall2 = _timed(lambda: solve_lcvx(variant))
    t0 = time.perf_counter()
    socp2 = socp_costate(variant, lc2) if lc2.success else None
    check_time = time.perf_counter() - t0
    shot = None
    checks: list[Check] = []
    if socp2 is None:
        # the glide-slope-free leg is part of the plan: its failure is a failing check
        checks.append(Check("solved", "lcvx (no glide slope)", 1.0, 0.0,
                            "the solve must succeed", lc2.message))  # fmt: skip
    else:
        ocp2 = variant.to_ocp(lc2.final_time)
        (res, eps, prev), wall3 = _timed(lambda: shoot_from_socp(variant, ocp2, socp2))
        shot = MethodRun("shooting (no glide slope)", res.status.name, res.success,
                         None if res.cost is None else wet + res.cost, res.final_time,
                         wall3, res.trajectory, res.nu, result=res)  # fmt: skip
        report.methods["lcvx (no glide slope)"] = MethodRun(
            "lcvx (no glide slope)", lc2.status.name, lc2.success, lc2.fuel, lc2.final_time,
            wall2, socp2, result=lc2)  # fmt: skip
        report.methods[shot.name] = shot
        progress(f"  {shot.name}: {shot.status}, fuel {_fmt(shot.cost)} kg "
                 f"(smoothing to {eps:g})")  # fmt: skip

    t0 = time.perf_counter()
    pmp = PMPSystem(ocp, minimiser=problem.thrust_minimiser())
    # The SOCP is first order (a held control, costates from discrete duals): on the problem's
    # own mesh its costate equation is met to a few per cent, above the ceiling. It is
    # certified on a finer mesh at the tf it found, against the same solve on half that mesh.
    fine_pb = replace(problem, intervals=LCVX_CERT_INTERVALS, final_time=lc.final_time)
    lc_fine = solve_lcvx(fine_pb)
    if not lc_fine.success:
        report.checks.append(Check("solved", f"lcvx ({LCVX_CERT_INTERVALS} intervals)", 1.0, 0.0,
                                   "the solve must succeed", lc_fine.message))  # fmt: skip
        return report
    socp = socp_costate(fine_pb, lc_fine)
    lc_run.trajectory = socp
    lcvx, lcvx_errors, ref = _socp_solution(fine_pb, lc_fine, socp, pmp, ocp)
    lc_run.certificate = certify(ocp, socp, accuracy=lc_fine.accuracy, pmp=pmp, reference=ref,
                                 method="lcvx")  # fmt: skip
    checks += _certificate_checks({"lcvx": lc_run})
    times_socp, pattern_socp = thrust_switches(problem, socp)
    checks.append(
        Check(
            "thrust_structure",
            "lcvx",
            0.0 if pattern_socp == "max-min-max" else 1.0,
            0.0,
            "exact: the pattern must match",
            f"{pattern_socp} (A&P: max-min-max)",
        )
    )
    for run in direct.values():
        if not run.success:
            checks.append(Check("solved", run.name, 1.0, 0.0, "the solve must succeed",
                                run.status))  # fmt: skip
            continue
        _recover(ocp, run, bang_bang=True, pmp=pmp)  # the thrust magnitude is bang-bang
        checks += convex_direct_checks(problem, ocp, run, lcvx, lcvx_errors, pmp)
    arc_run, arc_checks = multiarc_run(problem, ocp, direct, lcvx, lcvx_errors, pmp, progress)
    checks += arc_checks
    if arc_run is not None:
        report.methods[arc_run.name] = arc_run
    if shot is not None:
        if shot.success:
            pmp2 = PMPSystem(ocp2, minimiser=variant.thrust_minimiser())
            fine2 = replace(variant, intervals=LCVX_VARIANT_INTERVALS, final_time=lc2.final_time)
            lc2_fine = solve_lcvx(fine2)
            socp2_fine = socp_costate(fine2, lc2_fine) if lc2_fine.success else socp2
            lcvx2, errors2, _ = _socp_solution(fine2, lc2_fine if lc2_fine.success else lc2,
                                               socp2_fine, pmp2, ocp2)  # fmt: skip
            for c in compare(ocp2, lcvx2, shot.result, pmp=pmp2, errors_a=errors2,
                             errors_b=_smoothing_errors(shot.result, prev),
                             label=shot.name):  # fmt: skip
                if c.name in ("cost_gap", "costate_error"):
                    checks.append(
                        Check(
                            c.name,
                            c.method,
                            c.value,
                            c.tolerance,
                            c.tolerance_source,
                            c.detail + ", without glide slope",
                        )
                    )
        else:
            checks.append(Check("solved", shot.name, 1.0, 0.0, "the solve must succeed",
                                shot.status))  # fmt: skip
    report.checks = checks
    report.pmp_systems[name] = pmp
    report.references[name] = (lcvx, lcvx_errors)
    report.phases.append((name, ocp, {k: v for k, v in report.methods.items()
                                      if k in ("lcvx", "multi-arc", *direct)}))  # fmt: skip
    report.check_time = check_time + time.perf_counter() - t0
    report.solve_time = (wall + wall2 + sum(r.solve_time for r in direct.values())
                         + (shot.solve_time if shot else 0.0))  # fmt: skip
    return report


def _smoothing_errors(last, previous):
    """Measured errors of a smoothed shooting solution: its integration and residual errors
    plus the change over the last smoothing step (the smoothing is O(eps), eps cut 3x a step,
    so the change bounds what the last eps leaves)."""
    from crosscheck.certificate import SAFETY
    from crosscheck.comparison import SolutionErrors, costate_gap, relative_gap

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
    from crosscheck.convex import thrust_switches

    cert = certify(ocp, run.recovered, pmp=pmp, method=run.name)
    run.certificate = cert
    checks = list(cert.checks)
    checks += compare(ocp, lcvx, run.recovered, pmp=pmp, errors_a=lcvx_errors, label=run.name)
    _, pattern_socp = thrust_switches(problem, lcvx.trajectory)
    _, pattern = thrust_switches(problem, run.recovered.trajectory)
    checks.append(
        Check(
            "thrust_structure",
            run.name,
            0.0 if pattern == pattern_socp else 1.0,
            0.0,
            "exact: the pattern must match",
            f"{pattern} vs lcvx {pattern_socp}",
        )
    )
    return checks
