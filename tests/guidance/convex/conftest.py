"""An independent constraint check for landing trajectories (written from the problem
statement, not from the solver's code)."""

from __future__ import annotations

import numpy as np
import pytest

# Absolute tolerances in SI units: Clarabel solves the scaled problem (km, 100 m/s) to ~1e-9,
# i.e. ~1e-6 m and ~1e-7 m/s; thrust to ~1e-5 N. These are loose by two orders.
TOL_POS = 1e-3  # m
TOL_VEL = 1e-4  # m/s
TOL_THRUST = 1e-3  # N
TOL_MASS = 1e-6  # kg


def violations(problem, traj, *, target=None, pinpoint=True):
    """Largest violation of each constraint over all nodes (<= 0 means satisfied)."""
    veh = problem.vehicle
    q = problem.target if target is None else np.asarray(target)
    r, v, m, T = traj.x[0:3], traj.x[3:6], traj.x[6], traj.u
    tn = np.linalg.norm(T, axis=0)
    out = {
        "thrust_min": veh.thrust_min - tn.min() - TOL_THRUST,
        "thrust_max": tn.max() - veh.thrust_max - TOL_THRUST,
        "dry_mass": veh.dry_mass - m.min() - TOL_MASS,
        "mass_decreasing": np.diff(m).max(),
        "terminal_velocity": np.abs(v[:, -1]).max() - TOL_VEL,
        "terminal_altitude": abs(r[0, -1] - q[0]) - TOL_POS,
        "initial_mass": abs(m[0] - veh.wet_mass) - TOL_MASS,
    }
    if pinpoint:
        out["terminal_position"] = np.abs(r[:, -1] - q).max() - TOL_POS
    if problem.glide_slope_deg is not None:
        rel = r - r[:, -1:]
        h = np.linalg.norm(rel[1:3], axis=0)
        out["glide_slope"] = (
            h / np.tan(np.radians(problem.glide_slope_deg)) - rel[0]
        ).max() - TOL_POS
    if problem.pointing_deg is not None:
        out["pointing"] = (tn * np.cos(np.radians(problem.pointing_deg)) - T[0]).max() - TOL_THRUST
    if problem.max_speed is not None:
        out["speed"] = np.linalg.norm(v, axis=0).max() - problem.max_speed - TOL_VEL
    return out


def assert_feasible(problem, traj, **kw):
    bad = {k: v for k, v in violations(problem, traj, **kw).items() if v > 0}
    assert not bad, f"constraints violated: {bad}"


@pytest.fixture
def feasible():
    return assert_feasible
