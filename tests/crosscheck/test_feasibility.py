"""Feasibility is measured, not assumed: known violations come out at their known size."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from crosscheck.violations import feasibility
from guidance.direct import HermiteSimpson, solve_direct
from ocp import FixedTime, FreeTime, OptimalControlProblem, TargetState, Trajectory
from ocp.classics import bryson_denham_problem
from ocp.errors import ProblemDefinitionError

LIMIT = 0.2  # l in x <= l
U_MAX = 5.0


def state_limited(limit: float = LIMIT) -> OptimalControlProblem:
    """``dx/dt = u``, ``x(0) = 0``, ``x(1) = 0``, ``x <= l``, ``|u| <= 5``, ``L = u^2``."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return OptimalControlProblem(
        name="state-limited",
        state=x,
        control=u,
        dynamics=u,
        running_cost=u**2,
        initial_state=[0.0],
        final_time=FixedTime(1.0),
        terminal=TargetState(indices=(0,), values=(0.0,)),
        control_lower=[-U_MAX],
        control_upper=[U_MAX],
        path_constraints=x - limit,
        path_constraint_names=("x_max",),
        state_names=("x",),
        control_names=("u",),
    )


def arch(peak: float, t: np.ndarray) -> Trajectory:
    """``x = peak sin(pi t)``, ``u = dx/dt``: starts and ends at 0, peaks at t = 1/2."""
    return Trajectory(t=t, x=peak * np.sin(np.pi * t), u=peak * np.pi * np.cos(np.pi * t))


@pytest.mark.parametrize("excess", [0.01, 0.25])
def test_state_path_violation_is_measured_at_its_size(excess):
    # Source: x = (1 + excess) l sin(pi t) peaks at t = 1/2 (a node), so max(x - l) = excess l.
    peak = (1 + excess) * LIMIT
    rep = feasibility(state_limited(), arch(peak, np.linspace(0, 1, 21)))
    e = rep.entry("path[x_max]")
    np.testing.assert_allclose(e.nodes, excess * LIMIT, rtol=1e-12)
    # the scale of x - l is max |x| = peak (module docstring), the violation relative to it
    np.testing.assert_allclose(e.scale, peak, rtol=1e-12)
    np.testing.assert_allclose(e.relative, excess / (1 + excess), rtol=1e-12)
    np.testing.assert_allclose(e.time, 0.5, atol=1e-12)
    # linear interpolation between nodes cannot exceed the node values
    assert e.between <= e.nodes
    assert rep.worst is e
    # the other constraints hold: initial state, terminal target (sin(pi) ~ 1e-17), box
    for other in rep.entries:
        if other is not e:
            assert other.absolute <= 1e-15, other


def test_violation_between_nodes_is_found_with_the_methods_interpolant():
    # Nodes at 0, 1/4, 3/4, 1 see peak sin(pi/4) = 0.707 peak < l; the exact curve reaches
    # peak > l at t = 1/2, the middle sample of the interval [1/4, 3/4].
    peak = 1.1 * LIMIT
    t = np.array([0.0, 0.25, 0.75, 1.0])
    traj = arch(peak, t)

    def exact(tq):
        return peak * np.sin(np.pi * tq)[None, :], peak * np.pi * np.cos(np.pi * tq)[None, :]

    e_lin = feasibility(state_limited(), traj).entry("path[x_max]")
    assert e_lin.absolute == 0.0
    e = feasibility(state_limited(), traj, interpolant=exact, samples=3).entry("path[x_max]")
    assert e.nodes == 0.0
    np.testing.assert_allclose(e.between, 0.1 * LIMIT, rtol=1e-12)
    np.testing.assert_allclose(e.time, 0.5, atol=1e-12)
    # samples=0: nodes only
    nodes_only = feasibility(state_limited(), traj, interpolant=exact, samples=0)
    assert nodes_only.entry("path[x_max]").absolute == 0.0


def test_wrong_initial_state_and_missed_target_are_measured():
    t = np.linspace(0, 1, 11)
    x = 0.1 + 0.05 * t  # starts 0.1 off x0 = 0 and ends 0.15 off the target 0
    traj = Trajectory(t=t, x=x, u=0.05 * np.ones_like(t))
    rep = feasibility(state_limited(), traj)
    # Source: |x(0) - 0| = 0.1, |x(1) - 0| = 0.15, both relative to max |x| = 0.15.
    np.testing.assert_allclose(rep.entry("initial_state[x]").nodes, 0.1, rtol=1e-12)
    np.testing.assert_allclose(rep.entry("initial_state[x]").relative, 0.1 / 0.15, rtol=1e-12)
    term = rep.entry("terminal[x(tf)]")
    np.testing.assert_allclose(term.nodes, 0.15, rtol=1e-12)
    np.testing.assert_allclose(term.relative, 1.0, rtol=1e-12)
    assert term.time == 1.0
    assert rep.entry("path[x_max]").absolute == 0.0


def test_control_bound_and_free_final_time_violations():
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="double-integrator",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=1.0,
        initial_state=[1.0, 0.0],
        final_time=FreeTime(guess=1.0, bounds=(0.5, 1.5)),
        terminal=TargetState(indices=(0, 1), values=(0.0, 0.0)),
        control_lower=[-1.0],
        control_upper=[1.0],
    )
    t = np.linspace(0, 2.0, 9)  # tf = 2 beyond the upper bound 1.5
    uu = np.where(t < 1.0, -1.2, 1.0)  # 0.2 below the lower bound on the first arc
    traj = Trajectory(t=t, x=np.vstack([np.ones_like(t), np.zeros_like(t)]), u=uu)
    rep = feasibility(prob, traj)
    low = rep.entry("control_lower[u0]")
    np.testing.assert_allclose(low.nodes, 0.2, rtol=1e-12)
    np.testing.assert_allclose(low.relative, 0.1, rtol=1e-12)  # span 2
    assert rep.entry("control_upper[u0]").absolute == 0.0
    tf = rep.entry("final_time")
    np.testing.assert_allclose(tf.absolute, 0.5, rtol=1e-12)
    np.testing.assert_allclose(tf.relative, 0.5 / 1.5, rtol=1e-12)
    # target (0, 0) missed by (1, 0): relative to max|x1| = 1 and (velocity identically 0) 1
    np.testing.assert_allclose(rep.entry("terminal[x0(tf)]").relative, 1.0, rtol=1e-12)
    assert rep.entry("terminal[x1(tf)]").absolute == 0.0


def bryson_denham(limit: float = 1.0 / 9.0) -> OptimalControlProblem:
    """`ocp.classics.bryson_denham_problem` with its constraint named ``y_max``.

    Source: A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, sec. 3.11, example 1:
    for ``l <= 1/6`` the constraint is active on [3 l, 1 - 3 l] and ``J* = 4 / (9 l)``.
    """
    return replace(bryson_denham_problem(limit), path_constraint_names=("y_max",))


def test_feasible_direct_solution_measures_at_solver_tolerance():
    limit = 1.0 / 9.0
    prob = bryson_denham(limit)
    res = solve_direct(prob, HermiteSimpson(intervals=30))
    assert res.success
    # the constraint is active (Source above: J* = 4 / (9 l) = 4 on a boundary arc)
    np.testing.assert_allclose(res.cost, 4.0 / (9.0 * limit), rtol=1e-2)
    assert np.max(res.trajectory.x[0]) > limit - 1e-6
    rep = feasibility(prob, res.trajectory)
    # IPOPT tol 1e-8: every violation at or below it, relative
    assert rep.max_relative <= 1e-7, rep.as_dict()
    assert {e.kind for e in rep.entries} == {"initial", "path", "terminal", "time"}


def test_bad_input():
    prob = state_limited()
    traj = arch(LIMIT, np.linspace(0, 1, 5))
    with pytest.raises(ProblemDefinitionError, match="samples"):
        feasibility(prob, traj, samples=-1)
    with pytest.raises(ProblemDefinitionError, match="trajectory"):
        feasibility(prob, Trajectory(t=traj.t, x=np.vstack([traj.x, traj.x]), u=traj.u))
    with pytest.raises(ProblemDefinitionError, match="interpolant"):
        feasibility(prob, traj, interpolant=lambda tq: (np.zeros((1, 2)), np.zeros((1, 2))))


def test_terminal_manifold_miss_is_measured():
    # h = px^2 + pz^2 - 25 (a 5 m sphere, the seed report's platform); ending at (3, 3) misses
    # it by |18 - 25| = 7, relative to sum |dh/dx| max|x| = 2*3*3 + 2*3*3 = 36 (module docstring).
    from ocp import TerminalManifold

    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    prob = OptimalControlProblem(
        name="sphere",
        state=x,
        control=u,
        dynamics=u,
        running_cost=ca.sumsqr(u),
        initial_state=[0.0, 0.0],
        final_time=FixedTime(1.0),
        terminal=TerminalManifold(expression=ca.sumsqr(x) - 25.0, names=("platform",)),
    )
    t = np.linspace(0.0, 1.0, 5)
    traj = Trajectory(t=t, x=np.vstack([3 * t, 3 * t]), u=np.full((2, 5), 3.0))
    e = feasibility(prob, traj).entry("terminal[platform]")
    np.testing.assert_allclose(e.nodes, 7.0, rtol=1e-12)
    np.testing.assert_allclose(e.scale, 36.0, rtol=1e-12)
    # on the sphere: no violation
    r = 5 / np.sqrt(2)
    on = Trajectory(t=t, x=np.vstack([r * t, r * t]), u=np.full((2, 5), r))
    assert feasibility(prob, on).entry("terminal[platform]").absolute <= 1e-13


def test_collocation_extremal_violating_a_state_constraint_by_25_percent():
    # Collocation does not impose path constraints: on Bryson-Denham with l = 0.2 it returns
    # the unconstrained extremal y = t - t^2 (u = -2; Source: integrating y'' = -2 with the
    # boundary conditions), whose peak 1/4 at t = 1/2 exceeds l by 25 %.
    from indirect import solve_collocation

    prob = bryson_denham(limit=0.2)
    res = solve_collocation(prob)
    assert res.status.name == "CONSTRAINT_VIOLATED"
    tr = res.trajectory
    np.testing.assert_allclose(tr.x[0], tr.t - tr.t**2, atol=1e-9)

    def exact(tq):  # the extremal itself between nodes
        return np.vstack([tq - tq**2, 1 - 2 * tq]), np.full((1, tq.size), -2.0)

    e = feasibility(prob, tr, interpolant=exact).entry("path[y_max]")
    np.testing.assert_allclose(e.absolute, 0.25 - 0.2, rtol=1e-6)
    np.testing.assert_allclose(e.time, 0.5, atol=1e-2)
    np.testing.assert_allclose(e.relative, 0.05 / 0.25, rtol=1e-6)  # scale max |y| = 1/4
