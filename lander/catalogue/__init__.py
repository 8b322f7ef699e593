"""The catalogue of built-in problems, by name.

It lives in the application (`lander`), not `ocp`, because some entries are defined through
another problem's solution (Part II tracks the Part I optimal trajectory), which needs a
solver; the problem *builders* themselves are pure data and live in `ocp.seed`.

Each module of this package registers its problems with `register`; every module found here is
imported on first use, so adding a problem family is adding a file. An entry's builder returns a
fresh problem object (an `OptimalControlProblem`, a `MultiPhaseProblem`, or a convex landing
problem) every time it is called.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from crosscheck.registry import Kind, kind_of
from ocp.errors import ProblemDefinitionError

__all__ = ["CatalogueEntry", "register", "get", "entry", "names", "entries"]


@dataclass(frozen=True)
class CatalogueEntry:
    """One catalogue problem.

    Attributes
    ----------
    name : str
        The name used on the command line (``regulate-hover``, ``ascent``, ...).
    summary : str
        One line for ``lander list``.
    kind : crosscheck.Kind
        Which crosscheck certifies it (the one vocabulary of kinds; a registration may give
        its value, ``"lq"``, ``"mission"``, ...).
    source : str
        Where the problem's data comes from.
    build : callable
        ``build() -> problem``.
    intervals : int or None
        The transcription mesh the crosscheck uses when none is asked for (None: the runner's
        default): a problem whose measured errors need a finer mesh than the default says so
        here, with its reason at the registration.
    default : bool
        Whether ``lander crosscheck`` without problem names runs it (False: opt-in, run when
        named, the reason at the registration).
    control : str
        The control representation of the crosscheck's transcriptions
        (`guidance.direct.HermiteSimpson.control`): ``"free"`` (default) or ``"linear"``
        (a problem with singular arcs, where free controls chatter; reason at the
        registration).
    """

    name: str
    summary: str
    kind: Kind
    source: str
    build: Callable[[], Any]
    intervals: int | None = None
    default: bool = True
    control: str = "free"


_REGISTRY: dict[str, CatalogueEntry] = {}
_LOADED = False


def register(name: str, *, summary: str, kind: Kind | str, source: str,
             intervals: int | None = None, default: bool = True,
             control: str = "free"):  # fmt: skip
    """Decorator registering ``build()`` under ``name`` (fields: `CatalogueEntry`)."""

    def deco(build: Callable[[], Any]) -> Callable[[], Any]:
        if name in _REGISTRY:
            raise RuntimeError(f"catalogue name {name!r} registered twice")
        _REGISTRY[name] = CatalogueEntry(name, summary, kind_of(kind, f"{name}.kind"), source,
                                         build, intervals, default, control)  # fmt: skip
        return build

    return deco


def _load() -> None:
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    # the seed report's problems first, then the others alphabetically by module
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: (i.name != "seed", i.name)):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")


def entries() -> list[CatalogueEntry]:
    """All entries, in registration order."""
    _load()
    return list(_REGISTRY.values())


def names() -> list[str]:
    """All catalogue names, in registration order."""
    return [e.name for e in entries()]


def entry(name: str) -> CatalogueEntry:
    """The entry called ``name``; unknown names raise `ProblemDefinitionError`."""
    _load()
    if name not in _REGISTRY:
        raise ProblemDefinitionError("problem", f"one of {', '.join(_REGISTRY)}", name)
    return _REGISTRY[name]


def get(name: str) -> Any:
    """A freshly built problem called ``name``."""
    return entry(name).build()
