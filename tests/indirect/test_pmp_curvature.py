"""The stationary-point law is used only where it minimises H: curvature refusal, minimiser=."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from guidance.direct import HermiteSimpson, solve_direct
from indirect import (
    CollocationOptions,
    PMPSystem,
    SingleShooting,
    pmp_system,
    solve_collocation,
    solve_shooting,
)
from ocp import FixedTime, OptimalControlProblem
from ocp.errors import ProblemDefinitionError


def concave_problem() -> OptimalControlProblem:
    """``dx/dt = u``, ``J = x(1)^2 + int_0^1 (x^2 - u^2) dt``, ``x(0) = 1``, ``|u| <= 1``.

    Source (closed form): for |u| <= 1, -u^2 >= -1 and x(t) >= 1 - t >= 0, so
    ``J >= int_0^1 ((1 - t)^2 - 1) dt + 0 = -2/3``, attained by ``u = -1``: J* = -2/3, with
    costate ``p' = -2x, p(1) = 2 x(1) = 0``, i.e. ``p = (1 - t)^2``. The stationary point of
    ``H = x^2 - u^2 + p u`` (d2H/du2 = -2) maximises H; before issue 9 collocation returned
    SOLVED at u = +1, ``J = int (1 + t)^2 - 1 dt + 4 = 16/3``.
    """
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return OptimalControlProblem(
        name="concave-in-u",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x**2 - u**2,
        terminal_cost=x**2,
        initial_state=[1.0],
        final_time=FixedTime(1.0),
        control_lower=[-1.0],
        control_upper=[1.0],
    )


J_STAR = -2.0 / 3.0  # Source: concave_problem docstring (closed form)


def vertex(t, x, lam, p):
    """argmin over [-1, 1] of -u^2 + lam u: the vertex -sign(lam) (either one at lam = 0)."""
    return ca.if_else(lam[0] >= 0, -1.0, 1.0)


def test_concave_stationary_law_is_refused_everywhere_a_system_is_built():
    prob = concave_problem()
    for build in (
        lambda: PMPSystem(prob),
        lambda: pmp_system(prob),
        lambda: solve_collocation(prob),
        lambda: solve_collocation(prob, options=CollocationOptions(smoothing=(0.1, 0.0))),
        lambda: solve_shooting(prob, SingleShooting()),
    ):
        with pytest.raises(ProblemDefinitionError, match="minimiser") as info:
            build()
        assert "d2H/du0^2 = -2" in str(info.value)
    # a refused system is not cached: asking again raises again
    with pytest.raises(ProblemDefinitionError, match="minimiser"):
        pmp_system(prob)


def test_concave_problem_with_a_vertex_minimiser_reaches_the_ipopt_optimum():
    prob = concave_problem()
    direct = solve_direct(prob, HermiteSimpson(intervals=20))
    assert direct.success
    np.testing.assert_allclose(direct.cost, J_STAR, rtol=1e-6)
    coll = solve_collocation(prob, minimiser=vertex)
    assert coll.success
    # u = -1 is exactly representable: the only error is solve_bvp's tolerance
    np.testing.assert_allclose(coll.cost, J_STAR, rtol=1e-9)
    tr = coll.trajectory
    np.testing.assert_allclose(tr.u, -1.0)
    np.testing.assert_allclose(tr.costate[0], (1 - tr.t) ** 2, atol=1e-9)
    shot = solve_shooting(prob, SingleShooting(), minimiser=vertex)
    assert shot.success
    np.testing.assert_allclose(shot.cost, J_STAR, rtol=1e-9)
    # the cached system with this minimiser is this minimiser's
    system = pmp_system(prob, minimiser=vertex)
    assert system is pmp_system(prob, minimiser=vertex)
    assert system.structure.kinds == ("supplied",)


def test_linear_hamiltonian_without_a_box_is_refused():
    # H = x^2 + p u is affine in u: no stationary point, and no bang-bang without bounds
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="affine-unbounded",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x**2,
        initial_state=[1.0],
        final_time=FixedTime(1.0),
    )
    with pytest.raises(ProblemDefinitionError, match="finite bounds"):
        PMPSystem(prob)


def state_weighted(x0: float) -> OptimalControlProblem:
    """``L = x u^2 + x^2``, ``dx/dt = u``: ``d2H/du^2 = 2x``, positive only where x > 0."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return OptimalControlProblem(
        name="state-weighted",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x * u**2 + x**2,
        initial_state=[x0],
        final_time=FixedTime(1.0),
    )


def test_state_dependent_curvature_is_checked_along_the_solution():
    pmp = PMPSystem(state_weighted(1.0))
    assert pmp.structure.kinds == ("quadratic",) and not pmp.curvature_decided
    t = np.linspace(0.0, 1.0, 5)
    lam = np.zeros((1, 5))
    pmp.check_curvature(t, np.full((1, 5), 0.5), lam)  # 2x = 1 > 0
    x = np.array([[0.5, 0.2, -0.1, 0.3, 0.4]])
    with pytest.raises(ProblemDefinitionError, match="minimiser") as info:
        pmp.check_curvature(t, x, lam)
    assert "d2H/du0^2 = -0.2 at t = 0.5" in str(info.value)
    # collocation checks its warm start: x = x0 = -1 everywhere, curvature -2
    with pytest.raises(ProblemDefinitionError, match="minimiser"):
        solve_collocation(state_weighted(-1.0))
    # from x0 = 1 the extremal keeps x > 0 (the curvature stays positive) and is solved
    res = solve_collocation(state_weighted(1.0))
    assert res.success and np.min(res.trajectory.x) > 0


@pytest.mark.parametrize("a, refused", [(-1.0, True), (0.0, True), (1.0, False)])
def test_parameter_dependent_curvature_is_decided_with_the_parameter_values(a, refused):
    x, u, k = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("k")
    prob = OptimalControlProblem(
        name="parametric",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x**2 + k * u**2,
        initial_state=[1.0],
        final_time=FixedTime(1.0),
        control_lower=[-1.0],
        control_upper=[1.0],
        parameters=k,
        parameter_values=[a],
    )
    if refused:
        with pytest.raises(ProblemDefinitionError, match="minimiser"):
            PMPSystem(prob)
    else:
        pmp = PMPSystem(prob)
        assert pmp.structure.kinds == ("quadratic",) and pmp.curvature_decided


def test_minimiser_must_be_callable_for_collocation():
    with pytest.raises(ProblemDefinitionError, match="minimiser"):
        solve_collocation(concave_problem(), minimiser=-1.0)
