"""The multi-arc shooting residual, built once per (problem, arc structure) in CasADi (private).

Unknowns ``w = [Z; T; (tf); nu; eta]``: the state-costate ``z = [x; lam]`` at the start of every
shooting segment, the junction times, the free final time, the terminal multipliers and the
jump multipliers. Each arc ``[T_k, T_{k+1}]`` is cut into equal segments integrated by
``steps`` classical RK4 steps with the arc's exact law (bang, singular, interior, boundary).
The residual and its Jacobian are CasADi functions (AD through the RK4 steps: the Jacobian is
exact for the discrete flow). See `indirect.multiarc` for the conditions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy import sparse

from indirect.arcs_structure import ArcStructure
from indirect.pmp import PMPSystem
from indirect.singular import arc_controls, singular_arc
from indirect.state_constraints import BoundaryArc, boundary_arc, constraint_order
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.problem import FixedTime

BANG = ("upper", "lower")


@dataclass(frozen=True, eq=False)
class SingularLaw:
    """A singular channel's conditions as Functions of ``(t, z, p)`` (see `SingularArc`)."""

    derivatives: ca.Function  # S and its time derivatives below the order, zero on the arc
    legendre_clebsch: ca.Function  # the generalized Legendre-Clebsch value (>= 0 minimising)
    order: int


@dataclass(frozen=True, eq=False)
class BoundaryLaw:
    """A boundary arc's law and conditions as Functions of ``(t, z, p)`` (see `BoundaryArc`)."""

    arc: BoundaryArc
    tangency: ca.Function  # g and its derivatives below the order, zero at the entry
    phi: ca.Function  # the control-free derivative whose zero keeps the arc on the boundary
    mu: ca.Function  # the path multiplier (>= 0 minimising)
    grad: ca.Function  # dg/dx, the direction of the costate jump


@dataclass
class Law:
    """One arc's law as CasADi Functions of ``(t, z, p)``."""

    key: tuple
    u: ca.Function
    field: ca.Function
    hamiltonian: ca.Function
    running: ca.Function
    singular: dict[int, SingularLaw] = field(default_factory=dict)  # by channel
    boundary: BoundaryLaw | None = None


@dataclass
class Piece:
    """An arc of the solver: a law on ``[T_a, T_b]`` cut into ``segments`` segments.

    ``touch_after`` is the constraint index of a touch point at its end (the next piece has the
    same law), else None.
    """

    law: Law
    segments: int
    touch_after: int | None = None
    constraint: int | None = None
    controls: tuple = ()


def build_laws(pmp: PMPSystem, structure: ArcStructure, singular_values=None):
    """Split the structure at its touch points and merge arcs of the same law.

    ``singular_values`` holds a channel whose switching function vanishes identically along
    the flow (no derivative involves it: the torque of a vertical ascent) at that value."""
    singular_values = dict(singular_values or {})
    prob = pmp.problem
    n = prob.n_x
    t, z, p = ca.SX.sym("t"), ca.SX.sym("z", 2 * n), ca.SX.sym("p", prob.n_p)
    syms = (t, z, p)
    laws: dict[tuple, Law] = {}

    # split at touch points
    arcs = list(structure.arcs)
    pieces_spec: list[tuple] = []  # (arc, t_start, t_end, touch_after)
    touches = sorted(structure.touch_points, key=lambda tp: tp.t)
    for arc in arcs:
        inside = [tp for tp in touches if arc.t_start < tp.t < arc.t_end]
        edges = [arc.t_start, *[tp.t for tp in inside], arc.t_end]
        for k in range(len(edges) - 1):
            after = inside[k].constraint if k < len(inside) else None
            pieces_spec.append((arc, edges[k], edges[k + 1], after))
    # merge consecutive pieces of the same law without a touch point between them
    merged: list[tuple] = []
    for arc, a, b, after in pieces_spec:
        key = _law_key(pmp, arc)
        if merged and merged[-1][0] == key and merged[-1][3] is None:
            merged[-1] = (key, merged[-1][1], b, after, merged[-1][4])
        else:
            merged.append((key, a, b, after, arc.controls))
    for key, *_ in merged:
        if key not in laws:
            laws[key] = _make_law(pmp, syms, key, singular_values)
    return syms, laws, merged


def _law_key(pmp: PMPSystem, arc) -> tuple:
    """The law an arc follows: its channel laws (interior for a box-projected channel) and
    its constraint."""
    k = []
    for i, c in enumerate(arc.controls):
        if _switched(pmp, i) and c in BANG:
            pass  # one law of a `SwitchedMinimiser`
        elif pmp.structure.kinds[i] != "affine" and c in ("upper", "lower", "interior"):
            c = "interior"  # the box-projected minimiser covers saturation
        k.append(c)
    return (tuple(k), arc.constraint)


def _make_law(pmp: PMPSystem, syms: tuple, key: tuple, singular_values: dict) -> Law:
    """The controls, canonical field and conditions of one law, in the symbols ``syms``."""
    t, z, p = syms
    prob = pmp.problem
    n = prob.n_x
    controls, constraint = key
    fixed = {}
    branch = {c for i, c in enumerate(controls) if _switched(pmp, i) and c in BANG}
    if branch:  # the supplied law of this arc's branch, exactly (no if_else across S = 0)
        switched: Any = pmp.minimiser  # a SwitchedMinimiser: its channels are switched
        law = switched.law(branch.pop(), t, z[:n], z[n:], p)
        fixed.update({i: law[i] for i in range(prob.n_u) if _switched(pmp, i)})
    for i, c in enumerate(controls):
        if i in fixed:
            continue
        if c == "upper":
            fixed[i] = ca.SX(prob.control_upper[i])
        elif c == "lower":
            fixed[i] = ca.SX(prob.control_lower[i])
    sing = {}
    bnd = None
    mu = ca.SX(0)
    for i, c in enumerate(controls):
        if c == "singular":
            try:
                arc = singular_arc(pmp, i, syms, fixed)
            except ProblemDefinitionError as err:
                if "no control" not in str(err) or i not in singular_values:
                    raise
                # PMP leaves the channel free on the arc: held, no entry conditions
                fixed[i] = ca.SX(float(singular_values[i]))
                continue
            fixed[i] = arc.control
            sing[i] = SingularLaw(
                derivatives=ca.Function("S_derivs", [t, z, p], [arc.derivatives]),
                legendre_clebsch=ca.Function("glc", [t, z, p], [arc.legendre_clebsch]),
                order=arc.order,
            )
    if constraint is not None:
        channel = controls.index("boundary")
        b = boundary_arc(pmp, constraint, syms, fixed, channel=channel)
        fixed[channel] = b.control
        mu = b.mu
        bnd = BoundaryLaw(
            arc=b,
            tangency=ca.Function("tangency", [t, z, p], [b.tangency]),
            phi=ca.Function("phi", [t, z, p], [b.phi]),
            mu=ca.Function("mu", [t, z, p], [b.mu]),
            grad=ca.Function("grad", [t, z, p], [b.grad]),
        )
    elif "boundary" in controls:
        raise ProblemDefinitionError("structure", "a constraint on every boundary arc", key)
    u = arc_controls(pmp, syms, fixed, {})
    x, lam = z[:n], z[n:]
    Hx = pmp.Hx(t, x, u, lam, p)
    gx = bnd.arc.grad if bnd is not None else ca.SX.zeros(n)
    F = ca.vertcat(prob.functions.f(t, x, u, p), -Hx - mu * gx)
    return Law(
        key=key,
        u=ca.Function("u", [t, z, p], [u]),
        field=ca.Function("F", [t, z, p], [F]),
        hamiltonian=ca.Function("H", [t, z, p], [pmp.H(t, x, u, lam, p)]),
        running=ca.Function("L", [t, z, p], [prob.functions.L(t, x, u, p)]),
        singular=sing,
        boundary=bnd,
    )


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


def junction_conditions(pmp, law_a, law_b, keys_a, keys_b, constraint_a, constraint_b, touch):
    """Scalar conditions at a junction, and whether the costate jumps there.

    Returns (before, after, jump): Functions of (t, z, p) evaluated at z- (before) and z+
    (after), and the constraint index whose eta enters the jump (or None).
    """
    before, after, jump = [], [], None
    switch = [i for i, (a, b) in enumerate(zip(keys_a, keys_b))
              if _switched(pmp, i) and a != b and a in BANG and b in BANG]  # fmt: skip
    if switch:  # the supplied minimiser's branches change: its one S vanishes there
        before.append(("S", lambda t, z, p: _supplied_switching(pmp, t, z, p)))
    for i, (a, b) in enumerate(zip(keys_a, keys_b)):
        if pmp.structure.kinds[i] != "affine" or a == b:
            continue
        if a in BANG and b in BANG:
            row = pmp.structure.affine_channels.index(i)
            before.append(("S", lambda t, z, p, row=row: _switching(pmp, t, z, p)[row]))
        elif a in BANG and b == "singular" and i in law_b.singular:
            before.append(("S_derivs", law_b.singular[i].derivatives))
    if touch is not None:
        order = constraint_order(pmp.problem, touch)
        if order.order < 2:
            raise ProblemDefinitionError(
                "structure.touch_points", "touch points of constraints of order >= 2", touch
            )
        n = pmp.problem.n_x
        before.append(("tangency", lambda t, z, p: order.derivatives(t, z[:n], p)[:2]))
        jump = touch
    if constraint_b is not None and constraint_b != constraint_a:
        assert law_b.boundary is not None  # an arc with a constraint has a boundary law
        before.append(("tangency", law_b.boundary.tangency))
        after.append(("phi", law_b.boundary.phi))
        if law_b.boundary.arc.order == 2:
            jump = constraint_b
    if constraint_a is not None and constraint_a != constraint_b:
        assert law_a.boundary is not None  # an arc with a constraint has a boundary law
        if law_a.boundary.arc.order == 2:
            if jump is not None:
                raise ProblemDefinitionError(
                    "structure", "one costate jump per junction", (constraint_a, jump)
                )
            jump = constraint_a
    return before, after, jump


def _switching(pmp, t, z, p):
    n = pmp.problem.n_x
    return pmp.switching(t, z[:n], z[n:], p)


def _switched(pmp, i) -> bool:
    """Channel i follows a `SwitchedMinimiser` (the branch labels are its laws)."""
    return pmp.structure.kinds[i] == "supplied" and pmp.supplied_switching is not None


def _supplied_switching(pmp, t, z, p):
    n = pmp.problem.n_x
    return pmp.supplied_switching(t, z[:n], z[n:], p)


def grad_function(problem, constraint) -> ca.Function:
    t, x, p = problem.time, problem.state, problem.parameters
    g = problem.path_constraints[constraint]
    return ca.Function("gx", [t, x, p], [ca.gradient(g, x)])


def segment_counts(durations, total: int) -> list[int]:
    tf = float(np.sum(durations))
    return [max(1, int(round(total * d / tf))) if tf > 0 else 1 for d in durations]


class ResidualSystem:
    """The residual ``r(w)``, its AD Jacobian, the seed and the result of one structure."""

    def __init__(self, pmp: PMPSystem, structure: ArcStructure, options, singular_values=None):
        prob = pmp.problem
        self.pmp, self.problem, self.options = pmp, prob, options
        self.n = n = prob.n_x
        syms, laws, merged = build_laws(pmp, structure, singular_values)
        self.pieces = [
            Piece(laws[key], 0, after, key[1], controls) for key, _, _, after, controls in merged
        ]
        self.edges0 = [merged[0][1]] + [m[2] for m in merged]
        counts = segment_counts(np.diff(self.edges0), options.segments)
        for piece, m in zip(self.pieces, counts):
            piece.segments = m
        self.structure = structure
        self.free_tf = prob.final_time.is_free
        self.n_h = prob.terminal_expression.shape[0]
        self.conditions, self.jumps = [], []
        for k in range(len(self.pieces) - 1):
            a, b = self.pieces[k], self.pieces[k + 1]
            before, after, jump = junction_conditions(
                pmp, a.law, b.law, a.law.key[0], b.law.key[0], a.constraint, b.constraint,
                a.touch_after,
            )  # fmt: skip
            kind = "touch" if a.touch_after is not None else (
                "entry" if b.constraint is not None else "exit")  # fmt: skip
            self.conditions.append((before, after, jump))
            if jump is not None:
                self.jumps.append((k, jump, kind))
        self.grads = {c: grad_function(prob, c) for _, c, _ in self.jumps}
        self.segment = {id(p.law): rk4_segment(p.law, 2 * n, options.steps) for p in self.pieces}
        self.check_segment: dict = {}  # twice the steps, built on first use (sample)
        self._layout()
        self._build()

    # ------------------------------------------------------------------------------------
    def _layout(self) -> None:
        n2 = 2 * self.n
        self.n_Z = sum(p.segments for p in self.pieces) * n2
        self.n_T = len(self.pieces) - 1
        self.size = self.n_Z + self.n_T + int(self.free_tf) + self.n_h + len(self.jumps)

    def unpack(self, w):
        n2, o = 2 * self.n, 0
        Z = []
        for p in self.pieces:
            Z.append([w[o + j * n2 : o + (j + 1) * n2] for j in range(p.segments)])
            o += p.segments * n2
        T = [w[o + k] for k in range(self.n_T)]
        o += self.n_T
        if self.free_tf:
            tf = w[o]
            o += 1
        else:
            tf = self.problem.final_time.tf
        nu = w[o : o + self.n_h]
        o += self.n_h
        eta = [w[o + k] for k in range(len(self.jumps))]
        return Z, T, tf, nu, eta

    def _terminal(self) -> ca.Function:
        prob, pmp, n = self.problem, self.pmp, self.n
        tf, x, p = prob.time, prob.state, prob.parameters
        lam = ca.SX.sym("lam", n)
        nu = ca.SX.sym("nu", self.n_h)
        h, phi = prob.terminal_expression, prob.terminal_cost
        parts = [h, lam - ca.gradient(phi, x) - ca.mtimes(ca.jacobian(h, x).T, nu)]
        if self.free_tf:
            H = self.pieces[-1].law.hamiltonian(tf, ca.vertcat(x, lam), p)
            parts.append(H + ca.jacobian(phi, tf) + ca.mtimes(nu.T, ca.jacobian(h, tf)))
        del pmp
        return ca.Function("terminal", [tf, x, lam, nu, p], [ca.vertcat(*parts)])

    def _build(self) -> None:
        prob, n = self.problem, self.n
        w = ca.MX.sym("w", self.size)
        Z, T, tf, nu, eta = self.unpack(w)
        p = ca.MX(prob.parameter_values) if prob.n_p else ca.MX(0, 1)
        edges = [self.edges0[0], *T, tf]
        res = [Z[0][0][:n] - prob.initial_state]
        cost = 0
        jump_of = {k: j for j, (k, _, _) in enumerate(self.jumps)}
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
            before, after, jump = self.conditions[k]
            expected = end
            if jump is not None:
                gx = self.grads[jump](edges[k + 1], end[:n], p)
                expected = end - ca.vertcat(ca.MX.zeros(n), eta[jump_of[k]] * gx)
            res.append(Z[k + 1][0] - expected)
            for _, fun in before:
                res.append(fun(edges[k + 1], end, p))
            for _, fun in after:
                res.append(fun(edges[k + 1], Z[k + 1][0], p))
        res.append(self._terminal()(tf, end[:n], end[n:], nu, p))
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
        edges = np.array([self.edges0[0], *T, tf], dtype=float)
        if self.free_tf:
            lo, hi = self.problem.final_time.bounds
            if not lo <= tf <= hi:
                return False
        return bool(np.all(np.diff(edges) > 0))

    def seed(self, guess, nu, jumps) -> np.ndarray:
        n, prob = self.n, self.problem
        w = np.zeros(self.size)
        ft = prob.final_time
        tf = ft.tf if isinstance(ft, FixedTime) else self.structure.tf
        edges = np.array(self.edges0, dtype=float)
        edges[-1] = tf
        zs = np.vstack([guess.x, guess.costate])
        o = 0
        for k, piece in enumerate(self.pieces):
            a, b = edges[k], edges[k + 1]
            inside = (guess.t > a) & (guess.t < b)
            if inside.sum() < 2:
                inside = np.ones_like(guess.t, dtype=bool)
            for j in range(piece.segments):
                tau = a + (b - a) * j / piece.segments
                w[o : o + 2 * n] = [np.interp(tau, guess.t[inside], row[inside]) for row in zs]
                o += 2 * n
        w[o : o + self.n_T] = edges[1:-1]
        o += self.n_T
        if self.free_tf:
            w[o] = tf
            o += 1
        w[o : o + self.n_h] = self._seed_nu(guess) if nu is None else np.ravel(nu)
        o += self.n_h
        if jumps is not None:
            w[o : o + len(self.jumps)] = np.ravel(jumps)
        else:
            for j, (k, c, _) in enumerate(self.jumps):
                w[o + j] = self._seed_eta(guess, edges, k, c)
        return w

    def _seed_nu(self, guess) -> np.ndarray:
        prob = self.problem
        if not self.n_h:
            return np.zeros(0)
        tf, x, p = prob.time, prob.state, prob.parameters
        fun = ca.Function("hx_phix", [tf, x, p], [ca.jacobian(prob.terminal_expression, x),
                                                 ca.gradient(prob.terminal_cost, x)])  # fmt: skip
        hx, phix = (np.array(v) for v in fun(guess.tf, guess.x[:, -1], prob.parameter_values))
        return np.linalg.lstsq(hx.T, guess.costate[:, -1] - phix.ravel(), rcond=None)[0]

    def _seed_eta(self, guess, edges, k, c) -> float:
        """Costate difference across the junction projected on dg/dx."""
        T = edges[k + 1]
        left = guess.t < T - 1e-9 * max(1.0, T)
        right = guess.t > T + 1e-9 * max(1.0, T)
        if not (left.any() and right.any()):
            return 0.0
        i0, i1 = np.flatnonzero(left)[-1], np.flatnonzero(right)[0]
        gx = np.array(self.grads[c](T, guess.x[:, i0], self.problem.parameter_values)).ravel()
        dlam = guess.costate[:, i0] - guess.costate[:, i1]
        return float(dlam @ gx / max(gx @ gx, 1e-300))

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

    def checks(self, t, z, u, owner, eta) -> dict:
        """Sign conditions of a minimising extremal (see `MultiArcResult.checks`)."""
        pmp, prob, pv = self.pmp, self.problem, self.problem.parameter_values
        n = self.n
        out = {"switching_sign": -np.inf, "legendre_clebsch": np.inf, "mu": np.inf,
               "eta": min(eta, default=np.inf), "path": -np.inf}  # fmt: skip
        affine = pmp.structure.affine_channels
        S = None
        if affine:
            S = evaluate_on_grid(pmp.switching, t, z[:n], z[n:], pv)[0]
        S_sup = None
        if pmp.supplied_switching is not None:
            S_sup = evaluate_on_grid(pmp.supplied_switching, t, z[:n], z[n:], pv)[0].ravel()
        for k, piece in enumerate(self.pieces):
            sel = owner == k
            bang = {c for i, c in enumerate(piece.law.key[0]) if _switched(pmp, i) and c in BANG}
            if S_sup is not None and bang:
                s = S_sup[sel]
                worst = np.max(s if bang.pop() == "upper" else -s)
                out["switching_sign"] = max(out["switching_sign"], float(worst))
            for i, law in enumerate(piece.law.key[0]):
                if law in BANG and S is not None and i in affine:
                    s = S[affine.index(i), sel]
                    worst = np.max(s if law == "upper" else -s)
                    out["switching_sign"] = max(out["switching_sign"], float(worst))
                if law == "singular" and i in piece.law.singular:
                    glc = piece.law.singular[i].legendre_clebsch
                    vals = evaluate_on_grid(glc, t[sel], z[:, sel], pv)[0]
                    out["legendre_clebsch"] = min(out["legendre_clebsch"], float(vals.min()))
            if piece.law.boundary is not None:
                mu = piece.law.boundary.mu
                vals = evaluate_on_grid(mu, t[sel], z[:, sel], pv)[0]
                out["mu"] = min(out["mu"], float(vals.min()))
        if prob.path_constraints.shape[0]:
            g = evaluate_on_grid(prob.functions.g, t, z[:n], u, pv)[0]
            out["path"] = float(g.max())
        return out
