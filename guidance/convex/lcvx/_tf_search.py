"""The final-time searches of the lossless convexification (`ConvexLandingGuidance.search_tf`).

Both are one-dimensional root searches on an envelope derivative ``dJ~/dtf`` that every SOCP
returns from its duals (`ConvexLandingGuidance._lagrangian_derivative`):

- `search_tf`: the elastic objective ``J~ = -z~_N + w (||r_N - q|| + ||v_N||)`` over the
  problem's bracket (A&P 2007, Sec. IV), a safeguarded secant (Illinois) iteration;
- `refine_p3`: the P3 landing error, when the target is out of reach (Blackmore 2010).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from guidance.convex.lcvx._discretize import Scaling
from guidance.convex.lcvx._socp import _Outcome
from guidance.convex.lcvx.result import TfEvaluation, TfSearch
from ocp.models.point_mass import IZ3

__all__: list[str] = []

#: Factor on the tf search's Newton step from outside the landing window to its edge (the
#: penalty is convex in tf there, so the plain step stops short of the edge; on mars-min-fuel
#: it lands 0.5-0.8 s outside from either side, and 1.5 puts the next solve inside).
_EDGE_OVERSHOOT = 1.5

#: ``solve(mode, tf, x0, q)``: one SOCP of the family (`ConvexLandingGuidance._solve_socp`).
SocpSolver = Callable[[str, float, np.ndarray, np.ndarray], _Outcome]


@dataclass
class _Search:
    """The state of one elastic tf search (mutable: every solve updates it).

    ``a < b`` is the bracket with ``J'(a) < 0 < J'(b)`` once both sides are seen (``da``,
    ``db`` their derivatives, Illinois-halved when one end is retained twice); ``pts`` the
    feasible solves ``(tf, J')``; ``inside`` those inside the landing window (no terminal
    miss), whose derivative is smooth; ``penalty`` the penalty part of each solve's objective.
    """

    lo: float
    hi: float
    tol: float
    window: float  # largest terminal miss [m] of a solve inside the landing window
    a: float = 0.0
    b: float = 0.0
    da: float | None = None
    db: float | None = None
    last_side: str | None = None
    evals: list[TfEvaluation] = field(default_factory=list)
    penalty: list[float | None] = field(default_factory=list)
    pts: list[tuple[float, float]] = field(default_factory=list)
    inside: list[tuple[float, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.a, self.b = self.lo, self.hi

    def observe(self, t: float, o: _Outcome, miss: float | None) -> None:
        """Record the solve at ``t`` and move the bracket end on its derivative's side."""
        self.evals.append(TfEvaluation(t, o.value, o.derivative, miss, o.status, o.solver_time))
        # the penalty part of the elastic objective J~ = -z~_N + penalty
        self.penalty.append(
            None if o.X is None or o.value is None else float(o.value + o.X[IZ3.z, -1])
        )
        if o.derivative is None:
            self.b, self.db = t, None
            return
        self.pts.append((t, o.derivative))
        if miss is not None and miss <= self.window:
            self.inside.append((t, o.derivative))
        side = "a" if o.derivative < 0 else "b"
        if side == "a":
            self.a, self.da = t, o.derivative
            if self.last_side == "a" and self.db is not None:
                self.db *= 0.5  # Illinois: the retained end's weight halves
        else:
            self.b, self.db = t, o.derivative
            if self.last_side == "b" and self.da is not None:
                self.da *= 0.5
        self.last_side = side

    def candidate(self) -> float | None:
        """The next tf the derivatives suggest (None: no information yet)."""
        span = self.hi - self.lo
        if len(self.inside) >= 2:
            (t1, d1), (t2, d2) = self.inside[-2], self.inside[-1]
            return t2 - d2 * (t2 - t1) / (d2 - d1) if d2 != d1 else None
        if len(self.inside) == 1:
            t1, d1 = self.inside[0]
            return t1 - np.sign(d1) * min(1.0, 0.05 * span)
        if self.da is not None and self.db is not None:
            return self.a - self.da * (self.b - self.a) / (self.db - self.da)
        if not self.pts:
            return None
        t1, d1 = self.pts[-1]
        last = self.penalty[-1]
        if last is not None and last > 0 and d1 != 0:
            # Outside the window the propellant is spent (-z~_N at its bound), so the
            # derivative is the penalty's: a Newton step towards penalty = 0, pushed past it
            # because the penalty is convex there and Newton falls short.
            return t1 - _EDGE_OVERSHOOT * last / d1
        return t1 - np.sign(d1) * 0.1 * span

    def step_from(self, t_now: float) -> tuple[float, float, bool]:
        """``(next tf, step, done)`` after the solve at ``t_now``."""
        a, b, tol = self.a, self.b, self.tol
        # Keeps a step off a bracket end; bounded by tol so a wide, one-sided bracket does
        # not turn a good secant step next to its known end into a bisection.
        margin = min(1e-3 * (b - a), 0.25 * tol)
        cand = self.candidate()
        inside_ab = cand is not None and a <= cand <= b
        if self.da is not None and self.db is not None and b - a <= tol:
            # Solves on both sides of the root within tol: any point between is within tol.
            return (float(cand) if inside_ab and cand is not None else 0.5 * (a + b)), b - a, True
        if b - a <= tol:  # the root sits against an infeasible end of the bracket
            return a, b - a, True
        if inside_ab and cand is not None and abs(cand - t_now) < 0.5 * tol:
            # Converging: close the bracket with a solve just beyond the estimate.
            d_last = self.pts[-1][1] if self.pts else -1.0
            sgn = np.sign(cand - t_now) or -np.sign(d_last) or 1.0
            cand = float(np.clip(cand + sgn * 0.5 * tol, a, b))
        elif cand is None or not (a + margin < cand < b - margin):
            cand = 0.5 * (a + b)
        return float(cand), abs(cand - t_now), False


def search_tf(
    solve: SocpSolver,
    x0: np.ndarray,
    q: np.ndarray,
    bracket: tuple[float, float],
    scaling: Scaling,
    *,
    tol: float,
    max_solves: int,
    guess: float | None,
) -> TfSearch:
    """The elastic tf search (`ConvexLandingGuidance.search_tf` documents it).

    ``bracket`` [s] is the problem's tf bracket, ``scaling`` the SOCPs' units and ``solve``
    solves one SOCP.
    """
    lo, hi = bracket
    search = _Search(lo=lo, hi=hi, tol=tol, window=1e-6 * scaling.L)
    t_next = lo + 0.4 * (hi - lo) if guess is None else float(np.clip(guess, lo, hi))
    step = None
    while len(search.evals) < max_solves:
        o = solve("elastic", t_next, x0, q)
        miss = None
        if o.X is not None:  # the terminal miss in m plus m/s, as the elastic penalty adds them
            rN, vN = o.X[0:3, -1] * scaling.L, o.X[3:6, -1] * scaling.V
            miss = float(np.linalg.norm(rN - q) + np.linalg.norm(vN))
        search.observe(t_next, o, miss)
        t_next, step, done = search.step_from(t_next)
        if done:
            break
    tf = t_next if search.pts else None
    return TfSearch((lo, hi), tuple(search.evals), tf, step)


def refine_p3(
    solve: SocpSolver,
    o3: _Outcome,
    x0: np.ndarray,
    q: np.ndarray,
    bracket: tuple[float, float],
    length: float,
    tol: float = 0.01,
    max_solves: int = 20,
) -> tuple[_Outcome, tuple[TfEvaluation, ...]]:
    """Secant iteration on d(error)/dtf = 0 from a feasible P3 solve ``o3``.

    Infeasible P3 solves (no stop possible, or too long a burn) shrink the bracket on their
    side of the best point. Returns the best P3 outcome and the extra evaluations.
    """
    lo, hi = bracket
    a, b = lo, hi
    best = o3
    pts: list[tuple[float, float | None]] = [(o3.tf, o3.derivative)]
    evals: list[TfEvaluation] = []
    t_next = None
    for _ in range(max_solves):
        (t1, d1) = pts[-1]
        if d1 is None:
            break
        if d1 < 0:
            a = max(a, t1)
        else:
            b = min(b, t1)
        d0 = pts[-2][1] if len(pts) >= 2 else None
        if d0 is not None and d0 != d1:
            cand = t1 - d1 * (t1 - pts[-2][0]) / (d1 - d0)
        else:
            cand = t1 - np.sign(d1) * min(1.0, 0.05 * (hi - lo))
        if a <= cand <= b and abs(cand - t1) < tol:
            break
        margin = 1e-3 * (b - a)
        if not (a + margin < cand < b - margin):
            cand = 0.5 * (a + b) if t_next is None else 0.5 * (best.tf + (a if d1 < 0 else b))
        if abs(cand - best.tf) < tol or b - a < tol:
            break
        t_next = float(cand)
        o = solve("error", t_next, x0, q)
        miss = None if o.value is None else o.value * length
        evals.append(
            TfEvaluation(t_next, o.value, o.derivative, miss, o.status, o.solver_time, "P3")
        )
        if not o.status.success or o.derivative is None or o.value is None:
            if t_next > best.tf:
                b = t_next
            else:
                a = t_next
            pts.append((best.tf, best.derivative))
            continue
        if best.value is None or o.value < best.value:
            best = o
        pts.append((t_next, o.derivative))
    return best, tuple(evals)
