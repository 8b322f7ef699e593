"""The convex landing side of the crosscheck: costates from the SOCP duals, the PMP thrust
structure, and the same problem through the NLP and through shooting.

SOCP duals to costates. `guidance.convex` solves A&P's P4 in scaled log-mass variables
``x~ = (r / L, v / V, z - ln m_wet)``, ``z = ln m``, with objective ``J~ = -(z_N - ln m_wet)``;
``-duals["dynamics"][:, k]`` is the scaled discrete costate at node k+1 and
``-duals["initial"]`` the one at node 0 (`guidance.convex.lcvx.result`). The to_ocp problem has
states ``(r, v, m)`` and cost ``J = -m(tf) = -m_wet exp(-J~)``. Along the optimum
``V = -m_N`` and ``V~ = -(ln m_N - ln m_wet)``, so ``dV/dx = m_N dV~/dx``; undoing the scaling
(``p = p~ / D``) and the change of variables (``p_m = p_z dz/dm = p_z / m``)::

    p_r = m_N p~_r / L,    p_v = m_N p~_v / V,    p_m = m_N p~_z / m(t).

The last relation holds for the exact problem but not for P4: A&P replace the thrust bounds
``rho e^{-z}`` by Taylor expansions about a reference profile z0(t) (first order for the upper
bound, second order for the lower), so an active bound feeds the z-dual with the slope of the
approximation, off by O(z - z0) on the max-thrust arcs (a factor ~5 at t = 0 in the Mars
example) and only O((z - z0)^2) on the min-thrust arc. The trajectory is unaffected (the
relaxation is lossless), but the z-dual is not the mass costate there. `socp_costate`
therefore keeps the SOCP's p_r, p_v and rebuilds p_m from the exact adjoint equation,
``dp_m/dt = -dH/dm = p_v . T / m^2``, integrated back from its transversality value
``p_m(tf) = dphi/dm = -1``; the raw dual-based p_m is kept in ``meta["p_m_from_duals"]``.

With the glide slope. `glide_slope_multiarc` solves ``to_ocp(tf)`` indirectly with its glide
slope, an order-2 state constraint that the optimum touches (once, at about 33 s, in both Mars
examples): `crosscheck.solve_indirect_from_direct` reads the arcs off a direct solution
(thrust max/min arcs of the annulus minimiser, an `indirect.SwitchedMinimiser`; touch points and
boundary arcs of the path constraints) and `indirect.solve_multiarc` solves them exactly, the
touch's jump multiplier ``eta`` (``lam+ = lam- - eta dg/dx``) an unknown. Its fuel, costate,
switch and touch times are checked against LCVX and eta against the direct path impulses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from crosscheck.comparison import SolutionErrors
    from indirect.multiarc import MultiArcResult
    from indirect.pmp import PMPSystem
    from ocp.problem import OptimalControlProblem

import numpy as np

from crosscheck._checked import costate_of
from crosscheck.arcs import (
    certify_multiarc,
    costate_gap_by_arcs,
    jump_check,
    solve_indirect_from_direct,
)
from crosscheck.certificate import SAFETY, Check
from crosscheck.comparison import compare
from crosscheck.measure import MARGIN
from crosscheck.pipeline import MethodRun, _fmt
from indirect.landing import powered_descent_minimiser, powered_descent_switching
from indirect.multiarc import MultiArcOptions
from indirect.shooting import solve_shooting
from ocp.evaluation import evaluate_on_grid
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IX3
from ocp.trajectory import Trajectory

__all__ = [
    "socp_costate",
    "thrust_switches",
    "SMOOTHING_PATH",
    "shoot_from_socp",
    "p4_bound_restriction",
    "glide_slope_multiarc",
    "multiarc_run",
    "MULTIARC_TIME_LIMIT",
]

# Homotopy on the thrust switching function S (~1e-3 in the Mars example): each eps starts
# from the previous solution; the last is small enough that the fuel has settled (5e-4 kg
# between 1e-6 and 3e-7), while the exact bang-bang right-hand side defeats Newton's method.
SMOOTHING_PATH = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7)


def socp_costate(problem: PoweredDescentProblem, result: Any) -> Trajectory:
    """The LCVX solution with its costate in the library convention, for `to_ocp`'s states.

    Parameters
    ----------
    problem : PoweredDescentProblem
    result : guidance.convex.LcvxResult
        A solved minimum-fuel (P4) result carrying ``duals`` and ``dual_scaling``.

    Returns
    -------
    Trajectory
        The SOCP nodes, ``x`` (7, N + 1) ``[r (m), v (m/s), m (kg)]``, ``u`` (3, N + 1) thrust
        [N], and ``costate`` (7, N + 1) with ``H = L + p^T f``, ``p = dV/dx`` (``p_m`` integrated
        back from ``p_m(tf) = -1``; the value read off the duals is in
        ``meta["p_m_from_duals"]``).
    """
    tr = result.trajectory
    sc = result.dual_scaling
    D = np.array([sc["L"]] * 3 + [sc["V"]] * 3 + [1.0])
    p_scaled = np.column_stack([-np.asarray(result.duals["initial"]), -result.duals["dynamics"]])
    m = tr.x[IX3.m]
    m_N = m[-1]
    lam = m_N * p_scaled / D[:, None]
    from_duals = m_N * p_scaled[IX3.m] / m
    # dp_m/dt = p_v . T / m^2, from p_m(tf) = -1 backwards (trapezoid on the SOCP grid)
    rate = np.einsum("it,it->t", lam[IX3.v1 : IX3.v3 + 1], tr.u) / m**2
    tail = np.concatenate(
        [[0.0], np.cumsum(0.5 * np.diff(tr.t)[::-1] * (rate[1:] + rate[:-1])[::-1])]
    )
    lam[IX3.m] = -1.0 - tail[::-1]
    return Trajectory.labelled(
        tr, t=tr.t, x=tr.x, u=tr.u, costate=lam, meta={"p_m_from_duals": from_duals}
    )


def p4_bound_restriction(problem: PoweredDescentProblem, traj: Trajectory) -> float:
    """How much P4's Taylor thrust bounds restrict the exact problem along ``traj`` (relative).

    P4 replaces ``rho1 e^{-z} <= ||T||/m <= rho2 e^{-z}`` by expansions about
    ``z0(t) = ln max(m0 - alpha rho2 t, m_dry)``: with ``d = z - z0 >= 0`` the upper bound
    becomes ``rho2 e^{-z0} (1 - d)``, below the exact one by the fraction
    ``1 - e^d (1 - d) = d^2/2 + O(d^3)``, and the lower ``rho1 e^{-z0} (1 - d + d^2/2)``,
    above it by ``e^d (1 - d + d^2/2) - 1 = d^3/6 + O(d^4)`` (A&P 2007, Eq. 20-21). P4 is
    therefore a slightly different problem from `PoweredDescentProblem.to_ocp`'s: on a bang arc
    its thrust is held that fraction inside the exact annulus, a model difference that no mesh
    refinement of either side measures. Returns the largest such fraction over the nodes where
    the thrust sits on a bound (0 when none does); the comparisons of LCVX with the exact
    problem's solutions add it to LCVX's measured errors, as a first-order model error of the
    cost, the costate and the switching times.
    """
    veh = problem.vehicle
    m = traj.x[IX3.m]
    z = np.log(m)
    z0 = np.log(np.maximum(m[0] - veh.alpha * veh.thrust_max * (traj.t - traj.t[0]), veh.dry_mass))
    d = np.maximum(z - z0, 0.0)
    tn = np.linalg.norm(traj.u, axis=0)
    upper = veh.thrust_max * np.exp(-z0) * (1.0 - d) * m
    lower = veh.thrust_min * np.exp(-z0) * (1.0 - d + 0.5 * d**2) * m
    on_upper = tn >= upper * (1.0 - 1e-4)
    on_lower = tn <= lower * (1.0 + 1e-4)
    cut_upper = 1.0 - np.exp(d) * (1.0 - d)
    cut_lower = np.exp(d) * (1.0 - d + 0.5 * d**2) - 1.0
    cut = np.concatenate([cut_upper[on_upper], cut_lower[on_lower]])
    return float(np.max(cut)) if cut.size else 0.0


def thrust_switches(problem: PoweredDescentProblem, traj: Trajectory) -> tuple[list[float], str]:
    """Zero crossings of the thrust switching function and the structure they imply.

    Returns the switch times and a pattern such as ``"max-min-max"`` (the magnitude on each
    arc: ``max`` where S < 0, ``min`` where S > 0).

    Parameters
    ----------
    problem : PoweredDescentProblem
        The landing.
    traj : Trajectory
        With a costate (`socp_costate`).

    Returns
    -------
    times : list of float
        The switch times [s] (linear interpolation of S between nodes).
    pattern : str
        The thrust-magnitude sequence.
    """
    S = evaluate_on_grid(powered_descent_switching(problem), traj.x, traj.costate)[0].ravel()
    sign = np.sign(S)
    arcs = [sign[0]]
    times = []
    for k in range(1, S.size):
        if sign[k] != 0 and sign[k] != arcs[-1]:
            times.append(float(traj.t[k - 1] - S[k - 1] * (traj.t[k] - traj.t[k - 1])
                               / (S[k] - S[k - 1])))  # fmt: skip
            arcs.append(sign[k])
    return times, "-".join("max" if a < 0 else "min" for a in arcs)


def shoot_from_socp(problem: PoweredDescentProblem, ocp, costate: Trajectory):
    """Indirect shooting on ``ocp`` started from the SOCP costate, by smoothing continuation.

    Returns ``(result, eps, previous)``: the last `indirect.ShootingResult` (or the first
    failure), its smoothing, and the result of the step before it (None when the first step
    is the last). The difference between the last two steps measures the error the smoothing
    leaves in the solution.
    """
    lam = costate_of(costate, "costate")
    p0, nu = lam[:, 0], lam[: IX3.v3 + 1, -1]
    res = prev = None
    for eps in SMOOTHING_PATH:
        prev, res = (
            res,
            solve_shooting(
                ocp,
                initial_costate=p0,
                nu=nu,
                minimiser=powered_descent_minimiser(problem, smoothing=eps),
            ),
        )
        if not res.success:
            return res, eps, prev
        p0, nu = res.initial_costate, res.nu
    return res, SMOOTHING_PATH[-1], prev


# the multi-arc solve of the landing with its glide slope: a wall-clock guard for the main job
# (it converges in 3 Newton steps, about 1 s, from the direct seed on both Mars problems)
MULTIARC_TIME_LIMIT = 60.0


def glide_slope_multiarc(
    problem: PoweredDescentProblem,
    ocp: OptimalControlProblem,
    seeds: dict,
    lcvx: Any,
    lcvx_errors: SolutionErrors,
    pmp: PMPSystem,
) -> tuple[MultiArcResult | None, float, list[Check]]:
    """The landing solved indirectly with its glide slope, and its checks against LCVX.

    The arc structure (thrust max/min arcs of the `indirect.SwitchedMinimiser` of
    `indirect.powered_descent_minimiser`, glide-slope touch points and boundary arcs) is
    read off the first seed (`crosscheck.arcs.solve_indirect_from_direct`: no lander-specific
    step), which also seeds every shooting node, the switch times and the jump multipliers;
    `indirect.solve_multiarc` then solves the multi-point BVP with the exact laws.

    Parameters
    ----------
    problem : PoweredDescentProblem
    ocp : OptimalControlProblem
        ``problem.to_ocp(tf)`` at LCVX's tf, glide slope included.
    seeds : sequence of (name, direct result, RecoveredCostate)
        Successful direct solutions of ``ocp`` on uniform meshes with their costates; the
        first seeds the solve, each measures the jump multipliers (`crosscheck.jump_check`).
    lcvx, lcvx_errors
        The LCVX reference (``trajectory`` with its SOCP costate, ``cost = fuel - m_wet``) and
        its measured errors (`crosscheck.comparison.SolutionErrors`).
    pmp : PMPSystem
        Of ``ocp`` with ``powered_descent_minimiser(problem)``.

    Returns
    -------
    (MultiArcResult or None, wall seconds of the solve, list of Check)
        Checks (method ``"multi-arc"``): ``cost_gap`` (fuel), ``costate_error`` (arc by
        arc), ``thrust_structure``, ``switch_times`` and ``touch_times`` against LCVX,
        ``jump_multipliers`` per seed, ``jump_sign`` (eta >= 0) and the PMP certificate.
    """
    import time

    label = "multi-arc"
    if not seeds:
        return None, 0.0, [Check("solved", label, 1.0, 0.0, "the solve must succeed",
                                 "no successful direct solution to seed it")]  # fmt: skip
    _, first, recovered = seeds[0]
    t0 = time.perf_counter()
    _, res = solve_indirect_from_direct(
        ocp, first, minimiser=pmp.minimiser, recovered=recovered,
        options=MultiArcOptions(time_limit=MULTIARC_TIME_LIMIT),
    )  # fmt: skip
    wall = time.perf_counter() - t0
    if not res.success:
        return res, wall, [Check("solved", label, 1.0, 0.0, "the solve must succeed",
                                 f"{res.status.name}: {res.detail}")]  # fmt: skip
    checks = _against_lcvx(problem, ocp, res, lcvx, lcvx_errors, pmp)
    checks += [jump_check(ocp, res, d, pmp=pmp, label=f"{label} vs {name}") for name, d, _ in seeds]
    eta = [j.eta for j in res.junctions]
    checks.append(Check("jump_sign", label, max(0.0, -min(eta, default=0.0)), 0.0,
                        "exact: eta >= 0 (a state constraint's measure)",
                        ", ".join(f"eta {e:.6g}" for e in eta)))  # fmt: skip
    checks += list(certify_multiarc(ocp, res, pmp=pmp).checks)
    return res, wall, checks


def _against_lcvx(problem, ocp, res, lcvx, lcvx_errors, pmp) -> list:
    """Fuel, costate, thrust structure, switch and touch times of ``res`` against LCVX."""
    label, tr = "multi-arc", lcvx.trajectory
    acc = res.accuracy
    own = SAFETY * (acc.solver_tolerance + (acc.error_estimate or 0.0))
    src = f"{MARGIN:g} x (measured errors: {lcvx_errors.source}; multi-arc: tolerances)"
    out = [c for c in compare(ocp, lcvx, res, pmp=pmp, errors_a=lcvx_errors, label=label)
           if c.name == "cost_gap"]  # fmt: skip
    # the costate jumps at a touch point: compared arc by arc, two LCVX steps around it out
    step = float(np.max(np.diff(tr.t)))
    gap = costate_gap_by_arcs(res, tr, 2.0 * step)
    out.append(Check("costate_error", label, gap, MARGIN * (lcvx_errors.costate + own) + 1e-12,
                     src, f"arc by arc, +-{2 * step:.3g} s around junctions left out"))  # fmt: skip
    times_l, pattern_l = thrust_switches(problem, tr)
    pattern = "-".join("max" if law == "upper" else "min" for law in res.structure.laws(0))
    out.append(Check("thrust_structure", label, 0.0 if pattern == pattern_l else 1.0, 0.0,
                     "exact: the pattern must match",
                     f"{pattern} vs lcvx {pattern_l}"))  # fmt: skip
    tf = res.final_time
    times = res.structure.junction_times
    same = len(times) == len(times_l)
    dt = max((abs(a - b) for a, b in zip(times, times_l)), default=0.0) / tf if same else 1.0
    tol = MARGIN * (lcvx_errors.switch_times + own) + 1e-12
    what = f"{_fmt_times(times)} vs lcvx {_fmt_times(times_l)}: max |dt| / tf"
    out.append(Check("switch_times", label, dt, tol, src, what))
    # LCVX touches a constraint at a node: the instant lies within a step of it
    g = evaluate_on_grid(ocp.functions.g, tr.t, tr.x, tr.u, ocp.parameter_values)[0]
    touches = [j for j in res.junctions if j.kind == "touch"]
    worst, detail = 0.0, []
    for j in touches:
        near = np.flatnonzero(np.abs(tr.t - j.t) <= 0.05 * tf)
        k = near[np.argmax(g[j.constraint, near])] if near.size else 0
        worst = max(worst, abs(j.t - tr.t[k]) / tf)
        detail.append(f"{ocp.path_constraint_names[j.constraint]} t = {j.t:.5g} vs lcvx node "
                      f"{tr.t[k]:.5g} s (g = {g[j.constraint, k]:.2g})")  # fmt: skip
    if touches:
        tol = MARGIN * (step / tf + lcvx_errors.switch_times + own) + 1e-12
        out.append(Check("touch_times", label, worst, tol,
                         f"{MARGIN:g} x (LCVX step {step:.3g} s + LCVX's measured timing error)",
                         "; ".join(detail) + ": max |dt| / tf"))  # fmt: skip
    return out


def _fmt_times(times) -> str:
    return "(" + ", ".join(f"{t:.5g}" for t in times) + ")"


def multiarc_run(problem, ocp, direct, lcvx, lcvx_errors, pmp, progress):
    """`glide_slope_multiarc` seeded from the successful ``direct`` runs (name -> MethodRun
    with its recovered costate), as a ``"multi-arc"`` MethodRun of `lander crosscheck`, and
    its checks. ``progress`` gets one line."""
    import time

    seeds = [(r.name, r.result, r.recovered) for r in direct.values()
             if r.success and r.recovered is not None]  # fmt: skip
    t0 = time.perf_counter()
    res, wall, checks = glide_slope_multiarc(problem, ocp, seeds, lcvx, lcvx_errors, pmp)
    if res is None:
        return None, checks
    fuel = None if res.cost is None else problem.vehicle.wet_mass + res.cost
    run = MethodRun("multi-arc", res.status.name, res.success, fuel, res.final_time, wall,
                    res.trajectory, res.nu, result=res)  # fmt: skip
    touch = ", ".join(f"{j.kind} t={j.t:.4g} eta={j.eta:.4g}" for j in res.junctions)
    progress(f"  multi-arc (glide slope): {res.status.name}, fuel {_fmt(fuel)} kg, {touch}, "
             f"{wall:.2f} s solve, {time.perf_counter() - t0:.2f} s with checks")  # fmt: skip
    return run, checks
