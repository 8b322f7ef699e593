"""The type checker over every package, with the project's own configuration (issue 14 item 3).

``[tool.mypy]`` in pyproject.toml names the packages and the settings; this test is how CI runs
it, so a change that breaks a declared type fails the test run like a failing assertion.
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import pytest

mypy_api = pytest.importorskip("mypy.api", reason="mypy is in the [test] extra")

ROOT = Path(__file__).resolve().parent.parent


def _run(args: list[str]) -> tuple[str, int]:
    cwd = os.getcwd()
    os.chdir(ROOT)  # the configuration's `files` are relative to the project root
    try:
        stdout, stderr, status = mypy_api.run(args)
    finally:
        os.chdir(cwd)
    return stdout + stderr, status


def test_every_package_type_checks_clean():
    report, status = _run([])
    assert status == 0, f"mypy found errors:\n{report}"
    assert "Success: no issues found" in report


def test_the_configuration_catches_a_wrong_type(tmp_path):
    # The same settings on a module that returns a str where it declares a float: the check can
    # fail, so its clean result above means something.
    bad = tmp_path / "bad_types.py"
    bad.write_text(
        textwrap.dedent(
            """
            import numpy as np

            def final_time(t: np.ndarray) -> float:
                return "late"
            """
        )
    )
    report, status = _run(["--config-file", str(ROOT / "pyproject.toml"), str(bad)])
    assert status == 1, report
    assert "Incompatible return value type" in report
