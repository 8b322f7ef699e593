"""The CasADi Functions of indirect collocation and solve_bvp's callbacks built on them (private).

Used by `indirect.collocation`; see there for the boundary-value problem. For one `PMPSystem`
(one smoothing eps of the continuation) `build_bvp_functions` derives by AD the right-hand
side ``tf F(s tf, z)`` (free final time, on ``s in [0, 1]``) or ``F(t, z)``, its Jacobians with
respect to ``z`` and ``p = [nu; tf]`` (as their structural nonzeros), the boundary residual and
its Jacobians, and ``(u*, H, L)`` along a solution. `bvp_callbacks` wraps them as solve_bvp's
``fun, fun_jac, bc, bc_jac``, each one vectorised call over the whole mesh.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from indirect._compiled import CompiledMap, compile_mapped
from indirect.pmp import PMPSystem
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import GridFunction
from ocp.limits import Deadline
from ocp.problem import FixedTime, OptimalControlProblem


@dataclass(frozen=True, kw_only=True, eq=False)
class BVPFunctions:
    """The AD-derived Functions of one canonical system, ready for solve_bvp.

    Attributes
    ----------
    pmp : PMPSystem
        The PMP system (one smoothing eps) they are derived from.
    k : int
        Number of unknown parameters ``p = [nu; tf]`` (``n_nu``, plus one for a free tf).
    rhs, rhs_jac, post : GridFunction
        ``(s, z, P) -> F``; ``(s, z, P) -> (nonzeros of dF/dz, nonzeros of dF/dP)``;
        ``(t, z) -> (u*, H, L)``: mapped over a mesh, the maps kept per mesh size.
    jac_triplets : tuple of ((rows, cols), (rows, cols))
        Where the nonzeros of dF/dz and dF/dP go in the dense Jacobians.
    bc, bc_jac : casadi.Function
        ``(ya, yb, P) -> residual`` and its three Jacobians.
    compiled : dict of str to CompiledMap, or None
        The same rhs, rhs_jac and post compiled to C (None: the map evaluator).
    """

    pmp: PMPSystem
    k: int
    rhs: GridFunction
    rhs_jac: GridFunction
    post: GridFunction
    jac_triplets: tuple[tuple[Any, Any], tuple[Any, Any]]
    bc: ca.Function
    bc_jac: ca.Function
    compiled: dict[str, CompiledMap] | None

    def along(self, t: np.ndarray, z: np.ndarray) -> list[np.ndarray]:
        """(u*, H, L) on the columns of z (2 n_x, N) at times t (N,), with the evaluator."""
        if self.compiled is not None:
            return self.compiled["bvp_post"](t[None, :], z)
        return self.post(t, z)


def build_bvp_functions(
    problem: OptimalControlProblem, pmp: PMPSystem, *, free_time: bool, evaluator: str
) -> BVPFunctions:
    """Derive the collocation Functions of ``pmp`` (see the module docstring)."""
    sym = type(problem.state)
    n_x, n_nu = problem.n_x, pmp.n_nu
    k = n_nu + (1 if free_time else 0)
    pv = ca.DM(problem.parameter_values)
    s, z, P = sym.sym("s"), sym.sym("z", 2 * n_x), sym.sym("P", k)
    nu = P[:n_nu]
    if free_time:
        T = P[n_nu]
        t, scale = s * T, T
    else:
        assert isinstance(problem.final_time, FixedTime)  # not free_time
        T = ca.DM(problem.final_time.tf)
        t, scale = s, 1.0
    F = scale * pmp.canonical(t, z, pv)
    rhs = ca.Function("bvp_rhs", [s, z, P], [ca.densify(F)])
    # The Jacobians are returned as their structural nonzeros only (a dense column), and
    # scattered into solve_bvp's (n, n, m) array with the triplets kept here: converting
    # CasADi matrices to numpy costs per entry, and most entries are structural zeros.
    jac_z, jac_p = ca.jacobian(F, z), ca.jacobian(F, P)
    tz, tp = (jac.sparsity().get_triplet() for jac in (jac_z, jac_p))
    nonzeros = [ca.vertcat(sym(0, 1), *jac.nonzeros()) for jac in (jac_z, jac_p)]
    rhs_jac = ca.Function("bvp_rhs_jac", [s, z, P], nonzeros)
    ya, yb = sym.sym("ya", 2 * n_x), sym.sym("yb", 2 * n_x)
    res = ca.vertcat(
        ya[:n_x] - ca.DM(problem.initial_state), pmp.terminal(T, yb[:n_x], yb[n_x:], nu, pv)
    )
    bc = ca.Function("bvp_bc", [ya, yb, P], [res])
    bc_jac = ca.Function(
        "bvp_bc_jac", [ya, yb, P], [ca.jacobian(res, ya), ca.jacobian(res, yb), ca.jacobian(res, P)]
    )
    # Along the solution: u*, H and L at physical time tt (one evaluation for all three).
    tt = sym.sym("tt")
    x_, lam_ = z[:n_x], z[n_x:]
    u_star = pmp.control(tt, x_, lam_, pv)
    post = ca.Function(
        "bvp_post",
        [tt, z],
        [
            ca.densify(u_star),
            ca.densify(pmp.H(tt, x_, u_star, lam_, pv)),
            ca.densify(problem.functions.L(tt, x_, u_star, pv)),
        ],
    )
    compiled = None
    if evaluator != "map":
        compiled = compile_mapped([rhs, rhs_jac, post])
        if compiled is None and evaluator == "compiled":
            raise ProblemDefinitionError(
                "options.evaluator",
                "'compiled' only with a working C compiler (set CC), else 'auto' or 'map'",
                evaluator,
            )
    return BVPFunctions(
        pmp=pmp,
        k=k,
        rhs=GridFunction(rhs),
        rhs_jac=GridFunction(rhs_jac),
        post=GridFunction(post),
        jac_triplets=(tz, tp),
        bc=bc,
        bc_jac=bc_jac,
        compiled=compiled,
    )


#: solve_bvp's ``fun, fun_jac, bc, bc_jac``.
Callbacks = tuple[Callable[..., Any], Callable[..., Any], Callable[..., Any], Callable[..., Any]]


def bvp_callbacks(system: BVPFunctions, n: int, deadline: Deadline, last: dict) -> Callbacks:
    """solve_bvp's fun, fun_jac, bc, bc_jac, all vectorised CasADi evaluations.

    ``n`` is the size of ``z`` (2 n_x). Each callback checks ``deadline``; ``fun_jac`` records
    solve_bvp's current iterate in ``last`` (it is evaluated at the mesh and solution of
    every Newton step).
    """
    check = deadline.check
    k = system.k
    (rz, cz), (rp, cp) = system.jac_triplets

    def params(p):
        return np.zeros((0, 1)) if p is None else np.asarray(p, float).reshape(k, 1)

    if system.compiled is not None:
        c_rhs, c_jac = system.compiled["bvp_rhs"], system.compiled["bvp_rhs_jac"]

        def rhs_eval(s, y, p):
            return c_rhs(s[None, :], y, params(p))[0]

        def jac_eval(s, y, p):
            return c_jac(s[None, :], y, params(p))
    else:

        def rhs_eval(s, y, p):
            return system.rhs(s[None, :], y, params(p))[0]

        def jac_eval(s, y, p):
            return system.rhs_jac(s[None, :], y, params(p))

    def fun(s, y, p=None):
        check()
        return rhs_eval(s, y, p)

    def fun_jac(s, y, p=None):
        check()
        last.update(x=s.copy(), y=y.copy(), p=None if p is None else np.array(p, float))
        m = y.shape[1]
        nz_z, nz_p = jac_eval(s, y, p)
        dy = np.zeros((n, n, m))
        dy[rz, cz, :] = nz_z
        if p is None:
            return dy
        dp = np.zeros((n, k, m))
        dp[rp, cp, :] = nz_p
        return dy, dp

    def bc(ya, yb, p=None):
        check()
        return np.array(system.bc(ya, yb, params(p))).ravel()

    def bc_jac(ya, yb, p=None):
        da, db, dp = (np.array(v) for v in system.bc_jac(ya, yb, params(p)))
        return (da, db) if p is None else (da, db, dp)

    return fun, fun_jac, bc, bc_jac
