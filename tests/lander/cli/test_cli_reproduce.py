"""``lander reproduce`` and ``lander list``: JSON contract, tables, figures, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from lander.cli import main
from lander.output import OutputDir


def _run(argv, capsys):
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.fixture(scope="module")
def part1_and_2(tmp_path_factory):
    out = tmp_path_factory.mktemp("figs")
    proc = subprocess.run(
        [sys.executable, "-m", "lander.cli", "reproduce", "part1", "part2", "--json",
         "--out", str(out)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout), out, proc.stderr


def test_reproduce_json_contract_part1(part1_and_2):
    data, _, _ = part1_and_2
    ctrb = data["part1"]["controllability"]
    assert set(ctrb) == {"hover", "descent_t0", "hover_t15", "descent_t15"}
    for v in ctrb.values():
        assert v["rank"] == 7 and len(v["singular_values"]) == 7
    # Source: seed report, Section IV, controllability table.
    np.testing.assert_allclose(ctrb["hover"]["singular_values"][0], 0.98, rtol=5e-3)
    np.testing.assert_allclose(ctrb["hover"]["singular_values"][5], 0.0489, rtol=1e-2)
    np.testing.assert_allclose(ctrb["descent_t15"]["singular_values"][5], 0.1, rtol=1e-2)
    presets = data["part1"]["presets"]
    assert set(presets) == {
        "balanced",
        "pos_heavy",
        "att_heavy",
        "cheap_th",
        "exp_trq",
        "scaled_id",
    }
    for v in presets.values():
        assert {"state_cost", "control_energy", "terminal_state_norm"} <= set(v)
    # Source: seed-notes.md: the validation entry 4.51e-6 is most likely 4.51e-2, the 2-norm
    # of the cheap_th terminal state (3 significant digits).
    np.testing.assert_allclose(
        data["part1"]["validation"]["terminal_error_cheap_th"], 4.51e-2, rtol=5e-3
    )
    # the held flight of the balanced hover law costs at least the optimum V(0, x0)
    predicted, simulated = data["part1"]["validation"]["value_function_vs_simulated_cost"]
    assert predicted <= simulated <= predicted * (1 + 1e-2)
    assert data["failures"] == {}


def test_reproduce_json_contract_part2(part1_and_2):
    p2 = part1_and_2[0]["part2"]
    for key in ("reference_control_energy", "tracker_control_energy", "peak_thrust_deviation",
                "initial_torque", "terminal_error_norm", "stationarity_residual"):  # fmt: skip
        assert isinstance(p2[key], float)
    # Source: seed-notes.md, "What reproduces": reference plan control energy ~86, the
    # trapezoid rule on the held samples (the report's rule; the flown energy is larger).
    np.testing.assert_allclose(p2["reference_control_energy_trapezoid"], 86.0, rtol=1e-2)
    assert p2["reference_control_energy"] > p2["reference_control_energy_trapezoid"]
    # Source: seed report, Section V: the printed tracker numbers (1041, 92 N, 29.6 N m, 1.38),
    # which the reconstructed law reproduces to the report's printed digits.
    law = p2["report_law"]
    np.testing.assert_allclose(law["control_energy_trapezoid"], 1041.0, rtol=1e-3)
    np.testing.assert_allclose(-law["peak_thrust_deviation"], 92.0, rtol=1e-2)
    np.testing.assert_allclose(law["initial_torque"], 29.6, rtol=1e-2)
    np.testing.assert_allclose(law["terminal_error_norm"], 1.38, rtol=5e-3)
    # the optimal law is cheaper in its own cost than the printed one (optimality)
    assert p2["tracking_cost"]["predicted"] < 3147.0
    assert p2["peak_thrust_deviation"] < 0  # a thrust reduction (seed-notes.md)
    assert p2["stationarity_residual"] < 1e-10
    # No admissible control beats the optimum: the held flight's cost integrated along the
    # flight is at least V(0, x0), and O(dt) above it (the trapezoid on the samples gave 1 %
    # *below* it before issue 9).
    cost = p2["tracking_cost"]
    assert cost["predicted"] <= cost["simulated"] <= cost["predicted"] * (1 + 2e-3)


def test_reproduce_writes_every_figure(part1_and_2):
    _, out, stderr = part1_and_2
    names = sorted(p.name for p in out.glob("*.png"))
    assert len(names) >= 15 and names[0].startswith("part1_fig01")
    assert all(p.stat().st_size > 5000 for p in out.glob("*.png"))
    assert "[part1]" in stderr and "done in" in stderr  # progress lines


def test_reproduce_tables_are_printed(capsys):
    code, out, _ = _run(["reproduce", "part1"], capsys)
    assert code == 0
    assert "controllability" in out and "report" in out and "erratum" in out


def test_reproduce_unknown_part_is_exit_2(capsys):
    code, _, err = _run(["reproduce", "part9"], capsys)
    assert code == 2 and "part9" in err


def test_bad_arguments_exit_2():
    proc = subprocess.run([sys.executable, "-m", "lander.cli", "list", "--bogus"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 2 and "--bogus" in proc.stderr


@pytest.mark.parametrize("command", ["list", "reproduce"])
def test_help_on_each_subcommand(command):
    proc = subprocess.run([sys.executable, "-m", "lander.cli", command, "--help"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0 and "--json" in proc.stdout


def test_list(capsys):
    code, out, _ = _run(["list", "--json"], capsys)
    names = [e["name"] for e in json.loads(out)]
    for name in ("regulate-hover", "regulate-descent", "track"):
        assert name in names
    code, out, _ = _run(["list"], capsys)
    assert code == 0 and len(out.strip().splitlines()) == len(names)


def test_output_dir_never_overwrites_a_foreign_file(tmp_path):
    precious = tmp_path / "part1_fig01_presets.png"
    precious.write_text("the user's own file")
    out = OutputDir(tmp_path)
    target = out.write_text("part1_fig01_presets.png", "ours")
    assert target.name == "part1_fig01_presets-2.png"
    assert precious.read_text() == "the user's own file"
    # a second run may overwrite what the library itself wrote, and still not the user's file
    again = OutputDir(tmp_path).write_text("part1_fig01_presets.png", "ours again")
    assert again == target and again.read_text() == "ours again"
    assert precious.read_text() == "the user's own file"


def test_installed_console_script_works_outside_the_source_tree(tmp_path):
    """What a user gets from `pip install .`: the `lander` script, run from anywhere."""
    import os
    from pathlib import Path

    script = Path(sys.executable).parent / "lander"
    if not script.exists():
        pytest.skip("the package is not installed in this interpreter's environment")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    where = subprocess.run([sys.executable, "-c", "import ocp; print(ocp.__file__)"],
                           cwd=tmp_path, env=env, capture_output=True, text=True)  # fmt: skip
    installed = Path(where.stdout.strip()).resolve().parents[1]
    root = Path(__file__).resolve().parents[3]
    if (installed / "pyproject.toml").exists() and installed != root:
        pytest.skip(f"the environment has an editable install of another checkout ({installed})")
    proc = subprocess.run([str(script), "list", "--json"], cwd=tmp_path, env=env,
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "regulate-hover" in proc.stdout
    code = ("import crosscheck, crosscheck.pipeline, lander.output, lander.runner, "
            "guidance.direct, guidance.convex, indirect, ocp.seed; print('ok')")  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True)  # fmt: skip
    assert proc.stdout.strip() == "ok", proc.stderr


class _FakeStudy:
    """A study module stand-in: ``run`` returns a result with the given failures, or raises."""

    TITLE = "fake"

    def __init__(self, failures=(), raises=False):
        self.failures, self.raises = list(failures), raises

    def run(self, out, progress):
        from lander.studies import StudyResult, Table

        if self.raises:
            raise RuntimeError("boom")
        return StudyResult("fake", "fake", {"value": 1.0}, [Table("t", ["a"], [[1.0]])],
                           failures=self.failures)  # fmt: skip


@pytest.mark.parametrize(
    "study, code",
    [(_FakeStudy(), 0), (_FakeStudy(failures=["solve: MAX_ITERATIONS"]), 1),
     (_FakeStudy(raises=True), 1)],
)  # fmt: skip
def test_reproduce_exits_1_when_a_study_solve_fails(monkeypatch, capsys, study, code):
    import lander.cli.reproduce as reproduce

    monkeypatch.setattr(reproduce, "discover", lambda: {"fake": study, "ok": _FakeStudy()})
    got, out, err = _run(["reproduce", "fake", "ok", "--json"], capsys)
    assert got == code
    data = json.loads(out)
    assert data["ok"] == {"value": 1.0}  # the other study still ran
    if code:
        assert "fake" in data["failures"] and "[fake] failed" in err
    else:
        assert data["failures"] == {}


def test_failure_lists_only_unsuccessful_results():
    from types import SimpleNamespace

    from lander.studies import failure
    from ocp.status import Status

    ok = SimpleNamespace(success=True, status=Status.SOLVED, detail="")
    bad = SimpleNamespace(success=False, status=Status.MAX_ITERATIONS, detail="after 100")
    assert failure("a", ok) == []
    assert failure("b", bad) == ["b: MAX_ITERATIONS (after 100)"]
    assert failure("c", None) == ["c: no result"]
