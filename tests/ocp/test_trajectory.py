"""`Trajectory.concatenate`: the one way phases and pieces are joined."""

from __future__ import annotations

import numpy as np
import pytest

from ocp import ProblemDefinitionError, Trajectory


def test_concatenate_chains_pieces_and_marks_the_boundary():
    a = Trajectory(
        t=np.linspace(0, 2, 3),
        x=np.ones((2, 3)),
        u=np.zeros((1, 3)),
        costate=np.ones((2, 3)),
        state_names=("p", "v"),
        state_units=("m", "m/s"),
    )
    b = Trajectory(t=np.linspace(0, 1, 2), x=2 * np.ones((2, 2)), u=np.ones((1, 2)),
                   costate=np.zeros((2, 2)))  # fmt: skip
    joined = Trajectory.concatenate([a, b])
    np.testing.assert_array_equal(joined.t, [0, 1, 2, 2, 3])  # 2 twice: the boundary
    assert joined.x.shape == (2, 5) and joined.costate.shape == (2, 5)
    assert joined.state_names == ("p", "v") and joined.state_units == ("m", "m/s")
    at = Trajectory.concatenate([a, b], starts=[10.0, 20.0], meta={"k": 1})
    np.testing.assert_array_equal(at.t, [10, 11, 12, 20, 21])
    assert at.meta == {"k": 1}
    no_costate = Trajectory(t=[0.0, 1.0], x=np.ones((2, 2)), u=np.ones((1, 2)))
    assert Trajectory.concatenate([a, no_costate]).costate is None
    with pytest.raises(ProblemDefinitionError, match="pieces"):
        Trajectory.concatenate([])
    with pytest.raises(ProblemDefinitionError, match="pieces"):
        Trajectory.concatenate([a, Trajectory(t=[0.0, 1.0], x=np.ones((3, 2)), u=np.ones((1, 2)))])
    with pytest.raises(ProblemDefinitionError, match="starts"):
        Trajectory.concatenate([a, b], starts=[0.0])
