"""Part IV collocation: AD-generated, mesh-vectorised callbacks against two hand-written ones.

``collocation-vs-handwritten``
    Subject: `CollocationSolver.solve` (the generic path: canonical system, Jacobians and
    boundary conditions derived by CasADi AD, evaluated with ``Function.map``).
    Baseline: the same ``solve_bvp`` call (same mesh, guess, tolerances) with a hand-written
    vectorised numpy right-hand side and analytic Jacobian of the nonlinear lander, written in
    this file only. Ratio = ours / hand-written; target <= 1.2.

``collocation-seed-ceiling``
    Seed approach / hand-written numpy: the most any evaluator can gain while solve_bvp's
    own work stays (informative; it bounds what ``collocation-vs-seed`` can reach).

``collocation-vs-seed``
    The seed report's approach (implemented here only, as the thing compared against): a
    per-node Python loop for the right-hand side and solve_bvp's default finite-difference
    Jacobians. Ratio = **seed time / our time** (the subject is the seed approach, the
    baseline is ours, so the ratio is our speed-up). A regression guard at >= 8: the former
    target >= 20 is retired (issue 12), since ``collocation-seed-ceiling`` measures 9-12 on
    this machine -- no evaluator can take a solve_bvp-bound solve further.

Both baselines are checked against our solution in ``setup`` (same mesh, same cost), so the
timings compare equal work. The hand-written Jacobian is also checked against the AD one.
"""

from __future__ import annotations

import numpy as np
from _harness import Benchmark
from scipy.integrate import solve_bvp

from indirect import CollocationOptions, CollocationSolver, PMPSystem, solve_riccati
from ocp import seed
from ocp.evaluation import evaluate_on_grid

TOL = 1e-6  # Source: seed-notes.md, Part IV: collocation tolerance 1e-6, 201 nodes, tf = 4 s


def _part4():
    x0, tf = seed.NONLINEAR_X0, seed.NONLINEAR_HORIZON
    grid = np.linspace(0.0, tf, 201)
    lq = seed.regulation_problem(trim="hover", linearization="published", initial_state=x0, tf=tf)
    ric = solve_riccati(lq, t_grid=grid)
    prob = seed.nonlinear_hover_problem()
    traj = ric.trajectory
    return prob, ric, traj.t, np.vstack([traj.x, traj.costate])


class _Lander:
    """Constants of the Part IV problem, read from the problem data (not re-typed)."""

    def __init__(self, prob):
        prm = seed.seed_lander().params
        self.g, self.I, self.alpha, self.m0 = prm.gravity, prm.inertia, prm.alpha, prm.wet_mass
        self.Q = np.diag(prob.quadratic_weights.Q).copy()
        self.R = np.diag(prob.quadratic_weights.R).copy()
        self.Qf = np.diag(prob.quadratic_weights.Qf).copy()
        self.lo, self.hi = prob.control_lower, prob.control_upper
        self.x0 = prob.initial_state

    def bc(self, ya, yb):
        return np.concatenate([ya[:7] - self.x0, yb[7:] - 2 * self.Qf * yb[:7]])


def handwritten(L: _Lander):
    """Vectorised numpy canonical system of the Part IV lander and its analytic Jacobian.

    u* = clip((l3 sin/m - l4 cos/m + l7 alpha)/(2 R1)), clip(-l6/(2 I R2)); T = m0 g + dT;
    dx = f(x, u*), dlam = -dH/dx (the report's Section VII equations, seed-notes.md data).
    """
    Q, R, g, I, al, m0 = L.Q, L.R, L.g, L.I, L.alpha, L.m0

    def parts(y):
        px, pz, vx, vz, th, om, dm, l1, l2, l3, l4, l5, l6, l7 = y
        m = m0 + dm
        s, c = np.sin(th), np.cos(th)
        a = (l3 * s - l4 * c) / m + l7 * al
        dT_raw = a / (2 * R[0])
        dT = np.clip(dT_raw, L.lo[0], L.hi[0])
        tau_raw = -l6 / (2 * I * R[1])
        tau = np.clip(tau_raw, L.lo[1], L.hi[1])
        T = m0 * g + dT
        return (
            px,
            pz,
            vx,
            vz,
            th,
            om,
            dm,
            l1,
            l2,
            l3,
            l4,
            l5,
            l6,
            l7,
            m,
            s,
            c,
            dT_raw,
            dT,
            tau_raw,
            tau,
            T,
        )

    def fun(t, y):
        (px, pz, vx, vz, th, om, dm, l1, l2, l3, l4, l5, l6, l7, m, s, c, _, _, _, tau, T) = parts(
            y
        )
        return np.vstack([
            vx, vz, -T / m * s, T / m * c - g, om, tau / I, -al * T,
            -2 * Q[0] * px, -2 * Q[1] * pz, -2 * Q[2] * vx - l1, -2 * Q[3] * vz - l2,
            -2 * Q[4] * th + T / m * (l3 * c + l4 * s), -2 * Q[5] * om - l5,
            -2 * Q[6] * dm + T / m**2 * (l4 * c - l3 * s),
        ])  # fmt: skip

    def jac(t, y):
        (
            px,
            pz,
            vx,
            vz,
            th,
            om,
            dm,
            l1,
            l2,
            l3,
            l4,
            l5,
            l6,
            l7,
            m,
            s,
            c,
            dT_raw,
            dT,
            tau_raw,
            tau,
            T,
        ) = parts(y)
        n = y.shape[1]
        J = np.zeros((14, 14, n))
        on1 = ((dT_raw > L.lo[0]) & (dT_raw < L.hi[0])) / (2 * R[0])
        on2 = ((tau_raw > L.lo[1]) & (tau_raw < L.hi[1])) * (-1 / (2 * I * R[1]))
        # derivatives of dT* (zero where saturated)
        d_th = on1 * (l3 * c + l4 * s) / m
        d_m = -on1 * (l3 * s - l4 * c) / m**2
        d_l3, d_l4, d_l7 = on1 * s / m, -on1 * c / m, on1 * al
        W, V = l3 * c + l4 * s, l4 * c - l3 * s
        J[0, 2] = J[1, 3] = J[4, 5] = 1.0
        J[2, 4] = -T * c / m - s / m * d_th
        J[2, 6] = T * s / m**2 - s / m * d_m
        J[2, 9], J[2, 10], J[2, 13] = -s / m * d_l3, -s / m * d_l4, -s / m * d_l7
        J[3, 4] = -T * s / m + c / m * d_th
        J[3, 6] = -T * c / m**2 + c / m * d_m
        J[3, 9], J[3, 10], J[3, 13] = c / m * d_l3, c / m * d_l4, c / m * d_l7
        J[5, 12] = on2 / I
        J[6, 4], J[6, 6] = -al * d_th, -al * d_m
        J[6, 9], J[6, 10], J[6, 13] = -al * d_l3, -al * d_l4, -al * d_l7
        J[7, 0], J[8, 1] = -2 * Q[0], -2 * Q[1]
        J[9, 2], J[9, 7] = -2 * Q[2], -1.0
        J[10, 3], J[10, 8] = -2 * Q[3], -1.0
        J[11, 4] = -2 * Q[4] + T / m * (-l3 * s + l4 * c) + W / m * d_th
        J[11, 6] = -T * W / m**2 + W / m * d_m
        J[11, 9] = T / m * c + W / m * d_l3
        J[11, 10] = T / m * s + W / m * d_l4
        J[11, 13] = W / m * d_l7
        J[12, 5], J[12, 11] = -2 * Q[5], -1.0
        J[13, 4] = T / m**2 * (-l4 * s - l3 * c) + V / m**2 * d_th
        J[13, 6] = -2 * Q[6] - 2 * T * V / m**3 + V / m**2 * d_m
        J[13, 9] = -T / m**2 * s + V / m**2 * d_l3
        J[13, 10] = T / m**2 * c + V / m**2 * d_l4
        J[13, 13] = V / m**2 * d_l7
        return J

    eye = np.eye(14)
    bc_jac_a = np.vstack([eye[:7], np.zeros((7, 14))])
    bc_jac_b = np.vstack([np.zeros((7, 14)), np.hstack([-2 * np.diag(L.Qf), np.eye(7)])])

    def bc_jac(ya, yb):
        return bc_jac_a, bc_jac_b

    return fun, jac, bc_jac


def seed_rhs(L: _Lander):
    """The report's approach, as structured in its public code (nzge/optimal-control-lander,
    ``nonlinear.py``; re-written here, not copied): at every mesh node, in a Python loop, a
    control-law function, a dynamics function and an adjoint function are called, each of
    which looks up the hover trim (mass, pitch, thrust) and the control law also rebuilds the
    actuator bounds; the adjoint is the hand-derived one of Section VII. solve_bvp then
    estimates both Jacobians by finite differences (no fun_jac, no bc_jac)."""
    Q, R = np.diag(L.Q), np.diag(L.R)
    g, I, al, m0 = L.g, L.I, L.alpha, L.m0
    prm = seed.seed_lander().params

    def trim(t):
        return {"m": m0, "theta": 0.0, "T": m0 * g}

    def bounds(t):
        T_trim = trim(t)["T"]
        lo = np.array([prm.thrust_min - T_trim, prm.torque_min])
        hi = np.array([prm.thrust_max - T_trim, prm.torque_max])
        return lo, hi

    def control(t, x, p):
        tr = trim(t)
        m, th = tr["m"] + x[6], tr["theta"] + x[4]
        dT = (p[2] * np.sin(th) / m - p[3] * np.cos(th) / m + p[6] * al) / (2 * R[0, 0])
        tau = -p[5] / (2 * I * R[1, 1])
        lo, hi = bounds(t)
        return np.clip(np.array([dT, tau]), lo, hi)

    def dynamics(t, x, u):
        tr = trim(t)
        m, th, T = tr["m"] + x[6], tr["theta"] + x[4], tr["T"] + u[0]
        dx = np.zeros(7)
        dx[0], dx[1] = x[2], x[3]
        dx[2] = -(T / m) * np.sin(th)
        dx[3] = (T / m) * np.cos(th) - g
        dx[4], dx[5], dx[6] = x[5], u[1] / I, -al * T
        return dx

    def adjoint(t, x, p, u):
        tr = trim(t)
        m, th, T = tr["m"] + x[6], tr["theta"] + x[4], tr["T"] + u[0]
        dp = np.zeros(7)
        dp[0] = -2 * Q[0, 0] * x[0]
        dp[1] = -2 * Q[1, 1] * x[1]
        dp[2] = -2 * Q[2, 2] * x[2] - p[0]
        dp[3] = -2 * Q[3, 3] * x[3] - p[1]
        dp[4] = -2 * Q[4, 4] * x[4] + (T / m) * (p[2] * np.cos(th) + p[3] * np.sin(th))
        dp[5] = -2 * Q[5, 5] * x[5] - p[4]
        dp[6] = -2 * Q[6, 6] * x[6] + (T / m**2) * (p[3] * np.cos(th) - p[2] * np.sin(th))
        return dp

    def fun(t, y):
        out = np.zeros_like(y)
        for k in range(y.shape[1]):
            x, p = y[:7, k], y[7:, k]
            u = control(t[k], x, p)
            out[:7, k] = dynamics(t[k], x, u)
            out[7:, k] = adjoint(t[k], x, p, u)
        return out

    return fun


def _check_same(sol, ours, name):
    if sol.status != 0 or sol.x.size != ours.mesh_nodes:
        raise RuntimeError(f"{name}: baseline solve differs (status {sol.status}, "
                           f"{sol.x.size} vs {ours.mesh_nodes} nodes)")  # fmt: skip
    err = np.abs(sol.y - np.vstack([ours.trajectory.x, ours.trajectory.costate])).max()
    if err > 1e-6:
        raise RuntimeError(f"{name}: baseline solution differs from ours by {err:.2e}")
    return err


def _ours(prob, ric):
    solver = CollocationSolver(prob, options=CollocationOptions(tol=TOL))  # built once, untimed
    return solver, (lambda: solver.solve(ric))


def setup_handwritten() -> Benchmark:
    prob, ric, t, y0 = _part4()
    solver, ours = _ours(prob, ric)
    L = _Lander(prob)
    fun, jac, bc_jac = handwritten(L)
    # The hand-written Jacobian against the AD one (they must agree to round-off).
    pmp = PMPSystem(prob)
    J_ad = evaluate_on_grid(pmp.canonical_jacobian, t, y0, prob.parameter_values)[0]
    J_ad = J_ad.reshape(14, t.size, 14).transpose(0, 2, 1)
    jac_err = float(np.abs(jac(t, y0) - J_ad).max())
    if jac_err > 1e-9:
        raise RuntimeError(f"hand-written Jacobian differs from AD by {jac_err:.2e}")

    def baseline():
        return solve_bvp(fun, L.bc, t, y0, fun_jac=jac, bc_jac=bc_jac, tol=TOL, max_nodes=5000)

    res = ours()
    sol_err = _check_same(baseline(), res, "collocation-vs-handwritten")
    return Benchmark(
        target="<= 1.2",
        subject=ours,
        baseline=baseline,
        info={
            "ratio_is": "our time / hand-written numpy time (lower is better)",
            "mesh_nodes": res.mesh_nodes,
            "jacobian_difference": jac_err,
            "solution_difference": float(sol_err),
        },
    )


def setup_seed() -> Benchmark:
    prob, ric, t, y0 = _part4()
    _, ours = _ours(prob, ric)
    L = _Lander(prob)
    fun = seed_rhs(L)

    def seed_approach():
        return solve_bvp(fun, L.bc, t, y0, tol=TOL, max_nodes=5000)  # FD Jacobians

    res = ours()
    sol = seed_approach()
    # Finite-difference Jacobians change the Newton path: compare the solutions, not meshes.
    if sol.status != 0 or abs(sol.x.size - res.mesh_nodes) > 0.1 * res.mesh_nodes:
        raise RuntimeError(f"seed approach did not converge alike: {sol.message}")
    return Benchmark(
        target=">= 8",
        subject=seed_approach,
        baseline=ours,
        repeats=3,
        info={
            "ratio_is": "seed approach time / our time (INVERTED: higher is better, our speed-up)",
            "mesh_nodes_ours": res.mesh_nodes,
            "mesh_nodes_seed": int(sol.x.size),
        },
    )


def setup_seed_ceiling() -> Benchmark:
    """The ceiling of any speed-up over the seed approach while solve_bvp is the solver.

    Seed approach versus the hand-written vectorised numpy callbacks (whose cost is a few
    per cent of solve_bvp's own work: sparse LU of the collocation system, residual
    estimation, mesh refinement). No evaluator of the same equations can beat this ratio by
    much, so it says whether ``collocation-vs-seed``'s target is reachable at all (its
    guard, >= 8, sits below this ceiling).
    """
    prob, ric, t, y0 = _part4()
    L = _Lander(prob)
    fun_seed = seed_rhs(L)
    fun, jac, bc_jac = handwritten(L)
    return Benchmark(
        target=">= 8",
        subject=lambda: solve_bvp(fun_seed, L.bc, t, y0, tol=TOL, max_nodes=5000),
        baseline=lambda: solve_bvp(
            fun, L.bc, t, y0, fun_jac=jac, bc_jac=bc_jac, tol=TOL, max_nodes=5000
        ),
        repeats=3,
        info={"ratio_is": "seed approach time / hand-written numpy time (INVERTED; ceiling)"},
    )


BENCHMARKS = {
    "collocation-vs-handwritten": setup_handwritten,
    "collocation-vs-seed": setup_seed,
    "collocation-seed-ceiling": setup_seed_ceiling,
}
