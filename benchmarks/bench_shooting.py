"""Shooting benchmarks.

``shooting-vs-seed``: Phase A of the seed report (minimum-time ascent, v_z,sky = 0) from 12
seeded starts, our `solve_shooting` (switching times as integration events, exact sensitivities,
damped Newton abandoning stalled starts, one smoothing stage eps = 0.01 integrated by CVODES)
against the report's approach implemented here and only here: ``solve_ivp`` RK45 with
``np.sign`` of the switching function inside the right-hand side and
`scipy.optimize.least_squares` with its default finite- difference Jacobian, on the report's 8
unknowns ``[p(0); t1]`` and 8 residuals (6 rendezvous states, ``p_m(t1) = 0``, ``H(t1) = 0``),
converged when ``||res||_inf < 1e-5`` (seed report, Section VI, "Implementation").

ratio = baseline_time / subject_time (how many times faster ours is), target ">= 10". Ours is
built once (`ShootingSolver`, design.md section 7: build once, solve many) and timed on the
solve; ``ratio_including_build`` charges the one-off build (``build_s``, the constructor) to a
single solve as well.
Both get the same 12 starts: ``lam(0) ~ N(0, 1)`` scaled by c > 0 so that H(0) = 0 (for
L = 1 and a bang-bang law, ``c = -1 / lam^T f(x0, u*)``; a positive scale keeps every
switching-function sign) and ``t1 ~ U(0.3, 5)``; seed 0. The baseline integrates with
rtol = 1e-8, atol = 1e-10 (looser tolerances make its finite-difference Jacobian useless at
the 1e-5 residual level). Starts converged are reported for both.
"""

from __future__ import annotations

import time

import numpy as np
from _harness import Benchmark
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

from indirect import PMPSystem, ShootingOptions, ShootingSolver
from ocp.models.planar import IU
from ocp.seed import ascent_problem, seed_plant

N_STARTS = 12
SEED = 0
VZ_SKY = 0.0
TOL = 1e-5  # Source: seed report, Section VI: residuals driven below 1e-5.
T1_BOUNDS = (0.3, 5.0)  # Source: seed report, Section VI: t1 in [0.3, 5] s.


def _starts():
    prob = ascent_problem(VZ_SKY)
    pmp = PMPSystem(prob, singular_controls={int(IU.tau): 0.0})
    rng = np.random.default_rng(SEED)
    lam0s = rng.normal(0.0, 1.0, (N_STARTS, prob.n_x))
    t1s = rng.uniform(*T1_BOUNDS, N_STARTS)
    for i, lam in enumerate(lam0s):
        z = np.concatenate([prob.initial_state, lam])
        lam_f = float(pmp.hamiltonian(0.0, z, prob.parameter_values)) - 1.0  # lam^T f(x0, u*)
        if lam_f < 0:
            lam0s[i] = lam * (-1.0 / lam_f)
    return prob, lam0s, t1s


def _report_approach(lam0s, t1s):
    """The seed report's Phase A solver: sign() in an RK45 RHS, FD Jacobian, 8 unknowns."""
    A, B, _ = seed_plant("hover", "published").at(0.0)
    prob = ascent_problem(VZ_SKY)
    lo, hi = prob.control_lower, prob.control_upper
    x_sky = np.array([0.0, 8.0, 0.0, VZ_SKY, 0.0, 0.0])

    def law(p):
        u = np.where(np.sign(B.T @ p) < 0, hi, lo)
        u[IU.tau] = 0.0  # singular torque held at 0, as in the report
        return u

    def rhs(t, y):
        x, p = y[:7], y[7:]
        return np.concatenate([A @ x + B @ law(p), -A.T @ p])

    def residual(Z):
        sol = solve_ivp(
            rhs, (0.0, Z[7]), np.concatenate([np.zeros(7), Z[:7]]), rtol=1e-8, atol=1e-10
        )
        x, p = sol.y[:7, -1], sol.y[7:, -1]
        H = 1.0 + p @ (A @ x + B @ law(p))
        return np.concatenate([x[:6] - x_sky, [p[6]], [H]])

    lb = np.r_[-np.inf * np.ones(7), T1_BOUNDS[0]]
    ub = np.r_[np.inf * np.ones(7), T1_BOUNDS[1]]
    converged = 0
    for lam, t1 in zip(lam0s, t1s):
        sol = least_squares(residual, np.r_[lam, t1], bounds=(lb, ub))
        converged += int(np.max(np.abs(sol.fun)) < TOL)
    return converged


def _solver(prob):
    options = ShootingOptions(homotopy=(0.01,), stall_iterations=10, integrator="cvodes")
    return ShootingSolver(prob, options=options, singular_controls={int(IU.tau): 0.0})


def _ours(solver, lam0s, t1s):
    res = solver.solve(initial_costate=lam0s, tf=t1s)
    return sum(s.residual_norm < TOL for s in res.starts)


def _shooting_vs_seed() -> Benchmark:
    prob, lam0s, t1s = _starts()
    t0 = time.perf_counter()
    solver = _solver(prob)  # build once (design.md section 7) ...
    build_s = time.perf_counter() - t0
    _ours(solver, lam0s, t1s)  # ... and warm up the lazily built integrators

    def measure():
        t0 = time.perf_counter()
        n_ours = _ours(solver, lam0s, t1s)
        t_ours = time.perf_counter() - t0
        t0 = time.perf_counter()
        n_base = _report_approach(lam0s, t1s)
        t_base = time.perf_counter() - t0
        return {
            "ratio": t_base / t_ours,
            "subject_s": t_ours,
            "baseline_s": t_base,
            "ratio_including_build": t_base / (t_ours + build_s),
            "starts_converged_ours": n_ours,
            "starts_converged_report_approach": n_base,
            "starts": N_STARTS,
        }

    return Benchmark(
        target=">= 10",
        measure=measure,
        repeats=5,
        warmup=0,
        info={
            "ratio_meaning": "report's approach time / ours (x faster), solve only",
            "build_s": build_s,
        },
    )


BENCHMARKS = {"shooting-vs-seed": _shooting_vs_seed}
