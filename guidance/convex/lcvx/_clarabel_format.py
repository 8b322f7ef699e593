"""Clarabel through CVXPY with a constraint formatting step linear in the DPP tensor's size.

CVXPY's ``ConicSolver.format_constraints`` reorders the rows of each second-order cone
(CVXPY stores ``t`` then ``X``; the solver wants ``(t_k, X[:, k])`` interleaved) and negates
the rows of the equalities. It does so by multiplying the *parametrised* problem tensor,
reshaped to ``(rows, (n_x + 1) (n_p + 1))``, by a sparse permutation per cone. SciPy's sparse
product and ``tocsc`` allocate work arrays as long as that column count, so each cone costs
``O(n_x n_p)``: for the landing SOCPs, whose thrust and mass bounds carry one Parameter entry
per node, ``n_x`` and ``n_p`` both grow with N and the build grew as N^1.9 (N = 800: 7.7 s
of an 8 s build; issue 12).

The restructuring is a signed row permutation, so it is applied here directly to the
tensor's COO row indices: ``O(nnz)``. `LinearFormatClarabel` is CVXPY's own ``CLARABEL``
interface (same data, same solve, same duals) with only that step replaced; any cone other
than zero, nonnegative and second-order falls back to CVXPY's implementation. The
replacement is checked against CVXPY's own formatting in the tests
(``tests/guidance/convex/lcvx/test_clarabel_format.py``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from cvxpy.constraints import SOC, NonNeg, Zero
from cvxpy.reductions.dcp2cone.cone_matrix_stuffing import ParamConeProg
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL

__all__ = ["LinearFormatClarabel", "SOLVER", "signed_row_permutation"]


def signed_row_permutation(constraints) -> tuple[np.ndarray, np.ndarray] | None:
    """The row map of CVXPY's constraint formatting, or None for unsupported cones.

    Returns ``(perm, sign)``, each of length ``sum(constraint heights)``: input row ``i`` of
    the stacked constraints goes to output row ``perm[i]`` with factor ``sign[i]``. Zero
    cones are negated in place (CVXPY writes ``A x + b == 0`` from ``expr == 0`` as ``-expr``);
    nonnegative cones are kept; an axis-0 SOC with ``t`` of size n and ``X`` of shape (d, n)
    sends ``t_k`` to row ``k (d + 1)`` and ``X[w, k]`` (column-major input index ``k d + w``)
    to row ``k (d + 1) + 1 + w`` (``ConicSolver.get_spacing_matrix``'s spacing).
    """
    perms, signs = [], []
    offset = 0
    for c in constraints:
        kind = type(c)
        if kind is Zero or kind is NonNeg:
            n = c.size
            perms.append(offset + np.arange(n))
            signs.append(np.full(n, -1.0 if kind is Zero else 1.0))
        elif kind is SOC:
            if c.axis != 0:  # pragma: no cover - CVXPY lowers SOCs to axis 0 before this
                return None
            n = c.args[0].size
            d = c.args[1].shape[0] if c.args[1].shape else 1
            t_rows = np.arange(n) * (d + 1)
            i = np.arange(n * d)
            x_rows = (i // d) * (d + 1) + 1 + i % d
            perms.append(offset + np.concatenate([t_rows, x_rows]))
            signs.append(np.ones(n + n * d))
            n = n + n * d
        else:
            return None
        offset += n
    if not perms:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    return np.concatenate(perms).astype(np.int64), np.concatenate(signs)


class LinearFormatClarabel(CLARABEL):
    """CVXPY's Clarabel interface with an ``O(nnz)`` ``format_constraints`` (see module)."""

    def name(self) -> str:
        # CVXPY refuses a custom solver named like a built-in one; the solver cache of a
        # warm-started re-solve is keyed by this name.
        return "CLARABEL_LINEAR_FORMAT"

    @classmethod
    def format_constraints(cls, problem, exp_cone_order):
        rows = signed_row_permutation(problem.constraints)
        if rows is None:
            return super().format_constraints(problem, exp_cone_order)
        perm, sign = rows
        R = perm.size
        A = problem.A.tocoo()
        r = A.row.astype(np.int64)
        # The tensor has R (n_x + 1) rows: constraint row r % R of the (r // R)-th variable
        # column (the last one the constant); only the constraint row moves.
        local = r % R
        new_row = perm[local] + R * (r // R)
        data = A.data * sign[local]
        # a COO array, as CVXPY's own formatting returns
        restructured = sp.coo_array((data, (new_row, A.col.astype(np.int64))), shape=A.shape)
        return ParamConeProg(
            problem.q,
            problem.x,
            restructured,
            problem.variables,
            problem.var_id_to_col,
            problem.constraints,
            problem.parameters,
            problem.param_id_to_col,
            P=problem.P,
            formatted=True,
            lower_bounds=problem.lower_bounds,
            upper_bounds=problem.upper_bounds,
            lb_tensor=problem.lb_tensor,
            ub_tensor=problem.ub_tensor,
            dir_cones=problem.dir_cones,
        )


#: The one instance every landing SOCP is solved with (CVXPY keys its compiled-problem cache
#: on the solver object, so a re-solve must pass the same one).
SOLVER = LinearFormatClarabel()
