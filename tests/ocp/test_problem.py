"""Validation of the problem vocabulary: every bad input raises before any solve, naming it."""

from __future__ import annotations

import re
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocp import (
    FixedTime,
    FreeTime,
    OptimalControlProblem,
    ProblemDefinitionError,
    TargetState,
    TerminalManifold,
    Trajectory,
)
from ocp.models import PlanarLanderParameters


def _problem(**overrides):
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    data = dict(
        name="double-integrator",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=u**2,
        initial_state=[1.0, 0.0],
        final_time=FixedTime(2.0),
        control_lower=[-1.0],
        control_upper=[1.0],
    )
    data.update(overrides)
    return OptimalControlProblem(**data)


def test_valid_problem_builds_functions():
    p = _problem(terminal=TargetState(indices=(0, 1), values=(0.0, 0.0)))
    f = p.functions
    np.testing.assert_allclose(np.array(f.f(0, [1, 2], [3], [])).ravel(), [2, 3])
    np.testing.assert_allclose(np.array(f.h(0, [1, 2], [])).ravel(), [1, 2])
    assert p.terminal_names == ("x0(tf)", "x1(tf)")
    assert p.is_autonomous


def _raises(field: str, fragment: str):
    return pytest.raises(
        ProblemDefinitionError, match=rf"^{re.escape(field)}: expected .*{fragment}"
    )


@pytest.mark.parametrize(
    ("overrides", "field", "fragment"),
    [
        ({"initial_state": [np.nan, 0.0]}, "initial_state", "finite"),
        ({"initial_state": [np.inf, 0.0]}, "initial_state", "finite"),
        ({"initial_state": [1.0, 0.0, 0.0]}, "initial_state", "2 values"),
        ({"control_lower": [1.0], "control_upper": [-1.0]}, "control_lower", "<= control_upper"),
        ({"control_lower": [np.nan]}, "control_lower", "no NaN"),
        ({"control_upper": [1.0, 2.0]}, "control_upper", "1 values"),
        ({"final_time": 3.0}, "final_time", "FixedTime"),
        ({"dynamics": ca.SX.sym("y", 3)}, "dynamics", r"shape \(2, 1\)"),
        ({"running_cost": ca.SX.sym("y", 2)}, "running_cost", "scalar"),
        ({"terminal_cost": ca.SX.sym("w", 1)}, "terminal_cost", "own symbols"),
        ({"running_cost": ca.SX.sym("w", 1)}, "running_cost", "own symbols"),
        ({"path_constraints": ca.SX.sym("w", 1)}, "path_constraints", "own symbols"),
        ({"state": ca.SX.sym("x", 2) * 2}, "state", "symbols"),
        ({"terminal": TargetState(indices=(5,), values=(0.0,))}, "terminal.indices", "indices"),
        ({"terminal": "land"}, "terminal", "TargetState"),
        ({"state_names": ("a",)}, "state_names", "2 labels"),
        ({"parameter_values": [1.0]}, "parameter_values", "0 values"),
    ],
)
def test_bad_problem_input_names_the_field(overrides, field, fragment):
    with _raises(field, fragment):
        _problem(**overrides)


def test_terminal_cost_may_not_depend_on_control():
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    with _raises("terminal_cost", "only"):
        _problem(
            state=x,
            control=u,
            dynamics=ca.vertcat(x[1], u),
            running_cost=u**2,
            terminal_cost=u[0] * x[0],
        )


def test_manifold_may_not_depend_on_control():
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    with _raises("terminal.expression", "only"):
        _problem(
            state=x,
            control=u,
            dynamics=ca.vertcat(x[1], u),
            running_cost=u**2,
            terminal=TerminalManifold(expression=x[0] + u[0]),
        )


@pytest.mark.parametrize(
    ("kwargs", "field", "fragment"),
    [
        ({"tf": 0.0}, "final_time.tf", "tf > 0"),
        ({"tf": -1.0}, "final_time.tf", "tf > 0"),
        ({"tf": np.nan}, "final_time.tf", "finite"),
    ],
)
def test_fixed_time_validation(kwargs, field, fragment):
    with _raises(field, fragment):
        FixedTime(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field", "fragment"),
    [
        ({"guess": 1.0}, "final_time.bounds", "bounds"),
        ({"guess": 1.0, "bounds": (2.0, 1.0)}, "final_time.bounds", "lo <= hi"),
        ({"guess": 1.0, "bounds": (0.0, 1.0)}, "final_time.bounds", "lo > 0"),
        ({"guess": 5.0, "bounds": (1.0, 2.0)}, "final_time.guess", r"\[1.0, 2.0\]"),
        ({"guess": 1.0, "bounds": (1.0,)}, "final_time.bounds", "pair"),
    ],
)
def test_free_time_validation(kwargs, field, fragment):
    with _raises(field, fragment):
        FreeTime(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field", "fragment"),
    [
        ({"inertia": 0.0}, "inertia", "> 0"),
        ({"inertia": -1.0}, "inertia", "> 0"),
        ({"wet_mass": -20.0}, "wet_mass", "> 0"),
        ({"dry_mass": 0.0}, "dry_mass", "> 0"),
        ({"dry_mass": 20.0}, "dry_mass", "dry_mass < wet_mass"),
        ({"dry_mass": 25.0}, "dry_mass", "dry_mass < wet_mass"),
        ({"gravity": np.nan}, "gravity", "finite"),
        ({"alpha": -0.1}, "alpha", ">= 0"),
        ({"thrust_min": 400.0}, "thrust_min", "<= thrust_max"),
        ({"torque_min": 40.0}, "torque_min", "<= torque_max"),
    ],
)
def test_lander_parameter_validation(kwargs, field, fragment):
    with _raises(field, fragment):
        PlanarLanderParameters(**kwargs)


def test_replace_revalidates():
    p = _problem()
    with _raises("initial_state", "finite"):
        replace(p, initial_state=np.array([np.nan, 1.0]))
    q = p.with_initial_state([2.0, -1.0])
    np.testing.assert_array_equal(q.initial_state, [2.0, -1.0])
    np.testing.assert_array_equal(p.initial_state, [1.0, 0.0])  # the original is untouched


# -- property tests --------------------------------------------------------------------------
finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(lo=finite, hi=finite)
def test_box_accepted_iff_ordered(lo, hi):
    if lo <= hi:
        p = _problem(control_lower=[lo], control_upper=[hi])
        assert p.control_lower[0] <= p.control_upper[0]
    else:
        with _raises("control_lower", "<= control_upper"):
            _problem(control_lower=[lo], control_upper=[hi])


@settings(max_examples=60, deadline=None)
@given(
    lo=st.floats(-10, 10, allow_nan=False),
    hi=st.floats(-10, 10, allow_nan=False),
    guess=st.floats(-10, 10, allow_nan=False),
)
def test_free_time_accepted_iff_valid(lo, hi, guess):
    valid = 0 < lo <= guess <= hi
    if valid:
        ft = FreeTime(guess=guess, bounds=(lo, hi))
        assert ft.bounds[0] <= ft.guess <= ft.bounds[1]
    else:
        with pytest.raises(ProblemDefinitionError, match=r"^final_time\."):
            FreeTime(guess=guess, bounds=(lo, hi))


@settings(max_examples=60, deadline=None)
@given(
    x0=st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=2, max_size=2)
)
def test_initial_state_accepted_iff_finite(x0):
    if np.all(np.isfinite(x0)):
        np.testing.assert_array_equal(_problem(initial_state=x0).initial_state, x0)
    else:
        with _raises("initial_state", "finite"):
            _problem(initial_state=x0)


@settings(max_examples=60, deadline=None)
@given(
    dry=st.floats(-50, 50, allow_nan=False),
    wet=st.floats(-50, 50, allow_nan=False),
    inertia=st.floats(-5, 5, allow_nan=False),
)
def test_mass_and_inertia_accepted_iff_physical(dry, wet, inertia):
    valid = inertia > 0 and wet > 0 and 0 < dry < wet
    if valid:
        prm = PlanarLanderParameters(dry_mass=dry, wet_mass=wet, inertia=inertia)
        assert prm.dry_mass < prm.wet_mass
    else:
        with pytest.raises(ProblemDefinitionError, match=r"^(dry_mass|wet_mass|inertia):"):
            PlanarLanderParameters(dry_mass=dry, wet_mass=wet, inertia=inertia)


def test_trajectory_validation_and_interpolation():
    t = np.linspace(0, 1, 5)
    traj = Trajectory(t=t, x=np.vstack([t, 2 * t]), u=t[None, :] ** 2)
    np.testing.assert_allclose(traj(0.5), [0.5, 1.0])
    np.testing.assert_allclose(traj.control_at([0.0, 1.0]), [[0.0, 1.0]])
    with _raises("x", r"shape \(n, 5\)"):
        Trajectory(t=t, x=np.zeros((2, 4)), u=np.zeros((1, 5)))
    with _raises("t", "non-decreasing"):
        Trajectory(t=t[::-1], x=np.zeros((2, 5)), u=np.zeros((1, 5)))
    with _raises("u", "finite"):
        Trajectory(t=t, x=np.zeros((2, 5)), u=np.full((1, 5), np.nan))


# -- quadratic weights: a typed record of the cost's weights, consistent with the cost -------
def _quadratic_cost_matches(problem, rng) -> None:
    """L(t, x, u) = x^T Q x + u^T R u and phi = x^T Qf x at random points, with the record's
    weights (the cost expressions are what the solvers use; the record must agree)."""
    w, fun, p = problem.quadratic_weights, problem.functions, problem.parameter_values
    for _ in range(3):
        x, u = rng.normal(size=problem.n_x), rng.normal(size=problem.n_u)
        np.testing.assert_allclose(
            float(fun.L(0.3, x, u, p)), x @ w.Q @ x + u @ w.R @ u, rtol=1e-12
        )
        np.testing.assert_allclose(float(fun.phi(1.0, x, p)), x @ w.Qf @ x, rtol=1e-12, atol=0)


def test_seed_problems_carry_the_weights_of_their_quadratic_cost():
    from ocp import seed

    rng = np.random.default_rng(0)
    _quadratic_cost_matches(seed.nonlinear_hover_problem(), rng)
    _quadratic_cost_matches(seed.landing_problem("platform"), rng)
    lq = seed.regulation_problem(trim="hover", linearization="published", tf=2.0)
    _quadratic_cost_matches(lq, rng)
    # a fuel cost is linear in the thrust: no quadratic weights to carry
    assert seed.landing_problem("flat", cost="fuel").quadratic_weights is None


def test_quadratic_weights_are_checked_against_the_problem():
    from ocp import QuadraticWeights

    prob = _problem()
    with pytest.raises(ProblemDefinitionError) as err:
        replace(prob, quadratic_weights=QuadraticWeights(Q=np.eye(prob.n_x + 1), R=np.eye(1)))
    assert err.value.field == "quadratic_weights.Q"
    with pytest.raises(ProblemDefinitionError) as err:
        QuadraticWeights(Q=np.eye(2), R=np.ones((1, 2)))
    assert err.value.field == "quadratic_weights.R"
    with pytest.raises(ProblemDefinitionError) as err:
        replace(prob, quadratic_weights={"R": np.eye(1)})
    assert err.value.field == "quadratic_weights"
    w = QuadraticWeights(Q=np.eye(2), R=np.eye(1))
    np.testing.assert_array_equal(w.Qf, np.zeros((2, 2)))  # no terminal weight given
