"""Checks every subcommand makes before it solves anything (private to the CLI).

`check_memory` refuses a mesh whose solve cannot fit in this machine's memory, from the
method's own estimate (`crosscheck.registry.Method.memory`; the transcriptions' per-interval
costs are measured, see `crosscheck.methods`).
"""

from __future__ import annotations

import os

from crosscheck.registry import INTERVALS, METHODS
from lander import catalogue
from ocp.errors import ProblemDefinitionError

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


def check_memory(field: str, method, problem, intervals: int | None) -> float:
    """Raise `ProblemDefinitionError` naming ``field`` when one solve of ``problem`` by
    ``method`` on ``intervals`` would not fit in memory; returns its estimate [bytes]."""
    need = method.memory(problem, intervals)
    have = available_memory()
    if need > have:
        raise ProblemDefinitionError(
            field,
            f"a mesh whose {method.name} problem fits in memory (~{need / GIB:.3g} GiB needed, "
            f"{have / GIB:.3g} GiB available)",
            intervals,
        )
    return need


def check_catalogue_memory(field: str, names, methods, intervals: int | None) -> float:
    """`check_memory` for each catalogue problem and direct method of a run (``intervals``
    None: each entry's own mesh, else the runner's default).

    Returns the largest estimate [bytes] (one problem's solves run one at a time, so this is
    what one process solving any of them needs; `worker_count` divides memory by it).
    """
    largest = 0.0
    for name in names:
        entry = catalogue.entry(name)
        problem = entry.build()
        mesh = intervals or entry.intervals or INTERVALS
        for method in methods:
            largest = max(largest, check_memory(field, METHODS[method], problem, mesh))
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
