"""Arc structures read off direct solutions, and the indirect solves they seed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from crosscheck import (
    arc_structure,
    certify_multiarc,
    compare_jumps,
    recover_costate,
    solve_indirect_from_direct,
)
from guidance.direct import HermiteSimpson, Radau, solve_direct
from indirect import Arc, ArcStructure, TouchPoint
from ocp import (
    ProblemDefinitionError,
    Status,
    bryson_denham_cost,
    bryson_denham_jump,
    bryson_denham_problem,
    goddard_problem,
)

N = 100
METHODS = {"hs": HermiteSimpson(intervals=N), "radau": Radau(intervals=N)}
# the Bryson-Denham optimum is cubic: RK4 is exact, so J is limited by Newton and rounding
EXACT = 1e-8
# direct impulses: IPOPT leaves a barrier-sized multiplier spread along the boundary arc
# (~1e-3 per node, outside the junction windows) -> 0.12% (HS) and 0.19% (Radau) measured
BOUNDARY_JUMP_RTOL = 5e-3
TOUCH_JUMP_RTOL = 1e-4  # measured 7e-6 (HS), 1e-5 (Radau)


@pytest.fixture(scope="module", params=[(l, m) for l in (1 / 9, 0.2) for m in METHODS],
                ids=lambda p: f"l={p[0]:.3g}-{p[1]}")  # fmt: skip
def bryson_denham(request):
    limit, method = request.param
    prob = bryson_denham_problem(limit)
    direct = solve_direct(prob, METHODS[method])
    assert direct.success
    return limit, prob, direct


def test_structure_of_bryson_denham(bryson_denham):
    limit, prob, direct = bryson_denham
    s = arc_structure(prob, direct)
    h = 1.0 / N
    if limit < 1 / 6:
        assert [a.controls for a in s.arcs] == [("interior",), ("boundary",), ("interior",)]
        assert s.arcs[1].constraint == 0 and not s.touch_points
        # Source: Bryson & Ho 1975, Sec. 3.11: boundary arc on [3 l, 1 - 3 l]. Read off the
        # impulses around each junction, within a fraction of a step (measured at IPOPT's
        # default tolerance: 0.004 h for HS, 0.016 h for Radau; the first/last active node
        # alone was 1-2 h off)
        np.testing.assert_allclose(s.junction_times, [3 * limit, 1 - 3 * limit], atol=0.05 * h)
    else:
        assert len(s.arcs) == 1 and len(s.touch_points) == 1
        np.testing.assert_allclose(s.touch_points[0].t, 0.5, atol=h)
    assert "x <= l" in str(s)


def test_indirect_from_direct_bryson_denham(bryson_denham):
    limit, prob, direct = bryson_denham
    _, res = solve_indirect_from_direct(prob, direct)
    assert res.status is Status.SOLVED, res.message
    # Source: Bryson & Ho 1975, Sec. 3.11: J = 4/(9l) = 4 (l = 1/9), 2.24 (l = 0.2)
    np.testing.assert_allclose(res.cost, {1 / 9: 4.0, 0.2: 2.24}[limit], rtol=EXACT)
    np.testing.assert_allclose(res.cost, bryson_denham_cost(limit), rtol=EXACT)
    comparisons = compare_jumps(prob, res, recover_costate(prob, direct))
    assert len(comparisons) == (2 if limit < 1 / 6 else 1)
    rtol = BOUNDARY_JUMP_RTOL if limit < 1 / 6 else TOUCH_JUMP_RTOL
    for c in comparisons:
        np.testing.assert_allclose(c.eta, bryson_denham_jump(limit), rtol=EXACT)
        np.testing.assert_allclose(c.direct, c.eta, rtol=rtol)


def test_jump_comparison_fails_on_corrupted_impulses(bryson_denham):
    """Halving the direct impulses must show up as a 50% gap."""
    limit, prob, direct = bryson_denham
    _, res = solve_indirect_from_direct(prob, direct)
    rc = recover_costate(prob, direct)
    t_j, J_j = rc.impulses
    bad = replace(rc, impulses=(t_j, 0.5 * J_j))
    for c in compare_jumps(prob, res, bad):
        assert c.relative_gap > 0.4


def test_structure_is_editable_data():
    """A user can replace the detected laws: the edited structure is validated."""
    s = ArcStructure(arcs=(Arc(0.0, 0.5, ("upper",)), Arc(0.5, 1.0, ("lower",))))
    moved = s.with_junction_times([0.4])
    assert moved.junction_times == (0.4,) and moved.laws(0) == ("upper", "lower")
    with pytest.raises(ProblemDefinitionError, match="contiguous"):
        replace(s, arcs=(Arc(0.0, 0.5, ("upper",)), Arc(0.6, 1.0, ("lower",))))
    with pytest.raises(ProblemDefinitionError, match="constraint"):
        Arc(0.0, 1.0, ("boundary",))


@pytest.mark.parametrize("method", list(METHODS))
def test_structure_of_goddard(method):
    """Bang (full thrust) - singular - bang (off); the direct thrust chatters on the singular
    arc, the switching function decides."""
    prob = goddard_problem()
    direct = solve_direct(prob, METHODS[method])
    s = arc_structure(prob, direct)
    assert s.laws(0) == ("upper", "singular", "lower")
    t1, t2 = s.junction_times
    assert 0.0 < t1 < t2 < s.tf


def test_multiarc_certificate_passes_and_catches_dropped_jumps(bryson_denham):
    """The certificate's costate equation, with the jumps as impulses, holds to the Newton
    tolerance (1e-10: the exact laws leave only it and rounding); the same extremal with its
    jump multipliers zeroed fails it."""
    limit, prob, direct = bryson_denham
    _, res = solve_indirect_from_direct(prob, direct)
    cert = certify_multiarc(prob, res)
    assert cert.passed, [c for c in cert.checks if not c.passed]
    assert cert.check("costate_equation").value < 1e-10
    zeroed = replace(res, junctions=tuple(replace(j, eta=0.0) for j in res.junctions))
    bad = certify_multiarc(prob, zeroed)
    assert not bad.check("costate_equation").passed


def test_goddard_multiarc_certificate():
    """The singular extremal passes every PMP check: H minimal (S = 0 on the singular arc,
    so the singular thrust is a minimiser), H constant = 0, transversality."""
    prob = goddard_problem()
    direct = solve_direct(prob, METHODS["hs"])
    _, res = solve_indirect_from_direct(prob, direct)
    cert = certify_multiarc(prob, res)
    assert cert.passed, [c for c in cert.checks if not c.passed]
    assert {c.name for c in cert.checks} >= {"control_minimality", "free_time_hamiltonian"}


def test_runner_routes_multiarc_problems_and_certifies_them():
    """The runner's multi-arc path (kind "multi-arc") on Goddard: the indirect run is the
    multi-arc solver, its certificate passes, and its cost is the direct ones' to their
    accuracy (the direct thrust chatters on the singular arc: 3e-6 measured at N = 100)."""
    from crosscheck.pipeline import _solve_single

    runs, checks, _, _ = _solve_single(goddard_problem(), "multi-arc",
                                       ("hermite-simpson",), N, lambda s: None)  # fmt: skip
    run = runs["multi-arc"]
    assert run.success and run.certificate.passed, run.certificate.checks
    np.testing.assert_allclose(run.cost, runs["hermite-simpson"].cost, rtol=1e-5)


def test_runner_compares_jumps_on_a_state_constrained_problem():
    """Bryson-Denham through the runner: the jump multipliers are compared with the direct
    impulses (a check that passes: 6e-5 measured) and the multi-arc certificate passes."""
    from crosscheck.pipeline import _solve_single

    runs, checks, _, _ = _solve_single(bryson_denham_problem(1 / 9), "multi-arc",
                                       ("hermite-simpson",), N, lambda s: None)  # fmt: skip
    jumps = [c for c in checks if c.name == "jump_multipliers"]
    assert len(jumps) == 1 and jumps[0].passed and jumps[0].value < BOUNDARY_JUMP_RTOL
    assert runs["multi-arc"].certificate.passed


def test_arcs_figure_draws_one_bar_per_arc_and_channel():
    from lander.plots import arcs_figure

    s = ArcStructure(arcs=(Arc(0.0, 0.4, ("upper",)), Arc(0.4, 1.0, ("singular",))))
    t = ArcStructure(arcs=(Arc(0.0, 1.0, ("interior",)),), touch_points=(TouchPoint(0.5, 0),))
    fig = arcs_figure({"a": s, "b": t}, "test")
    ax = fig.axes[0]
    widths = sorted(
        round(p.get_width(), 12) for p in ax.patches if abs(p.get_height() - 0.6) < 1e-9
    )
    assert widths == [0.4, 0.6, 1.0]
    assert len(ax.lines) == 1  # the touch point


def test_ascent_multiarc_agrees_with_adaptive_shooting():
    """The seed report's minimum-time ascent: thrust bang-bang, torque singular with S = 0
    identically (PMP leaves it free: held at the direct solution's median). The multi-arc
    solution (RK4, no events) and event-located adaptive shooting agree to rounding."""
    from crosscheck.pipeline import direct_run, indirect_from_direct
    from lander import catalogue

    prob = catalogue.entry("ascent").build()
    direct = solve_direct(prob, METHODS["hs"])
    shoot, held = indirect_from_direct(prob, "bang-bang", direct_run(prob, direct, "hs"))
    structure, res = solve_indirect_from_direct(prob, direct)
    assert structure.laws(0) == ("upper", "lower") and structure.laws(1) == ("singular",)
    assert res.status is Status.SOLVED, res.message
    np.testing.assert_allclose(res.cost, shoot.cost, rtol=1e-10)
    ((t_switch, _),) = shoot.result.switch_times
    np.testing.assert_allclose(res.structure.junction_times, [t_switch], rtol=1e-9)
