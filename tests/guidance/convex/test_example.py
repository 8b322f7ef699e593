"""examples/05_convex_landing.py runs headless and writes its figure where it is told."""

from __future__ import annotations

import runpy
from pathlib import Path

from ocp.status import Status

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "05_convex_landing.py"


def test_example_runs(tmp_path, capsys):
    out = runpy.run_path(str(EXAMPLE))["main"](str(tmp_path))
    assert out["result"].status is Status.SOLVED
    assert out["far"].success
    assert out["figure"].parent == tmp_path and out["figure"].exists()
    assert "lossless gap" in capsys.readouterr().out
