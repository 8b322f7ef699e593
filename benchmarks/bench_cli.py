"""Start-up of the ``lander`` command.

``cli-startup``: the wall time of ``lander --help`` (``python -m lander.cli --help``, what
the console script runs) in a fresh process, divided by that of
``python -c "import numpy, casadi"`` (the two libraries every command needs), both fresh
processes, alternating. Target: at most 1.5. Before the lazy imports ``--help`` loaded SciPy's
integrators (and through them scipy.stats), CVXPY and matplotlib.pyplot: ~4.8 s against 0.5 s.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from _harness import Benchmark

ROOT = Path(__file__).resolve().parent.parent


def _run(*args: str) -> None:
    subprocess.run([sys.executable, *args], cwd=ROOT, check=True, capture_output=True)


def _setup() -> Benchmark:
    return Benchmark(
        target="<= 1.5",
        subject=lambda: _run("-m", "lander.cli", "--help"),
        baseline=lambda: _run("-c", "import numpy, casadi"),
        repeats=7,
    )


BENCHMARKS = {"cli-startup": _setup}
