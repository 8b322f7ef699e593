"""lander: the application above the library.

The ``lander`` command (`main`, `build_parser`; subcommands in `lander.cli`), the catalogue of
built-in problems (`lander.catalogue`), the seed report's studies (`lander.studies`), the
HTML report (`problem_figures`, `html_page`), campaigns (`lander.campaign`) and the
per-problem job of ``lander crosscheck`` (`crosscheck_problem`: a catalogue problem through
`crosscheck.crosscheck_ocp` or `crosscheck.crosscheck_landing`). It may import every package;
nothing in ``ocp``, ``guidance``, ``indirect`` or ``crosscheck`` imports it
(tests/test_architecture.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ocp._lazy import lazy_exports

# public name -> the module defining it, imported on first access (PEP 562), so that
# ``lander --help`` loads no solver
_EXPORTS = {
    "main": "lander.cli",
    "build_parser": "lander.cli",
    "crosscheck_problem": "lander.runner",
    "problem_figures": "lander.report",
    "html_page": "lander.report",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())

# the real types for a type checker: the lazy __getattr__ is typed `object`
if TYPE_CHECKING:
    from lander.cli import build_parser, main
    from lander.report import html_page, problem_figures
    from lander.runner import crosscheck_problem
