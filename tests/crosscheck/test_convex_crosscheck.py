"""Convex landing in the crosscheck: SOCP duals as costates, structure, agreement."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from crosscheck.certificate import Verdict
from crosscheck.convex import socp_costate, thrust_switches
from crosscheck.costate import recover_costate
from guidance.convex import solve_lcvx
from guidance.direct import HermiteSimpson, IpoptOptions, solve_direct
from lander import catalogue
from lander.runner import crosscheck_problem
from ocp.models.point_mass import IX3


@pytest.fixture(scope="module")
def mars():
    problem = catalogue.get("mars-min-fuel")
    lcvx = solve_lcvx(problem)
    ocp = problem.to_ocp(lcvx.final_time)
    direct = solve_direct(ocp, HermiteSimpson(100), guess=lcvx.trajectory,
                          options=IpoptOptions(tol=1e-10))  # fmt: skip
    return problem, lcvx, ocp, direct


def test_socp_costate_matches_the_nlp_costate(mars):
    problem, lcvx, ocp, direct = mars
    socp = socp_costate(problem, lcvx)
    rec = recover_costate(ocp, direct, bang_bang=True).trajectory
    ref = np.vstack([np.interp(socp.t, rec.t, row) for row in rec.costate])
    # position and velocity costates from the duals, the mass costate rebuilt: all within
    # the first-order accuracy of the N = 50 SOCP (h / tf = 2 %)
    active = [IX3.r1, IX3.r3, IX3.v1, IX3.v3, IX3.m]  # r2, v2 and their costates are 0
    err = np.abs(socp.costate - ref)[active].max(axis=1) / np.abs(ref)[active].max(axis=1)
    assert np.all(err[:4] < 0.05), err
    assert err[4] < 0.02, err
    # transversality of the free final mass: p_m(tf) = dphi/dm = -1 (phi = -m(tf))
    assert socp.costate[IX3.m, -1] == pytest.approx(-1.0)


def test_raw_z_dual_is_not_the_mass_costate_on_the_max_thrust_arc(mars):
    """Why p_m is rebuilt: the linearised upper thrust bound carries the wrong z-slope."""
    problem, lcvx, ocp, direct = mars
    socp = socp_costate(problem, lcvx)
    raw = socp.meta["p_m_from_duals"]
    rec = recover_costate(ocp, direct, bang_bang=True).trajectory
    p_m = np.interp(socp.t, rec.t, rec.costate[IX3.m])
    times, _ = thrust_switches(problem, socp)
    first_arc = socp.t < times[0]
    last_arc = socp.t > times[1]
    assert np.max(np.abs(raw[first_arc] - p_m[first_arc])) > 1.0  # far off (factor ~5)
    mid = ~first_arc & ~last_arc  # min-thrust arc: the second-order bound is close
    assert np.max(np.abs(raw[mid] - p_m[mid]) / np.abs(p_m[mid])) < 0.01


def test_thrust_is_max_min_max_from_both_costates(mars):
    problem, lcvx, ocp, direct = mars
    # Source: A&P 2007, Sec. III: the optimal thrust magnitude is max-min-max.
    assert thrust_switches(problem, socp_costate(problem, lcvx))[1] == "max-min-max"
    rec = recover_costate(ocp, direct, bang_bang=True).trajectory
    assert thrust_switches(problem, rec)[1] == "max-min-max"
    # the LCVX thrust follows the structure the costates predict: near rho2 on the first and
    # last arcs, near rho1 between (A&P's bounds are conservative: slightly inside)
    socp = socp_costate(problem, lcvx)
    (t1, t2), _ = thrust_switches(problem, socp)
    mag = np.linalg.norm(lcvx.trajectory.u, axis=0)
    t, veh = lcvx.trajectory.t, problem.vehicle
    assert np.all(mag[(t < t1 - 2) | (t > t2 + 2)] > 0.97 * veh.thrust_max)
    assert np.all(mag[(t > t1 + 2) & (t < t2 - 2)] < 1.03 * veh.thrust_min)


@functools.cache
def _report(name):
    return crosscheck_problem(name)


@pytest.mark.parametrize("name", ["mars-min-fuel", "mars-min-error"])
def test_mars_crosscheck_passes_every_check(name):
    # At the default meshes (NLP on 200 intervals, LCVX certified on 800 against 400) every
    # check of both landings passes with a tolerance under the ceiling: the costates are
    # compared outside one mesh interval around the glide slope's touch point (where the two
    # nodal costates sit on different sides of the jump), and the jump itself is carried by
    # every later node.
    rep = _report(name)
    assert rep.verdict is Verdict.PASS, [c.as_dict() for c in rep.checks if not c.passed]
    direct = {"hermite-simpson", "radau"}
    costate = [c for c in rep.checks if c.name == "costate_error" and c.method in direct]
    assert len(costate) == 2 and all("jump windows" in c.detail for c in costate)


def test_mars_min_fuel_legs_agree():
    rep = _report("mars-min-fuel")
    # shooting on the exact problem against LCVX: passes once P4's own model error (its Taylor
    # thrust bounds, crosscheck.convex.p4_bound_restriction) is part of LCVX's measured error
    shot = {c.name: c for c in rep.checks if c.method == "shooting (no glide slope)"}
    assert (
        shot["cost_gap"].verdict is Verdict.PASS and shot["costate_error"].verdict is Verdict.PASS
    )
    fuels = {k: m.cost for k, m in rep.methods.items()}
    # LCVX (N = 50) and the NLP (N = 200) agree to the SOCP's first-order accuracy
    np.testing.assert_allclose(fuels["hermite-simpson"], fuels["lcvx"], rtol=1e-3)
    np.testing.assert_allclose(fuels["radau"], fuels["lcvx"], rtol=1e-3)
    # the indirect solution, started from the SOCP duals alone, on the glide-slope-free problem
    np.testing.assert_allclose(fuels["shooting (no glide slope)"],
                               fuels["lcvx (no glide slope)"], rtol=1e-3)  # fmt: skip
