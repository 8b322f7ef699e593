"""The README's commands and its import example are real."""

from __future__ import annotations

import re
from pathlib import Path

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_readme_has_the_two_commands_and_ci_runs_the_test_one():
    commands = re.findall(r"^    (pip install .*)$", README, flags=re.M)
    assert any("lander " in c for c in commands), commands
    test_cmds = [c for c in commands if "pytest" in c]
    assert len(test_cmds) == 1
    ci = (Path(__file__).resolve().parents[1] / ".ci" / "run").read_text()
    assert "pip install .*pytest" in ci  # .ci/run extracts exactly this line


def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102
    result = namespace["result"]
    assert result.success
    # Source: closed form of the scalar Riccati equation (tests/indirect/test_riccati.py):
    # S(0) for a = 0.7, b = 1.3, q = 2, r = 0.5, sf = 3, tf = 2.
    a, b, q, r, sf, tau = 0.7, 1.3, 2.0, 0.5, 3.0, 2.0
    beta = (a**2 + b**2 * q / r) ** 0.5
    sp, sm = r / b**2 * (a + beta), r / b**2 * (a - beta)
    e = 2.718281828459045 ** (-2 * beta * tau)
    S0 = (sp * (sf - sm) - sm * (sf - sp) * e) / ((sf - sm) - (sf - sp) * e)
    assert abs(result.predicted_cost - S0 * 1.5**2) < 1e-7 * S0 * 1.5**2
    assert abs(result.trajectory.costate[0, 0] - 2 * S0 * 1.5) < 1e-7 * S0
