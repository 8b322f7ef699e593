"""The Mars landings solved indirectly with the glide slope (issue 10, build item 5).

The arc structure is read off a Hermite-Simpson solution of ``to_ocp(tf)`` (glide slope
included) with its recovered costate: max-min-max thrust (the `SwitchedMinimiser` of the
annulus) and one touch point of the glide slope, an order-2 state constraint, with its jump
multiplier as an unknown. References are LCVX solves of the same data (A&P 2007's P4), the
finest at 800 intervals, and the direct solutions' path impulses.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from crosscheck.arcs import (
    arc_structure,
    certify_multiarc,
    compare_jumps,
    jump_check,
    solve_indirect_from_direct,
)
from crosscheck.certificate import Verdict
from crosscheck.convex import socp_costate, thrust_switches
from crosscheck.costate import recover_costate
from guidance.convex import solve_lcvx
from guidance.direct import HermiteSimpson, IpoptOptions, Radau, solve_direct
from indirect import ArcStructure, pmp_system, solve_multiarc
from indirect.landing import powered_descent_minimiser
from ocp.evaluation import evaluate_on_grid
from ocp.seed.mars import mars_min_error, mars_min_fuel
from ocp.status import Status

FINE = 800  # LCVX intervals of the reference (first order: its fuel moves 4e-6 from 400)


class Case:
    def __init__(self, make):
        self.problem = make()
        lc = solve_lcvx(self.problem)
        assert lc.success, lc.message
        self.tf = lc.final_time
        self.guess = lc.trajectory
        self.ocp = self.problem.to_ocp(self.tf)
        self.minimiser = powered_descent_minimiser(self.problem)
        self.pmp = pmp_system(self.ocp, minimiser=self.minimiser)
        self.lcvx_n = {}
        self.direct = solve_direct(self.ocp, HermiteSimpson(intervals=100),
                                   guess=lc.trajectory,
                                   options=IpoptOptions(tol=1e-10))  # fmt: skip
        assert self.direct.success, self.direct.message
        self.recovered = recover_costate(self.ocp, self.direct, bang_bang=True, pmp=self.pmp)
        self.structure, self.result = solve_indirect_from_direct(
            self.ocp, self.direct, minimiser=self.minimiser, recovered=self.recovered
        )

    def lcvx(self, n):
        if n not in self.lcvx_n:
            res = solve_lcvx(replace(self.problem, intervals=n, final_time=self.tf))
            assert res.success, res.message
            self.lcvx_n[n] = res
        return self.lcvx_n[n]

    @property
    def fuel(self):
        return self.problem.vehicle.wet_mass + self.result.cost


# mars-min-error repeats the same path on other data (~20 s): slow
@pytest.fixture(scope="module", params=[mars_min_fuel, pytest.param(mars_min_error,
                marks=pytest.mark.slow)], ids=["mars-min-fuel", "mars-min-error"])  # fmt: skip
def case(request):
    return Case(request.param)


def test_the_structure_read_off_the_direct_solution(case):
    s = case.structure
    assert [a.controls for a in s.arcs] == [("upper",) * 3, ("lower",) * 3, ("upper",) * 3]
    assert [case.ocp.path_constraint_names[tp.constraint] for tp in s.touch_points] == [
        "glide_slope"
    ]
    assert case.result.status is Status.SOLVED, case.result.detail
    assert [j.kind for j in case.result.junctions] == ["touch"]
    # the public reader gives the same laws from its own costate recovery
    again = arc_structure(case.ocp, case.direct, minimiser=case.minimiser)
    assert [a.controls for a in again.arcs] == [a.controls for a in s.arcs]
    assert len(again.touch_points) == 1


def test_fuel_agrees_with_lcvx(case):
    """Within 1e-4 of LCVX at N = 100 (the issue's target) and of the finer LCVX."""
    for n, rtol in ((100, 1e-4), (FINE, 3e-5)):
        # Source: the LCVX solve of the same data (A&P 2007, P4) at n intervals; at 800 the
        # first-order LCVX has settled (4e-6 between 400 and 800) and what is left is P4's
        # Taylor thrust bounds, a different problem by up to 2e-3 of the thrust on its bang
        # arcs (crosscheck.convex.p4_bound_restriction)
        np.testing.assert_allclose(case.fuel, case.lcvx(n).fuel, rtol=rtol, atol=0)


def test_switch_and_touch_times_at_the_lcvx_ones(case):
    lc = case.lcvx(FINE)
    tr = socp_costate(replace(case.problem, intervals=FINE), lc)
    step = float(np.max(np.diff(tr.t)))
    times, pattern = thrust_switches(case.problem, tr)
    assert pattern == "max-min-max"  # Source: A&P 2007, Sec. III (and Fig. 3)
    # Source: the LCVX switching function's zeros (800 intervals), known to about a step
    np.testing.assert_allclose(case.result.structure.junction_times, times, rtol=0, atol=step)
    # the discrete touch is the node where LCVX's glide slope is active (its impulse)
    g = evaluate_on_grid(case.ocp.functions.g, tr.t, tr.x, tr.u, case.ocp.parameter_values)[0]
    gs = g[case.ocp.path_constraint_names.index("glide_slope")]
    k = int(np.argmax(gs[1:-1])) + 1
    assert gs[k] > -1e-3  # active (m): the SOCP sits on the cone there
    np.testing.assert_allclose(case.result.junctions[0].t, tr.t[k], rtol=0, atol=step)


def test_jump_multiplier_matches_the_direct_impulse(case):
    (comp,) = compare_jumps(case.ocp, case.result, case.recovered)
    # Source: the Hermite-Simpson (N = 100) glide-slope impulses summed around the touch; the
    # direct impulse is spread over the interval holding it, first order in h (~1 %)
    np.testing.assert_allclose(comp.eta, comp.direct, rtol=0.02)
    assert comp.eta > 0
    check = jump_check(case.ocp, case.result, case.direct, pmp=case.pmp)
    assert check.passed, check


def test_certificate_passes(case):
    cert = certify_multiarc(case.ocp, case.result, pmp=case.pmp)
    assert cert.verdict is Verdict.PASS, [c.as_dict() for c in cert.checks if not c.passed]


def test_a_scaled_jump_multiplier_fails(case):
    """A jump multiplier 10 % off fails against the direct impulses; 50 % off, the costate no
    longer matches the jump it claims and the certificate's costate equation fails (its
    tolerance, 10 x the RK4 nodes' quadrature error relative to max |p|, lets ~15 % by)."""
    (jn,) = case.result.junctions
    bad = replace(case.result, junctions=(replace(jn, eta=1.1 * jn.eta),))
    assert not jump_check(case.ocp, bad, case.direct, pmp=case.pmp).passed
    worse = replace(case.result, junctions=(replace(jn, eta=1.5 * jn.eta),))
    cert = certify_multiarc(case.ocp, worse, pmp=case.pmp)
    assert not cert.check("costate_equation").passed
    assert certify_multiarc(case.ocp, case.result, pmp=case.pmp).check("costate_equation").passed


def test_without_the_touch_point_the_glide_slope_is_violated(case):
    """The same arcs without the touch point: the solution crosses the glide slope."""
    free = ArcStructure(arcs=case.structure.arcs, control_names=case.structure.control_names,
                        constraint_names=case.structure.constraint_names)  # fmt: skip
    res = solve_multiarc(case.ocp, free, case.recovered.trajectory, nu=case.recovered.nu,
                         minimiser=case.minimiser)  # fmt: skip
    assert not res.success
    assert res.status is Status.CONSTRAINT_VIOLATED, res.detail
    assert res.checks["path"] > 1.0  # m above the cone (glide-slope g is in metres)


def test_radau_clustered_points_read_a_touch_not_a_boundary_arc(case):
    """Radau's clustered points hold several nodes within the activity tolerance around the
    touch (g ~ -c (t - t_touch)^2): read as a run, its entry and exit fall on the one impulse
    peak. It is a touch point of the glide slope (not of thrust_max, active all along the max
    arc), and seeded from it the multi-arc solve reaches the same extremal."""
    d = solve_direct(case.ocp, Radau(intervals=200, degree=3), guess=case.guess,
                     options=IpoptOptions(tol=1e-10))  # fmt: skip
    assert d.success, d.message
    rec = recover_costate(case.ocp, d, bang_bang=True, pmp=case.pmp)
    s, res = solve_indirect_from_direct(case.ocp, d, minimiser=case.minimiser, recovered=rec)
    assert [a.controls for a in s.arcs] == [("upper",) * 3, ("lower",) * 3, ("upper",) * 3]
    assert [case.ocp.path_constraint_names[tp.constraint] for tp in s.touch_points] == [
        "glide_slope"
    ]
    assert res.status is Status.SOLVED, res.detail
    # Source: the Hermite-Simpson-seeded solve of the same BVP (an exact law on each arc)
    np.testing.assert_allclose(res.cost, case.result.cost, rtol=1e-10, atol=0)
    np.testing.assert_allclose(res.junctions[0].t, case.result.junctions[0].t, atol=1e-7)
