"""The seed report's hand-derived Part IV conditions against the AD-derived `PMPSystem`.

The report (Section VII, "Formulation") derives H, the seven adjoint equations and the
saturated stationary controls by hand. They are typed in below as the report prints them and
compared with what CasADi derives from the problem at random states and costates. The report
numbers the costates p1..p7 in its state order [p_x, p_z, v_x, v_z, theta, omega, m], which is
the library's `IX` order, so p_i is lam[i-1].

Reading the report's symbols: the Q-terms act on the hover-deviation state (its "m" in
``-2 Q77 m`` is the mass deviation m - m0), while T/m and T/m^2 use the total mass m0 + dm and
the total thrust T = m0 g + dT. With that reading all of its equations agree with AD,
including dp5 and dp7. The test with the total mass in ``-2 Q77 m`` shows that this reading
is forced (the other one is off by 2 Q77 m0 = 0.4) and that the comparison can fail.

Note the consistency check the report does not make: at hover its own dp5 gives
dp5 ~ -2 Q55 theta + g p3, i.e. -A^T lam with A[v_x, theta] = -g, the AD linearization; the
printed A_hover has +g there (seed-notes.md, "Sign in the printed linearization").
"""

from __future__ import annotations

import numpy as np
import pytest

from indirect import PMPSystem
from ocp import seed
from ocp.models.planar import IU, IX

PROB = seed.nonlinear_hover_problem()
PMP = PMPSystem(PROB)
LANDER = seed.seed_lander()
PRM = LANDER.params
Q = np.diag(PROB.quadratic_weights.Q)
R = np.diag(PROB.quadratic_weights.R)
# AD and the typed formulas evaluate the same floating-point expressions in different orders.
ROUNDOFF = 1e-10


def report_conditions(x, p, *, mass_in_q77="deviation"):
    """Source: seed report, Section VII, "Formulation" (H, adjoint equations, stationarity).

    x, p: state (hover-deviation coordinates) and costate, shape (7,). Returns (u*, dp/dt, H).
    """
    g, I, alpha, m0 = PRM.gravity, PRM.inertia, PRM.alpha, PRM.wet_mass
    px, pz, vx, vz, th, om, dm = x
    p1, p2, p3, p4, p5, p6, p7 = p
    m = m0 + dm
    # delta T* = sat[(1 / (2 R11)) (p3 sin(theta)/m - p4 cos(theta)/m + p7 alpha)],
    # tau* = sat[-p6 / (2 I R22)], saturated to the actuator box in deviation form.
    dT = (p3 * np.sin(th) / m - p4 * np.cos(th) / m + p7 * alpha) / (2 * R[0])
    tau = -p6 / (2 * I * R[1])
    u = np.clip([dT, tau], PROB.control_lower, PROB.control_upper)
    T = m0 * g + u[IU.dT]
    m_q = dm if mass_in_q77 == "deviation" else m
    dp = np.array(
        [
            -2 * Q[0] * px,  # dp1 = -2 Q11 p_x
            -2 * Q[1] * pz,  # dp2 = -2 Q22 p_z
            -2 * Q[2] * vx - p1,  # dp3 = -2 Q33 v_x - p1
            -2 * Q[3] * vz - p2,  # dp4 = -2 Q44 v_z - p2
            -2 * Q[4] * th + T / m * (p3 * np.cos(th) + p4 * np.sin(th)),  # dp5
            -2 * Q[5] * om - p5,  # dp6 = -2 Q66 omega - p5
            -2 * Q[6] * m_q + T / m**2 * (p4 * np.cos(th) - p3 * np.sin(th)),  # dp7
        ]
    )
    # H = x^T Q x + u^T R u + p1 v_x + p2 v_z - p3 (T/m) sin + p4 ((T/m) cos - g) + p5 omega
    #     + p6 tau / I - p7 alpha T
    H = (
        Q @ x**2
        + R @ u**2
        + p1 * vx
        + p2 * vz
        - p3 * T / m * np.sin(th)
        + p4 * (T / m * np.cos(th) - g)
        + p5 * om
        + p6 * u[IU.tau] / I
        - p7 * alpha * T
    )
    return u, dp, H


def samples(n=50, scale=1.0, seed_=0):
    rng = np.random.default_rng(seed_)
    x = rng.normal(size=(n, 7)) * np.array([2, 2, 1, 1, 0.4, 0.5, 0.5])
    p = rng.normal(size=(n, 7)) * scale * np.array([5, 5, 5, 5, 20, 20, 50])
    return zip(x, p)


def ad(x, p):
    z = np.concatenate([x, p])
    dz = np.array(PMP.canonical(0.0, z, [])).ravel()
    u = np.array(PMP.control(0.0, x, p, [])).ravel()
    H = float(PMP.hamiltonian(0.0, z, []))
    return u, dz[7:], H


@pytest.mark.parametrize("scale", [1.0, 30.0])  # 30: large costates drive u into saturation
def test_adjoint_stationarity_and_hamiltonian_match_the_report(scale):
    saturated = 0
    for x, p in samples(scale=scale):
        u_ad, dp_ad, H_ad = ad(x, p)
        u_rep, dp_rep, H_rep = report_conditions(x, p)
        np.testing.assert_allclose(u_ad, u_rep, rtol=ROUNDOFF, atol=ROUNDOFF)
        np.testing.assert_allclose(dp_ad, dp_rep, rtol=ROUNDOFF, atol=ROUNDOFF)
        np.testing.assert_allclose(H_ad, H_rep, rtol=ROUNDOFF, atol=ROUNDOFF)
        saturated += np.any(
            (u_ad <= PROB.control_lower + 1e-12) | (u_ad >= PROB.control_upper - 1e-12)
        )
    if scale > 1:  # the saturated branch of the report's sat[.] was really exercised
        assert saturated > 0


def test_reading_m_as_total_mass_in_the_q77_term_disagrees():
    """The comparison can fail: with the total mass in -2 Q77 m, dp7 is off by 2 Q77 m0."""
    x, p = next(iter(samples()))
    _, dp_ad, _ = ad(x, p)
    _, dp_wrong, _ = report_conditions(x, p, mass_in_q77="total")
    np.testing.assert_allclose(dp_ad[IX.m] - dp_wrong[IX.m], 2 * Q[6] * PRM.wet_mass, rtol=1e-9)
    assert not np.allclose(dp_ad, dp_wrong, rtol=ROUNDOFF, atol=ROUNDOFF)


def test_adjoint_at_hover_is_minus_a_transpose_of_the_derived_linearization():
    """At x = 0 the nonlinear adjoint linearises to -2 Q x - A^T lam with the AD A (-g at
    (v_x, theta)), not the printed one (+g): the report's own dp5 confirms the erratum."""
    A_derived, _, _ = seed.seed_plant("hover", "derived").at(0.0)
    A_printed, _, _ = seed.seed_plant("hover", "published").at(0.0)
    lam = np.zeros(7)
    lam[IX.vx] = 1.0  # only p3: dp5 = (T/m) p3 = g p3 at hover, with u*(0, lam) ~ 0 thrust
    # u* for this lam: dT* = 0 (theta = 0 kills the sin term), tau* = 0.
    _, dp_rep, _ = report_conditions(np.zeros(7), lam)
    np.testing.assert_allclose(dp_rep[IX.theta], (-A_derived.T @ lam)[IX.theta], rtol=1e-12)
    assert not np.isclose(dp_rep[IX.theta], (-A_printed.T @ lam)[IX.theta])
