"""Properties: closed forms over random data, KKT complementarity, re-simulation of the control."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from guidance.direct import HermiteSimpson, IpoptOptions, Radau, solve_direct
from lander import catalogue
from ocp.models.planar import IX
from tests.problems import ScalarLQ


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    a=st.floats(-1.0, 1.0),
    q=st.floats(0.1, 5.0),
    r=st.floats(0.1, 5.0),
    s_f=st.floats(0.0, 5.0),
    x0=st.floats(-3.0, 3.0).filter(lambda v: abs(v) > 0.1),
)
def test_scalar_lq_matches_its_closed_form_for_any_data(a, q, r, s_f, x0):
    lq = ScalarLQ(a=a, q=q, r=r, s_f=s_f, x0=x0, T=1.5)
    result = solve_direct(lq.problem(), Radau(60), options=IpoptOptions(tol=1e-12))
    assert result.success, result.message
    # Source: closed-form scalar Riccati cost (tests/problems.py). The fastest closed loop in
    # this range has gamma = sqrt(a^2 + q / r) <= 7.2 /s; Radau-3 (order 5) on 60 segments of
    # 0.025 s then errs < 3e-8 relative (measured 1.2e-7 at 30 segments for gamma = 4.9).
    np.testing.assert_allclose(result.cost, lq.cost(), rtol=1e-7)


def test_path_constraint_multipliers_are_complementary():
    # Phase B of the flat mission touches the ground (p_z >= 0 active near touchdown):
    # mu >= 0 everywhere, mu > 0 only where g = -p_z = 0 (KKT complementarity).
    result = solve_direct(catalogue.get("mission-flat"), Radau(100))
    landing = result.phases[1]
    mu = landing.multipliers["path"].values[0]
    t_mu = landing.multipliers["path"].t
    pz = landing.trajectory(t_mu)[IX.pz]
    assert np.all(mu >= -1e-8)
    assert mu.max() > 1e-3  # the constraint is genuinely active somewhere
    np.testing.assert_allclose(mu * pz, 0.0, atol=1e-6)


def test_resimulated_control_reproduces_the_trajectory():
    # The optimal open-loop control, held to its piecewise-linear interpolant on the
    # Hermite-Simpson grid (h/2 = 0.02 s), re-simulated by solve_ivp on the problem's own f:
    # the final state agrees to the interpolation error O(h^2) (measured 4.6e-6; bound 10x).
    problem = catalogue.get("nonlinear-hover")
    result = solve_direct(problem, HermiteSimpson(100))
    tr = result.trajectory
    f = problem.functions.f

    def rhs(t, x):
        return f(t, x, tr.control_at(t), []).full().ravel()

    sim = solve_ivp(rhs, (0.0, tr.tf), tr.x[:, 0], rtol=1e-10, atol=1e-10, max_step=0.01)
    np.testing.assert_allclose(sim.y[:, -1], tr.x[:, -1], rtol=0, atol=5e-5)

    # a corrupted control (sign of the torque flipped) is detected by the same check
    def rhs_bad(t, x):
        u = tr.control_at(t) * np.array([1.0, -1.0])
        return f(t, x, u, []).full().ravel()

    bad = solve_ivp(rhs_bad, (0.0, tr.tf), tr.x[:, 0], rtol=1e-8, atol=1e-8, max_step=0.01)
    assert np.max(np.abs(bad.y[:, -1] - tr.x[:, -1])) > 1e-2


def test_dry_mass_path_constraint_binds_and_transcriptions_agree():
    # m >= m_dry as a path constraint g = m_dry - m <= 0 on the nonlinear lander. With the
    # model's 5 kg it never binds in 4 s (the burn uses ~3.7 kg of 20); a 16.4 kg dry mass
    # makes it active (at tf: the mass only decreases), so the optimum must change. No closed
    # form: two transcriptions of different families must agree (measured 4e-10), and KKT
    # complementarity must hold.
    from dataclasses import replace

    base = catalogue.get("nonlinear-hover")
    m_dry = 16.4  # [kg]
    wet = 20.0  # [kg] the model's m0 (x[m] is the deviation m - m0)
    problem = replace(
        base,
        path_constraints=(m_dry - wet) - base.state[IX.m],
        path_constraint_names=("dry mass",),
    )
    free = solve_direct(base, Radau(100))
    hs = solve_direct(problem, HermiteSimpson(100))
    radau = solve_direct(problem, Radau(100))
    assert hs.success and radau.success
    assert radau.cost > free.cost + 1.0  # the constraint genuinely binds
    assert np.all(radau.trajectory.x[IX.m] + wet >= m_dry - 1e-7)
    np.testing.assert_allclose(hs.cost, radau.cost, rtol=1e-8)
    mu = radau.multipliers["path"].values[0]
    slack = radau.trajectory.x[IX.m, 1:] + wet - m_dry  # Radau: path points = collocation points
    assert np.all(mu >= -1e-8) and mu.max() > 1.0
    # complementarity to IPOPT's feasibility (|slack| ~ 1e-8 where active) times mu's scale
    np.testing.assert_allclose(mu * slack, 0.0, atol=10 * 1e-8 * mu.max())
