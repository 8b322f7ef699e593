"""Certificates, recovered costates and whole crosscheck reports pickle (issue 22), so a user's
own problem (not a catalogue name) can be crosschecked in a worker process."""

from __future__ import annotations

import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import pytest

from crosscheck import certify, crosscheck_ocp, recover_costate
from guidance.direct import HermiteSimpson, solve_direct
from tests.pickling import assert_same, round_trip, user_problem


@pytest.fixture(scope="module")
def direct():
    problem = user_problem(speed_limit=0.6)
    result = solve_direct(problem, HermiteSimpson(intervals=20))
    assert result.success, result.message
    return problem, result


def test_a_recovered_costate_round_trips_exactly(direct):
    problem, result = direct
    recovered = recover_costate(problem, result)
    assert recovered.impulses is not None and recovered.impulses[0].size  # the speed limit
    back = round_trip(recovered)
    assert_same(recovered, back)  # its DirectResult too


def test_a_certificate_round_trips_exactly(direct):
    problem, result = direct
    certificate = certify(problem, result)
    back = round_trip(certificate)
    assert_same(certificate, back)
    assert [c.verdict for c in back.checks] == [c.verdict for c in certificate.checks]


def test_a_user_problem_is_crosschecked_in_a_spawned_worker():
    """The problem goes to a fresh interpreter (spawn: nothing inherited), is crosschecked
    there, and the whole report comes back with the checks of the same call made here."""
    problem = user_problem()
    here = crosscheck_ocp(problem, "nonlinear", intervals=20)
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=context) as pool:
        there = pool.submit(crosscheck_ocp, problem, "nonlinear", intervals=20).result()
    assert there.problem == "user-cart" and len(there.checks) == len(here.checks) > 20
    assert there.checks == here.checks  # names, values, tolerances: every bit
    assert there.verdict is here.verdict
    assert {k: m.cost for k, m in there.methods.items()} == {
        k: m.cost for k, m in here.methods.items()
    }
    assert_same(round_trip(there).checks, there.checks)  # and it pickles again from here
    assert len(pickle.dumps(there)) < 1_000_000
