"""State constraints by AD: their order, the boundary control and the boundary costate law.

For a pure state constraint ``g_c(t, x) <= 0`` the time derivatives along the dynamics are
``g^(k+1) = dg^(k)/dx f(t, x, u) + dg^(k)/dt``; the order q is the first k with
``dg^(k)/du != 0`` (CasADi AD). On a boundary arc ``g = 0`` the control of the channel that
appears is fixed by ``g^(q)(t, x, u) = a + b u_j = 0``, ``u_j = -a / b``, and the arc is
entered tangentially: ``g = g' = ... = g^(q-1) = 0`` at the entry.

Costate (direct adjoining, the convention of the direct solutions' path multipliers)::

    H = L + lam^T f + mu g,   dlam/dt = -dH/dx - mu dg/dx,   mu >= 0 on the arc
    lam(t+) = lam(t-) - eta dg/dx  at a junction or touch point, eta >= 0

On the boundary arc the control is interior, so ``Phi_0 = dH/du_j = 0`` holds along it; its
derivatives ``Phi_{k+1} = dPhi_k/dt`` along the flow with mu = 0 vanish too until mu appears,
``dPhi_{r}/dt = A + B mu``, which gives ``mu = -A / B``. The multi-arc solver imposes
``Phi_0 = ... = Phi_r = 0`` just after the entry jump; for q = 2 the entry and exit carry
jump multipliers eta (unknowns), for q = 1 the costate is continuous (Jacobson, Lele, Speyer).
A touch point of a constraint of order >= 2 carries one eta with ``g = 0`` and H continuous.

References
----------
R. F. Hartl, S. P. Sethi, R. G. Vickson, "A survey of the maximum principles for analyzing
optimal control problems with state constraints", SIAM Review 37(2), 1995, Sec. 4 (direct
adjoining, jump conditions).
D. H. Jacobson, M. M. Lele, J. L. Speyer, "New necessary conditions of optimality for control
problems with state-variable inequality constraints", J. Math. Anal. Appl. 35, 1971.
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, Sec. 3.11.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca

from indirect.pmp import PMPSystem
from indirect.singular import arc_controls, time_derivative
from ocp.errors import ProblemDefinitionError
from ocp.problem import OptimalControlProblem

__all__ = ["BoundaryArc", "ConstraintOrder", "boundary_arc", "constraint_order"]


@dataclass(frozen=True, eq=False)
class ConstraintOrder:
    """Order q of a pure state constraint and the channels in ``g^(q)``.

    ``derivatives`` is the (t, x, p) -> (q, 1) Function ``[g, g', ..., g^(q-1)]`` (the
    tangency conditions at an entry), ``top`` the (t, x, u, p) Function ``g^(q)``.

    Parameters
    ----------
    constraint : int
        The path constraint's index.
    order : int
        q >= 1: the control first appears in ``g^(q)``.
    channels : tuple of int
        The control channels in ``g^(q)``.
    derivatives : casadi.Function
        ``(t, x, p) -> [g, ..., g^(q-1)]``.
    top : casadi.Function
        ``(t, x, u, p) -> g^(q)``.
    """

    constraint: int
    order: int
    channels: tuple[int, ...]
    derivatives: ca.Function
    top: ca.Function


def constraint_order(
    problem: OptimalControlProblem, constraint: int, *, max_order: int = 4
) -> ConstraintOrder:
    """Differentiate ``g_constraint`` along the dynamics until a control appears.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem.
    constraint : int
        The index of a pure state constraint ``g(t, x) <= 0``.
    max_order : int
        The highest derivative tried.

    Returns
    -------
    ConstraintOrder

    Raises
    ------
    ProblemDefinitionError
        The index is out of range, ``g`` depends on the control (a mixed constraint, order
        0), or no control appears up to ``max_order``.
    """
    n_g = problem.path_constraints.shape[0]
    if not 0 <= constraint < n_g:
        raise ProblemDefinitionError("constraint", f"an index in [0, {n_g})", constraint)
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    g = problem.path_constraints[constraint]
    if ca.depends_on(g, u):
        raise ProblemDefinitionError(
            "constraint", "a pure state constraint g(t, x)", "a constraint involving the control"
        )
    derivs = [g]
    for _ in range(max_order):
        d = time_derivative(derivs[-1], t, x, problem.dynamics)
        if ca.depends_on(d, u):
            grad = ca.jacobian(d, u)
            channels = tuple(i for i in range(problem.n_u) if ca.depends_on(grad[i], u) or
                             not grad[i].is_zero())  # fmt: skip
            return ConstraintOrder(
                constraint=constraint,
                order=len(derivs),
                channels=channels,
                derivatives=ca.Function("g_tangency", [t, x, p], [ca.vertcat(*derivs)]),
                top=ca.Function("g_top", [t, x, u, p], [d]),
            )
        derivs.append(d)
    raise ProblemDefinitionError(
        "constraint", f"a state constraint of order <= {max_order}", "no control appears"
    )


@dataclass(frozen=True, eq=False)
class BoundaryArc:
    """The law on a boundary arc, as CasADi expressions in the symbols ``(t, z, p)``.

    Attributes
    ----------
    constraint, channel, order : int
    control : SX scalar
        ``u_channel`` from ``g^(q) = 0``.
    tangency : SX (q, 1)
        ``[g, ..., g^(q-1)]`` at (t, x): zero at the entry.
    phi : SX (r + 1, 1)
        ``[Phi_0, ..., Phi_r]``: ``dH/du_channel`` and its mu-free derivatives, zero on the arc.
    mu : SX scalar
        The multiplier density that keeps ``Phi`` at zero (>= 0 on a minimising arc).
    grad : SX (n_x, 1)
        ``dg/dx``, the direction of the costate jumps.
    """

    constraint: int
    channel: int
    order: int
    control: ca.SX
    tangency: ca.SX
    phi: ca.SX
    mu: ca.SX
    grad: ca.SX


def boundary_arc(
    pmp: PMPSystem,
    constraint: int,
    symbols: tuple,
    others: Mapping[int, ca.SX] | None = None,
    *,
    channel: int | None = None,
) -> BoundaryArc:
    """The boundary control, costate multiplier and entry conditions of one constraint.

    Parameters
    ----------
    pmp : PMPSystem
    constraint : int
        Index of a pure state constraint of ``pmp.problem``.
    symbols : (t, z, p)
        SX symbols: time, ``z = [x; lam]``, parameters.
    others : dict, optional
        Expressions for the other channels on the arc (default: the pointwise minimiser).
    channel : int, optional
        The channel fixed by the constraint (default: the first one in ``g^(q)``).

    Returns
    -------
    BoundaryArc
        The boundary control, the tangency conditions, the multiplier density ``mu`` and
        ``dg/dx``.

    Raises
    ------
    ProblemDefinitionError
        A channel not in ``g^(q)``, an order above 2, or ``g^(q)`` not affine in the channel.
    """
    prob = pmp.problem
    info = constraint_order(prob, constraint)
    if channel is None:
        channel = info.channels[0]
    if channel not in info.channels:
        raise ProblemDefinitionError("channel", f"a channel among {info.channels}", channel)
    if info.order > 2:
        raise ProblemDefinitionError(
            "constraint", "a state constraint of order 1 or 2 on a boundary arc", info.order
        )
    t, z, p = symbols
    n = prob.n_x
    x, lam = z[:n], z[n:]
    uj = ca.SX.sym("u_boundary")
    u = arc_controls(pmp, symbols, others, {channel: uj})
    top = info.top(t, x, u, p)
    b = ca.jacobian(top, uj)
    if ca.depends_on(b, uj):
        raise ProblemDefinitionError(
            "constraint", f"g^({info.order}) affine in control {channel}", "nonlinear"
        )
    u_b = -ca.substitute(top, uj, 0) / b
    u = ca.substitute(u, uj, u_b)
    g = prob.path_constraints[constraint]
    gx_fun = ca.Function(
        "gx", [prob.time, prob.state, prob.parameters], [ca.gradient(g, prob.state)]
    )
    gx = gx_fun(t, x, p)
    mu = ca.SX.sym("mu")
    Hx = pmp.Hx(t, x, u, lam, p)
    field = ca.vertcat(prob.functions.f(t, x, u, p), -Hx - mu * gx)
    phis = [pmp.Hu(t, x, u, lam, p)[channel]]
    mu_expr = None
    for _ in range(info.order + 1):
        d = time_derivative(phis[-1], t, z, field)
        B = ca.jacobian(d, mu)
        if not B.is_zero():
            mu_expr = -ca.substitute(d, mu, 0) / B
            break
        phis.append(d)
    if mu_expr is None:
        raise ProblemDefinitionError(
            "constraint", "a boundary arc whose multiplier appears in dH/du's derivatives", None
        )
    return BoundaryArc(
        constraint=constraint,
        channel=channel,
        order=info.order,
        control=u_b,
        tangency=info.derivatives(t, x, p),
        phi=ca.vertcat(*phis),
        mu=mu_expr,
        grad=gx,
    )
