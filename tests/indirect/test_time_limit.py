"""Every iterative indirect solve honours ``time_limit``: TIME_LIMIT with the last iterate.

No wall-clock bound is asserted (speed lives in benchmarks/): a limit far below the time of one
evaluation makes the deadline expire at its first check, deterministically; a generous limit
must not change the answer.
"""

from __future__ import annotations

import numpy as np
import pytest

from indirect import (
    Collocation,
    CollocationOptions,
    IndirectMultipleShooting,
    ShootingOptions,
    SingleShooting,
    solve_collocation,
    solve_shooting,
)
from ocp import Deadline, ProblemDefinitionError, Status, TimeLimitReached, check_time_limit
from tests.problems import ScalarLQ

TINY = 1e-9  # [s] expires before the first right-hand-side evaluation can finish


def test_deadline_expires_and_raises():
    d = Deadline(TINY)
    while not d.expired:
        pass
    with pytest.raises(TimeLimitReached):
        d.check()
    assert Deadline(None).remaining == np.inf and not Deadline(None).expired


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), True, "5", 1j])
def test_time_limit_validation_names_the_option(bad):
    with pytest.raises(ProblemDefinitionError) as err:
        ShootingOptions(time_limit=bad)
    assert err.value.field == "options.time_limit"
    with pytest.raises(ProblemDefinitionError) as err:
        CollocationOptions(time_limit=bad)
    assert err.value.field == "options.time_limit"
    with pytest.raises(ProblemDefinitionError):
        check_time_limit("x", bad)


@pytest.mark.parametrize(
    "method, options",
    [
        (SingleShooting(), ShootingOptions(time_limit=TINY)),
        (IndirectMultipleShooting(segments=3), ShootingOptions(time_limit=TINY)),
        (SingleShooting(), ShootingOptions(time_limit=TINY, homotopy=(1.0, 0.1))),
    ],
)
def test_shooting_stops_at_the_time_limit_with_its_iterate(method, options):
    prob = ScalarLQ().problem()
    res = solve_shooting(prob, method, options=options, initial_costate=[0.3], starts=3)
    assert res.status is Status.TIME_LIMIT and not res.success
    assert "time limit" in res.message + res.detail
    # The last iterate comes back: the given guess (no Newton step could be taken).
    np.testing.assert_allclose(res.initial_costate, [0.3], rtol=0, atol=0)
    assert res.starts_tried == 1  # no new start after the deadline


def test_shooting_with_a_generous_limit_still_solves():
    lq = ScalarLQ()
    res = solve_shooting(lq.problem(), options=ShootingOptions(time_limit=600.0))
    assert res.status is Status.SOLVED
    # Source: closed form of tests/problems.py ScalarLQ (scalar Riccati, Anderson & Moore 2.3).
    np.testing.assert_allclose(res.cost, lq.cost(), rtol=1e-7, atol=0)


def test_collocation_stops_at_the_time_limit_with_its_iterate():
    prob = ScalarLQ().problem()
    res = solve_collocation(
        prob, Collocation(nodes=11), options=CollocationOptions(time_limit=TINY)
    )
    assert res.status is Status.TIME_LIMIT and res.stats.raw_status == "time-limit"
    # The iterate solve_bvp started from: the constant initial state on the 11-node mesh.
    assert res.trajectory is not None and res.trajectory.t.size == 11
    np.testing.assert_allclose(res.trajectory.x, 1.5, rtol=0, atol=0)


def test_collocation_with_a_generous_limit_still_solves():
    lq = ScalarLQ()
    res = solve_collocation(lq.problem(), options=CollocationOptions(time_limit=600.0))
    assert res.status is Status.SOLVED
    # Source: closed form (ScalarLQ); tolerance: solve_bvp's tol 1e-6 on the residual.
    np.testing.assert_allclose(res.cost, lq.cost(), rtol=1e-5, atol=0)


def test_mission_time_limit_reaches_every_phase():
    from indirect import solve_mission
    from ocp import MultiPhaseProblem

    lq = ScalarLQ().problem()
    mission = MultiPhaseProblem(name="two-lq", phases=(lq, lq))
    res = solve_mission(mission, time_limit=TINY)
    assert res.status is Status.TIME_LIMIT and not res.success
    assert len(res.phases) <= 1 and all(p.status is Status.TIME_LIMIT for p in res.phases)
    ok = solve_mission(mission, time_limit=600.0)
    assert ok.status is Status.SOLVED and len(ok.phases) == 2
    with pytest.raises(ProblemDefinitionError) as err:
        solve_mission(mission, time_limit=-1)
    assert err.value.field == "time_limit"
