"""The final-time tolerance of a comparison (issue 15, the ascent at N = 100): a cost that is a
function of tf alone (minimum time) fixes tf to the cost's own error, not to its square root.

At an interior free-tf optimum dJ*/dtf = 0, so a cost known to e_J fixes tf to ~sqrt(e_J);
for minimum time (J = tf) the optimum is on the feasibility boundary of the fixed-tf problems
and a cost known to e_J is tf known to e_J. The old sqrt rule made every tf, costate and
switch-time tolerance of the minimum-time ascent exceed the inconclusive ceiling.
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from crosscheck.certificate import Verdict
from crosscheck.comparison import (
    SolutionErrors,
    _free_time,
    compare,
    cost_slope_in_tf,
    solution_errors,
)
from crosscheck.costate import recover_costate
from crosscheck.measure import MARGIN
from guidance.direct import HermiteSimpson, IpoptOptions, Radau, solve_direct
from indirect import pmp_system
from ocp import FixedTime, FreeTime, OptimalControlProblem, TargetState, seed


def _double_integrator(running_cost, terminal_cost=lambda t, x: 0.0, final_time=None):
    x, u, t = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("t")
    return OptimalControlProblem(
        name="di", state=x, control=u, time=t, dynamics=ca.vertcat(x[1], u),
        running_cost=running_cost(t, x, u), terminal_cost=terminal_cost(t, x),
        initial_state=[1.0, 0.0], final_time=final_time or FreeTime(guess=2.0, bounds=(0.5, 5)),
        terminal=TargetState(indices=(0, 1), values=(0.0, 0.0)),
        control_lower=[-1.0], control_upper=[1.0],
    )  # fmt: skip


def test_the_cost_slope_in_tf_by_ad():
    # Source: J = t1 (L = 1) of the seed's Part III-A ascent (`ocp.seed.ascent_problem`)
    assert cost_slope_in_tf(seed.ascent_problem(), 2.16) == 1.0
    # Source: closed form, J = int_0^tf 2 dt + tf^2 = 2 tf + tf^2, dJ/dtf = 2 + 2 tf
    weighted = _double_integrator(lambda t, x, u: 2.0, lambda t, x: t**2)
    np.testing.assert_allclose(cost_slope_in_tf(weighted, 1.5), 5.0, rtol=1e-15)
    # a cost of the trajectory (minimum energy, or time plus energy) is not a function of tf
    assert cost_slope_in_tf(seed.landing_problem("flat"), 2.0) is None
    assert cost_slope_in_tf(_double_integrator(lambda t, x, u: 1 + u**2), 2.0) is None
    assert cost_slope_in_tf(_double_integrator(lambda t, x, u: 1.0, lambda t, x: x[0]), 2) is None
    fixed = _double_integrator(lambda t, x, u: 1.0, final_time=FixedTime(2.0))
    assert cost_slope_in_tf(fixed, 2.0) is None


def test_the_tf_error_a_cost_error_implies_in_both_cases():
    e = SolutionErrors(cost=1e-6, final_time=1e-9, costate=1e-4, switch_times=2e-4, source="m")
    mintime = _free_time(seed.ascent_problem(), e, cost=2.16, tf=2.16)
    np.testing.assert_allclose(mintime.final_time, 1e-6, rtol=1e-12)  # J = tf: e_tf = e_J
    np.testing.assert_allclose(mintime.costate, 1e-4 + 1e-6, rtol=1e-12)
    np.testing.assert_allclose(mintime.switch_times, 2e-4 + 1e-6, rtol=1e-12)
    assert "J a function of tf alone" in mintime.source
    # J = 2 tf + tf^2 at tf = 1.5 (J = 5.25, dJ/dtf = 5): e_tf = e_J J / (tf dJ/dtf) = 0.7 e_J
    weighted = _double_integrator(lambda t, x, u: 2.0, lambda t, x: t**2)
    np.testing.assert_allclose(_free_time(weighted, e, 5.25, 1.5).final_time, 0.7e-6, rtol=1e-12)
    energy = _free_time(seed.landing_problem("flat"), e, cost=900.0, tf=2.0)
    np.testing.assert_allclose(energy.final_time, 1e-3, rtol=1e-12)  # interior: sqrt(e_J)
    assert "sqrt(cost error)" in energy.source
    # the measured tf error is kept when it is the larger
    wide = replace(e, final_time=1e-2)
    assert _free_time(seed.ascent_problem(), wide, 2.16, 2.16).final_time == 1e-2


@pytest.fixture(scope="module")
def ascent():
    problem = seed.ascent_problem()
    pmp = pmp_system(problem)
    opts = IpoptOptions(tol=1e-10)
    a = solve_direct(problem, HermiteSimpson(intervals=100), options=opts)
    b = solve_direct(problem, Radau(intervals=100), options=opts)
    assert a.success and b.success, (a.message, b.message)
    return problem, pmp, recover_costate(problem, a, pmp=pmp), recover_costate(problem, b, pmp=pmp)


def test_minimum_time_tf_gap_passes_and_a_corrupted_tf_fails(ascent):
    """HS vs Radau on the ascent at N = 100: the tf gap passes its (now conclusive) tolerance;
    the Radau tf moved by 5 x that tolerance -- an amount the sqrt rule's tolerance would still
    have passed -- fails against the same measured errors."""
    problem, pmp, a, b = ascent
    ea, eb = solution_errors(problem, a, pmp), solution_errors(problem, b, pmp)
    checks = {c.name: c for c in compare(problem, a, b, pmp=pmp, errors_a=ea, errors_b=eb)}
    tf_check = checks["final_time_gap"]
    assert tf_check.verdict is Verdict.PASS, tf_check.as_dict()
    assert "J a function of tf alone" in tf_check.tolerance_source
    delta = 5.0 * tf_check.tolerance
    old = MARGIN * (max(ea.final_time, np.sqrt(ea.cost)) + max(eb.final_time, np.sqrt(eb.cost)))
    assert delta < old  # the sqrt rule would have let this corruption pass
    moved = SimpleNamespace(cost=b.result.cost, final_time=b.result.final_time * (1 + delta))
    bad = {c.name: c for c in compare(problem, a, replace(b, result=moved), pmp=pmp,
                                      errors_a=ea, errors_b=eb)}  # fmt: skip
    assert bad["final_time_gap"].verdict is Verdict.FAIL, bad["final_time_gap"].as_dict()


@pytest.mark.slow
def test_scvx_ascent_at_100_intervals_tf_gap_is_conclusive(ascent):
    """The issue's case (`lander crosscheck ascent --method scvx --intervals 100`): SCvx
    against Hermite-Simpson on the same mesh, SCvx's errors measured on N/2 = 50. The tf gap
    passes a tolerance below the ceiling (it was sqrt(e_J) ~ 3e-2 before, INCONCLUSIVE), and
    SCvx's tf moved by 5 x that tolerance, still inside the old one, fails."""
    from crosscheck.registry import METHODS
    from crosscheck.scp import scp_costate
    from guidance.convex import solve_scvx
    from tests.ascent_reference import ascent_reference

    problem, pmp, hs, _ = ascent
    res = solve_scvx(problem, options=METHODS["scvx"].options())  # N = 100
    assert res.success, res.message
    t1, _ = ascent_reference(problem)  # Source: two-arc closed form on the problem's plant
    assert abs(res.final_time - t1) / t1 < 1e-4  # measured 6.5e-5
    rec = scp_costate(problem, res, pmp=pmp)
    ea, eb = solution_errors(problem, hs, pmp), solution_errors(problem, rec, pmp)
    tf_check = {c.name: c for c in compare(problem, hs, rec, pmp=pmp, errors_a=ea,
                                           errors_b=eb)}["final_time_gap"]  # fmt: skip
    assert tf_check.verdict is Verdict.PASS, tf_check.as_dict()
    delta = 5.0 * tf_check.tolerance
    old = MARGIN * (max(ea.final_time, np.sqrt(ea.cost)) + max(eb.final_time, np.sqrt(eb.cost)))
    assert delta < old
    moved = SimpleNamespace(cost=res.cost, final_time=res.final_time * (1 + delta))
    bad = {c.name: c for c in compare(problem, hs, replace(rec, result=moved), pmp=pmp,
                                      errors_a=ea, errors_b=eb)}  # fmt: skip
    assert bad["final_time_gap"].verdict is Verdict.FAIL, bad["final_time_gap"].as_dict()
