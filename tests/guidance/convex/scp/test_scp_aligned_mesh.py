"""SCvx on the direct methods' mesh (breakpoints, densities, control jumps) and on the mesh
cut at its own switch (`crosscheck.solve_scp_on_arcs`): the minimum-fuel landings (M1, M2)
against HS and Radau on the same mesh and against the closed form."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from crosscheck import bang_switch_times, solve_scp_on_arcs
from guidance.convex import SCvxOptions, SuccessiveConvexification, solve_scvx
from guidance.direct import HermiteSimpson, IpoptOptions, Radau, mesh_nodes, solve_direct
from ocp import ProblemDefinitionError, Status, seed
from tests.ascent_reference import landing_fuel_reference
from tests.guidance.convex.scp.test_scvx import riccati_value, scalar_lq

# Source: seed-notes.md, Part III Phase B: Phase A's end state x_sky (v_z,sky = 0) with the
# +0.037 kg mass deviation of the omitted hover burn.
HANDOFF = np.array([0.0, 8.0, 0.0, 0.0, 0.0, 0.0, 0.037])
N = 50


# -- the mesh ---------------------------------------------------------------------------------
def test_the_mesh_is_mesh_nodes_with_each_jump_node_doubled():
    opt = SCvxOptions(intervals=10, breakpoints=[0.3], density=[2, 1])
    np.testing.assert_array_equal(opt.mesh, mesh_nodes(10, (0.3,), (2.0, 1.0)))
    assert opt.breakpoints == (0.3,) and opt.density == (2.0, 1.0)
    jumps = replace(opt, control_jumps=True).mesh
    assert jumps.size == 12 and np.count_nonzero(jumps == 0.3) == 2
    np.testing.assert_array_equal(np.unique(jumps), opt.mesh)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"breakpoints": (0.6, 0.4)}, "options.breakpoints"),
        ({"breakpoints": (1.2,)}, "options.breakpoints"),
        ({"breakpoints": ("a",)}, "options.breakpoints"),
        ({"breakpoints": (0.5,), "density": (1.0,)}, "options.density"),
        ({"control_jumps": True}, "options.control_jumps"),
        ({"breakpoints": (0.5,), "control_jumps": True, "hold": "zoh"}, "options.control_jumps"),
        ({"breakpoints": (0.5,), "control_jumps": "yes"}, "options.control_jumps"),
    ],
)
def test_bad_mesh_options_raise_naming_the_field(kwargs, field):
    with pytest.raises(ProblemDefinitionError, match=field):
        SCvxOptions(intervals=10, **kwargs)


def test_a_doubled_node_is_a_zero_length_interval_with_the_identity_flow():
    pr = seed.nonlinear_hover_problem()
    opt = SCvxOptions(intervals=8, breakpoints=(0.5,), control_jumps=True)
    scp = SuccessiveConvexification(pr, options=opt)
    assert scp.disc.N == 9 and scp.sub.N == 9
    k = int(np.flatnonzero(scp.disc.ds == 0)[0])
    rng = np.random.default_rng(3)
    X = 0.3 * rng.standard_normal((7, 10))
    U = np.vstack([20 * rng.standard_normal(10), 3 * rng.standard_normal(10)])
    lin = scp.disc.linearize(X, U, 4.0)
    np.testing.assert_array_equal(lin.F[:, k], X[:, k])
    np.testing.assert_array_equal(lin.A[k], np.eye(7))
    assert not lin.Bm[k].any() and not lin.Bp[k].any() and lin.l[k] == 0
    # the intervals beside it have their own lengths (1/8 each), not 1/9
    assert lin.A[k - 1].any() and not np.allclose(lin.A[k - 1], np.eye(7))


def test_a_graded_mesh_keeps_the_fourth_order_cost():
    """FOH on a mesh with a breakpoint and a denser first piece: each interval flown with its
    own length, so the cost still converges at O(h^4) to the Riccati value (a map that took
    1/N for every interval would not converge at all)."""
    V = riccati_value()  # Source: the scalar Riccati equation (tests/guidance/convex/scp/test_scvx)
    errors = []
    for n in (10, 20, 40):
        opt = SCvxOptions(intervals=n, breakpoints=(0.25,), density=(3.0, 1.0))
        res = solve_scvx(scalar_lq(), options=opt)
        assert res.status is Status.SOLVED, res.message
        np.testing.assert_allclose(res.trajectory.t, 2.0 * mesh_nodes(n, (0.25,), (3.0, 1.0)))
        errors.append(res.cost - V)
    errors = np.array(errors)
    assert np.all(errors > 0)
    np.testing.assert_allclose(np.log2(errors[:-1] / errors[1:]), 4.0, atol=0.15)


# -- minimum fuel on the switch-aligned mesh ---------------------------------------------------
def _aligned(manifold: str):
    pr = seed.landing_problem(manifold, initial_state=HANDOFF, cost="fuel")
    first = solve_scvx(pr, options=SCvxOptions(intervals=N, tf_scan=6, max_iterations=200))
    assert first.status is Status.SOLVED, first.message
    return pr, first, solve_scp_on_arcs(pr, first)


@pytest.fixture(scope="module")
def flat():
    return _aligned("flat")


@pytest.mark.parametrize(
    "manifold, altitude",
    [("flat", 0.0), pytest.param("platform", seed.PLATFORM_RADIUS, marks=pytest.mark.slow)],
)
def test_minimum_fuel_scvx_hs_and_radau_agree_on_the_aligned_mesh(manifold, altitude, request):
    pr, first, res = request.getfixturevalue("flat") if manifold == "flat" else _aligned(manifold)
    assert res.status is Status.SOLVED, res.message
    # Source: Meditch 1964, thrust off then full, on the problem's own plant
    # (tests/ascent_reference.py)
    fuel, tf, ts = landing_fuel_reference(pr, altitude)
    # the switch read off the previous pass (equal impulse) is the closed form's: measured
    # 9e-10 on M1, 5e-10 on M2; the switching function's zero is 0.29 h away on the uniform
    # solve (module crosscheck.scp_arcs)
    (bp,) = res.options.breakpoints
    assert abs(bp - ts / tf) < 1e-6
    assert res.options.control_jumps and res.trajectory.t.size == N + 2
    # the jump: the lower bound up to the node, the upper bound from it, no ramp
    lo, hi = pr.control_lower[0], pr.control_upper[0]
    k = int(np.flatnonzero(np.diff(res.trajectory.t) == 0)[0])
    u = res.trajectory.u[0]
    np.testing.assert_allclose(u[: k + 1], lo, atol=1e-6 * (hi - lo))
    np.testing.assert_allclose(u[k + 1 :], hi, atol=1e-6 * (hi - lo))
    # each smooth arc at its method's order: within (h / tf)^4 of the closed form (HS 4,
    # Radau 5, RK4 on constant-thrust arcs; measured 3e-11 SCvx, 4e-9 HS and Radau on M1),
    # where the uniform mesh's switch interval left 2.2e-4
    scale = (1 / N) ** 4
    assert abs(res.cost - fuel) < scale * fuel
    assert abs(first.cost - fuel) > 100 * scale * fuel
    for method in (HermiteSimpson(N, breakpoints=(bp,)), Radau(N, breakpoints=(bp,))):
        d = solve_direct(pr, method, guess=res.trajectory, options=IpoptOptions(tol=1e-10))
        assert d.success, d.message
        assert abs(d.cost - fuel) < scale * fuel
        # the bound: SCvx within 1e-6 relative of HS and Radau on the same mesh
        assert abs(res.cost - d.cost) < 1e-6 * d.cost, method.name


def test_the_switch_is_read_off_the_control_not_the_switching_function(flat):
    """On the uniform solve the FOH ramp's intermediate node is where the dual S vanishes;
    the equal-impulse switch is the closed form's to the uniform solve's own O(h^2) error
    (its tf is 2.2e-4 off; measured 2.6e-6 in s = t / tf, against 5.8e-3 for S's zero)."""
    from crosscheck import arc_structure, scp_costate

    pr, first, _ = flat
    _, tf, ts = landing_fuel_reference(pr, 0.0)
    structure = arc_structure(pr, first, recovered=scp_costate(pr, first))
    (t_s,) = structure.junction_times
    (t_i,) = bang_switch_times(pr, first, structure)
    h = first.final_time / N
    assert abs(t_s / first.final_time - ts / tf) > 0.1 * h / first.final_time
    assert abs(t_i / first.final_time - ts / tf) < (1 / N) ** 2 * 0.1


def test_certificate_on_the_aligned_mesh(flat):
    """Adjoint and transversality pass, nothing fails. H is constant on each arc but jumps at
    the switch node: there both limits are at bounds, so the discrete duals pin S(ts) = 0
    only through the box multipliers (S(ts -+ h/3) of one sign each), and the one condition
    on the costate's free direction is the released sigma's: the time-average of H is 0."""
    from crosscheck.certificate import Verdict, certify
    from crosscheck.scp import scp_costate
    from indirect.pmp import pmp_system
    from ocp.evaluation import evaluate_on_grid

    pr, _, res = flat
    cert = certify(pr, res)
    verdicts = {c.name: c.verdict for c in cert.checks}
    assert Verdict.FAIL not in verdicts.values(), [c.as_dict() for c in cert.checks]
    for name in ("costate_equation", "transversality"):
        assert verdicts[name] is Verdict.PASS, name
    tr = res.trajectory
    H = evaluate_on_grid(pmp_system(pr).H, tr.t, tr.x, tr.u, tr.costate, pr.parameter_values)
    H = H[0].ravel()
    k = int(np.flatnonzero(np.diff(tr.t) == 0)[0])
    before, after = H[: k + 1], H[k + 1 :]
    jump = abs(before[0] - after[0])
    assert np.ptp(before) < 1e-4 * jump and np.ptp(after) < 1e-4 * jump
    ts, tf = tr.t[k], tr.t[-1]
    mean = (np.mean(before) * ts + np.mean(after) * (tf - ts)) / tf
    assert abs(mean) < 1e-4 * jump
    rec = scp_costate(pr, res)
    bad = certify(pr, replace(rec, trajectory=replace(tr, costate=1.05 * tr.costate)))
    assert bad.verdict is Verdict.FAIL


def test_a_warm_start_on_the_same_mesh_keeps_both_limits_of_the_jump(flat):
    """Resampling a jump onto the doubled node: the first node takes the left limit (the
    lower bound), the second the right one; sampling both at the instant would put the
    upper bound on both and start the next solve with the switch one interval early."""
    pr, _, res = flat
    scp = SuccessiveConvexification(pr, options=res.options)
    X, U, sigma = scp._reference(res)
    lo, hi = pr.control_lower[0], pr.control_upper[0]
    np.testing.assert_allclose(U, res.trajectory.u, rtol=0, atol=1e-6 * (hi - lo))
    np.testing.assert_allclose(X, res.trajectory.x, rtol=0, atol=1e-9)
    assert sigma == res.final_time
