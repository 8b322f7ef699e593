"""The seed report's studies, one module per part, run by ``lander reproduce``.

A study module defines ``PART`` (``"part1"``, ...), ``TITLE`` and
``run(out: OutputDir | None, progress: Callable[[str], None]) -> StudyResult``. Every module
of this package that defines ``PART`` is discovered, so adding a part is adding a file.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ocp.trajectory import Trajectory

__all__ = ["Table", "StudyResult", "StudySolveError", "discover", "failure", "solved_trajectory"]


@dataclass
class Table:
    """A table for people: ``rows`` of values under ``columns``, with footnotes (errata)."""

    title: str
    columns: list[str]
    rows: list[list]
    notes: list[str] = field(default_factory=list)


@dataclass
class StudyResult:
    """What one part produced: JSON-able ``data`` (``--json`` key ``part``), tables, figures.

    ``failures`` names every solve of the study that did not succeed (``"<what>: <status>"``);
    ``lander reproduce`` exits 1 when any study has one, since its numbers are then not the
    study's.
    """

    part: str
    title: str
    data: dict
    tables: list[Table] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)


def failure(what: str, result) -> list[str]:
    """``["<what>: <STATUS> (<message>)"]`` if ``result`` did not succeed, else ``[]``."""
    if result is not None and getattr(result, "success", False):
        return []
    if result is None:
        return [f"{what}: no result"]
    detail = getattr(result, "detail", "") or ""
    status = getattr(result, "status", None)
    name = getattr(status, "name", str(status))
    return [f"{what}: {name}" + (f" ({detail})" if detail else "")]


class StudySolveError(RuntimeError):
    """A solve the rest of a study depends on came back without a trajectory.

    ``lander reproduce`` reports it as that study's failure (the other studies still run).
    """


def solved_trajectory(what: str, result: Any, *, costate: bool = False) -> Trajectory:
    """``result.trajectory`` (the last iterate if the solve failed: `failure` flags that).

    Raises `StudySolveError` with `failure`'s message when there is no trajectory at all, or
    (``costate=True``) when it carries no costate.
    """
    traj = getattr(result, "trajectory", None)
    if traj is None or (costate and traj.costate is None):
        why = (failure(what, result) or [f"{what}: solved"])[0]
        raise StudySolveError(why + (", no trajectory" if traj is None else ", no costate"))
    return traj


def discover() -> dict:
    """``{part: module}`` for every study module, sorted by part name."""
    found = {}
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "PART"):
            found[mod.PART] = mod
    return dict(sorted(found.items()))
