"""A pointwise minimiser of H that switches between two laws on the sign of one function.

Control sets that are not boxes (a thrust annulus) take a problem-supplied minimiser
``u*(t, x, lam, params)`` (`PMPSystem`'s ``minimiser=``). When that minimiser is
bang-bang on a single switching function, stating it as a `SwitchedMinimiser` (its two laws
and the switching function, rather than one ``if_else`` expression) lets the multi-arc solver
use each law exactly on its arc and place the switch where ``S = 0`` (a junction time as an
unknown), as it does for an affine channel of a box; a plain callable would be integrated
across its discontinuity.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from ocp.errors import ProblemDefinitionError

__all__ = ["SwitchedMinimiser"]


@dataclass(frozen=True)
class SwitchedMinimiser:
    """``u* = upper(t, x, lam, params)`` where ``S(t, x, lam, params) < 0``, else ``lower``.

    Parameters
    ----------
    switching : callable
        ``S(t, x, lam, params)``, a CasADi scalar; its sign selects the law (the library's costate
        convention, ``H = L + lam^T f``).
    upper, lower : callable
        ``(t, x, lam, params) -> u``, CasADi (n_u, 1): the minimiser of H where S < 0 (upper) and
        where S > 0 (lower). The names follow the affine channels of a box (``upper`` for
        ``S < 0``), which the arc structure's labels share.

    Notes
    -----
    Calling it gives the combined law ``if_else(S < 0, upper, lower)``, so it is accepted
    wherever a plain minimiser is.
    """

    switching: Callable
    upper: Callable
    lower: Callable

    def __post_init__(self) -> None:
        for name in ("switching", "upper", "lower"):
            if not callable(getattr(self, name)):
                raise ProblemDefinitionError(name, "a callable (t, x, lam, params) -> CasADi",
                                             type(getattr(self, name)).__name__)  # fmt: skip

    def law(self, branch: str, t, x, lam, params):
        """The law of one branch, ``"upper"`` or ``"lower"``.

        Parameters
        ----------
        branch : {"upper", "lower"}
            ``"upper"``: the law where S < 0; ``"lower"``: where S > 0.
        t, x, lam, params : casadi.SX or casadi.MX
            Time, state, costate (``H = L + lam^T f``) and parameters.

        Returns
        -------
        casadi.SX or casadi.MX
            The control, shape (n_u, 1).

        Raises
        ------
        ProblemDefinitionError
            Another branch name.
        """
        if branch not in ("upper", "lower"):
            raise ProblemDefinitionError("branch", "'upper' or 'lower'", branch)
        return getattr(self, branch)(t, x, lam, params)

    def __call__(self, t, x, lam, params):
        S = self.switching(t, x, lam, params)
        return ca.if_else(S < 0, self.upper(t, x, lam, params), self.lower(t, x, lam, params))
