"""Build once, re-solve many: new initial states, parameters, horizons and warm starts."""

from __future__ import annotations

import casadi as ca
import numpy as np

import guidance.direct._structure as structure_module
import guidance.direct.transcription as transcription_module
from guidance.direct import (
    DirectTranscription,
    HermiteSimpson,
    IpoptOptions,
    Radau,
    clear_cache,
    solve_direct,
)
from lander import catalogue
from ocp import FixedTime, OptimalControlProblem
from tests.problems import ScalarLQ

TIGHT = IpoptOptions(tol=1e-12)


def test_second_build_of_the_same_structure_is_cached():
    clear_cache()
    first = DirectTranscription(catalogue.get("nonlinear-hover"), HermiteSimpson(40))
    # a separately built, identical problem object: same structure, no rebuild
    second = DirectTranscription(catalogue.get("nonlinear-hover"), HermiteSimpson(40))
    assert not first.cached and second.cached
    assert second._s is first._s
    assert second.build_time < first.build_time / 10
    # a different method or mesh is a different structure
    third = DirectTranscription(catalogue.get("nonlinear-hover"), HermiteSimpson(41))
    assert not third.cached and third._s is not first._s


def test_resolve_with_a_new_initial_state_does_not_rebuild():
    lq = ScalarLQ()
    tr = DirectTranscription(lq.problem(), HermiteSimpson(30), options=TIGHT)
    n_structures = len(structure_module._STRUCTURES)
    solver_ids = {id(s) for s in tr._s._solvers.values()}
    for x0 in (0.3, -1.0, 2.5):
        res = tr.solve(initial_state=[x0])
        fresh = solve_direct(
            lq.problem().with_initial_state([x0]), HermiteSimpson(30), options=TIGHT
        )
        np.testing.assert_allclose(res.cost, fresh.cost, rtol=1e-10)
        np.testing.assert_allclose(res.trajectory.x[0, 0], x0, rtol=1e-12)
    assert len(structure_module._STRUCTURES) == n_structures
    assert {id(s) for s in tr._s._solvers.values()} == solver_ids


def test_resolve_with_new_parameters_and_horizon_matches_the_closed_form():
    # dx/dt = a x + b u with `a` a problem parameter: re-solving with a new `a` and T.
    x, u, a = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("a")
    base = ScalarLQ()
    problem = OptimalControlProblem(
        name="scalar-lq-parametric",
        state=x,
        control=u,
        parameters=a,
        parameter_values=[base.a],
        dynamics=a * x + base.b * u,
        running_cost=base.q * x**2 + base.r * u**2,
        terminal_cost=base.s_f * x**2,
        initial_state=[base.x0],
        final_time=FixedTime(base.T),
    )
    # Radau(40), order 5: discretization error ~1e-8 relative here (2e-7 at 20 segments)
    tr = DirectTranscription(problem, Radau(40), options=TIGHT)
    for a_value, T in ((base.a, base.T), (-0.7, base.T), (1.1, 3.0)):
        res = tr.solve(parameters=[a_value], tf=T)
        # Source: closed-form scalar Riccati cost (tests/problems.py) for these a and T
        exact = ScalarLQ(a=a_value, T=T).cost()
        np.testing.assert_allclose(res.cost, exact, rtol=1e-7)
        np.testing.assert_allclose(res.final_time, T)


def test_warm_start_from_a_previous_solve_converges_at_once():
    problem = catalogue.get("nonlinear-hover")
    tr = DirectTranscription(problem, HermiteSimpson(60))
    cold = tr.solve()
    warm = tr.solve(guess=cold)
    assert warm.success
    assert warm.stats.iterations <= 1 < cold.stats.iterations
    np.testing.assert_allclose(warm.cost, cold.cost, rtol=1e-9)


def test_warm_start_from_another_methods_trajectory():
    problem = catalogue.get("ascent")
    radau = solve_direct(problem, Radau(60))
    tr = DirectTranscription(problem, HermiteSimpson(60))
    cold = tr.solve()
    seeded = tr.solve(guess=radau.trajectory)
    assert seeded.success
    assert seeded.stats.iterations < cold.stats.iterations
    # Same optimum (bang-bang: the two meshes agree to their common accuracy ~1e-5).
    np.testing.assert_allclose(seeded.cost, cold.cost, rtol=1e-6)


def test_warm_start_after_a_new_initial_state_uses_the_old_solution():
    problem = catalogue.get("nonlinear-hover")
    tr = DirectTranscription(problem, HermiteSimpson(60))
    base = tr.solve()
    x0 = problem.initial_state * 1.05
    warm = tr.solve(initial_state=x0, guess=base)
    cold = tr.solve(initial_state=x0)
    assert warm.success and cold.success
    assert warm.stats.iterations <= cold.stats.iterations
    np.testing.assert_allclose(warm.cost, cold.cost, rtol=1e-8)


def test_multipliers_are_labelled_with_their_time_grids():
    problem = catalogue.get("ascent")
    res = solve_direct(problem, HermiteSimpson(20))
    m = res.multipliers
    assert set(m.names()) == {
        "initial",
        "defects",
        "defects_hermite",
        "terminal",
        "path",
        "control_bounds",
        "final_time_bounds",
    }
    tf = res.final_time
    assert m["defects"].values.shape == (7, 20)
    np.testing.assert_allclose(m["defects"].t, (np.arange(20) + 0.5) * tf / 20)
    assert m["terminal"].values.shape == (6, 1) and m["terminal"].t[0] == tf
    assert m["path"].values.shape == (1, 41)
    assert np.all(m["path"].values >= -1e-8)  # g <= 0 multipliers are non-negative
    assert m["control_bounds"].values.shape == (2, 41)
    # bang-bang thrust: the upper bound is active early (> 0), the lower one late (< 0)
    lam_dT = m["control_bounds"].values[0]
    assert lam_dT[2] > 0 and lam_dT[-3] < 0


def test_warm_start_from_an_lqr_rollout():
    # An indirect solution as the initial guess: the Riccati sweep's closed-loop rollout.
    from indirect import solve_riccati

    problem = catalogue.get("regulate-hover")
    lqr = solve_riccati(problem, hold=False)
    tr = DirectTranscription(problem, HermiteSimpson(100))
    cold = tr.solve()
    seeded = tr.solve(guess=lqr.trajectory)
    assert seeded.success
    assert seeded.stats.iterations <= cold.stats.iterations
    np.testing.assert_allclose(seeded.cost, cold.cost, rtol=1e-9)


def test_warm_start_instance_shares_the_cold_instances_derivatives(monkeypatch):
    # issue 12: the warm-start IPOPT instance used to derive the exact Hessian, the Jacobian
    # and the gradients a second time; now only the first instance of a structure derives them
    calls = []
    real = ca.nlpsol

    def spy(name, plugin, nlp, opts):
        calls.append(opts)
        return real(name, plugin, nlp, opts)

    monkeypatch.setattr(transcription_module.ca, "nlpsol", spy)
    clear_cache()
    problem = catalogue.get("nonlinear-hover")
    tr = DirectTranscription(problem, HermiteSimpson(20), options=TIGHT)
    cold = tr.solve()
    warm = tr.solve(guess=cold)
    tr.solve(guess=cold)
    assert len(calls) == 2  # one cold and one warm instance, each built once
    assert not {"grad_f", "jac_g", "hess_lag"} & calls[0].keys()
    assert {"grad_f", "jac_g", "hess_lag"} <= calls[1].keys()
    assert calls[1]["ipopt"]["warm_start_init_point"] == "yes"
    # the shared derivatives solve the warm start exactly as freshly derived ones do
    s = tr._s
    fresh = real("fresh", "ipopt", s.nlp_dict, TIGHT.casadi(warm=True))
    raw = cold.raw
    sol = fresh(x0=raw.z / tr._z_scale, p=tr._parameters(None, None), lbx=tr._bounds[0],
                ubx=tr._bounds[1], lbg=s.lbg, ubg=s.ubg,
                lam_g0=raw.lam_g * tr._g_scale / tr._scales.cost,
                lam_x0=raw.lam_x * tr._z_scale / tr._scales.cost)  # fmt: skip
    assert warm.stats.iterations == fresh.stats()["iter_count"]
    np.testing.assert_allclose(
        warm.raw.z, sol["x"].full().ravel() * tr._z_scale, rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(warm.cost, cold.cost, rtol=1e-10)
