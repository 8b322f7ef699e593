"""Failure paths: infeasibility, iteration limits, the fallback ladder, strict mode, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import guidance.direct.transcription as transcription_module
from guidance.direct import (
    DirectTranscription,
    HermiteSimpson,
    IpoptOptions,
    Radau,
    Trapezoidal,
    solve_direct,
)
from ocp import ProblemDefinitionError, SolveFailedError, Status, Trajectory
from tests.problems import MinimumTimeDoubleIntegrator, ScalarLQ


def test_infeasible_problem_returns_a_failure_status_and_no_exception():
    # T* = 2 s (closed form) cannot be met with tf <= 1 s.
    problem = MinimumTimeDoubleIntegrator().problem(bounds=(0.5, 1.0))
    result = solve_direct(problem, HermiteSimpson(50))
    assert result.status is Status.INFEASIBLE
    assert not result.success
    assert "Infeasible" in result.message
    assert result.trajectory is not None and np.all(np.isfinite(result.trajectory.x))
    with pytest.raises(SolveFailedError) as err:
        result.raise_if_failed()
    assert err.value.result is result


def test_iteration_limit_returns_max_iterations_with_the_last_iterate():
    problem = MinimumTimeDoubleIntegrator().problem()
    optimum = solve_direct(problem, HermiteSimpson(50))
    limited = solve_direct(problem, HermiteSimpson(50), options=IpoptOptions(max_iter=3))
    assert limited.status is Status.MAX_ITERATIONS
    assert limited.stats.iterations == 3
    x_last = limited.trajectory.x
    # the last iterate: moved away from the default guess, not yet at the optimum
    guess = DirectTranscription(problem, HermiteSimpson(50))._default_guess(problem.initial_state)
    assert np.max(np.abs(x_last - guess(limited.trajectory.t))) > 1e-3
    assert np.max(np.abs(x_last - optimum.trajectory.x)) > 1e-3
    assert limited.cost is not None and np.isfinite(limited.cost)
    with pytest.raises(SolveFailedError):
        limited.raise_if_failed()
    # and a warm start from it (primal + multipliers) finishes the job
    resumed = limited.transcription.solve(guess=limited, options=IpoptOptions())
    assert resumed.success
    # rtol: both meet IPOPT's tol 1e-8 on a bang-bang NLP whose cost is flat to ~1e-7 at the
    # optimum (measured difference 1.1e-7)
    np.testing.assert_allclose(resumed.cost, optimum.cost, rtol=1e-6)


def test_success_passes_raise_if_failed_through():
    result = solve_direct(ScalarLQ().problem(), Trapezoidal(20))
    assert result.raise_if_failed() is result


def test_fallback_ladder_is_tried_and_recorded(monkeypatch):
    # Make MAX_ITERATIONS retryable so a deterministic failure (3 iterations where the solve
    # needs ~15) walks the ladder: adaptive mu, then a relaxed solve.
    monkeypatch.setattr(transcription_module, "_RETRY", frozenset({Status.MAX_ITERATIONS}))
    problem = MinimumTimeDoubleIntegrator().problem()
    options = IpoptOptions(max_iter=2)
    result = solve_direct(problem, HermiteSimpson(50), options=options)
    assert result.status is Status.MAX_ITERATIONS
    stages = [a.stage for a in result.attempts]
    assert stages[:3] == ["default", "mu_strategy=adaptive", "relaxed"]
    assert result.stats.iterations == sum(a.iterations for a in result.attempts)
    # every attempt is bounded by the user's own iteration limit
    assert all(a.iterations <= 2 for a in result.attempts)
    assert "fallback" in result.detail


def test_fallback_can_be_switched_off(monkeypatch):
    monkeypatch.setattr(transcription_module, "_RETRY", frozenset({Status.MAX_ITERATIONS}))
    result = solve_direct(
        MinimumTimeDoubleIntegrator().problem(),
        HermiteSimpson(50),
        options=IpoptOptions(max_iter=2, fallback=False),
    )
    assert [a.stage for a in result.attempts] == ["default"]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"method": "hermite-simpson"}, "method"),
        ({"options": {"tol": 1e-6}}, "options"),
    ],
)
def test_bad_arguments_raise_before_any_solve(kwargs, field):
    with pytest.raises(ProblemDefinitionError) as err:
        DirectTranscription(ScalarLQ().problem(), **kwargs)
    assert err.value.field == field


def test_bad_problem_type():
    with pytest.raises(ProblemDefinitionError) as err:
        solve_direct("scalar-lq")
    assert err.value.field == "problem"


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Trapezoidal(0), "intervals"),
        (lambda: HermiteSimpson(2.5), "intervals"),
        (lambda: Radau(10, degree=0), "degree"),
        (lambda: IpoptOptions(tol=-1.0), "options.tol"),
        (lambda: IpoptOptions(max_iter=-1), "options.max_iter"),
        (lambda: IpoptOptions(mu_strategy="adaptiv"), "options.mu_strategy"),
        (lambda: IpoptOptions(print_level=20), "options.print_level"),
    ],
)
def test_bad_method_and_option_values(make, field):
    with pytest.raises(ProblemDefinitionError) as err:
        make()
    assert err.value.field == field


def test_option_typos_fail_at_construction():
    with pytest.raises(TypeError):
        IpoptOptions(tolerance=1e-6)  # the field is `tol`


def test_bad_solve_inputs():
    tr = DirectTranscription(ScalarLQ().problem(), Trapezoidal(10))
    with pytest.raises(ProblemDefinitionError) as err:
        tr.solve(initial_state=[1.0, 2.0])
    assert err.value.field == "initial_state"
    with pytest.raises(ProblemDefinitionError) as err:
        tr.solve(initial_state=[np.nan])
    assert err.value.field == "initial_state"
    bad = Trajectory(t=[0, 1], x=np.zeros((2, 2)), u=np.zeros((1, 2)))
    with pytest.raises(ProblemDefinitionError) as err:
        tr.solve(guess=bad)
    assert err.value.field == "guess"
    with pytest.raises(ProblemDefinitionError) as err:
        tr.solve(guess=np.zeros(3))
    assert err.value.field == "guess"
    with pytest.raises(ProblemDefinitionError) as err:
        tr.solve(tf=-1.0)
    assert err.value.field == "tf"
    free = DirectTranscription(MinimumTimeDoubleIntegrator().problem(), Trapezoidal(10))
    with pytest.raises(ProblemDefinitionError) as err:
        free.solve(tf=2.0)
    assert err.value.field == "tf"


def test_unknown_ipopt_option_names_the_field():
    with pytest.raises(ProblemDefinitionError) as err:
        solve_direct(
            ScalarLQ().problem(), Trapezoidal(10), options=IpoptOptions(extra={"no_such": 1})
        )
    assert err.value.field == "options.extra"


def test_rejected_ipopt_option_value_names_the_field():
    # A value IPOPT rejects when CasADi hands it the options.
    with pytest.raises(ProblemDefinitionError) as err:
        solve_direct(
            ScalarLQ().problem(),
            Trapezoidal(10),
            options=IpoptOptions(extra={"linear_solver": "no_such_solver"}),
        )
    assert err.value.field == "options.extra"


def test_linear_solver_rejected_at_solve_time_is_bad_input_not_a_crash():
    # HSL's ma97 is absent from the IPOPT that CasADi's wheels ship; IPOPT then reports
    # Invalid_Option from the solve. Where HSL is installed the solve simply succeeds.
    try:
        result = solve_direct(
            ScalarLQ().problem(),
            Trapezoidal(10),
            options=IpoptOptions(extra={"linear_solver": "ma97"}),
        )
    except ProblemDefinitionError as err:
        assert err.field == "options.extra"
    else:
        assert result.success
