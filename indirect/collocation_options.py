"""The indirect collocation method, its solver options and solve_bvp's status map.

`Collocation` carries only the method's discretisation (the initial mesh size);
`CollocationOptions` carries solve_bvp's tolerances, the mesh limit, the smoothing
continuation, the evaluator and the time limit, and is passed as ``options=`` to
`indirect.solve_collocation` and `indirect.CollocationSolver`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ocp.errors import ProblemDefinitionError, SolverError
from ocp.limits import check_time_limit
from ocp.status import Status

__all__ = ["Collocation", "CollocationOptions", "status_from_bvp"]

# The one place where solve_bvp's termination codes become a `Status` (scipy docs,
# `solve_bvp`, "status", and its TERMINATION_MESSAGES, which add code 3): every code has a
# test in tests/indirect/test_collocation.py.
_BVP_STATUS = {
    0: Status.SOLVED,
    1: Status.MAX_MESH_NODES,
    2: Status.NUMERICAL_ERROR,  # singular Jacobian of the collocation system
    3: Status.NOT_CONVERGED,  # boundary conditions not met within the Newton iterations
}


def status_from_bvp(code: int) -> Status:
    """Map a `scipy.integrate.solve_bvp` status code to a `Status`.

    ``0`` SOLVED, ``1`` MAX_MESH_NODES, ``2`` NUMERICAL_ERROR (singular collocation
    Jacobian), ``3`` NOT_CONVERGED (boundary-condition tolerance not met).

    Parameters
    ----------
    code : int
        ``solve_bvp``'s ``status``.

    Returns
    -------
    Status

    Raises
    ------
    SolverError
        For a code scipy does not document (a backend outcome we cannot interpret).
    """
    try:
        return _BVP_STATUS[int(code)]
    except (KeyError, TypeError, ValueError):
        raise SolverError("solve_bvp", code, "undocumented solve_bvp status") from None


def _positive(name: str, value, *, integer: bool = False, allow_zero: bool = False):
    kinds = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    ok = isinstance(value, kinds) and not isinstance(value, bool)  # 4.0 is not an integer
    if ok:
        ok = np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        kind = "an integer" if integer else "a finite number"
        raise ProblemDefinitionError(name, f"{kind} {'>= 0' if allow_zero else '> 0'}", value)
    return int(value) if integer else float(value)


@dataclass(frozen=True, kw_only=True)
class Collocation:
    """Indirect collocation by `scipy.integrate.solve_bvp`: the method's own discretisation.

    solve_bvp adapts its mesh; the method fixes only where it starts. The solver's
    tolerances, mesh limit, continuation and time limit are `CollocationOptions`.

    Parameters
    ----------
    nodes : int, default 101
        Size of the uniform initial mesh when no initial guess supplies one.

    Raises
    ------
    ProblemDefinitionError
        ``nodes`` not an integer >= 2.
    """

    nodes: int = 101

    def __post_init__(self) -> None:
        nodes = _positive("Collocation.nodes", self.nodes, integer=True)
        if nodes < 2:
            raise ProblemDefinitionError("Collocation.nodes", "at least 2 nodes", nodes)
        object.__setattr__(self, "nodes", nodes)

    @property
    def name(self) -> str:
        """The method's label in results and reports."""
        return "collocation"


@dataclass(frozen=True, kw_only=True)
class CollocationOptions:
    """Options of indirect collocation by `scipy.integrate.solve_bvp` (immutable).

    Parameters
    ----------
    tol : float, default 1e-6
        solve_bvp's tolerance on the relative RMS collocation residual of each interval
        (the seed report's 1e-6).
    bc_tol : float, optional
        Tolerance on each boundary residual (solve_bvp's default: ``tol``).
    max_nodes : int, default 5000
        Mesh-node limit; reaching it gives `Status.MAX_MESH_NODES` with the last iterate.
    smoothing : tuple of float, default ()
        Continuation schedule ``(eps_1, eps_2, ...)`` for bang-bang channels, each solve
        warm-starting the next (e.g. ``(1.0, 0.3, 0.1, 0.03)``); empty for the exact law.
        Irrelevant (but harmless) when no channel is affine in H.
    constraint_tol : float, default 1e-6
        A path constraint above this on the solution gives `Status.CONSTRAINT_VIOLATED`.
    evaluator : {"auto", "compiled", "map"}
        How the AD-derived right-hand side and Jacobians are evaluated over the mesh:
        ``"map"``, one `casadi.Function.map` call per evaluation; ``"compiled"``, the same
        Functions emitted as C by CasADi's code generator and looped over the nodes natively
        (needs a C compiler; built once per problem and cached on disk), which avoids the
        per-entry numpy/CasADi conversion; ``"auto"``, compiled when a compiler is found.
    verbose : {0, 1, 2}
        solve_bvp's verbosity.
    time_limit : float or None
        Wall-time limit of one `CollocationSolver.solve` call, continuation stages included
        [s] (None: no limit). solve_bvp has no callback, so the clock is checked in each of
        its evaluations of the right-hand side, its Jacobian and the boundary conditions;
        reaching it returns `Status.TIME_LIMIT` with the last iterate solve_bvp evaluated
        the Jacobian at (its current mesh and solution).

    Raises
    ------
    TypeError
        An unknown option name, at construction.
    ProblemDefinitionError
        An invalid value, naming the option.
    """

    tol: float = 1e-6
    bc_tol: float | None = None
    max_nodes: int = 5000
    smoothing: tuple[float, ...] = ()
    constraint_tol: float = 1e-6
    evaluator: str = "auto"
    verbose: int = 0
    time_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "time_limit", check_time_limit("options.time_limit", self.time_limit)
        )
        object.__setattr__(self, "tol", _positive("options.tol", self.tol))
        if self.bc_tol is not None:
            object.__setattr__(self, "bc_tol", _positive("options.bc_tol", self.bc_tol))
        max_nodes = _positive("options.max_nodes", self.max_nodes, integer=True)
        object.__setattr__(self, "max_nodes", max_nodes)
        try:
            raw = np.atleast_1d(np.asarray(self.smoothing, dtype=object)).ravel()
            # No bool, string or complex read as a number (float(True) == 1.0).
            if isinstance(self.smoothing, (str, bytes)) or not all(
                isinstance(e, (int, float, np.integer, np.floating)) and not isinstance(e, bool)
                for e in raw
            ):
                raise TypeError
            eps = tuple(float(e) for e in raw)
        except (TypeError, ValueError):
            raise ProblemDefinitionError(
                "options.smoothing", "a sequence of eps >= 0", self.smoothing
            ) from None
        if any(not (np.isfinite(e) and e >= 0) for e in eps):
            raise ProblemDefinitionError(
                "options.smoothing", "a sequence of finite eps >= 0", self.smoothing
            )
        object.__setattr__(self, "smoothing", eps)
        object.__setattr__(
            self,
            "constraint_tol",
            _positive("options.constraint_tol", self.constraint_tol, allow_zero=True),
        )
        if self.evaluator not in ("auto", "compiled", "map"):
            raise ProblemDefinitionError(
                "options.evaluator", "'auto', 'compiled' or 'map'", self.evaluator
            )
        if isinstance(self.verbose, bool) or self.verbose not in (0, 1, 2):
            raise ProblemDefinitionError("options.verbose", "0, 1 or 2", self.verbose)
