"""Terminal guidance of the closed-loop landing: the minimum-energy (E-guidance) feedback law.

Below ``ClosedLoopOptions.min_horizon`` seconds to go the convex re-plans stop (a shrinking
horizon of a few intervals is ill-conditioned and a dispersed state is often outside its
feasible set). Flying the last plan open loop leaves every truth error of those seconds
uncorrected; ``terminal = "e-guidance"`` corrects them with a closed-form law instead.

The law. For the double integrator ``r'' = a + g`` (flat gravity g, thrust acceleration a),
a fixed time to go ``T`` and the end state ``r(T) = q``, ``v(T) = 0``, the control minimising
``1/2 int |a|^2 dt`` is, at the current state (``rho = r - q``)::

    a = 6 ZEM / T^2 - 2 ZEV / T,   ZEM = q - (r + v T + g T^2 / 2),   ZEV = 0 - (v + g T)
      = -6 rho / T^2 - 4 v / T - g                                              (E-guidance)

Derivation: the costate of r is constant, so ``b = a + g = p + c tau`` is linear in time;
``rho + v T + p T^2/2 + c T^3/6 = 0`` and ``v + p T + c T^2/2 = 0`` give
``p = -6 rho / T^2 - 4 v / T`` (and ``c = 12 rho / T^3 + 6 v / T^2``). The law is
time-consistent: flown continuously from any point of its own arc it reproduces the arc, so
it lands a double integrator exactly.

How the closed loop uses it (`guidance.convex.closed_loop.landing`): on the *deviation* from
the last convex plan, ``a = u_plan(t) + e_guidance(dr, dv, 0, 0, T)`` with ``T`` the plan's
time to go; the error dynamics are the double integrator without gravity. Without dispersion the
deviation is zero and the flight is the plan (its fuel, its landing point), including the
max-thrust final arc of a minimum-fuel plan, which the whole-state law, whose acceleration is
linear in time, cannot fly on the same horizon without exceeding rho2. The last held command
(``T <= terminal_period``) is `velocity_nulling` of the deviation, and every command is
`project_thrust`-ed onto what the engine can give.

t_go re-estimated (``terminal_tgo = "re-estimated"``). Flown on the deviation the law's
``T`` is the plan's time to go; flown on the whole state instead it needs its own. D'Souza's
free-final-time problem, ``min Gamma T + 1/2 int |a|^2``, adds ``H(T) = 0``, which for the
law above is the quartic in ``T`` (rho = r - q)::

    T^4 - 2 |v|^2 T^2 / k - 12 (v . rho) T / k - 18 |rho|^2 / k = 0,  k = Gamma + |g|^2 / 2

(`optimal_tgo`). Re-solved from the navigated state at every law update it re-estimates the
time to go; ``Gamma`` is set once, at the hand-over, so that the first estimate is the plan's
remaining time (`tgo_weight`: the quartic solved for k, ``k = 2 |v T + 3 rho|^2 / T^4``).

References
----------
C. N. D'Souza, "An optimal guidance law for planetary landing", AIAA GNC Conference,
AIAA-97-3709, 1997 (the minimum-energy law). B. Ebrahimi, M. Bahrami, J. Roshanian,
"Optimal sliding-mode guidance with terminal velocity constraint for fixed-interval
propulsive maneuvers", Acta Astronautica 62, 2008 (the ZEM/ZEV form).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "TERMINAL_LAWS",
    "TGO_POLICIES",
    "TerminalContext",
    "e_guidance",
    "fly_reestimated",
    "fly_terminal",
    "optimal_tgo",
    "plan_state",
    "project_thrust",
    "tgo_weight",
    "velocity_nulling",
]

#: ``ClosedLoopOptions.terminal``: fly the last plan open loop, or correct it by E-guidance.
TERMINAL_LAWS = ("open-loop", "e-guidance")
#: ``ClosedLoopOptions.terminal_tgo``: the plan's time to go (the law on the deviation from
#: the plan), or D'Souza's re-estimated at every update (the law on the whole state).
TGO_POLICIES = ("plan", "re-estimated")


def e_guidance(r, v, target, gravity, t_go: float) -> np.ndarray:
    """Minimum-energy thrust acceleration [m/s^2] (3,) to ``target`` at rest in ``t_go`` [s].

    ``a = 6 ZEM / T^2 - 2 ZEV / T = -6 (r - q) / T^2 - 4 v / T - g`` (module docstring).
    ``r``, ``v``, ``target``, ``gravity``: (3,) [m], [m/s], [m], [m/s^2] (or scalars that
    broadcast, e.g. 0); ``t_go > 0``.

    Parameters
    ----------
    r, v : array_like, shape (3,)
        Position [m] and velocity [m/s].
    target : array_like, shape (3,)
        The point reached at rest [m].
    gravity : array_like, shape (3,)
        [m/s^2].
    t_go : float
        Time to go [s], > 0.

    Returns
    -------
    ndarray, shape (3,)
        The thrust acceleration [m/s^2].
    """
    # Source: D'Souza 1997 (fixed-time minimum-energy law, v_f = 0); ZEM/ZEV form as in
    # Ebrahimi et al. 2008.
    T = float(t_go)
    zem = np.asarray(target, float) - (
        np.asarray(r, float) + np.asarray(v, float) * T + 0.5 * np.asarray(gravity, float) * T**2
    )
    zev = -(np.asarray(v, float) + np.asarray(gravity, float) * T)
    return 6.0 * zem / T**2 - 2.0 * zev / T


def _energy(rho, v, gravity, T: float) -> float:
    """``1/2 int_0^T |a|^2`` of the fixed-time law: ``a = w + c tau``, ``w = p - g``."""
    p = -6.0 * rho / T**2 - 4.0 * v / T
    c = 12.0 * rho / T**3 + 6.0 * v / T**2
    w = p - gravity
    return 0.5 * float(w @ w * T + w @ c * T**2 + c @ c * T**3 / 3.0)


def optimal_tgo(r, v, target, gravity, gamma: float) -> float:
    """Optimal time to go [s] of ``min Gamma T + 1/2 int |a|^2`` (D'Souza 1997; module docstring).

    ``r``, ``v``, ``target``, ``gravity``: (3,) [m], [m/s], [m], [m/s^2]; ``gamma`` the time
    weight [m^2/s^4] with ``k = gamma + |g|^2 / 2 > 0``. Of the quartic's positive real roots
    the one of least cost (the quartic is only ``H(T) = 0``; with ``v . rho < 0`` it can have
    three). Raises ValueError when ``k <= 0`` or no root is positive (at the target at rest).

    Parameters
    ----------
    r, v : array_like, shape (3,)
        Position [m] and velocity [m/s].
    target : array_like, shape (3,)
        [m].
    gravity : array_like, shape (3,)
        [m/s^2].
    gamma : float
        The time weight Gamma [m^2/s^4].

    Returns
    -------
    float
        The time to go T [s], > 0.

    Raises
    ------
    ValueError
        As above.
    """
    # Source: D'Souza 1997 (the t_go quartic of the free-time minimum-energy problem).
    rho = np.asarray(r, float) - np.asarray(target, float)
    v, g = np.asarray(v, float), np.asarray(gravity, float)
    k = float(gamma) + 0.5 * float(g @ g)
    if not k > 0:
        raise ValueError(f"gamma + |g|^2 / 2 = {k:g} must be > 0")
    roots = np.roots([1.0, 0.0, -2.0 * (v @ v) / k, -12.0 * (v @ rho) / k, -18.0 * (rho @ rho) / k])
    pos = [float(z.real) for z in roots if abs(z.imag) <= 1e-9 * abs(z) and z.real > 0]
    if not pos:
        raise ValueError("no positive time to go: the state is the target at rest")
    return min(pos, key=lambda T: float(gamma) * T + _energy(rho, v, g, T))


def tgo_weight(r, v, target, gravity, t_go: float) -> float:
    """The time weight ``Gamma`` [m^2/s^4] for which ``t_go`` [s] solves D'Souza's quartic.

    ``Gamma = 2 |v T + 3 rho|^2 / T^4 - |g|^2 / 2`` (the quartic solved for k; module
    docstring). ``r``, ``v``, ``target``, ``gravity``: (3,) as in `optimal_tgo`.

    Parameters
    ----------
    r, v : array_like, shape (3,)
        Position [m] and velocity [m/s].
    target : array_like, shape (3,)
        [m].
    gravity : array_like, shape (3,)
        [m/s^2].
    t_go : float
        The time to go to reproduce [s].

    Returns
    -------
    float
        Gamma [m^2/s^4].
    """
    rho = np.asarray(r, float) - np.asarray(target, float)
    g, T = np.asarray(gravity, float), float(t_go)
    w = np.asarray(v, float) * T + 3.0 * rho
    return 2.0 * float(w @ w) / T**4 - 0.5 * float(g @ g)


def velocity_nulling(v, gravity, t_go: float) -> np.ndarray:
    """Return the constant thrust acceleration [m/s^2] (3,) that stops ``v`` in ``t_go`` [s].

    ``a = -v / T - g``: the law's last held command (one constant cannot also meet the
    position, which it misses by ``rho + v T / 2``).

    Parameters
    ----------
    v : array_like, shape (3,)
        Velocity [m/s].
    gravity : array_like, shape (3,)
        [m/s^2].
    t_go : float
        Time to go [s], > 0.

    Returns
    -------
    ndarray, shape (3,)
        [m/s^2].
    """
    return -np.asarray(v, float) / float(t_go) - np.asarray(gravity, float)


def project_thrust(u, mass: float, rho1: float, rho2: float, pointing_deg=None) -> np.ndarray:
    """Return the acceleration command (3,) [m/s^2] the engine can fly nearest ``u``.

    The vertical part comes first.

    The direction is brought into the pointing cone ``angle(u, e1) <= theta_p`` (onto its
    surface, in the plane of u and e1; straight up when u has no horizontal part). A command
    above ``rho2 / mass`` keeps its vertical part (up to the bound) and gets what is left for
    the horizontal one, in its direction: a vertical shortfall is a crash, a horizontal one a
    landing error. A command below ``rho1 / mass`` is scaled up to it.

    Parameters
    ----------
    u : array_like, shape (3,)
        The commanded acceleration [m/s^2], e1 up.
    mass : float
        The flight software's mass estimate [kg].
    rho1, rho2 : float
        Thrust bounds [N].
    pointing_deg : float, optional
        Pointing half-angle theta_p [deg] (default none).

    Returns
    -------
    ndarray, shape (3,)
        [m/s^2].
    """
    u = np.array(u, dtype=float)
    n = float(np.linalg.norm(u))
    if pointing_deg is not None:
        th = np.deg2rad(pointing_deg)
        if n == 0.0 or u[0] < n * np.cos(th):
            h = np.linalg.norm(u[1:])
            side = u[1:] / h if h > 0 else np.zeros(2)
            sin_th = np.sin(th) if h > 0 else 0.0
            direction = np.concatenate([[np.cos(th) if h > 0 else 1.0], sin_th * side])
            u, n = max(n, 1e-12) * direction, max(n, 1e-12)
    if n == 0.0:  # no direction to keep: minimum thrust upwards
        return np.array([rho1 / mass, 0.0, 0.0])
    hi, lo = rho2 / mass, rho1 / mass
    if n < lo:
        return u * lo / n
    if n <= hi:
        return u
    if u[0] <= 0:  # no upward part to put first (a cone wider than 90 deg): keep the direction
        return u * hi / n
    up = float(min(u[0], hi))
    side_norm = float(np.linalg.norm(u[1:]))
    room = np.sqrt(hi**2 - up**2)
    side = u[1:] * (min(room, side_norm) / side_norm) if side_norm > 0 else np.zeros(2)
    return np.concatenate([[up], side])


def plan_state(plan, tau: float, gravity) -> np.ndarray:
    """Return a plan's ``[r, v]`` (6,) at plan time ``tau`` [s], between its nodes.

    The ZOH (FOH) arc of ``r'' = u + g`` from the node before (exact for the SOCP's dynamics,
    which have no planet rotation). ``plan``: an `LcvxResult`.

    Parameters
    ----------
    plan : LcvxResult
        Its nodes, held acceleration and hold.
    tau : float
        Plan time [s]; before the first node or after the last, the first or last interval's
        arc is extended.
    gravity : array_like, shape (3,)
        [m/s^2].

    Returns
    -------
    ndarray, shape (6,)
        ``[r (m), v (m/s)]``.
    """
    N = plan.trajectory.t.size - 1
    h = plan.final_time / N
    k = int(np.clip(np.floor(tau / h), 0, N - 1))
    s = tau - k * h
    x, u = plan.trajectory.x, plan.acceleration
    a0 = u[:, k] + np.asarray(gravity, float)
    j = (u[:, k + 1] - u[:, k]) / h if plan.hold == "foh" else np.zeros(3)
    r = x[0:3, k] + x[3:6, k] * s + 0.5 * a0 * s**2 + j * s**3 / 6.0
    v = x[3:6, k] + a0 * s + 0.5 * j * s**2
    return np.concatenate([r, v])


@dataclass(frozen=True)
class TerminalContext:
    """What `fly_terminal` needs of the closed loop.

    Gravity (3,) [m/s^2], the nominal thrust bounds [N] and pointing half-angle [deg] (or
    None), the law's period [s], the plan's held acceleration ``command(plan, tau)`` and
    ``piece(a, b, y, u) -> (y, t, end)``, the plant integrated on [a, b] under the constant
    acceleration command u (end: None, "touchdown" or "propellant").

    Parameters
    ----------
    gravity : ndarray, shape (3,)
        [m/s^2], e1 up.
    thrust_min, thrust_max : float
        rho1, rho2 [N].
    pointing_deg : float or None
        The pointing half-angle [deg] (None: unconstrained).
    period : float
        The law's update period [s].
    command : callable
        ``command(plan, tau) -> u`` (3,) [m/s^2], the plan's held acceleration at plan time
        tau [s].
    piece : callable
        ``piece(a, b, y, u) -> (y, t, end)`` as above.
    target : ndarray, shape (3,), optional
        The landing point [m] (needed by the re-estimated time to go).
    tgo : {"plan", "re-estimated"}
        The time-to-go policy (`TGO_POLICIES`): the plan's, or D'Souza's re-estimated.
    """

    gravity: np.ndarray
    thrust_min: float
    thrust_max: float
    pointing_deg: float | None
    period: float
    command: Callable
    piece: Callable
    target: np.ndarray | None = None
    tgo: str = "plan"


def fly_terminal(plan, t_plan: float, t: float, y: np.ndarray, nav_error, ctx: TerminalContext):
    """Fly the rest of a plan with the E-guidance correction of the deviation from it.

    ``plan`` was made at ``t_plan`` [s]; the flight goes on from time ``t`` and plant state
    ``y`` (8,).

    Every ``ctx.period`` the navigated state ``y[:6] + nav_error`` is compared with
    `plan_state`; the command ``u_plan + e_guidance(dr, dv, 0, 0, T)`` (``T`` the plan's time
    to go; the last period: ``u_plan - dv / T``, `velocity_nulling` of the deviation) is held
    until the next evaluation, split at the plan's nodes, and `project_thrust`-ed with the
    flight software's mass estimate ``y[7]``. Returns (y, t, end) at touchdown, at the dry
    mass or at the plan's end.

    With ``ctx.tgo == "re-estimated"`` the law flies the whole state instead, to the target,
    with D'Souza's ``t_go`` re-estimated at every update (`fly_reestimated`).

    Parameters
    ----------
    plan : LcvxResult
        The last plan.
    t_plan : float
        When it was made [s].
    t : float
        The current time [s].
    y : ndarray, shape (8,)
        Plant state ``[r, v, m, m_hat]`` (`TruthPlant`).
    nav_error : array_like, shape (6,)
        The held navigation error ``[dr (m), dv (m/s)]``.
    ctx : TerminalContext
        The closed loop's data.

    Returns
    -------
    y : ndarray, shape (8,)
        The last plant state.
    t : float
        Its time [s].
    end : str or None
        ``"touchdown"``, ``"propellant"`` or None (the plan's end).
    """
    if ctx.tgo == "re-estimated":
        return fly_reestimated(t, y, nav_error, t_plan + plan.final_time - t, ctx)
    t_final = t_plan + plan.final_time
    N = plan.trajectory.t.size - 1
    nodes = t_plan + plan.final_time / N * np.arange(N + 1)
    while True:
        T = t_final - t
        if T <= 1e-9:
            return y, t, None
        last = T <= ctx.period * (1 + 1e-9)
        step = T if last else ctx.period
        ref = plan_state(plan, t - t_plan, ctx.gravity)
        dr = y[:3] + nav_error[:3] - ref[:3]
        dv = y[3:6] + nav_error[3:6] - ref[3:6]
        da = -dv / T if last else e_guidance(dr, dv, 0.0, 0.0, T)
        m = y[7]
        inner = nodes[(nodes > t) & (nodes < t + step)]
        cuts = np.unique(np.concatenate([[t, t + step], inner]))
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b - a <= 1e-12:
                continue
            u = ctx.command(plan, 0.5 * (a + b) - t_plan) + da
            u = project_thrust(u, m, ctx.thrust_min, ctx.thrust_max, ctx.pointing_deg)
            y, t, end = ctx.piece(a, b, y, u)
            if end is not None:
                return y, t, end
        if last:
            return y, t_final, None


def fly_reestimated(t: float, y: np.ndarray, nav_error, t_go: float, ctx: TerminalContext):
    """Fly E-guidance on the whole state with ``t_go`` re-estimated at every update.

    At the hand-over (time ``t`` [s], plant state ``y`` (8,), the plan's time to go ``t_go``
    [s]) the time weight is set by `tgo_weight` so that the first estimate is ``t_go``;
    every ``ctx.period`` after, ``T = optimal_tgo(r^, v^, q, g, Gamma)`` from the navigated
    state and ``a = e_guidance(r^, v^, q, g, T)`` (the last period: `velocity_nulling`),
    `project_thrust`-ed and held. Returns (y, t, end) at touchdown, at the dry mass, or when
    the estimate reaches zero (or after ``3 t_go + 5`` s, if it never does).

    Parameters
    ----------
    t : float
        Hand-over time [s].
    y : ndarray, shape (8,)
        Plant state ``[r, v, m, m_hat]`` (`TruthPlant`).
    nav_error : array_like, shape (6,)
        The held navigation error ``[dr (m), dv (m/s)]``.
    t_go : float
        The plan's time to go [s].
    ctx : TerminalContext
        The closed loop's data (its ``target`` is required).

    Returns
    -------
    y : ndarray, shape (8,)
        The last plant state.
    t : float
        Its time [s].
    end : str or None
        ``"touchdown"``, ``"propellant"`` or None.
    """
    q, g = np.asarray(ctx.target, float), np.asarray(ctx.gravity, float)
    nav = np.asarray(nav_error, float)
    gamma = tgo_weight(y[:3] + nav[:3], y[3:6] + nav[3:6], q, g, t_go)
    t_limit = t + 3.0 * t_go + 5.0
    while t < t_limit:
        r_hat, v_hat = y[:3] + nav[:3], y[3:6] + nav[3:6]
        try:
            T = optimal_tgo(r_hat, v_hat, q, g, gamma)
        except ValueError:  # at the target at rest: nothing left to fly
            return y, t, None
        last = T <= ctx.period * (1 + 1e-9)
        step = T if last else ctx.period
        a = velocity_nulling(v_hat, g, T) if last else e_guidance(r_hat, v_hat, q, g, T)
        u = project_thrust(a, y[7], ctx.thrust_min, ctx.thrust_max, ctx.pointing_deg)
        y, t, end = ctx.piece(t, t + step, y, u)
        if end is not None or last:
            return y, t, end
    return y, t, None
