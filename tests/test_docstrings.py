"""numpydoc validation of every public callable's docstring (the names in each package's
``__all__``): the sections the docs site renders must be well formed.

The checked rules are the structural ones (`CHECKED`): sections known and in numpydoc's order,
every documented parameter in the signature and in its order, a one-line summary in the
imperative, well-formed ``name : type`` lines. The rules left out (a Parameters entry for
every argument, Returns, See Also and Examples sections everywhere) are the ones most public
callables do not yet meet (PR01: 101 of 146); they are issue 14's remaining docstring work.
"""

from __future__ import annotations

import importlib
import inspect

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

PACKAGES = ("ocp", "indirect", "guidance.direct", "guidance.convex", "crosscheck", "lander")
CHECKED = {
    "GL02", "GL03", "GL05", "GL06", "GL07", "GL08", "GL09", "GL10",  # layout and sections
    "SS03", "SS04", "SS05", "SS06",  # the summary line
    "PR02", "PR03", "PR05", "PR06", "PR10",  # parameters that exist, in order, well formed
    "RT02", "YD01", "SA02", "SA03", "SA04",
}  # fmt: skip


def _public_callables():
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{obj.__module__}.{obj.__qualname__}"


def test_every_public_docstring_is_well_formed():
    names = sorted(set(_public_callables()))
    assert len(names) > 100  # the packages' public API, not an empty walk
    problems = [
        f"{name}: {code} {message}"
        for name in names
        for code, message in numpydoc_validate.validate(name)["errors"]
        if code in CHECKED
    ]
    assert problems == [], "\n".join(problems)


def _codes(func) -> set[str]:
    func.__module__ = __name__
    globals()[func.__name__] = func
    return {code for code, _ in numpydoc_validate.validate(f"{__name__}.{func.__name__}")["errors"]}


def test_the_validation_catches_a_malformed_docstring():
    def unknown_parameter(x):
        """Returns things.

        Parameters
        ----------
        x : int
        z: float
        """

    def swapped_parameters(x, y):
        """Return things.

        Parameters
        ----------
        y : int
        x : int
        """

    assert {"SS05", "PR02", "PR10"} <= _codes(unknown_parameter)
    assert "PR03" in _codes(swapped_parameters)
