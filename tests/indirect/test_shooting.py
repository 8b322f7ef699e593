"""Indirect shooting against closed forms, the seed report's Part III-A, and failure paths."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from indirect import (
    IndirectMultipleShooting,
    PhaseSetup,
    PMPSystem,
    ShootingOptions,
    ShootingSolver,
    SingleShooting,
    solve_mission,
    solve_shooting,
)
from indirect._arcs import CanonicalArcs
from indirect._shooter import Shooter
from ocp.errors import ProblemDefinitionError
from ocp.models.planar import IU, IX
from ocp.problem import (
    FixedTime,
    FreeTime,
    MultiPhaseProblem,
    OptimalControlProblem,
    TargetState,
)
from ocp.seed import ascent_problem, landing_problem, seed_lander
from ocp.status import Status

TIME_TOL = 1e-7  # shooting tolerance 1e-8 on residuals of O(1): tf to ~1e-8, allow 10x


def _double_integrator(d=1.0, bounds=(0.1, 10.0), path=None):
    """Minimum time rest-to-rest x'' = u, |u| <= 1, from 0 to d (a user problem, no lander)."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    return OptimalControlProblem(
        name="double-integrator",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=1.0,
        initial_state=[0.0, 0.0],
        final_time=FreeTime(guess=min(max(1.5, bounds[0]), bounds[1]), bounds=bounds),
        terminal=TargetState(indices=(0, 1), values=(d, 0.0)),
        control_lower=[-1.0],
        control_upper=[1.0],
        path_constraints=None if path is None else path(x),
        path_constraint_names=() if path is None else ("ceiling",),
    )


@pytest.mark.parametrize("method", [SingleShooting(), IndirectMultipleShooting(segments=3)])
@pytest.mark.parametrize("d", [1.0, 2.25])
def test_double_integrator_minimum_time_closed_form(d, method):
    res = solve_shooting(_double_integrator(d), method, initial_costate=[-1.0, -1.0], tf=1.5)
    assert res.status is Status.SOLVED
    # Source: closed form (Pontryagin): bang-bang +1 then -1, T = 2 sqrt(d), switch at T/2.
    T = 2.0 * np.sqrt(d)
    np.testing.assert_allclose(res.final_time, T, rtol=0, atol=TIME_TOL)
    assert [ch for _, ch in res.switch_times] == [0]
    np.testing.assert_allclose(res.switch_times[0][0], T / 2, rtol=0, atol=TIME_TOL)
    # Source: closed form: lam1 = -2/T, lam2(t) = -1 + 2 t / T (H = 1 + lam2 u = 0 at t = 0,
    # lam2(T/2) = 0); the target multipliers are nu = lam(T) = (-2/T, 1).
    np.testing.assert_allclose(res.initial_costate, [-2.0 / T, -1.0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(res.nu, [-2.0 / T, 1.0], rtol=0, atol=1e-7)
    tr = res.trajectory
    np.testing.assert_allclose(tr.costate[1], -1.0 + 2.0 * tr.t / T, rtol=0, atol=1e-7)
    np.testing.assert_allclose(res.cost, T, rtol=0, atol=TIME_TOL)


def test_double_integrator_hamiltonian_vanishes_along_the_extremal():
    prob = _double_integrator(1.0)
    res = solve_shooting(prob, initial_costate=[-1.0, -1.0], tf=1.5)
    tr = res.trajectory
    H = PMPSystem(prob).hamiltonian_along(tr.t, tr.x, tr.costate, tr.u)
    # Source: PMP, free final time and autonomous: H = 0 along the whole extremal.
    np.testing.assert_allclose(H, 0.0, rtol=0, atol=1e-8)


def test_shooting_jacobian_matches_central_differences_across_a_switch():
    # The exact Jacobian carries the switching-time jump; a test may use differences.
    prob = _double_integrator(1.0)
    sh = Shooter(prob, SingleShooting(), PMPSystem(prob), ShootingOptions())
    w = np.array([-0.9, -1.1, -0.8, 1.2, 1.8])  # lam0, nu, tf: one switch inside [0, tf]
    r, J = sh.evaluate(w)
    h = 1e-6
    J_fd = np.column_stack(
        [(sh.evaluate(w + h * e)[0] - sh.evaluate(w - h * e)[0]) / (2 * h) for e in np.eye(w.size)]
    )
    np.testing.assert_allclose(J, J_fd, rtol=1e-5, atol=1e-6)


def test_scalar_lq_free_terminal_state_matches_riccati_closed_form():
    q, r, s_f, T, x0 = 2.0, 0.5, 3.0, 1.5, 1.2
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="scalar-lq",
        state=x,
        control=u,
        dynamics=u,
        running_cost=q * x**2 + r * u**2,
        terminal_cost=s_f * x**2,
        initial_state=[x0],
        final_time=FixedTime(T),
    )
    res = solve_shooting(prob)
    assert res.status is Status.SOLVED
    # Source: closed form of S' = S^2 / r - q, S(T) = s_f (x' = u, no 1/2 factors):
    # S(tau) = k (s_f + k tanh(w tau)) / (k + s_f tanh(w tau)), k = sqrt(q r), w = sqrt(q / r),
    # tau = T - t; lam = 2 S x and the optimal cost is S(0) x0^2.
    k, w = np.sqrt(q * r), np.sqrt(q / r)
    S0 = k * (s_f + k * np.tanh(w * T)) / (k + s_f * np.tanh(w * T))
    np.testing.assert_allclose(res.initial_costate, [2 * S0 * x0], rtol=1e-8)
    np.testing.assert_allclose(res.cost, S0 * x0**2, rtol=1e-7)


# Source: seed report, Section VI, Phase A: t1 = 2.39 / 2.16 / 1.98 s, one switch at
# 59-71 % of t1, propellant ~2.08 kg, H_A = 0 along the arc.
@pytest.mark.parametrize("vz, t1_report", [(-2.0, 2.39), (0.0, 2.16), (2.0, 1.98)])
def test_part3a_ascent_matches_the_report(vz, t1_report):
    prob = ascent_problem(vz)
    guess = np.zeros(7)
    guess[IX.pz], guess[IX.vz] = -0.13, -0.19  # a guess with one thrust switch
    res = solve_shooting(prob, initial_costate=guess, tf=2.0, singular_controls={int(IU.tau): 0.0})
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.final_time, t1_report, rtol=0, atol=0.006)  # 2 decimals
    thrust = [ts for ts, ch in res.switch_times if ch == IU.dT]
    assert len(thrust) == 1
    assert 0.585 <= thrust[0] / res.final_time <= 0.715
    tr = res.trajectory
    prm = seed_lander().params
    dT = tr.u[IU.dT]
    propellant = prm.alpha * (
        prm.hover_thrust * tr.t[-1] + np.sum(0.5 * (dT[1:] + dT[:-1]) * np.diff(tr.t))
    )
    np.testing.assert_allclose(propellant, 2.08, rtol=0, atol=0.03)  # "~2.08 kg"
    H = PMPSystem(prob, singular_controls={1: 0.0}).hamiltonian_along(tr.t, tr.x, tr.costate, tr.u)
    np.testing.assert_allclose(H, 0.0, rtol=0, atol=1e-8)
    assert res.singular_channels == (int(IU.tau),)
    assert res.max_path_violation <= 1e-9  # never below ground


def test_ascent_multistart_reports_how_many_starts_converged():
    opts = ShootingOptions(homotopy=(0.01,), stall_iterations=10)
    res = solve_shooting(
        ascent_problem(0.0),
        SingleShooting(),
        options=opts,
        starts=12,
        seed=0,
        singular_controls={1: 0.0},
    )
    assert res.starts_tried == 12
    assert res.starts_converged == sum(s.status is Status.SOLVED for s in res.starts)
    assert res.starts_converged >= 1
    np.testing.assert_allclose(res.final_time, 2.16, atol=0.006)  # Source: seed report VI


def test_impossible_target_comes_back_as_failure_with_best_iterate():
    # T = 2 s is needed; tf <= 1 s makes the target unreachable.
    prob = _double_integrator(1.0, bounds=(0.1, 1.0))
    res = solve_shooting(prob, initial_costate=[-1.0, -1.0], tf=0.8, starts=3, seed=1)
    assert not res.success
    assert res.status in (Status.NOT_CONVERGED, Status.MAX_ITERATIONS, Status.NUMERICAL_ERROR)
    assert res.starts_converged == 0 and res.starts_tried == 3
    assert res.trajectory is not None
    assert np.all(np.isfinite(res.residual)) and res.residual_norm > 1e-3
    assert "converged" in res.message


def test_iteration_limit_gives_max_iterations_and_the_last_iterate():
    options = ShootingOptions(max_iterations=1)
    res = solve_shooting(
        _double_integrator(1.0), options=options, initial_costate=[-0.5, -2.0], tf=3.0
    )
    assert res.status is Status.MAX_ITERATIONS
    assert res.trajectory is not None and res.residual_norm > 1e-8


def test_extremal_violating_a_path_constraint_is_reported_not_kept_silently():
    prob = _double_integrator(1.0, path=lambda x: x[0] - 0.5)  # ceiling x1 <= 0.5 < d
    res = solve_shooting(prob, initial_costate=[-1.0, -1.0], tf=1.5)
    assert res.status is Status.CONSTRAINT_VIOLATED
    assert "ceiling" in res.message
    np.testing.assert_allclose(res.final_time, 2.0, atol=TIME_TOL)  # the extremal is kept
    np.testing.assert_allclose(res.max_path_violation, 0.5, atol=1e-6)


def test_bad_input_raises_before_any_solve():
    prob = _double_integrator(1.0)
    with pytest.raises(ProblemDefinitionError) as err:
        solve_shooting(prob, initial_costate=[1.0, 2.0, 3.0])
    assert err.value.field == "initial_costate"
    with pytest.raises(ProblemDefinitionError) as err:
        solve_shooting(prob, tf=50.0)
    assert err.value.field == "tf"
    with pytest.raises(ProblemDefinitionError) as err:
        solve_shooting(prob, starts=0)
    assert err.value.field == "starts"
    with pytest.raises(ProblemDefinitionError) as err:
        ShootingOptions(tolerance=-1.0)
    assert err.value.field == "options.tolerance"
    with pytest.raises(ProblemDefinitionError) as err:
        ShootingOptions(homotopy=(0.001, 0.01))
    assert err.value.field == "options.homotopy"
    with pytest.raises(ProblemDefinitionError) as err:
        IndirectMultipleShooting(segments=1)
    assert err.value.field == "segments"
    with pytest.raises(TypeError):
        ShootingOptions(tolerence=1e-8)  # a typo fails at construction
    with pytest.raises(ProblemDefinitionError) as err:
        solve_shooting(prob, method="newton")
    assert err.value.field == "method"


def test_events_locate_switches_without_sign_in_the_rhs():
    # The canonical field on an arc does not depend on the sign of S: flipping S's sign
    # with the held value unchanged leaves the field unchanged.
    prob = _double_integrator(1.0)
    arcs = CanonicalArcs(PMPSystem(prob))
    z_a = np.array([0.1, 0.2, -1.0, -0.5])
    z_b = np.array([0.1, 0.2, -1.0, +0.5])
    np.testing.assert_array_equal(arcs.field.column(0.0, z_a, [], [1.0])[:2], [0.2, 1.0])
    np.testing.assert_array_equal(arcs.field.column(0.0, z_b, [], [1.0])[:2], [0.2, 1.0])


def _back_home(bounds=(0.1, 10.0)):
    """Phase B of a user mission: from wherever phase A ended back to rest at 0."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    return OptimalControlProblem(
        name="back-home",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=1.0,
        initial_state=[0.0, 0.0],  # placeholder: replaced by the handoff
        final_time=FreeTime(guess=min(1.5, bounds[1]), bounds=bounds),
        terminal=TargetState(indices=(0, 1), values=(0.0, 0.0)),
        control_lower=[-1.0],
        control_upper=[1.0],
    )


def test_mission_hands_the_state_over_and_concatenates_the_phases():
    legs = (_double_integrator(1.0), _back_home())
    mission = MultiPhaseProblem(name="there-and-back", phases=legs)
    res = solve_mission(
        mission,
        phases=[
            PhaseSetup(initial_costate=[-1.0, -1.0], tf=1.5),
            PhaseSetup(initial_costate=[1.0, 1.0], tf=1.5),
        ],
    )
    assert res.status is Status.SOLVED
    # Source: closed form: each leg is a rest-to-rest minimum-time move over 1, T = 2 s.
    np.testing.assert_allclose([p.final_time for p in res.phases], [2.0, 2.0], atol=TIME_TOL)
    np.testing.assert_allclose(res.final_time, 4.0, atol=2 * TIME_TOL)
    np.testing.assert_allclose(res.phase_start_times, [0.0, res.phases[0].final_time])
    a_end = res.phases[0].trajectory.x[:, -1]
    np.testing.assert_allclose(res.phases[1].trajectory.x[:, 0], a_end, rtol=0, atol=0)
    tr = res.trajectory
    np.testing.assert_allclose(tr.t[-1], res.final_time, atol=1e-12)
    assert np.all(np.diff(tr.t) >= 0)
    np.testing.assert_allclose(res.cost, 4.0, atol=2 * TIME_TOL)


def test_mission_stops_at_a_failing_phase_and_keeps_its_result():
    mission = MultiPhaseProblem(
        name="no-way-back", phases=(_double_integrator(1.0), _back_home(bounds=(0.1, 1.0)))
    )
    res = solve_mission(
        mission,
        phases=[PhaseSetup(initial_costate=[-1.0, -1.0], tf=1.5), PhaseSetup(tf=0.9)],
    )
    assert not res.success
    assert len(res.phases) == 2 and res.phases[0].success and not res.phases[1].success
    assert "phase 1" in res.message
    assert res.trajectory is not None


def test_mission_rejects_unknown_phase_settings():
    mission = MultiPhaseProblem(name="m", phases=(_double_integrator(1.0),))
    with pytest.raises(TypeError):
        PhaseSetup(initial_costates=[0, 0])  # a typo fails at construction
    with pytest.raises(ProblemDefinitionError) as err:
        solve_mission(mission, phases=[{"initial_costate": [0, 0]}])  # not a PhaseSetup
    assert err.value.field == "phases"
    with pytest.raises(ProblemDefinitionError) as err:
        solve_mission(mission, phases=[PhaseSetup(), PhaseSetup()])  # one phase, two setups
    assert err.value.field == "phases"
    with pytest.raises(ProblemDefinitionError) as err:
        PhaseSetup(options={"tolerance": 1e-8})
    assert err.value.field == "PhaseSetup.options"


def test_solver_built_once_gives_the_same_answer_on_every_solve():
    solver = ShootingSolver(_double_integrator(1.0))
    a = solver.solve(initial_costate=[-1.0, -1.0], tf=1.5)
    b = solver.solve(initial_costate=[-0.8, -1.2], tf=1.7)
    # Source: closed form, T = 2 sqrt(d) = 2 from either guess.
    np.testing.assert_allclose([a.final_time, b.final_time], [2.0, 2.0], atol=TIME_TOL)


def test_cvodes_and_dop853_agree_on_a_smooth_problem():
    q, r, T, x0 = 2.0, 0.5, 1.5, 1.2
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="scalar-lq",
        state=x,
        control=u,
        dynamics=u,
        running_cost=q * x**2 + r * u**2,
        initial_state=[x0],
        final_time=FixedTime(T),
    )
    lam = []
    for integ in ("DOP853", "cvodes"):
        res = solve_shooting(prob, SingleShooting(), options=ShootingOptions(integrator=integ))
        assert res.status is Status.SOLVED
        lam.append(res.initial_costate[0])
    # Source: closed form with s_f = 0: S(0) = k tanh(w T), lam(0) = 2 S(0) x0.
    k, w = np.sqrt(q * r), np.sqrt(q / r)
    np.testing.assert_allclose(lam, [2 * k * np.tanh(w * T) * x0] * 2, rtol=1e-8)


def test_smoothed_extremal_tends_to_the_bang_bang_one():
    errors = []
    for eps in (0.1, 0.01):
        options = ShootingOptions(smoothing=eps)
        res = solve_shooting(_double_integrator(1.0), options=options, initial_costate=[-1.0, -1.0])
        assert res.status is Status.SOLVED and res.switch_times == ()  # no events when smooth
        errors.append(res.final_time - 2.0)  # Source: closed form T = 2 for eps -> 0
    assert errors[0] > errors[1] > 0  # a smoothed law is slower, less so as eps decreases


def test_supplied_minimiser_for_a_disk_control_set():
    # x' = u with |u| <= 1 (a disk, not a box), minimum time from 0 to (3, 4).
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 2)
    prob = OptimalControlProblem(
        name="disk-min-time",
        state=x,
        control=u,
        dynamics=u,
        running_cost=1.0,
        initial_state=[0.0, 0.0],
        final_time=FreeTime(guess=3.0, bounds=(0.5, 20.0)),
        terminal=TargetState(indices=(0, 1), values=(3.0, 4.0)),
    )
    res = solve_shooting(
        prob,
        initial_costate=[-0.5, -0.5],
        minimiser=lambda t, x, lam, p: -lam / ca.norm_2(lam),
    )
    assert res.status is Status.SOLVED
    # Source: closed form: straight line at full speed, T = |(3, 4)| = 5, u = (3, 4)/5, and
    # H = 1 - |lam| = 0 with lam constant along -u: lam = -(3, 4)/5.
    np.testing.assert_allclose(res.final_time, 5.0, atol=TIME_TOL)
    np.testing.assert_allclose(res.initial_costate, [-0.6, -0.8], atol=1e-7)
    np.testing.assert_allclose(res.trajectory.u[:, 0], [0.6, 0.8], atol=1e-7)


# Phase B starts from the rendezvous state; seed-notes.md: its mass deviation is +0.037 kg.
HANDOFF = np.array([0.0, 8.0, 0.0, 0.0, 0.0, 0.0, 0.037])


def test_landing_below_ground_is_reported_as_constraint_violated():
    from dataclasses import replace

    prob = landing_problem("platform", initial_state=HANDOFF)
    fixed = solve_shooting(replace(prob, final_time=FixedTime(5.2)), starts=6, seed=0)
    res = solve_shooting(prob, initial_costate=fixed.initial_costate, nu=fixed.nu, tf=5.2)
    # This free-time extremal lands on the platform but dips below p_z = 0 on the way.
    assert res.status is Status.CONSTRAINT_VIOLATED
    assert "ground" in res.message
    assert res.trajectory is not None and np.min(res.trajectory.x[IX.pz]) < 0
    assert res.max_path_violation > 0 and res.residual_norm <= 1e-8  # kept, not discarded


def test_multiple_shooting_reproduces_the_single_shooting_landing():
    # M2's cheapest extremal is a regular root (H(T) crosses zero); M1's is not (H(T) only
    # touches zero at 5.94 s, a double root), so M2 is the fair test of convergence.
    prob = landing_problem("platform", initial_state=HANDOFF)
    single = solve_shooting(prob, starts=8, seed=0)
    assert single.status is Status.SOLVED
    multi = solve_shooting(
        prob, IndirectMultipleShooting(segments=4), initial_costate=single.initial_costate * 1.05,
        nu=single.nu, tf=single.final_time * 1.02,
    )  # fmt: skip
    assert multi.status is Status.SOLVED
    np.testing.assert_allclose(multi.final_time, single.final_time, rtol=0, atol=1e-7)
    np.testing.assert_allclose(multi.cost, single.cost, rtol=1e-8)
    np.testing.assert_allclose(multi.trajectory.x[:, -1], single.trajectory.x[:, -1], atol=1e-7)


def test_finite_escape_time_gives_numerical_error_not_an_exception():
    # x' = x^2 + u, |u| <= 0.1, x(0) = 1 escapes to infinity before t = 1 < tf = 2.
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="blow-up",
        state=x,
        control=u,
        dynamics=x**2 + u,
        running_cost=u**2,
        terminal_cost=x**2,
        initial_state=[1.0],
        final_time=FixedTime(2.0),
        control_lower=[-0.1],
        control_upper=[0.1],
    )
    res = solve_shooting(prob)
    assert res.status is Status.NUMERICAL_ERROR
    assert "propagation failed" in res.message
    assert res.starts_converged == 0 and res.cost is None
