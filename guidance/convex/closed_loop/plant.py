"""Truth plant of the closed-loop landing: the point-mass EOM with the errors a flight sees.

The guidance commands an *acceleration* ``u`` (the quantity its SOCP holds, see `resimulate`);
the flight software turns it into a thrust command with its own mass estimate ``m^``, which it
propagates with the nominal mass-flow model. The engine saturates at the throttle range, has a
magnitude error and a pointing error; the propellant flows with the true Isp; a bounded
disturbance acceleration acts. The augmented state ``y = [r, v, m, m^]`` (8,) obeys::

    T_cmd = sat(m^ u),   sat(T) = T clip(||T||, rho1, rho2) / ||T||
    T     = (1 + k_T) R(phi) T_cmd                      true thrust [N]
    d[r, v, m]/dt = f_true(x, T) + [0, d(t), 0]         f_true: EOM with alpha / (1 + k_Isp)
    dm^/dt = -alpha ||T_cmd||                           the on-board estimate (nominal model)
    d(t) = b + a * sin(w t + phi_d)  (per axis),         ||d|| <= ||b|| + ||a||

The EOM are `PointMassLander.equations_of_motion` of a vehicle with the true alpha (written
once, in CasADi); the right-hand side is one CasADi Function built per dispersion.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import casadi as ca
import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.models.point_mass import IX3, PointMassLander, PointMassParameters

__all__ = ["Dispersion", "Navigation", "TruthPlant"]

_VEC3 = (
    "position_offset",
    "velocity_offset",
    "pointing_error",
    "disturbance_bias",
    "gust_amplitude",
    "gust_frequency",
    "gust_phase",
)
_SCALARS = (
    "mass_offset",
    "thrust_scale",
    "isp_scale",
    "nav_position_sigma",
    "nav_velocity_sigma",
)


@dataclass(frozen=True, kw_only=True)
class Dispersion:
    """The truth-side errors of one closed-loop run (SI units; all zero by default).

    Parameters
    ----------
    position_offset, velocity_offset : (3,) [m], [m/s]
        True initial state minus the nominal ``r0``, ``v0``.
    mass_offset : float [kg]
        True initial mass minus the nominal wet mass (the guidance starts from the nominal).
    thrust_scale : float
        Relative thrust-magnitude error k_T: ``||T|| = (1 + k_T) ||T_cmd||`` (> -1).
    pointing_error : (3,) [rad]
        Rotation vector ``phi`` of the fixed thrust misalignment ``R(phi)`` (Rodrigues).
    isp_scale : float
        Relative Isp error k_Isp: the true ``alpha = alpha_nom / (1 + k_Isp)`` (> -1).
    disturbance_bias : (3,) [m/s^2]
        Constant disturbance acceleration b.
    gust_amplitude, gust_frequency, gust_phase : (3,) [m/s^2], [rad/s], [rad]
        Per-axis sinusoidal gust ``a_i sin(w_i t + phi_i)``.
    nav_position_sigma, nav_velocity_sigma : float [m], [m/s]
        Standard deviation of the (white, per re-plan) navigation error on r and v (>= 0).
    nav_seed : int
        Seed of the navigation-noise generator (reproducible runs).
    """

    position_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mass_offset: float = 0.0
    thrust_scale: float = 0.0
    pointing_error: np.ndarray = field(default_factory=lambda: np.zeros(3))
    isp_scale: float = 0.0
    disturbance_bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gust_amplitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gust_frequency: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gust_phase: np.ndarray = field(default_factory=lambda: np.zeros(3))
    nav_position_sigma: float = 0.0
    nav_velocity_sigma: float = 0.0
    nav_seed: int = 0

    def __post_init__(self) -> None:
        for name in _VEC3:
            try:
                arr = np.asarray(getattr(self, name), dtype=float).ravel()
            except (TypeError, ValueError):
                raise ProblemDefinitionError(
                    name, "three real numbers", getattr(self, name)
                ) from None
            if arr.size != 3 or not np.all(np.isfinite(arr)):
                raise ProblemDefinitionError(name, "three finite numbers", getattr(self, name))
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in _SCALARS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.number)):
                raise ProblemDefinitionError(name, "a real number", v)
            if not np.isfinite(v):
                raise ProblemDefinitionError(name, "a finite number", v)
            object.__setattr__(self, name, float(v))
        for name in ("thrust_scale", "isp_scale"):
            if getattr(self, name) <= -1:
                raise ProblemDefinitionError(name, "a relative error > -1", getattr(self, name))
        for name in ("nav_position_sigma", "nav_velocity_sigma"):
            if getattr(self, name) < 0:
                raise ProblemDefinitionError(name, "a standard deviation >= 0", getattr(self, name))
        if isinstance(self.nav_seed, bool) or not isinstance(self.nav_seed, (int, np.integer)):
            raise ProblemDefinitionError("nav_seed", "an integer", self.nav_seed)
        object.__setattr__(self, "nav_seed", int(self.nav_seed))

    @property
    def disturbance_bound(self) -> float:
        """``||b|| + ||a||`` [m/s^2], a bound on ``||d(t)||``."""
        return float(np.linalg.norm(self.disturbance_bias) + np.linalg.norm(self.gust_amplitude))

    def as_dict(self) -> dict[str, float]:
        """Flat ``{name: value}`` (vectors as ``name_1 .. name_3``), for tables.

        Returns
        -------
        dict of str to float
            SI units, as the fields.
        """
        out: dict[str, float] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _VEC3:
                out.update({f"{f.name}_{i + 1}": float(v[i]) for i in range(3)})
            else:
                out[f.name] = v
        return out


class Navigation:
    """The navigation error [m, m/s] (6,) of one flight, drawn at each re-plan and then held.

    White between re-plans, drawn with the dispersion's sigmas (generator seeded by
    ``nav_seed``) and held until the next. A filter's error is a slowly varying bias: the
    terminal law, evaluated between re-plans, reads the held one, so the deviations it
    corrects are the inertially propagated ones, which drift little over a few seconds.

    Parameters
    ----------
    d : Dispersion
        Its ``nav_position_sigma`` [m], ``nav_velocity_sigma`` [m/s] and ``nav_seed``.
    """

    def __init__(self, d: Dispersion) -> None:
        self.rng, self.d, self.error = np.random.default_rng(d.nav_seed), d, np.zeros(6)

    def draw(self) -> np.ndarray:
        """A new error (6,), held as ``error``.

        Returns
        -------
        ndarray, shape (6,)
            ``[dr (m), dv (m/s)]``, normal with the dispersion's sigmas.
        """
        d = self.d
        self.error = np.concatenate(
            [
                self.rng.normal(0.0, 1.0, 3) * d.nav_position_sigma,
                self.rng.normal(0.0, 1.0, 3) * d.nav_velocity_sigma,
            ]
        )
        return self.error


def rotation(phi: np.ndarray) -> np.ndarray:
    """Rodrigues' rotation matrix of the rotation vector ``phi`` [rad], shape (3, 3)."""
    th = float(np.linalg.norm(phi))
    if th == 0.0:
        return np.eye(3)
    k = np.asarray(phi, float) / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


class TruthPlant:
    """The augmented truth dynamics ``dy/dt = F(t, y, u)`` of one dispersed run.

    Parameters
    ----------
    vehicle : PointMassParameters
        The nominal vehicle (the guidance's model).
    dispersion : Dispersion

    Attributes
    ----------
    rhs : casadi.Function
        ``(t, y (8,), u (3,)) -> (dy/dt (8,), T (3,))``: derivative and true thrust [N].

    Notes
    -----
    `derivative` evaluates the same CasADi expression through a preallocated function
    buffer: ``solve_ivp`` calls it thousands of times per flight, and converting numpy
    arguments for an ordinary CasADi call costs ~20x the evaluation itself.
    """

    def __init__(self, vehicle: PointMassParameters, dispersion: Dispersion) -> None:
        if not isinstance(dispersion, Dispersion):
            raise ProblemDefinitionError("dispersion", "a Dispersion", dispersion)
        self.vehicle, self.dispersion = vehicle, dispersion
        d = dispersion
        true_vehicle = replace(vehicle, alpha=vehicle.alpha / (1.0 + d.isp_scale))
        model = PointMassLander(true_vehicle)
        t, y, u = ca.SX.sym("t"), ca.SX.sym("y", 8), ca.SX.sym("u", 3)
        cmd = y[7] * u
        n = ca.sqrt(ca.sumsqr(cmd) + 1e-300)
        cmd = cmd * ca.fmin(ca.fmax(n, vehicle.thrust_min), vehicle.thrust_max) / n
        thrust = (1.0 + d.thrust_scale) * ca.mtimes(ca.DM(rotation(d.pointing_error)), cmd)
        dist = ca.DM(d.disturbance_bias) + ca.DM(d.gust_amplitude) * ca.sin(
            ca.DM(d.gust_frequency) * t + ca.DM(d.gust_phase)
        )
        f = model.equations_of_motion(y[:7], thrust)
        dx = ca.vertcat(f[: IX3.v1], f[IX3.v1 : IX3.v3 + 1] + dist, f[IX3.m])
        dmhat = -vehicle.alpha * ca.norm_2(cmd)
        self.rhs = ca.Function("truth", [t, y, u], [ca.vertcat(dx, dmhat), thrust])
        flat = ca.Function("truth_flat", [ca.vertcat(t, y, u)], [ca.vertcat(dx, dmhat, thrust)])
        self._arg, self._res = np.zeros(12), np.zeros(11)
        self._buffer, self._eval = flat.buffer()
        # numpy arrays export the buffer protocol; numpy's stubs do not declare it to mypy
        self._buffer.set_arg(0, memoryview(self._arg))  # type: ignore[arg-type]
        self._buffer.set_res(0, memoryview(self._res))  # type: ignore[arg-type]

    def _call(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        self._arg[0], self._arg[1:9], self._arg[9:12] = t, y, u
        self._eval()
        return self._res

    def derivative(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dy/dt`` (8,) at time t [s], state y (8,), commanded acceleration u (3,) [m/s^2].

        Parameters
        ----------
        t : float
            Time [s].
        y : ndarray, shape (8,)
            ``[r (m), v (m/s), m (kg), m_hat (kg)]``: the truth and the flight software's mass
            estimate.
        u : ndarray, shape (3,)
            The commanded acceleration [m/s^2].

        Returns
        -------
        ndarray, shape (8,)
        """
        return self._call(t, y, u)[:8].copy()

    def thrust(self, t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The true thrust T (3,) [N] (after saturation and the engine's errors).

        Parameters
        ----------
        t : float
            Time [s].
        y : ndarray, shape (8,)
            The plant state (see `derivative`).
        u : ndarray, shape (3,)
            The commanded acceleration [m/s^2].

        Returns
        -------
        ndarray, shape (3,)
        """
        return self._call(t, y, u)[8:].copy()

    def initial_state(self, r0, v0) -> np.ndarray:
        """``y(0) = [r0 + dr, v0 + dv, m_wet + dm, m_wet]`` (8,): the estimate starts nominal.

        Parameters
        ----------
        r0, v0 : array_like, shape (3,)
            The nominal initial position [m] and velocity [m/s].

        Returns
        -------
        ndarray, shape (8,)
        """
        d, veh = self.dispersion, self.vehicle
        return np.concatenate(
            [
                np.asarray(r0, float) + d.position_offset,
                np.asarray(v0, float) + d.velocity_offset,
                [veh.wet_mass + d.mass_offset, veh.wet_mass],
            ]
        )
