"""Linearization by AD and linear plants as problem data.

A `LinearPlant` is ``dx/dt = A(t) x + B(t) u + c(t)`` with A, B, c given as a CasADi Function of
time. It comes either from `linearize` (Jacobians of a nonlinear ``f`` by CasADi AD along a trim
``(x*(t), u*(t))``, with the affine drift ``c = f(x*, u*) - dx*/dt`` kept, not dropped) or from
printed matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ocp.errors import ProblemDefinitionError
from ocp.problem import FixedTime, OptimalControlProblem, QuadraticWeights

if TYPE_CHECKING:  # names used in annotations only (lq_problem imports ocp.problem when called)
    from ocp.problem import Symbolic
    from ocp.trajectory import Trajectory

__all__ = ["LinearPlant", "linearize", "lq_problem", "reference_interpolant"]


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearPlant:
    """``dx/dt = A(t) x + B(t) u + c(t)`` (deviation coordinates about a trim).

    Parameters
    ----------
    matrices : casadi.Function
        ``t -> (A, B, c)`` with shapes (n_x, n_x), (n_x, n_u), (n_x, 1).
    name : str
        How the plant was obtained ("hover, derived by AD", "hover, as published", ...).
    """

    matrices: ca.Function
    name: str = ""

    @property
    def n_x(self) -> int:
        return self.matrices.size1_out(0)

    @property
    def n_u(self) -> int:
        return self.matrices.size2_out(1)

    @property
    def is_time_varying(self) -> bool:
        t = ca.SX.sym("t")
        return any(ca.depends_on(out, t) for out in self.matrices.call([t]))

    def at(self, t: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric ``(A, B, c)`` at time ``t``; c has shape (n_x,).

        Parameters
        ----------
        t : float
            Time [s] (an LTI plant gives the same matrices at every t).

        Returns
        -------
        A, B, c : ndarray
            Shapes (n_x, n_x), (n_x, n_u) and (n_x,).
        """
        A, B, c = self.matrices(float(t))
        return np.array(A), np.array(B), np.array(c).ravel()

    def expression(self, t: Symbolic, x: Symbolic, u: Symbolic, *, drift: bool = True) -> Symbolic:
        """``A(t) x + B(t) u (+ c(t))`` as a CasADi expression in the given symbols.

        Parameters
        ----------
        t, x, u : casadi.SX or casadi.MX
            Time, state (n_x, 1) and control (n_u, 1) symbols.
        drift : bool
            Include ``c(t)`` (default True; False gives the pure deviation dynamics).

        Returns
        -------
        casadi.SX or casadi.MX
            The dynamics, shape (n_x, 1).
        """
        A, B, c = self.matrices(t)
        out = ca.mtimes(A, x) + ca.mtimes(B, u)
        return out + c if drift else out

    @staticmethod
    def constant(A, B, c=None, *, name: str = "") -> LinearPlant:
        """An LTI plant from numeric matrices.

        Parameters
        ----------
        A : array_like, shape (n_x, n_x)
        B : array_like, shape (n_x, n_u)
            A 1-D ``B`` is one row (n_x = 1).
        c : array_like, shape (n_x,), optional
            The constant drift (default zeros).
        name : str
            How the plant was obtained.

        Returns
        -------
        LinearPlant
            Constant ``matrices``: ``t -> (A, B, c)``.

        Raises
        ------
        ProblemDefinitionError
            A not square, B or c of the wrong size, or non-finite entries.
        """
        A = np.atleast_2d(np.asarray(A, dtype=float))
        B = np.atleast_2d(np.asarray(B, dtype=float))
        n_x = A.shape[0]
        if A.shape != (n_x, n_x):
            raise ProblemDefinitionError("A", "a square matrix", A.shape)
        if B.shape[0] != n_x:
            raise ProblemDefinitionError("B", f"{n_x} rows", B.shape)
        c = np.zeros(n_x) if c is None else np.asarray(c, dtype=float).ravel()
        if c.shape != (n_x,):
            raise ProblemDefinitionError("c", f"{n_x} values", c.shape)
        for key, arr in (("A", A), ("B", B), ("c", c)):
            if not np.all(np.isfinite(arr)):
                raise ProblemDefinitionError(key, "finite values", arr)
        t = ca.SX.sym("t")
        fun = ca.Function("plant", [t], [ca.DM(A), ca.DM(B), ca.DM(c)], ["t"], ["A", "B", "c"])
        return LinearPlant(matrices=fun, name=name)


def linearize(
    f: ca.Function,
    x_trim: ArrayLike,
    u_trim: ArrayLike,
    *,
    time: ca.SX | None = None,
    parameters: ArrayLike | None = None,
    name: str = "",
) -> LinearPlant:
    """Linearize ``f(t, x, u, params)`` about a trim by CasADi AD.

    Parameters
    ----------
    f : casadi.Function
        Dynamics with inputs ``(t, x, u, p)`` (as `ProblemFunctions.f`).
    x_trim, u_trim : array_like or casadi.SX expression of ``time``
        The trim; expressions in ``time`` give a time-varying (LTV) plant.
    time : casadi.SX, optional
        The symbol in which a time-varying trim is written.
    parameters : array_like, optional
        Values for ``p``.
    name : str
        The plant's label (`LinearPlant.name`).

    Returns
    -------
    LinearPlant
        ``A = df/dx``, ``B = df/du`` at the trim and the drift
        ``c(t) = f(t, x*, u*) - dx*/dt``, which is zero exactly when the trim is a solution of
        the dynamics (the hover of a variable-mass vehicle is not: c_m = -alpha m0 g).
    """
    t = ca.SX.sym("t") if time is None else time
    p = ca.DM(np.zeros(f.size1_in(3))) if parameters is None else ca.DM(parameters)
    xs = ca.SX(ca.DM(np.asarray(x_trim, float))) if not isinstance(x_trim, ca.SX) else x_trim
    us = ca.SX(ca.DM(np.asarray(u_trim, float))) if not isinstance(u_trim, ca.SX) else u_trim
    x = ca.SX.sym("x", f.size1_in(1))
    u = ca.SX.sym("u", f.size1_in(2))
    fx = f(t, x, u, p)
    A = ca.substitute([ca.jacobian(fx, x)], [x, u], [xs, us])[0]
    B = ca.substitute([ca.jacobian(fx, u)], [x, u], [xs, us])[0]
    c = f(t, xs, us, p) - ca.jacobian(xs, t)
    fun = ca.Function("plant", [t], [A, B, c], ["t"], ["A", "B", "c"])
    return LinearPlant(matrices=fun, name=name)


def reference_interpolant(reference: Trajectory, name: str = "x_ref") -> ca.Function:
    """A CasADi Function ``t -> x_ref(t)`` interpolating a `Trajectory`'s states (cubic B-spline).

    Cubic rather than linear: a piecewise-linear reference has a kink at every sample, which
    makes an adaptive integrator of the feedforward equation crawl (40x more steps for the
    Part II reference, for a change in the tracker's energy below 1e-5 relative).

    Parameters
    ----------
    reference : Trajectory
        Its samples ``x`` (n_x, N) on ``t`` (N,) are interpolated.
    name : str
        The CasADi Function's name.

    Returns
    -------
    casadi.Function
        ``t -> x_ref(t)``, shape (n_x, 1); callable on CasADi symbols (so it enters a cost
        expression).
    """
    values = np.asarray(reference.x, dtype=float)
    grid = [np.asarray(reference.t, float)]
    return ca.interpolant(name, "bspline", grid, values.ravel(order="F"))


def lq_problem(
    plant: LinearPlant,
    *,
    name: str,
    Q: ArrayLike,
    R: ArrayLike,
    initial_state: ArrayLike,
    tf: float,
    Qf: ArrayLike | None = None,
    reference: Trajectory | None = None,
    drift: bool = False,
    control_lower: ArrayLike | None = None,
    control_upper: ArrayLike | None = None,
    state_names: tuple[str, ...] = (),
    control_names: tuple[str, ...] = (),
    state_units: tuple[str, ...] = (),
    control_units: tuple[str, ...] = (),
    description: str = "",
) -> OptimalControlProblem:
    """A linear-quadratic `OptimalControlProblem` on a `LinearPlant`.

    ``J = (x(tf))^T Qf x(tf) + integral (x - x_ref)^T Q (x - x_ref) + u^T R u dt`` on
    ``dx/dt = A(t) x + B(t) u (+ c(t) when drift)``, with the seed report's convention of no
    1/2 factors. ``reference`` is a `Trajectory` (interpolated by `reference_interpolant`);
    without it x_ref = 0.

    Parameters
    ----------
    plant : LinearPlant
        The dynamics (n_x states, n_u controls).
    name : str
        The problem's name.
    Q : array_like, shape (n_x, n_x) or (n_x,)
        State weight, symmetric positive semidefinite (a vector is its diagonal).
    R : array_like, shape (n_u, n_u) or (n_u,)
        Control weight, symmetric positive definite.
    initial_state : array_like, shape (n_x,)
        ``x(0)``.
    tf : float
        The fixed final time [s].
    Qf : array_like, shape (n_x, n_x) or (n_x,), optional
        Terminal weight, positive semidefinite (default zeros).
    reference : Trajectory, optional
        The state reference ``x_ref(t)`` of a tracking cost (default none: regulation to 0).
    drift : bool
        Include the plant's drift ``c(t)`` in the dynamics (default False: the deviation
        dynamics).
    control_lower, control_upper : array_like, shape (n_u,), optional
        A control box (default unbounded).
    state_names, control_names, state_units, control_units : tuple of str
        Labels carried by the problem and its trajectories.
    description : str
        One line for listings.

    Returns
    -------
    OptimalControlProblem
        With `FixedTime` ``tf``, the cost above and its `QuadraticWeights`.

    Raises
    ------
    ProblemDefinitionError
        Weights of the wrong shape, non-symmetric, or not PSD (Q, Qf) / PD (R).
    """
    n_x, n_u = plant.n_x, plant.n_u

    def weight(key, value, n, strict):
        W = np.asarray(value, dtype=float)
        if W.ndim == 1:
            W = np.diag(W)
        if W.shape != (n, n):
            raise ProblemDefinitionError(key, f"shape ({n}, {n}) or {n} diagonal entries", W.shape)
        if not np.all(np.isfinite(W)) or not np.allclose(W, W.T):
            raise ProblemDefinitionError(key, "a finite symmetric matrix", W)
        eig = np.linalg.eigvalsh(W)
        if (strict and eig.min() <= 0) or eig.min() < -1e-12 * max(1.0, abs(eig).max()):
            raise ProblemDefinitionError(
                key, "positive definite" if strict else "positive semidefinite", eig.tolist()
            )
        return W

    Q_m = weight("Q", Q, n_x, False)
    R_m = weight("R", R, n_u, True)
    Qf_m = np.zeros((n_x, n_x)) if Qf is None else weight("Qf", Qf, n_x, False)
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", n_x)
    u = ca.SX.sym("u", n_u)
    err = x if reference is None else x - reference_interpolant(reference)(t)
    running = ca.bilin(ca.DM(Q_m), err, err) + ca.bilin(ca.DM(R_m), u, u)
    return OptimalControlProblem(
        name=name,
        state=x,
        control=u,
        time=t,
        dynamics=plant.expression(t, x, u, drift=drift),
        running_cost=running,
        terminal_cost=ca.bilin(ca.DM(Qf_m), x, x),
        initial_state=np.asarray(initial_state, dtype=float),
        final_time=FixedTime(tf),
        control_lower=_bound(control_lower, n_u, -np.inf),
        control_upper=_bound(control_upper, n_u, np.inf),
        state_names=state_names,
        control_names=control_names,
        state_units=state_units,
        control_units=control_units,
        description=description,
        meta={"plant": plant.name},
        quadratic_weights=QuadraticWeights(Q=Q_m, R=R_m, Qf=Qf_m),
    )


def _bound(value: ArrayLike | None, n: int, default: float) -> np.ndarray:
    """A control bound as given (validated by the problem), or ``default`` on every channel."""
    return np.full(n, default) if value is None else np.asarray(value)
