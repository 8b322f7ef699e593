"""The README main job in this (fresh) process, with the solvers' own times written out.

``python benchmarks/_main_job.py OUT.json lander-arguments...`` runs
``lander crosscheck ...`` through `lander.cli.main` -- the very code path of the
``lander`` console script -- and only *observes* it: `lander.runner.crosscheck_problem` and
`problem_figures` are wrapped to collect the reports and time the figures, and
``nlpsol`` is wrapped to count IPOPT solver creations. With ``--jobs N`` the problems are
solved in forked workers, which inherit these wrappers and send their counts back on each
report. At exit it writes a JSON object:

- ``solver_s``: the sum of the solvers' self-reported solve times over *every* solver call of
  the run (the issue's denominator), observed where each solver returns: IPOPT's
  ``t_wall_total`` after every call of every ``nlpsol`` instance (the reported methods, their
  fallback attempts, the N/2 re-solves of the measured errors, the pointwise-minimality NLPs),
  Clarabel's ``solve_time`` after every ``cvxpy.Problem.solve`` (each SOCP of every tf search,
  the certification meshes and their N/2 solves), and the indirect solves' own times
  (``solve_bvp``, Newton shooting -- every smoothing step --, the multi-arc Newton, the
  Riccati sweep; outermost call only, builds excluded where the solver reports them apart);
- ``solver_s_reported``: the same sum over the reported methods' results only (what this
  script counted before: it left out every solve made to certify or compare);
- ``solver_s_by``: ``solver_s`` by solver (ipopt, clarabel, indirect);
- ``figures_s``: the figures' part of this process's wall time: in a serial run the time it
  waited for the forked children drawing them (`lander.cli._drawer`) or drew them itself,
  under ``--jobs N`` the workers' time in `lander.report.problem_figures`;
  ``figures_drawn_s``: the time spent drawing them, wherever it was spent;
- ``nlpsol_calls``: IPOPT solvers created, and ``nlpsol_s`` the time spent creating them;
- ``imports_s``: time from interpreter start to the command's first line of work;
- ``children_maxrss_mb``: the largest peak resident memory of a worker process;
- ``workers``: the worker processes the command chose (1: every problem solved in this one);
- ``solve_s``, ``check_s``: the reports' solving and certifying-and-comparing times (the
  command's own split), and ``check_solver_s`` the solver time of the solves made only to
  certify (`_observe_certification`);
- ``exit_code``.

The wall time of the whole process is measured by the caller (``bench_main_job.py``).
"""

from __future__ import annotations

import functools
import json
import sys
import time
from pathlib import Path

T_START = time.perf_counter()
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the sources, as run.py


def _solver_time(result) -> float:
    stats = getattr(result, "stats", None)
    if stats is None:
        return 0.0
    extra = stats.extra or {}
    if stats.backend == "clarabel":  # every SOCP of the tf search, not only the last
        return float(extra.get("solver_time_total", stats.solver_time or 0.0))
    if stats.solver_time is not None:
        return float(stats.solver_time)
    return float(stats.wall_time)


def _runs(report):
    seen = {}
    for run in report.methods.values():
        seen[id(run)] = run
    for _, _, runs in report.phases:
        for run in runs.values():
            seen[id(run)] = run
    return [r for r in seen.values() if r.result is not None]


def _observe_ipopt(ca, spent: dict) -> None:
    """Count ``nlpsol`` builds, and add IPOPT's ``t_wall_total`` after each solver call."""
    nlpsol = ca.nlpsol
    solvers: dict[int, object] = {}  # id -> solver (kept alive, so an id is never reused)

    def counted(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            solver = nlpsol(*args, **kwargs)
        finally:
            spent["nlpsol_calls"] += 1
            spent["nlpsol_s"] += time.perf_counter() - t0
        solvers[id(solver)] = solver
        return solver

    call = ca.Function.__call__

    def observed(self, *args, **kwargs):
        out = call(self, *args, **kwargs)
        if id(self) in solvers:
            spent["ipopt"] += float(self.stats().get("t_wall_total", 0.0))
        return out

    ca.nlpsol = counted
    ca.Function.__call__ = observed


def _observe_clarabel(spent: dict) -> None:
    """Add CVXPY's record of Clarabel's own ``solve_time`` after every conic solve."""
    import cvxpy as cp

    solve = cp.Problem.solve

    def observed(self, *args, **kwargs):
        out = solve(self, *args, **kwargs)
        stats = self.solver_stats
        if stats is not None and stats.solve_time is not None:
            spent["clarabel"] += float(stats.solve_time)
        return out

    cp.Problem.solve = observed


def _observe_indirect(spent: dict) -> None:
    """Add each indirect solve's own time (`_solver_time`), outermost call only."""
    import indirect
    from indirect import collocation, multiarc, riccati, shooting

    depth = [0]

    def wrap(fn):
        def observed(*args, **kwargs):
            depth[0] += 1
            try:
                out = fn(*args, **kwargs)
            finally:
                depth[0] -= 1
            if depth[0] == 0:
                spent["indirect"] += _solver_time(out)
            return out

        return observed

    shooting.ShootingSolver.solve = wrap(shooting.ShootingSolver.solve)
    collocation.CollocationSolver.solve = wrap(collocation.CollocationSolver.solve)
    # module-level functions: patched before `crosscheck` imports them by name
    for module, name in ((riccati, "solve_riccati"), (multiarc, "solve_multiarc")):
        setattr(module, name, wrap(getattr(module, name)))
        setattr(indirect, name, getattr(module, name))


def _observe_crosscheck(runner, report_mod, cli_module, counters: dict, reports: list) -> None:
    """Time the figures, count the reported methods' solves, collect the reports.

    Under ``--jobs N`` each problem is solved in a forked worker (`solve_one`), which inherits
    every wrapper installed here: its counters' increase over that problem travels back on
    the report it returns (``observed``) and is added to this process's own.
    """
    solve_problem, draw = runner.crosscheck_problem, report_mod.problem_figures
    solve_one, exit_code = cli_module.solve_one, cli_module.exit_code

    def collecting(*args, **kwargs):
        rep = solve_problem(*args, **kwargs)
        counters["solver_s_reported"] += sum(_solver_time(r.result) for r in _runs(rep))
        return rep

    def timed_figures(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return draw(*args, **kwargs)
        finally:
            counters["figures_s"] += time.perf_counter() - t0

    @functools.wraps(solve_one)  # pickled by reference: found as `solve_one` in a worker
    def observed_worker(*args, **kwargs):
        before = dict(counters)
        rep = solve_one(*args, **kwargs)
        rep.observed = {k: counters[k] - before[k] for k in counters}
        return rep

    def collected(reps):
        reports.extend(reps)
        return exit_code(reps)

    in_workers = cli_module._solve_in_workers

    def counted_workers(names, methods, intervals, jobs, figures):
        RUN["workers"] = jobs
        return in_workers(names, methods, intervals, jobs, figures)

    runner.crosscheck_problem = collecting
    report_mod.problem_figures = timed_figures
    cli_module.solve_one = observed_worker
    cli_module.exit_code = collected
    cli_module._solve_in_workers = counted_workers


RUN = {"workers": 1}  # worker processes of the run (1: solved in this process)


def _observe_certification(counters: dict) -> None:
    """Add the solver time of the solves made only to certify (``check_solver_s``).

    The N/2 re-solves of the measured errors (`crosscheck.measure.coarse_direct`), the
    pointwise-minimality NLPs (`crosscheck.hamiltonian_minimum.minimality`), the LCVX
    certification meshes and their N/2 solves (`crosscheck.landing._certify_lcvx`, the
    glide-slope-free comparison): the increase of the solver counters over each such call,
    outermost call only. All of it is certification time, so ``check_solver_s / solve`` is a
    floor of ``crosscheck-overhead`` for the checks as they are: what certifying would cost
    if everything but these solver calls took no time.
    """
    from crosscheck import arcs, certificate, comparison, landing, measure, methods, residuals

    depth = [0]

    def wrap(fn):
        def observed(*args, **kwargs):
            before = sum(counters[k] for k in ("ipopt", "clarabel", "indirect"))
            depth[0] += 1
            try:
                return fn(*args, **kwargs)
            finally:
                depth[0] -= 1
                if depth[0] == 0:
                    after = sum(counters[k] for k in ("ipopt", "clarabel", "indirect"))
                    counters["check_solver_s"] += after - before

        return observed

    # the N/2 solves, reached through the owning method (`coarse_direct`) or a transcription's
    # own (`coarse_transcription`): wrapped wherever a module imported them by name
    for name in ("coarse_direct", "coarse_transcription"):
        observed = wrap(getattr(measure, name))
        for module in (measure, certificate, comparison, methods, arcs):
            if hasattr(module, name):
                setattr(module, name, observed)
    residuals.minimality = wrap(residuals.minimality)
    landing._certify_lcvx = wrap(landing._certify_lcvx)
    landing._GlideSlopeFree.compare = wrap(landing._GlideSlopeFree.compare)


def _children_maxrss_mb() -> float:
    """Peak resident memory of the largest finished worker [MB] (0 in a serial run)."""
    import resource

    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0  # kB on Linux


def main() -> int:
    out_path, argv = sys.argv[1], sys.argv[2:]
    import casadi as ca

    counters = dict.fromkeys(("ipopt", "clarabel", "indirect", "solver_s_reported",
                              "figures_s", "nlpsol_calls", "nlpsol_s", "check_solver_s"),
                             0.0)  # fmt: skip
    _observe_ipopt(ca, counters)
    _observe_clarabel(counters)
    _observe_indirect(counters)
    _observe_certification(counters)
    from lander import report as report_mod
    from lander import runner
    from lander.cli import _drawer, crosscheck_command
    from lander.cli import main as lander_main

    reports: list = []
    _observe_crosscheck(runner, report_mod, crosscheck_command, counters, reports)
    imports = time.perf_counter() - T_START
    code = lander_main(argv)
    total = dict.fromkeys(counters, 0.0)
    total.update((k, v) for k, v in counters.items() if k != "figures_s")
    for rep in reports:  # the workers' share (none in a serial run)
        for k, v in getattr(rep, "observed", {}).items():
            total[k] += v
    # a serial run's figures are drawn by forked children (`lander.cli._drawer`) while the
    # next problem solves: the figures' share of the wall time is what this process spent
    # waiting for them (or drawing them itself); the drawing itself is reported apart
    drawn = total["figures_s"] + _drawer.timings["drawn_s"]
    total["figures_s"] += _drawer.timings["waited_s"]
    by = {k: total[k] for k in ("ipopt", "clarabel", "indirect")}
    with open(out_path, "w") as fh:
        json.dump({"solver_s": sum(by.values()), "solver_s_by": by,
                   "solver_s_reported": total["solver_s_reported"],
                   "figures_s": total["figures_s"], "figures_drawn_s": drawn,
                   "nlpsol_calls": int(total["nlpsol_calls"]),
                   "nlpsol_s": total["nlpsol_s"], "imports_s": imports, "exit_code": code,
                   "children_maxrss_mb": _children_maxrss_mb(),
                   "check_solver_s": total["check_solver_s"],
                   "workers": RUN["workers"],
                   "solve_s": sum(r.solve_time for r in reports),
                   "check_s": sum(r.check_time for r in reports),
                   "passed": bool(reports) and all(r.passed for r in reports)}, fh)  # fmt: skip
    return code


if __name__ == "__main__":
    sys.exit(main())
