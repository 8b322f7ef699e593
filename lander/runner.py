"""The per-problem job of ``lander crosscheck``: a catalogue problem, crosschecked.

The entry's kind chooses the library's crosscheck: `crosscheck.landing.crosscheck_landing`
for a convex landing, `crosscheck.pipeline.crosscheck_ocp` for every other problem (single- or
multi-phase). The mesh is the entry's own when it names one (`catalogue.CatalogueEntry`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from crosscheck.pipeline import DEFAULT_DIRECT, ProblemReport, crosscheck_ocp
from crosscheck.registry import INTERVALS
from lander import catalogue

__all__ = ["crosscheck_problem"]


def crosscheck_problem(
    name: str,
    *,
    methods: tuple[str, ...] = DEFAULT_DIRECT,
    intervals: int | None = None,
    progress: Callable[[str], None] = lambda s: None,
    problem: Any = None,
) -> ProblemReport:
    """Solve catalogue problem ``name`` every way and return the report.

    Parameters
    ----------
    name : str
        A catalogue name (`lander.catalogue.names`).
    methods : tuple of str
        Direct (or SCP) method names in `crosscheck.registry.METHODS`
        (``METHODS.crosscheckable()``).
    intervals : int, optional
        The mesh of every transcription; default the entry's own
        (`catalogue.CatalogueEntry.intervals`), else `crosscheck.registry.INTERVALS`.
    progress : callable
        Called with one line per solve (for stderr).
    problem : optional
        A variant of the entry's problem (same kind, e.g. its data dispersed by a campaign);
        default ``entry.build()``.

    Returns
    -------
    ProblemReport
        Named ``name``, of the entry's kind.

    Raises
    ------
    ProblemDefinitionError
        If ``name`` is not in the catalogue or a method name is unknown.
    """
    entry = catalogue.entry(name)
    problem = entry.build() if problem is None else problem
    if intervals is None:
        intervals = entry.intervals or INTERVALS
    if entry.kind == "convex":
        # lazy: CVXPY (crosscheck.landing), only for a convex landing
        from crosscheck.landing import crosscheck_landing

        return crosscheck_landing(problem, name=name, methods=methods, intervals=intervals,
                                  progress=progress)  # fmt: skip
    return crosscheck_ocp(problem, entry.kind, name=name, methods=methods, intervals=intervals,
                          progress=progress, control=entry.control)  # fmt: skip
