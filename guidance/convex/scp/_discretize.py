"""Discretisation of an `OptimalControlProblem` for successive convexification (CasADi AD).

Time dilation: the horizon is mapped onto ``s in [0, 1]`` with ``t = sigma s`` and
``dx/ds = sigma f(sigma s, x, u)``; ``sigma = tf`` is a decision variable when the final time
is free and a constant otherwise. The mesh ``0 = s_0 <= ... <= s_N = 1`` (uniform ``s_k = k / N``
by default, or `guidance.direct.mesh_nodes` with breakpoints) has N intervals of lengths
``ds_k = s_{k+1} - s_k``; a zero-length interval (a doubled node, `SCvxOptions.control_jumps`)
has the identity flow and lets an FOH control jump there. The control is held between the
nodes, first order (FOH)::

    u(s) = (1 - th) u_k + th u_{k+1},   s = s_k + th ds_k,  th in [0, 1]

or zero order (ZOH, ``u(s) = u_k``). On each interval the nonlinear flow and the running-cost
integral are propagated by M classical RK4 steps (the *discrete map*)::

    (x_{k+1}, l_k) = F(x_k, u_k, u_{k+1}, sigma),
    dx/dth = sigma ds_k f(t, x, u(th)),   dl/dth = sigma ds_k L(t, x, u(th)),   l(0) = 0

The linearisation of the dynamics about a reference ``(xb, ub, sigmab)`` is
``x_{k+1} ~ F_k + A_k dx_k + Bm_k du_k + Bp_k du_{k+1} + S_k dsigma`` with
``A_k = dF/dx_k``, ``Bm_k = dF/du_k``, ``Bp_k = dF/du_{k+1}`` (zero for ZOH) and
``S_k = dF/dsigma``, taken by CasADi AD through the RK4 steps. For an explicit Runge-Kutta
method, differentiating the scheme is the same as applying the scheme to the variational
equations (internal numerical differentiation, Bock 1981)::

    dPhi/dth = sigma ds f_x Phi,        Phi(0) = I
    dBm/dth  = sigma ds (f_x Bm + f_u (1 - th)),   dBp/dth = sigma ds (f_x Bp + f_u th)
    dS/dth   = sigma ds f_x S + ds (f + sigma s f_t)

so ``A_k, Bm_k, Bp_k, S_k`` are the FOH sensitivities of Malyuta et al. 2022 (Sec. "Discretize")
integrated on the same RK4 grid as the flow, exact to rounding for that grid (no finite
differences). The residual of the linear model at the reference is the defect
``d_k = F(xb_k, ub_k, ub_{k+1}, sigmab) - xb_{k+1}``. All N intervals are evaluated by one
CasADi ``Function.map`` call per iteration.

References
----------
D. Malyuta, T. P. Reynolds, M. Szmuk, T. Lew, R. Bonalli, M. Pavone, B. Acikmese, "Convex
optimization for trajectory generation", IEEE Control Systems Magazine 42(5), 2022
(arXiv:2106.09125), Sec. "Discretization" (FOH, time dilation).
H. G. Bock, "Numerical treatment of inverse problems in chemical reaction kinetics", 1981
(internal numerical differentiation).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ocp.problem import OptimalControlProblem

__all__ = ["Discretization", "Evaluation", "Linearization", "HOLDS"]

HOLDS = ("foh", "zoh")


@dataclass(frozen=True, eq=False)
class Linearization:
    """The discrete model about one reference, physical units.

    Shapes: ``F`` (n_x, N) propagated states, ``l`` (N,) interval costs, ``A`` (N, n_x, n_x),
    ``Bm``/``Bp`` (N, n_x, n_u), ``S`` (N, n_x), ``dl`` (N, n_w) gradient of l_k in
    ``w = (x_k, u_k, u_{k+1}, sigma)``; node data ``g`` (n_g, N+1), ``Gx`` (N+1, n_g, n_x),
    ``Gu`` (N+1, n_g, n_u), ``Gs`` (n_g, N+1) (d g / d sigma through t = sigma s),
    ``HL`` (N+1, n_z, n_z) Hessian of the Hamiltonian ``L + lam_k^T f`` in (x, u) at the
    nodes (``lam_k`` from the dynamics multipliers),
    ``Hg`` (N+1, n_z, n_z) Hessian of ``yg_k^T g_k`` in (x, u) (None without g); terminal
    ``phi``, ``dphi_x`` (n_x,), ``dphi_s``, ``Hphi`` (n_x, n_x) Hessian of ``phi + yh^T h``,
    ``h`` (n_h,), ``Hx`` (n_h, n_x), ``Hs`` (n_h,).
    """

    F: np.ndarray
    l: np.ndarray
    A: np.ndarray
    Bm: np.ndarray
    Bp: np.ndarray
    S: np.ndarray
    dl: np.ndarray
    g: np.ndarray
    Gx: np.ndarray
    Gu: np.ndarray
    Gs: np.ndarray
    HL: np.ndarray
    Hg: np.ndarray | None
    phi: float
    dphi_x: np.ndarray
    dphi_s: float
    Hphi: np.ndarray
    h: np.ndarray
    Hx: np.ndarray
    Hs: np.ndarray


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The nonlinear quantities of one trajectory ``(X, U, sigma)`` of the discrete problem.

    Attributes
    ----------
    defects : ndarray, shape (n_x, N)
        ``F(x_k, u_k, u_{k+1}, sigma) - x_{k+1}`` (zero on a dynamically feasible iterate).
    cost : float
        The discrete cost ``phi(tf, x_N) + sum_k l_k`` (problem units).
    g : ndarray, shape (n_g, N+1)
        Path constraints at the nodes (feasible where <= 0).
    h : ndarray, shape (n_h,)
        Terminal constraints (feasible where = 0).
    """

    defects: np.ndarray
    cost: float
    g: np.ndarray
    h: np.ndarray


def _rk4_interval(problem, x, uk, uk1, sigma, s0, ds, steps, hold):
    """The discrete map F of one interval (module docstring), as SX expressions."""
    fn = problem.functions
    p = ca.DM(problem.parameter_values)

    def rhs(th, xv):
        u = uk if hold == "zoh" else (1 - th) * uk + th * uk1
        t = sigma * (s0 + th * ds)
        return ca.vertcat(sigma * ds * fn.f(t, xv, u, p), sigma * ds * fn.L(t, xv, u, p))

    y = ca.vertcat(x, 0)
    n = x.shape[0]
    dth = 1.0 / steps
    for i in range(steps):
        th = i * dth
        k1 = rhs(th, y[:n])
        k2 = rhs(th + dth / 2, y[:n] + dth / 2 * k1[:n])
        k3 = rhs(th + dth / 2, y[:n] + dth / 2 * k2[:n])
        k4 = rhs(th + dth, y[:n] + dth * k3[:n])
        y = y + dth / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y[:n], y[n]


class Discretization:
    """CasADi Functions of the discrete map, its Jacobians and the node data, mapped over N.

    Built once per (problem, mesh, hold, steps); `linearize` evaluates everything about a
    reference in one mapped call per function. ``mesh``: the normalized nodes (N + 1,),
    nondecreasing from 0 to 1 (`SCvxOptions.mesh`).
    """

    def __init__(self, problem: OptimalControlProblem, mesh: np.ndarray, hold: str, steps: int):
        self.problem = problem
        self.s = np.asarray(mesh, dtype=float)
        self.ds = np.diff(self.s)  # interval lengths (N,), zero at a doubled node
        self.N = N = self.ds.size
        self.hold = hold
        n_x, n_u = problem.n_x, problem.n_u
        self.n_x, self.n_u = n_x, n_u
        x = ca.SX.sym("x", n_x)
        uk = ca.SX.sym("uk", n_u)
        uk1 = ca.SX.sym("uk1", n_u)
        sigma = ca.SX.sym("sigma")
        s0 = ca.SX.sym("s0")
        ds = ca.SX.sym("ds")  # an input, not a constant: one Function for any mesh
        xn, ln = _rk4_interval(problem, x, uk, uk1, sigma, s0, ds, steps, hold)
        w = ca.vertcat(x, uk, uk1, sigma)
        jac = ca.jacobian(ca.vertcat(xn, ln), w)
        ins = [x, uk, uk1, sigma, s0, ds]
        self._step = ca.Function("scp_step", ins, [xn])
        self._flow = ca.Function("scp_flow", ins, [xn, ln]).map(N)
        self._lin = ca.Function("scp_lin", ins, [xn, ln, jac]).map(N)
        fn = problem.functions
        p = ca.DM(problem.parameter_values)
        u = ca.SX.sym("u", n_u)
        z = ca.vertcat(x, u)
        t = sigma * s0  # node time
        gx = fn.g(t, x, u, p)
        self.n_g = gx.shape[0]
        yg = ca.SX.sym("yg", self.n_g)
        # Curvature of the subproblem's model: the Hessian in (x, u) of the Hamiltonian
        # L + lam^T f (+ yg^T g) at the nodes; weighted by sigma ds (trapezoid) it is the
        # O(h) approximation of the interval Lagrangian's Hessian l_k + y_k^T F_k, at the cost
        # of one node map (AD through the RK4 steps cost 2x the whole linearisation)
        lam = ca.SX.sym("lam", n_x)
        ham = fn.L(t, x, u, p) + ca.dot(lam, fn.f(t, x, u, p))
        self._node = ca.Function(
            "scp_node",
            [x, u, sigma, s0],
            [gx, ca.jacobian(gx, x), ca.jacobian(gx, u), ca.jacobian(gx, sigma)],
        ).map(N + 1)
        self._ghess = ca.Function(
            "scp_ghess", [x, u, sigma, s0, yg], [ca.hessian(ca.dot(yg, gx), z)[0]]
        ).map(N + 1)
        self._hham = ca.Function("scp_hham", [x, u, sigma, s0, lam], [ca.hessian(ham, z)[0]]).map(
            N + 1
        )
        self._g = ca.Function("scp_g", [x, u, sigma, s0], [gx]).map(N + 1)
        phi = fn.phi(sigma, x, p)
        h = fn.h(sigma, x, p)
        self.n_h = h.shape[0]
        yh = ca.SX.sym("yh", self.n_h)
        self._terminal = ca.Function(
            "scp_terminal",
            [x, sigma, yh],
            [phi, ca.gradient(phi, x), ca.gradient(phi, sigma),
             ca.hessian(phi + ca.dot(yh, h), x)[0], h, ca.jacobian(h, x), ca.jacobian(h, sigma)],
        )  # fmt: skip
        self._terminal_value = ca.Function("scp_terminal_value", [x, sigma], [phi, h])

    # -- evaluation ---------------------------------------------------------------------
    def _split(self, X, U, sigma):
        N = self.N
        return X[:, :N], U[:, :N], U[:, 1:], float(sigma), self.s[:N], self.ds

    def simulate(self, x0: np.ndarray, U: np.ndarray, sigma: float) -> np.ndarray:
        """States (n_x, N+1) of the discrete map from x0 under the controls U."""
        X = np.zeros((self.n_x, self.N + 1))
        X[:, 0] = x0
        for k in range(self.N):
            step = self._step(X[:, k], U[:, k], U[:, k + 1], sigma, self.s[k], self.ds[k])
            X[:, k + 1] = np.array(step).ravel()
        return X

    def evaluate(self, X: np.ndarray, U: np.ndarray, sigma: float) -> Evaluation:
        """Nonlinear quantities of a trajectory (`Evaluation`)."""
        xn, ln = self._flow(*self._split(X, U, sigma))
        g = np.array(self._g(X, U, float(sigma), self.s)) if self.n_g else np.zeros((0, self.N + 1))
        phi, h = self._terminal_value(X[:, -1], float(sigma))
        return Evaluation(
            defects=np.array(xn) - X[:, 1:],
            cost=float(phi) + float(np.sum(np.array(ln))),
            g=g.reshape(self.n_g, self.N + 1),
            h=np.array(h).ravel(),
        )

    def linearize(self, X, U, sigma, y=None, yg=None, yh=None) -> Linearization:
        """The discrete model about the reference ``(X, U, sigma)``: shapes in `Linearization`.

        ``y`` (n_x, N), ``yg`` (n_g, N+1), ``yh`` (n_h,): multipliers (physical units) of the
        dynamics, path and terminal constraints weighting the curvature ``HL`` (Hamiltonian
        Hessians at the nodes), ``Hg`` and ``Hphi``; zero by default (the cost's own
        Hessian).
        """
        N, n_x, n_u = self.N, self.n_x, self.n_u
        n_g, n_z = self.n_g, n_x + n_u
        y = np.zeros((n_x, N)) if y is None else y
        yg = np.zeros((n_g, N + 1)) if yg is None else yg
        yh = np.zeros(self.n_h) if yh is None else yh
        args = self._split(X, U, sigma)
        xn, ln, jac = self._lin(*args)
        n_w = n_x + 2 * n_u + 1
        J = np.array(jac).reshape(n_x + 1, n_w, N, order="F").transpose(2, 0, 1)
        gx, Gx, Gu, Gs = self._node(X, U, float(sigma), self.s)
        phi, dpx, dps, Hp, h, Hx, Hs = self._terminal(X[:, -1], float(sigma), yh)

        def stack(M, rows, cols):
            return np.array(M).reshape(rows, cols, N + 1, order="F").transpose(2, 0, 1)

        Hg = stack(self._ghess(X, U, float(sigma), self.s, yg), n_z, n_z) if n_g else None
        # node costate ~ the multiplier of the defect ending there (y_k ~ p(t_{k+1}))
        lam = np.column_stack([y[:, :1], y])
        HL = stack(self._hham(X, U, float(sigma), self.s, lam), n_z, n_z)

        return Linearization(
            F=np.array(xn),
            l=np.array(ln).ravel(),
            A=J[:, :n_x, :n_x],
            Bm=J[:, :n_x, n_x : n_x + n_u],
            Bp=J[:, :n_x, n_x + n_u : n_x + 2 * n_u],
            S=J[:, :n_x, -1],
            dl=J[:, n_x, :],
            g=np.array(gx).reshape(n_g, N + 1),
            Gx=stack(Gx, n_g, n_x),
            Gu=stack(Gu, n_g, n_u),
            Gs=np.array(Gs).reshape(n_g, N + 1),
            HL=HL,
            Hg=Hg,
            phi=float(phi),
            dphi_x=np.array(dpx).ravel(),
            dphi_s=float(dps),
            Hphi=np.array(Hp),
            h=np.array(h).ravel(),
            Hx=np.array(Hx).reshape(self.n_h, n_x),
            Hs=np.array(Hs).ravel(),
        )
