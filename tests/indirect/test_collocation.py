"""Indirect collocation (solve_bvp on the AD-derived canonical system) against closed forms,
against the seed report's Part IV, and along its failure paths."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from indirect import (
    Collocation,
    CollocationOptions,
    CollocationSolver,
    simulate_closed_loop,
    solve_collocation,
    solve_riccati,
    status_from_bvp,
)
from ocp import (
    FixedTime,
    FreeTime,
    OptimalControlProblem,
    ProblemDefinitionError,
    SolveFailedError,
    SolverError,
    Status,
    TargetState,
    Trajectory,
    seed,
)
from tests.problems import FreeTimeEnergyDoubleIntegrator, MinimumTimeDoubleIntegrator

# solve_bvp controls the relative RMS residual of each interval to tol = 1e-6; on these smooth
# problems the error of its 4th-order solution is of the same order. SOLUTION_TOL is a decade
# above that: loose enough for round-off and mesh heuristics, tight enough that any wrong
# sign, factor or boundary condition (errors of order 1e-1..1) fails.
SOLUTION_TOL = 1e-5


# -- user-defined problems with closed-form optima --------------------------------------------
def scalar_lq(T=2.0, x0=1.5, sf=2.0, path=None):
    """dx/dt = u, J = sf x(T)^2 + integral x^2 + u^2 dt, free x(T), fixed T (not the lander)."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return OptimalControlProblem(
        name="scalar-lq",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x**2 + u**2,
        terminal_cost=sf * x**2,
        initial_state=[x0],
        final_time=FixedTime(T),
        path_constraints=path(x) if path else None,
    )


def scalar_lq_closed_form(t, T=2.0, x0=1.5, sf=2.0):
    """Closed form of `scalar_lq`.

    Riccati (no 1/2 factors, V = S x^2): -dS/dt = q + 2 a S - (b^2/r) S^2 = 1 - S^2, S(T) = sf,
    solved by S(t) = coth(T - t + c) with coth(c) = sf, since d/dt coth(T - t + c) =
    1 / sinh^2 = coth^2 - 1. The closed loop dx/dt = -S x gives x(t) = x0 sinh(T - t + c) /
    sinh(T + c) (d/dt ln sinh(T - t + c) = -coth(T - t + c)); lam = dV/dx = 2 S x; J* = S(0) x0^2.
    Source: A. E. Bryson, Y.-C. Ho, Applied Optimal Control, 1975, sec. 5.2 (scalar Riccati).
    """
    c = np.arctanh(1.0 / sf)
    S = 1.0 / np.tanh(T - t + c)
    x = x0 * np.sinh(T - t + c) / np.sinh(T + c)
    return x, 2 * S * x, S[0] * x0**2 if np.ndim(S) else S * x0**2


def double_integrator_free_time(D=6.0):
    """Rest-to-rest over D with J = integral (1 + u^2) dt and free tf (tests/problems.py)."""
    return FreeTimeEnergyDoubleIntegrator(D).problem()


def min_time_double_integrator(x0=4.0):
    """Minimum time from (x0, 0) to the origin with |u| <= 1 (tests/problems.py)."""
    return MinimumTimeDoubleIntegrator(d=x0).problem(bounds=(0.5, 20.0))


def linear_guess(problem, T, costate, n=21):
    t = np.linspace(0.0, T, n)
    x0 = problem.initial_state
    xf = np.array(problem.terminal.values)
    x = x0[:, None] + (xf - x0)[:, None] * t / T
    lam = np.vstack([np.broadcast_to(np.asarray(c(t), float), t.shape) for c in costate])
    return Trajectory(t=t, x=x, u=np.zeros((problem.n_u, n)), costate=lam)


def test_scalar_lq_matches_closed_form_riccati():
    prob = scalar_lq()
    res = solve_collocation(prob, Collocation(nodes=11))
    assert res.status is Status.SOLVED, res.message
    t = res.trajectory.t
    x, lam, J = scalar_lq_closed_form(t)
    np.testing.assert_allclose(res.trajectory.x[0], x, rtol=SOLUTION_TOL, atol=SOLUTION_TOL)
    np.testing.assert_allclose(res.trajectory.costate[0], lam, rtol=SOLUTION_TOL, atol=SOLUTION_TOL)
    # u* = -lam / 2 (stationarity of H = x^2 + u^2 + lam u)
    np.testing.assert_allclose(res.trajectory.u[0], -lam / 2, rtol=SOLUTION_TOL, atol=SOLUTION_TOL)
    np.testing.assert_allclose(res.cost, J, rtol=SOLUTION_TOL)
    assert res.nu.size == 0 and res.final_time == 2.0
    assert res.max_residual <= 1e-6 and res.bc_residual <= 1e-6


def test_scalar_lq_agrees_with_the_riccati_sweep():
    """Two indirect methods, one problem: collocation and the backward Riccati sweep."""
    prob = scalar_lq()
    ric = solve_riccati(prob, t_grid=np.linspace(0, 2, 41), saturate=False)
    res = solve_collocation(prob, guess=ric)
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.cost, ric.predicted_cost, rtol=SOLUTION_TOL)


def test_free_final_time_matches_closed_form():
    """min integral (1 + u^2) dt, x'' = u, rest to rest over D, free tf.

    Derivation: H = 1 + u^2 + lam1 x2 + lam2 u gives u = -lam2/2 with lam1 constant and lam2
    linear, so u is linear in t; rest to rest over a fixed T it is u = (6D/T^2)(1 - 2t/T)
    with integral u^2 dt = 12 D^2 / T^3. Minimising J(T) = T + 12 D^2/T^3 gives
    T^4 = 36 D^2, T = sqrt(6 D), J = 4T/3, and H = 0 (free tf, autonomous). The multipliers
    are nu = lam(T) = (-24 D/T^3, 12 D/T^2).
    Source: A. E. Bryson, Y.-C. Ho, Applied Optimal Control, 1975, ch. 2-3 (free final time).
    """
    D = 6.0
    T, J = np.sqrt(6 * D), 4 * np.sqrt(6 * D) / 3
    prob = double_integrator_free_time(D)
    # Guess: constant speed D / 4 over 4 s, costate of the right sign (u > 0 needs lam2 < 0).
    guess = linear_guess(prob, 4.0, (lambda t: -1.0, lambda t: -1.0))
    guess = Trajectory(
        t=guess.t,
        x=np.vstack([guess.x[0], np.full(guess.t.size, D / 4)]),
        u=guess.u,
        costate=guess.costate,
    )
    res = solve_collocation(prob, guess=guess)
    assert res.status is Status.SOLVED, res.message
    np.testing.assert_allclose(res.final_time, T, rtol=SOLUTION_TOL)
    np.testing.assert_allclose(res.cost, J, rtol=SOLUTION_TOL)
    np.testing.assert_allclose(res.nu, [-24 * D / T**3, 12 * D / T**2], rtol=SOLUTION_TOL)
    t = res.trajectory.t
    np.testing.assert_allclose(res.trajectory.t[-1], T, rtol=SOLUTION_TOL)
    np.testing.assert_allclose(
        res.trajectory.u[0], 6 * D / T**2 * (1 - 2 * t / T), atol=SOLUTION_TOL
    )
    np.testing.assert_allclose(res.hamiltonian, 0.0, atol=SOLUTION_TOL)


def test_bang_bang_minimum_time_by_smoothing_continuation():
    """Minimum time x'' = u, |u| <= 1, (x0, 0) -> (0, 0): tf = 2 sqrt(x0), one switch at tf/2.

    Source: D. E. Kirk, Optimal Control Theory, 2004, sec. 5.3 (minimum-time double
    integrator). The tanh law mid - half tanh(S/eps) leaves an O(eps^2)-sized error in tf on
    this problem (the control deviates from bang-bang only in an O(eps) window around the
    switch, and the error is first-order in that window's signed area, which vanishes by
    symmetry): with eps = 1e-2 the named tolerance 1e-3 is 10x that order.
    """
    x0 = 4.0
    prob = min_time_double_integrator(x0)
    # A guess with the right switching structure: lam2 > 0 (u = -1) first, H(0) = 0.
    guess = linear_guess(prob, 4.0, (lambda t: 0.5, lambda t: 0.5 * (2 - t)), n=41)
    options = CollocationOptions(smoothing=(1.0, 0.3, 0.1, 0.03, 0.01))
    res = solve_collocation(prob, options=options, guess=guess, nu=[0.5, -1.0], tf=3.5)
    assert res.status is Status.SOLVED, res.message
    SMOOTHING_TOL = 1e-3
    tf = 2 * np.sqrt(x0)
    np.testing.assert_allclose(res.final_time, tf, atol=SMOOTHING_TOL)
    assert [s.smoothing for s in res.continuation] == list(options.smoothing)
    assert all(s.raw_status == 0 for s in res.continuation)  # solve_bvp's "converged"
    traj = res.trajectory
    # 0.1 s from the switch |S| = |lam2| ~ 0.05 = 5 eps, so |u| >= tanh(5) = 1 - 9.1e-5.
    away = np.abs(traj.t - tf / 2) > 0.1
    np.testing.assert_allclose(
        traj.u[0, away], np.where(traj.t[away] < tf / 2, -1.0, 1.0), rtol=0, atol=1e-4
    )


def test_open_loop_control_resimulated_reaches_the_collocated_state():
    """Independent check: fly the collocated u(t) through solve_ivp on the problem dynamics."""
    prob = seed.nonlinear_hover_problem()
    res = solve_collocation(prob, Collocation(nodes=201))
    assert res.status is Status.SOLVED
    traj = res.trajectory
    pmp_u = traj.control_at
    f = prob.functions.f
    sim = solve_ivp(
        lambda t, x: np.array(f(t, x, pmp_u(t), [])).ravel(),
        (0, traj.tf),
        prob.initial_state,
        rtol=1e-10,
        atol=1e-10,
        max_step=0.01,
    )
    # Linear interpolation of u between mesh nodes (h <= 0.02 s) limits agreement to O(h^2).
    np.testing.assert_allclose(sim.y[:, -1], traj.x[:, -1], atol=1e-3)


# -- the seed report's Part IV -------------------------------------------------------------
@pytest.fixture(scope="module")
def part4():
    """Scenario 1's LQR (as-published hover plant) warm-starts the nonlinear collocation."""
    x0, tf = seed.NONLINEAR_X0, seed.NONLINEAR_HORIZON
    grid = np.linspace(0.0, tf, 201)  # Source: seed-notes.md, Part IV: 201 nodes, tf = 4 s
    lq = seed.regulation_problem(trim="hover", linearization="published", initial_state=x0, tf=tf)
    ric = solve_riccati(lq, t_grid=grid)
    prob = seed.nonlinear_hover_problem()
    res = solve_collocation(prob, options=CollocationOptions(tol=1e-6), guess=ric)
    return prob, ric, res


def test_part4_pmp_reproduces_the_report(part4):
    prob, _, res = part4
    assert res.status is Status.SOLVED, res.message
    R = prob.quadratic_weights.R
    u, t = res.trajectory.u, res.trajectory.t
    effort = np.trapezoid(np.einsum("it,ij,jt->t", u, R, u), t)
    # Source: seed report, Section VII, "Analysis": PMP control effort J_u = 39.4 (one
    # decimal printed, so +-0.05).
    np.testing.assert_allclose(effort, 39.4, atol=0.05)
    # Source: seed report, Section VII, "Validation": H(tf) ~ 34.7 (printed to 0.1).
    np.testing.assert_allclose(res.hamiltonian.mean(), 34.7, atol=0.05)
    # Autonomous, fixed tf: H constant. Issue 3 asks for a drift below 1e-6 (report: 1.4e-9).
    assert res.hamiltonian_drift < 1e-6
    # Source: seed report, Section VII, "Validation": converged on a 219-node mesh. The node
    # count depends on solve_bvp's refinement heuristics (and the warm start): +-10 %.
    assert 197 <= res.mesh_nodes <= 241
    assert res.max_residual <= 1e-6
    assert res.bc_residual <= 1e-6


def test_warm_start_from_a_trajectory_with_and_without_costate(part4):
    prob, ric, res = part4
    solver = CollocationSolver(prob)
    again = solver.solve(res.trajectory)
    assert again.status is Status.SOLVED
    np.testing.assert_allclose(again.cost, res.cost, rtol=SOLUTION_TOL)
    traj = ric.trajectory
    bare = Trajectory(t=traj.t, x=traj.x, u=traj.u)  # no costate: lam = 0 guess
    cold = solver.solve(bare)
    assert cold.status is Status.SOLVED
    np.testing.assert_allclose(cold.cost, res.cost, rtol=SOLUTION_TOL)


def test_lqr_on_the_nonlinear_plant_is_not_an_extremal(part4):
    """The report's certificate: H drifts along the linear law flown on the true plant."""
    prob, ric, res = part4
    from indirect import PMPSystem

    sim, _ = simulate_closed_loop(
        prob, ric.sweep.control, ric.trajectory.t, costate=ric.sweep.costate
    )
    H = PMPSystem(prob).hamiltonian_along(sim.t, sim.x, sim.costate, sim.u)
    assert np.ptp(H) > 1e3 * max(res.hamiltonian_drift, 1e-9)


# -- status mapping, failure paths -----------------------------------------------------------
@pytest.mark.parametrize(
    "code, status",
    [
        # Source: scipy.integrate.solve_bvp docs ("status") and scipy's TERMINATION_MESSAGES.
        (0, Status.SOLVED),
        (1, Status.MAX_MESH_NODES),
        (2, Status.NUMERICAL_ERROR),
        (3, Status.NOT_CONVERGED),
    ],
)
def test_status_from_bvp_mapping(code, status):
    assert status_from_bvp(code) is status


def test_undocumented_solve_bvp_code_is_a_solver_error():
    with pytest.raises(SolverError):
        status_from_bvp(7)


def test_node_limit_returns_best_iterate_and_residual():
    prob = seed.nonlinear_hover_problem()
    res = solve_collocation(prob, Collocation(nodes=20), options=CollocationOptions(max_nodes=30))
    assert res.status is Status.MAX_MESH_NODES
    assert not res.success and "mesh-node limit" in res.message
    assert res.trajectory is not None and np.all(np.isfinite(res.trajectory.x))
    assert res.trajectory.costate is not None
    assert res.max_residual > 1e-6 and np.isfinite(res.max_residual)
    assert res.stats.raw_status == 1
    with pytest.raises(SolveFailedError):
        res.raise_if_failed()


def test_singular_collocation_jacobian_is_a_numerical_error():
    """Zero costate guess on the free-time problem: the H(tf) = 0 row of the Newton matrix,
    dH/d(lam, x, tf) = (u, 0, 0) = 0, vanishes, so the collocation Jacobian is singular."""
    res = solve_collocation(double_integrator_free_time(), Collocation(nodes=21))
    assert res.status is Status.NUMERICAL_ERROR
    assert res.stats.raw_status == 2
    assert res.trajectory is not None


def test_violated_path_constraint_is_reported():
    """Collocation does not impose g <= 0; a converged extremal that violates it says so."""
    prob = scalar_lq(path=lambda x: x - 1.0)  # x <= 1, but x(0) = 1.5
    res = solve_collocation(prob)
    assert res.status is Status.CONSTRAINT_VIOLATED
    assert "g0" in res.detail


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"tol": -1.0}, "options.tol"),
        ({"tol": float("nan")}, "options.tol"),
        ({"max_nodes": 2.5}, "options.max_nodes"),
        ({"smoothing": (0.1, -0.1)}, "options.smoothing"),
        ({"verbose": 5}, "options.verbose"),
        ({"bc_tol": 0.0}, "options.bc_tol"),
        ({"evaluator": "jit"}, "options.evaluator"),
    ],
)
def test_bad_options_name_the_field(kwargs, field):
    with pytest.raises(ProblemDefinitionError) as err:
        CollocationOptions(**kwargs)
    assert err.value.field == field


def test_bad_method_names_the_field():
    with pytest.raises(ProblemDefinitionError) as err:
        Collocation(nodes=1)
    assert err.value.field == "Collocation.nodes"
    with pytest.raises(ProblemDefinitionError) as err:
        solve_collocation(scalar_lq(), options={"tol": 1e-6})
    assert err.value.field == "options"


def test_option_typo_fails_at_construction():
    with pytest.raises(TypeError):
        CollocationOptions(tolerance=1e-6)
    with pytest.raises(TypeError):
        Collocation(tol=1e-6)  # a solver tolerance is an option, not the method's


def test_bad_warm_starts_name_the_field():
    prob = scalar_lq()
    t = np.linspace(0, 2, 5)
    cases = [
        ({"guess": "lqr"}, "guess"),
        (
            {"guess": Trajectory(t=t, x=np.zeros((2, 5)), u=np.zeros((1, 5)))},
            "guess.x",
        ),
        (
            {"guess": Trajectory(t=t * 2, x=np.zeros((1, 5)), u=np.zeros((1, 5)))},
            "guess.t",
        ),
        (
            {"guess": Trajectory(t=t + 1, x=np.zeros((1, 5)), u=np.zeros((1, 5)))},
            "guess.t",
        ),
        ({"nu": [1.0]}, "nu"),
        ({"tf": 3.0}, "tf"),
    ]
    for kwargs, field in cases:
        with pytest.raises(ProblemDefinitionError) as err:
            solve_collocation(prob, **kwargs)
        assert err.value.field == field, kwargs
    with pytest.raises(ProblemDefinitionError) as err:
        solve_collocation(double_integrator_free_time(), tf=50.0)
    assert err.value.field == "tf"
    with pytest.raises(ProblemDefinitionError) as err:
        solve_collocation("not a problem")
    assert err.value.field == "problem"
    with pytest.raises(ProblemDefinitionError) as err:
        solve_collocation(prob, method="bvp")
    assert err.value.field == "method"


# -- evaluators: Function.map and the compiled C loop give the same numbers ------------------
def test_map_and_compiled_evaluators_agree_on_part4():
    from indirect._compiled import compiler

    if compiler() is None:
        pytest.skip("no C compiler: only the map evaluator is available")
    prob = seed.nonlinear_hover_problem()
    a = solve_collocation(prob, Collocation(nodes=201), options=CollocationOptions(evaluator="map"))
    b = solve_collocation(
        prob, Collocation(nodes=201), options=CollocationOptions(evaluator="compiled")
    )
    assert a.status is b.status is Status.SOLVED
    assert a.mesh_nodes == b.mesh_nodes
    # Same CasADi expressions, evaluated by CasADi's VM or by the C it generates: the only
    # difference is floating-point evaluation order, amplified by Newton over the solve.
    np.testing.assert_allclose(a.cost, b.cost, rtol=1e-10)
    np.testing.assert_allclose(a.trajectory.costate, b.trajectory.costate, rtol=1e-8, atol=1e-8)


def test_map_evaluator_on_free_final_time():
    D = 6.0
    prob = double_integrator_free_time(D)
    guess = linear_guess(prob, 4.0, (lambda t: -1.0, lambda t: -1.0))
    guess = Trajectory(
        t=guess.t,
        x=np.vstack([guess.x[0], np.full(guess.t.size, D / 4)]),
        u=guess.u,
        costate=guess.costate,
    )
    res = solve_collocation(prob, options=CollocationOptions(evaluator="map"), guess=guess)
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.final_time, np.sqrt(6 * D), rtol=SOLUTION_TOL)


def test_without_a_compiler_auto_falls_back_and_compiled_is_refused(monkeypatch):
    import indirect._compiled as compiled

    monkeypatch.setattr(compiled, "compiler", lambda: None)
    prob = scalar_lq(T=1.5)  # a problem not compiled before in this session
    with pytest.raises(ProblemDefinitionError) as err:
        CollocationSolver(prob, options=CollocationOptions(evaluator="compiled"))
    assert err.value.field == "options.evaluator"
    res = solve_collocation(prob, options=CollocationOptions(evaluator="auto"))
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.cost, scalar_lq_closed_form(0.0, T=1.5)[2], rtol=SOLUTION_TOL)


def test_time_varying_lq_agrees_with_the_riccati_sweep():
    """Non-autonomous dynamics (t enters the canonical system): dx/dt = -x + u + sin(t),
    J = x(T)^2 + integral x^2 + u^2 dt. The Riccati sweep's V(0, x0) = x0' S x0 + 2 v' x0 + w
    is the exact optimum of this affine-quadratic problem (B. D. O. Anderson, J. B. Moore,
    Optimal Control: Linear Quadratic Methods, 1990, ch. 2-4), computed independently."""
    t, x, u = ca.SX.sym("t"), ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="time-varying-lq",
        state=x,
        control=u,
        time=t,
        dynamics=-x + u + ca.sin(t),
        running_cost=x**2 + u**2,
        terminal_cost=x**2,
        initial_state=[1.0],
        final_time=FixedTime(3.0),
    )
    ric = solve_riccati(prob, t_grid=np.linspace(0, 3, 61), saturate=False)
    res = solve_collocation(prob, guess=ric)
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.cost, ric.predicted_cost, rtol=SOLUTION_TOL)
    # p = 2 (S x + v) at t = 0 from the sweep, against the collocated costate.
    np.testing.assert_allclose(
        res.trajectory.costate[:, 0], ric.sweep.costate(0.0, [1.0]), rtol=SOLUTION_TOL
    )
    assert np.ptp(res.hamiltonian) > 1e-2  # non-autonomous: H is not constant


def test_free_final_time_with_a_time_dependent_terminal_cost():
    """min tf + integral u^2 dt, dx/dt = u, x(0) = 0, x(tf) = D, free tf.

    Derivation: for fixed T the optimum is u = D/T with cost D^2/T, so J(T) = T + D^2/T is
    least at T = D with J = 2D. In PMP terms u = -lam/2, lam constant, and the free-tf
    condition H(tf) + dphi/dt = -lam^2/4 + 1 = 0 gives lam = -2 (the root reaching D > 0), so
    nu = lam(tf) = -2. This exercises dphi/dt in the transversality condition.
    Source: A. E. Bryson, Y.-C. Ho, Applied Optimal Control, 1975, ch. 2-3 (free final time).
    """
    D = 3.0
    t, x, u = ca.SX.sym("t"), ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="time-penalised-transfer",
        state=x,
        control=u,
        time=t,
        dynamics=u,
        running_cost=u**2,
        terminal_cost=t,
        initial_state=[0.0],
        final_time=FreeTime(guess=2.0, bounds=(0.5, 10.0)),
        terminal=TargetState(indices=(0,), values=(D,)),
    )
    guess = linear_guess(prob, 2.0, (lambda t: -1.0,))
    res = solve_collocation(prob, guess=guess, nu=[-1.0])
    assert res.status is Status.SOLVED, res.message
    np.testing.assert_allclose(res.final_time, D, rtol=SOLUTION_TOL)
    np.testing.assert_allclose(res.cost, 2 * D, rtol=SOLUTION_TOL)
    np.testing.assert_allclose(res.nu, [-2.0], rtol=SOLUTION_TOL)


def test_continuation_failure_reports_where_it_stopped():
    """A failing step ends the homotopy with that step's status and last iterate."""
    prob = min_time_double_integrator()
    options = CollocationOptions(smoothing=(1.0, 0.1), max_nodes=60)
    res = solve_collocation(prob, Collocation(nodes=21), options=options)  # zero costate guess
    assert not res.success
    assert "continuation stopped at smoothing eps = 1" in res.detail
    assert len(res.continuation) == 1 and res.continuation[0].smoothing == 1.0
