"""`Trajectory.dense`: evaluation between the nodes by the producing method's own interpolant."""

import numpy as np
import pytest

from ocp import Trajectory
from ocp.errors import ProblemDefinitionError

# Source: closed form. x(t) = t^3, u(t) = sin t, p(t) = exp(-t) on [0, 1], sampled at 5 nodes;
# the exact functions are the "method's interpolant".
T = np.linspace(0.0, 1.0, 5)
MID = 0.5 * (T[:-1] + T[1:])


def _exact(t):
    t = np.asarray(t, float)
    return t[None, :] ** 3, np.sin(t)[None, :], np.exp(-t)[None, :]


def _traj(dense=None):
    x, u, p = _exact(T)
    return Trajectory(t=T, x=x, u=u, costate=p, dense=dense)


def test_dense_interpolant_is_used_between_the_nodes():
    traj = _traj(_exact)
    assert traj.interpolation == "dense"
    np.testing.assert_allclose(traj(MID)[0], MID**3, rtol=1e-15, atol=0)
    np.testing.assert_allclose(traj.control_at(MID)[0], np.sin(MID), rtol=1e-15, atol=0)
    np.testing.assert_allclose(traj.costate_at(MID)[0], np.exp(-MID), rtol=1e-15, atol=0)
    # scalar time gives the component vector, as the linear path does
    assert traj(0.3).shape == (1,)
    np.testing.assert_allclose(traj(0.3), [0.027], rtol=1e-14)


def test_without_it_the_samples_are_interpolated_linearly():
    traj = _traj()
    assert traj.interpolation == "linear"
    lin = 0.5 * (T[:-1] ** 3 + T[1:] ** 3)
    np.testing.assert_allclose(traj(MID)[0], lin, rtol=1e-15)
    # and linear interpolation of t^3 is visibly wrong there: the dense path is not a no-op
    assert np.max(np.abs(lin - MID**3)) > 1e-2


def test_resample_keeps_the_interpolant_and_a_two_part_dense_leaves_the_costate_linear():
    fine = np.linspace(0.0, 1.0, 41)
    res = _traj(_exact).resample(fine)
    np.testing.assert_allclose(res.x[0], fine**3, rtol=1e-15, atol=0)
    assert res.interpolation == "dense"
    two = _traj(lambda t: _exact(t)[:2])
    np.testing.assert_allclose(two(MID)[0], MID**3, rtol=1e-15)
    lin_p = 0.5 * (np.exp(-T[:-1]) + np.exp(-T[1:]))
    np.testing.assert_allclose(two.costate_at(MID)[0], lin_p, rtol=1e-15)


def test_queries_outside_the_grid_are_clamped_like_the_linear_path():
    traj = _traj(_exact)
    np.testing.assert_allclose(traj(np.array([-1.0, 2.0]))[0], [0.0, 1.0], rtol=0, atol=1e-15)


def test_a_non_callable_dense_is_refused_by_name():
    with pytest.raises(ProblemDefinitionError, match="dense"):
        _traj(dense=np.zeros(3))


def test_a_pickled_trajectory_keeps_its_samples_and_drops_the_interpolant():
    import pickle

    traj = _traj(lambda t: _exact(t))  # a closure, as the solvers attach: not picklable
    copy = pickle.loads(pickle.dumps(traj))
    assert copy.interpolation == "linear"
    np.testing.assert_array_equal(copy.x, traj.x)
    np.testing.assert_array_equal(copy.costate, traj.costate)
    assert copy.state_names == traj.state_names
