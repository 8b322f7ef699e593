"""Lossless convexification on the Mars examples: tightness, feasibility, tf, mesh, P3/P4."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from guidance.convex import (
    P4_ERROR_MARGIN,
    ClarabelOptions,
    ConvexLandingGuidance,
    LcvxResult,
    resimulate,
    solve_lcvx,
)
from ocp.errors import ProblemDefinitionError
from ocp.result import SolveResult
from ocp.seed.mars import mars_min_error, mars_min_fuel
from ocp.status import Status

# Source: issue 5, "the relaxation is tight (gap <= 1e-6 relative) at every minimum-fuel optimum".
GAP_TOL = 1e-6


@pytest.fixture(scope="module")
def mars50():
    return ConvexLandingGuidance(mars_min_fuel(50))


@pytest.fixture(scope="module")
def optimum(mars50):
    return mars50.solve()


def test_mars_min_fuel_solves_tight_and_feasible(optimum, mars50, feasible):
    res = optimum
    assert isinstance(res, LcvxResult) and isinstance(res, SolveResult)
    assert res.status is Status.SOLVED, res.message
    assert res.lossless_gap <= GAP_TOL
    feasible(mars50.problem, res.trajectory)
    lo, hi = mars50.problem.paper_bracket
    assert lo < res.final_time < hi
    # Source: data file: 400 kg of propellant; a landing needs some of it.
    assert 0 < res.fuel <= 400.0 + 1e-6
    np.testing.assert_allclose(res.cost, res.fuel)
    assert res.trajectory.x.shape == (7, 51) and res.trajectory.u.shape == (3, 51)
    assert res.trajectory.costate is None
    assert res.duals["dynamics"].shape == (7, 50)
    assert res.stats.backend == "clarabel" and res.stats.raw_status == "optimal"
    assert res.tf_search.solves <= 12 and res.solves == res.tf_search.solves + 1


def test_tf_is_located_to_a_hundredth_of_a_second(optimum, mars50):
    tf = optimum.final_time
    left, right = mars50.solve(tf - 0.01), mars50.solve(tf + 0.01)
    # The fuel's derivative changes sign across tf* +- 0.01 s: the minimiser lies in between.
    assert left.dfuel_dtf < 0 < right.dfuel_dtf
    # Fuel at the neighbours is no lower (to Clarabel's accuracy, ~1e-9 of m_wet).
    assert min(left.fuel, right.fuel) >= optimum.fuel - 2e-6


@pytest.mark.parametrize("tf", [76.0, 80.0])
def test_envelope_derivative_matches_neighbouring_solves(mars50, tf):
    d = 0.02
    central = (mars50.solve(tf + d).fuel - mars50.solve(tf - d).fuel) / (2 * d)
    # Central-difference error ~ f''' d^2 / 6, far below 1e-3 kg/s here.
    np.testing.assert_allclose(mars50.solve(tf).dfuel_dtf, central, rtol=1e-3, atol=1e-4)


@pytest.mark.parametrize("tf", [10.0, 20.0, 60.0, 120.0])
def test_tf_outside_the_window_is_infeasible_not_an_exception(mars50, tf):
    # 10 s is below the paper's t_min = 14.2 s; 20 and 60 s are too short to stop on target,
    # 120 s too long for the propellant at rho1 (the window is ~75-81 s).
    res = mars50.solve(tf)
    assert res.status is Status.INFEASIBLE
    assert res.trajectory is None and res.fuel is None and not res.success
    assert f"{tf:.6g}" in res.message


def test_fuel_converges_with_the_mesh_and_zoh_meets_foh(optimum):
    tf = optimum.final_time
    Ns = (40, 80, 160)  # ZOH at 20 intervals cannot land at tf* (its window is narrower)
    fuel = {h: [] for h in ("foh", "zoh")}
    miss = []
    for N in Ns:
        p = mars_min_fuel(N)
        for hold in fuel:
            r = ConvexLandingGuidance(p, hold=hold).solve(tf)
            assert r.status is Status.SOLVED and r.lossless_gap <= GAP_TOL
            fuel[hold].append(r.fuel)
            if hold == "foh":
                miss.append(resimulate(p, r.trajectory, hold="foh", holds="thrust").position_miss)
    foh, zoh = np.array(fuel["foh"]), np.array(fuel["zoh"])
    d = np.abs(np.diff(foh))
    assert d[1] < 0.5 * d[0], foh  # differences shrink (second order: ~1/4)
    gap = np.abs(zoh - foh)
    assert gap[1] < 0.7 * gap[0] and gap[2] < 0.7 * gap[1], (zoh, foh)
    # A thrust-hold plant misses by the hold mismatch, which shrinks with refinement (FOH
    # thrust: ~1/4 per doubling) and is small (test_resimulate.py: the acceleration hold).
    assert miss[1] < 0.5 * miss[0] and miss[2] < 0.5 * miss[1], miss
    assert miss[0] < 1.0


def test_reachable_target_has_zero_landing_error(feasible):
    p = mars_min_error(40)
    res = solve_lcvx(p)
    assert res.status is Status.SOLVED and res.stage == "P4-within"
    assert res.p3.status is Status.SOLVED and res.p3.stage == "P3"
    assert res.p3.landing_error < 1e-3  # m: the target is reachable
    assert res.landing_error < 1e-3 and res.lossless_gap <= GAP_TOL
    feasible(p, res.trajectory)
    # With zero landing error, P4-within is the pinpoint P4 at the same tf.
    pin = solve_lcvx(replace(p, objective="min-fuel"), tf=res.final_time)
    np.testing.assert_allclose(res.fuel, pin.fuel, rtol=0, atol=1e-3)


@pytest.fixture(scope="module")
def far():
    # r0 moved 5 km downrange: out of reach for the 400 kg of propellant.
    return replace(mars_min_error(40), initial_position=[1500.0, 0.0, 5000.0])


@pytest.fixture(scope="module")
def far_result(far):
    return solve_lcvx(far)


def test_unreachable_target_gives_min_error_then_lands_that_far(far, far_result, feasible):
    res = far_result
    assert res.p3.status is Status.SOLVED
    d_star = res.p3.landing_error
    assert d_star > 100.0  # m: clearly out of reach
    assert res.success and res.stage == "P4-within", res.message
    # P4 is bounded by d* (1 + P4_ERROR_MARGIN); it cannot land closer than the P3 minimum.
    # Tolerance 1e-4 m: Clarabel's feasibility tolerance 1e-9 on the scaled length (10 km here).
    assert d_star - 1e-4 <= res.landing_error <= d_star * (1 + P4_ERROR_MARGIN) + 1e-4
    assert res.lossless_gap <= GAP_TOL
    feasible(far, res.trajectory, pinpoint=False)
    # The pinpoint problem is infeasible and says the target is out of reach.
    pin = solve_lcvx(replace(far, objective="min-fuel"))
    assert pin.status is Status.INFEASIBLE and "out of reach" in pin.message


def test_p3_error_is_minimal_at_its_tf(far, far_result):
    tf = far_result.final_time
    g = ConvexLandingGuidance(replace(far, objective="min-fuel"))
    landing = far_result.trajectory.x[0:3, -1]
    # Landing exactly where P4 landed is feasible ...
    assert g.solve(tf, target=landing).success
    # ... but 1 % closer to the target along the same line is not (P3 was the minimum).
    closer = 0.99 * landing + 0.01 * far.target
    assert g.solve(tf, target=closer).status is Status.INFEASIBLE


def test_p3_at_an_infeasible_tf_is_reported(far):
    res = ConvexLandingGuidance(far).solve(15.0)
    assert res.status is Status.INFEASIBLE and res.stage == "P3" and res.trajectory is None


def test_resolve_with_new_state_equals_a_fresh_build(mars50):
    r0, v0, tf = [1600.0, 150.0, 1900.0], [-70.0, 5.0, 95.0], 78.0
    again = mars50.solve(tf, initial_position=r0, initial_velocity=v0)
    fresh = solve_lcvx(replace(mars50.problem, initial_position=r0, initial_velocity=v0), tf=tf)
    assert again.status is fresh.status is Status.SOLVED
    np.testing.assert_allclose(again.fuel, fresh.fuel, rtol=1e-8)
    for mode in ("fuel", "elastic"):
        assert mars50._socp(mode).problem.is_dpp()


def test_planet_rotation_is_in_the_discretization(feasible):
    # An exaggerated rate (1e-3 rad/s about e3) makes the Coriolis term matter.
    rot = replace(mars_min_fuel(50).vehicle, planet_rate=(0.0, 0.0, 1e-3))
    p = replace(mars_min_fuel(50), vehicle=rot)
    res = solve_lcvx(p, tf=78.0)
    assert res.status is Status.SOLVED and res.lossless_gap <= GAP_TOL
    feasible(p, res.trajectory)
    own = resimulate(p, res.trajectory).position_miss
    plain = solve_lcvx(mars_min_fuel(50), tf=78.0)
    ignored = resimulate(p, plain.trajectory).position_miss
    assert own < 1.0 and ignored > 20 * own, (own, ignored)


def test_pointing_cone_and_speed_bound_hold(feasible):
    p = replace(mars_min_fuel(40), pointing_deg=80.0, max_speed=130.0)
    res = solve_lcvx(p, tf=78.0)
    assert res.status is Status.SOLVED and res.lossless_gap <= GAP_TOL
    feasible(p, res.trajectory)
    tight = solve_lcvx(replace(p, max_speed=100.0), tf=78.0)  # below ||v0|| = 125 m/s
    assert tight.status is Status.INFEASIBLE


def test_zoh_repeats_the_last_hold(feasible):
    p = mars_min_fuel(30)
    res = solve_lcvx(p, tf=78.0, hold="zoh")
    assert res.status is Status.SOLVED and res.lossless_gap <= GAP_TOL
    assert res.acceleration.shape == (3, 30)
    np.testing.assert_array_equal(res.trajectory.u[:, -1], res.trajectory.u[:, -2])
    feasible(p, res.trajectory)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: ConvexLandingGuidance(mars_min_fuel(10), hold="rk4"), "hold"),
        (lambda: ConvexLandingGuidance("mars"), "problem"),
        (lambda: ConvexLandingGuidance(mars_min_fuel(10), options={"max_iter": 3}), "options"),
        (lambda: ClarabelOptions(max_iter=0), "options.max_iter"),
        (lambda: ConvexLandingGuidance(mars_min_fuel(10)).solve(-1.0), "tf"),
        (lambda: ConvexLandingGuidance(mars_min_fuel(10)).solve(1e5), "tf"),
        (
            lambda: ConvexLandingGuidance(mars_min_fuel(10)).solve(70.0, initial_position=[1, 2]),
            "initial_state",
        ),
        (lambda: ConvexLandingGuidance(mars_min_fuel(10)).solve(70.0, target=[0, 0]), "target"),
    ],
)
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ProblemDefinitionError) as err:
        call()
    assert err.value.field == field


def test_gap_measure_flags_a_loose_relaxation():
    # Source: convex-landing-data.md: "In the landing-error step (P3) the optimum is not unique
    # when the target is reachable, so the check belongs on the P4 step." P3 need not be tight;
    # the measure must see it (a gap check that cannot fail is worthless).
    res = ConvexLandingGuidance(mars_min_error(40)).solve(80.0)
    assert res.p3.lossless_gap > 1e-3
    assert res.lossless_gap <= GAP_TOL


def test_initial_state_duals_are_the_fuel_gradient(mars50):
    # Envelope theorem with CVXPY's convention L = J~ + y . (x~_0 - x0~): dJ~/dx0~ = -y_initial.
    # fuel = m_wet (1 - exp(-J~)) so d fuel / d r0_i = -m_N y_i / L (dual_scaling documents L).
    tf, d = 78.0, 0.5
    base = mars50.solve(tf)
    y, L = base.duals["initial"], base.dual_scaling["L"]
    m_n = base.trajectory.x[6, -1]
    r0 = mars50.problem.initial_position
    for i in (0, 2):
        e = np.eye(3)[i] * d
        plus = mars50.solve(tf, initial_position=r0 + e).fuel
        minus = mars50.solve(tf, initial_position=r0 - e).fuel
        np.testing.assert_allclose(-m_n * y[i] / L, (plus - minus) / (2 * d), rtol=1e-3, atol=1e-5)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_envelope_derivative_for_each_hold(hold):
    g = ConvexLandingGuidance(mars_min_fuel(30), hold=hold)
    tf, d = 79.0, 0.02
    central = (g.solve(tf + d).fuel - g.solve(tf - d).fuel) / (2 * d)
    np.testing.assert_allclose(g.solve(tf).dfuel_dtf, central, rtol=1e-3, atol=1e-4)


def test_convex_solution_satisfies_the_general_ocp(optimum, mars50):
    # The same problem through to_ocp: its path constraints g <= 0 hold at every node of the
    # convex solution and its terminal target is met (the dynamics agree via resimulate).
    ocp = mars50.problem.to_ocp(optimum.final_time)
    traj = optimum.trajectory
    fn = ocp.functions
    g = np.hstack([np.array(fn.g(0, traj.x[:, k], traj.u[:, k], [])) for k in range(traj.t.size)])
    scale = np.array([13258.2, 13258.2, 1905.0, 2500.0])[:, None]  # N, N, kg, m
    assert np.max(g / scale) <= 1e-7, dict(zip(ocp.path_constraint_names, g.max(axis=1)))
    np.testing.assert_allclose(np.array(fn.h(0, traj.x[:, -1], [])).ravel(), 0, atol=1e-6)


def test_constraint_check_fails_on_a_corrupted_trajectory(optimum, mars50):
    from dataclasses import replace as dreplace

    from guidance.convex import constraint_violation

    traj = optimum.trajectory
    ok = constraint_violation(mars50.problem, traj)
    assert max(ok.values()) < 1e-9
    hot = dreplace(traj, u=traj.u * 1.2)  # above rho2 somewhere
    assert constraint_violation(mars50.problem, hot)["thrust_max"] > 1e-3
    x = traj.x.copy()
    x[0, 20] = -5.0  # underground, below the glide slope
    assert constraint_violation(mars50.problem, dreplace(traj, x=x))["glide_slope"] > 1e-4


def test_out_of_reach_tf_minimises_the_landing_error(far, far_result):
    # The tf search refines tf on P3's own error: neighbouring tf land no closer.
    g = ConvexLandingGuidance(far)
    tf, d_star = far_result.final_time, far_result.p3.landing_error
    for t in (tf - 0.05, tf + 0.05):
        assert g.solve(t).p3.landing_error >= d_star - 1e-4  # m (Clarabel's tolerance on 10 km)
    stages = {e.stage for e in far_result.tf_search.evaluations}
    assert stages == {"elastic", "P3"}
    assert far_result.solves == far_result.tf_search.solves + 2


def test_dynamics_duals_propagate_like_a_costate(optimum, mars50):
    # Stationarity in x~_0 for the r, v rows (no path constraint active at node 0):
    # y_initial = Phi^T y_dynamics[:, 0], i.e. p_0 = Phi^T p_1 with p_{k+1} = -y_dynamics[:, k].
    phi = np.array(mars50._disc(optimum.final_time, 0.0)[0])
    y_init, y_dyn = optimum.duals["initial"], optimum.duals["dynamics"]
    np.testing.assert_allclose(y_init[:6], (phi.T @ y_dyn[:, 0])[:6], rtol=1e-6, atol=1e-9)


@pytest.mark.slow
def test_foh_fuel_converges_monotonically_faster_than_first_order():
    tf = 78.0
    fuel = np.array([solve_lcvx(mars_min_fuel(N), tf=tf).fuel for N in (25, 50, 100, 200, 400)])
    d = np.diff(fuel)
    assert np.all(d < 0), fuel  # monotone here (not guaranteed: new nodes add constraints too)
    # Differences shrink by more than 2x per doubling (first order would be 2x); the thrust
    # switches between its bounds, so a clean order 2 is not expected.
    assert np.all(np.abs(d[:-1]) / np.abs(d[1:]) > 2.2), fuel


def test_a_tf_guess_finds_the_same_optimum(optimum, mars50):
    res = mars50.solve(tf_guess=optimum.final_time + 2.0)
    assert res.tf_search.evaluations[0].tf == optimum.final_time + 2.0
    # Both searches end with a bracket of width <= 0.01 s around the same minimiser.
    np.testing.assert_allclose(res.final_time, optimum.final_time, atol=0.02)
    with pytest.raises(ProblemDefinitionError):
        mars50.solve(tf_guess=float("nan"))


def test_search_finds_the_previous_searchs_optimum(optimum):
    # Source: tf* of mars-min-fuel at N = 50 from the secant search before issue 12's second
    # session (commit 38ac2f4: 9 solves, final bracket 0.0058 s). Both brackets are <= 0.01 s.
    np.testing.assert_allclose(optimum.final_time, 77.52175, atol=0.01)


def test_search_steps_from_outside_the_window_into_it(optimum):
    # The default first tf (40 % into A&P's bracket) misses the target; the Newton step on the
    # elastic penalty must land inside the landing window (zero miss), not across it.
    first, second = optimum.tf_search.evaluations[:2]
    assert first.miss > 1.0  # m
    assert second.miss < 1e-6 and second.tf > first.tf


def test_stats_report_every_socp_of_the_solve(optimum):
    # issue 12: stats.solver_time used to be the last SOCP's only (23 of 306 ms)
    stats = optimum.stats
    socps = optimum.socps
    search = optimum.tf_search
    assert len(socps) == optimum.solves == search.solves + 1  # the search, then P4
    assert [s.mode for s in socps] == ["elastic"] * search.solves + ["fuel"]
    np.testing.assert_allclose([s.tf for s in socps[:-1]], [e.tf for e in search.evaluations])
    assert socps[-1].tf == optimum.final_time
    np.testing.assert_allclose(stats.solver_time, sum(s.solver_time for s in socps))
    assert stats.iterations == sum(s.iterations for s in socps)
    assert all(s.solver_time > 0 and s.iterations > 0 for s in socps)
    assert stats.solver_time <= stats.wall_time <= stats.extra["total_time"]


def test_stats_of_a_fixed_tf_solve_are_its_one_socp(mars50, optimum):
    res = mars50.solve(optimum.final_time)
    (socp,) = res.socps
    assert socp.mode == "fuel" and res.stats.solver_time == socp.solver_time
