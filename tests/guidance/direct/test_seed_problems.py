"""Every seed problem of the catalogue, solved with every transcription, against a reference.

References (none is the code under test):
* LQ problems (regulate-hover, regulate-descent, track): ``indirect.solve_riccati``'s
  V(0, x0), itself checked against a second sweep (`tests/lq_reference.py`, scipy solve_ivp
  on the Riccati ODE) -- both independent of the NLP.
* ascent: the one-switch bang-bang solution of PMP computed with exact matrix exponentials
  (`tests/ascent_reference.py`), checked itself against the seed report's t1 values.
* nonlinear-hover: ``indirect.solve_collocation`` (the PMP boundary-value problem), plus the
  report's PMP control effort and Hamiltonian.
* missions: `test_multiphase.py`.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from guidance.direct import (
    DirectMultipleShooting,
    HermiteSimpson,
    Radau,
    Trapezoidal,
    solve_direct,
)
from indirect import solve_collocation, solve_riccati
from lander import catalogue
from ocp import seed
from tests.ascent_reference import ascent_reference
from tests.lq_reference import riccati_reference

# Issue 4, "Must show": relative cost gap on smooth problems with hermite-simpson or radau at
# 100 intervals, and on the bang-bang ascent.
SMOOTH_GAP = 1e-6
BANG_BANG_GAP = 1e-4
# The other two transcriptions at 100 intervals, from their declared orders: RK4 multiple
# shooting is fourth order (like Hermite-Simpson, with a larger constant: measured ~4e-6 on
# regulate-hover); trapezoidal is second order (measured ~1e-2, its order is tested below).
MS_GAP = 1e-5
TRAPEZOIDAL_GAP = 2e-2


@functools.cache
def _problem(name):
    return catalogue.get(name)


@functools.cache
def _lq_cost(name):
    """V(0, x0) of the LQ problem: indirect.solve_riccati where available, else scipy's sweep."""
    problem = _problem(name)
    return float(solve_riccati(problem).predicted_cost)


@functools.cache
def _nonlinear_hover_cost():
    problem = _problem("nonlinear-hover")
    result = solve_collocation(problem)
    assert result.success, result.message  # the indirect reference; no direct fall-back
    return float(result.cost)


def _gap(cost, ref):
    return abs(cost - ref) / abs(ref)


METHODS = {
    "hermite-simpson": (HermiteSimpson(100), SMOOTH_GAP),
    "radau": (Radau(100), SMOOTH_GAP),
    "multiple-shooting": (DirectMultipleShooting(100), MS_GAP),
    "trapezoidal": (Trapezoidal(100), TRAPEZOIDAL_GAP),
}


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("name", ["regulate-hover", "regulate-descent", "track", "nonlinear-hover"])
def test_smooth_problems_agree_with_the_reference(name, method):
    transcription, tol = METHODS[method]
    ref = _nonlinear_hover_cost() if name == "nonlinear-hover" else _lq_cost(name)
    result = solve_direct(_problem(name), transcription)
    assert result.success, result.message
    np.testing.assert_allclose(_gap(result.cost, ref), 0.0, rtol=0, atol=tol)


@pytest.mark.parametrize("name", ["regulate-hover", "track"])
def test_the_two_lq_references_agree(name):
    # Two independent Riccati sweeps (indirect.solve_riccati and scipy's DOP853 on the ODE of
    # tests/lq_reference.py); 1e-8 is far below every gap asserted in this file.
    scipy_cost = riccati_reference(_problem(name), rtol=1e-9, atol=1e-9)[0]
    np.testing.assert_allclose(scipy_cost, _lq_cost(name), rtol=1e-8)


def test_trapezoidal_converges_at_second_order_on_regulate_hover():
    ref = _lq_cost("regulate-hover")
    errors = [
        abs(solve_direct(_problem("regulate-hover"), Trapezoidal(n)).cost - ref)
        for n in (100, 200, 400)
    ]
    slopes = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(slopes, 2.0, rtol=0, atol=0.5)


def test_nonlinear_hover_matches_the_reported_pmp_solution():
    problem = _problem("nonlinear-hover")
    result = solve_direct(problem, Radau(100))
    tr = result.trajectory
    R = problem.quadratic_weights.R
    # Control effort int u^T R u dt by Simpson-like accuracy on the dense Radau grid.
    effort = np.trapezoid(np.einsum("in,ij,jn->n", tr.u, R, tr.u), tr.t)
    # Source: seed-notes.md, "What reproduces", Part IV: control effort 39.4 (PMP).
    np.testing.assert_allclose(effort, 39.4, rtol=0, atol=0.05)
    # H = L + p^T f with p from the NLP multipliers; the report: H constant at ~34.7.
    ctr = result.costate_trajectory()
    t, p = ctr.t, ctr.costate
    x, u = tr(t), tr.control_at(t)
    fn = problem.functions
    H = [
        float(fn.L(tk, x[:, k], u[:, k], []))
        + p[:, k] @ fn.f(tk, x[:, k], u[:, k], []).full().ravel()
        for k, tk in enumerate(t)
    ]
    # Source: seed-notes.md, Part IV: "H constant at ~34.7".
    np.testing.assert_allclose(H, 34.7, rtol=0, atol=0.05)
    assert np.ptp(H) < 1e-3  # constant along the extremal (autonomous, fixed tf)


ASCENT_METHODS = {
    "hermite-simpson": HermiteSimpson(100),
    "radau": Radau(100),
    "multiple-shooting": DirectMultipleShooting(100),
    # second order: needs twice the intervals for the same gap (measured 1.0e-4 at 100, 2e-5 at 200)
    "trapezoidal": Trapezoidal(200),
}


@pytest.mark.parametrize("method", list(ASCENT_METHODS))
def test_bang_bang_ascent_agrees_with_the_pmp_switch_solution(method):
    problem = _problem("ascent")
    t1, _ = ascent_reference(problem)
    result = solve_direct(problem, ASCENT_METHODS[method])
    assert result.success, result.message
    np.testing.assert_allclose(_gap(result.cost, t1), 0.0, rtol=0, atol=BANG_BANG_GAP)
    np.testing.assert_allclose(result.final_time, result.cost, rtol=1e-12)  # J = t1
    assert result.trajectory.x[1].min() >= -1e-6  # p_z >= 0 held


@pytest.mark.parametrize(
    ("vz_sky", "t1_report", "switch_range"),
    # Source: seed report Sec. VI / seed-notes.md: t1 = 2.39 / 2.16 / 1.98 s, switch at 59-71 %.
    [(-2.0, 2.39, (0.55, 0.75)), (0.0, 2.16, (0.55, 0.75)), (2.0, 1.98, (0.55, 0.75))],
)
def test_ascent_reference_reproduces_the_report(vz_sky, t1_report, switch_range):
    t1, ts = ascent_reference(seed.ascent_problem(vz_sky))
    np.testing.assert_allclose(t1, t1_report, rtol=0, atol=0.005)
    assert switch_range[0] <= ts / t1 <= switch_range[1]
    result = solve_direct(seed.ascent_problem(vz_sky), Radau(100))
    np.testing.assert_allclose(_gap(result.cost, t1), 0.0, rtol=0, atol=BANG_BANG_GAP)
