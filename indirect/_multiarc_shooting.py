"""Multi-arc indirect multiple shooting: the residual of one structure, in CasADi (private).

Unknowns ``w = [Z; T; (tf); nu; eta]``: the state-costate ``z = [x; lam]`` at the start of every
shooting segment, then the parameters of `ArcSystem` (junction times, the free final time, the
terminal multipliers and the jump multipliers). Each arc ``[T_k, T_{k+1}]`` is cut into equal
segments integrated by ``steps`` classical RK4 steps with the arc's exact law (bang, singular,
interior, boundary). The residual and its Jacobian are CasADi functions (AD through the RK4
steps: the Jacobian is exact for the discrete flow); the junction and terminal conditions are
the shared ones of `indirect._multiarc_build.ArcSystem`. See `indirect.multiarc`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy import sparse

from indirect._multiarc_build import ArcSystem, Law, segment_counts
from indirect.arcs_structure import ArcStructure
from indirect.pmp import PMPSystem
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid


def rk4_segment(law: Law, n2: int, steps: int) -> ca.Function:
    """``(z0, ta, tb, p) -> (z1, q, nodes)``: RK4 over [ta, tb] with the running-cost
    quadrature ``q`` and the states at the ``steps + 1`` RK4 nodes, (n2, steps + 1).

    One SX step on ``y = [z; q; t]`` repeated by `Function.mapaccum` (cheap to build and to
    differentiate; unrolling the steps in SX took most of the build time)."""
    n_p = law.field.size1_in(2)
    y = ca.SX.sym("y", n2 + 2)
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", n_p)

    def rhs(y):
        t, z = y[n2 + 1], y[:n2]
        return ca.vertcat(law.field(t, z, p), law.running(t, z, p), 1)

    k1 = rhs(y)
    k2 = rhs(y + h / 2 * k1)
    k3 = rhs(y + h / 2 * k2)
    k4 = rhs(y + h * k3)
    step = ca.Function("rk4_step", [y, h, p], [y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    acc = step.mapaccum("rk4_steps", steps)
    z0, ta, tb = ca.MX.sym("z0", n2), ca.MX.sym("ta"), ca.MX.sym("tb")
    pm = ca.MX.sym("p", n_p)
    Y = acc(ca.vertcat(z0, 0, ta), (tb - ta) / steps, pm)
    return ca.Function(
        "segment",
        [z0, ta, tb, pm],
        [Y[:n2, steps - 1], Y[n2, steps - 1], ca.horzcat(z0, Y[:n2, :])],
    )


class ResidualSystem(ArcSystem):
    """The shooting residual ``r(w)``, its AD Jacobian, the seed and the samples of one
    structure (the arcs, laws and conditions are the shared `ArcSystem`'s)."""

    def __init__(self, pmp: PMPSystem, structure: ArcStructure, options, singular_controls=None):
        super().__init__(pmp, structure, singular_controls)
        self.options = options
        counts = segment_counts(np.diff(self.edges0), options.segments)
        for piece, m in zip(self.pieces, counts):
            piece.segments = m
        n = self.n
        self.segment = {id(p.law): rk4_segment(p.law, 2 * n, options.steps) for p in self.pieces}
        self.check_segment: dict = {}  # twice the steps, built on first use (sample)
        self._layout()
        self._build()

    # ------------------------------------------------------------------------------------
    def _layout(self) -> None:
        n2 = 2 * self.n
        self.n_Z = sum(p.segments for p in self.pieces) * n2
        self.size = self.n_Z + self.n_T + int(self.free_tf) + self.n_h + len(self.jumps)

    def unpack(self, w):
        n2, o = 2 * self.n, 0
        Z = []
        for p in self.pieces:
            Z.append([w[o + j * n2 : o + (j + 1) * n2] for j in range(p.segments)])
            o += p.segments * n2
        T, tf, nu, eta = self.split_parameters(w[o:])
        return Z, T, tf, nu, eta

    def _build(self) -> None:
        prob, n = self.problem, self.n
        w = ca.MX.sym("w", self.size)
        Z, T, tf, nu, eta = self.unpack(w)
        p = ca.MX(prob.parameter_values) if prob.n_p else ca.MX(0, 1)
        edges = [self.edges0[0], *T, tf]
        res = [Z[0][0][:n] - prob.initial_state]
        cost = 0
        end = ca.MX(0, 1)  # the state at the end of the last arc, set by the loop
        for k, piece in enumerate(self.pieces):
            # one mapped call per arc keeps the MX graph (and its AD Jacobian) small
            m = piece.segments
            seg = self.segment[id(piece.law)].map(m)
            a, b = edges[k], edges[k + 1]
            frac = np.arange(m) / m
            Zk = ca.horzcat(*Z[k])
            Z1, q, _ = seg(Zk, a + (b - a) * frac.reshape(1, -1),
                           a + (b - a) * (frac + 1.0 / m).reshape(1, -1), p)  # fmt: skip
            cost = cost + ca.sum2(q)
            if m > 1:
                res.append(ca.vec(Zk[:, 1:] - Z1[:, :-1]))
            end = Z1[:, m - 1]
            if k == len(self.pieces) - 1:
                break
            res += self.junction_residuals(k, edges[k + 1], end, Z[k + 1][0], eta, p)
        res.append(self.terminal(tf, end[:n], end[n:], nu, p))
        cost = cost + prob.functions.phi(tf, end[:n], p)
        r = ca.vertcat(*res)
        if r.shape[0] != self.size:
            raise ProblemDefinitionError(
                "structure",
                "as many junction and terminal conditions as unknowns",
                f"{r.shape[0]} conditions for {self.size} unknowns",
            )
        self._r = ca.Function("r", [w], [r])
        self._J = ca.Function("J", [w], [ca.jacobian(r, w)])
        self._cost = ca.Function("cost", [w], [cost])

    # ------------------------------------------------------------------------------------
    def residual(self, w) -> np.ndarray:
        return np.array(self._r(w)).ravel()

    def jacobian(self, w) -> sparse.csc_matrix:
        """dr/dw (AD), sparse: block-banded, one 2n-block row per segment defect."""
        J = self._J(w)
        if not isinstance(J, ca.DM):
            J = ca.DM(J)
        rows, cols = J.shape
        indptr, indices = J.sparsity().colind(), J.sparsity().row()
        return sparse.csc_matrix((np.array(J.nonzeros()), indices, indptr), shape=(rows, cols))

    def ordered(self, w) -> bool:
        _, T, tf, _, _ = self.unpack(np.asarray(w))
        return self.ordered_times(T, tf)

    def seed(self, guess, nu, jumps) -> np.ndarray:
        """Every segment's start node from ``guess`` (within its arc), then the parameters."""
        edges = self.seed_edges()
        nodes = []
        for k, piece in enumerate(self.pieces):
            a, b = edges[k], edges[k + 1]
            times = a + (b - a) * np.arange(piece.segments) / piece.segments
            nodes.append(self.seed_on_arc(guess, k, edges, times).T.ravel())
        return np.concatenate([*nodes, self.seed_parameters(guess, nu, jumps)])

    # ------------------------------------------------------------------------------------
    def sample(self, w):
        """Nodes of the solution: t (N,), z (2n, N), u (n_u, N), per-node piece index, and the
        largest defect of the segments re-integrated with twice the steps."""
        Z, T, tf, _, _ = self.unpack(np.asarray(w, dtype=float))
        pv = self.problem.parameter_values
        edges = [self.edges0[0], *T, tf]
        ts, zs, owner, err = [], [], [], 0.0
        for k, piece in enumerate(self.pieces):
            seg = self.segment[id(piece.law)]
            if id(piece.law) not in self.check_segment:
                self.check_segment[id(piece.law)] = rk4_segment(
                    piece.law, 2 * self.n, 2 * self.options.steps
                )
            seg2 = self.check_segment[id(piece.law)]
            a, b, m = edges[k], edges[k + 1], piece.segments
            ta = a + (b - a) * np.arange(m) / m
            tb = np.append(ta[1:], b)  # the last segment ends at b exactly (no 1-ulp overshoot)
            Zk = np.column_stack(Z[k])
            z1, _, nodes = evaluate_on_grid(seg, Zk, ta[None, :], tb[None, :], pv)
            z2 = evaluate_on_grid(seg2, Zk, ta[None, :], tb[None, :], pv)[0]
            err = max(err, float(np.max(np.abs(z1 - z2))))
            n_nodes = nodes.shape[1] // m
            for j in range(m):
                tt = np.linspace(ta[j], tb[j], n_nodes)
                keep = slice(None) if j == m - 1 else slice(0, -1)
                ts.append(tt[keep])
                zs.append(nodes[:, j * n_nodes : (j + 1) * n_nodes][:, keep])
                owner.extend([k] * tt[keep].size)
        t = np.concatenate(ts)
        z = np.hstack(zs)
        owner = np.array(owner)
        u = np.zeros((self.problem.n_u, t.size))
        for k, piece in enumerate(self.pieces):
            sel = owner == k
            u[:, sel] = evaluate_on_grid(piece.law.u, t[sel], z[:, sel], pv)[0]
        return t, z, u, owner, err

    def cost(self, w) -> float:
        return float(self._cost(w))
