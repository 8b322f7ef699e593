"""The CVXPY model family of the lossless convexification, built once per guidance object.

Four SOCPs share the variables ``x = [r~, v~, z~]`` (7, N+1), ``w = [u~, sigma~]`` (4, n_w), the
exact ZOH/FOH dynamics, the slack cone ``||u|| <= sigma``, the conservative thrust bounds, the
mass bounds and the cones; they differ in the terminal conditions and the objective (``mode``):

- ``fuel``: ``r_N = q, v_N = 0``; minimise ``-z_N`` (A&P 2007, problem 4).
- ``elastic``: no terminal equality; minimise ``-z_N + w (||r_N - q|| + ||v_N||)`` (the tf
  search's exact penalty: feasible for every tf in the bracket the mass bounds allow).
- ``error``: ``e1.r_N = e1.q, v_N = 0``; minimise ``||S (r_N - q)||`` (Blackmore 2010, P3).
- ``within``: as ``error`` with ``||S (r_N - q)|| <= dmax``; minimise ``-z_N`` (Blackmore P4).

Every tf-dependent coefficient, the initial state, the target and ``dmax`` are CVXPY Parameters
and the problems are DPP, so a re-solve only maps new parameter values into Clarabel's data.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import cvxpy as cp
import numpy as np

from guidance.convex.lcvx._clarabel_format import SOLVER
from ocp.models.point_mass import IZ3
from ocp.status import Status

if TYPE_CHECKING:
    from guidance.convex.lcvx.solver import ConvexLandingGuidance

__all__ = ["HOLDS", "MODES"]

HOLDS = ("zoh", "foh")
MODES = ("fuel", "elastic", "error", "within")


@dataclass(frozen=True, eq=False)
class _Outcome:
    """One SOCP solve in the scaled variables: status, solution (None unless solved), the
    optimal value ``J~``, the duals by constraint name, the envelope derivative ``dJ~/dtf``,
    Clarabel's iterations and time, and the wall time of the re-solve call [s]."""

    status: Status
    raw: str
    tf: float
    mode: str
    X: np.ndarray | None = None
    W: np.ndarray | None = None
    value: float | None = None
    duals: dict = field(default_factory=dict)
    derivative: float | None = None
    iterations: int | None = None
    solver_time: float = 0.0
    wall_time: float = 0.0


class _Socp:
    """One CVXPY problem of the family (mode), built once, with its parameters by name."""

    def __init__(self, guidance: ConvexLandingGuidance, mode: str) -> None:
        t0 = time.perf_counter()
        pr = guidance.problem
        N, n_w = pr.intervals, guidance.n_w
        self.mode = mode
        self.params = _parameters(N, n_w, mode)
        self.X = cp.Variable((7, N + 1), name="x")
        self.W = cp.Variable((4, n_w), name="w")
        self.constraints = self._common(guidance)
        obj = self._terminal(mode, guidance.elastic_weight)
        self.problem = cp.Problem(cp.Minimize(obj), list(self.constraints.values()))
        if not self.problem.is_dpp():  # pragma: no cover - a modelling error of ours
            raise RuntimeError(f"the {mode} SOCP is not DPP")
        # Canonicalise now (with placeholder values) so that the first solve is a re-solve.
        for p in self.params.values():
            p.value = np.zeros(p.shape) if p.shape else 0.0
        self.problem.get_problem_data(SOLVER)
        self.tf: float | None = None  # the tf whose coefficients the Parameters hold
        self.z_init = 0.0  # the initial log-mass offset those coefficients are rebased on
        self.build_time = time.perf_counter() - t0

    def _common(self, guidance: ConvexLandingGuidance) -> dict[str, cp.Constraint]:
        """Dynamics, slack cone, thrust and mass bounds and the cones of every mode."""
        pr, P, X, W = guidance.problem, self.params, self.X, self.W
        N, n_w, sc = pr.intervals, guidance.n_w, guidance.scaling
        r, v, z = X[0:3, :], X[3:6, :], X[IZ3.z, :]
        u, sig = W[0:3, :], W[3, :]
        zc = z[:n_w]
        ones = np.ones((1, N))
        cd = cp.reshape(P["cd"], (7, 1), order="F") @ ones
        if guidance.hold == "zoh":
            rhs = P["Phi"] @ X[:, :N] + P["Gm"] @ W + cd
        else:
            rhs = P["Phi"] @ X[:, :N] + P["Gm"] @ W[:, :N] + P["Gp"] @ W[:, 1:] + cd
        C: dict[str, cp.Constraint] = {}
        C["dynamics"] = X[:, 1:] == rhs
        C["initial"] = X[:, 0] == P["x0"]
        C["slack"] = cp.SOC(sig, u)
        C["thrust_lower"] = (
            P["c1"] - cp.multiply(P["mu1"], zc) + cp.square(cp.multiply(P["a"], zc) - P["b"]) <= sig
        )
        C["thrust_upper"] = sig <= P["c2"] - cp.multiply(P["mu2"], zc)
        C["mass_lower"] = P["zlo"] <= z
        C["mass_upper"] = z <= P["zhi"]
        C["dry_mass"] = z[N] >= np.log(pr.vehicle.dry_mass) - sc.ln_m_wet
        if pr.glide_slope_deg is not None:
            cot = 1.0 / np.tan(np.deg2rad(pr.glide_slope_deg))
            rel = r[:, :N] - cp.reshape(r[:, N], (3, 1), order="F") @ ones
            C["glide_slope"] = cp.SOC(rel[0, :] / cot, rel[1:3, :], axis=0)
        if pr.pointing_deg is not None:
            C["pointing"] = u[0, :] >= np.cos(np.deg2rad(pr.pointing_deg)) * sig
        if pr.max_speed is not None:
            C["speed"] = cp.SOC(pr.max_speed / sc.V * np.ones(N + 1), v, axis=0)
        return C

    def _terminal(self, mode: str, weight: float) -> cp.Expression:
        """The mode's terminal conditions (added to ``constraints``) and its objective."""
        P, C, N = self.params, self.constraints, self.X.shape[1] - 1
        r, v, z = self.X[0:3, :], self.X[3:6, :], self.X[IZ3.z, :]
        fuel_obj = -z[N]
        miss_h = cp.norm(r[1:3, N] - P["q"][1:3])
        if mode == "fuel":
            C["terminal_position"] = r[:, N] == P["q"]
            C["terminal_velocity"] = v[:, N] == 0
            return fuel_obj
        if mode == "elastic":
            return fuel_obj + weight * (cp.norm(r[:, N] - P["q"]) + cp.norm(v[:, N]))
        C["terminal_altitude"] = r[0, N] == P["q"][0]
        C["terminal_velocity"] = v[:, N] == 0
        if mode == "error":
            return miss_h
        C["terminal_error"] = miss_h <= P["dmax"]  # within
        return fuel_obj


def _parameters(N: int, n_w: int, mode: str) -> dict[str, cp.Parameter]:
    """The CVXPY Parameters of a mode's SOCP by name (the tf-dependent coefficients, x0, q)."""
    shapes: dict[str, tuple[int, ...]] = {
        "Phi": (7, 7), "Gm": (7, 4), "Gp": (7, 4), "cd": (7,),
        **{k: (n_w,) for k in ("mu1", "a", "b", "c1", "mu2", "c2")},
        "zlo": (N + 1,), "zhi": (N + 1,), "x0": (7,), "q": (3,),
    }  # fmt: skip
    if mode == "within":
        shapes["dmax"] = ()
    return {name: cp.Parameter(shape, name=name) for name, shape in shapes.items()}
