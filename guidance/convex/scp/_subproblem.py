"""The convex subproblem of SCvx / PTR: one DPP CVXPY problem, built once, re-solved by Clarabel.

Decision variables are *scaled deviations* from the reference ``(xb, ub, sigmab)``::

    x_k = xb_k + Dx xi_k,   u_k = ub_k + Du mu_k,   sigma = sigmab + s_sigma zeta

so that every coefficient that changes between iterations multiplies a variable or stands
alone (CVXPY's DPP rules; a product of a parameter with the reference would not be DPP). The
subproblem (Mao et al. 2016, problem 3; Malyuta et al. 2022, Eq. 46)::

    min  c^T w + 1/2 sum_k ||C_k (xi_k, mu_k)||^2 + 1/2 ||C_f xi_N||^2
         + lam (sum |nu| + sum s + sum |nu_h|)     [+ w_tr sum_k w_k ||(xi_k, mu_k)||^2  (PTR)]
    s.t. xi_{k+1} = At_k xi_k + Bmt_k mu_k + Bpt_k mu_{k+1} + St_k zeta + dt_k + nu_k
         xi_0 = Dx^-1 (x0 - xb_0)
         (g_k + Gx_k Dx xi_k + Gu_k Du mu_k + Gs_k s_sigma zeta) / s_g <= s_k,  s_k >= 0
         (h + Hx Dx xi_N + Hs s_sigma zeta) / s_h = nu_h
         box on ub + Du mu, bounds on sigmab + s_sigma zeta
         |xi|, |mu|, |zeta| <= r                         (SCvx: hard trust region, inf-norm)

with ``At_k = Dx^-1 A_k Dx`` etc. (scaled sensitivities), ``dt_k = Dx^-1 d_k`` the scaled defect,
``c`` the exact gradient of the discrete cost and ``C_k^T C_k`` the PSD part of the interval
curvature in ``(z_k, z_{k+1})``, ``z = (x, u)``: the mean node Hessian of the Hamiltonian
``L + lam^T f`` (multipliers of the previous subproblem; zero at the first, which leaves the
cost's own) integrated against the hold's interpolation (the consistent mass matrix: FOH
couples u_k and u_{k+1}; lumping it on the nodes overestimates the curvature of the
alternating mode threefold and slows the iteration), plus the node Hessians of ``yg^T g``;
``C_f`` likewise for ``phi + yh^T h``. Each matrix-valued coefficient is one Parameter
holding, column by column, (rows, nodes) blocks, and a product ``M_k v_k`` over all nodes is
``sum_j M[:, j, :] * v[j, :]`` (elementwise, with broadcasting), which keeps the expression
tree -- and CVXPY's one-time canonicalisation -- small for any N.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

__all__ = ["Step", "Subproblem", "SubproblemSolve", "path_duals"]


@dataclass(frozen=True, eq=False)
class Step:
    """The solution of one subproblem: a step from the reference, in scaled units.

    Attributes
    ----------
    xi : ndarray, shape (n_x, N+1)
        State step ``Dx^-1 (x - xb)``.
    mu : ndarray, shape (n_u, N+1)
        Control step ``Du^-1 (u - ub)``.
    zeta : float
        Time-dilation step ``(sigma - sigmab) / s_sigma`` (0 with tf held).
    virtual_control : float
        ``sum |nu|`` of the dynamics' virtual control.
    model : float
        The convex cost model at the step (scaled cost units, without the penalty).
    penalty : float
        The l1 penalty's argument: virtual control plus the path and terminal buffers.
    """

    xi: np.ndarray
    mu: np.ndarray
    zeta: float
    virtual_control: float
    model: float
    penalty: float


@dataclass(frozen=True, eq=False)
class SubproblemSolve:
    """What one Clarabel solve of the subproblem returned.

    Attributes
    ----------
    raw_status : str
        CVXPY's status (``"solver_error"`` when Clarabel raised).
    solve_time : float
        Clarabel's own solve time [s].
    iterations : int or None
        Clarabel's iterations.
    step : Step or None
        The solution, when the status is optimal (or optimal_inaccurate).
    """

    raw_status: str
    solve_time: float
    iterations: int | None
    step: Step | None


def path_duals(duals: dict, sc) -> np.ndarray:
    """The path rows' multipliers in physical units, from a subproblem's raw CVXPY duals.

    Parameters
    ----------
    duals : dict of str -> ndarray
        CVXPY's ``dual_value`` per constraint name (`ScpResult.duals`); ``duals["path"]``
        (n_g, N+1) is that of the scaled rows ``(g_k + ...) / s_g <= s_k`` (>= 0).
    sc : _Scaling
        The subproblem's scaling (``sc.cost`` = s_J, ``sc.g`` (n_g,) = s_g).

    Returns
    -------
    ndarray, shape (n_g, N+1)
        ``yg`` of the physical Lagrangian ``J + sum_k yg_k^T g(x_k, u_k) + ...`` (CVXPY's
        term ``yg~^T (g / s_g - s)`` of ``J / s_J + ...`` times s_J: ``yg = s_J yg~ / s_g``;
        ``yg >= 0``). Each column is the multiplier of the constraint at one node, a discrete
        measure (the integral of the continuous multiplier over the node's cell), not a
        density. Shape (0, 0) without path rows.
    """
    if "path" not in duals:
        return np.zeros((0, 0))
    return sc.cost * np.asarray(duals["path"], dtype=float) / np.asarray(sc.g)[:, None]


# Weight of SCvx's proximal regularisation, in scaled-cost units per unit scaled step.
_PROXIMAL = 1e-6


def _psd_factor(H: np.ndarray) -> np.ndarray:
    """``C`` with ``C^T C`` the PSD part of the symmetric matrices ``H`` (..., n, n)."""
    Hs = 0.5 * (H + np.swapaxes(H, -1, -2))
    lam, V = np.linalg.eigh(Hs)
    return np.sqrt(np.clip(lam, 0.0, None))[..., :, None] * np.swapaxes(V, -1, -2)


# sqrt of the linear element's mass [[1/3, 1/6], [1/6, 1/3]] (eigenvalues 1/2, 1/6)
_MASS_FACTOR = np.diag(np.sqrt([0.5, 1 / 6])) @ (np.array([[1.0, 1.0], [1.0, -1.0]]) / np.sqrt(2))


def _interval_mass(n_x: int, n_u: int, hold: str) -> np.ndarray:
    """``int_0^1 phi_a phi_b dth`` for the block (z_k, z_{k+1}), z = (x, u): the states are
    interpolated linearly (1 - th, th), the control by the hold (FOH linear, ZOH (1, 0))."""
    lin = np.array([[1 / 3, 1 / 6], [1 / 6, 1 / 3]])
    const = np.array([[1.0, 0.0], [0.0, 0.0]])
    mixed = np.array([[0.5, 0.0], [0.5, 0.0]])  # rows: linear basis, cols: constant basis
    n_z = n_x + n_u
    M = np.zeros((2 * n_z, 2 * n_z))
    kind = ["lin"] * n_x + ["lin" if hold == "foh" else "const"] * n_u
    for a in range(n_z):
        for b in range(n_z):
            if kind[a] == kind[b]:
                m = lin if kind[a] == "lin" else const
            else:
                m = mixed if kind[a] == "lin" else mixed.T
            M[np.ix_([a, n_z + a], [b, n_z + b])] = m
    return M


def _packed(M: np.ndarray) -> np.ndarray:
    """(nodes, rows, cols) -> (cols * rows, nodes): column j's block is rows j*rows.."""
    nodes, rows, cols = M.shape
    return np.ascontiguousarray(M.transpose(2, 1, 0).reshape(cols * rows, nodes))


class Subproblem:
    """The DPP subproblem for one (problem structure, N, algorithm); see the module docstring."""

    def __init__(
        self, *, n_x: int, n_u: int, N: int, n_g: int, n_h: int, free: bool, hold: str,
        lower: np.ndarray, upper: np.ndarray, algorithm: str, lam: float,
        ds: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        self.n_x, self.n_u, self.N, self.n_g, self.n_h = n_x, n_u, N, n_g, n_h
        # the normalized interval lengths (N,): the curvature's and PTR's quadrature weights
        self.ds = np.full(N, 1.0 / N) if ds is None else np.asarray(ds, dtype=float)
        self.free, self.hold, self.algorithm = free, hold, algorithm
        self.ilo = np.flatnonzero(np.isfinite(lower))
        self.ihi = np.flatnonzero(np.isfinite(upper))
        self.params: dict[str, cp.Parameter] = {}
        self.constraints: dict[str, cp.Constraint] = {}
        self.xi = cp.Variable((n_x, N + 1), name="xi")
        self.mu = cp.Variable((n_u, N + 1), name="mu")
        self.nu = cp.Variable((n_x, N), name="nu")
        self.zeta = cp.Variable(name="zeta") if free else None
        # the path and terminal buffers, when the problem has those constraints
        self.sg: cp.Variable | None = None
        self.nh: cp.Variable | None = None
        self._dynamics_and_box()
        penalty = cp.sum(cp.abs(self.nu)) + self._path_and_terminal()
        self._mass = _interval_mass(n_x, n_u, hold)
        model = self._cost_model()
        objective = model + lam * penalty + self._trust_term()
        self.model, self.penalty, self.lam = model, penalty, lam
        C = self.constraints
        self.problem = cp.Problem(cp.Minimize(objective), list(C.values()))
        if not self.problem.is_dpp():  # pragma: no cover - a modelling error of ours
            raise RuntimeError("the SCP subproblem is not DPP")
        # canonicalise once now (placeholder values) so that every solve is a re-solve
        for prm in self.params.values():
            prm.value = np.zeros(prm.shape) if prm.shape else 0.0
        self.problem.get_problem_data(cp.CLARABEL)

    # -- construction -----------------------------------------------------------------------
    def _par(self, name: str, shape: tuple[int, ...] | int, **kw: bool) -> cp.Parameter:
        self.params[name] = cp.Parameter(shape, name=name, **kw)
        return self.params[name]

    def _packed(self, name: str, cols: int, rows: int, nodes: int) -> list:
        """One Parameter (cols * rows, nodes) for a matrix per node, sliced by column:
        one value assignment (and one validation) per iteration instead of ``cols``."""
        M = self._par(name, (cols * rows, nodes))
        return [M[j * rows : (j + 1) * rows, :] for j in range(cols)]

    def _dynamics_and_box(self) -> None:
        """The linearised dynamics with virtual control, x0, the hold, the control box and
        the bounds of a free sigma's step."""
        n_x, n_u, N, C = self.n_x, self.n_u, self.N, self.constraints
        xi, mu, zeta = self.xi, self.mu, self.zeta
        rhs = self._par("d", (n_x, N)) + self.nu
        for j, Aj in enumerate(self._packed("A", n_x, n_x, N)):
            rhs = rhs + cp.multiply(Aj, xi[j : j + 1, :N])
        for j, Bj in enumerate(self._packed("Bm", n_u, n_x, N)):
            rhs = rhs + cp.multiply(Bj, mu[j : j + 1, :N])
        if self.hold == "foh":
            for j, Bj in enumerate(self._packed("Bp", n_u, n_x, N)):
                rhs = rhs + cp.multiply(Bj, mu[j : j + 1, 1:])
        if zeta is not None:
            rhs = rhs + cp.multiply(self._par("S", (n_x, N)), zeta)
        C["dynamics"] = xi[:, 1:] == rhs
        C["initial"] = xi[:, 0] == self._par("xi0", n_x)
        if self.hold == "zoh":  # the node-N control repeats the last hold (it enters g_N only)
            C["hold"] = mu[:, N] - mu[:, N - 1] == self._par("dhold", n_u)
        if self.ilo.size:
            C["control_lower"] = mu[self.ilo, :] >= self._par("mu_lo", (self.ilo.size, N + 1))
        if self.ihi.size:
            C["control_upper"] = mu[self.ihi, :] <= self._par("mu_hi", (self.ihi.size, N + 1))
        if zeta is not None:
            C["final_time_lower"] = zeta >= self._par("zeta_lo", ())
            C["final_time_upper"] = zeta <= self._par("zeta_hi", ())

    def _path_and_terminal(self) -> cp.Expression | float:
        """The linearised g <= s and h = nu_h rows; returns the sum of their buffers."""
        n_x, n_u, N, n_g, n_h = self.n_x, self.n_u, self.N, self.n_g, self.n_h
        xi, mu, zeta, C = self.xi, self.mu, self.zeta, self.constraints
        penalty: cp.Expression | float = 0.0
        if n_g:
            self.sg = cp.Variable((n_g, N + 1), nonneg=True, name="s_g")
            lin_g = self._par("g", (n_g, N + 1))
            for j, Gj in enumerate(self._packed("Gx", n_x, n_g, N + 1)):
                lin_g = lin_g + cp.multiply(Gj, xi[j : j + 1, :])
            for j, Gj in enumerate(self._packed("Gu", n_u, n_g, N + 1)):
                lin_g = lin_g + cp.multiply(Gj, mu[j : j + 1, :])
            if zeta is not None:
                lin_g = lin_g + cp.multiply(self._par("Gs", (n_g, N + 1)), zeta)
            C["path"] = lin_g <= self.sg
            penalty = penalty + cp.sum(self.sg)
        if n_h:
            self.nh = cp.Variable(n_h, name="nu_h")
            lin_h = self._par("h", n_h) + self._par("Hx", (n_h, n_x)) @ xi[:, N]
            if zeta is not None:
                lin_h = lin_h + self._par("Hs", n_h) * zeta
            C["terminal"] = lin_h == self.nh
            penalty = penalty + cp.sum(cp.abs(self.nh))
        return penalty

    def _cost_model(self) -> cp.Expression:
        """The cost's convex model: exact gradient plus the PSD curvature (module docstring)."""
        n_x, n_u, N, xi, mu = self.n_x, self.n_u, self.N, self.xi, self.mu
        # interval blocks (z_k, z_{k+1}), z = (xi, mu): the curvature's rows
        rows = [xi[j : j + 1, :N] for j in range(n_x)] + [mu[j : j + 1, :N] for j in range(n_u)]
        rows += [xi[j : j + 1, 1:] for j in range(n_x)] + [mu[j : j + 1, 1:] for j in range(n_u)]
        n_b = 2 * (n_x + n_u)
        W: cp.Expression | float = 0.0
        for Cj, row in zip(self._packed("C", n_b, n_b, N), rows, strict=True):
            W = W + cp.multiply(Cj, row)
        model = (
            cp.sum(cp.multiply(self._par("cx", (n_x, N + 1)), xi))
            + cp.sum(cp.multiply(self._par("cu", (n_u, N + 1)), mu))
            + 0.5 * cp.sum_squares(W)
            + 0.5 * cp.sum_squares(self._par("Cf", (n_x, n_x)) @ xi[:, N])
        )
        if self.zeta is not None:
            model = model + self._par("cs", ()) * self.zeta
        return model

    def _trust_term(self) -> cp.Expression:
        """SCvx: the hard trust region (and a tiny proximal term); PTR: the step penalty."""
        xi, mu, N, C = self.xi, self.mu, self.N, self.constraints
        if self.algorithm == "scvx":
            r = self._par("radius", (), nonneg=True)
            # two linear inequalities per entry (|.| would add as many auxiliary variables)
            C["trust_xi_upper"], C["trust_xi_lower"] = xi <= r, -r <= xi
            C["trust_mu_upper"], C["trust_mu_lower"] = mu <= r, -r <= mu
            # a proximal term far below the cost's scale: a subproblem whose model is linear
            # (Mars: terminal cost -m(tf), no running cost, first iterate) is an LP with
            # degenerate faces on which Clarabel's gap stalls (NumericalError at N = 50);
            # it vanishes with the step, so the fixed point is unchanged
            return _PROXIMAL * (cp.sum_squares(xi) + cp.sum_squares(mu)) / N
        # trapezoidal weights in s (SCPToolbox: w_tr trapz(eta, t)): the penalty is the
        # integral of the squared scaled step, independent of N (and of the mesh)
        wtr = self._par("w_tr", (), nonneg=True)
        w = np.zeros(N + 1)
        w[:-1] += 0.5 * self.ds
        w[1:] += 0.5 * self.ds
        sq = np.sqrt(w)[None, :]
        step = cp.sum_squares(cp.multiply(sq, xi)) + cp.sum_squares(cp.multiply(sq, mu))
        if self.zeta is not None:  # a released sigma's step is penalised like the others
            step = step + cp.square(self.zeta)
        return wtr * step

    # -- parameters from a linearisation ---------------------------------------------------
    def set_reference(
        self, lin, X, U, sigma, x0, sc, lower, upper, zeta_fixed=0.0, zeta_bounds=None
    ) -> None:
        """Write the scaled coefficients of the linearisation ``lin`` about ``(X, U, sigma)``.

        ``zeta_fixed``: the scaled change of sigma this subproblem makes (0 holds tf at the
        reference's; a nonzero value moves tf with the first-order correction S_k dsigma of
        the states, the predictor of the tf search). ``zeta_bounds`` ``(lo, hi)``, if given,
        replaces it: sigma is a variable of the subproblem within those scaled bounds (time
        dilation, `SCvxOptions.free_time`).
        """
        N = self.N
        Dx, Du, ss = sc.x, sc.u, sc.sigma
        iDx = 1.0 / Dx
        A = iDx[None, :, None] * lin.A * Dx[None, None, :]
        self._assign("A", _packed(A))
        Bm = iDx[None, :, None] * lin.Bm * Du[None, None, :]
        self._assign("Bm", _packed(Bm))
        if self.hold == "foh":
            Bp = iDx[None, :, None] * lin.Bp * Du[None, None, :]
            self._assign("Bp", _packed(Bp))
        else:
            self._assign("dhold", (U[:, N - 1] - U[:, N]) / Du)
        if self.free:
            self._assign("S", (lin.S * iDx[None, :] * ss).T)
            lo, hi = (zeta_fixed, zeta_fixed) if zeta_bounds is None else zeta_bounds
            self._assign("zeta_lo", lo)
            self._assign("zeta_hi", hi)
        self._assign("d", iDx[:, None] * (lin.F - X[:, 1:]))
        self._assign("xi0", iDx * (x0 - X[:, 0]))
        if self.ilo.size:
            self._assign("mu_lo", (lower[self.ilo, None] - U[self.ilo]) / Du[self.ilo, None])
        if self.ihi.size:
            self._assign("mu_hi", (upper[self.ihi, None] - U[self.ihi]) / Du[self.ihi, None])
        if self.n_g:
            ig = 1.0 / sc.g
            self._assign("g", ig[:, None] * lin.g)
            Gx = ig[None, :, None] * lin.Gx * Dx[None, None, :]
            self._assign("Gx", _packed(Gx))
            Gu = ig[None, :, None] * lin.Gu * Du[None, None, :]
            self._assign("Gu", _packed(Gu))
            if self.free:
                self._assign("Gs", ig[:, None] * lin.Gs * ss)
        if self.n_h:
            ih = 1.0 / sc.h
            self._assign("h", ih * lin.h)
            self._assign("Hx", ih[:, None] * lin.Hx * Dx[None, :])
            if self.free:
                self._assign("Hs", ih * lin.Hs * ss)
        self._set_cost(lin, sigma, sc)

    def _set_cost(self, lin, sigma, sc) -> None:
        N, n_x, n_u = self.N, self.n_x, self.n_u
        Dx, Du, sJ = sc.x, sc.u, sc.cost
        cx = np.zeros((n_x, N + 1))
        cu = np.zeros((n_u, N + 1))
        cx[:, :N] = lin.dl[:, :n_x].T
        cx[:, N] += lin.dphi_x
        cu[:, :N] = lin.dl[:, n_x : n_x + n_u].T
        cu[:, 1:] += lin.dl[:, n_x + n_u : n_x + 2 * n_u].T
        self._assign("cx", cx * Dx[:, None] / sJ)
        self._assign("cu", cu * Du[:, None] / sJ)
        if self.free:
            self._assign("cs", (float(np.sum(lin.dl[:, -1])) + lin.dphi_s) * sc.sigma / sJ)
        n_z = n_x + n_u
        # interval curvature: the mean of the node Hessians of the Hamiltonian, integrated
        # against the hold's interpolation (consistent mass), times sigma ds
        Hmean = 0.5 * (lin.HL[:-1] + lin.HL[1:])  # (N, n_z, n_z)
        h = (sigma * self.ds)[:, None, None]  # interval lengths [s]
        Hb = np.tile(Hmean, (1, 2, 2)) * self._mass[None] * h
        Hf = lin.Hphi.copy()
        if lin.Hg is not None:  # node curvature of the path constraints (not integrated)
            Hb[:, :n_z, :n_z] += lin.Hg[:N]
            Hb[-1, n_z:, n_z:] += lin.Hg[N]
        Dz = np.concatenate([Dx, Du, Dx, Du])
        if self.hold == "foh" and lin.Hg is None:
            # Hb = kron(mass, Hmean) sigma ds_k: its PSD factor is kron(sqrt(mass), C(Hmean)),
            # one n_z-sized eigendecomposition per interval instead of one of size 2 n_z
            Dn = Dz[:n_z]
            Cm = _psd_factor(Hmean * Dn[None, :, None] * Dn[None, None, :] * h / sJ)
            C = np.einsum("ab,kij->kaibj", _MASS_FACTOR, Cm).reshape(N, 2 * n_z, 2 * n_z)
        else:
            C = _psd_factor(Hb * Dz[None, :, None] * Dz[None, None, :] / sJ)
        self._assign("C", _packed(C))
        self._assign("Cf", _psd_factor(Dx[:, None] * Hf * Dx[None, :] / sJ))

    def multipliers(self, sc) -> dict:
        """Duals of the last solve in physical units of the Lagrangian ``J + y^T F + ...``:
        ``y`` (n_x, N) of the dynamics, ``yg`` (n_g, N+1) of g, ``yh`` (n_h,) of h.

        CVXPY's Lagrangian is ``J / s_J + y~^T (xi_{k+1} - Dx^-1 F_k - ...) + yg~ (g / s_g -
        s) + yh~ (h / s_h - nu_h)``; multiplying by s_J gives ``y = -s_J y~ / Dx``,
        ``yg = s_J yg~ / s_g``, ``yh = s_J yh~ / s_h``.
        """
        C = self.constraints
        if C["dynamics"].dual_value is None:
            return {}
        out = {"y": -sc.cost * np.asarray(C["dynamics"].dual_value) / sc.x[:, None]}
        if self.n_g:
            out["yg"] = sc.cost * np.asarray(C["path"].dual_value) / sc.g[:, None]
        if self.n_h:
            out["yh"] = sc.cost * np.asarray(C["terminal"].dual_value).ravel() / sc.h
        return out

    def set_weight(self, value: float) -> None:
        """The trust radius r (SCvx) or the trust-region penalty weight w_tr (PTR)."""
        key = "radius" if self.algorithm == "scvx" else "w_tr"
        self.params[key].value = float(value)

    # -- solve -----------------------------------------------------------------------------
    def solve(self, clarabel_kwargs: dict) -> SubproblemSolve:
        """Solve with Clarabel (`SubproblemSolve`: its status, time and, if solved, the step)."""
        try:
            # warm_start with presolve off: CVXPY updates the cached Clarabel solver's data in
            # place (the same sparsity every iteration) instead of setting it up again
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "inaccurate": the status says so
                self.problem.solve(solver=cp.CLARABEL, warm_start=True, **clarabel_kwargs)
            raw = self.problem.status
        except cp.error.SolverError:
            raw = "solver_error"
        st = self.problem.solver_stats
        step = None
        if raw in ("optimal", "optimal_inaccurate") and self.xi.value is not None:
            xi, mu = np.asarray(self.xi.value), np.asarray(self.mu.value)
            zeta = float(np.asarray(self.zeta.value)) if self.zeta is not None else 0.0
            vc = float(np.sum(np.abs(np.asarray(self.nu.value))))
            penalty = vc
            for buffer in (self.sg, self.nh):  # the path and terminal buffers, if any
                if buffer is not None:
                    penalty += float(np.sum(np.abs(np.asarray(buffer.value))))
            step = Step(
                xi=xi, mu=mu, zeta=zeta, virtual_control=vc, model=self._model(xi, mu, zeta),
                penalty=penalty,
            )  # fmt: skip
        return SubproblemSolve(
            raw_status=raw,
            solve_time=float(st.solve_time or 0.0) if st is not None else 0.0,
            iterations=st.num_iters if st is not None else None,
            step=step,
        )

    def _model(self, xi: np.ndarray, mu: np.ndarray, zeta: float) -> float:
        """The model cost at the solution, in numpy (CVXPY's expression evaluation of the
        same quantity costs a sixth of Clarabel's solve time)."""

        def value(name: str) -> np.ndarray:
            return np.asarray(self.params[name].value)

        z = np.vstack([xi[:, :-1], mu[:, :-1], xi[:, 1:], mu[:, 1:]])
        n_b = z.shape[0]
        C = value("C").reshape(n_b, n_b, -1)  # [j, i, k] = C_k[i, j]
        W = np.einsum("jik,jk->ik", C, z)
        out = float(np.sum(value("cx") * xi) + np.sum(value("cu") * mu))
        out += 0.5 * float(np.sum(W**2)) + 0.5 * float(np.sum((value("Cf") @ xi[:, -1]) ** 2))
        if self.free:
            out += float(value("cs")) * zeta
        return out

    def _assign(self, name: str, value) -> None:
        """Set a Parameter without CVXPY's per-call validation (its attribute checks cost ~15 %
        of a Clarabel solve per iteration); shapes and finiteness are checked here."""
        prm = self.params[name]
        arr = np.asarray(value, dtype=float)
        if arr.shape != prm.shape or not np.all(np.isfinite(arr)):  # pragma: no cover
            raise RuntimeError(f"parameter {name}: shape {arr.shape}, expected {prm.shape}")
        prm.save_value(arr)
