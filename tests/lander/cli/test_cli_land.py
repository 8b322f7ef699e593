"""``lander land``: JSON keys, TOML overrides, unknown keys, figures, failure exit code."""

from __future__ import annotations

import json

import pytest

from lander import catalogue
from lander.cli import main
from lander.cli.land import JSON_KEYS
from ocp.landing import PoweredDescentProblem

# Source: issue 5, the --json contract.
EXPECTED_KEYS = {
    "problem",
    "status",
    "final_time",
    "fuel",
    "landing_error",
    "lossless_gap",
    "resimulation_miss",
    "solves",
    "solver_time",
    "total_time",
}


def _json(capsys, argv):
    code = main(argv)
    return code, json.loads(capsys.readouterr().out)


def test_catalogue_entries_are_convex_landing_problems():
    for name in ("mars-min-fuel", "mars-min-error"):
        e = catalogue.entry(name)
        assert e.kind == "convex" and isinstance(e.build(), PoweredDescentProblem)


def test_default_json(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("intervals = 20\n")
    code, out = _json(capsys, ["land", "--json", "--config", str(cfg)])
    assert code == 0
    assert set(out) == EXPECTED_KEYS == set(JSON_KEYS)
    assert out["problem"] == "mars-min-fuel" and out["status"] == "SOLVED"
    assert out["lossless_gap"] <= 1e-6 and out["solves"] <= 13
    assert 0 < out["fuel"] <= 400 and out["resimulation_miss"] < 5.0
    assert 0 < out["solver_time"] <= out["total_time"]


def test_toml_overrides_fields_and_vehicle(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "initial_position = [1500.0, 100.0, 1800.0]\n"
        "initial_velocity = [-70.0, 0.0, 90.0]\n"
        "glide_slope_deg = 80.0\n"
        "intervals = 20\n"
        "final_time = 76.0\n"
        "[vehicle]\nwet_mass = 1950.0\n"
    )
    code, out = _json(capsys, ["land", "--problem", "min-error", "--json", "--config", str(cfg)])
    assert code == 0 and out["problem"] == "mars-min-error"
    assert out["final_time"] == 76.0  # fixed tf: no search
    assert out["solves"] == 2  # P3 then P4


def test_unknown_keys_exit_2_and_are_named(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("intervals = 20\nglide_slope = 80\n[vehicle]\nisp = 225\n")
    assert main(["land", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "glide_slope" in err and "vehicle.isp" in err


def test_bad_value_exits_2(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("intervals = 1\n")
    assert main(["land", "--config", str(cfg)]) == 2
    assert "intervals" in capsys.readouterr().err


def test_infeasible_tf_exits_1_with_a_status(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("intervals = 20\nfinal_time = 30.0\n")
    code, out = _json(capsys, ["land", "--json", "--config", str(cfg)])
    assert code == 1 and out["status"] == "INFEASIBLE" and out["fuel"] is None


def test_table_and_figures(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("intervals = 15\n")
    mine = tmp_path / "out" / "mass.png"
    mine.parent.mkdir()
    mine.write_text("the user's file")
    assert main(["land", "--config", str(cfg), "--out", str(tmp_path / "out")]) == 0
    text = capsys.readouterr()
    assert "lossless gap" in text.out and "re-simulating" in text.err
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"trajectory.png", "thrust.png", "mass-2.png", "fuel_vs_tf.png"} <= names
    assert mine.read_text() == "the user's file"  # never overwritten


@pytest.mark.parametrize("value", ["false"])
def test_false_disables_an_optional_constraint(capsys, tmp_path, value):
    cfg = tmp_path / "c.toml"
    cfg.write_text(f"intervals = 20\nglide_slope_deg = {value}\n")
    code, out = _json(capsys, ["land", "--json", "--config", str(cfg)])
    assert code == 0 and out["status"] == "SOLVED"
