"""The planar lander: EOM, AD linearizations, and where the printed matrices differ."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.models import IU, IX, SEED_GRAVITY, PlanarLander, PlanarLanderParameters

PRM = PlanarLanderParameters(gravity=SEED_GRAVITY)
LANDER = PlanarLander(PRM)
g, m0, I, alpha = PRM.gravity, PRM.wet_mass, PRM.inertia, PRM.alpha


def test_equations_of_motion_at_a_sample_point():
    # Source: seed report, Section I, the EOM typed here independently of the model code.
    x = np.array([1.0, 2.0, 0.3, -0.4, 0.2, 0.1, -1.5])
    u = np.array([12.0, 3.0])
    T, m = m0 * g + u[IU.dT], m0 + x[IX.m]
    expected = [
        x[IX.vx], x[IX.vz], -T / m * np.sin(x[IX.theta]), T / m * np.cos(x[IX.theta]) - g,
        x[IX.omega], u[IU.tau] / I, -alpha * T,
    ]  # fmt: skip
    got = np.array(LANDER.f(0.0, x, u, ca.DM(0, 1))).ravel()
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)


def test_hover_linearization_by_ad_and_its_drift():
    A, B, c = LANDER.hover_plant().at(0.0)
    A_expected = np.zeros((7, 7))
    A_expected[IX.px, IX.vx] = A_expected[IX.pz, IX.vz] = A_expected[IX.theta, IX.omega] = 1
    A_expected[IX.vx, IX.theta] = -g  # d/dtheta of -(T/m) sin(theta) at hover
    A_expected[IX.vz, IX.m] = -g / m0  # d/dm of T/m at hover
    B_expected = np.zeros((7, 2))
    B_expected[IX.vz, IU.dT] = 1 / m0
    B_expected[IX.omega, IU.tau] = 1 / I
    B_expected[IX.m, IU.dT] = -alpha
    np.testing.assert_allclose(A, A_expected, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(B, B_expected, rtol=1e-14, atol=1e-15)
    # the hover burn: hover is not an equilibrium of a variable-mass vehicle
    np.testing.assert_allclose(c, np.eye(7)[IX.m] * (-alpha * m0 * g), rtol=1e-14)


def test_printed_hover_plant_differs_exactly_in_the_documented_places():
    # Source: seed-notes.md, "Sign in the printed linearization" and the omitted hover burn.
    A_ad, B_ad, c_ad = LANDER.hover_plant().at(0.0)
    A_pub, B_pub, c_pub = LANDER.published_hover_plant().at(0.0)
    diff = np.argwhere(~np.isclose(A_ad, A_pub, rtol=0, atol=1e-14))
    assert [tuple(d) for d in diff] == [(IX.vx, IX.theta)]
    assert A_pub[IX.vx, IX.theta] == pytest.approx(+g) and A_ad[IX.vx, IX.theta] == pytest.approx(
        -g
    )
    np.testing.assert_array_equal(B_ad, B_pub)
    assert np.all(c_pub == 0) and c_ad[IX.m] < 0


@pytest.mark.parametrize("t", [0.0, 7.5, 15.0])
def test_descent_plant_follows_the_mass_schedule_and_has_no_drift(t):
    m_star = m0 * np.exp(-alpha * g * t)  # Source: seed-notes.md, descent trim
    A, B, c = LANDER.descent_plant().at(t)
    assert B[IX.vz, IU.dT] == pytest.approx(1 / m_star, rel=1e-13)
    assert A[IX.vz, IX.m] == pytest.approx(-g / m_star, rel=1e-13)
    assert A[IX.vx, IX.theta] == pytest.approx(-g, rel=1e-13)
    np.testing.assert_allclose(c, 0.0, atol=1e-12)  # the trim solves the EOM
    A_pub, B_pub, _ = LANDER.published_descent_plant().at(t)
    np.testing.assert_allclose(B_pub, B, rtol=1e-13)
    assert A_pub[IX.vx, IX.theta] == pytest.approx(+g)


def test_control_bounds_in_deviation_form():
    np.testing.assert_allclose(PRM.control_lower, [-m0 * g, -30.0])
    np.testing.assert_allclose(PRM.control_upper, [300.0 - m0 * g, 30.0])
