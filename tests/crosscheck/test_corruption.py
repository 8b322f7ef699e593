"""Checks that can fail: every corruption of a correct solution FAILS the crosscheck.

At the default settings of ``lander crosscheck`` (Hermite-Simpson on 100 intervals, IPOPT at
tol 1e-10, the indirect solution started from the duals), one correct direct solution of each
problem kind is corrupted five ways and judged again by the same checks and the same
(measured) tolerances. Each corruption must FAIL: not pass, not inconclusive.

Corruptions: the costate x 1.05; a 3 % sine-shaped costate error
(``p_i + 0.03 max|p_i| sin(pi s)``, s = t / tf); the costate doubled; the control delayed by
two mesh steps (at a bang-bang problem's switch this moves the switch by two steps); the
trajectory pushed 1 % (of the constraint's scale) through its most nearly active path
constraint, or through its control box when it has none, or off its initial state when it has
neither.
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from crosscheck import pipeline
from crosscheck.certificate import Verdict, certify, verdict_of
from crosscheck.costate import recover_costate
from crosscheck.landing import convex_direct_checks
from crosscheck.violations import feasibility
from guidance.direct import HermiteSimpson, IpoptOptions, solve_direct
from lander import catalogue
from lander.runner import crosscheck_problem
from ocp import Accuracy, FixedTime, OptimalControlProblem, Trajectory
from tests.problems import BrysonDenham

METHOD = "hermite-simpson"
CORRUPTIONS = ("costate x1.05", "costate 3% sine", "costate x2", "control 2 steps late",
               "path constraint +1%")  # fmt: skip


def _corrupt(problem, tr: Trajectory, how: str) -> Trajectory:
    p = tr.costate
    s = (tr.t - tr.t[0]) / (tr.tf - tr.t[0])
    if how == "costate x1.05":
        return replace(tr, costate=1.05 * p)
    if how == "costate 3% sine":
        return replace(
            tr, costate=p + 0.03 * np.abs(p).max(axis=1, keepdims=True) * np.sin(np.pi * s)
        )
    if how == "costate x2":
        return replace(tr, costate=2 * p)
    if how == "control 2 steps late":
        return replace(tr, u=np.column_stack([tr.u[:, :1], tr.u[:, :1], tr.u[:, :-2]]))
    return _through_a_constraint(problem, tr)


def _through_a_constraint(problem, tr: Trajectory) -> Trajectory:
    feas = {e.name: e for e in feasibility(problem, tr).entries}
    n_g = problem.path_constraints.shape[0]
    x, u = tr.x.copy(), tr.u.copy()
    if n_g:
        z = ca.vertcat(problem.state, problem.control)
        args = [problem.time, problem.state, problem.control, problem.parameters]
        g = ca.Function("g", args, [problem.path_constraints])
        gz = ca.Function("gz", args, [ca.jacobian(problem.path_constraints, z)])
        pv = problem.parameter_values
        G = np.column_stack([np.array(g(tk, x[:, k], u[:, k], pv)).ravel()
                             for k, tk in enumerate(tr.t)])  # fmt: skip
        names = problem.path_constraint_names or tuple(f"g{i}" for i in range(n_g))
        scales = np.array([feas[f"path[{n}]"].scale for n in names])
        j, k = np.unravel_index(np.argmax(G / scales[:, None]), G.shape)
        grad = np.array(gz(tr.t[k], x[:, k], u[:, k], pv))[j]
        dz = (0.01 * scales[j] - G[j, k]) * grad / (grad @ grad)
        x[:, k] += dz[: problem.n_x]
        u[:, k] += dz[problem.n_x :]
    elif np.any(np.isfinite(problem.control_upper)):
        i = int(np.argmax(np.isfinite(problem.control_upper)))
        span = problem.control_upper[i] - problem.control_lower[i]
        span = span if np.isfinite(span) else max(abs(problem.control_upper[i]), 1.0)
        u[i, int(np.argmax(u[i]))] = problem.control_upper[i] + 0.01 * span
    else:
        i = int(np.argmax(np.abs(x[:, 0])))
        x[i, 0] += 0.01 * np.abs(x[i]).max()
    return replace(tr, x=x, u=u)


def _checks(case, how):
    run = case["run"]
    rec = replace(
        run.recovered, trajectory=_corrupt(case["problem"], run.recovered.trajectory, how)
    )
    bad = replace(run, recovered=rec, trajectory=rec.trajectory)
    return case["judge"](bad)


def _catalogue_case(name):
    rep = crosscheck_problem(name, methods=(METHOD, "radau"))
    if rep.kind != "convex":  # the convex landing is still inconclusive (test_convex_crosscheck)
        assert rep.verdict is Verdict.PASS, [c.as_dict() for c in rep.checks if not c.passed]
    phase, problem, runs = rep.phases[-1]
    if rep.kind == "convex":
        lcvx, errors = rep.references[name]
        landing = catalogue.get(name)
        judge = lambda r: convex_direct_checks(  # noqa: E731
            landing, problem, r, lcvx, errors, rep.pmp_systems[name]
        )
    else:
        indirect = next(r for r in runs.values() if r.recovered is None)
        judge = lambda r: pipeline.direct_checks(  # noqa: E731
            problem, r, indirect, rep.pmp_systems[phase]
        )
    return {"problem": problem, "run": runs[METHOD], "judge": judge}


def _bryson_denham_case():
    """The state-constrained kind: a touch point, against its closed form (no catalogue
    entry: shooting does not model state constraints)."""
    bd = BrysonDenham(l=0.2)
    problem = bd.problem()
    runs = pipeline._direct_runs(problem, (METHOD,), pipeline.INTERVALS, lambda s: None)
    run = runs[METHOD]
    pipeline._recover(problem, run)
    t = np.concatenate([np.linspace(0, 0.5, 201), np.linspace(0.5, 1, 201)])
    after = np.arange(t.size) > 200
    u = bd.control(t)
    s = np.minimum(t, 1 - t)
    x1 = s + bd.a * s**2 + bd.b * s**3
    x2 = np.where(after, -1, 1) * (1 + 2 * bd.a * s + 3 * bd.b * s**2)
    p1 = np.where(after, -6 * bd.b, 6 * bd.b)
    exact = Trajectory(t=t, x=np.vstack([x1, x2]), u=u[None, :], costate=np.vstack([p1, -u]))
    acc = Accuracy(method="closed form", state_order=np.inf, costate_order=np.inf,
                   control_order=np.inf, step=0.0, solver_tolerance=1e-12)  # fmt: skip
    ref = SimpleNamespace(trajectory=exact, cost=bd.cost, final_time=1.0, accuracy=acc)
    indirect = pipeline.MethodRun("closed form", "SOLVED", True, bd.cost, 1.0, 0.0, exact,
                                result=ref)  # fmt: skip
    checks = pipeline.direct_checks(problem, run, indirect)
    assert verdict_of(checks) is Verdict.PASS, [c.as_dict() for c in checks if not c.passed]
    return {"problem": problem, "run": run,
            "judge": lambda r: pipeline.direct_checks(problem, r, indirect)}  # fmt: skip


KINDS = {
    "lq": pytest.param("regulate-hover", id="lq"),
    "bang-bang": pytest.param("ascent", id="bang-bang"),
    "smooth nonlinear": pytest.param("nonlinear-hover", id="nonlinear"),
    "multi-phase": pytest.param("mission-flat", id="multi-phase", marks=pytest.mark.slow),
    "convex landing": pytest.param("mars-min-fuel", id="convex", marks=pytest.mark.slow),
    "state-constrained": pytest.param("bryson-denham", id="state-constrained"),
}


@pytest.mark.parametrize("name", list(KINDS.values()))
def test_every_corruption_fails(name):
    case = _bryson_denham_case() if name == "bryson-denham" else _catalogue_case(name)
    # the uncorrupted solution, judged by the same function, never fails
    original = case["judge"](case["run"])
    assert verdict_of(original) is not Verdict.FAIL, [c.as_dict() for c in original
                                                      if c.verdict is Verdict.FAIL]  # fmt: skip
    matrix = {}
    for how in CORRUPTIONS:
        checks = _checks(case, how)
        matrix[how] = (verdict_of(checks), [c.name for c in checks if c.verdict is Verdict.FAIL])
    print(f"\ncorruption matrix, {name}:")
    for how, (verdict, failing) in matrix.items():
        print(f"  {how:22s} {verdict.value:12s} {', '.join(failing)}")
    assert all(v is Verdict.FAIL for v, _ in matrix.values()), matrix


def test_issue_reproducer_doubled_costate_fails():
    """Issue 9's reproducer: dx/dt = -20 x + u, L = x^2 + u^2, T = 4, x0 = 1,
    HermiteSimpson(10): a doubled recovered costate passed (stationarity 1 <= 107).

    On 10 intervals (h rho = 8) the correct solution's own stationarity residual is O(1), so
    no PMP residual can tell it from the doubled one: both certificates are INCONCLUSIVE,
    never PASS. The crosscheck against the Riccati solution decides: the doubled costate is
    100 % off, far outside the measured error of the transcription, and FAILS.
    """
    from crosscheck.comparison import compare
    from indirect import solve_riccati

    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    problem = OptimalControlProblem(
        name="fast-scalar-lq", state=x, control=u, dynamics=-20 * x + u,
        running_cost=x**2 + u**2, initial_state=[1.0], final_time=FixedTime(4.0),
    )  # fmt: skip
    res = solve_direct(problem, HermiteSimpson(10), options=IpoptOptions(tol=1e-10))
    rec = recover_costate(problem, res)
    riccati = solve_riccati(problem, hold=False, saturate=False)
    doubled = replace(rec, trajectory=replace(rec.trajectory, costate=2 * rec.trajectory.costate))
    verdicts = {}
    for label, sol in (("correct", rec), ("doubled", doubled)):
        cert = certify(problem, sol)
        assert cert.verdict is not Verdict.PASS
        verdicts[label] = verdict_of(list(cert.checks) + compare(problem, riccati, sol))
    assert verdicts["correct"] is not Verdict.FAIL
    assert verdicts["doubled"] is Verdict.FAIL
