"""Problems pickle (issue 22): the CasADi fields of one problem go through one serializer.

After the round trip the expressions depend on the unpickled symbols themselves, the problem's
Functions serialise to the same text (the same numerics), derived caches are rebuilt rather
than pickled, and a solve of the copy gives the original's cost.
"""

from __future__ import annotations

import pickle
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from guidance.direct import HermiteSimpson, clear_cache, solve_direct
from lander import catalogue
from ocp.landing import PoweredDescentProblem
from ocp.problem import MultiPhaseProblem, OptimalControlProblem, TerminalManifold
from tests.pickling import assert_same, problem_function, round_trip, user_problem


def _phases(problem) -> tuple[OptimalControlProblem, ...]:
    return problem.phases if isinstance(problem, MultiPhaseProblem) else (problem,)


@pytest.mark.parametrize("name", catalogue.names())
def test_every_catalogue_problem_round_trips(name):
    problem = catalogue.get(name)
    back = round_trip(problem)
    assert type(back) is type(problem) and back is not problem
    if isinstance(problem, PoweredDescentProblem):  # numbers only: by value, still read-only
        assert_same(problem, back)
        assert not back.initial_position.flags.writeable
        assert_same(problem.to_ocp(60.0), back.to_ocp(60.0))
        return
    assert back.name == problem.name
    for a, b in zip(_phases(problem), _phases(back), strict=True):
        assert_same(a, b)
        assert ca.depends_on(b.dynamics, b.state) and ca.depends_on(b.dynamics, b.control)
        # the very symbols, not look-alikes: the originals are not in the copy's expressions
        assert not ca.depends_on(b.dynamics, a.state)


def test_a_user_problem_keeps_its_symbols_shared():
    """Free tf, a parameter, a terminal manifold and a path constraint, all in the symbols."""
    problem = user_problem()
    back = round_trip(problem)
    assert_same(problem, back)
    assert isinstance(back.terminal, TerminalManifold)
    assert back.terminal.names == ("at_target", "at_rest")
    assert back.final_time == problem.final_time and back.final_time.is_free
    assert ca.depends_on(back.dynamics, back.parameters)
    assert ca.depends_on(back.path_constraints, back.state)
    assert ca.depends_on(back.terminal.expression, back.state)
    assert ca.depends_on(back.running_cost, back.control)
    assert not ca.depends_on(back.path_constraints, problem.state)
    assert back.meta == {"owner": "a user"} and back.path_constraint_names == ("speed",)
    # numerically the same functions, evaluated through the rebuilt ProblemFunctions
    args = (0.3, [0.2, 0.5], 1.1, back.parameter_values)
    assert float(back.functions.g(*args)) == float(problem.functions.g(*args)) == 0.5 - 0.9
    np.testing.assert_array_equal(back.functions.f(*args), problem.functions.f(*args))


def test_expressions_serialised_one_by_one_would_not_share_their_symbols():
    """Why a problem packs its fields through one serializer: serialised separately, the
    dynamics come back in symbols of their own, which the unpickled state is not."""
    problem = user_problem()
    x = ca.SX.deserialize(problem.state.serialize())
    f = ca.SX.deserialize(problem.dynamics.serialize())
    assert not ca.depends_on(f, x)
    back = round_trip(problem)
    assert ca.depends_on(back.dynamics, back.state)


def test_derived_functions_are_rebuilt_not_pickled():
    problem = user_problem()
    size = len(pickle.dumps(problem))
    assert problem.functions.f.n_in() == 4  # builds the cached Functions
    assert "functions" in vars(problem)
    assert len(pickle.dumps(problem)) == size
    back = round_trip(problem)
    assert "functions" not in vars(back)
    assert back.functions.f.serialize() == problem.functions.f.serialize()


def test_phases_that_share_symbols_still_share_them():
    """A mission whose two phases are one model with two costs: one serializer for both."""
    first = user_problem()
    second = replace(first, name="second", running_cost=first.control**2)
    mission = MultiPhaseProblem(name="two-costs", phases=(first, second), description="user")
    back = round_trip(mission)
    assert (back.name, back.description, len(back.phases)) == ("two-costs", "user", 2)
    a, b = back.phases
    assert ca.depends_on(b.dynamics, a.state) and ca.depends_on(b.running_cost, a.control)
    for original, copy in zip(mission.phases, back.phases):
        assert_same(original, copy)


def test_a_terminal_manifold_alone_round_trips():
    x = ca.SX.sym("x", 2)
    manifold = TerminalManifold(expression=ca.vertcat(x[0] ** 2 + x[1] ** 2 - 1), names=("ring",))
    back = round_trip(manifold)
    assert back.names == ("ring",) and str(back.expression) == str(manifold.expression)


def test_the_unpickled_problem_solves_to_the_same_cost():
    """The copy's NLP is built anew (cache cleared) and IPOPT returns the same optimum."""
    problem = user_problem(speed_limit=0.6)  # the speed limit is active
    method = HermiteSimpson(intervals=20)
    first = solve_direct(problem, method)
    assert first.success, first.message
    clear_cache()
    again = solve_direct(round_trip(problem), method)
    assert again.success and not again.stats.extra["cached_build"]
    assert again.cost == pytest.approx(first.cost, rel=1e-12, abs=0)
    np.testing.assert_allclose(again.trajectory.x, first.trajectory.x, rtol=1e-12, atol=1e-14)
    assert problem_function(round_trip(problem)).serialize() == (
        problem_function(problem).serialize()
    )
