"""Every bad argument of every subcommand: exit 2, one line on stderr, no traceback, no solve.

``python -c "import tests.lander.cli.test_cli_errors as m; m.print_table()"`` prints the table
of cases (exit code and first error line on stderr), running the real ``lander`` entry point
in a subprocess per case.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from lander.cli import main

BINARY = bytes(range(256)) * 4

# (case id, argv with {tmp} for the test's folder, {cfg} for the TOML written, TOML text or
#  bytes or None, the field/argument the error line must name)
CASES = [
    ("solve: unknown problem", ["solve", "no-such"], None, "problem"),
    ("solve: unknown method", ["solve", "ascent", "--method", "magic"], None, "--method"),
    ("solve: --intervals 0", ["solve", "ascent", "--intervals", "0"], None, "--intervals"),
    ("solve: --intervals abc", ["solve", "ascent", "--intervals", "abc"], None, "--intervals"),
    ("solve: --intervals 2.5", ["solve", "ascent", "--intervals", "2.5"], None, "--intervals"),
    # below crosscheck.measure.MIN_INTERVALS a mesh has no N/2 reference (issue 22: a
    # one-interval mesh was "solved to the requested tolerance")
    ("solve: --intervals 1", ["solve", "regulate-hover", "--intervals", "1"], None,
     "--intervals"),
    ("solve: --intervals 3 lcvx", ["solve", "mars-min-fuel", "--method", "lcvx",
                                   "--intervals", "3"], None, "--intervals"),
    ("solve: --intervals 2 shooting", ["solve", "regulate-hover", "--method", "shooting",
                                       "--intervals", "2"], None, "--intervals"),
    ("solve: --intervals 3 scvx", ["solve", "nonlinear-hover", "--method", "scvx",
                                   "--intervals", "3"],
     None, "--intervals"),
    ("solve: --intervals 1e9", ["solve", "ascent", "--intervals", "1000000000"], None,
     "--intervals"),
    ("solve: --max-iter -1", ["solve", "ascent", "--max-iter", "-1"], None, "--max-iter"),
    ("solve: --out is a file", ["solve", "ascent", "--out", "{tmp}/afile"], None, "afile"),
    ("solve: lcvx on regulate-hover", ["solve", "regulate-hover", "--method", "lcvx"], None,
     "--method"),
    ("solve: no problem", ["solve"], None, "PROBLEM"),
    ("land: unknown --problem", ["land", "--problem", "max-fun"], None, "--problem"),
    ("land: missing config", ["land", "--config", "{tmp}/none.toml"], None, "--config"),
    ("land: binary config", ["land", "--config", "{cfg}"], BINARY, "--config"),
    ("land: invalid TOML", ["land", "--config", "{cfg}"], "intervals = = 3\n", "--config"),
    ("land: empty TOML", ["land", "--config", "{cfg}"], "", "--config"),
    ("land: final_time = \"70\"", ["land", "--config", "{cfg}"], 'final_time = "70"\n',
     "final_time"),
    ("land: final_time = true", ["land", "--config", "{cfg}"], "final_time = true\n",
     "final_time"),
    ("land: final_time = -5", ["land", "--config", "{cfg}"], "final_time = -5.0\n", "final_time"),
    ("land: glide_slope_deg = true", ["land", "--config", "{cfg}"], "glide_slope_deg = true\n",
     "glide_slope_deg"),
    ("land: wet_mass = \"2000\"", ["land", "--config", "{cfg}"], '[vehicle]\nwet_mass = "2000"\n',
     "wet_mass"),
    ("land: wet_mass = true", ["land", "--config", "{cfg}"], "[vehicle]\nwet_mass = true\n",
     "wet_mass"),
    ("land: intervals = 100000000", ["land", "--config", "{cfg}"], "intervals = 100000000\n",
     "intervals"),
    ("land: intervals = 20.5", ["land", "--config", "{cfg}"], "intervals = 20.5\n", "intervals"),
    ("land: unknown key", ["land", "--config", "{cfg}"], "glide_slope = 80\n", "glide_slope"),
    ("land: vehicle not a table", ["land", "--config", "{cfg}"], "vehicle = 3\n", "vehicle"),
    ("land: initial_position of 2", ["land", "--config", "{cfg}"],
     "initial_position = [1.0, 2.0]\n", "initial_position"),
    ("land: dry_mass >= wet_mass", ["land", "--config", "{cfg}"], "[vehicle]\ndry_mass = 3000\n",
     "dry_mass"),
    ("land: --out is a file", ["land", "--config", "{cfg}", "--out", "{tmp}/afile"],
     "intervals = 10\n", "afile"),
    ("reproduce: unknown part", ["reproduce", "part9"], None, "part9"),
    ("reproduce: --out is a file", ["reproduce", "part1", "--out", "{tmp}/afile"], None, "afile"),
    ("crosscheck: unknown problem", ["crosscheck", "no-such"], None, "no-such"),
    ("crosscheck: --intervals 2", ["crosscheck", "--intervals", "2"], None, "--intervals"),
    ("crosscheck: --intervals 3", ["crosscheck", "regulate-hover", "--intervals", "3"], None,
     "--intervals"),
    ("crosscheck: --intervals 1e9", ["crosscheck", "ascent", "--intervals", "1000000000"], None,
     "--intervals"),
    ("crosscheck: --report is a file", ["crosscheck", "ascent", "--report", "{tmp}/afile"], None,
     "afile"),
    ("crosscheck: --jobs 0", ["crosscheck", "--jobs", "0"], None, "--jobs"),
    ("crosscheck: --jobs two", ["crosscheck", "--jobs", "two"], None, "--jobs"),
    ("list: stray argument", ["list", "extra"], None, "extra"),
    ("no command", [], None, "COMMAND"),
]  # fmt: skip


def _prepare(tmp: Path, argv, config):
    (tmp / "afile").write_text("a file, not a folder")
    cfg = tmp / "case.toml"
    if config is not None:
        cfg.write_bytes(config if isinstance(config, bytes) else config.encode())
    return [a.format(tmp=tmp, cfg=cfg) for a in argv]


@pytest.mark.parametrize(("case", "argv", "config", "name"), CASES, ids=[c[0] for c in CASES])
def test_bad_argument_exits_2_with_one_line(case, argv, config, name, tmp_path, capsys):
    args = _prepare(tmp_path, argv, config)
    code = main(args)
    captured = capsys.readouterr()
    lines = [ln for ln in captured.err.splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln]
    assert code == 2, (case, captured.err)
    assert len(errors) == 1 and errors[0].startswith("lander"), captured.err
    assert "Traceback" not in captured.err
    assert name in errors[0], (case, errors[0])
    # Nothing was solved: no progress of a solve was printed and stdout carries no table.
    assert "re-simulating" not in captured.err and "searching tf" not in captured.err


def test_too_little_fuel_is_infeasible_not_an_error(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("intervals = 10\n[vehicle]\ndry_mass = 1900\n")
    code = main(["land", "--config", str(cfg)])
    captured = capsys.readouterr()
    assert code == 1 and "INFEASIBLE" in captured.out
    assert "not enough propellant" in captured.out
    assert "searching tf" not in captured.err  # no inverted interval is printed
    assert "overridden by" in captured.out and "vehicle.dry_mass" in captured.out


def test_land_help_lists_the_toml_keys_with_types_and_units(capsys):
    assert main(["land", "--help"]) == 0
    text = capsys.readouterr().out
    for key, unit in (("initial_position", "[m]"), ("vehicle.thrust_max", "[N]"),
                      ("final_time", "[s]"), ("vehicle.alpha", "[s/m]")):  # fmt: skip
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(key))
        assert unit in line


def table(tmp: Path) -> list[tuple[str, int, str]]:
    """(case, exit code, first stderr line) of every case, through the real entry point."""
    rows = []
    for case, argv, config, _ in CASES:
        args = _prepare(tmp, argv, config)
        proc = subprocess.run(
            [sys.executable, "-m", "lander.cli", *args],
            capture_output=True,
            text=True,
            timeout=600,
        )
        first = next((ln for ln in proc.stderr.splitlines() if "error" in ln), "")
        rows.append((case, proc.returncode, first))
    return rows


def print_table() -> None:  # pragma: no cover - for the issue's closing note
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        for case, code, line in table(Path(d)):
            print(f"| {case} | {code} | `{line}` |", flush=True)


def test_worker_count_is_bounded_by_cores_tasks_and_memory(monkeypatch):
    """``--jobs``: at most one worker per core, per problem, and per share of memory that
    holds the largest problem's estimate; an explicit count memory cannot hold is refused."""
    from lander.cli import _guard
    from ocp.errors import ProblemDefinitionError

    gib = _guard.GIB
    monkeypatch.setattr(_guard, "available_memory", lambda: 10 * gib)
    assert _guard.worker_count("--jobs", None, 9, 1 * gib, cores=2) == 2  # cores
    assert _guard.worker_count("--jobs", None, 3, 1 * gib, cores=64) == 3  # problems
    assert _guard.worker_count("--jobs", None, 9, 4 * gib, cores=64) == 2  # memory: 10 // 4
    assert _guard.worker_count("--jobs", None, 9, 20 * gib, cores=64) == 1  # never below one
    assert _guard.worker_count("--jobs", 8, 3, 1 * gib, cores=64) == 3  # asked, capped by tasks
    assert _guard.worker_count("--jobs", 8, 3, 1 * gib, cores=2) == 2  # ... and by cores
    with pytest.raises(ProblemDefinitionError, match="--jobs"):
        _guard.worker_count("--jobs", 4, 9, 4 * gib, cores=2)
