"""D'Souza's re-estimated time to go for the E-guidance law: closed forms and the loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from guidance.convex.closed_loop.terminal import (
    TerminalContext,
    fly_reestimated,
    optimal_tgo,
    tgo_weight,
)

G = np.array([-3.7114, 0.0, 0.0])  # Mars, e1 up (A&P 2007)
E1 = np.array([1.0, 0.0, 0.0])
K = 4.0 + 0.5 * 3.7114**2  # k = Gamma + |g|^2 / 2 for Gamma = 4 m^2/s^4


def _energy(r0, v0, q, T):
    """1/2 int_0^T |a|^2 of the minimum-energy arc to q at rest, by quadrature of the cubic
    solved as a linear system (r(0) = r0, r'(0) = v0, r(T) = q, r'(T) = 0), not the law."""
    A = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, T, T**2, T**3], [0, 1, 2 * T, 3 * T**2]])
    c = np.linalg.solve(A, np.vstack([r0, v0, q, np.zeros(3)]))
    return quad(lambda t: 0.5 * float(np.sum((2 * c[2] + 6 * c[3] * t - G) ** 2)), 0, T)[0]


def test_one_dimensional_closed_forms():
    # Source: D'Souza 1997's quartic T^4 - 2 v^2 T^2 / k - 12 v rho T / k - 18 rho^2 / k = 0
    # in one dimension: at the target moving (rho = 0) T = sqrt(2 / k) |v|; at rest away
    # from it (v = 0) T = (18 rho^2 / k)^(1/4).
    gamma = K - 0.5 * 3.7114**2
    np.testing.assert_allclose(
        optimal_tgo(0 * E1, -6.0 * E1, 0 * E1, G, gamma), np.sqrt(2 / K) * 6.0, rtol=1e-10
    )
    np.testing.assert_allclose(
        optimal_tgo(50.0 * E1, 0 * E1, 0 * E1, G, gamma), (18 * 50.0**2 / K) ** 0.25, rtol=1e-10
    )


@pytest.mark.parametrize(
    "r0, v0",
    [
        ([40.0, 0.0, 0.0], [-5.0, 0.0, 0.0]),  # 1-D descent towards the target
        ([30.0, 5.0, -4.0], [-4.0, 1.0, 0.5]),
        ([120.0, -60.0, 20.0], [-12.0, 6.0, -3.0]),
    ],
)
def test_the_quartic_root_minimises_time_weight_plus_energy(r0, v0):
    # The free-final-time optimum minimises Gamma T + E(T) over T; E(T) by quadrature of
    # the fixed-time optimum, the minimum over T by a bounded scalar search.
    r0, v0, q, gamma = np.array(r0), np.array(v0), np.zeros(3), 4.0
    best = minimize_scalar(
        lambda T: gamma * T + _energy(r0, v0, q, T),
        bounds=(0.2, 60.0),
        method="bounded",
        options={"xatol": 1e-9},
    )
    np.testing.assert_allclose(optimal_tgo(r0, v0, q, G, gamma), best.x, rtol=1e-6)
    # A corrupted quartic (12 -> 10 on the v . rho term) is not the optimum.
    k = gamma + 0.5 * G @ G
    rho = r0 - q
    bad = np.roots([1, 0, -2 * v0 @ v0 / k, -10 * v0 @ rho / k, -18 * rho @ rho / k])
    bad = max(z.real for z in bad if abs(z.imag) < 1e-9)
    assert abs(bad - best.x) > 1e-3 * best.x


@pytest.mark.parametrize("T", [2.0, 4.0, 9.0])
def test_the_weight_makes_the_given_time_to_go_optimal(T):
    r, v = np.array([25.0, 3.0, -2.0]), np.array([-6.0, -0.5, 0.8])
    gamma = tgo_weight(r, v, np.zeros(3), G, T)
    np.testing.assert_allclose(optimal_tgo(r, v, np.zeros(3), G, gamma), T, rtol=1e-9)


def test_k_must_be_positive():
    with pytest.raises(ValueError, match="must be > 0"):
        optimal_tgo(E1, -E1, 0 * E1, G, -0.5 * G @ G)


def test_the_re_estimated_law_lands_a_double_integrator_and_its_tgo_counts_down(monkeypatch):
    # Exact ZOH double integrator r'' = u + g (unit mass, thrust bounds that never bind):
    # the free-time optimal arc is time-consistent, so the estimate made at each update
    # is the remaining time of the first one, to the sampling's O(dt) error.
    dt, q = 0.05, np.zeros(3)
    estimates = []

    def piece(a, b, y, u):
        h, acc = b - a, u + G
        y = y.copy()
        y[:3] += y[3:6] * h + 0.5 * acc * h**2
        y[3:6] += acc * h
        return y, b, None

    ctx = TerminalContext(
        gravity=G,
        thrust_min=0.0,
        thrust_max=1e9,
        pointing_deg=None,
        period=dt,
        command=None,
        piece=piece,
        target=q,
        tgo="re-estimated",
    )
    y0 = np.array([60.0, 8.0, -5.0, -7.0, 1.0, 0.5, 1.0, 1.0])
    T0 = 10.0

    import guidance.convex.closed_loop.terminal as term

    def spy(*args):
        estimates.append(optimal_tgo(*args))
        return estimates[-1]

    monkeypatch.setattr(term, "optimal_tgo", spy)
    y, t, end = fly_reestimated(0.0, y0, np.zeros(6), T0, ctx)
    assert end is None
    np.testing.assert_allclose(estimates[0], T0, rtol=1e-9)
    elapsed = dt * np.arange(len(estimates))
    np.testing.assert_allclose(np.array(estimates) + elapsed, T0, atol=0.05)
    np.testing.assert_allclose(t, T0, atol=0.05)
    assert np.linalg.norm(y[:3] - q) < 0.05 and np.linalg.norm(y[3:6]) < 0.05
