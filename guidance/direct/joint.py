"""Joint transcription of a multi-phase problem: one NLP, linkage as equality constraints.

The phases' own NLPs (the cached `DirectTranscription` structures) are stacked::

    min  sum_k J_k(z_k) / s_J
    s.t. every constraint block of every phase, where the ``initial`` block of phase k > 0
         reads (x_k(0) - x_{k-1}(tf_{k-1})) / s_x = 0           (the linkage)

so the phases are optimised together for the total cost, instead of each for its own given
the previous one's end state (the sequential semantics of `guidance.direct.multiphase`).
The joint NLP starts from the sequential solution. Phase k > 0's ``initial`` multipliers are
the linkage multipliers.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from guidance.direct.multiphase import MultiPhaseResult, _from_phases, solve_phases
from guidance.direct.options import IpoptOptions, status_from_ipopt
from guidance.direct.result import DirectResult, IpoptAttempt
from guidance.direct.transcription import DirectTranscription, _Run
from ocp.problem import MultiPhaseProblem, OptimalControlProblem
from ocp.result import SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["solve_joint"]


@dataclass(frozen=True, eq=False)
class _Stacked:
    """The joint NLP: one CasADi nlpsol over the stacked phase vectors, and its start."""

    solver: ca.Function
    z0: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    cost_scale: float  # s_J of the joint objective: the sum of the phases' own


def solve_joint(
    problem: MultiPhaseProblem,
    transcribe: Callable[[OptimalControlProblem], DirectTranscription],
    guesses: Sequence[Trajectory | DirectResult | None] | None = None,
    options: IpoptOptions | None = None,
) -> MultiPhaseResult:
    """Solve all phases of ``problem`` as one NLP (see the module docstring).

    Parameters
    ----------
    problem : MultiPhaseProblem
        The phases; phase k + 1 starts where phase k ends (the linkage constraints).
    transcribe : callable
        ``transcribe(phase_problem) -> DirectTranscription``.
    guesses : sequence of (Trajectory or DirectResult or None), optional
        Initial guesses of the sequential solve that starts the joint one.
    options : IpoptOptions, optional
        IPOPT options of the joint NLP.

    Returns
    -------
    MultiPhaseResult
        The sequential result when that one fails; else the joint solution phase by phase.
    """
    t_start = time.perf_counter()
    opts = options or IpoptOptions()
    sequential = solve_phases(problem, transcribe, guesses)
    if not sequential.success:
        return sequential
    trs = [_transcription(r) for r in sequential.phases]
    t_build = time.perf_counter()
    nlp = _stack(trs, sequential.phases, opts)
    build_time = time.perf_counter() - t_build
    t0 = time.perf_counter()
    sol = nlp.solver(x0=nlp.z0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
    wall = time.perf_counter() - t0
    st = nlp.solver.stats()
    attempt = IpoptAttempt(
        stage="joint",
        status=status_from_ipopt(st["return_status"]),
        raw_status=st["return_status"],
        iterations=int(st.get("iter_count", 0)),
        solver_time=float(st.get("t_wall_total", wall)),
        wall_time=wall,
    )
    tol = opts.tol if attempt.status is Status.SOLVED else opts.acceptable_tol
    x_start = sequential.phases[0].trajectory.x[:, 0]  # type: ignore[union-attr]  # a success
    results = _split(trs, sol, attempt, nlp.cost_scale, x_start, t0, tol)
    stats = SolverStats(
        backend="ipopt",
        raw_status=attempt.raw_status,
        iterations=attempt.iterations,
        wall_time=time.perf_counter() - t_start,
        solver_time=attempt.solver_time,
        build_time=build_time,
        extra={
            "semantics": "joint",
            "phase_costs": [r.cost for r in results],
            "sequential_cost": sequential.cost,
            "sequential_iterations": sequential.stats.iterations,
        },
    )
    detail = f"joint NLP from the sequential solution: IPOPT {attempt.raw_status}"
    return _from_phases(problem, results, attempt.status, stats, detail)


def _transcription(result: DirectResult) -> DirectTranscription:
    if result.transcription is None or result.trajectory is None or result.raw is None:
        raise ValueError("a phase result without its transcription, trajectory or NLP point")
    return result.transcription


def _stack(
    trs: list[DirectTranscription], phases: Sequence[DirectResult], opts: IpoptOptions
) -> _Stacked:
    """The phases' NLPs stacked, phase k > 0 starting at phase k - 1's scaled end state."""
    zs: list = []
    f_terms, gs, z0, lbx, ubx, lbg, ubg = [], [], [], [], [], [], []
    s_J = float(sum(tr._scales.cost for tr in trs))
    for k, (tr, res) in enumerate(zip(trs, phases)):
        s = tr._s
        z = ca.MX.sym(f"z{k}", s.nz)
        par = ca.DM(tr._parameters(res.trajectory.x[:, 0], None))  # type: ignore[union-attr]
        if k:
            ps = trs[k - 1]
            last = slice((ps._s.n_xp - 1) * ps._s.n_x, ps._s.n_xp * ps._s.n_x)
            x_end = zs[-1][last] * ca.DM(ps._scales.x)
            par = ca.vertcat(x_end, par[s.n_x :])
        f, g = s.nlp_function(z, par)
        zs.append(z)
        f_terms.append(f * tr._scales.cost / s_J)
        gs.append(g)
        z0.append(res.raw.z / tr._z_scale)  # type: ignore[union-attr]  # checked in _transcription
        lo, hi = tr._bounds
        lbx.append(np.array(lo).ravel())
        ubx.append(np.array(hi).ravel())
        lbg.append(np.array(s.lbg).ravel())
        ubg.append(np.array(s.ubg).ravel())
    Z = ca.vertcat(*zs)
    nlp_fun = ca.Function("joint", [Z], [sum(f_terms), ca.vertcat(*gs)]).expand()
    zsym = ca.SX.sym("z", Z.shape[0])
    F, G = nlp_fun(zsym)
    solver = ca.nlpsol("joint", "ipopt", {"x": zsym, "f": F, "g": G}, opts.casadi())
    cat = np.concatenate
    return _Stacked(solver, cat(z0), cat(lbx), cat(ubx), cat(lbg), cat(ubg), s_J)


def _split(
    trs: list[DirectTranscription],
    sol: dict,
    attempt: IpoptAttempt,
    s_J: float,
    x_start: np.ndarray,
    t0: float,
    tol: float,
) -> list[DirectResult]:
    """The joint solution cut into one `DirectResult` per phase."""
    z_all = sol["x"].full().ravel()
    lam_g_all = sol["lam_g"].full().ravel()
    lam_x_all = sol["lam_x"].full().ravel()
    results, iz, ig = [], 0, 0
    for tr in trs:
        s = tr._s
        zk = z_all[iz : iz + s.nz]
        par = tr._parameters(x_start, None)
        # Each phase's multipliers in its own unscaling convention (objective scaled 1/s_J_k).
        w = s_J / tr._scales.cost
        run = _Run(
            attempt=attempt,
            status=attempt.status,
            z=zk,
            f=float(s.nlp_function(zk, par)[0]),
            lam_g=lam_g_all[ig : ig + s.ng] * w,
            lam_x=lam_x_all[iz : iz + s.nz] * w,
        )
        res = tr._result(run, [run], par, t0, tol)
        results.append(res)
        if res.trajectory is None:
            break
        x_start = res.trajectory.x[:, -1]
        iz += s.nz
        ig += s.ng
    return results
