"""Direct transcriptions against the indirect (PMP) shooting, collocation and mission solvers
(the LQ agreement is in tests/guidance/direct/test_seed_problems.py)."""

from __future__ import annotations

import numpy as np
import pytest

from guidance.direct import HermiteSimpson, Radau, solve_direct
from indirect import PhaseSetup, solve_collocation, solve_mission, solve_shooting
from lander import catalogue
from ocp.models.planar import IU

# Issue 4, "Must show": 1e-6 on smooth problems, 1e-4 on the bang-bang ascent.
SMOOTH_GAP = 1e-6
BANG_BANG_GAP = 1e-4


def test_ascent_agrees_with_indirect_shooting():
    problem = catalogue.get("ascent")
    pmp = solve_shooting(problem, starts=12, seed=0, singular_controls={int(IU.tau): 0.0})
    assert pmp.success, pmp.message
    for method in (HermiteSimpson(100), Radau(100)):
        direct = solve_direct(problem, method)
        np.testing.assert_allclose(direct.cost, pmp.cost, rtol=BANG_BANG_GAP)


def test_nonlinear_hover_agrees_with_indirect_collocation_and_warm_starts_it():
    problem = catalogue.get("nonlinear-hover")
    pmp = solve_collocation(problem)
    assert pmp.success, pmp.message
    direct = solve_direct(problem, Radau(100))
    np.testing.assert_allclose(direct.cost, pmp.cost, rtol=SMOOTH_GAP)
    # The direct costate (from the NLP multipliers) is a valid warm start for the PMP BVP.
    warm = solve_collocation(problem, guess=direct.costate_trajectory())
    assert warm.success, warm.message
    np.testing.assert_allclose(warm.cost, pmp.cost, rtol=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mission-flat", "mission-platform"])
def test_missions_agree_with_indirect_shooting(name):
    mission = catalogue.get(name)
    pmp = solve_mission(
        mission,
        phases=[
            PhaseSetup(starts=12, seed=0, singular_controls={int(IU.tau): 0.0}),
            PhaseSetup(starts=8, seed=0),
        ],
    )
    assert pmp.success, pmp.message
    direct = solve_direct(catalogue.get(name), Radau(100))
    # Phase A is bang-bang, Phase B smooth: the mission cost at the bang-bang gap.
    np.testing.assert_allclose(direct.cost, pmp.cost, rtol=BANG_BANG_GAP)
    np.testing.assert_allclose(direct.phases[1].cost, pmp.phases[1].cost, rtol=SMOOTH_GAP)
