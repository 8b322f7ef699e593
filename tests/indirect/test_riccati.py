"""Riccati sweep: closed forms, the algebraic Riccati equation, and optimality of the law."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

from indirect import LQData, PMPSystem, riccati_sweep, solve_riccati
from ocp import FixedTime, LinearPlant, OptimalControlProblem, ProblemDefinitionError, lq_problem
from ocp.evaluation import evaluate_on_grid
from ocp.seed import nonlinear_hover_problem, regulation_problem, tracking_problem

# Tolerances: the backward sweep runs DOP853 at rtol 1e-10, so closed forms are met to ~1e-8.
SWEEP_RTOL = 1e-8


def _scalar_problem(a=0.7, b=1.3, q=2.0, r=0.5, sf=3.0, x0=1.5, tf=2.0):
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    return OptimalControlProblem(
        name="scalar-lq",
        state=x,
        control=u,
        dynamics=a * x + b * u,
        running_cost=q * x**2 + r * u**2,
        terminal_cost=sf * x**2,
        initial_state=[x0],
        final_time=FixedTime(tf),
    )


def _scalar_closed_form(tau, a, b, q, r, sf):
    """S(tf - tau) for dS/dtau = 2 a S + q - (b^2/r) S^2, S(0) = sf (logistic form).

    Source: closed form of the scalar Riccati equation. Its equilibria are
    S+- = (r/b^2)(a +- beta), beta = sqrt(a^2 + b^2 q / r); separating variables gives
    S = (S+ (sf - S-) - S- (sf - S+) e^{-2 beta tau}) / ((sf - S-) - (sf - S+) e^{-2 beta tau}).
    """
    beta = np.sqrt(a**2 + b**2 * q / r)
    sp, sm = r / b**2 * (a + beta), r / b**2 * (a - beta)
    e = np.exp(-2 * beta * tau)
    return (sp * (sf - sm) - sm * (sf - sp) * e) / ((sf - sm) - (sf - sp) * e)


def test_scalar_sweep_matches_closed_form():
    prm = dict(a=0.7, b=1.3, q=2.0, r=0.5, sf=3.0)
    sweep = riccati_sweep(_scalar_problem(**prm))
    for t in np.linspace(0, 2, 9):
        expected = _scalar_closed_form(2.0 - t, **prm)
        np.testing.assert_allclose(sweep.S(t)[0, 0], expected, rtol=SWEEP_RTOL)
    # V(0, x0) = S(0) x0^2 is the optimal cost (Source: same closed form)
    np.testing.assert_allclose(
        sweep.value(0.0, [1.5]), _scalar_closed_form(2.0, **prm) * 1.5**2, rtol=SWEEP_RTOL
    )


def test_long_horizon_sweep_converges_to_the_algebraic_riccati_solution():
    prob = regulation_problem(tf=200.0)
    data = LQData(prob)
    A, B, _ = (np.array(m) for m in data.dynamics(0.0))
    Q, R = (np.array(m) for m in data.running(0.0)[:2])
    S_are = solve_continuous_are(A, B, Q, R)  # A'S + SA - SBR^-1B'S + Q = 0
    S0 = riccati_sweep(prob).S(0.0)
    np.testing.assert_allclose(S0, S_are, rtol=1e-6, atol=1e-8 * np.abs(S_are).max())


def _exact_closed_loop_cost(problem, sweep):
    """Integrate the unconstrained closed loop and its cost with solve_ivp (rtol 1e-11)."""
    f, L, phi = problem.functions.f, problem.functions.L, problem.functions.phi

    def rhs(t, y):
        x = y[:-1]
        u = sweep.control(t, x)
        return np.concatenate([np.array(f(t, x, u, [])).ravel(), [float(L(t, x, u, []))]])

    sol = solve_ivp(
        rhs, (0, problem.final_time.tf), np.append(problem.initial_state, 0.0),
        method="DOP853", rtol=1e-11, atol=1e-11,
    )  # fmt: skip
    return sol.y[-1, -1] + float(phi(problem.final_time.tf, sol.y[:-1, -1], []))


@pytest.mark.parametrize("trim", ["hover", "descent"])
def test_value_function_equals_the_cost_of_the_law(trim):
    prob = regulation_problem(trim=trim)
    sweep = riccati_sweep(prob)
    np.testing.assert_allclose(
        sweep.value(0.0, prob.initial_state), _exact_closed_loop_cost(prob, sweep), rtol=1e-7
    )


def test_tracking_value_function_and_stationarity():
    ref = solve_riccati(regulation_problem()).trajectory
    prob = tracking_problem(ref)
    res = solve_riccati(prob)
    np.testing.assert_allclose(
        res.predicted_cost, _exact_closed_loop_cost(prob, res.sweep), rtol=1e-6
    )
    # dH/du = 0 at every node of the (unsaturated) closed loop, with H derived by AD
    assert not res.saturated
    pmp = PMPSystem(prob)
    tr = res.trajectory
    Hu = evaluate_on_grid(pmp.Hu, tr.t, tr.x, tr.u, tr.costate, np.zeros(0))[0]
    assert np.abs(Hu).max() < 1e-9 * np.abs(tr.u).max()


def test_costate_is_dV_dx():
    """p = 2 (S x + v) against the gradient of V computed by AD-free algebra at two points."""
    ref = solve_riccati(regulation_problem()).trajectory
    sweep = riccati_sweep(tracking_problem(ref))
    x = np.linspace(-1, 1, 7)
    S, v = sweep.S(3.0), sweep.v(3.0)
    np.testing.assert_allclose(sweep.costate(3.0, x), 2 * S @ x + 2 * v, rtol=1e-14)
    # V is quadratic: V(x + d) - V(x - d) = 2 p . d exactly
    d = 1e-3 * np.arange(1, 8)
    np.testing.assert_allclose(
        sweep.value(3.0, x + d) - sweep.value(3.0, x - d),
        2 * sweep.costate(3.0, x) @ d,
        rtol=1e-9,
    )


def test_sweep_respects_its_terminal_condition():
    res = solve_riccati(regulation_problem())
    assert res.stats.extra["terminal_residual"] < 1e-12


def test_affine_drift_is_kept():
    """A constant drift c shifts the optimum; the sweep's v, w equations carry it."""
    plant = LinearPlant.constant([[0.0]], [[1.0]], [0.5])
    prob = lq_problem(
        plant, name="drift", Q=[1.0], R=[1.0], initial_state=[0.0], tf=1.0, drift=True
    )
    sweep = riccati_sweep(prob)
    np.testing.assert_allclose(
        sweep.value(0.0, [0.0]), _exact_closed_loop_cost(prob, sweep), rtol=1e-8
    )
    assert sweep.value(0.0, [0.0]) > 1e-3  # nonzero only because of the drift


@pytest.mark.parametrize(
    ("problem", "field"),
    [
        (nonlinear_hover_problem(), "dynamics"),
    ],
)
def test_non_lq_problems_are_refused_before_any_solve(problem, field):
    with pytest.raises(ProblemDefinitionError, match=rf"^{field}: expected .*affine"):
        solve_riccati(problem)


def test_saturation_is_reported():
    prob = regulation_problem(initial_state=20 * np.array([5.0, 8.0, 2.0, -1.5, 0.08, 0.0, 0.3]))
    res = solve_riccati(prob)
    assert res.saturated and res.status.name == "SOLVED_INACCURATE"
    assert np.all(res.trajectory.u <= prob.control_upper[:, None] + 1e-12)
