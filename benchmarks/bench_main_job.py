"""The README main job, cold: ``lander crosscheck --report DIR`` in a fresh process.

``main-job-cold``: the wall time of the whole process (interpreter start, imports, every
build, solve, certificate and comparison, the report's figures and page), run exactly as the
README runs it, divided by the sum of the solvers' own reported solve times over every
solver call the job makes (IPOPT ``t_wall_total`` of every ``nlpsol`` call -- the N/2
re-solves of the measured errors and the minimality NLPs included --, Clarabel's
``solve_time`` of every SOCP, the indirect solves' own times; see ``_main_job.py``, which runs
`lander.cli.main` and only observes it). Target: at most 1.8.

The README command solves the problems in one worker process per core (``--jobs``' default,
as memory allows). A second fresh process runs the same command with ``--jobs 1`` (one
problem after another in one process). The solvers report wall times, which grow when two
workers contend for the cores, so the parallel run's own sum could flatter the ratio; but
the two runs' sums also differ by 10-20 % from one run to the next on a shared machine. So
the ratio divides by the *smaller* of the two sums: ``ratio_in_run`` (the run's own solver
times) and ``ratio_serial_solvers`` (the serial run's) are reported beside it, and the ratio
is the larger of them. The serial run's own ratio is ``serial_ratio``, and
``ratio_reported_only`` divides the README run's wall time by the reported methods' solves
alone (the count this benchmark used before it counted the certification's solves).

Shares (targets at most 0.2), of the README run: ``figures_share`` and ``builds_share`` are the
workers' time drawing the report figures and creating IPOPT solvers (``nlpsol``) over the
run's worker time (wall time x workers: with two workers, what the two cores were given).
The serial run's are reported beside them: ``serial_figures_share`` is the part of its wall
time spent waiting for the figures (drawn in a forked child while the next problem solves,
`lander.cli._drawer`; the drawing itself is ``figures_drawn_s``) and ``serial_builds_share``
its builds over its wall time. ``worker_maxrss_mb``: the largest peak resident memory of a
worker process.

Two floors are reported, of the serial run. ``floor_ratio``: its solver calls, IPOPT builds
and imports over its solver calls -- the serial ratio if figures, certificates, CVXPY's
canonicalisation, Clarabel's set-up and Python took no time at all. ``check_floor``: the
solver time of the solves made only to certify (the N/2 re-solves, the minimality NLPs, the
LCVX certification meshes) over the solving time -- ``crosscheck-overhead``'s floor for the
checks as they are (``check_ratio`` is that benchmark's ratio as this run splits it).

Cold means what a user's first run gets: a new process and an empty temporary folder
(``TMPDIR``), so the collocation's compiled evaluators (cached on disk by
`indirect._compiled`) are compiled again.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import Benchmark

HERE = Path(__file__).resolve().parent


def _run(*extra: str) -> tuple[float, dict]:
    """(wall time [s], the observer's record) of one cold main job."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "timings.json"
        env = dict(os.environ, TMPDIR=tmp, MPLBACKEND="Agg")
        cmd = [sys.executable, str(HERE / "_main_job.py"), str(out),
               "crosscheck", "--report", str(Path(tmp) / "report"), "--json", *extra]  # fmt: skip
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=HERE.parent, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if not out.exists():
            raise RuntimeError(f"the main job did not finish: {proc.stderr[-2000:]}")
        return wall, json.loads(out.read_text())


def _measure() -> dict:
    wall, t = _run()  # the README command as written: one worker per core
    serial_wall, s = _run("--jobs", "1")
    core_s = wall * t["workers"]
    # the smaller of the two runs' solver sums: they differ by 10-20 % (contention between
    # the workers, a shared machine), so neither denominator is allowed to flatter
    solver_s = min(s["solver_s"], t["solver_s"])
    return {
        "ratio": wall / solver_s,
        "subject_s": wall,
        "baseline_s": solver_s,
        "solver_s_serial": s["solver_s"],
        "solver_s_in_run": t["solver_s"],
        "solver_s_by": s["solver_s_by"],
        "workers": t["workers"],
        "ratio_serial_solvers": wall / s["solver_s"],
        "ratio_in_run": wall / t["solver_s"],
        "serial_ratio": serial_wall / s["solver_s"],
        "serial_wall_s": serial_wall,
        # the reported methods' solves alone: this benchmark's denominator before it counted
        # the certification's solves too
        "ratio_reported_only": wall / s["solver_s_reported"],
        "solver_s_reported": s["solver_s_reported"],
        "worker_maxrss_mb": t["children_maxrss_mb"],
        "figures_share": t["figures_drawn_s"] / core_s,
        "builds_share": t["nlpsol_s"] / core_s,
        "serial_figures_share": s["figures_s"] / serial_wall,
        "serial_builds_share": s["nlpsol_s"] / serial_wall,
        "figures_drawn_s": s["figures_drawn_s"],
        "nlpsol_calls": s["nlpsol_calls"],
        "nlpsol_s": s["nlpsol_s"],
        "imports_s": s["imports_s"],
        # what the serial process cannot do without: its solver calls, its IPOPT builds and
        # its imports, one after another (everything else -- figures, certificates,
        # CVXPY's canonicalisation, Clarabel's set-up, Python -- taken as free)
        "floor_ratio": (s["solver_s"] + s["nlpsol_s"] + s["imports_s"]) / s["solver_s"],
        # crosscheck-overhead as the command itself splits it, and its floor: the solver
        # time of the solves made only to certify, over the solving time
        "check_ratio": s["check_s"] / s["solve_s"],
        "check_floor": s["check_solver_s"] / s["solve_s"],
        "check_solver_s": s["check_solver_s"],
        "exit_code": max(s["exit_code"], t["exit_code"]),
        "all_passed": s["passed"] and t["passed"],
    }


def _setup() -> Benchmark:
    # each sample is two cold runs (about two minutes); the solvers' times of one run vary by
    # 10-20 % on a shared machine, so the median of three samples is reported. No warm-up: it
    # would not make the next process any warmer.
    return Benchmark(target="<= 1.8", measure=_measure, repeats=3, warmup=0)


BENCHMARKS = {"main-job-cold": _setup}
