"""Multi-arc indirect shooting: Bryson-Denham (closed forms) and the COPS Goddard rocket."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from indirect import (
    Arc,
    ArcStructure,
    MultiArcOptions,
    PMPSystem,
    TouchPoint,
    solve_multiarc,
)
from ocp import (
    GODDARD_FINAL_ALTITUDE,
    ProblemDefinitionError,
    Status,
    Trajectory,
    bryson_denham_cost,
    bryson_denham_jump,
    bryson_denham_problem,
    goddard_problem,
)
from ocp.evaluation import evaluate_on_grid

# The Bryson-Denham extremals are cubic in t and their canonical system is nilpotent, so RK4
# is exact on them: the remaining error is the Newton tolerance and rounding.
EXACT = 1e-8


def _unconstrained_guess(n: int = 51) -> Trajectory:
    """x = t - t^2 (the unconstrained optimum, u = -2), lam = (0, 2): a rough seed."""
    t = np.linspace(0.0, 1.0, n)
    x = np.vstack([t - t**2, 1 - 2 * t])
    lam = np.vstack([np.zeros(n), 2.0 * np.ones(n)])
    return Trajectory(t=t, x=x, u=-2.0 * np.ones((1, n)), costate=lam)


def _boundary_structure(t1=0.3, t2=0.7) -> ArcStructure:
    return ArcStructure(
        arcs=(
            Arc(0.0, t1, ("interior",)),
            Arc(t1, t2, ("boundary",), constraint=0),
            Arc(t2, 1.0, ("interior",)),
        )
    )


def test_bryson_denham_boundary_arc_closed_form():
    """l = 1/9: boundary arc [3l, 1 - 3l], J = 4/(9l) = 4, eta = 2/(9 l^2) = 18 at entry and
    exit, lam(1) = nu = (-2/(9l^2), 2/(3l)). Source: Bryson & Ho 1975, Sec. 3.11."""
    limit = 1.0 / 9.0
    res = solve_multiarc(
        bryson_denham_problem(limit), _boundary_structure(), _unconstrained_guess()
    )
    assert res.status is Status.SOLVED, res.message
    np.testing.assert_allclose(res.cost, bryson_denham_cost(limit), rtol=EXACT)
    np.testing.assert_allclose(res.structure.junction_times, [3 * limit, 1 - 3 * limit],
                               rtol=0, atol=EXACT)  # fmt: skip
    assert [j.kind for j in res.junctions] == ["entry", "exit"]
    np.testing.assert_allclose([j.eta for j in res.junctions], [bryson_denham_jump(limit)] * 2,
                               rtol=EXACT)  # fmt: skip
    np.testing.assert_allclose(res.nu, [-2 / (9 * limit**2), 2 / (3 * limit)], rtol=EXACT)
    assert res.checks["path"] <= 1e-12 and res.checks["mu"] >= -1e-12


def test_bryson_denham_touch_point_closed_form():
    """l = 0.2: touch point at 1/2, J = 2.24, eta = 48 - 192 l = 9.6 (derivation in
    ocp.classics.bryson_denham_jump)."""
    limit = 0.2
    structure = ArcStructure(arcs=(Arc(0.0, 1.0, ("interior",)),),
                             touch_points=(TouchPoint(0.45, 0),))  # fmt: skip
    res = solve_multiarc(bryson_denham_problem(limit), structure, _unconstrained_guess())
    assert res.status is Status.SOLVED, res.message
    # Source: Bryson & Ho 1975, Sec. 3.11 (touch-point case); J(0.2) = 2.24 in closed form.
    np.testing.assert_allclose(res.cost, 2.24, rtol=EXACT)
    np.testing.assert_allclose(res.cost, bryson_denham_cost(limit), rtol=EXACT)
    (jn,) = res.junctions
    assert jn.kind == "touch"
    np.testing.assert_allclose([jn.t, jn.eta], [0.5, bryson_denham_jump(limit)], rtol=EXACT)


def test_missing_constraint_arc_is_reported_as_violation():
    """Without the boundary arc the extremal is the unconstrained one (J = 2), x > l."""
    prob = bryson_denham_problem(1.0 / 9.0)
    structure = ArcStructure(arcs=(Arc(0.0, 1.0, ("interior",)),))
    res = solve_multiarc(prob, structure, _unconstrained_guess())
    assert res.status is Status.CONSTRAINT_VIOLATED
    np.testing.assert_allclose(res.cost, 2.0, rtol=EXACT)
    assert res.checks["path"] > 0.1


def test_wrong_arc_type_fails_a_sign_condition():
    """A boundary arc imposed where the optimum only touches (l = 0.2 > 1/6): the extremal of
    that structure, if found, has a negative jump or a reversed arc; never a clean pass."""
    prob = bryson_denham_problem(0.2)
    options = MultiArcOptions(max_iterations=20)
    res = solve_multiarc(prob, _boundary_structure(0.45, 0.55), _unconstrained_guess(),
                         options=options)  # fmt: skip
    clean = res.status is Status.SOLVED and res.checks["eta"] >= 0 and res.checks["mu"] >= 0
    assert not clean


def test_bad_input_is_rejected_before_solving():
    prob = bryson_denham_problem(0.2)
    guess = _unconstrained_guess()
    no_costate = replace(guess, costate=None)
    with pytest.raises(ProblemDefinitionError, match="guess"):
        solve_multiarc(prob, _boundary_structure(), no_costate)
    with pytest.raises(ProblemDefinitionError, match="time_limit"):
        MultiArcOptions(time_limit=-1.0)
    two = ArcStructure(arcs=(Arc(0.0, 1.0, ("interior", "interior")),))
    with pytest.raises(ProblemDefinitionError, match="structure"):
        solve_multiarc(prob, two, guess)
    with pytest.raises(ProblemDefinitionError, match="options.segments"):
        MultiArcOptions(segments=0)
    with pytest.raises(ProblemDefinitionError, match="arc.controls"):
        Arc(0.0, 1.0, ("bang",))


def test_time_limit_returns_the_last_iterate():
    prob = bryson_denham_problem(1.0 / 9.0)
    options = MultiArcOptions(time_limit=1e-9)
    res = solve_multiarc(prob, _boundary_structure(), _unconstrained_guess(), options=options)
    assert res.status is Status.TIME_LIMIT
    assert not res.success and res.trajectory is not None and res.residual_norm > 1e-6


# -- Goddard -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def goddard():
    prob = goddard_problem()
    from crosscheck import solve_indirect_from_direct
    from guidance.direct import HermiteSimpson, solve_direct

    direct = solve_direct(prob, HermiteSimpson(intervals=100))
    structure, res = solve_indirect_from_direct(prob, direct)
    return prob, direct, structure, res


def test_goddard_singular_arc_solved_exactly(goddard):
    prob, direct, structure, res = goddard
    assert [a.controls[0] for a in structure.arcs] == ["upper", "singular", "lower"]
    assert res.status is Status.SOLVED, res.message
    h_tf = -res.cost
    # Source: COPS 3.0 (ANL/MCS-TM-273, 2004), Goddard rocket: h(tf) = 1.01283 (6 digits).
    np.testing.assert_allclose(h_tf, GODDARD_FINAL_ALTITUDE, rtol=1e-5)
    # the direct solution chatters on the singular arc: agreement to its own accuracy
    np.testing.assert_allclose(h_tf, -direct.cost, rtol=1e-5)
    assert res.integration_error < 1e-8
    # minimising singular arc (GLC > 0), bang arcs of the right sign
    assert res.checks["legendre_clebsch"] > 0
    assert res.checks["switching_sign"] <= 1e-10


def test_goddard_extremal_satisfies_pmp(goddard):
    """Autonomous with free tf: H = 0 along the extremal; S = 0 on the singular arc; the
    singular thrust within its bounds; the open-loop thrust re-simulated by solve_ivp gives
    the same h(tf)."""
    prob, _, _, res = goddard
    tr = res.trajectory
    pmp = PMPSystem(prob)
    H = pmp.hamiltonian_along(tr.t, tr.x, tr.costate, tr.u)
    np.testing.assert_allclose(H, 0.0, atol=1e-9)
    t1, t2 = res.structure.junction_times
    inside = (tr.t > t1) & (tr.t < t2)
    S = evaluate_on_grid(pmp.switching, tr.t, tr.x, tr.costate, prob.parameter_values)[0][0]
    np.testing.assert_allclose(S[inside], 0.0, atol=1e-9)
    assert np.all((tr.u[0, inside] > 0) & (tr.u[0, inside] < 3.5))
    f = prob.functions.f
    # cubic interpolation of the singular thrust between the RK4 nodes (linear interpolation
    # alone costs ~1e-6 in h(tf)); the bang arcs are constants
    t_s, k_s = np.unique(tr.t[inside], return_index=True)
    u_s = CubicSpline(t_s, tr.u[0, inside][k_s])

    def rhs(t, x):
        u = 3.5 if t < t1 else (0.0 if t > t2 else float(u_s(t)))
        return np.array(f(t, x, u, [])).ravel()

    sim = solve_ivp(rhs, (0, res.final_time), prob.initial_state, rtol=1e-11, atol=1e-12,
                    max_step=1e-3, method="DOP853")  # fmt: skip
    np.testing.assert_allclose(sim.y[0, -1], tr.x[0, -1], rtol=1e-7)


@pytest.mark.slow
def test_goddard_refined_and_reseeded_gives_the_same_extremal(goddard):
    """Finer segments and RK4 steps, junction times seeded 10% off: h(tf) and the junctions
    move by rounding only (the extremal does not depend on the discretisation or the seed)."""
    prob, direct, structure, res = goddard
    from crosscheck import recover_costate

    t1, t2 = structure.junction_times
    shifted = structure.with_junction_times([0.9 * t1, 1.1 * t2])
    guess = recover_costate(prob, direct).trajectory
    fine = solve_multiarc(prob, shifted, guess, options=MultiArcOptions(segments=60, steps=15))
    assert fine.status is Status.SOLVED, fine.message
    np.testing.assert_allclose(fine.cost, res.cost, rtol=1e-10)
    np.testing.assert_allclose(fine.structure.junction_times, res.structure.junction_times,
                               rtol=1e-7)  # fmt: skip


def test_newton_step_is_minimum_norm_on_a_singular_jacobian():
    """A Jacobian with a free direction (a held singular control leaves one; the ascent's is of
    rank 564 of 568) gets the minimum-norm step, finite, from LAPACK: SuperLU crashed on it."""
    from scipy.sparse import csc_matrix

    from indirect.multiarc import _newton_step

    J = csc_matrix(np.array([[2.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 1.0, 1.0]]))
    r = np.array([2.0, -2.0, -2.0])
    # Source: closed form. dw0 = -1; dw1 + dw2 = 2 with least norm gives dw1 = dw2 = 1.
    np.testing.assert_allclose(_newton_step(J, r), [-1.0, 1.0, 1.0], atol=1e-12)
    regular = csc_matrix(np.array([[2.0, 1.0], [0.0, 4.0]]))
    np.testing.assert_allclose(_newton_step(regular, np.array([-3.0, -4.0])), [1.0, 1.0])
