"""Options and results of successive convexification (`solve_scvx`, `solve_ptr`)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from guidance.convex._clarabel import ClarabelOptions
from guidance.convex.scp._discretize import HOLDS
from guidance.direct._mesh import mesh_nodes
from ocp.errors import ProblemDefinitionError
from ocp.result import SolveResult

__all__ = [
    "SCvxOptions",
    "PTROptions",
    "ScpIteration",
    "ScpResult",
    "FixedTfSolve",
    "CURVATURES",
    "FREE_TIMES",
]

#: Curvature of the subproblem's cost model (`SCvxOptions.curvature`).
CURVATURES = ("lagrangian", "cost")
#: How a free final time is found (`SCvxOptions.free_time`).
FREE_TIMES = ("auto", "search", "dilation")


def _positive(name: str, value, *, integer: bool = False, allow_zero: bool = False) -> None:
    ok_type = isinstance(value, (int, np.integer)) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type or not np.isfinite(value):
        kind = "an integer" if integer else "a finite number"
        raise ProblemDefinitionError(f"options.{name}", kind, value)
    if value < 0 or (value == 0 and not allow_zero):
        raise ProblemDefinitionError(f"options.{name}", ">= 0" if allow_zero else "> 0", value)


@dataclass(frozen=True, kw_only=True)
class _ScpOptions:
    """Settings common to both algorithms (see `SCvxOptions`)."""

    intervals: int = 50
    breakpoints: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    control_jumps: bool = False
    hold: str = "foh"
    rk4_steps: int = 4
    max_iterations: int = 100
    penalty: float = 10.0
    tol: float = 1e-8
    tol_step: float = 1e-6
    feasibility_tol: float = 1e-7
    curvature: str = "lagrangian"
    tf_scan: int = 0
    free_time: str = "auto"
    clarabel: ClarabelOptions = field(default_factory=ClarabelOptions)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("breakpoints", "density", "control_jumps"):
                continue  # the mesh, checked below by `mesh_nodes` once intervals is
            if f.name == "hold":
                if v not in HOLDS:
                    raise ProblemDefinitionError("options.hold", f"one of {HOLDS}", v)
            elif f.name == "free_time":
                if v not in FREE_TIMES:
                    raise ProblemDefinitionError("options.free_time", f"one of {FREE_TIMES}", v)
            elif f.name == "curvature":
                if v not in CURVATURES:
                    raise ProblemDefinitionError("options.curvature", f"one of {CURVATURES}", v)
            elif f.name == "clarabel":
                if not isinstance(v, ClarabelOptions):
                    raise ProblemDefinitionError("options.clarabel", "ClarabelOptions", v)
            elif f.name in ("intervals", "rk4_steps", "max_iterations"):
                _positive(f.name, v, integer=True)
            elif f.name == "tf_scan":
                _positive(f.name, v, integer=True, allow_zero=True)
            else:
                _positive(f.name, v, allow_zero=f.name.startswith("rho"))
        if self.intervals < 2:
            raise ProblemDefinitionError("options.intervals", "an integer >= 2", self.intervals)
        self._check_mesh()

    def _check_mesh(self) -> None:
        """Breakpoints and densities as float tuples, validated by `mesh_nodes` (the direct
        methods' node function); ``control_jumps`` a bool, with a breakpoint and FOH."""
        for name in ("breakpoints", "density"):
            try:
                value = tuple(float(b) for b in np.ravel(getattr(self, name)))
            except (TypeError, ValueError):
                raise ProblemDefinitionError(
                    f"options.{name}", "a sequence of numbers", getattr(self, name)
                ) from None
            object.__setattr__(self, name, value)
        try:
            mesh_nodes(self.intervals, self.breakpoints, self.density)
        except ProblemDefinitionError as err:
            raise ProblemDefinitionError(
                f"options.{err.field}", err.expected, err.received
            ) from None
        if not isinstance(self.control_jumps, (bool, np.bool_)):
            raise ProblemDefinitionError("options.control_jumps", "a bool", self.control_jumps)
        if self.control_jumps and (self.hold != "foh" or not self.breakpoints):
            raise ProblemDefinitionError(
                "options.control_jumps",
                "False unless hold='foh' and breakpoints are given (a ZOH control jumps at "
                "every node already)",
                (self.control_jumps, self.hold, self.breakpoints),
            )

    @property
    def mesh(self) -> np.ndarray:
        """The normalized nodes s_k (N + 1 + K with ``control_jumps``, else N + 1).

        `guidance.direct.mesh_nodes` of ``(intervals, breakpoints, density)``; with
        ``control_jumps`` each breakpoint appears twice, the ends of a zero-length interval
        whose two FOH node controls are the left and right limits ``u(s_j-)``, ``u(s_j+)``.
        """
        s = mesh_nodes(self.intervals, self.breakpoints, self.density)
        if self.control_jumps:
            idx = np.searchsorted(s, np.asarray(self.breakpoints))
            s = np.insert(s, idx, s[idx])
        return s


@dataclass(frozen=True, kw_only=True)
class SCvxOptions(_ScpOptions):
    """SCvx (Mao, Szmuk & Acikmese 2016): l1 virtual control and a hard trust region.

    Parameters
    ----------
    intervals : int
        Mesh intervals N (N + 1 nodes in s = t / tf, uniform without breakpoints).
    breakpoints : sequence of float, shape (K,)
        Normalized times in (0, 1) that must be nodes, uniform in between: the direct
        methods' mesh (`guidance.direct.mesh_nodes`), e.g. the switch times of a first solve
        (`solve_scp_on_arcs`). Default none.
    density : sequence of float, shape (K + 1,)
        Relative node density of each piece between breakpoints (`mesh_nodes`).
    control_jumps : bool
        FOH only, with breakpoints: the control may jump at each breakpoint. The node is
        doubled (a zero-length interval, its flow the identity), so the intervals on either
        side have their own node controls u(s_j-) and u(s_j+); a bang-bang switch on the
        node then has no FOH ramp (the mesh has N + K intervals, the trajectory's time the
        breakpoint twice, value after the jump second).
    hold : {"foh", "zoh"}
        Control parametrisation between nodes (first- or zero-order hold).
    rk4_steps : int
        RK4 steps per interval of the discrete map (its local error is O((h / M)^5)).
    max_iterations : int
        Subproblems solved at most (status MAX_ITERATIONS beyond).
    penalty : float
        Weight lam of the l1 virtual-control / constraint-buffer penalty, in the scaled
        cost's units (an exact penalty once lam exceeds the scaled multipliers: measured up
        to ~3 on the seed's landing). 1e3 made the first Mars subproblem (an LP) fail in
        Clarabel (NumericalError) and the hover's feasibility phase crawl.
    tol : float
        Converged when the predicted decrease is <= ``tol * max(1, |merit|)`` ...
    tol_step : float
        ... or the scaled step's inf-norm is <= tol_step, and the iterate is feasible.
    feasibility_tol : float
        Largest scaled defect / path / terminal violation of a feasible iterate.
    curvature : {"lagrangian", "cost"}
        The quadratic term of the model: the PSD part of the Hessian of the Hamiltonian
        ``L + lam^T f`` and of ``yg^T g``, ``phi + yh^T h`` with the previous subproblem's
        multipliers (an SQP-like model: near-quadratic convergence where the PSD part is the
        Hessian), or of the cost alone (Mao et al.'s convex model of a convex cost). Measured
        on `PoweredDescentProblem.to_ocp` (mars-min-fuel, N = 20): 10 iterations with
        ``"lagrangian"``, 56 with ``"cost"``.
    tf_scan : int
        Free final time only: before the local tf search, solve the fixed-tf problem from
        the initial guess (time-scaled) at the guess's tf and at ``tf_scan`` log-spaced final
        times across the bounds, and start the search from the cheapest converged one (0:
        search from the guess's tf alone). J*(tf) need not be unimodal: on the seed's platform
        landing (M2) dJ*/dtf < 0 at the guess's 6 s, the secant descends towards 9.6 s and
        beyond, while the optimum is at 1.81 s (J = 1558 against 2172). The iterations of
        the scan count towards ``max_iterations``.
    free_time : {"auto", "search", "dilation"}
        Free final time only. ``"search"``: sigma = tf is held in every subproblem and found
        by the outer secant search on dJ*/dtf = 0 over fixed-tf solves (module docstring).
        ``"dilation"``: sigma is a variable of every subproblem (time dilation, Malyuta et
        al. 2022), linearised with the dynamics through the FOH sensitivity S_k = dF/dsigma,
        inside the trust region (``|zeta| <= r`` in its scaled units) and the tf bounds, so
        that J = tf is a linear objective. ``"auto"``: the search, and dilation from its best
        iterate when the search does not end with a converged feasible solve -- the
        minimum-time problems, whose fixed-tf problems are infeasible below the optimal tf
        and have dJ*/dtf = 1 above it, so that no fixed-tf solve is stationary in tf.
    clarabel : ClarabelOptions
        Tolerances of each subproblem solve.
    trust_radius, radius_min, radius_max : float
        Initial, smallest and largest inf-norm trust radius r on the scaled deviations; the
        solve stops with NOT_CONVERGED ("trust region collapsed") when r < radius_min.
    rho0, rho1, rho2, alpha, beta : float
        Ratio test of Mao et al. 2016, Algorithm 1: with rho = actual / predicted decrease of
        the penalised cost, reject the step if rho < rho0; shrink r by alpha if rho < rho1;
        grow it by beta if rho >= rho2 (paper values 0, 0.25, 0.7, 2, 3.2).
    """

    trust_radius: float = 1.0
    radius_min: float = 1e-9
    radius_max: float = 10.0
    rho0: float = 0.0
    rho1: float = 0.25
    rho2: float = 0.7
    alpha: float = 2.0
    beta: float = 3.2

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.rho0 < self.rho1 < self.rho2 < 1:
            raise ProblemDefinitionError(
                "options.rho0", "rho0 < rho1 < rho2 < 1", (self.rho0, self.rho1, self.rho2)
            )
        if self.alpha <= 1 or self.beta <= 1:
            raise ProblemDefinitionError(
                "options.alpha", "alpha > 1 and beta > 1", (self.alpha, self.beta)
            )


@dataclass(frozen=True, kw_only=True)
class PTROptions(_ScpOptions):
    """PTR (Reynolds; Malyuta et al. 2022): the trust region as a quadratic penalty.

    Every step is accepted; the subproblem adds ``w_tr sum_k w_k ||(xi_k, mu_k)||_2^2``
    (scaled deviations, trapezoidal weights w_k in s summing to 1) to the objective instead of
    bounding them. ``trust_weight`` w_tr is in units of the scaled cost (``J / |J(guess)|``): it
    trades step length against the linear rate of convergence. Other fields as `SCvxOptions`.

    Parameters
    ----------
    trust_weight : float
        w_tr (default 0.1). Every other field is `SCvxOptions`'s, with the same meaning
        (intervals, hold, tolerances, penalty, free-time settings, time limit, ...).
    """

    trust_weight: float = 0.1


@dataclass(frozen=True)
class ScpIteration:
    """One subproblem of an SCP solve.

    ``final_time``: the candidate's tf [s]; ``cost``: its discrete cost (problem units);
    ``defect``: its largest scaled violation (dynamics, path, terminal);
    ``virtual_control``: the sum of the
    subproblem's ``|nu|`` (scaled); ``trust``: the trust radius (SCvx) or weight (PTR) used;
    ``ratio``: actual / predicted decrease of the penalised cost (NaN for PTR);
    ``accepted``: whether the candidate became the reference; ``solver_time``: Clarabel's
    own solve time [s]; ``wall_time``: the whole iteration (linearise, parametrise, solve,
    evaluate) [s].

    Parameters
    ----------
    iteration : int
        Its index (0 first).
    final_time, cost, defect, virtual_control, trust, ratio : float
        As above.
    predicted : float
        The predicted decrease of the penalised (scaled) cost.
    step : float
        The largest scaled change of a state or control (or of tf) in the step.
    accepted : bool
        As above.
    solver_time, wall_time : float
        As above [s].
    """

    iteration: int
    final_time: float
    cost: float
    defect: float
    virtual_control: float
    trust: float
    ratio: float
    predicted: float
    step: float
    accepted: bool
    solver_time: float
    wall_time: float


@dataclass(frozen=True)
class FixedTfSolve:
    """One fixed-tf SCP solve of a free-final-time search (`SCvxOptions.free_time`).

    Attributes
    ----------
    final_time : float
        The held tf [s].
    dcost_dtf : float or None
        dJ*/dtf there (envelope theorem), when the solve converged.
    cost : float or None
        The discrete cost of the solve's last iterate.
    outcome : str
        The solve's status name; ``"<STATUS>: released"`` for the iterate from which a
        minimum-time search released tf (time dilation).
    """

    final_time: float
    dcost_dtf: float | None
    cost: float | None
    outcome: str


@dataclass(frozen=True, kw_only=True, eq=False)
class ScpResult(SolveResult):
    """Outcome of a successive-convexification solve (the fields of `SolveResult`, and more).

    Attributes
    ----------
    trajectory : Trajectory
        The last accepted iterate at the N + 1 nodes (t = sigma s_k [s], x (n_x, N+1),
        u (n_u, N+1)); the last iterate also when the solve failed. ``costate`` (n_x, N+1):
        the library's convention (minimisation, ``H = L + p^T f``, ``p = dV/dx``) from the
        duals of the last accepted subproblem. Derivation: the discrete Lagrangian is
        ``J + sum_k y_k^T (F_k(x_k, u_k, u_{k+1}, sigma) - x_{k+1})``; replacing the k-th
        equation by ``x_{k+1} = F_k + b`` (a state kick b at t_{k+1}) changes the optimum by
        ``dJ*/db = y_k`` (envelope theorem), and a kick of x(t_{k+1}) changes the cost-to-go
        by ``p(t_{k+1})^T b``: ``p(t_{k+1}) = y_k``. Likewise ``p(0) = dJ*/dx0``. Stationarity
        in x_{k+1} gives the discrete adjoint ``y_k = A_{k+1}^T y_{k+1} + dl_{k+1}/dx``, the
        RK4-consistent form of ``dp/dt = -H_x``. In CVXPY's scaled subproblem (Lagrangian
        ``J/s_J + yt_k^T (xi_{k+1} - Dx^-1 F_k - ...) + y0t^T (xi_0 - Dx^-1 (x0 - xb_0))``)
        this is ``p(t_{k+1}) = -s_J yt_k / Dx`` and ``p(0) = -s_J y0t / Dx``; exact for the
        discrete problem once the step and the virtual control vanish (at convergence).
    cost : float
        Its discrete cost ``phi(tf, x_N) + sum_k l_k`` (RK4 quadrature of L along the flow).
    final_time : float
        tf = sigma [s].
    history : tuple of ScpIteration
    defect : float
        Largest scaled violation of the returned iterate (dynamics, path, terminal).
    algorithm : str
        ``"scvx"`` or ``"ptr"``.
    options : SCvxOptions or PTROptions
    duals : dict of str -> ndarray
        Multipliers of the last accepted subproblem (CVXPY convention, scaled problem).
    nu : ndarray, shape (n_h,)
        Terminal-manifold multipliers from the terminal row's dual, in the library's
        ``p(tf) = dphi/dx + (dh/dx)^T nu`` (a `TargetState` is ``h = x_i - value_i``); empty
        without a terminal set. Derivation: `SuccessiveConvexification._nu`.
    path_multipliers : ndarray, shape (n_g, N+1)
        The node multipliers ``yg_k >= 0`` of the path constraints ``g(x_k, u_k) <= 0`` in the
        physical Lagrangian ``J + sum_k y_k^T (F_k - x_{k+1}) + sum_k yg_k^T g_k`` of the last
        accepted subproblem (a discrete measure per node; shape (0, 0) without path
        constraints or an accepted subproblem). Stationarity in x_k makes the dual costate
        jump there, ``p(t_k+) - p(t_k-) = -(dg/dx)_k^T yg_k``: `crosscheck.scp_costate`
        reads these as the solution's path impulses.
    accuracy : ocp.Accuracy
        Orders (FOH 2, ZOH 1), step tf / N, and the solver tolerance (Clarabel's tolerances
        and the iterate's measured violation); read by `crosscheck.certify` and
        `crosscheck.compare`, which measure the error by the same solve on N/2 intervals.
    dcost_dtf : float or None
        Free tf: dJ*/dtf of the discrete problem at the returned tf (envelope theorem; ~0 at
        an interior optimum) [cost units / s].
    tf_search : tuple of FixedTfSolve
        Free tf: every fixed-tf solve of the scan and the search, in order (empty otherwise).
    """

    final_time: float = 0.0
    history: tuple[ScpIteration, ...] = ()
    defect: float = 0.0
    algorithm: str = "scvx"
    options: SCvxOptions | PTROptions | None = None
    duals: dict = field(default_factory=dict)
    dcost_dtf: float | None = None
    tf_search: tuple[FixedTfSolve, ...] = ()
    nu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_multipliers: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def iterations(self) -> int:
        """Subproblems solved."""
        return len(self.history)

    def history_array(self, name: str) -> np.ndarray:
        """One field of `history` as an array over the iterations (for plots).

        Parameters
        ----------
        name : str
            A numeric field of `ScpIteration` (``"cost"``, ``"defect"``, ``"trust"``, ...).

        Returns
        -------
        ndarray, shape (iterations,)
        """
        return np.array([getattr(it, name) for it in self.history], dtype=float)
