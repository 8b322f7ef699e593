"""A supplied minimiser stated as two laws and their switching function (`SwitchedMinimiser`).

A user problem, not the lander: the minimum-time double integrator with its bang-bang law
written by hand gives the closed form through the multi-arc solver, exactly as the automatic
affine law does, and the arc structure is read off a trajectory with its switching function.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from indirect import (
    Arc,
    ArcStructure,
    PMPSystem,
    SwitchedMinimiser,
    detect_arc_structure,
    solve_multiarc,
)
from ocp import ProblemDefinitionError, Status, Trajectory
from tests.problems import MinimumTimeDoubleIntegrator

EXACT = 1e-8  # the extremal is piecewise quadratic: RK4 is exact, Newton's tolerance is left


def _minimiser(u_max: float) -> SwitchedMinimiser:
    # H = 1 + lam1 x2 + lam2 u: S = dH/du = lam2, u = +u_max where S < 0, -u_max where S > 0
    return SwitchedMinimiser(
        switching=lambda t, x, lam, p: lam[1],
        upper=lambda t, x, lam, p: ca.SX(u_max) * ca.DM.ones(1),
        lower=lambda t, x, lam, p: ca.SX(-u_max) * ca.DM.ones(1),
    )


def _guess(T=2.2, n=41) -> Trajectory:
    """A rough seed: the closed form stretched to T (x, lam = (1, 1 - t) scaled)."""
    t = np.linspace(0.0, T, n)
    s = t * 2.0 / T
    x = np.vstack([np.where(s < 1, 1 - s**2 / 2, (2 - s) ** 2 / 2), np.where(s < 1, -s, s - 2)])
    lam = np.vstack([np.ones(n), 1.0 - s])
    return Trajectory(t=t, x=x, u=np.where(s < 1, -1.0, 1.0)[None, :], costate=lam)


@pytest.mark.parametrize("supplied", [True, False], ids=["switched-minimiser", "affine-law"])
def test_min_time_double_integrator_closed_form(supplied):
    di = MinimumTimeDoubleIntegrator()
    problem = di.problem()
    structure = ArcStructure(arcs=(Arc(0.0, 0.9, ("lower",)), Arc(0.9, 2.2, ("upper",))))
    res = solve_multiarc(problem, structure, _guess(), minimiser=_minimiser(di.u_max) if
                         supplied else None)  # fmt: skip
    assert res.status is Status.SOLVED, res.detail
    # Source: closed form (Kirk 2004, Sec. 5.4): T* = 2 sqrt(d / u_max), switch at T*/2
    np.testing.assert_allclose(res.final_time, di.T, rtol=0, atol=EXACT)
    np.testing.assert_allclose(res.structure.junction_times, [di.T / 2], rtol=0, atol=EXACT)
    assert res.checks["switching_sign"] <= 1e-12  # S > 0 on the lower arc, < 0 on the upper


def test_the_wrong_branch_order_fails_the_sign_condition():
    """upper then lower reaches no solution with the right signs: the checker sees it."""
    di = MinimumTimeDoubleIntegrator()
    structure = ArcStructure(arcs=(Arc(0.0, 0.9, ("upper",)), Arc(0.9, 2.2, ("lower",))))
    res = solve_multiarc(di.problem(), structure, _guess(), minimiser=_minimiser(di.u_max))
    assert not (res.success and res.checks["switching_sign"] <= 1e-12)


def test_structure_read_off_the_supplied_switching_function():
    di = MinimumTimeDoubleIntegrator()
    problem = di.problem(bounds=(0.5, 5.0))
    pmp = PMPSystem(problem, minimiser=_minimiser(di.u_max))
    assert pmp.structure.kinds == ("supplied",)
    s = detect_arc_structure(pmp, _guess(T=2.0, n=40))
    assert [a.controls for a in s.arcs] == [("lower",), ("upper",)]
    # the zero of S = lam2 = 1 - t, interpolated between nodes: exact for a linear S
    np.testing.assert_allclose(s.junction_times, [1.0], rtol=0, atol=1e-12)


def test_switched_minimiser_is_the_if_else_law_and_validates():
    m = _minimiser(2.0)
    t, x, lam, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("lam", 2), ca.SX.sym("p", 0)
    f = ca.Function("u", [x, lam], [m(t, x, lam, p)])
    assert float(f([0, 0], [0, -0.5])) == 2.0 and float(f([0, 0], [0, 0.5])) == -2.0
    with pytest.raises(ProblemDefinitionError, match="branch"):
        m.law("middle", t, x, lam, p)
    with pytest.raises(ProblemDefinitionError, match="upper"):
        SwitchedMinimiser(switching=lambda *a: 0, upper=1.0, lower=lambda *a: 0)
