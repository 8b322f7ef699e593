"""State constraints: a touch point (Bryson-Denham) and the costate jump at it, every method.

The recovered costate at a point that carries a path multiplier is the value *after* the jump
for every transcription (`TranscriptionMethod.costate_map`), the side `certify` reads; Radau's
map used to give the value before it (costate-equation residual 2.0 where Hermite-Simpson
passed).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from crosscheck.certificate import Verdict, certify
from crosscheck.costate import recover_costate
from guidance.direct import (
    DirectMultipleShooting,
    HermiteSimpson,
    IpoptOptions,
    Radau,
    solve_direct,
)
from tests.problems import BrysonDenham

# An even interval count puts t = 1/2 on a node (or a Radau segment end).
METHODS = [HermiteSimpson(40), Radau(20, degree=3), DirectMultipleShooting(40)]


@pytest.fixture(scope="module")
def bd():
    return BrysonDenham(l=0.2)


@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.name)
def test_touch_point_certificate_passes_and_the_jump_is_after_the_node(bd, method):
    problem = bd.problem()
    res = solve_direct(problem, method, options=IpoptOptions(tol=1e-10))
    assert res.success, res.message
    # Source: closed form (tests/problems.py), J* = 2.24 for l = 0.2
    np.testing.assert_allclose(res.cost, bd.cost, rtol=2e-3)
    rec = recover_costate(problem, res)
    cert = certify(problem, rec)
    assert cert.verdict is Verdict.PASS, [c.as_dict() for c in cert.checks if not c.passed]
    # the impulse sits at the touch point with the closed-form size nu = 12 b (dg/dx = e1)
    t_j, J_j = rec.impulses
    np.testing.assert_allclose(J_j[0].sum(), bd.nu, rtol=0.05)
    np.testing.assert_allclose(t_j[np.argmax(J_j[0])], 0.5, atol=0.05)
    # p1 = 6 b before the touch, -6 b from the touch point on (the value after the jump)
    tr = rec.trajectory
    k = int(np.argmin(np.abs(tr.t - 0.5)))
    np.testing.assert_allclose(tr.costate[0, k], -6 * bd.b, rtol=0.05)
    np.testing.assert_allclose(tr.costate[0, k - 1], 6 * bd.b, rtol=0.05)


@pytest.mark.parametrize("method", METHODS[:2], ids=lambda m: m.name)
def test_the_wrong_side_of_the_jump_fails(bd, method):
    """Reading the node as the value before the jump is what the Radau map did: it fails."""
    problem = bd.problem()
    res = solve_direct(problem, method, options=IpoptOptions(tol=1e-10))
    rec = recover_costate(problem, res)
    t_j, J_j = rec.impulses
    P = rec.trajectory.costate.copy()
    k = np.searchsorted(rec.trajectory.t, t_j - 1e-12)
    np.add.at(P.T, k, J_j.T)  # undo the jump at its own node
    bad = replace(rec, trajectory=replace(rec.trajectory, costate=P))
    assert certify(problem, bad).check("costate_equation").verdict is Verdict.FAIL


def test_a_trajectory_through_the_constraint_fails_feasibility(bd):
    problem = bd.problem()
    res = solve_direct(problem, HermiteSimpson(40), options=IpoptOptions(tol=1e-10))
    rec = recover_costate(problem, res)
    x = rec.trajectory.x.copy()
    x[0] = np.where(x[0] > bd.l - 0.02, x[0] + 0.01 * bd.l, x[0])  # 1 % above x1 <= l
    bad = replace(rec, trajectory=replace(rec.trajectory, x=x))
    assert certify(problem, bad).check("feasibility_nodes").verdict is Verdict.FAIL
