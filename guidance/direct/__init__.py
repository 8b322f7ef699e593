"""guidance.direct: transcriptions of an OptimalControlProblem to an NLP solved by IPOPT.

The common case is `solve_direct`; `DirectTranscription` builds once and re-solves with a new
initial state, new parameters, or a warm start from any `Trajectory` or previous result.

Costate convention of everything here: minimisation, ``H = L + p^T f``, ``p(t) = dV/dx``
(LQR: ``p = 2 S x``). How the raw NLP multipliers relate to p is documented in
`guidance.direct.result`; each transcription owns its map (`TranscriptionMethod.costate_map`).
Subclass the abstract `TranscriptionMethod` to add a transcription.
"""

from __future__ import annotations

from collections.abc import Sequence

from guidance.direct.joint import solve_joint
from guidance.direct.methods import (
    CONTROLS,
    DirectMultipleShooting,
    HermiteSimpson,
    Radau,
    TranscriptionMethod,
    Trapezoidal,
    mesh_nodes,
)
from guidance.direct.multiphase import MultiPhaseResult, solve_phases
from guidance.direct.options import IpoptOptions, status_from_ipopt
from guidance.direct.result import (
    DirectResult,
    IpoptAttempt,
    MultiplierBlock,
    Multipliers,
    NlpPoint,
)
from guidance.direct.transcription import DirectTranscription, clear_cache
from ocp.errors import ProblemDefinitionError
from ocp.problem import MultiPhaseProblem, OptimalControlProblem
from ocp.trajectory import Trajectory

#: What may start a direct solve: a trajectory, a previous result (a warm start), or nothing.
_Guess = Trajectory | DirectResult | None

__all__ = [
    "CONTROLS",
    "DirectResult",
    "DirectTranscription",
    "HermiteSimpson",
    "IpoptAttempt",
    "IpoptOptions",
    "MultiPhaseResult",
    "DirectMultipleShooting",
    "MultiplierBlock",
    "Multipliers",
    "NlpPoint",
    "Radau",
    "TranscriptionMethod",
    "Trapezoidal",
    "clear_cache",
    "status_from_ipopt",
    "mesh_nodes",
    "solve_direct",
    "solve_joint",
    "solve_phases",
]


def solve_direct(
    problem: OptimalControlProblem | MultiPhaseProblem,
    method: TranscriptionMethod | None = None,
    *,
    guess: _Guess | Sequence[_Guess] = None,
    options: IpoptOptions | None = None,
    phases: str = "sequential",
) -> DirectResult | MultiPhaseResult:
    """Solve an optimal control problem by direct transcription and IPOPT.

    Parameters
    ----------
    problem : OptimalControlProblem or MultiPhaseProblem
        A multi-phase problem is solved phase by phase with the state handoff
        ``x_{k+1}(0) = x_k(tf_k)`` (`guidance.direct.multiphase`).
    method : Trapezoidal, HermiteSimpson, Radau or DirectMultipleShooting, optional
        Default ``HermiteSimpson(intervals=100)``.
    guess : Trajectory or DirectResult (or a sequence of them, one per phase), optional
    options : IpoptOptions, optional
    phases : {"sequential", "joint"}
        Multi-phase semantics: each phase optimal for its own cost given the previous phase's
        end state (the seed report's mission; default), or one NLP minimising the total cost
        with the linkage x_{k+1}(0) = x_k(tf_k) as equality constraints
        (`guidance.direct.joint`, started from the sequential solution).

    Returns
    -------
    DirectResult or MultiPhaseResult
        Status, trajectory (t: (N,), x: (n_x, N), u: (n_u, N)), cost, stats, multipliers by
        block. A failed solve returns its status and last iterate; it does not raise.

    Raises
    ------
    ProblemDefinitionError
        Bad input, before any solve.

    Examples
    --------
    The scalar LQ problem ``min int_0^2 (2 x^2 + 0.5 u^2) dt + 3 x(2)^2``,
    ``dx/dt = 0.7 x + 1.3 u``, ``x(0) = 1.5``, whose optimum is known in closed form (the
    scalar Riccati equation solved by separation of variables, as in
    ``tests/indirect/test_riccati.py``): ``V(0, x0) = S(0) x0^2 = 2.258418`` and
    ``p(0) = 2 S(0) x0 = 3.011224``.
    On 20 Hermite-Simpson intervals the NLP's cost is within 1e-5 of it (relative):

    >>> import casadi as ca
    >>> from ocp import FixedTime, OptimalControlProblem
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> problem = OptimalControlProblem(
    ...     name="scalar-lq", state=x, control=u, dynamics=0.7 * x + 1.3 * u,
    ...     running_cost=2 * x**2 + 0.5 * u**2, terminal_cost=3 * x**2,
    ...     initial_state=[1.5], final_time=FixedTime(2.0),
    ... )
    >>> from guidance.direct import HermiteSimpson, solve_direct
    >>> result = solve_direct(problem, HermiteSimpson(intervals=20))
    >>> print(result.status.name, f"{result.cost:.6f}")
    SOLVED 2.258433
    >>> result.trajectory.x.shape  # (n_x, N): the nodes and the interval midpoints
    (1, 41)
    >>> p = result.costate_trajectory()  # p = dV/dx from the NLP multipliers, at the nodes
    >>> print(p.costate.shape, f"{p.costate[0, 0]:.4f}")
    (1, 21) 3.0112
    """
    if isinstance(problem, MultiPhaseProblem):
        guesses = None
        if guess is not None:
            if not isinstance(guess, Sequence):
                raise ProblemDefinitionError(
                    "guess", "a sequence of guesses (one per phase)", guess
                )
            guesses = list(guess)
            if len(guesses) != len(problem.phases):
                raise ProblemDefinitionError(
                    "guess", f"{len(problem.phases)} guesses (one per phase)", len(guesses)
                )
        if phases not in ("sequential", "joint"):
            raise ProblemDefinitionError("phases", "'sequential' or 'joint'", phases)

        def transcribe(phase: OptimalControlProblem) -> DirectTranscription:
            return DirectTranscription(phase, method, options=options)

        if phases == "joint":
            return solve_joint(problem, transcribe, guesses, options)
        return solve_phases(problem, transcribe, guesses)
    if not isinstance(problem, OptimalControlProblem):
        raise ProblemDefinitionError(
            "problem", "an OptimalControlProblem or MultiPhaseProblem", type(problem).__name__
        )
    if isinstance(guess, Sequence):
        raise ProblemDefinitionError("guess", "one Trajectory or DirectResult (one phase)", guess)
    return DirectTranscription(problem, method, options=options).solve(guess=guess)
