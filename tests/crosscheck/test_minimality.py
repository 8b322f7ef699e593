"""Independent minimality: zero on extremals, the closed-form gap on corrupted ones."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from crosscheck.hamiltonian_minimum import minimality
from indirect.landing import powered_descent_minimiser
from ocp import FixedTime, FreeTime, OptimalControlProblem, TargetState, Trajectory
from ocp.errors import ProblemDefinitionError
from ocp.landing import THRUST_NORM_SMOOTHING, PoweredDescentProblem
from tests.problems import ScalarLQ

# A correct extremal's gap is rounding: H is evaluated at two nearby points of a smooth
# function, ~1e-15 |H| each.
ROUNDING = 1e-10


def lq_trajectory(lq: ScalarLQ, costate_factor: float = 1.0) -> Trajectory:
    t = np.linspace(0.0, lq.T, 41)
    p = lq.costate(t)
    u = -lq.b * p / (2 * lq.r)  # Source: ScalarLQ docstring, u* = -(b S / r) x, p = 2 S x
    return Trajectory(t=t, x=lq.state(t), u=u, costate=costate_factor * p)


def test_lq_extremal_has_no_gap():
    lq = ScalarLQ()
    traj = lq_trajectory(lq)
    m = minimality(lq.problem(), traj)
    assert abs(m.gap) <= ROUNDING, m.as_dict()
    np.testing.assert_allclose(m.minimisers, traj.u, rtol=1e-7, atol=1e-9 * np.abs(traj.u).max())
    assert m.times.size == traj.t.size


def test_lq_doubled_costate_gap_is_the_closed_form():
    # With p' = 2 p the minimiser is v* = -b p' / (2 r) = 2 u, and since H is quadratic in v
    # with curvature r: H(u) - H(v*) = r (u - v*)^2 = r u^2 (Source: completing the square).
    lq = ScalarLQ()
    traj = lq_trajectory(lq, costate_factor=2.0)
    m = minimality(lq.problem(), traj)
    np.testing.assert_allclose(m.gaps, lq.r * traj.u[0] ** 2, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(m.minimisers[0], 2 * traj.u[0], rtol=1e-7)
    assert m.gap > 0.1


def double_integrator_min_time() -> tuple[OptimalControlProblem, Trajectory]:
    """Rest-to-rest from y = 1 in minimum time, |u| <= 1: T = 2, switch at t = 1.

    Source: D. E. Kirk, *Optimal Control Theory*, 1970, sec. 5.4. With H = 1 + p1 v + p2 u,
    p1 = 1, p2 = 1 - t (H = 0 at t = 0 with u = -1 fixes p2(0) = 1; p2(1) = 0 at the switch).
    """
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="min-time-double-integrator",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=1.0,
        initial_state=[1.0, 0.0],
        final_time=FreeTime(guess=2.0, bounds=(0.5, 5.0)),
        terminal=TargetState(indices=(0, 1), values=(0.0, 0.0)),
        control_lower=[-1.0],
        control_upper=[1.0],
    )
    t = np.linspace(0.0, 2.0, 40)  # no node at the switch t = 1
    first = t < 1.0
    y = np.where(first, 1 - t**2 / 2, (2 - t) ** 2 / 2)
    v = np.where(first, -t, t - 2)
    uu = np.where(first, -1.0, 1.0)
    p = np.vstack([np.ones_like(t), 1 - t])
    return prob, Trajectory(t=t, x=np.vstack([y, v]), u=uu, costate=p)


def test_bang_bang_extremal_has_no_gap_and_reversed_costate_does():
    prob, traj = double_integrator_min_time()
    m = minimality(prob, traj)
    assert abs(m.gap) <= ROUNDING, m.as_dict()
    np.testing.assert_allclose(m.minimisers, traj.u, atol=1e-9)
    # p -> -p makes the solution's control the maximiser: gap = H(u) - H(-u) = 2 |p2|
    # (Source: H affine in u with slope p2 on [-1, 1]).
    bad = Trajectory(t=traj.t, x=traj.x, u=traj.u, costate=-traj.costate)
    m_bad = minimality(prob, bad)
    np.testing.assert_allclose(m_bad.gaps, 2 * np.abs(1 - traj.t), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(m_bad.time, 0.0)


def test_concave_hamiltonian_stationary_point_is_found_to_be_a_maximum():
    # L = x^2 - u^2, dx/dt = u, |u| <= 1: H = x^2 - u^2 + p u. The stationary point u = p/2
    # maximises H; the minimum sits at the vertex -sign(p):
    # H(p/2) - H(-sign p) = (x^2 + p^2/4) - (x^2 - 1 - |p|) = (1 + |p|/2)^2.
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="concave",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x**2 - u**2,
        initial_state=[1.0],
        final_time=FixedTime(1.0),
        control_lower=[-1.0],
        control_upper=[1.0],
    )
    t = np.linspace(0.0, 1.0, 21)
    p = 1.5 - 2.5 * t  # crosses 0: both vertices are found
    traj = Trajectory(t=t, x=1 - 0.3 * t, u=p / 2, costate=p)
    m = minimality(prob, traj)
    np.testing.assert_allclose(m.gaps, (1 + np.abs(p) / 2) ** 2, rtol=1e-9)
    nonzero = np.abs(p) > 1e-12
    np.testing.assert_allclose(m.minimisers[0, nonzero], -np.sign(p[nonzero]), atol=1e-9)
    assert m.gap > 0.3


def test_concave_hamiltonian_without_a_box_has_no_minimum():
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="concave-unbounded",
        state=x,
        control=u,
        dynamics=u,
        running_cost=x**2 - u**2,
        initial_state=[1.0],
        final_time=FixedTime(1.0),
    )
    t = np.linspace(0.0, 1.0, 11)
    p = np.ones_like(t)
    m = minimality(prob, Trajectory(t=t, x=np.ones_like(t), u=p / 2, costate=p))
    # H is unbounded below: no control is a minimiser, the gap is as large as the search goes
    assert m.gap > 10.0, m.as_dict()


def test_thrust_annulus_is_the_control_set():
    # The convex landing's control set is the annulus rho1 <= ||T|| <= rho2 stated as path
    # constraints in to_ocp; the reference minimiser is the problem's own closed form
    # (primer vector, Source: Acikmese & Ploen 2007, Sec. III; indirect.powered_descent_minimiser).
    landing = PoweredDescentProblem()
    prob = landing.to_ocp(tf=50.0)
    veh = landing.vehicle
    rng = np.random.default_rng(3)
    K = 12
    t = np.linspace(0.0, 50.0, K)
    x = np.vstack([rng.normal(size=(6, K)) * 100.0, np.full(K, veh.wet_mass)])
    lam = rng.normal(size=(7, K)) * np.array([1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0, 1.0])[:, None]
    # alternate the switching function's sign so both rho1 and rho2 arcs appear
    lam[6] = np.where(np.arange(K) % 2 == 0, -1.0, 1.0) * 10.0
    lam_sym = ca.SX.sym("lam", 7)
    minimiser = powered_descent_minimiser(landing)
    law = ca.Function(
        "law",
        [prob.time, prob.state, lam_sym, prob.parameters],
        [minimiser(prob.time, prob.state, lam_sym, prob.parameters)],
    )
    T_star = np.hstack([np.array(law(t[k], x[:, k], lam[:, k], [])) for k in range(K)])
    norms = np.linalg.norm(T_star, axis=0)
    assert np.any(np.isclose(norms, veh.thrust_min)) and np.any(np.isclose(norms, veh.thrust_max))
    traj = Trajectory(t=t, x=x, u=T_star, costate=lam)
    m = minimality(prob, traj)
    assert set(m.constraints) == {"thrust_min", "thrust_max"}
    assert abs(m.gap) <= 1e-9, m.as_dict()
    np.testing.assert_allclose(m.minimisers, T_star, rtol=1e-5, atol=1e-4 * veh.thrust_max)

    # zero thrust is inside the box but outside the annulus: the box alone would hide the gap
    zero = Trajectory(t=t, x=x, u=np.zeros_like(T_star), costate=lam)

    # to_ocp's mass flow uses ||T||_eps = sqrt(||T||^2 + eps^2) (Source: ocp.landing,
    # eps = THRUST_NORM_SMOOTHING rho1), which is eps, not 0, at zero thrust
    eps = THRUST_NORM_SMOOTHING * veh.thrust_min

    def H_thrust(v):  # the thrust terms of H: lam_v . T / m - alpha lam_m ||T||_eps
        norm = np.sqrt(np.sum(v**2, axis=0) + eps**2)
        return np.sum(lam[3:6] * v, axis=0) / veh.wet_mass - veh.alpha * lam[6] * norm

    m0 = minimality(prob, zero)
    np.testing.assert_allclose(
        m0.gaps, H_thrust(np.zeros_like(T_star)) - H_thrust(T_star), rtol=1e-6
    )


def test_bad_input():
    lq = ScalarLQ()
    traj = lq_trajectory(lq)
    with pytest.raises(ProblemDefinitionError, match="costate"):
        minimality(lq.problem(), Trajectory(t=traj.t, x=traj.x, u=traj.u))
    with pytest.raises(ProblemDefinitionError, match="samples"):
        minimality(lq.problem(), traj, samples=1)
    with pytest.raises(ProblemDefinitionError, match="max_times"):
        minimality(lq.problem(), traj, max_times=True)


def test_long_grid_is_subsampled():
    lq = ScalarLQ()
    t = np.linspace(0.0, lq.T, 1001)
    p = lq.costate(t)
    traj = Trajectory(t=t, x=lq.state(t), u=-lq.b * p / (2 * lq.r), costate=2.0 * p)
    m = minimality(lq.problem(), traj, max_times=50)
    assert m.times.size == 50 and m.times[0] == 0.0 and m.times[-1] == lq.T
    np.testing.assert_allclose(m.gap_absolute, np.max(lq.r * traj.u[0] ** 2), rtol=1e-6)


def test_one_refinement_nlp_per_problem_serves_every_trajectory():
    # The refinement NLP is built once per problem and grid size; the H scale is a parameter.
    # A reused NLP must still give each trajectory its own closed-form gap: extremal (0), then
    # doubled costate (r u^2, a different H scale), then the extremal again.
    lq = ScalarLQ()
    problem = lq.problem()
    good, bad = lq_trajectory(lq), lq_trajectory(lq, costate_factor=2.0)
    first = minimality(problem, good)
    nlp = problem.derived["minimality"]["nlp"][good.t.size]  # kept with the problem
    doubled = minimality(problem, bad)
    again = minimality(problem, good)
    assert problem.derived["minimality"]["nlp"] == {good.t.size: nlp}
    np.testing.assert_allclose(doubled.gaps, lq.r * bad.u[0] ** 2, rtol=1e-8, atol=1e-12)
    assert abs(first.gap) <= ROUNDING and abs(again.gap) <= ROUNDING
    np.testing.assert_allclose(again.minimisers, first.minimisers, rtol=0, atol=1e-12)
