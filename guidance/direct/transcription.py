"""`DirectTranscription`: an `OptimalControlProblem` as an NLP, built once and re-solved by IPOPT.

The NLP itself, its scaling and the cache of built structures are in
`guidance.direct._structure`; this module holds the user-facing object: scales, guesses, the
fallback ladder of IPOPT runs and the result in the problem's units.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from guidance.direct._structure import clear_cache, structure
from guidance.direct.methods import (
    HermiteSimpson,
    TranscriptionMethod,
)
from guidance.direct.options import IpoptOptions, status_from_ipopt
from guidance.direct.result import (
    DirectResult,
    IpoptAttempt,
    MultiplierBlock,
    Multipliers,
    NlpPoint,
)
from ocp.errors import ProblemDefinitionError, SolverError
from ocp.limits import Deadline
from ocp.problem import OptimalControlProblem, TargetState
from ocp.result import SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["DirectTranscription", "clear_cache"]

# Failures worth a retry along the fallback ladder. INFEASIBLE and MAX_ITERATIONS are answers
# (a local infeasibility certificate, the user's own limit) and are returned as they are.
_RETRY = frozenset({Status.NUMERICAL_ERROR, Status.NOT_CONVERGED, Status.UNBOUNDED})


@dataclass(frozen=True, eq=False)
class _Scales:
    """The internal units of a transcription (never seen at the public boundary).

    Attributes
    ----------
    x : ndarray, shape (n_x,)
        State units s_x (``x = s_x X``).
    u : ndarray, shape (n_u,)
        Control units s_u.
    t : float
        Time unit s_t [s] (the tf guess).
    cost : float
        Cost unit s_J (the NLP minimises J / s_J).
    """

    x: np.ndarray
    u: np.ndarray
    t: float
    cost: float


class DirectTranscription:
    """An `OptimalControlProblem` transcribed by ``method``: build once, re-solve many times.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem, exactly as stated for every other method.
    method : Trapezoidal, HermiteSimpson, Radau or DirectMultipleShooting
        The transcription (default ``HermiteSimpson(intervals=100)``).
    options : IpoptOptions, optional
        Default options of every solve of this transcription.

    Raises
    ------
    ProblemDefinitionError
        ``problem`` or ``method`` of the wrong type.

    Notes
    -----
    _Scales (internal only): ``s_x = max(1, |x0|, |x_target|)`` per state, ``s_u`` the largest
    finite control bound magnitude (1 if unbounded), ``s_t`` the tf guess, ``s_J =
    max(1, |J(guess)|)`` for the default guess. They are fixed when the transcription is
    created and never cross the public boundary: trajectories, costs and multipliers come back
    in the problem's units.

    Build cost: constructing the object expands the NLP to SX and creates IPOPT with its exact
    Hessian (``build_time``; ~0 on a cache hit). The first *warm-started* solve also creates a
    second IPOPT instance with warm-start options (``warm_start_init_point``), once, sharing
    the first one's derivative Functions (no second derivation).

    Costates: minimisation, ``H = L + p^T f``, ``p = dV/dx``; see `DirectResult.costate_estimate`
    and `guidance.direct.result` for the multiplier-to-costate maps.

    Pickling: a transcription pickles as what it is built from, ``(problem, method,
    options)``; the NLP, its IPOPT instances and scales are not serialised. An unpickled one
    builds them again (the same NLP: the build is deterministic in the problem's Functions, and
    a cache hit in a process that built the structure already) on first use, e.g. `solve`;
    reading ``problem``, ``method`` or ``options`` builds nothing. Its ``build_time`` and
    ``cached`` are then those of the rebuild.
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        method: TranscriptionMethod | None = None,
        *,
        options: IpoptOptions | None = None,
    ) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError(
                "problem", "an OptimalControlProblem", type(problem).__name__
            )
        method = HermiteSimpson(intervals=100) if method is None else method
        if not isinstance(method, TranscriptionMethod):  # a user's own subclass is welcome
            raise ProblemDefinitionError(
                "method",
                "a TranscriptionMethod (Trapezoidal, HermiteSimpson, Radau, "
                "DirectMultipleShooting or a subclass of one's own)",
                method,
            )
        if options is not None and not isinstance(options, IpoptOptions):
            raise ProblemDefinitionError("options", "an IpoptOptions", options)
        self.problem = problem
        self.method = method
        self.options = options or IpoptOptions()
        # the control box as arrays (OptimalControlProblem fills in +-inf where unbounded)
        self._lower = np.asarray(problem.control_lower, dtype=float)
        self._upper = np.asarray(problem.control_upper, dtype=float)
        t0 = time.perf_counter()
        self._s, self.cached = structure(problem, method)
        self._s.solver(self.options, False)  # IPOPT and its exact Hessian are part of the build
        self.build_time = time.perf_counter() - t0
        self._set_scaling()
        self._bounds = tuple(ca.DM(b) for b in self._variable_bounds())

    # -- pickling -------------------------------------------------------------------------
    def __reduce__(self) -> tuple[Any, ...]:
        return (_unpickled, (self.problem, self.method, self.options))

    if not TYPE_CHECKING:  # hidden from mypy, which would otherwise accept any attribute name

        def __getattr__(self, name: str) -> Any:
            # reached only for an attribute not set: the built parts of an unpickled
            # transcription (see the class docstring), built now, once
            if not name.startswith("__") and self.__dict__.pop("_unbuilt", False):
                self.__init__(self.problem, self.method, options=self.options)
                return getattr(self, name)
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # -- scaling --------------------------------------------------------------------------
    def _set_scaling(self) -> None:
        pb, s = self.problem, self._s
        s_x = np.maximum(1.0, np.abs(pb.initial_state))
        if isinstance(pb.terminal, TargetState):
            idx = list(pb.terminal.indices)
            s_x[idx] = np.maximum(s_x[idx], np.abs(pb.terminal.values))
        bounds = np.vstack([self._lower, self._upper])
        finite = np.where(np.isfinite(bounds), np.abs(bounds), 0.0).max(axis=0)
        s_u = np.where(finite > 0, finite, 1.0)
        s_t = float(pb.final_time.guess)
        self._scales = _Scales(x=s_x, u=s_u, t=s_t, cost=1.0)
        z0 = self._guess_vector(None)
        par = self._parameters(None, None)
        J0 = float(s.nlp_function(z0, par)[0])
        s_J = max(1.0, abs(J0)) if np.isfinite(J0) else 1.0
        self._scales = _Scales(x=s_x, u=s_u, t=s_t, cost=s_J)
        self._z_scale = np.concatenate(
            [np.tile(s_x, s.n_xp), np.tile(s_u, s.n_up), [s_t] if s.free else []]
        )
        self._g_scale = np.ones(s.ng)
        for b in s.blocks:
            if b.state_scaled:
                self._g_scale[b.offset : b.offset + b.rows * b.cols] = np.tile(s_x, b.cols)

    def _parameters(
        self,
        initial_state: ArrayLike | None,
        parameters: ArrayLike | None,
        tf: float | None = None,
    ) -> np.ndarray:
        """The NLP parameter vector ``[x0, p, tf, s_x, s_u, s_t, s_J]`` (`_structure`)."""
        pb, sc = self.problem, self._scales
        x0 = pb.initial_state if initial_state is None else np.asarray(initial_state, float)
        pv = pb.parameter_values if parameters is None else np.asarray(parameters, float)
        tf = pb.final_time.guess if tf is None else tf
        return np.concatenate([x0, pv, [tf], sc.x, sc.u, [sc.t, sc.cost]])

    # -- guesses --------------------------------------------------------------------------
    def _default_guess(self, x0: np.ndarray) -> Trajectory:
        pb = self.problem
        tf = pb.final_time.guess
        xf = np.array(x0, dtype=float)
        if isinstance(pb.terminal, TargetState):
            xf[list(pb.terminal.indices)] = pb.terminal.values
        u = np.clip(np.zeros(pb.n_u), self._lower, self._upper)
        return Trajectory(
            t=np.array([0.0, tf]), x=np.column_stack([x0, xf]), u=np.column_stack([u, u])
        )

    def _guess_vector(self, guess: Trajectory | None, x0: np.ndarray | None = None) -> np.ndarray:
        s, pb = self._s, self.problem
        if guess is None:
            guess = self._default_guess(pb.initial_state if x0 is None else x0)
        tf = guess.tf if s.free else pb.final_time.guess
        if s.free:
            lo, hi = _tf_bounds(pb)
            tf = float(np.clip(tf, lo, hi))
        # Resample on the guess's own normalized time so a guess of another horizon still maps.
        span = guess.tf - guess.t0
        tx = guess.t0 + self.method.state_grid * span
        tu = guess.t0 + self.method.control_grid * span
        X = guess(tx)
        U = np.clip(guess.control_at(tu), self._lower[:, None], self._upper[:, None])
        sc = self._scales
        parts = [(X / sc.x[:, None]).ravel(order="F"), (U / sc.u[:, None]).ravel(order="F")]
        if s.free:
            parts.append(np.array([tf / sc.t]))
        return np.concatenate(parts)

    # -- solve ----------------------------------------------------------------------------
    def solve(
        self,
        *,
        initial_state: ArrayLike | None = None,
        parameters: ArrayLike | None = None,
        tf: float | None = None,
        guess: Trajectory | DirectResult | None = None,
        options: IpoptOptions | None = None,
    ) -> DirectResult:
        """Solve (or re-solve) the NLP.

        Parameters
        ----------
        initial_state : array_like, shape (n_x,), optional
            A new x(0) (default: the problem's).
        parameters : array_like, shape (n_p,), optional
            New parameter values (default: the problem's).
        tf : float, optional
            A new horizon [s] for a fixed-final-time problem (default: the problem's).
        guess : Trajectory or DirectResult, optional
            A `Trajectory` (any method's solution, an LQR rollout, ...) is resampled on the
            grid; a `DirectResult` of the same structure also supplies its multipliers
            (a true warm start). Default: x0 held (target states interpolated), u = 0
            clipped to the box, tf = its guess.
        options : IpoptOptions, optional
            Overrides the transcription's options for this solve.

        Returns
        -------
        DirectResult
            On failure: the failure status, the last iterate and its multipliers.

        Raises
        ------
        ProblemDefinitionError
            Inputs of the wrong size or type.
        """
        t_start = time.perf_counter()
        pb = self.problem
        opts = self.options if options is None else options
        if not isinstance(opts, IpoptOptions):
            raise ProblemDefinitionError("options", "an IpoptOptions", opts)
        x0 = (
            pb.initial_state
            if initial_state is None
            else _vec("initial_state", initial_state, pb.n_x)
        )
        pv = pb.parameter_values if parameters is None else _vec("parameters", parameters, pb.n_p)
        par = self._parameters(x0, pv, self._horizon(tf))
        start = self._start(guess, x0)
        run, attempts = self._ladder(opts, start, par)
        tol = opts.tol if run.status is Status.SOLVED else opts.acceptable_tol
        return self._result(run, attempts, par, t_start, tol)

    def _horizon(self, tf: float | None) -> float | None:
        """A checked new fixed horizon [s] (None: the problem's)."""
        if tf is None:
            return None
        if self._s.free:
            raise ProblemDefinitionError("tf", "None for a free-final-time problem", tf)
        if isinstance(tf, bool) or not isinstance(tf, (int, float, np.floating, np.integer)):
            raise ProblemDefinitionError("tf", "a finite tf > 0 [s]", tf)
        value = float(tf)
        if not np.isfinite(value) or value <= 0:
            raise ProblemDefinitionError("tf", "a finite tf > 0 [s]", tf)
        return value

    def _start(self, guess: object, x0: np.ndarray) -> _Start:
        """The scaled starting point of IPOPT from ``guess`` (see `solve`)."""
        pb, s = self.problem, self._s
        if (
            isinstance(guess, DirectResult)
            and guess.raw is not None
            and isinstance(guess.transcription, DirectTranscription)
            and guess.transcription._s is s
        ):
            raw, s_J = guess.raw, self._scales.cost
            return _Start(
                raw.z / self._z_scale,
                raw.lam_g * self._g_scale / s_J,
                raw.lam_x * self._z_scale / s_J,
            )
        if isinstance(guess, DirectResult):
            if guess.trajectory is None:
                raise ProblemDefinitionError("guess", "a result with a trajectory", None)
            return _Start(self._guess_vector(guess.trajectory, x0))
        if guess is None or isinstance(guess, Trajectory):
            if guess is not None and (guess.n_x != pb.n_x or guess.n_u != pb.n_u):
                raise ProblemDefinitionError(
                    "guess",
                    f"a Trajectory with {pb.n_x} states and {pb.n_u} controls",
                    (guess.n_x, guess.n_u),
                )
            return _Start(self._guess_vector(guess, x0))
        raise ProblemDefinitionError(
            "guess", "None, a Trajectory or a DirectResult", type(guess).__name__
        )

    def _ladder(
        self, opts: IpoptOptions, start: _Start, par: np.ndarray
    ) -> tuple[_Run, list[_Run]]:
        """IPOPT from ``start``, then, on a retryable failure, the fallback ladder.

        The ladder (`IpoptOptions.fallback`): adaptive mu from the same start; then a relaxed
        solve (tol 1e-5) whose iterate and multipliers warm-start a strict one; a relaxed
        success whose strict restart fails is returned as SOLVED_INACCURATE. No attempt starts
        once the user's time limit has passed. Returns the run reported and every attempt.
        """
        cold = _Start(start.z)
        deadline = Deadline(opts.time_limit)
        run = self._attempt(opts, start, par, "default")
        attempts = [run]
        if not (opts.fallback and not deadline.expired and run.status in _RETRY):
            return run, attempts
        run = self._attempt(opts.replace(mu_strategy="adaptive"), cold, par, "mu_strategy=adaptive")
        attempts.append(run)
        if deadline.expired or run.status not in _RETRY:
            return run, attempts
        relaxed_opts = opts.replace(mu_strategy="adaptive", tol=1e-5, acceptable_tol=1e-4)
        relaxed = self._attempt(relaxed_opts, cold, par, "relaxed")
        attempts.append(relaxed)
        if not relaxed.status.success:
            return relaxed, attempts
        inaccurate = replace(relaxed, status=Status.SOLVED_INACCURATE)
        if deadline.expired:  # out of time for the strict restart
            return inaccurate, attempts
        run = self._attempt(opts, _Start(relaxed.z, relaxed.lam_g, relaxed.lam_x), par,
                            "restart-from-relaxed")  # fmt: skip
        attempts.append(run)
        return (run if run.status.success else inaccurate), attempts

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pb, s = self.problem, self._s
        sc = self._scales
        lb = [np.full(s.n_x * s.n_xp, -np.inf), np.tile(self._lower / sc.u, s.n_up)]
        ub = [np.full(s.n_x * s.n_xp, np.inf), np.tile(self._upper / sc.u, s.n_up)]
        if s.free:
            lo, hi = _tf_bounds(pb)
            lb.append(np.array([lo / sc.t]))
            ub.append(np.array([hi / sc.t]))
        return np.concatenate(lb), np.concatenate(ub)

    def _attempt(self, opts: IpoptOptions, start: _Start, par: np.ndarray, stage: str) -> _Run:
        """One IPOPT run from ``start`` (warm when it carries multipliers)."""
        warm = start.lam_g is not None and start.lam_x is not None
        solver = self._s.solver(opts, warm)
        lbx, ubx = self._bounds
        # Python lists convert to DM ~1.6x faster than numpy arrays (CasADi 3.8); it matters
        # for the overhead of warm re-solves (benchmarks/bench_direct.py).
        args = dict(
            x0=_list(start.z), p=_list(par), lbx=lbx, ubx=ubx, lbg=self._s.lbg, ubg=self._s.ubg
        )
        if start.lam_g is not None and start.lam_x is not None:
            args.update(lam_g0=_list(start.lam_g), lam_x0=_list(start.lam_x))
        t0 = time.perf_counter()
        try:
            sol = solver(**args)
        except RuntimeError as err:  # CasADi raises only on errors it cannot return as a status
            raise SolverError("ipopt", str(err), "CasADi nlpsol raised") from err
        wall = time.perf_counter() - t0
        st = solver.stats()
        raw = st.get("return_status", "")
        if raw == "Invalid_Option":  # a value IPOPT rejects only when solving (e.g. ma97 absent)
            self._s.quarantine(opts, warm)
            raise ProblemDefinitionError(
                "options.extra",
                "option values IPOPT accepts (is that linear solver installed?)",
                opts.extra,
            )
        status = status_from_ipopt(raw)
        return _Run(
            status=status,
            attempt=IpoptAttempt(
                stage=stage,
                status=status,
                raw_status=raw,
                iterations=int(st.get("iter_count", 0)),
                solver_time=float(st.get("t_wall_total", wall)),
                wall_time=wall,
            ),
            z=_array(sol["x"]),
            f=float(sol["f"]),
            lam_g=_array(sol["lam_g"]),
            lam_x=_array(sol["lam_x"]),
        )

    def _multipliers(self, lam_g: np.ndarray, lam_x: np.ndarray, tf: float) -> Multipliers:
        """The multipliers (problem units) by named block, with their time grids [s]."""
        s = self._s
        iu = s.n_x * s.n_xp
        iz = iu + s.n_u * s.n_up
        blocks = {}
        for b in s.blocks:
            vals = lam_g[b.offset : b.offset + b.rows * b.cols].reshape((b.rows, b.cols), order="F")
            blocks[b.name] = MultiplierBlock(values=vals, t=b.tau * tf, description=b.description)
        blocks["control_bounds"] = MultiplierBlock(
            values=lam_x[iu:iz].reshape((s.n_u, s.n_up), order="F"),
            t=s.tau_u * tf,
            description="u_lo <= u <= u_hi (> 0 at an active upper bound, < 0 at a lower one)",
        )
        if s.free:
            blocks["final_time_bounds"] = MultiplierBlock(
                values=lam_x[-1:].reshape(1, 1),
                t=np.array([tf]),
                description="tf_lo <= tf <= tf_hi",
            )
        return Multipliers(blocks)

    def _trajectory(self, z: np.ndarray, tf: float) -> Trajectory | None:
        """The solution's trajectory on the state grid (None when not finite)."""
        pb, s, method = self.problem, self._s, self.method
        iu = s.n_x * s.n_xp
        X = z[:iu].reshape((s.n_x, s.n_xp), order="F")
        U = method.output_controls(z[iu : iu + s.n_u * s.n_up].reshape((s.n_u, s.n_up), order="F"))
        if s.n_up != s.n_xp:
            U = np.clip(U, self._lower[:, None], self._upper[:, None])
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(U)) and np.isfinite(tf)):
            return None
        meta = {"method": method.name, "intervals": method.intervals}
        return Trajectory.labelled(pb, t=s.tau_x * tf, x=X, u=U, meta=meta)

    def _result(
        self, run: _Run, attempts: list[_Run], par: np.ndarray, t_start: float, tol: float
    ) -> DirectResult:
        pb, s, method = self.problem, self._s, self.method
        sc = self._scales
        z = run.z * self._z_scale
        lam_g = run.lam_g * sc.cost / self._g_scale
        lam_x = run.lam_x * sc.cost / self._z_scale
        tf = float(z[-1]) if s.free else float(par[s.n_x + s.n_p])
        cost = run.f * sc.cost
        detail = f"IPOPT {run.attempt.raw_status}"
        if len(attempts) > 1:
            detail += f" after fallback ({', '.join(a.attempt.stage for a in attempts)})"
        stats = SolverStats(
            backend="ipopt",
            raw_status=run.attempt.raw_status,
            iterations=sum(a.attempt.iterations for a in attempts),
            wall_time=time.perf_counter() - t_start,
            solver_time=sum(a.attempt.solver_time for a in attempts),
            build_time=self.build_time,
            extra={"cached_build": self.cached, "n_variables": s.nz, "n_constraints": s.ng},
        )
        return DirectResult(
            problem_name=pb.name,
            method=method.name,
            status=run.status,
            trajectory=self._trajectory(z, tf),
            cost=cost if np.isfinite(cost) else None,
            stats=stats,
            detail=detail,
            multipliers=self._multipliers(lam_g, lam_x, tf),
            final_time=tf,
            transcription=self,
            raw=NlpPoint(z=z, lam_g=lam_g, lam_x=lam_x),
            attempts=tuple(a.attempt for a in attempts),
            accuracy=method.accuracy(tf, tol) if np.isfinite(tf) else None,
        )


def _unpickled(
    problem: OptimalControlProblem,
    method: TranscriptionMethod,
    options: IpoptOptions,
) -> DirectTranscription:
    """A transcription of ``problem`` by ``method`` to be built on first use (`__reduce__`)."""
    tr = DirectTranscription.__new__(DirectTranscription)
    tr.problem, tr.method, tr.options = problem, method, options
    tr.__dict__["_unbuilt"] = True
    return tr


@dataclass(frozen=True, eq=False)
class _Start:
    """Where IPOPT starts, scaled: the primal point z and, for a warm start, the multipliers."""

    z: np.ndarray
    lam_g: np.ndarray | None = None
    lam_x: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class _Run:
    """One IPOPT run: its record and its scaled primal-dual point.

    ``status`` is the one the result reports: the attempt's own, except for a relaxed
    fallback reported as SOLVED_INACCURATE (`DirectTranscription._ladder`).
    """

    attempt: IpoptAttempt
    z: np.ndarray
    f: float
    lam_g: np.ndarray
    lam_x: np.ndarray
    status: Status


def _tf_bounds(problem: OptimalControlProblem) -> tuple[float, float]:
    """The final-time bounds [s] (a `FreeTime` always has them after construction)."""
    bounds = problem.final_time.bounds
    if bounds is None:  # pragma: no cover - FreeTime.__post_init__ rejects it
        raise ProblemDefinitionError("final_time.bounds", "(lo, hi) [s]", None)
    return float(bounds[0]), float(bounds[1])


def _list(values) -> list:
    return np.asarray(values, dtype=float).tolist()


def _array(dm: ca.DM) -> np.ndarray:
    """A dense column DM as a 1-D array (fromiter over the elements: faster than ``full()``)."""
    return np.fromiter(dm.elements(), dtype=float, count=dm.numel())


def _vec(name: str, value, n: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ProblemDefinitionError(name, f"{n} real numbers", value) from None
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise ProblemDefinitionError(name, f"{n} finite real numbers", value)
    return arr
