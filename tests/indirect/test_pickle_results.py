"""Indirect results and PMP systems pickle (issue 22), their data exactly.

What does not cross: a trajectory's own interpolant (`ocp.Trajectory.dense`) and a multi-arc
result's ``interpolant`` (closures over the solver), and the Riccati law's memos; a PMP system
pickles as what it is built from and derives its Functions again on first use.
"""

from __future__ import annotations

import numpy as np
import pytest

from crosscheck import recover_costate
from guidance.direct import HermiteSimpson, solve_direct
from indirect import (
    PhaseSetup,
    PMPSystem,
    pmp_system,
    powered_descent_minimiser,
    solve_collocation,
    solve_mission,
    solve_multiarc,
    solve_riccati,
    solve_shooting,
)
from ocp.classics import bryson_denham_problem
from ocp.problem import MultiPhaseProblem
from ocp.seed.mars import mars_min_fuel
from tests.indirect.test_multiarc import _boundary_structure, _unconstrained_guess
from tests.indirect.test_shooting import _back_home, _double_integrator
from tests.pickling import assert_same, round_trip, user_problem
from tests.problems import ScalarLQ


@pytest.fixture(scope="module")
def costate_guess():
    problem = user_problem()
    direct = solve_direct(problem, HermiteSimpson(intervals=20))
    return problem, direct.final_time, recover_costate(problem, direct).trajectory


def test_a_riccati_result_round_trips_and_its_law_evaluates_the_same():
    result = solve_riccati(ScalarLQ().problem())
    back = round_trip(result)
    assert_same(result, back)  # the sweep's dense solution too, bit for bit
    assert not any(k.startswith("_law") for k in vars(back.sweep))
    for t in (0.0, 0.37, result.trajectory.tf):
        assert np.array_equal(back.sweep.control(t, [0.4]), result.sweep.control(t, [0.4]))


def test_a_collocation_result_round_trips(costate_guess):
    problem, _, guess = costate_guess
    result = solve_collocation(problem, guess=guess)
    assert result.success, result.message
    back = round_trip(result)
    assert_same(result, back)
    assert result.trajectory.interpolation == "dense"
    assert back.trajectory.interpolation == "linear"  # solve_bvp's interpolant stays behind


def test_a_shooting_result_round_trips(costate_guess):
    problem, tf, guess = costate_guess
    result = solve_shooting(problem, initial_costate=guess.costate[:, 0], tf=tf)
    assert result.success, result.message
    back = round_trip(result)
    assert_same(result, back)
    assert np.array_equal(back.initial_costate, result.initial_costate)


def test_a_mission_result_round_trips():
    mission = MultiPhaseProblem(name="there-and-back", phases=(_double_integrator(), _back_home()))
    setups = [PhaseSetup(initial_costate=[-1.0, -1.0], tf=1.5),
              PhaseSetup(initial_costate=[1.0, 1.0], tf=1.5)]  # fmt: skip
    result = solve_mission(mission, phases=setups)
    assert result.success, result.message
    back = round_trip(result)
    assert_same(result, back)
    assert [p.final_time for p in back.phases] == [p.final_time for p in result.phases]


def test_a_multiarc_result_round_trips_without_its_interpolant():
    result = solve_multiarc(
        bryson_denham_problem(1.0 / 9.0), _boundary_structure(), _unconstrained_guess()
    )
    assert result.success, result.message
    assert callable(result.interpolant)
    back = round_trip(result)
    assert_same(result, back)
    assert back.interpolant is None
    assert [j.eta for j in back.junctions] == [j.eta for j in result.junctions]


def test_a_pmp_system_is_derived_again_on_first_use():
    system = pmp_system(user_problem())
    back = round_trip(system)
    assert isinstance(back, PMPSystem) and "H" not in vars(back)
    for name in ("H", "Hx", "control", "canonical", "canonical_jacobian", "terminal"):
        assert getattr(back, name).serialize() == getattr(system, name).serialize(), name
    assert back.structure == system.structure and back.n_nu == system.n_nu


def test_a_pmp_system_with_the_landing_minimiser_pickles():
    """The thrust-annulus laws are partials of module-level functions, not closures."""
    landing = mars_min_fuel(20)
    for smoothing in (0.0, 1e-3):
        minimiser = powered_descent_minimiser(landing, smoothing=smoothing)
        system = PMPSystem(landing.to_ocp(60.0), minimiser=minimiser)
        back = round_trip(system)
        assert back.control.serialize() == system.control.serialize()
        if smoothing == 0:
            assert back.supplied_switching.serialize() == system.supplied_switching.serialize()
