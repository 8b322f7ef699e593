"""examples/03_direct_transcription.py runs on its own and writes its figures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_example_03_runs(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "03_direct_transcription.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "t_f =" in proc.stdout
    assert (tmp_path / "mission_flat.png").stat().st_size > 0
    assert (tmp_path / "nonlinear_hover_costate.png").stat().st_size > 0
