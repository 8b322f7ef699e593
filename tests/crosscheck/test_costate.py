"""Dual-to-costate maps: recovered costates match 2 S(t) x(t) at each transcription's order."""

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
    Trapezoidal,
    solve_direct,
)
from indirect import solve_riccati
from ocp.seed import regulation_problem

METHODS = [Trapezoidal, HermiteSimpson, Radau, DirectMultipleShooting]
MESHES = (25, 50, 100)


@pytest.fixture(scope="module")
def lq():
    """regulate-descent (LTV) and its analytic costate p = 2 S(t) x(t) (continuous loop)."""
    problem = regulation_problem(trim="descent")
    exact = solve_riccati(problem, hold=False, t_grid=np.linspace(0, 20, 2001))

    def costate(t):
        return np.column_stack([exact.sweep.costate(tt, exact.trajectory(tt)) for tt in t])

    return problem, costate


@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.__name__)
def test_recovered_costate_converges_at_the_declared_order(lq, method):
    problem, costate = lq
    errors = []
    for n in MESHES:
        res = solve_direct(problem, method(n), options=IpoptOptions(tol=1e-13))
        rec = recover_costate(problem, res)
        exact = costate(rec.trajectory.t)
        errors.append(np.abs(rec.trajectory.costate - exact).max() / np.abs(exact).max())
    slopes = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    declared = method(10).costate_order
    # Source: the declared order (module docstring of crosscheck.costate); within 0.5, as
    # the transcriptions' own order tests.
    assert slopes[-1] >= declared - 0.5, (errors, slopes)
    assert rec.accuracy.costate_order == declared
    cert = certify(problem, rec)  # tolerances from a second solve on half the intervals
    if method is Trapezoidal:
        # its node controls are first order: at 100 intervals (h rho ~ 1 on this plant) their
        # stationarity residual is 12 %, so the measured tolerance is above the ceiling and
        # the honest verdict is inconclusive; it must never be a failure
        assert cert.verdict is not Verdict.FAIL, [c.as_dict() for c in cert.checks]
    else:
        assert cert.passed, [c.as_dict() for c in cert.checks if not c.passed]


def test_raw_hermite_simpson_multipliers_are_only_second_order(lq):
    """Why the map is needed: -mu at the midpoints converges at order 2, not 4."""
    problem, costate = lq
    errors = []
    for n in MESHES:
        res = solve_direct(problem, HermiteSimpson(n), options=IpoptOptions(tol=1e-13))
        blk = res.multipliers["defects"]
        exact = costate(blk.t)
        errors.append(np.abs(-blk.values - exact).max() / np.abs(exact).max())
    slope = np.log2(errors[-2] / errors[-1])
    assert 1.5 < slope < 2.6, errors


def test_sign_error_is_caught_by_the_certificate(lq):
    """The mistake users make: taking +lam instead of -lam."""
    problem, _ = lq
    res = solve_direct(problem, HermiteSimpson(50))
    rec = recover_costate(problem, res)
    tr = rec.trajectory
    flipped = replace(tr, costate=-tr.costate)
    halved = replace(tr, costate=0.5 * tr.costate)  # P = 2 S confusion
    for bad in (flipped, halved):
        cert = certify(problem, replace(rec, trajectory=bad))
        assert cert.verdict.value == "fail"
        assert cert.check("stationarity").verdict.value == "fail"
