"""Singular arcs by AD: Lie derivatives of a switching function along the PMP flow.

For an affine channel ``u_i`` the switching function ``S = dH/du_i`` does not involve
``u_i``. Along the canonical flow ``z = [x; lam]``, ``dz/dt = F(t, z, u) = [f; -dH/dx]``,
its time derivatives are (CasADi AD, never by hand)::

    S^(k+1) = dS^(k)/dz F(t, z, u) + dS^(k)/dt

On a singular arc S vanishes identically, so do all its derivatives. The control first
appears in an even derivative ``S^(2p) = a(t, z) + b(t, z) u_i``; p is the order of the
singular arc, the singular control is ``u_i = -a / b`` and the generalised
Legendre-Clebsch (Kelley) condition for a minimum is::

    (-1)^p d/du_i [ S^(2p) ] = (-1)^p b >= 0

The junction conditions of a bang-to-singular entry are ``S = S' = ... = S^(2p-1) = 0``.

References
----------
H. J. Kelley, R. E. Kopp, H. G. Moyer, "Singular extremals", in *Topics in Optimization*,
Academic Press 1967 (generalised Legendre-Clebsch condition).
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, Sec. 8.3.
H. Schattler, U. Ledzewicz, *Geometric Optimal Control*, Springer 2012, ch. 4.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from indirect.pmp import PMPSystem
from ocp.errors import ProblemDefinitionError

__all__ = ["SingularArc", "singular_arc", "time_derivative"]


def time_derivative(expr, t, z, field):
    """``d expr / dt = expr_z field + expr_t`` (AD), the Lie derivative along ``field``."""
    return ca.mtimes(ca.jacobian(expr, z), field) + ca.jacobian(expr, t)


@dataclass(frozen=True, eq=False)
class SingularArc:
    """The singular law of one affine channel, as CasADi expressions in ``(t, z, p)``.

    Attributes
    ----------
    channel : int
    order : int
        p: the control first appears in ``S^(2p)``.
    derivatives : SX (2p, 1)
        ``[S, S', ..., S^(2p-1)]`` with the channel eliminated (entry conditions).
    control : SX scalar
        The singular control ``-a / b``.
    legendre_clebsch : SX scalar
        ``(-1)^p b``: >= 0 along a minimising singular arc.
    """

    channel: int
    order: int
    derivatives: ca.SX
    control: ca.SX
    legendre_clebsch: ca.SX


def singular_arc(
    pmp: PMPSystem,
    channel: int,
    symbols: tuple,
    others: Mapping[int, ca.SX] | None = None,
    *,
    max_order: int = 3,
) -> SingularArc:
    """Differentiate ``S_channel`` along the flow until the control appears.

    Parameters
    ----------
    pmp : PMPSystem
    channel : int
        An affine channel of ``pmp`` (``pmp.structure.kinds[channel] == "affine"``).
    symbols : (t, z, p)
        SX symbols: time, ``z = [x; lam]`` (2 n_x), parameters.
    others : dict, optional
        Expressions in ``symbols`` for the other control channels on this arc (a bang value,
        the pointwise minimiser, ...); default: the pointwise minimiser of `pmp`.
    max_order : int
        Highest singular order p tried.

    Returns
    -------
    SingularArc
        The order, the entry conditions, the singular control and the Legendre-Clebsch term.

    Raises
    ------
    ProblemDefinitionError
        ``channel`` not affine, the control never appears up to ``S^(2 max_order)``, or it
        appears nonlinearly or in an odd derivative.
    """
    prob = pmp.problem
    if not 0 <= channel < prob.n_u or pmp.structure.kinds[channel] != "affine":
        raise ProblemDefinitionError("channel", "an affine control channel", channel)
    t, z, p = symbols
    n = prob.n_x
    x, lam = z[:n], z[n:]
    ui = ca.SX.sym("u_singular")
    u = arc_controls(pmp, (t, z, p), others, {channel: ui})
    field = ca.vertcat(prob.functions.f(t, x, u, p), -pmp.Hx(t, x, u, lam, p))
    S = pmp.Hu(t, x, u, lam, p)[channel]
    derivs = [S]
    probe = _ZeroProbe(pmp, (t, z, p, ui))
    for k in range(1, 2 * max_order + 1):
        d = time_derivative(derivs[-1], t, z, field)
        if ca.depends_on(d, ui) and probe.vanishes(ca.jacobian(d, ui), d):
            # The control cancels without SX noticing (Goddard: the thrust terms of
            # d(lam_v/m)/dt and d(lam_m/c)/dt); drop it so the next derivative stays small.
            d = ca.substitute(d, ui, 0)
        if ca.depends_on(d, ui):
            if k % 2:
                raise ProblemDefinitionError(
                    "channel", "a control appearing first in an even derivative of S", k
                )
            b = ca.jacobian(d, ui)
            if ca.depends_on(b, ui):
                raise ProblemDefinitionError(
                    "channel", f"S^({k}) affine in the control", "a nonlinear dependence"
                )
            a = ca.substitute(d, ui, 0)
            order = k // 2
            return SingularArc(
                channel=channel,
                order=order,
                derivatives=ca.vertcat(*derivs),
                control=-a / b,
                legendre_clebsch=(-1) ** order * b,
            )
        derivs.append(d)
    raise ProblemDefinitionError(
        "channel", f"a singular arc of order <= {max_order}", "no control in the derivatives"
    )


class _ZeroProbe:
    """Decides whether an AD coefficient is identically zero where SX left a cancellation.

    SX does not simplify ``a - a`` across different paths of the graph, so a structural
    dependence is confirmed by evaluating the coefficient at random points near the initial
    state (x0 (1 + 1e-2 N(0, 1)), lam ~ N(0, 1), u in the box): zero there (relative to the
    size of the expression's z-gradient) means identically zero.
    """

    def __init__(self, pmp: PMPSystem, symbols, points: int = 8) -> None:
        prob = pmp.problem
        t, z, p, ui = symbols
        self.args = [t, z, p, ui]
        rng = np.random.default_rng(0)
        n = prob.n_x
        x0 = prob.initial_state
        lo, hi = prob.control_lower, prob.control_upper
        lo_u = np.where(np.isfinite(lo), lo, -1.0).min()
        hi_u = np.where(np.isfinite(hi), hi, 1.0).max()
        tf = prob.final_time.guess
        self.points = [
            (
                rng.uniform(0, tf),
                np.concatenate(
                    [
                        x0 * (1 + 1e-2 * rng.standard_normal(n)) + 1e-2 * rng.standard_normal(n),
                        rng.standard_normal(n),
                    ]
                ),
                prob.parameter_values,
                rng.uniform(lo_u, hi_u),
            )  # fmt: skip
            for _ in range(points)
        ]

    def vanishes(self, coeff, expr) -> bool:
        z = self.args[1]
        fun = ca.Function("probe", self.args, [coeff, ca.jacobian(expr, z)])
        for pt in self.points:
            c, dz = fun(*pt)
            scale = 1.0 + float(np.max(np.abs(np.array(dz)))) * (1.0 + np.max(np.abs(pt[1])))
            if not np.all(np.isfinite(np.array(c))) or abs(float(c)) > 1e-9 * scale:
                return False
        return True


def arc_controls(pmp: PMPSystem, symbols, others, fixed) -> ca.SX:
    """The control vector on an arc: ``fixed`` channels, then ``others``, else u*."""
    prob = pmp.problem
    t, z, p = symbols
    n = prob.n_x
    u_star = pmp.control(t, z[:n], z[n:], p)
    parts = []
    for i in range(prob.n_u):
        if i in fixed:
            parts.append(fixed[i])
        elif others and i in others:
            parts.append(others[i])
        else:
            parts.append(u_star[i])
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)
