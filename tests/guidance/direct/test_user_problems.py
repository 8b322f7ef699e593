"""User-defined (non-lander) problems: the same path as the lander, against closed forms."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from guidance.direct import (
    DirectMultipleShooting,
    HermiteSimpson,
    IpoptOptions,
    Radau,
    Trapezoidal,
    solve_direct,
)
from ocp import FreeTime, OptimalControlProblem, TargetState
from tests.problems import FreeTimeEnergyDoubleIntegrator, MinimumTimeDoubleIntegrator, ScalarLQ

TIGHT = IpoptOptions(tol=1e-12)


@pytest.mark.parametrize(
    ("method", "gap"),
    # Gaps at these meshes from the declared orders (measured: 7e-4 trap at 80, ~2e-7 HS and MS
    # at 32, ~2e-6 Radau-3 at 8 on this problem); 1e-6 is issue 4's smooth-problem gap.
    [
        (Trapezoidal(100), 1e-3),
        (HermiteSimpson(100), 1e-6),
        (Radau(100), 1e-6),
        (DirectMultipleShooting(100), 1e-6),
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_scalar_lq_agrees_with_the_closed_form(method, gap):
    lq = ScalarLQ()
    result = solve_direct(lq.problem(), method, options=TIGHT)
    assert result.success, result.message
    # Source: closed-form scalar Riccati solution, tests/problems.py
    np.testing.assert_allclose(result.cost, lq.cost(), rtol=gap, atol=0)
    # and the state trajectory is the closed-loop optimum
    tr = result.trajectory
    np.testing.assert_allclose(tr.x[0], lq.state(tr.t), rtol=0, atol=50 * gap)


@pytest.mark.parametrize(
    ("method", "atol"),
    # Costate from the defect multipliers (each method's costate_map) against the analytic
    # LQR costate p = 2 S x (|p| <= 2.8 here). Measured at 50 intervals: 1.8e-3 trapezoidal,
    # 3.9e-4 Hermite-Simpson, 9e-6 Radau, 3e-8 multiple shooting; bounds 3x those.
    [
        (Trapezoidal(50), 6e-3),
        (HermiteSimpson(50), 1.2e-3),
        (Radau(50), 3e-5),
        (DirectMultipleShooting(50), 1e-7),
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_costate_trajectory_matches_the_lqr_costate(method, atol):
    lq = ScalarLQ()
    result = solve_direct(lq.problem(), method, options=TIGHT)
    tr = result.costate_trajectory()
    t, p = tr.t, tr.costate
    # Source: p = dV/dx = 2 S(t) x(t), closed form in tests/problems.py
    np.testing.assert_allclose(p[0], lq.costate(t), rtol=0, atol=atol)
    # initial-condition multiplier: lam_initial = -dJ*/dx0 = -p(0) (sign convention check)
    np.testing.assert_allclose(
        -result.multipliers["initial"].values[0, 0], lq.costate([0.0])[0], rtol=2e-3
    )


def test_costate_trajectory_refines_with_the_mesh():
    lq = ScalarLQ()
    errs = []
    for n in (20, 40):
        tr = solve_direct(lq.problem(), HermiteSimpson(n), options=TIGHT).costate_trajectory()
        errs.append(np.max(np.abs(tr.costate[0] - lq.costate(tr.t))))
    assert errs[1] < errs[0] / 3  # at least first-order refinement (measured ~4x)


def test_corrupted_costate_is_detected():
    # A checker that cannot fail is worthless: a sign-flipped estimate must be far off.
    lq = ScalarLQ()
    tr = solve_direct(lq.problem(), Radau(50), options=TIGHT).costate_trajectory()
    assert np.max(np.abs(-tr.costate[0] - lq.costate(tr.t))) > 1.0


def test_new_initial_state_rescales_the_lq_cost_quadratically():
    lq = ScalarLQ()
    from guidance.direct import DirectTranscription

    tr = DirectTranscription(lq.problem(), Radau(50), options=TIGHT)
    for x0 in (-2.0, 0.5, 3.0):
        res = tr.solve(initial_state=[x0])
        # Source: J* = S(0) x0^2 (closed form)
        np.testing.assert_allclose(res.cost, lq.cost(x0), rtol=1e-8)


@pytest.mark.parametrize(
    # trapezoidal is second order: twice the intervals (measured 1.0e-4 at 100)
    "method",
    [Trapezoidal(200), HermiteSimpson(100), Radau(50), DirectMultipleShooting(100)],
    ids=lambda m: m.name,
)
def test_minimum_time_double_integrator(method):
    di = MinimumTimeDoubleIntegrator(d=1.0)
    result = solve_direct(di.problem(), method)
    assert result.success, result.message
    # Source: Kirk 2004 Sec. 5.4: T* = 2 sqrt(d / u_max) = 2 s. Bang-bang with one switch: a
    # direct transcription resolves the switch to about one interval; 1e-4 relative is what
    # issue 4 asks of bang-bang problems.
    np.testing.assert_allclose(result.cost, di.T, rtol=1e-4)
    np.testing.assert_allclose(result.final_time, di.T, rtol=1e-4)
    u = result.trajectory.u[0]
    t = result.trajectory.t
    # bang-bang: full thrust back and forth, switching at T/2
    assert np.all(u[t < 0.45 * di.T] < -0.99) and np.all(u[t > 0.55 * di.T] > 0.99)


@pytest.mark.parametrize(
    "method",
    [Trapezoidal(100), HermiteSimpson(100), Radau(50), DirectMultipleShooting(100)],
    ids=lambda m: m.name,
)
def test_costate_of_the_minimum_time_double_integrator(method):
    # Source: closed form (PMP, Kirk 2004 Sec. 5.4 with H = 1 + p1 v + p2 u): p1 = 1,
    # p2 = 1 - t on [0, T = 2] (H(0) = 1 - |p2(0)| = 0, switch where p2 = 0 at t = 1).
    di = MinimumTimeDoubleIntegrator()
    result = solve_direct(di.problem(), method)
    tr = result.costate_trajectory()
    assert tr.costate.shape == tr.x.shape
    # the end points from the multiplier relations: p(0) = -lam_initial, p(tf) = nu = lam_T
    np.testing.assert_allclose(tr.costate[:, 0], [1.0, 1.0], atol=2e-3)
    np.testing.assert_allclose(tr.costate[:, -1], [1.0, -1.0], atol=2e-3)
    # and everywhere, to the mesh resolution of the switch (one interval ~ 0.02 s)
    np.testing.assert_allclose(tr.costate[0], 1.0, atol=2e-3)
    np.testing.assert_allclose(tr.costate[1], 1.0 - tr.t, atol=3e-2)


def test_costate_trajectory_with_a_terminal_cost():
    # p(tf) = dphi/dx = 2 s_f x(T) (no manifold): the transversality branch by AD.
    lq = ScalarLQ()
    result = solve_direct(lq.problem(), HermiteSimpson(50), options=TIGHT)
    tr = result.costate_trajectory()
    np.testing.assert_allclose(tr.costate[0], lq.costate(tr.t), rtol=0, atol=2e-3)
    np.testing.assert_allclose(tr.costate[0, -1], 2 * lq.s_f * tr.x[0, -1], rtol=1e-10)


def test_issue3_scalar_lq_by_its_own_closed_form():
    # The scalar LQ of issue 3's indirect tests: dx/dt = u, J = 2 x(T)^2 + int x^2 + u^2,
    # T = 2, x0 = 1.5. Source: Bryson & Ho 1975 sec. 5.2: S(t) = coth(T - t + c),
    # coth(c) = 2, so S(0) = coth(T + artanh(1/2)); J* = S(0) x0^2, p(0) = 2 S(0) x0.
    lq = ScalarLQ(a=0.0, b=1.0, q=1.0, r=1.0, s_f=2.0, x0=1.5, T=2.0)
    S0 = 1.0 / np.tanh(2.0 + np.arctanh(0.5))
    np.testing.assert_allclose(lq.cost(), S0 * 1.5**2, rtol=1e-12)  # the two closed forms
    for method in (HermiteSimpson(100), Radau(50)):
        result = solve_direct(lq.problem(), method, options=TIGHT)
        np.testing.assert_allclose(result.cost, S0 * 1.5**2, rtol=1e-7)
        p0 = -result.multipliers["initial"].values[0, 0]
        np.testing.assert_allclose(p0, 2 * S0 * 1.5, rtol=1e-5)


@pytest.mark.parametrize(
    "method",
    [Trapezoidal(100), HermiteSimpson(100), Radau(50), DirectMultipleShooting(100)],
    ids=lambda m: m.name,
)
def test_issue3_free_final_time_double_integrator(method):
    # Source: closed form in tests/problems.py (Bryson & Ho): T = 6 s, J = 8, nu = (-2/3, 2).
    di = FreeTimeEnergyDoubleIntegrator()
    result = solve_direct(di.problem(), method, options=TIGHT)
    assert result.success, result.message
    # u is linear in t: trapezoidal's quadrature is exact-ish to O(h^2) (measured 1e-5 at 100),
    # the fourth- and fifth-order methods are exact for it to the NLP tolerance.
    rtol = 1e-4 if method.name == "trapezoidal" else 1e-8
    np.testing.assert_allclose(result.cost, di.cost, rtol=rtol)
    np.testing.assert_allclose(result.final_time, di.T, rtol=10 * rtol)
    # manifold multipliers: nu = lam_terminal (guidance.direct.result)
    np.testing.assert_allclose(result.multipliers["terminal"].values[:, 0], di.nu, rtol=10 * rtol)


def _double_integrator(**kwargs):
    x, u, t = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("t")
    base = dict(
        name="double-integrator",
        state=x,
        control=u,
        time=t,
        dynamics=ca.vertcat(x[1], u),
        initial_state=[1.0, 0.0],
        final_time=FreeTime(guess=1.5, bounds=(0.5, 5.0)),
        terminal=TargetState(indices=(0, 1), values=(0.0, 0.0)),
        control_lower=[-1.0],
        control_upper=[1.0],
    )
    base.update({k: (v(x, u, t) if callable(v) else v) for k, v in kwargs.items()})
    return OptimalControlProblem(**base)


def test_mayer_form_of_the_minimum_time_problem():
    # J = phi(tf) = tf (a Mayer cost depending on the final time) instead of int 1 dt.
    # Source: Kirk 2004 Sec. 5.4: T* = 2 s for d = 1, u_max = 1.
    problem = _double_integrator(terminal_cost=lambda x, u, t: t)
    result = solve_direct(problem, Radau(50))
    assert result.success, result.message
    np.testing.assert_allclose(result.cost, 2.0, rtol=1e-4)
    np.testing.assert_allclose(result.final_time, 2.0, rtol=1e-4)


def test_state_path_constraint_with_a_closed_form():
    # Minimum time with a speed limit |v| <= v_max = 0.5 (a state constraint, g = v^2 - v_max^2
    # <= 0): accelerate at full thrust to -v_max (v_max / u_max s, covering v_max^2 / (2 u_max)),
    # cruise, and brake symmetrically, so T* = d / v_max + v_max / u_max = 2.5 s whenever
    # v_max < sqrt(d u_max). Source: this bang-coast-bang derivation (state-constrained arcs:
    # A. E. Bryson, Y.-C. Ho, Applied Optimal Control, 1975, sec. 3.11).
    vmax = 0.5
    problem = _double_integrator(
        running_cost=1.0,
        path_constraints=lambda x, u, t: x[1] ** 2 - vmax**2,
        path_constraint_names=("speed",),
    )
    result = solve_direct(problem, Radau(60))
    assert result.success, result.message
    np.testing.assert_allclose(result.cost, 1.0 / vmax + vmax, rtol=1e-4)
    v = result.trajectory.x[1]
    assert v.min() >= -vmax - 1e-7
    mu = result.multipliers["path"].values[0]
    assert mu.max() > 0  # the speed limit is active on the cruise arc
