"""A transcription the library does not ship: explicit Euler, written as a user would.

It uses only public names (`guidance.direct.TranscriptionMethod`, the problem's CasADi
expressions) and exists to show that the extension point is open: the architecture test
registers it and sends it through `solve_direct`, `certify`, `crosscheck_ocp` and
``lander solve`` (as an installed plug-in, through the ``lander_guidance.methods`` entry
points).

Defect per interval k and cost (first order)::

    x_{k+1} - x_k - h_k f(t_k, x_k, u_k) = 0,        J = phi(x_N) + sum_k h_k L(t_k, x_k, u_k)

with controls at the N left nodes (u_N, which nothing depends on, is reported as u_{N-1}).

Costate map (minimisation, ``H = L + p^T f``, ``p = dV/dx``). With the Lagrangian
``J + sum_k lam_k^T (x_{k+1} - x_k - h_k f_k) + lam_0^-T (x_0 - x0) + nu^T h(x_N)``,
stationarity in x_N gives ``p(t_N) = dphi/dx + (dh/dx)^T nu = -lam_{N-1}``, and in an interior
x_k ``lam_{k-1} = lam_k + h_k (f_x,k^T lam_k - L_x,k)``: with ``p_k = -lam_{k-1}`` that is
``p_k = p_{k+1} + h_k (L_x,k + f_x,k^T p_{k+1})``, an Euler step of ``dp/dt = -H_x``. At
x_0 the initial condition's multiplier gives ``p(0) = -(lam_0 + h_0 (f_x,0^T lam_0 - L_x,0))``.
Control stationarity in u_k reads ``L_u,k + f_u,k^T p_{k+1} = 0``: the node's control is
stationary against the next node's costate, so the PMP conditions at the nodes hold to
first order (``control_order = 1``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from guidance.direct import TranscriptionMethod


@dataclass(frozen=True)
class ExplicitEuler(TranscriptionMethod):
    """Explicit (forward) Euler: states at the N + 1 nodes, controls at the first N."""

    intervals: int = 100
    name: ClassVar[str] = "explicit-euler"
    order: ClassVar[int] = 1
    costate_order: ClassVar[int] = 1
    control_order: ClassVar[int] = 1

    @property
    def control_grid(self) -> np.ndarray:
        return self.mesh[:-1]

    def output_controls(self, U: Any) -> Any:
        """The controls at the N + 1 state nodes: u_N is u_{N-1} (held)."""
        if isinstance(U, np.ndarray):
            return np.hstack([U, U[:, -1:]])
        return ca.horzcat(U, U[:, -1])

    def path_controls(self, U: Any) -> Any:
        return self.output_controls(U)

    def discretize(self, f, L, tf, X, U, P, tgrid):
        n = self.intervals
        h = tf * ca.DM(np.diff(self.mesh)).T
        left = tgrid[:, :-1]
        F = f.map(n)(left, X[:, :-1], U, P)
        Lv = L.map(n)(left, X[:, :-1], U, P)
        defects = X[:, 1:] - X[:, :-1] - F * ca.repmat(h, X.shape[0], 1)
        return [("defects", defects, self.mesh[:-1])], ca.sum2(h * Lv)

    def costate_map(self, problem, result):
        tr = result.trajectory
        lam = result.multipliers["defects"].values  # (n_x, N)
        h0 = tr.t[1] - tr.t[0]
        x, t, s, prm = problem.state, problem.time, problem.control, problem.parameters
        fx_T = ca.Function("fx_T", [t, x, s, prm], [ca.jacobian(problem.dynamics, x).T])
        Lx = ca.Function("Lx", [t, x, s, prm], [ca.gradient(problem.running_cost, x)])
        args = (tr.t[0], tr.x[:, 0], tr.u[:, 0], problem.parameter_values)
        FX, LX = np.array(fx_T(*args)), np.array(Lx(*args)).ravel()
        p0 = -(lam[:, 0] + h0 * (FX @ lam[:, 0] - LX))
        p = np.column_stack([p0, -lam])
        return tr.t, tr.x, tr.u, p
