"""Controllability matrix and the finite-horizon Gramian: closed forms and the seed table."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from indirect import controllability, minimum_energy, reachability_gramian
from ocp import LinearPlant
from ocp.seed import seed_plant

DOUBLE_INTEGRATOR = LinearPlant.constant([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]])


def test_double_integrator_gramian_closed_form():
    # Source: closed form, W(T) = int_0^T [T-s, 1]^T [T-s, 1] ds = [[T^3/3, T^2/2], [T^2/2, T]].
    T = 1.7
    W = reachability_gramian(DOUBLE_INTEGRATOR, 0.0, T)
    np.testing.assert_allclose(W, [[T**3 / 3, T**2 / 2], [T**2 / 2, T]], rtol=1e-9)


def test_minimum_energy_is_attained_by_the_gramian_control():
    """u(t) = B^T Phi(T, t)^T W^-1 x_f reaches x_f with energy x_f^T W^-1 x_f."""
    T, x_f = 2.0, np.array([1.0, -0.5])
    A, B, _ = DOUBLE_INTEGRATOR.at()
    W = reachability_gramian(DOUBLE_INTEGRATOR, 0.0, T)
    eta = np.linalg.solve(W, x_f)

    def u(t):
        return B.T @ expm(A.T * (T - t)) @ eta

    def rhs(t, y):
        ut = u(t)
        return np.concatenate([A @ y[:2] + B @ ut, [ut @ ut]])

    sol = solve_ivp(rhs, (0, T), np.zeros(3), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(sol.y[:2, -1], x_f, atol=1e-8)
    np.testing.assert_allclose(sol.y[2, -1], minimum_energy(W, x_f), rtol=1e-8)


# Source: seed report, Section IV, controllability table (sigma_1, sigma_6 of [B, AB, ..., A^6 B]).
SEED_TABLE = {
    ("hover", 0.0): (0.98, 0.0489),
    ("descent", 0.0): (0.98, 0.0489),
    ("hover", 15.0): (0.98, 0.0489),
    ("descent", 15.0): (0.98, 0.1),
}


@pytest.mark.parametrize(("trim", "t"), list(SEED_TABLE))
def test_seed_controllability_table(trim, t):
    A, B, _ = seed_plant(trim, "published").at(t)
    rep = controllability(A, B)
    assert rep.rank == 7 and rep.is_controllable
    s1, s6 = SEED_TABLE[trim, t]
    # the report prints 2-3 significant digits
    np.testing.assert_allclose(rep.singular_values[0], s1, rtol=5e-3)
    np.testing.assert_allclose(rep.singular_values[5], s6, rtol=1e-2)
    assert rep.singular_values[6] < 1e-2 * rep.singular_values[5]  # the table's "0" column


def test_rank_drops_for_an_uncontrollable_pair():
    A = np.diag([1.0, 2.0])
    B = np.array([[1.0], [0.0]])
    assert controllability(A, B).rank == 1
