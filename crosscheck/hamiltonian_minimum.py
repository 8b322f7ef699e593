"""Independent minimality: is the solution's control the pointwise minimiser of H?

Pontryagin's minimum condition, library convention ``H = L + p^T f`` (minimisation)::

    gap(t) = H(t, x, u, p) - min_{v in U(t, x)} H(t, x, v, p)  >= 0,  and = 0 on an extremal

is measured at sampled times by a route that shares nothing with the solver's control law
(`indirect.PMPSystem.control` is never called, the Hamiltonian is rebuilt here from the
problem's expressions):

1. **Dense sampling** of the control set: a scrambled Sobol sequence over the control box
   (where a side of the box is infinite, over the solution's own range of that channel widened
   by its size on each side), plus the box's vertices, evaluated at every sampled time in one
   vectorised CasADi ``map`` call.
2. **Local refinement**: the sampled problems are separable, so one bounded NLP
   ``min sum_k H(t_k, x_k, v_k, p_k)`` over all ``v_k`` (CasADi AD gradients and Hessians,
   IPOPT) is solved twice, started from the best feasible sample of each time and from the
   solution's own control projected onto the box; each returned point is re-evaluated and kept
   only if feasible.

The control set ``U(t, x)`` is the box ``[lo, hi]`` intersected with every path constraint
``g_j(t, x, u) <= 0`` that depends on the control (the thrust annulus ``rho1 <= ||T|| <= rho2``
and the pointing cone of a powered descent, as `ocp.landing` states them in ``to_ocp``);
infeasible samples are discarded. State-only path constraints do not restrict ``U``.

The gap is reported absolute and relative to ``scale(H) = max_t (|L| + sum_i |p_i f_i|)`` over
the sampled times (the size of H's terms, which do not vanish where H does; the certificate's
scale). No tolerance is applied here. A problem whose H is unbounded below on ``U`` (a concave
H on an unbounded channel) gives a huge gap, as it should: no control minimises H there.

References
----------
D. Liberzon, *Calculus of Variations and Optimal Control Theory*, Princeton, 2012, sec. 4.2.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.stats import qmc

from crosscheck._checked import control_bounds, costate_of
from crosscheck.violations import check_sizes
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["Minimality", "minimality"]

# A refined point is accepted when it violates a control-dependent path constraint by at most
# this fraction of the constraint's magnitude over the samples (IPOPT stops at ~1e-9 absolute
# on the scaled problem; a point outside U could undercut the true minimum).
FEASIBLE = 1e-8


@dataclass(frozen=True)
class Minimality:
    """The gap ``H(u) - min_U H`` at the sampled times (no verdict: see `crosscheck.certify`).

    Attributes
    ----------
    gap : float
        ``max_k gap_k / scale``: the largest gap relative to the scale of H.
    gap_absolute : float
        ``max_k gap_k`` in the units of H.
    scale : float
        ``max_t (|L| + sum_i |p_i f_i|)`` over the sampled times, > 0.
    time : float
        Time [s] of the largest gap.
    control, minimiser : ndarray, shape (n_u,)
        The solution's control and the minimiser found at that time.
    times : ndarray, shape (K,)
        The sampled times [s].
    gaps : ndarray, shape (K,)
        Absolute gap at each (slightly negative, ~1e-12 ``|H|``, where the control is optimal;
        clearly negative only if the solution's control lies outside U: see
        `crosscheck.feasibility`).
    minimisers : ndarray, shape (n_u, K)
        The minimiser found at each sampled time.
    samples : int
        Number of sampled controls per time (Sobol points and vertices).
    constraints : tuple of str
        The control-dependent path constraints that shaped U.
    """

    gap: float
    gap_absolute: float
    scale: float
    time: float
    control: np.ndarray
    minimiser: np.ndarray
    times: np.ndarray
    gaps: np.ndarray
    minimisers: np.ndarray
    samples: int
    constraints: tuple[str, ...] = ()

    @property
    def detail(self) -> str:
        where = f"at t = {self.time:.6g} s"
        shaped = f"; U = box with {', '.join(self.constraints)}" if self.constraints else ""
        return (
            f"max_t (H(u) - min_U H) / scale(H) = {self.gap:.3g} {where}, "
            f"{self.samples} samples per time + IPOPT refinement{shaped}"
        )

    def as_dict(self) -> dict:
        """The summary for JSON output (the per-time arrays reduced to their count).

        Returns
        -------
        dict
            ``gap``, ``gap_absolute``, ``scale``, ``time``, ``control``, ``minimiser``,
            ``times`` (the number sampled), ``samples`` and ``constraints``.
        """
        return {
            "gap": float(self.gap),
            "gap_absolute": float(self.gap_absolute),
            "scale": float(self.scale),
            "time": float(self.time),
            "control": self.control.tolist(),
            "minimiser": self.minimiser.tolist(),
            "times": int(self.times.size),
            "samples": self.samples,
            "constraints": list(self.constraints),
        }


def minimality(
    problem: OptimalControlProblem,
    trajectory: Trajectory,
    *,
    samples: int = 256,
    max_times: int = 200,
    seed: int = 0,
    refine: bool = True,
) -> Minimality:
    """Measure ``H(u) - min_{v in U} H(v)`` along ``trajectory`` (see the module docstring).

    Parameters
    ----------
    problem : OptimalControlProblem
    trajectory : Trajectory
        Must carry a costate (n_x, N), library convention ``p = dV/dx``.
    samples : int
        Sobol points in the control box per time (rounded up to a power of 2, >= 2).
    max_times : int
        At most this many times are sampled: all nodes of a shorter grid, else this many
        equally spaced nodes (first and last included).
    seed : int
        Seed of the scrambled Sobol sequence (the measure is reproducible).
    refine : bool
        Run the local refinement (default); False keeps the sampled minimum only.

    Returns
    -------
    Minimality

    Raises
    ------
    ProblemDefinitionError
        No costate, sizes not the problem's, or bad ``samples`` / ``max_times``.
    """
    _validate(problem, trajectory, samples, max_times)
    idx = _sampled_nodes(trajectory.t.size, max_times)
    t = trajectory.t[idx]
    x, u, lam = trajectory.x[:, idx], trajectory.u[:, idx], costate_of(trajectory)[:, idx]
    lo, hi = (b[:, None] for b in control_bounds(problem))
    pv = problem.parameter_values
    H, G, names = _functions(problem)

    H_sol = evaluate_on_grid(H, t, x, u, lam, pv)[0].ravel()
    candidates = _candidates(problem, trajectory.u, samples, seed)
    best_v, best_H, g_scale = _sampled_minimum(problem, H, G, t, x, lam, candidates)
    scale = _scale_of_H(problem, t, x, u, lam)
    if refine:
        starts = [
            best_v,
            np.clip(u, lo, hi),
        ]
        solver = _refinement_nlp(problem, H, G, t.size)
        for start in starts:
            v = solver.solve(start, t, x, lam, scale)
            if v is None:
                continue
            v = np.clip(v, lo, hi)
            Hv = evaluate_on_grid(H, t, x, v, lam, pv)[0].ravel()
            ok = np.isfinite(Hv) & _feasible(G, t, x, v, pv, g_scale)
            better = ok & (Hv < best_H)
            best_H = np.where(better, Hv, best_H)
            best_v = np.where(better[None, :], v, best_v)

    gaps = H_sol - best_H
    k = int(np.argmax(gaps))
    return Minimality(
        gap=float(gaps[k] / scale),
        gap_absolute=float(gaps[k]),
        scale=scale,
        time=float(t[k]),
        control=u[:, k].copy(),
        minimiser=best_v[:, k].copy(),
        times=t,
        gaps=gaps,
        minimisers=best_v,
        samples=int(candidates.shape[1]),
        constraints=names,
    )


# -- set-up ---------------------------------------------------------------------------------
def check_costate_trajectory(problem: OptimalControlProblem, traj: Trajectory) -> None:
    """Raise `ProblemDefinitionError` unless ``traj`` has a costate and ``problem``'s sizes."""
    if traj.costate is None:
        raise ProblemDefinitionError("trajectory.costate", "a trajectory with a costate", None)
    check_sizes(problem, traj)


def _validate(problem, traj, samples, max_times) -> None:
    if not isinstance(problem, OptimalControlProblem):
        raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
    check_costate_trajectory(problem, traj)
    for name, value, least in (("samples", samples, 2), ("max_times", max_times, 2)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ProblemDefinitionError(name, f"an integer >= {least}", value)


def _sampled_nodes(n: int, max_times: int) -> np.ndarray:
    if n <= max_times:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_times)).astype(int))


# Kept with the problem (``problem.derived["minimality"]``, as `indirect.pmp_system` keeps its
# systems): H and g_u, and the refinement NLP per number of sampled times. One main-job run
# certifies each problem's solutions from every method (and their coarse re-solves), so
# without it each certificate rebuilt the same NLP (59 IPOPT builds of 0.3 s in
# `lander crosscheck`).
def _memo(problem) -> dict:
    return problem.derived.setdefault("minimality", {})


def _functions(problem):
    """H(t, x, u, lam, params), the u-dependent g rows as a Function (or None) and their names."""
    entry = _memo(problem)
    if "functions" not in entry:
        sym = type(problem.state)
        lam = sym.sym("lam", problem.n_x)
        t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
        H = ca.Function(
            "H_independent",
            [t, x, u, lam, p],
            [problem.running_cost + ca.dot(lam, problem.dynamics)],
        )
        g = problem.path_constraints
        rows = [j for j in range(g.shape[0]) if ca.depends_on(g[j], u)]
        all_names = problem.path_constraint_names or tuple(f"g{j}" for j in range(g.shape[0]))
        names = tuple(all_names[j] for j in rows)
        entry["functions"] = (H, _control_constraints(problem, rows), names)
    return entry["functions"]


def _control_constraints(problem, rows) -> ca.Function | None:
    if not rows:
        return None
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    return ca.Function("g_control", [t, x, u, p], [problem.path_constraints[rows]])


def _refinement_nlp(problem, H, G, K: int) -> _RefinementNLP:
    nlps = _memo(problem).setdefault("nlp", {})
    if K not in nlps:
        nlps[K] = _RefinementNLP(problem, H, G, K)
    return nlps[K]


def _candidates(problem, u_traj: np.ndarray, samples: int, seed: int) -> np.ndarray:
    """Sobol points and vertices of the sampling box, shape (n_u, C)."""
    lo, hi = problem.control_lower.copy(), problem.control_upper.copy()
    u_min, u_max = u_traj.min(axis=1), u_traj.max(axis=1)
    size = np.maximum(np.max(np.abs(u_traj), axis=1), 1.0)
    lo = np.where(np.isfinite(lo), lo, u_min - size)
    hi = np.where(np.isfinite(hi), hi, u_max + size)
    n_u = problem.n_u
    m = int(np.ceil(np.log2(samples)))
    unit = qmc.Sobol(d=n_u, scramble=True, seed=seed).random_base2(m)
    points = [lo[:, None] + (hi - lo)[:, None] * unit.T]
    if n_u <= 6:  # the vertices, where a bang-bang minimum sits (2^6 = 64 points at most)
        corners = np.array(np.meshgrid(*[[0.0, 1.0]] * n_u, indexing="ij")).reshape(n_u, -1)
        points.append(lo[:, None] + (hi - lo)[:, None] * corners)
    return np.hstack(points)


def _sampled_minimum(problem, H, G, t, x, lam, candidates):
    """Best feasible candidate per time: (v (n_u, K), H (K,), magnitude of g rows)."""
    K, C = t.size, candidates.shape[1]
    Hc = _on_candidates(problem, H, candidates, t, x, lam, with_lam=True).reshape(K, C)
    g_scale = None
    if G is not None:
        g = _on_candidates(problem, G, candidates, t, x, lam, with_lam=False)
        g = g.reshape(G.size1_out(0), K, C)
        g_scale = np.maximum(np.max(np.abs(g), axis=(1, 2)), np.finfo(float).tiny)
        Hc = np.where(np.all(g <= 0.0, axis=0), Hc, np.inf)
    Hc = np.where(np.isfinite(Hc), Hc, np.inf)
    j = np.argmin(Hc, axis=1)
    best_v = candidates[:, j]
    best_H = Hc[np.arange(K), j]
    if not np.all(np.isfinite(best_H)):
        # no feasible sample at some time: start refinement from the box centre there
        centre = np.nan_to_num(0.5 * (problem.control_lower + problem.control_upper))
        best_v = np.where(np.isfinite(best_H)[None, :], best_v, centre[:, None])
    return best_v, best_H, g_scale


def _on_candidates(problem, fun, candidates, t, x, lam, *, with_lam: bool) -> np.ndarray:
    """``fun`` at every (time, candidate) pair: (rows, K * C), time-major.

    The candidates are the same at every time, so they enter as a constant of an inner map
    over the C candidates, and only (t, x, lam) travel per time (no (n_x, K C) copies).
    """
    sym = ca.SX
    C = candidates.shape[1]
    ts, xs, ls = sym.sym("t"), sym.sym("x", problem.n_x), sym.sym("lam", problem.n_x)
    ps = sym.sym("p", problem.n_p)
    V = ca.DM(candidates)
    rep = lambda v: ca.repmat(v, 1, C)  # noqa: E731
    if with_lam:
        out = fun.map(C)(rep(ts), rep(xs), V, rep(ls), rep(ps))
    else:
        out = fun.map(C)(rep(ts), rep(xs), V, rep(ps))
    inner = ca.Function("on_candidates", [ts, xs, ls, ps], [out])
    return evaluate_on_grid(inner, t, x, lam, problem.parameter_values)[0]


def _feasible(G, t, x, v, pv, g_scale) -> np.ndarray:
    if G is None:
        return np.ones(t.size, dtype=bool)
    g = evaluate_on_grid(G, t, x, v, pv)[0]
    return np.all(g <= FEASIBLE * g_scale[:, None], axis=0)


def _scale_of_H(problem, t, x, u, lam) -> float:
    pv = problem.parameter_values
    L = evaluate_on_grid(problem.functions.L, t, x, u, pv)[0].ravel()
    f = evaluate_on_grid(problem.functions.f, t, x, u, pv)[0]
    return float(np.max(np.abs(L) + np.sum(np.abs(lam * f), axis=0))) + 1e-300


class _RefinementNLP:
    """``min_V sum_k H(t_k, x_k, v_k, lam_k) / scale`` s.t. box and ``g_u(t_k, x_k, v_k) <= 0``.

    The K pointwise problems are independent, so one NLP with a block-diagonal Hessian solves
    them together; IPOPT's stopping tests are max-norms, hence per time point.
    """

    def __init__(self, problem, H, G, K: int) -> None:
        n_u, n_x = problem.n_u, problem.n_x
        self.problem, self.K = problem, K
        V = ca.MX.sym("v", n_u, K)
        P = ca.MX.sym("par", 1 + 2 * n_x, K)
        scale = ca.MX.sym("scale")  # a parameter, so that one build serves every trajectory
        t, x, lam = P[0, :], P[1 : 1 + n_x, :], P[1 + n_x :, :]
        pv = ca.repmat(ca.DM(problem.parameter_values), 1, K)
        obj = ca.sum2(H.map(K)(t, x, V, lam, pv)) / scale
        g = G.map(K)(t, x, V, pv) if G is not None else ca.MX(0, K)
        self.n_g = g.shape[0]
        nlp = {"x": ca.vec(V), "p": ca.vertcat(ca.vec(P), scale), "f": obj, "g": ca.vec(g)}
        opts = {
            # Not expanded to SX: the expanded NLP is K copies of H, and deriving its Hessian
            # grew with K (0.2 s at K = 51, 0.7 s at 200 on regulate-descent), while the MX
            # graph of the mapped H builds in 0.09 s for any K and solves in 0.1-0.13 s.
            "expand": False,
            "print_time": False,
            "error_on_fail": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": 1e-12,
                "max_iter": 200,
                # both starts are usually near a minimiser: a small initial barrier keeps
                # IPOPT there (46 -> 16 iterations on a 200-node landing extremal)
                "mu_init": 1e-6,
            },
        }
        self.solver = ca.nlpsol("pointwise_min", "ipopt", nlp, opts)
        lo = np.repeat(problem.control_lower[:, None], K, axis=1)
        hi = np.repeat(problem.control_upper[:, None], K, axis=1)
        self.lbx, self.ubx = lo.ravel(order="F"), hi.ravel(order="F")

    def solve(self, start: np.ndarray, t, x, lam, scale: float) -> np.ndarray | None:
        par = np.append(np.vstack([t[None, :], x, lam]).ravel(order="F"), scale)
        n = self.n_g * self.K
        try:
            sol = self.solver(
                x0=start.ravel(order="F"),
                p=par,
                lbx=self.lbx,
                ubx=self.ubx,
                lbg=-np.inf * np.ones(n),
                ubg=np.zeros(n),
            )
        except RuntimeError:  # an evaluation error at a wild iterate: keep the samples
            return None
        v = np.array(sol["x"]).reshape(self.problem.n_u, self.K, order="F")
        return v if np.all(np.isfinite(v)) else None
