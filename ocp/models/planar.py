"""The planar variable-mass thrust-vectoring lander of the seed report (Section I).

State ``x = [p_x, p_z, v_x, v_z, theta, omega, m]`` and control ``u = [dT, tau]`` in the report's
hover-deviation coordinates: positions, velocities and angles about the hover trim at the
origin, ``x[IX.m] = m - m0`` and ``T = m0 g + dT``. The equations of motion are written once,
here, as CasADi expressions::

    dp_x/dt = v_x                 dv_x/dt = -(T/m) sin(theta)       dtheta/dt = omega
    dp_z/dt = v_z                 dv_z/dt =  (T/m) cos(theta) - g   domega/dt = tau / I
    dm/dt   = -alpha T

Every other form (hover LTI, descent LTV, Hamiltonians, ...) is derived from them by AD.

References
----------
N. Ge, "Optimal Control of a Variable-Mass Thrust-Vectoring Lander", MAE 270C report, 2026
(``docs/reference/seed-report.txt``), Section I and the parameter table.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.linear import LinearPlant, linearize

__all__ = [
    "IX",
    "IU",
    "PlanarLanderParameters",
    "PlanarLander",
    "SEED_GRAVITY",
]

# Source: seed-notes.md, "Data the report leaves out": the report's tables were computed with
# g = 9.8 (sigma_1 = 0.98 and H = 34.7 only come out with it), although its parameter table
# prints 9.81. The model default stays 9.81; the seed-reproduction problems pass this value.
SEED_GRAVITY = 9.8


class IX(IntEnum):
    """Named state indices of the planar lander."""

    px = 0
    pz = 1
    vx = 2
    vz = 3
    theta = 4
    omega = 5
    m = 6


class IU(IntEnum):
    """Named control indices of the planar lander."""

    dT = 0
    tau = 1


STATE_NAMES = ("p_x", "p_z", "v_x", "v_z", "theta", "omega", "m")
STATE_UNITS = ("m", "m", "m/s", "m/s", "rad", "rad/s", "kg")
CONTROL_NAMES = ("dT", "tau")
CONTROL_UNITS = ("N", "N m")


@dataclass(frozen=True, kw_only=True)
class PlanarLanderParameters:
    """Physical parameters of the planar lander (seed report, Section I, parameter table).

    Parameters
    ----------
    gravity : float
        g [m/s^2] (> 0). The table's 9.81; the seed tables used 9.8 (`SEED_GRAVITY`).
    inertia : float
        Pitch moment of inertia I [kg m^2] (> 0).
    wet_mass : float
        Initial mass m0 [kg] (> 0), also the hover-trim mass.
    dry_mass : float
        m_dry [kg], 0 < m_dry < m0. The report states the constraint m >= m_dry but gives no
        value; 5 kg is our choice: the descent trim m0 exp(-alpha g t) of Part I reaches 7.5 kg
        at t = 20 s, so any larger value would contradict the report's own trim.
    alpha : float
        Propellant consumption 1/(Isp g0) [kg/(N s)] (>= 0).
    thrust_min, thrust_max : float
        Bounds on the thrust magnitude T [N], 0 <= min <= max.
    torque_min, torque_max : float
        Bounds on the torque tau [N m], min <= max.
    """

    gravity: float = 9.81
    inertia: float = 10.0
    wet_mass: float = 20.0
    dry_mass: float = 5.0
    alpha: float = 0.005
    thrust_min: float = 0.0
    thrust_max: float = 300.0
    torque_min: float = -30.0
    torque_max: float = 30.0

    def __post_init__(self) -> None:
        for name in (
            "gravity",
            "inertia",
            "wet_mass",
            "dry_mass",
            "alpha",
            "thrust_min",
            "thrust_max",
            "torque_min",
            "torque_max",
        ):
            value = getattr(self, name)
            try:
                ok = np.isfinite(float(value))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ProblemDefinitionError(name, "a finite real number", value)
            object.__setattr__(self, name, float(value))
        for name in ("gravity", "inertia", "wet_mass", "dry_mass"):
            if getattr(self, name) <= 0:
                raise ProblemDefinitionError(name, f"{name} > 0", getattr(self, name))
        if self.alpha < 0:
            raise ProblemDefinitionError("alpha", "alpha >= 0 [kg/(N s)]", self.alpha)
        if self.dry_mass >= self.wet_mass:
            raise ProblemDefinitionError(
                "dry_mass", f"dry_mass < wet_mass = {self.wet_mass} kg", self.dry_mass
            )
        if self.thrust_min < 0:
            raise ProblemDefinitionError("thrust_min", "thrust_min >= 0 [N]", self.thrust_min)
        if self.thrust_min > self.thrust_max:
            raise ProblemDefinitionError(
                "thrust_min", f"thrust_min <= thrust_max = {self.thrust_max} N", self.thrust_min
            )
        if self.torque_min > self.torque_max:
            raise ProblemDefinitionError(
                "torque_min", f"torque_min <= torque_max = {self.torque_max} N m", self.torque_min
            )

    @property
    def hover_thrust(self) -> float:
        """m0 g [N]."""
        return self.wet_mass * self.gravity

    @property
    def control_lower(self) -> np.ndarray:
        """Lower bounds of u = [dT, tau] in deviation form [N, N m]."""
        return np.array([self.thrust_min - self.hover_thrust, self.torque_min])

    @property
    def control_upper(self) -> np.ndarray:
        """Upper bounds of u = [dT, tau] in deviation form [N, N m]."""
        return np.array([self.thrust_max - self.hover_thrust, self.torque_max])


class PlanarLander:
    """The planar lander's symbols, nonlinear dynamics and trims (hover-deviation coordinates).

    Attributes
    ----------
    state : casadi.SX (7, 1)     [p_x, p_z, v_x, v_z, theta, omega, m - m0]
    control : casadi.SX (2, 1)   [dT, tau]
    time : casadi.SX             time symbol (for the descent trim)
    dynamics : casadi.SX (7, 1)  f(x, u), the full nonlinear EOM
    """

    state_names = STATE_NAMES
    state_units = STATE_UNITS
    control_names = CONTROL_NAMES
    control_units = CONTROL_UNITS

    def __init__(self, params: PlanarLanderParameters | None = None) -> None:
        if params is None:
            params = PlanarLanderParameters()
        if not isinstance(params, PlanarLanderParameters):
            raise ProblemDefinitionError("params", "PlanarLanderParameters", params)
        self.params = params
        self.state = ca.SX.sym("x", len(IX))
        self.control = ca.SX.sym("u", len(IU))
        self.time = ca.SX.sym("t")
        self.dynamics = self.equations_of_motion(self.state, self.control)

    # Any: a CasADi SX/MX or a numpy array (casadi ships no types); the result is of its kind
    def equations_of_motion(self, x: Any, u: Any) -> Any:
        """f(x, u) of Section I in deviation coordinates, for any CasADi/numeric x, u."""
        prm = self.params
        mass = prm.wet_mass + x[IX.m]
        thrust = prm.hover_thrust + u[IU.dT]
        return ca.vertcat(
            x[IX.vx],
            x[IX.vz],
            -thrust / mass * ca.sin(x[IX.theta]),
            thrust / mass * ca.cos(x[IX.theta]) - prm.gravity,
            x[IX.omega],
            u[IU.tau] / prm.inertia,
            -prm.alpha * thrust,
        )

    def problem_fields(self) -> dict:
        """Control box and labels, as keyword arguments of `OptimalControlProblem`."""
        prm = self.params
        return dict(
            control_lower=prm.control_lower,
            control_upper=prm.control_upper,
            state_names=self.state_names,
            control_names=self.control_names,
            state_units=self.state_units,
            control_units=self.control_units,
        )

    @cached_property
    def f(self) -> ca.Function:
        """Dynamics as a Function with the library's signature (t, x, u, p)."""
        p = ca.SX(0, 1)
        return ca.Function("f", [self.time, self.state, self.control, p], [self.dynamics])

    # -- trims ----------------------------------------------------------------------------
    def descent_mass(self, t: Any) -> Any:
        """Descent trim mass m*(t) = m0 exp(-alpha g t) [kg] (seed-notes.md)."""
        prm = self.params
        return prm.wet_mass * ca.exp(-prm.alpha * prm.gravity * t)

    def hover_plant(self) -> LinearPlant:
        """Hover LTI plant derived by AD at x = 0, u = 0, with its drift c = f(0, 0).

        c[IX.m] = -alpha m0 g is the hover burn: hover is not an equilibrium of a
        variable-mass vehicle. A[IX.vx, IX.theta] = -g, as the EOM require.
        """
        return linearize(self.f, np.zeros(7), np.zeros(2), name="hover, derived by AD")

    def descent_plant(self) -> LinearPlant:
        """Descent LTV plant derived by AD along m*(t) = m0 exp(-alpha g t), theta* = 0, T* = m* g.

        The trim is a solution of the EOM, so the drift c(t) is identically zero.
        """
        prm = self.params
        t = self.time
        dm = self.descent_mass(t) - prm.wet_mass
        x_trim = ca.vertcat(0, 0, 0, 0, 0, 0, dm)
        u_trim = ca.vertcat(dm * prm.gravity, 0)
        return linearize(self.f, x_trim, u_trim, time=t, name="descent, derived by AD")

    def published_hover_plant(self) -> LinearPlant:
        """A_hover, B_hover exactly as printed in the seed report (Section IV).

        Differs from `hover_plant` in two places (seed-notes.md, "Where the report is wrong"):
        ``A[v_x, theta] = +g`` (the EOM give -g) and no hover-burn drift (c = 0).
        """
        return self._published(self.params.wet_mass, "hover, as published")

    def published_descent_plant(self) -> LinearPlant:
        """The printed descent LTV plant: A_hover, B_hover with 1/m0 replaced by 1/m*(t)."""
        t = ca.SX.sym("t")
        A, B, c = self._published_matrices(self.descent_mass(t))
        fun = ca.Function("plant", [t], [A, B, c], ["t"], ["A", "B", "c"])
        return LinearPlant(matrices=fun, name="descent, as published")

    def _published_matrices(self, mass):
        prm = self.params
        A = ca.SX.zeros(7, 7)
        A[IX.px, IX.vx] = 1
        A[IX.pz, IX.vz] = 1
        A[IX.vx, IX.theta] = prm.gravity  # as printed (+g); the EOM give -g
        A[IX.vz, IX.m] = -prm.gravity / mass
        A[IX.theta, IX.omega] = 1
        B = ca.SX.zeros(7, 2)
        B[IX.vz, IU.dT] = 1 / mass
        B[IX.omega, IU.tau] = 1 / prm.inertia
        B[IX.m, IU.dT] = -prm.alpha
        return A, B, ca.SX.zeros(7, 1)

    def _published(self, mass: float, name: str) -> LinearPlant:
        A, B, _ = self._published_matrices(mass)
        return LinearPlant.constant(ca.evalf(A), ca.evalf(B), name=name)
