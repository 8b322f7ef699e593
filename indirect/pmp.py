"""Pontryagin's Maximum Principle derived from the problem by CasADi AD.

For an `OptimalControlProblem` this module builds, once, the Hamiltonian and everything an
indirect method needs, with the library's costate convention (minimisation)::

    H(t, x, u, lam) = L(t, x, u) + lam^T f(t, x, u)          lam(t) = dV/dx along the optimum
    dlam/dt = -dH/dx                                          (adjoint, by AD)
    u*(t, x, lam) = argmin_{u in U} H                         (pointwise minimum)
    lam(tf) = dphi/dx + (dh/dx)^T nu,   h(tf, x(tf)) = 0       (transversality, nu returned)
    H(tf) + dphi/dt + nu^T dh/dt = 0                           (free final time)

The minimising control is classified channel by channel from the structure of H (by AD):

* ``quadratic``: H is quadratic in u_i with a positive, u-independent curvature and no
  coupling to other channels (diagonal Hessian): u_i* is the stationary point projected onto
  [lo_i, hi_i] (exact pointwise minimisation for a diagonal Hessian). The stationary point is
  a minimum only where the curvature ``d2H/du_i^2`` is positive, so the law is refused
  (`ProblemDefinitionError` asking for ``minimiser=``) when the curvature is a constant <= 0
  (decided symbolically: ``L = x^2 - u^2`` has ``d2H/du^2 = -2`` and its stationary point is
  a *maximum*); a curvature that depends on (t, x, lam) is checked along a solution with
  `PMPSystem.check_curvature` (collocation does so on its initial guess and its solution);
* ``affine``: dH/du_i does not depend on u: u_i* is bang-bang on the switching function
  S_i = dH/du_i (u_i* = hi_i if S_i < 0, lo_i if S_i > 0), optionally smoothed as
  ``mid_i - half_i tanh(S_i / eps)`` for a homotopy; a channel whose S_i vanishes along an
  extremal is singular and is reported by `singular_channels`.

Any other control set (not a box; a thrust annulus) takes a problem-supplied minimiser
``minimiser(t, x, lam, params) -> u`` written in CasADi.

References
----------
D. Liberzon, *Calculus of Variations and Optimal Control Theory*, Princeton, 2012, ch. 4.
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, 1975, ch. 2-3.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from indirect.minimiser import SwitchedMinimiser
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.tolerances import SINGULAR_EXACT

__all__ = ["PMPSystem", "ControlStructure", "pmp_system"]


@dataclass(frozen=True)
class ControlStructure:
    """How each control channel minimises H: ``"quadratic"``, ``"affine"`` or ``"supplied"``.

    Parameters
    ----------
    kinds : tuple of str
        One per control channel: ``"quadratic"`` (stationary point of H, projected on the
        box), ``"affine"`` (bang-bang on the sign of the switching function) or
        ``"supplied"`` (a problem-supplied minimiser).
    """

    kinds: tuple[str, ...]

    @property
    def affine_channels(self) -> tuple[int, ...]:
        return tuple(i for i, k in enumerate(self.kinds) if k == "affine")


class PMPSystem:
    """The Pontryagin system of one problem, built once.

    Parameters
    ----------
    problem : OptimalControlProblem
    smoothing : float, default 0
        eps > 0 replaces bang-bang channels by ``mid - half tanh(S / eps)`` (homotopy toward
        eps -> 0); 0 gives the exact bang-bang law.
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u`` in CasADi symbols, for control sets that are not
        boxes. Overrides the automatic classification. An `indirect.SwitchedMinimiser` (two laws
        and their switching function) also sets ``supplied_switching``.
    singular_controls : dict[int, float], optional
        Value used for an affine channel known to be singular (e.g. the torque in vertical
        ascent: ``{1: 0.0}``); such a channel is held at that value.

    Attributes
    ----------
    H : (t, x, u, lam, params) -> scalar
    Hx, Hu : (t, x, u, lam, params) -> (n_x, 1), (n_u, 1)
    Lu : (t, x, u, params) -> dL/du
    fu_T_lam : (t, x, u, lam, params) -> (df/du)^T lam  (Hu's parts)
    control : (t, x, lam, params) -> u*, shape (n_u, 1)
    switching : (t, x, lam, params) -> S, shape (n_affine, 1)  (dH/du of the affine channels)
    supplied_switching : (t, x, lam, params) -> S of a `SwitchedMinimiser` (None otherwise)
    canonical : (t, z, p) -> dz/dt, z = [x; lam] (2 n_x, 1), with u* substituted
    canonical_jacobian : (t, z, p) -> d(dz/dt)/dz, (2 n_x, 2 n_x)
    hamiltonian : (t, z, p) -> H(t, x, u*, lam)
    terminal : (tf, x, lam, nu, p) -> transversality residual (see `terminal_residual`)
    curvature : (t, x, lam, params) -> d2H/du_i^2 of the quadratic channels (NaN elsewhere)
    curvature_decided : bool -- the curvature is constant (already checked positive); else
        `check_curvature` checks it along a solution

    Raises
    ------
    ProblemDefinitionError
        A channel neither quadratic (diagonal Hessian) nor affine; an affine channel without
        finite bounds; a quadratic channel whose curvature ``d2H/du_i^2`` is a constant <= 0
        (its stationary point maximises H): each asks for ``minimiser=``.

    Notes
    -----
    Pickling: a system pickles as what it is built from (the problem, ``smoothing``,
    ``minimiser``, ``singular_controls``; a supplied minimiser must pickle too, e.g. a
    module-level function or a `functools.partial` of one, as
    `indirect.powered_descent_minimiser` returns). An unpickled system derives its Functions
    again, the same ones, on first use of any of them.
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        *,
        smoothing: float = 0.0,
        minimiser: Callable | None = None,
        singular_controls: dict[int, float] | None = None,
    ) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
        if not (np.isfinite(smoothing) and smoothing >= 0):
            raise ProblemDefinitionError("smoothing", "a finite eps >= 0", smoothing)
        self.problem = problem
        self.smoothing = float(smoothing)
        singular_controls = dict(singular_controls or {})
        for i in singular_controls:
            if not 0 <= int(i) < problem.n_u:
                raise ProblemDefinitionError(
                    "singular_controls", f"channel indices in [0, {problem.n_u})", i
                )
        self.singular_controls = singular_controls
        # a supplied minimiser switching on one function (`indirect.SwitchedMinimiser`): kept, with
        # its S as a Function, so the multi-arc solver can use each law on its own arc
        self.minimiser = minimiser
        self.supplied_switching: ca.Function | None = None

        sym = type(problem.state)
        t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
        n_x = problem.n_x
        lam = sym.sym("lam", n_x)
        self._lam = lam
        H = problem.running_cost + ca.dot(lam, problem.dynamics)
        Hx = ca.gradient(H, x)
        Hu = ca.gradient(H, u)
        args, names = [t, x, u, lam, p], ["t", "x", "u", "lam", "p"]
        self.H = ca.Function("H", args, [H], names, ["H"])
        self.Hx = ca.Function("Hx", args, [Hx], names, ["Hx"])
        self.Hu = ca.Function("Hu", args, [Hu], names, ["Hu"])
        self.Lu = ca.Function(
            "Lu", [t, x, u, p], [ca.gradient(problem.running_cost, u)], ["t", "x", "u", "p"], ["Lu"]
        )
        self.fu_T_lam = ca.Function(
            "fu_T_lam", args, [ca.mtimes(ca.jacobian(problem.dynamics, u).T, lam)], names, ["v"]
        )

        if minimiser is not None:
            u_star, kinds, switching = self._supplied_minimiser(minimiser, lam)
        else:
            u_star, kinds, switching = self._box_minimiser(H, Hu, u)
        self.structure = ControlStructure(kinds)
        cargs, cnames = [t, x, lam, p], ["t", "x", "lam", "p"]
        curv = getattr(self, "_curvature_expr", sym.nan(problem.n_u, 1))
        self.curvature = ca.Function("curvature", cargs, [curv], cnames, ["d2H_du2"])
        self.curvature_decided = not ca.depends_on(curv, ca.vertcat(t, x, lam))
        self.control = ca.Function("u_star", cargs, [u_star], cnames, ["u"])
        self.switching = ca.Function("S", cargs, [switching], cnames, ["S"])

        z = ca.vertcat(x, lam)
        subs = lambda e: ca.substitute([e], [u], [u_star])[0]  # noqa: E731
        dz = ca.vertcat(subs(problem.dynamics), -subs(Hx))
        self.canonical = ca.Function("canonical", [t, z, p], [dz], ["t", "z", "p"], ["dz"])
        self.canonical_jacobian = ca.Function(
            "canonical_jac", [t, z, p], [ca.jacobian(dz, z)], ["t", "z", "p"], ["J"]
        )
        self.canonical_time_derivative = ca.Function(
            "canonical_dt", [t, z, p], [ca.jacobian(dz, t)], ["t", "z", "p"], ["dzdt"]
        )
        self.hamiltonian = ca.Function("H_star", [t, z, p], [subs(H)], ["t", "z", "p"], ["H"])
        self._build_terminal(sym)

    # -- pickling -------------------------------------------------------------------------
    def __reduce__(self) -> tuple[Any, ...]:
        args = (self.problem, self.smoothing, self.minimiser, self.singular_controls)
        return (_unpickled, args)

    if not TYPE_CHECKING:  # hidden from mypy, which would otherwise accept any attribute name

        def __getattr__(self, name: str) -> Any:
            # reached only for an attribute not set: the Functions of an unpickled system,
            # derived now, once (see the class notes)
            if not name.startswith("__") and self.__dict__.pop("_unbuilt", False):
                self.__init__(self.problem, smoothing=self.smoothing, minimiser=self.minimiser,
                              singular_controls=self.singular_controls)  # fmt: skip
                return getattr(self, name)
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # ------------------------------------------------------------------------------------
    def _supplied_minimiser(self, minimiser: Callable, lam):
        """``(u*, kinds, S)`` of a problem-supplied minimiser; a `SwitchedMinimiser` also
        keeps its switching function as ``supplied_switching``."""
        problem = self.problem
        sym = type(problem.state)
        t, x, p = problem.time, problem.state, problem.parameters
        u_star = minimiser(t, x, lam, p)
        u_star = sym(u_star) if not isinstance(u_star, sym) else u_star
        if u_star.shape != (problem.n_u, 1):
            raise ProblemDefinitionError(
                "minimiser", f"an expression of shape ({problem.n_u}, 1)", u_star.shape
            )
        if isinstance(minimiser, SwitchedMinimiser):
            self.supplied_switching = ca.Function(
                "S_supplied", [t, x, lam, p], [minimiser.switching(t, x, lam, p)],
                ["t", "x", "lam", "p"], ["S"],
            )  # fmt: skip
        return u_star, ("supplied",) * problem.n_u, sym(0, 1)

    def _box_minimiser(self, H, Hu, u):
        prob = self.problem
        lo, hi = prob.control_lower, prob.control_upper
        kinds, parts, switching = [], [], []
        curvature = [ca.DM(np.nan)] * prob.n_u  # d2H/du_i^2 of the quadratic channels
        hess = ca.jacobian(Hu, u)
        for i in range(prob.n_u):
            h_ii = hess[i, i]
            row_dep_u = ca.depends_on(Hu[i], u)
            if i in self.singular_controls:
                kinds.append("affine")
                switching.append(Hu[i])
                parts.append(ca.DM(self.singular_controls[i]))
                continue
            if not row_dep_u:
                if not (np.isfinite(lo[i]) and np.isfinite(hi[i])):
                    raise ProblemDefinitionError(
                        f"control_lower[{i}]/control_upper[{i}]",
                        "finite bounds for a channel in which H is affine (bang-bang)",
                        (lo[i], hi[i]),
                    )
                kinds.append("affine")
                S = Hu[i]
                switching.append(S)
                mid, half = 0.5 * (lo[i] + hi[i]), 0.5 * (hi[i] - lo[i])
                if self.smoothing > 0:
                    parts.append(mid - half * ca.tanh(S / self.smoothing))
                else:
                    parts.append(mid - half * ca.sign(S))
                continue
            others = [j for j in range(prob.n_u) if j != i]
            coupled = any(ca.depends_on(hess[i, j], u) or not _is_zero(hess[i, j]) for j in others)
            if ca.depends_on(h_ii, u) or coupled:
                raise ProblemDefinitionError(
                    "problem",
                    "H quadratic in each control with a diagonal Hessian, or affine "
                    "(otherwise pass minimiser=...)",
                    f"channel {i} is neither",
                )
            # H quadratic in u_i: the stationary point is exact from any linearisation point.
            u0 = ca.DM.zeros(prob.n_u)
            g0 = ca.substitute([Hu[i]], [u], [u0])[0]
            c = ca.substitute([h_ii], [u], [u0])[0]
            self._require_positive_constant(i, c)
            curvature[i] = c
            kinds.append("quadratic")
            stationary = -g0 / c
            parts.append(ca.fmin(ca.fmax(stationary, lo[i]), hi[i]))
        sym = type(self.problem.state)
        self._curvature_expr = ca.vertcat(*[sym(c) for c in curvature])
        return ca.vertcat(*[sym(p) for p in parts]), tuple(kinds), ca.vertcat(sym(0, 1), *switching)

    def _require_positive_constant(self, i: int, c) -> None:
        """Refuse the stationary-point law of channel i if its curvature is a constant <= 0."""
        prob = self.problem
        if ca.depends_on(c, ca.vertcat(prob.time, prob.state, self._lam)):
            return  # decided along a solution (`check_curvature`)
        pv = ca.DM(prob.parameter_values)
        value = float(ca.evalf(ca.substitute([c], [prob.parameters], [pv])[0]))
        if not value > 0:
            raise ProblemDefinitionError(
                "minimiser",
                f"a minimiser=... for control channel {i}: H's curvature d2H/du^2 in it is not "
                "positive, so its stationary point is not a minimum of H (the closed-form law "
                "would maximise H or have no minimum)",
                f"d2H/du{i}^2 = {value:g}",
            )

    def _build_terminal(self, sym) -> None:
        prob = self.problem
        tf, p = prob.time, prob.parameters
        x, lam = prob.state, self._lam
        h = prob.terminal_expression
        n_h = h.shape[0]
        nu = sym.sym("nu", n_h)
        phi = prob.terminal_cost
        lam_res = lam - ca.gradient(phi, x) - ca.mtimes(ca.jacobian(h, x).T, nu)
        parts = [h, lam_res]
        if prob.final_time.is_free:
            u_star = self.control(tf, x, lam, p)
            H_f = ca.substitute(
                [prob.running_cost + ca.dot(lam, prob.dynamics)], [prob.control], [u_star]
            )[0]
            dphidt = ca.jacobian(phi, tf) + ca.mtimes(nu.T, ca.jacobian(h, tf))
            parts.append(H_f + dphidt)
        self.n_nu = n_h
        self.terminal = ca.Function(
            "terminal",
            [tf, x, lam, nu, p],
            [ca.vertcat(*parts)],
            ["tf", "x", "lam", "nu", "p"],
            ["residual"],
        )

    # ------------------------------------------------------------------------------------
    def terminal_residual(
        self, tf: float, x_f: ArrayLike, lam_f: ArrayLike, nu: ArrayLike | None = None
    ) -> np.ndarray:
        """Transversality residual at the final time.

        ``[h(tf, x_f); lam_f - dphi/dx - (dh/dx)^T nu; (free tf) H(tf) + dphi/dt + nu^T dh/dt]``,
        of length ``n_h + n_x (+ 1)``.

        Parameters
        ----------
        tf : float
            Final time [s].
        x_f, lam_f : array_like, shape (n_x,)
            State and costate at tf.
        nu : array_like, shape (n_h,), optional
            Terminal-manifold multipliers (default zeros).

        Returns
        -------
        ndarray, shape (n_h + n_x,) or (n_h + n_x + 1,)
            Zero at an extremal; the last entry only for a free final time.
        """
        nu = np.zeros(self.n_nu) if nu is None else np.asarray(nu, dtype=float)
        out = self.terminal(tf, x_f, lam_f, nu, self.problem.parameter_values)
        return np.array(out).ravel()

    def singular_channels(
        self, t: ArrayLike, x: ArrayLike, lam: ArrayLike, *, tol: float = SINGULAR_EXACT
    ) -> tuple[int, ...]:
        """Affine channels whose switching function vanishes along the sampled arc.

        ``max |S_i| <= tol * (1 + max |lam|)`` marks channel i singular: H does not determine
        it (the torque in vertical ascent, where S_tau = lam_omega / I = 0).

        Parameters
        ----------
        t : array_like, shape (N,)
            Time grid [s].
        x, lam : array_like, shape (n_x, N)
            States and costates.
        tol : float
            Relative threshold on ``max |S_i|``, by how the costate was obtained:
            `ocp.tolerances` (``SINGULAR_EXACT``, ``SINGULAR_SHOOTING``, ``SINGULAR_DIRECT``).

        Returns
        -------
        tuple of int
            The singular channel indices (empty without affine channels).
        """
        affine = self.structure.affine_channels
        if not affine:
            return ()
        S = evaluate_on_grid(self.switching, t, x, lam, self.problem.parameter_values)[0]
        scale = 1.0 + float(np.max(np.abs(lam)))
        return tuple(ch for k, ch in enumerate(affine) if np.max(np.abs(S[k])) <= tol * scale)

    def check_curvature(self, t: ArrayLike, x: ArrayLike, lam: ArrayLike) -> None:
        """Raise unless H's curvature is positive on every quadratic channel along a solution.

        The stationary-point law of a ``quadratic`` channel minimises H only where
        ``d2H/du_i^2 > 0``. A constant curvature was decided when the system was built; one
        that depends on (t, x, lam) is evaluated here on the grid ``t`` (N,), ``x``, ``lam``
        (n_x, N).

        Parameters
        ----------
        t : array_like, shape (N,)
            Time grid [s].
        x, lam : array_like, shape (n_x, N)
            States and costates on it (``H = L + lam^T f``).

        Raises
        ------
        ProblemDefinitionError
            Naming ``minimiser``: where the curvature is <= 0 a problem-supplied minimiser is
            needed.
        """
        quadratic = [i for i, k in enumerate(self.structure.kinds) if k == "quadratic"]
        if self.curvature_decided or not quadratic:
            return
        c = evaluate_on_grid(self.curvature, t, x, lam, self.problem.parameter_values)[0]
        for i in quadratic:
            k = int(np.argmin(c[i]))
            if not c[i, k] > 0:
                raise ProblemDefinitionError(
                    "minimiser",
                    f"a minimiser=... for control channel {i}: H's curvature d2H/du^2 in it is "
                    "not positive along the solution, so the stationary point is not a minimum",
                    f"d2H/du{i}^2 = {c[i, k]:g} at t = {float(np.atleast_1d(t)[k]):g}",
                )

    def hamiltonian_along(
        self, t: ArrayLike, x: ArrayLike, lam: ArrayLike, u: ArrayLike | None = None
    ) -> np.ndarray:
        """H on a grid: at the given controls ``u`` (n_u, N), or at u* when ``u`` is None.

        Parameters
        ----------
        t : array_like, shape (N,)
            Time grid [s].
        x, lam : array_like, shape (n_x, N)
            States and costates.
        u : array_like, shape (n_u, N), optional
            Controls; None evaluates H at the minimising control ``u*(t, x, lam)``.

        Returns
        -------
        ndarray, shape (N,)
            ``H = L + lam^T f``.
        """
        pv = self.problem.parameter_values
        if u is None:
            z = np.vstack([np.asarray(x, float), np.asarray(lam, float)])
            return evaluate_on_grid(self.hamiltonian, t, z, pv)[0].ravel()
        return evaluate_on_grid(self.H, t, x, u, lam, pv)[0].ravel()


def _is_zero(expr) -> bool:
    try:
        return bool(ca.DM(ca.evalf(expr)).is_zero()) if not expr.is_symbolic() else False
    except RuntimeError:
        return False


def _unpickled(
    problem: OptimalControlProblem,
    smoothing: float,
    minimiser: Callable | None,
    singular_controls: dict[int, float],
) -> PMPSystem:
    """A `PMPSystem` to be derived on first use (`PMPSystem.__reduce__`)."""
    system = PMPSystem.__new__(PMPSystem)
    system.problem, system.smoothing = problem, smoothing
    system.minimiser, system.singular_controls = minimiser, singular_controls
    system.__dict__["_unbuilt"] = True
    return system


def pmp_system(problem: OptimalControlProblem, *, minimiser: Callable | None = None) -> PMPSystem:
    """The `PMPSystem` of ``problem`` (with ``minimiser``, if given), built once per pair.

    Problems are immutable, so certificates, comparisons and costate maps of one problem can
    share its AD-derived functions instead of rebuilding them. The systems are kept in the
    problem's own `derived` record, by minimiser object (by identity: two different callables
    are two systems, even if they compute the same law).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem.
    minimiser : callable, optional
        ``minimiser(t, x, lam, params) -> u`` for a control set that is not a box.

    Returns
    -------
    PMPSystem
        Shared by every caller with the same problem and minimiser.

    Raises
    ------
    ProblemDefinitionError
        As `PMPSystem` (e.g. a stationary-point law refused for a non-positive curvature,
        asking for ``minimiser=``); nothing is cached then.
    """
    systems = problem.derived.setdefault("pmp_systems", {})
    try:
        return systems[minimiser]
    except KeyError:
        system = systems[minimiser] = PMPSystem(problem, minimiser=minimiser)
        return system
