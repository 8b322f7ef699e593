"""Measured errors: a second solve of a direct result on a coarser mesh, and what it implies.

The certificate and the comparisons never model an error from an order and a step alone: they
measure it. For a direct solution on N intervals the same transcription solves the same problem
on N/2 intervals (warm-started from the fine solution; the built NLP is cached, so a repeated
measurement costs one IPOPT solve), and

* a PMP residual of the fine solution is predicted from the coarse one, ``r_N ~ r_{N/2} 2^-q``
  (q the solution's order for that condition, from its `Accuracy`); the coarse residual is a
  measurement of what discretisation alone produces, independent of any error in the fine
  solution or its costate map;
* a quantity y (cost, final time, costate) of the fine solution is in error by about
  ``|y_N - y_{N/2}| / (2^q - 1)`` (Richardson).
"""

from __future__ import annotations

from dataclasses import replace

from crosscheck._owner import method_of
from crosscheck.registry import MIN_INTERVALS
from guidance.direct import IpoptOptions, solve_direct
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid

__all__ = [
    "MARGIN",
    "MIN_INTERVALS",
    "coarse_direct",
    "coarse_transcription",
    "extremal_rate",
    "intervals_of",
    "richardson",
]

# Each measured error is multiplied by this margin before it becomes a tolerance: the
# asymptotic ratio 2^-q holds only approximately on the meshes used (a switch moves within
# its interval from one mesh to the next).
MARGIN = 2.0


def extremal_rate(problem, traj, pmp) -> float:
    """The extremal's fastest rate [1/s]: the largest eigenvalue modulus of the canonical
    system's Jacobian at 11 samples, and at least 1/T (a chain of integrators has no
    eigenvalue to speak of yet still varies on the horizon's scale).

    It does not size any tolerance; it decides whether a coarse mesh is in the asymptotic
    range (``h rho`` small), where a residual scales as ``h^q``.
    """
    import numpy as np

    t = traj.t
    sample = np.unique(np.linspace(0, t.size - 1, min(t.size, 11)).astype(int))
    z = np.vstack([traj.x[:, sample], traj.costate[:, sample]])
    jac = evaluate_on_grid(pmp.canonical_jacobian, t[sample], z, problem.parameter_values)[0]
    n2 = 2 * problem.n_x
    eig = (
        float(np.max(np.abs(np.linalg.eigvals(jac[:, k * n2 : (k + 1) * n2]))))
        for k in range(sample.size)
    )
    return max(1.0 / max(t[-1] - t[0], np.finfo(float).tiny), *eig)


def coarse_direct(problem, result):
    """The same direct method on half the intervals, warm-started from ``result`` (cached):
    the coarse solve of the method that owns ``result`` (`crosscheck.methods.method_of`).

    Returns None when the mesh cannot be halved (fewer than 4 intervals).
    """
    owner = method_of(result)
    if owner is None:
        raise ProblemDefinitionError("result", "a result of a direct method", type(result))
    return owner.coarse(problem, result)


def coarse_transcription(problem, result):
    """The same transcription on half the intervals, warm-started from ``result`` (cached).

    Returns None when the mesh cannot be halved (fewer than 4 intervals).
    """
    if "coarse" in result.derived:  # measured once per result, kept with it
        return result.derived["coarse"]
    method = result.transcription.method
    if method.intervals < MIN_INTERVALS:
        return None
    coarse_method = replace(method, intervals=method.intervals // 2)
    tol = result.accuracy.solver_tolerance if result.accuracy else 1e-8
    coarse = solve_direct(
        problem, coarse_method, guess=result.trajectory, options=IpoptOptions(tol=tol)
    )
    result.derived["coarse"] = coarse
    return coarse


def intervals_of(result) -> int:
    """The mesh intervals N of a direct result (asked of the method that owns it)."""
    owner = method_of(result)
    if owner is None:
        raise ProblemDefinitionError("result", "a result of a direct method", type(result))
    return owner.intervals_of(result)


def richardson(fine: float, coarse: float, ratio: float, order: float) -> float:
    """Error estimate of ``fine`` from a solve whose step was ``ratio`` times larger.

    ``|fine - coarse| / (ratio^q - 1)``; for an order below ~0.1 the estimate is the
    difference itself.
    """
    denom = max(ratio ** min(order, 50.0) - 1.0, 1.0 if order < 0.1 else 1e-300)
    return abs(fine - coarse) / denom
