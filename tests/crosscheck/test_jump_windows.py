"""Costates compared and certified around a jump: the windows of one mesh interval.

A touch point of a state constraint lies somewhere inside a mesh interval; the nodal costates
there are neither the value before the jump nor the one after, and two solutions on different
meshes sit on different sides of it. `jump_windows` leaves out the nodes within one interval of
an isolated jump; the integral form of the costate equation (and a comparison of the costates
after the window) still carries the jump's size, so a wrong jump fails.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from crosscheck.certificate import Verdict, certify
from crosscheck.comparison import costate_gap, solution_jumps
from crosscheck.costate import recover_costate
from crosscheck.residuals import JUMP_FLOOR, jump_windows
from guidance.direct import HermiteSimpson, IpoptOptions, solve_direct
from indirect import pmp_system
from ocp import Trajectory
from tests.problems import BrysonDenham


def test_windows_cover_touch_points_and_the_ends_of_a_boundary_arc():
    t = np.linspace(0.0, 1.0, 11)  # step 0.1
    J = np.zeros((2, 5))
    J[0] = [0.3, 0.2, 0.0, 0.0, 0.0]  # a touch shared by nodes 3 and 4
    touch = jump_windows(t, (t[[3, 4, 8, 9, 10]], J), 1.0, 0.1)
    assert touch == [(pytest.approx(0.2), pytest.approx(0.5))]
    # a run of five nodes is a boundary arc: its two junctions get windows, not its interior
    arc = jump_windows(t, (t[2:7], np.full((2, 5), 0.1)), 1.0, 0.1)
    assert arc == [
        (pytest.approx(0.1), pytest.approx(0.3)),
        (pytest.approx(0.5), pytest.approx(0.7)),
    ]
    # impulses under the floor (an interior-point method's inactive multipliers) get none
    assert jump_windows(t, (t[[3]], np.full((2, 1), 0.5 * JUMP_FLOOR)), 1.0, 0.1) == []


@pytest.fixture(scope="module")
def touch():
    """Bryson-Denham, l = 0.2, by Hermite-Simpson on 41 intervals (the touch at t = 1/2 inside
    one) and on 40 (t = 1/2 a node)."""
    bd = BrysonDenham(l=0.2)
    problem = bd.problem()
    out = []
    for n in (41, 40):
        res = solve_direct(problem, HermiteSimpson(n), options=IpoptOptions(tol=1e-10))
        assert res.success, res.message
        out.append(recover_costate(problem, res))
    return bd, problem, *out


def _closed_form(bd: BrysonDenham) -> Trajectory:
    # Source: Bryson & Ho 1975, sec. 3.11 (tests/problems.py): p1 = 6b before t = 1/2 and -6b
    # after it, p2 = -u; the repeated instant t = 1/2 carries the jump exactly
    t = np.concatenate([np.linspace(0, 0.5, 201), np.linspace(0.5, 1, 201)])
    p1 = np.where(np.arange(t.size) < 201, 6 * bd.b, -6 * bd.b)
    u = bd.control(t)
    return Trajectory(t=t, x=np.zeros((2, t.size)), u=u[None, :], costate=np.vstack([p1, -u]))


def test_costate_is_compared_outside_the_touch_window(touch):
    bd, problem, odd, even = touch
    pmp = pmp_system(problem)
    gaps = solution_jumps(problem, odd, pmp)
    assert len(gaps) == 1 and gaps[0][0] < 0.5 < gaps[0][1]
    assert gaps[0][1] - gaps[0][0] <= 2.5 / 41  # the touch's node and one interval each side
    gaps += solution_jumps(problem, even, pmp)
    # Source: closed form; the jump is 12 b = 9.6, twice max|p| = 4.8. The two meshes put
    # their nodes next to the touch on different sides of it, which reads as an 85 % error;
    # outside the windows they agree to Hermite-Simpson's accuracy, as each does with the
    # closed form (whose jump is exact)
    assert costate_gap(even.trajectory, odd.trajectory) > 0.5
    assert costate_gap(even.trajectory, odd.trajectory, gaps) < 1e-3
    assert costate_gap(_closed_form(bd), odd.trajectory, gaps) < 1e-3


def test_a_wrong_jump_fails_outside_the_window(touch):
    bd, problem, rec, even = touch
    pmp = pmp_system(problem)
    p = rec.trajectory.costate.copy()
    p[0, rec.trajectory.t > 0.5] -= 0.05 * 12 * bd.b  # the jump 5 % too large
    bad = replace(rec, trajectory=replace(rec.trajectory, costate=p))
    gaps = solution_jumps(problem, bad, pmp) + solution_jumps(problem, even, pmp)
    # 5 % of the jump is 0.48, i.e. 0.1 of max|p|, on every node after the window
    assert costate_gap(even.trajectory, bad.trajectory, gaps) > 0.08
    cert = certify(problem, bad)
    assert {c.name: c.verdict for c in cert.checks}["costate_equation"] is Verdict.FAIL
    assert certify(problem, rec).verdict is Verdict.PASS
