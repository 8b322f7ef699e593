"""The arcs, laws and junction conditions of a multi-arc structure, in CasADi (private).

`build_laws` gives each arc its exact law (bang, singular from `indirect.singular`, interior,
boundary from `indirect.state_constraints`) as CasADi Functions of ``(t, z = [x; lam], p)``;
`junction_conditions` the scalar conditions at each junction; `ArcSystem` gathers both with
the terminal conditions, the seeds and the sign checks of one structure. Both multi-arc
solvers build on it, so no condition is written twice: multiple shooting
(`indirect._multiarc_shooting`) and collocation (`indirect.multiarc_collocation`). See
`indirect.multiarc` for the conditions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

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


def build_laws(pmp: PMPSystem, structure: ArcStructure, singular_controls=None):
    """Split the structure at its touch points and merge arcs of the same law.

    ``singular_controls`` holds a channel whose switching function vanishes identically along
    the flow (no derivative involves it: the torque of a vertical ascent) at that value."""
    singular_controls = dict(singular_controls or {})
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
            laws[key] = _make_law(pmp, syms, key, singular_controls)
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


def _make_law(pmp: PMPSystem, syms: tuple, key: tuple, singular_controls: dict) -> Law:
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
                if "no control" not in str(err) or i not in singular_controls:
                    raise
                # PMP leaves the channel free on the arc: held, no entry conditions
                fixed[i] = ca.SX(float(singular_controls[i]))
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


class ArcSystem:
    """The arcs of one structure, their laws and their junction and terminal conditions.

    Shared by the two multi-arc solvers, so that each condition is written once: multiple
    shooting (`indirect._multiarc_shooting.ResidualSystem`, unknowns at the segment nodes)
    and collocation (`indirect.multiarc_collocation`, each arc on its own normalised time).
    ``pieces`` are the solver's arcs (the structure split at touch points, arcs of one law
    merged); ``conditions[k]`` the scalar conditions at the junction after piece k and
    ``jumps`` the junctions whose costate jumps, ``(piece, constraint, kind)``.
    """

    def __init__(self, pmp: PMPSystem, structure: ArcStructure, singular_controls=None):
        prob = pmp.problem
        self.pmp, self.problem = pmp, prob
        self.n = prob.n_x
        _, laws, merged = build_laws(pmp, structure, singular_controls)
        self.pieces = [
            Piece(laws[key], 0, after, key[1], controls) for key, _, _, after, controls in merged
        ]
        self.edges0 = [merged[0][1]] + [m[2] for m in merged]
        self.structure = structure
        self.free_tf = prob.final_time.is_free
        self.n_h = prob.terminal_expression.shape[0]
        self.n_T = len(self.pieces) - 1
        self.conditions: list[tuple] = []
        self.jumps: list[tuple] = []
        for k in range(self.n_T):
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
        self.jump_of = {k: j for j, (k, _, _) in enumerate(self.jumps)}
        self.grads = {c: grad_function(prob, c) for _, c, _ in self.jumps}
        self.terminal = self._terminal()

    @property
    def n_parameters(self) -> int:
        """Unknown constants ``[T; (tf); nu; eta]``."""
        return self.n_T + int(self.free_tf) + self.n_h + len(self.jumps)

    def junction_residuals(self, k: int, t, end, start, eta, p) -> list:
        """Conditions at the junction after piece k, at time ``t``: ``start - (end - jump)``
        (z continuous, the costate jumping by ``eta dg/dx`` where the junction has a jump),
        then the scalar conditions at ``end`` (z-) and at ``start`` (z+). CasADi SX or MX."""
        n = self.n
        before, after, jump = self.conditions[k]
        expected = end
        if jump is not None:
            gx = self.grads[jump](t, end[:n], p)
            expected = end - ca.vertcat(ca.DM.zeros(n), eta[self.jump_of[k]] * gx)
        res = [start - expected]
        res += [fun(t, end, p) for _, fun in before]
        res += [fun(t, start, p) for _, fun in after]
        return res

    def ordered_times(self, T, tf) -> bool:
        """Junction times strictly increasing and a free tf within its bounds."""
        edges = np.array([self.edges0[0], *T, tf], dtype=float)
        if self.free_tf:
            lo, hi = self.problem.final_time.bounds
            if not lo <= tf <= hi:
                return False
        return bool(np.all(np.diff(edges) > 0))

    def seed_edges(self) -> np.ndarray:
        """``[t0, T_1, ..., tf]`` of the structure (the fixed tf, or the structure's)."""
        ft = self.problem.final_time
        edges = np.array(self.edges0, dtype=float)
        edges[-1] = ft.tf if isinstance(ft, FixedTime) else self.structure.tf
        return edges

    def seed_on_arc(self, guess, k: int, edges, times) -> np.ndarray:
        """z = [x; lam] of ``guess`` at ``times`` (in piece k), interpolated from the samples
        inside the piece only, so a costate jump at a junction is not smeared; (2n, M)."""
        a, b = edges[k], edges[k + 1]
        zs = np.vstack([guess.x, guess.costate])
        inside = (guess.t > a) & (guess.t < b)
        if inside.sum() < 2:
            inside = np.ones_like(guess.t, dtype=bool)
        return np.vstack([np.interp(times, guess.t[inside], row[inside]) for row in zs])

    def seed_parameters(self, guess, nu, jumps) -> np.ndarray:
        """``[T; (tf); nu; eta]`` from the structure and ``guess`` (nu by least squares on
        the transversality condition, eta from the costate difference across the junction)."""
        edges = self.seed_edges()
        out = [edges[1:-1], [edges[-1]] if self.free_tf else []]
        out.append(self._seed_nu(guess) if nu is None else np.ravel(nu))
        if jumps is not None:
            out.append(np.ravel(jumps))
        else:
            out.append([self._seed_eta(guess, edges, k, c) for k, c, _ in self.jumps])
        return np.concatenate([np.asarray(v, dtype=float) for v in out])

    def split_parameters(self, q):
        """``(T list, tf, nu, eta list)`` of the parameter vector (numbers or CasADi)."""
        o = self.n_T
        T = [q[k] for k in range(o)]
        if self.free_tf:
            tf = q[o]
            o += 1
        else:
            tf = self.problem.final_time.tf
        nu = q[o : o + self.n_h]
        o += self.n_h
        eta = [q[o + k] for k in range(len(self.jumps))]
        return T, tf, nu, eta

    def _terminal(self) -> ca.Function:
        prob, n = self.problem, self.n
        tf, x, p = prob.time, prob.state, prob.parameters
        lam = ca.SX.sym("lam", n)
        nu = ca.SX.sym("nu", self.n_h)
        h, phi = prob.terminal_expression, prob.terminal_cost
        parts = [h, lam - ca.gradient(phi, x) - ca.mtimes(ca.jacobian(h, x).T, nu)]
        if self.free_tf:
            H = self.pieces[-1].law.hamiltonian(tf, ca.vertcat(x, lam), p)
            parts.append(H + ca.jacobian(phi, tf) + ca.mtimes(nu.T, ca.jacobian(h, tf)))
        return ca.Function("terminal", [tf, x, lam, nu, p], [ca.vertcat(*parts)])

    # ------------------------------------------------------------------------------------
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
