"""The O(nnz) constraint formatting of `LinearFormatClarabel` against CVXPY's own.

The formatting is a signed row permutation of CVXPY's parametrised problem tensor; the
reference is CVXPY's ``ConicSolver.format_constraints`` applied to the same tensor, so any
difference (a wrong interleave of a cone, a missed sign) is a failing test here, and a solve
through it must give CVXPY-Clarabel's primal and dual solution.
"""

from __future__ import annotations

from dataclasses import replace

import cvxpy as cp
import numpy as np
import pytest
import scipy.sparse as sp
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL

from guidance.convex import ConvexLandingGuidance
from guidance.convex.lcvx._clarabel_format import (
    SOLVER,
    LinearFormatClarabel,
    signed_row_permutation,
)
from ocp.seed.mars import mars_min_fuel

# Clarabel stops at tol_gap/feas 1e-9 on the scaled problem; two solves of *identical* data
# follow the same iterations, so agreement is to round-off, and 1e-9 leaves room for none.
SAME_DATA_TOL = 1e-9


def _cone_program(problem: cp.Problem):
    """The ParamConeProg that CVXPY hands to the conic solver's formatting step."""
    problem.get_problem_data(SOLVER)
    pb = problem
    for reduction in problem._cache.solving_chain.reductions[:-1]:
        pb, _ = reduction.apply(pb)
    return pb


def _assert_same_tensor(problem: cp.Problem) -> None:
    pb = _cone_program(problem)
    ref = sp.csc_matrix(CLARABEL.format_constraints(pb, CLARABEL.EXP_CONE_ORDER).A)
    new = sp.csc_matrix(LinearFormatClarabel.format_constraints(pb, CLARABEL.EXP_CONE_ORDER).A)
    assert new.shape == ref.shape
    assert ref.nnz > 0
    assert abs(new - ref).max() == 0.0


@pytest.fixture(scope="module")
def guidance():
    # every optional cone of the model on: glide slope, pointing, speed bound
    pr = replace(mars_min_fuel(12), pointing_deg=60.0, max_speed=120.0)
    return ConvexLandingGuidance(pr)


@pytest.mark.parametrize("mode", ["fuel", "elastic", "error", "within"])
def test_landing_socps_format_exactly_as_cvxpy(guidance, mode):
    _assert_same_tensor(guidance._socp(mode).problem)


def test_cones_of_every_shape_format_exactly_as_cvxpy():
    # SOCs with d = 1, 2, 5, a scalar-X cone, an axis-1 cone (lowered to axis 0), equalities
    # and inequalities with Parameters on both the matrix and the offset
    x, y = cp.Variable((5, 3)), cp.Variable(4)
    P, c = cp.Parameter((4, 4)), cp.Parameter(3)
    P.value, c.value = np.eye(4) + 0.1, np.ones(3)
    cons = [
        cp.SOC(c + y[:3], x, axis=0),
        cp.SOC(y[0], y[1:2]),
        cp.SOC(y[1:3], x[0:2, 0:2], axis=1),
        cp.SOC(y[3], y[0]),
        P @ y == np.arange(4.0),
        x[0, :] >= c,
        cp.norm(P @ y, 2) <= c[0] + 10,
    ]
    _assert_same_tensor(cp.Problem(cp.Minimize(cp.sum(x) + cp.sum(y)), cons))


def test_the_row_map_is_a_signed_permutation():
    x = cp.Variable((3, 4))
    # the cone types CVXPY hands to the formatting step (after its own reductions)
    Zero, NonNeg = cp.constraints.Zero, cp.constraints.NonNeg
    cons = [Zero(x[0, :] - 1), NonNeg(x[1, :]), cp.SOC(x[2, :], x[0:2, :], axis=0)]
    perm, sign = signed_row_permutation(cons)
    # 4 equality rows, 4 inequality rows, 4 cones of dimension 3
    assert sorted(perm.tolist()) == list(range(20))
    np.testing.assert_array_equal(sign, [-1.0] * 4 + [1.0] * 16)
    # cone k: t_k at row 8 + 3k, X[:, k] right after it
    np.testing.assert_array_equal(perm[8:12], 8 + 3 * np.arange(4))
    np.testing.assert_array_equal(perm[12:14], [9, 10])


def test_other_cones_fall_back_to_cvxpy():
    x = cp.Variable(3)
    cons = [cp.constraints.ExpCone(x[0], x[1], x[2]), x <= 2]
    assert signed_row_permutation(cons) is None
    _assert_same_tensor(cp.Problem(cp.Minimize(-x[0] - x[2]), cons))


def test_solution_and_duals_equal_cvxpy_clarabel():
    g = ConvexLandingGuidance(mars_min_fuel(20))
    res = g.solve(g.search_tf().tf)
    assert res.success
    socp = g._socp("fuel")
    x_new, value_new = np.array(socp.X.value), socp.problem.value
    # The same Parameter values through CVXPY's own CLARABEL interface. The new problem shares
    # the variables and constraints, so afterwards they hold the reference solution.
    ref = cp.Problem(socp.problem.objective, socp.problem.constraints)
    ref.solve(solver=cp.CLARABEL, **g.options.as_kwargs())
    assert ref.status == cp.OPTIMAL
    np.testing.assert_allclose(value_new, ref.value, rtol=SAME_DATA_TOL, atol=0)
    np.testing.assert_allclose(x_new, socp.X.value, rtol=SAME_DATA_TOL, atol=SAME_DATA_TOL)
    compared = 0
    for name, con in socp.constraints.items():
        if name not in res.duals or isinstance(con.dual_value, list):
            continue
        np.testing.assert_allclose(
            res.duals[name], con.dual_value, rtol=SAME_DATA_TOL, atol=SAME_DATA_TOL, err_msg=name
        )
        compared += 1
    assert compared >= 8  # dynamics, initial, thrust and mass bounds, terminal conditions
