"""The end of a closed-loop flight: the terminal descent to contact and the contact verdict.

A re-planned convex guidance ends when its last plan does, at the plan's tf. Under
dispersions the vehicle is then not on the ground: the campaigns of issue 11 ended 0.3-1.5 m
up, still moving. Real powered-descent guidance does not end there: Apollo's P66
(rate-of-descent mode) and the constant-velocity phase of Mars Science Laboratory / Mars 2020
hold a small constant descent rate and null the horizontal velocity until touchdown is sensed,
then cut the engine. ``ClosedLoopOptions.descent = "constant-rate"`` flies that law
(`fly_descent`); ``"engine-cut"`` cuts the engine at the guidance's end and lets the vehicle
fall (`fall`), the closed loop's behaviour before the descent existed.

The law (rate-of-descent mode). With ``e1`` up, gravity ``g`` (3,), the navigated velocity
``v^`` and the reference velocity ``v_ref = -v_d e1`` (descent rate ``v_d > 0``), the commanded
thrust acceleration is::

    a = -g + K (v_ref - v^),    K = diag(k_v, k_h, k_h)                         (descent)

held for ``period`` seconds and projected onto what the engine can give (`project_thrust`:
the pointing cone, then the annulus ``rho1 <= ||T|| <= rho2`` with the vertical part first).
A command below the lowest thrust (the law wants to descend faster than ``rho1`` lets it:
after a plan ending while climbing, ``rho1 / m`` exceeds the weight's acceleration near the
dry mass) cuts the engine instead when ``coast`` is on (the default): the vehicle falls until
the law wants ``rho1`` again, which a min-thrust descent reaches only after several seconds of
burning (3 kg against 9 kg from 1.2 m up climbing at 0.5 m/s, the campaigns' typical end).
Unsaturated, each channel's velocity error obeys ``e' = -k e``, and with the command held
(ZOH) for ``dt`` it contracts exactly by ``(1 - k dt)`` per period (stable for ``k dt < 2``).
On the reference (``v = v_ref``) the thrust is ``m g``: a hover-like constant-velocity
descent. From height ``h`` it takes ``h / v_d`` seconds and, as ``dm/dt = -alpha m ||g||``,
burns::

    Delta m = m0 (1 - exp(-alpha ||g|| h / v_d)),    alpha = 1 / (Isp g0)    (constant rate)

The flight ends at contact (the plant's ``r_1`` reaching the target's altitude, where the
engine is cut); at the dry mass the engine stops and the vehicle falls (`fall`), a hard
contact then being `ClosedLoopStatus.OUT_OF_PROPELLANT`; or, if the ground is not reached
within ``2 h / v_d + 5 / k_v + 5`` seconds (a vehicle whose lowest thrust exceeds
its weight cannot descend), still up: not a landing. `verdict` then judges the contact: its
speed against ``max_touchdown_speed``; its landing error is reported with it. The point-mass
model has no attitude, so there is no tilt to judge.

References
----------
F. V. Bennett, "Apollo lunar descent and ascent trajectories", NASA TM X-58040, 1970, and
A. R. Klumpp, "Apollo lunar descent guidance", Automatica 10(2), 1974 (P66, rate-of-descent
mode: the commanded acceleration nulls the velocity error to a commanded descent rate).
A. M. San Martin, S. W. Lee, E. C. Wong, "The development of the MSL guidance, navigation,
and control system for entry, descent, and landing", AAS 13-238, 2013 (the constant-velocity
phase before touchdown).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from guidance.convex.closed_loop.result import ClosedLoopStatus
from guidance.convex.closed_loop.terminal import project_thrust
from ocp.models.point_mass import IX3

__all__ = [
    "DESCENT_MODES",
    "DescentContext",
    "descent_acceleration",
    "fall",
    "fly_descent",
    "verdict",
]

#: ``ClosedLoopOptions.descent``: the constant-rate descent to contact, or the engine cut.
DESCENT_MODES = ("constant-rate", "engine-cut")


# Within this height [m] of the ground at the guidance's end the vehicle is down already (a
# plan's own end, to the rounding of its integration).
_DOWN = 1e-3


def descent_acceleration(
    v, gravity, rate: float, gain: float, horizontal_gain: float
) -> np.ndarray:
    """Return the rate-of-descent command ``a = -g + K (v_ref - v)`` [m/s^2] (3,).

    ``v`` (3,) [m/s] the navigated velocity, ``gravity`` (3,) [m/s^2] with ``e1`` up,
    ``rate`` the descent rate ``v_d`` [m/s] (> 0: downwards), ``gain`` ``k_v`` and
    ``horizontal_gain`` ``k_h`` [1/s] (module docstring, equation (descent)).

    Parameters
    ----------
    v : array_like, shape (3,)
        As above.
    gravity : array_like, shape (3,)
        As above.
    rate : float
        As above.
    gain, horizontal_gain : float
        As above.

    Returns
    -------
    ndarray, shape (3,)
        The acceleration command [m/s^2].
    """
    v = np.asarray(v, float)
    ref = np.array([-float(rate), 0.0, 0.0])
    k = np.array([gain, horizontal_gain, horizontal_gain], float)
    return -np.asarray(gravity, float) + k * (ref - v)


@dataclass(frozen=True)
class DescentContext:
    """What `fly_descent` and `fall` need of the closed loop.

    Gravity (3,) [m/s^2], the ground's altitude ``r_1`` [m] (the target's), the nominal thrust
    bounds [N] and pointing half-angle [deg] (or None), the law's period [s], descent rate
    [m/s] and gains [1/s], ``piece(a, b, y, u) -> (y, t, end)``: the plant integrated on
    [a, b] under the constant acceleration command u (end: None, "touchdown" or
    "propellant"; the integration stops at either event), and ``coast``: the engine is cut
    (u = 0) while the law asks for less than ``rho1``.

    Parameters
    ----------
    gravity : ndarray, shape (3,)
        [m/s^2], e1 up.
    ground : float
        The ground's altitude r_1 [m].
    thrust_min, thrust_max : float
        rho1, rho2 [N].
    pointing_deg : float or None
        Pointing half-angle [deg].
    period : float
        The law's update period [s].
    rate : float
        The descent rate v_d [m/s], > 0 downwards.
    gain, horizontal_gain : float
        k_v and k_h [1/s].
    piece : callable
        As above.
    coast : bool
        As above (default True).
    """

    gravity: np.ndarray
    ground: float
    thrust_min: float
    thrust_max: float
    pointing_deg: float | None
    period: float
    rate: float
    gain: float
    horizontal_gain: float
    piece: Callable
    coast: bool = True


def fly_descent(t: float, y: np.ndarray, nav_error, ctx: DescentContext):
    """Fly the constant-rate descent from time ``t`` [s] and plant state ``y`` (8,).

    Every ``ctx.period`` the law is evaluated from the navigated velocity ``y[3:6] +
    nav_error[3:6]`` (``nav_error`` (6,), the error held since the last re-plan) and
    projected with the flight software's mass estimate ``y[7]``. Returns ``(y, t, end, note)``
    with ``end`` "touchdown", "propellant" or None (not down in time) and a note saying where
    the descent started.

    Parameters
    ----------
    t : float
        As above.
    y : ndarray, shape (8,)
        Plant state ``[r, v, m, m_hat]`` (`TruthPlant`).
    nav_error : array_like, shape (6,)
        As above.
    ctx : DescentContext
        The closed loop's data.

    Returns
    -------
    y : ndarray, shape (8,)
        The last plant state.
    t : float
        Its time [s].
    end : str or None
        As above.
    note : str
        As above.
    """
    y = np.asarray(y, float)
    height = float(y[IX3.r1] - ctx.ground)
    note = (
        f"terminal descent at {ctx.rate:g} m/s from {height:.3g} m "
        f"(vertical speed {y[IX3.v1]:.3g} m/s)"
    )
    if height <= _DOWN:
        return y, t, "touchdown", ""
    t_limit = t + 2.0 * height / ctx.rate + 5.0 / ctx.gain + 5.0
    nav = np.asarray(nav_error, float)
    while t < t_limit:
        a = descent_acceleration(
            y[3:6] + nav[3:6], ctx.gravity, ctx.rate, ctx.gain, ctx.horizontal_gain
        )
        if ctx.coast and float(np.linalg.norm(a)) * y[7] < ctx.thrust_min:
            u = np.zeros(3)  # below the throttle range: off, not rho1
        else:
            u = project_thrust(a, y[7], ctx.thrust_min, ctx.thrust_max, ctx.pointing_deg)
        y, t, end = ctx.piece(t, min(t + ctx.period, t_limit), y, u)
        if end is not None:
            return y, t, end, note
    up = float(y[IX3.r1] - ctx.ground)
    return y, t, None, note + f", and still {up:.3g} m up after {t_limit - t:.3g} s"


def fall(t: float, y: np.ndarray, ctx: DescentContext, cause: str = "guidance ended"):
    """Cut the engine (at the end of the guidance, or the propellant gone): fall to the ground.

    Returns ``(y, t, end, note)``: ``end`` "touchdown" (or None, still up after four vacuum
    fall times) and a note of the height it fell from. Within a millimetre of the ground (a
    plan's own end, to rounding) it is down already.
    """
    height = float(y[IX3.r1] - ctx.ground)
    if height <= _DOWN:
        return y, t, "touchdown", ""
    g = float(np.linalg.norm(ctx.gravity))
    v_up = float(y[IX3.v1])
    # the fall time from `height` at `v_up` in vacuum, with room for the disturbances
    t_fall = (v_up + np.sqrt(v_up**2 + 2.0 * g * height)) / g
    y, t_end, end = ctx.piece(t, t + 4.0 * t_fall + 1.0, y, np.zeros(3))
    why = f"{cause} {height:.3g} m above the ground; the engine cut, it fell"
    if end is None:  # not down within four vacuum fall times (a lifting disturbance)
        why += f", and was still {y[IX3.r1] - ctx.ground:.3g} m up"
    return y, t_end, end, why


def verdict(
    stages: Sequence[str],
    y: np.ndarray,
    end: str | None,
    *,
    max_speed: float,
    target: np.ndarray,
    notes: Sequence[str] = (),
    handover: str = "",
    burnout: bool = False,
) -> tuple[ClosedLoopStatus, str]:
    """``(status, detail)`` of a flight that has ended in state ``y`` (8,) by ``end``.

    ``end``: "touchdown" (contact), "propellant" (the true mass at the dry mass) or None (the
    guidance or descent ended above the ground). A contact is judged by its speed
    ``||v||`` against ``max_speed`` [m/s]; a soft one is `ClosedLoopStatus.LANDED`, or
    ``LANDED_FALLBACK`` when a re-plan used P3 (``stages``: the `PlanRecord` stages) or a
    failed re-plan was handed over (``handover``, its reason). After a burn-out (``burnout``:
    the propellant ran out and the vehicle fell) a hard contact or none is
    `ClosedLoopStatus.OUT_OF_PROPELLANT`, a soft one a landing. The detail joins the contact
    (speed, distance to ``target`` (3,) [m]), the reasons and ``notes``.
    """
    speed = float(np.linalg.norm(y[3:6]))
    error = float(np.linalg.norm(y[:3] - np.asarray(target, float)))
    reasons = [handover, *notes]
    if end == "propellant" or (burnout and (end is None or speed > max_speed)):
        status = ClosedLoopStatus.OUT_OF_PROPELLANT
    elif end is None:
        status = ClosedLoopStatus.ABORTED
        reasons.insert(0, "the flight ended above the ground")
    elif speed > max_speed:
        status = ClosedLoopStatus.HARD_LANDING
        reasons.insert(0, f"touchdown at {speed:.3g} m/s > max_touchdown_speed {max_speed:g} m/s")
    else:
        fell_back = bool(handover) or any(s in ("P4-within", "P3") for s in stages)
        status = ClosedLoopStatus.LANDED_FALLBACK if fell_back else ClosedLoopStatus.LANDED
        reasons.insert(0, f"contact at {speed:.3g} m/s, {error:.3g} m from the target")
    return status, "; ".join(filter(None, reasons))
