"""`DirectTranscription`: an `OptimalControlProblem` as an NLP, built once and re-solved by IPOPT.

The NLP (decision vector z = [X, U, tf] in nondimensional units, all blocks named)::

    min  (phi(tf, x_N) + quadrature of L) / s_J
    s.t. (x_0 - x0) / s_x = 0                       block "initial"
         defects / s_x = 0                          blocks "defects" (and "defects_hermite")
         h(tf, x_N) = 0                             block "terminal"
         g(t_j, x_j, u_j) <= 0                      block "path"
         u_lo / s_u <= U <= u_hi / s_u              bounds "control_bounds"
         tf_lo / s_t <= tf <= tf_hi / s_t           bounds "final_time_bounds" (free tf)

with ``x = s_x * X``, ``u = s_u * U``, ``tf = s_t * tf_var``. The initial state, the problem
parameters, a fixed tf and the scales (s_x, s_u, s_t, s_J) are NLP *parameters*, so a new
initial state, new parameters or a new fixed horizon re-solve without rebuilding. Hessians are
exact (CasADi AD of the expanded SX graph; no finite differences).

Built structures are cached by a structural key (the serialized CasADi Functions f, L, phi,
h, g of the problem, whether tf is free, and the method), so building the same structure
twice -- even from two separately constructed but identical problem objects -- costs a hash.
"""

from __future__ import annotations

import ctypes
import hashlib
import time
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

from guidance.direct.methods import HermiteSimpson, MultipleShooting, Radau, Trapezoidal
from guidance.direct.options import IpoptOptions, ipopt_status
from guidance.direct.result import DirectResult, MultiplierBlock, Multipliers
from ocp.errors import ProblemDefinitionError, SolverError
from ocp.limits import Deadline
from ocp.problem import OptimalControlProblem, TargetState
from ocp.result import SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["DirectTranscription", "clear_cache"]

_METHODS = (Trapezoidal, HermiteSimpson, Radau, MultipleShooting)
# Failures worth a retry along the fallback ladder. INFEASIBLE and MAX_ITERATIONS are answers
# (a local infeasibility certificate, the user's own limit) and are returned as they are.
_RETRY = frozenset({Status.NUMERICAL_ERROR, Status.NOT_CONVERGED, Status.UNBOUNDED})

# Built structures by structural key, least recently used first; bounded so a long sweep
# over many meshes does not keep every compiled NLP alive.
_CACHE_SIZE = 64
_STRUCTURES: OrderedDict[tuple, _Structure] = OrderedDict()
_KEYS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def clear_cache() -> None:
    """Forget every built structure (the next build is a full one)."""
    _STRUCTURES.clear()
    _KEYS.clear()


def _structural_key(problem: OptimalControlProblem, method) -> tuple:
    per_method = _KEYS.setdefault(problem, {})
    if method.key() not in per_method:
        fn = problem.functions
        digest = hashlib.sha256()
        for fun in (fn.f, fn.L, fn.phi, fn.h, fn.g):
            digest.update(fun.serialize().encode())
        per_method[method.key()] = (method.key(), problem.final_time.is_free, digest.hexdigest())
    return per_method[method.key()]


@dataclass(frozen=True)
class _Block:
    name: str
    offset: int
    rows: int
    cols: int
    tau: np.ndarray  # normalized times of the columns
    state_scaled: bool  # rows scaled by 1/s_x
    description: str


class _Structure:
    """The expanded NLP of one (problem structure, method) and its IPOPT solvers by options."""

    def __init__(self, problem: OptimalControlProblem, method) -> None:
        n_x, n_u, n_p = problem.n_x, problem.n_u, problem.n_p
        fn = problem.functions
        self.method = method
        self.free = problem.final_time.is_free
        self.n_x, self.n_u, self.n_p = n_x, n_u, n_p
        tau_x, tau_u = method.state_grid, method.control_grid
        self.tau_x, self.tau_u = tau_x, tau_u
        self.n_xp, self.n_up = tau_x.size, tau_u.size
        self.nz = n_x * self.n_xp + n_u * self.n_up + int(self.free)
        self.npar = 2 * n_x + n_p + n_u + 3

        z = ca.MX.sym("z", self.nz)
        par = ca.MX.sym("par", self.npar)
        x0, p, tf_fixed, s_x, s_u, s_t, s_J = ca.vertsplit(
            par, np.cumsum([0, n_x, n_p, 1, n_x, n_u, 1, 1]).tolist()
        )
        iu = n_x * self.n_xp
        X = ca.reshape(z[:iu], n_x, self.n_xp) * ca.repmat(s_x, 1, self.n_xp)
        U = ca.reshape(z[iu : iu + n_u * self.n_up], n_u, self.n_up) * ca.repmat(s_u, 1, self.n_up)
        tf = z[-1] * s_t if self.free else tf_fixed
        tgrid = tf * ca.DM(tau_x).T

        defects, quad = method.discretize(fn.f, fn.L, tf, X, U, p, tgrid)
        xN = X[:, -1]
        parts: list[tuple[str, ca.MX, np.ndarray, bool, str]] = [
            ("initial", (X[:, 0] - x0) / s_x, np.zeros(1), True, "x(0) - x0 = 0")
        ]
        for name, expr, tau in defects:
            parts.append(
                (name, expr / ca.repmat(s_x, 1, expr.shape[1]), tau, True, f"{method.name} {name}")
            )
        n_h = problem.terminal_expression.shape[0]
        if n_h:
            parts.append(("terminal", fn.h(tf, xN, p), np.ones(1), False, "h(tf, x(tf)) = 0"))
        n_g = problem.path_constraints.shape[0]
        ix, jx = method.path_points
        if n_g:
            gm = fn.g.map(ix.size)(tgrid[:, ix.tolist()], X[:, ix.tolist()], U[:, jx.tolist()], p)
            parts.append(("path", gm, tau_x[ix], False, "g(t, x, u) <= 0"))
        self.blocks: list[_Block] = []
        offset = 0
        for name, expr, tau, scaled, desc in parts:
            self.blocks.append(
                _Block(name, offset, expr.shape[0], expr.shape[1], tau, scaled, desc)
            )
            offset += expr.numel()
        self.ng = offset
        G = ca.vertcat(*[ca.vec(e) for _, e, *_ in parts])
        J = (fn.phi(tf, xN, p) + quad) / s_J
        nlp_mx = ca.Function("nlp", [z, par], [J, G])
        nlp = nlp_mx.expand()
        zs, ps = ca.SX.sym("z", self.nz), ca.SX.sym("p", self.npar)
        Js, Gs = nlp(zs, ps)
        self.nlp_dict = {"x": zs, "p": ps, "f": Js, "g": Gs}
        self.nlp_function = nlp
        # The NLP as one Function (the oracle every IPOPT instance of this structure shares)
        self._oracle = ca.Function("nlp", [zs, ps], [Js, Gs], ["x", "p"], ["f", "g"])
        self._derivatives = {"cache": {"nlp_grad": _lagrangian_gradient(nlp_mx)}}
        lbg = np.zeros(self.ng)
        if n_g:
            lbg[self.blocks[-1].offset :] = -np.inf
        # Constant across solves: kept as DM so a re-solve does not convert them again.
        self.lbg, self.ubg = ca.DM(lbg), ca.DM.zeros(self.ng)
        self._solvers: dict[tuple, ca.Function] = {}

    def solver(self, options: IpoptOptions, warm: bool) -> ca.Function:
        """The IPOPT instance for ``options`` (cold or warm-start), built once.

        Building is mostly deriving the exact derivatives (gradient, constraint Jacobian,
        Lagrangian Hessian, all SX). The first instance derives them -- except the Lagrangian's
        gradient in (x, p), which IPOPT never calls and CasADi evaluates once per solve for
        ``lam_p``: that one comes from the MX graph with its mapped interval functions
        (`_lagrangian_gradient`, ~40 % of a build saved) -- and every later instance of this
        structure (the warm start, the fallback ladder, other options) is handed the same
        Functions, so it costs ~1/30 of a build (benchmarks/bench_direct.py).
        """
        key = options.key(warm)
        if key not in self._solvers:
            opts = options.casadi(warm=warm) | self._derivatives
            try:
                solver = ca.nlpsol("direct", "ipopt", self._oracle, opts)
            except RuntimeError as err:
                if "IPOPT option" in str(err) or "Invalid options" in str(err):
                    raise ProblemDefinitionError(
                        "options.extra", "option names and values IPOPT accepts", options.extra
                    ) from None
                raise SolverError("ipopt", str(err), "nlpsol could not be created") from err
            self._solvers[key] = solver
            self._share(solver)
        return self._solvers[key]

    def _share(self, solver: ca.Function) -> None:
        """Keep the derivative Functions of ``solver`` for every later instance."""
        for option, name in (("grad_f", "nlp_grad_f"), ("jac_g", "nlp_jac_g"),
                             ("hess_lag", "nlp_hess_l")):  # fmt: skip
            if option not in self._derivatives:
                try:
                    self._derivatives[option] = solver.get_function(name)
                except RuntimeError:  # not derived (e.g. a quasi-Newton Hessian)
                    pass

    def quarantine(self, options: IpoptOptions, warm: bool) -> None:
        """Drop a broken solver from the cache without ever destroying it (see _QUARANTINE)."""
        solver = self._solvers.pop(options.key(warm), None)
        if solver is not None:
            _QUARANTINE.append(solver)
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(solver))


def _lagrangian_gradient(nlp: ca.Function) -> ca.Function:
    """``nlp_grad`` as CasADi's Nlpsol defines it, by reverse AD of the MX graph.

    ``(x, p, lam_f, lam_g) -> (f, g, grad_x, grad_p)`` of ``lam_f f + lam_g^T g``. On the MX
    graph (interval functions under ``map``) its derivation costs milliseconds; the SX one,
    which nlpsol would derive otherwise, is the largest of its functions (~56,000 SX
    instructions for the ascent at 100 intervals). Evaluated once per solve, for ``lam_p``.
    """
    x, p = ca.MX.sym("x", nlp.size1_in(0)), ca.MX.sym("p", nlp.size1_in(1))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp.size1_out(1))
    f, g = nlp(x, p)
    lag = lam_f * f + ca.dot(lam_g, g)
    return ca.Function(
        "nlp_grad", [x, p, lam_f, lam_g], [f, g, ca.gradient(lag, x), ca.gradient(lag, p)],
        ["x", "p", "lam_f", "lam_g"], ["f", "g", "grad_gamma_x", "grad_gamma_p"],
    )  # fmt: skip


# IPOPT solvers that returned Invalid_Option. CasADi 3.8 segfaults when such a solver is
# destroyed (reproduced with a bare nlpsol and linear_solver="ma97"), so they are kept alive for
# the life of the process -- an extra reference count that is never released -- and never
# reused.
_QUARANTINE: list[ca.Function] = []


class DirectTranscription:
    """An `OptimalControlProblem` transcribed by ``method``: build once, re-solve many times.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem, exactly as stated for every other method.
    method : Trapezoidal, HermiteSimpson, Radau or MultipleShooting
        The transcription (default ``HermiteSimpson(intervals=100)``).
    options : IpoptOptions, optional
        Default options of every solve of this transcription.

    Raises
    ------
    ProblemDefinitionError
        ``problem`` or ``method`` of the wrong type.

    Notes
    -----
    Scales (internal only): ``s_x = max(1, |x0|, |x_target|)`` per state, ``s_u`` the largest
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
    """

    def __init__(self, problem: OptimalControlProblem, method=None, *, options=None) -> None:
        if not isinstance(problem, OptimalControlProblem):
            raise ProblemDefinitionError(
                "problem", "an OptimalControlProblem", type(problem).__name__
            )
        method = HermiteSimpson(intervals=100) if method is None else method
        if not isinstance(method, _METHODS):
            raise ProblemDefinitionError(
                "method", "Trapezoidal, HermiteSimpson, Radau or MultipleShooting", method
            )
        if options is not None and not isinstance(options, IpoptOptions):
            raise ProblemDefinitionError("options", "an IpoptOptions", options)
        self.problem = problem
        self.method = method
        self.options = options or IpoptOptions()
        t0 = time.perf_counter()
        key = _structural_key(problem, method)
        self.cached = key in _STRUCTURES
        if self.cached:
            _STRUCTURES.move_to_end(key)
        else:
            _STRUCTURES[key] = _Structure(problem, method)
            while len(_STRUCTURES) > _CACHE_SIZE:
                _STRUCTURES.popitem(last=False)
        self._s = _STRUCTURES[key]
        self._s.solver(self.options, False)  # IPOPT and its exact Hessian are part of the build
        self.build_time = time.perf_counter() - t0
        self._set_scaling()
        self._bounds = tuple(ca.DM(b) for b in self._variable_bounds())

    # -- scaling --------------------------------------------------------------------------
    def _set_scaling(self) -> None:
        pb, s = self.problem, self._s
        s_x = np.maximum(1.0, np.abs(pb.initial_state))
        if isinstance(pb.terminal, TargetState):
            idx = list(pb.terminal.indices)
            s_x[idx] = np.maximum(s_x[idx], np.abs(pb.terminal.values))
        bounds = np.vstack([pb.control_lower, pb.control_upper])
        finite = np.where(np.isfinite(bounds), np.abs(bounds), 0.0).max(axis=0)
        s_u = np.where(finite > 0, finite, 1.0)
        s_t = float(pb.final_time.guess)
        self._scales = (s_x, s_u, s_t, 1.0)
        z0 = self._guess_vector(None)
        par = self._parameters(None, None)
        J0 = float(s.nlp_function(z0, par)[0])
        s_J = max(1.0, abs(J0)) if np.isfinite(J0) else 1.0
        self._scales = (s_x, s_u, s_t, s_J)
        self._z_scale = np.concatenate(
            [np.tile(s_x, s.n_xp), np.tile(s_u, s.n_up), [s_t] if s.free else []]
        )
        self._g_scale = np.ones(s.ng)
        for b in s.blocks:
            if b.state_scaled:
                self._g_scale[b.offset : b.offset + b.rows * b.cols] = np.tile(s_x, b.cols)

    def _parameters(self, initial_state, parameters, tf=None) -> np.ndarray:
        pb = self.problem
        x0 = pb.initial_state if initial_state is None else initial_state
        pv = pb.parameter_values if parameters is None else parameters
        s_x, s_u, s_t, s_J = self._scales
        tf = pb.final_time.guess if tf is None else tf
        return np.concatenate([x0, pv, [tf], s_x, s_u, [s_t, s_J]])

    # -- guesses --------------------------------------------------------------------------
    def _default_guess(self, x0) -> Trajectory:
        pb = self.problem
        tf = pb.final_time.guess
        xf = np.array(x0, dtype=float)
        if isinstance(pb.terminal, TargetState):
            xf[list(pb.terminal.indices)] = pb.terminal.values
        u = np.clip(np.zeros(pb.n_u), pb.control_lower, pb.control_upper)
        return Trajectory(
            t=np.array([0.0, tf]), x=np.column_stack([x0, xf]), u=np.column_stack([u, u])
        )

    def _guess_vector(self, guess: Trajectory | None, x0=None) -> np.ndarray:
        s, pb = self._s, self.problem
        if guess is None:
            guess = self._default_guess(pb.initial_state if x0 is None else x0)
        tf = guess.tf if s.free else pb.final_time.guess
        if s.free:
            lo, hi = pb.final_time.bounds
            tf = float(np.clip(tf, lo, hi))
        # Resample on the guess's own normalized time so a guess of another horizon still maps.
        span = guess.tf - guess.t0
        tx = guess.t0 + self.method.state_grid * span
        tu = guess.t0 + self.method.control_grid * span
        X = guess(tx)
        U = np.clip(guess.control_at(tu), pb.control_lower[:, None], pb.control_upper[:, None])
        s_x, s_u, s_t, _ = self._scales
        parts = [(X / s_x[:, None]).ravel(order="F"), (U / s_u[:, None]).ravel(order="F")]
        if s.free:
            parts.append([tf / s_t])
        return np.concatenate(parts)

    # -- solve ----------------------------------------------------------------------------
    def solve(
        self,
        *,
        initial_state=None,
        parameters=None,
        final_time: float | None = None,
        initial_guess: Trajectory | DirectResult | None = None,
        options: IpoptOptions | None = None,
    ) -> DirectResult:
        """Solve (or re-solve) the NLP.

        Parameters
        ----------
        initial_state : array_like, shape (n_x,), optional
            A new x(0) (default: the problem's).
        parameters : array_like, shape (n_p,), optional
            New parameter values (default: the problem's).
        final_time : float, optional
            A new horizon [s] for a fixed-final-time problem.
        initial_guess : Trajectory or DirectResult, optional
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
        pb, s = self.problem, self._s
        opts = self.options if options is None else options
        if not isinstance(opts, IpoptOptions):
            raise ProblemDefinitionError("options", "an IpoptOptions", opts)
        x0 = (
            pb.initial_state
            if initial_state is None
            else _vec("initial_state", initial_state, pb.n_x)
        )
        pv = pb.parameter_values if parameters is None else _vec("parameters", parameters, pb.n_p)
        if final_time is not None:
            if s.free:
                raise ProblemDefinitionError(
                    "final_time", "None for a free-final-time problem", final_time
                )
            final_time = float(final_time)
            if not np.isfinite(final_time) or final_time <= 0:
                raise ProblemDefinitionError("final_time", "a finite tf > 0 [s]", final_time)
        par = self._parameters(x0, pv, final_time)
        lam_g0 = lam_x0 = None
        if (
            isinstance(initial_guess, DirectResult)
            and initial_guess.raw
            and (getattr(initial_guess.transcription, "_s", None) is s)
        ):
            raw = initial_guess.raw
            z0 = raw["z"] / self._z_scale
            s_J = self._scales[3]
            lam_g0 = raw["lam_g"] * self._g_scale / s_J
            lam_x0 = raw["lam_x"] * self._z_scale / s_J
        elif isinstance(initial_guess, DirectResult):
            if initial_guess.trajectory is None:
                raise ProblemDefinitionError("initial_guess", "a result with a trajectory", None)
            z0 = self._guess_vector(initial_guess.trajectory, x0)
        elif initial_guess is None or isinstance(initial_guess, Trajectory):
            if initial_guess is not None and (
                initial_guess.n_x != pb.n_x or initial_guess.n_u != pb.n_u
            ):
                raise ProblemDefinitionError(
                    "initial_guess",
                    f"a Trajectory with {pb.n_x} states and {pb.n_u} controls",
                    (initial_guess.n_x, initial_guess.n_u),
                )
            z0 = self._guess_vector(initial_guess, x0)
        else:
            raise ProblemDefinitionError(
                "initial_guess",
                "None, a Trajectory or a DirectResult",
                type(initial_guess).__name__,
            )
        lbx, ubx = self._bounds

        attempts = []
        deadline = Deadline(opts.time_limit)
        run = self._attempt(opts, lam_g0 is not None, z0, lam_g0, lam_x0, par, lbx, ubx, "default")
        attempts.append(run)
        # The fallback ladder starts no attempt once the user's time limit has passed.
        retry = opts.fallback and not deadline.expired
        if retry and run["status"] in _RETRY:
            run = self._attempt(
                opts.replace(mu_strategy="adaptive"),
                False,
                z0,
                None,
                None,
                par,
                lbx,
                ubx,
                "mu_strategy=adaptive",
            )
            attempts.append(run)
        if retry and not deadline.expired and run["status"] in _RETRY:
            relaxed_opts = opts.replace(mu_strategy="adaptive", tol=1e-5, acceptable_tol=1e-4)
            relaxed = self._attempt(relaxed_opts, False, z0, None, None, par, lbx, ubx, "relaxed")
            attempts.append(relaxed)
            if relaxed["status"].success and not deadline.expired:
                run = self._attempt(
                    opts,
                    True,
                    relaxed["z"],
                    relaxed["lam_g"],
                    relaxed["lam_x"],
                    par,
                    lbx,
                    ubx,
                    "restart-from-relaxed",
                )
                attempts.append(run)
                if not run["status"].success:
                    run = dict(relaxed, status=Status.SOLVED_INACCURATE)
            elif relaxed["status"].success:  # out of time for the strict restart
                run = dict(relaxed, status=Status.SOLVED_INACCURATE)
            else:
                run = relaxed
        tol = opts.tol if run["status"] is Status.SOLVED else opts.acceptable_tol
        return self._result(run, attempts, x0, par, t_start, tol)

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pb, s = self.problem, self._s
        s_x, s_u, s_t, _ = self._scales
        lb = [np.full(s.n_x * s.n_xp, -np.inf), np.tile(pb.control_lower / s_u, s.n_up)]
        ub = [np.full(s.n_x * s.n_xp, np.inf), np.tile(pb.control_upper / s_u, s.n_up)]
        if s.free:
            lo, hi = pb.final_time.bounds
            lb.append([lo / s_t])
            ub.append([hi / s_t])
        return np.concatenate(lb), np.concatenate(ub)

    def _attempt(self, opts, warm, z0, lam_g0, lam_x0, par, lbx, ubx, stage) -> dict:
        solver = self._s.solver(opts, warm)
        # Python lists convert to DM ~1.6x faster than numpy arrays (CasADi 3.8); it matters
        # for the overhead of warm re-solves (benchmarks/bench_direct.py).
        args = dict(x0=_list(z0), p=_list(par), lbx=lbx, ubx=ubx, lbg=self._s.lbg, ubg=self._s.ubg)
        if warm:
            args.update(lam_g0=_list(lam_g0), lam_x0=_list(lam_x0))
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
        return {
            "stage": stage,
            "status": ipopt_status(raw),
            "raw_status": raw,
            "iterations": int(st.get("iter_count", 0)),
            "solver_time": float(st.get("t_wall_total", wall)),
            "wall_time": wall,
            "z": _array(sol["x"]),
            "f": float(sol["f"]),
            "lam_g": _array(sol["lam_g"]),
            "lam_x": _array(sol["lam_x"]),
        }

    def _result(self, run, attempts, x0, par, t_start, tol) -> DirectResult:
        pb, s, method = self.problem, self._s, self.method
        s_x, s_u, s_t, s_J = self._scales
        z = run["z"] * self._z_scale
        lam_g = run["lam_g"] * s_J / self._g_scale
        lam_x = run["lam_x"] * s_J / self._z_scale
        iu = s.n_x * s.n_xp
        iz = iu + s.n_u * s.n_up
        X = z[:iu].reshape((s.n_x, s.n_xp), order="F")
        Ucols = z[iu:iz].reshape((s.n_u, s.n_up), order="F")
        tf = float(z[-1]) if s.free else float(par[s.n_x + s.n_p])
        t = s.tau_x * tf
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
        U = method.output_controls(Ucols)
        if s.n_up != s.n_xp:
            U = np.clip(U, pb.control_lower[:, None], pb.control_upper[:, None])
        finite = np.all(np.isfinite(X)) and np.all(np.isfinite(U)) and np.isfinite(tf)
        traj = (
            Trajectory.labelled(
                pb, t=t, x=X, u=U, meta={"method": method.name, "intervals": method.intervals}
            )
            if finite
            else None
        )
        cost = run["f"] * s_J
        detail = f"IPOPT {run['raw_status']}"
        if len(attempts) > 1:
            detail += f" after fallback ({', '.join(a['stage'] for a in attempts)})"
        stats = SolverStats(
            backend="ipopt",
            raw_status=run["raw_status"],
            iterations=sum(a["iterations"] for a in attempts),
            wall_time=time.perf_counter() - t_start,
            solver_time=sum(a["solver_time"] for a in attempts),
            build_time=self.build_time,
            extra={
                "attempts": [
                    {k: a[k] for k in ("stage", "raw_status", "iterations", "solver_time")}
                    | {"status": a["status"].name}
                    for a in attempts
                ],
                "cached_build": self.cached,
                "n_variables": s.nz,
                "n_constraints": s.ng,
            },
        )
        return DirectResult(
            problem_name=pb.name,
            method=method.name,
            status=run["status"],
            trajectory=traj,
            cost=cost if np.isfinite(cost) else None,
            stats=stats,
            detail=detail,
            multipliers=Multipliers(blocks),
            final_time=tf,
            transcription=self,
            raw={"z": z, "lam_g": lam_g, "lam_x": lam_x},
            accuracy=method.accuracy(tf, tol) if np.isfinite(tf) else None,
        )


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
