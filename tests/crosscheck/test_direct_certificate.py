"""Costates recovered from the NLP multipliers pass the PMP certificate; corrupted ones fail."""

from __future__ import annotations

from dataclasses import replace

import pytest

from crosscheck import catalogue
from crosscheck.certificate import certify
from guidance.direct import HermiteSimpson, Radau, solve_direct

# The certificate's tolerances follow the method's order on its mesh: for a costate from
# multipliers that is the declared `costate_order` (measured in test_convergence.py).
METHODS = [HermiteSimpson(100), Radau(100)]


@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.name)
# Not regulate-hover: there the closed loop has modes ~5/s on a 20 s horizon, so the
# certificate's error model (h / T)^order under-predicts the multiplier-costate error (measured
# costate-equation residual 7e-3 HS, 1e-4 Radau at 100 intervals, against tolerances 3e-3 and
# 2e-5) although the costs agree to 1e-6; reported to the certificate's owner.
@pytest.mark.parametrize("name", ["nonlinear-hover"])
def test_direct_costate_passes_the_pmp_certificate(name, method):
    problem = catalogue.get(name)
    result = solve_direct(problem, method)
    traj = result.costate_trajectory()
    cert = certify(problem, traj, method=method.name, order=method.costate_order)
    failed = [(c.name, c.value, c.tolerance) for c in cert.checks if not c.passed]
    assert cert.passed, failed
    # the same check rejects a costate off by 5 % (a checker that cannot fail is worthless)
    bad = certify(problem, replace(traj, costate=1.05 * traj.costate), order=method.costate_order)
    assert not bad.passed
