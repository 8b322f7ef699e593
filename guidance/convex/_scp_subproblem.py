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

import cvxpy as cp
import numpy as np

__all__ = ["Subproblem"]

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

    def __init__(self, *, n_x, n_u, N, n_g, n_h, free, hold, lower, upper, algorithm, lam):
        self.n_x, self.n_u, self.N, self.n_g, self.n_h = n_x, n_u, N, n_g, n_h
        self.free, self.hold, self.algorithm = free, hold, algorithm
        self.ilo = np.flatnonzero(np.isfinite(lower))
        self.ihi = np.flatnonzero(np.isfinite(upper))
        P: dict[str, cp.Parameter] = {}

        def par(name, shape, **kw):
            P[name] = cp.Parameter(shape, name=name, **kw)
            return P[name]

        def packed(name, cols, rows, nodes):
            """One Parameter (cols * rows, nodes) for a matrix per node, sliced by column:
            one value assignment (and one validation) per iteration instead of ``cols``."""
            M = par(name, (cols * rows, nodes))
            return [M[j * rows : (j + 1) * rows, :] for j in range(cols)]

        xi = cp.Variable((n_x, N + 1), name="xi")
        mu = cp.Variable((n_u, N + 1), name="mu")
        nu = cp.Variable((n_x, N), name="nu")
        zeta = cp.Variable(name="zeta") if free else None
        self.xi, self.mu, self.nu, self.zeta = xi, mu, nu, zeta
        C: dict[str, cp.Constraint] = {}

        rhs = par("d", (n_x, N)) + nu
        for j, Aj in enumerate(packed("A", n_x, n_x, N)):
            rhs = rhs + cp.multiply(Aj, xi[j : j + 1, :N])
        for j, Bj in enumerate(packed("Bm", n_u, n_x, N)):
            rhs = rhs + cp.multiply(Bj, mu[j : j + 1, :N])
        if hold == "foh":
            for j, Bj in enumerate(packed("Bp", n_u, n_x, N)):
                rhs = rhs + cp.multiply(Bj, mu[j : j + 1, 1:])
        if free:
            rhs = rhs + cp.multiply(par("S", (n_x, N)), zeta)
        C["dynamics"] = xi[:, 1:] == rhs
        C["initial"] = xi[:, 0] == par("xi0", n_x)
        if hold == "zoh":  # the node-N control repeats the last hold (it enters g_N only)
            C["hold"] = mu[:, N] - mu[:, N - 1] == par("dhold", n_u)
        if self.ilo.size:
            C["control_lower"] = mu[self.ilo, :] >= par("mu_lo", (self.ilo.size, N + 1))
        if self.ihi.size:
            C["control_upper"] = mu[self.ihi, :] <= par("mu_hi", (self.ihi.size, N + 1))
        if free:
            C["final_time_lower"] = zeta >= par("zeta_lo", ())
            C["final_time_upper"] = zeta <= par("zeta_hi", ())
        penalty = cp.sum(cp.abs(nu))
        if n_g:
            sg = cp.Variable((n_g, N + 1), nonneg=True, name="s_g")
            lin_g = par("g", (n_g, N + 1))
            for j, Gj in enumerate(packed("Gx", n_x, n_g, N + 1)):
                lin_g = lin_g + cp.multiply(Gj, xi[j : j + 1, :])
            for j, Gj in enumerate(packed("Gu", n_u, n_g, N + 1)):
                lin_g = lin_g + cp.multiply(Gj, mu[j : j + 1, :])
            if free:
                lin_g = lin_g + cp.multiply(par("Gs", (n_g, N + 1)), zeta)
            C["path"] = lin_g <= sg
            penalty = penalty + cp.sum(sg)
            self.sg = sg
        if n_h:
            nh = cp.Variable(n_h, name="nu_h")
            lin_h = par("h", n_h) + par("Hx", (n_h, n_x)) @ xi[:, N]
            if free:
                lin_h = lin_h + par("Hs", n_h) * zeta
            C["terminal"] = lin_h == nh
            penalty = penalty + cp.sum(cp.abs(nh))
            self.nh = nh

        # interval blocks (z_k, z_{k+1}), z = (xi, mu): the curvature's rows
        rows = [xi[j : j + 1, :N] for j in range(n_x)] + [mu[j : j + 1, :N] for j in range(n_u)]
        rows += [xi[j : j + 1, 1:] for j in range(n_x)] + [mu[j : j + 1, 1:] for j in range(n_u)]
        n_b = 2 * (n_x + n_u)
        W = 0
        for Cj, row in zip(packed("C", n_b, n_b, N), rows, strict=True):
            W = W + cp.multiply(Cj, row)
        self._mass = _interval_mass(n_x, n_u, hold)
        model = (
            cp.sum(cp.multiply(par("cx", (n_x, N + 1)), xi))
            + cp.sum(cp.multiply(par("cu", (n_u, N + 1)), mu))
            + 0.5 * cp.sum_squares(W)
            + 0.5 * cp.sum_squares(par("Cf", (n_x, n_x)) @ xi[:, N])
        )
        if free:
            model = model + par("cs", ()) * zeta
        objective = model + lam * penalty
        if algorithm == "scvx":
            r = par("radius", (), nonneg=True)
            # two linear inequalities per entry (|.| would add as many auxiliary variables)
            C["trust_xi_upper"], C["trust_xi_lower"] = xi <= r, -r <= xi
            C["trust_mu_upper"], C["trust_mu_lower"] = mu <= r, -r <= mu
            # a proximal term far below the cost's scale: a subproblem whose model is linear
            # (Mars: terminal cost -m(tf), no running cost, first iterate) is an LP with
            # degenerate faces on which Clarabel's gap stalls (NumericalError at N = 50);
            # it vanishes with the step, so the fixed point is unchanged
            objective = objective + _PROXIMAL * (cp.sum_squares(xi) + cp.sum_squares(mu)) / N
        else:
            # trapezoidal weights in s (SCPToolbox: w_tr trapz(eta, t)): the penalty is the
            # integral of the squared scaled step, independent of N
            wtr = par("w_tr", (), nonneg=True)
            w = np.full(N + 1, 1.0 / N)
            w[[0, -1]] *= 0.5
            sq = np.sqrt(w)[None, :]
            step = cp.sum_squares(cp.multiply(sq, xi)) + cp.sum_squares(cp.multiply(sq, mu))
            if free:  # a released sigma's step is penalised like the others (a constant else)
                step = step + cp.square(zeta)
            objective = objective + wtr * step
        self.model, self.penalty, self.lam = model, penalty, lam
        self.params, self.constraints = P, C
        self.problem = cp.Problem(cp.Minimize(objective), list(C.values()))
        if not self.problem.is_dpp():  # pragma: no cover - a modelling error of ours
            raise RuntimeError("the SCP subproblem is not DPP")
        # canonicalise once now (placeholder values) so that every solve is a re-solve
        for prm in P.values():
            prm.value = np.zeros(prm.shape) if prm.shape else 0.0
        self.problem.get_problem_data(cp.CLARABEL)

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
        Hb = np.tile(Hmean, (1, 2, 2)) * self._mass[None] * (sigma / N)
        Hf = lin.Hphi.copy()
        if lin.Hg is not None:  # node curvature of the path constraints (not integrated)
            Hb[:, :n_z, :n_z] += lin.Hg[:N]
            Hb[-1, n_z:, n_z:] += lin.Hg[N]
        Dz = np.concatenate([Dx, Du, Dx, Du])
        if self.hold == "foh" and lin.Hg is None:
            # Hb = kron(mass, Hmean) sigma / N: its PSD factor is kron(sqrt(mass), C(Hmean)),
            # one n_z-sized eigendecomposition per interval instead of one of size 2 n_z
            Dn = Dz[:n_z]
            Cm = _psd_factor(Hmean * Dn[None, :, None] * Dn[None, None, :] * (sigma / N / sJ))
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
    def solve(self, clarabel_kwargs: dict) -> dict:
        """Solve; returns the raw CVXPY status, Clarabel's time and iterations, and values."""
        import warnings

        import cvxpy.error

        try:
            # warm_start with presolve off: CVXPY updates the cached Clarabel solver's data in
            # place (the same sparsity every iteration) instead of setting it up again
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "inaccurate": the status says so
                self.problem.solve(solver=cp.CLARABEL, warm_start=True, **clarabel_kwargs)
            raw = self.problem.status
        except cvxpy.error.SolverError:
            raw = "solver_error"
        st = self.problem.solver_stats
        out = {
            "raw": raw,
            "solve_time": float(st.solve_time or 0.0) if st is not None else 0.0,
            "iterations": st.num_iters if st is not None else None,
        }
        if raw in ("optimal", "optimal_inaccurate") and self.xi.value is not None:
            xi, mu = self.xi.value, self.mu.value
            zeta = float(self.zeta.value) if self.free else 0.0
            vc = float(np.sum(np.abs(self.nu.value)))
            out.update(xi=xi, mu=mu, zeta=zeta, vc=vc, model=self._model(xi, mu, zeta))
            out["penalty"] = vc + sum(
                float(np.sum(np.abs(v.value))) for v in (getattr(self, "sg", None),
                getattr(self, "nh", None)) if v is not None
            )  # fmt: skip
        return out

    def _model(self, xi, mu, zeta) -> float:
        """The model cost at the solution, in numpy (CVXPY's expression evaluation of the
        same quantity costs a sixth of Clarabel's solve time)."""
        P = self.params
        z = np.vstack([xi[:, :-1], mu[:, :-1], xi[:, 1:], mu[:, 1:]])
        n_b = z.shape[0]
        C = P["C"].value.reshape(n_b, n_b, -1)  # [j, i, k] = C_k[i, j]
        W = np.einsum("jik,jk->ik", C, z)
        out = float(np.sum(P["cx"].value * xi) + np.sum(P["cu"].value * mu))
        out += 0.5 * float(np.sum(W**2)) + 0.5 * float(np.sum((P["Cf"].value @ xi[:, -1]) ** 2))
        if self.free:
            out += float(P["cs"].value) * zeta
        return out

    def _assign(self, name: str, value) -> None:
        """Set a Parameter without CVXPY's per-call validation (its attribute checks cost ~15 %
        of a Clarabel solve per iteration); shapes and finiteness are checked here."""
        prm = self.params[name]
        arr = np.asarray(value, dtype=float)
        if arr.shape != prm.shape or not np.all(np.isfinite(arr)):  # pragma: no cover
            raise RuntimeError(f"parameter {name}: shape {arr.shape}, expected {prm.shape}")
        prm.save_value(arr)
