"""Controllability: the Kalman matrix of a frozen plant and the finite-horizon Gramian.

References
----------
R. E. Kalman, Y. C. Ho, K. S. Narendra, "Controllability of linear dynamical systems",
Contributions to Differential Equations 1, 1963.
C.-T. Chen, *Linear System Theory and Design*, 3rd ed., 1999, sec. 6.2 and 6.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from ocp.errors import ProblemDefinitionError
from ocp.linear import LinearPlant

__all__ = [
    "ControllabilityReport",
    "controllability_matrix",
    "controllability",
    "reachability_gramian",
    "minimum_energy",
]


@dataclass(frozen=True)
class ControllabilityReport:
    """Rank and singular values of ``C = [B, AB, ..., A^(n-1) B]``.

    ``singular_values`` are those of the raw matrix C (as in the seed report's table; they
    depend on the units of the states, so compare them only between plants in one unit system).

    Parameters
    ----------
    rank : int
        The numerical rank of C.
    n_x : int
        The number of states (controllable iff ``rank == n_x``).
    singular_values : ndarray, shape (n_x,)
        Of C, in decreasing order.
    """

    rank: int
    n_x: int
    singular_values: np.ndarray

    @property
    def is_controllable(self) -> bool:
        return self.rank == self.n_x


def controllability_matrix(A: ArrayLike, B: ArrayLike) -> np.ndarray:
    """``[B, AB, A^2 B, ..., A^(n-1) B]``, shape (n, n m).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
        Reshaped to n rows (a vector is one column).

    Returns
    -------
    ndarray, shape (n, n m)

    Raises
    ------
    ProblemDefinitionError
        A not square.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    if A.shape[0] != A.shape[1]:
        raise ProblemDefinitionError("A", "a square matrix", A.shape)
    blocks, AkB = [], B
    for _ in range(A.shape[0]):
        blocks.append(AkB)
        AkB = A @ AkB
    return np.hstack(blocks)


def controllability(
    A: ArrayLike, B: ArrayLike, *, rtol: float | None = None
) -> ControllabilityReport:
    """Rank (numpy's SVD threshold unless ``rtol`` is given) and singular values of C.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    rtol : float, optional
        Singular values below ``rtol * sigma_max`` count as zero (default numpy's
        ``matrix_rank`` threshold).

    Returns
    -------
    ControllabilityReport
        Rank, n and the singular values of ``C = [B, AB, ..., A^(n-1) B]``.
    """
    C = controllability_matrix(A, B)
    sv = np.linalg.svd(C, compute_uv=False)
    tol = None if rtol is None else rtol * sv[0]
    return ControllabilityReport(
        rank=int(np.linalg.matrix_rank(C, tol=tol)), n_x=C.shape[0], singular_values=sv
    )


def reachability_gramian(
    plant: LinearPlant, t0: float, tf: float, *, rtol: float = 1e-10, atol: float = 1e-13
) -> np.ndarray:
    """Finite-horizon Gramian ``W(tf) = integral_t0^tf Phi(tf, s) B B^T Phi(tf, s)^T ds``.

    Computed by its differential form, as in the seed report, with ``W(t0) = 0``::

        dW/dt = A(t) W + W A(t)^T + B(t) B(t)^T

    ``W`` is positive definite iff the plant is controllable on [t0, tf]; the minimum energy
    ``integral ||u||^2 dt`` that steers ``x(t0) = 0`` to ``x(tf) = x_f`` is
    ``x_f^T W^-1 x_f`` (`minimum_energy`).

    Parameters
    ----------
    plant : LinearPlant
        ``A(t)``, ``B(t)`` (the drift does not enter).
    t0, tf : float
        The horizon [s], ``tf > t0``.
    rtol, atol : float
        Tolerances of the DOP853 integration.

    Returns
    -------
    ndarray, shape (n_x, n_x)
        ``W(tf)``, symmetrised.

    Raises
    ------
    ProblemDefinitionError
        ``tf <= t0``.
    """
    if not tf > t0:
        raise ProblemDefinitionError("tf", f"tf > t0 = {t0}", tf)
    n = plant.n_x

    def rhs(t, w):
        A, B, _ = plant.at(t)
        W = w.reshape(n, n)
        return (A @ W + W @ A.T + B @ B.T).ravel()

    sol = solve_ivp(rhs, (t0, tf), np.zeros(n * n), method="DOP853", rtol=rtol, atol=atol)
    W = sol.y[:, -1].reshape(n, n)
    return 0.5 * (W + W.T)


def minimum_energy(W: ArrayLike, x_f: ArrayLike) -> float:
    """``x_f^T W^-1 x_f``: the least ``integral ||u||^2 dt`` reaching ``x_f`` from rest.

    Parameters
    ----------
    W : array_like, shape (n, n)
        The reachability Gramian (`reachability_gramian`), positive definite.
    x_f : array_like, shape (n,)
        The target state.

    Returns
    -------
    float
        The minimum control energy (units of ``u^2 s``).
    """
    W = np.asarray(W, dtype=float)
    x_f = np.asarray(x_f, dtype=float)
    return float(x_f @ np.linalg.solve(W, x_f))
