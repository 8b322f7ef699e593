"""The seed mission (minimum-time ascent, then landing) solved phase by phase."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from guidance.direct import (
    DirectMultipleShooting,
    HermiteSimpson,
    MultiPhaseResult,
    Radau,
    Trapezoidal,
    solve_direct,
)
from lander import catalogue
from ocp import ProblemDefinitionError
from ocp.models.planar import IX
from tests.ascent_reference import ascent_reference

# Transcriptions of both phases. Trapezoidal is second order: 200 intervals to resolve the
# ascent's switch to the bang-bang gap (1e-4) that the other three reach at 100.
METHODS = {
    "hermite-simpson": HermiteSimpson(100),
    "radau": Radau(100),
    "multiple-shooting": DirectMultipleShooting(100),
    "trapezoidal": Trapezoidal(200),
}


@functools.cache
def _solve(name, method):
    return solve_direct(catalogue.get(name), METHODS[method])


def _energy(problem, result):
    tr = result.trajectory
    R = problem.quadratic_weights.R
    return np.trapezoid(np.einsum("in,ij,jn->n", tr.u, R, tr.u), tr.t)


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("name", ["mission-flat", "mission-platform"])
def test_mission_phases_link_and_satisfy_their_constraints(name, method):
    mission = catalogue.get(name)
    result = _solve(name, method)
    assert isinstance(result, MultiPhaseResult)
    assert result.success, result.message
    a, b = result.phases
    # linkage: phase B starts exactly where phase A ends
    np.testing.assert_allclose(b.trajectory.x[:, 0], a.trajectory.x[:, -1], rtol=0, atol=1e-9)
    # the totals are the sums of the phases
    np.testing.assert_allclose(result.cost, a.cost + b.cost, rtol=1e-14)
    np.testing.assert_allclose(result.final_time, a.final_time + b.final_time, rtol=1e-14)
    np.testing.assert_allclose(result.trajectory.tf, result.final_time, rtol=1e-14)
    # the mission clock: phase B starts at phase A's end, where the trajectory's handoff is
    assert result.phase_start_times[0] == 0.0
    np.testing.assert_allclose(result.phase_start_times[1], a.final_time, rtol=1e-14)
    handoff = np.flatnonzero(np.diff(result.trajectory.t) == 0)
    np.testing.assert_allclose(result.trajectory.t[handoff], result.phase_start_times[1:])
    # p_z >= 0 on both phases, and phase B ends on its manifold
    assert result.trajectory.x[IX.pz].min() >= -1e-7
    h = mission.phases[1].functions.h
    np.testing.assert_allclose(
        np.ravel(h(b.final_time, b.trajectory.x[:, -1], []).full()), 0.0, atol=1e-7
    )
    # phase A is the ascent, the bang-bang reference's t1
    t1, _ = ascent_reference(mission.phases[0])
    np.testing.assert_allclose(a.final_time, t1, rtol=1e-4)


@pytest.mark.parametrize("name", ["mission-flat", "mission-platform"])
def test_mission_costs_agree_across_transcriptions(name):
    # Hermite-Simpson and Radau agree to the smooth gap on Phase B (measured 7e-9); RK4
    # multiple shooting to 1e-5 on the whole mission (measured 7e-7); the trapezoidal gap to
    # them falls at second order (measured 5.3e-4 at 100 intervals, 1.4e-4 at 200).
    hs, radau = _solve(name, "hermite-simpson"), _solve(name, "radau")
    np.testing.assert_allclose(hs.phases[1].cost, radau.phases[1].cost, rtol=1e-6)
    np.testing.assert_allclose(_solve(name, "multiple-shooting").cost, radau.cost, rtol=1e-5)
    gap = [
        abs(solve_direct(catalogue.get(name), Trapezoidal(n)).cost - radau.cost) for n in (100, 200)
    ]
    np.testing.assert_allclose(np.log2(gap[0] / gap[1]), 2.0, atol=0.5)


@pytest.mark.parametrize("method", ["hermite-simpson", "radau"])
def test_flat_mission_reproduces_the_report(method):
    mission = catalogue.get("mission-flat")
    result = _solve("mission-flat", method)
    a, b = result.phases
    # Source: seed report Sec. VI table / seed-notes.md "What reproduces", Part III-B (M1):
    # t1 = 2.158 s, mission time t_f = 8.097 s, Phase B energy int u^T R u dt = 215.7.
    np.testing.assert_allclose(a.final_time, 2.158, rtol=0, atol=5e-4)
    # The printed 8.097 carries the report's shooting tolerance (1e-5 residuals): 2e-3 s.
    np.testing.assert_allclose(result.final_time, 8.097, rtol=0, atol=2e-3)
    np.testing.assert_allclose(_energy(mission.phases[1], b), 215.7, rtol=0, atol=0.1)


def test_platform_mission_lands_on_the_platform_top():
    # The report prints t_f = 7.315 s and energy 526.2 for M2 (seed-notes.md). The direct NLP,
    # from every guess tried (durations 3-8 s, end points around the circle), converges to a
    # different extremal: straight down onto the top of the platform, x(tf) = (0, 5). That is a
    # geometric fact checked here; the comparison of the two extremals is in the issue report.
    result = _solve("mission-platform", "radau")
    xf = result.phases[1].trajectory.x[:, -1]
    np.testing.assert_allclose(xf[[IX.px, IX.pz]], [0.0, 5.0], rtol=0, atol=1e-6)


def test_wrong_number_of_phase_guesses():
    with pytest.raises(ProblemDefinitionError) as err:
        solve_direct(catalogue.get("mission-flat"), Radau(10), guess=[None])
    assert err.value.field == "guess"


def test_joint_transcription_agrees_with_the_sequential_mission():
    # The ascent's end state is fixed except for its mass, so the total cost can only gain
    # through the mass coupling: the joint optimum equals the sequential one to within the
    # NLP tolerance (IPOPT tol 1e-8 on a cost scaled by ~2e3 -> ~1e-7 relative), and is never
    # worse than it by more than that.
    mission = catalogue.get("mission-flat")
    seq = _solve("mission-flat", "hermite-simpson")
    joint = solve_direct(mission, METHODS["hermite-simpson"], phases="joint")
    assert joint.success, joint.message
    assert joint.stats.extra["semantics"] == "joint"
    np.testing.assert_allclose(joint.cost, seq.cost, rtol=1e-7)
    a, b = joint.phases
    # the linkage is a constraint of the joint NLP
    np.testing.assert_allclose(b.trajectory.x[:, 0], a.trajectory.x[:, -1], rtol=0, atol=1e-8)
    assert b.multipliers["initial"].values.shape == (7, 1)
    np.testing.assert_allclose(a.final_time, seq.phases[0].final_time, rtol=1e-5)


def test_unknown_phase_semantics():
    with pytest.raises(ProblemDefinitionError) as err:
        solve_direct(catalogue.get("mission-flat"), Radau(10), phases="parallel")
    assert err.value.field == "phases"
