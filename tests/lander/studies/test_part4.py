"""The Part IV study (``lander reproduce part4``): runs, writes its figures, JSON keys as issue 3
fixes them, and the as-published numbers beside the report's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lander.output import OutputDir
from lander.studies import discover, part4

EFFORT_KEYS = {"lqr_linear", "lqr_nonlinear", "lqr_linear_derived", "lqr_nonlinear_derived", "pmp"}
# The report prints one decimal: +-0.05 is the rounding of its last digit.
PRINTED = 0.05


@pytest.fixture(scope="module")
def computed():
    return part4.compute()


@pytest.fixture(scope="module")
def study(computed, tmp_path_factory):
    out = OutputDir(tmp_path_factory.mktemp("part4"))
    return part4.result(computed, out)


def test_study_is_discovered():
    assert discover()["part4"] is part4


def test_json_keys_exactly_as_issue_3(study):
    data = json.loads(json.dumps(study.data))  # JSON-able
    assert set(data) == {
        "control_effort",
        "control_effort_trapezoid",  # issue 9: the report's rule, beside the accurate one
        "total_cost",
        "hamiltonian",
        "hamiltonian_drift",
        "mesh_nodes",
    }
    assert set(data["control_effort"]) == EFFORT_KEYS
    assert set(data["total_cost"]) == EFFORT_KEYS
    assert set(data["control_effort_trapezoid"]) == EFFORT_KEYS
    assert all(np.isfinite(v) for v in data["control_effort"].values())


def test_as_published_numbers_match_the_report(study):
    e, J = study.data["control_effort"], study.data["total_cost"]
    trap = study.data["control_effort_trapezoid"]
    # Source: seed report, Section VII, "Analysis": J_u = 13.2 (LQR linear), 42.9 (LQR on the
    # nonlinear plant), 39.4 (PMP); total J down 41 % for PMP versus scenario 2. The report's
    # rule is the trapezoid on the samples: it reproduces them.
    np.testing.assert_allclose(trap["lqr_linear"], 13.2, atol=PRINTED)
    np.testing.assert_allclose(trap["lqr_nonlinear"], 42.9, atol=PRINTED)
    np.testing.assert_allclose(e["pmp"], 39.4, atol=PRINTED)
    # The PMP extremal is smooth on a fine mesh: both rules agree to its accuracy.
    np.testing.assert_allclose(trap["pmp"], e["pmp"], rtol=1e-4)
    np.testing.assert_allclose(1 - J["pmp"] / J["lqr_nonlinear"], 0.41, atol=0.005)
    # Source: seed report, Section VII, "Validation": H ~ 34.7, drift O(1e-9), 219 nodes.
    np.testing.assert_allclose(study.data["hamiltonian"], 34.7, atol=PRINTED)
    assert study.data["hamiltonian_drift"] < 1e-6
    assert 197 <= study.data["mesh_nodes"] <= 241  # +-10 %: solve_bvp's refinement heuristics


def test_derived_linearization_differs_and_pmp_beats_both_lqr_laws(study):
    """PMP is optimal for the nonlinear problem: no feasible law flown on it may cost less."""
    e, J = study.data["control_effort"], study.data["total_cost"]
    assert abs(e["lqr_linear_derived"] - e["lqr_linear"]) > 1.0  # the erratum matters
    assert J["pmp"] < J["lqr_nonlinear"]
    assert J["pmp"] < J["lqr_nonlinear_derived"]


def test_tables_carry_report_values_and_figures_exist(study):
    titles = [t.title for t in study.tables]
    assert any("control effort" in t for t in titles)
    effort = study.tables[0]
    assert [row[1] for row in effort.rows[:3]] == [13.2, 42.9, 39.4]
    assert any("+g" in n for n in effort.notes)
    assert len(study.figures) == 6
    for path in study.figures:
        assert path.exists() and path.stat().st_size > 10_000


def test_certificate_passes_the_extremal_and_fails_the_lqr_laws(study):
    """Source: seed report, Section VII, "Validation": the PMP solution satisfies the
    necessary conditions; the LQR law on the nonlinear plant is not an extremal."""
    table = next(t for t in study.tables if "necessary conditions" in t.title)
    verdicts = {row[0]: (row[2], row[4], row[6]) for row in table.rows}
    assert all(v[0] == "pass" for v in verdicts.values())
    assert verdicts["hamiltonian_constant"][1:] == ("FAIL", "FAIL")
    assert verdicts["costate_equation"][1:] == ("FAIL", "FAIL")


def test_held_flight_effort_is_the_flown_controls_integral(study, computed):
    """The LQR flights hold u_k over [t_k, t_k+1): their effort is sum h u_k^T R u_k exactly
    (Source: integral of a piecewise-constant function), not the trapezoid of the samples."""
    from ocp import seed

    R = seed.nonlinear_hover_problem().quadratic_weights.R
    e = study.data["control_effort"]
    for key, scen in (
        ("lqr_linear", computed.lqr_linear),
        ("lqr_nonlinear", computed.lqr_nonlinear),
    ):
        tr = scen["published"].trajectory
        u = tr.u[:, :-1]
        exact = float(np.sum(np.diff(tr.t) * np.einsum("it,ij,jt->t", u, R, u)))
        np.testing.assert_allclose(e[key], exact, rtol=1e-12)
        assert abs(e[key] - study.data["control_effort_trapezoid"][key]) > 0.1
    assert study.failures == []
