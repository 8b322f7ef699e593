"""``lander crosscheck [PROBLEM ...] [--method NAME ...] [--json] [--report DIR]``: the main job.

Every catalogue problem (or the ones named) is solved indirectly and with each direct method,
each solution is certified by the PMP conditions, and the direct solutions are compared with
the indirect one. Every check has a verdict: pass, fail, or inconclusive (its measured tolerance
exceeds `crosscheck.CEILING`). Exit code 0 when every check passes, 1 when any fails, 3 when
some are inconclusive and none fails, 2 on bad arguments.
"""

from __future__ import annotations

import json
import os
import sys
import time

from crosscheck.registry import INTERVALS, METHODS, MIN_INTERVALS
from crosscheck.verdict import CEILING, Verdict
from lander import catalogue
from lander.cli._guard import check_catalogue_memory, int_at_least, worker_count
from lander.output import WIDTH, OutputDir, print_table

# the crosscheck pipeline (SciPy, every solver) is imported where it is used, not for
# `lander --help`

COMMAND = "crosscheck"
ORDER = 5
HELP = (
    "Solve each problem indirectly and directly, certify every answer by the PMP conditions "
    "and compare them (the main job)."
)
COLUMNS = ["problem", "methods", "costs", "max cost gap", "max costate err", "H residual",
           "transversality", "checks", "verdict"]  # fmt: skip


def _problems() -> list[str]:
    return [e.name for e in catalogue.entries()]  # every kind (`crosscheck.Kind`) is supported


def add_arguments(parser) -> None:
    # lazy: SciPy and every solver (crosscheck.pipeline), not for `lander --help`
    from crosscheck.pipeline import DEFAULT_DIRECT

    parser.add_argument(
        "problems",
        nargs="*",
        metavar="PROBLEM",
        help="catalogue problems (default: every supported one not marked opt-in; see lander list)",
    )
    parser.add_argument(
        "--method",
        nargs="+",
        dest="methods",
        metavar="NAME",
        default=list(DEFAULT_DIRECT),
        help=f"direct methods, any of: {', '.join(METHODS.crosscheckable())} (transcriptions "
        f"and successive convexification; default: {' '.join(DEFAULT_DIRECT)})",
    )
    parser.add_argument(
        "--intervals",
        type=int_at_least(MIN_INTERVALS),
        default=None,
        metavar="N",
        help=f"intervals of each transcription (default {INTERVALS}, or the problem's own "
        "mesh where its catalogue entry sets one: the convex landings use 200); at least "
        f"{MIN_INTERVALS}, so that the N/2 solve every tolerance is measured on has 2",
    )
    parser.add_argument(
        "--jobs",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help="problems solved at once, each in its own worker process, at most one per core, "
        "per problem and as many as memory holds (default: that many; the checks are the "
        "same either way). --jobs 1 solves them one after another in this process, each "
        "problem's --report figures drawn in a forked process while the next one solves",
    )
    parser.add_argument(
        "--json", action="store_true", help="print a JSON list, one record per problem"
    )
    parser.add_argument(
        "--report", metavar="DIR", help="write report.html (figures embedded) into DIR"
    )


EXIT = {Verdict.PASS: 0, Verdict.FAIL: 1, Verdict.INCONCLUSIVE: 3}
LABEL = {Verdict.PASS: "pass", Verdict.FAIL: "FAIL", Verdict.INCONCLUSIVE: "INCONCLUSIVE"}


def _worst(checks, key):
    vals = [(c.value, c.tolerance) for c in checks if c.name.split(".")[-1] in key]
    if not vals:
        return "-"
    v, t = max(vals, key=lambda p: p[0] / max(p[1], 1e-300))
    return f"{v:.1e} (tol {t:.0e})"


def exit_code(reports) -> int:
    """0 if every problem passes, 1 if any fails, 3 if some are inconclusive and none fails."""
    verdicts = {r.verdict for r in reports}
    if Verdict.FAIL in verdicts or not reports:
        return 1
    return 3 if Verdict.INCONCLUSIVE in verdicts else 0


def _row(rep) -> list:
    methods = list(rep.methods)
    costs = " / ".join(f"{m.cost:.8g}" if m.cost is not None else "-" for m in rep.methods.values())
    counts = {v: sum(c.verdict is v for c in rep.checks) for v in Verdict}
    tally = f"{counts[Verdict.PASS]}/{len(rep.checks)}"
    if counts[Verdict.INCONCLUSIVE]:
        tally += f" ({counts[Verdict.INCONCLUSIVE]} inconcl.)"
    return [
        rep.problem, " / ".join(methods), costs,
        _worst(rep.checks, {"cost_gap"}), _worst(rep.checks, {"costate_error"}),
        _worst(rep.checks, {"hamiltonian_constant", "free_time_hamiltonian"}),
        _worst(rep.checks, {"transversality"}), tally, LABEL[rep.verdict],
    ]  # fmt: skip


# The table on stdout: what fits in 100 columns (`lander.output.WIDTH`); every method's cost
# and the full rows (`COLUMNS`) are in --json and the --report page.
TERMINAL_COLUMNS = ["problem", "verdict", "passed", "cost gap", "costate", "H residual",
                    "transversality"]  # fmt: skip


def _worst_short(checks, key) -> str:
    vals = [(c.value, c.tolerance) for c in checks if c.name.split(".")[-1] in key]
    if not vals:
        return "-"
    v, t = max(vals, key=lambda p: p[0] / max(p[1], 1e-300))
    return f"{v:.1e}/{t:.0e}"


def _terminal_row(rep) -> list:
    passed = sum(c.verdict is Verdict.PASS for c in rep.checks)
    return [
        rep.problem, LABEL[rep.verdict], f"{passed}/{len(rep.checks)}",
        _worst_short(rep.checks, {"cost_gap"}), _worst_short(rep.checks, {"costate_error"}),
        _worst_short(rep.checks, {"hamiltonian_constant", "free_time_hamiltonian"}),
        _worst_short(rep.checks, {"transversality"}),
    ]  # fmt: skip


def _cores() -> int:
    """Cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def _progress(k: int, n: int, rep) -> None:
    print(f"[{k}/{n}] {rep.problem}: {LABEL[rep.verdict]} "
          f"(solve {rep.solve_time:.2f} s, checks {rep.check_time:.2f} s)",
          file=sys.stderr, flush=True)  # fmt: skip


def solve_one(name: str, methods: tuple[str, ...], intervals, figures: bool):
    """One problem in a worker process: its report, detached, with its figures drawn here.

    Module level, so that a worker finds it by name (also under the spawn start method).
    """
    # lazy: SciPy and every solver (lander.runner), not for `lander --help`
    from lander.runner import crosscheck_problem

    rep = crosscheck_problem(name, methods=methods, intervals=intervals)
    if not figures:
        return rep.detached()
    # lazy: matplotlib (lander.report), only when figures are drawn
    from lander.report import problem_figures

    return rep.detached(problem_figures(rep))


def _solve_in_workers(names, methods, intervals, jobs: int, figures: bool) -> list:
    """Each problem in a pool of ``jobs`` processes; the reports in the order of ``names``.

    The problems are independent (each builds its own NLPs and PMP systems), so the result
    of every check is the one a serial run gets. Workers are forked where the OS can (they
    inherit the imports: no second start-up of SciPy, CasADi and CVXPY per worker).
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if figures:
        # lazy: matplotlib, only when figures are drawn
        import lander.report  # noqa: F401  (imported once, before the fork)
    method = "fork" if "fork" in mp.get_all_start_methods() else None
    print(f"solving {len(names)} problems in {jobs} worker processes ...", file=sys.stderr,
          flush=True)  # fmt: skip
    with ProcessPoolExecutor(jobs, mp_context=mp.get_context(method)) as pool:
        futures = {pool.submit(solve_one, n, methods, intervals, figures): n for n in names}
        done = {}
        try:
            for future in as_completed(futures):  # numbered by position, printed as they finish
                done[futures[future]] = rep = future.result()
                _progress(names.index(rep.problem) + 1, len(names), rep)
        except BaseException:  # a problem raised (or ^C): report it without solving the rest
            for future in futures:
                future.cancel()
            raise
    return [done[n] for n in names]


def _solve_here(names, methods: tuple[str, ...], intervals, figures: bool) -> list:
    """Each problem in turn in this process; with ``figures``, each problem's figures drawn
    in a forked child while the next one solves (`lander.cli._drawer`), on a second core.
    """
    # lazy: the drawer's pickle and tempfile, and every solver, not for `lander --help`
    from lander.cli._drawer import BackgroundFigures
    from lander.runner import crosscheck_problem

    if figures:
        # lazy: matplotlib, only when figures are drawn
        import lander.report  # noqa: F401  (matplotlib imported once, before any fork)
    drawer = BackgroundFigures(enabled=_cores() > 1)
    reports = []
    try:
        for k, name in enumerate(names, 1):
            print(f"[{k}/{len(names)}] {name} ...", file=sys.stderr, flush=True)
            rep = crosscheck_problem(name, methods=methods, intervals=intervals)
            reports.append(rep)
            _progress(k, len(names), rep)
            if figures:
                drawer.submit(rep)
        drawer.finish()
    except BaseException:  # a problem raised (or ^C): no child left drawing behind us
        drawer.cancel()
        raise
    return reports


def _wrapped(line: str) -> None:
    import textwrap

    print(textwrap.fill(line, WIDTH, subsequent_indent="      "))


def run(args) -> int:
    names = args.problems or [n for n in _problems() if catalogue.entry(n).default]
    unknown = [n for n in names if n not in catalogue.names()]
    known = METHODS.crosscheckable()
    bad_methods = [m for m in args.methods if m not in known]
    for label, bad in (("unknown problem(s)", unknown), ("unknown method(s)", bad_methods)):
        if bad:
            print(f"lander crosscheck: error: {label} {', '.join(bad)}", file=sys.stderr)
            return 2
    need = check_catalogue_memory("--intervals", names, args.methods, args.intervals)
    jobs = worker_count("--jobs", args.jobs, len(names), need, _cores())
    out = OutputDir(args.report) if args.report else None  # checked writable before solving
    start = time.perf_counter()
    if jobs > 1:
        reports = _solve_in_workers(names, tuple(args.methods), args.intervals, jobs,
                                    bool(args.report))  # fmt: skip
    else:
        reports = _solve_here(names, tuple(args.methods), args.intervals, bool(args.report))
    total = time.perf_counter() - start
    rows = [_row(r) for r in reports]
    if args.json:
        print(json.dumps([r.as_dict() for r in reports], indent=1, default=float))
    else:
        solve = sum(r.solve_time for r in reports)
        check = sum(r.check_time for r in reports)
        print_table("lander crosscheck: indirect vs direct, each certified by PMP",
                    TERMINAL_COLUMNS, [_terminal_row(r) for r in reports],
                    ["each cell: the worst check of its kind over the methods, value/tolerance; "
                     "every method's cost and check: --json or --report",
                     f"total {total:.1f} s: solving {solve:.1f} s, certifying and comparing "
                     f"{check:.2f} s (ratio {check / max(solve, 1e-9):.3f})"
                     + (f", summed over {jobs} worker processes" if jobs > 1 else ""),
                     "values are relative; each tolerance is a measured error (a second solve "
                     "on N/2 intervals, or the solver's own estimate; see crosscheck.certify); "
                     f"a tolerance above {CEILING:g} is INCONCLUSIVE, never pass"])  # fmt: skip
        for rep in reports:
            for c in rep.checks:
                if c.verdict is Verdict.FAIL:
                    _wrapped(f"  FAIL {rep.problem}: {c.name} [{c.method}] {c.value:.3e} > "
                             f"{c.tolerance:.3e} ({c.tolerance_source})")  # fmt: skip
                elif c.verdict is Verdict.INCONCLUSIVE:
                    _wrapped(f"  INCONCLUSIVE {rep.problem}: {c.name} [{c.method}] "
                             f"{c.value:.3e} <= {c.tolerance:.3e} > ceiling {CEILING:g} "
                             f"({c.tolerance_source})")  # fmt: skip
    if out is not None:  # --report DIR
        # lazy: matplotlib (lander.report), only for --report
        from lander.report import html_page

        path = out.write_text("report.html", html_page(reports, rows, COLUMNS))
        print(f"report: {path}", file=sys.stderr)
    return exit_code(reports)
