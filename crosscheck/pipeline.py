"""Solve one problem directly and indirectly, and certify each answer by the other.

The direct transcriptions run first; the indirect method is then started from the direct
solution's recovered costate (and nu, tf, switching structure), so that no costate is ever
guessed by hand; LQ problems use the Riccati sweep, which needs no start. Every solution that
carries a costate gets a PMP certificate, and every direct solution is compared with the
indirect one (cost gap, costate error, final time). `crosscheck_ocp` does all of it for any
`OptimalControlProblem` or `MultiPhaseProblem`; `crosscheck.landing.crosscheck_landing` does it
for a convex powered-descent problem (LCVX against the NLP).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from crosscheck._checked import costate_of
from crosscheck.arcs import (
    certify_multiarc,
    jump_check,
    solve_direct_on_arcs,
    solve_indirect_from_direct,
)
from crosscheck.boundary_arcs import compare_on_free_arcs
from crosscheck.certificate import Certificate, Check, Verdict, certify, verdict_of
from crosscheck.comparison import compare
from crosscheck.costate import recover_costate
from crosscheck.registry import INTERVALS, METHODS, Kind, kind_of
from guidance.direct import CONTROLS, IpoptOptions
from indirect.collocation import solve_collocation
from indirect.multiarc import MultiArcResult
from indirect.pmp import PMPSystem, pmp_system
from indirect.riccati import solve_riccati
from indirect.shooting import solve_shooting
from ocp.errors import ProblemDefinitionError
from ocp.problem import MultiPhaseProblem, OptimalControlProblem
from ocp.tolerances import SINGULAR_DIRECT
from ocp.trajectory import Trajectory

__all__ = [
    "DEFAULT_DIRECT",
    "MethodRun",
    "ProblemReport",
    "crosscheck_ocp",
    "direct_checks",
    "direct_run",
    "indirect_from_direct",
]

# The direct methods a crosscheck runs by default, by name in `crosscheck.registry.METHODS`;
# successive convexification (``scvx`` / ``ptr``) is opt-in: FOH on the same mesh, from the
# straight line or, for a convex landing, from the LCVX trajectory as the transcriptions are,
# certified and compared like a transcription, its costate from the last subproblem's duals.
DEFAULT_DIRECT = ("hermite-simpson", "radau")
# IPOPT's tolerance of every crosschecked NLP (the certificate's floors scale with it)
SOLVER_TOLERANCE = 1e-10


@dataclass
class MethodRun:
    """One method's solution of one problem (or of one phase).

    Parameters
    ----------
    name : str
        The method's name (`crosscheck.registry.METHODS`; ``"multi-arc"`` for the arc-by-arc
        indirect solve).
    status : str
        The result's `ocp.Status` name.
    success : bool
        Whether it solved.
    cost : float or None
        Its cost (the fuel [kg] of a convex landing); None when it did not solve.
    final_time : float or None
        Its final time [s].
    solve_time : float
        Wall time of the solve [s].
    trajectory : Trajectory, optional
        The solution with its costate (recovered for a direct run).
    nu : ndarray, optional
        Terminal-manifold multipliers.
    certificate : Certificate, optional
        Its PMP certificate, once certified.
    result : object, optional
        The solver's own result (DirectResult, ShootingResult, ..., ScpResult).
    recovered : RecoveredCostate, optional
        A direct run's costate recovered from its multipliers.
    first : object, optional
        The uniform-mesh solve a junction-aligned run was re-solved from.
    """

    name: str
    status: str
    success: bool
    cost: float | None
    final_time: float | None
    solve_time: float
    trajectory: Trajectory | None = None
    nu: np.ndarray | None = None
    certificate: Certificate | None = None
    # the solver's own result (DirectResult, ShootingResult, CollocationResult, RiccatiResult,
    # MultiArcResult, LCVX or SCP result: each method's type, read by attribute)
    result: Any = None
    # its costate recovered from the multipliers (a direct or SCP run: RecoveredCostate)
    recovered: Any = None
    # the first (uniform-mesh) solve a junction-aligned run was re-solved from
    first: Any = None

    def summary(self) -> dict:
        """The run's JSON record.

        Returns
        -------
        dict
            ``status``, ``cost``, ``final_time`` and ``solve_time``.
        """
        return {
            "status": self.status,
            "cost": self.cost,
            "final_time": self.final_time,
            "solve_time": self.solve_time,
        }


@dataclass
class ProblemReport:
    """Everything the crosscheck found for one problem.

    Parameters
    ----------
    problem : str
        The problem's (report's) name.
    kind : crosscheck.Kind
        How it was certified.
    methods : dict of str to MethodRun
        Every run by method name (a multi-phase problem's summed over phases).
    checks : list of Check
        Every check: certificates and comparisons.
    phases : list of (str, OptimalControlProblem, dict)
        Each phase's name, problem and runs (one entry for a single-phase problem).
    solve_time, check_time : float
        Wall time solving and certifying [s].
    pmp_systems : dict of str to PMPSystem
        The PMP system each phase was certified with, by phase name.
    references : dict
        What a convex landing's direct runs are compared with: (LCVX solution, its errors).
    figures : list of (str, str), optional
        (caption, base64 PNG) drawn where the report was solved; None: drawn when needed.
    """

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
        are drawn beforehand from the full report (by the application's report).

        Parameters
        ----------
        figures : list of (str, str), optional
            The report's figures, drawn from this full report beforehand.

        Returns
        -------
        ProblemReport
            The detached copy.
        """
        methods = {
            k: MethodRun(m.name, m.status, m.success, m.cost, m.final_time, m.solve_time)
            for k, m in self.methods.items()
        }
        return ProblemReport(self.problem, self.kind, methods, list(self.checks),
                             solve_time=self.solve_time, check_time=self.check_time,
                             figures=figures)  # fmt: skip

    def pmp(self, phase_name: str, problem: OptimalControlProblem) -> PMPSystem:
        """The PMP system a phase was certified with.

        Parameters
        ----------
        phase_name : str
            The phase's name (``problem.name`` for a single-phase problem).
        problem : OptimalControlProblem
            The phase, whose default PMP system is returned when none was recorded.

        Returns
        -------
        PMPSystem
            The recorded system, else ``pmp_system(problem)``.
        """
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
        """The report's JSON record (``lander crosscheck --json``).

        Returns
        -------
        dict
            ``problem``, ``verdict``, ``passed``, ``methods`` (each run's `MethodRun.summary`)
            and ``checks`` (each check's record).
        """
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


def _direct_runs(problem, names, intervals, progress, guess=None, control="free"):
    runs = {}
    for name in names:
        method = METHODS[name]
        options = method.options(tol=SOLVER_TOLERANCE)
        res, wall = _timed(lambda m=method, o=options: m.solve(
            problem, guess=guess, options=o, intervals=intervals, control=control))  # fmt: skip
        runs[name] = MethodRun(name, res.status.name, res.success, res.cost, res.final_time,
                               wall, result=res)  # fmt: skip
        progress(f"  {name}: {res.status.name}, J = {_fmt(res.cost)}, {wall:.2f} s"
                 f"{method.note(res)}")  # fmt: skip
    return runs


def direct_run(problem, result, name: str, wall: float = 0.0) -> MethodRun:
    """A `MethodRun` of a direct result with its costate recovered (a start for indirect)."""
    run = MethodRun(name, result.status.name, result.success, result.cost, result.final_time,
                    wall, result=result)  # fmt: skip
    if result.success:
        _recover(problem, run)
    return run


def _recover(problem, run: MethodRun, bang_bang: bool | None = None, pmp=None) -> None:
    """Fill in a direct (or SCP) run's costate trajectory and nu from its multipliers."""
    rec = recover_costate(problem, run.result, bang_bang=bang_bang, pmp=pmp)
    run.trajectory, run.nu, run.recovered = rec.trajectory, rec.nu, rec


def _certify(problem, run: MethodRun, pmp: PMPSystem | None = None) -> None:
    """Attach the PMP certificate to a run; its accuracy record sets every tolerance."""
    if not run.success or run.trajectory is None:
        return
    if isinstance(run.result, MultiArcResult):  # its costate jumps go to the certificate
        run.certificate = certify_multiarc(problem, run.result, pmp=pmp)
        return
    run.certificate = certify(problem, run.recovered or run.result, pmp=pmp, method=run.name)


def indirect_from_direct(problem, kind, direct: MethodRun | None, progress=lambda s: None):
    """The indirect solution, started from the direct one where a start is needed.

    Returns the run and the PMP system it was solved with (singular controls detected from
    the direct solution's switching functions, never set by hand). ``kind`` is a `Kind`
    (or its value): LQ, NONLINEAR, MULTI_ARC, or shooting for BANG_BANG and FREE_TIME.
    """
    kind = kind_of(kind)
    pmp = pmp_system(problem)
    if kind is Kind.LQ:
        res, wall = _timed(lambda: solve_riccati(problem, hold=False, saturate=False))
        run = MethodRun("riccati", res.status.name, res.success, res.predicted_cost,
                        problem.final_time.tf, wall, res.trajectory, np.zeros(0),
                        result=res)  # fmt: skip
        progress(f"  {run.name}: {run.status}, J = {_fmt(run.cost)}, {run.solve_time:.2f} s")
        return run, pmp
    if direct is None or direct.trajectory is None:
        raise ProblemDefinitionError("direct", f"a solved direct run to start {kind!r} from",
                                     None if direct is None else direct.status)  # fmt: skip
    start: MethodRun = direct
    tr: Trajectory = direct.trajectory
    if kind is Kind.NONLINEAR:
        res, wall = _timed(lambda: solve_collocation(problem, guess=tr))
        name = "collocation"
    elif kind is Kind.MULTI_ARC:  # singular / state-constrained: arcs read off the duals
        (_, res), wall = _timed(lambda: solve_indirect_from_direct(problem, start.result))
        name = "multi-arc"
    else:  # bang-bang or a free-time phase: shooting from the direct duals
        lam = costate_of(tr, "direct.trajectory")
        singular = pmp.singular_channels(tr.t, tr.x, lam, tol=SINGULAR_DIRECT)
        singular_controls = {ch: float(np.median(tr.u[ch])) for ch in singular}
        if singular_controls:
            pmp = PMPSystem(problem, singular_controls=singular_controls)
        res, wall = _timed(lambda: solve_shooting(
            problem, initial_costate=lam[:, 0], nu=start.nu,
            tf=start.final_time if problem.final_time.is_free else None,
            singular_controls=singular_controls or None, starts=1))  # fmt: skip
        name = "shooting"
    run = MethodRun(name, res.status.name, res.success, res.cost, res.final_time, wall,
                    res.trajectory, res.nu, result=res)  # fmt: skip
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
    if indirect.success and isinstance(indirect.result, MultiArcResult):  # jumps: by arcs
        checks += compare_on_free_arcs(problem, indirect.result, run.recovered, pmp=pmp,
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


def _solve_single(problem, kind, names, intervals, progress, prefix="", control="free"):
    """Solve one phase every way; returns (runs, checks, time spent checking, pmp)."""
    kind = kind_of(kind)
    direct = _direct_runs(problem, names, intervals, progress, control=control)
    if kind is Kind.MULTI_ARC:
        direct = _on_junctions(problem, direct, progress)
    t0 = time.perf_counter()
    for run in direct.values():
        if run.success:
            _recover(problem, run)
    check_time = time.perf_counter() - t0
    start = next((r for r in direct.values() if r.success), None)
    if start is None and kind is not Kind.LQ:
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


def crosscheck_ocp(
    problem: OptimalControlProblem | MultiPhaseProblem,
    kind: Kind | str,
    *,
    name: str | None = None,
    methods: tuple[str, ...] = DEFAULT_DIRECT,
    intervals: int = INTERVALS,
    progress: Callable[[str], None] = lambda s: None,
    control: str = "free",
) -> ProblemReport:
    """Solve ``problem`` directly and indirectly, certify every solution, compare them.

    Parameters
    ----------
    problem : OptimalControlProblem or MultiPhaseProblem
        Any problem the vocabulary states; a multi-phase problem is solved phase by phase,
        each phase from the indirect solution's end state of the one before.
    kind : Kind or str
        Which indirect method certifies the direct ones (`crosscheck.Kind`, or its value):
        ``"lq"`` (Riccati sweep, no start needed), ``"nonlinear"`` (collocation from the
        direct trajectory), ``"multi-arc"`` (singular or state-constrained arcs read off the
        direct duals), ``"bang-bang"`` or ``"free-time"`` (shooting from the direct costate).
        For a multi-phase problem it is only the report's label (``"mission"``): its phases
        are shot (bang-bang when a control enters H affinely, else free-time).
    name : str, optional
        The report's name; default ``problem.name``.
    methods : tuple of str
        Names of direct methods in `crosscheck.registry.METHODS` (built-in or registered by
        the user): ``METHODS.crosscheckable()``.
    intervals : int
        The mesh of every transcription.
    progress : callable
        Called with one line per solve (for stderr).
    control : str
        The control representation of the transcriptions that have one
        (`guidance.direct.HermiteSimpson.control`, `~guidance.direct.Radau.control`):
        ``"free"`` (default) or ``"linear"`` (continuous piecewise linear, for singular arcs).

    Returns
    -------
    ProblemReport
        The runs by method name, every check (certificate and comparison), solve and check
        times; its ``verdict`` is FAIL if a method did not solve, else the checks' verdict.

    Examples
    --------
    The scalar LQ problem ``min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2``,
    ``dx/dt = 0.7 x + 1.3 u``, ``x(0) = 1.5``, whose optimum is known in closed form (the
    scalar Riccati equation solved by separation of variables, as in
    ``tests/indirect/test_riccati.py``): ``V(0, x0) = S(0) x0^2 = 2.258418`` and
    ``p(0) = 2 S(0) x0 = 3.011224``.
    Certified by its Riccati sweep and solved by both default transcriptions on 20 intervals:

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from crosscheck import crosscheck_ocp
    >>> report = crosscheck_ocp(problem, "lq", intervals=20)
    >>> print(report.verdict.name, list(report.methods))
    PASS ['riccati', 'hermite-simpson', 'radau']
    >>> print(f"{report.methods['radau'].cost:.6f}")
    2.258417
    """
    kind = kind_of(kind)
    if kind not in _INDIRECT_KINDS and not isinstance(problem, MultiPhaseProblem):
        raise ProblemDefinitionError("kind", f"one of {', '.join(_INDIRECT_KINDS)}", kind)
    known = METHODS.crosscheckable()
    unknown = [m for m in methods if m not in known]
    if unknown:
        raise ProblemDefinitionError("methods", f"names among {', '.join(known)}",
                                     ", ".join(unknown))  # fmt: skip
    if control not in CONTROLS:
        raise ProblemDefinitionError("control", " or ".join(map(repr, CONTROLS)), control)
    report = ProblemReport(name or problem.name, kind)
    start = time.perf_counter()
    if isinstance(problem, MultiPhaseProblem):
        check_time = _crosscheck_phases(report, problem, methods, intervals, progress, control)
    else:
        report.methods, report.checks, check_time, pmp = _solve_single(
            problem, kind, methods, intervals, progress, control=control
        )
        report.pmp_systems[problem.name] = pmp
        report.phases.append((problem.name, problem, report.methods))
    report.check_time = check_time
    report.solve_time = time.perf_counter() - start - check_time
    return report


# the kinds a single-phase problem is certified as (MISSION and CONVEX label the other entries)
_INDIRECT_KINDS = (Kind.LQ, Kind.NONLINEAR, Kind.MULTI_ARC, Kind.BANG_BANG, Kind.FREE_TIME)


def _crosscheck_phases(report, problem: MultiPhaseProblem, methods, intervals, progress,
                       control="free"):  # fmt: skip
    """Each phase crosschecked in turn into ``report``; returns the time spent checking."""
    x0 = problem.phases[0].initial_state
    total: dict[str, list[MethodRun]] = {}
    check_time = 0.0
    for k, phase in enumerate(problem.phases):
        phase = phase.with_initial_state(x0)
        kind = Kind.BANG_BANG if pmp_system(phase).structure.affine_channels else Kind.FREE_TIME
        progress(f" phase {k} ({phase.name})")
        runs, checks, spent, pmp = _solve_single(phase, kind, methods, intervals, progress,
                                                 f"phase{k}.", control)  # fmt: skip
        check_time += spent
        report.pmp_systems[phase.name] = pmp
        report.phases.append((phase.name, phase, runs))
        report.checks += checks
        for mname, run in runs.items():
            total.setdefault(mname, []).append(run)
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
    return check_time
