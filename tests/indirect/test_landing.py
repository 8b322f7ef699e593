"""The convex landing's PMP pieces (`indirect.landing`): annulus minimiser and switching.

The minimiser's optimality over the annulus is checked against an independent search of H in
tests/crosscheck/test_minimality.py (test_thrust_annulus_is_the_control_set); here: the
closed form itself, its smoothing homotopy and its input checks.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from indirect import SwitchedMinimiser, powered_descent_minimiser, powered_descent_switching
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem


def _samples(veh, k=16, seed=5):
    rng = np.random.default_rng(seed)
    x = np.vstack([rng.normal(size=(6, k)) * 100.0, rng.uniform(veh.dry_mass, veh.wet_mass, k)])
    lam = rng.normal(size=(7, k))
    lam[6] = np.where(np.arange(k) % 2 == 0, -1.0, 1.0) * 10.0  # both signs of S
    return x, lam


def _law(minimiser):
    t, x, lam, p = ca.SX.sym("t"), ca.SX.sym("x", 7), ca.SX.sym("lam", 7), ca.SX.sym("p", 0)
    return ca.Function("law", [t, x, lam, p], [minimiser(t, x, lam, p)])


def test_switching_function_is_the_closed_form_and_selects_the_magnitude():
    landing = PoweredDescentProblem()
    veh = landing.vehicle
    x, lam = _samples(veh)
    S = np.array(powered_descent_switching(landing).map(x.shape[1])(x, lam)).ravel()
    # Source: A&P 2007 Sec. III, S = -||lam_v|| / m - alpha lam_m (H affine in ||T||)
    np.testing.assert_allclose(S, -np.linalg.norm(lam[3:6], axis=0) / x[6] - veh.alpha * lam[6],
                               rtol=1e-12, atol=0.0)  # fmt: skip
    minimiser = powered_descent_minimiser(landing)
    assert isinstance(minimiser, SwitchedMinimiser)
    law = _law(minimiser)
    T = np.hstack([np.array(law(0.0, x[:, k], lam[:, k], [])) for k in range(x.shape[1])])
    expected = np.where(S < 0, veh.thrust_max, veh.thrust_min)
    np.testing.assert_allclose(np.linalg.norm(T, axis=0), expected, rtol=1e-12, atol=0.0)
    # the direction is the primer vector -lam_v / ||lam_v||
    unit = -lam[3:6] / np.linalg.norm(lam[3:6], axis=0)
    np.testing.assert_allclose(T / np.linalg.norm(T, axis=0), unit, rtol=0.0, atol=1e-12)


def test_smoothed_magnitude_tends_to_the_bang_bang_law():
    landing = PoweredDescentProblem()
    veh = landing.vehicle
    x, lam = _samples(veh)
    S = np.array(powered_descent_switching(landing).map(x.shape[1])(x, lam)).ravel()
    exact = np.where(S < 0, veh.thrust_max, veh.thrust_min)
    errors = []
    for eps in (1e-1 * np.min(np.abs(S)), 1e-2 * np.min(np.abs(S))):
        law = _law(powered_descent_minimiser(landing, smoothing=eps))
        T = np.hstack([np.array(law(0.0, x[:, k], lam[:, k], [])) for k in range(x.shape[1])])
        errors.append(np.max(np.abs(np.linalg.norm(T, axis=0) - exact)))
    # |S| / eps >= 10 everywhere: the tanh is within 2 exp(-20) (rho2 - rho1) of +-1
    assert errors[0] <= 2 * np.exp(-20) * (veh.thrust_max - veh.thrust_min)
    assert errors[1] <= errors[0]


@pytest.mark.parametrize("smoothing", [-1e-3, np.inf, np.nan])
def test_bad_smoothing_is_refused(smoothing):
    with pytest.raises(ProblemDefinitionError, match="smoothing"):
        powered_descent_minimiser(PoweredDescentProblem(), smoothing=smoothing)
