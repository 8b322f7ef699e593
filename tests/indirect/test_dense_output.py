"""The indirect solvers attach their own interpolant to the trajectory (`ocp.Trajectory.dense`):
between the nodes it is the method's solution, not a chord of the samples."""

import numpy as np

from indirect import Collocation, solve_collocation, solve_multiarc
from ocp import Status, bryson_denham_jump, bryson_denham_problem
from tests.indirect.test_multiarc import _boundary_structure, _unconstrained_guess
from tests.problems import ScalarLQ


def test_collocation_trajectory_between_nodes_is_solve_bvps_cubic():
    # Source: closed form (tests/problems.py ScalarLQ: Riccati in time-to-go, x' = (a - b S) x)
    lq = ScalarLQ()
    res = solve_collocation(lq.problem(), Collocation(nodes=6))
    assert res.success, res.detail
    traj = res.trajectory
    assert traj.interpolation == "dense"
    mid = 0.5 * (traj.t[:-1] + traj.t[1:])
    exact = np.asarray(lq.state(mid)).ravel()
    dense_err = np.max(np.abs(traj(mid)[0] - exact))
    linear_err = np.max(np.abs(np.interp(mid, traj.t, traj.x[0]) - exact))
    # the C1 cubic is fourth-order accurate, the chord second order: between the nodes the
    # dense value must be far closer to the closed form than the linear one
    assert dense_err < 0.05 * linear_err, (dense_err, linear_err)
    # at the nodes it passes through the samples
    np.testing.assert_allclose(traj(traj.t), traj.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.costate_at(traj.t), traj.costate, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.control_at(traj.t), traj.u, rtol=0, atol=1e-9)


def test_multiarc_trajectory_keeps_the_costate_jump_sharp():
    # Source: Bryson & Ho 1975, Sec. 3.11: l = 1/9, entry at t1 = 3 l, p(t1-) = p(t1+) + eta
    # dg/dx with g = x1 - l, eta = 2 / (9 l^2) = 18: p1 drops by 18 across the entry.
    limit = 1.0 / 9.0
    res = solve_multiarc(bryson_denham_problem(limit), _boundary_structure(),
                         _unconstrained_guess())  # fmt: skip
    assert res.status is Status.SOLVED, res.message
    traj, t1, eps = res.trajectory, 3 * limit, 1e-7
    assert traj.interpolation == "dense"
    before, after = traj.costate_at(np.array([t1 - eps, t1 + eps]))[0]
    np.testing.assert_allclose(before - after, bryson_denham_jump(limit), rtol=1e-5)
    # the samples' chord smears the jump over one step: the same two instants differ by a
    # fraction of it, so the dense path is what keeps it
    chord = np.interp([t1 - eps, t1 + eps], traj.t, traj.costate[0])
    assert abs(chord[0] - chord[1]) < 0.01 * bryson_denham_jump(limit)


def test_shooting_trajectory_between_samples_is_the_integrators_dense_output():
    # Source: closed form (ScalarLQ). Five samples only: the chord between them is visibly
    # wrong, solve_ivp's own interpolant (DOP853, rtol 1e-10) is not.
    from indirect import ShootingOptions, SingleShooting, solve_shooting

    lq = ScalarLQ()
    res = solve_shooting(lq.problem(), SingleShooting(), options=ShootingOptions(samples=5))
    assert res.success, res.detail
    traj = res.trajectory
    assert traj.interpolation == "dense"
    mid = 0.5 * (traj.t[:-1] + traj.t[1:])
    mid = mid[np.diff(traj.t) > 0]
    exact = np.asarray(lq.state(mid)).ravel()
    dense_err = np.max(np.abs(traj(mid)[0] - exact))
    linear_err = np.max(np.abs(np.interp(mid, traj.t, traj.x[0]) - exact))
    assert dense_err < 1e-6 < 1e-3 < linear_err, (dense_err, linear_err)
    np.testing.assert_allclose(traj.control_at(traj.t), traj.u, rtol=0, atol=1e-9)
