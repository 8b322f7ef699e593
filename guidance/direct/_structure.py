"""The built NLP of one (problem structure, method) and the process-wide cache of them.

The NLP (decision vector z = [X, U, tf] in nondimensional units, all blocks named)::

    min  (phi(tf, x_N) + quadrature of L) / s_J
    s.t. (x_0 - x0) / s_x = 0                       block "initial"
         defects / s_x = 0                          blocks "defects" (and "defects_hermite")
         h(tf, x_N) = 0                             block "terminal"
         g(t_j, x_j, u_j) <= 0                      block "path"
         u_lo / s_u <= U <= u_hi / s_u              bounds "control_bounds"
         tf_lo / s_t <= tf <= tf_hi / s_t           bounds "final_time_bounds" (free tf)

with ``x = s_x * X``, ``u = s_u * U``, ``tf = s_t * tf_var``. The initial state, the problem
parameters, a fixed tf and the scales (s_x, s_u, s_t, s_J) are NLP *parameters*, so one
structure serves every re-solve and every problem of the same structure. Hessians are exact
(CasADi AD of the expanded SX graph; no finite differences).

Built structures are cached by a structural key (the serialized CasADi Functions f, L, phi,
h, g of the problem, whether tf is free, and the method), so building the same structure
twice -- even from two separately constructed but identical problem objects -- costs a hash.
"""

from __future__ import annotations

import ctypes
import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

from guidance.direct.methods import TranscriptionMethod
from guidance.direct.options import IpoptOptions
from ocp.errors import ProblemDefinitionError, SolverError
from ocp.problem import OptimalControlProblem

__all__ = ["clear_cache", "structure"]

# Built structures by structural key, least recently used first: shared by every problem of
# the same structure (the one cache across problems, `DirectTranscription.cached` says when it
# served), bounded so a long sweep over many meshes does not keep every compiled NLP alive.
_CACHE_SIZE = 64
_STRUCTURES: OrderedDict[tuple, _Structure] = OrderedDict()


def clear_cache() -> None:
    """Forget every built structure (the next build is a full one)."""
    _STRUCTURES.clear()


def _structural_key(problem: OptimalControlProblem, method) -> tuple:
    # the digest of a problem's Functions, per method, kept with the problem (a pure function
    # of it: a key whose structure was forgotten just builds it again)
    per_method = problem.derived.setdefault("structure_keys", {})
    if method.key() not in per_method:
        fn = problem.functions
        digest = hashlib.sha256()
        for fun in (fn.f, fn.L, fn.phi, fn.h, fn.g):
            digest.update(fun.serialize().encode())
        per_method[method.key()] = (method.key(), problem.final_time.is_free, digest.hexdigest())
    return per_method[method.key()]


def structure(
    problem: OptimalControlProblem, method: TranscriptionMethod
) -> tuple[_Structure, bool]:
    """The built structure of ``(problem, method)`` and whether it came from the cache."""
    key = _structural_key(problem, method)
    cached = key in _STRUCTURES
    if cached:
        _STRUCTURES.move_to_end(key)
    else:
        _STRUCTURES[key] = _Structure(problem, method)
        while len(_STRUCTURES) > _CACHE_SIZE:
            _STRUCTURES.popitem(last=False)
    return _STRUCTURES[key], cached


@dataclass(frozen=True, eq=False)
class _Block:
    """One named constraint block of g: ``rows x cols`` values (column-major) from ``offset``,
    column j at normalized time ``tau[j]`` (`guidance.direct.MultiplierBlock` of the result)."""

    name: str
    offset: int
    rows: int
    cols: int
    tau: np.ndarray  # normalized times of the columns
    state_scaled: bool  # rows scaled by 1/s_x
    description: str


class _Structure:
    """The expanded NLP of one (problem structure, method) and its IPOPT solvers by options."""

    def __init__(self, problem: OptimalControlProblem, method: TranscriptionMethod) -> None:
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
        n_h = fn.h.size1_out(0)
        if n_h:
            parts.append(("terminal", fn.h(tf, xN, p), np.ones(1), False, "h(tf, x(tf)) = 0"))
        n_g = fn.g.size1_out(0)
        ix, jx = method.path_points
        if n_g:
            Ug = method.path_controls(U)
            gm = fn.g.map(ix.size)(tgrid[:, ix.tolist()], X[:, ix.tolist()], Ug[:, jx.tolist()], p)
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
