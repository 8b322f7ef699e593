"""Lazy public names for a package ``__init__`` (PEP 562).

A package whose modules pull in heavy dependencies (SciPy's integrators, CVXPY, matplotlib)
lists its public names with the module defining each; a name is imported on first access, so
``import lander.cli`` (``lander --help``) does not load what it does not use.
``__all__``, ``from package import name`` and ``dir(package)`` keep working.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, names: dict[str, str], namespace: dict
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package`` exporting ``names`` (``{name: module}``).

    A resolved name is stored in ``namespace`` (the package's ``globals()``), so each is
    imported once and later accesses are plain attribute look-ups.
    """

    def __getattr__(name: str) -> object:
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(names))

    return __getattr__, __dir__
