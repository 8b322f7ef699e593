"""The PMP certificate passes exact extremals and fails corrupted ones, check by check."""

from __future__ import annotations

import numpy as np
import pytest

from crosscheck.certificate import CEILING, Verdict, certify
from indirect import solve_riccati
from ocp import Accuracy, Trajectory
from ocp.seed import regulation_problem
from tests.problems import MinimumTimeDoubleIntegrator


@pytest.fixture(scope="module")
def exact():
    """The hover LQ optimum flown continuously (the Riccati law, solve_ivp at rtol 1e-11)."""
    problem = regulation_problem(trim="hover")
    return problem, solve_riccati(problem, hold=False).trajectory


def _with(tr: Trajectory, **changes) -> Trajectory:
    data = dict(t=tr.t, x=tr.x, u=tr.u, costate=tr.costate)
    data.update(changes)
    return Trajectory(**data)


# The continuous closed loop is exact to the integrator's tolerance: order inf, and the
# certificate's own quadrature error (estimated) is all that remains.
EXACT = {
    "accuracy": Accuracy(method="exact", state_order=np.inf, costate_order=np.inf,
                         control_order=np.inf, step=0.0, solver_tolerance=1e-9)
}  # fmt: skip


def test_exact_lq_extremal_passes_every_check(exact):
    problem, tr = exact
    cert = certify(problem, tr, method="riccati", **EXACT)
    assert cert.passed, [c.as_dict() for c in cert.checks if not c.passed]
    assert cert.verdict is Verdict.PASS
    names = {c.name for c in cert.checks}
    assert names == {"costate_equation", "control_minimality", "stationarity",
                     "transversality", "hamiltonian_constant", "feasibility_nodes",
                     "feasibility_between"}  # fmt: skip
    assert all(c.tolerance_source for c in cert.checks)


def test_the_riccati_result_certifies_itself_from_its_accuracy_record():
    """`certify(problem, result)` needs nothing else: the result says how exact it is."""
    problem = regulation_problem(trim="hover")
    result = solve_riccati(problem, hold=False)
    assert result.accuracy.adaptive
    cert = certify(problem, result)
    assert cert.passed, [c.as_dict() for c in cert.checks if not c.passed]


def test_rk4_held_control_is_never_certified_as_exact(exact):
    """The seed report's ZOH simulation differs from the continuous optimum at O(dt): judged as
    exact it fails; judged by its own record (first order, no measured error) it is
    inconclusive, not a pass."""
    problem, _ = exact
    held = solve_riccati(problem, hold=True)
    assert held.accuracy.state_order == 1
    assert certify(problem, held.trajectory, **EXACT).check("costate_equation").verdict is (
        Verdict.FAIL
    )
    assert certify(problem, held).verdict is Verdict.INCONCLUSIVE


def test_a_tolerance_above_the_ceiling_is_inconclusive_never_pass(exact):
    problem, tr = exact
    loose = Accuracy(method="loose", state_order=np.inf, costate_order=np.inf,
                     control_order=np.inf, step=0.0, solver_tolerance=CEILING)  # fmt: skip
    cert = certify(problem, tr, accuracy=loose)
    assert cert.verdict is Verdict.INCONCLUSIVE
    assert all(c.verdict is Verdict.INCONCLUSIVE for c in cert.checks)
    bad = certify(problem, _with(tr, costate=3 * tr.costate), accuracy=loose)
    assert bad.verdict is Verdict.FAIL  # a value above even a wide tolerance still fails


def test_corrupted_costate_fails_the_costate_equation(exact):
    problem, tr = exact
    bad = _with(tr, costate=tr.costate * (1 + 0.01 * np.sin(tr.t / 3)))
    assert not certify(problem, bad, **EXACT).check("costate_equation").passed


def test_corrupted_control_fails_stationarity_and_minimality(exact):
    problem, tr = exact
    cert = certify(problem, _with(tr, u=tr.u * 1.01), **EXACT)
    assert not cert.check("stationarity").passed
    cert = certify(problem, _with(tr, u=tr.u + 5.0), **EXACT)
    assert not cert.check("control_minimality").passed


def test_corrupted_terminal_costate_fails_transversality(exact):
    problem, tr = exact
    lam = tr.costate.copy()
    lam[:, -1] += 0.05 * np.abs(lam).max()
    assert not certify(problem, _with(tr, costate=lam), **EXACT).check("transversality").passed


def test_hamiltonian_drift_is_detected(exact):
    problem, tr = exact
    # a costate scaled by a ramp breaks the constancy of H (and the costate equation)
    bad = _with(tr, costate=tr.costate * np.linspace(1.0, 1.05, tr.t.size))
    assert not certify(problem, bad, **EXACT).check("hamiltonian_constant").passed


def _min_time_double_integrator():
    """min tf, dx1 = x2, dx2 = u, |u| <= 1, from (1, 0) to rest at the origin."""
    return MinimumTimeDoubleIntegrator(d=1.0).problem(bounds=(0.5, 5.0))


def _min_time_extremal(n=401, switch_sign=1.0):
    """Source: closed form. From (1, 0): u = -1 on [0, 1], +1 on [1, 2]; tf = 2.

    PMP: H = 1 + p1 x2 + p2 u, p1 constant, dp2/dt = -p1, u = -sign(p2). Switching from
    u = -1 to +1 at t = 1 needs p2 decreasing through 0 there, and H(tf) = 0 at x(tf) = 0,
    u(tf) = 1 gives p2(2) = -1: so p1 = 1 and p2 = 1 - t.
    """
    t = np.linspace(0.0, 2.0, n)
    u = np.where(t < 1.0, -1.0, 1.0) * switch_sign
    x1 = np.where(t < 1.0, 1 - t**2 / 2, (t - 2) ** 2 / 2)
    x2 = np.where(t < 1.0, -t, t - 2)
    lam = np.vstack([np.ones_like(t), 1.0 - t])
    return Trajectory(t=t, x=np.vstack([x1, x2]), u=u[None, :], costate=lam)


def test_bang_bang_extremal_passes_with_switching_sign_and_free_time():
    problem = _min_time_double_integrator()
    cert = certify(problem, _min_time_extremal(), method="closed form", **EXACT)
    assert cert.passed, [c.as_dict() for c in cert.checks if not c.passed]
    assert cert.check("free_time_hamiltonian").value < 1e-12
    np.testing.assert_allclose(cert.nu, [1.0, -1.0], atol=1e-12)  # nu = p(tf)


def test_bang_bang_with_wrong_switch_sign_fails():
    problem = _min_time_double_integrator()
    bad = _min_time_extremal(switch_sign=-1.0)  # the control that maximises H
    cert = certify(problem, bad, **EXACT)
    assert not cert.check("control_minimality").passed
    assert not cert.check("stationarity").passed


def test_wrong_final_time_fails_the_free_time_condition():
    problem = _min_time_double_integrator()
    tr = _min_time_extremal()
    # the same costate scaled by 2: still an adjoint solution, but H(tf) = 1 - 2 != 0
    bad = _with(tr, costate=2 * tr.costate)
    assert not certify(problem, bad, **EXACT).check("free_time_hamiltonian").passed


def test_switching_times_and_comparison_of_two_samplings():
    from crosscheck.comparison import compare_trajectories, switching_times

    problem = _min_time_double_integrator()
    fine, coarse = _min_time_extremal(401), _min_time_extremal(41)
    # Source: closed form, the single switch at t = 1 (p2 = 1 - t)
    sw = switching_times(problem, coarse)
    np.testing.assert_allclose(sw[0], [1.0], atol=1e-12)
    cmp = compare_trajectories(problem, fine, coarse, cost_a=2.0, cost_b=2.0)
    assert cmp.cost_gap == 0.0 and cmp.final_time_gap == 0.0
    assert cmp.state_error < 1e-3 and cmp.costate_error < 1e-12
    assert cmp.control_error == 0.0  # the switch neighbourhood is excluded
    shifted = _with(coarse, costate=coarse.costate + np.array([[0.0], [0.1]]))
    assert switching_times(problem, shifted)[0][0] == pytest.approx(1.1, abs=1e-12)
