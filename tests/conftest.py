import os

import pytest

from crosscheck.registry import METHODS  # light: imports no solver and no matplotlib

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True)
def _method_registry_restored():
    """A test (or a README example run in-process) that registers a method leaves the
    registry as it found it, so the tests that list the methods see the built-in ones."""
    with METHODS.temporary():
        yield
