"""PMPSystem: control classification, switching functions, smoothing, supplied minimiser and
the transversality residual, each against a value derived by hand."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from indirect import PMPSystem
from ocp.errors import ProblemDefinitionError
from ocp.models.planar import IU, IX
from ocp.problem import FreeTime, OptimalControlProblem, TerminalManifold
from ocp.seed import ascent_problem, landing_problem

# Source: seed report, Section I parameter table (m0 = 20 kg, I = 10 kg m^2, alpha = 0.005,
# T in [0, 300] N, tau in [-30, 30] N m) with g = 9.8 (seed-notes.md): the published hover
# plant has B[v_z, dT] = 1/m0, B[m, dT] = -alpha, B[omega, tau] = 1/I and the deviation box
# dT in [-m0 g, 300 - m0 g] = [-196, 104] N.
M0, INERTIA, ALPHA = 20.0, 10.0, 0.005
DT_LO, DT_HI = -196.0, 104.0


def _lam(**kw):
    lam = np.zeros(7)
    for k, v in kw.items():
        lam[IX[k]] = v
    return lam


def test_ascent_is_affine_in_both_controls():
    pmp = PMPSystem(ascent_problem(0.0))
    assert pmp.structure.kinds == ("affine", "affine")


def test_landing_is_quadratic_in_both_controls():
    pmp = PMPSystem(landing_problem("flat"))
    assert pmp.structure.kinds == ("quadratic", "quadratic")


def test_ascent_switching_function_matches_hand_derivation():
    pmp = PMPSystem(ascent_problem(0.0))
    lam = _lam(vz=0.3, m=2.0, omega=-0.7)
    S = np.array(pmp.switching(0.0, np.zeros(7), lam, [])).ravel()
    # S = B^T lam: S_dT = lam_vz / m0 - alpha lam_m, S_tau = lam_omega / I.
    np.testing.assert_allclose(S, [0.3 / M0 - ALPHA * 2.0, -0.7 / INERTIA], rtol=1e-14)


def test_exact_bang_bang_law_picks_the_bound_by_the_sign_of_S():
    pmp = PMPSystem(ascent_problem(0.0))
    u_neg = np.array(pmp.control(0.0, np.zeros(7), _lam(vz=-0.2), [])).ravel()
    u_pos = np.array(pmp.control(0.0, np.zeros(7), _lam(vz=0.2), [])).ravel()
    assert u_neg[IU.dT] == DT_HI  # S < 0 -> upper bound
    assert u_pos[IU.dT] == DT_LO  # S > 0 -> lower bound


def test_smoothed_law_is_tanh_of_S_over_eps():
    eps = 0.01
    pmp = PMPSystem(ascent_problem(0.0), smoothing=eps)
    lam = _lam(vz=0.2)  # S_dT = 0.2 / 20 = 0.01 = eps
    u = np.array(pmp.control(0.0, np.zeros(7), lam, [])).ravel()
    mid, half = 0.5 * (DT_LO + DT_HI), 0.5 * (DT_HI - DT_LO)
    np.testing.assert_allclose(u[IU.dT], mid - half * np.tanh(1.0), rtol=1e-14)


def test_singular_torque_is_detected_on_a_vertical_ascent_arc():
    pmp = PMPSystem(ascent_problem(0.0), singular_controls={int(IU.tau): 0.0})
    t = np.linspace(0.0, 2.0, 11)
    x = np.zeros((7, t.size))
    lam = np.zeros((7, t.size))
    lam[IX.pz] = -0.13
    lam[IX.vz] = -0.19 + 0.13 * t  # dlam_vz/dt = -lam_pz
    assert pmp.singular_channels(t, x, lam) == (int(IU.tau),)
    lam[IX.omega] = 1e-3  # a torque costate that does not vanish: no longer singular
    assert pmp.singular_channels(t, x, lam) == ()


def test_landing_control_is_the_projected_stationary_point():
    pmp = PMPSystem(landing_problem("flat"))
    # u* = -1/2 R^-1 B^T lam, R = diag(0.05, 1) (seed-notes.md), then clipped to the box.
    lam = _lam(vz=-1.0, omega=4.0)
    u = np.array(pmp.control(0.0, np.zeros(7), lam, [])).ravel()
    np.testing.assert_allclose(u, [-0.5 * (-1.0 / M0) / 0.05, -0.5 * 4.0 / INERTIA], rtol=1e-13)
    lam = _lam(vz=-1000.0)
    u = np.array(pmp.control(0.0, np.zeros(7), lam, [])).ravel()
    assert u[IU.dT] == DT_HI


def _disk_problem():
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 2)
    return OptimalControlProblem(
        name="disk",
        state=x,
        control=u,
        dynamics=u,
        running_cost=1.0,
        initial_state=[0.0, 0.0],
        final_time=FreeTime(guess=1.0, bounds=(0.1, 5.0)),
    )


def test_supplied_minimiser_replaces_the_classification():
    # |u| <= 1 (a disk, not a box): argmin lam^T u = -lam / |lam|.
    def disk(t, x, lam, p):
        return -lam / ca.norm_2(lam)

    pmp = PMPSystem(_disk_problem(), minimiser=disk)
    assert pmp.structure.kinds == ("supplied", "supplied")
    u = np.array(pmp.control(0.0, [0, 0], [3.0, 4.0], [])).ravel()
    np.testing.assert_allclose(u, [-0.6, -0.8], rtol=1e-14)


def test_supplied_minimiser_of_wrong_shape_is_rejected():
    with pytest.raises(ProblemDefinitionError) as err:
        PMPSystem(_disk_problem(), minimiser=lambda t, x, lam, p: lam[0])
    assert err.value.field == "minimiser"


def test_transversality_residual_on_a_hand_checkable_case():
    # x' = u, L = u^2, phi = x^2, h = x - 1, free tf.  u* = -lam/2, so H* = -lam^2/4, and the
    # residual is [x_f - 1; lam_f - 2 x_f - nu; -lam_f^2 / 4].
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="scalar",
        state=x,
        control=u,
        dynamics=u,
        running_cost=u**2,
        terminal_cost=x**2,
        terminal=TerminalManifold(expression=x - 1.0),
        initial_state=[0.0],
        final_time=FreeTime(guess=1.0, bounds=(0.1, 5.0)),
    )
    res = PMPSystem(prob).terminal_residual(1.0, [0.5], [3.0], [0.7])
    # Source: closed form above with x_f = 0.5, lam_f = 3, nu = 0.7.
    np.testing.assert_allclose(res, [-0.5, 3.0 - 1.0 - 0.7, -9.0 / 4.0], rtol=1e-14)


def test_negative_smoothing_is_rejected_before_anything_is_built():
    with pytest.raises(ProblemDefinitionError) as err:
        PMPSystem(ascent_problem(0.0), smoothing=-1.0)
    assert err.value.field == "smoothing"
