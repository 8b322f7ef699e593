"""Checks every subcommand makes before it solves anything (private to the CLI).

`check_nlp_memory` refuses a mesh whose NLP cannot fit in this machine's memory, from a
per-interval cost measured on the Mars landing OCP (7 states, 3 controls): IPOPT with
Hermite-Simpson peaked at 418 kB per interval at N = 2000 and 429 kB at N = 500, i.e.
~4.2 kB per interval per (n_x + n_u)^2 (peak ``ru_maxrss`` of
``solve_direct(mars_min_fuel().to_ocp(60), HermiteSimpson(N), IpoptOptions(max_iter=5))``).
"""

from __future__ import annotations

import os

from ocp.errors import ProblemDefinitionError

# Bytes per mesh interval per (n_x + n_u)^2, by method (Hermite-Simpson measured; the others
# scaled by their variables per interval). LCVX (CVXPY canonicalisation + Clarabel) is
# charged like a trapezoidal NLP of the log-mass problem.
BYTES_PER_INTERVAL = {
    "trapezoidal": 2500.0,
    "hermite-simpson": 4200.0,
    "radau": 6500.0,
    "multiple-shooting": 6500.0,
    "lcvx": 2500.0,
}
GIB = 1024.0**3


def available_memory() -> float:
    """Bytes this process may still allocate (MemAvailable on Linux, else physical memory)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def estimate_bytes(method: str, intervals: int, n_x: int, n_u: int) -> float:
    per = BYTES_PER_INTERVAL.get(method, max(BYTES_PER_INTERVAL.values()))
    return per * float(intervals) * float(n_x + n_u) ** 2 + 0.2 * GIB


def check_nlp_memory(field: str, method: str, intervals: int, n_x: int, n_u: int) -> None:
    """Raise `ProblemDefinitionError` naming ``field`` when the NLP would not fit in memory."""
    need = estimate_bytes(method, intervals, n_x, n_u)
    have = available_memory()
    if need > have:
        raise ProblemDefinitionError(
            field,
            f"a mesh whose {method} problem fits in memory (~{need / GIB:.3g} GiB needed, "
            f"{have / GIB:.3g} GiB available)",
            intervals,
        )


def check_catalogue_memory(field: str, names, methods, intervals: int | None) -> float:
    """`check_nlp_memory` for each catalogue problem and direct method of a run
    (``intervals`` None: each entry's own mesh, else the runner's default).

    Returns the largest estimate [bytes] (one problem's solves run one at a time, so this is
    what one process solving any of them needs; `worker_count` divides memory by it).
    """
    from crosscheck.pipeline import INTERVALS
    from lander import catalogue
    from ocp.problem import MultiPhaseProblem

    largest = 0.0
    for name in names:
        entry = catalogue.entry(name)
        mesh = intervals or entry.intervals or INTERVALS
        problem = entry.build()
        phases = problem.phases if isinstance(problem, MultiPhaseProblem) else (problem,)
        n_x = max(getattr(p, "n_x", 7) for p in phases)
        n_u = max(getattr(p, "n_u", 3) for p in phases)
        for method in methods:
            check_nlp_memory(field, method, mesh * len(phases), n_x, n_u)
            largest = max(largest, estimate_bytes(method, mesh * len(phases), n_x, n_u))
    return largest


def worker_count(field: str, requested: int | None, tasks: int, need: float, cores: int) -> int:
    """Worker processes for ``tasks`` independent solves needing ``need`` bytes each.

    At most one per core and one per task, and no more than the available memory holds
    (``requested`` None: as many as that allows). An explicit count that memory cannot hold
    raises `ProblemDefinitionError` naming ``field``.
    """
    have = available_memory()
    fits = max(1, int(have // need)) if need > 0 else tasks
    if requested is None:
        return max(1, min(cores, tasks, fits))
    if min(requested, tasks) > fits:
        raise ProblemDefinitionError(
            field,
            f"at most {fits} workers ({need / GIB:.3g} GiB each, {have / GIB:.3g} GiB available)",
            requested,
        )
    return min(requested, tasks, cores)


def int_at_least(lo: int):
    """argparse type: an integer >= ``lo`` (one-line error otherwise)."""

    def parse(text: str) -> int:
        import argparse

        expected = f"expected an integer >= {lo}, received {text!r}"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(expected) from None
        if value < lo:
            raise argparse.ArgumentTypeError(expected)
        return value

    return parse


positive_int = int_at_least(1)
nonnegative_int = int_at_least(0)
