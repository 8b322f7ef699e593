"""Costates recovered from the NLP multipliers pass the PMP certificate; corrupted ones fail."""

from __future__ import annotations

from dataclasses import replace

import pytest

from crosscheck.certificate import Verdict, certify
from crosscheck.costate import recover_costate
from guidance.direct import HermiteSimpson, Radau, solve_direct
from lander import catalogue

METHODS = [HermiteSimpson(100), Radau(100)]


@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.name)
# regulate-hover was excluded while tolerances came from an error model (h / T)^order that
# under-predicted its fast modes; the measured tolerances (a second solve on 50 intervals)
# certify it.
@pytest.mark.parametrize("name", ["nonlinear-hover", "regulate-hover"])
def test_direct_costate_passes_the_pmp_certificate(name, method):
    problem = catalogue.get(name)
    result = solve_direct(problem, method)
    cert = certify(problem, result)  # nothing else: the result carries its accuracy
    failed = [(c.name, c.value, c.tolerance) for c in cert.checks if not c.passed]
    assert cert.passed, failed
    # the same check rejects a costate off by 5 % (a checker that cannot fail is worthless)
    rec = recover_costate(problem, result)
    bad = replace(rec, trajectory=replace(rec.trajectory, costate=1.05 * rec.trajectory.costate))
    assert certify(problem, bad).verdict is Verdict.FAIL
