"""The Examples sections of the main entry points (issue 22) run, and print what they say.

Each example is small (a scalar LQ problem, a 20-interval mesh, the Bryson-Denham problem,
the Mars landing on 20 intervals) so that the whole set runs in a few seconds; the printed
numbers are rounded to what the solver tolerances make reproducible across platforms.
"""

from __future__ import annotations

import doctest
import importlib

import pytest

#: the entry points whose docstrings carry a doctested Examples section
ENTRY_POINTS = (
    "guidance.direct.solve_direct",
    "indirect.solve_shooting",
    "indirect.solve_collocation",
    "indirect.solve_multiarc",
    "guidance.convex.solve_lcvx",
    "guidance.convex.solve_scvx",
    "crosscheck.certify",
    "crosscheck.compare",
    "crosscheck.crosscheck_ocp",
)


def _resolve(dotted: str):
    module, _, name = dotted.rpartition(".")
    return getattr(importlib.import_module(module), name)


@pytest.mark.parametrize("dotted", ENTRY_POINTS)
def test_entry_point_examples_run(dotted):
    obj = _resolve(dotted)
    tests = [
        t for t in doctest.DocTestFinder(recurse=False).find(obj, dotted, globs={}) if t.examples
    ]
    assert tests, f"{dotted} has no doctested Examples section"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test)
    results = runner.summarize(verbose=False)
    assert results.attempted >= 3  # the example ran, not an empty section
    assert results.failed == 0, f"{results.failed} of {results.attempted} examples failed"
