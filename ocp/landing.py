"""`PoweredDescentProblem`: the data of a pinpoint powered-descent (landing) problem.

This is *what* the problem is (vehicle, initial state, target, cone constraints, final time,
mesh); the lossless-convexification solver lives in `guidance.convex`. `to_ocp` states the
same physics as a general `OptimalControlProblem` so that direct and indirect methods can solve
it too.

Problem (A&P 2007, problem 1; Blackmore et al. 2010, problems 3 and 4), frame e1 up::

    minimise   -m(tf)                           (min-fuel; min-error: ||E (r(tf) - q)|| first)
    subject to dr/dt = v,  dv/dt = g + T/m - 2 w x v - w x (w x r),  dm/dt = -alpha ||T||
               rho1 <= ||T|| <= rho2,  m(tf) >= m_dry
               ||S (r - r(tf))|| cot(gs) <= e1 . (r - r(tf))      glide slope, apex r(tf)
               e1 . T >= ||T|| cos(theta_p)                           thrust pointing (optional)
               ||v|| <= V_max                                         speed bound (optional)
               r(0) = r0, v(0) = v0, m(0) = m_wet;  r(tf) = q, v(tf) = 0 (min-fuel)

``S`` picks the horizontal components (e2, e3) and ``E`` likewise for the landing error.

References
----------
B. Acikmese, S. R. Ploen, J. Guid. Control Dyn. 30(5), 2007 (problem 1, Eq. 3-9; the tf bracket
of Section IV). L. Blackmore, B. Acikmese, D. P. Scharf, J. Guid. Control Dyn. 33(4), 2010
(problems 3 and 4). Data as used in public re-implementations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ocp._validate import real, real_array, text
from ocp.errors import ProblemDefinitionError
from ocp.models.point_mass import IU3, IX3, PointMassLander, PointMassParameters
from ocp.problem import FixedTime, OptimalControlProblem, TargetState

__all__ = ["PoweredDescentProblem", "OBJECTIVES"]

# [m] Smoothing of the glide-slope norm in `PoweredDescentProblem.to_ocp`: moves the cone by
# at most cot(gs) * 1e-3 m (7e-5 m at 86 deg) and makes its derivative exist at the apex.
GLIDE_SLOPE_SMOOTHING = 1e-3

# Relative smoothing of the thrust norm in `to_ocp`: ||T||_eps = sqrt(||T||^2 + eps^2) with
# eps = THRUST_NORM_SMOOTHING * rho1. The plain norm has no derivative at T = 0, where a
# default NLP guess (u = 0) puts every node (IPOPT: Invalid_Number_Detected); on the feasible
# set ||T|| >= rho1 the change is at most eps^2 / (2 rho1) = 5e-11 rho1 (2.5e-7 N on Mars, below
# the path tolerance 1e-6 that the indirect methods apply to thrust_max at ||T|| = rho2).
THRUST_NORM_SMOOTHING = 1e-5
# [m/s] Same for the speed bound ||v|| <= V_max: v(tf) = 0 is the apex of that norm.
SPEED_NORM_SMOOTHING = 1e-3

OBJECTIVES = ("min-fuel", "min-error")


def _vec3(name: str, value) -> np.ndarray:
    arr = real_array(name, value, 3)
    arr.setflags(write=False)
    return arr


def _optional_float(name: str, value, lo: float, hi: float, unit: str) -> float | None:
    if value is None:
        return None
    expected = f"a number in ({lo}, {hi}) {unit} or None"
    out = real(name, value, expected)
    if not lo < out < hi:
        raise ProblemDefinitionError(name, expected, value)
    return out


@dataclass(frozen=True, kw_only=True, eq=False)
class PoweredDescentProblem:
    """A pinpoint-landing problem for the point-mass lander (SI units, e1 up).

    Parameters
    ----------
    name : str
        Catalogue-style identifier.
    vehicle : PointMassParameters
        Planet and vehicle (gravity, masses, alpha, thrust bounds, planet rate).
    initial_position : (3,) [m]
        r0; e1 is the altitude above the target plane.
    initial_velocity : (3,) [m/s]
        v0.
    target : (3,) [m]
        Landing target q (default the origin). ``target[0]`` is the landing altitude.
    glide_slope_deg : float or None
        Half-angle of the glide-slope cone measured from the vertical e1 [deg], in (0, 90):
        86 deg for A&P (the cone 4 deg above the horizon). ``None`` disables it.
    pointing_deg : float or None
        Maximum angle between the thrust and e1 [deg], in (0, 180); None disables it.
    max_speed : float or None
        Speed bound ||v|| <= V_max [m/s]; None disables it.
    final_time : float or None
        Fixed tf [s]; None lets the solver search tf inside ``tf_bracket``.
    tf_bracket : (float, float) or None
        Search bracket [s]; None uses the paper's ``(t_min, t_max)`` (see `paper_bracket`).
    intervals : int
        Number of mesh intervals N (>= 2).
    objective : {"min-fuel", "min-error"}
        ``"min-fuel"``: P4 with r(tf) = q. ``"min-error"``: Blackmore's P3 (minimise the
        horizontal landing error with r_1(tf) = q_1, v(tf) = 0) followed by P4 (minimum fuel
        landing no farther from q than that).
    """

    name: str = "powered-descent"
    vehicle: PointMassParameters = field(default_factory=PointMassParameters)
    initial_position: np.ndarray = field(default_factory=lambda: np.array([1500.0, 0.0, 2000.0]))
    initial_velocity: np.ndarray = field(default_factory=lambda: np.array([-75.0, 0.0, 100.0]))
    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    glide_slope_deg: float | None = 86.0
    pointing_deg: float | None = None
    max_speed: float | None = None
    final_time: float | None = None
    tf_bracket: tuple[float, float] | None = None
    intervals: int = 50
    objective: str = "min-fuel"
    description: str = ""

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("name", text("name", self.name))
        set_("description", text("description", self.description))
        if not isinstance(self.vehicle, PointMassParameters):
            raise ProblemDefinitionError("vehicle", "PointMassParameters", self.vehicle)
        for key in ("initial_position", "initial_velocity", "target"):
            set_(key, _vec3(key, getattr(self, key)))
        set_(
            "glide_slope_deg",
            _optional_float("glide_slope_deg", self.glide_slope_deg, 0.0, 90.0, "deg"),
        )
        set_("pointing_deg", _optional_float("pointing_deg", self.pointing_deg, 0.0, 180.0, "deg"))
        set_("max_speed", _optional_float("max_speed", self.max_speed, 0.0, np.inf, "m/s"))
        if self.final_time is not None:
            tf = real("final_time", self.final_time, "a final time > 0 [s] or None")
            if tf <= 0:
                raise ProblemDefinitionError("final_time", "a final time > 0 [s] or None", tf)
            set_("final_time", tf)
        if self.tf_bracket is not None:
            pair = self.tf_bracket
            if not isinstance(pair, (tuple, list, np.ndarray)) or len(pair) != 2:
                raise ProblemDefinitionError("tf_bracket", "a pair (lo, hi) [s]", pair)
            lo, hi = (real("tf_bracket", v, "a pair (lo, hi) [s] of real numbers") for v in pair)
            if not 0 < lo < hi:
                raise ProblemDefinitionError("tf_bracket", "0 < lo < hi [s]", self.tf_bracket)
            set_("tf_bracket", (lo, hi))
        if isinstance(self.intervals, bool) or not isinstance(self.intervals, (int, np.integer)):
            raise ProblemDefinitionError("intervals", "an integer >= 2", self.intervals)
        if self.intervals < 2:
            raise ProblemDefinitionError("intervals", "an integer >= 2", self.intervals)
        set_("intervals", int(self.intervals))
        if not isinstance(self.objective, str) or self.objective not in OBJECTIVES:
            raise ProblemDefinitionError("objective", f"one of {OBJECTIVES}", self.objective)
        if self.initial_position[0] < self.target[0]:
            raise ProblemDefinitionError(
                "initial_position", "an altitude e1 at or above the target's", self.initial_position
            )

    def __setstate__(self, state: dict) -> None:
        # pickle does not keep numpy's write flag: the vectors read-only again, as built
        for name, value in state.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    # -- derived data ---------------------------------------------------------------------
    @property
    def initial_state(self) -> np.ndarray:
        """x(0) = [r0, v0, m_wet], shape (7,)."""
        return np.concatenate(
            [self.initial_position, self.initial_velocity, [self.vehicle.wet_mass]]
        )

    @property
    def paper_bracket(self) -> tuple[float, float]:
        """A&P 2007's bracket on tf [s]: ``t_min = m_dry ||v0|| / rho2``,
        ``t_max = m_fuel / (alpha rho1)`` (Section IV; data file "bounds on tf")."""
        veh = self.vehicle
        t_min = veh.dry_mass * float(np.linalg.norm(self.initial_velocity)) / veh.thrust_max
        t_max = veh.fuel_mass / (veh.alpha * veh.thrust_min) if veh.alpha > 0 else np.inf
        return (t_min, t_max)

    @property
    def bracket(self) -> tuple[float, float]:
        """The tf search bracket in use: ``tf_bracket`` or `paper_bracket`."""
        return self.tf_bracket if self.tf_bracket is not None else self.paper_bracket

    # -- the same physics as a general optimal control problem -----------------------------
    def to_ocp(self, tf: float | None = None) -> OptimalControlProblem:
        """This problem as an `OptimalControlProblem` with fixed final time ``tf`` [s].

        States ``[r, v, m]``, control ``T`` [N]; dynamics from `PointMassLander`; terminal cost
        ``-m(tf)`` (minimum fuel); terminal target ``r(tf) = q, v(tf) = 0``; path constraints
        ``g <= 0`` named ``thrust_min`` (rho1_eps - ||T||_eps), ``thrust_max``
        (||T||_eps - rho2_eps; ``rho_eps = sqrt(rho^2 + eps^2)``: the annulus exactly),
        ``mass_min`` (m_dry - m), and, when enabled, ``glide_slope``
        (cot(gs) ||S (r - q)||_eps - e1.(r - q), the lateral norm smoothed as
        ``sqrt(d^2 + eps^2) - eps`` with eps = `GLIDE_SLOPE_SMOOTHING`, within cot(gs) eps of the
        cone everywhere and exact at the apex), ``pointing`` (||T|| cos(theta_p) - e1.T) and
        ``speed`` (||v|| - V_max). This is the min-fuel problem; for ``"min-error"`` the
        target here is the nominal q.

        ``||T||_eps`` (in the mass flow and the constraints) is ``sqrt(||T||^2 + eps^2)``
        with eps = `THRUST_NORM_SMOOTHING` rho1, and ``||v||`` likewise with
        `SPEED_NORM_SMOOTHING`: both are differentiable at 0, where the default NLP guess
        (zero thrust) and the landing state (v = 0) sit; on the feasible set the thrust norm
        changes by at most 5e-11 rho1.
        """
        tf = self.final_time if tf is None else tf
        if tf is None:
            raise ProblemDefinitionError("tf", "a final time [s] (the problem has none)", None)
        tf = real("tf", tf, "a final time > 0 [s]")
        if tf <= 0:
            raise ProblemDefinitionError("tf", "a final time > 0 [s]", tf)
        model = PointMassLander(self.vehicle)
        x, T = model.state, model.control
        veh = self.vehicle
        r = x[IX3.r1 : IX3.r3 + 1] - ca.DM(self.target)
        tn = ca.sqrt(ca.sumsqr(T) + (THRUST_NORM_SMOOTHING * veh.thrust_min) ** 2)
        # The annulus rho1 <= ||T|| <= rho2 with the smoothed norm on both sides of each
        # inequality (sqrt(. + eps^2) is increasing): the same set exactly, so the PMP
        # minimiser's ||T|| = rho2 is feasible to rounding, not eps^2 / (2 rho2) outside it.
        e2 = (THRUST_NORM_SMOOTHING * veh.thrust_min) ** 2
        g = [
            np.sqrt(veh.thrust_min**2 + e2) - tn,
            tn - np.sqrt(veh.thrust_max**2 + e2),
            veh.dry_mass - x[IX3.m],
        ]
        names = ["thrust_min", "thrust_max", "mass_min"]
        if self.glide_slope_deg is not None:
            cot = 1.0 / np.tan(np.deg2rad(self.glide_slope_deg))
            # ||S (r - q)|| smoothed at the apex: the plain norm has no derivative there, and
            # the NLP evaluates this constraint at the final node, where r = q (NaN Jacobian).
            eps = GLIDE_SLOPE_SMOOTHING
            lateral = ca.sqrt(ca.sumsqr(r[1:3]) + eps**2) - eps
            g.append(cot * lateral - r[0])
            names.append("glide_slope")
        if self.pointing_deg is not None:
            g.append(tn * np.cos(np.deg2rad(self.pointing_deg)) - T[IU3.T1])
            names.append("pointing")
        if self.max_speed is not None:
            speed = ca.sqrt(ca.sumsqr(x[IX3.v1 : IX3.v3 + 1]) + SPEED_NORM_SMOOTHING**2)
            g.append(speed - self.max_speed)
            names.append("speed")
        return OptimalControlProblem(
            name=self.name,
            state=x,
            control=T,
            dynamics=model.equations_of_motion(x, T, thrust_magnitude=tn),
            initial_state=self.initial_state,
            final_time=FixedTime(tf),
            terminal_cost=-x[IX3.m],
            terminal=TargetState(
                indices=tuple(range(IX3.r1, IX3.v3 + 1)),
                values=tuple(self.target) + (0.0, 0.0, 0.0),
            ),
            control_lower=-veh.thrust_max * np.ones(3),
            control_upper=veh.thrust_max * np.ones(3),
            path_constraints=ca.vertcat(*g),
            path_constraint_names=tuple(names),
            state_names=model.state_names,
            control_names=model.control_names,
            state_units=model.state_units,
            control_units=model.control_units,
            description=self.description or f"{self.name} (point-mass powered descent)",
            meta={"source": "PoweredDescentProblem.to_ocp"},
        )
