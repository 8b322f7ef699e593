"""A `DirectResult` pickles (issue 22): its data exactly, its transcription by what built it.

The transcription's NLP and IPOPT instances are not serialised; the unpickled transcription
builds them on first use, so the costate map and the path impulses (which need the problem and
the method only) work at once and a warm start from the unpickled result still restarts IPOPT.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from guidance.direct import DirectTranscription, HermiteSimpson, Radau, solve_direct
from tests.pickling import assert_same, round_trip, user_problem


@pytest.fixture(scope="module")
def solved():
    """The user cart with its speed limit active: a path multiplier block that is not zero."""
    result = solve_direct(user_problem(speed_limit=0.6), HermiteSimpson(intervals=20))
    assert result.success, result.message
    assert np.abs(result.multipliers["path"].values).max() > 1e-3
    return result


def test_a_direct_result_round_trips_exactly(solved):
    back = round_trip(solved)
    assert_same(solved, back)  # trajectory, cost, stats, accuracy, multipliers, raw, attempts
    for name in solved.multipliers.names():
        assert np.array_equal(back.multipliers[name].values, solved.multipliers[name].values)
    assert back.cost == solved.cost and back.status is solved.status
    assert back.accuracy == solved.accuracy and back.stats == solved.stats


def test_the_transcription_is_rebuilt_on_first_use_only(solved):
    back = round_trip(solved)
    tr = back.transcription
    assert isinstance(tr, DirectTranscription) and "_s" not in vars(tr)
    assert tr.method.intervals == 20 and tr.problem.name == "user-cart"
    # the costate map and the impulses need no NLP: equal bit for bit, still unbuilt
    assert_same(solved.costate_trajectory(), back.costate_trajectory())
    assert_same(solved.path_impulses(), back.path_impulses())
    assert "_s" not in vars(tr)
    # a warm start from the unpickled result: IPOPT restarts at the optimum
    again = tr.solve(guess=back)
    assert "_s" in vars(tr) and again.success
    assert again.stats.iterations <= 2
    assert again.cost == pytest.approx(solved.cost, rel=1e-12)


def test_a_transcription_pickles_small_and_stays_usable():
    tr = DirectTranscription(user_problem(), Radau(intervals=10))
    blob = pickle.dumps(tr)
    assert len(blob) < 20_000  # the problem's fields, the method, the options: no NLP
    back = pickle.loads(blob)
    first, again = tr.solve(), back.solve()
    assert again.success and again.cost == pytest.approx(first.cost, rel=1e-12)
    with pytest.raises(AttributeError, match="no_such"):
        back.no_such  # noqa: B018
