"""The PMP pieces of a convex powered descent: the thrust-annulus minimiser and its switch.

A `ocp.landing.PoweredDescentProblem` is data; how H is minimised over its thrust annulus
``rho1 <= ||T|| <= rho2`` is the indirect side's business. With the states of
``problem.to_ocp``, ``x = [r, v, m]``, and the library's convention ``H = L + lam^T f``::

    H = lam_r^T v + lam_v^T (g + T/m + ...) - lam_m alpha ||T||

is minimised over the direction of T by the primer vector ``-lam_v / ||lam_v||``, and over
its magnitude ``||T||`` (H is affine in it, with slope S) by ``rho2`` where

    S(x, lam) = -||lam_v|| / m - alpha lam_m

is negative and ``rho1`` where it is positive: the max-min-max structure of A&P 2007, Sec. III.

References
----------
B. Acikmese, S. R. Ploen, "Convex programming approach to powered descent guidance for Mars
landing", J. Guid. Control Dyn. 30(5), 2007, Sec. III.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import casadi as ca
import numpy as np

from indirect.minimiser import SwitchedMinimiser
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IX3

__all__ = ["powered_descent_minimiser", "powered_descent_switching"]


def _primer(lam):
    """(unit primer direction lam_v / ||lam_v||, ||lam_v||); the 1e-300 keeps it finite at 0."""
    lam_v = lam[IX3.v1 : IX3.v3 + 1]
    norm = ca.sqrt(ca.sumsqr(lam_v) + 1e-300)
    return lam_v / norm, norm


def powered_descent_minimiser(
    problem: PoweredDescentProblem, smoothing: float = 0.0
) -> SwitchedMinimiser | Callable:
    """The pointwise minimiser of H over the thrust annulus, for `indirect.PMPSystem`.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The landing; its vehicle gives rho1, rho2 [N] and alpha [s/m].
    smoothing : float
        eps >= 0 of the magnitude's homotopy (in the units of S): 0 gives the exact
        bang-bang law; eps > 0 replaces the magnitude by ``mid - half tanh(S / eps)``
        (``mid, half = (rho2 +- rho1) / 2``), smooth for shooting, tending to it as eps -> 0.

    Returns
    -------
    SwitchedMinimiser or callable
        ``minimiser(t, x, lam, params) -> T`` (CasADi, (3, 1), [N]) on the states of
        ``problem.to_ocp``. For ``smoothing = 0`` a `SwitchedMinimiser` (its two laws and S,
        so the multi-arc solver switches exactly where S = 0), else a plain callable.

    Raises
    ------
    ProblemDefinitionError
        If ``smoothing`` is not a finite number >= 0.
    """
    if not (np.isfinite(smoothing) and smoothing >= 0):
        raise ProblemDefinitionError("smoothing", "a finite eps >= 0", smoothing)
    veh = problem.vehicle
    # module-level functions bound by `functools.partial` rather than closures: the laws (and
    # a PMP system holding them) pickle, so a crosscheck report crosses processes
    switching = partial(_switching, veh.alpha)
    if smoothing == 0:
        return SwitchedMinimiser(
            switching=switching,
            upper=partial(_thrust, veh.thrust_max),
            lower=partial(_thrust, veh.thrust_min),
        )
    return partial(_smoothed_thrust, veh.thrust_max, veh.thrust_min, veh.alpha, smoothing)


def _switching(alpha: float, t, x, lam, p):
    """S = -||lam_v|| / m - alpha lam_m."""
    return -_primer(lam)[1] / x[IX3.m] - alpha * lam[IX3.m]


def _thrust(rho: float, t, x, lam, p):
    """Thrust of magnitude ``rho`` along the primer vector."""
    return -rho * _primer(lam)[0]


def _smoothed_thrust(rho2: float, rho1: float, alpha: float, smoothing: float, t, x, lam, p):
    """The magnitude ``mid - half tanh(S / eps)`` along the primer vector."""
    mid = 0.5 * (rho2 + rho1)
    half = 0.5 * (rho2 - rho1)
    magnitude = mid - half * ca.tanh(_switching(alpha, t, x, lam, p) / smoothing)
    return -magnitude * _primer(lam)[0]


def powered_descent_switching(problem: PoweredDescentProblem) -> ca.Function:
    """The thrust magnitude's switching function S as a CasADi Function.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The landing; its vehicle gives alpha [s/m].

    Returns
    -------
    casadi.Function
        ``S_thrust(x, lam) -> S = -||lam_v|| / m - alpha lam_m`` (x, lam of length 7, the
        states of ``problem.to_ocp``); ``||T|| = rho2`` where S < 0, ``rho1`` where S > 0.
    """
    x = ca.SX.sym("x", len(IX3))
    lam = ca.SX.sym("lam", len(IX3))
    S = -ca.norm_2(lam[IX3.v1 : IX3.v3 + 1]) / x[IX3.m] - problem.vehicle.alpha * lam[IX3.m]
    return ca.Function("S_thrust", [x, lam], [S])
