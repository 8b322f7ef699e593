"""SCvx with a free final time by time dilation: the seed's minimum-time ascent and the
minimum-fuel landing variants (M1 flat, M2 platform), against closed forms and HS / Radau."""

from __future__ import annotations

import numpy as np
import pytest

from guidance.convex import SCvxOptions, solve_scvx
from guidance.direct import HermiteSimpson, IpoptOptions, Radau, solve_direct
from ocp import Status, seed
from ocp.models.planar import IX
from tests.ascent_reference import ascent_reference, landing_fuel_reference

# Source: seed-notes.md, Part III Phase B: Phase A's end state x_sky (v_z,sky = 0) with the
# +0.037 kg mass deviation of the omitted hover burn.
HANDOFF = np.array([0.0, 8.0, 0.0, 0.0, 0.0, 0.0, 0.037])
# The crosscheck's SCP settings (`crosscheck.pipeline`): the tf scan, then the search, then
# dilation where the search cannot end converged ("auto").
RUNNER = {"tf_scan": 6, "max_iterations": 200}


@pytest.fixture(scope="module")
def ascent():
    pr = seed.ascent_problem()
    return pr, solve_scvx(pr, options=SCvxOptions(intervals=50, **RUNNER))


def test_minimum_time_ascent_converges_to_the_closed_form(ascent):
    pr, res = ascent
    assert res.status is Status.SOLVED, res.message
    assert "time dilation" in res.message
    t1, _ = ascent_reference(pr)
    # a bang-bang switch inside one interval: the FOH ramp across it costs O(h^2) in tf
    # (measured 2.8e-4 at N = 50, 6.5e-5 at N = 100); one interval h / t1 = 2e-2 bounds it
    h = t1 / 50
    assert abs(res.final_time - t1) < (h / t1) ** 2 * t1
    np.testing.assert_allclose(res.cost, res.final_time, rtol=1e-12)  # J = tf
    # the end state is on the target (six states fixed, the mass free)
    np.testing.assert_allclose(res.trajectory.x[:6, -1], pr.terminal.values, atol=1e-6)


def test_minimum_time_ascent_costate_is_the_pmp_costate(ascent):
    """dp_z/dt = -H_pz = 0 on the hover plant (no p_z column in A): p_z is one constant, at
    t0 as well -- the dual of x_0 = x0 also holds the ground's multiplier at the start (the
    lander sits on p_z = 0), which belongs to the constraint, not to p(0+)."""
    _, res = ascent
    pz = res.trajectory.costate[IX.pz]
    assert abs(pz[0]) > 1e-3
    np.testing.assert_allclose(pz, pz[-1], rtol=1e-6)
    # the uncorrected initial dual is an order of magnitude off (measured -1.38 vs -0.134)
    assert not np.allclose(pz[0] - 1.25, pz[-1], rtol=1e-2)


@pytest.mark.slow
def test_minimum_time_ascent_dilation_alone_and_hermite_simpson_agree(ascent):
    pr, res = ascent
    alone = solve_scvx(
        pr, options=SCvxOptions(intervals=50, free_time="dilation", max_iterations=200)
    )
    assert alone.status is Status.SOLVED, alone.message
    # two routes to the same discrete optimum (the scan/search's start, or the straight line)
    np.testing.assert_allclose(alone.final_time, res.final_time, rtol=1e-9)
    hs = solve_direct(pr, HermiteSimpson(50), options=IpoptOptions(tol=1e-10))
    t1, _ = ascent_reference(pr)
    # different discretisations of the switch interval: within one interval's h^2
    assert abs(hs.final_time - res.final_time) < (t1 / 50) ** 2


@pytest.mark.slow
def test_minimum_time_search_alone_cannot_converge():
    """Why dilation: every fixed-tf problem below the optimal tf is infeasible and dJ*/dtf = 1
    above it, so the secant search never reaches a tf-stationary solve."""
    pr = seed.ascent_problem()
    res = solve_scvx(pr, options=SCvxOptions(intervals=20, free_time="search", max_iterations=100))
    assert res.status is not Status.SOLVED


@pytest.fixture(scope="module")
def fuel_flat():
    pr = seed.landing_problem("flat", initial_state=HANDOFF, cost="fuel")
    return pr, solve_scvx(pr, options=SCvxOptions(intervals=50, **RUNNER))


@pytest.mark.parametrize(
    "manifold, altitude",
    [
        ("flat", 0.0),
        # M2: the platform circle p_x^2 + p_z^2 = 5^2 is nearest straight below, at p_z = 5
        pytest.param("platform", seed.PLATFORM_RADIUS, marks=pytest.mark.slow),
    ],
)
def test_minimum_fuel_landing_from_a_straight_line(manifold, altitude, request):
    if manifold == "flat":
        pr, res = request.getfixturevalue("fuel_flat")
    else:
        pr = seed.landing_problem(manifold, initial_state=HANDOFF, cost="fuel")
        res = solve_scvx(pr, options=SCvxOptions(intervals=50, **RUNNER))
    assert res.status is Status.SOLVED, res.message
    fuel, tf, ts = landing_fuel_reference(pr, altitude)
    # thrust off, then full (bang-bang, one switch), no torque: the closed form's structure
    u = res.trajectory.u
    lo, hi = pr.control_lower[0], pr.control_upper[0]
    on = res.trajectory.t > ts + tf / 50
    off = res.trajectory.t < ts - tf / 50
    np.testing.assert_allclose(u[0, on], hi, atol=1e-6 * (hi - lo))
    np.testing.assert_allclose(u[0, off], lo, atol=1e-6 * (hi - lo))
    np.testing.assert_allclose(u[1], 0.0, atol=1e-6)
    # Source: Meditch 1964 structure on the problem's own plant (tests/ascent_reference.py);
    # the switch interval's FOH ramp: within (h / tf)^2 (measured 2.2e-4 on M1 at N = 50)
    assert abs(res.cost - fuel) < (1 / 50) ** 2 * fuel
    assert abs(res.final_time - tf) < (1 / 50) ** 2 * tf
    for method in (HermiteSimpson(50), Radau(50)):
        d = solve_direct(pr, method, guess=res.trajectory, options=IpoptOptions(tol=1e-10))
        assert d.success
        # measured: 1.9e-4 (HS) and 1.8e-4 (Radau) on M1: the switch inside an interval, which
        # each transcription resolves its own way; not the 1e-6 of a smooth control
        assert abs(res.cost - d.cost) < (1 / 50) ** 2 * fuel


def test_minimum_fuel_certificate_and_its_corruption(fuel_flat):
    """The certificate on a bang-bang thrust: the adjoint, the minimum of H over the control
    box (the thrust at its bounds where the switching function says, the torque singular),
    transversality and H(tf) = 0 pass; H's constancy is first order at the switch (the FOH
    ramp node holds an intermediate thrust), its measured tolerance above the 0.02 ceiling:
    INCONCLUSIVE, never PASS. A costate scaled by 1.05 FAILS."""
    from dataclasses import replace

    from crosscheck.certificate import Verdict, certify
    from crosscheck.scp import scp_costate

    pr, res = fuel_flat
    assert res.status is Status.SOLVED, res.message
    cert = certify(pr, res)
    verdicts = {c.name: c.verdict for c in cert.checks}
    assert Verdict.FAIL not in verdicts.values(), [c.as_dict() for c in cert.checks]
    for name in ("costate_equation", "control_minimality", "transversality"):
        assert verdicts[name] is Verdict.PASS, name
    rec = scp_costate(pr, res)
    tr = replace(rec.trajectory, costate=1.05 * rec.trajectory.costate)
    bad = certify(pr, replace(rec, trajectory=tr))
    assert bad.verdict is Verdict.FAIL
    # L is free of x, so dp/dt = -A^T p is homogeneous: a scaled costate still satisfies the
    # adjoint, but not the minimum of H (the switching function moves), H(tf) = 0 (L does not
    # scale) nor transversality
    failed = {c.name for c in bad.checks if c.verdict is Verdict.FAIL}
    assert {"control_minimality", "free_time_hamiltonian", "transversality"} <= failed


def test_bad_free_time_option_raises():
    from ocp import ProblemDefinitionError

    with pytest.raises(ProblemDefinitionError, match="free_time"):
        SCvxOptions(free_time="secant")
    with pytest.raises(ProblemDefinitionError, match="cost"):
        seed.landing_problem("flat", cost="time")
