"""The Part III study: runs end to end, JSON keys present, numbers beside the report's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lander.output import OutputDir
from lander.studies import discover

# Source: seed report, Section I parameters (alpha = 0.005, m0 = 20 kg) with g = 9.8
# (seed-notes.md): the hover burn alpha m0 g [kg/s].
ALPHA_M0_G = 0.005 * 20.0 * 9.8


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = OutputDir(tmp_path_factory.mktemp("part3"))
    return discover()["part3"].run(out, progress=lambda s: None)


def test_json_has_the_issue_keys(study):
    data = json.loads(json.dumps(study.data, default=float))
    assert [e["vz_sky"] for e in data["ascent"]] == [-2.0, 0.0, 2.0]
    for e in data["ascent"]:
        assert {"vz_sky", "t1", "switch_time", "propellant", "hamiltonian_max_abs"} <= set(e)
    for manifold in ("flat", "platform"):
        assert {
            "mission_time",
            "phase_b_duration",
            "control_energy",
            "hamiltonian_tf",
            "min_altitude",
        } <= set(data["landing"][manifold])


def test_ascent_numbers_match_the_report(study):
    # Source: seed report, Section VI, Phase A: t1 = 2.39 / 2.16 / 1.98 s, switch at 59-71 %
    # of t1, propellant ~2.08 kg, H_A = 0.
    t1 = [e["t1"] for e in study.data["ascent"]]
    np.testing.assert_allclose(t1, [2.39, 2.16, 1.98], rtol=0, atol=0.006)
    for e in study.data["ascent"]:
        assert 0.585 <= e["switch_fraction"] <= 0.715
        assert e["thrust_switches"] == 1
        assert abs(e["propellant"] - 2.08) < 0.03
        # the published plant's dm/dt = -alpha dT: alpha * integral dT = -(m(t1) - m(0)), so
        # the propellant is alpha m0 g t1 - m(t1) exactly (m(0) = 0 as a deviation); the
        # study's quadrature agrees with the integrator's own mass state
        prm_alpha_hover = (e["propellant"] + e["mass_deviation_t1"]) / e["t1"]
        np.testing.assert_allclose(prm_alpha_hover, ALPHA_M0_G, rtol=1e-8)
        assert e["hamiltonian_max_abs"] < 1e-8
        assert e["singular_channels"] == ["tau"]
        assert e["starts_converged"] >= 6  # at least half of the 12 seeded starts


def test_flat_mission_matches_the_report(study):
    flat = study.data["landing"]["flat"]
    assert flat["status"] == "SOLVED"
    # Source: seed report, Section VI, "Manifold Comparison": t_f = 8.097 s, energy 215.7.
    np.testing.assert_allclose(flat["mission_time"], 8.097, rtol=0, atol=0.002)
    np.testing.assert_allclose(flat["control_energy"], 215.7, rtol=0, atol=0.1)
    # Source: issue 9, the exact M1 Phase B energy 215.66895 (re-integrating the extremal from
    # its lam(0) with solve_ivp DOP853 at rtol 1e-12 gives 215.668948); the trapezoid rule on
    # the plotted samples printed 215.692.
    np.testing.assert_allclose(flat["control_energy"], 215.66895, rtol=0, atol=2e-5)
    assert abs(flat["hamiltonian_tf"]) < 1e-8
    assert flat["min_altitude"] >= -1e-9
    np.testing.assert_allclose(flat["touchdown"], [0.0, 0.0], atol=1e-8)


def test_platform_mission_is_a_feasible_free_time_extremal_on_the_sphere(study):
    plat = study.data["landing"]["platform"]
    assert plat["status"] == "SOLVED"
    px, pz = plat["touchdown"]
    np.testing.assert_allclose(px**2 + pz**2, 25.0, atol=1e-8)  # on the r = 5 m platform
    assert abs(plat["hamiltonian_tf"]) < 1e-8
    assert plat["min_altitude_phase_b"] >= 0.0


def test_platform_report_extremal_is_found_and_is_not_the_cheapest(study):
    plat = study.data["landing"]["platform"]
    others = plat["other_free_time_extremals"]
    assert len(others) >= 1
    rep = min(others, key=lambda e: abs(e["mission_time"] - 7.315))
    # Source: seed report, Section VI, "Manifold Comparison": M2 t_f = 7.315 s, Phase B
    # energy 526.2, H_B(t_f) = 0, touchdown (0, 5).
    np.testing.assert_allclose(rep["mission_time"], 7.315, rtol=0, atol=0.002)
    np.testing.assert_allclose(rep["control_energy"], 526.2, rtol=0, atol=0.5)
    assert abs(rep["hamiltonian_tf"]) < 1e-6
    assert rep["min_altitude_phase_b"] >= 0.0
    np.testing.assert_allclose(rep["touchdown"], [0.0, 5.0], atol=1e-6)
    # ... but it costs more than the extremal we return (it is a maximum of J*(T)).
    assert rep["phase_b_cost"] > plat["phase_b_cost"] + 1.0
    branch = plat["duration_branch"]
    H = [p["hamiltonian_T"] for p in branch]
    assert any(a > 0 > b for a, b in zip(H, H[1:]))  # H(T) = dJ*/dT goes from + to -


def test_tables_and_figures(study):
    assert len(study.tables) == 2
    assert study.failures == []
    assert any("2.4x" in n for n in study.tables[1].notes)  # the erratum is shown
    names = {p.name for p in study.figures}
    assert {
        "part3_ascent.png",
        "part3_mission_plane_flat.png",
        "part3_mission_plane_platform.png",
        "part3_controls.png",
        "part3_hamiltonian.png",
        "part3_duration_branch.png",
        "part3_manifold_comparison.png",
    } <= names
    assert all(p.stat().st_size > 10_000 for p in study.figures)
