"""Crosscheck benchmarks.

``crosscheck-overhead``: in the default ``lander crosscheck`` run, the time spent recovering
costates, certifying and comparing divided by the time spent solving (direct and indirect,
builds included). Target: at most 0.2. The whole run's wall time is reported beside it.

Measured cold, as the command runs: every sample starts with empty in-process caches (the
built NLP structures and IPOPT solvers, the PMP systems), so the solve time includes the
builds a user's run pays and no sample profits from an earlier one. (Timed on a warm
solver cache the ratio flattered: the first pass took 18 s with 18 builds, later ones 9 s.)

The target cannot be met by the checks as they are: the solver calls made only to certify
(the N/2 re-solve of every direct method that gives each check its measured tolerance, the
minimality NLPs, the LCVX certification meshes) are alone 0.25-0.29 of the solving time on
this machine, before their builds and any certificate code (``check_floor`` of
``main-job-cold``, which observes every solver call). Issue 12 is blocked on it.
"""

from __future__ import annotations

import time

from _harness import Benchmark

from guidance.direct import clear_cache
from lander import catalogue
from lander.cli.crosscheck_command import _problems
from lander.runner import crosscheck_problem


def _default_problems() -> list[str]:
    """What ``lander crosscheck`` runs when no problem is named: the opt-in entries (Goddard,
    Bryson-Denham: ``CatalogueEntry.default`` False, not yet passing) are left out."""
    return [n for n in _problems() if catalogue.entry(n).default]


def _cold() -> None:
    """Forget everything built in this process by an earlier sample.

    The PMP systems and LQ data are cached weakly by problem object, and every catalogue
    entry builds a new problem, so only the NLP structures (keyed by structure) persist.
    """
    import gc

    clear_cache()
    gc.collect()


def _measure() -> dict:
    _cold()
    start = time.perf_counter()
    reports = [crosscheck_problem(name) for name in _default_problems()]
    wall = time.perf_counter() - start
    solve = sum(r.solve_time for r in reports)
    check = sum(r.check_time for r in reports)
    return {"ratio": check / solve, "solve_s": solve, "check_s": check, "wall_s": wall,
            "all_passed": all(r.passed for r in reports)}  # fmt: skip


def _setup() -> Benchmark:
    # no warm-up pass: it would only warm what `_cold` clears again
    return Benchmark(target="<= 0.2", measure=_measure, repeats=1, warmup=0)


BENCHMARKS = {"crosscheck-overhead": _setup}
