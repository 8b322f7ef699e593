"""SCvx on the Mars landing (A&P 2007): why it differs from LCVX on the exact problem, and
that it reproduces LCVX on P4, the problem LCVX solves (issue 15, Show: within 1e-6).

Two statements of one landing: `PoweredDescentProblem.to_ocp` (mass state, thrust control,
the exact annulus rho1 <= ||T|| <= rho2) and `ocp.landing_p4.p4_ocp` (A&P's P4: log mass,
T/m and sigma held first order, the Taylor thrust bounds about z0(t)). LCVX solves P4; the
Taylor bounds restrict the exact annulus (`crosscheck.convex.p4_bound_restriction`), so the
exact problem's optimum uses slightly less fuel: the 3e-4 gap of the previous session was
that model difference, not a discretisation or convergence error.
"""

from __future__ import annotations

import numpy as np
import pytest

from crosscheck.convex import p4_bound_restriction
from guidance.convex import SCvxOptions, solve_lcvx, solve_scvx, straight_line_guess
from ocp import Status, Trajectory
from ocp.landing_p4 import p4_ocp
from ocp.seed.mars import mars_min_fuel

N = 30


def _as_p4(tr: Trajectory) -> Trajectory:
    """(r, v, m), T  ->  (r, v, ln m), (T/m, ||T||/m): the same trajectory in P4's variables."""
    x = tr.x.copy()
    x[6] = np.log(tr.x[6])
    w = np.vstack([tr.u / tr.x[6], np.linalg.norm(tr.u, axis=0) / tr.x[6]])
    return Trajectory(t=tr.t, x=x, u=w)


@pytest.fixture(scope="module")
def mars():
    descent = mars_min_fuel(N)
    lcvx = solve_lcvx(descent)
    assert lcvx.success, lcvx.message
    exact = descent.to_ocp(lcvx.final_time)
    line = straight_line_guess(exact, N)
    # the straight line with the hover thrust (a physical start)
    thrust = np.zeros_like(line.u)
    thrust[0] = descent.vehicle.wet_mass * np.linalg.norm(descent.vehicle.gravity)
    res_exact = solve_scvx(exact, options=SCvxOptions(intervals=N),
                           guess=Trajectory(t=line.t, x=line.x, u=thrust))  # fmt: skip
    assert res_exact.status is Status.SOLVED, res_exact.message
    p4 = p4_ocp(descent, lcvx.final_time)
    # continuation: the exact problem's solution (from the straight line) starts P4
    res_p4 = solve_scvx(p4, options=SCvxOptions(intervals=N), guess=_as_p4(res_exact.trajectory))
    return descent, lcvx, exact, res_exact, p4, res_p4


def test_scvx_on_p4_reproduces_the_lcvx_fuel(mars):
    """Same N = 30, same FOH on (u, sigma), same tf: the same discrete problem (RK4 is exact
    for these affine dynamics under a linear input), solved to 1e-8 (measured 1.2e-8)."""
    descent, lcvx, _, _, p4, res = mars
    assert res.status is Status.SOLVED, res.message
    fuel = descent.vehicle.wet_mass - np.exp(-res.cost)  # cost = -z(tf) = -ln m(tf)
    np.testing.assert_allclose(fuel, lcvx.fuel, rtol=1e-6)
    # every P4 constraint holds at the nodes (slack cone, Taylor bounds, mass, glide slope)
    tr = res.trajectory
    g = np.array(p4.functions.g.map(N + 1)(tr.t, tr.x, tr.u, []))
    assert g.max() < 1e-6


def test_the_exact_problem_differs_from_lcvx_by_p4s_model_error(mars):
    """The exact annulus is the larger control set: its optimum uses less fuel than P4's, by
    no more than the fraction P4's Taylor bounds cut from the thrust (measured: 3.0e-4 less
    fuel against a 6.4e-4 restriction)."""
    descent, lcvx, _, res_exact, _, _ = mars
    fuel = descent.vehicle.wet_mass + res_exact.cost  # cost = -m(tf)
    gap = (lcvx.fuel - fuel) / lcvx.fuel
    restriction = p4_bound_restriction(descent, lcvx.trajectory)
    assert 0 < gap <= restriction, (gap, restriction)
    assert gap > 1e-5  # a real difference of the problems, far above either solver's tolerance


def test_the_lcvx_solution_is_a_fixed_point_of_scvx_on_p4(mars):
    descent, lcvx, _, _, p4, _ = mars
    res = solve_scvx(p4, options=SCvxOptions(intervals=N), guess=_as_p4(lcvx.trajectory))
    assert res.status is Status.SOLVED and res.iterations <= 2, res.message
    fuel = descent.vehicle.wet_mass - np.exp(-res.cost)
    np.testing.assert_allclose(fuel, lcvx.fuel, rtol=1e-9)  # measured 1.3e-10


@pytest.mark.parametrize(
    "args, name",
    [(("not a landing", 60.0), "problem"), ((None, 0.0), "tf"), ((None, True), "tf")],
)
def test_p4_ocp_refuses_bad_input_by_name(args, name):
    from ocp import ProblemDefinitionError

    problem, tf = args
    with pytest.raises(ProblemDefinitionError, match=name):
        p4_ocp(mars_min_fuel(10) if problem is None else problem, tf)
