"""Seed report Part IV: nonlinear quadratic regulation near hover, three scenarios.

1. LQR on the linear plant: the backward Riccati sweep on the hover plant, flown on that plant.
2. The same time-varying law on the nonlinear plant (fixed-step RK4, control held and clipped).
3. Nonlinear PMP: the 14-state boundary-value problem of the nonlinear problem solved by
   indirect collocation (solve_bvp), warm-started from scenario 1 with costate 2 S x.

Scenarios 1-2 are run for both linearizations of the hover plant:

* ``published``: the matrices printed in the report (A[v_x, theta] = +g, no hover burn). They
  reproduce the report's 13.2 / 42.9.
* ``derived``: A, B and the drift c = f(0, 0) derived from the EOM by AD (A[v_x, theta] = -g,
  c_m = -alpha m0 g, the hover burn), with the LQ-optimal affine law u = -K x - k for it. This
  is the physically right linearization; with it the LQR-on-nonlinear-plant penalty largely
  disappears (docs/reference/seed-notes.md: the report's gap is mostly the sign error and
  the omitted burn).

The PMP scenario does not depend on the linearization (same nonlinear problem); it is warm-
started from the published LQR as in the report, and from the derived one as a check that both
warm starts reach the same extremal.

Control effort is ``integral u^T R u dt`` and total cost ``J = x(tf)^T Qf x(tf) + integral
x^T Q x + u^T R u dt``, both integrated as accurately as the solution
(`lander.studies._quadrature`): for the LQR flights the control held over each RK4 step
(exact) with the state on the step's Hermite cubic, for the PMP extremal on solve_bvp's own
cubic interpolant (its cost is collocation's Simpson rule on the same interpolant). The
report's 13.2 / 42.9 are the trapezoid rule on the 201 held samples, which the JSON keeps
under ``control_effort_trapezoid`` for the comparison.

Sources: seed report (docs/reference/seed-report.txt), Section VII; seed-notes.md, Part IV.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from crosscheck.certificate import certify
from indirect.collocation import CollocationResult, solve_collocation
from indirect.collocation_options import CollocationOptions
from indirect.pmp import PMPSystem
from indirect.riccati import RiccatiResult, simulate_closed_loop, solve_riccati
from lander.studies import StudyResult, Table, failure
from lander.studies._quadrature import (
    extremal_integral,
    held_cost,
    held_integral,
    quadratic_form,
)
from ocp import seed
from ocp.evaluation import integrate
from ocp.trajectory import Trajectory

__all__ = ["PART", "TITLE", "REPORT", "run", "compute", "result", "Scenario", "Part4Data"]

PART = "part4"
TITLE = "Part IV - nonlinear optimal control near hover"

# Source: seed report, Section VII ("Analysis" and "Validation"): control effort J_u of the
# three scenarios, total-cost reduction of PMP versus scenario 2, H(tf), its drift, the LQR
# law's H drift on the nonlinear plant, the converged mesh and its interior RMS defect.
REPORT: dict[str, Any] = {
    "effort_lqr_linear": 13.2,
    "effort_lqr_nonlinear": 42.9,
    "effort_pmp": 39.4,
    "total_cost_reduction": 0.41,
    "hamiltonian": 34.7,
    "hamiltonian_drift": 1.4e-9,
    "hamiltonian_drift_lqr_nonlinear": "O(1e2)",
    "mesh_nodes": 219,
    "max_residual": 9.7e-7,
    "boundary_residual": 1.8e-15,
    # Source: seed report, Section VII, "Analysis": "PMP recovers 39.4 (~8% savings)", the
    # effort saving at the nominal initial pitch.
    "pitch_saving_nominal": 0.08,
}
# Source: seed-notes.md, Part IV: 201 uniform nodes over tf = 4 s, collocation tol 1e-6.
NODES = 201
TOL = 1e-6
# Effort versus initial pitch: theta0 = scale * 0.12 rad (the report's Fig. 26 axis is a
# scaled initial pitch; its exact scales are not printed, these span 0.25x-3x).
PITCH_SCALES = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)

LINEARIZATIONS = ("published", "derived")


@dataclass
class Scenario:
    """One flown scenario: its trajectory (with costate), effort, total cost and H(t).

    ``effort_trapezoid`` is the trapezoid rule on the samples (the report's rule).
    """

    name: str
    trajectory: Trajectory
    effort: float
    total_cost: float
    hamiltonian: np.ndarray
    effort_trapezoid: float = float("nan")


@dataclass
class Part4Data:
    """Everything the tables, figures and JSON of Part IV are made from."""

    lqr_linear: dict[str, Scenario]
    lqr_nonlinear: dict[str, Scenario]
    pmp: Scenario
    pmp_result: CollocationResult
    pmp_from_derived: CollocationResult
    pitch: dict
    certificates: dict
    continuous_effort: dict
    failures: list


def _lq_problem(linearization: str, x0, tf: float):
    """The LQ design problem of scenario 1 for one linearization (weights: preset balanced).

    The derived plant keeps its drift, the hover burn -alpha m0 g: hover is not an equilibrium.
    """
    return seed.regulation_problem(
        trim="hover", linearization=linearization, initial_state=x0, tf=tf,
        drift=linearization == "derived",
    )  # fmt: skip


def _trapezoid_effort(traj: Trajectory, R: np.ndarray) -> float:
    """The report's rule: the trapezoid on the samples (second order, and for a held control
    not the flown one's integral)."""
    return integrate(traj.t, np.einsum("it,ij,jt->t", traj.u, R, traj.u))


def _held_scenario(name, problem, traj, R, hamiltonian) -> Scenario:
    """A flight with the control held over each step: effort and cost of what was flown."""
    return Scenario(
        name,
        traj,
        held_integral(problem, traj, quadratic_form(problem, R)),
        held_cost(problem, traj),
        hamiltonian,
        _trapezoid_effort(traj, R),
    )


def _extremal_effort(problem, traj, R) -> float:
    return extremal_integral(problem, traj, quadratic_form(problem, R))


def _lqr_scenarios(nonlinear, linearization, x0, grid):
    """Scenarios 1 and 2 for one linearization (and the Riccati result for the warm start)."""
    lq = _lq_problem(linearization, x0, grid[-1])
    ric: RiccatiResult = solve_riccati(lq, t_grid=grid)
    R = nonlinear.quadratic_weights.R
    lin = ric.trajectory
    H_lin = PMPSystem(lq).hamiltonian_along(lin.t, lin.x, lin.costate, lin.u)
    s1 = _held_scenario("LQR, linear plant", lq, lin, R, H_lin)
    nl_problem = nonlinear.with_initial_state(x0)
    nl, _ = simulate_closed_loop(nl_problem, ric.sweep.control, grid, costate=ric.sweep.costate)
    H_nl = PMPSystem(nl_problem).hamiltonian_along(nl.t, nl.x, nl.costate, nl.u)
    s2 = _held_scenario("LQR, nonlinear plant", nl_problem, nl, R, H_nl)
    return ric, s1, s2


def _pmp_scenario(problem, result, R) -> Scenario:
    traj = result.trajectory
    return Scenario(
        "PMP (collocation)",
        traj,
        _extremal_effort(problem, traj, R),
        result.cost,
        result.hamiltonian,
        _trapezoid_effort(traj, R),
    )


def compute(progress: Callable[[str], None] = lambda s: None) -> Part4Data:
    """Run the three scenarios (both linearizations) and the initial-pitch sweep."""
    nonlinear = seed.nonlinear_hover_problem()
    x0, tf = seed.NONLINEAR_X0, seed.NONLINEAR_HORIZON
    grid = np.linspace(0.0, tf, NODES)
    weights = nonlinear.quadratic_weights
    assert weights is not None  # the seed problem's cost is the quadratic form of its weights
    R = weights.R
    options = CollocationOptions(tol=TOL)
    lin, nl, ric = {}, {}, {}
    for name in LINEARIZATIONS:
        progress(f"part4: LQR scenarios on the {name} linearization")
        ric[name], lin[name], nl[name] = _lqr_scenarios(nonlinear, name, x0, grid)
    progress("part4: nonlinear PMP by collocation (warm start: published LQR, costate 2 S x)")
    pmp_res = solve_collocation(nonlinear, options=options, guess=ric["published"])
    pmp_derived = solve_collocation(nonlinear, options=options, guess=ric["derived"])
    failures = failure("nonlinear PMP (collocation, published LQR warm start)", pmp_res)
    failures += failure("nonlinear PMP (collocation, derived LQR warm start)", pmp_derived)
    # the continuous LQ optimum (no held control), for the table's note on the report's rule
    continuous = {}
    for name in LINEARIZATIONS:
        lq = _lq_problem(name, x0, tf)
        cont = solve_riccati(lq, t_grid=grid, hold=False)
        continuous[name] = _extremal_effort(lq, cont.trajectory, R)

    progress("part4: effort versus initial pitch")
    pitch: dict[str, list] = {"scale": [], "theta0": [], "pmp": [], "status": []}
    pitch.update({f"lqr_nonlinear_{n}": [] for n in LINEARIZATIONS})
    warm = None
    for scale in PITCH_SCALES:
        x0s = np.array(x0, dtype=float)
        x0s[4] = scale * x0[4]
        efforts = {}
        for name in LINEARIZATIONS:
            r, _, s2 = _lqr_scenarios(nonlinear, name, x0s, grid)
            efforts[name] = s2.effort
            if name == "published":
                warm_lqr = r
        prob = nonlinear.with_initial_state(x0s)
        res = solve_collocation(prob, options=options, guess=warm_lqr)
        if not res.success and warm is not None:  # continuation in theta0 from the last one
            res = solve_collocation(prob, options=options, guess=warm)
        failures += failure(f"nonlinear PMP at theta0 = {x0s[4]:.4g} rad", res)
        pitch["status"].append(res.status.name)
        if res.success:
            warm = res.trajectory
        pitch["scale"].append(scale)
        pitch["theta0"].append(float(x0s[4]))
        pitch["pmp"].append(_extremal_effort(prob, res.trajectory, R) if res.success else None)
        for name in LINEARIZATIONS:
            pitch[f"lqr_nonlinear_{name}"].append(efforts[name])
    progress("part4: PMP certificates (collocation extremal, LQR laws on the nonlinear plant)")
    # The collocation result carries its accuracy (solve_bvp's residual); the LQR rollouts
    # are judged by the same record (their costate 2 (S x + v) is not an extremal's, which is
    # the point).
    certificates = {
        "pmp": certify(nonlinear, pmp_res, method="collocation"),
        **{
            f"lqr_nonlinear_{name}": certify(
                nonlinear, nl[name].trajectory, accuracy=pmp_res.accuracy,
                method=f"LQR ({name})",
            )
            for name in LINEARIZATIONS
        },
    }  # fmt: skip
    return Part4Data(
        continuous_effort=continuous,
        failures=failures,
        certificates=certificates,
        lqr_linear=lin,
        lqr_nonlinear=nl,
        pmp=_pmp_scenario(nonlinear, pmp_res, R),
        pmp_result=pmp_res,
        pmp_from_derived=pmp_derived,
        pitch=pitch,
    )


def json_data(d: Part4Data) -> dict:
    """The ``--json`` payload under ``"part4"`` (keys fixed by issue 3)."""

    def both(attr):
        return {
            "lqr_linear": getattr(d.lqr_linear["published"], attr),
            "lqr_nonlinear": getattr(d.lqr_nonlinear["published"], attr),
            "lqr_linear_derived": getattr(d.lqr_linear["derived"], attr),
            "lqr_nonlinear_derived": getattr(d.lqr_nonlinear["derived"], attr),
            "pmp": getattr(d.pmp, attr),
        }

    res = d.pmp_result
    return {
        "control_effort": {k: float(v) for k, v in both("effort").items()},
        "control_effort_trapezoid": {k: float(v) for k, v in both("effort_trapezoid").items()},
        "total_cost": {k: float(v) for k, v in both("total_cost").items()},
        "hamiltonian": float(np.mean(res.hamiltonian)),
        "hamiltonian_drift": float(res.hamiltonian_drift),
        "mesh_nodes": int(res.mesh_nodes),
    }


ERRATUM = (
    "As published: the report's printed hover A has +g at (v_x, theta) (the EOM give -g) and "
    "its linear plant omits the hover burn dm/dt = -alpha m0 g; derived: both from the EOM "
    "by AD, with the LQ-optimal affine law for the drift (docs/reference/seed-notes.md)."
)


def tables(d: Part4Data) -> list[Table]:
    """The four Part IV tables: effort and J, the collocation certificate, the PMP conditions
    on each nonlinear-plant solution, and the pitch sweep."""
    return [_effort_table(d), _collocation_table(d), _certificate_table(d), _pitch_table(d)]


def _effort_table(d: Part4Data) -> Table:
    """Effort and total cost of each law on each plant (both linearizations)."""
    pub, der = "published", "derived"
    lin, nl, pmp = d.lqr_linear, d.lqr_nonlinear, d.pmp
    cut = {k: 1 - pmp.total_cost / nl[k].total_cost for k in (pub, der)}
    return Table(
        "Part IV: control effort integral u^T R u dt and total cost J",
        ["quantity", "report", "ours (as published)", "ours (derived by AD)"],
        [
            [
                "effort, LQR on linear plant",
                REPORT["effort_lqr_linear"],
                lin[pub].effort,
                lin[der].effort,
            ],
            [
                "effort, LQR on nonlinear plant",
                REPORT["effort_lqr_nonlinear"],
                nl[pub].effort,
                nl[der].effort,
            ],
            ["effort, nonlinear PMP", REPORT["effort_pmp"], pmp.effort, pmp.effort],
            [
                "effort, LQR on linear plant (trapezoid on the samples)",
                REPORT["effort_lqr_linear"],
                lin[pub].effort_trapezoid,
                lin[der].effort_trapezoid,
            ],
            [
                "effort, LQR on nonlinear plant (trapezoid on the samples)",
                REPORT["effort_lqr_nonlinear"],
                nl[pub].effort_trapezoid,
                nl[der].effort_trapezoid,
            ],
            [
                "effort, nonlinear PMP (trapezoid on the mesh)",
                REPORT["effort_pmp"],
                pmp.effort_trapezoid,
                pmp.effort_trapezoid,
            ],
            ["total J, LQR on linear plant", "-", lin[pub].total_cost, lin[der].total_cost],
            ["total J, LQR on nonlinear plant", "-", nl[pub].total_cost, nl[der].total_cost],
            ["total J, nonlinear PMP", "-", pmp.total_cost, pmp.total_cost],
            [
                "total J cut, PMP vs LQR on nonlinear plant",
                f"{100 * REPORT['total_cost_reduction']:.0f} %",
                f"{100 * cut[pub]:.1f} %",
                f"{100 * cut[der]:.1f} %",
            ],
        ],
        notes=[
            ERRATUM,
            "The PMP extremal is the same for both columns (it solves the nonlinear problem); "
            "warm-started from either LQR it converges to the same cost "
            f"({d.pmp_result.cost:.6f} vs {d.pmp_from_derived.cost:.6f}).",
            "With the derived linearization the LQR law is within "
            f"{100 * cut[der]:.1f} % of the nonlinear optimum: the report's "
            f"{100 * REPORT['total_cost_reduction']:.0f} % is mostly the "
            "sign error and the omitted burn, not nonlinearity.",
            "Effort and J are integrated as accurately as each solution: the LQR flights hold "
            f"the control over each of the {lin[pub].trajectory.t.size - 1} RK4 steps, so their "
            "effort is the sum of h u_k^T R u_k exactly; the report's "
            f"{REPORT['effort_lqr_linear']:g} and {REPORT['effort_lqr_nonlinear']:g} are the "
            f"trapezoid rule on the held samples ({lin[pub].effort_trapezoid:.4g}, "
            f"{nl[pub].effort_trapezoid:.4g}), neither the flown effort ({lin[pub].effort:.4g}, "
            f"{nl[pub].effort:.4g}) nor the continuous LQ optimum's "
            f"({d.continuous_effort[pub]:.4g} on the linear plant, as published).",
        ],
    )


def _collocation_table(d: Part4Data) -> Table:
    """The collocation solution's H, mesh and residuals beside the report's."""
    pub, der = "published", "derived"
    nl = d.lqr_nonlinear
    res = d.pmp_result
    drift_nl = {k: float(np.ptp(nl[k].hamiltonian)) for k in (pub, der)}
    return Table(
        "Part IV: PMP certificate of the collocation solution",
        ["quantity", "report", "ours"],
        [
            ["status", "converged", res.status.name],
            ["H along the extremal (mean)", REPORT["hamiltonian"], float(np.mean(res.hamiltonian))],
            ["H drift max - min", REPORT["hamiltonian_drift"], res.hamiltonian_drift],
            [
                "H drift, LQR law on nonlinear plant (published)",
                REPORT["hamiltonian_drift_lqr_nonlinear"],
                drift_nl[pub],
            ],
            ["H drift, LQR law on nonlinear plant (derived)", "-", drift_nl[der]],
            ["mesh nodes (warm start: published LQR)", REPORT["mesh_nodes"], res.mesh_nodes],
            ["mesh nodes (warm start: derived LQR)", "-", d.pmp_from_derived.mesh_nodes],
            ["max interval RMS residual", REPORT["max_residual"], res.max_residual],
            ["max boundary residual", REPORT["boundary_residual"], res.bc_residual],
        ],
        notes=[
            "Drift is max - min of H on the final mesh; boundary residual is the largest of "
            "|x(0) - x0| and |p(tf) - 2 Qf x(tf)| as solve_bvp's iterate satisfies them (the "
            f"report's {REPORT['boundary_residual']:.2g} is round-off of the same conditions).",
            "The report prints the LQR law's H drift on the nonlinear plant as "
            f"{REPORT['hamiltonian_drift_lqr_nonlinear']}.",
        ],
    )


def _certificate_table(d: Part4Data) -> Table:
    """Each PMP condition on the PMP and the two LQR nonlinear-plant solutions."""
    certs = d.certificates
    names = [c.name for c in certs["pmp"].checks]
    cert_rows = []
    for name in names:
        row = [name]
        for key in ("pmp", "lqr_nonlinear_published", "lqr_nonlinear_derived"):
            c = certs[key].check(name)
            row += [c.value, "pass" if c.passed else "FAIL"]
        row.append(certs["pmp"].check(name).tolerance)
        cert_rows.append(row)
    return Table(
        "Part IV: PMP necessary conditions checked on each nonlinear-plant solution",
        ["condition", "PMP", "", "LQR nonlin (published)", "", "LQR nonlin (derived)", "",
         "tolerance (PMP)"],
        cert_rows,
        notes=[
            "crosscheck.certificate: relative residuals, tolerances derived from each method's "
            "order and the solver tolerance. The report: the LQR law's drifting H is 'a direct, "
            "quantitative certificate that the linear law is not an extremal'.",
        ],
    )  # fmt: skip


def _pitch_table(d: Part4Data) -> Table:
    """Control effort against the initial pitch, PMP against both LQR laws."""
    p = d.pitch
    rows = []
    for k, s in enumerate(p["scale"]):
        e_pmp = p["pmp"][k]
        e_pub = p["lqr_nonlinear_published"][k]
        saving = "-" if e_pmp is None else f"{100 * (1 - e_pmp / e_pub):.1f} %"
        rows.append(
            [
                s,
                p["theta0"][k],
                e_pub,
                p["lqr_nonlinear_derived"][k],
                "-" if e_pmp is None else e_pmp,
                saving,
                p["status"][k],
            ]
        )
    return Table(
        f"Part IV: control effort versus initial pitch theta0 = scale x "
        f"{seed.NONLINEAR_X0[4]:g} rad",
        [
            "scale",
            "theta0 [rad]",
            "LQR nonlin (published)",
            "LQR nonlin (derived)",
            "PMP",
            "PMP saving vs published",
            "PMP status",
        ],
        rows,
        notes=[
            "Report (Fig. 26): the PMP advantage grows with initial pitch; "
            f"~{100 * REPORT['pitch_saving_nominal']:.0f} % at scale 1.",
            "PMP minimises the total cost J, not the effort alone: against the derived LQR law "
            "its effort is higher at small pitch while its J is lower (see the first table).",
        ],
    )


def run(out=None, progress: Callable[[str], None] = lambda s: None) -> StudyResult:
    """Run Part IV; with an `OutputDir` write its six figures."""
    return result(compute(progress), out, progress)


def result(d: Part4Data, out=None, progress: Callable[[str], None] = lambda s: None):
    """The `StudyResult` of computed data ``d`` (figures written when ``out`` is given)."""
    figures = []
    if out is not None:
        # lazy: matplotlib, only when figures are written
        from lander.studies._part4_plots import make_figures

        progress("part4: figures")
        figures = make_figures(d, out, REPORT)
    return StudyResult(PART, TITLE, json_data(d), tables(d), figures, failures=d.failures)
