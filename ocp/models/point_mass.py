"""The 3-DoF point-mass lander of Acikmese & Ploen (2007), written once in CasADi.

State ``x = [r_1, r_2, r_3, v_1, v_2, v_3, m]`` (position [m], velocity [m/s], mass [kg]) in a
planet-fixed frame whose first axis ``e1`` points up (altitude) and whose origin is the landing
target; control ``u = T = [T_1, T_2, T_3]``, the net thrust vector [N]. The equations of motion
(A&P 2007, Eq. 1-2, with the planet-rotation terms of Eq. 2)::

    dr/dt = v
    dv/dt = g + T / m - 2 omega x v - omega x (omega x r)
    dm/dt = -alpha * Gamma,     Gamma = ||T||

are written once in `PointMassLander.equations_of_motion`. ``Gamma`` is an optional argument: the
lossless convexification replaces ``||T||`` by a slack ``Gamma >= ||T||`` and the
log-mass form used by the convex solver (A&P 2007, Eq. 17-19: ``u = T/m``, ``sigma = Gamma/m``,
``z = ln m``) is *derived* from the same expressions in `PointMassLander.log_mass_dynamics`.

References
----------
B. Acikmese, S. R. Ploen, "Convex programming approach to powered descent guidance for Mars
landing", J. Guidance, Control, and Dynamics 30(5), 2007, pp. 1353-1366 (Eq. 1-2, 17-19).
Data as used in public re-implementations (``docs/reference/convex-landing-data.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from ocp._validate import real, real_array
from ocp.errors import ProblemDefinitionError

__all__ = [
    "IX3",
    "IU3",
    "IZ3",
    "IW3",
    "MARS_GRAVITY",
    "PointMassParameters",
    "PointMassLander",
]

# Source: convex-landing-data.md (A&P 2007 / Blackmore 2010), e1 up.
MARS_GRAVITY = (-3.7114, 0.0, 0.0)


class IX3(IntEnum):
    """Named state indices of the point-mass lander (physical coordinates)."""

    r1 = 0
    r2 = 1
    r3 = 2
    v1 = 3
    v2 = 4
    v3 = 5
    m = 6


class IU3(IntEnum):
    """Named control indices: the thrust vector [N]."""

    T1 = 0
    T2 = 1
    T3 = 2


class IZ3(IntEnum):
    """Named state indices of the log-mass form ``[r, v, z = ln m]``."""

    r1 = 0
    r2 = 1
    r3 = 2
    v1 = 3
    v2 = 4
    v3 = 5
    z = 6


class IW3(IntEnum):
    """Named control indices of the log-mass form ``[u = T/m, sigma = Gamma/m]`` [m/s^2]."""

    u1 = 0
    u2 = 1
    u3 = 2
    sigma = 3


STATE_NAMES = ("r_1", "r_2", "r_3", "v_1", "v_2", "v_3", "m")
STATE_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s", "kg")
CONTROL_NAMES = ("T_1", "T_2", "T_3")
CONTROL_UNITS = ("N", "N", "N")


def _finite(name: str, value) -> float:
    return real(name, value, "a finite real number")


def _vec3(name: str, value) -> tuple[float, float, float]:
    x, y, z = (float(a) for a in real_array(name, value, 3))
    return x, y, z


@dataclass(frozen=True, kw_only=True)
class PointMassParameters:
    """Vehicle and planet of the point-mass lander (defaults: the A&P 2007 Mars lander).

    Parameters
    ----------
    gravity : tuple of 3 float
        Gravity vector g [m/s^2] in the planet-fixed frame (e1 up): Mars ``(-3.7114, 0, 0)``.
    wet_mass : float
        Initial mass m_wet [kg] (> 0): 1905.
    dry_mass : float
        Dry mass m_dry [kg], 0 < m_dry < m_wet: 1505.
    alpha : float
        Mass-flow constant alpha [s/m] (>= 0), ``dm/dt = -alpha ||T||``:
        ``1 / (Isp g_e cos 27 deg)`` with Isp = 225 s, g_e = 9.80665 m/s^2.
    thrust_min, thrust_max : float
        Net thrust bounds rho1 <= ||T|| <= rho2 [N], 0 < rho1 < rho2: 4971.8 and 13258.2
        (6 engines of 3100 N canted 27 deg, throttle 0.3 to 0.8).
    planet_rate : tuple of 3 float
        Planet angular velocity omega [rad/s] in the same frame (default zero: the A&P
        example neglects rotation; Mars' rate is 7.0882e-5 rad/s about its pole).

    References
    ----------
    A&P 2007, Section V (data as used in public re-implementations).
    """

    gravity: tuple[float, float, float] = MARS_GRAVITY
    wet_mass: float = 1905.0
    dry_mass: float = 1505.0
    alpha: float = 1.0 / (225.0 * 9.80665 * np.cos(np.deg2rad(27.0)))
    thrust_min: float = 6 * 0.3 * 3100.0 * np.cos(np.deg2rad(27.0))
    thrust_max: float = 6 * 0.8 * 3100.0 * np.cos(np.deg2rad(27.0))
    planet_rate: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "gravity", _vec3("gravity", self.gravity))
        object.__setattr__(self, "planet_rate", _vec3("planet_rate", self.planet_rate))
        for name in ("wet_mass", "dry_mass", "alpha", "thrust_min", "thrust_max"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.wet_mass <= 0:
            raise ProblemDefinitionError("wet_mass", "wet_mass > 0 [kg]", self.wet_mass)
        if not 0 < self.dry_mass < self.wet_mass:
            raise ProblemDefinitionError(
                "dry_mass", f"0 < dry_mass < wet_mass = {self.wet_mass} kg", self.dry_mass
            )
        if self.alpha < 0:
            raise ProblemDefinitionError("alpha", "alpha >= 0 [s/m]", self.alpha)
        if self.thrust_min <= 0:
            raise ProblemDefinitionError("thrust_min", "thrust_min > 0 [N]", self.thrust_min)
        if self.thrust_max <= self.thrust_min:
            raise ProblemDefinitionError(
                "thrust_max", f"thrust_max > thrust_min = {self.thrust_min} N", self.thrust_max
            )

    @property
    def fuel_mass(self) -> float:
        """m_wet - m_dry [kg]."""
        return self.wet_mass - self.dry_mass


class PointMassLander:
    """Symbols and equations of motion of the 3-DoF point-mass lander.

    Attributes
    ----------
    state : casadi.SX (7, 1)      [r (m), v (m/s), m (kg)]
    control : casadi.SX (3, 1)    thrust vector T (N)
    dynamics : casadi.SX (7, 1)   f(x, T) with Gamma = ||T||
    """

    state_names = STATE_NAMES
    state_units = STATE_UNITS
    control_names = CONTROL_NAMES
    control_units = CONTROL_UNITS

    def __init__(self, params: PointMassParameters | None = None) -> None:
        if params is None:
            params = PointMassParameters()
        if not isinstance(params, PointMassParameters):
            raise ProblemDefinitionError("params", "PointMassParameters", params)
        self.params = params
        self.state = ca.SX.sym("x", len(IX3))
        self.control = ca.SX.sym("T", len(IU3))
        self.dynamics = self.equations_of_motion(self.state, self.control)

    # Any: a CasADi SX/MX or a numpy array (casadi ships no types); the result is of its kind
    def equations_of_motion(self, x: Any, thrust: Any, thrust_magnitude: Any = None) -> Any:
        """``f(x, T)`` of A&P 2007 Eq. 1-2 for CasADi or numeric ``x`` (7,), ``T`` (3,).

        ``thrust_magnitude`` is ``Gamma`` in ``dm/dt = -alpha Gamma``; by default ``||T||``.
        ``||T||`` is written as ``sqrt(T.T + 0)``; its derivative at T = 0 is undefined, as in
        the physics (the thrust bounds keep ``||T|| >= rho1 > 0``).
        """
        prm = self.params
        x = ca.vec(x) if isinstance(x, (ca.SX, ca.MX, ca.DM)) else ca.DM(np.asarray(x, float))
        thrust = (
            ca.vec(thrust)
            if isinstance(thrust, (ca.SX, ca.MX, ca.DM))
            else ca.DM(np.asarray(thrust, float))
        )
        r = x[IX3.r1 : IX3.r3 + 1]
        v = x[IX3.v1 : IX3.v3 + 1]
        m = x[IX3.m]
        g = ca.DM(prm.gravity)
        w = ca.DM(prm.planet_rate)
        gamma = ca.norm_2(thrust) if thrust_magnitude is None else thrust_magnitude
        acc = g + thrust / m - 2 * ca.cross(w, v) - ca.cross(w, ca.cross(w, r))
        return ca.vertcat(v, acc, -prm.alpha * gamma)

    def log_mass_dynamics(self, xz: Any, w: Any) -> Any:
        """The A&P change of variables applied to `equations_of_motion` (Eq. 17-19).

        With ``m = exp(z)``, ``T = m u``, ``Gamma = m sigma`` the EOM become
        ``dr/dt = v``, ``dv/dt = g + u - 2 omega x v - omega x (omega x r)``,
        ``dz/dt = (dm/dt) / m = -alpha sigma``: affine in ``(r, v, z, u, sigma)``.

        Parameters
        ----------
        xz : (7,) ``[r, v, z]``;  w : (4,) ``[u, sigma]`` [m/s^2].
        """
        m = ca.exp(xz[IZ3.z])
        x = ca.vertcat(xz[IZ3.r1 : IZ3.v3 + 1], m)
        thrust = m * w[IW3.u1 : IW3.u3 + 1]
        f = self.equations_of_motion(x, thrust, thrust_magnitude=m * w[IW3.sigma])
        return ca.vertcat(f[IX3.r1 : IX3.v3 + 1], f[IX3.m] / m)

    @cached_property
    def f(self) -> ca.Function:
        """Dynamics with the library's signature (t, x, u, p)."""
        t, p = ca.SX.sym("t"), ca.SX(0, 1)
        return ca.Function("f", [t, self.state, self.control, p], [self.dynamics])

    @cached_property
    def log_mass_plant(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, c)`` with ``d[r, v, z]/dt = A [r, v, z] + B [u, sigma] + c``, by CasADi AD.

        Shapes (7, 7), (7, 4), (7,). The log-mass dynamics are affine, so the Jacobians are
        constant and ``c = f(0, 0) = [0, g, 0]``.
        """
        xz, w = ca.SX.sym("xz", 7), ca.SX.sym("w", 4)
        f = ca.simplify(self.log_mass_dynamics(xz, w))
        fun = ca.Function("lin", [xz, w], [ca.jacobian(f, xz), ca.jacobian(f, w), f])
        A, B, c = fun(np.zeros(7), np.zeros(4))
        return np.array(A), np.array(B), np.array(c).ravel()
