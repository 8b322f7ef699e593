"""Successive convexification (SCvx, PTR): discretisation, convergence orders, agreement with
the direct transcriptions, statuses and bad input."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from guidance.convex import (
    PTROptions,
    SCvxOptions,
    SuccessiveConvexification,
    solve_ptr,
    solve_scvx,
    straight_line_guess,
)
from guidance.direct import HermiteSimpson, Radau, solve_direct
from ocp import FixedTime, OptimalControlProblem, ProblemDefinitionError, Status, TargetState, seed

# Source: seed-notes.md, Part III Phase B: it starts at Phase A's end state, x_sky of the seed
# report (Section VI, v_z,sky = 0) with the +0.037 kg mass deviation of the omitted hover burn.
HANDOFF = np.array([0.0, 8.0, 0.0, 0.0, 0.0, 0.0, 0.037])


def scalar_lq():
    """The README's scalar LQ problem: min int 2x^2 + 0.5u^2 + 3x(2)^2, dx = 0.7x + 1.3u."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return OptimalControlProblem(
        name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
        running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2, initial_state=[1.5],
        final_time=FixedTime(2.0),
    )  # fmt: skip


def riccati_value() -> float:
    """V(0, x0) = S(0) x0^2 from the scalar Riccati equation (no 1/2 factors):
    -dS/dt = 2 + 1.4 S - 3.38 S^2, S(2) = 3 (u* = -2.6 S x)."""
    sol = solve_ivp(lambda t, S: -(2 + 1.4 * S - 3.38 * S**2), (2.0, 0.0), [3.0],
                    rtol=1e-13, atol=1e-13)  # fmt: skip
    return float(sol.y[0, -1] * 1.5**2)


# -- discretisation ----------------------------------------------------------------------------
def test_sensitivities_are_the_derivatives_of_the_discrete_map():
    """A_k, Bm_k, Bp_k, S_k (AD through RK4) against central differences of the same map."""
    pr = replace(seed.nonlinear_hover_problem(), final_time=FixedTime(4.0))
    scp = SuccessiveConvexification(pr, options=SCvxOptions(intervals=8))
    rng = np.random.default_rng(1)
    X = 0.3 * rng.standard_normal((7, 9))
    U = np.vstack([20 * rng.standard_normal(9), 3 * rng.standard_normal(9)])
    lin = scp.disc.linearize(X, U, 4.0)
    eps, k = 1e-6, 3

    def defect(Xp, Up, sigma=4.0):
        return scp.disc.evaluate(Xp, Up, sigma).defects[:, k] + Xp[:, k + 1]

    for j in range(7):
        dX = np.zeros_like(X)
        dX[j, k] = eps
        fd = (defect(X + dX, U) - defect(X - dX, U)) / (2 * eps)
        np.testing.assert_allclose(lin.A[k][:, j], fd, rtol=1e-6, atol=1e-8)
    for j in range(2):
        for col, M in ((k, lin.Bm), (k + 1, lin.Bp)):
            dU = np.zeros_like(U)
            dU[j, col] = eps
            fd = (defect(X, U + dU) - defect(X, U - dU)) / (2 * eps)
            np.testing.assert_allclose(M[k][:, j], fd, rtol=1e-6, atol=1e-8)
    fd = (defect(X, U, 4.0 + eps) - defect(X, U, 4.0 - eps)) / (2 * eps)
    np.testing.assert_allclose(lin.S[k], fd, rtol=1e-6, atol=1e-8)


def test_discrete_map_is_the_flow_under_the_held_control():
    """The RK4 map (4 steps per interval) against solve_ivp of f with the FOH control."""
    pr = seed.nonlinear_hover_problem()
    N = 20
    scp = SuccessiveConvexification(pr, options=SCvxOptions(intervals=N))
    rng = np.random.default_rng(2)
    U = np.vstack([10 * rng.standard_normal(N + 1), 2 * rng.standard_normal(N + 1)])
    X = scp.disc.simulate(pr.initial_state, U, 4.0)
    t = np.linspace(0, 4.0, N + 1)
    f = pr.functions.f

    def rhs(tt, x):
        uu = np.array([np.interp(tt, t, row) for row in U])
        return np.array(f(tt, x, uu, [])).ravel()

    sol = solve_ivp(rhs, (0, 4.0), pr.initial_state, t_eval=t, rtol=1e-12, atol=1e-12,
                    max_step=4.0 / N / 8)  # fmt: skip
    # RK4 global error O((h/4)^4) with h = 0.2 s: measured 1e-6 on |x| ~ 7 (2e-7 relative);
    # a map with a wrong hold or time argument is off by ~1e-2
    np.testing.assert_allclose(X, sol.y, rtol=1e-6, atol=1e-6)


# -- convergence orders on a closed form ---------------------------------------------------
@pytest.mark.parametrize("hold, order", [("foh", 4), ("zoh", 2)])
def test_cost_converges_to_the_riccati_value_at_the_hold_order(hold, order):
    """FOH: piecewise-linear control, cost error O(h^4); ZOH: piecewise constant, O(h^2)."""
    V = riccati_value()
    errors = []
    for N in (10, 20, 40):
        res = solve_scvx(scalar_lq(), options=SCvxOptions(intervals=N, hold=hold))
        assert res.status is Status.SOLVED, res.message
        errors.append(res.cost - V)
    errors = np.array(errors)
    assert np.all(errors > 0)  # a restricted control parametrisation cannot beat V
    rates = np.log2(errors[:-1] / errors[1:])
    np.testing.assert_allclose(rates, order, atol=0.1)


def test_ptr_reaches_the_same_optimum_as_scvx():
    a = solve_scvx(scalar_lq(), options=SCvxOptions(intervals=20))
    b = solve_ptr(scalar_lq(), options=PTROptions(intervals=20))
    assert a.success and b.success, (a.message, b.message)
    np.testing.assert_allclose(b.cost, a.cost, rtol=1e-9)
    np.testing.assert_allclose(b.trajectory.u, a.trajectory.u, rtol=0, atol=1e-5)


# -- the seed's nonlinear problems ----------------------------------------------------------
@pytest.fixture(scope="module")
def hover():
    pr = seed.nonlinear_hover_problem()
    res = solve_scvx(pr, options=SCvxOptions(intervals=50))
    return pr, res


def test_nonlinear_hover_agrees_with_hermite_simpson_and_radau(hover):
    pr, res = hover
    assert res.status is Status.SOLVED, res.message
    assert res.iterations <= 15
    hs = solve_direct(pr, HermiteSimpson(50), guess=res.trajectory)
    ra = solve_direct(pr, Radau(50), guess=res.trajectory)
    # three discretisations of order 4 (FOH), 4 (HS) and 5 (Radau) at h = 0.08 s: their
    # costs differ by ~1e-8 relative (measured 7e-9, 3e-9); the bound is 1e-6
    np.testing.assert_allclose(res.cost, hs.cost, rtol=1e-6)
    np.testing.assert_allclose(res.cost, ra.cost, rtol=1e-6)
    # every iterate's constraint record: the returned one is dynamically consistent
    assert res.defect <= 1e-7
    assert res.history[-1].virtual_control < 1e-8


def test_history_records_convergence(hover):
    _, res = hover
    cost = res.history_array("cost")
    defect = res.history_array("defect")
    assert defect[0] > 1e-3 and defect[-1] < 1e-9  # the straight line is infeasible
    assert np.all(np.isfinite(cost))
    assert res.stats.solver_time > 0 and res.stats.wall_time >= res.stats.solver_time


def test_landing_flat_free_time_agrees_with_the_direct_methods():
    pr = seed.landing_problem("flat", initial_state=HANDOFF)
    res = solve_scvx(pr, options=SCvxOptions(intervals=50))
    assert res.status is Status.SOLVED, res.message
    hs = solve_direct(pr, HermiteSimpson(50), guess=res.trajectory)
    ra = solve_direct(pr, Radau(50), guess=res.trajectory)
    np.testing.assert_allclose(res.cost, hs.cost, rtol=1e-6)
    np.testing.assert_allclose(res.cost, ra.cost, rtol=1e-6)
    # J(tf) is flat once the lander is down (measured: 963.79042 at 6.0 s and 6.1 s, 963.79057
    # at 5.9 s, for SCvx at N = 50): tf is fixed only where the cost changes by tol, so it is
    # not compared; the returned one is the best of the search and within the bounds
    lo, hi = pr.final_time.bounds
    assert lo <= res.final_time <= hi
    assert res.cost <= min(solve.cost for solve in res.tf_search) + 1e-9
    _assert_certified(pr, res)


# -- statuses and failure paths ---------------------------------------------------------
def test_iteration_limit_returns_the_last_iterate():
    res = solve_scvx(
        seed.nonlinear_hover_problem(), options=SCvxOptions(intervals=20, max_iterations=2)
    )
    assert res.status is Status.MAX_ITERATIONS and not res.success
    assert res.iterations == 2 and res.trajectory is not None
    assert res.trajectory.x.shape == (7, 21)


def test_trust_region_collapse_is_reported():
    # radius_min above the first shrink: a rejected or mediocre first step ends the solve
    opt = SCvxOptions(intervals=20, trust_radius=1.0, radius_min=0.9, rho1=0.999, rho2=0.9999)
    res = solve_scvx(seed.nonlinear_hover_problem(), options=opt)
    assert res.status is Status.NOT_CONVERGED
    assert "trust region collapsed" in res.detail


def test_unreachable_target_converges_to_an_infeasible_point():
    """x(1) = 10 with |u| <= 1 on dx = u: the virtual control cannot vanish."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    pr = OptimalControlProblem(
        name="unreachable", state=x, control=u, dynamics=u, running_cost=u**2,
        initial_state=[0.0], final_time=FixedTime(1.0),
        terminal=TargetState(indices=(0,), values=(10.0,)), control_lower=[-1.0],
        control_upper=[1.0],
    )  # fmt: skip
    res = solve_scvx(pr, options=SCvxOptions(intervals=10))
    assert res.status is Status.INFEASIBLE, res.message
    # the l1 penalty spreads the 9 m that cannot be flown over the 10 intervals (scale 10 m)
    assert res.trajectory is not None and res.defect > 1e-2


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"intervals": 1}, "options.intervals"),
        ({"hold": "cubic"}, "options.hold"),
        ({"penalty": -1.0}, "options.penalty"),
        ({"rho1": 0.9, "rho2": 0.5}, "options.rho0"),
        ({"alpha": 1.0}, "options.alpha"),
    ],
)
def test_bad_options_raise_before_any_solve(kwargs, name):
    with pytest.raises(ProblemDefinitionError, match=name):
        SCvxOptions(**kwargs)


def test_bad_guess_and_problem_raise():
    with pytest.raises(ProblemDefinitionError, match="problem"):
        solve_scvx("not a problem")
    with pytest.raises(ProblemDefinitionError, match="options"):
        solve_scvx(scalar_lq(), options=PTROptions())
    guess = straight_line_guess(seed.nonlinear_hover_problem(), 10)
    with pytest.raises(ProblemDefinitionError, match="guess"):
        solve_scvx(scalar_lq(), guess=guess)


def test_costate_from_the_duals_is_the_riccati_costate():
    """p(t) = 2 S(t) x(t) (no 1/2 factors) against the duals' costate, FOH N = 40."""
    res = solve_scvx(scalar_lq(), options=SCvxOptions(intervals=40))
    tr = res.trajectory
    sol = solve_ivp(lambda t, S: -(2 + 1.4 * S - 3.38 * S**2), (2.0, 0.0), [3.0],
                    rtol=1e-12, atol=1e-12, dense_output=True)  # fmt: skip
    exact = 2 * sol.sol(tr.t)[0] * tr.x[0]
    # Source: the envelope argument in ScpResult; the discrete adjoint of the order-4 map is
    # O(h^4) at the nodes (measured 4.0e-5 at N = 20, 2.9e-6 at N = 40, relative to max|p|)
    np.testing.assert_allclose(tr.costate[0], exact, rtol=0, atol=1e-5 * np.abs(exact).max())
    # a sign or scale error of the map fails by O(1)
    assert np.max(np.abs(-tr.costate[0] - exact)) > 1.0


def test_landing_platform_free_time_from_a_straight_line_agrees_with_the_direct_methods():
    """M2 (platform), minimum energy: J*(tf) is not unimodal (dJ*/dtf < 0 at the guess's 6 s,
    a local descent ends near 9.6 s or beyond at J ~ 2172), so the scan of `tf_scan` starts
    the local search on the right branch; the optimum is at tf ~ 1.81 s, J ~ 1558.06
    (Hermite-Simpson from its own default guess finds the same)."""
    pr = seed.landing_problem("platform", initial_state=HANDOFF)
    res = solve_scvx(pr, options=SCvxOptions(intervals=50, tf_scan=6, max_iterations=200))
    assert res.status is Status.SOLVED, res.message
    hs = solve_direct(pr, HermiteSimpson(50), guess=res.trajectory)
    ra = solve_direct(pr, Radau(50), guess=res.trajectory)
    # measured: 5e-10 (HS) and 1.7e-9 (Radau); the bound is 1e-6
    np.testing.assert_allclose(res.cost, hs.cost, rtol=1e-6)
    np.testing.assert_allclose(res.cost, ra.cost, rtol=1e-6)
    np.testing.assert_allclose(res.final_time, hs.final_time, rtol=1e-4)
    # the guess's own branch is the worse local optimum: without the scan it is not reached
    assert min(solve.cost for solve in res.tf_search if solve.final_time > 5) > 1.3 * res.cost
    _assert_certified(pr, res)


def _assert_certified(problem, res):
    """The PMP certificate of the SCvx solution (dual costate, nu), tolerances measured by
    SCvx on N/2 intervals, passes."""
    from crosscheck.certificate import Verdict, certify

    cert = certify(problem, res)
    assert cert.verdict is Verdict.PASS, [c.as_dict() for c in cert.checks if not c.passed]
